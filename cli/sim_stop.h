/* sim_stop.h - `offc sim` stopped by SIGINT or SIGTERM at a step boundary: the handlers only
 * note the signal; the run looks between steps, prints the sample of the step it stopped
 * after, closes its output (a JSON document and --contacts too) and exits 128 + the signal. */
#ifndef OFFC_SIM_STOP_H
#define OFFC_SIM_STOP_H

/* From now on SIGINT and SIGTERM are noted instead of ending the process (one that was set to
 * be ignored stays ignored).  Each handler acts once: a second SIGINT (or SIGTERM) ends the
 * process as it would have without, for a step that never finishes. */
void sim_stop_arm(void);

/* The signal noted since sim_stop_arm, or 0. */
int sim_stop_signal(void);

/* SIGINT and SIGTERM act as they did before sim_stop_arm. */
void sim_stop_disarm(void);

/* "SIGINT", "SIGTERM", or "signal" for another. */
const char *sim_stop_name(int sig);

#endif
