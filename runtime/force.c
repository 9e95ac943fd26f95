/* force.c - local forces (on one object, in its frame) and global forces (on every object, in
 * the world frame): their slots and handles, validation, and every parameter.  A change to a
 * local force marks its object dirty; the step sums dirty objects again (step.c, rt_resum), so
 * the steady-state step never walks a force list.  A change to a global force marks the
 * environment's sums stale. */
#include <math.h>
#include <string.h>

#include "../common/alloc.h"
#include "rt_internal.h"

char *rt_strdup(const char *s, npsoff_status *status) {
    *status = NPSOFF_OK;
    if (!s) return NULL;
    size_t n = strlen(s) + 1;
    char *c = common_malloc(n);
    if (!c) {
        *status = rt_nomem("copying a name");
        return NULL;
    }
    memcpy(c, s, n);
    return c;
}

static bool no_nan3(const double v[3]) { return !isnan(v[0]) && !isnan(v[1]) && !isnan(v[2]); }

static bool ordered3(const double lo[3], const double hi[3]) {
    return no_nan3(lo) && no_nan3(hi) && lo[0] <= hi[0] && lo[1] <= hi[1] && lo[2] <= hi[2];
}

static bool ordered(double lo, double hi) { return !isnan(lo) && !isnan(hi) && lo <= hi; }

static bool same3(const double a[3], const double b[3]) {
    return a[0] == b[0] && a[1] == b[1] && a[2] == b[2];
}

/* A direction must be finite and not zero; any length will do. */
static bool direction_ok(const double d[3]) { return rt_finite3(d) && (d[0] != 0 || d[1] != 0 || d[2] != 0); }

/* d / |d|, scaled by the largest component first so that no length overflows or underflows;
 * a unit axis comes back bit for bit. */
static void unit(const double d[3], double u[3]) {
    double m = fmax(fabs(d[0]), fmax(fabs(d[1]), fabs(d[2])));
    double s[3] = {d[0] / m, d[1] / m, d[2] / m};
    double n = sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    for (int k = 0; k < 3; k++)
        u[k] = s[k] / n;
}

/* ---- local forces ---- */

npsoff_force_def npsoff_force_default_def(void) {
    npsoff_force_def d;
    memset(&d, 0, sizeof d);
    d.type = NPSOFF_NON_DEFORMING;
    for (int k = 0; k < 3; k++) {
        d.origin_low[k] = -INFINITY;
        d.origin_high[k] = INFINITY;
    }
    d.direction[0] = 1;
    d.magnitude_low = -INFINITY;
    d.magnitude_high = INFINITY;
    d.duration = npsoff_default.force_duration;
    return d;
}

/* The refusals every setter shares with the definition's check. */
static npsoff_status bad_type(int type) {
    return rt_fail(NPSOFF_ERR_ARGUMENT, "force type %d: not NPSOFF_NON_DEFORMING (0) or NPSOFF_DEFORMING (1)",
                   type);
}

static npsoff_status need_origin(const double o[3]) {
    if (rt_finite3(o)) return NPSOFF_OK;
    char b[RT_FMT3];
    rt_fmt3(b, sizeof b, o);
    return rt_fail(NPSOFF_ERR_ARGUMENT, "force origin %s m: must be finite", b);
}

static npsoff_status need_origin_range(const double lo[3], const double hi[3]) {
    if (ordered3(lo, hi)) return NPSOFF_OK;
    char a[RT_FMT3], b[RT_FMT3];
    rt_fmt3(a, sizeof a, lo);
    rt_fmt3(b, sizeof b, hi);
    return rt_fail(NPSOFF_ERR_ARGUMENT,
                   "force origin range %s to %s m: a lower corner above the upper, or NaN", a, b);
}

static npsoff_status need_direction(const char *what, const double d[3]) {
    if (direction_ok(d)) return NPSOFF_OK;
    char b[RT_FMT3];
    rt_fmt3(b, sizeof b, d);
    return rt_fail(NPSOFF_ERR_ARGUMENT, "%s direction %s: must be finite and not zero", what, b);
}

