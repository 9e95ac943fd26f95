/* script_play.c - the drive script's player (script.h): it finds each event's object, control,
 * force or mapping, applies the events due before each step through the runtime's own setters,
 * and pulls grabbed objects with a spring, so that a recorded drive and its replay make the
 * same calls in the same order. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "../common/alloc.h"
#include "npsoff/script.h"
#include "rt_internal.h"

static uint64_t label_hash(const char *s, size_t n) {
    uint64_t h = 14695981039346656037ull;
    for (size_t i = 0; i < n; i++)
        h = (h ^ (unsigned char)s[i]) * 1099511628211ull;
    return h;
}

npsoff_status npsoff_player_init(npsoff_player *p, npsoff_env *env, const npsoff_player_object *objects,
                                 size_t nobjects, npsoff_script *script) {
    memset(p, 0, sizeof *p);
    p->env = env;
    p->objects = objects;
    p->nobjects = nobjects;
    p->script = script;
    p->grabs = common_calloc(nobjects ? nobjects : 1, sizeof *p->grabs);
    /* The objects by label, so that a drive of many objects finds each event's at once. */
    size_t slots = 16;
    while (slots < 2 * nobjects + 1)
        slots *= 2;
    p->slots = common_calloc(slots, sizeof *p->slots);
    if (!p->grabs || !p->slots) {
        common_free(p->grabs);
        common_free(p->slots);
        memset(p, 0, sizeof *p);
        return rt_nomem("for the player");
    }
    p->nslots = slots;
    for (size_t i = 0; i < nobjects; i++) {
        const char *l = objects[i].label ? objects[i].label : "";
        size_t at = (size_t)label_hash(l, strlen(l)) & (slots - 1);
        while (p->slots[at])
            at = (at + 1) & (slots - 1);
        p->slots[at] = (uint32_t)(i + 1);
    }
    return NPSOFF_OK;
}

void npsoff_player_release(npsoff_player *p) {
    common_free(p->grabs);
    common_free(p->slots);
    memset(p, 0, sizeof *p);
}

/* ---- finding the targets ---- */

/* The first object of that label (labels are unique in a run). */
static size_t object_index(const npsoff_player *p, const char *label, size_t n) {
    if (!p->nslots) return SIZE_MAX;
    for (size_t at = (size_t)label_hash(label, n) & (p->nslots - 1); p->slots[at];
         at = (at + 1) & (p->nslots - 1)) {
        const char *l = p->objects[p->slots[at] - 1].label;
        if (l && strlen(l) == n && memcmp(l, label, n) == 0) return p->slots[at] - 1;
    }
    return SIZE_MAX;
}

typedef enum what { W_CONTROL, W_FORCE, W_MAPPING } what;
static const char *const what_names[] = {"control", "force", "mapping"};

/* The thing of that kind and name on object o: its index in the object's IR for a mapping (and
 * the runtime's handle for the others).  Returns whether it is there. */
static bool find_on(const npsoff_player *p, size_t o, what w, const char *name, npsoff_control_id *control,
                    npsoff_force_id *force, size_t *mapping) {
    npsoff_object_id id = p->objects[o].id;
    if (w == W_CONTROL) {
        npsoff_control_id c = npsoff_object_find_control(p->env, id, name);
        if (control) *control = c;
        return !npsoff_control_is_null(c);
    }
    if (w == W_FORCE) {
        npsoff_force_id f = npsoff_object_find_force(p->env, id, name);
        if (force) *force = f;
        return !npsoff_force_is_null(f);
    }
    const npsoff_ir *ir = npsoff_object_ir(p->env, id);
    for (size_t i = 0; ir && i < ir->nmappings; i++)
        if (ir->mappings[i].name && strcmp(ir->mappings[i].name, name) == 0) {
            if (mapping) *mapping = i;
            return true;
        }
    return false;
}

