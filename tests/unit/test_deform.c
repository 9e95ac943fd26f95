/* test_deform.c - deforming forces in the runtime (runtime/deform.c, docs/deforming.md): one
 * explosion at three distances breaks, bends and only pushes; n - 2 shards per convex n-gon;
 * the mass, centre of mass, inertia and momentum after breaking; shards falling under gravity
 * and drag against the closed forms; the bent point against the damped oscillator; deforming
 * local forces firing, burning and re-firing; a step that allocates nothing; two runs bit for
 * bit the same; out of memory at every allocation an explosion makes; and the triangles a
 * renderer draws (npsoff_object_triangles). */
#include "testutil.h"

#include <float.h>
#include <math.h>
#include <stdbool.h>
#include <stdlib.h>

#include "npsoff/compiler.h"
#include "npsoff/ir.h"
#include "npsoff/runtime.h"

#define PI 3.14159265358979323846
#define G0 9.80665
/* A face of the shell cube below: its area share of a skin that is 0.999 of the 6 kg. */
#define FACE (0.999 * 6 / 6)

/* ---- helpers ---- */

static void near(double got, double want, double tol, const char *what) {
    if (!(fabs(got - want) <= tol))
        fail_msg("%s: got %.17g, want %.17g (tolerance %.3g)", what, got, want, tol);
}

static npsoff_ir *compile(const char *text) {
    npsoff_diags *sink = npsoff_diags_new(0);
    npsoff_ir *ir = NULL;
    npsoff_status st = npsoff_compile_buffer("t.off", text, strlen(text), NULL, sink, &ir);
    if (st != NPSOFF_OK) {
        char buf[4096];
        render_all(sink, buf, sizeof buf);
        fail_msg("compile failed (%d):\n%s", (int)st, buf);
    }
    npsoff_diags_free(sink);
    return ir;
}

/* A cube of side 2 centred on the origin, 6 kg, with the inertia of its six faces as thin
 * plates (20/3 kg m^2 about each axis): a body whose tensor is its skin's, so its skin is
 * 0.999 of its mass (docs/deforming.md 5.3) and each face FACE kg.  Only the +X face, last, has thresholds
 * (break 100, bend 10 N/m^2); `extra` goes into defphysics, `blocks` after it. */
static char *cube_text(const char *extra, const char *blocks) {
    static const char fmt[] =
        UNITS "defphysics\n"
              "    mass_amount 6.0\n"
              "    mass_center 0 0 0\n"
              "    inertia 6.666666666666667 6.666666666666667 6.666666666666667 0 0 0\n"
              "%s"
              "defend\n"
              "%s"
              "defpoly -1 0 0 4  -1 -1 -1  -1 -1 1  -1 1 1  -1 1 -1\n"
              "defpoly 0 -1 0 4  -1 -1 -1  1 -1 -1  1 -1 1  -1 -1 1\n"
              "defpoly 0 1 0 4  -1 1 -1  -1 1 1  1 1 1  1 1 -1\n"
              "defpoly 0 0 -1 4  -1 -1 -1  -1 1 -1  1 1 -1  1 -1 -1\n"
              "defpoly 0 0 1 4  -1 -1 1  1 -1 1  1 1 1  -1 1 1\n"
              "setthreshold break 100 bend 10\n"
              "defpoly 1 0 0 4  1 -1 -1  1 1 -1  1 1 1  1 -1 1\n";
    size_t n = sizeof fmt + strlen(extra) + strlen(blocks) + 1;
    char *t = malloc(n);
    assert_non_null(t);
    snprintf(t, n, fmt, extra, blocks);
    return t;
}

static npsoff_ir *cube(const char *extra) {
    char *t = cube_text(extra, "");
    npsoff_ir *ir = compile(t);
    free(t);
    return ir;
}

/* An environment with no refinement of shards (n - 2 per n-gon) and one thread. */
static npsoff_env *env_new(npsoff_integrator integrator) {
    npsoff_env_def d = npsoff_env_default_def();
    d.integrator = integrator;
    d.threads = 1;
    d.shard_max_edge = INFINITY;
    npsoff_env *env = NULL;
    assert_int_equal(npsoff_env_create(&d, &env), NPSOFF_OK);
    return env;
}

static npsoff_object_id add_ir(npsoff_env *env, npsoff_ir *ir) {
    npsoff_object_id id;
    assert_int_equal(npsoff_env_add_ir(env, ir, 0, &id), NPSOFF_OK);
    return id;
}

static void add_gravity(npsoff_env *env) {
    npsoff_global_def g = npsoff_global_default_def();
    assert_int_equal(npsoff_env_add_global(env, &g, NULL), NPSOFF_OK);
}

static npsoff_explosion_report explode_at(npsoff_env *env, double x, double y, double z, double magnitude) {
    npsoff_explosion_def e = npsoff_explosion_default_def();
    e.origin[0] = x, e.origin[1] = y, e.origin[2] = z;
    e.magnitude = magnitude;
    npsoff_explosion_report r;
    assert_int_equal(npsoff_env_explode(env, &e, &r), NPSOFF_OK);
    return r;
}

static void expect_report(const npsoff_explosion_report *r, size_t objects, size_t broke, size_t bent,
                          size_t pushed, size_t shards_made, size_t shards_pushed) {
    assert_int_equal(r->objects, objects);
    assert_int_equal(r->broke, broke);
    assert_int_equal(r->bent, bent);
    assert_int_equal(r->pushed, pushed);
    assert_int_equal(r->refused, 0);
    assert_int_equal(r->shards_made, shards_made);
    assert_int_equal(r->shards_pushed, shards_pushed);
}

static void steps(npsoff_env *env, int n, double dt) {
    for (int i = 0; i < n; i++)
        assert_int_equal(npsoff_env_step(env, dt), NPSOFF_OK);
}

/* ---- thresholds ---- */

/* 1000 N at D metres in front of the +X face (centre) presses it with 1000 / D^2 N/m^2, face
 * on: D = 1 breaks it (1000 >= 100), D = 5 bends it (40), D = 20 only pushes it (2.5).  The
 * other five faces have no thresholds and are only pushed every time. */
static void test_three_distances(void **state) {
    (void)state;
    const double distance[3] = {1, 5, 20};
    for (int i = 0; i < 3; i++) {
        npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4);
        npsoff_object_id id = add_ir(env, cube(""));
        double v0[3];
        assert_int_equal(npsoff_object_get(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v0), NPSOFF_OK);
        npsoff_explosion_report r = explode_at(env, 1 + distance[i], 0, 0, 1000);
        npsoff_geometry g;
        assert_int_equal(npsoff_object_geometry(env, id, &g), NPSOFF_OK);
        assert_int_equal(g.npolygons, 6);
        assert_non_null(g.state);
        for (int p = 0; p < 5; p++)
            assert_int_equal(g.state[p], NPSOFF_POLYGON_INTACT);
        double mass;
        assert_int_equal(npsoff_object_mass(env, id, &mass), NPSOFF_OK);
        npsoff_deform_stats ds;
        npsoff_env_deform_stats_get(env, &ds);
        assert_int_equal(ds.explosions, 1);
        if (i == 0) {
            expect_report(&r, 1, 1, 0, 5, 2, 0);
            assert_int_equal(g.state[5], NPSOFF_POLYGON_BROKEN);
            assert_int_equal(g.nbroken, 1);
            assert_int_equal(g.nbends, 0);
            assert_int_equal(ds.shards, 2);
            near(mass, 6 - FACE, 1e-13, "mass after breaking");
        } else if (i == 1) {
            expect_report(&r, 1, 0, 1, 5, 0, 0);
            assert_int_equal(g.state[5], NPSOFF_POLYGON_BENT);
            assert_int_equal(g.nbends, 1);
            assert_int_equal(g.bend_of[5], 0);
            assert_int_equal(g.bends[0].polygon, 5);
            /* Struck at the face's centre, pushed inwards at 40 N/m^2 x 4 m^2 x 0.1 s / FACE kg. */
            near(g.bends[0].impact[0], 1, 0, "impact x");
            near(g.bends[0].impact[1], 0, 1e-15, "impact y");
            near(g.bends[0].impact[2], 0, 1e-15, "impact z");
            near(g.bends[0].velocity[0], -16 / FACE, 1e-12, "bend speed");
            assert_int_equal(ds.bends, 1);
            assert_int_equal(ds.shards, 0);
            near(mass, 6, 0, "a bend keeps the mass");
        } else {
            expect_report(&r, 1, 0, 0, 6, 0, 0);
            assert_int_equal(g.state[5], NPSOFF_POLYGON_INTACT);
            near(mass, 6, 0, "a push keeps the mass");
        }
        /* What did not break passes its impulse to the body: 1000 / d^2 x 4 m^2 x 0.1 s along -X
         * from the +X face (unless broken: its shards took it) and from the -X face, 2 m further;
         * the four side faces, pressed at their near edges, cancel. */
        double v1[3], d = distance[i], jx = -400 * ((i == 0 ? 0 : 1 / (d * d)) + 1 / ((d + 2) * (d + 2)));
        assert_int_equal(npsoff_object_get(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v1), NPSOFF_OK);
        near(v1[0], v0[0] + jx / mass, 1e-12, "the body's push");
        near(v1[1], v0[1], 1e-13, "no push across");
        near(v1[2], v0[2], 1e-13, "no push across");
        npsoff_env_destroy(env);
    }
}

/* The threshold exactly reached breaks (>=); a polygon already broken is not reached again;
 * a broken polygon's area no longer counts in the shares. */
static void test_threshold_edges(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4);
    npsoff_object_id id = add_ir(env, cube(""));
    npsoff_explosion_report first = explode_at(env, 1 + sqrt(10), 0, 0, 1000); /* 100, within rounding */
    assert_true(first.broke + first.bent == 1);
    npsoff_explosion_report r = explode_at(env, 2, 0, 0, 1000000);
    assert_int_equal(r.broke + r.bent + r.pushed, first.broke ? 5 : 6);
    npsoff_env_destroy(env);

    env = env_new(NPSOFF_INTEGRATOR_RK4);
    id = add_ir(env, cube(""));
    r = explode_at(env, 2, 0, 0, 100); /* exactly 100 N/m^2 at 1 m */
    expect_report(&r, 1, 1, 0, 5, 2, 0);
    r = explode_at(env, 2, 0, 0, 100);
    expect_report(&r, 1, 0, 0, 5, 0, 2); /* the face is gone; its shards are pushed */
    npsoff_geometry g;
    assert_int_equal(npsoff_object_geometry(env, id, &g), NPSOFF_OK);
    assert_int_equal(g.nbroken, 1);
    /* Asleep and frozen objects are not reached; objects without an IR have no polygons. */
    assert_int_equal(npsoff_object_suspend(env, id), NPSOFF_OK);
    r = explode_at(env, 2, 0, 0, 100);
    expect_report(&r, 0, 0, 0, 0, 0, 2);
    npsoff_object_def d = npsoff_object_default_def();
    assert_int_equal(npsoff_env_add_object(env, &d, NULL), NPSOFF_OK);
    r = explode_at(env, 2, 0, 0, 100);
    expect_report(&r, 0, 0, 0, 0, 0, 2);
    npsoff_env_destroy(env);
}

/* ---- shards ---- */

