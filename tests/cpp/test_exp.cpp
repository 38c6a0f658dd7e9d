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

#include <aofc/exp.hpp>

#include "check.hpp"

namespace {

bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

double ulp_double(double e) { return std::nextafter(e, INFINITY) - e; }
double ulp_float(double e) {
    const float f = static_cast<float>(e);
    return static_cast<double>(std::nextafter(f, INFINITY)) - static_cast<double>(f);
}

}  // namespace

int main(int argc, char** argv) {
    CHECK(argc == 2);
    std::ifstream in(argv[1]);
    std::string line;
    long n = 0, mismatches = 0;
    double worst = 0.0, worst_x = 0.0, worst_f = 0.0, worst_libm = 0.0;
    while (std::getline(in, line)) {
        std::istringstream s(line);
        std::string t[7];
        for (auto& v : t) s >> v;
        const double x = std::strtod(t[0].c_str(), nullptr), ref = std::strtod(t[3].c_str(), nullptr);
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
    CHECK(n > 20000);
    CHECK(mismatches == 0);
    CHECK(worst < 1.0);    // measured 0.8-0.9: within 1 ulp, as fdlibm's method promises
    CHECK(worst_f < 1.0);
    return check::report();
}
