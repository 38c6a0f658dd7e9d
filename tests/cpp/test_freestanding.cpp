// The core builds and runs with -fno-exceptions -fno-rtti (a microcontroller's flags), in float and
// double, with no design file: parameters filled by hand.
#include <aofc/aofc.hpp>

#include "check.hpp"

template <class T>
static void run() {
    using S = typename T::Scalar;
    static aofc::Params<T> p;
    p.Phi_rm.setIdentity();
    p.Gamma_rm.setZero();
    p.rm_a.setOnes();
    p.rm_b = S(1);
    p.a.setZero();
    p.b0 = S(1);
    p.inv_v = S(1);
    p.inv_y = S(0);
    p.inv_ybar.setZero();
    p.hedge_gain = S(1);
    p.C_e.setZero();
    p.C_e(0, 0) = S(1);
    p.Phi_c.setZero();
    p.Gamma_c.setZero();
    p.c_c.setZero();
    p.d_c.setOnes();
    p.Phi_o.setZero();
    p.Gamma_o.setZero();
    p.PB.setOnes();
    p.a_sigma.setOnes();
    p.mu_scale.setOnes();
    p.W0.setZero();
    p.V0.setZero();
    p.lambda_W.setConstant(S(0.5));
    p.g_W.setConstant(S(0.01));
    p.lambda_V.setConstant(S(0.5));
    p.g_V.setConstant(S(0.01));
    p.act_alpha = S(0.1);
    p.act_rate_step = S(0.01);
    p.act_pos = S(0.1);
    p.act_delay = 2;
    p.nn_spacing = 1;
    p.adaptive = true;
    p.hedge = true;
    p.y_com_max = S(1);
    p.y_max = S(1);
    p.ybar_max.setOnes();
    p.W_max = S(10);
    p.V_max = S(10);
    p.nn_fade_step = S(0.01);
    static aofc::Controller<T> c;
    CHECK(c.init(p).result == aofc::Result::kOk);
    typename T::VecNYB yb;
    yb.setZero();
    S u = S(0);
    for (int k = 0; k < 1000; ++k) u = c.step(S(0.1), S(0), yb);
    CHECK(c.telemetry().status == aofc::kOk);
    CHECK(u == u);
}

int main() {
    run<aofc::Traits<3, 0, 1, 5, 5, 16, 8, float>>();
    run<aofc::Traits<3, 0, 1, 5, 5>>();
    run<aofc::Traits<1, 0, 0, 2, 3>>();
    run<aofc::Traits<4, 2, 3, 6, 4, 32, 4, float>>();
    return check::report();
}
