// aofc::det_exp (exp.hpp) against the reference's det_exp bit for bit, and its accuracy, in ulps,
// against the exact exp (40 digits, from exp_data.py) for double and float; glibc's exp beside it.
//   test_exp EXP_DATA
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <aofc/exp.hpp>
#include <aofc/nn.hpp>

#include "check.hpp"

namespace {

bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

double ulp_double(double e) { return std::nextafter(e, INFINITY) - e; }
double ulp_float(double e) {
    const float f = static_cast<float>(e);
    return static_cast<double>(std::nextafter(f, INFINITY)) - static_cast<double>(f);
}

// det_exp_lanes (the NN's two-lane exp, where there are vector registers) against the scalar
// det_exp bit for bit: the data file's points and, where its polynomial term is taken as 0, every
// power of two down to the subnormals and points next to k ln2 (r near 0 with k != 0). Returns the
// number of points compared.
template <typename S>
long lanes_against_scalar(const std::vector<S>& xs, long& mismatches, long& n_clipped) {
#if AOFC_LANES
    long n = 0;
    for (std::size_t i = 0; i + 1 < xs.size(); i += 2) {
        const aofc::lanes::Pair<S> x{xs[i], xs[i + 1]};
        const aofc::lanes::Pair<S> y = aofc::det_exp_lanes<S>(x);
        // the variant without the clamp, where the sigmoid's ±40 clip (or NaN) left nothing to clamp
        const auto clip = [](S v) { return !(std::abs(v) > aofc::nn::sigmoid_clip<S>()); };
        const bool clipped = clip(xs[i]) && clip(xs[i + 1]);
        const aofc::lanes::Pair<S> yc = clipped ? aofc::det_exp_lanes_clamped<S>(x) : y;
        for (std::size_t k = 0; k < 2; ++k) {
            const S e = aofc::det_exp(xs[i + k]), l = y[k], lc = yc[k];
            if (std::memcmp(&e, &l, sizeof e) != 0 || std::memcmp(&e, &lc, sizeof e) != 0) {
                if (mismatches < 5)
                    std::printf("lanes: x = %a: %a (unclamped %a), scalar %a\n", double(xs[i + k]), double(l),
                                double(lc), double(e));
                ++mismatches;
            }
            ++n;
            n_clipped += clipped ? 1 : 0;
        }
    }
    return n;
#else
    (void)xs, (void)mismatches, (void)n_clipped;
    return 0;
#endif
}

template <typename S>
std::vector<S> hard_points(const std::vector<double>& from_file) {
    std::vector<S> xs;
    for (double x : from_file) xs.push_back(static_cast<S>(x));
    for (int e = 0; e < 1100; ++e)
        for (S sign : {S(1), S(-1)}) xs.push_back(sign * std::ldexp(S(1), -e));  // to 0 through the subnormals
    for (int k = -60; k <= 60; ++k) {  // next to k ln2: r = hi - lo near 0
        const S c = static_cast<S>(k * 0.6931471805599453);
        S lo = c, hi = c;
        for (int j = 0; j < 40; ++j) {
            xs.push_back(lo), xs.push_back(hi);
            lo = std::nextafter(lo, S(-1e9)), hi = std::nextafter(hi, S(1e9));
        }
    }
    xs.push_back(S(0)), xs.push_back(-S(0));
    return xs;
}

}  // namespace

int main(int argc, char** argv) {
    CHECK(argc == 2);
    std::ifstream in(argv[1]);
    std::string line;
    long n = 0, mismatches = 0;
    std::vector<double> file_x;
    double worst = 0.0, worst_x = 0.0, worst_f = 0.0, worst_libm = 0.0;
    while (std::getline(in, line)) {
        std::istringstream s(line);
        std::string t[7];
        for (auto& v : t) s >> v;
        const double x = std::strtod(t[0].c_str(), nullptr), ref = std::strtod(t[3].c_str(), nullptr);
        file_x.push_back(x);
        const double y = aofc::det_exp(x);
        if (!same(y, ref)) {
            if (mismatches < 5) std::printf("x = %a: C++ %a, reference %a\n", x, y, ref);
            ++mismatches;
        }
        ++n;
        const double hi = std::strtod(t[1].c_str(), nullptr), lo = std::strtod(t[2].c_str(), nullptr);
        if (std::isnan(hi)) {  // the clamp and NaN: only the bits against the reference count
            if (std::isnan(x)) CHECK(std::isnan(y));
            continue;
        }
        const double err = std::fabs((y - hi) - lo) / ulp_double(hi);  // y - hi is exact: y near hi
        if (err > worst) worst = err, worst_x = x;
        worst_libm = std::fmax(worst_libm, std::fabs((std::exp(x) - hi) - lo) / ulp_double(hi));
        const float xf = static_cast<float>(std::strtod(t[4].c_str(), nullptr));
        const double ef = std::strtod(t[5].c_str(), nullptr) + std::strtod(t[6].c_str(), nullptr);
        const double yf = static_cast<double>(aofc::det_exp(xf));
        worst_f = std::fmax(worst_f, std::fabs(yf - ef) / ulp_float(ef));
    }
    std::printf("%ld points: det_exp<double> max %.3f ulp (at x = %.17g), det_exp<float> max %.3f ulp, "
                "this libm's exp max %.3f ulp; %ld mismatches with the reference\n",
                n, worst, worst_x, worst_f, worst_libm, mismatches);
    long lane_mismatches = 0, n_clipped = 0;
    const long nd = lanes_against_scalar(hard_points<double>(file_x), lane_mismatches, n_clipped);
    const long nf = lanes_against_scalar(hard_points<float>(file_x), lane_mismatches, n_clipped);
    std::printf("det_exp_lanes against det_exp: %ld double and %ld float points (%ld within the sigmoid's clip, "
                "also without the clamp), %ld mismatches%s\n",
                nd, nf, n_clipped, lane_mismatches, AOFC_LANES ? "" : " (no lanes in this build)");
    CHECK(lane_mismatches == 0);
    if (AOFC_LANES) CHECK(nd > 20000 && nf > 20000 && n_clipped > 20000);
    CHECK(n > 20000);
    CHECK(mismatches == 0);
    CHECK(worst < 1.0);    // measured 0.8-0.9: within 1 ulp, as fdlibm's method promises
    CHECK(worst_f < 1.0);
    return check::report();
}