static npsoff_status need_magnitude(double m) {
    if (isfinite(m)) return NPSOFF_OK;
    return rt_fail(NPSOFF_ERR_ARGUMENT, "force magnitude %g N: must be finite", m);
}

static npsoff_status need_magnitude_range(double lo, double hi) {
    if (ordered(lo, hi)) return NPSOFF_OK;
    return rt_fail(NPSOFF_ERR_ARGUMENT, "force magnitude range %g to %g N: lower above upper, or NaN", lo,
                   hi);
}

npsoff_status rt_check_force_def(const npsoff_force_def *d) {
    npsoff_status st;
    if (d->type != NPSOFF_NON_DEFORMING && d->type != NPSOFF_DEFORMING) return bad_type((int)d->type);
    if ((st = need_origin(d->origin)) != NPSOFF_OK ||
        (st = need_origin_range(d->origin_low, d->origin_high)) != NPSOFF_OK ||
        (st = need_direction("force", d->direction)) != NPSOFF_OK ||
        (st = need_magnitude(d->magnitude)) != NPSOFF_OK ||
        (st = need_magnitude_range(d->magnitude_low, d->magnitude_high)) != NPSOFF_OK)
        return st;
    if (!isfinite(d->duration) || !(d->duration > 0))
        return rt_fail(NPSOFF_ERR_ARGUMENT, "force duration %g s: must be positive and finite", d->duration);
    return NPSOFF_OK;
}

/* One array of the forces to n slots; false (it is as it was) when that fails. */
static bool grow_array(void **p, size_t n, size_t size) {
    if (n > SIZE_MAX / size) return false;
    void *q = common_realloc(*p, n * size);
    if (!q) return false;
    common_advise_huge(q, n * size);
    *p = q;
    return true;
}

/* The four arrays grow together (doubling); force_capacity is raised once all four have.  One
 * that grew while a later one failed keeps its room, which the next attempt finds again. */
npsoff_status rt_reserve_forces(npsoff_env *env, size_t more) {
    if (more > (size_t)UINT32_MAX - 1 - env->nforce_slots)
        return rt_fail(NPSOFF_ERR_LIMIT, "%zu more local forces: an environment holds at most %u", more,
                       UINT32_MAX - 1);
    size_t need = env->nforce_slots + more;
    if (need <= env->force_capacity) return NPSOFF_OK;
    size_t cap = env->force_capacity ? env->force_capacity : 16;
    while (cap < need) {
        if (cap > SIZE_MAX / 2) return rt_nomem("for the local forces");
        cap *= 2;
    }
    if (!grow_array((void **)&env->forces, cap, sizeof *env->forces) ||
        !grow_array((void **)&env->force_magnitude, cap, sizeof *env->force_magnitude) ||
        !grow_array((void **)&env->force_shape, cap, sizeof *env->force_shape) ||
        !grow_array((void **)&env->force_cold, cap, sizeof *env->force_cold))
        return rt_nomem("for the local forces");
    env->force_capacity = cap;
    return NPSOFF_OK;
}

/* The slot of a live force, or RT_NONE for a stale or null handle. */
static uint32_t force_slot(const npsoff_env *env, npsoff_force_id id) {
    if (!env || id.index1 == 0 || id.index1 > env->nforce_slots) return RT_NONE;
    const rt_force *f = &env->forces[id.index1 - 1];
    if (!(f->flags & RT_F_LIVE) || f->generation != id.generation) return RT_NONE;
    return id.index1 - 1;
}

static npsoff_force_id force_id(const npsoff_env *env, uint32_t slot) {
    return (npsoff_force_id){slot + 1, env->forces[slot].generation};
}

/* Whether the magnitude range can change a (finite) magnitude: the re-sum of the others need
 * not read it. */
