/* control.c - Layer 3 of the paper: controls (a stick, a throttle, pedals) and the mappings
 * that turn a control's change from neutral into changes of one local force, exactly as
 * formats/npsoff.md section 11.2 defines them (matrices, or key poses interpolated piecewise
 * linearly).  docs/runtime.md section 12 gives the decisions.
 *
 * Cost: nothing here runs in the step.  Moving a control evaluates the forces it maps, each
 * over its own mappings, and marks the object dirty, so the step re-sums that object's
 * resultant once (step.c, rt_resum).  Each force keeps the sums of its mappings: a matrix
 * mapping adds its change from neutral, a keyed one its absolute pose, so that changing the
 * force's own neutral (npsoff_force_set_magnitude and the like) needs no evaluation at all:
 * rt_force_mapped combines the sums with the neutral when the resultant is summed. */
#include <math.h>
#include <string.h>

#include "../common/alloc.h"
#include "rt_internal.h"

/* The four matrices of a mapping, in this order. */
enum { M_ROT_ORIGIN = 0, M_ROT_VECTOR = 1, M_TRANS_ORIGIN = 2, M_TRANS_VECTOR = 3 };

typedef struct rt_control {
    uint32_t generation;
    uint32_t live;               /* 0 while free; then `next` holds the next free slot */
    uint32_t object;             /* owning object slot */
    uint32_t prev, next;         /* in the object's list */
    uint32_t map_head, map_tail; /* the mappings that read it, in creation order */
    bool name_owned;
    npsoff_control_def def;             /* neutral and range (def.name is the stored name) */
    double translation[3], rotation[3]; /* the current pose, within the range */
} rt_control;

typedef struct rt_mapping {
    uint32_t generation;
    uint32_t live;           /* 0 while free; then `cnext` holds the next free slot */
    uint32_t control, force; /* slots */
    uint32_t cprev, cnext;   /* in the control's list */
    uint32_t fprev, fnext;   /* in the force's list */
    npsoff_key_axis key_axis;
    uint32_t nkeys;
    const npsoff_mapping_key *keys; /* into the object's IR, or owned */
    bool keys_owned;
    double m[4][9]; /* M_* order, row-major */
} rt_mapping;

struct rt_ctl {
    rt_control *controls;
    size_t ncontrol_slots, control_capacity, ncontrols;
    uint32_t free_control;
    rt_mapping *mappings;
    size_t nmapping_slots, mapping_capacity, nmappings;
    uint32_t free_mapping;
    /* An IR's force and control indices -> their slots while its mappings are inserted
     * (forces first, then controls): reserved with the rest, so that adding an object from an
     * IR cannot fail once it has begun. */
    uint32_t *scratch;
    size_t scratch_capacity;
};

/* ---- small helpers ---- */

static void copy3(double dst[3], const double src[3]) { memcpy(dst, src, 3 * sizeof(double)); }

static bool no_nan3(const double v[3]) { return !isnan(v[0]) && !isnan(v[1]) && !isnan(v[2]); }

static bool finite9(const double m[9]) {
    for (int i = 0; i < 9; i++)
        if (!isfinite(m[i])) return false;
    return true;
}

static bool zero9(const double m[9]) {
    for (int i = 0; i < 9; i++)
        if (m[i] != 0) return false;
    return true;
}

/* lower <= neutral <= upper component by component, the neutral finite, no NaN. */
static bool range_ok(const double neutral[3], const double lo[3], const double hi[3]) {
    if (!rt_finite3(neutral) || !no_nan3(lo) || !no_nan3(hi)) return false;
    for (int k = 0; k < 3; k++)
        if (!(lo[k] <= neutral[k] && neutral[k] <= hi[k])) return false;
    return true;
}

static npsoff_status bad_range(const char *what, const char *unit, const double n[3], const double lo[3],
                               const double hi[3]) {
    char a[RT_FMT3], b[RT_FMT3], c[RT_FMT3];
    rt_fmt3(a, sizeof a, n);
    rt_fmt3(b, sizeof b, lo);
    rt_fmt3(c, sizeof c, hi);
    return rt_fail(NPSOFF_ERR_ARGUMENT,
                   "control %s %s %s with range %s to %s: the neutral must be finite and within its range",
                   what, a, unit, b, c);
}

static npsoff_status check_control_def(const npsoff_control_def *d) {
    if (!range_ok(d->translation, d->translation_lower, d->translation_upper))
        return bad_range("translation", "m", d->translation, d->translation_lower, d->translation_upper);
    if (!range_ok(d->rotation, d->rotation_lower, d->rotation_upper))
        return bad_range("rotation", "rad", d->rotation, d->rotation_lower, d->rotation_upper);
    return NPSOFF_OK;
}

