"""One rule for numbers and switches in both implementations: ȳ items that run Python code, an
instance without __init__, what is and is not a real number, errors that name the field and
other exceptions that propagate unchanged."""
import copy
import dataclasses
import decimal
import fractions
import math

import numpy as np
import pytest
from both_backends import BACKENDS, same, warm
from conftest import bits

from aofc_rt import Controller, r50
from aofc_rt.reference import Status


# ---- 3. ȳ items that run Python code ----------------------------------------------------------------
class _ClearsList(float):
    """A float whose float() empties the list it came in."""

    def __new__(cls, value, victim):
        obj = super().__new__(cls, value)
        obj.victim = victim
        return obj

    def __float__(self):
        self.victim.clear()
        return float.__float__(self) * 2.0


def test_ybar_item_that_clears_its_list(wide):
    outs = []
    for cls in BACKENDS:
        c = cls(wide)
        ybar = [0.0, 0.0]
        ybar[0] = _ClearsList(0.01, ybar)
        ybar[1] = _ClearsList(-0.02, ybar)
        outs.append(c.step(0.1, 0.0, ybar))
        assert c.telemetry()["status"] == Status.OK
        assert ybar == []
    assert bits(outs[0]) == bits(outs[1])
    # The values were float() of the items: 0.02 and -0.04.
    twin = Controller(wide)
    assert bits(twin.step(0.1, 0.0, [0.02, -0.04])) == bits(outs[0])


# ---- 4. an instance without __init__, and a second __init__ -----------------------------------------
@pytest.mark.parametrize("cls", BACKENDS)
@pytest.mark.req("GUARD-OBJECTS")
def test_methods_without_init_raise(cls, design):
    c = cls.__new__(cls)
    calls = [lambda: c.step(0, 0, [0]), c.state, c.reset, lambda: c.engage(True), c.telemetry,
             lambda: c.set_state({}), lambda: c.step_many(np.zeros(1), np.zeros(1), np.zeros((1, 1)))]
    for call in calls:
        with pytest.raises(RuntimeError, match="__init__ has not run"):
            call()
    if cls is Controller:
        with pytest.raises(RuntimeError, match="__init__ has not run"):
            c.design  # noqa: B018
    with pytest.raises(RuntimeError, match="already initialised"):
        cls(design).__init__(r50.paper_design(rate_hz=100))


# ---- 9. one rule for numbers and switches ---------------------------------------------------------------
NOT_REAL = [np.bool_(True), np.array(0.1), decimal.Decimal("0.1"), "0.1", None, 1j, np.complex128(1.0), b"1", [0.1]]
REAL = [True, 3, np.int64(-2), np.uint8(7), np.float32(0.1), np.float16(0.5), fractions.Fraction(1, 10),
        np.longdouble(0.1), 0.1, np.float64(-0.2)]


@pytest.mark.parametrize("value", NOT_REAL, ids=repr)
@pytest.mark.parametrize("where", ["y_com", "y", "ybar"])
@pytest.mark.req("GUARD-INPUT-TYPES")
def test_what_is_not_a_real_number_raises_type_error_in_both(design, value, where):
    for cls in BACKENDS:
        c = cls(design)
        warm(c, 20)
        before = c.state()
        args = {"y_com": 0.1, "y": 0.0, "ybar": [0.0]}
        args[where] = [value] if where == "ybar" else value
        with pytest.raises(TypeError, match="real number"):
            c.step(args["y_com"], args["y"], args["ybar"])
        assert same(before, c.state())


@pytest.mark.parametrize("value", REAL, ids=repr)
@pytest.mark.parametrize("where", ["y_com", "y", "ybar"])
def test_real_numbers_of_any_type_give_the_same_bits(design, value, where):
    outs = []
    for cls in BACKENDS:
        c = cls(design)
        args = {"y_com": 0.0, "y": 0.0, "ybar": [0.0]}
        args[where] = [value] if where == "ybar" else value
        outs.append((c.step(args["y_com"], args["y"], args["ybar"]), c.telemetry()["status"]))
        c2 = cls(design)
        args[where] = [float(value)] if where == "ybar" else float(value)
        assert bits(c2.step(args["y_com"], args["y"], args["ybar"])) == bits(outs[-1][0])
    assert bits(outs[0][0]) == bits(outs[1][0]) and outs[0][1] == outs[1][1]


