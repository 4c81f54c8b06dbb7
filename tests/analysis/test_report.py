"""The report on small synthetic run directories written in the documented format."""

import h5py
import numpy as np
import pytest

from fluidbed.report import build_report, main
from fluidbed.analysis.hooks import standard_hooks

import fake_run

CASE = """name = "synthetic"
[domain]
dimension = 2
periodic = [false, true, true]
[gas]
inlet_velocity = 0.3
[particles.initial]
height = 0.03
"""


def write_snapshot(path, sim, grid, with_gas):
    with h5py.File(path, "w") as f:
        f.attrs["time"] = sim.time
        f.attrs["step"] = sim.step
        f.attrs["format"] = "fluidbed-snapshot-1"
        f.create_group("case").attrs["toml"] = CASE
        p = f.create_group("particles")
        p["position"] = sim.particles.position
        p["velocity"] = sim.particles.velocity
        p["diameter"] = sim.particles.diameter
        p["id"] = sim.particles.id.astype(np.int64)
        g = f.create_group("grid")
        g.attrs["lo"], g.attrs["length"] = grid.lo, grid.length
        g.attrs["cells"] = np.asarray(grid.cells)
        if with_gas:
            for name, value in sim.fields.items():
                f[f"fields/{name}"] = value


def make_run(root, with_gas=True, snapshots=25, hooks=False, case=CASE, height_scale=1.0):
    sim, grid = fake_run.fake_sim(root, n_particles=500, with_gas=with_gas)
    sim.particles.position[:, 0] *= height_scale
    (root / "snapshots").mkdir(parents=True)
    (root / "case.toml").write_text(case)
    attached = standard_hooks(every_steps=1) if hooks else []
    for h in attached:
        h.start(sim)
    rng = np.random.default_rng(0)
    for k in range(snapshots):
        write_snapshot(root / "snapshots" / f"snapshot_{sim.step:09d}.h5", sim, grid, with_gas)
        for h in attached:
            h(sim)
        fake_run.advance(sim, grid, 0.01, rng)
    for h in attached:
        h.finish(sim)
    return root


def figures_in(page):
    text = page.read_text()
    return {name for name in text.split("'") if name.endswith(".png")}, text


def test_report_from_snapshots_with_gas(tmp_path):
    page = build_report(make_run(tmp_path / "run"))
    assert page == tmp_path / "run" / "report" / "index.html"
    names, text = figures_in(page)
    for n in ("fig08", "fig09", "fig11", "fig13", "fig16", "fig17", "fig18", "fig20", "fig21"):
        assert any(name.startswith(n) for name in names), n
    for name in names:
        assert (page.parent / name).stat().st_size > 1000
    assert "Fig. 19</b>" in text and "3-D analysis" in text  # skipped in 2-D, with a note
    assert "mean bed height" in text and "bubbles present at once" in text
    assert "t_res / t_bulk" in text


def test_report_particle_only_run(tmp_path):
    page = build_report(make_run(tmp_path / "run", with_gas=False), tmp_path / "out")
    names, text = figures_in(page)
    assert {n[:5] for n in names} == {"fig08", "fig09"}  # particle panels and bed height only
    assert "No gas fields" in text and "skipped" in text


def test_report_uses_hook_outputs_and_cli(tmp_path, capsys):
    run = make_run(tmp_path / "run", hooks=True)
    assert main([str(run), "--start-time", "0.02"]) == 0
    page = run / "report" / "index.html"
    assert str(page) in capsys.readouterr().out
    _, text = figures_in(page)
    assert "from the on-the-fly hook" in text and "on-the-fly tracers" in text


