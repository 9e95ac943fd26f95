/* sim_time.h - offc sim's rules for time: seconds into a number of steps, and the time of a
 * step as it is printed (the runtime's npsoff_clock, shared with the Mover Tool). */
#ifndef OFFC_SIM_TIME_H
#define OFFC_SIM_TIME_H

#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

#include "npsoff/trace.h"

/* ceil(t / dt), except that a quotient within rounding of a whole number is that number (0.5 s
 * of 0.01 s steps is step 50, not 51; npsoff_clock_whole).  A double, so the caller can check
 * it against its limits. */
static inline double sim_steps_in(double t, double dt) {
    double ratio = t / dt;
    return npsoff_clock_whole(t, dt) ? round(ratio) : ceil(ratio);
}

/* The time of step k on f, as the run prints it (npsoff_clock: decimal from dt's shortest
 * form, so 1000 steps of 0.03 s print as 29.99). */
static inline void sim_clock_print(const npsoff_clock *clock, FILE *f, uint64_t k) {
    char buf[NPSOFF_TIME_CHARS];
    npsoff_clock_format(clock, k, buf);
    fputs(buf, f);
}

#endif
