/* test_stages.c - every stage agrees (issue 11): what lint accepts the runtime accepts; the
 * defaults are one table that the language tables, the compiler, the writer and the runtime
 * read; one conversion routine, so that a file normalised into SI compiles to the doubles the
 * original compiles to; numbers that overflow or underflow on the way are said to; an object
 * with nothing to weigh stands in as a documented sphere; bounding volumes enclose the solids
 * that are weighed; and a stated tensor with the aerospace sign of its products is caught.
 *
 * The IR comparison, the example list and the random object generator are test_ascii.c's. */
#define _GNU_SOURCE /* testcli.h: mkdtemp, nftw */
#define TEST_ASCII_SHARED_ONLY
#include "test_ascii.c"

#include "testcli.h"

#include "lang.h"
#include "npsoff/defaults.h"
#include "npsoff/runtime.h"

/* ---- helpers ---- */

/* Compiles text; the sink is the caller's (NULL: a fresh one, freed here). */
static npsoff_status compile_with(const char *name, const char *text, size_t len, npsoff_diags *sink,
                                  npsoff_ir **out) {
    npsoff_diags *s = sink ? sink : npsoff_diags_new(0);
    assert_non_null(s);
    npsoff_status st = npsoff_compile_buffer(name, text, len, NULL, s, out);
    if (!sink) npsoff_diags_free(s);
    return st;
}

static npsoff_ir *compile_ok(const char *text) {
    npsoff_ir *ir = NULL;
    npsoff_diags *s = npsoff_diags_new(0);
    npsoff_status st = compile_with("t.off", text, strlen(text), s, &ir);
    if (st != NPSOFF_OK) {
        char buf[4096];
        npsoff_diags_sort(s);
        render_all(s, buf, sizeof buf);
        fail_msg("does not compile (%s):\n%s\n%s", npsoff_status_string(st), text, buf);
    }
    npsoff_diags_free(s);
    return ir;
}

/* Lints text; the number of diagnostics of `rule`, and (when message is set) that one of them
 * contains it. */
static void expect_rule(const char *text, const char *rule, int count, const char *message) {
    npsoff_diags *s = npsoff_diags_new(0);
    assert_int_equal(npsoff_lint_buffer("t.off", text, strlen(text), NULL, s, NULL), NPSOFF_OK);
    npsoff_diags_sort(s);
    int n = count_rule(s, rule);
    bool found = !message;
    for (int k = 0; !found && k < n; k++)
        found = strstr(find_rule(s, rule, k)->message, message) != NULL;
    if (n != count || !found) {
        char buf[4096];
        render_all(s, buf, sizeof buf);
        fail_msg("wanted %d [%s]%s%s in:\n%s\ngot:\n%s", count, rule, message ? " saying " : "",
                 message ? message : "", text, buf);
    }
    npsoff_diags_free(s);
}

/* Adds a compiled object to a fresh environment, with its global forces, as `offc sim` does. */
static npsoff_status runtime_accepts(npsoff_ir *ir) {
    npsoff_env *env = NULL;
    assert_int_equal(npsoff_env_create(NULL, &env), NPSOFF_OK);
    npsoff_status st = npsoff_env_add_ir(env, ir, NPSOFF_ADD_GLOBAL_FORCES, NULL);
    if (st != NPSOFF_OK) npsoff_ir_free(ir); /* on success the environment owns it */
    npsoff_env_destroy(env);
    return st;
}

#define UNITS_SI "defunits dimension meters force newtons mass kilograms defend\n"

/* ======== one table of defaults ======== */

