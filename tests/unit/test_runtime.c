/* test_runtime.c - the simulation runtime core (include/npsoff/runtime.h): handles, object and
 * force parameters, the three integrators against closed forms, constraints, suspension,
 * freezing, determinism across runs and thread counts, orientations and matrices, objects
 * from compiled and binary files, and out-of-memory at every allocation the API makes. */
#include "testutil.h"

#include <float.h>
#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <unistd.h>

#include "npsoff/compiler.h"
#include "npsoff/formats.h"
#include "npsoff/ir.h"
#include "npsoff/load.h"
#include "npsoff/runtime.h"

#define PI 3.14159265358979323846
#define G0 9.80665

/* ---- helpers ---- */

static void near(double got, double want, double rel, const char *what) {
    double tol = rel * (fabs(want) > 1 ? fabs(want) : 1);
    if (!(fabs(got - want) <= tol))
        fail_msg("%s: got %.17g, want %.17g (tolerance %.3g)", what, got, want, tol);
}

static void near3(const double got[3], const double want[3], double rel, const char *what) {
    char buf[96];
    for (int k = 0; k < 3; k++) {
        snprintf(buf, sizeof buf, "%s[%d]", what, k);
        near(got[k], want[k], rel, buf);
    }
}

/* With threads other than 1 the step is split from 16 moving objects on (the default waits
 * for thousands), so that small scenes test the split and its partial blocks too. */
static npsoff_env *env_new(npsoff_integrator integrator, unsigned threads) {
    npsoff_env_def d = npsoff_env_default_def();
    assert_int_equal(d.parallel_min, 0);
    d.integrator = integrator;
    d.threads = threads;
    if (threads != 1) d.parallel_min = 16;
    npsoff_env *env = NULL;
    assert_int_equal(npsoff_env_create(&d, &env), NPSOFF_OK);
    assert_non_null(env);
    return env;
}

static npsoff_object_id add(npsoff_env *env, const npsoff_object_def *def) {
    npsoff_object_id id;
    assert_int_equal(npsoff_env_add_object(env, def, &id), NPSOFF_OK);
    assert_false(npsoff_object_is_null(id));
    return id;
}

static npsoff_force_id add_force(npsoff_env *env, npsoff_object_id obj, const double origin[3],
                                 const double dir[3], double magnitude) {
    npsoff_force_def f = npsoff_force_default_def();
    memcpy(f.origin, origin, sizeof f.origin);
    memcpy(f.direction, dir, sizeof f.direction);
    f.magnitude = magnitude;
    npsoff_force_id id;
    assert_int_equal(npsoff_object_add_force(env, obj, &f, &id), NPSOFF_OK);
    return id;
}

static npsoff_global_id add_gravity(npsoff_env *env) {
    npsoff_global_def g = npsoff_global_default_def();
    g.name = "gravity";
    npsoff_global_id id;
    assert_int_equal(npsoff_env_add_global(env, &g, &id), NPSOFF_OK);
    return id;
}

static void get3(const npsoff_env *env, npsoff_object_id id, npsoff_object_param p, double out[3]) {
    assert_int_equal(npsoff_object_get(env, id, p, out), NPSOFF_OK);
}

static void set3(npsoff_env *env, npsoff_object_id id, npsoff_object_param p, double x, double y, double z) {
    const double v[3] = {x, y, z};
    assert_int_equal(npsoff_object_set(env, id, p, v), NPSOFF_OK);
}

/* The whole dynamic state, for bit-for-bit comparisons. */
typedef struct snap {
    double p[3], v[3], q[4], w[3];
} snap;

static snap state_of(const npsoff_env *env, npsoff_object_id id) {
    snap s;
    get3(env, id, NPSOFF_WORLD_CENTER_OF_MASS, s.p);
    get3(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, s.v);
    assert_int_equal(npsoff_object_get_quaternion(env, id, s.q), NPSOFF_OK);
    get3(env, id, NPSOFF_ANGULAR_VELOCITY, s.w);
    return s;
}

static void steps(npsoff_env *env, int n, double dt) {
    for (int i = 0; i < n; i++)
        assert_int_equal(npsoff_env_step(env, dt), NPSOFF_OK);
}

/* R = R_Y(yaw) R_Z(pitch) R_X(roll), built from the three elementary matrices. */
static void matrix_from_euler(double roll, double yaw, double pitch, double r[3][3]) {
    double rx[3][3] = {{1, 0, 0}, {0, cos(roll), -sin(roll)}, {0, sin(roll), cos(roll)}};
    double ry[3][3] = {{cos(yaw), 0, sin(yaw)}, {0, 1, 0}, {-sin(yaw), 0, cos(yaw)}};
    double rz[3][3] = {{cos(pitch), -sin(pitch), 0}, {sin(pitch), cos(pitch), 0}, {0, 0, 1}};
    double t[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            t[i][j] = 0;
            for (int k = 0; k < 3; k++)
                t[i][j] += rz[i][k] * rx[k][j];
        }
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            r[i][j] = 0;
            for (int k = 0; k < 3; k++)
                r[i][j] += ry[i][k] * t[k][j];
        }
}

static void quat_matrix(const double q[4], double r[3][3]) {
    double w = q[0], x = q[1], y = q[2], z = q[3];
    double m[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                      {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                      {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
    memcpy(r, m, sizeof m);
}

/* m row-major, as &a[0][0] of a double[3][3] (ISO C before C2x will not add const to a
 * pointer to arrays implicitly). */
static void mat_vec(const double *m, const double v[3], double out[3]) {
    for (int i = 0; i < 3; i++)
        out[i] = m[3 * i] * v[0] + m[3 * i + 1] * v[1] + m[3 * i + 2] * v[2];
}

/* x = A^-1 b by Gaussian elimination with partial pivoting: independent of the runtime's
 * adjugate inverse. */
static void solve3(const double a_in[3][3], const double b_in[3], double x[3]) {
    double a[3][4];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++)
            a[i][j] = a_in[i][j];
        a[i][3] = b_in[i];
    }
    for (int c = 0; c < 3; c++) {
        int p = c;
        for (int r = c + 1; r < 3; r++)
            if (fabs(a[r][c]) > fabs(a[p][c])) p = r;
        for (int j = 0; j < 4; j++) {
            double t = a[c][j];
            a[c][j] = a[p][j];
            a[p][j] = t;
        }
        for (int r = c + 1; r < 3; r++) {
            double f = a[r][c] / a[c][c];
            for (int j = c; j < 4; j++)
                a[r][j] -= f * a[c][j];
        }
    }
    for (int i = 2; i >= 0; i--) {
        double s = a[i][3];
        for (int j = i + 1; j < 3; j++)
            s -= a[i][j] * x[j];
        x[i] = s / a[i][i];
    }
}

static void cross(const double a[3], const double b[3], double out[3]) {
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

/* ---- integrators against closed forms ---- */

static npsoff_object_id projectile(npsoff_env *env) {
    npsoff_object_def d = npsoff_object_default_def();
    d.position[0] = 1, d.position[1] = 2, d.position[2] = 3;
    d.linear_velocity[0] = 10, d.linear_velocity[1] = 20, d.linear_velocity[2] = -5;
    add_gravity(env);
    return add(env, &d);
}

/* RK4 reproduces constant acceleration exactly: p0 + v0 t + g t^2 / 2. */
static void test_projectile_rk4(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4, 1);
    npsoff_object_id id = projectile(env);
    const double dt = 0.01;
    steps(env, 300, dt);
    double t = 300 * dt, p[3], v[3];
    get3(env, id, NPSOFF_POSITION, p);
    get3(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v);
    const double want_p[3] = {1 + 10 * t, 2 + 20 * t - 0.5 * G0 * t * t, 3 - 5 * t};
    const double want_v[3] = {10, 20 - G0 * t, -5};
    near3(p, want_p, 1e-12, "rk4 position");
    near3(v, want_v, 1e-12, "rk4 velocity");
    npsoff_env_stats st;
    npsoff_env_stats_get(env, &st);
    assert_int_equal(st.steps, 300);
    near(st.time, t, 1e-12, "time");
    npsoff_env_destroy(env);
}

/* Semi-implicit Euler is first order: its position runs ahead by exactly g t dt / 2, since
 * p_n = p0 + v0 t + g dt^2 n (n + 1) / 2; the velocity is exact. */
static void test_projectile_semi_implicit(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_SEMI_IMPLICIT, 1);
    npsoff_object_id id = projectile(env);
    const double dt = 0.01;
    const int n = 300;
    steps(env, n, dt);
    double t = n * dt, p[3], v[3];
    get3(env, id, NPSOFF_POSITION, p);
    get3(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v);
    double exact_y = 2 + 20 * t - 0.5 * G0 * t * t;
    near(p[1], exact_y - 0.5 * G0 * t * dt, 1e-12, "semi-implicit y with its O(dt) error");
    near(p[1] - exact_y, -0.5 * G0 * t * dt, 1e-9, "the error itself");
    near(p[0], 1 + 10 * t, 1e-12, "x");
    near(v[1], 20 - G0 * t, 1e-12, "vy");
    npsoff_env_destroy(env);
}

/* A thrust through the centre of mass (which is off the origin) accelerates without turning:
 * x = F t^2 / 2m, no angular velocity, orientation unchanged. */
static void test_thrust_through_com(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4, 1);
    npsoff_object_def d = npsoff_object_default_def();
    d.mass = 4;
    d.center_of_mass[0] = 0.5, d.center_of_mass[1] = -0.25, d.center_of_mass[2] = 0.125;
    d.inertia[0][1] = d.inertia[1][0] = 0.2;
    npsoff_object_id id = add(env, &d);
    const double dir[3] = {1, 0, 0};
    add_force(env, id, d.center_of_mass, dir, 100);
    steps(env, 200, 0.005);
    double t = 1.0, p[3], w[3], q[4];
    get3(env, id, NPSOFF_POSITION, p);
    get3(env, id, NPSOFF_ANGULAR_VELOCITY, w);
    assert_int_equal(npsoff_object_get_quaternion(env, id, q), NPSOFF_OK);
    near(p[0], 100.0 / 4 * t * t / 2, 1e-12, "x");
    near(p[1], 0, 1e-15, "y");
    assert_true(w[0] == 0 && w[1] == 0 && w[2] == 0);
    assert_true(q[0] == 1 && q[1] == 0 && q[2] == 0 && q[3] == 0);
    npsoff_env_destroy(env);
}

/* Off-centre thrust on a full (non-diagonal) tensor: the first step's angular acceleration is
 * I^-1 ((origin - com) x F), and the linear one F / m.  Semi-implicit Euler from rest takes
 * exactly one derivative, so w1 = dt I^-1 tau to rounding; RK4 agrees to O(dt^2). */
static void off_centre(npsoff_integrator integrator, double dt, double rel) {
    npsoff_env *env = env_new(integrator, 1);
    npsoff_object_def d = npsoff_object_default_def();
    d.mass = 3;
    const double inertia[3][3] = {{2.0, -0.3, 0.1}, {-0.3, 3.0, 0.25}, {0.1, 0.25, 4.0}};
    memcpy(d.inertia, inertia, sizeof inertia);
    d.center_of_mass[0] = 0.1, d.center_of_mass[1] = 0.2, d.center_of_mass[2] = -0.1;
    npsoff_object_id id = add(env, &d);
    const double origin[3] = {1.0, 0.5, -0.3}, dir[3] = {0, 3, 4};
    add_force(env, id, origin, dir, 10);
    assert_int_equal(npsoff_object_step(env, id, dt), NPSOFF_OK);
    double f[3] = {0, 6, 8}, r[3], tau[3], alpha[3], w[3], v[3];
    for (int k = 0; k < 3; k++)
        r[k] = origin[k] - d.center_of_mass[k];
    cross(r, f, tau);
    solve3(inertia, tau, alpha);
    get3(env, id, NPSOFF_ANGULAR_VELOCITY, w);
    get3(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v);
    for (int k = 0; k < 3; k++) {
        near(w[k] / dt, alpha[k], rel, "angular acceleration");
        near(v[k] / dt, f[k] / 3, rel, "linear acceleration");
    }
    npsoff_env_destroy(env);
}

static void test_off_centre_thrust(void **state) {
    (void)state;
    off_centre(NPSOFF_INTEGRATOR_SEMI_IMPLICIT, 0.01, 1e-13);
    off_centre(NPSOFF_INTEGRATOR_RK4, 1e-5, 1e-8);
}

/* World angular momentum R I w and energy w.Iw/2 of a body. */
static void momentum(const npsoff_env *env, npsoff_object_id id, const double inertia[3][3], double l[3],
                     double *e) {
    snap s = state_of(env, id);
    double r[3][3], iw[3];
    quat_matrix(s.q, r);
    mat_vec(&inertia[0][0], s.w, iw);
    mat_vec(&r[0][0], iw, l);
    *e = 0.5 * (s.w[0] * iw[0] + s.w[1] * iw[1] + s.w[2] * iw[2]);
}

/* A torque-free asymmetric body with a full tensor tumbles, but its world angular momentum
 * and its energy stay put: within 1e-6 relative over 10,000 RK4 steps at dt = 0.01 s. */
static void test_torque_free_conservation(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4, 1);
    npsoff_object_def d = npsoff_object_default_def();
    const double inertia[3][3] = {{2.0, -0.3, 0.1}, {-0.3, 3.0, 0.25}, {0.1, 0.25, 4.5}};
    memcpy(d.inertia, inertia, sizeof inertia);
    d.angular_velocity[0] = 0.4, d.angular_velocity[1] = 1.0, d.angular_velocity[2] = -0.6;
    d.orientation[0] = 0.3, d.orientation[1] = -1.1, d.orientation[2] = 0.2;
    npsoff_object_id id = add(env, &d);
    double l0[3], e0, l[3], e, worst_l = 0, worst_e = 0;
    momentum(env, id, inertia, l0, &e0);
    double n0 = sqrt(l0[0] * l0[0] + l0[1] * l0[1] + l0[2] * l0[2]);
    for (int i = 0; i < 10000; i++) {
        assert_int_equal(npsoff_env_step(env, 0.01), NPSOFF_OK);
        if (i % 100 == 99) {
            momentum(env, id, inertia, l, &e);
            double dl = sqrt((l[0] - l0[0]) * (l[0] - l0[0]) + (l[1] - l0[1]) * (l[1] - l0[1]) +
                             (l[2] - l0[2]) * (l[2] - l0[2])) /
                        n0;
            if (dl > worst_l) worst_l = dl;
            if (fabs(e - e0) / e0 > worst_e) worst_e = fabs(e - e0) / e0;
        }
    }
    if (worst_l > 1e-6 || worst_e > 1e-6)
        fail_msg("momentum drift %.3g, energy drift %.3g", worst_l, worst_e);
    print_message("torque-free RK4, 10,000 steps: |dL|/|L| <= %.2g, |dE|/E <= %.2g\n", worst_l, worst_e);
    /* The body did tumble: its angular velocity is not what it started with. */
    double w[3];
    get3(env, id, NPSOFF_ANGULAR_VELOCITY, w);
    assert_true(fabs(w[0] - 0.4) + fabs(w[1] - 1.0) + fabs(w[2] + 0.6) > 0.05);
    npsoff_env_destroy(env);
}

