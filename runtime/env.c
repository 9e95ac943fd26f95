/* env.c - the environment and its objects: creation and destruction, handles, the dense hot
 * arrays and their three runs (awake, asleep, frozen), iteration, and every object parameter.
 * Forces live in force.c, the step in step.c, the constraints in constrain.c. */
#include <float.h>
#include <math.h>
#include <string.h>
#include <unistd.h>

#include "../common/alloc.h"
#include "../common/inertia.h"
#include "rt_internal.h"
#include "single.h"

/* ---- small helpers ---- */

bool rt_finite3(const double v[3]) { return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]); }

static bool no_nan3(const double v[3]) { return !isnan(v[0]) && !isnan(v[1]) && !isnan(v[2]); }

static bool ordered3(const double lo[3], const double hi[3]) {
    return no_nan3(lo) && no_nan3(hi) && lo[0] <= hi[0] && lo[1] <= hi[1] && lo[2] <= hi[2];
}

static void copy3(double dst[3], const double src[3]) { memcpy(dst, src, 3 * sizeof(double)); }

static void hot_get3(const npsoff_env *env, int f, uint32_t d, double out[3]) {
    for (int k = 0; k < 3; k++)
        out[k] = *rt_hot(env, f + k, d);
}

static void hot_put3(npsoff_env *env, int f, uint32_t d, const double v[3]) {
    for (int k = 0; k < 3; k++)
        *rt_hot(env, f + k, d) = v[k];
}

static npsoff_object_id object_id(const npsoff_env *env, uint32_t slot) {
    return (npsoff_object_id){slot + 1, env->objects[slot].generation};
}

rt_object *rt_object_get(const npsoff_env *env, npsoff_object_id id) {
    if (!env || id.index1 == 0 || id.index1 > env->nslots) return NULL;
    rt_object *o = &env->objects[id.index1 - 1];
    if (!(o->flags & RT_LIVE) || o->generation != id.generation) return NULL;
    return o;
}

static uint32_t slot_of(const npsoff_env *env, const rt_object *o) { return (uint32_t)(o - env->objects); }

/* ---- the inertia tensor ---- */

/* A tensor checked and in its principal frame, made before anything changes. */
typedef struct rt_shape {
    double s[6]; /* xx, xy, xz, yy, yz, zz */
    double axes[4], moment[3];
} rt_shape;

/* A tensor checked by the rule the compiler uses too (common/inertia.h: symmetric to a relative
 * 1e-9, positive principal moments that satisfy the triangle inequality), its two halves
 * averaged (a tensor computed in floating point is rarely symmetric to the bit) and put in its
 * principal frame. */
static npsoff_status inertia_prepare(const double in[3][3], rt_shape *out) {
    double moments[3];
    common_inertia_verdict verdict = common_inertia_check(in, COMMON_INERTIA_TOLERANCE, moments);
    if (verdict != COMMON_INERTIA_OK) {
        char buf[RT_DETAIL_SIZE];
        common_inertia_describe(verdict, in, moments, buf, sizeof buf);
        return rt_fail(NPSOFF_ERR_ARGUMENT, "%s", buf);
    }
    double a = in[0][0], b = 0.5 * (in[0][1] + in[1][0]), c = 0.5 * (in[0][2] + in[2][0]);
    double d = in[1][1], e = 0.5 * (in[1][2] + in[2][1]), f = in[2][2];
    out->s[0] = a, out->s[1] = b, out->s[2] = c, out->s[3] = d, out->s[4] = e, out->s[5] = f;
    bool ok = rt_principal(out->s, out->axes, out->moment);
    for (int k = 0; ok && k < 3; k++)
        if (!isfinite(1 / out->moment[k])) ok = false;
    if (!ok) {
        /* The rule passed, so the moments are positive: only rounding at the edge gets here. */
        char buf[RT_DETAIL_SIZE];
        common_inertia_describe(COMMON_INERTIA_NOT_POSITIVE, in, moments, buf, sizeof buf);
        return rt_fail(NPSOFF_ERR_ARGUMENT, "%s", buf);
    }
    return NPSOFF_OK;
}

/* Gives the object a new (prepared) tensor.  The orientation and angular velocity are the
 * object frame's, so when the state exists (keep) they are read in the old principal frame
 * and put back in the new one.  The gyroscopic coefficients are written here; the resultant,
 * divided by the moments, is summed again (marked dirty). */
static void inertia_apply(npsoff_env *env, uint32_t slot, const rt_shape *sh, bool keep) {
    rt_object *o = &env->objects[slot];
    uint32_t d = o->dense;
    double q[4], w[3];
    if (keep) {
        rt_quat_get(env, d, q);
        rt_omega_get(env, d, w);
    }
    memcpy(o->inertia, sh->s, sizeof o->inertia);
    memcpy(o->axes, sh->axes, sizeof o->axes);
    memcpy(o->moment, sh->moment, sizeof o->moment);
    if (sh->axes[0] == 1 && sh->axes[1] == 0 && sh->axes[2] == 0 && sh->axes[3] == 0)
        o->flags &= ~(uint32_t)RT_TURNED;
    else
        o->flags |= RT_TURNED;
    const double *m = sh->moment;
    *rt_hot(env, RT_GX, d) = (m[1] - m[2]) / m[0];
    *rt_hot(env, RT_GY, d) = (m[2] - m[0]) / m[1];
    *rt_hot(env, RT_GZ, d) = (m[0] - m[1]) / m[2];
    if (keep) {
        rt_quat_put(env, d, q);
        rt_omega_put(env, d, w);
    }
    rt_mark_dirty(env, slot);
}

void rt_inertia_unpack(const double s[6], double out[3][3]) {
    static const int at[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}};
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            out[r][c] = s[at[r][c]];
}

/* ---- capacity ---- */

/* A lane no object uses: at rest, unit quaternion, no mass.  The kernels compute such lanes
 * (a block is one vector) but never keep what they compute there. */
static void lane_clear(npsoff_env *env, size_t d) {
    for (int f = 0; f < RT_NFIELDS; f++)
        *rt_hot(env, f, d) = 0;
    *rt_hot(env, RT_QW, d) = 1;
}

static npsoff_status grow_array(void **p, size_t *cap, size_t need, size_t size) {
    return common_grow(p, cap, need, size) == 0 ? NPSOFF_OK : rt_nomem("for the objects");
}

/* Room for `more` new objects: hot arrays, the dense map, slots, and the dirty and bounded
 * lists (sized to the live objects, so marking never allocates).  Either everything grows
 * or nothing changes. */
static npsoff_status reserve_objects(npsoff_env *env, size_t more) {
    if (more > SIZE_MAX / 2 - env->nobjects) return rt_nomem("for the objects");
    size_t need = env->nobjects + more;
    if (need > (size_t)UINT32_MAX - 1)
        return rt_fail(NPSOFF_ERR_LIMIT, "%zu objects: an environment holds at most %u", need,
                       UINT32_MAX - 1);
    if (need > env->capacity) {
        size_t cap = env->capacity ? env->capacity : 16; /* a multiple of RT_LANES */
        while (cap < need)
            cap *= 2;
        if (cap > SIZE_MAX / sizeof(double) / RT_NFIELDS - 64) return rt_nomem("for the objects");
        size_t bytes = cap * RT_NFIELDS * sizeof(double);
        void *block = common_malloc(bytes + 64);
        if (!block) return rt_nomem("for the objects");
        /* With single precision, the float32 record grows too (the state brought into the
         * doubles first: they are what is copied; all of it is rounded again at the next
         * step). */
        rt_single grown;
        memset(&grown, 0, sizeof grown);
        if (env->single) {
            npsoff_status sst = rt_single_alloc(cap, &grown);
            if (sst != NPSOFF_OK) {
                common_free(block);
                return sst;
            }
            rt_single_up(env);
        }
        uint32_t *map = common_realloc(env->dense_slot, cap * sizeof *map);
        if (!map) {
            common_free(block);
            rt_single_release(&grown);
            return rt_nomem("for the objects");
        }
        env->dense_slot = map;
        common_advise_huge(block, bytes);
        double *hot = (double *)(((uintptr_t)block + 63) & ~(uintptr_t)63);
        /* The blocks keep their layout: the used ones are copied whole. */
        size_t used = (env->nobjects + RT_LANES - 1) / RT_LANES * RT_LANES;
        if (used) memcpy(hot, env->hot, used * RT_NFIELDS * sizeof(double));
        common_free(env->hot_block);
        env->hot_block = block;
        env->hot = hot;
        env->capacity = cap;
        if (env->single) {
            rt_single_release(env->single);
            *env->single = grown;
        }
        for (size_t d = env->nobjects; d < cap; d++)
            lane_clear(env, d);
    }
    /* Slots: as if none were free (a free one is then merely spare).  grow_array says what
     * failed. */
    npsoff_status st =
        grow_array((void **)&env->objects, &env->slot_capacity, env->nslots + more, sizeof(rt_object));
    if (st != NPSOFF_OK) return st;
    if (need > env->list_capacity) {
        size_t cap = env->list_capacity, cap2 = env->list_capacity;
        if ((st = grow_array((void **)&env->dirty, &cap, need, sizeof(uint32_t))) != NPSOFF_OK) return st;
        if ((st = grow_array((void **)&env->bounded, &cap2, need, sizeof(uint32_t))) != NPSOFF_OK) return st;
        /* Both were grown from the same capacity by the same doubling: they agree. */
        env->list_capacity = cap < cap2 ? cap : cap2;
    }
    return NPSOFF_OK;
}

