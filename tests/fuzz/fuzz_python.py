"""atheris target on the Python module: the C++ Controller and the NumPy reference, driven by the
same fuzzed operations (steps with any numbers or wrong types, engage, corrupted checkpoints), must
raise the same exception types or agree bit for bit in every output and state."""
import decimal
import fractions
import pickle
import sys

import atheris
import numpy as np

with atheris.instrument_imports(include=["aofc_rt"]):
    from aofc_rt import Controller, instantiations, r50
    from aofc_rt.design import random_design
    from aofc_rt.reference import Controller as ReferenceController

_rng = np.random.default_rng(2026)
DESIGNS = [r50.paper_design()] + [random_design(_rng, *dims) for dims in instantiations()]
DESIGNS += [r50.paper_design(adaptation=law) for law in ("composite", "observer")]  # beyond the paper
DESIGNS += [random_design(_rng, *dims, adaptation="composite") for dims in instantiations()[:3]]
SPECIAL = [float("nan"), float("inf"), -float("inf"), 1e308, -1e-310, -0.0, 0.0, 1e6, 10 ** 400, -10 ** 400,
           fractions.Fraction(1, 3), np.float32(0.1), np.int64(3), True, np.longdouble(0.2)]
NOT_REAL = [None, "0.1", [0.1], b"x", object(), np.bool_(True), np.array(0.1), decimal.Decimal("0.1"), 1j]
SWITCHES = [True, False, np.bool_(True), np.bool_(False), None, "no", 1, 0, float("nan"), np.array(True)]


def _number(fdp):
    kind = fdp.ConsumeIntInRange(0, 9)
    if kind < 5:
        return fdp.ConsumeFloatInRange(-2.0, 2.0)
    if kind < 7:
        return fdp.ConsumeFloat()
    if kind < 9:
        return SPECIAL[fdp.ConsumeIntInRange(0, len(SPECIAL) - 1)]
    return NOT_REAL[fdp.ConsumeIntInRange(0, len(NOT_REAL) - 1)]


def _ybar(fdp, n):
    kind = fdp.ConsumeIntInRange(0, 7)
    if kind == 0:
        return [_number(fdp) for _ in range(fdp.ConsumeIntInRange(0, n + 2))]
    if kind == 1:
        return np.full((1, n), 0.1)
    if kind == 2:
        return None
    return [_number(fdp) if fdp.ConsumeIntInRange(0, 5) == 0 else fdp.ConsumeFloatInRange(-2, 2) for _ in range(n)]


def _call(ctrl, name, *args):
    try:
        return getattr(ctrl, name)(*args), None
    except (TypeError, ValueError) as exc:
        return None, (type(exc), str(exc) if isinstance(exc, ValueError) else "")


def _bits(x):
    return np.asarray(x, dtype=np.float64).view(np.uint64)


def _same(a, b):
    sa, sb = a.state(), b.state()
    assert sa.keys() == sb.keys()
    for k in sa:
        assert sa[k].shape == sb[k].shape and np.array_equal(_bits(sa[k]), _bits(sb[k])), k
    ta, tb = a.telemetry(), b.telemetry()
    for k in ta:
        assert _bits(ta[k]) == _bits(tb[k]), k


def TestOneInput(data):
    fdp = atheris.FuzzedDataProvider(data)
    design = DESIGNS[fdp.ConsumeIntInRange(0, len(DESIGNS) - 1)]
    a, b = Controller(design), ReferenceController(design)
    for _ in range(fdp.ConsumeIntInRange(0, 60)):
        op = fdp.ConsumeIntInRange(0, 11)
        if op == 0:
            on = SWITCHES[fdp.ConsumeIntInRange(0, len(SWITCHES) - 1)]
            assert _call(a, "engage", on)[1] == _call(b, "engage", on)[1]
        elif op == 10 and fdp.ConsumeBool():
            a, b = pickle.loads(pickle.dumps(a)), pickle.loads(pickle.dumps(b))
        elif op == 1:
            st = a.state()
            key = sorted(st)[fdp.ConsumeIntInRange(0, len(st) - 1)]
            how = fdp.ConsumeIntInRange(0, 6)
            if how == 1:
                del st[key]
            elif how == 2:
                st[key] = np.zeros(st[key].size + 1)
            elif how == 3 and st[key].size:
                st[key] = st[key].copy()
                st[key].reshape(-1)[0] = fdp.ConsumeFloat() if fdp.ConsumeBool() else float("nan")
            elif how == 4:
                st["extra"] = np.zeros(1)
            elif how in (5, 6) and st[key].size:  # at, around or far beyond the acceptance bounds
                bound = b.bounds.get(key, 1.0)
                scale = [1.0, 1.0 + 2.3e-16, 1.0 - 1.2e-16, 1e154, 1e-200][fdp.ConsumeIntInRange(0, 4)]
                st[key] = st[key].copy()
                st[key].reshape(-1)[fdp.ConsumeIntInRange(0, st[key].size - 1)] = (
                    bound * scale * (1 if fdp.ConsumeBool() else -1))
            ra, ea = _call(a, "set_state", st)
            rb, eb = _call(b, "set_state", st)
            assert ea == eb, (key, how, ea, eb)
        else:
            args = (_number(fdp), _number(fdp), _ybar(fdp, design.n_ybar))
            ua, ea = _call(a, "step", *args)
            ub, eb = _call(b, "step", *args)
            assert ea == eb, (args, ea, eb)
            if ea is None:
                assert _bits(ua) == _bits(ub) and np.isfinite(ua), (args, ua, ub)
        _same(a, b)


if __name__ == "__main__":
    atheris.Setup(sys.argv, TestOneInput)
    atheris.Fuzz()
