"""Reading the design text file that :meth:`aofc_rt.design.Design.save_text` writes.

Line 1: ``aofc-design 1 r n_c n_ybar n1 n2 dt``; then one line ``name rows cols values…`` per
parameter in the core's order (``aofc_rt.spec.PARAMS``), row-major. Every problem is reported as
``ValueError("FILE:LINE: FIELD: what is wrong")`` (a missing file as ``FileNotFoundError``), and the
parameters are checked as ``Controller(design)`` checks them (``aofc_rt.reference.validate``).
"""
from __future__ import annotations

import math
import os

import numpy as np

from . import spec

__all__ = ["load", "DesignFileError"]

_HEADER = ("r", "n_c", "n_ybar", "n1", "n2")


class DesignFileError(ValueError):
    """A design file that cannot be read: ``path``, ``line`` (1-based) and ``field`` say where."""

    def __init__(self, path, line: int, field: str, problem: str):
        super().__init__(f"{path}:{line}: {field}: {problem}")
        self.path, self.line, self.field, self.problem = str(path), line, field, problem


def load(path):
    """Read a design file into an :class:`aofc_rt.design.Design` (``info`` is empty).

    Examples
    --------
    >>> import tempfile, os
    >>> from aofc_rt import r50
    >>> from aofc_rt.design import Design
    >>> d = r50.paper_design()
    >>> f = os.path.join(tempfile.mkdtemp(), "r50.design")
    >>> d.save_text(f)
    >>> Design.load_text(f).dims == d.dims
    True
    """
    from .design import Design  # design.py imports this module lazily, from Design.load_text
    from .reference import validate

    try:
        with open(path, encoding="ascii") as f:
            text = f.read()
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no such design file") from None
    except UnicodeDecodeError as exc:
        raise DesignFileError(path, text_line(exc), "file", "not an ASCII text file") from None
    except OSError as exc:
        raise DesignFileError(path, 0, "file", f"cannot be read ({os.strerror(exc.errno or 0)})") from None
    lines = text.split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    head = lines[0].split() if lines else []
    if len(head) < 2 or head[0] != "aofc-design":
        raise DesignFileError(path, 1, "header", "not an aofc-design file (line 1 must start with 'aofc-design 1')")
    if head[1] != "1":
        raise DesignFileError(path, 1, "header", f"version {head[1]!r}, this reader knows version 1")
    if len(head) == 2 + len(_HEADER):
        raise DesignFileError(path, 1, "dt", "missing: the header has no sample period (a file from an older "
                                             "Design.save_text; save the design again)")
    if len(head) != 3 + len(_HEADER):
        raise DesignFileError(path, 1, "header", f"expected 'aofc-design 1 {' '.join(_HEADER)} dt', "
                                                 f"got {len(head) - 2} values after the version")
    dims = []
    for name, tok in zip(_HEADER, head[2:]):
        try:
            dims.append(int(tok))
        except ValueError:
            raise DesignFileError(path, 1, name, f"must be an integer, got {tok!r}") from None
    try:
        dt = float(head[-1])
    except ValueError:
        raise DesignFileError(path, 1, "dt", f"must be a number, got {head[-1]!r}") from None
    if not (math.isfinite(dt) and dt > 0):
        raise DesignFileError(path, 1, "dt", f"must be positive and finite, got {head[-1]}")
    r, n_c, n_ybar, n1, n2 = dims
    for name, ok, condition in (("r", r >= 1, ">= 1"), ("n_c", n_c >= 0, ">= 0"),
                                ("n_ybar", 0 <= n_ybar < r, "in [0, r)"), ("n1", n1 >= r + 1, ">= r + 1"),
                                ("n2", n2 >= 1, ">= 1")):
        if not ok:
            raise DesignFileError(path, 1, name, f"must be {condition}, got {dims[_HEADER.index(name)]}")
    sz = spec.sizes(r, n_c, n_ybar, n1, n2)

    params: dict[str, np.ndarray] = {}
    line_of: dict[str, int] = {}
    for i, p in enumerate(spec.PARAMS):
        lineno = i + 2
        if lineno > len(lines):
            raise DesignFileError(path, lineno, p.name, "missing: the file ends early (truncated?)")
        toks = lines[lineno - 1].split()
        if not toks or toks[0] != p.name:
            got = toks[0] if toks else "an empty line"
            raise DesignFileError(path, lineno, p.name, f"expected this field, got {got!r}")
        shape = spec.shape(p.shape, sz)
        rows, cols = (shape + (1, 1))[:2]
        if len(toks) < 3 or toks[1:3] != [str(rows), str(cols)]:
            raise DesignFileError(path, lineno, p.name, f"expected size {rows} {cols}, got {' '.join(toks[1:3])!r}")
        values = toks[3:]
        if len(values) != rows * cols:
            raise DesignFileError(path, lineno, p.name, f"expected {rows * cols} values, got {len(values)}")
        try:
            a = np.array([float(v) for v in values], dtype=np.float64)
        except ValueError as exc:
            raise DesignFileError(path, lineno, p.name, f"not a number ({exc})") from None
        bad = _kind_problem(p.kind, a)
        if bad:
            raise DesignFileError(path, lineno, p.name, bad)
        params[p.name] = a.reshape(shape)
        line_of[p.name] = lineno
        if p.name == "filter_order":  # it sizes the filter's fields on the lines after it
            if not a[0] >= 0:
                raise DesignFileError(path, lineno, p.name, "must be >= 0")
            sz = spec.sizes(r, n_c, n_ybar, n1, n2, filter_order=int(a[0]))
    if len(lines) > len(spec.PARAMS) + 1:
        extra = lines[len(spec.PARAMS) + 1].split()
        raise DesignFileError(path, len(spec.PARAMS) + 2, extra[0] if extra else "line",
                              "unexpected: every field has been read")

    def located(exc: ValueError) -> DesignFileError:
        field, _, problem = str(exc).partition(": ")
        return DesignFileError(path, line_of.get(field, 1), field, problem or str(exc))

    try:
        design = Design(dt=dt, r=r, n_c=n_c, n_ybar=n_ybar, n1=n1, n2=n2,
                        nn_spacing=int(params["nn_spacing"]), act_delay=int(params["act_delay"]), params=params)
        validate(design)
    except ValueError as exc:
        raise located(exc) from None
    return design


def _kind_problem(kind: str, a: np.ndarray) -> str:
    if kind == "real" and not np.all(np.isfinite(a)):
        return "must be finite"
    if kind == "bound" and not np.all(a > 0):
        return "must be positive (inf for no bound)"
    if kind == "count" and not all(math.isfinite(x) and x == int(x) and abs(x) <= 1e9 for x in a):
        return "must be a whole number"
    if kind == "flag" and not all(x in (0.0, 1.0) for x in a):
        return "must be 0 or 1"
    return ""


def text_line(exc: UnicodeDecodeError) -> int:
    """The 1-based line of the first byte that is not ASCII."""
    return exc.object[: exc.start].count(b"\n") + 1
