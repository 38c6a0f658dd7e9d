// pybind11 module aofc_rt.studies._linear_loop: batches of the compiled closed loop on the generic
// linear plant (closed_loop.hpp, linear_plant.hpp), for aofc_rt.studies.linear_loop. Each case's
// inputs are copied into C++ storage with the GIL held, its outputs are arrays made before the GIL
// is released (nothing else holds them), and the loop runs without the GIL (the shared parts:
// ../batch.hpp).
#include <cmath>

#include "../batch.hpp"
#include "closed_loop.hpp"

namespace aofc_py {
namespace {

using Capacity = aofc::sim::LinearCapacity;

// plant[name]'s shape, (N, a, b) with a, b >= 1; ValueError naming the field otherwise.
std::array<py::ssize_t, 2> matrix_dims(py::handle plant, const char* name, py::ssize_t N) {
    const CArray a = dict_array(plant, name);
    if (a.ndim() != 3 || a.shape(0) != N || a.shape(1) < 1 || a.shape(2) < 1)
        throw py::value_error(std::string("plant[") + name + "]: has shape " + shape_str_nd(a) +
                              ", expected (len(designs), rows, columns)");
    return {a.shape(1), a.shape(2)};
}

template <class T, bool Paper>
py::dict fly_linear_batch(const py::list& designs, py::handle plant, py::handle y_com, py::handle draws) {
    const auto N = static_cast<py::ssize_t>(designs.size());
    py::ssize_t n = 0;
    const std::vector<double> yc = command_samples(y_com, N, n);
    const py::ssize_t n_x = matrix_dims(plant, "Phi", N)[0];
    if (n_x > Capacity::kStates)
        throw py::value_error("plant[Phi]: " + std::to_string(n_x) + " states, the compiled plant holds at most " +
                              std::to_string(Capacity::kStates));
    const py::ssize_t n_out = matrix_dims(plant, "C", N)[0];
    if (n_out != 1 + T::n_ybar)
        throw py::value_error("plant[C]: " + std::to_string(n_out) + " outputs, the designs measure y and n_ybar = " +
                              std::to_string(T::n_ybar) + " derivatives");
    const std::vector<double> Phi = batch_array(plant, "Phi", N, {n_x, n_x}), C = batch_array(plant, "C", N, {n_out, n_x});
    const std::vector<double> G0 = batch_array(plant, "G0", N, {n_x}), G1 = batch_array(plant, "G1", N, {n_x});
    const std::vector<double> x0 = batch_array(plant, "x0", N, {n_x});
    const std::vector<double> bias = batch_array(plant, "bias", N, {n_out}), noise = batch_array(plant, "noise", N, {n_out});
    const std::vector<double> m0 = batch_array(plant, "m0", N, {n_out}), truth0 = batch_array(plant, "truth0", N, {});
    const std::vector<double> alpha = batch_array(plant, "alpha", N, {}), rate_h = batch_array(plant, "rate_h", N, {});
    const std::vector<double> lo = batch_array(plant, "pos_min", N, {}), hi = batch_array(plant, "pos_max", N, {});
    const std::vector<double> sub = batch_array(plant, "substeps", N, {}), nd = batch_array(plant, "n_delay", N, {});
    const std::vector<double> e = draws.is_none() ? std::vector<double>() : float_array(draws, "draws", {N, n - 1, n_out});
    for (double v : e)
        if (!std::isfinite(v)) throw py::value_error("draws: must be finite");

    using TC = CaseTraits<T, Paper>;
    using P = aofc::sim::LinearPlant<double>;
    std::vector<std::unique_ptr<aofc::Controller<TC>>> ctrl;
    std::vector<std::unique_ptr<P>> plants;
    const auto X = static_cast<std::size_t>(n_x), O = static_cast<std::size_t>(n_out);
    for (py::ssize_t i = 0; i < N; ++i) {
        const auto u = static_cast<std::size_t>(i);
        ctrl.push_back(case_controller<T, Paper>(designs, i));
        auto c = std::make_unique<aofc::sim::LinearConfig<double>>();  // 9 kB: not on the stack
        c->n_x = static_cast<int>(n_x);
        c->n_out = static_cast<int>(n_out);
        for (std::size_t r = 0; r < X; ++r) {
            for (std::size_t j = 0; j < X; ++j) c->Phi[r][j] = Phi[(u * X + r) * X + j];
            c->G0[r] = G0[u * X + r];
            c->G1[r] = G1[u * X + r];
            c->x0[r] = x0[u * X + r];
        }
        for (std::size_t r = 0; r < O; ++r) {
            for (std::size_t j = 0; j < X; ++j) c->C[r][j] = C[(u * O + r) * X + j];
            c->bias[r] = bias[u * O + r];
            c->noise[r] = noise[u * O + r];
            c->m0[r] = m0[u * O + r];
        }
        c->truth0 = truth0[u];
        c->alpha = alpha[u];
        c->rate_h = rate_h[u];
        c->pos_min = lo[u];
        c->pos_max = hi[u];
        c->substeps = whole_in(sub[u], "plant[substeps]", 1, Capacity::kSubsteps);
        c->n_delay = whole_in(nd[u], "plant[n_delay]", 0, Capacity::kDelay);
        plants.push_back(std::make_unique<P>());
        const char* why = plants.back()->init(*c);
        if (why != nullptr) throw py::value_error("plant[" + std::to_string(i) + "]: " + why);
        if (plants.back()->noisy() && e.empty() && n > 1)
            throw py::value_error("draws: required, plant[" + std::to_string(i) + "] has noise");
    }
    // Outputs, (N, n[, ...]) float64, made with the GIL held.
    using Tr = aofc::sim::LinearTrace<TC>;
    Traces<Tr> tr(N, n);
    tr.template bind_columns<T>([](Traces<Tr>& t) {
        t.bind("delta", {}, &Tr::delta);
        t.bind("y_true", {}, &Tr::y_true);
    });
    {
        py::gil_scoped_release release;
        const std::size_t rows = static_cast<std::size_t>(n - 1) * O;
        for (std::size_t i = 0; i < static_cast<std::size_t>(N); ++i)
            aofc::sim::fly_linear<TC>(*ctrl[i], *plants[i], yc.data() + i * static_cast<std::size_t>(n),
                                      static_cast<int>(n), e.empty() ? nullptr : e.data() + i * rows, tr[i]);
    }
    return tr.out();
}

void bind_module(py::module_& m) {
    m.doc() = "aofc_rt's compiled closed loop on the generic linear plant, for aofc_rt.studies.linear_loop";
    m.def("fly_linear", [](const py::list& designs, py::handle plant, py::handle y_com, py::handle draws) -> py::object {
        return dispatch_designs(designs, [&](auto tag, auto paper) -> py::object {
            return fly_linear_batch<typename decltype(tag)::type, decltype(paper)::value>(designs, plant, y_com, draws);
        });
    }, py::arg("designs"), py::arg("plant"), py::arg("y_com"), py::arg("draws") = py::none(),
       "A batch of closed loops on sim.LinearPlant twins (cpp/studies/linear/closed_loop.hpp) with the GIL "
       "released -> dict of (N, n, ...) arrays.");
}

}  // namespace
}  // namespace aofc_py

PYBIND11_MODULE(_linear_loop, m) { aofc_py::bind_module(m); }
