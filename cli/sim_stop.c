/* sim_stop.c - SIGINT and SIGTERM noted for `offc sim`, which stops at the next step
 * boundary (cmd_sim.c, simulate) rather than dying with its output cut mid-row. */
#ifndef _POSIX_C_SOURCE /* the Makefile defines it; a bare compiler command may not */
#define _POSIX_C_SOURCE 200809L
#endif

#include "sim_stop.h"

#include <signal.h>
#include <stdbool.h>
#include <string.h>
#include <sys/select.h>
#include <time.h>

#include "signals.h"

static const int stops[] = {SIGINT, SIGTERM};
#define NSTOPS (sizeof stops / sizeof stops[0])
static struct sigaction saved[NSTOPS];
static bool installed[NSTOPS];
static volatile sig_atomic_t noted;

static void on_signal(int sig) {
    if (!noted) noted = sig;
}

void sim_stop_arm(void) {
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    /* SA_RESTART: a write to stdout or a read of a socket interrupted by the signal goes on, so
     * the output is not cut by it; SA_RESETHAND: a second signal of the kind acts as usual. */
    sa.sa_flags = (int)(SA_RESTART | SA_RESETHAND); /* unsigned in glibc: SA_RESETHAND is 1u << 31 */
    sigemptyset(&sa.sa_mask);
    noted = 0;
    for (size_t i = 0; i < NSTOPS; i++) {
        if (sigaction(stops[i], NULL, &saved[i]) != 0 || saved[i].sa_handler == SIG_IGN) continue;
        installed[i] = sigaction(stops[i], &sa, NULL) == 0;
    }
}

int sim_stop_signal(void) { return noted; }

void sim_stop_sleep_until(const struct timespec *due) {
    sigset_t held = cli_signal_set(stops, NSTOPS), old;
    sigprocmask(SIG_BLOCK, &held, &old);
    while (!noted) {
        struct timespec now, left;
        clock_gettime(CLOCK_MONOTONIC, &now);
        left.tv_sec = due->tv_sec - now.tv_sec;
        left.tv_nsec = due->tv_nsec - now.tv_nsec;
        if (left.tv_nsec < 0) {
            left.tv_nsec += 1000000000L;
            left.tv_sec--;
        }
        if (left.tv_sec < 0 || (left.tv_sec == 0 && left.tv_nsec == 0)) break;
        /* The old mask inside the wait: a signal held since the note was read ends it at once. */
        pselect(0, NULL, NULL, NULL, &left, &old);
    }
    sigprocmask(SIG_SETMASK, &old, NULL);
}

void sim_stop_disarm(void) {
    for (size_t i = 0; i < NSTOPS; i++)
        if (installed[i]) {
            sigaction(stops[i], &saved[i], NULL);
            installed[i] = false;
        }
}

const char *sim_stop_name(int sig) {
    return sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "signal";
}
