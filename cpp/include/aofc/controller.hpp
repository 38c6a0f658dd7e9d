// The adaptive output-feedback controller: one discrete step of Fig. 1 / Fig. 4.
//
// Real-time rules: fixed-size storage only, no heap, no exceptions, no RTTI, fixed loop bounds.
// The arithmetic order matches python/aofc_rt/reference.py line for line (bit-exact for double on
// the baseline ISA with -ffp-contract=off).
#pragma once

#include <cstdint>

#include "actuator_model.hpp"
#include "compensator.hpp"
#include "linalg.hpp"
#include "nn.hpp"
#include "observer.hpp"
#include "params.hpp"
#include "reference_model.hpp"
#include "status.hpp"
#include "traits.hpp"

namespace aofc {

// Signals of the last step, for logging and the hedge/NN plots.
template <typename S>
struct Telemetry {
    S e = S(0), v_rm = S(0), v_dc = S(0), v_ad = S(0), v = S(0), v_h = S(0);
    S u_cmd = S(0), u_hat = S(0), y_rm = S(0);
    S nn_gain = S(0);  // weight of the NN in v: ramps between 0 and 1 on engage/disengage
    std::uint32_t status = kOk;
};

// Every internal state. The histories are ring buffers; history(k) reads k samples back.
template <class T>
struct State {
    using S = typename T::Scalar;
    typename T::VecR x_rm;
    typename T::VecNC eta;
    typename T::VecNE E_hat;
    typename T::VecW W;
    typename T::MatV V;
    typename T::VecH v_ring, y_ring;  // v[k-1-j], y[k-1-j]
    typename T::VecD u_ring;          // u_cmd[k-1-j]
    int head_h = 0, head_d = 0;       // index of the newest entry
    S u_hat = S(0);                   // actuator model position
    S u_last = S(0);                  // last valid command
    S nn_gain = S(0);                 // NN weight in v, in [0, 1]
    bool nn_on = false;               // NN engaged (nn_gain ramps toward 1) or not (toward 0)
    int nn_spacing = 0, act_delay = 0;  // the parameters the histories were laid out for

    S v_hist(int j) const noexcept { return v_ring((head_h - j + T::hcap) % T::hcap); }
    S y_hist(int j) const noexcept { return y_ring((head_h - j + T::hcap) % T::hcap); }
    S u_hist(int j) const noexcept { return u_ring((head_d - j + T::dcap) % T::dcap); }
};

// A state entry beyond state_limit() / g, g the largest absolute row sum of the parameters that
// multiply it in step (at least 1), is refused by set_state: no product sum of it exceeds the
// limit, so a restored state is one that step can compute on with room for the rest of the step.
template <typename S>
constexpr S state_limit() noexcept { return sizeof(S) >= 8 ? S(1e150) : S(1e18); }

template <typename S>
struct StateBounds {
    S x_rm, eta, E_hat, v_hist, y_hist, u_hist, u_last;  // bounds on |each entry|
};

template <class T>
StateBounds<typename T::Scalar> state_bounds(const Params<T>& p) noexcept {
    using S = typename T::Scalar;
    using linalg::abs_sum;
    using linalg::max_abs_row_sum;
    const auto big = [](S a, S b) { return a < b ? b : a; };
    const auto lim = [](S g) { return state_limit<S>() / g; };
    StateBounds<S> b;
    b.x_rm = lim(big(big(big(big(S(1), abs_sum(p.rm_a)), abs_sum(p.a)), max_abs_row_sum(p.C_e)),
                     max_abs_row_sum(p.Phi_rm)));
    b.eta = lim(big(big(big(S(1), abs_sum(p.c_c)), max_abs_row_sum(p.Phi_c)),
                    max_abs_row_sum(p.Gamma_o.template rightCols<T::n_c>())));
    b.E_hat = lim(big(big(S(1), abs_sum(p.PB)), max_abs_row_sum(p.Phi_o)));
    b.v_hist = lim(big(S(1), abs_sum(p.mu_scale) * big(S(1), p.V_max)));  // μ, then z = Vᵀ μ
    b.y_hist = b.v_hist;
    b.u_hist = lim(S(1));  // enters only act_alpha (u_del - û), act_alpha <= 1
    b.u_last = lim(S(1));
    return b;
}

template <class T>
class Controller {
public:
    using Traits = T;
    using S = typename T::Scalar;

