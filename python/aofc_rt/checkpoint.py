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
from .design_text import TextFileError, header_dims, header_word, read_end, read_line, read_lines, words, write_atomic

__all__ = ["save_text", "load_text", "TextFileError"]

_KEYS = ("r", "n_c", "n_ybar", "n1", "n2", "nn_spacing", "act_delay", "filter_order")


def save_text(state: dict, design: Design, path) -> None:
    """Write ``state`` (a ``state()`` dict of a controller of ``design``) to ``path``, atomically
    (:func:`aofc_rt.design_text.write_atomic`: the old file or the whole new one, never a part)."""
    sz = design.sizes
    words_: tuple[int, ...] = (*design.dims, design.nn_spacing, design.act_delay)
    words_ += (design.filter_order,) if design.filter_order else ()
    lines = ["aofc-checkpoint 1 " + " ".join(str(x) for x in words_)]
    for e in spec.STATE:
        a = np.asarray(state[e.name], dtype=np.float64)
        want = spec.shape(e.shape, sz)
        if a.shape != want:
            raise ValueError(f"{e.name}: has shape {a.shape}, expected {want}")
        rows, cols = (want + (1, 1))[:2]
        lines.append(f"{e.name} {rows} {cols} " + " ".join(repr(float(x)) for x in a.ravel()))
    write_atomic(path, "\n".join(lines) + "\n")


def load_text(path, design: Design | None = None) -> tuple[dict, dict]:
    """Read a checkpoint file: ``(header, state)``, header with r, n_c, n_ybar, n1, n2, nn_spacing,
    act_delay and filter_order, state a dict for ``set_state``. A bad file raises
    :class:`TextFileError` (a ``ValueError`` naming the file, the line and the field), as
    ``aofc::tools::read_checkpoint`` refuses it; a missing one ``FileNotFoundError``. Given
    ``design``, a header of other dimensions, NN spacing, delay or filter order is refused too, as
    the C++ reader refuses other dimensions than its instantiation's and ``set_state`` the rest."""
    lines = read_lines(path, "checkpoint")
    if not lines:
        raise TextFileError(path, 1, "header", "missing: the file is empty")
    head = words(lines[0])
    if len(head) < 2 or head[0] != "aofc-checkpoint":
        raise TextFileError(path, 1, "header",
                            "not an aofc-checkpoint file (line 1 must start with 'aofc-checkpoint 1')")
    if head[1] != "1":
        raise TextFileError(path, 1, "header", f"version '{head[1]}', this reader knows version 1")
    if len(head) not in (9, 10):
        raise TextFileError(path, 1, "header", "expected 'aofc-checkpoint 1 r n_c n_ybar n1 n2 nn_spacing act_delay "
                                               f"[filter_order]', got {len(head) - 2} values after the version")
    header = {k: header_word(path, k, tok) for k, tok in zip(_KEYS, head[2:])}
    header.setdefault("filter_order", 0)
    header_dims(path, [header[k] for k in _KEYS[:5]])
    if design is not None and tuple(header[k] for k in _KEYS[:5]) != tuple(design.dims):
        raise TextFileError(path, 1, "header", "dimensions differ from the design's")
    # Capacities before anything is sized by them, as the C++ reader and Params::validate bound them.
    if header["nn_spacing"] < 1:
        raise TextFileError(path, 1, "nn_spacing", "must be >= 1")
    sz = spec.sizes(*(header[k] for k in _KEYS))
    if header["nn_spacing"] > spec.HCAP or sz["len_v_hist"] > spec.HCAP or sz["len_y_hist"] > spec.HCAP:
        raise TextFileError(path, 1, "nn_spacing", "NN history exceeds the compiled capacity HCAP")
    if header["act_delay"] > spec.DCAP:
        raise TextFileError(path, 1, "act_delay", "exceeds the compiled capacity DCAP")
    if header["filter_order"] > spec.FCAP:
        raise TextFileError(path, 1, "filter_order", "exceeds the compiled capacity FCAP")
    names = [e.name for e in spec.STATE]
    state = {}
    for i, e in enumerate(spec.STATE):
        want = spec.shape(e.shape, sz)
        state[e.name] = read_line(path, lines, i + 2, names, i, want).reshape(want)
    read_end(path, lines, len(names) + 2)
    if design is not None:
        for key, what in (("nn_spacing", "NN spacing"), ("act_delay", "actuator delay"),
                          ("filter_order", "filter order")):
            if header[key] != getattr(design, key):
                raise TextFileError(path, 1, key, f"checkpoint taken under another {what}")
    return header, state
