/* test_massprops.c - mass properties, closure, bounding spheres, rotations and tessellation:
 * closed forms where they exist, convergence for tessellations, brute-force oracles for the
 * rest.  Library memory goes through cmocka's checked allocator, so a leak fails the suite. */
#include <math.h>
#include <stdlib.h>

#include "testutil.h"

#include "massprops.h"
#include "npsoff/defaults.h"

static const double PI = 3.14159265358979323846;

/* ---- assertions on doubles ---- */

#define assert_close(got, want, tol)                                                                         \
    do {                                                                                                     \
        double g_ = (got), w_ = (want), t_ = (tol);                                                          \
        if (!(fabs(g_ - w_) <= t_)) {                                                                        \
            print_error("%s = %.17g, want %.17g (off by %.3g, tolerance %.3g)\n", #got, g_, w_,              \
                        fabs(g_ - w_), t_);                                                                  \
            fail();                                                                                          \
        }                                                                                                    \
    } while (0)
#define assert_rel(got, want, rel) assert_close(got, want, (rel)*fabs(want))

static void mat_diff_at(const double a[3][3], const double b[3][3], double tol, const char *file, int line) {
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            if (!(fabs(a[i][j] - b[i][j]) <= tol)) {
                print_error("[%d][%d] = %.17g, want %.17g (tolerance %.3g)\n", i, j, a[i][j], b[i][j], tol);
                _fail(file, line);
            }
}
#define assert_mat_close(a, b, tol)                                                                          \
    mat_diff_at((const double(*)[3])(a), (const double(*)[3])(b), tol, __FILE__, __LINE__)

static double mat_max_abs(const double a[3][3]) {
    double m = 0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            m = fmax(m, fabs(a[i][j]));
    return m;
}

/* Asserts two bodies agree: mass and inertia relative to their size, centre to `len`. */
static void props_close_at(const mp_props *got, const mp_props *want, double rel, double len,
                           const char *file, int line) {
    if (!(fabs(got->mass - want->mass) <= rel * fabs(want->mass))) {
        print_error("mass %.17g, want %.17g\n", got->mass, want->mass);
        _fail(file, line);
    }
    for (int k = 0; k < 3; k++)
        if (!(fabs(got->com[k] - want->com[k]) <= rel * len)) {
            print_error("com[%d] %.17g, want %.17g\n", k, got->com[k], want->com[k]);
            _fail(file, line);
        }
    mat_diff_at((const double(*)[3])got->inertia, (const double(*)[3])want->inertia,
                rel * mat_max_abs((const double(*)[3])want->inertia), file, line);
}
#define assert_props_close(got, want, rel, len) props_close_at(got, want, rel, len, __FILE__, __LINE__)

/* ---- a growable polygon mesh that merges exact-equal vertices, as the IR pass does ---- */

typedef struct tmesh {
    double (*v)[3];
    size_t nv, capv;
    uint32_t *corners;
    size_t nc, capc;
    uint32_t *first, *count;
    size_t np, capf, capn;
    uint32_t *slot; /* vertex index + 1, 0 = empty */
    size_t nslot;
} tmesh;

static void *grow(void *p, size_t *cap, size_t need, size_t size) {
    if (need <= *cap) return p;
    size_t n = *cap ? *cap : 64;
    while (n < need)
        n *= 2;
    void *q = realloc(p, n * size);
    assert_non_null(q);
    *cap = n;
    return q;
}

static uint64_t bits_hash(const double p[3]) {
    uint64_t h = 0x12345;
    for (int k = 0; k < 3; k++) {
        double x = p[k] + 0.0; /* -0 and +0 are equal coordinates */
        uint64_t b;
        memcpy(&b, &x, sizeof b);
        h = (h ^ b) * 0x100000001b3u;
        h ^= h >> 29;
    }
    return h;
}

static uint32_t tmesh_vertex(tmesh *m, const double p[3]) {
    if (m->nv * 2 >= m->nslot) { /* rehash */
        size_t ns = m->nslot ? m->nslot * 2 : 1024;
        free(m->slot);
        m->slot = calloc(ns, sizeof *m->slot);
        assert_non_null(m->slot);
        m->nslot = ns;
        for (size_t i = 0; i < m->nv; i++) {
            size_t h = (size_t)bits_hash(m->v[i]) & (ns - 1);
            while (m->slot[h])
                h = (h + 1) & (ns - 1);
            m->slot[h] = (uint32_t)i + 1;
        }
    }
    size_t h = (size_t)bits_hash(p) & (m->nslot - 1);
    while (m->slot[h]) {
        const double *q = m->v[m->slot[h] - 1];
        if (q[0] == p[0] && q[1] == p[1] && q[2] == p[2]) return m->slot[h] - 1;
        h = (h + 1) & (m->nslot - 1);
    }
    m->v = grow(m->v, &m->capv, m->nv + 1, sizeof *m->v);
    memcpy(m->v[m->nv], p, sizeof m->v[0]);
    m->slot[h] = (uint32_t)m->nv + 1;
    return (uint32_t)m->nv++;
}

static void tmesh_poly(tmesh *m, const uint32_t *idx, uint32_t n) {
    m->corners = grow(m->corners, &m->capc, m->nc + n, sizeof *m->corners);
    m->first = grow(m->first, &m->capf, m->np + 1, sizeof *m->first);
    m->count = grow(m->count, &m->capn, m->np + 1, sizeof *m->count);
    m->first[m->np] = (uint32_t)m->nc;
    m->count[m->np++] = n;
    memcpy(m->corners + m->nc, idx, n * sizeof *idx);
    m->nc += n;
}

static bool collect(void *user, const double (*c)[3], uint32_t n) {
    tmesh *m = user;
    uint32_t idx[1024];
    uint32_t *ip = n <= 1024 ? idx : malloc(n * sizeof *ip);
    assert_non_null(ip);
    for (uint32_t i = 0; i < n; i++)
        ip[i] = tmesh_vertex(m, c[i]);
    tmesh_poly(m, ip, n);
    if (ip != idx) free(ip);
    return true;
}

static void tmesh_free(tmesh *m) {
    free(m->v);
    free(m->corners);
    free(m->first);
    free(m->count);
    free(m->slot);
    memset(m, 0, sizeof *m);
}

static mp_mesh tmesh_view(const tmesh *m) {
    mp_mesh v = {(const double(*)[3])m->v, m->nv, m->corners, m->first, m->count, m->np, 0};
    return v;
}

static mp_solid analyse(const tmesh *m) {
    mp_mesh v = tmesh_view(m);
    mp_solid s;
    assert_true(mp_analyse(&v, &s));
    return s;
}

/* The box [lo, hi] as 8 vertices (the unit cube's CUBE_V, 1 meaning hi) and 6 outward quads:
 * bottom (-z), top, front (-y), back, left (-x), right. */
