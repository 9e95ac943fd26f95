/* interop_util.h - what the interop tests (test_interop.c, test_interop_formats.c) share: a
 * text compiled without an error, a file compiled, an import that must succeed (its counts
 * the compiled text's) or fail with a message, and a note looked for.  Include after
 * testcli.h. */
#ifndef TESTS_INTEROP_UTIL_H
#define TESTS_INTEROP_UTIL_H

#include "npsoff/formats.h"
#include "npsoff/interop.h"

static npsoff_ir *compile_text(const char *name, const void *text, size_t size, uint32_t *warnings) {
    npsoff_diags *sink = npsoff_diags_new(0);
    npsoff_ir *ir = NULL;
    npsoff_status st = npsoff_compile_buffer(name, text, size, NULL, sink, &ir);
    if (st != NPSOFF_OK) {
        char buf[4096];
        render_all(sink, buf, sizeof buf);
        fail_msg("%s does not compile: %s", name, buf);
    }
    assert_int_equal(npsoff_diags_errors(sink), 0);
    if (warnings) *warnings = npsoff_diags_warnings(sink);
    npsoff_diags_free(sink);
    return ir;
}

/* Imports a file; it must succeed, its text compile without an error, and the counts the
 * import reports be the compiled text's. */
static npsoff_ir *import_ok(const char *path, const npsoff_interop_options *o, npsoff_interop_result *r,
                            uint32_t *warnings) {
    npsoff_status st = npsoff_import_file(path, NULL, o, r);
    if (st != NPSOFF_OK) fail_msg("import of %s failed: %s", path, r->error);
    npsoff_ir *ir = compile_text(path, r->data, r->size, warnings);
    assert_int_equal(r->npolygons, ir->npolygons);
    assert_int_equal(r->nlines, ir->nlines);
    assert_int_equal(r->nmaterials, ir->nmaterials);
    return ir;
}

static void import_fails(const char *path, const char *expect) {
    npsoff_interop_result r;
    assert_int_equal(npsoff_import_file(path, NULL, NULL, &r), NPSOFF_ERR_INVALID);
    if (!strstr(r.error, expect)) fail_msg("'%s' does not contain '%s'", r.error, expect);
    assert_null(r.data);
    npsoff_interop_result_free(&r);
}

static bool has_note(const npsoff_interop_result *r, const char *text) {
    for (size_t i = 0; i < r->nnotes; i++)
        if (strstr(r->notes[i], text)) return true;
    return false;
}

static npsoff_ir *compile_path(const char *path) {
    npsoff_diags *sink = npsoff_diags_new(0);
    npsoff_ir *ir = NULL;
    assert_int_equal(npsoff_compile_file(path, NULL, sink, &ir), NPSOFF_OK);
    npsoff_diags_free(sink);
    return ir;
}

#endif
