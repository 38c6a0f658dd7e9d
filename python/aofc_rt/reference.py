"""NumPy reference of the controller step: the specification, readable beside the paper.

Each section below has the name of one header in ``cpp/include/aofc/`` and computes what that
block computes, in the same order of operations, so that the C++ core and this file agree bit for
bit (raw IEEE-754 bits, no tolerance). That order is why the code avoids ``@``, ``np.sum`` and
``np.exp``: BLAS and NumPy's vector ``exp`` sum and round differently from the C++ loops. Sums run
over the index from 0 starting at 0.0; the sigmoid's exp is the project's own, :func:`det_exp`
(``exp.hpp``), the same bits on every machine.
"""
from __future__ import annotations

import math
import numbers

import numpy as np

from .design import Design
from .spec import PROJECT_MARGIN, RECOVER_AFTER, SIGMOID_CLIP, STATE, TELEMETRY, TINY, Status
from .validation import frobenius, state_bounds, validate

__all__ = ["Controller", "Status", "TINY", "SIGMOID_CLIP", "PROJECT_MARGIN", "RECOVER_AFTER", "det_exp"]


# ---- linalg: sums in a fixed order (cpp/include/aofc/linalg.hpp) --------------------------------
def dot(a: np.ndarray, b: np.ndarray) -> float:
    s = 0.0
    for i in range(a.shape[0]):
        s = s + float(a[i]) * float(b[i])
    return s


def matvec(A: np.ndarray, x: np.ndarray) -> np.ndarray:
    """A x, each row summed over the columns in order (the C++ loop nest, vectorised over rows)."""
    y = np.zeros(A.shape[0])
    for j in range(A.shape[1]):
        y = y + A[:, j] * x[j]
    return y


def project(x: np.ndarray, bound: float):
    """x scaled back inside the ball of radius ``bound`` when its norm exceeds it; (x, whether)."""
    n = frobenius(x)  # PROJECT_MARGIN keeps the rounded norm of the result at or below the bound
    if not n > bound:
        return x, False
    return x * (bound / n * (1.0 - PROJECT_MARGIN)), True


def flush(x):
    """Values below TINY in magnitude become +0.0 (subnormal numbers slow a step tenfold)."""
    return np.where(np.abs(x) < TINY, 0.0, x)


def _flush1(x: float) -> float:
    return 0.0 if abs(x) < TINY else x


# ---- reference_model.hpp: eq. 24, 50-51 --------------------------------------------------------
def reference_model_derivative(p, x_rm: np.ndarray, y_com: float) -> float:
    """Unhedged r-th derivative y_RM^(r) = rm_b y_com - Σ rm_a_i y_RM^(i) (output row of eq. 51)."""
    return float(p["rm_b"]) * y_com - dot(p["rm_a"], x_rm)


def v_rm(p, x_rm: np.ndarray, y_rm_r: float) -> float:
    """Eq. 24: v_RM = (y_RM^(r) + Σ a_i y_RM^(i)) / b0."""
    return (y_rm_r + dot(p["a"], x_rm)) / float(p["b0"])


def reference_model_update(p, x_rm, y_com: float, v_h: float) -> np.ndarray:
    """Eq. 50 discretised (ZOH): the hedge -b0 v_h enters the highest derivative."""
    G = p["Gamma_rm"]
    return matvec(p["Phi_rm"], x_rm) + G[:, 0] * y_com + G[:, 1] * v_h


# ---- compensator.hpp: eq. 27 --------------------------------------------------------------------
def compensator_output(p, eta, e_m) -> float:
    return dot(p["c_c"], eta) + dot(p["d_c"], e_m)


def compensator_update(p, eta, e_m) -> np.ndarray:
    return matvec(p["Phi_c"], eta) + matvec(p["Gamma_c"], e_m)


