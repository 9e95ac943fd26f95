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
    bool has_aoi;             /* --dis-aoi CELL[,COLUMNS[,RADIUS]] */
    npsoff_dis_aoi aoi;       /* base: --dis's group */
    unsigned aoi_radius;
    const char *first_other; /* the first --dis-* option given, for "needs --dis" */
    const char *command;     /* the command whose options these are ("sim", "mover"): its help */
} sim_dis_args;

/* The defaults, for `command`'s options (its messages point at `offc COMMAND --help`). */
void sim_dis_args_init(sim_dis_args *a, const char *command);

/* Reads a DIS option at argv[*i] (--dis, --dis-site, --dis-app, --exercise, --origin,
 * --realtime, --dis-dr, --dis-ttl, --dis-interface, --dis-threshold,
 * --dis-orientation-threshold, --dis-heartbeat, --dis-aoi).  Returns false when argv[*i] is none of
 * them; otherwise true, with *rc CLI_EXIT_OK or CLI_EXIT_USAGE after a message. */
bool sim_dis_option(int argc, char **argv, int *i, sim_dis_args *a, int *rc);
/* After all options: the DIS options without --dis are a usage error. */
int sim_dis_check(sim_dis_args *a);

/* --dis-aoi's value: CELL[,COLUMNS[,RADIUS]] (metres > 0; 1 to 4096, default 16; 0 to 1,
 * default 1).  False after a message naming `command` (sim, dis). */
bool sim_dis_parse_aoi(const char *command, const char *v, npsoff_dis_aoi *aoi, unsigned *radius);
/* The base group of --dis-aoi is --dis's address: a multicast group whose COLUMNS^2 groups stay
 * within 239.255.255.255.  CLI_EXIT_OK, or CLI_EXIT_USAGE after a message naming `command`. */
int sim_dis_aoi_check(const char *command, const char *address, npsoff_dis_aoi *aoi);

/* The session's definition from the options (offc sim and offc mover share it); *multicast and
 * *broadcast say what the address is.  listen: the session also listens to a unicast address
 * (offc mover shows the others; offc sim only sends to one listener). */
void sim_dis_session_def(const sim_dis_args *a, bool listen, npsoff_dis_def *def, bool *multicast,
                         bool *broadcast);
/* What --dis ADDR is, for the log lines: "multicast", "broadcast" or "unicast". */
const char *sim_dis_mode(bool multicast, bool broadcast);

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
