/* units.c - unit words to SI factors: the paper's SI spellings built in, everything else
 * through the UDUNITS-2 database, loaded on first need. */
#include "units.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <threads.h>

#include <udunits2.h>

/* pi/180 rounded once: the same double UDUNITS-2 gives for its degree (0.017453292519943295). */
#define DEGREE_TO_RADIAN (3.14159265358979323846 / 180.0)

/* The spellings known without the database: the paper's, SI's, and degrees/radians.
 * 'kilos' must be here: UDUNITS-2 reads it as kilo-seconds. */
static const struct builtin {
    const char *word;
    lang_base base;
    double to_si;
} builtins[] = {
    {"meters", BASE_LENGTH, 1.0},     {"meter", BASE_LENGTH, 1.0},    {"metres", BASE_LENGTH, 1.0},
    {"metre", BASE_LENGTH, 1.0},      {"m", BASE_LENGTH, 1.0},        {"newtons", BASE_FORCE, 1.0},
    {"newton", BASE_FORCE, 1.0},      {"N", BASE_FORCE, 1.0},         {"kilograms", BASE_MASS, 1.0},
    {"kilogram", BASE_MASS, 1.0},     {"kilos", BASE_MASS, 1.0},      {"kilo", BASE_MASS, 1.0},
    {"kg", BASE_MASS, 1.0},           {"seconds", BASE_TIME, 1.0},    {"second", BASE_TIME, 1.0},
    {"s", BASE_TIME, 1.0},            {"degrees", BASE_ANGLE, DEGREE_TO_RADIAN},
    {"degree", BASE_ANGLE, DEGREE_TO_RADIAN},                         {"deg", BASE_ANGLE, DEGREE_TO_RADIAN},
    {"radians", BASE_ANGLE, 1.0},     {"radian", BASE_ANGLE, 1.0},    {"rad", BASE_ANGLE, 1.0},
};

/* Definitions the database rounds: UDUNITS-2 2.2 gives the slug as 14.5939 kg, 2e-7 off.  A
 * slug is exactly lbf s^2/ft = 0.45359237 kg * 9.80665 / 0.3048 = 14.59390293720636480...;
 * the literal is that rounded once (computing it in double arithmetic is an ulp off). */
#define SLUG_TO_KG 14.593902937206364
static const struct exact {
    const char *word;
    double to_si;
} exact_factors[] = {
    {"slug", SLUG_TO_KG},
    {"slugs", SLUG_TO_KG},
};

/* The words "did you mean" chooses from, per base quantity: common, and all known to
 * UDUNITS-2 or built in (test_units.c checks that each resolves). */
static const char *const common_length[] = {"meters", "feet", "inches", "yards", "miles", "kilometers",
                                            "centimeters", "millimeters", "nautical_miles", "furlongs"};
static const char *const common_force[] = {"newtons", "lbf", "kilonewtons", "kips", "dynes", "kgf"};
static const char *const common_mass[] = {"kilograms", "slugs", "pounds", "grams", "tonnes", "kilos"};
static const char *const common_time[] = {"seconds", "minutes", "hours", "milliseconds"};
static const char *const common_angle[] = {"degrees", "radians"};
static const struct {
    const char *const *words;
    size_t n;
} common[BASE_COUNT] = {
    {common_length, sizeof common_length / sizeof *common_length},
    {common_force, sizeof common_force / sizeof *common_force},
    {common_mass, sizeof common_mass / sizeof *common_mass},
    {common_time, sizeof common_time / sizeof *common_time},
    {common_angle, sizeof common_angle / sizeof *common_angle},
};

/* The SI unit of each base quantity as UDUNITS-2 spells it, to test convertibility against. */
static const char *const reference_symbol[BASE_COUNT] = {"m", "N", "kg", "s", "rad"};

/* ---- the database ---- */

