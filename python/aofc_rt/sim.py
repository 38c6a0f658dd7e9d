"""Closed-loop harness: the controller (C++ or NumPy reference) flying any plant.

A plant is any object with the members of :class:`Plant` (structural typing: nothing to inherit).
:func:`run` flies a design on one, one output row per controller sample.
"""
from __future__ import annotations

import collections
import inspect
import math
import numbers
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from .design import Actuator, Design, _state_space

if TYPE_CHECKING:
    from . import _core, reference

__all__ = ["run", "run_channels", "channel", "make_controller", "Plant", "Channels", "LinearPlant", "Sensors",
           "Measurement", "KEYS", "OPTIONAL_KEYS"]

#: What a plant measures: ``(y, ybar)``, ``ybar`` a sequence of ``design.n_ybar`` numbers, or one
#: number when ``n_ybar`` is 1.
Measurement = tuple[float, float | Sequence[float]]

#: The columns of every :func:`run` output (``ybar`` is (n, n_ybar), ``W`` (n, n2 + 1), ``V``
#: (n, n_mu, n2), the others (n,)).
KEYS = ("t", "y", "ybar", "y_com", "y_rm", "y_rm_unhedged", "delta_cmd", "v_ad", "v_h", "W", "V",
        "e", "v_rm", "v_dc", "v", "u_hat", "Delta_h_hat", "eps", "status")
#: The columns a plant adds with its optional members: ``delta`` (actuator position) and ``Delta``
#: (``inversion_error``).
OPTIONAL_KEYS = ("delta", "Delta")

_TELEMETRY = ("y_rm", "v_ad", "v_h", "e", "v_rm", "v_dc", "v", "u_hat", "Delta_h_hat", "eps", "status")


@runtime_checkable
class Plant(Protocol):
    """What :func:`run` needs of a plant.

    Required:

    - ``dt``: the sample period [s]; it must be the design's ``dt``.
    - ``y``: the measurements now, a :data:`Measurement` ``(y, ybar)``; read once, before the first step.
    - ``step(u)``: hold the command ``u`` over ``dt``, advance, and return the measurements at the
      end of the interval (what ``y`` would give then).

    Optional, each adding output columns when the plant has it:

    - ``delta``: the actuator position now; column ``"delta"``, read after the controller's step
      and before the plant's.
    - ``inversion_error(u, design) -> float``: the true inversion error Δ now (eq. 15), with ``u``
      the command being issued now, so that b0 (v + Δ) = y⁽ʳ⁾ + Σ aᵢ y⁽ⁱ⁾ (eq. 10); column ``"Delta"``.
    - ``output_names``: ``1 + n_ybar`` distinct names for y and each ȳ; the output then also holds
      y and each ȳ column under those names (the R-50 plant: ``("theta", "q")``).
    """

    dt: float

    @property
    def y(self) -> Measurement: ...

    def step(self, u: float) -> Measurement: ...


def make_controller(design: Design, backend: str) -> _core.Controller | reference.Controller:
    """``backend="cpp"``: the C++ core; ``backend="reference"``: the NumPy reference."""
    if backend == "cpp":
        from . import Controller as CppController
        return CppController(design)
    if backend == "reference":
        from .reference import Controller as ReferenceController
        return ReferenceController(design)
    raise ValueError(f"backend: must be 'cpp' or 'reference', got {backend!r}")


def _measurement(m, n_ybar: int):
    """(y, ȳ as a list of n_ybar numbers) from what a plant returned."""
    try:
        y, ybar = m
    except (TypeError, ValueError):
        raise TypeError(f"plant: y and step(u) must give (y, ybar), got {m!r}") from None
    ybar = [ybar] if isinstance(ybar, numbers.Real) else list(ybar)
    if len(ybar) != n_ybar:
        raise ValueError(f"plant: ybar has {len(ybar)} values, the design measures n_ybar = {n_ybar}")
    return y, ybar


