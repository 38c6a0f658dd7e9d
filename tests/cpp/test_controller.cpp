// The real-time contract of aofc::Controller on the paper's R-50 design (written by NumPy/SciPy):
// no heap in step, bad samples rejected with the state untouched, bad parameters refused, float runs.
#include <cfenv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <aofc/aofc.hpp>
#include <design_file.hpp>

#include "alloc_hook.hpp"
#include "check.hpp"

using R50 = aofc::Traits<3, 0, 1, 5, 5>;
using R50f = aofc::Traits<3, 0, 1, 5, 5, 64, 64, float>;

template <class T>
typename T::Scalar drive(aofc::Controller<T>& c, int k) {
    using S = typename T::Scalar;
    const double t = 0.005 * k;
    const S y_com = S(std::fmod(t, 6.0) < 3.0 ? 0.17 : -0.17);
    const S y = S(0.15 * std::sin(3.0 * t));
    typename T::VecNYB ybar;
    ybar(0) = S(0.45 * std::cos(3.0 * t));
    return c.step(y_com, y, ybar);
}

template <class T>
bool same_bits(const aofc::State<T>& a, const aofc::State<T>& b) {
    return std::memcmp(&a, &b, sizeof(a)) == 0;
}

// Where the positive control's vector escapes to: an allocation whose address escapes is kept.
static std::vector<double>* volatile g_escape = nullptr;

static void test_no_heap_in_step(const aofc::Params<R50>& p) {
    static aofc::Controller<R50> c;  // static: the test's own stack and heap stay out of it
    CHECK(c.init(p).result == aofc::Result::kOk);
    const long before_control = aofc_test::allocations();
    {
        std::vector<double> control(16);  // positive control: the hook sees this
        control[0] = 1.0;
        g_escape = &control;  // else clang -O2 may elide the new/delete pair (and the count)
        CHECK(control[0] == 1.0);
    }
    CHECK(aofc_test::allocations() == before_control + 1);
    const long before = aofc_test::allocations();
    double sum = 0.0;
    for (int k = 0; k < 100000; ++k) sum += drive(c, k);
    CHECK(aofc_test::allocations() == before);
    CHECK(std::isfinite(sum));
    CHECK(c.telemetry().status == aofc::kOk);
    std::printf("allocations in 100000 steps: %ld\n", aofc_test::allocations() - before);
}

static void test_bad_samples(const aofc::Params<R50>& p) {
    static aofc::Controller<R50> c;
    CHECK(c.init(p).result == aofc::Result::kOk);
    double last = 0.0;
    for (int k = 0; k < 500; ++k) last = drive(c, k);
    static aofc::State<R50> before;
    before = c.state();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    R50::VecNYB ok_ybar, bad_ybar;
    ok_ybar(0) = 0.0;
    bad_ybar(0) = -inf;
    CHECK(c.step(nan, 0.0, ok_ybar) == last);
    CHECK(c.telemetry().status == aofc::kBadYCom);
    CHECK(c.step(0.1, inf, ok_ybar) == last);
    CHECK(c.telemetry().status == aofc::kBadY);
    CHECK(c.step(0.1, 0.0, bad_ybar) == last);
    CHECK(c.telemetry().status == aofc::kBadYbar);
    CHECK(c.step(nan, nan, bad_ybar) == last);
    CHECK(c.telemetry().status == (aofc::kBadYCom | aofc::kBadY | aofc::kBadYbar));
    CHECK(same_bits(before, c.state()));
    // Beyond the configured bound: rejected as absurd.
    CHECK(c.step(0.1, 4.0, ok_ybar) == last);
    CHECK(c.telemetry().status == aofc::kRangeY);
    CHECK(same_bits(before, c.state()));
    {
        // With no bound, a huge finite output overflows inside the step: the internal guard.
        static aofc::Controller<R50> unbounded;
        aofc::Params<R50> q = p;
        q.y_max = std::numeric_limits<double>::infinity();
        CHECK(unbounded.init(q).result == aofc::Result::kOk);
        for (int k = 0; k < 500; ++k) drive(unbounded, k);
        static aofc::State<R50> b2;
        b2 = unbounded.state();
        const double l2 = unbounded.telemetry().u_cmd;
        CHECK(unbounded.step(0.1, 1e308, ok_ybar) == l2);
        CHECK(unbounded.telemetry().status == aofc::kNonFiniteInternal);
        CHECK(same_bits(b2, unbounded.state()));
    }
    // And the next valid sample goes on as if nothing had arrived.
    static aofc::Controller<R50> twin;
    CHECK(twin.init(p).result == aofc::Result::kOk);
    for (int k = 0; k < 500; ++k) drive(twin, k);
    const double a = drive(c, 500), b = drive(twin, 500);
    CHECK(std::memcmp(&a, &b, sizeof a) == 0);
    CHECK(same_bits(c.state(), twin.state()));
}

