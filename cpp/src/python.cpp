// pybind11 module aofc_rt._core: converts between Python and aofc::Controller; nothing else.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <memory>
#include <string>
#include <tuple>

#include <aofc/aofc.hpp>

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
    for (int i = 0; i < s.ndim; ++i) out += (i ? ", " : "") + std::to_string(s.dim[i]);
    return out + (s.ndim == 1 ? ",)" : ")");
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

CArray field(const py::handle& params, const char* name, const Shape& shape) {
    py::object obj;
    try {
        obj = params[py::str(name)];
    } catch (py::error_already_set&) {
        throw py::value_error(std::string(name) + ": missing from design.params");
    }
    CArray a = CArray::ensure(obj);
    if (!a) throw py::type_error(std::string(name) + ": must be a float64 array");
    const Shape got = shape_of(a);
    if (!same(got, shape)) throw py::value_error(std::string(name) + ": has shape " + shape_str(got) + ", expected " + shape_str(shape));
    return a;
}

// A vector comes as 1-d, a matrix as 2-d (a 1 x 1 matrix too), a scalar as 0-d.
template <typename M>
void load(const py::handle& params, const char* name, M& out, bool vector) {
    const Shape shape = vector ? Shape{1, {M::RowsAtCompileTime, 0}}
                               : Shape{2, {M::RowsAtCompileTime, M::ColsAtCompileTime}};
    CArray a = field(params, name, shape);
    const double* d = a.data();
    for (Eigen::Index i = 0; i < out.rows(); ++i)
        for (Eigen::Index j = 0; j < out.cols(); ++j) out(i, j) = d[i * out.cols() + j];
}

void load(const py::handle& params, const char* name, double& out) { out = *field(params, name, Shape{0, {0, 0}}).data(); }

int load_int(const py::handle& params, const char* name) {
    const double x = *field(params, name, Shape{0, {0, 0}}).data();
    if (!(x >= -1e9 && x <= 1e9) || x != static_cast<double>(static_cast<int>(x)))
        throw py::value_error(std::string(name) + ": must be a whole number");
    return static_cast<int>(x);
}

template <class T>
aofc::Params<T> to_params(const py::handle& params) {
    aofc::Params<T> p;
#define AOFC_M(x) load(params, #x, p.x, false);
#define AOFC_V(x) load(params, #x, p.x, true);
#define AOFC_S(x) load(params, #x, p.x);
    AOFC_PARAM_FIELDS(AOFC_M, AOFC_V, AOFC_S)
#undef AOFC_M
#undef AOFC_V
#undef AOFC_S
    p.act_delay = load_int(params, "act_delay");
    p.d = load_int(params, "d");
    p.adaptive = load_int(params, "adaptive") != 0;
    p.hedge = load_int(params, "hedge") != 0;
    return p;
}

template <typename M>
py::array_t<double> to_array(const M& m, bool vector) {
    py::array_t<double> a = vector ? py::array_t<double>(m.size()) : py::array_t<double>({m.rows(), m.cols()});
    double* d = a.mutable_data();
    for (Eigen::Index i = 0; i < m.rows(); ++i)
        for (Eigen::Index j = 0; j < m.cols(); ++j) d[i * m.cols() + j] = m(i, j);
    return a;
}

template <class Get>
py::array_t<double> history(int n, Get get) {
    py::array_t<double> a(n);
    double* d = a.mutable_data();
    for (int j = 0; j < n; ++j) d[j] = get(j);
    return a;
}

py::array_t<double> scalar_array(double x) { return history(1, [x](int) { return x; }); }

// Reads ȳ from a list or tuple of real numbers or a numeric NumPy array (as the reference).
template <int N>
void read_ybar(const py::handle& h, Eigen::Matrix<double, N, 1>& out) {
    if (PyList_Check(h.ptr()) || PyTuple_Check(h.ptr())) {
        const py::ssize_t n = PySequence_Fast_GET_SIZE(h.ptr());
        if (n != N) throw py::value_error("ybar must have length " + std::to_string(N) + ", got " + std::to_string(n));
        PyObject** items = PySequence_Fast_ITEMS(h.ptr());
        for (int i = 0; i < N; ++i) {
            const double x = PyFloat_AsDouble(items[i]);
            if (x == -1.0 && PyErr_Occurred()) {
                PyErr_Clear();
                throw py::type_error("ybar must hold real numbers");
            }
            out(i) = x;
        }
        return;
    }
    const char kind = py::isinstance<py::array>(h) ? py::reinterpret_borrow<py::array>(h).dtype().kind() : '?';
    if (kind != 'b' && kind != 'i' && kind != 'u' && kind != 'f')
        throw py::type_error("ybar must be a list, tuple or numeric array of " + std::to_string(N) + " real numbers");
    CArray a = CArray::ensure(h);
    if (a.ndim() != 1 || a.shape(0) != N)
        throw py::value_error("ybar must have length " + std::to_string(N) + ", got shape " + shape_str(shape_of(a)));
    for (int i = 0; i < N; ++i) out(i) = a.data()[i];
}

