// The class aofc_rt._core.Controller: construction, reset, engage, state, set_state, telemetry,
// pickling; step's fast path is fast_path.cpp's.
#include <cstdint>

#include "conversion.hpp"

namespace aofc_py {

template <class T>
void Checkpoints<T>::set_state(aofc::Controller<T>& c, py::handle h) {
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
    const Sizes z{aofc::sizes_of(c.params())};
#define AOFC_READ(name, type, shape, doc) copy_into(as_array(state_value(st, #name), #name, z.of(shape)), cp->name);
    AOFC_CHECKPOINT(AOFC_READ)
#undef AOFC_READ
    const aofc::ParamCheck r = c.set_state(*cp);
    if (r.result != aofc::Result::kOk) throw py::value_error(std::string(r.field) + ": " + r.condition);
}

template <class T>
py::dict Checkpoints<T>::state(const aofc::Controller<T>& c) {
    const auto cp = std::make_unique<aofc::Checkpoint<T>>(c.checkpoint());
    const Sizes z{aofc::sizes_of(c.params())};
    py::dict d;
#define AOFC_WRITE(name, type, shape, doc) d[#name] = to_array(cp->name, z.of(shape));
    AOFC_CHECKPOINT(AOFC_WRITE)
#undef AOFC_WRITE
    return d;
}

template <class T>
py::dict Checkpoints<T>::telemetry(const aofc::Controller<T>& c) {
    const auto& t = c.telemetry();
    py::dict d;
#define AOFC_TEL(name, doc) d[#name] = t.name;
    AOFC_TELEMETRY(AOFC_TEL)
#undef AOFC_TEL
    d["status"] = static_cast<std::uint32_t>(t.status);
    return d;
}

#define AOFC_INSTANTIATE(i)                                               \
    template struct Checkpoints<std::tuple_element_t<i, Instantiations>>; \
    template struct Checkpoints<PaperTraits<std::tuple_element_t<i, Instantiations>>>;
AOFC_INSTANTIATE(0)
AOFC_INSTANTIATE(1)
AOFC_INSTANTIATE(2)
AOFC_INSTANTIATE(3)
AOFC_INSTANTIATE(4)
AOFC_INSTANTIATE(5)
AOFC_INSTANTIATE(6)
AOFC_INSTANTIATE(7)
AOFC_INSTANTIATE(8)
#undef AOFC_INSTANTIATE
static_assert(std::tuple_size_v<Instantiations> == 9, "Checkpoints: one AOFC_INSTANTIATE per instantiation");

// The instance behind self, or RuntimeError when __init__ has not run (Controller.__new__ alone:
// pybind11 would pass a reference to storage that holds no constructed PyController).
PyController& self_of(py::handle self) {
    if (!py::isinstance<PyController>(self)) throw py::type_error("expected an aofc_rt.Controller");
    auto* inst = reinterpret_cast<py::detail::instance*>(self.ptr());
    py::detail::value_and_holder vh = inst->get_value_and_holder(py::detail::get_type_info(typeid(PyController)));
    if (!vh.holder_constructed()) throw std::runtime_error("Controller: __init__ has not run; create it as Controller(design)");
    return *vh.template value_ptr<PyController>();
}

void bind_controller(py::module_& m) {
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
    // step: the METH_FASTCALL method in front of the general function just defined.
    install_step(cls);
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
}

}  // namespace aofc_py
