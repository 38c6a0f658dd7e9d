// Step-latency benchmark of aofc::Controller. bench/run_bench.py drives it (make bench).
//
//   bench_step time  --n1 N1 --n2 N2 --design FILE --inputs FILE --steps N [--batch B] [--anchor X]
//   bench_step count --n1 N1 --n2 N2 --design FILE --inputs FILE --steps N [--anchor X]
//   bench_step check --n1 N1 --n2 N2 --design FILE --inputs FILE [--anchor X]
//
// The inputs file holds one sample per line, "y_com theta q flag [u_expected]". It is replayed in
// passes, each from reset() (outside any timing). Only samples with flag 1 are timed or checked, so
// a case can lead into its hazard with untimed samples.
//   time:  N flagged steps, each between two steady_clock reads; then the same steps timed in
//          batches of B (no clock inside); prints both distributions and the heap allocations
//          counted inside the timed loops.
//   count: N steps (all flags) with no clock, for callgrind; run_bench.py runs it at two N and
//          takes the difference, so start-up and design reading cancel.
//   check: one pass, untimed, with telemetry, state and FP exception flags inspected after every
//          step: is the hazard of the case present, does the replay reproduce u_expected.
// --anchor X sets W0 and V0 to ±X (the subnormal probe: X below DBL_MIN).
#include <algorithm>
#include <cfenv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <new>
#include <sstream>
#include <string>
#include <vector>

#if defined(__x86_64__) || defined(__i386__)
#include <xmmintrin.h>
#define AOFC_BENCH_MXCSR 1
#endif

#include <aofc/aofc.hpp>
#ifndef AOFC_BENCH_MULTI
#define AOFC_BENCH_MULTI 0
#endif
#if AOFC_BENCH_MULTI
#include <aofc/multi_controller.hpp>
#endif
#include <design_file.hpp>

#include "alloc_hook.hpp"  // counting operator new, shared with the C++ tests

