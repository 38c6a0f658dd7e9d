// Sums in one fixed order. Eigen's vectorised reductions and products re-associate sums; the
// bit-exact contract with the NumPy reference needs each sum to run over its index from 0,
// starting at 0. Storage is Eigen's; only the arithmetic is spelled out here.
#pragma once

#include <cmath>
#include <limits>
#include <type_traits>

#include <Eigen/Core>

#include "hints.hpp"
#include "lanes.hpp"

namespace aofc {
namespace linalg {

template <typename S>
constexpr S tiny() noexcept { return sizeof(S) >= 8 ? S(1e-100) : S(1e-30); }

// |x| below tiny() is stored as +0: no subnormal number reaches a state (they slow a step tenfold).
template <typename S>
inline S flush(S x) noexcept { return std::abs(x) < tiny<S>() ? S(0) : x; }

// The subnormal values among x[0..n) set to +0 (|x| below the smallest normal number): the weight
// laws' anchors W0 and V0 at init (Controller::init, docs/notes.md). Out of line, on a pointer:
// one copy per scalar type in a Cortex-M's flash.
template <typename S>
AOFC_NOINLINE void zero_subnormal(S* x, int n) noexcept {
    for (int i = 0; i < n; ++i)
        if (std::abs(x[i]) < std::numeric_limits<S>::min()) x[i] = S(0);
}

// Whether every x[0..n) is +0 (not -0, not NaN): Controller::init's test for nn::sigma_law_zero.
template <typename S>
AOFC_NOINLINE bool all_positive_zero(const S* x, int n) noexcept {
    for (int i = 0; i < n; ++i)
        if (!(x[i] == S(0)) || std::signbit(x[i])) return false;
    return true;
}

// dst = src with tiny values flushed: the copy into the committed state does the flush.
template <typename A, typename B>
inline void flush_into(const Eigen::MatrixBase<A>& src, Eigen::MatrixBase<B>& dst) noexcept {
    for (Eigen::Index i = 0; i < src.rows(); ++i)
        for (Eigen::Index j = 0; j < src.cols(); ++j) dst(i, j) = flush(src(i, j));
}

// The same for fixed-size plain matrices, two lanes at a time where there are vector registers
// (element by element, so dst may be src).
template <typename A, typename B>
inline void flush_into(const Eigen::PlainObjectBase<A>& src, Eigen::PlainObjectBase<B>& dst) noexcept {
    using S = typename A::Scalar;
    constexpr int n = A::SizeAtCompileTime;
    static_assert(n >= 0 && n == B::SizeAtCompileTime, "fixed, equal sizes");
    const S* x = src.data();
    S* d = dst.data();
    int i = 0;
#if AOFC_LANES
    AOFC_UNROLL
    for (; i + 1 < n; i += 2) lanes::store(d + i, lanes::flush(lanes::load(x + i), tiny<S>()));
#endif
    for (; i < n; ++i) d[i] = flush(x[i]);
}

// Σ 0·x: +-0 when every x is finite, NaN otherwise (0·±Inf and 0·NaN are NaN, and NaN sticks).
// One comparison for many values, no branch per element.
template <typename Derived>
inline typename Derived::Scalar zero_sum(const Eigen::MatrixBase<Derived>& x) noexcept {
    using S = typename Derived::Scalar;
    S z(0);
    for (Eigen::Index i = 0; i < x.rows(); ++i)
        for (Eigen::Index j = 0; j < x.cols(); ++j) z = z + S(0) * x(i, j);
    return z;
}

// zero_sum's test over a whole fixed-size matrix, in any order (two lanes at a time where there
// are vector registers): == 0 exactly when zero_sum(x) == 0, since ±0 sums to ±0 in any order and
// a NaN in any order stays NaN. Its sign of zero is not zero_sum's.
template <typename Derived>
inline typename Derived::Scalar zero_sum_any(const Eigen::PlainObjectBase<Derived>& x) noexcept {
    using S = typename Derived::Scalar;
    constexpr int n = Derived::SizeAtCompileTime;
    static_assert(n >= 0, "fixed-size storage");
    const S* d = x.data();
    S z(0);
    int i = 0;
#if AOFC_LANES
    if constexpr (n >= 2) {
        lanes::Pair<S> zp = lanes::splat(S(0)) * lanes::load(d);
        AOFC_UNROLL
        for (i = 2; i + 1 < n; i += 2) zp = zp + S(0) * lanes::load(d + i);
        z = zp[0] + zp[1];
    }
#endif
    for (; i < n; ++i) z = z + S(0) * d[i];
    return z;
}

template <typename Derived>
inline bool all_finite(const Eigen::MatrixBase<Derived>& x) noexcept {
    return zero_sum(x) == typename Derived::Scalar(0);
}

template <typename S>
inline bool finite(S x) noexcept { return S(0) * x == S(0); }

template <typename S, typename = std::enable_if_t<std::is_arithmetic<S>::value>>
inline bool all_finite(S x) noexcept { return finite(x); }

// Every entry > 0 (false for NaN; +Inf passes).
template <typename Derived>
inline bool all_positive(const Eigen::MatrixBase<Derived>& x) noexcept {
    bool ok = true;
    for (Eigen::Index i = 0; i < x.rows(); ++i)
        for (Eigen::Index j = 0; j < x.cols(); ++j) ok = ok && x(i, j) > typename Derived::Scalar(0);
    return ok;
}

template <typename S, typename = std::enable_if_t<std::is_arithmetic<S>::value>>
inline bool all_positive(S x) noexcept { return x > S(0); }

// The part of x in use under a shape string (Sizes::dims_of): rows × cols or a vector's head (the
// filter's fields, sized by n_f). finite_used: every entry in use finite; zero_outside: the rest 0.
template <typename Sz>
inline void used_dims(const Sz& z, const char* shape, Eigen::Index rows, Eigen::Index cols, Eigen::Index& r,
                      Eigen::Index& c) noexcept {
    int d[2] = {0, 0};
    const int nd = z.dims_of(shape, d);
    r = nd >= 1 ? d[0] : rows;
    c = nd == 2 ? d[1] : cols;
    r = r < 0 ? 0 : r > rows ? rows : r;
    c = c < 0 ? 0 : c > cols ? cols : c;
}

template <typename Derived, typename Sz>
inline bool finite_used(const Eigen::MatrixBase<Derived>& x, const Sz& z, const char* shape) noexcept {
    Eigen::Index r = 0, c = 0;
    used_dims(z, shape, x.rows(), x.cols(), r, c);
    bool ok = true;
    for (Eigen::Index i = 0; i < r; ++i)
        for (Eigen::Index j = 0; j < c; ++j) ok = ok && finite(x(i, j));
    return ok;
}

template <typename Derived, typename Sz>
inline void zero_outside(Eigen::MatrixBase<Derived>& x, const Sz& z, const char* shape) noexcept {
    Eigen::Index r = 0, c = 0;
    used_dims(z, shape, x.rows(), x.cols(), r, c);
    for (Eigen::Index i = 0; i < x.rows(); ++i)
        for (Eigen::Index j = 0; j < x.cols(); ++j)
            if (i >= r || j >= c) x(i, j) = typename Derived::Scalar(0);
}

template <typename A, typename B>
inline typename A::Scalar dot(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) noexcept {
    typename A::Scalar s(0);
    for (Eigen::Index i = 0; i < a.size(); ++i) s = s + a(i) * b(i);
    return s;
}

#if AOFC_LANES
// Rows of small matrices two to a vector, column by column (made at init): rows 2k and 2k + 1 of
// column j in c[k][j] (a last odd row beside a 0). matvec_rows then sums each row over the columns
// in order, as dot and matvec do, two rows per instruction.
template <typename S, int Rows, int Cols>
struct PackedRows {
    static constexpr int rows = Rows, cols = Cols, pairs = (Rows + 1) / 2;
    lanes::Pair<S> c[pairs][Cols];

