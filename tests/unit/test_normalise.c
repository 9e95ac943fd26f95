/* test_normalise.c - `offc normalise`: the rewriter (compiler/normalise.c) byte for byte, its
 * number printing, idempotence and round trips on every example, and the
 * command's exit codes and failure behaviour. */
#define _GNU_SOURCE
#include "testutil.h"
#include "testcli.h"

#include <dirent.h>
#include <math.h>
#include <stdlib.h>

#include "grammar.h"
#include "units.h"

static const char *const examples[] = {"examples/auv.off",        "examples/breakable_cube.off",
                                       "examples/cube.off",       "examples/jet.off",
                                       "examples/primitives.off", "examples/su25.off"};
#define NEXAMPLES (sizeof examples / sizeof *examples)

/* ---- helpers ---- */

static npsoff_normalise_target si(void) {
    npsoff_normalise_target t;
    npsoff_normalise_target_si(&t);
    return t;
}

static npsoff_normalise_target imperial(bool degrees) {
    npsoff_normalise_target t = si();
    t.unit[NPSOFF_QUANTITY_LENGTH] = "feet";
    t.unit[NPSOFF_QUANTITY_FORCE] = "lbf";
    t.unit[NPSOFF_QUANTITY_MASS] = "slugs";
    if (degrees) t.unit[NPSOFF_QUANTITY_ANGLE] = "degrees";
    return t;
}

/* Rewrites text; returns a malloc'd copy of the result (so the caller frees with free()), or
 * NULL with *status set when refused.  diags may be NULL. */
static char *rewrite(const char *text, const npsoff_normalise_target *to, npsoff_status *status,
                     npsoff_diags **diags) {
    npsoff_diags *s = npsoff_diags_new(0);
    char *out = NULL, *copy = NULL;
    size_t n = 0;
    npsoff_status st = npsoff_normalise_buffer("t.off", text, strlen(text), to, s, &out, &n);
    if (status)
        *status = st;
    else if (st != NPSOFF_OK) {
        npsoff_diags_sort(s);
        char buf[2048];
        render_all(s, buf, sizeof buf);
        fail_msg("rewrite refused (status %d):\n%s", (int)st, buf);
    }
    if (out) {
        assert_int_equal(strlen(out), n);
        copy = strdup(out);
    }
    npsoff_normalise_free(out);
    if (diags)
        *diags = s;
    else
        npsoff_diags_free(s);
    return copy;
}

static void expect_rewrite(const char *text, const npsoff_normalise_target *to, const char *expected) {
    char *got = rewrite(text, to, NULL, NULL);
    if (strcmp(got, expected) != 0) print_error("--- expected\n%s--- got\n%s---\n", expected, got);
    assert_string_equal(got, expected);
    free(got);
}

static void expect_lint_clean(const char *name, const char *text) {
    npsoff_diags *s = npsoff_diags_new(0);
    assert_int_equal(npsoff_lint_buffer(name, text, strlen(text), NULL, s, NULL), NPSOFF_OK);
    if (npsoff_diags_errors(s) || npsoff_diags_warnings(s)) {
        npsoff_diags_sort(s);
        char buf[4096];
        render_all(s, buf, sizeof buf);
        fail_msg("%s is not lint-clean:\n%s", name, buf);
    }
    npsoff_diags_free(s);
}

/* ---- number printing ---- */

static void test_shortest_numbers(void **state) {
    (void)state;
    static const struct {
        double v;
        const char *text;
    } table[] = {
        {0.1, "0.1"},
        {1.0 / 3.0, "0.3333333333333333"},
        {2.0 / 3.0, "0.6666666666666666"},
        {0.1 + 0.2, "0.30000000000000004"}, /* the 17 digits only when needed */
        {3.048, "3.048"},
        {0.3048 * 3.0, "0.9144000000000001"},
        {100.0, "100"},
        {3048.0, "3048"},
        {1234567.0, "1234567"},
        {1e6, "1000000"},
        {1.5e6, "1500000"},
        {123456789.0, "123456789"},
        {1e9, "1e9"},
        {2.5e10, "2.5e10"},
        {1e21, "1e21"},
        {123456789012.0, "123456789012"},
        {0.001, "0.001"},
        {0.0001, "0.0001"},
        {0.00012, "0.00012"},
        {1e-5, "1e-5"},
        {1.25e-5, "1.25e-5"},
        {1.5e-7, "1.5e-7"},
        {-2.5, "-2.5"},
        {-1e-300, "-1e-300"},
        {0.0, "0"},
        {-0.0, "-0"},
        {5e-324, "5e-324"},
        {1.7976931348623157e308, "1.7976931348623157e308"},
        {9.80665, "9.80665"},
    };
    for (size_t i = 0; i < sizeof table / sizeof *table; i++) {
        char buf[32];
        size_t n = npsoff_format_number(table[i].v, buf);
        assert_int_equal(n, strlen(buf));
        if (strcmp(buf, table[i].text) != 0)
            fail_msg("%.17g printed as '%s', not '%s'", table[i].v, buf, table[i].text);
    }
}

/* The %g form offc's JSON and CSV print: as printf's %.15g unless that does not read back,
 * then %.16g, then %.17g. */