/* The language tables show the table's values, as the table spells them. */
static void test_defaults_fields_show_the_table(void **state) {
    (void)state;
    static const struct {
        lang_kw ctx, kw;
        const char *text;
    } shown[] = {
        {KW_DEFPHYSICS, KW_DENSITY, "1000 kg/m^3"},
        {KW_DEFPHYSICS, KW_ELASTICITY, "0.5"},
        {KW_DEFFORCE, KW_FORCE_DURATION, "0.1 s"},
        {KW_DEFGLOBALFORCE, KW_ACCELERATION, "9.80665 m/s^2"},
        {KW_DEFGLOBALFORCE, KW_FORCE_DIRECTION, "0 -1 0"},
        {KW_DEFMATERIAL, KW_AMBIENT, "0.2 0.2 0.2"},
        {KW_DEFMATERIAL, KW_DIFFUSE, "0.8 0.8 0.8"},
        {KW_DEFLIGHT, KW_POSITION, "0 0 1 0"},
        {KW_DEFLIGHT, KW_SPOT_CUTOFF, "180 degrees"},
        {KW_DEFCYLINDER, KW_QUALITY, "64"},
        {KW_DEFSPHERE, KW_QUALITY, "128"},
        {KW_DEFBOX, KW_QUALITY, "6"},
        {KW_DEFCONE, KW_AXIS, "0 1 0"},
    };
    for (size_t i = 0; i < sizeof shown / sizeof *shown; i++) {
        const lang_field *f = lang_field_find(shown[i].ctx, shown[i].kw);
        assert_non_null(f);
        assert_string_equal(f->default_text, shown[i].text);
    }
    /* ... and the numbers in that text are the table's. */
    assert_true(strtod(lang_field_find(KW_DEFFORCE, KW_FORCE_DURATION)->default_text, NULL) ==
                npsoff_default.force_duration);
    assert_true(strtod(lang_field_find(KW_DEFGLOBALFORCE, KW_ACCELERATION)->default_text, NULL) ==
                npsoff_default.gravity_acceleration);
    assert_true(strtod(lang_field_find(KW_DEFPHYSICS, KW_DENSITY)->default_text, NULL) ==
                npsoff_default.density);
}

/* The compiler fills the table's values, the writer leaves out what equals them, and the
 * runtime's own default definitions start from them. */
static void test_defaults_every_stage_reads_the_table(void **state) {
    (void)state;
    npsoff_ir *ir =
        compile_ok(UNITS_SI "defphysics mass_amount 1 defend\n"
                            "defforce boom force_type deforming force_direction 1 0 0 defend\n"
                            "defglobalforce g force_type gravity defend\n"
                            "defmaterial m defend deflight l defend deflmodel lm defend\n"
                            "setmaterial m setlight l setlmodel lm\n"
                            "defcylinder radius 1 height 1 defend defcone radius 1 height 1 defend\n"
                            "defsphere radius 1 defend defbox size 1 1 1 defend\n");
    const npsoff_defaults *t = &npsoff_default;
    assert_true(ir->forces[0].duration == t->force_duration);
    assert_true(ir->global_forces[0].acceleration == t->gravity_acceleration);
    assert_memory_equal(ir->global_forces[0].direction, t->global_direction, sizeof t->global_direction);
    assert_memory_equal(ir->materials[0].ambient, t->material_ambient, sizeof t->material_ambient);
    assert_memory_equal(ir->materials[0].diffuse, t->material_diffuse, sizeof t->material_diffuse);
    assert_true(ir->materials[0].alpha == t->material_alpha);
    assert_memory_equal(ir->lights[0].color, t->light_color, sizeof t->light_color);
    assert_memory_equal(ir->lights[0].position, t->light_position, sizeof t->light_position);
    assert_memory_equal(ir->lights[0].spot_direction, t->light_spot_direction,
                        sizeof t->light_spot_direction);
    assert_true(ir->lights[0].spot_cutoff == 3.141592653589793); /* 180 degrees */
    assert_memory_equal(ir->lmodels[0].ambient, t->lmodel_ambient, sizeof t->lmodel_ambient);
    assert_true(ir->lmodels[0].attenuation[0] == t->lmodel_attenuation);
    assert_true(ir->primitives[0].quality == (uint32_t)t->cylinder_quality);
    assert_true(ir->primitives[1].quality == (uint32_t)t->cone_quality);
    assert_true(ir->primitives[2].quality == (uint32_t)t->sphere_quality);
    assert_true(ir->primitives[3].quality == (uint32_t)t->box_quality);
    assert_memory_equal(ir->primitives[0].axis, t->primitive_axis, sizeof t->primitive_axis);
    assert_true(ir->physics.elasticity == t->elasticity);
    assert_true(ir->physics.computed & NPSOFF_COMPUTED_ELASTICITY);

    /* The canonical text says none of them: each equals its default. */
    char *text = write_text(ir, NULL);
    static const char *const absent[] = {
        "force_duration", "acceleration", "ambient",     "diffuse", "alpha", "color",      "position",
        "spot_direction", "spot_cutoff",  "attenuation", "quality", "axis",  "elasticity", "density"};
    for (size_t i = 0; i < sizeof absent / sizeof *absent; i++)
        if (strstr(text, absent[i]))
            fail_msg("the canonical text writes the default '%s':\n%s", absent[i], text);
    npsoff_free(text);
    npsoff_ir_free(ir);

    /* The runtime's definitions made by hand start from the same values. */
    assert_true(npsoff_force_default_def().duration == t->force_duration);
    assert_true(npsoff_explosion_default_def().duration == t->force_duration);
    npsoff_global_def g = npsoff_global_default_def();
    assert_true(g.acceleration == t->gravity_acceleration);
    assert_memory_equal(g.direction, t->global_direction, sizeof g.direction);
}

