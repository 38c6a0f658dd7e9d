// The hedged-error estimate Δ̂_h and the filtered regressor φ (beyond the paper: the composite
// weight law and the disturbance-observer baseline, docs/paper.md).
//
// Δ_h = Δ + v_h is what v_ad is asked to cancel: y^(r) + Σ a_i y^(i) = b0 (v - v_h + Δ_h), and
// v - v_h is the inversion model (eq. 13) solved for v with the actuator model's û. So
//   Δ̂_h = F[(Σ a_i y^(i)) / b0 - (û + inv_y y + inv_ybar · ȳ) / inv_v],
// each y^(i) above the highest measured derivative taken as a derivative of F's output (F's states),
// never by differencing. One realisation with inputs ζ = [y, ȳ, û], discretised by ZOH (design.py).
// Loops run to the design's order n_f within the capacity FCAP; FCAP = 0 compiles all of it out.
#pragma once

#include "linalg.hpp"
#include "params.hpp"
#include "state.hpp"

namespace aofc {
namespace estimator {

// ζ = [y, ȳ, û]: the estimate's inputs.
template <class T>
inline void zeta(typename T::Scalar y, const typename T::VecNYB& ybar, typename T::Scalar u_hat,
                 typename T::VecZeta& out) noexcept {
    out(0) = y;
    for (int i = 0; i < T::n_ybar; ++i) out(1 + i) = ybar(i);
    out(1 + T::n_ybar) = u_hat;
}

// Δ̂_h = c_h · x_h + d_h · ζ, each sum in order.
template <class T>
inline typename T::Scalar output(const Params<T>& p, const typename T::VecF& x_h, const typename T::VecZeta& z) noexcept {
    using S = typename T::Scalar;
    S cx(0), dz(0);
    for (int i = 0; i < T::fcap; ++i) {
        if (i >= p.filter_order) break;
        cx = cx + p.c_h(i) * x_h(i);
    }
    if constexpr (T::fcap > 0)
        for (int j = 0; j < T::n_zeta; ++j) dz = dz + p.d_h(j) * z(j);
    return cx + dz;
}

// x_h+ = Φ_h x_h + Γ_h ζ (entries beyond n_f zero).
template <class T>
inline void update(const Params<T>& p, const typename T::VecF& x_h, const typename T::VecZeta& z,
                   typename T::VecF& out) noexcept {
    using S = typename T::Scalar;
    const int n = p.filter_order;
    for (int i = 0; i < T::fcap; ++i) {
        S ax(0), bu(0);
        if (i < n) {
            for (int j = 0; j < T::fcap; ++j) {
                if (j >= n) break;
                ax = ax + p.Phi_h(i, j) * x_h(j);
            }
            for (int j = 0; j < T::n_zeta; ++j) bu = bu + p.Gamma_h(i, j) * z(j);
        }
        out(i) = ax + bu;
    }
}

// φ_j = c_F · X_phi[:, j]: F[σ̄_j], σ̄ = [1, σ] (F strictly proper: no feedthrough).
template <class T>
inline typename T::Scalar regressor(const Params<T>& p, const typename T::MatFW& X_phi, int j) noexcept {
    using S = typename T::Scalar;
    S s(0);
    for (int i = 0; i < T::fcap; ++i) {
        if (i >= p.filter_order) break;
        s = s + p.c_F(i) * X_phi(i, j);
    }
    return s;
}

// X_phi+ = Φ_F X_phi + Γ_F σ̄ᵀ, σ̄ = [1, σ] this sample's hidden outputs (entries beyond n_f zero).
template <class T>
inline void regressor_update(const Params<T>& p, const typename T::MatFW& X_phi, const typename T::VecN2& sig,
                             typename T::MatFW& out) noexcept {
    using S = typename T::Scalar;
    const int n = p.filter_order;
    for (int i = 0; i < T::fcap; ++i)
        for (int j = 0; j < T::n_w; ++j) {
            S ax(0);
            if (i < n) {
                for (int l = 0; l < T::fcap; ++l) {
                    if (l >= n) break;
                    ax = ax + p.Phi_F(i, l) * X_phi(l, j);
                }
                ax = ax + p.Gamma_F(i) * (j == 0 ? S(1) : sig(j - 1));
            }
            out(i, j) = ax;
        }
}

}  // namespace estimator
}  // namespace aofc
