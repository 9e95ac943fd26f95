/* test_refusals.c - what the runtime says when it refuses (npsoff_runtime_error): every
 * refusal names the field and its value, through the API and through `offc sim`; and the
 * inertia rule is one (common/inertia.h): a tensor lint refuses in a file is exactly one the
 * runtime refuses through its API, with the same words. */
#define _GNU_SOURCE
#include "testcli.h"

#include <float.h>
#include <math.h>

#include "npsoff/compiler.h"
#include "npsoff/formats.h"
#include "npsoff/ir.h"
#include "npsoff/runtime.h"

/* The detail after a call that must fail with `want`: it must hold each of the strings. */
static void refused(npsoff_status got, npsoff_status want, const char *const *needles, int line) {
    const char *d = npsoff_runtime_error();
    assert_non_null(d);
    if (got != want) fail_msg("line %d: status %d, not %d (detail '%s')", line, (int)got, (int)want, d);
    for (; *needles; needles++)
        if (!strstr(d, *needles)) fail_msg("line %d: detail '%s' lacks '%s'", line, d, *needles);
    if (strstr(d, "invalid argument")) fail_msg("line %d: detail '%s'", line, d);
}

#define REFUSED(call, want, ...)                                                                             \
    do {                                                                                                     \
        const char *const needles_[] = {__VA_ARGS__, NULL};                                                  \
        refused((call), (want), needles_, __LINE__);                                                         \
    } while (0)

static npsoff_object_id add_default(npsoff_env *env) {
    npsoff_object_def d = npsoff_object_default_def();
    npsoff_object_id id;
    assert_int_equal(npsoff_env_add_object(env, &d, &id), NPSOFF_OK);
    return id;
}

/* ---- the API ---- */

