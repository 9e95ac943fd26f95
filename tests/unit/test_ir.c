/* test_ir.c - the IR pass: SI conversion, name resolution, computed defaults and the lint
 * rules that need them, checked against closed forms. */
#include "testutil.h"

#include <math.h>

#include "npsoff/compiler.h"
#include "npsoff/ir.h"

static npsoff_diags *sink;
static npsoff_ir *ir;

static int teardown(void **state) {
    (void)state;
    npsoff_ir_free(ir);
    ir = NULL;
    npsoff_diags_free(sink);
    sink = NULL;
    return 0;
}

/* Compiles text that must compile; returns the IR. */
static npsoff_ir *compile(const char *text) {
    npsoff_ir_free(ir);
    npsoff_diags_free(sink);
    sink = npsoff_diags_new(0);
    assert_non_null(sink);
    npsoff_status st = npsoff_compile_buffer("t.off", text, strlen(text), NULL, sink, &ir);
    if (st != NPSOFF_OK) {
        char buf[4096];
        npsoff_diags_sort(sink);
        render_all(sink, buf, sizeof buf);
        fail_msg("compile failed (%d):\n%s", st, buf);
    }
    assert_non_null(ir);
    return ir;
}

static void near(double got, double want, double rel) {
    double tol = rel * (fabs(want) > 1 ? fabs(want) : 1);
    if (!(fabs(got - want) <= tol)) fail_msg("%.17g is not %.17g (tolerance %g)", got, want, tol);
}

#define CUBE(s)                                                                                              \
    "defpmesh cube vertices 8  -" s " -" s " -" s "  " s " -" s " -" s "  " s " " s " -" s "  -" s " " s     \
    " -" s "  -" s " -" s " " s "  " s " -" s " " s "  " s " " s " " s "  -" s " " s " " s "\n"              \
    " faces 6  4 0 3 2 1  4 4 5 6 7  4 0 1 5 4  4 2 3 7 6  4 1 2 6 5  4 0 4 7 3 defend\n"

static void test_cube_defaults(void **state) {
    (void)state;
    compile(UNITS "defphysics density 700 defend\n" CUBE("0.5"));
    const npsoff_physics *p = &ir->physics;
    near(p->volume, 1, 1e-12);
    near(p->surface_area, 6, 1e-12);
    assert_true(p->closed);
    near(p->mass, 700, 1e-12);
    for (int k = 0; k < 3; k++)
        near(p->center_of_mass[k], 0, 1e-12);
    near(p->inertia[0][0], 700.0 / 6, 1e-12);
    near(p->inertia[1][1], 700.0 / 6, 1e-12);
    near(p->inertia[0][1], 0, 1e-12);
    near(p->sphere_radius, sqrt(3) / 2, 1e-12);
    near(p->bv_longitude, 1, 1e-12);
    near(p->viewpoint[1], 0.5, 1e-12);
    near(p->elasticity, 0.5, 0);
    assert_int_equal(p->computed &
                         (NPSOFF_COMPUTED_MASS | NPSOFF_COMPUTED_INERTIA | NPSOFF_COMPUTED_VIEWPOINT),
                     NPSOFF_COMPUTED_MASS | NPSOFF_COMPUTED_INERTIA | NPSOFF_COMPUTED_VIEWPOINT);
    assert_false(p->computed & NPSOFF_COMPUTED_DENSITY);
    assert_int_equal(ir->nvertices, 8);
    assert_int_equal(ir->npolygons, 6);
}

/* Far from the origin the integrals lose nothing: same inertia to 1e-9. */
static void test_far_away_box_keeps_precision(void **state) {
    (void)state;
    compile(UNITS
            "defphysics density 1 defend\n"
            "defpmesh vertices 8  9999.5 -0.5 -0.5  10000.5 -0.5 -0.5  10000.5 0.5 -0.5  9999.5 0.5 -0.5"
            "  9999.5 -0.5 0.5  10000.5 -0.5 0.5  10000.5 0.5 0.5  9999.5 0.5 0.5\n"
            " faces 6  4 0 3 2 1  4 4 5 6 7  4 0 1 5 4  4 2 3 7 6  4 1 2 6 5  4 0 4 7 3 defend\n");
    near(ir->physics.mass, 1, 1e-12);
    near(ir->physics.center_of_mass[0], 10000, 1e-12);
    near(ir->physics.inertia[0][0], 1.0 / 6, 1e-9);
    near(ir->physics.inertia[1][1], 1.0 / 6, 1e-9);
}