/* Its inertia is computed, the thin shell of its polygons: a body that is all skin. */
static const char polygons_off[] =
    UNITS "defphysics\n"
          "    mass_amount 4.0\n"
          "defend\n"
          "setthreshold break 0 bend 0\n"
          /* a triangle, a square, a regular hexagon and a regular octagon, far apart */
          "defpoly 0 0 1 3  0 0 0  1 0 0  0 1 0\n"
          "defpoly 0 0 1 4  10 0 0  11 0 0  11 1 0  10 1 0\n"
          "defpoly 0 0 1 6  21 0 0  20.5 0.8660254037844386 0  19.5 0.8660254037844386 0\n"
          "                 19 0 0  19.5 -0.8660254037844386 0  20.5 -0.8660254037844386 0\n"
          "defpoly 0 0 1 8  31 0 0  30.707106781186548 0.7071067811865476 0  30 1 0\n"
          "                 29.292893218813452 0.7071067811865476 0  29 0 0\n"
          "                 29.292893218813452 -0.7071067811865476 0  30 -1 0\n"
          "                 30.707106781186548 -0.7071067811865476 0\n";

static double shard_area_of(const npsoff_shard_view *v, size_t i) {
    const double *t = &v->triangles[9 * i];
    double a[3] = {t[3] - t[0], t[4] - t[1], t[5] - t[2]}, b[3] = {t[6] - t[0], t[7] - t[1], t[8] - t[2]};
    double c[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    return 0.5 * sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
}

/* n - 2 shards per convex n-gon; each polygon's shards carry its area share of the mass; the
 * masses the shards carry are what the object lost; every shard's stored area and normal are
 * its triangle's. */
static void test_shard_counts_and_mass(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4);
    npsoff_object_id id = add_ir(env, compile(polygons_off));
    /* Magnitude 0: every pressure is 0, which the thresholds of 0 still break. */
    npsoff_explosion_report r = explode_at(env, 0, 0, 5, 0);
    expect_report(&r, 1, 4, 0, 0, 1 + 2 + 4 + 6, 0);
    npsoff_shard_view v;
    assert_int_equal(npsoff_env_shards(env, &v), NPSOFF_OK);
    assert_int_equal(v.count, 13);
    const size_t expect[4] = {1, 2, 4, 6};
    const double areas[4] = {0.5, 1, 1.5 * sqrt(3), 2 * sqrt(2)};
    double total_area = areas[0] + areas[1] + areas[2] + areas[3];
    size_t count[4] = {0, 0, 0, 0};
    double mass[4] = {0, 0, 0, 0}, area[4] = {0, 0, 0, 0}, shard_mass = 0;
    for (size_t i = 0; i < v.count; i++) {
        assert_true(v.polygon[i] < 4);
        assert_true(v.object[i].index1 == id.index1 && v.object[i].generation == id.generation);
        count[v.polygon[i]]++;
        mass[v.polygon[i]] += v.mass[i];
        area[v.polygon[i]] += v.area[i];
        shard_mass += v.mass[i];
        near(v.area[i], shard_area_of(&v, i), 1e-14, "stored area");
        assert_true(v.area[i] > 0);
        near(v.normals[3 * i + 2], 1, 1e-15, "normal");
        /* Centroid = the mean of the corners. */
        near(v.px[i], (v.triangles[9 * i] + v.triangles[9 * i + 3] + v.triangles[9 * i + 6]) / 3, 1e-13,
             "centroid");
        /* No push at pressure 0: the shards are at rest, as the object was. */
        assert_true(v.vx[i] == 0 && v.vy[i] == 0 && v.vz[i] == 0);
    }
    for (int p = 0; p < 4; p++) {
        assert_int_equal(count[p], expect[p]);
        near(area[p], areas[p], 1e-12, "area kept");
        near(mass[p], 0.999 * 4 * areas[p] / total_area, 1e-12, "mass share");
    }
    double left;
    assert_int_equal(npsoff_object_mass(env, id, &left), NPSOFF_OK);
    /* Everything broke: the shards carry the skin, 0.999 of the mass, and the object keeps its
     * core, the rest: nothing is lost. */
    near(shard_mass, 0.999 * 4, 1e-12, "shards carry the skin");
    near(left, 4e-3, 1e-12, "the core");
    near(left + shard_mass, 4, 1e-14, "mass kept");
    npsoff_geometry g;
    assert_int_equal(npsoff_object_geometry(env, id, &g), NPSOFF_OK);
    assert_int_equal(g.nbroken, 4);
    npsoff_env_destroy(env);

    /* With a limit on the edge, every shard's longest edge is within it, the area is kept, and
     * the limit from the explosion overrides the environment's. */
    env = env_new(NPSOFF_INTEGRATOR_RK4);
    add_ir(env, compile(polygons_off));
    npsoff_explosion_def e = npsoff_explosion_default_def();
    e.origin[2] = 5;
    e.shard_max_edge = 0.25;
    assert_int_equal(npsoff_env_explode(env, &e, &r), NPSOFF_OK);
    assert_true(r.shards_made > 13 * 4);
    assert_int_equal(npsoff_env_shards(env, &v), NPSOFF_OK);
    assert_int_equal(v.count, r.shards_made);
    double sum = 0;
    for (size_t i = 0; i < v.count; i++) {
        const double *t = &v.triangles[9 * i];
        for (int k = 0; k < 3; k++) {
            const double *a = t + 3 * k, *b = t + 3 * ((k + 1) % 3);
            assert_true(hypot(hypot(a[0] - b[0], a[1] - b[1]), a[2] - b[2]) <= 0.25 * (1 + 1e-12));
        }
        sum += v.area[i];
    }
    near(sum, total_area, 1e-12, "refined area");
    /* Clearing removes them. */
    assert_int_equal(npsoff_env_clear_shards(env), NPSOFF_OK);
    assert_int_equal(npsoff_env_shards(env, &v), NPSOFF_OK);
    assert_int_equal(v.count, 0);
    npsoff_env_destroy(env);

    /* The default limit is half the bounding radius. */
    env = env_new(NPSOFF_INTEGRATOR_RK4);
    npsoff_env_destroy(env);
    npsoff_env_def ed = npsoff_env_default_def();
    assert_true(ed.shard_max_edge == 0);
    ed.threads = 1;
    assert_int_equal(npsoff_env_create(&ed, &env), NPSOFF_OK);
    npsoff_object_id cid = add_ir(env, cube(""));
    double radius;
    assert_int_equal(npsoff_object_bounds(env, cid, &radius, NULL, NULL, NULL), NPSOFF_OK);
    near(radius, sqrt(3), 1e-12, "cube's radius");
    r = explode_at(env, 2, 0, 0, 1000);
    assert_int_equal(r.broke, 1);
    /* Halves of a 2 x 2 square (hypotenuse 2.83) bisected four times to edges <= 0.866 (legs
     * 0.5, hypotenuse 0.71): 16 pieces each. */
    assert_int_equal(r.shards_made, 32);
    npsoff_env_destroy(env);
}

/* The inertia about c of the shell cube's faces other than `skip` (plates of side 2, mass m). */
static void shell_inertia(int skip, double m, const double c[3], double out[3][3]) {
    static const double centre[6][3] = {{-1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}, {1, 0, 0}};
    static const int axis[6] = {0, 1, 1, 2, 2, 0};
    memset(out, 0, 9 * sizeof(double));
    for (int f = 0; f < 6; f++) {
        if (f == skip) continue;
        double d[3] = {centre[f][0] - c[0], centre[f][1] - c[1], centre[f][2] - c[2]};
        double dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        for (int i = 0; i < 3; i++) {
            /* A square plate of side a, mass m: m a^2 / 6 about its normal, m a^2 / 12 in plane. */
            out[i][i] += m * (i == axis[f] ? 4.0 / 6 : 4.0 / 12);
            for (int j = 0; j < 3; j++)
                out[i][j] += m * ((i == j ? dd : 0) - d[i] * d[j]);
        }
    }
}

/* ---- the pressure law, written again here (docs/deforming.md section 1) ---- */

static void vsub(const double a[3], const double b[3], double out[3]) {
    for (int k = 0; k < 3; k++)
        out[k] = a[k] - b[k];
}
static double vdot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static void vcross(const double a[3], const double b[3], double out[3]) {
    double x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2], z = a[0] * b[1] - a[1] * b[0];
    out[0] = x, out[1] = y, out[2] = z;
}

/* The point of segment ab nearest o. */
static void nearest_on_segment(const double a[3], const double b[3], const double o[3], double out[3]) {
    double ab[3], ao[3];
    vsub(b, a, ab);
    vsub(o, a, ao);
    double t = vdot(ab, ab) > 0 ? vdot(ao, ab) / vdot(ab, ab) : 0;
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    for (int k = 0; k < 3; k++)
        out[k] = a[k] + t * ab[k];
}

/* The impulse a blast (M newtons at o, lasting tau) gives a convex planar polygon of n corners
 * c, counter-clockwise about its unit normal nrm: |M| / max(d, 0.1)^2 times |n . u| times its
 * area times tau, along the normal away from o, d to its nearest point; and its centroid. */
static void law(const double (*c)[3], int n, const double nrm[3], const double o[3], double m, double tau,
                double j[3], double centroid[3]) {
    double rel[3], foot[3], q[3], area = 0, first[3] = {0, 0, 0};
    vsub(o, c[0], rel);
    double h = vdot(rel, nrm);
    for (int k = 0; k < 3; k++)
        foot[k] = o[k] - h * nrm[k];
    bool inside = true;
    for (int i = 0; i < n; i++) {
        double e[3], f[3], x[3];
        vsub(c[(i + 1) % n], c[i], e);
        vsub(foot, c[i], f);
        vcross(e, f, x);
        if (vdot(x, nrm) < 0) inside = false;
    }
    if (inside) {
        memcpy(q, foot, sizeof q);
    } else {
        double best = INFINITY;
        for (int i = 0; i < n; i++) {
            double p[3], dp[3];
            nearest_on_segment(c[i], c[(i + 1) % n], o, p);
            vsub(p, o, dp);
            if (sqrt(vdot(dp, dp)) < best) best = sqrt(vdot(dp, dp)), memcpy(q, p, sizeof q);
        }
    }
    for (int i = 1; i + 1 < n; i++) {
        double e1[3], e2[3], x[3];
        vsub(c[i], c[0], e1);
        vsub(c[i + 1], c[0], e2);
        vcross(e1, e2, x);
        double a = 0.5 * vdot(x, nrm);
        area += a;
        for (int k = 0; k < 3; k++)
            first[k] += a * (c[0][k] + c[i][k] + c[i + 1][k]) / 3;
    }
    for (int k = 0; k < 3; k++)
        centroid[k] = first[k] / area;
    double u[3];
    vsub(q, o, u);
    double dist = sqrt(vdot(u, u)), dd = dist > 0.1 ? dist : 0.1;
    for (int k = 0; k < 3; k++)
        u[k] = dist > 0 ? u[k] / dist : -nrm[k];
    double nu = vdot(nrm, u), size = fabs(m) / (dd * dd) * fabs(nu) * area * tau;
    for (int k = 0; k < 3; k++)
        j[k] = size * (nu <= 0 ? -nrm[k] : nrm[k]);
}

/* Momentum of the body and every shard: mass, first moment (mass x centre), linear momentum
 * and angular momentum about the world origin, the body's spin R I w included. */
typedef struct totals {
    double mass, first[3], p[3], l[3];
} totals;

