import numpy as np


def bits(x) -> np.ndarray:
    """Raw IEEE-754 bits of a float64 array or scalar: equality here is bit-for-bit."""
    return np.ascontiguousarray(np.asarray(x, dtype=np.float64)).view(np.uint64)