/* ---- the dense runs ---- */

static void dense_swap(npsoff_env *env, size_t i, size_t j) {
    if (i == j) return;
    for (int f = 0; f < RT_NFIELDS; f++) {
        double *a = rt_hot(env, f, i), *b = rt_hot(env, f, j), t = *a;
        *a = *b;
        *b = t;
    }
    uint32_t si = env->dense_slot[i], sj = env->dense_slot[j];
    env->dense_slot[i] = sj;
    env->dense_slot[j] = si;
    env->objects[sj].dense = (uint32_t)i;
    env->objects[si].dense = (uint32_t)j;
}

static int run_of(const npsoff_env *env, size_t d) {
    return d < env->nawake ? 0 : d < env->nmoving ? 1 : d < env->nstill ? 2 : 3;
}

static int run_wanted(const rt_object *o) {
    return (o->flags & (RT_FROZEN | RT_STATIC | RT_KINEMATIC)) ? 3
           : (o->flags & RT_RESTING)                           ? 2
           : (o->flags & RT_ASLEEP)                            ? 1
                                                               : 0;
}

/* Walks the object across run boundaries one swap at a time: to leave a run upwards it
 * trades places with that run's last element and the boundary moves down past it; downwards,
 * with the first.  At most three swaps. */
void rt_place(npsoff_env *env, uint32_t slot) {
    size_t *bound[3] = {&env->nawake, &env->nmoving, &env->nstill};
    size_t d = env->objects[slot].dense;
    int cur = run_of(env, d), want = run_wanted(&env->objects[slot]);
    while (cur < want) {
        size_t last = *bound[cur] - 1;
        dense_swap(env, d, last);
        d = last;
        (*bound[cur])--;
        cur++;
    }
    while (cur > want) {
        size_t first = *bound[cur - 1];
        dense_swap(env, d, first);
        d = first;
        (*bound[cur - 1])++;
        cur--;
    }
}

/* ---- the dirty and bounded lists ---- */

void rt_mark_dirty(npsoff_env *env, uint32_t slot) {
    rt_object *o = &env->objects[slot];
    if (o->flags & RT_RESTING) rt_contact_wake(env, slot); /* a force changed: it may move */
    if (o->flags & RT_DIRTY) return;
    o->flags |= RT_DIRTY;
    o->dirty_pos = (uint32_t)env->ndirty;
    env->dirty[env->ndirty++] = slot;
}

static void unlist(uint32_t *list, size_t *n, rt_object *objects, uint32_t pos, bool dirty) {
    uint32_t moved = list[--*n];
    list[pos] = moved;
    if (dirty)
        objects[moved].dirty_pos = pos;
    else
        objects[moved].bounded_pos = pos;
}

static bool orientation_bounded(const double lo, const double hi) {
    /* A full turn or more is no constraint.  Angles converted from degrees land within
     * rounding of 2 pi, so "a full turn" allows 0.001 degree (formats/npsoff.md 7.1). */
    return hi - lo < RT_TWO_PI - 1.75e-5;
}

void rt_update_bound_flags(npsoff_env *env, uint32_t slot) {
    rt_object *o = &env->objects[slot];
    uint32_t bits = 0;
    const rt_bounds *b = o->bounds;
    if (b) {
        for (int k = 0; k < 3; k++) {
            if (b->lower[RT_B_POSITION][k] > -INFINITY || b->upper[RT_B_POSITION][k] < INFINITY)
                bits |= RT_BOUND_POSITION;
            if (orientation_bounded(b->lower[RT_B_ORIENTATION][k], b->upper[RT_B_ORIENTATION][k]))
                bits |= RT_BOUND_ORIENTATION;
            if (b->lower[RT_B_LINEAR][k] > -INFINITY || b->upper[RT_B_LINEAR][k] < INFINITY)
                bits |= RT_BOUND_LINEAR;
            if (b->lower[RT_B_ANGULAR][k] > -INFINITY || b->upper[RT_B_ANGULAR][k] < INFINITY)
                bits |= RT_BOUND_ANGULAR;
        }
    }
    o->flags = (o->flags & ~(uint32_t)RT_BOUND_ANY) | bits;
    if (bits && o->bounded_pos == RT_NONE) {
        o->bounded_pos = (uint32_t)env->nbounded;
        env->bounded[env->nbounded++] = slot;
    } else if (!bits && o->bounded_pos != RT_NONE) {
        unlist(env->bounded, &env->nbounded, env->objects, o->bounded_pos, false);
        o->bounded_pos = RT_NONE;
    }
}

/* ---- the environment ---- */

npsoff_env_def npsoff_env_default_def(void) {
    npsoff_env_def def;
    memset(&def, 0, sizeof def);
    def.integrator = NPSOFF_INTEGRATOR_RK4;
    return def;
}

static unsigned cores(void) {
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    if (n < 1) return 1;
    return n > RT_MAX_THREADS ? RT_MAX_THREADS : (unsigned)n;
}

npsoff_status npsoff_env_create(const npsoff_env_def *def, npsoff_env **out) {
    if (!out) return rt_null("the environment's out-pointer");
    *out = NULL;
    npsoff_env_def d = def ? *def : npsoff_env_default_def();
    if ((unsigned)d.integrator >= NPSOFF_INTEGRATOR_COUNT)
        return rt_fail(NPSOFF_ERR_ARGUMENT, "integrator %u: not one of rk4 (0), semi-implicit (1), paper (2)",
                       (unsigned)d.integrator);
    if (d.threads > RT_MAX_THREADS)
        return rt_fail(NPSOFF_ERR_ARGUMENT, "threads %u: at most %d (0 = one per core)", d.threads,
                       RT_MAX_THREADS);
    if (!(d.shard_max_edge >= 0)) /* NaN or negative */
        return rt_fail(NPSOFF_ERR_ARGUMENT, "shard_max_edge %g m: must be >= 0 (0 = from each object's size)",
                       d.shard_max_edge);
    npsoff_simd simd;
    npsoff_status sst = rt_simd_choose(d.simd, &simd);
    if (sst != NPSOFF_OK) return sst;
    npsoff_precision precision;
    if ((sst = rt_precision_choose(d.precision, &precision)) != NPSOFF_OK) return sst;
    npsoff_env *env = common_calloc(1, sizeof *env);
    if (!env) return rt_nomem("for the environment");
    env->integrator = d.integrator;
    env->simd = simd;
    env->shard_max_edge = d.shard_max_edge;
    env->parallel_min = d.parallel_min;
    env->free_object = env->free_force = env->free_global = RT_NONE;
    env->head = env->tail = env->global_head = env->global_tail = RT_NONE;
    env->threads = 1;
    npsoff_status st = NPSOFF_OK;
    if (precision == NPSOFF_PRECISION_SINGLE) st = rt_single_start(env);
    if (st == NPSOFF_OK && d.object_capacity) st = reserve_objects(env, d.object_capacity);
    if (st == NPSOFF_OK && d.force_capacity) st = rt_reserve_forces(env, d.force_capacity);
    unsigned threads = d.threads == 0 ? cores() : d.threads;
    if (st == NPSOFF_OK && threads > 1 && (st = rt_pool_create(threads - 1, &env->pool)) != NPSOFF_OK)
        rt_nomem("for the worker threads");
    if (st != NPSOFF_OK) {
        npsoff_env_destroy(env);
        return st;
    }
    env->threads = rt_pool_parts(env->pool);
    *out = env;
    return NPSOFF_OK;
}

