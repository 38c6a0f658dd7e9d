// N single-channel controllers stepped together at one rate: one object, fixed storage, no heap.
//
// Each channel is an unchanged aofc::Controller, stepped in channel order with its own command,
// output and slice of the flat ȳ array; a rejected sample, an engage or a restore of one channel
// never touches another. Same real-time rules as Controller: noexcept, no heap, no exceptions,
// loops over the channels unrolled at compile time (fold expressions over the tuple).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <tuple>
#include <type_traits>
#include <utility>

#include "controller.hpp"

namespace aofc {

// What init() and set_state() say: the first refusing channel's ParamCheck and that channel's
// index (-1 when result is kOk).
struct MultiParamCheck {
    Result result;
    int channel;
    const char* field;
    const char* condition;
};

namespace detail {
// Where each channel's ȳ starts in the flat ȳ array (channel after channel).
template <std::size_t N>
constexpr std::array<int, N> prefix_offsets(const std::array<int, N>& sizes) noexcept {
    std::array<int, N> o{};
    int sum = 0;
    for (std::size_t i = 0; i < N; ++i) {
        o[i] = sum;
        sum += sizes[i];
    }
    return o;
}

// One channel's step, with its ȳ slice copied into the controller's vector. Not inlined, and a
// template on the channel's type only: channels of one type share its code (in every
// MultiController), and each step has one channel's frame (the stack is one step's, not N's).
// The hints change no bits.
template <class T>
AOFC_NOINLINE typename T::Scalar step_channel(Controller<T>& c, typename T::Scalar y_com, typename T::Scalar y,
                                              const typename T::Scalar* ybar) noexcept {
    typename T::VecNYB yb;
    for (int i = 0; i < T::n_ybar; ++i) yb(i) = ybar[i];
    return c.step(y_com, y, yb);
}
}  // namespace detail

template <class... Ts>
class MultiController {
public:
    static constexpr int N = static_cast<int>(sizeof...(Ts));
    static_assert(N >= 1, "at least one channel");
    using Scalar = typename std::tuple_element_t<0, std::tuple<Ts...>>::Scalar;
    using S = Scalar;
    // One step's arithmetic type for all channels: u[N] and the inputs are one array each.
    static_assert(std::conjunction_v<std::is_same<typename Ts::Scalar, Scalar>...>,
                  "every channel must have the same Scalar");

    template <std::size_t I>
    using TraitsOf = std::tuple_element_t<I, std::tuple<Ts...>>;
    template <std::size_t I>
    using ControllerOf = Controller<TraitsOf<I>>;

    static constexpr std::array<int, N> n_ybar = {Ts::n_ybar...};
    static constexpr int n_ybar_total = (0 + ... + Ts::n_ybar);
    static constexpr std::array<int, N> ybar_offset = detail::prefix_offsets<sizeof...(Ts)>(n_ybar);

    // Every channel's checkpoint, in channel order.
    using Checkpoints = std::tuple<Checkpoint<Ts>...>;

    // Validates every channel, then takes them all; on a refusal nothing changes. dt: each
    // design's sample period [s] (Params does not hold it: the design file's header does). One
    // rate for all: each must be positive and finite, and equal to channel 0's (exactly: the
    // designs are discretised at it). Per channel in order: dt, then its parameters.
    AOFC_COLD MultiParamCheck init(const std::array<double, sizeof...(Ts)>& dt, const Params<Ts>&... p) noexcept {
        MultiParamCheck c{Result::kOk, -1, nullptr, nullptr};
        check_all(dt, c, std::index_sequence_for<Ts...>{}, p...);
        if (c.result != Result::kOk) return c;
        take_all(std::index_sequence_for<Ts...>{}, p...);
        return c;
    }

    // The same without the sample-period check: for a caller that has checked it (the Python
    // layer does), or designs whose periods are known to agree.
    AOFC_COLD MultiParamCheck init(const Params<Ts>&... p) noexcept {
        std::array<double, sizeof...(Ts)> same{};
        same.fill(1.0);
        return init(same, p...);
    }