/* Units: a 1 ft cube of 1 slug, in SI. */
static void test_units_to_si(void **state) {
    (void)state;
    compile(
        "defunits dimension feet force lbf mass slug defend\n"
        "defphysics mass_amount 1 linear 10 0 0 defend\n"
        "defforce thrust force_origin 1 0 0 force_direction 1 0 0 force_magnitude 2 defend\n" CUBE("0.5"));
    near(ir->units.length_to_si, 0.3048, 1e-12);
    near(ir->physics.mass, 14.593902937206364, 1e-9);
    near(ir->physics.linear[0], 3.048, 1e-12);
    near(ir->vertices[0][0], -0.1524, 1e-12);
    near(ir->physics.volume, 0.3048 * 0.3048 * 0.3048, 1e-12);
    near(ir->forces[0].origin[0], 0.3048, 1e-12);
    near(ir->forces[0].magnitude, 2 * 4.4482216152605, 1e-12);
    /* inertia of a cube: m a^2 / 6 */
    near(ir->physics.inertia[2][2], 14.593902937206364 * 0.3048 * 0.3048 / 6, 1e-9);
    assert_string_equal(ir->units.length, "feet");
}

static void test_mass_amount_scales_inertia_and_given_center_shifts(void **state) {
    (void)state;
    compile(UNITS "defphysics mass_amount 60 mass_center 0 0.1 0 defend\n" CUBE("0.5"));
    near(ir->physics.mass, 60, 1e-12);
    near(ir->physics.center_of_mass[1], 0.1, 1e-12);
    /* parallel axis: Ixx = m/6 + m d^2 with d = 0.1 along Y; Iyy unchanged */
    near(ir->physics.inertia[0][0], 10 + 60 * 0.01, 1e-12);
    near(ir->physics.inertia[1][1], 10, 1e-12);
    assert_false(ir->physics.computed & NPSOFF_COMPUTED_MASS);
    assert_false(ir->physics.computed & NPSOFF_COMPUTED_CENTER_OF_MASS);
    assert_true(ir->physics.computed & NPSOFF_COMPUTED_INERTIA);
}

static void test_primitives_are_analytic(void **state) {
    (void)state;
    compile(UNITS "defphysics density 1 defend\n"
                  "defsphere radius 2 center 0 0 0 quality 64 defend\n"
                  "defcone radius 1 height 4 center 10 0 0 axis 0 1 0 quality 16 defend\n");
    const double pi = acos(-1.0);
    double vs = 4.0 / 3 * pi * 8, vc = pi * 1 * 4 / 3;
    near(ir->physics.volume, vs + vc, 1e-12);
    near(ir->physics.mass, vs + vc, 1e-12);
    /* centre of mass: the cone's is a quarter of its height above its base */
    near(ir->physics.center_of_mass[0], 10 * vc / (vs + vc), 1e-12);
    near(ir->physics.center_of_mass[1], 1 * vc / (vs + vc), 1e-12);
    assert_int_equal(ir->nprimitives, 2);
    assert_true(ir->primitives[0].npolygons <= 64);
    assert_true(ir->primitives[1].npolygons <= 16);
}

static void test_open_mesh_uses_shell_and_warns(void **state) {
    (void)state;
    compile(UNITS "defphysics density 1000 defend\n"
                  "defpmesh lid vertices 4  0 0 0  1 0 0  1 0 1  0 0 1 faces 1  4 0 3 2 1 defend\n");
    assert_int_equal(count_rule(sink, "open-geometry"), 1);
    assert_false(ir->physics.closed);
    /* a 1 m^2 shell 1 cm thick at 1000 kg/m^3 */
    near(ir->physics.mass, 10, 1e-12);
    near(ir->physics.volume, 0, 0);
}

