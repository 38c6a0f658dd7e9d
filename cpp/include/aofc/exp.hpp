// The project's own exp, for the sigmoid (eq. 79): the same bits on every machine, libm and ISA.
// Only +, -, *, / in a fixed order (no FMA: the core is built with -ffp-contract=off) and an exact
// scaling by 2^k. aofc_rt.reference.det_exp is the same sequence in Python floats.
//
// Method: x = k ln2 + r with |r| <= ln2/2 (Cody-Waite: ln2 in two parts, ln2_hi short enough that
// k ln2_hi is exact, as in fdlibm's e_exp.c, whose split this is), then
// exp(r) = 1 + (hi - (lo - r^2 q(r))), r = hi - lo, q(r) = sum_{n>=2} r^(n-2) / n! (Taylor to
// degree 13 in double, 8 in float: the truncation is below 0.05 ulp at |r| = ln2/2), evaluated by
// Estrin's scheme (a short dependency chain; no division, so the step's latency stays low).
// Accuracy over the sigmoid's clipped range [-40, 40] against a 40-digit exp: tests/cpp/test_exp.cpp
// (ctest exp) measures it; the README ("Bit-for-bit agreement") gives the figures.
#pragma once

#include <cstdint>
#include <cstring>

#include "hints.hpp"
#include "lanes.hpp"

