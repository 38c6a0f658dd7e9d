// What step() says about a sample, and what init() says about parameters. step never throws.
#pragma once

#include <cstdint>

namespace aofc {

// Bit flags; 0 means the sample was used. Any flag of kRejected means step() returned the last
// valid command and left every state as it was.
enum Status : std::uint32_t {
    kOk = 0,
    kBadYCom = 1u << 0,            // command not finite
    kBadY = 1u << 1,               // output measurement not finite
    kBadYbar = 1u << 2,            // an extra measurement not finite
    kNonFiniteInternal = 1u << 3,  // an intermediate result not finite
    kNotInitialised = 1u << 4,     // init() has not accepted parameters
    kRangeYCom = 1u << 5,          // |command| beyond y_com_max
    kRangeY = 1u << 6,             // |output| beyond y_max
    kRangeYbar = 1u << 7,          // an |extra measurement| beyond its ybar_max
    kRejected = kBadYCom | kBadY | kBadYbar | kNonFiniteInternal | kNotInitialised | kRangeYCom | kRangeY | kRangeYbar,
    // Not rejections: the sample was used and a guard acted.
    kWProjected = 1u << 8,         // ‖W‖ reached W_max: W scaled back onto the bound
    kVProjected = 1u << 9,         // ‖V‖ reached V_max: V scaled back onto the bound
    // kRecoverAfter consecutive internal rejections of valid samples: the controller took its safe
    // state (NN out, W, V back at W0, V0, reference model and observer re-initialised from the
    // measurements) and computed this sample from it. With kNonFiniteInternal: even that overflowed.
    kRecovered = 1u << 10,
};

// Consecutive kNonFiniteInternal rejections of samples that passed the input checks after which
// step() takes the safe state: at most kRecoverAfter - 1 valid samples in a row are rejected for a
// state that cannot be computed on.
constexpr int kRecoverAfter = 3;

enum class Result : int {
    kOk = 0,
    kNonFinite,        // a parameter is NaN or ±Inf
    kOutOfRange,       // a parameter is outside its valid range
    kCapacity,         // delay or NN history longer than the compiled capacity
    kNotInitialised,   // set_state before init() accepted parameters
    kMismatch,         // a checkpoint taken under another NN spacing d or actuator delay
};

struct ParamCheck {
    Result result;
    const char* field;  // the offending parameter, nullptr when result is kOk
    const char* condition;
};

}  // namespace aofc
