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

}  // namespace observer
}  // namespace aofc