static totals totals_of(const npsoff_env *env, npsoff_object_id id) {
    totals t;
    memset(&t, 0, sizeof t);
    double m, c[3], v[3], w[3], inertia[3][3], q[4], iw[3], spin[3], cv[3];
    assert_int_equal(npsoff_object_mass(env, id, &m), NPSOFF_OK);
    assert_int_equal(npsoff_object_get(env, id, NPSOFF_WORLD_CENTER_OF_MASS, c), NPSOFF_OK);
    assert_int_equal(npsoff_object_get(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v), NPSOFF_OK);
    assert_int_equal(npsoff_object_get(env, id, NPSOFF_ANGULAR_VELOCITY, w), NPSOFF_OK);
    assert_int_equal(npsoff_object_inertia(env, id, inertia), NPSOFF_OK);
    assert_int_equal(npsoff_object_get_quaternion(env, id, q), NPSOFF_OK);
    for (int i = 0; i < 3; i++)
        iw[i] = inertia[i][0] * w[0] + inertia[i][1] * w[1] + inertia[i][2] * w[2];
    /* R iw, R = R(q) */
    double qw = q[0], x = q[1], y = q[2], z = q[3];
    double r[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - qw * z), 2 * (x * z + qw * y)},
                      {2 * (x * y + qw * z), 1 - 2 * (x * x + z * z), 2 * (y * z - qw * x)},
                      {2 * (x * z - qw * y), 2 * (y * z + qw * x), 1 - 2 * (x * x + y * y)}};
    for (int i = 0; i < 3; i++)
        spin[i] = r[i][0] * iw[0] + r[i][1] * iw[1] + r[i][2] * iw[2];
    vcross(c, v, cv);
    t.mass = m;
    for (int k = 0; k < 3; k++) {
        t.first[k] = m * c[k];
        t.p[k] = m * v[k];
        t.l[k] = spin[k] + m * cv[k];
    }
    npsoff_shard_view sv;
    assert_int_equal(npsoff_env_shards(env, &sv), NPSOFF_OK);
    for (size_t i = 0; i < sv.count; i++) {
        double sp[3] = {sv.px[i], sv.py[i], sv.pz[i]}, svv[3] = {sv.vx[i], sv.vy[i], sv.vz[i]}, x2[3];
        vcross(sp, svv, x2);
        t.mass += sv.mass[i];
        for (int k = 0; k < 3; k++) {
            t.first[k] += sv.mass[i] * sp[k];
            t.p[k] += sv.mass[i] * svv[k];
            t.l[k] += sv.mass[i] * x2[k];
        }
    }
    return t;
}

/* The tensor is one a body can have: what npsoff_object_set_inertia accepts. */
static void expect_possible(const npsoff_env *env, npsoff_object_id id) {
    double inertia[3][3];
    assert_int_equal(npsoff_object_inertia(env, id, inertia), NPSOFF_OK);
    npsoff_env *scratch = NULL;
    assert_int_equal(npsoff_env_create(NULL, &scratch), NPSOFF_OK);
    npsoff_object_def d = npsoff_object_default_def();
    npsoff_object_id o;
    assert_int_equal(npsoff_env_add_object(scratch, &d, &o), NPSOFF_OK);
    if (npsoff_object_set_inertia(scratch, o, (const double(*)[3])inertia) != NPSOFF_OK)
        fail_msg("the tensor left is impossible: %s", npsoff_runtime_error());
    npsoff_env_destroy(scratch);
}

/* Fires an explosion and checks it against the law: mass and centre of mass of body and shards
 * are kept (to 1e-12), and their linear and angular momentum change by the impulses the law
 * gives each polygon that did not break (the body takes it, at the polygon's centroid), each
 * shard it made and each shard already flying (at the shard's centroid).  All in the world. */
static npsoff_explosion_report explode_checked(npsoff_env *env, npsoff_object_id id, const double o[3],
                                               double m) {
    const double tau = 0.1;
    totals before = totals_of(env, id);
    npsoff_geometry g;
    assert_int_equal(npsoff_object_geometry(env, id, &g), NPSOFF_OK);
    bool was_broken[64] = {false};
    assert_true(g.npolygons <= 64);
    for (size_t p = 0; p < g.npolygons; p++)
        was_broken[p] = g.state && g.state[p] == NPSOFF_POLYGON_BROKEN;
    double mx[16];
    assert_int_equal(npsoff_object_matrix(env, id, mx), NPSOFF_OK);
    double j[3] = {0, 0, 0}, l[3] = {0, 0, 0};
    /* the shards flying before */
    npsoff_shard_view sv;
    assert_int_equal(npsoff_env_shards(env, &sv), NPSOFF_OK);
    size_t old = sv.count;
    for (size_t i = 0; i < old; i++) {
        double tri[3][3], js[3], cs[3], x[3];
        memcpy(tri, &sv.triangles[9 * i], sizeof tri);
        law((const double(*)[3])tri, 3, &sv.normals[3 * i], o, m, tau, js, cs);
        double c[3] = {sv.px[i], sv.py[i], sv.pz[i]};
        vcross(c, js, x);
        for (int k = 0; k < 3; k++)
            j[k] += js[k], l[k] += x[k];
    }
    npsoff_explosion_def e = npsoff_explosion_default_def();
    memcpy(e.origin, o, sizeof e.origin);
    e.magnitude = m;
    npsoff_explosion_report r;
    assert_int_equal(npsoff_env_explode(env, &e, &r), NPSOFF_OK);
    assert_int_equal(npsoff_object_geometry(env, id, &g), NPSOFF_OK);
    /* the polygons the body kept */
    for (size_t p = 0; p < g.npolygons; p++) {
        if (was_broken[p] || (g.state && g.state[p] == NPSOFF_POLYGON_BROKEN)) continue;
        const npsoff_polygon *poly = &g.polygons[p];
        double c[8][3], nrm[3], jp[3], cp[3], x[3];
        assert_true(poly->count <= 8);
        for (uint32_t i = 0; i < poly->count; i++) {
            const double *v = g.vertices[g.corners[poly->first + i]];
            for (int k = 0; k < 3; k++)
                c[i][k] = mx[k] * v[0] + mx[4 + k] * v[1] + mx[8 + k] * v[2] + mx[12 + k];
        }
        for (int k = 0; k < 3; k++)
            nrm[k] = mx[k] * poly->normal[0] + mx[4 + k] * poly->normal[1] + mx[8 + k] * poly->normal[2];
        law((const double(*)[3])c, (int)poly->count, nrm, o, m, tau, jp, cp);
        vcross(cp, jp, x);
        for (int k = 0; k < 3; k++)
            j[k] += jp[k], l[k] += x[k];
    }
    /* the shards it made */
    assert_int_equal(npsoff_env_shards(env, &sv), NPSOFF_OK);
    assert_int_equal(sv.count, old + r.shards_made);
    for (size_t i = old; i < sv.count; i++) {
        double tri[3][3], js[3], cs[3], x[3];
        memcpy(tri, &sv.triangles[9 * i], sizeof tri);
        law((const double(*)[3])tri, 3, &sv.normals[3 * i], o, m, tau, js, cs);
        double c[3] = {sv.px[i], sv.py[i], sv.pz[i]};
        vcross(c, js, x);
        for (int k = 0; k < 3; k++)
            j[k] += js[k], l[k] += x[k];
    }
    totals after = totals_of(env, id);
    near(after.mass, before.mass, 1e-12 * before.mass, "mass of body and shards");
    double pscale = 1, lscale = 1, fscale = 1; /* (absolute below 1) */
    for (int k = 0; k < 3; k++) {
        fscale = fmax(fscale, fabs(before.first[k]));
        pscale = fmax(pscale, fmax(fabs(before.p[k]), fabs(j[k])));
        lscale = fmax(lscale, fmax(fabs(before.l[k]), fabs(l[k])));
    }
    /* An angular momentum's rounding is a momentum's times the lengths in play. */
    lscale = fmax(lscale, pscale * (fscale / before.mass + 10));
    for (int k = 0; k < 3; k++) {
        near(after.first[k], before.first[k], 1e-12 * fscale, "centre of mass of body and shards");
        near(after.p[k], before.p[k] + j[k], 1e-12 * pscale, "linear momentum");
        near(after.l[k], before.l[k] + l[k], 1e-12 * lscale, "angular momentum");
    }
    expect_possible(env, id);
    return r;
}

/* An 8000 kg solid cube (side 2 m, density 1000: the inertia of the solid, computed), every
 * face breaking at 2000 N/m^2 and bending at 500, moving, turned and spinning, is blown apart
 * a face or two at a time, and in the end wholly.  Before: a face took 1/6 of the mass (a shell
 * share) off a solid's tensor, and after a few breaks the tensor was impossible and the
 * angular momentum jumped by 0.6-10 %.  Now each break keeps mass, centre of mass and both
 * momenta (less the law's impulses) to 1e-12, the tensor stays possible, and a face of the
 * solid weighs its skin's share: 0.999 x 0.6 M / 6 = 799.2 kg. */
static const char solid_cube[] = UNITS "defphysics\n    density 1000\n%s"
                                       "defend\n"
                                       "%s"
                                       "defpoly -1 0 0 4  -1 -1 -1  -1 -1 1  -1 1 1  -1 1 -1\n"
                                       "defpoly 0 -1 0 4  -1 -1 -1  1 -1 -1  1 -1 1  -1 -1 1\n"
                                       "defpoly 0 1 0 4  -1 1 -1  -1 1 1  1 1 1  1 1 -1\n"
                                       "defpoly 0 0 -1 4  -1 -1 -1  -1 1 -1  1 1 -1  1 -1 -1\n"
                                       "defpoly 0 0 1 4  -1 -1 1  1 -1 1  1 1 1  -1 1 1\n"
                                       "defpoly 1 0 0 4  1 -1 -1  1 1 -1  1 1 1  1 -1 1\n";

#define THRESHOLDS "setthreshold break 2000 bend 500\n"

static void world_point(const npsoff_env *env, npsoff_object_id id, double x, double y, double z,
                        double out[3]) {
    double m[16];
    assert_int_equal(npsoff_object_matrix(env, id, m), NPSOFF_OK);
    for (int k = 0; k < 3; k++)
        out[k] = m[k] * x + m[4 + k] * y + m[8 + k] * z + m[12 + k];
}