static void object_release(npsoff_env *env, rt_object *o) {
    rt_controls_release(env, slot_of(env, o));
    rt_deform_object_release(env, slot_of(env, o));
    while (o->force_head != RT_NONE)
        rt_force_release(env, o->force_head);
    if (o->flags & RT_NAME_OWNED) common_free((void *)o->name);
    o->name = NULL;
    npsoff_ir_free(o->ir);
    o->ir = NULL;
    common_free(o->bounds);
    o->bounds = NULL;
}

void npsoff_env_destroy(npsoff_env *env) {
    if (!env) return;
    rt_pool_destroy(env->pool);
    for (size_t i = 0; i < env->nslots; i++)
        if (env->objects[i].flags & RT_LIVE) object_release(env, &env->objects[i]);
    for (size_t i = 0; i < env->nglobal_slots; i++)
        if (env->globals[i].live) common_free((void *)env->globals[i].def.name);
    rt_controls_free(env);
    rt_deform_free(env);
    rt_contact_free(env);
    common_free(env->globals);
    common_free(env->forces);
    common_free(env->force_magnitude);
    common_free(env->force_shape);
    common_free(env->force_cold);
    common_free(env->objects);
    common_free(env->dirty);
    common_free(env->bounded);
    common_free(env->dense_slot);
    common_free(env->hot_block);
    if (env->single) {
        rt_single_release(env->single);
        common_free(env->single);
    }
    common_free(env);
}

npsoff_status npsoff_env_set_integrator(npsoff_env *env, npsoff_integrator integrator) {
    if (!env) return rt_null("the environment");
    if ((unsigned)integrator >= NPSOFF_INTEGRATOR_COUNT)
        return rt_fail(NPSOFF_ERR_ARGUMENT, "integrator %u: not one of rk4 (0), semi-implicit (1), paper (2)",
                       (unsigned)integrator);
    env->integrator = integrator;
    return NPSOFF_OK;
}

npsoff_integrator npsoff_env_integrator(const npsoff_env *env) {
    return env ? env->integrator : NPSOFF_INTEGRATOR_RK4;
}

static const char *const integrator_names[NPSOFF_INTEGRATOR_COUNT] = {"rk4", "semi-implicit", "paper"};

const char *npsoff_integrator_name(npsoff_integrator integrator) {
    return (unsigned)integrator < NPSOFF_INTEGRATOR_COUNT ? integrator_names[integrator] : "unknown";
}

npsoff_status npsoff_integrator_parse(const char *name, npsoff_integrator *out) {
    if (!name || !out) return rt_null(!name ? "the integrator's name" : "the out-pointer");
    for (int i = 0; i < NPSOFF_INTEGRATOR_COUNT; i++)
        if (strcmp(name, integrator_names[i]) == 0) {
            *out = (npsoff_integrator)i;
            return NPSOFF_OK;
        }
    return rt_fail(NPSOFF_ERR_NOT_FOUND, "integrator '%s': not one of rk4, semi-implicit, paper", name);
}

void npsoff_env_pause(npsoff_env *env) {
    if (env) env->paused = true;
}

void npsoff_env_resume(npsoff_env *env) {
    if (env) env->paused = false;
}

bool npsoff_env_paused(const npsoff_env *env) { return env && env->paused; }

void npsoff_env_stats_get(const npsoff_env *env, npsoff_env_stats *out) {
    if (!out) return;
    memset(out, 0, sizeof *out);
    if (!env) return;
    out->objects = env->nobjects;
    out->awake_objects = env->nawake;
    out->frozen_objects = env->nobjects - env->nstill - env->nstatic - env->nkinematic;
    out->kinematic_objects = env->nkinematic;
    out->forces = env->nforces;
    out->awake_forces = env->nawake_forces;
    out->global_forces = env->nglobals;
    out->awake_global_forces = env->nawake_globals;
    out->steps = env->steps;
    out->time = env->time;
}

/* ---- objects ---- */

npsoff_object_def npsoff_object_default_def(void) {
    npsoff_object_def d;
    memset(&d, 0, sizeof d);
    for (int k = 0; k < 3; k++) {
        d.position_lower[k] = d.orientation_lower[k] = d.linear_velocity_lower[k] =
            d.angular_velocity_lower[k] = -INFINITY;
        d.position_upper[k] = d.orientation_upper[k] = d.linear_velocity_upper[k] =
            d.angular_velocity_upper[k] = INFINITY;
        d.inertia[k][k] = 1;
        d.bounding_extent[k] = 2;
    }
    d.mass = 1;
    d.bounding_radius = 1;
    return d;
}

void npsoff_object_def_from_ir(const npsoff_ir *ir, npsoff_object_def *def) {
    if (!def) return;
    *def = npsoff_object_default_def();
    if (!ir) return;
    const npsoff_physics *p = &ir->physics;
    def->name = ir->physics_name;
    copy3(def->position, p->location);
    copy3(def->position_lower, p->location_lower);
    copy3(def->position_upper, p->location_upper);
    copy3(def->orientation, p->orientation);
    copy3(def->orientation_lower, p->orientation_lower);
    copy3(def->orientation_upper, p->orientation_upper);
    copy3(def->linear_velocity, p->linear);
    copy3(def->linear_velocity_lower, p->linear_lower);
    copy3(def->linear_velocity_upper, p->linear_upper);
    copy3(def->angular_velocity, p->angular);
    copy3(def->angular_velocity_lower, p->angular_lower);
    copy3(def->angular_velocity_upper, p->angular_upper);
    def->mass = p->mass;
    copy3(def->center_of_mass, p->center_of_mass);
    memcpy(def->inertia, p->inertia, sizeof def->inertia);
    def->elasticity = p->elasticity;
    def->bounding_radius = p->sphere_radius;
    def->bounding_extent[0] = p->bv_longitude;
    def->bounding_extent[1] = p->bv_vertical;
    def->bounding_extent[2] = p->bv_latitude;
    copy3(def->viewpoint, p->viewpoint);
}

static bool size_ok(double x) { return isfinite(x) && x >= 0; }

/* A three-vector that must be finite, named for the refusal. */
static npsoff_status need_finite3(const char *name, const char *unit, const double v[3]) {
    if (rt_finite3(v)) return NPSOFF_OK;
    char b[RT_FMT3];
    rt_fmt3(b, sizeof b, v);
    return rt_fail(NPSOFF_ERR_ARGUMENT, "%s %s %s: must be finite", name, b, unit);
}

/* A bound pair: no NaN, lower <= upper in each component. */
static npsoff_status need_ordered3(const char *name, const char *unit, const double lo[3],
                                   const double hi[3]) {
    if (ordered3(lo, hi)) return NPSOFF_OK;
    char a[RT_FMT3], b[RT_FMT3];
    rt_fmt3(a, sizeof a, lo);
    rt_fmt3(b, sizeof b, hi);
    return rt_fail(NPSOFF_ERR_ARGUMENT,
                   "%s_lower %s and %s_upper %s %s: a lower bound above its upper bound, or NaN", name, a,
                   name, b, unit);
}

static npsoff_status need_mass(double mass) {
    if (isfinite(mass) && mass > 0) return NPSOFF_OK;
    return rt_fail(NPSOFF_ERR_ARGUMENT, "mass %g kg: must be positive and finite", mass);
}

static npsoff_status need_elasticity(double e) {
    if (e >= 0 && e <= 1) return NPSOFF_OK;
    return rt_fail(NPSOFF_ERR_ARGUMENT, "elasticity %g: must be between 0 and 1", e);
}

static npsoff_status need_size(const char *name, double x) {
    if (size_ok(x)) return NPSOFF_OK;
    return rt_fail(NPSOFF_ERR_ARGUMENT, "%s %g m: must be finite and >= 0", name, x);
}

