/* deform.c - deforming forces in the environment (docs/deforming.md, section 5): firing an
 * explosion at objects' polygons, breaking polygons into shards that fly as small bodies,
 * bending them on a damped spring, the mass an object loses, and the views a renderer reads.
 * The geometry is shatter.c's and the spring spring.c's; this file keeps the state.
 *
 * An explosion is planned, reserved, then committed: every shard is cut and every array grown
 * before anything changes, so running out of memory leaves the environment as it was.  The
 * step (rt_deform_step) only moves what exists: it never allocates. */
#include <float.h>
#include <math.h>
#include <string.h>

#include "../common/alloc.h"
#include "../common/inertia.h"
#include "rt_internal.h"
#include "shatter.h"
#include "spring.h"

/* The skin (docs/deforming.md, section 5.3) is this much lighter than the heaviest the body's
 * tensor admits, so that the core left when every polygon has broken is a body with a mass
 * and a positive definite tensor of its own: a frame stripped of every polygon must still be a
 * body the integrators can move. */
#define DEFORM_CORE_FRACTION 1e-3
/* A bend is over, and its polygon intact again, when its offset is below this fraction of the
 * polygon's size (the square root of its area) and its speed below that size times omega_n. */
#define DEFORM_REST 1e-9
/* A deforming force is spent when the time since it fired is its duration within rounding of
 * the running sum of steps. */
#define DEFORM_SPENT_SLACK 1e-9

/* ---- state ---- */

/* The half of a bend the API does not show: its spring and the exact step for the last dt. */
typedef struct rt_spring {
    spring_def def;
    spring_transition tr;
    double tr_dt;          /* the dt tr was made for; 0 before the first step */
    double rest_x, rest_v; /* below both the bend is over */
} rt_spring;

struct rt_deform {
    uint32_t npolygons;
    uint8_t *state;    /* npsoff_polygon_state per polygon */
    uint32_t *bend_of; /* per polygon: its index in bends, or NPSOFF_NONE */
    double *area;      /* per polygon, m^2; 0 for one that cannot be hit (degenerate) */
    double sigma;      /* kg/m^2: the skin's density, fixed when first needed (skin_density) */
    bool sigma_known;  /* false until then, and again after the API reshaped the object */
    size_t nbroken;
    npsoff_bend *bends; /* public half of each bend */
    rt_spring *springs; /* private half, same index */
    size_t nbends, bend_cap;
    uint32_t bending_pos; /* position in rt_deform_env.bending, or RT_NONE */
};

/* A deforming force that fired and has not been spent yet. */
typedef struct rt_burn {
    uint32_t force, generation;
    double start, duration; /* when it fired (environment time) and how long it burns, s */
} rt_burn;

struct rt_deform_env {
    /* The shards, one array per field (the step streams through the first six). */
    size_t nshards, shard_cap;
    void *shard_block;
    double *px, *py, *pz, *vx, *vy, *vz, *mass, *area;
    double *rel;    /* 9 per shard: corners less the centroid, world (no spin) */
    double *tri;    /* 9 per shard: the world corners, rewritten every step */
    double *normal; /* 3 per shard */
    npsoff_object_id *source;
    uint32_t *polygon;
    rt_burn *burn;
    size_t nburn, burn_cap;
    uint32_t *bending; /* object slots with bends, so the step visits only those */
    size_t nbending, bending_cap;
    npsoff_deform_stats stats; /* explosions and totals; shards and bends filled on read */
};

/* ---- small helpers ---- */

static void cross(const double a[3], const double b[3], double out[3]) {
    double x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2], z = a[0] * b[1] - a[1] * b[0];
    out[0] = x, out[1] = y, out[2] = z;
}

static void mat_apply(const double r[3][3], const double v[3], double out[3]) {
    for (int i = 0; i < 3; i++)
        out[i] = r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2];
}

static double max_abs3(const double v[3]) { return fmax(fabs(v[0]), fmax(fabs(v[1]), fabs(v[2]))); }

static npsoff_object_id object_id(const npsoff_env *env, uint32_t slot) {
    return (npsoff_object_id){slot + 1, env->objects[slot].generation};
}

/* The environment's half, made on the first explosion. */
static npsoff_status denv_get(npsoff_env *env, rt_deform_env **out) {
    if (!env->deform) env->deform = common_calloc(1, sizeof *env->deform);
    *out = env->deform;
    return env->deform ? NPSOFF_OK : rt_nomem("for the shards");
}

/* Room for `more` shards: a new block with every array, the old contents copied; all or
 * nothing. */
static npsoff_status reserve_shards(rt_deform_env *de, size_t more) {
    if (more > SIZE_MAX / 2 - de->nshards) return rt_nomem("for the shards");
    size_t need = de->nshards + more;
    if (need <= de->shard_cap) return NPSOFF_OK;
    size_t cap = de->shard_cap ? de->shard_cap : 64;
    while (cap < need)
        cap *= 2;
    /* 8 scalars, rel, tri and normal: 29 doubles; then the source handle and the polygon. */
    const size_t per = 29 * sizeof(double) + sizeof(npsoff_object_id) + sizeof(uint32_t);
    if (cap > SIZE_MAX / per) return rt_nomem("for the shards");
    unsigned char *block = common_malloc(cap * per);
    if (!block) return rt_nomem("for the shards");
    double *d = (double *)block;
    double **scalars[8] = {&de->px, &de->py, &de->pz, &de->vx, &de->vy, &de->vz, &de->mass, &de->area};
    size_t n = de->nshards;
    for (int f = 0; f < 8; f++, d += cap) {
        if (n) memcpy(d, *scalars[f], n * sizeof(double));
        *scalars[f] = d;
    }
    double **wide[3] = {&de->rel, &de->tri, &de->normal};
    const size_t width[3] = {9, 9, 3};
    for (int f = 0; f < 3; f++) {
        if (n) memcpy(d, *wide[f], n * width[f] * sizeof(double));
        *wide[f] = d;
        d += cap * width[f];
    }
    npsoff_object_id *src = (npsoff_object_id *)d;
    if (n) memcpy(src, de->source, n * sizeof *src);
    uint32_t *poly = (uint32_t *)(src + cap);
    if (n) memcpy(poly, de->polygon, n * sizeof *poly);
    de->source = src;
    de->polygon = poly;
    common_free(de->shard_block);
    de->shard_block = block;
    de->shard_cap = cap;
    return NPSOFF_OK;
}

/* ---- an object's polygons ---- */

/* The area of polygon p: half its Newell vector, taken about its first corner so that
 * far-away polygons keep their digits; 0 when it has fewer than 3 corners or one out of range. */
static double polygon_area(const npsoff_ir *ir, const npsoff_polygon *p) {
    const uint32_t *c = npsoff_polygon_corners(ir, p);
    if (!c) return 0;
    const double *o = ir->vertices[c[0]];
    double n[3] = {0, 0, 0};
    for (uint32_t i = 1; i + 1 < p->count; i++) {
        const double *a = ir->vertices[c[i]], *b = ir->vertices[c[i + 1]];
        double u[3] = {a[0] - o[0], a[1] - o[1], a[2] - o[2]}, v[3] = {b[0] - o[0], b[1] - o[1], b[2] - o[2]},
               w[3];
        cross(u, v, w);
        n[0] += w[0], n[1] += w[1], n[2] += w[2];
    }
    double a = 0.5 * sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    return isfinite(a) ? a : 0;
}

