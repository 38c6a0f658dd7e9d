// Internal (binding.hpp): the templates that convert between Python and the core's types.
#pragma once

#include "binding.hpp"

namespace aofc_py {

// A 2-d shape fills a matrix row-major, a 1-d shape the first entries of a vector (a history's
// capacity may exceed its length; the rest stays zero), a 0-d or (1,) shape a scalar.
// A 2-d shape may have fewer rows and columns than its capacity too (a filter of order below FCAP).
template <typename M>
void copy_into(const CArray& a, M& out) {
    const double* d = a.data();
    if (a.ndim() == 2) {
        const auto rows = static_cast<Eigen::Index>(a.shape(0)), cols = static_cast<Eigen::Index>(a.shape(1));
        out.setZero();
        for (Eigen::Index i = 0; i < rows && i < out.rows(); ++i)
            for (Eigen::Index j = 0; j < cols && j < out.cols(); ++j) out(i, j) = d[i * cols + j];
        return;
    }
    if constexpr (M::ColsAtCompileTime == 1) {
        out.setZero();
        for (py::ssize_t i = 0; i < a.size(); ++i) out(static_cast<Eigen::Index>(i)) = d[i];
    }
}

template <typename Out>
void load_real(py::handle params, const char* name, const Sizes& z, const char* shape, Out& out) {
    copy_into(as_array(param(params, name), name, z.of(shape)), out);
}

template <class T>
aofc::Params<T> to_params(py::handle params) {
    aofc::Params<T> p;
    Sizes z{{T::dims, 0, 0, 0, 0}};
    double x = 0.0;
#define AOFC_LOAD_real(name, shape) load_real(params, #name, z, shape, p.name);
#define AOFC_LOAD_bound(name, shape) load_real(params, #name, z, shape, p.name);
#define AOFC_LOAD_count(name, shape) \
    load_real(params, #name, z, shape, x); \
    p.name = aofc::count_cast<decltype(p.name)>(static_cast<int>(whole(x, #name))); \
    sized_by(#name, static_cast<int>(whole(x, #name)), T::fcap, z);
#define AOFC_LOAD_flag(name, shape) \
    load_real(params, #name, z, shape, x); \
    if (x != 0.0 && x != 1.0) throw py::value_error(#name ": must be 0 or 1"); \
    p.name = x == 1.0;
#define AOFC_LOAD(name, kind, type, shape, doc) AOFC_LOAD_##kind(name, shape)
    AOFC_PARAMS(AOFC_LOAD)
#undef AOFC_LOAD
#undef AOFC_LOAD_real
#undef AOFC_LOAD_bound
#undef AOFC_LOAD_count
#undef AOFC_LOAD_flag
    return p;
}

// ȳ from a list or tuple of real numbers or an integer or float NumPy array (as the reference).
template <int N, class Out>
void read_ybar(py::handle h, Out& out) {  // Out: T::VecNYB
    if (PyList_Check(h.ptr()) || PyTuple_Check(h.ptr())) {
        // Exact floats: reading them runs no Python code, so the sequence cannot change meanwhile.
        const py::ssize_t len = PySequence_Fast_GET_SIZE(h.ptr());
        PyObject** direct = PySequence_Fast_ITEMS(h.ptr());
        bool floats = len == N;
        for (py::ssize_t i = 0; floats && i < len; ++i) floats = PyFloat_CheckExact(direct[i]);
        if (floats) {
            for (int i = 0; i < N; ++i) out(i) = PyFloat_AS_DOUBLE(direct[i]);
            return;
        }
        // Otherwise a tuple of strong references: an item's __float__ may change or empty the list.
        const py::tuple items = py::reinterpret_steal<py::tuple>(PySequence_Tuple(h.ptr()));
        if (!items) throw py::error_already_set();
        const py::ssize_t n = PyTuple_GET_SIZE(items.ptr());
        if (n != N) throw py::value_error("ybar must have length " + std::to_string(N) + ", got " + std::to_string(n));
        for (int i = 0; i < N; ++i) out(i) = to_real(PyTuple_GET_ITEM(items.ptr(), i), "ybar items");
        return;
    }
    if (!numeric_array(h))
        throw py::type_error("ybar must be a list, tuple or integer or float array of " + std::to_string(N) + " real numbers");
    const CArray a = CArray(py::reinterpret_borrow<py::object>(h));
    if (a.ndim() != 1 || a.shape(0) != N)
        throw py::value_error("ybar must have length " + std::to_string(N) + ", got shape " + shape_str_nd(a));
    for (int i = 0; i < N; ++i) out(i) = a.data()[i];
}

// ---- the fast path of step (Controller.step's arguments of the common types) ----------------------
// x of a common type as a double, reading it runs no Python code and raises nothing: an exact float,
// a numpy.float64 (a float subclass whose float() is its value), an exact int within the double
// range. false: anything else (the caller takes the general path, to_real, which gives the same
// value for these types or raises its error).
inline bool fast_real(PyObject* o, double& out) {
    if (PyFloat_CheckExact(o) || Py_TYPE(o) == g_float64) {
        out = PyFloat_AS_DOUBLE(o);
        return true;
    }
    if (PyLong_CheckExact(o)) {
        const double v = PyLong_AsDouble(o);  // an OverflowError beyond the double range: to_real's
        if (v == -1.0 && PyErr_Occurred()) {
            PyErr_Clear();
            return false;
        }
        out = v;
        return true;
    }
    return false;
}

// ȳ of a common type, as read_ybar reads it: an exact list or tuple of N items that fast_real
// reads, or an exact, aligned, native-order, C-contiguous 1-d float64 ndarray of N numbers. No
// Python code runs between the checks and the reads, so the borrowed sequence and its items, or
// the array's buffer, cannot change or go away meanwhile (the caller holds ybar for the call).
// false: anything else (read_ybar then reads it or raises its error).
template <int N, class Out>
bool fast_ybar(PyObject* h, Out& out) {  // Out: T::VecNYB
    if (PyList_CheckExact(h) || PyTuple_CheckExact(h)) {
        if (PySequence_Fast_GET_SIZE(h) != N) return false;
        PyObject** items = PySequence_Fast_ITEMS(h);
        for (int i = 0; i < N; ++i)
            if (!fast_real(items[i], out(i))) return false;
        return true;
    }
    if (Py_TYPE(h) != g_ndarray) return false;
    const auto* a = py::detail::array_proxy(h);
    constexpr int want = py::detail::npy_api::NPY_ARRAY_C_CONTIGUOUS_ | py::detail::npy_api::NPY_ARRAY_ALIGNED_;
    if (a->nd != 1 || a->dimensions[0] != N || (a->flags & want) != want) return false;
    const auto* d = py::detail::array_descriptor_proxy(a->descr);
    if (d->type_num != py::detail::npy_api::NPY_DOUBLE_ || d->byteorder != '=') return false;  // '=': native
    const auto* data = reinterpret_cast<const double*>(a->data);
    for (int i = 0; i < N; ++i) out(i) = data[i];
    return true;
}

template <typename M>
py::array_t<double> to_array(const M& m, const Shape& shape) {
    py::array_t<double> a = shape.ndim == 2 ? py::array_t<double>({shape.dim[0], shape.dim[1]}) : py::array_t<double>(shape.dim[0]);
    double* d = a.mutable_data();
    if (shape.ndim == 2) {  // the rows and columns in use (a filter's n_f rows of its capacity)
        for (py::ssize_t i = 0; i < shape.dim[0]; ++i)
            for (py::ssize_t j = 0; j < shape.dim[1]; ++j)
                d[i * shape.dim[1] + j] = m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
    } else if constexpr (M::ColsAtCompileTime == 1) {
        for (py::ssize_t i = 0; i < shape.dim[0]; ++i) d[i] = m(static_cast<Eigen::Index>(i));
    }
    return a;
}

// p's fields outside the filter's (AOFC_PARAMS_CORE), for the instantiation without the filter.
template <class T>
aofc::Params<PaperTraits<T>> without_filter(const aofc::Params<T>& p) {
    aofc::Params<PaperTraits<T>> out;
#define AOFC_COPY(name, kind, type, shape, doc) out.name = p.name;
    AOFC_PARAMS_CORE(AOFC_COPY)
#undef AOFC_COPY
    return out;
}

}  // namespace aofc_py
