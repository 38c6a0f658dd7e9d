"""A hostile user's inputs, the same contract for the C++ module and the NumPy reference: memory
safety of every conversion, checkpoints that cannot lock the controller, one source of truth for a
design, one rule for numbers and switches, errors that name the field, pickling and threads."""
import copy
import dataclasses
import decimal
import fractions
import math
import pickle
import threading
import time

import numpy as np
import pytest
from conftest import bits

import aofc_rt
from aofc_rt import Controller, _core, r50
from aofc_rt.reference import RECOVER_AFTER, TINY, Status
from aofc_rt.reference import Controller as ReferenceController

BACKENDS = [Controller, ReferenceController]
STATE_FIELDS = ("x_rm", "eta", "E_hat", "W", "V", "v_hist", "y_hist", "u_hist", "u_hat", "u_last", "nn_gain")


def _warm(c, n=300, seed=0):
    rng = np.random.default_rng(seed)
    for k in range(n):
        c.step(0.1 * np.sign(np.sin(0.01 * k)), rng.normal(0, 0.02), list(rng.normal(0, 0.1, c.design.n_ybar)))


def _same(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(np.array_equal(bits(a[k]), bits(b[k])) for k in a)


def _pair(design, warm=300):
    cs = [cls(design) for cls in BACKENDS]
    for c in cs:
        _warm(c, warm)
    return cs


def _outcome(fn):
    try:
        return fn(), None
    except Exception as exc:  # noqa: BLE001 - the type and message are compared
        return None, (type(exc), str(exc))


# ---- 1. set_state converts every value and reads it while it is alive -----------------------------
@pytest.mark.parametrize("cls", BACKENDS)
def test_set_state_reads_converted_values(cls, design):
    c = cls(design)
    _warm(c)
    st = c.state()
    st["x_rm"] = [0.125, 0.25, 0.5]                                  # a list
    st["E_hat"] = np.array([0.5, -0.25, 2.0], dtype=np.float32)      # float32
    st["W"] = [1, 0, -1, 2, 0, 1]                                    # ints
    V = np.asfortranarray(np.arange(st["V"].size, dtype=float).reshape(st["V"].shape) / 100.0)
    st["V"] = V                                                       # Fortran order
    st["v_hist"] = tuple(float(x) for x in st["v_hist"])             # a tuple
    c.set_state(st)
    got = c.state()
    assert got["x_rm"].tolist() == [0.125, 0.25, 0.5]
    assert got["E_hat"].tolist() == [0.5, -0.25, 2.0]
    assert got["W"].tolist() == [1.0, 0.0, -1.0, 2.0, 0.0, 1.0]
    assert np.array_equal(bits(got["V"]), bits(np.ascontiguousarray(V)))
    assert np.array_equal(bits(got["v_hist"]), bits(np.array(st["v_hist"])))


# ---- 2. no state shared between controllers ---------------------------------------------------------
class _RestoresOther:
    """An array-like whose conversion restores another controller first."""

    def __init__(self, value, other, other_state):
        self.value, self.other, self.other_state = value, other, other_state

    def __array__(self, dtype=None, copy=None):
        self.other.set_state(self.other_state)
        return np.asarray(self.value, dtype=dtype)


@pytest.mark.parametrize("cls", BACKENDS)
def test_reentrant_restore_keeps_checkpoints_apart(cls, design):
    a, b = cls(design), cls(design)
    _warm(a, 200, seed=1)
    _warm(b, 300, seed=2)
    sa, sb = a.state(), b.state()
    tampered = dict(sa)
    for key in STATE_FIELDS + ("nn_on",):
        tampered[key] = _RestoresOther(sa[key], b, sb)
    a.set_state(tampered)
    assert _same(a.state(), sa) and _same(b.state(), sb)


class _Yields:
    """An array-like whose conversion lets another thread run (time.sleep releases the GIL)."""

    def __init__(self, value):
        self.value = value

    def __array__(self, dtype=None, copy=None):
        time.sleep(0)
        return np.asarray(self.value, dtype=dtype)


@pytest.mark.parametrize("cls", BACKENDS)
def test_threads_restoring_two_controllers(cls, design):
    cs = [cls(design) for _ in range(2)]
    checkpoints = []
    for i, c in enumerate(cs):
        _warm(c, 100 + 100 * i, seed=i)
        checkpoints.append(c.state())
    bad = []

    def work(i):
        yielding = {k: _Yields(v) for k, v in checkpoints[i].items()}
        for _ in range(200):
            cs[i].set_state(yielding)
            if not _same(cs[i].state(), checkpoints[i]):
                bad.append(i)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert bad == []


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


# ---- 5. no finite checkpoint locks the controller -----------------------------------------------------
def _valid_samples(design, n, seed):
    rng = np.random.default_rng(seed)
    p = design.params
    lim = [min(1.0, 0.9 * float(p["y_com_max"])), min(1.0, 0.9 * float(p["y_max"]))]
    lim += [min(1.0, 0.9 * float(b)) for b in p["ybar_max"]]
    return [(float(rng.uniform(-lim[0], lim[0])), float(rng.uniform(-lim[1], lim[1])),
             [float(rng.uniform(-b, b)) for b in lim[2:]]) for _ in range(n)]


def _fly_both(cs, samples):
    """Both controllers on the same samples, bit for bit; the longest run of rejected samples."""
    worst = run = 0
    for args in samples:
        u = [c.step(*args) for c in cs]
        tel = [c.telemetry() for c in cs]
        assert bits(u[0]) == bits(u[1]) and tel[0]["status"] == tel[1]["status"]
        assert math.isfinite(u[0])
        run = run + 1 if tel[0]["status"] & Status.REJECTED else 0
        worst = max(worst, run)
    assert _same(cs[0].state(), cs[1].state())
    return worst


@pytest.mark.parametrize("which", ["r50", "wide"])
def test_huge_finite_checkpoints_are_refused_or_recovered(which, design, wide):
    g = design if which == "r50" else wide
    samples = _valid_samples(g, 60, 4)
    refused = 0
    for field in STATE_FIELDS + ("nn_on",):
        for big in (1e304, 1e306, 1e308):
            for index in range(len(Controller(g).state()[field])):
                cs = _pair(g, 50)
                st = cs[0].state()
                st[field] = st[field].copy()
                st[field][index] = big
                results = [_outcome(lambda c=c: c.set_state(st)) for c in cs]
                assert results[0][1] == results[1][1], (field, big)
                if results[0][1] is not None:
                    assert results[0][1][0] is ValueError and results[0][1][1].startswith(field + ":")
                    refused += 1
                    continue
                assert _fly_both(cs, samples) < RECOVER_AFTER
    assert refused > 0


@pytest.mark.parametrize("which", ["r50", "wide"])
def test_random_checkpoints_near_the_bounds(which, design, wide):
    """Every field near its acceptance bound, in random combinations: both implementations accept
    or refuse alike (naming the same field), and an accepted one never rejects more than
    RECOVER_AFTER - 1 valid samples in a row."""
    g = design if which == "r50" else wide
    rng = np.random.default_rng(8)
    bounds = ReferenceController(g).bounds
    samples = _valid_samples(g, 40, 5)
    accepted = refused = 0
    for trial in range(40):
        cs = _pair(g, 20)
        st = cs[0].state()
        for field in ("x_rm", "eta", "E_hat", "v_hist", "y_hist", "u_hist", "u_last"):
            if st[field].size and rng.random() < 0.5:
                factor = rng.choice([1.0, 1.0 - 1e-16, 1.0 + 2.3e-16, 0.5, 1e-3], st[field].shape)
                st[field] = rng.choice([-1.0, 1.0], st[field].shape) * bounds[field] * factor
        results = [_outcome(lambda c=c: c.set_state(st)) for c in cs]
        assert results[0][1] == results[1][1], trial
        if results[0][1] is not None:
            refused += 1
            continue
        accepted += 1
        assert _fly_both(cs, samples) < RECOVER_AFTER
    assert accepted > 0 and refused > 0


@pytest.mark.parametrize("field", ["x_rm", "E_hat", "v_hist", "u_hist"])
def test_bound_is_exact(field, design):
    """Exactly at a bound accepted, the next double beyond refused, in both."""
    bound = ReferenceController(design).bounds[field]
    for value, ok in ((bound, True), (np.nextafter(bound, np.inf), False), (-bound, True),
                      (np.nextafter(-bound, -np.inf), False)):
        for cls in BACKENDS:
            c = cls(design)
            st = c.state()
            st[field] = st[field].copy()
            st[field][0] = value
            if ok:
                c.set_state(st)
                assert bits(c.state()[field][0]) == bits(value)
            else:
                with pytest.raises(ValueError, match=f"^{field}: beyond the bound"):
                    c.set_state(st)


def test_recovery_to_the_safe_state_bit_for_bit():
    """A checkpoint at the bound of x_rm: its next state would leave the bounds, so the sample is
    rejected; after RECOVER_AFTER - 1 of them, the sample is computed from the safe state (NN out,
    W0/V0, model at the measurements)."""
    g = r50.paper_design()
    cs = [cls(g) for cls in BACKENDS]
    bounds = ReferenceController(g).bounds
    st = cs[0].state()
    st["x_rm"] = np.full(3, -bounds["x_rm"])
    statuses = []
    for c in cs:
        c.set_state(st)
    for _ in range(RECOVER_AFTER):
        u = [c.step(0.1, 0.01, [0.02]) for c in cs]
        assert bits(u[0]) == bits(u[1])
        statuses.append(cs[0].telemetry()["status"])
        assert cs[1].telemetry()["status"] == statuses[-1]
    assert statuses == [Status.NONFINITE_INTERNAL] * (RECOVER_AFTER - 1) + [Status.RECOVERED]
    for c in cs:
        s = c.state()
        assert s["nn_on"][0] == 0.0 and s["nn_gain"][0] == 0.0
        assert np.array_equal(s["W"], g.params["W0"]) and np.array_equal(s["V"], g.params["V0"])
        assert s["y_hist"][0] == 0.01 and np.all(s["y_hist"][1:] == 0.01)
    assert _same(cs[0].state(), cs[1].state())
    # Ordinary samples are used from there, the NN out until engaged again.
    assert _fly_both(cs, _valid_samples(g, 50, 1)) == 0
    for c in cs:
        c.engage(True)
    assert _fly_both(cs, _valid_samples(g, 200, 2)) == 0
    assert cs[0].state()["nn_gain"][0] == 1.0


def test_status_flags_are_the_cores():
    names = [n for n in Status.__members__]
    assert "RECOVERED" in names and Status.RECOVERED == 1 << 10 and aofc_rt.Status is Status
    for name in names:
        assert int(getattr(_core.Status, name)) == int(Status[name]), name


# ---- 6. one source of truth for a design ---------------------------------------------------------------
@pytest.mark.parametrize("change, message", [
    ({"nn_spacing": 3}, "nn_spacing: params give 2, Design.nn_spacing is 3"),
    ({"act_delay": 2}, "act_delay: params give 6, Design.act_delay is 2"),
    ({"r": 2}, "has shape"),
    ({"n2": 4}, "has shape"),
    ({"dt": 0.0}, "dt: must be positive"),
    ({"n1": 3}, r"n1: must be >= r \+ 1"),
])
def test_design_fields_and_params_cannot_disagree(design, change, message):
    with pytest.raises(ValueError, match=message):
        dataclasses.replace(design, **change)


def test_design_params_are_read_only(design):
    with pytest.raises(TypeError):
        design.params["nn_spacing"] = np.array(3.0)
    with pytest.raises(ValueError, match="read-only"):
        design.params["W0"][0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        design.nn_spacing = 3


@pytest.mark.parametrize("value", [3.0, True, "3", None])
def test_design_dimensions_must_be_integers(design, value):
    with pytest.raises(TypeError, match="^r: must be an integer"):
        dataclasses.replace(design, r=value)


# ---- 7. the reference refuses exactly what C++ refuses --------------------------------------------------
def _bad_designs(g):
    """(what, design or the error its construction raised) for one bad value each."""
    p = g.params
    edits = [
        ("Phi_rm NaN", {"Phi_rm": np.where(np.eye(g.r) > 0, np.nan, p["Phi_rm"])}, {}),
        ("PB inf", {"PB": np.full(g.n_e, np.inf)}, {}),
        ("y_max NaN", {"y_max": np.nan}, {}),
        ("y_max 0", {"y_max": 0.0}, {}),
        ("y_com_max -1", {"y_com_max": -1.0}, {}),
        ("ybar_max NaN", {"ybar_max": np.full(g.n_ybar, np.nan)}, {}),
        ("W_max 0", {"W_max": 0.0}, {}),
        ("W_max inf", {"W_max": np.inf}, {}),
        ("V_max NaN", {"V_max": np.nan}, {}),
        ("act_delay -1", {"act_delay": -1.0}, {"act_delay": -1}),
        ("act_delay 65", {"act_delay": 65.0}, {"act_delay": 65}),
        ("act_delay 2.5", {"act_delay": 2.5}, {}),
        ("nn_spacing 0", {"nn_spacing": 0.0}, {"nn_spacing": 0}),
        ("nn_spacing 70", {"nn_spacing": 70.0}, {"nn_spacing": 70}),
        ("act_alpha 1.5", {"act_alpha": 1.5}, {}),
        ("act_alpha 0", {"act_alpha": 0.0}, {}),
        ("act_rate_step 0", {"act_rate_step": 0.0}, {}),
        ("act_pos -1", {"act_pos": -1.0}, {}),
        ("W0 beyond W_max", {"W0": np.full(g.n2 + 1, 100.0)}, {}),
        ("V0 beyond V_max", {"V0": np.full((g.n_mu, g.n2), 100.0)}, {}),
        ("b0 0", {"b0": 0.0}, {}),
        ("lambda_W 1.5", {"lambda_W": np.full(g.n2 + 1, 1.5)}, {}),
        ("lambda_V -0.1", {"lambda_V": np.full(g.n_mu, -0.1)}, {}),
        ("nn_fade_step 0", {"nn_fade_step": 0.0}, {}),
        ("nn_fade_step 1.5", {"nn_fade_step": 1.5}, {}),
        ("adaptive 2", {"adaptive": 2.0}, {}),
        ("hedge 0.5", {"hedge": 0.5}, {}),
        ("mu_scale text", {"mu_scale": ["x"] * g.n_mu}, {}),
        ("Gamma_o wrong shape", {"Gamma_o": np.zeros((2, 2))}, {}),
    ]
    for what, params, fields in edits:
        try:
            yield what, dataclasses.replace(g, params=dict(g.params, **params), **fields)
        except (TypeError, ValueError) as exc:
            yield what, exc


@pytest.mark.parametrize("which", ["r50", "wide"])
def test_same_bad_designs_refused_by_both(which, design, wide):
    g = design if which == "r50" else wide
    by_design = by_controllers = 0
    for what, bad in _bad_designs(g):
        if isinstance(bad, Exception):
            assert isinstance(bad, ValueError), what
            by_design += 1
            continue
        results = [_outcome(lambda cls=cls: cls(bad)) for cls in BACKENDS]
        assert results[0][1] is not None and results[0][1] == results[1][1], (what, results)
        assert results[0][1][0] is ValueError
        by_controllers += 1
    assert by_design >= 3 and by_controllers >= 20


# ---- 8. flushing after set_state -------------------------------------------------------------------
@pytest.mark.parametrize("which", ["r50", "wide"])
def test_tiny_values_in_a_checkpoint_are_flushed_alike(which, design, wide):
    g = design if which == "r50" else wide
    cs = _pair(g, 100)
    st = cs[0].state()
    for k, tiny in zip(("x_rm", "eta", "E_hat", "W", "V", "v_hist", "y_hist", "u_hist"),
                       (5e-324, -1e-101, 2e-308, 1e-200, -5e-324, 9e-101, -1e-300, 1e-150)):
        if st[k].size:
            st[k] = st[k].copy()
            st[k].reshape(-1)[-1] = tiny
    st["u_hat"] = np.array([1e-310])
    for c in cs:
        c.set_state(st)
    restored = cs[0].state()
    assert _same(restored, cs[1].state())
    for k in ("x_rm", "eta", "E_hat", "W", "V", "v_hist", "y_hist", "u_hist"):
        if st[k].size:
            assert bits(restored[k].reshape(-1)[-1]) == 0, k
    assert bits(restored["u_hat"][0]) == 0
    assert _fly_both(cs, _valid_samples(g, 100, 3)) == 0


@pytest.mark.parametrize("which", ["r50", "wide"])
@pytest.mark.parametrize("tiny", [5e-324, -1e-310, 1e-200])
def test_tiny_measurements_are_flushed_alike(which, tiny, design, wide):
    """A measurement below TINY enters the step and the histories as +0.0 in both implementations."""
    g = design if which == "r50" else wide
    cs = _pair(g, 50)
    for c in cs:
        c.step(0.1, tiny, [tiny] * g.n_ybar)
    st = cs[0].state()
    assert _same(st, cs[1].state())
    if st["y_hist"].size:                          # newest first
        assert bits(st["y_hist"].reshape(-1)[0]) == 0
    assert _fly_both(cs, _valid_samples(g, 50, 4)) == 0


def test_states_decaying_through_tiny_are_flushed_alike(design):
    """After a run, zero input: every state decays geometrically through TINY to 0 (by about 8,000
    samples here, the commands themselves pass below TINY around 7,850). At every step no stored
    value is below TINY but non-zero (u_last aside: returned as is, it never enters arithmetic),
    and the two implementations hold the same bits."""
    cs = _pair(design, 400)
    n_tiny_u = 0
    for k in range(8100):
        u = [c.step(0.0, 0.0, [0.0]) for c in cs]
        assert bits(u[0]) == bits(u[1]), k
        n_tiny_u += 0 < abs(u[0]) < TINY
        if k < 700:                                   # nothing near TINY yet (measured: from ~830)
            continue
        st = [c.state() for c in cs]
        assert _same(st[0], st[1]), k
        for key, a in st[0].items():
            if key == "u_last":
                continue
            a = np.abs(np.asarray(a, dtype=np.float64))
            assert not np.any((a > 0) & (a < TINY)), (k, key)
    assert n_tiny_u > 0                               # the commands did pass through the tiny range


# ---- 9. one rule for numbers and switches ---------------------------------------------------------------
NOT_REAL = [np.bool_(True), np.array(0.1), decimal.Decimal("0.1"), "0.1", None, 1j, np.complex128(1.0), b"1", [0.1]]
REAL = [True, 3, np.int64(-2), np.uint8(7), np.float32(0.1), np.float16(0.5), fractions.Fraction(1, 10),
        np.longdouble(0.1), 0.1, np.float64(-0.2)]


@pytest.mark.parametrize("value", NOT_REAL, ids=repr)
@pytest.mark.parametrize("where", ["y_com", "y", "ybar"])
def test_what_is_not_a_real_number_raises_type_error_in_both(design, value, where):
    for cls in BACKENDS:
        c = cls(design)
        _warm(c, 20)
        before = c.state()
        args = {"y_com": 0.1, "y": 0.0, "ybar": [0.0]}
        args[where] = [value] if where == "ybar" else value
        with pytest.raises(TypeError, match="real number"):
            c.step(args["y_com"], args["y"], args["ybar"])
        assert _same(before, c.state())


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
def test_numbers_beyond_the_double_range_are_rejected_samples(design, value, flag, where):
    expected = getattr(Status, f"{flag}_{where.upper()}")
    for cls in BACKENDS:
        c = cls(design)
        _warm(c, 50)
        before, last = c.state(), c.telemetry()["u_cmd"]
        args = {"y_com": 0.1, "y": 0.0, "ybar": [0.0]}
        args[where] = [value] if where == "ybar" else value
        assert bits(c.step(args["y_com"], args["y"], args["ybar"])) == bits(last)
        assert c.telemetry()["status"] == expected
        assert _same(before, c.state())


@pytest.mark.parametrize("cls", BACKENDS)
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
    _warm(c, 30)
    good = c.state()
    with pytest.raises(KeyboardInterrupt):
        c.set_state(dict(good, W=_ArrayRaises(KeyboardInterrupt)))
    with pytest.raises(ValueError, match="^W: must be real numbers"):
        c.set_state(dict(good, W=_ArrayRaises(TypeError("no"))))
    assert _same(c.state(), good)


@pytest.mark.parametrize("kw, field", [({"rate_hz": math.inf}, "rate_hz"), ({"rate_hz": 0.0}, "rate_hz"),
                                        ({"rate_hz": math.nan}, "rate_hz"), ({"act_tau": -1.0}, "act_tau")])
def test_paper_design_errors_name_the_field(kw, field):
    with pytest.raises(ValueError, match=f"^{field}: "):
        r50.paper_design(**kw)


# ---- 11. pickle, copy, deepcopy ---------------------------------------------------------------------------
@pytest.mark.parametrize("how", ["pickle", "copy", "deepcopy"])
@pytest.mark.parametrize("cls", BACKENDS)
def test_controllers_pickle_and_copy_bit_identical(cls, how, design):
    c = cls(design)
    _warm(c, 400, seed=6)
    c.engage(False)
    c.step(0.1, 0.0, [0.0])
    twin = {"pickle": lambda x: pickle.loads(pickle.dumps(x)), "copy": copy.copy, "deepcopy": copy.deepcopy}[how](c)
    assert type(twin) is cls and twin is not c
    assert _same(c.state(), twin.state())
    samples = _valid_samples(design, 300, 9)
    for args in samples:
        assert bits(c.step(*args)) == bits(twin.step(*args))
    assert _same(c.state(), twin.state())


def test_design_pickles(design):
    back = pickle.loads(pickle.dumps(design))
    assert back.dims == design.dims and back.nn_spacing == design.nn_spacing and back.act_delay == design.act_delay
    assert all(np.array_equal(bits(back.params[k]), bits(design.params[k])) for k in design.params)
    assert bits(Controller(back).step(0.1, 0.0, [0.0])) == bits(Controller(design).step(0.1, 0.0, [0.0]))


# ---- GIL and threads ---------------------------------------------------------------------------------------
def _recorded(design, n, seed):
    rng = np.random.default_rng(seed)
    y_com = np.where(np.sin(np.arange(n) * 0.003 + seed) > 0, 0.15, -0.1)
    y = rng.normal(0, 0.05, n)
    ybar = rng.normal(0, 0.2, (n, design.n_ybar))
    y[n // 3] = np.nan  # a bad sample in every stream
    return y_com, y, ybar


@pytest.mark.parametrize("which", ["r50", "wide"])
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
        assert _same(c.state(), one.state())
        outs.append(u)
    assert np.array_equal(bits(outs[0]), bits(outs[1]))
    c = Controller(design)
    with pytest.raises(ValueError, match="ybar: has shape"):
        c.step_many(y_com, y, ybar[:-1])
    with pytest.raises(TypeError):
        c.step_many(list(y_com), y, ybar)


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


# ---- the catalogue's last survivors: safe state, reset, bounds -------------------------------------------
def test_recover_after_is_the_documented_three():
    """README, status RECOVERED: the safe state after RECOVER_AFTER = 3 internal rejections in a row
    (the reference reads the constant from the core, so only the documented value can tell)."""
    assert RECOVER_AFTER == 3


def test_no_safe_state_for_an_output_beyond_the_model_bound():
    """With y_max = +Inf an output may be valid yet beyond the bound of x_rm (here 1e147 > 4e146,
    and within the history bound 6e147): the safe state, which puts x_rm at y, is then impossible,
    so every sample stays rejected, in both implementations alike."""
    g = r50.paper_design()
    new = dict(g.params)
    new["y_max"] = np.array(np.inf)
    g = dataclasses.replace(g, params=new)
    b = ReferenceController(g).bounds
    y = 1e147
    assert b["x_rm"] < y <= b["y_hist"]
    cs = [cls(g) for cls in BACKENDS]
    for _ in range(2 * RECOVER_AFTER):
        u = [c.step(0.1, y, [0.0]) for c in cs]
        assert bits(u[0]) == bits(u[1])
        tel = [c.telemetry()["status"] for c in cs]
        assert tel[0] == tel[1] and tel[0] & Status.NONFINITE_INTERNAL and not tel[0] & Status.RECOVERED
    assert _same(cs[0].state(), cs[1].state())


@pytest.mark.parametrize("which", ["W0", "V0"])
def test_reset_flushes_tiny_initial_weights(which):
    """A design's W0 or V0 with a subnormal entry: reset stores it as +0 in both implementations."""
    g = r50.paper_design()
    new = dict(g.params)
    w = np.array(new[which], dtype=np.float64).copy()
    w.reshape(-1)[-1] = 5e-310
    new[which] = w
    g = dataclasses.replace(g, params=new)
    cs = [cls(g) for cls in BACKENDS]
    key = "W" if which == "W0" else "V"
    for c in cs:
        assert bits(c.state()[key].reshape(-1)[-1]) == 0
    assert _same(cs[0].state(), cs[1].state())


def test_subnormal_anchors_change_no_committed_value():
    """W0 and V0 subnormal (±k·1e-310, 5e-324, exact zeros): both implementations take them as 0
    at init, which keeps subnormal operands out of every weight law. The claim that this changes no
    committed value, checked: the C++ core against a reference whose laws use the anchors as given,
    bit for bit in every u, telemetry value and state, through learning (weights far from 0) and a
    decay of every weight through 1e-100 to 0. (Anchors of ±1e-101, normal numbers below TINY, do
    change this run's bits, from step 1346: only subnormal anchors are zeroed.)"""
    g = r50.paper_design()
    new = dict(g.params)
    rng = np.random.default_rng(7)
    raw = {}
    for k in ("W0", "V0"):
        a = np.asarray(new[k], dtype=np.float64)
        x = rng.choice([-1.0, 1.0], a.size) * rng.integers(0, 220, a.size) * 1e-310  # below 2.2e-308
        x[0] = 5e-324
        raw[k] = x.reshape(a.shape)
        new[k] = raw[k]
    g = dataclasses.replace(g, params=new)
    core, ref = Controller(g), ReferenceController(g)
    assert np.all(ref.p["W0"] == 0) and np.all(ref.p["V0"] == 0)
    ref.p["W0"], ref.p["V0"] = raw["W0"].copy(), raw["V0"].copy()  # the laws on the raw anchors
    assert _same(core.state(), ref.state())
    taught, zero_from = 0.0, None
    for k in range(600 + 8000):
        y_com = 0.1 * np.sign(np.sin(0.02 * k)) if k < 600 else 0.0
        y = 0.05 * np.sin(0.013 * k) if k < 600 else 0.0
        u = [c.step(y_com, y, [0.0]) for c in (core, ref)]
        assert bits(u[0]) == bits(u[1]), k
        if k % 50 == 0 or k == 599:
            assert _same(core.state(), ref.state()) and _same(core.telemetry(), ref.telemetry()), k
        if k == 599:
            st = core.state()
            taught = max(np.max(np.abs(st["W"])), np.max(np.abs(st["V"])))
        if k >= 600 and zero_from is None:
            st = core.state()
            if not np.any(st["W"]) and not np.any(st["V"]):
                zero_from = k
    assert _same(core.state(), ref.state())
    assert taught > 1e-3 and zero_from is not None  # both regimes were there


def test_history_bound_is_its_closed_form_with_a_small_V_max():
    """v and y enter μ = mu_scale ⊙ [...] and then z = Vᵀμ, so the history bound is
    STATE_LIMIT / max(1, Σ|mu_scale| · max(1, V_max)): with V_max = 0.25 the floor of 1 is what holds."""
    from aofc_rt.spec import STATE_LIMIT
    g = r50.paper_design()
    new = dict(g.params)
    new["V_max"] = np.array(0.25)
    new["V0"] = np.zeros_like(np.asarray(new["V0"]))
    g = dataclasses.replace(g, params=new)
    s = float(np.sum(np.abs(np.asarray(g.params["mu_scale"]))))
    expected = STATE_LIMIT / max(1.0, s * max(1.0, 0.25))
    b = ReferenceController(g).bounds
    assert b["v_hist"] == pytest.approx(expected, rel=1e-15) and b["y_hist"] == b["v_hist"]


def test_each_ybar_has_its_own_bound(wide):
    """ybar_max[i] bounds ȳ_i: with ybar_max = [0.5, 2], ȳ = [0.1, 1.5] is valid and [0.6, 0.1] is not."""
    new = dict(wide.params)
    new["ybar_max"] = np.array([0.5, 2.0])
    g = dataclasses.replace(wide, params=new)
    for cls in BACKENDS:
        c = cls(g)
        c.step(0.01, 0.0, [0.1, 1.5])
        assert not c.telemetry()["status"] & Status.REJECTED, cls
        c.step(0.01, 0.0, [0.6, 0.1])
        assert c.telemetry()["status"] == Status.RANGE_YBAR, cls