/* ======== what lint accepts, the runtime accepts ======== */

/* The objects of issue 11 item 2, and the shapes around them. */
static const struct {
    const char *name, *text;
} edge_objects[] = {
    {"crate (physics only, README)", "/* crate.off - a crate, measured in feet. */\n"
                                     "defunits dimension feet force lbf mass slugs defend\n"
                                     "defphysics location 0 3 0 linear 10 0 0 mass_amount 2.5 defend\n"},
    {"lines only", "defline 2 0 0 0 1 0 0\ndefline 3 0 0 0 0 1 0 0 0 1\n"},
    {"lines with a mass", UNITS_SI "defphysics mass_amount 3 defend\ndefline 2 0 0 0 1 0 0\n"},
    {"empty", ""},
    {"comments only", "/* nothing here */\n  /* or here */\n"},
    {"units only", UNITS_SI},
    {"gravity only", UNITS_SI "defglobalforce g force_type gravity defend\n"},
    {"materials only", UNITS_SI "defmaterial red diffuse 1 0 0 defend\nsetmaterial red\n"},
    {"physics-only with a stated tensor",
     UNITS_SI "defphysics mass_amount 5 inertia 1 2 2.5 0.1 0 0 defend\n"},
    {"a flat plate (Izz = Ixx + Iyy)", UNITS_SI "defpoly 0 0 1 4 0 0 0 1 0 0 1 1 0 0 1 0\n"},
    {"a long thin rod", UNITS_SI "defcylinder radius 0.001 height 10 quality 5 defend\n"},
    {"primitives at their lowest quality", UNITS_SI "defcylinder radius 1 height 2 quality 5 defend defcone "
                                                    "radius 1 height 1 quality 4 center 3 0 0 defend\n"
                                                    "defsphere radius 0.5 quality 8 center 0 3 0 defend\n"},
    {"a force on a stated mass",
     UNITS_SI "defphysics mass_amount 2 defend\ndefforce f force_direction 0 1 0 defend\n"},
    {"a small stated mass", UNITS_SI "defphysics mass_amount 1e-6 density 1e-9 defend\n"},
    {"a tiny stand-in sphere (moments 1.5e-301 kg m^2)",
     UNITS_SI "defphysics mass_amount 1e-300 density 1e-300 defend\n"},
    {"open geometry", UNITS_SI "defphysics location 0 1 0 defend\ndefpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\n"},
};

static void test_lint_clean_means_runtime_accepts_edges(void **state) {
    (void)state;
    for (size_t i = 0; i < sizeof edge_objects / sizeof *edge_objects; i++) {
        npsoff_ir *ir = NULL;
        const char *text = edge_objects[i].text;
        npsoff_status st = compile_with("t.off", text, strlen(text), NULL, &ir);
        if (st != NPSOFF_OK)
            fail_msg("%s: does not compile (%s)", edge_objects[i].name, npsoff_status_string(st));
        st = runtime_accepts(ir);
        if (st != NPSOFF_OK)
            fail_msg("%s: lint accepts it, the runtime refuses it (%s)", edge_objects[i].name,
                     npsoff_status_string(st));
    }
}