static bool clamped(const rt_force_cold *c) {
    return c->magnitude_low != -INFINITY || c->magnitude_high != INFINITY;
}

/* The origin a force applies when no mapping moves it, kept with the values it comes from. */
static void clamp_origin(npsoff_env *env, uint32_t slot) {
    const rt_force_cold *c = &env->force_cold[slot];
    double *at = env->force_shape[slot].origin;
    for (int k = 0; k < 3; k++)
        at[k] = rt_clamp(c->origin[k], c->origin_low[k], c->origin_high[k]);
}

npsoff_force_id rt_force_insert(npsoff_env *env, uint32_t object, const npsoff_force_def *def, bool copy_name,
                                char *name_copy) {
    uint32_t slot;
    if (env->free_force != RT_NONE) {
        slot = env->free_force;
        env->free_force = env->forces[slot].object;
    } else {
        slot = (uint32_t)env->nforce_slots++;
        env->forces[slot].generation = 1;
    }
    rt_force *f = &env->forces[slot];
    rt_force_cold *c = &env->force_cold[slot];
    rt_force_shape *sh = &env->force_shape[slot];
    f->flags = RT_F_LIVE | (def->asleep ? RT_F_ASLEEP : 0u) |
               (def->type == NPSOFF_DEFORMING ? RT_F_DEFORMING : 0u) | (copy_name ? RT_F_NAME_OWNED : 0u);
    f->object = object;
    env->force_magnitude[slot] = def->magnitude;
    unit(def->direction, sh->unit);
    c->name = copy_name ? name_copy : def->name;
    memcpy(c->origin, def->origin, sizeof c->origin);
    memcpy(c->origin_low, def->origin_low, sizeof c->origin_low);
    memcpy(c->origin_high, def->origin_high, sizeof c->origin_high);
    memcpy(c->direction, def->direction, sizeof c->direction);
    c->magnitude_low = def->magnitude_low;
    c->magnitude_high = def->magnitude_high;
    if (clamped(c)) f->flags |= RT_F_CLAMPED;
    c->duration = def->duration;
    c->map_head = c->map_tail = RT_NONE;
    c->nkeyed = 0;
    memset(c->map_origin, 0, sizeof c->map_origin);
    memset(c->map_vector, 0, sizeof c->map_vector);
    clamp_origin(env, slot);
    rt_object *o = &env->objects[object];
    c->prev = o->force_tail;
    f->next = RT_NONE;
    if (o->force_tail != RT_NONE)
        env->forces[o->force_tail].next = slot;
    else
        o->force_head = slot;
    o->force_tail = slot;
    o->nforces++;
    env->nforces++;
    if (!def->asleep) env->nawake_forces++;
    rt_mark_dirty(env, object);
    return force_id(env, slot);
}

void rt_force_release(npsoff_env *env, uint32_t slot) {
    rt_force *f = &env->forces[slot];
    rt_force_cold *c = &env->force_cold[slot];
    if (f->flags & RT_F_MAPPED) rt_force_unmap(env, slot);
    rt_object *o = &env->objects[f->object];
    if (c->prev != RT_NONE)
        env->forces[c->prev].next = f->next;
    else
        o->force_head = f->next;
    if (f->next != RT_NONE)
        env->force_cold[f->next].prev = c->prev;
    else
        o->force_tail = c->prev;
    o->nforces--;
    env->nforces--;
    if (!(f->flags & RT_F_ASLEEP)) env->nawake_forces--;
    if (f->flags & RT_F_NAME_OWNED) common_free((void *)c->name);
    rt_mark_dirty(env, f->object);
    f->flags = 0;
    c->name = NULL;
    if (++f->generation != 0) {
        f->object = env->free_force;
        env->free_force = slot;
    }
}