namespace {

using Clock = std::chrono::steady_clock;

// Compiler barriers: no work moves across a clock read, and the result of a step is really made.
inline void barrier() { __asm__ __volatile__("" : : : "memory"); }
template <typename X>
inline void keep(X& x) { __asm__ __volatile__("" : "+m"(x) : : "memory"); }

struct Opts {
    std::string mode, design, inputs;
    int n1 = 5, n2 = 5;
    long steps = 1000000, batch = 1000;
    double anchor = 0.0;
    bool has_anchor = false;
};

struct Inputs {
    std::vector<double> y_com, theta, q, u_expected;
    std::vector<unsigned char> flag;
    std::size_t size() const { return y_com.size(); }
};

bool read_inputs(const std::string& path, Inputs& in, std::string& err) {
    std::ifstream f(path);
    if (!f) {
        err = "cannot open " + path;
        return false;
    }
    std::string line;
    while (std::getline(f, line)) {
        if (line.empty() || line[0] == '#') continue;
        // strtod, unlike operator>>, reads "nan" and subnormal numbers.
        double v[5] = {0, 0, 0, 0, NAN};
        const char* p = line.c_str();
        int n = 0;
        for (; n < 5; ++n) {
            char* end = nullptr;
            const double x = std::strtod(p, &end);
            if (end == p) break;
            v[n] = x;
            p = end;
        }
        if (n < 4) {
            err = path + ": bad line: " + line;
            return false;
        }
        in.y_com.push_back(v[0]);
        in.theta.push_back(v[1]);
        in.q.push_back(v[2]);
        in.flag.push_back(v[3] != 0.0 ? 1 : 0);
        in.u_expected.push_back(v[4]);
    }
    if (in.size() == 0 || std::find(in.flag.begin(), in.flag.end(), 1) == in.flag.end()) {
        err = path + ": no flagged samples";
        return false;
    }
    return true;
}

struct Stats {
    double min, p50, p90, p99, p999, p9999, max, mean;
    long n, over_1us, over_10us;
    std::int64_t top[5];
};

// Nearest-rank percentiles of a latency sample in ns (sorts it).
Stats stats_of(std::vector<std::int64_t>& x) {
    std::sort(x.begin(), x.end());
    const std::size_t n = x.size();
    auto at = [&](double q) { return static_cast<double>(x[static_cast<std::size_t>(q * static_cast<double>(n - 1))]); };
    Stats s{};
    s.n = static_cast<long>(n);
    s.min = static_cast<double>(x.front());
    s.p50 = at(0.5);
    s.p90 = at(0.9);
    s.p99 = at(0.99);
    s.p999 = at(0.999);
    s.p9999 = at(0.9999);
    s.max = static_cast<double>(x.back());
    double sum = 0;
    for (std::int64_t v : x) {
        sum += static_cast<double>(v);
        if (v > 1000) ++s.over_1us;
        if (v > 10000) ++s.over_10us;
    }
    s.mean = sum / static_cast<double>(n);
    for (std::size_t i = 0; i < 5; ++i) s.top[i] = i < n ? x[n - 1 - i] : 0;
    return s;
}

void print_stats(const char* name, const Stats& s) {
    std::printf("\"%s\": {\"n\": %ld, \"min\": %.1f, \"p50\": %.1f, \"p90\": %.1f, \"p99\": %.1f, \"p999\": %.1f, "
                "\"p9999\": %.1f, \"max\": %.1f, \"mean\": %.2f, \"over_1us\": %ld, \"over_10us\": %ld, "
                "\"top5\": [%lld, %lld, %lld, %lld, %lld]}",
                name, s.n, s.min, s.p50, s.p90, s.p99, s.p999, s.p9999, s.max, s.mean, s.over_1us, s.over_10us,
                static_cast<long long>(s.top[0]), static_cast<long long>(s.top[1]), static_cast<long long>(s.top[2]),
                static_cast<long long>(s.top[3]), static_cast<long long>(s.top[4]));
}

void print_build() {
#if defined(__clang__)
    const char* compiler = "clang";
#elif defined(__GNUC__)
    const char* compiler = "gcc";
#else
    const char* compiler = "unknown";
#endif
#if defined(__VERSION__)
    const char* version = __VERSION__;
#else
    const char* version = "";
#endif
#if defined(__FMA__)
    const int fma = 1;
#else
    const int fma = 0;
#endif
#if defined(__AVX__)
    const int avx = 1;
#else
    const int avx = 0;
#endif
    std::printf("\"build\": {\"compiler\": \"%s\", \"version\": \"%s\", \"eigen\": \"%d.%d.%d\", \"fma\": %d, \"avx\": %d, "
                "\"optimize\": %d}",
                compiler, version, EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION, fma, avx,
#if defined(__OPTIMIZE__)
                1
#else
                0
#endif
    );
}

template <class T>
struct Bench {
    using S = typename T::Scalar;
    static_assert(T::n_ybar == 1, "the R-50 family: ybar = [q]");
    aofc::Params<T> p;
    aofc::Controller<T> c;
    Inputs in;
    typename T::VecNYB ybar;

