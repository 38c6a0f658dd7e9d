// pybind11 module aofc_rt._core: converts between Python and aofc::Controller; nothing else.
// binding.hpp says how its translation units divide the work, and the memory rules they keep.
#include <cstdint>

#include "binding.hpp"

namespace aofc_py {
namespace {

void bind_module(py::module_& m) {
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
    bind_controller(m);
    m.def("instantiations", [] {
        py::list l;
        std::apply([&l](auto... t) { (l.append(py::make_tuple(decltype(t)::r, decltype(t)::n_c, decltype(t)::n_ybar,
                                                              decltype(t)::n1, decltype(t)::n2)), ...); },
                   Instantiations{});
        return l;
    }, "Dimension sets (r, n_c, n_ybar, n1, n2) compiled into this module.");
}

}  // namespace
}  // namespace aofc_py

PYBIND11_MODULE(_core, m) { aofc_py::bind_module(m); }
