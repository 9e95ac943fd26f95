/* ghost.c - remote entities in a runtime environment: each a kinematic object placed at its
 * dead-reckoned state (runtime.h, "kinematic objects"), and Detonation PDUs near local objects
 * fired as the runtime's explosions by the magnitude rule of docs/dis.md. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "dis_internal.h"
#include "npsoff/contact.h"

/* ---- models ---- */

/* A stand-in's size by kind and domain when no model is registered: a typical member's length
 * (X), height (Y) and breadth (Z), metres (docs/dis.md, "Ghosts"). */
static void standin_extent(const npsoff_dis_entity_type *t, double e[3]) {
    static const struct {
        int kind, domain;
        double x, y, z;
    } sizes[] = {
        {1, 1, 7, 3, 3.5},      /* land platform: a tank, a truck */
        {1, 2, 15, 5, 10},      /* air platform: a fighter */
        {1, 3, 50, 15, 10},     /* surface platform: a patrol boat */
        {1, 4, 70, 10, 10},     /* subsurface platform: a submarine */
        {1, 5, 10, 10, 10},     /* space platform */
        {2, -1, 3, 0.3, 0.3},   /* munition */
        {3, -1, 0.5, 1.8, 0.5}, /* life form */
    };
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++)
        if (sizes[i].kind == t->kind && (sizes[i].domain < 0 || sizes[i].domain == t->domain)) {
            e[0] = sizes[i].x, e[1] = sizes[i].y, e[2] = sizes[i].z;
            return;
        }
    e[0] = e[1] = e[2] = 5;
}

static bool type_matches(const npsoff_dis_entity_type *pattern, const npsoff_dis_entity_type *t) {
    return pattern->kind == t->kind && pattern->domain == t->domain && pattern->country == t->country &&
           pattern->category == t->category &&
           (pattern->subcategory == 0 || pattern->subcategory == t->subcategory);
}

const npsoff_dis_ghost_model *npsoff_dis_ghost_model_find(const npsoff_dis_ghost_model *models, size_t n,
                                                          const npsoff_dis_entity_type *type) {
    const npsoff_dis_ghost_model *best = NULL;
    for (size_t i = 0; models && i < n; i++)
        if (type_matches(&models[i].type, type) &&
            (!best || models[i].type.subcategory > best->type.subcategory))
            best = &models[i];
    return best;
}

static void ghost_def(const npsoff_dis_remote *r, const npsoff_dis_ghost_model *m, npsoff_object_def *d) {
    if (m && m->ir) {
        /* Its physique from the model; its state, sleep and bounds are its owner's business. */
        npsoff_object_def_from_ir(m->ir, d);
        d->asleep = false;
        memset(d->position, 0, sizeof d->position);
        memset(d->orientation, 0, sizeof d->orientation);
        memset(d->linear_velocity, 0, sizeof d->linear_velocity);
        memset(d->angular_velocity, 0, sizeof d->angular_velocity);
    } else {
        double e[3];
        if (m)
            memcpy(e, m->extent, sizeof e);
        else
            standin_extent(&r->type, e);
        npsoff_object_def base = npsoff_object_default_def();
        *d = base;
        /* A solid box of 100 kg/m^3 (a vehicle is mostly air): the mass matters only to a
         * contact model. */
        d->mass = e[0] * e[1] * e[2] * 100;
        if (!(d->mass > 0)) d->mass = 1;
        memset(d->inertia, 0, sizeof d->inertia);
        d->inertia[0][0] = d->mass * (e[1] * e[1] + e[2] * e[2]) / 12;
        d->inertia[1][1] = d->mass * (e[0] * e[0] + e[2] * e[2]) / 12;
        d->inertia[2][2] = d->mass * (e[0] * e[0] + e[1] * e[1]) / 12;
        for (int k = 0; k < 3; k++)
            if (!(d->inertia[k][k] > 0)) d->inertia[k][k] = 1;
        memcpy(d->bounding_extent, e, sizeof e);
        d->bounding_radius = 0.5 * sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
    }
    for (int k = 0; k < 3; k++) {
        d->position_lower[k] = d->orientation_lower[k] = d->linear_velocity_lower[k] =
            d->angular_velocity_lower[k] = -INFINITY;
        d->position_upper[k] = d->orientation_upper[k] = d->linear_velocity_upper[k] =
            d->angular_velocity_upper[k] = INFINITY;
    }
}