static void test_api_refusals_name_field_and_value(void **state) {
    (void)state;
    npsoff_env_def ed = npsoff_env_default_def();
    npsoff_env *env = NULL;
    ed.threads = 100;
    REFUSED(npsoff_env_create(&ed, &env), NPSOFF_ERR_ARGUMENT, "threads 100", "at most 64");
    ed = npsoff_env_default_def();
    ed.shard_max_edge = -1;
    REFUSED(npsoff_env_create(&ed, &env), NPSOFF_ERR_ARGUMENT, "shard_max_edge -1 m");
    ed = npsoff_env_default_def();
    ed.threads = 1;
    assert_int_equal(npsoff_env_create(&ed, &env), NPSOFF_OK);

    npsoff_object_def d = npsoff_object_default_def();
    npsoff_object_id id;
    d.mass = 0;
    REFUSED(npsoff_env_add_object(env, &d, &id), NPSOFF_ERR_ARGUMENT, "mass 0 kg", "positive");
    d = npsoff_object_default_def();
    d.elasticity = 1.5;
    REFUSED(npsoff_env_add_object(env, &d, &id), NPSOFF_ERR_ARGUMENT, "elasticity 1.5");
    d = npsoff_object_default_def();
    d.position[1] = NAN;
    REFUSED(npsoff_env_add_object(env, &d, &id), NPSOFF_ERR_ARGUMENT, "position (0, nan, 0) m");
    d = npsoff_object_default_def();
    d.linear_velocity_lower[0] = 5, d.linear_velocity_upper[0] = 1;
    REFUSED(npsoff_env_add_object(env, &d, &id), NPSOFF_ERR_ARGUMENT, "linear_velocity_lower (5, -inf, -inf)",
            "linear_velocity_upper (1, inf, inf)");
    d = npsoff_object_default_def();
    d.inertia[2][2] = 100;
    REFUSED(npsoff_env_add_object(env, &d, &id), NPSOFF_ERR_ARGUMENT, "inertia (1, 1, 100; 0, 0, 0) kg m^2",
            "triangle inequality");

    id = add_default(env);
    const double bad[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 100}};
    REFUSED(npsoff_object_set_inertia(env, id, bad), NPSOFF_ERR_ARGUMENT,
            "inertia (1, 1, 100; 0, 0, 0) kg m^2",
            "principal moment 100 exceeds the sum of the other two, 2");
    const double negative[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, -1}};
    REFUSED(npsoff_object_set_inertia(env, id, negative), NPSOFF_ERR_ARGUMENT, "not positive definite",
            "principal moments (-1, 1, 1)");
    const double skew[3][3] = {{1, 0.5, 0}, {0, 1, 0}, {0, 0, 1}};
    REFUSED(npsoff_object_set_inertia(env, id, skew), NPSOFF_ERR_ARGUMENT, "not symmetric");
    const double zero[3][3] = {{0}};
    REFUSED(npsoff_object_set_inertia(env, id, zero), NPSOFF_ERR_ARGUMENT, "not positive definite",
            "point mass");
    REFUSED(npsoff_object_set_mass(env, id, -2, (const double[3]){0, 0, 0}), NPSOFF_ERR_ARGUMENT,
            "mass -2 kg");
    REFUSED(npsoff_object_set_elasticity(env, id, -0.5), NPSOFF_ERR_ARGUMENT, "elasticity -0.5");
    REFUSED(npsoff_object_set(env, id, NPSOFF_WORLD_CENTER_OF_MASS, (const double[3]){0, 0, 0}),
            NPSOFF_ERR_ARGUMENT, "world_center_of_mass is read-only");
    assert_int_equal(npsoff_object_set(env, id, NPSOFF_POSITION_LOWER, (const double[3]){0, 0, 0}),
                     NPSOFF_OK);
    REFUSED(npsoff_object_set(env, id, NPSOFF_POSITION_UPPER, (const double[3]){-1, 0, 0}),
            NPSOFF_ERR_ARGUMENT, "position_upper (-1, 0, 0)", "below the lower bound (0, 0, 0)");
    REFUSED(npsoff_object_set_quaternion(env, id, (const double[4]){0, 0, 0, 0}), NPSOFF_ERR_ARGUMENT,
            "quaternion (0, 0, 0, 0)");
    REFUSED(npsoff_env_step(env, -0.01), NPSOFF_ERR_ARGUMENT, "dt -0.01 s");
    REFUSED(npsoff_env_step(env, INFINITY), NPSOFF_ERR_ARGUMENT, "dt inf s");

    npsoff_force_def f = npsoff_force_default_def();
    f.direction[0] = 0;
    npsoff_force_id fid;
    REFUSED(npsoff_object_add_force(env, id, &f, &fid), NPSOFF_ERR_ARGUMENT, "force direction (0, 0, 0)");
    f = npsoff_force_default_def();
    f.duration = 0;
    REFUSED(npsoff_object_add_force(env, id, &f, &fid), NPSOFF_ERR_ARGUMENT, "force duration 0 s");
    f = npsoff_force_default_def();
    assert_int_equal(npsoff_object_add_force(env, id, &f, &fid), NPSOFF_OK);
    REFUSED(npsoff_force_set_magnitude(env, fid, NAN), NPSOFF_ERR_ARGUMENT, "force magnitude nan N");
    REFUSED(npsoff_force_set_magnitude_range(env, fid, 5, 1), NPSOFF_ERR_ARGUMENT, "5 to 1 N");

    npsoff_global_def g = npsoff_global_default_def();
    g.acceleration = -9.8;
    REFUSED(npsoff_env_add_global(env, &g, NULL), NPSOFF_ERR_ARGUMENT, "gravity acceleration -9.8 m/s^2");
    g = npsoff_global_default_def();
    g.type = NPSOFF_DRAG;
    g.quadratic_drag = -1;
    REFUSED(npsoff_env_add_global(env, &g, NULL), NPSOFF_ERR_ARGUMENT, "quadratic drag -1");

    npsoff_explosion_def x = npsoff_explosion_default_def();
    x.magnitude = NAN;
    REFUSED(npsoff_env_explode(env, &x, NULL), NPSOFF_ERR_ARGUMENT, "explosion magnitude nan N");
    x.magnitude = INFINITY;
    REFUSED(npsoff_env_explode(env, &x, NULL), NPSOFF_ERR_ARGUMENT, "explosion magnitude inf N");
    x = npsoff_explosion_default_def();
    x.duration = -1;
    REFUSED(npsoff_env_explode(env, &x, NULL), NPSOFF_ERR_ARGUMENT, "explosion duration -1 s");

    npsoff_control_def c = npsoff_control_default_def();
    c.rotation[0] = 1; /* outside its range of zero */
    REFUSED(npsoff_object_add_control(env, id, &c, NULL), NPSOFF_ERR_ARGUMENT,
            "control rotation (1, 0, 0) rad");

    npsoff_integrator integ;
    REFUSED(npsoff_integrator_parse("rk5", &integ), NPSOFF_ERR_NOT_FOUND, "integrator 'rk5'");

    /* A stale handle says so; a success leaves the last refusal as it was. */
    assert_int_equal(npsoff_env_remove_object(env, id), NPSOFF_OK);
    REFUSED(npsoff_object_set_elasticity(env, id, 0.5), NPSOFF_ERR_STALE, "object handle is null or stale");
    REFUSED(npsoff_force_set_magnitude(env, fid, 1), NPSOFF_ERR_STALE, "force handle");
    assert_int_equal(npsoff_env_step(env, 0.01), NPSOFF_OK);
    assert_non_null(strstr(npsoff_runtime_error(), "force handle"));
    npsoff_env_destroy(env);
}