# ---- observer.hpp: eq. 32-33 --------------------------------------------------------------------
def observer_z(e_m, eta) -> np.ndarray:
    """z = [e_m, η] (eq. 32)."""
    return np.concatenate((e_m, eta))


def observer_update(p, E_hat, z) -> np.ndarray:
    """Ê+ = Φ_o Ê + Γ_o z: exact ZOH of Ê' = (Ā - K C̄) Ê + K z."""
    return matvec(p["Phi_o"], E_hat) + matvec(p["Gamma_o"], z)


# ---- exp.hpp: the project's own exp -------------------------------------------------------------
# x = k ln2 + r, |r| <= ln2/2, ln2 in two parts so that k ln2_hi is exact (fdlibm's split);
# exp(r) = 1 + (hi - (lo - r^2 q(r))), q(r) = sum_{n=2}^{13} r^(n-2)/n! by Estrin's scheme; then 2^k.
_EXP_LO, _EXP_HI = -708.0, 709.0
_INV_LN2 = float.fromhex("0x1.71547652b82fep+0")
_SHIFTER = float.fromhex("0x1.8p52")
_LN2_HI = float.fromhex("0x1.62e42feep-1")
_LN2_LO = float.fromhex("0x1.a39ef35793c76p-33")
_F = [1.0 / math.factorial(n) for n in range(14)]     # 1/n!, correctly rounded (as C++'s constants)


def det_exp(x: float) -> float:
    """exp(x) from +, -, *, / in exp.hpp's order and an exact scaling by 2^k (within 1 ulp on [-40, 40]).

    Examples
    --------
    The same bits on every machine, here one ulp above the correctly rounded e:

    >>> import math
    >>> det_exp(0.0), det_exp(1.0), det_exp(1.0) == math.e + math.ulp(math.e)
    (1.0, 2.7182818284590455, True)
    """
    if x != x:
        return x
    xc = _EXP_LO if x < _EXP_LO else (_EXP_HI if x > _EXP_HI else x)
    kd = (xc * _INV_LN2 + _SHIFTER) - _SHIFTER        # round(x / ln2) to nearest even
    hi = xc - kd * _LN2_HI
    lo = kd * _LN2_LO
    r = hi - lo
    r2 = r * r
    r4 = r2 * r2
    r8 = r4 * r4
    a0, a1, a2, a3, a4, a5 = (_F[n] + r * _F[n + 1] for n in (2, 4, 6, 8, 10, 12))
    q = ((a0 + r2 * a1) + r4 * (a2 + r2 * a3)) + r8 * (a4 + r2 * a5)
    e = 1.0 + (hi - (lo - r2 * q))
    return e * math.ldexp(1.0, int(kd))


# ---- nn.hpp: eq. 36-39, 66, 79 ------------------------------------------------------------------
def nn_input(p, design: Design, v_hist, y_hist, y: float) -> np.ndarray:
    """Eq. 38: μ = scale ⊙ [1, v(k-1), v(k-1-d), …, y(k), y(k-d), …] (previous v: v holds v_ad)."""
    d = design.nn_spacing
    n_v = design.sizes["n_v"]
    raw = np.empty(design.n_mu)
    raw[0] = 1.0
    for j in range(n_v):
        raw[1 + j] = v_hist[j * d]
    raw[1 + n_v] = y
    for j in range(1, design.n1):
        raw[1 + n_v + j] = y_hist[j * d - 1]
    return p["mu_scale"] * raw


def nn_forward(p, W, V, mu):
    """z = Vᵀ μ, σ_j = 1/(1 + exp(-a_j z_j)) (eq. 79), v_ad = W_0 + Σ W_{j+1} σ_j (eq. 39)."""
    n2 = V.shape[1]
    z = np.zeros(n2)
    for i in range(V.shape[0]):
        z = z + V[i, :] * mu[i]
    sig = np.empty(n2)
    for j in range(n2):
        az = min(max(float(p["a_sigma"][j]) * float(z[j]), -SIGMOID_CLIP), SIGMOID_CLIP)
        sig[j] = 1.0 / (1.0 + det_exp(-az))
    v_ad = float(W[0])
    for j in range(n2):
        v_ad = v_ad + float(W[j + 1]) * float(sig[j])
    return z, sig, v_ad


