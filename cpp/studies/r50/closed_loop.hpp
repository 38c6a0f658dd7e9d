// One closed-loop run of the controller on the R-50 plant, recorded as aofc_rt.sim.run records it
// (the same columns, the same order of operations: bit for bit, tested), for aofc_rt.campaign's
// batch call. A harness for simulation, not part of the law: no heap, noexcept, a loop over a
// validated number of samples into the caller's buffers.
#pragma once

#include <aofc/controller.hpp>
#include "r50_plant.hpp"

namespace aofc::sim {

// The caller's buffers, n rows each (row-major): what sim.run returns for the R-50 plant.
template <class T>
struct Trace {
    using S = typename T::Scalar;
    S* y = nullptr;              // the measurements the controller saw (theta + bias + noise)
    S* ybar = nullptr;           // (n, n_ybar): q + bias + noise
    S* y_rm_unhedged = nullptr;  // the reference model without the hedge
    S* delta_cmd = nullptr;
    S* W = nullptr;              // (n, n_w) before the sample's step
    S* V = nullptr;              // (n, n_mu, n2) before the sample's step
    S* delta = nullptr;          // actuator position before the plant's step
    S* Delta = nullptr;          // true inversion error (eq. 78)
    S* status = nullptr;         // the status bits as numbers
#define AOFC_TRACE_FIELD(name, doc) S* name = nullptr;
    AOFC_TELEMETRY(AOFC_TRACE_FIELD)
#undef AOFC_TRACE_FIELD
};

// Measurement noise per sample, (n, 2) for (y, ybar), added with a bias as (x + bias) + noise;
// noise == nullptr: the plant's outputs unchanged (sim.run on r50.Plant itself).
template <class S>
struct Sensors {
    const S* noise = nullptr;
    S bias[2] = {S(0), S(0)};
};

// Flies n samples: y_com[k] at t = k dt. c and plant are initialised by the caller (and reset).
template <class T>
void fly_r50(Controller<T>& c, R50Plant<typename T::Scalar>& plant, const InversionModel<typename T::Scalar>& im,
             const typename T::Scalar* y_com, int n, const Sensors<typename T::Scalar>& sensors,
             const Trace<T>& out) noexcept {
    static_assert(T::n_ybar == 1, "the R-50 plant measures (theta, q)");
    using S = typename T::Scalar;
    constexpr int r = T::r;
    const Params<T>& p = c.params();
    S x_u[r] = {};
    S next[r];
    auto measure = [&](int k, S& y, typename T::VecNYB& ybar) {
        y = plant.theta();
        ybar(0) = plant.q();
        if (sensors.noise != nullptr) {
            y = y + sensors.bias[0] + sensors.noise[2 * k];
            ybar(0) = ybar(0) + sensors.bias[1] + sensors.noise[2 * k + 1];
        }
    };
    S y = S(0);
    typename T::VecNYB ybar;
    measure(0, y, ybar);
    for (int k = 0; k < n; ++k) {
        const State<T>& st = c.state();
        for (int i = 0; i < T::n_w; ++i) out.W[k * T::n_w + i] = st.W(i);
        for (int i = 0; i < T::n_mu; ++i)
            for (int j = 0; j < T::n2; ++j) out.V[(k * T::n_mu + i) * T::n2 + j] = st.V(i, j);
        const S u = c.step(y_com[k], y, ybar);
        const auto& tel = c.telemetry();
        out.y[k] = y;
        out.ybar[k] = ybar(0);
        out.y_rm_unhedged[k] = x_u[0];
        out.delta_cmd[k] = u;
        out.delta[k] = plant.delta();
        out.Delta[k] = inversion_error(plant, im, u);
#define AOFC_TRACE_COPY(name, doc) out.name[k] = tel.name;
        AOFC_TELEMETRY(AOFC_TRACE_COPY)
#undef AOFC_TRACE_COPY
        out.status[k] = static_cast<S>(static_cast<std::uint32_t>(tel.status));
        for (int i = 0; i < r; ++i) {  // sim.run's _row_dot, then + Gamma y_com
            S acc = S(0);
            for (int j = 0; j < r; ++j) acc = acc + p.Phi_rm(i, j) * x_u[j];
            next[i] = acc + p.Gamma_rm(i, 0) * y_com[k];
        }
        for (int i = 0; i < r; ++i) x_u[i] = next[i];
        plant.step(u);
        if (k + 1 < n) measure(k + 1, y, ybar);
    }
}

}  // namespace aofc::sim
