/* sim_names.c - see sim_names.h. */
#include "sim_names.h"

#include <stdio.h>
#include <string.h>

#include "exitcodes.h"
#include "suggest.h"

enum { NAMES = 256 }; /* candidates for a did-you-mean: more would not help a person */

static int not_found(const sim_lookup *lk, const char *text, const char *what, const char *name,
                     const char *guess) {
    fprintf(stderr, "offc: %s '%s': no %s '%s'", lk->option, text, what, name);
    if (guess) fprintf(stderr, "; did you mean '%s'?", guess);
    fputs("\nTry 'offc sim --help' for more information.\n", stderr);
    return CLI_EXIT_USAGE;
}

int sim_find_named(const npsoff_env *env, const sim_named_object *objects, size_t nobjects,
                   const sim_lookup *lk, const char *text, const char *spec, void *out, size_t *owner) {
    const char *names[NAMES];
    const char *slash = strchr(spec, '/');
    const char *name = slash ? slash + 1 : spec;
    size_t only = nobjects; /* nobjects: any */
    if (slash) {
        char object[128];
        snprintf(object, sizeof object, "%.*s", (int)(slash - spec), spec);
        size_t n = 0;
        for (size_t i = 0; i < nobjects; i++) {
            if (strcmp(objects[i].label, object) == 0) only = i;
            if (n < NAMES) names[n++] = objects[i].label;
        }
        if (only == nobjects) return not_found(lk, text, "object", object, cli_suggest(object, names, n));
    }
    size_t found = nobjects;
    for (size_t i = 0; i < nobjects; i++) {
        if (only != nobjects && i != only) continue;
        if (!lk->find(env, objects[i].id, name, out)) continue;
        if (found != nobjects) {
            fprintf(stderr,
                    "offc: %s '%s': '%s' and '%s' both have a %s '%s'; name one as OBJECT/%s\n"
                    "Try 'offc sim --help' for more information.\n",
                    lk->option, text, objects[found].label, objects[i].label, lk->kind, name,
                    lk->placeholder);
            return CLI_EXIT_USAGE;
        }
        found = i;
    }
    if (found != nobjects) {
        *owner = found;
        return CLI_EXIT_OK;
    }
    size_t n = 0;
    for (size_t i = 0; i < nobjects && n < NAMES; i++)
        if (only == nobjects || i == only) n += lk->names(env, objects[i].id, names + n, NAMES - n);
    char what[160];
    if (only != nobjects)
        snprintf(what, sizeof what, "%s on '%s' named", lk->kind, objects[only].label);
    else
        snprintf(what, sizeof what, "%s", lk->kind);
    return not_found(lk, text, what, name, cli_suggest(name, names, n));
}