static const double CUBE_V[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                    {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
static const uint32_t CUBE_F[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                      {3, 7, 6, 2}, {0, 4, 7, 3}, {1, 2, 6, 5}};

static void box_mesh(tmesh *m, const double lo[3], const double hi[3]) {
    uint32_t at[8];
    for (int i = 0; i < 8; i++) {
        double p[3];
        for (int k = 0; k < 3; k++)
            p[k] = CUBE_V[i][k] != 0 ? hi[k] : lo[k];
        at[i] = tmesh_vertex(m, p);
    }
    for (int f = 0; f < 6; f++) {
        uint32_t q[4];
        for (int j = 0; j < 4; j++)
            q[j] = at[CUBE_F[f][j]];
        tmesh_poly(m, q, 4);
    }
}

/* ---- allocators ---- */

/* Refuses the allocation numbered `at` (from 0) and every later one, counting from now;
 * the others come from cmocka's checked allocator. */
static void arm_failure(long at) {
    tu_oom_begin(true);
    tu_oom_refuse_from((unsigned long)at + 1);
}

/* ---- solids from meshes ---- */

static void test_unit_cube(void **state) {
    (void)state;
    tmesh m = {0};
    box_mesh(&m, (double[3]){-0.5, -0.5, -0.5}, (double[3]){0.5, 0.5, 0.5});
    mp_solid s = analyse(&m);
    assert_int_equal(s.closure, MP_CLOSED);
    assert_close(s.volume, 1, 1e-15);
    assert_close(s.area, 6, 1e-14);
    assert_close(s.solid.mass, 1, 1e-15);
    for (int k = 0; k < 3; k++)
        assert_close(s.solid.com[k], 0, 1e-15);
    const double want[3][3] = {{1.0 / 6, 0, 0}, {0, 1.0 / 6, 0}, {0, 0, 1.0 / 6}};
    assert_mat_close(s.solid.inertia, want, 1e-15);
    tmesh_free(&m);
}

static void test_off_origin_box(void **state) {
    (void)state;
    tmesh m = {0};
    box_mesh(&m, (double[3]){4, -8.5, 9}, (double[3]){6, -5.5, 13}); /* 2 x 3 x 4 at (5, -7, 11) */
    mp_solid s = analyse(&m);
    assert_int_equal(s.closure, MP_CLOSED);
    assert_close(s.volume, 24, 24e-15);
    assert_close(s.solid.com[0], 5, 1e-14);
    assert_close(s.solid.com[1], -7, 1e-14);
    assert_close(s.solid.com[2], 11, 1e-14);
    /* m (b^2 + c^2) / 12 and so on: 24 (9 + 16) / 12, 24 (4 + 16) / 12, 24 (4 + 9) / 12. */
    const double want[3][3] = {{50, 0, 0}, {0, 40, 0}, {0, 0, 26}};
    assert_mat_close(s.solid.inertia, want, 1e-13);
    assert_close(s.area, 2 * (6 + 8 + 12), 1e-13);
    tmesh_free(&m);
}

/* Far from the origin the integrals must not lose digits: the same box, and a rotated one with
 * products of inertia, 10 km out on every axis. */
static void test_far_box(void **state) {
    (void)state;
    tmesh near = {0}, far = {0};
    box_mesh(&near, (double[3]){4, -8.5, 9}, (double[3]){6, -5.5, 13});
    box_mesh(&far, (double[3]){1e4 + 4, -1e4 - 8.5, 1e4 + 9}, (double[3]){1e4 + 6, -1e4 - 5.5, 1e4 + 13});
    mp_solid a = analyse(&near), b = analyse(&far);
    assert_rel(b.volume, a.volume, 1e-9);
    assert_mat_close(b.solid.inertia, a.solid.inertia, 1e-9 * 50);
    assert_close(b.solid.com[0], 1e4 + 5, 1e-9);
    assert_close(b.solid.com[1], -1e4 - 7, 1e-9);
    assert_close(b.solid.com[2], 1e4 + 11, 1e-9);
    tmesh_free(&near);
    tmesh_free(&far);

    /* Rotated: the mesh against the analytic box. */
    const double size[3] = {2, 3, 4}, rpy[3] = {0.3, -1.1, 0.7};
    const double centre[3] = {1e4 + 5, -1e4 - 7, 1e4 + 11};
    tmesh r = {0};
    assert_true(mp_tessellate_box(size, centre, rpy, 6, collect, &r));
    mp_solid s = analyse(&r);
    mp_props want;
    mp_box(size, centre, rpy, &want);
    assert_true(fabs(want.inertia[0][2]) > 1); /* the rotation really mixes the axes */
    assert_int_equal(s.closure, MP_CLOSED);
    assert_props_close(&s.solid, &want, 1e-9, 1);
    tmesh_free(&r);
}

/* Tonon (2004), "Explicit exact formulas for the 3-D tetrahedron inertia tensor in terms of
 * its vertex coordinates": the moments a, b, c and products a', b', c' from the coordinates
 * relative to the centroid. */
static void tonon(const double v[4][3], double vol, double out[3][3]) {
    double r[4][3];
    for (int i = 0; i < 4; i++)
        for (int k = 0; k < 3; k++)
            r[i][k] = v[i][k] - (v[0][k] + v[1][k] + v[2][k] + v[3][k]) / 4;
    double J = 6 * vol;
    double sq[3] = {0, 0, 0}, pr[3] = {0, 0, 0}; /* pr: yz, xz, xy */
    for (int k = 0; k < 3; k++)
        for (int i = 0; i < 4; i++)
            for (int j = i; j < 4; j++)
                sq[k] += r[i][k] * r[j][k];
    static const int P[3][2] = {{1, 2}, {0, 2}, {0, 1}};
    for (int q = 0; q < 3; q++)
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++)
                pr[q] += (i == j ? 2 : 1) * r[i][P[q][0]] * r[j][P[q][1]];
    double a = J * (sq[1] + sq[2]) / 60, b = J * (sq[0] + sq[2]) / 60, c = J * (sq[0] + sq[1]) / 60;
    double ap = J * pr[0] / 120, bp = J * pr[1] / 120, cp = J * pr[2] / 120;
    const double t[3][3] = {{a, -cp, -bp}, {-cp, b, -ap}, {-bp, -ap, c}};
    memcpy(out, t, sizeof t);
}

static void test_tetrahedron(void **state) {
    (void)state;
    /* Tonon's own example. */
    const double v[4][3] = {{8.33220, -11.86875, 0.93355},
                            {0.75523, 5.00000, 16.37072},
                            {52.61236, 5.00000, -5.38580},
                            {2.00000, 5.00000, 3.00000}};
    double e1[3], e2[3], e3[3];
    for (int k = 0; k < 3; k++) {
        e1[k] = v[1][k] - v[0][k];
        e2[k] = v[2][k] - v[0][k];
        e3[k] = v[3][k] - v[0][k];
    }
    double det = e1[0] * (e2[1] * e3[2] - e2[2] * e3[1]) - e1[1] * (e2[0] * e3[2] - e2[2] * e3[0]) +
                 e1[2] * (e2[0] * e3[1] - e2[1] * e3[0]);
    /* Faces wound so that the volume comes out positive whatever det's sign. */
    uint32_t f[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    if (det < 0)
        for (int i = 0; i < 4; i++) {
            uint32_t t = f[i][1];
            f[i][1] = f[i][2];
            f[i][2] = t;
        }
    tmesh m = {0};
    for (int i = 0; i < 4; i++)
        tmesh_vertex(&m, v[i]);
    for (int i = 0; i < 4; i++)
        tmesh_poly(&m, f[i], 3);
    mp_solid s = analyse(&m);
    assert_int_equal(s.closure, MP_CLOSED);
    double vol = fabs(det) / 6;
    assert_rel(s.volume, vol, 1e-13);
    assert_rel(s.volume, 1873.23, 1e-5); /* Tonon's published volume */
    for (int k = 0; k < 3; k++)
        assert_close(s.solid.com[k], (v[0][k] + v[1][k] + v[2][k] + v[3][k]) / 4, 1e-12);
    double want[3][3];
    tonon(v, vol, want);
    assert_mat_close(s.solid.inertia, want, 1e-12 * mat_max_abs((const double(*)[3])want));
    /* And the values Tonon printed (a b c, a' b' c'), to 1e-7: he computed from coordinates
     * with more digits than the five he printed, which moves the results by ~2e-8. */
    assert_rel(s.solid.inertia[0][0], 43520.33257, 1e-7);
    assert_rel(s.solid.inertia[1][1], 194711.28938, 1e-7);
    assert_rel(s.solid.inertia[2][2], 191168.76173, 1e-7);
    assert_rel(-s.solid.inertia[1][2], 4417.66150, 1e-7);
    assert_rel(-s.solid.inertia[0][2], -46343.16662, 1e-7);
    assert_rel(-s.solid.inertia[0][1], 11996.20119, 1e-7);
    tmesh_free(&m);
}

/* A non-convex L prism: the union of [0,2]x[0,1]x[0,1] and [0,1]x[1,2]x[0,1] as eight faces.
 * The top face is fanned from (2,0), so one of its fan triangles folds back outside the L. */
static void test_l_shape(void **state) {
    (void)state;
    static const double L[6][2] = {{2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}, {0, 0}}; /* counter-clockwise */
    tmesh m = {0};
    for (int z = 0; z < 2; z++)
        for (int i = 0; i < 6; i++)
            tmesh_vertex(&m, (double[3]){L[i][0], L[i][1], z});
    uint32_t top[6], bottom[6];
    for (uint32_t i = 0; i < 6; i++) {
        top[i] = 6 + i;
        bottom[i] = 5 - i;
    }
    tmesh_poly(&m, bottom, 6);
    tmesh_poly(&m, top, 6);
    for (uint32_t i = 0; i < 6; i++) {
        uint32_t j = (i + 1) % 6, q[4] = {i, j, 6 + j, 6 + i};
        tmesh_poly(&m, q, 4);
    }
    mp_solid s = analyse(&m);
    assert_int_equal(m.np, 8);
    assert_int_equal(s.closure, MP_CLOSED);

    mp_props parts[2], want;
    mp_box((double[3]){2, 1, 1}, (double[3]){1, 0.5, 0.5}, (double[3]){0, 0, 0}, &parts[0]);
    mp_box((double[3]){1, 1, 1}, (double[3]){0.5, 1.5, 0.5}, (double[3]){0, 0, 0}, &parts[1]);
    mp_combine(parts, 2, &want);
    assert_close(s.volume, 3, 1e-14);
    assert_props_close(&s.solid, &want, 1e-14, 1);
    assert_true(fabs(want.inertia[0][1]) > 0.1); /* the L has a product of inertia */
    /* 2 L faces of area 3 and a perimeter of 8 at height 1: the fold-back must not count. */
    assert_close(s.area, 14, 1e-13);
    tmesh_free(&m);
}

static void test_inward(void **state) {
    (void)state;
    tmesh m = {0};
    box_mesh(&m, (double[3]){1, 2, 3}, (double[3]){2, 4, 6});
    for (size_t f = 0; f < m.np; f++) { /* reverse every face */
        uint32_t *c = m.corners + m.first[f];
        uint32_t t = c[1];
        c[1] = c[3];
        c[3] = t;
    }
    mp_solid s = analyse(&m);
    assert_int_equal(s.closure, MP_CLOSED);
    assert_close(s.volume, -6, 1e-13);
    mp_props p = s.solid, want;
    assert_close(p.mass, -6, 1e-13);
    mp_scale(&p, -1);
    mp_box((double[3]){1, 2, 3}, (double[3]){1.5, 3, 4.5}, (double[3]){0, 0, 0}, &want);
    assert_props_close(&p, &want, 1e-13, 1);
    tmesh_free(&m);
}

/* ---- closure ---- */

static tmesh unit_cube(void) {
    tmesh m = {0};
    box_mesh(&m, (double[3]){0, 0, 0}, (double[3]){1, 1, 1});
    return m;
}

static void reverse_poly(tmesh *m, size_t f) {
    uint32_t *c = m->corners + m->first[f], n = m->count[f];
    for (uint32_t i = 0; i < n / 2; i++) {
        uint32_t t = c[i];
        c[i] = c[n - 1 - i];
        c[n - 1 - i] = t;
    }
}

static void remove_poly(tmesh *m, size_t f) {
    memmove(m->first + f, m->first + f + 1, (m->np - f - 1) * sizeof *m->first);
    memmove(m->count + f, m->count + f + 1, (m->np - f - 1) * sizeof *m->count);
    m->np--;
}

static void assert_bad(const mp_solid *s, mp_closure kind, uint32_t a, uint32_t b, size_t poly) {
    assert_int_equal(s->closure, kind);
    assert_int_equal(s->bad_edge[0], a);
    assert_int_equal(s->bad_edge[1], b);
    assert_int_equal(s->bad_poly, poly);
    assert_true(s->volume == 0 && s->solid.mass == 0);
}

static void test_flipped_face(void **state) {
    (void)state;
    tmesh m = unit_cube();
    reverse_poly(&m, 0); /* bottom becomes 1 2 3 0 */
    mp_solid s = analyse(&m);
    assert_bad(&s, MP_INCONSISTENT, 1, 2, 0);
    tmesh_free(&m);

    /* Flip the last face (right: 1 2 6 5): the first bad edge met is the bottom's 2 -> 1. */
    m = unit_cube();
    reverse_poly(&m, 5);
    s = analyse(&m);
    assert_bad(&s, MP_INCONSISTENT, 2, 1, 0);
    tmesh_free(&m);
}

static void test_missing_face(void **state) {
    (void)state;
    tmesh m = unit_cube();
    remove_poly(&m, 1); /* the top: the front face 0 1 5 4 is now polygon 1, its edge 5 -> 4 open */
    mp_solid s = analyse(&m);
    assert_bad(&s, MP_OPEN, 5, 4, 1);
    /* The open box still has a shell: five unit faces, centre pulled down from the open top. */
    assert_close(s.area, 5, 1e-14);
    assert_close(s.shell.mass, 5, 1e-14);
    assert_close(s.shell.com[0], 0.5, 1e-15);
    assert_close(s.shell.com[1], 0.5, 1e-15);
    assert_close(s.shell.com[2], 0.4, 1e-15);
    tmesh_free(&m);
}

static void test_non_manifold(void **state) {
    (void)state;
    tmesh m = unit_cube();
    uint32_t fin[3] = {0, 1, tmesh_vertex(&m, (double[3]){0.5, -1, 0})}; /* a fin on edge 0-1 */
    tmesh_poly(&m, fin, 3);
    mp_solid s = analyse(&m);
    assert_bad(&s, MP_NON_MANIFOLD, 1, 0, 0); /* the bottom walks it 1 -> 0 at its last corner */
    tmesh_free(&m);

    /* The front face listed four times: four walks 0 -> 1 against the bottom's one 1 -> 0.  A
     * count that wrapped would read two walks back and none forward, a mere flipped face. */
    m = unit_cube();
    for (int i = 0; i < 3; i++)
        tmesh_poly(&m, m.corners + m.first[2], 4);
    s = analyse(&m);
    assert_bad(&s, MP_NON_MANIFOLD, 1, 0, 0); /* the bottom's 1 -> 0 is the front's 0 -> 1 */
    tmesh_free(&m);

    /* Two cubes sharing only an edge: four uses, two each way. */
    m = unit_cube();
    box_mesh(&m, (double[3]){1, 1, 0}, (double[3]){2, 2, 1});
    s = analyse(&m);
    assert_int_equal(s.closure, MP_NON_MANIFOLD);
    tmesh_free(&m);
}

/* The rules spelled out by brute force: each edge counted over every polygon. */
static mp_closure oracle(const tmesh *m, uint32_t edge[2], size_t *poly) {
    for (size_t i = 0; i < m->np; i++)
        for (uint32_t j = 0; j < m->count[i]; j++) {
            const uint32_t *c = m->corners + m->first[i];
            uint32_t a = c[j], b = c[(j + 1) % m->count[i]];
            if (a == b) continue;
            int same = 0, opposite = 0;
            for (size_t p = 0; p < m->np; p++)
                for (uint32_t q = 0; q < m->count[p]; q++) {
                    const uint32_t *d = m->corners + m->first[p];
                    uint32_t x = d[q], y = d[(q + 1) % m->count[p]];
                    same += x == a && y == b;
                    opposite += x == b && y == a;
                }
            if (same == 1 && opposite == 1) continue;
            edge[0] = a;
            edge[1] = b;
            *poly = i;
            return same + opposite == 1 ? MP_OPEN : same + opposite > 2 ? MP_NON_MANIFOLD : MP_INCONSISTENT;
        }
    return MP_CLOSED;
}

static uint64_t rng = 88172645463325252u;
static uint64_t rnd(void) {
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return rng;
}
static double urand(void) { return (double)(rnd() >> 11) / 9007199254740992.0; }

static void test_closure_oracle(void **state) {
    (void)state;
    int kinds[4] = {0, 0, 0, 0};
    for (int trial = 0; trial < 200; trial++) {
        tmesh m = {0};
        assert_true(mp_tessellate_sphere(1, (double[3]){0, 0, 0}, 40, collect, &m));
        int edits = (int)(rnd() % 3);
        for (int e = 0; e < edits; e++) {
            size_t f = (size_t)(rnd() % m.np);
            switch (rnd() % 3) {
            case 0: reverse_poly(&m, f); break;
            case 1: remove_poly(&m, f); break;
            default: tmesh_poly(&m, m.corners + m.first[f], m.count[f]); break; /* a duplicate face */
            }
        }
        uint32_t edge[2] = {0, 0};
        size_t poly = 0;
        mp_closure want = oracle(&m, edge, &poly);
        mp_solid s = analyse(&m);
        assert_int_equal(s.closure, want);
        kinds[want]++;
        if (want != MP_CLOSED) {
            assert_int_equal(s.bad_edge[0], edge[0]);
            assert_int_equal(s.bad_edge[1], edge[1]);
            assert_int_equal(s.bad_poly, poly);
        } else {
            assert_true(s.volume > 0);
        }
        tmesh_free(&m);
    }
    for (int k = 0; k < 4; k++)
        assert_true(kinds[k] > 0); /* every outcome was exercised */
}

static void test_degenerate_meshes(void **state) {
    (void)state;
    /* No polygons: nothing is open, nothing has mass. */
    mp_mesh empty = {NULL, 0, NULL, NULL, NULL, 0, 0};
    mp_solid s;
    assert_true(mp_analyse(&empty, &s));
    assert_int_equal(s.closure, MP_CLOSED);
    assert_true(s.volume == 0 && s.area == 0 && s.solid.mass == 0 && s.shell.mass == 0);

    /* A tilted parallelogram and its reverse, fanned from another corner: closed, but it
     * encloses nothing, whatever rounding leaves of the volume. */
    tmesh m = {0};
    const double v[4][3] = {{7.1, 0.7, 0.3},
                            {8.3, 0.2, 0.9},
                            {8.7, 1.1, 1.6},
                            {7.1 + 8.7 - 8.3, 0.7 + 1.1 - 0.2, 0.3 + 1.6 - 0.9}};
    uint32_t q[4] = {0, 1, 2, 3}, r[4] = {1, 0, 3, 2};
    for (int i = 0; i < 4; i++)
        tmesh_vertex(&m, v[i]);
    tmesh_poly(&m, q, 4);
    tmesh_poly(&m, r, 4);
    s = analyse(&m);
    assert_int_equal(s.closure, MP_CLOSED);
    assert_true(s.volume == 0 && s.solid.mass == 0 && s.solid.inertia[0][0] == 0);
    assert_close(s.solid.com[0], (v[0][0] + v[1][0] + v[2][0] + v[3][0]) / 4, 1e-15);
    tmesh_free(&m);

    /* A repeated corner next to itself adds a zero-length edge, which closes nothing and
     * opens nothing. */
    m = unit_cube();
    uint32_t five[5] = {4, 5, 5, 6, 7};
    m.corners = grow(m.corners, &m.capc, m.nc + 5, sizeof *m.corners);
    m.first[1] = (uint32_t)m.nc;
    m.count[1] = 5;
    memcpy(m.corners + m.nc, five, sizeof five);
    m.nc += 5;
    s = analyse(&m);
    assert_int_equal(s.closure, MP_CLOSED);
    assert_close(s.volume, 1, 1e-15);
    tmesh_free(&m);

    /* A corner index past the pool: that polygon is left out, so the cube reads as open. */
    m = unit_cube();
    m.corners[m.first[1] + 2] = 99;
    s = analyse(&m);
    assert_int_equal(s.closure, MP_OPEN);
    assert_int_equal(s.bad_poly, 2);
    assert_close(s.area, 5, 1e-14);
    tmesh_free(&m);
}

/* Many separate triangles: every edge distinct (every group holds edges walked once), and the
 * first edge of the first triangle is the one reported. */
static tmesh loose_triangles(int n) {
    tmesh m = {0};
    for (int i = 0; i < n; i++) {
        uint32_t t[3];
        for (int j = 0; j < 3; j++)
            t[j] = tmesh_vertex(&m, (double[3]){i + (j == 1), j == 2, i});
        tmesh_poly(&m, t, 3);
    }
    return m;
}

static void test_edge_map_growth(void **state) {
    (void)state;
    tmesh m = loose_triangles(5000);
    mp_solid s = analyse(&m);
    assert_bad(&s, MP_OPEN, 0, 1, 0);
    assert_close(s.area, 2500, 1e-9); /* right triangles with unit legs */
    tmesh_free(&m);
}

static void test_analyse_out_of_memory(void **state) {
    tmesh m = unit_cube();
    mp_mesh v = tmesh_view(&m);
    mp_solid s;
    for (long at = 0; at < 2; at++) { /* the polygon flags, the edge groups (walks and offsets) */
        arm_failure(at);
        assert_false(mp_analyse(&v, &s));
    }
    arm_failure(2);
    assert_true(mp_analyse(&v, &s));
    testutil_cmocka_alloc(state);
    tmesh_free(&m);

    /* An open surface needs nothing more: the groups are sized by the walks counted. */
    m = loose_triangles(100);
    v = tmesh_view(&m);
    for (long at = 0; at < 2; at++) {
        arm_failure(at);
        assert_false(mp_analyse(&v, &s));
    }
    arm_failure(2);
    assert_true(mp_analyse(&v, &s));
    assert_int_equal(s.closure, MP_OPEN);
    testutil_cmocka_alloc(state);
    tmesh_free(&m);
}

/* ---- on several threads ---- */

/* A closed torus of n x n quads, each split in two triangles: 2 n^2 polygons, n^2 vertices,
 * far from the origin so the reference point matters. */
static tmesh torus(int n) {
    tmesh m = {0};
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            uint32_t q[4];
            for (int c = 0; c < 4; c++) {
                int ii = (i + (c == 1 || c == 2)) % n, jj = (j + (c >= 2)) % n;
                double u = 2 * PI * ii / n, v = 2 * PI * jj / n;
                double p[3] = {1000 + (3 + cos(v)) * cos(u), 20 + (3 + cos(v)) * sin(u), -7 + sin(v)};
                q[c] = tmesh_vertex(&m, p);
            }
            uint32_t t0[3] = {q[0], q[1], q[2]}, t1[3] = {q[0], q[2], q[3]};
            tmesh_poly(&m, t0, 3);
            tmesh_poly(&m, t1, 3);
        }
    return m;
}

static mp_solid analyse_on(const tmesh *m, unsigned threads, mp_scratch *scratch) {
    mp_mesh v = tmesh_view(m);
    mp_solid s;
    assert_true(mp_analyse_threads(&v, threads, scratch, &s));
    return s;
}

/* Bit for bit the same on 1, 2, 3 and 8 threads, with or without a scratch, on a mesh of several
 * chunks of polygons and ranges of vertices: closed, then open (a triangle left out), then
 * inconsistent (a triangle flipped): the bad edge is the first in polygon order each time. */
static void test_analyse_threads(void **state) {
    (void)state;
    tmesh m = torus(300); /* 180,000 triangles (three chunks), 90,000 vertices */
    assert_true(m.np > 2 * 65536 && m.nv > 65536);
    mp_solid one = analyse_on(&m, 1, NULL);
    assert_int_equal(one.closure, MP_CLOSED);
    /* The torus of radii 3 and 1 holds 2 pi^2 R r^2 = 59.2; the triangles hold a little less. */
    assert_close(one.volume, 2 * PI * PI * 3, 0.01);
    assert_close(one.solid.com[0], 1000, 1e-9);
    mp_scratch scratch = {NULL, 0};
    static const unsigned threads[] = {2, 3, 8};
    for (size_t t = 0; t < sizeof threads / sizeof threads[0]; t++) {
        mp_solid got = analyse_on(&m, threads[t], t == 1 ? &scratch : NULL);
        assert_memory_equal(&got, &one, sizeof one);
    }
    /* A mesh of one chunk sums as one loop: the same bits as its analysis before chunks, which
     * the other tests pin. */
    mp_solid again = analyse_on(&m, 1, &scratch);
    assert_memory_equal(&again, &one, sizeof one);

    /* Open: the triangle 100,000 is left out (no corners: it walks no edge). */
    uint32_t gone = 100000;
    m.count[gone] = 0;
    mp_solid open1 = analyse_on(&m, 1, NULL);
    assert_int_equal(open1.closure, MP_OPEN);
    assert_true(open1.bad_poly < gone); /* a neighbour before it, walked in order */
    for (size_t t = 0; t < sizeof threads / sizeof threads[0]; t++) {
        mp_solid got = analyse_on(&m, threads[t], &scratch);
        assert_memory_equal(&got, &open1, sizeof open1);
    }
    m.count[gone] = 3;

    /* Inconsistent: triangle 150,000 flipped. */
    uint32_t *c = m.corners + m.first[150000], tmp = c[1];
    c[1] = c[2];
    c[2] = tmp;
    mp_solid flip1 = analyse_on(&m, 1, NULL);
    assert_int_equal(flip1.closure, MP_INCONSISTENT);
    for (size_t t = 0; t < sizeof threads / sizeof threads[0]; t++) {
        mp_solid got = analyse_on(&m, threads[t], NULL);
        assert_memory_equal(&got, &flip1, sizeof flip1);
    }
    mp_scratch_release(&scratch);

    /* The bounding sphere with a scratch is the one without. */
    double c0[3], c1[3], r0, r1;
    mp_bounding_sphere((const double(*)[3])m.v, m.nv, c0, &r0);
    mp_bounding_sphere_scratch((const double(*)[3])m.v, m.nv, &scratch, c1, &r1);
    assert_memory_equal(c0, c1, sizeof c0);
    assert_memory_equal(&r0, &r1, sizeof r0);
    assert_close(r0, 4, 1e-9);
    mp_scratch_release(&scratch);
    tmesh_free(&m);
}

/* ---- the shell model ---- */

static void test_shell_cube(void **state) {
    (void)state;
    tmesh m = {0};
    box_mesh(&m, (double[3]){-0.5, -0.5, -0.5}, (double[3]){0.5, 0.5, 0.5});
    mp_solid s = analyse(&m);
    assert_close(s.shell.mass, 6, 1e-14);
    for (int k = 0; k < 3; k++)
        assert_close(s.shell.com[k], 0, 1e-15);
    /* A hollow cube of side a and mass m: I = 5/18 m a^2 (two faces contribute m a^2 / 18 about
     * their normal, four m a^2 / 9 edge-on); here m = 6, a = 1. */
    const double i = 5.0 / 18 * 6, want[3][3] = {{i, 0, 0}, {0, i, 0}, {0, 0, i}};
    assert_mat_close(s.shell.inertia, want, 1e-14);
    tmesh_free(&m);
}

/* One triangle is exactly a lamina, not three point masses: (0,0,0) (1,0,0) (0,1,0) has area
 * 1/2, centre (1/3, 1/3, 0), and second moments 1/36 1/36 -1/72 about it. */
static void test_shell_triangle(void **state) {
    (void)state;
    tmesh m = {0};
    uint32_t t[3] = {0, 1, 2};
    for (int i = 0; i < 3; i++)
        tmesh_vertex(&m, CUBE_V[i == 2 ? 3 : i]);
    tmesh_poly(&m, t, 3);
    mp_solid s = analyse(&m);
    assert_int_equal(s.closure, MP_OPEN);
    assert_close(s.shell.mass, 0.5, 1e-16);
    assert_close(s.shell.com[0], 1.0 / 3, 1e-16);
    assert_close(s.shell.com[1], 1.0 / 3, 1e-16);
    assert_close(s.shell.com[2], 0, 1e-16);
    const double want[3][3] = {{1.0 / 36, 1.0 / 72, 0}, {1.0 / 72, 1.0 / 36, 0}, {0, 0, 1.0 / 18}};
    assert_mat_close(s.shell.inertia, want, 1e-16);
    tmesh_free(&m);
}

/* ---- analytic primitives ---- */

/* The inertia of a solid of revolution about unit axis a: It (1 - a a^T) + Ia a a^T. */
static void revolution(const double a[3], double it, double ia, double out[3][3]) {
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            out[i][j] = it * ((i == j) - a[i] * a[j]) + ia * a[i] * a[j];
}

static void test_cylinder_analytic(void **state) {
    (void)state;
    mp_props p;
    mp_cylinder(2, 5, (double[3]){1, 2, 3}, (double[3]){0, 0, 1}, &p);
    double m = PI * 4 * 5;
    assert_rel(p.mass, m, 1e-15);
    assert_close(p.com[2], 5.5, 1e-15);
    const double want[3][3] = {{m * (12 + 25) / 12, 0, 0}, {0, m * (12 + 25) / 12, 0}, {0, 0, m * 4 / 2}};
    assert_mat_close(p.inertia, want, 1e-13);

    const double a[3] = {1.0 / 3, 2.0 / 3, -2.0 / 3};
    mp_cylinder(2, 5, (double[3]){1, 2, 3}, a, &p);
    double tilted[3][3];
    revolution(a, m * 37 / 12, 2 * m, tilted);
    assert_mat_close(p.inertia, tilted, 1e-13);
    const double base[3] = {1, 2, 3};
    for (int k = 0; k < 3; k++)
        assert_close(p.com[k], base[k] + 2.5 * a[k], 1e-15);
}

static void test_cone_analytic(void **state) {
    (void)state;
    const double r = 1.2, h = 3, a[3] = {0.6, 0, 0.8}, base[3] = {-1, 4, 2};
    mp_props p;
    mp_cone(r, h, base, a, &p);
    double m = PI * r * r * h / 3;
    assert_rel(p.mass, m, 1e-15);
    for (int k = 0; k < 3; k++)
        assert_close(p.com[k], base[k] + h / 4 * a[k], 1e-15);
    /* About the axis 3/10 m r^2; about a transverse line through the apex 3/5 m (r^2/4 + h^2),
     * which is 3h/4 from the centre of mass. */
    double ia = 0.3 * m * r * r, it_apex = 0.6 * m * (r * r / 4 + h * h);
    double axial = 0, apex[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            axial += a[i] * p.inertia[i][j] * a[j];
    assert_rel(axial, ia, 1e-14);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            apex[i][j] = p.inertia[i][j] + m * (0.75 * h) * (0.75 * h) * ((i == j) - a[i] * a[j]);
    double want[3][3];
    revolution(a, it_apex, ia, want);
    assert_mat_close(apex, want, 1e-13);
}

static void test_sphere_box_analytic(void **state) {
    (void)state;
    mp_props p;
    mp_sphere(2, (double[3]){1, -1, 3}, &p);
    double m = 4 * PI * 8 / 3;
    assert_rel(p.mass, m, 1e-15);
    const double want[3][3] = {{0.4 * m * 4, 0, 0}, {0, 0.4 * m * 4, 0}, {0, 0, 0.4 * m * 4}};
    assert_mat_close(p.inertia, want, 1e-13);
    assert_close(p.com[2], 3, 0);

    /* A box turned 90 degrees of yaw swaps its X and Z extents. */
    mp_box((double[3]){2, 3, 4}, (double[3]){0, 0, 0}, (double[3]){0, PI / 2, 0}, &p);
    mp_props q;
    mp_box((double[3]){4, 3, 2}, (double[3]){0, 0, 0}, (double[3]){0, 0, 0}, &q);
    assert_props_close(&p, &q, 1e-14, 1);
}

/* ---- combining ---- */

static void test_combine(void **state) {
    (void)state;
    /* Two small spheres at (3 +- 1, 4, 5): nearly point masses, by the parallel-axis theorem. */
    const double r = 0.01;
    mp_props parts[2], sum;
    mp_sphere(r, (double[3]){2, 4, 5}, &parts[0]);
    mp_sphere(r, (double[3]){4, 4, 5}, &parts[1]);
    mp_combine(parts, 2, &sum);
    double m = parts[0].mass, own = 0.4 * m * r * r;
    assert_rel(sum.mass, 2 * m, 1e-15);
    assert_close(sum.com[0], 3, 1e-15);
    assert_close(sum.com[1], 4, 1e-15);
    assert_close(sum.com[2], 5, 1e-15);
    const double want[3][3] = {{2 * own, 0, 0}, {0, 2 * (own + m), 0}, {0, 0, 2 * (own + m)}};
    assert_mat_close(sum.inertia, want, 1e-15 * m);

    /* Two halves of a box make the box, also when the output is one of the parts. */
    mp_props whole;
    mp_box((double[3]){1, 2, 3}, (double[3]){10, 1, 1.5}, (double[3]){0, 0, 0}, &parts[0]);
    mp_box((double[3]){1, 2, 3}, (double[3]){10, 1, 4.5}, (double[3]){0, 0, 0}, &parts[1]);
    mp_box((double[3]){1, 2, 6}, (double[3]){10, 1, 3}, (double[3]){0, 0, 0}, &whole);
    mp_combine(parts, 2, &parts[0]);
    assert_props_close(&parts[0], &whole, 1e-14, 1);

    /* Scaling multiplies mass and inertia, and leaves the centre. */
    mp_scale(&whole, 2.5);
    assert_close(whole.mass, 30, 1e-13);
    assert_close(whole.inertia[2][2], 2.5 * 12 * (1 + 4) / 12, 1e-13);
    assert_close(whole.com[0], 10, 0);

    /* Nothing to combine gives nothing. */
    mp_combine(parts, 0, &sum);
    assert_true(sum.mass == 0 && sum.inertia[0][0] == 0);
}

/* ---- rotations ---- */

static void apply(const double r[3][3], const double v[3], double out[3]) {
    for (int i = 0; i < 3; i++)
        out[i] = r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2];
}

static void assert_maps(const double rpy[3], int from, const double to[3]) {
    double r[3][3], e[3] = {0, 0, 0}, got[3];
    e[from] = 1;
    mp_rotation(rpy, r);
    apply((const double(*)[3])r, e, got);
    for (int k = 0; k < 3; k++)
        assert_close(got[k], to[k], 1e-15);
}

static void test_rotation(void **state) {
    (void)state;
    const double q = PI / 2;
    /* Roll 90 about X: Y -> Z, Z -> -Y. */
    assert_maps((double[3]){q, 0, 0}, 0, (double[3]){1, 0, 0});
    assert_maps((double[3]){q, 0, 0}, 1, (double[3]){0, 0, 1});
    assert_maps((double[3]){q, 0, 0}, 2, (double[3]){0, -1, 0});
    /* Yaw 90 about Y: Z -> X, X -> -Z. */
    assert_maps((double[3]){0, q, 0}, 2, (double[3]){1, 0, 0});
    assert_maps((double[3]){0, q, 0}, 0, (double[3]){0, 0, -1});
    assert_maps((double[3]){0, q, 0}, 1, (double[3]){0, 1, 0});
    /* Pitch 90 about Z: X -> Y, Y -> -X. */
    assert_maps((double[3]){0, 0, q}, 0, (double[3]){0, 1, 0});
    assert_maps((double[3]){0, 0, q}, 1, (double[3]){-1, 0, 0});
    /* The order: roll is applied first, yaw last.  Ry Rx takes Y to Z and then to X; the
     * other order would leave it at Z. */
    assert_maps((double[3]){q, q, 0}, 1, (double[3]){1, 0, 0});
    /* Ry(yaw) Rz(pitch) Rx(roll) with all three: X -> Rz X = Y -> Ry Y = Y. */
    assert_maps((double[3]){q, q, q}, 0, (double[3]){0, 1, 0});
    /* Z -> Rx Z = -Y -> Rz (-Y) = X -> Ry X = -Z. */
    assert_maps((double[3]){q, q, q}, 2, (double[3]){0, 0, -1});

    /* Any rotation is orthonormal with determinant 1. */
    double r[3][3];
    mp_rotation((double[3]){0.4, -2.1, 1.3}, r);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            assert_close(r[0][i] * r[0][j] + r[1][i] * r[1][j] + r[2][i] * r[2][j], i == j, 1e-15);
    double det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1]) -
                 r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0]) +
                 r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
    assert_close(det, 1, 1e-15);
}