def _is_plant(plant) -> bool:
    """Whether ``plant`` has :class:`Plant`'s members, found without reading them: ``isinstance`` with
    a runtime protocol evaluates a property (before Python 3.12), and ``y`` is read exactly once."""
    try:
        step = inspect.getattr_static(plant, "step")
        inspect.getattr_static(plant, "dt")
        inspect.getattr_static(plant, "y")
    except AttributeError:
        return False
    return callable(step) or isinstance(step, (staticmethod, classmethod))


def _row_dot(row, x) -> float:
    acc = 0.0
    for a, b in zip(row, x):
        acc = acc + a * b
    return acc


def _output_names(plant, n_ybar: int):
    names = getattr(plant, "output_names", None)
    if names is None:
        return ()
    names = tuple(names)
    if (len(names) != 1 + n_ybar or not all(isinstance(x, str) for x in names)
            or len(set(names)) != len(names) or set(names) & set(KEYS + OPTIONAL_KEYS)):
        raise ValueError(f"plant.output_names: must be {1 + n_ybar} distinct names other than the "
                         f"harness's own keys, got {names!r}")
    return names


def run(design: Design | Sequence[Design], backend: str = "cpp", duration: float = 13.0,
        command: Callable[[float], Any] | None = None, plant: Any = None,
        **plant_kwargs) -> dict:
    """Fly ``duration`` seconds; one row per controller sample, taken before the sample's step.

    ``design`` a sequence of designs: the channels fly an :class:`aofc_rt.MultiController` on a
    plant of as many channels (see :func:`run_channels`).

    ``command(t)`` gives y_com; ``plant`` is any :class:`Plant` at the design's ``dt``. Without
    them, the design's own: ``design.info["command"]`` and ``design.info["plant"](dt=design.dt,
    **plant_kwargs)`` (``aofc_rt.r50.paper_design`` records the R-50 plant and the paper's command);
    a design that records none needs them given (ValueError otherwise).

    Returns a dict of arrays: the columns of :data:`KEYS` (``y``, ``ybar``: the measurements the
    controller saw; ``delta_cmd``: the command u it returned; ``y_rm_unhedged``: the reference model
    run without the hedge; the rest its telemetry and weights W, V before the sample's step), plus
    ``delta`` and ``Delta`` when the plant has ``delta`` and ``inversion_error``, plus y and each ȳ
    again under the plant's ``output_names``. For the R-50: ``theta``, ``q``, ``delta``, ``Delta``.

    Examples
    --------
    >>> from aofc_rt import r50
    >>> out = run(r50.paper_design(), duration=2.0)          # the R-50 and the paper's command
    >>> out["y"].shape, out["W"].shape, float(out["t"][-1])
    ((400,), (400, 6), 1.995)
    >>> float(out["y_com"][199]), round(float(out["y_com"][200]), 4)      # the 10° step at 1 s
    (0.0, 0.1745)
    >>> ref = run(r50.paper_design(), backend="reference", duration=1.5)   # the NumPy controller: the same bits
    >>> bool((ref["y"] == out["y"][:300]).all())
    True
    """
    if not isinstance(design, Design) and isinstance(design, Sequence):
        if plant_kwargs:
            raise TypeError(f"{', '.join(plant_kwargs)}: several designs fly the plant given, no default plant")
        return run_channels(design, backend, duration, command, plant)
    if not duration > 0:
        raise ValueError(f"duration: must be positive, got {duration}")
    ctrl = make_controller(design, backend)
    # The defaults come from the design, not from this module: the harness imports no plant, so it
    # serves any aircraft, and the library does not depend on its R-50 example (importing aofc_rt.r50
    # here as the default would). A design made for a plant carries it, as a factory in
    # info["plant"] and a command in info["command"] (r50.paper_design does), which keeps
    # sim.run(r50_design, backend=..., duration=..., command=...) working unchanged.
    if command is None:
        command = design.info.get("command")
        if command is None:
            raise ValueError("command: required, the design records no default (design.info['command'])")
    if plant is None:
        factory = design.info.get("plant")
        if factory is None:
            raise ValueError("plant: required, the design records no default (design.info['plant'])")
        plant = factory(dt=design.dt, **plant_kwargs)
    elif plant_kwargs:
        raise TypeError(f"{', '.join(plant_kwargs)}: plant keyword arguments build the design's default "
                        "plant; they cannot go with plant=")
    if not _is_plant(plant):
        raise TypeError(f"plant: must have dt, y and step(u) (aofc_rt.sim.Plant), got {type(plant).__name__}")
    if not math.isclose(float(plant.dt), design.dt, rel_tol=1e-9, abs_tol=0.0):
        raise ValueError(f"plant.dt: is {plant.dt}, the design's dt is {design.dt}")
    n_ybar = design.n_ybar
    names = _output_names(plant, n_ybar)
    try:                                # found without reading it, as y (the reads stay as documented)
        inspect.getattr_static(plant, "delta")
        has_delta = True
    except AttributeError:
        has_delta = False
    inversion_error: Any = getattr(plant, "inversion_error", None)  # optional members: not in Plant

    n = int(round(duration / design.dt))
    # The unhedged model on Python floats, each row summed in column order from 0.0 (not BLAS's @):
    # the compiled closed loop of cpp/studies/r50/closed_loop.hpp gives the same bits.
    Phi = tuple(tuple(float(v) for v in row) for row in design.params["Phi_rm"])
    Gam = tuple(float(v) for v in design.params["Gamma_rm"][:, 0])
    x_u = [0.0] * design.r
    col = {k: np.empty(n) for k in ("t", "y", "y_com", "y_rm_unhedged", "delta_cmd", *_TELEMETRY)}
    if has_delta:
        col["delta"] = np.empty(n)
    if inversion_error is not None:
        col["Delta"] = np.empty(n)
    delta, Delta = col.get("delta"), col.get("Delta")
    Ybar = np.empty((n, n_ybar))
    W = np.empty((n, design.n2 + 1))
    V = np.empty((n, design.n_mu, design.n2))
    y, ybar = _measurement(plant.y, n_ybar)
    for k in range(n):
        t = k * design.dt
        y_com = float(command(t))
        st = ctrl.state()
        W[k], V[k] = st["W"], st["V"]
        u = ctrl.step(y_com, y, ybar)
        tel = ctrl.telemetry()
        col["t"][k], col["y"][k], col["y_com"][k] = t, y, y_com
        Ybar[k] = ybar
        col["y_rm_unhedged"][k] = x_u[0]
        col["delta_cmd"][k] = u
        if delta is not None:
            delta[k] = plant.delta  # has_delta: the plant has it
        if Delta is not None:
            Delta[k] = inversion_error(u, design)
        for key in _TELEMETRY:
            col[key][k] = tel[key]
        x_u = [_row_dot(row, x_u) + g * y_com for row, g in zip(Phi, Gam)]
        y, ybar = _measurement(plant.step(u), n_ybar)
    out: dict[str, np.ndarray] = dict(col)
    out["ybar"], out["W"], out["V"] = Ybar, W, V
    if names:
        out[names[0]] = out["y"]
        for i, name in enumerate(names[1:]):
            out[name] = np.ascontiguousarray(Ybar[:, i])
    return out