def nn_update(p, W, V, mu, z, sig, E_hat):
    """Eq. 66 with σ-modification, exact in the leakage: X+ = X0 + λ (X - X0) - g ⊙ grad."""
    a_s = p["a_sigma"]
    rerr = dot(E_hat, p["PB"])                 # Êᵀ P B̄
    dsig = a_s * sig * (1.0 - sig)             # σ' (diagonal)
    grad_W = np.empty(W.shape[0])
    grad_W[0] = rerr                           # output bias: σ̄_0 = 1, σ̄'_0 = 0
    grad_W[1:] = (sig - dsig * z) * rerr
    s = rerr * (W[1:] * dsig)                  # Êᵀ P B̄ Wᵀ σ'
    W_new = p["W0"] + p["lambda_W"] * (W - p["W0"]) - p["g_W"] * grad_W
    V_new = p["V0"] + p["lambda_V"][:, None] * (V - p["V0"]) - p["g_V"][:, None] * (mu[:, None] * s[None, :])
    return W_new, V_new


def composite_step(p, X_phi, Delta_h: float, W):
    """The composite law's term after the paper's step (nn::composite_step): the exact solution over
    one sample of Ẇ = -Γ_c φ (φᵀW - Δ̂_h), φ = F[σ̄] and Δ̂_h held; returns (W, ε)."""
    n_w = W.shape[0]
    phi = [estimator_regressor(p, X_phi, j) for j in range(n_w)]
    g = 0.0
    for j in range(n_w):
        g = g + phi[j] * phi[j]
    w_phi = 0.0
    for j in range(n_w):
        w_phi = w_phi + float(W[j]) * phi[j]
    eps = w_phi - Delta_h
    if not g > 0.0:
        return W, eps
    c = (1.0 - det_exp(-(float(p["gamma_c_dt"]) * g))) / g
    c_eps = c * eps
    return np.array([float(W[j]) - c_eps * phi[j] for j in range(n_w)]), eps


# ---- estimator.hpp: the hedged-error estimate Δ̂_h and the regressor φ = F[σ̄] ---------------------
def estimator_zeta(y: float, ybar, u_hat: float) -> np.ndarray:
    """ζ = [y, ȳ, û]."""
    return np.concatenate(([y], ybar, [u_hat]))


def estimator_output(p, x_h, zeta) -> float:
    """Δ̂_h = c_h · x_h + d_h · ζ."""
    cx = dot(p["c_h"], x_h)
    dz = 0.0
    for j in range(p["d_h"].shape[0]):
        dz = dz + float(p["d_h"][j]) * float(zeta[j])
    return cx + dz


def estimator_update(p, x_h, zeta) -> np.ndarray:
    """x_h+ = Φ_h x_h + Γ_h ζ: the ZOH of F times the inversion model's residual."""
    return matvec(p["Phi_h"], x_h) + matvec(p["Gamma_h"], zeta)


def estimator_regressor(p, X_phi, j: int) -> float:
    """φ_j = c_F · X_phi[:, j] = F[σ̄_j]."""
    return dot(p["c_F"], X_phi[:, j])


def estimator_regressor_update(p, X_phi, sig) -> np.ndarray:
    """X_phi+ = Φ_F X_phi + Γ_F σ̄ᵀ, σ̄ = [1, σ]."""
    n_f, n_w = X_phi.shape
    sbar = np.concatenate(([1.0], sig))
    out = np.zeros((n_f, n_w))
    for i in range(n_f):
        for j in range(n_w):
            ax = 0.0
            for m in range(n_f):
                ax = ax + float(p["Phi_F"][i, m]) * float(X_phi[m, j])
            out[i, j] = ax + float(p["Gamma_F"][i]) * float(sbar[j])
    return out