static void test_numbers_g_form(void **state) {
    (void)state;
    static const struct {
        double v;
        const char *text;
    } table[] = {
        {0.1, "0.1"},
        {0.30000000000000004, "0.30000000000000004"},
        {1e21, "1e+21"},
        {1e-5, "1e-05"},
        {-0.0, "-0"},
        {150, "150"},
        {1.0 / 3, "0.3333333333333333"},
        {5e-324, "4.94065645841247e-324"},
        {1.7976931348623157e308, "1.7976931348623157e+308"},
    };
    for (size_t i = 0; i < sizeof table / sizeof *table; i++) {
        char buf[32];
        size_t n = npsoff_format_number_g(table[i].v, buf);
        assert_int_equal(n, strlen(buf));
        if (strcmp(buf, table[i].text) != 0)
            fail_msg("%.17g printed as '%s', not '%s'", table[i].v, buf, table[i].text);
        assert_true(strtod(buf, NULL) == table[i].v);
    }
}

/* For many doubles: the text reads back exactly, has no more digits than needed, and has
 * neither '.' nor exponent only when the value is whole. */
static void test_shortest_numbers_property(void **state) {
    (void)state;
    srand(12345);
    for (int i = 0; i < 20000; i++) {
        double m = (double)rand() / RAND_MAX + (double)rand() / RAND_MAX / RAND_MAX;
        int e = rand() % 80 - 40;
        double v = ldexp(m, e) * (rand() % 2 ? 1 : -1);
        if (i % 7 == 0) v = (double)(rand() % 100000) * (i % 3 ? 0.3048 : 1.0);
        char buf[32];
        npsoff_format_number(v, buf);
        assert_true(strtod(buf, NULL) == v);
        size_t digits = 0;
        bool lead = true;
        for (const char *p = buf; *p && *p != 'e'; p++) {
            if (*p < '0' || *p > '9') continue;
            if (lead && *p == '0') continue;
            lead = false;
            digits++;
        }
        /* trailing zeros of a whole number are not significant digits */
        const char *end = strchr(buf, 'e') ? strchr(buf, 'e') : buf + strlen(buf);
        if (!memchr(buf, '.', (size_t)(end - buf)))
            for (const char *p = end; p > buf && p[-1] == '0' && digits > 1; p--)
                digits--;
        if (digits > 1) {
            char shorter[48];
            snprintf(shorter, sizeof shorter, "%.*e", (int)digits - 2, v);
            if (strtod(shorter, NULL) == v)
                fail_msg("%.17g printed as '%s' but '%s' is shorter", v, buf, shorter);
        }
        if (!strchr(buf, '.') && !strchr(buf, 'e')) assert_true(v == floor(v));
    }
}

/* ---- the rewriter, byte for byte ---- */

static const char crate[] = "/* crate.off - a crate, measured in feet. */\n"
                            "\n"
                            "defunits\n"
                            "    dimension feet      /* lengths */\n"
                            "    force lbf\n"
                            "defend\n"
                            "\n"
                            "/* The crate itself: ten by five by two and a half. */\n"
                            "defbox crate\n"
                            "    size 10 5 2.5       /* feet */\n"
                            "    center 0 0.00 -0.0\n"
                            "    orientation 0 90 0  /* degrees: the file does not say, so the default */\n"
                            "    quality 006\n"
                            "defend\n"
                            "defglobalforce g force_type gravity acceleration 32.174 defend\n";

static void test_comments_and_layout_kept(void **state) {
    (void)state;
    npsoff_normalise_target t = si();
    expect_rewrite(
        crate, &t,
        "/* crate.off - a crate, measured in feet. */\n"
        "\n"
        "defunits\n"
        "    dimension meters      /* lengths */\n"
        "    force newtons\n"
        "    angle radians\n"
        "defend\n"
        "\n"
        "/* The crate itself: ten by five by two and a half. */\n"
        "defbox crate\n"
        "    size 3.048 1.524 0.762       /* feet */\n"
        "    center 0 0.00 -0.0\n"
        "    orientation 0 1.5707963267948966 0  /* degrees: the file does not say, so the default */\n"
        "    quality 006\n"
        "defend\n"
        "defglobalforce g force_type gravity acceleration 9.8066352 defend\n");
    /* Keeping degrees: only lengths change, and no angle field is needed. */
    t.unit[NPSOFF_QUANTITY_ANGLE] = "degrees";
    char *out = rewrite(crate, &t, NULL, NULL);
    assert_non_null(strstr(out, "    orientation 0 90 0  /* degrees"));
    assert_null(strstr(out, "angle"));
    free(out);
}

/* Numbers whose value does not change keep their spelling, whatever it is. */
static void test_unchanged_numbers_keep_spelling(void **state) {
    (void)state;
    npsoff_normalise_target t = imperial(true);
    const char *text =
        UNITS "defphysics\n location 0.00 -0.0 +0\n elasticity 0.50\n orientation 1E1 +45 007\n"
              " mass_amount 1e-0\n defend\n"
              "defpmesh m vertices 3 0 0 0 1.0 0 0 0 1.0 0 faces 1 3 0 1 2 defend\n";
    char *out = rewrite(text, &t, NULL, NULL);
    assert_non_null(strstr(out, " location 0.00 -0.0 +0\n elasticity 0.50\n orientation 1E1 +45 007\n"));
    assert_non_null(
        strstr(out, "vertices 3 0 0 0 3.2808398950131235 0 0 0 3.2808398950131235 0 faces 1 3 0 1 2"));
    assert_non_null(strstr(out, " mass_amount 0.06852176585679176\n")); /* 1 kg in slugs */
    free(out);
}

