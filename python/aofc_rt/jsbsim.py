"""Fly JSBSim aircraft: a :class:`aofc_rt.sim.Plant` around ``jsbsim.FGFDMExec`` and a design for it.

JSBSim (PyPI ``jsbsim``, the optional extra ``aofc_rt[jsbsim]``) is a flight dynamics model nobody
here wrote. :class:`Plant` trims an aircraft of the wheel at an airspeed and altitude and flies its
pitch axis: the controller's command u is the elevator deflection from trim [rad], which passes an
actuator (delay, first-order lag, rate and position limits) written here and reaches the surface
through the aircraft's own control-system input; the controller measures y = θ − θ_trim and
ȳ = [q]. :func:`identify` takes JSBSim's own linearisation of the trimmed aircraft
(``jsbsim.FGLinearization``) and checks it against the nonlinear FDM on a small doublet;
:func:`design` turns it, with the actuator, into a :class:`~aofc_rt.design.Design` through
:func:`aofc_rt.design.from_state_space` and :func:`aofc_rt.design.make`.

``python -m aofc_rt.jsbsim [OUT]`` flies the scenarios (:mod:`aofc_rt.jsbsim` ``scenarios``) and
writes the figures and the metrics table.
"""
from __future__ import annotations

import collections
import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import scipy.signal

from . import design as _design

__all__ = ["Plant", "Airframe", "AIRFRAMES", "Model", "identify", "design", "DEG", "doublet", "steps", "CASES",
           "DESIGNS", "scenario_command", "evaluate", "study", "main"]

DEG = math.pi / 180.0


@dataclasses.dataclass(frozen=True)
class Airframe:
    """How the pitch axis of one JSBSim aircraft is driven at its surface, and its actuator defaults.

    The plant writes ``cmd_prop`` so that the aircraft's pitch channel, a static map from
    ``cmd_prop + trim_prop`` (clipped to ``norm_range``) to ``pos_prop``, puts the surface where
    the actuator is: ``pos = k_pos * n`` for n >= 0, ``k_neg * n`` below [rad per unit].
    ``setup`` are properties set before the trim (the F-16: its FBW pitch law bypassed).
    The actuator defaults (``tau`` [s], ``delay`` [s], ``rate`` [rad/s]) are choices stated in
    ``docs/jsbsim.md``; the position limits are the surface's travel.
    """

    k_pos: float
    k_neg: float
    norm_range: tuple[float, float] = (-1.0, 1.0)
    tau: float = 0.05
    delay: float = 0.02
    rate: float = 40 * DEG
    cmd_prop: str = "fcs/elevator-cmd-norm"
    trim_prop: str = "fcs/pitch-trim-cmd-norm"
    pos_prop: str = "fcs/elevator-pos-rad"
    setup: Mapping[str, float] = dataclasses.field(default_factory=dict)

    def position(self, n: float) -> float:
        """Surface position [rad] for the channel's summed normalised input n."""
        return n * (self.k_pos if n >= 0 else self.k_neg)

    def normalised(self, pos: float) -> float:
        """The summed normalised input that puts the surface at ``pos`` [rad] (inverse of :meth:`position`)."""
        return pos / (self.k_pos if pos >= 0 else self.k_neg)

    def slope(self, n: float) -> float:
        """d position / d n at n (the side of zero n is on)."""
        return self.k_pos if n >= 0 else self.k_neg


_GA = (23 * 0.01745, 28 * 0.01745)  # k_pos, k_neg: aerosurface_scale, gain 0.01745, range -28 … 23 deg
#: The aircraft whose pitch channel the plant knows how to drive at the surface.
AIRFRAMES: dict[str, Airframe] = {
    # An electromechanical autopilot servo on a cable-driven elevator.
    "c172p": Airframe(*_GA),
    "c182": Airframe(*_GA),
    # fcs/fbw-override = 1 takes the FBW pitch law out: the stick sum goes to the surface
    # (through a 0.3 s full-travel kinematic that our slower actuator never reaches).
    # Actuator of the F-16 model in Stevens & Lewis: 20.2 rad/s lag, 60 deg/s.
    "f16": Airframe(k_pos=0.436, k_neg=0.436, norm_range=(-1.0, 0.44), tau=1 / 20.2, delay=0.01, rate=60 * DEG,
                    setup={"fcs/fbw-override": 1.0}),
}


