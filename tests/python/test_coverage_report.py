"""tests/coverage/report.py and callgraph.py on small synthetic inputs (no build, no clang): the
coverage figures docs/coverage.md states are held by ``report.py --check``, which must fail when a
figure drops below the stated one or a stated row is not measured, and pass when equal."""
from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "coverage"))
import callgraph  # noqa: E402
import report  # noqa: E402

ROOT = Path("/repo")
HEADER = "/repo/cpp/include/aofc/a.hpp"
OTHER = "/repo/cpp/include/aofc/b.hpp"


def _export(taken: int = 5, not_taken: int = 0, flags=(True, False)) -> dict:
    """One header, two functions: f on the step's path (lines 1-3, one branch, one decision of two
    conditions) and g on the set-up path (lines 5-6, never run)."""
    f = {"name": "_Z1fv", "filenames": [HEADER],
         "regions": [[1, 1, 3, 20, 5, 0, 0, 0], [2, 5, 2, 10, 5, 0, 0, 0], [2, 14, 2, 18, 3, 0, 0, 0],
                     [3, 1, 3, 10, 0, 0, 0, 0]],
         "branches": [[2, 5, 2, 10, taken, not_taken, 0, 0, 6], [2, 14, 2, 18, 2, 1, 0, 0, 6]],
         "mcdc_records": [[2, 5, 2, 18, 0, 5, list(flags)]]}
    g = {"name": "_Z1gv", "filenames": [HEADER], "regions": [[5, 1, 6, 3, 0, 0, 0, 0]], "branches": [],
         "mcdc_records": []}
    segments = [[1, 1, 5, True, True, False], [3, 1, 0, True, True, False], [3, 20, 0, False, False, False],
                [5, 1, 0, True, True, False], [6, 3, 0, False, False, False]]
    return {"data": [{"files": [{"filename": HEADER, "segments": segments}], "functions": [f, g]}]}


PATHS = {"step": ["aofc::f"], "setup": ["aofc::g"]}
NAMES = {"_Z1fv": "aofc::f()", "_Z1gv": "aofc::g()"}


def _measure(**kw) -> report.Measured:
    return report.measure(_export(**kw), PATHS, NAMES, ROOT)


def _page(m: report.Measured) -> str:
    return f"# Coverage\n\ntext\n\n{report.BEGIN}\n{report.END}\n\nmore text\n".replace(
        f"{report.BEGIN}\n{report.END}", f"{report.BEGIN}\n{report.table(m)}{report.END}")


def test_figures_of_a_small_export():
    m = _measure()
    a = m.figures["a.hpp"]
    assert a.lines == [3, 5]  # 1, 2 and 3 (llvm-cov: the region of line 1 wraps into it) run; 5, 6 not
    assert a.branches == [3, 4]  # 2:5 never false
    assert a.mcdc == [1, 2]
    step = m.figures[report.AGGREGATES["step"]]
    assert step.lines == [3, 3] and step.branches == [3, 4] and step.mcdc == [1, 2]
    setup = m.figures[report.AGGREGATES["setup"]]
    assert setup.lines == [0, 2] and setup.branches == [0, 0]
    assert "a.hpp:2:5: branch never false" in m.uncovered["step"]
    assert any("MC/DC condition at 2:14" in u for u in m.uncovered["step"])


def test_equal_figures_pass_and_the_table_round_trips():
    m = _measure()
    want = report.stated(_page(m))
    assert set(want) == set(m.figures)
    assert report.check(m, want) == []


def test_a_drop_below_the_stated_figure_fails_naming_row_and_figures():
    want = report.stated(_page(_measure(not_taken=1, flags=(True, True))))
    problems = report.check(_measure(), want, "coverage.md")
    assert any(p.startswith("coverage.md: step's path: branches 3/4 (75.0 %) below the stated 4/4 (100.0 %)")
               for p in problems), problems
    assert any("a.hpp: mcdc 1/2" in p for p in problems), problems


def test_more_code_at_the_same_share_passes_and_a_smaller_share_fails():
    m = _measure()
    m.figures["a.hpp"].lines = [6, 10]  # stated 3/5: the same share
    assert report.check(m, {"a.hpp": report.Figures([3, 5], [0, 0], [0, 0])}) == []
    m.figures["a.hpp"].lines = [5, 10]
    assert report.check(m, {"a.hpp": report.Figures([3, 5], [0, 0], [0, 0])})


def test_a_stated_row_that_is_not_measured_fails():
    want = report.stated(_page(_measure()))
    want["b.hpp"] = report.Figures([1, 1], [0, 0], [0, 0])
    problems = report.check(_measure(), want)
    assert problems == ["docs: b.hpp: stated but not measured (no such file or aggregate in the export)"]


def test_a_page_without_a_table_fails():
    with pytest.raises(ValueError, match="no coverage table"):
        report.stated("# Coverage\n")


def test_a_folded_condition_is_not_counted():
    e = _export()
    f = e["data"][0]["functions"][0]
    f["branches"] = [b for b in f["branches"] if b[1] != 14]  # 2:14 a constant: no branch region
    m = report.measure(e, PATHS, NAMES, ROOT)
    assert m.figures["a.hpp"].mcdc == [1, 1]
    assert m.figures["a.hpp"].branches == [1, 2]


def test_instantiations_are_merged_by_location():
    e = _export()
    f2 = json.loads(json.dumps(e["data"][0]["functions"][0]))
    f2["name"] = "_Z1fIiEvv"
    f2["branches"][0][4:6] = [0, 4]  # the other instantiation takes the false side
    f2["mcdc_records"][0][-1] = [False, True]
    e["data"][0]["functions"].append(f2)
    m = report.measure(e, PATHS, {**NAMES, "_Z1fIiEvv": "void aofc::f<int>()"}, ROOT)
    assert m.figures["a.hpp"].branches == [4, 4]
    assert m.figures["a.hpp"].mcdc == [2, 2]