static void test_conservation_through_breaks(void **state) {
    (void)state;
    char text[sizeof solid_cube + 64];
    snprintf(text, sizeof text, solid_cube, "", THRESHOLDS);
    npsoff_env_def ed = npsoff_env_default_def();
    ed.threads = 1;
    ed.shard_max_edge = 0.8;
    npsoff_env *env = NULL;
    assert_int_equal(npsoff_env_create(&ed, &env), NPSOFF_OK);
    npsoff_object_id id = add_ir(env, compile(text));
    double mass, inertia[3][3];
    assert_int_equal(npsoff_object_mass(env, id, &mass), NPSOFF_OK);
    assert_int_equal(npsoff_object_inertia(env, id, inertia), NPSOFF_OK);
    near(mass, 8000, 1e-9, "a solid 2 m cube of density 1000");
    near(inertia[0][0], 8000 * 8.0 / 12, 1e-8, "its solid inertia");
    const double at[3] = {10, 5, -3}, turn[3] = {0.3, 0.5, -0.2}, v[3] = {1, 2, -0.5},
                 w[3] = {0.3, -0.7, 1.1};
    assert_int_equal(npsoff_object_set(env, id, NPSOFF_POSITION, at), NPSOFF_OK);
    assert_int_equal(npsoff_object_set(env, id, NPSOFF_ORIENTATION, turn), NPSOFF_OK);
    assert_int_equal(npsoff_object_set(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v), NPSOFF_OK);
    assert_int_equal(npsoff_object_set(env, id, NPSOFF_ANGULAR_VELOCITY, w), NPSOFF_OK);
    /* blasts at points of the object frame, a few steps apart */
    static const double blasts[][4] = {
        {2.2, 0.3, -0.2, 3000},  /* +X breaks (2083 N/m^2), four sides bend */
        {-0.1, 2.5, 0.4, 5000},  /* +Y breaks */
        {0.2, -0.3, -2.4, 4000}, /* -Z breaks */
        {0.1, 0.2, 0.3, 2500},   /* from inside: some break, some bend */
        {0, 0, 0, 1e7},          /* everything left breaks */
    };
    size_t broke = 0;
    for (size_t b = 0; b < sizeof blasts / sizeof blasts[0]; b++) {
        double o[3];
        world_point(env, id, blasts[b][0], blasts[b][1], blasts[b][2], o);
        npsoff_explosion_report r = explode_checked(env, id, o, blasts[b][3]);
        if (b < 3) assert_int_equal(r.broke, 1);
        if (b == 0) assert_int_equal(r.bent, 4);
        broke += r.broke;
        if (b == 0) {
            /* a face of the solid: its share of the skin, 0.999 x 0.6 x 8000 / 6 */
            npsoff_shard_view sv;
            assert_int_equal(npsoff_env_shards(env, &sv), NPSOFF_OK);
            double face = 0;
            for (size_t i = 0; i < sv.count; i++)
                face += sv.mass[i];
            near(face, 799.2, 1e-8, "a face of the solid cube");
        }
        steps(env, 7, 0.01);
    }
    assert_int_equal(broke, 6);
    /* All six faces gone: the core is left, 8000 - 4795.2 kg, a body with a possible tensor. */
    assert_int_equal(npsoff_object_mass(env, id, &mass), NPSOFF_OK);
    near(mass, 8000 - 0.999 * 0.6 * 8000, 1e-8, "the core");
    expect_possible(env, id);
    npsoff_env_destroy(env);
}

/* The shell cube spinning about Z loses its +X face (FACE kg, its area share of a skin of
 * 0.999 x 6 kg): what is left is five faces, the core (a shell of 0.006 kg, the same shape) and
 * the broken face's two triangles' own spin (the shards fly as points and leave it), its centre
 * at -FACE / (6 - FACE) on X; the centre moves as that point of the body did, plus the push of
 * the faces that did not break. */
static void test_mass_properties_after_break(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4);
    npsoff_object_id id = add_ir(env, cube(""));
    const double w[3] = {0, 0, 1};
    assert_int_equal(npsoff_object_set(env, id, NPSOFF_ANGULAR_VELOCITY, w), NPSOFF_OK);
    double origin0[3];
    assert_int_equal(npsoff_object_get(env, id, NPSOFF_POSITION, origin0), NPSOFF_OK);
    npsoff_explosion_report r = explode_checked(env, id, (const double[3]){2, 0, 0}, 1000);
    assert_int_equal(r.broke, 1);
    double mass, com[3], inertia[3][3], want[3][3], v[3], origin[3], wnow[3];
    assert_int_equal(npsoff_object_mass(env, id, &mass), NPSOFF_OK);
    assert_int_equal(npsoff_object_get(env, id, NPSOFF_CENTER_OF_MASS, com), NPSOFF_OK);
    assert_int_equal(npsoff_object_inertia(env, id, inertia), NPSOFF_OK);
    assert_int_equal(npsoff_object_get(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v), NPSOFF_OK);
    assert_int_equal(npsoff_object_get(env, id, NPSOFF_POSITION, origin), NPSOFF_OK);
    assert_int_equal(npsoff_object_get(env, id, NPSOFF_ANGULAR_VELOCITY, wnow), NPSOFF_OK);
    near(mass, 6 - FACE, 1e-13, "mass");
    near(com[0], -FACE / (6 - FACE), 1e-14, "com x");
    near(com[1], 0, 1e-15, "com y");
    near(com[2], 0, 1e-15, "com z");
    /* five faces, the core and the shards' spin, about the new centre */
    shell_inertia(5, FACE, com, want);
    const double core = 6 - 6 * FACE, cc = com[0] * com[0];
    for (int i = 0; i < 3; i++) {
        want[i][i] += core * (20.0 / 3 / 6) + core * (cc - (i == 0 ? cc : 0));
    }
    npsoff_shard_view sv;
    assert_int_equal(npsoff_env_shards(env, &sv), NPSOFF_OK);
    assert_int_equal(sv.count, 2);
    for (size_t s = 0; s < sv.count; s++) {
        const double *t = &sv.triangles[9 * s];
        double c[3] = {sv.px[s], sv.py[s], sv.pz[s]}, own[3][3] = {{0}};
        for (int k = 0; k < 3; k++)
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++)
                    own[i][j] += (t[3 * k + i] - c[i]) * (t[3 * k + j] - c[j]) * sv.mass[s] / 12;
        double tr = own[0][0] + own[1][1] + own[2][2];
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                want[i][j] += (i == j ? tr : 0) - own[i][j];
    }
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            near(inertia[i][j], want[i][j], 1e-13, "inertia");
    /* The origin stays; the centre's velocity is omega x (cx, 0, 0) = (0, cx, 0), plus the
     * -X face's push: 1000 / 3^2 x 4 m^2 x 0.1 s along -X (the side faces cancel). */
    assert_memory_equal(origin, origin0, sizeof origin);
    near(v[0], -400.0 / 9 / mass, 1e-14, "v x");
    near(v[1], com[0], 1e-15, "v y");
    near(v[2], 0, 1e-16, "v z");
    near(wnow[2], 1, 1e-15, "no turn: the pushes have no moment");
    npsoff_env_destroy(env);
}

/* A blast moves an unbreakable body: a cube of 8000 kg with no thresholds, at rest, takes the
 * law's impulse from every face, through its centre of mass and about it (explode_checked).
 * Before, 1e9 N left it at rest. */
static void test_blast_moves_body(void **state) {
    (void)state;
    const double blasts[][4] = {{3, 0.5, 0.2, 1e9}, {-2, -4, 1.3, -1e9}, {0.3, 0.2, -0.1, 5e8}};
    for (size_t b = 0; b < 3; b++) {
        char text[sizeof solid_cube + 64];
        /* the solid cube of the test above with no thresholds (nothing breaks or bends) and its
         * centre of mass off the middle, so that the faces' pushes, each through its centroid
         * along its normal, have arms about it */
        snprintf(text, sizeof text, solid_cube, "    mass_center 0.3 -0.2 0.1\n", "");
        npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4);
        npsoff_object_id id = add_ir(env, compile(text));
        double o[3] = {blasts[b][0], blasts[b][1], blasts[b][2]};
        npsoff_explosion_report r = explode_checked(env, id, o, blasts[b][3]);
        assert_int_equal(r.broke + r.bent, 0);
        assert_int_equal(r.pushed, 6);
        double v[3], w[3];
        assert_int_equal(npsoff_object_get(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v), NPSOFF_OK);
        assert_int_equal(npsoff_object_get(env, id, NPSOFF_ANGULAR_VELOCITY, w), NPSOFF_OK);
        assert_true(fabs(v[0]) + fabs(v[1]) + fabs(v[2]) > 1);               /* it moves, and */
        if (b < 2) assert_true(fabs(w[0]) + fabs(w[1]) + fabs(w[2]) > 1e-3); /* turns */
        npsoff_env_destroy(env);
    }
}

/* The extremes of a blast's magnitude.  Infinite or NaN: refused, saying so.  Huge but finite
 * (1.7e308, the largest double, its negative): the pressure saturates at the largest finite
 * value, which never reaches an unset (infinite) threshold, so a body with no thresholds is
 * only pushed (before, 1.7e308 broke polygons that have no threshold), and its new state is
 * finite; with a finite threshold the polygon breaks and its shards fly at finite speeds.  A
 * blast on a polygon (distance zero) presses it with |M| / 0.1^2. */
static void test_blast_extremes(void **state) {
    (void)state;
    char text[sizeof solid_cube + 64];
    snprintf(text, sizeof text, solid_cube, "", "");
    const double huge[] = {1.7e308, DBL_MAX, -1.7e308, -DBL_MAX};
    for (size_t i = 0; i < 4; i++) {
        npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4);
        npsoff_object_id id = add_ir(env, compile(text));
        npsoff_explosion_report r = explode_at(env, 1.05, 0.2, 0, huge[i]);
        expect_report(&r, 1, 0, 0, 6, 0, 0);
        double v[3], w[3];
        assert_int_equal(npsoff_object_get(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v), NPSOFF_OK);
        assert_int_equal(npsoff_object_get(env, id, NPSOFF_ANGULAR_VELOCITY, w), NPSOFF_OK);
        for (int k = 0; k < 3; k++)
            assert_true(isfinite(v[k]) && isfinite(w[k]));
        assert_true(v[0] < -1e300); /* pushed hard, away from the blast */
        npsoff_env_destroy(env);
    }
    /* With thresholds, the same blast breaks what it reaches, at finite speeds. */
    snprintf(text, sizeof text, solid_cube, "", THRESHOLDS);
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4);
    add_ir(env, compile(text));
    npsoff_explosion_report r = explode_at(env, 1.05, 0.2, 0, 1.7e308);
    assert_int_equal(r.broke, 6);
    npsoff_shard_view sv;
    assert_int_equal(npsoff_env_shards(env, &sv), NPSOFF_OK);
    for (size_t i = 0; i < sv.count; i++)
        assert_true(isfinite(sv.vx[i]) && isfinite(sv.vy[i]) && isfinite(sv.vz[i]));
    /* ... and a second one pushes those shards, still finitely. */
    r = explode_at(env, -3, 0, 0, -DBL_MAX);
    assert_int_equal(r.shards_pushed, sv.count);
    assert_int_equal(npsoff_env_shards(env, &sv), NPSOFF_OK);
    for (size_t i = 0; i < sv.count; i++)
        assert_true(isfinite(sv.vx[i]) && isfinite(sv.vy[i]) && isfinite(sv.vz[i]));
    npsoff_explosion_def e = npsoff_explosion_default_def();
    e.magnitude = INFINITY;
    assert_int_equal(npsoff_env_explode(env, &e, &r), NPSOFF_ERR_ARGUMENT);
    assert_non_null(strstr(npsoff_runtime_error(), "explosion magnitude inf N"));
    e.magnitude = -INFINITY;
    assert_int_equal(npsoff_env_explode(env, &e, &r), NPSOFF_ERR_ARGUMENT);
    e.magnitude = NAN;
    assert_int_equal(npsoff_env_explode(env, &e, &r), NPSOFF_ERR_ARGUMENT);
    assert_non_null(strstr(npsoff_runtime_error(), "explosion magnitude nan N"));
    npsoff_env_destroy(env);
    /* Zero distance: the blast at the +X face's centre presses it with 1000 / 0.01 N/m^2,
     * face on, inwards (explode_checked holds the body to the law). */
    snprintf(text, sizeof text, solid_cube, "", "");
    env = env_new(NPSOFF_INTEGRATOR_RK4);
    npsoff_object_id id = add_ir(env, compile(text));
    explode_checked(env, id, (const double[3]){1, 0, 0}, 1000);
    double v[3], m;
    assert_int_equal(npsoff_object_get(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v), NPSOFF_OK);
    assert_int_equal(npsoff_object_mass(env, id, &m), NPSOFF_OK);
    /* +X: 1e5 x 4 x 0.1 inwards; -X at 2 m: 250 x 4 x 0.1; the sides cancel */
    near(v[0], -(1e5 + 250) * 0.4 / m, 1e-12, "pressed at zero distance");
    npsoff_env_destroy(env);
}

