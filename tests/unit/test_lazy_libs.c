/* test_lazy_libs.c - the libraries offc loads when a command first needs them (dlopen), not
 * at its start: PROJ (net/geo.c) and Assimp (interop/assimp_dl.c).  This binary compiles both
 * loaders with library names that do not exist (the Makefile's LAZY_MISSING), so every path
 * that needs one fails with a clear error naming it, and every path that does not (Geomview
 * OFF, glTF) still works.  The same loaders with the build's real names are what every other
 * DIS and interop test runs.  Run from the top of the tree (make unit does). */
#define _GNU_SOURCE
#include "testcli.h"

#include "interop_util.h"
#include "npsoff/dis.h"

static void test_proj_missing(void **state) {
    (void)state;
    npsoff_dis_geodetic o = {36.6, -121.9, 10};
    for (int i = 0; i < 2; i++) { /* the second call gives the same answer, not a crash */
        npsoff_dis_frame *f = (npsoff_dis_frame *)&o;
        char msg[600];
        assert_int_equal(npsoff_dis_frame_create(&o, &f, msg, sizeof msg), NPSOFF_ERR_IO);
        assert_null(f);
        if (!strstr(msg, "PROJ (libnpsoff-missing-proj.so.0) could not be loaded: "))
            fail_msg("unexpected message: %s", msg);
    }
    /* A bad origin is still a bad origin, said before any library is needed. */
    npsoff_dis_geodetic bad = {91, 0, 0};
    npsoff_dis_frame *f = NULL;
    assert_int_equal(npsoff_dis_frame_create(&bad, &f, NULL, 0), NPSOFF_ERR_ARGUMENT);
}

static void test_assimp_missing(void **state) {
    (void)state;
    tcli_write_text(at("tri.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    npsoff_interop_result r;
    assert_int_equal(npsoff_import_file(at("tri.obj"), NULL, NULL, &r), NPSOFF_ERR_IO);
    if (!strstr(r.error, "tri.obj': Assimp (libnpsoff-missing-assimp.so.0) could not be loaded: "))
        fail_msg("unexpected message: %s", r.error);
    npsoff_interop_result_free(&r);
    char *text = NULL;
    size_t size = 0;
    assert_int_equal(npsoff_import_formats(&text, &size), NPSOFF_ERR_IO);
    assert_null(text);
    /* Geomview OFF is offc's own reader: no Assimp. */
    uint32_t warnings;
    npsoff_ir *ir = import_ok("tests/interop/comments.off", NULL, &r, &warnings);
    assert_string_equal(r.format, "Geomview OFF");
    assert_int_equal(ir->npolygons, 4);
    npsoff_ir_free(ir);
    npsoff_interop_result_free(&r);
    /* glTF is written by offc itself; OBJ through Assimp. */
    ir = compile_path("examples/cube.off");
    npsoff_export_options eo = {.format = NPSOFF_EXPORT_GLB};
    assert_int_equal(npsoff_export(ir, &eo, &r), NPSOFF_OK);
    assert_true(r.size > 12 && memcmp(r.data, "glTF", 4) == 0);
    npsoff_interop_result_free(&r);
    eo.format = NPSOFF_EXPORT_OBJ;
    assert_int_equal(npsoff_export(ir, &eo, &r), NPSOFF_ERR_IO);
    assert_null(r.data);
    if (!strstr(r.error, "Assimp (libnpsoff-missing-assimp.so.0) could not be loaded: "))
        fail_msg("unexpected message: %s", r.error);
    npsoff_interop_result_free(&r);
    npsoff_ir_free(ir);
}

int main(void) {
    (void)import_fails, (void)has_note; /* interop_util.h's, not needed here */
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_proj_missing),
        cmocka_unit_test_setup_teardown(test_assimp_missing, tcli_scratch_setup, tcli_scratch_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
