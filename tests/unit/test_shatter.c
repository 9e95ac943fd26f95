/* test_shatter.c - the geometry of breaking (runtime/shatter.h): the blast's pressure, convex
 * parts of concave polygons, the spiral's n - 2 shards, longest-edge refinement and the shard
 * records.  Every triangulation is checked as a whole: its triangles' edges pair up exactly
 * (each polygon edge once, each diagonal once each way), their areas add up to the polygon's
 * to 1e-12, each is wound with the normal, and no two that share an edge are congruent.
 * Library memory goes through cmocka's checked allocator, so a leak fails the suite. */
#include <float.h>
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdlib.h>

#include "testutil.h"

#include "../../common/alloc.h"
#include "../../runtime/shatter.h"

static const double PI = 3.14159265358979323846;

#define assert_close(got, want, tol)                                                                         \
    do {                                                                                                     \
        double g_ = (got), w_ = (want), t_ = (tol);                                                          \
        if (!(fabs(g_ - w_) <= t_)) {                                                                        \
            print_error("%s = %.17g, want %.17g (off by %.3g, tolerance %.3g)\n", #got, g_, w_,              \
                        fabs(g_ - w_), t_);                                                                  \
            fail();                                                                                          \
        }                                                                                                    \
    } while (0)
#define assert_rel(got, want, rel) assert_close(got, want, (rel)*fabs((double)(want)))

#define MAXN 64

/* ---- a fixed-seed generator and polygons in general position in space ---- */

static uint64_t rng_state;
static double rnd(void) { /* splitmix64, to [0, 1) */
    uint64_t z = (rng_state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    z ^= z >> 31;
    return (double)(z >> 11) * 0x1p-53;
}

/* A placement in space: a rotation (from a random unit quaternion) and a shift. */
typedef struct place {
    double r[3][3], t[3];
} place;

static place random_place(void) {
    double q[4], l = 0;
    for (int k = 0; k < 4; k++)
        q[k] = rnd() - 0.5, l += q[k] * q[k];
    l = sqrt(l);
    for (int k = 0; k < 4; k++)
        q[k] /= l;
    double w = q[0], x = q[1], y = q[2], z = q[3];
    place p = {{{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}},
               {rnd() * 20 - 10, rnd() * 20 - 10, rnd() * 20 - 10}};
    return p;
}
static const place IDENTITY = {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {0, 0, 0}};

/* Places plane points (x, y) in space; the normal is the image of +z. */
static void embed(const place *p, const double (*xy)[2], size_t n, double (*pts)[3], double normal[3]) {
    for (size_t i = 0; i < n; i++)
        for (int k = 0; k < 3; k++)
            pts[i][k] = p->r[k][0] * xy[i][0] + p->r[k][1] * xy[i][1] + p->t[k];
    for (int k = 0; k < 3; k++)
        normal[k] = p->r[k][2];
}

/* A random convex n-gon: sorted random angles on a circle, sheared and stretched. */
static void random_convex(size_t n, double (*xy)[2]) {
    double ang[MAXN];
    for (size_t i = 0; i < n; i++)
        ang[i] = rnd() * 2 * PI;
    for (size_t i = 1; i < n; i++)
        for (size_t j = i; j > 0 && ang[j - 1] > ang[j]; j--) {
            double t = ang[j];
            ang[j] = ang[j - 1], ang[j - 1] = t;
        }
    double sx = 0.5 + 1.5 * rnd(), sy = 0.5 + 1.5 * rnd(), sh = rnd() - 0.5;
    for (size_t i = 0; i < n; i++) {
        double x = cos(ang[i]), y = sin(ang[i]);
        xy[i][0] = sx * x + sh * y;
        xy[i][1] = sy * y;
    }
}

static void regular(size_t n, double (*xy)[2]) {
    for (size_t i = 0; i < n; i++) {
        xy[i][0] = cos(2 * PI * (double)i / (double)n);
        xy[i][1] = sin(2 * PI * (double)i / (double)n);
    }
}

/* ---- measures ---- */

static void sub(const double a[3], const double b[3], double o[3]) {
    for (int k = 0; k < 3; k++)
        o[k] = a[k] - b[k];
}
static void cross(const double a[3], const double b[3], double o[3]) {
    o[0] = a[1] * b[2] - a[2] * b[1], o[1] = a[2] * b[0] - a[0] * b[2], o[2] = a[0] * b[1] - a[1] * b[0];
}
static double dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static double dist(const double a[3], const double b[3]) {
    double d[3];
    sub(a, b, d);
    return sqrt(dot(d, d));
}

/* Signed area of triangle abc about the normal. */
static double tri_area(const double a[3], const double b[3], const double c[3], const double normal[3]) {
    double e1[3], e2[3], x[3];
    sub(b, a, e1);
    sub(c, a, e2);
    cross(e1, e2, x);
    return 0.5 * dot(x, normal) / sqrt(dot(normal, normal));
}

/* Signed area of a polygon about the normal (Newell's vector area). */
static double poly_area(const double (*pts)[3], size_t n, const double normal[3]) {
    double s[3] = {0, 0, 0};
    for (size_t i = 0; i < n; i++) {
        double x[3];
        cross(pts[i], pts[(i + 1) % n], x);
        for (int k = 0; k < 3; k++)
            s[k] += x[k];
    }
    return 0.5 * dot(s, normal) / sqrt(dot(normal, normal));
}

static void sides(const double (*pts)[3], const uint32_t t[3], double s[3]) {
    s[0] = dist(pts[t[0]], pts[t[1]]), s[1] = dist(pts[t[1]], pts[t[2]]), s[2] = dist(pts[t[2]], pts[t[0]]);
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2 - i; j++)
            if (s[j] > s[j + 1]) {
                double x = s[j];
                s[j] = s[j + 1], s[j + 1] = x;
            }
}

/* Congruent: sorted side lengths equal within 1e-9 of the longest. */
static bool congruent(const double (*pts)[3], const uint32_t a[3], const uint32_t b[3]) {
    double s[3], t[3];
    sides(pts, a, s);
    sides(pts, b, t);
    double tol = 1e-9 * fmax(s[2], t[2]);
    return fabs(s[0] - t[0]) <= tol && fabs(s[1] - t[1]) <= tol && fabs(s[2] - t[2]) <= tol;
}

/* How many pairs of triangles share an edge and are congruent. */
static int congruent_neighbours(const double (*pts)[3], const uint32_t (*tris)[3], size_t nt) {
    int count = 0;
    for (size_t i = 0; i < nt; i++)
        for (size_t j = i + 1; j < nt; j++) {
            int shared = 0;
            for (int a = 0; a < 3; a++)
                for (int b = 0; b < 3; b++)
                    shared += tris[i][a] == tris[j][b];
            if (shared == 2 && congruent(pts, tris[i], tris[j])) count++;
        }
    return count;
}

/* Checks that tris triangulate the polygon whose ring is the corners `ring` (all n when ring is
 * NULL): every triangle wound with the normal and of positive area, the polygon's edges used
 * once each in their direction, every other edge once each way, the areas adding up. */
