/* test_control.c - controls and mappings in the runtime (include/npsoff/runtime.h, runtime/
 * control.c; formats/npsoff.md section 11.2): a deflection gives the force change the matrices
 * say, computed by hand; the control clamped to its range and the result to the origin box and
 * the magnitude constraints; key poses at, between and beyond their keys; several mappings of
 * one force summed; a control change re-summing the resultant; stale handles; objects from
 * text and from .offb; bad definitions; and out-of-memory at every allocation. */
#include "testutil.h"

#include <float.h>
#include <math.h>
#include <stdbool.h>
#include <stdlib.h>

#include "npsoff/compiler.h"
#include "npsoff/formats.h"
#include "npsoff/ir.h"
#include "npsoff/load.h"
#include "npsoff/runtime.h"

/* ---- helpers ---- */

/* Exact comparison: every expectation below is computed by hand in numbers a double holds. */
static void eq3(const double got[3], double x, double y, double z, const char *what) {
    const double want[3] = {x, y, z};
    for (int k = 0; k < 3; k++)
        if (!(got[k] == want[k]))
            fail_msg("%s[%d]: got %.17g, want %.17g (all: %.17g %.17g %.17g)", what, k, got[k], want[k],
                     got[0], got[1], got[2]);
}

static void near3(const double got[3], double x, double y, double z, double tol, const char *what) {
    const double want[3] = {x, y, z};
    for (int k = 0; k < 3; k++)
        if (!(fabs(got[k] - want[k]) <= tol))
            fail_msg("%s[%d]: got %.17g, want %.17g (within %g)", what, k, got[k], want[k], tol);
}

static void set3(double v[3], double x, double y, double z) { v[0] = x, v[1] = y, v[2] = z; }

static npsoff_env *env_new(void) {
    npsoff_env_def d = npsoff_env_default_def();
    d.integrator = NPSOFF_INTEGRATOR_SEMI_IMPLICIT;
    d.threads = 1;
    npsoff_env *env = NULL;
    assert_int_equal(npsoff_env_create(&d, &env), NPSOFF_OK);
    return env;
}

/* A 2 kg body at rest, inertia the identity, no gravity. */
static npsoff_object_id body(npsoff_env *env) {
    npsoff_object_def d = npsoff_object_default_def();
    d.mass = 2;
    npsoff_object_id id;
    assert_int_equal(npsoff_env_add_object(env, &d, &id), NPSOFF_OK);
    return id;
}

/* The aileron of these tests: 100 N up at (1, 0, 0), magnitude 0 .. 1000 N, the origin free
 * to move in the box (0, 0, 0) .. (2, 0, 0). */
static npsoff_force_id aileron(npsoff_env *env, npsoff_object_id obj) {
    npsoff_force_def f = npsoff_force_default_def();
    f.name = "aileron";
    set3(f.origin, 1, 0, 0);
    set3(f.origin_low, 0, 0, 0);
    set3(f.origin_high, 2, 0, 0);
    set3(f.direction, 0, 1, 0);
    f.magnitude = 100;
    f.magnitude_low = 0;
    f.magnitude_high = 1000;
    npsoff_force_id id;
    assert_int_equal(npsoff_object_add_force(env, obj, &f, &id), NPSOFF_OK);
    return id;
}

/* A stick turning +-1 rad about each axis and sliding +-1 m along each. */
static npsoff_control_id stick(npsoff_env *env, npsoff_object_id obj, const char *name) {
    npsoff_control_def c = npsoff_control_default_def();
    c.name = name;
    for (int k = 0; k < 3; k++) {
        c.rotation_lower[k] = c.translation_lower[k] = -1;
        c.rotation_upper[k] = c.translation_upper[k] = 1;
    }
    npsoff_control_id id;
    assert_int_equal(npsoff_object_add_control(env, obj, &c, &id), NPSOFF_OK);
    assert_false(npsoff_control_is_null(id));
    return id;
}

static void mat(double m[9], double a, double b, double c, double d, double e, double f, double g, double h,
                double i) {
    m[0] = a, m[1] = b, m[2] = c, m[3] = d, m[4] = e, m[5] = f, m[6] = g, m[7] = h, m[8] = i;
}

static npsoff_mapping_id map(npsoff_env *env, npsoff_object_id obj, const npsoff_mapping_def *d) {
    npsoff_mapping_id id;
    assert_int_equal(npsoff_object_add_mapping(env, obj, d, &id), NPSOFF_OK);
    assert_false(npsoff_mapping_is_null(id));
    return id;
}

static void pose(npsoff_env *env, npsoff_control_id c, const double *t, const double *r, bool want_clamped) {
    bool clamped = !want_clamped;
    assert_int_equal(npsoff_control_set_pose(env, c, t, r, &clamped), NPSOFF_OK);
    assert_int_equal(clamped, want_clamped);
}

static void applied(const npsoff_env *env, npsoff_force_id f, double o[3], double v[3]) {
    assert_int_equal(npsoff_force_applied(env, f, o, v), NPSOFF_OK);
}

/* ---- the matrices ---- */

/* A deflection (0.5, 0, -0.25) rad and a slide (0, 0.5, 0) m through all four matrices:
 *   Ro dr = (0.5 * 0.5, 0, 0)                           = (0.25, 0, 0)
 *   To dt = (0, 0, 0) (To is zero)
 *   Rv dr = (0.5 - 0.75, 2 - 1.5, 3.5 - 2.25)           = (-0.25, 0.5, 1.25)
 *   Tv dt = (0, 10 * 0.5, 0)                            = (0, 5, 0)
 * so origin = (1.25, 0, 0) and F = (0, 100, 0) + (-0.25, 5.5, 1.25) = (-0.25, 105.5, 1.25),
 * whose length (about 105.5) is within 0 .. 1000: applied as it is. */
static void test_matrices(void **state) {
    (void)state;
    npsoff_env *env = env_new();
    npsoff_object_id obj = body(env);
    npsoff_force_id f = aileron(env, obj);
    npsoff_control_id c = stick(env, obj, "stick");
    npsoff_mapping_def d = npsoff_mapping_default_def();
    d.control = c;
    d.force = f;
    mat(d.rot_to_force_origin, 0.5, 0, 0, 0, 0, 0, 0, 0, 0);
    mat(d.rot_to_force_vector, 1, 2, 3, 4, 5, 6, 7, 8, 9);
    mat(d.trans_to_force_vector, 0, 0, 0, 0, 10, 0, 0, 0, 0);
    map(env, obj, &d);

    double o[3], v[3];
    applied(env, f, o, v); /* at neutral: the force's own */
    eq3(o, 1, 0, 0, "neutral origin");
    eq3(v, 0, 100, 0, "neutral vector");

    double r[3] = {0.5, 0, -0.25}, t[3] = {0, 0.5, 0};
    pose(env, c, t, r, false);
    applied(env, f, o, v);
    eq3(o, 1.25, 0, 0, "origin");
    eq3(v, -0.25, 105.5, 1.25, "vector");

    /* the force's definition is its neutral, unchanged */
    npsoff_force_def def;
    assert_int_equal(npsoff_force_get_def(env, f, &def), NPSOFF_OK);
    eq3(def.origin, 1, 0, 0, "def origin");
    assert_true(def.magnitude == 100);

    /* changing the neutral moves the mapped force with it: F0 = (0, 200, 0) */
    assert_int_equal(npsoff_force_set_magnitude(env, f, 200), NPSOFF_OK);
    applied(env, f, o, v);
    eq3(v, -0.25, 205.5, 1.25, "vector after set_magnitude");
    double o2[3] = {0.5, 0, 0};
    assert_int_equal(npsoff_force_set_origin(env, f, o2), NPSOFF_OK);
    applied(env, f, o, v);
    eq3(o, 0.75, 0, 0, "origin after set_origin");

    /* only the translation: the rotation stays */
    double t2[3] = {0, -0.5, 0};
    pose(env, c, t2, NULL, false);
    double gt[3], gr[3];
    assert_int_equal(npsoff_control_get_pose(env, c, gt, gr), NPSOFF_OK);
    eq3(gt, 0, -0.5, 0, "translation");
    eq3(gr, 0.5, 0, -0.25, "rotation kept");
    applied(env, f, o, v);
    eq3(v, -0.25, 195.5, 1.25, "vector after the slide back");

    /* back to neutral: exactly the force's own again */
    double zero[3] = {0, 0, 0};
    pose(env, c, zero, zero, false);
    applied(env, f, o, v);
    eq3(o, 0.5, 0, 0, "origin at neutral");
    eq3(v, 0, 200, 0, "vector at neutral");
    npsoff_env_destroy(env);
}

