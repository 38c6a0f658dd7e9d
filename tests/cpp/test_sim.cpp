// cpp/studies/r50 (the R-50 plant and closed loop of the studies and campaigns): refused configurations change
// nothing; the delay queue, the rate and position limits as r50.Plant; the paper design's closed
// loop on the airframe of the soak (ZOH at dt, one sub-step) stays bounded, allocates nothing, and
// builds freestanding (test_freestanding.cpp). Bits against r50.Plant and sim.run: tests/python/test_campaign.py.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include <aofc/aofc.hpp>
#include "closed_loop.hpp"  // cpp/studies/r50
#include <design_file.hpp>

#include "alloc_hook.hpp"
#include "check.hpp"

using R50 = aofc::Traits<3, 0, 1, 5, 5>;
using Config = aofc::sim::R50Config<double>;

static Config inert(int substeps, int n_delay) {
    Config c;
    for (int i = 0; i < 5; ++i) c.Phi[i][i] = 1.0;  // the airframe does not move: the actuator alone
    c.h = 0.0005;
    c.tau = 0.04;
    c.pos_limit = 0.136;
    c.rate_limit = 1.361;
    c.substeps = substeps;
    c.n_delay = n_delay;
    return c;
}

static void refusals() {
    static aofc::sim::R50Plant<double> p;
    CHECK(p.init(inert(10, 60)) == nullptr);
    p.step(0.1);
    const double before = p.delta();
    const int bad_sub[] = {0, aofc::sim::kMaxSubsteps + 1};
    for (int s : bad_sub) CHECK(p.init(inert(s, 0)) != nullptr);
    const int bad_delay[] = {-1, aofc::sim::kMaxDelay + 1};
    for (int d : bad_delay) CHECK(p.init(inert(10, d)) != nullptr);
    Config c = inert(10, 0);
    c.h = 0.0;
    CHECK(p.init(c) != nullptr);
    c = inert(10, 0);
    c.tau = -1.0;
    CHECK(p.init(c) != nullptr);
    CHECK(p.delta() == before && p.config().n_delay == 60);  // nothing changed
    CHECK(p.init(inert(aofc::sim::kMaxSubsteps, aofc::sim::kMaxDelay)) == nullptr);
}

static void actuator() {
    static aofc::sim::R50Plant<double> p;
    CHECK(p.init(inert(10, 25)) == nullptr);  // 25 sub-steps: 12.5 ms
    p.step(0.1);
    p.step(0.1);
    CHECK(p.delta() == 0.0 && p.delayed_command(0.1) == 0.0);  // 20 sub-steps: not arrived
    p.step(0.1);
    CHECK(p.delta() > 0.0 && p.delayed_command(0.1) == 0.1);   // 30: arrived 5 sub-steps ago
    double last = p.delta();
    for (int k = 0; k < 400; ++k) {
        p.step(k % 100 < 50 ? 1.0 : -1.0);  // far beyond the position limit both ways
        CHECK(std::fabs(p.delta()) <= 0.136);
        CHECK(std::fabs(p.delta() - last) <= 10 * 0.0005 * 1.361 * (1 + 1e-12));
        last = p.delta();
    }
    CHECK(std::fabs(p.delta()) == 0.136);
}

static bool airframe(const std::string& path, Config& c) {
    std::ifstream f(path);
    std::string magic;
    if (!(f >> magic) || magic != "r50-airframe") return false;
    for (int i = 0; i < 5; ++i)
        for (int j = 0; j < 5; ++j) f >> c.Phi[i][j];
    for (int i = 0; i < 5; ++i) f >> c.G0[i];
    double alpha = 0, rate_step = 0;
    f >> alpha >> rate_step >> c.pos_limit >> c.n_delay;
    return bool(f);
}

