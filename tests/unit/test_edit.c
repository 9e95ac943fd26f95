/* test_edit.c - include/npsoff/edit.h: field and block edits keep every other byte, write SI
 * values in the file's units, put new fields and blocks in their documented places, and refuse
 * what the language does not have. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "npsoff/compiler.h"
#include "npsoff/edit.h"
#include "testutil.h"

static const char *crate = "/* crate.off - a crate, measured in feet. */\n"
                           "defunits\n"
                           "    dimension feet      /* lengths */\n"
                           "    mass kilograms\n"
                           "defend\n"
                           "\n"
                           "defphysics\n"
                           "    location 0 3 0        /* three feet up */\n"
                           "    mass_amount 2.5\n"
                           "    elasticity 0.30\n"
                           "defend\n"
                           "\n"
                           "/* The push. */\n"
                           "defforce push\n"
                           "    force_origin 1 0 0\n"
                           "    force_direction 1.0 0.0 0.0\n"
                           "defend\n"
                           "\n"
                           "defpoly 0 0 1 3  0 0 0  1 0 0  0 1 0\n";

static npsoff_source *parse(const char *text) {
    npsoff_diags *sink = npsoff_diags_new(0);
    npsoff_source *src = NULL;
    assert_int_equal(npsoff_source_parse("crate.off", text, strlen(text), sink, &src), NPSOFF_OK);
    npsoff_diags_free(sink);
    return src;
}

/* What npsoff_source_edit_span gives for the edits, applied to the text: the same status and
 * message as npsoff_source_edit, and the same text, from the smallest span that makes it. */
static void check_span(const npsoff_source *src, const char *text, const npsoff_edit *e, size_t ne,
                       npsoff_status want, const char *want_why, const char *want_text) {
    npsoff_edit_span sp;
    char why[256];
    assert_int_equal(npsoff_source_edit_span(src, e, ne, &sp, why, sizeof why), want);
    assert_string_equal(why, want_why);
    if (want != NPSOFF_OK) {
        assert_null(sp.bytes);
        return;
    }
    size_t len = strlen(text);
    assert_true(sp.offset <= len && sp.length <= len - sp.offset);
    assert_int_equal(strlen(sp.bytes), sp.nbytes);
    size_t n = len - sp.length + sp.nbytes;
    char *got = malloc(n + 1);
    memcpy(got, text, sp.offset);
    memcpy(got + sp.offset, sp.bytes, sp.nbytes);
    memcpy(got + sp.offset + sp.nbytes, text + sp.offset + sp.length, len - sp.offset - sp.length);
    got[n] = '\0';
    assert_string_equal(got, want_text);
    /* the smallest: its ends differ from the text's bytes they replace */
    if (sp.length && sp.nbytes) {
        assert_true(sp.bytes[0] != text[sp.offset]);
        assert_true(sp.bytes[sp.nbytes - 1] != text[sp.offset + sp.length - 1]);
    }
    free(got);
    npsoff_edit_span_free(&sp);
    assert_null(sp.bytes);
}

/* Applies one edit and returns the new text (the caller frees it); st is what must come back.
 * Every edit is made as a span too (check_span). */
static char *edit1(const char *text, const npsoff_edit *e, npsoff_status want, char *why) {
    npsoff_source *src = parse(text);
    char *out = NULL;
    size_t n = 0;
    char buf[256];
    assert_int_equal(npsoff_source_edit(src, e, 1, &out, &n, why ? why : buf, 256), want);
    check_span(src, text, e, 1, want, why ? why : buf, out);
    npsoff_source_free(src);
    if (want == NPSOFF_OK) assert_int_equal(strlen(out), n);
    return out;
}

/* Edits far apart are one span from the first to the last; an edit that changes nothing is an
 * empty span. */
