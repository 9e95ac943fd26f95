/* sim_dis.h - `offc sim --dis ADDR:PORT`: publishing the simulated objects over DIS (docs/dis.md),
 * hearing other simulators' entities and detonations, and sending Detonation PDUs for --explode. */
#ifndef OFFC_SIM_DIS_H
#define OFFC_SIM_DIS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "npsoff/dis.h"
#include "npsoff/runtime.h"

typedef struct sim_dis_args {
    const char *text; /* --dis's value as given; NULL: no DIS */
    char address[64];
    uint16_t port;
    unsigned site, application, exercise;
    npsoff_dis_geodetic origin;
    bool realtime;
    npsoff_dis_dr algorithm;
    int ttl;
    const char *interface;
    npsoff_dis_timing timing; /* --dis-threshold, --dis-orientation-threshold, --dis-heartbeat */
    const char *first_other;  /* the first --dis-* option given, for "needs --dis" */
} sim_dis_args;

void sim_dis_args_init(sim_dis_args *a);

/* Reads a DIS option at argv[*i] (--dis, --dis-site, --dis-app, --exercise, --origin,
 * --realtime, --dis-dr, --dis-ttl, --dis-interface).  Returns false when argv[*i] is none of
 * them; otherwise true, with *rc CLI_EXIT_OK or CLI_EXIT_USAGE after a message. */
bool sim_dis_option(int argc, char **argv, int *i, sim_dis_args *a, int *rc);
/* After all options: the DIS options without --dis are a usage error. */
int sim_dis_check(const sim_dis_args *a);

typedef struct sim_dis sim_dis;

/* Opens the session and publishes each object (ids[i], labels[i]): its entity type from its
 * file's dis_entity_type, its marking its label.  Says on stderr what it publishes where.
 * CLI_EXIT_OK, or CLI_EXIT_USAGE after a message. */
int sim_dis_start(sim_dis **out, const sim_dis_args *a, npsoff_env *env, const npsoff_object_id *ids,
                  const char *const *labels, size_t n);
/* At simulated time t (after the step to it): in real time first waits for the wall clock,
 * then polls the session.  CLI_EXIT_OK or CLI_EXIT_USAGE after a message. */
int sim_dis_step(sim_dis *d, npsoff_env *env, double t);
/* A Detonation PDU for an --explode fired at t. */
void sim_dis_detonation(sim_dis *d, double t, const double origin[3], double magnitude);
/* Says on stderr what was sent and heard, and closes the session (NULL is harmless). */
void sim_dis_finish(sim_dis *d);

#endif
