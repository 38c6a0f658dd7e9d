// Every number step() needs, computed by the design (python/aofc_rt/design.py, same names).
#pragma once

#include <cstdint>
#include <limits>

#include "hints.hpp"
#include "linalg.hpp"
#include "status.hpp"
#include "traits.hpp"

// X(name, kind, type, shape, meaning): every field of Params, once, in the order of the design
// text format and aofc_rt.spec.PARAMS. kind: real (finite), bound (> 0, may be +Inf: no bound),
// count (a whole number), flag (0 or 1). type: its Traits storage type (count: int or a narrower
// integer, flag: bool; the adaptation and filter counts are bytes in the padding after the flags).
// shape: its dimensions as names of Dims members or numbers, "" for a scalar.
#define AOFC_PARAMS(X) AOFC_PARAMS_CORE(X) AOFC_PARAMS_FILTER(X)

// Every controller's fields (Params' own members).
#define AOFC_PARAMS_CORE(X)                                                                            \
    X(Phi_rm, real, MatRR, "r,r", "reference model (eq. 50-51), ZOH")                                \
    X(Gamma_rm, real, MatR2, "r,2", "reference model input matrix; columns: y_com, v_h")              \
    X(rm_a, real, VecR, "r", "y_RM^(r) = rm_b y_com - rm_a · x_RM")                                   \
    X(rm_b, real, Scalar, "", "reference model command gain")                                         \
    X(a, real, VecR, "r", "desired dynamics a_0 … a_{r-1} (eq. 8-9)")                                 \
    X(b0, real, Scalar, "", "desired dynamics gain b0 (eq. 8-9)")                                     \
    X(inv_v, real, Scalar, "", "inversion (eq. 13): u = inv_v v - inv_y y - inv_ybar · ȳ")             \
    X(inv_y, real, Scalar, "", "inversion gain on y")                                                 \
    X(inv_ybar, real, VecNYB, "n_ybar", "inversion gains on ȳ")                                       \
    X(hedge_gain, real, Scalar, "", "d_r / b0 (eq. 49)")                                              \
    X(C_e, real, MatMR, "n_m,r", "e_m = C_e x_RM - [y, ȳ] (remark 3)")                                \
    X(Phi_c, real, MatCC, "n_c,n_c", "compensator (eq. 27), ZOH")                                     \
    X(Gamma_c, real, MatCM, "n_c,n_m", "compensator input matrix")                                    \
    X(c_c, real, VecNC, "n_c", "compensator output row")                                              \
    X(d_c, real, VecNM, "n_m", "compensator feedthrough")                                             \
    X(Phi_o, real, MatEE, "n_e,n_e", "error observer (eq. 33): ZOH of (Ā - K C̄, K)")                 \
    X(Gamma_o, real, MatEZ, "n_e,n_z", "error observer input matrix")                                 \
    X(PB, real, VecNE, "n_e", "P B̄ (eq. 64, 66)")                                                    \
    X(a_sigma, real, VecN2, "n2", "activation potentials (eq. 79)")                                   \
    X(mu_scale, real, VecMu, "n_mu", "NN input scaling")                                              \
    X(W0, real, VecW, "n_w", "output weights' σ-modification centre and initial value")               \
    X(V0, real, MatV, "n_mu,n2", "input weights' σ-modification centre and initial value")            \
    X(lambda_W, real, VecW, "n_w", "exp(-Γ_W k T) (eq. 66, exact in the leakage)")                    \
    X(g_W, real, VecW, "n_w", "(1 - λ_W)/k")                                                          \
    X(lambda_V, real, VecMu, "n_mu", "exp(-Γ_V k T)")                                                 \
    X(g_V, real, VecMu, "n_mu", "(1 - λ_V)/k")                                                        \
    X(act_alpha, real, Scalar, "", "PCH actuator model (Fig. 2): 1 - exp(-T/τ)")                      \
    X(act_rate_step, real, Scalar, "", "rate limit × T")                                              \
    X(act_pos, real, Scalar, "", "position limit")                                                    \
    X(act_delay, count, int, "", "actuator model delay [samples]")                                    \
    X(nn_spacing, count, int, "", "NN input spacing d [samples] (eq. 38)")                            \
    X(adaptive, flag, bool, "", "NN engaged at reset")                                                \
    X(hedge, flag, bool, "", "PCH on")                                                                \
    X(adaptation, count, std::int8_t, "", "0 the paper's weight law, 1 composite (+ a fit to Δ̂_h), 2 observer: v_ad = Δ̂_h")   \
    X(filter_order, count, std::int8_t, "", "order n_f of the low-pass F in the Δ_h estimate (0: no estimate)")  \
    X(y_com_max, bound, Scalar, "", "commands beyond it are rejected")                                \
    X(y_max, bound, Scalar, "", "outputs beyond it are rejected")                                     \
    X(ybar_max, bound, VecNYB, "n_ybar", "extra measurements beyond it are rejected")                 \
    X(W_max, real, Scalar, "", "‖W‖_F is kept within it by scaling back (projection onto the ball)")  \
    X(V_max, real, Scalar, "", "‖V‖_F is kept within it")                                             \
    X(nn_fade_step, real, Scalar, "", "NN engage/disengage ramp per sample (T / fade time), in (0, 1]")

