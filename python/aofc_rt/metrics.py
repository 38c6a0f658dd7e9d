"""Closed-loop metrics on a ``sim.run`` output, for any plant. Each is defined once, here.

The output y is ``out["y"]`` (for the R-50 the same array as ``out["theta"]``); metrics that need the
actuator position or the inversion error use ``out["delta"]``, ``out["Delta"]``, which a plant
provides when it can (``sim.Plant``). Actuator limits come from the design (its actuator model:
``act_pos`` and ``act_rate``) or from arguments, never from a default. Angles are in radians unless
a name ends in ``_deg`` (``summary`` reads y as an angle). A "hold" is an interval over which the
command y_com is constant; an "onset" is the first sample of a hold that follows a change of y_com
(a step).
"""
from __future__ import annotations

import math

import numpy as np

from .spec import Status

__all__ = ["rms_tracking_error", "residual_oscillation", "limit_fraction", "limit_fractions",
           "actuator_limits", "hold_windows", "onsets", "away_from_onsets", "step_responses",
           "weight_norms", "delta_h", "approximation", "quasi_static_fit", "diverged", "summary",
           "ONSET_WINDOW"]

# Samples this long after an onset count as "just after" it: about the settling time 4/(ζω) of the
# paper's reference model (eq. 80: ω = 10, ζ = 0.8 give 0.5 s). Every function using it takes a window.
ONSET_WINDOW = 0.5

_DEG = math.pi / 180.0


def hold_windows(out: dict, min_hold: float = 0.5) -> list[tuple[float, float]]:
    """(start, end) of each interval over which y_com is constant, at least ``min_hold`` long."""
    t, c = out["t"], out["y_com"]
    edges = np.flatnonzero(np.diff(c) != 0) + 1
    starts = np.concatenate(([0], edges))
    ends = np.concatenate((edges, [len(t)]))
    dt = t[1] - t[0]
    return [(float(t[a]), float(t[b - 1] + dt)) for a, b in zip(starts, ends) if (b - a) * dt >= min_hold]


def onsets(out: dict) -> np.ndarray:
    """Sample indices at which y_com changes (the first sample at the new level)."""
    return np.flatnonzero(np.diff(out["y_com"]) != 0) + 1


def away_from_onsets(out: dict, window: float = ONSET_WINDOW) -> np.ndarray:
    """Boolean mask: samples from the first onset on, less the ``window`` seconds after each onset.

    Samples before the first onset are left out too: nothing has happened yet (all signals zero).
    """
    t = out["t"]
    idx = onsets(out)
    m = np.zeros(len(t), dtype=bool)
    if idx.size == 0:
        return m
    m[idx[0]:] = True
    for i in idx:
        m &= ~((t >= t[i]) & (t < t[i] + window))
    return m


def rms_tracking_error(out: dict, reference: str = "y_rm", mask=None) -> float:
    """RMS of (reference - y); ``reference`` is "y_rm" (hedged) or "y_rm_unhedged".

    ``mask`` (boolean, per sample) restricts the samples, e.g. :func:`away_from_onsets`.

    Examples
    --------
    >>> from aofc_rt import r50, sim
    >>> out = sim.run(r50.paper_design(), duration=2.0)      # a 10° step at 1 s
    >>> round(math.degrees(rms_tracking_error(out)), 2)
    1.71
    >>> round(math.degrees(rms_tracking_error(out, mask=away_from_onsets(out))), 2)
    1.99
    """
    err = out[reference] - out["y"]
    if mask is not None:
        err = err[mask]
    return float(np.sqrt(np.mean(err ** 2))) if err.size else math.nan


def residual_oscillation(out: dict, last: float = 1.0) -> list[float]:
    """Peak-to-peak y over the last ``last`` seconds of each hold of the command.

    One value per hold, the hold before the first step included (0 when nothing moves).

    Examples
    --------
    >>> from aofc_rt import r50, sim
    >>> out = sim.run(r50.paper_design(), duration=2.0)      # level for 1 s, then the 10° step
    >>> [round(math.degrees(p), 2) for p in residual_oscillation(out)]
    [0.0, 12.88]
    """
    t, th = out["t"], out["y"]
    res = []
    for _, b in hold_windows(out, min_hold=last):
        m = (t >= b - last) & (t < b)
        res.append(float(np.ptp(th[m])))
    return res