static void closed_loop(const char* design, const char* air) {
    static aofc::Params<R50> prm;
    CHECK(aofc::tools::read_design(design, prm).empty());
    static aofc::Controller<R50> c;
    CHECK(c.init(prm).result == aofc::Result::kOk);
    Config cfg;
    CHECK(airframe(air, cfg));
    cfg.h = 0.005;  // one sub-step of dt: ZOH airframe (G1 = 0), the actuator by RK4
    cfg.substeps = 1;
    cfg.tau = 0.04;
    cfg.rate_limit = 78.0 * 3.141592653589793 / 180.0;
    // B of eq. 69 (M_delta, ...) and A for the inversion error.
    const double A[5][5] = {{-0.0553, 1.413, -32.1731, -19.9033, 0.0039}, {0.2373, -6.9424, 0.0, 68.2896, 0.002},
                            {0.0, 1.0, 0.0, 0.0, 0.0}, {0.0101, -1.0, 0.0, -2.1633, 0.0},
                            {-0.0027, -0.0236, -0.2358, -0.1233, -0.5727}};
    const double B[5] = {11.2579, -38.6267, 0.0, -4.2184, 0.0698};
    for (int i = 0; i < 5; ++i) {
        cfg.B[i] = B[i];
        for (int j = 0; j < 5; ++j) cfg.A[i][j] = A[i][j];
    }
    static aofc::sim::R50Plant<double> plant;
    CHECK(plant.init(cfg) == nullptr);
    constexpr int n = 2600;
    static double y_com[n], noise[2 * n];
    for (int k = 0; k < n; ++k) y_com[k] = (k >= 200 && k < 800) ? 0.1745 : (k >= 1400 && k < 2000) ? -0.1745 : 0.0;
    for (int k = 0; k < 2 * n; ++k) noise[k] = (k % 7 - 3) * 1e-4;
    static double buf[22][n], W[n * R50::n_w], V[n * R50::n_mu * R50::n2];
    aofc::sim::Trace<R50> tr;
    double** fields[] = {&tr.y, &tr.ybar, &tr.y_rm_unhedged, &tr.delta_cmd, &tr.delta, &tr.Delta, &tr.status,
                         &tr.e, &tr.v_rm, &tr.v_dc, &tr.v_ad, &tr.v, &tr.v_h, &tr.u_cmd, &tr.u_hat, &tr.y_rm,
                         &tr.nn_gain, &tr.Delta_h_hat, &tr.eps};
    int f = 0;
    for (double** p : fields) *p = buf[f++];
    tr.W = W;
    tr.V = V;
    aofc::sim::Sensors<double> s;
    s.noise = noise;
    s.bias[0] = 0.001;
    const aofc::sim::InversionModel<double> im{20.0 + 16.0, 2.0 * -6.9424, 0.7 * -38.6267, 0.04};
    const long before = aofc_test::allocations();
    aofc::sim::fly_r50<R50>(c, plant, im, y_com, n, s, tr);
    CHECK(aofc_test::allocations() == before);
    double max_theta = 0.0, max_err_hold = 0.0;
    bool finite = true;
    for (int k = 0; k < n; ++k) {
        finite = finite && std::isfinite(tr.y[k]) && std::isfinite(tr.delta_cmd[k]) && std::isfinite(tr.Delta[k]);
        max_theta = std::fmax(max_theta, std::fabs(tr.y[k]));
        if (k >= 700 && k < 800) max_err_hold = std::fmax(max_err_hold, std::fabs(tr.y[k] - 0.1745));
    }
    CHECK(finite);
    CHECK(max_theta < 0.5);         // bounded: the loop holds 10° steps
    CHECK(max_err_hold < 0.05);     // and tracks them within 3° by the end of the hold
    CHECK(std::fabs(tr.y[0] - (0.0 + 0.001 + noise[0])) == 0.0);
    std::printf("max |theta| %.4f rad, error at the end of the +10 deg hold %.4f rad\n", max_theta, max_err_hold);
}

int main(int argc, char** argv) {
    refusals();
    actuator();
    if (argc > 2) closed_loop(argv[1], argv[2]);
    else std::printf("usage: %s design.txt airframe.txt (the closed loop skipped)\n", argv[0]);
    return check::report();
}
