"""Controllers and threads: no state shared between controllers, the GIL released in step_many,
busy controllers refusing calls, many controllers in many threads bit for bit with a serial run."""
import threading
import time

import numpy as np
import pytest
from both_backends import BACKENDS, STATE_FIELDS, same, warm
from conftest import bits

from aofc_rt import Controller
from aofc_rt.reference import Status


# ---- 2. no state shared between controllers ---------------------------------------------------------
class _RestoresOther:
    """An array-like whose conversion restores another controller first."""

    def __init__(self, value, other, other_state):
        self.value, self.other, self.other_state = value, other, other_state

    def __array__(self, dtype=None, copy=None):
        self.other.set_state(self.other_state)
        return np.asarray(self.value, dtype=dtype)


@pytest.mark.parametrize("cls", BACKENDS)
@pytest.mark.req("THREAD-INDEPENDENT")
def test_reentrant_restore_keeps_checkpoints_apart(cls, design):
    a, b = cls(design), cls(design)
    warm(a, 200, seed=1)
    warm(b, 300, seed=2)
    sa, sb = a.state(), b.state()
    tampered = dict(sa)
    for key in STATE_FIELDS + ("nn_on",):
        tampered[key] = _RestoresOther(sa[key], b, sb)
    a.set_state(tampered)
    assert same(a.state(), sa) and same(b.state(), sb)


class _Yields:
    """An array-like whose conversion lets another thread run (time.sleep releases the GIL)."""

    def __init__(self, value):
        self.value = value

    def __array__(self, dtype=None, copy=None):
        time.sleep(0)
        return np.asarray(self.value, dtype=dtype)


@pytest.mark.parametrize("cls", BACKENDS)
@pytest.mark.req("THREAD-INDEPENDENT")
def test_threads_restoring_two_controllers(cls, design):
    cs = [cls(design) for _ in range(2)]
    checkpoints = []
    for i, c in enumerate(cs):
        warm(c, 100 + 100 * i, seed=i)
        checkpoints.append(c.state())
    bad = []

    def work(i):
        yielding = {k: _Yields(v) for k, v in checkpoints[i].items()}
        for _ in range(200):
            cs[i].set_state(yielding)
            if not same(cs[i].state(), checkpoints[i]):
                bad.append(i)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert bad == []


# ---- GIL and threads ---------------------------------------------------------------------------------------
def _recorded(design, n, seed):
    rng = np.random.default_rng(seed)
    y_com = np.where(np.sin(np.arange(n) * 0.003 + seed) > 0, 0.15, -0.1)
    y = rng.normal(0, 0.05, n)
    ybar = rng.normal(0, 0.2, (n, design.n_ybar))
    y[n // 3] = np.nan  # a bad sample in every stream
    return y_com, y, ybar


@pytest.mark.parametrize("which", ["r50", "wide"])
@pytest.mark.req("THREAD-STEP-MANY")
def test_step_many_is_step(which, design, wide):
    design = design if which == "r50" else wide   # wide: two ȳ per row, so the row stride matters
    y_com, y, ybar = _recorded(design, 2000, 1)
    outs = []
    for cls in BACKENDS:
        c, one = cls(design), cls(design)
        u, status = c.step_many(y_com, y, ybar)
        assert u.dtype == np.float64 and status.dtype == np.uint32 and u.shape == status.shape == (2000,)
        u1 = [one.step(float(a), float(b), list(row)) for a, b, row in zip(y_com, y, ybar)]
        assert np.array_equal(bits(u), bits(np.array(u1)))
        assert status[2000 // 3] == Status.BAD_Y and np.count_nonzero(status & Status.REJECTED) == 1
        assert same(c.state(), one.state())
        outs.append(u)
    assert np.array_equal(bits(outs[0]), bits(outs[1]))
    c = Controller(design)
    with pytest.raises(ValueError, match="ybar: has shape"):
        c.step_many(y_com, y, ybar[:-1])
    with pytest.raises(TypeError):
        c.step_many(list(y_com), y, ybar)


@pytest.mark.req("THREAD-INDEPENDENT")
def test_many_controllers_in_many_threads_bit_identical_to_serial(design):
    n_ctrl, n = 8, 20000
    streams = [_recorded(design, n, s) for s in range(n_ctrl)]
    serial = [Controller(design).step_many(*streams[i])[0] for i in range(n_ctrl)]
    ctrls = [Controller(design) for _ in range(n_ctrl)]
    results = [None] * n_ctrl

    def work(i):
        parts = []
        for lo in range(0, n, 5000):  # several calls: the state carries over between them
            parts.append(ctrls[i].step_many(*(a[lo:lo + 5000] for a in streams[i]))[0])
        results[i] = np.concatenate(parts)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(n_ctrl)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for i in range(n_ctrl):
        assert np.array_equal(bits(results[i]), bits(serial[i])), i


@pytest.mark.req("THREAD-BUSY-REFUSE")
def test_a_controller_busy_in_another_thread_refuses_calls(design):
    c = Controller(design)
    y_com, y, ybar = _recorded(design, 400000, 2)
    started, refused = threading.Event(), []

    def work():
        started.set()
        c.step_many(y_com, y, ybar)

    t = threading.Thread(target=work)
    t.start()
    started.wait()
    while t.is_alive() and not refused:
        try:
            c.step(0.1, 0.0, [0.0])
        except RuntimeError as exc:
            refused.append(str(exc))
    t.join()
    assert refused and "in use by step_many" in refused[0]
    c.step(0.1, 0.0, [0.0])  # usable again once the other thread is done
    assert c.telemetry()["status"] == Status.OK
