/* test_dis_dr.c - dead reckoning: each of the nine algorithms against its closed form (straight
 * lines, parabolas, the circle of a body that turns as it goes), against a numerical
 * integration for a turn about any axis, the series and closed forms meeting; and the sender's
 * thresholds: a PDU goes out exactly when the receivers' extrapolation would pass one. */
#include <math.h>

#include "testutil.h"

#include "npsoff/dis.h"

static const double PI = 3.14159265358979323846;

#define assert_near(a, b, tol)                                                                               \
    do {                                                                                                     \
        double a_ = (a), b_ = (b);                                                                           \
        if (!(fabs(a_ - b_) <= (tol)))                                                                       \
            fail_msg("%s = %.15g, expected %.15g within %g", #a, a_, b_, (double)(tol));                     \
    } while (0)

static void rot_z(double a, double m[9]) {
    double c = cos(a), s = sin(a);
    double r[9] = {c, -s, 0, s, c, 0, 0, 0, 1};
    memcpy(m, r, sizeof r);
}

static void mul(const double a[9], const double b[9], double o[9]) {
    double r[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            r[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
    memcpy(o, r, sizeof r);
}

static void mv(const double m[9], const double v[3], double o[3]) {
    for (int i = 0; i < 3; i++)
        o[i] = m[3 * i] * v[0] + m[3 * i + 1] * v[1] + m[3 * i + 2] * v[2];
}

/* A starting state: somewhere on the earth, turned oddly. */
static npsoff_dis_motion start(void) {
    npsoff_dis_motion m;
    memset(&m, 0, sizeof m);
    m.position[0] = 3771793.968, m.position[1] = 140253.342, m.position[2] = 5124304.349;
    double e[3] = {0.3, -0.7, 1.1};
    npsoff_dis_euler_to_matrix(e, m.orientation);
    return m;
}

static void test_world_algorithms(void **state) {
    (void)state;
    npsoff_dis_motion m = start(), o;
    double v[3] = {150, -20, 3}, a[3] = {1, 2, -9.8}, w[3] = {0, 0, 0.2};
    memcpy(m.velocity, v, sizeof v);
    memcpy(m.acceleration, a, sizeof a);
    memcpy(m.angular_velocity, w, sizeof w);
    double t = 3.5;
    npsoff_dis_dr_extrapolate(NPSOFF_DIS_DR_STATIC, &m, t, &o);
    for (int k = 0; k < 3; k++) {
        assert_true(o.position[k] == m.position[k]);
        assert_true(o.velocity[k] == 0);
    }
    assert_memory_equal(o.orientation, m.orientation, sizeof o.orientation);
    npsoff_dis_dr alg[] = {NPSOFF_DIS_DR_FPW, NPSOFF_DIS_DR_RPW, NPSOFF_DIS_DR_OTHER};
    for (int i = 0; i < 3; i++) {
        npsoff_dis_dr_extrapolate(alg[i], &m, t, &o);
        for (int k = 0; k < 3; k++) {
            assert_near(o.position[k], m.position[k] + v[k] * t, 1e-8);
            assert_near(o.velocity[k], v[k], 1e-12);
        }
    }
    npsoff_dis_dr second[] = {NPSOFF_DIS_DR_RVW, NPSOFF_DIS_DR_FVW};
    for (int i = 0; i < 2; i++) {
        npsoff_dis_dr_extrapolate(second[i], &m, t, &o);
        for (int k = 0; k < 3; k++) {
            assert_near(o.position[k], m.position[k] + v[k] * t + a[k] * t * t / 2, 1e-8);
            assert_near(o.velocity[k], v[k] + a[k] * t, 1e-12);
        }
    }
    /* The R algorithms turn the body by omega t about its own z: R(t) = R0 Rz(0.2 t); the F
     * ones keep it. */
    double rz[9], want[9];
    rot_z(0.2 * t, rz);
    mul(m.orientation, rz, want);
    npsoff_dis_dr rot[] = {NPSOFF_DIS_DR_RPW, NPSOFF_DIS_DR_RVW};
    for (int i = 0; i < 2; i++) {
        npsoff_dis_dr_extrapolate(rot[i], &m, t, &o);
        for (int k = 0; k < 9; k++)
            assert_near(o.orientation[k], want[k], 1e-14);
    }
    npsoff_dis_dr fixed[] = {NPSOFF_DIS_DR_FPW, NPSOFF_DIS_DR_FVW};
    for (int i = 0; i < 2; i++) {
        npsoff_dis_dr_extrapolate(fixed[i], &m, t, &o);
        assert_memory_equal(o.orientation, m.orientation, sizeof o.orientation);
    }
    /* Backwards in time too. */
    npsoff_dis_dr_extrapolate(NPSOFF_DIS_DR_FVW, &m, -t, &o);
    assert_near(o.position[2], m.position[2] - v[2] * t + a[2] * t * t / 2, 1e-8);
}

/* A body going forward at s along its x, turning about its z at w: in the starting body axes it
 * runs round a circle, (s sin(wt)/w, s (1 - cos(wt))/w, 0); speeding up at alpha along its own x
 * it runs (int (s + alpha u) cos(wu) du, int (s + alpha u) sin(wu) du, 0) over [0, t]. */
static void test_body_algorithms(void **state) {
    (void)state;
    npsoff_dis_motion m = start(), o;
    double s = 80, w = 0.3, alpha = 2.5, t = 7.25;
    double vb[3] = {s, 0, 0};
    mv(m.orientation, vb, m.velocity); /* the PDU's velocity is geocentric */
    m.angular_velocity[2] = w;
    m.acceleration[0] = alpha; /* body axes, for the B algorithms */
    double c = cos(w * t), sn = sin(w * t);
    double circle[3] = {s * sn / w, s * (1 - c) / w, 0};
    double ix = t * sn / w + (c - 1) / (w * w), iy = sn / (w * w) - t * c / w; /* int u cos, int u sin */
    double spiral[3] = {circle[0] + alpha * ix, circle[1] + alpha * iy, 0};
    double rz[9], turned[9];
    rot_z(w * t, rz);
    mul(m.orientation, rz, turned);
    struct {
        npsoff_dis_dr alg;
        const double *path;
        bool rotates;
        double speed;
    } cases[] = {{NPSOFF_DIS_DR_FPB, circle, false, s},
                 {NPSOFF_DIS_DR_RPB, circle, true, s},
                 {NPSOFF_DIS_DR_RVB, spiral, true, s + alpha * t},
                 {NPSOFF_DIS_DR_FVB, spiral, false, s + alpha * t}};
    for (int i = 0; i < 4; i++) {
        npsoff_dis_dr_extrapolate(cases[i].alg, &m, t, &o);
        double d[3];
        mv(m.orientation, cases[i].path, d);
        for (int k = 0; k < 3; k++)
            assert_near(o.position[k], m.position[k] + d[k], 1e-7);
        if (cases[i].rotates)
            for (int k = 0; k < 9; k++)
                assert_near(o.orientation[k], turned[k], 1e-14);
        else
            assert_memory_equal(o.orientation, m.orientation, sizeof o.orientation);
        /* The velocity is the body's, turned with it: the speed along the new nose. */
        double nose[3] = {turned[0], turned[3], turned[6]};
        for (int k = 0; k < 3; k++)
            assert_near(o.velocity[k], cases[i].speed * nose[k], 1e-9);
    }
}

/* The body algorithms against a numerical integration of dp/dt = R v_b(t), dR/dt = R Omega,
 * for an axis of turn that is none of the body's, with body velocity and acceleration along all
 * three axes. */
static void test_body_against_integration(void **state) {
    (void)state;
    npsoff_dis_motion m = start(), o;
    double vb[3] = {60, -4, 7}, ab[3] = {1.5, 0.25, -0.75}, w[3] = {0.11, -0.23, 0.37};
    mv(m.orientation, vb, m.velocity);
    memcpy(m.acceleration, ab, sizeof ab);
    memcpy(m.angular_velocity, w, sizeof w);
    double T = 4.0;
    int n = 40000;
    double h = T / n, p[3] = {0, 0, 0};
    /* p(T) = int_0^T exp(Omega u) (vb + ab u) du in the starting body axes; exp(Omega u) is
     * the rotation by |w| u about w (Rodrigues).  Simpson's rule: its error is far below the
     * tolerance. */
    double wn = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]), ax[3] = {w[0] / wn, w[1] / wn, w[2] / wn};
    for (int i = 0; i <= n; i++) {
        double u = i * h, th = wn * u, cth = cos(th), sth = sin(th), f[3], g[3];
        for (int k = 0; k < 3; k++)
            f[k] = vb[k] + ab[k] * u;
        double dot = ax[0] * f[0] + ax[1] * f[1] + ax[2] * f[2];
        double cr[3] = {ax[1] * f[2] - ax[2] * f[1], ax[2] * f[0] - ax[0] * f[2],
                        ax[0] * f[1] - ax[1] * f[0]};
        for (int k = 0; k < 3; k++)
            g[k] = f[k] * cth + cr[k] * sth + ax[k] * dot * (1 - cth);
        double wt = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
        for (int k = 0; k < 3; k++)
            p[k] += wt * g[k] * h / 3;
    }
    npsoff_dis_dr_extrapolate(NPSOFF_DIS_DR_RVB, &m, T, &o);
    double d[3];
    mv(m.orientation, p, d);
    for (int k = 0; k < 3; k++)
        assert_near(o.position[k], m.position[k] + d[k], 1e-8);
}

/* Below |w| t = 1e-4 the series are used: they meet the closed forms there. */
static void test_series_meet_closed_forms(void **state) {
    (void)state;
    npsoff_dis_motion m = start(), lo, hi;
    m.velocity[0] = 200, m.velocity[1] = 30, m.velocity[2] = -5;
    m.acceleration[0] = 3, m.acceleration[1] = -1, m.acceleration[2] = 0.5;
    double axis[3] = {0.48, -0.6, 0.64};
    double t = 2;
    for (int i = 0; i < 4; i++) {
        npsoff_dis_dr alg = (npsoff_dis_dr)(NPSOFF_DIS_DR_FPB + i);
        for (int k = 0; k < 3; k++)
            m.angular_velocity[k] = axis[k] * 0.99e-4 / t;
        npsoff_dis_dr_extrapolate(alg, &m, t, &lo);
        for (int k = 0; k < 3; k++)
            m.angular_velocity[k] = axis[k] * 1.01e-4 / t;
        npsoff_dis_dr_extrapolate(alg, &m, t, &hi);
        /* The two differ by the 2e-6 rad of turn between them (an 800 m path moves by some
         * 2e-3 m), not by a jump. */
        for (int k = 0; k < 3; k++)
            assert_near(lo.position[k], hi.position[k], 1e-3);
        for (int k = 0; k < 9; k++)
            assert_near(lo.orientation[k], hi.orientation[k], 1e-5);
    }
}

static void test_names_and_angles(void **state) {
    (void)state;
    npsoff_dis_dr a;
    assert_int_equal(npsoff_dis_dr_parse("rvb", &a), NPSOFF_OK);
    assert_int_equal(a, NPSOFF_DIS_DR_RVB);
    assert_int_equal(npsoff_dis_dr_parse("rvx", &a), NPSOFF_ERR_NOT_FOUND);
    assert_string_equal(npsoff_dis_dr_name(NPSOFF_DIS_DR_FPW), "fpw");
    assert_string_equal(npsoff_dis_dr_name((npsoff_dis_dr)42), "other");
    double r0[9], r1[9];
    rot_z(0, r0);
    rot_z(0.25, r1);
    assert_near(npsoff_dis_rotation_angle(r0, r1), 0.25, 1e-15);
    rot_z(PI - 1e-9, r1);
    assert_near(npsoff_dis_rotation_angle(r0, r1), PI - 1e-9, 1e-12);
    rot_z(1e-10, r1);
    assert_near(npsoff_dis_rotation_angle(r0, r1), 1e-10, 1e-22);
    /* The defaults: 1 m, 3 degrees, 5 s for an air platform, 2.4. */
    npsoff_dis_timing tm = npsoff_dis_default_timing();
    assert_true(tm.position_threshold == 1);
    assert_near(tm.orientation_threshold, 3 * PI / 180, 1e-17);
    assert_true(tm.timeout_multiplier == 2.4);
    npsoff_dis_entity_type air = {1, 2, 225, 1, 1, 0, 0};
    assert_true(npsoff_dis_heartbeat(&air) == 5);
}

/* ---- the sender's thresholds ---- */

/* A truth that flies straight, then turns hard, then speeds up: position and orientation in
 * geocentric axes at time t. */
static void truth_at(double t, npsoff_dis_truth *tr) {
    memset(tr, 0, sizeof *tr);
    npsoff_dis_motion m = start(), o;
    double s = 120, w = t < 4 ? 0 : 0.35, a = t < 8 ? 0 : 6;
    double vb[3] = {s, 0, 0};
    mv(m.orientation, vb, m.velocity);
    /* piecewise: straight for 4 s, turning from 4 to 8 s, accelerating along the nose after */
    double t1 = t < 4 ? t : 4;
    npsoff_dis_dr_extrapolate(NPSOFF_DIS_DR_FPW, &m, t1, &o);
    if (t > 4) {
        o.angular_velocity[2] = 0.35;
        double t2 = (t < 8 ? t : 8) - 4;
        npsoff_dis_motion o2;
        npsoff_dis_dr_extrapolate(NPSOFF_DIS_DR_RPB, &o, t2, &o2);
        o = o2;
        if (t > 8) {
            o.angular_velocity[2] = 0;
            o.acceleration[0] = 6; /* body x */
            npsoff_dis_dr_extrapolate(NPSOFF_DIS_DR_FVB, &o, t - 8, &o2);
            o = o2;
        }
    }
    memcpy(tr->position, o.position, sizeof tr->position);
    memcpy(tr->velocity, o.velocity, sizeof tr->velocity);
    memcpy(tr->orientation, o.orientation, sizeof tr->orientation);
    tr->angular_velocity[2] = w;
    double nose[3] = {o.orientation[0], o.orientation[3], o.orientation[6]};
    for (int k = 0; k < 3; k++)
        tr->acceleration[k] = a * nose[k];
    (void)a;
}

static void check_thresholds(npsoff_dis_dr alg) {
    npsoff_dis_local_def def = npsoff_dis_local_default_def();
    def.id = (npsoff_dis_entity_id){1, 1, 7};
    def.type = (npsoff_dis_entity_type){1, 2, 225, 1, 1, 0, 0};
    def.marking = "T";
    def.algorithm = alg;
    npsoff_dis_local local;
    assert_int_equal(npsoff_dis_local_init(&local, &def), NPSOFF_OK);
    npsoff_dis_table_def td = npsoff_dis_table_default_def();
    npsoff_dis_table *table;
    assert_int_equal(npsoff_dis_table_create(&td, &table), NPSOFF_OK);
    size_t sent = 0, by_threshold = 0;
    npsoff_dis_remote before;
    bool known = false;
    for (int k = 0; k <= 1600; k++) {
        double t = k * 0.01;
        npsoff_dis_truth tr;
        truth_at(t, &tr);
        /* Where the receiver's dead reckoning of what it has puts the entity now. */
        bool would_pass = false;
        if (known) {
            npsoff_dis_motion at;
            npsoff_dis_remote_at(&before, t, &at);
            double d[3] = {tr.position[0] - at.position[0], tr.position[1] - at.position[1],
                           tr.position[2] - at.position[2]};
            would_pass =
                sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) > def.timing.position_threshold ||
                npsoff_dis_rotation_angle(tr.orientation, at.orientation) > def.timing.orientation_threshold;
        }
        uint8_t buf[NPSOFF_DIS_ENTITY_STATE_SIZE];
        size_t n = 0;
        npsoff_dis_send why =
            npsoff_dis_local_update(&local, t, npsoff_dis_timestamp(t, false), &tr, buf, &n);
        bool threshold = why == NPSOFF_DIS_SEND_POSITION || why == NPSOFF_DIS_SEND_ORIENTATION;
        if (known && threshold != would_pass)
            fail_msg("%s at t=%.2f: the sender said %d, the receiver's extrapolation %s the threshold",
                     npsoff_dis_dr_name(alg), t, (int)why, would_pass ? "passes" : "keeps within");
        if (why != NPSOFF_DIS_SEND_NONE) {
            assert_int_equal(n, 144);
            assert_int_equal(npsoff_dis_table_receive(table, buf, n, t, NULL, NULL), NPSOFF_DIS_OK);
            before = *npsoff_dis_table_find(table, def.id);
            known = true;
            sent++;
            by_threshold += threshold;
        }
        /* After each step the receiver is within the thresholds of the truth. */
        npsoff_dis_motion at;
        npsoff_dis_remote_at(&before, t, &at);
        double d[3] = {tr.position[0] - at.position[0], tr.position[1] - at.position[1],
                       tr.position[2] - at.position[2]};
        assert_true(sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) <= def.timing.position_threshold);
        assert_true(npsoff_dis_rotation_angle(tr.orientation, at.orientation) <=
                    def.timing.orientation_threshold);
    }
    assert_int_equal(local.pdus, sent);
    assert_true(by_threshold > 0);
    npsoff_dis_table_destroy(table);
}

