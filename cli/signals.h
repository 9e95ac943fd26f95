/* signals.h - the small signal helpers the commands share: a set of signals from a list (the
 * ones offc sim stops at, sim_stop.c; the ones an atomic write holds off, atomic.c). */
#ifndef OFFC_SIGNALS_H
#define OFFC_SIGNALS_H

#include <signal.h>
#include <stddef.h>

/* The set of the n signals of sigs[] (sigemptyset, then sigaddset each). */
static inline sigset_t cli_signal_set(const int *sigs, size_t n) {
    sigset_t set;
    sigemptyset(&set);
    for (size_t i = 0; i < n; i++)
        sigaddset(&set, sigs[i]);
    return set;
}

#endif
