// aofc::MultiController on the paper's R-50 design in three channels: the same bits as three
// independent Controllers given the same inputs, whatever one channel's sample, engage or restore;
// init and set_state all or none, naming the refusing channel; no heap in step.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include <aofc/aofc.hpp>
#include <aofc/multi_controller.hpp>
#include <design_file.hpp>

#include "alloc_hook.hpp"
#include "check.hpp"

using R50 = aofc::Traits<3, 0, 1, 5, 5>;
using R50b = aofc::Traits<3, 0, 1, 5, 5, 32, 8>;  // other capacities: a channel of another type
using Multi = aofc::MultiController<R50, R50b, R50>;
constexpr int N = Multi::N;

// The flat ȳ layout, also for channels without ȳ and of several.
static_assert(Multi::n_ybar_total == 3 && Multi::ybar_offset[0] == 0 && Multi::ybar_offset[1] == 1 &&
                  Multi::ybar_offset[2] == 2,
              "one ȳ per R-50 channel");
using Mixed = aofc::MultiController<aofc::Traits<1, 0, 0, 3, 2>, aofc::Traits<3, 1, 2, 5, 4>, aofc::Traits<2, 0, 1, 4, 3>>;
static_assert(Mixed::N == 3 && Mixed::n_ybar_total == 3 && Mixed::ybar_offset[0] == 0 && Mixed::ybar_offset[1] == 0 &&
                  Mixed::ybar_offset[2] == 2,
              "offsets: a prefix sum of n_ybar");
static_assert(std::is_same_v<Multi::Scalar, double>, "the channels' Scalar");

static bool same(double a, double b) {
    std::uint64_t x, y;
    std::memcpy(&x, &a, sizeof x);
    std::memcpy(&y, &b, sizeof y);
    return x == y;
}

template <class M>
static bool same_entries(const M& a, const M& b) {
    if constexpr (std::is_arithmetic_v<M>) {
        return same(a, b);
    } else {
        for (Eigen::Index i = 0; i < a.size(); ++i)
            if (!same(a.data()[i], b.data()[i])) return false;
        return true;
    }
}

template <class T>
static bool same_checkpoint(const aofc::Checkpoint<T>& a, const aofc::Checkpoint<T>& b) {
    bool ok = a.nn_spacing == b.nn_spacing && a.act_delay == b.act_delay && a.filter_order == b.filter_order;
#define SAME_ENTRY(name, type, shape, doc) ok = ok && same_entries(a.name, b.name);
    AOFC_CHECKPOINT(SAME_ENTRY)
#undef SAME_ENTRY
    return ok;
}

template <class Tel>
static bool same_telemetry(const Tel& a, const Tel& b) {
    bool ok = a.status == b.status;
#define SAME_SIGNAL(name, doc) ok = ok && same(a.name, b.name);
    AOFC_TELEMETRY(SAME_SIGNAL)
#undef SAME_SIGNAL
    return ok;
}

// Three independent controllers, the reference for every comparison.
struct Three {
    aofc::Controller<R50> c0;
    aofc::Controller<R50b> c1;
    aofc::Controller<R50> c2;

    void step(const double (&y_com)[N], const double (&y)[N], const double* ybar, double (&u)[N]) {
        R50::VecNYB b0, b2;
        R50b::VecNYB b1;
        b0(0) = ybar[0];
        b1(0) = ybar[1];
        b2(0) = ybar[2];
        u[0] = c0.step(y_com[0], y[0], b0);
        u[1] = c1.step(y_com[1], y[1], b1);
        u[2] = c2.step(y_com[2], y[2], b2);
    }
};

// Channel ch's sample k: a command held at 0, then steps of ±0.17 (scaled per channel); outputs
// and rates of different phase per channel.
struct Sample {
    double y_com[N], y[N], ybar[N];
};
static Sample sample(int k) {
    Sample s{};
    const double t = 0.005 * k;
    for (int ch = 0; ch < N; ++ch) {
        const double amp = 0.17 * (1.0 + 0.3 * ch);
        s.y_com[ch] = k < 400 ? 0.0 : (std::fmod(t + 0.7 * ch, 6.0) < 3.0 ? amp : -amp);
        s.y[ch] = (0.1 + 0.05 * ch) * std::sin((3.0 + ch) * t + ch);
        s.ybar[ch] = 0.45 * std::cos((3.0 + ch) * t + ch);
    }
    return s;
}

