// pybind11 module aofc_rt._core: converts between Python and aofc::Controller; nothing else.
//
// Memory rules: every Python object whose buffer or items are read is held by a strong reference
// for as long as it is read (conversions run Python code: __float__, __array__, __eq__), except on
// step's fast path, which reads its borrowed arguments only while no Python code can run (see
// fast_ybar); the binding keeps no state outside the instance but constants set once at import
// (the types and the general function of step's fast path); exceptions other than a failed
// conversion (KeyboardInterrupt, MemoryError, ...) propagate unchanged.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <array>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <aofc/aofc.hpp>
#include <aofc/sim/closed_loop.hpp>

namespace py = pybind11;

namespace {

// Dimension sets compiled into the module: (r, n_c, n_ybar, n1, n2). The R-50 design first.
using Instantiations = std::tuple<
    aofc::Traits<3, 0, 1, 5, 5>, aofc::Traits<3, 0, 1, 4, 5>, aofc::Traits<3, 0, 1, 8, 5>,
    aofc::Traits<1, 0, 0, 2, 3>, aofc::Traits<2, 1, 1, 3, 4>, aofc::Traits<2, 0, 0, 4, 2>,
    aofc::Traits<3, 2, 1, 5, 6>, aofc::Traits<4, 1, 2, 6, 3>, aofc::Traits<4, 0, 3, 5, 4>>;

using Dims = std::array<int, 5>;

template <class T>
constexpr Dims dims_of() { return {T::r, T::n_c, T::n_ybar, T::n1, T::n2}; }

using CArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

struct Shape {
    int ndim;
    py::ssize_t dim[2];
};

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

// A shape string of the core ("r,r", "n_mu,n2", "len_v_hist", ...) as the shape it stands for.
struct Sizes {
    aofc::Sizes z;