/* The names of that kind on object o, for the did-you-mean. */
static const char *nearest_on(const npsoff_player *p, size_t o, what w, const char *name) {
    npsoff_object_id id = p->objects[o].id;
    const char *best = NULL;
    size_t bd = 3;
    if (w == W_CONTROL) {
        for (npsoff_control_id c = npsoff_object_next_control(p->env, id, NPSOFF_NULL_CONTROL);
             !npsoff_control_is_null(c); c = npsoff_object_next_control(p->env, id, c)) {
            const char *n = npsoff_control_name(p->env, c);
            size_t d = n ? rt_edit_distance(name, strlen(name), n) : 99;
            if (d < bd) bd = d, best = n;
        }
    } else if (w == W_FORCE) {
        for (npsoff_force_id f = npsoff_object_next_force(p->env, id, NPSOFF_NULL_FORCE);
             !npsoff_force_is_null(f); f = npsoff_object_next_force(p->env, id, f)) {
            const char *n = npsoff_force_name(p->env, f);
            size_t d = n && n[0] ? rt_edit_distance(name, strlen(name), n) : 99;
            if (d < bd) bd = d, best = n;
        }
    } else {
        const npsoff_ir *ir = npsoff_object_ir(p->env, id);
        for (size_t i = 0; ir && i < ir->nmappings; i++) {
            const char *n = ir->mappings[i].name;
            size_t d = n ? rt_edit_distance(name, strlen(name), n) : 99;
            if (d < bd) bd = d, best = n;
        }
    }
    return best;
}

static const char *nearest_label(const npsoff_player *p, const char *label) {
    const char *best = NULL;
    size_t bd = 3;
    for (size_t i = 0; i < p->nobjects; i++) {
        size_t d = rt_edit_distance(label, strlen(label), p->objects[i].label);
        if (d < bd) bd = d, best = p->objects[i].label;
    }
    return best;
}

/* Resolves "OBJECT/NAME" or a "NAME" one object has: the object's index and the thing. */
static bool resolve_named(const npsoff_player *p, const char *target, what w, size_t *obj,
                          npsoff_control_id *c, npsoff_force_id *f, size_t *m, char *why, size_t nwhy) {
    const char *slash = strchr(target, '/');
    if (slash) {
        size_t o = object_index(p, target, (size_t)(slash - target));
        if (o == SIZE_MAX) {
            char label[NPSOFF_SCRIPT_MAX_NAME + 1];
            snprintf(label, sizeof label, "%.*s", (int)(slash - target), target);
            const char *g = nearest_label(p, label);
            snprintf(why, nwhy, "%s '%s': no object '%s'%s%s%s", what_names[w], target, label,
                     g ? "; did you mean '" : "", g ? g : "", g ? "'?" : "");
            return false;
        }
        if (!find_on(p, o, w, slash + 1, c, f, m)) {
            const char *g = nearest_on(p, o, w, slash + 1);
            snprintf(why, nwhy, "%s '%s': object '%s' has no %s '%s'%s%s%s", what_names[w], target,
                     p->objects[o].label, what_names[w], slash + 1, g ? "; did you mean '" : "", g ? g : "",
                     g ? "'?" : "");
            return false;
        }
        *obj = o;
        return true;
    }
    size_t found = SIZE_MAX, second = SIZE_MAX;
    for (size_t o = 0; o < p->nobjects; o++)
        if (find_on(p, o, w, target, NULL, NULL, NULL)) {
            if (found == SIZE_MAX)
                found = o;
            else if (second == SIZE_MAX)
                second = o;
        }
    if (found == SIZE_MAX) {
        const char *g = NULL;
        for (size_t o = 0; o < p->nobjects && !g; o++)
            g = nearest_on(p, o, w, target);
        snprintf(why, nwhy, "no object has a %s '%s'%s%s%s", what_names[w], target,
                 g ? "; did you mean '" : "", g ? g : "", g ? "'?" : "");
        return false;
    }
    if (second != SIZE_MAX) {
        snprintf(why, nwhy, "%s '%s' is on objects '%s' and '%s': write OBJECT/%s", what_names[w], target,
                 p->objects[found].label, p->objects[second].label, target);
        return false;
    }
    find_on(p, found, w, target, c, f, m);
    *obj = found;
    return true;
}

