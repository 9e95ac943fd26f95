/* massprops.c - closure, exact mass properties, minimal bounding spheres and tessellation of
 * NPSOFF geometry, for unit density in SI.  Pure geometry: no AST, no diagnostics. */
#include "massprops.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "../common/alloc.h"
#include "parallel.h"

static const double PI = 3.14159265358979323846;

/* ---- small vector and matrix helpers ---- */

static void v_sub(const double a[3], const double b[3], double r[3]) {
    r[0] = a[0] - b[0];
    r[1] = a[1] - b[1];
    r[2] = a[2] - b[2];
}

static double v_dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static void v_cross(const double a[3], const double b[3], double r[3]) {
    double x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2], z = a[0] * b[1] - a[1] * b[0];
    r[0] = x;
    r[1] = y;
    r[2] = z;
}

static double v_dist2(const double a[3], const double b[3]) {
    double d[3];
    v_sub(a, b, d);
    return v_dot(d, d);
}

/* r = a + s * b */
static void v_madd(const double a[3], double s, const double b[3], double r[3]) {
    r[0] = a[0] + s * b[0];
    r[1] = a[1] + s * b[1];
    r[2] = a[2] + s * b[2];
}

static void props_zero(mp_props *p) { memset(p, 0, sizeof *p); }

/* Three orthonormal axes, e[k] the k-th; wrapped in a struct so it passes as const without
 * C11's pointer-to-array qualifier trouble. */
typedef struct frame {
    double e[3][3];
} frame;

/* out = R diag(d) R^T where R's columns are the axes of f: the inertia of a body whose
 * principal moments about those axes are d. */
static void frame_inertia(const frame *f, const double d[3], double out[3][3]) {
    const double(*e)[3] = f->e;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            out[i][j] = d[0] * e[0][i] * e[0][j] + d[1] * e[1][i] * e[1][j] + d[2] * e[2][i] * e[2][j];
}

/* A right-handed orthonormal frame (u, v, a) with a along axis: u x v = a.  A zero or non-finite
 * axis is taken as +Y, the format's default.  u is built against the coordinate axis least
 * aligned with a, so it never degenerates; for a = +Y it gives u = +Z, v = +X. */
static void axis_frame(const double axis[3], frame *f) {
    double len = sqrt(v_dot(axis, axis));
    double a[3] = {0, 1, 0};
    if (len > 0 && isfinite(len))
        for (int k = 0; k < 3; k++)
            a[k] = axis[k] / len;
    int m = 0;
    for (int k = 1; k < 3; k++)
        if (fabs(a[k]) < fabs(a[m])) m = k;
    double ref[3] = {0, 0, 0}, u[3], v[3];
    ref[m] = 1;
    v_cross(ref, a, u);
    double ul = sqrt(v_dot(u, u));
    for (int k = 0; k < 3; k++)
        u[k] /= ul;
    v_cross(a, u, v);
    memcpy(f->e[0], u, sizeof u);
    memcpy(f->e[1], v, sizeof v);
    memcpy(f->e[2], a, sizeof a);
}

/* ---- rotation ---- */

