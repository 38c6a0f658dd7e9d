// Conversion between Python and the core's types: numbers, arrays, design.params, state dicts.
#include <limits>

#include "conversion.hpp"

namespace aofc_py {

PyTypeObject* g_float64 = nullptr;
PyTypeObject* g_ndarray = nullptr;

std::string shape_str(const Shape& s) {
    std::string out = "(";
    for (int i = 0; i < s.ndim && i < 2; ++i) out += (i ? ", " : "") + std::to_string(s.dim[i]);
    return out + (s.ndim == 1 ? ",)" : s.ndim > 2 ? ", ...)" : ")");
}

// Any number of dimensions (a Shape holds two): for arrays as given.
std::string shape_str_nd(const py::array& a) {
    std::string out = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) out += (i ? ", " : "") + std::to_string(a.shape(i));
    return out + (a.ndim() == 1 ? ",)" : ")");
}

Shape shape_of(const py::array& a) {
    Shape s{static_cast<int>(a.ndim()), {0, 0}};
    for (int i = 0; i < s.ndim && i < 2; ++i) s.dim[i] = a.shape(i);
    return s;
}

bool same(const Shape& a, const Shape& b) {
    if (a.ndim != b.ndim) return false;
    for (int i = 0; i < a.ndim; ++i)
        if (a.dim[i] != b.dim[i]) return false;
    return true;
}

std::string type_name(py::handle x) { return py::str(py::type::handle_of(x).attr("__name__")); }

// A failed conversion is one of these; anything else is not ours to rename.
bool conversion_error(const py::error_already_set& e) {
    return e.matches(PyExc_TypeError) || e.matches(PyExc_ValueError) || e.matches(PyExc_OverflowError);
}

[[noreturn]] void raise_from(py::error_already_set& e, PyObject* type, const std::string& msg) {
    py::raise_from(e, type, msg.c_str());
    throw py::error_already_set();
}

// obj as a C-contiguous float64 array of the given shape, or ValueError "name: ...". The array
// returned owns (or references) its buffer: keep it alive while reading its data.
CArray as_array(py::handle obj, const std::string& name, const Shape& shape) {
    CArray a;
    try {
        a = CArray(py::reinterpret_borrow<py::object>(obj));
    } catch (py::error_already_set& e) {
        if (!conversion_error(e)) throw;
        raise_from(e, PyExc_ValueError, name + ": must be real numbers");
    }
    const Shape got = shape_of(a);
    if (!same(got, shape)) throw py::value_error(name + ": has shape " + shape_str_nd(a) + ", expected " + shape_str(shape));
    return a;
}

// ---- design.params -> aofc::Params ----------------------------------------------------------
py::object param(py::handle params, const char* name) {
    PyObject* o = PyObject_GetItem(params.ptr(), py::str(name).ptr());
    if (o == nullptr) {
        if (!PyErr_ExceptionMatches(PyExc_KeyError)) throw py::error_already_set();
        PyErr_Clear();
        throw py::value_error(std::string(name) + ": missing from design.params");
    }
    return py::reinterpret_steal<py::object>(o);
}

void copy_into(const CArray& a, double& out) { out = *a.data(); }

double whole(double x, const char* name) {
    if (!(x >= -1e9 && x <= 1e9) || x != static_cast<double>(static_cast<int>(x)))
        throw py::value_error(std::string(name) + ": must be a whole number");
    return x;
}

// filter_order sizes the filter's fields that follow it: checked as the core checks it, at once.
void sized_by(const char* name, int value, int fcap, Sizes& z) {
    if (std::string(name) != "filter_order") return;
    if (value < 0) throw py::value_error("filter_order: must be >= 0");
    if (value > fcap) throw py::value_error("filter_order: exceeds the compiled capacity FCAP");
    z.z.n_f = value;
}

// ---- numbers ----------------------------------------------------------------------------------
// One rule, as aofc_rt.reference: an instance of numbers.Real; one beyond the double range
// becomes ±inf (IEEE rounding of an overflow), which step rejects as not finite; anything else
// TypeError. float and int take the direct path.
namespace {
double overflowed(PyObject* o) {
    PyErr_Clear();
    const int positive = PyObject_RichCompareBool(o, py::int_(0).ptr(), Py_GT);
    if (positive < 0) throw py::error_already_set();
    return positive ? std::numeric_limits<double>::infinity() : -std::numeric_limits<double>::infinity();
}
}  // namespace