/* A tetrahedron with one face flipped: the edge is named, and the shell model is used. */
static void test_flipped_face_names_edge(void **state) {
    (void)state;
    compile(UNITS "defphysics density 1000 defend\n"
                  "defpmesh tet vertices 4  0 0 0  1 0 0  0 1 0  0 0 1\n"
                  " faces 4  3 0 2 1  3 0 1 3  3 1 2 3  3 0 3 2\n"
                  "defend\n");
    npsoff_diags_free(sink);
    sink = npsoff_diags_new(0);
    npsoff_ir_free(ir);
    ir = NULL;
    /* the same mesh with its last face reversed */
    static const char flipped[] = UNITS "defphysics density 1000 defend\n"
                                        "defpmesh tet vertices 4  0 0 0  1 0 0  0 1 0  0 0 1\n"
                                        " faces 4  3 0 2 1  3 0 1 3  3 1 2 3  3 0 2 3\n"
                                        "defend\n";
    assert_int_equal(npsoff_compile_buffer("t.off", flipped, sizeof flipped - 1, NULL, sink, &ir), NPSOFF_OK);
    const npsoff_diag *d = find_rule(sink, "open-geometry", 0);
    assert_non_null(d);
    assert_string_equal(d->message,
                        "mesh 'tet' does not form a closed surface: the edge from (0, 0, 0) to (0, 1, 0) "
                        "is traversed twice in the same direction (a polygon is flipped)");
    assert_false(ir->physics.closed);
    /* shell: the four faces' area, 1 cm thick, 1000 kg/m^3 */
    double area = 1.5 + sqrt(3) / 2;
    near(ir->physics.mass, area * 0.01 * 1000, 1e-12);
}

static void test_state_resolution_and_thresholds(void **state) {
    (void)state;
    compile("defunits dimension meters force kip defend\n"
            "defmaterial red diffuse 1 0 0 defend defmaterial blue diffuse 0 0 1 defend\n"
            "setmaterial blue setthreshold break 2 bend 1\n"
            "defpoly 0 0 1 3  0 0 0  1 0 0  0 1 0\n"
            "setmaterial red\n"
            "defpoly 0 0 -1 3  0 0 0  0 1 0  1 0 0\n");
    assert_int_equal(ir->npolygons, 2);
    assert_int_equal(ir->nvertices, 3); /* shared corners are stored once */
    assert_string_equal(ir->materials[ir->polygons[0].material].name, "blue");
    assert_string_equal(ir->materials[ir->polygons[1].material].name, "red");
    near(ir->polygons[0].break_threshold, 2 * 4448.2216152605, 1e-12); /* kip per m^2 */
    near(ir->polygons[1].normal[2], -1, 1e-15);
}

/* A stated normal is normalised whatever its length: squares that overflow or underflow made
 * it zero, and a zero normal with a negative zero in it did not survive the binary format
 * (found by fuzz_write: text -> binary -> text changed '0 0 -0' to '0 0 0'). */
static void test_huge_and_tiny_normals(void **state) {
    (void)state;
    compile("defpoly 1e301 0 -1 3  0 0 0  0 1 0  0 0 1\n"
            "defpoly 0 -1e-200 0 3  0 0 0  0 0 1  1 0 0\n"
            "defpoly 0 0 3e-160 3  0 0 0  1 0 0  0 1 0\n"
            "defpoly 0 0 2 3  0 0 0  1 0 0  0 1 0\n");
    assert_int_equal(ir->npolygons, 4);
    const double want[4][3] = {{1, 0, -1e-301}, {0, -1, 0}, {0, 0, 1}, {0, 0, 1}};
    for (int i = 0; i < 4; i++)
        for (int k = 0; k < 3; k++) {
            double got = ir->polygons[i].normal[k];
            if (!(fabs(got - want[i][k]) <= 1e-15 * fabs(want[i][k])) || signbit(got) != signbit(want[i][k]))
                fail_msg("polygon %d: normal[%d] is %.17g, not %.17g", i, k, got, want[i][k]);
        }
}