/* The runtime steps rotation in the principal frame of the tensor.  That frame must not
 * show: a body whose tensor is P^T D P (not diagonal) turned by P against a body with D
 * moves, under torque-free spin and an off-centre force given in its own frame, exactly as
 * the other one turned by P, and its tensor reads back as it was set. */
static void quat_mul(const double a[4], const double b[4], double out[4]) {
    out[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    out[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    out[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    out[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

static void test_principal_frame_hidden(void **state) {
    (void)state;
    const double half = 0.35, axis[3] = {0.48, -0.6, 0.64}; /* a unit axis, a turn of 0.7 rad */
    const double p[4] = {cos(half), sin(half) * axis[0], sin(half) * axis[1], sin(half) * axis[2]};
    double pm[3][3], pt[3][3];
    quat_matrix(p, pm);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            pt[i][j] = pm[j][i];
    const double dm[3] = {1.0, 2.0, 2.5};
    double ib[3][3]; /* P^T D P */
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            ib[i][j] = 0;
            for (int k = 0; k < 3; k++)
                ib[i][j] += pt[i][k] * dm[k] * pm[k][j];
        }
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < i; j++)
            ib[i][j] = ib[j][i] = 0.5 * (ib[i][j] + ib[j][i]);
    for (int integ = 0; integ < 2; integ++) {
        npsoff_env *env = env_new(integ ? NPSOFF_INTEGRATOR_SEMI_IMPLICIT : NPSOFF_INTEGRATOR_RK4, 1);
        npsoff_object_def a = npsoff_object_default_def();
        a.inertia[0][0] = dm[0], a.inertia[1][1] = dm[1], a.inertia[2][2] = dm[2];
        a.orientation[0] = 0.2, a.orientation[1] = -0.4, a.orientation[2] = 0.9;
        a.angular_velocity[0] = 0.7, a.angular_velocity[1] = 1.5, a.angular_velocity[2] = -0.3;
        npsoff_object_id ia = add(env, &a);
        npsoff_object_id ib_id = add(env, &a);
        double qa[4], qb[4], wb[3], inertia[3][3];
        assert_int_equal(npsoff_object_set_inertia(env, ib_id, (const double(*)[3])ib), NPSOFF_OK);
        assert_int_equal(npsoff_object_inertia(env, ib_id, inertia), NPSOFF_OK);
        assert_memory_equal(inertia, ib, sizeof inertia);
        assert_int_equal(npsoff_object_get_quaternion(env, ia, qa), NPSOFF_OK);
        quat_mul(qa, p, qb);
        assert_int_equal(npsoff_object_set_quaternion(env, ib_id, qb), NPSOFF_OK);
        mat_vec(&pt[0][0], a.angular_velocity, wb);
        set3(env, ib_id, NPSOFF_ANGULAR_VELOCITY, wb[0], wb[1], wb[2]);
        double back[3];
        get3(env, ib_id, NPSOFF_ANGULAR_VELOCITY, back);
        near3(back, wb, 1e-15, "angular velocity read back");
        const double oa[3] = {0.3, -0.5, 0.2}, da[3] = {0.0, 1.0, 2.0};
        double ob[3], db[3];
        mat_vec(&pt[0][0], oa, ob);
        mat_vec(&pt[0][0], da, db);
        add_force(env, ia, oa, da, 2.0);
        add_force(env, ib_id, ob, db, 2.0);
        steps(env, 500, 0.01);
        snap sa = state_of(env, ia), sb = state_of(env, ib_id);
        double want_q[4], want_w[3];
        quat_mul(sa.q, p, want_q);
        if (want_q[0] * sb.q[0] + want_q[1] * sb.q[1] + want_q[2] * sb.q[2] + want_q[3] * sb.q[3] < 0)
            for (int k = 0; k < 4; k++)
                want_q[k] = -want_q[k];
        for (int k = 0; k < 4; k++)
            near(sb.q[k], want_q[k], 1e-11, "orientation");
        mat_vec(&pt[0][0], sa.w, want_w);
        near3(sb.w, want_w, 1e-11, "angular velocity");
        near3(sb.p, sa.p, 1e-11, "position");
        near3(sb.v, sa.v, 1e-11, "velocity");
        /* and it did turn */
        assert_true(fabs(sa.q[0] - qa[0]) > 0.1);
        npsoff_env_destroy(env);
    }
}

/* The tennis-racket theorem: spin about the intermediate axis with a small perturbation
 * flips over (w_y reverses) and back, while spin about the largest axis stays put. */
static void test_intermediate_axis_flip(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4, 1);
    npsoff_object_def d = npsoff_object_default_def();
    d.inertia[0][0] = 1, d.inertia[1][1] = 2, d.inertia[2][2] = 3;
    d.angular_velocity[0] = 1e-3, d.angular_velocity[1] = 2, d.angular_velocity[2] = 1e-3;
    npsoff_object_id middle = add(env, &d);
    d.angular_velocity[0] = 1e-3, d.angular_velocity[1] = 1e-3, d.angular_velocity[2] = 2;
    npsoff_object_id largest = add(env, &d);
    double min_y = INFINITY, min_z = INFINITY, w[3];
    bool back = false;
    for (int i = 0; i < 10000; i++) {
        assert_int_equal(npsoff_env_step(env, 0.01), NPSOFF_OK);
        get3(env, middle, NPSOFF_ANGULAR_VELOCITY, w);
        if (w[1] < min_y) min_y = w[1];
        if (min_y < -1.9 && w[1] > 1.9) back = true;
        get3(env, largest, NPSOFF_ANGULAR_VELOCITY, w);
        if (w[2] < min_z) min_z = w[2];
    }
    if (!(min_y < -1.99)) fail_msg("the intermediate axis did not flip: min w_y %.6g", min_y);
    assert_true(back);
    if (!(min_z > 1.999)) fail_msg("the largest axis wandered: min w_z %.6g", min_z);
    npsoff_env_destroy(env);
}

/* The paper's integrator, one step, against its printed formula: v1 = v0 + a dt, p1 = p0 +
 * v1 dt + a dt^2 / 2; w1 = w0 + alpha dt and q1 = q0 exp(w1 dt + alpha dt^2 / 2).  Over n
 * steps its position error is a t dt (it overshoots). */
static void test_paper_integrator(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_PAPER, 1);
    npsoff_object_def d = npsoff_object_default_def();
    d.mass = 2;
    d.inertia[0][0] = 1, d.inertia[1][1] = 1, d.inertia[2][2] = 1;
    d.position[1] = 5;
    d.linear_velocity[0] = 3;
    npsoff_object_id id = add(env, &d);
    const double at[3] = {0, 0, 1}, dir[3] = {0, 1, 0};
    add_force(env, id, at, dir, 4); /* F = 4 N along y at z = 1: torque (-4, 0, 0) */
    const double dt = 0.1;
    assert_int_equal(npsoff_env_step(env, dt), NPSOFF_OK);
    snap s = state_of(env, id);
    double a = 2.0, v1 = 0 + a * dt, alpha = -4.0;
    assert_true(s.v[1] == v1);
    assert_true(s.p[1] == 5 + v1 * dt + a * (0.5 * dt * dt));
    assert_true(s.p[0] == 0 + 3.0 * dt + 0 * (0.5 * dt * dt));
    near(s.w[0], alpha * dt, 1e-15, "w1");
    double theta = alpha * dt * dt + alpha * 0.5 * dt * dt; /* w1 dt + alpha dt^2 / 2 */
    near(s.q[0], cos(theta / 2), 1e-15, "q1.w");
    near(s.q[1], sin(theta / 2), 1e-15, "q1.x");
    npsoff_env_destroy(env);

    /* Its accumulated error under constant acceleration: exactly a t dt ahead. */
    env = env_new(NPSOFF_INTEGRATOR_PAPER, 1);
    id = projectile(env);
    steps(env, 100, 0.01);
    double t = 1.0, p[3];
    get3(env, id, NPSOFF_POSITION, p);
    near(p[1] - (2 + 20 * t - 0.5 * G0 * t * t), -G0 * t * 0.01, 1e-9, "paper error a t dt");
    npsoff_env_destroy(env);
}

/* Global forces: wind is newtons (a = F/m), linear drag gives v = v_t (1 - exp(-k t / m))
 * with v_t = F / k, and quadratic drag on a fall gives v = v_t tanh(g t / v_t) with
 * v_t = sqrt(m g / k2).  Global forces never turn an object. */
static void test_global_wind_and_drag(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4, 1);
    npsoff_global_def wind = npsoff_global_default_def();
    wind.name = "wind";
    wind.type = NPSOFF_CONSTANT;
    wind.direction[0] = 2, wind.direction[1] = 0, wind.direction[2] = 0; /* any length */
    wind.magnitude = 10;
    npsoff_global_id wid;
    assert_int_equal(npsoff_env_add_global(env, &wind, &wid), NPSOFF_OK);
    npsoff_global_def drag = npsoff_global_default_def();
    drag.name = "drag";
    drag.type = NPSOFF_DRAG;
    drag.linear_drag = 0.5;
    npsoff_global_id did;
    assert_int_equal(npsoff_env_add_global(env, &drag, &did), NPSOFF_OK);
    npsoff_object_def d = npsoff_object_default_def();
    d.mass = 2;
    d.angular_velocity[2] = 0.3;
    npsoff_object_id id = add(env, &d);
    steps(env, 400, 0.01);
    double t = 4, v[3], w[3];
    get3(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v);
    near(v[0], 10 / 0.5 * (1 - exp(-0.5 * t / 2)), 1e-9, "linear drag terminal approach");
    get3(env, id, NPSOFF_ANGULAR_VELOCITY, w);
    assert_true(w[0] == 0 && w[1] == 0 && w[2] == 0.3);

    /* Wind alone: a = F / m. */
    assert_int_equal(npsoff_global_suspend(env, did), NPSOFF_OK);
    set3(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, 0, 0, 0);
    steps(env, 100, 0.01);
    get3(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v);
    near(v[0], 10.0 / 2 * 1.0, 1e-12, "wind");
    npsoff_env_destroy(env);

    env = env_new(NPSOFF_INTEGRATOR_RK4, 1);
    add_gravity(env);
    drag.linear_drag = 0;
    drag.quadratic_drag = 0.8;
    assert_int_equal(npsoff_env_add_global(env, &drag, NULL), NPSOFF_OK);
    id = add(env, &d);
    steps(env, 300, 0.01);
    t = 3;
    double vt = sqrt(2 * G0 / 0.8);
    get3(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v);
    near(v[1], -vt * tanh(G0 * t / vt), 1e-9, "quadratic drag fall");
    npsoff_env_destroy(env);
}

/* ---- constraints ---- */

/* Thrust against a velocity bound: the forward speed saturates at the bound exactly. */
static void test_velocity_saturates(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4, 1);
    npsoff_object_def d = npsoff_object_default_def();
    d.linear_velocity_upper[0] = 5;
    d.angular_velocity_upper[2] = 0.5;
    npsoff_object_id id = add(env, &d);
    const double at[3] = {0, 0, 0}, dir[3] = {1, 0, 0};
    add_force(env, id, at, dir, 10);
    steps(env, 200, 0.01);
    double v[3];
    get3(env, id, NPSOFF_LINEAR_VELOCITY, v);
    assert_true(v[0] == 5);
    npsoff_env_destroy(env);

    /* Angular velocity bound. */
    env = env_new(NPSOFF_INTEGRATOR_SEMI_IMPLICIT, 1);
    id = add(env, &d);
    const double arm[3] = {1, 0, 0}, torque_dir[3] = {0, 1, 0};
    add_force(env, id, arm, torque_dir, 2); /* torque +z: 2 N m */
    steps(env, 100, 0.01);
    double w[3];
    get3(env, id, NPSOFF_ANGULAR_VELOCITY, w);
    assert_true(w[2] == 0.5);
    npsoff_env_destroy(env);
}

/* A falling object with a floor 1 m below its start.  The step that crosses the floor is solved
 * again at the time of impact: from the unbounded twin's state before that step (RK4 moves it
 * exactly on the parabola), the impact comes at t where y0 + v0 t - g t^2 / 2 = floor, the
 * velocity there, v0 - g t, becomes e times it upwards, and the rest of the step is the
 * parabola from the floor.  e = 0 stops it at once (and gravity keeps it there). */
static void bounce(double elasticity) {
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4, 1);
    add_gravity(env);
    npsoff_object_def d = npsoff_object_default_def();
    d.position[1] = 10;
    d.linear_velocity[0] = 1;
    npsoff_object_id twin = add(env, &d);
    d.position_lower[1] = -1;
    d.elasticity = elasticity;
    npsoff_object_id id = add(env, &d);
    const double dt = 0.01;
    double p[3], v[3], tp[3], tv[3], before_p[3], before_v[3];
    get3(env, twin, NPSOFF_POSITION, before_p);
    get3(env, twin, NPSOFF_WORLD_LINEAR_VELOCITY, before_v);
    for (int i = 0; i < 200; i++) {
        assert_int_equal(npsoff_env_step(env, dt), NPSOFF_OK);
        get3(env, twin, NPSOFF_POSITION, tp);
        get3(env, twin, NPSOFF_WORLD_LINEAR_VELOCITY, tv);
        if (tp[1] < 9) {
            get3(env, id, NPSOFF_POSITION, p);
            get3(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v);
            double y0 = before_p[1] - 9, v0 = before_v[1];
            double t = (v0 + sqrt(v0 * v0 + 2 * G0 * y0)) / G0; /* y0 + v0 t - g t^2/2 = 0 */
            assert_true(t > 0 && t < dt);
            double up = -elasticity * (v0 - G0 * t), r = dt - t;
            double want_y = up * r - 0.5 * G0 * r * r, want_v = up - G0 * r;
            if (elasticity == 0) want_y = 0, want_v = 0;
            near(p[1] - 9, want_y, 1e-12, "height after the rebound");
            near(v[1], want_v, 1e-12, "vertical speed after the rebound");
            assert_true(p[1] >= 9);
            assert_true(v[0] == tv[0]); /* the other components are untouched */
            assert_true(p[0] == tp[0]);
            npsoff_env_destroy(env);
            return;
        }
        memcpy(before_p, tp, sizeof tp);
        memcpy(before_v, tv, sizeof tv);
    }
    fail_msg("the twin never fell 1 m");
}

static void test_position_bound_elasticity(void **state) {
    (void)state;
    bounce(0.8);
    bounce(0);
    bounce(1);
}