/* ---- bounding spheres ---- */

static void assert_encloses(const double (*p)[3], size_t n, const double c[3], double r) {
    for (size_t i = 0; i < n; i++) {
        double d = sqrt((p[i][0] - c[0]) * (p[i][0] - c[0]) + (p[i][1] - c[1]) * (p[i][1] - c[1]) +
                        (p[i][2] - c[2]) * (p[i][2] - c[2]));
        /* The library measures its radius, so the margin is only for rounding in this sum. */
        if (!(d <= r * (1 + 1e-15) + 1e-300)) {
            print_error("point %zu at %.17g from the centre, radius %.17g\n", i, d, r);
            fail();
        }
    }
}

static void sphere_of(const double (*p)[3], size_t n, double c[3], double *r) {
    mp_bounding_sphere(p, n, c, r);
    assert_encloses(p, n, c, *r);
}

static void test_sphere_small_cases(void **state) {
    (void)state;
    double c[3], r;
    mp_bounding_sphere(NULL, 0, c, &r);
    assert_true(r == 0 && c[0] == 0 && c[1] == 0 && c[2] == 0);

    const double one[1][3] = {{3, -4, 5}};
    sphere_of(one, 1, c, &r);
    assert_true(r == 0 && c[0] == 3 && c[1] == -4 && c[2] == 5);

    double dup[1000][3];
    for (int i = 0; i < 1000; i++)
        memcpy(dup[i], one[0], sizeof dup[i]);
    sphere_of((const double(*)[3])dup, 1000, c, &r);
    assert_true(r == 0 && c[0] == 3);
    for (int i = 0; i < 1000; i += 3)
        dup[i][0] = 5; /* two distinct points, many times */
    sphere_of((const double(*)[3])dup, 1000, c, &r);
    assert_close(r, 1, 1e-15);
    assert_close(c[0], 4, 1e-15);

    /* Collinear points: the segment's diametral sphere. */
    double line[101][3];
    for (int i = 0; i < 101; i++) /* i * 37 % 101 runs over 0..100 shuffled; |(2, -1, 2)| = 3 */
        for (int k = 0; k < 3; k++)
            line[i][k] = (double[3]){1, 2, 3}[k] + (double[3]){2, -1, 2}[k] * (i * 37 % 101) / 100.0;
    sphere_of((const double(*)[3])line, 101, c, &r);
    assert_close(r, 1.5, 1e-14);
    const double mid[3] = {2, 1.5, 4};
    for (int k = 0; k < 3; k++)
        assert_close(c[k], mid[k], 1e-14);
}

