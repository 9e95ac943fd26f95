/* sim_control.h - `offc sim --control`: moving an object's controls (its stick, throttle,
 * pedals) on a schedule, so that a designer test-drives its mappings without a program. */
#ifndef OFFC_SIM_CONTROL_H
#define OFFC_SIM_CONTROL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "npsoff/runtime.h"
#include "sim_names.h"
#include "sim_time.h"

typedef enum sim_control_field { SIM_CONTROL_ROT = 0, SIM_CONTROL_TRANS = 1 } sim_control_field;

/* One --control NAME.FIELD=X,Y,Z[@TIME]: read for form first, its control found once the
 * objects are loaded. */
typedef struct sim_control_spec {
    const char *text;  /* the option's value as given, for messages */
    char control[128]; /* "NAME" or "OBJECT/NAME" */
    sim_control_field field;
    double value[3];      /* as given: degrees (roll yaw pitch) or metres */
    double time;          /* seconds, 0 without @TIME */
    size_t order;         /* its place on the command line */
    uint64_t step;        /* applied before the step that starts at step * dt */
    bool never;           /* at or after the run's last step: never applied */
    npsoff_control_id id; /* found by sim_control_resolve */
    const char *object;   /* the label of its control's object */
} sim_control_spec;

/* An object as offc sim names it. */
typedef sim_named_object sim_control_object;

/* Reads the form of "NAME.rot=R,Y,P" or "NAME.trans=X,Y,Z", each optionally "@TIME".
 * Returns CLI_EXIT_OK, or CLI_EXIT_USAGE after saying what is expected. */
int sim_control_parse(const char *text, size_t order, sim_control_spec *out);

/* Finds every spec's control among the objects (OBJECT/NAME picks one object; a bare NAME must
 * be on one object only), warns on stderr about a value outside the control's range (saying
 * what is applied) or a time at or after the end of the run, and sorts the schedule by step
 * (then command-line order).  CLI_EXIT_USAGE after a message (with a did-you-mean) for a
 * control that is not there. */
int sim_control_resolve(npsoff_env *env, const sim_control_object *objects, size_t nobjects,
                        sim_control_spec *specs, size_t n, const sim_clock *clock, uint64_t steps);

/* Applies, from *next on, every spec due at or before `step`; advances *next.  CLI_EXIT_USAGE
 * after a message if the runtime refuses one (it should not). */
int sim_control_apply(npsoff_env *env, const sim_control_spec *specs, size_t n, uint64_t step, size_t *next);

/* `,\n"controls":[...]` for the JSON document's head: the schedule as applied. */
void sim_control_json(const sim_control_spec *specs, size_t n, const sim_clock *clock);

#endif
