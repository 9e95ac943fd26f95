/* test_checks.c - the geometry and physics lint passes: every rule they report, each with an
 * input that trips it and a near miss that must not, asserting exact messages and lines. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "npsoff/compiler.h"
#include "npsoff/diag.h"

/* Every input starts with this line, so the lines under test start at 2. */
#define UNITS "defunits dimension meters angle degrees defend\n"

/* ---- helpers ---- */

static npsoff_lint_stats last_stats;
/* The sink of the last lint and a test's generated input, freed by the teardown, so a failed
 * assertion (which jumps out of the test) leaks nothing. */
static npsoff_diags *current;
static char *scratch;

static int teardown(void **state) {
    (void)state;
    npsoff_diags_free(current);
    current = NULL;
    free(scratch);
    scratch = NULL;
    return 0;
}

/* Lints text and returns the sink, sorted by position; it lives until the next lint. */
static npsoff_diags *lint(const char *text) {
    npsoff_diags_free(current);
    npsoff_diags *s = current = npsoff_diags_new(0);
    assert_non_null(s);
    /* These inputs are single polygons, not solids: the IR pass's whole-object rules are
     * tested in test_ir.c. */
    npsoff_diags_disable(s, NPSOFF_RULE_OPEN_GEOMETRY);
    npsoff_diags_disable(s, NPSOFF_RULE_NO_MASS);
    memset(&last_stats, 0, sizeof last_stats);
    assert_int_equal(npsoff_lint_buffer("t.off", text, strlen(text), NULL, s, &last_stats), NPSOFF_OK);
    npsoff_diags_sort(s);
    return s;
}

static void dump(const npsoff_diags *s) {
    for (uint32_t i = 0; i < npsoff_diags_count(s); i++) {
        const npsoff_diag *d = npsoff_diags_get(s, i);
        print_message("  %u:%u: %s: %s [%s]%s%s\n", d->span.line, d->span.col,
                      npsoff_severity_name(d->severity), d->message, npsoff_rule_name(d->rule),
                      d->hint ? " hint: " : "", d->hint ? d->hint : "");
    }
}

/* Errors and warnings, notes not counted. */
static uint32_t reported(const npsoff_diags *s) {
    uint32_t n = 0;
    for (uint32_t i = 0; i < npsoff_diags_count(s); i++)
        if (npsoff_diags_get(s, i)->severity != NPSOFF_SEV_NOTE) n++;
    return n;
}

static void expect_count(const npsoff_diags *s, uint32_t n) {
    if (reported(s) != n) {
        print_message("expected %u diagnostics, got %u:\n", n, reported(s));
        dump(s);
    }
    assert_int_equal(reported(s), n);
}

static uint32_t count_rule(const npsoff_diags *s, const char *rule) {
    uint32_t n = 0;
    for (uint32_t i = 0; i < npsoff_diags_count(s); i++) {
        const npsoff_diag *d = npsoff_diags_get(s, i);
        if (d->severity != NPSOFF_SEV_NOTE && strcmp(npsoff_rule_name(d->rule), rule) == 0) n++;
    }
    return n;
}

/* The one diagnostic of `rule` on `line` with exactly this message; its index in the sink.
 * Also checks that its severity is the rule's. */
static uint32_t expect_at(const npsoff_diags *s, const char *rule, uint32_t line, const char *message) {
    uint32_t found = UINT32_MAX, matches = 0;
    for (uint32_t i = 0; i < npsoff_diags_count(s); i++) {
        const npsoff_diag *d = npsoff_diags_get(s, i);
        if (d->severity == NPSOFF_SEV_NOTE || d->span.line != line) continue;
        if (strcmp(npsoff_rule_name(d->rule), rule) != 0 || strcmp(d->message, message) != 0) continue;
        found = i;
        matches++;
    }
    if (matches != 1) {
        print_message("wanted once: %u: %s [%s]; found %u times in:\n", line, message, rule, matches);
        dump(s);
    }
    assert_int_equal(matches, 1);
    const npsoff_diag *d = npsoff_diags_get(s, found);
    assert_int_equal(d->severity, npsoff_rule_severity(d->rule));
    assert_string_equal(d->file, "t.off");
    return found;
}

static void expect_hint(const npsoff_diags *s, uint32_t index, const char *hint) {
    const npsoff_diag *d = npsoff_diags_get(s, index);
    if (!hint) {
        assert_null(d->hint);
        return;
    }
    assert_non_null(d->hint);
    assert_string_equal(d->hint, hint);
}

/* The note right after diagnostic `index`. */
static void expect_note(const npsoff_diags *s, uint32_t index, uint32_t line, const char *message) {
    assert_true(index + 1 < npsoff_diags_count(s));
    const npsoff_diag *n = npsoff_diags_get(s, index + 1);
    assert_int_equal(n->severity, NPSOFF_SEV_NOTE);
    assert_int_equal(n->span.line, line);
    assert_string_equal(n->message, message);
}

static void expect_no_note(const npsoff_diags *s, uint32_t index) {
    if (index + 1 < npsoff_diags_count(s))
        assert_int_not_equal(npsoff_diags_get(s, index + 1)->severity, NPSOFF_SEV_NOTE);
}

static void expect_span(const npsoff_diags *s, uint32_t index, uint32_t col, uint32_t end_col) {
    const npsoff_diag *d = npsoff_diags_get(s, index);
    assert_int_equal(d->span.col, col);
    assert_int_equal(d->span.end_line, d->span.line);
    assert_int_equal(d->span.end_col, end_col);
}

/* A growing string for inputs too long to write out. */
typedef struct text {
    char *p; /* the same as scratch */
    size_t len, cap;
} text;

static void put(text *t, const char *fmt, ...) {
    va_list ap;
    for (;;) {
        size_t room = t->cap - t->len;
        va_start(ap, fmt);
        int k = vsnprintf(t->p ? t->p + t->len : NULL, t->p ? room : 0, fmt, ap);
        va_end(ap);
        assert_true(k >= 0);
        if (t->p && (size_t)k < room) {
            t->len += (size_t)k;
            return;
        }
        t->cap = (t->cap + (size_t)k + 1) * 2;
        t->p = scratch = realloc(t->p, t->cap);
        assert_non_null(t->p);
    }
}

/* ---- defpoly ---- */

static void test_defpoly_clean(void **state) {
    (void)state;
    npsoff_diags *s = lint(UNITS "defpoly 0 0 1 3  0 0 0  1 0 0  0 1 0\n"
                                 "defpoly 0 0 2 4  0 0 5  1 0 5  1 1 5  0 1 5\n"
                                 "defpoly 0.017 0 1 3  0 0 0  1 0 0  0 1 0\n" /* 0.974 degrees off */
                                 "defpoly 0 0 1 3  1e9 1e9 0  1000000001 1e9 0  1e9 1000000001 0\n"
                                 "defline 2  0 0 0  0 0 0\n"); /* lines are not polygons */
    expect_count(s, 0);
    assert_int_equal(last_stats.polygons, 4);
}