/* The control's neutral need not be zero: the change is taken from it. */
static void test_change_from_neutral(void **state) {
    (void)state;
    npsoff_env *env = env_new();
    npsoff_object_id obj = body(env);
    npsoff_force_id f = aileron(env, obj);
    npsoff_control_def cd = npsoff_control_default_def();
    set3(cd.translation, 0.25, 0, 0);
    set3(cd.translation_upper, 1, 0, 0);
    npsoff_control_id c;
    assert_int_equal(npsoff_object_add_control(env, obj, &cd, &c), NPSOFF_OK);
    double gt[3];
    assert_int_equal(npsoff_control_get_pose(env, c, gt, NULL), NPSOFF_OK);
    eq3(gt, 0.25, 0, 0, "starts at neutral");
    npsoff_mapping_def d = npsoff_mapping_default_def();
    d.control = c;
    d.force = f;
    mat(d.trans_to_force_vector, 0, 0, 0, 400, 0, 0, 0, 0, 0);
    map(env, obj, &d);
    double o[3], v[3], t[3] = {0.75, 0, 0};
    pose(env, c, t, NULL, false);
    applied(env, f, o, v);
    eq3(v, 0, 300, 0, "100 + 400 * (0.75 - 0.25)");
    set3(t, 0, 0, 0);
    pose(env, c, t, NULL, false);
    applied(env, f, o, v);
    eq3(v, 0, 0, 0, "100 + 400 * (0 - 0.25)");
    npsoff_env_destroy(env);
}

/* ---- clamping ---- */

static void test_control_clamped(void **state) {
    (void)state;
    npsoff_env *env = env_new();
    npsoff_object_id obj = body(env);
    npsoff_force_id f = aileron(env, obj);
    npsoff_control_id c = stick(env, obj, "stick");
    npsoff_mapping_def d = npsoff_mapping_default_def();
    d.control = c;
    d.force = f;
    mat(d.rot_to_force_vector, 0, 0, 0, 100, 0, 0, 0, 0, 0);
    map(env, obj, &d);

    double r[3] = {3, 0, -2}, gr[3], o[3], v[3];
    pose(env, c, NULL, r, true);
    assert_int_equal(npsoff_control_get_pose(env, c, NULL, gr), NPSOFF_OK);
    eq3(gr, 1, 0, -1, "clamped to the range");
    applied(env, f, o, v);
    eq3(v, 0, 200, 0, "100 + 100 * 1");

    set3(r, -0.5, 0.25, 1);
    pose(env, c, NULL, r, false); /* at the limit is not clamped */
    applied(env, f, o, v);
    eq3(v, 0, 50, 0, "100 - 100 * 0.5");

    /* NaN or infinity anywhere changes nothing */
    double bad[3] = {0, NAN, 0}, inf[3] = {INFINITY, 0, 0}, t[3] = {0, 0, 0};
    bool clamped = true;
    assert_int_equal(npsoff_control_set_pose(env, c, NULL, bad, &clamped), NPSOFF_ERR_ARGUMENT);
    assert_false(clamped);
    assert_int_equal(npsoff_control_set_pose(env, c, inf, r, NULL), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_control_set_pose(env, c, t, inf, NULL), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_control_get_pose(env, c, t, gr), NPSOFF_OK);
    eq3(gr, -0.5, 0.25, 1, "unchanged rotation");
    eq3(t, 0, 0, 0, "unchanged translation");
    applied(env, f, o, v);
    eq3(v, 0, 50, 0, "unchanged force");

    /* the default control cannot move at all */
    npsoff_control_id fixed;
    npsoff_control_def fd = npsoff_control_default_def();
    assert_int_equal(npsoff_object_add_control(env, obj, &fd, &fixed), NPSOFF_OK);
    set3(r, 0.1, 0, 0);
    pose(env, fixed, r, r, true);
    assert_int_equal(npsoff_control_get_pose(env, fixed, t, gr), NPSOFF_OK);
    eq3(t, 0, 0, 0, "fixed translation");
    eq3(gr, 0, 0, 0, "fixed rotation");
    npsoff_env_destroy(env);
}

/* The origin is clamped into its box and |F| into the constraints, along F. */
static void test_result_clamped(void **state) {
    (void)state;
    npsoff_env *env = env_new();
    npsoff_object_id obj = body(env);
    npsoff_force_id f = aileron(env, obj);
    npsoff_control_id c = stick(env, obj, "stick");
    npsoff_mapping_def d = npsoff_mapping_default_def();
    d.control = c;
    d.force = f;
    mat(d.trans_to_force_origin, 4, 0, 0, 0, 4, 0, 0, 0, 0); /* x and y of the origin */
    mat(d.trans_to_force_vector, 1200, 0, 0, 0, 3000, 0, 0, 0, 0);
    map(env, obj, &d);

    /* origin (1 + 4, 0 + 2, 0) -> (2, 0, 0), the box's corner; F = (1200, 100 + 1500, 0),
     * |F| = 2000 -> 1000 along (0.6, 0.8, 0) */
    double t[3] = {1, 0.5, 0}, o[3], v[3];
    pose(env, c, t, NULL, false);
    applied(env, f, o, v);
    eq3(o, 2, 0, 0, "origin clamped into the box");
    near3(v, 600, 800, 0, 1e-12, "magnitude clamped along F");
    /* F = (0, 100 - 3000 * 0.25, 0) = (0, -650, 0): within 0 .. 1000, pointing down */
    set3(t, 0, -0.25, 0);
    pose(env, c, t, NULL, false);
    applied(env, f, o, v);
    eq3(o, 1, 0, 0, "origin 1 + 0, y 0 - 1 clamped to 0");
    eq3(v, 0, -650, 0, "direction follows F");
    /* F = (0, 100 - 1500, 0): 1000 N down */
    set3(t, 0, -0.5, 0);
    pose(env, c, t, NULL, false);
    applied(env, f, o, v);
    eq3(v, 0, -1000, 0, "clamped, pointing down");

    /* a lower constraint: |F| at least 50 */
    assert_int_equal(npsoff_force_set_magnitude_range(env, f, 50, 1000), NPSOFF_OK);
    /* F = (0, 100 - 3000 * 0.04, 0) = (0, -20, 0): |F| 20 -> 50 along -Y (0.04 is not exact in
     * binary: -20 to 1e-12) */
    set3(t, 0, -0.04, 0);
    pose(env, c, t, NULL, false);
    applied(env, f, o, v);
    near3(v, 0, -50, 0, 1e-12, "raised to the lower constraint");
    /* F exactly zero: the direction is the force's own, +Y, and |F| the lower bound */
    assert_int_equal(npsoff_force_set_magnitude(env, f, 0), NPSOFF_OK);
    set3(t, 0, 0, 0);
    pose(env, c, t, NULL, false);
    applied(env, f, o, v);
    eq3(v, 0, 50, 0, "zero F: the lower bound along the force's direction");
    npsoff_env_destroy(env);
}

