/* test_units.c - unit words to SI: the built-in spellings, UDUNITS-2 against exact NIST
 * factors, dimension mismatches, malformed and unknown words, the lint pass's messages, a
 * missing database, and that SI files never load it. */
#define _GNU_SOURCE
#include "testutil.h"

#include <math.h>
#include <stdlib.h>
#include <threads.h>

#include "convert.h"
#include "units.h"

#define PI 3.14159265358979323846

static void expect_close(double got, double want, double rel, const char *what) {
    double err = fabs(got - want) / fabs(want);
    if (err > rel)
        fail_msg("%s: got %.17g, want %.17g (relative error %.3g > %.3g)", what, got, want, err, rel);
}

static double resolve_ok(const char *word, lang_base base) {
    units_result r;
    units_status st = units_resolve(word, base, &r);
    if (st != UNITS_OK) fail_msg("'%s' as %s: status %d (%s)", word, lang_base_name(base), (int)st, r.actual);
    assert_string_equal(r.canonical, word);
    return r.to_si;
}

/* ---- factors ---- */

/* Independent values: NIST SP 811 appendix B, where the definitions are exact. */
static void test_factors_match_nist(void **state) {
    (void)state;
    static const struct {
        const char *word;
        lang_base base;
        double si, rel;
    } table[] = {
        {"feet", BASE_LENGTH, 0.3048, 1e-15},
        {"foot", BASE_LENGTH, 0.3048, 1e-15},
        {"ft", BASE_LENGTH, 0.3048, 1e-15},
        {"inch", BASE_LENGTH, 0.0254, 1e-15},
        {"inches", BASE_LENGTH, 0.0254, 1e-15},
        {"nautical_mile", BASE_LENGTH, 1852.0, 1e-15},
        {"nautical_miles", BASE_LENGTH, 1852.0, 1e-15},
        {"mile", BASE_LENGTH, 1609.344, 1e-15},
        {"miles", BASE_LENGTH, 1609.344, 1e-15},
        {"yard", BASE_LENGTH, 0.9144, 1e-15},
        {"km", BASE_LENGTH, 1000.0, 1e-15},
        {"millimeters", BASE_LENGTH, 1e-3, 1e-15},
        {"lbf", BASE_FORCE, 4.4482216152605, 1e-15},
        {"kip", BASE_FORCE, 4448.2216152605, 1e-15},
        {"dyne", BASE_FORCE, 1e-5, 1e-15},
        {"kN", BASE_FORCE, 1000.0, 1e-15},
        {"pound", BASE_MASS, 0.45359237, 1e-15},
        {"pounds", BASE_MASS, 0.45359237, 1e-15},
        {"lb", BASE_MASS, 0.45359237, 1e-15},
        {"slug", BASE_MASS, 14.593902937206, 1e-9},
        {"slugs", BASE_MASS, 14.593902937206, 1e-9},
        {"gram", BASE_MASS, 1e-3, 1e-15},
        {"grams", BASE_MASS, 1e-3, 1e-15},
        {"tonne", BASE_MASS, 1000.0, 1e-15},
        {"minute", BASE_TIME, 60.0, 1e-15},
        {"hour", BASE_TIME, 3600.0, 1e-15},
        {"ms", BASE_TIME, 1e-3, 1e-15},
        {"degree", BASE_ANGLE, PI / 180.0, 1e-15},
        {"degrees", BASE_ANGLE, PI / 180.0, 1e-15},
        {"radians", BASE_ANGLE, 1.0, 0.0},
        {"meters", BASE_LENGTH, 1.0, 0.0},
        {"newtons", BASE_FORCE, 1.0, 0.0},
        {"kilograms", BASE_MASS, 1.0, 0.0},
        {"seconds", BASE_TIME, 1.0, 0.0},
    };
    for (size_t i = 0; i < sizeof table / sizeof *table; i++)
        expect_close(resolve_ok(table[i].word, table[i].base), table[i].si, table[i].rel, table[i].word);
}

/* Decimal-defined units give the double nearest their decimal: UDUNITS-2 alone gives an inch
 * of 0.025400000000000002 (2.54 * 0.01 in double arithmetic). */