static bool resolve_object(const npsoff_player *p, const char *target, size_t *obj, char *why, size_t nwhy) {
    size_t o = object_index(p, target, strlen(target));
    if (o == SIZE_MAX) {
        const char *g = nearest_label(p, target);
        snprintf(why, nwhy, "no object '%s'%s%s%s", target, g ? "; did you mean '" : "", g ? g : "",
                 g ? "'?" : "");
        return false;
    }
    *obj = o;
    return true;
}

/* The runtime's handle of mapping `index` of object o's IR: the mappings of its control, in the
 * file's order, are the control's in the runtime's (script.h: npsoff_control_next_mapping). */
static npsoff_mapping_id mapping_handle(const npsoff_player *p, size_t o, size_t index) {
    const npsoff_ir *ir = npsoff_object_ir(p->env, p->objects[o].id);
    if (!ir || index >= ir->nmappings) return NPSOFF_NULL_MAPPING;
    uint32_t control = ir->mappings[index].control;
    if (control >= ir->ncontrols || !ir->controls[control].name) return NPSOFF_NULL_MAPPING;
    npsoff_control_id c = npsoff_object_find_control(p->env, p->objects[o].id, ir->controls[control].name);
    size_t before = 0;
    for (size_t i = 0; i < index; i++)
        before += ir->mappings[i].control == control;
    npsoff_mapping_id m = npsoff_control_next_mapping(p->env, c, NPSOFF_NULL_MAPPING);
    for (size_t i = 0; i < before && !npsoff_mapping_is_null(m); i++)
        m = npsoff_control_next_mapping(p->env, c, m);
    return m;
}

typedef struct bound {
    size_t obj;
    npsoff_control_id control;
    npsoff_force_id force;
    npsoff_mapping_id mapping;
} bound;

static bool bind(const npsoff_player *p, const npsoff_script_event *e, bound *b, char *why, size_t nwhy) {
    memset(b, 0, sizeof *b);
    size_t m = 0;
    switch (e->kind) {
    case NPSOFF_EVENT_EXPLODE: return true;
    case NPSOFF_EVENT_CONTROL:
        return e->target &&
               resolve_named(p, e->target, W_CONTROL, &b->obj, &b->control, NULL, NULL, why, nwhy);
    case NPSOFF_EVENT_FORCE:
        return e->target && resolve_named(p, e->target, W_FORCE, &b->obj, NULL, &b->force, NULL, why, nwhy);
    case NPSOFF_EVENT_MAPPING:
        if (!e->target || !resolve_named(p, e->target, W_MAPPING, &b->obj, NULL, NULL, &m, why, nwhy))
            return false;
        b->mapping = mapping_handle(p, b->obj, m);
        if (npsoff_mapping_is_null(b->mapping)) {
            snprintf(why, nwhy, "mapping '%s': the runtime has no such mapping (its control is gone)",
                     e->target);
            return false;
        }
        return true;
    default: return e->target && resolve_object(p, e->target, &b->obj, why, nwhy);
    }
}

bool npsoff_player_check_event(const npsoff_player *p, const npsoff_script_event *e, char *why, size_t nwhy) {
    bound b;
    if (!bind(p, e, &b, why, nwhy)) return false;
    if (e->kind == NPSOFF_EVENT_MAPPING && e->field != NPSOFF_MF_KEYS) {
        npsoff_mapping_def def;
        if (npsoff_mapping_get_def(p->env, b.mapping, &def) == NPSOFF_OK && def.key_axis != NPSOFF_KEY_NONE) {
            snprintf(why, nwhy, "mapping '%s' gives key poses: it has no %s (set its keys)", e->target,
                     npsoff_script_mapping_field_name((npsoff_mapping_field)e->field));
            return false;
        }
    }
    if (e->kind == NPSOFF_EVENT_MAPPING && e->field == NPSOFF_MF_KEYS) {
        npsoff_mapping_def def;
        if (npsoff_mapping_get_def(p->env, b.mapping, &def) == NPSOFF_OK && def.key_axis == NPSOFF_KEY_NONE) {
            snprintf(why, nwhy, "mapping '%s' gives matrices: it has no key poses to set", e->target);
            return false;
        }
    }
    return true;
}

