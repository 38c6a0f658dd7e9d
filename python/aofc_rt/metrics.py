"""Closed-loop metrics on a ``sim.run`` output. Each is defined once, here."""
from __future__ import annotations

import numpy as np

from . import r50

__all__ = ["rms_tracking_error", "residual_oscillation", "limit_fraction", "hold_windows", "summary"]


def hold_windows(out: dict, min_hold: float = 0.5) -> list[tuple[float, float]]:
    """(start, end) of each interval over which y_com is constant, at least ``min_hold`` long."""
    t, c = out["t"], out["y_com"]
    edges = np.flatnonzero(np.diff(c) != 0) + 1
    starts = np.concatenate(([0], edges))
    ends = np.concatenate((edges, [len(t)]))
    dt = t[1] - t[0]
    return [(float(t[a]), float(t[b - 1] + dt)) for a, b in zip(starts, ends) if (b - a) * dt >= min_hold]


def rms_tracking_error(out: dict, reference: str = "y_rm") -> float:
    """RMS of (reference - theta) [rad]; ``reference`` is "y_rm" (hedged) or "y_rm_unhedged"."""
    return float(np.sqrt(np.mean((out[reference] - out["theta"]) ** 2)))


def residual_oscillation(out: dict, last: float = 1.0) -> list[float]:
    """Peak-to-peak theta [rad] over the last ``last`` seconds of each hold of the command."""
    t, th = out["t"], out["theta"]
    res = []
    for a, b in hold_windows(out, min_hold=last):
        m = (t >= b - last) & (t < b)
        res.append(float(np.ptp(th[m])))
    return res


def limit_fraction(out: dict, pos_limit: float = r50.POS_LIMIT, rate_limit: float = r50.RATE_LIMIT,
                   rel: float = 0.99) -> float:
    """Fraction of samples with the actuator at ``rel`` of its position limit or its rate limit."""
    d, t = out["delta"], out["t"]
    rate = np.abs(np.gradient(d, t))
    return float(np.mean((np.abs(d) >= rel * pos_limit) | (rate >= rel * rate_limit)))


def summary(out: dict) -> dict:
    """The figures the demo prints, in degrees where angles."""
    deg = r50.DEG
    osc = residual_oscillation(out)
    return {
        "rms_e_hedged_deg": rms_tracking_error(out, "y_rm") / deg,
        "rms_e_unhedged_deg": rms_tracking_error(out, "y_rm_unhedged") / deg,
        "residual_p2p_deg": [x / deg for x in osc],
        "max_residual_p2p_deg": max(osc) / deg,
        "limit_fraction": limit_fraction(out),
        "max_abs_W": float(np.max(np.abs(out["W"]))),
        "max_abs_V": float(np.max(np.abs(out["V"]))),
    }