def _jsbsim():
    try:
        import jsbsim
    except ImportError as exc:  # the optional extra
        raise ImportError("aofc_rt.jsbsim needs JSBSim: pip install 'aofc_rt[jsbsim]'") from exc
    return jsbsim


def _silence(jsb) -> None:
    """JSBSim writes its banner and trim diagnostics to stdout; the trim's outcome is ours to report."""
    if getattr(_silence, "done", False):
        return

    class _Quiet(jsb.FGLogger):
        def set_level(self, level):
            pass

        def file_location(self, filename, line):
            pass

        def message(self, message):
            pass

        def format(self, format):
            pass

        def flush(self):
            pass

    try:
        jsb.set_logger(_Quiet())
    except (AttributeError, TypeError):
        pass
    _silence.done = True  # type: ignore[attr-defined]  # once per process


class Plant:
    """A JSBSim aircraft trimmed in level flight, flown in pitch: an :class:`aofc_rt.sim.Plant`.

    Parameters
    ----------
    aircraft : str
        A name of :data:`AIRFRAMES` (an aircraft of the JSBSim wheel whose pitch channel is known).
    rate_hz : float
        The controller's rate; ``dt = 1 / rate_hz``.
    airspeed_kt, altitude_ft : float
        The trim condition (calibrated airspeed, altitude above sea level), level flight.
    fdm_rate_hz : float
        The FDM's rate, rounded to a whole number ``substeps`` of FDM steps per controller sample.
    tau, delay, rate : float, optional
        Actuator lag [s], transport delay [s] (whole FDM steps) and rate limit [rad/s]; the
        airframe's defaults when None.
    pos_min, pos_max : float, optional
        Absolute surface limits [rad]; the surface's travel when None.
    effectiveness : float
        The airframe sees trim + effectiveness × (actuator − trim): a surface that lost authority.
    cg_shift_in : float
        The c.g. moved aft [in] (forward if negative) before the trim, by moving the heaviest point
        mass (JSBSim's structural x points aft).
    delay_factor : float
        Multiplies the actuator delay.

    Notes
    -----
    u is the surface deflection from trim [rad]; y = θ − θ_trim [rad], ȳ = [q] [rad/s], taken at
    the end of each sample from the FDM, which steps ``substeps`` times per sample. A non-finite
    state of the FDM reaches the controller as it is (the controller rejects it as a bad sample).
    ``delta`` is the actuator position (deflection from trim, before ``effectiveness``). There is
    no ``inversion_error``: JSBSim gives q̇ but not q̈, and Δ needs θ''' (r = 3).
    """

    output_names = ("theta", "q")

    def __init__(self, aircraft: str = "c172p", *, rate_hz: float = 100.0, airspeed_kt: float = 100.0,
                 altitude_ft: float = 5000.0, fdm_rate_hz: float = 500.0, tau: float | None = None,
                 delay: float | None = None, rate: float | None = None, pos_min: float | None = None,
                 pos_max: float | None = None, effectiveness: float = 1.0, cg_shift_in: float = 0.0,
                 delay_factor: float = 1.0):
        if aircraft not in AIRFRAMES:
            raise ValueError(f"aircraft: must be one of {sorted(AIRFRAMES)}, got {aircraft!r}")
        af = AIRFRAMES[aircraft]
        tau = af.tau if tau is None else tau
        delay = af.delay if delay is None else delay
        rate = af.rate if rate is None else rate
        for name, val in (("rate_hz", rate_hz), ("fdm_rate_hz", fdm_rate_hz), ("airspeed_kt", airspeed_kt),
                          ("tau", tau), ("rate", rate), ("effectiveness", effectiveness),
                          ("delay_factor", delay_factor)):
            if not (math.isfinite(val) and val > 0):
                raise ValueError(f"{name}: must be positive and finite, got {val}")
        for name, val in (("altitude_ft", altitude_ft), ("delay", delay), ("cg_shift_in", cg_shift_in)):
            if not math.isfinite(val) or (name == "delay" and val < 0):
                raise ValueError(f"{name}: must be finite{' and >= 0' if name == 'delay' else ''}, got {val}")
        self.aircraft, self.airframe = aircraft, af
        self._args = dict(aircraft=aircraft, rate_hz=rate_hz, airspeed_kt=airspeed_kt, altitude_ft=altitude_ft,
                          fdm_rate_hz=fdm_rate_hz, tau=tau, delay=delay, rate=rate, pos_min=pos_min,
                          pos_max=pos_max)
        self.dt = 1.0 / rate_hz
        self.substeps = max(1, int(round(fdm_rate_hz / rate_hz)))
        self.h = self.dt / self.substeps
        self.airspeed_kt, self.altitude_ft = float(airspeed_kt), float(altitude_ft)
        self.tau, self.rate = float(tau), float(rate)
        self.effectiveness, self.cg_shift_in, self.delay_factor = float(effectiveness), float(cg_shift_in), \
            float(delay_factor)
        self.n_delay = int(round(delay * delay_factor / self.h))
        self.delay = self.n_delay * self.h
        #: The delay without ``delay_factor`` [s], whole FDM steps: what a design is told.
        self.nominal_delay = int(round(delay / self.h)) * self.h
        self._alpha = -math.expm1(-self.h / self.tau)
        self.fdm = self._trimmed_fdm()
        f = self.fdm
        self.theta_trim = f["attitude/theta-rad"]
        self.trim_norm = f[af.cmd_prop] + f[af.trim_prop]
        self.delta_trim = af.position(self.trim_norm)
        lo = af.position(af.norm_range[0]) if pos_min is None else float(pos_min)
        hi = af.position(af.norm_range[1]) if pos_max is None else float(pos_max)
        if not (af.position(af.norm_range[0]) <= lo < self.delta_trim < hi <= af.position(af.norm_range[1])):
            raise ValueError(f"pos_min, pos_max: must bracket the trim deflection {self.delta_trim:.4g} rad within "
                             f"the surface's travel, got {lo:.4g}, {hi:.4g}")
        #: Position limits of the deflection from trim [rad] (u's units).
        self.pos_limits = (lo - self.delta_trim, hi - self.delta_trim)
        #: The surface's symmetric margin about trim: the design's actuator position limit.
        self.pos_limit = min(-self.pos_limits[0], self.pos_limits[1])
        f[af.trim_prop] = 0.0  # the plant writes the whole channel input from here on
        self.delta = 0.0
        self._queue = collections.deque([0.0] * self.n_delay)
        self.t = 0.0
        self._write(0.0)

    def _trimmed_fdm(self):
        jsb = _jsbsim()
        _silence(jsb)
        f = jsb.FGFDMExec(jsb.get_default_root_dir())
        f.set_debug_level(0)
        f.disable_output()
        if not f.load_model(self.aircraft):
            raise ValueError(f"aircraft: JSBSim could not load {self.aircraft!r}")
        f.set_dt(self.h)
        for prop, val in self.airframe.setup.items():
            f[prop] = val
        if self.cg_shift_in:
            # Move the heaviest point mass: the c.g. moves by its weight share of the shift.
            pm, n = f.get_property_manager(), 0
            while n < 256 and pm.hasNode(f"inertia/pointmass-weight-lbs[{n}]"):
                n += 1
            weights = [f[f"inertia/pointmass-weight-lbs[{i}]"] for i in range(n)]
            if not weights or max(weights) <= 0:
                raise ValueError(f"cg_shift_in: {self.aircraft} has no point mass to move")
            i = int(np.argmax(weights))
            f.run_ic()
            total = f["inertia/weight-lbs"]
            key = f"inertia/pointmass-location-X-inches[{i}]"
            f[key] = f[key] + self.cg_shift_in * total / weights[i]
        f["ic/h-sl-ft"] = self.altitude_ft
        f["ic/vc-kts"] = self.airspeed_kt
        f["ic/gamma-deg"] = 0.0
        f["ic/psi-true-deg"] = 0.0
        f.run_ic()
        f["propulsion/set-running"] = -1
        try:
            f["simulation/do_simple_trim"] = 1
        except jsb.TrimFailureError as exc:
            raise ValueError(f"airspeed_kt, altitude_ft: {self.aircraft} cannot be trimmed in level flight at "
                             f"{self.airspeed_kt:g} kt, {self.altitude_ft:g} ft ({exc})") from None
        if not all(math.isfinite(f[p]) for p in ("attitude/theta-rad", "velocities/q-rad_sec")):
            raise ValueError(f"airspeed_kt, altitude_ft: the trim of {self.aircraft} is not finite")
        return f

    def nominal(self) -> Plant:
        """A fresh plant of the same aircraft, condition and actuator, without the degradations."""
        return Plant(**self._args)  # type: ignore[arg-type]  # the arguments this plant was made with

    @property
    def y(self) -> tuple[float, list[float]]:
        """(θ − θ_trim, [q]) now."""
        f = self.fdm
        return f["attitude/theta-rad"] - self.theta_trim, [f["velocities/q-rad_sec"]]

    def _write(self, delta: float) -> None:
        af = self.airframe
        pos = self.delta_trim + self.effectiveness * delta
        self.fdm[af.cmd_prop] = af.normalised(pos)

    def step(self, u: float) -> tuple[float, list[float]]:
        """Hold the command u (deflection from trim [rad]) over dt; (θ − θ_trim, [q]) at the end."""
        u = float(u)
        if not math.isfinite(u):
            raise ValueError(f"u: must be finite, got {u}")
        lo, hi = self.pos_limits
        rate_h, alpha, d = self.rate * self.h, self._alpha, self.delta
        for _ in range(self.substeps):
            if self.n_delay:
                self._queue.append(u)
                dc = self._queue.popleft()
            else:
                dc = u
            # Lag solved exactly over the FDM step, then the rate and position limits.
            d = min(max(d + min(max(alpha * (dc - d), -rate_h), rate_h), lo), hi)
            self._write(d)
            self.fdm.run()
        self.delta = d
        self.t += self.dt
        return self.y

    def surface(self) -> float:
        """The surface position the FDM flies now, from trim [rad] (``pos_prop`` − trim)."""
        return self.fdm[self.airframe.pos_prop] - self.delta_trim


