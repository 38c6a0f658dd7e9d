// Code-generation hints; neither changes what is computed (the same bits with or without them).
//
// AOFC_UNROLL before a loop over a neuron or lane index: unrolled (in full up to 16 iterations;
// the bounds are dimensions, known at compile time). At -O2 GCC keeps such loops rolled, and on a
// Cortex-M the counter, compare and branch are a large share of a small loop's instructions. Only
// the step's loops carry it. AOFC_UNROLL_2: by two, where a full unroll costs the step's stack.
//
// AOFC_COLD on what a flight program calls rarely (init, validate, set_state, checkpoint, the safe
// state): compiled for size, which keeps the whole C API's flash small, and kept out of the step's
// hot path. AOFC_NOINLINE: a helper those paths call once per field instead of inlining a loop each.
// AOFC_INLINE: a function inside its caller's frame, whose slots it then shares (the step inside
// the C API's NAME_step; the lane-wise forward pass and det_exp inside the step): fewer
// instructions and less stack than calls (docs/deploy.md has the figures).
#pragma once

#if defined(__clang__)
#define AOFC_UNROLL _Pragma("unroll")
#define AOFC_UNROLL_2 _Pragma("unroll 2")
#define AOFC_ROLLED _Pragma("nounroll")
#define AOFC_COLD __attribute__((cold))
#define AOFC_NOINLINE __attribute__((noinline))
#define AOFC_INLINE __attribute__((always_inline)) inline
#elif defined(__GNUC__)
#define AOFC_UNROLL _Pragma("GCC unroll 16")
#define AOFC_UNROLL_2 _Pragma("GCC unroll 2")
#define AOFC_ROLLED _Pragma("GCC unroll 1")
#define AOFC_COLD __attribute__((cold))
#define AOFC_NOINLINE __attribute__((noinline))
#define AOFC_INLINE __attribute__((always_inline)) inline
#else
#define AOFC_UNROLL
#define AOFC_UNROLL_2
#define AOFC_ROLLED
#define AOFC_COLD
#define AOFC_NOINLINE
#define AOFC_INLINE inline
#endif