static void test_decimal_factors_are_nearest_doubles(void **state) {
    (void)state;
    assert_true(resolve_ok("inches", BASE_LENGTH) == 0.0254);
    assert_true(resolve_ok("feet", BASE_LENGTH) == 0.3048);
    assert_true(resolve_ok("yards", BASE_LENGTH) == 0.9144);
    assert_true(resolve_ok("miles", BASE_LENGTH) == 1609.344);
    assert_true(resolve_ok("lbf", BASE_FORCE) == 4.4482216152605);
    assert_true(resolve_ok("kips", BASE_FORCE) == 4448.2216152605);
    assert_true(resolve_ok("dynes", BASE_FORCE) == 1e-5);
    assert_true(resolve_ok("pounds", BASE_MASS) == 0.45359237);
    assert_true(resolve_ok("grams", BASE_MASS) == 0.001);
    assert_true(resolve_ok("millimeters", BASE_LENGTH) == 0.001);
}

/* The slug is lbf s^2/ft exactly; UDUNITS-2 alone rounds it to 14.5939. */
static void test_slug_is_exact(void **state) {
    (void)state;
    expect_close(resolve_ok("slug", BASE_MASS), 4.4482216152605 / 0.3048, 1e-15, "slug");
    assert_true(resolve_ok("slugs", BASE_MASS) == 14.593902937206364); /* the nearest double */
}

static void test_builtins_need_no_database(void **state) {
    (void)state;
    static const struct {
        const char *word;
        lang_base base;
        double si;
    } table[] = {
        {"meters", BASE_LENGTH, 1},
        {"meter", BASE_LENGTH, 1},
        {"metres", BASE_LENGTH, 1},
        {"metre", BASE_LENGTH, 1},
        {"m", BASE_LENGTH, 1},
        {"newtons", BASE_FORCE, 1},
        {"newton", BASE_FORCE, 1},
        {"N", BASE_FORCE, 1},
        {"kilograms", BASE_MASS, 1},
        {"kilogram", BASE_MASS, 1},
        {"kilos", BASE_MASS, 1},
        {"kilo", BASE_MASS, 1},
        {"kg", BASE_MASS, 1},
        {"seconds", BASE_TIME, 1},
        {"second", BASE_TIME, 1},
        {"s", BASE_TIME, 1},
        {"degrees", BASE_ANGLE, PI / 180},
        {"degree", BASE_ANGLE, PI / 180},
        {"deg", BASE_ANGLE, PI / 180},
        {"radians", BASE_ANGLE, 1},
        {"radian", BASE_ANGLE, 1},
        {"rad", BASE_ANGLE, 1},
    };
    for (size_t i = 0; i < sizeof table / sizeof *table; i++) {
        units_result r;
        assert_int_equal(units_resolve(table[i].word, table[i].base, &r), UNITS_OK);
        assert_false(r.used_database);
        expect_close(r.to_si, table[i].si, 1e-16, table[i].word);
    }
}

/* The paper's 'kilos' is kilograms; raw UDUNITS-2 would make it a thousand seconds. */
static void test_kilos_is_kilograms(void **state) {
    (void)state;
    units_result r;
    assert_int_equal(units_resolve("kilos", BASE_MASS, &r), UNITS_OK);
    assert_true(r.to_si == 1.0);
    assert_int_equal(units_resolve("kilos", BASE_TIME, &r), UNITS_WRONG_KIND);
    assert_string_equal(r.actual, "mass");
}

/* A dimension's factor as one double (hi + lo rounded: hi). */
static double factor_of(lang_dim dim, const double base[BASE_COUNT]) {
    conv_factor f = conv_dim_factor(dim, base);
    assert_true(f.hi + f.lo == f.hi);
    return f.hi;
}