static void test_degenerate_repeat(void **state) {
    (void)state;
    npsoff_diags *s = lint(UNITS "defpoly 0 0 1 4  0 0 0  1 0 0  1 0 0  0 1 0\n"
                                 "defpoly 0 0 1 4  0 0 0  1 0 0  1 1 0  0 0 0\n"
                                 "defpoly 0 0 1 4  0 0 0  1 0 0  1 0.000000001 0  0 1 0\n"
                                 "defpoly 0 0 0 3  2 2 2  2 2 2  2 2 2\n");
    uint32_t i = expect_at(s, "degenerate-polygon", 2, "'defpoly' repeats vertex 2 as vertex 3");
    expect_span(s, i, 32, 36); /* the repeat: the third vertex */
    expect_at(s, "degenerate-polygon", 3, "'defpoly' repeats vertex 1 as vertex 4");
    /* 1e-9 apart is two vertices; a degenerate polygon gets no normal check. */
    expect_at(s, "degenerate-polygon", 5, "'defpoly' repeats vertex 1 as vertex 2");
    expect_count(s, 2 + 1);
    assert_int_equal(npsoff_diags_warnings(s), 3);
    assert_int_equal(npsoff_diags_errors(s), 0);
}

static void test_zero_area(void **state) {
    (void)state;
    npsoff_diags *s = lint(UNITS "defpoly 0 0 1 3  0 0 0  1 0 0  2 0 0\n"
                                 "defpoly 0 0 1 3  0 0 0  1 0 0  0.5 0.000001 0\n"
                                 "defpoly 0 0 1 4  0 0 0  1 0 0  1 1 0  0 0.0000000001 0\n");
    uint32_t i = expect_at(s, "degenerate-polygon", 2, "polygon has zero area");
    expect_span(s, i, 1, 7);
    expect_count(s, 1);
}

static void test_non_planar(void **state) {
    (void)state;
    npsoff_diags *s = lint(UNITS
                           /* a hexagon with vertex 4 lifted: 0.1, then 5e-6 (over 1e-6 of its
                            * size, about 2), then 3e-6 (under) */
                           "defpoly 0 0 1 6  1 0 0  0.5 0.866025 0  -0.5 0.866025 0  -1 0 0.1  -0.5 "
                           "-0.866025 0  0.5 -0.866025 0\n"
                           "defpoly 0 0 1 6  1 0 0  0.5 0.866025 0  -0.5 0.866025 0  -1 0 0.000005  -0.5 "
                           "-0.866025 0  0.5 -0.866025 0\n"
                           "defpoly 0 0 1 6  1 0 0  0.5 0.866025 0  -0.5 0.866025 0  -1 0 0.000003  -0.5 "
                           "-0.866025 0  0.5 -0.866025 0\n"
                           /* a bent quad: all four corners are equally far off, the first is named */
                           "defpoly 0 0 1 4  0 0 0  1 0 0  1 1 0.1  0 1 0\n");
    uint32_t i =
        expect_at(s, "non-planar-polygon", 2, "polygon is not planar: vertex 4 is 0.05 off its plane");
    expect_span(s, i, 58, 65);
    /* Non-planar is not degenerate: the normal is still checked, and the lift tilts it. */
    expect_at(s, "normal-mismatch", 2, "stated normal is 1.91 degrees from the winding's normal");
    expect_at(s, "non-planar-polygon", 3, "polygon is not planar: vertex 4 is 2.5e-06 off its plane");
    expect_at(s, "non-planar-polygon", 5, "polygon is not planar: vertex 1 is 0.0249 off its plane");
    expect_at(s, "normal-mismatch", 5, "stated normal is 4.04 degrees from the winding's normal");
    expect_count(s, 5);
}

static void test_normal_mismatch(void **state) {
    (void)state;
    npsoff_diags *s = lint(UNITS "defpoly 0 0 -1 3  0 0 0  1 0 0  0 1 0\n"
                                 "defpoly 0 0 0 3  0 0 0  1 0 0  0 1 0\n"
                                 "defpoly 0.2 0 1 3  0 0 0  1 0 0  0 1 0\n"
                                 "defpoly 0.0176 0 1 3  0 0 0  1 0 0  0 1 0\n"
                                 "defpoly 0 5 0 3  0 0 0  1 0 0  0 1 0\n"
                                 "defpoly 0 0 1000 3  0 0 0  1 0 0  0 1 0\n"
                                 "defpoly 1 0 -0.2 3  0 0 0  1 0 0  0 1 0\n"); /* 101 degrees: against */
    uint32_t i = expect_at(s, "normal-mismatch", 2, "stated normal points against the vertex winding");
    expect_hint(s, i,
                "list the vertices counter-clockwise as seen from the side the normal points to, "
                "or negate the normal");
    expect_span(s, i, 9, 14); /* the three normal numbers */
    i = expect_at(s, "normal-mismatch", 3, "stated normal is zero");
    expect_hint(s, i, NULL);
    expect_at(s, "normal-mismatch", 4, "stated normal is 11.3 degrees from the winding's normal");
    expect_at(s, "normal-mismatch", 5, "stated normal is 1.01 degrees from the winding's normal");
    expect_at(s, "normal-mismatch", 6, "stated normal is 90 degrees from the winding's normal");
    expect_at(s, "normal-mismatch", 8, "stated normal points against the vertex winding");
    expect_count(s, 6); /* a normal's length does not matter (line 7) */
}

/* Polygons too big for the stack buffer take the other path through the same checks. */
static void test_big_polygons(void **state) {
    (void)state;
    text t = {0};
    put(&t, UNITS);
    for (int which = 0; which < 3; which++) {
        put(&t, "defpoly 0 0 1 100");
        for (int i = 0; i < 100; i++) {
            double x = i < 50 ? i : 99 - i, y = i < 50 ? 0 : 1, z = 0;
            if (which == 1 && i == 70) z = 0.5;
            if (which == 2 && i == 80) x = 99 - 79; /* the same as vertex 80 */
            put(&t, "  %g %g %g", x, y, z);
        }
        put(&t, "\n");
    }
    npsoff_diags *s = lint(t.p);
    expect_at(s, "non-planar-polygon", 3, "polygon is not planar: vertex 71 is 0.49 off its plane");
    expect_at(s, "degenerate-polygon", 4, "'defpoly' repeats vertex 80 as vertex 81");
    expect_count(s, 2);
}