static void test_span(void **state) {
    (void)state;
    npsoff_source *src = parse(crate);
    npsoff_edit_arg m = {false, 3, NULL}, same = {false, 2.5, NULL};
    npsoff_edit two[2] = {{NPSOFF_EDIT_SET_FIELD, "defphysics", NULL, "mass_amount", 0, &m, 1, NULL, 0},
                          {NPSOFF_EDIT_REMOVE_BLOCK, "defforce", "push", NULL, 0, NULL, 0, NULL, 0}};
    char *out = NULL;
    size_t n = 0;
    assert_int_equal(npsoff_source_edit(src, two, 2, &out, &n, NULL, 0), NPSOFF_OK);
    check_span(src, crate, two, 2, NPSOFF_OK, "", out);
    npsoff_edit_free(out);
    npsoff_edit one = {NPSOFF_EDIT_SET_FIELD, "defphysics", NULL, "mass_amount", 0, &same, 1, NULL, 0};
    npsoff_edit_span sp;
    assert_int_equal(npsoff_source_edit_span(src, &one, 1, &sp, NULL, 0), NPSOFF_OK);
    assert_int_equal(sp.length, 0);
    assert_int_equal(sp.nbytes, 0);
    assert_string_equal(sp.bytes, "");
    npsoff_edit_span_free(&sp);
    assert_int_equal(npsoff_source_edit_span(NULL, &one, 1, &sp, NULL, 0), NPSOFF_ERR_ARGUMENT);
    npsoff_source_free(src);
}

static npsoff_edit_arg num(double v) { return (npsoff_edit_arg){false, v, NULL}; }
static npsoff_edit_arg word(const char *w) { return (npsoff_edit_arg){true, 0, w}; }

/* A changed number is written in the file's units (metres to feet), the others keep their
 * spelling, and the comment on the line stays. */
static void test_set_keeps_spelling_and_converts(void **state) {
    (void)state;
    npsoff_edit_arg a[3] = {num(0), num(0.3048 * 5), num(0)};
    npsoff_edit e = {NPSOFF_EDIT_SET_FIELD, "defphysics", NULL, "location", 0, a, 3, NULL, 0};
    char *out = edit1(crate, &e, NPSOFF_OK, NULL);
    assert_non_null(strstr(out, "    location 0 5 0        /* three feet up */\n"));
    assert_int_equal(strlen(out), strlen(crate));
    /* The same values again change nothing at all. */
    npsoff_edit_arg same = num(0.30);
    npsoff_edit e2 = {NPSOFF_EDIT_SET_FIELD, "defphysics", NULL, "elasticity", 0, &same, 1, NULL, 0};
    char *out2 = edit1(crate, &e2, NPSOFF_OK, NULL);
    assert_string_equal(out2, crate);
    npsoff_edit_free(out);
    npsoff_edit_free(out2);
}

/* A new field goes after the last field before it in fields.def's order, indented alike. */
static void test_add_field_canonical_place(void **state) {
    (void)state;
    npsoff_edit_arg c[3] = {num(0), num(0.3048), num(0)};
    npsoff_edit e = {NPSOFF_EDIT_SET_FIELD, "defphysics", NULL, "mass_center", 0, c, 3, NULL, 0};
    char *out = edit1(crate, &e, NPSOFF_OK, NULL);
    assert_non_null(strstr(out, "    mass_amount 2.5\n    mass_center 0 1 0\n    elasticity 0.30\n"));
    npsoff_edit_free(out);
    /* Before every field: the first place. */
    npsoff_edit_arg t = word("non-deforming");
    npsoff_edit e2 = {NPSOFF_EDIT_SET_FIELD, "defforce", "push", "force_type", 0, &t, 1, NULL, 0};
    out = edit1(crate, &e2, NPSOFF_OK, NULL);
    assert_non_null(strstr(out, "defforce push\n    force_type non-deforming\n    force_origin 1 0 0\n"));
    npsoff_edit_free(out);
}

/* Removing a field removes its line, with its own comment; the rest stays. */
static void test_remove_field(void **state) {
    (void)state;
    npsoff_edit e = {NPSOFF_EDIT_REMOVE_FIELD, "defphysics", NULL, "location", 0, NULL, 0, NULL, 0};
    char *out = edit1(crate, &e, NPSOFF_OK, NULL);
    assert_non_null(strstr(out, "defphysics\n    mass_amount 2.5\n"));
    assert_null(strstr(out, "three feet up"));
    assert_int_equal(strlen(out), strlen(crate) - strlen("    location 0 3 0        /* three feet up */\n"));
    npsoff_edit_free(out);
    /* An absent field: nothing to do. */
    npsoff_edit e2 = {NPSOFF_EDIT_REMOVE_FIELD, "defphysics", NULL, "inertia", 0, NULL, 0, NULL, 0};
    out = edit1(crate, &e2, NPSOFF_OK, NULL);
    assert_string_equal(out, crate);
    npsoff_edit_free(out);
}