/* A signed range bounds the length: [-5000, 5000] lets |F| reach 5000 either way. */
static void test_signed_constraints(void **state) {
    (void)state;
    npsoff_env *env = env_new();
    npsoff_object_id obj = body(env);
    npsoff_force_def fd = npsoff_force_default_def();
    set3(fd.origin, -4, 2, 0);
    set3(fd.direction, 0, 0, 1);
    fd.magnitude_low = -5000;
    fd.magnitude_high = 5000;
    npsoff_force_id rudder;
    assert_int_equal(npsoff_object_add_force(env, obj, &fd, &rudder), NPSOFF_OK);
    npsoff_control_id pedals = stick(env, obj, "pedals");
    npsoff_mapping_def d = npsoff_mapping_default_def();
    d.control = pedals;
    d.force = rudder;
    mat(d.rot_to_force_vector, 0, 0, 0, 0, 0, 0, 0, 8000, 0);
    map(env, obj, &d);
    double r[3] = {0, -0.75, 0}, o[3], v[3];
    pose(env, pedals, NULL, r, false);
    applied(env, rudder, o, v);
    eq3(v, 0, 0, -5000, "-6000 N along Z: 5000 N along -Z");
    set3(r, 0, 0.5, 0);
    pose(env, pedals, NULL, r, false);
    applied(env, rudder, o, v);
    eq3(v, 0, 0, 4000, "4000 N along +Z");
    npsoff_env_destroy(env);
}

/* ---- key poses ---- */

/* The elevator of formats/npsoff.md 11.2, in radians: keys at pitch -0.25, 0, 0.125, 0.25. */
static const npsoff_mapping_key elevator_keys[] = {
    {-0.25, {-6, 0, 0}, {0, -4000, 0}},
    {0, {-6, 0, 0}, {0, 0, 0}},
    {0.125, {-6.5, 0, 0}, {0, 2000, 0}},
    {0.25, {-7, 0, 0}, {0, 2500, 0}},
};

static npsoff_force_id elevator(npsoff_env *env, npsoff_object_id obj, double magnitude) {
    npsoff_force_def fd = npsoff_force_default_def();
    fd.name = "elevator";
    set3(fd.origin, -6, 0, 0);
    set3(fd.origin_low, -8, 0, 0);
    set3(fd.origin_high, -5, 0, 0);
    set3(fd.direction, 0, 1, 0);
    fd.magnitude = magnitude;
    npsoff_force_id f;
    assert_int_equal(npsoff_object_add_force(env, obj, &fd, &f), NPSOFF_OK);
    return f;
}

static void expect_pitch(npsoff_env *env, npsoff_control_id c, npsoff_force_id f, double pitch, double ox,
                         double fy) {
    double r[3] = {0, 0, pitch}, o[3], v[3];
    char what[64];
    assert_int_equal(npsoff_control_set_pose(env, c, NULL, r, NULL), NPSOFF_OK);
    applied(env, f, o, v);
    snprintf(what, sizeof what, "origin at pitch %g", pitch);
    eq3(o, ox, 0, 0, what);
    snprintf(what, sizeof what, "vector at pitch %g", pitch);
    eq3(v, 0, fy, 0, what);
}

static void test_keys(void **state) {
    (void)state;
    npsoff_env *env = env_new();
    npsoff_object_id obj = body(env);
    npsoff_force_id f = elevator(env, obj, 0);
    npsoff_control_id c = stick(env, obj, "stick");
    npsoff_mapping_def d = npsoff_mapping_default_def();
    d.control = c;
    d.force = f;
    d.key_axis = NPSOFF_KEY_ROT_PITCH;
    d.keys = elevator_keys;
    d.nkeys = 4;
    map(env, obj, &d);

    /* at the keys: exactly the key poses */
    expect_pitch(env, c, f, -0.25, -6, -4000);
    expect_pitch(env, c, f, 0, -6, 0);
    expect_pitch(env, c, f, 0.125, -6.5, 2000);
    expect_pitch(env, c, f, 0.25, -7, 2500);
    /* between: halfway is the mean; a quarter of the way from 0 to 0.125 */
    expect_pitch(env, c, f, -0.125, -6, -2000);
    expect_pitch(env, c, f, 0.0625, -6.25, 1000);
    expect_pitch(env, c, f, 0.1875, -6.75, 2250);
    expect_pitch(env, c, f, 0.03125, -6.125, 500);
    /* beyond the keys (the control reaches +-1): held at the end keys */
    expect_pitch(env, c, f, -1, -6, -4000);
    expect_pitch(env, c, f, 0.5, -7, 2500);
    /* the other axes do not matter to a pitch key */
    double r[3] = {0.9, -0.9, 0.0625}, t[3] = {1, 1, 1}, o[3], v[3];
    pose(env, c, t, r, false);
    applied(env, f, o, v);
    eq3(v, 0, 1000, 0, "roll, yaw and translation ignored");

    /* one keyed mapping alone puts the force exactly at its poses, whatever its neutral */
    assert_int_equal(npsoff_force_set_magnitude(env, f, 777), NPSOFF_OK);
    applied(env, f, o, v);
    eq3(v, 0, 1000, 0, "the neutral does not show through one keyed mapping");
    eq3(o, -6.25, 0, 0, "nor does its origin");
    npsoff_env_destroy(env);
}

/* A translation key, on y. */
static void test_translation_keys(void **state) {
    (void)state;
    npsoff_env *env = env_new();
    npsoff_object_id obj = body(env);
    npsoff_force_def fd = npsoff_force_default_def();
    npsoff_force_id engine;
    assert_int_equal(npsoff_object_add_force(env, obj, &fd, &engine), NPSOFF_OK);
    npsoff_control_id throttle = stick(env, obj, "throttle");
    static const npsoff_mapping_key keys[] = {
        {0, {0, 0, 0}, {0, 0, 0}}, {0.5, {0, 0, 0}, {6000, 0, 0}}, {1, {0, 0, 0}, {8000, 0, 0}}};
    npsoff_mapping_def d = npsoff_mapping_default_def();
    d.control = throttle;
    d.force = engine;
    d.key_axis = NPSOFF_KEY_TRANS_Y;
    d.keys = keys;
    d.nkeys = 3;
    map(env, obj, &d);
    double t[3] = {0, 0.25, 0}, o[3], v[3];
    pose(env, throttle, t, NULL, false);
    applied(env, engine, o, v);
    eq3(v, 3000, 0, 0, "a quarter: half of the first segment");
    set3(t, 0, 0.75, 0);
    pose(env, throttle, t, NULL, false);
    applied(env, engine, o, v);
    eq3(v, 7000, 0, 0, "three quarters");
    set3(t, 0, -1, 0);
    pose(env, throttle, t, NULL, false);
    applied(env, engine, o, v);
    eq3(v, 0, 0, 0, "below the first key");
    npsoff_env_destroy(env);
}