# ---- inversion.hpp: eq. 13 ----------------------------------------------------------------------
def inversion_command(p, v: float, y: float, ybar) -> float:
    """u = inv_v v - inv_y y - inv_ybar · ȳ."""
    return float(p["inv_v"]) * v - float(p["inv_y"]) * y - dot(p["inv_ybar"], ybar)


# ---- actuator_model.hpp: Fig. 2, eq. 49 ---------------------------------------------------------
def actuator_model_delayed_command(p, u_hist, u_cmd: float) -> float:
    """The command the actuator model sees now: u_cmd act_delay samples ago."""
    delay = int(p["act_delay"])
    return u_cmd if delay == 0 else float(u_hist[delay - 1])


def actuator_model_hedge(p, u_cmd: float, u_hat: float) -> float:
    """Eq. 49 with a linear ĥ_r: v_h = (d_r / b0)(u_cmd - û)."""
    return float(p["hedge_gain"]) * (u_cmd - u_hat) if p["hedge"] != 0.0 else 0.0


def actuator_model_update(p, u_hat: float, u_del: float) -> float:
    """δ̂+ : exact first-order lag, then the rate limit per sample, then the position limit."""
    step = float(p["act_alpha"]) * (u_del - u_hat)
    rs = float(p["act_rate_step"])
    step = min(max(step, -rs), rs)
    pos = float(p["act_pos"])
    return min(max(u_hat + step, -pos), pos)


