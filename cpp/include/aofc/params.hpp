// Every number step() needs, computed by the design (python/aofc_rt/design.py, same names).
#pragma once

#include "linalg.hpp"
#include "status.hpp"

// Every field of Params with its kind, M(atrix), V(ector) or S(calar), in the order of
// aofc_rt.design.PARAM_NAMES; the loaders (binding, design files) expand it. The integer and bool
// fields act_delay, nn_spacing, adaptive, hedge follow separately.
#define AOFC_PARAM_FIELDS(M, V, S)                                                                    \
    M(Phi_rm) M(Gamma_rm) V(rm_a) S(rm_b) V(a) S(b0) S(inv_v) S(inv_y) V(inv_ybar) S(hedge_gain)      \
    M(C_e) M(Phi_c) M(Gamma_c) V(c_c) V(d_c) M(Phi_o) M(Gamma_o) V(PB) V(a_sigma) V(mu_scale) V(W0)  \
    M(V0) V(lambda_W) V(g_W) V(lambda_V) V(g_V) S(act_alpha) S(act_rate_step) S(act_pos)             \
    S(y_com_max) S(y_max) V(ybar_max) S(W_max) S(V_max) S(nn_fade_step)

namespace aofc {

template <class T>
struct Params {
    using S = typename T::Scalar;
    // Reference model (eq. 50-51), ZOH; y_RM^(r) = rm_b y_com - rm_a · x_RM.
    typename T::MatRR Phi_rm;
    typename T::MatR2 Gamma_rm;  // columns: y_com, v_h
    typename T::VecR rm_a;
    S rm_b;
    // Desired dynamics (eq. 8-9) and inversion (eq. 13): u = inv_v v - inv_y y - inv_ybar · ȳ.
    typename T::VecR a;
    S b0;
    S inv_v, inv_y;
    typename T::VecNYB inv_ybar;
    S hedge_gain;                // d_r / b0 (eq. 49)
    typename T::MatMR C_e;       // e_m = C_e x_RM - [y, ȳ]
    // Compensator (eq. 27), ZOH.
    typename T::MatCC Phi_c;
    typename T::MatCM Gamma_c;
    typename T::VecNC c_c;
    typename T::VecNM d_c;
    // Error observer (eq. 33), ZOH of (Ā - K C̄, K); PB = P B̄ (eq. 64, 66).
    typename T::MatEE Phi_o;
    typename T::MatEZ Gamma_o;
    typename T::VecNE PB;
    // NN (eq. 36-39, 66, 79).
    typename T::VecN2 a_sigma;
    typename T::VecMu mu_scale;
    typename T::VecW W0;
    typename T::MatV V0;
    typename T::VecW lambda_W, g_W;  // exp(-Γ_W k T), (1 - λ)/k
    typename T::VecMu lambda_V, g_V;
    // Controller actuator model for PCH (Fig. 2).
    S act_alpha;       // 1 - exp(-T/τ)
    S act_rate_step;   // rate limit × T
    S act_pos;         // position limit
    int act_delay;     // [samples]
    int nn_spacing;    // NN input spacing d [samples] (eq. 38)
    bool adaptive;     // NN engaged at reset
    bool hedge;        // PCH on
    // Guards: samples beyond these bounds are rejected (may be +Inf); weights are kept within
    // Frobenius norms W_max, V_max by scaling back (a projection onto the ball).
    S y_com_max, y_max;
    typename T::VecNYB ybar_max;
    S W_max, V_max;
    S nn_fade_step;    // NN engage/disengage ramp per sample (T / fade time), in (0, 1]

    int len_v_hist() const noexcept { return (T::n_v - 1) * nn_spacing + 1; }
    int len_y_hist() const noexcept { return (T::n1 - 1) * nn_spacing; }