static void test_huge_and_tiny_coordinates(void **state) {
    (void)state;
    /* Squares of these overflow or underflow: the checks must neither cry wolf nor go blind. */
    npsoff_diags *s =
        lint(UNITS "defpoly 1 1 1 3  1e200 0 0  0 1e200 0  0 0 1e200\n"
                   "defpoly 1 1 1 3  1e-200 0 0  0 1e-200 0  0 0 1e-200\n"
                   "defpoly 0 0 1 3  1e-200 0 0  0 1e-200 0  0 0 1e-200\n"
                   "defpoly 0 0 1 3  1e-200 0 0  2e-200 0 0  3e-200 0 0\n"
                   "defpoly 0 0 1 3  -1e308 0 0  1e308 0 0  0 1 0\n"
                   "defpoly 0 0 1 3  1e200 0 0  0 1e200 0  0 0 1e200\n"
                   "defpoly 0 0 1 6  1e200 0 0  5e199 8.66025e199 0  -5e199 8.66025e199 0  -1e200 0 1e199"
                   "  -5e199 -8.66025e199 0  5e199 -8.66025e199 0\n");
    expect_at(s, "normal-mismatch", 4, "stated normal is 54.7 degrees from the winding's normal");
    expect_at(s, "degenerate-polygon", 5, "polygon has zero area");
    /* Differences of +-1e308 overflow: line 6 cannot be judged and is left alone. */
    expect_at(s, "normal-mismatch", 7, "stated normal is 54.7 degrees from the winding's normal");
    expect_at(s, "non-planar-polygon", 8, "polygon is not planar: vertex 4 is 5e+198 off its plane");
    expect_at(s, "normal-mismatch", 8, "stated normal is 1.91 degrees from the winding's normal");
    /* The whole object is 2e308 m across: its area and bounds hold in no double, and the
     * runtime would refuse it, so lint does (once: the first value it cannot hold). */
    expect_at(s, "non-finite", 0,
              "the object's surface area cannot be computed: the numbers overflow a double on the way");
    expect_count(s, 6);
}

/* ---- defpmesh ---- */

static void test_pmesh_bad_index(void **state) {
    (void)state;
    npsoff_diags *s = lint(UNITS "defpmesh\n"
                                 "vertices 8  0 0 0  1 0 0  1 1 0  0 1 0  0 0 1  1 0 1  1 1 1  0 1 1\n"
                                 "faces 4\n"
                                 "  4 0 1 2 3\n"
                                 "  3 4 5 8\n"
                                 "  4 4 5 6 7\n"
                                 "  4 1 1 12 99999999999\n" /* bad indices: nothing else is checked */
                                 "defend\n");
    uint32_t i = expect_at(s, "bad-index", 6, "face 1 uses vertex 8; the mesh has 8 vertices");
    expect_span(s, i, 9, 9);
    expect_at(s, "bad-index", 8, "face 3 uses vertex 12; the mesh has 8 vertices");
    expect_at(s, "bad-index", 8, "face 3 uses vertex 99999999999; the mesh has 8 vertices");
    expect_count(s, 3);
    assert_int_equal(last_stats.polygons, 4);
}

static void test_pmesh_faces(void **state) {
    (void)state;
    npsoff_diags *s = lint(UNITS "defpmesh cube\n"
                                 "vertices 9  0 0 0  1 0 0  1 1 0  0 1 0  0 0 1  1 0 1  1 1 1  0 1 1  1 0 1\n"
                                 "faces 6\n"
                                 "  4 0 1 2 3\n"   /* clean */
                                 "  4 0 1 2 1\n"   /* an index twice, not next to each other */
                                 "  4 4 5 8 6\n"   /* 5 and 8 are the same point */
                                 "  3 0 1 1\n"     /* the same index twice in a row: said once */
                                 "  5 0 1 2 6 3\n" /* vertex 6 is half a unit off the others' plane */
                                 "  3 0 3 0\n"
                                 "defend\n");
    expect_at(s, "degenerate-polygon", 6, "face 1 uses vertex 1 twice");
    expect_at(s, "degenerate-polygon", 7, "face 2 has vertices 5 and 8 at the same position");
    expect_at(s, "degenerate-polygon", 8, "face 3 uses vertex 1 twice");
    expect_at(s, "non-planar-polygon", 9, "face 4 is not planar: vertex 6 is 0.537 off its plane");
    expect_at(s, "degenerate-polygon", 10, "face 5 uses vertex 0 twice");
    expect_count(s, 5);
    assert_int_equal(last_stats.polygons, 6);
}

static void test_pmesh_zero_area_and_big_faces(void **state) {
    (void)state;
    text t = {0};
    put(&t, UNITS "defpmesh\nvertices 100");
    for (int i = 0; i < 100; i++)
        put(&t, "  %d %d 0", i < 50 ? i : 99 - i, i < 50 ? 0 : 1);
    put(&t, "\nfaces 4\n  3 0 1 2\n  100");
    for (int i = 0; i < 100; i++)
        put(&t, " %d", i);
    put(&t, "\n  100");
    for (int i = 0; i < 100; i++)
        put(&t, " %d", i == 80 ? 30 : i == 90 ? 70 : i);
    put(&t, "\n  3 0 1 99\ndefend\n");
    npsoff_diags *s = lint(t.p);
    uint32_t i = expect_at(s, "degenerate-polygon", 5, "face 0 has zero area");
    expect_span(s, i, 3, 9); /* the whole face: its size and its indices */
    /* 30 comes back at position 80 and 70 at 90: the first repeat is the one named. */
    i = expect_at(s, "degenerate-polygon", 7, "face 2 uses vertex 30 twice");
    expect_span(s, i, 237, 238);
    expect_count(s, 2);
    assert_int_equal(last_stats.polygons, 4);
}

/* ---- primitives ---- */

static void test_primitives(void **state) {
    (void)state;
    npsoff_diags *s = lint(UNITS "defcylinder radius 0 height -1 quality 4 defend\n"
                                 "defcylinder radius 0.001 height 1 quality 5 defend\n"
                                 "defcone radius -2 height 1 quality 3 defend\n"
                                 "defcone radius 1 height 0.5 quality 4 defend\n"
                                 "defsphere radius 0 quality 7 defend\n"
                                 "defsphere radius 1 quality 8 defend\n"
                                 "defbox size 1 0 -1 quality 5 defend\n"
                                 "defbox size 1 1 1 quality 6 defend\n"
                                 "defbox size 1 1 1 defend\n");
    expect_at(s, "bad-primitive", 2, "'radius' is 0; it must be positive");
    expect_at(s, "bad-primitive", 2, "'height' is -1; it must be positive");
    expect_at(s, "bad-primitive", 2, "'quality' 4 is below the minimum of 5 for 'defcylinder'");
    expect_at(s, "bad-primitive", 4, "'radius' is -2; it must be positive");
    expect_at(s, "bad-primitive", 4, "'quality' 3 is below the minimum of 4 for 'defcone'");
    expect_at(s, "bad-primitive", 6, "'radius' is 0; it must be positive");
    expect_at(s, "bad-primitive", 6, "'quality' 7 is below the minimum of 8 for 'defsphere'");
    uint32_t i = expect_at(s, "bad-primitive", 8, "'size' Y is 0; it must be positive");
    expect_span(s, i, 15, 15);
    expect_at(s, "bad-primitive", 8, "'size' Z is -1; it must be positive");
    expect_at(s, "bad-primitive", 8, "'quality' 5 is below the minimum of 6 for 'defbox'");
    expect_count(s, 10);
    assert_int_equal(last_stats.polygons, 0); /* primitives are not counted */
}

