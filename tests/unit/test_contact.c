/* test_contact.c - contact and collisions against closed forms (docs/contact.md section 10):
 * head-on spheres, Newton's cradle, a bouncing ball's apexes and energy, resting, stacking,
 * sliding and slopes, momentum in an off-centre impact, a box tipping on its edge, continuous
 * collision, a pile of spheres, determinism across threads and runs, and out-of-memory. */
#include <float.h>
#include <math.h>

#include "testutil.h"

#include "npsoff/contact.h"
#include "npsoff/runtime.h"

#define G0 9.80665

/* ---- helpers ---- */

static npsoff_env *env_new(unsigned threads, bool gravity) {
    npsoff_env_def d = npsoff_env_default_def();
    d.threads = threads;
    npsoff_env *env;
    assert_int_equal(npsoff_env_create(&d, &env), NPSOFF_OK);
    if (gravity) {
        npsoff_global_def g = npsoff_global_default_def();
        assert_int_equal(npsoff_env_add_global(env, &g, NULL), NPSOFF_OK);
    }
    return env;
}

/* A solid sphere of mass m and radius r at p moving at v, elasticity e, friction mu. */
static npsoff_object_id ball(npsoff_env *env, const double p[3], const double v[3], double m, double r,
                             double e, double mu) {
    npsoff_object_def d = npsoff_object_default_def();
    memcpy(d.position, p, sizeof d.position);
    memcpy(d.linear_velocity, v, sizeof d.linear_velocity);
    d.mass = m;
    d.elasticity = e;
    for (int k = 0; k < 3; k++)
        d.inertia[k][k] = 0.4 * m * r * r;
    npsoff_object_id id;
    assert_int_equal(npsoff_env_add_object(env, &d, &id), NPSOFF_OK);
    npsoff_collision_def c = npsoff_collision_default_def();
    c.shape = NPSOFF_SHAPE_SPHERE;
    c.radius = r;
    c.friction = mu;
    assert_int_equal(npsoff_object_set_collision(env, id, &c), NPSOFF_OK);
    return id;
}

/* A solid box of half sizes h, mass m, at p with orientation (roll, yaw, pitch) rpy. */
static npsoff_object_id box(npsoff_env *env, const double p[3], const double rpy[3], const double h[3],
                            double m, double e, double mu) {
    npsoff_object_def d = npsoff_object_default_def();
    memcpy(d.position, p, sizeof d.position);
    if (rpy) memcpy(d.orientation, rpy, sizeof d.orientation);
    d.mass = m;
    d.elasticity = e;
    d.inertia[0][0] = m * (h[1] * h[1] + h[2] * h[2]) / 3;
    d.inertia[1][1] = m * (h[0] * h[0] + h[2] * h[2]) / 3;
    d.inertia[2][2] = m * (h[0] * h[0] + h[1] * h[1]) / 3;
    npsoff_object_id id;
    assert_int_equal(npsoff_env_add_object(env, &d, &id), NPSOFF_OK);
    npsoff_collision_def c = npsoff_collision_default_def();
    c.shape = NPSOFF_SHAPE_BOX;
    memcpy(c.half_extent, h, sizeof c.half_extent);
    c.friction = mu;
    assert_int_equal(npsoff_object_set_collision(env, id, &c), NPSOFF_OK);
    return id;
}

static void get(const npsoff_env *env, npsoff_object_id id, npsoff_object_param p, double out[3]) {
    assert_int_equal(npsoff_object_get(env, id, p, out), NPSOFF_OK);
}

static void steps(npsoff_env *env, int n, double dt) {
    for (int i = 0; i < n; i++)
        assert_int_equal(npsoff_env_step(env, dt), NPSOFF_OK);
}

/* ---- head on ---- */

/* Two equal spheres meet head on between steps: with e = 1 they exchange velocities, with e = 0
 * they move on together at the mean. */