/* A stated tensor more compact than a shell of the cube's faces (1 kg m^2 about each axis, for
 * 6 kg) admits a lighter skin: S = 0.5 E less mu (5/9) E stays semi-definite up to mu = 0.9 kg,
 * so a face weighs 0.999 x 0.9 / 6.  Whatever the tensor, a break leaves a possible one and
 * keeps the momenta (explode_checked). */
static void test_inertia_of_other_bodies(void **state) {
    (void)state;
    static const char solid[] = UNITS "defphysics\n    mass_amount 6.0\n%s"
                                      "defend\n"
                                      "setthreshold break 0 bend 0\n"
                                      "defpoly -1 0 0 4  -1 -1 -1  -1 -1 1  -1 1 1  -1 1 -1\n"
                                      "defpoly 0 -1 0 4  -1 -1 -1  1 -1 -1  1 -1 1  -1 -1 1\n"
                                      "defpoly 0 1 0 4  -1 1 -1  -1 1 1  1 1 1  1 1 -1\n"
                                      "defpoly 0 0 -1 4  -1 -1 -1  -1 1 -1  1 1 -1  1 -1 -1\n"
                                      "defpoly 0 0 1 4  -1 -1 1  1 -1 1  1 1 1  -1 1 1\n"
                                      "defpoly 1 0 0 4  1 -1 -1  1 1 -1  1 1 1  1 -1 1\n";
    for (int stated = 0; stated < 2; stated++) {
        char text[sizeof solid + 64];
        snprintf(text, sizeof text, solid, stated ? "    inertia 1 1 1 0 0 0\n" : "");
        npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4);
        npsoff_object_id id = add_ir(env, compile(text));
        const double w[3] = {0.4, -1, 0.7};
        assert_int_equal(npsoff_object_set(env, id, NPSOFF_ANGULAR_VELOCITY, w), NPSOFF_OK);
        double before[3][3], mass;
        assert_int_equal(npsoff_object_inertia(env, id, before), NPSOFF_OK);
        near(before[0][0], stated ? 1 : 6.0 * 4 / 6, 1e-12, "inertia before");
        /* the blast of magnitude 0 breaks every face (thresholds 0) without a push */
        npsoff_explosion_report r = explode_checked(env, id, (const double[3]){2, 0, 0}, 0);
        assert_int_equal(r.broke, 6);
        assert_int_equal(npsoff_object_mass(env, id, &mass), NPSOFF_OK);
        /* solid: mu* = 0.6 M = 3.6 kg; stated: 0.9 kg */
        near(mass, 6 - 0.999 * (stated ? 0.9 : 3.6), 1e-11, "the core left");
        npsoff_env_destroy(env);
    }
}

/* ---- shards in flight ---- */

/* Under gravity alone (RK4 is exact for constant acceleration) every shard's centroid follows
 * p0 + v0 t + g t^2 / 2 and its triangle moves with it, unturned. */
static void test_shards_fall(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4);
    add_gravity(env);
    add_ir(env, compile(polygons_off));
    npsoff_explosion_report r = explode_at(env, 0, 0, 5, 50);
    assert_int_equal(r.shards_made, 13);
    npsoff_shard_view v;
    assert_int_equal(npsoff_env_shards(env, &v), NPSOFF_OK);
    double p0[13][3], v0[13][3], rel[13][9];
    for (size_t i = 0; i < 13; i++) {
        p0[i][0] = v.px[i], p0[i][1] = v.py[i], p0[i][2] = v.pz[i];
        v0[i][0] = v.vx[i], v0[i][1] = v.vy[i], v0[i][2] = v.vz[i];
        assert_true(v0[i][2] < 0); /* pushed away from the blast above them */
        const double c[3] = {v.px[i], v.py[i], v.pz[i]};
        for (int k = 0; k < 9; k++)
            rel[i][k] = v.triangles[9 * i + (size_t)k] - c[k % 3];
    }
    steps(env, 200, 0.01);
    const double t = 2;
    assert_int_equal(npsoff_env_shards(env, &v), NPSOFF_OK);
    for (size_t i = 0; i < 13; i++) {
        near(v.px[i], p0[i][0] + v0[i][0] * t, 1e-12, "x");
        near(v.py[i], p0[i][1] + v0[i][1] * t - 0.5 * G0 * t * t, 1e-11, "y");
        near(v.pz[i], p0[i][2] + v0[i][2] * t, 1e-11, "z");
        near(v.vy[i], v0[i][1] - G0 * t, 1e-12, "vy");
        const double c[3] = {v.px[i], v.py[i], v.pz[i]};
        for (int k = 0; k < 9; k++)
            near(v.triangles[9 * i + (size_t)k] - c[k % 3], rel[i][k], 1e-12, "unturned");
    }
    npsoff_env_destroy(env);
}

/* Linear drag k on a shard of mass m: v(t) = v_inf + (v0 - v_inf) e^(-k t / m), v_inf =
 * g m / k; RK4 at dt = 0.01 s is within 1e-9 of it.  With each integrator a shard with no push
 * falls exactly as a bare body with the same state, bit for bit (the object kernels'
 * arithmetic). */
static void test_shards_drag_and_bare_body(void **state) {
    (void)state;
    for (int in = 0; in < NPSOFF_INTEGRATOR_COUNT; in++) {
        npsoff_env *env = env_new((npsoff_integrator)in);
        add_gravity(env);
        npsoff_global_def drag = npsoff_global_default_def();
        drag.type = NPSOFF_DRAG;
        drag.linear_drag = 0.05;
        assert_int_equal(npsoff_env_add_global(env, &drag, NULL), NPSOFF_OK);
        add_ir(env, compile(polygons_off));
        explode_at(env, 0, 0, 5, 0);
        npsoff_shard_view v;
        assert_int_equal(npsoff_env_shards(env, &v), NPSOFF_OK);
        /* A bare body at shard 0's centroid, at rest as the shard is. */
        npsoff_object_def d = npsoff_object_default_def();
        d.mass = v.mass[0];
        d.position[0] = v.px[0], d.position[1] = v.py[0], d.position[2] = v.pz[0];
        npsoff_object_id bare;
        assert_int_equal(npsoff_env_add_object(env, &d, &bare), NPSOFF_OK);
        steps(env, 300, 0.01);
        assert_int_equal(npsoff_env_shards(env, &v), NPSOFF_OK);
        double p[3], vel[3];
        assert_int_equal(npsoff_object_get(env, bare, NPSOFF_WORLD_CENTER_OF_MASS, p), NPSOFF_OK);
        assert_int_equal(npsoff_object_get(env, bare, NPSOFF_WORLD_LINEAR_VELOCITY, vel), NPSOFF_OK);
        assert_true(p[0] == v.px[0] && p[1] == v.py[0] && p[2] == v.pz[0]);
        assert_true(vel[0] == v.vx[0] && vel[1] == v.vy[0] && vel[2] == v.vz[0]);
        for (size_t i = 0; in == NPSOFF_INTEGRATOR_RK4 && i < v.count; i++) {
            double k = 0.05 / v.mass[i], vinf = -G0 / k;
            near(v.vy[i], vinf * (1 - exp(-k * 3)), 1e-9, "drag");
        }
        npsoff_env_destroy(env);
    }
}

/* ---- bending ---- */

/* The +X face bent at 40 N/m^2 from 5 m: its point starts at 16 m/s inwards.  With the file's
 * constants (5 Hz natural frequency, damping ratio 0.05, for its FACE kg) the offset follows
 * x(t) = v0 e^(-a t) sin(w_d t) / w_d; its zero crossings are pi / w_d apart and successive
 * peaks shrink by e^(-a pi / w_d); the corners never move. */
static void test_bend_underdamped(void **state) {
    (void)state;
    const double wn = 2 * PI * 5, zeta = 0.05, m = FACE;
    const double ks = m * wn * wn, kd = 2 * zeta * sqrt(ks * m);
    char extra[160];
    snprintf(extra, sizeof extra, "    bend_stiffness %.17g\n    bend_damping %.17g\n", ks, kd);
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4);
    npsoff_object_id id = add_ir(env, cube(extra));
    npsoff_explosion_report r = explode_at(env, 6, 0, 0, 1000);
    assert_int_equal(r.bent, 1);
    const double a = kd / (2 * m), wd = sqrt(wn * wn - a * a), v0 = 16 / FACE, dt = 0.001;
    double prev = 0, last_cross = -1, period_sum = 0;
    int crossings = 0;
    npsoff_geometry g;
    for (int k = 1; k <= 1000; k++) {
        assert_int_equal(npsoff_env_step(env, dt), NPSOFF_OK);
        assert_int_equal(npsoff_object_geometry(env, id, &g), NPSOFF_OK);
        assert_int_equal(g.nbends, 1);
        double t = k * dt, x = g.bends[0].offset[0];
        double want = -v0 * exp(-a * t) * sin(wd * t) / wd;
        near(x, want, 1e-12, "offset");
        near(g.bends[0].velocity[0], -v0 * exp(-a * t) * (cos(wd * t) - a * sin(wd * t) / wd), 1e-10,
             "velocity");
        near(g.bends[0].point[0], 1 + x, 1e-15, "moving point");
        assert_true(g.bends[0].offset[1] == 0 && g.bends[0].offset[2] == 0);
        if (k > 1 && (prev < 0) != (x < 0)) {
            double tc = t - dt * x / (x - prev); /* linear interpolation */
            if (last_cross >= 0) period_sum += tc - last_cross, crossings++;
            last_cross = tc;
        }
        prev = x;
    }
    assert_true(crossings >= 8);
    near(period_sum / crossings, PI / wd, 1e-5, "half period");
    /* The vertex pool is the IR's, unmoved. */
    const npsoff_ir *ir = npsoff_object_ir(env, id);
    assert_ptr_equal(g.vertices, ir->vertices);
    npsoff_env_destroy(env);
}

/* Without constants in the file the spring is 10 Hz, critically damped, for the polygon's
 * mass: x(t) = v0 t e^(-w t); a bend at rest is over and its polygon intact again. */
static void test_bend_default_critical(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4);
    npsoff_object_id id = add_ir(env, cube(""));
    explode_at(env, 6, 0, 0, 1000);
    const double w = 2 * PI * 10, v0 = 16 / FACE;
    npsoff_geometry g;
    for (int k = 1; k <= 25; k++) {
        steps(env, 1, 0.01);
        assert_int_equal(npsoff_object_geometry(env, id, &g), NPSOFF_OK);
        double t = k * 0.01;
        near(g.bends[0].offset[0], -v0 * t * exp(-w * t), 1e-12, "critical offset");
    }
    /* Below 1e-9 of the face's size (2 m) and its speed, it is over (about 0.35 s). */
    steps(env, 25, 0.01);
    assert_int_equal(npsoff_object_geometry(env, id, &g), NPSOFF_OK);
    assert_int_equal(g.nbends, 0);
    assert_int_equal(g.state[5], NPSOFF_POLYGON_INTACT);
    assert_int_equal(g.bend_of[5], NPSOFF_NONE);
    npsoff_deform_stats ds;
    npsoff_env_deform_stats_get(env, &ds);
    assert_int_equal(ds.bends, 0);
    npsoff_env_destroy(env);
}