static void test_derived_factors(void **state) {
    (void)state;
    const double ft = 0.3048, lbf = 4.4482216152605, lb = 0.45359237, slug = 14.593902937206;
    double us[BASE_COUNT] = {ft, lbf, lb, 1.0, PI / 180.0};
    double slugs[BASE_COUNT] = {ft, lbf, slug, 1.0, PI / 180.0};
    us[BASE_MASS] = resolve_ok("lb", BASE_MASS);
    slugs[BASE_MASS] = resolve_ok("slug", BASE_MASS);
    /* Exact compositions of the definitions, and the rounded values NIST prints. */
    expect_close(factor_of(DIM_DENSITY, us), lb / (ft * ft * ft), 1e-15, "lb/ft^3");
    expect_close(factor_of(DIM_DENSITY, us), 16.01846, 1e-6, "lb/ft^3 (NIST)");
    expect_close(factor_of(DIM_PRESSURE, us), lbf / (ft * ft), 1e-15, "psf");
    expect_close(factor_of(DIM_PRESSURE, us), 47.88026, 1e-6, "psf (NIST)");
    expect_close(factor_of(DIM_VELOCITY, us), 0.3048, 1e-15, "ft/s");
    expect_close(factor_of(DIM_INERTIA, slugs), slug * ft * ft, 1e-9, "slug ft^2");
    expect_close(factor_of(DIM_INERTIA, slugs), 1.355818, 1e-6, "slug ft^2 (NIST)");
    expect_close(factor_of(DIM_ANGVEL, us), PI / 180.0, 1e-15, "deg/s");
    expect_close(factor_of(DIM_QDRAG, us), lbf / (ft * ft), 1e-15, "lbf s^2/ft^2");
    assert_true(factor_of(DIM_NONE, us) == 1.0);
    assert_true(factor_of(DIM_WHOLE, us) == 1.0);
    /* Each is the double nearest the exact composition of the definitions (the values from
     * 50-digit decimal arithmetic), not the product of doubles: 1 / (ft * ft) in doubles is
     * 10.763910416709721. */
    assert_true(factor_of(DIM_INV_LENGTH2, us) == 10.763910416709722);
    assert_true(factor_of(DIM_PRESSURE, us) == 47.880258980335846);
    assert_true(factor_of(DIM_INERTIA, slugs) == 1.3558179483314003);
    assert_true(factor_of(DIM_DENSITY, us) == 16.018463373960138);
}

/* The conversion rounds once: the double nearest the number written times the unit's
 * definition (the expected values from 50-digit decimal arithmetic). */
static void test_conversion_rounds_once(void **state) {
    (void)state;
    double feet[BASE_COUNT], si[BASE_COUNT];
    conv_defaults(si);
    conv_defaults(feet);
    feet[BASE_LENGTH] = resolve_ok("feet", BASE_LENGTH);
    feet[BASE_MASS] = resolve_ok("slugs", BASE_MASS);
    feet[BASE_FORCE] = resolve_ok("lbf", BASE_FORCE);
    conv_table t, s, inch;
    conv_table_init(&t, feet);
    conv_table_init(&s, si);
    double inches[BASE_COUNT];
    memcpy(inches, si, sizeof inches);
    inches[BASE_LENGTH] = resolve_ok("inches", BASE_LENGTH);
    conv_table_init(&inch, inches);
    /* 3 * 0.3048 in doubles is 0.9144000000000001; 2.5 * 14.593902937206364 is
     * 36.48475734301591, one ulp below the nearest. */
    assert_true(conv_apply(3, t.dim[DIM_LENGTH]) == 0.9144);
    assert_true(conv_apply(2.5, t.dim[DIM_MASS]) == 36.484757343015914);
    assert_true(conv_apply(0.1, t.dim[DIM_LENGTH]) == 0.03048);
    /* The number as the decimal written: 3.3 ft is 1.00584 m, though the double 3.3 times the
     * foot is 1.0058399999999998; a 17-digit double is taken as itself. */
    assert_true(conv_apply(3.3, t.dim[DIM_LENGTH]) == 1.00584);
    assert_true(conv_apply(-123.456, t.dim[DIM_LENGTH]) == -37.6293888);
    assert_true(conv_decimal(3.3).lo > 0 && conv_decimal(3.3).hi == 3.3);
    assert_true(conv_decimal(0.30000000000000004).lo == 0);
    assert_true(conv_decimal(2.5).lo == 0 && conv_decimal(1e300).lo == 0 && conv_decimal(0).lo == 0);
    /* pi/6 rounds to ...989, not to M_PI / 6 = ...988. */
    assert_true(conv_apply(30, s.dim[DIM_ANGLE]) == 0.5235987755982989);
    assert_true(conv_apply(90, s.dim[DIM_ANGLE]) == 1.5707963267948966);
    assert_true(conv_apply(180, s.dim[DIM_ANGLE]) == 3.141592653589793);
    /* A factor of 1 is the identity, -0 included; the ends of the range saturate. */
    assert_true(conv_apply(-0.0, s.dim[DIM_LENGTH]) == 0 && signbit(conv_apply(-0.0, s.dim[DIM_LENGTH])));
    assert_true(isinf(conv_apply(1e308, t.dim[DIM_MASS])));
    assert_true(conv_apply(5e-324, t.dim[DIM_LENGTH]) == 0);
    /* From feet to inches: 10 ft is 120 in, and 120 in compiles to what 10 ft does. */
    bool exact;
    double x = conv_rewrite_value(10, t.dim[DIM_LENGTH], inch.dim[DIM_LENGTH], &exact);
    assert_true(exact && x == 120);
    assert_true(conv_apply(x, inch.dim[DIM_LENGTH]) == conv_apply(10, t.dim[DIM_LENGTH]));
}

