/* flopfloor.c - see flopfloor.h.  Each kind of operation is timed alone, at the processor's
 * peak: sixteen (eight for the roots) operations an iteration, none depending on another, on
 * operands the compiler must take as new every iteration (an empty asm says it changed them,
 * and emits nothing, so no instruction and no latency joins them) and whose results it must
 * compute (another empty asm reads each one).  So the loop is the operations and a counter,
 * with no chain between them and nothing to spill, in each variant's own vectors and target.
 *
 * The floor is then the largest of count x time per operation over the kinds: a kernel can do
 * its multiplies no faster than the processor multiplies alone, its adds no faster than it
 * adds alone, and so on; multiplies and adds issued one for one bound a processor whose pipes
 * do both (where they are separate pipes, as on AMD's, that bound is the weaker one).  The
 * old floor ran the operations in chains, the kinds one after another (the divisions after the
 * multiplies, which a kernel overlaps), and AVX2's RK4 kernel beat it.  Loads, stores, bit
 * operations, moves and dependences are not in the floor: they only add to a kernel's time.
 * Built like runtime/step.c: -fno-math-errno, no contraction, each variant with its own
 * target attribute. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <time.h>

#include "flopfloor.h"

enum { FF_ITERS = 1 << 17, FF_PASSES = 9 }; /* the first pass is the warm-up */

#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__) && !defined(OFFC_NO_CLONES)
#define FF_VARIANTS 1
#include <immintrin.h>
#else
#define FF_VARIANTS 0
#endif
#if (defined(__GNUC__) || defined(__clang__)) && defined(__SSE2__)
#include <emmintrin.h>
#define FF_HAVE_V2 1
#else
#define FF_HAVE_V2 0
#endif
#if (defined(__GNUC__) || defined(__clang__)) && defined(__aarch64__)
#define FF_HAVE_V1 1 /* the portable kernel's scalars, in the FP registers ("w") */
#else
#define FF_HAVE_V1 0
#endif