/* A new force goes after the last force, a blank line before it; removing it again gives back
 * the original bytes. */
static void test_add_then_remove_block(void **state) {
    (void)state;
    npsoff_edit_arg d[3] = {num(0), num(1), num(0)};
    npsoff_edit_arg o[3] = {num(0.3048), num(0), num(-0.3048)};
    npsoff_edit_arg m = num(100);
    npsoff_edit_field f[3] = {{"force_origin", o, 3}, {"force_direction", d, 3}, {"force_magnitude", &m, 1}};
    npsoff_edit e = {NPSOFF_EDIT_ADD_BLOCK, "defforce", "lift", NULL, 0, NULL, 0, f, 3};
    char *out = edit1(crate, &e, NPSOFF_OK, NULL);
    const char *want_block = "    force_direction 1.0 0.0 0.0\n"
                             "defend\n"
                             "\n"
                             "defforce lift\n"
                             "    force_origin 1 0 -1\n"
                             "    force_direction 0 1 0\n"
                             "    force_magnitude 100\n"
                             "defend\n"
                             "\n"
                             "defpoly";
    assert_non_null(strstr(out, want_block));
    npsoff_edit r = {NPSOFF_EDIT_REMOVE_BLOCK, "defforce", "lift", NULL, 0, NULL, 0, NULL, 0};
    char *back = edit1(out, &r, NPSOFF_OK, NULL);
    assert_string_equal(back, crate);
    npsoff_edit_free(out);
    npsoff_edit_free(back);
    /* Removing a block takes the comment just above it and one blank line before. */
    npsoff_edit r2 = {NPSOFF_EDIT_REMOVE_BLOCK, "defforce", "push", NULL, 0, NULL, 0, NULL, 0};
    out = edit1(crate, &r2, NPSOFF_OK, NULL);
    assert_non_null(strstr(out, "    elasticity 0.30\ndefend\n\ndefpoly"));
    assert_null(strstr(out, "The push"));
    npsoff_edit_free(out);
}

/* A file without defphysics gets one, after defunits, for its first physics field. */
static void test_physics_block_added(void **state) {
    (void)state;
    const char *t =
        "/* bare */\ndefunits\n    dimension meters\ndefend\n\ndefpoly 0 0 1 3  0 0 0  1 0 0  0 1 0\n";
    npsoff_edit_arg m = num(12.5);
    npsoff_edit e = {NPSOFF_EDIT_SET_FIELD, "defphysics", NULL, "mass_amount", 0, &m, 1, NULL, 0};
    char *out = edit1(t, &e, NPSOFF_OK, NULL);
    assert_string_equal(out,
                        "/* bare */\ndefunits\n    dimension meters\ndefend\n\ndefphysics\n    mass_amount "
                        "12.5\ndefend\n\ndefpoly 0 0 1 3  0 0 0  1 0 0  0 1 0\n");
    npsoff_edit_free(out);
    /* Without defunits: after the leading comment. */
    const char *u = "/* bare */\ndefpoly 0 0 1 3  0 0 0  1 0 0  0 1 0\n";
    out = edit1(u, &e, NPSOFF_OK, NULL);
    assert_string_equal(
        out,
        "/* bare */\n\ndefphysics\n    mass_amount 12.5\ndefend\n\ndefpoly 0 0 1 3  0 0 0  1 0 0  0 1 0\n");
    npsoff_edit_free(out);
}

/* Angles are written in the file's angle unit (degrees by default). */
static void test_angles_in_degrees(void **state) {
    (void)state;
    const char *t = "defcontrol stick\n    rotation_upper 20.0 0.0 20.0\ndefend\n";
    double r = 25.0 * acos(-1.0) / 180.0;
    npsoff_edit_arg a[3] = {num(r), num(0), num(20.0 * acos(-1.0) / 180.0)};
    npsoff_edit e = {NPSOFF_EDIT_SET_FIELD, "defcontrol", "stick", "rotation_upper", 0, a, 3, NULL, 0};
    char *out = edit1(t, &e, NPSOFF_OK, NULL);
    assert_string_equal(out, "defcontrol stick\n    rotation_upper 25 0.0 20.0\ndefend\n");
    npsoff_edit_free(out);
}