/* Already in the target units: the output is the input, byte for byte. */
static void test_identity(void **state) {
    (void)state;
    npsoff_normalise_target t = si();
    const char *text = "/* x */\r\ndefunits\r\n\tdimension m\r\n\tforce N\r\n\tmass kg\r\n\tangle radians\r\n"
                       "defend\r\ndefbox b size 1.50 2e0 .5 orientation 0 1.5707963 0 defend\r\n";
    char *out = rewrite(text, &t, NULL, NULL);
    /* the unit words become the target's; nothing else moves */
    assert_string_equal(
        out, "/* x */\r\ndefunits\r\n\tdimension meters\r\n\tforce newtons\r\n\tmass kilograms\r\n"
             "\tangle radians\r\ndefend\r\ndefbox b size 1.50 2e0 .5 orientation 0 1.5707963 0 defend\r\n");
    char *again = rewrite(out, &t, NULL, NULL);
    assert_string_equal(again, out);
    free(out);
    free(again);
    /* With no defunits and the defaults as the target, nothing changes at all. */
    t.unit[NPSOFF_QUANTITY_ANGLE] = "degrees";
    const char *bare = "defbox b size 1 2 3 orientation 0 90 0 defend\n";
    out = rewrite(bare, &t, NULL, NULL);
    assert_string_equal(out, bare);
    free(out);
}

static void test_defunits_inserted(void **state) {
    (void)state;
    npsoff_normalise_target t = si();
    t.unit[NPSOFF_QUANTITY_LENGTH] = "feet";
    const char *block =
        "defunits\n    dimension feet\n    force newtons\n    mass kilograms\n    angle radians\n"
        "    time seconds\ndefend\n";
    char want[1024];
    /* after the leading comment, with a blank line each side */
    snprintf(want, sizeof want, "/* header */\n\n%s\ndefbox b size 3.2808398950131235 1 1 defend\n", block);
    expect_rewrite("/* header */\ndefbox b size 1 0.3048 0.3048 defend\n", &t, want);
    snprintf(want, sizeof want, "/* header */\n\n%s\n/* more */\ndefbox b size 1 1 1 defend\n", block);
    expect_rewrite("/* header */\n\n/* more */\ndefbox b size 0.3048 0.3048 0.3048 defend\n", &t, want);
    /* A slash and a star inside the comment are a nested opener, so that star followed by a
     * slash closes nothing: the block goes after the real end of the comment, as the scanner
     * reads it (it went inside the comment, which left the new units commented out and the
     * converted numbers read in the old ones; found by fuzz_normalise). */
    snprintf(want, sizeof want, "/* from src/*/crate.off */\n\n%s\ndefbox b size 1 1 1 defend\n", block);
    expect_rewrite("/* from src/*/crate.off */\ndefbox b size 0.3048 0.3048 0.3048 defend\n", &t, want);
    snprintf(want, sizeof want, "/*//*/ */\n\n%s\ndefbox b size 1 1 1 defend\n", block);
    expect_rewrite("/*//*/ */\ndefbox b size 0.3048 0.3048 0.3048 defend\n", &t, want);
    /* A signed number against its keyword keeps apart from it ("size+0.3048" is 'size' and
     * '+0.3048'; "size1" would be one word: found by fuzz_normalise). */
    snprintf(want, sizeof want, "%s\ndefbox b size 1 1 1 defend\n", block);
    expect_rewrite("defbox b size+0.3048 0.3048 0.3048 defend\n", &t, want);
    /* no comment: at the top */
    snprintf(want, sizeof want, "%s\ndefbox b size 1 1 1 defend\n", block);
    expect_rewrite("defbox b size 0.3048 0.3048 0.3048 defend\n", &t, want);
    /* empty file, and a byte order mark stays first */
    expect_rewrite("", &t, block);
    snprintf(want, sizeof want, "\xEF\xBB\xBF%s\ndefbox b size 1 1 1 defend\n", block);
    expect_rewrite("\xEF\xBB\xBF"
                   "defbox b size 0.3048 0.3048 0.3048 defend\n",
                   &t, want);
    /* CRLF files get CRLF lines */
    expect_rewrite(
        "/* h */\r\ndefbox b size 0.3048 1 1 defend\r\n", &t,
        "/* h */\r\n\r\ndefunits\r\n    dimension feet\r\n    force newtons\r\n    mass kilograms\r\n"
        "    angle radians\r\n    time seconds\r\ndefend\r\n\r\ndefbox b size 1 3.2808398950131235 "
        "3.2808398950131235 defend\r\n");
}

