// Reference model of order r with pseudo-control hedging (eq. 24, 50-51).
#pragma once

#include "hints.hpp"
#include "linalg.hpp"
#include "linear_rows.hpp"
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

// The step's outputs from x_RM: the unhedged derivative, v_RM (eq. 24, 51) and the error signals'
// C_e x_RM (remark 3). With vector registers in one pass over x_RM's packed rows; the same bits.
template <class T>
AOFC_INLINE void outputs(const Params<T>& p, const linear_rows::Rows<T>& L, const typename T::VecR& x_rm,
                         typename T::Scalar y_com, typename T::Scalar& y_rm_r, typename T::Scalar& v_rm_out,
                         typename T::VecNM& C_e_x) noexcept {
#if AOFC_LANES
    linear_rows::XrmSums<T> xr;
    linalg::matvec_rows(L.x_rm, x_rm.data(), xr.v);
    y_rm_r = p.rm_b * y_com - xr.rm_a();
    v_rm_out = (y_rm_r + xr.a()) / p.b0;
    for (int i = 0; i < T::n_m; ++i) C_e_x(i) = xr.C_e(i);
#else
    (void)L;
    y_rm_r = derivative(p, x_rm, y_com);
    v_rm_out = v_rm(p, x_rm, y_rm_r);
    linalg::matvec(p.C_e, x_rm, C_e_x);
#endif
}

// update as the step runs it: with vector registers from Φ_rm's packed rows, a pass of its own
// late in the step (made with outputs' pass, its sums would stay live through the NN).
template <class T>
AOFC_INLINE void update(const Params<T>& p, const linear_rows::Rows<T>& L, const typename T::VecR& x_rm,
                        typename T::Scalar y_com, typename T::Scalar v_h, typename T::VecR& out) noexcept {
#if AOFC_LANES
    typename T::Scalar y[2 * linear_rows::Rows<T>::Phi::pairs];
    linalg::matvec_rows(L.Phi_rm, x_rm.data(), y);
    for (int i = 0; i < T::r; ++i) out(i) = y[i] + p.Gamma_rm(i, 0) * y_com + p.Gamma_rm(i, 1) * v_h;
#else
    (void)L;
    update(p, x_rm, y_com, v_h, out);
#endif
}

}  // namespace reference_model
}  // namespace aofc
