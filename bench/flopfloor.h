/* flopfloor.h - the arithmetic floor of a step kernel, measured: how long this processor takes
 * for a given number of vector multiplies, adds, divisions and square roots per object when
 * nothing else limits it (no memory, no dependences between the chains, the widest vectors
 * the runtime's kernels use).  simbench prints each kernel's time against it, as it prints the
 * step against the memory-bandwidth floor. */
#ifndef OFFC_FLOPFLOOR_H
#define OFFC_FLOPFLOOR_H

/* What one object costs a kernel, counted from the loop of its AVX-512 clone (objdump of
 * build/obj/runtime/step.o; a division or root of the loop counts once per eight objects, as
 * does every other vector operation, so the counts are per object as they stand; the few
 * outside the loop are counted too).  Re-count
 * when the kernels change: the counts are only as good as that. */
typedef struct flop_count {
    const char *name;
    int mul, add, div, sqrt; /* add counts subtractions too */
} flop_count;

/* Nanoseconds per object for `c`, best of several passes over 2^16 objects. */
double flop_floor_ns(const flop_count *c);

#endif
