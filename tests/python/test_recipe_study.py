"""The recipe's default law does no harm (docs/design-recipe.md, "The default law"): the study's
criteria (aofc_rt.studies.recipe.CRITERIA, fixed before any run) on the aircraft that need no JSBSim,
one seed at the documented noise. The whole set, every noise scale and both seeds: python -m
aofc_rt.studies.recipe."""
import pytest

from aofc_rt.studies import recipe


@pytest.mark.slow
@pytest.mark.parametrize("name", ["textbook", "r50"])
def test_the_default_law_does_no_harm(name):
    rows = recipe.compare(name, scales=(1.0,), seeds=(1,), duration=20.0)
    s = recipe.summary(rows)[name]
    assert rows[0]["law"] == "observer"
    assert s["nominal"] <= recipe.CRITERIA["nominal"], s
    assert s["degraded"] >= recipe.CRITERIA["degraded"], s
    assert s["hold_rate"] <= recipe.CRITERIA["hold_rate"], s


def test_nothing_in_the_library_imports_a_study():
    import pathlib
    import re

    root = pathlib.Path(recipe.__file__).resolve().parents[1]
    above = {"studies", "campaign", "paper.py", "demo.py"}    # the studies, and what sits on them
    for path in root.rglob("*.py"):
        if above & set(path.relative_to(root).parts):
            continue
        text = path.read_text()
        assert not re.search(r"^\s*(from\s+(\.+|aofc_rt\.)studies|import\s+aofc_rt\.studies)", text, re.M), path