static void test_missing_fields_inserted(void **state) {
    (void)state;
    npsoff_normalise_target t = imperial(false);
    t.unit[NPSOFF_QUANTITY_TIME] = "minutes";
    /* on their own lines, indented like the fields before them, in fields.def order */
    expect_rewrite(
        "defunits\n\tdimension meters\n\tmass kilos\ndefend\n", &t,
        "defunits\n\tdimension feet\n\tmass slugs\n\tforce lbf\n\tangle radians\n\ttime minutes\ndefend\n");
    /* inline when defend shares its line */
    expect_rewrite("defunits dimension meters defend\n", &t,
                   "defunits dimension feet force lbf mass slugs angle radians time minutes defend\n");
    /* no field to copy the indentation from: four spaces */
    expect_rewrite(
        "defunits\ndefend\n", &t,
        "defunits\n    dimension feet\n    force lbf\n    mass slugs\n    angle radians\n    time minutes\n"
        "defend\n");
}

/* The numbers of a text, in order. */
static size_t numbers_of(const char *text, double *out, size_t max) {
    ast_file ast;
    ast_file_init(&ast, "t.off");
    npsoff_diags *s = npsoff_diags_new(0);
    assert_int_equal(grammar_parse_buffer(text, strlen(text), &ast, s, NULL), NPSOFF_OK);
    assert_int_equal(npsoff_diags_errors(s), 0);
    npsoff_diags_free(s);
    size_t n = 0;
    for (const ast_node *item = ast.items; item; item = item->next)
        for (const ast_node *f = item->kind == NODE_BLOCK ? item->fields : item; f;
             f = item->kind == NODE_BLOCK ? f->next : NULL)
            for (uint32_t i = 0; i < f->nargs; i++)
                if (f->args[i].kind == ARG_NUMBER && n < max) out[n++] = f->args[i].v.num;
    ast_file_release(&ast);
    return n;
}

/* The numbers of a rewritten text, in order, are `want` to 1e-15 relative (zeros exactly). */
static void expect_numbers(const char *out, const double *want, size_t nwant) {
    double got[64];
    size_t n = numbers_of(out, got, 64);
    assert_int_equal(n, nwant);
    for (size_t i = 0; i < n; i++) {
        double err = want[i] == 0 ? fabs(got[i]) : fabs(got[i] - want[i]) / fabs(want[i]);
        if (err > 1e-15) fail_msg("number %zu: %.17g, want %.17g", i, got[i], want[i]);
    }
}

/* Every kind of number: derived dimensions, lists, and what must not move. */
static void test_dimensions_of_every_field(void **state) {
    (void)state;
    npsoff_normalise_target t = si();
    const char *text = "defunits dimension feet force lbf mass slugs angle degrees time minutes defend\n"
                       "defphysics linear 1 0 0 angular 60 0 0 density 1 inertia 1 1 1 0 0 0 defend\n"
                       "defglobalforce d force_type drag linear_drag 1 quadratic_drag 1 defend\n"
                       "deflmodel l attenuation 1 1 attenuation2 1 defend\n"
                       "setlmodel l\n"
                       "setthreshold break 1 bend 2\n"
                       "defline 2 1 1 1 2 2 2\n"
                       "defpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\n"
                       "defpmesh vertices 3 0 0 0 1 0 0 0 1 0 faces 1 3 0 1 2 defend\n";
    char *out = rewrite(text, &t, NULL, NULL);
    /* The layout around the numbers is the same. */
    assert_non_null(strstr(
        out, "defunits dimension meters force newtons mass kilograms angle radians time seconds defend\n"
             "defphysics linear "));
    assert_non_null(strstr(out, "\ndeflmodel l attenuation 1 "));
    assert_non_null(strstr(out, "\ndefpoly 0 0 1 3 0 0 0 "));
    assert_non_null(strstr(out, " faces 1 3 0 1 2 defend\n"));
    const double ft = 0.3048, lbf = 4.4482216152605, slug = lbf / ft, min = 60,
                 deg = 3.14159265358979323846 / 180;
    const double want[] = {
        ft / min,
        0,
        0, /* linear: ft/min */
        60 * deg / min,
        0,
        0,                     /* angular: deg/min */
        slug / (ft * ft * ft), /* density */
        slug * ft * ft,
        slug * ft * ft,
        slug * ft * ft,
        0,
        0,
        0, /* inertia */
        lbf * min / ft,
        lbf * min * min / (ft * ft), /* drag */
        1,
        1 / ft,
        1 / (ft * ft), /* attenuation: constant, 1/length, 1/length^2 */
        lbf / (ft * ft),
        2 * lbf / (ft * ft), /* thresholds: pressure */
        2,
        ft,
        ft,
        ft,
        2 * ft,
        2 * ft,
        2 * ft, /* the line: a count, then lengths */
        0,
        0,
        1,
        3,
        0,
        0,
        0,
        ft,
        0,
        0,
        0,
        ft,
        0, /* the polygon: its normal and count stay */
        3,
        0,
        0,
        0,
        ft,
        0,
        0,
        0,
        ft,
        0,
        1,
        3,
        0,
        1,
        2, /* the mesh: counts and indices stay */
    };
    expect_numbers(out, want, sizeof want / sizeof *want);
    free(out);
}

/* The fields issue 6 added: key poses (an angle or a length, then a length and a force triple)
 * and the bend spring constants (force/length, force*time/length). */