npsoff_status npsoff_object_add_force(npsoff_env *env, npsoff_object_id obj, const npsoff_force_def *def,
                                      npsoff_force_id *out) {
    if (out) *out = NPSOFF_NULL_FORCE;
    rt_object *o = rt_object_get(env, obj);
    if (!o) return rt_stale("object");
    if (!def) return rt_null("the force's definition");
    npsoff_status st = rt_check_force_def(def);
    if (st != NPSOFF_OK) return st;
    if ((st = rt_reserve_forces(env, 1)) != NPSOFF_OK) return st;
    char *name = NULL;
    if (def->name && !(name = rt_strdup(def->name, &st))) return st;
    npsoff_force_id id = rt_force_insert(env, obj.index1 - 1, def, true, name);
    if (out) *out = id;
    return NPSOFF_OK;
}

npsoff_status npsoff_object_remove_force(npsoff_env *env, npsoff_force_id force) {
    uint32_t s = force_slot(env, force);
    if (s == RT_NONE) return rt_stale("force");
    rt_force_release(env, s);
    return NPSOFF_OK;
}

bool npsoff_force_valid(const npsoff_env *env, npsoff_force_id force) {
    return force_slot(env, force) != RT_NONE;
}

npsoff_force_id npsoff_object_next_force(const npsoff_env *env, npsoff_object_id obj, npsoff_force_id prev) {
    const rt_object *o = rt_object_get(env, obj);
    if (!o) return NPSOFF_NULL_FORCE;
    uint32_t slot;
    if (npsoff_force_is_null(prev)) {
        slot = o->force_head;
    } else {
        uint32_t s = force_slot(env, prev);
        if (s == RT_NONE || env->forces[s].object != obj.index1 - 1) return NPSOFF_NULL_FORCE;
        slot = env->forces[s].next;
    }
    return slot == RT_NONE ? NPSOFF_NULL_FORCE : force_id(env, slot);
}

npsoff_force_id npsoff_object_find_force(const npsoff_env *env, npsoff_object_id obj, const char *name) {
    const rt_object *o = rt_object_get(env, obj);
    if (!o || !name) return NPSOFF_NULL_FORCE;
    for (uint32_t s = o->force_head; s != RT_NONE; s = env->forces[s].next)
        if (env->force_cold[s].name && strcmp(env->force_cold[s].name, name) == 0) return force_id(env, s);
    return NPSOFF_NULL_FORCE;
}

npsoff_object_id npsoff_force_object(const npsoff_env *env, npsoff_force_id force) {
    uint32_t s = force_slot(env, force);
    if (s == RT_NONE) return NPSOFF_NULL_OBJECT;
    uint32_t object = env->forces[s].object;
    return (npsoff_object_id){object + 1, env->objects[object].generation};
}

const char *npsoff_force_name(const npsoff_env *env, npsoff_force_id force) {
    uint32_t s = force_slot(env, force);
    if (s == RT_NONE) return NULL;
    return env->force_cold[s].name ? env->force_cold[s].name : "";
}

npsoff_status npsoff_force_get_def(const npsoff_env *env, npsoff_force_id force, npsoff_force_def *out) {
    uint32_t s = force_slot(env, force);
    if (s == RT_NONE) return rt_stale("force");
    if (!out) return rt_null("the out-definition");
    const rt_force *f = &env->forces[s];
    const rt_force_cold *c = &env->force_cold[s];
    memset(out, 0, sizeof *out);
    out->name = c->name;
    out->type = f->flags & RT_F_DEFORMING ? NPSOFF_DEFORMING : NPSOFF_NON_DEFORMING;
    memcpy(out->origin, c->origin, sizeof out->origin);
    memcpy(out->origin_low, c->origin_low, sizeof out->origin_low);
    memcpy(out->origin_high, c->origin_high, sizeof out->origin_high);
    memcpy(out->direction, c->direction, sizeof out->direction);
    out->magnitude = env->force_magnitude[s];
    out->magnitude_low = c->magnitude_low;
    out->magnitude_high = c->magnitude_high;
    out->duration = c->duration;
    out->asleep = (f->flags & RT_F_ASLEEP) != 0;
    return NPSOFF_OK;
}