/* A bent polygon struck again bends more (the impulses add); struck harder, it breaks. */
static void test_bend_then_break(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4);
    npsoff_object_id id = add_ir(env, cube(""));
    explode_at(env, 6, 0, 0, 1000);
    npsoff_explosion_report r = explode_at(env, 6, 0, 0, 1000);
    assert_int_equal(r.bent, 1);
    npsoff_geometry g;
    assert_int_equal(npsoff_object_geometry(env, id, &g), NPSOFF_OK);
    assert_int_equal(g.nbends, 1);
    near(g.bends[0].velocity[0], -32 / FACE, 1e-12, "two impulses");
    r = explode_at(env, 2, 0, 0, 1000);
    assert_int_equal(r.broke, 1);
    assert_int_equal(npsoff_object_geometry(env, id, &g), NPSOFF_OK);
    assert_int_equal(g.nbends, 0);
    assert_int_equal(g.state[5], NPSOFF_POLYGON_BROKEN);
    assert_int_equal(g.bend_of[5], NPSOFF_NONE);
    steps(env, 10, 0.01);
    npsoff_env_destroy(env);
}

/* ---- deforming local forces ---- */

static const char blast_force[] = "defforce blast\n"
                                  "    force_type deforming\n"
                                  "    force_origin 6 0 0\n"
                                  "    force_direction 1 0 0\n"
                                  "    force_magnitude 1000\n"
                                  "    force_duration 0.05\n"
                                  "defend\n";

/* A file's deforming force fires at the first step, at its origin in the object frame (the
 * object turned and moved: the blast goes with it), burns for its duration, then falls asleep;
 * waking it fires it again.  Suspending the object holds it back until the object wakes. */
static void test_local_force_fires(void **state) {
    (void)state;
    char *t = cube_text("", blast_force);
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4);
    npsoff_object_id id = add_ir(env, compile(t));
    free(t);
    const double at[3] = {100, -3, 7}, turn[3] = {0.3, 1.1, -0.4};
    assert_int_equal(npsoff_object_set(env, id, NPSOFF_POSITION, at), NPSOFF_OK);
    assert_int_equal(npsoff_object_set(env, id, NPSOFF_ORIENTATION, turn), NPSOFF_OK);
    npsoff_force_id f = npsoff_object_find_force(env, id, "blast");
    assert_false(npsoff_force_asleep(env, f));
    npsoff_deform_stats ds;
    npsoff_env_deform_stats_get(env, &ds);
    assert_int_equal(ds.explosions, 0);
    steps(env, 1, 0.01);
    npsoff_env_deform_stats_get(env, &ds);
    assert_int_equal(ds.explosions, 1);
    assert_int_equal(ds.total.bent, 1);
    assert_int_equal(ds.total.pushed, 5);
    npsoff_geometry g;
    assert_int_equal(npsoff_object_geometry(env, id, &g), NPSOFF_OK);
    near(g.bends[0].impact[0], 1, 1e-12, "impact in the object frame");
    /* The first step moved the point: 40 N/m^2 x 4 m^2 x 0.05 s / FACE kg = 8 / FACE m/s inwards
     * (object frame), critically damped at 10 Hz. */
    double w = 2 * PI * 10;
    near(g.bends[0].offset[0], -8 / FACE * 0.01 * exp(-w * 0.01), 1e-12, "fired before the step");
    for (int k = 2; k <= 4; k++) {
        steps(env, 1, 0.01);
        assert_false(npsoff_force_asleep(env, f));
    }
    steps(env, 1, 0.01); /* 0.05 s: spent */
    assert_true(npsoff_force_asleep(env, f));
    steps(env, 3, 0.01);
    npsoff_env_deform_stats_get(env, &ds);
    assert_int_equal(ds.explosions, 1);
    assert_int_equal(npsoff_force_wake(env, f), NPSOFF_OK);
    steps(env, 1, 0.01);
    npsoff_env_deform_stats_get(env, &ds);
    assert_int_equal(ds.explosions, 2);
    /* Suspended object: the woken force waits. */
    steps(env, 5, 0.01);
    assert_true(npsoff_force_asleep(env, f));
    assert_int_equal(npsoff_object_suspend(env, id), NPSOFF_OK);
    assert_int_equal(npsoff_force_wake(env, f), NPSOFF_OK);
    steps(env, 3, 0.01);
    npsoff_env_deform_stats_get(env, &ds);
    assert_int_equal(ds.explosions, 2);
    assert_int_equal(npsoff_object_wake(env, id), NPSOFF_OK);
    steps(env, 1, 0.01);
    npsoff_env_deform_stats_get(env, &ds);
    assert_int_equal(ds.explosions, 3);
    /* Removed while burning: nothing is left behind. */
    assert_int_equal(npsoff_object_remove_force(env, f), NPSOFF_OK);
    steps(env, 10, 0.01);
    npsoff_env_deform_stats_get(env, &ds);
    assert_int_equal(ds.explosions, 3);
    npsoff_env_destroy(env);
}

/* A deforming force added by hand fires too, and a hand-made object with no geometry only
 * pushes the shards; a force suspended before its first step never fires. */
static void test_local_force_by_hand(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4);
    npsoff_object_id id = add_ir(env, cube(""));
    npsoff_force_def fd = npsoff_force_default_def();
    fd.type = NPSOFF_DEFORMING;
    fd.origin[0] = 2;
    fd.magnitude = -1000; /* the sign does not matter: |magnitude| presses */
    npsoff_force_id f;
    assert_int_equal(npsoff_object_add_force(env, id, &fd, &f), NPSOFF_OK);
    steps(env, 1, 0.01);
    npsoff_deform_stats ds;
    npsoff_env_deform_stats_get(env, &ds);
    assert_int_equal(ds.explosions, 1);
    assert_int_equal(ds.total.broke, 1);
    assert_int_equal(ds.shards, 2);
    npsoff_object_def d = npsoff_object_default_def();
    npsoff_object_id bare;
    assert_int_equal(npsoff_env_add_object(env, &d, &bare), NPSOFF_OK);
    fd.origin[0] = 1.5;
    assert_int_equal(npsoff_object_add_force(env, bare, &fd, NULL), NPSOFF_OK);
    fd.asleep = true;
    assert_int_equal(npsoff_object_add_force(env, bare, &fd, NULL), NPSOFF_OK);
    steps(env, 1, 0.01);
    npsoff_env_deform_stats_get(env, &ds);
    assert_int_equal(ds.explosions, 2);
    assert_int_equal(ds.total.shards_pushed, 2);
    assert_int_equal(ds.total.broke, 1);
    npsoff_env_destroy(env);
}

/* ---- triangles to draw ---- */

/* The cube again, with thresholds on the last two faces: +Z (break 1000, bend 10) and +X
 * (break 100, bend 10).  1000 N at (2, 0, 0) presses +X face on with 1000 N/m^2 (breaks) and
 * +Z at its edge point (1, 0, 1), d^2 = 2, cosine 1/sqrt(2), with 1000 / 2^1.5 = 354 N/m^2
 * (bends); the other four are only pushed. */
static npsoff_ir *cube_two_thresholds(void) {
    return compile(UNITS "defphysics\n"
                         "    mass_amount 6.0\n"
                         "    mass_center 0 0 0\n"
                         "    inertia 6.666666666666667 6.666666666666667 6.666666666666667 0 0 0\n"
                         "defend\n"
                         "defpoly -1 0 0 4  -1 -1 -1  -1 -1 1  -1 1 1  -1 1 -1\n"
                         "defpoly 0 -1 0 4  -1 -1 -1  1 -1 -1  1 -1 1  -1 -1 1\n"
                         "defpoly 0 1 0 4  -1 1 -1  -1 1 1  1 1 1  1 1 -1\n"
                         "defpoly 0 0 -1 4  -1 -1 -1  -1 1 -1  1 1 -1  1 -1 -1\n"
                         "setthreshold break 1000 bend 10\n"
                         "defpoly 0 0 1 4  -1 -1 1  1 -1 1  1 1 1  -1 1 1\n"
                         "setthreshold break 100 bend 10\n"
                         "defpoly 1 0 0 4  1 -1 -1  1 1 -1  1 1 1  1 -1 1\n");
}

/* The triangles against the geometry they come from: faces 0-3 intact as fans (c0, ci, ci+1)
 * with the polygon's normal, face 4 bent as the fan (point, ci, ci+1 mod 4) with each
 * triangle's own normal, face 5 broken and absent. */
static void check_cube_triangles(const npsoff_geometry *g, const double *tri, const double *nrm, bool moved) {
    size_t t = 0;
    for (uint32_t p = 0; p < 4; p++) {
        const npsoff_polygon *poly = &g->polygons[p];
        const uint32_t *c = g->corners + poly->first;
        for (uint32_t i = 1; i + 1 < poly->count; i++, t++) {
            assert_memory_equal(&tri[9 * t], g->vertices[c[0]], 3 * sizeof(double));
            assert_memory_equal(&tri[9 * t + 3], g->vertices[c[i]], 3 * sizeof(double));
            assert_memory_equal(&tri[9 * t + 6], g->vertices[c[i + 1]], 3 * sizeof(double));
            assert_memory_equal(&nrm[3 * t], poly->normal, 3 * sizeof(double));
        }
    }
    assert_int_equal(t, 8);
    const npsoff_polygon *bent = &g->polygons[4];
    const uint32_t *c = g->corners + bent->first;
    const double *pc = g->bends[g->bend_of[4]].point;
    int tilted = 0;
    for (uint32_t i = 0; i < 4; i++, t++) {
        assert_memory_equal(&tri[9 * t], pc, 3 * sizeof(double)); /* the apex is the moving point */
        assert_memory_equal(&tri[9 * t + 3], g->vertices[c[i]], 3 * sizeof(double));
        assert_memory_equal(&tri[9 * t + 6], g->vertices[c[(i + 1) % 4]], 3 * sizeof(double));
        const double *n = &nrm[3 * t];
        near(n[0] * n[0] + n[1] * n[1] + n[2] * n[2], 1, 1e-15, "unit normal");
        /* On the polygon's side; the triangle on the struck edge stands at right angles. */
        assert_true(n[2] >= 0);
        if (n[0] != 0 || n[1] != 0) tilted++;
    }
    if (!moved) {
        /* The point is still on the face's edge (1, 0, 1): every triangle lies in z = 1, and
         * the one on that edge has no area and takes the polygon's normal. */
        for (size_t k = 8; k < 12; k++) {
            near(nrm[3 * k], 0, 0, "flat normal x");
            near(nrm[3 * k + 1], 0, 0, "flat normal y");
            near(nrm[3 * k + 2], 1, 0, "flat normal z");
        }
    } else {
        assert_int_equal(tilted, 4);
    }
}

