"""Small recordings of each marker set, made from the synthetic dancer with relabelled markers.

Each builder returns ``(positions, truth)``: a position dataset whose labels follow one real
marker set, and the dancer's true joint centres (mm). Markers a set has and Plug-in Gait has
not are made from the truth: a medial epicondyle or malleolus is the lateral marker mirrored
through the true joint centre (so their midpoint is the centre), a cluster is four markers
around a Plug-in Gait marker, moving rigidly with its segment.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

import kinelab

SIDES = "LR"


def dancer(seed: int = 0, duration: float = 8.0, **kw) -> kinelab.SyntheticRecording:
    return kinelab.synthetic_dancer(duration=duration, seed=seed, noise=0.3, **kw)


def _build(rec, columns: dict[str, np.ndarray], source: str) -> xr.Dataset:
    labels = list(columns)
    data = np.stack([columns[k] for k in labels], axis=1)
    return kinelab.make_positions(data, labels, float(rec.positions.attrs["rate"]), source=source)


def _m(rec, name: str) -> np.ndarray:
    return rec.positions["position"].sel(marker=name).values


def _j(rec, name: str) -> np.ndarray:
    return rec.joint_centres["position"].sel(marker=name).values


def _mirror(rec, marker: str, joint: str) -> np.ndarray:
    return 2.0 * _j(rec, joint) - _m(rec, marker)


def _mt5(rec, s: str) -> np.ndarray:
    lateral = np.array([1.0 if s == "R" else -1.0, 0.0, 0.0])
    return _m(rec, f"{s}TOE") + 35.0 * lateral + np.array([0.0, -20.0, -5.0])


def cmu41(rec) -> xr.Dataset:
    """CMU/Vicon 41: Plug-in Gait with LFWT/LBWT/LSHN/RBAC and LMT5/RMT5."""
    rename = {"ASI": "FWT", "PSI": "BWT", "TIB": "SHN"}
    cols = {}
    for name in rec.positions["marker"].values:
        name = str(name)
        label = name
        if name[0] in SIDES and name[1:] in rename:
            label = name[0] + rename[name[1:]]
        if name == "RBAK":
            label = "RBAC"
        cols[label] = _m(rec, name)
    for s in SIDES:
        cols[f"{s}MT5"] = _mt5(rec, s)
    return _build(rec, cols, "cmu41.c3d")


MOCAP_TOOLBOX = {
    "Head_FL": "LFHD", "Head_FR": "RFHD", "Head_BL": "LBHD", "Head_BR": "RBHD",
    "Shoulder_L": "LSHO", "Shoulder_R": "RSHO", "Spine": "T10", "Sternum": "STRN",
    "Hip_FL": "LASI", "Hip_FR": "RASI", "Hip_BL": "LPSI", "Hip_BR": "RPSI",
    "Elbow_L": "LELB", "Elbow_R": "RELB", "Radius_L": "LWRA", "Radius_R": "RWRA",
    "Ulna_L": "LWRB", "Ulna_R": "RWRB", "Finger_L": "LFIN", "Finger_R": "RFIN",
    "Knee_L": "LKNE", "Knee_R": "RKNE", "Ankle_L": "LANK", "Ankle_R": "RANK",
    "BigToe_L": "LTOE", "BigToe_R": "RTOE",
}  # fmt: skip


def mocap_toolbox(rec, prefix: str = "") -> xr.Dataset:
    """The MoCap Toolbox 28-marker dance set (optionally every label under ``prefix``)."""
    cols = {f"{prefix}{k}": _m(rec, v) for k, v in MOCAP_TOOLBOX.items()}
    for s in SIDES:
        cols[f"{prefix}Pinkie_{s}"] = _mt5(rec, s)
    return _build(rec, cols, "mocaptoolbox.tsv")


def descriptive(rec, sep: str = "-") -> xr.Dataset:
    """Descriptive names with side suffixes: ``Elbow-R``, ``Knee-L`` ..."""
    names = {
        "HeadFront": "FHD", "HeadBack": "BHD", "Shoulder": "SHO", "UpperArm": "UPA",
        "Elbow": "ELB", "Forearm": "FRM", "Hand": "FIN", "HipFront": "ASI", "HipBack": "PSI",
        "Thigh": "THI", "Knee": "KNE", "Shin": "TIB", "Ankle": "ANK", "Heel": "HEE", "Toe": "TOE",
    }  # fmt: skip
    cols = {"Chest": _m(rec, "STRN"), "MidBack": _m(rec, "T10")}
    for s in SIDES:
        for word, pig in names.items():
            cols[f"{word}{sep}{s}"] = _m(rec, f"{s}{pig}")
        cols[f"Wrist{sep}{s}"] = (_m(rec, f"{s}WRA") + _m(rec, f"{s}WRB")) / 2.0
    return _build(rec, cols, "descriptive.tsv")


def isb(rec, prefix: str = "X") -> xr.Dataset:
    """ISB/CAST anatomical landmarks, every label under a one-letter prefix (``XR_FLE``)."""
    cols = {
        f"{prefix}C7": _m(rec, "C7"),
        f"{prefix}T8": _m(rec, "T10"),
        f"{prefix}IJ": _m(rec, "CLAV"),
        f"{prefix}PX": _m(rec, "STRN"),
    }
    for s in SIDES:
        p = f"{prefix}{s}_"
        cols[p + "IAS"] = _m(rec, f"{s}ASI")
        cols[p + "IPS"] = _m(rec, f"{s}PSI")
        cols[p + "FLE"] = _m(rec, f"{s}KNE")
        cols[p + "FME"] = _mirror(rec, f"{s}KNE", f"{s}Knee")
        cols[p + "FAL"] = _m(rec, f"{s}ANK")
        cols[p + "TAM"] = _mirror(rec, f"{s}ANK", f"{s}Ankle")
        cols[p + "FCC"] = _m(rec, f"{s}HEE")
        cols[p + "FM2"] = _m(rec, f"{s}TOE")
        cols[p + "AC"] = _m(rec, f"{s}SHO")
        cols[p + "HLE"] = _m(rec, f"{s}ELB")
        cols[p + "HME"] = _mirror(rec, f"{s}ELB", f"{s}Elbow")
        cols[p + "RSP"] = _m(rec, f"{s}WRA")
        cols[p + "USP"] = _m(rec, f"{s}WRB")
        cols[p + "MH2"] = _m(rec, f"{s}FIN")
    return _build(rec, cols, "isb.c3d")


def _cluster(rec, marker: str, joint_a: str, joint_b: str, size: float = 30.0) -> list[np.ndarray]:
    """Four markers rigid with the segment joint_a→joint_b, around ``marker``."""
    axis = _j(rec, joint_b) - _j(rec, joint_a)
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    centre = _m(rec, marker)
    out = centre - _j(rec, joint_a)
    side = np.cross(axis, out)
    side /= np.linalg.norm(side, axis=1, keepdims=True)
    return [centre + size * axis, centre - size * axis, centre + size * side, centre - size * side]


def clusters(rec) -> xr.Dataset:
    """A cluster set with anatomical markers, as UE_ADLdatabase: RSHO1-4, RUAR1-4 ... RFTP."""
    cols = {"STRN": _m(rec, "STRN")}
    for s in SIDES:
        segs = {
            "SHO": ("SHO", "Thorax", f"{s}Shoulder"),
            "UAR": ("UPA", f"{s}Shoulder", f"{s}Elbow"),
            "LAR": ("FRM", f"{s}Elbow", f"{s}Wrist"),
            "HAN": ("FIN", f"{s}Wrist", f"{s}Hand"),
        }
        for name, (pig, a, b) in segs.items():
            for k, column in enumerate(_cluster(rec, f"{s}{pig}", a, b), start=1):
                cols[f"{s}{name}{k}"] = column
        cols[f"{s}FTP"] = _j(rec, f"{s}Hand") + 60.0 * (
            (_j(rec, f"{s}Hand") - _j(rec, f"{s}Wrist"))
            / np.linalg.norm(_j(rec, f"{s}Hand") - _j(rec, f"{s}Wrist"), axis=1, keepdims=True)
        )
        cols[f"{s}LEP"] = _m(rec, f"{s}ELB")
        cols[f"{s}MEP"] = _mirror(rec, f"{s}ELB", f"{s}Elbow")
        cols[f"{s}SPR"] = _m(rec, f"{s}WRA")
        cols[f"{s}SPU"] = _m(rec, f"{s}WRB")
    return _build(rec, cols, "clusters.csv")


def two_subjects(rec_a, rec_b, names=("Derrick", "Anna"), sync: bool = True) -> xr.Dataset:
    """Two Plug-in Gait people 2 m apart under subject prefixes, and a static sync marker."""
    cols = {}
    for name, rec, shift in ((names[0], rec_a, 0.0), (names[1], rec_b, 2000.0)):
        for label in rec.positions["marker"].values:
            cols[f"{name}:{label}"] = _m(rec, str(label)) + np.array([shift, 0.0, 0.0])
    if sync:
        n = rec_a.positions.sizes["time"]
        blink = np.where((np.arange(n) // 50) % 2 == 0, 1.0, np.nan)  # a blinking LED
        cols["Sync"] = np.array([500.0, -1500.0, 900.0]) * blink[:, None]
    return _build(rec_a, cols, "two_players.c3d")


def with_props(ds: xr.Dataset, rng_seed: int = 0, names=("Stick1", "Stick2"), sync="Sync"):
    """``ds`` plus a stick (two markers 40 cm apart, waved about on its own) and a static
    blinking sync marker."""
    rng = np.random.default_rng(rng_seed)
    n = ds.sizes["time"]
    t = np.arange(n) / float(ds.attrs["rate"])
    phase = rng.uniform(0, 2 * np.pi)
    centre = np.c_[600 + 300 * np.sin(1.3 * t + phase), 500 + 200 * np.cos(0.9 * t), 1200 + 0 * t]
    angle = 2.0 * np.sin(0.7 * t)
    half = 200.0 * np.c_[np.cos(angle), np.sin(angle), 0 * t]
    cols = {names[0]: centre + half, names[1]: centre - half}
    if sync:
        blink = np.where((np.arange(n) // 50) % 2 == 0, 1.0, np.nan)
        cols[sync] = np.array([-900.0, 1500.0, 800.0]) * blink[:, None]
    labels = [str(m) for m in ds["marker"].values] + list(cols)
    data = np.concatenate(
        [ds["position"].values, np.stack([cols[k] for k in cols], axis=1)], axis=1
    )
    return kinelab.make_positions(data, labels, float(ds.attrs["rate"]), source="props.c3d")


def anonymous(rec) -> xr.Dataset:
    """The dancer's markers under labels no alias knows (M01 ...): the markers model."""
    cols = {f"M{k + 1:02d}": _m(rec, str(m)) for k, m in enumerate(rec.positions["marker"].values)}
    return _build(rec, cols, "anonymous.c3d")
