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

The adapter only: the comparison study on these aircraft (scenarios, tables, figures, ``python -m
aofc_rt.studies.jsbsim``) is :mod:`aofc_rt.studies.jsbsim`.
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
from . import sim

__all__ = ["Plant", "Airframe", "AIRFRAMES", "Model", "METHODS", "identify", "input_3211", "design", "actuator",
           "OMEGA_PER_ACTUATOR", "DEG", "doublet", "steps"]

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
    #: :func:`identify`'s default method and input (amplitude [deg], doublet width [s]).
    model: str = "linearisation"
    ident_deg: float = 1.0
    ident_width: float = 1.0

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
    # Actuator of the F-16 model in Stevens & Lewis: 20.2 rad/s lag, 60 deg/s. Identified on ±0.5°, 0.5 s,
    # which keeps α within about 1° of trim: its aero tables break every 5° of α (docs/jsbsim.md).
    "f16": Airframe(k_pos=0.436, k_neg=0.436, norm_range=(-1.0, 0.44), tau=1 / 20.2, delay=0.01, rate=60 * DEG,
                    setup={"fcs/fbw-override": 1.0}, model="fit", ident_deg=0.5, ident_width=0.5),
    # A slow business jet: its "Elevator Control" aerosurface_scale maps ±1 to ±0.35 rad; the default
    # servo (the study's slow jet, docs/design-recipe.md).
    "global5000": Airframe(k_pos=0.35, k_neg=0.35),
}


def _jsbsim():
    try:
        import jsbsim
    except ImportError as exc:  # the optional extra
        raise ImportError("aofc_rt.jsbsim needs JSBSim: pip install 'aofc_rt[jsbsim]'") from exc
    return jsbsim


