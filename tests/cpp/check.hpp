// A minimal check macro for the C++ tests: counts, reports, and main returns the failures.
#pragma once

#include <cstdio>

namespace check {
inline int passed = 0;
inline int failed = 0;
inline int report() {
    std::printf("%d passed, %d failed\n", passed, failed);
    return failed == 0 ? 0 : 1;
}
}  // namespace check

#define CHECK(cond)                                                                  \
    do {                                                                             \
        if (cond) {                                                                  \
            ++check::passed;                                                         \
        } else {                                                                     \
            ++check::failed;                                                         \
            std::printf("%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond);     \
        }                                                                            \
    } while (0)