    Shape of(const char* spec) const {
        int d[2] = {0, 0};
        const int n = z.dims_of(spec, d);
        if (n < 0) throw std::logic_error(std::string("unknown shape ") + spec);
        return Shape{n, {d[0], d[1]}};
    }
};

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

void copy_into(const CArray& a, double& out) { out = *a.data(); }

double whole(double x, const char* name) {
    if (!(x >= -1e9 && x <= 1e9) || x != static_cast<double>(static_cast<int>(x)))
        throw py::value_error(std::string(name) + ": must be a whole number");
    return x;
}

template <typename Out>
void load_real(py::handle params, const char* name, const Sizes& z, const char* shape, Out& out) {
    copy_into(as_array(param(params, name), name, z.of(shape)), out);
}

// filter_order sizes the filter's fields that follow it: checked as the core checks it, at once.
void sized_by(const char* name, int value, int fcap, Sizes& z) {
    if (std::string(name) != "filter_order") return;
    if (value < 0) throw py::value_error("filter_order: must be >= 0");
    if (value > fcap) throw py::value_error("filter_order: exceeds the compiled capacity FCAP");
    z.z.n_f = value;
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

// ---- numbers ----------------------------------------------------------------------------------
// One rule, as aofc_rt.reference: an instance of numbers.Real; one beyond the double range
// becomes ±inf (IEEE rounding of an overflow), which step rejects as not finite; anything else
// TypeError. float and int take the direct path.
double overflowed(PyObject* o) {
    PyErr_Clear();
    const int positive = PyObject_RichCompareBool(o, py::int_(0).ptr(), Py_GT);
    if (positive < 0) throw py::error_already_set();
    return positive ? std::numeric_limits<double>::infinity() : -std::numeric_limits<double>::infinity();
}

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
// Set once at import, in PYBIND11_MODULE, with strong references kept for the process's life.
PyTypeObject* g_float64 = nullptr;  // numpy.float64
PyTypeObject* g_ndarray = nullptr;  // numpy.ndarray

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

py::array_t<double> to_array(double x, const Shape&) {
    py::array_t<double> a(1);
    *a.mutable_data() = x;
    return a;
}

// ---- the controller ---------------------------------------------------------------------------
struct AnyController {
    virtual ~AnyController() = default;
    virtual double step(double y_com, double y, py::handle ybar) = 0;
    // step when ybar is of a common type (fast_ybar); false, nothing touched, when it is not.
    virtual bool step_fast(double y_com, double y, PyObject* ybar, double& u) noexcept = 0;
    virtual py::tuple step_many(py::handle y_com, py::handle y, py::handle ybar) = 0;
    virtual void reset() = 0;
    virtual void engage(bool on) = 0;
    virtual void set_state(py::handle st) = 0;
    virtual py::dict state() const = 0;
    virtual py::dict telemetry() const = 0;
};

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

// The same dimensions without the Δ_h filter (FCAP = 0): the controller of a paper-law design, as
// a flight program builds it (bench_step times it so), with the same bits and a fifth fewer
// instructions (R-50, step_many per sample: 1,292 against 1,632 with room for the filter).
template <class T>
using PaperTraits = aofc::Traits<T::r, T::n_c, T::n_ybar, T::n1, T::n2, T::hcap, T::dcap, typename T::Scalar, 0>;

// p's fields outside the filter's (AOFC_PARAMS_CORE), for the instantiation without the filter.
template <class T>
aofc::Params<PaperTraits<T>> without_filter(const aofc::Params<T>& p) {
    aofc::Params<PaperTraits<T>> out;
#define AOFC_COPY(name, kind, type, shape, doc) out.name = p.name;
    AOFC_PARAMS_CORE(AOFC_COPY)
#undef AOFC_COPY
    return out;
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

template <class T>
struct Impl final : AnyController {
    aofc::Controller<T> c;

    explicit Impl(const aofc::Params<T>& p) { raise_check(c.init(p)); }

    double step(double y_com, double y, py::handle ybar) override {
        typename T::VecNYB yb;
        read_ybar<T::n_ybar>(ybar, yb);  // throws before any state is touched
        return c.step(y_com, y, yb);
    }

    bool step_fast(double y_com, double y, PyObject* ybar, double& u) noexcept override {
        typename T::VecNYB yb;
        if (!fast_ybar<T::n_ybar>(ybar, yb)) return false;
        u = c.step(y_com, y, yb);
        return true;
    }

    py::tuple step_many(py::handle y_com, py::handle y, py::handle ybar) override {
        const std::vector<double> yc = samples(y_com, "y_com", -1, 0, false);
        const auto n = static_cast<py::ssize_t>(yc.size());
        const std::vector<double> ys = samples(y, "y", n, 0, false);
        const std::vector<double> yb = samples(ybar, "ybar", n, T::n_ybar, true);
        // The outputs are written in place: arrays made here, with the GIL held, that nothing else
        // references until they are returned.
        py::array_t<double> u_out(n);
        py::array_t<std::uint32_t> s_out(n);
        double* u = u_out.mutable_data();
        std::uint32_t* status = s_out.mutable_data();
        {
            py::gil_scoped_release release;
            typename T::VecNYB b;
            for (std::size_t k = 0; k < yc.size(); ++k) {
                for (int i = 0; i < T::n_ybar; ++i) b(i) = yb[k * T::n_ybar + static_cast<std::size_t>(i)];
                u[k] = c.step(yc[k], ys[k], b);
                status[k] = static_cast<std::uint32_t>(c.telemetry().status);
            }
        }
        return py::make_tuple(u_out, s_out);
    }

    void reset() override { c.reset(); }
    void engage(bool on) override { c.engage(on); }

    void set_state(py::handle h) override {
        if (!PyDict_Check(h.ptr())) throw py::type_error("state must be a dict from state()");
        const py::dict st = py::reinterpret_borrow<py::dict>(h);
        const py::list keys = py::reinterpret_steal<py::list>(PyDict_Keys(st.ptr()));  // strong references
        if (!keys) throw py::error_already_set();
        for (py::handle key : keys) {
            bool known = false;
#define AOFC_KNOWN(name, type, shape, doc) known = known || PyUnicode_CompareWithASCIIString(key.ptr(), #name) == 0;
            if (PyUnicode_Check(key.ptr())) {
                AOFC_CHECKPOINT(AOFC_KNOWN)
            }
#undef AOFC_KNOWN
            if (!known) throw py::value_error("state: unknown key " + std::string(py::repr(key)));
        }
#define AOFC_PRESENT(name, type, shape, doc) \
    if (PyDict_GetItemString(st.ptr(), #name) == nullptr) throw py::value_error("state: missing key " #name);
        AOFC_CHECKPOINT(AOFC_PRESENT)
#undef AOFC_PRESENT
        // Built here, per call: nothing outside the instance is shared between controllers. The
        // dict's history lengths are those of this controller's nn_spacing and act_delay.
        const auto cp = std::make_unique<aofc::Checkpoint<T>>();
        cp->nn_spacing = c.params().nn_spacing;
        cp->act_delay = c.params().act_delay;
        cp->filter_order = c.params().filter_order;
        const Sizes z = sizes();
#define AOFC_READ(name, type, shape, doc) copy_into(as_array(state_value(st, #name), #name, z.of(shape)), cp->name);
        AOFC_CHECKPOINT(AOFC_READ)
#undef AOFC_READ
        const aofc::ParamCheck r = c.set_state(*cp);
        if (r.result != aofc::Result::kOk) throw py::value_error(std::string(r.field) + ": " + r.condition);
    }

    py::dict state() const override {
        const auto cp = std::make_unique<aofc::Checkpoint<T>>(c.checkpoint());
        const Sizes z = sizes();
        py::dict d;
#define AOFC_WRITE(name, type, shape, doc) d[#name] = to_array(cp->name, z.of(shape));
        AOFC_CHECKPOINT(AOFC_WRITE)
#undef AOFC_WRITE
        return d;
    }

    py::dict telemetry() const override {
        const auto& t = c.telemetry();
        py::dict d;
#define AOFC_TEL(name, doc) d[#name] = t.name;
        AOFC_TELEMETRY(AOFC_TEL)
#undef AOFC_TEL
        d["status"] = static_cast<std::uint32_t>(t.status);
        return d;
    }

    Sizes sizes() const { return Sizes{aofc::sizes_of(c.params())}; }
};

[[noreturn]] void no_instantiation(const Dims& dims) {
    std::string msg = "no compiled instantiation for (r, n_c, n_ybar, n1, n2) = (";
    for (int i = 0; i < 5; ++i) msg += (i ? ", " : "") + std::to_string(dims[static_cast<std::size_t>(i)]);
    throw py::value_error(msg + "); see aofc_rt.instantiations()");
}

template <std::size_t I = 0>
std::unique_ptr<AnyController> make(const Dims& dims, py::handle params) {
    if constexpr (I == std::tuple_size_v<Instantiations>) {
        no_instantiation(dims);
    } else {
        using T = std::tuple_element_t<I, Instantiations>;
        if (dims != dims_of<T>()) return make<I + 1>(dims, params);
        // Checked with the filter's fields (as every design is), then built without them where the
        // design has no filter (filter_order 0: the paper law).
        const aofc::Params<T> p = to_params<T>(params);
        raise_check(p.validate());
        if (p.filter_order == 0) return std::make_unique<Impl<PaperTraits<T>>>(without_filter(p));
        return std::make_unique<Impl<T>>(p);
    }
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

class PyController {
public:
    explicit PyController(py::object design) : design_(std::move(design)) {
        py::object cls = py::module_::import("aofc_rt.design").attr("Design");
        if (!py::isinstance(design_, cls))
            throw py::type_error("design must be an aofc_rt.design.Design, got " + type_name(design_));
        impl_ = make(design_dims(design_), design_.attr("params"));
    }
    double step(double y_com, double y, py::handle ybar) { return use().step(y_com, y, ybar); }
    // step on arguments of the common types (fast_real, fast_ybar) when the controller is free;
    // false, nothing touched and no error set, when step must take the general path.
    bool step_fast(PyObject* y_com, PyObject* y, PyObject* ybar, double& u) noexcept {
        double yc = 0.0, yv = 0.0;
        if (busy_ || !fast_real(y_com, yc) || !fast_real(y, yv)) return false;
        return impl_->step_fast(yc, yv, ybar, u);
    }
    py::tuple step_many(py::handle y_com, py::handle y, py::handle ybar) {
        AnyController& c = use();
        busy_ = true;  // set and cleared with the GIL held: other threads see it
        struct Clear {
            bool& b;
            ~Clear() { b = false; }
        } clear{busy_};
        return c.step_many(y_com, y, ybar);
    }
    void reset() { use().reset(); }
    void engage(py::handle on) { use().engage(to_bool(on)); }
    void set_state(py::handle st) { use().set_state(st); }
    py::dict state() { return use().state(); }
    py::dict telemetry() { return use().telemetry(); }
    const py::object& design() const { return design_; }

private:
    // One controller, one thread at a time: a call while step_many runs in another thread raises.
    AnyController& use() {
        if (busy_) throw std::runtime_error("Controller: in use by step_many in another thread");
        return *impl_;
    }

    py::object design_;
    std::unique_ptr<AnyController> impl_;
    bool busy_ = false;
};

// The instance behind self, or RuntimeError when __init__ has not run (Controller.__new__ alone:
// pybind11 would pass a reference to storage that holds no constructed PyController).
PyController& self_of(py::handle self) {
    if (!py::isinstance<PyController>(self)) throw py::type_error("expected an aofc_rt.Controller");
    auto* inst = reinterpret_cast<py::detail::instance*>(self.ptr());
    py::detail::value_and_holder vh = inst->get_value_and_holder(py::detail::get_type_info(typeid(PyController)));
    if (!vh.holder_constructed()) throw std::runtime_error("Controller: __init__ has not run; create it as Controller(design)");
    return *vh.template value_ptr<PyController>();
}

// ---- Controller.step --------------------------------------------------------------------------------
// step is a METH_FASTCALL method (a method_descriptor: a vectorcall, no pybind11 dispatcher) in front
// of the general function, pybind11's step (the .def below). A call on an initialised, free
// Controller with y_com, y and ybar of the common types (fast_real, fast_ybar), by position or by
// name, goes straight to the core; any other call (other types, missing, extra or unknown
// arguments, an instance without __init__ or of a subclass, a controller busy in step_many) is
// handed unchanged to the general function, which converts, checks and raises as it always has.
// The fast checks run no Python code, raise nothing and touch no state, so handing over after them
// gives exactly what the general function alone gives. Set once at import:
PyObject* g_general_step = nullptr;                          // pybind11's step (a strong reference)
const py::detail::type_info* g_controller_type = nullptr;    // PyController's pybind11 type
const std::string* g_step_doc = nullptr;                     // pybind11's docstring of step (never freed)

PyObject* general_step(PyObject* self, PyObject* const* args, Py_ssize_t nargs, PyObject* kwnames) {
    const Py_ssize_t total = nargs + (kwnames != nullptr ? PyTuple_GET_SIZE(kwnames) : 0);
    PyObject* small[8];
    PyObject** v = total < 8 ? small : static_cast<PyObject**>(PyMem_Malloc(sizeof(PyObject*) * static_cast<size_t>(total + 1)));
    if (v == nullptr) return PyErr_NoMemory();
    v[0] = self;  // borrowed, as args: the caller holds them for the call
    for (Py_ssize_t i = 0; i < total; ++i) v[i + 1] = args[i];
    PyObject* r = PyObject_Vectorcall(g_general_step, v, static_cast<size_t>(nargs + 1), kwnames);
    if (v != small) PyMem_Free(v);
    return r;
}

// 0, 1, 2 for "y_com", "y", "ybar"; -1 for any other name. Keyword names in calls are interned
// strings as a rule, so the interned names (set at import) usually match by identity.
const char* const g_step_names[3] = {"y_com", "y", "ybar"};
PyObject* g_step_interned[3] = {nullptr, nullptr, nullptr};

int step_param(PyObject* name) {
    for (int i = 0; i < 3; ++i)
        if (name == g_step_interned[i]) return i;
    for (int i = 0; i < 3; ++i)
        if (PyUnicode_CompareWithASCIIString(name, g_step_names[i]) == 0) return i;
    return -1;
}

PyObject* step_method(PyObject* self, PyObject* const* args, Py_ssize_t nargs, PyObject* kwnames) {
    PyObject* a[3] = {nullptr, nullptr, nullptr};
    const Py_ssize_t nkw = kwnames != nullptr ? PyTuple_GET_SIZE(kwnames) : 0;
    if (nargs + nkw != 3) return general_step(self, args, nargs, kwnames);
    for (Py_ssize_t i = 0; i < nargs; ++i) a[i] = args[i];
    for (Py_ssize_t j = 0; j < nkw; ++j) {
        const int i = step_param(PyTuple_GET_ITEM(kwnames, j));  // keyword names are str
        if (i < 0 || a[i] != nullptr) return general_step(self, args, nargs, kwnames);
        a[i] = args[nargs + j];
    }
    // The method descriptor has checked that self is a Controller; only the exact type here (a
    // subclass's instance needs pybind11's search, which may raise).
    if (Py_TYPE(self) != g_controller_type->type) return general_step(self, args, nargs, kwnames);
    // An instance of the exact type has pybind11's simple layout (one C++ type: the value pointer and
    // the holder's flag inline); anything else, or an instance whose __init__ has not run, goes the
    // general way.
    auto* inst = reinterpret_cast<py::detail::instance*>(self);
    if (!inst->simple_layout || !inst->simple_holder_constructed) return general_step(self, args, nargs, kwnames);
    double u = 0.0;
    if (!static_cast<PyController*>(inst->simple_value_holder[0])->step_fast(a[0], a[1], a[2], u))
        return general_step(self, args, nargs, kwnames);
    return PyFloat_FromDouble(u);
}

PyMethodDef g_step_def = {"step", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(step_method)),
                          METH_FASTCALL | METH_KEYWORDS, nullptr};


// ---- the compiled R-50 closed loop (aofc/sim/closed_loop.hpp), for aofc_rt.campaign -------------
// Each case's inputs are copied into C++ storage with the GIL held, its outputs are arrays made
// before the GIL is released (nothing else holds them), and the loop runs without the GIL.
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

// "(a, b)", or "(a,)" for one dimension.
std::string tuple_str(const std::vector<py::ssize_t>& shape) {
    std::string out = "(";
    for (std::size_t i = 0; i < shape.size(); ++i) out += (i ? ", " : "") + std::to_string(shape[i]);
    return out + (shape.size() == 1 ? ",)" : ")");
}

bool has_shape(const CArray& a, const std::vector<py::ssize_t>& shape) {
    bool ok = a.ndim() == static_cast<py::ssize_t>(shape.size());
    for (std::size_t i = 0; ok && i < shape.size(); ++i) ok = a.shape(static_cast<py::ssize_t>(i)) == shape[i];
    return ok;
}

// plant[name] as a float64 array of shape (N, ...rest), copied.
std::vector<double> batch_array(py::handle d, const char* name, py::ssize_t N, std::initializer_list<py::ssize_t> rest) {
    if (!PyDict_Check(d.ptr())) throw py::type_error("plant must be a dict of arrays");
    PyObject* o = PyDict_GetItemString(d.ptr(), name);  // borrowed: take a reference at once
    if (o == nullptr) throw py::value_error(std::string("plant: missing key ") + name);
    const py::object obj = py::reinterpret_borrow<py::object>(o);
    if (!numeric_array(obj)) throw py::type_error(std::string("plant[") + name + "] must be an integer or float NumPy array");
    const CArray a = CArray(obj);
    std::vector<py::ssize_t> want{N};
    want.insert(want.end(), rest.begin(), rest.end());
    if (!has_shape(a, want)) throw py::value_error(std::string("plant[") + name + "]: wrong shape, expected " + tuple_str(want));
    return std::vector<double>(a.data(), a.data() + a.size());
}

std::vector<double> float_array(py::handle h, const char* name, const std::vector<py::ssize_t>& shape) {
    if (!numeric_array(h)) throw py::type_error(std::string(name) + " must be an integer or float NumPy array");
    const CArray a = CArray(py::reinterpret_borrow<py::object>(h));
    if (!has_shape(a, shape))
        throw py::value_error(std::string(name) + ": has shape " + shape_str_nd(a) + ", expected " + tuple_str(shape));
    return std::vector<double>(a.data(), a.data() + a.size());
}

int whole_in(double x, const char* name, int lo, int hi) {
    if (!(x >= lo && x <= hi) || x != static_cast<double>(static_cast<int>(x)))
        throw py::value_error(std::string(name) + ": must be a whole number in [" + std::to_string(lo) + ", " +
                              std::to_string(hi) + "]");
    return static_cast<int>(x);
}

// Paper: every design has filter_order 0 (paper_law), and the controllers are built without the
// filter (PaperTraits), as Controller builds them.
template <class T, bool Paper>
py::dict fly_r50_batch(const py::list& designs, py::handle plant, py::handle y_com, py::handle inversion,
                       py::handle noise, py::handle bias) {
    if constexpr (T::n_ybar != 1) {
        throw py::value_error("fly_r50: the R-50 plant measures (theta, q): the design's n_ybar must be 1");
    } else {
        const auto N = static_cast<py::ssize_t>(designs.size());
        if (!numeric_array(y_com)) throw py::type_error("y_com must be an integer or float NumPy array");
        const CArray yc_a = CArray(py::reinterpret_borrow<py::object>(y_com));
        if (yc_a.ndim() != 2 || yc_a.shape(0) != N || yc_a.shape(1) < 1 || yc_a.shape(1) > 100000000)
            throw py::value_error("y_com: has shape " + shape_str_nd(yc_a) + ", expected (len(designs), n) with n >= 1");
        const py::ssize_t n = yc_a.shape(1);
        const std::vector<double> yc(yc_a.data(), yc_a.data() + yc_a.size());
        const std::vector<double> inv = float_array(inversion, "inversion", {N, 4});
        const std::vector<double> A = batch_array(plant, "A", N, {5, 5}), B = batch_array(plant, "B", N, {5});
        const std::vector<double> Phi = batch_array(plant, "Phi", N, {5, 5}), G0 = batch_array(plant, "G0", N, {5});
        const std::vector<double> G1 = batch_array(plant, "G1", N, {5}), x0 = batch_array(plant, "x0", N, {5});
        const std::vector<double> h = batch_array(plant, "h", N, {}), tau = batch_array(plant, "tau", N, {});
        const std::vector<double> pos = batch_array(plant, "pos_limit", N, {}), rate = batch_array(plant, "rate_limit", N, {});
        const std::vector<double> sub = batch_array(plant, "substeps", N, {}), nd = batch_array(plant, "n_delay", N, {});
        const bool noisy = !noise.is_none();
        if (noisy != !bias.is_none()) throw py::value_error("noise and bias: give both or neither");
        const std::vector<double> nz = noisy ? float_array(noise, "noise", {N, n, 2}) : std::vector<double>();
        const std::vector<double> bs = noisy ? float_array(bias, "bias", {N, 2}) : std::vector<double>();

        using TC = std::conditional_t<Paper, PaperTraits<T>, T>;
        using C = aofc::Controller<TC>;
        using P = aofc::sim::R50Plant<double>;
        std::vector<std::unique_ptr<C>> ctrl;
        std::vector<std::unique_ptr<P>> plants;
        std::vector<aofc::sim::InversionModel<double>> im(static_cast<std::size_t>(N));
        const py::object cls = py::module_::import("aofc_rt.design").attr("Design");
        for (py::ssize_t i = 0; i < N; ++i) {
            const auto u = static_cast<std::size_t>(i);
            const py::object d = designs[u];
            if (!py::isinstance(d, cls)) throw py::type_error("designs must be aofc_rt.design.Design objects, got " + type_name(d));
            if (design_dims(d) != dims_of<T>()) throw py::value_error("designs: all must have the dimensions of designs[0]");
            ctrl.push_back(std::make_unique<C>());
            const aofc::Params<T> p = to_params<T>(d.attr("params"));
            aofc::ParamCheck chk = p.validate();  // with the filter's fields, as Controller checks
            if (chk.result == aofc::Result::kOk) {
                if constexpr (Paper)
                    chk = ctrl.back()->init(without_filter(p));
                else
                    chk = ctrl.back()->init(p);
            }
            if (chk.result != aofc::Result::kOk)
                throw py::value_error("designs[" + std::to_string(i) + "]: " + chk.field + ": " + chk.condition);
            aofc::sim::R50Config<double> c;
            for (int r = 0; r < 5; ++r) {
                for (int j = 0; j < 5; ++j) {
                    c.A[r][j] = A[(u * 5 + static_cast<std::size_t>(r)) * 5 + static_cast<std::size_t>(j)];
                    c.Phi[r][j] = Phi[(u * 5 + static_cast<std::size_t>(r)) * 5 + static_cast<std::size_t>(j)];
                }
                const std::size_t v = u * 5 + static_cast<std::size_t>(r);
                c.B[r] = B[v];
                c.G0[r] = G0[v];
                c.G1[r] = G1[v];
                c.x0[r] = x0[v];
            }
            c.h = h[u];
            c.tau = tau[u];
            c.pos_limit = pos[u];
            c.rate_limit = rate[u];
            c.substeps = whole_in(sub[u], "plant[substeps]", 1, aofc::sim::kMaxSubsteps);
            c.n_delay = whole_in(nd[u], "plant[n_delay]", 0, aofc::sim::kMaxDelay);
            plants.push_back(std::make_unique<P>());
            const char* why = plants.back()->init(c);
            if (why != nullptr) throw py::value_error("plant[" + std::to_string(i) + "]: " + why);
            im[u] = {inv[u * 4], inv[u * 4 + 1], inv[u * 4 + 2], inv[u * 4 + 3]};
            if (!(im[u].p != 0.0 && im[u].tau_hat != 0.0))
                throw py::value_error("inversion[" + std::to_string(i) + "]: p and tau_hat must be nonzero");
        }
        // Outputs, (N, n[, ...]) float64, made with the GIL held.
        py::dict out;
        std::vector<aofc::sim::Trace<TC>> tr(static_cast<std::size_t>(N));
        auto column = [&](const char* name, std::vector<py::ssize_t> rest) {
            std::vector<py::ssize_t> shape{N, n};
            shape.insert(shape.end(), rest.begin(), rest.end());
            py::array_t<double> a(shape);
            out[name] = a;
            return a;
        };
        auto bind = [&](const char* name, std::vector<py::ssize_t> rest, double* aofc::sim::Trace<TC>::*field) {
            py::array_t<double> a = column(name, rest);
            py::ssize_t row = n;
            for (py::ssize_t s : rest) row *= s;
            double* base = a.mutable_data();
            for (py::ssize_t i = 0; i < N; ++i) tr[static_cast<std::size_t>(i)].*field = base + i * row;
        };
        using Tr = aofc::sim::Trace<TC>;
        bind("y", {}, &Tr::y);
        bind("ybar", {T::n_ybar}, &Tr::ybar);
        bind("y_rm_unhedged", {}, &Tr::y_rm_unhedged);
        bind("delta_cmd", {}, &Tr::delta_cmd);
        bind("W", {T::n_w}, &Tr::W);
        bind("V", {T::n_mu, T::n2}, &Tr::V);
        bind("delta", {}, &Tr::delta);
        bind("Delta", {}, &Tr::Delta);
        bind("status", {}, &Tr::status);
#define AOFC_TRACE_BIND(name, doc) bind(#name, {}, &Tr::name);
        AOFC_TELEMETRY(AOFC_TRACE_BIND)
#undef AOFC_TRACE_BIND
        {
            py::gil_scoped_release release;
            for (std::size_t i = 0; i < static_cast<std::size_t>(N); ++i) {
                aofc::sim::Sensors<double> s;
                if (noisy) {
                    s.noise = nz.data() + i * static_cast<std::size_t>(n) * 2;
                    s.bias[0] = bs[i * 2];
                    s.bias[1] = bs[i * 2 + 1];
                }
                aofc::sim::fly_r50<TC>(*ctrl[i], *plants[i], im[i], yc.data() + i * static_cast<std::size_t>(n),
                                      static_cast<int>(n), s, tr[i]);
            }
        }
        return out;
    }
}

}  // namespace

PYBIND11_MODULE(_core, m) {
    m.doc() = "aofc_rt C++ core: the adaptive output-feedback controller step";

    py::enum_<aofc::Status> status(m, "Status", py::arithmetic());
    status.value("OK", aofc::kOk);
#define AOFC_STATUS_VALUE(name, py_name, bit, doc) status.value(#py_name, aofc::name, doc);
    AOFC_STATUS(AOFC_STATUS_VALUE)
#undef AOFC_STATUS_VALUE
    status.value("REJECTED", aofc::kRejected);

    // The core's lists and constants, for aofc_rt.spec: nothing is written a second time in Python.
    m.def("spec", [] {
        py::dict d;
        py::list params, state, telemetry, flags;
#define AOFC_SPEC_PARAM(name, kind, type, shape, doc) params.append(py::make_tuple(#name, #kind, shape, doc));
        AOFC_PARAMS(AOFC_SPEC_PARAM)
#undef AOFC_SPEC_PARAM
#define AOFC_SPEC_STATE(name, type, shape, doc) state.append(py::make_tuple(#name, shape, doc));
        AOFC_CHECKPOINT(AOFC_SPEC_STATE)
#undef AOFC_SPEC_STATE
#define AOFC_SPEC_TEL(name, doc) telemetry.append(py::make_tuple(#name, doc));
        AOFC_TELEMETRY(AOFC_SPEC_TEL)
#undef AOFC_SPEC_TEL
#define AOFC_SPEC_STATUS(name, py_name, bit, doc) flags.append(py::make_tuple(#py_name, static_cast<std::uint32_t>(bit), doc));
        AOFC_STATUS(AOFC_SPEC_STATUS)
#undef AOFC_SPEC_STATUS
        d["params"] = params;
        d["state"] = state;
        d["telemetry"] = telemetry;
        d["status"] = flags;
        d["REJECTED"] = static_cast<std::uint32_t>(aofc::kRejected);
        d["TINY"] = aofc::linalg::tiny<double>();
        d["SIGMOID_CLIP"] = aofc::nn::sigmoid_clip<double>();
        d["PROJECT_MARGIN"] = aofc::linalg::project_margin<double>();
        d["STATE_LIMIT"] = aofc::state_limit<double>();
        d["RECOVER_AFTER"] = aofc::kRecoverAfter;
        d["HCAP"] = aofc::kDefaultHcap;
        d["DCAP"] = aofc::kDefaultDcap;
        d["FCAP"] = aofc::kDefaultFcap;
        return d;
    }, "The core's parameter, state, telemetry and status lists and its constants.");
    m.def("dims", [](int r, int n_c, int n_ybar, int n1, int n2, int nn_spacing, int act_delay, int filter_order) {
        const aofc::Dims g = aofc::dims(r, n_c, n_ybar, n1, n2);
        py::dict d;
#define AOFC_DIM(n) d[#n] = g.n;
        AOFC_DIM(r) AOFC_DIM(n_c) AOFC_DIM(n_ybar) AOFC_DIM(n1) AOFC_DIM(n2) AOFC_DIM(n_m) AOFC_DIM(n_e)
        AOFC_DIM(n_z) AOFC_DIM(n_v) AOFC_DIM(n_mu) AOFC_DIM(n_w) AOFC_DIM(n_zeta)
#undef AOFC_DIM
        d["len_v_hist"] = aofc::len_v_hist(g, nn_spacing);
        d["len_y_hist"] = aofc::len_y_hist(g, nn_spacing);
        d["act_delay"] = act_delay;
        d["n_f"] = filter_order;
        d["n_zeta_f"] = filter_order > 0 ? g.n_zeta : 0;
        return d;
    }, py::arg("r"), py::arg("n_c"), py::arg("n_ybar"), py::arg("n1"), py::arg("n2"), py::arg("nn_spacing") = 1,
       py::arg("act_delay") = 0, py::arg("filter_order") = 0,
       "Every dimension that follows from (r, n_c, n_ybar, n1, n2), the history lengths and the filter order.");

    py::class_<PyController> cls(m, "Controller", "The C++ controller; Controller(design) with an aofc_rt.design.Design.");
    cls.def(py::init<py::object>(), py::arg("design"))
        .def("step", [](py::handle self, py::handle y_com, py::handle y, py::handle ybar) {
                 PyController& c = self_of(self);
                 const double yc = to_real(y_com, "y_com");
                 return c.step(yc, to_real(y, "y"), ybar);
             },
             py::arg("y_com"), py::arg("y"), py::arg("ybar"),
             "One sample: command, output, extra measurements -> actuator command [rad].")
        .def("step_many", [](py::handle self, py::handle y_com, py::handle y, py::handle ybar) {
                 return self_of(self).step_many(y_com, y, ybar);
             }, py::arg("y_com"), py::arg("y"), py::arg("ybar"),
             "step over arrays of samples (ybar of shape (n, n_ybar)) with the GIL released -> (u, status).")
        .def("reset", [](py::handle self) { self_of(self).reset(); }, "Back to the initial state.")
        .def("engage", [](py::handle self, py::handle on) { self_of(self).engage(on); }, py::arg("on"),
             "Engage (True) or disengage the NN at run time; its share of v ramps, no jump.")
        .def("state", [](py::handle self) { return self_of(self).state(); }, "Every internal state, as a dict of float64 arrays.")
        .def("set_state", [](py::handle self, py::handle st) { self_of(self).set_state(st); }, py::arg("state"),
             "Restore a checkpoint from state(); malformed ones raise ValueError and change nothing.")
        .def("telemetry", [](py::handle self) { return self_of(self).telemetry(); }, "This step's signals and status.")
        .def_property_readonly("design", [](py::handle self) { return self_of(self).design(); })
        .def(py::pickle([](py::handle self) { PyController& c = self_of(self); return py::make_tuple(c.design(), c.state()); },
                        [](const py::tuple& t) {
                            if (t.size() != 2) throw py::value_error("Controller pickle: expected (design, state)");
                            PyController c(t[0]);
                            c.set_state(t[1]);
                            return c;
                        }));
    // step: the METH_FASTCALL method step_method in front of the general function just defined.
    {
        PyObject* entry = PyDict_GetItemString(reinterpret_cast<PyTypeObject*>(cls.ptr())->tp_dict, "step");  // borrowed
        if (entry == nullptr) throw std::logic_error("Controller.step: not defined");
        PyObject* fn = PyInstanceMethod_Check(entry) ? PyInstanceMethod_GET_FUNCTION(entry) : entry;
        g_step_doc = new std::string(py::str(py::handle(fn).attr("__doc__")));  // the method's, for good
        g_general_step = py::reinterpret_borrow<py::object>(fn).release().ptr();  // kept for the process's life
        g_controller_type = py::detail::get_type_info(typeid(PyController));
        const py::module_ np = py::module_::import("numpy");
        g_float64 = reinterpret_cast<PyTypeObject*>(py::object(np.attr("float64")).release().ptr());
        g_ndarray = reinterpret_cast<PyTypeObject*>(py::object(np.attr("ndarray")).release().ptr());
        for (int i = 0; i < 3; ++i) {
            g_step_interned[i] = PyUnicode_InternFromString(g_step_names[i]);  // a strong reference, kept
            if (g_step_interned[i] == nullptr) throw py::error_already_set();
        }
        g_step_def.ml_doc = g_step_doc->c_str();  // "step(self: ...) -> float\n\n...": no "--" line, so all of it is __doc__
        const py::object method = py::reinterpret_steal<py::object>(
            PyDescr_NewMethod(reinterpret_cast<PyTypeObject*>(cls.ptr()), &g_step_def));
        if (!method) throw py::error_already_set();
        cls.attr("step") = method;
    }
    // pybind11 ignores a second __init__ (and any function named __init__ is its constructor, so
    // this one has another name): a controller's design does not change under it.
    py::object init = cls.attr("__init__");
    cls.attr("__init__") = py::cpp_function(
        [init](py::handle self, py::object design) {
            if (py::isinstance<PyController>(self)) {
                auto* inst = reinterpret_cast<py::detail::instance*>(self.ptr());
                if (inst->get_value_and_holder(py::detail::get_type_info(typeid(PyController))).holder_constructed())
                    throw std::runtime_error("Controller: already initialised; create a new Controller for another design");
            }
            init(self, design);
        },
        py::name("init_once"), py::is_method(cls), py::arg("design"));

    m.def("fly_r50", [](const py::list& designs, py::handle plant, py::handle y_com, py::handle inversion,
                        py::handle noise, py::handle bias) -> py::object {
        if (designs.empty()) throw py::value_error("designs: must hold at least one design");
        const py::object design_cls = py::module_::import("aofc_rt.design").attr("Design");
        if (!py::isinstance(designs[0], design_cls))
            throw py::type_error("designs must be aofc_rt.design.Design objects, got " + type_name(designs[0]));
        return dispatch(design_dims(designs[0]), [&](auto tag) -> py::object {
            using T = typename decltype(tag)::type;
            bool paper = true;
            for (py::handle d : designs) paper = paper && paper_law(d, design_cls);
            return paper ? fly_r50_batch<T, true>(designs, plant, y_com, inversion, noise, bias)
                         : fly_r50_batch<T, false>(designs, plant, y_com, inversion, noise, bias);
        });
    }, py::arg("designs"), py::arg("plant"), py::arg("y_com"), py::arg("inversion"), py::arg("noise") = py::none(),
       py::arg("bias") = py::none(),
       "A batch of R-50 closed loops (aofc/sim/closed_loop.hpp) with the GIL released -> dict of (N, n, ...) arrays.");
    m.def("instantiations", [] {
        py::list l;
        std::apply([&l](auto... t) { (l.append(py::make_tuple(decltype(t)::r, decltype(t)::n_c, decltype(t)::n_ybar,
                                                              decltype(t)::n1, decltype(t)::n2)), ...); },
                   Instantiations{});
        return l;
    }, "Dimension sets (r, n_c, n_ybar, n1, n2) compiled into this module.");
}
