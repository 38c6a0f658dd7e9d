// The R-50 pitch plant of python/aofc_rt/r50 (eq. 68-70) for compiled closed loops: a plant
// model for simulation (aofc_rt.campaign), not part of the law. The same integration as
// r50.Plant.step in the same order of operations, so the two agree bit for bit (tested):
// 10 sub-steps per sample by default, RK4 for the limited actuator, the airframe's exact step
// for an actuator position linear over the sub-step, the delay a queue of whole sub-steps.
//
// Real-time rules as the core: fixed-size storage, no heap, noexcept, fixed loop bounds (the
// sub-steps and the delay validated below compiled capacities), -ffp-contract=off (the aofc
// target), sums in index order from 0.0.
#pragma once

namespace aofc::sim {

constexpr int kMaxDelay = 4096;     // sub-steps in the delay queue (r50.MAX_DELAY_SUBSTEPS)
constexpr int kMaxSubsteps = 1000;  // sub-steps per sample (r50.MAX_SUBSTEPS)

template <class S>
struct R50Config {
    S A[5][5] = {}, B[5] = {};              // eq. 69, x = [u, q, theta, beta, w] (dispersed or not)
    S Phi[5][5] = {}, G0[5] = {}, G1[5] = {};  // airframe over h for a linear input (r50._foh)
    S x0[5] = {};
    S h = S(0), tau = S(0), pos_limit = S(0), rate_limit = S(0);
    int substeps = 0, n_delay = 0;

    // nullptr when usable, else the condition that fails.
    const char* validate() const noexcept {
        if (!(substeps >= 1 && substeps <= kMaxSubsteps)) return "substeps: must be in [1, 1000]";
        if (!(n_delay >= 0 && n_delay <= kMaxDelay)) return "n_delay: must be in [0, 4096]";
        if (!(h > S(0) && h < S(1e300))) return "h: must be positive and finite";
        if (!(tau > S(0) && pos_limit > S(0) && rate_limit > S(0))) return "tau, pos_limit, rate_limit: must be positive";
        return nullptr;
    }
};

// x' = A x + B delta, with A x summed over the columns in order (r50._affine).
template <class S>
void affine(const S (&M)[5][5], const S (&x)[5], const S (&b)[5], S s, S (&out)[5]) noexcept {
    for (int i = 0; i < 5; ++i) {
        S acc = S(0);
        for (int j = 0; j < 5; ++j) acc = acc + M[i][j] * x[j];
        out[i] = acc + b[i] * s;
    }
}

template <class S>
class R50Plant {
public:
    // Takes c and resets; on a refused c (the condition returned) nothing changes.
    const char* init(const R50Config<S>& c) noexcept {
        const char* why = c.validate();
        if (why != nullptr) return why;
        c_ = c;
        for (int i = 0; i < 5; ++i) x_[i] = c_.x0[i];
        delta_ = S(0);
        for (int i = 0; i < kMaxDelay; ++i) queue_[i] = S(0);
        head_ = 0;
        return nullptr;
    }

    S theta() const noexcept { return x_[2]; }
    S q() const noexcept { return x_[1]; }
    S delta() const noexcept { return delta_; }
    const S (&x() const noexcept)[5] { return x_; }
    const R50Config<S>& config() const noexcept { return c_; }

    // The command the actuator sees now: delta_cmd T_D ago.
    S delayed_command(S delta_cmd) const noexcept { return c_.n_delay ? queue_[head_] : delta_cmd; }

    // Actuator rate: lag toward dc, rate limit, and no motion beyond the position limit.
    S delta_dot(S delta, S dc) const noexcept {
        S dd = (dc - delta) / c_.tau;
        if (-c_.rate_limit > dd) dd = -c_.rate_limit;  // Python's max(dd, -r), then min(., r)
        if (c_.rate_limit < dd) dd = c_.rate_limit;
        if ((delta >= c_.pos_limit && dd > S(0)) || (delta <= -c_.pos_limit && dd < S(0))) dd = S(0);
        return dd;
    }

    // (x', delta') now, with delta_cmd the command being issued now.
    void derivatives(S delta_cmd, S (&xdot)[5], S& ddot) const noexcept {
        affine(c_.A, x_, c_.B, delta_, xdot);
        ddot = delta_dot(delta_, delayed_command(delta_cmd));
    }

    // Holds delta_cmd over one sample: substeps sub-intervals of h.
    void step(S delta_cmd) noexcept {
        const S h = c_.h, lim = c_.pos_limit;
        S d0 = delta_;
        S next[5];
        for (int s = 0; s < c_.substeps; ++s) {
            S dc = delta_cmd;
            if (c_.n_delay) {  // deque append then popleft
                dc = queue_[head_];
                queue_[head_] = delta_cmd;
                head_ = head_ + 1 == c_.n_delay ? 0 : head_ + 1;
            }
            const S k1 = delta_dot(d0, dc);
            const S k2 = delta_dot(d0 + S(0.5) * h * k1, dc);
            const S k3 = delta_dot(d0 + S(0.5) * h * k2, dc);
            const S k4 = delta_dot(d0 + h * k3, dc);
            S d1 = d0 + (h / S(6)) * (k1 + S(2) * k2 + S(2) * k3 + k4);
            if (-lim > d1) d1 = -lim;
            if (lim < d1) d1 = lim;
            affine(c_.Phi, x_, c_.G0, d0, next);
            for (int i = 0; i < 5; ++i) x_[i] = next[i] + c_.G1[i] * (d1 - d0);
            d0 = d1;
        }
        delta_ = d0;
    }

private:
    R50Config<S> c_{};
    S x_[5] = {};
    S delta_ = S(0);
    S queue_[kMaxDelay] = {};
    int head_ = 0;
};

// The design's inversion model (design.info "p", "Mq_hat", "Md_hat", "tau_hat").
template <class S>
struct InversionModel {
    S p = S(1), Mq_hat = S(0), Md_hat = S(0), tau_hat = S(1);
};

// True Δ of eq. 78 from the plant's own derivatives now (r50.inversion_error):
// Δ = (1/p) [θ''' - θ'''^ + p (θ'' - θ''^)], θ''^ = M̂q q, θ'''^ = M̂q² q + (M̂δ/τ) δ_cmd.
template <class S>
S inversion_error(const R50Plant<S>& plant, const InversionModel<S>& m, S delta_cmd) noexcept {
    S xdot[5];
    S ddot = S(0);
    plant.derivatives(delta_cmd, xdot, ddot);
    const S q = plant.q();
    const S th2 = xdot[1];
    S th3 = S(0);
    for (int j = 0; j < 5; ++j) th3 = th3 + plant.config().A[1][j] * xdot[j];
    th3 = th3 + plant.config().B[1] * ddot;
    return (th3 - (m.Mq_hat * m.Mq_hat * q + (m.Md_hat / m.tau_hat) * delta_cmd) + m.p * (th2 - m.Mq_hat * q)) / m.p;
}

}  // namespace aofc::sim