/* ---- several mappings of one force ---- */

/* Elevator (neutral 100 N up at (-6, 0, 0)), mapped by
 *   1. the stick's pitch, by keys:         pose o1, F1 at pitch 0.0625 = (-6.25,0,0), (0,1000,0)
 *   2. the stick's roll, by matrices:      dF = (0, 40 * droll, 0), do = (0, 0, 2 * droll)
 *   3. the trim's translation x, matrices: dF = (0, 400 * dx, 0)
 * origin = o0 + (o1 - o0) + do2 = (-6.25, 0, 2 droll) clamped to z in [0, 0] -> 0
 * F = F0 + (F1 - F0) + dF2 + dF3 = (0, 1000 + 40 * 0.5 + 400 * 0.25, 0) = (0, 1120, 0). */
static void test_mappings_sum(void **state) {
    (void)state;
    npsoff_env *env = env_new();
    npsoff_object_id obj = body(env);
    npsoff_force_id f = elevator(env, obj, 100);
    npsoff_control_id c = stick(env, obj, "stick"), trim = stick(env, obj, "trim");
    npsoff_mapping_def keyed = npsoff_mapping_default_def();
    keyed.control = c;
    keyed.force = f;
    keyed.key_axis = NPSOFF_KEY_ROT_PITCH;
    keyed.keys = elevator_keys;
    keyed.nkeys = 4;
    npsoff_mapping_id m1 = map(env, obj, &keyed);
    npsoff_mapping_def roll = npsoff_mapping_default_def();
    roll.control = c;
    roll.force = f;
    mat(roll.rot_to_force_vector, 0, 0, 0, 40, 0, 0, 0, 0, 0);
    mat(roll.rot_to_force_origin, 0, 0, 0, 0, 0, 0, 2, 0, 0);
    npsoff_mapping_id m2 = map(env, obj, &roll);
    npsoff_mapping_def tm = npsoff_mapping_default_def();
    tm.control = trim;
    tm.force = f;
    mat(tm.trans_to_force_vector, 0, 0, 0, 400, 0, 0, 0, 0, 0);
    map(env, obj, &tm);

    double r[3] = {0.5, 0, 0.0625}, t[3] = {0.25, 0, 0}, o[3], v[3];
    pose(env, c, NULL, r, false);
    pose(env, trim, t, NULL, false);
    applied(env, f, o, v);
    eq3(o, -6.25, 0, 0, "origin: the key pose, the roll's z clamped");
    eq3(v, 0, 1120, 0, "vector: key pose + roll + trim");

    /* two keyed mappings: each adds its pose less the neutral, so o0 and F0 enter -1 times */
    npsoff_mapping_id m4 = map(env, obj, &keyed);
    applied(env, f, o, v);
    eq3(o, -6.5, 0, 0, "o0 + 2 (o1 - o0) = -6 - 0.5");
    eq3(v, 0, 2020, 0, "F0 + 2 (F1 - F0) + roll + trim = 100 + 1800 + 20 + 100");

    /* removing mappings returns the force to what the others give */
    assert_int_equal(npsoff_object_remove_mapping(env, m4), NPSOFF_OK);
    assert_int_equal(npsoff_object_remove_mapping(env, m1), NPSOFF_OK);
    applied(env, f, o, v);
    eq3(v, 0, 220, 0, "neutral 100 + roll 20 + trim 100");
    assert_int_equal(npsoff_object_remove_mapping(env, m2), NPSOFF_OK);
    assert_int_equal(npsoff_object_remove_control(env, trim), NPSOFF_OK); /* takes the trim's mapping */
    applied(env, f, o, v);
    eq3(o, -6, 0, 0, "unmapped origin");
    eq3(v, 0, 100, 0, "unmapped vector");
    assert_int_equal(npsoff_object_remove_mapping(env, m1), NPSOFF_ERR_STALE);
    npsoff_env_destroy(env);
}

/* ---- the resultant follows the controls ---- */

/* A throttle maps 10 N per metre onto a force through the centre of mass of a 2 kg body.
 * Semi-implicit Euler with dt = 0.5: v1 = v0 + a dt exactly. */
static void test_resultant_follows(void **state) {
    (void)state;
    npsoff_env *env = env_new();
    npsoff_object_id obj = body(env);
    npsoff_force_def fd = npsoff_force_default_def();
    npsoff_force_id thrust;
    assert_int_equal(npsoff_object_add_force(env, obj, &fd, &thrust), NPSOFF_OK);
    npsoff_control_id throttle = stick(env, obj, "throttle");
    npsoff_mapping_def d = npsoff_mapping_default_def();
    d.control = throttle;
    d.force = thrust;
    mat(d.trans_to_force_vector, 10, 0, 0, 0, 0, 0, 0, 0, 0);
    map(env, obj, &d);
    double v[3];
    assert_int_equal(npsoff_env_step(env, 0.5), NPSOFF_OK);
    assert_int_equal(npsoff_object_get(env, obj, NPSOFF_WORLD_LINEAR_VELOCITY, v), NPSOFF_OK);
    eq3(v, 0, 0, 0, "idle");
    double t[3] = {0.5, 0, 0};
    pose(env, throttle, t, NULL, false); /* 5 N on 2 kg: 2.5 m/s^2 */
    assert_int_equal(npsoff_env_step(env, 0.5), NPSOFF_OK);
    assert_int_equal(npsoff_object_get(env, obj, NPSOFF_WORLD_LINEAR_VELOCITY, v), NPSOFF_OK);
    eq3(v, 1.25, 0, 0, "after one step");
    pose(env, throttle, t, NULL, false); /* the same pose again: nothing changes */
    assert_int_equal(npsoff_env_step(env, 0.5), NPSOFF_OK);
    assert_int_equal(npsoff_object_get(env, obj, NPSOFF_WORLD_LINEAR_VELOCITY, v), NPSOFF_OK);
    eq3(v, 2.5, 0, 0, "after two steps");
    set3(t, -0.5, 0, 0);
    pose(env, throttle, t, NULL, false); /* reverse: -2.5 m/s^2 */
    assert_int_equal(npsoff_env_step(env, 0.5), NPSOFF_OK);
    assert_int_equal(npsoff_object_get(env, obj, NPSOFF_WORLD_LINEAR_VELOCITY, v), NPSOFF_OK);
    eq3(v, 1.25, 0, 0, "after reversing");
    /* an asleep force stays mapped but does nothing */
    assert_int_equal(npsoff_force_suspend(env, thrust), NPSOFF_OK);
    assert_int_equal(npsoff_env_step(env, 0.5), NPSOFF_OK);
    assert_int_equal(npsoff_object_get(env, obj, NPSOFF_WORLD_LINEAR_VELOCITY, v), NPSOFF_OK);
    eq3(v, 1.25, 0, 0, "asleep");
    npsoff_env_destroy(env);
}