static npsoff_status deform_new(const npsoff_ir *ir, rt_deform **out) {
    *out = NULL;
    if (ir->npolygons > UINT32_MAX - 1)
        return rt_fail(NPSOFF_ERR_LIMIT, "%zu polygons: a deforming object has at most %u", ir->npolygons,
                       UINT32_MAX - 1);
    size_t n = ir->npolygons;
    rt_deform *d = common_calloc(1, sizeof *d);
    if (!d) return rt_nomem("for an object's polygon states");
    unsigned char *block = common_malloc(n * (sizeof(double) + sizeof(uint32_t) + 1));
    if (!block) {
        common_free(d);
        return rt_nomem("for an object's polygon states");
    }
    d->area = (double *)block;
    d->bend_of = (uint32_t *)(d->area + n);
    d->state = (uint8_t *)(d->bend_of + n);
    d->npolygons = (uint32_t)n;
    d->bending_pos = RT_NONE;
    for (size_t p = 0; p < n; p++) {
        d->area[p] = polygon_area(ir, &ir->polygons[p]);
        d->bend_of[p] = NPSOFF_NONE;
        d->state[p] = NPSOFF_POLYGON_INTACT;
    }
    *out = d;
    return NPSOFF_OK;
}

static void deform_free(rt_deform *d) {
    if (!d) return;
    common_free(d->area); /* the block */
    common_free(d->bends);
    common_free(d->springs);
    common_free(d);
}

static npsoff_status reserve_bends(rt_deform *d, size_t more) {
    size_t need = d->nbends + more;
    if (need <= d->bend_cap) return NPSOFF_OK;
    size_t cap = d->bend_cap, cap2 = d->bend_cap;
    if (common_grow((void **)&d->bends, &cap, need, sizeof *d->bends) != 0 ||
        common_grow((void **)&d->springs, &cap2, need, sizeof *d->springs) != 0)
        return rt_nomem("for the bent polygons");
    /* Both grew from the same capacity by the same doubling. */
    d->bend_cap = cap < cap2 ? cap : cap2;
    return NPSOFF_OK;
}

static void bend_remove(rt_deform *d, uint32_t polygon) {
    uint32_t j = d->bend_of[polygon];
    size_t last = d->nbends - 1;
    if (j != last) {
        d->bends[j] = d->bends[last];
        d->springs[j] = d->springs[last];
        d->bend_of[d->bends[j].polygon] = j;
    }
    d->bend_of[polygon] = NPSOFF_NONE;
    d->nbends--;
}

static void bending_remove(rt_deform_env *de, npsoff_env *env, rt_deform *d) {
    uint32_t pos = d->bending_pos;
    uint32_t moved = de->bending[--de->nbending];
    de->bending[pos] = moved;
    env->objects[moved].deform->bending_pos = pos;
    d->bending_pos = RT_NONE;
}

/* The spring of a polygon whose point of impact carries mass m: the file's constants, or the
 * defaults of formats/npsoff.md section 8 for those it left out. */
static spring_def spring_for(const npsoff_physics *ph, double m) {
    spring_def s = spring_default_def(m);
    if (!(ph->computed & NPSOFF_COMPUTED_BEND_STIFFNESS) && ph->bend_stiffness > 0) s.ks = ph->bend_stiffness;
    if (!(ph->computed & NPSOFF_COMPUTED_BEND_DAMPING))
        s.kd = ph->bend_damping;
    else
        s.kd = 2 * sqrt(s.ks * m);
    return s;
}

/* ---- planning an explosion ---- */

/* One polygon that breaks or bends. */
typedef struct plan_poly {
    uint32_t polygon;
    shatter_effect effect;
    shatter_shard *shards; /* BREAK: owned until committed */
    size_t nshards;
    double impact[3], dv[3]; /* BEND, object frame */
    spring_def spring;
} plan_poly;

typedef struct plan_obj {
    uint32_t slot;
    rt_deform *fresh;    /* made for this explosion: attached on commit, else freed */
    size_t first, count; /* its entries in polys */
    size_t new_bends;
    double sigma; /* the skin's density this explosion uses (kept on commit) */
    /* The impulse on the polygons that bend or are only pushed, which the rigid body takes:
     * its sum and its moment about the object frame's origin, object frame. */
    double impulse[3], moment[3];
} plan_obj;

typedef struct plan {
    plan_poly *polys;
    size_t npolys, polys_cap;
    plan_obj *objs;
    size_t nobjs, objs_cap;
    double (*pts)[3]; /* one polygon's corners */
    size_t pts_cap;
    size_t nshards;
    npsoff_explosion_report rep;
    bool no_body; /* an impact's damage: the contact gave the body its impulse already */
} plan;

static void plan_release(plan *pl) {
    for (size_t i = 0; i < pl->npolys; i++)
        common_free(pl->polys[i].shards);
    for (size_t i = 0; i < pl->nobjs; i++)
        deform_free(pl->objs[i].fresh);
    common_free(pl->polys);
    common_free(pl->objs);
    common_free(pl->pts);
    memset(pl, 0, sizeof *pl);
}

/* The longest edge a shard of this object may have. */
static double max_edge_for(const npsoff_env *env, const rt_object *o, double asked) {
    if (asked > 0) return asked;
    if (env->shard_max_edge > 0) return env->shard_max_edge;
    return o->radius > 0 ? 0.5 * o->radius : INFINITY;
}

/* A magnitude that overflowed, brought back to the largest finite one (NaN stays NaN): an
 * absurd blast gives an absurd but finite push, never an infinity that meets an infinite
 * threshold or a velocity that is no number. */
static double sat(double x) { return x > DBL_MAX ? DBL_MAX : x < -DBL_MAX ? -DBL_MAX : x; }

/* Polygon p's area centroid and its second moment about c (object frame): its fan from the
 * first corner, each triangle's area signed by the polygon's Newell normal, so that a concave
 * polygon's fan adds up right.  A triangle of area A with corners v (less c), s = v0 + v1 + v2:
 * first moment A s / 3, second moment (A / 12) (sum v v^T + s s^T). */
static void polygon_moments(const npsoff_ir *ir, uint32_t p, const double c[3], double *area, double first[3],
                            double second[3][3]) {
    const npsoff_polygon *poly = &ir->polygons[p];
    const uint32_t *cr = npsoff_polygon_corners(ir, poly);
    *area = 0;
    memset(first, 0, 3 * sizeof(double));
    memset(second, 0, 9 * sizeof(double));
    if (!cr) return;
    double v0[3], n[3] = {0, 0, 0};
    const double *o = ir->vertices[cr[0]];
    for (uint32_t i = 1; i + 1 < poly->count; i++) {
        const double *a = ir->vertices[cr[i]], *b = ir->vertices[cr[i + 1]];
        double u[3] = {a[0] - o[0], a[1] - o[1], a[2] - o[2]}, w[3] = {b[0] - o[0], b[1] - o[1], b[2] - o[2]},
               t[3];
        cross(u, w, t);
        n[0] += t[0], n[1] += t[1], n[2] += t[2];
    }
    double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(len > 0) || !isfinite(len)) return;
    for (int k = 0; k < 3; k++) {
        n[k] /= len;
        v0[k] = o[k] - c[k];
    }
    for (uint32_t i = 1; i + 1 < poly->count; i++) {
        double v1[3], v2[3], e1[3], e2[3], t[3], sum[3];
        for (int k = 0; k < 3; k++) {
            v1[k] = ir->vertices[cr[i]][k] - c[k];
            v2[k] = ir->vertices[cr[i + 1]][k] - c[k];
            e1[k] = v1[k] - v0[k];
            e2[k] = v2[k] - v0[k];
        }
        cross(e1, e2, t);
        double at = 0.5 * (t[0] * n[0] + t[1] * n[1] + t[2] * n[2]);
        *area += at;
        for (int k = 0; k < 3; k++)
            sum[k] = v0[k] + v1[k] + v2[k];
        for (int r = 0; r < 3; r++) {
            first[r] += at * sum[r] / 3;
            for (int q = 0; q < 3; q++)
                second[r][q] += at / 12 * (v0[r] * v0[q] + v1[r] * v1[q] + v2[r] * v2[q] + sum[r] * sum[q]);
        }
    }
}