/* What the runtime would refuse, lint refuses by rule. */
static void test_lint_refuses_what_the_runtime_would(void **state) {
    (void)state;
    /* mass 0, stated or for want of anything to weigh */
    expect_rule(UNITS_SI "defphysics mass_amount 0 defend\n", "bad-mass", 1, "'mass_amount' is 0");
    expect_rule(UNITS_SI "defphysics location 0 0 0 defend\ndefline 2 0 0 0 1 0 0\n", "no-mass", 1,
                "nothing to weigh (only lines, which have no mass)");
    expect_rule(UNITS_SI "defforce f force_direction 1 0 0 defend\n", "no-mass", 1, "the object has forces");
    /* a tensor that is only semi-definite (the runtime's test is strict) */
    expect_rule(UNITS_SI "defphysics mass_amount 1 inertia 1 1 2 1 0 0 defend\n", "impossible-inertia", 1,
                "not positive definite");
    /* moments whose reciprocals overflow (the shared rule, common/inertia.h: a tiny tensor the
     * runtime can still invert, a stand-in sphere of 1e-300 kg, is taken by both) */
    expect_rule(UNITS_SI "defphysics mass_amount 1 inertia 1e-310 1e-310 1e-310 0 0 0 defend\n",
                "impossible-inertia", 1, "too small for a double");
    /* a mass whose reciprocal overflows */
    expect_rule(UNITS_SI "defphysics mass_amount 1e-310 defend\ndefbox size 1 1 1 defend\n", "bad-mass", 1,
                "its reciprocal overflows");
    /* keys that are increasing as written but meet in SI */
    expect_rule(
        "defunits dimension millimeters defend\n"
        "defphysics mass_amount 1 defend defforce f force_direction 1 0 0 defend defcontrol c defend\n"
        "defmapping m object c force f key_translation x 5e-324 0 0 0 0 0 0 "
        "key_translation x 1e-323 0 0 0 0 0 0 defend\n",
        "bad-number", 2, "underflows to 0 when converted to SI units");
}

/* Every example, every golden input and 200 random objects: when it compiles, the runtime
 * takes it. */
static void check_accepted(const char *name, const char *text, size_t len, size_t *compiled) {
    npsoff_ir *ir = NULL;
    if (compile_with(name, text, len, NULL, &ir) != NPSOFF_OK) return;
    (*compiled)++;
    npsoff_status st = runtime_accepts(ir);
    if (st != NPSOFF_OK)
        fail_msg("%s: lint accepts it, the runtime refuses it (%s)", name, npsoff_status_string(st));
}

static void collect_golden(const char *dir, char ***paths, size_t *n) {
    DIR *d = opendir(dir);
    if (!d) fail_msg("cannot open %s", dir);
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        if (e->d_name[0] == '.') continue;
        char path[1024];
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        size_t len = strlen(e->d_name);
        if (len > 4 && strcmp(e->d_name + len - 4, ".off") == 0) {
            *paths = realloc(*paths, (*n + 1) * sizeof **paths);
            (*paths)[(*n)++] = strdup(path);
        } else if (!strchr(e->d_name, '.')) {
            collect_golden(path, paths, n);
        }
    }
    closedir(d);
}

static void test_lint_clean_means_runtime_accepts_files(void **state) {
    (void)state;
    size_t n, compiled = 0;
    char **paths = example_paths(&n);
    for (size_t i = 0; i < n; i++) {
        size_t len;
        char *text = tu_read_file(paths[i], &len);
        check_accepted(paths[i], text, len, &compiled);
        free(text);
    }
    free_paths(paths, n);
    assert_int_equal(compiled, n); /* every example compiles */

    char **golden = NULL;
    size_t ng = 0;
    collect_golden("tests/golden", &golden, &ng);
    assert_true(ng > 50);
    for (size_t i = 0; i < ng; i++) {
        size_t len;
        char *text = tu_read_file(golden[i], &len);
        check_accepted(golden[i], text, len, &compiled);
        free(text);
    }
    free_paths(golden, ng);

    for (uint64_t seed = 0; seed < RANDOM_OBJECTS; seed++) {
        size_t len;
        char *text = gen_object(RANDOM_SEED + seed, &len);
        char name[64];
        snprintf(name, sizeof name, "random-%llu.off", (unsigned long long)(RANDOM_SEED + seed));
        size_t before = compiled;
        check_accepted(name, text, len, &compiled);
        if (compiled == before) fail_msg("%s does not compile", name);
        free(text);
    }
}

/* ======== one conversion ======== */

/* Normalised into SI, a file compiles to the doubles the original compiles to, bit for bit. */
static void normalise_then_compile(const char *name, const char *text, size_t len) {
    npsoff_ir *original = NULL, *normalised = NULL;
    if (compile_with(name, text, len, NULL, &original) != NPSOFF_OK) fail_msg("%s does not compile", name);
    npsoff_normalise_target si;
    npsoff_normalise_target_si(&si);
    npsoff_diags *s = npsoff_diags_new(0);
    char *out = NULL;
    size_t out_len = 0;
    npsoff_status st = npsoff_normalise_buffer(name, text, len, &si, s, &out, &out_len);
    npsoff_diags_free(s);
    if (st != NPSOFF_OK) fail_msg("%s: normalise failed (%s)", name, npsoff_status_string(st));
    if (compile_with(name, out, out_len, NULL, &normalised) != NPSOFF_OK)
        fail_msg("%s: the normalised text does not compile:\n%s", name, out);
    char what[300];
    snprintf(what, sizeof what, "%s normalised to SI, then compiled, against compiled", name);
    expect_ir_equal(what, original, normalised, CMP_SKIP_SOURCE);
    npsoff_normalise_free(out);
    npsoff_ir_free(original);
    npsoff_ir_free(normalised);
}