/* An off-centre mapped force turns the body: torque (o - c) x F from the mapped values. */
static void test_mapped_torque(void **state) {
    (void)state;
    npsoff_env *env = env_new();
    npsoff_object_id obj = body(env);
    npsoff_force_id f = aileron(env, obj); /* 100 N up at (1, 0, 0) */
    npsoff_control_id c = stick(env, obj, "stick");
    npsoff_mapping_def d = npsoff_mapping_default_def();
    d.control = c;
    d.force = f;
    mat(d.rot_to_force_vector, 0, 0, 0, 0, 0, 200, 0, 0, 0); /* pitch adds lift */
    mat(d.rot_to_force_origin, 0, 0, 1, 0, 0, 0, 0, 0, 0);   /* and moves it aft/forward */
    map(env, obj, &d);
    double r[3] = {0, 0, 0.5}, w[3];
    pose(env, c, NULL, r, false); /* F = (0, 200, 0) at (1.5, 0, 0): tau_z = 1.5 * 200 = 300 */
    assert_int_equal(npsoff_env_step(env, 0.5), NPSOFF_OK);
    assert_int_equal(npsoff_object_get(env, obj, NPSOFF_ANGULAR_VELOCITY, w), NPSOFF_OK);
    eq3(w, 0, 0, 150, "w = tau dt / I = 300 * 0.5");
    npsoff_env_destroy(env);
}

/* ---- handles ---- */

static void test_handles(void **state) {
    (void)state;
    npsoff_env *env = env_new();
    npsoff_object_id obj = body(env), other = body(env);
    npsoff_force_id f = aileron(env, obj);
    npsoff_control_id a = stick(env, obj, "stick"), b = stick(env, obj, "throttle"),
                      x = stick(env, other, "stick");
    /* iteration in creation order, per object; finding by name */
    npsoff_control_id it = npsoff_object_next_control(env, obj, NPSOFF_NULL_CONTROL);
    assert_string_equal(npsoff_control_name(env, it), "stick");
    it = npsoff_object_next_control(env, obj, it);
    assert_string_equal(npsoff_control_name(env, it), "throttle");
    assert_true(npsoff_control_is_null(npsoff_object_next_control(env, obj, it)));
    assert_true(npsoff_object_next_control(env, obj, x).index1 == 0); /* another object's */
    assert_true(npsoff_object_find_control(env, other, "stick").index1 == x.index1);
    assert_true(npsoff_object_find_control(env, obj, "throttle").index1 == b.index1);
    assert_true(npsoff_control_is_null(npsoff_object_find_control(env, obj, "pedals")));
    assert_true(npsoff_control_object(env, a).index1 == obj.index1);
    npsoff_control_def def;
    assert_int_equal(npsoff_control_get_def(env, a, &def), NPSOFF_OK);
    assert_string_equal(def.name, "stick");
    eq3(def.rotation_lower, -1, -1, -1, "range");
    assert_int_equal(npsoff_control_get_def(env, a, NULL), NPSOFF_ERR_ARGUMENT);

    /* a mapping across objects is refused */
    npsoff_mapping_def d = npsoff_mapping_default_def();
    d.control = x;
    d.force = f;
    assert_int_equal(npsoff_object_add_mapping(env, obj, &d, NULL), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_object_add_mapping(env, other, &d, NULL), NPSOFF_ERR_ARGUMENT);
    d.control = a;
    mat(d.rot_to_force_vector, 0, 0, 0, 10, 0, 0, 0, 0, 0);
    npsoff_mapping_id m = map(env, obj, &d);

    /* stale: a removed control, and everything taking its handle */
    assert_int_equal(npsoff_object_remove_control(env, a), NPSOFF_OK);
    assert_false(npsoff_control_valid(env, a));
    assert_false(npsoff_mapping_valid(env, m)); /* went with its control */
    double r[3] = {0.5, 0, 0}, t[3];
    assert_int_equal(npsoff_control_set_pose(env, a, NULL, r, NULL), NPSOFF_ERR_STALE);
    assert_int_equal(npsoff_control_get_pose(env, a, t, r), NPSOFF_ERR_STALE);
    assert_int_equal(npsoff_control_get_def(env, a, &def), NPSOFF_ERR_STALE);
    assert_int_equal(npsoff_object_remove_control(env, a), NPSOFF_ERR_STALE);
    assert_null(npsoff_control_name(env, a));
    assert_true(npsoff_object_is_null(npsoff_control_object(env, a)));
    assert_true(npsoff_control_is_null(npsoff_object_next_control(env, obj, a)));
    d.control = a;
    assert_int_equal(npsoff_object_add_mapping(env, obj, &d, NULL), NPSOFF_ERR_STALE);
    assert_int_equal(npsoff_control_set_pose(env, NPSOFF_NULL_CONTROL, NULL, r, NULL), NPSOFF_ERR_STALE);
    /* its slot is reused with a new generation: the old handle stays stale */
    npsoff_control_id a2 = stick(env, obj, "stick2");
    assert_int_equal(a2.index1, a.index1);
    assert_true(a2.generation != a.generation);
    assert_int_equal(npsoff_control_set_pose(env, a, NULL, r, NULL), NPSOFF_ERR_STALE);
    assert_int_equal(npsoff_control_set_pose(env, a2, NULL, r, NULL), NPSOFF_OK);

    /* a mapping goes with its force too */
    d.control = a2;
    m = map(env, obj, &d);
    assert_int_equal(npsoff_object_remove_force(env, f), NPSOFF_OK);
    assert_false(npsoff_mapping_valid(env, m));
    assert_int_equal(npsoff_object_remove_mapping(env, m), NPSOFF_ERR_STALE);
    assert_int_equal(npsoff_control_set_pose(env, a2, NULL, r, NULL), NPSOFF_OK); /* maps nothing now */

    /* and controls with their object */
    assert_int_equal(npsoff_env_remove_object(env, other), NPSOFF_OK);
    assert_false(npsoff_control_valid(env, x));
    assert_int_equal(npsoff_control_set_pose(env, x, NULL, r, NULL), NPSOFF_ERR_STALE);
    assert_int_equal(npsoff_object_add_control(env, other, &def, NULL), NPSOFF_ERR_STALE);
    assert_int_equal(npsoff_object_add_control(env, obj, NULL, NULL), NPSOFF_ERR_ARGUMENT);
    npsoff_env_destroy(env);
}

