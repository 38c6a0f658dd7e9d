// A C++ program on the generated header: aofc::Controller with r50::params(), and the same
// commands as the C API of the same library.
#include <aofc/aofc.hpp>

#include "r50.h"
#include "r50.hpp"

int main() {
    static aofc::Controller<r50::Traits> c;
    static r50_t api;
    if (c.init(r50::params()).result != aofc::Result::kOk || r50_init(&api) != r50_OK) return 1;
    r50::Traits::VecNYB ybar;
    ybar.setZero();
    const double zero[r50_N_YBAR] = {0.0};
    for (int k = 0; k < 200; ++k)
        if (c.step(0.1, 0.0, ybar) != r50_step(&api, 0.1, 0.0, zero)) return 2;
    return 0;
}