static void test_bad_params(const aofc::Params<R50>& good) {
    static aofc::Controller<R50> c;
    aofc::Params<R50> p = good;
    p.Phi_rm(1, 2) = std::numeric_limits<double>::quiet_NaN();
    aofc::ParamCheck r = c.init(p);
    CHECK(r.result == aofc::Result::kNonFinite);
    CHECK(r.field != nullptr && std::string(r.field) == "Phi_rm");
    CHECK(!c.ready());
    R50::VecNYB yb;
    yb(0) = 0.0;
    CHECK(c.step(0.1, 0.0, yb) == 0.0);
    CHECK(c.telemetry().status == aofc::kNotInitialised);
    p = good;
    p.act_delay = R50::dcap + 1;
    r = c.init(p);
    CHECK(r.result == aofc::Result::kCapacity && std::string(r.field) == "act_delay");
    p = good;
    p.nn_spacing = 1 << 30;
    r = c.init(p);
    CHECK(r.result == aofc::Result::kCapacity && std::string(r.field) == "nn_spacing");
    p = good;
    p.act_pos = -1.0;
    r = c.init(p);
    CHECK(r.result == aofc::Result::kOutOfRange && std::string(r.field) == "act_pos");
    CHECK(c.init(good).result == aofc::Result::kOk);
}

// The filter's fields beyond filter_order are never read and init zeroes them: NaN there (Eigen
// leaves them uninitialised) changes nothing; NaN in the part in use is refused; a paper-only
// instantiation (FCAP = 0) has no filter at all, and refuses an order it has no room for.
static void test_filter_fields(const aofc::Params<R50>& good) {
    static aofc::Controller<R50> c, plain;
    static aofc::Params<R50> p;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    CHECK(good.filter_order == 0 && good.adaptation == 0);
    p = good;
    p.Phi_h.setConstant(nan);
    p.Gamma_h.setConstant(nan);
    p.c_h.setConstant(nan);
    p.d_h.setConstant(nan);
    p.Phi_F.setConstant(nan);
    p.Gamma_F.setConstant(nan);
    p.c_F.setConstant(nan);
    CHECK(c.init(p).result == aofc::Result::kOk);
    CHECK(plain.init(good).result == aofc::Result::kOk);
    CHECK(c.params().Phi_h.isZero(0.0) && c.params().Gamma_h.isZero(0.0) && c.params().c_F.isZero(0.0));
    for (int k = 0; k < 500; ++k) CHECK(drive(c, k) == drive(plain, k));
    CHECK(same_bits(c.state(), plain.state()));
    // One filter state in use: its NaN is refused, naming the field; the padding still is not read.
    p.filter_order = 1;
    aofc::ParamCheck r = c.init(p);
    CHECK(r.result == aofc::Result::kNonFinite && std::string(r.field) == "Phi_h");
    p.Phi_h(0, 0) = 0.5;
    p.Gamma_h.row(0).setZero();
    p.c_h(0) = 1.0;
    p.d_h.setZero();
    p.Phi_F(0, 0) = 0.5;
    p.Gamma_F(0) = 0.5;
    p.c_F(0) = 1.0;
    CHECK(c.init(p).result == aofc::Result::kOk);
    p.adaptation = 3;
    r = c.init(p);
    CHECK(r.result == aofc::Result::kOutOfRange && std::string(r.field) == "adaptation");
    p.adaptation = 1;
    p.filter_order = R50::fcap + 1;
    r = c.init(p);
    CHECK(r.result == aofc::Result::kCapacity && std::string(r.field) == "filter_order");
    // FCAP = 0: the filter's fields are no storage at all, and an order above 0 does not fit.
    using Paper = aofc::Traits<3, 0, 1, 5, 5, 64, 64, double, 0>;
    static_assert(sizeof(aofc::Params<Paper>) < sizeof(aofc::Params<R50>), "no filter storage with FCAP = 0");
    static_assert(sizeof(aofc::State<Paper>) + sizeof(R50::VecF) + sizeof(R50::MatFW) == sizeof(aofc::State<R50>),
                  "the filter's states only with FCAP > 0");
    static aofc::Controller<Paper> none;
    static aofc::Params<Paper> q;
#define COPY_CORE(name, kind, type, shape, doc) q.name = good.name;
    AOFC_PARAMS_CORE(COPY_CORE)
#undef COPY_CORE
    CHECK(none.init(q).result == aofc::Result::kOk);
    plain.reset();
    for (int k = 0; k < 500; ++k) CHECK(drive(none, k) == drive(plain, k));
    q.filter_order = 1;
    r = none.init(q);
    CHECK(r.result == aofc::Result::kCapacity && std::string(r.field) == "filter_order");
}

static void test_float(const std::string& path, const aofc::Params<R50>& pd) {
    static aofc::Params<R50f> pf;
    CHECK(aofc::tools::read_design(path, pf).empty());
    static aofc::Controller<R50f> cf;
    static aofc::Controller<R50> cd;
    CHECK(cf.init(pf).result == aofc::Result::kOk);
    CHECK(cd.init(pd).result == aofc::Result::kOk);
    double worst = 0.0, scale = 0.0;
    for (int k = 0; k < 20000; ++k) {
        const double uf = static_cast<double>(drive(cf, k));
        const double ud = drive(cd, k);
        worst = std::fmax(worst, std::fabs(uf - ud));
        scale = std::fmax(scale, std::fabs(ud));
    }
    std::printf("float vs double: max |du| %.3g of max |u| %.3g\n", worst, scale);
    CHECK(cf.telemetry().status == aofc::kOk);
    CHECK(worst < 1e-6 && scale > 0.5);  // as the README says: within 1e-6 of double
}