static void test_normalise_then_compile_is_compile(void **state) {
    (void)state;
    size_t n;
    char **paths = example_paths(&n);
    for (size_t i = 0; i < n; i++) {
        size_t len;
        char *text = tu_read_file(paths[i], &len);
        normalise_then_compile(paths[i], text, len);
        free(text);
    }
    free_paths(paths, n);
    for (uint64_t seed = 0; seed < RANDOM_OBJECTS; seed++) {
        size_t len;
        char *text = gen_object(RANDOM_SEED + seed, &len);
        char name[64];
        snprintf(name, sizeof name, "random-%llu.off", (unsigned long long)(RANDOM_SEED + seed));
        normalise_then_compile(name, text, len);
        free(text);
    }
    /* The crate of the README: 2.5 slugs is the double nearest 36.4847573430159120735 kg, both
     * ways (it was 36.48475734301591 through convert and 36.484757343015914 through normalise). */
    const char *crate = edge_objects[0].text;
    normalise_then_compile("crate.off", crate, strlen(crate));
    npsoff_ir *ir = compile_ok(crate);
    assert_true(ir->physics.mass == 36.484757343015914);
    assert_true(ir->physics.location[1] == 0.9144);
    npsoff_ir_free(ir);
}

/* ======== overflow and underflow are said ======== */

static void test_underflow_and_overflow_are_named(void **state) {
    (void)state;
    /* in the scanner */
    expect_rule(UNITS_SI "defphysics density 1e-400 defend defbox size 1 1 1 defend\n", "bad-number", 1,
                "number '1e-400' underflows to 0");
    expect_rule(UNITS_SI "defphysics density 1e-400 defend defbox size 1 1 1 defend\n", "bad-mass", 0, NULL);
    expect_rule(UNITS_SI "defphysics location 0 -0.0e-999 0 defend\n", "bad-number", 0, NULL); /* a zero */
    expect_rule(UNITS_SI "defphysics mass_amount 1e400 defend\n", "non-finite", 1, "too large to be finite");
    /* in lowering: the conversion to SI */
    expect_rule("defunits mass slugs defend\ndefphysics mass_amount 1e308 defend\n", "non-finite", 1,
                "'mass_amount' 1e+308 overflows a double when converted to SI units (mass)");
    expect_rule("defunits mass grams defend\ndefphysics mass_amount 5e-324 defend\n", "bad-number", 1,
                "'mass_amount' 4.94066e-324 underflows to 0 when converted to SI units (mass)");
    expect_rule("defunits dimension miles defend\ndefphysics mass_amount 1 defend\n"
                "defpoly 0 0 1 3  0 0 0  1e306 0 0  0 1 0\n",
                "non-finite", 1, "a vertex coordinate overflows a double when converted to SI units");
    expect_rule("defunits dimension feet force lbf defend\nsetthreshold break 1e308 bend 1\n"
                "defbox size 1 1 1 defend\n",
                "non-finite", 1, "'setthreshold' 1e+308 overflows a double");
    /* in what is computed: a density too high for the volume */
    expect_rule(UNITS_SI "defphysics density 1e300 defend defbox size 1e10 1e10 1e10 defend\n", "non-finite",
                1, "the object's mass is infinite");
}

/* ======== nothing to weigh ======== */

