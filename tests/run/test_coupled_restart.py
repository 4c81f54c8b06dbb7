"""A coupled run on 2 threads, above the size where the kernels and the gas's sums run threaded
(threaded_bed.py), restarted from a checkpoint halfway, continues bit for bit."""

from fluidbed import Simulation

from threaded_bed import STEPS, assert_same_state, kept_thread_count, shaken, threaded_bed


def test_threaded_coupled_restart_is_bit_for_bit(tmp_path):
    with kept_thread_count():
        case = threaded_bed(2)
        start = shaken(case)
        whole = Simulation(case, particles=start)
        whole.run(steps=STEPS, progress=False)
        first = Simulation(case, run_dir=tmp_path / "split", particles=start)
        first.run(steps=STEPS // 2, progress=False)
        builds = first._core.list_builds
        first.close()
        second = Simulation.restart(tmp_path / "split")
        assert second.step == STEPS // 2
        second.run(steps=STEPS // 2, progress=False)
    assert builds > 1 and second._core.list_builds > 1  # both halves rebuilt their lists
    assert_same_state(second, whole)
    second.close()