/* Definitions the runtime refuses, changing nothing. */
static void test_bad_definitions(void **state) {
    (void)state;
    npsoff_env *env = env_new();
    npsoff_object_id obj = body(env);
    npsoff_force_id f = aileron(env, obj);
    npsoff_control_def cd = npsoff_control_default_def();
    npsoff_control_id c;
    cd.rotation[2] = 0.5; /* outside its (zero) range */
    assert_int_equal(npsoff_object_add_control(env, obj, &cd, &c), NPSOFF_ERR_ARGUMENT);
    assert_true(npsoff_control_is_null(c));
    cd = npsoff_control_default_def();
    cd.translation_lower[0] = NAN;
    assert_int_equal(npsoff_object_add_control(env, obj, &cd, &c), NPSOFF_ERR_ARGUMENT);
    cd = npsoff_control_default_def();
    cd.translation_lower[0] = 1; /* inverted */
    cd.translation_upper[0] = -1;
    assert_int_equal(npsoff_object_add_control(env, obj, &cd, &c), NPSOFF_ERR_ARGUMENT);
    cd = npsoff_control_default_def();
    cd.rotation_lower[1] = -INFINITY; /* infinite bounds are fine, an infinite neutral is not */
    cd.rotation_upper[1] = INFINITY;
    assert_int_equal(npsoff_object_add_control(env, obj, &cd, &c), NPSOFF_OK);
    cd.rotation[1] = INFINITY;
    assert_int_equal(npsoff_object_add_control(env, obj, &cd, NULL), NPSOFF_ERR_ARGUMENT);
    assert_true(npsoff_control_is_null(npsoff_object_next_control(env, obj, c)));

    npsoff_mapping_def d = npsoff_mapping_default_def();
    d.control = c;
    d.force = f;
    npsoff_mapping_id m;
    d.rot_to_force_vector[4] = NAN;
    assert_int_equal(npsoff_object_add_mapping(env, obj, &d, &m), NPSOFF_ERR_ARGUMENT);
    assert_true(npsoff_mapping_is_null(m));
    d.rot_to_force_vector[4] = 1;
    d.key_axis = NPSOFF_KEY_ROT_PITCH; /* keys and a matrix */
    d.keys = elevator_keys;
    d.nkeys = 4;
    assert_int_equal(npsoff_object_add_mapping(env, obj, &d, NULL), NPSOFF_ERR_ARGUMENT);
    d.rot_to_force_vector[4] = 0;
    d.nkeys = 1; /* one key */
    assert_int_equal(npsoff_object_add_mapping(env, obj, &d, NULL), NPSOFF_ERR_ARGUMENT);
    static const npsoff_mapping_key unsorted[] = {{0, {0, 0, 0}, {0, 0, 0}}, {0, {0, 0, 0}, {1, 0, 0}}};
    d.keys = unsorted;
    d.nkeys = 2;
    assert_int_equal(npsoff_object_add_mapping(env, obj, &d, NULL), NPSOFF_ERR_ARGUMENT);
    d.keys = elevator_keys;
    d.key_axis = (npsoff_key_axis)7;
    assert_int_equal(npsoff_object_add_mapping(env, obj, &d, NULL), NPSOFF_ERR_ARGUMENT);
    d.key_axis = NPSOFF_KEY_NONE; /* keys without an axis */
    assert_int_equal(npsoff_object_add_mapping(env, obj, &d, NULL), NPSOFF_ERR_ARGUMENT);
    d.nkeys = 0;
    d.keys = NULL;
    d.force = NPSOFF_NULL_FORCE;
    assert_int_equal(npsoff_object_add_mapping(env, obj, &d, NULL), NPSOFF_ERR_STALE);
    assert_int_equal(npsoff_object_add_mapping(env, obj, NULL, NULL), NPSOFF_ERR_ARGUMENT);
    double o[3], v[3];
    applied(env, f, o, v);
    eq3(v, 0, 100, 0, "no mapping was added");
    npsoff_env_destroy(env);
}

/* ---- objects from files ---- */

/* Radians, so that every number in the file is the number the runtime sees. */
static const char mapped_off[] =
    "defunits dimension meters force newtons mass kilograms angle radians time seconds defend\n"
    "defphysics glider mass_amount 2.0 inertia 1.0 1.0 1.0 0.0 0.0 0.0 defend\n"
    "defforce lift\n"
    "    force_origin -6 0 0\n"
    "    force_origin_low -8 0 0\n"
    "    force_origin_high -5 0 0\n"
    "    force_direction 0 1 0\n"
    "    force_magnitude 100\n"
    "defend\n"
    "defforce thrust\n"
    "    force_direction 1 0 0\n"
    "    force_magnitude_constraints 0 1000\n"
    "defend\n"
    "defcontrol stick\n"
    "    rotation_lower -0.5 0 -0.5\n"
    "    rotation_upper 0.5 0 0.5\n"
    "defend\n"
    "defcontrol throttle\n"
    "    translation_upper 0.5 0 0\n"
    "defend\n"
    "defmapping stick_to_lift\n"
    "    object stick\n"
    "    force lift\n"
    "    key_rotation pitch -0.25  -6 0 0  0 -4000 0\n"
    "    key_rotation pitch 0      -6 0 0  0 0 0\n"
    "    key_rotation pitch 0.125  -6.5 0 0  0 2000 0\n"
    "    key_rotation pitch 0.25   -7 0 0  0 2500 0\n"
    "defend\n"
    "defmapping roll_to_lift\n"
    "    object stick\n"
    "    force lift\n"
    "    rot_to_force_vector 0 0 0  40 0 0  0 0 0\n"
    "defend\n"
    "defmapping throttle_to_thrust\n"
    "    object throttle\n"
    "    force thrust\n"
    "    trans_to_force_vector 4000 0 0  0 0 0  0 0 0\n"
    "defend\n";

static npsoff_ir *compile(const char *text) {
    npsoff_diags *sink = npsoff_diags_new(0);
    npsoff_ir *ir = NULL;
    npsoff_status st = npsoff_compile_buffer("mapped.off", text, strlen(text), NULL, sink, &ir);
    if (st != NPSOFF_OK) {
        char buf[4096];
        render_all(sink, buf, sizeof buf);
        fail_msg("compile: %s\n%s", npsoff_status_string(st), buf);
    }
    npsoff_diags_free(sink);
    return ir;
}

/* What the file's object does, wherever it came from. */
static void drive_mapped(npsoff_env *env, npsoff_object_id obj) {
    npsoff_control_id stick_id = npsoff_object_find_control(env, obj, "stick");
    npsoff_control_id throttle = npsoff_object_find_control(env, obj, "throttle");
    assert_false(npsoff_control_is_null(stick_id));
    assert_false(npsoff_control_is_null(throttle));
    /* in the file's order */
    assert_true(npsoff_object_next_control(env, obj, NPSOFF_NULL_CONTROL).index1 == stick_id.index1);
    assert_true(npsoff_object_next_control(env, obj, stick_id).index1 == throttle.index1);
    npsoff_control_def def;
    assert_int_equal(npsoff_control_get_def(env, stick_id, &def), NPSOFF_OK);
    assert_string_equal(def.name, "stick");
    eq3(def.rotation_lower, -0.5, 0, -0.5, "stick lower");
    eq3(def.rotation_upper, 0.5, 0, 0.5, "stick upper");
    eq3(def.translation_upper, 0, 0, 0, "stick translation upper");
    npsoff_force_id lift = npsoff_object_find_force(env, obj, "lift"),
                    thrust = npsoff_object_find_force(env, obj, "thrust");
    double o[3], v[3];
    /* at neutral: pitch 0 is the key (0, 0, 0) N at (-6, 0, 0); the roll adds nothing */
    applied(env, lift, o, v);
    eq3(o, -6, 0, 0, "lift origin at neutral");
    eq3(v, 0, 0, 0, "lift at neutral: the key pose");
    /* pitch 0.0625 and roll 0.5: key (0, 1000, 0) + roll 40 * 0.5 = (0, 1020, 0) */
    double r[3] = {0.5, 0, 0.0625}, t[3] = {0.25, 0, 0};
    pose(env, stick_id, NULL, r, false);
    applied(env, lift, o, v);
    eq3(o, -6.25, 0, 0, "lift origin");
    eq3(v, 0, 1020, 0, "lift");
    /* throttle 0.25 m: 1000 N */
    pose(env, throttle, t, NULL, false);
    applied(env, thrust, o, v);
    eq3(v, 1000, 0, 0, "thrust");
    set3(t, 0.75, 0, 0);
    pose(env, throttle, t, NULL, true);
    applied(env, thrust, o, v);
    eq3(v, 1000, 0, 0, "thrust at its constraint (the throttle clamped at 0.5 m: 2000 N -> 1000 N)");
    /* the resultant: 1000 N forward and 1020 N up on 2 kg for 0.5 s (semi-implicit) */
    assert_int_equal(npsoff_env_step(env, 0.5), NPSOFF_OK);
    double vel[3];
    assert_int_equal(npsoff_object_get(env, obj, NPSOFF_WORLD_LINEAR_VELOCITY, vel), NPSOFF_OK);
    eq3(vel, 250, 255, 0, "v = F / m dt");
}