/* UDUNITS-2 is not thread-safe: its parser, its status and its message handler are process
 * globals.  So every call into it holds this lock (a program that also calls UDUNITS-2 itself,
 * from other threads, must not do so while offc resolves units); call_once makes the lock.  The database is read once, on
 * the first word that needs it, and stays until units_shutdown (which lets a later word read
 * it again: the tests switch the database path between the two). */
static once_flag lock_once = ONCE_FLAG_INIT;
static mtx_t units_lock;
static bool lock_ok;

enum db_state { DB_UNTRIED, DB_LOADED, DB_FAILED };
static enum db_state db_state;
static ut_system *db_system;
static ut_unit *db_reference[BASE_COUNT];
static char db_failure[sizeof ((units_result *)0)->detail];
static unsigned long db_loads;

static void make_lock(void) { lock_ok = mtx_init(&units_lock, mtx_plain) == thrd_success; }

static bool take_lock(void) {
    call_once(&lock_once, make_lock);
    return lock_ok && mtx_lock(&units_lock) == thrd_success;
}

static void free_database(void) {
    for (int b = 0; b < BASE_COUNT; b++) {
        ut_free(db_reference[b]);
        db_reference[b] = NULL;
    }
    if (db_system) ut_free_system(db_system);
    db_system = NULL;
}

static const char *path_origin(ut_status how) {
    switch (how) {
    case UT_OPEN_ENV: return " (from UDUNITS2_XML_PATH)";
    case UT_OPEN_DEFAULT: return " (the default)";
    default: return "";
    }
}

/* Reads the database; on failure records the path tried and why.  Lock held. */
static void load_database(void) {
    db_loads++;
    errno = 0;
    db_system = ut_read_xml(NULL);
    int err = errno;
    ut_status why = ut_get_status();
    if (db_system) {
        db_state = DB_LOADED;
        for (int b = 0; b < BASE_COUNT; b++) {
            db_reference[b] = ut_parse(db_system, reference_symbol[b], UT_ASCII);
            if (!db_reference[b]) {
                free_database();
                snprintf(db_failure, sizeof db_failure, "the database does not define '%s'", reference_symbol[b]);
                db_state = DB_FAILED;
                return;
            }
        }
        return;
    }
    ut_status how = UT_SUCCESS;
    const char *path = ut_get_path_xml(NULL, &how);
    const char *reason;
    switch (why) {
    case UT_OPEN_ARG:
    case UT_OPEN_ENV:
    case UT_OPEN_DEFAULT: reason = err ? strerror(err) : "it cannot be opened"; break;
    case UT_PARSE: reason = "it is not a valid UDUNITS-2 XML database"; break;
    case UT_OS: reason = err ? strerror(err) : "an operating-system error"; break;
    default: reason = "UDUNITS-2 could not read it"; break;
    }
    snprintf(db_failure, sizeof db_failure, "'%.150s'%s: %s", path ? path : "(no path)", path_origin(how), reason);
    db_state = DB_FAILED;
}

/* Which base quantity unit u measures, or BASE_COUNT.  Angles are last: UDUNITS-2 makes the
 * radian dimensionless, so every dimensionless unit converts to it. */
static lang_base measures(const ut_unit *u) {
    for (int b = 0; b < BASE_COUNT; b++)
        if (ut_are_convertible(u, db_reference[b])) return (lang_base)b;
    return BASE_COUNT;
}

/* UDUNITS-2 composes its factors in double arithmetic (an inch is 2.54 * 0.01 m), so they can
 * be an ulp or two off the decimal that defines the unit: 0.025400000000000002, not 0.0254.
 * The shortest decimal of at most 15 digits within two ulps is taken instead: that is the
 * definition of every decimal-defined unit, and moves any other factor by two ulps at most. */
static double snap_to_decimal(double f) {
    char buf[40];
    double ulp = nextafter(f, INFINITY) - f;
    for (int p = 1; p <= 15; p++) {
        snprintf(buf, sizeof buf, "%.*e", p - 1, f);
        double d = strtod(buf, NULL);
        if (fabs(d - f) <= 2 * ulp) return d;
    }
    return f;
}

