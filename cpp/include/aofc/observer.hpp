// Linear observer of the tracking error dynamics (eq. 33).
#pragma once

#include "linalg.hpp"
#include "params.hpp"

namespace aofc {
namespace observer {

// Ê+ = Φ_o Ê + Γ_o z: exact ZOH of Ê' = (Ā - K C̄) Ê + K z, z = [e_m, η] held over the sample.
template <class T>
inline void update(const Params<T>& p, const typename T::VecNE& E_hat, const typename T::VecNM& e_m,
                   const typename T::VecNC& eta, typename T::VecNE& out) noexcept {
    typename T::template Vec<T::n_z> z;
    for (int i = 0; i < T::n_m; ++i) z(i) = e_m(i);
    for (int i = 0; i < T::n_c; ++i) z(T::n_m + i) = eta(i);
    linalg::affine(p.Phi_o, E_hat, p.Gamma_o, z, out);
}

}  // namespace observer
}  // namespace aofc
