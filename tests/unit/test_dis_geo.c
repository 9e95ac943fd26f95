/* test_dis_geo.c - the DIS frames: geodetic <-> geocentric and the local world frame against
 * published test vectors, the world frame against PROJ's own topocentric conversion, and DIS's
 * Euler angles against cases worked out by hand. */
#include <math.h>
#include <proj.h>

#include "testutil.h"

#include "npsoff/dis.h"
#include "npsoff/runtime.h"

static const double PI = 3.14159265358979323846;

static npsoff_dis_frame *frame_at(double lat, double lon, double alt) {
    npsoff_dis_geodetic o = {lat, lon, alt};
    npsoff_dis_frame *f = NULL;
    char msg[256];
    assert_int_equal(npsoff_dis_frame_create(&o, &f, msg, sizeof msg), NPSOFF_OK);
    assert_non_null(f);
    return f;
}

static double dms(double d, double m, double s) { return d + m / 60 + s / 3600; }

#define assert_near(a, b, tol)                                                                               \
    do {                                                                                                     \
        double a_ = (a), b_ = (b);                                                                           \
        if (!(fabs(a_ - b_) <= (tol)))                                                                       \
            fail_msg("%s = %.12g, expected %.12g within %g", #a, a_, b_, (double)(tol));                     \
    } while (0)

/* IOGP Publication 373-7-2, Geomatics Guidance Note 7 part 2 (Coordinate Conversions and
 * Transformations including Formulas), the worked example of EPSG method 9602
 * (geographic/geocentric conversions), WGS 84: 53 deg 48' 33.820" N, 2 deg 07' 46.380" E,
 * ellipsoidal height 73.000 m is X = 3771793.968, Y = 140253.342, Z = 5124304.349 m. */
static void test_iogp_geocentric(void **state) {
    (void)state;
    npsoff_dis_frame *f = frame_at(0, 0, 0);
    npsoff_dis_geodetic g = {dms(53, 48, 33.820), dms(2, 7, 46.380), 73.0};
    double x[3];
    assert_int_equal(npsoff_dis_geodetic_to_geocentric(f, &g, x), NPSOFF_OK);
    assert_near(x[0], 3771793.968, 0.001);
    assert_near(x[1], 140253.342, 0.001);
    assert_near(x[2], 5124304.349, 0.001);
    npsoff_dis_geodetic back;
    double published[3] = {3771793.968, 140253.342, 5124304.349};
    assert_int_equal(npsoff_dis_geocentric_to_geodetic(f, published, &back), NPSOFF_OK);
    /* 0.0005" of arc is 1.5 cm; the example's coordinates are given to the millimetre. */
    assert_near(back.latitude, g.latitude, 0.0005 / 3600);
    assert_near(back.longitude, g.longitude, 0.0005 / 3600);
    assert_near(back.altitude, 73.0, 0.001);
    npsoff_dis_frame_destroy(f);
}

/* WGS-84's defining constants (NIMA TR8350.2, Table 3.1): a = 6378137 m, 1/f = 298.257223563,
 * so the equator at the prime meridian is (a, 0, 0) and the north pole (0, 0, a (1 - f)). */
static void test_wgs84_definition(void **state) {
    (void)state;
    npsoff_dis_frame *f = frame_at(0, 0, 0);
    const double a = 6378137.0, b = a * (1 - 1 / 298.257223563);
    double x[3];
    npsoff_dis_geodetic g = {0, 0, 0};
    assert_int_equal(npsoff_dis_geodetic_to_geocentric(f, &g, x), NPSOFF_OK);
    assert_near(x[0], a, 1e-6);
    assert_near(x[1], 0, 1e-6);
    assert_near(x[2], 0, 1e-6);
    g = (npsoff_dis_geodetic){90, 0, 0};
    assert_int_equal(npsoff_dis_geodetic_to_geocentric(f, &g, x), NPSOFF_OK);
    assert_near(x[0], 0, 1e-6);
    assert_near(x[2], b, 1e-6);
    g = (npsoff_dis_geodetic){0, 90, 100};
    assert_int_equal(npsoff_dis_geodetic_to_geocentric(f, &g, x), NPSOFF_OK);
    assert_near(x[1], a + 100, 1e-6);
    /* The world frame at (0, 0, 0): north is +Z, up is +X, east is +Y. */
    double w[3] = {1, 2, 3}, e[3];
    npsoff_dis_world_to_geocentric(f, w, e);
    assert_near(e[0], a + 2, 1e-6);
    assert_near(e[1], 3, 1e-9);
    assert_near(e[2], 1, 1e-9);
    npsoff_dis_frame_destroy(f);
}

/* IOGP 373-7-2, the worked example of EPSG methods 9836 and 9837 (geocentric/topocentric and
 * geographic/topocentric conversions), WGS 84: the topocentric origin 55 deg N, 5 deg E, 200 m is
 * X0 = 3652755.3058, Y0 = 319574.6799, Z0 = 5201547.3536 m, and the point X = 3771793.968,
 * Y = 140253.342, Z = 5124304.349 m is E = -189013.869, N = -128642.040, U = -4220.171 m. */
static void test_iogp_topocentric(void **state) {
    (void)state;
    npsoff_dis_frame *f = frame_at(55, 5, 200);
    double zero[3] = {0, 0, 0}, o[3];
    npsoff_dis_world_to_geocentric(f, zero, o);
    assert_near(o[0], 3652755.3058, 0.0001);
    assert_near(o[1], 319574.6799, 0.0001);
    assert_near(o[2], 5201547.3536, 0.0001);
    double p[3] = {3771793.968, 140253.342, 5124304.349}, w[3];
    npsoff_dis_geocentric_to_world(f, p, w);
    /* world X north, Y up, Z east */
    assert_near(w[0], -128642.040, 0.001);
    assert_near(w[1], -4220.171, 0.001);
    assert_near(w[2], -189013.869, 0.001);
    double back[3];
    npsoff_dis_world_to_geocentric(f, w, back);
    for (int k = 0; k < 3; k++)
        assert_near(back[k], p[k], 1e-6);
    npsoff_dis_frame_destroy(f);
}

/* The world frame is the transform PROJ's own topocentric conversion applies, at any origin:
 * 500 points, each within 1 um of PROJ's answer. */
static void test_against_proj_topocentric(void **state) {
    (void)state;
    PJ_CONTEXT *ctx = proj_context_create();
    proj_log_level(ctx, PJ_LOG_NONE);
    unsigned seed = 12345;
    for (int o = 0; o < 10; o++) {
        seed = seed * 1103515245u + 12345u;
        double lat = (double)(seed % 17900) / 100.0 - 89.5;
        seed = seed * 1103515245u + 12345u;
        double lon = (double)(seed % 36000) / 100.0 - 180.0;
        double alt = (double)(seed % 3000) - 500.0;
        char def[256];
        snprintf(def, sizeof def, "+proj=topocentric +ellps=WGS84 +lat_0=%.17g +lon_0=%.17g +h_0=%.17g", lat,
                 lon, alt);
        PJ *topo = proj_create(ctx, def);
        assert_non_null(topo);
        npsoff_dis_frame *f = frame_at(lat, lon, alt);
        double origin[3], zero[3] = {0, 0, 0};
        npsoff_dis_world_to_geocentric(f, zero, origin);
        for (int i = 0; i < 50; i++) {
            double p[3];
            for (int k = 0; k < 3; k++) {
                seed = seed * 1103515245u + 12345u;
                p[k] = origin[k] + ((double)(seed % 2000001) - 1000000.0) * 0.37;
            }
            PJ_COORD c = proj_trans(topo, PJ_FWD, proj_coord(p[0], p[1], p[2], 0));
            double w[3];
            npsoff_dis_geocentric_to_world(f, p, w);
            assert_near(w[0], c.enu.n, 1e-6);
            assert_near(w[1], c.enu.u, 1e-6);
            assert_near(w[2], c.enu.e, 1e-6);
        }
        proj_destroy(topo);
        npsoff_dis_frame_destroy(f);
    }
    proj_context_destroy(ctx);
}

static void quat_of(double roll, double yaw, double pitch, double q[4]) {
    double e[3] = {roll, yaw, pitch};
    npsoff_quat_from_euler(e, q);
}

/* Worked by hand: at latitude 0, longitude 0 the local north is geocentric +Z, east +Y and
 * down -X.  A level entity heading east has its body x (forward) along +Y, y (right) along -Z
 * (south) and z (down) along -X: R = Rz(psi) Ry(theta) Rx(phi) with psi = 90 deg, theta = 0,
 * phi = -90 deg.  Heading north, its nose is along +Z: theta = -90 deg (gimbal lock, where phi
 * is reported as 0 and psi = 0). */
static void test_euler_worked_cases(void **state) {
    (void)state;
    npsoff_dis_frame *f = frame_at(0, 0, 0);
    double q[4], r[9], e[3];
    quat_of(0, -PI / 2, 0, q); /* object X (north at yaw 0) turned to east: yaw -90 deg */
    npsoff_dis_quat_to_geocentric(f, q, r);
    npsoff_dis_matrix_to_euler(r, e);
    assert_near(e[0], PI / 2, 1e-12);
    assert_near(e[1], 0, 1e-12);
    assert_near(e[2], -PI / 2, 1e-12);
    quat_of(0, 0, 0, q);
    npsoff_dis_quat_to_geocentric(f, q, r);
    npsoff_dis_matrix_to_euler(r, e);
    assert_near(e[0], 0, 1e-12);
    assert_near(e[1], -PI / 2, 1e-12);
    assert_near(e[2], 0, 1e-12);
    /* Heading, pitch and roll read off the local frame: east, level. */
    double ecef[3], zero[3] = {0, 0, 0}, hpr[3];
    npsoff_dis_world_to_geocentric(f, zero, ecef);
    quat_of(0.1, -PI / 2, 0.2, q); /* roll 0.1 rad (right wing down), nose up 0.2 rad */
    npsoff_dis_quat_to_geocentric(f, q, r);
    npsoff_dis_heading_pitch_roll(f, ecef, r, hpr);
    assert_near(hpr[0], PI / 2, 1e-12);
    assert_near(hpr[1], 0.2, 1e-12);
    assert_near(hpr[2], 0.1, 1e-12);
    npsoff_dis_frame_destroy(f);

    /* At the north pole (longitude 0), north is -X: heading north level is psi = 180 deg,
     * theta = 0, and the body's z (down) is -Z, so phi = 180 deg. */
    f = frame_at(90, 0, 0);
    quat_of(0, 0, 0, q);
    npsoff_dis_quat_to_geocentric(f, q, r);
    npsoff_dis_matrix_to_euler(r, e);
    assert_near(e[0], PI, 1e-9);
    assert_near(e[1], 0, 1e-9);
    assert_near(e[2], PI, 1e-9);
    npsoff_dis_frame_destroy(f);
}

/* Orientations survive the trip object -> DIS Euler angles -> object at any origin. */
static void test_orientation_round_trip(void **state) {
    (void)state;
    unsigned seed = 99;
    for (int o = 0; o < 20; o++) {
        seed = seed * 1103515245u + 12345u;
        npsoff_dis_frame *f =
            frame_at((double)(seed % 1790) / 10 - 89.5, (double)(seed % 3600) / 10 - 180, 10);
        for (int i = 0; i < 100; i++) {
            double ang[3];
            for (int k = 0; k < 3; k++) {
                seed = seed * 1103515245u + 12345u;
                ang[k] = ((double)(seed % 100000) / 100000.0 * 2 - 1) * PI;
            }
            ang[2] *= 0.49; /* pitch within (-pi/2, pi/2) */
            double q[4], r[9], e[3], r2[9], q2[4];
            quat_of(ang[0], ang[1], ang[2], q);
            npsoff_dis_quat_to_geocentric(f, q, r);
            npsoff_dis_matrix_to_euler(r, e);
            npsoff_dis_euler_to_matrix(e, r2);
            for (int k = 0; k < 9; k++)
                assert_near(r2[k], r[k], 1e-12);
            npsoff_dis_geocentric_to_quat(f, r2, q2);
            double dot = fabs(q[0] * q2[0] + q[1] * q2[1] + q[2] * q2[2] + q[3] * q2[3]);
            assert_near(dot, 1, 1e-12);
            assert_near(npsoff_dis_rotation_angle(r, r2), 0, 1e-6);
        }
        npsoff_dis_frame_destroy(f);
    }
}

static void test_vectors_and_body(void **state) {
    (void)state;
    npsoff_dis_frame *f = frame_at(0, 90, 0);
    /* At longitude 90 east is -X. */
    double east[3] = {0, 0, 10}, e[3], w[3];
    npsoff_dis_world_vector_to_geocentric(f, east, e);
    assert_near(e[0], -10, 1e-12);
    assert_near(e[1], 0, 1e-12);
    npsoff_dis_geocentric_vector_to_world(f, e, w);
    assert_near(w[2], 10, 1e-12);
    /* Object (X forward, Y up, Z starboard) is body (x forward, y right, z down). */
    double o[3] = {1, 2, 3}, b[3], o2[3];
    npsoff_dis_object_to_body(o, b);
    assert_true(b[0] == 1 && b[1] == 3 && b[2] == -2);
    npsoff_dis_body_to_object(b, o2);
    assert_true(o2[0] == 1 && o2[1] == 2 && o2[2] == 3);
    npsoff_dis_frame_destroy(f);
}

static void test_bad_origins(void **state) {
    (void)state;
    npsoff_dis_frame *f = (npsoff_dis_frame *)1;
    char msg[128] = "";
    npsoff_dis_geodetic bad[] = {{91, 0, 0}, {0, 361, 0}, {NAN, 0, 0}, {0, 0, INFINITY}, {-90.5, 0, 0}};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        assert_int_equal(npsoff_dis_frame_create(&bad[i], &f, msg, sizeof msg), NPSOFF_ERR_ARGUMENT);
        assert_null(f);
        assert_non_null(strstr(msg, "latitude"));
    }
    f = frame_at(0, 0, 0);
    double nan3[3] = {NAN, 0, 0};
    npsoff_dis_geodetic g;
    assert_int_equal(npsoff_dis_geocentric_to_geodetic(f, nan3, &g), NPSOFF_ERR_ARGUMENT);
    npsoff_dis_frame_destroy(f);
    npsoff_dis_frame_destroy(NULL);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_iogp_geocentric),    cmocka_unit_test(test_wgs84_definition),
        cmocka_unit_test(test_iogp_topocentric),   cmocka_unit_test(test_against_proj_topocentric),
        cmocka_unit_test(test_euler_worked_cases), cmocka_unit_test(test_orientation_round_trip),
        cmocka_unit_test(test_vectors_and_body),   cmocka_unit_test(test_bad_origins),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