# ---- identification


@dataclasses.dataclass(frozen=True)
class Model:
    """The identified pitch model of a trimmed aircraft.

    ``airframe``: x = [V_t ft/s, α, θ, q] deviations from trim, u = surface deflection [rad],
    outputs [θ, q] (JSBSim's linearisation, longitudinal block); ``with_actuator``: the same with
    the actuator lag appended (x = [..., δ], u = δ_cmd), which :func:`design` inverts.
    ``fit``: the doublet check, from :func:`identify`.
    """

    airframe: scipy.signal.StateSpace
    with_actuator: scipy.signal.StateSpace
    fit: Mapping[str, Any]
    trim: Mapping[str, float]


_LONG = ("Vt", "Alpha", "Theta", "Q")


def _linearise(plant: Plant) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the longitudinal block [V_t, α, θ, q] from JSBSim's linearisation, B per rad of surface."""
    jsb = _jsbsim()
    lin = jsb.FGLinearization(plant.fdm)
    names, unames = list(lin.x_names), list(lin.u_names)
    ix = [names.index(n) for n in _LONG]
    A = np.asarray(lin.system_matrix)[np.ix_(ix, ix)].copy()
    # θ' = q cos φ − r sin φ is kinematics, exactly q at φ = 0 (the trim); the finite differences give 1 − 2e-7.
    A[2] = [0.0, 0.0, 0.0, 1.0]
    # JSBSim perturbs the normalised stick input; the channel turns it into the surface at this slope.
    b = np.asarray(lin.input_matrix)[ix, unames.index("DeCmd")] / plant.airframe.slope(plant.trim_norm)
    return A.copy(), b.copy()


