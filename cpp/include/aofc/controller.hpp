// The adaptive output-feedback controller: one discrete step of Fig. 1 / Fig. 4.
//
// Real-time rules: fixed-size storage only, no heap, no exceptions, no RTTI, fixed loop bounds.
// The arithmetic order matches python/aofc_rt/reference.py line for line (bit-exact for double on
// the baseline ISA with -ffp-contract=off).
#pragma once

#include <cstdint>

#include "actuator_model.hpp"
#include "compensator.hpp"
#include "estimator.hpp"
#include "hints.hpp"
#include "input_bounds.hpp"
#include "inversion.hpp"
#include "linalg.hpp"
#include "linear_rows.hpp"
#include "nn.hpp"
#include "observer.hpp"
#include "params.hpp"
#include "reference_model.hpp"
#include "state.hpp"
#include "status.hpp"
#include "traits.hpp"

namespace aofc {

template <class T>
class Controller {
public:
    using Traits = T;
    using S = typename T::Scalar;
    using Tel = Telemetry<S, (T::fcap > 0)>;  // the filter's signals stored only where there is one

    // Validates and takes the parameters, then resets. On failure nothing changes.
    AOFC_COLD ParamCheck init(const Params<T>& p) noexcept {
        const ParamCheck c = p.validate();
        if (c.result != Result::kOk) return c;
        p_ = p;
        p_.clear_unused();  // entries beyond the filter's order: zero, never uninitialised
        // Subnormal anchors as 0: each weight law reads W0, V0 on every step, and a subnormal
        // operand makes a step several times slower on some CPUs. The reference does the same; in
        // double no committed value changes (docs/notes.md).
        linalg::zero_subnormal(p_.W0.data(), int(p_.W0.size()));
        linalg::zero_subnormal(p_.V0.data(), int(p_.V0.size()));
        // What the step reads packed (empty without vector registers).
        nn::zero_anchors(p_, zero_anchors_);
        nn::pack_v_rows(p_, v_rows_);
        linear_rows::pack(p_, rows_);
        input_bounds::pack(p_, in_max_);
        bounds_ = state_bounds(p_);
        if constexpr (T::fcap > 0) filter_bound_ = filter_bound(p_);
        v_s_bound_ = nn::v_finite_s_bound(p_, nn::v_law_bound(p_, bounds_.v_hist));
        nn::taps(p_, taps_);
        ready_ = true;
        reset();
        return c;
    }

    bool ready() const noexcept { return ready_; }
    const Params<T>& params() const noexcept { return p_; }
    const State<T>& state() const noexcept { return s_; }
    const Tel& telemetry() const noexcept { return tel_; }
    const StateBounds<S>& bounds() const noexcept { return bounds_; }
    // Consecutive internal rejections of valid samples (kRecoverAfter of them take the safe state).
    int internal_rejections() const noexcept { return rejections_; }

    AOFC_COLD void reset() noexcept {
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
        clear_filters();
        tel_ = Tel{};
        rejections_ = 0;
        v_near_ = false;
    }

    // Engage or disengage the NN at run time: its share of v ramps by nn_fade_step per sample, so
    // the command has no jump. Weights adapt while the share is above zero and freeze at zero.
    void engage(bool on) noexcept { s_.nn_on = on; }