static units_status ask_database(const char *word, lang_base base, units_result *out) {
    ut_unit *u = ut_parse(db_system, word, UT_ASCII);
    if (!u) return UNITS_UNKNOWN;
    units_status st = UNITS_OK;
    if (!ut_are_convertible(u, db_reference[base])) {
        lang_base is = measures(u);
        snprintf(out->actual, sizeof out->actual, "%s", is == BASE_COUNT ? "something else" : lang_base_name(is));
        st = UNITS_WRONG_KIND;
    } else {
        cv_converter *cv = ut_get_converter(u, db_reference[base]);
        if (!cv) {
            st = UNITS_NOMEM;
        } else {
            double factor = cv_convert_double(cv, 1.0), zero = cv_convert_double(cv, 0.0);
            cv_free(cv);
            /* A scale with an offset (temperatures) or a logarithmic one cannot be a factor. */
            if (zero != 0.0 || !isfinite(factor) || !(factor > 0.0)) {
                snprintf(out->actual, sizeof out->actual, "%s", "something else");
                st = UNITS_WRONG_KIND;
            } else {
                out->to_si = snap_to_decimal(factor);
                for (size_t i = 0; i < sizeof exact_factors / sizeof *exact_factors; i++)
                    if (strcmp(word, exact_factors[i].word) == 0) out->to_si = exact_factors[i].to_si;
            }
        }
    }
    ut_free(u);
    return st;
}

static units_status resolve_with_database(const char *word, lang_base base, units_result *out) {
    if (!take_lock()) {
        snprintf(out->detail, sizeof out->detail, "%s", "the lock guarding UDUNITS-2 could not be made");
        return UNITS_NO_DATABASE;
    }
    /* The library never prints: UDUNITS-2 would write its warnings to stderr. */
    ut_error_message_handler previous = ut_set_error_message_handler(ut_ignore);
    if (db_state == DB_UNTRIED) load_database();
    units_status st;
    if (db_state == DB_FAILED) {
        snprintf(out->detail, sizeof out->detail, "%s", db_failure);
        st = UNITS_NO_DATABASE;
    } else {
        st = ask_database(word, base, out);
    }
    ut_set_error_message_handler(previous);
    mtx_unlock(&units_lock);
    return st;
}

/* ---- the public functions ---- */

/* Our lexical rule for a unit word.  UDUNITS-2 alone would take 'm)' as meters. */
static bool unit_word_ok(const char *w) {
    if (!((w[0] >= 'A' && w[0] <= 'Z') || (w[0] >= 'a' && w[0] <= 'z'))) return false;
    for (const char *p = w; *p; p++)
        if (!((*p >= 'A' && *p <= 'Z') || (*p >= 'a' && *p <= 'z') || (*p >= '0' && *p <= '9') || *p == '_'))
            return false;
    return true;
}

units_status units_resolve(const char *word, lang_base base, units_result *out) {
    if (!out) return UNITS_MALFORMED;
    memset(out, 0, sizeof *out);
    if (!word || (unsigned)base >= BASE_COUNT || !unit_word_ok(word)) return UNITS_MALFORMED;
    snprintf(out->canonical, sizeof out->canonical, "%s", word);
    for (size_t i = 0; i < sizeof builtins / sizeof *builtins; i++) {
        if (strcmp(word, builtins[i].word) != 0) continue;
        if (builtins[i].base != base) {
            snprintf(out->actual, sizeof out->actual, "%s", lang_base_name(builtins[i].base));
            return UNITS_WRONG_KIND;
        }
        out->to_si = builtins[i].to_si;
        return UNITS_OK;
    }
    out->used_database = true;
    return resolve_with_database(word, base, out);
}

const char *units_si_word(lang_base base) {
    static const char *const words[BASE_COUNT] = {"meters", "newtons", "kilograms", "seconds", "radians"};
    return (unsigned)base < BASE_COUNT ? words[base] : "";
}

