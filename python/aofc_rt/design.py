"""Design: from continuous-time choices to every number the discrete ``step`` needs.

Everything here runs once, off the hot path, with SciPy (``expm``, ``place_poles``,
``solve_continuous_lyapunov``). The result is a :class:`Design`: the dimensions, the discrete
parameters as float64 arrays (the same names in the C++ ``aofc::Params``), and the continuous
choices kept for reports. ``Controller(design)`` (C++) and ``reference.Controller(design)`` (NumPy)
consume exactly the same numbers.

Choices where the paper is silent (docs/notes.md, "Design choices where the paper is silent"):
- every continuous-time block (reference model, compensator, observer) is discretised by exact
  zero-order hold with the inputs held over the sample;
- the weight laws (eq. 66) are integrated exactly for the σ-modification leakage with the learning
  term held over the sample: ``W+ = W0 + λ (W - W0) - (1 - λ)/k · grad``, ``λ = exp(-Γ k T)``, which
  is stable at any sample rate (forward Euler is not at 100 Hz, docs/notes.md);
- B̄ in the weight laws carries b0 (``B̄ = b̄ b0``, as in the appendix's ``2 EᵀP b̄ b0 (v_ad - Δ)``)
  and Q = q_lyap I by default (any symmetric positive definite Q may be given).
"""
from __future__ import annotations

import dataclasses
import math
import types
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import scipy.linalg
import scipy.signal

from . import design_text, spec, validation

__all__ = ["Design", "make", "from_state_space", "for_plant", "noise_index", "Actuator", "DesignWarning",
           "BANDWIDTH_PER_ACTUATOR", "PARAM_NAMES", "param_shapes"]

# Order and names of the discrete parameters: the core's list (aofc_rt.spec, AOFC_PARAMS).
PARAM_NAMES = spec.PARAM_NAMES


@dataclasses.dataclass(frozen=True)
class Design:
    """A complete discrete design. ``params`` maps each name of :data:`PARAM_NAMES` to an array."""

    dt: float
    r: int          # relative degree
    n_c: int        # compensator order
    n_ybar: int     # extra measurements ȳ, each the derivative of y picked by a row of C_e
    n1: int         # NN input window (eq. 38)
    n2: int         # hidden neurons
    nn_spacing: int  # NN input spacing d [samples] (eq. 38)
    act_delay: int   # actuator model delay [samples]
    params: Mapping[str, np.ndarray]
    info: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        """One source of truth: the dimensions, ``nn_spacing`` and ``act_delay`` must be those of ``params``,
        whose arrays are copied read-only; otherwise ValueError (TypeError for a wrong type)
        naming the field."""
        for name in ("r", "n_c", "n_ybar", "n1", "n2", "nn_spacing", "act_delay"):
            v = getattr(self, name)
            if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)):
                raise TypeError(f"{name}: must be an integer, got {v!r}")
            object.__setattr__(self, name, int(v))
        if isinstance(self.dt, (bool, np.bool_)) or not isinstance(self.dt, (int, float, np.integer, np.floating)):
            raise TypeError(f"dt: must be a real number, got {self.dt!r}")
        if not (math.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"dt: must be positive and finite, got {self.dt!r}")
        object.__setattr__(self, "dt", float(self.dt))
        r, n_c, n_ybar, n1, n2 = self.dims
        for name, ok, condition in (("r", r >= 1, ">= 1"), ("n_c", n_c >= 0, ">= 0"),
                                    ("n_ybar", 0 <= n_ybar < r, "in [0, r)"), ("n1", n1 >= r + 1, ">= r + 1"),
                                    ("n2", n2 >= 1, ">= 1"), ("nn_spacing", self.nn_spacing >= 1, ">= 1"),
                                    ("act_delay", self.act_delay >= 0, ">= 0")):
            if not ok:
                raise ValueError(f"{name}: must be {condition}, got {getattr(self, name)}")
        if not isinstance(self.params, Mapping):
            raise TypeError(f"params: must be a mapping, got {type(self.params).__name__}")
        n_f = _filter_order(self.params)
        shapes = param_shapes(self, filter_order=n_f)
        params = {}
        for name, shape in shapes.items():
            try:
                value = self.params[name]
            except KeyError:
                raise ValueError(f"{name}: missing from design.params") from None
            try:
                a = np.array(value, dtype=np.float64, order="C")
            except (TypeError, ValueError, OverflowError) as exc:
                raise ValueError(f"{name}: must be real numbers") from exc
            if a.shape != shape:
                raise ValueError(f"{name}: has shape {a.shape}, expected {shape}")
            a.setflags(write=False)
            params[name] = a
        for name in self.params:
            if name not in shapes:
                raise ValueError(f"{name}: not a design parameter")
        for name in ("act_delay", "nn_spacing"):
            x = float(params[name])
            if not (-1e9 <= x <= 1e9) or x != int(x):
                raise ValueError(f"{name}: must be a whole number")
            if x != getattr(self, name):
                raise ValueError(f"{name}: params give {int(x)}, Design.{name} is {getattr(self, name)}")
        object.__setattr__(self, "params", types.MappingProxyType(params))
        object.__setattr__(self, "_sizes", types.MappingProxyType(
            spec.sizes(*self.dims, nn_spacing=self.nn_spacing, act_delay=self.act_delay, filter_order=n_f)))
        object.__setattr__(self, "info", types.MappingProxyType(dict(self.info)))

    def __reduce__(self):
        fields = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        fields["params"], fields["info"] = dict(self.params), dict(self.info)
        return (_design_from_fields, (fields,))

    @property
    def sizes(self) -> Mapping[str, int]:
        """Every dimension and history length, as the core computes them (``spec.sizes``)."""
        return self._sizes  # type: ignore[attr-defined]  # set once in __post_init__

    @property
    def n_m(self) -> int:
        """Measured error signals: e and one per ȳ."""
        return self.sizes["n_m"]

    @property
    def n_e(self) -> int:
        """Dimension of E = [e, ė, …, e^(r-1), η] (eq. 31)."""
        return self.sizes["n_e"]

    @property
    def n_z(self) -> int:
        return self.sizes["n_z"]

    @property
    def n_mu(self) -> int:
        """NN inputs: bias, n1 - r past pseudo-controls and n1 outputs (eq. 38, remark 4)."""
        return self.sizes["n_mu"]

    @property
    def len_v_hist(self) -> int:
        """Past v kept between steps: v[k-1] … v[k-1-(n1-r-1)d]."""
        return self.sizes["len_v_hist"]

    @property
    def len_y_hist(self) -> int:
        """Past y kept between steps: y[k-1] … y[k-(n1-1)d]."""
        return self.sizes["len_y_hist"]

    @property
    def adaptation(self) -> str:
        """The weight law: ``"paper"`` (eq. 66), ``"composite"`` or ``"observer"`` (no NN; docs/paper.md)."""
        a = int(self.params["adaptation"])
        return spec.ADAPTATIONS[a] if 0 <= a < len(spec.ADAPTATIONS) else f"invalid ({a})"

    @property
    def filter_order(self) -> int:
        """Order n_f of the low-pass F in the Δ_h estimate (0: no estimate)."""
        return self.sizes["n_f"]

    @property
    def dims(self) -> tuple[int, int, int, int, int]:
        return (self.r, self.n_c, self.n_ybar, self.n1, self.n2)

    def save_text(self, path) -> None:
        """Write the discrete parameters for C++ programs (``cpp/tools/design_file.hpp`` reads it).

        Line 1: ``aofc-design 1 r n_c n_ybar n1 n2 dt``; then ``name rows cols values…`` per parameter
        in :data:`PARAM_NAMES` order, row-major, each value in shortest round-trip form (exact).
        :meth:`load_text` reads it back. The file is written atomically (a temporary in the same
        folder, fsynced, renamed over ``path``): a reader sees the old file or the whole new one.
        """
        lines = ["aofc-design 1 " + " ".join(str(x) for x in self.dims) + f" {self.dt!r}"]
        for name in PARAM_NAMES:
            a = np.asarray(self.params[name], dtype=np.float64)
            rows, cols = (a.shape + (1, 1))[:2] if a.ndim else (1, 1)
            lines.append(f"{name} {rows} {cols} " + " ".join(repr(float(x)) for x in a.ravel()))
        design_text.write_atomic(path, "\n".join(lines) + "\n")

    @classmethod
    def load_text(cls, path) -> Design:
        """The design :meth:`save_text` wrote (``info`` empty), its parameters checked as
        ``Controller(design)`` checks them (:func:`aofc_rt.validation.validate`); a bad file raises
        :class:`aofc_rt.design_text.TextFileError` (a ValueError) naming the file, the line and the field.

        Examples
        --------
        >>> import os, tempfile
        >>> from aofc_rt import r50
        >>> d = r50.paper_design()
        >>> f = os.path.join(tempfile.mkdtemp(), "r50.design")
        >>> d.save_text(f)
        >>> Design.load_text(f).dims == d.dims
        True
        """
        dt, (r, n_c, n_ybar, n1, n2), params = design_text.read(path)
        try:
            design = cls(dt=dt, r=r, n_c=n_c, n_ybar=n_ybar, n1=n1, n2=n2,
                         nn_spacing=int(params["nn_spacing"]), act_delay=int(params["act_delay"]), params=params)
            validation.validate(design)
        except ValueError as exc:
            raise design_text.located(path, exc) from None
        return design


def _design_from_fields(fields: dict) -> Design:
    return Design(**fields)


def param_shapes(g: Design, filter_order: int | None = None) -> dict:
    """The shape of every parameter of a design with the dimensions of ``g`` (and its filter order,
    unless ``filter_order`` is given), in PARAM_NAMES order."""
    n_f = g.filter_order if filter_order is None else filter_order
    sz = spec.sizes(*g.dims, filter_order=n_f)
    return {p.name: spec.shape(p.shape, sz) for p in spec.PARAMS}


def _filter_order(params) -> int:
    """params["filter_order"] as the whole number >= 0 that sizes the filter's fields."""
    try:
        x = float(np.asarray(params["filter_order"], dtype=np.float64))
    except KeyError:
        raise ValueError("filter_order: missing from design.params") from None
    except (TypeError, ValueError, OverflowError) as exc:
        raise ValueError("filter_order: must be a whole number") from exc
    if not (0 <= x <= 1e9) or x != int(x):
        raise ValueError("filter_order: must be a whole number >= 0")
    return int(x)


def _fail(field: str, condition: str):
    raise ValueError(f"{field}: {condition}")


def _arr(field: str, x, shape) -> np.ndarray:
    try:
        a = np.array(x, dtype=np.float64)
    except (TypeError, ValueError):
        _fail(field, f"must be numeric with shape {shape}")
    if a.shape != tuple(shape):
        if a.size == int(np.prod(shape)) and a.ndim <= 1 and len(shape) <= 1:
            a = a.reshape(shape)
        else:
            _fail(field, f"has shape {a.shape}, expected {tuple(shape)}")
    if not np.all(np.isfinite(a)):
        _fail(field, "must be finite")
    return a