    ParamCheck validate() const noexcept {
        using linalg::all_finite;
        using linalg::finite;
#define AOFC_FINITE(x) \
    if (!all_finite(x)) return {Result::kNonFinite, #x, "must be finite"};
#define AOFC_FINITE_S(x) \
    if (!finite(x)) return {Result::kNonFinite, #x, "must be finite"};
        AOFC_FINITE(Phi_rm) AOFC_FINITE(Gamma_rm) AOFC_FINITE(rm_a) AOFC_FINITE_S(rm_b)
        AOFC_FINITE(a) AOFC_FINITE_S(b0) AOFC_FINITE_S(inv_v) AOFC_FINITE_S(inv_y)
        AOFC_FINITE(inv_ybar) AOFC_FINITE_S(hedge_gain) AOFC_FINITE(C_e)
        AOFC_FINITE(Phi_c) AOFC_FINITE(Gamma_c) AOFC_FINITE(c_c) AOFC_FINITE(d_c)
        AOFC_FINITE(Phi_o) AOFC_FINITE(Gamma_o) AOFC_FINITE(PB)
        AOFC_FINITE(a_sigma) AOFC_FINITE(mu_scale) AOFC_FINITE(W0) AOFC_FINITE(V0)
        AOFC_FINITE(lambda_W) AOFC_FINITE(g_W) AOFC_FINITE(lambda_V) AOFC_FINITE(g_V)
        AOFC_FINITE_S(act_alpha) AOFC_FINITE_S(act_rate_step) AOFC_FINITE_S(act_pos)
#undef AOFC_FINITE
#undef AOFC_FINITE_S
        if (!(y_com_max > S(0))) return {Result::kOutOfRange, "y_com_max", "must be positive"};
        if (!(y_max > S(0))) return {Result::kOutOfRange, "y_max", "must be positive"};
        for (Eigen::Index i = 0; i < ybar_max.size(); ++i)
            if (!(ybar_max(i) > S(0))) return {Result::kOutOfRange, "ybar_max", "must be positive"};
        if (!(W_max > S(0)) || !finite(W_max)) return {Result::kOutOfRange, "W_max", "must be positive and finite"};
        if (!(V_max > S(0)) || !finite(V_max)) return {Result::kOutOfRange, "V_max", "must be positive and finite"};
        if (!(nn_fade_step > S(0) && nn_fade_step <= S(1))) return {Result::kOutOfRange, "nn_fade_step", "must be in (0, 1]"};
        if (!(linalg::frobenius(W0) <= W_max)) return {Result::kOutOfRange, "W0", "norm exceeds W_max"};
        if (!(linalg::frobenius(V0) <= V_max)) return {Result::kOutOfRange, "V0", "norm exceeds V_max"};
        if (b0 == S(0)) return {Result::kOutOfRange, "b0", "must be non-zero"};
        if (!(act_alpha > S(0) && act_alpha <= S(1))) return {Result::kOutOfRange, "act_alpha", "must be in (0, 1]"};
        if (!(act_rate_step > S(0))) return {Result::kOutOfRange, "act_rate_step", "must be positive"};
        if (!(act_pos > S(0))) return {Result::kOutOfRange, "act_pos", "must be positive"};
        for (Eigen::Index i = 0; i < lambda_W.size(); ++i)
            if (!(lambda_W(i) >= S(0) && lambda_W(i) <= S(1))) return {Result::kOutOfRange, "lambda_W", "must be in [0, 1]"};
        for (Eigen::Index i = 0; i < lambda_V.size(); ++i)
            if (!(lambda_V(i) >= S(0) && lambda_V(i) <= S(1))) return {Result::kOutOfRange, "lambda_V", "must be in [0, 1]"};
        if (act_delay < 0) return {Result::kOutOfRange, "act_delay", "must be >= 0"};
        if (act_delay > T::dcap) return {Result::kCapacity, "act_delay", "exceeds the compiled capacity DCAP"};
        if (nn_spacing < 1) return {Result::kOutOfRange, "nn_spacing", "must be >= 1"};
        if (nn_spacing > T::hcap || len_y_hist() > T::hcap || len_v_hist() > T::hcap)
            return {Result::kCapacity, "nn_spacing", "NN history exceeds the compiled capacity HCAP"};
        return {Result::kOk, nullptr, nullptr};
    }
};

}  // namespace aofc
