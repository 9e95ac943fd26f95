/* flopfloor.c - see flopfloor.h.  Sixteen accumulators of eight lanes (one 512-bit vector
 * each with AVX-512, all in registers) advance independently, x = x * 0.5 + 1, which converges
 * to 2 and so stays normal; the divisions and roots act on them in turn.  Sixteen chains of
 * latency-3 operations keep two multiply and two add pipes busy (eight did not: the floor came
 * out above the RK4 kernel itself), so the time is the operations' throughput.  Built like
 * runtime/step.c: the same three target clones, -fno-math-errno, no contraction.  (With AVX2
 * the sixteen accumulators take 32 registers and spill: there it is not a floor.) */
#include <math.h>
#include <stddef.h>
#include <string.h>
#include <time.h>

#include "flopfloor.h"

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define FF_CLONES __attribute__((target_clones("default", "avx2", "avx512f")))
#else
#define FF_CLONES
#endif

typedef double v8 __attribute__((vector_size(64)));

enum { FF_CHAINS = 16, FF_LANES = 8, FF_OBJECTS = 1 << 16 };

/* The root of each lane, written so that the vectoriser makes it one vector root. */
static inline __attribute__((always_inline)) void root(v8 *x) {
    double a[FF_LANES];
    memcpy(a, x, sizeof a);
    for (int l = 0; l < FF_LANES; l++)
        a[l] = sqrt(a[l]);
    memcpy(x, a, sizeof a);
}

/* Returns a value that depends on every operation, so none can be dropped. */
FF_CLONES static double ff_run(const flop_count *c) {
    const v8 half = {0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5}, one = {1, 1, 1, 1, 1, 1, 1, 1};
    const v8 two = one + one;
    /* Per group of eight objects: `pairs` multiply-add rounds, then the surplus adds (or
     * multiplies), each round one operation on each of the eight chains. */
    int pairs = c->mul < c->add ? c->mul : c->add;
    int extra_add = c->add - pairs, extra_mul = c->mul - pairs;
    v8 total = {0, 0, 0, 0, 0, 0, 0, 0};
    for (size_t g = 0; g < FF_OBJECTS / FF_LANES; g += FF_CHAINS) {
        v8 x[FF_CHAINS];
#pragma GCC unroll 16
        for (int k = 0; k < FF_CHAINS; k++) {
            double s = (double)(g + (size_t)k) * 1e-9;
            x[k] = (v8){s, s, s, s, s, s, s, s} + one;
        }
        /* Each round below is one operation for each of the eight chains, i.e. one per object
         * of a group of eight groups: FF_CHAINS vectors of FF_LANES objects. */
        for (int r = 0; r < pairs; r++)
#pragma GCC unroll 16
            for (int k = 0; k < FF_CHAINS; k++)
                x[k] = x[k] * half + one;
        for (int r = 0; r < extra_add; r++)
#pragma GCC unroll 16
            for (int k = 0; k < FF_CHAINS; k++)
                x[k] = x[k] + half;
        for (int r = 0; r < extra_mul; r++)
#pragma GCC unroll 16
            for (int k = 0; k < FF_CHAINS; k++)
                x[k] = x[k] * half;
        for (int r = 0; r < c->div; r++)
#pragma GCC unroll 16
            for (int k = 0; k < FF_CHAINS; k++)
                x[k] = two / x[k];
        for (int r = 0; r < c->sqrt; r++)
#pragma GCC unroll 16
            for (int k = 0; k < FF_CHAINS; k++)
                root(&x[k]);
#pragma GCC unroll 16
        for (int k = 0; k < FF_CHAINS; k++)
            total += x[k];
    }
    double s = 0;
    for (int l = 0; l < FF_LANES; l++)
        s += total[l];
    return s;
}

static double ff_now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

double flop_floor_ns(const flop_count *c) {
    double best = 1e30;
    volatile double sink = 0;
    for (int pass = 0; pass < 7; pass++) { /* the first is the warm-up */
        double t0 = ff_now();
        sink += ff_run(c);
        double t = ff_now() - t0;
        if (pass > 0 && t < best) best = t;
    }
    (void)sink;
    return best / FF_OBJECTS * 1e9;
}
