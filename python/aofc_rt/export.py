"""Code from a design: a C++ header of constant parameters and a C API for flight software.

``python -m aofc_rt.export DESIGN_FILE --name NAME --out DIR [--scalar double|float]`` (DESIGN_FILE
as :meth:`aofc_rt.design.Design.save_text` writes it), or :func:`write`, writes

- ``DIR/NAME.hpp``: ``namespace NAME { using Traits = aofc::Traits<...>; aofc::Params<Traits> params(); }``,
  every number constant data with its exact bits (hexadecimal float literals; for ``float`` the
  double rounded to nearest, as ``static_cast<float>`` rounds it), ring capacities sized to the
  design. For C++: ``aofc::Controller<NAME::Traits> c; c.init(NAME::params());``.
- ``DIR/NAME.h``: the C API (C99, usable from C++), caller-owned storage ``NAME_t``, no heap.
- ``DIR/NAME.cpp``: its implementation (C++17, ``extern "C"``, nothing thrown across it).

The text comes from :mod:`aofc_rt.c_api` (templates in ``c_api_template/``); :func:`generate`,
:func:`design_id`, :func:`storage_bytes`, :func:`capacities` and ``C_KEYWORDS`` are its, named here
too. The parameter, checkpoint and telemetry entries come from the core's lists (``aofc_rt.spec``);
the generated code also names them through the core's macros, so a core with a new entry does not
compile against stale generated files.

Several design files (``python -m aofc_rt.export D1 D2 D3 --name NAME --out DIR``), or
:func:`write_channels`: one C API of N channels at one rate (:func:`aofc_rt.c_api.generate_channels`,
the Python side :class:`aofc_rt.MultiController`): each channel's files under the name ``NAME_chI``, and
``DIR/NAME.h``/``DIR/NAME.c`` (C99) with ``NAME_step(ctl, y_com[N], y[N], ybar, u[N])``.

``--fmu OUT.fmu [--fmi 2|3]`` instead of ``--out``, or :func:`fmu`: an FMI co-simulation FMU (:mod:`aofc_rt.fmu`),
of one design or, with several design files, of that many channels (channel I the I-th file's design).
This module sits above both: it writes what :mod:`aofc_rt.c_api` generates and calls
:mod:`aofc_rt.fmu`, and neither imports it.
"""
from __future__ import annotations

import argparse
import os
import secrets
import sys
from collections.abc import Sequence

from . import fmu as _fmu
from .c_api import C_KEYWORDS, SCALARS, capacities, check_name, design_id, generate, generate_channels, storage_bytes
from .design import Design

__all__ = ["write", "write_channels", "generate", "generate_channels", "fmu", "design_id", "storage_bytes",
           "capacities", "C_KEYWORDS", "main"]


def write(design, name, out_dir, scalar="double"):
    """Write ``NAME.hpp``, ``NAME.h`` and ``NAME.cpp`` for ``design`` into ``out_dir``.

    Parameters
    ----------
    design : aofc_rt.design.Design
        Any dimensions; refused (ValueError ``field: condition``) as ``Controller(design)`` refuses it.
    name : str
        A C identifier, not a C/C++ keyword: the namespace, the file names and the C prefix.
    out_dir : str or os.PathLike
        Created if missing. Files whose text is unchanged are left untouched (build tools see no
        change); each file is written to a temporary name and renamed, and nothing is written
        unless every check passed.
    scalar : {"double", "float"}
        ``NAME_real`` and ``Traits::Scalar``. float: each number rounded to nearest float.

    Returns
    -------
    list of str
        The paths of the three files.

    Examples
    --------
    >>> import os, tempfile
    >>> from aofc_rt import export, r50
    >>> with tempfile.TemporaryDirectory() as out:
    ...     paths = export.write(r50.paper_design(), "r50", out)
    ...     [os.path.basename(p) for p in paths]
    ['r50.hpp', 'r50.h', 'r50.cpp']
    """
    files = generate(design, name, scalar)
    return _write_files(files, out_dir)


