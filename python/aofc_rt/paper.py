"""``python -m aofc_rt.paper [OUT] [--coarse]``: the R-50 paper study's figures and report
(:mod:`aofc_rt.studies.r50.paper`)."""
from .studies.r50.paper import main

__all__ = ["main"]

if __name__ == "__main__":
    raise SystemExit(main())
