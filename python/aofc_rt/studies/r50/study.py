"""The paper's R-50 scenario as a study: every name of its modules in one place.

- :mod:`.cases`: :class:`Case` (one closed-loop run: a design, the paper's, :func:`tuned_design` or
  an adaptation law of :data:`LAWS`, with overrides, plant overrides, a step amplitude and optionally
  sensor noise), :data:`DESIGNS`, :func:`build_design`,
  :func:`simulate`, :data:`DURATION`, :data:`AMPLITUDE_DEG`;
- :mod:`.evaluation`: :func:`evaluate` turns a run into the numbers of the report;
- :mod:`.claims`: :data:`CLAIMS`, the thresholds each claim of the paper is tested against, and
  :func:`claims`, the judgement;
- :mod:`.runner`: :func:`run_cases` on all cores with a :class:`Progress` bar;
- :mod:`.report`: :func:`jsonable` and the JSON and Markdown outputs.

Used by ``python -m aofc_rt.studies.r50.paper`` (figures and report), :mod:`aofc_rt.studies.r50.robustness` (maps)
and the claim tests.
"""
from __future__ import annotations

from .cases import AMPLITUDE_DEG, DESIGNS, DURATION, LAWS, Case, build_design, simulate, tuned_design
from .claims import CLAIMS, claims
from .evaluation import evaluate
from .report import jsonable
from .runner import Progress, run_cases

__all__ = ["Case", "tuned_design", "build_design", "simulate", "evaluate", "run_cases", "CLAIMS",
           "DURATION", "AMPLITUDE_DEG", "Progress", "jsonable", "claims", "DESIGNS", "LAWS"]
