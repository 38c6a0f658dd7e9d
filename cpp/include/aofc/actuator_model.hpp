// The controller's own actuator model for the hedge (Fig. 2): delay, lag, rate and position limits.
#pragma once

#include "linalg.hpp"
#include "params.hpp"
#include "state.hpp"

namespace aofc {
namespace actuator_model {

// The command the actuator model sees now: u_cmd act_delay samples ago (this one without delay).
template <class T>
inline typename T::Scalar delayed_command(const Params<T>& p, const State<T>& s, typename T::Scalar u_cmd) noexcept {
    return p.act_delay == 0 ? u_cmd : s.u_hist(p.act_delay - 1);
}

// û+ from û and the delayed command: exact first-order lag, then the rate limit per sample,
// then the position limit.
template <class T>
inline typename T::Scalar update(const Params<T>& p, typename T::Scalar u_hat, typename T::Scalar u_del) noexcept {
    using S = typename T::Scalar;
    const S step = linalg::clamp(p.act_alpha * (u_del - u_hat), -p.act_rate_step, p.act_rate_step);
    return linalg::clamp(u_hat + step, -p.act_pos, p.act_pos);
}

// Eq. 49 with a linear ĥ_r: v_h = (d_r / b0)(u_cmd - û).
template <class T>
inline typename T::Scalar hedge(const Params<T>& p, typename T::Scalar u_cmd, typename T::Scalar u_hat) noexcept {
    return p.hedge ? p.hedge_gain * (u_cmd - u_hat) : typename T::Scalar(0);
}

}  // namespace actuator_model
}  // namespace aofc
