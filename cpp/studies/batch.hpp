// What the batch modules of the studies' compiled closed loops share (aofc_rt.studies._r50_loop,
// cpp/studies/r50/r50_loop.cpp, and aofc_rt.studies._linear_loop, cpp/studies/linear/linear_loop.cpp):
// the choice of the compiled controller for a batch of designs, the copies of the inputs into C++
// storage (with the GIL held) and the output arrays a trace writes into (made before the GIL is
// released). Conversions as aofc_rt._core's (cpp/src/conversion.cpp).
#pragma once

#include <initializer_list>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "conversion.hpp"

namespace aofc_py {

template <class T>
struct Tag {
    using type = T;
};

template <std::size_t I = 0, class F>
py::object dispatch(const Dims& dims, F&& f) {
    if constexpr (I == std::tuple_size_v<Instantiations>) {
        no_instantiation(dims);
    } else {
        using T = std::tuple_element_t<I, Instantiations>;
        if (dims == dims_of<T>()) return f(Tag<T>{});
        return dispatch<I + 1>(dims, std::forward<F>(f));
    }
}

// f(Tag<T>, std::bool_constant<Paper>) for the instantiation T of designs[0]'s dimensions, Paper when
// every design flies the paper's law (filter_order 0): their controllers are then built without the
// filter (PaperTraits), as Controller builds them.
template <class F>
py::object dispatch_designs(const py::list& designs, F&& f) {
    if (designs.empty()) throw py::value_error("designs: must hold at least one design");
    const py::object design_cls = py::module_::import("aofc_rt.design").attr("Design");
    if (!py::isinstance(designs[0], design_cls))
        throw py::type_error("designs must be aofc_rt.design.Design objects, got " + type_name(designs[0]));
    return dispatch(design_dims(designs[0]), [&](auto tag) -> py::object {
        bool paper = true;
        for (py::handle d : designs) paper = paper && paper_law(d, design_cls);
        return paper ? f(tag, std::true_type{}) : f(tag, std::false_type{});
    });
}

// The traits a case's controller is built with.
template <class T, bool Paper>
using CaseTraits = std::conditional_t<Paper, PaperTraits<T>, T>;

// The controller of designs[i], initialised; TypeError or ValueError naming designs[i] otherwise.
template <class T, bool Paper>
std::unique_ptr<aofc::Controller<CaseTraits<T, Paper>>> case_controller(const py::list& designs, py::ssize_t i) {
    const py::object cls = py::module_::import("aofc_rt.design").attr("Design");
    const py::object d = designs[static_cast<std::size_t>(i)];
    if (!py::isinstance(d, cls)) throw py::type_error("designs must be aofc_rt.design.Design objects, got " + type_name(d));
    if (design_dims(d) != dims_of<T>()) throw py::value_error("designs: all must have the dimensions of designs[0]");
    auto ctrl = std::make_unique<aofc::Controller<CaseTraits<T, Paper>>>();
    const aofc::Params<T> p = to_params<T>(d.attr("params"));
    aofc::ParamCheck chk = p.validate();  // with the filter's fields, as Controller checks
    if (chk.result == aofc::Result::kOk) {
        if constexpr (Paper)
            chk = ctrl->init(without_filter(p));
        else
            chk = ctrl->init(p);
    }
    if (chk.result != aofc::Result::kOk)
        throw py::value_error("designs[" + std::to_string(i) + "]: " + chk.field + ": " + chk.condition);
    return ctrl;
}

// "(a, b)", or "(a,)" for one dimension.
inline std::string tuple_str(const std::vector<py::ssize_t>& shape) {
    std::string out = "(";
    for (std::size_t i = 0; i < shape.size(); ++i) out += (i ? ", " : "") + std::to_string(shape[i]);
    return out + (shape.size() == 1 ? ",)" : ")");
}

inline bool has_shape(const CArray& a, const std::vector<py::ssize_t>& shape) {
    bool ok = a.ndim() == static_cast<py::ssize_t>(shape.size());
    for (std::size_t i = 0; ok && i < shape.size(); ++i) ok = a.shape(static_cast<py::ssize_t>(i)) == shape[i];
    return ok;
}

// plant[name] as a float64 array (a copy of the caller's when it is not one).
inline CArray dict_array(py::handle d, const char* name) {
    if (!PyDict_Check(d.ptr())) throw py::type_error("plant must be a dict of arrays");
    PyObject* o = PyDict_GetItemString(d.ptr(), name);  // borrowed: take a reference at once
    if (o == nullptr) throw py::value_error(std::string("plant: missing key ") + name);
    const py::object obj = py::reinterpret_borrow<py::object>(o);
    if (!numeric_array(obj)) throw py::type_error(std::string("plant[") + name + "] must be an integer or float NumPy array");
    return CArray(obj);
}

// plant[name] as a float64 array of shape (N, ...rest), copied.
inline std::vector<double> batch_array(py::handle d, const char* name, py::ssize_t N, std::initializer_list<py::ssize_t> rest) {
    const CArray a = dict_array(d, name);
    std::vector<py::ssize_t> want{N};
    want.insert(want.end(), rest.begin(), rest.end());
    if (!has_shape(a, want)) throw py::value_error(std::string("plant[") + name + "]: wrong shape, expected " + tuple_str(want));
    return std::vector<double>(a.data(), a.data() + a.size());
}

inline std::vector<double> float_array(py::handle h, const char* name, const std::vector<py::ssize_t>& shape) {
    if (!numeric_array(h)) throw py::type_error(std::string(name) + " must be an integer or float NumPy array");
    const CArray a = CArray(py::reinterpret_borrow<py::object>(h));
    if (!has_shape(a, shape))
        throw py::value_error(std::string(name) + ": has shape " + shape_str_nd(a) + ", expected " + tuple_str(shape));
    return std::vector<double>(a.data(), a.data() + a.size());
}

// y_com, (N, n) with n >= 1, copied; n set.
inline std::vector<double> command_samples(py::handle y_com, py::ssize_t N, py::ssize_t& n) {
    if (!numeric_array(y_com)) throw py::type_error("y_com must be an integer or float NumPy array");
    const CArray a = CArray(py::reinterpret_borrow<py::object>(y_com));
    if (a.ndim() != 2 || a.shape(0) != N || a.shape(1) < 1 || a.shape(1) > 100000000)
        throw py::value_error("y_com: has shape " + shape_str_nd(a) + ", expected (len(designs), n) with n >= 1");
    n = a.shape(1);
    return std::vector<double>(a.data(), a.data() + a.size());
}

inline int whole_in(double x, const char* name, int lo, int hi) {
    if (!(x >= lo && x <= hi) || x != static_cast<double>(static_cast<int>(x)))
        throw py::value_error(std::string(name) + ": must be a whole number in [" + std::to_string(lo) + ", " +
                              std::to_string(hi) + "]");
    return static_cast<int>(x);
}

// The output arrays, (N, n[, ...]) float64 each, and the N traces (Tr: a trace of closed_loop.hpp)
// pointing into them, made with the GIL held.
template <class Tr>
class Traces {
public:
    Traces(py::ssize_t N, py::ssize_t n) : N_(N), n_(n), tr_(static_cast<std::size_t>(N)) {}

