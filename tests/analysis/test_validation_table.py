"""The comparison with the paper (docs/validation.md): its measures on synthetic data with known
answers, its verdicts, and the committed tables rebuilt from the committed statistics."""

import shutil
from types import SimpleNamespace

import numpy as np
import pytest

from fluidbed.analysis.bed_height import BedHeightSeries
from fluidbed.analysis.grid import Grid
from fluidbed.report import paper, paper_metrics as pm


def _fake_run(factor=5.0, width=0.15, height=0.3, dimension=2, times=(), heights=(), start=1.0, friction=0.0):
    u_mf = 0.111
    cells = (768, 384, 1) if dimension == 2 else (384, 192, 192)
    grid = Grid(lo=(0, 0, 0), length=(height, width, 2.3e-4 if dimension == 2 else width), cells=cells)
    params = SimpleNamespace(inlet_velocity=factor * u_mf, minimum_fluidization_velocity=u_mf,
                             initial_bed_height=0.075, gravity=9.81, friction=friction)
    bed = BedHeightSeries()
    bed.times, bed.heights = list(times), list(heights)
    return SimpleNamespace(params=params, grid=grid, dimension=dimension, bed_height=bed,
                           start_time=start, bubbles=None, tracks=[])


def test_a_run_is_named_by_the_paper_case_it_is():
    assert pm.paper_cases(_fake_run()) == ["P4", "R3"]
    assert pm.paper_cases(_fake_run(factor=9.0)) == ["R5"]
    assert pm.paper_cases(_fake_run(width=0.05)) == ["P1"]
    assert pm.paper_cases(_fake_run(factor=6.0)) == []
    assert pm.paper_cases(_fake_run(dimension=3, width=0.075)) == ["3D"]
    assert pm.paper_cases(_fake_run(friction=0.3)) == []  # the paper's spheres are frictionless


def test_convergence_counts_flow_through_times_and_wants_independent_batches():
    rng = np.random.default_rng(0)
    t = np.linspace(0.0, 16.0, 4001)
    run = _fake_run(times=t, heights=0.1 + 0.01 * rng.standard_normal(t.size))
    c = pm.convergence(run)
    assert c["duration"] == pytest.approx(15.0)
    assert c["flow_throughs"] == pytest.approx(15.0 * 5 * 0.111 / 0.3)  # L_x / U_in = 0.54 s
    assert c["converged"]  # 27.75 of the 25 needed, white noise
    drifting = _fake_run(times=t, heights=0.1 + 0.01 * t)  # batches far from independent
    assert not pm.convergence(drifting)["converged"]
    assert not pm.convergence(_fake_run(times=t[:1000], heights=np.full(1000, 0.1)))["converged"]


def test_the_rise_fit_recovers_a_known_coefficient_and_exponent():
    rng = np.random.default_rng(1)
    d = rng.uniform(0.005, 0.05, 2000)
    u = 0.5 * np.sqrt(9.81 * d) * (1.0 + 0.05 * rng.standard_normal(d.size))
    r = pm.rise_measures({"rise_velocity": u, "equivalent_diameter": d}, 9.81)
    assert r["coefficient"] == pytest.approx(0.5, rel=0.01)
    assert r["exponent"] == pytest.approx(0.5, abs=0.02)
    u_linear = 2.0 * d  # proportional to D_e, not to its square root
    assert pm.rise_measures({"rise_velocity": u_linear, "equivalent_diameter": d}, 9.81)["exponent"] == pytest.approx(1.0)


def _with_bubbles(diameters, aspect=1.0):
    run = _fake_run(times=[1.0, 2.0], heights=[0.1, 0.1])
    n = len(diameters)
    run.bubbles = {"time": np.full(n, 1.5), "equivalent_diameter": np.asarray(diameters) * 0.075,
                   "aspect_ratio": np.full(n, aspect), "centre": np.zeros((n, 3))}
    return run


def test_a_log_normal_sample_fits_and_a_two_peaked_one_does_not():
    rng = np.random.default_rng(2)
    b = pm.bubble_measures(_with_bubbles(rng.lognormal(np.log(0.1), 0.6, 3000), aspect=1.4))
    assert b["lognormal_sigma"] == pytest.approx(0.6, rel=0.05)
    assert b["lognormal_distance"] < 0.05 and b["aspect_median"] == pytest.approx(1.4)
    two = np.concatenate([rng.normal(0.05, 0.003, 1500), rng.normal(0.3, 0.01, 1500)])
    assert pm.bubble_measures(_with_bubbles(two))["lognormal_distance"] > 0.1


def test_the_prolate_share_from_eccentricities():
    run = _fake_run(dimension=3, width=0.075)
    a, b, c = 1.0, np.array([0.3, 0.4, 0.95]), np.array([0.25, 0.3, 0.2])  # two prolate, one oblate
    run.bubbles = {"time": np.full(3, 2.0), "eccentricity_meridional": np.sqrt(1 - (c / a) ** 2),
                   "eccentricity_equatorial": np.sqrt(1 - (b / a) ** 2)}
    run.bubbles = {k: np.tile(v, 2) for k, v in run.bubbles.items()}
    assert pm.prolate_share(run) == pytest.approx(2 / 3)


def _entry(converged=True):
    return SimpleNamespace(convergence={"converged": converged})