static void test_primitive_axis(void **state) {
    (void)state;
    npsoff_diags *s = lint(UNITS "defcylinder radius 1 height 1 axis 0 1.00005 0 defend\n"
                                 "defcylinder radius 1 height 1 axis 0 1.001 0 defend\n"
                                 "defcone radius 1 height 1 axis 0 0 0 defend\n"
                                 "defcone radius 1 height 1 axis -3 0 4 defend\n"
                                 "defcone radius 1 height 1 axis 0.6 0 -0.8 defend\n"
                                 "defcone radius 1 height 1 axis -0 2 0 defend\n");
    uint32_t i = expect_at(s, "bad-direction", 3, "'axis' has length 1.001; it must be a unit vector");
    expect_hint(s, i, "use 0 1 0");
    expect_span(s, i, 36, 44);
    i = expect_at(s, "bad-direction", 4, "'axis' is zero");
    expect_hint(s, i, NULL);
    i = expect_at(s, "bad-direction", 5, "'axis' has length 5; it must be a unit vector");
    expect_hint(s, i, "use -0.6 0 0.8");
    i = expect_at(s, "bad-direction", 7, "'axis' has length 2; it must be a unit vector");
    expect_hint(s, i, "use 0 1 0"); /* not "-0 1 0" */
    expect_count(s, 4);
}

/* ---- defphysics ---- */

/* The paper's SU-25 sample: its defphysics block is clean, its defforce is not. */
static void test_paper_sample(void **state) {
    (void)state;
    npsoff_diags *s = lint("defunits dimension meters force newtons mass kilos defend\n"
                           "defphysics\n"
                           "location 0.00 0.00 0.00\n"
                           "location_lower -1.00 -0.00 -1.00 location_upper 1.00 0.00 1.00\n"
                           "orientation 0.00 0.00 0.00\n"
                           "orientation_lower 0.00 0.00 0.00 orientation_upper 360.00 360.00 360.00\n"
                           "linear 0.00 0.00 0.00\n"
                           "linear_lower 0.00 -1000.00 -500.00 linear_upper 1000.00 1000.00 500.00\n"
                           "angular 0.00 0.00 0.00\n"
                           "angular_lower -10.00 -10.00 -10.00 angular_upper 10.00 10.00 10.00\n"
                           "mass_amount 25000.00 mass_center 0.00 0.00 0.00\n"
                           "elasticity 0.80\n"
                           "bv_radius 30.00 bv_latitude 15.00 bv_longitude 20.00 bv_vertical 8.0\n"
                           "setviewpoint 0.00 38.241650 0.00\n"
                           "defend\n"
                           "defforce left_jet_engine\n"
                           "force_type non-deforming\n"
                           "force_origin -4.0 0.5 -0.8\n"
                           "force_origin_low 0.0 0.0 0.0\n"
                           "force_origin_high -4.5 0.5 -0.8\n"
                           "force_direction -1.0 0.0 0.0\n"
                           "force_magnitude 8000.0\n"
                           "force_magnitude_constraints 0.0 10000\n"
                           "asleep no\n"
                           "defend\n");
    uint32_t i =
        expect_at(s, "bounds-inverted", 19, "'force_origin_low' is above 'force_origin_high' in X: 0 > -4.5");
    expect_note(s, i, 20, "upper bound given here");
    expect_span(s, i, 18, 28);
    i = expect_at(s, "bounds-inverted", 19, "'force_origin_low' is above 'force_origin_high' in Z: 0 > -0.8");
    expect_note(s, i, 20, "upper bound given here");
    expect_count(s, 2); /* Y is fine, and an inverted range has no inside to be out of */
}

static void test_location_bounds(void **state) {
    (void)state;
    npsoff_diags *s = lint(UNITS "defphysics\n"
                                 "location 100 200 300\n"
                                 "location_lower 0.5 2 -1\n"
                                 "location_upper 1 1 -0.5\n"
                                 "defend\n"
                                 "defphysics location_lower 9 9 9 defend\n"); /* only the first counts */
    uint32_t i = expect_at(s, "value-out-of-bounds", 4,
                           "'location_lower' X is 0.5: the bounds are relative to the initial location, "
                           "so lower bounds must be <= 0");
    expect_span(s, i, 16, 18);
    i = expect_at(s, "bounds-inverted", 4, "'location_lower' is above 'location_upper' in Y: 2 > 1");
    expect_note(s, i, 5, "upper bound given here");
    expect_at(s, "value-out-of-bounds", 5,
              "'location_upper' Z is -0.5: the bounds are relative to the initial location, "
              "so upper bounds must be >= 0");
    expect_at(s, "duplicate-definition", 7, "a second 'defphysics' block");
    expect_count(s, 4);

    s = lint(UNITS "defphysics location 5 5 5 location_lower 0 -0 -1 location_upper 0 1 0 defend\n");
    expect_count(s, 0);
}

static void test_orientation_bounds(void **state) {
    (void)state;
    npsoff_diags *s = lint(UNITS "defphysics\n"
                                 "orientation 400 30 400\n"
                                 "orientation_lower 0 -10 0\n"
                                 "orientation_upper 360 10 359\n"
                                 "defend\n");
    /* X spans a full turn: free.  Z spans 359 degrees: bounded. */
    uint32_t i =
        expect_at(s, "value-out-of-bounds", 3, "'orientation' Y is 30, above 'orientation_upper' 10");
    expect_note(s, i, 5, "upper bound given here");
    expect_span(s, i, 17, 18);
    expect_at(s, "value-out-of-bounds", 3, "'orientation' Z is 400, above 'orientation_upper' 359");
    expect_count(s, 2);

    /* Inverted bounds have no inside: the value is not also out of them. */
    s = lint(UNITS
             "defphysics orientation 0 0 20 orientation_lower 10 0 30 orientation_upper 5 0 0 defend\n");
    expect_at(s, "bounds-inverted", 2, "'orientation_lower' is above 'orientation_upper' in X: 10 > 5");
    expect_at(s, "bounds-inverted", 2, "'orientation_lower' is above 'orientation_upper' in Z: 30 > 0");
    expect_count(s, 2);

    /* The default orientation is 0; one bound alone is a half-open range. */
    s = lint(UNITS "defphysics\norientation_lower 5 -720 0\norientation_upper 10 0 0\ndefend\n");
    i = expect_at(s, "value-out-of-bounds", 3,
                  "the default 'orientation' X of 0 is below 'orientation_lower' 5");
    expect_no_note(s, i);
    expect_span(s, i, 19, 19);
    expect_count(s, 1);

    /* In radians a full turn is 6.28318..., written to six figures. */
    s = lint("defunits angle radians defend\n"
             "defphysics orientation 7 1 0 orientation_lower 0 0 0 orientation_upper 6.28318 0.5 0 defend\n");
    expect_at(s, "value-out-of-bounds", 2, "'orientation' Y is 1, above 'orientation_upper' 0.5");
    expect_count(s, 1);
}

