/* sim_globals.h - offc sim and the global forces its files bring.  A global force acts on
 * every object of the environment (formats/npsoff.md section 9), so a name is one force: the
 * runtime shares one that two files define alike and refuses one they define otherwise
 * (npsoff_env_global_conflict).  This says which file brought which, names both files and
 * the fields that differ when it refuses, and warns when gravities of different names add. */
#ifndef OFFC_SIM_GLOBALS_H
#define OFFC_SIM_GLOBALS_H

#include <stdbool.h>
#include <stddef.h>

#include "npsoff/runtime.h"

typedef struct sim_global_source {
    npsoff_global_id id;
    const char *path; /* the file that brought it, as given on the command line */
} sim_global_source;

typedef struct sim_globals {
    sim_global_source *sources; /* in the environment's order */
    size_t n, cap;
} sim_globals;

void sim_globals_init(sim_globals *g);
void sim_globals_release(sim_globals *g);

/* Whether the environment takes ir's global forces as they are (true), or, after saying on
 * stderr which global force of `path` differs from which file's and how, refuses them. */
bool sim_globals_check(const sim_globals *g, const npsoff_env *env, const npsoff_ir *ir, const char *path);

/* After `path` was added: the global forces it brought are its.  false when out of memory. */
bool sim_globals_note(sim_globals *g, const npsoff_env *env, const char *path);

/* A warning on stderr when more than one awake gravity acts (different names, so not shared):
 * their accelerations add on every object. */
void sim_globals_warn_gravity(const sim_globals *g, const npsoff_env *env);

#endif