def test_report_3d_draws_eccentricities(tmp_path):
    from types import SimpleNamespace

    from fluidbed.analysis.grid import Grid
    from synthetic import DENSE, paint_ellipsoid, rotation

    grid = Grid(lo=[0, 0, 0], length=[0.06, 0.03, 0.03], cells=[48, 24, 24])
    rng = np.random.default_rng(4)
    axes = rotation(rng)
    root = tmp_path / "run3d"
    (root / "snapshots").mkdir(parents=True)
    n = 300
    pos = np.column_stack([rng.uniform(0, 0.04, n), rng.uniform(0, 0.03, (n, 2))])
    for k in range(4):
        eps = np.full(grid.cells, DENSE)
        eps[grid.centres(0) > 0.045] = 1.0
        paint_ellipsoid(eps, grid, np.array([0.01 + 0.004 * k, 0.015, 0.015]), (0.006, 0.004, 0.003), axes)
        vel = np.zeros(grid.cells + (3,))
        vel[..., 0] = 0.3
        sim = SimpleNamespace(time=0.01 * k, step=k,
                              particles=SimpleNamespace(position=pos, velocity=np.zeros_like(pos),
                                                        diameter=np.full(n, 2e-4), id=np.arange(n)),
                              fields={"volume_fraction": eps, "velocity": vel})
        write_snapshot(root / "snapshots" / f"snapshot_{k:09d}.h5", sim, grid, True)
    page = build_report(root)
    names, text = figures_in(page)
    assert "fig19_eccentricity.png" in names and "fig18_aspect_ratio.png" in names


def test_compare_tabulates_and_draws_every_run(tmp_path, capsys):
    """Two runs on one axis: sorted by U_in/U_mf, each with its own bed height (99 % of a
    uniform layer: 0.99 of its top) and its bubble of 6 mm, with error bars."""
    import csv

    from fluidbed.cli import main as fluidbed_main
    from fluidbed.report.compare import read_comparison

    fast = make_run(tmp_path / "fast", hooks=True, case=CASE.replace("0.3", "0.6"), height_scale=0.5)
    slow = make_run(tmp_path / "slow", hooks=True)
    out = tmp_path / "compared"
    assert fluidbed_main(["report", "--compare", str(fast), str(slow), "-o", str(out)]) == 0
    assert str(out / "index.html") in capsys.readouterr().out
    rows = read_comparison(out / "comparison.csv")
    assert [r["run"] for r in rows] == ["slow", "fast"]  # by inlet velocity
    assert rows[1]["inlet_factor"] == pytest.approx(2 * rows[0]["inlet_factor"])
    for row, top in zip(rows, (fake_run.BED, 0.5 * fake_run.BED)):
        assert row["bed_height_over_h0"] == pytest.approx(0.99 * top / 0.03, rel=0.03)
        assert row["bed_height_min_over_h0"] <= row["bed_height_over_h0"] <= row["bed_height_max_over_h0"]
        assert row["bed_height_over_h0_error"] >= 0
        # the bubble (radius 3 mm, centre at 8 mm + 0.15 m/s t) is inside the 40 mm bed in the
        # first 20 of the 25 fields
        assert row["bubbles_at_once"] == pytest.approx(20 / 25)
        assert row["bubble_diameter_over_h0"] == pytest.approx(0.006 / 0.03, rel=0.03)
    names, text = figures_in(out / "index.html")
    assert names == {"compare_fig09_bed_height.png", "compare_fig16_bubbles.png",
                     "compare_fig05_profiles.png", "compare_fig17_diameters.png"}
    with open(out / "comparison.csv") as f:
        assert len(list(csv.reader(f))) == 3


def test_compare_refuses_a_missing_or_repeated_run(tmp_path):
    run = make_run(tmp_path / "run", hooks=True)
    with pytest.raises(SystemExit):
        main(["--compare", str(run), str(tmp_path / "missing")])
    with pytest.raises(SystemExit):
        main(["--compare", str(run), str(run)])
    with pytest.raises(SystemExit):
        main([str(run), str(run)])  # several without --compare


def test_report_leaves_the_smallest_bubbles_out_on_request(tmp_path, capsys):
    run = make_run(tmp_path / "run")
    assert main([str(run), "-o", str(tmp_path / "all")]) == 0
    assert main([str(run), "-o", str(tmp_path / "large"), "--min-bubble-diameter", "1e9"]) == 0
    _, every = figures_in(tmp_path / "all" / "index.html")
    _, none = figures_in(tmp_path / "large" / "index.html")
    assert "D_e below 1e+09 m left out" in none and "left out" not in every
    found = lambda text: text.split("bubbles found / fields searched</th><td>")[1].split(" /")[0]
    assert int(found(every)) > 0 and int(found(none)) == 0
    with pytest.raises(SystemExit):
        main([str(run), "--min-bubble-diameter", "-1"])
    assert "--min-bubble-diameter: -1.0 m; must be 0 or more" in capsys.readouterr().err