static void add_error(npsoff_script_errors *errs, uint32_t line, const char *msg) {
    errs->total++;
    if (errs->n >= NPSOFF_SCRIPT_MAX_ERRORS) return;
    npsoff_script_error *e = &errs->items[errs->n++];
    size_t n = strlen(msg);
    if (n >= sizeof e->message) n = sizeof e->message - 1;
    e->line = line;
    memcpy(e->message, msg, n);
    e->message[n] = '\0';
}

bool npsoff_player_check(const npsoff_player *p, npsoff_script_errors *errs) {
    size_t before = errs->total;
    const npsoff_script *s = p->script;
    char why[512];
    if (s->nobjects != p->nobjects) {
        snprintf(why, sizeof why, "the script drives %zu object%s, but %zu %s given", s->nobjects,
                 s->nobjects == 1 ? "" : "s", p->nobjects, p->nobjects == 1 ? "is" : "are");
        add_error(errs, s->nobjects ? s->objects[0].line : 0, why);
    }
    for (size_t i = 0; i < s->nobjects && i < p->nobjects; i++)
        if (strcmp(s->objects[i].label, p->objects[i].label) != 0) {
            snprintf(why, sizeof why,
                     "object %zu is '%s' in the script, but '%s' here (give the files in the order "
                     "the drive loaded them)",
                     i + 1, s->objects[i].label, p->objects[i].label);
            add_error(errs, s->objects[i].line, why);
        }
    for (size_t i = 0; i < s->nevents; i++) {
        const npsoff_script_event *e = &s->events[i];
        if (!npsoff_player_check_event(p, e, why, sizeof why)) add_error(errs, e->line, why);
    }
    return errs->total == before;
}

/* ---- playing ---- */

static npsoff_status apply_force(npsoff_env *env, npsoff_force_id f, const npsoff_script_event *e) {
    const double *v = e->v;
    switch ((npsoff_force_field)e->field) {
    case NPSOFF_FF_MAGNITUDE: return npsoff_force_set_magnitude(env, f, v[0]);
    case NPSOFF_FF_MAGNITUDE_RANGE: return npsoff_force_set_magnitude_range(env, f, v[0], v[1]);
    case NPSOFF_FF_ORIGIN: return npsoff_force_set_origin(env, f, v);
    case NPSOFF_FF_ORIGIN_RANGE: return npsoff_force_set_origin_range(env, f, v, v + 3);
    case NPSOFF_FF_DIRECTION: return npsoff_force_set_direction(env, f, v);
    case NPSOFF_FF_ASLEEP: return v[0] != 0 ? npsoff_force_suspend(env, f) : npsoff_force_wake(env, f);
    case NPSOFF_FF_TYPE:
        return npsoff_force_set_type(env, f, v[0] != 0 ? NPSOFF_DEFORMING : NPSOFF_NON_DEFORMING);
    default: return rt_fail(NPSOFF_ERR_ARGUMENT, "force event field %d: no such field", e->field);
    }
}

static npsoff_status apply_mapping(npsoff_env *env, npsoff_mapping_id m, const npsoff_script_event *e) {
    npsoff_mapping_def def;
    npsoff_status st = npsoff_mapping_get_def(env, m, &def);
    if (st != NPSOFF_OK) return st;
    double *mats[4] = {def.rot_to_force_origin, def.rot_to_force_vector, def.trans_to_force_origin,
                       def.trans_to_force_vector};
    if (e->field == NPSOFF_MF_KEYS) {
        def.key_axis = e->key_axis;
        def.keys = e->keys;
        def.nkeys = e->nkeys;
    } else if (e->field >= 0 && e->field < 4) {
        memcpy(mats[e->field], e->v, 9 * sizeof(double));
    }
    return npsoff_mapping_set_def(env, m, &def);
}