def _pos(field: str, x) -> float:
    x = float(_arr(field, x, ()))
    if not x > 0:
        _fail(field, f"must be positive, got {x}")
    return x


def _nonneg_int(field: str, x, minimum=0) -> int:
    if isinstance(x, bool) or not isinstance(x, (int, np.integer)) or x < minimum:
        _fail(field, f"must be an integer >= {minimum}, got {x!r}")
    return int(x)


def _hurwitz(field: str, A: np.ndarray) -> np.ndarray:
    ev = np.linalg.eigvals(A) if A.size else np.zeros(0)
    if ev.size and not np.all(ev.real < 0):
        _fail(field, f"must be Hurwitz, eigenvalues {np.round(ev, 4).tolist()}")
    return ev


def zoh(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation of x' = A x + B u (Van Loan's block exponential)."""
    n, m = A.shape[0], B.shape[1]
    if n == 0:
        return np.zeros((0, 0)), np.zeros((0, m))
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = B
    Md = scipy.linalg.expm(M * dt)
    return Md[:n, :n].copy(), Md[:n, n:].copy()


def companion(coeffs: np.ndarray) -> np.ndarray:
    """A of eq. 29 less b a: the chain of integrators with last row -coeffs (a_0 … a_{r-1})."""
    r = len(coeffs)
    A = np.zeros((r, r))
    A[:-1, 1:] = np.eye(r - 1)
    A[-1, :] = -np.asarray(coeffs)
    return A


def make(
    *,
    rate_hz: float,
    r: int,
    b0: float,
    a,
    inv_c,
    inv_cbar,
    d_r: float,
    rm_den,
    rm_num: float,
    C_e,
    A_c=None,
    B_c=None,
    c_c=None,
    d_c,
    q_lyap: float = 1.0,
    Q=None,
    observer_speed: float = 4.0,
    K=None,
    bbar_b0: bool = True,
    n1: int,
    n2: int,
    nn_spacing: int = 1,
    a_sigma,
    gamma_W: float,
    gamma_V: float,
    k_sigma: float,
    W0=None,
    V0=None,
    mu_scale=None,
    act_tau: float,
    act_delay: int,
    act_rate: float,
    act_pos: float,
    adaptive: bool = True,
    hedge: bool = True,
    y_com_max: float = math.inf,
    y_max: float = math.inf,
    ybar_max=None,
    W_max: float = 100.0,
    V_max: float = 100.0,
    nn_fade_s: float = 0.5,
    d_r_true: float | None = None,
    adaptation: str = "paper",
    filter_bandwidths=None,
    gamma_c: float = 100.0,
    info: Mapping[str, object] | None = None,
) -> Design:
    """Build and validate a discrete design.

    Each block is built, and its arguments checked, in this order (the first bad argument is the
    one named):

    - ``b0``, ``a`` (a_0 … a_{r-1}): the desired linearised system G_d = b0/D_d (eq. 8-9);
      ``inv_c`` (c_0 … c_r), ``inv_cbar`` ((r+1) × n_ybar), ``d_r``: the linear inversion model of
      eq. 7 with c_0 = 1, c̄_0 = 0 (eq. 13); ``d_r_true`` the true control effectiveness where known;
      ``C_e`` (n_m × r): row i picks the derivative of e that measured signal i gives (row 0 is e)
      (:func:`_inversion`);
    - ``rm_den`` (α_0 … α_{r-1}) and ``rm_num``: reference model y_RM^(r) = -Σ α_i y_RM^(i) + rm_num y_com
      (:func:`_reference_model`);
    - ``A_c, B_c, c_c, d_c``: the compensator of eq. 27 with input e_m (n_m measured error signals);
      ``bbar_b0``: B̄ = b̄ b0 (else b̄) (:func:`_compensator`);
    - ``observer_speed``: eigenvalues of Ā - K C̄ this many times Ā's, unless ``K`` is given;
      ``q_lyap``: Q = q_lyap I in Āᵀ P + P Ā = -Q, unless ``Q`` (symmetric positive definite,
      n_e × n_e) is given (:func:`_observer`);
    - NN: window ``n1``, spacing ``nn_spacing`` (d) [samples], ``n2`` hidden neurons with potentials
      ``a_sigma`` (eq. 79), learning rates Γ_W = gamma_W I, Γ_V = gamma_V I, σ-modification gain
      ``k_sigma``, anchors ``W0``, ``V0``, input scaling ``mu_scale`` (:func:`_nn`);
    - controller actuator model for PCH: lag ``act_tau`` [s], ``act_delay`` [samples], rate limit
      ``act_rate`` [unit/s], position limit ``act_pos``; ``hedge`` (:func:`_actuator_model`);
    - guards: samples with |y_com| > ``y_com_max``, |y| > ``y_max`` or |ȳ_i| > ``ybar_max[i]`` are
      rejected (+Inf: never); ‖W‖_F <= ``W_max``, ‖V‖_F <= ``V_max`` (projection); the NN's share of v
      ramps over ``nn_fade_s`` seconds when it is engaged or disengaged at run time (:func:`_guards`);
    - the weight law (:func:`_adaptation`), beyond the paper (docs/paper.md, "Beyond the paper"):
      ``adaptation`` is ``"paper"`` (eq. 66), ``"composite"`` (eq. 66 plus a fit of the NN to the
      hedged-error estimate Δ̂_h through the filtered regressor φ = F[σ̄], gain ``gamma_c`` = Γ_c) or
      ``"observer"`` (no NN: v_ad = Δ̂_h, a disturbance observer). Δ̂_h = F[(Σ a_i y^(i))/b0 - (û +
      inv_y y + inv_ybar·ȳ)/inv_v] with F(s) = Π ω_i/(s + ω_i), ``filter_bandwidths`` the ω_i
      [rad/s] (its order at least r minus the highest measured derivative); none (the default for
      ``"paper"``) gives no estimate. Defaults: (40, 40) for ``"composite"``, (100, 100, 30) for
      ``"observer"``. ``adaptive`` engages the NN from the start.

    A bad argument raises ``ValueError("field: condition")``.

    Examples
    --------
    A first-order loop (r = 1) with a proportional compensator:

    >>> from aofc_rt import design
    >>> d = design.make(rate_hz=100, r=1, b0=2.0, a=[2.0], inv_c=[1.0, 0.5], inv_cbar=[], d_r=4.0,
    ...                 rm_den=[5.0], rm_num=5.0, C_e=[[1.0]], d_c=[1.0], n1=2, n2=3,
    ...                 a_sigma=[1.0, 1.0, 1.0], gamma_W=10.0, gamma_V=5.0, k_sigma=1.0,
    ...                 act_tau=0.02, act_delay=1, act_rate=5.0, act_pos=0.5)
    >>> d.dims, d.dt, d.adaptation
    ((1, 0, 0, 2, 3), 0.01, 'paper')
    >>> design.make(rate_hz=-1, r=1, b0=2.0, a=[2.0], inv_c=[1.0, 0.5], inv_cbar=[], d_r=4.0,
    ...             rm_den=[5.0], rm_num=5.0, C_e=[[1.0]], d_c=[1.0], n1=2, n2=3,
    ...             a_sigma=[1.0, 1.0, 1.0], gamma_W=10.0, gamma_V=5.0, k_sigma=1.0,
    ...             act_tau=0.02, act_delay=1, act_rate=5.0, act_pos=0.5)
    Traceback (most recent call last):
        ...
    ValueError: rate_hz: must be positive, got -1.0
    """
    dt = 1.0 / _pos("rate_hz", rate_hz)
    r = _nonneg_int("r", r, 1)
    inv = _inversion(r, b0=b0, a=a, inv_c=inv_c, inv_cbar=inv_cbar, C_e=C_e, d_r=d_r, d_r_true=d_r_true)
    rm = _reference_model(dt, r, inv.b0, rm_den=rm_den, rm_num=rm_num)
    comp = _compensator(dt, inv, A_c=A_c, B_c=B_c, c_c=c_c, d_c=d_c, bbar_b0=bbar_b0)
    obs = _observer(dt, comp, observer_speed=observer_speed, K=K, q_lyap=q_lyap, Q=Q)
    nn = _nn(dt, r, comp.n_c, inv.n_ybar, n1=n1, n2=n2, nn_spacing=nn_spacing, a_sigma=a_sigma,
             gamma_W=gamma_W, gamma_V=gamma_V, k_sigma=k_sigma, W0=W0, V0=V0, mu_scale=mu_scale)
    act = _actuator_model(dt, inv, act_tau=act_tau, act_delay=act_delay, act_rate=act_rate, act_pos=act_pos,
                          hedge=hedge)
    guards = _guards(dt, inv.n_ybar, nn, y_com_max=y_com_max, y_max=y_max, ybar_max=ybar_max, W_max=W_max,
                     V_max=V_max, nn_fade_s=nn_fade_s)
    law = _adaptation(dt, inv, adaptive=adaptive, adaptation=adaptation, filter_bandwidths=filter_bandwidths,
                      gamma_c=gamma_c)

    blocks = (rm, inv, comp, obs, nn, act, guards, law)
    parts = {name: value for b in blocks for name, value in b.params.items()}
    assert len(parts) == sum(len(b.params) for b in blocks) and set(parts) == set(PARAM_NAMES), \
        "make() must fill each of the core's parameters once"
    params = {name: parts[name] for name in PARAM_NAMES}
    for p in spec.PARAMS:  # a bound may be +inf (no bound); everything else must come out finite
        if p.kind != "bound" and not np.all(np.isfinite(params[p.name])):
            _fail(p.name, "computed value is not finite")
    meta = {"Abar": comp.Abar, "Cbar": comp.Cbar, "K": obs.K, "P": obs.P, "Bbar": comp.Bbar, "A_rm": rm.A_rm,
            "eig_Abar": comp.ev, "eig_Atil": obs.eig_Atil,
            "gamma_W": nn.gamma_W, "gamma_V": nn.gamma_V, "k_sigma": nn.k_sigma, "q_lyap": obs.q_lyap, "Q": obs.Q,
            "act_tau": act.act_tau, "act_rate": act.act_rate, "d_r": inv.d_r,
            "adaptation": adaptation, "filter_bandwidths": law.est["bandwidths"], "gamma_c": law.gamma_c,
            "estimate_tf": law.est["tf"]}
    meta.update(info or {})
    return Design(dt=dt, r=r, n_c=comp.n_c, n_ybar=inv.n_ybar, n1=nn.n1, n2=nn.n2, nn_spacing=nn.nn_spacing,
                  act_delay=act.act_delay,
                  params={k: np.array(v, dtype=np.float64, order="C") for k, v in params.items()}, info=meta)


def _inversion(r: int, *, b0, a, inv_c, inv_cbar, C_e, d_r, d_r_true) -> types.SimpleNamespace:
    """The desired dynamics, the linear inversion model and the measured error signals.

    The desired linearised system G_d = b0/D_d, D_d = s^r + Σ a_i s^i (eq. 8-10); the inversion of
    eq. 13, u = (b0 v - Σᵢ₌₀ʳ aᵢ (cᵢ y + c̄ᵢ ȳ)) / d_r with a_r = 1, c_0 = 1, c̄_0 = 0, stored as
    ``inv_v`` = b0/d_r, ``inv_y`` and ``inv_ybar``; ``d_r`` must share the sign of the true control
    effectiveness and exceed half its magnitude where that is known (eq. 20-23). ``C_e``'s row i
    picks the derivative of e that measured signal i gives (row 0: e itself).
    """
    b0 = float(_arr("b0", b0, ()))
    if b0 == 0:
        _fail("b0", "must be non-zero")
    a = _arr("a", a, (r,))
    inv_c = _arr("inv_c", inv_c, (r + 1,))
    if inv_c[0] != 1.0:
        _fail("inv_c", "c_0 must be 1 (h_0 = y, eq. 13)")
    C_e = np.atleast_2d(_arr("C_e", C_e, np.shape(C_e)))
    if C_e.shape[1] != r:
        _fail("C_e", f"has {C_e.shape[1]} columns, expected r = {r}")
    n_m = C_e.shape[0]
    n_ybar = n_m - 1
    if not np.array_equal(C_e[0], np.eye(r)[0]):
        _fail("C_e", "row 0 must pick e itself")
    if np.size(inv_cbar) == (r + 1) * n_ybar:  # a flat sequence of the right size, or [] for no ȳ
        inv_cbar = np.reshape(np.asarray(inv_cbar, dtype=float), (r + 1, n_ybar))
    inv_cbar = _arr("inv_cbar", inv_cbar, (r + 1, n_ybar))
    if np.any(inv_cbar[0] != 0):
        _fail("inv_cbar", "c̄_0 must be 0 (eq. 13)")
    d_r = float(_arr("d_r", d_r, ()))
    if d_r == 0:
        _fail("d_r", "control effectiveness estimate must be non-zero")
    if d_r_true is not None:
        d_r_true = float(_arr("d_r_true", d_r_true, ()))
        if np.sign(d_r) != np.sign(d_r_true):
            _fail("d_r", f"sign differs from the true control effectiveness {d_r_true} (eq. 21)")
        if not abs(d_r) > 0.5 * abs(d_r_true):
            _fail("d_r", f"|d_r| = {abs(d_r):.6g} must exceed half the true |{d_r_true:.6g}| (eq. 22-23)")
    a_full = np.append(a, 1.0)
    params = {"a": a, "b0": np.array(b0),
              "inv_v": np.array(b0 / d_r), "inv_y": np.array(float(a_full @ inv_c) / d_r),
              "inv_ybar": (a_full @ inv_cbar) / d_r, "C_e": C_e}
    return types.SimpleNamespace(params=params, r=r, b0=b0, a=a, C_e=C_e, n_m=n_m, n_ybar=n_ybar, d_r=d_r)


def _reference_model(dt: float, r: int, b0: float, *, rm_den, rm_num) -> types.SimpleNamespace:
    """The reference model, y_RM^(r) = -Σ α_i y_RM^(i) + rm_num y_com (eq. 24), with the hedge.

    Its state x_RM = [y_RM … y_RM^(r-1)] has the companion matrix of ``rm_den`` (Hurwitz); the hedge
    -b0 v_h enters the highest derivative (eq. 50-51). Discretised by ZOH with [y_com, v_h] held:
    ``Gamma_rm``'s columns are the command's and the hedge's.
    """
    rm_den = _arr("rm_den", rm_den, (r,))
    rm_num = float(_arr("rm_num", rm_num, ()))
    A_rm = companion(rm_den)
    _hurwitz("rm_den", A_rm)
    Phi_rm, Gamma_rm = zoh(A_rm, np.column_stack([rm_num * np.eye(r)[:, -1], -b0 * np.eye(r)[:, -1]]), dt)
    params = {"Phi_rm": Phi_rm, "Gamma_rm": Gamma_rm, "rm_a": rm_den, "rm_b": np.array(rm_num)}
    return types.SimpleNamespace(params=params, A_rm=A_rm)


def _compensator(dt: float, inv: types.SimpleNamespace, *, A_c, B_c, c_c, d_c, bbar_b0: bool) -> types.SimpleNamespace:
    """The linear compensator and the tracking-error dynamics it gives.

    The compensator of eq. 27, η' = A_c η + B_c e_m, v_dc = c_c η + d_c e_m, driven by the measured
    error signals e_m = C_e e (none of A_c, B_c, c_c: n_c = 0, a static gain); the error dynamics
    E' = Ā E + B̄ (v_ad - Δ) of eq. 28-31 with E = [e, …, e^(r-1), η] must be stable (Ā Hurwitz);
    C̄ gives z = [e_m, η] (eq. 32); B̄ = b̄ b0 (eq. 64's derivation) or b̄ (``bbar_b0`` false).
    The compensator is discretised by ZOH.
    """
    r, b0, C_e, n_m = inv.r, inv.b0, inv.C_e, inv.n_m
    n_c = 0 if A_c is None else int(np.shape(A_c)[0])
    A_c = _arr("A_c", np.zeros((0, 0)) if A_c is None else A_c, (n_c, n_c))
    B_c = _arr("B_c", np.zeros((0, n_m)) if B_c is None else B_c, (n_c, n_m))
    c_c = _arr("c_c", np.zeros(0) if c_c is None else c_c, (n_c,))
    d_c = _arr("d_c", d_c, (n_m,))
    # Tracking error dynamics, eq. 28-30, with the compensator driven by e_m = C_e e.
    n_e = r + n_c
    A, bvec, acoef = companion(np.zeros(r)), np.eye(r)[:, -1], inv.a
    Abar = np.zeros((n_e, n_e))
    Abar[:r, :r] = A - np.outer(bvec, b0 * (d_c @ C_e) + acoef)
    Abar[:r, r:] = -b0 * np.outer(bvec, c_c)
    Abar[r:, :r] = B_c @ C_e
    Abar[r:, r:] = A_c
    ev = _hurwitz("Abar (compensator: d_c, A_c, B_c, c_c)", Abar)
    Cbar = np.zeros((n_m + n_c, n_e))
    Cbar[:n_m, :r] = C_e
    Cbar[n_m:, r:] = np.eye(n_c)
    bbar = np.zeros(n_e)
    bbar[r - 1] = 1.0
    Bbar = bbar * (b0 if bbar_b0 else 1.0)
    Phi_c, Gamma_c = zoh(A_c, B_c, dt)
    params = {"Phi_c": Phi_c, "Gamma_c": Gamma_c, "c_c": c_c, "d_c": d_c}
    return types.SimpleNamespace(params=params, n_c=n_c, n_e=n_e, Abar=Abar, ev=ev, Cbar=Cbar, Bbar=Bbar)


def _observer(dt: float, comp: types.SimpleNamespace, *, observer_speed, K, q_lyap, Q) -> types.SimpleNamespace:
    """The observer of the tracking error and the P of the weight laws.

    Ê' = Ā Ê + K (z - C̄ Ê) (eq. 33-34) with Ā - K C̄ Hurwitz: K places its eigenvalues
    ``observer_speed`` times Ā's unless given. P solves Āᵀ P + P Ā = -Q (the error dynamics'
    Lyapunov equation, eq. 64 read with Ā: docs/notes.md), Q = ``q_lyap`` I unless given; the weight
    laws use P B̄ (``PB``). The observer is discretised by ZOH with z held.
    """
    Abar, Cbar, ev, n_e = comp.Abar, comp.Cbar, comp.ev, comp.n_e
    # Observer gain (eq. 33-34): eigenvalues observer_speed times faster than Ā's.
    if K is None:
        poles = _distinct(_pos("observer_speed", observer_speed) * ev)
        K = scipy.signal.place_poles(Abar.T, Cbar.T, poles).gain_matrix.T
    K = _arr("K", K, (n_e, Cbar.shape[0]))
    Atil = Abar - K @ Cbar
    _hurwitz("K (Abar - K Cbar)", Atil)
    q_lyap = _pos("q_lyap", q_lyap)
    Q = q_lyap * np.eye(n_e) if Q is None else _arr("Q", Q, (n_e, n_e))
    if not (np.array_equal(Q, Q.T) and np.all(np.linalg.eigvalsh(Q) > 0)):
        _fail("Q", "must be symmetric positive definite")
    P = scipy.linalg.solve_continuous_lyapunov(Abar.T, -Q)
    Phi_o, Gamma_o = zoh(Atil, K, dt)
    params = {"Phi_o": Phi_o, "Gamma_o": Gamma_o, "PB": P @ comp.Bbar}
    return types.SimpleNamespace(params=params, K=K, P=P, q_lyap=q_lyap, Q=Q,
                                 eig_Atil=np.linalg.eigvals(Atil) if n_e else ev)


def _nn(dt: float, r: int, n_c: int, n_ybar: int, *, n1, n2, nn_spacing, a_sigma, gamma_W, gamma_V, k_sigma,
        W0, V0, mu_scale) -> types.SimpleNamespace:
    """The single-hidden-layer NN and its learning rates.

    Inputs μ: the bias, n1 - r past pseudo-controls and n1 outputs, ``nn_spacing`` samples apart
    (eq. 38), scaled by ``mu_scale``; ``n2`` sigmoids of potentials ``a_sigma`` (eq. 79); v_ad =
    Wᵀ σ̄(Vᵀ μ) (eq. 36-39), the weights leaking towards the anchors ``W0``, ``V0``
    (:func:`_sigma_modification`, eq. 66).
    """
    n1 = _nonneg_int("n1", n1, r + 1)
    n2 = _nonneg_int("n2", n2, 1)
    nn_spacing = _nonneg_int("nn_spacing", nn_spacing, 1)
    n_mu = spec.sizes(r, n_c, n_ybar, n1, n2)["n_mu"]
    a_sigma = _arr("a_sigma", a_sigma, (n2,))
    if not np.all(a_sigma > 0):
        _fail("a_sigma", "activation potentials must be positive")
    law = _sigma_modification(dt, n2, n_mu, gamma_W=gamma_W, gamma_V=gamma_V, k_sigma=k_sigma)
    W0 = _arr("W0", np.zeros(n2 + 1) if W0 is None else W0, (n2 + 1,))
    V0 = _arr("V0", np.zeros((n_mu, n2)) if V0 is None else V0, (n_mu, n2))
    mu_scale = _arr("mu_scale", np.ones(n_mu) if mu_scale is None else mu_scale, (n_mu,))
    params = {"a_sigma": a_sigma, "mu_scale": mu_scale, "W0": W0, "V0": V0, **law.params,
              "nn_spacing": np.array(float(nn_spacing))}
    return types.SimpleNamespace(params=params, n1=n1, n2=n2, nn_spacing=nn_spacing, W0=W0, V0=V0,
                                 gamma_W=law.gamma_W, gamma_V=law.gamma_V, k_sigma=law.k_sigma)


def _sigma_modification(dt: float, n2: int, n_mu: int, *, gamma_W, gamma_V, k_sigma) -> types.SimpleNamespace:
    """The weight laws' σ-modification (eq. 66), integrated exactly in its leakage.

    Ẇ = -Γ_W (grad + k (W - W0)) with the learning term held over the sample gives
    W+ = W0 + λ (W - W0) - (1 - λ)/k · grad, λ = exp(-Γ k T): stable at any sample rate, where
    forward Euler is not at 100 Hz (docs/notes.md); the same for V with Γ_V.
    """
    gamma_W = _pos("gamma_W", gamma_W)
    gamma_V = _pos("gamma_V", gamma_V)
    k_sigma = _pos("k_sigma", k_sigma)
    lam_W = math.exp(-gamma_W * k_sigma * dt)
    lam_V = math.exp(-gamma_V * k_sigma * dt)
    params = {"lambda_W": np.full(n2 + 1, lam_W), "g_W": np.full(n2 + 1, (1.0 - lam_W) / k_sigma),
              "lambda_V": np.full(n_mu, lam_V), "g_V": np.full(n_mu, (1.0 - lam_V) / k_sigma)}
    return types.SimpleNamespace(params=params, gamma_W=gamma_W, gamma_V=gamma_V, k_sigma=k_sigma)


def _actuator_model(dt: float, inv: types.SimpleNamespace, *, act_tau, act_delay, act_rate, act_pos,
                    hedge: bool) -> types.SimpleNamespace:
    """The controller's own actuator model and the hedge (pseudo-control hedging, Fig. 2).

    û follows the delayed command through the first-order lag ``act_tau`` discretised exactly
    (``act_alpha`` = 1 - exp(-T/τ)), then the rate limit per sample and the position limit; the hedge
    is v_h = (d_r/b0)(u_cmd - û) (eq. 49 with a linear ĥ_r), off when ``hedge`` is false.
    """
    act_tau = _pos("act_tau", act_tau)
    act_delay = _nonneg_int("act_delay", act_delay)
    act_rate = _pos("act_rate", act_rate)
    act_pos = _pos("act_pos", act_pos)
    params = {"hedge_gain": np.array(inv.d_r / inv.b0),
              "act_alpha": np.array(-math.expm1(-dt / act_tau)), "act_rate_step": np.array(act_rate * dt),
              "act_pos": np.array(act_pos), "act_delay": np.array(float(act_delay)),
              "hedge": np.array(1.0 if hedge else 0.0)}
    return types.SimpleNamespace(params=params, act_tau=act_tau, act_delay=act_delay, act_rate=act_rate)


def _guards(dt: float, n_ybar: int, nn: types.SimpleNamespace, *, y_com_max, y_max, ybar_max, W_max, V_max,
            nn_fade_s) -> types.SimpleNamespace:
    """The guards (beyond the paper; docs/notes.md): the bounds beyond which a sample is rejected
    (+inf: none; never NaN or <= 0), the projection radii of W and V (which the anchors must lie
    within), and the per-sample step of the NN's fade when it is engaged or disengaged."""
    def _bound(field, x, shape=()):
        b = np.array(x, dtype=np.float64)
        if b.shape != shape:
            _fail(field, f"has shape {b.shape}, expected {shape}")
        if not np.all(b > 0):
            _fail(field, "must be positive (+inf for no bound)")
        return b
    y_com_max = _bound("y_com_max", y_com_max)
    y_max = _bound("y_max", y_max)
    ybar_max = _bound("ybar_max", np.full(n_ybar, math.inf) if ybar_max is None else ybar_max, (n_ybar,))
    W_max, V_max = _pos("W_max", W_max), _pos("V_max", V_max)
    if not np.linalg.norm(nn.W0) <= W_max:
        _fail("W0", f"norm {np.linalg.norm(nn.W0):.6g} exceeds W_max")
    if not np.linalg.norm(nn.V0) <= V_max:
        _fail("V0", f"norm {np.linalg.norm(nn.V0):.6g} exceeds V_max")
    nn_fade_step = min(1.0, dt / _pos("nn_fade_s", nn_fade_s))
    params = {"y_com_max": y_com_max, "y_max": y_max, "ybar_max": ybar_max,
              "W_max": np.array(W_max), "V_max": np.array(V_max), "nn_fade_step": np.array(nn_fade_step)}
    return types.SimpleNamespace(params=params)