/* What `offc normalise` writes compiles back to what the original compiles to: into SI for
 * every double, and between other units whenever a double that does exists. */
static void test_rewrite_values_compile_back(void **state) {
    (void)state;
    static const char *const lengths[] = {"meters", "feet",           "inches",
                                          "miles",  "nautical_miles", "millimeters"};
    static const char *const masses[] = {"kilograms", "slugs", "pounds", "grams"};
    uint64_t seed = 0x2545F4914F6CDD1Dull;
    size_t tried = 0, inexact = 0;
    for (size_t a = 0; a < sizeof lengths / sizeof *lengths; a++)
        for (size_t b = 0; b < sizeof masses / sizeof *masses; b++) {
            double from[BASE_COUNT], to[BASE_COUNT], si[BASE_COUNT];
            conv_defaults(from);
            conv_defaults(si);
            si[BASE_ANGLE] = 1;
            from[BASE_LENGTH] = resolve_ok(lengths[a], BASE_LENGTH);
            from[BASE_MASS] = resolve_ok(masses[b], BASE_MASS);
            memcpy(to, from, sizeof to);
            to[BASE_LENGTH] = resolve_ok(lengths[(a + 1) % (sizeof lengths / sizeof *lengths)], BASE_LENGTH);
            to[BASE_MASS] = resolve_ok(masses[(b + 3) % (sizeof masses / sizeof *masses)], BASE_MASS);
            conv_table f, t, s;
            conv_table_init(&f, from);
            conv_table_init(&t, to);
            conv_table_init(&s, si);
            for (int i = 0; i < 2000; i++) {
                seed ^= seed << 13, seed ^= seed >> 7, seed ^= seed << 17;
                /* decimals as people write them, and raw doubles over a wide range */
                double v = i % 2 ? (double)(seed % 2000001) / 1000.0 - 1000.0
                                 : ldexp((double)(seed >> 11) / 9007199254740992.0, (int)(seed % 200) - 100);
                lang_dim dim = (lang_dim)(seed % DIM_COUNT);
                double want = conv_apply(v, f.dim[dim]);
                bool exact;
                double x = conv_rewrite_value(v, f.dim[dim], s.dim[dim], &exact);
                if (!exact || x != want) fail_msg("%.17g to SI: %.17g, want %.17g", v, x, want);
                x = conv_rewrite_value(v, f.dim[dim], t.dim[dim], &exact);
                tried++;
                if (!exact) {
                    /* No double compiles back exactly: the nearest is one ulp off. */
                    double got = conv_apply(x, t.dim[dim]);
                    if (got != nextafter(want, INFINITY) && got != nextafter(want, -INFINITY))
                        fail_msg("%.17g %s/%s: %.17g compiles to %.17g, more than an ulp from %.17g", v,
                                 lengths[a], masses[b], x, got, want);
                    inexact++;
                    continue;
                }
                if (conv_apply(x, t.dim[dim]) != want)
                    fail_msg("%.17g %s/%s: %.17g compiles to %.17g, want %.17g", v, lengths[a], masses[b], x,
                             conv_apply(x, t.dim[dim]), want);
            }
        }
    /* Between units other than SI a value sometimes has no exact rewrite (5% of these). */
    if (inexact * 10 > tried) fail_msg("%zu of %zu values had no exact rewrite", inexact, tried);
}