/* The least eigenvalue of a symmetric second moment (xx, xy, xz, yy, yz, zz), or -INFINITY. */
static double least_eigen(const double s[6]) {
    double e[3], v[3][3];
    if (!common_sym3_eigen(s, e, v)) return -INFINITY;
    return fmin(e[0], fmin(e[1], e[2]));
}

/* The skin's areal density (docs/deforming.md, section 5.3).  The body (mass M, centre c,
 * second moment S = tr(I)/2 E - I about c) is a skin of uniform density over the polygons
 * not broken and a core.  A skin of mass mu, area A, centroid c + d and second moment mu Q
 * about c leaves a core of mass M - mu whose second moment about its own centre is
 *     S_core(mu) = S - mu Q - mu^2 / (M - mu) d d^T,
 * which a body can have while it is positive semi-definite; S_core only shrinks as mu grows,
 * so the heaviest skin mu* is found by bisection on [0, M).  The skin is (1 - 1e-3) mu*: for a
 * body whose tensor is its skin's (a shell) that is 0.999 M, every polygon its area share; for
 * a solid it is what the solid can hold at its surface (0.5994 M for a cube).  0 when no skin
 * fits (a flat tensor, a skin far outside a compact one): then nothing of it can break. */
static double skin_density(const rt_object *o, const rt_deform *d, const npsoff_ir *ir) {
    double area = 0, fan = 0, first[3] = {0, 0, 0}, second[3][3] = {{0}};
    for (uint32_t p = 0; p < d->npolygons; p++) {
        if (d->state[p] == NPSOFF_POLYGON_BROKEN || !(d->area[p] > 0)) continue;
        double a, f[3], q[3][3];
        polygon_moments(ir, p, o->com, &a, f, q);
        area += d->area[p];
        fan += a;
        for (int r = 0; r < 3; r++) {
            first[r] += f[r];
            for (int c = 0; c < 3; c++)
                second[r][c] += q[r][c];
        }
    }
    if (!(area > 0) || !(fan > 0)) return 0;
    double inertia[3][3], dbar[3], s[6], qbar[6];
    rt_inertia_unpack(o->inertia, inertia);
    double half = 0.5 * (inertia[0][0] + inertia[1][1] + inertia[2][2]);
    static const int at[6][2] = {{0, 0}, {0, 1}, {0, 2}, {1, 1}, {1, 2}, {2, 2}};
    for (int k = 0; k < 3; k++)
        dbar[k] = first[k] / fan;
    for (int k = 0; k < 6; k++) {
        int r = at[k][0], c = at[k][1];
        s[k] = (r == c ? half : 0) - inertia[r][c];
        qbar[k] = second[r][c] / fan;
    }
    /* A core is possible while its least eigenvalue is no lower than the body's own (a tensor
     * the rule accepted may be short of semi-definite by its tolerance) less rounding. */
    const double mass = o->mass, allowed = fmin(least_eigen(s), 0) - 1e-13 * half;
    double lo = 0, hi = mass;
    for (int i = 0; i < 64; i++) {
        double mu = 0.5 * (lo + hi), core[6], g = mu * mu / (mass - mu);
        for (int k = 0; k < 6; k++)
            core[k] = s[k] - mu * qbar[k] - g * dbar[at[k][0]] * dbar[at[k][1]];
        if (least_eigen(core) >= allowed)
            lo = mu;
        else
            hi = mu;
    }
    return (1 - DEFORM_CORE_FRACTION) * lo / area;
}

/* A polygon that bends, is only pushed, or should break and cannot: the rigid body takes its
 * impulse j and its moment m about the object frame's origin. */
static void body_takes(plan_obj *po, const double j[3], const double m[3]) {
    for (int k = 0; k < 3; k++) {
        po->impulse[k] = sat(po->impulse[k] + j[k]);
        po->moment[k] = sat(po->moment[k] + m[k]);
    }
}

/* What a blast at `origin` (object frame) does to every polygon of one object, cut and
 * counted but not yet applied. */
static npsoff_status plan_object(npsoff_env *env, plan *pl, uint32_t slot, const double origin[3],
                                 double magnitude, double duration, double max_edge) {
    rt_object *o = &env->objects[slot];
    const npsoff_ir *ir = o->ir;
    if (!ir || ir->npolygons == 0 || !ir->polygons) return NPSOFF_OK;
    if (common_grow((void **)&pl->objs, &pl->objs_cap, pl->nobjs + 1, sizeof *pl->objs) != 0)
        return rt_nomem("planning an explosion");
    plan_obj *po = &pl->objs[pl->nobjs++];
    memset(po, 0, sizeof *po);
    po->slot = slot;
    po->first = pl->npolys;
    rt_deform *d = o->deform;
    if (!d) {
        npsoff_status st = deform_new(ir, &po->fresh);
        if (st != NPSOFF_OK) return st;
        d = po->fresh;
    }
    po->sigma = d->sigma_known && !(o->flags & RT_RESHAPED) ? d->sigma : skin_density(o, d, ir);
    shatter_def sdef = shatter_default_def();
    memcpy(sdef.blast.origin, origin, sizeof sdef.blast.origin);
    sdef.blast.magnitude = magnitude;
    sdef.duration = duration;
    sdef.max_edge = max_edge_for(env, o, max_edge);
    bool reached = false;
    for (uint32_t p = 0; p < d->npolygons; p++) {
        if (d->state[p] == NPSOFF_POLYGON_BROKEN || !(d->area[p] > 0)) continue;
        const npsoff_polygon *poly = &ir->polygons[p];
        if (common_grow((void **)&pl->pts, &pl->pts_cap, poly->count, sizeof *pl->pts) != 0)
            return rt_nomem("planning an explosion");
        for (uint32_t i = 0; i < poly->count; i++)
            memcpy(pl->pts[i], ir->vertices[ir->corners[poly->first + i]], sizeof pl->pts[i]);
        const double(*pts)[3] = (const double(*)[3])pl->pts;
        shatter_hit hit;
        if (shatter_pressure(pts, poly->count, poly->normal, &sdef.blast, &hit) != NPSOFF_OK) continue;
        shatter_effect effect = shatter_classify(hit.pressure, poly->break_threshold, poly->bend_threshold);
        /* The polygon's mass: its area of the skin. */
        double share = po->sigma * d->area[p];
        /* Its whole impulse, at its centroid (a uniform pressure's centre): the rigid body's,
         * unless the polygon breaks and its shards take it (body_takes below). */
        double j[3] = {0, 0, 0}, m[3] = {0, 0, 0};
        if (hit.pressure > 0) {
            double a, f[3], q[3][3], zero[3] = {0, 0, 0}, g[3];
            polygon_moments(ir, p, zero, &a, f, q);
            double size = sat(sat(hit.pressure * d->area[p]) * duration);
            for (int k = 0; k < 3; k++) {
                g[k] = a > 0 ? f[k] / a : hit.nearest[k];
                j[k] = size * hit.push[k];
            }
            cross(g, j, m);
            for (int k = 0; k < 3; k++)
                m[k] = sat(m[k]);
        }
        if (effect == SHATTER_PUSH) {
            if (hit.pressure > 0) pl->rep.pushed++, reached = true;
            body_takes(po, j, m);
            continue;
        }
        reached = true;
        if (!(share > 0)) { /* no skin fits: the body's tensor leaves it no mass to lose */
            pl->rep.refused++;
            body_takes(po, j, m);
            continue;
        }
        plan_poly pp;
        memset(&pp, 0, sizeof pp);
        pp.polygon = p;
        pp.effect = effect;
        if (effect == SHATTER_BREAK) {
            sdef.mass = share;
            npsoff_status st =
                shatter_polygon(pts, poly->count, poly->normal, &sdef, &pp.shards, &pp.nshards);
            if (st == NPSOFF_ERR_NOMEM) return rt_nomem("cutting shards");
            if (st != NPSOFF_OK || pp.nshards == 0) {
                common_free(pp.shards);
                pl->rep.refused++;
                body_takes(po, j, m);
                continue;
            }
        } else {
            pp.spring = spring_for(&ir->physics, share);
            spring_modes modes;
            body_takes(po, j, m); /* bent or refused, the body takes the impulse */
            if (spring_modes_get(&pp.spring, &modes) != NPSOFF_OK) {
                pl->rep.refused++;
                continue;
            }
            /* The whole impulse at once: the speed a shard of this polygon would get. */
            double speed = hit.pressure * d->area[p] * duration / share;
            if (!isfinite(speed)) {
                pl->rep.refused++;
                continue;
            }
            memcpy(pp.impact, hit.nearest, sizeof pp.impact);
            for (int k = 0; k < 3; k++)
                pp.dv[k] = speed * hit.push[k];
        }
        if (common_grow((void **)&pl->polys, &pl->polys_cap, pl->npolys + 1, sizeof *pl->polys) != 0) {
            common_free(pp.shards);
            return rt_nomem("planning an explosion");
        }
        pl->polys[pl->npolys++] = pp;
        po->count++;
        if (effect == SHATTER_BREAK) {
            pl->rep.broke++;
            pl->nshards += pp.nshards;
            pl->rep.shards_made += pp.nshards;
        } else {
            pl->rep.bent++;
            if (d->bend_of[p] == NPSOFF_NONE) po->new_bends++;
        }
    }
    if (reached) pl->rep.objects++;
    return NPSOFF_OK;
}