# ---- controller.hpp: Fig. 1 and Fig. 4 ----------------------------------------------------------
class Controller:
    """The NumPy reference. The same constructor, methods, checks and bits as the C++ ``Controller``.

    Examples
    --------
    >>> import aofc_rt
    >>> from aofc_rt import r50
    >>> from aofc_rt.reference import Controller
    >>> d = r50.paper_design()
    >>> ref, core = Controller(d), aofc_rt.Controller(d)
    >>> u = ref.step(0.1, 0.0, [0.0])
    >>> u == core.step(0.1, 0.0, [0.0]), ref.telemetry()["status"]
    (True, 0)
    """

    def __init__(self, design: Design):
        if getattr(self, "_ready", False):
            raise RuntimeError("Controller: already initialised; create a new Controller for another design")
        if not isinstance(design, Design):
            raise TypeError(f"design must be an aofc_rt.design.Design, got {type(design).__name__}")
        self.p = validate(design)
        for k in ("W0", "V0"):  # subnormal anchors as 0, as aofc::Controller::init (docs/notes.md)
            self.p[k] = np.where(np.abs(self.p[k]) < np.finfo(np.float64).tiny, 0.0, self.p[k])
        self.design = design
        self.bounds = state_bounds(self.p, design.n_c)
        self._ready = True
        self.reset()

    def _use(self) -> None:
        if not getattr(self, "_ready", False):
            raise RuntimeError("Controller: __init__ has not run; create it as Controller(design)")

    def __reduce__(self):
        self._use()
        return (_restore, (type(self), self.design, self.state()))

    def reset(self) -> None:
        self._use()
        g, p = self.design, self.p
        self._s = {
            "x_rm": np.zeros(g.r),
            "eta": np.zeros(g.n_c),
            "E_hat": np.zeros(g.n_e),
            "W": flush(p["W0"]),
            "V": flush(p["V0"]),
            "v_hist": np.zeros(g.len_v_hist),
            "y_hist": np.zeros(g.len_y_hist),
            "u_hist": np.zeros(g.act_delay),
            "u_hat": np.zeros(1),
            "u_last": np.zeros(1),
            "nn_gain": np.array([1.0 if p["adaptive"] != 0.0 else 0.0]),
            "nn_on": np.array([1.0 if p["adaptive"] != 0.0 else 0.0]),
            "x_h": np.zeros(g.filter_order),
            "X_phi": np.zeros((g.filter_order, g.n2 + 1)),
        }
        self._t = dict.fromkeys(TELEMETRY, 0.0)
        self._t["status"] = int(Status.OK)
        self.internal_rejections = 0

    def engage(self, on: bool) -> None:
        """Engage or disengage the NN: its share of v ramps by nn_fade_step per sample (no jump)."""
        self._use()
        if not isinstance(on, (bool, np.bool_)):
            raise TypeError(f"on must be a bool or numpy.bool_, got {type(on).__name__}")
        self._s["nn_on"] = np.array([1.0 if on else 0.0])

    def set_state(self, state: dict) -> None:
        """Restore a checkpoint from :meth:`state`; malformed ones raise ValueError and change nothing."""
        self._use()
        self._s = _checked_state(self.design, self.p, self.bounds, state)
        self.internal_rejections = 0

    def state(self) -> dict:
        self._use()
        return {k: v.copy() for k, v in self._s.items()}

    def telemetry(self) -> dict:
        self._use()
        return dict(self._t)

    def step(self, y_com, y, ybar) -> float:
        self._use()
        y_com, y = _real("y_com", y_com), _real("y", y)
        ybar = _vector("ybar", ybar, self.design.n_ybar)
        with np.errstate(all="ignore"):  # overflow to ±Inf/NaN is caught below and rejects the sample
            return self._step(y_com, y, ybar)

    def step_many(self, y_com, y, ybar):
        """:meth:`step` over arrays of samples (``ybar`` of shape (n, n_ybar)) -> (u, status)."""
        self._use()
        y_com = _samples("y_com", y_com, None)
        n = y_com.shape[0]
        y, ybar = _samples("y", y, (n,)), _samples("ybar", ybar, (n, self.design.n_ybar))
        u, status = np.empty(n), np.empty(n, dtype=np.uint32)
        for k in range(n):
            u[k] = self.step(float(y_com[k]), float(y[k]), ybar[k])
            status[k] = self._t["status"]
        return u, status

    def _step(self, y_com: float, y: float, ybar: np.ndarray) -> float:
        p = self.p
        status = Status.OK
        if not math.isfinite(y_com):
            status |= Status.BAD_Y_COM
        if not math.isfinite(y):
            status |= Status.BAD_Y
        if not all(math.isfinite(float(q)) for q in ybar):
            status |= Status.BAD_YBAR
        # Beyond a bound (finite values only: ±Inf is already flagged as not finite).
        if math.isfinite(y_com) and abs(y_com) > float(p["y_com_max"]):
            status |= Status.RANGE_Y_COM
        if math.isfinite(y) and abs(y) > float(p["y_max"]):
            status |= Status.RANGE_Y
        if any(math.isfinite(float(q)) and abs(float(q)) > float(b) for q, b in zip(ybar, p["ybar_max"])):
            status |= Status.RANGE_YBAR
        if status:
            return self._reject(status)
        y_com, y, ybar = _flush1(y_com), _flush1(y), flush(ybar)

        out = self._compute(y_com, y, ybar)
        if out is not None:
            self.internal_rejections = 0
            return self._commit(*out, Status.OK)
        # A state step cannot compute on: after RECOVER_AFTER valid samples, the safe state.
        self.internal_rejections += 1
        if self.internal_rejections < RECOVER_AFTER or not self._safe_state_possible(y, ybar):
            return self._reject(Status.NONFINITE_INTERNAL)
        self._take_safe_state(y, ybar)
        self.internal_rejections = 0
        out = self._compute(y_com, y, ybar)
        if out is not None:
            return self._commit(*out, Status.RECOVERED)
        self.internal_rejections = 1
        return self._reject(Status.NONFINITE_INTERNAL | Status.RECOVERED)

    def _compute(self, y_com: float, y: float, ybar: np.ndarray) -> tuple[dict, dict] | None:
        """(new states, telemetry) of one step, or None if any is not finite."""
        g, p, s = self.design, self.p, self._s
        x_rm = s["x_rm"]
        # Reference model and v_RM (eq. 24, 51).
        y_rm_r = reference_model_derivative(p, x_rm, y_com)
        v_rm_ = v_rm(p, x_rm, y_rm_r)
        # Measured error signals e_m = C_e x_RM - [y, ȳ] (remark 3) and z = [e_m, η].
        meas = np.concatenate(([y], ybar))
        e_m = matvec(p["C_e"], x_rm) - meas
        # Compensator (eq. 27).
        v_dc = compensator_output(p, s["eta"], e_m)
        # The Δ_h estimate (beyond the paper), only with a filter.
        u_hat = float(s["u_hat"][0])
        filtered = g.filter_order > 0
        Delta_h, eps = 0.0, 0.0
        if filtered:
            zeta = estimator_zeta(y, ybar, u_hat)
            Delta_h = estimator_output(p, s["x_h"], zeta)
            x_h_new = estimator_update(p, s["x_h"], zeta)
        mode = int(p["adaptation"])
        composite, observer = mode == 1, mode == 2
        # NN (eq. 38-39), its share of v ramping on engage/disengage.
        mu = nn_input(p, g, s["v_hist"], s["y_hist"], y)
        nn_gain = float(s["nn_gain"][0])
        nn_on = s["nn_on"][0] != 0.0
        active = nn_on or nn_gain > 0.0
        learn = active and not observer
        v_ad = 0.0
        if learn:
            z, sig, v_ad_raw = nn_forward(p, s["W"], s["V"], mu)
            v_ad = nn_gain * v_ad_raw
        elif active:  # the observer: v_ad = Δ̂_h
            v_ad = nn_gain * Delta_h
        # Pseudo-control (eq. 16) and inversion (eq. 13).
        v = v_rm_ + v_dc - v_ad
        u_cmd = inversion_command(p, v, y, ybar)
        # Actuator model and hedge (eq. 49).
        v_h = actuator_model_hedge(p, u_cmd, u_hat)
        u_del = actuator_model_delayed_command(p, s["u_hist"], u_cmd)
        new = {
            "x_rm": reference_model_update(p, x_rm, y_com, v_h),
            "eta": compensator_update(p, s["eta"], e_m),
            "E_hat": observer_update(p, s["E_hat"], observer_z(e_m, s["eta"])),
            "u_hat": np.array([actuator_model_update(p, u_hat, u_del)]),
            "v_hist": np.concatenate(([v], s["v_hist"][:-1])),
            "y_hist": np.concatenate(([y], s["y_hist"][:-1]))[: g.len_y_hist],
            "u_hist": np.concatenate(([u_cmd], s["u_hist"][:-1]))[: g.act_delay],
            "u_last": np.array([u_cmd]),
            "nn_gain": np.array([min(max(nn_gain + float(p["nn_fade_step"]) if nn_on
                                         else nn_gain - float(p["nn_fade_step"]), 0.0), 1.0)]),
            "nn_on": s["nn_on"],
            "x_h": x_h_new if filtered else s["x_h"],
            "X_phi": s["X_phi"],
        }
        if learn:
            new["W"], new["V"] = nn_update(p, s["W"], s["V"], mu, z, sig, s["E_hat"])
            if composite:
                new["W"], eps = composite_step(p, s["X_phi"], Delta_h, new["W"])
                new["X_phi"] = estimator_regressor_update(p, s["X_phi"], sig)
        else:
            new["W"], new["V"] = s["W"], s["V"]

        outputs = (v_rm_, v_dc, v_ad, v, v_h, u_cmd, Delta_h, eps)
        if not (all(math.isfinite(x) for x in outputs) and all(np.all(np.isfinite(a)) for a in new.values())):
            return None
        # Nor beyond what set_state accepts: every state step reaches is one it can restore.
        b = self.bounds
        if not (all(np.all(np.abs(new[k]) <= b[k]) for k in ("x_rm", "eta", "E_hat", "x_h", "X_phi"))
                and abs(v) <= b["v_hist"]
                and abs(y) <= b["y_hist"] and abs(u_cmd) <= b["u_hist"] and abs(u_cmd) <= b["u_last"]):
            return None
        # Guards on the weights: projection onto ‖W‖ <= W_max, ‖V‖ <= V_max.
        status = Status.OK
        if learn:
            new["W"], hit = project(new["W"], float(p["W_max"]))
            status |= Status.W_PROJECTED if hit else 0
            new["V"], hit = project(new["V"], float(p["V_max"]))
            status |= Status.V_PROJECTED if hit else 0
        tel = {"e": float(e_m[0]), "v_rm": v_rm_, "v_dc": v_dc, "v_ad": v_ad, "v": v, "v_h": v_h,
               "u_cmd": u_cmd, "u_hat": u_hat, "y_rm": float(x_rm[0]), "nn_gain": nn_gain,
               "Delta_h_hat": Delta_h, "eps": eps, "status": status}
        return new, tel

    def _commit(self, new: dict, tel: dict, extra: int) -> float:
        for k in new:  # u_last is returned as is on a rejected sample and never enters arithmetic
            self._s[k] = new[k] if k == "u_last" else flush(new[k])
        self._t = dict(tel, status=int(tel["status"] | extra))
        return tel["u_cmd"]

    def _safe_columns(self):
        """For each ȳ_i, the column of x_RM it measures: the first non-zero of row 1 + i of C_e."""
        C_e = self.p["C_e"]
        return [next((j for j in range(self.design.r) if C_e[1 + i][j] != 0.0), None)
                for i in range(self.design.n_ybar)]

    def _safe_state_possible(self, y: float, ybar: np.ndarray) -> bool:
        """The safe state holds the measurements: only when they are within the state bounds."""
        b, C_e = self.bounds, self.p["C_e"]
        ok = abs(y) <= b["x_rm"] and abs(y) <= b["y_hist"]
        for i, j in enumerate(self._safe_columns()):
            if j is not None:
                ok = ok and abs(float(ybar[i]) / float(C_e[1 + i][j])) <= b["x_rm"]
        return ok

    def _take_safe_state(self, y: float, ybar: np.ndarray) -> None:
        """NN out, weights at W0/V0, reference model at the measurements (as aofc::Controller)."""
        g, p, s = self.design, self.p, self._s
        x_rm = np.zeros(g.r)
        x_rm[0] = y
        for i, j in enumerate(self._safe_columns()):
            if j is not None:
                x_rm[j] = _flush1(float(ybar[i]) / float(p["C_e"][1 + i][j]))
        s.update({"x_rm": x_rm, "eta": np.zeros(g.n_c), "E_hat": np.zeros(g.n_e), "W": flush(p["W0"]),
                  "V": flush(p["V0"]), "v_hist": np.zeros(g.len_v_hist), "y_hist": np.full(g.len_y_hist, y),
                  "nn_on": np.zeros(1), "nn_gain": np.zeros(1), "x_h": np.zeros(g.filter_order),
                  "X_phi": np.zeros((g.filter_order, g.n2 + 1))})

    def _reject(self, status: int) -> float:
        self._t["status"] = int(status)
        return float(self._s["u_last"][0])