def doublet(amplitude: float, t_on: float, width: float) -> Callable[[float], float]:
    """+amplitude over [t_on, t_on + width), -amplitude over the next width, 0 otherwise."""
    return _Pulses(((t_on, amplitude), (t_on + width, -amplitude), (t_on + 2 * width, 0.0)))


def steps(levels: Sequence[tuple[float, float]]) -> Callable[[float], float]:
    """Piecewise constant: 0 before the first time, then each (time, level) from its time on."""
    return _Pulses(tuple((float(t), float(v)) for t, v in levels))


@dataclasses.dataclass(frozen=True)
class _Pulses:
    """A piecewise-constant signal (a class, so that designs holding one pickle)."""

    points: tuple[tuple[float, float], ...]

    def __call__(self, t: float) -> float:
        v = 0.0
        for t0, level in self.points:
            if t >= t0:
                v = level
        return v


def identify(plant: Plant, *, doublet_deg: float = 1.0, width: float = 1.0, duration: float = 4.0) -> Model:
    """The pitch model of ``plant``'s nominal aircraft: JSBSim's linearisation, checked on a doublet.

    The linearisation runs on :meth:`Plant.nominal` (it perturbs the FDM), so ``plant`` is left as
    it was and its degradations stay unknown to the model. The check flies a surface doublet of
    ±``doublet_deg`` (``width`` s each, from 0.5 s) on another nominal twin, at the surface
    (no actuator), and compares θ and q with the linear model's response: ``fit["nrmse_theta"]``,
    ``fit["nrmse_q"]`` are RMS(FDM − model) / RMS(FDM) over ``duration`` s.
    """
    twin = plant.nominal()
    A, b = _linearise(twin)
    C = np.zeros((2, 4))
    C[0, 2] = C[1, 3] = 1.0
    airframe = scipy.signal.StateSpace(A, b[:, None], C, np.zeros((2, 1)))
    tau = twin.tau
    Aa = np.zeros((5, 5))
    Aa[:4, :4], Aa[:4, 4], Aa[4, 4] = A, b, -1.0 / tau
    Ba = np.zeros((5, 1))
    Ba[4, 0] = 1.0 / tau
    Ca = np.zeros((2, 5))
    Ca[:, :4] = C
    with_act = scipy.signal.StateSpace(Aa, Ba, Ca, np.zeros((2, 1)))

    # The doublet on the nonlinear FDM, the surface moved directly (held over each FDM step).
    check = plant.nominal()
    cmd = doublet(doublet_deg * DEG, 0.5, width)
    n = int(round(duration / check.h))
    t = np.arange(n + 1) * check.h
    u = np.array([cmd(tk) for tk in t])
    meas = np.empty((n + 1, 2))
    meas[0] = check.y[0], check.y[1][0]
    for k in range(n):
        check._write(u[k])
        check.fdm.run()
        meas[k + 1] = check.y[0], check.y[1][0]
    Phi, Gam = _design.zoh(A, b[:, None], check.h)
    x, pred = np.zeros(4), np.empty((n + 1, 2))
    for k in range(n + 1):
        pred[k] = x[2], x[3]
        x = Phi @ x + Gam[:, 0] * u[k]
    err = meas - pred
    nrmse = np.sqrt(np.mean(err ** 2, axis=0)) / np.sqrt(np.mean(meas ** 2, axis=0))
    sp = np.linalg.eigvals(A)
    fit = {"source": "jsbsim.FGLinearization (Vt, Alpha, Theta, Q; per rad of surface)",
           "doublet_deg": doublet_deg, "width_s": width, "duration_s": duration,
           "nrmse_theta": float(nrmse[0]), "nrmse_q": float(nrmse[1]),
           "eig": sp, "M_delta": float(b[3]), "t": t, "fdm": meas, "model": pred}
    trim = {"theta_rad": twin.theta_trim, "delta_rad": twin.delta_trim,
            "alpha_rad": twin.fdm["aero/alpha-rad"], "vt_fps": twin.fdm["velocities/vt-fps"]}
    return Model(airframe=airframe, with_actuator=with_act, fit=fit, trim=trim)