static npsoff_status check_object_def(const npsoff_object_def *d, rt_shape *shape) {
    npsoff_status st;
    if ((st = need_finite3("position", "m", d->position)) != NPSOFF_OK ||
        (st = need_finite3("orientation", "rad", d->orientation)) != NPSOFF_OK ||
        (st = need_finite3("linear_velocity", "m/s", d->linear_velocity)) != NPSOFF_OK ||
        (st = need_finite3("angular_velocity", "rad/s", d->angular_velocity)) != NPSOFF_OK ||
        (st = need_finite3("center_of_mass", "m", d->center_of_mass)) != NPSOFF_OK ||
        (st = need_finite3("viewpoint", "m", d->viewpoint)) != NPSOFF_OK)
        return st;
    if ((st = need_ordered3("position", "m", d->position_lower, d->position_upper)) != NPSOFF_OK ||
        (st = need_ordered3("orientation", "rad", d->orientation_lower, d->orientation_upper)) != NPSOFF_OK ||
        (st = need_ordered3("linear_velocity", "m/s", d->linear_velocity_lower, d->linear_velocity_upper)) !=
            NPSOFF_OK ||
        (st = need_ordered3("angular_velocity", "rad/s", d->angular_velocity_lower,
                            d->angular_velocity_upper)) != NPSOFF_OK)
        return st;
    if ((st = need_mass(d->mass)) != NPSOFF_OK || (st = need_elasticity(d->elasticity)) != NPSOFF_OK ||
        (st = need_size("bounding_radius", d->bounding_radius)) != NPSOFF_OK ||
        (st = need_size("bounding_extent X", d->bounding_extent[0])) != NPSOFF_OK ||
        (st = need_size("bounding_extent Y", d->bounding_extent[1])) != NPSOFF_OK ||
        (st = need_size("bounding_extent Z", d->bounding_extent[2])) != NPSOFF_OK)
        return st;
    return inertia_prepare(d->inertia, shape);
}

static bool def_has_bounds(const npsoff_object_def *d) {
    for (int k = 0; k < 3; k++)
        if (d->position_lower[k] != -INFINITY || d->position_upper[k] != INFINITY ||
            d->orientation_lower[k] != -INFINITY || d->orientation_upper[k] != INFINITY ||
            d->linear_velocity_lower[k] != -INFINITY || d->linear_velocity_upper[k] != INFINITY ||
            d->angular_velocity_lower[k] != -INFINITY || d->angular_velocity_upper[k] != INFINITY)
            return true;
    return false;
}

static rt_bounds *bounds_new(void) {
    rt_bounds *b = common_malloc(sizeof *b);
    if (!b) return NULL;
    for (int i = 0; i < 4; i++)
        for (int k = 0; k < 3; k++) {
            b->lower[i][k] = -INFINITY;
            b->upper[i][k] = INFINITY;
        }
    return b;
}

/* Everything an object needs that can fail, made before anything changes. */
typedef struct object_prep {
    rt_shape shape;
    const char *name;
    bool name_owned;
    rt_bounds *bounds;
} object_prep;

static npsoff_status object_prepare(npsoff_env *env, const npsoff_object_def *def, bool copy_name,
                                    object_prep *p) {
    memset(p, 0, sizeof *p);
    npsoff_status st = check_object_def(def, &p->shape);
    if (st != NPSOFF_OK) return st;
    if ((st = reserve_objects(env, 1)) != NPSOFF_OK) return st;
    if (def_has_bounds(def) && !(p->bounds = bounds_new())) return rt_nomem("for the object's bounds");
    if (def->name && def->name[0]) {
        if (copy_name) {
            char *c = rt_strdup(def->name, &st);
            if (!c) {
                common_free(p->bounds);
                p->bounds = NULL;
                return st;
            }
            p->name = c;
            p->name_owned = true;
        } else {
            p->name = def->name;
        }
    }
    return NPSOFF_OK;
}

/* Commits a prepared object: cannot fail. */
static uint32_t object_insert(npsoff_env *env, const npsoff_object_def *def, object_prep *p, npsoff_ir *ir) {
    uint32_t slot;
    if (env->free_object != RT_NONE) {
        slot = env->free_object;
        env->free_object = env->objects[slot].dense;
    } else {
        slot = (uint32_t)env->nslots++;
        env->objects[slot].generation = 1;
    }
    rt_object *o = &env->objects[slot];
    uint32_t gen = o->generation;
    memset(o, 0, sizeof *o);
    o->generation = gen;
    o->flags = RT_LIVE | (p->name_owned ? RT_NAME_OWNED : 0) | (def->asleep ? RT_ASLEEP : 0);
    o->name = p->name;
    o->ir = ir;
    o->bounds = p->bounds;
    o->force_head = o->force_tail = RT_NONE;
    o->control_head = o->control_tail = RT_NONE;
    o->dirty_pos = o->bounded_pos = RT_NONE;
    o->collider = RT_NONE;
    o->prev = env->tail;
    o->next = RT_NONE;
    if (env->tail != RT_NONE)
        env->objects[env->tail].next = slot;
    else
        env->head = slot;
    env->tail = slot;
    copy3(o->origin0, def->position);
    copy3(o->com, def->center_of_mass);
    o->mass = def->mass;
    o->elasticity = def->elasticity;
    o->radius = def->bounding_radius;
    copy3(o->extent, def->bounding_extent);
    copy3(o->viewpoint, def->viewpoint);
    if (o->bounds) {
        const double *lo[4] = {def->position_lower, def->orientation_lower, def->linear_velocity_lower,
                               def->angular_velocity_lower};
        const double *hi[4] = {def->position_upper, def->orientation_upper, def->linear_velocity_upper,
                               def->angular_velocity_upper};
        for (int i = 0; i < 4; i++) {
            copy3(o->bounds->lower[i], lo[i]);
            copy3(o->bounds->upper[i], hi[i]);
        }
    }

    /* The new object enters at the end of the frozen run, then walks to its own. */
    uint32_t d = (uint32_t)env->nobjects++;
    o->dense = d;
    env->dense_slot[d] = slot;
    double q[4], rc[3];
    npsoff_quat_from_euler(def->orientation, q);
    rt_rotate(q, def->center_of_mass, rc);
    double p0[3] = {def->position[0] + rc[0], def->position[1] + rc[1], def->position[2] + rc[2]}, v[3];
    hot_put3(env, RT_PX, d, p0);
    rt_rotate(q, def->linear_velocity, v);
    hot_put3(env, RT_VX, d, v);
    for (int f = RT_AX; f <= RT_BZ; f++)
        *rt_hot(env, f, d) = 0;
    *rt_hot(env, RT_IM, d) = 1 / def->mass;
    inertia_apply(env, slot, &p->shape, false);
    rt_quat_put(env, d, q);
    rt_omega_put(env, d, def->angular_velocity);
    rt_place(env, slot);
    rt_update_bound_flags(env, slot);
    rt_mark_dirty(env, slot);
    memset(p, 0, sizeof *p);
    return slot;
}

npsoff_status npsoff_env_add_object(npsoff_env *env, const npsoff_object_def *def, npsoff_object_id *out) {
    if (out) *out = NPSOFF_NULL_OBJECT;
    if (!env || !def) return rt_null(!env ? "the environment" : "the object's definition");
    object_prep p;
    npsoff_status st = object_prepare(env, def, true, &p);
    if (st != NPSOFF_OK) return st;
    uint32_t slot = object_insert(env, def, &p, NULL);
    if (out) *out = object_id(env, slot);
    return NPSOFF_OK;
}

static npsoff_force_def force_def_from_ir(const npsoff_force *f) {
    npsoff_force_def d = npsoff_force_default_def();
    d.name = f->name;
    d.type = f->type;
    copy3(d.origin, f->origin);
    copy3(d.origin_low, f->origin_low);
    copy3(d.origin_high, f->origin_high);
    copy3(d.direction, f->direction);
    d.magnitude = f->magnitude;
    d.magnitude_low = f->magnitude_low;
    d.magnitude_high = f->magnitude_high;
    d.duration = f->duration;
    d.asleep = f->asleep;
    return d;
}