def run_channels(designs: Sequence[Design], backend: str = "cpp", duration: float = 13.0,
                 command: Callable[[float], Sequence[float]] | None = None, plant: Any = None) -> dict:
    """Fly several channels together: an :class:`aofc_rt.MultiController` of ``designs`` on ``plant``.

    ``plant`` has ``dt``, ``y`` and ``step(u)`` as a :class:`Plant` has, for N channels: ``y`` and
    ``step`` give ``(y, ybar)`` with ``y`` N numbers and ``ybar`` one entry per channel (its ȳ, as
    :meth:`aofc_rt.MultiController.step` takes it), and ``step`` takes N commands; an optional
    ``delta`` gives the N actuator positions. ``command(t)`` gives the N values of y_com. The plant's
    ``y`` is read once, before the first step.

    Returns what :func:`run` returns with a channel axis: ``t`` (n,); ``y``, ``y_com``, ``y_rm``,
    ``y_rm_unhedged``, ``delta_cmd``, every telemetry column and ``delta`` (n, N); ``ybar``, ``W``
    and ``V`` one array per channel (their shapes differ). Channel i's columns are the bits
    :func:`run` gives for ``designs[i]`` on the same inputs.
    """
    from .multi import MultiController
    if not duration > 0:
        raise ValueError(f"duration: must be positive, got {duration}")
    if command is None or plant is None:
        raise ValueError("command and plant: required when several designs fly together")
    mc = MultiController(designs, backend)
    N = mc.n
    if not _is_plant(plant):
        raise TypeError(f"plant: must have dt, y and step(u) (aofc_rt.sim.Plant), got {type(plant).__name__}")
    if not math.isclose(float(plant.dt), mc.dt, rel_tol=1e-9, abs_tol=0.0):
        raise ValueError(f"plant.dt: is {plant.dt}, the designs' dt is {mc.dt}")
    has_delta = hasattr(plant, "delta")        # read: an N-channel plant may compute it
    n = int(round(duration / mc.dt))
    models = [(tuple(tuple(float(v) for v in row) for row in d.params["Phi_rm"]),
               tuple(float(v) for v in d.params["Gamma_rm"][:, 0])) for d in designs]
    x_u = [[0.0] * d.r for d in designs]
    col = {k: np.empty((n, N)) for k in ("y", "y_com", "y_rm_unhedged", "delta_cmd", *_TELEMETRY)}
    if has_delta:
        col["delta"] = np.empty((n, N))
    Ybar = [np.empty((n, d.n_ybar)) for d in designs]
    W = [np.empty((n, d.n2 + 1)) for d in designs]
    V = [np.empty((n, d.n_mu, d.n2)) for d in designs]
    t_col = np.empty(n)

    def measure(m):
        try:
            y, ybar = m
        except (TypeError, ValueError):
            raise TypeError(f"plant: y and step(u) must give (y, ybar), got {m!r}") from None
        return list(y), mc._ybar(ybar)

    y, ybar = measure(plant.y)
    for k in range(n):
        t = k * mc.dt
        y_com = [float(v) for v in mc._vector("command(t)", command(t))]
        for i, c in enumerate(mc.channels):
            st = c.state()
            W[i][k], V[i][k] = st["W"], st["V"]
        u = mc.step(y_com, y, ybar)
        t_col[k] = t
        col["y"][k], col["y_com"][k], col["delta_cmd"][k] = y, y_com, u
        for i, (tel, yb) in enumerate(zip(mc.telemetry(), ybar)):
            Ybar[i][k] = yb
            for key in _TELEMETRY:
                col[key][k, i] = tel[key]
            col["y_rm_unhedged"][k, i] = x_u[i][0]
            Phi, Gam = models[i]
            x_u[i] = [_row_dot(row, x_u[i]) + g * y_com[i] for row, g in zip(Phi, Gam)]
        if has_delta:
            col["delta"][k] = plant.delta
        y, ybar = measure(plant.step(u))
    out: dict[str, Any] = {"t": t_col, **col, "ybar": Ybar, "W": W, "V": V}
    return out