# ---- design

#: Closed-loop choices per airframe where the defaults do not fit: reference model ω [rad/s].
_OMEGA = {"c172p": 3.0, "c182": 3.0, "f16": 5.0}


def design(plant: Plant, adaptive: bool = True, hedge: bool = True, *, model: Model | None = None,
           omega: float | None = None, zeta: float = 0.8, pole_ratio: float = 2.0,
           n1: int = 5, nn_spacing_s: float = 0.02, n2: int = 5,
           a_sigma: Sequence[float] = (2.0, 1.6, 1.2, 0.8, 0.2), gamma_W: float = 50.0, gamma_V: float = 10.0,
           k_sigma: float = 5.0, q_lyap: float = 1.0, observer_speed: float = 4.0, horizon_s: float = 2.0,
           integral: bool = True,
           y_com_max: float = 30 * DEG, y_max: float = math.pi / 2, q_max: float = 5.0,
           W_max: float = 20.0, V_max: float = 20.0, **overrides) -> _design.Design:
    """A design for ``plant`` from its identified model (:func:`identify`), by the project's tools.

    The model with the actuator lag goes through :func:`aofc_rt.design.from_state_space` (relative
    degree, control effectiveness and the inversion model from θ and q), then
    :func:`aofc_rt.design.make` with the paper's structure (eq. 71-81): desired dynamics
    a = [0, 0, p], b0 = p, the error poles (−``pole_ratio`` ω, ω (−0.8 ± 0.6j)) placed by p, K_P,
    K_D, a third-order reference model of bandwidth ``omega`` and damping ``zeta``, the plant's
    actuator (lag, delay in whole samples, rate limit, the surface's margin about trim) as the
    hedge's model. ``overrides`` go to ``make`` last. ``info`` records the model, ``"plant"`` (a
    factory for a nominal twin) and the identified numbers.
    """
    model = identify(plant) if model is None else model
    omega = _OMEGA.get(plant.aircraft, 3.0) if omega is None else float(omega)
    inv = _design.from_state_space(model.with_actuator, horizon_s=horizon_s)
    if inv["r"] != 3:
        raise ValueError(f"model: relative degree {inv['r']}, the design expects 3 (elevator, lag, θ)")
    poles = [-pole_ratio * omega, omega * (-0.8 + 0.6j), omega * (-0.8 - 0.6j)]
    comp: dict[str, Any] = {}
    if integral:
        # e''' + p e'' + p (K_D e' + K_P e + K_I ∫e) = 0: a fourth pole at -omega/2. The core's r = 3
        # instantiation with a compensator has two states: the second, a first-order filter of e at
        # -pole_ratio omega, is not used (c_c = 0) and only costs a pole.
        poles.append(-0.5 * omega)
    den = np.real(np.poly(poles))
    p = float(den[1])
    K_D, K_P = float(den[2]) / p, float(den[3]) / p
    if integral:
        K_I = float(den[4]) / p
        comp = dict(A_c=[[0.0, 0.0], [0.0, -pole_ratio * omega]], B_c=[[1.0, 0.0], [1.0, 0.0]], c_c=[K_I, 0.0])
        n2 = 6 if n2 == 5 else n2
        a_sigma = (*a_sigma, 0.4) if len(a_sigma) == 5 else a_sigma
    rm = np.real(np.poly([-2 * omega, *np.roots([1, 2 * zeta * omega, omega ** 2])]))
    dt = plant.dt
    args: dict[str, Any] = dict(
        rate_hz=1.0 / dt, r=3, b0=p, a=[0.0, 0.0, p], inv_c=inv["inv_c"], inv_cbar=inv["inv_cbar"],
        d_r=inv["d_r"], rm_den=rm[:0:-1], rm_num=2 * omega ** 3, C_e=inv["C_e"], d_c=[K_P, K_D],
        q_lyap=q_lyap, observer_speed=observer_speed,
        n1=n1, n2=n2, nn_spacing=max(1, int(round(nn_spacing_s / dt))), a_sigma=a_sigma, gamma_W=gamma_W,
        gamma_V=gamma_V, k_sigma=k_sigma, act_tau=plant.tau,
        act_delay=int(round(plant.nominal_delay / dt)), act_rate=plant.rate, act_pos=plant.pos_limit,
        adaptive=adaptive, hedge=hedge, y_com_max=y_com_max, y_max=y_max, ybar_max=[q_max],
        W_max=W_max, V_max=V_max, **comp)
    args.update(overrides)
    info = {"p": p, "K_P": K_P, "K_D": K_D, "omega": omega, "zeta": zeta, "model": model,
            "inversion": inv, "aircraft": plant.aircraft, "plant": _Twin(plant._args)}
    info.update(args.pop("info", None) or {})
    return _design.make(**args, info=info)


