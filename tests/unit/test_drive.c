/* test_drive.c - the jet of the examples test-driven through `offc sim --control`, as a
 * designer would: stick back raises the nose, stick right rolls right, the pedals yaw it, the
 * throttle accelerates it by the mapped thrust over its mass, and a schedule of control moves
 * takes effect at the step it names.  Every run is one semi-implicit step of 0.01 s without
 * gravity, so that the first step's changes are the forces' and torques' own: v1 - v0 = F dt / m
 * and w1 - w0 = I^-1 tau dt exactly (the body has not turned yet when they are taken). */
#define _GNU_SOURCE
#include "testutil.h"
#include "testcli.h"

#include <math.h>

/* The jet (examples/jet.off): 16 t; inertia Ixx 35000, Iyy 210000, Izz 185000 kg m^2 and the
 * tensor entry Ixy = -(integral of x y dm) = 1500, so the roll-yaw block [[IXX, IXY], [IXY,
 * IYY]] inverts to [[IYY, -IXY], [-IXY, IXX]] / DET. */
#define MASS 16000.0
#define IXX 35000.0
#define IYY 210000.0
#define IZZ 185000.0
#define IXY 1500.0
#define DET (IXX * IYY - IXY * IXY)
#define DT 0.01

/* The state after the first step of a drive with up to three --control options. */
typedef struct state {
    double x[3], orientation[3], v[3], w[3];
} state;

static void parse_row(const char *line, state *s) {
    double f[14];
    const char *p = line;
    for (int k = 0; k < 14; k++) {
        if (k == 1) { /* the object's name */
            p = strchr(p, ',');
            assert_non_null(p);
            p++;
            continue;
        }
        char *end;
        f[k] = strtod(p, &end);
        assert_true(end != p);
        p = end + 1;
    }
    for (int k = 0; k < 3; k++) {
        s->x[k] = f[2 + k];
        s->orientation[k] = f[5 + k];
        s->v[k] = f[8 + k];
        s->w[k] = f[11 + k];
    }
}

/* The CSV row at time t ("0.01,jet,..."). */
static const char *row(const char *csv, const char *t) {
    char want[64];
    snprintf(want, sizeof want, "\n%s,jet,", t);
    const char *p = strstr(csv, want);
    if (!p) fail_msg("no row at t=%s in:\n%s", t, csv);
    return p + 1;
}

static state drive(const char *c1, const char *c2, const char *c3) {
    const char *argv[24] = {"sim",          "examples/jet.off",
                            "--gravity",    "0",
                            "--integrator", "semi-implicit",
                            "--dt",         "0.01",
                            "--duration",   "0.01",
                            "--every",      "1"};
    int n = 12;
    const char *cs[3] = {c1, c2, c3};
    for (int i = 0; i < 3; i++)
        if (cs[i]) argv[n++] = "--control", argv[n++] = cs[i];
    argv[n] = NULL;
    char *out, *err;
    int rc = tcli_run(NULL, &out, &err, argv);
    if (rc != 0 || err[0]) fail_msg("offc sim: exit %d, stderr:\n%s", rc, err);
    state s;
    parse_row(row(out, "0.01"), &s);
    free(out);
    free(err);
    return s;
}

static void near(double got, double want, double tol, const char *what) {
    if (!(fabs(got - want) <= tol)) fail_msg("%s: %.17g, expected %.17g (within %g)", what, got, want, tol);
}

/* Changes from the neutral drive: what the controls did. */
static void delta(const state *a, const state *neutral, double dv[3], double dw[3]) {
    for (int k = 0; k < 3; k++) {
        dv[k] = a->v[k] - neutral->v[k];
        dw[k] = a->w[k] - neutral->w[k];
    }
}

/* Stick back 20 degrees: the stabilizer's down-force grows by 250 N/degree, 5 kN, at
 * (-4.16, 0.2, 0): tau_z = -4.16 * -5000 = 20800 N m, nose up.  At neutral the tail's 5 kN
 * does not balance the wings' 20 kN at x = -1.56 (tau_z = -10400: the nose drops); full stick
 * back more than makes up for it, so the pitch rate is positive, not merely larger. */
