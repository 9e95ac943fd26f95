/* normal.c - the format's polygon normal and the stored forms of the others (normal.h).  Every
 * line here is part of the file format: changing an operation or its order changes which
 * normals files store. */
#include "normal.h"

#include <float.h>
#include <math.h>
#include <string.h>

/* The results must not depend on the compiler: no fused multiply-add, no wider intermediates.
 * GCC contracts only when asked to outside ISO mode (the Makefile also passes
 * -ffp-contract=off); clang honours the standard pragma. */
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#endif
#if !defined(FLT_EVAL_METHOD) || FLT_EVAL_METHOD != 0
#error "normal.c needs binary64 arithmetic without excess precision (FLT_EVAL_METHOD 0, e.g. SSE2)"
#endif

/* The normalisation both variants end in: the zero normal unless the length is finite and
 * positive (a NaN or infinite sum, or squares that overflow, give no direction). */
static void normalise(double sx, double sy, double sz, double out[3]) {
    double len = sqrt(sx * sx + sy * sy + sz * sz);
    if (len > 0 && len <= DBL_MAX) {
        out[0] = sx / len;
        out[1] = sy / len;
        out[2] = sz / len;
    } else {
        out[0] = out[1] = out[2] = 0.0;
    }
}

void common_newell_normal(const double (*verts)[3], const uint32_t *corners, uint32_t count, double out[3]) {
    double sx = 0.0, sy = 0.0, sz = 0.0;
    for (uint32_t i = 0; i < count; i++) {
        const double *p = verts[corners[i]];
        const double *q = verts[corners[i + 1 == count ? 0 : i + 1]];
        sx = sx + (p[1] - q[1]) * (p[2] + q[2]);
        sy = sy + (p[2] - q[2]) * (p[0] + q[0]);
        sz = sz + (p[0] - q[0]) * (p[1] + q[1]);
    }
    normalise(sx, sy, sz, out);
}

void common_newell_normal_f32(const float (*verts)[3], const uint32_t *corners, uint32_t count,
                              double out[3]) {
    double sx = 0.0, sy = 0.0, sz = 0.0;
    for (uint32_t i = 0; i < count; i++) {
        const float *pf = verts[corners[i]];
        const float *qf = verts[corners[i + 1 == count ? 0 : i + 1]];
        double p[3] = {pf[0], pf[1], pf[2]}, q[3] = {qf[0], qf[1], qf[2]};
        sx = sx + (p[1] - q[1]) * (p[2] + q[2]);
        sy = sy + (p[2] - q[2]) * (p[0] + q[0]);
        sz = sz + (p[0] - q[0]) * (p[1] + q[1]);
    }
    normalise(sx, sy, sz, out);
}

/* ---- the packed form ---- */

static int64_t bits_of(double x) {
    int64_t b;
    memcpy(&b, &x, sizeof b);
    return b;
}

static double of_bits(int64_t b) {
    double x;
    memcpy(&x, &b, sizeof x);
    return x;
}

/* sqrt(1 - a^2 - b^2), or +0 where that is not positive; never NaN for finite a and b. */
static double third(double a, double b) {
    double t = (1.0 - a * a) - b * b;
    return t > 0 ? sqrt(t) : 0.0;
}

void common_normal_unpack(const double ab[2], uint8_t code, double out[3]) {
    unsigned k = code & 3u;
    if (k > 2) k = 2; /* never in a validated file: the loader rejects k = 3 */
    int d = (int)(code >> 3);
    if (d >= 16) d -= 32;
    /* c0 >= 0, so its bits are a non-negative integer below 2^62: adding d cannot overflow;
     * a result below zero (possible only in a file the writer did not make) is +0. */
    int64_t bits = bits_of(third(ab[0], ab[1])) + d;
    double c = of_bits(bits < 0 ? 0 : bits);
    out[k] = (code & 4u) ? -c : c;
    out[(k + 1) % 3] = ab[0];
    out[(k + 2) % 3] = ab[1];
}

bool common_normal_pack(const double n[3], double ab[2], uint8_t *code) {
    if (!isfinite(n[0]) || !isfinite(n[1]) || !isfinite(n[2])) return false;
    unsigned k = 0;
    for (unsigned j = 1; j < 3; j++)
        if (fabs(n[j]) > fabs(n[k])) k = j;
    double a = n[(k + 1) % 3], b = n[(k + 2) % 3];
    int64_t d = bits_of(fabs(n[k])) - bits_of(third(a, b));
    if (d < -16 || d > 15) return false;
    ab[0] = a;
    ab[1] = b;
    *code = (uint8_t)(k | (signbit(n[k]) ? 4u : 0u) | ((unsigned)(d & 31) << 3));
    /* The construction is exact; checking costs one square root and keeps it honest. */
    double back[3];
    common_normal_unpack(ab, *code, back);
    return memcmp(back, n, sizeof back) == 0;
}

/* ---- octahedral ---- */

void common_oct_decode(int qu, int qv, double out[3]) {
    if (qu == -32768 && qv == -32768) {
        out[0] = out[1] = out[2] = 0.0;
        return;
    }
    double u = qu / 32767.0, v = qv / 32767.0;
    double z = 1.0 - fabs(u) - fabs(v);
    if (z < 0) {
        double fu = (1.0 - fabs(v)) * (u >= 0 ? 1.0 : -1.0), fv = (1.0 - fabs(u)) * (v >= 0 ? 1.0 : -1.0);
        u = fu;
        v = fv;
    }
    double len = sqrt(u * u + v * v + z * z);
    out[0] = u / len;
    out[1] = v / len;
    out[2] = z / len;
}
