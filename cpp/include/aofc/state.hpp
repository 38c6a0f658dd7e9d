// What a controller holds between steps and what it says about a step: the telemetry, the
// internal state (rings), the checkpoint (the same state, histories newest first: the format that
// Python's state() dict, the checkpoint text file and a flight program share) and its bounds.
#pragma once

#include "hints.hpp"
#include "linalg.hpp"
#include "params.hpp"
#include "status.hpp"
#include "traits.hpp"

// X(name, meaning): the signals of one step, in the order of aofc_rt.spec.TELEMETRY (status last).
#define AOFC_TELEMETRY(X) AOFC_TELEMETRY_CORE(X) AOFC_TELEMETRY_FILTER(X)

// The signals every controller stores.
#define AOFC_TELEMETRY_CORE(X)                                                      \
    X(e, "tracking error e = y_RM - y (eq. 17)")                                    \
    X(v_rm, "reference model pseudo-control (eq. 24)")                              \
    X(v_dc, "compensator output (eq. 27)")                                          \
    X(v_ad, "NN output times its share nn_gain (eq. 39)")                           \
    X(v, "pseudo-control v = v_rm + v_dc - v_ad (eq. 16)")                          \
    X(v_h, "hedge (eq. 49)")                                                        \
    X(u_cmd, "actuator command (eq. 13)")                                           \
    X(u_hat, "actuator model position before this step")                            \
    X(y_rm, "reference model output before this step")                              \
    X(nn_gain, "share of the NN in v: ramps between 0 and 1 on engage/disengage")

// The filter's signals (the last of AOFC_TELEMETRY): stored only where FCAP > 0 (TelemetryFilter).
#define AOFC_TELEMETRY_FILTER(X)                                                \
    X(Delta_h_hat, "Δ_h estimate F[...] (estimator.hpp; 0 without a filter)")   \
    X(eps, "composite law's fit error ε = Wᵀφ - Δ̂_h (0 in the other modes)")

// X(name, type, shape, meaning): every entry of a checkpoint, in the order of aofc_rt.spec.STATE.
// shape: Dims names or numbers; len_v_hist, len_y_hist and act_delay follow from the parameters.
#define AOFC_CHECKPOINT(X)                                                           \
    X(x_rm, VecR, "r", "reference model state [y_RM, …, y_RM^(r-1)]")                \
    X(eta, VecNC, "n_c", "compensator state")                                        \
    X(E_hat, VecNE, "n_e", "observer estimate Ê of E = [e, …, e^(r-1), η]")          \
    X(W, VecW, "n_w", "output weights, the output bias first")                       \
    X(V, MatV, "n_mu,n2", "input weights, row 0 the hidden biases")                  \
    X(v_hist, VecH, "len_v_hist", "v[k-1], v[k-2], … (newest first)")                \
    X(y_hist, VecH, "len_y_hist", "y[k-1], y[k-2], … (newest first)")                \
    X(u_hist, VecD, "act_delay", "u_cmd[k-1], u_cmd[k-2], … (newest first)")         \
    X(u_hat, Scalar, "1", "actuator model position")                                 \
    X(u_last, Scalar, "1", "last valid command (returned on a rejected sample)")     \
    X(nn_gain, Scalar, "1", "share of the NN in v, in [0, 1]")                       \
    X(nn_on, Scalar, "1", "1 if the NN is engaged (nn_gain ramps to 1), else 0")      \
    X(x_h, VecF, "n_f", "Δ_h estimate's filter state")                               \
    X(X_phi, MatFW, "n_f,n_w", "filtered regressor φ = F[σ̄]: F's states, a column per weight")