    // Validates and takes the parameters, then resets. On failure nothing changes.
    ParamCheck init(const Params<T>& p) noexcept {
        const ParamCheck c = p.validate();
        if (c.result != Result::kOk) return c;
        p_ = p;
        bounds_ = state_bounds(p_);
        ready_ = true;
        reset();
        return c;
    }

    bool ready() const noexcept { return ready_; }
    const Params<T>& params() const noexcept { return p_; }
    const State<T>& state() const noexcept { return s_; }
    const Telemetry<S>& telemetry() const noexcept { return tel_; }
    const StateBounds<S>& bounds() const noexcept { return bounds_; }
    // Consecutive internal rejections of valid samples (kRecoverAfter of them take the safe state).
    int internal_rejections() const noexcept { return rejections_; }

    void reset() noexcept {
        s_.x_rm.setZero();
        s_.eta.setZero();
        s_.E_hat.setZero();
        linalg::flush_into(p_.W0, s_.W);  // as every stored value: no subnormal from the design
        linalg::flush_into(p_.V0, s_.V);
        s_.v_ring.setZero();
        s_.y_ring.setZero();
        s_.u_ring.setZero();
        s_.head_h = 0;
        s_.head_d = 0;
        s_.u_hat = S(0);
        s_.u_last = S(0);
        s_.nn_on = p_.adaptive;
        s_.nn_gain = p_.adaptive ? S(1) : S(0);
        s_.nn_spacing = p_.nn_spacing;
        s_.act_delay = p_.act_delay;
        tel_ = Telemetry<S>{};
        rejections_ = 0;
    }

    // Engage or disengage the NN at run time: its share of v ramps by nn_fade_step per sample, so
    // the command has no jump. Weights adapt while the share is above zero and freeze at zero.
    void engage(bool on) noexcept { s_.nn_on = on; }

