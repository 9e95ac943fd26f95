/* units.h - unit words to SI factors, through UDUNITS-2 for anything past the SI defaults.
 * Every unit an NPSOFF file declares is one of five base quantities (lang_base); a number's
 * conversion is the product of the base factors raised to the powers of its dimension. */
#ifndef OFFC_UNITS_H
#define OFFC_UNITS_H

#include <stdbool.h>

#include "lang.h"

typedef enum units_status {
    UNITS_OK = 0,
    UNITS_UNKNOWN,        /* no such unit */
    UNITS_WRONG_KIND,     /* a unit, but of another dimension (see units_result.actual) */
    UNITS_MALFORMED,      /* not a unit word by our lexical rule */
    UNITS_NO_DATABASE,    /* the UDUNITS-2 database could not be loaded (see .detail) */
    UNITS_NOMEM
} units_status;

typedef struct units_result {
    double to_si;          /* multiply a value in this unit by to_si to get SI */
    char actual[64];       /* UNITS_WRONG_KIND: what the unit measures ("mass", "time"...) */
    char canonical[64];    /* how offc writes the unit back (e.g. "feet" stays "feet") */
    char detail[256];      /* UNITS_NO_DATABASE: the path tried and the reason */
    bool used_database;    /* false when the word was one of the built-in SI spellings */
} units_result;

/* Resolves one unit word for base quantity `base`.  The paper's spellings (meters, newtons,
 * kilos = kilograms), SI symbols and degrees/radians are known without the database; anything
 * else loads UDUNITS-2 once per process (thread-safe) and asks it. */
units_status units_resolve(const char *word, lang_base base, units_result *out);

/* The SI unit word offc writes for a base quantity: "meters", "newtons", "kilograms",
 * "seconds", "radians". */
const char *units_si_word(lang_base base);

/* ---- conversion: the one routine every stage converts numbers with ----
 *
 * A factor is held as the unevaluated sum hi + lo of two doubles (hi the double nearest it), so
 * that it carries the unit's definition to about 32 digits: a foot is 0.3048 m exactly, not the
 * double nearest 0.3048.  A number converts as the decimal it was written as (units_decimal)
 * times hi + lo, rounded once, so the result is the double nearest the exact product of the
 * number written and the definition (3 ft is 0.9144, not 0.9144000000000001; 3.3 ft 1.00584,
 * not 1.0058399999999998; 2.5 slugs is 36.484757343015914).  The compiler's lowering and
 * `offc normalise` both convert through units_apply, so that a file normalised to SI compiles to
 * the very doubles the original compiles to. */
typedef struct units_factor {
    double hi, lo;
} units_factor;

/* The decimal a double stands for, as hi + lo (hi = v): the decimal with the fewest digits
 * after the point that reads back as v, when it has at most 15 significant digits or so (as
 * every number a person writes); else v itself (lo = 0). */
units_factor units_decimal(double v);

/* The factor of one base unit from its double (units_result.to_si): a unit defined by a decimal
 * (every factor units_resolve gives but two) is that decimal (units_decimal); the degree is
 * pi/180 and the slug lbf s^2/ft = 0.45359237 * 9.80665 / 0.3048 kg, each to 32 digits. */
units_factor units_base_factor(double to_si);

/* The factor that converts a number of dimension `dim` written in units whose base factors
 * are base_to_si[] into SI: the product of the base factors to the powers of the dimension,
 * in the same double-double arithmetic. */
units_factor units_dim_factor(lang_dim dim, const double base_to_si[BASE_COUNT]);

/* Every dimension's factor for one set of units. */
typedef struct units_table {
    units_factor dim[DIM_COUNT];
} units_table;
void units_table_init(units_table *t, const double base_to_si[BASE_COUNT]);

/* v * f, rounded once: the conversion.  A factor of exactly 1 gives v itself (so -0 stays -0);
 * a result too large for a double is +-INFINITY, one too small 0 or a subnormal. */
double units_apply(double v, units_factor f);

/* The factor from one set of units to another, from / to. */
units_factor units_ratio(units_factor from, units_factor to);

/* The number to write in units `to` for the value v written in units `from`, such that
 * converting it (units_apply(x, to)) gives exactly the double converting v gives
 * (units_apply(v, from)): the double nearest v * from / to when that one does, else the nearest
 * double that does.  Into SI (to is 1) that is always possible; between other units a double
 * that converts back exactly may not exist (conversion skips doubles when it stretches), and
 * then *exact is false and the result is the nearest, within an ulp or two. */
double units_rewrite_value(double v, units_factor from, units_factor to, bool *exact);

/* The factors of the default units (meters, newtons, kilograms, seconds, degrees): 1 for
 * all but the angle, which is pi/180.  A file without defunits is in these. */
void units_defaults(double base_to_si[BASE_COUNT]);

/* A common unit word of base quantity `base` within a typo's reach of `word` ("furlongz" ->
 * "furlongs"), or NULL.  For "did you mean" hints. */
const char *units_suggest(const char *word, lang_base base);
/* The words units_suggest chooses from; every one resolves for its base. */
const char *const *units_common_words(lang_base base, size_t *n);

/* How many times this process has tried to read the UDUNITS-2 database (for tests: linting
 * a file in the built-in SI spellings must never read it). */
unsigned long units_database_loads(void);

/* Releases the UDUNITS-2 system if it was loaded (for leak checkers; optional).  A later
 * units_resolve that needs the database reads it again. */
void units_shutdown(void);

#endif