static void test_errors_give_no_ir(void **state) {
    (void)state;
    sink = npsoff_diags_new(0);
    static const char text[] = UNITS "defphysics elasticity 2 defend\n";
    assert_int_equal(npsoff_compile_buffer("t.off", text, sizeof text - 1, NULL, sink, &ir),
                     NPSOFF_ERR_INVALID);
    assert_null(ir);
    assert_int_equal(count_rule(sink, "bad-elasticity"), 1);
}

static void test_impossible_inertia_and_small_bounds(void **state) {
    (void)state;
    sink = npsoff_diags_new(0);
    static const char bad[] =
        UNITS "defphysics mass_amount 1 inertia 1 1 3 0 0 0 defend\ndefbox size 1 1 1 defend\n";
    assert_int_equal(npsoff_compile_buffer("t.off", bad, sizeof bad - 1, NULL, sink, &ir),
                     NPSOFF_ERR_INVALID);
    assert_int_equal(count_rule(sink, "impossible-inertia"), 1);
    /* A moment equal to the sum of the others is the limit (a flat plate): allowed. */
    compile(UNITS
            "defphysics mass_amount 1 inertia 1 1 2 0 0 0 bv_radius 0.8 defend\ndefbox size 1 1 1 defend\n");
    assert_int_equal(count_rule(sink, "impossible-inertia"), 0);
    assert_int_equal(count_rule(sink, "bounds-too-small"), 1);
    near(ir->physics.sphere_radius, 0.8, 0); /* the given value is kept */
}

static void test_verbose_notes_stand_alone(void **state) {
    (void)state;
    sink = npsoff_diags_new(0);
    npsoff_lint_options o = {.verbose = true};
    static const char text[] = UNITS "defbox size 1 2 3 defend\n";
    assert_int_equal(npsoff_lint_buffer("t.off", text, sizeof text - 1, &o, sink, NULL), NPSOFF_OK);
    const npsoff_diag *d = find_rule(sink, "computed-value", 0);
    assert_null(d); /* notes are not counted by find_rule: look directly */
    uint32_t notes = 0;
    for (uint32_t i = 0; i < npsoff_diags_count(sink); i++) {
        const npsoff_diag *n = npsoff_diags_get(sink, i);
        assert_int_equal(n->severity, NPSOFF_SEV_NOTE);
        assert_false(n->attached);
        notes++;
    }
    assert_int_equal(notes, 3);
    assert_string_equal(npsoff_diags_get(sink, 0)->message,
                        "mass computed from the geometry: 6000 kg (6 m^3 at 1000 kg/m^3)");
    assert_int_equal(npsoff_diags_errors(sink) + npsoff_diags_warnings(sink), 0);
}

/* Key poses in feet, pounds-force and degrees come out in metres, newtons and radians, in the
 * order written, in one array shared by the mappings, with the axis each follows. */
