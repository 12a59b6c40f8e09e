"""Regenerate the bundled sample recording, byte for byte.

Usage (from the repository root)::

    python data_samples/make_samples.py            # rewrites data_samples/
    python data_samples/make_samples.py --out DIR  # writes into DIR instead

Writes ``dancer_30s.c3d`` (39 Plug-in Gait markers, 30 s at 100 Hz, mm) and
``dancer_30s_truth.csv`` (one row per independent movement: joint,start,peak,end in s).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import kinelab
from kinelab._atomic import atomic_path
from kinelab.synthetic.dancer import synthetic_dancer

HERE = Path(__file__).resolve().parent

#: The arguments of the bundled sample (documented in data_samples/README.md).
SAMPLE = {
    "duration": 30.0,
    "rate": 100.0,
    "seed": 4,
    "noise": 0.5,
    "gaps": 8,
    "distractors": ("head_nod",),
}
C3D_NAME = "dancer_30s.c3d"
TRUTH_NAME = "dancer_30s_truth.csv"


def truth_csv(truth) -> str:
    """The truth table as CSV text with fixed float formatting (stable bytes)."""
    lines = ["joint,start,peak,end"]
    for row in truth.itertuples(index=False):
        lines.append(f"{row.joint},{row.start:.4f},{row.peak:.4f},{row.end:.4f}")
    return "\n".join(lines) + "\n"


def make_samples(out: str | Path = HERE) -> list[Path]:
    """Write the sample files into folder ``out``; return their paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rec = synthetic_dancer(**SAMPLE)
    c3d = kinelab.save(rec.positions, out / C3D_NAME)
    csv = out / TRUTH_NAME
    with atomic_path(csv) as tmp:
        tmp.write_bytes(truth_csv(rec.truth).encode("ascii"))
    return [c3d, csv]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(HERE), help="output folder (default: this one)")
    args = parser.parse_args(argv)
    for path in make_samples(args.out):
        print(f"wrote {path} ({path.stat().st_size} bytes)")


if __name__ == "__main__":
    main()