// Whether every channel's command, telemetry and checkpoint have the bits of its independent twin.
static bool same_as(const Multi& m, const Three& r, const double (&u)[N], const double (&ur)[N], bool deep) {
    bool ok = true;
    for (int ch = 0; ch < N; ++ch) ok = ok && same(u[ch], ur[ch]);
    ok = ok && same_telemetry(m.telemetry<0>(), r.c0.telemetry()) && same_telemetry(m.telemetry<1>(), r.c1.telemetry()) &&
         same_telemetry(m.telemetry<2>(), r.c2.telemetry());
    if (deep)
        ok = ok && same_checkpoint(m.checkpoint<0>(), r.c0.checkpoint()) &&
             same_checkpoint(m.checkpoint<1>(), r.c1.checkpoint()) && same_checkpoint(m.checkpoint<2>(), r.c2.checkpoint());
    return ok;
}

struct Designs {
    aofc::Params<R50> p0;
    aofc::Params<R50b> p1;
    aofc::Params<R50> p2;
};
static const std::array<double, N> kDt = {0.005, 0.005, 0.005};

static void init_both(const Designs& d, Multi& m, Three& r) {
    CHECK(m.init(kDt, d.p0, d.p1, d.p2).result == aofc::Result::kOk);
    CHECK(r.c0.init(d.p0).result == aofc::Result::kOk);
    CHECK(r.c1.init(d.p1).result == aofc::Result::kOk);
    CHECK(r.c2.init(d.p2).result == aofc::Result::kOk);
}

// 1. Same bits as three independent controllers over steps of varied input, a y_com step included;
// and the std::array step gives the raw arrays' bits.
static void test_same_as_independent(const Designs& d) {
    static Multi m, ma;
    static Three r;
    init_both(d, m, r);
    CHECK(ma.init(kDt, d.p0, d.p1, d.p2).result == aofc::Result::kOk);
    CHECK(m.ready() && ma.ready());
    int mismatches = 0, array_mismatches = 0;
    double u[N], ur[N];
    std::array<double, N> ua{};
    for (int k = 0; k < 5000; ++k) {
        const Sample s = sample(k);
        m.step(s.y_com, s.y, s.ybar, u);
        r.step(s.y_com, s.y, s.ybar, ur);
        const std::array<double, N> yc = {s.y_com[0], s.y_com[1], s.y_com[2]}, y = {s.y[0], s.y[1], s.y[2]};
        const std::array<double, Multi::n_ybar_total> yb = {s.ybar[0], s.ybar[1], s.ybar[2]};
        ma.step(yc, y, yb, ua);
        if (!same_as(m, r, u, ur, k % 500 == 0)) ++mismatches;
        for (int ch = 0; ch < N; ++ch)
            if (!same(ua[std::size_t(ch)], u[ch])) ++array_mismatches;
        for (int ch = 0; ch < N; ++ch) CHECK((m.status(ch) & aofc::kRejected) == aofc::kOk);
    }
    CHECK(mismatches == 0);
    CHECK(array_mismatches == 0);
    CHECK(same_as(m, r, u, ur, true));
    // The channels did differ (else the comparison would prove little).
    CHECK(!same(u[0], u[1]) && !same(u[0], u[2]));
    const std::array<aofc::Status, N> st = m.statuses();
    for (int ch = 0; ch < N; ++ch) CHECK(st[std::size_t(ch)] == m.status(ch));
    std::printf("5000 steps, 3 channels: %d mismatches (u last %.6f %.6f %.6f)\n", mismatches, u[0], u[1], u[2]);
}

