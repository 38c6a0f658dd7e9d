"""Controller.step's fast path: arguments of the common types (float, int, numpy.float64;
ȳ a list, a tuple or a contiguous float64 array), by position or by name, go straight to the core;
every other call goes through the general conversion. Both must give the same bits, the same
telemetry and the same state, and the same errors; step_many must equal repeated step."""
import math

import numpy as np
import pytest
from conftest import bits

from aofc_rt import Controller
from aofc_rt.reference import Controller as ReferenceController
from aofc_rt.reference import Status


class _Float(float):
    """A float subclass: not a common type, so its calls take the general path."""


class _List(list):
    """A list subclass: the general path."""


def _samples(n_ybar: int, n: int = 400, seed: int = 3):
    """Valid samples, then bad ones of every kind (NaN, ±inf, beyond the input bounds, huge ints)."""
    rng = np.random.default_rng(seed)
    out = [(0.1 * math.copysign(1.0, math.sin(0.02 * k)), float(rng.normal(0, 0.03)),
            [float(x) for x in rng.normal(0, 0.1, n_ybar)]) for k in range(n)]
    bad = [(math.nan, 0.0, [0.0] * n_ybar), (0.1, math.inf, [0.0] * n_ybar), (0.1, 0.0, [-math.inf] * n_ybar),
           (1e6, 0.0, [0.0] * n_ybar), (0.1, -1e6, [0.0] * n_ybar), (0.1, 0.0, [1e6] * n_ybar),
           (10**400, 0.0, [0.0] * n_ybar), (0.1, -(10**400), [0.0] * n_ybar)]
    for i, b in enumerate(bad):
        out.insert(50 + 37 * i, b)
    return out


def _as(kind: str, y_com, y, ybar):
    """One sample passed in a given form: the fast path's forms and the general path's."""
    if kind == "list":
        return (y_com, y, list(ybar)), {}
    if kind == "tuple":
        return (y_com, y, tuple(ybar)), {}
    if kind == "ndarray":
        return (y_com, y, np.array(ybar, dtype=np.float64)), {}
    if kind == "float64":
        return (np.float64(y_com) if isinstance(y_com, float) else y_com,
                np.float64(y) if isinstance(y, float) else y, [np.float64(x) for x in ybar]), {}
    if kind == "keywords":
        return (), {"ybar": list(ybar), "y": y, "y_com": y_com}
    if kind == "mixed":
        return (y_com,), {"ybar": tuple(ybar), "y": y}
    if kind == "int":  # whole numbers as int: exact, and huge ones overflow to ±inf as floats do
        return (int(y_com) if isinstance(y_com, float) and y_com.is_integer() else y_com,
                int(y) if isinstance(y, float) and y.is_integer() else y, list(ybar)), {}
    # The general path: subclasses of float and list, a strided and a byte-swapped array.
    if kind == "general":
        return (_Float(y_com) if isinstance(y_com, float) else y_com, _Float(y) if isinstance(y, float) else y,
                _List(_Float(x) for x in ybar)), {}
    # A list subclass of exact floats: off the fast path, read by the general reader's own exact-float loop.
    if kind == "list_subclass":
        return (y_com, y, _List(ybar)), {}
    if kind == "strided":
        return (y_com, y, np.repeat(np.array(ybar, dtype=np.float64), 2)[::2]), {}
    if kind == "swapped":
        return (y_com, y, np.array(ybar, dtype=">f8")), {}
    raise AssertionError(kind)


KINDS = ["list", "tuple", "ndarray", "float64", "keywords", "mixed", "int", "list_subclass", "strided", "swapped"]


@pytest.mark.parametrize("which", ["r50", "wide"])
@pytest.mark.parametrize("kind", KINDS)
def test_fast_path_is_the_general_path_bit_for_bit(which, kind, design, wide):
    g = design if which == "r50" else wide
    fast, general, ref = Controller(g), Controller(g), ReferenceController(g)
    rejected = 0
    for y_com, y, ybar in _samples(g.n_ybar):
        args, kw = _as(kind, y_com, y, ybar)
        gargs, _ = _as("general", y_com, y, ybar)
        u = fast.step(*args, **kw)
        assert type(u) is float
        assert bits(u) == bits(general.step(*gargs)) == bits(ref.step(y_com, y, ybar))
        tel = fast.telemetry()
        assert tel == general.telemetry()
        rejected += bool(tel["status"] & Status.REJECTED)
    assert rejected >= 8
    sf, sg = fast.state(), general.state()
    assert all(np.array_equal(bits(sf[k]), bits(sg[k])) for k in sf)


@pytest.mark.req("GUARD-INPUT-TYPES")
def test_huge_ints_are_infinite_and_rejected(design):
    c = Controller(design)
    c.step(0.0, 0.0, [0.0])
    c.step(10**400, 0.0, [0.0])
    assert c.telemetry()["status"] & Status.BAD_Y_COM
    c.step(0.0, 0.0, [-(10**400)])
    assert c.telemetry()["status"] & Status.BAD_YBAR