    // The state as a checkpoint: histories newest first, the rest of each array zero.
    AOFC_COLD Checkpoint<T> checkpoint() const noexcept {
        Checkpoint<T> c;
        c.x_rm = s_.x_rm;
        c.eta = s_.eta;
        c.E_hat = s_.E_hat;
        c.W = s_.W;
        c.V = s_.V;
        c.v_hist.setZero();
        c.y_hist.setZero();
        c.u_hist.setZero();
        for (int j = 0; j < p_.len_v_hist(); ++j) c.v_hist(j) = s_.v_hist(j);
        for (int j = 0; j < p_.len_y_hist(); ++j) c.y_hist(j) = s_.y_hist(j);
        for (int j = 0; j < p_.act_delay; ++j) c.u_hist(j) = s_.u_hist(j);
        c.u_hat = s_.u_hat;
        c.u_last = s_.u_last;
        c.nn_gain = s_.nn_gain;
        c.nn_on = s_.nn_on ? S(1) : S(0);
        c.x_h.setZero();
        c.X_phi.setZero();
        if constexpr (T::fcap > 0) {
            c.x_h = s_.x_h;
            c.X_phi = s_.X_phi;
        }
        c.nn_spacing = p_.nn_spacing;
        c.act_delay = p_.act_delay;
        c.filter_order = p_.filter_order;
        return c;
    }

