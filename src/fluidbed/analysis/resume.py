"""The on-the-fly analyses' state kept with each checkpoint, so that a restarted run carries on
with its statistics, tracers and bubble tracks instead of starting them again: the analysis
files of an interrupted and restarted run are those of the uninterrupted one.

``checkpoints/analysis_NNNNNNNNN.pkl`` (N the checkpoint's step) holds the analysis hooks as
they are after their calls at that step, with the case's [analysis] settings; it is written
atomically by the process that runs the analyses (rank 0 on several ranks). A restart takes it
when its settings are the case's; otherwise (no file, a file that cannot be read, other
settings) the analyses start afresh from the restart, and the log says why."""

from __future__ import annotations

import pickle
from pathlib import Path

from .storage import _atomic

#: 2: tracers held per rank (residence_time.TracerCloud.live); files of format 1 start afresh
FORMAT = "fluidbed-analysis-state-2"


def state_path(run_dir: str | Path, step: int) -> Path:
    return Path(run_dir) / "checkpoints" / f"analysis_{step:09d}.pkl"


def save_hooks(path: Path, hooks: list, settings: dict) -> None:
    payload = pickle.dumps({"format": FORMAT, "settings": settings, "hooks": hooks}, protocol=pickle.HIGHEST_PROTOCOL)
    path.parent.mkdir(parents=True, exist_ok=True)
    _atomic(path, lambda f: f.write(payload))


def load_hooks(path: Path, settings: dict) -> tuple[list | None, str]:
    """(the hooks, "") or (None, why they cannot be resumed)."""
    if not path.is_file():
        return None, (f"{path} is missing (written with each checkpoint since analyses carry on across restarts: "
                      "an older run, or the checkpoint was copied without it)")
    try:
        payload = pickle.loads(path.read_bytes())
    except Exception as err:  # a torn or foreign file: the run goes on without it
        return None, f"{path.name} cannot be read ({err})"
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        return None, f"{path.name} is not a fluidbed analysis state ({FORMAT})"
    if payload["settings"] != settings:
        return None, f"the [analysis] settings changed since {path.name} ({payload['settings']} -> {settings})"
    return payload["hooks"], ""