/* What the language does not have is refused with a reason, and nothing is written. */
static void test_refusals(void **state) {
    (void)state;
    char why[256];
    npsoff_edit_arg w = word("heavy");
    npsoff_edit e = {NPSOFF_EDIT_SET_FIELD, "defphysics", NULL, "mass_amount", 0, &w, 1, NULL, 0};
    assert_null(edit1(crate, &e, NPSOFF_ERR_ARGUMENT, why));
    assert_string_equal(why, "'mass_amount' takes a number as argument 1, not a word");
    npsoff_edit_arg two[2] = {num(1), num(2)};
    npsoff_edit e2 = {NPSOFF_EDIT_SET_FIELD, "defphysics", NULL, "mass_amount", 0, two, 2, NULL, 0};
    assert_null(edit1(crate, &e2, NPSOFF_ERR_ARGUMENT, why));
    assert_string_equal(why, "'mass_amount' takes 1 arguments, not 2");
    npsoff_edit e3 = {NPSOFF_EDIT_SET_FIELD, "defphysics", NULL, "mass_amout", 0, two, 1, NULL, 0};
    assert_null(edit1(crate, &e3, NPSOFF_ERR_ARGUMENT, why));
    assert_string_equal(why, "'defphysics' has no field 'mass_amout'");
    npsoff_edit_arg inf = num(INFINITY);
    npsoff_edit e4 = {NPSOFF_EDIT_SET_FIELD, "defphysics", NULL, "mass_amount", 0, &inf, 1, NULL, 0};
    assert_null(edit1(crate, &e4, NPSOFF_ERR_ARGUMENT, why));
    npsoff_edit e5 = {NPSOFF_EDIT_ADD_BLOCK, "defforce", "push", NULL, 0, NULL, 0, NULL, 0};
    assert_null(edit1(crate, &e5, NPSOFF_ERR_ARGUMENT, why));
    assert_string_equal(why, "there is a 'defforce push' already");
    npsoff_edit e6 = {NPSOFF_EDIT_ADD_BLOCK, "defforce", "bad name", NULL, 0, NULL, 0, NULL, 0};
    assert_null(edit1(crate, &e6, NPSOFF_ERR_ARGUMENT, why));
    npsoff_edit e7 = {NPSOFF_EDIT_SET_FIELD, "defforce", "pull", "force_magnitude", 0, two, 1, NULL, 0};
    assert_null(edit1(crate, &e7, NPSOFF_ERR_NOT_FOUND, why));
    assert_string_equal(why, "no 'defforce pull' in the file");
    npsoff_edit_arg yes = word("maybe");
    npsoff_edit e8 = {NPSOFF_EDIT_SET_FIELD, "defforce", "push", "asleep", 0, &yes, 1, NULL, 0};
    assert_null(edit1(crate, &e8, NPSOFF_ERR_ARGUMENT, why));
    assert_string_equal(why, "'asleep': argument 1 must be yes or no");
}

/* A text that does not parse is never edited. */
static void test_unparsable_refused(void **state) {
    (void)state;
    npsoff_diags *sink = npsoff_diags_new(0);
    npsoff_source *src = (npsoff_source *)1;
    const char *bad = "defphysics mass_amount 1\n"; /* no defend */
    assert_int_equal(npsoff_source_parse("bad.off", bad, strlen(bad), sink, &src), NPSOFF_ERR_INVALID);
    assert_null(src);
    assert_true(npsoff_diags_errors(sink) > 0);
    npsoff_diags_free(sink);
}

/* The outline: blocks with names and lines, fields with occurrences, state statements. */
static void test_outline(void **state) {
    (void)state;
    npsoff_source *src = parse(crate);
    size_t nb, ns;
    const npsoff_source_block *b = npsoff_source_blocks(src, &nb);
    npsoff_source_states(src, &ns);
    assert_int_equal(nb, 3);
    assert_string_equal(b[2].keyword, "defforce");
    assert_string_equal(b[2].name, "push");
    assert_int_equal(b[2].line, 14);
    assert_int_equal(b[2].end_line, 17);
    assert_int_equal(b[1].nfields, 3);
    const npsoff_source_field *f =
        npsoff_source_find_field(npsoff_source_find_block(src, "defphysics", NULL), "mass_amount");
    assert_non_null(f);
    assert_int_equal(f->line, 9);
    double u[5];
    npsoff_source_units(src, u);
    assert_true(u[0] == 0.3048);
    npsoff_source_free(src);
}