    S step(std::size_t i) noexcept {
        ybar(0) = in.q[i];
        return c.step(in.y_com[i], in.theta[i], ybar);
    }
};

void clear_fp_flags() {
    std::feclearexcept(FE_ALL_EXCEPT);
#ifdef AOFC_BENCH_MXCSR
    _mm_setcsr(_mm_getcsr() & ~0x3Fu);
#endif
}

// Denormal-operand flag (x86 only; no <cfenv> name): a subnormal number was read by an SSE op.
bool denormal_operand_flag() {
#ifdef AOFC_BENCH_MXCSR
    return (_mm_getcsr() & 0x2u) != 0;
#else
    return false;
#endif
}

template <typename M>
void scan(const Eigen::MatrixBase<M>& m, long& subnormal) {
    for (Eigen::Index i = 0; i < m.rows(); ++i)
        for (Eigen::Index j = 0; j < m.cols(); ++j)
            if (std::fpclassify(m(i, j)) == FP_SUBNORMAL) ++subnormal;
}

template <class T>
long subnormals_in_state(const aofc::State<T>& s) {
    long n = 0;
    scan(s.x_rm, n);
    scan(s.eta, n);
    scan(s.E_hat, n);
    scan(s.W, n);
    scan(s.V, n);
    scan(s.v_ring, n);
    scan(s.y_ring, n);
    scan(s.u_ring, n);
    if (std::fpclassify(s.u_hat) == FP_SUBNORMAL) ++n;
    if (std::fpclassify(s.u_last) == FP_SUBNORMAL) ++n;
    return n;
}

template <class T>
int cmd_time(const Opts& o, Bench<T>& b) {
    const std::size_t L = b.in.size();
    const std::size_t N = static_cast<std::size_t>(o.steps);
    std::vector<std::int64_t> lat(N), clk(N), batch;
    batch.reserve(N / static_cast<std::size_t>(std::max(1L, o.batch)) + L + 1);
    const long hook_before = aofc_test::allocations();
    {
        std::vector<double> probe(16);  // positive control: the hook must see this one
        keep(probe[0]);
    }
    const bool hook_works = aofc_test::allocations() == hook_before + 1;

    // Clock resolution, bounded above: the smallest difference between two reads that differ.
    std::int64_t resolution = 1 << 30;
    for (int k = 0; k < 1000; ++k) {
        const auto t0 = Clock::now();
        auto t1 = Clock::now();
        while (t1 == t0) t1 = Clock::now();
        resolution = std::min<std::int64_t>(resolution, std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count());
    }
    // Clock overhead: two back-to-back reads, as around a step.
    for (std::size_t k = 0; k < N; ++k) {
        const auto t0 = Clock::now();
        barrier();
        const auto t1 = Clock::now();
        clk[k] = std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count();
    }
    double sink = 0;
    // Warm-up pass: caches, branch predictors, page faults of the controller and the inputs.
    b.c.reset();
    for (std::size_t i = 0; i < L; ++i) sink += b.step(i);

    long rejected = 0;
    const long alloc_before = aofc_test::allocations();
    std::size_t done = 0, i = 0;
    while (done < N) {
        if (i == 0) b.c.reset();
        if (b.in.flag[i]) {
            const auto t0 = Clock::now();
            barrier();
            double u = b.step(i);
            keep(u);
            const auto t1 = Clock::now();
            lat[done++] = std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count();
            sink += u;
        } else {
            sink += b.step(i);
        }
        if (b.c.telemetry().status & aofc::kRejected) ++rejected;
        i = (i + 1) % L;
    }
    // Batches: consecutive flagged steps, B at a time, two clock reads per batch.
    std::size_t bdone = 0;
    while (bdone < N) {
        b.c.reset();
        for (std::size_t k = 0; k < L;) {
            if (!b.in.flag[k]) {
                sink += b.step(k++);
                continue;
            }
            const std::size_t end = std::min(L, k + static_cast<std::size_t>(o.batch));
            std::size_t j = k;
            double u = 0;
            const auto t0 = Clock::now();
            barrier();
            for (; j < end && b.in.flag[j]; ++j) {
                u = b.step(j);
                keep(u);
            }
            const auto t1 = Clock::now();
            sink += u;
            const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count();
            if (j - k == static_cast<std::size_t>(o.batch))  // whole batches only: same clock share
                batch.push_back(static_cast<std::int64_t>(std::llround(10.0 * static_cast<double>(ns) / static_cast<double>(j - k))));
            bdone += j - k;
            k = j;
        }
    }
    const long allocations = aofc_test::allocations() - alloc_before;

    const Stats s = stats_of(lat), sc = stats_of(clk);
    std::printf("{\"mode\": \"time\", \"n1\": %d, \"n2\": %d, \"steps\": %zu, \"cycle\": %zu, ", o.n1, o.n2, N, L);
    print_stats("step_ns", s);
    std::printf(", ");
    print_stats("clock_pair_ns", sc);
    if (!batch.empty()) {
        const Stats sb = stats_of(batch);  // in 0.1 ns
        std::printf(", \"batch\": {\"size\": %ld, \"batches\": %zu, \"min_ns\": %.2f, \"p50_ns\": %.2f, \"p90_ns\": %.2f, \"max_ns\": %.2f}",
                    o.batch, batch.size(), sb.min / 10, sb.p50 / 10, sb.p90 / 10, sb.max / 10);
    }
    std::printf(", \"clock_resolution_ns\": %lld, \"allocations_in_timed_loops\": %ld, \"allocation_hook_works\": %s, "
                "\"rejected_steps\": %ld, \"sizeof_controller\": %zu, \"sink\": %.17g, ",
                static_cast<long long>(resolution), allocations, hook_works ? "true" : "false", rejected, sizeof(b.c), sink);
    print_build();
    std::printf("}\n");
    return 0;
}

template <class T>
int cmd_count(const Opts& o, Bench<T>& b) {
    const std::size_t L = b.in.size();
    double sink = 0;
    for (std::size_t k = 0, i = 0; k < static_cast<std::size_t>(o.steps); ++k) {
        if (i == 0) b.c.reset();
        double u = b.step(i);
        keep(u);
        sink += u;
        i = (i + 1) % L;
    }
    std::printf("{\"mode\": \"count\", \"steps\": %ld, \"sink\": %.17g}\n", o.steps, sink);
    return 0;
}

#if AOFC_BENCH_MULTI
// Three channels of the same design in one MultiController, each replaying the stream from its own
// third of it: the instructions of a three-axis step against count's one channel. Only in bench_multi:
// a second caller of the step changes GCC's inlining of bench_step's single-channel loop.
template <class T>
int cmd_count3(const Opts& o, Bench<T>& b) {
    static aofc::MultiController<T, T, T> mc;
    const aofc::MultiParamCheck chk = mc.init(b.p, b.p, b.p);
    if (chk.result != aofc::Result::kOk) {
        std::fprintf(stderr, "bench_step: init refused: channel %d: %s: %s\n", chk.channel, chk.field, chk.condition);
        return 2;
    }
    const std::size_t L = b.in.size();
    double sink = 0;
    for (std::size_t k = 0, i = 0; k < static_cast<std::size_t>(o.steps); ++k) {
        if (i == 0) mc.reset();
        double y_com[3], y[3], ybar[3], u[3];
        for (std::size_t ch = 0; ch < 3; ++ch) {
            const std::size_t j = (i + ch * L / 3) % L;
            y_com[ch] = b.in.y_com[j];
            y[ch] = b.in.theta[j];
            ybar[ch] = b.in.q[j];
        }
        mc.step(y_com, y, ybar, u);
        keep(u);
        sink += u[0] + u[1] + u[2];
        i = (i + 1) % L;
    }
    std::printf("{\"mode\": \"count3\", \"steps\": %ld, \"sink\": %.17g}\n", o.steps, sink);
    return 0;
}
#endif

template <class T>
int cmd_check(const Opts&, Bench<T>& b) {
    using S = typename T::Scalar;
    const std::size_t L = b.in.size();
    const S pos = b.c.params().act_pos, rate = b.c.params().act_rate_step;
    long n = 0, rejected = 0, guard_acted = 0, at_pos = 0, rate_lim = 0, vh_nonzero = 0;
    long underflow_steps = 0, denormal_steps = 0, state_subnormals = 0, tiny_weight_steps = 0, zero_weight_steps = 0;
    long replay_compared = 0, replay_equal = 0, first_all_zero = -1;
    double replay_max_diff = 0, max_abs_e = 0, max_abs_vh = 0, sum_abs_vh = 0, max_abs_u = 0;
    double max_abs_w = 0, max_abs_v = 0, min_nonzero_weight = INFINITY, first_max_weight = -1;
    std::vector<double> abs_e, abs_vh;
    abs_e.reserve(L);
    abs_vh.reserve(L);
    b.c.reset();
    for (std::size_t i = 0; i < L; ++i) {
        clear_fp_flags();
        barrier();
        double u = b.step(i);
        keep(u);
        const bool uf = std::fetestexcept(FE_UNDERFLOW) != 0;
        const bool de = denormal_operand_flag();
        if (!std::isnan(b.in.u_expected[i])) {
            ++replay_compared;
            if (std::memcmp(&u, &b.in.u_expected[i], sizeof u) == 0) ++replay_equal;
            replay_max_diff = std::max(replay_max_diff, std::fabs(u - b.in.u_expected[i]));
        }
        if (!b.in.flag[i]) continue;
        ++n;
        const auto& t = b.c.telemetry();
        const auto& s = b.c.state();
        if (uf) ++underflow_steps;
        if (de) ++denormal_steps;
        if (t.status & aofc::kRejected) ++rejected;
        else if (t.status != aofc::kOk) ++guard_acted;
        if (std::fabs(t.u_hat) >= pos) ++at_pos;
        if (std::fabs(s.u_hat - t.u_hat) >= rate * (1 - 1e-12)) ++rate_lim;
        if (t.v_h != 0) ++vh_nonzero;
        abs_e.push_back(std::fabs(t.e));
        abs_vh.push_back(std::fabs(t.v_h));
        max_abs_e = std::max(max_abs_e, std::fabs(t.e));
        max_abs_vh = std::max(max_abs_vh, std::fabs(t.v_h));
        sum_abs_vh += std::fabs(t.v_h);
        max_abs_u = std::max(max_abs_u, std::fabs(t.u_cmd));
        state_subnormals += subnormals_in_state(s);
        double mw = 0, mv = 0;
        bool tiny = false;
        for (Eigen::Index j = 0; j < s.W.size(); ++j) {
            const double a = std::fabs(s.W(j));
            mw = std::max(mw, a);
            if (a > 0) min_nonzero_weight = std::min(min_nonzero_weight, a);
            if (a > 0 && a < 1e-90) tiny = true;
        }
        for (Eigen::Index r = 0; r < s.V.rows(); ++r)
            for (Eigen::Index c = 0; c < s.V.cols(); ++c) {
                const double a = std::fabs(s.V(r, c));
                mv = std::max(mv, a);
                if (a > 0) min_nonzero_weight = std::min(min_nonzero_weight, a);
                if (a > 0 && a < 1e-90) tiny = true;
            }
        if (first_max_weight < 0) first_max_weight = std::max(mw, mv);
        max_abs_w = std::max(max_abs_w, mw);
        max_abs_v = std::max(max_abs_v, mv);
        if (tiny) ++tiny_weight_steps;
        if (mw == 0 && mv == 0) {
            ++zero_weight_steps;
            if (first_all_zero < 0) first_all_zero = n;
        }
    }
    auto median = [](std::vector<double>& x) {
        std::sort(x.begin(), x.end());
        return x.empty() ? 0.0 : x[x.size() / 2];
    };
    const double dn = static_cast<double>(std::max(1L, n));
    std::printf("{\"mode\": \"check\", \"flagged_steps\": %ld, \"cycle\": %zu, \"rejected_steps\": %ld, \"guard_acted_steps\": %ld, "
                "\"frac_u_hat_at_position_limit\": %.4f, \"frac_rate_limited\": %.4f, \"frac_v_h_nonzero\": %.4f, "
                "\"median_abs_v_h\": %.6g, \"mean_abs_v_h\": %.6g, \"max_abs_v_h\": %.6g, "
                "\"median_abs_e\": %.6g, \"max_abs_e\": %.6g, \"max_abs_u_cmd\": %.6g, "
                "\"max_abs_W\": %.6g, \"max_abs_V\": %.6g, \"first_step_max_abs_weight\": %.6g, "
                "\"min_nonzero_abs_weight\": %.6g, \"steps_with_weight_below_1e-90\": %ld, "
                "\"steps_with_all_weights_zero\": %ld, \"first_step_all_weights_zero\": %ld, "
                "\"state_subnormal_values\": %ld, \"steps_raising_underflow\": %ld, \"steps_reading_denormal\": %ld, "
                "\"replay_compared\": %ld, \"replay_bit_equal\": %ld, \"replay_max_abs_diff\": %.6g, "
                "\"act_pos\": %.17g, \"act_rate_step\": %.17g}\n",
                n, L, rejected, guard_acted, static_cast<double>(at_pos) / dn, static_cast<double>(rate_lim) / dn,
                static_cast<double>(vh_nonzero) / dn, median(abs_vh), sum_abs_vh / dn, max_abs_vh, median(abs_e),
                max_abs_e, max_abs_u, max_abs_w, max_abs_v, first_max_weight,
                std::isinf(min_nonzero_weight) ? 0.0 : min_nonzero_weight, tiny_weight_steps, zero_weight_steps,
                first_all_zero, state_subnormals, underflow_steps, denormal_steps, replay_compared, replay_equal,
                replay_max_diff, pos, rate);
    return 0;
}

// The design file's filter_order (0 if it has none): a paper design is timed as a flight program
// builds it, with FCAP = 0 (no filter code); the other laws with the default capacity.
int filter_order_of(const std::string& path) {
    std::ifstream f(path);
    std::string line;
    while (std::getline(f, line))
        if (line.rfind("filter_order ", 0) == 0) {
            std::istringstream in(line.substr(13));
            long rows = 0, cols = 0;
            double x = 0;
            if (in >> rows >> cols >> x) return static_cast<int>(x);
        }
    return 0;
}

template <int N1, int N2, int FCAP>
int run_with(const Opts& o) {
    using T = aofc::Traits<3, 0, 1, N1, N2, aofc::kDefaultHcap, aofc::kDefaultDcap, double, FCAP>;
    static Bench<T> b;  // static: large for n2 = 50, and its address is stable
    std::string err = aofc::tools::read_design(o.design, b.p);
    if (err.empty()) read_inputs(o.inputs, b.in, err);
    if (!err.empty()) {
        std::fprintf(stderr, "bench_step: %s\n", err.c_str());
        return 2;
    }
    if (o.has_anchor) {
        for (Eigen::Index i = 0; i < b.p.W0.size(); ++i) b.p.W0(i) = (i % 2 ? -1 : 1) * o.anchor;
        for (Eigen::Index i = 0; i < b.p.V0.rows(); ++i)
            for (Eigen::Index j = 0; j < b.p.V0.cols(); ++j) b.p.V0(i, j) = ((i + j) % 2 ? -1 : 1) * o.anchor;
    }
    const aofc::ParamCheck chk = b.c.init(b.p);
    if (chk.result != aofc::Result::kOk) {
        std::fprintf(stderr, "bench_step: init refused: %s: %s\n", chk.field, chk.condition);
        return 2;
    }
    if (o.mode == "time") return cmd_time(o, b);
    if (o.mode == "count") return cmd_count(o, b);
#if AOFC_BENCH_MULTI
    if (o.mode == "count3") return cmd_count3(o, b);
#endif
    return cmd_check(o, b);
}

template <int N1, int N2>
int run(const Opts& o) {
    if (filter_order_of(o.design) == 0) return run_with<N1, N2, 0>(o);
    if constexpr (N1 == 5 && N2 == 5) return run_with<5, 5, aofc::kDefaultFcap>(o);
    std::fprintf(stderr, "bench_step: a design with a filter (composite, observer) only at n1 = n2 = 5\n");
    return 2;
}

int dispatch(const Opts& o) {
    // Scaling set: n1 in {5, 10} x n2 in {5, 10, 20, 50}; (5, 5) is the R-50 design.
    if (o.n1 == 5) {
        switch (o.n2) {
            case 5: return run<5, 5>(o);
            case 10: return run<5, 10>(o);
            case 20: return run<5, 20>(o);
            case 50: return run<5, 50>(o);
            default: break;
        }
    } else if (o.n1 == 10) {
        switch (o.n2) {
            case 5: return run<10, 5>(o);
            case 10: return run<10, 10>(o);
            case 20: return run<10, 20>(o);
            case 50: return run<10, 50>(o);
            default: break;
        }
    }
    std::fprintf(stderr, "bench_step: no instantiation for n1 = %d, n2 = %d\n", o.n1, o.n2);
    return 2;
}

}  // namespace