    // Restores a checkpoint taken with state(). Refused, changing nothing, if it was taken under
    // another nn_spacing or actuator delay, or a value is not finite or outside what step can compute on
    // (state_bounds, heads, actuator position, NN share, weight norms). Values below tiny() are
    // stored as +0, as step stores them; u_last is kept as it is (it never enters arithmetic).
    ParamCheck set_state(const State<T>& st) noexcept {
        using linalg::all_finite;
        using linalg::all_within;
        using linalg::finite;
        const StateBounds<S>& b = bounds_;
        if (!ready_) return {Result::kNotInitialised, "state", "controller not initialised"};
        if (st.nn_spacing != p_.nn_spacing)
            return {Result::kMismatch, "nn_spacing", "checkpoint taken under another NN spacing"};
        if (st.act_delay != p_.act_delay)
            return {Result::kMismatch, "act_delay", "checkpoint taken under another actuator delay"};
        if (!all_finite(st.x_rm)) return {Result::kNonFinite, "x_rm", "must be finite"};
        if (!all_finite(st.eta)) return {Result::kNonFinite, "eta", "must be finite"};
        if (!all_finite(st.E_hat)) return {Result::kNonFinite, "E_hat", "must be finite"};
        if (!all_finite(st.W)) return {Result::kNonFinite, "W", "must be finite"};
        if (!all_finite(st.V)) return {Result::kNonFinite, "V", "must be finite"};
        if (!all_finite(st.v_ring)) return {Result::kNonFinite, "v_hist", "must be finite"};
        if (!all_finite(st.y_ring)) return {Result::kNonFinite, "y_hist", "must be finite"};
        if (!all_finite(st.u_ring)) return {Result::kNonFinite, "u_hist", "must be finite"};
        if (!finite(st.u_hat)) return {Result::kNonFinite, "u_hat", "must be finite"};
        if (!finite(st.u_last)) return {Result::kNonFinite, "u_last", "must be finite"};
        if (!finite(st.nn_gain)) return {Result::kNonFinite, "nn_gain", "must be finite"};
        if (st.head_h < 0 || st.head_h >= T::hcap || st.head_d < 0 || st.head_d >= T::dcap)
            return {Result::kOutOfRange, "head", "ring index out of range"};
        constexpr const char* beyond = "beyond the bound that step can compute on";
        if (!all_within(st.x_rm, b.x_rm)) return {Result::kOutOfRange, "x_rm", beyond};
        if (!all_within(st.eta, b.eta)) return {Result::kOutOfRange, "eta", beyond};
        if (!all_within(st.E_hat, b.E_hat)) return {Result::kOutOfRange, "E_hat", beyond};
        if (!(linalg::frobenius(st.W) <= p_.W_max)) return {Result::kOutOfRange, "W", "norm exceeds W_max"};
        if (!(linalg::frobenius(st.V) <= p_.V_max)) return {Result::kOutOfRange, "V", "norm exceeds V_max"};
        if (!all_within(st.v_ring, b.v_hist)) return {Result::kOutOfRange, "v_hist", beyond};
        if (!all_within(st.y_ring, b.y_hist)) return {Result::kOutOfRange, "y_hist", beyond};
        if (!all_within(st.u_ring, b.u_hist)) return {Result::kOutOfRange, "u_hist", beyond};
        if (!(st.u_hat >= -p_.act_pos && st.u_hat <= p_.act_pos))
            return {Result::kOutOfRange, "u_hat", "beyond the actuator position limit"};
        if (!(std::abs(st.u_last) <= b.u_last)) return {Result::kOutOfRange, "u_last", beyond};
        if (!(st.nn_gain >= S(0) && st.nn_gain <= S(1))) return {Result::kOutOfRange, "nn_gain", "must be in [0, 1]"};
        using linalg::flush;
        using linalg::flush_into;
        flush_into(st.x_rm, s_.x_rm);
        flush_into(st.eta, s_.eta);
        flush_into(st.E_hat, s_.E_hat);
        flush_into(st.W, s_.W);
        flush_into(st.V, s_.V);
        flush_into(st.v_ring, s_.v_ring);
        flush_into(st.y_ring, s_.y_ring);
        flush_into(st.u_ring, s_.u_ring);
        s_.head_h = st.head_h;
        s_.head_d = st.head_d;
        s_.u_hat = flush(st.u_hat);
        s_.u_last = st.u_last;
        s_.nn_gain = flush(st.nn_gain);
        s_.nn_on = st.nn_on;
        s_.nn_spacing = st.nn_spacing;
        s_.act_delay = st.act_delay;
        rejections_ = 0;
        return {Result::kOk, nullptr, nullptr};
    }