/* Every array the commit writes to, grown first. */
static npsoff_status plan_reserve(npsoff_env *env, rt_deform_env *de, plan *pl) {
    npsoff_status st = reserve_shards(de, pl->nshards);
    size_t starting = 0; /* objects that will start bending */
    for (size_t i = 0; st == NPSOFF_OK && i < pl->nobjs; i++) {
        plan_obj *po = &pl->objs[i];
        rt_deform *d = po->fresh ? po->fresh : env->objects[po->slot].deform;
        st = reserve_bends(d, po->new_bends);
        if (po->new_bends && d->bending_pos == RT_NONE) starting++;
    }
    if (st == NPSOFF_OK && common_grow((void **)&de->bending, &de->bending_cap, de->nbending + starting,
                                       sizeof *de->bending) != 0)
        st = rt_nomem("for the bent polygons");
    return st;
}

/* ---- committing it: cannot fail ---- */

/* The mass an object lost to its shards: the sum of the masses, of their first moments and of
 * their second moments sum m d d^T about the old centre of mass (d = centroid - c), object
 * frame.  Point masses: a shard flies without spin, so the body keeps its spin's share of the
 * inertia (its own (m / 12) sum r r^T), and the angular momentum it carried with it. */
typedef struct loss {
    double mass, first[3], second[3][3];
} loss;

static void loss_add(loss *l, const shatter_shard *s, const double c[3]) {
    double d[3] = {s->centroid[0] - c[0], s->centroid[1] - c[1], s->centroid[2] - c[2]};
    l->mass += s->mass;
    for (int i = 0; i < 3; i++) {
        l->first[i] += s->mass * d[i];
        for (int j = 0; j < 3; j++)
            l->second[i][j] += s->mass * d[i] * d[j];
    }
}

/* New mass properties for an object that lost `l`: the point masses' inertia (tr(S) E - S) comes
 * off the tensor about the old centre, which is then moved to the new centre by the
 * parallel-axis theorem.  What is left is the core, the skin not broken and the broken shards'
 * spin, all of which a body can have (skin_density), so the tensor is possible and mass,
 * centre of mass and momentum are kept.  (Were rounding ever to make it impossible, the tensor
 * would keep its shape, scaled by the mass ratio: the one case conservation would be lost.) */
static void apply_loss(npsoff_env *env, uint32_t slot, const loss *l) {
    rt_object *o = &env->objects[slot];
    double inertia[3][3], com[3], e[3], mass = o->mass - l->mass;
    if (!(mass > 0)) mass = DEFORM_CORE_FRACTION * o->mass; /* cannot happen: the core is left */
    rt_inertia_unpack(o->inertia, inertia);
    double tr = l->second[0][0] + l->second[1][1] + l->second[2][2];
    for (int k = 0; k < 3; k++) {
        e[k] = -l->first[k] / mass;
        com[k] = o->com[k] + e[k];
    }
    double ee = e[0] * e[0] + e[1] * e[1] + e[2] * e[2], scaled[3][3];
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) {
            double eye = r == c ? 1 : 0;
            scaled[r][c] = inertia[r][c] * (mass / o->mass);
            inertia[r][c] -= tr * eye - l->second[r][c];
            inertia[r][c] -= mass * (ee * eye - e[r] * e[c]);
        }
    if (rt_finite3(com) && rt_object_reshape(env, slot, mass, com, (const double(*)[3])inertia) == NPSOFF_OK)
        return;
    (void)rt_object_reshape(env, slot, mass, o->com, (const double(*)[3])scaled);
}

/* Where the object's frame is in the world, for turning shards into world bodies. */
typedef struct placement {
    double r[3][3];          /* world from object */
    double p[3], v[3], w[3]; /* centre of mass, its velocity, angular velocity: world */
    double com[3];           /* object frame */
} placement;

static void placement_of(const npsoff_env *env, const rt_object *o, placement *pl) {
    double q[4], w[3];
    rt_quat_get(env, o->dense, q);
    rt_quat_to_matrix(q, pl->r);
    for (int k = 0; k < 3; k++) {
        pl->p[k] = *rt_hot(env, RT_PX + k, o->dense);
        pl->v[k] = *rt_hot(env, RT_VX + k, o->dense);
    }
    rt_omega_get(env, o->dense, w);
    mat_apply((const double(*)[3])pl->r, w, pl->w);
    memcpy(pl->com, o->com, sizeof pl->com);
}

/* Appends one shard to the pool (room reserved): a world body at the point it broke from,
 * moving as that point of the object did, plus the blast's push. */
static void shard_append(rt_deform_env *de, const placement *pl, const shatter_shard *s,
                         npsoff_object_id source, uint32_t polygon) {
    size_t i = de->nshards++;
    double arm[3], warm[3], c[3], v[3];
    for (int k = 0; k < 3; k++)
        arm[k] = s->centroid[k] - pl->com[k];
    mat_apply(pl->r, arm, c);
    cross(pl->w, c, warm);
    mat_apply(pl->r, s->velocity, v);
    de->px[i] = pl->p[0] + c[0], de->py[i] = pl->p[1] + c[1], de->pz[i] = pl->p[2] + c[2];
    de->vx[i] = pl->v[0] + warm[0] + v[0];
    de->vy[i] = pl->v[1] + warm[1] + v[1];
    de->vz[i] = pl->v[2] + warm[2] + v[2];
    de->mass[i] = s->mass;
    de->area[i] = s->area;
    const double pos[3] = {de->px[i], de->py[i], de->pz[i]};
    for (int k = 0; k < 3; k++) {
        double rel[3] = {s->p[k][0] - s->centroid[0], s->p[k][1] - s->centroid[1],
                         s->p[k][2] - s->centroid[2]};
        mat_apply(pl->r, rel, &de->rel[9 * i + 3 * (size_t)k]);
        for (int j = 0; j < 3; j++)
            de->tri[9 * i + 3 * (size_t)k + (size_t)j] = pos[j] + de->rel[9 * i + 3 * (size_t)k + (size_t)j];
    }
    mat_apply(pl->r, s->normal, &de->normal[3 * i]);
    de->source[i] = source;
    de->polygon[i] = polygon;
}