    // Whether every channel has accepted parameters.
    bool ready() const noexcept { return std::apply([](const auto&... c) { return (c.ready() && ...); }, c_); }

    // One sample of every channel: y_com[i], y[i] and ȳ[ybar_offset[i] .. + n_ybar[i]) -> u[i].
    // ybar holds n_ybar_total values, channel after channel (may be null when that is 0). A
    // channel's bad sample is rejected by that channel alone (its last command, its status bits).
    AOFC_INLINE void step(const S (&y_com)[sizeof...(Ts)], const S (&y)[sizeof...(Ts)], const S* ybar,
                          S (&u)[sizeof...(Ts)]) noexcept {
        step_all(y_com, y, ybar, u, std::index_sequence_for<Ts...>{});
    }
    AOFC_INLINE void step(const std::array<S, sizeof...(Ts)>& y_com, const std::array<S, sizeof...(Ts)>& y,
                          const std::array<S, std::size_t(n_ybar_total)>& ybar,
                          std::array<S, sizeof...(Ts)>& u) noexcept {
        step_all(y_com.data(), y.data(), ybar.data(), u.data(), std::index_sequence_for<Ts...>{});
    }

    // Channel I itself (compile-time index): its telemetry, state, params, bounds.
    template <std::size_t I>
    const ControllerOf<I>& channel() const noexcept {
        return std::get<I>(c_);
    }
    template <std::size_t I>
    const typename ControllerOf<I>::Tel& telemetry() const noexcept {
        return std::get<I>(c_).telemetry();
    }

    // The last step's status of channel ch; kNotInitialised for an index that names no channel.
    Status status(int ch) const noexcept {
        Status s = kNotInitialised;
        on_channel(ch, [&s](const auto& c) { s = c.telemetry().status; });
        return s;
    }
    std::array<Status, sizeof...(Ts)> statuses() const noexcept {
        return std::apply([](const auto&... c) { return std::array<Status, sizeof...(Ts)>{c.telemetry().status...}; },
                          c_);
    }

    // Engage or disengage one channel's NN (Controller::engage: it ramps). False, and nothing
    // changed, for an index that names no channel.
    bool engage(int ch, bool on) noexcept {
        return on_channel(ch, [on](auto& c) { c.engage(on); });
    }
    void engage_all(bool on) noexcept {
        std::apply([on](auto&... c) { (c.engage(on), ...); }, c_);
    }

    AOFC_COLD void reset() noexcept {
        std::apply([](auto&... c) { (c.reset(), ...); }, c_);
    }

    // Every channel's checkpoint (Controller::checkpoint), into out or returned.
    AOFC_COLD void checkpoint(Checkpoints& out) const noexcept { checkpoint_all(out, std::index_sequence_for<Ts...>{}); }
    AOFC_COLD Checkpoints checkpoint() const noexcept {
        Checkpoints out;
        checkpoint(out);
        return out;
    }
    template <std::size_t I>
    AOFC_COLD Checkpoint<TraitsOf<I>> checkpoint() const noexcept {
        return std::get<I>(c_).checkpoint();
    }

    // Restores every channel (Controller::set_state), all or none: on a channel's refusal the
    // channels before it are put back from their checkpoints taken on entry (which restore to
    // the same subsequent bits; as any set_state, their internal-rejection counts restart at 0)
    // and the result names the refusing channel.
    AOFC_COLD MultiParamCheck set_state(const Checkpoints& c) noexcept {
        // The rollback copies (one checkpoint per channel) live on this cold path's stack, only
        // for the restore.
        Checkpoints before;
        checkpoint(before);
        MultiParamCheck r{Result::kOk, -1, nullptr, nullptr};
        const int done = set_all(c, r, std::index_sequence_for<Ts...>{});
        if (r.result != Result::kOk) rollback(before, done, std::index_sequence_for<Ts...>{});
        return r;
    }
    // One channel alone (the others untouched).
    template <std::size_t I>
    AOFC_COLD MultiParamCheck set_state(const Checkpoint<TraitsOf<I>>& c) noexcept {
        const ParamCheck pc = std::get<I>(c_).set_state(c);
        return {pc.result, pc.result == Result::kOk ? -1 : int(I), pc.field, pc.condition};
    }

private:
    // f(channel ch) for ch in [0, N); false when ch names no channel. One comparison per channel.
    template <class F>
    bool on_channel(int ch, const F& f) noexcept {
        return on_channel_impl(*this, ch, f, std::index_sequence_for<Ts...>{});
    }
    template <class F>
    bool on_channel(int ch, const F& f) const noexcept {
        return on_channel_impl(*this, ch, f, std::index_sequence_for<Ts...>{});
    }
    template <class Self, class F, std::size_t... I>
    static bool on_channel_impl(Self& self, int ch, const F& f, std::index_sequence<I...>) noexcept {
        return ((ch == int(I) ? (f(std::get<I>(self.c_)), true) : false) || ...);
    }