void units_defaults(double base_to_si[BASE_COUNT]) {
    for (int b = 0; b < BASE_COUNT; b++) base_to_si[b] = 1.0;
    base_to_si[BASE_ANGLE] = DEGREE_TO_RADIAN;
}

/* ---- conversion ---- */

/* The parts below the double of the two factors that are not decimals, from their definitions
 * to 40 digits: pi/180 = 0.0174532925199432957692369076848861271344..., and the slug
 * 0.45359237 * 9.80665 / 0.3048 = 14.5939029372063648293963254593175853018... kg. */
#define DEGREE_TO_RADIAN_LO 2.9486522708701687e-19
#define SLUG_TO_KG_LO 8.282970796619405e-16

/* a * b exactly, as p + e (fma computes the rounding error of a product exactly). */
static units_factor two_prod(double a, double b) {
    units_factor r;
    r.hi = a * b;
    r.lo = fma(a, b, -r.hi);
    return r;
}

/* hi + lo with |lo| at most half an ulp of hi. */
static units_factor renormalise(double hi, double lo) {
    units_factor r;
    r.hi = hi + lo;
    r.lo = lo - (r.hi - hi);
    return r;
}

static units_factor dd_mul(units_factor a, units_factor b) {
    units_factor p = two_prod(a.hi, b.hi);
    return renormalise(p.hi, p.lo + (a.hi * b.lo + a.lo * b.hi));
}

static units_factor dd_div(units_factor a, units_factor b) {
    double q1 = a.hi / b.hi;
    units_factor p = two_prod(q1, b.hi);
    /* a - q1 b: the leading terms cancel exactly (Sterbenz), the rest is the remainder. */
    double r = ((a.hi - p.hi) - p.lo) + a.lo - q1 * b.lo;
    return renormalise(q1, r / b.hi);
}

