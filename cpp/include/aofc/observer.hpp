// Linear observer of the tracking error dynamics (eq. 32-33).
#pragma once

#include "hints.hpp"
#include "linalg.hpp"
#include "linear_rows.hpp"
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

// What the step reads of Ê twice, made once: Φ_o Ê (eq. 33) and the weight laws' Êᵀ P B̄ (eq. 66).
// With vector registers the sums of one pass over the packed rows; without, Ê itself, read in
// place by update and by the weight laws (nn::update_W sums Êᵀ P B̄ from it).
#if AOFC_LANES
template <class T>
using Sums = linear_rows::EhatSums<T>;

template <class T>
AOFC_INLINE void sums(const linear_rows::Rows<T>& L, const typename T::VecNE& E_hat, Sums<T>& out) noexcept {
    linalg::matvec_rows(L.E_hat, E_hat.data(), out.v);
}
#else
template <class T>
struct Sums {
    const typename T::VecNE* E_hat;
    const typename T::VecNE& PB() const noexcept { return *E_hat; }  // for nn::update_W's Êᵀ P B̄
};

template <class T>
AOFC_INLINE void sums(const linear_rows::Rows<T>&, const typename T::VecNE& E_hat, Sums<T>& out) noexcept {
    out.E_hat = &E_hat;
}
#endif

// update as the step runs it, from sums: Ê+ = Φ_o Ê + Γ_o z, z = [e_m, η] read in place.
template <class T>
AOFC_INLINE void update(const Params<T>& p, const linear_rows::Rows<T>& L, const Sums<T>& e,
                        const typename T::VecNM& e_m, const typename T::VecNC& eta, typename T::VecNE& out) noexcept {
#if AOFC_LANES
    using S = typename T::Scalar;
    (void)p;
    S z[T::n_z], g[2 * linear_rows::Rows<T>::Z::pairs];
    for (int i = 0; i < T::n_m; ++i) z[i] = e_m(i);
    for (int i = 0; i < T::n_c; ++i) z[T::n_m + i] = eta(i);
    linalg::matvec_rows(L.z, z, g);
    for (int i = 0; i < T::n_e; ++i) out(i) = e.Phi_o(i) + g[i];
#else
    (void)L;
    update(p, *e.E_hat, e_m, eta, out);
#endif
}

}  // namespace observer
}  // namespace aofc
