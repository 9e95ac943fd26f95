/* dr.c - dead reckoning (IEEE 1278.1-2012 Annex E): the nine algorithms in closed form, the
 * orientation difference the thresholds are measured by, and the heartbeats of Table 25. */
#include <math.h>
#include <string.h>

#include "dis_internal.h"
#include "npsoff/defaults.h"

static const char *const dr_names[NPSOFF_DIS_DR_COUNT] = {"other", "static", "fpw", "rpw", "rvw",
                                                          "fvw",   "fpb",    "rpb", "rvb", "fvb"};

const char *npsoff_dis_dr_name(npsoff_dis_dr a) {
    return (unsigned)a < NPSOFF_DIS_DR_COUNT ? dr_names[a] : "other";
}

npsoff_status npsoff_dis_dr_parse(const char *name, npsoff_dis_dr *out) {
    if (!name || !out) return NPSOFF_ERR_ARGUMENT;
    for (int k = 0; k < NPSOFF_DIS_DR_COUNT; k++)
        if (strcmp(name, dr_names[k]) == 0) {
            *out = (npsoff_dis_dr)k;
            return NPSOFF_OK;
        }
    return NPSOFF_ERR_NOT_FOUND;
}

/* ---- the matrices of Annex E ----
 * With w = |omega|, Omega its skew matrix and T the time since the PDU:
 *   DR = exp(Omega T) = I + sin(wT)/w Omega + (1 - cos(wT))/w^2 Omega^2   (the body's turn)
 *   R1 = int_0^T exp(Omega t) dt       = T I + (1 - cos)/w^2 Omega + (wT - sin)/w^3 Omega^2
 *   R2 = int_0^T t exp(Omega t) dt     = T^2/2 I + (sin - wT cos)/w^3 Omega
 *                                        + (w^2 T^2/2 - wT sin - cos + 1)/w^4 Omega^2
 * (the standard writes them with omega omega^T = Omega^2 + w^2 I; its DR matrix is the
 * transpose, world to body).  Below wT = 1e-4 the series are used: the closed forms would
 * subtract nearly equal numbers. */

static void skew(const double w[3], double m[9]) {
    m[0] = 0, m[1] = -w[2], m[2] = w[1];
    m[3] = w[2], m[4] = 0, m[5] = -w[0];
    m[6] = -w[1], m[7] = w[0], m[8] = 0;
}

/* c0 I + c1 Omega + c2 Omega^2 */
static void poly(const double om[9], const double om2[9], double c0, double c1, double c2, double out[9]) {
    for (int k = 0; k < 9; k++)
        out[k] = c1 * om[k] + c2 * om2[k] + ((k % 4 == 0) ? c0 : 0);
}

typedef struct dr_mats {
    double turn[9], r1[9], r2[9];
} dr_mats;

static void mats(const double omega[3], double T, dr_mats *m) {
    double om[9], om2[9];
    skew(omega, om);
    dis_mat_mul(om, om, om2);
    double w = dis_norm(omega), x = w * T;
    if (fabs(x) < 1e-4) {
        double T2 = T * T, T3 = T2 * T, T4 = T3 * T;
        poly(om, om2, 1, T, T2 / 2, m->turn);
        poly(om, om2, T, T2 / 2, T3 / 6, m->r1);
        poly(om, om2, T2 / 2, T3 / 3, T4 / 8, m->r2);
        return;
    }
    double s = sin(x), c = cos(x), w2 = w * w, w3 = w2 * w, w4 = w2 * w2;
    poly(om, om2, 1, s / w, (1 - c) / w2, m->turn);
    poly(om, om2, T, (1 - c) / w2, (x - s) / w3, m->r1);
    poly(om, om2, T * T / 2, (s - x * c) / w3, (x * x / 2 - x * s - c + 1) / w4, m->r2);
}

void npsoff_dis_dr_extrapolate(npsoff_dis_dr a, const npsoff_dis_motion *m, double dt,
                               npsoff_dis_motion *out) {
    npsoff_dis_motion r = *m;
    bool rotating =
        a == NPSOFF_DIS_DR_RPW || a == NPSOFF_DIS_DR_RVW || a == NPSOFF_DIS_DR_RPB || a == NPSOFF_DIS_DR_RVB;
    bool body = a >= NPSOFF_DIS_DR_FPB && a <= NPSOFF_DIS_DR_FVB;
    bool second =
        a == NPSOFF_DIS_DR_RVW || a == NPSOFF_DIS_DR_FVW || a == NPSOFF_DIS_DR_RVB || a == NPSOFF_DIS_DR_FVB;
    if (a == NPSOFF_DIS_DR_STATIC) {
        memset(r.velocity, 0, sizeof r.velocity);
        memset(r.acceleration, 0, sizeof r.acceleration);
        memset(r.angular_velocity, 0, sizeof r.angular_velocity);
        *out = r;
        return;
    }
    dr_mats mt;
    if (rotating || body) mats(m->angular_velocity, dt, &mt);
    if (!body) {
        double h = second ? dt * dt / 2 : 0;
        for (int k = 0; k < 3; k++) {
            r.position[k] = m->position[k] + m->velocity[k] * dt + m->acceleration[k] * h;
            r.velocity[k] = m->velocity[k] + (second ? m->acceleration[k] * dt : 0);
        }
    } else {
        /* The body velocity is the PDU's geocentric velocity in body axes; the acceleration is
         * the PDU's, already in body axes. */
        double vb[3], d1[3], d2[3] = {0, 0, 0}, sum[3], vt[3], turned[3];
        dis_mat_tvec(m->orientation, m->velocity, vb);
        dis_mat_vec(mt.r1, vb, d1);
        if (second) dis_mat_vec(mt.r2, m->acceleration, d2);
        for (int k = 0; k < 3; k++)
            sum[k] = d1[k] + d2[k];
        dis_mat_vec(m->orientation, sum, sum);
        for (int k = 0; k < 3; k++) {
            r.position[k] = m->position[k] + sum[k];
            vt[k] = vb[k] + (second ? m->acceleration[k] * dt : 0);
        }
        /* Its velocity now: the body velocity, turned as the body has turned since. */
        dis_mat_vec(mt.turn, vt, turned);
        dis_mat_vec(m->orientation, turned, r.velocity);
    }
    if (rotating) dis_mat_mul(m->orientation, mt.turn, r.orientation);
    *out = r;
}

