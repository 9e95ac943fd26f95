/* test_numfmt.c - npsoff_format_number's one conversion per number (common/numfmt.c): the
 * same text, byte for byte, as the search that asked printf once for every digit count it
 * tried (kept here as the reference, from the commit before), on the numbers an import
 * writes (single-precision coordinates), on any double, and on the halfway cases where the
 * fast path must ask printf again. */
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "npsoff/npsoff.h"

/* ---- the reference: npsoff_format_number as it was ---- */

static size_t ref_plain_from_exp(const char *e, char *out, size_t n) {
    char digits[24];
    size_t nd = 0, o = 0;
    const char *p = e;
    bool neg = *p == '-';
    if (neg) p++;
    for (; *p && *p != 'e'; p++)
        if (*p != '.' && nd < sizeof digits) digits[nd++] = *p;
    long x = *p == 'e' ? strtol(p + 1, NULL, 10) : 0;
    while (nd > 1 && digits[nd - 1] == '0')
        nd--; /* trailing zeros of the mantissa carry nothing */
    /* A plain form past 31 bytes is refused (the caller then takes the exponent form). */
    if (x > 24 || x < -24) return 0;
    char tmp[64];
    if (neg) tmp[o++] = '-';
    if (x < 0) {
        tmp[o++] = '0';
        tmp[o++] = '.';
        for (long k = 0; k < -x - 1; k++)
            tmp[o++] = '0';
        for (size_t k = 0; k < nd; k++)
            tmp[o++] = digits[k];
    } else {
        size_t whole = (size_t)x + 1;
        for (size_t k = 0; k < whole; k++)
            tmp[o++] = k < nd ? digits[k] : '0';
        if (nd > whole) {
            tmp[o++] = '.';
            for (size_t k = whole; k < nd; k++)
                tmp[o++] = digits[k];
        }
    }
    if (o + 1 > n) return 0;
    memcpy(out, tmp, o);
    out[o] = '\0';
    return o;
}

/* From "%.*e" output, the compact exponent form: "1.5e+21" -> "1.5e21", "1e-07" -> "1e-7". */
static size_t ref_compact_exp(const char *e, char *out, size_t n) {
    size_t o = 0;
    const char *p = e;
    const char *ep = strchr(e, 'e');
    const char *mend = ep ? ep : e + strlen(e);
    /* drop trailing zeros (and a bare '.') from the mantissa */
    const char *dot = memchr(e, '.', (size_t)(mend - e));
    const char *last = mend;
    if (dot) {
        while (last > dot + 1 && last[-1] == '0')
            last--;
        if (last == dot + 1) last = dot;
    }
    char tmp[48];
    for (; p < last && o < 40; p++)
        tmp[o++] = *p;
    if (ep) {
        long x = strtol(ep + 1, NULL, 10);
        int k = snprintf(tmp + o, sizeof tmp - o, "e%ld", x);
        if (k < 0) return 0;
        o += (size_t)k;
        if (x == 0) o -= 2; /* "e0" says nothing */
    }
    if (o + 1 > n) return 0;
    memcpy(out, tmp, o);
    out[o] = '\0';
    return o;
}

static size_t ref_format_number(double v, char buf[32]) {
    if (v == 0.0) return (size_t)snprintf(buf, 32, "%s", signbit(v) ? "-0" : "0");
    if (!isfinite(v)) return (size_t)snprintf(buf, 32, "%s", "0"); /* callers never pass these */
    /* The fewest significant digits that read back exactly.  Reading back is monotone in the
     * digit count (a correctly rounded longer decimal is never farther from v), so a binary
     * search over 1..17 needs five conversions where a scan needs up to seventeen. */
    char e[48], t[48];
    int lo = 1, hi = 17;
    /* Most numbers a program computes or converts from single precision need 16 or 17
     * digits: try 15 first, and search below it only when 15 reads back (the same answer as
     * a search over 1..17, in two or three conversions instead of six for those). */
    snprintf(e, sizeof e, "%.*e", 14, v);
    if (strtod(e, NULL) == v) {
        hi = 15;
    } else {
        snprintf(e, sizeof e, "%.*e", 15, v);
        if (strtod(e, NULL) != v) snprintf(e, sizeof e, "%.*e", 16, v);
        lo = hi; /* e holds the answer */
    }
    while (lo < hi) { /* e holds the rendering at hi, which reads back */
        int mid = (lo + hi) / 2;
        snprintf(t, sizeof t, "%.*e", mid - 1, v);
        if (strtod(t, NULL) == v) {
            hi = mid;
            memcpy(e, t, sizeof e);
        } else {
            lo = mid + 1;
        }
    }
    char plain[32], expo[32];
    size_t np = ref_plain_from_exp(e, plain, sizeof plain);
    size_t ne = ref_compact_exp(e, expo, sizeof expo);
    /* Both spell the same digits.  Plain decimal reads best and wins, except for tiny numbers
     * (more than three zeros after the point: 1e-5, as %g does) and big whole ones where the
     * exponent is shorter (1e9, 1.5e21).  A plain form of a non-integer always has a '.', so
     * only whole numbers look like integers. */
    long x = strtol(strchr(e, 'e') + 1, NULL, 10);
    bool use_plain = np && (x >= -4 && (x < 9 || np <= ne));
    if (use_plain || !ne) {
        memcpy(buf, plain, np + 1);
        return np;
    }
    memcpy(buf, expo, ne + 1);
    return ne;
}