static void test_dimensions_of_keys_and_bend(void **state) {
    (void)state;
    npsoff_normalise_target t = si();
    const char *text = "defunits dimension feet force lbf mass slugs angle degrees time minutes defend\n"
                       "defphysics mass_amount 1 bend_stiffness 1 bend_damping 1 defend\n"
                       "defforce f force_direction 1 0 0 defend\n"
                       "defcontrol c defend\n"
                       "defmapping r object c force f\n"
                       "  key_rotation pitch 0  1 2 3  4 5 6\n"
                       "  key_rotation pitch 10  1 2 3  4 5 6\n"
                       "defend\n"
                       "defmapping s object c force f\n"
                       "  key_translation x 0  0 0 0  0 0 0\n"
                       "  key_translation x 2  0 0 0  0 0 0\n"
                       "defend\n";
    char *out = rewrite(text, &t, NULL, NULL);
    assert_non_null(strstr(out, "\n  key_rotation pitch 0  "));
    assert_non_null(strstr(out, "\n  key_translation x 0  "));
    const double ft = 0.3048, lbf = 4.4482216152605, slug = lbf / ft, min = 60,
                 deg = 3.14159265358979323846 / 180;
    const double want[] = {
        slug,                     /* mass */
        lbf / ft, lbf * min / ft, /* bend stiffness and damping */
        1,        0,
        0, /* a direction stays */
        0,        ft,
        2 * ft,   3 * ft,
        4 * lbf,  5 * lbf,
        6 * lbf, /* a key: angle, origin, vector */
        10 * deg, ft,
        2 * ft,   3 * ft,
        4 * lbf,  5 * lbf,
        6 * lbf,  0,
        0,        0,
        0,        0,
        0,        0, /* a translation key: length, origin, vector */
        2 * ft,   0,
        0,        0,
        0,        0,
        0,
    };
    expect_numbers(out, want, sizeof want / sizeof *want);
    free(out);
}

/* Extended precision: decimal-defined units convert to the decimal a person would write. */
static void test_clean_decimals(void **state) {
    (void)state;
    npsoff_normalise_target t = si();
    t.unit[NPSOFF_QUANTITY_ANGLE] = "degrees";
    expect_rewrite("defunits dimension feet defend\ndefbox b size 3 10 0.1 defend\n", &t,
                   "defunits dimension meters defend\ndefbox b size 0.9144 3.048 0.03048 defend\n");
    t.unit[NPSOFF_QUANTITY_LENGTH] = "inches";
    expect_rewrite("defunits dimension feet defend\ndefbox b size 10 5 2.5 defend\n", &t,
                   "defunits dimension inches defend\ndefbox b size 120 60 30 defend\n");
    t.unit[NPSOFF_QUANTITY_LENGTH] = "feet";
    expect_rewrite("defunits dimension meters defend\ndefbox b size 0.9144 3.048 1 defend\n", &t,
                   "defunits dimension feet defend\ndefbox b size 3 10 3.2808398950131235 defend\n");
}

/* ---- refusals ---- */

static void expect_refused(const char *text, npsoff_status want, const char *rule) {
    npsoff_normalise_target t = si();
    npsoff_status st;
    npsoff_diags *s;
    char *out = rewrite(text, &t, &st, &s);
    assert_null(out);
    assert_int_equal(st, want);
    if (rule && count_rule(s, rule) < 1) {
        char buf[2048];
        render_all(s, buf, sizeof buf);
        fail_msg("no [%s] among:\n%s", rule, buf);
    }
    npsoff_diags_free(s);
}

static void test_refuses_files_with_errors(void **state) {
    (void)state;
    expect_refused("defunits dimension furlongz defend\n", NPSOFF_ERR_INVALID, "unknown-unit");
    expect_refused("defunits dimension pounds defend\n", NPSOFF_ERR_INVALID, "unit-dimension");
    expect_refused("defunits force pounds defend\n", NPSOFF_ERR_INVALID, "bad-unit");
    expect_refused("defunits dimension feet defend\ndefunits dimension feet defend\n", NPSOFF_ERR_INVALID,
                   "duplicate-definition");
    expect_refused(UNITS "defbox b size 1 2 defend\n", NPSOFF_ERR_INVALID, "wrong-arg-count");
    expect_refused(UNITS "defbox b size 1 2 3\n", NPSOFF_ERR_INVALID, "missing-defend");
    expect_refused(UNITS "defpoly 0 0 1 3 0 0 0 1 0 0\n", NPSOFF_ERR_INVALID, "vertex-count-mismatch");
    expect_refused("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", NPSOFF_ERR_INVALID, "foreign-format");
    /* a value the target cannot hold */
    expect_refused("defunits dimension km defend\ndefbox b size 1e308 1 1 defend\n", NPSOFF_ERR_LIMIT,
                   "non-finite");
}