static void commit_object(npsoff_env *env, rt_deform_env *de, plan *pl, plan_obj *po) {
    rt_object *o = &env->objects[po->slot];
    if (po->fresh) {
        o->deform = po->fresh;
        po->fresh = NULL;
    }
    rt_deform *d = o->deform;
    placement where;
    placement_of(env, o, &where);
    npsoff_object_id id = object_id(env, po->slot);
    loss l;
    memset(&l, 0, sizeof l);
    for (size_t i = po->first; i < po->first + po->count; i++) {
        plan_poly *pp = &pl->polys[i];
        uint32_t p = pp->polygon;
        if (pp->effect == SHATTER_BREAK) {
            if (d->bend_of[p] != NPSOFF_NONE) bend_remove(d, p);
            d->state[p] = NPSOFF_POLYGON_BROKEN;
            d->nbroken++;
            for (size_t k = 0; k < pp->nshards; k++) {
                shard_append(de, &where, &pp->shards[k], id, p);
                loss_add(&l, &pp->shards[k], o->com);
            }
            common_free(pp->shards);
            pp->shards = NULL;
        } else if (d->bend_of[p] == NPSOFF_NONE) {
            uint32_t j = (uint32_t)d->nbends++;
            npsoff_bend *b = &d->bends[j];
            rt_spring *s = &d->springs[j];
            b->polygon = p;
            memcpy(b->impact, pp->impact, sizeof b->impact);
            memcpy(b->point, pp->impact, sizeof b->point);
            memset(b->offset, 0, sizeof b->offset);
            memcpy(b->velocity, pp->dv, sizeof b->velocity);
            memset(s, 0, sizeof *s);
            s->def = pp->spring;
            double size = sqrt(d->area[p]);
            s->rest_x = DEFORM_REST * size;
            s->rest_v = DEFORM_REST * size * sqrt(s->def.ks / s->def.mass);
            d->bend_of[p] = j;
            d->state[p] = NPSOFF_POLYGON_BENT;
        } else {
            /* Bent again: the new impulse adds to the moving point's velocity. */
            npsoff_bend *b = &d->bends[d->bend_of[p]];
            for (int k = 0; k < 3; k++)
                b->velocity[k] += pp->dv[k];
        }
    }
    d->sigma = po->sigma;
    d->sigma_known = true;
    o->flags &= ~(uint32_t)RT_RESHAPED;
    if (l.mass > 0) apply_loss(env, po->slot, &l);
    /* The impulse of what bent or was pushed, on the body as it is now: its moment about the
     * new centre is the moment about the frame's origin less com x impulse. */
    if (!pl->no_body && (po->impulse[0] != 0 || po->impulse[1] != 0 || po->impulse[2] != 0 ||
                         po->moment[0] != 0 || po->moment[1] != 0 || po->moment[2] != 0)) {
        double about[3], cj[3];
        cross(o->com, po->impulse, cj);
        for (int k = 0; k < 3; k++)
            about[k] = sat(po->moment[k] - cj[k]);
        rt_object_impulse(env, po->slot, po->impulse, about);
    }
    if (d->nbends && d->bending_pos == RT_NONE) {
        d->bending_pos = (uint32_t)de->nbending;
        de->bending[de->nbending++] = po->slot;
    } else if (!d->nbends && d->bending_pos != RT_NONE) {
        bending_remove(de, env, d);
    }
}

/* The blast on the shards that were flying before it (the first n): each is pushed by the
 * pressure on its own triangle, its whole impulse at once. */
static void push_shards(rt_deform_env *de, size_t n, const double origin[3], double magnitude,
                        double duration, npsoff_explosion_report *rep) {
    shatter_blast blast = shatter_default_blast();
    memcpy(blast.origin, origin, sizeof blast.origin);
    blast.magnitude = magnitude;
    for (size_t i = 0; i < n; i++) {
        shatter_hit hit;
        const double(*tri)[3] = (const double(*)[3]) & de->tri[9 * i];
        if (shatter_pressure(tri, 3, &de->normal[3 * i], &blast, &hit) != NPSOFF_OK || !(hit.pressure > 0))
            continue;
        double speed = sat(sat(sat(hit.pressure * de->area[i]) * duration) / de->mass[i]);
        de->vx[i] = sat(de->vx[i] + speed * hit.push[0]);
        de->vy[i] = sat(de->vy[i] + speed * hit.push[1]);
        de->vz[i] = sat(de->vz[i] + speed * hit.push[2]);
        rep->shards_pushed++;
    }
}

static void report_add(npsoff_explosion_report *t, const npsoff_explosion_report *r) {
    t->objects += r->objects;
    t->broke += r->broke;
    t->bent += r->bent;
    t->pushed += r->pushed;
    t->refused += r->refused;
    t->shards_made += r->shards_made;
    t->shards_pushed += r->shards_pushed;
}

/* One explosion: at world point `world` against every awake, unfrozen object (only ==
 * RT_NONE), or at `local` (object frame) against object `only`; then against the shards. */
static npsoff_status explode(npsoff_env *env, const double world[3], const double local[3], uint32_t only,
                             double magnitude, double duration, double max_edge, npsoff_explosion_report *rep,
                             bool body) {
    rt_deform_env *de;
    npsoff_status st = denv_get(env, &de);
    if (st != NPSOFF_OK) return st;
    plan pl;
    memset(&pl, 0, sizeof pl);
    pl.no_body = !body;
    if (only != RT_NONE) {
        st = plan_object(env, &pl, only, local, magnitude, duration, max_edge);
    } else {
        for (uint32_t s = env->head; s != RT_NONE && st == NPSOFF_OK; s = env->objects[s].next) {
            const rt_object *o = &env->objects[s];
            if ((o->flags & (RT_ASLEEP | RT_FROZEN | RT_KINEMATIC)) || !o->ir || !o->ir->npolygons) continue;
            /* The origin in the object frame: R^T (world - centre) + com. */
            double q[4], rel[3], at[3];
            rt_quat_get(env, o->dense, q);
            for (int k = 0; k < 3; k++)
                rel[k] = world[k] - *rt_hot(env, RT_PX + k, o->dense);
            rt_rotate_inv(q, rel, at);
            for (int k = 0; k < 3; k++)
                at[k] += o->com[k];
            st = plan_object(env, &pl, s, at, magnitude, duration, max_edge);
        }
    }
    if (st == NPSOFF_OK) st = plan_reserve(env, de, &pl);
    if (st != NPSOFF_OK) {
        plan_release(&pl);
        return st;
    }
    size_t before = de->nshards;
    for (size_t i = 0; i < pl.nobjs; i++)
        commit_object(env, de, &pl, &pl.objs[i]);
    push_shards(de, before, world, magnitude, duration, &pl.rep);
    de->stats.explosions++;
    report_add(&de->stats.total, &pl.rep);
    if (rep) *rep = pl.rep;
    plan_release(&pl);
    return NPSOFF_OK;
}

