"""aofc_rt: adaptive output-feedback flight control, C++ core with a NumPy reference.

``Controller`` is the C++ core; ``aofc_rt.reference.Controller`` the NumPy reference of the same
step; ``aofc_rt.design`` computes a design, ``aofc_rt.r50`` is the paper's R-50 example and
``aofc_rt.sim`` flies it.
"""
from ._core import Controller, Status, instantiations

__all__ = ["Controller", "Status", "instantiations"]
__version__ = "0.1.0"