void mp_rotation(const double rpy[3], double r[3][3]) {
    double cr = cos(rpy[0]), sr = sin(rpy[0]); /* roll about X */
    double cy = cos(rpy[1]), sy = sin(rpy[1]); /* yaw about Y */
    double cp = cos(rpy[2]), sp = sin(rpy[2]); /* pitch about Z */
    const double rx[3][3] = {{1, 0, 0}, {0, cr, -sr}, {0, sr, cr}};
    const double ry[3][3] = {{cy, 0, sy}, {0, 1, 0}, {-sy, 0, cy}};
    const double rz[3][3] = {{cp, -sp, 0}, {sp, cp, 0}, {0, 0, 1}};
    double yz[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            yz[i][j] = ry[i][0] * rz[0][j] + ry[i][1] * rz[1][j] + ry[i][2] * rz[2][j];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            r[i][j] = yz[i][0] * rx[0][j] + yz[i][1] * rx[1][j] + yz[i][2] * rx[2][j];
}

/* ---- analytic primitives ---- */

/* A solid of revolution about e[2] through com, with moment `axial` about the axis and
 * `transverse` about any perpendicular line through the centre of mass. */
static void revolution(double mass, const double com[3], const frame *f, double transverse, double axial,
                       mp_props *out) {
    const double d[3] = {transverse, transverse, axial};
    out->mass = mass;
    memcpy(out->com, com, sizeof out->com);
    frame_inertia(f, d, out->inertia);
}

void mp_cylinder(double radius, double height, const double center[3], const double axis[3], mp_props *out) {
    frame f;
    double com[3];
    axis_frame(axis, &f);
    double m = PI * radius * radius * height;
    v_madd(center, 0.5 * height, f.e[2], com);
    revolution(m, com, &f, m * (3 * radius * radius + height * height) / 12, 0.5 * m * radius * radius, out);
}

void mp_cone(double radius, double height, const double center[3], const double axis[3], mp_props *out) {
    frame f;
    double com[3];
    axis_frame(axis, &f);
    double m = PI * radius * radius * height / 3;
    /* The centre of mass is a quarter of the way up; about it the transverse moment is
     * 3/5 m (r^2/4 + h^2) (about the apex) less m (3h/4)^2. */
    v_madd(center, 0.25 * height, f.e[2], com);
    revolution(m, com, &f, m * (3 * radius * radius / 20 + 3 * height * height / 80),
               0.3 * m * radius * radius, out);
}

void mp_sphere(double radius, const double center[3], mp_props *out) {
    props_zero(out);
    double m = 4 * PI * radius * radius * radius / 3, i = 0.4 * m * radius * radius;
    out->mass = m;
    memcpy(out->com, center, sizeof out->com);
    for (int k = 0; k < 3; k++)
        out->inertia[k][k] = i;
}

/* The box's axes in the object frame: the columns of its rotation. */
static void box_axes(const double orientation[3], frame *f) {
    double r[3][3];
    mp_rotation(orientation, r);
    for (int k = 0; k < 3; k++)
        for (int i = 0; i < 3; i++)
            f->e[k][i] = r[i][k];
}

void mp_box(const double size[3], const double center[3], const double orientation[3], mp_props *out) {
    frame f;
    box_axes(orientation, &f);
    double m = size[0] * size[1] * size[2];
    double x2 = size[0] * size[0], y2 = size[1] * size[1], z2 = size[2] * size[2];
    const double d[3] = {m * (y2 + z2) / 12, m * (x2 + z2) / 12, m * (x2 + y2) / 12};
    out->mass = m;
    memcpy(out->com, center, sizeof out->com);
    frame_inertia(&f, d, out->inertia);
}

/* ---- combining ---- */

void mp_combine(const mp_props *parts, size_t n, mp_props *out) {
    mp_props acc;
    props_zero(&acc);
    if (n == 0) {
        *out = acc;
        return;
    }
    /* Offsets from the first part's centre, not from the origin, so that far-off bodies keep
     * their precision in the weighted mean. */
    const double *ref = parts[0].com;
    double m = 0, moment[3] = {0, 0, 0}, mean[3] = {0, 0, 0};
    for (size_t i = 0; i < n; i++) {
        double d[3];
        v_sub(parts[i].com, ref, d);
        m += parts[i].mass;
        for (int k = 0; k < 3; k++) {
            moment[k] += parts[i].mass * d[k];
            mean[k] += d[k] / (double)n;
        }
    }
    /* Masses that cancel (a body and a hole of the same size) leave no centre: the plain mean of
     * the parts' centres is as good a place as any. */
    double off[3];
    for (int k = 0; k < 3; k++)
        off[k] = m != 0 ? moment[k] / m : mean[k];
    acc.mass = m;
    for (int k = 0; k < 3; k++)
        acc.com[k] = ref[k] + off[k];
    for (size_t p = 0; p < n; p++) {
        double d[3];
        v_sub(parts[p].com, ref, d);
        v_sub(d, off, d);
        double d2 = v_dot(d, d), mp = parts[p].mass;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                acc.inertia[i][j] += parts[p].inertia[i][j] + mp * ((i == j ? d2 : 0) - d[i] * d[j]);
    }
    *out = acc;
}

void mp_scale(mp_props *p, double factor) {
    p->mass *= factor;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            p->inertia[i][j] *= factor;
}

/* Polygon i's first corner and corner count. */
static uint32_t mp_field(const uint32_t *base, size_t stride, size_t i) {
    return *(const uint32_t *)(const void *)((const unsigned char *)base +
                                             i * (stride ? stride : sizeof *base));
}
#define MP_FIRST(m, i) mp_field((m)->first, (m)->stride, (i))
#define MP_COUNT(m, i) mp_field((m)->count, (m)->stride, (i))

/* ---- closure: edges grouped by their lower vertex ---- */

/* splitmix64's finaliser (the bounding sphere's random order uses it). */
static uint64_t mix64(uint64_t x) {
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9u;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebu;
    x ^= x >> 31;
    return x;
}

/* Every walk a -> b (a != b) is an edge {lo, hi} walked up (lo -> hi) or down.  The walks are
 * grouped by lo with a counting sort (offsets per vertex, then each walk placed in its group),
 * so a group holds the few edges of one vertex, and its walks are counted there.  Vertices
 * are numbered in the order the polygons first use them, so the placing writes near where it
 * wrote before: unlike a hash table of edges, memory is touched almost in order. */
typedef struct edge_groups {
    uint32_t *start; /* nverts + 1: the walks from lo are walk[start[lo] .. start[lo + 1]) */
    /* hi << 1 | down, in 32 bits while the vertices' indices fit 31 (half the memory to fault
     * in), else in 64 */
    uint32_t *walk32;
    uint64_t *walk64;
} edge_groups;

static uint64_t walk_at(const edge_groups *g, uint32_t k) { return g->walk32 ? g->walk32[k] : g->walk64[k]; }

/* Up and down walks of the edge {lo, hi}. */
static void edge_uses(const edge_groups *g, uint32_t lo, uint32_t hi, unsigned *up, unsigned *down) {
    *up = *down = 0;
    for (uint32_t k = g->start[lo]; k < g->start[lo + 1]; k++)
        if (walk_at(g, k) >> 1 == hi) {
            if (walk_at(g, k) & 1)
                ++*down;
            else
                ++*up;
        }
}

/* Whether every edge of a group is walked once up and once down: group_good32 and
 * group_good64, the same for walks of either width. */
#define GROUP_GOOD(NAME, CMP, T)                                                                             \
    static int CMP(const void *a, const void *b) {                                                           \
        T x = *(const T *)a, y = *(const T *)b;                                                              \
        return x < y ? -1 : x > y;                                                                           \
    }                                                                                                        \
    static bool NAME(T *w, uint32_t n) {                                                                     \
        if (n % 2) return false;                                                                             \
        /* Insertion sort: a group holds a vertex's few edges (a big fan goes to qsort). */                  \
        if (n > 32) {                                                                                        \
            qsort(w, n, sizeof *w, CMP);                                                                     \
        } else {                                                                                             \
            for (uint32_t i = 1; i < n; i++) {                                                               \
                T v = w[i];                                                                                  \
                uint32_t j = i;                                                                              \
                while (j > 0 && w[j - 1] > v) {                                                              \
                    w[j] = w[j - 1];                                                                         \
                    j--;                                                                                     \
                }                                                                                            \
                w[j] = v;                                                                                    \
            }                                                                                                \
        }                                                                                                    \
        /* Sorted, an edge walked once each way is the pair (hi << 1, hi << 1 | 1). */                       \
        for (uint32_t i = 0; i < n; i += 2)                                                                  \
            if (w[i] & 1 || w[i + 1] != (w[i] | 1)) return false;                                            \
        return true;                                                                                         \
    }
GROUP_GOOD(group_good32, walk_cmp32, uint32_t)
GROUP_GOOD(group_good64, walk_cmp64, uint64_t)

static bool group_good(const edge_groups *g, uint32_t from, uint32_t n) {
    return g->walk32 ? group_good32(g->walk32 + from, n) : group_good64(g->walk64 + from, n);
}

/* Whether polygon i can be used at all: its corners must index the pool.  The caller
 * validates indices; a polygon that slips through is left out rather than read out of bounds,
 * so the surface reads as open around it. */
static bool poly_valid(const mp_mesh *mesh, size_t i) {
    const uint32_t *c = mesh->corners + MP_FIRST(mesh, i);
    for (uint32_t j = 0; j < MP_COUNT(mesh, i); j++)
        if (c[j] >= mesh->nverts) return false;
    return true;
}

/* The work of one analysis, shared by its tasks (parallel.h).  The polygons are taken in
 * chunks of MP_CHUNK, each summed on its own from zero and the chunks' sums added in order,
 * so the sums are the same bits whatever the number of threads; the edge groups are split
 * into ranges of lower vertices, one per thread, whose outcome (every group good or not)
 * does not depend on the split. */
enum { MP_CHUNK = 1 << 16, MP_MAX_RANGES = 64 };

typedef struct moments moments;

typedef struct analyse_job {
    const mp_mesh *mesh;
    bool *valid;
    struct chunk_sums *chunks;
    size_t nchunks;
    double ref[3];
    edge_groups g;
    size_t nranges;
    uint32_t range[MP_MAX_RANGES + 1]; /* range r is lower vertices [range[r], range[r + 1]) */
    bool range_good[MP_MAX_RANGES];
} analyse_job;

/* Counts the walks of polygon i whose lower vertex is in [lo, hi), shifted by two (see below). */
static void count_walks(const analyse_job *job, size_t i, uint32_t lo, uint32_t hi) {
    const mp_mesh *mesh = job->mesh;
    const uint32_t *c = mesh->corners + MP_FIRST(mesh, i);
    uint32_t n = MP_COUNT(mesh, i);
    for (uint32_t j = 0; j < n; j++) {
        uint32_t a = c[j], b = c[j + 1 < n ? j + 1 : 0];
        uint32_t m = a < b ? a : b;
        if (a != b && m >= lo && m < hi) job->g.start[m + 2]++;
    }
}

static void task_count(void *user, size_t r) {
    analyse_job *job = user;
    uint32_t lo = job->range[r], hi = job->range[r + 1];
    for (size_t i = 0; i < job->mesh->npolys; i++)
        if (job->valid[i]) count_walks(job, i, lo, hi);
}

/* Places the walks of range r in their groups and judges the groups. */
static void task_place(void *user, size_t r) {
    analyse_job *job = user;
    const mp_mesh *mesh = job->mesh;
    uint32_t *start = job->g.start;
    uint32_t lo_v = job->range[r], hi_v = job->range[r + 1];
    /* The range's first group begins where the range before ends, a slot that range's task
     * moves while it places: read it before placing starts. */
    uint32_t begin = start[lo_v + 1];
    for (size_t i = 0; i < mesh->npolys; i++) {
        if (!job->valid[i]) continue;
        const uint32_t *c = mesh->corners + MP_FIRST(mesh, i);
        uint32_t n = MP_COUNT(mesh, i);
        for (uint32_t j = 0; j < n; j++) {
            uint32_t a = c[j], b = c[j + 1 < n ? j + 1 : 0];
            if (a == b) continue;
            uint32_t lo = a < b ? a : b, hi = a < b ? b : a;
            if (lo < lo_v || lo >= hi_v) continue;
            uint32_t k = start[lo + 1]++;
            if (job->g.walk32)
                job->g.walk32[k] = hi << 1 | (a > b);
            else
                job->g.walk64[k] = (uint64_t)hi << 1 | (a > b);
        }
    }
    /* Now start[lo + 1] is the end of lo's group, start[lo] its beginning. */
    bool good = true;
    for (uint32_t v = lo_v; v < hi_v && good; v++) {
        uint32_t from = v == lo_v ? begin : start[v];
        good = group_good(&job->g, from, start[v + 1] - from);
    }
    job->range_good[r] = good;
}

/* Counts each edge's walks, then, unless every edge is walked once each way, walks the
 * polygons again in order so that the edge reported is the first bad one by polygon and
 * corner.  Zero-length edges (a corner repeated next to itself) close nothing and open
 * nothing, so they are skipped. */
static bool closure(analyse_job *job, size_t nedges, unsigned threads, mp_scratch *scratch, mp_solid *out) {
    const mp_mesh *mesh = job->mesh;
    const bool *valid = job->valid;
    out->closure = MP_CLOSED;
    if (nedges > UINT32_MAX || mesh->nverts >= UINT32_MAX) return false;
    edge_groups *g = &job->g;
    /* The walks, then the groups' offsets, in one block of working memory. */
    bool narrow = mesh->nverts < ((size_t)1 << 31);
    size_t walk_bytes = (nedges ? nedges : 1) * (narrow ? sizeof(uint32_t) : sizeof(uint64_t));
    walk_bytes = (walk_bytes + 7) & ~(size_t)7;
    size_t start_bytes = (mesh->nverts + 2) * sizeof *g->start;
    unsigned char *block = mp_scratch_get(scratch, walk_bytes + start_bytes);
    if (!block) return false;
    g->walk32 = narrow ? (uint32_t *)(void *)block : NULL;
    g->walk64 = narrow ? NULL : (uint64_t *)(void *)block;
    g->start = (uint32_t *)(void *)(block + walk_bytes);
    memset(g->start, 0, start_bytes);
    /* Ranges of lower vertices, one per thread (a small mesh is one range). */
    size_t nranges = threads > 1 && mesh->nverts >= MP_CHUNK ? threads : 1;
    if (nranges > MP_MAX_RANGES) nranges = MP_MAX_RANGES;
    job->nranges = nranges;
    for (size_t r = 0; r <= nranges; r++)
        job->range[r] = (uint32_t)((uint64_t)mesh->nverts * r / nranges);
    /* Counts per lower vertex, shifted by one so that the running sum leaves start[lo] at
     * each group's first slot after placing. */
    par_run(nranges, threads, task_count, job);
    for (size_t v = 2; v < mesh->nverts + 2; v++)
        g->start[v] += g->start[v - 1];
    par_run(nranges, threads, task_place, job);
    bool all_good = true;
    for (size_t r = 0; r < nranges; r++)
        all_good = all_good && job->range_good[r];
    for (size_t i = 0; i < mesh->npolys && !all_good && out->closure == MP_CLOSED; i++) {
        if (!valid[i]) continue;
        const uint32_t *c = mesh->corners + MP_FIRST(mesh, i);
        uint32_t n = MP_COUNT(mesh, i);
        for (uint32_t j = 0; j < n; j++) {
            uint32_t a = c[j], b = c[j + 1 < n ? j + 1 : 0];
            if (a == b) continue;
            unsigned up, down;
            edge_uses(g, a < b ? a : b, a < b ? b : a, &up, &down);
            if (up == 1 && down == 1) continue;
            out->closure = up + down == 1 ? MP_OPEN : up + down > 2 ? MP_NON_MANIFOLD : MP_INCONSISTENT;
            out->bad_edge[0] = a;
            out->bad_edge[1] = b;
            out->bad_poly = i;
            break;
        }
    }
    return true;
}

/* ---- integrals ---- */

/* Running sums of one body: mass, first moment and second moments (xx yy zz xy xz yz) about
 * the reference point. */
struct moments {
    double m, m1[3], m2[6];
};

/* Adds w * (sum of p p^T over the corners + s s^T), s the sum of the corners: the shared shape
 * of a tetrahedron's (w = V/20, fourth corner at the reference) and a triangle's (w = A/12)
 * exact second moments. */
static void second_moments(moments *acc, double w, const double *p[3], const double s[3]) {
    static const int I[6] = {0, 1, 2, 0, 0, 1}, J[6] = {0, 1, 2, 1, 2, 2};
    for (int k = 0; k < 6; k++) {
        int i = I[k], j = J[k];
        acc->m2[k] += w * (p[0][i] * p[0][j] + p[1][i] * p[1][j] + p[2][i] * p[2][j] + s[i] * s[j]);
    }
}

/* Mass properties from moments about ref: centre m1 / m, inertia tr(C) 1 - C of the second
 * moments C moved to the centre.  No mass means no centre: ref stands in. */
static void moments_finish(const moments *acc, const double ref[3], mp_props *out) {
    props_zero(out);
    out->mass = acc->m;
    if (acc->m == 0) {
        memcpy(out->com, ref, sizeof out->com);
        return;
    }
    double c[3], m2[6];
    for (int k = 0; k < 3; k++)
        c[k] = acc->m1[k] / acc->m;
    static const int I[6] = {0, 1, 2, 0, 0, 1}, J[6] = {0, 1, 2, 1, 2, 2};
    for (int k = 0; k < 6; k++)
        m2[k] = acc->m2[k] - acc->m * c[I[k]] * c[J[k]];
    double tr = m2[0] + m2[1] + m2[2];
    for (int k = 0; k < 6; k++) {
        int i = I[k], j = J[k];
        out->inertia[i][j] = out->inertia[j][i] = (i == j ? tr : 0) - m2[k];
    }
    for (int k = 0; k < 3; k++)
        out->com[k] = ref[k] + c[k];
}

/* Corner j of polygon c, relative to the reference point. */
static void corner_rel(const mp_mesh *mesh, const uint32_t *c, uint32_t j, const double ref[3], double p[3]) {
    v_sub(mesh->verts[c[j]], ref, p);
}

/* Adds one polygon, fanned from its first corner, to the solid and shell sums.  Each fan
 * triangle's area is signed against the polygon's Newell normal, so the fan of a non-convex
 * polygon (whose triangles may fold back over the outside) still integrates to the polygon. */
static void add_polygon(const mp_mesh *mesh, size_t i, const double ref[3], moments *solid, double *solid_err,
                        moments *shell) {
    const uint32_t *c = mesh->corners + MP_FIRST(mesh, i);
    uint32_t n = MP_COUNT(mesh, i);
    if (n < 3) return;
    double p0[3], p1[3], p2[3], e1[3], e2[3], cr[3], normal[3] = {0, 0, 0};
    corner_rel(mesh, c, 0, ref, p0);
    corner_rel(mesh, c, 1, ref, p1);
    for (uint32_t j = 2; j < n; j++) {
        corner_rel(mesh, c, j, ref, p2);
        v_sub(p1, p0, e1);
        v_sub(p2, p0, e2);
        v_cross(e1, e2, cr);
        for (int k = 0; k < 3; k++)
            normal[k] += cr[k];
        memcpy(p1, p2, sizeof p1);
    }
    double nlen = sqrt(v_dot(normal, normal));
    corner_rel(mesh, c, 1, ref, p1);
    for (uint32_t j = 2; j < n; j++) {
        corner_rel(mesh, c, j, ref, p2);
        const double *tri[3] = {p0, p1, p2};
        double s[3] = {p0[0] + p1[0] + p2[0], p0[1] + p1[1] + p2[1], p0[2] + p1[2] + p2[2]};

        /* The signed tetrahedron (reference, p0, p1, p2). */
        v_cross(p1, p2, cr);
        double vol = v_dot(p0, cr) / 6;
        solid->m += vol;
        *solid_err += sqrt(v_dot(p0, p0) * v_dot(p1, p1) * v_dot(p2, p2)) / 6;
        for (int k = 0; k < 3; k++)
            solid->m1[k] += vol * s[k] / 4;
        second_moments(solid, vol / 20, tri, s);

        /* The triangle as a thin lamina.  A polygon with no area (its Newell normal vanishes)
         * but twisted corners still has a skin: its triangles count unsigned. */
        v_sub(p1, p0, e1);
        v_sub(p2, p0, e2);
        v_cross(e1, e2, cr);
        double area = nlen > 0 ? 0.5 * v_dot(cr, normal) / nlen : 0.5 * sqrt(v_dot(cr, cr));
        shell->m += area;
        for (int k = 0; k < 3; k++)
            shell->m1[k] += area * s[k] / 3;
        second_moments(shell, area / 12, tri, s);
        memcpy(p1, p2, sizeof p1);
    }
}

/* A closed surface whose volume is within this many units of rounding encloses nothing (a face
 * glued to its own reverse).  The unit is the sum of |p0| |p1| |p2| / 6 over the tetrahedra,
 * which bounds each determinant's size and so its rounding: a ratio of the volume to the sum of
 * |tetrahedron volumes| would fail when the reference point lies in the faces' plane. */
#define ZERO_VOLUME_ULPS 64

/* One chunk's sums: its edges (corners), the sum of its corners, and its integrals about the
 * reference point. */
typedef struct chunk_sums {
    size_t nedges;
    double sum[3];
    moments solid, shell;
    double solid_err;
} chunk_sums;

static void chunk_bounds(const analyse_job *job, size_t c, size_t *from, size_t *to) {
    *from = c * MP_CHUNK;
    *to = job->mesh->npolys - *from < MP_CHUNK ? job->mesh->npolys : *from + MP_CHUNK;
}

/* Which polygons can be used, their corners and the corners' sum, chunk c. */
static void task_scan(void *user, size_t c) {
    analyse_job *job = user;
    const mp_mesh *mesh = job->mesh;
    chunk_sums *cs = &job->chunks[c];
    size_t from, to, nedges = 0;
    double sum[3] = {0, 0, 0};
    chunk_bounds(job, c, &from, &to);
    for (size_t i = from; i < to; i++) {
        job->valid[i] = poly_valid(mesh, i);
        if (!job->valid[i]) continue;
        nedges += MP_COUNT(mesh, i);
        const uint32_t *cr = mesh->corners + MP_FIRST(mesh, i);
        for (uint32_t j = 0; j < MP_COUNT(mesh, i); j++)
            for (int k = 0; k < 3; k++)
                sum[k] += mesh->verts[cr[j]][k];
    }
    cs->nedges = nedges;
    memcpy(cs->sum, sum, sizeof sum);
}

/* The integrals of chunk c about the reference point. */
static void task_integrate(void *user, size_t c) {
    analyse_job *job = user;
    chunk_sums *cs = &job->chunks[c];
    size_t from, to;
    chunk_bounds(job, c, &from, &to);
    memset(&cs->solid, 0, sizeof cs->solid);
    memset(&cs->shell, 0, sizeof cs->shell);
    cs->solid_err = 0;
    for (size_t i = from; i < to; i++)
        if (job->valid[i]) add_polygon(job->mesh, i, job->ref, &cs->solid, &cs->solid_err, &cs->shell);
}

static void moments_add(moments *acc, const moments *m) {
    acc->m += m->m;
    for (int k = 0; k < 3; k++)
        acc->m1[k] += m->m1[k];
    for (int k = 0; k < 6; k++)
        acc->m2[k] += m->m2[k];
}

void *mp_scratch_get(mp_scratch *s, size_t size) {
    if (s->size >= size) return s->p;
    common_free(s->p); /* not realloc: what it holds is not kept */
    s->p = NULL;
    s->size = 0;
    size = common_huge_size(size);
    void *p = common_malloc(size);
    if (!p) return NULL;
    common_advise_huge(p, size);
    s->p = p;
    s->size = size;
    return p;
}

void mp_scratch_release(mp_scratch *s) {
    common_free(s->p);
    s->p = NULL;
    s->size = 0;
}

bool mp_analyse(const mp_mesh *mesh, mp_solid *out) { return mp_analyse_threads(mesh, 1, NULL, out); }

bool mp_analyse_threads(const mp_mesh *mesh, unsigned threads, mp_scratch *scratch, mp_solid *out) {
    memset(out, 0, sizeof *out);
    out->closure = MP_CLOSED;
    analyse_job job;
    memset(&job, 0, sizeof job);
    job.mesh = mesh;
    job.valid = common_calloc(mesh->npolys, sizeof *job.valid);
    if (!job.valid) return false;
    /* One chunk (most objects) needs no memory for its sums. */
    chunk_sums one;
    job.nchunks = mesh->npolys ? (mesh->npolys - 1) / MP_CHUNK + 1 : 1;
    job.chunks = job.nchunks == 1 ? &one : common_calloc(job.nchunks, sizeof *job.chunks);
    if (!job.chunks) {
        common_free(job.valid);
        return false;
    }
    memset(job.chunks, 0, job.nchunks * sizeof *job.chunks);

    /* The reference point is the mean of the corners: inside the object's extent, so an
     * object far from the origin is integrated in small coordinates. */
    par_run(job.nchunks, threads, task_scan, &job);
    size_t nedges = job.chunks[0].nedges;
    double sum[3];
    memcpy(sum, job.chunks[0].sum, sizeof sum);
    for (size_t c = 1; c < job.nchunks; c++) {
        nedges += job.chunks[c].nedges;
        for (int k = 0; k < 3; k++)
            sum[k] += job.chunks[c].sum[k];
    }
    if (nedges)
        for (int k = 0; k < 3; k++)
            job.ref[k] = sum[k] / (double)nedges;

    mp_scratch own = {NULL, 0};
    bool ok = closure(&job, nedges, threads, scratch ? scratch : &own, out);
    mp_scratch_release(&own);
    if (ok) par_run(job.nchunks, threads, task_integrate, &job);
    common_free(job.valid);
    if (!ok) {
        if (job.chunks != &one) common_free(job.chunks);
        return false;
    }
    moments solid = job.chunks[0].solid, shell = job.chunks[0].shell;
    double solid_err = job.chunks[0].solid_err;
    for (size_t c = 1; c < job.nchunks; c++) {
        moments_add(&solid, &job.chunks[c].solid);
        moments_add(&shell, &job.chunks[c].shell);
        solid_err += job.chunks[c].solid_err;
    }
    if (job.chunks != &one) common_free(job.chunks);

    out->area = shell.m;
    moments_finish(&shell, job.ref, &out->shell);
    if (out->closure == MP_CLOSED) {
        if (fabs(solid.m) <= ZERO_VOLUME_ULPS * DBL_EPSILON * solid_err) memset(&solid, 0, sizeof solid);
        out->volume = solid.m;
        moments_finish(&solid, job.ref, &out->solid);
    }
    return true;
}

/* ---- the minimal bounding sphere ---- */

/* A ball as centre and squared radius; r2 < 0 is the empty ball that every point is outside. */
typedef struct ball {
    double c[3];
    double r2;
} ball;

/* A point counts as outside only beyond this relative margin: cospherical points (a cube's
 * corners) must not keep pushing each other out on rounding alone.  The final radius is
 * measured, so the margin never leaves a point outside. */
#define BALL_MARGIN 1e-13

static bool ball_outside(const ball *b, const double p[3]) {
    return v_dist2(p, b->c) > b->r2 * (1 + BALL_MARGIN);
}

static void ball_diametral(const double *p, const double *q, ball *b) {
    for (int k = 0; k < 3; k++)
        b->c[k] = 0.5 * (p[k] + q[k]);
    b->r2 = 0.25 * v_dist2(p, q);
}

/* Whether b holds every support point (to the margin). */
static bool ball_holds(const ball *b, const double *s[], int k) {
    for (int i = 0; i < k; i++)
        if (v_dist2(s[i], b->c) > b->r2 * (1 + 1e-9)) return false;
    return true;
}

/* The circumcircle of three points, as a sphere, when they span a triangle. */
static bool ball_circle(const double *p0, const double *p1, const double *p2, ball *b) {
    double a[3], c[3], axc[3], t[3], u[3];
    v_sub(p1, p0, a);
    v_sub(p2, p0, c);
    v_cross(a, c, axc);
    double aa = v_dot(a, a), cc = v_dot(c, c), den = 2 * v_dot(axc, axc);
    /* sin of the angle at p0 below ~1e-10: collinear for our purposes. */
    if (!(den > 2e-20 * aa * cc) || den == 0) return false;
    for (int k = 0; k < 3; k++)
        t[k] = aa * c[k] - cc * a[k];
    v_cross(t, axc, u);
    for (int k = 0; k < 3; k++)
        u[k] /= den;
    for (int k = 0; k < 3; k++)
        b->c[k] = p0[k] + u[k];
    b->r2 = v_dot(u, u);
    return isfinite(b->r2);
}

/* The sphere through four points, when they span a tetrahedron. */
static bool ball_sphere4(const double *s[4], ball *b) {
    double a[3], c[3], d[3], cd[3], da[3], ac[3], u[3];
    v_sub(s[1], s[0], a);
    v_sub(s[2], s[0], c);
    v_sub(s[3], s[0], d);
    v_cross(c, d, cd);
    v_cross(d, a, da);
    v_cross(a, c, ac);
    double det = v_dot(a, cd);
    double scale = sqrt(v_dot(a, a) * v_dot(c, c) * v_dot(d, d));
    if (!(fabs(det) > 1e-10 * scale) || det == 0) return false;
    double aa = v_dot(a, a), cc = v_dot(c, c), dd = v_dot(d, d);
    for (int k = 0; k < 3; k++)
        u[k] = (aa * cd[k] + cc * da[k] + dd * ac[k]) / (2 * det);
    for (int k = 0; k < 3; k++)
        b->c[k] = s[0][k] + u[k];
    b->r2 = v_dot(u, u);
    return isfinite(b->r2);
}

/* The smallest ball among those through two or three of the k support points that holds all
 * of them: the fallback when the support is degenerate (collinear or coplanar), where no
 * ball has every point on its boundary or the one that does is ill-conditioned. */
static void ball_subsets(const double *s[], int k, ball *best) {
    best->r2 = INFINITY;
    ball b;
    for (int i = 0; i < k; i++)
        for (int j = i + 1; j < k; j++) {
            ball_diametral(s[i], s[j], &b);
            if (b.r2 < best->r2 && ball_holds(&b, s, k)) *best = b;
            for (int l = j + 1; l < k; l++)
                if (ball_circle(s[i], s[j], s[l], &b) && b.r2 < best->r2 && ball_holds(&b, s, k)) *best = b;
        }
    if (best->r2 == INFINITY) { /* rounding rejected every candidate: centre on the first */
        memcpy(best->c, s[0], sizeof best->c);
        best->r2 = 0;
        for (int i = 1; i < k; i++)
            best->r2 = fmax(best->r2, v_dist2(s[i], best->c));
    }
}

/* The smallest ball with the k <= 4 support points on its boundary. */
static void ball_of(const double *s[4], int k, ball *b) {
    switch (k) {
    case 0:
        memset(b->c, 0, sizeof b->c);
        b->r2 = -1;
        return;
    case 1:
        memcpy(b->c, s[0], sizeof b->c);
        b->r2 = 0;
        return;
    case 2: ball_diametral(s[0], s[1], b); return;
    case 3:
        if (ball_circle(s[0], s[1], s[2], b) && ball_holds(b, s, 3)) return;
        ball_subsets(s, 3, b);
        return;
    default:
        if (ball_sphere4(s, b) && ball_holds(b, s, 4)) return;
        ball_subsets(s, 4, b);
        return;
    }
}

/* Gärtner's move-to-front form of Welzl's algorithm: the points are a doubly linked list;
 * the recursion is over the support set only (at most four deep), the point set is walked
 * iteratively, and a point found outside moves to the front so later passes meet the
 * extreme points first. */
#define NIL UINT32_MAX
typedef struct mtf_ctx {
    const double (*p)[3];
    uint32_t *next, *prev; /* 32-bit links: a third less memory to fault in than size_t */
    uint32_t head;
    const double *support[4];
    ball b;
} mtf_ctx;

static void mtf_move_to_front(mtf_ctx *x, uint32_t i) {
    if (x->head == i) return;
    x->next[x->prev[i]] = x->next[i];
    if (x->next[i] != NIL) x->prev[x->next[i]] = x->prev[i];
    x->next[i] = x->head;
    x->prev[i] = NIL;
    x->prev[x->head] = i;
    x->head = i;
}

/* The smallest ball holding the list up to (not including) end, with the k support points on
 * its boundary. */
static void mtf_ball(mtf_ctx *x, uint32_t end, int k) {
    ball_of(x->support, k, &x->b);
    if (k == 4) return;
    for (uint32_t i = x->head; i != end;) {
        uint32_t next = x->next[i]; /* the inner call only reorders what lies before i */
        if (ball_outside(&x->b, x->p[i])) {
            x->support[k] = x->p[i];
            mtf_ball(x, i, k + 1);
            mtf_move_to_front(x, i);
        }
        i = next;
    }
}

/* The same algorithm in Welzl's plain prefix form over an affine permutation t -> (a t + c)
 * mod n, which needs no memory: the fallback when the list cannot be allocated. */
typedef struct prefix_ctx {
    const double (*p)[3];
    size_t n, a, c;
    const double *support[4];
    ball b;
} prefix_ctx;

static void prefix_ball(prefix_ctx *x, size_t end, int k) {
    ball_of(x->support, k, &x->b);
    if (k == 4) return;
    for (size_t t = 0; t < end; t++) {
        const double *q = x->p[(x->a * t + x->c) % x->n];
        if (ball_outside(&x->b, q)) {
            x->support[k] = q;
            prefix_ball(x, t, k + 1);
        }
    }
}

static size_t gcd(size_t a, size_t b) {
    while (b) {
        size_t t = a % b;
        a = b;
        b = t;
    }
    return a;
}

/* splitmix64: a fixed seed gives every run the same permutation, hence the same sphere. */
static uint64_t rng_next(uint64_t *state) {
    *state += 0x9e3779b97f4a7c15u;
    return mix64(*state);
}

/* Fills ball b by the move-to-front form over a shuffled copy; false when memory runs out or
 * there are too many points for 32-bit links (beyond 4e9 points, 96 GB of input). */
static bool bounding_mtf(const double (*pts)[3], size_t n, mp_scratch *scratch, ball *b) {
    if ((uint64_t)n >= NIL || n > SIZE_MAX / (sizeof(double[3]) + 2 * sizeof(uint32_t))) return false;
    /* One block for the copy and its links: fewer fresh pages to fault in, as huge pages. */
    size_t bytes = n * (sizeof(double[3]) + 2 * sizeof(uint32_t));
    double(*p)[3] = mp_scratch_get(scratch, bytes);
    if (!p) return false;
    uint32_t *next = (uint32_t *)(void *)(p + n), *prev = next + n;
    /* Fisher-Yates into a contiguous copy: the expected linear time needs a random order, and
     * the copy keeps the list walk sequential in memory. */
    memcpy(p, pts, n * sizeof *p);
    uint64_t seed = 0x6d617373u; /* "mass" */
    for (size_t i = n - 1; i > 0; i--) {
        size_t j = (size_t)(rng_next(&seed) % ((uint64_t)i + 1));
        double t[3];
        memcpy(t, p[i], sizeof t);
        memcpy(p[i], p[j], sizeof t);
        memcpy(p[j], t, sizeof t);
    }
    for (uint32_t i = 0; i < n; i++) {
        next[i] = i + 1 < n ? i + 1 : NIL;
        prev[i] = i ? i - 1 : NIL;
    }
    mtf_ctx x = {(const double(*)[3])p, next, prev, 0, {NULL, NULL, NULL, NULL}, {{0, 0, 0}, -1}};
    mtf_ball(&x, NIL, 0);
    *b = x.b;
    return true;
}

static void bounding_prefix(const double (*pts)[3], size_t n, ball *b) {
    prefix_ctx x = {pts, n, 1, 0, {NULL, NULL, NULL, NULL}, {{0, 0, 0}, -1}};
    /* A multiplier near n / golden ratio, made coprime to n; products stay below 2^64 only
     * while n fits 32 bits, beyond which the input order has to do. */
    if (n > 2 && (uint64_t)n <= UINT32_MAX) {
        size_t a = (size_t)((double)n * 0.6180339887498949) | 1;
        while (gcd(a, n) != 1)
            a++;
        x.a = a % n;
        x.c = n / 3;
    }
    prefix_ball(&x, n, 0);
    *b = x.b;
}

void mp_bounding_sphere(const double (*pts)[3], size_t n, double center[3], double *radius) {
    mp_bounding_sphere_scratch(pts, n, NULL, center, radius);
}

void mp_bounding_sphere_scratch(const double (*pts)[3], size_t n, mp_scratch *scratch, double center[3],
                                double *radius) {
    memset(center, 0, 3 * sizeof *center);
    *radius = 0;
    if (n == 0) return;
    ball b;
    mp_scratch own = {NULL, 0};
    if (!bounding_mtf(pts, n, scratch ? scratch : &own, &b)) bounding_prefix(pts, n, &b);
    mp_scratch_release(&own);
    /* The radius is measured, not taken from the support: the margin in ball_outside and the
     * rounding of the circumsphere would otherwise leave points a hair outside. */
    double r2 = 0;
    for (size_t i = 0; i < n; i++) {
        double d2 = v_dist2(pts[i], b.c);
        if (d2 > r2) r2 = d2; /* fmax(r2, d2), a NaN left out, without the call */
    }
    memcpy(center, b.c, sizeof b.c);
    *radius = sqrt(r2);
}

/* ---- tessellation ---- */

/* The ring of n points at radius r around axis e[2] through c, counter-clockwise seen from
 * the tip of the axis; reversed, it runs clockwise (a face looking down the axis). */
static void ring(const frame *f, const double c[3], double r, uint32_t n, bool reversed, double (*out)[3]) {
    const double(*e)[3] = f->e;
    for (uint32_t j = 0; j < n; j++) {
        double t = 2 * PI * (double)j / (double)n, cs = r * cos(t), sn = r * sin(t);
        double *q = out[reversed ? n - 1 - j : j];
        for (int k = 0; k < 3; k++)
            q[k] = c[k] + cs * e[0][k] + sn * e[1][k];
    }
}

static double (*points_new(uint32_t n, uint32_t rows))[3] {
    if ((size_t)n > SIZE_MAX / rows) return NULL;
    return common_calloc((size_t)n * rows, sizeof(double[3]));
}

/* Every vertex is computed once and copied into each polygon that uses it, so neighbours share
 * exact coordinates and the IR's deduplication closes the surface. */
bool mp_tessellate_cylinder(double radius, double height, const double center[3], const double axis[3],
                            uint32_t quality, mp_emit_fn emit, void *user) {
    uint32_t n = quality >= 5 ? quality - 2 : 3;
    frame f;
    double top_c[3];
    axis_frame(axis, &f);
    v_madd(center, height, f.e[2], top_c);
    double(*pts)[3] = points_new(n, 2);
    if (!pts) return false;
    double(*bottom)[3] = pts, (*top)[3] = pts + n; /* bottom reversed: it is the base as drawn */
    ring(&f, center, radius, n, true, bottom);
    ring(&f, top_c, radius, n, false, top);
    bool ok = true;
    for (uint32_t j = 0; j < n && ok; j++) {
        uint32_t k = j + 1 < n ? j + 1 : 0;
        double quad[4][3];
        memcpy(quad[0], bottom[n - 1 - j], sizeof quad[0]);
        memcpy(quad[1], bottom[n - 1 - k], sizeof quad[1]);
        memcpy(quad[2], top[k], sizeof quad[2]);
        memcpy(quad[3], top[j], sizeof quad[3]);
        ok = emit(user, (const double(*)[3])quad, 4);
    }
    ok = ok && emit(user, (const double(*)[3])top, n) && emit(user, (const double(*)[3])bottom, n);
    common_free(pts);
    return ok;
}

bool mp_tessellate_cone(double radius, double height, const double center[3], const double axis[3],
                        uint32_t quality, mp_emit_fn emit, void *user) {
    uint32_t n = quality >= 4 ? quality - 1 : 3;
    frame f;
    double apex[3];
    axis_frame(axis, &f);
    v_madd(center, height, f.e[2], apex);
    double(*base)[3] = points_new(n, 1);
    if (!base) return false;
    ring(&f, center, radius, n, true, base);
    bool ok = true;
    for (uint32_t j = 0; j < n && ok; j++) {
        uint32_t k = j + 1 < n ? j + 1 : 0;
        double tri[3][3];
        memcpy(tri[0], base[n - 1 - j], sizeof tri[0]);
        memcpy(tri[1], base[n - 1 - k], sizeof tri[1]);
        memcpy(tri[2], apex, sizeof tri[2]);
        ok = emit(user, (const double(*)[3])tri, 3);
    }
    ok = ok && emit(user, (const double(*)[3])base, n);
    common_free(base);
    return ok;
}

/* The UV sphere: `stacks` bands from pole to pole (+Y to -Y), `slices` around.  stacks *
 * slices polygons, with slices ~ 2 stacks so the quads are near square at the equator. */
bool mp_tessellate_sphere(double radius, const double center[3], uint32_t quality, mp_emit_fn emit,
                          void *user) {
    uint32_t q = quality >= 8 ? quality : 8;
    uint32_t stacks = (uint32_t)sqrt((double)q / 2);
    if (stacks < 2) stacks = 2;
    while ((uint64_t)stacks * stacks * 2 > q)
        stacks--; /* sqrt may round up */
    uint32_t slices = q / stacks;
    static const frame f = {{{0, 0, 1}, {1, 0, 0}, {0, 1, 0}}};
    double(*rows)[3] = points_new(slices, 2);
    if (!rows) return false;
    double(*upper)[3] = rows, (*lower)[3] = rows + slices, north[3], south[3];
    v_madd(center, radius, f.e[2], north);
    v_madd(center, -radius, f.e[2], south);
    bool ok = true;
    for (uint32_t s = 1; s < stacks && ok; s++) {
        double phi = PI * (double)s / (double)stacks, ring_c[3];
        v_madd(center, radius * cos(phi), f.e[2], ring_c);
        ring(&f, ring_c, radius * sin(phi), slices, false, lower);
        for (uint32_t j = 0; j < slices && ok; j++) {
            uint32_t k = j + 1 < slices ? j + 1 : 0;
            double poly[4][3];
            memcpy(poly[0], lower[j], sizeof poly[0]);
            memcpy(poly[1], lower[k], sizeof poly[1]);
            if (s == 1) {
                memcpy(poly[2], north, sizeof poly[2]);
                ok = emit(user, (const double(*)[3])poly, 3);
            } else {
                memcpy(poly[2], upper[k], sizeof poly[2]);
                memcpy(poly[3], upper[j], sizeof poly[3]);
                ok = emit(user, (const double(*)[3])poly, 4);
            }
        }
        double(*t)[3] = upper;
        upper = lower;
        lower = t;
    }
    for (uint32_t j = 0; j < slices && ok; j++) {
        uint32_t k = j + 1 < slices ? j + 1 : 0;
        double tri[3][3];
        memcpy(tri[0], south, sizeof tri[0]);
        memcpy(tri[1], upper[k], sizeof tri[1]);
        memcpy(tri[2], upper[j], sizeof tri[2]);
        ok = emit(user, (const double(*)[3])tri, 3);
    }
    common_free(rows);
    return ok;
}

bool mp_tessellate_box(const double size[3], const double center[3], const double orientation[3],
                       uint32_t quality, mp_emit_fn emit, void *user) {
    (void)quality; /* six faces at any quality */
    frame f;
    double corner[8][3];
    box_axes(orientation, &f);
    /* Corner b has bit k set when it lies on the + side of axis k. */
    for (int b = 0; b < 8; b++)
        for (int i = 0; i < 3; i++) {
            corner[b][i] = center[i];
            for (int k = 0; k < 3; k++)
                corner[b][i] += ((b >> k & 1) ? 0.5 : -0.5) * size[k] * f.e[k][i];
        }
    /* The face on side s of axis k, in the axes (k+1, k+2) whose cross product is axis k:
     * (-,-) (+,-) (+,+) (-,+) runs counter-clockwise seen from the + side. */
    static const int walk[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    for (int k = 0; k < 3; k++)
        for (int s = 1; s >= 0; s--) {
            double quad[4][3];
            for (int j = 0; j < 4; j++) {
                const int *w = walk[s ? j : 3 - j];
                int b = s << k | w[0] << (k + 1) % 3 | w[1] << (k + 2) % 3;
                memcpy(quad[j], corner[b], sizeof quad[j]);
            }
            if (!emit(user, (const double(*)[3])quad, 4)) return false;
        }
    return true;
}