static void test_refuses_bad_targets(void **state) {
    (void)state;
    char why[256];
    assert_false(npsoff_normalise_unit_ok(NPSOFF_QUANTITY_FORCE, "pounds", why, sizeof why));
    assert_string_equal(why, "'pounds' is a unit of mass, not force; use 'lbf' (pound-force)");
    /* Every angle word a file may declare is a target too (formats/npsoff.md 5), no other. */
    assert_true(npsoff_normalise_unit_ok(NPSOFF_QUANTITY_ANGLE, "deg", why, sizeof why));
    assert_true(npsoff_normalise_unit_ok(NPSOFF_QUANTITY_ANGLE, "rad", why, sizeof why));
    assert_false(npsoff_normalise_unit_ok(NPSOFF_QUANTITY_ANGLE, "degres", why, sizeof why));
    assert_string_equal(why,
                        "an angle unit is degrees (degree, deg) or radians (radian, rad), not 'degres'; did "
                        "you mean 'degrees'?");
    assert_false(npsoff_normalise_unit_ok(NPSOFF_QUANTITY_ANGLE, "grad", why, sizeof why));
    assert_string_equal(why, "an angle unit is degrees (degree, deg) or radians (radian, rad), not 'grad'");
    assert_false(npsoff_normalise_unit_ok(NPSOFF_QUANTITY_LENGTH, "furlongz", why, sizeof why));
    assert_string_equal(why, "unknown unit 'furlongz'; did you mean 'furlongs'?");
    assert_false(npsoff_normalise_unit_ok(NPSOFF_QUANTITY_LENGTH, "m)", why, sizeof why));
    assert_true(npsoff_normalise_unit_ok(NPSOFF_QUANTITY_LENGTH, "nautical_miles", why, sizeof why));
    npsoff_normalise_target t = si();
    t.unit[NPSOFF_QUANTITY_MASS] = "newtons";
    char *out = NULL;
    size_t n;
    npsoff_diags *s = npsoff_diags_new(0);
    assert_int_equal(npsoff_normalise_buffer("t.off", "", 0, &t, s, &out, &n), NPSOFF_ERR_ARGUMENT);
    assert_null(out);
    npsoff_diags_free(s);
}

/* ---- every example ---- */

/* The arguments of a file, in order, after parsing. */
typedef struct arglist {
    ast_arg *args;
    size_t n, cap;
    ast_file ast;
} arglist;

static void collect_args(arglist *l, const ast_node *n) {
    for (uint32_t i = 0; i < n->nargs; i++) {
        if (l->n == l->cap)
            l->args = realloc(l->args, (l->cap = l->cap ? l->cap * 2 : 1024) * sizeof *l->args);
        l->args[l->n++] = n->args[i];
    }
}

static void parse_args(const char *text, arglist *l) {
    memset(l, 0, sizeof *l);
    ast_file_init(&l->ast, "t.off");
    npsoff_diags *s = npsoff_diags_new(0);
    assert_int_equal(grammar_parse_buffer(text, strlen(text), &l->ast, s, NULL), NPSOFF_OK);
    assert_int_equal(npsoff_diags_errors(s), 0);
    npsoff_diags_free(s);
    for (const ast_node *n = l->ast.items; n; n = n->next) {
        collect_args(l, n);
        for (const ast_node *f = n->fields; f; f = f->next)
            collect_args(l, f);
    }
}

static void release_args(arglist *l) {
    free(l->args);
    ast_file_release(&l->ast);
}

static void test_examples_idempotent(void **state) {
    (void)state;
    npsoff_normalise_target targets[3] = {si(), imperial(false), imperial(true)};
    for (size_t i = 0; i < NEXAMPLES; i++) {
        char *text = tu_read_file(examples[i], NULL);
        for (size_t k = 0; k < 3; k++) {
            char *once = rewrite(text, &targets[k], NULL, NULL);
            char *twice = rewrite(once, &targets[k], NULL, NULL);
            if (strcmp(once, twice) != 0)
                fail_msg("%s: a second normalise (target %zu) changed the file", examples[i], k);
            free(once);
            free(twice);
        }
        free(text);
    }
}

/* SI -> feet/lbf/slug -> SI gives back every value to 1e-12, and the same tokens otherwise. */
static void test_examples_round_trip(void **state) {
    (void)state;
    npsoff_normalise_target to_si = si(), to_ft = imperial(false), to_ftdeg = imperial(true);
    for (size_t i = 0; i < NEXAMPLES; i++) {
        char *text = tu_read_file(examples[i], NULL);
        char *direct = rewrite(text, &to_si, NULL, NULL);
        for (int deg = 0; deg < 2; deg++) {
            char *ft = rewrite(text, deg ? &to_ftdeg : &to_ft, NULL, NULL);
            char *back = rewrite(ft, &to_si, NULL, NULL);
            arglist a, b;
            parse_args(direct, &a);
            parse_args(back, &b);
            assert_int_equal(a.n, b.n);
            size_t numbers = 0;
            for (size_t k = 0; k < a.n; k++) {
                assert_int_equal(a.args[k].kind, b.args[k].kind);
                if (a.args[k].kind == ARG_NUMBER) {
                    double x = a.args[k].v.num, y = b.args[k].v.num;
                    double err = x == 0 ? fabs(y) : fabs(x - y) / fabs(x);
                    if (err > 1e-12)
                        fail_msg("%s line %u: %.17g came back as %.17g", examples[i], a.args[k].line, x, y);
                    numbers++;
                } else if (a.args[k].kind == ARG_NAME || a.args[k].kind == ARG_STRING) {
                    assert_string_equal(a.args[k].v.text, b.args[k].v.text);
                }
            }
            assert_true(numbers > 20);
            release_args(&a);
            release_args(&b);
            free(ft);
            free(back);
        }
        free(direct);
        free(text);
    }
}