/* What each integrator's step moves the position with, beyond the velocity it reports: 0 for
 * RK4 under a constant acceleration a, a dt / 2 for semi-implicit Euler, a dt for the paper's
 * (docs/runtime.md, section 6).  Its energy under gravity, with that velocity, is constant in
 * free flight for each of them. */
static double lag_of(npsoff_integrator integ, double a, double dt) {
    return integ == NPSOFF_INTEGRATOR_RK4             ? 0
           : integ == NPSOFF_INTEGRATOR_SEMI_IMPLICIT ? 0.5 * a * dt
                                                      : a * dt;
}

/* A ball on a floor 1 m below it, gravity only, with elasticity e. */
static npsoff_object_id ball(npsoff_env *env, double height, double e) {
    npsoff_object_def d = npsoff_object_default_def();
    d.position[1] = height;
    d.position_lower[1] = -height; /* the floor at y = 0 */
    d.elasticity = e;
    return add(env, &d);
}

/* e = 1 conserves energy through 10^4 bounces at dt = 0.01 s: within 1e-6 relative at every
 * step (the issue's requirement; RK4 stays within 1e-12).  Before, each rebound was made at the
 * end of the step that crossed the floor, and a ball gained 30 % in 120 s. */
static void test_elastic_bounce_conserves_energy(void **state) {
    (void)state;
    const double dt = 0.01, h = 1;
    for (int integ = 0; integ < NPSOFF_INTEGRATOR_COUNT; integ++) {
        npsoff_env *env = env_new((npsoff_integrator)integ, 1);
        add_gravity(env);
        npsoff_object_id id = ball(env, h, 1);
        const double lag = lag_of((npsoff_integrator)integ, -G0, dt);
        const double start = 0.5 * lag * lag + G0 * h; /* at rest at 1 m, u = 0 + lag */
        double p[3], v[3], worst = 0;
        long bounces = 0;
        double last_u = 0;
        for (long i = 0; bounces < 10000; i++) {
            assert_true(i < 2000000);
            assert_int_equal(npsoff_env_step(env, dt), NPSOFF_OK);
            get3(env, id, NPSOFF_POSITION, p);
            get3(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v);
            double u = v[1] + lag, energy = 0.5 * u * u + G0 * p[1];
            double dev = fabs(energy - start) / start;
            if (dev > worst) worst = dev;
            if (last_u < 0 && u > 0) bounces++;
            last_u = u;
            assert_true(p[1] >= 0);
        }
        if (!(worst < 1e-6))
            fail_msg("%s: energy drifted by %g over 10^4 bounces", npsoff_integrator_name(integ), worst);
        if (integ == NPSOFF_INTEGRATOR_RK4 && !(worst < 1e-11)) fail_msg("rk4: energy drifted by %g", worst);
        npsoff_env_destroy(env);
    }
}

/* e < 1: the n-th apex is h e^(2n), within 1e-6 (each flight's apex read from any state in it:
 * y + u^2 / 2g), until the hops are so small that the ball rests.  For the Euler methods h is
 * the apex of their own arc from rest at 1 m, 1 + lag^2 / 2g. */
static void test_apex_heights(void **state) {
    (void)state;
    const double dt = 0.01, h = 1, e = 0.9;
    for (int integ = 0; integ < NPSOFF_INTEGRATOR_COUNT; integ++) {
        npsoff_env *env = env_new((npsoff_integrator)integ, 1);
        add_gravity(env);
        npsoff_object_id id = ball(env, h, e);
        const double lag = lag_of((npsoff_integrator)integ, -G0, dt);
        double p[3], v[3], last_u = 0;
        int n = 0, checked = 0;
        for (int i = 0; i < 3000; i++) {
            assert_int_equal(npsoff_env_step(env, dt), NPSOFF_OK);
            get3(env, id, NPSOFF_POSITION, p);
            get3(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v);
            if (p[1] == 0 && v[1] == 0) break; /* at rest */
            double u = v[1] + lag;
            if (last_u < 0 && u > 0) n++;
            last_u = u;
            /* the integrator's own first apex: at rest at h its arc moves with u = lag */
            double want = (h + lag * lag / (2 * G0)) * pow(e, 2 * n);
            /* Once a hop is shorter than three steps, several can fall in one step (they are
             * summed in closed form), and counting them from the samples no longer works. */
            if (p[1] > 0 && want > 0.5 * G0 * (1.5 * dt) * (1.5 * dt) * 2) {
                double apex = p[1] + u * u / (2 * G0);
                if (!(fabs(apex - want) <= 1e-6))
                    fail_msg("%s: apex %d is %.12g, not %.12g", npsoff_integrator_name(integ), n, apex, want);
                checked++;
            }
        }
        assert_true(n >= 20);
        assert_true(checked > 100);
        npsoff_env_destroy(env);
    }
}

/* A body resting on a bound comes to rest, |v| < 1e-9 m/s, within a second of simulated time
 * and stays there, whatever the integrator and the elasticity: placed at rest on the floor, or
 * dropped from 1 cm.  Before, it hopped for ever (y between 0 and 0.16 mm, vy +0.065 and -0.033
 * m/s at e = 2/3). */
static void test_rest_on_bound(void **state) {
    (void)state;
    const double dt = 0.01, es[] = {0, 0.5, 2.0 / 3, 0.9, 1};
    for (int integ = 0; integ < NPSOFF_INTEGRATOR_COUNT; integ++)
        for (size_t k = 0; k < sizeof es / sizeof es[0]; k++)
            for (int dropped = 0; dropped < 2; dropped++) {
                if (dropped && es[k] == 1) continue; /* an elastic ball bounces for ever */
                npsoff_env *env = env_new((npsoff_integrator)integ, 1);
                add_gravity(env);
                npsoff_object_def d = npsoff_object_default_def();
                d.position[1] = dropped ? 0.01 : 0;
                d.position_lower[1] = -d.position[1];
                d.elasticity = es[k];
                npsoff_object_id id = add(env, &d);
                double p[3], v[3];
                for (int i = 1; i <= 10000; i++) {
                    assert_int_equal(npsoff_env_step(env, dt), NPSOFF_OK);
                    if (i < 100) continue;
                    get3(env, id, NPSOFF_POSITION, p);
                    get3(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v);
                    if (!(fabs(v[1]) < 1e-9) || p[1] != 0)
                        fail_msg("%s, e %g, %s: at t = %g s y = %g m, vy = %g m/s",
                                 npsoff_integrator_name(integ), es[k], dropped ? "dropped" : "placed", i * dt,
                                 p[1], v[1]);
                }
                npsoff_env_destroy(env);
            }
}

/* Hostile rebounds end: elasticities a hair below 1 and 0, hops far too many to count one by
 * one, steps of a microsecond and of a million seconds, speeds near overflow.  Every step
 * returns, the body stays above its floor, and its state stays finite. */
static void test_rebound_extremes(void **state) {
    (void)state;
    const double es[] = {nextafter(1, 0), 1 - 1e-9, 0.5, 1e-300, 0};
    const double heights[] = {1e-12, 1, 1e6};
    const double dts[] = {1e-6, 0.01, 1e6};
    const double speeds[] = {0, -1e150, 1e-300};
    for (size_t a = 0; a < sizeof es / sizeof es[0]; a++)
        for (size_t b = 0; b < 3; b++)
            for (size_t c = 0; c < 3; c++)
                for (size_t s = 0; s < 3; s++)
                    for (int integ = 0; integ < NPSOFF_INTEGRATOR_COUNT; integ++) {
                        npsoff_env *env = env_new((npsoff_integrator)integ, 1);
                        add_gravity(env);
                        npsoff_object_def d = npsoff_object_default_def();
                        d.position[1] = heights[b];
                        d.position_lower[1] = -heights[b];
                        d.linear_velocity[1] = speeds[s];
                        d.elasticity = es[a];
                        npsoff_object_id id = add(env, &d);
                        for (int i = 0; i < 20; i++)
                            assert_int_equal(npsoff_env_step(env, dts[c]), NPSOFF_OK);
                        double p[3], v[3];
                        get3(env, id, NPSOFF_POSITION, p);
                        get3(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v);
                        if (!(npsoff_object_flags_get(env, id) & NPSOFF_OBJECT_FROZEN)) {
                            assert_true(isfinite(p[1]) && isfinite(v[1]));
                            /* (the bound is measured from the start, 1e6 m up: to its ulp) */
                            if (!(p[1] >= -2 * DBL_EPSILON * heights[b]))
                                fail_msg("e %g h %g dt %g v %g %s: y %g", es[a], heights[b], dts[c],
                                         speeds[s], npsoff_integrator_name(integ), p[1]);
                        }
                        npsoff_env_destroy(env);
                    }
}

/* A velocity bound: the position moves with the clamped velocity.  Falling with vy >= -5 m/s
 * (object axes, no turn), RK4 follows y0 - g t^2/2 until t_c = 5/g and y0 - g t_c^2/2 - 5 (t -
 * t_c) after; every integrator moves exactly -5 dt a step once at the bound.  Before, the
 * position ran ahead by g dt^2/2 a step (0.12 m after 3 s). */
static void test_velocity_limit_moves_position(void **state) {
    (void)state;
    const double dt = 0.01, limit = 5, tc = limit / G0;
    for (int integ = 0; integ < NPSOFF_INTEGRATOR_COUNT; integ++) {
        npsoff_env *env = env_new((npsoff_integrator)integ, 1);
        add_gravity(env);
        npsoff_object_def d = npsoff_object_default_def();
        d.position[1] = 100;
        d.linear_velocity_lower[1] = -limit;
        npsoff_object_id id = add(env, &d);
        double p[3], v[3], last = 100;
        for (int i = 1; i <= 300; i++) {
            assert_int_equal(npsoff_env_step(env, dt), NPSOFF_OK);
            get3(env, id, NPSOFF_POSITION, p);
            get3(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v);
            double t = i * dt;
            assert_true(v[1] >= -limit);
            if (t > tc + dt) {
                assert_true(v[1] == -limit);
                near(p[1] - last, -limit * dt, 1e-12, "a step at the velocity bound");
            }
            last = p[1];
        }
        if (integ == NPSOFF_INTEGRATOR_RK4)
            near(p[1], 100 - 0.5 * G0 * tc * tc - limit * (3 - tc), 1e-9, "height after 3 s (rk4)");
        npsoff_env_destroy(env);
    }
}

/* The same for an angular velocity bound: a torque spins the body up to 0.5 rad/s about Z, and
 * from then on it turns 0.5 dt a step; RK4 follows alpha t^2/2, then alpha t_c^2/2 + 0.5 (t - t_c). */
static void test_angular_limit_turns_with_it(void **state) {
    (void)state;
    const double dt = 0.01, limit = 0.5, alpha = 2, tc = limit / alpha;
    for (int integ = 0; integ < NPSOFF_INTEGRATOR_COUNT; integ++) {
        npsoff_env *env = env_new((npsoff_integrator)integ, 1);
        npsoff_object_def d = npsoff_object_default_def();
        d.angular_velocity_upper[2] = limit;
        npsoff_object_id id = add(env, &d);
        const double arm[3] = {1, 0, 0}, up[3] = {0, 1, 0};
        add_force(env, id, arm, up, 1);                          /* torque +z 1 N m ... */
        add_force(env, id, (const double[3]){-1, 0, 0}, up, -1); /* ... twice, no net force */
        double e[3], w[3], last = 0;
        for (int i = 1; i <= 100; i++) {
            assert_int_equal(npsoff_env_step(env, dt), NPSOFF_OK);
            get3(env, id, NPSOFF_ORIENTATION, e);
            get3(env, id, NPSOFF_ANGULAR_VELOCITY, w);
            assert_true(w[2] <= limit);
            if (i * dt > tc + dt) near(e[2] - last, limit * dt, 1e-12, "a step at the angular bound");
            last = e[2];
        }
        if (integ == NPSOFF_INTEGRATOR_RK4)
            near(e[2], 0.5 * alpha * tc * tc + limit * (1 - tc), 1e-9, "pitch (rk4)");
        npsoff_env_destroy(env);
    }
}

/* Orientation bound on yaw (+-0.5 rad): spinning up against it stops at the bound, with the
 * yaw rate stopped; a bound written past pi ([3, 3.5]) holds the same way although the angle
 * is reported in (-pi, pi]; and a full-turn range constrains nothing. */
static void test_orientation_bound(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4, 1);
    npsoff_object_def d = npsoff_object_default_def();
    d.orientation_lower[1] = -0.5, d.orientation_upper[1] = 0.5;
    d.angular_velocity[1] = 1;
    npsoff_object_id id = add(env, &d);
    d.orientation[1] = 3.2;
    d.orientation_lower[1] = 3.0, d.orientation_upper[1] = 3.5;
    npsoff_object_id past_pi = add(env, &d);
    d = npsoff_object_default_def();
    d.orientation_lower[0] = 0, d.orientation_upper[0] = 2 * PI;
    d.angular_velocity[0] = 0.2;
    npsoff_object_id full = add(env, &d);
    steps(env, 100, 0.01);
    double e[3], w[3];
    get3(env, id, NPSOFF_ORIENTATION, e);
    get3(env, id, NPSOFF_ANGULAR_VELOCITY, w);
    near(e[1], 0.5, 1e-12, "yaw at its bound");
    near(w[1], 0, 1e-12, "yaw rate stopped");
    get3(env, past_pi, NPSOFF_ORIENTATION, e);
    near(e[1], 3.5 - 2 * PI, 1e-12, "yaw at 3.5, reported in (-pi, pi]");
    get3(env, full, NPSOFF_ORIENTATION, e);
    near(e[0], 0.2, 1e-12, "roll free (a full turn is no bound)");
    npsoff_env_destroy(env);
}

/* Origin and magnitude are applied clamped; the definition keeps the values as given. */
static void test_force_clamping(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_SEMI_IMPLICIT, 1);
    npsoff_object_def d = npsoff_object_default_def();
    d.mass = 10;
    npsoff_object_id id = add(env, &d);
    npsoff_force_def f = npsoff_force_default_def();
    f.origin[0] = 5, f.origin[1] = -3, f.origin[2] = 0.5;
    for (int k = 0; k < 3; k++)
        f.origin_low[k] = -1, f.origin_high[k] = 1;
    f.direction[0] = 0, f.direction[1] = 0, f.direction[2] = 2;
    f.magnitude = 500;
    f.magnitude_low = 0, f.magnitude_high = 100;
    npsoff_force_id fid;
    assert_int_equal(npsoff_object_add_force(env, id, &f, &fid), NPSOFF_OK);
    double o[3], v[3];
    assert_int_equal(npsoff_force_applied(env, fid, o, v), NPSOFF_OK);
    const double want_o[3] = {1, -1, 0.5}, want_v[3] = {0, 0, 100};
    near3(o, want_o, 0, "applied origin");
    near3(v, want_v, 0, "applied vector");
    npsoff_force_def back;
    assert_int_equal(npsoff_force_get_def(env, fid, &back), NPSOFF_OK);
    assert_true(back.origin[0] == 5 && back.magnitude == 500 && back.direction[2] == 2);
    /* The step uses the clamped force: torque (1, -1, 0.5) x (0, 0, 100) = (-100, -100, 0). */
    assert_int_equal(npsoff_env_step(env, 0.01), NPSOFF_OK);
    double w[3], lv[3];
    get3(env, id, NPSOFF_ANGULAR_VELOCITY, w);
    get3(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, lv);
    near(w[0], -100 * 0.01, 1e-15, "wx");
    near(w[1], -100 * 0.01, 1e-15, "wy");
    near(lv[2], 100.0 / 10 * 0.01, 1e-15, "vz");
    /* A negative magnitude pushes backwards when the range allows it. */
    assert_int_equal(npsoff_force_set_magnitude_range(env, fid, -50, 50), NPSOFF_OK);
    assert_int_equal(npsoff_force_set_magnitude(env, fid, -80), NPSOFF_OK);
    assert_int_equal(npsoff_force_applied(env, fid, o, v), NPSOFF_OK);
    assert_true(v[2] == -50);
    npsoff_env_destroy(env);
}