/* Every setter checks the handle and only the values it changes (the rest were checked when
 * they were set), stores them (and what the re-sum derives from them) and marks the object
 * dirty: a throttle that moves every force every frame pays for one field, not for the whole
 * definition.  The flag is tested here so that the call (another file's) is made once for an
 * object's forces, not once for each. */
static npsoff_status force_changed(npsoff_env *env, uint32_t slot) {
    uint32_t object = env->forces[slot].object;
    if (!(env->objects[object].flags & RT_DIRTY)) rt_mark_dirty(env, object);
    return NPSOFF_OK;
}

npsoff_status npsoff_force_set_origin(npsoff_env *env, npsoff_force_id force, const double origin[3]) {
    uint32_t s = force_slot(env, force);
    if (s == RT_NONE) return rt_stale("force");
    if (!origin) return rt_null("the origin");
    npsoff_status st = need_origin(origin);
    if (st != NPSOFF_OK) return st;
    memcpy(env->force_cold[s].origin, origin, sizeof env->force_cold[s].origin);
    clamp_origin(env, s);
    return force_changed(env, s);
}

npsoff_status npsoff_force_set_origin_range(npsoff_env *env, npsoff_force_id force, const double low[3],
                                            const double high[3]) {
    uint32_t s = force_slot(env, force);
    if (s == RT_NONE) return rt_stale("force");
    if (!low || !high) return rt_null(!low ? "the low corner" : "the high corner");
    npsoff_status st = need_origin_range(low, high);
    if (st != NPSOFF_OK) return st;
    rt_force_cold *c = &env->force_cold[s];
    memcpy(c->origin_low, low, sizeof c->origin_low);
    memcpy(c->origin_high, high, sizeof c->origin_high);
    clamp_origin(env, s);
    return force_changed(env, s);
}

npsoff_status npsoff_force_set_direction(npsoff_env *env, npsoff_force_id force, const double direction[3]) {
    uint32_t s = force_slot(env, force);
    if (s == RT_NONE) return rt_stale("force");
    if (!direction) return rt_null("the direction");
    npsoff_status st = need_direction("force", direction);
    if (st != NPSOFF_OK) return st;
    memcpy(env->force_cold[s].direction, direction, sizeof env->force_cold[s].direction);
    unit(direction, env->force_shape[s].unit);
    return force_changed(env, s);
}

npsoff_status npsoff_force_set_magnitude(npsoff_env *env, npsoff_force_id force, double magnitude) {
    uint32_t s = force_slot(env, force);
    if (s == RT_NONE) return rt_stale("force");
    if (!isfinite(magnitude)) return need_magnitude(magnitude);
    env->force_magnitude[s] = magnitude;
    return force_changed(env, s);
}

npsoff_status npsoff_force_set_magnitude_range(npsoff_env *env, npsoff_force_id force, double low,
                                               double high) {
    uint32_t s = force_slot(env, force);
    if (s == RT_NONE) return rt_stale("force");
    if (!ordered(low, high)) return need_magnitude_range(low, high);
    rt_force_cold *c = &env->force_cold[s];
    c->magnitude_low = low;
    c->magnitude_high = high;
    if (clamped(c))
        env->forces[s].flags |= RT_F_CLAMPED;
    else
        env->forces[s].flags &= ~(uint32_t)RT_F_CLAMPED;
    return force_changed(env, s);
}

npsoff_status npsoff_force_set_type(npsoff_env *env, npsoff_force_id force, npsoff_force_type type) {
    uint32_t s = force_slot(env, force);
    if (s == RT_NONE) return rt_stale("force");
    if (type != NPSOFF_NON_DEFORMING && type != NPSOFF_DEFORMING) return bad_type((int)type);
    if (type == NPSOFF_DEFORMING)
        env->forces[s].flags |= RT_F_DEFORMING;
    else
        env->forces[s].flags &= ~(uint32_t)RT_F_DEFORMING;
    return force_changed(env, s);
}

