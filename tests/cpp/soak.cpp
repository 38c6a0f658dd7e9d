// Soak: N closed-loop steps (default 10^7, 14 h of flight at 200 Hz) of the R-50 design against a
// discrete R-50 airframe with the actuator's delay, lag and limits, under random commands, sensor
// noise, saturation, dropouts (NaN bursts) and absurd spikes. Checks at every step: the command is
// finite, a rejected sample returns the last valid command, ‖W‖ and ‖V‖ stay within their bounds;
// and no allocation in the loop.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <string>

#include <aofc/aofc.hpp>
#include <design_file.hpp>

#include "alloc_hook.hpp"
#include "check.hpp"

using R50 = aofc::Traits<3, 0, 1, 5, 5>;

struct Airframe {
    Eigen::Matrix<double, 5, 5, Eigen::RowMajor> Phi;
    Eigen::Matrix<double, 5, 1> G;
    double alpha = 0, rate_step = 0, pos = 0;
    int delay = 0;
    Eigen::Matrix<double, 5, 1> x = Eigen::Matrix<double, 5, 1>::Zero();
    double delta = 0;
    Eigen::Matrix<double, 64, 1> line = Eigen::Matrix<double, 64, 1>::Zero();
    int head = 0;

    bool load(const std::string& path) {
        std::ifstream f(path);
        std::string magic;
        if (!(f >> magic) || magic != "r50-airframe") return false;
        for (int i = 0; i < 5; ++i)
            for (int j = 0; j < 5; ++j) f >> Phi(i, j);
        for (int i = 0; i < 5; ++i) f >> G(i);
        f >> alpha >> rate_step >> pos >> delay;
        return bool(f) && delay >= 0 && delay < 64;
    }
    void step(double u) {
        line(head) = u;
        const double dc = line((head - delay + 64) % 64);
        head = (head + 1) % 64;
        const double d = std::fmax(-rate_step, std::fmin(rate_step, alpha * (dc - delta)));
        delta = std::fmax(-pos, std::fmin(pos, delta + d));
        x = (Phi * x + G * delta).eval();
    }
};

int main(int argc, char** argv) {
    if (argc < 3) {
        std::printf("usage: %s design.txt airframe.txt [steps]\n", argv[0]);
        return 2;
    }
    const long steps = argc > 3 ? std::atol(argv[3]) : 10000000L;
    static aofc::Params<R50> p;
    const std::string err = aofc::tools::read_design(argv[1], p);
    static Airframe plant;
    CHECK(err.empty());
    CHECK(plant.load(argv[2]));
    static aofc::Controller<R50> c;
    CHECK(c.init(p).result == aofc::Result::kOk);
    if (check::failed) return check::report();

    std::mt19937_64 rng(20261213);
    std::normal_distribution<double> noise(0.0, 1.0);
    std::uniform_real_distribution<double> unif(0.0, 1.0);
    double y_com = 0.0, last = 0.0, max_theta = 0.0, max_W = 0.0, max_V = 0.0;
    long next_cmd = 0, dropout_left = 0, rejected = 0, projected = 0, bad_u = 0, bad_hold = 0, over = 0;
    R50::VecNYB ybar;
    const long alloc_before = aofc_test::allocations();
    const auto t0 = std::chrono::steady_clock::now();
    for (long k = 0; k < steps; ++k) {
        if (k >= next_cmd) {  // a new command every 0.5-4 s, up to ±25° (deep saturation)
            y_com = (unif(rng) < 0.2 ? 0.0 : (unif(rng) * 2.0 - 1.0) * 0.44);
            next_cmd = k + 100 + static_cast<long>(unif(rng) * 700.0);
        }
        if (dropout_left == 0 && unif(rng) < 1e-3) dropout_left = 1 + static_cast<long>(unif(rng) * 40.0);
        double theta = plant.x(2) + 0.002 * noise(rng);
        double q = plant.x(1) + 0.01 * noise(rng);
        if (dropout_left > 0) {
            --dropout_left;
            theta = std::nan("");
            q = unif(rng) < 0.5 ? std::nan("") : q;
        } else if (unif(rng) < 1e-4) {
            theta = 1e6;  // absurd spike, finite
        }
        ybar(0) = q;
        const double u = c.step(y_com, theta, ybar);
        const std::uint32_t st = c.telemetry().status;
        if (!std::isfinite(u)) ++bad_u;
        if (st & aofc::kRejected) {
            ++rejected;
            if (u != last) ++bad_hold;
        } else {
            last = u;
        }
        if (st & (aofc::kWProjected | aofc::kVProjected)) ++projected;
        const double nW = aofc::linalg::frobenius(c.state().W), nV = aofc::linalg::frobenius(c.state().V);
        if (nW > p.W_max || nV > p.V_max) ++over;
        max_W = std::fmax(max_W, nW);
        max_V = std::fmax(max_V, nV);
        max_theta = std::fmax(max_theta, std::fabs(plant.x(2)));
        plant.step(u);
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const long allocs = aofc_test::allocations() - alloc_before;
    std::printf("soak: %ld steps (%.1f h at 200 Hz) in %.1f s, %.0f ns per closed-loop step\n", steps,
                static_cast<double>(steps) * 0.005 / 3600.0, secs, 1e9 * secs / static_cast<double>(steps));
    std::printf("soak: rejected %ld samples, weight guard acted %ld times, max |theta| %.3f rad, "
                "max |W| %.4g (bound %g), max |V| %.4g (bound %g), allocations %ld\n",
                rejected, projected, max_theta, max_W, p.W_max, max_V, p.V_max, allocs);
    CHECK(bad_u == 0);
    CHECK(bad_hold == 0);
    CHECK(over == 0);
    CHECK(allocs == 0);
    CHECK(rejected > 0);             // the dropouts and spikes did reach the controller
    CHECK(max_theta < 1.0);          // and the aircraft stayed in hand
    CHECK(std::isfinite(max_W) && std::isfinite(max_V));
    return check::report();
}
