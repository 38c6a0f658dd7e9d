// step's input guard: y_com, y and each ȳ_i finite and within its bound (Params: y_com_max, y_max,
// ybar_max); otherwise the Status bits that say which.
#pragma once

#include <cmath>
#include <limits>

#include "hints.hpp"
#include "lanes.hpp"
#include "linalg.hpp"
#include "params.hpp"
#include "status.hpp"

namespace aofc {
namespace input_bounds {

// What is wrong with the inputs (kOk: nothing).
template <class T>
Status flags(const Params<T>& p, typename T::Scalar y_com, typename T::Scalar y,
              const typename T::VecNYB& ybar_in) noexcept {
    using linalg::finite;
    Status status = kOk;
    if (!finite(y_com)) status |= kBadYCom;
    if (!finite(y)) status |= kBadY;
    if (!linalg::all_finite(ybar_in)) status |= kBadYbar;
    // Beyond a bound (finite values only: ±Inf is already flagged as not finite).
    if (finite(y_com) && std::abs(y_com) > p.y_com_max) status |= kRangeYCom;
    if (finite(y) && std::abs(y) > p.y_max) status |= kRangeY;
    for (int i = 0; i < T::n_ybar; ++i)
        if (finite(ybar_in(i)) && std::abs(ybar_in(i)) > p.ybar_max(i)) status |= kRangeYbar;
    return status;
}

// The same, out of line: for inputs that check's common-case test refused (never kOk then).
template <class T>
AOFC_COLD Status flags_cold(const Params<T>& p, typename T::Scalar y_com, typename T::Scalar y,
                             const typename T::VecNYB& ybar_in) noexcept {
    return flags(p, y_com, y, ybar_in);
}

#if AOFC_LANES
// Each bound as check tests it (pack, at init): the bound, or the largest finite number where the
// bound is +Inf.
template <class T>
struct Max {
    typename T::Scalar v[2 + T::n_ybar];
};

template <class T>
AOFC_COLD void pack(const Params<T>& p, Max<T>& m) noexcept {
    using S = typename T::Scalar;
    constexpr S big = std::numeric_limits<S>::max();
    const auto finite_max = [](S b) { return b < big ? b : big; };
    m.v[0] = finite_max(p.y_com_max);
    m.v[1] = finite_max(p.y_max);
    for (int i = 0; i < T::n_ybar; ++i) m.v[2 + i] = finite_max(p.ybar_max(i));
}

// The common case in one test: every |input| within Max (NaN fails every comparison); otherwise
// flags says which. (On a Cortex-M the flags one by one: this test's registers cost the step
// 8 B of stack.)
template <class T>
AOFC_INLINE Status check(const Params<T>& p, const Max<T>& m, typename T::Scalar y_com, typename T::Scalar y,
                         const typename T::VecNYB& ybar_in) noexcept {
    const bool in_y_com = std::abs(y_com) <= m.v[0], in_y = std::abs(y) <= m.v[1];
    bool in = in_y_com & in_y;  // & (not &&): one branch
    AOFC_UNROLL
    for (int i = 0; i < T::n_ybar; ++i) {
        const bool in_i = std::abs(ybar_in(i)) <= m.v[2 + i];
        in = in & in_i;
    }
    if (!in) return flags_cold(p, y_com, y, ybar_in);
    return kOk;
}
#else
template <class T>
struct Max {};

template <class T>
AOFC_COLD void pack(const Params<T>&, Max<T>&) noexcept {}

template <class T>
inline Status check(const Params<T>& p, const Max<T>&, typename T::Scalar y_com, typename T::Scalar y,
                    const typename T::VecNYB& ybar_in) noexcept {
    return flags(p, y_com, y, ybar_in);
}
#endif

}  // namespace input_bounds
}  // namespace aofc