/* ---- suspension ---- */

static void test_force_sleep(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4, 1);
    npsoff_object_def d = npsoff_object_default_def();
    npsoff_object_id id = add(env, &d);
    const double at[3] = {0, 0, 0}, dir[3] = {1, 0, 0};
    npsoff_force_def f = npsoff_force_default_def();
    f.magnitude = 2;
    f.asleep = true;
    memcpy(f.origin, at, sizeof at);
    memcpy(f.direction, dir, sizeof dir);
    npsoff_force_id fid;
    assert_int_equal(npsoff_object_add_force(env, id, &f, &fid), NPSOFF_OK);
    assert_true(npsoff_force_asleep(env, fid));
    npsoff_env_stats st;
    npsoff_env_stats_get(env, &st);
    assert_int_equal(st.forces, 1);
    assert_int_equal(st.awake_forces, 0);
    steps(env, 10, 0.1);
    snap s = state_of(env, id);
    assert_true(s.p[0] == 0 && s.v[0] == 0);
    assert_int_equal(npsoff_force_wake(env, fid), NPSOFF_OK);
    assert_false(npsoff_force_asleep(env, fid));
    steps(env, 10, 0.1);
    s = state_of(env, id);
    near(s.v[0], 2.0, 1e-12, "woken force acts");
    near(s.p[0], 1.0, 1e-12, "x = a t^2 / 2");
    npsoff_env_stats_get(env, &st);
    assert_int_equal(st.awake_forces, 1);
    /* Asleep again, it keeps its settings. */
    assert_int_equal(npsoff_force_suspend(env, fid), NPSOFF_OK);
    npsoff_force_def back;
    assert_int_equal(npsoff_force_get_def(env, fid, &back), NPSOFF_OK);
    assert_true(back.magnitude == 2 && back.asleep);
    steps(env, 10, 0.1);
    s = state_of(env, id);
    near(s.v[0], 2.0, 1e-12, "asleep again: coasting");
    npsoff_env_destroy(env);
}

/* A suspended object ignores its forces and the global ones: it moves on at constant
 * velocity and spins freely; woken, the forces act again. */
static void test_suspended_object_coasts(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4, 1);
    add_gravity(env);
    npsoff_object_def d = npsoff_object_default_def();
    d.linear_velocity[0] = 2, d.linear_velocity[2] = -1;
    d.angular_velocity[1] = 0.7; /* about a principal axis of a diagonal tensor */
    d.asleep = true;
    npsoff_object_id id = add(env, &d);
    const double at[3] = {0, 1, 0}, dir[3] = {1, 0, 0};
    add_force(env, id, at, dir, 50);
    assert_int_equal(npsoff_object_flags_get(env, id), NPSOFF_OBJECT_ASLEEP);
    npsoff_env_stats st;
    npsoff_env_stats_get(env, &st);
    assert_int_equal(st.awake_objects, 0);
    steps(env, 100, 0.01);
    snap s = state_of(env, id);
    near(s.p[0], 2.0, 1e-12, "coast x");
    near(s.p[1], 0.0, 1e-15, "no gravity while asleep");
    near(s.p[2], -1.0, 1e-12, "coast z");
    assert_true(s.v[0] == 2 && s.v[1] == 0 && s.v[2] == -1);
    assert_true(s.w[0] == 0 && s.w[1] == 0.7 && s.w[2] == 0);
    near(s.q[0], cos(0.35), 1e-12, "free spin");
    assert_int_equal(npsoff_object_wake(env, id), NPSOFF_OK);
    assert_int_equal(npsoff_object_flags_get(env, id), 0);
    steps(env, 10, 0.01);
    s = state_of(env, id);
    assert_true(s.v[1] < -0.9 * G0 * 0.1);
    npsoff_env_destroy(env);
}

/* ---- handles and invalid input ---- */

static void test_stale_handles(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4, 1);
    npsoff_object_def d = npsoff_object_default_def();
    npsoff_object_id a = add(env, &d);
    const double at[3] = {0, 0, 0}, dir[3] = {1, 0, 0};
    npsoff_force_id fa = add_force(env, a, at, dir, 1);
    npsoff_global_id g = add_gravity(env);
    assert_int_equal(npsoff_env_remove_object(env, a), NPSOFF_OK);
    double v[3] = {0, 0, 0}, m;
    assert_false(npsoff_object_valid(env, a));
    assert_false(npsoff_force_valid(env, fa)); /* its forces went with it */
    assert_int_equal(npsoff_env_remove_object(env, a), NPSOFF_ERR_STALE);
    assert_int_equal(npsoff_object_get(env, a, NPSOFF_POSITION, v), NPSOFF_ERR_STALE);
    assert_int_equal(npsoff_object_set(env, a, NPSOFF_POSITION, v), NPSOFF_ERR_STALE);
    assert_int_equal(npsoff_object_mass(env, a, &m), NPSOFF_ERR_STALE);
    assert_int_equal(npsoff_object_step(env, a, 0.1), NPSOFF_ERR_STALE);
    assert_int_equal(npsoff_force_set_magnitude(env, fa, 2), NPSOFF_ERR_STALE);
    assert_null(npsoff_object_name(env, a));
    assert_int_equal(npsoff_object_flags_get(env, a), 0);
    /* The slot is reused: the old handle stays stale, the new one works. */
    npsoff_object_id b = add(env, &d);
    assert_int_equal(b.index1, a.index1);
    assert_int_not_equal(b.generation, a.generation);
    assert_int_equal(npsoff_object_get(env, a, NPSOFF_POSITION, v), NPSOFF_ERR_STALE);
    assert_int_equal(npsoff_object_get(env, b, NPSOFF_POSITION, v), NPSOFF_OK);
    npsoff_force_id fb = add_force(env, b, at, dir, 1);
    assert_int_equal(fb.index1, fa.index1);
    assert_int_equal(npsoff_force_set_magnitude(env, fa, 2), NPSOFF_ERR_STALE);
    assert_int_equal(npsoff_object_add_force(env, a, &(npsoff_force_def){0}, NULL), NPSOFF_ERR_STALE);
    /* Null handles are stale too. */
    assert_int_equal(npsoff_object_get(env, NPSOFF_NULL_OBJECT, NPSOFF_POSITION, v), NPSOFF_ERR_STALE);
    assert_int_equal(npsoff_object_remove_force(env, NPSOFF_NULL_FORCE), NPSOFF_ERR_STALE);
    assert_int_equal(npsoff_object_get(env, (npsoff_object_id){99, 1}, NPSOFF_POSITION, v), NPSOFF_ERR_STALE);
    /* Globals. */
    assert_int_equal(npsoff_env_remove_global(env, g), NPSOFF_OK);
    assert_int_equal(npsoff_global_suspend(env, g), NPSOFF_ERR_STALE);
    npsoff_global_id g2 = add_gravity(env);
    assert_int_equal(g2.index1, g.index1);
    assert_int_equal(npsoff_env_remove_global(env, g), NPSOFF_ERR_STALE);
    assert_true(npsoff_global_valid(env, g2));
    npsoff_env_destroy(env);
}

static int state_equal(const snap *a, const snap *b) { return memcmp(a, b, sizeof *a) == 0; }

/* NaN, infinities, non-positive masses, zero directions, inverted bounds, bad tensors: each
 * is refused with NPSOFF_ERR_ARGUMENT and changes nothing. */
static void test_invalid_input(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4, 1);
    npsoff_object_def d = npsoff_object_default_def();
    d.position[0] = 1;
    d.linear_velocity[1] = 2;
    npsoff_object_id id = add(env, &d);
    const double at[3] = {0, 0, 0}, dir[3] = {1, 0, 0};
    npsoff_force_id fid = add_force(env, id, at, dir, 1);
    snap before = state_of(env, id);
    const double nan3[3] = {NAN, 0, 0}, inf3[3] = {0, INFINITY, 0}, zero3[3] = {0, 0, 0};
    for (int p = 0; p < NPSOFF_OBJECT_PARAM_COUNT; p++) {
        if (p == NPSOFF_POSITION_LOWER || p == NPSOFF_POSITION_UPPER || p == NPSOFF_ORIENTATION_LOWER ||
            p == NPSOFF_ORIENTATION_UPPER || p == NPSOFF_LINEAR_VELOCITY_LOWER ||
            p == NPSOFF_LINEAR_VELOCITY_UPPER || p == NPSOFF_ANGULAR_VELOCITY_LOWER ||
            p == NPSOFF_ANGULAR_VELOCITY_UPPER) {
            assert_int_equal(npsoff_object_set(env, id, (npsoff_object_param)p, nan3), NPSOFF_ERR_ARGUMENT);
            continue; /* bounds may be infinite */
        }
        assert_int_equal(npsoff_object_set(env, id, (npsoff_object_param)p, nan3), NPSOFF_ERR_ARGUMENT);
        assert_int_equal(npsoff_object_set(env, id, (npsoff_object_param)p, inf3), NPSOFF_ERR_ARGUMENT);
    }
    assert_int_equal(npsoff_object_set(env, id, NPSOFF_WORLD_CENTER_OF_MASS, zero3), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_object_set(env, id, NPSOFF_OBJECT_PARAM_COUNT, zero3), NPSOFF_ERR_ARGUMENT);
    /* A lower bound above the upper one. */
    const double up[3] = {1, 1, 1}, low[3] = {2, 0, 0};
    assert_int_equal(npsoff_object_set(env, id, NPSOFF_LINEAR_VELOCITY_UPPER, up), NPSOFF_OK);
    assert_int_equal(npsoff_object_set(env, id, NPSOFF_LINEAR_VELOCITY_LOWER, low), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_object_set_mass(env, id, -1, zero3), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_object_set_mass(env, id, 0, zero3), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_object_set_mass(env, id, NAN, zero3), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_object_set_mass(env, id, INFINITY, zero3), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_object_set_mass(env, id, 2, nan3), NPSOFF_ERR_ARGUMENT);
    const double not_pd[3][3] = {{1, 2, 0}, {2, 1, 0}, {0, 0, 1}};
    const double asym[3][3] = {{1, 0.5, 0}, {0, 1, 0}, {0, 0, 1}};
    assert_int_equal(npsoff_object_set_inertia(env, id, not_pd), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_object_set_inertia(env, id, asym), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_object_set_elasticity(env, id, 1.5), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_object_set_elasticity(env, id, NAN), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_object_set_bounds(env, id, -1, 1, 1, 1), NPSOFF_ERR_ARGUMENT);
    const double zq[4] = {0, 0, 0, 0}, nq[4] = {1, NAN, 0, 0};
    assert_int_equal(npsoff_object_set_quaternion(env, id, zq), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_object_set_quaternion(env, id, nq), NPSOFF_ERR_ARGUMENT);
    double mass, e, inertia[3][3];
    assert_int_equal(npsoff_object_mass(env, id, &mass), NPSOFF_OK);
    assert_true(mass == 1);
    assert_int_equal(npsoff_object_elasticity(env, id, &e), NPSOFF_OK);
    assert_true(e == 0);
    assert_int_equal(npsoff_object_inertia(env, id, inertia), NPSOFF_OK);
    assert_true(inertia[0][0] == 1 && inertia[0][1] == 0);
    /* Forces. */
    assert_int_equal(npsoff_force_set_direction(env, fid, zero3), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_force_set_direction(env, fid, nan3), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_force_set_origin(env, fid, inf3), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_force_set_magnitude(env, fid, INFINITY), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_force_set_magnitude_range(env, fid, 2, 1), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_force_set_origin_range(env, fid, up, zero3), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_force_set_type(env, fid, (npsoff_force_type)7), NPSOFF_ERR_ARGUMENT);
    npsoff_force_def f = npsoff_force_default_def();
    f.direction[0] = 0;
    assert_int_equal(npsoff_object_add_force(env, id, &f, NULL), NPSOFF_ERR_ARGUMENT);
    f = npsoff_force_default_def();
    f.magnitude = NAN;
    assert_int_equal(npsoff_object_add_force(env, id, &f, NULL), NPSOFF_ERR_ARGUMENT);
    npsoff_force_def back;
    assert_int_equal(npsoff_force_get_def(env, fid, &back), NPSOFF_OK);
    assert_true(back.magnitude == 1 && back.direction[0] == 1 && back.origin_low[0] == -INFINITY);
    /* Globals. */
    npsoff_global_def g = npsoff_global_default_def();
    g.acceleration = -1;
    assert_int_equal(npsoff_env_add_global(env, &g, NULL), NPSOFF_ERR_ARGUMENT);
    g = npsoff_global_default_def();
    g.direction[1] = 0;
    assert_int_equal(npsoff_env_add_global(env, &g, NULL), NPSOFF_ERR_ARGUMENT);
    g = npsoff_global_default_def();
    g.type = NPSOFF_DRAG;
    g.quadratic_drag = -0.1;
    assert_int_equal(npsoff_env_add_global(env, &g, NULL), NPSOFF_ERR_ARGUMENT);
    /* Objects. */
    npsoff_object_def bad = npsoff_object_default_def();
    bad.mass = -2;
    assert_int_equal(npsoff_env_add_object(env, &bad, NULL), NPSOFF_ERR_ARGUMENT);
    bad = npsoff_object_default_def();
    bad.position[2] = NAN;
    assert_int_equal(npsoff_env_add_object(env, &bad, NULL), NPSOFF_ERR_ARGUMENT);
    bad = npsoff_object_default_def();
    bad.position_lower[0] = 1, bad.position_upper[0] = -1;
    assert_int_equal(npsoff_env_add_object(env, &bad, NULL), NPSOFF_ERR_ARGUMENT);
    bad = npsoff_object_default_def();
    bad.inertia[2][2] = 0;
    assert_int_equal(npsoff_env_add_object(env, &bad, NULL), NPSOFF_ERR_ARGUMENT);
    /* Steps. */
    assert_int_equal(npsoff_env_step(env, 0), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_env_step(env, -0.1), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_env_step(env, NAN), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_env_step(env, INFINITY), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_object_step(env, id, NAN), NPSOFF_ERR_ARGUMENT);
    npsoff_env_stats st;
    npsoff_env_stats_get(env, &st);
    assert_int_equal(st.objects, 1);
    assert_int_equal(st.forces, 1);
    assert_int_equal(st.global_forces, 0);
    assert_int_equal(st.steps, 0);
    snap after = state_of(env, id);
    assert_true(state_equal(&before, &after));
    /* Environment definitions. */
    npsoff_env_def ed = npsoff_env_default_def();
    ed.integrator = NPSOFF_INTEGRATOR_COUNT;
    npsoff_env *e2 = (npsoff_env *)1;
    assert_int_equal(npsoff_env_create(&ed, &e2), NPSOFF_ERR_ARGUMENT);
    assert_null(e2);
    assert_int_equal(npsoff_env_set_integrator(env, NPSOFF_INTEGRATOR_COUNT), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_env_integrator(env), NPSOFF_INTEGRATOR_RK4);
    npsoff_env_destroy(env);
}

