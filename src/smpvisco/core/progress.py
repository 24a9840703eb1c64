"""Signs of life of a long job on the console, at a rate that does not flood it."""

from __future__ import annotations

import sys
import time


class ThrottledProgress:
    """Print one progress line (step, segment, temperature, Newton iterations, ETA) at
    most every ``interval_s`` seconds of wall time.

    Parameters
    ----------
    label : str
        What runs (the rule name), at the start of each line.
    total_time_s : float or None
        Simulated end time of the protocol; with it the line carries an ETA, estimated by
        assuming the remaining simulated time costs what the elapsed one cost.
    interval_s : float
        Least wall time between two lines.
    stream : file, optional
        Where to print (default ``sys.stderr``, which Snakemake shows).
    clock : callable, optional
        Wall clock in seconds (``time.monotonic``; replaceable in tests).
    """

    def __init__(self, label, total_time_s=None, interval_s=30.0, stream=None, clock=None):
        self.label = label
        self.total_time_s = total_time_s
        self.interval_s = float(interval_s)
        self.stream = stream if stream is not None else sys.stderr
        self.clock = clock or time.monotonic
        self.started = self.clock()
        self.last = self.started
        self.lines = 0

    def _eta(self, simulated_s, elapsed) -> str:
        if not self.total_time_s or simulated_s <= 0:
            return ""
        remaining = elapsed * max(self.total_time_s - simulated_s, 0.0) / simulated_s
        done = 100 * simulated_s / self.total_time_s
        return f", {done:.0f} % of the protocol, ETA {remaining / 60:.1f} min"

    def __call__(self, step: dict) -> None:
        now = self.clock()
        if now - self.last < self.interval_s:
            return
        self.last = now
        self.lines += 1
        elapsed = now - self.started
        eta = self._eta(float(step.get("time_s", 0.0)), elapsed)
        print(
            f"{self.label}: step {step.get('step')} ({step.get('segment')}), "
            f"T = {float(step.get('temperature_C', float('nan'))):.1f} degC, "
            f"Newton {step.get('newton_iterations')} iterations, "
            f"{elapsed / 60:.1f} min elapsed{eta}",
            file=self.stream,
            flush=True,
        )