def _adaptation(dt: float, inv: types.SimpleNamespace, *, adaptive: bool, adaptation, filter_bandwidths,
                gamma_c) -> types.SimpleNamespace:
    """The weight law and the hedged-error estimate Δ̂_h (beyond the paper; docs/paper.md).

    ``"paper"``: eq. 66 alone; ``"composite"``: eq. 66 then the exact solution over the sample of
    Ẇ = -Γ_c φ (φᵀW - Δ̂_h), φ = F[σ̄] (``gamma_c_dt`` = Γ_c T); ``"observer"``: no NN, v_ad = Δ̂_h.
    Δ̂_h = F[(Σ a_i y^(i))/b0 - (û + inv_y y + inv_ybar·ȳ)/inv_v] estimates the hedged inversion
    error Δ_h = Δ + v_h that drives the error dynamics (for the R-50, eq. 78's Δ: docs/paper.md),
    through the low-pass F (:func:`estimate_filter`); the last two laws need it.
    ``adaptive`` engages the NN from the first step.
    """
    if adaptation not in spec.ADAPTATIONS:
        _fail("adaptation", f"must be one of {', '.join(map(repr, spec.ADAPTATIONS))}, got {adaptation!r}")
    if filter_bandwidths is None:
        filter_bandwidths = _DEFAULT_BANDWIDTHS[adaptation]
    gamma_c = float(_arr("gamma_c", gamma_c, ()))
    if not gamma_c >= 0:
        _fail("gamma_c", "must be >= 0")
    r, a, b0, d_r = inv.r, inv.a, inv.b0, inv.d_r
    est = estimate_filter(r=r, a=a, b0=b0, C_e=inv.C_e, inv_v=b0 / d_r,
                          inv_y=float(inv.params["inv_y"]), inv_ybar=inv.params["inv_ybar"],
                          bandwidths=filter_bandwidths, dt=dt)
    if adaptation != "paper" and est["n_f"] == 0:
        _fail("filter_bandwidths", f"adaptation {adaptation!r} needs the Δ_h estimate: give at least one bandwidth")
    params = {"adaptive": np.array(1.0 if adaptive else 0.0),
              "adaptation": np.array(float(spec.ADAPTATIONS.index(adaptation))),
              "filter_order": np.array(float(est["n_f"])),
              "Phi_h": est["Phi_h"], "Gamma_h": est["Gamma_h"], "c_h": est["c_h"], "d_h": est["d_h"],
              "Phi_F": est["Phi_F"], "Gamma_F": est["Gamma_F"], "c_F": est["c_F"], "gamma_c_dt": np.array(gamma_c * dt)}
    return types.SimpleNamespace(params=params, est=est, gamma_c=gamma_c)