static npsoff_global_def global_def_from_ir(const npsoff_global_force *g) {
    npsoff_global_def d = npsoff_global_default_def();
    d.name = g->name;
    d.type = g->type;
    copy3(d.direction, g->direction);
    d.magnitude = g->magnitude;
    d.acceleration = g->acceleration;
    d.linear_drag = g->linear_drag;
    d.quadratic_drag = g->quadratic_drag;
    d.asleep = g->asleep;
    return d;
}

/* The global force that global k of ir would be a second, different definition of: the
 * environment's of the same name (*earlier NULL), or the first of that name before k in ir
 * (*earlier its index); false when there is none, or when it is the same force (a scene of
 * ten vehicles that each declare the same gravity gets one gravity). */
static bool global_conflict(const npsoff_env *env, const npsoff_ir *ir, size_t k, npsoff_global_id *with,
                            size_t *earlier) {
    const char *name = ir->global_forces[k].name;
    if (!name) return false;
    npsoff_global_def mine = global_def_from_ir(&ir->global_forces[k]), theirs;
    for (size_t i = 0; i < k; i++) {
        if (!ir->global_forces[i].name || strcmp(ir->global_forces[i].name, name) != 0) continue;
        theirs = global_def_from_ir(&ir->global_forces[i]);
        if (rt_global_same(&mine, &theirs)) return false;
        *with = NPSOFF_NULL_GLOBAL, *earlier = i;
        return true;
    }
    npsoff_global_id g = npsoff_env_find_global(env, name);
    if (npsoff_global_is_null(g) || npsoff_global_get_def(env, g, &theirs) != NPSOFF_OK) return false;
    if (rt_global_same(&mine, &theirs)) return false;
    *with = g, *earlier = k;
    return true;
}

bool npsoff_env_global_conflict(const npsoff_env *env, const npsoff_ir *ir, size_t *index,
                                npsoff_global_id *with, size_t *earlier) {
    if (!env || !ir || (ir->nglobal_forces && !ir->global_forces)) return false;
    for (size_t k = 0; k < ir->nglobal_forces; k++) {
        npsoff_global_id g;
        size_t e;
        if (!global_conflict(env, ir, k, &g, &e)) continue;
        if (index) *index = k;
        if (with) *with = g;
        if (earlier) *earlier = e;
        return true;
    }
    return false;
}

/* Whether global k of ir is to be added: named like none in the environment and none before
 * it in the same file (once global_conflict has found no conflict, those are the same force). */
static bool global_wanted(const npsoff_env *env, const npsoff_ir *ir, size_t k) {
    const char *name = ir->global_forces[k].name;
    if (!name) return true;
    if (!npsoff_global_is_null(npsoff_env_find_global(env, name))) return false;
    for (size_t i = 0; i < k; i++)
        if (ir->global_forces[i].name && strcmp(ir->global_forces[i].name, name) == 0) return false;
    return true;
}

/* "st", "nd", "rd" or "th" after n. */
static const char *ordinal(size_t n) {
    if (n % 100 >= 11 && n % 100 <= 13) return "th";
    return n % 10 == 1 ? "st" : n % 10 == 2 ? "nd" : n % 10 == 3 ? "rd" : "th";
}

/* Validates everything, reserves every array and copies every name first, so that the
 * commit cannot fail half-way and leave a partial object behind. */
npsoff_status npsoff_env_add_ir(npsoff_env *env, npsoff_ir *ir, unsigned flags, npsoff_object_id *out) {
    if (out) *out = NPSOFF_NULL_OBJECT;
    if (!env || !ir) return rt_null(!env ? "the environment" : "the IR");
    if (flags & ~(unsigned)NPSOFF_ADD_GLOBAL_FORCES)
        return rt_fail(NPSOFF_ERR_ARGUMENT, "flags 0x%x: only NPSOFF_ADD_GLOBAL_FORCES (0x1) is defined",
                       flags);
    if ((ir->nforces && !ir->forces) || (ir->nglobal_forces && !ir->global_forces))
        return rt_fail(NPSOFF_ERR_ARGUMENT,
                       "the IR counts %zu local and %zu global forces but has no array of them", ir->nforces,
                       ir->nglobal_forces);
    npsoff_status st;
    for (size_t i = 0; i < ir->nforces; i++) {
        npsoff_force_def fd = force_def_from_ir(&ir->forces[i]);
        if ((st = rt_check_force_def(&fd)) != NPSOFF_OK) return rt_refine("force", fd.name, i);
    }
    if ((st = rt_check_ir_controls(ir)) != NPSOFF_OK) return st;
    size_t nglobals = 0;
    if (flags & NPSOFF_ADD_GLOBAL_FORCES)
        for (size_t i = 0; i < ir->nglobal_forces; i++) {
            npsoff_global_def gd = global_def_from_ir(&ir->global_forces[i]);
            if ((st = rt_check_global_def(&gd)) != NPSOFF_OK) return rt_refine("global force", gd.name, i);
            npsoff_global_id with;
            size_t earlier;
            if (global_conflict(env, ir, i, &with, &earlier)) {
                if (earlier != i)
                    return rt_fail(
                        NPSOFF_ERR_CONFLICT,
                        "global force '%s' (the %zu%s) is defined otherwise by an earlier one of that "
                        "name in the same file (the %zu%s)",
                        gd.name, i + 1, ordinal(i + 1), earlier + 1, ordinal(earlier + 1));
                return rt_fail(
                    NPSOFF_ERR_CONFLICT,
                    "global force '%s' is already in the environment, defined otherwise (remove it, "
                    "or rename one)",
                    gd.name);
            }
            if (global_wanted(env, ir, i)) nglobals++;
        }
    npsoff_object_def def;
    npsoff_object_def_from_ir(ir, &def);
    if ((st = rt_reserve_forces(env, ir->nforces)) != NPSOFF_OK) return st;
    if ((st = rt_reserve_globals(env, nglobals)) != NPSOFF_OK) return st;
    if ((st = rt_reserve_controls(env, ir)) != NPSOFF_OK) return st;
    char **names = NULL;
    if (nglobals) {
        names = common_calloc(nglobals, sizeof *names);
        if (!names) return rt_nomem("for the global forces' names");
        for (size_t i = 0, k = 0; i < ir->nglobal_forces; i++) {
            if (!global_wanted(env, ir, i)) continue;
            if (ir->global_forces[i].name && !(names[k] = rt_strdup(ir->global_forces[i].name, &st))) {
                for (size_t j = 0; j < k; j++)
                    common_free(names[j]);
                common_free(names);
                return st;
            }
            k++;
        }
    }
    /* The object's own name, its forces' and controls' names and its mappings' keys stay in the
     * IR, which the object owns.  Its collision shape is built first (a hull, a mesh). */
    object_prep p;
    rt_cprep *cp = NULL;
    if ((st = rt_contact_prepare_ir(env, ir, &cp)) != NPSOFF_OK ||
        (st = object_prepare(env, &def, false, &p)) != NPSOFF_OK) {
        rt_contact_prep_drop(cp);
        for (size_t j = 0; j < nglobals; j++)
            common_free(names[j]);
        common_free(names);
        return st;
    }
    uint32_t slot = object_insert(env, &def, &p, ir);
    rt_contact_attach(env, slot, cp);
    for (size_t i = 0; i < ir->nforces; i++) {
        npsoff_force_def fd = force_def_from_ir(&ir->forces[i]);
        rt_force_insert(env, slot, &fd, false, NULL);
    }
    rt_controls_from_ir(env, slot, ir);
    for (size_t i = 0, k = 0; i < ir->nglobal_forces && k < nglobals; i++) {
        if (!global_wanted(env, ir, i)) continue;
        npsoff_global_def gd = global_def_from_ir(&ir->global_forces[i]);
        rt_global_insert(env, &gd, names[k++]);
    }
    common_free(names);
    if (out) *out = object_id(env, slot);
    return NPSOFF_OK;
}

npsoff_status npsoff_env_load_file(npsoff_env *env, const char *path, unsigned flags, npsoff_object_id *out,
                                   npsoff_load_error *err) {
    npsoff_load_error local;
    if (!err) err = &local;
    memset(err, 0, sizeof *err);
    if (out) *out = NPSOFF_NULL_OBJECT;
    if (!env || !path) return rt_null(!env ? "the environment" : "the path");
    npsoff_ir *ir = NULL;
    npsoff_load_status ls = npsoff_load_file(path, &ir, err);
    if (ls != NPSOFF_LOAD_OK)
        return rt_fail(npsoff_load_status_to_status(ls), "%s",
                       err->message[0] ? err->message : "the file could not be loaded");
    npsoff_status st = npsoff_env_add_ir(env, ir, flags, out);
    if (st != NPSOFF_OK) npsoff_ir_free(ir);
    return st;
}

