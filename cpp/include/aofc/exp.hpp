// The project's own exp, for the sigmoid (eq. 79): the same bits on every machine, libm and ISA.
// Only +, -, *, / in a fixed order (no FMA: the core is built with -ffp-contract=off) and exact
// scaling by 2^k. aofc_rt.reference.det_exp is the same sequence in Python floats.
//
// Method (fdlibm's e_exp.c and e_expf.c, whose Remez coefficients these are): x = k ln2 + r with
// |r| <= ln2/2 (Cody-Waite: ln2 split in two so that k ln2_hi is exact), then
// exp(r) = 1 + r + r c / (2 - c), c = r - r^2 (P1 + r^2 (P2 + ...)), then the exact product by 2^k.
// Accuracy measured over the sigmoid's clipped range [-40, 40] against a correctly rounded exp:
// docs/deploy.md ("The deterministic exp").
#pragma once

#include <cstdint>
#include <cstring>
#include <type_traits>

namespace aofc {

namespace detail {

// k = round(x / ln2) to nearest even by the shifter trick (exact for |x / ln2| < 2^51, resp. 2^22):
// branch-free, so loops over neurons vectorise.
template <typename S>
struct ExpConstants;

template <>
struct ExpConstants<double> {
    static constexpr double lo = -708.0, hi = 709.0;  // 2^k stays a normal number
    static constexpr double inv_ln2 = 0x1.71547652b82fep+0;
    static constexpr double shifter = 0x1.8p52;
    static constexpr double ln2_hi = 0x1.62e42feep-1;  // 32 significant bits: k ln2_hi exact
    static constexpr double ln2_lo = 0x1.a39ef35793c76p-33;
    static constexpr double P1 = 0x1.555555555553ep-3, P2 = -0x1.6c16c16bebd93p-9, P3 = 0x1.1566aaf25de2cp-14,
                            P4 = -0x1.bbd41c5d26bf1p-20, P5 = 0x1.6376972bea4d0p-25;
};

template <>
struct ExpConstants<float> {
    static constexpr float lo = -87.0f, hi = 88.0f;
    static constexpr float inv_ln2 = 0x1.715476p+0f;
    static constexpr float shifter = 0x1.8p23f;
    static constexpr float ln2_hi = 0x1.62e4p-1f;  // 17 significant bits
    static constexpr float ln2_lo = 0x1.7f7d1cp-20f;
    static constexpr float P1 = 0x1.55551ep-3f, P2 = -0x1.6aa42ap-9f;  // e_expf.c: two terms suffice
};

inline double pow2(std::int64_t k) noexcept {  // 2^k, k in [-1022, 1023]
    const std::uint64_t bits = static_cast<std::uint64_t>(k + 1023) << 52;
    double x;
    std::memcpy(&x, &bits, sizeof x);
    return x;
}

inline float pow2(std::int32_t k) noexcept {  // 2^k, k in [-126, 127]
    const std::uint32_t bits = static_cast<std::uint32_t>(k + 127) << 23;
    float x;
    std::memcpy(&x, &bits, sizeof x);
    return x;
}

inline double polynomial(double r2) noexcept {
    using C = ExpConstants<double>;
    return C::P1 + r2 * (C::P2 + r2 * (C::P3 + r2 * (C::P4 + r2 * C::P5)));
}

inline float polynomial(float r2) noexcept {
    using C = ExpConstants<float>;
    return C::P1 + r2 * C::P2;
}

}  // namespace detail

// exp(x) for x clamped to [lo, hi] (ExpConstants; NaN gives NaN): the sigmoid calls it with
// |x| <= 40, where it is within 1 ulp of the exact value (measured: docs/deploy.md).
template <typename S>
inline S det_exp(S x) noexcept {
    using C = detail::ExpConstants<S>;
    using I = typename std::conditional<sizeof(S) == 8, std::int64_t, std::int32_t>::type;
    const bool nan = !(x == x);                               // selects, not branches: vectorises
    const S xc = nan ? S(0) : (x < C::lo ? C::lo : (x > C::hi ? C::hi : x));
    const S kd = (xc * C::inv_ln2 + C::shifter) - C::shifter;  // round(x / ln2), exact integer
    const S hi = xc - kd * C::ln2_hi;                          // exact (Sterbenz, k ln2_hi exact)
    const S lo = kd * C::ln2_lo;
    const S r = hi - lo;
    const S r2 = r * r;
    const S c = r - r2 * detail::polynomial(r2);
    const S er = S(1) - ((lo - (r * c) / (S(2) - c)) - hi);  // exp(r), fdlibm's order of operations
    const S y = er * detail::pow2(static_cast<I>(kd));
    return nan ? x : y;
}

}  // namespace aofc