/* The rules of formats/npsoff.md 11.2 for one mapping's shape: finite matrices; key poses on
 * one known axis, at least two, finite, values strictly increasing, with every matrix zero. */
static npsoff_status check_mapping(const double m[4][9], npsoff_key_axis axis, const npsoff_mapping_key *keys,
                                   size_t nkeys) {
    static const char *const names[4] = {"rot_to_force_origin", "rot_to_force_vector",
                                         "trans_to_force_origin", "trans_to_force_vector"};
    for (int i = 0; i < 4; i++)
        if (!finite9(m[i]))
            return rt_fail(NPSOFF_ERR_ARGUMENT, "mapping matrix %s has an entry that is not finite",
                           names[i]);
    if (axis == NPSOFF_KEY_NONE) {
        if (nkeys == 0) return NPSOFF_OK;
        return rt_fail(NPSOFF_ERR_ARGUMENT, "mapping with %zu key poses but no key axis", nkeys);
    }
    if ((unsigned)axis > NPSOFF_KEY_TRANS_Z)
        return rt_fail(NPSOFF_ERR_ARGUMENT, "mapping key axis %d: no such axis", (int)axis);
    if (nkeys < 2 || !keys)
        return rt_fail(NPSOFF_ERR_ARGUMENT, "mapping with %zu key poses%s: a keyed mapping needs at least 2",
                       nkeys, keys ? "" : " (and no array of them)");
    if (nkeys > UINT32_MAX)
        return rt_fail(NPSOFF_ERR_LIMIT, "mapping with %zu key poses: at most %u", nkeys, UINT32_MAX);
    for (int i = 0; i < 4; i++)
        if (!zero9(m[i]))
            return rt_fail(NPSOFF_ERR_ARGUMENT,
                           "keyed mapping with a non-zero matrix %s: a mapping is keys or matrices",
                           names[i]);
    for (size_t i = 0; i < nkeys; i++) {
        if (!isfinite(keys[i].value) || !rt_finite3(keys[i].origin) || !rt_finite3(keys[i].vector))
            return rt_fail(NPSOFF_ERR_ARGUMENT, "mapping key pose %zu (at %g) has a value that is not finite",
                           i + 1, keys[i].value);
        if (i > 0 && !(keys[i].value > keys[i - 1].value))
            return rt_fail(NPSOFF_ERR_ARGUMENT,
                           "mapping key pose %zu at %g after one at %g: the values must strictly increase",
                           i + 1, keys[i].value, keys[i - 1].value);
    }
    return NPSOFF_OK;
}

static npsoff_control_def control_def_from_ir(const npsoff_control *c) {
    npsoff_control_def d;
    d.name = c->name;
    copy3(d.translation, c->translation);
    copy3(d.translation_lower, c->translation_lower);
    copy3(d.translation_upper, c->translation_upper);
    copy3(d.rotation, c->rotation);
    copy3(d.rotation_lower, c->rotation_lower);
    copy3(d.rotation_upper, c->rotation_upper);
    return d;
}

static void matrices_from_ir(const npsoff_mapping *m, double out[4][9]) {
    memcpy(out[M_ROT_ORIGIN], m->rot_to_force_origin, sizeof out[0]);
    memcpy(out[M_ROT_VECTOR], m->rot_to_force_vector, sizeof out[0]);
    memcpy(out[M_TRANS_ORIGIN], m->trans_to_force_origin, sizeof out[0]);
    memcpy(out[M_TRANS_VECTOR], m->trans_to_force_vector, sizeof out[0]);
}

/* ---- slots and handles ---- */

static rt_control *control_get(const npsoff_env *env, npsoff_control_id id) {
    if (!env || !env->ctl || id.index1 == 0 || id.index1 > env->ctl->ncontrol_slots) return NULL;
    rt_control *c = &env->ctl->controls[id.index1 - 1];
    if (!c->live || c->generation != id.generation) return NULL;
    return c;
}

static npsoff_control_id control_id(const npsoff_env *env, uint32_t slot) {
    return (npsoff_control_id){slot + 1, env->ctl->controls[slot].generation};
}

static rt_mapping *mapping_get(const npsoff_env *env, npsoff_mapping_id id) {
    if (!env || !env->ctl || id.index1 == 0 || id.index1 > env->ctl->nmapping_slots) return NULL;
    rt_mapping *m = &env->ctl->mappings[id.index1 - 1];
    if (!m->live || m->generation != id.generation) return NULL;
    return m;
}