npsoff_status npsoff_env_remove_object(npsoff_env *env, npsoff_object_id id) {
    rt_object *o = rt_object_get(env, id);
    if (!o) return rt_stale("object");
    uint32_t slot = slot_of(env, o);
    rt_contact_object_release(env, slot);
    object_release(env, o);
    if (o->flags & RT_KINEMATIC) env->nkinematic--;
    if (o->flags & RT_DIRTY) unlist(env->dirty, &env->ndirty, env->objects, o->dirty_pos, true);
    if (o->bounded_pos != RT_NONE) unlist(env->bounded, &env->nbounded, env->objects, o->bounded_pos, false);
    if (o->prev != RT_NONE)
        env->objects[o->prev].next = o->next;
    else
        env->head = o->next;
    if (o->next != RT_NONE)
        env->objects[o->next].prev = o->prev;
    else
        env->tail = o->prev;
    /* To the frozen run, then to the very end, then off it. */
    o->flags |= RT_FROZEN;
    rt_place(env, slot);
    dense_swap(env, o->dense, env->nobjects - 1);
    env->nobjects--;
    lane_clear(env, env->nobjects);
    o->flags = 0;
    /* A slot whose generation would wrap is retired, so that no handle ever comes back. */
    if (++o->generation != 0) {
        o->dense = env->free_object;
        env->free_object = slot;
    }
    return NPSOFF_OK;
}

bool npsoff_object_valid(const npsoff_env *env, npsoff_object_id id) {
    return rt_object_get(env, id) != NULL;
}

npsoff_object_id npsoff_env_next_object(const npsoff_env *env, npsoff_object_id prev) {
    if (!env) return NPSOFF_NULL_OBJECT;
    uint32_t slot;
    if (npsoff_object_is_null(prev)) {
        slot = env->head;
    } else {
        const rt_object *o = rt_object_get(env, prev);
        if (!o) return NPSOFF_NULL_OBJECT;
        slot = o->next;
    }
    return slot == RT_NONE ? NPSOFF_NULL_OBJECT : object_id(env, slot);
}

npsoff_object_id npsoff_env_find_object(const npsoff_env *env, const char *name) {
    if (!env || !name || !name[0]) return NPSOFF_NULL_OBJECT;
    for (uint32_t s = env->head; s != RT_NONE; s = env->objects[s].next)
        if (env->objects[s].name && strcmp(env->objects[s].name, name) == 0) return object_id(env, s);
    return NPSOFF_NULL_OBJECT;
}

const char *npsoff_object_name(const npsoff_env *env, npsoff_object_id id) {
    const rt_object *o = rt_object_get(env, id);
    if (!o) return NULL;
    return o->name ? o->name : "";
}

const npsoff_ir *npsoff_object_ir(const npsoff_env *env, npsoff_object_id id) {
    const rt_object *o = rt_object_get(env, id);
    return o ? o->ir : NULL;
}

/* ---- object parameters ---- */

/* The world position of the object's origin: the centre of mass less R c. */
static void origin_get(const npsoff_env *env, const rt_object *o, double out[3]) {
    double q[4], p[3], rc[3];
    rt_quat_get(env, o->dense, q);
    hot_get3(env, RT_PX, o->dense, p);
    rt_rotate(q, o->com, rc);
    for (int k = 0; k < 3; k++)
        out[k] = p[k] - rc[k];
}

/* Puts the centre of mass where an origin at `origin` with orientation q and centre c puts it. */
static void com_put(npsoff_env *env, uint32_t d, const double origin[3], const double q[4],
                    const double c[3]) {
    double rc[3], p[3];
    rt_rotate(q, c, rc);
    for (int k = 0; k < 3; k++)
        p[k] = origin[k] + rc[k];
    hot_put3(env, RT_PX, d, p);
}

/* The bound pair a parameter names: kind and side, or -1. */
static int bound_kind(npsoff_object_param param, bool *upper) {
    switch (param) {
    case NPSOFF_POSITION_LOWER: *upper = false; return RT_B_POSITION;
    case NPSOFF_POSITION_UPPER: *upper = true; return RT_B_POSITION;
    case NPSOFF_ORIENTATION_LOWER: *upper = false; return RT_B_ORIENTATION;
    case NPSOFF_ORIENTATION_UPPER: *upper = true; return RT_B_ORIENTATION;
    case NPSOFF_LINEAR_VELOCITY_LOWER: *upper = false; return RT_B_LINEAR;
    case NPSOFF_LINEAR_VELOCITY_UPPER: *upper = true; return RT_B_LINEAR;
    case NPSOFF_ANGULAR_VELOCITY_LOWER: *upper = false; return RT_B_ANGULAR;
    case NPSOFF_ANGULAR_VELOCITY_UPPER: *upper = true; return RT_B_ANGULAR;
    default: return -1;
    }
}

/* The parameters' names, for refusals. */
static const char *param_name(npsoff_object_param param) {
    static const char *const names[NPSOFF_OBJECT_PARAM_COUNT] = {
        "position",         "position_lower",         "position_upper",
        "orientation",      "orientation_lower",      "orientation_upper",
        "linear_velocity",  "linear_velocity_lower",  "linear_velocity_upper",
        "angular_velocity", "angular_velocity_lower", "angular_velocity_upper",
        "center_of_mass",   "world_linear_velocity",  "world_center_of_mass",
        "viewpoint",        "bounding_extent"};
    return (unsigned)param < NPSOFF_OBJECT_PARAM_COUNT ? names[param] : NULL;
}

static npsoff_status unknown_param(npsoff_object_param param) {
    return rt_fail(NPSOFF_ERR_ARGUMENT, "object parameter %d: no such parameter (0 to %d)", (int)param,
                   NPSOFF_OBJECT_PARAM_COUNT - 1);
}

npsoff_status npsoff_object_get(const npsoff_env *env, npsoff_object_id id, npsoff_object_param param,
                                double out[3]) {
    const rt_object *o = rt_object_get(env, id);
    if (!o) return rt_stale("object");
    if (!out) return rt_null("the out-vector");
    uint32_t d = o->dense;
    double q[4], v[3];
    bool upper;
    int kind = bound_kind(param, &upper);
    if (kind >= 0) {
        if (o->bounds)
            copy3(out, upper ? o->bounds->upper[kind] : o->bounds->lower[kind]);
        else
            out[0] = out[1] = out[2] = upper ? INFINITY : -INFINITY;
        return NPSOFF_OK;
    }
    switch (param) {
    case NPSOFF_POSITION: origin_get(env, o, out); return NPSOFF_OK;
    case NPSOFF_ORIENTATION:
        rt_quat_get(env, d, q);
        npsoff_euler_from_quat(q, out);
        return NPSOFF_OK;
    case NPSOFF_LINEAR_VELOCITY:
        rt_quat_get(env, d, q);
        hot_get3(env, RT_VX, d, v);
        rt_rotate_inv(q, v, out);
        return NPSOFF_OK;
    case NPSOFF_ANGULAR_VELOCITY: rt_omega_get(env, d, out); return NPSOFF_OK;
    case NPSOFF_CENTER_OF_MASS: copy3(out, o->com); return NPSOFF_OK;
    case NPSOFF_WORLD_LINEAR_VELOCITY: hot_get3(env, RT_VX, d, out); return NPSOFF_OK;
    case NPSOFF_WORLD_CENTER_OF_MASS: hot_get3(env, RT_PX, d, out); return NPSOFF_OK;
    case NPSOFF_VIEWPOINT: copy3(out, o->viewpoint); return NPSOFF_OK;
    case NPSOFF_BOUNDING_EXTENT: copy3(out, o->extent); return NPSOFF_OK;
    default: return unknown_param(param);
    }
}

/* One side of a bound pair.  The new side must not cross the other; a first finite bound
 * allocates the object's bound record (the only allocation an object parameter needs). */
