/* geo.c - the frames of docs/dis.md: the runtime's world (a local tangent plane at a geodetic
 * origin: X north, Y up, Z east) to and from DIS's geocentric WGS-84 frame and its Euler angles.
 * PROJ converts geodetic coordinates to and from geocentric ones (+proj=cart); the world frame
 * is a rigid transform of the geocentric frame, the one PROJ's topocentric conversion applies
 * (IOGP 373-7-2, EPSG method 9837), so positions, vectors and orientations go through one
 * rotation and one translation. */
#include <dlfcn.h>
#include <math.h>
#include <proj.h>
#include <pthread.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dis_internal.h"
#include "npsoff/npsoff.h"

struct npsoff_dis_frame {
    npsoff_dis_geodetic origin;
    double origin_ecef[3];
    double r[9]; /* world to geocentric: columns north, up, east */
    PJ_CONTEXT *ctx;
    PJ *cart; /* geodetic (radians) <-> geocentric on WGS-84 */
};

static const double PI = 3.14159265358979323846;

/* ---- PROJ, loaded when the first frame is made ----
 * Not when the program starts: PROJ brings two dozen libraries of its own (curl, TLS, SQLite,
 * TIFF, Kerberos, LDAP...), and the dynamic loader's work on them was most of the start-up of
 * a program linked with it (offc mover's address printed 0.09 s after its start; docs/dis.md,
 * "PROJ").  NPSOFF_PROJ_SONAME is the shared library's name as the build found it. */
#ifndef NPSOFF_PROJ_SONAME
#define NPSOFF_PROJ_SONAME "libproj.so"
#endif

static struct {
    __typeof__(proj_context_create) *context_create;
    __typeof__(proj_context_destroy) *context_destroy;
    __typeof__(proj_context_errno) *context_errno;
    __typeof__(proj_context_errno_string) *context_errno_string;
    __typeof__(proj_log_level) *log_level;
    __typeof__(proj_create) *create;
    __typeof__(proj_destroy) *destroy;
    __typeof__(proj_coord) *coord;
    __typeof__(proj_trans) *trans;
    __typeof__(proj_torad) *torad;
    __typeof__(proj_todeg) *todeg;
} pj;
static pthread_once_t pj_once = PTHREAD_ONCE_INIT;
static bool pj_loaded;
static char pj_why[512];