namespace aofc {

template <class T>
Sizes sizes_of(const Params<T>& p) noexcept {
    return {T::dims, p.len_v_hist(), p.len_y_hist(), p.act_delay, p.filter_order};
}

// The filter's telemetry: members where FCAP > 0; without a filter constant zeros that take no
// room (static members of an empty base), read as t.Delta_h_hat all the same.
template <typename S, bool kFilter>
struct TelemetryFilter {
#define AOFC_TELEMETRY_DECLARE(name, doc) S name = S(0);
    AOFC_TELEMETRY_FILTER(AOFC_TELEMETRY_DECLARE)
#undef AOFC_TELEMETRY_DECLARE
};
template <typename S>
struct TelemetryFilter<S, false> {
#define AOFC_TELEMETRY_DECLARE(name, doc) static constexpr S name = S(0);
    AOFC_TELEMETRY_FILTER(AOFC_TELEMETRY_DECLARE)
#undef AOFC_TELEMETRY_DECLARE
};

template <typename S, bool kFilter = true>
struct Telemetry : TelemetryFilter<S, kFilter> {
#define AOFC_TELEMETRY_DECLARE(name, doc) S name = S(0);
    AOFC_TELEMETRY_CORE(AOFC_TELEMETRY_DECLARE)
#undef AOFC_TELEMETRY_DECLARE
    Status status = kOk;
};

// The filters' states (estimator.hpp): the Δ_h estimate's x_h (n_f entries in use) and φ = F[σ̄]'s
// X_phi (a column per output weight), where FCAP > 0; else an empty base (no RAM).
template <class T, bool kFilter = (T::fcap > 0)>
struct StateFilter {
    typename T::VecF x_h;
    typename T::MatFW X_phi;
};
template <class T>
struct StateFilter<T, false> {};

// The internal state. The histories are ring buffers; history(k) reads k samples back.
template <class T>
struct State : StateFilter<T> {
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

    // i mod cap for 0 <= i < 2 cap, in unsigned arithmetic: a power-of-two capacity is one AND.
    static int ring(int i, int cap) noexcept {
        return static_cast<int>(static_cast<unsigned>(i) % static_cast<unsigned>(cap));
    }
    S v_hist(int j) const noexcept { return v_ring(ring(head_h - j + T::hcap, T::hcap)); }
    S y_hist(int j) const noexcept { return y_ring(ring(head_h - j + T::hcap, T::hcap)); }
    S u_hist(int j) const noexcept { return u_ring(ring(head_d - j + T::dcap, T::dcap)); }
};

// A checkpoint: fixed size, histories newest first with len_v_hist(), len_y_hist() and act_delay
// entries in use (the rest zero), and the parameters those lengths were taken under.
template <class T>
struct Checkpoint {
    using S = typename T::Scalar;
#define AOFC_CHECKPOINT_DECLARE(name, type, shape, doc) typename T::type name{};
    AOFC_CHECKPOINT(AOFC_CHECKPOINT_DECLARE)
#undef AOFC_CHECKPOINT_DECLARE
    int nn_spacing = 0, act_delay = 0, filter_order = 0;

    int len_v_hist() const noexcept { return aofc::len_v_hist(T::dims, nn_spacing); }
    int len_y_hist() const noexcept { return aofc::len_y_hist(T::dims, nn_spacing); }
    Sizes sizes() const noexcept { return {T::dims, len_v_hist(), len_y_hist(), act_delay, filter_order}; }
};

// A checkpoint entry beyond state_limit() / g, g the largest absolute row sum of the parameters that
// multiply it in step (at least 1), is refused by set_state: no product sum of it exceeds the
// limit, so a restored state is one that step can compute on with room for the rest of the step.
template <typename S>
constexpr S state_limit() noexcept { return sizeof(S) >= 8 ? S(1e150) : S(1e18); }

// Bounds on |each entry|. Three follow from the others and are not stored (a controller's RAM):
// y enters μ as v does; u_hist enters only act_alpha (u_del - û), act_alpha <= 1; u_last never.
template <typename S>
struct StateBounds {
    S x_rm, eta, E_hat, v_hist;
    S y_hist() const noexcept { return v_hist; }
    static constexpr S u_hist() noexcept { return state_limit<S>(); }
    static constexpr S u_last() noexcept { return state_limit<S>(); }
};

template <class T>
AOFC_COLD StateBounds<typename T::Scalar> state_bounds(const Params<T>& p) noexcept {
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
    return b;
}

// The bound on x_h and X_phi (estimator.hpp), as state_bounds': only where FCAP > 0.
template <class T>
AOFC_COLD typename T::Scalar filter_bound(const Params<T>& p) noexcept {
    using S = typename T::Scalar;
    const auto big = [](S a, S b) { return a < b ? b : a; };
    using linalg::abs_sum;
    using linalg::max_abs_row_sum;
    return state_limit<S>() / big(big(big(big(S(1), abs_sum(p.c_h)), max_abs_row_sum(p.Phi_h)), abs_sum(p.c_F)),
                                  max_abs_row_sum(p.Phi_F));
}

}  // namespace aofc