// Raw bits of an entry (an empty Eigen matrix has no data to compare).
template <typename M>
bool same_entry(const M& a, const M& b) {
    return a.size() == 0 || std::memcmp(a.data(), b.data(), sizeof(typename M::Scalar) * static_cast<std::size_t>(a.size())) == 0;
}
bool same_entry(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

template <class T>
bool same_checkpoint(const aofc::Checkpoint<T>& a, const aofc::Checkpoint<T>& b) {
    bool ok = a.nn_spacing == b.nn_spacing && a.act_delay == b.act_delay;
#define AOFC_SAME(name, type, shape, doc) ok = ok && same_entry(a.name, b.name);
    AOFC_CHECKPOINT(AOFC_SAME)
#undef AOFC_SAME
    return ok;
}

// Checkpoints: refused under another nn_spacing or actuator delay, refused beyond state_bounds
// naming the field, and a state that step cannot go on from ends in the safe state.
static void test_checkpoints(const aofc::Params<R50>& good) {
    static aofc::Controller<R50> c, other;
    CHECK(c.init(good).result == aofc::Result::kOk);
    for (int k = 0; k < 300; ++k) drive(c, k);
    static aofc::Checkpoint<R50> saved, cp;
    saved = c.checkpoint();
    CHECK(c.set_state(saved).result == aofc::Result::kOk && same_checkpoint(c.checkpoint(), saved));
    aofc::Params<R50> p = good;
    p.nn_spacing = good.nn_spacing + 1;
    CHECK(other.init(p).result == aofc::Result::kOk);
    aofc::ParamCheck r = other.set_state(saved);
    CHECK(r.result == aofc::Result::kMismatch && std::string(r.field) == "nn_spacing");
    p = good;
    p.act_delay = good.act_delay + 1;
    CHECK(other.init(p).result == aofc::Result::kOk);
    r = other.set_state(saved);
    CHECK(r.result == aofc::Result::kMismatch && std::string(r.field) == "act_delay");
    static aofc::Controller<R50> fresh;
    CHECK(fresh.set_state(saved).result == aofc::Result::kNotInitialised);

    // Exactly at a bound accepted, one ulp beyond refused, nothing changed.
    const aofc::StateBounds<double> b = c.bounds();
    cp = saved;
    cp.E_hat(1) = b.E_hat;
    CHECK(c.set_state(cp).result == aofc::Result::kOk);
    cp.E_hat(1) = std::nextafter(b.E_hat, 1e300);
    CHECK(c.set_state(saved).result == aofc::Result::kOk);
    r = c.set_state(cp);
    CHECK(r.result == aofc::Result::kOutOfRange && std::string(r.field) == "E_hat");
    CHECK(same_checkpoint(c.checkpoint(), saved));
    for (double big : {1e304, 1e306, 1e308}) {
        cp = saved;
        cp.x_rm(0) = big;
        r = c.set_state(cp);
        CHECK(r.result == aofc::Result::kOutOfRange && std::string(r.field) == "x_rm");
    }
    cp = saved;
    cp.nn_on = 0.5;
    r = c.set_state(cp);
    CHECK(r.result == aofc::Result::kOutOfRange && std::string(r.field) == "nn_on");

    // A checkpoint at the bound of x_rm: its next state would leave the bounds, so kRecoverAfter - 1
    // rejections, then the sample computed from the safe state.
    p = good;
    static aofc::Controller<R50> u;
    CHECK(u.init(p).result == aofc::Result::kOk);
    cp = u.checkpoint();
    cp.x_rm.setConstant(-u.bounds().x_rm);
    CHECK(u.set_state(cp).result == aofc::Result::kOk);
    R50::VecNYB yb;
    yb(0) = 0.02;
    for (int k = 1; k < aofc::kRecoverAfter; ++k) {
        u.step(0.1, 0.01, yb);
        CHECK(u.telemetry().status == aofc::kNonFiniteInternal);
        CHECK(u.internal_rejections() == k);
    }
    const double cmd = u.step(0.1, 0.01, yb);
    CHECK(u.telemetry().status == aofc::kRecovered && std::isfinite(cmd));
    CHECK(!u.state().nn_on && u.state().nn_gain == 0.0 && u.internal_rejections() == 0);
    for (int i = 0; i < R50::n2 + 1; ++i) CHECK(u.state().W(i) == aofc::linalg::flush(p.W0(i)));
}

// nn::update_V's norm bound, Σ|x| in any order (linalg::norm_clearly_inside): whenever it
// says inside, the ordered norm is within the bound; far inside it says inside; never for a value
// that is not finite.
template <typename S>
static void test_norm_clearly_inside() {
    std::srand(11);
    int inside = 0, undecided = 0;
    constexpr int n = 40;
    for (int trial = 0; trial < 20000; ++trial) {
        Eigen::Matrix<S, 8, 5, Eigen::RowMajor> x;
        for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = S(std::rand() % 2001 - 1000) / S(7);
        if (trial % 4 == 0) x.setZero(), x(trial % 8, trial % 5) = S(std::rand() % 1000 + 1);  // 1-norm = 2-norm
        S l1[2] = {S(0), S(0)};  // two partial sums, as the lanes
        for (int i = 0; i < n; ++i) l1[i % 2] = l1[i % 2] + std::abs(x.data()[i]);
        const S sum = l1[0] + l1[1];
        const S norm = aofc::linalg::frobenius(x);
        const double rel = std::ldexp(1.0, -(trial % 48));
        const S bound = S(double(trial % 8 < 4 ? norm : sum) * (1.0 + (trial % 2 ? rel : -rel)));
        if (aofc::linalg::norm_clearly_inside(sum, bound)) {
            ++inside;
            CHECK(aofc::linalg::frobenius(x) <= bound);
        } else {
            ++undecided;
        }
        CHECK(aofc::linalg::norm_clearly_inside(sum, S(2) * sum));
        CHECK(!aofc::linalg::norm_clearly_inside(std::numeric_limits<S>::quiet_NaN(), S(1e30)));
        CHECK(!aofc::linalg::norm_clearly_inside(std::numeric_limits<S>::infinity(), S(1e30)));
    }
    std::printf("norm_clearly_inside: %d inside, %d undecided\n", inside, undecided);
    CHECK(inside > 500 && undecided > 500);  // both outcomes seen (float: 834 of 20000)
}

// The commit's lane helpers against the element-by-element ones, bit for bit: flush_project_copy
// and flush_project_in_place against flush_project_into (scaled or not, tiny values, a NaN), the
// fixed-size flush_into and the generic one, zero_sum_any == 0 exactly when zero_sum == 0. Odd and
// even sizes (W has n2 + 1), and V's row-major shape.
template <typename S, int N, int C = 1>
static void test_commit_lanes() {
    using V = Eigen::Matrix<S, N / C, C, (C == 1 ? Eigen::ColMajor : Eigen::RowMajor) | Eigen::DontAlign>;
    const S tiny = aofc::linalg::tiny<S>();
    const S specials[] = {S(0), -S(0), tiny, -tiny, tiny / S(2), -tiny * S(0.75), S(1e-35),
                          std::numeric_limits<S>::denorm_min(), std::numeric_limits<S>::quiet_NaN(),
                          std::numeric_limits<S>::infinity(), -std::numeric_limits<S>::infinity()};
    std::srand(5 + N);
    int projected = 0, kept = 0, not_finite = 0;
    for (int trial = 0; trial < 20000; ++trial) {
        V x;
        for (int i = 0; i < N; ++i) x.data()[i] = S(std::rand() % 2001 - 1000) / S(97);
        const int n_special = trial % 3;  // up to two special values
        for (int k = 0; k < n_special; ++k) x.data()[std::rand() % N] = specials[std::rand() % 11];
        const S norm = aofc::linalg::frobenius(x);
        const double rel = std::ldexp(1.0, -(trial % 40));
        const S bound = std::isfinite(double(norm)) && norm > S(0) ? S(double(norm) * (1.0 + (trial % 2 ? rel : -rel)))
                                                                   : S(1 + trial % 7);
        V a, b;
        a.setConstant(S(3));
        b.setConstant(S(5));
        const bool pa = aofc::linalg::flush_project_copy(x, a, bound);
        const bool pb = aofc::linalg::flush_project_into(x, b, bound);
        CHECK(pa == pb);
        CHECK(std::memcmp(a.data(), b.data(), sizeof(S) * N) == 0);
        bool some_tiny = false;  // as nn::update_V says it: some |x| < tiny (NaN aside)
        for (int i = 0; i < N; ++i) some_tiny = some_tiny || std::abs(x.data()[i]) < tiny;
        V c = x;
        const bool pc = aofc::linalg::flush_project_in_place(c, bound, some_tiny || trial % 5 == 0);
        CHECK(pc == pb);
        CHECK(std::memcmp(c.data(), b.data(), sizeof(S) * N) == 0);
        (pa ? projected : kept)++;
        aofc::linalg::flush_into(x, a);  // the fixed-size lanes overload
        b = x;
        aofc::linalg::flush_into(x.block(0, 0, N / C, C), b);  // an expression: the element-by-element one
        CHECK(std::memcmp(a.data(), b.data(), sizeof(S) * N) == 0);
        const bool fin = aofc::linalg::zero_sum(x) == S(0);
        CHECK((aofc::linalg::zero_sum_any(x) == S(0)) == fin);
        not_finite += fin ? 0 : 1;
    }
    std::printf("commit lanes, n = %d: %d projected, %d kept, %d not finite\n", N, projected, kept, not_finite);
    CHECK(projected > 1000 && kept > 1000 && not_finite > 500);
}

// nn::update_V_squares (the commit near V_max) against nn::update_V followed by the ordered sum of
// squares flush_project_in_place makes: the same V, tiny flag and that sum, bit for bit (Σ|x| to
// rounding);
// V, V0, μ and s random with tiny, subnormal and zero entries.
static void test_update_V_squares(const aofc::Params<R50>& p0) {
#if AOFC_LANES
    static aofc::Params<R50> p;
    p = p0;
    const double specials[] = {0.0, -0.0, 1e-100, -1e-100, 5e-101, 1e-160, -1e-200, 4.9e-324};
    std::srand(11);
    const auto r = [] { return double(std::rand() % 2001 - 1000) / 977.0; };
    int tiny_seen = 0;
    for (int trial = 0; trial < 20000; ++trial) {
        R50::MatV V;
        R50::VecMu mu;
        R50::VecN2 sv;
        for (Eigen::Index i = 0; i < V.size(); ++i) V.data()[i] = r(), p.V0.data()[i] = trial % 2 ? r() : 0.0;
        for (int i = 0; i < R50::n_mu; ++i) mu(i) = r(), p.lambda_V(i) = 0.9 + 0.1 * std::fabs(r()), p.g_V(i) = r();
        for (int j = 0; j < R50::n2; ++j) sv(j) = r() * (trial % 3 ? 1.0 : 1e-90);
        for (int k = 0; k < trial % 4; ++k) V.data()[std::rand() % V.size()] = specials[std::rand() % 8];
        if (trial % 7 == 0) sv(std::rand() % R50::n2) = 0.0;
        if (trial % 5 == 0) {  // a column's new values tiny: s_j = 0 and V = V0 = ±1e-101 there
            const int j = std::rand() % R50::n2, i = std::rand() % R50::n_mu;
            sv(j) = 0.0;
            V(i, j) = p.V0(i, j) = trial % 2 ? 1e-101 : -3e-101;
        }
        R50::MatV a = V, b = V;
        aofc::nn::VRows<R50> rows;
        aofc::nn::pack_v_rows(p, rows);
        const auto ua = aofc::nn::update_V_squares(p, rows, a, mu, sv);
        const auto ub = aofc::nn::update_V(p, rows, b, mu, sv);
        double sq = 0.0;
        for (int i = 0; i < R50::n_mu; ++i)
            for (int j = 0; j < R50::n2; ++j) sq = sq + b(i, j) * b(i, j);
        CHECK(std::memcmp(a.data(), b.data(), sizeof(double) * R50::MatV::SizeAtCompileTime) == 0);
        // Σ|x| in another order (any order will do: a bound for norm_clearly_inside, whose margin
        // makes the outcome the same either way): within rounding of update_V's, and above ‖V‖.
        CHECK(std::fabs(ua.norm_bound - ub.norm_bound) <= 1e-13 * ub.norm_bound && ua.norm_bound >= std::sqrt(sq));
        CHECK(ua.maybe_tiny == ub.maybe_tiny);
        CHECK(std::memcmp(&ua.sq, &sq, sizeof(double)) == 0);
        tiny_seen += ua.maybe_tiny ? 1 : 0;
    }
    std::printf("update_V_squares: 20000 cases, %d with a tiny value\n", tiny_seen);
    CHECK(tiny_seen > 1000);
#else
    (void)p0;
#endif
}

// The weight laws with every anchor +0 (nn::sigma_law_zero for W, sigma_law_zero_flushed for V,
// what Controller::init picks then) against the general form: the same raw bits for W, s, and V as
// committed (update_V_flush_project: flushed, maybe projected), over operands with
// ±0, ±Inf, NaN, tiny, subnormal and huge entries and λ, g in {0, -0, 1} among others (two NaNs
// may differ in payload: neither commits). Counts the values where the form's + 0 decides the sign.
static void test_zero_anchor_laws(const aofc::Params<R50>& p0) {
#if AOFC_LANES
    static aofc::Params<R50> p;
    p = p0;
    p.W0.setZero();
    p.V0.setZero();
    const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
    const double specials[] = {0.0, -0.0, 0.0, -0.0, 1e-100, -1e-101, 4.9e-324, -2e-310, 1e300, -1e308, inf, -inf, nan, 1.0};
    constexpr int n_special = int(sizeof specials / sizeof specials[0]);
    std::srand(23);
    const auto r = [&] { return std::rand() % 4 == 0 ? specials[std::rand() % n_special] : double(std::rand() % 2001 - 1000) / 977.0; };
    const auto same = [](const double* a, const double* b, int n) {
        for (int i = 0; i < n; ++i)
            if (!(std::isnan(a[i]) && std::isnan(b[i])) && std::memcmp(a + i, b + i, sizeof(double)) != 0) return false;
        return true;
    };
    int sign_decided = 0, projected = 0, w_committed = 0;
    for (int trial = 0; trial < 20000; ++trial) {
        R50::MatV V;
        R50::VecMu mu;
        R50::VecN2 sv;
        R50::VecW W;
        R50::VecNE E_hat;
        aofc::nn::Forward<R50> f;
        for (Eigen::Index i = 0; i < V.size(); ++i) V.data()[i] = r();
        for (int i = 0; i < R50::n_mu; ++i) mu(i) = r(), p.lambda_V(i) = r(), p.g_V(i) = r();
        for (int j = 0; j < R50::n2; ++j) sv(j) = r(), f.z(j) = r(), f.sig(j) = r();
        for (int j = 0; j < R50::n_w; ++j) W(j) = r(), p.lambda_W(j) = r(), p.g_W(j) = r();
        for (int j = 0; j < R50::n_e; ++j) E_hat(j) = trial % 3 ? r() : 0.0;
        aofc::nn::VRows<R50> rows;
        aofc::nn::pack_v_rows(p, rows);
        // V through the commit (its -0 values, without the + 0, are flushed to +0 there)
        R50::MatV a = V, b = V;
        bool near_a = false, near_b = false;
        const bool pa = aofc::nn::update_V_flush_project<R50, true>(p, rows, a, mu, sv, near_a);
        const bool pb = aofc::nn::update_V_flush_project<R50, false>(p, rows, b, mu, sv, near_b);
        CHECK(same(a.data(), b.data(), int(V.size())) && pa == pb && near_a == near_b);
        projected += pa ? 1 : 0;
        R50::VecW Wa, Wb;
        R50::VecN2 sa, sb;
        aofc::nn::update_W<R50, true>(p, W, f, E_hat, Wa, sa);
        aofc::nn::update_W<R50, false>(p, W, f, E_hat, Wb, sb);
        CHECK(same(Wa.data(), Wb.data(), R50::n_w) && same(sa.data(), sb.data(), R50::n2));
        // W without the + 0 (no composite law): the same finite test and, through the commit, bits
        R50::VecW Wc, da, dc;
        R50::VecN2 sc;
        aofc::nn::update_W<R50, true, true>(p, W, f, E_hat, Wc, sc);
        CHECK(same(sc.data(), sb.data(), R50::n2));
        CHECK((aofc::linalg::zero_sum_any(Wc) == 0.0) == (aofc::linalg::zero_sum_any(Wb) == 0.0));
        if (aofc::linalg::zero_sum_any(Wb) == 0.0) {  // only finite W commits
            const bool qa = aofc::linalg::flush_project_copy(Wb, da, p.W_max), qc = aofc::linalg::flush_project_copy(Wc, dc, p.W_max);
            CHECK(qa == qc && same(da.data(), dc.data(), R50::n_w));
            w_committed++;
        }
        for (int i = 0; i < R50::n_mu; ++i)
            for (int j = 0; j < R50::n2; ++j) {
                const double d = p.lambda_V(i) * V(i, j) - p.g_V(i) * (mu(i) * sv(j));
                sign_decided += d == 0.0 && std::signbit(d) ? 1 : 0;
            }
    }
    std::printf("zero-anchor laws: 20000 cases, %d V values whose sign the + 0 or the flush decides, %d projected, "
                "%d W committed\n", sign_decided, projected, w_committed);
    CHECK(sign_decided > 100 && projected > 100 && w_committed > 1000);
#else
    (void)p0;
#endif
}

// The step's forms of the linear blocks (linear_rows: their rows packed two to a vector) against
// the blocks' scalar functions: the same raw bits for y_RM^(r), v_RM, C_e x_RM, the reference
// model's and the observer's updates and Êᵀ P B̄,
// over operands with ±0, tiny, huge and ±Inf entries (each row's sum in column order).
static void test_linear_rows(const aofc::Params<R50>& p0) {
#if AOFC_LANES
    static aofc::Params<R50> p;
    p = p0;
    const double inf = std::numeric_limits<double>::infinity();
    const double specials[] = {0.0, -0.0, 1e-100, -1e-300, 1e300, -1e308, inf, 1.0};
    std::srand(29);
    const auto r = [&] { return std::rand() % 5 == 0 ? specials[std::rand() % 8] : double(std::rand() % 2001 - 1000) / 977.0; };
    const auto same = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0 || (std::isnan(a) && std::isnan(b)); };
    static aofc::linear_rows::Rows<R50> L;
    int zero_sums = 0;
    for (int trial = 0; trial < 20000; ++trial) {
        for (int j = 0; j < R50::r; ++j) {
            p.rm_a(j) = r(), p.a(j) = r();
            for (int i = 0; i < R50::n_m; ++i) p.C_e(i, j) = r();
            for (int i = 0; i < R50::r; ++i) p.Phi_rm(i, j) = r();
        }
        for (int j = 0; j < R50::n_e; ++j) {
            p.PB(j) = r();
            for (int i = 0; i < R50::n_e; ++i) p.Phi_o(i, j) = r();
        }
        for (int j = 0; j < R50::n_z; ++j)
            for (int i = 0; i < R50::n_e; ++i) p.Gamma_o(i, j) = r();
        for (int j = 0; j < 2; ++j)
            for (int i = 0; i < R50::r; ++i) p.Gamma_rm(i, j) = r();
        aofc::linear_rows::pack(p, L);
        R50::VecR x;
        R50::VecNE E;
        R50::VecNM e_m;
        R50::VecNC eta;
        for (int j = 0; j < R50::r; ++j) x(j) = trial % 3 ? r() : -0.0;
        for (int j = 0; j < R50::n_e; ++j) E(j) = r();
        for (int j = 0; j < R50::n_m; ++j) e_m(j) = r();
        const double y_com = r(), v_h = r();
        double y_rm_r = 0.0, v_rm = 0.0;
        R50::VecNM xs;
        aofc::reference_model::outputs(p, L, x, y_com, y_rm_r, v_rm, xs);
        const double d = aofc::reference_model::derivative(p, x, y_com);
        CHECK(same(y_rm_r, d) && same(v_rm, aofc::reference_model::v_rm(p, x, d)));
        R50::VecNM ce;
        R50::VecR ph;
        aofc::linalg::matvec(p.C_e, x, ce);
        aofc::linalg::matvec(p.Phi_rm, x, ph);
        for (int i = 0; i < R50::n_m; ++i) CHECK(same(xs(i), ce(i)));
        R50::VecR xa, xb;
        aofc::reference_model::update(p, L, x, y_com, v_h, xa);
        aofc::reference_model::update(p, x, y_com, v_h, xb);
        for (int i = 0; i < R50::r; ++i) CHECK(same(xa(i), xb(i)));
        aofc::observer::Sums<R50> es;
        aofc::observer::sums(L, E, es);
        CHECK(same(es.PB(), aofc::linalg::dot(E, p.PB)));
        R50::VecNE a, b;
        aofc::observer::update(p, L, es, e_m, eta, a);
        aofc::observer::update(p, E, e_m, eta, b);
        for (int i = 0; i < R50::n_e; ++i) CHECK(same(a(i), b(i)));
        for (int i = 0; i < R50::r; ++i) zero_sums += ph(i) == 0.0 ? 1 : 0;  // where the sum's 0 start decides the sign
    }
    std::printf("linear rows: 20000 cases, %d zero sums of Φ_rm x_RM\n", zero_sums);
    CHECK(zero_sums > 100);
#else
    (void)p0;
#endif
}