def _restore(cls, design: Design, state: dict):
    c = cls(design)
    c.set_state(state)
    return c


def state_shapes(design: Design) -> dict:
    """The shape of every entry of ``state()``, in the core's checkpoint order."""
    sz = design.sizes
    return {e.name: tuple(sz[n] if n in sz else int(n) for n in e.shape) for e in STATE}


def _checked_state(design: Design, p: dict, bounds: dict, state) -> dict:
    """A validated, flushed copy of a checkpoint: the binding's conversions, then the checks of
    aofc::Controller::set_state in its order (every value finite, then every range)."""
    if not isinstance(state, dict):
        raise TypeError("state must be a dict from state()")
    shapes = state_shapes(design)
    for k in state:
        if k not in shapes:
            raise ValueError(f"state: unknown key {k!r}")
    for k in shapes:
        if k not in state:
            raise ValueError(f"state: missing key {k}")
    new = {}
    for k, shape in shapes.items():
        try:
            a = np.array(state[k], dtype=np.float64)
        except (TypeError, ValueError, OverflowError) as exc:
            raise ValueError(f"{k}: must be real numbers") from exc
        if a.shape != shape:
            raise ValueError(f"{k}: has shape {a.shape}, expected {shape}")
        new[k] = a
    for k in shapes:
        if k == "nn_on":
            if new[k][0] not in (0.0, 1.0):
                raise ValueError("nn_on: must be 0 or 1")
        elif not np.all(np.isfinite(new[k])):
            raise ValueError(f"{k}: must be finite")
    beyond = "beyond the bound that step can compute on"
    for k in shapes:
        a = new[k]
        if k in bounds and not np.all(np.abs(a) <= bounds[k]):
            raise ValueError(f"{k}: {beyond}")
        if k in ("W", "V") and not frobenius(a) <= float(p[f"{k}_max"]):
            raise ValueError(f"{k}: norm exceeds {k}_max")
        if k == "u_hat" and not abs(a[0]) <= float(p["act_pos"]):
            raise ValueError("u_hat: beyond the actuator position limit")
        if k == "nn_gain" and not 0.0 <= a[0] <= 1.0:
            raise ValueError("nn_gain: must be in [0, 1]")
    new["nn_on"] = np.array([1.0 if new["nn_on"][0] == 1.0 else 0.0])  # a switch: -0.0 is off
    # Stored as step stores values: below TINY as +0 (u_last as it is).
    return {k: a if k == "u_last" else flush(a) for k, a in new.items()}


