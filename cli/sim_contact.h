/* sim_contact.h - `offc sim`'s contact options: --ground[=Y] (a static ground plane),
 * --no-collisions (contact off) and --contacts=FILE (the contact events of every step, as CSV
 * or JSON, to a file or to standard error).  docs/contact.md section 12. */
#ifndef OFFC_SIM_CONTACT_H
#define OFFC_SIM_CONTACT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>

#include "npsoff/runtime.h"
#include "sim_time.h"

typedef struct sim_contact_args {
    bool ground;        /* --ground */
    double ground_y;    /* its height, m */
    bool no_collisions; /* --no-collisions */
    const char *events; /* --contacts=FILE ("-": standard error), or NULL */
    bool json;          /* the events as JSON (--format=json), else CSV */
} sim_contact_args;

/* Reads one of the options at argv[*i] (moving *i past a separate value).  Whether it was
 * one; *rc is CLI_EXIT_USAGE after a message when its value is bad. */
bool sim_contact_option(int argc, char **argv, int *i, sim_contact_args *a, int *rc);

/* One object of the run, for the events' names. */
typedef struct sim_contact_name {
    npsoff_object_id id;
    const char *label;
} sim_contact_name;

typedef struct sim_contact {
    const sim_contact_args *args;
    FILE *out; /* the events' stream, or NULL */
    bool first;
    npsoff_object_id ground;
    const sim_contact_name *names;
    size_t nnames;
    size_t begins, ends;
} sim_contact;

/* After the objects are loaded: adds the ground, turns contact off, opens the events' file
 * and writes its head.  CLI_EXIT_OK, or CLI_EXIT_USAGE after a message. */
int sim_contact_start(sim_contact *c, const sim_contact_args *args, npsoff_env *env,
                      const sim_contact_name *names, size_t nnames);
/* After each step k: its BEGIN and END events.  CLI_EXIT_USAGE after a message when the
 * events cannot be written. */
int sim_contact_step(sim_contact *c, const npsoff_env *env, const npsoff_clock *clock, uint64_t k);
/* Closes the document and the file; CLI_EXIT_USAGE after a message when it cannot. */
int sim_contact_finish(sim_contact *c);

#endif