/* ---- the public calls ---- */

npsoff_explosion_def npsoff_explosion_default_def(void) {
    npsoff_explosion_def d;
    memset(&d, 0, sizeof d);
    d.duration = npsoff_default.force_duration;
    return d;
}

npsoff_status npsoff_env_explode(npsoff_env *env, const npsoff_explosion_def *def,
                                 npsoff_explosion_report *out) {
    if (out) memset(out, 0, sizeof *out);
    if (!env || !def) return rt_null(!env ? "the environment" : "the explosion's definition");
    if (!rt_finite3(def->origin)) {
        char b[RT_FMT3];
        rt_fmt3(b, sizeof b, def->origin);
        return rt_fail(NPSOFF_ERR_ARGUMENT, "explosion origin %s m: must be finite", b);
    }
    if (!isfinite(def->magnitude))
        return rt_fail(NPSOFF_ERR_ARGUMENT, "explosion magnitude %g N: must be finite (%g N is the largest)",
                       def->magnitude, DBL_MAX);
    if (!isfinite(def->duration) || !(def->duration > 0))
        return rt_fail(NPSOFF_ERR_ARGUMENT, "explosion duration %g s: must be positive and finite",
                       def->duration);
    if (!(def->shard_max_edge >= 0))
        return rt_fail(NPSOFF_ERR_ARGUMENT,
                       "explosion shard_max_edge %g m: must be >= 0 (0 = the environment's)",
                       def->shard_max_edge);
    return explode(env, def->origin, NULL, RT_NONE, def->magnitude, def->duration, def->shard_max_edge, out,
                   true);
}

npsoff_status npsoff_object_geometry(const npsoff_env *env, npsoff_object_id id, npsoff_geometry *out) {
    const rt_object *o = rt_object_get(env, id);
    if (!o) return rt_stale("object");
    if (!out) return rt_null("the out-geometry");
    memset(out, 0, sizeof *out);
    const npsoff_ir *ir = o->ir;
    if (!ir) return NPSOFF_OK;
    out->vertices = (const double(*)[3])ir->vertices;
    out->nvertices = ir->nvertices;
    out->corners = ir->corners;
    out->ncorners = ir->ncorners;
    out->polygons = ir->polygons;
    out->npolygons = ir->npolygons;
    const rt_deform *d = o->deform;
    if (d) {
        out->state = d->state;
        out->bend_of = d->bend_of;
        out->bends = d->bends;
        out->nbends = d->nbends;
        out->nbroken = d->nbroken;
    }
    return NPSOFF_OK;
}

/* The triangles polygon p is drawn as: n - 2 intact, n bent, none broken or degenerate. */
static size_t polygon_triangles(const npsoff_ir *ir, const rt_deform *d, uint32_t p) {
    uint8_t st = d ? d->state[p] : NPSOFF_POLYGON_INTACT;
    const npsoff_polygon *poly = &ir->polygons[p];
    if (st == NPSOFF_POLYGON_BROKEN || !npsoff_polygon_corners(ir, poly)) return 0;
    return st == NPSOFF_POLYGON_BENT ? poly->count : poly->count - 2;
}

/* Writes one triangle (object frame in, `frame` out) and its normal.  World points are
 * m (x, y, z, 1) with npsoff_object_matrix's m, summed in that order, so a renderer that
 * applies the matrix itself gets the same bits. */
static void triangle_put(const double *a, const double *b, const double *c, const double pn[3], bool bent,
                         const double *m, double *xyz, double *normal) {
    const double *v[3] = {a, b, c};
    for (int k = 0; k < 3; k++)
        for (int j = 0; j < 3; j++)
            xyz[3 * k + j] =
                m ? m[j] * v[k][0] + m[4 + j] * v[k][1] + m[8 + j] * v[k][2] + m[12 + j] : v[k][j];
    if (!normal) return;
    double n[3] = {pn[0], pn[1], pn[2]};
    if (bent) {
        double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]},
               t[3];
        cross(u, w, t);
        double len = sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
        if (len > 0 && isfinite(len)) {
            double s = t[0] * pn[0] + t[1] * pn[1] + t[2] * pn[2] < 0 ? -1 / len : 1 / len;
            for (int j = 0; j < 3; j++)
                n[j] = s * t[j];
        }
    }
    for (int j = 0; j < 3; j++)
        normal[j] = m ? m[j] * n[0] + m[4 + j] * n[1] + m[8 + j] * n[2] : n[j];
}

npsoff_status npsoff_object_triangles(const npsoff_env *env, npsoff_object_id id, npsoff_frame frame,
                                      double *xyz, double *normals, size_t capacity, size_t *count) {
    const rt_object *o = rt_object_get(env, id);
    if (!o) return rt_stale("object");
    if (!count) return rt_null("the count");
    if (frame != NPSOFF_FRAME_OBJECT && frame != NPSOFF_FRAME_WORLD)
        return rt_fail(NPSOFF_ERR_ARGUMENT, "frame %d: not NPSOFF_FRAME_OBJECT (0) or NPSOFF_FRAME_WORLD (1)",
                       (int)frame);
    if (!xyz && capacity)
        return rt_fail(NPSOFF_ERR_ARGUMENT, "capacity %zu with no array (xyz is NULL)", capacity);
    *count = 0;
    const npsoff_ir *ir = o->ir;
    if (!ir || !ir->polygons) return NPSOFF_OK;
    const rt_deform *d = o->deform;
    size_t need = 0;
    for (uint32_t p = 0; p < ir->npolygons; p++)
        need += polygon_triangles(ir, d, p);
    *count = need;
    if (!xyz) return NPSOFF_OK;
    double m[16];
    if (frame == NPSOFF_FRAME_WORLD) (void)npsoff_object_matrix(env, id, m);
    const double *mp = frame == NPSOFF_FRAME_WORLD ? m : NULL;
    size_t t = 0;
    for (uint32_t p = 0; p < ir->npolygons && t < capacity; p++) {
        size_t n = polygon_triangles(ir, d, p);
        if (!n) continue;
        const npsoff_polygon *poly = &ir->polygons[p];
        const uint32_t *c = ir->corners + poly->first;
        bool bent = d && d->state[p] == NPSOFF_POLYGON_BENT;
        const double *apex = bent ? d->bends[d->bend_of[p]].point : ir->vertices[c[0]];
        for (size_t i = 0; i < n && t < capacity; i++, t++) {
            /* Bent: (point, ci, ci+1) round the whole outline; intact: (c0, ci+1, ci+2). */
            size_t j = bent ? i : i + 1, k = j + 1 == poly->count ? 0 : j + 1;
            triangle_put(apex, ir->vertices[c[j]], ir->vertices[c[k]], poly->normal, bent, mp, xyz + 9 * t,
                         normals ? normals + 3 * t : NULL);
        }
    }
    if (t < need)
        return rt_fail(NPSOFF_ERR_LIMIT, "capacity %zu triangles: the object has %zu (the first %zu written)",
                       capacity, need, t);
    return NPSOFF_OK;
}

npsoff_status npsoff_env_shards(const npsoff_env *env, npsoff_shard_view *out) {
    if (!env || !out) return rt_null(!env ? "the environment" : "the out-view");
    memset(out, 0, sizeof *out);
    const rt_deform_env *de = env->deform;
    if (!de || !de->nshards) return NPSOFF_OK;
    out->count = de->nshards;
    out->triangles = de->tri;
    out->normals = de->normal;
    out->px = de->px, out->py = de->py, out->pz = de->pz;
    out->vx = de->vx, out->vy = de->vy, out->vz = de->vz;
    out->mass = de->mass;
    out->area = de->area;
    out->object = de->source;
    out->polygon = de->polygon;
    return NPSOFF_OK;
}