/* An object made from an IR: a refused force or control is named. */
static void test_ir_refusals_name_the_part(void **state) {
    (void)state;
    const char *text = "defunits dimension meters force newtons mass kilograms defend\n"
                       "defphysics mass_amount 10 inertia 1 1 1 0 0 0 defend\n"
                       "defforce engine force_direction 1 0 0 force_magnitude 5 defend\n";
    npsoff_diags *sink = npsoff_diags_new(0);
    npsoff_ir *ir = NULL;
    npsoff_status cst = npsoff_compile_buffer("t.off", text, strlen(text), NULL, sink, &ir);
    for (uint32_t i = 0; cst != NPSOFF_OK && i < npsoff_diags_count(sink); i++)
        fprintf(stderr, "%s\n", npsoff_diags_get(sink, i)->message);
    assert_int_equal(cst, NPSOFF_OK);
    npsoff_diags_free(sink);
    assert_int_equal(ir->nforces, 1);
    npsoff_env *env = NULL;
    assert_int_equal(npsoff_env_create(NULL, &env), NPSOFF_OK);
    ir->forces[0].duration = -1;
    REFUSED(npsoff_env_add_ir(env, ir, 0, NULL), NPSOFF_ERR_ARGUMENT, "force 'engine': force duration -1 s");
    ir->forces[0].duration = 0.1;
    ir->physics.mass = 0;
    REFUSED(npsoff_env_add_ir(env, ir, 0, NULL), NPSOFF_ERR_ARGUMENT, "mass 0 kg");
    ir->physics.mass = 10;
    npsoff_object_id id;
    assert_int_equal(npsoff_env_add_ir(env, ir, 0, &id), NPSOFF_OK); /* the environment owns it now */
    npsoff_env_destroy(env);

    /* A global force of a name the environment has, defined otherwise: which one, and why. */
    const char *grav = "defunits dimension meters force newtons mass kilograms defend\n"
                       "defphysics mass_amount 10 inertia 1 1 1 0 0 0 defend\n"
                       "defglobalforce g force_type gravity acceleration %s defend\n";
    char text2[512];
    assert_int_equal(npsoff_env_create(NULL, &env), NPSOFF_OK);
    for (int k = 0; k < 2; k++) {
        snprintf(text2, sizeof text2, grav, k ? "3.7" : "9.8");
        sink = npsoff_diags_new(0);
        ir = NULL;
        assert_int_equal(npsoff_compile_buffer("g.off", text2, strlen(text2), NULL, sink, &ir), NPSOFF_OK);
        npsoff_diags_free(sink);
        npsoff_status st = npsoff_env_add_ir(env, ir, NPSOFF_ADD_GLOBAL_FORCES, NULL);
        if (k == 0) {
            assert_int_equal(st, NPSOFF_OK);
        } else {
            REFUSED(st, NPSOFF_ERR_CONFLICT,
                    "global force 'g' is already in the environment, defined otherwise");
            npsoff_ir_free(ir);
        }
    }
    npsoff_env_destroy(env);
}

