/* test_single.c - the single-precision option (NPSOFF_PRECISION_SINGLE; runtime/single.c,
 * step_kernel_f32.h; docs/runtime.md, "Single precision"): its accuracy against closed forms
 * (free fall, constant force, a spinning body) within the bounds the docs give, for
 * semi-implicit Euler and RK4; every SIMD variant gives the same bits, and so does every thread
 * count; the API's boundary (a getter returns the float32 state exactly, a value set is kept
 * until the next step rounds it); growth, freezing and the paper's integrator; the setting,
 * the environment variable and their refusals; and the option off gives the bits it gave
 * before the option existed. */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "npsoff/runtime.h"
#include "stepscene.h"

#define U 0x1.0p-24 /* float32's unit roundoff */
#define G 9.80665
#define PI 3.14159265358979323846

static npsoff_env *make(npsoff_integrator integ, npsoff_precision prec, npsoff_simd simd, unsigned threads) {
    npsoff_env_def def = npsoff_env_default_def();
    def.integrator = integ;
    def.precision = prec;
    def.simd = simd;
    def.threads = threads;
    if (threads != 1) def.parallel_min = 64; /* split even small scenes between the threads */
    npsoff_env *env;
    assert_int_equal(npsoff_env_create(&def, &env), NPSOFF_OK);
    assert_int_equal(npsoff_env_precision(env),
                     prec == NPSOFF_PRECISION_AUTO ? NPSOFF_PRECISION_DOUBLE : prec);
    return env;
}

static npsoff_object_id add_body(npsoff_env *env, const double p[3], const double v[3], const double w[3]) {
    npsoff_object_def od = npsoff_object_default_def();
    od.inertia[0][0] = 1, od.inertia[1][1] = 1.5, od.inertia[2][2] = 2; /* principal, diagonal */
    npsoff_object_id id;
    assert_int_equal(npsoff_env_add_object(env, &od, &id), NPSOFF_OK);
    npsoff_object_state s;
    memset(&s, 0, sizeof s);
    memcpy(s.position, p, sizeof s.position);
    memcpy(s.linear_velocity, v, sizeof s.linear_velocity);
    memcpy(s.angular_velocity, w, sizeof s.angular_velocity);
    s.orientation[0] = 1;
    assert_int_equal(npsoff_object_set_state(env, id, &s), NPSOFF_OK);
    return id;
}

static bool is_float(double x) { return (double)(float)x == x; }

static void assert_state_float(const npsoff_object_state *s) {
    for (int k = 0; k < 3; k++) {
        assert_true(is_float(s->position[k]));
        assert_true(is_float(s->linear_velocity[k]));
        assert_true(is_float(s->angular_velocity[k]));
    }
    for (int k = 0; k < 4; k++)
        assert_true(is_float(s->orientation[k]));
}

/* docs/runtime.md's bound for n steps of a motion under constant acceleration, the state
 * float32: |dp| <= K n u (P + V (t / 2 + dt)) and |dv| <= K n u (V + A dt) + u A t, where P, V
 * and A bound |p|, |v| and |a| over the run, u = 2^-24, K = 2 for semi-implicit Euler and 4 for
 * RK4 (the roundings of one step, each at most u of the largest value it adds). */
static double bound_p(double k, int n, double P, double V, double t, double dt) {
    return k * n * U * (P + V * (t / 2 + dt));
}
static double bound_v(double k, int n, double V, double A, double t, double dt) {
    return k * n * U * (V + A * dt) + U * A * t;
}

/* Free fall: p0 = (3, 100, -2), v0 = (1, 4, 0.5), gravity alone, 1000 steps of 0.01 s.
 * Semi-implicit Euler's closed form is p_n = p0 + v0 t + g dt^2 n (n + 1) / 2, v_n = v0 + g t;
 * RK4's is the exact p0 + v0 t + g t^2 / 2. */
static void fall(npsoff_integrator integ, double k, double *err_p, double *err_v) {
    const double p0[3] = {3, 100, -2}, v0[3] = {1, 4, 0.5}, w0[3] = {0, 0, 0}, g[3] = {0, -G, 0};
    const int n = 1000;
    const double dt = 0.01, t = n * dt;
    npsoff_env *env = make(integ, NPSOFF_PRECISION_SINGLE, NPSOFF_SIMD_AUTO, 1);
    npsoff_global_def gd = npsoff_global_default_def();
    assert_int_equal(npsoff_env_add_global(env, &gd, NULL), NPSOFF_OK);
    npsoff_object_id id = add_body(env, p0, v0, w0);
    double P = 0, V = 0;
    for (int i = 1; i <= n; i++) {
        assert_int_equal(npsoff_env_step(env, dt), NPSOFF_OK);
        for (int c = 0; c < 3; c++) {
            double ti = i * dt;
            double pc = p0[c] + v0[c] * ti + 0.5 * g[c] * ti * ti, vc = v0[c] + g[c] * ti;
            P = fmax(P, fabs(pc)), V = fmax(V, fabs(vc));
        }
    }
    npsoff_object_state s;
    assert_int_equal(npsoff_object_get_state(env, id, &s), NPSOFF_OK);
    assert_state_float(&s);
    *err_p = *err_v = 0;
    for (int c = 0; c < 3; c++) {
        double pc = integ == NPSOFF_INTEGRATOR_RK4 ? p0[c] + v0[c] * t + 0.5 * g[c] * t * t
                                                   : p0[c] + v0[c] * t + g[c] * dt * dt * n * (n + 1) / 2.0;
        double vc = v0[c] + g[c] * t;
        *err_p = fmax(*err_p, fabs(s.position[c] - pc));
        *err_v = fmax(*err_v, fabs(s.linear_velocity[c] - vc));
    }
    double bp = bound_p(k, n, P, V, t, dt), bv = bound_v(k, n, V, G, t, dt);
    if (*err_p > bp || *err_v > bv)
        fail_msg("%s free fall: |dp| %g (bound %g), |dv| %g (bound %g)", npsoff_integrator_name(integ),
                 *err_p, bp, *err_v, bv);
    npsoff_env_destroy(env);
}

