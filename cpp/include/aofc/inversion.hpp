// Approximate dynamic inversion (eq. 13) with the linear model of eq. 7.
#pragma once

#include "linalg.hpp"
#include "params.hpp"

namespace aofc {
namespace inversion {

// u = inv_v v - inv_y y - inv_ybar · ȳ.
template <class T>
inline typename T::Scalar command(const Params<T>& p, typename T::Scalar v, typename T::Scalar y,
                                  const typename T::VecNYB& ybar) noexcept {
    return p.inv_v * v - p.inv_y * y - linalg::dot(p.inv_ybar, ybar);
}

}  // namespace inversion
}  // namespace aofc
