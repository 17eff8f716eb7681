// VSEG_CLONES_AVX2: compile a hot function twice, for AVX2 and for the baseline x86-64, and
// pick one at load time (GCC/Clang target_clones, resolved once through an ifunc). The
// clone's code is the same source: the compiler just encodes the SSE2 intrinsics and the
// scalar floating point with 3-operand VEX instructions, which removes most register
// copies (the instruction counts are in paper/delaunay_measurements.md). AVX2 does not include FMA
// and the project compiles with -ffp-contract=off, so every rounding, hence every
// predicate's filter, is unchanged. Elsewhere (other compilers, other CPUs) it expands to
// nothing.
#pragma once

#if defined(__x86_64__) && defined(__linux__) && defined(__GNUC__) && !defined(VSEG_NO_CLONES)
#define VSEG_CLONES_AVX2 __attribute__((target_clones("avx2", "default")))
#else
#define VSEG_CLONES_AVX2
#endif
