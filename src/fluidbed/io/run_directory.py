"""The run directory: what marks a folder as a fluidbed run, which files in it fluidbed wrote,
and the rules for starting a run there. A folder is a run only if it carries the marker
``fluidbed-run.json``; --overwrite removes only the files fluidbed writes (by name), never a
user's own, and never anything in a folder without the marker."""

from __future__ import annotations

import datetime
import json
import logging
from pathlib import Path

from ..case import CaseError
from .atomic import write_text_atomic

log = logging.getLogger("fluidbed")

MARKER = "fluidbed-run.json"
FORMAT = "fluidbed-run-1"
# Every file a run writes, as glob patterns relative to the run directory (atomic writes leave
# `.NAME.tmp*` files only when killed mid-write).
OWN_PATTERNS = (
    MARKER, "case.toml", "log.txt", "diagnostics.csv", "coupling.csv", "snapshots.xdmf",
    "snapshots/snapshot_*.h5", "checkpoints/checkpoint_*.h5", "checkpoints/analysis_*.pkl",
    # several ranks: each snapshot's and checkpoint's parts, one file per rank (ranked_file.py)
    "snapshots/snapshot_*.parts-*/rank_*.h5", "checkpoints/checkpoint_*.parts-*/rank_*.h5",
    "snapshots/snapshot_*.parts-*/.*.tmp*", "checkpoints/checkpoint_*.parts-*/.*.tmp*",
    "analysis/bed_height.csv", "analysis/profiles.npz", "analysis/tracers.npz", "analysis/bubbles.npz",
    "analysis/bubble_tracks.npz", "analysis/bubble_events.csv",
    "report/index.html", "report/fig*.png",
    ".*.tmp*", "snapshots/.*.tmp*", "checkpoints/.*.tmp*", "analysis/.*.tmp*", "report/.*.tmp*",
)
OWN_FOLDERS = ("snapshots", "checkpoints", "analysis", "report")


def own_files(d: Path) -> list[Path]:
    """The files in d that a fluidbed run would have written, sorted."""
    found = {p for pattern in OWN_PATTERNS for p in d.glob(pattern) if p.is_file()}
    return sorted(found)


def is_run(d: Path) -> bool:
    """Whether d carries the run marker. A case.toml alone is no proof: it may be the user's
    own case file, copied from `fluidbed cases --show`."""
    try:
        return json.loads((d / MARKER).read_text()).get("format") == FORMAT
    except (OSError, ValueError, AttributeError):
        return False


def check_run_directory(d: Path, overwrite: bool) -> list[Path]:
    """Refuse a folder a new run cannot start in; return the files --overwrite would remove.
    Touches nothing, so it can run before any other check has passed."""
    if d.exists() and not d.is_dir():
        raise CaseError("--out", str(d), "is an existing file, not a folder: give a folder for the run")
    if not d.exists():
        _check_creatable(d)
        return []
    old = own_files(d)
    if not old:
        return []
    names = sorted({p.relative_to(d).parts[0] for p in old})
    if not is_run(d):
        raise CaseError("--out", str(d),
                        f"holds files named like a run's ({', '.join(names)}) but no fluidbed run marker ({MARKER}); "
                        "fluidbed will not replace them: choose another folder (or remove them yourself)")
    if not overwrite:
        raise CaseError("output.directory", str(d),
                        f"already holds a run ({', '.join(names)}): continue it with `fluidbed run --restart {d}`, "
                        "replace it with --overwrite, or choose another with --out")
    return old


def _check_creatable(d: Path) -> None:
    parent = d
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise CaseError("--out", str(d), f"cannot be created: {parent} is a file")


def start_run_directory(d: Path, old: list[Path], case_name: str) -> None:
    """Remove the previous run's files (as listed by check_run_directory) and mark d as a run."""
    for path in old:
        path.unlink(missing_ok=True)
    for folder in {path.parent for path in old if ".parts-" in path.parent.name}:
        if not any(folder.iterdir()):
            folder.rmdir()
    for name in OWN_FOLDERS:
        folder = d / name
        if folder.is_dir() and not any(folder.iterdir()):
            folder.rmdir()
    if old:
        shown = ", ".join(str(p.relative_to(d)) for p in old[:6]) + (" ..." if len(old) > 6 else "")
        log.info("--overwrite: removed %d files of the previous run in %s (%s); other files were left", len(old), d, shown)
    d.mkdir(parents=True, exist_ok=True)
    marker = {"format": FORMAT, "case": case_name,
              "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")}
    write_text_atomic(d / MARKER, json.dumps(marker, indent=1) + "\n")
