/* convert.c - numbers converted between units by their dimension: double-double factors,
 * one rounding per conversion (see convert.h). */
#include "convert.h"

#include <math.h>

/* The parts below the double of the two factors that are not decimals, from their definitions
 * to 40 digits: pi/180 = 0.0174532925199432957692369076848861271344..., and the slug
 * 0.45359237 * 9.80665 / 0.3048 = 14.5939029372063648293963254593175853018... kg. */
#define CONV_DEGREE_TO_RADIAN_LO 2.9486522708701687e-19
#define CONV_SLUG_TO_KG_LO 8.282970796619405e-16

/* a * b exactly, as p + e (fma computes the rounding error of a product exactly). */
static conv_factor two_prod(double a, double b) {
    conv_factor r;
    r.hi = a * b;
    r.lo = fma(a, b, -r.hi);
    return r;
}

/* hi + lo with |lo| at most half an ulp of hi. */
static conv_factor renormalise(double hi, double lo) {
    conv_factor r;
    r.hi = hi + lo;
    r.lo = lo - (r.hi - hi);
    return r;
}

static conv_factor dd_mul(conv_factor a, conv_factor b) {
    conv_factor p = two_prod(a.hi, b.hi);
    return renormalise(p.hi, p.lo + (a.hi * b.lo + a.lo * b.hi));
}

static conv_factor dd_div(conv_factor a, conv_factor b) {
    double q1 = a.hi / b.hi;
    conv_factor p = two_prod(q1, b.hi);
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
conv_factor conv_decimal(double v) {
    conv_factor r = {v, 0};
    double a = fabs(v);
    if (!(a > 0) || !(a < 1e15)) return r; /* 0, NaN, infinite, or whole already */
    for (int k = 0; k <= 22; k++) {
        double t = a * pow10_exact[k];
        if (!(t < 1e15)) break; /* more than 15 digits (and M exact below 2^53 > 1e15) */
        double m = nearbyint(t);
        if (m / pow10_exact[k] != a) continue;
        conv_factor x = two_prod(a, pow10_exact[k]);
        r.lo = ((m - x.hi) - x.lo) / pow10_exact[k];
        if (v < 0) r.lo = -r.lo;
        return r;
    }
    return r;
}

conv_factor conv_base_factor(double to_si) {
    conv_factor r = {to_si, 0};
    if (!(to_si > 0) || !isfinite(to_si) || to_si == 1.0) return r;
    if (to_si == CONV_DEGREE_TO_RADIAN)
        r.lo = CONV_DEGREE_TO_RADIAN_LO;
    else if (to_si == CONV_SLUG_TO_KG)
        r.lo = CONV_SLUG_TO_KG_LO;
    else
        r = conv_decimal(to_si);
    return r;
}

/* Repeated multiplication, numerator and denominator apart, then one division: exact whenever
 * the factors' powers are, and never the last-bit drift of pow(). */
conv_factor conv_dim_factor(lang_dim dim, const double base_to_si[BASE_COUNT]) {
    conv_factor num = {1, 0}, den = {1, 0};
    for (int b = 0; b < BASE_COUNT; b++) {
        int e = lang_dim_exponent(dim, (lang_base)b);
        if (e == 0) continue;
        conv_factor f = conv_base_factor(base_to_si[b]);
        for (int k = 0; k < e; k++)
            num = dd_mul(num, f);
        for (int k = 0; k < -e; k++)
            den = dd_mul(den, f);
    }
    return den.hi == 1 && den.lo == 0 ? num : dd_div(num, den);
}

void conv_table_init(conv_table *t, const double base_to_si[BASE_COUNT]) {
    for (int d = 0; d < DIM_COUNT; d++)
        t->dim[d] = conv_dim_factor((lang_dim)d, base_to_si);
}

static bool is_one(conv_factor f) { return f.hi == 1.0 && f.lo == 0.0; }

double conv_apply(double v, conv_factor f) {
    if (is_one(f)) return v;
    double p = v * f.hi;
    if (!isfinite(p) || p == 0) return p;
    /* The number as the decimal it was written as (conv_decimal), times the factor: the
     * product's rounding error, exactly, plus the two low parts, then one rounding at the end.
     * (A subnormal product loses the error term's exactness, not its sense.) */
    conv_factor d = conv_decimal(v);
    double e = fma(v, f.hi, -p) + (v * f.lo + d.lo * f.hi);
    return p + e;
}

conv_factor conv_ratio(conv_factor from, conv_factor to) {
    if (is_one(to)) return from;
    return dd_div(from, to);
}

double conv_rewrite_value(double v, conv_factor from, conv_factor to, bool *exact) {
    double want = conv_apply(v, from);
    *exact = true;
    if (is_one(to)) return want;
    double x = conv_apply(v, conv_ratio(from, to));
    if (!isfinite(x) || !isfinite(want) || conv_apply(x, to) == want) return x;
    /* The nearest double either side that converts back to the same value; failing that, the
     * one that converts back nearest it. */
    double up = x, down = x, best = x, miss = fabs(conv_apply(x, to) - want);
    for (int k = 0; k < 8; k++) {
        up = nextafter(up, INFINITY);
        down = nextafter(down, -INFINITY);
        double u = conv_apply(up, to), dn = conv_apply(down, to);
        if (u == want) return up;
        if (dn == want) return down;
        if (fabs(u - want) < miss) best = up, miss = fabs(u - want);
        if (fabs(dn - want) < miss) best = down, miss = fabs(dn - want);
    }
    *exact = false;
    return best;
}

void conv_defaults(double base_to_si[BASE_COUNT]) {
    for (int b = 0; b < BASE_COUNT; b++)
        base_to_si[b] = 1.0;
    base_to_si[BASE_ANGLE] = CONV_DEGREE_TO_RADIAN;
}