static void test_mapping_keys_in_si(void **state) {
    (void)state;
    compile("defunits dimension feet force lbf angle degrees defend\n"
            "defphysics mass_amount 1 defend\n" /* forces need a mass: nothing else is weighed */
            "defcontrol stick rotation_lower 0 0 -30 rotation_upper 0 0 30 defend\n"
            "defcontrol throttle translation_upper 0.5 0 0 defend\n"
            "defforce thrust force_direction 1 0 0 defend\n"
            "defforce lift force_direction 0 1 0 defend\n"
            "defmapping m0 object stick force lift trans_to_force_vector 1 0 0 0 0 0 0 0 0 defend\n"
            "defmapping m1 object stick force thrust\n"
            "  key_rotation pitch -30  1 2 3  10 0 0\n"
            "  key_rotation pitch 0  0 0 0  0 0 0\n"
            "  key_rotation pitch 30  -1 -2 -3  0 -10 0\n"
            "defend\n"
            "defmapping m2 object throttle force thrust\n"
            "  key_translation x 0  0 0 0  0 0 0  key_translation x 0.5  0 0 0  100 0 0\n"
            "defend\n"
            "defmapping m3 object throttle force lift rot_to_force_vector 0 0 0 0 0 0 0 0 1 defend\n");
    const double ft = 0.3048, lbf = 4.4482216152605, deg = acos(-1.0) / 180;
    /* The values are part of the binary format: they must never change. */
    assert_int_equal(NPSOFF_KEY_NONE, 0);
    assert_int_equal(NPSOFF_KEY_ROT_ROLL, 1);
    assert_int_equal(NPSOFF_KEY_ROT_YAW, 2);
    assert_int_equal(NPSOFF_KEY_ROT_PITCH, 3);
    assert_int_equal(NPSOFF_KEY_TRANS_X, 4);
    assert_int_equal(NPSOFF_KEY_TRANS_Y, 5);
    assert_int_equal(NPSOFF_KEY_TRANS_Z, 6);
    assert_int_equal(ir->nmappings, 4);
    assert_int_equal(ir->nkeys, 5);
    const npsoff_mapping *m0 = &ir->mappings[0], *m1 = &ir->mappings[1], *m2 = &ir->mappings[2];
    assert_int_equal(m0->key_axis, NPSOFF_KEY_NONE);
    assert_int_equal(m0->nkeys, 0);
    assert_int_equal(m0->first_key, 0);
    /* A matrix mapping after keyed ones owns no keys either: first_key 0, not the count. */
    assert_int_equal(ir->mappings[3].key_axis, NPSOFF_KEY_NONE);
    assert_int_equal(ir->mappings[3].nkeys, 0);
    assert_int_equal(ir->mappings[3].first_key, 0);
    near(m0->trans_to_force_vector[0], lbf / ft, 1e-15);
    assert_int_equal(m1->key_axis, NPSOFF_KEY_ROT_PITCH);
    assert_int_equal(m1->first_key, 0);
    assert_int_equal(m1->nkeys, 3);
    assert_int_equal(m2->key_axis, NPSOFF_KEY_TRANS_X);
    assert_int_equal(m2->first_key, 3);
    assert_int_equal(m2->nkeys, 2);
    const npsoff_mapping_key *k = ir->keys;
    near(k[0].value, -30 * deg, 1e-15);
    near(k[0].origin[0], 1 * ft, 1e-15);
    near(k[0].origin[1], 2 * ft, 1e-15);
    near(k[0].origin[2], 3 * ft, 1e-15);
    near(k[0].vector[0], 10 * lbf, 1e-15);
    near(k[0].vector[1], 0, 0);
    near(k[1].value, 0, 0);
    near(k[2].value, 30 * deg, 1e-15);
    near(k[2].origin[2], -3 * ft, 1e-15);
    near(k[2].vector[1], -10 * lbf, 1e-15);
    near(k[3].value, 0, 0);
    near(k[4].value, 0.5 * ft, 1e-15);
    near(k[4].vector[0], 100 * lbf, 1e-15);
    /* Keys are not matrices: a keyed mapping's matrices stay zero. */
    for (int e = 0; e < 9; e++)
        near(m1->rot_to_force_vector[e], 0, 0);
    assert_int_equal(count_rule(sink, "repeated-field"), 0);
}

/* Bend constants: converted when given (zero damping is given, not computed), else 0 with their
 * computed bits set for the runtime. */
static void test_bend_spring_in_si(void **state) {
    (void)state;
    const uint32_t both = NPSOFF_COMPUTED_BEND_STIFFNESS | NPSOFF_COMPUTED_BEND_DAMPING;
    assert_int_equal(NPSOFF_COMPUTED_BEND_STIFFNESS, 1u << 8);
    assert_int_equal(NPSOFF_COMPUTED_BEND_DAMPING, 1u << 9);
    compile("defunits dimension feet force lbf defend\n"
            "defphysics mass_amount 1 bend_stiffness 100 bend_damping 2 defend\n" CUBE("0.5"));
    near(ir->physics.bend_stiffness, 100 * 4.4482216152605 / 0.3048, 1e-15);
    near(ir->physics.bend_damping, 2 * 4.4482216152605 / 0.3048, 1e-15);
    assert_int_equal(ir->physics.computed & both, 0);
    compile(UNITS "defphysics mass_amount 1 bend_damping 0 defend\n" CUBE("0.5"));
    near(ir->physics.bend_stiffness, 0, 0);
    near(ir->physics.bend_damping, 0, 0);
    assert_int_equal(ir->physics.computed & both, NPSOFF_COMPUTED_BEND_STIFFNESS);
    compile(UNITS CUBE("0.5"));
    near(ir->physics.bend_stiffness, 0, 0);
    near(ir->physics.bend_damping, 0, 0);
    assert_int_equal(ir->physics.computed & both, both);
}

