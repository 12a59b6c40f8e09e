"""The data model: constructor, validator (every problem reported at once), units."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import kinelab
from kinelab import ValidationError, make_positions, to_units, validate_positions


def small_dataset(n_frames: int = 4, n_markers: int = 2, rate: float = 100.0) -> xr.Dataset:
    data = np.arange(n_frames * n_markers * 3, dtype=float).reshape(n_frames, n_markers, 3)
    return make_positions(data, [f"M{i}" for i in range(n_markers)], rate, units="mm")


def test_constructor_layout():
    ds = make_positions(np.ones((5, 2, 3)), ["A", "B"], rate=69.99, units="m", source="x.c3d")
    assert ds.position.dims == ("time", "marker", "axis")
    assert ds.position.dtype == np.float64
    assert list(ds.axis.values) == ["x", "y", "z"]
    assert ds.attrs == {"rate": 69.99, "units": "m", "source": "x.c3d", "format": "array"}
    np.testing.assert_array_equal(ds.time.values, np.arange(5) / 69.99)
    assert ds.time.dtype == np.float64


def test_validator_reports_every_problem_at_once():
    ds = small_dataset()
    bad = ds.assign_coords(marker=["A", "A"], axis=["x", "y", "w"])
    bad.attrs.update(rate=-1, units="inches")
    with pytest.raises(ValidationError) as info:
        validate_positions(bad)
    problems = info.value.problems
    assert len(problems) == 4, problems
    text = str(info.value)
    assert "\n" not in text
    for fragment in ("duplicate marker labels: A", "axis is", "attrs['rate']", "attrs['units']"):
        assert fragment in text


@pytest.mark.parametrize(
    ("mutate", "fragment"),
    [
        (lambda ds: ds.rename({"position": "pos"}), "no variable 'position'"),
        (lambda ds: ds.transpose("marker", "time", "axis"), "dims"),
        (lambda ds: ds.assign(position=ds.position.astype(int)), "dtype"),
        (lambda ds: ds.isel(time=slice(0, 0)), "no frames"),
        (lambda ds: ds.isel(marker=slice(0, 0)), "no markers"),
        (lambda ds: ds.assign_coords(time=ds.time * 2), "not sampled at"),
        (lambda ds: ds.assign_coords(time=ds.time[::-1].values), "strictly increasing"),
        (lambda ds: ds.assign(position=ds.position.where(ds.time < 0.02, np.inf)), "inf"),
        (lambda ds: ds.assign_coords(marker=["A", ""]), "empty marker"),
    ],
)
def test_validator_names_each_problem(mutate, fragment):
    with pytest.raises(ValidationError, match=fragment):
        validate_positions(mutate(small_dataset()))


def test_validator_accepts_slices_and_nan():
    ds = small_dataset(n_frames=10)
    part = ds.isel(time=slice(3, 8))
    assert validate_positions(part) is part
    gappy = ds.copy(deep=True)
    gappy.position[2:5, 0, :] = np.nan
    validate_positions(gappy)


def test_validator_rejects_non_dataset():
    with pytest.raises(ValidationError, match="expected an xarray.Dataset"):
        validate_positions(np.zeros((2, 1, 3)))


def test_constructor_checks_shape_and_labels():
    with pytest.raises(ValidationError, match=r"shape \(frames, markers, 3\)"):
        make_positions(np.zeros((4, 2)), ["A", "B"], 100)
    with pytest.raises(ValidationError, match="1 marker labels for 2 markers"):
        make_positions(np.zeros((4, 2, 3)), ["A"], 100)
    with pytest.raises(ValidationError, match="rate"):
        make_positions(np.zeros((4, 1, 3)), ["A"], "fast")


def test_to_units_round_trip_and_input_unchanged():
    ds = small_dataset()
    before = ds.copy(deep=True)
    metres = to_units(ds, "m")
    assert metres.attrs["units"] == "m"
    np.testing.assert_allclose(metres.position.values, ds.position.values / 1000)
    back = to_units(metres, "mm")
    np.testing.assert_allclose(back.position.values, ds.position.values)
    xr.testing.assert_identical(ds, before)
    same = to_units(ds, "mm")
    assert same is not ds
    xr.testing.assert_identical(same, ds)
    with pytest.raises(kinelab.KinelabError, match="unknown length unit 'ft'"):
        to_units(ds, "ft")


finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(
    data=hnp.arrays(
        np.float64,
        st.tuples(st.integers(1, 30), st.integers(1, 6), st.just(3)),
        elements=st.one_of(finite, st.just(np.nan)),
    ),
    rate=st.floats(min_value=1.0, max_value=2000.0),
    units=st.sampled_from(["mm", "m"]),
)
def test_constructor_always_builds_a_valid_dataset(data, rate, units):
    labels = [f"m{i}" for i in range(data.shape[1])]
    ds = make_positions(data, labels, rate, units=units)
    validate_positions(ds)
    np.testing.assert_array_equal(ds.position.values, data)
    assert ds.sizes["time"] == data.shape[0]
    np.testing.assert_allclose(np.diff(ds.time.values), 1 / rate, rtol=1e-9)


@settings(max_examples=60, deadline=None)
@given(
    labels=st.lists(st.text(min_size=1, max_size=8).filter(str.strip), min_size=1, max_size=6),
    rate=st.one_of(
        st.floats(max_value=0.0), st.sampled_from([float("inf"), float("nan"), -float("inf")])
    ),
)
def test_bad_rate_or_duplicate_labels_always_rejected_with_all_problems(labels, rate):
    data = np.zeros((3, len(labels), 3))
    duplicated = len(set(labels)) < len(labels)
    with pytest.raises(ValidationError) as info:
        make_positions(data, labels, rate)
    assert any("rate" in p for p in info.value.problems)
    assert any("duplicate" in p for p in info.value.problems) == duplicated


@pytest.mark.parametrize(
    "error",
    [
        kinelab.FileReadError("a b.c3d", "truncated"),
        kinelab.UnsupportedFormatError("x.xyz", "unknown"),
        kinelab.ValidationError(["one", "two"], what="thing"),
        kinelab.MissingMarkersError(["RSHO", "LSHO"], needed_for="shoulders", source="t.c3d"),
        kinelab.OutputError("cannot write"),
    ],
)
def test_errors_survive_pickling(error):
    import pickle

    back = pickle.loads(pickle.dumps(error))
    assert type(back) is type(error) and str(back) == str(error)
    assert back.__dict__ == error.__dict__


# ------------------------------------------------------------------ the bells contract
def test_one_bells_schema_and_its_validator():
    import warnings

    import pandas as pd

    import kinelab.bells
    import kinelab.pruning
    from kinelab.model.contracts import BELL_COLUMNS, PRUNE_COLUMNS, validate_bells

    assert kinelab.bells.BELL_COLUMNS is BELL_COLUMNS
    assert PRUNE_COLUMNS == BELL_COLUMNS[:6]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert kinelab.pruning.BELL_COLUMNS == PRUNE_COLUMNS
    assert [w.category for w in caught] == [DeprecationWarning]

    good = pd.DataFrame(
        {"joint": ["A", "B"], "start": [0.0, 1.0], "middle": [0.5, 1.5], "end": [1.0, 2.0],
         "peak_speed": [0.4, 0.5], "distance": [0.2, 0.3]}
    )  # fmt: skip
    assert validate_bells(good) is good
    bad = {
        r"lacks column\(s\) distance": good.drop(columns="distance"),
        "index has duplicates": good.set_axis([0, 0]),
        "non-finite start or end": good.assign(end=[1.0, float("nan")]),
        r"1 bell\(s\) ending before they start": good.assign(end=[1.0, 0.5]),
        "expected a pandas.DataFrame": good.to_dict(),
    }
    for message, table in bad.items():
        with pytest.raises(ValidationError, match=message):
            validate_bells(table)
        with pytest.raises(ValidationError, match=message):  # prune checks at its door
            kinelab.prune(table, None)
