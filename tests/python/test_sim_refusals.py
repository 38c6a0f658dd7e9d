"""The harness's refusals at their boundaries and its default run (mutmut survivors, tests/mutants/mutmut)."""
import numpy as np
import pytest
from test_sim_plant import DoubleIntegrator, command, di_design

from aofc_rt import r50, sim
from aofc_rt.studies.r50 import cases


@pytest.mark.parametrize("names, ok", [
    (("position", "velocity"), True),
    (("position", "position"), False),           # not distinct
    (("position",), False),                      # one name short of 1 + n_ybar
    (("position", "velocity", "extra"), False),  # one too many
    (("position", 2), False),                    # not a string
    (("position", "delta"), False),              # one of the harness's own keys
])
def test_output_names_each_condition_alone(names, ok):
    d = di_design()
    plant = DoubleIntegrator(d.dt)
    plant.output_names = names
    if ok:
        out = sim.run(d, duration=0.05, command=command, plant=plant)
        assert out["position"] is out["y"]
    else:
        with pytest.raises(ValueError, match="^plant.output_names"):
            sim.run(d, duration=0.05, command=command, plant=plant)


def test_duration_at_its_bound():
    d = di_design()
    for duration in (0.0, -d.dt):
        with pytest.raises(ValueError, match="^duration: must be positive"):
            sim.run(d, duration=duration, command=command, plant=DoubleIntegrator(d.dt))
    out = sim.run(d, duration=d.dt, command=command, plant=DoubleIntegrator(d.dt))  # one sample
    assert len(out["t"]) == 1 and out["t"][0] == 0.0


def test_default_run_is_the_papers_scenario():
    # Without duration, command or plant: the R-50 on the paper's command for the scenario's 13 s.
    d = r50.paper_design()
    out = sim.run(d)
    assert len(out["t"]) == round(cases.DURATION / d.dt)
    np.testing.assert_array_equal(out["y_com"], [r50.paper_command()(t) for t in out["t"]])