_DEFAULT_BANDWIDTHS = {"paper": (), "composite": (40.0, 40.0), "observer": (100.0, 100.0, 30.0)}


def estimate_filter(*, r: int, a, b0: float, C_e, inv_v: float, inv_y: float, inv_ybar, bandwidths, dt: float) -> dict:
    """The Δ_h estimate and F, as discrete state-space parameters (estimator.hpp).

    Δ̂_h = Σ_k F(s) N_k(s) [ζ_k], ζ = [y, ȳ, û]: each y^(i) in Σ a_i y^(i)/b0 (a_r = 1) is taken
    from the measured signal of the highest derivative order j <= i (ȳ_k = C_e[1+k, j] y^(j): each
    row of C_e picks one derivative) times s^(i-j), which F's order must cover, so that no signal is
    differentiated numerically; the inversion model adds -inv_y/inv_v, -inv_ybar/inv_v and -1/inv_v.
    One realisation of the n_zeta-input system (observable canonical form) and one of F alone (the
    regressor's filter, scipy.signal.tf2ss), both by ZOH. Returns the parameters,
    ``n_f``, ``bandwidths`` and ``tf`` (the numerators N_k F and F's denominator, for reports).
    """
    bw = np.atleast_1d(np.asarray(bandwidths, dtype=np.float64))
    if bw.ndim != 1 or not np.all(np.isfinite(bw)) or not np.all(bw > 0):
        _fail("filter_bandwidths", "must be positive finite numbers [rad/s]")
    n_f = int(bw.size)
    C_e = np.atleast_2d(np.asarray(C_e, dtype=np.float64))
    n_ybar = C_e.shape[0] - 1
    n_zeta = n_ybar + 2
    empty = {"n_f": 0, "bandwidths": (), "tf": None, "Phi_h": np.zeros((0, 0)), "Gamma_h": np.zeros((0, n_zeta)),
             "c_h": np.zeros(0), "d_h": np.zeros(0), "Phi_F": np.zeros((0, 0)), "Gamma_F": np.zeros(0),
             "c_F": np.zeros(0)}
    if n_f == 0:
        return empty
    # The derivative order each measured signal gives and its coefficient.
    orders, coefs = [0], [1.0]
    for k in range(n_ybar):
        nz = np.flatnonzero(C_e[1 + k])
        if nz.size != 1:
            _fail("C_e", f"row {1 + k} must pick one derivative of e for the Δ_h estimate")
        orders.append(int(nz[0]))
        coefs.append(float(C_e[1 + k, nz[0]]))
    den = np.real(np.poly(-bw))                 # (s + ω_1) … (s + ω_n)
    gain = float(np.prod(bw))                   # F(0) = 1
    num = np.zeros((n_zeta, n_f + 1))           # N_k(s) F(s) numerators, highest power first
    a_full = np.append(np.asarray(a, dtype=np.float64), 1.0)
    for i in range(r + 1):
        if a_full[i] == 0:
            continue
        j = max(o for o in orders if o <= i)
        k = orders.index(j)
        if i - j > n_f:
            _fail("filter_bandwidths", f"order {n_f} is below the {i - j} derivatives of the measured y^({j}) "
                                       f"that the estimate needs (r = {r})")
        num[k, n_f - (i - j)] += gain * a_full[i] / (b0 * coefs[k])
    num[0, n_f] -= gain * inv_y / inv_v
    for k in range(n_ybar):
        num[1 + k, n_f] -= gain * float(inv_ybar[k]) / inv_v
    num[n_ybar + 1, n_f] -= gain / inv_v
    # Observable canonical form of the n_zeta-input system over den (the transpose of tf2ss's
    # controllable form), built from the coefficients directly: tf2ss would drop leading numerator
    # columns below 1e-14 in magnitude, legitimate ones included.
    A_h = np.zeros((n_f, n_f))
    A_h[:, 0] = -den[1:]
    A_h[:-1, 1:] = np.eye(n_f - 1)
    D = num[:, 0].copy()                             # feedthrough: the s^n_f coefficients
    B_h = (num[:, 1:] - np.outer(D, den[1:])).T      # n_f x n_zeta, highest power first
    Phi_h, Gamma_h = zoh(A_h, B_h, dt)
    A_F, B_F, C_F, _ = scipy.signal.tf2ss([gain], den)
    Phi_F, Gamma_F = zoh(A_F, B_F, dt)
    return {"n_f": n_f, "bandwidths": tuple(float(x) for x in bw), "tf": {"num": num, "den": den},
            "Phi_h": Phi_h, "Gamma_h": Gamma_h, "c_h": np.eye(n_f)[0], "d_h": D,
            "Phi_F": Phi_F, "Gamma_F": Gamma_F[:, 0].copy(), "c_F": C_F[0].copy()}


