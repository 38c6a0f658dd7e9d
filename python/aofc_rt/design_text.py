"""The design text file that :meth:`aofc_rt.design.Design.save_text` writes, and what the design and
checkpoint text files (:mod:`aofc_rt.checkpoint`) share.

Line 1: ``aofc-design 1 r n_c n_ybar n1 n2 dt``; then one line ``name rows cols values…`` per
parameter in the core's order (``aofc_rt.spec.PARAMS``), row-major, each exactly once. Every problem
is reported as :class:`TextFileError` (a ``ValueError``: ``"FILE:LINE: FIELD: what is wrong"``; a
missing file as ``FileNotFoundError``). :func:`read` reads the words; :meth:`aofc_rt.design.Design.load_text`
builds the design and checks its parameters as ``Controller(design)`` checks them
(``aofc_rt.validation.validate``), each refusal placed by :func:`located`. The C++ readers
(``cpp/tools``) accept and refuse the same files with the same messages: words split where C's
``isspace`` splits, whole numbers as signed decimal digits, numbers as decimal or
``inf``/``infinity``/``nan`` (no hex, no ``1_0``). This module needs only :mod:`aofc_rt.spec`.
"""
from __future__ import annotations

import contextlib
import math
import os
import re
import secrets

import numpy as np

from . import spec

__all__ = ["read", "located", "TextFileError", "write_atomic"]

_HEADER = ("r", "n_c", "n_ybar", "n1", "n2")
# The largest header word: the sizes that follow from the header are C ints (n1 * nn_spacing).
MAX_HEADER_WORD = 32767
# A count beyond it is refused as the C++ reader refuses it, before any conversion to an integer.
MAX_COUNT = 1e9

_SPACE = re.compile(r"[ \t\n\v\f\r]+")  # C's isspace; str.split would also split at \x1c-\x1f
_WHOLE = re.compile(r"[+-]?[0-9]+")
_REAL = re.compile(r"[+-]?(?:(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|inf|infinity|nan)", re.IGNORECASE)


class TextFileError(ValueError):
    """A design or checkpoint file that cannot be read: ``path``, ``line`` (1-based) and ``field``
    say where, ``problem`` what."""

    def __init__(self, path, line: int, field: str, problem: str):
        super().__init__(f"{path}:{line}: {field}: {problem}")
        self.path, self.line, self.field, self.problem = str(path), line, field, problem



def read(path) -> tuple[float, tuple[int, int, int, int, int], dict[str, np.ndarray]]:
    """``(dt, (r, n_c, n_ybar, n1, n2), params)`` of a design file, each parameter an array of its
    shape; a file that is not one raises :class:`TextFileError` (the file's parameters are checked
    together, as a design, by :meth:`aofc_rt.design.Design.load_text`)."""
    lines = read_lines(path, "design")
    head = words(lines[0]) if lines else []
    if len(head) < 2 or head[0] != "aofc-design":
        raise TextFileError(path, 1, "header", "not an aofc-design file (line 1 must start with 'aofc-design 1')")
    if head[1] != "1":
        raise TextFileError(path, 1, "header", f"version '{head[1]}', this reader knows version 1")
    if len(head) == 2 + len(_HEADER):
        raise TextFileError(path, 1, "dt", "missing: the header has no sample period (a file from an older "
                                           "Design.save_text; save the design again)")
    if len(head) != 3 + len(_HEADER):
        raise TextFileError(path, 1, "header", f"expected 'aofc-design 1 {' '.join(_HEADER)} dt', "
                                               f"got {len(head) - 2} values after the version")
    dims = [header_word(path, name, tok) for name, tok in zip(_HEADER, head[2:])]
    dt = parse_real(head[-1])
    if dt is None:
        raise TextFileError(path, 1, "dt", f"must be a number, got '{head[-1]}'")
    if not (math.isfinite(dt) and dt > 0):
        raise TextFileError(path, 1, "dt", f"must be positive and finite, got {head[-1]}")
    header_dims(path, dims)
    r, n_c, n_ybar, n1, n2 = dims
    sz = spec.sizes(r, n_c, n_ybar, n1, n2)

    names = spec.PARAM_NAMES
    params: dict[str, np.ndarray] = {}
    for i, p in enumerate(spec.PARAMS):
        shape = spec.shape(p.shape, sz)
        params[p.name] = read_line(path, lines, i + 2, names, i, shape, p.kind)
        if p.name == "filter_order":  # it sizes the filter's fields on the lines after it
            n_f = float(params[p.name][0])
            if n_f < 0:
                raise TextFileError(path, i + 2, p.name, "must be >= 0")
            if n_f > spec.FCAP:
                raise TextFileError(path, i + 2, p.name, "exceeds the compiled capacity FCAP")
            sz = spec.sizes(r, n_c, n_ybar, n1, n2, filter_order=int(n_f))
        params[p.name] = params[p.name].reshape(shape)
    read_end(path, lines, len(names) + 2)
    return dt, (r, n_c, n_ybar, n1, n2), params


def located(path, exc: ValueError) -> TextFileError:
    """A design's refusal of the parameters read from ``path`` (``"field: problem"``) as the
    :class:`TextFileError` of the field's line (line 1 for the header's fields)."""
    field, _, problem = str(exc).partition(": ")
    names = spec.PARAM_NAMES
    line = names.index(field) + 2 if field in names else 1
    return TextFileError(path, line, field, problem or str(exc))


# ---- what the design and checkpoint files share (the C++ side: cpp/tools/design_file.hpp)