static void test_stick_back_raises_the_nose(void **st) {
    (void)st;
    state n = drive(NULL, NULL, NULL), s = drive("stick.rot=0,0,20", NULL, NULL);
    double dv[3], dw[3];
    delta(&s, &n, dv, dw);
    near(n.w[2], -10400 / IZZ * DT, 1e-15, "neutral pitch rate (nose down)");
    near(dw[2], 20800 / IZZ * DT, 1e-15, "pitch rate change");
    assert_true(s.w[2] > 0);
    near(s.w[2], 10400 / IZZ * DT, 1e-15, "pitch rate");
    near(dv[1], -5000 / MASS * DT, 1e-15, "the tail's extra 5 kN pushes down");
    near(dw[0], 0, 1e-15, "no roll");
    near(dw[1], 0, 1e-15, "no yaw");
    /* stick forward: the tail's down-force goes to zero, the nose drops faster */
    s = drive("stick.rot=0,0,-20", NULL, NULL);
    delta(&s, &n, dv, dw);
    near(dw[2], -20800 / IZZ * DT, 1e-15, "stick forward");
    /* half way back: trimmed (the tail's 7.5 kN balances the wings) */
    s = drive("stick.rot=0,0,10", NULL, NULL);
    near(s.w[2], 0, 1e-15, "trimmed at 10 degrees back");
}

/* Stick right 20 degrees: 500 N/degree, +10 kN of lift on the left aileron (z = -4) and -10 kN
 * on the right (z = 4): tau = (80000, 0, 0) N m, rolling right (the right wing down), and
 * through the x-y product a little yaw.  The lift changes cancel: no climb. */
static void test_stick_right_rolls_right(void **st) {
    (void)st;
    state n = drive(NULL, NULL, NULL), s = drive("stick.rot=20,0,0", NULL, NULL);
    double dv[3], dw[3];
    delta(&s, &n, dv, dw);
    assert_true(s.w[0] > 0);
    near(dw[0], IYY / DET * 80000 * DT, 1e-12, "roll rate");
    near(dw[1], -IXY / DET * 80000 * DT, 1e-12, "the yaw the product of inertia couples in");
    near(dw[2], 0, 1e-15, "no pitch");
    near(dv[1], 0, 1e-12, "the lift changes cancel");
    /* stick left: the mirror image */
    s = drive("stick.rot=-20,0,0", NULL, NULL);
    delta(&s, &n, dv, dw);
    near(dw[0], -IYY / DET * 80000 * DT, 1e-12, "stick left");
    assert_true(s.w[0] < 0);
}

/* Pedals 20 degrees (left pedal, nose left): the rudder's side force, 250 N/degree, 5 kN along
 * +Z at (-4.56, 1.85, 0): tau = (1.85 * 5000, 4.56 * 5000, 0) = (9250, 22800, 0): yaw left, and
 * the fin above the centre of mass rolls it a little too. */
static void test_pedals_yaw(void **st) {
    (void)st;
    state n = drive(NULL, NULL, NULL), s = drive("pedals.rot=0,20,0", NULL, NULL);
    double dv[3], dw[3];
    delta(&s, &n, dv, dw);
    assert_true(s.w[1] > 0);
    near(dw[1], (-IXY * 9250 + IXX * 22800) / DET * DT, 1e-12, "yaw rate");
    near(dw[0], (IYY * 9250 - IXY * 22800) / DET * DT, 1e-12, "roll from the fin");
    near(dv[2], 5000 / MASS * DT, 1e-15, "side force");
    /* the other pedal */
    s = drive("pedals.rot=0,-20,0", NULL, NULL);
    delta(&s, &n, dv, dw);
    near(dw[1], -(-IXY * 9250 + IXX * 22800) / DET * DT, 1e-12, "right pedal");
    near(dv[2], -5000 / MASS * DT, 1e-15, "side force the other way");
}

/* Throttle: 800 kN/m along each engine's +X, the lever's 0.1 m giving 80 kN each: the jet
 * accelerates at 160000 / 16000 = 10 m/s^2; half throttle, 5 m/s^2.  The thrust acts 0.15 m
 * below the centre of mass and (moved aft by the throttle to -5.66 m) raises the nose by
 * tau_z = 0.15 * 160000 = 24000 N m. */