static void test_from_text(void **state) {
    (void)state;
    npsoff_ir *ir = compile(mapped_off);
    assert_int_equal(ir->ncontrols, 2);
    assert_int_equal(ir->nmappings, 3);
    assert_int_equal(ir->nkeys, 4);
    npsoff_env *env = env_new();
    npsoff_object_id obj;
    assert_int_equal(npsoff_env_add_ir(env, ir, 0, &obj), NPSOFF_OK);
    drive_mapped(env, obj);
    /* removing the object takes its controls (names pointed into its IR) */
    npsoff_control_id c = npsoff_object_find_control(env, obj, "stick");
    assert_int_equal(npsoff_env_remove_object(env, obj), NPSOFF_OK);
    assert_false(npsoff_control_valid(env, c));
    npsoff_env_destroy(env);
}

/* The same object written as .offb and loaded back keeps its controls, mappings and keys. */
static void test_from_binary(void **state) {
    (void)state;
    npsoff_ir *ir = compile(mapped_off);
    void *data = NULL;
    size_t size = 0;
    assert_int_equal(npsoff_write_binary(ir, NULL, &data, &size, NULL, NULL), NPSOFF_OK);
    npsoff_ir_free(ir);
    npsoff_ir *loaded = NULL;
    npsoff_load_error err;
    assert_int_equal(npsoff_load_memory(data, size, &loaded, &err), NPSOFF_LOAD_OK);
    assert_int_equal(loaded->ncontrols, 2);
    assert_int_equal(loaded->nmappings, 3);
    assert_int_equal(loaded->nkeys, 4);
    assert_int_equal(loaded->mappings[0].key_axis, NPSOFF_KEY_ROT_PITCH);
    npsoff_env *env = env_new();
    npsoff_object_id obj;
    assert_int_equal(npsoff_env_add_ir(env, loaded, 0, &obj), NPSOFF_OK);
    drive_mapped(env, obj);
    npsoff_env_destroy(env);
    npsoff_free(data);
}

/* An IR with a mapping that points nowhere is refused whole: nothing is added. */
static void test_bad_ir(void **state) {
    (void)state;
    npsoff_ir *ir = compile(mapped_off);
    npsoff_env *env = env_new();
    npsoff_object_id obj;
    uint32_t keep = ir->mappings[1].force;
    ir->mappings[1].force = 7;
    assert_int_equal(npsoff_env_add_ir(env, ir, 0, &obj), NPSOFF_ERR_ARGUMENT);
    assert_true(npsoff_object_is_null(obj));
    ir->mappings[1].force = keep;
    ir->mappings[0].nkeys = 9; /* past the keys */
    assert_int_equal(npsoff_env_add_ir(env, ir, 0, &obj), NPSOFF_ERR_ARGUMENT);
    ir->mappings[0].nkeys = 4;
    ir->keys[2].value = -1; /* no longer increasing */
    assert_int_equal(npsoff_env_add_ir(env, ir, 0, &obj), NPSOFF_ERR_ARGUMENT);
    ir->keys[2].value = 0.125;
    ir->controls[0].rotation[2] = 1; /* beyond its range */
    assert_int_equal(npsoff_env_add_ir(env, ir, 0, &obj), NPSOFF_ERR_ARGUMENT);
    ir->controls[0].rotation[2] = 0;
    ir->mappings[2].control = 2;
    assert_int_equal(npsoff_env_add_ir(env, ir, 0, &obj), NPSOFF_ERR_ARGUMENT);
    ir->mappings[2].control = 1;
    npsoff_env_stats s;
    npsoff_env_stats_get(env, &s);
    assert_int_equal(s.objects, 0);
    assert_int_equal(s.forces, 0);
    assert_int_equal(npsoff_env_add_ir(env, ir, 0, &obj), NPSOFF_OK); /* repaired */
    npsoff_env_destroy(env);
}

/* ---- out of memory ---- */

/* Every call that allocates either succeeds or fails with NPSOFF_ERR_NOMEM having changed
 * nothing; the environment frees everything. */
static int oom_scenario(npsoff_ir *ir) {
    npsoff_env *env = NULL;
    npsoff_env_def ed = npsoff_env_default_def();
    ed.threads = 1;
    npsoff_status st = npsoff_env_create(&ed, &env);
    if (st != NPSOFF_OK) {
        npsoff_ir_free(ir);
        return 1;
    }
    int failures = 0;
    npsoff_object_id obj = NPSOFF_NULL_OBJECT;
    st = npsoff_env_add_ir(env, ir, 0, &obj);
    if (st != NPSOFF_OK) {
        assert_int_equal(st, NPSOFF_ERR_NOMEM);
        assert_true(npsoff_object_is_null(obj));
        npsoff_ir_free(ir);
        failures++;
        npsoff_object_def od = npsoff_object_default_def();
        if (npsoff_env_add_object(env, &od, &obj) != NPSOFF_OK) {
            npsoff_env_destroy(env);
            return failures + 1;
        }
    }
    npsoff_force_def fd = npsoff_force_default_def();
    npsoff_force_id f = NPSOFF_NULL_FORCE;
    st = npsoff_object_add_force(env, obj, &fd, &f);
    if (st != NPSOFF_OK) assert_int_equal(st, NPSOFF_ERR_NOMEM), failures++;
    size_t ncontrols = 0;
    for (npsoff_control_id c = npsoff_object_next_control(env, obj, NPSOFF_NULL_CONTROL);
         !npsoff_control_is_null(c); c = npsoff_object_next_control(env, obj, c))
        ncontrols++;
    for (int i = 0; i < 20; i++) {
        npsoff_control_def cd = npsoff_control_default_def();
        cd.name = "extra";
        cd.rotation_upper[0] = 1;
        npsoff_control_id c = NPSOFF_NULL_CONTROL;
        st = npsoff_object_add_control(env, obj, &cd, &c);
        if (st != NPSOFF_OK) {
            assert_int_equal(st, NPSOFF_ERR_NOMEM);
            assert_true(npsoff_control_is_null(c));
            failures++;
            continue;
        }
        ncontrols++;
        if (npsoff_force_is_null(f)) continue;
        npsoff_mapping_def md = npsoff_mapping_default_def();
        md.control = c;
        md.force = f;
        md.key_axis = NPSOFF_KEY_ROT_ROLL;
        md.keys = elevator_keys;
        md.nkeys = 4;
        npsoff_mapping_id m = NPSOFF_NULL_MAPPING;
        st = npsoff_object_add_mapping(env, obj, &md, &m);
        if (st != NPSOFF_OK) {
            assert_int_equal(st, NPSOFF_ERR_NOMEM);
            assert_true(npsoff_mapping_is_null(m));
            failures++;
        }
        double r[3] = {0.0625, 0, 0};
        assert_int_equal(npsoff_control_set_pose(env, c, NULL, r, NULL), NPSOFF_OK); /* never allocates */
    }
    size_t counted = 0;
    for (npsoff_control_id c = npsoff_object_next_control(env, obj, NPSOFF_NULL_CONTROL);
         !npsoff_control_is_null(c); c = npsoff_object_next_control(env, obj, c))
        counted++;
    assert_int_equal(counted, ncontrols);
    /* The object collides as its bounding volume: the contact's first step reserves its
     * buffers (docs/contact.md section 1), and refused, it moves nothing. */
    st = npsoff_env_step(env, 0.01);
    if (st != NPSOFF_OK) {
        assert_int_equal(st, NPSOFF_ERR_NOMEM), failures++;
        npsoff_env_stats es;
        npsoff_env_stats_get(env, &es);
        assert_int_equal(es.steps, 0);
    }
    npsoff_env_destroy(env);
    return failures;
}