def actuator_limits(design) -> tuple[float, float]:
    """(position limit, rate limit per second) of the design's actuator model (``act_pos``, ``act_rate``).

    The rate limit is ``design.info["act_rate"]`` as given to ``design.make``, else
    ``params["act_rate_step"] / dt``.
    """
    params = getattr(design, "params", None)
    if params is None:
        raise TypeError(f"design: must be an aofc_rt.design.Design, got {type(design).__name__}")
    pos = float(params["act_pos"])
    info = getattr(design, "info", {}) or {}
    rate = float(info["act_rate"]) if "act_rate" in info else float(params["act_rate_step"]) / design.dt
    return pos, rate


def _limits(design, pos_limit, rate_limit):
    if design is not None:
        pos, rate = actuator_limits(design)
        return (pos if pos_limit is None else pos_limit), (rate if rate_limit is None else rate_limit)
    if pos_limit is None or rate_limit is None:
        raise TypeError("limit_fractions: give design= (its actuator model's limits) or both pos_limit= and "
                        "rate_limit=")
    return pos_limit, rate_limit


def limit_fractions(out: dict, design=None, *, pos_limit: float | None = None,
                    rate_limit: float | None = None, rel: float = 0.99) -> dict:
    """Fractions of samples with the actuator at ``rel`` of its position limit, its rate limit, either.

    The limits are ``pos_limit`` and ``rate_limit`` [per second] where given, else the design's
    (:func:`actuator_limits`). The rate is the central difference of the sampled position δ
    (``out["delta"]``), so a rate-limited ramp counts and a reversal through zero rate does not.
    """
    pos_limit, rate_limit = _limits(design, pos_limit, rate_limit)
    d, t = out["delta"], out["t"]
    at_pos = np.abs(d) >= rel * pos_limit
    at_rate = np.abs(np.gradient(d, t)) >= rel * rate_limit
    return {"position": float(np.mean(at_pos)), "rate": float(np.mean(at_rate)),
            "either": float(np.mean(at_pos | at_rate))}


def limit_fraction(out: dict, design=None, *, pos_limit: float | None = None,
                   rate_limit: float | None = None, rel: float = 0.99) -> float:
    """Fraction of samples with the actuator at ``rel`` of its position limit or its rate limit."""
    return limit_fractions(out, design, pos_limit=pos_limit, rate_limit=rate_limit, rel=rel)["either"]


def _step_metrics(t, y, t0, y0, y1, band):
    """Rise time (10-90 %), overshoot [fraction of the step], settling time (``band`` of the step)."""
    s = y1 - y0
    x = (y - y0) / s                            # 0 before, 1 at the new level, whichever the sign
    rel_t = t - t0

    def first(cond):
        i = np.flatnonzero(cond)
        return float(rel_t[i[0]]) if i.size else None

    t10, t90 = first(x >= 0.1), first(x >= 0.9)
    rise = t90 - t10 if t10 is not None and t90 is not None else None
    overshoot = max(0.0, float(np.max(x)) - 1.0)
    outside = np.flatnonzero(np.abs(x - 1.0) > band)
    if outside.size == 0:
        settle = 0.0
    elif outside[-1] == len(x) - 1:
        settle = None                           # still outside the band at the end of the hold
    else:
        settle = float(rel_t[outside[-1] + 1])
    return {"rise_s": rise, "overshoot": overshoot, "settling_s": settle}


