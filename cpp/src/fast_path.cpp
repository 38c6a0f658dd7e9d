// Controller.step and step_many: the core's step on the caller's samples. step's common call goes
// straight from a METH_FASTCALL method to the core (step_method); any other to pybind11's.
#include <cstdint>

#include "conversion.hpp"

namespace aofc_py {

namespace {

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

    void set_state(py::handle st) override { Checkpoints<T>::set_state(c, st); }
    py::dict state() const override { return Checkpoints<T>::state(c); }
    py::dict telemetry() const override { return Checkpoints<T>::telemetry(c); }
};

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

}  // namespace

std::unique_ptr<AnyController> make_controller(const Dims& dims, py::handle params) { return make(dims, params); }

bool PyController::step_fast(PyObject* y_com, PyObject* y, PyObject* ybar, double& u) noexcept {
    double yc = 0.0, yv = 0.0;
    if (busy_ || !fast_real(y_com, yc) || !fast_real(y, yv)) return false;
    return impl_->step_fast(yc, yv, ybar, u);
}

namespace {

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


}  // namespace

void install_step(py::class_<PyController>& cls) {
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
}

}  // namespace aofc_py
