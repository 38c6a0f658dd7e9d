// The core builds and runs with -fno-exceptions -fno-rtti (a microcontroller's flags), in float and
// double, with no design file: parameters filled by hand. cpp/studies/r50 (the R-50 plant and closed loop of
// aofc_rt.campaign) builds with them too.
#include <aofc/aofc.hpp>
#include <aofc/multi_controller.hpp>
#include "closed_loop.hpp"  // cpp/studies/r50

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
    if constexpr (T::n_ybar == 1) {  // the R-50 closed loop of cpp/studies/r50 on an inert airframe
        static aofc::sim::R50Plant<S> plant;
        aofc::sim::R50Config<S> cfg;
        for (int i = 0; i < 5; ++i) cfg.Phi[i][i] = S(1);
        cfg.h = S(0.0005);
        cfg.tau = S(0.04);
        cfg.pos_limit = S(0.1);
        cfg.rate_limit = S(1);
        cfg.substeps = 10;
        cfg.n_delay = 3;
        CHECK(plant.init(cfg) == nullptr);
        constexpr int n = 20;
        static S y_com[n], out[22][n], W[n * T::n_w], V[n * T::n_mu * T::n2];
        for (int k = 0; k < n; ++k) y_com[k] = S(0.1);
        aofc::sim::Trace<T> tr;
        S** fields[] = {&tr.y, &tr.ybar, &tr.y_rm_unhedged, &tr.delta_cmd, &tr.delta, &tr.Delta, &tr.status,
                        &tr.e, &tr.v_rm, &tr.v_dc, &tr.v_ad, &tr.v, &tr.v_h, &tr.u_cmd, &tr.u_hat, &tr.y_rm,
                        &tr.nn_gain, &tr.Delta_h_hat, &tr.eps};
        int f = 0;
        for (S** q : fields) *q = out[f++];
        tr.W = W;
        tr.V = V;
        c.reset();
        aofc::sim::fly_r50<T>(c, plant, aofc::sim::InversionModel<S>{}, y_com, n, aofc::sim::Sensors<S>{}, tr);
        CHECK(tr.delta[n - 1] > S(0) && tr.delta_cmd[n - 1] == tr.delta_cmd[n - 1]);
    }
}

int main() {
    run<aofc::Traits<3, 0, 1, 5, 5, 16, 8, float>>();
    run<aofc::Traits<3, 0, 1, 5, 5>>();
    run<aofc::Traits<1, 0, 0, 2, 3>>();
    run<aofc::Traits<4, 2, 3, 6, 4, 32, 4, float>>();
    return check::report();
}