npsoff_status npsoff_env_clear_shards(npsoff_env *env) {
    if (!env) return rt_null("the environment");
    if (env->deform) env->deform->nshards = 0;
    return NPSOFF_OK;
}

void npsoff_env_deform_stats_get(const npsoff_env *env, npsoff_deform_stats *out) {
    if (!out) return;
    memset(out, 0, sizeof *out);
    if (!env || !env->deform) return;
    const rt_deform_env *de = env->deform;
    *out = de->stats;
    out->shards = de->nshards;
    for (size_t i = 0; i < de->nbending; i++)
        out->bends += env->objects[de->bending[i]].deform->nbends;
}

/* ---- deforming local forces ---- */

static size_t burn_find(const rt_deform_env *de, uint32_t force, uint32_t generation) {
    for (size_t i = 0; i < de->nburn; i++)
        if (de->burn[i].force == force && de->burn[i].generation == generation) return i;
    return SIZE_MAX;
}

static void burn_remove(rt_deform_env *de, size_t i) {
    memmove(&de->burn[i], &de->burn[i + 1], (de->nburn - i - 1) * sizeof *de->burn);
    de->nburn--;
}

void rt_deform_forget(npsoff_env *env, uint32_t force) {
    rt_deform_env *de = env->deform;
    size_t at = de ? burn_find(de, force, env->forces[force].generation) : SIZE_MAX;
    if (at != SIZE_MAX) burn_remove(de, at);
}

void rt_deform_note(npsoff_env *env, uint32_t object, uint32_t force) {
    rt_object *o = &env->objects[object];
    const rt_force *f = &env->forces[force];
    rt_deform_env *de = env->deform;
    /* Asleep: it forgot that it fired when it was suspended (rt_deform_forget). */
    if (f->flags & RT_F_ASLEEP) return;
    if ((de && burn_find(de, force, f->generation) != SIZE_MAX) ||
        (o->flags & (RT_ASLEEP | RT_FROZEN | RT_DEFORM_ARMED)))
        return;
    o->flags |= RT_DEFORM_ARMED;
    env->deform_armed++;
}

/* One deforming force fires: at its applied origin with its applied magnitude, on its object's
 * polygons and every shard; it burns for its duration. */
static npsoff_status fire_force(npsoff_env *env, uint32_t slot, uint32_t force) {
    rt_deform_env *de;
    npsoff_status st = denv_get(env, &de);
    if (st != NPSOFF_OK) return st;
    if (common_grow((void **)&de->burn, &de->burn_cap, de->nburn + 1, sizeof *de->burn) != 0)
        return rt_nomem("firing a deforming force");
    const rt_force *f = &env->forces[force];
    const rt_object *o = &env->objects[slot];
    double origin[3], vector[3], q[4], arm[3], world[3];
    rt_force_applied(env, force, origin, vector);
    double magnitude = sqrt(vector[0] * vector[0] + vector[1] * vector[1] + vector[2] * vector[2]);
    rt_quat_get(env, o->dense, q);
    for (int k = 0; k < 3; k++)
        arm[k] = origin[k] - o->com[k];
    rt_rotate(q, arm, world);
    for (int k = 0; k < 3; k++)
        world[k] += *rt_hot(env, RT_PX + k, o->dense);
    double duration = env->force_cold[force].duration;
    st = explode(env, world, origin, slot, magnitude, duration, 0, NULL, true);
    if (st != NPSOFF_OK) return st;
    de->burn[de->nburn++] = (rt_burn){force, f->generation, env->time, duration};
    return NPSOFF_OK;
}

npsoff_status rt_deform_fire(npsoff_env *env) {
    for (uint32_t s = env->head; s != RT_NONE && env->deform_armed; s = env->objects[s].next) {
        rt_object *o = &env->objects[s];
        if (!(o->flags & RT_DEFORM_ARMED)) continue;
        /* Suspended or frozen since it was armed: waking or thawing it arms it again. */
        if (!(o->flags & (RT_ASLEEP | RT_FROZEN)))
            for (uint32_t f = o->force_head; f != RT_NONE; f = env->forces[f].next) {
                const rt_force *fr = &env->forces[f];
                if ((fr->flags & (RT_F_DEFORMING | RT_F_ASLEEP)) != RT_F_DEFORMING) continue;
                if (env->deform && burn_find(env->deform, f, fr->generation) != SIZE_MAX) continue;
                npsoff_status st = fire_force(env, s, f);
                if (st != NPSOFF_OK) return st; /* those that fired stay fired */
            }
        o->flags &= ~(uint32_t)RT_DEFORM_ARMED;
        env->deform_armed--;
    }
    return NPSOFF_OK;
}

/* ---- the step ---- */

/* The shard kernels are written as step.c's are, for GCC's loop vectoriser: restrict
 * pointers passed by value, every helper inlined, no branch (a state that is not finite is
 * refused with a select), compiled with -fno-math-errno (the Makefile) and, on x86-64 Linux,
 * cloned for AVX2 and AVX-512 with the same bits in every width. */
#if defined(__GNUC__)
#define DEFORM_INLINE static inline __attribute__((always_inline))
#else
#define DEFORM_INLINE static inline
#endif
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__) &&                 \
    !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__) && !defined(OFFC_NO_CLONES)
#define DEFORM_KERNEL __attribute__((target_clones("default", "avx2", "avx512f"))) static
#else
#define DEFORM_KERNEL static
#endif

typedef struct shard_lanes {
    double *restrict px, *restrict py, *restrict pz, *restrict vx, *restrict vy, *restrict vz;
    const double *restrict mass;
} shard_lanes;

/* The acceleration of a shard: the global forces as the object kernels apply them with no
 * local force (step.c, accel), so a shard that got no push falls exactly as a bare body. */
typedef struct vec {
    double x, y, z;
} vec;

DEFORM_INLINE vec shard_accel(const rt_globals *g, double im, vec v) {
    double drag = g->k1 + g->k2 * sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
    vec a = {im * (g->cx - drag * v.x) + g->gx, im * (g->cy - drag * v.y) + g->gy,
             im * (g->cz - drag * v.z) + g->gz};
    return a;
}

DEFORM_INLINE vec vstep(vec v, double h, vec a) {
    vec r = {v.x + h * a.x, v.y + h * a.y, v.z + h * a.z};
    return r;
}

/* Keeps the new state when all of it is finite (sum - sum is 0 exactly then, NaN otherwise):
 * a shard whose state stops being finite stays where it was, as a frozen object does. */
DEFORM_INLINE void shard_commit(const shard_lanes *h, size_t i, vec p, vec v) {
    double sum = p.x + p.y + p.z + v.x + v.y + v.z;
    bool ok = sum - sum == 0;
    h->px[i] = ok ? p.x : h->px[i];
    h->py[i] = ok ? p.y : h->py[i];
    h->pz[i] = ok ? p.z : h->pz[i];
    h->vx[i] = ok ? v.x : h->vx[i];
    h->vy[i] = ok ? v.y : h->vy[i];
    h->vz[i] = ok ? v.z : h->vz[i];
}

