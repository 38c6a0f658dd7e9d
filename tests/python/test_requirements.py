"""Requirements traced to code and tests (docs/requirements.toml, docs/traceability.md).

Every requirement has a test (a pytest marker ``req`` or a ctest label ``REQ:ID``), every id a test
names is a requirement, every function a requirement names exists, every status bit has its
requirement, and docs/traceability.md is the table the files give. The checker is
tests/python/traceability.py; each kind of problem is fed to it once in a small broken example, so
that none of these checks can pass by checking nothing. Reads files only: no compiled module.
"""
from __future__ import annotations

from pathlib import Path

import pytest
import traceability as tr


def test_every_requirement_is_traced():
    trace = tr.check()
    assert not trace.problems, "\n".join(trace.problems)
    assert len(trace.requirements) >= 60
    kinds = {rid.split("-")[0] for rid in trace.requirements}
    assert {"EQ", "GUARD", "CKPT", "HEAP", "NOEXCEPT", "BITEXACT", "THREAD", "CAPI", "FMU"} <= kinds


def test_the_issue_equations_and_every_status_bit_have_a_requirement():
    reqs = tr.check().requirements
    for n in (10, 20, 21, 22, 23, 24, 27, 33, 36, 37, 38, 39, 49, 50, 51, 66, 78, 79):
        assert f"EQ-{n}" in reqs and f"paper eq. {n}" in reqs[f"EQ-{n}"]["source"]
    bits = tr.status_bits(tr.STATUS)
    assert len(bits) == 11 and "W_PROJECTED" in bits and "RECOVERED" in bits
    assert all("GUARD-" + b.replace("_", "-") in reqs for b in bits)


def test_the_traceability_page_is_up_to_date():
    want = tr.render(tr.check())
    have = tr.TABLE.read_text(encoding="utf-8") if tr.TABLE.exists() else ""
    assert have == want, ("docs/traceability.md is not what docs/requirements.toml and the tests give: "
                          "run python tests/python/traceability.py --write")


def test_markers_and_labels_are_read_as_pytest_and_ctest_see_them():
    trace = tr.check()
    assert "test_bit_exact.py" in trace.tests["BITEXACT-REF"]                     # module pytestmark
    assert "test_guards.py::test_weight_projection_at_one_ulp" in trace.tests["GUARD-W-PROJECTED"]
    assert "ctest soak" in trace.tests["HEAP-0"] and "ctest controller" in trace.tests["HEAP-0"]
    # The labels are appended: the soak keeps slow (make check runs ctest -LE slow), text_readers readers.
    text = tr._cmake_text(tr.CTESTS)
    assert "set_tests_properties(soak PROPERTIES LABELS slow)" in text
    assert text.index("LABELS slow") < text.index("TEST soak APPEND")
    assert "set_tests_properties(text_readers PROPERTIES LABELS readers)" in text


# ---- the checker fails on each kind of problem ---------------------------------------------------

GOOD_PY = '''\
import pytest

pytestmark = pytest.mark.req("EQ-1")


class Block:
    def step(self):
        pass


def sigma(x):
    return x


@pytest.mark.parametrize("x", [pytest.param(1, marks=pytest.mark.req("GUARD-W-PROJECTED"))])
@pytest.mark.req("GUARD-A")
def test_sigma(x):
    assert sigma(x) == x
'''

GOOD_HPP = '''\
namespace aofc {
namespace nn {
// old_forward(p) is gone; a comment does not count
inline double forward(double x) noexcept { return x; }
}  // namespace nn
}  // namespace aofc
'''

GOOD_CMAKE = '''\
add_test(NAME blocks COMMAND blocks)
set_tests_properties(blocks PROPERTIES LABELS slow)
set_property(TEST blocks APPEND PROPERTY LABELS REQ:EQ-2)
'''

GOOD_TOML = '''\
[EQ-1]
title = "one"
source = "paper eq. 1"
code = ["src/mod.py::sigma", "src/mod.py::Block.step"]

[EQ-2]
title = "two"
source = "docs/page.md#the-heading"
code = ["src/nn.hpp::nn::forward"]

[GUARD-A]
title = "a guard"
source = "paper eq. 3"
code = ["src/nn.hpp::aofc::nn::forward"]

[GUARD-W-PROJECTED]
title = "the one status bit"
source = "paper eq. 4"
code = ["src/mod.py::sigma"]
'''


def _example(tmp: Path, toml: str = GOOD_TOML, py: str = GOOD_PY, cmake: str = GOOD_CMAKE) -> tr.Trace:
    (tmp / "src").mkdir(exist_ok=True)
    (tmp / "tests").mkdir(exist_ok=True)
    (tmp / "docs").mkdir(exist_ok=True)
    (tmp / "src" / "mod.py").write_text(GOOD_PY)
    (tmp / "src" / "nn.hpp").write_text(GOOD_HPP)
    (tmp / "docs" / "page.md").write_text("# Page\n\n## The heading\n")
    (tmp / "tests" / "test_mod.py").write_text(py)
    (tmp / "CMakeLists.txt").write_text(cmake)
    (tmp / "status.hpp").write_text('#define AOFC_STATUS(X) \\\n    X(kWProjected, W_PROJECTED, 1u << 8, "w")\n')
    (tmp / "requirements.toml").write_text(toml)
    return tr.check(tmp / "requirements.toml", tmp / "tests", tmp / "CMakeLists.txt", tmp / "status.hpp", tmp)