static void test_velocity_bounds(void **state) {
    (void)state;
    npsoff_diags *s = lint(UNITS "defphysics\n"
                                 "linear 5 0 -1\n"
                                 "linear_lower 0 -1 -1\n"
                                 "linear_upper 1 1 1\n"
                                 "angular_lower 1 -1 -1\n"
                                 "angular_upper 2 -2 1\n"
                                 "defend\n");
    expect_at(s, "value-out-of-bounds", 3, "'linear' X is 5, above 'linear_upper' 1");
    expect_at(s, "value-out-of-bounds", 6, "the default 'angular' X of 0 is below 'angular_lower' 1");
    uint32_t i = expect_at(s, "bounds-inverted", 6, "'angular_lower' is above 'angular_upper' in Y: -1 > -2");
    expect_note(s, i, 7, "upper bound given here");
    expect_count(s, 3);
}

static void test_mass_and_values(void **state) {
    (void)state;
    npsoff_diags *s = lint(UNITS "defphysics\n"
                                 "mass_amount 0\n"
                                 "density -1\n"
                                 "inertia 1 0 -2 -5 -5 -5\n"
                                 "elasticity 1.5\n"
                                 "bv_radius 0\n"
                                 "bv_latitude -1\n"
                                 "bv_longitude 0\n"
                                 "bv_vertical -0.5\n"
                                 "defend\n");
    expect_at(s, "bad-mass", 3, "'mass_amount' is 0; it must be positive");
    expect_at(s, "bad-mass", 4, "'density' is -1; it must be positive");
    uint32_t i = expect_at(s, "bad-mass", 5, "'inertia' Iyy is 0; it must be positive");
    expect_span(s, i, 11, 11);
    expect_at(s, "bad-mass", 5, "'inertia' Izz is -2; it must be positive");
    expect_at(s, "bad-elasticity", 6, "'elasticity' is 1.5; it must be in [0, 1]");
    expect_at(s, "bad-value", 7, "'bv_radius' is 0; it must be positive");
    expect_at(s, "bad-value", 8, "'bv_latitude' is -1; it must be positive");
    expect_at(s, "bad-value", 9, "'bv_longitude' is 0; it must be positive");
    expect_at(s, "bad-value", 10, "'bv_vertical' is -0.5; it must be positive");
    expect_count(s, 9);

    s = lint(UNITS "defphysics mass_amount 0.000001 density 1e-9 inertia 1 1 1 -0.1 -0.1 -0.1 elasticity 0 "
                   "bv_radius 0.1 bv_latitude 0.1 bv_longitude 0.1 bv_vertical 0.1 defend\n");
    expect_count(s, 0);
    s = lint(UNITS "defphysics elasticity 1 defend\ndefphysics elasticity -0.1 defend\n");
    expect_at(s, "duplicate-definition", 3, "a second 'defphysics' block");
    expect_count(s, 1);
    s = lint(UNITS "defphysics elasticity -0.1 defend\n");
    expect_at(s, "bad-elasticity", 2, "'elasticity' is -0.1; it must be in [0, 1]");
    expect_count(s, 1);
}

/* Malformed fields were reported by the shape checker; no pass reads them. */
/* A field with too few arguments is not checked further; one with too many has the extras
 * reported and dropped, and what it does take is checked as usual. */
static void test_malformed_fields_ignored(void **state) {
    (void)state;
    npsoff_diags *s = lint(UNITS "defphysics elasticity 2 3 location_lower 1 1 defend\n"
                                 "defpoly 0 0 1 3  0 0 0  0 0 0\n"
                                 "defcylinder radius -1 x height 1 defend\n");
    expect_count(s, 6);
    assert_int_equal(count_rule(s, "wrong-arg-count"), 2); /* elasticity's extra, location_lower's missing */
    assert_int_equal(count_rule(s, "bad-elasticity"), 1);  /* 2 is still checked */
    assert_int_equal(count_rule(s, "vertex-count-mismatch"), 1);
    assert_int_equal(count_rule(s, "degenerate-polygon"), 0); /* the short polygon is not checked */
    assert_int_equal(count_rule(s, "bad-primitive"), 1);      /* radius -1 is still checked */
    assert_int_equal(count_rule(s, "unknown-keyword"), 1);    /* 'x' */
    assert_int_equal(last_stats.polygons, 0);
}

/* ---- defforce ---- */

static void test_force_origin(void **state) {
    (void)state;
    npsoff_diags *s =
        lint(UNITS "defforce a\n"
                   "force_direction 1 0 0\n"
                   "force_origin 1 2 3\n"
                   "force_origin_low 2 0 0\n"
                   "force_origin_high 3 1 4\n"
                   "defend\n"
                   "defforce b force_direction 1 0 0 force_origin_high -1 0 0 defend\n"
                   "defforce c force_direction 1 0 0 force_origin 5 5 5 force_origin_low 5 5 5 defend\n"
                   "defforce d force_direction 1 0 0 force_origin_low -1 -1 -1 defend\n");
    uint32_t i = expect_at(s, "origin-out-of-range", 4, "'force_origin' X is 1, below 'force_origin_low' 2");
    expect_note(s, i, 5, "lower bound given here");
    expect_span(s, i, 14, 14);
    i = expect_at(s, "origin-out-of-range", 4, "'force_origin' Y is 2, above 'force_origin_high' 1");
    expect_note(s, i, 6, "upper bound given here");
    i = expect_at(s, "origin-out-of-range", 8,
                  "the default 'force_origin' X of 0 is above 'force_origin_high' -1");
    expect_no_note(s, i);
    expect_count(s, 3);

    s = lint(UNITS "defforce a force_direction 1 0 0 force_origin 1 2 3 force_origin_low 2 0 5 "
                   "force_origin_high 1 2 4 defend\n");
    expect_at(s, "bounds-inverted", 2, "'force_origin_low' is above 'force_origin_high' in X: 2 > 1");
    expect_at(s, "bounds-inverted", 2, "'force_origin_low' is above 'force_origin_high' in Z: 5 > 4");
    expect_count(s, 2);
}