static void test_sphere_known(void **state) {
    (void)state;
    double c[3], r;
    /* A cube's corners and a 3x3x3 grid in it: the circumsphere, radius sqrt(3) for side 2. */
    double cube[35][3];
    int n = 0;
    for (int i = 0; i < 8; i++, n++)
        for (int k = 0; k < 3; k++)
            cube[n][k] = (double[3]){10, 20, 30}[k] + (CUBE_V[i][k] != 0 ? 1 : -1);
    for (int i = 0; i < 27; i++, n++)
        for (int k = 0; k < 3; k++)
            cube[n][k] = (double[3]){10, 20, 30}[k] + (i / (k == 0 ? 1 : k == 1 ? 3 : 9) % 3 - 1);
    sphere_of((const double(*)[3])cube, 35, c, &r);
    assert_close(r, sqrt(3), 1e-14);
    assert_close(c[0], 10, 1e-14);
    assert_close(c[1], 20, 1e-14);
    assert_close(c[2], 30, 1e-14);

    /* A regular tetrahedron: circumradius sqrt(3), centre the origin. */
    const double tet[4][3] = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
    sphere_of(tet, 4, c, &r);
    assert_close(r, sqrt(3), 1e-15);
    for (int k = 0; k < 3; k++)
        assert_close(c[k], 0, 1e-15);

    /* A regular heptagon in a tilted plane: no two points are diametral, so three of its
     * cocircular (and coplanar) points are the support. */
    double hept[7][3];
    const double u[3] = {0.6, 0.8, 0}, v[3] = {0, 0, 1};
    for (int i = 0; i < 7; i++)
        for (int k = 0; k < 3; k++)
            hept[i][k] = 5 + 2 * (cos(2 * PI * i / 7) * u[k] + sin(2 * PI * i / 7) * v[k]);
    sphere_of((const double(*)[3])hept, 7, c, &r);
    assert_close(r, 2, 1e-14);
    for (int k = 0; k < 3; k++)
        assert_close(c[k], 5, 1e-14);

    /* Points on a sphere, the six poles among them: that sphere. */
    enum { NS = 20000 };
    double(*s)[3] = malloc(NS * sizeof *s);
    assert_non_null(s);
    const double sc[3] = {1, -2, 3};
    for (int i = 0; i < NS; i++) {
        double d[3], l;
        if (i < 6) {
            memset(d, 0, sizeof d);
            d[i / 2] = i % 2 ? -1 : 1;
        } else {
            do {
                for (int k = 0; k < 3; k++)
                    d[k] = 2 * urand() - 1;
                l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            } while (l < 0.1 || l > 1);
            for (int k = 0; k < 3; k++)
                d[k] /= l;
        }
        for (int k = 0; k < 3; k++)
            s[i][k] = sc[k] + 5 * d[k];
    }
    sphere_of((const double(*)[3])s, NS, c, &r);
    assert_close(r, 5, 1e-12);
    for (int k = 0; k < 3; k++)
        assert_close(c[k], sc[k], 1e-12);
    free(s);
}

