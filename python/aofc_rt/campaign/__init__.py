"""Monte Carlo campaigns of the R-50 closed loop: dispersion specs, Dask, Parquet, reports.

A spec (TOML, :mod:`.spec`) gives the designs flown and a distribution for each dispersed
parameter; case ``i`` has its own seed, so it gives the same bits on any machine. The cases fly
in the compiled closed loop (:mod:`.engine`, through :mod:`aofc_rt.studies.r50.loop`: controller
and plant in C++, the same bits as ``aofc_rt.sim.run`` on ``r50.Plant``), in tasks on Dask ``distributed``
(:mod:`.cluster`), one Parquet row per case, resumable (:mod:`.results`); :mod:`.report`
summarises them. From the shell::

    python -m aofc_rt.campaign run examples/campaigns/r50.toml --cases 10000 --out out/r50
    python -m aofc_rt.campaign report out/r50
    python -m aofc_rt.campaign rerun out/r50 --case 17

Needs the extra ``aofc_rt[campaign]`` (dask[distributed], pyarrow, tqdm, bokeh for the dashboard).
The campaign sits on top of the R-50 study (``aofc_rt.studies.r50``); only :mod:`.spec` and
:mod:`.engine` load here.
"""
from .engine import run_cases
from .spec import PARAMETERS, Spec, SpecError, load, loads

__all__ = ["Spec", "SpecError", "load", "loads", "PARAMETERS", "run_cases", "main"]


def main(argv=None) -> int:
    """``python -m aofc_rt.campaign``: see :mod:`aofc_rt.campaign.__main__`."""
    from .__main__ import main as _main
    return _main(argv)