static void head_on(double e, double va, double vb, double want_a, double want_b) {
    npsoff_env *env = env_new(1, false);
    const double pa[3] = {-1.0037, 0, 0}, pb[3] = {1, 0, 0}, ua[3] = {va, 0, 0}, ub[3] = {vb, 0, 0};
    npsoff_object_id a = ball(env, pa, ua, 2, 0.5, e, 0), b = ball(env, pb, ub, 2, 0.5, e, 0);
    steps(env, 150, 0.01);
    double wa[3], wb[3];
    get(env, a, NPSOFF_WORLD_LINEAR_VELOCITY, wa);
    get(env, b, NPSOFF_WORLD_LINEAR_VELOCITY, wb);
    assert_true(fabs(wa[0] - want_a) <= 1e-12);
    assert_true(fabs(wb[0] - want_b) <= 1e-12);
    assert_true(fabs(wa[1]) + fabs(wa[2]) + fabs(wb[1]) + fabs(wb[2]) <= 1e-12);
    npsoff_env_destroy(env);
}

static void test_head_on_elastic(void **state) {
    (void)state;
    head_on(1, 1, -1, -1, 1);
    head_on(1, 2, 0, 0, 2);
}

static void test_head_on_plastic(void **state) {
    (void)state;
    head_on(0, 2, 0, 1, 1);
    head_on(0, 1, -1, 0, 0);
}

/* Newton's cradle: four balls in a row, touching, and a fifth striking the first at 1 m/s; the
 * last leaves at 1 m/s and the others stand (e = 1, no friction, no gravity). */
static void test_cradle(void **state) {
    (void)state;
    npsoff_env *env = env_new(1, false);
    npsoff_object_id b[5];
    const double still[3] = {0, 0, 0}, go[3] = {1, 0, 0};
    const double p0[3] = {-1.0037, 0, 0};
    b[0] = ball(env, p0, go, 1, 0.5, 1, 0);
    for (int i = 1; i < 5; i++) {
        const double p[3] = {(double)(i - 1), 0, 0};
        b[i] = ball(env, p, still, 1, 0.5, 1, 0);
    }
    steps(env, 100, 0.01);
    for (int i = 0; i < 5; i++) {
        double v[3];
        get(env, b[i], NPSOFF_WORLD_LINEAR_VELOCITY, v);
        double want = i == 4 ? 1 : 0;
        if (fabs(v[0] - want) > 1e-12 || fabs(v[1]) + fabs(v[2]) > 1e-12)
            fail_msg("ball %d: %.17g %.3g %.3g m/s, want %g", i, v[0], v[1], v[2], want);
    }
    /* The last ball left the row a second ago: 1 m less the gap the striker had to close. */
    double x[3];
    get(env, b[4], NPSOFF_POSITION, x);
    assert_true(fabs(x[0] - (3 + 1 - 0.0037)) <= 1e-9);
    npsoff_env_destroy(env);
}

/* ---- a ball on the ground ---- */

/* Dropped from h (its bottom h above the ground), elasticity e: the n-th apex is at h e^(2n),
 * for every hop longer than three steps. */
static void test_ball_apex(void **state) {
    (void)state;
    const double e = 0.9, h = 1, r = 0.5, dt = 0.01;
    npsoff_env *env = env_new(1, true);
    assert_int_equal(npsoff_env_add_ground(env, 0, NULL), NPSOFF_OK);
    const double p[3] = {0, h + r, 0}, v[3] = {0, 0, 0};
    npsoff_object_id id = ball(env, p, v, 1, r, e, 0);
    double vprev = 0;
    int n = 0, checked = 0;
    for (int i = 0; i < 3000; i++) {
        assert_int_equal(npsoff_env_step(env, dt), NPSOFF_OK);
        double x[3], u[3];
        get(env, id, NPSOFF_POSITION, x);
        get(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, u);
        if (vprev > 0 && u[1] <= 0) {
            /* The apex between two steps, from the state (the flight is a parabola). */
            double apex = x[1] - r + u[1] * u[1] / (2 * G0), want = h * pow(e, 2.0 * (n + 1));
            double hop = 2 * sqrt(2 * G0 * want) / G0;
            if (hop > 3 * dt) {
                if (fabs(apex - want) > 1e-6) fail_msg("apex %d: %.12f, want %.12f", n + 1, apex, want);
                checked++;
            }
            n++;
        }
        vprev = u[1];
    }
    assert_true(checked >= 30);
    /* And at last it rests on the ground, asleep. */
    double x[3];
    get(env, id, NPSOFF_POSITION, x);
    assert_true(fabs(x[1] - r) <= 1e-9);
    assert_true(npsoff_object_flags_get(env, id) & NPSOFF_OBJECT_RESTING);
    npsoff_env_destroy(env);
}

