"""Checkpoint text files: what ``Controller.state()`` holds, in the format that a C++ flight
program reads and writes with ``cpp/tools/checkpoint_file.hpp`` (``aofc::tools::read_checkpoint``).

Line 1: ``aofc-checkpoint 1 r n_c n_ybar n1 n2 nn_spacing act_delay [filter_order]`` (the last
word only for a design with the Δ_h estimate's filter, n_f > 0); then one line per state entry
in the core's order (``spec.STATE``): ``name rows cols values…``, row-major, each value in shortest
round-trip form, so every bit survives.
"""
from __future__ import annotations

import numpy as np

from . import spec
from .design import Design

__all__ = ["save_text", "load_text"]


def save_text(state: dict, design: Design, path) -> None:
    """Write ``state`` (a ``state()`` dict of a controller of ``design``) to ``path``."""
    sz = design.sizes
    words: tuple[int, ...] = (*design.dims, design.nn_spacing, design.act_delay)
    words += (design.filter_order,) if design.filter_order else ()
    lines = ["aofc-checkpoint 1 " + " ".join(str(x) for x in words)]
    for e in spec.STATE:
        a = np.asarray(state[e.name], dtype=np.float64)
        want = spec.shape(e.shape, sz)
        if a.shape != want:
            raise ValueError(f"{e.name}: has shape {a.shape}, expected {want}")
        rows, cols = (want + (1, 1))[:2]
        lines.append(f"{e.name} {rows} {cols} " + " ".join(repr(float(x)) for x in a.ravel()))
    with open(path, "w", encoding="ascii") as f:
        f.write("\n".join(lines) + "\n")


def load_text(path) -> tuple[dict, dict]:
    """Read a checkpoint file: ``(header, state)``, header with r, n_c, n_ybar, n1, n2, nn_spacing
    and act_delay, state a dict for ``set_state``."""
    with open(path, encoding="ascii") as f:
        lines = f.read().splitlines()
    head = lines[0].split()
    if len(head) not in (9, 10) or head[:2] != ["aofc-checkpoint", "1"]:
        raise ValueError(f"{path}: not an aofc-checkpoint file")
    keys = ("r", "n_c", "n_ybar", "n1", "n2", "nn_spacing", "act_delay", "filter_order")
    header = dict(zip(keys, (int(x) for x in head[2:])))
    header.setdefault("filter_order", 0)
    sz = spec.sizes(*(header[k] for k in keys))
    state = {}
    if len(lines) - 1 != len(spec.STATE):
        raise ValueError(f"{path}: {len(lines) - 1} entries, expected {len(spec.STATE)}")
    for line, e in zip(lines[1:], spec.STATE):
        name, rows, cols, *values = line.split()
        want = spec.shape(e.shape, sz)
        if name != e.name or int(rows) * int(cols) != int(np.prod(want)) or len(values) != int(np.prod(want)):
            raise ValueError(f"{path}: bad entry {name}, expected {e.name} of shape {want}")
        state[name] = np.array([float(v) for v in values], dtype=np.float64).reshape(want)
    return header, state
