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

#include "convert.h"

/* The spellings known without the database: the paper's, SI's, and degrees/radians.
 * 'kilos' must be here: UDUNITS-2 reads it as kilo-seconds. */
static const struct builtin {
    const char *word;
    lang_base base;
    double to_si;
} builtins[] = {
    {"meters", BASE_LENGTH, 1.0},
    {"meter", BASE_LENGTH, 1.0},
    {"metres", BASE_LENGTH, 1.0},
    {"metre", BASE_LENGTH, 1.0},
    {"m", BASE_LENGTH, 1.0},
    {"newtons", BASE_FORCE, 1.0},
    {"newton", BASE_FORCE, 1.0},
    {"N", BASE_FORCE, 1.0},
    {"kilograms", BASE_MASS, 1.0},
    {"kilogram", BASE_MASS, 1.0},
    {"kilos", BASE_MASS, 1.0},
    {"kilo", BASE_MASS, 1.0},
    {"kg", BASE_MASS, 1.0},
    {"seconds", BASE_TIME, 1.0},
    {"second", BASE_TIME, 1.0},
    {"s", BASE_TIME, 1.0},
    {"degrees", BASE_ANGLE, CONV_DEGREE_TO_RADIAN},
    {"degree", BASE_ANGLE, CONV_DEGREE_TO_RADIAN},
    {"deg", BASE_ANGLE, CONV_DEGREE_TO_RADIAN},
    {"radians", BASE_ANGLE, 1.0},
    {"radian", BASE_ANGLE, 1.0},
    {"rad", BASE_ANGLE, 1.0},
};

/* Definitions the database rounds: UDUNITS-2 2.2 gives the slug as 14.5939 kg, 2e-7 off
 * (CONV_CONV_SLUG_TO_KG, lang/convert.h, is the exact one). */
static const struct exact {
    const char *word;
    double to_si;
} exact_factors[] = {
    {"slug", CONV_SLUG_TO_KG},
    {"slugs", CONV_SLUG_TO_KG},
};

/* The words "did you mean" chooses from, per base quantity: common, and all known to
 * UDUNITS-2 or built in (test_units.c checks that each resolves). */
static const char *const common_length[] = {"meters",         "feet",       "inches",      "yards",
                                            "miles",          "kilometers", "centimeters", "millimeters",
                                            "nautical_miles", "furlongs"};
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
 * from other threads, must not do so while offc resolves units); call_once makes the lock.  The database is
 * read once, on the first word that needs it, and stays until units_shutdown (which lets a later word read it
 * again: the tests switch the database path between the two). */
static once_flag lock_once = ONCE_FLAG_INIT;
static mtx_t units_lock;
static bool lock_ok;

enum db_state { DB_UNTRIED, DB_LOADED, DB_FAILED };
static enum db_state db_state;
static ut_system *db_system;
static ut_unit *db_reference[BASE_COUNT];
static char db_failure[sizeof((units_result *)0)->detail];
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
                snprintf(db_failure, sizeof db_failure, "the database does not define '%s'",
                         reference_symbol[b]);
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
    snprintf(db_failure, sizeof db_failure, "'%.150s'%s: %s", path ? path : "(no path)", path_origin(how),
             reason);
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
        snprintf(out->actual, sizeof out->actual, "%s",
                 is == BASE_COUNT ? "something else" : lang_base_name(is));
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

units_status units_resolve(const char *word, lang_base base, units_result *out) {
    if (!out) return UNITS_MALFORMED;
    memset(out, 0, sizeof *out);
    if (!word || (unsigned)base >= BASE_COUNT || !lang_unit_word_ok(word)) return UNITS_MALFORMED;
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
