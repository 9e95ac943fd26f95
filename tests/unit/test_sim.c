/* test_sim.c - `offc sim`, run as a user runs it: the CSV header and row counts, free fall
 * against the closed form for each integrator, JSON carrying the same numbers as CSV, --set on
 * the jet's forces (F/m), --gravity replacing a file's gravity, .offb input printing exactly
 * what its text prints, frozen objects, every usage error with its exact message, and runs
 * stopped by SIGTERM and SIGINT (exit 143 and 130, the output whole up to the step). */
#define _GNU_SOURCE
#include "testutil.h"
#include "testcli.h"

#include <math.h>
#include <time.h>

/* A 1 kg body with no forces and no geometry: only what the runtime does moves it. */
static const char box_off[] =
    "/* box.off - a 1 kg body with no forces. */\n"
    "defunits dimension meters force newtons mass kilograms angle degrees time seconds defend\n"
    "defphysics\n"
    "    mass_amount 1.0\n"
    "    inertia 1.0 1.0 1.0 0.0 0.0 0.0\n"
    "defend\n";

/* The same body under its own, weak gravity of 1 m/s^2. */
static const char fall_off[] =
    "defunits dimension meters force newtons mass kilograms angle degrees time seconds defend\n"
    "defphysics\n"
    "    mass_amount 1.0\n"
    "    inertia 1.0 1.0 1.0 0.0 0.0 0.0\n"
    "defend\n"
    "defglobalforce gravity\n"
    "    force_type gravity\n"
    "    force_direction 0.0 -1.0 0.0\n"
    "    acceleration 1.0\n"
    "defend\n";

/* A light body with a force through its centre of mass, idle until --set wakes it up. */
static const char kick_off[] =
    "defunits dimension meters force newtons mass kilograms angle degrees time seconds defend\n"
    "defphysics\n"
    "    mass_amount 0.001\n"
    "    inertia 1.0 1.0 1.0 0.0 0.0 0.0\n"
    "defend\n"
    "defforce kick\n"
    "    force_origin 0.0 0.0 0.0\n"
    "    force_direction 1.0 0.0 0.0\n"
    "    force_magnitude 0.0\n"
    "defend\n";

static const char csv_header[] =
    "t,object,x,y,z,roll_deg,yaw_deg,pitch_deg,vx_world,vy_world,vz_world,wx_object,wy_object,wz_object\n";

static const char more_info[] = "Try 'offc sim --help' for more information.\n";

/* ---- helpers ---- */

/* Runs offc, which must exit with `want` and print nothing on stderr unless allowed; returns
 * stdout (malloc'd). */
static char *sim_ok(int want, const char *const *argv) {
    char *out, *err;
    int rc = tcli_run(NULL, &out, &err, argv);
    if (rc != want || (want == 0 && err[0]))
        fail_msg("offc sim: exit %d (expected %d); stderr:\n%s", rc, want, err);
    free(err);
    return out;
}
#define SIM(...) sim_ok(0, (const char *const[]){"sim", __VA_ARGS__, NULL})

static size_t count_lines(const char *s) {
    size_t n = 0;
    for (; *s; s++)
        n += *s == '\n';
    return n;
}

static size_t count_text(const char *s, const char *what) {
    size_t n = 0;
    for (const char *p = s; (p = strstr(p, what)) != NULL; p += strlen(what))
        n++;
    return n;
}

/* The row of the CSV whose first two fields are t and object ("1,box"), or a failure. */
static const char *row(const char *csv, const char *t_object) {
    char want[128];
    snprintf(want, sizeof want, "\n%s,", t_object);
    const char *p = strstr(csv, want);
    if (!p) fail_msg("no row '%s' in:\n%s", t_object, csv);
    return p + 1;
}

/* Field k (0 = t) of a CSV row, as a number. */
static double field(const char *line, int k) {
    for (int i = 0; i < k; i++) {
        line = strchr(line, ',');
        assert_non_null(line);
        line++;
    }
    char *end;
    double v = strtod(line, &end);
    assert_true(end != line && (*end == ',' || *end == '\n'));
    return v;
}

/* Field k of a CSV row, as its text. */
static void field_text(const char *line, int k, char *buf, size_t n) {
    for (int i = 0; i < k; i++) {
        line = strchr(line, ',');
        assert_non_null(line);
        line++;
    }
    size_t len = strcspn(line, ",\n");
    assert_true(len < n);
    memcpy(buf, line, len);
    buf[len] = '\0';
}

static void expect_near(double got, double want, double tol, const char *what) {
    if (!(fabs(got - want) <= tol)) fail_msg("%s: %.17g, expected %.17g (within %g)", what, got, want, tol);
}

/* ---- CSV ---- */

/* Free fall from rest under --gravity 9.8: RK4 is exact for constant acceleration. */
static void test_csv_free_fall(void **state) {
    (void)state;
    const char *box = tcli_spit("box.off", box_off);
    char *csv = SIM(box, "--gravity", "9.8", "--duration", "2", "--dt", "0.01", "--every", "10");
    assert_memory_equal(csv, csv_header, strlen(csv_header));
    /* 200 steps, a sample every 10 and at 0: 21 rows after the header. */
    assert_int_equal(count_lines(csv), 22);
    assert_non_null(strstr(csv, "\n0,box,0,0,0,0,0,0,0,0,0,0,0,0\n"));
    const char *r = row(csv, "1,box");
    expect_near(field(r, 3), -4.9, 1e-9, "y at t=1");
    expect_near(field(r, 9), -9.8, 1e-9, "vy at t=1");
    for (int k = 2; k <= 13; k++)
        if (k != 3 && k != 9) expect_near(field(r, k), 0, 0, "x, z, angles, vx, vz, w at t=1");
    r = row(csv, "2,box");
    expect_near(field(r, 3), -19.6, 1e-9, "y at t=2");
    /* the last row ends the output */
    assert_int_equal(strlen(r) - strcspn(r, "\n"), 1);
    free(csv);
}

/* The defaults: 10 s at 0.01 s, a sample every 10 steps; no gravity unless a file has it. */
static void test_csv_defaults_and_counts(void **state) {
    (void)state;
    const char *box = tcli_spit("box.off", box_off);
    char *csv = SIM(box);
    assert_int_equal(count_lines(csv), 1 + 101);
    assert_non_null(strstr(csv, "\n10,box,0,0,0,0,0,0,0,0,0,0,0,0\n"));
    assert_non_null(strstr(csv, "\n0.1,box,")); /* sample 1 is at step 10 */
    free(csv);

    /* 10 steps, every 3: steps 0, 3, 6, 9 and the last, 10; times are k dt in decimal */
    csv = SIM(box, "--duration", "1", "--dt", "0.1", "--every", "3");
    assert_string_equal(csv, "t,object,x,y,z,roll_deg,yaw_deg,pitch_deg,vx_world,vy_world,vz_world,"
                             "wx_object,wy_object,wz_object\n"
                             "0,box,0,0,0,0,0,0,0,0,0,0,0,0\n"
                             "0.3,box,0,0,0,0,0,0,0,0,0,0,0,0\n"
                             "0.6,box,0,0,0,0,0,0,0,0,0,0,0,0\n"
                             "0.9,box,0,0,0,0,0,0,0,0,0,0,0,0\n"
                             "1,box,0,0,0,0,0,0,0,0,0,0,0,0\n");
    free(csv);

    /* a duration that is not a whole number of steps is rounded up, 1 / 0.3 to 4 steps, and a
     * warning says where the run ends */
    char *err;
    assert_int_equal(TCLI_RUN(NULL, &csv, &err, "sim", box, "--duration", "1", "--dt", "0.3", "--every", "1"),
                     0);
    assert_string_equal(err,
                        "offc: warning: the duration, 1 s, is not a whole number of steps of 0.3 s: the run "
                        "takes 4 steps and ends at t=1.2 s\n");
    assert_int_equal(count_lines(csv), 1 + 5);
    assert_non_null(strstr(csv, "\n0.9,box,0,0,0,0,0,0,0,0,0,0,0,0\n1.2,box,"));
    free(csv), free(err);
    /* --every larger than the run: the first and the last step only */
    csv = SIM(box, "--duration", "1", "--every", "100000");
    assert_int_equal(count_lines(csv), 1 + 2);
    assert_non_null(strstr(csv, "\n1,box,"));
    free(csv);
}

/* Each integrator, by the closed form of its own update under constant acceleration a:
 * rk4 y = a t^2 / 2; semi-implicit y = a (t^2 + t dt) / 2; the paper's y = a (t^2 / 2 + t dt). */
static void test_integrators(void **state) {
    (void)state;
    const char *box = tcli_spit("box.off", box_off);
    static const struct {
        const char *name;
        double y1;
    } cases[] = {{"rk4", -4.9}, {"semi-implicit", -9.8 * 0.505}, {"paper", -9.8 * 0.51}};
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
        char *csv = SIM(box, "--gravity=9.8", "--duration=1", "--integrator", cases[i].name);
        expect_near(field(row(csv, "1,box"), 3), cases[i].y1, 1e-9, cases[i].name);
        expect_near(field(row(csv, "1,box"), 9), -9.8, 1e-9, cases[i].name);
        free(csv);
    }
}

/* The frames: yawed 90 degrees (nose left, to -Z) and flying 1 m/s along its nose while it
 * rolls at 10 degrees/s, the object's world velocity is along -Z and its angular velocity
 * is given about its own X. */
static void test_frames(void **state) {
    (void)state;
    const char *turned =
        tcli_spit("turned.off",
                  "defunits dimension meters force newtons mass kilograms angle degrees time seconds defend\n"
                  "defphysics\n"
                  "    orientation 0.0 90.0 0.0\n"
                  "    linear 1.0 0.0 0.0\n"
                  "    angular 10.0 0.0 0.0\n"
                  "    mass_amount 1.0\n"
                  "    inertia 1.0 1.0 1.0 0.0 0.0 0.0\n"
                  "defend\n");
    char *csv = SIM(turned, "--duration", "1", "--every", "100");
    const char *r = row(csv, "0,turned");
    expect_near(field(r, 5), 0, 1e-12, "roll at 0");
    expect_near(field(r, 6), 90, 1e-12, "yaw in degrees");
    expect_near(field(r, 8), 0, 1e-12, "vx_world");
    expect_near(field(r, 10), -1, 1e-12, "vz_world");
    expect_near(field(r, 11), 10 * M_PI / 180, 1e-12, "wx_object in rad/s");
    expect_near(field(r, 12), 0, 1e-12, "wy_object");
    expect_near(field(r, 13), 0, 1e-12, "wz_object");
    /* a second on, it has rolled 10 degrees about its nose and flown 1 m along -Z */
    r = row(csv, "1,turned");
    expect_near(field(r, 5), 10, 1e-9, "roll at 1");
    expect_near(field(r, 6), 90, 1e-9, "yaw at 1");
    expect_near(field(r, 4), -1, 1e-9, "z at 1");
    expect_near(field(r, 11), 10 * M_PI / 180, 1e-12, "wx_object at 1");
    free(csv);
}

/* ---- JSON ---- */

/* The JSON document carries exactly the CSV's numbers: every CSV row appears in it, spelt the
 * same, as one sample. */
