// The generic linear plant of aofc_rt.sim.LinearPlant for compiled closed loops: a plant model for
// simulation, not part of the law. The same arithmetic as LinearPlant.step and _measure in the
// same order of operations on the Python object's own precomputed numbers (Φ, G0, G1, C, α, rate h),
// so the two agree bit for bit (tested) and no libm call can differ.
//
// Real-time rules as the core: fixed-size storage, no heap, noexcept, loop bounds validated below
// compiled capacities, -ffp-contract=off (the aofc target), sums in index order from 0.0.
#pragma once

namespace aofc::sim {

// Python's min(a, b) and max(a, b): the first argument unless the second is strictly beyond it
// (the sign of a zero and the pick on ties as in sim.actuator_substep).
template <class S>
S py_min(S a, S b) noexcept { return b < a ? b : a; }
template <class S>
S py_max(S a, S b) noexcept { return b > a ? b : a; }

// sim.actuator_substep: the exact first-order lag toward dc, the move limited to ±rate_h, the
// position to [lo, hi].
template <class S>
S actuator_substep(S d, S dc, S alpha, S rate_h, S lo, S hi) noexcept {
    return py_min(py_max(d + py_min(py_max(alpha * (dc - d), -rate_h), rate_h), lo), hi);
}

// sim._row_dot: from 0.0, in index order.
template <class S>
S row_dot(const S* row, const S* x, int n) noexcept {
    S acc = S(0);
    for (int j = 0; j < n; ++j) acc = acc + row[j] * x[j];
    return acc;
}

// The compiled capacities: a model of up to 32 states and 4 outputs (y and three ȳ, the most any
// compiled instantiation measures), up to 1000 sub-steps per sample (LinearPlant's own bound) and
// a delay of up to 4096 sub-steps (0.41 s at 100 Hz and 100 sub-steps).
struct LinearCapacity {
    static constexpr int kStates = 32;
    static constexpr int kOutputs = 4;
    static constexpr int kSubsteps = 1000;
    static constexpr int kDelay = 4096;
};

// A fresh LinearPlant: its matrices over the sub-step h, its actuator, its sensors and its
// initial measurement m0 (drawn in LinearPlant.__init__, so it is taken, not computed).
template <class S>
struct LinearConfig {
    int n_x = 0, n_out = 0, substeps = 0, n_delay = 0;
    S Phi[LinearCapacity::kStates][LinearCapacity::kStates] = {};  // _rows
    S G0[LinearCapacity::kStates] = {}, G1[LinearCapacity::kStates] = {};  // _g0, _g1
    S C[LinearCapacity::kOutputs][LinearCapacity::kStates] = {};  // _c_rows
    S x0[LinearCapacity::kStates] = {};                           // x
    S alpha = S(0), rate_h = S(0), pos_min = S(0), pos_max = S(0);  // _alpha, _rate_h, actuator
    S bias[LinearCapacity::kOutputs] = {}, noise[LinearCapacity::kOutputs] = {};  // per output
    S m0[LinearCapacity::kOutputs] = {};  // the initial measurement [y, ȳ_1, …]
    S truth0 = S(0);                      // its true y

    // nullptr when usable, else the field and the condition that fails.
    const char* validate() const noexcept {
        using K = LinearCapacity;
        if (!(n_x >= 1 && n_x <= K::kStates)) return "Phi: the model must have 1 to 32 states";
        if (!(n_out >= 1 && n_out <= K::kOutputs)) return "C: the model must have 1 to 4 outputs";
        if (!(substeps >= 1 && substeps <= K::kSubsteps)) return "substeps: must be in [1, 1000]";
        if (!(n_delay >= 0 && n_delay <= K::kDelay)) return "n_delay: must be in [0, 4096]";
        if (!(alpha > S(0) && alpha <= S(1))) return "alpha: must be in (0, 1]";
        if (!(rate_h > S(0))) return "rate_h: must be positive";
        if (!(pos_min < S(0) && S(0) < pos_max)) return "pos_min, pos_max: travel must contain trim";
        for (int i = 0; i < n_x; ++i) {
            for (int j = 0; j < n_x; ++j)
                if (!finite(Phi[i][j])) return "Phi: must be finite";
            if (!finite(G0[i]) || !finite(G1[i])) return "G0, G1: must be finite";
            if (!finite(x0[i])) return "x0: must be finite";
        }
        for (int i = 0; i < n_out; ++i) {
            for (int j = 0; j < n_x; ++j)
                if (!finite(C[i][j])) return "C: must be finite";
            if (!finite(bias[i])) return "bias: must be finite";
            if (!(finite(noise[i]) && noise[i] >= S(0))) return "noise: must be >= 0 and finite";
            if (!finite(m0[i])) return "m0: must be finite";
        }
        if (!finite(truth0)) return "truth0: must be finite";
        return nullptr;
    }