def test_the_command_line_check(tmp_path, capsys):
    (tmp_path / "cov.json").write_text(json.dumps(_export()))
    (tmp_path / "paths.json").write_text(json.dumps({"step": ["_Z1fv"], "setup": ["_Z1gv"]}))
    page = tmp_path / "coverage.md"
    page.write_text(f"x\n{report.BEGIN}\n{report.END}\n")
    args = [str(tmp_path / "cov.json"), "--paths", str(tmp_path / "paths.json"), "--root", "/repo",
            "--cxxfilt", "cat"]
    assert report.main([*args, "--update", str(page)]) == 0
    assert report.main([*args, "--check", str(page)]) == 0
    text = page.read_text()
    page.write_text(text.replace("| `a.hpp` | 3/5 (60.0 %)", "| `a.hpp` | 4/5 (80.0 %)"))
    assert report.main([*args, "--check", str(page)]) == 1
    assert "a.hpp: lines 3/5 (60.0 %) below the stated 4/5 (80.0 %)" in capsys.readouterr().err
    page.write_text(text.replace("`a.hpp`", "`gone.hpp`"))
    assert report.main([*args, "--check", str(page)]) == 1
    assert "gone.hpp: stated but not measured" in capsys.readouterr().err


def test_line_counts_follow_llvm_cov():
    # clang 19's segments for "template <int N> int f(...) {...}" on line 1 and main on line 2:
    # llvm-cov reports 2 lines, both covered.
    segs = [[1, 38, 2, True, True, False], [1, 44, 2, True, True, False], [1, 80, 0, True, False, True],
            [1, 113, 0, False, False, False], [2, 28, 1, True, True, False], [2, 69, 0, False, False, False]]
    assert report.line_counts(segs) == {1: 2, 2: 1}


@pytest.mark.parametrize("demangled, key", [
    ("double aofc::nn::f<aofc::Traits<1, 2>>(Eigen::Matrix<double, 3, 1, 0, 3, 1> const&) const", "aofc::nn::f"),
    ("aofc::Controller<aofc::Traits<3, 1>>::step(double, double, Eigen::Matrix<double, 1, 1> const&)",
     "aofc::Controller::step"),
    ("aofc::operator|(aofc::Status, aofc::Status)", "aofc::operator|"),
    ("bool aofc::linalg::operator<(aofc::A<int> const&, aofc::A<int> const&)", "aofc::linalg::operator<"),
    ("aofc::f(int)::'lambda'(double)::operator()(double) const", "aofc::f(int)::'lambda'(double)::operator()"),
])
def test_function_keys(demangled, key):
    assert callgraph.key(demangled) == key


def test_reachability_from_the_roots():
    ir = "\n".join([
        "define void @step() {", "  call void @a()", "  call void @b()", "}",
        "define linkonce_odr void @a() {", "  call void @c()", "}",
        "define void @init() {", "  call void @b()", "  call void @d()", "}",
        "define void @unused() {", "  call void @e()", "}",
    ])
    graph = callgraph.call_graph(ir)
    assert graph["step"] == {"a", "b"} and graph["a"] == {"c"}
    names = {"step": "aofc::Controller<T>::step(double)", "a": "aofc::a()", "b": "aofc::b()", "c": "aofc::c()",
             "init": "aofc::Controller<T>::init(aofc::Params<T> const&)", "d": "aofc::d()", "e": "aofc::e()",
             "unused": "aofc::unused()"}
    assert callgraph.paths(graph, names) == {
        "step": ["aofc::Controller::step", "aofc::a", "aofc::b", "aofc::c"],
        "setup": ["aofc::Controller::init", "aofc::d"]}


def test_a_summary_block_holds_the_aggregates_only_and_is_checked(tmp_path, capsys):
    """docs/safety.md's block: the two paths' rows, rewritten and checked like the full table."""
    (tmp_path / "cov.json").write_text(json.dumps(_export()))
    (tmp_path / "paths.json").write_text(json.dumps({"step": ["_Z1fv"], "setup": ["_Z1gv"]}))
    full, summary = tmp_path / "coverage.md", tmp_path / "safety.md"
    full.write_text(f"x\n{report.BEGIN}\n{report.END}\n")
    summary.write_text(f"y\n{report.SUMMARY_BEGIN}\n{report.SUMMARY_END}\nz\n")
    args = [str(tmp_path / "cov.json"), "--paths", str(tmp_path / "paths.json"), "--root", "/repo",
            "--cxxfilt", "cat"]
    assert report.main([*args, "--update", str(full), "--update", str(summary)]) == 0
    assert set(report.stated(summary.read_text())) == set(report.AGGREGATES.values())
    assert "a.hpp" in report.stated(full.read_text()) and summary.read_text().endswith("z\n")
    assert report.main([*args, "--check", str(full), "--check", str(summary)]) == 0
    step = report.AGGREGATES["step"]
    text = summary.read_text()
    summary.write_text(text.replace(f"| **{step}** | 3/3 (100.0 %) | 3/4", f"| **{step}** | 3/3 (100.0 %) | 4/4"))
    assert summary.read_text() != text
    assert report.main([*args, "--check", str(full), "--check", str(summary)]) == 1
    assert f"safety.md: {step}: branches 3/4 (75.0 %) below the stated 4/4 (100.0 %)" in capsys.readouterr().err