static void test_triangles(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4);
    npsoff_object_id id = add_ir(env, cube_two_thresholds());
    size_t n = 99;
    /* Before any blast: six intact squares, two triangles each. */
    assert_int_equal(npsoff_object_triangles(env, id, NPSOFF_FRAME_OBJECT, NULL, NULL, 0, &n), NPSOFF_OK);
    assert_int_equal(n, 12);
    npsoff_explosion_report r = explode_at(env, 2, 0, 0, 1000);
    expect_report(&r, 1, 1, 1, 4, 2, 0);
    npsoff_geometry g;
    assert_int_equal(npsoff_object_geometry(env, id, &g), NPSOFF_OK);
    assert_int_equal(g.state[4], NPSOFF_POLYGON_BENT);
    assert_int_equal(g.state[5], NPSOFF_POLYGON_BROKEN);
    near(g.bends[0].impact[0], 1, 0, "impact x");
    near(g.bends[0].impact[2], 1, 0, "impact z");
    /* The two-call pattern: 4 intact x 2 + 1 bent x 4 + 0 broken. */
    assert_int_equal(npsoff_object_triangles(env, id, NPSOFF_FRAME_OBJECT, NULL, NULL, 0, &n), NPSOFF_OK);
    assert_int_equal(n, 12);
    double tri[13 * 9], nrm[13 * 3];
    assert_int_equal(npsoff_object_triangles(env, id, NPSOFF_FRAME_OBJECT, tri, nrm, 13, &n), NPSOFF_OK);
    assert_int_equal(n, 12);
    check_cube_triangles(&g, tri, nrm, false);
    /* Every step: the point moves out along +Z, the fan follows it, the corners stay. */
    steps(env, 3, 0.01);
    assert_int_equal(npsoff_object_geometry(env, id, &g), NPSOFF_OK);
    assert_int_equal(g.nbends, 1);
    assert_true(g.bends[0].point[2] > 1);
    assert_int_equal(npsoff_object_triangles(env, id, NPSOFF_FRAME_OBJECT, tri, nrm, 12, &n), NPSOFF_OK);
    assert_int_equal(n, 12);
    check_cube_triangles(&g, tri, nrm, true);
    /* World frame: the object frame's points under npsoff_object_matrix, bit for bit, and its
     * normals under the matrix's rotation. */
    const double at[3] = {100, -3, 7}, turn[3] = {0.3, 1.1, -0.4};
    assert_int_equal(npsoff_object_set(env, id, NPSOFF_POSITION, at), NPSOFF_OK);
    assert_int_equal(npsoff_object_set(env, id, NPSOFF_ORIENTATION, turn), NPSOFF_OK);
    double m[16], wtri[12 * 9], wnrm[12 * 3];
    assert_int_equal(npsoff_object_matrix(env, id, m), NPSOFF_OK);
    assert_int_equal(npsoff_object_triangles(env, id, NPSOFF_FRAME_WORLD, wtri, wnrm, 12, &n), NPSOFF_OK);
    assert_int_equal(n, 12);
    for (size_t k = 0; k < 36; k++) {
        const double *v = &tri[3 * k];
        for (int j = 0; j < 3; j++) {
            double want = m[j] * v[0] + m[4 + j] * v[1] + m[8 + j] * v[2] + m[12 + j];
            if (wtri[3 * k + (size_t)j] != want)
                fail_msg("world point %zu.%d: got %.17g, want %.17g", k, j, wtri[3 * k + (size_t)j], want);
        }
    }
    for (size_t k = 0; k < 12; k++) {
        const double *v = &nrm[3 * k];
        for (int j = 0; j < 3; j++)
            near(wnrm[3 * k + (size_t)j], m[j] * v[0] + m[4 + j] * v[1] + m[8 + j] * v[2], 0, "world normal");
    }
    assert_true(fabs(wtri[0] - tri[0]) > 50); /* it did move */
    /* Too small: what fits is written, the rest untouched, *count the number needed. */
    double small[6 * 9], snrm[6 * 3];
    for (size_t k = 0; k < 6 * 9; k++)
        small[k] = -7;
    assert_int_equal(npsoff_object_triangles(env, id, NPSOFF_FRAME_WORLD, small, snrm, 5, &n),
                     NPSOFF_ERR_LIMIT);
    assert_int_equal(n, 12);
    assert_memory_equal(small, wtri, 5 * 9 * sizeof(double));
    assert_memory_equal(snrm, wnrm, 5 * 3 * sizeof(double));
    for (size_t k = 5 * 9; k < 6 * 9; k++)
        near(small[k], -7, 0, "past the capacity");
    /* Points only. */
    assert_int_equal(npsoff_object_triangles(env, id, NPSOFF_FRAME_WORLD, small, NULL, 1, &n),
                     NPSOFF_ERR_LIMIT);
    assert_memory_equal(small, wtri, 9 * sizeof(double));
    /* Bad arguments; a hand-made object has no triangles; a stale handle. */
    assert_int_equal(npsoff_object_triangles(env, id, NPSOFF_FRAME_WORLD, NULL, NULL, 0, NULL),
                     NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_object_triangles(env, id, (npsoff_frame)2, NULL, NULL, 0, &n),
                     NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_object_triangles(env, id, NPSOFF_FRAME_OBJECT, NULL, NULL, 3, &n),
                     NPSOFF_ERR_ARGUMENT);
    npsoff_object_def d = npsoff_object_default_def();
    npsoff_object_id bare;
    assert_int_equal(npsoff_env_add_object(env, &d, &bare), NPSOFF_OK);
    n = 99;
    assert_int_equal(npsoff_object_triangles(env, bare, NPSOFF_FRAME_WORLD, tri, nrm, 12, &n), NPSOFF_OK);
    assert_int_equal(n, 0);
    assert_int_equal(npsoff_env_remove_object(env, id), NPSOFF_OK);
    assert_int_equal(npsoff_object_triangles(env, id, NPSOFF_FRAME_OBJECT, NULL, NULL, 0, &n),
                     NPSOFF_ERR_STALE);
    assert_int_equal(npsoff_object_triangles(NULL, id, NPSOFF_FRAME_OBJECT, NULL, NULL, 0, &n),
                     NPSOFF_ERR_STALE);
    assert_int_equal(npsoff_object_triangles(env, NPSOFF_NULL_OBJECT, NPSOFF_FRAME_OBJECT, NULL, NULL, 0, &n),
                     NPSOFF_ERR_STALE);
    npsoff_env_destroy(env);
}

/* A deforming force suspended and woken between two steps while it still burns fires again
 * at the next step (waking it fires it again), though no step saw it asleep; suspended alone
 * it stays asleep and fires nothing. */
static void test_rewake_while_burning(void **state) {
    (void)state;
    char *t = cube_text("", blast_force);
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4);
    npsoff_object_id id = add_ir(env, compile(t));
    free(t);
    npsoff_force_id f = npsoff_object_find_force(env, id, "blast");
    npsoff_deform_stats ds;
    steps(env, 1, 0.01);
    npsoff_env_deform_stats_get(env, &ds);
    assert_int_equal(ds.explosions, 1);
    steps(env, 1, 0.01); /* burning: no second fire */
    npsoff_env_deform_stats_get(env, &ds);
    assert_int_equal(ds.explosions, 1);
    assert_false(npsoff_force_asleep(env, f));
    assert_int_equal(npsoff_force_suspend(env, f), NPSOFF_OK);
    assert_int_equal(npsoff_force_wake(env, f), NPSOFF_OK);
    steps(env, 1, 0.01);
    npsoff_env_deform_stats_get(env, &ds);
    assert_int_equal(ds.explosions, 2);
    assert_int_equal(ds.total.bent, 2);
    /* It burns its whole duration again from the second fire: 5 steps of 0.01 s. */
    steps(env, 3, 0.01);
    assert_false(npsoff_force_asleep(env, f));
    steps(env, 1, 0.01);
    assert_true(npsoff_force_asleep(env, f));
    npsoff_env_deform_stats_get(env, &ds);
    assert_int_equal(ds.explosions, 2);
    /* Woken, then suspended before a step: it never fires. */
    assert_int_equal(npsoff_force_wake(env, f), NPSOFF_OK);
    assert_int_equal(npsoff_force_suspend(env, f), NPSOFF_OK);
    steps(env, 3, 0.01);
    npsoff_env_deform_stats_get(env, &ds);
    assert_int_equal(ds.explosions, 2);
    npsoff_env_destroy(env);
}

/* ---- the step allocates nothing ---- */

/* After an explosion that broke, bent and pushed, stepping (shards flying, a bend springing, a
 * force burning out), reading the geometry and the shards make no allocation at all. */
static void test_step_allocates_nothing(void **state) {
    (void)state;
    char *t = cube_text("", blast_force);
    npsoff_ir *ir = compile(t);
    free(t);
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4);
    add_gravity(env);
    npsoff_object_id id = add_ir(env, ir);
    npsoff_object_id other = add_ir(env, cube(""));
    const double away[3] = {0, 0, 50};
    assert_int_equal(npsoff_object_set(env, other, NPSOFF_POSITION, away), NPSOFF_OK);
    tu_oom_begin(false);             /* counts the allocations, refuses none */
    steps(env, 1, 0.01);             /* the file's force fires: this step may allocate */
    explode_at(env, 2, 0, 50, 1000); /* breaks the other cube's +X face */
    unsigned long before = tu_oom()->calls;
    for (int k = 0; k < 100; k++) {
        assert_int_equal(npsoff_env_step(env, 0.01), NPSOFF_OK);
        npsoff_geometry g;
        npsoff_shard_view v;
        assert_int_equal(npsoff_object_geometry(env, id, &g), NPSOFF_OK);
        assert_int_equal(npsoff_env_shards(env, &v), NPSOFF_OK);
        double tri[14 * 9], nrm[14 * 3];
        size_t ntri;
        assert_int_equal(npsoff_object_triangles(env, id, NPSOFF_FRAME_WORLD, tri, nrm, 14, &ntri),
                         NPSOFF_OK);
        assert_int_equal(ntri, 12 + 2 * g.nbends); /* +X bent (4) or intact again (2) */
    }
    assert_int_equal(tu_oom()->calls, before);
    npsoff_set_allocator(NULL);
    npsoff_deform_stats ds;
    npsoff_env_deform_stats_get(env, &ds);
    assert_int_equal(ds.explosions, 2);
    assert_int_equal(ds.shards, 2);
    assert_true(npsoff_force_asleep(env, npsoff_object_find_force(env, id, "blast")));
    npsoff_env_destroy(env);
}

/* ---- determinism ---- */

typedef struct run_result {
    double mass, com[3], v[3], w[3];
    size_t nshards, nbends;
    double *shards; /* 9 + 3 + 3 per shard */
    npsoff_bend bends[8];
} run_result;

static run_result run_scenario(void) {
    char *t = cube_text("", blast_force);
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4);
    add_gravity(env);
    npsoff_global_def drag = npsoff_global_default_def();
    drag.type = NPSOFF_DRAG;
    drag.quadratic_drag = 0.01;
    assert_int_equal(npsoff_env_add_global(env, &drag, NULL), NPSOFF_OK);
    npsoff_object_id id = add_ir(env, compile(t));
    free(t);
    const double w[3] = {0.2, -0.5, 1.3}, v[3] = {3, 1, -2};
    assert_int_equal(npsoff_object_set(env, id, NPSOFF_ANGULAR_VELOCITY, w), NPSOFF_OK);
    assert_int_equal(npsoff_object_set(env, id, NPSOFF_LINEAR_VELOCITY, v), NPSOFF_OK);
    steps(env, 7, 0.01);
    npsoff_explosion_def e = npsoff_explosion_default_def();
    e.origin[0] = 2.5, e.origin[1] = 0.3, e.origin[2] = -0.2;
    e.magnitude = 700;
    e.shard_max_edge = 0.7;
    assert_int_equal(npsoff_env_explode(env, &e, NULL), NPSOFF_OK);
    steps(env, 50, 0.01);
    run_result r;
    memset(&r, 0, sizeof r);
    assert_int_equal(npsoff_object_mass(env, id, &r.mass), NPSOFF_OK);
    assert_int_equal(npsoff_object_get(env, id, NPSOFF_CENTER_OF_MASS, r.com), NPSOFF_OK);
    assert_int_equal(npsoff_object_get(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, r.v), NPSOFF_OK);
    assert_int_equal(npsoff_object_get(env, id, NPSOFF_ANGULAR_VELOCITY, r.w), NPSOFF_OK);
    npsoff_shard_view sv;
    assert_int_equal(npsoff_env_shards(env, &sv), NPSOFF_OK);
    r.nshards = sv.count;
    r.shards = malloc(sv.count * 15 * sizeof(double) + 1);
    for (size_t i = 0; i < sv.count; i++) {
        memcpy(&r.shards[15 * i], &sv.triangles[9 * i], 9 * sizeof(double));
        const double rest[6] = {sv.px[i], sv.py[i], sv.pz[i], sv.vx[i], sv.vy[i], sv.vz[i]};
        memcpy(&r.shards[15 * i + 9], rest, sizeof rest);
    }
    npsoff_geometry g;
    assert_int_equal(npsoff_object_geometry(env, id, &g), NPSOFF_OK);
    r.nbends = g.nbends;
    assert_true(g.nbends <= 8);
    memcpy(r.bends, g.bends, g.nbends * sizeof *g.bends);
    npsoff_env_destroy(env);
    return r;
}

