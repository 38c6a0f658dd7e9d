// Reference model of order r with pseudo-control hedging (eq. 24, 50-51).
#pragma once

#include "linalg.hpp"
#include "params.hpp"

namespace aofc {
namespace reference_model {

// Unhedged r-th derivative y_RM^(r) = rm_b y_com - Σ rm_a_i y_RM^(i) (output row of eq. 51).
template <class T>
inline typename T::Scalar derivative(const Params<T>& p, const typename T::VecR& x_rm, typename T::Scalar y_com) noexcept {
    return p.rm_b * y_com - linalg::dot(p.rm_a, x_rm);
}

// Eq. 24: v_RM = (y_RM^(r) + Σ a_i y_RM^(i)) / b0, from the unhedged derivative.
template <class T>
inline typename T::Scalar v_rm(const Params<T>& p, const typename T::VecR& x_rm, typename T::Scalar y_rm_r) noexcept {
    return (y_rm_r + linalg::dot(p.a, x_rm)) / p.b0;
}

// Eq. 50 discretised (ZOH): the hedge -b0 v_h enters the highest derivative.
template <class T>
inline void update(const Params<T>& p, const typename T::VecR& x_rm, typename T::Scalar y_com,
                   typename T::Scalar v_h, typename T::VecR& out) noexcept {
    linalg::matvec(p.Phi_rm, x_rm, out);
    for (int i = 0; i < T::r; ++i) out(i) = out(i) + p.Gamma_rm(i, 0) * y_com + p.Gamma_rm(i, 1) * v_h;
}

}  // namespace reference_model
}  // namespace aofc
