// Linear observer of the tracking error dynamics (eq. 32-33).
#pragma once

#include "linalg.hpp"
#include "params.hpp"

namespace aofc {
namespace observer {

// z = [e_m, η] (eq. 32): the measured error signals and the compensator state.
template <class T>
inline void z(const typename T::VecNM& e_m, const typename T::VecNC& eta, typename T::VecZ& out) noexcept {
    for (int i = 0; i < T::n_m; ++i) out(i) = e_m(i);
    for (int i = 0; i < T::n_c; ++i) out(T::n_m + i) = eta(i);
}

// Ê+ = Φ_o Ê + Γ_o z: exact ZOH of Ê' = (Ā - K C̄) Ê + K z, z held over the sample (eq. 33).
template <class T>
inline void update(const Params<T>& p, const typename T::VecNE& E_hat, const typename T::VecZ& z,
                   typename T::VecNE& out) noexcept {
    linalg::affine(p.Phi_o, E_hat, p.Gamma_o, z, out);
}

// The same update with z read in place from e_m and η (no z on the step's stack): Φ_o Ê and Γ_o z
// each summed in order, then added, as linalg::affine does.
template <class T>
inline void update(const Params<T>& p, const typename T::VecNE& E_hat, const typename T::VecNM& e_m,
                   const typename T::VecNC& eta, typename T::VecNE& out) noexcept {
    using S = typename T::Scalar;
    for (int i = 0; i < T::n_e; ++i) {
        S ax(0), bu(0);
        for (int j = 0; j < T::n_e; ++j) ax = ax + p.Phi_o(i, j) * E_hat(j);
        for (int j = 0; j < T::n_m; ++j) bu = bu + p.Gamma_o(i, j) * e_m(j);
        for (int j = 0; j < T::n_c; ++j) bu = bu + p.Gamma_o(i, T::n_m + j) * eta(j);
        out(i) = ax + bu;
    }
}

}  // namespace observer
}  // namespace aofc