@dataclasses.dataclass(frozen=True)
class _Twin:
    """``sim.run``'s default plant for a design: a nominal twin, ``factory(dt=..., **overrides)``."""

    args: Mapping[str, Any]

    def __call__(self, dt: float, **kw) -> Plant:
        args = {**self.args, **kw}
        args["rate_hz"] = 1.0 / dt
        return Plant(**args)


# ---- scenarios

#: The cases: plant keyword arguments the design does not know.
CASES: dict[str, dict[str, float]] = {"nominal": {}, "effectiveness -50 %": {"effectiveness": 0.5},
                                      "c.g. 3 in aft": {"cg_shift_in": 3.0}, "delay x2": {"delay_factor": 2.0}}
#: The designs: (adaptive, hedge).
DESIGNS: dict[str, tuple[bool, bool]] = {"linear": (False, False), "linear + hedge": (False, True),
                                         "NN": (True, False), "NN + hedge": (True, True)}


def scenario_command(amplitude: float = 5 * DEG) -> Callable[[float], float]:
    """Pitch-attitude steps +amplitude, 0, -amplitude from 2 s, 6 s each, then a doublet (26-28 s)."""
    a = amplitude
    return steps([(2, a), (8, 0.0), (14, -a), (20, 0.0), (26, a), (27, -a), (28, 0.0)])