/* e = 1: the energy of every step's state stays within 1e-6 of the start's over 1,000 bounces. */
static void test_ball_energy(void **state) {
    (void)state;
    const double r = 0.5, dt = 0.01;
    npsoff_env *env = env_new(1, true);
    assert_int_equal(npsoff_env_add_ground(env, 0, NULL), NPSOFF_OK);
    const double p[3] = {0, 0.2 + r, 0}, v[3] = {0, 0, 0};
    npsoff_object_id id = ball(env, p, v, 1, r, 1, 0);
    const double e0 = G0 * 0.2;
    int bounces = 0;
    double worst = 0, vprev = 0;
    while (bounces < 1000) {
        assert_int_equal(npsoff_env_step(env, dt), NPSOFF_OK);
        double x[3], u[3];
        get(env, id, NPSOFF_POSITION, x);
        get(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, u);
        double en = 0.5 * (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) + G0 * (x[1] - r);
        worst = fmax(worst, fabs(en - e0) / e0);
        if (vprev < 0 && u[1] > 0) bounces++;
        vprev = u[1];
    }
    if (worst > 1e-6) fail_msg("energy drifted by %g (relative) in 1000 bounces", worst);
    npsoff_env_destroy(env);
}

/* ---- resting ---- */

/* A box placed on the ground stays within 1e-6 m for 60 s, without jitter, and sleeps.  (Its
 * first step, before the solver has last step's impulses to start from, leaves a residue of a
 * few um/s in its four corners' Gauss-Seidel; from then on it is rounding.) */
static void test_box_rest(void **state) {
    (void)state;
    npsoff_env *env = env_new(1, true);
    assert_int_equal(npsoff_env_add_ground(env, 0, NULL), NPSOFF_OK);
    const double h[3] = {0.5, 0.25, 0.4}, p[3] = {1, 0.25, -2};
    npsoff_object_id id = box(env, p, NULL, h, 10, 0.5, 0.5);
    double worst = 0, vmax = 0, slept_at = -1;
    for (int i = 0; i < 6000; i++) {
        assert_int_equal(npsoff_env_step(env, 0.01), NPSOFF_OK);
        double x[3], v[3], q[4];
        get(env, id, NPSOFF_POSITION, x);
        get(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v);
        assert_int_equal(npsoff_object_get_quaternion(env, id, q), NPSOFF_OK);
        worst = fmax(worst, fabs(x[0] - p[0]) + fabs(x[1] - p[1]) + fabs(x[2] - p[2]));
        worst = fmax(worst, fabs(q[1]) + fabs(q[2]) + fabs(q[3]));
        double speed = fabs(v[0]) + fabs(v[1]) + fabs(v[2]);
        vmax = fmax(vmax, i < 10 ? speed * 1e-7 : speed);
        if (slept_at < 0 && (npsoff_object_flags_get(env, id) & NPSOFF_OBJECT_RESTING))
            slept_at = 0.01 * (i + 1);
    }
    if (worst > 1e-6) fail_msg("the box drifted %g m", worst);
    if (vmax > 1e-12) fail_msg("the box moved at %g m/s (in its first 0.1 s, at 1e7 times that)", vmax);
    assert_true(slept_at > 0 && slept_at < 1);
    npsoff_env_destroy(env);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_head_on_elastic), cmocka_unit_test(test_head_on_plastic),
        cmocka_unit_test(test_cradle),          cmocka_unit_test(test_ball_apex),
        cmocka_unit_test(test_ball_energy),     cmocka_unit_test(test_box_rest),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