static void test_nothing_to_weigh_stands_in_as_a_sphere(void **state) {
    (void)state;
    const double pi = 3.14159265358979323846;
    /* The crate: its stated mass as a solid sphere at the default density. */
    npsoff_ir *ir = compile_ok(edge_objects[0].text);
    const npsoff_physics *p = &ir->physics;
    double m = p->mass, r = cbrt(3 * m / (4 * pi * 1000));
    assert_true(fabs(p->inertia[0][0] - 0.4 * m * r * r) <= 1e-12 * p->inertia[0][0]);
    assert_true(p->inertia[0][0] == p->inertia[1][1] && p->inertia[1][1] == p->inertia[2][2]);
    assert_true(p->inertia[0][1] == 0 && p->inertia[0][2] == 0 && p->inertia[1][2] == 0);
    assert_true(p->computed & NPSOFF_COMPUTED_INERTIA);
    assert_false(p->computed & NPSOFF_COMPUTED_MASS);
    assert_true(fabs(p->sphere_radius - r) <= 1e-12 * r);
    assert_true(fabs(p->bv_vertical - 2 * r) <= 1e-12 * r);
    npsoff_ir_free(ir);

    /* Nothing at all: the sphere of npsoff_default.standin_radius, 4.18879 kg at 1000 kg/m^3. */
    ir = compile_ok("");
    p = &ir->physics;
    r = npsoff_default.standin_radius;
    assert_true(fabs(p->mass - 4 * pi * r * r * r / 3 * 1000) <= 1e-12 * p->mass);
    assert_true(fabs(p->inertia[1][1] - 0.4 * p->mass * r * r) <= 1e-12 * p->inertia[1][1]);
    assert_true(p->computed & NPSOFF_COMPUTED_MASS);
    assert_true(p->box_min[0] == -r && p->box_max[2] == r && p->sphere_radius == r);
    npsoff_ir_free(ir);

    /* About a stated centre of mass, at a stated density; the lines are bounded too. */
    ir = compile_ok(UNITS_SI "defphysics mass_amount 8 density 2000 mass_center 5 0 0 defend\n"
                             "defline 2 0 0 0 1 0 0\n");
    p = &ir->physics;
    r = cbrt(3 * 8 / (4 * pi * 2000));
    assert_true(fabs(p->inertia[2][2] - 0.4 * 8 * r * r) <= 1e-12 * p->inertia[2][2]);
    assert_true(p->box_min[0] == 0 && fabs(p->box_max[0] - (5 + r)) <= 1e-12);
    assert_true(fabs(p->box_max[1] - r) <= 1e-12);
    npsoff_ir_free(ir);

    /* An empty file is said to be one, and only that. */
    expect_rule("", "empty-object", 1, "the file defines nothing: it is empty");
    expect_rule("/* a comment */\n", "empty-object", 1, "it has only comments and white space");
    expect_rule("/* a comment */\n", "missing-units", 0, NULL);
    expect_rule(UNITS_SI, "empty-object", 0, NULL);
    expect_rule("/* never closed\n", "empty-object", 0, NULL);
}

/* The density the object has: its mass over what is weighed. */
static void test_density_is_the_objects(void **state) {
    (void)state;
    npsoff_ir *ir = compile_ok(UNITS_SI "defphysics mass_amount 463 defend defbox size 1 1 1 defend\n");
    assert_true(ir->physics.density == 463);
    assert_true(ir->physics.computed & NPSOFF_COMPUTED_DENSITY);
    npsoff_ir_free(ir);
    size_t len;
    char *text = tu_read_file("examples/jet.off", &len);
    ir = compile_clean("examples/jet.off", text, len);
    assert_true(ir->physics.closed);
    assert_true(fabs(ir->physics.density - ir->physics.mass / ir->physics.volume) <=
                1e-12 * ir->physics.density);
    assert_true(ir->physics.density < 500); /* not the default 1000 */
    free(text);
    npsoff_ir_free(ir);
}

/* ======== bounding volumes enclose what is weighed ======== */

static void expect_inside(const npsoff_physics *p, const double q[3], const char *what) {
    const double tol = 1e-12 * (1 + p->sphere_radius);
    for (int k = 0; k < 3; k++)
        if (q[k] < p->box_min[k] - tol || q[k] > p->box_max[k] + tol)
            fail_msg("%s: (%g, %g, %g) is outside the bounding box along %c", what, q[0], q[1], q[2],
                     "XYZ"[k]);
    double d[3] = {q[0] - p->sphere_center[0], q[1] - p->sphere_center[1], q[2] - p->sphere_center[2]};
    if (sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) > p->sphere_radius + tol)
        fail_msg("%s: (%g, %g, %g) is outside the bounding sphere", what, q[0], q[1], q[2]);
}