/* A huge force makes one object's state overflow: it is frozen at its last finite state and
 * counted, and the other object in the same environment moves exactly as it does alone. */
static void freeze_run(bool with_bad, snap *good_out, snap *bad_before, snap *bad_after, npsoff_env **keep,
                       npsoff_object_id *bad_id) {
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4, 1);
    add_gravity(env);
    npsoff_object_def d = npsoff_object_default_def();
    d.linear_velocity[0] = 3;
    d.angular_velocity[2] = 0.5;
    npsoff_object_id good = add(env, &d);
    const double at[3] = {0, 1, 0}, dir[3] = {1, 0, 0};
    add_force(env, good, at, dir, 2);
    npsoff_object_id bad = NPSOFF_NULL_OBJECT;
    if (with_bad) {
        d.mass = 1e-300;
        bad = add(env, &d);
    }
    steps(env, 3, 0.01);
    if (with_bad) {
        *bad_before = state_of(env, bad);
        add_force(env, bad, at, dir, DBL_MAX);
    }
    steps(env, 50, 0.01);
    *good_out = state_of(env, good);
    if (with_bad) {
        *bad_after = state_of(env, bad);
        *keep = env;
        *bad_id = bad;
    } else {
        npsoff_env_destroy(env);
    }
}

static void test_freeze(void **state) {
    (void)state;
    snap alone, good, bad_before, bad_after, unused;
    npsoff_env *env = NULL;
    npsoff_object_id bad;
    freeze_run(false, &alone, &unused, &unused, NULL, NULL);
    freeze_run(true, &good, &bad_before, &bad_after, &env, &bad);
    assert_true(state_equal(&alone, &good));
    assert_true(state_equal(&bad_before, &bad_after));
    assert_int_equal(npsoff_object_flags_get(env, bad), NPSOFF_OBJECT_FROZEN);
    npsoff_env_stats st;
    npsoff_env_stats_get(env, &st);
    assert_int_equal(st.frozen_objects, 1);
    assert_int_equal(st.awake_objects, 1);
    assert_int_equal(npsoff_object_step(env, bad, 0.01), NPSOFF_ERR_FROZEN);
    /* Unfrozen with the force gone, it moves again from where it froze. */
    npsoff_force_id f = npsoff_object_next_force(env, bad, NPSOFF_NULL_FORCE);
    assert_int_equal(npsoff_object_remove_force(env, f), NPSOFF_OK);
    assert_int_equal(npsoff_object_unfreeze(env, bad), NPSOFF_OK);
    assert_int_equal(npsoff_object_flags_get(env, bad), 0);
    assert_int_equal(npsoff_object_step(env, bad, 0.01), NPSOFF_OK);
    snap moved = state_of(env, bad);
    near(moved.p[0], bad_before.p[0] + 0.03, 1e-12, "moves on after unfreezing");
    /* npsoff_object_step reports the freeze it causes. */
    assert_int_equal(npsoff_object_set_mass(env, bad, 1e-300, (const double[3]){0, 0, 0}), NPSOFF_OK);
    const double at[3] = {0, 1, 0}, dir[3] = {1, 0, 0};
    add_force(env, bad, at, dir, DBL_MAX);
    assert_int_equal(npsoff_object_step(env, bad, 0.01), NPSOFF_ERR_FROZEN);
    assert_int_equal(npsoff_object_flags_get(env, bad), NPSOFF_OBJECT_FROZEN);
    npsoff_env_destroy(env);
}

/* Semi-implicit Euler tests p and |q|^2 / |q| for finiteness, not all thirteen values
 * (docs/runtime.md, "The finiteness test"): a v that overflows reaches it through p, a w that
 * overflows through q, and a w so large that |q|^2 overflows (while every value stays finite)
 * freezes the object too, where the sum of the thirteen values kept the quaternion
 * (0, 0, 0, 0) that 1 / |q| = 0 made of it.  In every case, and in every variant, the object
 * freezes at the state it had before the step, and the other object moves on. */
static void test_semi_freeze_parts(void **state) {
    (void)state;
    for (unsigned v = 1; v < NPSOFF_SIMD_COUNT; v++) {
        if (!npsoff_simd_supported((npsoff_simd)v)) continue;
        for (int c = 0; c < 3; c++) {
            npsoff_env *env = env_new(NPSOFF_INTEGRATOR_SEMI_IMPLICIT, 1);
            assert_int_equal(npsoff_env_set_simd(env, (npsoff_simd)v), NPSOFF_OK);
            npsoff_object_def d = npsoff_object_default_def();
            d.linear_velocity[0] = 3;
            d.angular_velocity[2] = 0.5;
            npsoff_object_id good = add(env, &d);
            if (c == 0) d.mass = 1e-300;
            npsoff_object_id bad = add(env, &d);
            steps(env, 2, 0.01);
            const double centre[3] = {0, 0, 0}, up[3] = {0, 1, 0}, down[3] = {0, -1, 0};
            const double east[3] = {1, 0, 0}, west[3] = {-1, 0, 0};
            if (c == 0) {
                add_force(env, bad, centre, east, DBL_MAX); /* v overflows, w does not change */
            } else {
                double m = c == 1 ? DBL_MAX : 1e300; /* a couple: no force, a torque about Z */
                add_force(env, bad, up, east, m);
                add_force(env, bad, down, west, m);
            }
            snap before = state_of(env, bad), good_before = state_of(env, good);
            steps(env, 1, 0.01);
            snap after = state_of(env, bad), good_after = state_of(env, good);
            if (!(npsoff_object_flags_get(env, bad) & NPSOFF_OBJECT_FROZEN) || !state_equal(&before, &after))
                fail_msg("%s, case %d: not frozen at its last state (q %g %g %g %g, w %g %g %g)",
                         npsoff_simd_name((npsoff_simd)v), c, after.q[0], after.q[1], after.q[2], after.q[3],
                         after.w[0], after.w[1], after.w[2]);
            assert_int_equal(npsoff_object_flags_get(env, good), 0);
            assert_true(good_after.p[0] > good_before.p[0]);
            npsoff_env_destroy(env);
        }
    }
}

/* ---- determinism ---- */

/* A mixed scene: varied masses, tensors, forces (some asleep, some deforming), some objects
 * asleep, some bounded, gravity and drag. */
static npsoff_env *scene(unsigned threads, size_t n, npsoff_integrator integrator) {
    npsoff_env *env = env_new(integrator, threads);
    add_gravity(env);
    npsoff_global_def drag = npsoff_global_default_def();
    drag.type = NPSOFF_DRAG;
    drag.linear_drag = 0.05;
    drag.quadratic_drag = 0.01;
    assert_int_equal(npsoff_env_add_global(env, &drag, NULL), NPSOFF_OK);
    for (size_t i = 0; i < n; i++) {
        double u = (double)(i % 97) / 97, w = (double)(i % 13) / 13;
        npsoff_object_def d = npsoff_object_default_def();
        d.mass = 1 + 10 * u;
        d.inertia[0][0] = 1 + u, d.inertia[1][1] = 2 + w, d.inertia[2][2] = 2.5 + u;
        d.inertia[0][1] = d.inertia[1][0] = 0.1 * w;
        d.position[0] = (double)i;
        d.linear_velocity[0] = 10 * w, d.linear_velocity[1] = 5 * u;
        d.angular_velocity[0] = u, d.angular_velocity[1] = -w, d.angular_velocity[2] = 0.3;
        d.orientation[1] = u;
        d.asleep = i % 11 == 5;
        if (i % 7 == 3) d.position_lower[1] = -2, d.elasticity = 0.6;
        if (i % 17 == 1) d.linear_velocity_upper[0] = 4;
        npsoff_object_id id = add(env, &d);
        const double at[3] = {-1, 0.2 * u, 0.1}, dir[3] = {1, 0.1 * w, 0};
        npsoff_force_id f = add_force(env, id, at, dir, 20 * u);
        const double at2[3] = {0.5, 0, 0.3}, dir2[3] = {0, 1, 0};
        npsoff_force_id f2 = add_force(env, id, at2, dir2, 5 + w);
        if (i % 5 == 0) assert_int_equal(npsoff_force_suspend(env, f2), NPSOFF_OK);
        if (i % 9 == 0) assert_int_equal(npsoff_force_set_type(env, f, NPSOFF_DEFORMING), NPSOFF_OK);
    }
    return env;
}

static snap *snapshot(const npsoff_env *env, size_t n) {
    snap *s = malloc(n * sizeof *s);
    assert_non_null(s);
    size_t k = 0;
    for (npsoff_object_id id = npsoff_env_next_object(env, NPSOFF_NULL_OBJECT); !npsoff_object_is_null(id);
         id = npsoff_env_next_object(env, id))
        s[k++] = state_of(env, id);
    assert_int_equal(k, n);
    return s;
}

static void test_deterministic_runs(void **state) {
    (void)state;
    for (int integ = 0; integ < NPSOFF_INTEGRATOR_COUNT; integ++) {
        npsoff_env *a = scene(1, 300, (npsoff_integrator)integ), *b = scene(1, 300, (npsoff_integrator)integ);
        steps(a, 100, 0.01);
        steps(b, 100, 0.01);
        snap *sa = snapshot(a, 300), *sb = snapshot(b, 300);
        assert_memory_equal(sa, sb, 300 * sizeof *sa);
        free(sa);
        free(sb);
        npsoff_env_destroy(a);
        npsoff_env_destroy(b);
    }
}

/* 10,000 objects (above the pool's threshold): one thread and two give the same bits. */
static void test_threads_bit_identical(void **state) {
    (void)state;
    const size_t n = 10000;
    for (int integ = 0; integ < NPSOFF_INTEGRATOR_COUNT; integ += 1) {
        npsoff_env *one = scene(1, n, (npsoff_integrator)integ), *two = scene(2, n, (npsoff_integrator)integ);
        steps(one, 20, 0.01);
        steps(two, 20, 0.01);
        snap *s1 = snapshot(one, n), *s2 = snapshot(two, n);
        assert_memory_equal(s1, s2, n * sizeof *s1);
        /* And the scene did move. */
        assert_true(s1[n - 1].p[1] != 0);
        free(s1);
        free(s2);
        npsoff_env_destroy(one);
        npsoff_env_destroy(two);
    }
}

/* Objects are stepped eight to a vector, in blocks that may hold awake, asleep and frozen
 * objects side by side, split between threads on block boundaries.  None of that may show:
 * every object of a crowd, whatever its place, ends bit for bit where the same object ends
 * stepped alone, for crowds that fill blocks exactly, partly, or cross the threads' limit. */
static npsoff_object_def crowd_member(size_t i) {
    double u = (double)(i % 29) / 29, w = (double)(i % 5) / 5;
    npsoff_object_def d = npsoff_object_default_def();
    d.mass = 2 + u;
    d.inertia[0][0] = 1 + u, d.inertia[1][1] = 2 + w, d.inertia[2][2] = 3;
    d.inertia[1][2] = d.inertia[2][1] = 0.2 * u; /* a turned principal frame for most */
    d.position[0] = (double)i, d.linear_velocity[1] = 3 * w, d.angular_velocity[0] = u,
    d.angular_velocity[2] = 1;
    d.asleep = i % 3 == 1;
    return d;
}

static void crowd_force(npsoff_env *env, npsoff_object_id id, size_t i) {
    const double at[3] = {0.5, -0.2, (double)(i % 4) / 4}, dir[3] = {1, 2, 0};
    add_force(env, id, at, dir, 3 + (double)(i % 7));
}

static void test_lanes_independent(void **state) {
    (void)state;
    static const size_t sizes[] = {1, 7, 8, 9, 23, 4096 + 29};
    for (int integ = 0; integ < 2; integ++) {
        npsoff_integrator which = integ ? NPSOFF_INTEGRATOR_SEMI_IMPLICIT : NPSOFF_INTEGRATOR_RK4;
        for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++) {
            size_t n = sizes[s];
            npsoff_env *env = env_new(which, 2);
            add_gravity(env);
            npsoff_object_id *ids = test_malloc(n * sizeof *ids);
            for (size_t i = 0; i < n; i++) {
                npsoff_object_def d = crowd_member(i);
                ids[i] = add(env, &d);
                crowd_force(env, ids[i], i);
            }
            steps(env, 5, 0.01);
            for (size_t i = 0; i < n; i++) {
                npsoff_env *alone = env_new(which, 1);
                add_gravity(alone);
                npsoff_object_def d = crowd_member(i);
                npsoff_object_id id = add(alone, &d);
                crowd_force(alone, id, i);
                steps(alone, 5, 0.01);
                snap a = state_of(env, ids[i]), b = state_of(alone, id);
                if (memcmp(&a, &b, sizeof a) != 0)
                    fail_msg("object %zu of %zu differs from itself stepped alone", i, n);
                npsoff_env_destroy(alone);
            }
            /* And they moved as they should: awake ones fell, asleep ones coasted. */
            double v[3];
            get3(env, ids[0], NPSOFF_WORLD_LINEAR_VELOCITY, v);
            assert_true(v[1] < -0.3);
            if (n > 1) {
                get3(env, ids[1], NPSOFF_WORLD_LINEAR_VELOCITY, v);
                assert_true(v[1] == 3 * 0.2);
            }
            test_free(ids);
            npsoff_env_destroy(env);
        }
    }
}

/* Random adds, removals, suspensions, wakes, freezes, unfreezes and steps, against a model:
 * the dense arrays are reordered by every one of them, and every object must still read back
 * its own state, flags and place in the creation order. */
typedef struct model {
    npsoff_object_id id;
    npsoff_force_id bomb; /* a force that freezes the object on its next step */
    double p, v;          /* x position and velocity */
    bool asleep, frozen;
} model;