npsoff_status npsoff_force_applied(const npsoff_env *env, npsoff_force_id force, double origin[3],
                                   double vector[3]) {
    uint32_t s = force_slot(env, force);
    if (s == RT_NONE) return rt_stale("force");
    if (!origin || !vector) return rt_null(!origin ? "the out-origin" : "the out-vector");
    rt_force_applied(env, s, origin, vector);
    return NPSOFF_OK;
}

static npsoff_status force_sleep(npsoff_env *env, npsoff_force_id force, bool asleep) {
    uint32_t s = force_slot(env, force);
    if (s == RT_NONE) return rt_stale("force");
    rt_force *f = &env->forces[s];
    if (((f->flags & RT_F_ASLEEP) != 0) == asleep) return NPSOFF_OK;
    if (asleep) {
        f->flags |= RT_F_ASLEEP;
        env->nawake_forces--;
        rt_deform_forget(env, s); /* a burning force's record, if any */
    } else {
        f->flags &= ~(uint32_t)RT_F_ASLEEP;
        env->nawake_forces++;
    }
    rt_mark_dirty(env, f->object);
    return NPSOFF_OK;
}

npsoff_status npsoff_force_suspend(npsoff_env *env, npsoff_force_id force) {
    return force_sleep(env, force, true);
}

npsoff_status npsoff_force_wake(npsoff_env *env, npsoff_force_id force) {
    return force_sleep(env, force, false);
}

bool npsoff_force_asleep(const npsoff_env *env, npsoff_force_id force) {
    uint32_t s = force_slot(env, force);
    return s != RT_NONE && (env->forces[s].flags & RT_F_ASLEEP);
}

/* ---- global forces ---- */

npsoff_global_def npsoff_global_default_def(void) {
    npsoff_global_def d;
    memset(&d, 0, sizeof d);
    d.type = NPSOFF_GRAVITY;
    for (int k = 0; k < 3; k++)
        d.direction[k] = npsoff_default.global_direction[k];
    d.acceleration = npsoff_default.gravity_acceleration;
    return d;
}

/* As the language's checks (formats/npsoff.md section 9): a direction is needed whatever the
 * type, and negative gravity or drag (which would feed energy in) is refused. */
npsoff_status rt_check_global_def(const npsoff_global_def *d) {
    if (d->type != NPSOFF_GRAVITY && d->type != NPSOFF_CONSTANT && d->type != NPSOFF_DRAG)
        return rt_fail(NPSOFF_ERR_ARGUMENT, "global force type %d: not gravity (0), constant (1) or drag (2)",
                       (int)d->type);
    npsoff_status st = need_direction("global force", d->direction);
    if (st != NPSOFF_OK) return st;
    if (!isfinite(d->magnitude))
        return rt_fail(NPSOFF_ERR_ARGUMENT, "global force magnitude %g N: must be finite", d->magnitude);
    if (!isfinite(d->acceleration) || !(d->acceleration >= 0))
        return rt_fail(NPSOFF_ERR_ARGUMENT, "gravity acceleration %g m/s^2: must be finite and >= 0",
                       d->acceleration);
    if (!isfinite(d->linear_drag) || !(d->linear_drag >= 0))
        return rt_fail(NPSOFF_ERR_ARGUMENT, "linear drag %g N s/m: must be finite and >= 0", d->linear_drag);
    if (!isfinite(d->quadratic_drag) || !(d->quadratic_drag >= 0))
        return rt_fail(NPSOFF_ERR_ARGUMENT, "quadratic drag %g N s^2/m^2: must be finite and >= 0",
                       d->quadratic_drag);
    return NPSOFF_OK;
}

/* Whether two definitions are one force: the same type, the same numbers in every field that
 * type uses (formats/npsoff.md section 9), and both awake or both asleep.  Names are not
 * compared; fields the type ignores are not either (a file cannot set them). */