static void test_defaults_and_si_words(void **state) {
    (void)state;
    double d[BASE_COUNT];
    conv_defaults(d);
    assert_true(d[BASE_LENGTH] == 1.0 && d[BASE_FORCE] == 1.0 && d[BASE_MASS] == 1.0 && d[BASE_TIME] == 1.0);
    assert_true(d[BASE_ANGLE] == resolve_ok("degrees", BASE_ANGLE));
    assert_string_equal(lang_si_word(BASE_LENGTH), "meters");
    assert_string_equal(lang_si_word(BASE_FORCE), "newtons");
    assert_string_equal(lang_si_word(BASE_MASS), "kilograms");
    assert_string_equal(lang_si_word(BASE_TIME), "seconds");
    assert_string_equal(lang_si_word(BASE_ANGLE), "radians");
}

/* ---- what is refused ---- */

static void expect_wrong_kind(const char *word, lang_base base, const char *actual) {
    units_result r;
    units_status st = units_resolve(word, base, &r);
    if (st != UNITS_WRONG_KIND)
        fail_msg("'%s' as %s: status %d, not UNITS_WRONG_KIND", word, lang_base_name(base), st);
    assert_string_equal(r.actual, actual);
}

static void test_dimension_mismatches(void **state) {
    (void)state;
    expect_wrong_kind("seconds", BASE_LENGTH, "time");
    expect_wrong_kind("pounds", BASE_FORCE, "mass");
    expect_wrong_kind("lb", BASE_FORCE, "mass");
    expect_wrong_kind("newtons", BASE_MASS, "force");
    expect_wrong_kind("meters", BASE_TIME, "length");
    expect_wrong_kind("lbf", BASE_MASS, "force");
    expect_wrong_kind("feet", BASE_TIME, "length");
    expect_wrong_kind("hours", BASE_LENGTH, "time");
    expect_wrong_kind("degrees", BASE_LENGTH, "angle");
    /* Temperatures are scales with an offset; m2 is an area: neither is any base quantity. */
    expect_wrong_kind("celsius", BASE_TIME, "something else");
    expect_wrong_kind("m2", BASE_LENGTH, "something else");
}

static void test_malformed_words(void **state) {
    (void)state;
    /* 'm)' is not even a name token, but UDUNITS-2 would read it as meters; 'ft.' and
     * 'meter-s' are names, not unit words. */
    const char *bad[] = {"m)", "ft.", "meter-s", "", "_m", "1m", "kg m", "m^2", "m/s"};
    units_result r;
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++)
        if (units_resolve(bad[i], BASE_LENGTH, &r) != UNITS_MALFORMED)
            fail_msg("'%s' was not malformed", bad[i]);
    assert_int_equal(units_resolve(NULL, BASE_LENGTH, &r), UNITS_MALFORMED);
    assert_int_equal(units_resolve("m", BASE_COUNT, &r), UNITS_MALFORMED);
}

static void test_unknown_words_and_suggestions(void **state) {
    (void)state;
    units_result r;
    assert_int_equal(units_resolve("furlongz", BASE_LENGTH, &r), UNITS_UNKNOWN);
    assert_true(r.used_database);
    assert_int_equal(units_resolve("lbs", BASE_FORCE, &r), UNITS_UNKNOWN);
    assert_int_equal(units_resolve("wobbles", BASE_MASS, &r), UNITS_UNKNOWN);
    assert_string_equal(units_suggest("furlongz", BASE_LENGTH), "furlongs");
    assert_string_equal(units_suggest("metrs", BASE_LENGTH), "meters");
    assert_string_equal(units_suggest("slgs", BASE_MASS), "slugs");
    assert_null(units_suggest("wobbles", BASE_MASS));
    assert_null(units_suggest("feet", BASE_LENGTH)); /* right already */
}