static void test_out_of_memory(void **state) {
    (void)state;
    npsoff_diags *sink = npsoff_diags_new(0);
    unsigned long target;
    for (target = 1; target < 5000; target++) {
        npsoff_ir *ir = NULL;
        tu_oom_begin(false);
        assert_int_equal(npsoff_compile_buffer("mapped.off", mapped_off, strlen(mapped_off), NULL, sink, &ir),
                         NPSOFF_OK);
        tu_oom_refuse_from(target);
        int failures = oom_scenario(ir);
        tu_oom_end("allocation", target);
        if (failures == 0 && tu_oom()->calls < target) break;
    }
    npsoff_diags_free(sink);
    assert_true(target > 10 && target < 5000);
    print_message("out of memory: every one of %lu allocations refused in turn, no leak\n", target - 1);
}

/* A live edit of a mapping (npsoff_mapping_set_def): iteration over a control's mappings in
 * creation order, the definition read back, new matrices and then key poses put in place, the
 * force evaluated again at once, and the mapping keeping its place among the force's (the
 * sums are made in creation order).  Changing its control or force, or a bad shape, is refused
 * and changes nothing. */
static void test_mapping_live_edit(void **state) {
    (void)state;
    npsoff_env *env = env_new();
    npsoff_object_id obj = body(env);
    npsoff_force_id f = aileron(env, obj), g = aileron(env, obj);
    npsoff_control_id c = stick(env, obj, "stick"), other = stick(env, obj, "throttle");
    npsoff_mapping_def d = npsoff_mapping_default_def();
    d.control = c;
    d.force = f;
    mat(d.rot_to_force_vector, 0, 0, 0, 10, 0, 0, 0, 0, 0);
    npsoff_mapping_id m1 = map(env, obj, &d);
    mat(d.rot_to_force_vector, 0, 0, 0, 0, 0, 20, 0, 0, 0);
    npsoff_mapping_id m2 = map(env, obj, &d);
    /* in creation order; the null handle starts and ends */
    npsoff_mapping_id it = npsoff_control_next_mapping(env, c, NPSOFF_NULL_MAPPING);
    assert_int_equal(it.index1, m1.index1);
    it = npsoff_control_next_mapping(env, c, it);
    assert_int_equal(it.index1, m2.index1);
    assert_true(npsoff_mapping_is_null(npsoff_control_next_mapping(env, c, it)));
    assert_true(npsoff_mapping_is_null(npsoff_control_next_mapping(env, other, NPSOFF_NULL_MAPPING)));
    assert_true(npsoff_mapping_is_null(npsoff_control_next_mapping(env, other, m1))); /* not its mapping */
    npsoff_mapping_def got;
    assert_int_equal(npsoff_mapping_get_def(env, m1, &got), NPSOFF_OK);
    assert_int_equal(got.control.index1, c.index1);
    assert_int_equal(got.force.index1, f.index1);
    assert_true(got.rot_to_force_vector[3] == 10 && got.key_axis == NPSOFF_KEY_NONE && got.nkeys == 0);
    /* roll 0.5 rad: 100 + 10 * 0.5 + 0 (pitch 0) = 105 N */
    double r[3] = {0.5, 0, 0.25}, o[3], v[3];
    pose(env, c, NULL, r, false);
    applied(env, f, o, v);
    eq3(v, 0, 100 + 5 + 20 * 0.25, 0, "two mappings");
    /* the first mapping's matrix replaced: 30 N/rad of roll, evaluated at once */
    got.rot_to_force_vector[3] = 30;
    assert_int_equal(npsoff_mapping_set_def(env, m1, &got), NPSOFF_OK);
    applied(env, f, o, v);
    eq3(v, 0, 100 + 15 + 5, 0, "the new matrix at once");
    it = npsoff_control_next_mapping(env, c, NPSOFF_NULL_MAPPING);
    assert_int_equal(it.index1, m1.index1); /* still first */
    /* refusals change nothing */
    npsoff_mapping_def bad = got;
    bad.force = g;
    assert_int_equal(npsoff_mapping_set_def(env, m1, &bad), NPSOFF_ERR_ARGUMENT);
    assert_non_null(strstr(npsoff_runtime_error(), "cannot change"));
    bad = got;
    bad.control = other;
    assert_int_equal(npsoff_mapping_set_def(env, m1, &bad), NPSOFF_ERR_ARGUMENT);
    bad = got;
    bad.rot_to_force_vector[0] = NAN;
    assert_int_equal(npsoff_mapping_set_def(env, m1, &bad), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_mapping_set_def(env, m1, NULL), NPSOFF_ERR_ARGUMENT);
    applied(env, f, o, v);
    eq3(v, 0, 120, 0, "unchanged by the refusals");
    /* key poses in place of the matrices: roll -1 -> 0 N, +1 -> 400 N; at 0.5, 300 N; the other
     * mapping adds its 5 N (key poses are absolute: the force's own 100 N drop out) */
    npsoff_mapping_key keys[2] = {{-1, {1, 0, 0}, {0, 0, 0}}, {1, {1, 0, 0}, {0, 400, 0}}};
    npsoff_mapping_def k = npsoff_mapping_default_def();
    k.key_axis = NPSOFF_KEY_ROT_ROLL;
    k.keys = keys;
    k.nkeys = 2;
    assert_int_equal(npsoff_mapping_set_def(env, m1, &k), NPSOFF_OK);
    keys[1].vector[1] = -1; /* copied: the caller's array may change */
    applied(env, f, o, v);
    eq3(v, 0, 300 + 5, 0, "keys");
    assert_int_equal(npsoff_mapping_get_def(env, m1, &got), NPSOFF_OK);
    assert_true(got.nkeys == 2 && got.keys[1].vector[1] == 400 && got.key_axis == NPSOFF_KEY_ROT_ROLL);
    /* stale */
    assert_int_equal(npsoff_object_remove_mapping(env, m1), NPSOFF_OK);
    assert_int_equal(npsoff_mapping_get_def(env, m1, &got), NPSOFF_ERR_STALE);
    assert_int_equal(npsoff_mapping_set_def(env, m1, &k), NPSOFF_ERR_STALE);
    npsoff_env_destroy(env);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_matrices),
        cmocka_unit_test(test_change_from_neutral),
        cmocka_unit_test(test_control_clamped),
        cmocka_unit_test(test_result_clamped),
        cmocka_unit_test(test_signed_constraints),
        cmocka_unit_test(test_keys),
        cmocka_unit_test(test_translation_keys),
        cmocka_unit_test(test_mappings_sum),
        cmocka_unit_test(test_resultant_follows),
        cmocka_unit_test(test_mapped_torque),
        cmocka_unit_test(test_handles),
        cmocka_unit_test(test_bad_definitions),
        cmocka_unit_test(test_from_text),
        cmocka_unit_test(test_from_binary),
        cmocka_unit_test(test_bad_ir),
        cmocka_unit_test(test_out_of_memory),
        cmocka_unit_test(test_mapping_live_edit),
    };
    return cmocka_run_group_tests_name("control", tests, NULL, NULL);
}