// 2. A NaN output in channel 1: channel 1 holds its command (status kBadY), as an independent
// controller fed the same NaN; channels 0 and 2 go on with the bits of their independent runs.
static void test_bad_sample_one_channel(const Designs& d) {
    static Multi m;
    static Three r;
    init_both(d, m, r);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    int mismatches = 0;
    double u[N], ur[N], held = 0.0;
    for (int k = 0; k < 3000; ++k) {
        Sample s = sample(k);
        const bool bad = k >= 1000 && k < 1005;
        if (bad) s.y[1] = nan;
        if (k == 1000) held = m.telemetry<1>().u_cmd;
        m.step(s.y_com, s.y, s.ybar, u);
        r.step(s.y_com, s.y, s.ybar, ur);
        if (!same_as(m, r, u, ur, bad || k % 500 == 0)) ++mismatches;
        if (bad) {
            CHECK(m.status(1) == aofc::kBadY);
            CHECK(same(u[1], held));
            CHECK(m.status(0) == aofc::kOk && m.status(2) == aofc::kOk);
        }
    }
    CHECK(mismatches == 0);
    // A NaN ȳ of channel 2 alone, in the flat array.
    Sample s = sample(3000);
    s.ybar[2] = nan;
    m.step(s.y_com, s.y, s.ybar, u);
    r.step(s.y_com, s.y, s.ybar, ur);
    CHECK(same_as(m, r, u, ur, true));
    CHECK(m.status(2) == aofc::kBadYbar && m.status(0) == aofc::kOk && m.status(1) == aofc::kOk);
}

// 3. engage(1, false) disengages channel 1 only; an index that names no channel changes nothing.
static void test_engage_one_channel(const Designs& d) {
    static Multi m;
    static Three r;
    init_both(d, m, r);
    int mismatches = 0;
    double u[N], ur[N];
    for (int k = 0; k < 3000; ++k) {
        if (k == 800) {
            CHECK(m.engage(1, false));
            r.c1.engage(false);
            CHECK(!m.engage(3, true) && !m.engage(-1, true) && !m.engage(1 << 30, false));
        }
        if (k == 2200) {
            CHECK(m.engage(1, true));
            r.c1.engage(true);
        }
        const Sample s = sample(k);
        m.step(s.y_com, s.y, s.ybar, u);
        r.step(s.y_com, s.y, s.ybar, ur);
        if (!same_as(m, r, u, ur, k % 250 == 0)) ++mismatches;
        if (k == 2199) {  // faded out on channel 1, in on the others
            CHECK(m.telemetry<1>().nn_gain == 0.0 && !m.channel<1>().state().nn_on);
            CHECK(m.telemetry<0>().nn_gain == 1.0 && m.telemetry<2>().nn_gain == 1.0);
            CHECK(m.channel<0>().state().nn_on && m.channel<2>().state().nn_on);
        }
    }
    CHECK(mismatches == 0);
    m.engage_all(false);
    CHECK(!m.channel<0>().state().nn_on && !m.channel<1>().state().nn_on && !m.channel<2>().state().nn_on);
    CHECK(m.status(3) == aofc::kNotInitialised && m.status(-1) == aofc::kNotInitialised);
    // reset: every channel back to its design's start, as the independent ones.
    m.reset();
    r.c0.reset();
    r.c1.reset();
    r.c2.reset();
    for (int k = 0; k < 500; ++k) {
        const Sample s = sample(k);
        m.step(s.y_com, s.y, s.ybar, u);
        r.step(s.y_com, s.y, s.ybar, ur);
    }
    CHECK(same_as(m, r, u, ur, true));
}