    // Restores a checkpoint (from checkpoint(), the binding's state() or a checkpoint file).
    // Refused, changing nothing, if it was taken under another nn_spacing or actuator delay, or a
    // value in use is not finite or outside what step can compute on (state_bounds, actuator
    // position, NN share, weight norms); nn_on must be 0 or 1. Values below tiny() are stored as
    // +0, as step stores them; u_last is kept as it is (it never enters arithmetic). Entries of
    // the histories past their lengths are ignored. aofc_rt.reference checks in the same order.
    AOFC_COLD ParamCheck set_state(const Checkpoint<T>& c) noexcept {
        using linalg::finite;
        using linalg::finite_all;
        using linalg::within_all;
        const StateBounds<S>& b = bounds_;
        if (!ready_) return {Result::kNotInitialised, "state", "controller not initialised"};
        if (c.nn_spacing != p_.nn_spacing)
            return {Result::kMismatch, "nn_spacing", "checkpoint taken under another NN spacing"};
        if (c.act_delay != p_.act_delay)
            return {Result::kMismatch, "act_delay", "checkpoint taken under another actuator delay"};
        if (c.filter_order != p_.filter_order)
            return {Result::kMismatch, "filter_order", "checkpoint taken under another filter order"};
        const auto v_hist = c.v_hist.head(p_.len_v_hist());
        const auto y_hist = c.y_hist.head(p_.len_y_hist());
        const auto u_hist = c.u_hist.head(p_.act_delay);
        // Every value finite, in checkpoint order.
        if (!finite_all(c.x_rm)) return {Result::kNonFinite, "x_rm", "must be finite"};
        if (!finite_all(c.eta)) return {Result::kNonFinite, "eta", "must be finite"};
        if (!finite_all(c.E_hat)) return {Result::kNonFinite, "E_hat", "must be finite"};
        if (!finite_all(c.W)) return {Result::kNonFinite, "W", "must be finite"};
        if (!finite_all(c.V)) return {Result::kNonFinite, "V", "must be finite"};
        if (!finite_all(v_hist)) return {Result::kNonFinite, "v_hist", "must be finite"};
        if (!finite_all(y_hist)) return {Result::kNonFinite, "y_hist", "must be finite"};
        if (!finite_all(u_hist)) return {Result::kNonFinite, "u_hist", "must be finite"};
        if (!finite(c.u_hat)) return {Result::kNonFinite, "u_hat", "must be finite"};
        if (!finite(c.u_last)) return {Result::kNonFinite, "u_last", "must be finite"};
        if (!finite(c.nn_gain)) return {Result::kNonFinite, "nn_gain", "must be finite"};
        if (!(c.nn_on == S(0) || c.nn_on == S(1))) return {Result::kOutOfRange, "nn_on", "must be 0 or 1"};
        if constexpr (T::fcap > 0) {
            const Sizes z = p_.sizes();
            if (!linalg::finite_used(c.x_h, z, "n_f")) return {Result::kNonFinite, "x_h", "must be finite"};
            if (!linalg::finite_used(c.X_phi, z, "n_f,n_w")) return {Result::kNonFinite, "X_phi", "must be finite"};
        }
        // Then every range, in checkpoint order.
        constexpr const char* beyond = "beyond the bound that step can compute on";
        if (!within_all(c.x_rm, b.x_rm)) return {Result::kOutOfRange, "x_rm", beyond};
        if (!within_all(c.eta, b.eta)) return {Result::kOutOfRange, "eta", beyond};
        if (!within_all(c.E_hat, b.E_hat)) return {Result::kOutOfRange, "E_hat", beyond};
        if (!(linalg::frobenius_all(c.W) <= p_.W_max)) return {Result::kOutOfRange, "W", "norm exceeds W_max"};
        if (!(linalg::frobenius_all(c.V) <= p_.V_max)) return {Result::kOutOfRange, "V", "norm exceeds V_max"};
        if (!within_all(v_hist, b.v_hist)) return {Result::kOutOfRange, "v_hist", beyond};
        if (!within_all(y_hist, b.y_hist())) return {Result::kOutOfRange, "y_hist", beyond};
        if (!within_all(u_hist, b.u_hist())) return {Result::kOutOfRange, "u_hist", beyond};
        if (!(c.u_hat >= -p_.act_pos && c.u_hat <= p_.act_pos))
            return {Result::kOutOfRange, "u_hat", "beyond the actuator position limit"};
        if (!(std::abs(c.u_last) <= b.u_last())) return {Result::kOutOfRange, "u_last", beyond};
        if (!(c.nn_gain >= S(0) && c.nn_gain <= S(1))) return {Result::kOutOfRange, "nn_gain", "must be in [0, 1]"};
        if constexpr (T::fcap > 0) {
            if (!within_used(c.x_h, filter_bound_)) return {Result::kOutOfRange, "x_h", beyond};
            if (!within_used(c.X_phi, filter_bound_)) return {Result::kOutOfRange, "X_phi", beyond};
        }
        using linalg::flush;
        using linalg::flush_into;
        flush_into(c.x_rm, s_.x_rm);
        flush_into(c.eta, s_.eta);
        flush_into(c.E_hat, s_.E_hat);
        flush_into(c.W, s_.W);
        flush_into(c.V, s_.V);
        // Rings with the newest entry at index 0.
        s_.v_ring.setZero();
        s_.y_ring.setZero();
        s_.u_ring.setZero();
        for (int j = 0; j < p_.len_v_hist(); ++j) s_.v_ring((T::hcap - j) % T::hcap) = flush(c.v_hist(j));
        for (int j = 0; j < p_.len_y_hist(); ++j) s_.y_ring((T::hcap - j) % T::hcap) = flush(c.y_hist(j));
        for (int j = 0; j < p_.act_delay; ++j) s_.u_ring((T::dcap - j) % T::dcap) = flush(c.u_hist(j));
        s_.head_h = 0;
        s_.head_d = 0;
        s_.u_hat = flush(c.u_hat);
        s_.u_last = c.u_last;
        s_.nn_gain = flush(c.nn_gain);
        s_.nn_on = c.nn_on == S(1);
        if constexpr (T::fcap > 0)
            for (int i = 0; i < T::fcap; ++i) {  // rows beyond n_f: zero
                const bool used = i < p_.filter_order;
                s_.x_h(i) = used ? flush(c.x_h(i)) : S(0);
                for (int j = 0; j < T::n_w; ++j) s_.X_phi(i, j) = used ? flush(c.X_phi(i, j)) : S(0);
            }
        rejections_ = 0;
        v_near_ = false;
        return {Result::kOk, nullptr, nullptr};
    }

