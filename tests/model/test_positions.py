"""derived_positions: one Dataset construction, identical to the composition it replaced."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from kinelab.errors import ValidationError
from kinelab.model.positions import derived_positions, make_positions


def _reference(ds: xr.Dataset, data: np.ndarray, names: list[str], attrs: dict) -> xr.Dataset:
    """The earlier implementation: make_positions, then ds's times and position attrs."""
    out = make_positions(
        data,
        names,
        float(ds.attrs["rate"]),
        units=str(ds.attrs["units"]),
        source=str(ds.attrs.get("source", "")),
        format=str(ds.attrs.get("format", "array")),
        attrs=attrs,
    )
    out = out.assign_coords(time=ds["time"].copy(deep=True))
    out["position"].attrs = dict(ds["position"].attrs)
    return out


def _dataset() -> xr.Dataset:
    rng = np.random.default_rng(0)
    ds = make_positions(
        rng.normal(size=(50, 3, 3)), ["A", "B", "C"], 120.0, units="m", source="trial.c3d"
    )
    ds = ds.isel(time=slice(10, 40))  # times that do not start at 0
    ds = ds.assign_coords(frame=("time", np.arange(30) + 7))  # a second time coordinate
    ds["time"].attrs["long_name"] = "time"
    ds["time"].encoding["dtype"] = "float32"
    ds["position"].attrs["note"] = "calibrated"
    return ds.assign_attrs(format="c3d", extra=[1, 2])


def test_identical_to_the_composition_it_replaced():
    ds = _dataset()
    data = np.arange(30 * 2 * 3, dtype=float).reshape(30, 2, 3)
    data[3, 1] = np.nan
    attrs = {"kind": "joints", "joint_model": "custom", "skeleton_edges": ["J1>J2"]}
    got = derived_positions(ds, data, ["J1", "J2"], attrs=attrs)
    want = _reference(ds, data, ["J1", "J2"], attrs)
    xr.testing.assert_identical(got, want)
    assert list(got.coords) == list(want.coords)
    assert list(got.attrs) == list(want.attrs)
    assert got["time"].encoding == want["time"].encoding
    assert got["position"].attrs == {"note": "calibrated"}
    assert got["position"].dtype == np.float64 and got["marker"].dtype == object
    # coordinates are copies (the time index, immutable, may share its values)
    assert not np.shares_memory(got["frame"].values, ds["frame"].values)
    with pytest.raises(ValueError, match="read-only"):
        got["time"].values[0] = -1.0


def test_input_not_modified_and_errors_as_before():
    ds = _dataset()
    before = ds.copy(deep=True)
    derived_positions(ds, np.zeros((30, 1, 3)), ["J"], attrs={})
    xr.testing.assert_identical(ds, before)
    with pytest.raises(ValidationError, match=r"\(29, 1, 3\) points for 30 frames"):
        derived_positions(ds, np.zeros((29, 1, 3)), ["J"], attrs={})
    with pytest.raises(ValidationError, match="2 marker labels for 1 markers"):
        derived_positions(ds, np.zeros((30, 1, 3)), ["J", "K"], attrs={})
    with pytest.raises(ValidationError, match="shape"):
        derived_positions(ds, np.zeros((30, 1, 2)), ["J"], attrs={})
    with pytest.raises(ValidationError, match="duplicate marker labels: J"):
        derived_positions(ds, np.zeros((30, 2, 3)), ["J", "J"], attrs={})
    with pytest.raises(ValidationError, match="inf"):
        derived_positions(ds, np.full((30, 1, 3), np.inf), ["J"], attrs={})


def test_same_repr_and_dims_order():
    ds = _dataset()
    data = np.ones((30, 1, 3))
    got = derived_positions(ds, data, ["J"], attrs={"kind": "joints"})
    want = _reference(ds, data, ["J"], {"kind": "joints"})
    assert repr(got) == repr(want)
    assert list(got.sizes) == list(want.sizes)


def test_times_without_an_index_get_the_default_one_and_attrs_are_not_shared():
    # derived_positions gives the result ds's own time index; a time coordinate that has
    # none (built with explicit, empty indexes) must still come out indexed, as before
    ds = _dataset()
    bare = xr.Dataset(
        {"position": ds.variables["position"]},
        coords=xr.Coordinates(
            {k: ds.variables[k] for k in ds.coords},
            indexes={k: ds.xindexes[k] for k in ("marker", "axis")},
        ),
        attrs=ds.attrs,
    )
    assert "time" not in bare.xindexes
    data = np.ones((30, 1, 3))
    got = derived_positions(bare, data, ["J"], attrs={})
    assert "time" in got.xindexes
    xr.testing.assert_identical(got, _reference(ds, data, ["J"], {}))
    got["time"].attrs["long_name"] = "changed"  # the result's attrs are its own
    assert ds["time"].attrs["long_name"] == "time"