#define PJ_FN(name)                                                                                          \
    { "proj_" #name, offsetof(__typeof__(pj), name) }

static void pj_load(void) {
    void *h = dlopen(NPSOFF_PROJ_SONAME, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        const char *e = dlerror();
        snprintf(pj_why, sizeof pj_why, "PROJ (%s) could not be loaded: %s", NPSOFF_PROJ_SONAME, e ? e : "?");
        return;
    }
    static const struct {
        const char *name;
        size_t offset;
    } fns[] = {
        PJ_FN(context_create), PJ_FN(context_destroy), PJ_FN(context_errno), PJ_FN(context_errno_string),
        PJ_FN(log_level),      PJ_FN(create),          PJ_FN(destroy),       PJ_FN(coord),
        PJ_FN(trans),          PJ_FN(torad),           PJ_FN(todeg)};
    for (size_t i = 0; i < sizeof fns / sizeof fns[0]; i++) {
        void *p = dlsym(h, fns[i].name);
        if (!p) {
            snprintf(pj_why, sizeof pj_why, "PROJ (%s) has no %s", NPSOFF_PROJ_SONAME, fns[i].name);
            dlclose(h);
            return;
        }
        /* POSIX: a function's address from dlsym is stored as the pointer it is. */
        memcpy((char *)&pj + fns[i].offset, &p, sizeof p);
    }
    pj_loaded = true; /* the handle is kept: frames use it until the program ends */
}

static void copy_msg(char *msg, size_t cap, const char *text) {
    if (msg && cap) snprintf(msg, cap, "%s", text);
}

npsoff_status npsoff_dis_frame_create(const npsoff_dis_geodetic *origin, npsoff_dis_frame **out, char *msg,
                                      size_t cap) {
    if (!out) return NPSOFF_ERR_ARGUMENT;
    *out = NULL;
    if (!origin || !isfinite(origin->latitude) || !isfinite(origin->longitude) ||
        !isfinite(origin->altitude) || fabs(origin->latitude) > 90 || origin->longitude < -180 ||
        origin->longitude > 360) {
        copy_msg(msg, cap,
                 "the origin needs a latitude in [-90, 90], a longitude in [-180, 360] degrees and a "
                 "finite altitude");
        return NPSOFF_ERR_ARGUMENT;
    }
    pthread_once(&pj_once, pj_load);
    if (!pj_loaded) {
        copy_msg(msg, cap, pj_why);
        return NPSOFF_ERR_IO;
    }
    npsoff_dis_frame *f = calloc(1, sizeof *f);
    if (!f) return NPSOFF_ERR_NOMEM;
    f->origin = *origin;
    f->ctx = pj.context_create();
    if (f->ctx) {
        /* PROJ prints its errors to stderr unless told otherwise; a library must not. */
        pj.log_level(f->ctx, PJ_LOG_NONE);
        f->cart = pj.create(f->ctx, "+proj=cart +ellps=WGS84");
    }
    if (!f->cart) {
        copy_msg(msg, cap,
                 f->ctx ? pj.context_errno_string(f->ctx, pj.context_errno(f->ctx))
                        : "PROJ could not make a context");
        npsoff_dis_frame_destroy(f);
        return NPSOFF_ERR_IO;
    }
    npsoff_status st = npsoff_dis_geodetic_to_geocentric(f, origin, f->origin_ecef);
    if (st != NPSOFF_OK) {
        copy_msg(msg, cap, "PROJ could not convert the origin to geocentric coordinates");
        npsoff_dis_frame_destroy(f);
        return NPSOFF_ERR_IO;
    }
    double phi = origin->latitude * (PI / 180), lam = origin->longitude * (PI / 180);
    double sp = sin(phi), cp = cos(phi), sl = sin(lam), cl = cos(lam);
    /* The geocentric directions of the local north, up and east at the origin (the normal of
     * the ellipsoid: geodetic latitude), as columns. */
    double north[3] = {-sp * cl, -sp * sl, cp}, up[3] = {cp * cl, cp * sl, sp}, east[3] = {-sl, cl, 0};
    for (int i = 0; i < 3; i++) {
        f->r[3 * i] = north[i];
        f->r[3 * i + 1] = up[i];
        f->r[3 * i + 2] = east[i];
    }
    *out = f;
    return NPSOFF_OK;
}

void npsoff_dis_frame_destroy(npsoff_dis_frame *f) {
    if (!f) return;
    if (f->cart) pj.destroy(f->cart);
    if (f->ctx) pj.context_destroy(f->ctx);
    free(f);
}

npsoff_dis_geodetic npsoff_dis_frame_origin(const npsoff_dis_frame *f) { return f->origin; }

void npsoff_dis_world_to_geocentric(const npsoff_dis_frame *f, const double world[3], double ecef[3]) {
    double v[3];
    dis_mat_vec(f->r, world, v);
    for (int k = 0; k < 3; k++)
        ecef[k] = f->origin_ecef[k] + v[k];
}

void npsoff_dis_geocentric_to_world(const npsoff_dis_frame *f, const double ecef[3], double world[3]) {
    double d[3] = {ecef[0] - f->origin_ecef[0], ecef[1] - f->origin_ecef[1], ecef[2] - f->origin_ecef[2]};
    dis_mat_tvec(f->r, d, world);
}

void npsoff_dis_world_vector_to_geocentric(const npsoff_dis_frame *f, const double world[3], double ecef[3]) {
    dis_mat_vec(f->r, world, ecef);
}

void npsoff_dis_geocentric_vector_to_world(const npsoff_dis_frame *f, const double ecef[3], double world[3]) {
    dis_mat_tvec(f->r, ecef, world);
}

/* ---- orientations ---- */

/* The object frame in DIS body axes: body = B object, B = rows (1 0 0), (0 0 1), (0 -1 0). */
static const double B[9] = {1, 0, 0, 0, 0, 1, 0, -1, 0};

void npsoff_dis_object_to_body(const double o[3], double b[3]) {
    double t[3] = {o[0], o[2], -o[1]};
    memcpy(b, t, sizeof t);
}

void npsoff_dis_body_to_object(const double b[3], double o[3]) {
    double t[3] = {b[0], -b[2], b[1]};
    memcpy(o, t, sizeof t);
}

/* The rotation of a unit quaternion (w, x, y, z), row-major. */
static void quat_matrix(const double q[4], double m[9]) {
    double w = q[0], x = q[1], y = q[2], z = q[3];
    double n = w * w + x * x + y * y + z * z, s = n > 0 ? 2 / n : 0;
    m[0] = 1 - s * (y * y + z * z), m[1] = s * (x * y - w * z), m[2] = s * (x * z + w * y);
    m[3] = s * (x * y + w * z), m[4] = 1 - s * (x * x + z * z), m[5] = s * (y * z - w * x);
    m[6] = s * (x * z - w * y), m[7] = s * (y * z + w * x), m[8] = 1 - s * (x * x + y * y);
}

/* Shepperd's method: the largest of the four squares first, so no division is by a small
 * number; w >= 0. */
static void matrix_quat(const double m[9], double q[4]) {
    double t = m[0] + m[4] + m[8], w, x, y, z;
    if (t > 0) {
        double s = 2 * sqrt(1 + t);
        w = s / 4, x = (m[7] - m[5]) / s, y = (m[2] - m[6]) / s, z = (m[3] - m[1]) / s;
    } else if (m[0] >= m[4] && m[0] >= m[8]) {
        double s = 2 * sqrt(1 + m[0] - m[4] - m[8]);
        w = (m[7] - m[5]) / s, x = s / 4, y = (m[1] + m[3]) / s, z = (m[2] + m[6]) / s;
    } else if (m[4] >= m[8]) {
        double s = 2 * sqrt(1 + m[4] - m[0] - m[8]);
        w = (m[2] - m[6]) / s, x = (m[1] + m[3]) / s, y = s / 4, z = (m[5] + m[7]) / s;
    } else {
        double s = 2 * sqrt(1 + m[8] - m[0] - m[4]);
        w = (m[3] - m[1]) / s, x = (m[2] + m[6]) / s, y = (m[5] + m[7]) / s, z = s / 4;
    }
    double n = sqrt(w * w + x * x + y * y + z * z), sign = w < 0 ? -1 : 1;
    q[0] = sign * w / n, q[1] = sign * x / n, q[2] = sign * y / n, q[3] = sign * z / n;
}

void npsoff_dis_quat_to_geocentric(const npsoff_dis_frame *f, const double q[4], double r[9]) {
    double ow[9], bt[9];
    quat_matrix(q, ow);
    /* R_body->ecef = R_world->ecef R_object->world B^T */
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            bt[3 * i + j] = B[3 * j + i];
    dis_mat_mul(ow, bt, ow);
    dis_mat_mul(f->r, ow, r);
}

void npsoff_dis_geocentric_to_quat(const npsoff_dis_frame *f, const double r[9], double q[4]) {
    double ow[9];
    /* R_object->world = R_world->ecef^T R_body->ecef B */
    dis_mat_tmul(f->r, r, ow);
    dis_mat_mul(ow, B, ow);
    matrix_quat(ow, q);
}

void npsoff_dis_euler_to_matrix(const double e[3], double r[9]) {
    double cs = cos(e[0]), ss = sin(e[0]), ct = cos(e[1]), st = sin(e[1]), cf = cos(e[2]), sf = sin(e[2]);
    r[0] = cs * ct, r[1] = cs * st * sf - ss * cf, r[2] = cs * st * cf + ss * sf;
    r[3] = ss * ct, r[4] = ss * st * sf + cs * cf, r[5] = ss * st * cf - cs * sf;
    r[6] = -st, r[7] = ct * sf, r[8] = ct * cf;
}

void npsoff_dis_matrix_to_euler(const double r[9], double e[3]) {
    double c = sqrt(r[0] * r[0] + r[3] * r[3]);
    e[1] = atan2(-r[6], c);
    if (c < 1e-12) {
        /* Gimbal lock: only psi - phi (theta = +90 degrees) or psi + phi (-90) is defined;
         * phi is taken as 0 and psi carries it. */
        e[0] = atan2(-r[1], r[4]);
        e[2] = 0;
    } else {
        e[0] = atan2(r[3], r[0]);
        e[2] = atan2(r[7], r[8]);
    }
    for (int k = 0; k < 3; k++)
        if (e[k] == -PI) e[k] = PI; /* (-pi, pi] */
}

/* ---- geodetic coordinates, by PROJ ---- */

npsoff_status npsoff_dis_geodetic_to_geocentric(const npsoff_dis_frame *f, const npsoff_dis_geodetic *g,
                                                double ecef[3]) {
    if (!f || !g || !isfinite(g->latitude) || !isfinite(g->longitude) || !isfinite(g->altitude) ||
        fabs(g->latitude) > 90)
        return NPSOFF_ERR_ARGUMENT;
    PJ_COORD c = pj.coord(pj.torad(g->longitude), pj.torad(g->latitude), g->altitude, 0);
    PJ_COORD x = pj.trans(f->cart, PJ_FWD, c);
    if (!isfinite(x.xyz.x) || !isfinite(x.xyz.y) || !isfinite(x.xyz.z)) return NPSOFF_ERR_ARGUMENT;
    ecef[0] = x.xyz.x, ecef[1] = x.xyz.y, ecef[2] = x.xyz.z;
    return NPSOFF_OK;
}

npsoff_status npsoff_dis_geocentric_to_geodetic(const npsoff_dis_frame *f, const double ecef[3],
                                                npsoff_dis_geodetic *g) {
    if (!f || !ecef || !g || !dis_finite3(ecef)) return NPSOFF_ERR_ARGUMENT;
    PJ_COORD c = pj.coord(ecef[0], ecef[1], ecef[2], 0);
    PJ_COORD x = pj.trans(f->cart, PJ_INV, c);
    if (!isfinite(x.lpz.lam) || !isfinite(x.lpz.phi) || !isfinite(x.lpz.z)) return NPSOFF_ERR_ARGUMENT;
    g->longitude = pj.todeg(x.lpz.lam);
    g->latitude = pj.todeg(x.lpz.phi);
    g->altitude = x.lpz.z;
    return NPSOFF_OK;
}

void npsoff_dis_heading_pitch_roll(const npsoff_dis_frame *f, const double ecef[3], const double r[9],
                                   double hpr[3]) {
    npsoff_dis_geodetic g;
    if (npsoff_dis_geocentric_to_geodetic(f, ecef, &g) != NPSOFF_OK) g = f->origin;
    double phi = g.latitude * (PI / 180), lam = g.longitude * (PI / 180);
    double sp = sin(phi), cp = cos(phi), sl = sin(lam), cl = cos(lam);
    /* Columns: north, east, down at the point. */
    double ned[9] = {-sp * cl, -sl, -cp * cl, -sp * sl, cl, -cp * sl, cp, 0, -sp};
    double local[9], e[3];
    dis_mat_tmul(ned, r, local);
    npsoff_dis_matrix_to_euler(local, e);
    hpr[0] = e[0] < 0 ? e[0] + 2 * PI : e[0]; /* a heading reads 0 to 360 degrees */
    hpr[1] = e[1];
    hpr[2] = e[2];
}