// 4. A checkpoint of every channel at step k, restored into a fresh MultiController, continues with
// the same bits; a refused restore changes no channel and names the refusing one.
static void test_checkpoints(const Designs& d) {
    static Multi m, fresh, never;
    static Three r;
    init_both(d, m, r);
    double u[N], uf[N];
    for (int k = 0; k < 1700; ++k) {
        Sample s = sample(k);
        if (k == 1500) s.y[0] = std::numeric_limits<double>::infinity();
        m.step(s.y_com, s.y, s.ybar, u);
    }
    m.engage(2, false);  // mid-fade at the checkpoint
    for (int k = 1700; k < 1720; ++k) {
        const Sample s = sample(k);
        m.step(s.y_com, s.y, s.ybar, u);
    }
    static Multi::Checkpoints saved, again;
    m.checkpoint(saved);
    CHECK(fresh.init(kDt, d.p0, d.p1, d.p2).result == aofc::Result::kOk);
    const aofc::MultiParamCheck rs = fresh.set_state(saved);
    CHECK(rs.result == aofc::Result::kOk && rs.channel == -1);
    int mismatches = 0;
    for (int k = 1720; k < 4000; ++k) {
        const Sample s = sample(k);
        m.step(s.y_com, s.y, s.ybar, u);
        fresh.step(s.y_com, s.y, s.ybar, uf);
        bool ok = same_telemetry(m.telemetry<0>(), fresh.telemetry<0>()) &&
                  same_telemetry(m.telemetry<1>(), fresh.telemetry<1>()) &&
                  same_telemetry(m.telemetry<2>(), fresh.telemetry<2>());
        for (int ch = 0; ch < N; ++ch) ok = ok && same(u[ch], uf[ch]);
        if (!ok) ++mismatches;
    }
    CHECK(mismatches == 0);
    fresh.checkpoint(again);
    saved = m.checkpoint();
    CHECK(same_checkpoint(std::get<0>(saved), std::get<0>(again)) && same_checkpoint(std::get<1>(saved), std::get<1>(again)) &&
          same_checkpoint(std::get<2>(saved), std::get<2>(again)));

    // Channel 2's checkpoint refused: channels 0 and 1, restored first, are put back.
    static Multi::Checkpoints bad, before, after;
    bad = saved;
    const double k0 = std::get<0>(bad).x_rm(0);
    std::get<0>(bad).x_rm(0) = k0 + 0.25;  // a valid change in channel 0, rolled back
    std::get<2>(bad).nn_on = 0.5;
    fresh.checkpoint(before);
    aofc::MultiParamCheck rb = fresh.set_state(bad);
    CHECK(rb.result == aofc::Result::kOutOfRange && rb.channel == 2 && std::string(rb.field) == "nn_on");
    fresh.checkpoint(after);
    CHECK(same_checkpoint(std::get<0>(before), std::get<0>(after)) && same_checkpoint(std::get<1>(before), std::get<1>(after)) &&
          same_checkpoint(std::get<2>(before), std::get<2>(after)));
    for (int k = 4000; k < 4500; ++k) {  // and steps on as m does
        const Sample s = sample(k);
        m.step(s.y_com, s.y, s.ybar, u);
        fresh.step(s.y_com, s.y, s.ybar, uf);
    }
    for (int ch = 0; ch < N; ++ch) CHECK(same(u[ch], uf[ch]));
    // One channel alone.
    std::get<1>(bad) = m.checkpoint<1>();
    std::get<1>(bad).act_delay = std::get<1>(bad).act_delay + 1;
    rb = fresh.set_state<1>(std::get<1>(bad));
    CHECK(rb.result == aofc::Result::kMismatch && rb.channel == 1 && std::string(rb.field) == "act_delay");
    CHECK(fresh.set_state<1>(m.checkpoint<1>()).result == aofc::Result::kOk);
    // Before init: channel 0 refuses first.
    rb = never.set_state(saved);
    CHECK(rb.result == aofc::Result::kNotInitialised && rb.channel == 0);
    CHECK(!never.ready());
}

