/* sim_explode.h - `offc sim --explode X,Y,Z,MAGNITUDE[@TIME]`: firing explosions at given
 * points of the world on a schedule, and saying what each broke, bent and pushed. */
#ifndef OFFC_SIM_EXPLODE_H
#define OFFC_SIM_EXPLODE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "npsoff/runtime.h"
#include "sim_time.h"

typedef struct sim_explode_spec {
    const char *text; /* the option's value as given, for messages */
    double origin[3]; /* world frame, m */
    double magnitude; /* N */
    double time;      /* s, 0 without @TIME */
    size_t order;     /* its place on the command line */
    uint64_t step;    /* fired before the step that starts at step * dt */
    bool never;       /* at or after the run's last step: never fired */
    bool fired;
    npsoff_explosion_report report;
} sim_explode_spec;

/* Reads "X,Y,Z,MAGNITUDE" or "X,Y,Z,MAGNITUDE@TIME".  CLI_EXIT_OK, or CLI_EXIT_USAGE after
 * saying what is expected. */
int sim_explode_parse(const char *text, size_t order, sim_explode_spec *out);

/* The step of each (warning on stderr about one never fired), sorted by step, then by order. */
void sim_explode_schedule(sim_explode_spec *specs, size_t n, const sim_clock *clock, uint64_t steps);

/* Fires, from *next on, every spec due at or before `step`, and reports each on stderr.
 * CLI_EXIT_USAGE after a message if the runtime refuses one (out of memory). */
int sim_explode_apply(npsoff_env *env, sim_explode_spec *specs, size_t n, uint64_t step,
                      const sim_clock *clock, size_t *next);

/* `,\n"explosions":[...]` for the end of the JSON document: what each did. */
void sim_explode_json(const sim_explode_spec *specs, size_t n, const sim_clock *clock);

#endif