static rt_force *force_get(const npsoff_env *env, npsoff_force_id id) {
    if (!env || id.index1 == 0 || id.index1 > env->nforce_slots) return NULL;
    rt_force *f = &env->forces[id.index1 - 1];
    if (!(f->flags & RT_F_LIVE) || f->generation != id.generation) return NULL;
    return f;
}

/* Room for `controls` more controls, `mappings` more mappings and `scratch` scratch entries.
 * What grew stays grown on failure (spare capacity), and nothing else changes. */
static npsoff_status reserve(npsoff_env *env, size_t controls, size_t mappings, size_t scratch) {
    if (!controls && !mappings) return NPSOFF_OK;
    if (!env->ctl) {
        rt_ctl *c = common_calloc(1, sizeof *c);
        if (!c) return rt_nomem("for the controls");
        c->free_control = c->free_mapping = RT_NONE;
        env->ctl = c;
    }
    rt_ctl *c = env->ctl;
    if (controls > (size_t)UINT32_MAX - 1 - c->ncontrol_slots ||
        mappings > (size_t)UINT32_MAX - 1 - c->nmapping_slots)
        return rt_fail(NPSOFF_ERR_LIMIT, "%zu more controls and %zu more mappings: at most %u of each",
                       controls, mappings, UINT32_MAX - 1);
    if (common_grow((void **)&c->controls, &c->control_capacity, c->ncontrol_slots + controls,
                    sizeof(rt_control)) ||
        common_grow((void **)&c->mappings, &c->mapping_capacity, c->nmapping_slots + mappings,
                    sizeof(rt_mapping)) ||
        common_grow((void **)&c->scratch, &c->scratch_capacity, scratch, sizeof(uint32_t)))
        return rt_nomem("for the controls and mappings");
    return NPSOFF_OK;
}

/* Takes a reserved slot: a free one, else a new one. */
static uint32_t control_take(rt_ctl *c) {
    uint32_t slot;
    if (c->free_control != RT_NONE) {
        slot = c->free_control;
        c->free_control = c->controls[slot].next;
    } else {
        slot = (uint32_t)c->ncontrol_slots++;
        c->controls[slot].generation = 1;
    }
    return slot;
}

static uint32_t mapping_take(rt_ctl *c) {
    uint32_t slot;
    if (c->free_mapping != RT_NONE) {
        slot = c->free_mapping;
        c->free_mapping = c->mappings[slot].cnext;
    } else {
        slot = (uint32_t)c->nmapping_slots++;
        c->mappings[slot].generation = 1;
    }
    return slot;
}

/* Links a reserved, checked control to its object; name is the stored name. */
static uint32_t control_insert(npsoff_env *env, uint32_t object, const npsoff_control_def *def,
                               const char *name, bool name_owned) {
    rt_ctl *c = env->ctl;
    uint32_t slot = control_take(c);
    rt_control *k = &c->controls[slot];
    k->live = 1;
    k->object = object;
    k->def = *def;
    k->def.name = name;
    k->name_owned = name_owned;
    k->map_head = k->map_tail = RT_NONE;
    copy3(k->translation, def->translation);
    copy3(k->rotation, def->rotation);
    rt_object *o = &env->objects[object];
    k->prev = o->control_tail;
    k->next = RT_NONE;
    if (o->control_tail != RT_NONE)
        c->controls[o->control_tail].next = slot;
    else
        o->control_head = slot;
    o->control_tail = slot;
    c->ncontrols++;
    return slot;
}

/* Links a reserved, checked mapping to its control and its force (the force is not
 * evaluated here: the callers do once all are in). */
static uint32_t mapping_insert(npsoff_env *env, uint32_t control, uint32_t force, const double m[4][9],
                               npsoff_key_axis axis, const npsoff_mapping_key *keys, uint32_t nkeys,
                               bool keys_owned) {
    rt_ctl *c = env->ctl;
    uint32_t slot = mapping_take(c);
    rt_mapping *p = &c->mappings[slot];
    p->live = 1;
    p->control = control;
    p->force = force;
    p->key_axis = axis;
    p->nkeys = nkeys;
    p->keys = keys;
    p->keys_owned = keys_owned;
    memcpy(p->m, m, sizeof p->m);
    rt_control *k = &c->controls[control];
    p->cprev = k->map_tail;
    p->cnext = RT_NONE;
    if (k->map_tail != RT_NONE)
        c->mappings[k->map_tail].cnext = slot;
    else
        k->map_head = slot;
    k->map_tail = slot;
    rt_force_cold *f = &env->force_cold[force];
    p->fprev = f->map_tail;
    p->fnext = RT_NONE;
    if (f->map_tail != RT_NONE)
        c->mappings[f->map_tail].fnext = slot;
    else
        f->map_head = slot;
    f->map_tail = slot;
    env->forces[force].flags |= RT_F_MAPPED;
    c->nmappings++;
    return slot;
}