    void set(int i, int j, S a) noexcept { c[i / 2][j][i % 2] = a; }
};

// y[0, 2 pairs) = the packed rows times x[0, Cols): ((0 + a_0 x_0) + a_1 x_1) + … per row.
template <typename S, int Rows, int Cols>
AOFC_INLINE void matvec_rows(const PackedRows<S, Rows, Cols>& A, const S* x, S* y) noexcept {
    using P = lanes::Pair<S>;
    constexpr int n = PackedRows<S, Rows, Cols>::pairs;
    P acc[n];
    AOFC_UNROLL
    for (int k = 0; k < n; ++k) acc[k] = lanes::splat(S(0));
    AOFC_UNROLL
    for (int j = 0; j < Cols; ++j) {
        const P xj = lanes::splat(x[j]);
        AOFC_UNROLL
        for (int k = 0; k < n; ++k) acc[k] = acc[k] + A.c[k][j] * xj;
    }
    AOFC_UNROLL
    for (int k = 0; k < n; ++k) lanes::store(y + 2 * k, acc[k]);
}
#endif

// y = A x, each row summed over the columns in order.
template <typename M, typename X, typename Y>
inline void matvec(const Eigen::MatrixBase<M>& A, const Eigen::MatrixBase<X>& x, Eigen::MatrixBase<Y>& y) noexcept {
    using S = typename M::Scalar;
    for (Eigen::Index i = 0; i < A.rows(); ++i) {
        S s(0);
        for (Eigen::Index j = 0; j < A.cols(); ++j) s = s + A(i, j) * x(j);
        y(i) = s;
    }
}

// Frobenius norm, squares summed row by row in index order.
template <typename Derived>
inline typename Derived::Scalar frobenius(const Eigen::MatrixBase<Derived>& x) noexcept {
    typename Derived::Scalar s(0);
    for (Eigen::Index i = 0; i < x.rows(); ++i)
        for (Eigen::Index j = 0; j < x.cols(); ++j) s = s + x(i, j) * x(i, j);
    return std::sqrt(s);
}

// The projection onto the ball of radius bound scales by bound / norm (1 - project_margin) when
// the norm exceeds it: the margin keeps the rounded norm of the result at or below the bound.
template <typename S>
constexpr S project_margin() noexcept { return sizeof(S) >= 8 ? S(1e-12) : S(1e-5); }

// The margin by which a norm bound must be below the bound to prove the ordered norm below it
// too: far above the rounding of any order of summation.
template <typename S>
constexpr S estimate_margin() noexcept { return sizeof(S) >= 8 ? S(1e-9) : S(1e-3); }

// n: an upper bound on the 2-norm (such as Σ|x_i| in any order; NaN says false), below the bound by
// the margin: n < bound (1 - estimate_margin), and then the ordered norm is below the bound too, so
// the projection (aofc_rt.reference.project) would not scale x, bit for bit.
template <typename S>
inline bool norm_clearly_inside(S n, S bound) noexcept { return n < bound * (S(1) - estimate_margin<S>()); }

// x flushed in place (|x| < tiny() to +0), element by element.
template <typename Derived>
inline void flush_all(Eigen::MatrixBase<Derived>& x) noexcept {
    using S = typename Derived::Scalar;
    constexpr int n = Derived::SizeAtCompileTime;
    static_assert(n >= 0, "fixed-size storage");
    S* d = x.derived().data();
    int i = 0;
#if AOFC_LANES
    AOFC_UNROLL
    for (; i + 1 < n; i += 2) lanes::store(d + i, lanes::flush(lanes::load(d + i), tiny<S>()));
#endif
    for (; i < n; ++i) d[i] = flush(d[i]);
}

// The second half of the projection on x already flushed, n the norm of x before the flush: scaled
// and flushed again when n exceeds the bound.
template <typename Derived>
inline bool project_flushed(Eigen::MatrixBase<Derived>& x, typename Derived::Scalar n,
                            typename Derived::Scalar bound) noexcept {
    using S = typename Derived::Scalar;
    if (!(n > bound)) return false;
    const S f = bound / n * (S(1) - project_margin<S>());
    for (Eigen::Index i = 0; i < x.rows(); ++i)
        for (Eigen::Index j = 0; j < x.cols(); ++j) x(i, j) = flush(x(i, j) * f);
    return true;
}

// dst = src flushed, then projected as aofc_rt.reference.project projects src, flushed again: one pass
// that sums the squares of src (in frobenius' order) while it stores; a second only to scale. The
// same bits as the projection of src followed by flush_into(src, dst): a flushed value |x| < tiny() scales
// to |x f| < tiny() (f < 1), flushed to +0 either way. dst may be src.
template <typename A, typename B>
inline bool flush_project_into(const Eigen::MatrixBase<A>& src, Eigen::MatrixBase<B>& dst,
                               typename A::Scalar bound) noexcept {
    using S = typename A::Scalar;
    S sq(0);
    for (Eigen::Index i = 0; i < src.rows(); ++i)
        for (Eigen::Index j = 0; j < src.cols(); ++j) {
            const S x = src(i, j);
            sq = sq + x * x;
            dst(i, j) = flush(x);
        }
    return project_flushed(dst, std::sqrt(sq), bound);
}

template <typename Derived>
AOFC_NOINLINE bool flush_scale_in_place(Eigen::PlainObjectBase<Derived>& x, typename Derived::Scalar norm,
                                        typename Derived::Scalar bound, bool maybe_tiny) noexcept;  // below

// flush_project_into(x, x, bound) for a fixed-size x, given whether some |x| < tiny() (NaN aside;
// false: flush changes nothing). The ordered sum of squares, then one pass in lanes: x f flushed
// when projecting (flush(flush(x) f) = flush(x f), as f < 1), else x flushed only if some value
// needs it. The same bits as flush_project_into. Out of line: it runs only near the bound, and
// inlined it would slow the common step.
template <typename Derived>
AOFC_NOINLINE bool flush_project_in_place(Eigen::PlainObjectBase<Derived>& x, typename Derived::Scalar bound,
                                          bool maybe_tiny) noexcept {
    using S = typename Derived::Scalar;
    static_assert(Derived::SizeAtCompileTime >= 0, "fixed-size storage");
    S sq(0);
    for (Eigen::Index i = 0; i < x.rows(); ++i)
        for (Eigen::Index j = 0; j < x.cols(); ++j) sq = sq + x(i, j) * x(i, j);  // frobenius' order
    return flush_scale_in_place(x, std::sqrt(sq), bound, maybe_tiny);
}

// Its second half, given norm = the square root of that ordered sum (nn::update_V_squares makes it
// with the values).
template <typename Derived>
AOFC_NOINLINE bool flush_scale_in_place(Eigen::PlainObjectBase<Derived>& x, typename Derived::Scalar norm,
                                        typename Derived::Scalar bound, bool maybe_tiny) noexcept {
    using S = typename Derived::Scalar;
    constexpr int n = Derived::SizeAtCompileTime;
    static_assert(n >= 0, "fixed-size storage");
    if (!(norm > bound)) {
        if (maybe_tiny) flush_all(x);
        return false;
    }
    const S f = bound / norm * (S(1) - project_margin<S>());
    S* d = x.data();
    int i = 0;
#if AOFC_LANES
    AOFC_UNROLL_2
    for (; i + 1 < n; i += 2) lanes::store(d + i, lanes::flush(lanes::load(d + i) * f, tiny<S>()));
#endif
    for (; i < n; ++i) d[i] = flush(d[i] * f);
    return true;
}

// flush_project_into for distinct fixed-size src and dst: first, in one pass, dst = src flushed and
// Σ|src| (any order, an upper bound on the norm); the ordered norm (and the scaling) only when that
// bound is not clearly inside (norm_clearly_inside). The same bits as flush_project_into.
template <typename A, typename B>
inline bool flush_project_copy(const Eigen::PlainObjectBase<A>& src, Eigen::PlainObjectBase<B>& dst,
                               typename A::Scalar bound) noexcept {
    static_assert(A::SizeAtCompileTime >= 0 && A::SizeAtCompileTime == B::SizeAtCompileTime, "fixed, equal sizes");
#if AOFC_LANES
    using S = typename A::Scalar;
    constexpr int n = A::SizeAtCompileTime;
    const S* x = src.data();
    S* d = dst.data();
    S l1(0);
    int i = 0;
    if constexpr (n >= 2) {
        lanes::Pair<S> acc = lanes::splat(S(0));
        AOFC_UNROLL
        for (; i + 1 < n; i += 2) {
            const lanes::Pair<S> v = lanes::load(x + i), a = lanes::abs<S>(v);
            acc = acc + a;
            lanes::store(d + i, lanes::flush_abs(v, a, tiny<S>()));
        }
        l1 = acc[0] + acc[1];
    }
    for (; i < n; ++i) {
        l1 = l1 + std::abs(x[i]);
        d[i] = flush(x[i]);
    }
    if (norm_clearly_inside(l1, bound)) return false;
#endif
    return flush_project_into(src, dst, bound);  // without lanes, the one pass is fewer instructions
}

// out = A x + B u (a discrete state update), each product summed in order, then added.
template <typename MA, typename X, typename MB, typename U, typename Y>
inline void affine(const Eigen::MatrixBase<MA>& A, const Eigen::MatrixBase<X>& x, const Eigen::MatrixBase<MB>& B,
                   const Eigen::MatrixBase<U>& u, Eigen::MatrixBase<Y>& out) noexcept {
    using S = typename MA::Scalar;
    for (Eigen::Index i = 0; i < A.rows(); ++i) {
        S ax(0), bu(0);
        for (Eigen::Index j = 0; j < A.cols(); ++j) ax = ax + A(i, j) * x(j);
        for (Eigen::Index j = 0; j < B.cols(); ++j) bu = bu + B(i, j) * u(j);
        out(i) = ax + bu;
    }
}

// Σ |a_i| in index order: a bound on |a · x| per unit of max |x_i|.
template <typename Derived>
inline typename Derived::Scalar abs_sum(const Eigen::MatrixBase<Derived>& a) noexcept {
    typename Derived::Scalar s(0);
    for (Eigen::Index i = 0; i < a.rows(); ++i)
        for (Eigen::Index j = 0; j < a.cols(); ++j) s = s + std::abs(a(i, j));
    return s;
}

// The largest Σ_j |A(i, j)| (the induced max-norm): a bound on max |(A x)_i| per unit of max |x_j|.
template <typename Derived>
inline typename Derived::Scalar max_abs_row_sum(const Eigen::MatrixBase<Derived>& A) noexcept {
    using S = typename Derived::Scalar;
    S m(0);
    for (Eigen::Index i = 0; i < A.rows(); ++i) {
        S s(0);
        for (Eigen::Index j = 0; j < A.cols(); ++j) s = s + std::abs(A(i, j));
        m = m < s ? s : m;
    }
    return m;
}

// Whether every |x_i| <= bound (false for NaN).
template <typename Derived>
inline bool all_within(const Eigen::MatrixBase<Derived>& x, typename Derived::Scalar bound) noexcept {
    bool ok = true;
    for (Eigen::Index i = 0; i < x.rows(); ++i)
        for (Eigen::Index j = 0; j < x.cols(); ++j) {
            const bool in = std::abs(x(i, j)) <= bound;
            ok = ok & in;  // not &&: no branch per entry
        }
    return ok;
}

// The cold paths' checks (validate, set_state) over contiguous storage (DontAlign matrices and
// vector heads), out of line: one call per field instead of a loop inlined for each. The same
// answers as all_finite and all_within, and frobenius' sum in its order (row-major storage).
template <typename S>
AOFC_NOINLINE bool finite_n(const S* x, Eigen::Index n) noexcept {
    S z(0);
    for (Eigen::Index i = 0; i < n; ++i) z = z + S(0) * x[i];
    return z == S(0);
}

template <typename S>
AOFC_NOINLINE bool within_n(const S* x, Eigen::Index n, S bound) noexcept {
    bool ok = true;
    for (Eigen::Index i = 0; i < n; ++i) ok = ok && std::abs(x[i]) <= bound;
    return ok;
}

template <typename S>
AOFC_NOINLINE S frobenius_n(const S* x, Eigen::Index n) noexcept {
    S s(0);
    for (Eigen::Index i = 0; i < n; ++i) s = s + x[i] * x[i];
    return std::sqrt(s);
}

template <typename Derived>
inline bool finite_all(const Eigen::DenseBase<Derived>& x) noexcept { return finite_n(x.derived().data(), x.size()); }

template <typename S, typename = std::enable_if_t<std::is_arithmetic<S>::value>>
inline bool finite_all(S x) noexcept { return finite(x); }

template <typename Derived>
inline bool within_all(const Eigen::DenseBase<Derived>& x, typename Derived::Scalar bound) noexcept {
    return within_n(x.derived().data(), x.size(), bound);
}

template <typename Derived>
inline typename Derived::Scalar frobenius_all(const Eigen::DenseBase<Derived>& x) noexcept {
    return frobenius_n(x.derived().data(), x.size());
}

template <typename S>
inline S clamp(S x, S lo, S hi) noexcept { return x < lo ? lo : (hi < x ? hi : x); }

}  // namespace linalg
}  // namespace aofc