static void test_throttle_accelerates(void **st) {
    (void)st;
    state n = drive(NULL, NULL, NULL), s = drive("throttle.trans=0.1,0,0", NULL, NULL);
    double dv[3], dw[3];
    delta(&s, &n, dv, dw);
    near(n.v[0], 150, 0, "idle engines: no thrust");
    near(dv[0], 160000 / MASS * DT, 1e-12, "full throttle: thrust / m");
    near(dw[2], 24000 / IZZ * DT, 1e-15, "the thrust line below the centre of mass");
    near(dw[1], 0, 1e-15, "the engines balance in yaw");
    s = drive("throttle.trans=0.05,0,0", NULL, NULL);
    delta(&s, &n, dv, dw);
    near(dv[0], 80000 / MASS * DT, 1e-12, "half throttle");
    /* everything at once: the changes add */
    s = drive("throttle.trans=0.1,0,0", "stick.rot=0,0,20", "pedals.rot=0,20,0");
    delta(&s, &n, dv, dw);
    near(dv[0], 160000 / MASS * DT, 1e-12, "thrust");
    near(dw[2], (24000 + 20800) / IZZ * DT, 1e-12, "thrust and stick");
    near(dv[2], 5000 / MASS * DT, 1e-15, "rudder");
}

/* A schedule: stick back at 0.03 s, released at 0.06 s.  Until 0.03 s the drive is the neutral
 * one row for row; the step from 0.03 s on turns the nose up; from 0.06 s the stick is neutral
 * again, so the pitch rate changes by the neutral amount per step. */
static void test_schedule(void **st) {
    (void)st;
    const char *base[] = {"sim",          "examples/jet.off",
                          "--gravity",    "0",
                          "--integrator", "semi-implicit",
                          "--dt",         "0.01",
                          "--duration",   "0.1",
                          "--every",      "1"};
    const char *argv[24];
    memcpy(argv, base, sizeof base);
    argv[12] = NULL;
    char *neutral, *out, *err;
    assert_int_equal(tcli_run(NULL, &neutral, &err, argv), 0);
    free(err);
    argv[12] = "--control";
    argv[13] = "stick.rot=0,0,0@0.06"; /* given first, applied second */
    argv[14] = "--control";
    argv[15] = "stick.rot=0,0,20@0.03";
    argv[16] = NULL;
    assert_int_equal(tcli_run(NULL, &out, &err, argv), 0);
    assert_string_equal(err, "");
    static const char *const same[] = {"0", "0.01", "0.02", "0.03"};
    for (size_t i = 0; i < 4; i++) {
        const char *a = row(neutral, same[i]), *b = row(out, same[i]);
        size_t la = strcspn(a, "\n"), lb = strcspn(b, "\n");
        if (la != lb || memcmp(a, b, la) != 0) fail_msg("t=%s differs before the stick moved", same[i]);
    }
    state s3, s4, s6, s7, n3, n4;
    parse_row(row(out, "0.03"), &s3);
    parse_row(row(out, "0.04"), &s4);
    parse_row(row(out, "0.06"), &s6);
    parse_row(row(out, "0.07"), &s7);
    parse_row(row(neutral, "0.03"), &n3);
    parse_row(row(neutral, "0.04"), &n4);
    /* the step from 0.03 s: the pitch rate grows by 10400 / Izz dt where neutral loses as much */
    near(s4.w[2] - s3.w[2], 10400 / IZZ * DT, 1e-9, "stick back from 0.03 s");
    near(n4.w[2] - n3.w[2], -10400 / IZZ * DT, 1e-9, "neutral meanwhile");
    near(s7.w[2] - s6.w[2], -10400 / IZZ * DT, 1e-9, "released at 0.06 s");
    free(neutral);
    free(out);
    free(err);
}

int main(int argc, char **argv) {
    (void)argc;
    tcli_init(argv[0], "offc-drive");
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_stick_back_raises_the_nose),
        cmocka_unit_test(test_stick_right_rolls_right),
        cmocka_unit_test(test_pedals_yaw),
        cmocka_unit_test(test_throttle_accelerates),
        cmocka_unit_test(test_schedule),
    };
    return cmocka_run_group_tests_name("drive", tests, NULL, NULL);
}
