"""``python -m aofc_rt.demo``: forwards to ``python -m aofc_rt.r50.demo`` (the R-50 study's demo; ``make demo``)."""
from .r50.demo import main

__all__ = ["main"]

if __name__ == "__main__":
    raise SystemExit(main())