    // LinearPlant's any(self.noise): the measurements carry noise.
    bool noisy() const noexcept {
        bool any = false;
        for (int i = 0; i < n_out; ++i) any = any || noise[i] != S(0);
        return any;
    }

private:
    static bool finite(S v) noexcept { return v - v == S(0); }  // false for ±inf and NaN
};

template <class S>
class LinearPlant {
public:
    // Takes c and resets to it; on a refused c (the condition returned) nothing changes.
    const char* init(const LinearConfig<S>& c) noexcept {
        const char* why = c.validate();
        if (why != nullptr) return why;
        c_ = c;
        noisy_ = c_.noisy();
        for (int i = 0; i < c_.n_x; ++i) x_[i] = c_.x0[i];
        for (int i = 0; i < c_.n_out; ++i) m_[i] = c_.m0[i];
        truth_ = c_.truth0;
        delta_ = S(0);
        for (int i = 0; i < c_.n_delay; ++i) queue_[i] = S(0);
        head_ = 0;
        return nullptr;
    }

    const LinearConfig<S>& config() const noexcept { return c_; }
    bool noisy() const noexcept { return noisy_; }
    // The measurements now, [y, ȳ_1, …], and the true y of them.
    const S* measured() const noexcept { return m_; }
    S truth() const noexcept { return truth_; }
    S delta() const noexcept { return delta_; }
    const S* x() const noexcept { return x_; }

    // LinearPlant.step: holds u over one sample, then measures with the standard normal draws e
    // (n_out of them; read only when noisy(), nullptr allowed otherwise). u is finite: the
    // controller's command is (GUARD-FINITE-COMMAND).
    void step(S u, const S* e) noexcept {
        const int n = c_.n_x;
        S next[LinearCapacity::kStates];
        for (int s = 0; s < c_.substeps; ++s) {
            S dc = u;
            if (c_.n_delay) {  // deque append then popleft
                dc = queue_[head_];
                queue_[head_] = u;
                head_ = head_ + 1 == c_.n_delay ? 0 : head_ + 1;
            }
            const S d0 = delta_;
            const S d1 = actuator_substep(d0, dc, c_.alpha, c_.rate_h, c_.pos_min, c_.pos_max);
            for (int i = 0; i < n; ++i) next[i] = row_dot(c_.Phi[i], x_, n) + c_.G0[i] * d0 + c_.G1[i] * d1;
            for (int i = 0; i < n; ++i) x_[i] = next[i];
            delta_ = d1;
        }
        measure(e);
    }

private:
    // LinearPlant._measure: clean = C x, then + bias, then + noise e per output.
    void measure(const S* e) noexcept {
        for (int i = 0; i < c_.n_out; ++i) m_[i] = row_dot(c_.C[i], x_, c_.n_x);
        truth_ = m_[0];
        for (int i = 0; i < c_.n_out; ++i) m_[i] = m_[i] + c_.bias[i];
        if (noisy_)
            for (int i = 0; i < c_.n_out; ++i) m_[i] = m_[i] + c_.noise[i] * e[i];
    }

    LinearConfig<S> c_{};
    bool noisy_ = false;
    S x_[LinearCapacity::kStates] = {};
    S m_[LinearCapacity::kOutputs] = {};
    S truth_ = S(0);
    S delta_ = S(0);
    S queue_[LinearCapacity::kDelay] = {};
    int head_ = 0;
};

}  // namespace aofc::sim