/* The brute-force minimum: every sphere through 2, 3 or 4 of the points that holds them all. */
static bool bf_sphere(const double *const q[], int k, double c[3], double *r2) {
    double a[3][3], rhs[3];
    for (int i = 1; i < k; i++) {
        for (int d = 0; d < 3; d++)
            a[i - 1][d] = q[i][d] - q[0][d];
        rhs[i - 1] =
            0.5 * (a[i - 1][0] * a[i - 1][0] + a[i - 1][1] * a[i - 1][1] + a[i - 1][2] * a[i - 1][2]);
    }
    double x[3];
    if (k == 2) {
        for (int d = 0; d < 3; d++)
            x[d] = 0.5 * a[0][d];
    } else if (k == 3) { /* centre q0 + s a0 + t a1, in the plane of the three */
        double g00 = 0, g01 = 0, g11 = 0;
        for (int d = 0; d < 3; d++) {
            g00 += a[0][d] * a[0][d];
            g01 += a[0][d] * a[1][d];
            g11 += a[1][d] * a[1][d];
        }
        double det = g00 * g11 - g01 * g01;
        if (fabs(det) < 1e-12 * g00 * g11) return false;
        double s = (rhs[0] * g11 - rhs[1] * g01) / det, t = (g00 * rhs[1] - g01 * rhs[0]) / det;
        for (int d = 0; d < 3; d++)
            x[d] = s * a[0][d] + t * a[1][d];
    } else { /* Cramer's rule on a x = rhs */
        double det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
                     a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
                     a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
        if (fabs(det) < 1e-9) return false;
        for (int col = 0; col < 3; col++) {
            double m[3][3];
            memcpy(m, a, sizeof m);
            for (int i = 0; i < 3; i++)
                m[i][col] = rhs[i];
            x[col] = (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
                      m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                      m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])) /
                     det;
        }
    }
    for (int d = 0; d < 3; d++)
        c[d] = q[0][d] + x[d];
    *r2 = x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
    return true;
}