def test_the_good_example_passes(tmp_path):
    trace = _example(tmp_path)
    assert trace.problems == []
    assert trace.tests == {"EQ-1": ["test_mod.py"], "EQ-2": ["ctest blocks"], "GUARD-A": ["test_mod.py::test_sigma"],
                           "GUARD-W-PROJECTED": ["test_mod.py (parameter, line 15)"]}


@pytest.mark.parametrize("change,problem", [
    # (a) a requirement no test names
    (lambda t, p, c: (t + '[EQ-9]\ntitle = "untested"\nsource = "paper eq. 9"\ncode = ["src/mod.py::sigma"]\n', p, c),
     "EQ-9: no test names it"),
    # (b) a test or a label naming an unknown requirement
    (lambda t, p, c: (t, p.replace('req("GUARD-A")', 'req("GUARD-A", "EQ-404")'), c),
     "unknown requirement 'EQ-404' named by test_mod.py::test_sigma"),
    (lambda t, p, c: (t, p, c + "set_property(TEST blocks APPEND PROPERTY LABELS REQ:EQ-405)\n"),
     "unknown requirement 'EQ-405' named by ctest blocks"),
    (lambda t, p, c: (t, p, c + "set_property(TEST gone APPEND PROPERTY LABELS REQ:EQ-2)\n"),
     "on ctest 'gone', which no add_test adds"),
    (lambda t, p, c: (t, p.replace('req("GUARD-A")', "req(GUARD)"), c),
     "pytest.mark.req takes requirement ids as string literals"),
    # (c) a named function that no longer exists: Python, a method, C++, a qualifier, one in a comment only
    (lambda t, p, c: (t.replace("src/mod.py::sigma\"", "src/mod.py::tanh\"", 1), p, c),
     "EQ-1: src/mod.py defines no 'tanh'"),
    (lambda t, p, c: (t.replace("Block.step", "Block.reset"), p, c), "EQ-1: src/mod.py defines no 'Block.reset'"),
    (lambda t, p, c: (t.replace("nn::forward\"]\n\n[GUARD-A]", "nn::backward\"]\n\n[GUARD-A]"), p, c),
     "EQ-2: src/nn.hpp defines no 'nn::backward'"),
    (lambda t, p, c: (t.replace("aofc::nn::forward", "ctl::nn::forward"), p, c),
     "GUARD-A: src/nn.hpp defines no 'ctl::nn::forward'"),
    (lambda t, p, c: (t.replace("aofc::nn::forward", "old_forward"), p, c),
     "GUARD-A: src/nn.hpp defines no 'old_forward'"),
    (lambda t, p, c: (t.replace("src/nn.hpp::nn::forward", "src/gone.hpp::forward"), p, c),
     "EQ-2: src/gone.hpp: no such file"),
    (lambda t, p, c: (t.replace('"src/nn.hpp::nn::forward"', '"forward"'), p, c),
     "EQ-2: code entry 'forward' is not 'file::function'"),
    # a source page or heading that does not exist
    (lambda t, p, c: (t.replace("#the-heading", "#no-heading"), p, c), "EQ-2: source 'docs/page.md#no-heading'"),
    (lambda t, p, c: (t.replace("docs/page.md", "docs/gone.md"), p, c), "no such page"),
    # a status bit without its requirement, a malformed entry
    (lambda t, p, c: (t.replace("[GUARD-W-PROJECTED]", "[GUARD-W-PROJ]"), p, c),
     "status bit W_PROJECTED: no requirement GUARD-W-PROJECTED"),
    (lambda t, p, c: (t.replace('title = "two"\n', ""), p, c), "EQ-2: title missing"),
    (lambda t, p, c: (t.replace('title = "two"\n', 'title = "two"\ntests = ["x"]\n'), p, c),
     "EQ-2: unknown fields ['tests']"),
    (lambda t, p, c: (t.replace("[EQ-2]", "[eq_2]"), p, c.replace("REQ:EQ-2", "REQ:eq_2")), "eq_2: an id is"),
])
def test_the_checker_reports_each_kind_of_problem(tmp_path, change, problem):
    toml, py, cmake = change(GOOD_TOML, GOOD_PY, GOOD_CMAKE)
    trace = _example(tmp_path, toml, py, cmake)
    assert any(problem in p for p in trace.problems), trace.problems


def test_a_table_out_of_date_is_seen(tmp_path):
    trace = _example(tmp_path)
    page = tr.render(trace)
    row = "| EQ-2 | two | [page.md#the-heading](page.md#the-heading) | `src/nn.hpp::nn::forward` | `ctest blocks` |"
    assert row in page
    assert "python tests/python/traceability.py --write" in page
    # A test that names one more requirement changes the table.
    more = _example(tmp_path, py=GOOD_PY.replace('req("GUARD-A")', 'req("GUARD-A", "EQ-2")'))
    assert tr.render(more) != page
    assert page.count("\n| ") == 1 + len(trace.requirements)                 # the header and a row each
