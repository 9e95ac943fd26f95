/* constrain.c - the bounds of an object's motion, applied after each update to the objects
 * that have any (env->bounded): position (relative to the bounds' origin, with elasticity
 * deciding the rebound), orientation (where narrower than a full turn), and linear and angular
 * velocity (object frame).  Scalar code, on purpose: only bounded objects pay for it. */
#include <math.h>

#include "rt_internal.h"

static double *at(npsoff_env *env, int field, uint32_t d) { return rt_hot(env, field, d); }

/* Position: each world component of the origin's offset from origin0 is kept within
 * [lower, upper].  On crossing, the origin is put back on the bound and the velocity
 * component, if it still points out, becomes -e v: 0 stops, 1 reflects fully. */
static void bound_position(npsoff_env *env, const rt_object *o, uint32_t d) {
    const rt_bounds *b = o->bounds;
    double q[4], rc[3];
    rt_quat_get(env, d, q);
    rt_rotate(q, o->com, rc);
    for (int k = 0; k < 3; k++) {
        double *p = at(env, RT_PX + k, d), *v = at(env, RT_VX + k, d);
        double off = (*p - rc[k]) - o->origin0[k];
        double lo = b->lower[RT_B_POSITION][k], hi = b->upper[RT_B_POSITION][k];
        if (off < lo) {
            *p = o->origin0[k] + lo + rc[k];
            if (*v < 0) *v = o->elasticity > 0 ? -o->elasticity * *v : 0.0;
        } else if (off > hi) {
            *p = o->origin0[k] + hi + rc[k];
            if (*v > 0) *v = o->elasticity > 0 ? -o->elasticity * *v : 0.0;
        }
    }
}

/* Euler-angle rates (roll', yaw', pitch') <-> object-frame angular velocity at angles
 * (roll, yaw, pitch), for R = R_Y(yaw) R_Z(pitch) R_X(roll):
 *   wx = roll' + sin(pitch) yaw'
 *   wy = cos(roll) cos(pitch) yaw' + sin(roll) pitch'
 *   wz = -sin(roll) cos(pitch) yaw' + cos(roll) pitch'
 * At gimbal lock (cos(pitch) = 0) yaw' is not defined and is taken as 0. */
static void rates_from_omega(const double e[3], const double w[3], double r[3]) {
    double cr = cos(e[0]), sr = sin(e[0]), cp = cos(e[2]), sp = sin(e[2]);
    double yaw = fabs(cp) > 1e-9 ? (cr * w[1] - sr * w[2]) / cp : 0;
    r[1] = yaw;
    r[2] = sr * w[1] + cr * w[2];
    r[0] = w[0] - sp * yaw;
}

static void omega_from_rates(const double e[3], const double r[3], double w[3]) {
    double cr = cos(e[0]), sr = sin(e[0]), cp = cos(e[2]), sp = sin(e[2]);
    w[0] = r[0] + sp * r[1];
    w[1] = cr * cp * r[1] + sr * r[2];
    w[2] = -sr * cp * r[1] + cr * r[2];
}

/* Orientation: each bounded Euler angle (range under a full turn) is compared with its bounds
 * as the value a full turn away that lies in [lower, lower + 2 pi), since the angles are
 * reported in (-pi, pi] but bounds are written as the user likes (0 to 270 degrees, say).
 * Outside, it goes to the nearer bound and its rate, if outward, stops.  The body turns
 * about its centre of mass. */
static void bound_orientation(npsoff_env *env, uint32_t d, const rt_bounds *b) {
    double q[4], e[3];
    rt_quat_get(env, d, q);
    npsoff_euler_from_quat(q, e);
    int side[3] = {0, 0, 0};
    bool moved = false;
    for (int k = 0; k < 3; k++) {
        double lo = b->lower[RT_B_ORIENTATION][k], hi = b->upper[RT_B_ORIENTATION][k];
        if (!(hi - lo < RT_TWO_PI - 1.75e-5)) continue;
        double a = lo + fmod(fmod(e[k] - lo, RT_TWO_PI) + RT_TWO_PI, RT_TWO_PI);
        if (a <= hi) continue;
        if (a - hi <= lo + RT_TWO_PI - a) {
            e[k] = hi;
            side[k] = 1;
        } else {
            e[k] = lo;
            side[k] = -1;
        }
        moved = true;
    }
    if (!moved) return;
    npsoff_quat_from_euler(e, q);
    rt_quat_put(env, d, q);
    double w[3], r[3];
    rt_omega_get(env, d, w);
    rates_from_omega(e, w, r);
    for (int k = 0; k < 3; k++)
        if (side[k] * r[k] > 0) r[k] = 0;
    omega_from_rates(e, r, w);
    rt_omega_put(env, d, w);
}

static bool clamp3(double v[3], const double lo[3], const double hi[3]) {
    bool changed = false;
    for (int k = 0; k < 3; k++) {
        if (v[k] < lo[k]) v[k] = lo[k], changed = true;
        if (v[k] > hi[k]) v[k] = hi[k], changed = true;
    }
    return changed;
}

void rt_constrain(npsoff_env *env, uint32_t slot) {
    const rt_object *o = &env->objects[slot];
    const rt_bounds *b = o->bounds;
    uint32_t d = o->dense;
    if (o->flags & RT_BOUND_POSITION) bound_position(env, o, d);
    if (o->flags & RT_BOUND_ORIENTATION) bound_orientation(env, d, b);
    if (o->flags & RT_BOUND_LINEAR) {
        double q[4], v[3], u[3];
        rt_quat_get(env, d, q);
        v[0] = *at(env, RT_VX, d), v[1] = *at(env, RT_VY, d), v[2] = *at(env, RT_VZ, d);
        rt_rotate_inv(q, v, u);
        if (clamp3(u, b->lower[RT_B_LINEAR], b->upper[RT_B_LINEAR])) {
            rt_rotate(q, u, v);
            *at(env, RT_VX, d) = v[0], *at(env, RT_VY, d) = v[1], *at(env, RT_VZ, d) = v[2];
        }
    }
    if (o->flags & RT_BOUND_ANGULAR) {
        double w[3];
        rt_omega_get(env, d, w);
        if (clamp3(w, b->lower[RT_B_ANGULAR], b->upper[RT_B_ANGULAR])) rt_omega_put(env, d, w);
    }
}