/* ---- evaluation ---- */

/* The control component a key axis follows. */
static double key_value(const rt_control *k, npsoff_key_axis axis) {
    switch (axis) {
    case NPSOFF_KEY_ROT_ROLL: return k->rotation[0];
    case NPSOFF_KEY_ROT_YAW: return k->rotation[1];
    case NPSOFF_KEY_ROT_PITCH: return k->rotation[2];
    case NPSOFF_KEY_TRANS_X: return k->translation[0];
    case NPSOFF_KEY_TRANS_Y: return k->translation[1];
    case NPSOFF_KEY_TRANS_Z: return k->translation[2];
    case NPSOFF_KEY_NONE:
    default: return 0;
    }
}

/* The key pose at control value c: piecewise linear between keys, the end keys outside
 * them.  At a key's value s is 0 and the key comes back exactly. */
static void key_pose(const rt_mapping *p, double c, double origin[3], double vector[3]) {
    const npsoff_mapping_key *k = p->keys;
    uint32_t n = p->nkeys;
    if (!(c > k[0].value)) {
        copy3(origin, k[0].origin);
        copy3(vector, k[0].vector);
        return;
    }
    if (!(c < k[n - 1].value)) {
        copy3(origin, k[n - 1].origin);
        copy3(vector, k[n - 1].vector);
        return;
    }
    uint32_t lo = 0, hi = n - 1; /* k[lo].value <= c < k[hi].value */
    while (hi - lo > 1) {
        uint32_t mid = lo + (hi - lo) / 2;
        if (k[mid].value <= c)
            lo = mid;
        else
            hi = mid;
    }
    double s = (c - k[lo].value) / (k[hi].value - k[lo].value);
    for (int j = 0; j < 3; j++) {
        origin[j] = k[lo].origin[j] + s * (k[hi].origin[j] - k[lo].origin[j]);
        vector[j] = k[lo].vector[j] + s * (k[hi].vector[j] - k[lo].vector[j]);
    }
}

/* out += M v, M row-major. */
static void add_product(const double m[9], const double v[3], double out[3]) {
    for (int i = 0; i < 3; i++)
        out[i] += m[3 * i] * v[0] + m[3 * i + 1] * v[1] + m[3 * i + 2] * v[2];
}

/* Evaluates every mapping of one force into its sums, in creation order, and marks its
 * object dirty so that the resultant is summed again before the next step. */
static void force_remap(npsoff_env *env, uint32_t fslot) {
    rt_force_cold *f = &env->force_cold[fslot];
    const rt_ctl *c = env->ctl;
    double so[3] = {0, 0, 0}, sv[3] = {0, 0, 0};
    uint32_t nkeyed = 0;
    for (uint32_t s = f->map_head; s != RT_NONE; s = c->mappings[s].fnext) {
        const rt_mapping *p = &c->mappings[s];
        const rt_control *k = &c->controls[p->control];
        if (p->key_axis != NPSOFF_KEY_NONE) {
            double o[3], v[3];
            key_pose(p, key_value(k, p->key_axis), o, v);
            for (int j = 0; j < 3; j++)
                so[j] += o[j], sv[j] += v[j];
            nkeyed++;
            continue;
        }
        double dr[3], dt[3];
        for (int j = 0; j < 3; j++) {
            dr[j] = k->rotation[j] - k->def.rotation[j];
            dt[j] = k->translation[j] - k->def.translation[j];
        }
        double o[3] = {0, 0, 0}, v[3] = {0, 0, 0};
        add_product(p->m[M_ROT_ORIGIN], dr, o);
        add_product(p->m[M_TRANS_ORIGIN], dt, o);
        add_product(p->m[M_ROT_VECTOR], dr, v);
        add_product(p->m[M_TRANS_VECTOR], dt, v);
        for (int j = 0; j < 3; j++)
            so[j] += o[j], sv[j] += v[j];
    }
    copy3(f->map_origin, so);
    copy3(f->map_vector, sv);
    f->nkeyed = nkeyed;
    rt_mark_dirty(env, env->forces[fslot].object);
}

/* The lengths a magnitude range allows, whatever the sign: a mapped force takes its direction
 * from F, so its constraints can only bound |F|.  [0, 80000] stays; the rudder's signed
 * [-5000, 5000] bounds |F| to [0, 5000]; [-5000, -1000] to [1000, 5000]. */