def test_a_verdict_is_final_only_with_every_run_converged():
    assert paper._verdict({"R1": _entry()}, ("R1", "R5"), True) == "open: needs R5; so far it holds"
    assert paper._verdict({"R1": _entry(False), "R5": _entry()}, ("R1", "R5"), False) == \
        "open: R1 not converged; so far it fails"
    assert paper._verdict({"R1": _entry(), "R5": _entry()}, ("R1", "R5"), True) == "agrees"
    assert paper._verdict({"R1": _entry(), "R5": _entry()}, ("R1", "R5"), False) == "disagrees"


def _width_entry(width, shift_in_errors, error=0.01):
    """A width-study run whose mean eps_f profile lies shift_in_errors sampling errors above P4's."""
    run = _fake_run(width=width)
    height = np.linspace(0.0, 0.3, 61)
    mean = 0.45 + 0.5 * height / 0.3 + shift_in_errors * np.sqrt(2.0) * error
    run.gas_profiles = {"height": height, "volume_fraction_mean": mean,
                        "volume_fraction_mean_error": np.full(height.size, error)}
    summary = {"bed_height": {"mean": 0.15, "error": 0.0, "max": 0.15, "min": 0.15}}
    return paper.Entry(name=f"w{width}", run=run, summary=summary, convergence={"converged": True}, bubbles=None,
                       rise=None, residence=None, darton=np.nan)


def test_without_p5_the_narrow_widths_are_set_against_p4():
    p4, p3 = _width_entry(0.15, 0.0), _width_entry(0.075, 1.2)
    value, verdict = paper.statement_widths({"P4": p4, "P1": _width_entry(0.05, 5.5), "P3": p3})
    assert "to P4" in value and "P1 5.5" in value and "P3 1.2" in value
    assert verdict == "open: needs P2, P5; so far it holds"
    value, verdict = paper.statement_widths({"P4": p4, "P1": _width_entry(0.05, 1.0)})  # P1 as P4: not the paper's
    assert verdict.endswith("so far it fails")
    assert paper.statement_widths({"P4": p4})[0] == "needs P5's profiles as the reference"


def test_the_committed_tables_are_those_of_the_committed_statistics(tmp_path, validation_script):
    compare = validation_script("compare")
    runs = compare.result_dirs()
    assert runs, "validation/results/ keeps no run"
    document = compare.DOC.read_text()
    assert compare.with_tables(document, paper.paper_table(runs)) == document, \
        "docs/validation.md is stale: run validation/compare.py"
    from fluidbed.report import compare_runs

    page = compare_runs(runs, tmp_path / "comparison", start_time=1.0)
    assert page.is_file() and (tmp_path / "comparison" / "comparison.csv").is_file()


def test_the_table_follows_the_statistics(tmp_path, validation_script):
    """A kept run whose bed heights change gives another table: the test above can fail."""
    compare = validation_script("compare")
    run = compare.result_dirs()[0]
    copy = tmp_path / run.name
    shutil.copytree(run, copy)
    series = copy / "analysis" / "bed_height.csv"
    lines = series.read_text().splitlines()
    series.write_text("\n".join(lines[:1] + [f"{float(t) + 1.0},{float(h) * 1.5}" for t, h in
                                              (line.split(",") for line in lines[1:])]) + "\n")
    assert paper.paper_table([copy]) != paper.paper_table([run])


def test_the_smallest_voids_are_left_out_of_the_bubble_measures():
    """resolved_bubbles keeps the bubbles of D_e at least the given size, and the tracks whose
    median D_e is: the sizes of a synthetic set decide which."""
    from fluidbed.analysis.tracking import Track
    from fluidbed.report.compute import RunAnalysis, resolved_bubbles

    diameters = np.array([0.5e-3, 1.0e-3, 1.5e-3, 4.0e-3])
    bubbles = {"time": np.array([1.0, 1.0, 2.0, 2.0]), "equivalent_diameter": diameters,
               "centre": np.arange(12.0).reshape(4, 3)}
    small, large = Track(id=0), Track(id=1)
    for k, d in enumerate((0.5e-3, 0.5e-3, 3e-3)):  # median 0.5 mm
        small._append(k, (k, 0, 0), 1.0, d)
    for k, d in enumerate((3e-3, 0.5e-3, 3e-3)):  # median 3 mm
        large._append(k, (k, 0, 0), 1.0, d)
    run = RunAnalysis(params=None, grid=None, snapshot_times=np.zeros(0), start_time=0.0,
                      bed_height=BedHeightSeries(), bubbles=bubbles, tracks=[small, large])
    kept = resolved_bubbles(run, 1.0e-3)
    assert list(kept.bubbles["equivalent_diameter"]) == [1.0e-3, 1.5e-3, 4.0e-3]
    assert kept.bubbles["centre"].tolist() == bubbles["centre"][1:].tolist()
    assert [t.id for t in kept.tracks] == [1]
    assert resolved_bubbles(run, 0.0) is run
    assert len(run.bubbles["time"]) == 4  # the run itself is left as it was


def test_leaving_the_smallest_voids_out_moves_the_kept_measures(validation_script):
    """On the kept statistics: without the voids of a few cells fewer bubbles are found at once
    and they are larger on average (each row of the sensitivity table counts a subset)."""
    compare = validation_script("compare")
    entry = paper.evaluate_run(compare.result_dirs()[0])
    h = float(entry.run.grid.spacing[0])
    resolved = paper.evaluate_run(compare.result_dirs()[0], min_bubble_diameter=3 * h)
    assert resolved.summary["bubbles"]["mean_count"] < entry.summary["bubbles"]["mean_count"]
    assert resolved.bubbles["mean"] > entry.bubbles["mean"]
    assert resolved.bubbles["count"] < entry.bubbles["count"]