static void test_examples_stay_lint_clean(void **state) {
    (void)state;
    npsoff_normalise_target targets[3] = {si(), imperial(false), imperial(true)};
    for (size_t i = 0; i < NEXAMPLES; i++) {
        char *text = tu_read_file(examples[i], NULL);
        expect_lint_clean(examples[i], text);
        for (size_t k = 0; k < 3; k++) {
            char *out = rewrite(text, &targets[k], NULL, NULL);
            char name[256];
            snprintf(name, sizeof name, "%s (target %zu)", examples[i], k);
            expect_lint_clean(name, out);
            free(out);
        }
        free(text);
    }
}

/* ---- the command (its writes: test_io.c) ---- */

static int scratch_setup(void **state) { return tcli_scratch_setup(state); }

static int scratch_teardown(void **state) { return tcli_scratch_teardown(state); }

static int compare_names(const void *a, const void *b) { return strcmp(a, b); }

/* The names in the scratch folder, sorted and joined with spaces. */
static void listing(char *buf, size_t n) {
    DIR *d = opendir(tcli_scratch);
    assert_non_null(d);
    char names[16][256];
    int count = 0;
    struct dirent *e;
    while ((e = readdir(d)) && count < 16)
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) snprintf(names[count++], 256, "%s", e->d_name);
    closedir(d);
    qsort(names, (size_t)count, sizeof names[0], compare_names);
    buf[0] = '\0';
    for (int i = 0; i < count; i++) {
        strncat(buf, i ? " " : "", n - strlen(buf) - 1);
        strncat(buf, names[i], n - strlen(buf) - 1);
    }
}

static void scratch_path(char *buf, size_t n, const char *name) {
    snprintf(buf, n, "%s/%s", tcli_scratch, name);
}

static void test_cli_writes_and_exit_codes(void **state) {
    (void)state;
    char in[PATH_MAX + 64], out_file[PATH_MAX + 64], list[512];
    char *out, *err;
    scratch_path(in, sizeof in, "crate.off");
    tcli_write_text(in, crate);
    assert_int_equal(chmod(in, 0604), 0);
    /* standard output */
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "normalise", in), 0);
    char *want =
        rewrite(crate, &(npsoff_normalise_target){{"meters", "newtons", "kilograms", "seconds", "radians"}},
                NULL, NULL);
    assert_string_equal(out, want);
    assert_string_equal(err, "");
    free(out);
    free(err);
    /* -o: a new file, the input untouched */
    scratch_path(out_file, sizeof out_file, "crate.si.off");
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "normalise", "--to=si", in, "-o", out_file), 0);
    assert_string_equal(out, "");
    free(out);
    free(err);
    char *got = tu_read_file(out_file, NULL);
    assert_string_equal(got, want);
    free(got);
    got = tu_read_file(in, NULL);
    assert_string_equal(got, crate);
    free(got);
    /* --in-place keeps the permissions; the flags override --to */
    assert_int_equal(
        TCLI_RUN(NULL, &out, &err, "normalise", "--in-place", "--length", "inches", "--angle=degrees", in),
        0);
    free(out);
    free(err);
    got = tu_read_file(in, NULL);
    assert_non_null(strstr(got, "dimension inches"));
    assert_non_null(strstr(got, "size 120 60 30"));
    assert_non_null(strstr(got, "orientation 0 90 0"));
    free(got);
    struct stat st;
    assert_int_equal(stat(in, &st), 0);
    assert_int_equal(st.st_mode & 07777, 0604);
    listing(list, sizeof list);
    assert_string_equal(list, "crate.off crate.si.off");
    free(want);
}

static void test_cli_refuses_and_reports(void **state) {
    (void)state;
    char in[PATH_MAX + 64], out_file[PATH_MAX + 64], list[512];
    char *out, *err;
    scratch_path(in, sizeof in, "bad.off");
    tcli_write_text(in, "defunits\n    dimension furlongz\ndefend\n");
    scratch_path(out_file, sizeof out_file, "never.off");
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "normalise", "--color=never", in, "-o", out_file), 1);
    assert_string_equal(out, "");
    assert_non_null(
        strstr(err, "bad.off:2:15: error: unknown unit 'furlongz'; did you mean 'furlongs'? [unknown-unit]"));
    assert_non_null(strstr(err, "1 error, 0 warnings in 1 file"));
    free(out);
    free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "normalise", "--in-place", in), 1);
    free(out);
    free(err);
    char *got = tu_read_file(in, NULL);
    assert_string_equal(got, "defunits\n    dimension furlongz\ndefend\n");
    free(got);
    listing(list, sizeof list);
    assert_string_equal(list, "bad.off");
}

static void expect_usage_error(const char *needle, ...) {
    const char *args[12] = {"normalise"};
    int n = 1;
    va_list ap;
    va_start(ap, needle);
    for (const char *a; n < 11 && (a = va_arg(ap, const char *)) != NULL;)
        args[n++] = a;
    va_end(ap);
    args[n] = NULL;
    char *out, *err;
    int rc = tcli_run(NULL, &out, &err, args);
    if (rc != 2 || !strstr(err, needle))
        fail_msg("exit %d, stderr:\n%s\nwanted exit 2 and '%s'", rc, err, needle);
    assert_string_equal(out, "");
    free(out);
    free(err);
}