static void length_range(double low, double high, double *lo, double *hi) {
    if (low >= 0) {
        *lo = low, *hi = high;
    } else if (high <= 0) {
        *lo = -high, *hi = -low;
    } else {
        *lo = 0, *hi = fmax(-low, high);
    }
}

/* formats/npsoff.md 11.2: origin = o0 + sum(dorigin) clamped into the origin box, F = F0 +
 * sum(dvector), |F| clamped into the constraints along F / |F|.  A keyed mapping's change is
 * its pose less (o0, F0); with n of them the sums hold the poses, so o0 enters (1 - n) times:
 * a force with one keyed mapping alone is then exactly at its key poses.  An unclamped F is
 * applied as it is (no division and product to round it).  When F is zero the direction is
 * left as it was: the neutral F0's, else the force's own. */
void rt_force_mapped(const npsoff_env *env, uint32_t slot, double origin[3], double vector[3]) {
    const rt_force_cold *f = &env->force_cold[slot];
    const rt_force_shape *sh = &env->force_shape[slot];
    double magnitude = env->force_magnitude[slot];
    double w = 1.0 - (double)f->nkeyed, F0[3], F[3];
    for (int k = 0; k < 3; k++) {
        origin[k] = rt_clamp(w * f->origin[k] + f->map_origin[k], f->origin_low[k], f->origin_high[k]);
        F0[k] = magnitude * sh->unit[k];
        F[k] = w * F0[k] + f->map_vector[k];
    }
    double lo, hi;
    length_range(f->magnitude_low, f->magnitude_high, &lo, &hi);
    double big = fmax(fabs(F[0]), fmax(fabs(F[1]), fabs(F[2])));
    if (!(big > 0)) {
        double sign = magnitude < 0 ? -1.0 : 1.0;
        for (int k = 0; k < 3; k++)
            vector[k] = lo * sign * sh->unit[k];
        return;
    }
    /* Scaled by the largest component so that no square overflows or underflows. */
    double s[3] = {F[0] / big, F[1] / big, F[2] / big};
    double n = sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]), len = big * n;
    if (len >= lo && len <= hi) {
        copy3(vector, F);
        return;
    }
    double m = len < lo ? lo : hi;
    for (int k = 0; k < 3; k++)
        vector[k] = s[k] / n * m;
}

/* ---- releasing ---- */

/* Unlinks and frees one mapping; its force is evaluated again when `remap`. */
static void mapping_release(npsoff_env *env, uint32_t slot, bool remap) {
    rt_ctl *c = env->ctl;
    rt_mapping *p = &c->mappings[slot];
    rt_control *k = &c->controls[p->control];
    rt_force_cold *f = &env->force_cold[p->force];
    if (p->cprev != RT_NONE)
        c->mappings[p->cprev].cnext = p->cnext;
    else
        k->map_head = p->cnext;
    if (p->cnext != RT_NONE)
        c->mappings[p->cnext].cprev = p->cprev;
    else
        k->map_tail = p->cprev;
    if (p->fprev != RT_NONE)
        c->mappings[p->fprev].fnext = p->fnext;
    else
        f->map_head = p->fnext;
    if (p->fnext != RT_NONE)
        c->mappings[p->fnext].fprev = p->fprev;
    else
        f->map_tail = p->fprev;
    uint32_t force = p->force;
    if (f->map_head == RT_NONE) env->forces[force].flags &= ~(uint32_t)RT_F_MAPPED;
    if (p->keys_owned) common_free((void *)p->keys);
    p->keys = NULL;
    p->live = 0;
    c->nmappings--;
    /* A slot whose generation would wrap is retired, so that no handle ever comes back. */
    if (++p->generation != 0) {
        p->cnext = c->free_mapping;
        c->free_mapping = slot;
    }
    if (remap) {
        if (f->map_head == RT_NONE) {
            f->nkeyed = 0;
            memset(f->map_origin, 0, sizeof f->map_origin);
            memset(f->map_vector, 0, sizeof f->map_vector);
            rt_mark_dirty(env, env->forces[force].object);
        } else {
            force_remap(env, force);
        }
    }
}

/* Unlinks and frees one control and its mappings. */
static void control_release(npsoff_env *env, uint32_t slot, bool remap) {
    rt_ctl *c = env->ctl;
    rt_control *k = &c->controls[slot];
    while (k->map_head != RT_NONE)
        mapping_release(env, k->map_head, remap);
    rt_object *o = &env->objects[k->object];
    if (k->prev != RT_NONE)
        c->controls[k->prev].next = k->next;
    else
        o->control_head = k->next;
    if (k->next != RT_NONE)
        c->controls[k->next].prev = k->prev;
    else
        o->control_tail = k->prev;
    if (k->name_owned) common_free((void *)k->def.name);
    k->def.name = NULL;
    k->live = 0;
    c->ncontrols--;
    if (++k->generation != 0) {
        k->next = c->free_control;
        c->free_control = slot;
    }
}

