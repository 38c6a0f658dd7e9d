"""``python -m aofc_rt --include``: the compile flags a C or C++ build of exported code needs.

The core's headers ship inside the package (``aofc_rt/include``); Eigen comes from the system
(Debian: libeigen3-dev) or ``EIGEN3_INCLUDE_DIR``. ``--cmake-dir`` prints the folder that holds
``aofcConfig.cmake`` and ``aofc_generate`` for ``find_package(aofc)``.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from . import __version__

HERE = Path(__file__).resolve().parent
EIGEN_CANDIDATES = (Path("/usr/include/eigen3"), Path("/usr/local/include/eigen3"))


def include_dirs() -> list[Path]:
    """The core's include folder and Eigen's, in the order a compile line takes them.

    Examples
    --------
    >>> from aofc_rt.__main__ import include_dirs
    >>> (include_dirs()[0] / "aofc" / "aofc.hpp").is_file()
    True
    """
    # Installed: the package's copy; run from a source tree: the repository's cpp/include.
    found = (d for d in (HERE / "include", HERE.parents[1] / "cpp" / "include") if (d / "aofc" / "aofc.hpp").is_file())
    core = next(found, None)
    if core is None:
        raise RuntimeError(f"the aofc core headers are not in {HERE / 'include'}: reinstall aofc_rt")
    eigen_env = os.environ.get("EIGEN3_INCLUDE_DIR")
    candidates = (Path(eigen_env),) if eigen_env else EIGEN_CANDIDATES
    eigen = next((d for d in candidates if (d / "Eigen" / "Core").is_file()), None)
    if eigen is None:
        raise RuntimeError("Eigen 3 not found (Debian: apt install libeigen3-dev; or set EIGEN3_INCLUDE_DIR)")
    return [core, eigen]


def cmake_dir() -> Path | None:
    """The folder with aofcConfig.cmake inside the package, or None where the build did not install it."""
    d = HERE / "cmake"
    return d if (d / "aofcConfig.cmake").is_file() else None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m aofc_rt", description=__doc__.splitlines()[0])
    ap.add_argument("--include", action="store_true", help="print -I flags for the core and Eigen")
    ap.add_argument("--cmake-dir", action="store_true", help="print the folder to give CMake as aofc_DIR")
    ap.add_argument("--version", action="version", version=__version__)
    args = ap.parse_args(argv)
    try:
        if args.include:
            core, eigen = include_dirs()
            print(f"-I{core} -isystem {eigen}")
        if args.cmake_dir:
            d = cmake_dir()
            if d is None:
                print("python -m aofc_rt: this install has no CMake package (build it with cmake --install)",
                      file=sys.stderr)
                return 1
            print(d)
    except RuntimeError as exc:
        print(f"python -m aofc_rt: {exc}", file=sys.stderr)
        return 1
    if not (args.include or args.cmake_dir):
        ap.print_help()
    return 0


if __name__ == "__main__":
    sys.exit(main())
