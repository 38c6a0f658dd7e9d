"""matplotlib is optional (the extra aofc_rt[plot]): without it the package imports and runs, and
each figure raises an ImportError that names the extra."""
import re
import subprocess
import sys

import pytest

from aofc_rt.studies.r50 import _plot, paper, robustness

HINT = re.escape("pip install aofc_rt[plot]")


@pytest.fixture
def no_matplotlib(monkeypatch):
    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib now raises ImportError


def test_pyplot_names_the_extra(no_matplotlib):
    with pytest.raises(ImportError, match=HINT):
        _plot.pyplot()


def test_figures_name_the_extra(no_matplotlib, tmp_path):
    with pytest.raises(ImportError, match=HINT):
        paper.figure_pitch({}, tmp_path / "f.png", "title")
    with pytest.raises(ImportError, match=HINT):
        paper.figure_nn({}, tmp_path / "f.png", "title")
    with pytest.raises(ImportError, match=HINT):
        robustness.figure({}, tmp_path / "f.png", 10.0)


def test_paper_fails_before_running_anything(no_matplotlib, tmp_path):
    with pytest.raises(ImportError, match=HINT):
        paper.main([str(tmp_path / "out")])
    assert not (tmp_path / "out").exists()


def test_package_imports_without_matplotlib():
    code = ("import sys; sys.modules['matplotlib'] = None\n"
            "import aofc_rt, aofc_rt.design, aofc_rt.reference, aofc_rt.sim, aofc_rt.metrics, aofc_rt.checkpoint\n"
            "import aofc_rt.r50, aofc_rt.demo, aofc_rt.studies.r50.study, aofc_rt.studies.r50.paper\n"
            "import aofc_rt.studies.r50.robustness, aofc_rt.studies.jsbsim\n"
            "from aofc_rt import r50, sim\n"
            "out = sim.run(r50.paper_design(), duration=0.1)\n"
            "assert 'matplotlib.pyplot' not in sys.modules and len(out['t']) == 20\n")
    subprocess.run([sys.executable, "-c", code], check=True, cwd="/")