/* The object is going: its forces go next, so none is evaluated again. */
void rt_controls_release(npsoff_env *env, uint32_t object) {
    rt_object *o = &env->objects[object];
    while (o->control_head != RT_NONE)
        control_release(env, o->control_head, false);
}

void rt_force_unmap(npsoff_env *env, uint32_t force) {
    rt_force_cold *f = &env->force_cold[force];
    while (f->map_head != RT_NONE)
        mapping_release(env, f->map_head, false);
    f->nkeyed = 0;
}

void rt_controls_free(npsoff_env *env) {
    if (!env->ctl) return;
    common_free(env->ctl->controls);
    common_free(env->ctl->mappings);
    common_free(env->ctl->scratch);
    common_free(env->ctl);
    env->ctl = NULL;
}

/* ---- objects made from an IR ---- */

npsoff_status rt_check_ir_controls(const npsoff_ir *ir) {
    if ((ir->ncontrols && !ir->controls) || (ir->nmappings && !ir->mappings) || (ir->nkeys && !ir->keys))
        return rt_fail(NPSOFF_ERR_ARGUMENT,
                       "the IR counts %zu controls, %zu mappings and %zu keys but lacks an array",
                       ir->ncontrols, ir->nmappings, ir->nkeys);
    npsoff_status st;
    for (size_t i = 0; i < ir->ncontrols; i++) {
        npsoff_control_def d = control_def_from_ir(&ir->controls[i]);
        if ((st = check_control_def(&d)) != NPSOFF_OK) return rt_refine("control", d.name, i);
    }
    for (size_t i = 0; i < ir->nmappings; i++) {
        const npsoff_mapping *m = &ir->mappings[i];
        if (m->control >= ir->ncontrols || m->force >= ir->nforces)
            return rt_fail(NPSOFF_ERR_ARGUMENT, "mapping %zu: control %u or force %u out of range (%zu, %zu)",
                           i + 1, m->control, m->force, ir->ncontrols, ir->nforces);
        if (m->nkeys && (m->first_key > ir->nkeys || m->nkeys > ir->nkeys - m->first_key))
            return rt_fail(NPSOFF_ERR_ARGUMENT, "mapping %zu: keys %u to %u out of the IR's %zu", i + 1,
                           m->first_key, m->first_key + m->nkeys, ir->nkeys);
        double mats[4][9];
        matrices_from_ir(m, mats);
        if ((st = check_mapping((const double(*)[9])mats, m->key_axis,
                                m->nkeys ? ir->keys + m->first_key : NULL, m->nkeys)) != NPSOFF_OK)
            return rt_refine("mapping", NULL, i);
    }
    return NPSOFF_OK;
}

npsoff_status rt_reserve_controls(npsoff_env *env, const npsoff_ir *ir) {
    if (ir->nforces > SIZE_MAX / 2 || ir->ncontrols > SIZE_MAX / 2)
        return rt_fail(NPSOFF_ERR_LIMIT, "%zu forces and %zu controls: too many", ir->nforces, ir->ncontrols);
    return reserve(env, ir->ncontrols, ir->nmappings, ir->nmappings ? ir->nforces + ir->ncontrols : 0);
}

/* Names and keys stay in the IR, which the object owns.  The object's forces are the last
 * ir->nforces of its list, in IR order (they were just inserted). */
void rt_controls_from_ir(npsoff_env *env, uint32_t object, const npsoff_ir *ir) {
    if (!ir->ncontrols) return;
    rt_ctl *c = env->ctl;
    rt_object *o = &env->objects[object];
    uint32_t *force_slot = c->scratch, *control_slot = c->scratch + ir->nforces;
    for (size_t i = 0; i < ir->ncontrols; i++) {
        npsoff_control_def d = control_def_from_ir(&ir->controls[i]);
        uint32_t s = control_insert(env, object, &d, d.name, false);
        if (ir->nmappings) control_slot[i] = s;
    }
    if (!ir->nmappings) return;
    size_t n = 0;
    for (uint32_t s = o->force_head; s != RT_NONE && n < ir->nforces; s = env->forces[s].next)
        force_slot[n++] = s;
    for (size_t i = 0; i < ir->nmappings; i++) {
        const npsoff_mapping *m = &ir->mappings[i];
        double mats[4][9];
        matrices_from_ir(m, mats);
        mapping_insert(env, control_slot[m->control], force_slot[m->force], (const double(*)[9])mats,
                       m->key_axis, m->nkeys ? ir->keys + m->first_key : NULL, m->nkeys, false);
    }
    for (uint32_t s = o->force_head; s != RT_NONE; s = env->forces[s].next)
        if (env->forces[s].flags & RT_F_MAPPED) force_remap(env, s);
}

