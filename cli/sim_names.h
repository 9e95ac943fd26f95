/* sim_names.h - finding what an `offc sim` option names on the loaded objects: "NAME" on
 * whichever object has one (only one may), or "OBJECT/NAME", with a did-you-mean when there
 * is none.  --set names forces and --control names controls; the search and the messages are
 * the same for both. */
#ifndef OFFC_SIM_NAMES_H
#define OFFC_SIM_NAMES_H

#include <stdbool.h>
#include <stddef.h>

#include "npsoff/runtime.h"

/* An object as offc sim names it. */
typedef struct sim_named_object {
    npsoff_object_id id;
    const char *label;
} sim_named_object;

/* What a name is looked up as. */
typedef struct sim_lookup {
    const char *option;      /* "--set" */
    const char *kind;        /* "force" */
    const char *placeholder; /* "FORCE", as in OBJECT/FORCE */
    /* The one named `name` on obj: stores its handle in *out and returns true, or false. */
    bool (*find)(const npsoff_env *env, npsoff_object_id obj, const char *name, void *out);
    /* The names on obj, at most cap of them, for a did-you-mean. */
    size_t (*names)(const npsoff_env *env, npsoff_object_id obj, const char **names, size_t cap);
} sim_lookup;

/* Finds `spec` among the objects for the option value `text`: CLI_EXIT_OK with the handle in
 * *out and the owner's index in *owner, or CLI_EXIT_USAGE after saying what is wrong. */
int sim_find_named(const npsoff_env *env, const sim_named_object *objects, size_t nobjects,
                   const sim_lookup *lookup, const char *text, const char *spec, void *out, size_t *owner);

#endif