def step_responses(out: dict, band: float = 0.05) -> list[dict]:
    """Per step: rise time, overshoot and settling time of y and of the unhedged reference model.

    A step runs from its onset to the next onset (or the end). Levels are y_com before and after;
    rise time is 10 % to 90 % of the step, overshoot the largest excursion past the new level as a
    fraction of the step, settling the time after which the signal stays within ``band`` of the
    step around the new level (None: not settled by the end of the hold). Per step: ``"theta"``
    (the metrics of y; the key keeps the name of the paper's output), ``"reference"`` (of the
    unhedged reference model), and ``t50_theta_s``, ``t50_unhedged_s``, ``t50_hedged_s``: when y,
    the unhedged and the hedged reference model reach 50 % of the step after its onset.

    Examples
    --------
    >>> from aofc_rt import r50, sim
    >>> out = sim.run(r50.paper_design(), duration=2.0)
    >>> s = step_responses(out)[0]
    >>> s["t_onset"], round(s["theta"]["rise_s"], 3), round(s["theta"]["overshoot"], 3), s["theta"]["settling_s"]
    (1.0, 0.215, 0.288, None)
    """
    t, c = out["t"], out["y_com"]
    idx = onsets(out)
    ends = np.append(idx[1:], len(t))
    res = []
    for i, j in zip(idx, ends):
        y0, y1 = float(c[i - 1]), float(c[i])
        seg = slice(i, j)
        th = _step_metrics(t[seg], out["y"][seg], t[i], y0, y1, band)
        rm = _step_metrics(t[seg], out["y_rm_unhedged"][seg], t[i], y0, y1, band)
        half = []
        for key in ("y", "y_rm_unhedged", "y_rm"):
            x = (out[key][seg] - y0) / (y1 - y0)
            k = np.flatnonzero(x >= 0.5)
            half.append(float(t[i + k[0]] - t[i]) if k.size else None)
        res.append({"t_onset": float(t[i]), "from": y0, "to": y1, "theta": th, "reference": rm,
                    "t50_theta_s": half[0], "t50_unhedged_s": half[1], "t50_hedged_s": half[2]})
    return res


def weight_norms(out: dict) -> list[dict]:
    """Per step (onset to next onset): Frobenius norms ‖W‖, ‖V‖ at its first and last sample, and max."""
    n = len(out["t"])
    Wn = np.linalg.norm(out["W"].reshape(n, -1), axis=1)
    Vn = np.linalg.norm(out["V"].reshape(n, -1), axis=1)
    idx = onsets(out)
    ends = np.append(idx[1:], n)
    return [{"t_onset": float(out["t"][i]),
             "W_start": float(Wn[i]), "W_end": float(Wn[j - 1]), "W_max": float(Wn[i:j].max()),
             "V_start": float(Vn[i]), "V_end": float(Vn[j - 1]), "V_max": float(Vn[i:j].max())}
            for i, j in zip(idx, ends)]


def delta_h(out: dict) -> np.ndarray:
    """Δ_h = Δ + v_h: eq. 78 with the estimated achievable control û in place of δ_cmd.

    With the hedge, the tracking error is taken against the hedged reference model, whose error
    dynamics are forced by v_ad - Δ_h (θ''' + pθ'' = p(v - v_h + Δ_h)): Δ_h is what the NN is asked
    to cancel. Δ (``out["Delta"]``) is eq. 78 as printed, with δ_cmd. Away from saturation û ≈ δ_cmd.
    """
    return out["Delta"] + out["v_h"]


def _corr(a, b) -> float:
    """Pearson correlation; NaN (not a warning) when either signal is constant."""
    a, b = a - a.mean(), b - b.mean()
    den = math.sqrt(float(a @ a) * float(b @ b))
    return float(a @ b) / den if den > 0 else math.nan


def approximation(out: dict, delta: str = "Delta", window: float = ONSET_WINDOW) -> dict:
    """How well v_ad approximates Δ (Fig. 7c), away from command onsets and just after them.

    ``delta`` is "Delta" (eq. 78 with δ_cmd) or "Delta_h" (:func:`delta_h`). ``corr``: Pearson
    correlation of v_ad with Δ; ``nrms``: RMS(v_ad - Δ) / RMS(Δ), 0 for a perfect approximation, 1
    for v_ad = 0. ``gain``: least-squares a in v_ad ≈ a Δ. Each for the samples away from onsets
    (:func:`away_from_onsets`) and for the ``window`` just after them.
    """
    D = delta_h(out) if delta == "Delta_h" else out[delta]
    va = out["v_ad"]
    away = away_from_onsets(out, window)
    near = np.zeros_like(away)
    idx = onsets(out)
    if idx.size:
        near[idx[0]:] = ~away[idx[0]:]
    res = {}
    for name, m in (("away", away), ("near", near)):
        d, v = D[m], va[m]
        rd = float(np.sqrt(np.mean(d ** 2))) if d.size else math.nan
        res[f"corr_{name}"] = _corr(v, d) if d.size else math.nan
        res[f"nrms_{name}"] = float(np.sqrt(np.mean((v - d) ** 2))) / rd if rd > 0 else math.nan
        res[f"gain_{name}"] = float(v @ d) / float(d @ d) if rd > 0 else math.nan
    return res