void npsoff_dis_motion_from_pdu(const npsoff_dis_entity_state *es, npsoff_dis_motion *out) {
    double e[3];
    for (int k = 0; k < 3; k++) {
        out->position[k] = es->location[k];
        out->velocity[k] = es->velocity[k];
        out->acceleration[k] = es->dr_acceleration[k];
        out->angular_velocity[k] = es->dr_angular_velocity[k];
        e[k] = es->orientation[k];
    }
    npsoff_dis_euler_to_matrix(e, out->orientation);
}

double npsoff_dis_rotation_angle(const double a[9], const double b[9]) {
    double d[9];
    dis_mat_tmul(a, b, d);
    /* atan2 of the sine (from the skew part) and the cosine (from the trace): accurate at 0
     * and at pi alike, where acos of the trace alone loses half the digits. */
    double s = 0.5 * sqrt((d[7] - d[5]) * (d[7] - d[5]) + (d[2] - d[6]) * (d[2] - d[6]) +
                          (d[3] - d[1]) * (d[3] - d[1]));
    double c = 0.5 * (d[0] + d[4] + d[8] - 1);
    return atan2(s, c);
}

/* ---- thresholds and heartbeats ---- */

npsoff_dis_timing npsoff_dis_default_timing(void) {
    npsoff_dis_timing t;
    t.position_threshold = npsoff_default.dis_position_threshold;
    t.orientation_threshold = npsoff_default.dis_orientation_threshold * (3.14159265358979323846 / 180);
    t.heartbeat = 0;
    t.timeout_multiplier = npsoff_default.dis_timeout_multiplier;
    return t;
}

/* 1278.1-2012 Table 25 gives a heartbeat for each entity kind (HBT_ESPDU_KIND_*) and, for
 * platforms, each domain (HBT_ESPDU_PLATFORM_*); every one of them defaults to 5 s
 * (npsoff_default.dis_heartbeat).  The table stays here so an exercise agreement that changes
 * one changes one line (docs/dis.md, "Heartbeats"). */
static const struct {
    int kind, domain; /* -1: any */
    double scale;     /* of npsoff_default.dis_heartbeat */
} heartbeats[] = {
    {1, 1, 1},  /* HBT_ESPDU_PLATFORM_LAND */
    {1, 2, 1},  /* HBT_ESPDU_PLATFORM_AIR */
    {1, 3, 1},  /* HBT_ESPDU_PLATFORM_SURFACE */
    {1, 4, 1},  /* HBT_ESPDU_PLATFORM_SUBSURFACE */
    {1, 5, 1},  /* HBT_ESPDU_PLATFORM_SPACE */
    {2, -1, 1}, /* HBT_ESPDU_KIND_MUNITION */
    {3, -1, 1}, /* HBT_ESPDU_KIND_LIFE_FORM */
    {4, -1, 1}, /* HBT_ESPDU_KIND_ENVIRONMENTAL */
    {5, -1, 1}, /* HBT_ESPDU_KIND_CULTURAL_FEATURE */
    {6, -1, 1}, /* HBT_ESPDU_KIND_SUPPLY */
    {7, -1, 1}, /* HBT_ESPDU_KIND_RADIO */
    {8, -1, 1}, /* HBT_ESPDU_KIND_EXPENDABLE */
    {9, -1, 1}, /* HBT_ESPDU_KIND_SENSOR_EMITTER */
};

double npsoff_dis_heartbeat(const npsoff_dis_entity_type *type) {
    double base = npsoff_default.dis_heartbeat;
    if (!type) return base;
    for (size_t i = 0; i < sizeof heartbeats / sizeof heartbeats[0]; i++)
        if (heartbeats[i].kind == type->kind &&
            (heartbeats[i].domain < 0 || heartbeats[i].domain == type->domain))
            return base * heartbeats[i].scale;
    return base;
}
