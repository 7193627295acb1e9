#pragma once
// GYROARRAY_CLONES: compile a hot loop for x86-64-v4 (AVX-512), x86-64-v3 (AVX2 + FMA)
// and baseline x86-64 and pick one at load time (GCC target_clones). The clones give the
// same bits: sim is built with -ffp-contract=off and the loops use only +, -, *, /, sqrt
// and explicit std::fma, all correctly rounded (fma is one instruction in the v3 and v4
// clones and libm's exact fmaf in the baseline one, which is slower but the same).
// Define GYROARRAY_NO_TARGET_CLONES to switch it off.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && \
    !defined(GYROARRAY_NO_TARGET_CLONES)
#define GYROARRAY_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define GYROARRAY_CLONES
#endif
