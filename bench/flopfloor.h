/* flopfloor.h - the arithmetic floor of a step kernel, measured per SIMD variant: how long this
 * processor takes for a given number of vector multiplies, adds, divisions and square roots per
 * object when nothing else limits it (no memory, no dependences between the chains, no spills),
 * in the vector width of the variant.  simbench prints each kernel's time against it, as it
 * prints the step against the memory-bandwidth floor; a kernel faster than its floor means the
 * floor is wrong (simbench says FLOOR-BUG). */
#ifndef OFFC_FLOPFLOOR_H
#define OFFC_FLOPFLOOR_H

#include "npsoff/runtime.h"

/* What one object costs a kernel, counted from the variant's own kernel (objdump of
 * build/obj/runtime/step.o, bench/sim_bench.sh: the function holds one slot's code, a vector's
 * lanes, as many times as it has square roots, so its counts divided by them are the
 * operations per object).  The counts are only as good as that. */
typedef struct flop_count {
    const char *name;
    int mul, add, div, sqrt; /* add counts subtractions too */
} flop_count;

/* Nanoseconds per object for `c` in `simd`'s vectors (one of the variants npsoff_simd_supported
 * accepts; AUTO is the widest), best of several passes over 2^16 objects; a negative value if
 * this build has no floor for it. */
double flop_floor_ns(const flop_count *c, npsoff_simd simd);

#endif