    template <std::size_t... I>
    AOFC_INLINE void step_all(const S* y_com, const S* y, const S* ybar, S* u, std::index_sequence<I...>) noexcept {
        (step_one<I>(y_com, y, ybar, u), ...);  // the comma fold: channel order
    }
    template <std::size_t I>
    AOFC_INLINE void step_one(const S* y_com, const S* y, const S* ybar, S* u) noexcept {
        u[I] = detail::step_channel(std::get<I>(c_), y_com[I], y[I], ybar + ybar_offset[I]);
    }

    template <std::size_t... I>
    void check_all(const std::array<double, sizeof...(Ts)>& dt, MultiParamCheck& c, std::index_sequence<I...>,
                   const Params<Ts>&... p) const noexcept {
        // && stops at the first refusing channel.
        (void)(check_one<I>(dt, c, p) && ...);
    }
    template <std::size_t I>
    static bool check_one(const std::array<double, sizeof...(Ts)>& dt, MultiParamCheck& c,
                          const Params<TraitsOf<I>>& p) noexcept {
        const int ch = int(I);
        if (!std::isfinite(dt[I])) {
            c = {Result::kNonFinite, ch, "dt", "must be finite"};
            return false;
        }
        if (!(dt[I] > 0.0)) {
            c = {Result::kOutOfRange, ch, "dt", "must be positive"};
            return false;
        }
        if (dt[I] != dt[0]) {
            c = {Result::kMismatch, ch, "dt", "sample period differs from channel 0's: one rate for all channels"};
            return false;
        }
        const ParamCheck pc = p.validate();
        if (pc.result != Result::kOk) {
            c = {pc.result, ch, pc.field, pc.condition};
            return false;
        }
        return true;
    }
    template <std::size_t... I>
    void take_all(std::index_sequence<I...>, const Params<Ts>&... p) noexcept {
        (void)(std::get<I>(c_).init(p), ...);  // validated above: each accepts
    }

    template <std::size_t... I>
    void checkpoint_all(Checkpoints& out, std::index_sequence<I...>) const noexcept {
        ((std::get<I>(out) = std::get<I>(c_).checkpoint()), ...);
    }
    // Restores channel after channel until one refuses; returns how many were restored.
    template <std::size_t... I>
    int set_all(const Checkpoints& c, MultiParamCheck& r, std::index_sequence<I...>) noexcept {
        int done = 0;
        (void)(set_one<I>(c, r, done) && ...);
        return done;
    }
    template <std::size_t I>
    bool set_one(const Checkpoints& c, MultiParamCheck& r, int& done) noexcept {
        const ParamCheck pc = std::get<I>(c_).set_state(std::get<I>(c));
        if (pc.result != Result::kOk) {
            r = {pc.result, int(I), pc.field, pc.condition};
            return false;
        }
        ++done;
        return true;
    }
    template <std::size_t... I>
    void rollback(const Checkpoints& before, int done, std::index_sequence<I...>) noexcept {
        // A controller's own checkpoint is always one it accepts.
        ((int(I) < done ? (void)std::get<I>(c_).set_state(std::get<I>(before)) : void()), ...);
    }

    std::tuple<Controller<Ts>...> c_{};
};

}  // namespace aofc