def _root_dir(jsb) -> str:
    """The wheel's data folder (aircraft/, engine/, systems/).

    ``get_default_root_dir`` searches only the interpreter's own site folders, so it fails when the
    package is reached through a ``.pth`` or ``PYTHONPATH``; the wheel keeps the data beside its module.
    """
    try:
        return jsb.get_default_root_dir()
    except OSError:
        import os
        return os.path.dirname(jsb.__file__)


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

    Examples
    --------
    >>> p = Plant("c172p", rate_hz=100.0)                    # trimmed at 100 kt, 5000 ft
    >>> p.dt, p.y, p.output_names
    (0.01, (0.0, [0.0]), ('theta', 'q'))
    >>> y, ybar = p.step(0.0)                                # the trim elevator holds the trim
    >>> abs(y) < 1e-6, abs(ybar[0]) < 1e-6
    (True, True)
    >>> y, ybar = p.step(-2 * DEG)                           # trailing edge up: nose up
    >>> p.step(-2 * DEG)[1][0] > 0.0
    True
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
        f = jsb.FGFDMExec(_root_dir(jsb))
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
            d = sim.actuator_substep(d, dc, alpha, rate_h, lo, hi)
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

    ``airframe``: u = surface deflection from trim [rad], outputs [θ, q]; its states are
    [V_t ft/s, α, θ, q] (``source`` ``"linearisation"``, JSBSim's longitudinal block) or [α, θ, q]
    (``"fit"``, the short-period model fitted to a 3-2-1-1). ``with_actuator``: the same with the
    actuator lag appended (x = [..., δ], u = δ_cmd), which :func:`design` inverts. ``fit``: how
    well it predicts the FDM, from :func:`identify`.
    """

    airframe: scipy.signal.StateSpace
    with_actuator: scipy.signal.StateSpace
    fit: Mapping[str, Any]
    trim: Mapping[str, float]
    source: str = "linearisation"


_LONG = ("Vt", "Alpha", "Theta", "Q")
#: The identification methods of :func:`identify`.
METHODS = ("linearisation", "fit")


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


def input_3211(amplitude: float, t_on: float, unit: float) -> Callable[[float], float]:
    """The 3-2-1-1 of flight-test identification: +a for 3 units, -a for 2, +a for 1, -a for 1, then 0."""
    edges = np.cumsum([0.0, 3, 2, 1, 1]) * unit + t_on
    return _Pulses(tuple(zip(edges.tolist(), (amplitude, -amplitude, amplitude, -amplitude, 0.0))))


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


def _fly_surface(plant: Plant, cmd: Callable[[float], float], duration: float) -> dict[str, np.ndarray]:
    """Move the surface of a fresh nominal twin of ``plant`` by ``cmd`` (no actuator), one value per FDM step.

    Returns t, u and the FDM's θ − θ_trim, q, α − α_trim, α' and q' at each t (u[k] held over [t_k, t_k+1)).
    """
    p = plant.nominal()
    f = p.fdm
    n = int(round(duration / p.h))
    t = np.arange(n + 1) * p.h
    u = np.array([cmd(tk) for tk in t])
    alpha0 = f["aero/alpha-rad"]
    rec = np.empty((n + 1, 5))
    for k in range(n + 1):
        rec[k] = (f["attitude/theta-rad"] - p.theta_trim, f["velocities/q-rad_sec"], f["aero/alpha-rad"] - alpha0,
                  f["aero/alphadot-rad_sec"], f["accelerations/qdot-rad_sec2"])
        if k < n:
            p._write(u[k])
            f.run()
    return {"t": t, "u": u, "h": np.float64(p.h), "theta": rec[:, 0], "q": rec[:, 1], "alpha": rec[:, 2],
            "alphadot": rec[:, 3], "qdot": rec[:, 4]}


def _response(A: np.ndarray, b: np.ndarray, C: np.ndarray, u: np.ndarray, h: float) -> np.ndarray:
    """Outputs C x of x' = A x + b u from x = 0, u held over each step h (exact ZOH)."""
    Phi, Gam = _design.zoh(A, b[:, None], h)
    _, y, _ = scipy.signal.dlsim((Phi, Gam, C, np.zeros((C.shape[0], 1)), h), u)
    return y


def _nrmse(meas: np.ndarray, pred: np.ndarray) -> np.ndarray:
    """RMS(meas − pred) / RMS(meas), per column."""
    return np.sqrt(np.mean((meas - pred) ** 2, axis=0) / np.mean(meas ** 2, axis=0))


def _short_period(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x = [α, θ, q]: α' = Z_α α + q + Z_δ δ, θ' = q, q' = M_α α + M_q q + M_δ δ; p = (Z_α, Z_δ, M_α, M_q, M_δ)."""
    Za, Zd, Ma, Mq, Md = p
    A = np.array([[Za, 0.0, 1.0], [0.0, 0.0, 1.0], [Ma, 0.0, Mq]])
    return A, np.array([Zd, 0.0, Md])


def _fit_short_period(rec: Mapping[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray, dict]:
    """The short-period model fitted to a record of :func:`_fly_surface`.

    The start is the equation-error least-squares estimate (α' − q and q' regressed on α, q, δ, with
    the FDM's own α' and q'); ``scipy.optimize.least_squares`` then fits the simulated θ, q and α
    (output error, each scaled by its RMS), which does not need the derivatives to be consistent.
    """
    import scipy.optimize
    u, h = rec["u"], float(rec["h"])
    al, q = rec["alpha"], rec["q"]
    Z = np.linalg.lstsq(np.column_stack([al, u]), rec["alphadot"] - q, rcond=None)[0]
    M = np.linalg.lstsq(np.column_stack([al, q, u]), rec["qdot"], rcond=None)[0]
    p0 = np.array([Z[0], Z[1], M[0], M[1], M[2]])
    meas = np.column_stack([rec["theta"], q, al])
    scale = np.sqrt(np.mean(meas ** 2, axis=0))
    C = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])   # θ, q, α

    def residual(p):
        A, b = _short_period(p)
        return ((_response(A, b, C, u, h) - meas) / scale).ravel()

    sol = scipy.optimize.least_squares(residual, p0, x_scale=np.maximum(np.abs(p0), 1e-3))
    A, b = _short_period(sol.x)
    return A, b, {"p0": p0, "p": sol.x, "cost": float(sol.cost), "status": int(sol.status)}


def identify(plant: Plant, method: str | None = None, *, doublet_deg: float | None = None,
             width: float | None = None, duration: float = 4.0) -> Model:
    """The pitch model of ``plant``'s nominal aircraft, and how well it predicts the FDM.

    ``method`` (default: the airframe's ``model``): ``"linearisation"``, JSBSim's own
    (``jsbsim.FGLinearization``, longitudinal block); or ``"fit"``, the short-period model
    (:func:`_short_period`) fitted by least squares to the FDM's θ, q, α on a surface 3-2-1-1 of
    ±``doublet_deg`` (unit ``width`` / 2 s, from 0.5 s, ``duration`` s). Either is then validated on
    a different input: a surface doublet of ±``doublet_deg``, ``width`` s each way, from 0.5 s.
    Everything runs on nominal twins (:meth:`Plant.nominal`) at the surface (no actuator), so
    ``plant`` is left as it was and its degradations stay unknown to the model.
    ``fit["nrmse_theta"]``, ``fit["nrmse_q"]``: RMS(FDM − model) / RMS(FDM) on the doublet;
    ``fit["fit_nrmse_theta"]``, ``fit["fit_nrmse_q"]``: the same on the 3-2-1-1.
    """
    af = plant.airframe
    method = af.model if method is None else method
    if method not in METHODS:
        raise ValueError(f"method: must be one of {METHODS}, got {method!r}")
    amp = (af.ident_deg if doublet_deg is None else doublet_deg) * DEG
    width = af.ident_width if width is None else width
    twin = plant.nominal()
    train = _fly_surface(twin, input_3211(amp, 0.5, width / 2), duration)
    info: dict[str, Any] = {}
    if method == "linearisation":
        A, b = _linearise(twin)
        C = np.zeros((2, 4))
        C[0, 2] = C[1, 3] = 1.0
        source = "jsbsim.FGLinearization (Vt, Alpha, Theta, Q; per rad of surface)"
    else:
        A, b, info = _fit_short_period(train)
        C = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
        source = f"least-squares short-period fit (α, θ, q) to a ±{amp / DEG:g}° surface 3-2-1-1"
    n = A.shape[0]
    airframe = scipy.signal.StateSpace(A, b[:, None], C, np.zeros((2, 1)))
    tau = twin.tau
    Aa = np.zeros((n + 1, n + 1))
    Aa[:n, :n], Aa[:n, n], Aa[n, n] = A, b, -1.0 / tau
    Ba = np.zeros((n + 1, 1))
    Ba[n, 0] = 1.0 / tau
    Ca = np.zeros((2, n + 1))
    Ca[:, :n] = C
    with_act = scipy.signal.StateSpace(Aa, Ba, Ca, np.zeros((2, 1)))

    check = _fly_surface(twin, doublet(amp, 0.5, width), duration)
    meas = np.column_stack([check["theta"], check["q"]])
    pred = _response(A, b, C, check["u"], float(check["h"]))
    nrmse = _nrmse(meas, pred)
    fit_nrmse = _nrmse(np.column_stack([train["theta"], train["q"]]), _response(A, b, C, train["u"], float(train["h"])))
    fit = {"source": source, "method": method, "doublet_deg": amp / DEG, "width_s": width, "duration_s": duration,
           "nrmse_theta": float(nrmse[0]), "nrmse_q": float(nrmse[1]),
           "fit_nrmse_theta": float(fit_nrmse[0]), "fit_nrmse_q": float(fit_nrmse[1]),
           "eig": np.linalg.eigvals(A), "M_delta": float(b[-1]), "t": check["t"], "u": check["u"], "fdm": meas,
           "model": pred, **info}
    trim = {"theta_rad": twin.theta_trim, "delta_rad": twin.delta_trim,
            "alpha_rad": twin.fdm["aero/alpha-rad"], "vt_fps": twin.fdm["velocities/vt-fps"]}
    return Model(airframe=airframe, with_actuator=with_act, fit=fit, trim=trim, source=method)


# ---- design

#: The reference model's bandwidth as a fraction of the actuator's, 1/τ: the recipe's
#: (:data:`aofc_rt.design.BANDWIDTH_PER_ACTUATOR`; c172p and f16: about 6.7 rad/s, the c172p's short period 7 rad/s).
OMEGA_PER_ACTUATOR = _design.BANDWIDTH_PER_ACTUATOR


def actuator(plant: Plant) -> _design.Actuator:
    """The plant's actuator as :func:`aofc_rt.design.for_plant` models it: lag, delay (in whole FDM
    steps), rate limit and the surface's travel about trim."""
    return _design.Actuator(tau=plant.tau, delay=plant.nominal_delay, rate=plant.rate,
                            pos_min=plant.pos_limits[0], pos_max=plant.pos_limits[1])


def design(plant: Plant, adaptive: bool = True, hedge: bool = True, *, model: Model | str | None = None,
           omega: float | None = None, amplitude: float = 5 * DEG, zeta: float = 0.8, pole_ratio: float = 2.0,
           n1: int = 5, nn_spacing_s: float = 0.02, n2: int = 5,
           a_sigma: Sequence[float] = (2.0, 1.6, 1.2, 0.8, 0.2), gamma_W: float = 50.0, gamma_V: float = 10.0,
           k_sigma: float = 5.0, q_lyap: float = 1.0, observer_speed: float = 4.0, horizon_s: float = 2.0,
           integral: bool = True, mu_ref: float | None = None,
           y_com_max: float = 30 * DEG, y_max: float = math.pi / 2, q_max: float = 5.0,
           W_max: float = 20.0, V_max: float = 20.0, **overrides) -> _design.Design:
    """A design for ``plant`` from its identified model (:func:`identify`): :func:`aofc_rt.design.for_plant`
    on the airframe model and :func:`actuator`.

    The recipe's rules (docs/design-recipe.md) with the paper's structure (eq. 71-81): desired
    dynamics a = [0, 0, p], b0 = p, the error poles (−``pole_ratio`` ω, ω (−0.8 ± 0.6j)) placed by p,
    K_P, K_D (and K_I with ``integral``), a third-order reference model of bandwidth ``omega`` and
    damping ``zeta``; ``omega`` defaults to :data:`OMEGA_PER_ACTUATOR` / τ, lowered where the
    actuator cannot follow an attitude step of ``amplitude`` [rad]. ``mu_ref`` [rad], when given,
    scales the NN's inputs μ = [1, v…, θ…] to order 1 for attitude changes of that size (θ by
    1/mu_ref, v by 1/(ω³ mu_ref)); unscaled, as in the paper, when None. ``overrides`` go to
    ``make`` last, among them the laws beyond the paper (the default here is ``adaptation="paper"``,
    where the recipe's is ``"observer"``): ``"composite"`` or ``"observer"`` with ``filter_bandwidths``
    (:func:`aofc_rt.design.make`'s when not given) and ``gamma_c`` (docs/paper.md, "Beyond the paper";
    ``aofc_rt.studies.r50.laws.jsbsim_runs`` flies them). ``info`` records the model, ``"plant"`` (a factory
    for a nominal twin) and the identified numbers.
    """
    model = identify(plant, model) if model is None or isinstance(model, str) else model
    info = dict(overrides.pop("info", None) or {})
    # The paper's law unless asked, and make's filters for the others (the recipe's defaults are the
    # observer at 4ω): every JSBSim result keeps its bits.
    law = overrides.setdefault("adaptation", "paper")
    if law != "paper" and law in _design._DEFAULT_BANDWIDTHS:
        overrides.setdefault("filter_bandwidths", _design._DEFAULT_BANDWIDTHS[law])
    dsg = _design.for_plant(
        model.airframe, actuator(plant), 1.0 / plant.dt, adaptive=adaptive, hedge=hedge, bandwidth=omega,
        amplitude=amplitude, zeta=zeta, pole_ratio=pole_ratio, integral=integral, n1=n1,
        nn_spacing_s=nn_spacing_s, n2=n2, a_sigma=a_sigma, gamma_W=gamma_W, gamma_V=gamma_V, k_sigma=k_sigma,
        q_lyap=q_lyap, observer_speed=observer_speed, horizon_s=horizon_s, mu_ref=mu_ref, y_com_max=y_com_max,
        y_max=y_max, ybar_max=[q_max], W_max=W_max, V_max=V_max,
        info={"model": model, "aircraft": plant.aircraft, "plant": _Twin(plant._args), **info}, **overrides)
    if dsg.r != 3:
        raise ValueError(f"model: relative degree {dsg.r}, the design expects 3 (elevator, lag, θ)")
    return dsg


@dataclasses.dataclass(frozen=True)
class _Twin:
    """``sim.run``'s default plant for a design: a nominal twin, ``factory(dt=..., **overrides)``."""

    args: Mapping[str, Any]

    def __call__(self, dt: float, **kw) -> Plant:
        args = {**self.args, **kw}
        args["rate_hz"] = 1.0 / dt
        return Plant(**args)