static void test_json_matches_csv(void **state) {
    (void)state;
    const char *box = tcli_spit("box.off", box_off);
    char *csv = SIM(box, "--gravity", "9.8", "--duration", "2", "--every", "25");
    char *json = SIM(box, "--gravity", "9.8", "--duration", "2", "--every", "25", "--format", "json");
    static const char head[] =
        "{\"integrator\":\"rk4\",\"dt\":0.01,\"duration\":2,\"steps\":200,\"every\":25,\"gravity\":9.8,\n"
        "\"units\":{\"t\":\"s\",\"position\":\"m\",\"orientation_deg\":\"deg\",\"velocity_world\":\"m/s\","
        "\"angular_velocity_object\":\"rad/s\"},\n"
        "\"objects\":[{\"name\":\"box\",\"source\":\"";
    assert_memory_equal(json, head, strlen(head));
    assert_non_null(strstr(json, "/box.off\",\"mass\":1,\"forces\":[]}],\n"
                                 "\"global_forces\":[{\"name\":\"gravity\",\"type\":\"gravity\","
                                 "\"acceleration\":9.8,\"direction\":[0,-1,0],\"asleep\":false}],\n"
                                 "\"samples\":[\n{\"t\":0,\"object\":\"box\",\"position\":[0,0,0],"));
    size_t n = strlen(json);
    assert_true(n > 16);
    assert_string_equal(json + n - 16, "],\n\"frozen\":[]}\n");
    assert_int_equal(count_text(json, "\n{\"t\":"), 9);
    assert_int_equal(count_lines(csv), 1 + 9);

    for (const char *line = strchr(csv, '\n') + 1; *line; line = strchr(line, '\n') + 1) {
        char f[14][40], want[700];
        for (int k = 0; k < 14; k++)
            field_text(line, k, f[k], sizeof f[k]);
        snprintf(want, sizeof want,
                 "{\"t\":%s,\"object\":\"%s\",\"position\":[%s,%s,%s],\"orientation_deg\":[%s,%s,%s],"
                 "\"velocity_world\":[%s,%s,%s],\"angular_velocity_object\":[%s,%s,%s]}",
                 f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7], f[8], f[9], f[10], f[11], f[12], f[13]);
        if (!strstr(json, want)) fail_msg("the JSON has no sample\n%s\n%s", want, json);
    }
    /* and the number at t=1 reads back as the free-fall value */
    const char *s = strstr(json, "{\"t\":1,\"object\":\"box\",\"position\":[0,");
    assert_non_null(s);
    expect_near(strtod(s + strlen("{\"t\":1,\"object\":\"box\",\"position\":[0,"), NULL), -4.9, 1e-9,
                "JSON y");
    free(csv);
    free(json);
}

/* ---- forces ---- */

/* The jet with one engine's thrust turned through its centre of mass, and the other forces
 * asleep: it accelerates at F/m along the thrust, and does not turn. */
static void test_set_jet_thrust(void **state) {
    (void)state;
    char *out, *err, direction[128];
    double len = sqrt(5.41 * 5.41 + 0.15 * 0.15 + 0.55 * 0.55), a = 32000.0 / 16000.0;
    double u[3] = {5.41 / len, 0.15 / len, 0.55 / len};
    snprintf(direction, sizeof direction, "left_engine.direction=%.17g,%.17g,%.17g", u[0], u[1], u[2]);
    const char *const argv[] = {"sim",
                                "examples/jet.off",
                                "--gravity",
                                "0",
                                "--duration",
                                "1",
                                "--every",
                                "100",
                                "--set",
                                "left_engine.magnitude=32000",
                                "--set",
                                direction,
                                "--set",
                                "left_aileron.asleep=yes",
                                "--set",
                                "right_aileron.asleep=true",
                                "--set=stabilizer.asleep=yes",
                                "--set=right_engine.asleep=yes",
                                "--set=wing_lift.asleep=yes",
                                "--set=drag.asleep=yes",
                                NULL};
    int rc = tcli_run(NULL, &out, &err, argv);
    if (rc != 0) fail_msg("exit %d: %s", rc, err);
    assert_string_equal(err, "");
    const char *r = row(out, "1,jet");
    /* created at 150 m/s along +X: x = 150 t + a u t^2 / 2, v = 150 + a u t */
    expect_near(field(r, 2), 150 + a * u[0] / 2, 1e-9, "x");
    expect_near(field(r, 3), a * u[1] / 2, 1e-9, "y");
    expect_near(field(r, 4), a * u[2] / 2, 1e-9, "z");
    expect_near(field(r, 8), 150 + a * u[0], 1e-9, "vx");
    expect_near(field(r, 9), a * u[1], 1e-9, "vy");
    expect_near(field(r, 10), a * u[2], 1e-9, "vz");
    for (int k = 5; k <= 7; k++)
        expect_near(field(r, k), 0, 1e-9, "orientation");
    for (int k = 11; k <= 13; k++)
        expect_near(field(r, k), 0, 1e-9, "angular velocity");
    free(out);
    free(err);

    /* beyond its constraints, the force applies its limit and a warning says so */
    const char *const over[] = {
        "sim", "examples/jet.off", "--duration", "0.1", "--set", "left_engine.magnitude=100000", NULL};
    assert_int_equal(tcli_run(NULL, &out, &err, over), 0);
    assert_string_equal(err,
                        "offc: warning: --set 'left_engine.magnitude=100000': outside the force's magnitude "
                        "constraints 0 to 80000 N; it applies 80000 N\n");
    free(out);
    free(err);
}

/* Names: a force on no object gets a did-you-mean; OBJECT/FORCE picks one of two objects. */
static void test_set_names(void **state) {
    (void)state;
    char *out, *err;
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", "examples/jet.off", "--set", "left_engin.magnitude=1"),
                     2);
    assert_string_equal(out, "");
    char want[512];
    snprintf(want, sizeof want,
             "offc: --set 'left_engin.magnitude=1': no force 'left_engin'; did you mean "
             "'left_engine'?\n%s",
             more_info);
    assert_string_equal(err, want);
    free(out);
    free(err);

    assert_int_equal(
        TCLI_RUN(NULL, &out, &err, "sim", "examples/jet.off", "--set", "jte/left_engine.magnitude=1"), 2);
    snprintf(want, sizeof want,
             "offc: --set 'jte/left_engine.magnitude=1': no object 'jte'; did you mean "
             "'jet'?\n%s",
             more_info);
    assert_string_equal(err, want);
    free(out);
    free(err);

    assert_int_equal(
        TCLI_RUN(NULL, &out, &err, "sim", "examples/jet.off", "--set", "jet/rudderr.asleep=true"), 2);
    snprintf(want, sizeof want,
             "offc: --set 'jet/rudderr.asleep=true': no force on 'jet' named 'rudderr'; did "
             "you mean 'rudder'?\n%s",
             more_info);
    assert_string_equal(err, want);
    free(out);
    free(err);

    /* two jets: the second is jet#2, and a bare force name is ambiguous */
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", "examples/jet.off", "examples/jet.off", "--set",
                              "left_engine.magnitude=1"),
                     2);
    snprintf(want, sizeof want,
             "offc: --set 'left_engine.magnitude=1': 'jet' and 'jet#2' both have a force "
             "'left_engine'; name one as OBJECT/FORCE\n%s",
             more_info);
    assert_string_equal(err, want);
    free(out);
    free(err);

    /* with every other force asleep on both, only jet#2 has thrust: 16 kN on 16 t is 1 m/s^2
     * (two jets loaded at one place would collide: the test is of names, so no collisions) */
    double len = sqrt(5.41 * 5.41 + 0.15 * 0.15 + 0.55 * 0.55);
    char direction[128];
    snprintf(direction, sizeof direction, "jet#2/left_engine.direction=%.17g,%.17g,%.17g", 5.41 / len,
             0.15 / len, 0.55 / len);
    char *csv = SIM("examples/jet.off", "examples/jet.off", "--no-collisions", "--duration", "1", "--every",
                    "100", "--gravity", "0", "--set", "jet#2/left_engine.magnitude=16000", "--set", direction,
                    "--set", "jet/left_aileron.asleep=true", "--set", "jet/right_aileron.asleep=true",
                    "--set", "jet/stabilizer.asleep=true", "--set", "jet#2/left_aileron.asleep=true", "--set",
                    "jet#2/right_aileron.asleep=true", "--set", "jet#2/stabilizer.asleep=true", "--set",
                    "jet/left_engine.asleep=true", "--set", "jet/right_engine.asleep=true", "--set",
                    "jet#2/right_engine.asleep=true", "--set", "jet/wing_lift.asleep=true", "--set",
                    "jet#2/wing_lift.asleep=true", "--set", "jet/drag.asleep=true", "--set",
                    "jet#2/drag.asleep=true");
    const char *r1 = row(csv, "1,jet"), *r2 = row(csv, "1,jet#2");
    expect_near(field(r2, 8) - field(r1, 8), 5.41 / len, 1e-9, "jet#2 gains 1 m/s along the thrust");
    free(csv);
}

/* --gravity replaces the file's own gravity (it does not add to it); 0 removes it. */
static void test_gravity_replaces(void **state) {
    (void)state;
    const char *fall = tcli_spit("fall.off", fall_off);
    char *csv = SIM(fall, "--duration", "1");
    expect_near(field(row(csv, "1,fall"), 3), -0.5, 1e-9, "the file's 1 m/s^2");
    free(csv);
    csv = SIM(fall, "--duration", "1", "--gravity", "9.8");
    expect_near(field(row(csv, "1,fall"), 3), -4.9, 1e-9, "replaced by 9.8");
    free(csv);
    csv = SIM(fall, "--duration", "1", "--gravity", "0");
    assert_non_null(strstr(csv, "\n1,fall,0,0,0,0,0,0,0,0,0,0,0,0\n"));
    free(csv);
    char *json = SIM(fall, "--duration", "0.01", "--gravity", "0", "--format=json");
    assert_non_null(strstr(json, "\"gravity\":0,"));
    assert_non_null(strstr(json, "\n\"global_forces\":[],\n"));
    free(json);
    json = SIM(fall, "--duration", "0.01", "--format=json");
    assert_non_null(strstr(json, "\"gravity\":null,"));
    assert_non_null(
        strstr(json, "\n\"global_forces\":[{\"name\":\"gravity\",\"type\":\"gravity\",\"acceleration\":1,"
                     "\"direction\":[0,-1,0],\"asleep\":false}],\n"));
    free(json);
}

/* ---- binary input ---- */

/* An .offb prints byte for byte what its text prints, CSV and JSON. */
static void test_binary_input_same_output(void **state) {
    (void)state;
    const char *box = tcli_spit("box.off", box_off);
    const char *boxb = at("box.offb"), *jetb = at("jet.offb");
    char *out, *err;
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "convert", box, "-o", boxb), 0);
    free(out), free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "convert", "examples/jet.off", "-o", jetb), 0);
    free(out), free(err);
    static const char *const formats[] = {"--format=csv", "--format=json"};
    for (int i = 0; i < 2; i++) {
        char *a = SIM(box, "examples/jet.off", "--gravity", "9.8", "--duration", "3", formats[i], "--set",
                      "right_engine.magnitude=50000");
        char *b = SIM(boxb, jetb, "--gravity", "9.8", "--duration", "3", formats[i], "--set",
                      "right_engine.magnitude=50000");
        assert_true(strlen(a) > 1000);
        assert_string_equal(a, b);
        free(a);
        free(b);
    }
    /* a rejected binary is a [bad-binary] error, exit 1 */
    FILE *f = fopen(boxb, "r+b");
    assert_non_null(f);
    assert_int_equal(fseek(f, 40, SEEK_SET), 0);
    assert_int_equal(fputc(0x55, f), 0x55);
    assert_int_equal(fclose(f), 0);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", boxb), 1);
    assert_string_equal(out, "");
    assert_non_null(strstr(err, "[bad-binary]"));
    assert_memory_equal(err, boxb, strlen(boxb));
    free(out), free(err);
}

/* ---- failures ---- */

/* A file with errors: its diagnostics exactly as lint prints them, exit 1, nothing run. */
static void test_file_with_errors(void **state) {
    (void)state;
    const char *bad = tcli_spit("bad.off", "defmaterial defend\n");
    const char *box = tcli_spit("box.off", box_off);
    char *lint_out, *lint_err, *out, *err;
    assert_int_equal(TCLI_RUN(NULL, &lint_out, &lint_err, "lint", "--color=never", bad), 1);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", "--color=never", box, bad), 1);
    assert_string_equal(out, "");
    assert_non_null(strstr(lint_err, "error: 'defmaterial' needs a name [missing-name]"));
    /* lint's summary line is lint's own */
    static const char summary[] = "1 error, 1 warning in 1 file\n";
    size_t n = strlen(lint_err);
    assert_true(n > strlen(summary));
    assert_string_equal(lint_err + n - strlen(summary), summary);
    lint_err[n - strlen(summary)] = '\0';
    assert_string_equal(err, lint_err);
    free(lint_out), free(lint_err), free(out), free(err);
}