def channel(out: dict, i: int) -> dict:
    """Channel ``i`` of a :func:`run_channels` output as :func:`run` gives one design's: every
    (n, N) column's ``[:, i]``, ``ybar``, ``W`` and ``V`` the i-th array, ``t`` as it is (views, no
    copies). Other entries are left out. For the metrics and :func:`aofc_rt.plot.run` per channel.

    Examples
    --------
    >>> from aofc_rt import r50
    >>> d = r50.paper_design()
    >>> out = run([d, d], plant=Channels([r50.Plant(d.dt), r50.Plant(d.dt)]),
    ...           command=lambda t: [0.1, -0.1], duration=0.5)
    >>> one = channel(out, 1)
    >>> float(one["y_com"][0]), one["W"].shape == out["W"][1].shape
    (-0.1, True)
    """
    ys = out["y"]
    if not (isinstance(ys, np.ndarray) and ys.ndim == 2):
        raise ValueError("out: must be a run_channels output (its y of shape (n, N))")
    if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 0 <= i < ys.shape[1]:
        raise ValueError(f"i: must be a channel, 0 <= i < {ys.shape[1]}, got {i!r}")
    one: dict[str, Any] = {"t": out["t"]}
    for k, v in out.items():
        if k in ("ybar", "W", "V"):
            one[k] = v[i]
        elif isinstance(v, np.ndarray) and v.ndim == 2 and v.shape == ys.shape:
            one[k] = v[:, i]
    return one