static void test_thresholds_every_algorithm(void **state) {
    (void)state;
    for (int a = NPSOFF_DIS_DR_STATIC; a < NPSOFF_DIS_DR_COUNT; a++)
        check_thresholds((npsoff_dis_dr)a);
}

/* Flying straight at constant speed, RVW needs only the heartbeat: t = 0, 5, 10, 15, 20. */
static void test_heartbeat(void **state) {
    (void)state;
    npsoff_dis_local_def def = npsoff_dis_local_default_def();
    def.type = (npsoff_dis_entity_type){1, 2, 225, 1, 1, 0, 0};
    npsoff_dis_local local;
    assert_int_equal(npsoff_dis_local_init(&local, &def), NPSOFF_OK);
    double times[8];
    int n = 0;
    for (int k = 0; k <= 2000; k++) {
        double t = k * 0.01;
        npsoff_dis_truth tr;
        truth_at(t < 4 ? t : 3.99, &tr); /* the straight part */
        npsoff_dis_motion m = start(), o;
        truth_at(0, &tr);
        memcpy(m.velocity, tr.velocity, sizeof m.velocity);
        npsoff_dis_dr_extrapolate(NPSOFF_DIS_DR_FPW, &m, t, &o);
        memcpy(tr.position, o.position, sizeof tr.position);
        uint8_t buf[144];
        size_t len;
        npsoff_dis_send why =
            npsoff_dis_local_update(&local, t, npsoff_dis_timestamp(t, false), &tr, buf, &len);
        if (why != NPSOFF_DIS_SEND_NONE) {
            assert_true(n < 8);
            assert_true(why == (n == 0 ? NPSOFF_DIS_SEND_FIRST : NPSOFF_DIS_SEND_HEARTBEAT));
            times[n++] = t;
        }
    }
    assert_int_equal(n, 5);
    for (int i = 0; i < 5; i++)
        assert_near(times[i], 5.0 * i, 0.011);
    /* A forced send goes at once, and says so. */
    npsoff_dis_truth tr;
    truth_at(0, &tr);
    npsoff_dis_local_force_send(&local);
    uint8_t buf[144];
    size_t len;
    assert_int_equal(npsoff_dis_local_update(&local, 20.01, 0, &tr, buf, &len), NPSOFF_DIS_SEND_FORCED);
    /* Bad definitions are refused. */
    def.id.entity = 0;
    assert_int_equal(npsoff_dis_local_init(&local, &def), NPSOFF_ERR_ARGUMENT);
    def.id.entity = 1;
    def.timing.position_threshold = NAN;
    assert_int_equal(npsoff_dis_local_init(&local, &def), NPSOFF_ERR_ARGUMENT);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_world_algorithms),
        cmocka_unit_test(test_body_algorithms),
        cmocka_unit_test(test_body_against_integration),
        cmocka_unit_test(test_series_meet_closed_forms),
        cmocka_unit_test(test_names_and_angles),
        cmocka_unit_test(test_thresholds_every_algorithm),
        cmocka_unit_test(test_heartbeat),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
