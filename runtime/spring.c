/* spring.c - the exact solution of the damped spring m x'' + kd x' + ks x = 0 over one step
 * (spring.h).  With a = kd/2m (the decay) and w = sqrt(ks/m), the state after t is
 *   x = e^(-a t) [x0 C + (v0 + a x0) S],  v = e^(-a t) [v0 C - (w^2 x0 + a v0) S]
 * where C, S are cos(b t), sin(b t)/b with b = sqrt(w^2 - a^2) when underdamped, cosh(g t),
 * sinh(g t)/g with g = sqrt(a^2 - w^2) when overdamped, and 1, t when critical.  The forms
 * below are arranged so that no step overflows or cancels badly, however long or stiff. */
#include "spring.h"

#include <math.h>

static const double TWO_PI = 6.28318530717958647692;

spring_def spring_default_def(double mass) {
    double w = TWO_PI * SPRING_DEFAULT_HZ;
    spring_def d = {mass, mass * w * w, 2 * SPRING_DEFAULT_ZETA * mass * w};
    return d;
}

npsoff_status spring_modes_get(const spring_def *def, spring_modes *out) {
    if (!isfinite(def->mass) || !(def->mass > 0) || !isfinite(def->ks) || !(def->ks >= 0) ||
        !isfinite(def->kd) || !(def->kd >= 0))
        return NPSOFF_ERR_ARGUMENT;
    double w = sqrt(def->ks / def->mass), a = def->kd / (2 * def->mass);
    if (!isfinite(w) || !isfinite(a)) return NPSOFF_ERR_ARGUMENT;
    out->omega_n = w;
    out->decay = a;
    out->zeta = w > 0 ? a / w : (a > 0 ? INFINITY : 0);
    /* Defaults computed as 2 m w land within an ulp or two of critical: call them critical
     * (the underdamped form there differs from the critical one by (b t)^2 / 6 < 1e-13). */
    if (fabs(a - w) <= 4 * 2.220446049250313e-16 * w) {
        out->regime = SPRING_CRITICAL;
        out->omega_d = 0;
    } else if (a < w) {
        out->regime = SPRING_UNDERDAMPED;
        out->omega_d = sqrt((w - a) * (w + a));
    } else {
        out->regime = SPRING_OVERDAMPED;
        out->omega_d = 0;
    }
    return NPSOFF_OK;
}

npsoff_status spring_transition_get(const spring_def *def, double dt, spring_transition *out) {
    spring_modes md;
    npsoff_status st = spring_modes_get(def, &md);
    if (st != NPSOFF_OK) return st;
    if (!isfinite(dt) || dt < 0) return NPSOFF_ERR_ARGUMENT;
    const double a = md.decay, w2 = md.omega_n * md.omega_n, t = dt;
    switch (md.regime) {
    case SPRING_UNDERDAMPED: {
        double b = md.omega_d, e = exp(-a * t), c = cos(b * t), s = sin(b * t) / b;
        out->xx = e * (c + a * s);
        out->xv = e * s;
        out->vx = -e * w2 * s;
        out->vv = e * (c - a * s);
        break;
    }
    case SPRING_CRITICAL: {
        double e = exp(-a * t);
        out->xx = e * (1 + a * t);
        out->xv = e * t;
        out->vx = -e * a * a * t;
        out->vv = e * (1 - a * t);
        break;
    }
    case SPRING_OVERDAMPED: {
        /* The two rates a - g (slow; written w^2/(a + g) so it does not cancel) and a + g. */
        double g = sqrt((a - md.omega_n) * (a + md.omega_n)), slow = w2 / (a + g), fast = a + g;
        double e1 = exp(-slow * t), e2 = exp(-fast * t);
        if (2 * g * t < 1) {
            /* Near critical: e^(-a t) sinh(g t)/g = e2 expm1(2 g t) / 2g keeps its digits. */
            double S = g > 0 ? e2 * expm1(2 * g * t) / (2 * g) : e2 * t;
            double C = 0.5 * (e1 + e2);
            out->xx = C + a * S;
            out->xv = S;
            out->vx = -w2 * S;
            out->vv = C - a * S;
        } else {
            /* Far from critical: each entry as its two exponentials, no difference of nearly
             * equal terms (1 - a/g = -slow/g). */
            out->xx = 0.5 * (e1 * fast - e2 * slow) / g;
            out->xv = 0.5 * (e1 - e2) / g;
            out->vx = -w2 * out->xv;
            out->vv = 0.5 * (e2 * fast - e1 * slow) / g;
        }
        break;
    }
    }
    return NPSOFF_OK;
}

void spring_apply(const spring_transition *t, double x[3], double v[3]) {
    for (int k = 0; k < 3; k++) {
        double x0 = x[k], v0 = v[k];
        x[k] = t->xx * x0 + t->xv * v0;
        v[k] = t->vx * x0 + t->vv * v0;
    }
}

npsoff_status spring_advance(const spring_def *def, double dt, double x[3], double v[3]) {
    spring_transition t;
    npsoff_status st = spring_transition_get(def, dt, &t);
    if (st == NPSOFF_OK) spring_apply(&t, x, v);
    return st;
}

void spring_force(const spring_def *def, const double x[3], const double v[3], double f[3]) {
    for (int k = 0; k < 3; k++)
        f[k] = -(def->ks * x[k] + def->kd * v[k]);
}