/* ---- the API: controls ---- */

npsoff_control_def npsoff_control_default_def(void) {
    npsoff_control_def d;
    memset(&d, 0, sizeof d);
    return d;
}

npsoff_status npsoff_object_add_control(npsoff_env *env, npsoff_object_id obj, const npsoff_control_def *def,
                                        npsoff_control_id *out) {
    if (out) *out = NPSOFF_NULL_CONTROL;
    rt_object *o = rt_object_get(env, obj);
    if (!o) return rt_stale("object");
    if (!def) return rt_null("the control's definition");
    npsoff_status st = check_control_def(def);
    if (st != NPSOFF_OK) return st;
    if ((st = reserve(env, 1, 0, 0)) != NPSOFF_OK) return st;
    char *name = NULL;
    if (def->name && !(name = rt_strdup(def->name, &st))) return st;
    uint32_t slot = control_insert(env, obj.index1 - 1, def, name, name != NULL);
    if (out) *out = control_id(env, slot);
    return NPSOFF_OK;
}

npsoff_status npsoff_object_remove_control(npsoff_env *env, npsoff_control_id control) {
    if (!control_get(env, control)) return rt_stale("control");
    control_release(env, control.index1 - 1, true);
    return NPSOFF_OK;
}

bool npsoff_control_valid(const npsoff_env *env, npsoff_control_id control) {
    return control_get(env, control) != NULL;
}

npsoff_control_id npsoff_object_next_control(const npsoff_env *env, npsoff_object_id obj,
                                             npsoff_control_id prev) {
    const rt_object *o = rt_object_get(env, obj);
    if (!o) return NPSOFF_NULL_CONTROL;
    uint32_t slot;
    if (npsoff_control_is_null(prev)) {
        slot = o->control_head;
    } else {
        const rt_control *k = control_get(env, prev);
        if (!k || k->object != obj.index1 - 1) return NPSOFF_NULL_CONTROL;
        slot = k->next;
    }
    return slot == RT_NONE ? NPSOFF_NULL_CONTROL : control_id(env, slot);
}

npsoff_control_id npsoff_object_find_control(const npsoff_env *env, npsoff_object_id obj, const char *name) {
    const rt_object *o = rt_object_get(env, obj);
    if (!o || !name) return NPSOFF_NULL_CONTROL;
    for (uint32_t s = o->control_head; s != RT_NONE; s = env->ctl->controls[s].next)
        if (env->ctl->controls[s].def.name && strcmp(env->ctl->controls[s].def.name, name) == 0)
            return control_id(env, s);
    return NPSOFF_NULL_CONTROL;
}

npsoff_object_id npsoff_control_object(const npsoff_env *env, npsoff_control_id control) {
    const rt_control *k = control_get(env, control);
    if (!k) return NPSOFF_NULL_OBJECT;
    return (npsoff_object_id){k->object + 1, env->objects[k->object].generation};
}

const char *npsoff_control_name(const npsoff_env *env, npsoff_control_id control) {
    const rt_control *k = control_get(env, control);
    if (!k) return NULL;
    return k->def.name ? k->def.name : "";
}

npsoff_status npsoff_control_get_def(const npsoff_env *env, npsoff_control_id control,
                                     npsoff_control_def *out) {
    const rt_control *k = control_get(env, control);
    if (!k) return rt_stale("control");
    if (!out) return rt_null("the out-definition");
    *out = k->def;
    return NPSOFF_OK;
}

/* Clamps v into [lo, hi] into out; returns whether any component moved. */
static bool clamp3(const double v[3], const double lo[3], const double hi[3], double out[3]) {
    bool moved = false;
    for (int k = 0; k < 3; k++) {
        out[k] = rt_clamp(v[k], lo[k], hi[k]);
        moved |= out[k] != v[k];
    }
    return moved;
}

