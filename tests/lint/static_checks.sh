#!/usr/bin/env bash
# Static checks of the generated C API and the core behind it (make lint; docs/deviations.md):
#   1. MISRA C:2012 (cppcheck's misra addon) on NAME.h and tests/lint/misra_tu.c, a C TU using all of it;
#   2. cppcheck (C++: warning, style, performance, portability) on NAME.cpp and the core headers;
#   3. clang-tidy-19 (tests/lint/.clang-tidy: bugprone, cert, cppcoreguidelines less a listed subset)
#      on NAME.cpp and the core headers, with the project's flags.
# Every finding fails the run; the suppressions are tests/lint/cppcheck-suppressions.txt and the
# NOLINTs in cpp/include/aofc, each a row of docs/deviations.md's table.
# Usage: tests/lint/static_checks.sh [PYTHON] [OUT]   (PYTHON with aofc_rt; OUT default build/lint)
# AOFC_LINT_GEN=DIR checks the generated files already in DIR instead of generating them.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
for tool in cppcheck clang-tidy-19; do
    command -v $tool >/dev/null || { echo "static_checks.sh: $tool not found (make deb installs it)" >&2; exit 1; }
done
PY=${1:-$ROOT/.venv/bin/python}
OUT=$(mkdir -p "${2:-$ROOT/build/lint}" && cd "${2:-$ROOT/build/lint}" && pwd)
LINT=$ROOT/tests/lint
GEN=${AOFC_LINT_GEN:-$OUT/gen}
if [ -z "${AOFC_LINT_GEN:-}" ]; then
    "$PY" -c "from aofc_rt import r50; r50.paper_design().save_text('$OUT/r50.design')"
    "$PY" -m aofc_rt.export "$OUT/r50.design" --name r50 --out "$GEN" >/dev/null
fi
read -r -a INCLUDE <<<"$("$PY" -m aofc_rt --include)"
CORE_INCLUDE=$("$PY" -c "import aofc_rt, os; print(os.path.join(os.path.dirname(aofc_rt.__file__), 'include'))")
CPPCHECK=(cppcheck -q --error-exitcode=1 --inline-suppr --suppressions-list="$LINT/cppcheck-suppressions.txt"
          --template='{file}:{line}: {severity}: {message} [{id}]' --enable=warning,style,performance,portability)
mkdir -p "$OUT/cppcheck/c" "$OUT/cppcheck/cpp"

echo "misra: cppcheck --addon=misra on $GEN/r50.h, tests/lint/misra_tu.c"
"${CPPCHECK[@]}" --cppcheck-build-dir="$OUT/cppcheck/c" --addon=misra --std=c99 -I"$GEN" \
    "$LINT/misra_tu.c" "$GEN/r50.h"

# Eigen is not given to cppcheck: it cannot preprocess Eigen 3.4's macros (docs/deviations.md).
echo "cppcheck: C++ on $GEN/r50.cpp and the core headers"
"${CPPCHECK[@]}" --cppcheck-build-dir="$OUT/cppcheck/cpp" --language=c++ --std=c++17 -I"$CORE_INCLUDE" \
    -I"$GEN" "$GEN/r50.cpp"

echo "clang-tidy-19: $GEN/r50.cpp and the core headers (tests/lint/.clang-tidy)"
clang-tidy-19 --quiet --config-file="$LINT/.clang-tidy" "$GEN/r50.cpp" -- -x c++ -std=c++17 -ffp-contract=off \
    -fno-exceptions -fno-rtti "${INCLUDE[@]}" -I"$GEN" 2>&1 | { grep -v ' warnings\? generated\.$' || true; }
echo "static checks: no findings"