bool rt_global_same(const npsoff_global_def *a, const npsoff_global_def *b) {
    if (a->type != b->type || a->asleep != b->asleep) return false;
    switch (a->type) {
    case NPSOFF_GRAVITY: return a->acceleration == b->acceleration && same3(a->direction, b->direction);
    case NPSOFF_CONSTANT: return a->magnitude == b->magnitude && same3(a->direction, b->direction);
    case NPSOFF_DRAG: return a->linear_drag == b->linear_drag && a->quadratic_drag == b->quadratic_drag;
    }
    return false;
}

npsoff_status rt_reserve_globals(npsoff_env *env, size_t more) {
    if (more > (size_t)UINT32_MAX - 1 - env->nglobal_slots)
        return rt_fail(NPSOFF_ERR_LIMIT, "%zu more global forces: an environment holds at most %u", more,
                       UINT32_MAX - 1);
    return common_grow((void **)&env->globals, &env->global_capacity, env->nglobal_slots + more,
                       sizeof(rt_global)) == 0
               ? NPSOFF_OK
               : rt_nomem("for the global forces");
}

static rt_global *global_get(const npsoff_env *env, npsoff_global_id id) {
    if (!env || id.index1 == 0 || id.index1 > env->nglobal_slots) return NULL;
    rt_global *g = &env->globals[id.index1 - 1];
    if (!g->live || g->generation != id.generation) return NULL;
    return g;
}

static npsoff_global_id global_id(const npsoff_env *env, uint32_t slot) {
    return (npsoff_global_id){slot + 1, env->globals[slot].generation};
}

npsoff_global_id rt_global_insert(npsoff_env *env, const npsoff_global_def *def, char *name_copy) {
    uint32_t slot;
    if (env->free_global != RT_NONE) {
        slot = env->free_global;
        env->free_global = env->globals[slot].next;
    } else {
        slot = (uint32_t)env->nglobal_slots++;
        env->globals[slot].generation = 1;
    }
    rt_global *g = &env->globals[slot];
    g->live = 1;
    g->def = *def;
    g->def.name = name_copy;
    g->prev = env->global_tail;
    g->next = RT_NONE;
    if (env->global_tail != RT_NONE)
        env->globals[env->global_tail].next = slot;
    else
        env->global_head = slot;
    env->global_tail = slot;
    env->nglobals++;
    if (!def->asleep) env->nawake_globals++;
    env->globals_dirty = true;
    return global_id(env, slot);
}

npsoff_status npsoff_env_add_global(npsoff_env *env, const npsoff_global_def *def, npsoff_global_id *out) {
    if (out) *out = NPSOFF_NULL_GLOBAL;
    if (!env || !def) return rt_null(!env ? "the environment" : "the global force's definition");
    npsoff_status st = rt_check_global_def(def);
    if (st != NPSOFF_OK) return st;
    if ((st = rt_reserve_globals(env, 1)) != NPSOFF_OK) return st;
    char *name = NULL;
    if (def->name && !(name = rt_strdup(def->name, &st))) return st;
    npsoff_global_id id = rt_global_insert(env, def, name);
    if (out) *out = id;
    return NPSOFF_OK;
}

npsoff_status npsoff_env_remove_global(npsoff_env *env, npsoff_global_id id) {
    rt_global *g = global_get(env, id);
    if (!g) return rt_stale("global force");
    uint32_t slot = id.index1 - 1;
    if (g->prev != RT_NONE)
        env->globals[g->prev].next = g->next;
    else
        env->global_head = g->next;
    if (g->next != RT_NONE)
        env->globals[g->next].prev = g->prev;
    else
        env->global_tail = g->prev;
    env->nglobals--;
    if (!g->def.asleep) env->nawake_globals--;
    common_free((void *)g->def.name);
    g->def.name = NULL;
    g->live = 0;
    env->globals_dirty = true;
    if (++g->generation != 0) {
        g->next = env->free_global;
        env->free_global = slot;
    }
    return NPSOFF_OK;
}