/* Points of the exact solid's rim (cylinder and cone: both discs; sphere: its surface). */
static void test_bounds_enclose_the_weighed_solid(void **state) {
    (void)state;
    const double pi = 3.14159265358979323846;
    static const char *const texts[] = {
        UNITS_SI "defcylinder radius 1 height 2 quality 5 defend\n",
        UNITS_SI "defcylinder radius 0.5 height 3 quality 5 axis 0.6 0 0.8 center 1 2 3 defend\n",
        UNITS_SI "defcone radius 2 height 1 quality 4 axis 0 0.6 0.8 defend\n",
        UNITS_SI "defsphere radius 1.5 quality 8 center -1 0 1 defend\n",
    };
    for (size_t t = 0; t < sizeof texts / sizeof *texts; t++) {
        npsoff_ir *ir = compile_ok(texts[t]);
        const npsoff_primitive *pr = &ir->primitives[0];
        const npsoff_physics *p = &ir->physics;
        /* an orthonormal frame about the axis */
        double a[3] = {pr->axis[0], pr->axis[1], pr->axis[2]}, u[3], v[3];
        double ref[3] = {fabs(a[0]) < 0.9 ? 1 : 0, fabs(a[0]) < 0.9 ? 0 : 1, 0};
        u[0] = a[1] * ref[2] - a[2] * ref[1], u[1] = a[2] * ref[0] - a[0] * ref[2],
        u[2] = a[0] * ref[1] - a[1] * ref[0];
        double ul = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
        for (int k = 0; k < 3; k++)
            u[k] /= ul;
        v[0] = a[1] * u[2] - a[2] * u[1], v[1] = a[2] * u[0] - a[0] * u[2], v[2] = a[0] * u[1] - a[1] * u[0];
        for (int i = 0; i < 720; i++) {
            double th = 2 * pi * i / 720, q[3];
            if (pr->type == NPSOFF_SPHERE) {
                double ph = pi * (i % 37) / 36;
                for (int k = 0; k < 3; k++)
                    q[k] = pr->center[k] + pr->radius * (sin(ph) * cos(th) * (k == 0) +
                                                         sin(ph) * sin(th) * (k == 2) + cos(ph) * (k == 1));
                expect_inside(p, q, texts[t]);
                continue;
            }
            for (int k = 0; k < 3; k++)
                q[k] = pr->center[k] + pr->radius * (cos(th) * u[k] + sin(th) * v[k]);
            expect_inside(p, q, texts[t]);
            if (pr->type == NPSOFF_CYLINDER) {
                for (int k = 0; k < 3; k++)
                    q[k] += pr->height * a[k];
                expect_inside(p, q, texts[t]);
            }
        }
        /* and tightly: the box is the solid's own (the drawn prism reaches less far) */
        if (t == 0) {
            assert_true(p->box_min[0] == -1 && p->box_max[0] == 1 && p->box_min[2] == -1 &&
                        p->box_max[2] == 1);
            assert_true(fabs(p->sphere_radius - sqrt(2.0)) <= 1e-15);
            assert_true(fabs(p->mass - 1000 * pi * 2) <= 1e-9); /* pi r^2 h, not the prism */
        }
        npsoff_ir_free(ir);
    }
}

/* ======== the sign of products of inertia ======== */

/* Two cubes on the diagonal x = y: integral of x y dm > 0, so the tensor's Ixy is negative. */
#define DIAGONAL UNITS_SI "defbox size 1 1 1 center 1 1 0 defend defbox size 1 1 1 center -1 -1 0 defend\n"

static void test_inertia_product_sign(void **state) {
    (void)state;
    npsoff_ir *ir = compile_ok(DIAGONAL);
    assert_true(ir->physics.inertia[0][1] < 0);
    double ixx = ir->physics.inertia[0][0], iyy = ir->physics.inertia[1][1], izz = ir->physics.inertia[2][2];
    double ixy = ir->physics.inertia[0][1];
    npsoff_ir_free(ir);
    char text[512];
    /* The geometry's own tensor: nothing to say. */
    snprintf(text, sizeof text, DIAGONAL "defphysics inertia %.17g %.17g %.17g %.17g 0 0 defend\n", ixx, iyy,
             izz, ixy);
    expect_rule(text, "inertia-product-sign", 0, NULL);
    /* The aerospace sign: said, with the fix. */
    snprintf(text, sizeof text, DIAGONAL "defphysics inertia %.17g %.17g %.17g %.17g 0 0 defend\n", ixx, iyy,
             izz, -ixy);
    expect_rule(text, "inertia-product-sign", 1, "the opposite sign");
    /* A small product (under 1% of its moments) may have either sign. */
    snprintf(text, sizeof text, DIAGONAL "defphysics inertia %.17g %.17g %.17g %.17g 0 0 defend\n", ixx, iyy,
             izz, -0.001 * ixx);
    expect_rule(text, "inertia-product-sign", 0, NULL);
    /* Without geometry there is nothing to compare with. */
    expect_rule(UNITS_SI "defphysics mass_amount 1 inertia 1 1 1 0.3 0 0 defend\n", "inertia-product-sign", 0,
                NULL);
}

