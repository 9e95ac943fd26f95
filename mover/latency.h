/* latency.h - the server's loop asks the kernel to run it soon after it is woken. */
#ifndef MOVER_LATENCY_H
#define MOVER_LATENCY_H

#include <stdbool.h>
#include <stdint.h>

/* The time slice the loop asks for, in nanoseconds: the kernel's minimum.  A wake-up of the
 * loop (a request read, a frame due) does a tenth of a millisecond of work or less. */
#define MOVER_LOOP_SLICE_NS 100000u

/* Asks the kernel for a slice of `ns` nanoseconds for the calling thread, keeping its policy
 * and its nice value (Linux's EEVDF scheduler, 6.6 and later, takes it from 6.12: a thread with
 * a shorter slice than the one running preempts it when it is woken, instead of waiting until
 * that one's slice ends).  It asks for no more CPU and needs no privilege.  Returns whether the
 * kernel now reports that slice for the thread; false elsewhere (another system, an older
 * kernel, which ignore it), where nothing has changed. */
bool mover_short_slice(uint64_t ns);

/* The slice the kernel reports for the calling thread, in nanoseconds (the default one where
 * none was asked for, on kernels that report it; 0 where it reports none or cannot say). */
uint64_t mover_thread_slice(void);

#endif
