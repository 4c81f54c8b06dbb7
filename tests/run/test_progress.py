"""The progress line of a long run: a restarted run reports its share of the whole run."""

import io

from fluidbed.simulation.progress import Progress


def _percent(line: str) -> float:
    return float(line.split(" %")[0].split()[-1])


def test_restarted_run_reports_share_of_whole_run():
    # resumed at step 2,000 of 8,000: a quarter done before any step of this session
    bar = Progress(start_step=2000, end_step=8000, dt=1e-5, particles=10, stream=io.StringIO())
    assert _percent(bar.line(2000)) == 25.0
    assert _percent(bar.line(6000)) == 75.0
    assert _percent(bar.line(8000)) == 100.0


def test_fresh_run_counts_from_zero():
    bar = Progress(start_step=0, end_step=400, dt=1e-5, particles=10, stream=io.StringIO())
    assert _percent(bar.line(0)) == 0.0
    assert _percent(bar.line(100)) == 25.0