double to_real(py::handle x, const char* what) {
    PyObject* o = x.ptr();
    if (PyFloat_CheckExact(o)) return PyFloat_AS_DOUBLE(o);
    if (PyLong_CheckExact(o)) {
        const double v = PyLong_AsDouble(o);
        if (v == -1.0 && PyErr_Occurred()) {
            if (!PyErr_ExceptionMatches(PyExc_OverflowError)) throw py::error_already_set();
            return overflowed(o);
        }
        return v;
    }
    const int real = PyObject_IsInstance(o, py::module_::import("numbers").attr("Real").ptr());
    if (real < 0) throw py::error_already_set();
    if (!real) throw py::type_error(std::string(what) + " must be a real number, got " + type_name(x));
    PyObject* f = PyNumber_Float(o);
    if (f == nullptr) {
        if (!PyErr_ExceptionMatches(PyExc_OverflowError)) throw py::error_already_set();
        return overflowed(o);
    }
    const double v = PyFloat_AS_DOUBLE(f);
    Py_DECREF(f);
    return v;
}

bool numeric_array(py::handle h) {
    if (!py::isinstance<py::array>(h)) return false;
    const char kind = py::reinterpret_borrow<py::array>(h).dtype().kind();
    return kind == 'i' || kind == 'u' || kind == 'f';
}

bool to_bool(py::handle x) {
    if (x.ptr() == Py_True) return true;
    if (x.ptr() == Py_False) return false;
    if (!py::isinstance(x, py::module_::import("numpy").attr("bool_")))
        throw py::type_error("on must be a bool or numpy.bool_, got " + type_name(x));
    const int v = PyObject_IsTrue(x.ptr());
    if (v < 0) throw py::error_already_set();
    return v != 0;
}

// ---- state() dict <-> aofc::Checkpoint ---------------------------------------------------------
py::object state_value(const py::dict& st, const char* name) {
    PyObject* v = PyDict_GetItemString(st.ptr(), name);  // borrowed: take a reference at once
    if (v == nullptr) throw py::value_error(std::string("state: missing key ") + name);
    return py::reinterpret_borrow<py::object>(v);
}

py::array_t<double> to_array(double x, const Shape&) {
    py::array_t<double> a(1);
    *a.mutable_data() = x;
    return a;
}

// A 1-d (or, for ȳ, n x cols) integer or float array, copied: another thread may write the
// caller's array while the GIL is released.
std::vector<double> samples(py::handle h, const char* name, py::ssize_t n, py::ssize_t cols, bool matrix) {
    if (!numeric_array(h)) throw py::type_error(std::string(name) + " must be an integer or float NumPy array");
    const CArray a = CArray(py::reinterpret_borrow<py::object>(h));
    const Shape want = matrix ? Shape{2, {n, cols}} : Shape{1, {n, 0}};
    if (n < 0 ? a.ndim() != 1 : !same(shape_of(a), want))
        throw py::value_error(std::string(name) + ": has shape " + shape_str_nd(a) +
                              (n < 0 ? ", expected 1-d" : ", expected " + shape_str(want)));
    return std::vector<double>(a.data(), a.data() + a.size());
}

void raise_check(const aofc::ParamCheck& chk) {
    if (chk.result != aofc::Result::kOk) throw py::value_error(std::string(chk.field) + ": " + chk.condition);
}

// Whether a Design's params give filter_order 0 (the paper law). false where that cannot be read
// or design is not a Design (cls): the full conversion then says what is wrong.
bool paper_law(py::handle design, py::handle cls) {
    if (!py::isinstance(design, cls)) return false;
    const py::object params = design.attr("params");
    PyObject* o = PyObject_GetItem(params.ptr(), py::str("filter_order").ptr());
    if (o == nullptr) {
        if (!PyErr_ExceptionMatches(PyExc_KeyError) && !PyErr_ExceptionMatches(PyExc_TypeError)) throw py::error_already_set();
        PyErr_Clear();
        return false;
    }
    const CArray a = CArray::ensure(py::reinterpret_steal<py::object>(o));  // empty, error cleared, when it is not numbers
    return a && a.size() == 1 && *a.data() == 0.0;
}

[[noreturn]] void no_instantiation(const Dims& dims) {
    std::string msg = "no compiled instantiation for (r, n_c, n_ybar, n1, n2) = (";
    for (int i = 0; i < 5; ++i) msg += (i ? ", " : "") + std::to_string(dims[static_cast<std::size_t>(i)]);
    throw py::value_error(msg + "); see aofc_rt.instantiations()");
}

Dims design_dims(py::handle design) {
    const py::tuple d = py::reinterpret_borrow<py::object>(design).attr("dims");
    if (d.size() != 5) throw py::value_error("design.dims must be (r, n_c, n_ybar, n1, n2)");
    Dims out{};
    for (std::size_t i = 0; i < 5; ++i) {
        if (!PyLong_CheckExact(d[i].ptr())) throw py::type_error("design.dims must be integers, got " + std::string(py::repr(d)));
        const long v = PyLong_AsLong(d[i].ptr());
        if (v == -1 && PyErr_Occurred()) throw py::error_already_set();
        out[i] = v < 0 || v > 1000 ? -1 : static_cast<int>(v);
    }
    return out;
}

}  // namespace aofc_py