    // One sample: command y_com, output y, extra measurements ȳ -> actuator command u_cmd.
    // Check the inputs, then advance, which commits only when every new value is finite.
    AOFC_INLINE S step(S y_com, S y, const typename T::VecNYB& ybar_in) noexcept {
        using linalg::flush;
        if (!ready_) return reject(kNotInitialised);
        const Status status = input_bounds::check(p_, in_max_, y_com, y, ybar_in);
        if (status != kOk) return reject(status);
        y_com = flush(y_com);
        y = flush(y);
        typename T::VecNYB ybar;
        for (int i = 0; i < T::n_ybar; ++i) ybar(i) = flush(ybar_in(i));

        if (advance(y_com, y, ybar, kOk)) {
            rejections_ = 0;
            return tel_.u_cmd;
        }
        // A state step cannot compute on: after kRecoverAfter valid samples, the safe state.
        if (++rejections_ < kRecoverAfter || !safe_state_possible(y, ybar)) return reject(kNonFiniteInternal);
        take_safe_state(y, ybar);
        rejections_ = 0;
        if (advance(y_com, y, ybar, kRecovered)) return tel_.u_cmd;
        rejections_ = 1;
        return reject(kNonFiniteInternal | kRecovered);
    }

private:
    // One step: the signals and every new state into locals (compute); committed, with the
    // telemetry, only when every output and new state is finite and within its bound
    // (admissible, then commit). Otherwise false and nothing changed. The small new states are
    // locals; V (the largest) is updated in place once the step is known to commit
    // (nn::update_V_finite decides that without writing), so no second State is kept. The three
    // are forced inline: the locals stay in advance's frame, as one function's would.
    bool advance(S y_com, S y, const typename T::VecNYB& ybar, Status extra) noexcept {
        S y_rm, v_rm, v_dc, v_ad, v, u_cmd, u_hat, v_h, Delta_h, eps, nn_gain, u_hat_next, nn_gain_next;
        typename T::VecNM e_m;
        typename T::VecMu mu;
        typename T::VecW W;
        typename T::VecN2 sv;  // V's learning vector
        typename T::VecR x_rm;
        typename T::VecNC eta;
        typename T::VecNE E_hat;
        typename T::VecF x_h;
        typename T::MatFW X_phi;
        bool filtered, composite, learn;
        compute(y_com, y, ybar, y_rm, v_rm, v_dc, v_ad, v, u_cmd, u_hat, v_h, Delta_h, eps, nn_gain, u_hat_next,
                nn_gain_next, e_m, mu, W, sv, x_rm, eta, E_hat, x_h, X_phi, filtered, composite, learn);
        if (!admissible(y, v, u_cmd, v_h, Delta_h, eps, u_hat_next, mu, W, sv, x_rm, eta, E_hat, x_h, X_phi,
                        filtered, composite, learn))
            return false;
        commit(y, y_rm, v_rm, v_dc, v_ad, v, u_cmd, u_hat, v_h, Delta_h, eps, nn_gain, u_hat_next, nn_gain_next,
               e_m, mu, W, sv, x_rm, eta, E_hat, x_h, X_phi, filtered, composite, learn, extra);
        return true;
    }

