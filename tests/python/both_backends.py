"""What the files that hold the C++ module and the NumPy reference to one contract share: both
backends, a checkpoint's fields, a warmed-up pair and bit-for-bit comparison of states and outcomes."""
import numpy as np
from conftest import bits

from aofc_rt import Controller
from aofc_rt.reference import Controller as ReferenceController

BACKENDS = [Controller, ReferenceController]
STATE_FIELDS = ("x_rm", "eta", "E_hat", "W", "V", "v_hist", "y_hist", "u_hist", "u_hat", "u_last", "nn_gain")


def warm(c, n=300, seed=0):
    """n steps of a square-wave command with noisy measurements: every state away from its start."""
    rng = np.random.default_rng(seed)
    for k in range(n):
        c.step(0.1 * np.sign(np.sin(0.01 * k)), rng.normal(0, 0.02), list(rng.normal(0, 0.1, c.design.n_ybar)))


def same(a: dict, b: dict) -> bool:
    """The same keys and, under each, the same raw bits."""
    return a.keys() == b.keys() and all(np.array_equal(bits(a[k]), bits(b[k])) for k in a)


def pair(design, n=300):
    """One controller of each backend, both warmed alike."""
    cs = [cls(design) for cls in BACKENDS]
    for c in cs:
        warm(c, n)
    return cs


def outcome(fn):
    """fn()'s result, or the type and message of what it raised (compared across backends)."""
    try:
        return fn(), None
    except Exception as exc:  # noqa: BLE001 - the type and message are compared
        return None, (type(exc), str(exc))