static double ff_now(void) {
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* FF_RATES(fname, V, W, SQRT, TARGET, REG): fname(ns) fills ns[FLOP_NBOUND] for vectors V of W
 * doubles held in registers of asm constraint REG ("x": SSE2 and AVX2; "v": AVX-512's 32). */
#define FF_HIDE(REG, v) __asm__ volatile("" : "+" REG(v))
#define FF_USE(REG, v) __asm__ volatile("" : : REG(v))
#define FF_HIDE8(REG)                                                                                        \
    FF_HIDE(REG, a0);                                                                                        \
    FF_HIDE(REG, a1);                                                                                        \
    FF_HIDE(REG, a2);                                                                                        \
    FF_HIDE(REG, a3);                                                                                        \
    FF_HIDE(REG, a4);                                                                                        \
    FF_HIDE(REG, a5);                                                                                        \
    FF_HIDE(REG, a6);                                                                                        \
    FF_HIDE(REG, a7)
/* OP(x) over the eight operands */
#define FF_EACH8(REG, OP)                                                                                    \
    FF_USE(REG, OP(a0));                                                                                     \
    FF_USE(REG, OP(a1));                                                                                     \
    FF_USE(REG, OP(a2));                                                                                     \
    FF_USE(REG, OP(a3));                                                                                     \
    FF_USE(REG, OP(a4));                                                                                     \
    FF_USE(REG, OP(a5));                                                                                     \
    FF_USE(REG, OP(a6));                                                                                     \
    FF_USE(REG, OP(a7))
/* One timed kind: the best pass, ns per operation. */
#define FF_TIME(REG, OPS, BODY)                                                                              \
    do {                                                                                                     \
        double best_ = 1e30;                                                                                 \
        for (int pass_ = 0; pass_ < FF_PASSES; pass_++) {                                                    \
            double t0_ = ff_now();                                                                           \
            for (long i_ = 0; i_ < FF_ITERS; i_++) {                                                         \
                FF_HIDE8(REG);                                                                               \
                BODY;                                                                                        \
            }                                                                                                \
            double t_ = ff_now() - t0_;                                                                      \
            if (pass_ > 0 && t_ < best_) best_ = t_;                                                         \
        }                                                                                                    \
        *out_ = best_ * 1e9 / ((double)FF_ITERS * (OPS));                                                    \
    } while (0)

#define FF_RATES(fname, V, W, SQRT, TARGET, REG)                                                             \
    TARGET static void fname(double ns[FLOP_NBOUND]) {                                                       \
        V a0 = (V){0} + 1.1, a1 = (V){0} + 1.2, a2 = (V){0} + 1.3, a3 = (V){0} + 1.4, a4 = (V){0} + 1.5,     \
          a5 = (V){0} + 1.6, a6 = (V){0} + 1.7, a7 = (V){0} + 1.8;                                           \
        const V b = (V){0} + 0.75, c = (V){0} + 1.25;                                                        \
        double *out_;                                                                                        \
        out_ = &ns[FLOP_MUL];                                                                                \
        FF_TIME(REG, 16, {                                                                                   \
            FF_EACH8(REG, b *);                                                                              \
            FF_EACH8(REG, c *);                                                                              \
        });                                                                                                  \
        out_ = &ns[FLOP_ADD];                                                                                \
        FF_TIME(REG, 16, {                                                                                   \
            FF_EACH8(REG, b +);                                                                              \
            FF_EACH8(REG, c +);                                                                              \
        });                                                                                                  \
        out_ = &ns[FLOP_MIX];                                                                                \
        FF_TIME(REG, 16, {                                                                                   \
            FF_EACH8(REG, b *);                                                                              \
            FF_EACH8(REG, c +);                                                                              \
        });                                                                                                  \
        out_ = &ns[FLOP_DIV];                                                                                \
        FF_TIME(REG, 16, {                                                                                   \
            FF_EACH8(REG, b /);                                                                              \
            FF_EACH8(REG, c /);                                                                              \
        });                                                                                                  \
        out_ = &ns[FLOP_SQRT];                                                                               \
        FF_TIME(REG, 8, { FF_EACH8(REG, SQRT); });                                                           \
    }

#if FF_HAVE_V2
typedef double ff_v2 __attribute__((vector_size(16)));
#define FF_SQRT2(x) ((ff_v2)_mm_sqrt_pd((__m128d)(x)))
FF_RATES(ff_rates_v2, ff_v2, 2, FF_SQRT2, , "x")
#endif
#if FF_HAVE_V1
#define FF_SQRT1(x) __builtin_sqrt(x)
FF_RATES(ff_rates_v1, double, 1, FF_SQRT1, , "w")
#endif
#if FF_VARIANTS
typedef double ff_v4 __attribute__((vector_size(32)));
typedef double ff_v8 __attribute__((vector_size(64)));
#define FF_SQRT4(x) ((ff_v4)_mm256_sqrt_pd((__m256d)(x)))
#define FF_SQRT8(x) ((ff_v8)_mm512_sqrt_pd((__m512d)(x)))
FF_RATES(ff_rates_v4, ff_v4, 4, FF_SQRT4, __attribute__((target("avx2"))), "x")
FF_RATES(ff_rates_v8, ff_v8, 8, FF_SQRT8, __attribute__((target("avx512f"))), "v")
/* SSE2's pairs in AVX's three-operand encoding, on a processor that has it: the same pipes and
 * vectors, but no register copies (SSE2's two-operand mulpd overwrites an operand, so its loop
 * copies each one first: 3 operations a cycle issued one for one here, against 4 with AVX).
 * SSE2's kernel cannot multiply or add faster than these pipes do. */
FF_RATES(ff_rates_v2x, ff_v2, 2, FF_SQRT2, __attribute__((target("avx"))), "x")
#endif

int flop_rates_measure(npsoff_simd simd, flop_rates *out) {
    void (*run)(double *) = NULL;
    int lanes = 0;
    if (simd == NPSOFF_SIMD_AUTO)
        for (unsigned k = NPSOFF_SIMD_COUNT; k-- > 1;)
            if (npsoff_simd_supported((npsoff_simd)k)) {
                simd = (npsoff_simd)k;
                break;
            }
#if FF_VARIANTS
    if (simd == NPSOFF_SIMD_SSE2) run = __builtin_cpu_supports("avx") ? ff_rates_v2x : ff_rates_v2, lanes = 2;
    if (simd == NPSOFF_SIMD_AVX2 && npsoff_simd_supported(simd)) run = ff_rates_v4, lanes = 4;
    if (simd == NPSOFF_SIMD_AVX512 && npsoff_simd_supported(simd)) run = ff_rates_v8, lanes = 8;
#elif FF_HAVE_V2
    if (simd == NPSOFF_SIMD_PORTABLE) run = ff_rates_v2, lanes = 2; /* x86-64's portable: SSE2 pairs */
#elif FF_HAVE_V1
    if (simd == NPSOFF_SIMD_PORTABLE) run = ff_rates_v1, lanes = 1;
#endif
    if (!run) return -1;
    run(out->ns);
    out->lanes = lanes;
    return 0;
}

double flop_floor_of(const flop_count *c, const flop_rates *r, flop_bound *bound) {
    const double t[FLOP_NBOUND] = {
        [FLOP_MUL] = c->mul * r->ns[FLOP_MUL],
        [FLOP_ADD] = c->add * r->ns[FLOP_ADD],
        [FLOP_MIX] = (c->mul + c->add) * r->ns[FLOP_MIX],
        [FLOP_DIV] = c->div * r->ns[FLOP_DIV],
        [FLOP_SQRT] = c->sqrt * r->ns[FLOP_SQRT],
    };
    flop_bound worst = FLOP_MUL;
    for (int k = 1; k < FLOP_NBOUND; k++)
        if (t[k] > t[worst]) worst = (flop_bound)k;
    if (bound) *bound = worst;
    return t[worst] / r->lanes;
}

const char *flop_bound_name(flop_bound b) {
    static const char *const names[FLOP_NBOUND] = {"mul", "add", "mul+add", "div", "sqrt"};
    return (unsigned)b < FLOP_NBOUND ? names[b] : "?";
}

double flop_floor_ns(const flop_count *c, npsoff_simd simd) {
    flop_rates r;
    if (flop_rates_measure(simd, &r) != 0) return -1;
    return flop_floor_of(c, &r, NULL);
}