/* A state that overflows freezes the object: stderr says when, the exit status is 1, and it
 * is sampled as it stood. */
static void test_frozen_object(void **state) {
    (void)state;
    const char *kick = tcli_spit("kick.off", kick_off);
    char *out, *err;
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", kick, "--duration", "0.05", "--every", "1", "--set",
                              "kick.magnitude=1e308"),
                     1);
    /* 1e308 N on 1 g is an infinite acceleration: the first step freezes it at rest */
    assert_string_equal(err,
                        "offc: object 'kick' froze at t=0.01 s: its state became non-finite; it stays as it "
                        "was at t=0 s\n");
    assert_int_equal(count_lines(out), 1 + 6);
    assert_non_null(strstr(out, "\n0.05,kick,0,0,0,0,0,0,0,0,0,0,0,0\n"));
    free(out), free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", kick, "--duration", "0.05", "--format=json", "--set",
                              "kick.magnitude=1e308"),
                     1);
    assert_non_null(strstr(out, "],\n\"frozen\":[{\"object\":\"kick\",\"t\":0.01}]}\n"));
    free(out), free(err);
    /* asleep, the same force does nothing */
    char *csv = SIM(kick, "--duration", "0.05", "--set", "kick.magnitude=1e308", "--set", "kick.asleep=true");
    assert_non_null(strstr(csv, "\n0.05,kick,0,0,0,0,0,0,0,0,0,0,0,0\n"));
    free(csv);
    /* and a sane force moves it: 0.001 N on 1 g is 1 m/s^2 */
    csv = SIM(kick, "--duration", "1", "--set", "kick.magnitude=0.001");
    expect_near(field(row(csv, "1,kick"), 2), 0.5, 1e-9, "x");
    free(csv);
}

/* Every bad option value: exit 2, nothing on stdout, this exact message. */
static void test_usage_errors(void **state) {
    (void)state;
    const char *box = tcli_spit("box.off", box_off);
    static const struct {
        const char *args[4];
        const char *message; /* the first line; "Try..." follows */
    } cases[] = {
        {{"--dt", "-1"}, "offc: --dt takes a finite number of seconds > 0, not '-1'"},
        {{"--dt", "0"}, "offc: --dt takes a finite number of seconds > 0, not '0'"},
        {{"--dt=nan"}, "offc: --dt takes a finite number of seconds > 0, not 'nan'"},
        {{"--dt=0.01s"}, "offc: --dt takes a finite number of seconds > 0, not '0.01s'"},
        {{"--dt="}, "offc: --dt needs a value"},
        {{"--duration", "0"}, "offc: --duration takes a finite number of seconds > 0, not '0'"},
        {{"--duration", "inf"}, "offc: --duration takes a finite number of seconds > 0, not 'inf'"},
        {{"--duration", "1", "--dt", "2"}, "offc: --dt 2 is longer than --duration 1"},
        {{"--duration", "1e9", "--dt", "1"},
         "offc: --duration / --dt is 1e+09 steps; at most 100000000 are allowed"},
        {{"--every", "0"}, "offc: --every takes a whole number of steps >= 1, not '0'"},
        {{"--every", "1.5"}, "offc: --every takes a whole number of steps >= 1, not '1.5'"},
        {{"--every", "-3"}, "offc: --every takes a whole number of steps >= 1, not '-3'"},
        {{"--every="}, "offc: --every needs a value"},
        {{"--gravity", "-9.8"},
         "offc: --gravity takes a finite number of m/s^2 >= 0 (0 removes gravity), not '-9.8'"},
        {{"--integrator", "rk5"}, "offc: unknown integrator 'rk5'; did you mean 'rk4'?"},
        {{"--integrator", "semi_implicit"},
         "offc: unknown integrator 'semi_implicit'; did you mean 'semi-implicit'?"},
        {{"--integrator", "verlet"}, "offc: unknown integrator 'verlet'"},
        {{"--format", "jsn"}, "offc: unknown format 'jsn'; did you mean 'json'?"},
        {{"--format", "xml"}, "offc: unknown format 'xml'"},
        {{"--durashun", "5"}, "offc: unknown option '--durashun'; did you mean '--duration'?"},
        {{"--set", "thrust"},
         "offc: --set 'thrust' is not FORCE.FIELD=VALUE (FIELD: magnitude, origin, direction or asleep)"},
        {{"--set", "thrust=1"},
         "offc: --set 'thrust=1' is not FORCE.FIELD=VALUE (FIELD: magnitude, origin, direction or asleep)"},
        {{"--set", ".magnitude=1"},
         "offc: --set '.magnitude=1' is not FORCE.FIELD=VALUE (FIELD: magnitude, origin, direction or "
         "asleep)"},
        {{"--set", "thrust.magnitud=1"},
         "offc: --set 'thrust.magnitud=1': unknown field 'magnitud'; did you mean 'magnitude'?"},
        {{"--set", "thrust.colour=1"},
         "offc: --set 'thrust.colour=1': unknown field 'colour' (magnitude, origin, direction or asleep)"},
        {{"--set", "thrust.magnitude=lots"},
         "offc: --set 'thrust.magnitude=lots': magnitude takes a finite number of newtons"},
        {{"--set", "thrust.origin=1,2"},
         "offc: --set 'thrust.origin=1,2': origin takes three finite numbers x,y,z (metres, object frame)"},
        {{"--set", "thrust.origin=1,2,3,4"},
         "offc: --set 'thrust.origin=1,2,3,4': origin takes three finite numbers x,y,z (metres, object "
         "frame)"},
        {{"--set", "thrust.direction=0,0,0"},
         "offc: --set 'thrust.direction=0,0,0': direction takes three finite numbers x,y,z, not all zero "
         "(object frame)"},
        {{"--set", "thrust.asleep=maybe"},
         "offc: --set 'thrust.asleep=maybe': asleep takes yes or no (or true or false)"},
        {{"--set", "thrust.asleep=Yes"},
         "offc: --set 'thrust.asleep=Yes': asleep takes yes or no (or true or false)"},
        {{"--set", "thrust.direction=1,1,0"},
         "offc: --set 'thrust.direction=1,1,0': direction has length 1.41421; it must be a unit vector, as "
         "in a file (use 0.707107,0.707107,0)"},
        {{"--set", "thrust.direction=0,-2,0"},
         "offc: --set 'thrust.direction=0,-2,0': direction has length 2; it must be a unit vector, as in a "
         "file (use 0,-1,0)"},
        {{"--set", "thrust.direction=0,0.99989,0"},
         "offc: --set 'thrust.direction=0,0.99989,0': direction has length 0.99989; it must be a unit "
         "vector, as in a file (use 0,1,0)"},
        {{"--max-output", "1x"},
         "offc: --max-output takes a number of bytes, optionally followed by K, M, G or T, or none; not "
         "'1x'"},
        {{"--max-output", "-1"},
         "offc: --max-output takes a number of bytes, optionally followed by K, M, G or T, or none; not "
         "'-1'"},
        {{"--max-output", "1KB"},
         "offc: --max-output takes a number of bytes, optionally followed by K, M, G or T, or none; not "
         "'1KB'"},
        {{"--max-output", "99999999999999999999"},
         "offc: --max-output takes a number of bytes, optionally followed by K, M, G or T, or none; not "
         "'99999999999999999999'"},
        {{"--max-output", "16777216T"},
         "offc: --max-output takes a number of bytes, optionally followed by K, M, G or T, or none; not "
         "'16777216T'"},
        {{"--max-output="}, "offc: --max-output needs a SIZE"},
        {{"--max-outpt=1G"}, "offc: unknown option '--max-outpt'; did you mean '--max-output'?"},
        {{"--set="}, "offc: --set needs FORCE.FIELD=VALUE"},
        {{"-", "-"}, "offc: '-' is given twice, but standard input can be read only once"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
        const char *argv[8] = {"sim", box};
        int n = 2;
        for (int k = 0; k < 4 && cases[i].args[k]; k++)
            argv[n++] = cases[i].args[k];
        argv[n] = NULL;
        char *out, *err, want[512];
        int rc = tcli_run(NULL, &out, &err, argv);
        snprintf(want, sizeof want, "%s\n%s", cases[i].message, more_info);
        if (rc != 2 || strcmp(err, want) != 0)
            fail_msg("case %zu (%s %s): exit %d\n--- expected\n%s--- got\n%s", i, cases[i].args[0],
                     cases[i].args[1] ? cases[i].args[1] : "", rc, want, err);
        assert_string_equal(out, "");
        free(out), free(err);
    }
    char *out, *err, want[512];
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim"), 2);
    snprintf(want, sizeof want, "offc: 'sim' needs a FILE\n%s", more_info);
    assert_string_equal(err, want);
    free(out), free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", "/nonexistent/offc/none.off"), 2);
    assert_string_equal(err, "offc: cannot read '/nonexistent/offc/none.off': No such file or directory\n");
    assert_string_equal(out, "");
    free(out), free(err);
}

/* --control: every form error and unknown name with its exact message (exit 2, nothing on
 * stdout), the warnings for a value the control clamps and a time after the run, and the
 * schedule in the JSON document. */
static void test_control_option(void **state) {
    (void)state;
    static const struct {
        const char *args[4];
        const char *message; /* the first line; "Try..." follows */
    } cases[] = {
        {{"--control", "stick"},
         "offc: --control 'stick': expected NAME.rot=ROLL,YAW,PITCH (degrees) or "
         "NAME.trans=X,Y,Z (metres), optionally followed by @TIME (seconds)"},
        {{"--control", ".rot=1,2,3"},
         "offc: --control '.rot=1,2,3': expected NAME.rot=ROLL,YAW,PITCH (degrees) or "
         "NAME.trans=X,Y,Z (metres), optionally followed by @TIME (seconds)"},
        {{"--control", "stick.rott=0,0,1"},
         "offc: --control 'stick.rott=0,0,1': unknown field 'rott'; did you mean 'rot'?"},
        {{"--control", "stick.tran=0,0,1"},
         "offc: --control 'stick.tran=0,0,1': unknown field 'tran'; did you mean 'trans'?"},
        {{"--control", "stick.angle=0,0,1"},
         "offc: --control 'stick.angle=0,0,1': unknown field 'angle' (rot or trans)"},
        {{"--control", "stick.rot=0,0"},
         "offc: --control 'stick.rot=0,0': rot takes three finite numbers ROLL,YAW,PITCH (degrees)"},
        {{"--control", "stick.rot=0,0,nan"},
         "offc: --control 'stick.rot=0,0,nan': rot takes three finite numbers ROLL,YAW,PITCH (degrees)"},
        {{"--control", "throttle.trans=a,0,0"},
         "offc: --control 'throttle.trans=a,0,0': trans takes three finite numbers X,Y,Z (metres)"},
        {{"--control", "stick.rot=0,0,1@-1"},
         "offc: --control 'stick.rot=0,0,1@-1': @TIME takes a finite number of seconds >= 0"},
        {{"--control", "stick.rot=0,0,1@"},
         "offc: --control 'stick.rot=0,0,1@': @TIME takes a finite number of seconds >= 0"},
        {{"--control="}, "offc: --control needs NAME.rot=ROLL,YAW,PITCH or NAME.trans=X,Y,Z"},
        {{"--contrl", "stick.rot=0,0,1"}, "offc: unknown option '--contrl'; did you mean '--control'?"},
        {{"--control", "stik.rot=0,0,1"},
         "offc: --control 'stik.rot=0,0,1': no control 'stik'; did you mean 'stick'?"},
        {{"--control", "jte/stick.rot=0,0,1"},
         "offc: --control 'jte/stick.rot=0,0,1': no object 'jte'; did you mean 'jet'?"},
        {{"--control", "jet/pedal.rot=0,1,0"},
         "offc: --control 'jet/pedal.rot=0,1,0': no control on 'jet' named 'pedal'; did you mean 'pedals'?"},
        {{"--control", "airbrake.rot=0,1,0"}, "offc: --control 'airbrake.rot=0,1,0': no control 'airbrake'"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
        const char *argv[8] = {"sim", "examples/jet.off", "--duration", "0.01"};
        int n = 4;
        for (int k = 0; k < 4 && cases[i].args[k]; k++)
            argv[n++] = cases[i].args[k];
        argv[n] = NULL;
        char *out, *err, want[512];
        int rc = tcli_run(NULL, &out, &err, argv);
        snprintf(want, sizeof want, "%s\n%s", cases[i].message, more_info);
        if (rc != 2 || strcmp(err, want) != 0)
            fail_msg("case %zu (%s %s): exit %d\n--- expected\n%s--- got\n%s", i, cases[i].args[0],
                     cases[i].args[1] ? cases[i].args[1] : "", rc, want, err);
        assert_string_equal(out, "");
        free(out), free(err);
    }

    /* two jets: a bare name is ambiguous, OBJECT/NAME picks one */
    char *out, *err, want[512];
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", "examples/jet.off", "examples/jet.off", "--control",
                              "stick.rot=0,0,1"),
                     2);
    snprintf(want, sizeof want,
             "offc: --control 'stick.rot=0,0,1': 'jet' and 'jet#2' both have a control 'stick'; "
             "name one as OBJECT/CONTROL\n%s",
             more_info);
    assert_string_equal(err, want);
    free(out), free(err);
    /* (two jets at one place would collide: the test is of controls, so no collisions) */
    char *csv =
        SIM("examples/jet.off", "examples/jet.off", "--no-collisions", "--duration", "0.01", "--gravity", "0",
            "--integrator", "semi-implicit", "--control", "jet#2/throttle.trans=0.1,0,0");
    expect_near(field(row(csv, "0.01,jet#2"), 8) - field(row(csv, "0.01,jet"), 8), 0.05, 1e-12,
                "jet#2 at full throttle: 80 kN more than cruise, / 16 t, for one step of 0.01 s");
    free(csv);

    /* outside the range: applied clamped, and a warning says what is applied; a time after the
     * run is never applied */
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", "examples/jet.off", "--duration", "0.1", "--control",
                              "stick.rot=25,0,-30", "--control", "throttle.trans=0.5,0,0@0.1", "--control",
                              "pedals.rot=0,-20,0@0.09"),
                     0);
    assert_string_equal(
        err, "offc: warning: --control 'stick.rot=25,0,-30': outside the control's rotation range "
             "-20,0,-20 to 20,0,20 degrees; it applies 20,0,-20\n"
             "offc: warning: --control 'throttle.trans=0.5,0,0@0.1': outside the control's "
             "translation range 0,0,0 to 0.1,0,0 m; it applies 0.1,0,0\n"
             "offc: warning: --control 'throttle.trans=0.5,0,0@0.1': the run's last step starts at "
             "0.09 s, before 0.1 s; it is never applied\n");
    free(out), free(err);
    /* the clamped value is what a value at the limit gives */
    char *a;
    assert_int_equal(TCLI_RUN(NULL, &a, &err, "sim", "examples/jet.off", "--duration", "0.1", "--control",
                              "stick.rot=25,0,-30"),
                     0);
    free(err);
    char *b = SIM("examples/jet.off", "--duration", "0.1", "--control", "stick.rot=20,0,-20");
    assert_string_equal(a, b);
    free(a), free(b);

    /* JSON: the schedule in time order, as applied */
    char *json;
    assert_int_equal(TCLI_RUN(NULL, &json, &err, "sim", "examples/jet.off", "--duration", "0.1",
                              "--format=json", "--control", "stick.rot=0,0,5@0.05", "--control",
                              "throttle.trans=0.05,0,0", "--control", "stick.rot=0,0,0@0.2"),
                     0);
    assert_string_equal(
        err, "offc: warning: --control 'stick.rot=0,0,0@0.2': the run's last step starts at 0.09 s, "
             "before 0.2 s; it is never applied\n");
    free(err);
    assert_non_null(strstr(
        json,
        "\n\"global_forces\":[{\"name\":\"gravity\",\"type\":\"gravity\",\"acceleration\":"
        "9.80665,\"direction\":[0,-1,0],\"asleep\":false}],\n\"controls\":["
        "{\"object\":\"jet\",\"control\":\"throttle\",\"translation\":[0.05,0,0],\"t\":0,\"applied_at\":0},"
        "{\"object\":\"jet\",\"control\":\"stick\",\"rotation_deg\":[0,0,5],\"t\":0.05,\"applied_at\":0.05},"
        "{\"object\":\"jet\",\"control\":\"stick\",\"rotation_deg\":[0,0,0],\"t\":0.2,\"applied_at\":null}],"
        "\n\"samples\":["));
    free(json);
    /* without --control the document has no "controls" */
    json = SIM("examples/jet.off", "--duration", "0.01", "--format=json");
    assert_null(strstr(json, "\"controls\""));
    free(json);
}