npsoff_status npsoff_control_set_pose(npsoff_env *env, npsoff_control_id control, const double translation[3],
                                      const double rotation[3], bool *clamped) {
    if (clamped) *clamped = false;
    rt_control *k = control_get(env, control);
    if (!k) return rt_stale("control");
    char b[RT_FMT3];
    if (translation && !rt_finite3(translation)) {
        rt_fmt3(b, sizeof b, translation);
        return rt_fail(NPSOFF_ERR_ARGUMENT, "control translation %s m: must be finite", b);
    }
    if (rotation && !rt_finite3(rotation)) {
        rt_fmt3(b, sizeof b, rotation);
        return rt_fail(NPSOFF_ERR_ARGUMENT, "control rotation %s rad: must be finite", b);
    }
    double t[3], r[3];
    bool clip = false;
    copy3(t, k->translation);
    copy3(r, k->rotation);
    if (translation) clip |= clamp3(translation, k->def.translation_lower, k->def.translation_upper, t);
    if (rotation) clip |= clamp3(rotation, k->def.rotation_lower, k->def.rotation_upper, r);
    bool changed = false;
    for (int j = 0; j < 3; j++)
        changed |= t[j] != k->translation[j] || r[j] != k->rotation[j];
    if (clamped) *clamped = clip;
    if (!changed) return NPSOFF_OK;
    copy3(k->translation, t);
    copy3(k->rotation, r);
    /* A force mapped twice by this control is evaluated twice: harmless, and rarer than the
     * bookkeeping that would avoid it. */
    for (uint32_t s = k->map_head; s != RT_NONE; s = env->ctl->mappings[s].cnext)
        force_remap(env, env->ctl->mappings[s].force);
    return NPSOFF_OK;
}

npsoff_status npsoff_control_get_pose(const npsoff_env *env, npsoff_control_id control, double translation[3],
                                      double rotation[3]) {
    const rt_control *k = control_get(env, control);
    if (!k) return rt_stale("control");
    if (translation) copy3(translation, k->translation);
    if (rotation) copy3(rotation, k->rotation);
    return NPSOFF_OK;
}

/* ---- the API: mappings ---- */

npsoff_mapping_def npsoff_mapping_default_def(void) {
    npsoff_mapping_def d;
    memset(&d, 0, sizeof d);
    d.control = NPSOFF_NULL_CONTROL;
    d.force = NPSOFF_NULL_FORCE;
    d.key_axis = NPSOFF_KEY_NONE;
    return d;
}

npsoff_status npsoff_object_add_mapping(npsoff_env *env, npsoff_object_id obj, const npsoff_mapping_def *def,
                                        npsoff_mapping_id *out) {
    if (out) *out = NPSOFF_NULL_MAPPING;
    if (!rt_object_get(env, obj)) return rt_stale("object");
    if (!def) return rt_null("the mapping's definition");
    const rt_control *k = control_get(env, def->control);
    const rt_force *f = force_get(env, def->force);
    if (!k || !f) return rt_stale(!k ? "mapping's control" : "mapping's force");
    if (k->object != obj.index1 - 1 || f->object != obj.index1 - 1)
        return rt_fail(NPSOFF_ERR_ARGUMENT, "the mapping's %s belongs to another object",
                       k->object != obj.index1 - 1 ? "control" : "force");
    double mats[4][9];
    memcpy(mats[M_ROT_ORIGIN], def->rot_to_force_origin, sizeof mats[0]);
    memcpy(mats[M_ROT_VECTOR], def->rot_to_force_vector, sizeof mats[0]);
    memcpy(mats[M_TRANS_ORIGIN], def->trans_to_force_origin, sizeof mats[0]);
    memcpy(mats[M_TRANS_VECTOR], def->trans_to_force_vector, sizeof mats[0]);
    npsoff_status st = check_mapping((const double(*)[9])mats, def->key_axis, def->keys, def->nkeys);
    if (st != NPSOFF_OK) return st;
    if ((st = reserve(env, 0, 1, 0)) != NPSOFF_OK) return st;
    npsoff_mapping_key *keys = NULL;
    if (def->nkeys) {
        if (!(keys = common_calloc(def->nkeys, sizeof *keys))) return rt_nomem("copying the key poses");
        memcpy(keys, def->keys, def->nkeys * sizeof *keys);
    }
    uint32_t fslot = def->force.index1 - 1;
    uint32_t slot = mapping_insert(env, def->control.index1 - 1, fslot, (const double(*)[9])mats,
                                   def->key_axis, keys, (uint32_t)def->nkeys, keys != NULL);
    force_remap(env, fslot);
    if (out) *out = (npsoff_mapping_id){slot + 1, env->ctl->mappings[slot].generation};
    return NPSOFF_OK;
}

npsoff_status npsoff_object_remove_mapping(npsoff_env *env, npsoff_mapping_id mapping) {
    if (!mapping_get(env, mapping)) return rt_stale("mapping");
    mapping_release(env, mapping.index1 - 1, true);
    return NPSOFF_OK;
}

bool npsoff_mapping_valid(const npsoff_env *env, npsoff_mapping_id mapping) {
    return mapping_get(env, mapping) != NULL;
}
