// libFuzzer target on aofc::Controller::step: designs perturbed around the paper's (within the
// validated space, and now and then a raw-bits parameter that init() must refuse), then a stream of
// operations: steps with raw-bit, small, special (NaN, ±Inf, huge, subnormal, -0) or repeated
// inputs, engage/disengage, checkpoint round trips, resets. Traps on a broken contract: a
// non-finite command, a rejected sample that changed a state or the command, a weight beyond its
// bound, a checkpoint that does not restore. ASan + UBSan catch the rest.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>

#include <aofc/aofc.hpp>
#include <design_file.hpp>

namespace {

using T = aofc::Traits<3, 0, 1, 5, 5>;
aofc::Params<T> g_base;

struct Reader {
    const std::uint8_t* d;
    std::size_t n;
    bool empty() const { return n == 0; }
    std::uint8_t u8() {
        if (n == 0) return 0;
        --n;
        return *d++;
    }
    double raw() {
        std::uint64_t b = 0;
        for (int i = 0; i < 8; ++i) b = (b << 8) | u8();
        double x;
        std::memcpy(&x, &b, sizeof x);
        return x;
    }
    double unit() { return (static_cast<double>(u8()) * 256.0 + u8()) / 65535.0; }
    double scale() { return std::ldexp(1.0, static_cast<int>(u8() % 9) - 4); }  // 2^-4 .. 2^4
    double value(double prev) {
        switch (u8() % 4) {
            case 0: return raw();
            case 1: return (unit() - 0.5) * 0.8;
            case 2: {
                const double sp[] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                                     -std::numeric_limits<double>::infinity(), 1e308, -1e300, 4.9e-324, -0.0, 1e-200};
                return sp[u8() % 8];
            }
            default: return prev;
        }
    }
};

void require(bool ok) {
    if (!ok) __builtin_trap();
}

// Bitwise equality member by member (padding bytes are not part of the state).
template <typename M>
bool same(const M& a, const M& b) {
    return a.size() == 0 ||
           std::memcmp(a.data(), b.data(), sizeof(typename M::Scalar) * static_cast<std::size_t>(a.size())) == 0;
}
bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
template <typename M>
bool same_entry(const M& a, const M& b) { return same(a, b); }
bool same_entry(double a, double b) { return same_bits(a, b); }
bool same(const aofc::State<T>& a, const aofc::State<T>& b) {
    return same(a.x_rm, b.x_rm) && same(a.eta, b.eta) && same(a.E_hat, b.E_hat) && same(a.W, b.W) && same(a.V, b.V) &&
           same(a.v_ring, b.v_ring) && same(a.y_ring, b.y_ring) && same(a.u_ring, b.u_ring) && a.head_h == b.head_h &&
           a.head_d == b.head_d && same_bits(a.u_hat, b.u_hat) && same_bits(a.u_last, b.u_last) &&
           same_bits(a.nn_gain, b.nn_gain) && a.nn_on == b.nn_on;
}
bool same(const aofc::Checkpoint<T>& a, const aofc::Checkpoint<T>& b) {
    bool ok = a.nn_spacing == b.nn_spacing && a.act_delay == b.act_delay;
#define AOFC_SAME(name, type, shape, doc) ok = ok && same_entry(a.name, b.name);
    AOFC_CHECKPOINT(AOFC_SAME)
#undef AOFC_SAME
    return ok;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    const char* path = std::getenv("AOFC_FUZZ_DESIGN");
    const std::string err = aofc::tools::read_design(path ? path : "build/fuzz/r50_200hz.design", g_base);
    if (!err.empty()) {
        std::fprintf(stderr, "fuzz_step: %s (set AOFC_FUZZ_DESIGN)\n", err.c_str());
        std::abort();
    }
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    Reader r{data, size};
    static aofc::Params<T> p;
    aofc::Controller<T> c;  // fresh per input: a refused init leaves it uninitialised
    static aofc::State<T> before;
    static aofc::Checkpoint<T> saved;
    p = g_base;
    // Perturb the design: gains scaled by powers of two, delays, spacing, switches, bounds.
    p.PB *= r.scale();
    p.inv_v *= r.scale();
    p.hedge_gain *= r.scale();
    p.Gamma_o *= r.scale();
    p.g_W *= r.scale();
    p.g_V *= r.scale();
    p.lambda_W.setConstant(r.unit());
    p.lambda_V.setConstant(r.unit());
    p.act_delay = r.u8() % (T::dcap + 1);
    p.nn_spacing = 1 + r.u8() % 16;
    p.adaptive = r.u8() & 1;
    p.hedge = r.u8() & 1;
    p.W_max = 0.01 + 50.0 * r.unit();
    p.V_max = 0.01 + 50.0 * r.unit();
    p.y_max = (r.u8() & 1) ? std::numeric_limits<double>::infinity() : 0.01 + 10.0 * r.unit();
    p.nn_fade_step = 0.001 + 0.999 * r.unit();
    if (r.u8() % 8 == 0) {  // a raw-bits parameter: init must either refuse it or run safely
        double* scalars[] = {&p.rm_b, &p.b0, &p.inv_v, &p.inv_y, &p.hedge_gain, &p.act_alpha, &p.act_rate_step, &p.act_pos};
        *scalars[r.u8() % 8] = r.raw();
    }
    const aofc::ParamCheck chk = c.init(p);
    if (chk.result != aofc::Result::kOk) {
        require(chk.field != nullptr && !c.ready());
        T::VecNYB yb;
        yb.setZero();
        require(c.step(0.1, 0.0, yb) == 0.0 && c.telemetry().status == aofc::kNotInitialised);
        return 0;
    }
    double last = 0.0, y_com = 0.0, y = 0.0;
    T::VecNYB ybar;
    ybar.setZero();
    for (int op = 0; op < 4096 && !r.empty(); ++op) {
        switch (r.u8() % 16) {
            case 0: c.engage(r.u8() & 1); break;
            case 1: {  // checkpoint round trip: every state step reaches is one set_state accepts
                saved = c.checkpoint();
                require(c.set_state(saved).result == aofc::Result::kOk);
                require(same(saved, c.checkpoint()));
                break;
            }
            case 2:
                c.reset();
                last = 0.0;
                break;
            default: {
                y_com = r.value(y_com);
                y = r.value(y);
                ybar(0) = r.value(ybar(0));
                before = c.state();
                const double u = c.step(y_com, y, ybar);
                const aofc::Status st = c.telemetry().status;
                require(std::isfinite(u));
                if ((st & aofc::kRejected) && !(st & aofc::kRecovered)) {
                    require(u == last || (std::isnan(u) && std::isnan(last)));
                    require(same(before, c.state()));
                } else {
                    last = u;
                }
                require(aofc::linalg::frobenius(c.state().W) <= p.W_max);
                require(aofc::linalg::frobenius(c.state().V) <= p.V_max);
            }
        }
    }
    return 0;
}