/* The command is listed, and its help says what the columns are. */
static void test_help(void **state) {
    (void)state;
    char *out, *err;
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "--help"), 0);
    assert_non_null(strstr(out, "\n   sim        step objects in the runtime"));
    free(out), free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "help", "sim"), 0);
    assert_memory_equal(out, "usage: offc sim [options] FILE...\n", 34);
    assert_non_null(strstr(out, "vx vy vz (m/s, world frame), wx wy wz (rad/s,\nobject frame)"));
    assert_non_null(strstr(out,
                           "a file that could not be read or written, 130 (SIGINT) or 143 (SIGTERM) a run "
                           "stopped by\nthat signal (over 1; 2 wins over it).\n"));
    free(out), free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", "--dt", "5", "--help"), 0);
    assert_memory_equal(out, "usage: offc sim", 15);
    free(out), free(err);
}

/* A shell cube of side 2 (6 kg): only its +X face, last, can break (100 N/m^2) or bend (10). */
static const char thresholds_off[] =
    "defunits dimension meters force newtons mass kilograms angle degrees time seconds defend\n"
    "defphysics\n"
    "    mass_amount 6.0\n"
    "    mass_center 0 0 0\n"
    "    inertia 6.666666666666667 6.666666666666667 6.666666666666667 0 0 0\n"
    "defend\n"
    "defpoly -1 0 0 4  -1 -1 -1  -1 -1 1  -1 1 1  -1 1 -1\n"
    "defpoly 0 -1 0 4  -1 -1 -1  1 -1 -1  1 -1 1  -1 -1 1\n"
    "defpoly 0 1 0 4  -1 1 -1  -1 1 1  1 1 1  1 1 -1\n"
    "defpoly 0 0 -1 4  -1 -1 -1  -1 1 -1  1 1 -1  1 -1 -1\n"
    "defpoly 0 0 1 4  -1 -1 1  1 -1 1  1 1 1  -1 1 1\n"
    "setthreshold break 100 bend 10\n"
    "defpoly 1 0 0 4  1 -1 -1  1 1 -1  1 1 1  1 -1 1\n";

/* --explode: 1000 N at 1, 5 and 20 m from the +X face breaks it (into 32 shards: the default
 * shard size is half the bounding radius), bends it, only pushes it; a schedule fires in time
 * order whatever the command line's; a time after the run warns; the JSON document carries the
 * counts; the body itself is not pushed; every form error has its exact message. */
static void test_explode_option(void **state) {
    (void)state;
    const char *cube = tcli_spit("cube.off", thresholds_off);
    static const struct {
        const char *at, *report;
    } distances[] = {
        {"2,0,0,1000", "polygons 1 broke, 0 bent, 5 pushed, 0 refused; shards 32 made, 0 pushed"},
        {"6,0,0,1000", "polygons 0 broke, 1 bent, 5 pushed, 0 refused; shards 0 made, 0 pushed"},
        {"21,0,0,1000", "polygons 0 broke, 0 bent, 6 pushed, 0 refused; shards 0 made, 0 pushed"},
    };
    char *out, *err, want[512];
    for (size_t i = 0; i < 3; i++) {
        assert_int_equal(
            TCLI_RUN(NULL, &out, &err, "sim", cube, "--duration", "0.01", "--explode", distances[i].at), 0);
        snprintf(want, sizeof want, "offc: explosion '%s' at t=0 s: %s\n", distances[i].at,
                 distances[i].report);
        assert_string_equal(err, want);
        free(out), free(err);
    }
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", cube, "--duration", "0.05", "--every", "1",
                              "--explode", "6,0,0,1000@0.02", "--explode", "2,0,0,1000", "--explode",
                              "1,2,3,4@9"),
                     0);
    assert_string_equal(
        err, "offc: warning: --explode '1,2,3,4@9': the run's last step starts at 0.04 s, before 9 s; "
             "it never fires\n"
             "offc: explosion '2,0,0,1000' at t=0 s: polygons 1 broke, 0 bent, 5 pushed, 0 refused; "
             "shards 32 made, 0 pushed\n"
             "offc: explosion '6,0,0,1000@0.02' at t=0.02 s: polygons 0 broke, 0 bent, 5 pushed, "
             "0 refused; shards 0 made, 32 pushed\n");
    /* The blast presses on the body too, through what does not break: at 0.01 s it moves at the
     * -X face's impulse (1000 N / 3^2 x 4 m^2 x 0.1 s) over what is left of its 6 kg (the +X
     * face, 0.999 kg, flew off as shards, which took their own push); the side faces cancel. */
    const char *r1 = row(out, "0.01,cube");
    double vx = field(r1, 8);
    if (!(fabs(vx - -400.0 / 9 / (6 - 0.999)) <= 1e-12)) fail_msg("vx %.17g", vx);
    assert_true(fabs(field(r1, 9)) <= 1e-15 && fabs(field(r1, 10)) <= 1e-15);
    assert_true(field(row(out, "0.05,cube"), 2) < field(r1, 2)); /* and keeps going */
    free(out), free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", cube, "--duration", "0.05", "--format", "json",
                              "--explode", "2,0,0,1000@0.01", "--explode", "1,2,3,4@9"),
                     0);
    assert_non_null(
        strstr(out, "\"frozen\":[],\n\"explosions\":[{\"origin\":[2,0,0],\"magnitude\":1000,\"t\":0.01,"
                    "\"fired_at\":0.01,\"broke\":1,\"bent\":0,\"pushed\":5,\"refused\":0,"
                    "\"shards_made\":32,\"shards_pushed\":0},{\"origin\":[1,2,3],\"magnitude\":4,\"t\":9,"
                    "\"fired_at\":null,\"broke\":0,\"bent\":0,\"pushed\":0,\"refused\":0,"
                    "\"shards_made\":0,\"shards_pushed\":0}]}\n"));
    free(out), free(err);

    static const struct {
        const char *args[2];
        const char *message; /* the first line; "Try..." follows */
    } cases[] = {
        {{"--explode", "1,2,3"},
         "offc: --explode '1,2,3': expected X,Y,Z,MAGNITUDE (world frame: metres, newtons), "
         "optionally followed by @TIME (seconds)"},
        {{"--explode", "1,2,3,4,5"},
         "offc: --explode '1,2,3,4,5': expected X,Y,Z,MAGNITUDE (world frame: metres, "
         "newtons), optionally followed by @TIME (seconds)"},
        {{"--explode", "1,2,3,lots"},
         "offc: --explode '1,2,3,lots': expected X,Y,Z,MAGNITUDE (world frame: metres, "
         "newtons), optionally followed by @TIME (seconds)"},
        {{"--explode", "1,2,inf,4"},
         "offc: --explode '1,2,inf,4': expected X,Y,Z,MAGNITUDE (world frame: metres, "
         "newtons), optionally followed by @TIME (seconds)"},
        {{"--explode", "1,2,3,4@-1"},
         "offc: --explode '1,2,3,4@-1': @TIME takes a finite number of seconds >= 0"},
        {{"--explode", "1,2,3,4@"},
         "offc: --explode '1,2,3,4@': @TIME takes a finite number of seconds >= 0"},
        {{"--explode="}, "offc: --explode needs X,Y,Z,MAGNITUDE"},
        {{"--exploed", "1,2,3,4"}, "offc: unknown option '--exploed'; did you mean '--explode'?"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
        const char *argv[8] = {"sim", cube, "--duration", "0.01"};
        int n = 4;
        for (int k = 0; k < 2 && cases[i].args[k]; k++)
            argv[n++] = cases[i].args[k];
        argv[n] = NULL;
        int rc = tcli_run(NULL, &out, &err, argv);
        snprintf(want, sizeof want, "%s\n%s", cases[i].message, more_info);
        if (rc != 2 || strcmp(err, want) != 0)
            fail_msg("case %zu (%s): exit %d\n--- expected\n%s--- got\n%s", i, cases[i].args[0], rc, want,
                     err);
        assert_string_equal(out, "");
        free(out), free(err);
    }
}