static npsoff_status set_bound(npsoff_env *env, rt_object *o, npsoff_object_param param, int kind, bool upper,
                               const double v[3]) {
    char a[RT_FMT3], b[RT_FMT3]; /* formatted only for a refusal */
    if (!no_nan3(v)) {
        rt_fmt3(a, sizeof a, v);
        return rt_fail(NPSOFF_ERR_ARGUMENT, "%s %s: NaN is no bound", param_name(param), a);
    }
    double other[3];
    for (int k = 0; k < 3; k++)
        other[k] = o->bounds ? (upper ? o->bounds->lower[kind][k] : o->bounds->upper[kind][k])
                             : (upper ? -INFINITY : INFINITY);
    if (upper ? !ordered3(other, v) : !ordered3(v, other)) {
        rt_fmt3(a, sizeof a, v);
        rt_fmt3(b, sizeof b, other);
        return rt_fail(NPSOFF_ERR_ARGUMENT, "%s %s: %s the %s bound %s", param_name(param), a,
                       upper ? "below" : "above", upper ? "lower" : "upper", b);
    }
    if (!o->bounds) {
        double unbounded = upper ? INFINITY : -INFINITY;
        if (v[0] == unbounded && v[1] == unbounded && v[2] == unbounded) return NPSOFF_OK;
        if (!(o->bounds = bounds_new())) return rt_nomem("for the object's bounds");
    }
    copy3(upper ? o->bounds->upper[kind] : o->bounds->lower[kind], v);
    rt_update_bound_flags(env, slot_of(env, o));
    return NPSOFF_OK;
}

npsoff_status npsoff_object_set(npsoff_env *env, npsoff_object_id id, npsoff_object_param param,
                                const double value[3]) {
    rt_object *o = rt_object_get(env, id);
    if (!o) return rt_stale("object");
    if (!value) return rt_null("the value");
    if (!param_name(param)) return unknown_param(param);
    if (param == NPSOFF_WORLD_CENTER_OF_MASS)
        return rt_fail(NPSOFF_ERR_ARGUMENT,
                       "world_center_of_mass is read-only: set the position or the center_of_mass instead");
    uint32_t d = o->dense;
    bool upper;
    int kind = bound_kind(param, &upper);
    if (kind >= 0) return set_bound(env, o, param, kind, upper, value);
    /* The value is formatted only for a refusal: an snprintf a call was 30% of a scene reset. */
    char b[RT_FMT3];
    if (param == NPSOFF_BOUNDING_EXTENT) {
        if (!size_ok(value[0]) || !size_ok(value[1]) || !size_ok(value[2])) {
            rt_fmt3(b, sizeof b, value);
            return rt_fail(NPSOFF_ERR_ARGUMENT, "bounding_extent %s m: must be finite and >= 0", b);
        }
    } else if (!rt_finite3(value)) {
        rt_fmt3(b, sizeof b, value);
        return rt_fail(NPSOFF_ERR_ARGUMENT, "%s %s: must be finite", param_name(param), b);
    }
    /* Placed or set moving: a resting body wakes, and so do those resting on it. */
    if (param != NPSOFF_VIEWPOINT && param != NPSOFF_BOUNDING_EXTENT) rt_contact_moved(env, slot_of(env, o));
    double q[4], origin[3], v[3];
    switch (param) {
    case NPSOFF_POSITION:
        rt_quat_get(env, d, q);
        com_put(env, d, value, q, o->com);
        copy3(o->origin0, value);
        return NPSOFF_OK;
    case NPSOFF_ORIENTATION: /* turns the object about its origin */
        origin_get(env, o, origin);
        npsoff_quat_from_euler(value, q);
        rt_quat_put(env, d, q);
        com_put(env, d, origin, q, o->com);
        return NPSOFF_OK;
    case NPSOFF_LINEAR_VELOCITY:
        rt_quat_get(env, d, q);
        rt_rotate(q, value, v);
        hot_put3(env, RT_VX, d, v);
        return NPSOFF_OK;
    case NPSOFF_ANGULAR_VELOCITY: rt_omega_put(env, d, value); return NPSOFF_OK;
    case NPSOFF_CENTER_OF_MASS: /* the origin stays where it is; the centre moves */
        origin_get(env, o, origin);
        rt_quat_get(env, d, q);
        copy3(o->com, value);
        com_put(env, d, origin, q, o->com);
        rt_mark_dirty(env, slot_of(env, o));
        o->flags |= RT_RESHAPED;
        return NPSOFF_OK;
    case NPSOFF_WORLD_LINEAR_VELOCITY: hot_put3(env, RT_VX, d, value); return NPSOFF_OK;
    case NPSOFF_VIEWPOINT: copy3(o->viewpoint, value); return NPSOFF_OK;
    case NPSOFF_BOUNDING_EXTENT: copy3(o->extent, value); return NPSOFF_OK;
    case NPSOFF_WORLD_CENTER_OF_MASS: /* read-only (refused above) */
    default: return unknown_param(param);
    }
}

npsoff_status npsoff_object_get_quaternion(const npsoff_env *env, npsoff_object_id id, double q[4]) {
    const rt_object *o = rt_object_get(env, id);
    if (!o) return rt_stale("object");
    if (!q) return rt_null("the quaternion");
    rt_quat_get(env, o->dense, q);
    return NPSOFF_OK;
}

npsoff_status npsoff_object_set_quaternion(npsoff_env *env, npsoff_object_id id, const double q[4]) {
    rt_object *o = rt_object_get(env, id);
    if (!o) return rt_stale("object");
    if (!q) return rt_null("the quaternion");
    /* Scaled by the largest component first, so that a huge but finite quaternion still
     * normalises instead of overflowing. */
    double m = 0;
    for (int i = 0; i < 4; i++) {
        if (!isfinite(q[i])) break;
        if (fabs(q[i]) > m) m = fabs(q[i]);
    }
    if (!isfinite(q[0] + q[1] + q[2] + q[3]) || !(m > 0))
        return rt_fail(NPSOFF_ERR_ARGUMENT, "quaternion (%g, %g, %g, %g): must be finite and not zero", q[0],
                       q[1], q[2], q[3]);
    double u[4] = {q[0] / m, q[1] / m, q[2] / m, q[3] / m}, origin[3];
    rt_quat_normalize(u);
    rt_contact_moved(env, slot_of(env, o));
    origin_get(env, o, origin);
    rt_quat_put(env, o->dense, u);
    com_put(env, o->dense, origin, u, o->com);
    return NPSOFF_OK;
}

npsoff_status npsoff_object_set_mass(npsoff_env *env, npsoff_object_id id, double mass,
                                     const double center_of_mass[3]) {
    rt_object *o = rt_object_get(env, id);
    if (!o) return rt_stale("object");
    if (!center_of_mass) return rt_null("the centre of mass");
    npsoff_status st;
    if ((st = need_mass(mass)) != NPSOFF_OK ||
        (st = need_finite3("center_of_mass", "m", center_of_mass)) != NPSOFF_OK)
        return st;
    uint32_t d = o->dense;
    double ratio = mass / o->mass, t[3][3];
    rt_inertia_unpack(o->inertia, t);
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            t[r][c] *= ratio;
    rt_shape sh;
    if (!isfinite(ratio))
        return rt_fail(NPSOFF_ERR_ARGUMENT, "mass %g kg: %g times the mass now (%g kg) overflows", mass,
                       ratio, o->mass);
    /* (ISO C before C2x needs the cast to add const to a pointer to arrays.) */
    if (inertia_prepare((const double(*)[3])t, &sh) != NPSOFF_OK)
        return rt_fail(NPSOFF_ERR_ARGUMENT, "mass %g kg: the inertia scaled by %g would be refused: %s", mass,
                       ratio, npsoff_runtime_error());
    double origin[3], q[4];
    origin_get(env, o, origin);
    rt_quat_get(env, d, q);
    o->mass = mass;
    *rt_hot(env, RT_IM, d) = 1 / mass;
    inertia_apply(env, slot_of(env, o), &sh, true);
    copy3(o->com, center_of_mass);
    com_put(env, d, origin, q, o->com);
    o->flags |= RT_RESHAPED;
    return NPSOFF_OK;
}