static npsoff_status apply_grab(npsoff_player *p, size_t o, const npsoff_script_event *e) {
    npsoff_player_grab *g = &p->grabs[o];
    if (e->kind == NPSOFF_EVENT_RELEASE) {
        if (!g->active) return NPSOFF_OK;
        g->active = false;
        npsoff_force_id f = g->force;
        g->force = NPSOFF_NULL_FORCE;
        return npsoff_object_remove_force(p->env, f);
    }
    if (e->kind == NPSOFF_EVENT_DRAG) {
        if (g->active) memcpy(g->target, e->v, sizeof g->target);
        return NPSOFF_OK;
    }
    npsoff_object_id id = p->objects[o].id;
    if (!g->active || !npsoff_force_valid(p->env, g->force)) {
        npsoff_force_def def = npsoff_force_default_def();
        npsoff_status st = npsoff_object_add_force(p->env, id, &def, &g->force);
        if (st != NPSOFF_OK) return st;
    }
    g->active = true;
    g->object = id;
    memcpy(g->point, e->v, sizeof g->point);
    memcpy(g->target, e->v + 3, sizeof g->target);
    g->stiffness = e->v[6];
    g->damping = e->v[7];
    return npsoff_force_set_origin(p->env, g->force, g->point);
}

static npsoff_status apply(npsoff_player *p, npsoff_script_event *e) {
    char why[512];
    bound b;
    if (!bind(p, e, &b, why, sizeof why)) return rt_fail(NPSOFF_ERR_NOT_FOUND, "%s", why);
    npsoff_env *env = p->env;
    npsoff_object_id id = e->kind == NPSOFF_EVENT_EXPLODE ? NPSOFF_NULL_OBJECT : p->objects[b.obj].id;
    switch (e->kind) {
    case NPSOFF_EVENT_CONTROL:
        return npsoff_control_set_pose(env, b.control, e->field & NPSOFF_CONTROL_TRANSLATION ? e->v : NULL,
                                       e->field & NPSOFF_CONTROL_ROTATION ? e->v + 3 : NULL, &e->clamped);
    case NPSOFF_EVENT_EXPLODE: {
        npsoff_explosion_def def = npsoff_explosion_default_def();
        memcpy(def.origin, e->v, sizeof def.origin);
        def.magnitude = e->v[3];
        if (e->v[4] > 0) def.duration = e->v[4];
        def.shard_max_edge = e->v[5];
        return npsoff_env_explode(env, &def, &e->report);
    }
    case NPSOFF_EVENT_FORCE: return apply_force(env, b.force, e);
    case NPSOFF_EVENT_MASS: return npsoff_object_set_mass(env, id, e->v[0], e->v + 1);
    case NPSOFF_EVENT_INERTIA: {
        const double *v = e->v;
        const double in[3][3] = {{v[0], v[3], v[4]}, {v[3], v[1], v[5]}, {v[4], v[5], v[2]}};
        return npsoff_object_set_inertia(env, id, in);
    }
    case NPSOFF_EVENT_ELASTICITY: return npsoff_object_set_elasticity(env, id, e->v[0]);
    case NPSOFF_EVENT_MAPPING: return apply_mapping(env, b.mapping, e);
    case NPSOFF_EVENT_SET: return npsoff_object_set(env, id, (npsoff_object_param)e->field, e->v);
    case NPSOFF_EVENT_SUSPEND: return npsoff_object_suspend(env, id);
    case NPSOFF_EVENT_WAKE: return npsoff_object_wake(env, id);
    case NPSOFF_EVENT_GRAB:
    case NPSOFF_EVENT_DRAG:
    case NPSOFF_EVENT_RELEASE: return apply_grab(p, b.obj, e);
    default: return rt_fail(NPSOFF_ERR_ARGUMENT, "event kind %d: no such kind", (int)e->kind);
    }
}

npsoff_status npsoff_player_apply_due(npsoff_player *p, uint64_t step) {
    npsoff_script *s = p->script;
    while (p->next < s->nevents && s->events[p->next].step <= step) {
        npsoff_script_event *e = &s->events[p->next];
        npsoff_status st = apply(p, e);
        if (st != NPSOFF_OK) return st;
        e->played = true;
        p->next++;
    }
    return NPSOFF_OK;
}

/* The spring of a grab for the state as it stands: F = k (target - p) - c v_p at the grabbed
 * point p (world), v_p its velocity, turned into the object's frame for its force. */