// Reads state()[name] as a float64 array of exactly n elements (shape given), or says why not.
CArray state_field(const py::dict& st, const char* name, const Shape& shape) {
    if (!st.contains(name)) throw py::value_error(std::string("state: missing key ") + name);
    CArray a = CArray::ensure(st[name]);
    if (!a) throw py::value_error(std::string(name) + ": must be a float array");
    if (!same(shape_of(a), shape))
        throw py::value_error(std::string(name) + ": has shape " + shape_str(shape_of(a)) + ", expected " + shape_str(shape));
    return a;
}

template <typename M>
void read_state(const py::dict& st, const char* name, M& out, bool vector) {
    const Shape shape = vector ? Shape{1, {out.size(), 0}} : Shape{2, {out.rows(), out.cols()}};
    const double* d = state_field(st, name, shape).data();
    for (Eigen::Index i = 0; i < out.rows(); ++i)
        for (Eigen::Index j = 0; j < out.cols(); ++j) out(i, j) = d[i * out.cols() + j];
}

// A canonical history (newest first) into a ring whose newest entry is at index 0.
template <typename Ring>
void read_ring(const py::dict& st, const char* name, int n, Ring& ring) {
    const double* d = state_field(st, name, Shape{1, {n, 0}}).data();
    ring.setZero();
    const int cap = static_cast<int>(ring.size());
    for (int j = 0; j < n; ++j) ring((cap - j) % cap) = d[j];
}

double read_scalar_state(const py::dict& st, const char* name) { return *state_field(st, name, Shape{1, {1, 0}}).data(); }

const char* const kStateKeys[] = {"x_rm", "eta", "E_hat", "W", "V", "v_hist", "y_hist", "u_hist",
                                  "u_hat", "u_last", "nn_gain", "nn_on"};

struct AnyController {
    virtual ~AnyController() = default;
    virtual double step(double y_com, double y, const py::handle& ybar) = 0;
    virtual void reset() = 0;
    virtual void engage(bool on) = 0;
    virtual void set_state(const py::dict& st) = 0;
    virtual py::dict state() const = 0;
    virtual py::dict telemetry() const = 0;
};

template <class T>
struct Impl final : AnyController {
    aofc::Controller<T> c;
    int len_v, len_y;

    explicit Impl(const py::handle& params) {
        const aofc::ParamCheck chk = c.init(to_params<T>(params));
        if (chk.result != aofc::Result::kOk) throw py::value_error(std::string(chk.field) + ": " + chk.condition);
        len_v = c.params().len_v_hist();
        len_y = c.params().len_y_hist();
    }

    double step(double y_com, double y, const py::handle& ybar) override {
        typename T::VecNYB yb;
        read_ybar<T::n_ybar>(ybar, yb);  // throws before any state is touched
        return c.step(y_com, y, yb);
    }

    void reset() override { c.reset(); }
    void engage(bool on) override { c.engage(on); }

    void set_state(const py::dict& st) override {
        for (auto item : st) {
            const std::string key = py::str(item.first);
            bool known = false;
            for (const char* k : kStateKeys) known = known || key == k;
            if (!known) throw py::value_error("state: unknown key " + key);
        }
        static aofc::State<T> s;  // static: keeps a large object off the Python thread's stack
        read_state(st, "x_rm", s.x_rm, true);
        read_state(st, "eta", s.eta, true);
        read_state(st, "E_hat", s.E_hat, true);
        read_state(st, "W", s.W, true);
        read_state(st, "V", s.V, false);
        read_ring(st, "v_hist", len_v, s.v_ring);
        read_ring(st, "y_hist", len_y, s.y_ring);
        read_ring(st, "u_hist", c.params().act_delay, s.u_ring);
        s.head_h = 0;
        s.head_d = 0;
        s.u_hat = read_scalar_state(st, "u_hat");
        s.u_last = read_scalar_state(st, "u_last");
        s.nn_gain = read_scalar_state(st, "nn_gain");
        const double on = read_scalar_state(st, "nn_on");
        if (on != 0.0 && on != 1.0) throw py::value_error("nn_on: must be 0 or 1");
        s.nn_on = on == 1.0;
        const aofc::ParamCheck r = c.set_state(s);
        if (r.result != aofc::Result::kOk) throw py::value_error(std::string(r.field) + ": " + r.condition);
    }

    py::dict state() const override {
        const auto& s = c.state();
        py::dict d;
        d["x_rm"] = to_array(s.x_rm, true);
        d["eta"] = to_array(s.eta, true);
        d["E_hat"] = to_array(s.E_hat, true);
        d["W"] = to_array(s.W, true);
        d["V"] = to_array(s.V, false);
        d["v_hist"] = history(len_v, [&s](int j) { return s.v_hist(j); });
        d["y_hist"] = history(len_y, [&s](int j) { return s.y_hist(j); });
        d["u_hist"] = history(c.params().act_delay, [&s](int j) { return s.u_hist(j); });
        d["u_hat"] = scalar_array(s.u_hat);
        d["u_last"] = scalar_array(s.u_last);
        d["nn_gain"] = scalar_array(s.nn_gain);
        d["nn_on"] = scalar_array(s.nn_on ? 1.0 : 0.0);
        return d;
    }