/* Every suggestion is a word that works. */
static void test_common_words_resolve(void **state) {
    (void)state;
    for (int b = 0; b < BASE_COUNT; b++) {
        size_t n;
        const char *const *words = units_common_words((lang_base)b, &n);
        assert_true(n >= 2);
        for (size_t i = 0; i < n; i++)
            resolve_ok(words[i], (lang_base)b);
    }
}

/* ---- the lint pass ---- */

static void expect_lint(const char *text, const char *expected) {
    npsoff_diags *s = lint_text(text);
    char buf[4096];
    render_all(s, buf, sizeof buf);
    npsoff_diags_free(s);
    assert_string_equal(buf, expected);
}

static void test_lint_messages(void **state) {
    (void)state;
    expect_lint("defunits\n dimension furlongz\ndefend\n",
                "2:12: error: unknown unit 'furlongz'; did you mean 'furlongs'? [unknown-unit]\n");
    expect_lint(
        "defunits\n dimension seconds\n mass newtons\n time meters\ndefend\n",
        "2:12: error: 'seconds' is a unit of time, but 'dimension' needs a unit of length; use a unit of "
        "length, such as 'meters' or 'feet' [unit-dimension]\n"
        "3:7: error: 'newtons' is a unit of force, not mass; use 'kilograms' [bad-unit]\n"
        "4:7: error: 'meters' is a unit of length, but 'time' needs a unit of time; use a unit of time, "
        "such as 'seconds' or 'minutes' [unit-dimension]\n");
    expect_lint(
        "defunits\n dimension pounds\n force kilos\n time celsius\ndefend\n",
        "2:12: error: 'pounds' is a unit of mass, but 'dimension' needs a unit of length; use a unit of "
        "length, such as 'meters' or 'feet' [unit-dimension]\n"
        "3:8: error: 'kilos' is a unit of mass, but 'force' needs a unit of force; use 'kgf' "
        "(kilogram-force) or 'newtons' [unit-dimension]\n"
        "4:7: error: 'celsius' is not a unit of length, force, mass, time or angle, and 'time' needs a unit "
        "of time; use a unit of time, such as 'seconds' or 'minutes' [unit-dimension]\n");
    /* The shape checker rejects the classic mixups with their fix; this pass adds nothing. */
    expect_lint("defunits\n force pounds\n mass lbf\n dimension ft.\ndefend\n",
                "2:8: error: 'pounds' is a unit of mass, not force; use 'lbf' (pound-force) [bad-unit]\n"
                "3:7: error: 'lbf' is a unit of force, not mass; use 'lb' [bad-unit]\n"
                "4:12: error: malformed unit 'ft.'; a unit is one word of letters, digits and '_', such as "
                "'meters' or 'lbf' [bad-unit]\n");
    /* A second block's words are checked too. */
    expect_lint("defunits dimension feet defend\ndefunits dimension fet defend\n",
                "2:1: error: a second 'defunits' block [duplicate-definition]\n"
                "1:1: note: the first 'defunits' is here [duplicate-definition]\n"
                "2:20: error: unknown unit 'fet'; did you mean 'feet'? [unknown-unit]\n");
    expect_lint("defunits\n dimension feet\n force lbf\n mass slugs\n time minutes\n angle radians\ndefend\n",
                "");
}

/* formats/npsoff.md 5: the six angle words the shape checker accepts are the six the resolver
 * knows, each with its factor; a file may write any of them, and a near miss gets the fix. */
