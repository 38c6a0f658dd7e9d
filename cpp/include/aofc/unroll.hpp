// AOFC_UNROLL before a loop over a neuron or lane index: unrolled (in full up to 16 iterations;
// the bounds are dimensions, known at compile time). At -O2 GCC keeps such loops rolled, and on a Cortex-M the
// counter, compare and branch are a third of a small loop's instructions. Only the step's loops
// carry it, so set_state and validate keep their size in flash.
#pragma once

#if defined(__clang__)
#define AOFC_UNROLL _Pragma("unroll")
#elif defined(__GNUC__)
#define AOFC_UNROLL _Pragma("GCC unroll 16")
#else
#define AOFC_UNROLL
#endif