/* Out of memory at every allocation of a compile with key poses: NPSOFF_ERR_NOMEM and no IR,
 * or an IR with every key in place; never a crash (ASan and valgrind watch for leaks). */
static int fail_after;
static void *failing_malloc(size_t n, void *u) {
    (void)u;
    return fail_after-- > 0 ? malloc(n) : NULL;
}
static void *failing_realloc(void *p, size_t n, void *u) {
    (void)u;
    return fail_after-- > 0 ? realloc(p, n) : NULL;
}
static void failing_free(void *p, void *u) {
    (void)u;
    free(p);
}

static void test_keys_out_of_memory(void **state) {
    (void)state;
    static const char text[] =
        UNITS "defphysics mass_amount 1 bend_damping 3 defend\n"
              "defcontrol c rotation_upper 10 0 0 defend defforce f force_direction 1 0 0 defend\n"
              "defmapping m object c force f key_rotation roll 0 0 0 0 0 0 0\n"
              "  key_rotation roll 5 1 0 0 2 0 0  key_rotation roll 10 0 0 0 1 0 0 defend\n";
    static const npsoff_allocator failing = {failing_malloc, failing_realloc, failing_free, NULL};
    bool finished = false;
    for (int k = 0; k < 2000 && !finished; k++) {
        sink = npsoff_diags_new(0);
        assert_non_null(sink);
        fail_after = k;
        npsoff_set_allocator(&failing);
        npsoff_status st = npsoff_compile_buffer("t.off", text, sizeof text - 1, NULL, sink, &ir);
        npsoff_set_allocator(NULL);
        if (st == NPSOFF_OK) {
            assert_int_equal(ir->nkeys, 3);
            assert_int_equal(ir->mappings[0].key_axis, NPSOFF_KEY_ROT_ROLL);
            near(ir->keys[1].origin[0], 1, 0);
            near(ir->keys[2].value, 10 * acos(-1.0) / 180, 1e-15);
            near(ir->physics.bend_damping, 3, 0);
            finished = true;
        } else {
            assert_int_equal(st, NPSOFF_ERR_NOMEM);
            assert_null(ir);
        }
        npsoff_ir_free(ir);
        ir = NULL;
        npsoff_diags_free(sink);
        sink = NULL;
    }
    assert_true(finished);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_teardown(test_cube_defaults, teardown),
        cmocka_unit_test_teardown(test_huge_and_tiny_normals, teardown),
        cmocka_unit_test_teardown(test_far_away_box_keeps_precision, teardown),
        cmocka_unit_test_teardown(test_units_to_si, teardown),
        cmocka_unit_test_teardown(test_mass_amount_scales_inertia_and_given_center_shifts, teardown),
        cmocka_unit_test_teardown(test_primitives_are_analytic, teardown),
        cmocka_unit_test_teardown(test_open_mesh_uses_shell_and_warns, teardown),
        cmocka_unit_test_teardown(test_flipped_face_names_edge, teardown),
        cmocka_unit_test_teardown(test_state_resolution_and_thresholds, teardown),
        cmocka_unit_test_teardown(test_errors_give_no_ir, teardown),
        cmocka_unit_test_teardown(test_impossible_inertia_and_small_bounds, teardown),
        cmocka_unit_test_teardown(test_verbose_notes_stand_alone, teardown),
        cmocka_unit_test_teardown(test_mapping_keys_in_si, teardown),
        cmocka_unit_test_teardown(test_bend_spring_in_si, teardown),
        cmocka_unit_test_teardown(test_keys_out_of_memory, teardown),
    };
    /* The IR outlives each test body until teardown, which cmocka's checked allocator does not
     * allow: this suite uses malloc, and ASan/valgrind (make check) watch it for leaks. */
    return cmocka_run_group_tests_name("ir", tests, NULL, NULL);
}
