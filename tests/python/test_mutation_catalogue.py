"""The mutation catalogue (tests/mutants) still applies to the sources: every entry's ``old`` occurs
exactly once where its edit goes, so ``make mutate`` runs the bugs it describes. A refactor of the
core that moves the code a mutant edits fails here, not an hour into a mutation run."""
from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

# Inside a mutation run (tests/mutants/run.py sets AOFC_MUTANT; its scratch copy has no .git) the
# sources carry the mutant, so its own entry no longer applies: nothing to check there.
pytestmark = pytest.mark.skipif(bool(os.environ.get("AOFC_MUTANT")) or not (ROOT / ".git").exists(),
                                reason="a mutation run's scratch copy: the sources are mutated")


def _runner():
    spec = importlib.util.spec_from_file_location("aofc_mutants_run", ROOT / "tests" / "mutants" / "run.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_every_entry_applies():
    run = _runner()
    mutants = run.load_catalogue()
    assert len(mutants) >= 90
    assert run.check(mutants) == []


def test_check_reports_an_entry_whose_code_moved():
    """The check itself: an entry whose old text is gone, or occurs twice, is reported by name."""
    run = _runner()
    gone = {"name": "gone", "kind": "cpp-only", "models": "x",
            "edit": [{"file": "cpp/include/aofc/nn.hpp", "old": "no such line in the core", "new": "y"}]}
    twice = {"name": "twice", "kind": "cpp-only", "models": "x",
             "edit": [{"file": "cpp/include/aofc/nn.hpp", "old": "#pragma once", "new": "#pragma once\n#pragma once"},
                      {"file": "cpp/include/aofc/nn.hpp", "old": "#pragma once", "new": "y"}]}
    problems = run.check([gone, twice])
    assert len(problems) == 2
    assert problems[0].startswith("gone: edit 0: old occurs 0 times in cpp/include/aofc/nn.hpp")
    assert problems[1].startswith("twice: edit 1: old occurs 2 times in cpp/include/aofc/nn.hpp")