def _real(name: str, x) -> float:
    """One rule for every number (as the binding): an instance of numbers.Real; one beyond the
    double range becomes ±inf (as IEEE rounding of an overflow), which step rejects as not finite."""
    if type(x) is float:
        return x
    if not isinstance(x, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {type(x).__name__}")
    try:
        return float(x)
    except OverflowError:
        return math.inf if x > 0 else -math.inf  # type: ignore[operator]  # typeshed's Real lacks __gt__


def _samples(name: str, x, shape) -> np.ndarray:
    if not isinstance(x, np.ndarray) or x.dtype.kind not in "iuf":
        raise TypeError(f"{name} must be an integer or float NumPy array")
    if (x.ndim != 1) if shape is None else (x.shape != shape):
        raise ValueError(f"{name}: has shape {x.shape}, expected {'1-d' if shape is None else shape}")
    with np.errstate(all="ignore"):
        return x.astype(np.float64)


def _vector(name: str, x, n: int) -> np.ndarray:
    """A list or tuple of real numbers, or an integer or float NumPy array, of length n (as the binding)."""
    if isinstance(x, (list, tuple)):
        items = tuple(x)
        if len(items) != n:
            raise ValueError(f"{name} must have length {n}, got {len(items)}")
        return np.array([_real(f"{name} items", v) for v in items], dtype=np.float64).reshape(n)
    if not isinstance(x, np.ndarray) or x.dtype.kind not in "iuf":
        raise TypeError(f"{name} must be a list, tuple or integer or float array of {n} real numbers")
    if x.shape != (n,):
        raise ValueError(f"{name} must have length {n}, got shape {x.shape}")
    with np.errstate(all="ignore"):
        return x.astype(np.float64)