bool npsoff_global_valid(const npsoff_env *env, npsoff_global_id id) { return global_get(env, id) != NULL; }

npsoff_global_id npsoff_env_next_global(const npsoff_env *env, npsoff_global_id prev) {
    if (!env) return NPSOFF_NULL_GLOBAL;
    uint32_t slot;
    if (npsoff_global_is_null(prev)) {
        slot = env->global_head;
    } else {
        const rt_global *g = global_get(env, prev);
        if (!g) return NPSOFF_NULL_GLOBAL;
        slot = g->next;
    }
    return slot == RT_NONE ? NPSOFF_NULL_GLOBAL : global_id(env, slot);
}

npsoff_global_id npsoff_env_find_global(const npsoff_env *env, const char *name) {
    if (!env || !name) return NPSOFF_NULL_GLOBAL;
    for (uint32_t s = env->global_head; s != RT_NONE; s = env->globals[s].next)
        if (env->globals[s].def.name && strcmp(env->globals[s].def.name, name) == 0) return global_id(env, s);
    return NPSOFF_NULL_GLOBAL;
}

const char *npsoff_global_name(const npsoff_env *env, npsoff_global_id id) {
    const rt_global *g = global_get(env, id);
    if (!g) return NULL;
    return g->def.name ? g->def.name : "";
}

npsoff_status npsoff_global_get_def(const npsoff_env *env, npsoff_global_id id, npsoff_global_def *out) {
    const rt_global *g = global_get(env, id);
    if (!g) return rt_stale("global force");
    if (!out) return rt_null("the out-definition");
    *out = g->def;
    return NPSOFF_OK;
}

npsoff_status npsoff_global_set_def(npsoff_env *env, npsoff_global_id id, const npsoff_global_def *def) {
    rt_global *g = global_get(env, id);
    if (!g) return rt_stale("global force");
    if (!def) return rt_null("the global force's definition");
    npsoff_status st = rt_check_global_def(def);
    if (st != NPSOFF_OK) return st;
    const char *name = g->def.name;
    if (g->def.asleep != def->asleep) {
        if (def->asleep)
            env->nawake_globals--;
        else
            env->nawake_globals++;
    }
    g->def = *def;
    g->def.name = name;
    env->globals_dirty = true;
    return NPSOFF_OK;
}

static npsoff_status global_sleep(npsoff_env *env, npsoff_global_id id, bool asleep) {
    rt_global *g = global_get(env, id);
    if (!g) return rt_stale("global force");
    if (g->def.asleep == asleep) return NPSOFF_OK;
    g->def.asleep = asleep;
    if (asleep)
        env->nawake_globals--;
    else
        env->nawake_globals++;
    env->globals_dirty = true;
    return NPSOFF_OK;
}

npsoff_status npsoff_global_suspend(npsoff_env *env, npsoff_global_id id) {
    return global_sleep(env, id, true);
}

npsoff_status npsoff_global_wake(npsoff_env *env, npsoff_global_id id) {
    return global_sleep(env, id, false);
}

/* The sums the kernels use, in creation order so that they are the same on every run. */
void rt_globals_sum(const npsoff_env *env, rt_globals *out) {
    memset(out, 0, sizeof *out);
    for (uint32_t s = env->global_head; s != RT_NONE; s = env->globals[s].next) {
        const npsoff_global_def *d = &env->globals[s].def;
        if (d->asleep) continue;
        double u[3];
        unit(d->direction, u);
        switch (d->type) {
        case NPSOFF_GRAVITY:
            out->gx += d->acceleration * u[0];
            out->gy += d->acceleration * u[1];
            out->gz += d->acceleration * u[2];
            break;
        case NPSOFF_CONSTANT:
            out->cx += d->magnitude * u[0];
            out->cy += d->magnitude * u[1];
            out->cz += d->magnitude * u[2];
            break;
        case NPSOFF_DRAG:
            out->k1 += d->linear_drag;
            out->k2 += d->quadratic_drag;
            break;
        }
    }
}