static void check_triangulation(const double (*pts)[3], size_t n, const uint32_t *ring, size_t m,
                                const double normal[3], const uint32_t (*tris)[3], size_t nt) {
    assert_int_equal(nt, m - 2);
    double total = 0, scale = 0;
    for (size_t i = 0; i < n; i++)
        scale = fmax(scale, dist(pts[i], pts[0]));
    for (size_t t = 0; t < nt; t++) {
        for (int c = 0; c < 3; c++)
            assert_true(tris[t][c] < n);
        assert_true(tris[t][0] != tris[t][1] && tris[t][1] != tris[t][2] && tris[t][0] != tris[t][2]);
        double a = tri_area(pts[tris[t][0]], pts[tris[t][1]], pts[tris[t][2]], normal);
        if (!(a > 1e-14 * scale * scale)) fail_msg("triangle %zu has area %.17g", t, a);
        total += a;
    }
    double want = fabs(poly_area(pts, n, normal));
    assert_rel(total, want, 1e-12);
    /* Every directed edge: boundary edges (ring order about the normal) once, others paired. */
    for (size_t t = 0; t < nt; t++)
        for (int c = 0; c < 3; c++) {
            uint32_t a = tris[t][c], b = tris[t][(c + 1) % 3];
            int same = 0, reverse = 0;
            for (size_t u = 0; u < nt; u++)
                for (int d = 0; d < 3; d++) {
                    uint32_t x = tris[u][d], y = tris[u][(d + 1) % 3];
                    same += x == a && y == b;
                    reverse += x == b && y == a;
                }
            assert_int_equal(same, 1);
            bool boundary = false;
            for (size_t k = 0; k < m; k++) {
                uint32_t p = ring ? ring[k] : (uint32_t)k,
                         q = ring ? ring[(k + 1) % m] : (uint32_t)((k + 1) % m);
                boundary |= p == a && q == b;
            }
            assert_int_equal(reverse, boundary ? 0 : 1);
        }
}

static double longest(const double t[3][3]);

/* ---- pressure ---- */

