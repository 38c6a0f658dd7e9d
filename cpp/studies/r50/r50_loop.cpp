// pybind11 module aofc_rt.studies._r50_loop: batches of the compiled R-50 closed loop
// (closed_loop.hpp), for aofc_rt.studies.r50. Each case's inputs are copied into C++ storage with
// the GIL held, its outputs are arrays made before the GIL is released (nothing else holds them),
// and the loop runs without the GIL. Conversions as aofc_rt._core's (cpp/src/conversion.cpp).
#include <initializer_list>
#include <type_traits>

#include "closed_loop.hpp"
#include "conversion.hpp"

namespace aofc_py {
namespace {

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


void bind_module(py::module_& m) {
    m.doc() = "aofc_rt's compiled R-50 closed loop, for aofc_rt.studies.r50";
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
       "A batch of R-50 closed loops (cpp/studies/r50/closed_loop.hpp) with the GIL released -> dict of (N, n, ...) arrays.");
}

}  // namespace
}  // namespace aofc_py

PYBIND11_MODULE(_r50_loop, m) { aofc_py::bind_module(m); }