static void test_cli_usage_errors(void **state) {
    (void)state;
    expect_usage_error("'normalise' needs a FILE", NULL);
    expect_usage_error("--force: 'pounds' is a unit of mass, not force; use 'lbf' (pound-force)", "--force",
                       "pounds", "examples/cube.off", NULL);
    expect_usage_error(
        "--angle: an angle unit is degrees (degree, deg) or radians (radian, rad), not 'arcminutes'",
        "--angle=arcminutes", "examples/cube.off", NULL);
    expect_usage_error("--length: unknown unit 'furlongz'; did you mean 'furlongs'?", "--length=furlongz",
                       "examples/cube.off", NULL);
    expect_usage_error("unknown option '--lenght'; did you mean '--length'?", "--lenght=feet",
                       "examples/cube.off", NULL);
    expect_usage_error("unknown units 'imperial': --to takes 'si'", "--to=imperial", "examples/cube.off",
                       NULL);
    expect_usage_error("unknown units 'imperial': --units takes 'si'", "--units=imperial",
                       "examples/cube.off", NULL);
    expect_usage_error("--in-place and --output cannot be used together", "--in-place", "-o", "x.off",
                       "examples/cube.off", NULL);
    expect_usage_error("takes one FILE", "examples/cube.off", "examples/jet.off", NULL);
    expect_usage_error("cannot read 'no/such.off'", "no/such.off", NULL);
    expect_usage_error("cannot read 'examples': it is a directory", "examples", NULL);
}

/* A write that fails for real (the file size limit, as a full disk would) leaves the original
 * whole and no temporary file. */
static void test_cli_failed_write_leaves_original(void **state) {
    (void)state;
    char in[PATH_MAX + 64], list[512];
    size_t len;
    char *text = tu_read_file("examples/su25.off", &len);
    scratch_path(in, sizeof in, "su25.off");
    tcli_write_text(in, text);
    char *out, *err;
    tcli_opts o = {.max_file_size = 4096};
    assert_int_equal(TCLI_RUN(&o, &out, &err, "normalise", "--length=feet", "--in-place", in), 2);
    assert_non_null(strstr(err, "cannot write"));
    assert_non_null(strstr(err, "it is unchanged"));
    free(out);
    free(err);
    size_t got_len;
    char *got = tu_read_file(in, &got_len);
    assert_int_equal(got_len, len);
    assert_memory_equal(got, text, len);
    free(got);
    listing(list, sizeof list);
    assert_string_equal(list, "su25.off");
    free(text);
}

/* `offc lint` of SI files never needs the database: with it gone they still lint clean. */
static void test_cli_lint_si_without_database(void **state) {
    (void)state;
    char *out, *err;
    tcli_opts o = {.env = "UDUNITS2_XML_PATH=/nonexistent/offc/udunits2.xml"};
    assert_int_equal(TCLI_RUN(&o, &out, &err, "lint", "--color=never", "examples/cube.off",
                              "examples/jet.off", "examples/primitives.off", "examples/su25.off"),
                     0);
    assert_string_equal(err, "0 errors, 0 warnings in 4 files\n");
    free(out);
    free(err);
    assert_int_equal(TCLI_RUN(&o, &out, &err, "lint", "--color=never", "examples/auv.off"), 1);
    assert_non_null(strstr(err, "/nonexistent/offc/udunits2.xml"));
    assert_non_null(strstr(err, "[no-unit-database]"));
    free(out);
    free(err);
}

int main(int argc, char **argv) {
    (void)argc;
    tcli_init(argv[0], "offc-normalise");

    const struct CMUnitTest rewriter[] = {
        cmocka_unit_test(test_shortest_numbers),
        cmocka_unit_test(test_numbers_g_form),
        cmocka_unit_test(test_comments_and_layout_kept),
        cmocka_unit_test(test_unchanged_numbers_keep_spelling),
        cmocka_unit_test(test_identity),
        cmocka_unit_test(test_defunits_inserted),
        cmocka_unit_test(test_missing_fields_inserted),
        cmocka_unit_test(test_dimensions_of_every_field),
        cmocka_unit_test(test_dimensions_of_keys_and_bend),
        cmocka_unit_test(test_clean_decimals),
        cmocka_unit_test(test_refuses_files_with_errors),
        cmocka_unit_test(test_refuses_bad_targets),
        cmocka_unit_test(test_examples_idempotent),
        cmocka_unit_test(test_examples_round_trip),
        cmocka_unit_test(test_examples_stay_lint_clean),
    };
    const struct CMUnitTest plain[] = {
        cmocka_unit_test(test_shortest_numbers_property),
        cmocka_unit_test_setup_teardown(test_cli_writes_and_exit_codes, scratch_setup, scratch_teardown),
        cmocka_unit_test_setup_teardown(test_cli_refuses_and_reports, scratch_setup, scratch_teardown),
        cmocka_unit_test(test_cli_usage_errors),
        cmocka_unit_test_setup_teardown(test_cli_failed_write_leaves_original, scratch_setup,
                                        scratch_teardown),
        cmocka_unit_test(test_cli_lint_si_without_database),
    };
    int failed =
        cmocka_run_group_tests_name("normalise", rewriter, testutil_cmocka_alloc, testutil_libc_alloc);
    failed += cmocka_run_group_tests_name("normalise-io", plain, NULL, NULL);
    units_shutdown();
    return failed;
}