def evaluate(out: dict, dsg: _design.Design, amplitude: float) -> dict:
    """The study's numbers for one run (angles in degrees; fractions of the step where stated)."""
    from . import metrics
    res: dict[str, Any] = {"diverged": bool(metrics.diverged(out, y_max=math.pi / 2))}
    if res["diverged"]:
        return res
    away = metrics.away_from_onsets(out)
    osc = metrics.residual_oscillation(out)[1:4]   # the holds after the three steps (not the doublet's)
    res.update({
        "rms_e_hedged_away_deg": metrics.rms_tracking_error(out, "y_rm", away) / DEG,
        "rms_e_command_deg": float(np.sqrt(np.mean((out["y_com"] - out["y"]) ** 2))) / DEG,
        "max_residual_p2p_frac": max(osc) / amplitude,
        "limit_fraction": metrics.limit_fraction(out, dsg),
        "max_overshoot": max(s["theta"]["overshoot"] for s in metrics.step_responses(out)[:3]),
    })
    return res


def study(aircraft: str = "c172p", *, duration: float = 30.0, amplitude: float = 5 * DEG,
          backend: str = "cpp", **plant_kw) -> tuple[Model, dict]:
    """Every case × design on ``aircraft``: {(case, design): (design, run, numbers)}."""
    from . import sim
    nominal = Plant(aircraft, **plant_kw)
    model = identify(nominal)
    cmd = scenario_command(amplitude)
    runs = {}
    for dname, (ad, hd) in DESIGNS.items():
        dsg = design(nominal, adaptive=ad, hedge=hd, model=model)
        for cname, kw in CASES.items():
            out = sim.run(dsg, backend=backend, duration=duration, command=cmd,
                          plant=Plant(aircraft, **plant_kw, **kw))
            runs[(cname, dname)] = (dsg, out, evaluate(out, dsg, amplitude))
    return model, runs


