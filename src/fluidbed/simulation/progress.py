"""Progress of a long run: a one-line bar on a terminal, plain log lines otherwise."""

from __future__ import annotations

import logging
import sys
import time as wallclock

log = logging.getLogger("fluidbed")


def _clock(seconds: float) -> str:
    if not seconds < 1e9:
        return "--:--:--"
    s = int(seconds)
    return f"{s // 3600:d}:{s % 3600 // 60:02d}:{s % 60:02d}"


class Progress:
    def __init__(self, start_step: int, end_step: int, dt: float, particles: int,
                 interval: float = 10.0, stream=None, enabled: bool = True):
        self.start_step, self.end_step, self.dt, self.particles = start_step, end_step, dt, particles
        self.stream = stream or sys.stderr
        self.tty = enabled and hasattr(self.stream, "isatty") and self.stream.isatty()
        self.enabled = enabled
        self.interval = interval
        self.t_start = wallclock.perf_counter()
        self.last_print = -1e30

    def fraction(self, step: int) -> float:
        """The share of the whole run done at `step`: a restarted run counts from t = 0, as its
        time does; only the rate and the ETA come from this session's steps."""
        return min(1.0, step / self.end_step) if self.end_step > 0 else 1.0

    def line(self, step: int) -> str:
        elapsed = wallclock.perf_counter() - self.t_start
        done = step - self.start_step
        rate = done / elapsed if elapsed > 0 else 0.0
        eta = (self.end_step - step) / rate if rate > 0 else float("inf")
        return (f"t = {step * self.dt:.6g} / {self.end_step * self.dt:.6g} s  step {step}  "
                f"{100.0 * self.fraction(step):5.1f} %  {rate:.3g} steps/s  "
                f"{rate * self.particles:.3g} particle-steps/s  ETA {_clock(eta)}")

    def update(self, step: int, force: bool = False) -> None:
        if not self.enabled:
            return
        now = wallclock.perf_counter()
        if self.tty:
            if force or now - self.last_print > 0.2:
                frac = self.fraction(step)
                bar = "#" * int(30 * frac) + "." * (30 - int(30 * frac))
                self.stream.write(f"\r[{bar}] {self.line(step)}")
                self.stream.flush()
                self.last_print = now
        elif force or now - self.last_print >= self.interval:
            log.info(self.line(step))
            self.last_print = now

    def close(self, step: int) -> None:
        if self.enabled and self.tty:
            self.update(step, force=True)
            self.stream.write("\n")
        elif self.enabled:
            log.info(self.line(step))
