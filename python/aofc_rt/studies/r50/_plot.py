"""The package's matplotlib helper (:mod:`aofc_rt._plot`) under the study's own name."""
from ..._plot import INSTALL_HINT, pyplot

__all__ = ["INSTALL_HINT", "pyplot"]