int main(int argc, char** argv) {
    Opts o;
    if (argc < 2) {
        std::fprintf(stderr, "usage: %s time|count|check|count3 (bench_multi) --n1 N --n2 N --design FILE --inputs FILE [--steps N] [--batch B] [--anchor X]\n", argv[0]);
        return 2;
    }
    o.mode = argv[1];
    if (o.mode != "time" && o.mode != "count" && !(AOFC_BENCH_MULTI && o.mode == "count3") && o.mode != "check") {
        std::fprintf(stderr, "bench_step: unknown mode %s\n", argv[1]);
        return 2;
    }
    for (int i = 2; i + 1 < argc; i += 2) {
        const std::string k = argv[i], v = argv[i + 1];
        if (k == "--n1") o.n1 = std::atoi(v.c_str());
        else if (k == "--n2") o.n2 = std::atoi(v.c_str());
        else if (k == "--design") o.design = v;
        else if (k == "--inputs") o.inputs = v;
        else if (k == "--steps") o.steps = std::atol(v.c_str());
        else if (k == "--batch") o.batch = std::atol(v.c_str());
        else if (k == "--anchor") {
            o.anchor = std::strtod(v.c_str(), nullptr);
            o.has_anchor = true;
        } else {
            std::fprintf(stderr, "bench_step: unknown option %s\n", k.c_str());
            return 2;
        }
    }
    if (o.design.empty() || o.inputs.empty() || o.steps < 1 || o.batch < 1) {
        std::fprintf(stderr, "bench_step: --design, --inputs needed; --steps, --batch >= 1\n");
        return 2;
    }
    return dispatch(o);
}