// nn::update_V_finite against the values update_V writes: true exactly when every one is finite,
// for s across the scales where the bound on Σ|s| (v_finite_s_bound) decides and where it leaves
// the decision to the exact test (with ±Inf and NaN entries too).
static void test_update_V_finite(const aofc::Params<R50>& p0) {
    static aofc::Params<R50> p;
    p = p0;
    p.V_max = 1e3;
    const double bound = aofc::nn::v_finite_s_bound(p, aofc::nn::v_law_bound(p, 1e6));
    std::srand(31);
    const auto r = [] { return double(std::rand() % 2001 - 1000) / 1000.0; };
    int fast = 0, exact_finite = 0, not_finite = 0;
    for (int trial = 0; trial < 20000; ++trial) {
        R50::MatV V;
        R50::VecMu mu;
        R50::VecN2 sv;
        for (Eigen::Index i = 0; i < V.size(); ++i) V.data()[i] = 10.0 * r();
        for (int i = 0; i < R50::n_mu; ++i) mu(i) = 1e6 * r();
        const double scale = std::pow(10.0, 280 + trial % 40);  // around the bound and the overflow
        for (int j = 0; j < R50::n2; ++j) sv(j) = scale * r();
        if (trial % 17 == 0) sv(std::rand() % R50::n2) = std::numeric_limits<double>::infinity();
        if (trial % 19 == 0) sv(std::rand() % R50::n2) = std::numeric_limits<double>::quiet_NaN();
        R50::MatV W = V;
        (void)aofc::nn::update_V(p, W, mu, sv);
        bool all = true;
        for (Eigen::Index i = 0; i < W.size(); ++i) all = all && std::isfinite(W.data()[i]);
        CHECK(aofc::nn::update_V_finite(p, V, mu, sv, bound) == all);
        double s_sum = 0.0;
        for (int j = 0; j < R50::n2; ++j) s_sum += std::abs(sv(j));
        fast += s_sum < bound ? 1 : 0;
        exact_finite += !(s_sum < bound) && all ? 1 : 0;
        not_finite += all ? 0 : 1;
    }
    std::printf("update_V_finite: 20000 cases, %d by the bound, %d finite by the exact test, %d not finite\n", fast,
                exact_finite, not_finite);
    CHECK(fast > 1000 && exact_finite > 1000 && not_finite > 1000);
}

