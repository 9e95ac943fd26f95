/* sim_time.h - offc sim's one rule for turning seconds into a number of steps. */
#ifndef OFFC_SIM_TIME_H
#define OFFC_SIM_TIME_H

#include <math.h>

/* ceil(t / dt), except that a quotient within rounding of a whole number is that number:
 * 10 s of 0.01 s steps is 1000 steps (10 / 0.01 is 999.99999999999997... in doubles), and
 * 0.5 s is step 50, not 51.  A double, so the caller can check it against its limits. */
static inline double sim_steps_in(double t, double dt) {
    double ratio = t / dt, nearest = round(ratio);
    return fabs(ratio - nearest) <= 1e-9 * fmax(nearest, 1) ? nearest : ceil(ratio);
}

#endif