class Channels:
    """Single-channel plants side by side as one plant of N channels (for :func:`run_channels`).

    Uncoupled: channel i is ``plants[i]``, which each step advances with its own command, in channel
    order. ``delta`` is there when every plant has one; ``truth`` (each plant's, where it keeps one)
    is the list of them.
    """

    def __init__(self, plants) -> None:
        self.plants = list(plants)
        if not self.plants:
            raise ValueError("plants: must hold at least one plant")
        for i, p in enumerate(self.plants):
            if not _is_plant(p):
                raise TypeError(f"plants[{i}]: must have dt, y and step(u) (aofc_rt.sim.Plant), got "
                                f"{type(p).__name__}")
            if p.dt != self.plants[0].dt:
                raise ValueError(f"plants[{i}].dt: is {p.dt}, plants[0]'s is {self.plants[0].dt}")
        self.dt = self.plants[0].dt

    @staticmethod
    def _join(ms):
        return [m[0] for m in ms], [m[1] for m in ms]

    @property
    def y(self):
        return self._join([p.y for p in self.plants])

    def step(self, u):
        if len(u) != len(self.plants):
            raise ValueError(f"u: must have one command per channel ({len(self.plants)}), got {len(u)}")
        return self._join([p.step(float(v)) for p, v in zip(self.plants, u)])

    @property
    def delta(self) -> list[float]:
        """Each plant's actuator position (AttributeError when one has none)."""
        return [p.delta for p in self.plants]

    @property
    def truth(self) -> list:
        """Each plant's true outputs so far (None for one that keeps none)."""
        return [getattr(p, "truth", None) for p in self.plants]