/* A ghost collides (docs/dis.md, "Ghosts"): with its model's shape when the model has one a
 * moving body can have (sphere, box, ellipsoid, hull), else with the box of its bounding
 * extents about its origin.  Elasticity 1 and friction 1, as the ground: two objects' values
 * combine as the smaller (docs/contact.md 5), so a local object meets a ghost with its own. */
static npsoff_status ghost_collision(npsoff_env *env, npsoff_object_id g, const npsoff_dis_ghost_model *m,
                                     const npsoff_object_def *d) {
    npsoff_collision_def c = npsoff_collision_default_def();
    npsoff_status st = NPSOFF_OK;
    if (m && m->ir) {
        st = npsoff_collision_def_from_ir(m->ir, &c);
        if (st != NPSOFF_OK) return st;
        if (c.shape == NPSOFF_SHAPE_POLYGONS || c.shape == NPSOFF_SHAPE_PLANE) {
            npsoff_collision_def_release(&c);
            c = npsoff_collision_default_def();
        }
        c.is_static = false;
    }
    if (c.shape == NPSOFF_SHAPE_NONE) {
        c.shape = NPSOFF_SHAPE_BOX;
        memset(c.center, 0, sizeof c.center);
        for (int k = 0; k < 3; k++)
            c.half_extent[k] = d->bounding_extent[k] > 0 ? 0.5 * d->bounding_extent[k] : 0.5;
    }
    c.friction = 1;
    st = npsoff_object_set_collision(env, g, &c);
    npsoff_collision_def_release(&c);
    if (st == NPSOFF_OK) st = npsoff_object_set_elasticity(env, g, 1);
    return st;
}

/* The remote's state at `now` in the world frame, as the runtime takes it. */
static bool world_state(const npsoff_dis_remote *r, const npsoff_dis_frame *frame, double now,
                        npsoff_object_state *s) {
    npsoff_dis_motion m;
    npsoff_dis_remote_at(r, now, &m);
    npsoff_dis_geocentric_to_world(frame, m.position, s->position);
    npsoff_dis_geocentric_to_quat(frame, m.orientation, s->orientation);
    npsoff_dis_geocentric_vector_to_world(frame, m.velocity, s->linear_velocity);
    npsoff_dis_body_to_object(m.angular_velocity, s->angular_velocity);
    return dis_finite3(s->position) && dis_finite3(s->linear_velocity) && dis_finite3(s->angular_velocity);
}

npsoff_status npsoff_dis_ghosts_sync(npsoff_dis_table *table, npsoff_env *env, const npsoff_dis_frame *frame,
                                     double now, const npsoff_dis_ghost_model *models, size_t nmodels) {
    if (!table || !env || !frame) return NPSOFF_ERR_ARGUMENT;
    size_t cursor = 0;
    const npsoff_dis_remote *r;
    npsoff_status worst = NPSOFF_OK;
    while ((r = npsoff_dis_table_next(table, &cursor)) != NULL) {
        npsoff_object_state s;
        if (!world_state(r, frame, now, &s)) continue;
        npsoff_object_id g = r->ghost;
        if (npsoff_object_is_null(g) || !npsoff_object_valid(env, g)) {
            npsoff_object_def d;
            ghost_def(r, npsoff_dis_ghost_model_find(models, nmodels, &r->type), &d);
            char name[32];
            if (r->marking[0])
                snprintf(name, sizeof name, "%s", r->marking);
            else
                snprintf(name, sizeof name, "%u:%u:%u", r->id.site, r->id.application, r->id.entity);
            d.name = name;
            npsoff_status st = npsoff_env_add_object(env, &d, &g);
            if (st == NPSOFF_OK) st = npsoff_object_set_kinematic(env, g, true);
            if (st == NPSOFF_OK)
                st = ghost_collision(env, g, npsoff_dis_ghost_model_find(models, nmodels, &r->type), &d);
            if (st != NPSOFF_OK) {
                worst = st;
                continue;
            }
            npsoff_dis_table_set_ghost(table, r->id, g);
        }
        npsoff_status st = npsoff_object_set_state(env, g, &s);
        if (st != NPSOFF_OK) worst = st;
    }
    return worst;
}