@pytest.mark.parametrize("value, flag", [
    (10 ** 400, "BAD"), (-10 ** 400, "BAD"), (fractions.Fraction(10 ** 400, 3), "BAD"), (10 ** 300, "RANGE"),
])
@pytest.mark.parametrize("where", ["y_com", "y", "ybar"])
@pytest.mark.req("GUARD-INPUT-TYPES", "GUARD-BAD-Y-COM", "GUARD-BAD-Y", "GUARD-BAD-YBAR")
def test_numbers_beyond_the_double_range_are_rejected_samples(design, value, flag, where):
    expected = getattr(Status, f"{flag}_{where.upper()}")
    for cls in BACKENDS:
        c = cls(design)
        warm(c, 50)
        before, last = c.state(), c.telemetry()["u_cmd"]
        args = {"y_com": 0.1, "y": 0.0, "ybar": [0.0]}
        args[where] = [value] if where == "ybar" else value
        assert bits(c.step(args["y_com"], args["y"], args["ybar"])) == bits(last)
        assert c.telemetry()["status"] == expected
        assert same(before, c.state())


@pytest.mark.parametrize("cls", BACKENDS)
@pytest.mark.req("GUARD-NN-FADE")
def test_engage_takes_bools_only(cls, design):
    c = cls(design)
    for bad in ("no", None, math.nan, 1, 0, 1.0, np.array(True), [True]):
        with pytest.raises(TypeError, match="bool"):
            c.engage(bad)
        assert c.state()["nn_on"][0] == 1.0
    c.engage(np.bool_(False))
    assert c.state()["nn_on"][0] == 0.0
    c.engage(True)
    assert c.state()["nn_on"][0] == 1.0


def test_arrays_for_ybar_follow_the_rule(wide):
    for cls in BACKENDS:
        c = cls(wide)
        with pytest.raises(TypeError):
            c.step(0.1, 0.0, np.array([True, False]))
        with pytest.raises(TypeError):
            c.step(0.1, 0.0, np.array([1j, 0]))
        u = c.step(0.1, 0.0, np.array([1, -1], dtype=np.int8))
        assert bits(u) == bits(cls(wide).step(0.1, 0.0, [1.0, -1.0]))


# ---- 10. errors name the field; other exceptions propagate -----------------------------------------------
class _Hostile(dict):
    """A params mapping whose lookup of one name raises exc."""

    def __init__(self, base, name, exc):
        super().__init__(base)
        self.name, self.exc = name, exc

    def __getitem__(self, key):
        if key == self.name:
            raise self.exc
        return super().__getitem__(key)


@pytest.mark.parametrize("exc", [KeyboardInterrupt, MemoryError, RuntimeError("boom")])
def test_non_conversion_errors_propagate_unchanged(design, exc):
    with pytest.raises(type(exc) if isinstance(exc, Exception) else exc):
        dataclasses.replace(design, params=_Hostile(design.params, "PB", exc))
    # Past the Design (object.__setattr__), both controllers let it through too.
    bad = copy.copy(design)
    object.__setattr__(bad, "params", _Hostile(design.params, "PB", exc))
    for cls in BACKENDS:
        with pytest.raises(type(exc) if isinstance(exc, Exception) else exc):
            cls(bad)


class _ArrayRaises:
    def __init__(self, exc):
        self.exc = exc

    def __array__(self, dtype=None, copy=None):
        raise self.exc


@pytest.mark.parametrize("cls", BACKENDS)
def test_interrupt_during_set_state_propagates(cls, design):
    c = cls(design)
    warm(c, 30)
    good = c.state()
    with pytest.raises(KeyboardInterrupt):
        c.set_state(dict(good, W=_ArrayRaises(KeyboardInterrupt)))
    with pytest.raises(ValueError, match="^W: must be real numbers"):
        c.set_state(dict(good, W=_ArrayRaises(TypeError("no"))))
    assert same(c.state(), good)


@pytest.mark.parametrize("kw, field", [({"rate_hz": math.inf}, "rate_hz"), ({"rate_hz": 0.0}, "rate_hz"),
                                        ({"rate_hz": math.nan}, "rate_hz"), ({"act_tau": -1.0}, "act_tau")])
def test_paper_design_errors_name_the_field(kw, field):
    with pytest.raises(ValueError, match=f"^{field}: "):
        r50.paper_design(**kw)
