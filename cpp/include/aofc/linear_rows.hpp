// The linear blocks' rows grouped by the vector they multiply, two rows to a vector (made at init;
// vector-register builds): one pass over x_RM gives v_RM's and the error signals' sums (eq. 24, 51,
// remark 3; reference_model::outputs), one later the reference model's update (eq. 50); one over Ê
// the observer's Φ_o Ê and the weight laws' Êᵀ P B̄ (eq. 33, 66; observer::sums), one over
// z = [e_m, η] the observer's Γ_o z. Each row summed over its columns in order, as linalg::dot and
// matvec sum it: the same bits as the blocks' scalar functions. Without lanes, Rows is empty.
#pragma once

#include "lanes.hpp"
#include "linalg.hpp"
#include "params.hpp"

namespace aofc {
namespace linear_rows {

#if AOFC_LANES
template <class T>
struct Rows {
    using S = typename T::Scalar;
    using Xrm = linalg::PackedRows<S, 2 + T::n_m, T::r>;  // rm_a, a, C_e
    using Phi = linalg::PackedRows<S, T::r, T::r>;       // Φ_rm
    using Ehat = linalg::PackedRows<S, T::n_e + 1, T::n_e>;       // Φ_o, P B̄
    using Z = linalg::PackedRows<S, T::n_e, T::n_z>;              // Γ_o
    Xrm x_rm;
    Phi Phi_rm;
    Ehat E_hat;
    Z z;
};

template <class T>
AOFC_COLD void pack(const Params<T>& p, Rows<T>& L) noexcept {
    using R = Rows<T>;
    using S = typename T::Scalar;
    for (int j = 0; j < T::r; ++j) {
        L.x_rm.set(0, j, p.rm_a(j));
        L.x_rm.set(1, j, p.a(j));
        for (int i = 0; i < T::n_m; ++i) L.x_rm.set(2 + i, j, p.C_e(i, j));
        for (int i = 0; i < T::r; ++i) L.Phi_rm.set(i, j, p.Phi_rm(i, j));
        if (R::Xrm::rows % 2 != 0) L.x_rm.set(R::Xrm::rows, j, S(0));
        if (R::Phi::rows % 2 != 0) L.Phi_rm.set(R::Phi::rows, j, S(0));
    }
    for (int j = 0; j < T::n_e; ++j) {
        for (int i = 0; i < T::n_e; ++i) L.E_hat.set(i, j, p.Phi_o(i, j));
        L.E_hat.set(T::n_e, j, p.PB(j));
        if (R::Ehat::rows % 2 != 0) L.E_hat.set(R::Ehat::rows, j, S(0));
    }
    for (int j = 0; j < T::n_z; ++j) {
        for (int i = 0; i < T::n_e; ++i) L.z.set(i, j, p.Gamma_o(i, j));
        if (R::Z::rows % 2 != 0) L.z.set(R::Z::rows, j, S(0));
    }
}

// The sums over x_RM: rm_a·x_RM, a·x_RM, C_e x_RM and Φ_rm x_RM.
template <class T>
struct XrmSums {
    typename T::Scalar v[2 * Rows<T>::Xrm::pairs];
    typename T::Scalar rm_a() const noexcept { return v[0]; }
    typename T::Scalar a() const noexcept { return v[1]; }
    typename T::Scalar C_e(int i) const noexcept { return v[2 + i]; }
};

// The sums over Ê: Φ_o Ê and Êᵀ P B̄.
template <class T>
struct EhatSums {
    typename T::Scalar v[2 * Rows<T>::Ehat::pairs];
    typename T::Scalar Phi_o(int i) const noexcept { return v[i]; }
    typename T::Scalar PB() const noexcept { return v[T::n_e]; }
};

#else
template <class T>
struct Rows {};

template <class T>
AOFC_COLD void pack(const Params<T>&, Rows<T>&) noexcept {}
#endif

}  // namespace linear_rows
}  // namespace aofc