/* ---- global forces of several files (one name, one force) ---- */

#define METRIC "defunits dimension meters force newtons mass kilograms angle degrees time seconds defend\n"

/* A car: air drag and standard gravity. */
static const char car_off[] =
    METRIC "defphysics\n    mass_amount 1000.0\n    inertia 1000.0 1000.0 1000.0 0.0 0.0 0.0\n"
           "defend\n"
           "defglobalforce air\n    force_type drag\n    quadratic_drag 0.5\ndefend\n"
           "defglobalforce gravity\n    force_type gravity\ndefend\n";

/* A helicopter whose air is thicker and whose gravity has another name; its rotor is driven
 * by the key poses of its collective (0 N down, 30 kN up). */
static const char heli_rotor[] = "defforce main_rotor\n    force_origin 0 1 0\n    force_direction 0 1 0\n"
                                 "    force_magnitude 19000\ndefend\n"
                                 "defcontrol collective\n    translation_upper 0 1 0\ndefend\n"
                                 "defmapping collective_lift\n    object collective\n    force main_rotor\n"
                                 "    key_translation y 0  0 1 0  0 0 0\n"
                                 "    key_translation y 1  0 1 0  0 30000 0\ndefend\n";

static const char *heli_file(const char *name, const char *air) {
    char text[2048];
    snprintf(text, sizeof text,
             METRIC
             "defphysics\n    mass_amount 2000.0\n    inertia 1000.0 1000.0 1000.0 0.0 0.0 0.0\ndefend\n"
             "defglobalforce air\n    force_type drag\n    quadratic_drag %s\ndefend\n"
             "defglobalforce g\n    force_type gravity\n    acceleration 9.81\ndefend\n%s",
             air, heli_rotor);
    return tcli_spit(name, text);
}

/* Two files that define `air` otherwise: refused (exit 1, nothing run), the message naming
 * both files and what differs; alike, they share one; gravities of two names warn. */
static void test_global_forces_one_name(void **state) {
    (void)state;
    const char *car = tcli_spit("car.off", car_off), *heli = heli_file("heli.off", "0.9");
    char *out, *err, want[1024];
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", car, heli), 1);
    assert_string_equal(out, "");
    snprintf(
        want, sizeof want,
        "offc: cannot simulate '%s': its global force 'air' is not the one '%s' defines (quadratic_drag 0.9 "
        "N "
        "s^2/m^2, not 0.5 N s^2/m^2); a global force acts on every object, so one name is one force: rename "
        "one, or define them alike\n",
        heli, car);
    assert_string_equal(err, want);
    free(out), free(err);
    /* the other way round, and from a binary */
    const char *heli_b = at("heli.offb");
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "convert", heli, "-o", heli_b), 0);
    free(out), free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", heli_b, car), 1);
    assert_string_equal(out, "");
    snprintf(
        want, sizeof want,
        "offc: cannot simulate '%s': its global force 'air' is not the one '%s' defines (quadratic_drag 0.5 "
        "N "
        "s^2/m^2, not 0.9 N s^2/m^2); a global force acts on every object, so one name is one force: rename "
        "one, or define them alike\n",
        car, heli_b);
    assert_string_equal(err, want);
    free(out), free(err);
    /* standard gravity in feet is not quite 9.80665 m/s^2: a difference, said in SI */
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", car, "examples/auv.off"), 1);
    snprintf(
        want, sizeof want,
        "offc: cannot simulate 'examples/auv.off': its global force 'gravity' is not the one '%s' defines "
        "(acceleration 9.8066501352 m/s^2, not 9.80665 m/s^2); a global force acts on every object, so one "
        "name is one force: rename one, or define them alike\n",
        car);
    assert_string_equal(err, want);
    free(out), free(err);

    /* --gravity replaces every gravity, so the files' are not even compared */
    char *json = SIM(car, "examples/auv.off", "--duration", "0.01", "--gravity", "9.8", "--format=json");
    assert_non_null(strstr(json, "{\"name\":\"gravity\",\"type\":\"gravity\",\"acceleration\":9.8,"
                                 "\"direction\":[0,-1,0],\"asleep\":false}],\n"));
    assert_int_equal(count_text(json, "\"type\":\"gravity\""), 1);
    free(json);

    /* Alike, one air acts on both: the JSON document lists it once.  Gravities of two names
     * both act, and add: a warning says so (and --gravity replaces them, silently). */
    const char *heli2 = heli_file("heli2.off", "0.5");
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", car, heli2, "--duration", "0.01", "--format=json"), 0);
    snprintf(
        want, sizeof want,
        "offc: warning: 2 gravity forces act on every object, and their accelerations add: 'gravity' (%s) "
        "and "
        "'g' (%s); give them one name and one definition to make them one, or replace them with --gravity\n",
        car, heli2);
    assert_string_equal(err, want);
    assert_non_null(strstr(
        out, "\n\"global_forces\":[{\"name\":\"air\",\"type\":\"drag\",\"linear_drag\":0,"
             "\"quadratic_drag\":0.5,\"asleep\":false},{\"name\":\"gravity\",\"type\":\"gravity\","
             "\"acceleration\":9.80665,\"direction\":[0,-1,0],\"asleep\":false},{\"name\":\"g\","
             "\"type\":\"gravity\",\"acceleration\":9.81,\"direction\":[0,-1,0],\"asleep\":false}],\n"));
    free(out), free(err);
    char *csv = SIM(car, heli2, "--duration", "0.01", "--gravity", "9.8");
    free(csv);
    /* the same file twice: one of each */
    json = SIM(car, car, "--duration", "0.01", "--format=json");
    assert_non_null(
        strstr(json, "\n\"global_forces\":[{\"name\":\"air\",\"type\":\"drag\",\"linear_drag\":0,"
                     "\"quadratic_drag\":0.5,\"asleep\":false},{\"name\":\"gravity\",\"type\":\"gravity\","
                     "\"acceleration\":9.80665,\"direction\":[0,-1,0],\"asleep\":false}],\n"));
    free(json);
}

/* --set on a force its mapping drives: key poses replace the force's own value, so magnitude,
 * origin and direction set have no effect and a warning says so (the output is the same as
 * without); a matrix mapping adds its change to the value set, which then acts. */
static void test_set_mapped_force(void **state) {
    (void)state;
    const char *heli = heli_file("heli.off", "0.5");
    char *plain = SIM(heli, "--duration", "0.1", "--gravity", "0", "--control", "collective.trans=0,0.5,0");
    char *out, *err, want[2048];
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", heli, "--duration", "0.1", "--gravity", "0",
                              "--control", "collective.trans=0,0.5,0", "--set", "main_rotor.magnitude=0",
                              "--set", "main_rotor.origin=0,2,0", "--set", "main_rotor.direction=1,0,0",
                              "--set", "main_rotor.asleep=false"),
                     0);
    static const char tail[] =
        " gives 'main_rotor' its origin and force vector by key poses, in place of the "
        "force's own: the %s set has no effect (formats/npsoff.md 11.2)\n";
    char line[512];
    want[0] = '\0';
    static const char *const sets[][2] = {{"main_rotor.magnitude=0", "magnitude"},
                                          {"main_rotor.origin=0,2,0", "origin"},
                                          {"main_rotor.direction=1,0,0", "direction"}};
    for (int i = 0; i < 3; i++) {
        snprintf(line, sizeof line,
                 "offc: warning: --set '%s': mapping 'collective_lift' (control 'collective')", sets[i][0]);
        strcat(want, line);
        snprintf(line, sizeof line, tail, sets[i][1]);
        strcat(want, line);
    }
    assert_string_equal(err, want);
    assert_string_equal(out, plain); /* no effect, as said */
    /* 15 kN at half collective on 2 t: 7.5 m/s^2 up, less a little drag */
    expect_near(field(row(out, "0.1,heli"), 9), 0.75, 1e-5, "vy");
    free(out), free(err), free(plain);

    /* Two keyed mappings: each puts its pose in place of the force's own value, which so counts
     * 1 - 2 = -1 times; constraints whose least magnitude is not 0 act where the keys give none. */
    char text[4096];
    snprintf(text, sizeof text,
             METRIC
             "defphysics\n    mass_amount 2000.0\n    inertia 1000.0 1000.0 1000.0 0.0 0.0 0.0\ndefend\n"
             "defforce tail_rotor\n    force_direction 0 0 1\n    force_magnitude_constraints 100 5000\n"
             "    force_magnitude 100\ndefend\n"
             "defforce main_rotor\n    force_direction 0 1 0\ndefend\n"
             "defcontrol pedals\n    rotation_lower 0 -20 0\n    rotation_upper 0 20 0\ndefend\n"
             "defcontrol collective\n    translation_upper 0 1 0\ndefend\n"
             "defmapping yaw\n    object pedals\n    force tail_rotor\n"
             "    key_rotation yaw -20  0 0 0  0 0 -2000\n    key_rotation yaw 20  0 0 0  0 0 2000\ndefend\n"
             "defmapping lift\n    object collective\n    force main_rotor\n"
             "    key_translation y 0  0 0 0  0 0 0\n    key_translation y 1  0 0 0  0 30000 0\ndefend\n"
             "defmapping lift2\n    object collective\n    force main_rotor\n"
             "    key_translation y 0  0 0 0  0 0 0\n    key_translation y 1  0 0 0  0 1000 0\ndefend\n");
    const char *heli3 = tcli_spit("heli3.off", text);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", heli3, "--duration", "0.01", "--set",
                              "main_rotor.magnitude=10", "--set", "tail_rotor.magnitude=200"),
                     0);
    assert_string_equal(
        err, "offc: warning: --set 'main_rotor.magnitude=10': 2 mappings give 'main_rotor' key "
             "poses; each puts its pose in place of the force's own value, so the magnitude set "
             "counts 1 - 2 = -1 times (formats/npsoff.md 11.2)\n"
             "offc: warning: --set 'tail_rotor.magnitude=200': mapping 'yaw' (control 'pedals') "
             "gives 'tail_rotor' its origin and force vector by key poses, in place of the force's "
             "own: the magnitude set has no effect, except where the keys give no force: there the "
             "least magnitude, 100 N, acts along the force's own direction (formats/npsoff.md "
             "11.2)\n");
    /* -10 N of main rotor on 2 t for one step of 0.01 s: vy = -5e-5 m/s */
    expect_near(field(row(out, "0.01,heli3"), 9), -10.0 / 2000.0 * 0.01, 1e-15,
                "the neutral counted -1 times");
    free(out), free(err);

    /* The jet's throttle is a matrix mapping: 800 kN/m of travel from its neutral (cruise) on
     * top of the engine's own magnitude, so --set replaces the neutral and the mapping's change
     * adds to it: full throttle adds 40 kN to the 10 kN set, where it added 40 kN to the file's
     * 40 kN (30 kN less over 16 t for one step of 0.01 s). */
    char *base = SIM("examples/jet.off", "--gravity", "0", "--integrator", "semi-implicit", "--duration",
                     "0.01", "--control", "throttle.trans=0.1,0,0");
    char *more = SIM("examples/jet.off", "--gravity", "0", "--integrator", "semi-implicit", "--duration",
                     "0.01", "--control", "throttle.trans=0.1,0,0", "--set", "left_engine.magnitude=10000");
    expect_near(field(row(more, "0.01,jet"), 8) - field(row(base, "0.01,jet"), 8), -30000.0 / 16000.0 * 0.01,
                1e-12, "the neutral set, and the mapping's change added to it");
    free(base), free(more);
}