def read_lines(path, what: str) -> list[str]:
    """The file's lines, as C++'s getline gives them (a final newline ends the last line)."""
    try:
        with open(path, encoding="ascii", newline="") as f:
            text = f.read()
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no such {what} file") from None
    except UnicodeDecodeError as exc:
        raise TextFileError(path, text_line(exc), "file", "not an ASCII text file") from None
    except OSError as exc:
        raise TextFileError(path, 0, "file", f"cannot be read ({os.strerror(exc.errno or 0)})") from None
    lines = text.split("\n")
    if lines[-1] == "":
        lines.pop()
    return lines


def words(line: str) -> list[str]:
    return [w for w in _SPACE.split(line) if w]


def parse_whole(tok: str) -> int | None:
    """Signed decimal digits as an int (None if not; beyond 64 bits as None too, as strtoll)."""
    if not _WHOLE.fullmatch(tok) or len(tok) > 20:
        return None
    v = int(tok)
    return v if -2**63 <= v < 2**63 else None


def parse_real(tok: str) -> float | None:
    """A decimal number or inf/infinity/nan (any case), as strtod reads it; None if not one."""
    return float(tok) if _REAL.fullmatch(tok) else None


def header_word(path, field: str, tok: str) -> int:
    v = parse_whole(tok)
    if v is None or not 0 <= v <= MAX_HEADER_WORD:
        raise TextFileError(path, 1, field, f"must be a whole number in [0, {MAX_HEADER_WORD}], got '{tok}'")
    return v


def header_dims(path, dims) -> None:
    """The relations the sizes need (n_v = n1 - r >= 1, ...), before anything is sized by them."""
    r, n_c, n_ybar, n1, n2 = dims[:5]
    for name, ok, condition in (("r", r >= 1, ">= 1"), ("n_c", n_c >= 0, ">= 0"),
                                ("n_ybar", 0 <= n_ybar < r, "in [0, r)"), ("n1", n1 >= r + 1, ">= r + 1"),
                                ("n2", n2 >= 1, ">= 1")):
        if not ok:
            raise TextFileError(path, 1, name, f"must be {condition}, got {dims[_HEADER.index(name)]}")


def read_line(path, lines: list[str], line: int, names, index: int, shape: tuple[int, ...],
              kind: str = "any") -> np.ndarray:
    """Line ``line`` (1-based), the entry ``names[index]``: the name in its place (a missing, repeated
    or unknown one named), the size, the values (flat float64) and their kind's condition."""
    name = names[index]
    if line > len(lines):
        raise TextFileError(path, line, name, "missing: the file ends early (truncated?)")
    w = words(lines[line - 1])
    if not w:
        raise TextFileError(path, line, name, "expected this field, got an empty line")
    if w[0] != name:
        if w[0] in names[:index]:
            raise TextFileError(path, line, name, f"expected this field, got '{w[0]}' "
                                                  f"(repeated: it is on line {list(names).index(w[0]) + 2})")
        if w[0] in names:
            raise TextFileError(path, line, name, f"missing: this line holds '{w[0]}', a later field")
        raise TextFileError(path, line, name, f"expected this field, got '{w[0]}' (no such field)")
    rows, cols = (tuple(shape) + (1, 1))[:2]
    if len(w) < 3 or parse_whole(w[1]) != rows or parse_whole(w[2]) != cols:
        raise TextFileError(path, line, name, f"expected size {rows} {cols}, got '{' '.join(w[1:3])}'")
    if len(w) - 3 != rows * cols:
        raise TextFileError(path, line, name, f"expected {rows * cols} values, got {len(w) - 3}")
    values = []
    for tok in w[3:]:
        x = parse_real(tok)
        if x is None:
            raise TextFileError(path, line, name, f"not a number: '{tok}'")
        values.append(x)
    a = np.array(values, dtype=np.float64)
    bad = _kind_problem(kind, a)
    if bad:
        raise TextFileError(path, line, name, bad)
    return a


def read_end(path, lines: list[str], line: int) -> None:
    """Nothing follows the last entry (the final newline aside)."""
    if len(lines) >= line:
        w = words(lines[line - 1])
        raise TextFileError(path, line, w[0] if w else "line", "unexpected: every field has been read")


def _kind_problem(kind: str, a: np.ndarray) -> str:
    for x in a.tolist():
        if kind == "real" and not math.isfinite(x):
            return "must be finite"
        if kind == "bound" and not x > 0:
            return "must be positive (inf for no bound)"
        if kind == "count" and not (math.isfinite(x) and abs(x) <= MAX_COUNT and x == math.trunc(x)):
            return "must be a whole number"
        if kind == "flag" and x not in (0.0, 1.0):
            return "must be 0 or 1"
    return ""


def text_line(exc: UnicodeDecodeError) -> int:
    """The 1-based line of the first byte that is not ASCII."""
    return exc.object[: exc.start].count(b"\n") + 1


def write_atomic(path, text: str) -> None:
    """Write ``text`` (ASCII) to ``path`` so that a reader sees the old file or the whole new one:
    a temporary file in the same folder, flushed and fsynced, then renamed over ``path``. The
    temporary is created with mode 0666 less the umask (the mode ``open`` would give) and removed
    if anything fails."""
    data = text.encode("ascii")
    path = os.fspath(path)
    folder = os.path.dirname(path) or "."
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
    while True:  # a fresh random name; O_EXCL never opens someone else's file
        tmp = os.path.join(folder, f".{os.path.basename(path)}.{secrets.token_hex(8)}.tmp")
        try:
            fd = os.open(tmp, flags, 0o666)
            break
        except FileExistsError:
            continue
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    with contextlib.suppress(OSError):  # the rename itself to disk, where the folder can be opened
        dfd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
