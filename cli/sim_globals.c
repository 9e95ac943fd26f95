/* sim_globals.c - see sim_globals.h. */
#include "sim_globals.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "render.h"

void sim_globals_init(sim_globals *g) { memset(g, 0, sizeof *g); }

void sim_globals_release(sim_globals *g) {
    free(g->sources);
    memset(g, 0, sizeof *g);
}

static const char *source_of(const sim_globals *g, npsoff_global_id id) {
    for (size_t i = 0; i < g->n; i++)
        if (g->sources[i].id.index1 == id.index1 && g->sources[i].id.generation == id.generation)
            return g->sources[i].path;
    return NULL;
}

/* The IR's global force as the runtime's definition, for comparing with the environment's. */
static npsoff_global_def def_of(const npsoff_global_force *f) {
    npsoff_global_def d = npsoff_global_default_def();
    d.name = f->name;
    d.type = f->type;
    memcpy(d.direction, f->direction, sizeof d.direction);
    d.magnitude = f->magnitude;
    d.acceleration = f->acceleration;
    d.linear_drag = f->linear_drag;
    d.quadratic_drag = f->quadratic_drag;
    d.asleep = f->asleep;
    return d;
}

static const char *const type_words[] = {"gravity", "constant", "drag"};

static const char *type_word(npsoff_global_type t) {
    return (unsigned)t < sizeof type_words / sizeof *type_words ? type_words[t] : "unknown";
}

/* " FIELD MINE, not THEIRS" for one number that differs, in the file's field names. */
static void differs(bool *first, const char *field, double mine, double theirs, const char *unit) {
    if (mine == theirs) return;
    fputs(*first ? "" : "; ", stderr);
    fprintf(stderr, "%s ", field);
    cli_json_number(stderr, mine);
    fputs(unit, stderr);
    fputs(", not ", stderr);
    cli_json_number(stderr, theirs);
    fputs(unit, stderr);
    *first = false;
}

static void differs3(bool *first, const double mine[3], const double theirs[3]) {
    if (mine[0] == theirs[0] && mine[1] == theirs[1] && mine[2] == theirs[2]) return;
    fputs(*first ? "force_direction " : "; force_direction ", stderr);
    for (int k = 0; k < 3; k++) {
        if (k) fputc(' ', stderr);
        cli_json_number(stderr, mine[k] + 0.0);
    }
    fputs(", not ", stderr);
    for (int k = 0; k < 3; k++) {
        if (k) fputc(' ', stderr);
        cli_json_number(stderr, theirs[k] + 0.0);
    }
    *first = false;
}

/* What differs between two definitions of one name, in the fields the type uses (SI). */
static void describe(const npsoff_global_def *mine, const npsoff_global_def *theirs) {
    bool first = true;
    if (mine->type != theirs->type) {
        fprintf(stderr, "force_type %s, not %s", type_word(mine->type), type_word(theirs->type));
        return;
    }
    switch (mine->type) {
    case NPSOFF_GRAVITY:
        differs3(&first, mine->direction, theirs->direction);
        differs(&first, "acceleration", mine->acceleration, theirs->acceleration, " m/s^2");
        break;
    case NPSOFF_CONSTANT:
        differs3(&first, mine->direction, theirs->direction);
        differs(&first, "force_magnitude", mine->magnitude, theirs->magnitude, " N");
        break;
    case NPSOFF_DRAG:
        differs(&first, "linear_drag", mine->linear_drag, theirs->linear_drag, " N s/m");
        differs(&first, "quadratic_drag", mine->quadratic_drag, theirs->quadratic_drag, " N s^2/m^2");
        break;
    }
    if (mine->asleep != theirs->asleep)
        fprintf(stderr, "%sasleep %s, not %s", first ? "" : "; ", mine->asleep ? "yes" : "no",
                theirs->asleep ? "yes" : "no");
}

bool sim_globals_check(const sim_globals *g, const npsoff_env *env, const npsoff_ir *ir, const char *path) {
    size_t k = 0, earlier = 0;
    npsoff_global_id with = NPSOFF_NULL_GLOBAL;
    if (!npsoff_env_global_conflict(env, ir, &k, &with, &earlier)) return true;
    npsoff_global_def mine = def_of(&ir->global_forces[k]), theirs;
    const char *name = mine.name ? mine.name : "";
    if (npsoff_global_is_null(with)) {
        theirs = def_of(&ir->global_forces[earlier]);
        fprintf(stderr, "offc: cannot simulate '%s': it defines the global force '%s' twice, differently (",
                path, name);
    } else {
        if (npsoff_global_get_def(env, with, &theirs) != NPSOFF_OK) { /* it cannot be stale here */
            fprintf(stderr,
                    "offc: cannot simulate '%s': its global force '%s' conflicts with the environment's\n",
                    path, name);
            return false;
        }
        const char *other = source_of(g, with);
        fprintf(stderr, "offc: cannot simulate '%s': its global force '%s' is not the one ", path, name);
        if (other)
            fprintf(stderr, "'%s' defines (", other);
        else
            fputs("the environment has (", stderr);
    }
    describe(&mine, &theirs);
    fputs("); a global force acts on every object, so one name is one force: rename one, or define them "
          "alike\n",
          stderr);
    return false;
}

bool sim_globals_note(sim_globals *g, const npsoff_env *env, const char *path) {
    npsoff_global_id id = g->n ? npsoff_env_next_global(env, g->sources[g->n - 1].id)
                               : npsoff_env_next_global(env, NPSOFF_NULL_GLOBAL);
    for (; !npsoff_global_is_null(id); id = npsoff_env_next_global(env, id)) {
        if (g->n == g->cap) {
            size_t cap = g->cap ? 2 * g->cap : 8;
            sim_global_source *s = realloc(g->sources, cap * sizeof *s);
            if (!s) return false;
            g->sources = s;
            g->cap = cap;
        }
        g->sources[g->n++] = (sim_global_source){id, path};
    }
    return true;
}

void sim_globals_warn_gravity(const sim_globals *g, const npsoff_env *env) {
    size_t n = 0;
    for (npsoff_global_id id = npsoff_env_next_global(env, NPSOFF_NULL_GLOBAL); !npsoff_global_is_null(id);
         id = npsoff_env_next_global(env, id)) {
        npsoff_global_def d;
        n += npsoff_global_get_def(env, id, &d) == NPSOFF_OK && d.type == NPSOFF_GRAVITY && !d.asleep;
    }
    if (n < 2) return;
    fprintf(stderr, "offc: warning: %zu gravity forces act on every object, and their accelerations add:", n);
    size_t shown = 0;
    for (npsoff_global_id id = npsoff_env_next_global(env, NPSOFF_NULL_GLOBAL); !npsoff_global_is_null(id);
         id = npsoff_env_next_global(env, id)) {
        npsoff_global_def d;
        if (npsoff_global_get_def(env, id, &d) != NPSOFF_OK || d.type != NPSOFF_GRAVITY || d.asleep) continue;
        const char *from = source_of(g, id);
        fprintf(stderr, "%s'%s'", shown ? (shown + 1 == n ? " and " : ", ") : " ", d.name ? d.name : "");
        if (from) fprintf(stderr, " (%s)", from);
        shown++;
    }
    fputs("; give them one name and one definition to make them one, or replace them with --gravity\n",
          stderr);
}