// 5. init refuses a bad channel naming its index, and designs of other sample periods; nothing
// changes on a refusal.
static void test_init_refusals(const Designs& d) {
    static Multi m, twin;
    static Designs bad;
    CHECK(m.init(kDt, d.p0, d.p1, d.p2).result == aofc::Result::kOk);
    CHECK(twin.init(d.p0, d.p1, d.p2).result == aofc::Result::kOk);  // the caller has checked dt
    double u[N], ut[N];
    for (int k = 0; k < 600; ++k) {
        const Sample s = sample(k);
        m.step(s.y_com, s.y, s.ybar, u);
        twin.step(s.y_com, s.y, s.ybar, ut);
    }
    bad = d;
    bad.p2.Phi_rm(1, 2) = std::numeric_limits<double>::quiet_NaN();
    aofc::MultiParamCheck r = m.init(kDt, bad.p0, bad.p1, bad.p2);
    CHECK(r.result == aofc::Result::kNonFinite && r.channel == 2 && std::string(r.field) == "Phi_rm");
    r = m.init(bad.p0, bad.p1, bad.p2);
    CHECK(r.result == aofc::Result::kNonFinite && r.channel == 2 && std::string(r.field) == "Phi_rm");
    bad = d;
    bad.p1.act_pos = -1.0;
    bad.p2.act_pos = -1.0;  // the first refusing channel is named
    r = m.init(kDt, bad.p0, bad.p1, bad.p2);
    CHECK(r.result == aofc::Result::kOutOfRange && r.channel == 1 && std::string(r.field) == "act_pos");
    bad = d;
    bad.p1.act_delay = R50b::dcap + 1;  // fits R50, not channel 1's capacity
    r = m.init(kDt, bad.p0, bad.p1, bad.p2);
    CHECK(r.result == aofc::Result::kCapacity && r.channel == 1 && std::string(r.field) == "act_delay");
    r = m.init({0.005, 0.005, 0.01}, d.p0, d.p1, d.p2);
    CHECK(r.result == aofc::Result::kMismatch && r.channel == 2 && std::string(r.field) == "dt");
    r = m.init({0.005, std::nextafter(0.005, 1.0), 0.005}, d.p0, d.p1, d.p2);
    CHECK(r.result == aofc::Result::kMismatch && r.channel == 1 && std::string(r.field) == "dt");
    r = m.init({0.005, std::numeric_limits<double>::quiet_NaN(), 0.005}, d.p0, d.p1, d.p2);
    CHECK(r.result == aofc::Result::kNonFinite && r.channel == 1 && std::string(r.field) == "dt");
    r = m.init({0.0, 0.0, 0.0}, d.p0, d.p1, d.p2);
    CHECK(r.result == aofc::Result::kOutOfRange && r.channel == 0 && std::string(r.field) == "dt");
    r = m.init({-0.005, -0.005, -0.005}, d.p0, d.p1, d.p2);
    CHECK(r.result == aofc::Result::kOutOfRange && r.channel == 0 && std::string(r.field) == "dt");
    // Every refusal above left m as it was: it steps on with its twin's bits.
    int mismatches = 0;
    for (int k = 600; k < 1200; ++k) {
        const Sample s = sample(k);
        m.step(s.y_com, s.y, s.ybar, u);
        twin.step(s.y_com, s.y, s.ybar, ut);
        for (int ch = 0; ch < N; ++ch)
            if (!same(u[ch], ut[ch])) ++mismatches;
    }
    CHECK(mismatches == 0);
    // Never initialised: every channel rejects, returning 0.
    static Multi none;
    CHECK(!none.ready());
    const Sample s = sample(0);
    none.step(s.y_com, s.y, s.ybar, u);
    for (int ch = 0; ch < N; ++ch) CHECK(u[ch] == 0.0 && none.status(ch) == aofc::kNotInitialised);
}

// Where the positive control's vector escapes to: an allocation whose address escapes is kept.
static std::vector<double>* volatile g_escape = nullptr;

// 6. No heap in step (nor in engage, status, checkpoint and set_state).
static void test_no_heap(const Designs& d) {
    static Multi m;
    CHECK(m.init(kDt, d.p0, d.p1, d.p2).result == aofc::Result::kOk);
    const long before_control = aofc_test::allocations();
    {
        std::vector<double> control(16);  // positive control: the hook sees this
        control[0] = 1.0;
        g_escape = &control;
        CHECK(control[0] == 1.0);
    }
    CHECK(aofc_test::allocations() == before_control + 1);
    static Multi::Checkpoints cp;
    const long before = aofc_test::allocations();
    double u[N], sum = 0.0;
    for (int k = 0; k < 50000; ++k) {
        const Sample s = sample(k);
        m.step(s.y_com, s.y, s.ybar, u);
        sum += u[0] + u[1] + u[2];
        if (k == 20000) {
            m.engage(1, false);
            m.checkpoint(cp);
            CHECK(m.set_state(cp).result == aofc::Result::kOk);
        }
    }
    const long n = aofc_test::allocations() - before;
    CHECK(n == 0);
    CHECK(std::isfinite(sum));
    for (int ch = 0; ch < N; ++ch) CHECK((m.status(ch) & aofc::kRejected) == aofc::kOk);
    std::printf("allocations in 50000 steps of 3 channels: %ld\n", n);
}

int main(int argc, char** argv) {
    if (argc < 2) {
        std::printf("usage: %s design.txt\n", argv[0]);
        return 2;
    }
    static Designs d;
    std::string err = aofc::tools::read_design(argv[1], d.p0);
    if (err.empty()) err = aofc::tools::read_design(argv[1], d.p1);
    if (err.empty()) err = aofc::tools::read_design(argv[1], d.p2);
    CHECK(err.empty());
    if (!err.empty()) {
        std::printf("%s\n", err.c_str());
        return check::report();
    }
    // Channel 2 another design: slower reference model (the same dimensions and rate).
    d.p2.rm_b = d.p2.rm_b * 0.5;
    test_same_as_independent(d);
    test_bad_sample_one_channel(d);
    test_engage_one_channel(d);
    test_checkpoints(d);
    test_init_refusals(d);
    test_no_heap(d);
    return check::report();
}