def quasi_static_fit(out: dict, design) -> dict:
    """How much of v_ad is a static gain on Êᵀ P B̄ (the learning signal of eq. 66).

    Êᵀ P B̄ is recovered exactly from the bias weight's update, W0+ = λ W0 - g Êᵀ P B̄ (design.py).
    When Γ_W k T is large, W follows -(σ - σ'Vᵀμ) Êᵀ P B̄ / k within a few samples and v_ad is
    nearly a fixed multiple of Êᵀ P B̄: ``gain`` (least squares) and ``r2`` of that fit, and the
    weight time constant ``tau_W_s`` = 1/(Γ_W k).
    """
    W = out["W"]
    lam, g = float(design.params["lambda_W"][0]), float(design.params["g_W"][0])
    rerr = (lam * W[:-1, 0] - W[1:, 0]) / g
    va = out["v_ad"][:-1]
    den = float(rerr @ rerr)
    gain = float(va @ rerr) / den if den > 0 else math.nan
    ss = float(((va - va.mean()) ** 2).sum())
    r2 = 1.0 - float(((va - gain * rerr) ** 2).sum()) / ss if ss > 0 and den > 0 else math.nan
    tau = 1.0 / (design.info["gamma_W"] * design.info["k_sigma"])
    return {"gain": gain, "r2": r2, "tau_W_s": tau}


def diverged(out: dict, y_max: float = math.inf, weight_max: float = 1e3) -> bool:
    """True when the run left the region where the plant's model means anything.

    Any non-finite sample, any sample the controller rejected (a ``Status.REJECTED`` bit: e.g. a
    measurement beyond its guard), |y| above ``y_max`` (none by default; the R-50 study uses
    ``r50.THETA_MAX`` = 90°) or a weight above ``weight_max``. Weight projection (``W_PROJECTED``,
    ``V_PROJECTED``) alone is not divergence.

    Examples
    --------
    >>> from aofc_rt import r50, sim
    >>> out = sim.run(r50.paper_design(), duration=2.0)
    >>> diverged(out), diverged(out, y_max=0.1)       # the 10° step passes 0.1 rad
    (False, True)
    """
    arrays = [out[k] for k in ("y", "delta_cmd", "v_ad", "W", "V")]
    if not all(np.all(np.isfinite(a)) for a in arrays):
        return True
    if np.any(out["status"].astype(np.int64) & Status.REJECTED):
        return True
    return bool(np.max(np.abs(out["y"])) > y_max
                or max(np.max(np.abs(out["W"])), np.max(np.abs(out["V"]))) > weight_max)


def summary(out: dict, design=None, *, pos_limit: float | None = None,
            rate_limit: float | None = None) -> dict:
    """The figures the demo prints, y taken as an angle: in degrees where angles.

    ``limit_fraction`` uses the design's actuator limits or the given ones (:func:`limit_fractions`),
    and is None when the run has no actuator position (a plant without ``delta``).

    Examples
    --------
    >>> from aofc_rt import r50, sim
    >>> design = r50.paper_design()
    >>> s = summary(sim.run(design, duration=2.0), design)
    >>> round(s["rms_e_hedged_deg"], 2), round(s["max_residual_p2p_deg"], 2), s["limit_fraction"]
    (1.71, 12.88, 0.185)
    """
    deg = _DEG
    osc = residual_oscillation(out)
    on_limits = (limit_fraction(out, design, pos_limit=pos_limit, rate_limit=rate_limit)
                 if "delta" in out else None)
    return {
        "rms_e_hedged_deg": rms_tracking_error(out, "y_rm") / deg,
        "rms_e_unhedged_deg": rms_tracking_error(out, "y_rm_unhedged") / deg,
        "residual_p2p_deg": [x / deg for x in osc],
        "max_residual_p2p_deg": max(osc) / deg,
        "limit_fraction": on_limits,
        "max_abs_W": float(np.max(np.abs(out["W"]))),
        "max_abs_V": float(np.max(np.abs(out["V"]))),
    }
