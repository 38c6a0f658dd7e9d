"""aofc_rt.studies.jsbsim_fleet: which shipped JSBSim aircraft the adapter reads, trims and flies."""
import math

import pytest

pytest.importorskip("jsbsim")
from aofc_rt.studies import jsbsim_fleet as fleet  # noqa: E402  (after the skip: it needs the extra)


def test_the_criteria_and_the_command_are_the_stated_ones():
    assert fleet.CRITERIA == {"y_max_rad": math.pi / 2, "rms_away_max_rad": 0.25 * fleet.STEP,
                              "at_position_limit_max": 0.5}
    assert [fleet.command(t) for t in (0.5, 1.0, 3.9, 4.0, 6.4, 6.5)] == [0.0, fleet.STEP, fleet.STEP, -fleet.STEP,
                                                                          -fleet.STEP, 0.0]
    names = fleet.aircraft_names()
    assert {"c172p", "c310", "pc7", "737", "global5000"} <= set(names) and "aircraft_template.xml" not in names


def test_the_table_counts_and_escapes():
    recs = [{"aircraft": "a", "reads": True, "source": "AIRFRAMES", "condition": "100 kt, 5000 ft", "trims": True,
             "flies": True, "rms_away_deg": 0.2, "reason": ""},
            {"aircraft": "b", "reads": True, "source": "x.xml", "condition": "", "trims": False, "flies": False,
             "reason": "100 kt/5000 ft: udot doesn't appear to be trimmable"},
            {"aircraft": "c", "reads": False, "reason": "c: no flight-control component | writes"},
            {"aircraft": "d", "reads": None, "reason": "timed out after 200 s"}]
    text = fleet.table(recs)
    assert "| a | AIRFRAMES | 100 kt, 5000 ft | yes | yes | 0.200 |  |" in text
    assert "| b | x.xml |  | no | — |  | 100 kt/5000 ft: udot" in text
    assert "component \\| writes" in text
    assert text.rstrip().endswith("4 aircraft: 2 read, 1 trim, 1 fly.")


@pytest.mark.slow
def test_one_aircraft_reads_trims_and_flies_and_one_is_refused():
    rec = fleet.one("c172p")
    assert (rec["reads"], rec["source"], rec["condition"], rec["trims"], rec["flies"]) == \
        (True, "AIRFRAMES", "100 kt, 5000 ft", True, True), rec
    assert rec["rms_away_deg"] * math.pi / 180 < fleet.CRITERIA["rms_away_max_rad"] and not rec["diverged"]
    rec = fleet.one("T38")
    assert not rec["reads"] and "no flight-control component writes fcs/elevator-pos-rad" in rec["reason"]


@pytest.mark.slow
def test_the_command_line_runs_each_aircraft_in_its_own_process(tmp_path):
    out = tmp_path / "fleet.md"
    assert fleet.main(["--only", "c172p,T38", "--out", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    assert "| c172p | AIRFRAMES | 100 kt, 5000 ft | yes | yes |" in text and "| T38 |  |  | — | — |" in text
    assert text.rstrip().endswith("2 aircraft: 1 read, 1 trim, 1 fly.")
