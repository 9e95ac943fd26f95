/* flopfloor.h - the arithmetic floor of a step kernel, measured per SIMD variant: a time no
 * kernel doing a given number of vector multiplies, adds, divisions and square roots per object
 * can beat in the vector width of the variant.  simbench prints each kernel's time against it,
 * as it prints the step against the memory-bandwidth floor; a kernel faster than its floor
 * means the floor is wrong (simbench says FLOOR-BUG).
 *
 * The floor is a bound, not a model: the processor's peak rate for each kind of operation
 * alone is measured (independent operations, nothing else in the loop: docs/runtime.md,
 * "Measuring the step"), and the floor is the largest of count x time per operation over the
 * kinds (and over multiplies and adds issued together, for a processor whose pipes do both).
 * Whatever else a kernel does (loads, stores, bit operations, dependences) only adds to it. */
#ifndef OFFC_FLOPFLOOR_H
#define OFFC_FLOPFLOOR_H

#include "npsoff/runtime.h"

/* What one object costs a kernel, counted from the variant's own kernel (objdump of
 * build/obj/runtime/step.o, bench/sim_bench.sh: the function holds one slot's code, a vector's
 * lanes, as many times as it has square roots, so its counts divided by them are the
 * operations per slot).  The counts are only as good as that. */
typedef struct flop_count {
    const char *name;
    int mul, add, div, sqrt; /* add counts subtractions too; per slot of the variant's vector */
} flop_count;

/* The resource that sets a floor. */
typedef enum flop_bound { FLOP_MUL, FLOP_ADD, FLOP_MIX, FLOP_DIV, FLOP_SQRT, FLOP_NBOUND } flop_bound;

/* A variant's peak rates: nanoseconds per vector operation of each kind (FLOP_MIX: per operation
 * of multiplies and adds issued one for one), and its lanes. */
typedef struct flop_rates {
    double ns[FLOP_NBOUND];
    int lanes;
} flop_rates;

/* Measures `simd`'s rates (one of the variants npsoff_simd_supported accepts; AUTO is the
 * widest), best of several passes; 0 on success, -1 if this build has no floor for it. */
int flop_rates_measure(npsoff_simd simd, flop_rates *out);

/* The floor, ns per object, of `c` at `r`; *bound (if not NULL) the resource that sets it. */
double flop_floor_of(const flop_count *c, const flop_rates *r, flop_bound *bound);

/* The name of a bound: "mul", "add", "mul+add", "div", "sqrt". */
const char *flop_bound_name(flop_bound b);

/* Both at once: ns per object for `c` in `simd`'s vectors; a negative value if this build has
 * no floor for it. */
double flop_floor_ns(const flop_count *c, npsoff_simd simd);

#endif