static void test_deterministic(void **state) {
    (void)state;
    run_result a = run_scenario(), b = run_scenario();
    assert_true(a.nshards > 2);
    assert_int_equal(a.nshards, b.nshards);
    assert_int_equal(a.nbends, b.nbends);
    assert_memory_equal(a.shards, b.shards, a.nshards * 15 * sizeof(double));
    assert_memory_equal(a.bends, b.bends, a.nbends * sizeof *a.bends);
    assert_true(a.mass == b.mass);
    assert_memory_equal(a.com, b.com, sizeof a.com);
    assert_memory_equal(a.v, b.v, sizeof a.v);
    assert_memory_equal(a.w, b.w, sizeof a.w);
    free(a.shards);
    free(b.shards);
}

/* ---- invalid input and removal ---- */

static void test_invalid_and_removal(void **state) {
    (void)state;
    npsoff_env_def ed = npsoff_env_default_def();
    npsoff_env *env = NULL;
    ed.shard_max_edge = -1;
    assert_int_equal(npsoff_env_create(&ed, &env), NPSOFF_ERR_ARGUMENT);
    ed.shard_max_edge = NAN;
    assert_int_equal(npsoff_env_create(&ed, &env), NPSOFF_ERR_ARGUMENT);
    assert_null(env);
    env = env_new(NPSOFF_INTEGRATOR_SEMI_IMPLICIT);
    npsoff_explosion_def e = npsoff_explosion_default_def();
    npsoff_explosion_report r;
    assert_int_equal(npsoff_env_explode(NULL, &e, &r), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_env_explode(env, NULL, &r), NPSOFF_ERR_ARGUMENT);
    e.magnitude = NAN;
    assert_int_equal(npsoff_env_explode(env, &e, &r), NPSOFF_ERR_ARGUMENT);
    e.magnitude = 1;
    e.origin[1] = INFINITY;
    assert_int_equal(npsoff_env_explode(env, &e, &r), NPSOFF_ERR_ARGUMENT);
    e.origin[1] = 0;
    e.duration = 0;
    assert_int_equal(npsoff_env_explode(env, &e, &r), NPSOFF_ERR_ARGUMENT);
    e.duration = 0.1;
    e.shard_max_edge = -0.5;
    assert_int_equal(npsoff_env_explode(env, &e, &r), NPSOFF_ERR_ARGUMENT);
    e.shard_max_edge = INFINITY;
    assert_int_equal(npsoff_env_explode(env, &e, NULL), NPSOFF_OK);
    npsoff_geometry g;
    assert_int_equal(npsoff_object_geometry(env, NPSOFF_NULL_OBJECT, &g), NPSOFF_ERR_STALE);
    assert_int_equal(npsoff_env_shards(NULL, NULL), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_env_clear_shards(NULL), NPSOFF_ERR_ARGUMENT);
    npsoff_deform_stats ds;
    npsoff_env_deform_stats_get(NULL, &ds);
    assert_int_equal(ds.explosions, 0);
    /* A hand-made object has no geometry. */
    npsoff_object_def d = npsoff_object_default_def();
    npsoff_object_id bare;
    assert_int_equal(npsoff_env_add_object(env, &d, &bare), NPSOFF_OK);
    assert_int_equal(npsoff_object_geometry(env, bare, &g), NPSOFF_OK);
    assert_int_equal(g.npolygons, 0);
    assert_null(g.state);
    /* Before any blast the geometry is the IR's, all intact. */
    npsoff_object_id a = add_ir(env, cube("")), b = add_ir(env, cube(""));
    assert_int_equal(npsoff_object_geometry(env, a, &g), NPSOFF_OK);
    assert_int_equal(g.npolygons, 6);
    assert_null(g.state);
    const double away[3] = {0, 30, 0};
    assert_int_equal(npsoff_object_set(env, b, NPSOFF_POSITION, away), NPSOFF_OK);
    /* Both bending, then one removed while bending, the other while its shards fly. */
    explode_at(env, 6, 0, 0, 1000);
    explode_at(env, 6, 30, 0, 1000);
    assert_int_equal(npsoff_env_remove_object(env, a), NPSOFF_OK);
    assert_int_equal(npsoff_object_geometry(env, a, &g), NPSOFF_ERR_STALE);
    steps(env, 3, 0.01);
    assert_int_equal(npsoff_object_geometry(env, b, &g), NPSOFF_OK);
    assert_int_equal(g.nbends, 1);
    explode_at(env, 2, 30, 0, 1000);
    assert_int_equal(npsoff_env_remove_object(env, b), NPSOFF_OK);
    steps(env, 3, 0.01);
    npsoff_shard_view v;
    assert_int_equal(npsoff_env_shards(env, &v), NPSOFF_OK);
    assert_int_equal(v.count, 2);
    assert_false(npsoff_object_valid(env, v.object[0]));
    npsoff_env_deform_stats_get(env, &ds);
    assert_int_equal(ds.bends, 0);
    npsoff_env_destroy(env);
}

/* ---- out of memory ---- */

/* An explosion with the Nth allocation and all after it refused, for N = 1, 2, ... until one
 * needs no refusal: it either succeeds or returns NPSOFF_ERR_NOMEM having changed nothing (no
 * shard, no polygon state, the same mass), and nothing leaks.  Then the same for a deforming
 * force firing in a step: the step fails before anything moves and the next one fires it (or,
 * when the contact's reservation was the one refused, has fired it). */
static void test_out_of_memory(void **state) {
    (void)state;
    char *text = cube_text("", blast_force);
    unsigned long target;
    int failures = 0;
    for (target = 1; target < 1000; target++) {
        tu_oom_begin(false);
        npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4);
        npsoff_object_id id = add_ir(env, cube(""));
        npsoff_explosion_def e = npsoff_explosion_default_def();
        e.origin[0] = 2;
        e.magnitude = 1000;
        e.shard_max_edge = 0.5;
        tu_oom_refuse_from(target);
        npsoff_explosion_report r;
        npsoff_status st = npsoff_env_explode(env, &e, &r);
        tu_oom()->target = 0;
        double mass;
        assert_int_equal(npsoff_object_mass(env, id, &mass), NPSOFF_OK);
        npsoff_shard_view v;
        assert_int_equal(npsoff_env_shards(env, &v), NPSOFF_OK);
        npsoff_geometry g;
        assert_int_equal(npsoff_object_geometry(env, id, &g), NPSOFF_OK);
        npsoff_deform_stats ds;
        npsoff_env_deform_stats_get(env, &ds);
        if (st == NPSOFF_OK) {
            assert_int_equal(r.broke, 1);
            assert_int_equal(v.count, r.shards_made);
            near(mass, 6 - FACE, 1e-13, "mass");
        } else {
            assert_int_equal(st, NPSOFF_ERR_NOMEM);
            failures++;
            assert_int_equal(r.broke + r.shards_made, 0);
            assert_int_equal(v.count, 0);
            assert_true(mass == 6);
            assert_true(g.state == NULL || g.nbroken == 0);
            assert_int_equal(ds.explosions, 0);
        }
        npsoff_env_destroy(env);
        tu_oom_end("allocation", target);
        if (st == NPSOFF_OK && tu_oom()->calls < target) break;
    }
    assert_true(failures > 5 && target < 1000);
    print_message("explosion out of memory: each of %lu allocations refused in turn, no leak\n", target - 1);

    for (target = 1; target < 1000; target++) {
        tu_oom_begin(false);
        npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4);
        npsoff_object_id id = add_ir(env, compile(text));
        double p0[3], p1[3];
        assert_int_equal(npsoff_object_get(env, id, NPSOFF_POSITION, p0), NPSOFF_OK);
        tu_oom_refuse_from(target);
        npsoff_status st = npsoff_env_step(env, 0.01);
        tu_oom()->target = 0;
        npsoff_env_stats es;
        npsoff_env_stats_get(env, &es);
        npsoff_deform_stats ds;
        npsoff_env_deform_stats_get(env, &ds);
        assert_int_equal(npsoff_object_get(env, id, NPSOFF_POSITION, p1), NPSOFF_OK);
        if (st != NPSOFF_OK) {
            /* Nothing has moved.  The force fires first, then the contact reserves (the cube
             * collides as its box): refused there, the explosion has happened and the next
             * step does not fire it again (docs/contact.md section 1). */
            assert_int_equal(st, NPSOFF_ERR_NOMEM);
            assert_int_equal(es.steps, 0);
            assert_memory_equal(p0, p1, sizeof p0);
            assert_true(ds.explosions <= 1);
            assert_int_equal(npsoff_env_step(env, 0.01), NPSOFF_OK); /* fires now, or has */
            npsoff_env_deform_stats_get(env, &ds);
        }
        assert_int_equal(ds.explosions, 1);
        assert_int_equal(ds.bends, 1);
        npsoff_env_destroy(env);
        tu_oom_end("step allocation", target);
        if (st == NPSOFF_OK && tu_oom()->calls < target) break;
    }
    assert_true(target > 2 && target < 1000);
    free(text);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_three_distances),
        cmocka_unit_test(test_threshold_edges),
        cmocka_unit_test(test_shard_counts_and_mass),
        cmocka_unit_test(test_mass_properties_after_break),
        cmocka_unit_test(test_inertia_of_other_bodies),
        cmocka_unit_test(test_conservation_through_breaks),
        cmocka_unit_test(test_blast_moves_body),
        cmocka_unit_test(test_blast_extremes),
        cmocka_unit_test(test_shards_fall),
        cmocka_unit_test(test_shards_drag_and_bare_body),
        cmocka_unit_test(test_bend_underdamped),
        cmocka_unit_test(test_bend_default_critical),
        cmocka_unit_test(test_bend_then_break),
        cmocka_unit_test(test_local_force_fires),
        cmocka_unit_test(test_local_force_by_hand),
        cmocka_unit_test(test_step_allocates_nothing),
        cmocka_unit_test(test_deterministic),
        cmocka_unit_test(test_invalid_and_removal),
        cmocka_unit_test(test_out_of_memory),
        cmocka_unit_test(test_triangles),
        cmocka_unit_test(test_rewake_while_burning),
    };
    int rc = cmocka_run_group_tests_name("deform", tests, NULL, NULL);
    npsoff_shutdown();
    return rc;
}
