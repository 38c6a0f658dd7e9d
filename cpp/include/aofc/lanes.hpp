// Two lanes of a scalar as one value (GCC's and Clang's vector extension): the NN's loops over
// neurons run two at a time on SSE2 or NEON, each lane the scalar code's operations in its order
// (an element-wise IEEE operation rounds as the scalar one does; -ffp-contract=off holds for
// vectors too), so the bits are those of the scalar code and of aofc_rt.reference. Elsewhere
// (a Cortex-M, another compiler) AOFC_LANES is 0 and the scalar code runs.
#pragma once

#include <cstdint>
#include <cstring>
#include <type_traits>

#include "hints.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

// -DAOFC_LANES=0 builds the scalar code where lanes exist (the host then tests what a Cortex-M
// flies); lanes cannot be forced on where the compiler has no vector registers for them.
#if (defined(__SSE2__) || defined(__ARM_NEON)) && defined(__GNUC__)
#define AOFC_LANES_AVAILABLE 1
#else
#define AOFC_LANES_AVAILABLE 0
#endif
#ifndef AOFC_LANES
#define AOFC_LANES AOFC_LANES_AVAILABLE
#elif AOFC_LANES && !AOFC_LANES_AVAILABLE
#error "AOFC_LANES=1 needs GCC or Clang with SSE2 or NEON"
#endif

// On a member that only the vector-register build uses (an empty type on the scalar path): there
// it takes no storage, so each build's controller has its own layout (c_api.storage_bytes).
#if AOFC_LANES
#define AOFC_LANES_MEMBER
#else
#define AOFC_LANES_MEMBER [[no_unique_address]]
#endif

#if AOFC_LANES
namespace aofc {
namespace lanes {

template <typename S>
struct PairOf {
    typedef S type __attribute__((vector_size(2 * sizeof(S))));
};
template <typename S>
using Pair = typename PairOf<S>::type;

// The unsigned integer lanes of the same width (exp's 2^k bits).
template <typename S>
using Bits = typename PairOf<std::conditional_t<sizeof(S) == 8, std::uint64_t, std::uint32_t>>::type;

template <typename S>
AOFC_INLINE Pair<S> load(const S* x) noexcept {
    Pair<S> v;
    std::memcpy(&v, x, sizeof v);
    return v;
}

template <typename S>
AOFC_INLINE void store(S* x, Pair<S> v) noexcept { std::memcpy(x, &v, sizeof v); }

template <typename S>
AOFC_INLINE Pair<S> splat(S x) noexcept { return Pair<S>{x, x}; }

// |x| per lane: the sign bit cleared.
template <typename S>
AOFC_INLINE Pair<S> abs(Pair<S> x) noexcept {
#if defined(__SSE2__)
    // x & 0x7ff…f: andpd with the constant from memory and x as the destination, so no register
    // copy of a mask (andnpd's mask is its destination): one instruction where x is not needed after
    if constexpr (sizeof(S) == 8)
        return _mm_and_pd(x, _mm_castsi128_pd(_mm_set1_epi64x(0x7fffffffffffffffLL)));
#endif
    using B = Bits<S>;
    return (Pair<S>)((B)x & (~B{} >> 1));
}

// linalg::flush per lane: |x| < tiny() to +0 (NaN kept): |x| by clearing the sign bit, then
// x's bits kept where |x| >= tiny (or NaN). Three operations per pair.
template <typename S>
AOFC_INLINE Pair<S> flush_abs(Pair<S> x, Pair<S> a, S tiny) noexcept {  // a = abs(x) at hand
    using B = Bits<S>;
    return (Pair<S>)((B)x & ~(B)(a < tiny));
}

template <typename S>
AOFC_INLINE Pair<S> flush(Pair<S> x, S tiny) noexcept { return flush_abs<S>(x, abs<S>(x), tiny); }

// linalg::clamp per lane: x < lo ? lo : (hi < x ? hi : x). On SSE2, maxpd(lo, x) is lo > x ? lo : x
// and minpd(hi, x) is hi < x ? hi : x (each the second operand on NaN and ties): the same values.
template <typename S>
AOFC_INLINE Pair<S> clamp(Pair<S> x, S lo, S hi) noexcept {
#if defined(__SSE2__)
    if constexpr (sizeof(S) == 8) return _mm_min_pd(splat(hi), _mm_max_pd(splat(lo), x));
#endif
    return x < lo ? splat(lo) : (hi < x ? splat(hi) : x);
}

// x < m ? x : m per lane (m where x is NaN): minpd(x, m) on SSE2.
template <typename S>
AOFC_INLINE Pair<S> min(Pair<S> x, Pair<S> m) noexcept {
#if defined(__SSE2__)
    if constexpr (sizeof(S) == 8) return _mm_min_pd(x, m);
#endif
    return x < m ? x : m;
}

}  // namespace lanes
}  // namespace aofc
#endif