    // One sample: command y_com, output y, extra measurements ȳ -> actuator command u_cmd.
    // Check the inputs, compute every new state into next_, commit only when all are finite.
    S step(S y_com, S y, const typename T::VecNYB& ybar_in) noexcept {
        using linalg::finite;
        using linalg::flush;
        std::uint32_t status = kOk;
        if (!ready_) return reject(kNotInitialised);
        if (!finite(y_com)) status |= kBadYCom;
        if (!finite(y)) status |= kBadY;
        if (!linalg::all_finite(ybar_in)) status |= kBadYbar;
        // Beyond a bound (finite values only: ±Inf is already flagged as not finite).
        if (finite(y_com) && std::abs(y_com) > p_.y_com_max) status |= kRangeYCom;
        if (finite(y) && std::abs(y) > p_.y_max) status |= kRangeY;
        for (int i = 0; i < T::n_ybar; ++i)
            if (finite(ybar_in(i)) && std::abs(ybar_in(i)) > p_.ybar_max(i)) status |= kRangeYbar;
        if (status != kOk) return reject(status);
        y_com = flush(y_com);
        y = flush(y);
        typename T::VecNYB ybar;
        for (int i = 0; i < T::n_ybar; ++i) ybar(i) = flush(ybar_in(i));

        Telemetry<S> t;
        if (compute(y_com, y, ybar, t)) {
            rejections_ = 0;
            return commit(t, y, kOk);
        }
        // A state step cannot compute on: after kRecoverAfter valid samples, the safe state.
        if (++rejections_ < kRecoverAfter) return reject(kNonFiniteInternal);
        take_safe_state(y, ybar);
        rejections_ = 0;
        if (compute(y_com, y, ybar, t)) return commit(t, y, kRecovered);
        rejections_ = 1;
        return reject(kNonFiniteInternal | kRecovered);
    }

private:
    // The signals of one step into t and every new state into next_; false if any is not finite.
    bool compute(S y_com, S y, const typename T::VecNYB& ybar, Telemetry<S>& t) noexcept {
        using linalg::dot;
        const State<T>& s = s_;
        const S y_rm = s.x_rm(0);
        // Reference model and v_RM (eq. 24, 51).
        const S y_rm_r = reference_model::derivative(p_, s.x_rm, y_com);
        const S v_rm = reference_model::v_rm(p_, s.x_rm, y_rm_r);
        // Measured error signals e_m = C_e x_RM - [y, ȳ] (remark 3).
        typename T::VecNM e_m;
        linalg::matvec(p_.C_e, s.x_rm, e_m);
        e_m(0) = e_m(0) - y;
        for (int i = 0; i < T::n_ybar; ++i) e_m(1 + i) = e_m(1 + i) - ybar(i);
        // Compensator (eq. 27).
        const S v_dc = compensator::output(p_, s.eta, e_m);
        // NN (eq. 38-39): μ from the previous samples' v (v holds v_ad) and y.
        typename T::VecMu mu;
        mu(0) = p_.mu_scale(0) * S(1);
        for (int j = 0; j < T::n_v; ++j) mu(1 + j) = p_.mu_scale(1 + j) * s.v_hist(j * p_.nn_spacing);
        mu(1 + T::n_v) = p_.mu_scale(1 + T::n_v) * y;
        for (int j = 1; j < T::n1; ++j) mu(1 + T::n_v + j) = p_.mu_scale(1 + T::n_v + j) * s.y_hist(j * p_.nn_spacing - 1);
        nn::Forward<T> f;
        const S nn_gain = s.nn_gain;
        const bool nn_active = s.nn_on || nn_gain > S(0);
        S v_ad = S(0);
        if (nn_active) {
            nn::forward(p_, s.W, s.V, mu, f);
            v_ad = nn_gain * f.v_ad;
        }
        // Pseudo-control (eq. 16) and inversion (eq. 13).
        const S v = v_rm + v_dc - v_ad;
        const S u_cmd = p_.inv_v * v - p_.inv_y * y - dot(p_.inv_ybar, ybar);
        // Actuator model and hedge (eq. 49).
        const S u_hat = s.u_hat;
        const S v_h = actuator_model::hedge(p_, u_cmd, u_hat);
        const S u_del = p_.act_delay == 0 ? u_cmd : s.u_hist(p_.act_delay - 1);

        // New states, committed only when every value is finite.
        State<T>& n = next_;
        reference_model::update(p_, s.x_rm, y_com, v_h, n.x_rm);
        compensator::update(p_, s.eta, e_m, n.eta);
        observer::update(p_, s.E_hat, e_m, s.eta, n.E_hat);
        n.u_hat = actuator_model::update(p_, u_hat, u_del);
        std::uint32_t guards = kOk;
        if (nn_active) {
            nn::update(p_, s.W, s.V, mu, f, s.E_hat, n.W, n.V);
        } else {
            n.W = s.W;
            n.V = s.V;
        }
        n.nn_gain = linalg::clamp(s.nn_on ? nn_gain + p_.nn_fade_step : nn_gain - p_.nn_fade_step, S(0), S(1));
        using linalg::zero_sum;
        const S zero = S(0) * v_rm + S(0) * v_dc + S(0) * v_ad + S(0) * v + S(0) * v_h + S(0) * u_cmd +
                       S(0) * n.u_hat + zero_sum(n.x_rm) + zero_sum(n.eta) + zero_sum(n.E_hat) + zero_sum(n.W) +
                       zero_sum(n.V);
        if (!(zero == S(0))) return false;  // an output or new state not finite (linalg::zero_sum)
        if (linalg::project(n.W, p_.W_max)) guards |= kWProjected;
        if (linalg::project(n.V, p_.V_max)) guards |= kVProjected;

        t.e = e_m(0);
        t.v_rm = v_rm;
        t.v_dc = v_dc;
        t.v_ad = v_ad;
        t.v = v;
        t.v_h = v_h;
        t.u_cmd = u_cmd;
        t.u_hat = u_hat;
        t.y_rm = y_rm;
        t.nn_gain = nn_gain;
        t.status = guards;
        return true;
    }