    // The signals of Fig. 1 / Fig. 4 and every new state, from the state and the sample (const:
    // nothing is stored before admissible has passed them).
    AOFC_INLINE void compute(S y_com, S y, const typename T::VecNYB& ybar, S& y_rm, S& v_rm, S& v_dc, S& v_ad, S& v,
                             S& u_cmd, S& u_hat, S& v_h, S& Delta_h, S& eps, S& nn_gain, S& u_hat_next,
                             S& nn_gain_next, typename T::VecNM& e_m, typename T::VecMu& mu, typename T::VecW& W,
                             typename T::VecN2& sv, typename T::VecR& x_rm, typename T::VecNC& eta,
                             typename T::VecNE& E_hat, [[maybe_unused]] typename T::VecF& x_h,
                             [[maybe_unused]] typename T::MatFW& X_phi, bool& filtered,
                             bool& composite, bool& learn) const noexcept {
        const State<T>& s = s_;
        y_rm = s.x_rm(0);
        // Reference model and v_RM (eq. 24, 51); measured error signals e_m = C_e x_RM - [y, ȳ]
        // (remark 3).
        S y_rm_r;
        reference_model::outputs(p_, rows_, s.x_rm, y_com, y_rm_r, v_rm, e_m);
        observer::Sums<T> eo;  // Φ_o Ê and Êᵀ P B̄
        observer::sums(rows_, s.E_hat, eo);
        e_m(0) = e_m(0) - y;
        for (int i = 0; i < T::n_ybar; ++i) e_m(1 + i) = e_m(1 + i) - ybar(i);
        // Compensator (eq. 27).
        v_dc = compensator::output(p_, s.eta, e_m);
        // The Δ_h estimate (estimator.hpp; beyond the paper): only with a filter (FCAP > 0, n_f > 0).
        Delta_h = S(0);
        eps = S(0);
        filtered = false;
        if constexpr (T::fcap > 0) {
            filtered = p_.filter_order > 0;
            if (filtered) {
                typename T::VecZeta zeta;
                estimator::zeta<T>(y, ybar, s.u_hat, zeta);
                Delta_h = estimator::output(p_, s.x_h, zeta);
                estimator::update(p_, s.x_h, zeta, x_h);
            }
        }
        // The weight law: the paper's, composite, or none (the observer: v_ad = Δ̂_h).
        composite = T::fcap > 0 && p_.adaptation == Params<T>::kComposite;
        const bool observer = T::fcap > 0 && p_.adaptation == Params<T>::kObserver;
        // NN (eq. 38-39), its share of v ramping on engage/disengage.
        nn::input(p_, taps_, s, y, mu);
        nn_gain = s.nn_gain;
        const bool nn_active = s.nn_on || nn_gain > S(0);
        learn = nn_active && !observer;
        v_ad = S(0);
        if (learn && nn::kFusedForwardUpdateW && !composite) {
            v_ad = nn_gain * nn::forward_update_W(p_, s.W, s.V, mu, s.E_hat, W, sv);
        } else if (learn) {
            nn::Forward<T> f;
            nn::forward(p_, s.W, s.V, mu, f);
            v_ad = nn_gain * f.v_ad;
            nn::update_W(p_, zero_anchors_, composite, s.W, f, eo.PB(), W, sv);
            if constexpr (T::fcap > 0)
                if (composite) {
                    eps = nn::composite_step(p_, s.X_phi, Delta_h, W);
                    estimator::regressor_update(p_, s.X_phi, f.sig, X_phi);
                }
        } else {  // not used: set so that no compiler sees them uninitialised
            if (nn_active) v_ad = nn_gain * Delta_h;  // the observer
            W = s.W;
            sv.setZero();
        }
        // Pseudo-control (eq. 16) and inversion (eq. 13).
        v = v_rm + v_dc - v_ad;
        u_cmd = inversion::command(p_, v, y, ybar);
        // Actuator model and hedge (eq. 49).
        u_hat = s.u_hat;
        v_h = actuator_model::hedge(p_, u_cmd, u_hat);
        const S u_del = actuator_model::delayed_command(p_, s, u_cmd);
        // New states.
        reference_model::update(p_, rows_, s.x_rm, y_com, v_h, x_rm);  // eq. 50
        compensator::update(p_, s.eta, e_m, eta);
        observer::update(p_, rows_, eo, e_m, s.eta, E_hat);  // z = [e_m, η] read in place (eq. 32)
        u_hat_next = actuator_model::update(p_, u_hat, u_del);
        nn_gain_next =
            linalg::clamp(s.nn_on ? nn_gain + p_.nn_fade_step : nn_gain - p_.nn_fade_step, S(0), S(1));
    }

