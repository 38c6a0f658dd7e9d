"""The paper's R-50 helicopter pitch example: plant (eq. 68-70), true inversion error (eq. 78), paper design.

The plant and the paper's design only; the study of the example (its cases, claims, maps, report)
is :mod:`aofc_rt.studies.r50`, on top of the library.

:func:`paper_design` records the R-50 :class:`Plant` and :func:`paper_command` in the design's
``info`` (``"plant"``, ``"command"``), so ``aofc_rt.sim.run(r50.paper_design(), ...)`` flies the
R-50 without ``sim`` knowing it.
"""
from __future__ import annotations

import collections
import dataclasses
import math

import numpy as np
import scipy.linalg

from . import design as _design
from .sim import _row_dot

__all__ = ["A", "B", "COEFFICIENTS", "airframe", "Plant", "paper_design", "paper_command", "inversion_error",
           "save_airframe_text", "DEG", "TAU", "T_D", "POS_LIMIT", "RATE_LIMIT", "THETA_MAX", "MAX_DELAY_SUBSTEPS",
           "MAX_SUBSTEPS"]

DEG = math.pi / 180.0

# Eq. 69, x = [u, q, theta, beta, w].
Xu, Xq, Xth, Xb, Xw = -0.0553, 1.413, -32.1731, -19.9033, 0.0039
Mu, Mq, Mb, Mw = 0.2373, -6.9424, 68.2896, 0.002
Bu, Bb = 0.0101, -2.1633
Zu, Zq, Zth, Zb, Zw = -0.0027, -0.0236, -0.2358, -0.1233, -0.5727
Xd, Md, Bd, Zd = 11.2579, -38.6267, -4.2184, 0.0698

A = np.array([
    [Xu, Xq, Xth, Xb, Xw],
    [Mu, Mq, 0.0, Mb, Mw],
    [0.0, 1.0, 0.0, 0.0, 0.0],
    [Bu, -1.0, 0.0, Bb, 0.0],
    [Zu, Zq, Zth, Zb, Zw],
])
B = np.array([Xd, Md, 0.0, Bd, Zd])

#: The coefficients of eq. 69 by name, as in the paper (the airframe's dispersable numbers).
COEFFICIENTS = {"Xu": Xu, "Xq": Xq, "Xth": Xth, "Xb": Xb, "Xw": Xw, "Mu": Mu, "Mq": Mq, "Mb": Mb, "Mw": Mw,
                "Bu": Bu, "Bb": Bb, "Zu": Zu, "Zq": Zq, "Zth": Zth, "Zb": Zb, "Zw": Zw,
                "Xd": Xd, "Md": Md, "Bd": Bd, "Zd": Zd}


