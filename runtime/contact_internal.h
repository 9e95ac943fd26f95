/* contact_internal.h - the contact modules' shared layout: small vector maths, shapes (hulls,
 * triangle meshes), colliders, manifolds, the broadphase and the solver's entry points.
 * docs/contact.md explains every decision; runtime/contact.c is the glue with the step. */
#ifndef OFFC_CONTACT_INTERNAL_H
#define OFFC_CONTACT_INTERNAL_H

#include <float.h>
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "npsoff/contact.h"
#include "rt_internal.h"

/* ---- vectors, 3x3 matrices, rigid transforms ---- */

typedef struct rt_v3 {
    double x, y, z;
} rt_v3;

static inline rt_v3 v3(double x, double y, double z) {
    rt_v3 r = {x, y, z};
    return r;
}
static inline rt_v3 v3_add(rt_v3 a, rt_v3 b) { return v3(a.x + b.x, a.y + b.y, a.z + b.z); }
static inline rt_v3 v3_sub(rt_v3 a, rt_v3 b) { return v3(a.x - b.x, a.y - b.y, a.z - b.z); }
static inline rt_v3 v3_scale(rt_v3 a, double s) { return v3(a.x * s, a.y * s, a.z * s); }
static inline rt_v3 v3_neg(rt_v3 a) { return v3(-a.x, -a.y, -a.z); }
static inline rt_v3 v3_mad(rt_v3 a, rt_v3 b, double s) {
    return v3(a.x + b.x * s, a.y + b.y * s, a.z + b.z * s);
}
static inline double v3_dot(rt_v3 a, rt_v3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline rt_v3 v3_cross(rt_v3 a, rt_v3 b) {
    return v3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
static inline double v3_len2(rt_v3 a) { return v3_dot(a, a); }
static inline double v3_len(rt_v3 a) { return sqrt(v3_dot(a, a)); }
static inline rt_v3 v3_norm(rt_v3 a) {
    double l = v3_len(a);
    return l > 0 ? v3_scale(a, 1 / l) : v3(0, 0, 0);
}
static inline double v3_get(rt_v3 a, int k) { return k == 0 ? a.x : k == 1 ? a.y : a.z; }
static inline rt_v3 v3_min(rt_v3 a, rt_v3 b) { return v3(fmin(a.x, b.x), fmin(a.y, b.y), fmin(a.z, b.z)); }
static inline rt_v3 v3_max(rt_v3 a, rt_v3 b) { return v3(fmax(a.x, b.x), fmax(a.y, b.y), fmax(a.z, b.z)); }
static inline rt_v3 v3_from(const double a[3]) { return v3(a[0], a[1], a[2]); }
static inline void v3_put(rt_v3 a, double out[3]) { out[0] = a.x, out[1] = a.y, out[2] = a.z; }
/* Two unit vectors completing n (unit) to a right-handed frame. */
static inline void v3_basis(rt_v3 n, rt_v3 *t1, rt_v3 *t2) {
    rt_v3 a = fabs(n.x) < 0.57735 ? v3(1, 0, 0) : fabs(n.y) < 0.57735 ? v3(0, 1, 0) : v3(0, 0, 1);
    *t1 = v3_norm(v3_cross(n, a));
    *t2 = v3_cross(n, *t1);
}

typedef struct rt_m3 {
    double m[3][3];
} rt_m3;

static inline rt_v3 m3_mul(const rt_m3 *r, rt_v3 v) {
    return v3(r->m[0][0] * v.x + r->m[0][1] * v.y + r->m[0][2] * v.z,
              r->m[1][0] * v.x + r->m[1][1] * v.y + r->m[1][2] * v.z,
              r->m[2][0] * v.x + r->m[2][1] * v.y + r->m[2][2] * v.z);
}
static inline rt_v3 m3_tmul(const rt_m3 *r, rt_v3 v) {
    return v3(r->m[0][0] * v.x + r->m[1][0] * v.y + r->m[2][0] * v.z,
              r->m[0][1] * v.x + r->m[1][1] * v.y + r->m[2][1] * v.z,
              r->m[0][2] * v.x + r->m[1][2] * v.y + r->m[2][2] * v.z);
}
static inline rt_v3 m3_col(const rt_m3 *r, int k) { return v3(r->m[0][k], r->m[1][k], r->m[2][k]); }

/* A symmetric 3x3 (xx, xy, xz, yy, yz, zz) times a vector. */
static inline rt_v3 s6_mul(const double s[6], rt_v3 v) {
    return v3(s[0] * v.x + s[1] * v.y + s[2] * v.z, s[1] * v.x + s[3] * v.y + s[4] * v.z,
              s[2] * v.x + s[4] * v.y + s[5] * v.z);
}

/* World from a frame: x_world = r x + p. */
typedef struct rt_xf {
    rt_m3 r;
    rt_v3 p;
} rt_xf;

static inline rt_v3 xf_apply(const rt_xf *x, rt_v3 v) { return v3_add(m3_mul(&x->r, v), x->p); }
static inline rt_v3 xf_inv(const rt_xf *x, rt_v3 v) { return m3_tmul(&x->r, v3_sub(v, x->p)); }
/* The rotation of the unit quaternion q, and p: rt_quat_to_matrix's arithmetic (the same
 * operations in the same order, so the same bits), inline for the per-body passes of the step. */
static inline void rt_xf_from_quat(rt_xf *x, const double q[4], rt_v3 p) {
    double w = q[0], a = q[1], b = q[2], c = q[3];
    x->r.m[0][0] = 1 - 2 * (b * b + c * c);
    x->r.m[0][1] = 2 * (a * b - w * c);
    x->r.m[0][2] = 2 * (a * c + w * b);
    x->r.m[1][0] = 2 * (a * b + w * c);
    x->r.m[1][1] = 1 - 2 * (a * a + c * c);
    x->r.m[1][2] = 2 * (b * c - w * a);
    x->r.m[2][0] = 2 * (a * c - w * b);
    x->r.m[2][1] = 2 * (b * c + w * a);
    x->r.m[2][2] = 1 - 2 * (a * a + b * b);
    x->p = p;
}

/* x rounded outwards to a float: the float nearest x, or the next one out (down: below, up:
 * above) when that is on the wrong side; the next float by its bits, as nextafterf gives it,
 * without the call (the broadphase boxes of every body, every step). */
static inline float rt_float_next(float f, bool up) {
    if (f == 0) return up ? FLT_TRUE_MIN : -FLT_TRUE_MIN;
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    u = (f > 0) == up ? u + 1 : u - 1;
    memcpy(&f, &u, sizeof f);
    return f;
}
static inline float rt_float_down(double x) {
    float f = (float)x;
    return (double)f > x ? rt_float_next(f, false) : f;
}
static inline float rt_float_up(double x) {
    float f = (float)x;
    return (double)f < x ? rt_float_next(f, true) : f;
}

/* ---- shapes ---- */

/* A convex polyhedron in the object frame: every box is one too (8 corners, 6 faces). */
typedef struct rt_hull {
    uint32_t nverts, nfaces, nedges, ndirs;
    rt_v3 *verts;
    rt_v3 *fnormal;                     /* unit, outward */
    double *foffset;                    /* fnormal . x = foffset on the face */
    uint32_t *ffirst, *fcount, *fverts; /* each face's corners, counter-clockwise about its normal */
    uint32_t (*edges)[2];               /* every edge once */
    rt_v3 *dirs;                        /* the edges' distinct directions, unit */
    rt_v3 centroid;                     /* of the corners */
    double inner;                       /* the largest ball about centroid inside: min face distance */
    bool box; /* an axis-aligned box of half lengths half about center (contact_box_hull) */
    rt_v3 center, half;
} rt_hull;

/* A static triangle mesh with a bounding volume hierarchy. */
typedef struct rt_tri {
    uint32_t v[3];
    uint32_t polygon; /* of the object's IR, or NPSOFF_NONE */
    rt_v3 n;          /* unit normal (v0, v1, v2 counter-clockwise) */
} rt_tri;

typedef struct rt_bvh_node {
    double lo[3], hi[3];
    uint32_t first; /* leaf: first index into order; inner: the left child (right = first + 1) */
    uint32_t count; /* leaf: items; inner: 0 */
} rt_bvh_node;

typedef struct rt_bvh {
    rt_bvh_node *nodes;
    uint32_t *order; /* the items, leaf by leaf */
    size_t nnodes, nitems;
} rt_bvh;

typedef struct rt_mesh {
    rt_v3 *verts;
    size_t nverts;
    rt_tri *tris;
    size_t ntris;
    rt_bvh bvh;
    rt_v3 lo, hi; /* object-frame box */
} rt_mesh;

typedef struct rt_geom {
    npsoff_shape_type type;
    rt_v3 center;  /* sphere, box, ellipsoid: object frame */
    rt_v3 half;    /* box and ellipsoid semi-axes */
    double radius; /* sphere */
    rt_hull *hull; /* BOX and HULL (owned) */
    rt_mesh *mesh; /* POLYGONS (owned) */
    rt_v3 bcenter; /* a sphere holding the shape, object frame */
    double bradius;
    double inner; /* the thickness a fast body may move through: continuous collision
                     starts when it moves more than a quarter of it in a step */
} rt_geom;

/* Builds a shape from a definition (checked there: sizes, points), owning its hull or mesh. */
npsoff_status rt_geom_make(const npsoff_collision_def *def, rt_geom *out);
void rt_geom_free(rt_geom *s);
/* The world box of a shape at x (the object frame's pose). */
void rt_geom_aabb(const rt_geom *s, const rt_xf *x, rt_v3 *lo, rt_v3 *hi);
/* The same for a sphere, a box or an ellipsoid (false, nothing written, for another shape):
 * inline, for the per-body box pass of the step; rt_geom_aabb is this for them. */
static inline bool rt_geom_aabb_simple(const rt_geom *s, const rt_xf *x, rt_v3 *lo, rt_v3 *hi) {
    if (s->type == NPSOFF_SHAPE_SPHERE) {
        rt_v3 c = xf_apply(x, s->center), r = v3(s->radius, s->radius, s->radius);
        *lo = v3_sub(c, r), *hi = v3_add(c, r);
        return true;
    }
    if (s->type != NPSOFF_SHAPE_BOX && s->type != NPSOFF_SHAPE_ELLIPSOID) return false;
    rt_v3 c = xf_apply(x, s->center);
    double h[3] = {s->half.x, s->half.y, s->half.z}, ex[3];
    for (int i = 0; i < 3; i++) {
        if (s->type == NPSOFF_SHAPE_BOX)
            ex[i] = fabs(x->r.m[i][0]) * h[0] + fabs(x->r.m[i][1]) * h[1] + fabs(x->r.m[i][2]) * h[2];
        else
            ex[i] =
                sqrt(x->r.m[i][0] * h[0] * x->r.m[i][0] * h[0] + x->r.m[i][1] * h[1] * x->r.m[i][1] * h[1] +
                     x->r.m[i][2] * h[2] * x->r.m[i][2] * h[2]);
    }
    rt_v3 e = v3(ex[0], ex[1], ex[2]);
    *lo = v3_sub(c, e), *hi = v3_add(c, e);
    return true;
}
/* The support point of the shape at x in world direction d: the point farthest along d. */
rt_v3 rt_geom_support(const rt_geom *s, const rt_xf *x, rt_v3 d);
/* The convex hull of points (quickhull); NPSOFF_ERR_ARGUMENT when they span no volume. */
npsoff_status rt_hull_build(const rt_v3 *pts, size_t n, rt_hull **out);
npsoff_status rt_hull_box(rt_v3 center, rt_v3 half, rt_hull **out);
void rt_hull_free(rt_hull *h);
/* A BVH over n boxes (lo[i], hi[i]); leaves of at most 4. */
npsoff_status rt_bvh_build(rt_bvh *t, const rt_v3 *lo, const rt_v3 *hi, size_t n);
/* The same hierarchy fitted to its items' new boxes (as many as it was built with): every node
 * the union of its items'.  Allocates nothing; the tree may be looser than a new build. */
void rt_bvh_refit(rt_bvh *t, const rt_v3 *lo, const rt_v3 *hi);
void rt_bvh_free(rt_bvh *t);

/* ---- narrowphase ---- */

enum { RT_MAX_POINTS = 8 }; /* points of one manifold (4 for two convex shapes) */

/* One contact point as the narrowphase finds it. */
typedef struct rt_cpoint {
    rt_v3 p;      /* world: midway between the two surfaces */
    rt_v3 n;      /* unit, world, from b towards a (the way a leaves) */
    double d;     /* separation along n: negative when they overlap */
    uint32_t tri; /* the triangle of a mesh side, else RT_NONE */
} rt_cpoint;

/* Points of a and b at poses xa and xb with a separation of at most margin; ccd-sized margins
 * are allowed.  Returns the count (at most RT_MAX_POINTS).  broken (may be NULL) says which
 * polygons of a mesh are gone. */
size_t rt_collide(const rt_geom *a, const rt_xf *xa, const rt_geom *b, const rt_xf *xb, double margin,
                  const uint8_t *broken_b, rt_cpoint *out);

/* GJK: the distance between the shapes (0 when they overlap) and the closest points. */
double rt_gjk_distance(const rt_geom *a, const rt_xf *xa, const rt_geom *b, const rt_xf *xb, rt_v3 *pa,
                       rt_v3 *pb);
/* GJK then EPA: the separation (negative when overlapping), the points and the normal (b to a). */
bool rt_gjk_epa(const rt_geom *a, const rt_xf *xa, const rt_geom *b, const rt_xf *xb, rt_v3 *pa, rt_v3 *pb,
                rt_v3 *n, double *sep);
/* A ray (origin o, unit direction u, up to tmax) against a shape at x: true on a hit. */
bool rt_geom_raycast(const rt_geom *s, const rt_xf *x, rt_v3 o, rt_v3 u, double tmax, const uint8_t *broken,
                     double *t, rt_v3 *normal, uint32_t *tri);

/* ---- broadphase ---- */

typedef struct rt_pair {
    uint32_t a, b; /* collider indices, a < b */
} rt_pair;

typedef struct rt_broad rt_broad;
npsoff_status rt_broad_new(rt_broad **out);
void rt_broad_free(rt_broad *bp);
/* Every overlapping pair of the n boxes (lo x y z, hi x y z; floats rounded outwards) of which
 * at least one is moving, each once.  Their order depends only on the boxes and on the sweep
 * axis, chosen (the widest spread of the centres) by the first call and any call with another
 * n; never on the threads nor the instruction set.  A box with NaN or with a low bound above
 * its high one overlaps nothing.  Allocates only to grow; NPSOFF_ERR_NOMEM leaves the last
 * result.  The pairs live in bp. */
npsoff_status rt_broad_pairs(rt_broad *bp, const float (*box)[6], const uint8_t *moving, size_t n,
                             rt_pool *pool, const rt_pair **pairs, size_t *npairs);
/* The same pairs left in the sweep's parts (no copy into one array: what a step reads):
 * rt_broad_part(bp, 0 .. rt_broad_nparts(bp) - 1) one after the other are rt_broad_pairs'
 * pairs in its order.  A failed call leaves no parts. */
npsoff_status rt_broad_find(rt_broad *bp, const float (*box)[6], const uint8_t *moving, size_t n,
                            rt_pool *pool);
unsigned rt_broad_nparts(const rt_broad *bp);
const rt_pair *rt_broad_part(const rt_broad *bp, unsigned p, size_t *n);
/* Timings of the last call's phases, for the benchmark: reading and sorting the boxes that
 * moved, the merge, the sweep (seconds on the wall clock, then the same in the process's CPU
 * time, all threads). */
void rt_broad_times(const rt_broad *bp, double t[6]);
/* The widest SIMD sweep on (where the processor has one) or off (scalar); returns whether the
 * last was SIMD.  For the tests: every sweep gives the same pairs in the same order. */
bool rt_broad_set_simd(rt_broad *bp, bool on);
/* The sweep of a variant (AUTO: the widest; PORTABLE and SSE2: scalar); false, leaving the
 * last, when this build or processor cannot run it.  A new broadphase runs the widest; the
 * world's is given the environment's variant every step (rt_contact_before), which
 * rt_simd_choose resolved from npsoff_env_def.simd or NPSOFF_SIMD. */
bool rt_broad_set_variant(rt_broad *bp, npsoff_simd v);
const char *rt_broad_variant(const rt_broad *bp); /* "avx512", "avx2" or "scalar" */
unsigned rt_broad_levels(const rt_broad *bp);

/* ---- colliders and the contact world (contact.c) ---- */

enum {
    RT_C_LIVE = 1u << 0,
    RT_C_STATIC = 1u << 1, /* immovable */
    RT_C_FAST = 1u << 2    /* this step: moved more than a quarter of its thickness */
};

typedef struct rt_collider {
    uint32_t slot; /* the object's; while free, the next free collider */
    uint32_t flags;
    rt_geom shape;
    double friction;
    uint32_t category, mask;
    double still_time; /* s it has moved slower than the sleep speed while touching */
    uint32_t ring;     /* a sleeping island's next member (a ring), else RT_NONE */
} rt_collider;

/* A contact point kept from one step to the next (warm starting, events). */
typedef struct rt_mpoint {
    rt_v3 anchor;      /* on a, world, from a's origin: to match it next step */
    rt_v3 p, n;        /* world at the end of the step; n from b towards a */
    double d;          /* separation at the end of the step, after the solve */
    double ln;         /* resting normal impulse, N s (warm start) */
    rt_v3 lt;          /* resting friction impulse on a, world (warm start) */
    rt_v3 lr;          /* rolling resistance's angular impulse on a, world (warm start) */
    double li;         /* impact impulse this step */
    rt_v3 fi;          /* all friction impulse on a this step */
    double speed, tau; /* approach speed at the time of impact tau (s into the step) */
    uint32_t tri;      /* the mesh triangle, or RT_NONE */
    bool impact;
} rt_mpoint;

/* A pair of colliders in contact (or near it), by key a < b. */
typedef struct rt_manifold {
    uint32_t a, b;             /* collider indices */
    npsoff_object_id ida, idb; /* their objects when it was made (a reused collider is another pair) */
    uint32_t first, count;     /* its points */
    bool touching;             /* a point at or below zero separation */
    bool asleep;               /* carried over: neither side moved */
    double e, mu;              /* elasticity and friction of the pair */
    /* Resting friction of a manifold of two points or more, at its centre (patch friction):
     * the impulse on a (world) and the twist about the normal (N m s); warm starts. */
    rt_v3 plt;
    double ptw;
} rt_manifold;

/* An impact's damage, fired at the start of the next step. */
typedef struct rt_damage {
    npsoff_object_id id;
    double local[3];
    double magnitude;
} rt_damage;

typedef struct rt_solver rt_solver;

typedef struct rt_contact_world {
    npsoff_contact_def def;
    rt_collider *col;
    size_t ncol, col_cap, nlive, nstatic;
    uint32_t free_col;
    /* static shapes: a hierarchy over their boxes (planes apart), rebuilt when one is added or
     * removed (static_dirty), refitted to its items' boxes slo/shi when one moves */
    bool static_dirty, static_moved;
    rt_bvh sbvh;
    rt_v3 *slo, *shi;
    size_t slo_cap, shi_cap;
    uint32_t *sitem; /* the collider of each hierarchy item */
    size_t nsitem, sitem_cap;
    uint32_t *planes;
    size_t nplanes, planes_cap;
    /* per collider, this step: moving for every one; the rest only for the colliders in a pair
     * (act), the only ones the narrowphase, continuous collision and the solver look at */
    uint8_t *moving;         /* awake or coasting: the kernels move it */
    double (*s0)[RT_NSTATE]; /* its hot state before the kernels */
    rt_xf *x0, *x1, *xd;     /* object frame at the start, at the end, where the narrowphase looks */
    double *tccd;            /* continuous collision: its time of impact, or dt */
    uint32_t *sb;            /* its solver body, or RT_NONE (the solver sets every one) */
    uint32_t *act;           /* this step's colliders in a pair, each once, nact of them */
    size_t nact;
    uint32_t *seen; /* == stamp: the collider is in act this step */
    uint32_t stamp;
    /* the broadphase's proxies: the colliders that are not static */
    uint32_t *proxy;
    float (*box)[6];
    uint8_t *pmoving;
    size_t nproxy;
    rt_broad *broad;
    /* this step's pairs, by key */
    rt_pair *pairs;
    uint64_t *pkey, *pkey2; /* their keys (a << 32 | b), and scratch for the sort */
    size_t npairs, pair_cap, pkey_cap;
    /* manifolds and their points, this step's [cur] and the last [1 - cur] */
    rt_manifold *man[2];
    size_t nman[2], man_cap[2];
    rt_mpoint *pts[2];
    size_t npts[2], pts_cap[2];
    int cur;
    rt_solver *solver;
    /* what npsoff_env_contacts shows */
    npsoff_contact *ev;
    size_t nev, ev_cap;
    npsoff_contact_point *evp;
    size_t nevp, evp_cap;
    rt_damage *dmg;
    size_t ndmg, dmg_cap;
    npsoff_contact_stats stats;
    double dt_prev, dt_step; /* the last step's dt, and this step's */
    bool stepped;            /* a step ran since the last change: the view is current */
} rt_contact_world;

/* contact_solve.c: impacts, resting contact and penetration over this step's manifolds
 * man[cur]; writes the bodies' new state to the hot record and each point's impulses.
 * Reserve first (before the kernels); solve cannot fail. */
npsoff_status rt_solver_reserve(rt_solver **s, size_t bodies, size_t points, size_t manifolds);
void rt_solver_free(rt_solver *s);
void rt_contact_solve(npsoff_env *env, rt_contact_world *cw, double dt);
/* After the solve: which solver bodies sleep (island by island).  Fills cw's body states. */
void rt_contact_sleep(npsoff_env *env, rt_contact_world *cw, double dt);

#endif
