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
    kRejected = kBadYCom | kBadY | kBadYbar | kNonFiniteInternal | kNotInitialised,
};

enum class Result : int {
    kOk = 0,
    kNonFinite,        // a parameter is NaN or ±Inf
    kOutOfRange,       // a parameter is outside its valid range
    kCapacity,         // delay or NN history longer than the compiled capacity
};

struct ParamCheck {
    Result result;
    const char* field;  // the offending parameter, nullptr when result is kOk
    const char* condition;
};

}  // namespace aofc
