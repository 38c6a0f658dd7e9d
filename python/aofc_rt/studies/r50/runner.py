"""Runs of the R-50 scenario on all cores (:func:`run_cases`), with a progress bar (:class:`Progress`)."""
from __future__ import annotations

import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed

from .cases import Case, simulate
from .evaluation import evaluate

__all__ = ["run_cases", "Progress"]


def _run(case: Case, keep: bool):
    try:
        design, out = simulate(case)
    except ValueError as exc:            # e.g. M̂δ below the contraction bound (eq. 22)
        return {"label": case.label, "design": case.design, "overrides": case.overrides,
                "plant": case.plant, "amplitude_deg": case.amplitude_deg,
                "state": "infeasible", "error": str(exc)}, None
    res = evaluate(case, design, out)
    return res, (out if keep else None)


class Progress:
    """A one-line progress bar on stderr (a line per quarter when stderr is not a terminal)."""

    def __init__(self, total: int, label: str, stream=None):
        self.total, self.label, self.n = total, label, 0
        self.stream = sys.stderr if stream is None else stream
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.t0 = time.perf_counter()
        self._shown = -1
        self._draw()

    def update(self, k: int = 1) -> None:
        self.n += k
        self._draw()

    def _draw(self) -> None:
        el = time.perf_counter() - self.t0
        frac = self.n / self.total if self.total else 1.0
        if self.tty:
            bar = "#" * int(30 * frac) + "." * (30 - int(30 * frac))
            eta = f", {el / frac - el:4.0f} s left" if 0 < frac < 1 else ""
            self.stream.write(f"\r{self.label:<22} [{bar}] {self.n}/{self.total} {el:5.1f} s{eta}   ")
            if self.n >= self.total:
                self.stream.write("\n")
        elif int(4 * frac) != self._shown:
            self._shown = int(4 * frac)
            self.stream.write(f"{self.label}: {self.n}/{self.total} runs, {el:.1f} s\n")
        self.stream.flush()


def run_cases(cases, *, keep: bool = False, jobs: int | None = None, label: str = "runs"):
    """Run ``cases`` on ``jobs`` processes (default: all cores); results in the order given.

    Returns a list of (metrics, output or None); outputs are kept only with ``keep``.
    """
    cases = list(cases)
    jobs = jobs or os.cpu_count() or 1
    results = [None] * len(cases)
    bar = Progress(len(cases), label)
    if jobs == 1:
        for i, c in enumerate(cases):
            results[i] = _run(c, keep)
            bar.update()
        return results
    with ProcessPoolExecutor(max_workers=jobs) as ex:
        futs = {ex.submit(_run, c, keep): i for i, c in enumerate(cases)}
        for f in as_completed(futs):
            results[futs[f]] = f.result()
            bar.update()
    return results
