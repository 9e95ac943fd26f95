/* sim_stop.h - `offc sim` stopped by SIGINT or SIGTERM at a step boundary: the handlers only
 * note the signal; the run looks between steps, prints the sample of the step it stopped
 * after, closes its output (a JSON document and --contacts too) and exits 128 + the signal. */
#ifndef OFFC_SIM_STOP_H
#define OFFC_SIM_STOP_H

#include <time.h>

/* From now on SIGINT and SIGTERM are noted instead of ending the process (one that was set to
 * be ignored stays ignored).  Each handler acts once: a second SIGINT (or SIGTERM) ends the
 * process as it would have without, for a step that never finishes. */
void sim_stop_arm(void);

/* The signal noted since sim_stop_arm, or 0. */
int sim_stop_signal(void);

/* Sleeps until CLOCK_MONOTONIC reads *due, or until a SIGINT or SIGTERM is noted: one that
 * comes just before the sleep ends it too (the signals are held while the note is read and
 * let in only inside the wait, pselect's), so a --realtime step never waits itself out. */
void sim_stop_sleep_until(const struct timespec *due);

/* SIGINT and SIGTERM act as they did before sim_stop_arm. */
void sim_stop_disarm(void);

/* "SIGINT", "SIGTERM", or "signal" for another. */
const char *sim_stop_name(int sig);

#endif
