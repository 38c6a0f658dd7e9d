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

    S v_hist(int j) const noexcept { return v_ring((head_h - j + T::hcap) % T::hcap); }
    S y_hist(int j) const noexcept { return y_ring((head_h - j + T::hcap) % T::hcap); }
    S u_hist(int j) const noexcept { return u_ring((head_d - j + T::dcap) % T::dcap); }
};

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
        ready_ = true;
        reset();
        return c;
    }

    bool ready() const noexcept { return ready_; }
    const Params<T>& params() const noexcept { return p_; }
    const State<T>& state() const noexcept { return s_; }
    const Telemetry<S>& telemetry() const noexcept { return tel_; }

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
        tel_ = Telemetry<S>{};
    }

    // Engage or disengage the NN at run time: its share of v ramps by nn_fade_step per sample, so
    // the command has no jump. Weights adapt while the share is above zero and freeze at zero.
    void engage(bool on) noexcept { s_.nn_on = on; }

    // Restores a checkpoint taken with state(). Refused, changing nothing, if a value is not finite
    // or outside what the controller can reach (heads, actuator position, NN share, weight norms).
    ParamCheck set_state(const State<T>& st) noexcept {
        using linalg::all_finite;
        using linalg::finite;
        if (!ready_) return {Result::kOutOfRange, "state", "controller not initialised"};
        if (!all_finite(st.x_rm)) return {Result::kNonFinite, "x_rm", "must be finite"};
        if (!all_finite(st.eta)) return {Result::kNonFinite, "eta", "must be finite"};
        if (!all_finite(st.E_hat)) return {Result::kNonFinite, "E_hat", "must be finite"};
        if (!all_finite(st.W)) return {Result::kNonFinite, "W", "must be finite"};
        if (!all_finite(st.V)) return {Result::kNonFinite, "V", "must be finite"};
        if (!all_finite(st.v_ring)) return {Result::kNonFinite, "v_hist", "must be finite"};
        if (!all_finite(st.y_ring)) return {Result::kNonFinite, "y_hist", "must be finite"};
        if (!all_finite(st.u_ring)) return {Result::kNonFinite, "u_hist", "must be finite"};
        if (!finite(st.u_hat) || !finite(st.u_last) || !finite(st.nn_gain))
            return {Result::kNonFinite, "u_hat, u_last, nn_gain", "must be finite"};
        if (st.head_h < 0 || st.head_h >= T::hcap || st.head_d < 0 || st.head_d >= T::dcap)
            return {Result::kOutOfRange, "head", "ring index out of range"};
        if (!(st.u_hat >= -p_.act_pos && st.u_hat <= p_.act_pos))
            return {Result::kOutOfRange, "u_hat", "beyond the actuator position limit"};
        if (!(st.nn_gain >= S(0) && st.nn_gain <= S(1))) return {Result::kOutOfRange, "nn_gain", "must be in [0, 1]"};
        if (!(linalg::frobenius(st.W) <= p_.W_max)) return {Result::kOutOfRange, "W", "norm exceeds W_max"};
        if (!(linalg::frobenius(st.V) <= p_.V_max)) return {Result::kOutOfRange, "V", "norm exceeds V_max"};
        s_ = st;
        return {Result::kOk, nullptr, nullptr};
    }

    // One sample: command y_com, output y, extra measurements ȳ -> actuator command u_cmd.
    S step(S y_com, S y, const typename T::VecNYB& ybar_in) noexcept {
        using linalg::dot;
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
        for (int j = 0; j < T::n_v; ++j) mu(1 + j) = p_.mu_scale(1 + j) * s.v_hist(j * p_.d);
        mu(1 + T::n_v) = p_.mu_scale(1 + T::n_v) * y;
        for (int j = 1; j < T::n1; ++j) mu(1 + T::n_v + j) = p_.mu_scale(1 + T::n_v + j) * s.y_hist(j * p_.d - 1);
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
        const bool ok = zero == S(0);  // every output and new state finite (linalg::zero_sum)
        if (!ok) return reject(kNonFiniteInternal);
        if (linalg::project(n.W, p_.W_max)) guards |= kWProjected;
        if (linalg::project(n.V, p_.V_max)) guards |= kVProjected;

        linalg::flush_into(n.x_rm, s_.x_rm);
        linalg::flush_into(n.eta, s_.eta);
        linalg::flush_into(n.E_hat, s_.E_hat);
        linalg::flush_into(n.W, s_.W);
        linalg::flush_into(n.V, s_.V);
        s_.u_hat = flush(n.u_hat);
        s_.u_last = u_cmd;  // returned as is on a rejected sample; never enters arithmetic
        s_.nn_gain = flush(n.nn_gain);
        s_.head_h = (s_.head_h + 1) % T::hcap;
        s_.v_ring(s_.head_h) = flush(v);
        s_.y_ring(s_.head_h) = y;
        s_.head_d = (s_.head_d + 1) % T::dcap;
        s_.u_ring(s_.head_d) = flush(u_cmd);

        tel_.e = e_m(0);
        tel_.v_rm = v_rm;
        tel_.v_dc = v_dc;
        tel_.v_ad = v_ad;
        tel_.v = v;
        tel_.v_h = v_h;
        tel_.u_cmd = u_cmd;
        tel_.u_hat = u_hat;
        tel_.y_rm = y_rm;
        tel_.nn_gain = nn_gain;
        tel_.status = guards;
        return u_cmd;
    }

private:
    S reject(std::uint32_t status) noexcept {
        tel_.status = status;
        return s_.u_last;
    }

    Params<T> p_{};
    State<T> s_{};
    State<T> next_{};
    Telemetry<S> tel_{};
    bool ready_ = false;
};

}  // namespace aofc