npsoff_status rt_object_reshape(npsoff_env *env, uint32_t slot, double mass, const double com[3],
                                const double inertia[3][3]) {
    rt_object *o = &env->objects[slot];
    rt_shape sh;
    npsoff_status st;
    if ((st = need_mass(mass)) != NPSOFF_OK || (st = need_finite3("center_of_mass", "m", com)) != NPSOFF_OK ||
        (st = inertia_prepare(inertia, &sh)) != NPSOFF_OK)
        return st;
    uint32_t d = o->dense;
    double origin[3], q[4], shift[3], rs[3], w[3], ww[3], v[3];
    origin_get(env, o, origin);
    rt_quat_get(env, d, q);
    /* The new centre is a point of the rigid body: v + omega x R (com - old com), world. */
    for (int k = 0; k < 3; k++)
        shift[k] = com[k] - o->com[k];
    rt_rotate(q, shift, rs);
    rt_omega_get(env, d, w);
    rt_rotate(q, w, ww);
    hot_get3(env, RT_VX, d, v);
    v[0] += ww[1] * rs[2] - ww[2] * rs[1];
    v[1] += ww[2] * rs[0] - ww[0] * rs[2];
    v[2] += ww[0] * rs[1] - ww[1] * rs[0];
    hot_put3(env, RT_VX, d, v);
    o->mass = mass;
    *rt_hot(env, RT_IM, d) = 1 / mass;
    inertia_apply(env, slot, &sh, true);
    copy3(o->com, com);
    com_put(env, d, origin, q, o->com);
    return NPSOFF_OK;
}

static double sat(double x) { return x > DBL_MAX ? DBL_MAX : x < -DBL_MAX ? -DBL_MAX : x; }

void rt_object_impulse(npsoff_env *env, uint32_t slot, const double j[3], const double l[3]) {
    rt_object *o = &env->objects[slot];
    if (o->flags & RT_STATIC) return; /* immovable: a blast breaks and bends it, never pushes it */
    rt_contact_wake(env, slot);
    uint32_t d = o->dense;
    double q[4], jw[3], lp[3];
    rt_quat_get(env, d, q);
    rt_rotate(q, j, jw);
    for (int k = 0; k < 3; k++)
        *rt_hot(env, RT_VX + k, d) = sat(*rt_hot(env, RT_VX + k, d) + sat(jw[k] / o->mass));
    /* I^-1 l in the principal frame, where the state is kept: P^T l over the moments. */
    if (o->flags & RT_TURNED)
        rt_rotate_inv(o->axes, l, lp);
    else
        for (int k = 0; k < 3; k++)
            lp[k] = l[k];
    for (int k = 0; k < 3; k++)
        *rt_hot(env, RT_WX + k, d) = sat(*rt_hot(env, RT_WX + k, d) + sat(lp[k] / o->moment[k]));
}

npsoff_status npsoff_object_mass(const npsoff_env *env, npsoff_object_id id, double *mass) {
    const rt_object *o = rt_object_get(env, id);
    if (!o) return rt_stale("object");
    if (!mass) return rt_null("the out-pointer");
    *mass = o->mass;
    return NPSOFF_OK;
}

npsoff_status npsoff_object_set_inertia(npsoff_env *env, npsoff_object_id id, const double inertia[3][3]) {
    rt_object *o = rt_object_get(env, id);
    if (!o) return rt_stale("object");
    if (!inertia) return rt_null("the inertia tensor");
    rt_shape sh;
    npsoff_status st = inertia_prepare(inertia, &sh);
    if (st != NPSOFF_OK) return st;
    inertia_apply(env, slot_of(env, o), &sh, true);
    o->flags |= RT_RESHAPED;
    return NPSOFF_OK;
}

npsoff_status npsoff_object_inertia(const npsoff_env *env, npsoff_object_id id, double inertia[3][3]) {
    const rt_object *o = rt_object_get(env, id);
    if (!o) return rt_stale("object");
    if (!inertia) return rt_null("the out-tensor");
    rt_inertia_unpack(o->inertia, inertia);
    return NPSOFF_OK;
}

npsoff_status npsoff_object_set_elasticity(npsoff_env *env, npsoff_object_id id, double elasticity) {
    rt_object *o = rt_object_get(env, id);
    if (!o) return rt_stale("object");
    npsoff_status st = need_elasticity(elasticity);
    if (st != NPSOFF_OK) return st;
    o->elasticity = elasticity;
    return NPSOFF_OK;
}

npsoff_status npsoff_object_elasticity(const npsoff_env *env, npsoff_object_id id, double *elasticity) {
    const rt_object *o = rt_object_get(env, id);
    if (!o) return rt_stale("object");
    if (!elasticity) return rt_null("the out-pointer");
    *elasticity = o->elasticity;
    return NPSOFF_OK;
}

npsoff_status npsoff_object_set_bounds(npsoff_env *env, npsoff_object_id id, double radius, double latitude,
                                       double longitude, double vertical) {
    rt_object *o = rt_object_get(env, id);
    if (!o) return rt_stale("object");
    npsoff_status st;
    if ((st = need_size("radius", radius)) != NPSOFF_OK ||
        (st = need_size("latitude", latitude)) != NPSOFF_OK ||
        (st = need_size("longitude", longitude)) != NPSOFF_OK ||
        (st = need_size("vertical", vertical)) != NPSOFF_OK)
        return st;
    o->radius = radius;
    o->extent[0] = longitude;
    o->extent[1] = vertical;
    o->extent[2] = latitude;
    return NPSOFF_OK;
}

npsoff_status npsoff_object_bounds(const npsoff_env *env, npsoff_object_id id, double *radius,
                                   double *latitude, double *longitude, double *vertical) {
    const rt_object *o = rt_object_get(env, id);
    if (!o) return rt_stale("object");
    if (radius) *radius = o->radius;
    if (latitude) *latitude = o->extent[2];
    if (longitude) *longitude = o->extent[0];
    if (vertical) *vertical = o->extent[1];
    return NPSOFF_OK;
}

/* Suspending zeroes the cached resultant (rt_resum sees the flag), so the step's loops treat
 * a sleeping object like any other, with no forces and no global forces. */
npsoff_status npsoff_object_suspend(npsoff_env *env, npsoff_object_id id) {
    rt_object *o = rt_object_get(env, id);
    if (!o) return rt_stale("object");
    if (o->flags & RT_ASLEEP) return NPSOFF_OK;
    uint32_t slot = slot_of(env, o);
    o->flags |= RT_ASLEEP;
    rt_place(env, slot);
    rt_mark_dirty(env, slot);
    return NPSOFF_OK;
}

npsoff_status npsoff_object_wake(npsoff_env *env, npsoff_object_id id) {
    rt_object *o = rt_object_get(env, id);
    if (!o) return rt_stale("object");
    if (!(o->flags & RT_ASLEEP)) return NPSOFF_OK;
    uint32_t slot = slot_of(env, o);
    o->flags &= ~(uint32_t)RT_ASLEEP;
    rt_place(env, slot);
    rt_mark_dirty(env, slot);
    return NPSOFF_OK;
}

unsigned npsoff_object_flags_get(const npsoff_env *env, npsoff_object_id id) {
    const rt_object *o = rt_object_get(env, id);
    if (!o) return 0;
    return ((o->flags & RT_ASLEEP) ? NPSOFF_OBJECT_ASLEEP : 0u) |
           ((o->flags & RT_FROZEN) ? NPSOFF_OBJECT_FROZEN : 0u) |
           ((o->flags & RT_KINEMATIC) ? NPSOFF_OBJECT_KINEMATIC : 0u) |
           ((o->flags & RT_RESTING) ? NPSOFF_OBJECT_RESTING : 0u) |
           ((o->flags & RT_STATIC) ? NPSOFF_OBJECT_STATIC : 0u);
}

npsoff_status npsoff_object_unfreeze(npsoff_env *env, npsoff_object_id id) {
    rt_object *o = rt_object_get(env, id);
    if (!o) return rt_stale("object");
    if (!(o->flags & RT_FROZEN)) return NPSOFF_OK;
    uint32_t slot = slot_of(env, o);
    o->flags &= ~(uint32_t)RT_FROZEN;
    rt_place(env, slot);
    rt_mark_dirty(env, slot);
    return NPSOFF_OK;
}