    // next_ into the state, every stored value flushed; the rings advance by one sample.
    S commit(const Telemetry<S>& t, S y, std::uint32_t extra) noexcept {
        using linalg::flush;
        using linalg::flush_into;
        const State<T>& n = next_;
        flush_into(n.x_rm, s_.x_rm);
        flush_into(n.eta, s_.eta);
        flush_into(n.E_hat, s_.E_hat);
        flush_into(n.W, s_.W);
        flush_into(n.V, s_.V);
        s_.u_hat = flush(n.u_hat);
        s_.u_last = t.u_cmd;  // returned as is on a rejected sample; never enters arithmetic
        s_.nn_gain = flush(n.nn_gain);
        s_.head_h = (s_.head_h + 1) % T::hcap;
        s_.v_ring(s_.head_h) = flush(t.v);
        s_.y_ring(s_.head_h) = y;
        s_.head_d = (s_.head_d + 1) % T::dcap;
        s_.u_ring(s_.head_d) = flush(t.u_cmd);
        tel_ = t;
        tel_.status = t.status | extra;
        return t.u_cmd;
    }

    // The safe state: NN out and its weights at W0, V0; the reference model at the measurements
    // (y_RM = y, and the derivative that row 1 + i of C_e picks, its first non-zero, from ȳ_i), so
    // e_m = 0; compensator and observer at zero; the NN's history at y and v = 0. The actuator
    // model, its delay line and the last command are the actuator's and stay.
    void take_safe_state(S y, const typename T::VecNYB& ybar) noexcept {
        using linalg::flush;
        s_.x_rm.setZero();
        s_.x_rm(0) = y;
        for (int i = 0; i < T::n_ybar; ++i) {
            bool done = false;
            for (int j = 0; j < T::r; ++j) {
                const S c = p_.C_e(1 + i, j);
                if (!done && c != S(0)) {
                    s_.x_rm(j) = flush(ybar(i) / c);
                    done = true;
                }
            }
        }
        s_.eta.setZero();
        s_.E_hat.setZero();
        linalg::flush_into(p_.W0, s_.W);
        linalg::flush_into(p_.V0, s_.V);
        s_.v_ring.setZero();
        s_.y_ring.setConstant(y);
        s_.nn_on = false;
        s_.nn_gain = S(0);
    }

    S reject(std::uint32_t status) noexcept {
        tel_.status = status;
        return s_.u_last;
    }

    Params<T> p_{};
    StateBounds<S> bounds_{};
    State<T> s_{};
    State<T> next_{};
    Telemetry<S> tel_{};
    int rejections_ = 0;
    bool ready_ = false;
};

}  // namespace aofc
