"""aofc_rt: adaptive output-feedback flight control, C++ core with a NumPy reference.

``Controller`` is the C++ core; ``aofc_rt.reference.Controller`` the NumPy reference of the same
step; ``MultiController`` steps several channels (one design each) together. ``aofc_rt.design``
computes a design, ``aofc_rt.sim`` flies it on any plant (``sim.Plant``) and ``aofc_rt.metrics``
measures the run. ``aofc_rt.r50`` (the paper's R-50 plant and design) and ``aofc_rt.jsbsim``
(JSBSim aircraft) are plants for it. The studies (``aofc_rt.studies``: the paper's R-50 study, the
JSBSim comparison, the recipe's) sit on top and nothing in the library imports them;
``aofc_rt.campaign`` (Monte Carlo campaigns of any scenario) on top of those. The layers are an
import-linter contract in pyproject.toml.
"""
from importlib import metadata as _metadata

from ._core import Controller, instantiations
from .multi import MultiController
from .spec import Status

__all__ = ["Controller", "MultiController", "Status", "instantiations"]

# The version is written once, in pyproject.toml; the installed package's metadata carries it.
try:
    __version__ = _metadata.version("aofc_rt")
except _metadata.PackageNotFoundError:  # imported from a source tree that was never installed
    __version__ = "0+unknown"