// Where the NN's weights decay through tiny() to 0 (a taught NN, then zero input), no step does
// arithmetic on subnormal numbers (FE_UNDERFLOW, raised by a subnormal or underflowed result):
// the vector code's norm bound and exp keep them out (nn.hpp, exp.hpp). Only where there are lanes
// (the scalar code squares the weights in order, as the reference does). With anchor != 0, W0 and
// V0 are ±anchor, subnormal: init takes them as 0 (each weight law reads them on every step).
static void test_no_underflow_in_decay(const aofc::Params<R50>& p0, double anchor) {
#if AOFC_LANES && defined(FE_UNDERFLOW)
    static aofc::Params<R50> p;
    p = p0;
    if (anchor != 0.0) {
        for (Eigen::Index i = 0; i < p.W0.size(); ++i) p.W0.data()[i] = i % 2 ? -anchor : anchor;
        for (Eigen::Index i = 0; i < p.V0.size(); ++i) p.V0.data()[i] = i % 3 ? anchor : -anchor;
    }
    static aofc::Controller<R50> c;
    CHECK(c.init(p).result == aofc::Result::kOk);
    c.engage(true);
    typename R50::VecNYB yb;
    yb(0) = 0.0;
    for (int k = 0; k < 2000; ++k) c.step(0.1 * std::sin(0.01 * k), 0.0, yb);  // teach: e far from 0
    double first = 0.0;
    for (int i = 0; i < R50::n_w; ++i) first = std::fmax(first, std::fabs(c.state().W(i)));
    int underflow_steps = 0, tiny_steps = 0, zero_from = -1;
    for (int k = 0; k < 20000; ++k) {
        std::feclearexcept(FE_ALL_EXCEPT);
        c.step(0.0, 0.0, yb);
        if (std::fetestexcept(FE_UNDERFLOW)) ++underflow_steps;
        double mx = 0.0, mn = INFINITY;
        const auto& s = c.state();
        for (int i = 0; i < R50::n_w; ++i) mx = std::fmax(mx, std::fabs(s.W(i))), mn = s.W(i) != 0.0 ? std::fmin(mn, std::fabs(s.W(i))) : mn;
        for (Eigen::Index i = 0; i < s.V.size(); ++i)
            mx = std::fmax(mx, std::fabs(s.V.data()[i])), mn = s.V.data()[i] != 0.0 ? std::fmin(mn, std::fabs(s.V.data()[i])) : mn;
        if (mn < 1e-90) ++tiny_steps;
        if (mx == 0.0 && zero_from < 0) zero_from = k;
    }
    std::printf("decay, anchors %g: max |weight| %.3g taught; %d steps with a weight below 1e-90; all 0 from "
                "step %d; %d steps raised underflow\n", anchor, first, tiny_steps, zero_from, underflow_steps);
    CHECK(first > 1e-3 && tiny_steps > 100 && zero_from > 0);  // the hazard was there
    CHECK(underflow_steps == 0);
#else
    (void)p0;
    (void)anchor;
#endif
}