/* ---- one inertia rule ---- */

/* Whether lint refuses `inertia XX YY ZZ XY XZ YZ` stated in a file (impossible-inertia, or
 * bad-mass for a moment that is not positive). */
static bool lint_refuses(const double t[6]) {
    char text[512];
    snprintf(text, sizeof text,
             "defunits dimension meters force newtons mass kilograms defend\n"
             "defphysics mass_amount 10 inertia %.17g %.17g %.17g %.17g %.17g %.17g defend\n",
             t[0], t[1], t[2], t[3], t[4], t[5]);
    npsoff_diags *sink = npsoff_diags_new(0);
    npsoff_ir *ir = NULL;
    npsoff_status st = npsoff_compile_buffer("t.off", text, strlen(text), NULL, sink, &ir);
    int n = count_rule(sink, "impossible-inertia") + count_rule(sink, "bad-mass");
    if ((st == NPSOFF_OK) != (n == 0)) {
        for (uint32_t i = 0; i < npsoff_diags_count(sink); i++)
            fprintf(stderr, "%s\n", npsoff_diags_get(sink, i)->message);
    }
    npsoff_diags_free(sink);
    npsoff_ir_free(ir);
    assert_true((st == NPSOFF_OK) == (n == 0));
    return n > 0;
}

static void test_one_inertia_rule(void **state) {
    (void)state;
    /* xx yy zz xy xz yz, the tensor's own entries (products negated), as files write them */
    static const double tensors[][6] = {
        {1, 1, 1, 0, 0, 0},                   /* a sphere */
        {1, 1, 2, 0, 0, 0},                   /* a flat plate: the triangle inequality with equality */
        {1, 1, 2.000000001, 0, 0, 0},         /* within the tolerance */
        {1, 1, 2.01, 0, 0, 0},                /* beyond it */
        {1, 1, 100, 0, 0, 0},                 /* the issue's */
        {0, 1, 1, 0, 0, 0},                   /* a rod: degenerate */
        {1, 1, 1, 2, 0, 0},                   /* not positive definite */
        {1, 1.75, 1.75, 0, 0, 0.75},          /* fine on the diagonal, but it is diag(1, 1, 2.5) turned 45
                                                 degrees about X: its principal moments break the rule */
        {1, 1.75, 1.75, 0, 0, -0.75},         /* likewise, the other sign */
        {3, 4, 5, -0.5, 0.2, -0.1},           /* a possible tensor with products */
        {35000, 210000, 185000, -1500, 0, 0}, /* the jet's */
    };
    static const bool impossible[] = {false, false, false, true, true, true, true, true, true, false, false};
    npsoff_env *env = NULL;
    assert_int_equal(npsoff_env_create(NULL, &env), NPSOFF_OK);
    npsoff_object_id id = add_default(env);
    for (size_t i = 0; i < sizeof tensors / sizeof tensors[0]; i++) {
        const double *t = tensors[i];
        const double m[3][3] = {{t[0], t[3], t[4]}, {t[3], t[1], t[5]}, {t[4], t[5], t[2]}};
        bool lint = lint_refuses(t);
        npsoff_status st = npsoff_object_set_inertia(env, id, m);
        if (lint != impossible[i] || (st != NPSOFF_OK) != impossible[i])
            fail_msg("tensor %zu: lint %s, runtime %s (%s), expected %s", i, lint ? "refuses" : "accepts",
                     st == NPSOFF_OK ? "accepts" : "refuses", npsoff_runtime_error(),
                     impossible[i] ? "both refuse" : "both accept");
        if (st != NPSOFF_OK) assert_non_null(strstr(npsoff_runtime_error(), "inertia ("));
    }
    npsoff_env_destroy(env);
}

