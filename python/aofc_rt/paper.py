"""``python -m aofc_rt.paper [OUT] [--coarse]``: forwards to ``python -m aofc_rt.r50.paper`` (the R-50 study's
figures and report)."""
from .r50.paper import main

__all__ = ["main"]

if __name__ == "__main__":
    raise SystemExit(main())