// A restored state with every entry near one scale s (1e-100 ... 1e-70: x_rm, Ê, W, V and the
// histories, mixed signs), 200 inputs of that size, then zero input: products of three such values
// reach 1e-300, close to the subnormal range, yet with the R-50 design no step raises underflow
// (each value the step stores below 1e-100 is +0, so the products do not go on shrinking).
static void test_no_underflow_from_tiny_state(const aofc::Params<R50>& p) {
#if AOFC_LANES && defined(FE_UNDERFLOW)
    static aofc::Controller<R50> c;
    CHECK(c.init(p).result == aofc::Result::kOk);
    typename R50::VecNYB yb;
    yb(0) = 0.0;
    int restored = 0, underflow_steps = 0;
    for (const double sc : {1e-100, 3e-100, 1e-99, 1e-98, 1e-95, 1e-90, 1e-80, 1e-70}) {
        auto cp = c.checkpoint();
        const auto fill = [sc](auto& m) {
            for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = sc * (double(i % 3) - 0.3);
        };
        fill(cp.x_rm);
        fill(cp.E_hat);
        fill(cp.W);
        fill(cp.V);
        for (int j = 0; j < cp.len_v_hist(); ++j) cp.v_hist(j) = j % 2 ? sc : -sc;
        for (int j = 0; j < cp.len_y_hist(); ++j) cp.y_hist(j) = 0.5 * sc;
        if (c.set_state(cp).result != aofc::Result::kOk) continue;
        ++restored;
        for (int k = 0; k < 2000; ++k) {  // inputs of the state's size, then zero: the state decays
            std::feclearexcept(FE_ALL_EXCEPT);
            const double a = k < 200 ? sc : 0.0;
            c.step(a * double(k % 7 - 3), a * double(k % 5 - 2), yb);
            if (std::fetestexcept(FE_UNDERFLOW)) ++underflow_steps;
        }
    }
    std::printf("tiny state: %d of 8 scales restored, %d of %d steps raised underflow\n", restored, underflow_steps,
                2000 * restored);
    CHECK(restored == 8);
    CHECK(underflow_steps == 0);
#else
    (void)p;
#endif
}