/* ---- through offc sim ---- */

/* A compiled box whose IR is then changed, written as .offb: the runtime refuses what the
 * loader accepts, and offc sim says what. */
static const char *offb_with(const char *name, void (*change)(npsoff_ir *)) {
    const char *text = "defunits dimension meters force newtons mass kilograms defend\n"
                       "defphysics mass_amount 10 inertia 2 2 2 0 0 0 defend\n";
    npsoff_diags *sink = npsoff_diags_new(0);
    npsoff_ir *ir = NULL;
    assert_int_equal(npsoff_compile_buffer("t.off", text, strlen(text), NULL, sink, &ir), NPSOFF_OK);
    npsoff_diags_free(sink);
    change(ir);
    void *data = NULL;
    size_t size = 0;
    assert_int_equal(npsoff_write_binary(ir, NULL, &data, &size, NULL, NULL), NPSOFF_OK);
    const char *path = at(name);
    tcli_write(path, data, size);
    npsoff_free(data);
    npsoff_ir_free(ir);
    return path;
}

static void impossible_tensor(npsoff_ir *ir) { ir->physics.inertia[2][2] = 100; }
static void massless(npsoff_ir *ir) { ir->physics.mass = 0; }

static void sim_says(const char *path, const char *want) {
    const char *argv[] = {"sim", path, "--duration", "0.1", NULL};
    char *out = NULL, *err = NULL;
    int rc = tcli_run(NULL, &out, &err, argv);
    assert_int_not_equal(rc, 0);
    if (!strstr(err, want)) fail_msg("offc sim said '%s', not '%s'", err, want);
    assert_null(strstr(err, "invalid argument"));
    free(out);
    free(err);
}

static void test_sim_prints_the_detail(void **state) {
    (void)state;
    sim_says(offb_with("tensor.offb", impossible_tensor), "cannot simulate '" /* path */);
    sim_says(offb_with("tensor2.offb", impossible_tensor),
             "inertia (2, 2, 100; 0, 0, 0) kg m^2 breaks the triangle inequality");
    sim_says(offb_with("massless.offb", massless), "mass 0 kg: must be positive and finite");
    /* A refused step or explosion from the command line says why too. */
    const char *box = tcli_spit("box.off", "defunits dimension meters force newtons mass kilograms defend\n"
                                           "defphysics mass_amount 10 inertia 2 2 2 0 0 0 defend\n");
    const char *argv[] = {"sim", box, "--duration", "0.1", "--explode", "0,0,0,1e308", NULL};
    char *out = NULL, *err = NULL;
    assert_int_equal(tcli_run(NULL, &out, &err, argv), 0);
    assert_null(strstr(err, "invalid argument"));
    free(out);
    free(err);
}

int main(int argc, char **argv) {
    (void)argc;
    tcli_init(argv[0], "offc-refusals");
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_api_refusals_name_field_and_value),
        cmocka_unit_test(test_ir_refusals_name_the_part),
        cmocka_unit_test(test_one_inertia_rule),
        cmocka_unit_test_setup_teardown(test_sim_prints_the_detail, tcli_scratch_setup,
                                        tcli_scratch_teardown),
    };
    int rc = cmocka_run_group_tests_name("refusals", tests, NULL, NULL);
    npsoff_shutdown();
    return rc;
}