def airframe(**coefficients: float) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of eq. 69 with some :data:`COEFFICIENTS` replaced; no arguments: :data:`A`, :data:`B`.

    Examples
    --------
    >>> A1, B1 = airframe(Md=-30.0)
    >>> float(B1[1]), float(A1[1, 1]) == Mq
    (-30.0, True)
    """
    unknown = sorted(set(coefficients) - set(COEFFICIENTS))
    if unknown:
        raise ValueError(f"coefficients: unknown {', '.join(unknown)}; known: {', '.join(COEFFICIENTS)}")
    c = {**COEFFICIENTS, **{k: float(v) for k, v in coefficients.items()}}
    for k, v in c.items():
        if not math.isfinite(v):
            raise ValueError(f"coefficients: {k} must be finite, got {v}")
    a = np.array([
        [c["Xu"], c["Xq"], c["Xth"], c["Xb"], c["Xw"]],
        [c["Mu"], c["Mq"], 0.0, c["Mb"], c["Mw"]],
        [0.0, 1.0, 0.0, 0.0, 0.0],
        [c["Bu"], -1.0, 0.0, c["Bb"], 0.0],
        [c["Zu"], c["Zq"], c["Zth"], c["Zb"], c["Zw"]],
    ])
    return a, np.array([c["Xd"], c["Md"], 0.0, c["Bd"], c["Zd"]])

TAU = 0.04                 # actuator lag [s] (eq. 70)
T_D = 0.03                 # time delay [s]
POS_LIMIT = 7.8 * DEG      # actuator position limit [rad]
RATE_LIMIT = 78.0 * DEG    # actuator rate limit [rad/s]
THETA_MAX = math.pi / 2    # beyond this pitch a run has left the linear model (metrics.diverged)
MAX_DELAY_SUBSTEPS = 4096  # the compiled plant's delay queue (cpp/studies/r50/r50_plant.hpp: kMaxDelay)
MAX_SUBSTEPS = 1000        # and its sub-steps per sample (kMaxSubsteps)


def _rows(M) -> tuple:
    return tuple(tuple(float(v) for v in row) for row in M)


def _affine(M: tuple, x, b: tuple, s: float) -> list[float]:
    """M x + b s: each row summed over the columns in order from 0.0 (``sim``'s row sum), then
    + b_i s, on Python floats one IEEE operation at a time as ``cpp/studies/r50/r50_plant.hpp`` (BLAS's
    ``@`` rounds otherwise)."""
    return [_row_dot(row, x) + bi * s for row, bi in zip(M, b)]


class Plant:
    """The 5-state R-50 pitch model with the actuator of eq. 70 and its limits.

    ``step(delta_cmd)`` holds the command over ``dt`` and integrates on ``substeps`` sub-intervals
    (default 10: 0.5 ms at 200 Hz). The actuator, which does not depend on x, is integrated by RK4
    on each sub-interval with its rate and position limits; the airframe, linear, exactly for the
    actuator position linear over the sub-interval (first-order hold). The delay T_D is a queue of
    whole sub-intervals.

    It is an :class:`aofc_rt.sim.Plant` with every optional member: ``y`` = (θ, q), ``step`` returns
    (θ, q), ``delta`` is the actuator position, ``inversion_error`` the true Δ of eq. 78, and
    ``output_names`` = ("theta", "q") names the columns of ``sim.run``'s output.

    ``coefficients`` replaces some of eq. 69's :data:`COEFFICIENTS` (a dispersed airframe; the
    design keeps the nominal ones). Every sum runs in a fixed order on Python floats, so the
    compiled plant ``cpp/studies/r50/r50_plant.hpp`` (:mod:`aofc_rt.studies.r50.loop`) gives the same bits.

    Examples
    --------
    >>> p = Plant(0.005, coefficients={"Md": -35.0}, T_D=0.04)
    >>> p.n_delay, float(p.B[1]), bool(p.A[1, 1] == Mq)
    (80, -35.0, True)
    """

    output_names = ("theta", "q")

    def __init__(self, dt: float = 0.005, *, substeps: int = 10, tau: float = TAU, T_D: float = T_D,
                 pos_limit: float = POS_LIMIT, rate_limit: float = RATE_LIMIT, x0=None,
                 coefficients: dict | None = None):
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"dt: must be positive and finite, got {dt}")
        if not 1 <= substeps <= MAX_SUBSTEPS:
            raise ValueError(f"substeps: must be in [1, {MAX_SUBSTEPS}], got {substeps}")
        for name, val in (("tau", tau), ("pos_limit", pos_limit), ("rate_limit", rate_limit)):
            if not val > 0:
                raise ValueError(f"{name}: must be positive, got {val}")
        if not T_D >= 0:
            raise ValueError(f"T_D: must be >= 0, got {T_D}")
        self.dt, self.h, self.substeps = dt, dt / substeps, substeps
        self.tau, self.pos_limit, self.rate_limit = tau, pos_limit, rate_limit
        self.n_delay = int(round(T_D / self.h))
        if self.n_delay > MAX_DELAY_SUBSTEPS:
            raise ValueError(f"T_D: at most {MAX_DELAY_SUBSTEPS} sub-steps of {self.h} s, got {T_D}")
        self.T_D = self.n_delay * self.h
        self.coefficients = {k: float(v) for k, v in (coefficients or {}).items()}
        self.A, self.B = airframe(**self.coefficients)
        self._Phi, self._G0, self._G1 = _foh(self.h, self.A, self.B)
        self._rows = _rows(self._Phi), tuple(map(float, self._G0)), tuple(map(float, self._G1))
        self._A_rows, self._B_t = _rows(self.A), tuple(map(float, self.B))
        self.x = np.zeros(5) if x0 is None else np.array(x0, dtype=float).reshape(5)
        self.delta = 0.0
        self._queue = collections.deque([0.0] * self.n_delay)
        self.t = 0.0

    @property
    def y(self) -> tuple[float, float]:
        """Measurements (theta, q)."""
        return float(self.x[2]), float(self.x[1])

    def delayed_command(self, delta_cmd: float) -> float:
        """The command the actuator sees now: delta_cmd T_D ago."""
        return self._queue[0] if self.n_delay else delta_cmd

    def _delta_dot(self, delta: float, dc: float) -> float:
        dd = min(max((dc - delta) / self.tau, -self.rate_limit), self.rate_limit)
        if (delta >= self.pos_limit and dd > 0) or (delta <= -self.pos_limit and dd < 0):
            dd = 0.0
        return dd

    def derivatives(self, delta_cmd: float):
        """(x', delta') now, with delta_cmd the command being issued now."""
        xdot = _affine(self._A_rows, [float(v) for v in self.x], self._B_t, float(self.delta))
        return np.array(xdot), self._delta_dot(self.delta, self.delayed_command(delta_cmd))

    def step(self, delta_cmd: float) -> tuple[float, float]:
        delta_cmd = float(delta_cmd)
        if not math.isfinite(delta_cmd):
            raise ValueError(f"delta_cmd: must be finite, got {delta_cmd}")
        h, f, lim = self.h, self._delta_dot, self.pos_limit
        Phi, G0, G1 = self._rows
        x, d0 = [float(v) for v in self.x], self.delta
        for _ in range(self.substeps):
            if self.n_delay:
                self._queue.append(delta_cmd)
                dc = self._queue.popleft()
            else:
                dc = delta_cmd
            k1 = f(d0, dc)
            k2 = f(d0 + 0.5 * h * k1, dc)
            k3 = f(d0 + 0.5 * h * k2, dc)
            k4 = f(d0 + h * k3, dc)
            d1 = min(max(d0 + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4), -lim), lim)
            x = [xi + g1 * (d1 - d0) for xi, g1 in zip(_affine(Phi, x, G0, d0), G1)]
            d0 = d1
        self.x, self.delta = np.array(x), d0
        self.t += self.dt
        return self.y

    def inversion_error(self, delta_cmd: float, design: _design.Design) -> float:
        """True Δ of eq. 78 now, with ``delta_cmd`` the command being issued now (:func:`inversion_error`)."""
        return inversion_error(self, delta_cmd, design)


def _foh(h: float, a=A, b=B):
    """Exact airframe step over h for an input linear in time (Van Loan's block exponential)."""
    M = np.zeros((7, 7))
    M[:5, :5], M[:5, 5], M[5, 6] = a, b, 1.0 / h
    F = scipy.linalg.expm(M * h)
    return F[:5, :5].copy(), F[:5, 5].copy(), F[:5, 6].copy()


def inversion_error(plant: Plant, delta_cmd: float, design: _design.Design) -> float:
    """True Δ of eq. 78 from the plant's own derivatives at this instant.

    Δ = (1/p) [θ''' - θ'''^ + p (θ'' - θ''^)], θ''^ = M̂q q, θ'''^ = M̂q² q + (M̂δ/τ) δ_cmd (eq. 75).
    """
    p, mq, md, tau = (design.info[k] for k in ("p", "Mq_hat", "Md_hat", "tau_hat"))
    xdot, ddot = plant.derivatives(delta_cmd)
    q = float(plant.x[1])
    a, b = getattr(plant, "A", A), getattr(plant, "B", B)
    th2 = float(xdot[1])                                                       # θ'' = q'
    th3 = _row_dot(_rows(a)[1], [float(v) for v in xdot]) + float(b[1]) * float(ddot)      # θ''' = q''
    return (th3 - (mq * mq * q + (md / tau) * delta_cmd) + p * (th2 - mq * q)) / p


def paper_design(*, rate_hz: float = 200.0, adaptive: bool = True, hedge: bool = True,
                 md_hat_ratio: float = 0.7, mq_hat_ratio: float = 2.0,
                 poles=(-20.0, -8 + 6j, -8 - 6j), omega: float = 10.0, zeta: float = 0.8,
                 n1: int = 5, nn_spacing_s: float = 0.01, n2: int = 5,
                 a_sigma=(2.0, 1.6, 1.2, 0.8, 0.2), gamma_W: float = 50.0, gamma_V: float = 10.0,
                 k_sigma: float = 5.0, q_lyap: float = 1.0, Q=None, bbar_b0: bool = True,
                 mu_scale=None, observer_speed: float = 4.0,
                 act_tau: float = TAU, act_delay_s: float = T_D,
                 act_rate: float = RATE_LIMIT, act_pos: float = POS_LIMIT,
                 y_com_max: float = 60 * DEG, y_max: float = math.pi, q_max: float = 10.0,
                 W_max: float = 20.0, V_max: float = 20.0, nn_fade_s: float = 0.5,
                 adaptation: str = "paper", filter_bandwidths=None, gamma_c: float = 100.0) -> _design.Design:
    """The paper's R-50 design (eq. 71-81) as a discrete :class:`~aofc_rt.design.Design`.

    p, K_P, K_D place the error dynamics (eq. 72) at ``poles``; the reference model is eq. 80;
    M̂δ = md_hat_ratio Mδ, M̂q = mq_hat_ratio Mq; the NN window is ``n1`` with spacing
    ``nn_spacing_s`` rounded to whole samples, at least one (not a positive number: refused as
    ``nn_spacing``); the controller's actuator model has lag ``act_tau`` and delay ``act_delay_s``
    rounded to whole samples (not a number >= 0: refused as ``act_delay``). Guards: commands beyond ±``y_com_max``,
    pitch beyond ±``y_max`` or pitch rate beyond ±``q_max`` [rad/s] are rejected as absurd;
    ‖W‖ <= ``W_max``, ‖V‖ <= ``V_max`` (the paper's run needs under 2). ``adaptation``,
    ``filter_bandwidths`` and ``gamma_c`` go beyond the paper (:func:`aofc_rt.design.make`): for the
    R-50, Δ̂_h = (s²F[q] + p sF[q])/p - F[(M̂δ/(τp)) û + (M̂q(M̂q + p)/p) q].

    ``info`` also holds ``"plant"`` (the class :class:`Plant`, which ``sim.run`` calls as
    ``Plant(dt=design.dt, **plant_kwargs)``) and ``"command"`` (``paper_command()``): the plant and
    command :func:`aofc_rt.sim.run` flies when it is given none.

    Examples
    --------
    >>> d = paper_design()
    >>> d.dt, d.r, d.info["plant"] is Plant
    (0.005, 3, True)
    >>> paper_design(md_hat_ratio=0.4)
    Traceback (most recent call last):
    ...
    ValueError: d_r: |d_r| = 386.267 must exceed half the true |-965.668| (eq. 22-23)
    """
    act_tau = _design._pos("act_tau", act_tau)  # before it divides M̂δ below
    rate_hz = _design._pos("rate_hz", rate_hz)  # before it divides the spacing and delay below
    den = np.real(np.poly(poles))            # s³ + p s² + p K_D s + p K_P
    p = float(den[1])
    K_D, K_P = float(den[2]) / p, float(den[3]) / p
    rm = np.real(np.poly([-2 * omega, *np.roots([1, 2 * zeta * omega, omega ** 2])]))
    mq_hat, md_hat = mq_hat_ratio * Mq, md_hat_ratio * Md
    dt = 1.0 / rate_hz
    # A spacing that is not a positive number becomes 0 (and an act_delay_s that is not a number >= 0,
    # -1): design.make then refuses it, naming the field, instead of a silent default or an OverflowError.
    nn_spacing = max(1, int(round(nn_spacing_s / dt))) if math.isfinite(nn_spacing_s) and nn_spacing_s > 0 else 0
    act_delay = int(round(act_delay_s / dt)) if math.isfinite(act_delay_s) and act_delay_s >= 0 else -1
    return _design.make(
        rate_hz=rate_hz, r=3, b0=p, a=[0.0, 0.0, p],
        inv_c=[1.0, 0.0, 0.0, 0.0], inv_cbar=[[0.0], [1.0], [mq_hat], [mq_hat * mq_hat]],
        d_r=md_hat / act_tau, d_r_true=Md / TAU,
        rm_den=rm[:0:-1], rm_num=2 * omega ** 3,
        C_e=[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], d_c=[K_P, K_D],
        q_lyap=q_lyap, Q=Q, observer_speed=observer_speed, bbar_b0=bbar_b0,
        n1=n1, n2=n2, nn_spacing=nn_spacing, a_sigma=a_sigma, gamma_W=gamma_W, gamma_V=gamma_V, k_sigma=k_sigma,
        mu_scale=mu_scale, act_tau=act_tau, act_delay=act_delay, act_rate=act_rate, act_pos=act_pos,
        adaptive=adaptive, hedge=hedge, y_com_max=y_com_max, y_max=y_max, ybar_max=[q_max],
        W_max=W_max, V_max=V_max, nn_fade_s=nn_fade_s,
        adaptation=adaptation, filter_bandwidths=filter_bandwidths, gamma_c=gamma_c,
        info={"p": p, "K_P": K_P, "K_D": K_D, "omega": omega, "zeta": zeta,
              "Mq_hat": mq_hat, "Md_hat": md_hat, "tau_hat": act_tau, "rate_hz": rate_hz,
              "plant": Plant, "command": paper_command()})


@dataclasses.dataclass(frozen=True)
class _StepCommand:
    """+amplitude, 0, -amplitude, 0 from ``t_on``, each held ``hold`` s (a class, so designs pickle)."""

    amplitude: float
    t_on: float
    hold: float

    def __call__(self, t: float) -> float:
        k = int((t - self.t_on) // self.hold) if t >= self.t_on else -1
        return (self.amplitude, 0.0, -self.amplitude, 0.0)[k] if 0 <= k < 4 else 0.0

    def samples(self, t: np.ndarray) -> np.ndarray:
        """``[self(x) for x in t]`` at once: the same arithmetic (NumPy's // is Python's)."""
        t = np.asarray(t, dtype=float)
        k = np.where(t >= self.t_on, np.floor_divide(t - self.t_on, self.hold), -1.0)
        levels = np.array([self.amplitude, 0.0, -self.amplitude, 0.0])
        inside = (k >= 0) & (k < 4)
        return np.where(inside, levels[np.where(inside, k, 0).astype(np.int64)], 0.0)


def paper_command(amplitude: float = 10 * DEG, t_on: float = 1.0, hold: float = 3.0):
    """The paper's command: positive, zero and negative pitch steps of ``amplitude`` [rad].

    Returns ``command(t) -> y_com``: 0 until ``t_on``, then +amplitude, 0, -amplitude, 0, each held
    ``hold`` seconds, then 0.
    """
    return _StepCommand(amplitude, t_on, hold)


def save_airframe_text(path, dt: float = 0.005) -> None:
    """The airframe as x+ = Φ x + Γ δ (ZOH at dt) and the actuator per sample, for C++ programs.

    Format: ``r50-airframe`` then Φ row-major, Γ, then lag factor, rate limit × dt, position limit,
    delay [samples]: what ``tests/cpp/soak.cpp`` reads.
    """
    Phi, Gam = _design.zoh(A, B[:, None], dt)
    vals = [*Phi.ravel(), *Gam.ravel(), -math.expm1(-dt / TAU), RATE_LIMIT * dt, POS_LIMIT]
    with open(path, "w", encoding="ascii") as f:
        f.write("r50-airframe\n" + " ".join(repr(float(v)) for v in vals) + f" {int(round(T_D / dt))}\n")