static npsoff_status pull(npsoff_player *p, npsoff_player_grab *g) {
    double m[16], com[3], v[3], w[3];
    npsoff_status st = npsoff_object_matrix(p->env, g->object, m);
    if (st == NPSOFF_OK) st = npsoff_object_get(p->env, g->object, NPSOFF_WORLD_CENTER_OF_MASS, com);
    if (st == NPSOFF_OK) st = npsoff_object_get(p->env, g->object, NPSOFF_WORLD_LINEAR_VELOCITY, v);
    if (st == NPSOFF_OK) st = npsoff_object_get(p->env, g->object, NPSOFF_ANGULAR_VELOCITY, w);
    if (st != NPSOFF_OK) return st;
    double pw[3], ww[3];
    for (int i = 0; i < 3; i++) {
        pw[i] = m[i] * g->point[0] + m[4 + i] * g->point[1] + m[8 + i] * g->point[2] + m[12 + i];
        ww[i] = m[i] * w[0] + m[4 + i] * w[1] + m[8 + i] * w[2];
    }
    double r[3] = {pw[0] - com[0], pw[1] - com[1], pw[2] - com[2]};
    double vp[3] = {v[0] + ww[1] * r[2] - ww[2] * r[1], v[1] + ww[2] * r[0] - ww[0] * r[2],
                    v[2] + ww[0] * r[1] - ww[1] * r[0]};
    double fw[3], fo[3];
    for (int i = 0; i < 3; i++)
        fw[i] = g->stiffness * (g->target[i] - pw[i]) - g->damping * vp[i];
    for (int i = 0; i < 3; i++) /* R^T F: the columns of R are the object's axes */
        fo[i] = m[4 * i] * fw[0] + m[4 * i + 1] * fw[1] + m[4 * i + 2] * fw[2];
    double big = fmax(fabs(fo[0]), fmax(fabs(fo[1]), fabs(fo[2])));
    if (!(big > 0) || !isfinite(big)) return npsoff_force_set_magnitude(p->env, g->force, 0);
    double s[3] = {fo[0] / big, fo[1] / big, fo[2] / big};
    double n = big * sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    st = npsoff_force_set_direction(p->env, g->force, s);
    if (st == NPSOFF_OK) st = npsoff_force_set_magnitude(p->env, g->force, n);
    return st;
}

npsoff_status npsoff_player_step(npsoff_player *p) {
    npsoff_status st = npsoff_player_apply_due(p, p->step);
    if (st != NPSOFF_OK) return st;
    for (size_t i = 0; i < p->nobjects; i++)
        if (p->grabs[i].active && (st = pull(p, &p->grabs[i])) != NPSOFF_OK) return st;
    st = npsoff_env_step(p->env, p->script->dt);
    if (st == NPSOFF_OK) p->step++;
    return st;
}

/* ---- the events in a run's JSON document ---- */

static void jvec(npsoff_sink k, const double *v, size_t n) {
    npsoff_sink_puts(k, "[");
    for (size_t i = 0; i < n; i++) {
        if (i) npsoff_sink_puts(k, ",");
        npsoff_sink_number(k, v[i]);
    }
    npsoff_sink_puts(k, "]");
}

