#pragma once
// Portability macros. Not API.

// Inlined into the caller, the compiler shares work between a plant's f and Jacobians (one
// sincos for all of them, measured 2x faster for linearize in bench/); out of line it cannot.
// The same for a lambda, written after its parameter list: [&](...) PLANTKIT_ALWAYS_INLINE_LAMBDA { ... }.
// A plant's functions, linearize and the evaluation of f inside an integrator's step are marked so:
// left to the compiler's heuristics, whether they are inlined depends on how much else the
// translation unit holds (GCC's unit growth limits), and so did the cost of the same call.
#if defined(__GNUC__) || defined(__clang__)
#define PLANTKIT_ALWAYS_INLINE [[gnu::always_inline]] inline
#define PLANTKIT_ALWAYS_INLINE_LAMBDA __attribute__((always_inline))
#elif defined(_MSC_VER)
#define PLANTKIT_ALWAYS_INLINE __forceinline
#define PLANTKIT_ALWAYS_INLINE_LAMBDA
#else
#define PLANTKIT_ALWAYS_INLINE inline
#define PLANTKIT_ALWAYS_INLINE_LAMBDA
#endif
