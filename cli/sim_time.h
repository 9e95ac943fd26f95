/* sim_time.h - offc sim's rules for time: seconds into a number of steps, and the time of a
 * step as it is printed. */
#ifndef OFFC_SIM_TIME_H
#define OFFC_SIM_TIME_H

#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

/* Whether t / dt is within rounding of a whole number: 10 s of 0.01 s steps is 1000 steps
 * (10 / 0.01 is 999.99999999999997... in doubles). */
static inline bool sim_steps_whole(double t, double dt) {
    double ratio = t / dt, nearest = round(ratio);
    return fabs(ratio - nearest) <= 1e-9 * fmax(nearest, 1);
}

/* ceil(t / dt), except that a quotient within rounding of a whole number is that number (0.5 s
 * of 0.01 s steps is step 50, not 51).  A double, so the caller can check it against its
 * limits. */
static inline double sim_steps_in(double t, double dt) {
    double ratio = t / dt;
    return sim_steps_whole(t, dt) ? round(ratio) : ceil(ratio);
}

/* The time of step k is k dt, worked out in decimal from dt's shortest form (the digits
 * cli_json_number prints for it, "0.03"): 1000 steps of 0.03 s print as 29.99, which is what
 * the run means, not as the double 29.990000000000002 that multiplying in binary gives.  The
 * runtime steps the double nearest dt, so the two differ only beyond the digits a double
 * holds.  When k times dt's digits does not fit 64 bits, or dt has more than 19 decimals,
 * the time is the double k dt in its shortest form instead. */
typedef struct sim_clock {
    double dt;
    uint64_t digits; /* dt = digits / 10^decimals, as its shortest form reads */
    int decimals;    /* 0 .. 19; -1 when dt has no such form (the double is printed) */
} sim_clock;

#define SIM_TIME_CHARS 48 /* room for any time sim_clock_format writes, with its NUL */

void sim_clock_init(sim_clock *clock, double dt);

/* The time of step k into buf (SIM_TIME_CHARS bytes); returns its length. */
size_t sim_clock_format(const sim_clock *clock, uint64_t k, char *buf);

/* The time of step k on f. */
void sim_clock_print(const sim_clock *clock, FILE *f, uint64_t k);

#endif
