// One closed-loop run of the controller on a LinearPlant, recorded as aofc_rt.sim.run records it
// on aofc_rt.sim.LinearPlant (the same columns, the same order of operations: bit for bit, tested),
// for aofc_rt.studies.linear_loop's batch call. A harness for simulation, not part of the law: no
// heap, noexcept, a loop over a validated number of samples into the caller's buffers.
#pragma once

#include <cstddef>
#include <cstdint>

#include <aofc/controller.hpp>
#include "linear_plant.hpp"

namespace aofc::sim {

// The caller's buffers, n rows each (row-major): what sim.run returns for a LinearPlant, and the
// plant's true y.
template <class T>
struct LinearTrace {
    using S = typename T::Scalar;
    S* y = nullptr;              // the measurements the controller saw (C x + bias + noise)
    S* ybar = nullptr;           // (n, n_ybar)
    S* y_rm_unhedged = nullptr;  // the reference model without the hedge
    S* delta_cmd = nullptr;
    S* W = nullptr;              // (n, n_w) before the sample's step
    S* V = nullptr;              // (n, n_mu, n2) before the sample's step
    S* delta = nullptr;          // actuator position before the plant's step
    S* y_true = nullptr;         // the plant's true y (LinearPlant.truth[k])
    S* status = nullptr;         // the status bits as numbers
#define AOFC_TRACE_FIELD(name, doc) S* name = nullptr;
    AOFC_TELEMETRY(AOFC_TRACE_FIELD)
#undef AOFC_TRACE_FIELD
};

// The reference model run without the hedge, as sim.run runs it: each row summed in column order
// from 0.0 (sim._row_dot), then + Gamma y_com.
template <class T>
struct UnhedgedModel {
    using S = typename T::Scalar;
    S x[T::r] = {};

    void step(const Params<T>& p, S y_com) noexcept {
        S next[T::r];
        for (int i = 0; i < T::r; ++i) {
            S acc = S(0);
            for (int j = 0; j < T::r; ++j) acc = acc + p.Phi_rm(i, j) * x[j];
            next[i] = acc + p.Gamma_rm(i, 0) * y_com;
        }
        for (int i = 0; i < T::r; ++i) x[i] = next[i];
    }
};

// Row k of a trace's W and V (Tr: any trace with sim.run's controller columns), read before the
// sample's step.
template <class T, class Tr>
void record_weights(const State<T>& st, std::ptrdiff_t k, const Tr& out) noexcept {
    for (int i = 0; i < T::n_w; ++i) out.W[k * T::n_w + i] = st.W(i);
    for (int i = 0; i < T::n_mu; ++i)
        for (int j = 0; j < T::n2; ++j) out.V[(k * T::n_mu + i) * T::n2 + j] = st.V(i, j);
}

// Row k of a trace's telemetry columns, read after the sample's step; the status bits as numbers.
template <class T, class Tr>
void record_telemetry(const typename Controller<T>::Tel& tel, std::ptrdiff_t k, const Tr& out) noexcept {
    using S = typename T::Scalar;
#define AOFC_TRACE_COPY(name, doc) out.name[k] = tel.name;
    AOFC_TELEMETRY(AOFC_TRACE_COPY)
#undef AOFC_TRACE_COPY
    out.status[k] = static_cast<S>(static_cast<std::uint32_t>(tel.status));
}

// Flies n samples: y_com[k] at t = k dt. c and plant are initialised by the caller (the plant
// fresh, holding its initial measurement); draws: (n - 1, n_out) standard normals, row k - 1 for
// measurement k (read only when the plant is noisy).
template <class T>
void fly_linear(Controller<T>& c, LinearPlant<typename T::Scalar>& plant, const typename T::Scalar* y_com, int n,
                const typename T::Scalar* draws, const LinearTrace<T>& out) noexcept {
    using S = typename T::Scalar;
    const int n_out = plant.config().n_out;
    UnhedgedModel<T> unhedged;
    typename T::VecNYB ybar;
    for (std::ptrdiff_t k = 0; k < n; ++k) {  // row offsets beyond int at n_mu n2 n
        const S* m = plant.measured();  // sim.run reads it before the controller's step
        const S y = m[0];
        for (int i = 0; i < T::n_ybar; ++i) ybar(i) = m[1 + i];
        out.y_true[k] = plant.truth();
        record_weights(c.state(), k, out);
        const S u = c.step(y_com[k], y, ybar);
        record_telemetry<T>(c.telemetry(), k, out);
        out.y[k] = y;
        for (int i = 0; i < T::n_ybar; ++i) out.ybar[k * T::n_ybar + i] = ybar(i);
        out.y_rm_unhedged[k] = unhedged.x[0];
        out.delta_cmd[k] = u;
        out.delta[k] = plant.delta();
        unhedged.step(c.params(), y_com[k]);
        // sim.run's step after the last row changes nothing it records: not taken.
        if (k + 1 < n) plant.step(u, draws ? draws + k * n_out : nullptr);
    }
}

}  // namespace aofc::sim