/* The edited jet still compiles, and its mass is the one given. */
static void test_jet_compiles_after_edit(void **state) {
    (void)state;
    size_t n;
    char *text = tu_read_file("examples/jet.off", &n);
    assert_non_null(text);
    npsoff_diags *sink = npsoff_diags_new(0);
    npsoff_source *src = NULL;
    assert_int_equal(npsoff_source_parse("jet.off", text, n, sink, &src), NPSOFF_OK);
    npsoff_edit_arg m = num(17500);
    npsoff_edit e = {NPSOFF_EDIT_SET_FIELD, "defphysics", NULL, "mass_amount", 0, &m, 1, NULL, 0};
    char *out;
    size_t on;
    assert_int_equal(npsoff_source_edit(src, &e, 1, &out, &on, NULL, 0), NPSOFF_OK);
    npsoff_ir *ir = NULL;
    assert_int_equal(npsoff_compile_buffer("jet.off", out, on, NULL, sink, &ir), NPSOFF_OK);
    assert_true(ir->physics.mass == 17500);
    assert_int_equal(npsoff_diags_errors(sink), 0);
    npsoff_ir_free(ir);
    npsoff_edit_free(out);
    npsoff_source_free(src);
    npsoff_diags_free(sink);
    free(text);
}

/* One parse for compile and edits: a value error (a negative mass) leaves the text editable,
 * so it can be fixed; a syntax error does not. */
static void test_source_compile(void **state) {
    (void)state;
    npsoff_diags *sink = npsoff_diags_new(0);
    npsoff_source *src = NULL;
    npsoff_ir *ir = NULL;
    const char *neg = "defphysics\n    mass_amount -5\ndefend\n";
    assert_int_equal(npsoff_source_compile("neg.off", neg, strlen(neg), NULL, sink, &src, &ir),
                     NPSOFF_ERR_INVALID);
    assert_null(ir);
    assert_non_null(src);
    npsoff_edit_arg m = num(5);
    npsoff_edit e = {NPSOFF_EDIT_SET_FIELD, "defphysics", NULL, "mass_amount", 0, &m, 1, NULL, 0};
    char *out;
    size_t n;
    assert_int_equal(npsoff_source_edit(src, &e, 1, &out, &n, NULL, 0), NPSOFF_OK);
    assert_string_equal(out, "defphysics\n    mass_amount 5\ndefend\n");
    npsoff_edit_free(out);
    npsoff_source_free(src);
    npsoff_diags_clear(sink);
    const char *bad = "defphysics\n    mass_amount 5 5\ndefend\n";
    assert_int_equal(npsoff_source_compile("bad.off", bad, strlen(bad), NULL, sink, &src, &ir),
                     NPSOFF_ERR_INVALID);
    assert_null(src);
    npsoff_diags_clear(sink);
    assert_int_equal(npsoff_source_compile("crate.off", crate, strlen(crate), NULL, sink, &src, &ir),
                     NPSOFF_OK);
    assert_non_null(src);
    assert_non_null(ir);
    assert_true(ir->physics.mass == 2.5);
    size_t nb;
    npsoff_source_blocks(src, &nb);
    assert_int_equal(nb, 3);
    npsoff_ir_free(ir);
    npsoff_source_free(src);
    npsoff_diags_free(sink);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_set_keeps_spelling_and_converts, testutil_cmocka_alloc),
        cmocka_unit_test_setup(test_add_field_canonical_place, testutil_cmocka_alloc),
        cmocka_unit_test_setup(test_remove_field, testutil_cmocka_alloc),
        cmocka_unit_test_setup(test_add_then_remove_block, testutil_cmocka_alloc),
        cmocka_unit_test_setup(test_physics_block_added, testutil_cmocka_alloc),
        cmocka_unit_test_setup(test_angles_in_degrees, testutil_cmocka_alloc),
        cmocka_unit_test_setup(test_refusals, testutil_cmocka_alloc),
        cmocka_unit_test_setup(test_unparsable_refused, testutil_cmocka_alloc),
        cmocka_unit_test_setup(test_outline, testutil_cmocka_alloc),
        cmocka_unit_test_setup(test_jet_compiles_after_edit, testutil_cmocka_alloc),
        cmocka_unit_test_setup(test_source_compile, testutil_cmocka_alloc),
        cmocka_unit_test_setup(test_span, testutil_cmocka_alloc),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
