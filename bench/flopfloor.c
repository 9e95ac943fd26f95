/* flopfloor.c - see flopfloor.h.  Independent chains of one vector each (as wide as the
 * variant's: 8 doubles for AVX-512, 4 for AVX2, 2 for SSE2), x = x * 0.5 + 1, which converges
 * to 2 and so stays normal; the divisions and roots act on them in turn.  Enough chains to
 * cover the latency of two multiply and two add pipes (12 chains of latency-3 pairs), and few
 * enough to stay in registers with the three constants: 16 with AVX-512's 32 registers, 12 with
 * the 16 of AVX2 and SSE2 (sixteen of them spilled there, and the "floor" came out slower than
 * the kernel).  sim_bench.sh checks the build for spills.  Built like runtime/step.c:
 * -fno-math-errno, no contraction, each variant with its own target attribute. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <time.h>

#include "flopfloor.h"

enum { FF_OBJECTS = 1 << 16 };

#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__) && !defined(OFFC_NO_CLONES)
#define FF_VARIANTS 1
#include <immintrin.h>
#else
#define FF_VARIANTS 0
#endif
#if FF_VARIANTS || (defined(__GNUC__) && defined(__SSE2__))
#include <emmintrin.h>
#endif

/* FF_BODY(name, V, W, CHAINS, SQRT, TARGET): ff_run_name, the floor's loop in vectors V of W
 * doubles.  Returns a value that depends on every operation, so none can be dropped. */
#define FF_BODY(fname, V, W, CHAINS, SQRT, TARGET)                                                           \
    TARGET static double fname(const flop_count *c) {                                                        \
        const V half = (V){0} + 0.5, one = (V){0} + 1, two = (V){0} + 2;                                     \
        int pairs = c->mul < c->add ? c->mul : c->add;                                                       \
        int extra_add = c->add - pairs, extra_mul = c->mul - pairs;                                          \
        /* the sum is kept in memory, touched once a group: it takes no register from the chains */          \
        volatile double total[W] = {0};                                                                      \
        for (size_t g = 0; g < FF_OBJECTS / (W); g += (CHAINS)) {                                            \
            V x[CHAINS];                                                                                     \
            _Pragma("GCC unroll 16") for (int k = 0; k < (CHAINS); k++) x[k] =                               \
                (V){0} + ((double)(g + (size_t)k) * 1e-9 + 1);                                               \
            /* Each round is one operation on each chain: one per object of CHAINS x W. */                   \
            for (int r = 0; r < pairs; r++)                                                                  \
                _Pragma("GCC unroll 16") for (int k = 0; k < (CHAINS); k++) x[k] = x[k] * half + one;        \
            for (int r = 0; r < extra_add; r++)                                                              \
                _Pragma("GCC unroll 16") for (int k = 0; k < (CHAINS); k++) x[k] = x[k] + half;              \
            for (int r = 0; r < extra_mul; r++)                                                              \
                _Pragma("GCC unroll 16") for (int k = 0; k < (CHAINS); k++) x[k] = x[k] * half;              \
            for (int r = 0; r < c->div; r++)                                                                 \
                _Pragma("GCC unroll 16") for (int k = 0; k < (CHAINS); k++) x[k] = two / x[k];               \
            for (int r = 0; r < c->sqrt; r++)                                                                \
                _Pragma("GCC unroll 16") for (int k = 0; k < (CHAINS); k++) x[k] = SQRT(x[k]);               \
            V sum = x[0];                                                                                    \
            _Pragma("GCC unroll 16") for (int k = 1; k < (CHAINS); k++) sum += x[k];                         \
            double lanes[W];                                                                                 \
            memcpy(lanes, &sum, sizeof lanes);                                                               \
            for (int l = 0; l < (W); l++)                                                                    \
                total[l] += lanes[l];                                                                        \
        }                                                                                                    \
        double s = 0;                                                                                        \
        for (int l = 0; l < (W); l++)                                                                        \
            s += total[l];                                                                                   \
        return s;                                                                                            \
    }

#if FF_VARIANTS || (defined(__GNUC__) && defined(__SSE2__))
typedef double ff_v2 __attribute__((vector_size(16)));
#define FF_SQRT2(x) ((ff_v2)_mm_sqrt_pd((__m128d)(x)))
FF_BODY(ff_run_v2, ff_v2, 2, 12, FF_SQRT2, )
#else
#define FF_SQRT1(x) sqrt(x)
typedef double ff_v1;
FF_BODY(ff_run_v1, ff_v1, 1, 12, FF_SQRT1, )
#endif
#if FF_VARIANTS
typedef double ff_v4 __attribute__((vector_size(32)));
typedef double ff_v8 __attribute__((vector_size(64)));
#define FF_SQRT4(x) ((ff_v4)_mm256_sqrt_pd((__m256d)(x)))
#define FF_SQRT8(x) ((ff_v8)_mm512_sqrt_pd((__m512d)(x)))
FF_BODY(ff_run_v4, ff_v4, 4, 12, FF_SQRT4, __attribute__((target("avx2"))))
FF_BODY(ff_run_v8, ff_v8, 8, 16, FF_SQRT8, __attribute__((target("avx512f"))))
#endif

static double ff_now(void) {
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

double flop_floor_ns(const flop_count *c, npsoff_simd simd) {
    double (*run)(const flop_count *) = NULL;
    if (simd == NPSOFF_SIMD_AUTO)
        for (unsigned k = NPSOFF_SIMD_COUNT; k-- > 1;)
            if (npsoff_simd_supported((npsoff_simd)k)) {
                simd = (npsoff_simd)k;
                break;
            }
#if FF_VARIANTS
    if (simd == NPSOFF_SIMD_SSE2) run = ff_run_v2;
    if (simd == NPSOFF_SIMD_AVX2 && npsoff_simd_supported(simd)) run = ff_run_v4;
    if (simd == NPSOFF_SIMD_AVX512 && npsoff_simd_supported(simd)) run = ff_run_v8;
#elif defined(__GNUC__) && defined(__SSE2__)
    if (simd == NPSOFF_SIMD_PORTABLE) run = ff_run_v2;
#else
    if (simd == NPSOFF_SIMD_PORTABLE) run = ff_run_v1;
#endif
    if (!run) return -1;
    double best = 1e30;
    volatile double sink = 0;
    for (int pass = 0; pass < 7; pass++) { /* the first is the warm-up */
        double t0 = ff_now();
        sink += run(c);
        double t = ff_now() - t0;
        if (pass > 0 && t < best) best = t;
    }
    (void)sink;
    return best / FF_OBJECTS * 1e9;
}