def write_channels(designs, name, out_dir, scalar="double"):
    """Write one C API of N channels for ``designs`` (one per channel, all of one ``dt``) into
    ``out_dir``: ``NAME_chI.hpp``, ``NAME_chI.h``, ``NAME_chI.cpp`` per channel I, then ``NAME.h`` and
    ``NAME.c``; see :func:`aofc_rt.c_api.generate_channels` for what is refused (nothing is written
    then) and :func:`write` for how the files are written. Returns their paths.

    Examples
    --------
    >>> import os, tempfile
    >>> from aofc_rt import export, r50
    >>> with tempfile.TemporaryDirectory() as out:
    ...     paths = export.write_channels([r50.paper_design()] * 2, "pair", out)
    ...     [os.path.basename(p) for p in paths][-3:]
    ['pair_ch1.cpp', 'pair.h', 'pair.c']
    """
    files = generate_channels(designs, name, scalar)
    return _write_files(files, out_dir)


def _create_temporary(out_dir: str, fname: str) -> tuple[int, str]:
    """A new hidden file beside fname, created 0666 less the umask as open() creates any source
    file (mkstemp's 0600 would leave the generated files unreadable to a build by another user)."""
    while True:
        tmp = os.path.join(out_dir, f".{fname}.{secrets.token_hex(6)}.tmp")
        try:
            return os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666), tmp
        except FileExistsError:
            continue


def _write_files(files: dict[str, str], out_dir) -> list[str]:
    out_dir = os.fspath(out_dir)
    os.makedirs(out_dir, exist_ok=True)
    paths = []
    for fname, text in files.items():
        path = os.path.join(out_dir, fname)
        paths.append(path)
        try:
            with open(path, encoding="ascii") as f:
                if f.read() == text:
                    continue
        except (OSError, UnicodeDecodeError):
            pass
        fd, tmp = _create_temporary(out_dir, fname)
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(text)
            os.replace(tmp, path)
        except BaseException:
            os.unlink(tmp)
            raise
    return paths


def fmu(design, name, path, fmi=2):
    """Write an FMI co-simulation FMU of ``design`` (or of a sequence of designs: one channel each)
    to ``path``; see :func:`aofc_rt.fmu.fmu`."""
    return _fmu.fmu(design, name, path, fmi=fmi)


def main(argv: Sequence[str] | None = None) -> int:
    """The command line; returns the exit status (0, or 1 with a one-line message on stderr)."""
    ap = argparse.ArgumentParser(prog="python -m aofc_rt.export", description=__doc__.split("\n")[0])
    ap.add_argument("design_file", nargs="+",
                    help="a design file, as Design.save_text writes it; several: one C API of that many channels")
    ap.add_argument("--name", required=True, help="C identifier: namespace, file names and C prefix")
    dest = ap.add_mutually_exclusive_group(required=True)
    dest.add_argument("--out", help="output directory (created if missing)")
    dest.add_argument("--fmu", help="write an FMI co-simulation FMU to this file instead (aofc_rt.fmu)")
    ap.add_argument("--fmi", type=int, choices=(2, 3), default=2, help="FMI version of --fmu (2: FMI 2.0, 3: FMI 3.0)")
    ap.add_argument("--scalar", choices=sorted(SCALARS), default="double")
    args = ap.parse_args(argv)
    try:
        check_name(args.name)
        designs = [Design.load_text(f) for f in args.design_file]
        design = designs[0]
        if args.fmu is not None:
            if args.scalar != "double":
                raise ValueError("--scalar: an FMU is built in double (FMI Reals are double)")
            # several design files: one FMU of that many channels, channel I the I-th file's design
            paths = [fmu(design if len(designs) == 1 else designs, args.name, args.fmu, fmi=args.fmi)]
        elif len(designs) > 1:  # channel I is designs[I], the I-th design file
            paths = _write_files(generate_channels(designs, args.name, args.scalar), args.out)
        else:
            files = generate(design, args.name, args.scalar)
            paths = _write_files(files, args.out)
    except (ValueError, OSError, RuntimeError) as exc:
        print(f"aofc_rt.export: error: {exc}", file=sys.stderr)
        return 1
    print(" ".join(paths))
    return 0


if __name__ == "__main__":
    sys.exit(main())
