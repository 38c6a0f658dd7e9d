// What step() says about a sample, and what init() and set_state() say about their input. Each
// list here is the only one: the binding, aofc_rt.spec and the reference derive from it.
#pragma once

#include <cstdint>

namespace aofc {

// X(name, Python name, bit, meaning): the bit flags of Telemetry::status; none set means the
// sample was used as is.
#define AOFC_STATUS(X)                                                                                  \
    X(kBadYCom, BAD_Y_COM, 1u << 0, "command not finite: sample rejected")                              \
    X(kBadY, BAD_Y, 1u << 1, "output measurement not finite: sample rejected")                          \
    X(kBadYbar, BAD_YBAR, 1u << 2, "an extra measurement not finite: sample rejected")                  \
    X(kNonFiniteInternal, NONFINITE_INTERNAL, 1u << 3,                                                  \
      "an intermediate result not finite, or a new state beyond state_bounds: sample rejected")          \
    X(kNotInitialised, NOT_INITIALISED, 1u << 4, "init() has not accepted parameters: sample rejected") \
    X(kRangeYCom, RANGE_Y_COM, 1u << 5, "|command| beyond y_com_max: sample rejected")                  \
    X(kRangeY, RANGE_Y, 1u << 6, "|output| beyond y_max: sample rejected")                              \
    X(kRangeYbar, RANGE_YBAR, 1u << 7, "an |extra measurement| beyond its ybar_max: sample rejected")   \
    X(kWProjected, W_PROJECTED, 1u << 8, "‖W‖ reached W_max: W scaled back onto the bound (sample used)") \
    X(kVProjected, V_PROJECTED, 1u << 9, "‖V‖ reached V_max: V scaled back onto the bound (sample used)") \
    X(kRecovered, RECOVERED, 1u << 10,                                                                   \
      "kRecoverAfter internal rejections in a row: safe state taken, this sample computed from it")

enum Status : std::uint32_t {
    kOk = 0,
// NOLINTNEXTLINE(bugprone-macro-parentheses): name is an enumerator's name
#define AOFC_STATUS_ENUM(name, py, bit, doc) name = bit,
    AOFC_STATUS(AOFC_STATUS_ENUM)
#undef AOFC_STATUS_ENUM
    // Any of these: step() returned the last valid command and left every state as it was
    // (kRecovered with kNonFiniteInternal: the safe state was taken and still overflowed).
    kRejected = kBadYCom | kBadY | kBadYbar | kNonFiniteInternal | kNotInitialised | kRangeYCom | kRangeY | kRangeYbar,
};

constexpr Status operator|(Status a, Status b) noexcept { return static_cast<Status>(std::uint32_t(a) | std::uint32_t(b)); }
constexpr Status operator&(Status a, Status b) noexcept { return static_cast<Status>(std::uint32_t(a) & std::uint32_t(b)); }
constexpr Status& operator|=(Status& a, Status b) noexcept { return a = a | b; }

// Consecutive kNonFiniteInternal rejections of samples that passed the input checks after which
// step() takes the safe state (NN out, W, V back at W0, V0, reference model and observer
// re-initialised from the measurements): at most kRecoverAfter - 1 valid samples in a row are
// rejected for a state that cannot be computed on.
constexpr int kRecoverAfter = 3;

enum class Result : int {
    kOk = 0,
    kNonFinite,        // a value is NaN or ±Inf
    kOutOfRange,       // a value is outside its valid range
    kCapacity,         // delay or NN history longer than the compiled capacity
    kNotInitialised,   // set_state before init() accepted parameters
    kMismatch,         // a checkpoint taken under another NN spacing or actuator delay
};

struct ParamCheck {
    Result result;
    const char* field;  // the offending parameter or state entry, nullptr when result is kOk
    const char* condition;
};

}  // namespace aofc