static uint64_t lcg(uint64_t *s) {
    *s = *s * 6364136223846793005u + 1442695040888963407u;
    return *s >> 33;
}

static void check_model(const npsoff_env *env, const model *m, size_t n) {
    size_t awake = 0, frozen = 0, k = 0;
    npsoff_object_id id = npsoff_env_next_object(env, NPSOFF_NULL_OBJECT);
    for (size_t i = 0; i < n; i++, k++) {
        assert_true(id.index1 == m[i].id.index1 && id.generation == m[i].id.generation);
        double p[3], v[3];
        get3(env, id, NPSOFF_POSITION, p);
        get3(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v);
        if (p[0] != m[i].p || v[0] != m[i].v)
            fail_msg("object %zu: x %.17g v %.17g, want %.17g %.17g", i, p[0], v[0], m[i].p, m[i].v);
        unsigned want = (m[i].asleep ? NPSOFF_OBJECT_ASLEEP : 0u) | (m[i].frozen ? NPSOFF_OBJECT_FROZEN : 0u);
        assert_int_equal(npsoff_object_flags_get(env, id), want);
        awake += !m[i].asleep && !m[i].frozen;
        frozen += m[i].frozen;
        id = npsoff_env_next_object(env, id);
    }
    assert_true(npsoff_object_is_null(id));
    npsoff_env_stats st;
    npsoff_env_stats_get(env, &st);
    assert_int_equal(st.objects, k);
    assert_int_equal(st.awake_objects, awake);
    assert_int_equal(st.frozen_objects, frozen);
}

static void test_random_operations(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_SEMI_IMPLICIT, 1);
    enum { MAX = 64 };
    model m[MAX];
    size_t n = 0;
    uint64_t seed = 12345;
    const double at[3] = {0, 0, 0}, dir[3] = {1, 0, 0};
    for (int op = 0; op < 3000; op++) {
        uint64_t r = lcg(&seed) % 100;
        size_t i = n ? (size_t)(lcg(&seed) % n) : 0;
        if (r < 30 && n < MAX) { /* add; one in four is a bomb */
            npsoff_object_def d = npsoff_object_default_def();
            d.position[0] = (double)op;
            d.linear_velocity[0] = (double)(lcg(&seed) % 1000) / 8;
            d.asleep = lcg(&seed) % 3 == 0;
            bool bomb = lcg(&seed) % 4 == 0;
            if (bomb) d.mass = 1e-300;
            model x = {add(env, &d), NPSOFF_NULL_FORCE, d.position[0], d.linear_velocity[0], d.asleep, false};
            if (bomb) x.bomb = add_force(env, x.id, at, dir, DBL_MAX);
            m[n++] = x;
        } else if (r < 45 && n) { /* remove, keeping the creation order */
            assert_int_equal(npsoff_env_remove_object(env, m[i].id), NPSOFF_OK);
            memmove(&m[i], &m[i + 1], (n - i - 1) * sizeof *m);
            n--;
        } else if (r < 60 && n) {
            assert_int_equal(npsoff_object_suspend(env, m[i].id), NPSOFF_OK);
            m[i].asleep = true;
        } else if (r < 75 && n) {
            assert_int_equal(npsoff_object_wake(env, m[i].id), NPSOFF_OK);
            m[i].asleep = false;
        } else if (r < 85 && n && m[i].frozen) { /* defuse and unfreeze */
            assert_int_equal(npsoff_object_remove_force(env, m[i].bomb), NPSOFF_OK);
            m[i].bomb = NPSOFF_NULL_FORCE;
            assert_int_equal(npsoff_object_unfreeze(env, m[i].id), NPSOFF_OK);
            m[i].frozen = false;
        } else if (r >= 85) {
            assert_int_equal(npsoff_env_step(env, 0.5), NPSOFF_OK);
            for (size_t k = 0; k < n; k++) {
                if (m[k].frozen) continue;
                /* Asleep, a bomb's force is ignored: it coasts like the rest. */
                if (!npsoff_force_is_null(m[k].bomb) && !m[k].asleep)
                    m[k].frozen = true;
                else
                    m[k].p = m[k].p + 0.5 * m[k].v;
            }
        }
        check_model(env, m, n);
    }
    npsoff_env_destroy(env);
}

/* npsoff_object_step does what npsoff_env_step does to that object. */
static void test_object_step_matches(void **state) {
    (void)state;
    npsoff_env *a = scene(1, 20, NPSOFF_INTEGRATOR_RK4), *b = scene(1, 20, NPSOFF_INTEGRATOR_RK4);
    steps(a, 10, 0.01);
    for (int i = 0; i < 10; i++)
        for (npsoff_object_id id = npsoff_env_next_object(b, NPSOFF_NULL_OBJECT); !npsoff_object_is_null(id);
             id = npsoff_env_next_object(b, id))
            assert_int_equal(npsoff_object_step(b, id, 0.01), NPSOFF_OK);
    snap *sa = snapshot(a, 20), *sb = snapshot(b, 20);
    assert_memory_equal(sa, sb, 20 * sizeof *sa);
    free(sa);
    free(sb);
    npsoff_env_destroy(a);
    npsoff_env_destroy(b);
}

/* ---- orientations and matrices ---- */

static void test_euler_quaternion(void **state) {
    (void)state;
    const double cases[][3] = {{0, 0, 0},        {0.3, 0, 0},      {0, 0.7, 0},      {0, 0, -0.4},
                               {0.3, -1.2, 0.5}, {-2.9, 3.0, 1.2}, {PI, 0.5, -0.25}, {1.0, -PI / 2, 0.1},
                               {0.2, 2.5, -1.5}, {-1, 1, 1.4}};
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        double q[4], back[3], r[3][3], rq[3][3];
        npsoff_quat_from_euler(cases[i], q);
        near(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3], 1, 1e-15, "unit");
        npsoff_euler_from_quat(q, back);
        near3(back, cases[i], 1e-12, "round trip");
        matrix_from_euler(cases[i][0], cases[i][1], cases[i][2], r);
        quat_matrix(q, rq);
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++)
                near(rq[a][b], r[a][b], 1e-15, "R = R_Y R_Z R_X");
    }
    /* Out-of-range input comes back in range, as the same rotation. */
    const double wrapped[3] = {0.5 + 2 * PI, -0.25 - 2 * PI, 0.1};
    double q[4], back[3];
    npsoff_quat_from_euler(wrapped, q);
    npsoff_euler_from_quat(q, back);
    const double want[3] = {0.5, -0.25, 0.1};
    near3(back, want, 1e-12, "wrapped");
    /* Gimbal lock: pitch +-pi/2; roll reported 0, the same rotation. */
    const double lock[3] = {0.4, 0.3, PI / 2};
    npsoff_quat_from_euler(lock, q);
    npsoff_euler_from_quat(q, back);
    near(back[2], PI / 2, 1e-7, "pitch at lock");
    assert_true(back[0] == 0);
    double q2[4], r1[3][3], r2[3][3];
    npsoff_quat_from_euler(back, q2);
    quat_matrix(q, r1);
    quat_matrix(q2, r2);
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++)
            near(r2[a][b], r1[a][b], 1e-7, "same rotation at lock");
    /* Roll of -pi is reported as +pi. */
    const double minus_pi[3] = {-PI, 0, 0};
    npsoff_quat_from_euler(minus_pi, q);
    npsoff_euler_from_quat(q, back);
    near(back[0], PI, 1e-15, "(-pi, pi]");
}

static void test_object_matrix(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4, 1);
    npsoff_object_def d = npsoff_object_default_def();
    d.position[0] = 4, d.position[1] = -2, d.position[2] = 7;
    d.orientation[0] = 0.3, d.orientation[1] = -1.2, d.orientation[2] = 0.5;
    d.center_of_mass[0] = 0.5; /* the matrix is of the origin, not the centre of mass */
    d.viewpoint[0] = 1.5, d.viewpoint[1] = 0.8, d.viewpoint[2] = -0.2;
    npsoff_object_id id = add(env, &d);
    double m[16], r[3][3];
    assert_int_equal(npsoff_object_matrix(env, id, m), NPSOFF_OK);
    matrix_from_euler(0.3, -1.2, 0.5, r);
    for (int row = 0; row < 3; row++) {
        for (int col = 0; col < 3; col++)
            near(m[col * 4 + row], r[row][col], 1e-15, "rotation, column-major");
        near(m[12 + row], d.position[row], 1e-14, "translation");
        assert_true(m[row * 4 + 3] == 0);
    }
    assert_true(m[15] == 1);

    /* The view matrix takes the viewpoint to the eye's origin, the object's +X to -Z, +Y to
     * +Y and +Z to +X. */
    double v[16];
    assert_int_equal(npsoff_object_view_matrix(env, id, v), NPSOFF_OK);
    double eye[3], world_vp[3];
    mat_vec(&r[0][0], d.viewpoint, world_vp);
    for (int k = 0; k < 3; k++)
        world_vp[k] += d.position[k];
    for (int row = 0; row < 3; row++)
        eye[row] = v[row] * world_vp[0] + v[4 + row] * world_vp[1] + v[8 + row] * world_vp[2] + v[12 + row];
    const double origin[3] = {0, 0, 0};
    near3(eye, origin, 1e-14, "viewpoint -> eye origin");
    const double axes[3][3] = {{0, 0, -1}, {0, 1, 0}, {1, 0, 0}};
    for (int a = 0; a < 3; a++) {
        double dir[3] = {r[0][a], r[1][a], r[2][a]}, e[3]; /* object axis a, in the world */
        for (int row = 0; row < 3; row++)
            e[row] = v[row] * dir[0] + v[4 + row] * dir[1] + v[8 + row] * dir[2];
        near3(e, axes[a], 1e-15, "object axis in eye coordinates");
    }
    assert_true(v[3] == 0 && v[7] == 0 && v[11] == 0 && v[15] == 1);
    npsoff_env_destroy(env);
}

/* ---- object parameters ---- */

static void test_object_parameters(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4, 1);
    npsoff_object_def d = npsoff_object_default_def();
    d.name = "crate";
    d.center_of_mass[1] = 1;
    d.orientation[2] = PI / 2; /* pitched up: object +Y points to world -X */
    npsoff_object_id id = add(env, &d);
    assert_string_equal(npsoff_object_name(env, id), "crate");
    double p[3], c[3];
    get3(env, id, NPSOFF_WORLD_CENTER_OF_MASS, c);
    near(c[0], -1, 1e-15, "com x");
    near(c[1], 0, 1e-15, "com y");
    /* The centre of mass moves, the origin stays. */
    set3(env, id, NPSOFF_CENTER_OF_MASS, 0, 2, 0);
    get3(env, id, NPSOFF_POSITION, p);
    near(p[0], 0, 1e-15, "origin kept");
    get3(env, id, NPSOFF_WORLD_CENTER_OF_MASS, c);
    near(c[0], -2, 1e-15, "com moved");
    /* Linear velocity is object frame; world velocity is world frame. */
    set3(env, id, NPSOFF_LINEAR_VELOCITY, 1, 0, 0);
    double v[3];
    get3(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v);
    near(v[1], 1, 1e-15, "object +X is world +Y");
    set3(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, 0, 0, 3);
    get3(env, id, NPSOFF_LINEAR_VELOCITY, v);
    near(v[2], 3, 1e-15, "object +Z is world +Z");
    /* Setting the position moves the origin of the position bounds. */
    set3(env, id, NPSOFF_POSITION_UPPER, 1, 1, 1);
    set3(env, id, NPSOFF_POSITION, 10, 0, 0);
    set3(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, 100, 0, 0);
    assert_int_equal(npsoff_env_step(env, 0.1), NPSOFF_OK);
    get3(env, id, NPSOFF_POSITION, p);
    near(p[0], 11, 1e-14, "bounded 1 m from the new position");
    /* Orientation set turns about the origin. */
    set3(env, id, NPSOFF_ORIENTATION, 0, 0, 0);
    get3(env, id, NPSOFF_POSITION, p);
    near(p[0], 11, 1e-14, "origin kept on turning");
    get3(env, id, NPSOFF_WORLD_CENTER_OF_MASS, c);
    near(c[1], p[1] + 2, 1e-14, "com above the origin again");
    /* Quaternions are normalised. */
    const double q2[4] = {2, 0, 0, 2};
    double q[4];
    assert_int_equal(npsoff_object_set_quaternion(env, id, q2), NPSOFF_OK);
    assert_int_equal(npsoff_object_get_quaternion(env, id, q), NPSOFF_OK);
    near(q[0], sqrt(0.5), 1e-15, "normalised w");
    near(q[3], sqrt(0.5), 1e-15, "normalised z");
    double e[3];
    get3(env, id, NPSOFF_ORIENTATION, e);
    near(e[2], PI / 2, 1e-15, "pitch of that quaternion");
    /* Mass scales the tensor. */
    const double inertia[3][3] = {{2, 0.1, 0}, {0.1, 3, 0}, {0, 0, 4}};
    assert_int_equal(npsoff_object_set_inertia(env, id, inertia), NPSOFF_OK);
    const double com[3] = {0, 0, 0};
    assert_int_equal(npsoff_object_set_mass(env, id, 3, com), NPSOFF_OK);
    double back[3][3], m;
    assert_int_equal(npsoff_object_inertia(env, id, back), NPSOFF_OK);
    assert_int_equal(npsoff_object_mass(env, id, &m), NPSOFF_OK);
    assert_true(m == 3);
    assert_true(back[0][0] == 6 && back[0][1] == 0.1 * 3 && back[1][0] == back[0][1] && back[2][2] == 12);
    /* Bounds of the object's size, and the other three-vectors. */
    assert_int_equal(npsoff_object_set_bounds(env, id, 5, 1, 2, 3), NPSOFF_OK);
    double radius, lat, lon, vert, ext[3];
    assert_int_equal(npsoff_object_bounds(env, id, &radius, &lat, &lon, &vert), NPSOFF_OK);
    assert_true(radius == 5 && lat == 1 && lon == 2 && vert == 3);
    get3(env, id, NPSOFF_BOUNDING_EXTENT, ext);
    assert_true(ext[0] == 2 && ext[1] == 3 && ext[2] == 1);
    set3(env, id, NPSOFF_VIEWPOINT, 1, 2, 3);
    get3(env, id, NPSOFF_VIEWPOINT, ext);
    assert_true(ext[0] == 1 && ext[1] == 2 && ext[2] == 3);
    assert_int_equal(npsoff_object_set_elasticity(env, id, 0.25), NPSOFF_OK);
    double el;
    assert_int_equal(npsoff_object_elasticity(env, id, &el), NPSOFF_OK);
    assert_true(el == 0.25);
    /* Unset bounds read as unbounded; set ones as given. */
    get3(env, id, NPSOFF_ANGULAR_VELOCITY_LOWER, ext);
    assert_true(ext[0] == -INFINITY && ext[2] == -INFINITY);
    get3(env, id, NPSOFF_POSITION_UPPER, ext);
    assert_true(ext[0] == 1);
    npsoff_env_destroy(env);
}