/* ======== offc info ======== */

/* Several files, as lint takes them: each shown in turn, the errors of one on stderr, the
 * exit status the worst; JSON one object per line. */
static void test_info_takes_several_files(void **state) {
    (void)state;
    tcli_spit("crate.off", edge_objects[0].text);
    tcli_spit("bad.off", UNITS_SI "defphysics mass_amount -1 defend\n");
    char crate[PATH_MAX], bad[PATH_MAX];
    snprintf(crate, sizeof crate, "%s", at("crate.off"));
    snprintf(bad, sizeof bad, "%s", at("bad.off"));
    char *out, *err;
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "info", crate, bad, "examples/jet.off"), 1);
    char *second = strstr(out, "\n\nexamples/jet.off\n");
    assert_non_null(second);
    assert_true(strncmp(out, crate, strlen(crate)) == 0);
    assert_null(strstr(out, "bad.off"));
    assert_non_null(strstr(err, "'mass_amount' is -1; it must be positive [bad-mass]"));
    /* what the user asks next: the density the jet has, its state, bounds, forces, controls */
    assert_non_null(strstr(
        second, "\n  density          462.722 kg/m^3  (computed: mass_amount over the volume weighed)\n"));
    assert_non_null(strstr(second, "\n  linear velocity  150 0 0 m/s (object frame)\n"));
    assert_non_null(
        strstr(second, "\n                   linear velocity: x [0, 600], y [-200, 200], z [-50, 50] m/s\n"));
    assert_non_null(
        strstr(second, "origin within -5.66 -0.15 -0.55 to -5.16 -0.15 -0.55 m, magnitude 0 to 80000 N\n"));
    assert_non_null(
        strstr(second, "\n    throttle             translation 0 0 0 m, from 0 0 0 to 0.1 0 0 m\n"));
    assert_non_null(
        strstr(second, "\n    pedals_rudder        pedals -> rudder: matrices rot_to_force_vector\n"));
    /* the crate says how its inertia came about */
    assert_non_null(strstr(out, "(computed: nothing to weigh, a solid sphere of radius 0.205751 m)\n"));
    free(out), free(err);

    assert_int_equal(TCLI_RUN(NULL, &out, &err, "info", "--format=json", crate, "examples/jet.off"), 0);
    char *nl = strchr(out, '\n');
    assert_non_null(nl);
    assert_true(out[0] == '{' && nl[-1] == '}' && nl[1] == '{');
    assert_int_equal(strchr(nl + 1, '\n')[1], '\0'); /* two lines, two objects */
    assert_non_null(strstr(out, "\"stand_in\":{\"shape\":\"sphere\",\"radius\":0.20575052447917566}"));
    /* no placeholder for the bend spring: the runtime computes it, and says how */
    assert_null(strstr(out, "\"bend_stiffness\":0"));
    assert_non_null(strstr(out, "\"bend_spring\":{\"frequency\":10,\"damping_ratio\":1}"));
    assert_non_null(strstr(out, "\"magnitude_low\":0,\"magnitude_high\":80000"));
    free(out), free(err);
}

static int setup(void **state) { return testutil_cmocka_alloc(state); }
static int teardown(void **state) {
    npsoff_shutdown();
    return testutil_libc_alloc(state);
}

int main(int argc, char **argv) {
    (void)argc;
    tcli_init(argv[0], "offc-stages");
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults_fields_show_the_table),
        cmocka_unit_test(test_defaults_every_stage_reads_the_table),
        cmocka_unit_test(test_lint_clean_means_runtime_accepts_edges),
        cmocka_unit_test(test_lint_refuses_what_the_runtime_would),
        cmocka_unit_test(test_lint_clean_means_runtime_accepts_files),
        cmocka_unit_test(test_normalise_then_compile_is_compile),
        cmocka_unit_test(test_underflow_and_overflow_are_named),
        cmocka_unit_test(test_nothing_to_weigh_stands_in_as_a_sphere),
        cmocka_unit_test(test_density_is_the_objects),
        cmocka_unit_test(test_bounds_enclose_the_weighed_solid),
        cmocka_unit_test(test_inertia_product_sign),
        cmocka_unit_test_setup_teardown(test_info_takes_several_files, tcli_scratch_setup,
                                        tcli_scratch_teardown),
    };
    return cmocka_run_group_tests_name("stages", tests, setup, teardown);
}
