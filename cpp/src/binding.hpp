// Internal to the pybind11 modules aofc_rt._core (module.cpp, conversion.cpp, controller.cpp,
// fast_path.cpp) and aofc_rt.studies._r50_loop (cpp/studies/r50/r50_loop.cpp): the declarations
// their translation units share; conversion.hpp holds the conversion templates. Each module links
// its own copy, its symbols hidden.
//
// Memory rules: every Python object whose buffer or items are read is held by a strong reference
// for as long as it is read (conversions run Python code: __float__, __array__, __eq__), except on
// step's fast path, which reads its borrowed arguments only while no Python code can run (see
// fast_ybar); the binding keeps no state outside the instance but constants set once at import
// (the types and the general function of step's fast path); exceptions other than a failed
// conversion (KeyboardInterrupt, MemoryError, ...) propagate unchanged.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <array>
#include <memory>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <aofc/aofc.hpp>

namespace py = pybind11;

namespace aofc_py {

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

// The same dimensions without the Δ_h filter (FCAP = 0): the controller of a paper-law design, as
// a flight program builds it (bench_step times it so), with the same bits and about a fifth fewer
// instructions than with room for the filter.
template <class T>
using PaperTraits = aofc::Traits<T::r, T::n_c, T::n_ybar, T::n1, T::n2, T::hcap, T::dcap, typename T::Scalar, 0>;

// ---- conversion.cpp ----------------------------------------------------------------------------
std::string shape_str(const Shape& s);
std::string shape_str_nd(const py::array& a);  // any number of dimensions: for arrays as given
Shape shape_of(const py::array& a);
bool same(const Shape& a, const Shape& b);
std::string type_name(py::handle x);
bool conversion_error(const py::error_already_set& e);  // TypeError, ValueError, OverflowError
[[noreturn]] void raise_from(py::error_already_set& e, PyObject* type, const std::string& msg);
CArray as_array(py::handle obj, const std::string& name, const Shape& shape);
py::object param(py::handle params, const char* name);  // design.params[name], or ValueError
double whole(double x, const char* name);
void sized_by(const char* name, int value, int fcap, Sizes& z);
double to_real(py::handle x, const char* what);
bool numeric_array(py::handle h);  // an integer or float NumPy array
bool to_bool(py::handle x);
py::object state_value(const py::dict& st, const char* name);
void copy_into(const CArray& a, double& out);
py::array_t<double> to_array(double x, const Shape&);
std::vector<double> samples(py::handle h, const char* name, py::ssize_t n, py::ssize_t cols, bool matrix);
void raise_check(const aofc::ParamCheck& chk);
bool paper_law(py::handle design, py::handle cls);
Dims design_dims(py::handle design);
[[noreturn]] void no_instantiation(const Dims& dims);
// Set once at import (install_step), with strong references kept for the process's life.
extern PyTypeObject* g_float64;  // numpy.float64
extern PyTypeObject* g_ndarray;  // numpy.ndarray

// ---- the controller: controller.cpp; its step and step_many: fast_path.cpp ----------------------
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

// The checkpoint and telemetry dicts of a controller (controller.cpp, instantiated there for each
// of Instantiations, with and without the filter).
template <class T>
struct Checkpoints {
    static void set_state(aofc::Controller<T>& c, py::handle st);
    static py::dict state(const aofc::Controller<T>& c);
    static py::dict telemetry(const aofc::Controller<T>& c);
};

// The controller of design's dimensions (fast_path.cpp), or ValueError.
std::unique_ptr<AnyController> make_controller(const Dims& dims, py::handle params);

class PyController {
public:
    explicit PyController(py::object design) : design_(std::move(design)) {
        py::object cls = py::module_::import("aofc_rt.design").attr("Design");
        if (!py::isinstance(design_, cls))
            throw py::type_error("design must be an aofc_rt.design.Design, got " + type_name(design_));
        impl_ = make_controller(design_dims(design_), design_.attr("params"));
    }
    double step(double y_com, double y, py::handle ybar) { return use().step(y_com, y, ybar); }
    // step on arguments of the common types (fast_real, fast_ybar) when the controller is free;
    // false, nothing touched and no error set, when step must take the general path.
    bool step_fast(PyObject* y_com, PyObject* y, PyObject* ybar, double& u) noexcept;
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

PyController& self_of(py::handle self);
void bind_controller(py::module_& m);              // controller.cpp: the class Controller
void install_step(py::class_<PyController>& cls);  // fast_path.cpp: Controller.step's fast path

}  // namespace aofc_py
