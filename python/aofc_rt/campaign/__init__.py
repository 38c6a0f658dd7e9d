"""Monte Carlo campaigns of any scenario: dispersion specs, Dask, Parquet, reports.

A spec (TOML, :mod:`.spec`) names its scenario (:mod:`.scenario`: ``r50``, ``linear`` for your
own state-space model, ``jsbsim`` for any aircraft the adapter reads, or ``module:object`` for your
own), the designs flown and a distribution for each dispersed parameter; case ``i`` has its own
seed, so it gives the same bits on any machine. The cases fly in the scenario's compiled closed
loop where it has one (``r50``, ``linear``: controller and plant in C++, the same bits as
``aofc_rt.sim.run``), else through ``sim.run`` (:mod:`.engine`), in tasks on Dask ``distributed``
(:mod:`.cluster`), one Parquet row per case, resumable (:mod:`.results`); :mod:`.report`
summarises them. From the shell::

    python -m aofc_rt.campaign run examples/campaigns/linear.toml --cases 10000 --out out/linear
    python -m aofc_rt.campaign report out/linear
    python -m aofc_rt.campaign rerun out/linear --case 17

Needs the extra ``aofc_rt[campaign]`` (dask[distributed], pyarrow, tqdm, bokeh for the dashboard).
The campaign sits on top of the studies (the ``r50`` scenario is the R-50 study's cases); only
:mod:`.spec`, :mod:`.scenario` and :mod:`.engine` load here.
"""
from .engine import run_cases
from .scenario import BUILT_IN, Flight, Parameter, Scenario
from .spec import PARAMETERS, Spec, SpecError, load, loads

__all__ = ["Spec", "SpecError", "load", "loads", "PARAMETERS", "run_cases", "main", "Scenario", "Flight",
           "Parameter", "BUILT_IN"]


def main(argv=None) -> int:
    """``python -m aofc_rt.campaign``: see :mod:`aofc_rt.campaign.__main__`."""
    from .__main__ import main as _main
    return _main(argv)