static double brute_radius(const double (*p)[3], int n) {
    double best = INFINITY;
    int idx[4];
    for (int k = 2; k <= 4 && k <= n; k++) {
        for (int i = 0; i < k; i++)
            idx[i] = i;
        for (;;) {
            const double *q[4];
            for (int i = 0; i < k; i++)
                q[i] = p[idx[i]];
            double c[3], r2;
            if (bf_sphere(q, k, c, &r2) && r2 < best) {
                bool holds = true;
                for (int i = 0; i < n && holds; i++) {
                    double d2 = 0;
                    for (int d = 0; d < 3; d++)
                        d2 += (p[i][d] - c[d]) * (p[i][d] - c[d]);
                    holds = d2 <= r2 * (1 + 1e-9);
                }
                if (holds) best = r2;
            }
            int i = k - 1;
            while (i >= 0 && idx[i] == n - k + i)
                i--;
            if (i < 0) break;
            idx[i]++;
            for (int j = i + 1; j < k; j++)
                idx[j] = idx[j - 1] + 1;
        }
    }
    return sqrt(best);
}

static void test_sphere_minimal(void **state) {
    (void)state;
    for (int trial = 0; trial < 150; trial++) {
        int n = 2 + trial % 14;
        double p[16][3];
        for (int i = 0; i < n; i++)
            for (int k = 0; k < 3; k++)
                p[i][k] = (trial % 3 == 0 ? 1000 : 0) + 10 * urand();
        if (trial % 5 == 1) /* flatten: coplanar inputs */
            for (int i = 0; i < n; i++)
                p[i][2] = 0.5 * p[i][0] - p[i][1];
        double c[3], r;
        sphere_of((const double(*)[3])p, (size_t)n, c, &r);
        double want = brute_radius((const double(*)[3])p, n);
        assert_close(r, want, 1e-9 * want);
    }
}