    // Whether compute's outputs and new states may be committed: finite, and within the bounds
    // set_state accepts (V's new values included, tested without being written).
    AOFC_INLINE bool admissible(S y, S v, S u_cmd, S v_h, S Delta_h, S eps, S u_hat_next,
                                const typename T::VecMu& mu, const typename T::VecW& W, const typename T::VecN2& sv,
                                const typename T::VecR& x_rm, const typename T::VecNC& eta,
                                const typename T::VecNE& E_hat, const typename T::VecF& x_h,
                                const typename T::MatFW& X_phi, bool filtered, bool composite,
                                bool learn) const noexcept {
        const State<T>& s = s_;
        // Finite: what the bounds below do not cover. Those cover x_rm, eta, E_hat, v and u_cmd
        // (NaN and ±Inf fail |x| <= bound), and v = v_rm + v_dc - v_ad is finite only if its terms are.
        using linalg::zero_sum;
        S zero = S(0) * v_h + S(0) * u_hat_next;
        if (learn) zero = zero + linalg::zero_sum_any(W);
        if (filtered) zero = zero + S(0) * Delta_h + S(0) * eps + zero_sum(x_h);
        if (learn && composite) zero = zero + zero_sum(X_phi);
        if (!(zero == S(0))) return false;  // an output or new state not finite (linalg::zero_sum)
        // Nor beyond what set_state accepts: every state step reaches is one it can restore.
        const StateBounds<S>& b = bounds_;
        using linalg::all_within;
        // Each test into a bool, then & (not &&): one branch for all of them.
        const bool in_x_rm = all_within(x_rm, b.x_rm), in_eta = all_within(eta, b.eta),
                   in_E_hat = all_within(E_hat, b.E_hat), in_v = std::abs(v) <= b.v_hist,
                   in_y = std::abs(y) <= b.y_hist(), in_u = std::abs(u_cmd) <= b.u_hist() && std::abs(u_cmd) <= b.u_last();
        if (!(in_x_rm & in_eta & in_E_hat & in_v & in_y & in_u)) return false;
        if constexpr (T::fcap > 0)
            if (filtered && !(all_within(x_h, filter_bound_) && (!(learn && composite) || all_within(X_phi, filter_bound_))))
                return false;
        // V's new values finite (after the bounds: its bound takes |y| within b.y_hist()).
        if (learn && !nn::update_V_finite(p_, s.V, mu, sv, v_s_bound_)) return false;
        return true;
    }

    // Stores an admissible step: the new states, the histories and the telemetry.
    // (Without a filter, FCAP = 0, the filter's values are not stored: maybe unused.)
    AOFC_INLINE void commit(S y, S y_rm, S v_rm, S v_dc, S v_ad, S v, S u_cmd, S u_hat, S v_h,
                            [[maybe_unused]] S Delta_h, [[maybe_unused]] S eps, S nn_gain, S u_hat_next,
                            S nn_gain_next, const typename T::VecNM& e_m, const typename T::VecMu& mu,
                            const typename T::VecW& W, const typename T::VecN2& sv, const typename T::VecR& x_rm,
                            const typename T::VecNC& eta, const typename T::VecNE& E_hat,
                            [[maybe_unused]] const typename T::VecF& x_h,
                            [[maybe_unused]] const typename T::MatFW& X_phi, [[maybe_unused]] bool filtered,
                            [[maybe_unused]] bool composite, bool learn, Status extra) noexcept {
        State<T>& s = s_;
        // Commit: nothing below can fail. Every stored value flushed; the weights projected back
        // into their balls (an unchanged W, V is inside already: the NN off changes neither).
        using linalg::flush;
        using linalg::flush_into;
        Status guards = kOk;
        if (learn) {
            if (linalg::flush_project_copy(W, s.W, p_.W_max)) guards |= kWProjected;
            const bool projected = nn::update_V_flush_project(p_, v_rows_, zero_anchors_, s.V, mu, sv, v_near_);
            if (projected) guards |= kVProjected;
            if constexpr (T::fcap > 0)
                if (composite) flush_into(X_phi, s.X_phi);
        }
        if constexpr (T::fcap > 0)
            if (filtered) flush_into(x_h, s.x_h);
        flush_into(x_rm, s.x_rm);
        flush_into(eta, s.eta);
        flush_into(E_hat, s.E_hat);
        s.u_hat = flush(u_hat_next);
        s.u_last = u_cmd;  // returned as is on a rejected sample; never enters arithmetic
        s.nn_gain = flush(nn_gain_next);
        s.head_h = State<T>::ring(s.head_h + 1, T::hcap);
        s.v_ring(s.head_h) = flush(v);
        s.y_ring(s.head_h) = y;
        s.head_d = State<T>::ring(s.head_d + 1, T::dcap);
        s.u_ring(s.head_d) = flush(u_cmd);
        Tel& t = tel_;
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
        if constexpr (T::fcap > 0) {
            t.Delta_h_hat = Delta_h;
            t.eps = eps;
        }
        t.status = guards | extra;
    }