static const double SQUARE[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
static const double UP[3] = {0, 0, 1};

static shatter_blast blast_at(double x, double y, double z, double magnitude) {
    shatter_blast b = shatter_default_blast();
    b.origin[0] = x, b.origin[1] = y, b.origin[2] = z;
    b.magnitude = magnitude;
    return b;
}

static void test_pressure_inverse_square(void **state) {
    (void)state;
    shatter_hit h1, h2;
    for (double d = 0.25; d < 100; d *= 1.7) {
        shatter_blast b1 = blast_at(0.5, 0.5, d, 1000), b2 = blast_at(0.5, 0.5, 2 * d, 1000);
        assert_int_equal(shatter_pressure(SQUARE, 4, UP, &b1, &h1), NPSOFF_OK);
        assert_int_equal(shatter_pressure(SQUARE, 4, UP, &b2, &h2), NPSOFF_OK);
        assert_rel(h1.pressure / h2.pressure, 4, 1e-15);
        assert_rel(h1.pressure, 1000 / (d * d), 1e-15);
        assert_close(h1.distance, d, 1e-15 * d);
        assert_close(h1.cosine, 1, 0);
        /* The origin is in front (above, where the normal points): pushed down, into it. */
        assert_close(h1.push[2], -1, 0);
        assert_close(h1.nearest[0], 0.5, 1e-15);
        assert_close(h1.nearest[1], 0.5, 1e-15);
        assert_close(h1.nearest[2], 0, 1e-15);
    }
    /* A negative magnitude presses as hard. */
    shatter_blast b = blast_at(0.5, 0.5, 2, -1000);
    assert_int_equal(shatter_pressure(SQUARE, 4, NULL, &b, &h1), NPSOFF_OK);
    assert_close(h1.pressure, 250, 1e-12);
}

static void test_pressure_nearest_point(void **state) {
    (void)state;
    shatter_hit h;
    /* Off to the side and above: the nearest point is on the edge x = 1. */
    shatter_blast b = blast_at(2, 0.5, 1, 100);
    assert_int_equal(shatter_pressure(SQUARE, 4, UP, &b, &h), NPSOFF_OK);
    assert_close(h.nearest[0], 1, 1e-15);
    assert_close(h.nearest[1], 0.5, 1e-15);
    assert_close(h.nearest[2], 0, 1e-15);
    assert_close(h.distance, sqrt(2), 1e-15);
    assert_close(h.incident, 50, 1e-12);
    assert_close(h.cosine, sqrt(0.5), 1e-15);
    assert_close(h.pressure, 50 * sqrt(0.5), 1e-12);
    /* Beyond a corner. */
    b = blast_at(-3, -4, 0, 100);
    assert_int_equal(shatter_pressure(SQUARE, 4, UP, &b, &h), NPSOFF_OK);
    assert_close(h.distance, 5, 1e-15);
    assert_close(h.nearest[0], 0, 0);
    assert_close(h.nearest[1], 0, 0);
    /* In the polygon's plane: edge on, no pressure at all. */
    assert_close(h.cosine, 0, 0);
    assert_close(h.pressure, 0, 0);
    assert_close(h.incident, 4, 1e-15);

    /* Above an L's notch (outside the L): its nearest point is the reflex corner's edges. */
    static const double L[6][3] = {{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {1, 1, 0}, {1, 2, 0}, {0, 2, 0}};
    b = blast_at(1.5, 1.25, 1, 1);
    assert_int_equal(shatter_pressure(L, 6, UP, &b, &h), NPSOFF_OK);
    assert_close(h.nearest[0], 1.5, 1e-15);
    assert_close(h.nearest[1], 1, 1e-15);
    assert_close(h.distance, sqrt(1 + 0.0625), 1e-15);
    /* Above the L itself. */
    b = blast_at(0.5, 1.5, 3, 9);
    assert_int_equal(shatter_pressure(L, 6, UP, &b, &h), NPSOFF_OK);
    assert_close(h.distance, 3, 1e-15);
    assert_close(h.pressure, 1, 1e-15);
}

static void test_pressure_facing(void **state) {
    (void)state;
    shatter_hit h;
    /* From behind (below a polygon facing up): two-sided presses it outwards, along +n. */
    shatter_blast b = blast_at(0.5, 0.5, -2, 400);
    assert_int_equal(shatter_pressure(SQUARE, 4, UP, &b, &h), NPSOFF_OK);
    assert_close(h.pressure, 100, 1e-12);
    assert_close(h.push[2], 1, 0);
    b.facing = SHATTER_FRONT_ONLY;
    assert_int_equal(shatter_pressure(SQUARE, 4, UP, &b, &h), NPSOFF_OK);
    assert_close(h.pressure, 0, 0);
    assert_close(h.incident, 100, 1e-12);
    /* The winding gives the normal when none is passed: the square winds counter-clockwise
     * seen from +z; reversed, it faces -z and the blast above is behind it. */
    static const double REV[4][3] = {{0, 1, 0}, {1, 1, 0}, {1, 0, 0}, {0, 0, 0}};
    b = blast_at(0.5, 0.5, 2, 400);
    b.facing = SHATTER_FRONT_ONLY;
    assert_int_equal(shatter_pressure(SQUARE, 4, NULL, &b, &h), NPSOFF_OK);
    assert_close(h.pressure, 100, 1e-12);
    assert_int_equal(shatter_pressure(REV, 4, NULL, &b, &h), NPSOFF_OK);
    assert_close(h.pressure, 0, 0);
    assert_close(h.push[2], -1, 0); /* away from the blast, whichever way the polygon faces */
}

static void test_pressure_clamp_and_errors(void **state) {
    (void)state;
    shatter_hit h;
    /* On the polygon: d = 0 is clamped to min_distance, and taken face on from the front. */
    shatter_blast b = blast_at(0.25, 0.75, 0, 10);
    assert_int_equal(shatter_pressure(SQUARE, 4, UP, &b, &h), NPSOFF_OK);
    assert_close(h.distance, 0, 0);
    assert_close(h.pressure, 10 / (SHATTER_MIN_DISTANCE * SHATTER_MIN_DISTANCE), 1e-9);
    assert_close(h.cosine, 1, 0);
    assert_close(h.push[2], -1, 0);
    b = blast_at(0.5, 0.5, 0.01, 10);
    b.min_distance = 0.5;
    assert_int_equal(shatter_pressure(SQUARE, 4, UP, &b, &h), NPSOFF_OK);
    assert_close(h.pressure, 40, 1e-12);
    assert_close(h.distance, 0.01, 1e-15);

    b = blast_at(0, 0, 1, 1);
    assert_int_equal(shatter_pressure(SQUARE, 2, UP, &b, &h), NPSOFF_ERR_ARGUMENT);
    b.min_distance = 0;
    assert_int_equal(shatter_pressure(SQUARE, 4, UP, &b, &h), NPSOFF_ERR_ARGUMENT);
    b = blast_at(0, 0, NAN, 1);
    assert_int_equal(shatter_pressure(SQUARE, 4, UP, &b, &h), NPSOFF_ERR_ARGUMENT);
    b = blast_at(0, 0, 1, INFINITY);
    assert_int_equal(shatter_pressure(SQUARE, 4, UP, &b, &h), NPSOFF_ERR_ARGUMENT);
    b = blast_at(0, 0, 1, 1);
    b.facing = (shatter_facing)7;
    assert_int_equal(shatter_pressure(SQUARE, 4, UP, &b, &h), NPSOFF_ERR_ARGUMENT);
    b = blast_at(0, 0, 1, 1);
    assert_int_equal(shatter_pressure(SQUARE, 4, (double[3]){0, 0, 0}, &b, &h), NPSOFF_ERR_ARGUMENT);
    static const double LINE[3][3] = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
    assert_int_equal(shatter_pressure(LINE, 3, NULL, &b, &h), NPSOFF_ERR_ARGUMENT);
}

/* Face on, in random places: the cosine is 1 at most, whatever the rounding, and the pressure
 * never more than the incident one. */
static void test_pressure_bounds(void **state) {
    (void)state;
    rng_state = 77;
    static const double SQ[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
    int exact = 0;
    for (int rep = 0; rep < 2000; rep++) {
        place p = random_place();
        double pts[4][3], normal[3];
        embed(&p, SQ, 4, pts, normal);
        double d = 0.2 + 3 * rnd();
        shatter_blast b = blast_at(p.t[0] + d * normal[0], p.t[1] + d * normal[1], p.t[2] + d * normal[2], 7);
        shatter_hit h;
        assert_int_equal(shatter_pressure((const double(*)[3])pts, 4, normal, &b, &h), NPSOFF_OK);
        assert_true(h.cosine <= 1 && h.cosine > 1 - 1e-15);
        assert_true(h.pressure <= h.incident);
        assert_close(h.distance, d, 1e-14);
        exact += h.cosine == 1;
    }
    assert_true(exact > 0);
}

/* A finite magnitude whose pressure overflows saturates at the largest finite double: it never
 * reaches an unset (infinite) threshold, and the shards of a polygon it breaks fly at finite
 * speeds.  Before, 1.7e308 N at 0.1 m gave an infinite pressure that met an infinite threshold
 * and broke the polygon; the extremes of sign and size all give the same. */
static void test_pressure_saturates(void **state) {
    (void)state;
    static const double magnitudes[] = {1.7e308, DBL_MAX, -1.7e308, -DBL_MAX, 1e306};
    for (size_t i = 0; i < sizeof magnitudes / sizeof magnitudes[0]; i++) {
        shatter_blast b = blast_at(0.5, 0.5, 0.05, magnitudes[i]); /* 0.05 m: clamped to 0.1 */
        shatter_hit h;
        assert_int_equal(shatter_pressure(SQUARE, 4, UP, &b, &h), NPSOFF_OK);
        assert_true(isfinite(h.incident) && isfinite(h.pressure));
        if (fabs(magnitudes[i]) > 1.8e306) assert_true(h.incident == DBL_MAX);
        assert_int_equal(shatter_classify(h.pressure, INFINITY, INFINITY), SHATTER_PUSH);
        assert_int_equal(shatter_classify(h.pressure, DBL_MAX, INFINITY),
                         h.pressure == DBL_MAX ? SHATTER_BREAK : SHATTER_PUSH);
        shatter_def def = shatter_default_def();
        def.blast = b;
        def.mass = 1e-300; /* as light as it gets: the speeds overflow too */
        shatter_shard *s = NULL;
        size_t n = 0;
        assert_int_equal(shatter_polygon(SQUARE, 4, UP, &def, &s, &n), NPSOFF_OK);
        assert_true(n > 0);
        for (size_t k = 0; k < n; k++)
            for (int j = 0; j < 3; j++)
                assert_true(isfinite(s[k].force[j]) && isfinite(s[k].impulse[j]) &&
                            isfinite(s[k].velocity[j]));
        common_free(s);
    }
}

static void test_classify(void **state) {
    (void)state;
    assert_int_equal(shatter_classify(10, 5, 1), SHATTER_BREAK);
    assert_int_equal(shatter_classify(5, 5, 1), SHATTER_BREAK); /* reaching it is enough */
    assert_int_equal(shatter_classify(4.9, 5, 1), SHATTER_BEND);
    assert_int_equal(shatter_classify(1, 5, 1), SHATTER_BEND);
    assert_int_equal(shatter_classify(0.5, 5, 1), SHATTER_PUSH);
    /* Unset thresholds are infinite: never broken, never bent. */
    assert_int_equal(shatter_classify(1e300, INFINITY, INFINITY), SHATTER_PUSH);
    assert_int_equal(shatter_classify(1e300, INFINITY, 1), SHATTER_BEND);
    /* A bend threshold above the break threshold: breaks but never bends. */
    assert_int_equal(shatter_classify(3, 2, 4), SHATTER_BREAK);
    assert_int_equal(shatter_classify(1, 2, 4), SHATTER_PUSH);
    /* 0 breaks under any deforming force, even one that reaches with no pressure. */
    assert_int_equal(shatter_classify(0, 0, 0), SHATTER_BREAK);
}

/* ---- the spiral ---- */

/* With pass_normal false the spiral is given no normal and must find it from the winding. */
static void spiral_checked(const double (*pts)[3], size_t n, const double normal[3], bool distinct,
                           bool pass_normal) {
    uint32_t tris[MAXN][3];
    size_t nt = 99;
    assert_int_equal(shatter_spiral(pts, n, pass_normal ? normal : NULL, tris, &nt), NPSOFF_OK);
    check_triangulation(pts, n, NULL, n, normal, (const uint32_t(*)[3])tris, nt);
    if (distinct && n >= 5 && congruent_neighbours(pts, (const uint32_t(*)[3])tris, nt) != 0)
        fail_msg("%zu-gon: congruent neighbours", n);
}

static void test_spiral_random_convex(void **state) {
    (void)state;
    rng_state = 20240601;
    double xy[MAXN][2], pts[MAXN][3], normal[3];
    for (size_t n = 3; n <= MAXN; n++)
        for (int rep = 0; rep < 4; rep++) {
            random_convex(n, xy);
            place p = random_place();
            embed(&p, (const double(*)[2])xy, n, pts, normal);
            spiral_checked((const double(*)[3])pts, n, normal, true, true);
            spiral_checked((const double(*)[3])pts, n, normal, true, false);
        }
}

static void test_spiral_regular(void **state) {
    (void)state;
    rng_state = 7;
    double xy[MAXN][2], pts[MAXN][3], normal[3];
    for (size_t n = 3; n <= MAXN; n++) {
        regular(n, xy);
        embed(&IDENTITY, (const double(*)[2])xy, n, pts, normal);
        spiral_checked((const double(*)[3])pts, n, normal, true, true);
        place p = random_place();
        embed(&p, (const double(*)[2])xy, n, pts, normal);
        spiral_checked((const double(*)[3])pts, n, normal, true, true);
    }
}

/* The paper's picture: a hexagon loses three corners, one skipped between each, and what is
 * left is the middle triangle; a pentagon loses two, and the quadrangle left splits in two. */
static void test_spiral_order(void **state) {
    (void)state;
    double xy[6][2], pts[6][3], normal[3];
    uint32_t tris[6][3];
    size_t nt;
    regular(6, xy);
    embed(&IDENTITY, (const double(*)[2])xy, 6, pts, normal);
    assert_int_equal(shatter_spiral((const double(*)[3])pts, 6, normal, tris, &nt), NPSOFF_OK);
    static const uint32_t HEX[4][3] = {{0, 1, 2}, {2, 3, 4}, {4, 5, 0}, {2, 4, 0}};
    assert_int_equal(nt, 4);
    assert_memory_equal(tris, HEX, sizeof HEX);
    regular(5, xy);
    embed(&IDENTITY, (const double(*)[2])xy, 5, pts, normal);
    assert_int_equal(shatter_spiral((const double(*)[3])pts, 5, normal, tris, &nt), NPSOFF_OK);
    static const uint32_t PENT[3][3] = {{0, 1, 2}, {2, 3, 4}, {0, 2, 4}};
    assert_int_equal(nt, 3);
    assert_memory_equal(tris, PENT, sizeof PENT);
    /* A regular octagon's plain spiral ends on a square, whose halves are congruent; the
     * search cuts the last corners differently. */
    double oct[8][2], p8[8][3];
    uint32_t t8[6][3];
    regular(8, oct);
    embed(&IDENTITY, (const double(*)[2])oct, 8, p8, normal);
    assert_int_equal(shatter_spiral((const double(*)[3])p8, 8, normal, t8, &nt), NPSOFF_OK);
    assert_int_equal(nt, 6);
    assert_int_equal(congruent_neighbours((const double(*)[3])p8, (const uint32_t(*)[3])t8, nt), 0);
}

/* n = 4: a quadrangle has two ways to be cut, and a parallelogram's are both into congruent
 * halves (it is symmetric about its centre), so a square's shards are congruent: the one
 * exception.  Any other quadrangle, a kite included, gets the diagonal that avoids it. */
static void test_spiral_quadrangles(void **state) {
    (void)state;
    uint32_t tris[2][3];
    size_t nt;
    spiral_checked(SQUARE, 4, UP, false, true);
    assert_int_equal(shatter_spiral(SQUARE, 4, UP, tris, &nt), NPSOFF_OK);
    assert_int_equal(congruent_neighbours(SQUARE, (const uint32_t(*)[3])tris, nt), 1);
    /* A kite whose first diagonal (0-2) is its axis: the spiral would cut along it. */
    static const double KITE[4][3] = {{0, 0, 0}, {1, -0.5, 0}, {3, 0, 0}, {1, 0.5, 0}};
    spiral_checked(KITE, 4, UP, false, true);
    assert_int_equal(shatter_spiral(KITE, 4, UP, tris, &nt), NPSOFF_OK);
    assert_int_equal(congruent_neighbours(KITE, (const uint32_t(*)[3])tris, nt), 0);
    static const uint32_t KITE_TRIS[2][3] = {{1, 2, 3}, {0, 1, 3}};
    assert_memory_equal(tris, KITE_TRIS, sizeof KITE_TRIS);
    /* A triangle is itself. */
    static const uint32_t ONE[1][3] = {{0, 1, 2}};
    assert_int_equal(shatter_spiral(SQUARE, 3, UP, tris, &nt), NPSOFF_OK);
    assert_int_equal(nt, 1);
    assert_memory_equal(tris, ONE, sizeof ONE);
}

static void test_spiral_winding(void **state) {
    (void)state;
    /* Corners clockwise about the normal given: the shards still wind with the normal. */
    static const double CW[5][3] = {{0, 0, 0}, {0, 2, 0}, {1, 3, 0}, {2, 2, 0}, {2, 0, 0}};
    uint32_t tris[3][3];
    size_t nt;
    assert_int_equal(shatter_spiral(CW, 5, UP, tris, &nt), NPSOFF_OK);
    assert_int_equal(nt, 3);
    for (size_t t = 0; t < nt; t++)
        assert_true(tri_area(CW[tris[t][0]], CW[tris[t][1]], CW[tris[t][2]], UP) > 0);
    uint32_t ring[5] = {4, 3, 2, 1, 0};
    check_triangulation(CW, 5, ring, 5, UP, (const uint32_t(*)[3])tris, nt);
}

static void test_spiral_degenerate(void **state) {
    (void)state;
    uint32_t tris[8][3];
    size_t nt;
    /* A duplicated corner and a corner in the middle of an edge are dropped. */
    static const double DUP[6][3] = {{0, 0, 0}, {0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0}};
    assert_int_equal(shatter_spiral(DUP, 6, UP, tris, &nt), NPSOFF_OK);
    assert_int_equal(nt, 2);
    double area = 0;
    for (size_t t = 0; t < nt; t++) {
        double a = tri_area(DUP[tris[t][0]], DUP[tris[t][1]], DUP[tris[t][2]], UP);
        assert_true(a > 0);
        area += a;
        for (int c = 0; c < 3; c++)
            assert_true(tris[t][c] != 2);
    }
    assert_close(area, 4, 1e-15);
    /* A zero-width spike (out along an edge and back) is dropped too. */
    static const double SPIKE[5][3] = {{0, 0, 0}, {3, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0}};
    assert_int_equal(shatter_spiral(SPIKE, 5, UP, tris, &nt), NPSOFF_OK);
    assert_int_equal(nt, 2);
    for (size_t t = 0; t < nt; t++)
        for (int c = 0; c < 3; c++)
            assert_true(tris[t][c] != 1);
    /* Nothing left: every corner on one line, or all in one place. */
    static const double FLAT[4][3] = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}};
    assert_int_equal(shatter_spiral(FLAT, 4, UP, tris, &nt), NPSOFF_OK);
    assert_int_equal(nt, 0);
    static const double POINT[3][3] = {{1, 1, 1}, {1, 1, 1}, {1, 1, 1}};
    assert_int_equal(shatter_spiral(POINT, 3, UP, tris, &nt), NPSOFF_OK);
    assert_int_equal(nt, 0);
}

static void test_spiral_rejects(void **state) {
    (void)state;
    uint32_t tris[8][3];
    size_t nt = 5;
    static const double L[6][3] = {{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {1, 1, 0}, {1, 2, 0}, {0, 2, 0}};
    assert_int_equal(shatter_spiral(L, 6, UP, tris, &nt), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(nt, 0);
    /* A pentagram turns left at every corner, but winds round twice. */
    double star[5][3];
    for (int i = 0; i < 5; i++) {
        star[i][0] = cos(4 * PI * i / 5), star[i][1] = sin(4 * PI * i / 5), star[i][2] = 0;
    }
    assert_int_equal(shatter_spiral((const double(*)[3])star, 5, UP, tris, &nt), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(shatter_spiral(SQUARE, 2, UP, tris, &nt), NPSOFF_ERR_ARGUMENT);
    static const double BAD[3][3] = {{0, 0, 0}, {1, 0, NAN}, {0, 1, 0}};
    assert_int_equal(shatter_spiral(BAD, 3, UP, tris, &nt), NPSOFF_ERR_ARGUMENT);
}

/* The search's budget: with none left the plain spiral is kept, which on a regular octagon ends
 * on a square cut into congruent halves.  The search needs 10 cuts (the first round, both ways
 * to cut the square, then a different fourth cut and the rest); with 9 it runs out four levels
 * deep, takes every cut back and gives the plain spiral too. */
static void test_spiral_budget(void **state) {
    (void)state;
    double xy[8][2], pts[8][3], normal[3];
    uint32_t plain[6][3], late[6][3], full[6][3];
    size_t nt;
    regular(8, xy);
    embed(&IDENTITY, (const double(*)[2])xy, 8, pts, normal);
    const double(*p)[3] = (const double(*)[3])pts;
    assert_int_equal(shatter_spiral_search(p, 8, normal, 0, plain, &nt), NPSOFF_OK);
    check_triangulation(p, 8, NULL, 8, normal, (const uint32_t(*)[3])plain, nt);
    assert_int_equal(congruent_neighbours(p, (const uint32_t(*)[3])plain, nt), 1);
    static const uint32_t PLAIN[6][3] = {{0, 1, 2}, {2, 3, 4}, {4, 5, 6}, {6, 7, 0}, {0, 2, 4}, {6, 0, 4}};
    assert_memory_equal(plain, PLAIN, sizeof PLAIN);
    assert_int_equal(shatter_spiral_search(p, 8, normal, 9, late, &nt), NPSOFF_OK);
    assert_memory_equal(late, PLAIN, sizeof PLAIN);
    assert_int_equal(shatter_spiral_search(p, 8, normal, 10, full, &nt), NPSOFF_OK);
    assert_int_equal(congruent_neighbours(p, (const uint32_t(*)[3])full, nt), 0);
    static const uint32_t FULL[6][3] = {{0, 1, 2}, {2, 3, 4}, {4, 5, 6}, {7, 0, 2}, {2, 4, 6}, {7, 2, 6}};
    assert_memory_equal(full, FULL, sizeof FULL);
    assert_int_equal(shatter_spiral(p, 8, normal, late, &nt), NPSOFF_OK);
    assert_memory_equal(late, full, sizeof full);
}

/* ---- convex parts ---- */

/* Checks a split: at least 1 and at most 2r + 1 parts, each convex about the normal (no corner
 * turning right, at least three turning left), made of input corners, their areas adding up to
 * the polygon's.  check_cover tests that they tile it. */
static size_t split_checked(const double (*pts)[3], size_t n, const double normal[3], size_t reflex,
                            bool pass_normal) {
    uint32_t corners[3 * MAXN], sizes[MAXN];
    size_t np = 0;
    assert_int_equal(shatter_convex_split(pts, n, pass_normal ? normal : NULL, corners, sizes, &np),
                     NPSOFF_OK);
    assert_true(np >= 1 && np <= 2 * reflex + 1);
    double total = 0;
    size_t first = 0;
    for (size_t k = 0; k < np; k++) {
        uint32_t m = sizes[k];
        assert_true(m >= 3);
        double part[MAXN][3];
        for (uint32_t i = 0; i < m; i++) {
            assert_true(corners[first + i] < n);
            memcpy(part[i], pts[corners[first + i]], sizeof part[i]);
        }
        /* Convex: no corner turns right; a straight one (a comb's gap bottoms) may stay. */
        int turning = 0;
        for (uint32_t i = 0; i < m; i++) {
            double a = tri_area(part[i], part[(i + 1) % m], part[(i + 2) % m], normal);
            double l = dist(part[i], part[(i + 1) % m]) * dist(part[(i + 1) % m], part[(i + 2) % m]);
            assert_true(a >= -1e-12 * l);
            turning += a > 1e-12 * l;
        }
        assert_true(turning >= 3);
        double a = poly_area((const double(*)[3])part, m, normal);
        assert_true(a > 0);
        total += a;
        first += m;
    }
    assert_rel(total, fabs(poly_area(pts, n, normal)), 1e-12);
    return np;
}

/* Point-in-polygon for plane polygons (z = 0). */
static bool inside2(const double (*p)[3], size_t n, double x, double y) {
    bool in = false;
    for (size_t i = 0, j = n - 1; i < n; j = i++)
        if ((p[i][1] > y) != (p[j][1] > y) &&
            x < p[j][0] + (y - p[j][1]) / (p[i][1] - p[j][1]) * (p[i][0] - p[j][0]))
            in = !in;
    return in;
}

/* Every sample point inside the plane polygon lies in exactly one part, every outside one in none. */
static void check_cover(const double (*pts)[3], size_t n) {
    uint32_t corners[3 * MAXN], sizes[MAXN];
    size_t np = 0;
    assert_int_equal(shatter_convex_split(pts, n, UP, corners, sizes, &np), NPSOFF_OK);
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (size_t i = 0; i < n; i++)
        for (int k = 0; k < 2; k++)
            lo[k] = fmin(lo[k], pts[i][k]), hi[k] = fmax(hi[k], pts[i][k]);
    rng_state = 99;
    for (int s = 0; s < 2000; s++) {
        double x = lo[0] + (hi[0] - lo[0]) * rnd(), y = lo[1] + (hi[1] - lo[1]) * rnd();
        int in = 0;
        size_t first = 0;
        for (size_t k = 0; k < np; first += sizes[k++]) {
            double part[MAXN][3];
            for (uint32_t i = 0; i < sizes[k]; i++)
                memcpy(part[i], pts[corners[first + i]], sizeof part[i]);
            in += inside2((const double(*)[3])part, sizes[k], x, y);
        }
        assert_int_equal(in, inside2(pts, n, x, y) ? 1 : 0);
    }
}

static void test_split_concave(void **state) {
    (void)state;
    static const double L[6][3] = {{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {1, 1, 0}, {1, 2, 0}, {0, 2, 0}};
    assert_int_equal(split_checked(L, 6, UP, 1, true), 2);
    check_cover(L, 6);
    /* A five-pointed star: five reflex corners. */
    double star[10][3];
    for (int i = 0; i < 10; i++) {
        double r = i % 2 ? 0.4 : 1, a = PI * i / 5;
        star[i][0] = r * cos(a), star[i][1] = r * sin(a), star[i][2] = 0;
    }
    size_t np = split_checked((const double(*)[3])star, 10, UP, 5, true);
    assert_int_equal(np, 5); /* a tip, three quadrangles and a tip, all about corner 1 */
    check_cover((const double(*)[3])star, 10);
    /* A comb of four teeth: six reflex corners at the bottoms of the gaps. */
    static const double COMB[16][3] = {{0, 0, 0}, {7, 0, 0}, {7, 3, 0}, {6, 3, 0}, {6, 1, 0}, {5, 1, 0},
                                       {5, 3, 0}, {4, 3, 0}, {4, 1, 0}, {3, 1, 0}, {3, 3, 0}, {2, 3, 0},
                                       {2, 1, 0}, {1, 1, 0}, {1, 3, 0}, {0, 3, 0}};
    np = split_checked(COMB, 16, UP, 6, true);
    assert_int_equal(np, 5); /* four teeth and the back */
    check_cover(COMB, 16);
    /* A convex polygon is one part, itself; corners clockwise come out reversed. */
    uint32_t corners[12], sizes[4];
    assert_int_equal(shatter_convex_split(SQUARE, 4, UP, corners, sizes, &np), NPSOFF_OK);
    assert_int_equal(np, 1);
    assert_int_equal(sizes[0], 4);
    static const double CW[4][3] = {{0, 0, 0}, {0, 1, 0}, {1, 1, 0}, {1, 0, 0}};
    assert_int_equal(shatter_convex_split(CW, 4, UP, corners, sizes, &np), NPSOFF_OK);
    assert_int_equal(np, 1);
    assert_true(tri_area(CW[corners[0]], CW[corners[1]], CW[corners[2]], UP) > 0);
}

static void test_split_in_space(void **state) {
    (void)state;
    /* The comb and the star turned and moved, with and without their normals. */
    rng_state = 31337;
    double xy[16][2], pts[16][3], normal[3];
    static const double COMB[16][2] = {{0, 0}, {7, 0}, {7, 3}, {6, 3}, {6, 1}, {5, 1}, {5, 3}, {4, 3},
                                       {4, 1}, {3, 1}, {3, 3}, {2, 3}, {2, 1}, {1, 1}, {1, 3}, {0, 3}};
    for (int rep = 0; rep < 20; rep++) {
        place p = random_place();
        embed(&p, COMB, 16, pts, normal);
        assert_int_equal(split_checked((const double(*)[3])pts, 16, normal, 6, true), 5);
        assert_int_equal(split_checked((const double(*)[3])pts, 16, normal, 6, false), 5);
        for (int i = 0; i < 10; i++) {
            double r = i % 2 ? 0.3 + 0.2 * rnd() : 1 + rnd(), a = PI * (i + 0.3 * rnd()) / 5;
            xy[i][0] = r * cos(a), xy[i][1] = r * sin(a);
        }
        embed(&p, (const double(*)[2])xy, 10, pts, normal);
        split_checked((const double(*)[3])pts, 10, normal, 5, true);
        split_checked((const double(*)[3])pts, 10, normal, 5, false);
    }
}

/* Random star-shaped polygons (concave; simple because the corners are at increasing angles
 * round the origin, none more than pi apart, at random radii), stretched, sheared and put in
 * random places, with and without their normals: valid parts, and shards that cover them. */
static void test_split_random_simple(void **state) {
    (void)state;
    rng_state = 8086;
    double xy[MAXN][2], pts[MAXN][3], normal[3];
    for (int rep = 0; rep < 300; rep++) {
        size_t n = 5 + (size_t)(rnd() * (MAXN - 4));
        double sx = 0.5 + 1.5 * rnd(), sy = 0.5 + 1.5 * rnd(), sh = rnd() - 0.5;
        for (size_t i = 0; i < n; i++) {
            double r = 0.3 + 1.2 * rnd(), a = 2 * PI * ((double)i + 0.9 * rnd()) / (double)n;
            double x = r * cos(a), y = r * sin(a);
            xy[i][0] = sx * x + sh * y, xy[i][1] = sy * y;
        }
        place p = random_place();
        embed(&p, (const double(*)[2])xy, n, pts, normal);
        const double(*q)[3] = (const double(*)[3])pts;
        size_t reflex = 0;
        for (size_t i = 0; i < n; i++)
            reflex += tri_area(q[i], q[(i + 1) % n], q[(i + 2) % n], normal) < 0;
        split_checked(q, n, normal, reflex, true);
        split_checked(q, n, normal, reflex, false);
        shatter_def def = shatter_default_def();
        def.max_edge = rep % 2 ? INFINITY : 0.4;
        def.blast.magnitude = 1000;
        for (int k = 0; k < 3; k++)
            def.blast.origin[k] = p.t[k] + normal[k];
        shatter_shard *s;
        size_t count;
        assert_int_equal(shatter_polygon(q, n, rep % 3 ? normal : NULL, &def, &s, &count), NPSOFF_OK);
        double area = 0, mass = 0;
        for (size_t i = 0; i < count; i++) {
            assert_true(tri_area(s[i].p[0], s[i].p[1], s[i].p[2], normal) > 0);
            assert_true(longest((const double(*)[3])s[i].p) <= def.max_edge);
            area += s[i].area, mass += s[i].mass;
        }
        if (rep % 2) assert_int_equal(count, n - 2); /* no corner is straight */
        assert_rel(area, poly_area(q, n, normal), 1e-12);
        assert_rel(mass, def.mass, 1e-13);
        /* Mass by area, and so the same speed per unit pressure for all: v = P tau / sigma. */
        for (size_t i = 0; i < count; i++) {
            assert_rel(s[i].mass, def.mass * s[i].area / area, 1e-12);
            double speed = sqrt(dot(s[i].velocity, s[i].velocity));
            assert_rel(speed, s[i].pressure * def.duration * area / def.mass, 1e-12);
            assert_true(s[i].pressure > 0);
        }
        common_free(s);
    }
}

static void test_split_rejects(void **state) {
    (void)state;
    uint32_t corners[12], sizes[4];
    size_t np = 3;
    /* A bow tie crosses itself; so does a polygon with an edge through another. */
    static const double BOW[4][3] = {{0, 0, 0}, {1, 1, 0}, {1, 0, 0}, {0, 1, 0}};
    assert_int_equal(shatter_convex_split(BOW, 4, NULL, corners, sizes, &np), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(np, 0);
    static const double BOW6[6][3] = {{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {1, -1, 0}, {0.5, 3, 0}, {0, 2, 0}};
    uint32_t c6[12], s6[4];
    assert_int_equal(shatter_convex_split(BOW6, 6, UP, c6, s6, &np), NPSOFF_ERR_ARGUMENT);
    /* Touching itself: a corner on another edge. */
    static const double TOUCH[6][3] = {{0, 0, 0}, {4, 0, 0}, {4, 2, 0}, {2, 0, 0}, {1, 2, 0}, {0, 2, 0}};
    assert_int_equal(shatter_convex_split(TOUCH, 6, UP, c6, s6, &np), NPSOFF_ERR_ARGUMENT);
    static const double FLAT[4][3] = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}};
    assert_int_equal(shatter_convex_split(FLAT, 4, UP, corners, sizes, &np), NPSOFF_OK);
    assert_int_equal(np, 0);
}

/* ---- refinement ---- */

static double longest(const double t[3][3]) {
    return fmax(dist(t[0], t[1]), fmax(dist(t[1], t[2]), dist(t[2], t[0])));
}

static double smallest_angle(const double t[3][3]) {
    double best = PI;
    for (int k = 0; k < 3; k++) {
        double a[3], b[3];
        sub(t[(k + 1) % 3], t[k], a);
        sub(t[(k + 2) % 3], t[k], b);
        best = fmin(best, acos(dot(a, b) / sqrt(dot(a, a) * dot(b, b))));
    }
    return best;
}

static void test_refine_counts(void **state) {
    (void)state;
    /* A right isosceles triangle halves into two like it, legs shrinking by sqrt 2: with legs 1
     * and pieces no longer than 1/4 that is five halvings, 32 pieces of area 1/64. */
    static const double RT[3][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    shatter_tris list = {NULL, 0, 0};
    assert_int_equal(shatter_refine(RT, 0.25, &list), NPSOFF_OK);
    assert_int_equal(list.count, 32);
    double total = 0;
    for (size_t i = 0; i < list.count; i++) {
        double a = tri_area(list.t[i][0], list.t[i][1], list.t[i][2], UP);
        assert_close(a, 1.0 / 64, 1e-17);
        total += a;
        assert_true(longest((const double(*)[3])list.t[i]) <= 0.25);
    }
    assert_close(total, 0.5, 1e-15);
    shatter_tris_release(&list);
    assert_null(list.t);

    struct {
        double max;
        size_t count;
    } cases[] = {{INFINITY, 1}, {2, 1},   {sqrt(2), 1}, {1.01, 2}, {1, 2},
                 {0.99, 4},     {0.5, 8}, {0.36, 16},   {0.3, 32}};
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        assert_int_equal(shatter_refine(RT, cases[c].max, &list), NPSOFF_OK);
        assert_int_equal(list.count, cases[c].count);
        shatter_tris_release(&list);
    }
    /* Whole: the same triangle, bit for bit. */
    assert_int_equal(shatter_refine(RT, INFINITY, &list), NPSOFF_OK);
    assert_memory_equal(list.t[0], RT, sizeof RT);
    shatter_tris_release(&list);
}

static void test_refine_bounds(void **state) {
    (void)state;
    rng_state = 4242;
    for (int rep = 0; rep < 200; rep++) {
        double t[3][3], normal[3];
        for (int c = 0; c < 3; c++)
            for (int k = 0; k < 3; k++)
                t[c][k] = rnd() * 4 - 2;
        double e1[3], e2[3];
        sub(t[1], t[0], e1);
        sub(t[2], t[0], e2);
        cross(e1, e2, normal);
        double area = 0.5 * sqrt(dot(normal, normal)), max_edge = 0.05 + rnd();
        shatter_tris list = {NULL, 0, 0};
        assert_int_equal(shatter_refine((const double(*)[3])t, max_edge, &list), NPSOFF_OK);
        double total = 0, angle = smallest_angle((const double(*)[3])t);
        for (size_t i = 0; i < list.count; i++) {
            double a = tri_area(list.t[i][0], list.t[i][1], list.t[i][2], normal);
            assert_true(a > 0); /* the triangle's own winding */
            total += a;
            assert_true(longest((const double(*)[3])list.t[i]) <= max_edge);
            assert_true(smallest_angle((const double(*)[3])list.t[i]) >= angle / 2 - 1e-12);
        }
        assert_rel(total, area, 1e-12);
        /* Deterministic, and appending to a list keeps what was there. */
        shatter_tris again = {NULL, 0, 0};
        assert_int_equal(shatter_refine((const double(*)[3])t, INFINITY, &again), NPSOFF_OK);
        assert_int_equal(shatter_refine((const double(*)[3])t, max_edge, &again), NPSOFF_OK);
        assert_int_equal(again.count, list.count + 1);
        assert_memory_equal(again.t + 1, list.t, list.count * sizeof *list.t);
        shatter_tris_release(&again);
        shatter_tris_release(&list);
    }
}

static void test_refine_errors(void **state) {
    (void)state;
    static const double RT[3][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    shatter_tris list = {NULL, 0, 0};
    assert_int_equal(shatter_refine(RT, INFINITY, &list), NPSOFF_OK);
    assert_int_equal(shatter_refine(RT, 0, &list), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(shatter_refine(RT, -1, &list), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(shatter_refine(RT, NAN, &list), NPSOFF_ERR_ARGUMENT);
    static const double BAD[3][3] = {{0, 0, 0}, {INFINITY, 0, 0}, {0, 1, 0}};
    assert_int_equal(shatter_refine(BAD, 1, &list), NPSOFF_ERR_ARGUMENT);
    /* 2^17 pieces would be needed: refused, and the list is as it was. */
    assert_int_equal(shatter_refine(RT, 1.0 / 256, &list), NPSOFF_ERR_LIMIT);
    assert_int_equal(list.count, 1);
    assert_memory_equal(list.t[0], RT, sizeof RT);
    /* 2^16 is the most. */
    assert_int_equal(shatter_refine(RT, sqrt(2) / 256, &list), NPSOFF_OK);
    assert_int_equal(list.count, 1 + SHATTER_MAX_SHARDS);
    shatter_tris_release(&list);
}

/* ---- shards ---- */

static void test_shards_square(void **state) {
    (void)state;
    /* A 2 m square of 2 kg, a 1000 N blast 1 m in front of its middle, for 0.1 s. */
    static const double SQ[4][3] = {{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0}};
    shatter_def def = shatter_default_def();
    def.blast = blast_at(1, 1, 1, 1000);
    def.mass = 2;
    def.max_edge = INFINITY;
    shatter_shard *s;
    size_t n;
    assert_int_equal(shatter_polygon(SQ, 4, UP, &def, &s, &n), NPSOFF_OK);
    assert_int_equal(n, 2);
    for (size_t i = 0; i < n; i++) {
        assert_close(s[i].area, 2, 1e-15);
        assert_close(s[i].mass, 1, 1e-15);
        assert_close(s[i].normal[2], 1, 0);
        /* The diagonal passes under the blast: both shards are 1 m from it. */
        assert_close(s[i].pressure, 1000, 1e-12);
        assert_close(s[i].force[2], -2000, 1e-9);
        assert_close(s[i].impulse[2], -200, 1e-10);
        assert_close(s[i].velocity[2], -200, 1e-10);
        assert_close(s[i].velocity[0], 0, 0);
        for (int k = 0; k < 3; k++)
            assert_close(s[i].centroid[k], (s[i].p[0][k] + s[i].p[1][k] + s[i].p[2][k]) / 3, 1e-15);
    }
    common_free(s);

    /* Pieces no longer than 1 m: each half is halved three times, 16 shards of 0.25 m^2. */
    def.max_edge = 1;
    assert_int_equal(shatter_polygon(SQ, 4, UP, &def, &s, &n), NPSOFF_OK);
    assert_int_equal(n, 16);
    double mass = 0, area = 0, best = 0;
    for (size_t i = 0; i < n; i++) {
        assert_close(s[i].area, 0.25, 1e-15);
        assert_close(s[i].mass, 0.125, 1e-15);
        assert_true(longest((const double(*)[3])s[i].p) <= 1);
        assert_true(s[i].pressure <= 1000 * (1 + 1e-12));
        best = fmax(best, s[i].pressure);
        /* v = P tau / (areal density): the same for all at the same pressure. */
        assert_rel(-s[i].velocity[2], s[i].pressure * 0.1 / 0.5, 1e-12);
        mass += s[i].mass, area += s[i].area;
    }
    assert_close(best, 1000, 1e-9); /* the shards under the blast */
    assert_close(mass, 2, 1e-15);
    assert_close(area, 4, 1e-15);
    common_free(s);
}

static void test_shards_concave(void **state) {
    (void)state;
    rng_state = 555;
    static const double COMB[16][2] = {{0, 0}, {7, 0}, {7, 3}, {6, 3}, {6, 1}, {5, 1}, {5, 3}, {4, 3},
                                       {4, 1}, {3, 1}, {3, 3}, {2, 3}, {2, 1}, {1, 1}, {1, 3}, {0, 3}};
    double pts[16][3], normal[3];
    place p = random_place();
    embed(&p, COMB, 16, pts, normal);
    shatter_def def = shatter_default_def();
    for (int k = 0; k < 3; k++)
        def.blast.origin[k] = pts[0][k] + 2 * normal[k];
    def.blast.magnitude = 5e4;
    def.mass = 30;
    def.max_edge = INFINITY;
    shatter_shard *s;
    size_t n;
    /* Unrefined, each convex part gives its corners less 2 shards, straight corners (the back's
     * four gap bottoms between the outer two) not counted: the teeth 2 each, the back 2. */
    assert_int_equal(shatter_polygon((const double(*)[3])pts, 16, normal, &def, &s, &n), NPSOFF_OK);
    assert_int_equal(n, 10);
    double area = 0, mass = 0;
    for (size_t i = 0; i < n; i++) {
        assert_true(tri_area(s[i].p[0], s[i].p[1], s[i].p[2], normal) > 0);
        assert_close(dot(s[i].normal, normal), 1, 1e-12);
        /* The blast is in front: every shard is pushed back, against the normal. */
        assert_true(dot(s[i].velocity, normal) < 0);
        area += s[i].area, mass += s[i].mass;
    }
    assert_rel(area, 15, 1e-12);
    assert_rel(mass, 30, 1e-14);
    common_free(s);
    def.max_edge = 0.5;
    assert_int_equal(shatter_polygon((const double(*)[3])pts, 16, NULL, &def, &s, &n), NPSOFF_OK);
    area = 0;
    for (size_t i = 0; i < n; i++) {
        assert_true(longest((const double(*)[3])s[i].p) <= 0.5);
        assert_true(tri_area(s[i].p[0], s[i].p[1], s[i].p[2], normal) > 0);
        area += s[i].area;
    }
    assert_true(n > 10 * 4);
    assert_rel(area, 15, 1e-12);
    common_free(s);
}

static void test_shards_errors(void **state) {
    (void)state;
    shatter_shard *s = (shatter_shard *)&s;
    size_t n = 7;
    shatter_def def = shatter_default_def();
    def.mass = 0;
    assert_int_equal(shatter_polygon(SQUARE, 4, UP, &def, &s, &n), NPSOFF_ERR_ARGUMENT);
    assert_null(s);
    assert_int_equal(n, 0);
    def = shatter_default_def();
    def.duration = -1;
    assert_int_equal(shatter_polygon(SQUARE, 4, UP, &def, &s, &n), NPSOFF_ERR_ARGUMENT);
    def = shatter_default_def();
    def.max_edge = 0;
    assert_int_equal(shatter_polygon(SQUARE, 4, UP, &def, &s, &n), NPSOFF_ERR_ARGUMENT);
    def = shatter_default_def();
    def.blast.min_distance = -1;
    assert_int_equal(shatter_polygon(SQUARE, 4, UP, &def, &s, &n), NPSOFF_ERR_ARGUMENT);
    def = shatter_default_def();
    def.max_edge = 1e-3; /* one triangle would need more than SHATTER_MAX_SHARDS */
    assert_int_equal(shatter_polygon(SQUARE, 4, UP, &def, &s, &n), NPSOFF_ERR_LIMIT);
    assert_null(s);
    /* Each half of the square needs exactly SHATTER_MAX_SHARDS: allowed, but not both. */
    def.max_edge = sqrt(2) / 256;
    assert_int_equal(shatter_polygon(SQUARE, 4, UP, &def, &s, &n), NPSOFF_ERR_LIMIT);
    assert_null(s);
    assert_int_equal(n, 0);
    static const double HALF[3][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    assert_int_equal(shatter_polygon(HALF, 3, UP, &def, &s, &n), NPSOFF_OK);
    assert_int_equal(n, SHATTER_MAX_SHARDS);
    common_free(s);
    static const double BOW6[6][3] = {{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {1, -1, 0}, {0.5, 3, 0}, {0, 2, 0}};
    def = shatter_default_def();
    assert_int_equal(shatter_polygon(BOW6, 6, UP, &def, &s, &n), NPSOFF_ERR_ARGUMENT);
    /* No area: no shards, and nothing to free. */
    static const double FLAT[4][3] = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}};
    assert_int_equal(shatter_polygon(FLAT, 4, UP, &def, &s, &n), NPSOFF_OK);
    assert_null(s);
    assert_int_equal(n, 0);
}

/* ---- out of memory ---- */

/* Refuses the allocation numbered `at` (from 0) and every later one, counting from now;
 * the others come from cmocka's checked allocator. */
static void arm_failure(long at) {
    tu_oom_begin(true);
    tu_oom_refuse_from((unsigned long)at + 1);
}

/* Fails the first, second, ... allocation until a run needs no more: each failure must come
 * back as NPSOFF_ERR_NOMEM with nothing leaked (cmocka checks) and nothing returned. */
static void test_out_of_memory(void **state) {
    static const double COMB[16][3] = {{0, 0, 0}, {7, 0, 0}, {7, 3, 0}, {6, 3, 0}, {6, 1, 0}, {5, 1, 0},
                                       {5, 3, 0}, {4, 3, 0}, {4, 1, 0}, {3, 1, 0}, {3, 3, 0}, {2, 3, 0},
                                       {2, 1, 0}, {1, 1, 0}, {1, 3, 0}, {0, 3, 0}};
    shatter_def def = shatter_default_def();
    def.blast = blast_at(1, 1, 1, 100);
    def.max_edge = 0.3; /* enough pieces that the list grows several times */
    long at = 0;
    for (;; at++) {
        arm_failure(at);
        shatter_shard *s = (shatter_shard *)&s;
        size_t n = 5;
        npsoff_status st = shatter_polygon(COMB, 16, UP, &def, &s, &n);
        if (st == NPSOFF_OK) {
            assert_true(n > 100);
            common_free(s);
            break;
        }
        assert_int_equal(st, NPSOFF_ERR_NOMEM);
        assert_null(s);
        assert_int_equal(n, 0);
        assert_true(at < 10000);
    }
    assert_true(at > 20);
    /* The pieces on their own. */
    uint32_t corners[48], sizes[16], tris[16][3];
    size_t np;
    arm_failure(0);
    assert_int_equal(shatter_convex_split(COMB, 16, UP, corners, sizes, &np), NPSOFF_ERR_NOMEM);
    arm_failure(1);
    assert_int_equal(shatter_convex_split(COMB, 16, UP, corners, sizes, &np), NPSOFF_ERR_NOMEM);
    arm_failure(0);
    assert_int_equal(shatter_spiral(SQUARE, 4, UP, tris, &np), NPSOFF_ERR_NOMEM);
    arm_failure(1);
    assert_int_equal(shatter_spiral(SQUARE, 4, UP, tris, &np), NPSOFF_ERR_NOMEM);
    static const double RT[3][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    shatter_tris list = {NULL, 0, 0};
    arm_failure(0);
    assert_int_equal(shatter_refine(RT, 0.1, &list), NPSOFF_ERR_NOMEM);
    assert_int_equal(list.count, 0);
    arm_failure(1); /* the first block holds 16; the growth to 32 fails */
    assert_int_equal(shatter_refine(RT, 0.1, &list), NPSOFF_ERR_NOMEM);
    assert_int_equal(list.count, 0);
    testutil_cmocka_alloc(state);
    shatter_tris_release(&list);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pressure_inverse_square),
        cmocka_unit_test(test_pressure_nearest_point),
        cmocka_unit_test(test_pressure_facing),
        cmocka_unit_test(test_pressure_clamp_and_errors),
        cmocka_unit_test(test_pressure_bounds),
        cmocka_unit_test(test_pressure_saturates),
        cmocka_unit_test(test_classify),
        cmocka_unit_test(test_spiral_random_convex),
        cmocka_unit_test(test_spiral_regular),
        cmocka_unit_test(test_spiral_order),
        cmocka_unit_test(test_spiral_quadrangles),
        cmocka_unit_test(test_spiral_winding),
        cmocka_unit_test(test_spiral_degenerate),
        cmocka_unit_test(test_spiral_rejects),
        cmocka_unit_test(test_spiral_budget),
        cmocka_unit_test(test_split_concave),
        cmocka_unit_test(test_split_in_space),
        cmocka_unit_test(test_split_random_simple),
        cmocka_unit_test(test_split_rejects),
        cmocka_unit_test(test_refine_counts),
        cmocka_unit_test(test_refine_bounds),
        cmocka_unit_test(test_refine_errors),
        cmocka_unit_test(test_shards_square),
        cmocka_unit_test(test_shards_concave),
        cmocka_unit_test(test_shards_errors),
        cmocka_unit_test_teardown(test_out_of_memory, testutil_cmocka_alloc),
    };
    return cmocka_run_group_tests(tests, testutil_cmocka_alloc, testutil_libc_alloc);
}
