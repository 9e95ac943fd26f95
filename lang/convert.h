/* convert.h - the conversion every stage converts numbers with: a number of a dimension
 * (dims.def) from one set of base units to another, in double-double arithmetic.  No unit
 * words here: compiler/units.c resolves those (UDUNITS-2) to the base factors this takes. */
#ifndef OFFC_CONVERT_H
#define OFFC_CONVERT_H

#include <stdbool.h>

#include "lang.h"

/* pi/180 rounded once: the same double UDUNITS-2 gives for its degree (0.017453292519943295). */
#define CONV_DEGREE_TO_RADIAN (3.14159265358979323846 / 180.0)
/* A slug is exactly lbf s^2/ft = 0.45359237 kg * 9.80665 / 0.3048 = 14.59390293720636480...;
 * the literal is that rounded once (computing it in double arithmetic is an ulp off). */
#define CONV_SLUG_TO_KG 14.593902937206364

/* ---- conversion: the one routine every stage converts numbers with ----
 *
 * A factor is held as the unevaluated sum hi + lo of two doubles (hi the double nearest it), so
 * that it carries the unit's definition to about 32 digits: a foot is 0.3048 m exactly, not the
 * double nearest 0.3048.  A number converts as the decimal it was written as (conv_decimal)
 * times hi + lo, rounded once, so the result is the double nearest the exact product of the
 * number written and the definition (3 ft is 0.9144, not 0.9144000000000001; 3.3 ft 1.00584,
 * not 1.0058399999999998; 2.5 slugs is 36.484757343015914).  The compiler's lowering and
 * `offc normalise` both convert through conv_apply, so that a file normalised to SI compiles to
 * the very doubles the original compiles to. */
typedef struct conv_factor {
    double hi, lo;
} conv_factor;

/* The decimal a double stands for, as hi + lo (hi = v): the decimal with the fewest digits
 * after the point that reads back as v, when it has at most 15 significant digits or so (as
 * every number a person writes); else v itself (lo = 0). */
conv_factor conv_decimal(double v);

/* The factor of one base unit from its double (units_result.to_si): a unit defined by a decimal
 * (every factor units_resolve gives but two) is that decimal (conv_decimal); the degree is
 * pi/180 and the slug lbf s^2/ft = 0.45359237 * 9.80665 / 0.3048 kg, each to 32 digits. */
conv_factor conv_base_factor(double to_si);

/* The factor that converts a number of dimension `dim` written in units whose base factors
 * are base_to_si[] into SI: the product of the base factors to the powers of the dimension,
 * in the same double-double arithmetic. */
conv_factor conv_dim_factor(lang_dim dim, const double base_to_si[BASE_COUNT]);

/* Every dimension's factor for one set of units. */
typedef struct conv_table {
    conv_factor dim[DIM_COUNT];
} conv_table;
void conv_table_init(conv_table *t, const double base_to_si[BASE_COUNT]);

/* v * f, rounded once: the conversion.  A factor of exactly 1 gives v itself (so -0 stays -0);
 * a result too large for a double is +-INFINITY, one too small 0 or a subnormal. */
double conv_apply(double v, conv_factor f);

/* The factor from one set of units to another, from / to. */
conv_factor conv_ratio(conv_factor from, conv_factor to);

/* The number to write in units `to` for the value v written in units `from`, such that
 * converting it (conv_apply(x, to)) gives exactly the double converting v gives
 * (conv_apply(v, from)): the double nearest v * from / to when that one does, else the nearest
 * double that does.  Into SI (to is 1) that is always possible; between other units a double
 * that converts back exactly may not exist (conversion skips doubles when it stretches), and
 * then *exact is false and the result is the nearest, within an ulp or two. */
double conv_rewrite_value(double v, conv_factor from, conv_factor to, bool *exact);

/* The factors of the default units (meters, newtons, kilograms, seconds, degrees): 1 for
 * all but the angle, which is pi/180.  A file without defunits is in these. */
void conv_defaults(double base_to_si[BASE_COUNT]);

#endif