    // The safe state holds the measurements: only when they are within the state bounds.
    AOFC_NOINLINE bool safe_state_possible(S y, const typename T::VecNYB& ybar) const noexcept {
        bool ok = std::abs(y) <= bounds_.x_rm && std::abs(y) <= bounds_.y_hist();
        for (int i = 0; i < T::n_ybar; ++i) {
            bool done = false;
            for (int j = 0; j < T::r; ++j) {
                const S c = p_.C_e(1 + i, j);
                if (!done && c != S(0)) {
                    ok = ok && std::abs(ybar(i) / c) <= bounds_.x_rm;
                    done = true;
                }
            }
        }
        return ok;
    }

    // The safe state: NN out and its weights at W0, V0; the reference model at the measurements
    // (y_RM = y, and the derivative that row 1 + i of C_e picks, its first non-zero, from ȳ_i), so
    // e_m = 0; compensator and observer at zero; the NN's history at y and v = 0. The actuator
    // model, its delay line and the last command are the actuator's and stay.
    AOFC_NOINLINE void take_safe_state(S y, const typename T::VecNYB& ybar) noexcept {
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
        clear_filters();
    }

    void clear_filters() noexcept {
        if constexpr (T::fcap > 0) {
            s_.x_h.setZero();
            s_.X_phi.setZero();
        }
    }

    // Every entry of the rows in use (the filter's n_f) within bound.
    template <class M>
    bool within_used(const M& m, S bound) const noexcept {
        bool ok = true;
        for (Eigen::Index i = 0; i < m.rows(); ++i)
            for (Eigen::Index j = 0; j < m.cols(); ++j)
                ok = ok && (i >= p_.filter_order || std::abs(m(i, j)) <= bound);
        return ok;
    }

    S reject(Status status) noexcept {
        tel_.status = status;
        return s_.u_last;
    }

    Params<T> p_{};
    StateBounds<S> bounds_{};
    State<T> s_{};
    Tel tel_{};
    S v_s_bound_ = S(0);  // nn::v_finite_s_bound, for nn::update_V_finite
    int rejections_ = 0;
    // The members marked AOFC_LANES_MEMBER are empty without vector registers. Their order is the
    // storage layout that c_api.storage_bytes models (NAME_t).
    AOFC_LANES_MEMBER nn::StepTaps<T> taps_{};  // μ's ring offsets for nn_spacing (init)
    bool ready_ = false;
    bool v_near_ = false;  // the last commit's ‖V‖ not clearly inside V_max: which code, never which bits
    AOFC_LANES_MEMBER nn::ZeroAnchors zero_anchors_{};  // every anchor W0, V0 is +0 (init)
    [[no_unique_address]] typename T::ScalarF filter_bound_{};  // on x_h, X_phi (filter_bound); empty with FCAP = 0
    AOFC_LANES_MEMBER nn::VRows<T> v_rows_{};  // λ_V, g_V as lanes, for update_V (init)
    AOFC_LANES_MEMBER linear_rows::Rows<T> rows_{};  // the linear blocks' rows by the vector they multiply (init)
    AOFC_LANES_MEMBER input_bounds::Max<T> in_max_{};  // step's input test (init)
};

}  // namespace aofc