/* Deforming forces are kept and iterated, but do not push the body in this layer. */
static void test_deforming_not_applied(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4, 1);
    npsoff_object_def d = npsoff_object_default_def();
    npsoff_object_id id = add(env, &d);
    npsoff_force_def f = npsoff_force_default_def();
    f.name = "blast";
    f.type = NPSOFF_DEFORMING;
    f.magnitude = 1000;
    f.duration = 0.05;
    npsoff_force_id fid;
    assert_int_equal(npsoff_object_add_force(env, id, &f, &fid), NPSOFF_OK);
    steps(env, 10, 0.01);
    snap s = state_of(env, id);
    assert_true(s.p[0] == 0 && s.v[0] == 0);
    assert_true(npsoff_force_valid(env, npsoff_object_find_force(env, id, "blast")));
    /* It fired at the first step and, its 0.05 s over, fell asleep (docs/deforming.md). */
    assert_true(npsoff_force_asleep(env, fid));
    assert_int_equal(npsoff_force_set_type(env, fid, NPSOFF_NON_DEFORMING), NPSOFF_OK);
    assert_int_equal(npsoff_force_wake(env, fid), NPSOFF_OK);
    steps(env, 1, 0.01);
    s = state_of(env, id);
    near(s.v[0], 10, 1e-12, "non-deforming now");
    npsoff_env_destroy(env);
}

/* ---- iteration and names ---- */

static void test_iteration_and_names(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4, 1);
    const char *names[] = {"a", "b", "c", "d", "e"};
    npsoff_object_def d = npsoff_object_default_def();
    for (int i = 0; i < 5; i++) {
        d.name = names[i];
        add(env, &d);
    }
    d.name = NULL;
    npsoff_object_id unnamed = add(env, &d);
    assert_string_equal(npsoff_object_name(env, unnamed), "");
    assert_true(npsoff_object_is_null(npsoff_env_find_object(env, "")));
    assert_true(npsoff_object_is_null(npsoff_env_find_object(env, "zz")));
    npsoff_object_id c = npsoff_env_find_object(env, "c");
    assert_string_equal(npsoff_object_name(env, c), "c");
    /* Removing while iterating: take the next handle first. */
    for (npsoff_object_id id = npsoff_env_next_object(env, NPSOFF_NULL_OBJECT), next;
         !npsoff_object_is_null(id); id = next) {
        next = npsoff_env_next_object(env, id);
        const char *n = npsoff_object_name(env, id);
        if (strcmp(n, "b") == 0 || strcmp(n, "d") == 0 || n[0] == '\0')
            assert_int_equal(npsoff_env_remove_object(env, id), NPSOFF_OK);
    }
    char order[8] = "";
    for (npsoff_object_id id = npsoff_env_next_object(env, NPSOFF_NULL_OBJECT); !npsoff_object_is_null(id);
         id = npsoff_env_next_object(env, id))
        strcat(order, npsoff_object_name(env, id));
    assert_string_equal(order, "ace");
    /* A new object goes last, even into a reused slot. */
    d.name = "f";
    add(env, &d);
    order[0] = '\0';
    for (npsoff_object_id id = npsoff_env_next_object(env, NPSOFF_NULL_OBJECT); !npsoff_object_is_null(id);
         id = npsoff_env_next_object(env, id))
        strcat(order, npsoff_object_name(env, id));
    assert_string_equal(order, "acef");
    /* A stale handle ends an iteration. */
    npsoff_object_id e = npsoff_env_find_object(env, "e");
    assert_int_equal(npsoff_env_remove_object(env, e), NPSOFF_OK);
    assert_true(npsoff_object_is_null(npsoff_env_next_object(env, e)));

    /* Forces: creation order, names, find, remove. */
    const double at[3] = {0, 0, 0}, dir[3] = {1, 0, 0};
    npsoff_force_def f = npsoff_force_default_def();
    memcpy(f.origin, at, sizeof at);
    memcpy(f.direction, dir, sizeof dir);
    for (int i = 0; i < 4; i++) {
        f.name = names[i];
        assert_int_equal(npsoff_object_add_force(env, c, &f, NULL), NPSOFF_OK);
    }
    npsoff_force_id fb = npsoff_object_find_force(env, c, "b");
    assert_string_equal(npsoff_force_name(env, fb), "b");
    assert_true(npsoff_force_object(env, fb).index1 == c.index1);
    assert_int_equal(npsoff_object_remove_force(env, fb), NPSOFF_OK);
    order[0] = '\0';
    for (npsoff_force_id id = npsoff_object_next_force(env, c, NPSOFF_NULL_FORCE); !npsoff_force_is_null(id);
         id = npsoff_object_next_force(env, c, id))
        strcat(order, npsoff_force_name(env, id));
    assert_string_equal(order, "acd");
    assert_true(npsoff_force_is_null(npsoff_object_find_force(env, c, "b")));
    /* A force of another object does not continue this one's list. */
    npsoff_object_id a = npsoff_env_find_object(env, "a");
    npsoff_force_id fa = npsoff_object_find_force(env, c, "a");
    assert_true(npsoff_force_is_null(npsoff_object_next_force(env, a, fa)));
    /* Globals. */
    npsoff_global_def g = npsoff_global_default_def();
    for (int i = 0; i < 3; i++) {
        g.name = names[i];
        assert_int_equal(npsoff_env_add_global(env, &g, NULL), NPSOFF_OK);
    }
    npsoff_global_id gb = npsoff_env_find_global(env, "b");
    assert_string_equal(npsoff_global_name(env, gb), "b");
    assert_int_equal(npsoff_env_remove_global(env, gb), NPSOFF_OK);
    order[0] = '\0';
    for (npsoff_global_id id = npsoff_env_next_global(env, NPSOFF_NULL_GLOBAL); !npsoff_global_is_null(id);
         id = npsoff_env_next_global(env, id))
        strcat(order, npsoff_global_name(env, id));
    assert_string_equal(order, "ac");
    /* A global's settings are replaced, its name kept. */
    npsoff_global_id ga = npsoff_env_find_global(env, "a");
    npsoff_global_def wind = npsoff_global_default_def();
    wind.type = NPSOFF_CONSTANT;
    wind.magnitude = 3;
    wind.name = "ignored";
    assert_int_equal(npsoff_global_set_def(env, ga, &wind), NPSOFF_OK);
    npsoff_global_def back;
    assert_int_equal(npsoff_global_get_def(env, ga, &back), NPSOFF_OK);
    assert_string_equal(back.name, "a");
    assert_int_equal(back.type, NPSOFF_CONSTANT);
    assert_true(back.magnitude == 3);
    npsoff_env_stats st;
    npsoff_env_stats_get(env, &st);
    assert_int_equal(st.objects, 3);
    assert_int_equal(st.forces, 3);
    assert_int_equal(st.global_forces, 2);
    assert_int_equal(st.awake_global_forces, 2);
    npsoff_env_destroy(env);
}

/* The bytes a step moves an object: the vector kernels with gravity alone (or no global
 * force) neither read nor prefetch 1 / m, 8 of the 288 bytes; constant force or drag, awake,
 * brings it back; the paper's scalar kernel is counted with the whole record. */
static void test_step_bytes_per_object(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_SEMI_IMPLICIT, 1);
    assert_int_equal(npsoff_env_step_bytes_per_object(env), 280);
    add_gravity(env);
    assert_int_equal(npsoff_env_step_bytes_per_object(env), 280);
    npsoff_global_def drag = npsoff_global_default_def();
    drag.type = NPSOFF_DRAG;
    drag.linear_drag = 0.05;
    npsoff_global_id gid;
    assert_int_equal(npsoff_env_add_global(env, &drag, &gid), NPSOFF_OK);
    assert_int_equal(npsoff_env_step_bytes_per_object(env), 288); /* before any step */
    assert_int_equal(npsoff_env_set_integrator(env, NPSOFF_INTEGRATOR_RK4), NPSOFF_OK);
    assert_int_equal(npsoff_env_step_bytes_per_object(env), 288);
    assert_int_equal(npsoff_global_suspend(env, gid), NPSOFF_OK);
    assert_int_equal(npsoff_env_step_bytes_per_object(env), 280);
    assert_int_equal(npsoff_env_set_integrator(env, NPSOFF_INTEGRATOR_PAPER), NPSOFF_OK);
    assert_int_equal(npsoff_env_step_bytes_per_object(env), 288);
    npsoff_env_destroy(env);
}

static void test_integrator_names_and_pause(void **state) {
    (void)state;
    for (int i = 0; i < NPSOFF_INTEGRATOR_COUNT; i++) {
        npsoff_integrator back;
        assert_int_equal(npsoff_integrator_parse(npsoff_integrator_name((npsoff_integrator)i), &back),
                         NPSOFF_OK);
        assert_int_equal(back, i);
    }
    assert_string_equal(npsoff_integrator_name(NPSOFF_INTEGRATOR_RK4), "rk4");
    assert_string_equal(npsoff_integrator_name(NPSOFF_INTEGRATOR_SEMI_IMPLICIT), "semi-implicit");
    assert_string_equal(npsoff_integrator_name(NPSOFF_INTEGRATOR_PAPER), "paper");
    npsoff_integrator out;
    assert_int_equal(npsoff_integrator_parse("euler", &out), NPSOFF_ERR_NOT_FOUND);
    npsoff_env *env = NULL;
    assert_int_equal(npsoff_env_create(NULL, &env), NPSOFF_OK);
    assert_int_equal(npsoff_env_integrator(env), NPSOFF_INTEGRATOR_RK4);
    assert_int_equal(npsoff_env_set_integrator(env, NPSOFF_INTEGRATOR_PAPER), NPSOFF_OK);
    assert_int_equal(npsoff_env_integrator(env), NPSOFF_INTEGRATOR_PAPER);
    npsoff_object_def d = npsoff_object_default_def();
    d.linear_velocity[0] = 1;
    npsoff_object_id id = add(env, &d);
    npsoff_env_pause(env);
    assert_true(npsoff_env_paused(env));
    steps(env, 5, 0.1);
    assert_int_equal(npsoff_object_step(env, id, 0.1), NPSOFF_OK);
    double p[3];
    get3(env, id, NPSOFF_POSITION, p);
    assert_true(p[0] == 0);
    npsoff_env_stats st;
    npsoff_env_stats_get(env, &st);
    assert_int_equal(st.steps, 0);
    npsoff_env_resume(env);
    assert_false(npsoff_env_paused(env));
    steps(env, 5, 0.1);
    get3(env, id, NPSOFF_POSITION, p);
    near(p[0], 0.5, 1e-15, "moves after resume");
    assert_int_equal(npsoff_env_step_bytes_per_object(env), 288);
    npsoff_env_destroy(env);
    npsoff_env_destroy(NULL);
}

/* ---- objects from files ---- */

static npsoff_ir *compile_jet(void) {
    npsoff_diags *sink = npsoff_diags_new(0);
    assert_non_null(sink);
    npsoff_ir *ir = NULL;
    assert_int_equal(npsoff_compile_file("examples/jet.off", NULL, sink, &ir), NPSOFF_OK);
    npsoff_diags_free(sink);
    assert_non_null(ir);
    return ir;
}

static void check_jet(npsoff_env *env, npsoff_object_id id) {
    double m, inertia[3][3];
    assert_int_equal(npsoff_object_mass(env, id, &m), NPSOFF_OK);
    assert_true(m == 16000);
    assert_int_equal(npsoff_object_inertia(env, id, inertia), NPSOFF_OK);
    assert_true(inertia[0][0] == 35000 && inertia[0][1] == 1500 && inertia[1][1] == 210000);
    const char *want[] = {"left_engine",   "right_engine", "wing_lift", "left_aileron",
                          "right_aileron", "stabilizer",   "drag",      "rudder"};
    int k = 0;
    for (npsoff_force_id f = npsoff_object_next_force(env, id, NPSOFF_NULL_FORCE); !npsoff_force_is_null(f);
         f = npsoff_object_next_force(env, id, f), k++) {
        assert_true(k < 8);
        assert_string_equal(npsoff_force_name(env, f), want[k]);
    }
    assert_int_equal(k, 8);
    assert_non_null(npsoff_object_ir(env, id));
    /* The wing's 144406.4 N and the ailerons' 2 x 10 kN up, the stabilizer's 7.5 kN down: the
     * weight of 16 t in standard gravity, which this object (added without its global forces)
     * does not have; the thrust at cruise and the drag cancel. */
    assert_int_equal(npsoff_env_set_integrator(env, NPSOFF_INTEGRATOR_SEMI_IMPLICIT), NPSOFF_OK);
    assert_int_equal(npsoff_object_step(env, id, 0.01), NPSOFF_OK);
    double v[3];
    get3(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, v);
    near(v[1], 9.80665 * 0.01, 1e-12, "jet lift");
    near(v[0], 150, 1e-12, "thrust and drag");
    npsoff_force_id rudder = npsoff_object_find_force(env, id, "rudder");
    npsoff_force_def fd;
    assert_int_equal(npsoff_force_get_def(env, rudder, &fd), NPSOFF_OK);
    assert_true(fd.magnitude_low == -5000 && fd.magnitude_high == 5000);
}

static void test_add_ir(void **state) {
    (void)state;
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4, 1);
    npsoff_ir *ir = compile_jet();
    npsoff_object_id id;
    assert_int_equal(npsoff_env_add_ir(env, ir, 0, &id), NPSOFF_OK); /* the env owns ir now */
    check_jet(env, id);
    /* An IR with an impossible mass is refused and stays the caller's. */
    npsoff_ir *bad = compile_jet();
    bad->physics.mass = 0;
    npsoff_object_id none;
    assert_int_equal(npsoff_env_add_ir(env, bad, 0, &none), NPSOFF_ERR_ARGUMENT);
    assert_true(npsoff_object_is_null(none));
    npsoff_ir_free(bad);
    npsoff_env_stats st;
    npsoff_env_stats_get(env, &st);
    assert_int_equal(st.objects, 1);
    assert_int_equal(st.forces, 8);
    npsoff_env_destroy(env);

    /* The underwater vehicle brings three global forces; a second copy adds none. */
    npsoff_diags *sink = npsoff_diags_new(0);
    npsoff_ir *auv = NULL, *auv2 = NULL;
    assert_int_equal(npsoff_compile_file("examples/auv.off", NULL, sink, &auv), NPSOFF_OK);
    assert_int_equal(npsoff_compile_file("examples/auv.off", NULL, sink, &auv2), NPSOFF_OK);
    npsoff_diags_free(sink);
    env = env_new(NPSOFF_INTEGRATOR_RK4, 1);
    assert_int_equal(npsoff_env_add_ir(env, auv, NPSOFF_ADD_GLOBAL_FORCES, NULL), NPSOFF_OK);
    assert_int_equal(npsoff_env_add_ir(env, auv2, NPSOFF_ADD_GLOBAL_FORCES, NULL), NPSOFF_OK);
    npsoff_env_stats_get(env, &st);
    assert_int_equal(st.objects, 2);
    assert_int_equal(st.global_forces, 3);
    assert_false(npsoff_global_is_null(npsoff_env_find_global(env, "water_drag")));
    npsoff_env_destroy(env);
}