static void test_angle_words(void **state) {
    (void)state;
    for (size_t i = 0; i < 6; i++) {
        const char *w = lang_angle_units[i];
        units_result r;
        assert_int_equal(units_resolve(w, BASE_ANGLE, &r), UNITS_OK);
        assert_false(r.used_database);
        expect_close(r.to_si, i < 3 ? PI / 180 : 1.0, 1e-16, w);
        assert_string_equal(lang_angle_unit(w), i < 3 ? "degrees" : "radians");
        char text[96];
        snprintf(text, sizeof text, "defunits\n angle %s\ndefend\n", w);
        expect_lint(text, "");
    }
    assert_null(lang_angle_unit("grad"));
    assert_null(lang_angle_unit("Degrees"));
    expect_lint(
        "defunits\n angle degres\ndefend\n",
        "2:8: error: angle unit 'degres' is not degrees (degree, deg) or radians (radian, rad); did you "
        "mean 'degrees'? [bad-unit]\n");
    expect_lint("defunits\n angle RAD\ndefend\n",
                "2:8: error: angle unit 'RAD' is not degrees (degree, deg) or radians (radian, rad); did you "
                "mean 'rad'? [bad-unit]\n");
    /* 'grad' is a unit of its own (400 to a turn), not a misspelt 'rad'. */
    expect_lint(
        "defunits\n angle grad\ndefend\n",
        "2:8: error: angle unit 'grad' is not degrees (degree, deg) or radians (radian, rad) [bad-unit]\n");
    /* 'rad' is read as radians everywhere, in the spot cutoff's check too. */
    expect_lint(
        "defunits\n angle rad\ndefend\ndeflight l spot_cutoff 2.0 defend\nsetlight l\n",
        "4:24: error: 'spot_cutoff' is 2 radians (114.6 degrees); it must be in [0, 90] degrees or 180 "
        "[bad-value]\n");
}

/* ---- the database ---- */

static const char *const si_texts[] = {
    "defunits dimension meters force newtons mass kilos angle degrees time seconds defend\n",
    "defunits dimension m force N mass kg angle radians time s defend\n",
    "defunits dimension metres force newton mass kilogram time second defend\n",
    "defunits defend\n",
    "defpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\n", /* no defunits at all */
    "defunits dimension seconds defend\n", /* wrong, but built-in: still no database */
};

/* The property the driver relies on for speed: a file in the built-in spellings never reads
 * the UDUNITS-2 XML (about 100 kB of it). */
static void test_si_files_never_load_the_database(void **state) {
    (void)state;
    units_shutdown();
    unsigned long before = units_database_loads();
    for (size_t i = 0; i < sizeof si_texts / sizeof *si_texts; i++) {
        npsoff_diags *s = lint_text(si_texts[i]);
        npsoff_diags_free(s);
    }
    static const char *const examples[] = {"examples/cube.off", "examples/jet.off", "examples/primitives.off",
                                           "examples/su25.off"};
    for (size_t i = 0; i < sizeof examples / sizeof *examples; i++) {
        npsoff_diags *s = npsoff_diags_new(0);
        assert_int_equal(npsoff_lint_file(examples[i], NULL, s, NULL), NPSOFF_OK);
        if (npsoff_diags_errors(s) != 0) fail_msg("%s has errors", examples[i]);
        npsoff_diags_free(s);
    }
    assert_int_equal(units_database_loads(), before);
    /* and one foot is enough to need it, once */
    npsoff_diags *s = lint_text("defunits dimension feet force lbf defend\n");
    npsoff_diags_free(s);
    assert_int_equal(units_database_loads(), before + 1);
    s = lint_text("defunits dimension inches defend\n");
    npsoff_diags_free(s);
    assert_int_equal(units_database_loads(), before + 1);
}

