/* dis_internal.h - what the DIS library's files share: big-endian reads and writes, and small
 * matrix helpers.  Nothing here is public. */
#ifndef OFFC_DIS_INTERNAL_H
#define OFFC_DIS_INTERNAL_H

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "npsoff/dis.h"

/* ---- big-endian fields, read and written through memcpy (no alignment is assumed) ---- */

static inline uint16_t dis_get16(const uint8_t *p) { return (uint16_t)((unsigned)p[0] << 8 | p[1]); }
static inline uint32_t dis_get32(const uint8_t *p) {
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}
static inline uint64_t dis_get64(const uint8_t *p) { return (uint64_t)dis_get32(p) << 32 | dis_get32(p + 4); }
static inline float dis_getf(const uint8_t *p) {
    uint32_t u = dis_get32(p);
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}
static inline double dis_getd(const uint8_t *p) {
    uint64_t u = dis_get64(p);
    double d;
    memcpy(&d, &u, sizeof d);
    return d;
}
static inline void dis_put16(uint8_t *p, uint16_t v) {
    p[0] = (uint8_t)(v >> 8);
    p[1] = (uint8_t)v;
}
static inline void dis_put32(uint8_t *p, uint32_t v) {
    p[0] = (uint8_t)(v >> 24);
    p[1] = (uint8_t)(v >> 16);
    p[2] = (uint8_t)(v >> 8);
    p[3] = (uint8_t)v;
}
static inline void dis_put64(uint8_t *p, uint64_t v) {
    dis_put32(p, (uint32_t)(v >> 32));
    dis_put32(p + 4, (uint32_t)v);
}
static inline void dis_putf(uint8_t *p, float f) {
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    dis_put32(p, u);
}
static inline void dis_putd(uint8_t *p, double d) {
    uint64_t u;
    memcpy(&u, &d, sizeof u);
    dis_put64(p, u);
}

/* ---- 3x3 matrices, row-major ---- */

static inline void dis_mat_mul(const double a[9], const double b[9], double out[9]) {
    double r[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            r[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
    memcpy(out, r, sizeof r);
}
/* out = a^T b */
static inline void dis_mat_tmul(const double a[9], const double b[9], double out[9]) {
    double r[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            r[3 * i + j] = a[i] * b[j] + a[3 + i] * b[3 + j] + a[6 + i] * b[6 + j];
    memcpy(out, r, sizeof r);
}
static inline void dis_mat_vec(const double m[9], const double v[3], double out[3]) {
    double r[3];
    for (int i = 0; i < 3; i++)
        r[i] = m[3 * i] * v[0] + m[3 * i + 1] * v[1] + m[3 * i + 2] * v[2];
    memcpy(out, r, sizeof r);
}
/* out = m^T v */
static inline void dis_mat_tvec(const double m[9], const double v[3], double out[3]) {
    double r[3];
    for (int i = 0; i < 3; i++)
        r[i] = m[i] * v[0] + m[3 + i] * v[1] + m[6 + i] * v[2];
    memcpy(out, r, sizeof r);
}
static inline double dis_dot(const double a[3], const double b[3]) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
static inline double dis_norm(const double a[3]) { return sqrt(dis_dot(a, a)); }
static inline int dis_finite3(const double v[3]) {
    return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
}

/* Entity IDs: 0 is NO_*, 65535 ALL_*; neither names one entity. */
static inline int dis_id_valid(npsoff_dis_entity_id id) {
    return id.site && id.application && id.entity && id.site != 0xFFFF && id.application != 0xFFFF &&
           id.entity != 0xFFFF;
}
static inline int dis_id_equal(npsoff_dis_entity_id a, npsoff_dis_entity_id b) {
    return a.site == b.site && a.application == b.application && a.entity == b.entity;
}

#endif
