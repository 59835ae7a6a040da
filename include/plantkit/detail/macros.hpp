#pragma once
// Portability macros. Not API.

// Inlined into the caller, the compiler shares work between a plant's f and Jacobians (one
// sincos for all of them, measured 2x faster for linearize in bench/); out of line it cannot.
#if defined(__GNUC__) || defined(__clang__)
#define PLANTKIT_ALWAYS_INLINE [[gnu::always_inline]] inline
#elif defined(_MSC_VER)
#define PLANTKIT_ALWAYS_INLINE __forceinline
#else
#define PLANTKIT_ALWAYS_INLINE inline
#endif