static void test_missing_database(void **state) {
    (void)state;
    units_shutdown();
    const char *old = getenv("UDUNITS2_XML_PATH");
    char *saved = old ? strdup(old) : NULL;
    setenv("UDUNITS2_XML_PATH", "/nonexistent/offc-test/udunits2.xml", 1);
    units_result r;
    assert_int_equal(units_resolve("feet", BASE_LENGTH, &r), UNITS_NO_DATABASE);
    assert_non_null(strstr(r.detail, "/nonexistent/offc-test/udunits2.xml"));
    assert_non_null(strstr(r.detail, "UDUNITS2_XML_PATH"));
    /* The built-in spellings do not care. */
    assert_int_equal(units_resolve("kilos", BASE_MASS, &r), UNITS_OK);
    /* One error for the file, however many words need the database. */
    npsoff_diags *s = lint_text("defunits\n dimension feet\n force lbf\n mass slugs\ndefend\n");
    assert_int_equal(count_rule(s, "no-unit-database"), 1);
    assert_int_equal(npsoff_diags_errors(s), 1);
    const npsoff_diag *d = find_rule(s, "no-unit-database", 0);
    assert_int_equal(d->span.line, 2);
    assert_non_null(strstr(d->message, "cannot check unit 'feet'"));
    assert_non_null(strstr(d->message, "/nonexistent/offc-test/udunits2.xml"));
    npsoff_diags_free(s);
    /* Failure is remembered, not retried for every word... */
    unsigned long loads = units_database_loads();
    assert_int_equal(units_resolve("yards", BASE_LENGTH, &r), UNITS_NO_DATABASE);
    assert_int_equal(units_database_loads(), loads);
    /* ...until shutdown, after which the right path works again. */
    if (saved)
        setenv("UDUNITS2_XML_PATH", saved, 1);
    else
        unsetenv("UDUNITS2_XML_PATH");
    free(saved);
    units_shutdown();
    assert_int_equal(units_resolve("feet", BASE_LENGTH, &r), UNITS_OK);
}

/* Many threads resolving at once from a cold start: one load, every answer right. */
static int resolve_many(void *arg) {
    (void)arg;
    static const char *const words[] = {"feet",   "lbf",  "slugs", "minutes",
                                        "inches", "kips", "grams", "hours"};
    static const lang_base bases[] = {BASE_LENGTH, BASE_FORCE, BASE_MASS, BASE_TIME,
                                      BASE_LENGTH, BASE_FORCE, BASE_MASS, BASE_TIME};
    static const double si[] = {0.3048, 4.4482216152605, 14.593902937206, 60, 0.0254, 4448.2216152605, 1e-3,
                                3600};
    for (int round = 0; round < 200; round++)
        for (size_t i = 0; i < sizeof words / sizeof *words; i++) {
            units_result r;
            if (units_resolve(words[i], bases[i], &r) != UNITS_OK) return 1;
            if (fabs(r.to_si - si[i]) > 1e-9 * si[i]) return 2;
        }
    return 0;
}

static void test_threads(void **state) {
    (void)state;
    units_shutdown();
    unsigned long before = units_database_loads();
    thrd_t t[4];
    for (int i = 0; i < 4; i++)
        assert_int_equal(thrd_create(&t[i], resolve_many, NULL), thrd_success);
    for (int i = 0; i < 4; i++) {
        int rc = -1;
        assert_int_equal(thrd_join(t[i], &rc), thrd_success);
        assert_int_equal(rc, 0);
    }
    assert_int_equal(units_database_loads(), before + 1);
}

static int shutdown_units(void **state) {
    units_shutdown();
    return testutil_libc_alloc(state);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_factors_match_nist),
        cmocka_unit_test(test_slug_is_exact),
        cmocka_unit_test(test_decimal_factors_are_nearest_doubles),
        cmocka_unit_test(test_builtins_need_no_database),
        cmocka_unit_test(test_kilos_is_kilograms),
        cmocka_unit_test(test_angle_words),
        cmocka_unit_test(test_derived_factors),
        cmocka_unit_test(test_conversion_rounds_once),
        cmocka_unit_test(test_rewrite_values_compile_back),
        cmocka_unit_test(test_defaults_and_si_words),
        cmocka_unit_test(test_dimension_mismatches),
        cmocka_unit_test(test_malformed_words),
        cmocka_unit_test(test_unknown_words_and_suggestions),
        cmocka_unit_test(test_common_words_resolve),
        cmocka_unit_test(test_lint_messages),
        cmocka_unit_test(test_si_files_never_load_the_database),
        cmocka_unit_test(test_missing_database),
        cmocka_unit_test(test_threads),
    };
    return cmocka_run_group_tests_name("units", tests, testutil_cmocka_alloc, shutdown_units);
}