/* A body of 1 kg with the global forces `globals` (NPSOFF text), compiled. */
static npsoff_ir *compile_globals(const char *globals) {
    char text[2048];
    snprintf(text, sizeof text,
             "defunits dimension meters force newtons mass kilograms angle degrees time seconds defend\n"
             "defphysics mass_amount 1.0 inertia 1.0 1.0 1.0 0.0 0.0 0.0 defend\n%s",
             globals);
    npsoff_diags *sink = npsoff_diags_new(0);
    npsoff_ir *ir = NULL;
    assert_int_equal(npsoff_compile_buffer("globals.off", text, strlen(text), NULL, sink, &ir), NPSOFF_OK);
    npsoff_diags_free(sink);
    return ir;
}

/* A global force acts on every object, so one name is one force: a second file that defines
 * it alike shares it, one that defines it otherwise is refused (NPSOFF_ERR_CONFLICT) and
 * changes nothing, and npsoff_env_global_conflict says which. */
static void test_global_force_names(void **state) {
    (void)state;
    static const char air_05[] = "defglobalforce air force_type drag quadratic_drag 0.5 defend\n";
    static const char air_09[] = "defglobalforce air force_type drag quadratic_drag 0.9 defend\n";
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4, 1);
    npsoff_ir *car = compile_globals(air_05), *same = compile_globals(air_05),
              *heli = compile_globals(air_09);
    npsoff_object_id id;
    assert_int_equal(npsoff_env_add_ir(env, car, NPSOFF_ADD_GLOBAL_FORCES, &id), NPSOFF_OK);
    npsoff_global_id air = npsoff_env_find_global(env, "air");
    size_t index = 99, earlier = 99;
    npsoff_global_id with = NPSOFF_NULL_GLOBAL;
    assert_false(npsoff_env_global_conflict(env, same, &index, &with, &earlier));
    assert_int_equal(index, 99);
    assert_int_equal(npsoff_env_add_ir(env, same, NPSOFF_ADD_GLOBAL_FORCES, &id), NPSOFF_OK);
    npsoff_env_stats st;
    npsoff_env_stats_get(env, &st);
    assert_int_equal(st.objects, 2);
    assert_int_equal(st.global_forces, 1); /* shared */

    /* Defined otherwise: refused, and nothing changes. */
    assert_true(npsoff_env_global_conflict(env, heli, &index, &with, &earlier));
    assert_int_equal(index, 0);
    assert_int_equal(with.index1, air.index1);
    assert_int_equal(with.generation, air.generation);
    assert_int_equal(earlier, 0);
    assert_int_equal(npsoff_env_add_ir(env, heli, NPSOFF_ADD_GLOBAL_FORCES, &id), NPSOFF_ERR_CONFLICT);
    assert_true(npsoff_object_is_null(id));
    npsoff_env_stats_get(env, &st);
    assert_int_equal(st.objects, 2);
    assert_int_equal(st.global_forces, 1);
    npsoff_global_def def;
    assert_int_equal(npsoff_global_get_def(env, air, &def), NPSOFF_OK);
    assert_true(def.quadratic_drag == 0.5);
    assert_string_equal(npsoff_status_string(NPSOFF_ERR_CONFLICT),
                        "a name is already taken by something defined otherwise");
    /* Without NPSOFF_ADD_GLOBAL_FORCES the object comes alone. */
    assert_int_equal(npsoff_env_add_ir(env, heli, 0, &id), NPSOFF_OK);
    npsoff_env_stats_get(env, &st);
    assert_int_equal(st.objects, 3);
    assert_int_equal(st.global_forces, 1);

    /* Asleep in one and awake in the other is another force too; so is another type. */
    npsoff_ir *sleepy =
        compile_globals("defglobalforce air force_type drag quadratic_drag 0.5 asleep yes defend\n");
    assert_int_equal(npsoff_env_add_ir(env, sleepy, NPSOFF_ADD_GLOBAL_FORCES, NULL), NPSOFF_ERR_CONFLICT);
    npsoff_ir_free(sleepy);
    npsoff_ir *wind = compile_globals("defglobalforce air force_type constant force_magnitude 0.5 defend\n");
    assert_int_equal(npsoff_env_add_ir(env, wind, NPSOFF_ADD_GLOBAL_FORCES, NULL), NPSOFF_ERR_CONFLICT);
    npsoff_ir_free(wind);
    /* A gravity of another name is another force, added beside. */
    npsoff_ir *g = compile_globals("defglobalforce g force_type gravity defend\n"
                                   "defglobalforce g2 force_type gravity defend\n");
    assert_int_equal(npsoff_env_add_ir(env, g, NPSOFF_ADD_GLOBAL_FORCES, NULL), NPSOFF_OK);
    npsoff_env_stats_get(env, &st);
    assert_int_equal(st.global_forces, 3);

    /* Two of one IR's own (the compiler forbids it; a hand-made IR or .offb need not): alike,
     * the first is taken; otherwise, refused, naming the earlier one. */
    npsoff_ir *twice = compile_globals("defglobalforce w1 force_type constant force_magnitude 1 defend\n"
                                       "defglobalforce w2 force_type constant force_magnitude 2 defend\n");
    twice->global_forces[1].name = twice->global_forces[0].name;
    assert_true(npsoff_env_global_conflict(env, twice, &index, &with, &earlier));
    assert_int_equal(index, 1);
    assert_true(npsoff_global_is_null(with));
    assert_int_equal(earlier, 0);
    assert_int_equal(npsoff_env_add_ir(env, twice, NPSOFF_ADD_GLOBAL_FORCES, NULL), NPSOFF_ERR_CONFLICT);
    twice->global_forces[1].magnitude = 1;
    assert_false(npsoff_env_global_conflict(env, twice, NULL, NULL, NULL));
    assert_int_equal(npsoff_env_add_ir(env, twice, NPSOFF_ADD_GLOBAL_FORCES, NULL), NPSOFF_OK);
    npsoff_env_stats_get(env, &st);
    assert_int_equal(st.global_forces, 4);
    assert_false(npsoff_env_global_conflict(NULL, twice, NULL, NULL, NULL));
    npsoff_env_destroy(env);
}

static void test_load_offb(void **state) {
    (void)state;
    npsoff_ir *ir = compile_jet();
    void *data = NULL;
    size_t size = 0;
    assert_int_equal(npsoff_write_binary(ir, NULL, &data, &size, NULL, NULL), NPSOFF_OK);
    npsoff_ir_free(ir);
    char path[] = "/tmp/test_runtime-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    assert_true(write(fd, data, size) == (ssize_t)size);
    close(fd);
    npsoff_free(data);
    npsoff_env *env = env_new(NPSOFF_INTEGRATOR_RK4, 1);
    npsoff_object_id id;
    npsoff_load_error err;
    assert_int_equal(npsoff_env_load_file(env, path, 0, &id, &err), NPSOFF_OK);
    check_jet(env, id);
    /* Failures: unreadable, not a binary. */
    npsoff_object_id none;
    assert_int_equal(npsoff_env_load_file(env, "/nonexistent/x.offb", 0, &none, &err), NPSOFF_ERR_IO);
    assert_true(npsoff_object_is_null(none));
    assert_int_equal(npsoff_env_load_file(env, "examples/jet.off", 0, &none, &err), NPSOFF_ERR_INVALID);
    assert_int_not_equal(err.status, NPSOFF_LOAD_OK);
    assert_true(strlen(err.message) > 0);
    assert_int_equal(npsoff_env_load_file(env, "examples/jet.off", 0, NULL, NULL), NPSOFF_ERR_INVALID);
    npsoff_env_stats st;
    npsoff_env_stats_get(env, &st);
    assert_int_equal(st.objects, 1);
    npsoff_env_destroy(env);
    unlink(path);
}

/* ---- out of memory ---- */

/* Everything the API allocates for, run with the Nth allocation and all after it refused, for
 * N = 1, 2, ... until a run needs no refusal.  Each call either succeeds or fails with
 * NPSOFF_ERR_NOMEM and changes nothing: the counts stay consistent, and the environment
 * frees everything (no block is left live). */
static int oom_scenario(npsoff_ir *ir) {
    npsoff_env_def ed = npsoff_env_default_def();
    ed.threads = 2;
    npsoff_env *env = NULL;
    npsoff_status st = npsoff_env_create(&ed, &env);
    if (st != NPSOFF_OK) {
        assert_int_equal(st, NPSOFF_ERR_NOMEM);
        assert_null(env);
        npsoff_ir_free(ir);
        return 1;
    }
    int failures = 0;
    npsoff_object_def d = npsoff_object_default_def();
    d.name = "named";
    d.linear_velocity_upper[0] = 3;
    npsoff_object_id ids[40];
    size_t added = 0;
    for (int i = 0; i < 40; i++) {
        st = npsoff_env_add_object(env, &d, &ids[added]);
        if (st == NPSOFF_OK)
            added++;
        else
            assert_int_equal(st, NPSOFF_ERR_NOMEM), failures++;
    }
    size_t forces = 0;
    for (size_t i = 0; i < added; i++) {
        npsoff_force_def f = npsoff_force_default_def();
        f.name = "thrust";
        f.magnitude = 1;
        st = npsoff_object_add_force(env, ids[i], &f, NULL);
        if (st == NPSOFF_OK)
            forces++;
        else
            assert_int_equal(st, NPSOFF_ERR_NOMEM), failures++;
        const double low[3] = {-1, -1, -1};
        st = npsoff_object_set(env, ids[i], NPSOFF_POSITION_LOWER, low);
        if (st != NPSOFF_OK) assert_int_equal(st, NPSOFF_ERR_NOMEM), failures++;
    }
    /* The file's own gravity, so that the file's is shared with it (one defined otherwise
     * would be refused: NPSOFF_ERR_CONFLICT). */
    npsoff_global_def g = npsoff_global_default_def();
    g.name = "gravity";
    for (size_t i = 0; i < ir->nglobal_forces; i++)
        if (ir->global_forces[i].name && strcmp(ir->global_forces[i].name, "gravity") == 0) {
            g.acceleration = ir->global_forces[i].acceleration;
            memcpy(g.direction, ir->global_forces[i].direction, sizeof g.direction);
        }
    st = npsoff_env_add_global(env, &g, NULL);
    if (st != NPSOFF_OK) assert_int_equal(st, NPSOFF_ERR_NOMEM), failures++;
    st = npsoff_env_add_ir(env, ir, NPSOFF_ADD_GLOBAL_FORCES, NULL);
    if (st == NPSOFF_OK) {
        added++;
        forces += ir->nforces;
    } else {
        assert_int_equal(st, NPSOFF_ERR_NOMEM);
        npsoff_ir_free(ir);
        failures++;
    }
    npsoff_env_stats s;
    npsoff_env_stats_get(env, &s);
    assert_int_equal(s.objects, added);
    assert_int_equal(s.forces, forces);
    /* The AUV collides as its bounding volume: the contact's first step reserves its buffers
     * (docs/contact.md section 1), and refused, it moves nothing; nothing else in a step
     * allocates. */
    st = npsoff_env_step(env, 0.01);
    if (st != NPSOFF_OK) {
        assert_int_equal(st, NPSOFF_ERR_NOMEM), failures++;
        npsoff_env_stats_get(env, &s);
        assert_int_equal(s.steps, 0);
        assert_true(s.time == 0);
    }
    npsoff_env_destroy(env);
    return failures;
}

static void test_out_of_memory(void **state) {
    (void)state;
    npsoff_diags *sink = npsoff_diags_new(0);
    unsigned long target;
    for (target = 1; target < 5000; target++) {
        /* The IR is made through the hook (refusing nothing) so its blocks are counted. */
        npsoff_ir *ir = NULL;
        tu_oom_begin(false);
        assert_int_equal(npsoff_compile_file("examples/auv.off", NULL, sink, &ir), NPSOFF_OK);
        tu_oom_refuse_from(target);
        int failures = oom_scenario(ir);
        tu_oom_end("allocation", target);
        if (failures == 0 && tu_oom()->calls < target) break;
    }
    npsoff_diags_free(sink);
    assert_true(target > 10 && target < 5000);
    print_message("out of memory: every one of %lu allocations refused in turn, no leak\n", target - 1);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_projectile_rk4),
        cmocka_unit_test(test_projectile_semi_implicit),
        cmocka_unit_test(test_thrust_through_com),
        cmocka_unit_test(test_off_centre_thrust),
        cmocka_unit_test(test_torque_free_conservation),
        cmocka_unit_test(test_principal_frame_hidden),
        cmocka_unit_test(test_intermediate_axis_flip),
        cmocka_unit_test(test_paper_integrator),
        cmocka_unit_test(test_global_wind_and_drag),
        cmocka_unit_test(test_velocity_saturates),
        cmocka_unit_test(test_position_bound_elasticity),
        cmocka_unit_test(test_elastic_bounce_conserves_energy),
        cmocka_unit_test(test_apex_heights),
        cmocka_unit_test(test_rest_on_bound),
        cmocka_unit_test(test_rebound_extremes),
        cmocka_unit_test(test_velocity_limit_moves_position),
        cmocka_unit_test(test_angular_limit_turns_with_it),
        cmocka_unit_test(test_orientation_bound),
        cmocka_unit_test(test_force_clamping),
        cmocka_unit_test(test_force_sleep),
        cmocka_unit_test(test_suspended_object_coasts),
        cmocka_unit_test(test_stale_handles),
        cmocka_unit_test(test_invalid_input),
        cmocka_unit_test(test_freeze),
        cmocka_unit_test(test_semi_freeze_parts),
        cmocka_unit_test(test_deterministic_runs),
        cmocka_unit_test(test_threads_bit_identical),
        cmocka_unit_test(test_lanes_independent),
        cmocka_unit_test(test_object_step_matches),
        cmocka_unit_test(test_random_operations),
        cmocka_unit_test(test_euler_quaternion),
        cmocka_unit_test(test_object_matrix),
        cmocka_unit_test(test_object_parameters),
        cmocka_unit_test(test_deforming_not_applied),
        cmocka_unit_test(test_iteration_and_names),
        cmocka_unit_test(test_step_bytes_per_object),
        cmocka_unit_test(test_integrator_names_and_pause),
        cmocka_unit_test(test_add_ir),
        cmocka_unit_test(test_global_force_names),
        cmocka_unit_test(test_load_offb),
        cmocka_unit_test(test_out_of_memory),
    };
    int rc = cmocka_run_group_tests_name("runtime", tests, NULL, NULL);
    npsoff_shutdown();
    return rc;
}
