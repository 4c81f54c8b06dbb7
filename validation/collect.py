"""Keep a campaign run's statistics in the repository (docs/validation.md): the case, the on-the-fly
analyses' files and the run's time series at a modest rate, without snapshots or checkpoints.

    python validation/collect.py CASE [--every N]

CASE: a run of validation/runs/ (its name, or a case file as given to run.sh). Writes
validation/results/CASE/: case.toml, analysis/ (bed height, profiles, tracers, bubbles and their
tracks), coupling.csv and diagnostics.csv with every N-th row (default 20), and version.txt (the
fluidbed version and commit of the tree that collected it, the time reached; the code of each
stretch of a run is told in validation/README.md). The case is the one the latest
checkpoint holds: the run's own settings with every restart's overrides. `fluidbed report` and
validation/compare.py read the folder as they read a run directory.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from datetime import datetime, timezone
from pathlib import Path

HERE = Path(__file__).resolve().parent


def thinned(source: Path, target: Path, every: int) -> int:
    """Copy a CSV's header and every ``every``-th row, and always its last; returns the rows kept."""
    lines = source.read_text().splitlines()
    header, rows = lines[:1], lines[1:]
    kept = rows[every - 1::every]
    if rows and (not kept or kept[-1] != rows[-1]):
        kept.append(rows[-1])
    target.write_text("\n".join(header + kept) + "\n")
    return len(kept)


def commit() -> str:
    try:
        out = subprocess.run(["git", "-C", str(HERE), "describe", "--always", "--dirty"],
                             capture_output=True, text=True, check=True)
        return out.stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def run_case(run: Path) -> str:
    """The case of the latest checkpoint (restart overrides included), else case.toml."""
    import h5py

    checkpoints = sorted((run / "checkpoints").glob("checkpoint_*.h5"))
    if checkpoints:
        with h5py.File(checkpoints[-1], "r") as f:
            text = f.attrs.get("case_toml")
        if text is not None:
            return text.decode() if isinstance(text, bytes) else str(text)
    return (run / "case.toml").read_text()


def collect(name: str, every: int) -> Path:
    run, out = HERE / "runs" / name, HERE / "results" / name
    if not (run / "case.toml").is_file():
        sys.exit(f"collect.py: no run {run} (run validation/run.sh {name} first)")
    if every < 1:
        sys.exit(f"collect.py: --every {every}: must be an integer >= 1")
    staging = out.with_name(out.name + ".part")
    shutil.rmtree(staging, ignore_errors=True)
    (staging / "analysis").mkdir(parents=True)
    (staging / "case.toml").write_text(run_case(run))
    for path in sorted((run / "analysis").glob("*")):
        shutil.copy2(path, staging / "analysis" / path.name)
    last = ""
    for series in ("coupling.csv", "diagnostics.csv"):
        if (run / series).is_file():
            if thinned(run / series, staging / series, every) and not last:
                last = (staging / series).read_text().splitlines()[-1].split(",")[1]
    from fluidbed import __version__

    (staging / "version.txt").write_text(
        f"fluidbed {__version__}, commit {commit()}; statistics of {name} to t = {last or '?'} s, "
        f"collected {datetime.now(timezone.utc):%Y-%m-%dT%H:%MZ}\n")
    shutil.rmtree(out, ignore_errors=True)  # the folder is replaced whole, never half-written
    staging.rename(out)
    return out


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("case", help="a run of validation/runs (its name or its case file)")
    parser.add_argument("--every", type=int, default=20, help="keep every N-th row of the time series")
    args = parser.parse_args(argv)
    name = Path(args.case).name
    print(collect(name[:-len(".toml")] if name.endswith(".toml") else name, args.every))  # not .stem: names hold dots


if __name__ == "__main__":
    main()