static const double pow10_exact[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                     1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

/* The decimal a double stands for, as hi + lo: the decimal of at most 15 significant digits
 * with the fewest digits after the point that reads back as v (M / 10^k for the smallest k; at
 * most one such decimal exists, since 15 digits are fewer than a double holds), exactly but
 * for rounding the last division, lo = (M - v 10^k) / 10^k.  Every number a person writes
 * (3.3, 0.25, 1e-7) is recovered so, and so is every factor of a decimal-defined unit (0.3048).
 * A double that needs 16 or 17 digits is machine output, the shortest decimal of that very
 * double, and is taken as exact (lo = 0), as is one of 1e15 or more.  A few multiplications
 * per digit: cheap enough for every vertex of a file. */
units_factor units_decimal(double v) {
    units_factor r = {v, 0};
    double a = fabs(v);
    if (!(a > 0) || !(a < 1e15)) return r; /* 0, NaN, infinite, or whole already */
    for (int k = 0; k <= 22; k++) {
        double t = a * pow10_exact[k];
        if (!(t < 1e15)) break; /* more than 15 digits (and M exact below 2^53 > 1e15) */
        double m = nearbyint(t);
        if (m / pow10_exact[k] != a) continue;
        units_factor x = two_prod(a, pow10_exact[k]);
        r.lo = ((m - x.hi) - x.lo) / pow10_exact[k];
        if (v < 0) r.lo = -r.lo;
        return r;
    }
    return r;
}

units_factor units_base_factor(double to_si) {
    units_factor r = {to_si, 0};
    if (!(to_si > 0) || !isfinite(to_si) || to_si == 1.0) return r;
    if (to_si == DEGREE_TO_RADIAN)
        r.lo = DEGREE_TO_RADIAN_LO;
    else if (to_si == SLUG_TO_KG)
        r.lo = SLUG_TO_KG_LO;
    else
        r = units_decimal(to_si);
    return r;
}

/* Repeated multiplication, numerator and denominator apart, then one division: exact whenever
 * the factors' powers are, and never the last-bit drift of pow(). */
units_factor units_dim_factor(lang_dim dim, const double base_to_si[BASE_COUNT]) {
    units_factor num = {1, 0}, den = {1, 0};
    for (int b = 0; b < BASE_COUNT; b++) {
        int e = lang_dim_exponent(dim, (lang_base)b);
        if (e == 0) continue;
        units_factor f = units_base_factor(base_to_si[b]);
        for (int k = 0; k < e; k++)
            num = dd_mul(num, f);
        for (int k = 0; k < -e; k++)
            den = dd_mul(den, f);
    }
    return den.hi == 1 && den.lo == 0 ? num : dd_div(num, den);
}

void units_table_init(units_table *t, const double base_to_si[BASE_COUNT]) {
    for (int d = 0; d < DIM_COUNT; d++)
        t->dim[d] = units_dim_factor((lang_dim)d, base_to_si);
}

static bool is_one(units_factor f) { return f.hi == 1.0 && f.lo == 0.0; }

double units_apply(double v, units_factor f) {
    if (is_one(f)) return v;
    double p = v * f.hi;
    if (!isfinite(p) || p == 0) return p;
    /* The number as the decimal it was written as (units_decimal), times the factor: the
     * product's rounding error, exactly, plus the two low parts, then one rounding at the end.
     * (A subnormal product loses the error term's exactness, not its sense.) */
    units_factor d = units_decimal(v);
    double e = fma(v, f.hi, -p) + (v * f.lo + d.lo * f.hi);
    return p + e;
}

units_factor units_ratio(units_factor from, units_factor to) {
    if (is_one(to)) return from;
    return dd_div(from, to);
}

double units_rewrite_value(double v, units_factor from, units_factor to, bool *exact) {
    double want = units_apply(v, from);
    *exact = true;
    if (is_one(to)) return want;
    double x = units_apply(v, units_ratio(from, to));
    if (!isfinite(x) || !isfinite(want) || units_apply(x, to) == want) return x;
    /* The nearest double either side that converts back to the same value; failing that, the
     * one that converts back nearest it. */
    double up = x, down = x, best = x, miss = fabs(units_apply(x, to) - want);
    for (int k = 0; k < 8; k++) {
        up = nextafter(up, INFINITY);
        down = nextafter(down, -INFINITY);
        double u = units_apply(up, to), dn = units_apply(down, to);
        if (u == want) return up;
        if (dn == want) return down;
        if (fabs(u - want) < miss) best = up, miss = fabs(u - want);
        if (fabs(dn - want) < miss) best = down, miss = fabs(dn - want);
    }
    *exact = false;
    return best;
}

const char *units_suggest(const char *word, lang_base base) {
    if (!word || (unsigned)base >= BASE_COUNT) return NULL;
    size_t len = strlen(word);
    unsigned best_d = len <= 3 ? 1 : len <= 6 ? 2 : 3;
    const char *best = NULL;
    for (size_t i = 0; i < common[base].n; i++) {
        const char *w = common[base].words[i];
        unsigned d = lang_edit_distance(word, len, w, strlen(w), best_d);
        if (d == 0) return NULL; /* the word itself: nothing to suggest */
        if (d < best_d || (d == best_d && !best)) {
            best = w;
            best_d = d;
        }
    }
    return best;
}

const char *const *units_common_words(lang_base base, size_t *n) {
    if ((unsigned)base >= BASE_COUNT) {
        *n = 0;
        return NULL;
    }
    *n = common[base].n;
    return common[base].words;
}

unsigned long units_database_loads(void) {
    if (!take_lock()) return 0;
    unsigned long n = db_loads;
    mtx_unlock(&units_lock);
    return n;
}

void units_shutdown(void) {
    if (!take_lock()) return;
    free_database();
    db_state = DB_UNTRIED;
    db_failure[0] = '\0';
    mtx_unlock(&units_lock);
}