/* Translation only, each with the environment's integrator as step.c writes it. */
DEFORM_KERNEL void shards_rk4(shard_lanes h, size_t n, rt_globals g, double dt) {
    const double half = 0.5 * dt, sixth = dt / 6;
    for (size_t i = 0; i < n; i++) {
        const double im = 1 / h.mass[i];
        const vec v0 = {h.vx[i], h.vy[i], h.vz[i]};
        const vec k1 = shard_accel(&g, im, v0);
        const vec s1 = vstep(v0, half, k1);
        const vec k2 = shard_accel(&g, im, s1);
        const vec s2 = vstep(v0, half, k2);
        const vec k3 = shard_accel(&g, im, s2);
        const vec s3 = vstep(v0, dt, k3);
        const vec k4 = shard_accel(&g, im, s3);
        vec p = {h.px[i] + sixth * ((v0.x + s3.x) + 2 * (s1.x + s2.x)),
                 h.py[i] + sixth * ((v0.y + s3.y) + 2 * (s1.y + s2.y)),
                 h.pz[i] + sixth * ((v0.z + s3.z) + 2 * (s1.z + s2.z))};
        vec v = {v0.x + sixth * ((k1.x + k4.x) + 2 * (k2.x + k3.x)),
                 v0.y + sixth * ((k1.y + k4.y) + 2 * (k2.y + k3.y)),
                 v0.z + sixth * ((k1.z + k4.z) + 2 * (k2.z + k3.z))};
        shard_commit(&h, i, p, v);
    }
}

DEFORM_KERNEL void shards_semi(shard_lanes h, size_t n, rt_globals g, double dt) {
    for (size_t i = 0; i < n; i++) {
        const vec v0 = {h.vx[i], h.vy[i], h.vz[i]};
        const vec a = shard_accel(&g, 1 / h.mass[i], v0);
        const vec v = vstep(v0, dt, a);
        const vec p = {h.px[i] + dt * v.x, h.py[i] + dt * v.y, h.pz[i] + dt * v.z};
        shard_commit(&h, i, p, v);
    }
}

DEFORM_KERNEL void shards_paper(shard_lanes h, size_t n, rt_globals g, double dt) {
    const double half_dt2 = 0.5 * dt * dt;
    for (size_t i = 0; i < n; i++) {
        const vec v0 = {h.vx[i], h.vy[i], h.vz[i]};
        const vec a = shard_accel(&g, 1 / h.mass[i], v0);
        const vec v = {v0.x + a.x * dt, v0.y + a.y * dt, v0.z + a.z * dt};
        const vec p = {h.px[i] + v.x * dt + a.x * half_dt2, h.py[i] + v.y * dt + a.y * half_dt2,
                       h.pz[i] + v.z * dt + a.z * half_dt2};
        shard_commit(&h, i, p, v);
    }
}

/* The world corners a renderer reads: the centroid plus the corners' fixed offsets. */
DEFORM_KERNEL void shards_corners(double *restrict tri, const double *restrict rel, const double *restrict px,
                                  const double *restrict py, const double *restrict pz, size_t n) {
    for (size_t i = 0; i < n; i++) {
        double *t = tri + 9 * i;
        const double *r = rel + 9 * i;
        t[0] = px[i] + r[0], t[1] = py[i] + r[1], t[2] = pz[i] + r[2];
        t[3] = px[i] + r[3], t[4] = py[i] + r[4], t[5] = pz[i] + r[5];
        t[6] = px[i] + r[6], t[7] = py[i] + r[7], t[8] = pz[i] + r[8];
    }
}

static void shards_step(npsoff_env *env, rt_deform_env *de, double dt) {
    shard_lanes h = {de->px, de->py, de->pz, de->vx, de->vy, de->vz, de->mass};
    switch (env->integrator) {
    case NPSOFF_INTEGRATOR_SEMI_IMPLICIT: shards_semi(h, de->nshards, env->sums, dt); break;
    case NPSOFF_INTEGRATOR_PAPER: shards_paper(h, de->nshards, env->sums, dt); break;
    case NPSOFF_INTEGRATOR_RK4:
    default: shards_rk4(h, de->nshards, env->sums, dt); break;
    }
    shards_corners(de->tri, de->rel, de->px, de->py, de->pz, de->nshards);
}

/* Every bend of one object over dt: the exact spring step, then the point; a bend at rest is
 * over and its polygon intact again. */
static void bends_step(rt_deform *d, double dt) {
    for (size_t j = 0; j < d->nbends;) {
        npsoff_bend *b = &d->bends[j];
        rt_spring *s = &d->springs[j];
        if (s->tr_dt != dt) {
            /* The constants were checked when the bend began: this cannot fail. */
            if (spring_transition_get(&s->def, dt, &s->tr) != NPSOFF_OK) memset(&s->tr, 0, sizeof s->tr);
            s->tr_dt = dt;
        }
        spring_apply(&s->tr, b->offset, b->velocity);
        for (int k = 0; k < 3; k++)
            b->point[k] = b->impact[k] + b->offset[k];
        if (max_abs3(b->offset) <= s->rest_x && max_abs3(b->velocity) <= s->rest_v) {
            uint32_t p = b->polygon;
            bend_remove(d, p);
            d->state[p] = NPSOFF_POLYGON_INTACT;
            continue; /* j now holds the bend that was last */
        }
        j++;
    }
}

void rt_deform_step(npsoff_env *env, double dt) {
    rt_deform_env *de = env->deform;
    if (de->nshards) shards_step(env, de, dt);
    for (size_t i = 0; i < de->nbending;) {
        rt_deform *d = env->objects[de->bending[i]].deform;
        bends_step(d, dt);
        if (d->nbends == 0)
            bending_remove(de, env, d); /* i now holds the object that was last */
        else
            i++;
    }
    /* Spent forces fall asleep (marking their objects dirty, which needs no memory); a record
     * whose force is gone is dropped. */
    for (size_t i = 0; i < de->nburn;) {
        rt_burn b = de->burn[i];
        const rt_force *f = b.force < env->nforce_slots ? &env->forces[b.force] : NULL;
        if (!f || !(f->flags & RT_F_LIVE) || f->generation != b.generation) {
            burn_remove(de, i);
            continue;
        }
        if (env->time - b.start >= b.duration * (1 - DEFORM_SPENT_SLACK)) {
            burn_remove(de, i);
            (void)npsoff_force_suspend(env, (npsoff_force_id){b.force + 1, b.generation});
            continue;
        }
        i++;
    }
}

void rt_deform_object_release(npsoff_env *env, uint32_t object) {
    rt_object *o = &env->objects[object];
    if (o->flags & RT_DEFORM_ARMED) {
        o->flags &= ~(uint32_t)RT_DEFORM_ARMED;
        env->deform_armed--;
    }
    if (!o->deform) return;
    if (o->deform->bending_pos != RT_NONE) bending_remove(env->deform, env, o->deform);
    deform_free(o->deform);
    o->deform = NULL;
}

void rt_deform_free(npsoff_env *env) {
    rt_deform_env *de = env->deform;
    if (!de) return;
    common_free(de->shard_block);
    common_free(de->burn);
    common_free(de->bending);
    common_free(de);
    env->deform = NULL;
}

/* ---- impact damage (contact.c) ---- */

npsoff_status rt_deform_impact(npsoff_env *env, uint32_t slot, const double local[3], double magnitude,
                               double duration) {
    const rt_object *o = &env->objects[slot];
    double q[4], arm[3], world[3];
    rt_quat_get(env, o->dense, q);
    for (int k = 0; k < 3; k++)
        arm[k] = local[k] - o->com[k];
    rt_rotate(q, arm, world);
    for (int k = 0; k < 3; k++)
        world[k] += *rt_hot(env, RT_PX + k, o->dense);
    return explode(env, world, local, slot, magnitude, duration, 0, NULL, false);
}

const uint8_t *rt_deform_states(const npsoff_env *env, uint32_t slot) {
    const rt_deform *d = env->objects[slot].deform;
    return d && d->nbroken ? d->state : NULL;
}