def from_state_space(sys, *, horizon_s: float = 2.0, rtol: float = 1e-9) -> dict:
    """The inversion model of :func:`make` (``r``, ``d_r``, ``inv_c``, ``inv_cbar``, ``C_e``) from a linear model.

    ``sys`` is a continuous-time ``scipy.signal.StateSpace`` (or anything with ``A``, ``B``, ``C``,
    ``D`` and a ``dt`` of None or 0, such as a python-control ``StateSpace``) with one input u and
    outputs [y, ȳ_1, …], each ȳ_i a derivative of y (C_i = C_0 A^j, 1 <= j < r). The relative degree
    r is the first k with C_0 A^(k-1) B ≠ 0 (above ``rtol`` |C_0 A^(k-1)| |B|), and
    d_r = C_0 A^(r-1) B. Each y^(i) = C_0 A^i x, i = 1 … r, is replaced by its least-squares
    estimate from the measurements m = C x, weighted by the finite-horizon controllability Gramian
    W = ∫_0^T e^(At) B Bᵀ e^(Aᵀt) dt (T = ``horizon_s``; the spread of x that u produces), so
    c_i y + c̄_i ȳ = C_0 A^i W Cᵀ (C W Cᵀ)⁻¹ m; a derivative that is measured is kept exactly.
    ``make(**from_state_space(sys), ...)`` then takes the rest of the choices.
    """
    A, B, C, D = _state_space("sys", sys)
    n = A.shape[0]
    if np.any(D != 0):
        _fail("sys.D", "must be zero (relative degree >= 1)")
    horizon_s = _pos("horizon_s", horizon_s)
    c0 = C[0]
    rows, r = _markov_rows(A, B, c0, rtol)
    if r == 0:
        _fail("sys", "u does not reach y (C A^k B = 0 for every k < n)")
    d_r = float(rows[r - 1] @ B[:, 0])
    rows.append(rows[-1] @ A)                     # rows[i] = C_0 A^i, i = 0 … r
    C_e = np.zeros((C.shape[0], r))
    C_e[0, 0] = 1.0
    for i in range(1, C.shape[0]):
        j = [j for j in range(1, r) if np.allclose(C[i], rows[j], rtol=rtol, atol=rtol * np.max(np.abs(C[i])))]
        if not j:
            _fail("sys.C", f"output {i} is not a derivative y^(j), 1 <= j < r = {r}, of output 0")
        C_e[i, j[0]] = 1.0
    # The Gramian by the trapezoidal rule on e^(At) B (Van Loan's block exponential overflows for fast poles).
    steps = 400
    Phi = scipy.linalg.expm(A * (horizon_s / steps))
    x, W = B[:, 0].copy(), np.zeros((n, n))
    for k in range(steps + 1):
        W += (0.5 if k in (0, steps) else 1.0) * np.outer(x, x)
        x = Phi @ x
    W *= horizon_s / steps
    G = C @ W @ C.T
    if np.linalg.cond(G) > 1e12:
        _fail("sys", "the measurements are not independent over the horizon (C W Cᵀ singular)")
    K = np.stack(rows[1:]) @ W @ C.T @ np.linalg.inv(G)    # row i - 1: estimate of y^(i) from m
    inv_c = np.concatenate(([1.0], K[:, 0]))
    inv_cbar = np.vstack([np.zeros(C.shape[0] - 1), K[:, 1:]])
    return {"r": r, "d_r": d_r, "inv_c": inv_c, "inv_cbar": inv_cbar, "C_e": C_e}


def _markov_rows(A: np.ndarray, B: np.ndarray, c0: np.ndarray, rtol: float) -> tuple[list[np.ndarray], int]:
    """([C_0, C_0 A, …, C_0 A^(r−1)], r): the relative degree r of y = c0 x, the first k with
    C_0 A^(k−1) B ≠ 0 (0 when u never reaches y)."""
    rows = [c0]
    for k in range(1, A.shape[0] + 1):
        # Zero up to rounding: small against |C_0 A^(k-1)| |B|.
        if abs(float(rows[-1] @ B[:, 0])) > rtol * float(np.linalg.norm(rows[-1]) * np.linalg.norm(B)):
            return rows, k
        rows.append(rows[-1] @ A)
    return rows, 0


def _distinct(poles: np.ndarray) -> np.ndarray:
    """place_poles needs multiplicity <= rank(C̄); nudge repeated poles apart by 1 %."""
    out: list[complex] = []
    for p in poles:
        while any(abs(p - q) < 1e-9 * max(1.0, abs(p)) for q in out):
            p = p * 1.01
        out.append(p)
    return np.array(out)


def _channels(designs) -> tuple[Design, ...]:
    """``designs`` as the channels of one controller stepped at one rate (``MultiController``, the
    N-channel C API): a non-empty sequence of designs of one ``dt``; TypeError or ValueError naming
    the entry otherwise."""
    if isinstance(designs, Design) or not isinstance(designs, Sequence):
        raise TypeError(f"designs: must be a sequence of aofc_rt.design.Design, got {type(designs).__name__}")
    designs = tuple(designs)
    if not designs:
        raise ValueError("designs: must hold at least one design")
    for i, d in enumerate(designs):
        if not isinstance(d, Design):
            raise TypeError(f"designs[{i}]: must be an aofc_rt.design.Design, got {type(d).__name__}")
        if d.dt != designs[0].dt:
            raise ValueError(f"designs[{i}].dt: is {d.dt}, designs[0]'s is {designs[0].dt}: the channels "
                             "step together at one rate")
    return designs


def random_design(rng: np.random.Generator, r: int, n_c: int, n_ybar: int, n1: int, n2: int,
                  *, max_tries: int = 200, adaptation: str | None = None) -> Design:
    """A random valid design of the given dimensions (tests, fuzzing): stable choices throughout.

    ``adaptation``, when given, also draws the Δ_h estimate's filter: an order from the least the
    measurements allow to ``spec.FCAP``, bandwidths in [5, 100] rad/s, Γ_c in [10, 500]; none
    gives the paper's law and draws nothing more, so a seed's other draws do not depend on it."""
    def stable_poly(n, lo=0.5, hi=6.0):
        return np.real(np.poly(-rng.uniform(lo, hi, n)))[::-1][:-1]   # a_0 … a_{n-1}

    for _ in range(max_tries):
        n_m = 1 + n_ybar
        n_mu = spec.sizes(r, n_c, n_ybar, n1, n2)["n_mu"]
        W0, V0 = rng.normal(0, 0.1, n2 + 1), rng.normal(0, 0.1, (n_mu, n2))
        inv_cbar = rng.normal(0, 1, (r + 1, n_ybar))
        inv_cbar[0] = 0.0
        d_r = rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 50.0)
        kw = dict(
            rate_hz=float(rng.uniform(100, 500)), r=r, b0=float(rng.uniform(0.5, 5.0)), a=stable_poly(r),
            inv_c=np.concatenate(([1.0], rng.normal(0, 1, r))), inv_cbar=inv_cbar, d_r=d_r,
            rm_den=(den := stable_poly(r)), rm_num=float(den[0]), C_e=np.eye(r)[:n_m],
            A_c=np.diag(-rng.uniform(1, 10, n_c)) if n_c else None,
            B_c=rng.normal(0, 0.3, (n_c, n_m)) if n_c else None,
            c_c=rng.normal(0, 0.3, n_c) if n_c else None,
            d_c=rng.uniform(0.0, 0.5, n_m), q_lyap=float(rng.uniform(0.1, 2.0)),
            observer_speed=float(rng.uniform(2.0, 5.0)),
            n1=n1, n2=n2, nn_spacing=int(rng.integers(1, 4)), a_sigma=rng.uniform(0.2, 2.0, n2),
            gamma_W=float(rng.uniform(1, 20)), gamma_V=float(rng.uniform(1, 10)),
            k_sigma=float(rng.uniform(0.5, 5.0)),
            W0=W0, V0=V0,
            mu_scale=rng.uniform(0.5, 2.0, n_mu),
            act_tau=float(rng.uniform(0.005, 0.1)), act_delay=int(rng.integers(0, 8)),
            act_rate=float(rng.uniform(0.2, 3.0)), act_pos=float(rng.uniform(0.05, 0.5)),
            adaptive=bool(rng.random() < 0.85), hedge=bool(rng.random() < 0.85),
            y_com_max=float(rng.uniform(1.0, 2.0)), y_max=float(rng.uniform(1.0, 2.0)),
            ybar_max=rng.uniform(3.0, 4.0, n_ybar),
            W_max=float(np.linalg.norm(W0) * rng.uniform(1.2, 10.0) + 0.05),
            V_max=float(np.linalg.norm(V0) * rng.uniform(1.2, 10.0) + 0.05),
            nn_fade_s=float(rng.uniform(0.001, 1.0)),
        )
        if adaptation is not None:
            n_f = int(rng.integers(max(1, r - n_ybar), spec.FCAP + 1))
            kw.update(adaptation=adaptation, filter_bandwidths=rng.uniform(5.0, 100.0, n_f),
                      gamma_c=float(rng.uniform(10.0, 500.0)))
        try:
            return make(**kw)
        except ValueError:
            continue  # an unstable draw of Ā or Ā - K C̄: draw again
    raise RuntimeError(f"no valid random design for dims {(r, n_c, n_ybar, n1, n2)} in {max_tries} tries")


# ---- a recipe for any axis of any aircraft


class DesignWarning(UserWarning):
    """A design that builds but that the recipe's rules say will fly poorly (the message names the number)."""