@pytest.mark.parametrize(
    "args, kwargs, exc, match",
    [
        ((0.1, 0.0), {}, TypeError, "incompatible function arguments"),
        ((0.1, 0.0, [0.0], 1), {}, TypeError, "incompatible function arguments"),
        ((0.1, 0.0), {"ybar_": [0.0]}, TypeError, "incompatible function arguments"),
        ((0.1, 0.0), {"y": 0.0}, TypeError, "incompatible function arguments"),
        ((0.1, 0.0, [0.0]), {"y": 0.0}, TypeError, "incompatible function arguments"),
        ((), {}, TypeError, "incompatible function arguments"),
        (("0.1", 0.0, [0.0]), {}, TypeError, "y_com must be a real number, got str"),
        ((0.1, None), {"ybar": [0.0]}, TypeError, "y must be a real number, got NoneType"),
        ((0.1, 0.0, 0.0), {}, TypeError, "ybar must be a list, tuple or integer or float array of 1 real numbers"),
        ((0.1, 0.0, [0.0, 0.0]), {}, ValueError, "ybar must have length 1, got 2"),
        ((0.1, 0.0, ()), {}, ValueError, "ybar must have length 1, got 0"),
        ((0.1, 0.0, np.zeros(2)), {}, ValueError, r"ybar must have length 1, got shape \(2,\)"),
        ((0.1, 0.0, np.zeros((1, 1))), {}, ValueError, r"got shape \(1, 1\)"),
        ((0.1, 0.0, np.array(["q"])), {}, TypeError, "ybar must be a list, tuple"),
        ((0.1, 0.0, [None]), {}, TypeError, "ybar items must be a real number, got NoneType"),
    ],
)
def test_calls_off_the_fast_path_raise_as_before(design, args, kwargs, exc, match):
    c = Controller(design)
    c.step(0.1, 0.0, [0.0])
    before = c.state()
    with pytest.raises(exc, match=match):
        c.step(*args, **kwargs)
    after = c.state()
    assert all(np.array_equal(bits(before[k]), bits(after[k])) for k in before)


def test_unbound_step_and_subclasses(design):
    c = Controller(design)
    twin = Controller(design)
    assert bits(Controller.step(c, 0.1, 0.0, [0.0])) == bits(twin.step(0.1, 0.0, [0.0]))
    with pytest.raises(TypeError):
        Controller.step(object(), 0.1, 0.0, [0.0])

    class Sub(Controller):
        pass

    s = Sub(design)
    assert bits(s.step(0.1, 0.0, [0.0])) == bits(Controller(design).step(0.1, 0.0, [0.0]))
    with pytest.raises(RuntimeError, match="__init__ has not run"):
        Sub.__new__(Sub).step(0.1, 0.0, [0.0])
    # The exact type without __init__: the fast path's holder check hands it to the general path.
    with pytest.raises(RuntimeError, match="__init__ has not run"):
        Controller.__new__(Controller).step(0.1, 0.0, [0.0])


@pytest.mark.parametrize("which", ["r50", "wide"])
@pytest.mark.req("THREAD-STEP-MANY")
def test_step_many_is_repeated_step_with_bad_samples(which, design, wide):
    """Every output, status and the final state of step_many equal repeated step bit for bit,
    bad samples of every kind included; and a second call carries the state over."""
    g = design if which == "r50" else wide
    samples = [s for s in _samples(g.n_ybar, 1200, 5) if not isinstance(s[0], int) and not isinstance(s[1], int)]
    y_com = np.array([s[0] for s in samples])
    y = np.array([s[1] for s in samples])
    ybar = np.array([s[2] for s in samples])
    many, one = Controller(g), Controller(g)
    u1, s1 = many.step_many(y_com[:500], y[:500], ybar[:500])
    u2, s2 = many.step_many(y_com[500:], y[500:], np.asfortranarray(ybar[500:]))
    u, status = np.concatenate((u1, u2)), np.concatenate((s1, s2))
    expect, expect_status = [], []
    for a, b, row in zip(y_com, y, ybar):
        expect.append(one.step(a, b, row))
        expect_status.append(one.telemetry()["status"])
    assert np.array_equal(bits(u), bits(np.array(expect)))
    assert status.tolist() == expect_status
    assert np.count_nonzero(status & Status.REJECTED) >= 6
    sm, so = many.state(), one.state()
    assert all(np.array_equal(bits(sm[k]), bits(so[k])) for k in sm)


class _Doubles(float):
    """A float whose float() is twice its value: only the general path calls it."""

    def __float__(self):
        return float.__float__(self) * 2.0


@pytest.mark.parametrize("where", [0, 1, 2])
def test_a_float_subclass_is_read_through_float(where, design):
    args = [0.05, 0.01, [0.02]]
    doubled = [0.1, 0.02, [0.04]]
    if where < 2:
        args[where] = _Doubles(args[where])
    else:
        args[2] = [_Doubles(0.02)]
    for i in range(3):
        if i != where:
            doubled[i] = args[i]
    got = [cls(design).step(*args) for cls in (Controller, ReferenceController)]
    assert bits(got[0]) == bits(got[1]) == bits(Controller(design).step(*doubled))
