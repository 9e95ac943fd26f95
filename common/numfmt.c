/* numfmt.c - numbers as offc writes them: the shortest text that reads back to the same
 * double, in the NPSOFF text's form and in printf's %g form (npsoff.h). */
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "npsoff/npsoff.h"

/* From a "%.*e" rendering "-d.ddde-07", the plain decimal with the same digits. */
static size_t plain_from_exp(const char *e, char *out, size_t n) {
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
static size_t compact_exp(const char *e, char *out, size_t n) {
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

/* printf's "%.*e" of v at n significant digits (1 to 17) into out, made from d17, v's own
 * "%.16e" (17 digits): d17 rounded to n digits is v rounded to n digits unless the digits it
 * drops are a 5 and zeros (then v's exact value may lie on either side of the halfway
 * point), and then printf is asked.  One conversion of v then serves every digit count the
 * search tries instead of one each (docs/interop.md, "Speed"). */
static void exp_digits(double v, const char *d17, int n, char out[48]) {
    const char *p = d17;
    bool neg = *p == '-';
    if (neg) p++;
    char dig[17];
    int nd = 0;
    for (; *p && *p != 'e'; p++)
        if (*p != '.') dig[nd++] = *p;
    long x = 0;
    if (*p == 'e') {
        bool xneg = p[1] == '-';
        for (const char *q = p + 2; *q >= '0' && *q <= '9'; q++)
            x = 10 * x + (*q - '0');
        if (xneg) x = -x;
    }
    if (nd != 17 || n < 1 || n > 17) {
        snprintf(out, 48, "%.*e", n - 1, v);
        return;
    }
    if (n < 17) {
        bool half = dig[n] == '5';
        for (int i = n + 1; half && i < 17; i++)
            half = dig[i] == '0';
        if (half) {
            snprintf(out, 48, "%.*e", n - 1, v);
            return;
        }
        if (dig[n] >= '5') {
            int i = n - 1;
            while (i >= 0 && dig[i] == '9')
                dig[i--] = '0';
            if (i >= 0) {
                dig[i]++;
            } else { /* 9.99 -> 10.0: one more power of ten */
                dig[0] = '1';
                x++;
            }
        }
    }
    size_t o = 0;
    if (neg) out[o++] = '-';
    out[o++] = dig[0];
    if (n > 1) out[o++] = '.';
    for (int i = 1; i < n; i++)
        out[o++] = dig[i];
    long ax = x < 0 ? -x : x;
    out[o++] = 'e';
    out[o++] = x < 0 ? '-' : '+';
    if (ax >= 100) out[o++] = (char)('0' + ax / 100);
    out[o++] = (char)('0' + ax / 10 % 10);
    out[o++] = (char)('0' + ax % 10);
    out[o] = '\0';
}

#if defined(__SIZEOF_INT128__)
__extension__ typedef unsigned __int128 u128;

static const uint64_t pow10_u64[20] = {1ull,
                                       10ull,
                                       100ull,
                                       1000ull,
                                       10000ull,
                                       100000ull,
                                       1000000ull,
                                       10000000ull,
                                       100000000ull,
                                       1000000000ull,
                                       10000000000ull,
                                       100000000000ull,
                                       1000000000000ull,
                                       10000000000000ull,
                                       100000000000000ull,
                                       1000000000000000ull,
                                       10000000000000000ull,
                                       100000000000000000ull,
                                       1000000000000000000ull,
                                       10000000000000000000ull};

/* v's "%.16e" (17 significant digits, correctly rounded, ties to even as glibc's printf) by
 * exact integer arithmetic when v = m 2^e fits it: v = N / D with N and D below 2^127, and
 * v 10^(16-x) = N 10^(16-x) / D, or N / (D 10^(x-16)), too.  That covers every coordinate a
 * model holds (magnitudes from about 1e-14 to 1e21 for single precision) at a fraction of
 * printf's cost; false for the rest, which printf does. */
static bool exact_e17(double v, char out[48]) {
    int e2;
    double f = frexp(fabs(v), &e2); /* |v| = f 2^e2, f in [0.5, 1) */
    uint64_t m = (uint64_t)ldexp(f, 53);
    int e = e2 - 53;
    while (m && !(m & 1)) {
        m >>= 1;
        e++;
    }
    int mbits = 0;
    for (uint64_t t = m; t; t >>= 1)
        mbits++;
    u128 n, d;
    int nbits, dbits;
    if (e >= 0) {
        if (mbits + e > 126) return false;
        n = (u128)m << (unsigned)e, d = 1, nbits = mbits + e, dbits = 1;
    } else {
        if (-e > 126) return false;
        n = m, d = (u128)1 << (unsigned)-e, nbits = mbits, dbits = 1 - e;
    }
    int x = (int)floor(log10(fabs(v)));
    static const u128 ten16 = (u128)10000000000000000ull, ten17 = (u128)100000000000000000ull;
    for (int tries = 0; tries < 3; tries++) {
        int k = 16 - x;
        u128 num = n, den = d;
        /* 10^k has at most 3.33 k bits: refuse what could overflow */
        int kbits = (abs(k) * 3322 + 999) / 1000;
        if ((k >= 0 ? nbits : dbits) + kbits > 126) return false;
        u128 *scaled = k >= 0 ? &num : &den;
        for (int left = abs(k); left > 0; left -= 19)
            *scaled *= pow10_u64[left > 19 ? 19 : left];
        u128 q, r;
        if (k >= 0 && e < 0) { /* den is 2^-e: a shift */
            q = num >> (unsigned)-e;
            r = num & (den - 1);
        } else {
            q = num / den;
            r = num - q * den;
        }
        if (q < ten16) {
            x--;
            continue;
        }
        if (q >= ten17) {
            x++;
            continue;
        }
        u128 twice = r * 2; /* r < den < 2^127 */
        if (twice > den || (twice == den && (q & 1))) q++;
        if (q == ten17) {
            q = ten16;
            x++;
        }
        char dig[17];
        for (int i = 16; i >= 0; i--) {
            dig[i] = (char)('0' + (int)(q % 10));
            q /= 10;
        }
        size_t o = 0;
        if (v < 0) out[o++] = '-';
        out[o++] = dig[0];
        out[o++] = '.';
        memcpy(out + o, dig + 1, 16);
        o += 16;
        int ax = x < 0 ? -x : x;
        out[o++] = 'e';
        out[o++] = x < 0 ? '-' : '+';
        if (ax >= 100) out[o++] = (char)('0' + ax / 100);
        out[o++] = (char)('0' + ax / 10 % 10);
        out[o++] = (char)('0' + ax % 10);
        out[o] = '\0';
        return true;
    }
    return false;
}
#else
static bool exact_e17(double v, char out[48]) {
    (void)v, (void)out;
    return false;
}
#endif

size_t npsoff_format_number(double v, char buf[32]) {
    if (v == 0.0) return (size_t)snprintf(buf, 32, "%s", signbit(v) ? "-0" : "0");
    if (!isfinite(v)) return (size_t)snprintf(buf, 32, "%s", "0"); /* callers never pass these */
    /* The fewest significant digits that read back exactly.  Reading back is monotone in the
     * digit count (a correctly rounded longer decimal is never farther from v), so a binary
     * search over 1..17 needs five conversions where a scan needs up to seventeen. */
    char d17[48], e[48], t[48];
    if (!exact_e17(v, d17)) snprintf(d17, sizeof d17, "%.16e", v);
    int lo = 1, hi = 17;
    /* Most numbers a program computes or converts from single precision need 16 or 17
     * digits: try 15 first, and search below it only when 15 reads back (the same answer as
     * a search over 1..17, in two or three conversions instead of six for those). */
    exp_digits(v, d17, 15, e);
    if (strtod(e, NULL) == v) {
        hi = 15;
    } else {
        exp_digits(v, d17, 16, e);
        if (strtod(e, NULL) != v) memcpy(e, d17, sizeof e);
        lo = hi; /* e holds the answer */
    }
    while (lo < hi) { /* e holds the rendering at hi, which reads back */
        int mid = (lo + hi) / 2;
        exp_digits(v, d17, mid, t);
        if (strtod(t, NULL) == v) {
            hi = mid;
            memcpy(e, t, sizeof e);
        } else {
            lo = mid + 1;
        }
    }
    char plain[32], expo[32];
    size_t np = plain_from_exp(e, plain, sizeof plain);
    size_t ne = compact_exp(e, expo, sizeof expo);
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

/* The first of %.15g, %.16g and %.17g that reads back as v: the fewest digits from 15, so
 * a number a person wrote prints as written (0.1, not 0.10000000000000001). */
size_t npsoff_format_number_g(double v, char buf[32]) {
    int n = 0;
    for (int digits = 15; digits <= 17; digits++) {
        n = snprintf(buf, 32, "%.*g", digits, v);
        if (strtod(buf, NULL) == v) break;
    }
    return n > 0 ? (size_t)n : 0;
}