/* ---- the comparison ---- */

static uint64_t state64 = 0x9E3779B97F4A7C15ull;
static uint64_t next64(void) { /* xorshift64* */
    state64 ^= state64 >> 12;
    state64 ^= state64 << 25;
    state64 ^= state64 >> 27;
    return state64 * 0x2545F4914F6CDD1Dull;
}

static void same(double v) {
    char a[32], b[32];
    size_t na = npsoff_format_number(v, a), nb = ref_format_number(v, b);
    if (na != nb || strcmp(a, b) != 0) fail_msg("%.17g: '%s', the reference '%s'", v, a, b);
}

static void test_single_precision(void **state) {
    (void)state;
    /* Coordinates an import writes: floats, as doubles, scaled by the frame's exact factors. */
    for (int i = 0; i < 60000; i++) {
        uint32_t bits = (uint32_t)next64();
        float f;
        memcpy(&f, &bits, sizeof f);
        if (!isfinite(f)) continue;
        same((double)f);
        float g = (float)((double)(next64() % 2000001) / 1000.0 - 1000.0); /* -1000 .. 1000 */
        same((double)g);
        same(-(double)g * 0.001);
    }
}

static void test_any_double(void **state) {
    (void)state;
    for (int i = 0; i < 60000; i++) {
        uint64_t bits = next64();
        double v;
        memcpy(&v, &bits, sizeof v);
        if (!isfinite(v)) continue;
        same(v);
        same((double)(int64_t)(next64() % 100000000) / pow(10, (double)(next64() % 12))); /* decimals */
        same(ldexp((double)(next64() >> 11), -(int)(next64() % 80))); /* dyadic, exact in decimal */
    }
}

/* Numbers whose 17-digit form ends in a 5 (exact halves and near-halves), the carries of
 * 9.999..., powers of ten, the extremes. */
static void test_edges(void **state) {
    (void)state;
    static const double table[] = {0.5,
                                   2.5,
                                   0.125,
                                   1.0000000000000002,
                                   0.99999999999999989,
                                   9.9999999999999982,
                                   99999999999999.98,
                                   0.1,
                                   0.3,
                                   1.0 / 3,
                                   2.0 / 3,
                                   1e21,
                                   1e22,
                                   1e-5,
                                   1e-7,
                                   123456789012345678.0,
                                   5e-324,
                                   2.2250738585072014e-308,
                                   1.7976931348623157e308,
                                   0.30000000000000004,
                                   4.35,
                                   8.125,
                                   1e15 + 0.5,
                                   9007199254740993.0};
    for (size_t i = 0; i < sizeof table / sizeof *table; i++) {
        same(table[i]);
        same(-table[i]);
        same(nextafter(table[i], 0));
        same(nextafter(table[i], INFINITY));
    }
    for (int k = -320; k <= 308; k++) {
        double p = pow(10, k);
        same(p);
        same(nextafter(p, 0));
        same(nextafter(p, INFINITY));
    }
    for (int k = 1; k < 60; k++) /* halves: ...5 exactly, at every scale */
        same(ldexp(1, -k) * 3);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_single_precision),
        cmocka_unit_test(test_any_double),
        cmocka_unit_test(test_edges),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