static void test_force_magnitude(void **state) {
    (void)state;
    npsoff_diags *s =
        lint(UNITS
             "defforce a force_direction 1 0 0 force_magnitude 12000\n"
             "  force_magnitude_constraints 0 10000 defend\n"
             "defforce b force_direction 1 0 0 force_magnitude_constraints 100 200 defend\n"
             "defforce c force_direction 1 0 0 force_magnitude_constraints 100 10 defend\n"
             "defforce d force_direction 1 0 0 force_magnitude -10 force_magnitude_constraints -5 10 defend\n"
             "defforce e force_direction 1 0 0 force_magnitude_constraints -5 10 defend\n"
             "defforce f force_direction 1 0 0 force_magnitude 10 force_magnitude_constraints -5 10 defend\n"
             "defforce g force_direction 1 0 0 force_magnitude 1e9 defend\n");
    uint32_t i = expect_at(s, "magnitude-out-of-range", 2,
                           "'force_magnitude' is 12000, above the upper constraint 10000");
    expect_note(s, i, 3, "upper bound given here");
    i = expect_at(s, "magnitude-out-of-range", 4,
                  "the default 'force_magnitude' of 0 is below the lower constraint 100");
    expect_span(s, i, 62, 64);
    i = expect_at(s, "bounds-inverted", 5,
                  "'force_magnitude_constraints' lower bound is above its upper bound: 100 > 10");
    expect_span(s, i, 62, 67);
    i = expect_at(s, "magnitude-out-of-range", 6, "'force_magnitude' is -10, below the lower constraint -5");
    expect_note(s, i, 6, "lower bound given here");
    expect_count(s, 4); /* a negative lower constraint is reverse thrust: fine */
}

static void test_force_direction_and_duration(void **state) {
    (void)state;
    npsoff_diags *s =
        lint(UNITS "defforce a force_direction 1 1 0 defend\n"
                   "defforce b force_direction 0 0 0 defend\n"
                   "defforce c force_direction 0 0 1.00005 defend\n"
                   "defforce d force_direction 0 0 -1.001 defend\n"
                   "defforce e force_direction 0.6 0.8 0 force_type deforming force_duration 0 defend\n"
                   "defforce f force_direction 0.6 0.8 0 force_type deforming force_duration 0.001 defend\n"
                   "defforce g force_direction -0 0 -2 defend\n");
    uint32_t i =
        expect_at(s, "bad-direction", 2, "'force_direction' has length 1.414; it must be a unit vector");
    expect_hint(s, i, "use 0.707107 0.707107 0");
    expect_span(s, i, 28, 32);
    i = expect_at(s, "bad-direction", 3, "'force_direction' is zero");
    expect_hint(s, i, NULL);
    i = expect_at(s, "bad-direction", 5, "'force_direction' has length 1.001; it must be a unit vector");
    expect_hint(s, i, "use 0 0 -1");
    expect_at(s, "bad-value", 6, "'force_duration' is 0; it must be positive");
    i = expect_at(s, "bad-direction", 8, "'force_direction' has length 2; it must be a unit vector");
    expect_hint(s, i, "use 0 0 -1");
    expect_count(s, 5);
}

/* ---- defglobalforce ---- */

static void test_global_force(void **state) {
    (void)state;
    npsoff_diags *s = lint(
        UNITS
        "defglobalforce g force_type gravity defend\n"
        "defglobalforce g2 force_type gravity force_direction 0 -1 0 acceleration 1.62 defend\n"
        "defglobalforce g3 force_type gravity acceleration -9.8 force_magnitude 3 defend\n"
        "defglobalforce k force_type constant force_direction 0 2 0 force_magnitude -5 defend\n"
        "defglobalforce k2 force_type constant acceleration 3 linear_drag 1 defend\n"
        "defglobalforce d force_type drag linear_drag 0.5 quadratic_drag 0 defend\n"
        "defglobalforce d2 force_type drag linear_drag -1 quadratic_drag -0.1 force_direction 0 1 0 defend\n"
        "defglobalforce d3 force_type drag acceleration 0 force_magnitude 0 defend\n"
        "defglobalforce z force_type gravity force_direction 0 0 0 defend\n");
    expect_at(s, "bad-value", 4, "'acceleration' is -9.8; it must not be negative");
    uint32_t i = expect_at(s, "bad-value", 4, "'force_magnitude' has no effect on a 'gravity' force");
    expect_span(s, i, 56, 70);
    i = expect_at(s, "bad-direction", 5, "'force_direction' has length 2; it must be a unit vector");
    expect_hint(s, i, "use 0 1 0");
    expect_at(s, "bad-value", 6, "'acceleration' has no effect on a 'constant' force");
    expect_at(s, "bad-value", 6, "'linear_drag' has no effect on a 'constant' force");
    expect_at(s, "bad-value", 8, "'linear_drag' is -1; it must not be negative");
    expect_at(s, "bad-value", 8, "'quadratic_drag' is -0.1; it must not be negative");
    expect_at(s, "bad-value", 8, "'force_direction' has no effect on a 'drag' force");
    expect_at(s, "bad-value", 9, "'acceleration' has no effect on a 'drag' force");
    expect_at(s, "bad-value", 9, "'force_magnitude' has no effect on a 'drag' force");
    expect_at(s, "bad-direction", 10, "'force_direction' is zero");
    expect_count(s, 11);
}

/* ---- materials, lights, lighting models ---- */

static void test_material(void **state) {
    (void)state;
    npsoff_diags *s = lint(UNITS "defmaterial m\n"
                                 "emission 0 0 1.01\n"
                                 "ambient 1.2 0 -0.1\n"
                                 "diffuse 0 -0.0001 0\n"
                                 "specular 2 0 0\n"
                                 "shininess 128.5\n"
                                 "alpha -0.5\n"
                                 "defend\n"
                                 "defmaterial ok emission 0 0 0 ambient 1 1 1 diffuse 0 0 0 specular 1 0 1 "
                                 "shininess 128 alpha 0 defend\n"
                                 "defmaterial ok2 shininess 0 alpha 1 defend\n"
                                 "setmaterial m\nsetmaterial ok\nsetmaterial ok2\n");
    expect_at(s, "bad-value", 3, "'emission' B is 1.01; it must be in [0, 1]");
    uint32_t i = expect_at(s, "bad-value", 4, "'ambient' R is 1.2; it must be in [0, 1]");
    expect_span(s, i, 9, 11);
    expect_at(s, "bad-value", 4, "'ambient' B is -0.1; it must be in [0, 1]");
    expect_at(s, "bad-value", 5, "'diffuse' G is -0.0001; it must be in [0, 1]");
    expect_at(s, "bad-value", 6, "'specular' R is 2; it must be in [0, 1]");
    expect_at(s, "bad-value", 7, "'shininess' is 128.5; it must be in [0, 128]");
    expect_at(s, "bad-value", 8, "'alpha' is -0.5; it must be in [0, 1]");
    expect_count(s, 7);
}