static void test_free_fall(void **state) {
    (void)state;
    double ep, ev;
    fall(NPSOFF_INTEGRATOR_SEMI_IMPLICIT, 2, &ep, &ev);
    /* It is float32 arithmetic (the double run's error is some 1e-13), and it is close. */
    assert_true(ep > 1e-9 && ep < 0.02);
    fall(NPSOFF_INTEGRATOR_RK4, 4, &ep, &ev);
    assert_true(ep > 1e-9 && ep < 0.05);
}

/* Constant force: a body turned 30 degrees about Y and 20 about X pushed by a local force of
 * (6, -2, 3) N through its centre of mass (so the world acceleration is R F / m), a wind of
 * 4 N along (1, 1, 0) and gravity, mass 2 kg: the linear kernels (constant force and drag
 * term), 800 steps of 0.01 s. */
static void push(npsoff_integrator integ, double k) {
    const int n = 800;
    const double dt = 0.01, t = n * dt, m = 2;
    npsoff_env *env = make(integ, NPSOFF_PRECISION_SINGLE, NPSOFF_SIMD_AUTO, 1);
    npsoff_global_def gd = npsoff_global_default_def();
    assert_int_equal(npsoff_env_add_global(env, &gd, NULL), NPSOFF_OK);
    npsoff_global_def wd = npsoff_global_default_def();
    wd.type = NPSOFF_CONSTANT;
    wd.direction[0] = 1, wd.direction[1] = 1, wd.direction[2] = 0;
    wd.magnitude = 4;
    assert_int_equal(npsoff_env_add_global(env, &wd, NULL), NPSOFF_OK);
    npsoff_object_def od = npsoff_object_default_def();
    od.mass = m;
    npsoff_object_id id;
    assert_int_equal(npsoff_env_add_object(env, &od, &id), NPSOFF_OK);
    const double rpy[3] = {20 * PI / 180, 30 * PI / 180, 0};
    npsoff_object_state s;
    memset(&s, 0, sizeof s);
    npsoff_quat_from_euler(rpy, s.orientation);
    s.position[0] = -5, s.position[1] = 20, s.position[2] = 1;
    s.linear_velocity[0] = 2, s.linear_velocity[1] = 0, s.linear_velocity[2] = -1;
    const double p0[3] = {-5, 20, 1}, v0[3] = {2, 0, -1};
    assert_int_equal(npsoff_object_set_state(env, id, &s), NPSOFF_OK);
    const double q[4] = {s.orientation[0], s.orientation[1], s.orientation[2], s.orientation[3]};
    npsoff_force_def fd = npsoff_force_default_def();
    fd.direction[0] = 6, fd.direction[1] = -2, fd.direction[2] = 3;
    fd.magnitude = 7; /* |(6, -2, 3)| */
    assert_int_equal(npsoff_object_add_force(env, id, &fd, NULL), NPSOFF_OK);
    /* a = R F / m + wind / m + g, R F = q F q* */
    const double f[3] = {6, -2, 3};
    double rf[3];
    {
        double w = q[0], x = q[1], y = q[2], z = q[3];
        double r[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                          {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                          {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
        for (int i = 0; i < 3; i++)
            rf[i] = r[i][0] * f[0] + r[i][1] * f[1] + r[i][2] * f[2];
    }
    const double a[3] = {rf[0] / m + 4 / sqrt(2) / m, rf[1] / m + 4 / sqrt(2) / m - G, rf[2] / m};
    const double A = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    double P = 0, V = 0;
    for (int i = 1; i <= n; i++) {
        assert_int_equal(npsoff_env_step(env, dt), NPSOFF_OK);
        for (int c = 0; c < 3; c++) {
            double ti = i * dt;
            P = fmax(P, fabs(p0[c] + v0[c] * ti + 0.5 * a[c] * ti * ti));
            V = fmax(V, fabs(v0[c] + a[c] * ti));
        }
    }
    assert_int_equal(npsoff_object_get_state(env, id, &s), NPSOFF_OK);
    /* p and v changed every step: float32 values; q does not turn (only the normalisation's
     * rounding could move it, and does not here: within 4 u of where it was set) */
    for (int c = 0; c < 3; c++)
        assert_true(is_float(s.position[c]) && is_float(s.linear_velocity[c]));
    for (int c = 0; c < 4; c++)
        assert_true(fabs(s.orientation[c] - q[c]) < 4 * U);
    double ep = 0, ev = 0;
    for (int c = 0; c < 3; c++) {
        double pc = integ == NPSOFF_INTEGRATOR_RK4 ? p0[c] + v0[c] * t + 0.5 * a[c] * t * t
                                                   : p0[c] + v0[c] * t + a[c] * dt * dt * n * (n + 1) / 2.0;
        ep = fmax(ep, fabs(s.position[c] - pc));
        ev = fmax(ev, fabs(s.linear_velocity[c] - (v0[c] + a[c] * t)));
    }
    double bp = bound_p(k, n, P, V, t, dt), bv = bound_v(k, n, V, A, t, dt);
    if (ep > bp || ev > bv)
        fail_msg("%s constant force: |dp| %g (bound %g), |dv| %g (bound %g)", npsoff_integrator_name(integ),
                 ep, bp, ev, bv);
    assert_true(ep > 0); /* float32 arithmetic: not the double's bits */
    npsoff_env_destroy(env);
}

static void test_constant_force(void **state) {
    (void)state;
    push(NPSOFF_INTEGRATOR_SEMI_IMPLICIT, 2);
    push(NPSOFF_INTEGRATOR_RK4, 4);
}

/* A spinning body: torque free, no gravity, spinning at w = 2 rad/s about its principal Z axis
 * (moments 1, 1.5, 2).  w stays exactly w; the orientation turns about Z by, per step,
 * 2 atan(w dt / 2) with semi-implicit Euler (its first-order quaternion map, docs/runtime.md
 * section 5) and w dt with RK4 (its truncation error, some 1e-11 rad a step here, is far
 * below float32's).  The docs' bound on the angle after n steps: 4 n u rad. */
static void spin(npsoff_integrator integ) {
    const int n = 2000;
    const double dt = 0.01, w = 2;
    npsoff_env *env = make(integ, NPSOFF_PRECISION_SINGLE, NPSOFF_SIMD_AUTO, 1);
    const double p0[3] = {0, 0, 0}, v0[3] = {0, 0, 0}, w0[3] = {0, 0, w};
    npsoff_object_id id = add_body(env, p0, v0, w0);
    for (int i = 0; i < n; i++)
        assert_int_equal(npsoff_env_step(env, dt), NPSOFF_OK);
    npsoff_object_state s;
    assert_int_equal(npsoff_object_get_state(env, id, &s), NPSOFF_OK);
    assert_state_float(&s);
    assert_true(s.angular_velocity[2] == (double)(float)w);
    assert_true(s.angular_velocity[0] == 0 && s.angular_velocity[1] == 0);
    double step = integ == NPSOFF_INTEGRATOR_RK4 ? w * dt : 2 * atan(w * dt / 2);
    double want = fmod(n * step, 2 * PI); /* q = (cos(a / 2), 0, 0, sin(a / 2)) */
    double got = 2 * atan2(s.orientation[3], s.orientation[0]);
    double err = fabs(remainder(got - want, 2 * PI));
    if (err > 4 * n * U)
        fail_msg("%s spin: angle %.9g, closed form %.9g: error %g (bound %g)", npsoff_integrator_name(integ),
                 got, want, err, 4 * n * U);
    assert_true(fabs(s.orientation[1]) < 1e-6 && fabs(s.orientation[2]) < 1e-6);
    double norm = sqrt(s.orientation[0] * s.orientation[0] + s.orientation[3] * s.orientation[3]);
    assert_true(fabs(norm - 1) < 4 * U);
    npsoff_env_destroy(env);
}

static void test_spinning_body(void **state) {
    (void)state;
    spin(NPSOFF_INTEGRATOR_SEMI_IMPLICIT);
    spin(NPSOFF_INTEGRATOR_RK4);
}

/* ---- the scene of test_simd.c (stepscene.h), for bytes ---- */

enum { NOBJ = 37, NSTEPS = 60 };

static npsoff_env *scene(npsoff_integrator integ, globals_mode gm, npsoff_precision prec, npsoff_simd simd,
                         unsigned threads, int nobj, npsoff_object_id *ids) {
    npsoff_env *env = make(integ, prec, simd, threads);
    stepscene_fill(env, gm, nobj, ids);
    return env;
}

static uint64_t fnv(uint64_t h, const void *p, size_t n) {
    const unsigned char *b = p;
    for (size_t i = 0; i < n; i++)
        h = (h ^ b[i]) * 1099511628211ULL;
    return h;
}

/* The scene stepped NSTEPS times: the states' hash, the frozen count, object 0's state. */
static uint64_t run(npsoff_integrator integ, globals_mode gm, npsoff_precision prec, npsoff_simd simd,
                    unsigned threads, int nobj, size_t *frozen, npsoff_object_state *first) {
    npsoff_object_id *ids = malloc(sizeof *ids * (size_t)nobj);
    assert_non_null(ids);
    npsoff_env *env = scene(integ, gm, prec, simd, threads, nobj, ids);
    for (int k = 0; k < NSTEPS; k++)
        assert_int_equal(npsoff_env_step(env, 0.01), NPSOFF_OK);
    uint64_t h = 14695981039346656037ULL;
    for (int i = 0; i < nobj; i++) {
        npsoff_object_state s;
        assert_int_equal(npsoff_object_get_state(env, ids[i], &s), NPSOFF_OK);
        h = fnv(h, &s, sizeof s);
        if (i == 0 && first) *first = s;
    }
    npsoff_env_stats st;
    npsoff_env_stats_get(env, &st);
    *frozen = st.frozen_objects;
    npsoff_env_destroy(env);
    free(ids);
    return h;
}

/* Every variant this build and processor run gives the same bytes in single precision, for
 * both vector integrators and every mode, whole and partial blocks, sleeping objects and one
 * that freezes. */
static void test_variants_identical(void **state) {
    (void)state;
    for (int ig = 0; ig < 2; ig++)
        for (int gm = 0; gm < G_COUNT; gm++) {
            npsoff_integrator integ = ig ? NPSOFF_INTEGRATOR_SEMI_IMPLICIT : NPSOFF_INTEGRATOR_RK4;
            uint64_t first = 0;
            npsoff_simd first_v = NPSOFF_SIMD_AUTO;
            for (unsigned v = 1; v < NPSOFF_SIMD_COUNT; v++) {
                if (!npsoff_simd_supported((npsoff_simd)v)) continue;
                size_t frozen;
                npsoff_object_state s0;
                uint64_t h = run(integ, (globals_mode)gm, NPSOFF_PRECISION_SINGLE, (npsoff_simd)v, 1, NOBJ,
                                 &frozen, &s0);
                assert_int_equal(frozen, 1);
                /* (its tensor is not diagonal: the getters turn the float32 state into the object
                 * frame in double, so the values are not float32's) */
                assert_true(isfinite(s0.position[0]));
                if (first_v == NPSOFF_SIMD_AUTO) {
                    first_v = (npsoff_simd)v, first = h;
                    continue;
                }
                if (h != first)
                    fail_msg("single, %s, mode %d: %s and %s differ", npsoff_integrator_name(integ), gm,
                             npsoff_simd_name(first_v), npsoff_simd_name((npsoff_simd)v));
            }
        }
}

/* One thread or two (the step split between them) give the same bytes, on 2001 objects. */
static void test_threads_identical(void **state) {
    (void)state;
    for (int ig = 0; ig < 2; ig++) {
        npsoff_integrator integ = ig ? NPSOFF_INTEGRATOR_SEMI_IMPLICIT : NPSOFF_INTEGRATOR_RK4;
        size_t f1, f2;
        uint64_t h1 = run(integ, G_QUADRATIC, NPSOFF_PRECISION_SINGLE, NPSOFF_SIMD_AUTO, 1, 2001, &f1, NULL);
        uint64_t h2 = run(integ, G_QUADRATIC, NPSOFF_PRECISION_SINGLE, NPSOFF_SIMD_AUTO, 2, 2001, &f2, NULL);
        assert_int_equal(f1, f2);
        assert_true(h1 == h2);
    }
}

/* The option off gives the bits it gave before it existed: the FNV-1a hashes of the scene's
 * states, recorded with main at 01340ed (before the option; the same under every SIMD variant
 * there), for every integrator and mode, with the precision left to AUTO (NPSOFF_PRECISION
 * unset) and with DOUBLE given; and single gives other bits (so the comparison would see a
 * change).  A deliberate change to the double step changes these: record them again then,
 * saying why.  RK4's were recorded again in the ninth session: its kernel with gravity only
 * (mode 0, and every mode's asleep objects, which step with the sums at zero) takes the
 * translational sums in closed form and stage 1's |q|^2 as 1 (runtime/step_kernel.h,
 * KRK4F_*), which rounds p and v differently (q and w are the same bits); the same under
 * every SIMD variant (test_simd). */
static void test_double_unchanged(void **state) {
    (void)state;
    static const uint64_t before[NPSOFF_INTEGRATOR_COUNT][G_COUNT] = {
        {0x8489a3c76c2d872bULL, 0xbdb7b949d1641399ULL, 0xf6218c33ef299db6ULL},
        {0xc9dc8284b0eb41f2ULL, 0x1f76182940515172ULL, 0x7bc0141105b4b5b0ULL},
        {0xb471711160712131ULL, 0x98d55da35d0d12e2ULL, 0xde5d4495ecd9d5f5ULL},
    };
    char *saved = getenv("NPSOFF_PRECISION") ? strdup(getenv("NPSOFF_PRECISION")) : NULL;
    unsetenv("NPSOFF_PRECISION");
    for (int ig = 0; ig < NPSOFF_INTEGRATOR_COUNT; ig++)
        for (int gm = 0; gm < G_COUNT; gm++) {
            size_t frozen;
            uint64_t a = run((npsoff_integrator)ig, (globals_mode)gm, NPSOFF_PRECISION_AUTO, NPSOFF_SIMD_AUTO,
                             1, NOBJ, &frozen, NULL);
            uint64_t d = run((npsoff_integrator)ig, (globals_mode)gm, NPSOFF_PRECISION_DOUBLE,
                             NPSOFF_SIMD_AUTO, 1, NOBJ, &frozen, NULL);
            uint64_t s = run((npsoff_integrator)ig, (globals_mode)gm, NPSOFF_PRECISION_SINGLE,
                             NPSOFF_SIMD_AUTO, 1, NOBJ, &frozen, NULL);
            if (a != before[ig][gm] || d != before[ig][gm])
                fail_msg("%s mode %d: double hashes 0x%016llx (auto), 0x%016llx (double), before 0x%016llx",
                         npsoff_integrator_name((npsoff_integrator)ig), gm, (unsigned long long)a,
                         (unsigned long long)d, (unsigned long long)before[ig][gm]);
            if (ig == NPSOFF_INTEGRATOR_PAPER)
                assert_true(s == d); /* the paper's scalar kernel steps the doubles in either */
            else
                assert_true(s != d);
        }
    if (saved) {
        setenv("NPSOFF_PRECISION", saved, 1);
        free(saved);
    }
}

/* The API's boundary: a value set is returned as given until a step changes it; what a step
 * changed is a float32 value converted exactly; the bytes a body-step halve. */
static void test_boundary(void **state) {
    (void)state;
    npsoff_env *env = make(NPSOFF_INTEGRATOR_SEMI_IMPLICIT, NPSOFF_PRECISION_SINGLE, NPSOFF_SIMD_AUTO, 1);
    const double p0[3] = {0.1, 1.0 / 3, 1e-3}, v0[3] = {0.7, -0.3, 0.2}, w0[3] = {0.1, 0.2, 0.3};
    npsoff_object_id id = add_body(env, p0, v0, w0);
    npsoff_object_state s;
    assert_int_equal(npsoff_object_get_state(env, id, &s), NPSOFF_OK);
    assert_true(s.position[1] == 1.0 / 3); /* not rounded yet */
    assert_false(is_float(s.position[1]));
    assert_int_equal(npsoff_env_step(env, 0.01), NPSOFF_OK);
    assert_int_equal(npsoff_object_get_state(env, id, &s), NPSOFF_OK);
    /* what the step changed is float32's; what it did not (no force: the velocities) keeps
     * the bits it was set with */
    for (int k = 0; k < 3; k++)
        assert_true(is_float(s.position[k]));
    for (int k = 0; k < 4; k++)
        assert_true(is_float(s.orientation[k]));
    assert_true(memcmp(s.linear_velocity, v0, sizeof v0) == 0);
    assert_false(is_float(s.linear_velocity[0]));
    /* one step from the rounded state: close to the double's */
    assert_true(fabs(s.position[1] - (1.0 / 3 - 0.3 * 0.01)) < 1e-6);
    /* a value set after the step is kept, the others are the step's */
    double pos[3] = {5.5, 1.0 / 7, -2};
    assert_int_equal(npsoff_object_set(env, id, NPSOFF_POSITION, pos), NPSOFF_OK);
    double got[3];
    assert_int_equal(npsoff_object_get(env, id, NPSOFF_POSITION, got), NPSOFF_OK);
    assert_true(memcmp(got, pos, sizeof got) == 0);
    assert_int_equal(npsoff_env_step_bytes_per_object(env), 144);
    assert_int_equal(npsoff_env_set_integrator(env, NPSOFF_INTEGRATOR_PAPER), NPSOFF_OK);
    assert_int_equal(npsoff_env_step_bytes_per_object(env), 288);
    assert_int_equal(npsoff_env_set_integrator(env, NPSOFF_INTEGRATOR_RK4), NPSOFF_OK);
    assert_int_equal(npsoff_env_step_bytes_per_object(env), 144);
    /* back to double: the rounded state stays, and double steps follow */
    assert_int_equal(npsoff_env_step(env, 0.01), NPSOFF_OK);
    npsoff_object_state before;
    assert_int_equal(npsoff_object_get_state(env, id, &before), NPSOFF_OK);
    assert_int_equal(npsoff_env_set_precision(env, NPSOFF_PRECISION_DOUBLE), NPSOFF_OK);
    assert_int_equal(npsoff_env_precision(env), NPSOFF_PRECISION_DOUBLE);
    assert_int_equal(npsoff_object_get_state(env, id, &s), NPSOFF_OK);
    assert_true(memcmp(&s, &before, sizeof s) == 0);
    assert_int_equal(npsoff_env_step_bytes_per_object(env), 280); /* no global force: no 1 / m */
    assert_int_equal(npsoff_env_step(env, 0.01), NPSOFF_OK);
    assert_int_equal(npsoff_object_get_state(env, id, &s), NPSOFF_OK);
    assert_false(is_float(s.position[0]) && is_float(s.position[1]) && is_float(s.position[2]) &&
                 is_float(s.orientation[0]) && is_float(s.orientation[3]));
    npsoff_env_destroy(env);
}

/* Growing the record (objects added after steps) keeps every state; a single object's step
 * (npsoff_object_step) is the float32 kernel's too; an object whose state overflows float32
 * freezes at its last finite state and the others go on. */
static void test_growth_and_freezing(void **state) {
    (void)state;
    npsoff_env *env = make(NPSOFF_INTEGRATOR_SEMI_IMPLICIT, NPSOFF_PRECISION_SINGLE, NPSOFF_SIMD_AUTO, 1);
    npsoff_global_def gd = npsoff_global_default_def();
    assert_int_equal(npsoff_env_add_global(env, &gd, NULL), NPSOFF_OK);
    enum { FIRST = 10, MORE = 300 };
    npsoff_object_id ids[FIRST + MORE];
    for (int i = 0; i < FIRST; i++) {
        const double p[3] = {i, 10, 0}, v[3] = {0, 1, 0}, w[3] = {0, 0.5, 0};
        ids[i] = add_body(env, p, v, w);
    }
    for (int k = 0; k < 5; k++)
        assert_int_equal(npsoff_env_step(env, 0.01), NPSOFF_OK);
    npsoff_object_state was[FIRST];
    for (int i = 0; i < FIRST; i++)
        assert_int_equal(npsoff_object_get_state(env, ids[i], &was[i]), NPSOFF_OK);
    /* steps again so that the float32 record is newer than the doubles, then grow */
    assert_int_equal(npsoff_env_step(env, 0.01), NPSOFF_OK);
    for (int i = 0; i < FIRST; i++) {
        npsoff_object_state s;
        assert_int_equal(npsoff_object_get_state(env, ids[i], &s), NPSOFF_OK);
        assert_true(s.position[1] != was[i].position[1]);
        was[i] = s;
    }
    assert_int_equal(npsoff_env_step(env, 0.01), NPSOFF_OK);
    npsoff_object_state stepped[FIRST];
    for (int i = 0; i < FIRST; i++)
        assert_int_equal(npsoff_object_get_state(env, ids[i], &stepped[i]), NPSOFF_OK);
    for (int i = FIRST; i < FIRST + MORE; i++) {
        const double p[3] = {i, 0, 0}, v[3] = {0, 0, 0}, w[3] = {0, 0, 0};
        ids[i] = add_body(env, p, v, w);
    }
    for (int i = 0; i < FIRST; i++) {
        npsoff_object_state s;
        assert_int_equal(npsoff_object_get_state(env, ids[i], &s), NPSOFF_OK);
        assert_true(memcmp(&s, &stepped[i], sizeof s) == 0);
    }
    /* one object's step moves it as the environment's step would have: a twin of object 3
     * stepped eight times by its environment (the seven above and this one) */
    npsoff_env *twin = make(NPSOFF_INTEGRATOR_SEMI_IMPLICIT, NPSOFF_PRECISION_SINGLE, NPSOFF_SIMD_AUTO, 1);
    assert_int_equal(npsoff_env_add_global(twin, &gd, NULL), NPSOFF_OK);
    const double tp[3] = {3, 10, 0}, tv[3] = {0, 1, 0}, tw[3] = {0, 0.5, 0};
    npsoff_object_id tid = add_body(twin, tp, tv, tw);
    for (int k = 0; k < 8; k++)
        assert_int_equal(npsoff_env_step(twin, 0.01), NPSOFF_OK);
    assert_int_equal(npsoff_object_step(env, ids[3], 0.01), NPSOFF_OK);
    npsoff_object_state a, b;
    assert_int_equal(npsoff_object_get_state(env, ids[3], &a), NPSOFF_OK);
    assert_int_equal(npsoff_object_get_state(twin, tid, &b), NPSOFF_OK);
    assert_true(memcmp(&a, &b, sizeof a) == 0);
    npsoff_env_destroy(twin);
    /* a force of 1e30 N on 1e-10 kg: 1e40 m/s^2 is beyond float32 after one step */
    npsoff_object_def od = npsoff_object_default_def();
    od.mass = 1e-10;
    od.position[1] = 2;
    npsoff_object_id big;
    assert_int_equal(npsoff_env_add_object(env, &od, &big), NPSOFF_OK);
    npsoff_force_def fd = npsoff_force_default_def();
    fd.direction[0] = 1;
    fd.magnitude = 1e30;
    assert_int_equal(npsoff_object_add_force(env, big, &fd, NULL), NPSOFF_OK);
    assert_int_equal(npsoff_env_step(env, 0.01), NPSOFF_OK);
    npsoff_env_stats st;
    npsoff_env_stats_get(env, &st);
    assert_int_equal(st.frozen_objects, 1);
    npsoff_object_state s;
    assert_int_equal(npsoff_object_get_state(env, big, &s), NPSOFF_OK);
    assert_true(s.position[1] == 2 && s.position[0] == 0 && s.linear_velocity[0] == 0);
    assert_int_equal(npsoff_object_get_state(env, ids[0], &s), NPSOFF_OK);
    assert_true(isfinite(s.position[1]) && s.position[1] != stepped[0].position[1]);
    npsoff_env_destroy(env);
}

/* The setting: names, the environment variable (AUTO reads it; the field wins; a name that is
 * none refuses the creation with a detail), and values out of range. */
static void test_setting(void **state) {
    (void)state;
    static const char *const names[] = {"auto", "double", "single"};
    for (unsigned p = 0; p < NPSOFF_PRECISION_COUNT; p++) {
        npsoff_precision out;
        assert_string_equal(npsoff_precision_name((npsoff_precision)p), names[p]);
        assert_int_equal(npsoff_precision_parse(names[p], &out), NPSOFF_OK);
        assert_int_equal(out, p);
    }
    npsoff_precision out = NPSOFF_PRECISION_DOUBLE;
    assert_int_equal(npsoff_precision_parse("float", &out), NPSOFF_ERR_NOT_FOUND);
    assert_int_equal(out, NPSOFF_PRECISION_DOUBLE);
    assert_string_equal(npsoff_precision_name((npsoff_precision)9), "?");

    char *saved = getenv("NPSOFF_PRECISION") ? strdup(getenv("NPSOFF_PRECISION")) : NULL;
    npsoff_env *env = NULL;
    unsetenv("NPSOFF_PRECISION");
    assert_int_equal(npsoff_env_create(NULL, &env), NPSOFF_OK);
    assert_int_equal(npsoff_env_precision(env), NPSOFF_PRECISION_DOUBLE);
    npsoff_env_destroy(env);
    assert_int_equal(setenv("NPSOFF_PRECISION", "single", 1), 0);
    assert_int_equal(npsoff_env_create(NULL, &env), NPSOFF_OK);
    assert_int_equal(npsoff_env_precision(env), NPSOFF_PRECISION_SINGLE);
    assert_int_equal(npsoff_env_set_precision(env, NPSOFF_PRECISION_DOUBLE), NPSOFF_OK);
    assert_int_equal(npsoff_env_precision(env), NPSOFF_PRECISION_DOUBLE);
    assert_int_equal(npsoff_env_set_precision(env, NPSOFF_PRECISION_AUTO), NPSOFF_OK); /* the variable */
    assert_int_equal(npsoff_env_precision(env), NPSOFF_PRECISION_SINGLE);
    assert_int_equal(npsoff_env_set_precision(env, (npsoff_precision)7), NPSOFF_ERR_ARGUMENT);
    assert_string_equal(npsoff_runtime_error(), "precision 7: not an npsoff_precision");
    assert_int_equal(npsoff_env_precision(env), NPSOFF_PRECISION_SINGLE);
    npsoff_env_destroy(env);
    npsoff_env_def def = npsoff_env_default_def();
    def.precision = NPSOFF_PRECISION_DOUBLE; /* the field wins */
    assert_int_equal(npsoff_env_create(&def, &env), NPSOFF_OK);
    assert_int_equal(npsoff_env_precision(env), NPSOFF_PRECISION_DOUBLE);
    npsoff_env_destroy(env);
    assert_int_equal(setenv("NPSOFF_PRECISION", "half", 1), 0);
    env = NULL;
    assert_int_equal(npsoff_env_create(NULL, &env), NPSOFF_ERR_ARGUMENT);
    assert_null(env);
    assert_string_equal(npsoff_runtime_error(),
                        "NPSOFF_PRECISION=half: not a precision (one of auto, double, single)");
    def.precision = (npsoff_precision)5;
    assert_int_equal(npsoff_env_create(&def, &env), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_env_set_precision(NULL, NPSOFF_PRECISION_SINGLE), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_env_precision(NULL), NPSOFF_PRECISION_DOUBLE);
    if (saved) {
        setenv("NPSOFF_PRECISION", saved, 1);
        free(saved);
    } else
        unsetenv("NPSOFF_PRECISION");
}

/* npsoff_object_set keeps the value it was given (an object with its origin at the centre of
 * mass, unturned, so that no conversion rounds), in both precisions before a step; a refusal
 * still says what it refused (the value is formatted only then: runtime/env.c). */
static void test_set_values_unchanged(void **state) {
    (void)state;
    static const npsoff_object_param params[] = {
        NPSOFF_POSITION,       NPSOFF_WORLD_LINEAR_VELOCITY, NPSOFF_LINEAR_VELOCITY, NPSOFF_ANGULAR_VELOCITY,
        NPSOFF_VIEWPOINT,      NPSOFF_BOUNDING_EXTENT,       NPSOFF_POSITION_LOWER,  NPSOFF_POSITION_UPPER,
        NPSOFF_CENTER_OF_MASS,
    };
    const double vals[][3] = {{1.0 / 3, 12345.678, 1e-300}, {-7.25, 0.1, 2.0 / 7}, {0, 1e-5, 1e5}};
    for (int pr = 0; pr < 2; pr++) {
        npsoff_env *env = make(NPSOFF_INTEGRATOR_RK4, pr ? NPSOFF_PRECISION_SINGLE : NPSOFF_PRECISION_DOUBLE,
                               NPSOFF_SIMD_AUTO, 1);
        npsoff_object_def od = npsoff_object_default_def();
        npsoff_object_id id;
        assert_int_equal(npsoff_env_add_object(env, &od, &id), NPSOFF_OK);
        for (size_t p = 0; p < sizeof params / sizeof params[0]; p++)
            for (size_t k = 0; k < sizeof vals / sizeof vals[0]; k++) {
                double v[3], got[3];
                memcpy(v, vals[k], sizeof v);
                if (params[p] == NPSOFF_BOUNDING_EXTENT || params[p] == NPSOFF_POSITION_UPPER)
                    for (int c = 0; c < 3; c++)
                        v[c] = fabs(v[c]) + 1e6;
                if (params[p] == NPSOFF_POSITION_LOWER)
                    for (int c = 0; c < 3; c++)
                        v[c] = -fabs(v[c]) - 1e6;
                assert_int_equal(npsoff_object_set(env, id, params[p], v), NPSOFF_OK);
                assert_int_equal(npsoff_object_get(env, id, params[p], got), NPSOFF_OK);
                if (memcmp(got, v, sizeof v) != 0)
                    fail_msg(
                        "parameter %d, values %zu: (%.17g, %.17g, %.17g) came back as (%.17g, %.17g, %.17g)",
                        (int)params[p], k, v[0], v[1], v[2], got[0], got[1], got[2]);
                if (params[p] == NPSOFF_CENTER_OF_MASS) { /* put it back: the position is the origin's */
                    const double zero[3] = {0, 0, 0};
                    assert_int_equal(npsoff_object_set(env, id, params[p], zero), NPSOFF_OK);
                }
            }
        const double bad[3] = {NAN, 0, 1}, neg[3] = {1, -2, 3}, up[3] = {-1e9, 0, 0};
        assert_int_equal(npsoff_object_set(env, id, NPSOFF_POSITION, bad), NPSOFF_ERR_ARGUMENT);
        assert_string_equal(npsoff_runtime_error(), "position (nan, 0, 1): must be finite");
        assert_int_equal(npsoff_object_set(env, id, NPSOFF_BOUNDING_EXTENT, neg), NPSOFF_ERR_ARGUMENT);
        assert_string_equal(npsoff_runtime_error(), "bounding_extent (1, -2, 3) m: must be finite and >= 0");
        assert_int_equal(npsoff_object_set(env, id, NPSOFF_POSITION_UPPER, bad), NPSOFF_ERR_ARGUMENT);
        assert_string_equal(npsoff_runtime_error(), "position_upper (nan, 0, 1): NaN is no bound");
        assert_int_equal(npsoff_object_set(env, id, NPSOFF_POSITION_UPPER, up), NPSOFF_ERR_ARGUMENT);
        assert_non_null(
            strstr(npsoff_runtime_error(), "position_upper (-1e+09, 0, 0): below the lower bound ("));
        npsoff_env_destroy(env);
    }
}

/* Out of memory (testutil.h's failing allocator, each allocation refused in turn, alone): the
 * environment's creation, the growth of both records and the switch to single either succeed
 * or fail with NPSOFF_ERR_NOMEM having changed nothing: retried, the run ends with the bytes
 * of a run that never failed, and nothing leaks. */
enum { OOM_N = 40 };
static uint64_t oom_stage(bool *failed) {
    npsoff_env_def def = npsoff_env_default_def();
    def.integrator = NPSOFF_INTEGRATOR_SEMI_IMPLICIT;
    def.precision = NPSOFF_PRECISION_SINGLE;
    def.threads = 1;
    npsoff_env *env = NULL;
    npsoff_status st;
    while ((st = npsoff_env_create(&def, &env)) == NPSOFF_ERR_NOMEM)
        *failed = true;
    assert_int_equal(st, NPSOFF_OK);
    npsoff_global_def gd = npsoff_global_default_def();
    while ((st = npsoff_env_add_global(env, &gd, NULL)) == NPSOFF_ERR_NOMEM)
        *failed = true;
    assert_int_equal(st, NPSOFF_OK);
    npsoff_object_id ids[OOM_N];
    for (int i = 0; i < OOM_N; i++) {
        npsoff_object_def od = npsoff_object_default_def();
        od.position[0] = i, od.linear_velocity[1] = 0.1 * i, od.angular_velocity[2] = 0.3;
        while ((st = npsoff_env_add_object(env, &od, &ids[i])) == NPSOFF_ERR_NOMEM)
            *failed = true;
        assert_int_equal(st, NPSOFF_OK);
        if (i == OOM_N / 2) {
            assert_int_equal(npsoff_env_step(env, 0.01), NPSOFF_OK);
            assert_int_equal(npsoff_env_set_precision(env, NPSOFF_PRECISION_DOUBLE), NPSOFF_OK);
            while ((st = npsoff_env_set_precision(env, NPSOFF_PRECISION_SINGLE)) == NPSOFF_ERR_NOMEM) {
                *failed = true;
                assert_int_equal(npsoff_env_precision(env), NPSOFF_PRECISION_DOUBLE);
            }
            assert_int_equal(st, NPSOFF_OK);
        }
    }
    for (int k = 0; k < 3; k++)
        assert_int_equal(npsoff_env_step(env, 0.01), NPSOFF_OK);
    uint64_t h = 14695981039346656037ULL;
    for (int i = 0; i < OOM_N; i++) {
        npsoff_object_state s;
        assert_int_equal(npsoff_object_get_state(env, ids[i], &s), NPSOFF_OK);
        h = fnv(h, &s, sizeof s);
    }
    npsoff_env_destroy(env);
    return h;
}

static void test_out_of_memory(void **state) {
    (void)state;
    bool failed = false;
    const uint64_t want = oom_stage(&failed);
    assert_false(failed);
    unsigned long n;
    for (n = 1; n < 10000; n++) {
        tu_oom_begin(false);
        tu_oom()->persistent = false;
        tu_oom_refuse_from(n);
        failed = false;
        uint64_t h = oom_stage(&failed);
        npsoff_set_allocator(NULL);
        if (tu_oom()->live != 0) fail_msg("allocation %lu refused: %ld blocks leaked", n, tu_oom()->live);
        if (h != want)
            fail_msg("allocation %lu refused: the states differ from the run that never failed", n);
        if (tu_oom()->failures == 0) break;
        assert_true(failed);
    }
    assert_true(n > 5 && n < 10000);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_free_fall),         cmocka_unit_test(test_constant_force),
        cmocka_unit_test(test_spinning_body),     cmocka_unit_test(test_variants_identical),
        cmocka_unit_test(test_threads_identical), cmocka_unit_test(test_double_unchanged),
        cmocka_unit_test(test_boundary),          cmocka_unit_test(test_growth_and_freezing),
        cmocka_unit_test(test_setting),           cmocka_unit_test(test_set_values_unchanged),
        cmocka_unit_test(test_out_of_memory),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
