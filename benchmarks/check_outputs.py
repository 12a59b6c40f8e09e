"""Check that kinelab's command-line outputs are byte-identical to a recorded baseline.

Runs ``kinelab segment`` (and ``kinelab batch``) as a user would, in a subprocess, on the
bundled sample (with ``--figures``: PNGs and the HTML animation) and on shared recordings
(the vMCI reaches, the tennis serve, the MoCap Toolbox dance through a netCDF copy written by
``kinelab.save``), then records the SHA-256 of every file written. The kinelab run is the
one of the tree holding this script; ``KINELAB_SHARED_DATA`` overrides where the shared
recordings are (default ``../shared/data``). Used to show that a
refactoring (issue 9) leaves every output unchanged::

    python benchmarks/check_outputs.py --write /tmp/baseline.json   # on the old tree
    python benchmarks/check_outputs.py --check /tmp/baseline.json   # on the new tree

``--check`` prints every file whose hash differs (and, for ``params.json``, the keys that
differ) and exits 1 when any does. Shared recordings that are absent are skipped (said).
Keep the baseline outside the repository: outputs change on purpose when the method does.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("KINELAB_SHARED_DATA", ROOT.parent / "shared" / "data"))
SAMPLE = ROOT / "data_samples" / "dancer_30s.c3d"


def _cases() -> list[tuple[str, list[str]]]:
    """(case name, CLI arguments before --out) for every run; missing recordings are skipped.

    Paths of generated inputs are relative to the work folder (the runs' current folder), so
    that the ``input`` recorded in ``params.json`` is the same in every run.
    """
    cases: list[tuple[str, list[str]]] = [
        ("sample_figures", ["segment", "inputs/dancer_30s.c3d", "--figures"])
    ]
    vmci = SHARED / "vMCI_segmentation"
    for name in ("subject1_run1", "subject1_run5", "subject2_run1", "subject2_run6"):
        cases.append((f"vmci_{name}", ["segment", str(vmci / f"{name}.tsv")]))
    tennis = SHARED / "kineticstoolkit"
    cases.append(("tennis", ["segment", str(tennis / "kinematics_tennis_serve.c3d")]))
    cases.append(("tennis_nan", ["segment", str(tennis / "kinematics_tennis_serve_nan.c3d")]))
    cases.append(
        ("tennis_chain", ["segment", str(tennis / "kinematics_tennis_serve.c3d"), "--rule=chain"])
    )
    cases.append(("vicon_csv", ["segment", str(SHARED / "UE_ADLdatabase" / "ADL001FR1.csv")]))
    cases.append(
        (
            "vmci_batch",
            ["batch", str(vmci / "subject1_run2.tsv"), str(vmci / "subject2_run2.tsv")],
        )
    )
    return [
        (name, args)
        for name, args in cases
        if all(Path(a).exists() for a in args[1:] if a.startswith("/"))
    ]


def _run(args: list[str], out: Path, env: dict[str, str], work: Path) -> None:
    cmd = [sys.executable, "-m", "kinelab.cli", *args, "--out", str(out.relative_to(work))]
    if args[0] == "batch":
        cmd.append("--no-progress")
    done = subprocess.run(cmd, env=env, cwd=work, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({done.returncode}): {done.stderr.strip()}")


def _content(path: Path) -> bytes:
    """The bytes compared: all of them, except the timing column of a batch summary."""
    data = path.read_bytes()
    if path.name != "summary.csv":
        return data
    rows = [line.split(",") for line in data.decode("utf-8").splitlines()]
    drop = rows[0].index("seconds")  # processing time: differs from run to run
    return "\n".join(",".join(r[:drop] + r[drop + 1 :]) for r in rows).encode("utf-8")


def _hashes(folder: Path) -> dict[str, str]:
    return {
        str(p.relative_to(folder)): hashlib.sha256(_content(p)).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def collect(work: Path) -> dict[str, dict[str, str]]:
    """Run every case into ``work`` and return ``{case: {file: sha256}}``."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    results: dict[str, dict[str, str]] = {}
    (work / "inputs").mkdir(parents=True, exist_ok=True)
    shutil.copyfile(SAMPLE, work / "inputs" / SAMPLE.name)
    for name, args in _cases():
        out = work / name
        _run(args, out, env, work)
        results[name] = _hashes(out)
        print(f"{name}: {len(results[name])} files", file=sys.stderr)
    dance = SHARED / "mocaptoolbox" / "mcdemodata.mat"
    if dance.exists():  # the CLI has no name= option: convert the dance1 struct to netCDF first
        nc = work / "inputs" / "dance1.nc"
        code = (
            "import sys, kinelab; "
            "kinelab.save(kinelab.load(sys.argv[1], name='dance1'), sys.argv[2])"
        )
        subprocess.run([sys.executable, "-c", code, str(dance), str(nc)], env=env, check=True)
        _run(["segment", "inputs/dance1.nc"], work / "dance1", env, work)
        results["dance1"] = _hashes(work / "dance1")
        print(f"dance1: {len(results['dance1'])} files", file=sys.stderr)
    else:
        print(f"skipped dance1: {dance} is absent", file=sys.stderr)
    return results


def _params(work: Path, results: dict[str, dict[str, str]]) -> dict[str, dict]:
    """The params.json files themselves (so that a difference can be shown key by key)."""
    return {
        f"{case}/{name}": json.loads((work / case / name).read_text())
        for case, files in results.items()
        for name in files
        if name.endswith("params.json")
    }


def _params_diff(old: dict, new: dict) -> list[str]:
    keys = sorted(set(old) | set(new))
    return [f"{k}: {old.get(k)!r} -> {new.get(k)!r}" for k in keys if old.get(k) != new.get(k)]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    what = parser.add_mutually_exclusive_group(required=True)
    what.add_argument("--write", type=Path, help="write the hashes to this JSON file")
    what.add_argument("--check", type=Path, help="compare with the hashes in this JSON file")
    parser.add_argument("--keep", type=Path, help="write the outputs here (default: a tmp dir)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        work = (args.keep or Path(tmp)).resolve()
        results = collect(work)
        if args.write:
            record = {"hashes": results, "params": _params(work, results)}
            args.write.write_text(json.dumps(record, indent=2, sort_keys=True) + "\n")
            n = sum(len(v) for v in results.values())
            print(f"wrote {n} hashes of {len(results)} runs to {args.write}")
            return 0
        record = json.loads(args.check.read_text())
        baseline, old_params = record["hashes"], record["params"]
        new_params = _params(work, results)
        bad = 0
        for case in sorted(set(baseline) | set(results)):
            old, new = baseline.get(case, {}), results.get(case, {})
            for name in sorted(set(old) | set(new)):
                if old.get(name) == new.get(name):
                    continue
                bad += 1
                print(f"DIFFERS {case}/{name}")
                key = f"{case}/{name}"
                if key in old_params and key in new_params:
                    for line in _params_diff(old_params[key], new_params[key]):
                        print(f"  {line}")
        n = sum(len(v) for v in results.values())
        print(f"{n - bad} of {n} files byte-identical; {bad} differ")
        return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
