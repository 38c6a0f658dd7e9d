// Linear dynamic compensator (eq. 27) driven by the measured error signals e_m.
#pragma once

#include "linalg.hpp"
#include "params.hpp"

namespace aofc {
namespace compensator {

template <class T>
inline typename T::Scalar output(const Params<T>& p, const typename T::VecNC& eta, const typename T::VecNM& e_m) noexcept {
    return linalg::dot(p.c_c, eta) + linalg::dot(p.d_c, e_m);
}

// η+ = Φ_c η + Γ_c e_m (ZOH).
template <class T>
inline void update(const Params<T>& p, const typename T::VecNC& eta, const typename T::VecNM& e_m,
                   typename T::VecNC& out) noexcept {
    linalg::affine(p.Phi_c, eta, p.Gamma_c, e_m, out);
}

}  // namespace compensator
}  // namespace aofc
