// VSEARCH_CLONES: compile a hot loop for AVX2 too and pick the version at load time (GCC
// target_clones, an ifunc); plain code elsewhere (other compilers, sanitizer builds).
#pragma once

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_ADDRESS__)
#define VSEARCH_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define VSEARCH_CLONES
#endif