void npsoff_script_events_json(const npsoff_script *s, const npsoff_clock *clock, npsoff_sink k) {
    npsoff_sink_puts(k, ",\n\"events\":[");
    static const unsigned counts[NPSOFF_FF_COUNT] = {1, 2, 3, 6, 3, 1, 1};
    for (size_t i = 0; i < s->nevents; i++) {
        const npsoff_script_event *e = &s->events[i];
        npsoff_sink_puts(k, i ? ",\n{\"t\":" : "\n{\"t\":");
        npsoff_sink_time(k, clock, e->step);
        npsoff_sink_puts(k, ",\"type\":");
        npsoff_sink_string(k, npsoff_script_kind_name(e->kind));
        if (e->target) {
            npsoff_sink_puts(k, ",\"target\":");
            npsoff_sink_string(k, e->target);
        }
        switch (e->kind) {
        case NPSOFF_EVENT_CONTROL:
            if (e->field & NPSOFF_CONTROL_TRANSLATION)
                npsoff_sink_puts(k, ",\"translation\":"), jvec(k, e->v, 3);
            if (e->field & NPSOFF_CONTROL_ROTATION)
                npsoff_sink_puts(k, ",\"rotation\":"), jvec(k, e->v + 3, 3);
            npsoff_sink_puts(k, e->clamped ? ",\"clamped\":true" : ",\"clamped\":false");
            break;
        case NPSOFF_EVENT_EXPLODE: {
            const npsoff_explosion_report *r = &e->report;
            char buf[200];
            npsoff_sink_puts(k, ",\"origin\":");
            jvec(k, e->v, 3);
            npsoff_sink_puts(k, ",\"magnitude\":");
            npsoff_sink_number(k, e->v[3]);
            snprintf(
                buf, sizeof buf,
                ",\"fired\":%s,\"broke\":%zu,\"bent\":%zu,\"pushed\":%zu,\"refused\":%zu,\"shards_made\":%zu,"
                "\"shards_pushed\":%zu",
                e->played ? "true" : "false", r->broke, r->bent, r->pushed, r->refused, r->shards_made,
                r->shards_pushed);
            npsoff_sink_puts(k, buf);
            break;
        }
        case NPSOFF_EVENT_FORCE:
            npsoff_sink_puts(k, ",\"field\":");
            npsoff_sink_string(k, npsoff_script_force_field_name((npsoff_force_field)e->field));
            npsoff_sink_puts(k, ",\"value\":");
            if (e->field == NPSOFF_FF_ASLEEP)
                npsoff_sink_string(k, e->v[0] != 0 ? "yes" : "no");
            else if (e->field == NPSOFF_FF_TYPE)
                npsoff_sink_string(k, e->v[0] != 0 ? "deforming" : "non-deforming");
            else
                jvec(k, e->v, (unsigned)e->field < NPSOFF_FF_COUNT ? counts[e->field] : 0);
            break;
        case NPSOFF_EVENT_MAPPING:
            npsoff_sink_puts(k, ",\"field\":");
            npsoff_sink_string(k, npsoff_script_mapping_field_name((npsoff_mapping_field)e->field));
            if (e->field != NPSOFF_MF_KEYS) {
                npsoff_sink_puts(k, ",\"value\":");
                jvec(k, e->v, 9);
            } else {
                npsoff_sink_puts(k, ",\"keys\":[");
                for (uint32_t j = 0; j < e->nkeys; j++) {
                    double v[7] = {e->keys[j].value};
                    memcpy(v + 1, e->keys[j].origin, sizeof e->keys[j].origin);
                    memcpy(v + 4, e->keys[j].vector, sizeof e->keys[j].vector);
                    if (j) npsoff_sink_puts(k, ",");
                    jvec(k, v, 7);
                }
                npsoff_sink_puts(k, "]");
            }
            break;
        case NPSOFF_EVENT_SET:
            npsoff_sink_puts(k, ",\"field\":");
            npsoff_sink_string(k, npsoff_script_param_name((npsoff_object_param)e->field));
            npsoff_sink_puts(k, ",\"value\":");
            jvec(k, e->v, 3);
            break;
        case NPSOFF_EVENT_MASS: npsoff_sink_puts(k, ",\"value\":"), jvec(k, e->v, 4); break;
        case NPSOFF_EVENT_INERTIA: npsoff_sink_puts(k, ",\"value\":"), jvec(k, e->v, 6); break;
        case NPSOFF_EVENT_ELASTICITY: npsoff_sink_puts(k, ",\"value\":"), jvec(k, e->v, 1); break;
        case NPSOFF_EVENT_GRAB: npsoff_sink_puts(k, ",\"value\":"), jvec(k, e->v, 8); break;
        case NPSOFF_EVENT_DRAG: npsoff_sink_puts(k, ",\"value\":"), jvec(k, e->v, 3); break;
        default: break;
        }
        npsoff_sink_puts(k, "}");
    }
    npsoff_sink_puts(k, "]");
}
