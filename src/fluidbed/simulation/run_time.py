"""Where a run's time went, logged when the run ends: the time stepping (with the coupled step's
parts, as `fluidbed bench coupled` reports them), the on-the-fly analyses (hooks), and the rest
(outputs: snapshots, checkpoints, the diagnostics files; the Python between chunks)."""

import time as wallclock


class RunTime:
    """The counters at the start of one `Simulation.run` call, and the summary at its end."""

    def __init__(self, sim):
        self.start = wallclock.perf_counter()
        self.stepping = getattr(sim, "_advance_seconds", 0.0)
        self.hooks = sum(sim.hook_seconds.values())
        self.parts = dict(sim.coupling.seconds) if sim.coupling is not None else {}

    def shares(self, sim) -> dict:
        """Seconds of the run so far: total, stepping, hooks, the rest; and the stepping's parts."""
        total = wallclock.perf_counter() - self.start
        stepping = getattr(sim, "_advance_seconds", 0.0) - self.stepping
        hooks = sum(sim.hook_seconds.values()) - self.hooks
        parts = ({k: v - self.parts.get(k, 0.0) for k, v in sim.coupling.seconds.items()}
                 if sim.coupling is not None else {})
        return {"total": total, "stepping": stepping, "hooks": hooks,
                "rest": max(0.0, total - stepping - hooks), "parts": parts}

    def summary(self, sim) -> str:
        s = self.shares(sim)
        stepping = s["stepping"]
        inside = ""
        if s["parts"] and stepping > 0.0:
            inside = " (" + ", ".join(f"{name} {100.0 * seconds / stepping:.0f} %"
                                      for name, seconds in s["parts"].items()) + ")"
        return (f"run time {s['total']:.3g} s: time stepping {stepping:.3g} s{inside}, on-the-fly analyses "
                f"{s['hooks']:.3g} s, outputs and the rest {s['rest']:.3g} s")
