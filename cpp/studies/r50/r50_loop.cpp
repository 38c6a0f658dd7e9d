// pybind11 module aofc_rt.studies._r50_loop: batches of the compiled R-50 closed loop
// (closed_loop.hpp), for aofc_rt.studies.r50. Each case's inputs are copied into C++ storage with
// the GIL held, its outputs are arrays made before the GIL is released (nothing else holds them),
// and the loop runs without the GIL (the shared parts: ../batch.hpp).
#include "../batch.hpp"
#include "closed_loop.hpp"

namespace aofc_py {
namespace {

// Paper: every design has filter_order 0 (paper_law), and the controllers are built without the
// filter (PaperTraits), as Controller builds them.
template <class T, bool Paper>
py::dict fly_r50_batch(const py::list& designs, py::handle plant, py::handle y_com, py::handle inversion,
                       py::handle noise, py::handle bias) {
    if constexpr (T::n_ybar != 1) {
        throw py::value_error("fly_r50: the R-50 plant measures (theta, q): the design's n_ybar must be 1");
    } else {
        const auto N = static_cast<py::ssize_t>(designs.size());
        py::ssize_t n = 0;
        const std::vector<double> yc = command_samples(y_com, N, n);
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

        using TC = CaseTraits<T, Paper>;
        using P = aofc::sim::R50Plant<double>;
        std::vector<std::unique_ptr<aofc::Controller<TC>>> ctrl;
        std::vector<std::unique_ptr<P>> plants;
        std::vector<aofc::sim::InversionModel<double>> im(static_cast<std::size_t>(N));
        for (py::ssize_t i = 0; i < N; ++i) {
            const auto u = static_cast<std::size_t>(i);
            ctrl.push_back(case_controller<T, Paper>(designs, i));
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
        using Tr = aofc::sim::Trace<TC>;
        Traces<Tr> tr(N, n);
        tr.template bind_columns<T>([](Traces<Tr>& t) {
            t.bind("delta", {}, &Tr::delta);
            t.bind("Delta", {}, &Tr::Delta);
        });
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
        return tr.out();
    }
}


void bind_module(py::module_& m) {
    m.doc() = "aofc_rt's compiled R-50 closed loop, for aofc_rt.studies.r50";
    m.def("fly_r50", [](const py::list& designs, py::handle plant, py::handle y_com, py::handle inversion,
                        py::handle noise, py::handle bias) -> py::object {
        return dispatch_designs(designs, [&](auto tag, auto paper) -> py::object {
            return fly_r50_batch<typename decltype(tag)::type, decltype(paper)::value>(designs, plant, y_com,
                                                                                        inversion, noise, bias);
        });
    }, py::arg("designs"), py::arg("plant"), py::arg("y_com"), py::arg("inversion"), py::arg("noise") = py::none(),
       py::arg("bias") = py::none(),
       "A batch of R-50 closed loops (cpp/studies/r50/closed_loop.hpp) with the GIL released -> dict of (N, n, ...) arrays.");
}

}  // namespace
}  // namespace aofc_py

PYBIND11_MODULE(_r50_loop, m) { aofc_py::bind_module(m); }