void npsoff_dis_ghost_remove(npsoff_env *env, const npsoff_dis_remote *r) {
    if (env && r && !npsoff_object_is_null(r->ghost)) npsoff_env_remove_object(env, r->ghost);
}

/* ---- detonations ---- */

/* Kinney, G. F. and Graham, K. J., Explosive Shocks in Air, 2nd ed., Springer 1985, eq. 6-2: the
 * peak incident overpressure of a TNT blast in air at sea level, over the ambient pressure, at
 * scaled distance z = R / W^(1/3) (m/kg^(1/3)). */
double npsoff_dis_kinney_graham(double z) {
    const double ambient = 101325.0; /* Pa, the standard atmosphere at sea level */
    double a = z / 4.5, b = z / 0.048, c = z / 0.32, d = z / 1.35;
    return ambient * 808 * (1 + a * a) / sqrt((1 + b * b) * (1 + c * c) * (1 + d * d));
}

double npsoff_dis_blast_magnitude(double tnt_kg) {
    if (!(tnt_kg > 0) || !isfinite(tnt_kg)) return 0;
    return npsoff_dis_kinney_graham(1.0) * cbrt(tnt_kg * tnt_kg);
}

double npsoff_dis_blast_tnt(double magnitude) {
    double m = fabs(magnitude);
    if (!(m > 0) || !isfinite(m)) return 0;
    double r = m / npsoff_dis_kinney_graham(1.0);
    return r * sqrt(r);
}

npsoff_dis_blast_def npsoff_dis_blast_default_def(void) {
    npsoff_dis_blast_def d = {100, 1};
    return d;
}

/* The TNT equivalent a Detonation PDU says, by its descriptor. */
static double tnt_of(const npsoff_dis_detonation *d, const npsoff_dis_blast_def *def) {
    unsigned kind = d->header.version == 6 ? 0u : (unsigned)(d->header.status >> 4) & 3u;
    if (kind == NPSOFF_DIS_DETONATION_EXPLOSION) return d->explosive_force > 0 ? d->explosive_force : 0;
    return def->munition_tnt * (d->quantity > 1 ? d->quantity : 1);
}

npsoff_status npsoff_dis_detonate(npsoff_env *env, const npsoff_dis_frame *frame,
                                  const npsoff_dis_detonation *d, const npsoff_dis_blast_def *def,
                                  bool *fired, npsoff_explosion_report *report) {
    if (fired) *fired = false;
    if (!env || !frame || !d) return NPSOFF_ERR_ARGUMENT;
    npsoff_dis_blast_def b = def ? *def : npsoff_dis_blast_default_def();
    if (!(b.range >= 0) || !(b.munition_tnt >= 0)) return NPSOFF_ERR_ARGUMENT;
    double w[3];
    npsoff_dis_geocentric_to_world(frame, d->location, w);
    if (!dis_finite3(w)) return NPSOFF_ERR_ARGUMENT;
    bool near = false;
    for (npsoff_object_id id = npsoff_env_next_object(env, NPSOFF_NULL_OBJECT);
         !npsoff_object_is_null(id) && !near; id = npsoff_env_next_object(env, id)) {
        if (npsoff_object_flags_get(env, id) &
            (NPSOFF_OBJECT_KINEMATIC | NPSOFF_OBJECT_ASLEEP | NPSOFF_OBJECT_FROZEN))
            continue;
        double c[3], radius = 0, lat, lon, vert;
        if (npsoff_object_get(env, id, NPSOFF_WORLD_CENTER_OF_MASS, c) != NPSOFF_OK) continue;
        npsoff_object_bounds(env, id, &radius, &lat, &lon, &vert);
        double dx[3] = {c[0] - w[0], c[1] - w[1], c[2] - w[2]};
        near = dis_norm(dx) <= b.range + (radius > 0 ? radius : 0);
    }
    if (!near) return NPSOFF_OK;
    npsoff_explosion_def e = npsoff_explosion_default_def();
    memcpy(e.origin, w, sizeof w);
    e.magnitude = npsoff_dis_blast_magnitude(tnt_of(d, &b));
    npsoff_status st = npsoff_env_explode(env, &e, report);
    if (st == NPSOFF_OK && fired) *fired = true;
    return st;
}