/* --set takes the file's words: asleep yes and no (and true and false); a direction must be a
 * unit vector within 1e-4, as in a file, and is then used as the file's would be. */
static void test_set_file_words(void **state) {
    (void)state;
    const char *sleepy = tcli_spit("kick.off", METRIC "defphysics\n    mass_amount 0.001\n"
                                                      "    inertia 1.0 1.0 1.0 0.0 0.0 0.0\ndefend\n"
                                                      "defforce kick\n    force_direction 1.0 0.0 0.0\n"
                                                      "    force_magnitude 0.001\n    asleep yes\ndefend\n");
    char *csv = SIM(sleepy, "--duration", "1");
    assert_non_null(strstr(csv, "\n1,kick,0,0,0,0,0,0,0,0,0,0,0,0\n"));
    free(csv);
    static const char *const awake[] = {"kick.asleep=no", "kick.asleep=false"};
    for (int i = 0; i < 2; i++) {
        csv = SIM(sleepy, "--duration", "1", "--set", awake[i]);
        expect_near(field(row(csv, "1,kick"), 2), 0.5, 1e-9, "awake: 1 m/s^2 for 1 s");
        free(csv);
    }
    csv = SIM(sleepy, "--duration", "1", "--set", "kick.asleep=no", "--set", "kick.asleep=yes");
    assert_non_null(strstr(csv, "\n1,kick,0,0,0,0,0,0,0,0,0,0,0,0\n"));
    free(csv);
    /* 0.99995 is within 1e-4 of unit length: accepted, and the runtime uses it as a unit */
    csv = SIM(sleepy, "--duration", "1", "--set", "kick.asleep=no", "--set", "kick.direction=0,0.99995,0");
    expect_near(field(row(csv, "1,kick"), 3), 0.5, 1e-9, "along +Y");
    free(csv);
}

/* Sample times are k dt in decimal: 29.99, never 29.990000000000002; a duration that is not a
 * whole number of steps warns where the run ends; a dt with more decimals than 64 bits hold
 * prints the double. */
static void test_sample_times(void **state) {
    (void)state;
    const char *box = tcli_spit("box.off", box_off);
    char *csv = SIM(box, "--dt", "0.01", "--duration", "29.99", "--every", "2999");
    assert_string_equal(csv, "t,object,x,y,z,roll_deg,yaw_deg,pitch_deg,vx_world,vy_world,vz_world,"
                             "wx_object,wy_object,wz_object\n"
                             "0,box,0,0,0,0,0,0,0,0,0,0,0,0\n"
                             "29.99,box,0,0,0,0,0,0,0,0,0,0,0,0\n");
    free(csv);
    csv = SIM(box, "--dt", "0.03", "--duration", "30", "--every", "333");
    assert_non_null(strstr(csv, "\n0,box,0,0,0,0,0,0,0,0,0,0,0,0\n9.99,box,0,0,0,0,0,0,0,0,0,0,0,0\n"
                                "19.98,box,0,0,0,0,0,0,0,0,0,0,0,0\n29.97,box,0,0,0,0,0,0,0,0,0,0,0,0\n"
                                "30,box,0,0,0,0,0,0,0,0,0,0,0,0\n"));
    free(csv);
    csv = SIM(box, "--dt", "0.1", "--duration", "0.7", "--every", "7", "--format=json");
    assert_non_null(strstr(csv, "\n\"samples\":[\n{\"t\":0,\"object\":\"box\","));
    assert_non_null(strstr(csv, "\n{\"t\":0.7,\"object\":\"box\","));
    free(csv);
    csv = SIM(box, "--dt", "1e-25", "--duration", "3e-25", "--every", "1");
    assert_non_null(strstr(csv, "\n1e-25,box,0,0,0,0,0,0,0,0,0,0,0,0\n2e-25,box,0,0,0,0,0,0,0,0,0,0,0,0\n"
                                "3.0000000000000002e-25,box,"));
    free(csv);
    /* the times of messages and of the JSON document's schedule follow the same rule */
    char *out, *err;
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", "examples/jet.off", "--dt", "0.1", "--duration", "0.3",
                              "--format=json", "--control", "throttle.trans=0.1,0,0@0.2", "--control",
                              "stick.rot=0,0,1@0.3"),
                     0);
    assert_string_equal(err,
                        "offc: warning: --control 'stick.rot=0,0,1@0.3': the run's last step starts at 0.2 "
                        "s, before 0.3 s; it is never applied\n");
    assert_non_null(strstr(out, "\"t\":0.2,\"applied_at\":0.2}"));
    assert_non_null(strstr(out, "\n{\"t\":0.3,\"object\":\"jet\","));
    free(out), free(err);
    /* 0.1 s of 0.03 s steps is 4 steps, to 0.12 s: said */
    assert_int_equal(
        TCLI_RUN(NULL, &out, &err, "sim", box, "--duration", "0.1", "--dt", "0.03", "--every", "1"), 0);
    assert_string_equal(
        err, "offc: warning: the duration, 0.1 s, is not a whole number of steps of 0.03 s: the run "
             "takes 4 steps and ends at t=0.12 s\n");
    assert_non_null(strstr(out, "\n0.09,box,0,0,0,0,0,0,0,0,0,0,0,0\n0.12,box,0,0,0,0,0,0,0,0,0,0,0,0\n"));
    free(out), free(err);
    /* the default duration is 10 s */
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", box, "--dt", "0.03", "--every", "1000"), 0);
    assert_string_equal(
        err, "offc: warning: the duration, 10 s, is not a whole number of steps of 0.03 s: the run "
             "takes 334 steps and ends at t=10.02 s\n");
    free(out), free(err);
}

/* Starts offc with argv (argv[0] the driver, NULL-terminated): stdout and stderr on fo and fe,
 * stdin from /dev/null, and SIGINT and SIGTERM as on a fresh start, but for `ignored` (0:
 * none), which it starts ignoring.  (A background job's SIGINT may be ignored, and an ignored
 * signal stays so over exec.)  Returns the child's pid. */
static pid_t spawn_offc(int fo, int fe, int ignored, const char *const *argv) {
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        dup2(fo, 1);
        dup2(fe, 2);
        dup2(open("/dev/null", O_RDONLY), 0);
        signal(SIGINT, ignored == SIGINT ? SIG_IGN : SIG_DFL);
        signal(SIGTERM, ignored == SIGTERM ? SIG_IGN : SIG_DFL);
        execv(tcli_offc, (char *const *)argv);
        _exit(127);
    }
    return pid;
}

/* Runs offc with any number of arguments (tcli_run takes 62): stdout into *out; stderr must
 * be empty and the exit status 0. */
static char *run_many(const char *const *argv) {
    char out_path[] = "/tmp/offc-sim-many-XXXXXX", err_path[] = "/tmp/offc-sim-many-err-XXXXXX";
    int fo = mkstemp(out_path), fe = mkstemp(err_path);
    assert_true(fo >= 0 && fe >= 0);
    pid_t pid = spawn_offc(fo, fe, 0, argv);
    int status;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    close(fo), close(fe);
    char *out = tu_read_file(out_path, NULL), *err = tu_read_file(err_path, NULL);
    unlink(out_path), unlink(err_path);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || err[0])
        fail_msg("offc: status %d, stderr:\n%s", status, err);
    free(err);
    return out;
}

/* 20,000 objects of one name get c, c#2, ... c#20001, skipping the c#3 a file already has
 * (the labels were found in O(n^3): 10,000 objects took minutes). */
static void test_many_objects_one_name(void **state) {
    (void)state;
    enum { N = 20000 };
    const char *c = tcli_spit("c.off", box_off), *c3 = tcli_spit("c#3.off", box_off);
    char cb[PATH_MAX + 512], c3b[PATH_MAX + 512];
    snprintf(cb, sizeof cb, "%s", at("c.offb"));
    snprintf(c3b, sizeof c3b, "%s", at("c#3.offb"));
    char *out, *err;
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "convert", c, "-o", cb), 0);
    free(out), free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "convert", c3, "-o", c3b), 0);
    free(out), free(err);
    const char **argv = calloc(N + 16, sizeof *argv);
    assert_non_null(argv);
    int n = 0;
    argv[n++] = tcli_offc;
    argv[n++] = "sim";
    argv[n++] = "--duration=0.01";
    argv[n++] = "--no-collisions"; /* 20,000 boxes at one place: the test is of names */
    argv[n++] = cb;
    argv[n++] = c3b;
    for (int i = 1; i < N; i++)
        argv[n++] = cb;
    argv[n] = NULL;
    char *csv = run_many(argv);
    free(argv);
    /* the first sample: every object, in order */
    size_t cap = (size_t)(N + 1) * 48, len = 0;
    char *want = malloc(cap);
    assert_non_null(want);
    len += (size_t)snprintf(want + len, cap - len, "%s", csv_header);
    static const char zeros[] = ",0,0,0,0,0,0,0,0,0,0,0,0\n";
    len += (size_t)snprintf(want + len, cap - len, "0,c%s0,c#3%s", zeros, zeros);
    for (int k = 2; k <= N + 1; k++)
        if (k != 3) len += (size_t)snprintf(want + len, cap - len, "0,c#%d%s", k, zeros);
    assert_true(strlen(csv) > len);
    assert_memory_equal(csv, want, len);
    assert_memory_equal(csv + len, "0.01,c,", 7);
    free(want);
    free(csv);
}

/* The output's size is bounded before the run: past --max-output (1 GiB by default) it is
 * refused with the bound and the SIZE that allows it. */
static void test_output_size_limit(void **state) {
    (void)state;
    const char *box = tcli_spit("box.off", box_off);
    char *out, *err, want[1024];
    /* 101 samples of 'box': 24 + 1 + 8 + 12 x 25 + 1 = 334 bytes a row at most, 33734 in all */
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", box, "--max-output", "32K"), 2);
    assert_string_equal(out, "");
    snprintf(
        want, sizeof want,
        "offc: the samples could print up to 33 KiB (101 samples of 1 object, rows of up to 334 bytes), more "
        "than --max-output allows (32 KiB): sample less often with --every, or allow it with "
        "--max-output=33K "
        "(none: no limit)\n%s",
        more_info);
    assert_string_equal(err, want);
    free(out), free(err);
    char *csv = SIM(box, "--max-output", "33K");
    assert_int_equal(count_lines(csv), 1 + 101);
    free(csv);
    csv = SIM(box, "--max-output=33734");
    free(csv);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", box, "--max-output=33733"), 2);
    free(out), free(err);
    csv = SIM(box, box, "--max-output=none", "--duration=0.1");
    free(csv);
    /* the default: the step cap at --every 1 is 100 million samples */
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", box, box, "--duration", "1e6", "--every", "1"), 2);
    assert_string_equal(out, "");
    snprintf(want, sizeof want,
             "offc: the samples could print up to 62.6 GiB (100000001 samples of 2 objects, rows of up to "
             "338 bytes), "
             "more than --max-output allows (1 GiB): sample less often with --every, or allow it with "
             "--max-output=63G (none: no limit)\n%s",
             more_info);
    assert_string_equal(err, want);
    free(out), free(err);
    /* JSON rows are longer: 7 + 24 + 10 + (6 x 3 + 2) + 12 x 24 + 12 + 19 + 18 + 27 + 4 x 4 + 1 */
    assert_int_equal(
        TCLI_RUN(NULL, &out, &err, "sim", box, "--duration", "1e6", "--every", "1", "--format=json"), 2);
    snprintf(want, sizeof want,
             "offc: the samples could print up to 41.2 GiB (100000001 samples of 1 object, rows of up to 442 "
             "bytes), "
             "more than --max-output allows (1 GiB): sample less often with --every, or allow it with "
             "--max-output=42G (none: no limit)\n%s",
             more_info);
    assert_string_equal(err, want);
    free(out), free(err);
}