static void test_light(void **state) {
    (void)state;
    npsoff_diags *s =
        lint(UNITS "deflight a color 1 1.5 1 ambient -1 0 0 spot_exponent 200 defend\n"
                   "deflight b spot_cutoff 120 spot_direction 0 0 0 defend\n"
                   "deflight c spot_cutoff 90.5 defend\n"
                   "deflight d spot_cutoff -1 defend\n"
                   "deflight e spot_cutoff 90 spot_exponent 128 spot_direction 0 0 -5 color 0 0 0 defend\n"
                   "deflight f spot_cutoff 180 spot_exponent 0 defend\n"
                   "deflight g spot_cutoff 0 defend\n"
                   "setlight a\nsetlight b\nsetlight c\nsetlight d\nsetlight e\nsetlight f\nsetlight g\n");
    expect_at(s, "bad-value", 2, "'color' G is 1.5; it must be in [0, 1]");
    expect_at(s, "bad-value", 2, "'ambient' R is -1; it must be in [0, 1]");
    expect_at(s, "bad-value", 2, "'spot_exponent' is 200; it must be in [0, 128]");
    expect_at(s, "bad-value", 3, "'spot_cutoff' is 120; it must be in [0, 90] or 180");
    uint32_t i = expect_at(s, "bad-direction", 3, "'spot_direction' is zero");
    expect_span(s, i, 43, 47);
    expect_at(s, "bad-value", 4, "'spot_cutoff' is 90.5; it must be in [0, 90] or 180");
    expect_at(s, "bad-value", 5, "'spot_cutoff' is -1; it must be in [0, 90] or 180");
    expect_count(s, 7);

    /* Radians: pi and pi/2 written to five or six figures mean 180 and 90 degrees. */
    s = lint("defunits angle radians defend\n"
             "deflight a spot_cutoff 3.14159 defend\n"
             "deflight b spot_cutoff 1.5708 defend\n"
             "deflight c spot_cutoff 2 defend\n"
             "deflight d spot_cutoff 3.1 defend\n"
             "setlight a\nsetlight b\nsetlight c\nsetlight d\n");
    expect_at(s, "bad-value", 4,
              "'spot_cutoff' is 2 radians (114.6 degrees); it must be in [0, 90] degrees or 180");
    expect_at(s, "bad-value", 5,
              "'spot_cutoff' is 3.1 radians (177.6 degrees); it must be in [0, 90] degrees or 180");
    expect_count(s, 2);
}

static void test_lmodel(void **state) {
    (void)state;
    npsoff_diags *s = lint(UNITS "deflmodel a ambient 0 0 2 attenuation -1 -0.5 attenuation2 -0.5 defend\n"
                                 "deflmodel b ambient 0 0 1 attenuation 0 0 attenuation2 0 defend\n"
                                 "setlmodel a\nsetlmodel b\n");
    expect_at(s, "bad-value", 2, "'ambient' B is 2; it must be in [0, 1]");
    expect_at(s, "bad-value", 2, "'attenuation' constant factor is -1; it must not be negative");
    expect_at(s, "bad-value", 2, "'attenuation' linear factor is -0.5; it must not be negative");
    expect_at(s, "bad-value", 2, "'attenuation2' is -0.5; it must not be negative");
    expect_count(s, 4);
}

/* ---- thresholds, controls, mappings ---- */

static void test_threshold(void **state) {
    (void)state;
    npsoff_diags *s = lint(UNITS "setthreshold break -1 bend 5\n"
                                 "setthreshold break 5 bend -0.5\n"
                                 "setthreshold break 0 bend 0\n");
    uint32_t i =
        expect_at(s, "bad-value", 2, "'setthreshold' break threshold is -1; it must not be negative");
    expect_span(s, i, 20, 21);
    expect_at(s, "bad-value", 3, "'setthreshold' bend threshold is -0.5; it must not be negative");
    expect_count(s, 2);
}

static void test_control(void **state) {
    (void)state;
    npsoff_diags *s = lint(
        UNITS "defcontrol stick\n"
              "translation 0 5 0\n"
              "translation_lower -1 -1 -1\n"
              "translation_upper 1 1 1\n"
              "rotation_lower 10 0 0\n"
              "rotation_upper 5 0 0\n"
              "defend\n"
              "defcontrol pedals rotation_lower 10 -5 0 defend\n"
              "defcontrol throttle translation 1 0 0 translation_lower 1 0 0 translation_upper 1 0 0 defend\n"
              "defforce f force_direction 1 0 0 defend\n"
              "defmapping m1 object stick force f defend\n"
              "defmapping m2 object pedals force f defend\n"
              "defmapping m3 object throttle force f\n"
              "  rot_to_force_origin 0 0 0 0 0 0 0 0 0 trans_to_force_vector 0 0 0 0 0 0 0 0 0 defend\n");
    uint32_t i = expect_at(s, "value-out-of-bounds", 3, "'translation' Y is 5, above 'translation_upper' 1");
    expect_note(s, i, 5, "upper bound given here");
    i = expect_at(s, "bounds-inverted", 6, "'rotation_lower' is above 'rotation_upper' in X: 10 > 5");
    expect_note(s, i, 7, "upper bound given here");
    expect_at(s, "value-out-of-bounds", 9, "the default 'rotation' X of 0 is below 'rotation_lower' 10");
    expect_count(s, 3); /* an all-zero mapping matrix is no mistake */
}

/* Key poses: one axis per mapping, values strictly increasing as written, at least two, and
 * never beside matrices.  A repeated key is not a repeated field. */