int main(int argc, char** argv) {
    if (argc < 2) {
        std::printf("usage: %s design.txt\n", argv[0]);
        return 2;
    }
    static aofc::Params<R50> p;
    const std::string err = aofc::tools::read_design(argv[1], p);
    CHECK(err.empty());
    if (!err.empty()) {
        std::printf("%s\n", err.c_str());
        return check::report();
    }
    test_no_heap_in_step(p);
    test_bad_samples(p);
    test_bad_params(p);
    test_float(argv[1], p);
    test_filter_fields(p);
    test_checkpoints(p);
    test_norm_clearly_inside<double>();
    test_norm_clearly_inside<float>();
    test_commit_lanes<double, 6>();
    test_commit_lanes<double, 7>();
    test_commit_lanes<float, 6>();
    test_commit_lanes<float, 3>();
    test_commit_lanes<double, 40, 5>();
    test_commit_lanes<float, 40, 5>();
    test_update_V_squares(p);
    test_zero_anchor_laws(p);
    test_linear_rows(p);
    test_update_V_finite(p);
    test_no_underflow_from_tiny_state(p);
    test_no_underflow_in_decay(p, 0.0);
    test_no_underflow_in_decay(p, 1e-310);  // subnormal anchors: 8000 of 8000 steps underflowed before init zeroed them
    return check::report();
}
