// Single-hidden-layer NN: forward (eq. 36, 39, 79) and weight laws with σ-modification (eq. 66).
#pragma once

#include <cmath>
#include <limits>

#include "estimator.hpp"
#include "exp.hpp"
#include "hints.hpp"
#include "lanes.hpp"
#include "linalg.hpp"
#include "params.hpp"
#include "state.hpp"

namespace aofc {
namespace nn {

// a z is clipped to ±40: σ is exact to double there and exp never goes subnormal. exp is the
// project's own (exp.hpp), so σ has the same bits on every machine.
template <typename S>
constexpr S sigmoid_clip() noexcept { return S(40); }

// Where μ's history entries sit in the rings, for the spacing d (Controller::init, taps): v(k-1-jd)
// at ring(head_h + v[j]), y(k-jd) at ring(head_h + y[j - 1]); the step adds, never multiplies.
template <class T>
struct MuTaps {
    int v[T::n_v], y[T::n1 - 1];
};

template <class T>
AOFC_COLD void taps(const Params<T>& p, MuTaps<T>& t) noexcept {
    for (int j = 0; j < T::n_v; ++j) t.v[j] = T::hcap - j * p.nn_spacing;               // v_hist(j d)
    for (int j = 1; j < T::n1; ++j) t.y[j - 1] = T::hcap - (j * p.nn_spacing - 1);  // y_hist(j d - 1)
}

// Eq. 38: μ = scale ⊙ [1, v(k-1), v(k-1-d), …, y(k), y(k-d), …], d = nn_spacing (v holds v_ad, so
// μ takes the previous samples' v).
template <class T>
inline void input(const Params<T>& p, const MuTaps<T>& t, const State<T>& s, typename T::Scalar y,
                  typename T::VecMu& mu) noexcept {
    using S = typename T::Scalar;
    using St = State<T>;
    mu(0) = p.mu_scale(0) * S(1);
    AOFC_UNROLL
    for (int j = 0; j < T::n_v; ++j) mu(1 + j) = p.mu_scale(1 + j) * s.v_ring(St::ring(s.head_h + t.v[j], T::hcap));
    mu(1 + T::n_v) = p.mu_scale(1 + T::n_v) * y;
    AOFC_UNROLL
    for (int j = 1; j < T::n1; ++j)
        mu(1 + T::n_v + j) = p.mu_scale(1 + T::n_v + j) * s.y_ring(St::ring(s.head_h + t.y[j - 1], T::hcap));
}

// The same from nn_spacing (the block on its own, and the step without vector registers: there the
// multiply is a cycle and the taps' RAM would take the float controller past 1 KiB).
template <class T>
inline void input(const Params<T>& p, const State<T>& s, typename T::Scalar y, typename T::VecMu& mu) noexcept {
    using S = typename T::Scalar;
    mu(0) = p.mu_scale(0) * S(1);
    for (int j = 0; j < T::n_v; ++j) mu(1 + j) = p.mu_scale(1 + j) * s.v_hist(j * p.nn_spacing);
    mu(1 + T::n_v) = p.mu_scale(1 + T::n_v) * y;
    for (int j = 1; j < T::n1; ++j) mu(1 + T::n_v + j) = p.mu_scale(1 + T::n_v + j) * s.y_hist(j * p.nn_spacing - 1);
}

// The step's taps: MuTaps with vector registers; without, none (input then reads nn_spacing).
#if AOFC_LANES
template <class T>
using StepTaps = MuTaps<T>;
#else
template <class T>
struct StepTaps {};

template <class T>
AOFC_COLD void taps(const Params<T>&, StepTaps<T>&) noexcept {}

template <class T>
inline void input(const Params<T>& p, const StepTaps<T>&, const State<T>& s, typename T::Scalar y,
                  typename T::VecMu& mu) noexcept {
    input(p, s, y, mu);
}
#endif

// Every anchor W0, V0 is +0 (zero_anchors, at init): the weight laws' shorter form (sigma_law_zero),
// the same bits. With vector registers only: a Cortex-M's flash would hold both forms.
#if AOFC_LANES
struct ZeroAnchors {
    bool on = false;
};

template <class T>
AOFC_COLD void zero_anchors(const Params<T>& p, ZeroAnchors& z) noexcept {
    z.on = linalg::all_positive_zero(p.W0.data(), int(p.W0.size())) &&
           linalg::all_positive_zero(p.V0.data(), int(p.V0.size()));
}
#else
struct ZeroAnchors {};

template <class T>
AOFC_COLD void zero_anchors(const Params<T>&, ZeroAnchors&) noexcept {}
#endif

// Whether the step runs forward and update_W fused neuron by neuron (forward_update_W): on cores
// without vector registers, where z_j, σ_j and the exp then stay scalars off the stack.
#if defined(__SSE2__) || defined(__ARM_NEON)
constexpr bool kFusedForwardUpdateW = false;
#else
constexpr bool kFusedForwardUpdateW = true;
#endif

template <class T>
struct Forward {
    typename T::VecN2 z;    // Vᵀ μ
    typename T::VecN2 sig;  // σ(z)
    typename T::Scalar v_ad;
};

#if AOFC_LANES
// The neurons two to a vector (lanes.hpp), the last alone when n2 is odd (its exp in a lane
// beside a zero). Each lane: forward's operations in its order.
template <class T>
struct Lanes {
    static constexpr int pairs = T::n2 / 2;
    static constexpr bool odd = T::n2 % 2 != 0;
    static constexpr int last = T::n2 - 1;
};

template <class T>
AOFC_INLINE void forward(const Params<T>& p, const typename T::VecW& W, const typename T::MatV& V,
                         const typename T::VecMu& mu, Forward<T>& f) noexcept {
    using S = typename T::Scalar;
    using P = lanes::Pair<S>;
    using L = Lanes<T>;
    P z[L::pairs + 1];
    S z_last(0);
    AOFC_UNROLL
    for (int k = 0; k < L::pairs; ++k) z[k] = lanes::splat(S(0));
    const S* v = V.data();  // row-major: row i holds V(i, 0..n2-1)
    for (int i = 0; i < T::n_mu; ++i) {
        const S m = mu(i);
        AOFC_UNROLL
        for (int k = 0; k < L::pairs; ++k) z[k] = z[k] + lanes::load(v + 2 * k) * m;
        if constexpr (L::odd) z_last = z_last + v[L::last] * m;
        v += T::n2;
    }
    if constexpr (L::odd) z[L::pairs] = P{z_last, S(0)};
    AOFC_UNROLL
    for (int k = 0; k < L::pairs + (L::odd ? 1 : 0); ++k) {
        const P a = k < L::pairs ? lanes::load(p.a_sigma.data() + 2 * k) : P{p.a_sigma(L::last), S(0)};
        // within ±40, inside exp's clamp: det_exp_lanes' own clamp would change nothing
        static_assert(sigmoid_clip<S>() < detail::ExpConstants<S>::hi && -sigmoid_clip<S>() > detail::ExpConstants<S>::lo,
                      "the sigmoid's clip inside exp's range");
        const P e = det_exp_lanes_clamped<S>(-lanes::clamp(a * z[k], -sigmoid_clip<S>(), sigmoid_clip<S>()));
        const P sig = S(1) / (S(1) + e);
        if (k < L::pairs) {
            lanes::store(f.z.data() + 2 * k, z[k]);
            lanes::store(f.sig.data() + 2 * k, sig);
        } else {
            f.z(L::last) = z_last;
            f.sig(L::last) = sig[0];
        }
    }
    S v_ad = W(0);
    AOFC_UNROLL
    for (int j = 0; j < T::n2; ++j) v_ad = v_ad + W(j + 1) * f.sig(j);
    f.v_ad = v_ad;
}
#else
template <class T>
AOFC_INLINE void forward(const Params<T>& p, const typename T::VecW& W, const typename T::MatV& V,
                    const typename T::VecMu& mu, Forward<T>& f) noexcept {
    using S = typename T::Scalar;
    AOFC_UNROLL
    for (int j = 0; j < T::n2; ++j) f.z(j) = S(0);
    for (int i = 0; i < T::n_mu; ++i)
        AOFC_UNROLL
        for (int j = 0; j < T::n2; ++j) f.z(j) = f.z(j) + V(i, j) * mu(i);
    S e[T::n2];  // -a z clipped, then exp of it for all neurons at once, in place (exp.hpp)
    AOFC_UNROLL
    for (int j = 0; j < T::n2; ++j)
        e[j] = -linalg::clamp(p.a_sigma(j) * f.z(j), -sigmoid_clip<S>(), sigmoid_clip<S>());
    det_exp(e, e);
    AOFC_UNROLL
    for (int j = 0; j < T::n2; ++j) f.sig(j) = S(1) / (S(1) + e[j]);
    S v_ad = W(0);
    AOFC_UNROLL
    for (int j = 0; j < T::n2; ++j) v_ad = v_ad + W(j + 1) * f.sig(j);
    f.v_ad = v_ad;
}
#endif

// One value of eq. 66 as integrated below, X0 + λ (X - X0) - g grad, for a scalar or a pair of
// lanes (λ and g scalars or pairs): the weight laws make their values here, so each value has the
// same operations in the same order on every path (one site writes it out, update_V).
template <typename X, typename L, typename G, typename D>
AOFC_INLINE X sigma_law(X x0, X x, L lam, G g, D grad) noexcept {
    return x0 + lam * (x - x0) - g * grad;
}

// sigma_law with X0 = +0 (every anchor +0, as in most designs): (λ X - g grad) + 0 has the bits of
// 0 + λ (X - 0) - g grad for all operands in round-to-nearest (docs/notes.md): X - (+0) is X;
// 0 + a is a except +0 for a = -0; and (a - b) + 0 differs from a - b only where a - b is -0
// (a = -0, b = +0), where (+0) - b is +0. Two operations and a load fewer per value.
template <typename X, typename L, typename G, typename D>
AOFC_INLINE X sigma_law_zero(X x, L lam, G g, D grad) noexcept {
    return (lam * x - g * grad) + X{};
}

// V's form of sigma_law_zero: λ X - g grad without the + 0. It differs only where that is -0
// (the + 0 would make it +0), and V's values are stored through linalg::flush, which takes -0 to
// +0 (|-0| < tiny(); update_V reports it in maybe_tiny): so what V commits has the same bits.
template <typename X, typename L, typename G, typename D>
AOFC_INLINE X sigma_law_zero_flushed(X x, L lam, G g, D grad) noexcept {
    return lam * x - g * grad;
}

// The law for anchors x0, or for anchors known to be +0 (Z: the x0 given is not read; F: the values
// are stored through linalg::flush before anything else reads them, sigma_law_zero_flushed).
template <bool Z, bool F = false, typename X, typename L, typename G, typename D>
AOFC_INLINE X law(X x0, X x, L lam, G g, D grad) noexcept {
    if constexpr (Z && F) {
        (void)x0;
        return sigma_law_zero_flushed(x, lam, g, grad);
    } else if constexpr (Z) {
        (void)x0;
        return sigma_law_zero(x, lam, g, grad);
    } else {
        return sigma_law(x0, x, lam, g, grad);
    }
}

// X+ = X0 + λ (X - X0) - g ⊙ grad: eq. 66 integrated exactly in the leakage k(X - X0) with the
// learning term held over the sample, stable at any rate (forward Euler is not, docs/notes.md).
// W's law into W_out, and s = Êᵀ P B̄ (W ⊙ σ′), the vector V's law needs (update_V).
// Z: every anchor is +0 (Controller::init), sigma_law_zero's shorter form; the same bits. F: W_out
// is only tested for finite values and stored through flush (no composite law reads it first), so
// sigma_law_zero_flushed. rerr: Êᵀ P B̄, made by the caller (Controller: with Φ_o Ê).
template <class T, bool Z = false, bool F = false>
inline void update_W(const Params<T>& p, const typename T::VecW& W, const Forward<T>& f, typename T::Scalar rerr,
                     typename T::VecW& W_out, typename T::VecN2& s) noexcept {
    using S = typename T::Scalar;
    // Each weight's gradient is used where it is made: no array of them on the stack.
    const auto w_law = [&p, &W](int j, S grad) { return nn::law<Z, F>(p.W0(j), W(j), p.lambda_W(j), p.g_W(j), grad); };
    W_out(0) = w_law(0, rerr);  // output bias: σ̄_0 = 1, σ̄'_0 = 0
#if AOFC_LANES
    using P = lanes::Pair<S>;
    using L = Lanes<T>;
    AOFC_UNROLL
    for (int k = 0; k < L::pairs; ++k) {
        const int j = 2 * k;
        const P sig = lanes::load(f.sig.data() + j), w = lanes::load(W.data() + 1 + j);
        const P dsig = lanes::load(p.a_sigma.data() + j) * sig * (S(1) - sig);  // σ'
        lanes::store(s.data() + j, rerr * (w * dsig));
        const P grad = (sig - dsig * lanes::load(f.z.data() + j)) * rerr;
        const P w0 = lanes::load(p.W0.data() + 1 + j);
        lanes::store(W_out.data() + 1 + j, nn::law<Z, F>(w0, w, lanes::load(p.lambda_W.data() + 1 + j),
                                                         lanes::load(p.g_W.data() + 1 + j), grad));
    }
    constexpr int first = 2 * L::pairs;  // the odd neuron, below
#else
    constexpr int first = 0;
#endif
    AOFC_UNROLL
    for (int j = first; j < T::n2; ++j) {
        const S dsig = p.a_sigma(j) * f.sig(j) * (S(1) - f.sig(j));  // σ'
        s(j) = rerr * (W(j + 1) * dsig);                              // Êᵀ P B̄ Wᵀ σ'
        W_out(j + 1) = w_law(j + 1, (f.sig(j) - dsig * f.z(j)) * rerr);
    }
}

template <class T, bool Z = false, bool F = false>
inline void update_W(const Params<T>& p, const typename T::VecW& W, const Forward<T>& f,
                     const typename T::VecNE& E_hat, typename T::VecW& W_out, typename T::VecN2& s) noexcept {
    update_W<T, Z, F>(p, W, f, linalg::dot(E_hat, p.PB), W_out, s);  // Êᵀ P B̄
}

// update_W as the step runs it, rerr from observer::sums (Êᵀ P B̄, or Ê to sum it from): with zero
// anchors the shorter forms, and F where no composite law reads W_out before its flush.
template <class T, class R>
AOFC_INLINE void update_W(const Params<T>& p, ZeroAnchors zero, bool composite, const typename T::VecW& W,
                          const Forward<T>& f, const R& rerr, typename T::VecW& W_out, typename T::VecN2& s) noexcept {
#if AOFC_LANES
    if (zero.on && !composite)
        update_W<T, true, true>(p, W, f, rerr, W_out, s);
    else if (zero.on)
        update_W<T, true>(p, W, f, rerr, W_out, s);
    else
        update_W(p, W, f, rerr, W_out, s);
#else
    (void)zero;
    (void)composite;
    update_W(p, W, f, rerr, W_out, s);
#endif
}

// V's law in place: the step calls it only once the sample is known to commit (update_V_finite).
// Row by row (row-major: a row is V(i, 0..n2-1)), two neurons to a vector where there are lanes.
// Returns Σ|x| in any order, which bounds ‖V_new‖ from above (linalg::norm_clearly_inside) and
// squares no tiny x (subnormal for |x| < 1e-154, slow on some CPUs, where the weights decay), and
// whether a new value needs linalg::flush (|x| < tiny()), so that flush_all can be skipped.
template <typename S>
struct VUpdate {
    S norm_bound;     // Σ|x|, >= ‖V_new‖
    bool maybe_tiny;  // some |x| < tiny()
    S sq;             // Σ x² in frobenius' order: update_V_squares only
};

#if AOFC_LANES
// λ_V and g_V of each row of V as two lanes (Controller::init, pack_v_rows): update_V multiplies by
// them from memory instead of making the lanes on every row.
template <class T>
struct VRows {
    lanes::Pair<typename T::Scalar> lam[T::n_mu], g[T::n_mu];
};

template <class T>
AOFC_COLD void pack_v_rows(const Params<T>& p, VRows<T>& r) noexcept {
    for (int i = 0; i < T::n_mu; ++i) {
        r.lam[i] = lanes::splat(p.lambda_V(i));
        r.g[i] = lanes::splat(p.g_V(i));
    }
}

// Two of V's new values (update_V, update_V_squares): made by the law, stored, |x| added to l1 and
// the smaller |x| kept in smallest. Returns them.
template <bool Z, typename S>
AOFC_INLINE lanes::Pair<S> v_pair(S* v, const S* v0, lanes::Pair<S> lam, lanes::Pair<S> g, lanes::Pair<S> grad,
                                  lanes::Pair<S>& l1, lanes::Pair<S>& smallest) noexcept {
    const lanes::Pair<S> x0 = Z ? lanes::splat(S(0)) : lanes::load(v0);
    const lanes::Pair<S> x = nn::law<Z, true>(x0, lanes::load(v), lam, g, grad);
    lanes::store(v, x);  // before |x|: GCC then takes |x| in x's register (no copies)
    const lanes::Pair<S> a = lanes::abs<S>(x);
    l1 = l1 + a;
    smallest = lanes::min<S>(a, smallest);
    return x;
}
#else
template <class T>
struct VRows {};

template <class T>
AOFC_COLD void pack_v_rows(const Params<T>&, VRows<T>&) noexcept {}
#endif

#if AOFC_LANES
// Z: every anchor +0, V's values made by sigma_law_zero_flushed: -0 where the general law has +0,
// so only for update_V_flush_project, whose flush makes them +0. rows: pack_v_rows(p).
template <class T, bool Z = false>
AOFC_INLINE VUpdate<typename T::Scalar> update_V(const Params<T>& p, const VRows<T>& rows, typename T::MatV& V,
                                                 const typename T::VecMu& mu, const typename T::VecN2& s) noexcept {
    using S = typename T::Scalar;
    S* v = V.data();
    const S* v0 = p.V0.data();
    S est(0);
    bool maybe_tiny = false;
    using P = lanes::Pair<S>;
    using L = Lanes<T>;
    P l1[L::pairs + 1], sp[L::pairs + 1];
    P smallest = lanes::splat(std::numeric_limits<S>::infinity());  // of the |x| (NaN ignored)
    AOFC_UNROLL
    for (int k = 0; k < L::pairs; ++k) {
        l1[k] = lanes::splat(S(0));
        sp[k] = lanes::load(s.data() + 2 * k);
    }
    AOFC_UNROLL_2  // by twos: fewer instructions than rolled or unrolled
    for (int i = 0; i < T::n_mu; ++i) {
        const S m = mu(i);
        AOFC_UNROLL
        for (int k = 0; k < L::pairs; ++k)
            (void)v_pair<Z>(v + 2 * k, v0 + 2 * k, rows.lam[i], rows.g[i], m * sp[k], l1[k], smallest);
        v += T::n2;
        v0 += T::n2;
    }
    AOFC_UNROLL
    for (int k = 0; k < L::pairs; ++k) est = est + (l1[k][0] + l1[k][1]);
    if constexpr (L::odd) {  // the odd neuron's column, two rows to a vector (each value on its own)
        constexpr int n2 = T::n2;
        S* c = V.data() + L::last;
        const S* c0 = p.V0.data() + L::last;
        const P s_last = lanes::splat(s(L::last));
        P l1_last = lanes::splat(S(0));
        // i * n2 < n_mu * n2, fixed at compile time: an int offset (docs/deviations.md).
        // NOLINTBEGIN(bugprone-implicit-widening-of-multiplication-result)
        for (int i = 0; i + 1 < T::n_mu; i += 2) {
            const P xi{c[i * n2], c[(i + 1) * n2]}, lam = lanes::load(p.lambda_V.data() + i),
                    grad = lanes::load(mu.data() + i) * s_last;
            P x;
            if constexpr (Z) {
                x = sigma_law_zero_flushed(xi, lam, lanes::load(p.g_V.data() + i), grad);
            } else {
                const P x0{c0[i * n2], c0[(i + 1) * n2]};
                // sigma_law written out: as a call here GCC 12 schedules one more instruction per step
                x = x0 + lam * (xi - x0) - lanes::load(p.g_V.data() + i) * grad;
            }
            const P a = lanes::abs<S>(x);
            l1_last = l1_last + a;
            smallest = lanes::min<S>(a, smallest);
            c[i * n2] = x[0];
            c[(i + 1) * n2] = x[1];
        }
        est = est + (l1_last[0] + l1_last[1]);
        if constexpr (T::n_mu % 2 != 0) {
            constexpr int i = T::n_mu - 1;
            const S x = nn::law<Z, true>(c0[i * n2], c[i * n2], p.lambda_V(i), p.g_V(i), mu(i) * s(L::last));
            est = est + std::abs(x);
            maybe_tiny = maybe_tiny || std::abs(x) < linalg::tiny<S>();
            c[i * n2] = x;
        }
        // NOLINTEND(bugprone-implicit-widening-of-multiplication-result)
    }
    maybe_tiny = maybe_tiny || smallest[0] < linalg::tiny<S>() || smallest[1] < linalg::tiny<S>();
    return {est, maybe_tiny, S(0)};
}

// The same with the rows packed here (the block on its own: tests, nn::update).
template <class T, bool Z = false>
inline VUpdate<typename T::Scalar> update_V(const Params<T>& p, typename T::MatV& V, const typename T::VecMu& mu,
                                            const typename T::VecN2& s) noexcept {
    VRows<T> rows;
    pack_v_rows(p, rows);
    return update_V<T, Z>(p, rows, V, mu, s);
}
#else
template <class T>
AOFC_INLINE VUpdate<typename T::Scalar> update_V(const Params<T>& p, typename T::MatV& V,
                                                 const typename T::VecMu& mu, const typename T::VecN2& s) noexcept {
    using S = typename T::Scalar;
    S* v = V.data();
    const S* v0 = p.V0.data();
    S est(0);
    bool maybe_tiny = false;
    for (int i = 0; i < T::n_mu; ++i) {
        const S lam = p.lambda_V(i), g = p.g_V(i), m = mu(i);
        for (int j = 0; j < T::n2; ++j) {
            const S x = sigma_law(v0[j], v[j], lam, g, m * s(j));
            est = est + std::abs(x);
            maybe_tiny = maybe_tiny || std::abs(x) < linalg::tiny<S>();
            v[j] = x;
        }
        v += T::n2;
        v0 += T::n2;
    }
    return {est, maybe_tiny, S(0)};
}
#endif

#if AOFC_LANES
// update_V, and also the sum of the new values' squares in frobenius' order (row by row, each row
// in column order): the sum linalg::flush_project_in_place makes after the update, made while the
// values are: its chain of n_mu n2 dependent adds then overlaps the update instead of following
// it. The odd neuron's value is
// made beside its row's pairs, as the scalar code makes it, so each row's squares are in order.
template <class T>
inline VUpdate<typename T::Scalar> update_V_squares(const Params<T>& p, const VRows<T>& rows, typename T::MatV& V,
                                                    const typename T::VecMu& mu, const typename T::VecN2& s) noexcept {
    using S = typename T::Scalar;
    using P = lanes::Pair<S>;
    using L = Lanes<T>;
    S* v = V.data();
    const S* v0 = p.V0.data();
    P l1[L::pairs + 1], sp[L::pairs + 1];
    P smallest = lanes::splat(std::numeric_limits<S>::infinity());
    AOFC_UNROLL
    for (int k = 0; k < L::pairs; ++k) {
        l1[k] = lanes::splat(S(0));
        sp[k] = lanes::load(s.data() + 2 * k);
    }
    S est(0), l1_last(0), sq(0);
    bool maybe_tiny = false;
    for (int i = 0; i < T::n_mu; ++i) {
        const S lam = p.lambda_V(i), g = p.g_V(i), m = mu(i);
        AOFC_UNROLL
        for (int k = 0; k < L::pairs; ++k) {
            const P x = v_pair<false>(v + 2 * k, v0 + 2 * k, rows.lam[i], rows.g[i], m * sp[k], l1[k], smallest);
            const P q = x * x;
            sq = sq + q[0];
            sq = sq + q[1];
        }
        if constexpr (L::odd) {
            const S x = sigma_law(v0[L::last], v[L::last], lam, g, m * s(L::last));
            l1_last = l1_last + std::abs(x);
            maybe_tiny = maybe_tiny || std::abs(x) < linalg::tiny<S>();
            v[L::last] = x;
            sq = sq + x * x;
        }
        v += T::n2;
        v0 += T::n2;
    }
    AOFC_UNROLL
    for (int k = 0; k < L::pairs; ++k) est = est + (l1[k][0] + l1[k][1]);
    est = est + l1_last;
    maybe_tiny = maybe_tiny || smallest[0] < linalg::tiny<S>() || smallest[1] < linalg::tiny<S>();
    return {est, maybe_tiny, sq};
}
#endif

// forward and update_W fused neuron by neuron, for cores without vector registers (a Cortex-M):
// z_j, σ_j and the exp are scalars, never arrays, which keeps them off the step's stack. The same
// operations per value and each sum in the same order as forward then update_W. Returns the
// forward pass's v_ad.
template <class T>
AOFC_INLINE typename T::Scalar forward_update_W(const Params<T>& p, const typename T::VecW& W,
                                                const typename T::MatV& V, const typename T::VecMu& mu,
                                                const typename T::VecNE& E_hat, typename T::VecW& W_out,
                                                typename T::VecN2& s) noexcept {
    using S = typename T::Scalar;
    const S rerr = linalg::dot(E_hat, p.PB);  // Êᵀ P B̄
    const auto law = [&p, &W](int j, S grad) { return sigma_law(p.W0(j), W(j), p.lambda_W(j), p.g_W(j), grad); };
    W_out(0) = law(0, rerr);
    S v_ad = W(0);
    for (int j = 0; j < T::n2; ++j) {  // rolled, and the sum by twos: the step's stack (docs/deploy.md)
        S z(0);
        AOFC_UNROLL_2
        for (int i = 0; i < T::n_mu; ++i) z = z + V(i, j) * mu(i);
        const S e = detail::det_exp_call(-linalg::clamp(p.a_sigma(j) * z, -sigmoid_clip<S>(), sigmoid_clip<S>()));
        const S sig = S(1) / (S(1) + e);
        v_ad = v_ad + W(j + 1) * sig;
        const S dsig = p.a_sigma(j) * sig * (S(1) - sig);  // σ'
        s(j) = rerr * (W(j + 1) * dsig);
        W_out(j + 1) = law(j + 1, (sig - dsig * z) * rerr);
    }
    return v_ad;
}

#if AOFC_LANES
// The commit near V_max (update_V_flush_project, when the last step's norm was not clearly inside):
// update_V_squares, then the projection on its ordered sum. Out of line: inlined, the rare path
// would slow the common step.
template <class T>
AOFC_NOINLINE bool update_V_flush_project_near(const Params<T>& p, const VRows<T>& rows, typename T::MatV& V,
                                               const typename T::VecMu& mu, const typename T::VecN2& s,
                                               bool& near) noexcept {
    const VUpdate<typename T::Scalar> u = update_V_squares(p, rows, V, mu, s);
    near = !linalg::norm_clearly_inside(u.norm_bound, p.V_max);
    if (!near) {
        if (u.maybe_tiny) linalg::flush_all(V);
        return false;
    }
    return linalg::flush_scale_in_place(V, std::sqrt(u.sq), p.V_max, u.maybe_tiny);
}
#endif

// update_V, then linalg::flush_project_into(V, V, V_max) (the step's commit); says whether it
// projected. near: whether the last step's norm was not clearly inside V_max, set for the next;
// only which code runs depends on it, never a bit. Without vector registers (Cortex-M) fused into
// one pass over V: each value computed as update_V computes it, its square summed in frobenius'
// order, stored flushed. The same bits.
#if AOFC_LANES
template <class T, bool Z = false>  // Z as for update_W; rows: pack_v_rows(p)
inline bool update_V_flush_project(const Params<T>& p, const VRows<T>& rows, typename T::MatV& V,
                                   const typename T::VecMu& mu, const typename T::VecN2& s, bool& near) noexcept {
    // With vector registers: update_V's lanes; then, unless the norm is clearly inside V_max, the
    // ordered norm and flush pass; inside, the flush pass only where a value is tiny. The same
    // values. Near the bound, the ordered sum made with the values (update_V_squares).
    if (near) return update_V_flush_project_near(p, rows, V, mu, s, near);
    const VUpdate<typename T::Scalar> u = update_V<T, Z>(p, rows, V, mu, s);
    if (linalg::norm_clearly_inside(u.norm_bound, p.V_max)) {
        if (u.maybe_tiny) linalg::flush_all(V);
        return false;
    }
    near = true;
    return linalg::flush_project_in_place(V, p.V_max, u.maybe_tiny);
}
#else
template <class T>
inline bool update_V_flush_project(const Params<T>& p, typename T::MatV& V, const typename T::VecMu& mu,
                                   const typename T::VecN2& s, bool& near) noexcept {
    (void)near;
    using S = typename T::Scalar;
    S sq(0);
    for (int i = 0; i < T::n_mu; ++i)
        AOFC_UNROLL
        for (int j = 0; j < T::n2; ++j) {
            const S x = sigma_law(p.V0(i, j), V(i, j), p.lambda_V(i), p.g_V(i), mu(i) * s(j));
            sq = sq + x * x;
            V(i, j) = linalg::flush(x);
        }
    return linalg::project_flushed(V, std::sqrt(sq), p.V_max);
}
#endif

// update_V_flush_project as the step runs it: with zero anchors the shorter form (Z).
template <class T>
AOFC_INLINE bool update_V_flush_project(const Params<T>& p, const VRows<T>& rows, ZeroAnchors zero,
                                        typename T::MatV& V, const typename T::VecMu& mu,
                                        const typename T::VecN2& s, bool& near) noexcept {
#if AOFC_LANES
    return zero.on ? update_V_flush_project<T, true>(p, rows, V, mu, s, near)
                   : update_V_flush_project(p, rows, V, mu, s, near);
#else
    (void)rows;
    (void)zero;
    return update_V_flush_project(p, V, mu, s, near);
#endif
}

// Eq. 66 for both layers out of place (aofc_rt.reference.nn_update): the block as a whole.
template <class T>
inline void update(const Params<T>& p, const typename T::VecW& W, const typename T::MatV& V,
                   const typename T::VecMu& mu, const Forward<T>& f, const typename T::VecNE& E_hat,
                   typename T::VecW& W_out, typename T::MatV& V_out) noexcept {
    typename T::VecN2 s;
    update_W(p, W, f, E_hat, W_out, s);
    V_out = V;
    (void)update_V(p, V_out, mu, s);
}

// The composite law's term (beyond the paper, docs/paper.md), applied to the paper's new W: the exact
// solution over one sample of Ẇ = -Γ_c φ (φᵀ W - Δ̂_h) with φ = F[σ̄] and Δ̂_h held, a rank-1 step
// W -= (1 - exp(-Γ_c T ‖φ‖²)) φ ε / ‖φ‖², ε = Wᵀ φ - Δ̂_h. Returns ε (before the step).
template <class T>
inline typename T::Scalar composite_step(const Params<T>& p, const typename T::MatFW& X_phi,
                                         typename T::Scalar Delta_h, typename T::VecW& W) noexcept {
    using S = typename T::Scalar;
    typename T::VecW phi;
    for (int j = 0; j < T::n_w; ++j) phi(j) = estimator::regressor(p, X_phi, j);
    S g(0), w_phi(0);
    for (int j = 0; j < T::n_w; ++j) g = g + phi(j) * phi(j);
    for (int j = 0; j < T::n_w; ++j) w_phi = w_phi + W(j) * phi(j);
    const S eps = w_phi - Delta_h;
    if (!(g > S(0))) return eps;  // φ = 0 (the filter at rest): no step
    const S c = (S(1) - detail::det_exp_call(-(p.gamma_c_dt * g))) / g;
    const S c_eps = c * eps;
    for (int j = 0; j < T::n_w; ++j) W(j) = W(j) - c_eps * phi(j);
    return eps;
}

// mu_law of update_V_finite, from the parameters and the v_hist state bound (once, at init).
template <class T>
inline typename T::Scalar v_law_bound(const Params<T>& p, typename T::Scalar v_hist_bound) noexcept {
    using S = typename T::Scalar;
    S g(1), m(0);
    for (int i = 0; i < T::n_mu; ++i) {
        g = std::abs(p.g_V(i)) > g ? std::abs(p.g_V(i)) : g;
        m = m + std::abs(p.mu_scale(i));
    }
    return g * (m * (v_hist_bound > S(1) ? v_hist_bound : S(1)));
}

// update_V_finite's test as a bound on Σ|s| alone: 3 V_max + mu_law Σ|s| < max/16 taken as
// Σ|s| < (max/16 - 3 V_max) / mu_law (once, at init; rounding is far inside the factor 16; NaN,
// from 0/0, and a negative bound pass nothing, and then the exact test decides).
template <class T>
inline typename T::Scalar v_finite_s_bound(const Params<T>& p, typename T::Scalar mu_law) noexcept {
    using S = typename T::Scalar;
    return (std::numeric_limits<S>::max() / S(16) - S(3) * p.V_max) / mu_law;
}

// Whether every value update_V would write is finite, without writing any. First a bound:
// |V|, |V0| <= V_max (the weights never leave that ball) and |μ_i| <= |mu_scale_i| max(1, the
// v_hist bound) (every history entry and y is within it: check that first), so each value is at
// most 3 V_max + mu_law Σ|s| in size, mu_law = max(1, |g_V|) Σ|mu_scale| max(1, v_hist bound)
// (v_law_bound); far below the overflow threshold it is finite (NaN and Inf fail the test too):
// Σ|s| < s_bound (v_finite_s_bound), Σ|s| in any order (two lanes at a time where there are
// vector registers: a bound, whose margin covers any order's rounding). Only otherwise the exact
// values, summed as 0·x.
template <class T>
inline bool update_V_finite(const Params<T>& p, const typename T::MatV& V, const typename T::VecMu& mu,
                            const typename T::VecN2& s, typename T::Scalar s_bound) noexcept {
    using S = typename T::Scalar;
    S s_sum(0);
    int j0 = 0;
#if AOFC_LANES
    if constexpr (T::n2 >= 2) {
        lanes::Pair<S> a = lanes::abs<S>(lanes::load(s.data()));
        AOFC_UNROLL
        for (j0 = 2; j0 + 1 < T::n2; j0 += 2) a = a + lanes::abs<S>(lanes::load(s.data() + j0));
        s_sum = a[0] + a[1];
    }
#endif
    AOFC_UNROLL
    for (int j = j0; j < T::n2; ++j) s_sum = s_sum + std::abs(s(j));
    if (s_sum < s_bound) return true;
    S z(0);
    for (int i = 0; i < T::n_mu; ++i)
        for (int j = 0; j < T::n2; ++j)
            z = z + S(0) * sigma_law(p.V0(i, j), V(i, j), p.lambda_V(i), p.g_V(i), mu(i) * s(j));
    return z == S(0);
}

}  // namespace nn
}  // namespace aofc