@dataclasses.dataclass(frozen=True)
class Actuator:
    """The actuator between the controller's command and the surface, as :func:`for_plant` models it.

    ``tau`` [s]: first-order lag; ``delay`` [s]: transport delay (rounded to whole samples in the
    design); ``rate`` [unit/s]: rate limit; ``pos_min`` < 0 < ``pos_max``: travel about trim, in the
    command's unit. The controller's hedge models the symmetric travel min(-pos_min, pos_max).

    Examples
    --------
    >>> from aofc_rt.design import Actuator
    >>> Actuator(tau=0.05, delay=0.01, rate=1.0, pos_min=-0.4, pos_max=0.3).pos
    0.3
    >>> Actuator(tau=0.0)
    Traceback (most recent call last):
        ...
    ValueError: actuator.tau: must be positive and finite, got 0.0
    """

    tau: float
    delay: float = 0.0
    rate: float = math.inf
    pos_min: float = -math.inf
    pos_max: float = math.inf

    def __post_init__(self):
        for name in ("tau", "delay", "rate", "pos_min", "pos_max"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or math.isnan(v):
                _fail(f"actuator.{name}", f"must be a real number, got {v!r}")
        if not (0 < self.tau < math.inf):
            _fail("actuator.tau", f"must be positive and finite, got {self.tau}")
        if not (0 <= self.delay < math.inf):
            _fail("actuator.delay", f"must be >= 0 and finite, got {self.delay}")
        if not self.rate > 0:
            _fail("actuator.rate", f"must be positive, got {self.rate}")
        if not self.pos_min < 0 < self.pos_max:
            _fail("actuator.pos_min", f"travel must contain trim: pos_min < 0 < pos_max, got [{self.pos_min}, "
                  f"{self.pos_max}]")

    @property
    def pos(self) -> float:
        """The symmetric travel about trim that the hedge models."""
        return min(-float(self.pos_min), float(self.pos_max))

    def with_lag(self, sys) -> scipy.signal.StateSpace:
        """``sys`` (surface to outputs) with this actuator's lag in front: x = [x_sys, δ], u = δ_cmd."""
        A, B, C, D = _state_space("model", sys)
        n = A.shape[0]
        Aa = np.zeros((n + 1, n + 1))
        Aa[:n, :n], Aa[:n, n], Aa[n, n] = A, B[:, 0], -1.0 / self.tau
        Ba = np.zeros((n + 1, 1))
        Ba[n, 0] = 1.0 / self.tau
        Ca = np.zeros((C.shape[0], n + 1))
        Ca[:, :n] = C
        return scipy.signal.StateSpace(Aa, Ba, Ca, np.zeros((C.shape[0], 1)))


def _state_space(field: str, sys) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    if getattr(sys, "dt", None) not in (None, 0, 0.0):
        _fail(field, f"must be continuous-time, got dt = {sys.dt}")
    try:
        A, B, C, D = (np.atleast_2d(np.asarray(getattr(sys, k), dtype=np.float64)) for k in "ABCD")
    except (AttributeError, TypeError, ValueError):
        _fail(field, "must have real matrices A, B, C, D (a StateSpace)")
    n = A.shape[0]
    if A.shape != (n, n) or B.shape != (n, 1) or C.shape[1] != n or D.shape != (C.shape[0], 1) or n == 0:
        _fail(field, f"must have one input and n states, got A {A.shape}, B {B.shape}, C {C.shape}, D {D.shape}")
    for name, M in zip("ABCD", (A, B, C, D)):
        if not np.all(np.isfinite(M)):
            _fail(f"{field}.{name}", "must be finite")
    return A, B, C, D


#: The recipe's default reference-model bandwidth as a fraction of the actuator's, 1/τ.
BANDWIDTH_PER_ACTUATOR = 1.0 / 3.0


def _inverse_effort(airframe: scipy.signal.StateSpace, rm_den, rm_num: float, amplitude: float,
                    rate: float, horizon_s: float) -> tuple[float, float, float]:
    """(peak |δ|, peak |δ'|, time with |δ'| > ``rate``) of the surface that makes the airframe (surface
    to y) follow the reference model's response to a step of ``amplitude`` exactly: the step and
    impulse responses of G_rm(s) / G_air(s) over ``horizon_s``. Infinite when that inverse is
    improper or grows within the horizon (a zero of G_air right of 1/horizon_s)."""
    A, B, C, _ = _state_space("model", airframe)
    num, den = scipy.signal.ss2tf(A, B, C[:1], np.zeros((1, 1)))
    # The numerator's degree is n − k for the airframe's relative degree k (its first Markov parameter
    # C A^(k−1) B ≠ 0): the leading coefficients ss2tf leaves are rounding, and their spurious far
    # zeros would decide the inverse's stability.
    _, k = _markov_rows(A, B, C[0], 1e-9)
    if k == 0:
        return math.inf, math.inf, math.inf
    num = num[0][k:]
    inv_num = rm_num * np.asarray(den, dtype=float)
    inv_den = np.polymul(np.append(1.0, np.asarray(rm_den)[::-1]), num)
    # A zero of G_air in the right half-plane makes the exact inverse grow; one slower than the horizon
    # (a helicopter's speed coupling) grows too little to matter within it.
    if len(inv_num) >= len(inv_den) or np.any(np.roots(inv_den).real > 1.0 / horizon_s):
        return math.inf, math.inf, math.inf
    t = np.linspace(0.0, horizon_s, 4001)
    sys = scipy.signal.TransferFunction(inv_num, inv_den)
    _, pos = scipy.signal.step(sys, T=t)
    _, dpos = scipy.signal.impulse(sys, T=t)
    pos, dpos = np.abs(pos) * amplitude, np.abs(dpos) * amplitude
    return float(np.max(pos)), float(np.max(dpos)), float(np.count_nonzero(dpos > rate)) * (t[1] - t[0])


def _error_poles(r: int, w: float, pole_ratio: float) -> list[complex]:
    """The tracking error's poles for bandwidth ω: the reference model's pair ω(−0.8 ± 0.6j) and reals
    at −pole_ratio ω (further reals each 20 % faster), r of them."""
    if r == 1:
        return [complex(-w)]
    reals = [complex(-pole_ratio * w * 1.2 ** i) for i in range(r - 2)]
    return reals + [w * (-0.8 + 0.6j), w * (-0.8 - 0.6j)]


def _reference_poles(r: int, w: float, zeta: float) -> list[complex]:
    """The reference model's poles: a pair of natural frequency ω and damping ζ and reals at −2ω, r in all."""
    if r == 1:
        return [complex(-w)]
    return [complex(-2 * w)] * (r - 2) + list(np.roots([1, 2 * zeta * w, w ** 2]))


def for_plant(model, actuator: Actuator, rate_hz: float, *, adaptive: bool = True, hedge: bool = True,
              adaptation: str = "observer", bandwidth: float | None = None, amplitude: float | None = None,
              zeta: float = 0.8, pole_ratio: float = 2.0, integral: bool = True,
              n1: int = 5, nn_spacing_s: float = 0.02, n2: int = 5,
              a_sigma=(2.0, 1.6, 1.2, 0.8, 0.2), gamma_W: float = 50.0, gamma_V: float = 10.0,
              k_sigma: float = 5.0, q_lyap: float = 1.0, observer_speed: float = 4.0, horizon_s: float = 2.0,
              mu_ref: float | None = None, y_com_max: float = math.inf, y_max: float = math.inf, ybar_max=None,
              W_max: float = 20.0, V_max: float = 20.0, info: Mapping[str, object] | None = None,
              noise=None, noise_index_max: float = 1.5, **overrides) -> Design:
    """A design for one axis of an aircraft from its linear model and its actuator, by documented rules.

    ``model``: a continuous-time ``scipy.signal.StateSpace`` (or anything with ``A``, ``B``, ``C``,
    ``D``) from the surface (one input, relative to trim) to the outputs [y, ȳ_1, …], each ȳ_i a
    derivative of y. ``actuator``: an :class:`Actuator`; its lag is put in front of the model, so the
    plant's relative degree r is the airframe's plus one. The rules (docs/design-recipe.md):

    - reference model: order r, a pair of bandwidth ``bandwidth`` = ω and damping ``zeta``, further
      poles at −2ω, unit gain. ω defaults to :data:`BANDWIDTH_PER_ACTUATOR` / τ, lowered (never
      raised) until the surface that makes the airframe follow the reference model's response to a
      step of ``amplitude`` exactly stays within the actuator's travel and is on its rate limit for
      no longer than 1/ω;
    - desired dynamics a = [0, …, 0, p], b0 = p, and the compensator's d_c, so that the tracking
      error has the poles ω(−0.8 ± 0.6j) and −``pole_ratio`` ω (eq. 27-30); ``integral`` adds an
      integrator of e with a pole at −ω/2 (for r = 3 as two compensator states, the second unused,
      so that the compiled (3, 2, 1, n1, n2) controller flies it; n2 and ``a_sigma`` gain a neuron of
      potential 0.4 when left at their defaults);
    - the observer, the NN (``n1``, ``n2``, spacing ``nn_spacing_s`` in whole samples, learning rates,
      ``mu_ref`` scaling as :func:`aofc_rt.jsbsim.design` documents), the hedge's actuator model
      (lag, delay in whole samples, rate, the symmetric travel ``actuator.pos``) and the guards;
    - the law: ``adaptation`` defaults to ``"observer"`` with the hedged-error estimate's filter F of
      order 3 at 4ω (``filter_bandwidths`` = (4ω, 4ω, 4ω)), the same filter for ``"composite"``;
      measured on the project's aircraft set against the linear design it does no harm
      (docs/design-recipe.md, "The default law"); ``"paper"`` is eq. 66 as the paper gives it;
    - ``noise``: the sensors' white noise, a standard deviation per measurement (y, then each ȳ) or
      one for all; when given, ``info["noise_index"]`` is :func:`noise_index` of the design built, and
      a ``filter_bandwidths`` given in ``overrides`` whose index exceeds ``noise_index_max`` (1.5, the
      recipe's hold-rate criterion) draws a :class:`DesignWarning` naming both (a warning, not a
      refusal: the design is returned). Without ``noise`` nothing is computed and the design is the same;
    - ``overrides`` go to :func:`make` last.

    It refuses (``ValueError`` naming the field) a model it cannot invert or whose measured
    derivatives do not cover y … y^(r−2), and warns (:class:`DesignWarning`, naming the number) when
    a given ω breaks the actuator rule above for ``amplitude``, when the actuator's lag (ωτ > 0.5) or
    delay (ω T_D > 0.35 rad of phase) is large at ω, or when ω is more than ten times from the
    airframe's fastest mode.

    Examples
    --------
    A short-period pitch model, x = [α, q, θ], outputs [θ, q], behind a servo:

    >>> import scipy.signal
    >>> from aofc_rt.design import Actuator, for_plant
    >>> model = scipy.signal.StateSpace([[-1.2, 1.0, 0.0], [-6.0, -1.8, 0.0], [0.0, 1.0, 0.0]],
    ...                                 [[0.0], [-9.0], [0.0]], [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]],
    ...                                 [[0.0], [0.0]])
    >>> d = for_plant(model, Actuator(tau=0.05, delay=0.01, rate=1.0, pos_min=-0.4, pos_max=0.3), 100)
    >>> d.dims, d.adaptation, round(d.info["omega"], 3)
    ((3, 2, 1, 5, 6), 'observer', 6.667)
    """
    if not isinstance(actuator, Actuator):
        _fail("actuator", f"must be an aofc_rt.design.Actuator, got {type(actuator).__name__}")
    for name in ("rate", "pos_min", "pos_max"):
        if not math.isfinite(getattr(actuator, name)):
            _fail(f"actuator.{name}", "must be finite: the hedge models the actuator's limits")
    rate_hz = _pos("rate_hz", rate_hz)
    dt = 1.0 / rate_hz
    A0, B0, C0, D0 = _state_space("model", model)
    if np.any(D0 != 0):
        _fail("model.D", "must be zero (the surface does not reach the outputs directly)")
    airframe = scipy.signal.StateSpace(A0, B0, C0, D0)
    try:
        inv = from_state_space(actuator.with_lag(airframe), horizon_s=horizon_s)
    except ValueError as exc:       # the model with the actuator's lag in front: name it as the caller did
        raise ValueError(str(exc).replace("sys", "model", 1)) from None
    r = inv["r"]
    measured = [int(np.flatnonzero(row)[0]) for row in inv["C_e"]]
    missing = [j for j in range(r - 1) if j not in measured]
    if missing:
        _fail("model", f"relative degree {r} (with the actuator's lag) needs y and its derivatives up to "
              f"y^({r - 2}) measured; missing y^({missing[0]})")
    zeta = _pos("zeta", zeta)
    pole_ratio = _pos("pole_ratio", pole_ratio)
    if amplitude is not None:
        amplitude = _pos("amplitude", amplitude)
    notes: list[str] = []
    modes = np.abs(np.linalg.eigvals(A0))
    modes = modes[modes > 1e-6 * max(1.0, float(np.max(modes, initial=0.0)))]

    def rm_of(w):
        # rm_num: the product of the poles' magnitudes, unit gain (2 ω³ for r = 3).
        rm = np.real(np.poly(_reference_poles(r, w, zeta)))
        return rm[:0:-1], (w if r == 1 else 2.0 ** (r - 2) * w ** r)

    def effort(w):
        rm_den, rm_num = rm_of(w)
        assert amplitude is not None
        return _inverse_effort(airframe, rm_den, rm_num, amplitude, actuator.rate, max(horizon_s, 10.0 / w))

    def limits(w) -> list[str]:
        """What the actuator cannot follow at w: the surface beyond its travel, or on its rate limit
        for longer than the reference model's time constant 1/w."""
        pos, rate, t_over = effort(w)
        out = []
        if pos > actuator.pos:
            out.append(f"bandwidth {w:.4g} rad/s asks the surface for {pos:.4g} for a {amplitude:.4g} step, "
                       f"beyond its travel {actuator.pos:.4g}")
        if t_over > 1.0 / w:
            out.append(f"bandwidth {w:.4g} rad/s asks the surface for up to {rate:.4g}/s for a {amplitude:.4g} step, "
                       f"beyond the actuator's rate limit {actuator.rate:.4g}/s for {t_over:.3g} s "
                       "(more than 1/bandwidth)")
        return out

    problems: list[str] = []
    if bandwidth is None:
        w = BANDWIDTH_PER_ACTUATOR / actuator.tau
        if amplitude is not None and limits(w):
            lo, hi = w / 64.0, w
            if limits(lo):
                problems.append(f"no bandwidth down to {lo:.4g} rad/s lets the actuator follow a {amplitude:.4g} step")
            else:
                for _ in range(20):
                    mid = math.sqrt(lo * hi)
                    lo, hi = (mid, hi) if not limits(mid) else (lo, mid)
                notes.append(f"bandwidth lowered from {w:.4g} to {lo:.4g} rad/s so that the actuator follows "
                             f"a {amplitude:.4g} step")
            w = lo
    else:
        w = _pos("bandwidth", bandwidth)
        if amplitude is not None:
            problems += limits(w)
    if w * actuator.tau > 0.5:
        problems.append(f"bandwidth {w:.4g} rad/s is {w * actuator.tau:.3g} times the actuator's 1/tau "
                        f"({1 / actuator.tau:.4g} rad/s): above 0.5 its lag dominates the loop")
    if w * actuator.delay > 0.35:
        problems.append(f"bandwidth {w:.4g} rad/s with the actuator's delay {actuator.delay:.4g} s costs "
                        f"{math.degrees(w * actuator.delay):.3g} deg of phase (above 20)")
    if modes.size and not 0.1 <= w / float(np.max(modes)) <= 10.0:
        problems.append(f"bandwidth {w:.4g} rad/s is {w / float(np.max(modes)):.3g} times the airframe's "
                        f"fastest mode ({float(np.max(modes)):.4g} rad/s): outside 0.1 to 10")
    for msg in problems:
        warnings.warn(msg, DesignWarning, stacklevel=2)

    poles = _error_poles(r, w, pole_ratio)
    comp: dict[str, Any] = {}
    if integral:
        poles = poles + [complex(-0.5 * w)]
    den = np.real(np.poly(poles))
    p = float(den[1])
    # The error's characteristic polynomial s^r + p s^(r-1) + p Σ d_j s^j (times s, plus p K_I, with the
    # integrator): d_c's entry for the measured derivative j is den[r - j] / p (zero for j = r - 1,
    # which p already weighs).
    d_c = np.array([den[r - j] / p if j <= r - 2 else 0.0 for j in measured])
    if integral:
        K_I = float(den[r + 1]) / p
        ones = [1.0] + [0.0] * (len(measured) - 1)
        if r == 3:
            comp = dict(A_c=[[0.0, 0.0], [0.0, -pole_ratio * w]], B_c=[ones, ones], c_c=[K_I, 0.0])
        else:
            comp = dict(A_c=[[0.0]], B_c=[ones], c_c=[K_I])
        if n2 == 5 and len(a_sigma) == 5:
            n2, a_sigma = 6, (*a_sigma, 0.4)
    rm_den, rm_num = rm_of(w)
    if mu_ref is not None:
        mu_ref = _pos("mu_ref", mu_ref)
        n_v = n1 - r
        overrides.setdefault("mu_scale", [1.0] + [1.0 / (w ** r * mu_ref)] * n_v + [1.0 / mu_ref] * n1)
    filter_requested = "filter_bandwidths" in overrides
    if noise is not None:
        noise_index_max = _pos("noise_index_max", noise_index_max)
    if adaptation != "paper":
        overrides.setdefault("filter_bandwidths", (4.0 * w,) * 3)
    args: dict[str, Any] = dict(
        rate_hz=rate_hz, r=r, b0=p, a=[0.0] * (r - 1) + [p], inv_c=inv["inv_c"], inv_cbar=inv["inv_cbar"],
        d_r=inv["d_r"], rm_den=rm_den, rm_num=rm_num, C_e=inv["C_e"], d_c=d_c,
        q_lyap=q_lyap, observer_speed=observer_speed,
        n1=n1, n2=n2, nn_spacing=max(1, int(round(nn_spacing_s / dt))), a_sigma=a_sigma, gamma_W=gamma_W,
        gamma_V=gamma_V, k_sigma=k_sigma, act_tau=actuator.tau,
        act_delay=int(round(actuator.delay / dt)), act_rate=actuator.rate, act_pos=actuator.pos,
        adaptive=adaptive, hedge=hedge, adaptation=adaptation, y_com_max=y_com_max, y_max=y_max,
        ybar_max=ybar_max, W_max=W_max, V_max=V_max, **comp)
    args.update(overrides)
    meta: dict[str, Any] = {"p": p, "d_c": d_c, "omega": w, "zeta": zeta, "model": airframe,
                            "actuator": actuator, "inversion": inv, "recipe_notes": tuple(notes + problems)}
    meta["K_P"] = float(den[r]) / p                  # the gains on e and e' (d_c's, where measured)
    if r >= 2:
        meta["K_D"] = float(den[r - 1]) / p
    if integral:
        meta["K_I"] = K_I
    meta.update(args.pop("info", None) or {})
    meta.update(info or {})
    built = make(**args, info=meta)
    if noise is None:
        return built
    index = noise_index(built, noise)
    extra: dict[str, Any] = {"noise_index": index}
    if filter_requested and index > noise_index_max:
        msg = (f"filter_bandwidths {tuple(round(x, 4) for x in built.info['filter_bandwidths'])} rad/s drive "
               f"{index:.3g} times the linear law's noise-driven surface rate (noise index), above "
               f"noise_index_max {noise_index_max:.3g}")
        warnings.warn(msg, DesignWarning, stacklevel=2)
        extra["recipe_notes"] = (*built.info["recipe_notes"], msg)
    return dataclasses.replace(built, info={**built.info, **extra})


# ---- the noise index: how much declared sensor noise the estimate passes to the surface


def _law_map(g: Design, with_estimate: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The law of ``g`` with y_com = 0 as one discrete linear map from the measurements m = [y, ȳ] to
    u_cmd: (A, B, C, D) with X+ = A X + B m, u_cmd = C X + D m, X = [x_RM, η, û, u_hist, x_h]. Linear:
    the actuator model's rate and position limits are not reached (noise about a hold). With
    ``with_estimate`` v_ad = Δ̂_h (what the observer law flies; the composite law's NN once it fits
    Δ̂_h); without, v_ad = 0 (the linear law of the same design)."""
    p = g.params
    r, n_c, n_m, n_f, n_d = g.r, g.n_c, g.n_m, g.filter_order, g.act_delay
    i_rm, i_c, i_u, i_d, i_h = 0, r, r + n_c, r + n_c + 1, r + n_c + 1 + n_d
    n = i_h + n_f
    C_e = np.asarray(p["C_e"])
    # e_m = E_x X + E_m m;  v = V_x X + V_m m;  u_cmd = U_x X + U_m m.
    E_x, E_m = np.zeros((n_m, n)), -np.eye(n_m)
    E_x[:, i_rm:i_c] = C_e
    V_x, V_m = np.zeros(n), np.zeros(n_m)
    V_x[i_rm:i_c] = (np.asarray(p["a"]) - np.asarray(p["rm_a"])) / float(p["b0"])    # v_RM
    V_x[i_c:i_u] = p["c_c"]                                                            # v_dc
    V_x += np.asarray(p["d_c"]) @ E_x
    V_m += np.asarray(p["d_c"]) @ E_m
    if with_estimate and n_f:                                                          # - Δ̂_h, ζ = [m, û]
        d_h = np.asarray(p["d_h"])
        V_x[i_h:] -= p["c_h"]
        V_m -= d_h[:n_m]
        V_x[i_u] -= d_h[n_m]
    inv_m = np.concatenate(([float(p["inv_y"])], np.asarray(p["inv_ybar"])))
    U_x, U_m = float(p["inv_v"]) * V_x, float(p["inv_v"]) * V_m - inv_m
    A, B = np.zeros((n, n)), np.zeros((n, n_m))
    hedge = float(p["hedge_gain"]) if p["hedge"] != 0.0 else 0.0
    H_x, H_m = hedge * U_x, hedge * U_m                                                # v_h
    H_x[i_u] -= hedge
    G_rm = np.asarray(p["Gamma_rm"])[:, 1]
    A[i_rm:i_c, i_rm:i_c] = p["Phi_rm"]
    A[i_rm:i_c] += np.outer(G_rm, H_x)
    B[i_rm:i_c] = np.outer(G_rm, H_m)
    A[i_c:i_u, i_c:i_u] = p["Phi_c"]
    A[i_c:i_u] += np.asarray(p["Gamma_c"]) @ E_x
    B[i_c:i_u] = np.asarray(p["Gamma_c"]) @ E_m
    alpha = float(p["act_alpha"])                                                      # û+ = û + α (u_del - û)
    A[i_u, i_u] = 1.0 - alpha
    if n_d:
        A[i_u, i_d + n_d - 1] += alpha
        A[i_d] = U_x
        B[i_d] = U_m
        A[i_d + 1:i_h, i_d:i_h - 1] = np.eye(n_d - 1)
    else:
        A[i_u] += alpha * U_x
        B[i_u] = alpha * U_m
    if n_f:
        Gamma_h = np.asarray(p["Gamma_h"])
        A[i_h:, i_h:] = p["Phi_h"]
        A[i_h:, i_u] += Gamma_h[:, n_m]
        B[i_h:] = Gamma_h[:, :n_m]
    return A, B, U_x[None, :], U_m[None, :]


def _closed_loop(g: Design, law: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The law closed on the design's own model (``info["model"]`` behind ``info["actuator"]``'s lag and
    delay, ZOH at the design's rate, the delay in whole samples): (A, B, C, D) from the measurement
    noise n (m = the model's outputs + n) to the surface δ, the actuator's state."""
    Ac, Bc, Cc, Dc = law
    act = g.info["actuator"]
    A0, B0, C0, _ = _state_space("model", act.with_lag(g.info["model"]))
    Phi, Gam = zoh(A0, B0, g.dt)
    n_p, n_c, n_m = Phi.shape[0], Ac.shape[0], Bc.shape[1]
    n_d = int(round(act.delay / g.dt))
    n = n_c + n_p + n_d
    A, B = np.zeros((n, n)), np.zeros((n, n_m))
    # m = C0 x_p + n;  u_cmd = Cc X + Dc m.
    A[:n_c, :n_c], A[:n_c, n_c:n_c + n_p], B[:n_c] = Ac, Bc @ C0, Bc
    U_x = np.zeros((1, n))
    U_x[:, :n_c], U_x[:, n_c:n_c + n_p] = Cc, Dc @ C0
    A[n_c:n_c + n_p, n_c:n_c + n_p] = Phi
    if n_d:
        i_d = n_c + n_p
        A[n_c:n_c + n_p, i_d + n_d - 1:i_d + n_d] = Gam
        A[i_d:i_d + 1], B[i_d] = U_x, Dc[0]
        A[i_d + 1:, i_d:n - 1] = np.eye(n_d - 1)
    else:
        A[n_c:n_c + n_p] += Gam @ U_x
        B[n_c:n_c + n_p] = Gam @ Dc
    C = np.zeros((1, n))
    C[0, n_c + n_p - 1] = 1.0                                  # δ: the lag's state, last in with_lag
    return A, B, C, np.zeros((1, n_m))


def _rms_rate(sys: tuple, sd: np.ndarray, dt: float, horizon_s: float = 60.0) -> float:
    """RMS of (w[k+1] − w[k])/dt for the output w of ``sys`` = (A, B, C, D) driven by independent white
    inputs of standard deviations ``sd``. A stable A: from the discrete Lyapunov equation of X's
    covariance. Otherwise (the open loop holds the compensator's integrator and the estimate's û-loop,
    whose modes the difference removes): the square root of the sum over the impulse responses of the
    differenced output, each input weighed by its variance, up to ``horizon_s`` or until the last
    second adds less than 1e-14 of the sum."""
    A, B, C, D = sys
    if A.size and np.max(np.abs(np.linalg.eigvals(A))) < 1.0 - 1e-6:
        # Stable: rate[k] T = C (A − I) X[k] + (C B − D) n[k] + D n[k+1], X's covariance P = A P Aᵀ + B Σ Bᵀ.
        S = np.diag(sd ** 2)
        P = scipy.linalg.solve_discrete_lyapunov(A, B @ S @ B.T)
        M, N = C @ (A - np.eye(A.shape[0])), C @ B - D
        var = float((M @ P @ M.T + N @ S @ N.T + D @ S @ D.T)[0, 0])
        return math.sqrt(max(var, 0.0)) / dt
    X = B * sd[None, :]
    h_prev = np.zeros(B.shape[1])
    h = D[0] * sd
    total = float(np.sum(h ** 2))
    h_prev = h
    block = max(1, int(round(1.0 / dt)))
    for k in range(int(math.ceil(horizon_s / dt))):
        h = C[0] @ X
        X = A @ X
        total, last = total + float(np.sum((h - h_prev) ** 2)), float(np.sum((h - h_prev) ** 2))
        h_prev = h
        if k % block == block - 1:
            if not np.all(np.isfinite(X)):
                return math.inf
            if last * block < 1e-14 * total and np.max(np.abs(X)) * np.max(np.abs(C)) < 1e-9 * math.sqrt(total):
                break
    return math.sqrt(total) / dt


def noise_index(design: Design, noise) -> float:
    """How much declared sensor noise the estimate passes to the surface, relative to the linear law.

    ``noise``: the standard deviation of independent white noise on each measurement (y, then each
    ȳ), one number for all or one per measurement. The index is the ratio

        ρ = RMS(δ̇ | v_ad = Δ̂_h) / RMS(δ̇ | v_ad = 0)

    of the surface rate that this noise alone drives through two discrete linear maps of the same
    design: with the estimate's path (v_ad = Δ̂_h, what the observer law flies) and without it (the
    linear law: the same inversion, reference model with its hedge, compensator and actuator model).
    With y_com = 0 each law is X+ = A X + B m, u_cmd = C X + D m from the measurements m to the
    command, X = [x_RM, η, û, u_hist, x_h], the actuator model's rate and position limits not reached
    (noise about a hold). For a map with state covariance P = A_cl P A_clᵀ + B_cl Σ B_clᵀ (discrete
    Lyapunov, Σ = diag(noise²)) and surface δ = C_δ X_cl, δ̇[k] = (δ[k+1] − δ[k])/T, so
    RMS(δ̇)² = [C_δ (A_cl − I) P (A_cl − I)ᵀ C_δᵀ + C_δ B_cl Σ B_clᵀ C_δᵀ] / T², T the sample time
    (a map that is not stable: the sum of its differenced impulse responses over 60 s).

    - With ``design.info["model"]`` and ``info["actuator"]`` (:func:`for_plant` records them), each
      law is closed on that model behind the actuator's lag and delay (ZOH, the delay in whole
      samples), m = the model's outputs + noise, and δ is the actuator's output: the figure flights
      measure (docs/design-recipe.md, "The noise index"). Closed, because in flight the plant's
      response cancels the estimate's own loop through û at low frequency; the surface, not u_cmd,
      because the lag removes the white part of u_cmd that both laws share.
    - Otherwise the plant output is held (m = noise alone) and δ is the law's own actuator model û:
      an open-loop figure, lower than the closed one on the project's airframes.
    - It is exactly 1.0 for a design whose NN is not engaged from the start (``adaptive`` false: it
      flies the linear law), for ``adaptation="paper"`` (no estimate enters v_ad; its NN, a nonlinear
      map of the histories, is not bounded here) and for a design without a filter. ``"composite"``
      gets the observer's figure: the bound its NN reaches when it fits Δ̂_h.

    A ratio: scaling ``noise`` by a constant leaves it unchanged (up to rounding). ``noise`` that is
    negative, not finite, all zero or of the wrong length raises ``ValueError`` naming ``noise``.

    Examples
    --------
    >>> import scipy.signal
    >>> from aofc_rt.design import Actuator, for_plant, noise_index
    >>> model = scipy.signal.StateSpace([[-1.2, 1.0, 0.0], [-6.0, -1.8, 0.0], [0.0, 1.0, 0.0]],
    ...                                 [[0.0], [-9.0], [0.0]], [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]],
    ...                                 [[0.0], [0.0]])
    >>> servo = Actuator(tau=0.05, delay=0.01, rate=1.0, pos_min=-0.4, pos_max=0.3)
    >>> noise = [8.7e-4, 3.5e-3]                    # θ 0.05°, q 0.2°/s
    >>> round(noise_index(for_plant(model, servo, 100), noise), 2)       # F: order 3 at 4ω
    1.14
    >>> round(noise_index(for_plant(model, servo, 100, filter_bandwidths=(53.3,) * 3), noise), 2)  # at 8ω
    2.82
    >>> noise_index(for_plant(model, servo, 100, adaptive=False), noise)
    1.0
    >>> noise_index(for_plant(model, servo, 100), [-1.0, 0.0])
    Traceback (most recent call last):
        ...
    ValueError: noise: must be >= 0 and finite, not all zero, one number or one per measurement (2), got [-1.0, 0.0]
    """
    if not isinstance(design, Design):
        raise TypeError(f"design: must be an aofc_rt.design.Design, got {type(design).__name__}")
    n_m = design.n_m
    try:
        given = np.array(noise, dtype=np.float64)
    except (TypeError, ValueError):
        given = np.full(1 + n_m, np.nan)
    sd = np.broadcast_to(given, (n_m,)).copy() if given.ndim == 0 or given.shape == (n_m,) else np.full(n_m, np.nan)
    if not np.all(np.isfinite(sd)) or np.any(sd < 0) or not np.any(sd > 0):
        _fail("noise", f"must be >= 0 and finite, not all zero, one number or one per measurement ({n_m}), "
              f"got {noise!r}")
    if float(design.params["adaptive"]) == 0.0 or design.adaptation == "paper" or design.filter_order == 0:
        return 1.0
    closed = isinstance(design.info.get("actuator"), Actuator) and design.info.get("model") is not None
    rates = []
    for with_estimate in (True, False):
        A, B, C, D = _law_map(design, with_estimate)
        if closed:
            sys = _closed_loop(design, (A, B, C, D))
        else:
            C_hat = np.zeros_like(C)
            C_hat[0, design.r + design.n_c] = 1.0                 # û, the law's model of the surface
            sys = (A, B, C_hat, np.zeros_like(D))
        rates.append(_rms_rate(sys, sd, design.dt))
    return float(rates[0] / rates[1])