// The Δ_h estimate's and the regressor's filter (beyond the paper; estimator.hpp): members of the
// base FilterParams where FCAP > 0; with FCAP = 0 that base is empty (no RAM, no code).
#define AOFC_PARAMS_FILTER(X)                                                                          \
    X(Phi_h, real, MatFF, "n_f,n_f", "Δ_h estimate (estimator.hpp): F times the inversion model's residual, ZOH")  \
    X(Gamma_h, real, MatFZ, "n_f,n_zeta", "its input matrix; columns: ζ = [y, ȳ, û]")                \
    X(c_h, real, VecF, "n_f", "Δ̂_h = c_h · x_h + d_h · ζ")                                          \
    X(d_h, real, VecZetaF, "n_zeta_f", "its feedthrough (length n_zeta when n_f > 0, else 0)")         \
    X(Phi_F, real, MatFF, "n_f,n_f", "F alone, for the regressor φ = F[σ̄] of the composite law, ZOH")  \
    X(Gamma_F, real, VecF, "n_f", "its input vector")                                                 \
    X(c_F, real, VecF, "n_f", "φ_j = c_F · X_phi[:, j]")                                              \
    X(gamma_c_dt, real, Scalar, "", "Γ_c T: the composite law's fit gain times the sample time")

#define AOFC_PARAM_TYPE_real(type) typename T::type
#define AOFC_PARAM_TYPE_bound(type) typename T::type
#define AOFC_PARAM_TYPE_count(type) type
#define AOFC_PARAM_TYPE_flag(type) bool

namespace aofc {

// A whole number into a count field of a narrower type, saturated: a value out of the type's range
// stays out of the field's valid range, so validate refuses it instead of a wrapped, valid value.
template <class I>
constexpr I count_cast(long long v) noexcept {
    using L = std::numeric_limits<I>;
    return v < static_cast<long long>(L::min()) ? L::min() : v > static_cast<long long>(L::max()) ? L::max() : static_cast<I>(v);
}

namespace linalg {
// An Unused field (a filter scalar with FCAP = 0) passes every check.
inline bool finite_all(Unused) noexcept { return true; }
}  // namespace linalg

namespace detail {
// Whether a shape string names the filter's run-time order (n_f, n_zeta_f): those fields are used
// only in part when n_f < FCAP. Evaluated at compile time on the X-macro's literals.
constexpr bool filter_sized(const char* s) noexcept {
    for (int i = 0; s[i] != '\0'; ++i)
        if (s[i] == 'n' && s[i + 1] == '_' && s[i + 2] == 'f' && (s[i + 3] == '\0' || s[i + 3] == ','))
            return true;
    for (int i = 0; s[i] != '\0'; ++i)
        if (s[i] == '_' && s[i + 1] == 'f' && s[i + 2] == '\0') return true;
    return false;
}
}  // namespace detail

// The filter's fields where FCAP > 0; else each an Unused static (an empty base: no room in Params,
// and code that names p.Phi_h still compiles; the step never reaches it).
template <class T, bool kFilter = (T::fcap > 0)>
struct FilterParams {
// NOLINTNEXTLINE(bugprone-macro-parentheses): name is a member's name
#define AOFC_PARAM_DECLARE(name, kind, type, shape, doc) AOFC_PARAM_TYPE_##kind(type) name{};
    AOFC_PARAMS_FILTER(AOFC_PARAM_DECLARE)
#undef AOFC_PARAM_DECLARE
};
template <class T>
struct FilterParams<T, false> {
#define AOFC_PARAM_DECLARE(name, kind, type, shape, doc) static inline Unused name{};
    AOFC_PARAMS_FILTER(AOFC_PARAM_DECLARE)
#undef AOFC_PARAM_DECLARE
};

template <class T>
struct Params : FilterParams<T> {
    using S = typename T::Scalar;
// NOLINTNEXTLINE(bugprone-macro-parentheses): name is a member's name
#define AOFC_PARAM_DECLARE(name, kind, type, shape, doc) AOFC_PARAM_TYPE_##kind(type) name{};
    AOFC_PARAMS_CORE(AOFC_PARAM_DECLARE)
#undef AOFC_PARAM_DECLARE
#define AOFC_PARAM_USING(name, kind, type, shape, doc) using FilterParams<T>::name;
    AOFC_PARAMS_FILTER(AOFC_PARAM_USING)
#undef AOFC_PARAM_USING