/* --script: a drive script replayed (docs/drive-script.md).  Its errors are FILE:LINE:
 * messages, exit 1; options that contradict its settings are refused; the files must be its
 * objects, the very files; and the replay is the drive: events at their steps. */
static void test_script_option(void **state) {
    (void)state;
    char *out, *err, want[1024];
    const char *bad =
        tcli_spit("bad.offdrive", "offc-drive 1\ndt 0.01\nobject jet\nsteps 10\n"
                                  "@0 contorl jet/stick rotation 0 0 0.1\n@0.05 mass jet 0 0 0 0\n");
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", "--script", bad, "examples/jet.off"), 1);
    snprintf(
        want, sizeof want,
        "%s:5: error: unknown event 'contorl'; did you mean 'control'? (control, explode, force, mass, "
        "inertia, "
        "elasticity, mapping, set, suspend, wake, grab, drag, release)\n%s:6: error: mass: must be > 0 kg\n",
        bad, bad);
    assert_string_equal(err, want);
    assert_string_equal(out, "");
    free(out), free(err);
    /* names the files do not have, and files in another order */
    const char *names = tcli_spit("names.offdrive", "offc-drive 1\ndt 0.01\nobject jet\nsteps 10\n"
                                                    "@0 control jet/stik rotation 0 0 0.1\n");
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", "--script", names, "examples/jet.off"), 1);
    snprintf(want, sizeof want,
             "%s:5: error: control 'jet/stik': object 'jet' has no control 'stik'; did you mean 'stick'?\n",
             names);
    assert_string_equal(err, want);
    free(out), free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", "--script", names, "examples/cube.off"), 1);
    assert_non_null(strstr(err, ":3: error: object 1 is 'jet' in the script, but 'cube' here"));
    free(out), free(err);
    /* not the file the drive began from */
    const char *crc =
        tcli_spit("crc.offdrive", "offc-drive 1\ndt 0.01\nobject jet crc32 0badf00d\nsteps 10\n");
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", "--script", crc, "examples/jet.off"), 1);
    assert_non_null(
        strstr(err, ":3: error: 'examples/jet.off' is not the file the drive began from: its CRC-32 is "));
    assert_non_null(strstr(err, ", the script's 0badf00d (the drive replays only on the same text"));
    free(out), free(err);
    /* options that say otherwise */
    const char *ok =
        tcli_spit("ok.offdrive", "offc-drive 1\ndt 0.01\nintegrator paper\ngravity 0\nobject jet\n"
                                 "steps 100\n@0.5 control jet/throttle translation 0.1 0 0\n");
    static const char *const refused[][2] = {
        {"--dt=0.02", "offc: --dt 0.02 differs from the script's dt 0.01 (%s:2): a replay takes the script's "
                      "settings\n"},
        {"--integrator=rk4",
         "offc: --integrator rk4 differs from the script's integrator paper (%s:3): a replay "
         "takes the script's settings\n"},
        {"--gravity=9.8",
         "offc: --gravity 9.8 differs from the script's gravity 0 (%s:4): a replay takes the "
         "script's settings\n"},
        {"--duration=2",
         "offc: --duration 2 s is not the script's 100 steps, 1 s (%s:6): a replay runs the whole "
         "drive\n"},
    };
    for (size_t i = 0; i < sizeof refused / sizeof refused[0]; i++) {
        assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", "--script", ok, refused[i][0], "examples/jet.off"),
                         2);
        char msg[512];
        snprintf(msg, sizeof msg, refused[i][1], ok);
        snprintf(want, sizeof want, "%s%s", msg, more_info);
        assert_string_equal(err, want);
        free(out), free(err);
    }
    assert_int_equal(
        TCLI_RUN(NULL, &out, &err, "sim", "--script", ok, "--control=stick.rot=0,0,1", "examples/jet.off"),
        2);
    snprintf(want, sizeof want,
             "offc: --control and --explode cannot go with --script: put the control moves and "
             "explosions in the script (docs/drive-script.md)\n%s",
             more_info);
    assert_string_equal(err, want);
    free(out), free(err);
    /* the same settings given again are fine; the replay is the --control run (a translation is
     * exact in metres) */
    char *a = SIM("--script", ok, "--dt", "0.01", "--duration", "1", "examples/jet.off", "--every", "10");
    char *b = SIM("examples/jet.off", "--dt", "0.01", "--duration", "1", "--integrator", "paper", "--gravity",
                  "0", "--every", "10", "--control", "throttle.trans=0.1,0,0@0.5");
    assert_string_equal(a, b);
    free(a), free(b);
    /* JSON: the events as played, after the samples */
    a = SIM("--script", ok, "examples/jet.off", "--every", "50", "--format=json");
    assert_non_null(strstr(a,
                           "{\"integrator\":\"paper\",\"dt\":0.01,\"duration\":1,\"steps\":100,\"every\":50,"
                           "\"gravity\":0,\n"));
    assert_non_null(strstr(a, "],\n\"frozen\":[],\n\"events\":[\n{\"t\":0.5,\"type\":\"control\",\"target\":"
                              "\"jet/throttle\",\"translation\":[0.1,0,0],\"clamped\":false}]}\n"));
    free(a);
    /* a script that cannot be read */
    assert_int_equal(
        TCLI_RUN(NULL, &out, &err, "sim", "--script", "/nonexistent.offdrive", "examples/jet.off"), 2);
    assert_string_equal(err,
                        "offc: cannot read the script '/nonexistent.offdrive': No such file or directory\n");
    free(out), free(err);
}

/* ---- contact: --ground, --no-collisions, --contacts ---- */

/* A ball of radius 0.5 m, its centre 1 m up, e = 0: it falls 0.5 m onto the ground. */
static const char ball_off[] = "defunits dimension meters defend\n"
                               "defphysics ball location 0 1 0 collision_shape sphere elasticity 0\n"
                               "  mass_amount 1 defend\n"
                               "defglobalforce gravity force_type gravity defend\n"
                               "defsphere radius 0.5 quality 16 defend\n";

/* --ground: the ball lands at t = sqrt(2 h / g) with v = sqrt(2 g h) (the --contacts begin
 * row, to 1e-9) and rests on the ground with its centre at the radius (1e-6); --ground=-2
 * moves the ground; --no-collisions lets it fall through (free fall, to 1e-9). */
static void test_ground_option(void **state) {
    (void)state;
    const char *ball = tcli_spit("ball.off", ball_off);
    const char *events = at("ev.csv");
    char opt[512];
    snprintf(opt, sizeof opt, "--contacts=%s", events);
    char *csv = SIM(ball, "--ground", "0", "--duration", "2", "--every", "100", opt);
    const double g = 9.80665;
    expect_near(field(row(csv, "2,ball"), 3), 0.5, 1e-6, "the ball rests on the ground");
    expect_near(field(row(csv, "2,ball"), 9), 0, 1e-9, "at rest");
    free(csv);
    size_t n;
    char *ev = tu_read_file(events, &n);
    assert_non_null(ev);
    assert_int_equal(count_lines(ev), 2); /* the header and one begin: it never leaves */
    assert_true(strncmp(ev, "t,event,a,b,x,y,z,nx,ny,nz,impulse,speed,separation\n", 52) == 0);
    const char *begin = strchr(ev, '\n') + 1;
    char word[64];
    field_text(begin, 1, word, sizeof word);
    assert_string_equal(word, "begin");
    field_text(begin, 2, word, sizeof word);
    assert_string_equal(word, "ball");
    field_text(begin, 3, word, sizeof word);
    assert_string_equal(word, "ground");
    expect_near(field(begin, 0), sqrt(2 * 0.5 / g), 1e-9, "the time of impact");
    expect_near(field(begin, 11), sqrt(2 * g * 0.5), 1e-9, "the speed at impact");
    expect_near(field(begin, 8), -1, 1e-12, "the normal points from the ball into the ground");
    /* The step's impulse: the impact stops 1 kg at that speed, then holds its weight for the
     * rest of the step (it ends at 0.32 s). */
    double ti = sqrt(2 * 0.5 / g);
    expect_near(field(begin, 10), sqrt(2 * g * 0.5) + g * (0.32 - ti), 1e-6, "e = 0: the step's impulse");
    free(ev);

    csv = SIM(ball, "--ground=-2", "--duration", "2", "--every", "100");
    expect_near(field(row(csv, "2,ball"), 3), -1.5, 1e-6, "on the ground at -2");
    free(csv);

    char *out, *err;
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", ball, "--ground", "--no-collisions", "--duration", "1",
                              "--every", "100"),
                     0);
    assert_string_equal(err,
                        "offc: warning: --ground with --no-collisions: nothing collides, so nothing meets "
                        "the ground\n");
    expect_near(field(row(out, "1,ball"), 3), 1 - g / 2, 1e-9, "falls through, freely");
    free(out), free(err);
}

/* --contacts as JSON with --format=json, to standard error with '-'. */
static void test_contacts_json(void **state) {
    (void)state;
    const char *ball = tcli_spit("ball.off", ball_off);
    char *out, *err;
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", ball, "--ground", "--format=json", "--contacts=-",
                              "--duration", "1", "--every", "100"),
                     0);
    assert_non_null(strstr(out, "\"every\":100,\"ground\":0,"));
    const char *head = "{\"units\":{\"t\":\"s\",\"point\":\"m\",\"impulse\":\"N s\",\"speed\":\"m/s\","
                       "\"separation\":\"m\"},\n\"contacts\":[\n{\"t\":";
    assert_true(strncmp(err, head, strlen(head)) == 0);
    assert_non_null(strstr(err, ",\"event\":\"begin\",\"a\":\"ball\",\"b\":\"ground\",\"point\":[0,"));
    assert_non_null(strstr(err, "\"normal\":[0,-1,0]"));
    assert_int_equal(count_text(err, "\"event\""), 1);
    assert_string_equal(err + strlen(err) - 3, "}]}\n" + 1);
    free(out), free(err);
}

/* examples/car.off on --ground: full throttle for 4 s, then off.  It drives straight (z, roll,
 * yaw within 1e-6), does not tip onto its nose or tail (pitch within 1e-6 degrees), stays on
 * its wheels at y = 0 (within the contact slop, 1e-4 m), and stops where the closed form says:
 * a = F/m - mu g for 4 s, then v^2 / (2 mu g) (1e-4 relative). */
static void test_car_drives_and_stops(void **state) {
    (void)state;
    char *csv = SIM("examples/car.off", "--ground", "--control", "throttle.trans=1,0,0", "--control",
                    "throttle.trans=0,0,0@4", "--duration", "16", "--every", "100");
    const double g = 9.80665, mu = 0.1, a = 4000.0 / 1200.0 - mu * g, v = 4 * a;
    const double x4 = a * 16 / 2, x_end = x4 + v * v / (2 * mu * g);
    const char *r4 = row(csv, "4,car"), *r16 = row(csv, "16,car");
    expect_near(field(r4, 8), v, 1e-4 * v, "speed at 4 s");
    expect_near(field(r4, 2), x4, 1e-4 * x4, "distance at 4 s");
    expect_near(field(r16, 2), x_end, 1e-4 * x_end, "where it stops");
    expect_near(field(r16, 8), 0, 1e-9, "stopped");
    for (int t = 1; t <= 16; t++) {
        char key[16];
        snprintf(key, sizeof key, "%d,car", t);
        const char *r = row(csv, key);
        expect_near(field(r, 3), 0, 1e-4, "on its wheels");
        expect_near(field(r, 4), 0, 1e-6, "straight");
        for (int k = 5; k <= 7; k++)
            expect_near(field(r, k), 0, 1e-6, "level: no roll, yaw or pitch");
    }
    free(csv);
    /* Without the ground it falls: nothing holds it up. */
    csv = SIM("examples/car.off", "--duration", "1", "--every", "100");
    expect_near(field(row(csv, "1,car"), 3), -g / 2, 1e-9, "falls without the ground");
    free(csv);
}