    void bind(const char* name, std::vector<py::ssize_t> rest, double* Tr::*field) {
        std::vector<py::ssize_t> shape{N_, n_};
        shape.insert(shape.end(), rest.begin(), rest.end());
        py::array_t<double> a(shape);
        out_[name] = a;
        py::ssize_t row = n_;
        for (py::ssize_t s : rest) row *= s;
        double* base = a.mutable_data();
        for (py::ssize_t i = 0; i < N_; ++i) tr_[static_cast<std::size_t>(i)].*field = base + i * row;
    }

    // The controller's columns, with the plant's (bind_plant(*this)) after delta_cmd, W and V.
    template <class T, class F>
    void bind_columns(F&& bind_plant) {
        bind("y", {}, &Tr::y);
        bind("ybar", {T::n_ybar}, &Tr::ybar);
        bind("y_rm_unhedged", {}, &Tr::y_rm_unhedged);
        bind("delta_cmd", {}, &Tr::delta_cmd);
        bind("W", {T::n_w}, &Tr::W);
        bind("V", {T::n_mu, T::n2}, &Tr::V);
        bind_plant(*this);
        bind("status", {}, &Tr::status);
#define AOFC_TRACE_BIND(name, doc) bind(#name, {}, &Tr::name);
        AOFC_TELEMETRY(AOFC_TRACE_BIND)
#undef AOFC_TRACE_BIND
    }

    Tr& operator[](std::size_t i) { return tr_[i]; }
    const py::dict& out() const { return out_; }

private:
    py::ssize_t N_, n_;
    std::vector<Tr> tr_;
    py::dict out_;
};

}  // namespace aofc_py