class LinearPlant:
    """A linear airframe behind an actuator, with sensor noise and bias: your own aircraft as a plant.

    ``model``: continuous-time, from the surface (relative to trim) to the measured outputs
    [y, ȳ_1, …] (a ``scipy.signal.StateSpace`` or anything with ``A``, ``B``, ``C``, ``D``, D = 0);
    ``actuator``: an :class:`aofc_rt.design.Actuator`. Each sample of ``dt`` is ``substeps``
    sub-intervals h; on each, the actuator takes the command of ``round(actuator.delay / h)``
    sub-intervals ago, moves toward it by its exact first-order lag, limited to ``rate`` h and then to
    [``pos_min``, ``pos_max``], and the airframe integrates exactly for the surface linear over the
    sub-interval (first-order hold), with ``effectiveness`` scaling B (a degraded surface).
    The measurements are C x plus ``bias`` plus white noise of standard deviation ``noise`` per output,
    drawn once per sample from ``numpy.random.default_rng(seed)`` after the step (``y`` reads the same
    values until the next step); ``truth`` keeps the true y of each. Every sum runs in a fixed order
    on Python floats.

    Examples
    --------
    >>> import scipy.signal
    >>> from aofc_rt.design import Actuator
    >>> model = scipy.signal.StateSpace([[0.0, 1.0], [0.0, -2.0]], [[0.0], [8.0]], [[1.0, 0.0], [0.0, 1.0]],
    ...                                 [[0.0], [0.0]])
    >>> p = LinearPlant(model, Actuator(tau=0.05, rate=1.0, pos_min=-0.3, pos_max=0.3), dt=0.01)
    >>> y, ybar = p.step(0.1)
    >>> round(p.delta, 6), y > 0.0, len(ybar)       # the first sample at the rate limit
    (0.01, True, 1)
    """

    def __init__(self, model, actuator, dt: float, *, substeps: int = 10, effectiveness: float = 1.0,
                 noise=None, bias=None, seed=None, x0=None, output_names=None) -> None:
        if not isinstance(actuator, Actuator):
            raise TypeError(f"actuator: must be an aofc_rt.design.Actuator, got {type(actuator).__name__}")
        if not (isinstance(dt, numbers.Real) and 0 < dt < math.inf):
            raise ValueError(f"dt: must be positive and finite, got {dt!r}")
        if isinstance(substeps, bool) or not isinstance(substeps, numbers.Integral) or not 1 <= substeps <= 1000:
            raise ValueError(f"substeps: must be an integer in [1, 1000], got {substeps!r}")
        if not (isinstance(effectiveness, numbers.Real) and math.isfinite(effectiveness) and effectiveness != 0):
            raise ValueError(f"effectiveness: must be finite and non-zero, got {effectiveness!r}")
        A, B, C, D = _state_space("model", model)
        if np.any(D != 0):
            raise ValueError("model.D: must be zero (the surface does not reach the outputs directly)")
        n, n_out = A.shape[0], C.shape[0]
        self.dt, self.h = float(dt), float(dt) / int(substeps)
        self.substeps: int = int(substeps)
        self.actuator: Actuator = actuator
        self.effectiveness = float(effectiveness)
        self.noise: tuple[float, ...] = self._per_output("noise", noise, n_out, nonneg=True)
        self.bias: tuple[float, ...] = self._per_output("bias", bias, n_out, nonneg=False)
        self.n_delay: int = int(round(actuator.delay / self.h))
        self.A, self.B, self.C = A, B[:, 0] * self.effectiveness, C
        self._Phi, self._G0, self._G1 = _foh(A, self.B, self.h)
        self._rows: tuple[tuple[float, ...], ...] = tuple(tuple(map(float, r)) for r in self._Phi)
        self._g0: tuple[float, ...] = tuple(map(float, self._G0))
        self._g1: tuple[float, ...] = tuple(map(float, self._G1))
        self._c_rows: tuple[tuple[float, ...], ...] = tuple(tuple(map(float, r)) for r in C)
        self._alpha: float = -math.expm1(-self.h / actuator.tau)
        self._rate_h: float = actuator.rate * self.h
        self.x: list[float] = [0.0] * n if x0 is None else [float(v) for v in np.asarray(x0, dtype=float).reshape(n)]
        self.delta: float = 0.0
        self._queue: collections.deque[float] = collections.deque([0.0] * self.n_delay)
        self._rng: np.random.Generator = np.random.default_rng(seed)
        if output_names is not None:
            self.output_names = tuple(output_names)
        #: The true y (no bias, no noise) of every measurement so far, the initial one first: row k of
        #: a ``run`` is ``truth[k]``, so tracking is judged on the airframe, not on the sensor.
        self.truth: list[float] = []
        self._m: tuple[float, list[float]] = self._measure()

    @staticmethod
    def _per_output(field: str, v, n_out: int, nonneg: bool) -> tuple[float, ...]:
        try:
            a = np.zeros(n_out) if v is None else np.broadcast_to(np.asarray(v, dtype=float), (n_out,)).copy()
        except (TypeError, ValueError):
            a = np.full(1, np.nan)
        if a.shape != (n_out,) or not np.all(np.isfinite(a)) or (nonneg and np.any(a < 0)):
            raise ValueError(f"{field}: must be {'>= 0 and ' if nonneg else ''}finite, one per output, got {v!r}")
        return tuple(map(float, a))

    def _measure(self) -> tuple[float, list[float]]:
        clean = [_row_dot(row, self.x) for row in self._c_rows]
        self.truth.append(clean[0])
        m = [v + b for v, b in zip(clean, self.bias)]
        if any(self.noise):
            w = self._rng.standard_normal(len(m))
            m = [v + s * float(e) for v, s, e in zip(m, self.noise, w)]
        return m[0], m[1:]

    @property
    def y(self) -> Measurement:
        """The measurements now: (y, [ȳ_1, …])."""
        return self._m[0], list(self._m[1])

    def step(self, u: float) -> Measurement:
        """Hold the command u over dt, advance, and return the measurements at the end."""
        u = float(u)
        if not math.isfinite(u):
            raise ValueError(f"u: must be finite, got {u}")
        lo, hi = float(self.actuator.pos_min), float(self.actuator.pos_max)
        for _ in range(self.substeps):
            if self.n_delay:
                self._queue.append(u)
                dc = self._queue.popleft()
            else:
                dc = u
            d0 = self.delta
            d1 = actuator_substep(d0, dc, self._alpha, self._rate_h, lo, hi)
            self.x = [_row_dot(row, self.x) + g0 * d0 + g1 * d1
                      for row, g0, g1 in zip(self._rows, self._g0, self._g1)]
            self.delta = d1
        self._m = self._measure()
        return self.y