/* For many points the brute force is out of reach; minimality shows instead in the points on
 * the sphere: the centre must lie in their convex hull, or moving it along some direction u
 * would shrink the sphere.  So in every direction some such point must lie ahead of it. */
static void assert_centre_in_support_hull(const double (*p)[3], size_t n, const double c[3], double r) {
    size_t ns = 0;
    size_t *sup = malloc(n * sizeof *sup);
    assert_non_null(sup);
    for (size_t i = 0; i < n; i++) {
        double d2 = 0;
        for (int k = 0; k < 3; k++)
            d2 += (p[i][k] - c[k]) * (p[i][k] - c[k]);
        if (sqrt(d2) >= r * (1 - 1e-9)) sup[ns++] = i;
    }
    assert_true(ns >= 2);
    for (int t = 0; t < 2000; t++) {
        double u[3];
        for (int k = 0; k < 3; k++)
            u[k] = 2 * urand() - 1;
        double best = -INFINITY;
        for (size_t j = 0; j < ns; j++) {
            const double *q = p[sup[j]];
            best = fmax(best, (q[0] - c[0]) * u[0] + (q[1] - c[1]) * u[1] + (q[2] - c[2]) * u[2]);
        }
        if (!(best >= -1e-7 * r)) {
            print_error("direction %d: every support point lies behind the centre (%.3g)\n", t, best);
            fail();
        }
    }
    free(sup);
}

static void test_sphere_many(void **state) {
    (void)state;
    enum { N = 200000 };
    double(*p)[3] = malloc(N * sizeof *p);
    assert_non_null(p);
    for (int shape = 0; shape < 3; shape++) {
        for (int i = 0; i < N; i++) {
            double d[3], l;
            do { /* in a box, in an ellipsoid, on an ellipsoid's surface */
                for (int k = 0; k < 3; k++)
                    d[k] = 2 * urand() - 1;
                l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            } while (shape > 0 && (l > 1 || l < 0.1));
            for (int k = 0; k < 3; k++)
                p[i][k] = (shape == 2 ? d[k] / l : d[k]) * (k + 1) - 500;
        }
        double c[3], r;
        sphere_of((const double(*)[3])p, N, c, &r);
        assert_centre_in_support_hull((const double(*)[3])p, N, c, r);
    }
    free(p);
}

/* Without memory for the list the in-place form must find the same sphere. */
static void test_sphere_out_of_memory(void **state) {
    enum { N = 5000 };
    double(*p)[3] = malloc(N * sizeof *p);
    assert_non_null(p);
    for (int i = 0; i < N; i++)
        for (int k = 0; k < 3; k++)
            p[i][k] = (k == 1 ? 3 : 1) * (urand() - 0.5) + 1e4;
    double c0[3], r0, c1[3], r1;
    mp_bounding_sphere((const double(*)[3])p, N, c0, &r0);
    arm_failure(0);
    mp_bounding_sphere((const double(*)[3])p, N, c1, &r1);
    testutil_cmocka_alloc(state);
    assert_encloses((const double(*)[3])p, N, c1, r1);
    assert_close(r1, r0, 1e-12 * r0);
    for (int k = 0; k < 3; k++)
        assert_close(c1[k], c0[k], 1e-9);
    free(p);
}

/* ---- tessellation ---- */

/* Every polygon planar to rounding and facing away from `inside` (the primitives are convex). */
static void assert_planar_outward(const tmesh *m, const double inside[3]) {
    for (size_t f = 0; f < m->np; f++) {
        const uint32_t *c = m->corners + m->first[f];
        uint32_t n = m->count[f];
        double nrm[3] = {0, 0, 0}, cen[3] = {0, 0, 0};
        for (uint32_t i = 0; i < n; i++) {
            const double *a = m->v[c[i]], *b = m->v[c[(i + 1) % n]];
            nrm[0] += (a[1] - b[1]) * (a[2] + b[2]);
            nrm[1] += (a[2] - b[2]) * (a[0] + b[0]);
            nrm[2] += (a[0] - b[0]) * (a[1] + b[1]);
            for (int k = 0; k < 3; k++)
                cen[k] += a[k] / n;
        }
        double l = sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]), size = 0;
        assert_true(l > 0);
        for (uint32_t i = 0; i < n; i++) {
            const double *a = m->v[c[i]];
            double d[3] = {a[0] - cen[0], a[1] - cen[1], a[2] - cen[2]};
            size = fmax(size, sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]));
        }
        for (uint32_t i = 0; i < n; i++) {
            const double *a = m->v[c[i]];
            double off = ((a[0] - cen[0]) * nrm[0] + (a[1] - cen[1]) * nrm[1] + (a[2] - cen[2]) * nrm[2]) / l;
            if (!(fabs(off) <= 1e-10 * size)) { /* slivers at high quality tilt their normal by ~1e-12 */
                print_error("polygon %zu of %u corners is off its plane by %.3g (size %.3g)\n", f, n, off,
                            size);
                fail();
            }
        }
        double out =
            (cen[0] - inside[0]) * nrm[0] + (cen[1] - inside[1]) * nrm[1] + (cen[2] - inside[2]) * nrm[2];
        assert_true(out > 0);
    }
}

typedef bool (*tess_fn)(uint32_t quality, tmesh *m);
static const double CYL_C[3] = {0.5, -1, 2}, CYL_A[3] = {2.0 / 7, 3.0 / 7, 6.0 / 7}, CONE_C[3] = {3, 0, -1},
                    SPH_C[3] = {-2, 1, 4}, BOX_C[3] = {1, 1, 1};
static bool tess_cylinder(uint32_t q, tmesh *m) {
    return mp_tessellate_cylinder(0.7, 2.5, CYL_C, CYL_A, q, collect, m);
}
static bool tess_cone(uint32_t q, tmesh *m) {
    return mp_tessellate_cone(1.2, 3, CONE_C, (double[3]){0, 0, -1}, q, collect, m);
}
static bool tess_sphere(uint32_t q, tmesh *m) { return mp_tessellate_sphere(1.5, SPH_C, q, collect, m); }
static bool tess_box(uint32_t q, tmesh *m) {
    return mp_tessellate_box((double[3]){1, 2, 3}, BOX_C, (double[3]){0.2, 0.4, -0.9}, q, collect, m);
}

/* Tessellates at quality q and checks the surface; returns the worst relative error of mass,
 * centre and inertia against the analytic body. */
static double tess_error(tess_fn fn, uint32_t q, uint32_t want_polys, const mp_props *exact,
                         const double inside[3], double len) {
    tmesh m = {0};
    assert_true(fn(q, &m));
    assert_true(m.np <= (q > want_polys ? q : want_polys));
    assert_int_equal(m.np, want_polys);
    mp_solid s = analyse(&m);
    assert_int_equal(s.closure, MP_CLOSED);
    assert_true(s.volume > 0);
    assert_planar_outward(&m, inside);
    double err = fabs(s.solid.mass - exact->mass) / exact->mass;
    for (int k = 0; k < 3; k++)
        err = fmax(err, fabs(s.solid.com[k] - exact->com[k]) / len);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            err = fmax(err, fabs(s.solid.inertia[i][j] - exact->inertia[i][j]) / mat_max_abs(exact->inertia));
    tmesh_free(&m);
    return err;
}

