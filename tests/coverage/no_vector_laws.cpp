// What the C API's replays cannot show in one program, built as a core without vector registers
// compiles the core (tests/coverage/replay_capi.py: -U__SSE2__, the coverage flags):
// - the paper's law and the composite law under one instantiation (FCAP > 0, the composite
//   design's traits): the step's fused forward pass and W update run for the one and not for the
//   other, so each condition of that choice shows its independence pair;
// - V's scalar law (nn::update_V, what nn::update runs without lanes) with mixed anchors and
//   values at 0, which report maybe_tiny. The step itself commits V through the fused
//   update_V_flush_project.
// Exit status 0, or 1 with the check that failed.
#include <aofc/aofc.hpp>

#include <cmath>
#include <cstdio>

#include COV_HPP  // the composite design's generated header, e.g. "r50c.hpp"

namespace {

using T = COV_NAME::Traits;
using S = T::Scalar;

int fail(const char* what) {
    std::fprintf(stderr, "no_vector_laws: %s\n", what);
    return 1;
}

// A square wave of y_com, y following it with a lag: both laws learn (the NN is engaged at init).
int two_laws() {
    static aofc::Controller<T> composite, paper;  // static: large
    aofc::Params<T> p = COV_NAME::params();
    if (p.adaptation != aofc::Params<T>::kComposite) return fail("the design is not the composite law's");
    if (composite.init(p).result != aofc::Result::kOk) return fail("init of the composite law refused");
    p.adaptation = aofc::Params<T>::kPaper;
    if (paper.init(p).result != aofc::Result::kOk) return fail("init of the paper's law refused");
    typename T::VecNYB ybar = T::VecNYB::Zero();
    S y = 0;
    int differ = 0;
    for (int k = 0; k < 600; ++k) {
        const S y_com = (k / 100) % 2 ? S(0.1) : S(-0.1);
        const S u_c = composite.step(y_com, y, ybar), u_p = paper.step(y_com, y, ybar);
        if (!std::isfinite(u_c) || !std::isfinite(u_p)) return fail("a command is not finite");
        differ += u_c != u_p;
        y = y + S(0.02) * (y_com - y);
    }
    if (composite.telemetry().status != 0 || paper.telemetry().status != 0) return fail("a status bit is set");
    // The laws differ (the composite term), from the first steps that learn.
    return differ > 500 ? 0 : fail("the composite law's commands equal the paper law's");
}

// One step of V's law from V = 0 except V(0, 0) = 1, anchors V0 = 0 except V0(0, 0) = 0.01: the new
// values anchored at 0 stay 0 (maybe_tiny), the bound is the sum of |x|.
int scalar_v_law() {
    aofc::Params<T> p = COV_NAME::params();
    p.V0.setZero();
    p.V0(0, 0) = S(0.01);
    typename T::MatV V = T::MatV::Zero();
    V(0, 0) = S(1);
    typename T::VecMu mu = T::VecMu::Zero();
    mu(0) = S(1);
    typename T::VecN2 s = T::VecN2::Zero();
    const aofc::nn::VUpdate<S> u = aofc::nn::update_V(p, V, mu, s);
    if (!u.maybe_tiny) return fail("values at 0 not reported as tiny");
    S sum = 0;
    for (int i = 0; i < T::n_mu; ++i)
        for (int j = 0; j < T::n2; ++j) sum += std::abs(V(i, j));
    if (!(u.norm_bound == sum)) return fail("the bound is not the sum of |x|");
    const S expect = p.V0(0, 0) + p.lambda_V(0) * (S(1) - p.V0(0, 0));
    if (!(std::abs(V(0, 0) - expect) <= S(1e-12))) return fail("V(0, 0) is not the leak towards its anchor");
    for (int i = 0; i < T::n_mu; ++i)
        for (int j = 0; j < T::n2; ++j)
            if ((i || j) && V(i, j) != S(0)) return fail("a value anchored at 0 moved");
    return 0;
}

}  // namespace

int main() {
#if AOFC_LANES
    return fail("built with vector registers: build with __SSE2__ undefined");
#else
    const int a = two_laws(), b = scalar_v_law();
    if (a || b) return 1;
    std::puts("no_vector_laws: both laws in one instantiation, V's scalar law: ok");
    return 0;
#endif
}