/* Bad values are refused with exit 2 and a message that says what is expected. */
static void test_contact_usage(void **state) {
    (void)state;
    const char *ball = tcli_spit("ball.off", ball_off);
    char *out, *err, want[512];
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", ball, "--ground=1e999"), 2);
    snprintf(want, sizeof want, "offc: --ground takes a finite height in metres (default 0), not '1e999'\n%s",
             more_info);
    assert_string_equal(err, want);
    assert_string_equal(out, "");
    free(out), free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", ball, "--ground=up"), 2);
    snprintf(want, sizeof want, "offc: --ground takes a finite height in metres (default 0), not 'up'\n%s",
             more_info);
    assert_string_equal(err, want);
    free(out), free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", ball, "--contacts"), 2);
    snprintf(want, sizeof want,
             "offc: --contacts needs a FILE for the contact events ('-': standard error)\n%s", more_info);
    assert_string_equal(err, want);
    free(out), free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", ball, "--contacts=/nonexistent/ev.csv"), 2);
    assert_string_equal(err,
                        "offc: --contacts: cannot write '/nonexistent/ev.csv': No such file or directory\n");
    free(out), free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", ball, "--no-colisions"), 2);
    snprintf(want, sizeof want, "offc: unknown option '--no-colisions'; did you mean '--no-collisions'?\n%s",
             more_info);
    assert_string_equal(err, want);
    free(out), free(err);
}

/* ---- stopped by a signal ---- */

/* How sim_signalled stops a run: the signal, one the child starts ignoring (0: none, else
 * sent first), and when: once stdout has `bytes` (so the run is inside its loop, stdout
 * buffered), or once stderr has `ready` when it is not NULL.  `seconds` is set to the wall
 * time from the signal to the exit. */
typedef struct stop_plan {
    int sig, ignored;
    off_t bytes;
    const char *ready;
    double seconds;
} stop_plan;

static double wall_seconds(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* Whether the run has got as far as the plan waits for. */
static bool run_ready(const stop_plan *plan, const char *out_path, const char *err_path) {
    if (!plan->ready) {
        struct stat st;
        return stat(out_path, &st) == 0 && st.st_size >= plan->bytes;
    }
    char *err = tu_read_file(err_path, NULL);
    bool ready = err && strstr(err, plan->ready);
    free(err);
    return ready;
}

/* Starts offc with argv, its stdout and stderr in scratch files, stops it as the plan says,
 * and returns the exit status, which must be a normal exit, with stdout and stderr in *out and
 * *err.  A run that never gets that far (a minute), or ends first, fails the test. */
static int sim_signalled(stop_plan *plan, char **out, char **err, const char *const *argv) {
    const char *args[32];
    int n = 0;
    args[n++] = tcli_offc;
    for (; argv[n - 1]; n++) {
        assert_true(n < 31);
        args[n] = argv[n - 1];
    }
    args[n] = NULL;
    const char *out_path = at("stdout"), *err_path = at("stderr");
    int fo = open(out_path, O_WRONLY | O_CREAT | O_TRUNC, 0600),
        fe = open(err_path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
    assert_true(fo >= 0 && fe >= 0);
    pid_t pid = spawn_offc(fo, fe, plan->ignored, args);
    close(fo);
    close(fe);
    const struct timespec tick = {0, 5 * 1000 * 1000};
    for (int waited = 0; !run_ready(plan, out_path, err_path); waited++) {
        if (waited == 12000 || waitpid(pid, NULL, WNOHANG) == pid) { /* a minute, or it ended */
            kill(pid, SIGKILL);
            waitpid(pid, NULL, 0);
            fail_msg("offc sim did not get as far as the test waits for before it was stopped");
        }
        nanosleep(&tick, NULL);
    }
    if (plan->ignored) assert_int_equal(kill(pid, plan->ignored), 0);
    double t0 = wall_seconds();
    assert_int_equal(kill(pid, plan->sig), 0);
    int status;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    plan->seconds = wall_seconds() - t0;
    if (!WIFEXITED(status))
        fail_msg("offc sim did not exit: signal %d", WIFSIGNALED(status) ? WTERMSIG(status) : 0);
    *out = tu_read_file(out_path, NULL);
    *err = tu_read_file(err_path, NULL);
    assert_true(*out && *err);
    return WEXITSTATUS(status);
}

/* The stop's line on stderr, which must be all of it: the step it names and its time as text. */
static uint64_t stopped_line(const char *err, const char *signame, char *t, size_t tn) {
    char name[16], rest[128];
    unsigned long long k, steps;
    int end = 0;
    if (sscanf(err, "offc: stopped by %15s after step %llu of %llu, at t=%31s s: %127[^\n]\n%n", name, &k,
               &steps, t, rest, &end) != 5 ||
        err[end] != '\0')
        fail_msg("not the stop's one line:\n%s", err);
    assert_true(tn > 31);
    assert_string_equal(name, signame);
    assert_int_equal(steps, 100000000);
    assert_string_equal(rest, "the output ends with its sample");
    return (uint64_t)k;
}

/* Brackets and braces outside strings balance, and nothing follows the document's end. */
static void expect_json_closed(const char *s) {
    int depth = 0;
    bool in_string = false;
    const char *p = s;
    for (; *p; p++) {
        if (in_string) {
            if (*p == '\\' && p[1])
                p++;
            else if (*p == '"')
                in_string = false;
        } else if (*p == '"') {
            in_string = true;
        } else if (*p == '{' || *p == '[') {
            depth++;
        } else if (*p == '}' || *p == ']') {
            assert_true(--depth >= 0);
            if (depth == 0) break;
        }
    }
    assert_int_equal(depth, 0);
    assert_false(in_string);
    assert_string_equal(p, "}\n");
}

/* SIGTERM stops a long CSV run at a step boundary: exit 143, one line on stderr naming the
 * step, every row whole and in order, the last that step's sample (printed though it is not
 * one of --every's), and the --contacts file closed with what happened up to then. */
static void test_sigterm_stops_csv(void **state) {
    (void)state;
    const char *ball = tcli_spit("ball.off", ball_off);
    char opt[512], *out, *err, t[64];
    snprintf(opt, sizeof opt, "--contacts=%s", at("ev.csv"));
    stop_plan plan = {SIGTERM, 0, 16384, NULL, 0};
    int rc =
        sim_signalled(&plan, &out, &err,
                      (const char *const[]){"sim", ball, "--ground", "--dt", "0.001", "--duration", "100000",
                                            "--every", "7", "--max-output", "none", opt, NULL});
    assert_int_equal(rc, 143);
    uint64_t k = stopped_line(err, "SIGTERM", t, sizeof t);
    expect_near(strtod(t, NULL), (double)k * 0.001, 1e-9, "the time of the step it stopped after");
    assert_true(strncmp(out, csv_header, strlen(csv_header)) == 0);
    assert_int_equal(out[strlen(out) - 1], '\n');
    size_t rows = count_lines(out) - 1;
    assert_int_equal(rows, 1 + k / 7 + (k % 7 != 0));
    const char *line = out + strlen(csv_header);
    for (size_t r = 0; r < rows; r++) {
        uint64_t step = r * 7 < k ? r * 7 : k;
        expect_near(field(line, 0), (double)step * 0.001, 1e-9, "each row at its step");
        const char *nl = strchr(line, '\n');
        size_t commas = 0;
        for (const char *c = line; c < nl; c++)
            commas += *c == ',';
        assert_int_equal(commas, 13);
        if (r + 1 == rows) {
            char last[64];
            field_text(line, 0, last, sizeof last);
            assert_string_equal(last, t);
        }
        line = nl + 1;
    }
    /* 16 KB of rows is more than 0.32 s of steps: the ball has landed, and the file says so. */
    assert_true(k > 320);
    char *ev = tu_read_file(at("ev.csv"), NULL);
    assert_non_null(ev);
    assert_int_equal(count_lines(ev), 2);
    assert_non_null(strstr(ev, ",begin,ball,ground,"));
    assert_int_equal(ev[strlen(ev) - 1], '\n');
    free(ev), free(out), free(err);
}

/* SIGINT stops a JSON run: exit 130, the samples array and the document closed, the stop
 * recorded in it ("stopped": the signal, the step and its time) and on stderr; a SIGTERM the
 * run was started ignoring stays ignored. */
static void test_sigint_stops_json(void **state) {
    (void)state;
    const char *box = tcli_spit("box.off", box_off);
    char *out, *err, t[64], want[256];
    stop_plan plan = {SIGINT, SIGTERM, 16384, NULL, 0};
    int rc = sim_signalled(&plan, &out, &err,
                           (const char *const[]){"sim", box, "--format=json", "--duration", "1000000",
                                                 "--every", "3", "--max-output", "none", NULL});
    assert_int_equal(rc, 130);
    uint64_t k = stopped_line(err, "SIGINT", t, sizeof t);
    expect_near(strtod(t, NULL), (double)k * 0.01, 1e-6, "the time of the step it stopped after");
    expect_json_closed(out);
    snprintf(want, sizeof want,
             "],\n\"frozen\":[],\n\"stopped\":{\"signal\":\"SIGINT\",\"step\":%llu,\"t\":%s}}\n",
             (unsigned long long)k, t);
    assert_string_equal(out + strlen(out) - strlen(want), want);
    assert_int_equal(count_text(out, "\n{\"t\":"), 1 + k / 3 + (k % 3 != 0)); /* the samples */
    snprintf(want, sizeof want, "\n{\"t\":%s,\"object\":\"box\",", t);
    assert_non_null(strstr(out, want));
    free(out), free(err);
}

/* A --realtime run waits for the wall clock at each step: SIGTERM cuts the wait short, so a
 * run of 5 s steps stops at once (after step 0 or 1), not when its step is due. */
static void test_sigterm_stops_realtime(void **state) {
    (void)state;
    const char *box = tcli_spit("box.off", box_off);
    char *out, *err;
    stop_plan plan = {SIGTERM, 0, 0, "offc: dis: t=0 is ", 0};
    int rc = sim_signalled(&plan, &out, &err,
                           (const char *const[]){"sim", box, "--dt", "5", "--duration", "1000", "--every",
                                                 "1", "--dis", "127.0.0.1:9", "--realtime", NULL});
    assert_int_equal(rc, 143);
    if (!(plan.seconds < 4)) fail_msg("stopped %.3f s after SIGTERM: it waited for the step", plan.seconds);
    const char *line = strstr(err, "\noffc: stopped by SIGTERM after step ");
    assert_non_null(line);
    unsigned long long k;
    assert_int_equal(sscanf(line, "\noffc: stopped by SIGTERM after step %llu of 200,", &k), 1);
    assert_true(k <= 1);
    assert_int_equal(count_lines(out), 1 + 1 + k); /* the header, t=0 and the step it stopped after */
    free(out), free(err);
}

int main(int argc, char **argv) {
    (void)argc;
    tcli_init(argv[0], "offc-sim");
#define T(test) cmocka_unit_test_setup_teardown(test, tcli_scratch_setup, tcli_scratch_teardown)
    const struct CMUnitTest tests[] = {
        T(test_csv_free_fall),
        T(test_csv_defaults_and_counts),
        T(test_integrators),
        T(test_json_matches_csv),
        T(test_set_jet_thrust),
        T(test_set_names),
        T(test_gravity_replaces),
        T(test_binary_input_same_output),
        T(test_file_with_errors),
        T(test_frozen_object),
        T(test_usage_errors),
        T(test_help),
        T(test_frames),
        T(test_control_option),
        T(test_explode_option),
        T(test_global_forces_one_name),
        T(test_set_mapped_force),
        T(test_set_file_words),
        T(test_sample_times),
        T(test_many_objects_one_name),
        T(test_output_size_limit),
        T(test_script_option),
        T(test_ground_option),
        T(test_contacts_json),
        T(test_contact_usage),
        T(test_car_drives_and_stops),
        T(test_sigterm_stops_csv),
        T(test_sigint_stops_json),
        T(test_sigterm_stops_realtime),
    };
#undef T
    return cmocka_run_group_tests_name("sim", tests, NULL, NULL);
}
