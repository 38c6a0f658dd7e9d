// What the code aofc_rt.export generates (NAME.hpp, NAME.cpp) needs from the core: parameters
// from constant arrays, the controller in a caller's opaque storage, checkpoints and telemetry to
// and from the flat C structs of NAME.h. No heap, no exceptions; entries come from the core's
// lists (AOFC_CHECKPOINT, AOFC_TELEMETRY), so no list is written here a second time.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <new>
#include <type_traits>

#include "controller.hpp"
#include "frame.hpp"
#include "state.hpp"

namespace aofc {
namespace c_api {

// The C API's return codes: Result's values, and these for a null pointer and for storage aligned
// below kStorageAlign (constructing there would fault on an aligned vector store).
constexpr int kNullPointer = -1;
constexpr int kMisaligned = -2;

// ---- parameters from constant data (NAME.hpp)

// An Eigen matrix from a row-major array (length 1 for an empty matrix: C++ has no empty arrays).
template <class S, std::size_t N, class M>
inline void load(const S (&src)[N], Eigen::MatrixBase<M>& dst) noexcept {
    static_assert(N == (M::SizeAtCompileTime > 0 ? std::size_t(M::SizeAtCompileTime) : 1u), "array length");
    for (Eigen::Index i = 0; i < dst.rows(); ++i)
        for (Eigen::Index j = 0; j < dst.cols(); ++j) dst(i, j) = src[i * dst.cols() + j];
}
// A scalar, count or flag (a count into a narrower integer saturated, as the binding does).
template <class V, class = std::enable_if_t<std::is_arithmetic<V>::value>>
inline void load(V src, V& dst) noexcept { dst = src; }
template <class I, class = std::enable_if_t<std::is_integral<I>::value && !std::is_same<I, int>::value>>
inline void load(int src, I& dst) noexcept { dst = count_cast<I>(src); }
// A field this instantiation does not use (a filter scalar with FCAP = 0).
template <class V>
inline void load(V, Unused&) noexcept {}

// ---- the controller in the caller's storage (NAME_t)

// The storage holds a magic word at offset 0 and the controller at kOffset, so storage whose first
// word is not the magic (zeroed, or never passed to init) is told apart (all functions then refuse)
// without touching it as an object: the magic is read as bytes. Bytes an earlier init left at the
// same address (a reused stack slot, a byte copy) carry the magic and are not told apart.
constexpr std::uint32_t kMagic = 0x43464F41u;  // "AOFC"
constexpr std::size_t kOffset = 16;
// NAME_STORAGE_ALIGN: what NAME_t declares, at least what the controller needs on any target.
constexpr std::size_t kStorageAlign = 16;

template <class T>
constexpr std::size_t storage_bytes() noexcept { return kOffset + sizeof(Controller<T>); }

// Whether p may hold a controller: tested on the address alone, before anything is read through it.
// NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast): an address's value (docs/deviations.md)
inline bool aligned(const void* p) noexcept { return reinterpret_cast<std::uintptr_t>(p) % kStorageAlign == 0; }

// storage: non-null and aligned(storage) (the caller refuses anything else with its own code).
template <class T>
inline Controller<T>* construct(unsigned char* storage) noexcept {
    // NOLINTNEXTLINE(cppcoreguidelines-owning-memory): placement new into the caller's storage, no heap
    Controller<T>* c = ::new (static_cast<void*>(storage + kOffset)) Controller<T>();
    std::memcpy(storage, &kMagic, sizeof kMagic);
    return c;
}

template <class T>
inline Controller<T>* get(unsigned char* storage) noexcept {
    if (storage == nullptr || !aligned(storage)) return nullptr;
    std::uint32_t m = 0;
    std::memcpy(&m, storage, sizeof m);
    // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast): the object construct placed there
    return m == kMagic ? std::launder(reinterpret_cast<Controller<T>*>(storage + kOffset)) : nullptr;
}

template <class T>
inline const Controller<T>* get(const unsigned char* storage) noexcept {
    return get<T>(const_cast<unsigned char*>(storage));  // NOLINT(cppcoreguidelines-pro-type-const-cast): reads only
}

// ---- checkpoints <-> the C struct NAME_checkpoint_t

// Entries of a checkpoint in C: a vector as an array of its used length (a history's, not the
// ring capacity's), a matrix as a 2-d row-major array, a "1" entry as a scalar; an empty entry
// is a length-1 placeholder, written 0 and ignored on restore.
namespace detail {
inline int used(const Sizes& sz, const char* shape) noexcept {
    int d[2] = {0, 0};
    const int nd = sz.dims_of(shape, d);
    return nd < 0 ? 0 : nd == 0 ? 1 : nd == 1 ? d[0] : d[0] * d[1];
}
template <class M, class S, std::size_t N>
inline void put(const Eigen::MatrixBase<M>& m, int n, S (&dst)[N]) noexcept {
    for (std::size_t i = 0; i < N; ++i)
        dst[i] = static_cast<int>(i) < n && static_cast<Eigen::Index>(i) < m.size() ? m(static_cast<Eigen::Index>(i)) : S(0);
}
template <class M, class S, std::size_t R, std::size_t C>
inline void put(const Eigen::MatrixBase<M>& m, int, S (&dst)[R][C]) noexcept {
    static_assert(M::RowsAtCompileTime == R && M::ColsAtCompileTime == C, "matrix shape");
    for (std::size_t i = 0; i < R; ++i)
        for (std::size_t j = 0; j < C; ++j) dst[i][j] = m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
}
template <class S>
inline void put(S x, int, S& dst) noexcept { dst = x; }

template <class M, class S, std::size_t N>
inline void take(const S (&src)[N], int n, Eigen::MatrixBase<M>& m) noexcept {
    m.setZero();
    for (std::size_t i = 0; i < N; ++i)
        if (static_cast<int>(i) < n && static_cast<Eigen::Index>(i) < m.size()) m(static_cast<Eigen::Index>(i)) = src[i];
}
template <class M, class S, std::size_t R, std::size_t C>
inline void take(const S (&src)[R][C], int, Eigen::MatrixBase<M>& m) noexcept {
    static_assert(M::RowsAtCompileTime == R && M::ColsAtCompileTime == C, "matrix shape");
    for (std::size_t i = 0; i < R; ++i)
        for (std::size_t j = 0; j < C; ++j) m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = src[i][j];
}
template <class S>
inline void take(const S& src, int, S& x) noexcept { x = src; }
}  // namespace detail

// The controller's checkpoint into the C struct (entries as AOFC_CHECKPOINT names them).
template <class T, class C>
AOFC_COLD inline void save(const Controller<T>& c, C& out) noexcept {
    const Checkpoint<T> k = c.checkpoint();
    const Sizes sz = sizes_of(c.params());
#define AOFC_C_SAVE(name, type, shape, doc) detail::put(k.name, detail::used(sz, shape), out.name);
    AOFC_CHECKPOINT(AOFC_C_SAVE)
#undef AOFC_C_SAVE
    out.nn_spacing = static_cast<std::int32_t>(k.nn_spacing);
    out.act_delay = static_cast<std::int32_t>(k.act_delay);
}

// Restores the C struct; returns 0 or the refusal's Result code (nothing changed then).
template <class T, class C>
AOFC_COLD inline int restore(Controller<T>& c, const C& in) noexcept {
    Checkpoint<T> k;
    const Sizes sz = sizes_of(c.params());
#define AOFC_C_TAKE(name, type, shape, doc) detail::take(in.name, detail::used(sz, shape), k.name);
    AOFC_CHECKPOINT(AOFC_C_TAKE)
#undef AOFC_C_TAKE
    k.nn_spacing = static_cast<int>(in.nn_spacing);
    k.act_delay = static_cast<int>(in.act_delay);
    k.filter_order = c.params().filter_order;  // the C struct's filter arrays are FCAP = n_f long
    return static_cast<int>(c.set_state(k).result);
}

// The last step's telemetry into the C struct (fields as AOFC_TELEMETRY names them, then status).
template <class Tel, class C>
inline void telemetry(const Tel& t, C& out) noexcept {
#define AOFC_C_TELEMETRY(name, doc) out.name = t.name;
    AOFC_TELEMETRY(AOFC_C_TELEMETRY)
#undef AOFC_C_TELEMETRY
    out.status = static_cast<std::uint32_t>(t.status);
}

// ȳ from a C array; a null pointer (with n_ybar > 0) reads as NaN: step rejects it (kBadYbar).
template <class T>
inline typename T::VecNYB ybar_of(const typename T::Scalar* ybar) noexcept {
    using S = typename T::Scalar;
    typename T::VecNYB v;
    for (int i = 0; i < T::n_ybar; ++i) v(i) = ybar != nullptr ? ybar[i] : std::numeric_limits<S>::quiet_NaN();
    return v;
}

}  // namespace c_api
}  // namespace aofc