def actuator_substep(d: float, dc: float, alpha: float, rate_h: float, lo: float, hi: float) -> float:
    """The actuator one sub-step h on: its first-order lag solved exactly (``alpha`` = 1 − e^(−h/τ))
    toward the command ``dc``, the move limited to ±``rate_h``, the position to [``lo``, ``hi``]."""
    return min(max(d + min(max(alpha * (dc - d), -rate_h), rate_h), lo), hi)


def _foh(A: np.ndarray, b: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """x(h) = Φ x(0) + G0 u(0) + G1 u(h) for u linear over [0, h] (first-order hold)."""
    import scipy.linalg
    n = A.shape[0]
    M = np.zeros((n + 2, n + 2))
    M[:n, :n], M[:n, n], M[n, n + 1] = A * h, b * h, 1.0
    E = scipy.linalg.expm(M)
    Phi, G_int, G_ramp = E[:n, :n], E[:n, n], E[:n, n + 1]
    return Phi, G_int - G_ramp, G_ramp


class Sensors:
    """Any plant's measurements with a bias and white noise: ``(y + bias[0] + n_0, [ȳ_i + bias[i] + n_i])``.

    ``noise`` and ``bias``: one number per measurement (y, then each ȳ), or one for all. The noise is
    drawn once per sample from ``numpy.random.default_rng(seed)`` (``y`` reads the same values until
    the next step), so runs with the same seed see the same sequence whatever the law. ``truth``
    keeps the plant's own y of each measurement (row k of a :func:`run` is ``truth[k]``); ``delta``,
    ``inversion_error`` and ``output_names`` (when the plant has them) are the plant's.

    Measurement k is the plant's plus the bias plus ``noise`` times the k-th draw of
    ``default_rng(seed).standard_normal(m)`` (m measurements), summed in that order: the compiled
    R-50 loop's noisy sensors give the same bits with the (n, m) draw of the same generator.

    A plant of N channels (``y`` gives N numbers and one ȳ per channel, as for
    :func:`run_channels`): ``noise`` and ``bias`` are one number for all, or one entry per channel,
    each a number or one per measurement of that channel. One draw per sample covers every
    measurement, channel after channel (y_i, then its ȳ_i); ``truth`` keeps the N true y of each.
    """

    def __init__(self, plant, noise, bias=0.0, seed=None) -> None:
        if not _is_plant(plant):
            raise TypeError(f"plant: must have dt, y and step(u) (aofc_rt.sim.Plant), got {type(plant).__name__}")
        self.plant, self.dt = plant, plant.dt
        self._rng = np.random.default_rng(seed)
        self.truth: list[Any] = []             # floats, or N floats per sample on N channels
        self._noise_spec, self._bias_spec = noise, bias
        self._noise: tuple[float, ...] | None = None
        first = plant.y
        self._multi = not isinstance(first[0], numbers.Real)
        self._m: Any = self._measure_channels(first) if self._multi else self._measure(first)
        names = getattr(plant, "output_names", None)
        if names is not None:
            self.output_names = names
        inversion_error = getattr(plant, "inversion_error", None)   # the true Δ: the plant's, not measured
        if inversion_error is not None:
            self.inversion_error = inversion_error
        try:                                   # the plant's actuator position, copied after each step
            inspect.getattr_static(plant, "delta")
            self._has_delta = True
            self.delta: float = plant.delta
        except AttributeError:
            self._has_delta = False

    def _measure(self, m) -> tuple[float, list[float]]:
        y, ybar = m
        ybar = [ybar] if isinstance(ybar, numbers.Real) else list(ybar)
        if self._noise is None:               # the measurement count is known at the first reading
            n = 1 + len(ybar)
            self._noise = LinearPlant._per_output("noise", self._noise_spec, n, nonneg=True)
            self._bias = LinearPlant._per_output("bias", self._bias_spec, n, nonneg=False)
        self.truth.append(float(y))
        w = self._rng.standard_normal(1 + len(ybar))
        out = [float(v) + b + s * float(e) for v, b, s, e in zip([y, *ybar], self._bias, self._noise, w)]
        return out[0], out[1:]

    def _measure_channels(self, m):
        y, ybar = m
        ys = [float(v) for v in y]
        ybars = [[b] if isinstance(b, numbers.Real) else list(b) for b in ybar]
        counts = [1 + len(b) for b in ybars]
        if self._noise is None:               # per channel, then flat in the draw's order
            def flat(field, spec, nonneg):
                per = [spec] * len(ys) if spec is None or isinstance(spec, numbers.Real) else list(spec)
                if len(per) != len(ys):
                    raise ValueError(f"{field}: must be one number, or one entry per channel ({len(ys)}), got {spec!r}")
                return tuple(v for i, c in enumerate(counts)
                             for v in LinearPlant._per_output(f"{field}[{i}]", per[i], c, nonneg))
            self._noise = flat("noise", self._noise_spec, True)
            self._bias = flat("bias", self._bias_spec, False)
        self.truth.append(ys)
        vals = [v for yi, bi in zip(ys, ybars) for v in (yi, *bi)]
        w = self._rng.standard_normal(len(vals))
        out = [float(v) + b + s * float(e) for v, b, s, e in zip(vals, self._bias, self._noise, w)]
        y_out, ybar_out, k = [], [], 0
        for c in counts:
            y_out.append(out[k])
            ybar_out.append(out[k + 1:k + c])
            k += c
        return y_out, ybar_out

    @property
    def y(self) -> Any:
        """(y, ȳ) now, as the plant gives them (N of each on N channels)."""
        if self._multi:
            return list(self._m[0]), [list(b) for b in self._m[1]]
        return self._m[0], list(self._m[1])

    def step(self, u: float) -> Measurement:
        m = self.plant.step(u)
        self._m = self._measure_channels(m) if self._multi else self._measure(m)
        if self._has_delta:
            self.delta = self.plant.delta
        return self.y