def _table(aircraft: str, model: Model, runs: dict) -> str:
    f = model.fit
    lines = [f"### {aircraft}", "",
             f"Model: {f['source']}; on a ±{f['doublet_deg']:g}° surface doublet NRMSE θ {f['nrmse_theta']:.4f}, "
             f"q {f['nrmse_q']:.4f}; poles {', '.join(f'{z:.3g}' for z in f['eig'])}; Mδ {f['M_delta']:.4g} /s².", "",
             "| case | design | RMS(y_rm − θ) away [°] | RMS(y_com − θ) [°] | max residual p2p / step | on a limit "
             "| max overshoot |", "|---|---|---|---|---|---|---|"]
    for (cname, dname), (_, _, r) in runs.items():
        if r["diverged"]:
            lines.append(f"| {cname} | {dname} | diverged | | | | |")
            continue
        lines.append(f"| {cname} | {dname} | {r['rms_e_hedged_away_deg']:.3f} | {r['rms_e_command_deg']:.3f} | "
                     f"{r['max_residual_p2p_frac']:.3f} | {r['limit_fraction']:.3f} | {r['max_overshoot']:.2f} |")
    return "\n".join(lines) + "\n"


def _figures(aircraft: str, runs: dict, out_dir) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = []
    for cname in CASES:
        fig, ax = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
        for dname in ("linear + hedge", "NN + hedge"):
            _, out, _ = runs[(cname, dname)]
            ax[0].plot(out["t"], out["y"] / DEG, label=f"θ − θ_trim, {dname}")
            ax[1].plot(out["t"], out["delta"] / DEG, label=f"δ, {dname}")
            ax[2].plot(out["t"], out["v_ad"], label=f"v_ad, {dname}")
        _, out, _ = runs[(cname, "NN + hedge")]
        ax[0].plot(out["t"], out["y_com"] / DEG, "k:", label="command")
        ax[0].plot(out["t"], out["y_rm"] / DEG, "k--", lw=0.8, label="y_rm (hedged, NN)")
        ax[0].set_ylabel("deg")
        ax[1].set_ylabel("deg")
        ax[2].set_xlabel("t [s]")
        for a in ax:
            a.legend(fontsize=7)
            a.grid(True, lw=0.3)
        fig.suptitle(f"{aircraft}, {cname}")
        name = f"jsbsim_{aircraft}_{cname.split()[0].replace('.', '')}.png"
        fig.savefig(f"{out_dir}/{name}", dpi=90)
        plt.close(fig)
        names.append(name)
    return names


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m aofc_rt.jsbsim [OUT]``: the scenarios on each airframe, figures and ``metrics.md`` in OUT."""
    import argparse
    import pathlib
    ap = argparse.ArgumentParser(prog="python -m aofc_rt.jsbsim", description=main.__doc__)
    ap.add_argument("out", nargs="?", default="jsbsim_out")
    ap.add_argument("--aircraft", nargs="*", default=["c172p", "f16"])
    args = ap.parse_args(argv)
    out_dir = pathlib.Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    conditions: dict[str, dict[str, Any]] = {"c172p": dict(airspeed_kt=100, altitude_ft=5000),
                                             "f16": dict(airspeed_kt=400, altitude_ft=10000)}
    text = ["# JSBSim scenarios (python -m aofc_rt.jsbsim)", ""]
    for ac in args.aircraft:
        model, runs = study(ac, **conditions.get(ac, {}))
        text.append(_table(ac, model, runs))
        try:
            figs = _figures(ac, runs, out_dir)
        except ImportError:
            figs = []
        text += [f"![{n}]({n})" for n in figs] + [""]
    (out_dir / "metrics.md").write_text("\n".join(text), encoding="utf-8")
    print("\n".join(text))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