    py::dict telemetry() const override {
        const auto& t = c.telemetry();
        py::dict d;
        d["e"] = t.e;
        d["v_rm"] = t.v_rm;
        d["v_dc"] = t.v_dc;
        d["v_ad"] = t.v_ad;
        d["v"] = t.v;
        d["v_h"] = t.v_h;
        d["u_cmd"] = t.u_cmd;
        d["u_hat"] = t.u_hat;
        d["y_rm"] = t.y_rm;
        d["nn_gain"] = t.nn_gain;
        d["status"] = t.status;
        return d;
    }
};

template <std::size_t I = 0>
std::unique_ptr<AnyController> make(const Dims& dims, const py::handle& params) {
    if constexpr (I == std::tuple_size_v<Instantiations>) {
        std::string msg = "no compiled instantiation for (r, n_c, n_ybar, n1, n2) = (";
        for (int i = 0; i < 5; ++i) msg += (i ? ", " : "") + std::to_string(dims[static_cast<std::size_t>(i)]);
        throw py::value_error(msg + "); see aofc_rt.instantiations()");
    } else {
        using T = std::tuple_element_t<I, Instantiations>;
        if (dims == dims_of<T>()) return std::make_unique<Impl<T>>(params);
        return make<I + 1>(dims, params);
    }
}

class PyController {
public:
    explicit PyController(py::object design) : design_(std::move(design)) {
        py::object cls = py::module_::import("aofc_rt.design").attr("Design");
        if (!py::isinstance(design_, cls))
            throw py::type_error("design must be an aofc_rt.design.Design");
        const auto d = design_.attr("dims").cast<std::tuple<int, int, int, int, int>>();
        impl_ = make(Dims{std::get<0>(d), std::get<1>(d), std::get<2>(d), std::get<3>(d), std::get<4>(d)},
                     design_.attr("params"));
    }
    double step(double y_com, double y, const py::handle& ybar) { return impl_->step(y_com, y, ybar); }
    void reset() { impl_->reset(); }
    void engage(bool on) { impl_->engage(on); }
    void set_state(const py::dict& st) { impl_->set_state(st); }
    py::dict state() const { return impl_->state(); }
    py::dict telemetry() const { return impl_->telemetry(); }
    const py::object& design() const { return design_; }

private:
    py::object design_;
    std::unique_ptr<AnyController> impl_;
};

}  // namespace

PYBIND11_MODULE(_core, m) {
    m.doc() = "aofc_rt C++ core: the adaptive output-feedback controller step";

    py::enum_<aofc::Status>(m, "Status", py::arithmetic())
        .value("OK", aofc::kOk)
        .value("BAD_Y_COM", aofc::kBadYCom)
        .value("BAD_Y", aofc::kBadY)
        .value("BAD_YBAR", aofc::kBadYbar)
        .value("NONFINITE_INTERNAL", aofc::kNonFiniteInternal)
        .value("NOT_INITIALISED", aofc::kNotInitialised)
        .value("RANGE_Y_COM", aofc::kRangeYCom)
        .value("RANGE_Y", aofc::kRangeY)
        .value("RANGE_YBAR", aofc::kRangeYbar)
        .value("REJECTED", aofc::kRejected)
        .value("W_PROJECTED", aofc::kWProjected)
        .value("V_PROJECTED", aofc::kVProjected);

    py::class_<PyController>(m, "Controller", "The C++ controller; Controller(design) with an aofc_rt.design.Design.")
        .def(py::init<py::object>(), py::arg("design"))
        .def("step", &PyController::step, py::arg("y_com"), py::arg("y"), py::arg("ybar"),
             "One sample: command, output, extra measurements -> actuator command [rad].")
        .def("reset", &PyController::reset, "Back to the initial state.")
        .def("engage", &PyController::engage, py::arg("on"),
             "Engage (True) or disengage the NN at run time; its share of v ramps, no jump.")
        .def("state", &PyController::state, "Every internal state, as a dict of float64 arrays.")
        .def("set_state", &PyController::set_state, py::arg("state"),
             "Restore a checkpoint from state(); malformed ones raise ValueError and change nothing.")
        .def("telemetry", &PyController::telemetry, "This step's signals and status.")
        .def_property_readonly("design", &PyController::design);

    m.def("instantiations", [] {
        py::list l;
        std::apply([&l](auto... t) { (l.append(py::make_tuple(decltype(t)::r, decltype(t)::n_c, decltype(t)::n_ybar,
                                                              decltype(t)::n1, decltype(t)::n2)), ...); },
                   Instantiations{});
        return l;
    }, "Dimension sets (r, n_c, n_ybar, n1, n2) compiled into this module.");
}