    int len_v_hist() const noexcept { return aofc::len_v_hist(T::dims, nn_spacing); }
    int len_y_hist() const noexcept { return aofc::len_y_hist(T::dims, nn_spacing); }

    // Adaptation modes (the adaptation field).
    static constexpr int kPaper = 0, kComposite = 1, kObserver = 2;

    // The sizes of the shape strings under these parameters (the filter's n_f is filter_order).
    Sizes sizes() const noexcept { return {T::dims, len_v_hist(), len_y_hist(), act_delay, filter_order}; }
    // The same for the parameters' own shapes, which never name a history length: safe to take
    // before validate has bounded nn_spacing (the history lengths would overflow for a huge one).
    Sizes param_sizes() const noexcept { return {T::dims, 0, 0, act_delay, filter_order}; }

    // Entries beyond the sizes in use (a filter of order below FCAP) set to zero: init keeps them so.
    AOFC_COLD void clear_unused() noexcept {
        if constexpr (T::fcap > 0) {  // else nothing is sized by n_f
            const Sizes z = param_sizes();
#define AOFC_CLEAR_real(name, shape) \
        if constexpr (detail::filter_sized(shape)) linalg::zero_outside(name, z, shape);
#define AOFC_CLEAR_bound(name, shape)
#define AOFC_CLEAR_count(name, shape)
#define AOFC_CLEAR_flag(name, shape)
#define AOFC_PARAM_CLEAR(name, kind, type, shape, doc) AOFC_CLEAR_##kind(name, shape)
            AOFC_PARAMS(AOFC_PARAM_CLEAR)
#undef AOFC_PARAM_CLEAR
#undef AOFC_CLEAR_real
#undef AOFC_CLEAR_bound
#undef AOFC_CLEAR_count
#undef AOFC_CLEAR_flag
        }
    }

    // Entries beyond the sizes in use are never read (Eigen leaves them uninitialised).
    AOFC_COLD ParamCheck validate() const noexcept {
        using linalg::all_positive;
        using linalg::finite_all;
        // The filter's order first: it sizes the filter's fields.
        if (filter_order < 0) return {Result::kOutOfRange, "filter_order", "must be >= 0"};
        if (filter_order > T::fcap) return {Result::kCapacity, "filter_order", "exceeds the compiled capacity FCAP"};
        [[maybe_unused]] const Sizes z = param_sizes();
        // By kind: every real finite, every bound > 0 (+Inf allowed); counts and flags are typed.
#define AOFC_CHECK_real(name, shape)                                                             \
    if constexpr (!detail::filter_sized(shape)) {                                                \
        if (!finite_all(name)) return {Result::kNonFinite, #name, "must be finite"};             \
    } else if constexpr (T::fcap > 0) {                                                          \
        if (!linalg::finite_used(name, z, shape)) return {Result::kNonFinite, #name, "must be finite"}; \
    }
#define AOFC_CHECK_bound(name, shape) \
    if (!all_positive(name)) return {Result::kOutOfRange, #name, "must be positive"};
#define AOFC_CHECK_count(name, shape)
#define AOFC_CHECK_flag(name, shape)
#define AOFC_PARAM_CHECK(name, kind, type, shape, doc) AOFC_CHECK_##kind(name, shape)
        AOFC_PARAMS(AOFC_PARAM_CHECK)
#undef AOFC_PARAM_CHECK
#undef AOFC_CHECK_real
#undef AOFC_CHECK_bound
#undef AOFC_CHECK_count
#undef AOFC_CHECK_flag
        // Then the ranges (aofc_rt.reference.validate mirrors this order).
        if (!(W_max > S(0))) return {Result::kOutOfRange, "W_max", "must be positive"};
        if (!(V_max > S(0))) return {Result::kOutOfRange, "V_max", "must be positive"};
        if (!(nn_fade_step > S(0) && nn_fade_step <= S(1))) return {Result::kOutOfRange, "nn_fade_step", "must be in (0, 1]"};
        if (!(linalg::frobenius_all(W0) <= W_max)) return {Result::kOutOfRange, "W0", "norm exceeds W_max"};
        if (!(linalg::frobenius_all(V0) <= V_max)) return {Result::kOutOfRange, "V0", "norm exceeds V_max"};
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
        if (!(adaptation >= 0 && adaptation <= 2))
            return {Result::kOutOfRange, "adaptation", "must be 0 (paper), 1 (composite) or 2 (observer)"};
        if (adaptation != 0 && filter_order < 1)
            return {Result::kOutOfRange, "filter_order", "must be >= 1 for the composite law and the observer"};
        if constexpr (T::fcap > 0)
            if (!(gamma_c_dt >= S(0))) return {Result::kOutOfRange, "gamma_c_dt", "must be >= 0"};
        return {Result::kOk, nullptr, nullptr};
    }
};

}  // namespace aofc