static void test_mapping_keys(void **state) {
    (void)state;
    npsoff_diags *s =
        lint(UNITS "defcontrol stick rotation_lower -20 0 -15 rotation_upper 20 0 15 defend\n"
                   "defforce f force_direction 0 1 0 defend\n"
                   "defmapping good object stick force f\n"
                   "  key_rotation pitch -15  0 0 0  0 -500 0\n"
                   "  key_rotation pitch 0  0 0 0  0 0 0\n"
                   "  key_rotation pitch 15  0 0 0  0 500 0\n"
                   "defend\n"
                   "defmapping axes object stick force f\n"
                   "  key_rotation pitch -15  0 0 0  0 -500 0\n"
                   "  key_rotation roll 0  0 0 0  0 0 0\n"
                   "  key_translation x 0.1  0 0 0  0 0 0\n"
                   "  key_rotation pitch 15  0 0 0  0 500 0\n"
                   "defend\n"
                   "defmapping order object stick force f\n"
                   "  key_rotation yaw 10  0 0 0  0 0 0\n"
                   "  key_rotation yaw 5  0 0 0  0 0 0\n"
                   "  key_rotation yaw 5  0 0 0  0 0 0\n"
                   "defend\n"
                   "defmapping lonely object stick force f key_translation y 1 0 0 0 0 0 0 defend\n"
                   "defmapping mixed object stick force f\n"
                   "  key_rotation roll -20 0 0 0 0 0 0\n"
                   "  rot_to_force_vector 0 0 0 0 0 0 0 0 0\n"
                   "  key_rotation roll 20 0 0 0 0 0 0\n"
                   "defend\n");
    uint32_t i =
        expect_at(s, "bad-keys", 11,
                  "'key_rotation roll' in mapping 'axes', whose first key is 'key_rotation pitch': all "
                  "keys of one mapping follow one axis");
    expect_span(s, i, 3, 19);
    expect_note(s, i, 10, "the first key is here");
    i = expect_at(
        s, "bad-keys", 12,
        "'key_translation x' in mapping 'axes', whose first key is 'key_rotation pitch': all keys of "
        "one mapping follow one axis");
    expect_note(s, i, 10, "the first key is here");
    i = expect_at(s, "bad-keys", 17,
                  "key value 5 is not above the key before it, 10: the values of a mapping's keys must "
                  "increase strictly, in the order written");
    expect_span(s, i, 20, 20);
    expect_note(s, i, 16, "the key before");
    i = expect_at(
        s, "bad-keys", 18,
        "key value 5 is not above the key before it, 5: the values of a mapping's keys must increase "
        "strictly, in the order written");
    expect_note(s, i, 17, "the key before");
    i = expect_at(s, "bad-keys", 20,
                  "mapping 'lonely' has only one key pose; interpolating needs at least two");
    expect_hint(s, i, "add a key at another value, or use the matrices");
    expect_span(s, i, 40, 56);
    i = expect_at(
        s, "mixed-mapping", 23,
        "mapping 'mixed' has both key poses and 'rot_to_force_vector': a mapping gives one or the other");
    expect_hint(s, i, "split it into two mappings of the same force: their changes add up");
    expect_note(s, i, 22, "its first key pose is here");
    assert_int_equal(count_rule(s, "repeated-field"), 0);
    expect_count(s, 6);
}

/* Malformed keys are reported by the shape check and then left alone: no curve is judged
 * from them, and a mapping whose every key is malformed is not "only one key". */
static void test_malformed_keys(void **state) {
    (void)state;
    npsoff_diags *s = lint(UNITS "defcontrol stick rotation_upper 10 0 0 defend\n"
                                 "defforce f force_direction 0 1 0 defend\n"
                                 "defmapping m object stick force f\n"
                                 "  key_rotation sideways 1 0 0 0 0 0 0\n"
                                 "  key_rotation pitch 1 2 3\n"
                                 "  key_translation 1 0 0 0 0 0 0 0\n"
                                 "defend\n");
    expect_at(s, "bad-value", 5, "unknown key_rotation 'sideways'");
    expect_at(s, "wrong-arg-count", 6,
              "'key_rotation' takes 'roll', 'yaw' or 'pitch' and 7 numbers; 4 given");
    expect_at(s, "wrong-arg-type", 7, "'key_translation' takes a word; found a number");
    expect_count(s, 3);
}

/* The bend spring: stiffness positive, damping not negative (zero is an undamped spring). */
static void test_bend_spring(void **state) {
    (void)state;
    npsoff_diags *s = lint(UNITS "defphysics bend_stiffness 0 bend_damping -1 defend\n");
    uint32_t i = expect_at(s, "bad-value", 2,
                           "'bend_stiffness' is 0: a bent polygon's point of impact would never spring back; "
                           "give a positive stiffness, or leave it out to have it computed");
    expect_span(s, i, 27, 27);
    expect_at(s, "bad-value", 2, "'bend_damping' is -1; it must not be negative");
    expect_count(s, 2);
    s = lint(UNITS "defphysics bend_stiffness -5 bend_damping 0 defend\n");
    expect_at(s, "bad-value", 2, "'bend_stiffness' is -5; it must be positive");
    expect_count(s, 1);
    s = lint(UNITS "defphysics bend_stiffness 2e5 bend_damping 300 defend\n");
    expect_count(s, 0);
    s = lint(UNITS "defphysics bend_stiffness 1e999 defend\n");
    expect_at(s, "non-finite", 2, "number '1e999' is too large to be finite");
    expect_count(s, 1);
    s = lint(UNITS "defforce f force_direction 1 0 0 bend_damping 5 defend\n");
    i = expect_at(s, "misplaced-keyword", 2, "'bend_damping' is not a field of 'defforce'");
    expect_hint(s, i, "'bend_damping' belongs in 'defphysics'");
    expect_count(s, 1);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_teardown(test_defpoly_clean, teardown),
        cmocka_unit_test_teardown(test_degenerate_repeat, teardown),
        cmocka_unit_test_teardown(test_zero_area, teardown),
        cmocka_unit_test_teardown(test_non_planar, teardown),
        cmocka_unit_test_teardown(test_normal_mismatch, teardown),
        cmocka_unit_test_teardown(test_big_polygons, teardown),
        cmocka_unit_test_teardown(test_huge_and_tiny_coordinates, teardown),
        cmocka_unit_test_teardown(test_pmesh_bad_index, teardown),
        cmocka_unit_test_teardown(test_pmesh_faces, teardown),
        cmocka_unit_test_teardown(test_pmesh_zero_area_and_big_faces, teardown),
        cmocka_unit_test_teardown(test_primitives, teardown),
        cmocka_unit_test_teardown(test_primitive_axis, teardown),
        cmocka_unit_test_teardown(test_paper_sample, teardown),
        cmocka_unit_test_teardown(test_location_bounds, teardown),
        cmocka_unit_test_teardown(test_orientation_bounds, teardown),
        cmocka_unit_test_teardown(test_velocity_bounds, teardown),
        cmocka_unit_test_teardown(test_mass_and_values, teardown),
        cmocka_unit_test_teardown(test_malformed_fields_ignored, teardown),
        cmocka_unit_test_teardown(test_force_origin, teardown),
        cmocka_unit_test_teardown(test_force_magnitude, teardown),
        cmocka_unit_test_teardown(test_force_direction_and_duration, teardown),
        cmocka_unit_test_teardown(test_global_force, teardown),
        cmocka_unit_test_teardown(test_material, teardown),
        cmocka_unit_test_teardown(test_light, teardown),
        cmocka_unit_test_teardown(test_lmodel, teardown),
        cmocka_unit_test_teardown(test_threshold, teardown),
        cmocka_unit_test_teardown(test_control, teardown),
        cmocka_unit_test_teardown(test_mapping_keys, teardown),
        cmocka_unit_test_teardown(test_malformed_keys, teardown),
        cmocka_unit_test_teardown(test_bend_spring, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