static void sphere_counts(uint32_t q, uint32_t *polys) {
    uint32_t t = 2;
    while (2 * (t + 1) * (t + 1) <= q)
        t++;
    *polys = t * (q / t);
}

static void test_tessellate_minimums(void **state) {
    (void)state;
    mp_props e;
    mp_cylinder(0.7, 2.5, CYL_C, CYL_A, &e);
    double mid[3];
    for (int k = 0; k < 3; k++)
        mid[k] = CYL_C[k] + 1.25 * CYL_A[k];
    tess_error(tess_cylinder, 0, 5, &e, mid, 1); /* below the minimum: a triangular prism */
    tess_error(tess_cylinder, 5, 5, &e, mid, 1);
    tess_error(tess_cylinder, 6, 6, &e, mid, 1);
    mp_cone(1.2, 3, CONE_C, (double[3]){0, 0, -1}, &e);
    tess_error(tess_cone, 2, 4, &e, e.com, 1);
    tess_error(tess_cone, 4, 4, &e, e.com, 1);
    mp_sphere(1.5, SPH_C, &e);
    tess_error(tess_sphere, 1, 8, &e, SPH_C, 1);
    for (uint32_t q = 8; q < 60; q++) {
        uint32_t n;
        sphere_counts(q, &n);
        tess_error(tess_sphere, q, n, &e, SPH_C, 1);
    }
    /* A box is exact at any quality. */
    mp_box((double[3]){1, 2, 3}, BOX_C, (double[3]){0.2, 0.4, -0.9}, &e);
    assert_true(tess_error(tess_box, 0, 6, &e, BOX_C, 1) < 1e-14);
    assert_true(tess_error(tess_box, 100, 6, &e, BOX_C, 1) < 1e-14);
}

/* The tessellated mass properties converge on the analytic ones: errors fall with quality and
 * are below 1e-3 at quality 20000. */
static void test_tessellate_convergence(void **state) {
    (void)state;
    static const uint32_t Q[3] = {100, 1000, 20000};
    mp_props cyl, cone, sph;
    mp_cylinder(0.7, 2.5, CYL_C, CYL_A, &cyl);
    mp_cone(1.2, 3, CONE_C, (double[3]){0, 0, -1}, &cone);
    mp_sphere(1.5, SPH_C, &sph);
    double e_cyl[3], e_cone[3], e_sph[3];
    for (int i = 0; i < 3; i++) {
        uint32_t ns;
        sphere_counts(Q[i], &ns);
        e_cyl[i] = tess_error(tess_cylinder, Q[i], Q[i], &cyl, cyl.com, 2.5);
        e_cone[i] = tess_error(tess_cone, Q[i], Q[i], &cone, cone.com, 3);
        e_sph[i] = tess_error(tess_sphere, Q[i], ns, &sph, SPH_C, 1.5);
        if (i) {
            assert_true(e_cyl[i] < e_cyl[i - 1]);
            assert_true(e_cone[i] < e_cone[i - 1]);
            assert_true(e_sph[i] < e_sph[i - 1]);
        }
    }
    assert_true(e_cyl[2] < 1e-7); /* polygons inscribed in circles: error ~ (2 pi / n)^2 / 6 */
    assert_true(e_cone[2] < 1e-7);
    assert_true(e_sph[2] < 1e-3);
    assert_true(e_sph[0] > 1e-3); /* and the coarse ones are measurably off: the test can fail */
}

static int emit_budget;
static bool emit_limited(void *user, const double (*c)[3], uint32_t n) {
    (void)user;
    (void)c;
    (void)n;
    return emit_budget-- > 0;
}

/* A refusing callback stops the tessellation and leaks nothing; so does a failed allocation. */
static void test_tessellate_failures(void **state) {
    const double c[3] = {0, 0, 0}, a[3] = {0, 1, 0};
    for (int budget = 0; budget < 12; budget++) {
        emit_budget = budget;
        assert_false(mp_tessellate_cylinder(1, 1, c, a, 12, emit_limited, NULL));
        emit_budget = budget;
        assert_false(mp_tessellate_cone(1, 1, c, a, 13, emit_limited, NULL));
        emit_budget = budget;
        assert_false(mp_tessellate_sphere(1, c, 24, emit_limited, NULL));
        emit_budget = budget;
        assert_int_equal(mp_tessellate_box(c, c, c, 6, emit_limited, NULL), budget >= 6);
    }
    arm_failure(0);
    assert_false(mp_tessellate_cylinder(1, 1, c, a, 12, emit_limited, NULL));
    assert_false(mp_tessellate_cone(1, 1, c, a, 12, emit_limited, NULL));
    assert_false(mp_tessellate_sphere(1, c, 12, emit_limited, NULL));
    testutil_cmocka_alloc(state);
}

/* A zero axis is taken as the format's default, +Y. */
static void test_default_axis(void **state) {
    (void)state;
    mp_props p, q;
    mp_cylinder(1, 2, (double[3]){0, 0, 0}, (double[3]){0, 0, 0}, &p);
    mp_cylinder(1, 2, (double[3]){0, 0, 0}, (double[3]){0, 1, 0}, &q);
    assert_props_close(&p, &q, 1e-15, 1);
    assert_close(p.com[1], 1, 1e-15);
}

/* The stand-in sphere's radius (npsoff_standin_radius): the cube root nearest the exact one,
 * so the same on every machine (glibc's cbrt is up to two ulps off).  Its aarch64 build gave
 * 0.10000000000000002 for the mass of tests/golden/info/empty.off where its x86-64 build gave 0.1; for a
 * spread of masses no neighbour of the answer cubes nearer to 3 m / (4 pi rho) (residuals in long double,
 * which has room for the cube's error terms here). */
static long double cube_err(double r, double c) {
    long double lr = r;
    return fabsl(lr * lr * lr - (long double)c);
}

static void test_standin_radius_nearest(void **state) {
    (void)state;
    assert_true(npsoff_standin_radius(4.188790204786391, 1000) == 0.1);
    uint64_t seed = 42;
    for (int i = 0; i < 2000; i++) {
        seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
        double mass = ldexp((double)(seed >> 11) * 0x1.0p-53 + 0.5, (int)(seed % 40) - 20);
        double rho = 1000, c = 3 * mass / (4 * 3.14159265358979323846 * rho);
        double r = npsoff_standin_radius(mass, rho);
        long double e = cube_err(r, c);
        assert_true(e <= cube_err(nextafter(r, 0), c));
        assert_true(e <= cube_err(nextafter(r, INFINITY), c));
    }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_unit_cube),
        cmocka_unit_test(test_off_origin_box),
        cmocka_unit_test(test_far_box),
        cmocka_unit_test(test_tetrahedron),
        cmocka_unit_test(test_l_shape),
        cmocka_unit_test(test_inward),
        cmocka_unit_test(test_flipped_face),
        cmocka_unit_test(test_missing_face),
        cmocka_unit_test(test_non_manifold),
        cmocka_unit_test(test_closure_oracle),
        cmocka_unit_test(test_degenerate_meshes),
        cmocka_unit_test(test_edge_map_growth),
        cmocka_unit_test_teardown(test_analyse_out_of_memory, testutil_cmocka_alloc),
        cmocka_unit_test(test_analyse_threads),
        cmocka_unit_test(test_shell_cube),
        cmocka_unit_test(test_shell_triangle),
        cmocka_unit_test(test_cylinder_analytic),
        cmocka_unit_test(test_cone_analytic),
        cmocka_unit_test(test_sphere_box_analytic),
        cmocka_unit_test(test_combine),
        cmocka_unit_test(test_rotation),
        cmocka_unit_test(test_sphere_small_cases),
        cmocka_unit_test(test_sphere_known),
        cmocka_unit_test(test_sphere_minimal),
        cmocka_unit_test(test_sphere_many),
        cmocka_unit_test_teardown(test_sphere_out_of_memory, testutil_cmocka_alloc),
        cmocka_unit_test(test_tessellate_minimums),
        cmocka_unit_test(test_tessellate_convergence),
        cmocka_unit_test_teardown(test_tessellate_failures, testutil_cmocka_alloc),
        cmocka_unit_test(test_default_axis),
        cmocka_unit_test(test_standin_radius_nearest),
    };
    return cmocka_run_group_tests(tests, testutil_cmocka_alloc, testutil_libc_alloc);
}