namespace aofc {

namespace detail {

template <typename S>
struct ExpConstants;

// k = round(x / ln2) to nearest even by the shifter trick (exact for |x / ln2| < 2^51, resp. 2^22).
template <>
struct ExpConstants<double> {
    using U = std::uint64_t;
    static constexpr int mantissa = 52;
    static constexpr U bias = 1023;
    static constexpr double lo = -708.0, hi = 709.0;  // 2^k stays a normal number
    static constexpr double inv_ln2 = 0x1.71547652b82fep+0;
    static constexpr double shifter = 0x1.8p52;
    static constexpr double ln2_hi = 0x1.62e42feep-1;  // 32 significant bits: k ln2_hi exact
    static constexpr double ln2_lo = 0x1.a39ef35793c76p-33;
};

template <>
struct ExpConstants<float> {
    using U = std::uint32_t;
    static constexpr int mantissa = 23;
    static constexpr U bias = 127;
    static constexpr float lo = -87.0f, hi = 88.0f;
    static constexpr float inv_ln2 = 0x1.715476p+0f;
    static constexpr float shifter = 0x1.8p23f;
    static constexpr float ln2_hi = 0x1.62e4p-1f;  // 17 significant bits (e_expf.c's split)
    static constexpr float ln2_lo = 0x1.7f7d1cp-20f;
};

// q(r) = 1/2! + r/3! + ... + r^11/13!, Estrin: pairs, then by r^2, r^4, r^8. V: double or
// two lanes of double (lanes.hpp), the same operations.
template <typename V>
inline V polynomial_d(V r) noexcept {
    const V r2 = r * r, r4 = r2 * r2, r8 = r4 * r4;
    const V a0 = 1.0 / 2 + r * (1.0 / 6), a1 = 1.0 / 24 + r * (1.0 / 120),
            a2 = 1.0 / 720 + r * (1.0 / 5040), a3 = 1.0 / 40320 + r * (1.0 / 362880),
            a4 = 1.0 / 3628800 + r * (1.0 / 39916800), a5 = 1.0 / 479001600 + r * (1.0 / 6227020800);
    return ((a0 + r2 * a1) + r4 * (a2 + r2 * a3)) + r8 * (a4 + r2 * a5);
}

// q(r) = 1/2! + r/3! + ... + r^6/8!.
template <typename V>
inline V polynomial_f(V r) noexcept {
    const V r2 = r * r, r4 = r2 * r2;
    const V a0 = 1.0f / 2 + r * (1.0f / 6), a1 = 1.0f / 24 + r * (1.0f / 120), a2 = 1.0f / 720 + r * (1.0f / 5040);
    const float a3 = 1.0f / 40320;
    return (a0 + r2 * a1) + r4 * (a2 + r2 * a3);
}

template <typename S, typename V>
inline V polynomial(V r) noexcept {
    if constexpr (sizeof(S) >= 8)
        return polynomial_d(r);
    else
        return polynomial_f(r);
}

// The three stages of one lane, shared by the lane loops and the scalar det_exp. 1: x clamped and
// t = round(x / ln2) + shifter (k in the low bits).
template <typename S>
inline S clamped(S x) noexcept {
    using C = ExpConstants<S>;
    return x < C::lo ? C::lo : (x > C::hi ? C::hi : x);  // NaN stays NaN to the end
}

template <typename S>
inline S shifted(S xc) noexcept { return xc * ExpConstants<S>::inv_ln2 + ExpConstants<S>::shifter; }

// 2: the bits of 2^k from t's: the shifter's bits are bits(shifter) + k, and
// bits(shifter) << mantissa is 0 (mod 2^w).
template <typename U, typename S>
inline U two_k_bits(U t_bits) noexcept {
    return static_cast<U>((t_bits + ExpConstants<S>::bias) << ExpConstants<S>::mantissa);
}

// The polynomial term's r as it is (the scalar det_exp).
struct SameR {
    template <typename V>
    V operator()(V r) const noexcept { return r; }
};

// 3: exp(r) times 2^k. V: S or two lanes of S; term_r(r): the r of the term r² q(r).
template <typename S, typename V = S, typename R = SameR>
inline V finish(V t, V xc, V two_k, R term_r = R{}) noexcept {
    using C = ExpConstants<S>;
    const V kd = t - C::shifter;  // k, exact
    const V hi = xc - kd * C::ln2_hi;  // exact (Sterbenz; k ln2_hi exact)
    const V lo = kd * C::ln2_lo;
    const V r = hi - lo;
    const V rq = term_r(r);
    const V e = S(1) + (hi - (lo - (rq * rq) * polynomial<S>(rq)));  // exp(r)
    return e * two_k;
}

}  // namespace detail

// y[i] = exp(x[i]) for x clamped to [lo, hi] (ExpConstants; NaN gives a NaN); the sigmoid calls it
// with |x| <= 40, where it is within 1 ulp of the exact value (ctest exp). Each stage is a loop
// over the N lanes without branches, so that the compiler runs them as vectors (SSE2: two doubles);
// every lane sees the same operations in the same order as the scalar det_exp.
template <typename S, int N>
AOFC_INLINE void det_exp(const S (&x)[N], S (&y)[N]) noexcept {  // x may be y
    using U = typename detail::ExpConstants<S>::U;
    S t[N];
    U kb[N];
    AOFC_UNROLL
    for (int i = 0; i < N; ++i) {
        const S xc = detail::clamped(x[i]);
        t[i] = detail::shifted(xc);
        y[i] = xc;  // y holds the clamped x until the last loop
    }
    std::memcpy(kb, t, sizeof kb);
    AOFC_UNROLL
    for (int i = 0; i < N; ++i) kb[i] = detail::two_k_bits<U, S>(kb[i]);
    AOFC_UNROLL
    for (int i = 0; i < N; ++i) {
        S two_k;
        std::memcpy(&two_k, &kb[i], sizeof two_k);
        y[i] = detail::finish<S>(t[i], y[i], two_k);
    }
}

// One value: the same stages without arrays.
template <typename S>
AOFC_INLINE S det_exp(S x) noexcept {
    using U = typename detail::ExpConstants<S>::U;
    const S xc = detail::clamped(x);
    const S t = detail::shifted(xc);
    U kb;
    std::memcpy(&kb, &t, sizeof kb);
    kb = detail::two_k_bits<U, S>(kb);
    S two_k;
    std::memcpy(&two_k, &kb, sizeof two_k);
    return detail::finish<S>(t, xc, two_k);
}

#if AOFC_LANES
// Two values in the lanes of one (lanes.hpp): the same stages, lane by lane.
// xc: already within [lo, hi] (or NaN), where detail::clamped returns it unchanged (the sigmoid's
// ±40 clip): the clamp left out.
template <typename S>
AOFC_INLINE lanes::Pair<S> det_exp_lanes_clamped(lanes::Pair<S> xc) noexcept {
    using C = detail::ExpConstants<S>;
    const lanes::Pair<S> t = xc * C::inv_ln2 + C::shifter;    // as detail::shifted
    lanes::Bits<S> kb;
    std::memcpy(&kb, &t, sizeof kb);
    kb = (kb + static_cast<typename C::U>(C::bias)) << C::mantissa;  // as detail::two_k_bits
    lanes::Pair<S> two_k;
    std::memcpy(&two_k, &kb, sizeof two_k);
    // |r| < 2^-60 (float: 2^-30) taken as +0 in the polynomial's term: that term is then below a
    // quarter of an ulp of what it is added to (lo, or hi = r when k = 0), so e has the same bits,
    // and r², r⁴, r⁸ stay normal numbers where the NN's weights decay (subnormal operands are slow
    // on some CPUs). ctest exp compares it with det_exp.
    const auto term_r = [](lanes::Pair<S> r) { return lanes::flush(r, sizeof(S) >= 8 ? S(0x1p-60) : S(0x1p-30)); };
    return detail::finish<S>(t, xc, two_k, term_r);
}

template <typename S>
AOFC_INLINE lanes::Pair<S> det_exp_lanes(lanes::Pair<S> x) noexcept {
    using C = detail::ExpConstants<S>;
    return det_exp_lanes_clamped<S>(lanes::clamp(x, C::lo, C::hi));  // as detail::clamped
}
#endif

namespace detail {
// det_exp out of line, for the scalar forward pass: its temporaries stay out of the step's frame
// (the step's stack on a Cortex-M, docs/deploy.md).
template <typename S>
AOFC_NOINLINE S det_exp_call(S x) noexcept { return det_exp(x); }
}  // namespace detail

}  // namespace aofc
