/* constrain.c - the bounds of an object's motion, applied after each update to the objects
 * that have any (env->bounded): linear velocity (object frame), position (relative to the
 * bounds' origin, with elasticity deciding the rebound), angular velocity (object frame) and
 * orientation (where narrower than a full turn).  Scalar code, on purpose: only bounded
 * objects pay for it.
 *
 * A bound that is met inside a step is met where it is met, not at the step's end
 * (docs/runtime.md, section 6): before the kernels run, each bounded object's state is kept
 * (rt_constrain_begin), and a component that crossed a bound is re-solved over the step as the
 * integrator moved it, a parabola under the step's mean acceleration.  So a rebound happens at
 * the time of impact, an object at rest on a bound stays at rest, and a clamped velocity is
 * the velocity the position (or orientation) moved with. */
#include <float.h>
#include <math.h>

#include "rt_internal.h"

static double *at(npsoff_env *env, int field, uint32_t d) { return rt_hot(env, field, d); }

void rt_constrain_begin(npsoff_env *env, uint32_t slot) {
    rt_object *o = &env->objects[slot];
    for (int f = 0; f < RT_NSTATE; f++)
        o->bounds->start[f] = *rt_hot(env, f, o->dense);
}

/* ---- one component over one step ----
 * The integrator moved a component from (x0, v0) to (x1, v1) in dt.  Its motion inside the
 * step is taken as the parabola through both positions under the step's mean acceleration
 * a = (v1 - v0) / dt: x(t) = x0 + u0 t + a t^2 / 2 with u0 = (x1 - x0) / dt - a dt / 2.  For
 * RK4 under a constant acceleration that is exactly its motion (u0 = v0); semi-implicit and the
 * paper's Euler move the position with a velocity ahead of the one they report (u0 - v0 =
 * a dt / 2 and a dt: their "lag"), and the parabola is theirs too, so re-solving a step on it
 * changes nothing an unbounded twin would do. */
typedef struct arc {
    double a, u0, lag;
} arc;

static arc arc_of(double x0, double x1, double v0, double v1, double dt) {
    arc c;
    c.a = (v1 - v0) / dt;
    c.u0 = (x1 - x0) / dt - 0.5 * c.a * dt;
    c.lag = c.u0 - v0;
    return c;
}

/* The integral over [0, dt] of max(w(t) - h, 0) for w linear from w0 to w1: how far a
 * velocity above h carried the position past where h would have. */
static double excess(double w0, double w1, double h, double dt) {
    double f0 = w0 - h, f1 = w1 - h;
    if (!(f0 > 0) && !(f1 > 0)) return 0;
    if (f0 >= 0 && f1 >= 0) return 0.5 * (f0 + f1) * dt;
    return f0 > 0 ? f0 * f0 / (2 * (f0 - f1)) * dt : f1 * f1 / (2 * (f1 - f0)) * dt;
}

/* A velocity component clamped to [lo, hi] at the step's end (v1 outside): how much the
 * position must move back so that it moved with the clamped velocity, min(max(u(t), lo), hi)
 * on the arc, rather than with u(t). */
static double clamp_shift(const arc *c, double dt, double lo, double hi) {
    double w0 = c->u0, w1 = c->u0 + c->a * dt;
    return excess(-w0, -w1, -lo, dt) - excess(w0, w1, hi, dt);
}

/* The first t >= 0 at which y + u t + a t^2 / 2 (y >= 0) reaches 0 going down, or INFINITY.
 * Each root in the form that does not cancel. */
static double impact_time(double y, double u, double a) {
    double disc = u * u - 2 * a * y;
    if (a < 0) return u >= 0 ? (u + sqrt(disc)) / -a : 2 * y / (-u + sqrt(disc));
    if (u >= 0 || disc < 0) return INFINITY;
    return 2 * y / (-u + sqrt(disc));
}

/* How a component ends a step in which it crossed its bound: y is its distance inside the
 * bound (y1 < 0: outside at the step's end), w its velocity inwards positive.  From the start
 * (on the bound if it started outside) it moves on the step's arc; at the time of impact its
 * velocity u becomes -e u, and it moves on.  With the acceleration pulling it back (a < 0) the
 * hops that follow are summed in closed form: each lasts e times the one before, so with e < 1
 * they end after 2 e s / (-a (1 - e)) and it rests on the bound for the rest of the step (the
 * bound's reaction then cancels the pull).  An impact no faster than the integrator's own lag
 * is a rest too: a body at rest on a bound comes out of semi-implicit Euler with u = a dt / 2
 * inwards, a speed the integrator made, not the body.  Returns true when it rests. */
static bool rebound(double y0, double y1, double w0, double w1, double dt, double e, double *y_out,
                    double *w_out) {
    const arc c = arc_of(y0, y1, w0, w1, dt);
    const double a = c.a, still = fabs(c.lag) + 8 * DBL_EPSILON * (fabs(c.u0) + fabs(w0) + fabs(a) * dt);
    double y = y0 > 0 ? y0 : 0, u = c.u0;
    double t = impact_time(y, u, a);
    if (y0 >= 0 && !(t <= dt)) t = dt; /* it ended outside, so it crossed: rounding put it past */
    if (!(t <= dt)) {                  /* started outside and moves in: no impact this step */
        y += u * dt + 0.5 * a * dt * dt;
        u += a * dt;
        *y_out = y > 0 ? y : 0;
        *w_out = u - c.lag;
        return false;
    }
    double s = -(u + a * t); /* inwards speed at impact */
    if (!(s > still) && a <= 0) {
        *y_out = 0, *w_out = 0;
        return true;
    }
    double up = s > 0 ? e * s : 0, r = dt - t;
    if (a < 0) {
        if (!(up > 0)) {
            *y_out = 0, *w_out = 0;
            return true;
        }
        double hop = 2 * up / -a, k;
        if (e < 1) {
            double total = hop / (1 - e);
            if (r >= total) {
                *y_out = 0, *w_out = 0;
                return true;
            }
            /* k whole hops fit: hop (1 - e^k) / (1 - e) <= r */
            double le = log(e), z = 1 - r * (1 - e) / hop;
            k = floor(log(z) / le);
            if (!(k >= 0)) k = 0;
            /* the logarithms' rounding, a step or two either way (bounded: past 2^53, k + 1 is k) */
            for (int i = 0; i < 4 && k > 0 && hop * -expm1(k * le) / (1 - e) > r; i++)
                k--;
            for (int i = 0; i < 4 && hop * -expm1((k + 1) * le) / (1 - e) <= r; i++)
                k++;
            r -= hop * -expm1(k * le) / (1 - e);
            up *= exp(k * le);
        } else {
            k = floor(r / hop);
            r -= k * hop;
        }
        if (r < 0) r = 0;
    }
    y = up * r + 0.5 * a * r * r;
    u = up + a * r;
    *y_out = y > 0 ? y : 0;
    *w_out = u - c.lag;
    return false;
}

/* Linear velocity, object axes of the step's end: a clamped component also moves the centre
 * of mass back by what the excess speed carried it (clamp_shift). */
static bool bound_linear(npsoff_env *env, const rt_object *o, uint32_t d, double dt, bool shift) {
    const rt_bounds *b = o->bounds;
    double q[4], v[3], u[3], c[3];
    rt_quat_get(env, d, q);
    for (int k = 0; k < 3; k++)
        v[k] = *at(env, RT_VX + k, d);
    rt_rotate_inv(q, v, u);
    bool changed = false;
    for (int k = 0; k < 3; k++) {
        c[k] = u[k] < b->lower[RT_B_LINEAR][k]   ? b->lower[RT_B_LINEAR][k]
               : u[k] > b->upper[RT_B_LINEAR][k] ? b->upper[RT_B_LINEAR][k]
                                                 : u[k];
        changed |= c[k] != u[k];
    }
    if (!changed) return false;
    rt_rotate(q, c, v);
    for (int k = 0; k < 3; k++)
        *at(env, RT_VX + k, d) = v[k];
    if (!shift) return true;
    double v0w[3], dw[3], v0[3], disp[3], back[3] = {0, 0, 0}, bw[3];
    for (int k = 0; k < 3; k++) {
        v0w[k] = b->start[RT_VX + k];
        dw[k] = *at(env, RT_PX + k, d) - b->start[RT_PX + k];
    }
    rt_rotate_inv(q, v0w, v0);
    rt_rotate_inv(q, dw, disp);
    for (int k = 0; k < 3; k++) {
        if (c[k] == u[k]) continue;
        arc a = arc_of(0, disp[k], v0[k], u[k], dt);
        back[k] = clamp_shift(&a, dt, b->lower[RT_B_LINEAR][k], b->upper[RT_B_LINEAR][k]);
    }
    rt_rotate(q, back, bw);
    for (int k = 0; k < 3; k++)
        *at(env, RT_PX + k, d) += bw[k];
    return true;
}

/* Position: each world component of the origin's offset from origin0 is kept within
 * [lower, upper].  A component that ended the step outside is solved again over the step
 * (rebound): put back where the rebound at the time of impact takes it, or at rest on the
 * bound.  The origin is taken to move as the centre of mass did, its offset R c from the
 * centre being the step's end's.  Returns whether any component was changed. */
static bool bound_position(npsoff_env *env, const rt_object *o, uint32_t d, double dt) {
    const rt_bounds *b = o->bounds;
    double q[4], rc[3];
    rt_quat_get(env, d, q);
    rt_rotate(q, o->com, rc);
    bool acted = false;
    for (int k = 0; k < 3; k++) {
        double *p = at(env, RT_PX + k, d), *v = at(env, RT_VX + k, d);
        double off = (*p - rc[k]) - o->origin0[k];
        double lo = b->lower[RT_B_POSITION][k], hi = b->upper[RT_B_POSITION][k];
        if (!(off < lo) && !(off > hi)) continue;
        acted = true;
        double off0 = (b->start[RT_PX + k] - rc[k]) - o->origin0[k], v0 = b->start[RT_VX + k];
        double n = off < lo ? 1.0 : -1.0, bound = off < lo ? lo : hi, y, w;
        rebound(n * (off0 - bound), n * (off - bound), n * v0, n * *v, dt, o->elasticity, &y, &w);
        off = bound + n * y;
        double vel = n * w;
        /* A pair narrower than the rebound: the other side holds it, as a wall that stops it. */
        if (off > hi) {
            off = hi;
            if (vel > 0) vel = 0;
        } else if (off < lo) {
            off = lo;
            if (vel < 0) vel = 0;
        }
        *p = o->origin0[k] + off + rc[k];
        *v = vel;
    }
    return acted;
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
static bool bound_orientation(npsoff_env *env, uint32_t d, const rt_bounds *b) {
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
    if (!moved) return false;
    npsoff_quat_from_euler(e, q);
    rt_quat_put(env, d, q);
    double w[3], r[3];
    rt_omega_get(env, d, w);
    rates_from_omega(e, w, r);
    for (int k = 0; k < 3; k++)
        if (side[k] * r[k] > 0) r[k] = 0;
    omega_from_rates(e, r, w);
    rt_omega_put(env, d, w);
    return true;
}

static bool clamp3(double v[3], const double lo[3], const double hi[3]) {
    bool changed = false;
    for (int k = 0; k < 3; k++) {
        if (v[k] < lo[k]) v[k] = lo[k], changed = true;
        if (v[k] > hi[k]) v[k] = hi[k], changed = true;
    }
    return changed;
}

/* Angular velocity, object frame: a clamped component also turns the body back by the angle
 * the excess rate turned it, about that axis of the step's end (the turn over the step, read
 * from the start and end quaternions, is the arc's displacement). */
static bool bound_angular(npsoff_env *env, const rt_object *o, uint32_t d, double dt, bool shift) {
    const rt_bounds *b = o->bounds;
    double w[3], c[3];
    rt_omega_get(env, d, w);
    for (int k = 0; k < 3; k++)
        c[k] = w[k];
    if (!clamp3(c, b->lower[RT_B_ANGULAR], b->upper[RT_B_ANGULAR])) return false;
    rt_omega_put(env, d, c);
    if (!shift) return true;
    /* The step's turn in the principal frame, q0* q1, as a rotation vector; then object axes. */
    double q0[4], q1[4], dq[4], wp0[3], th_p[3], th[3], w0[3];
    for (int k = 0; k < 4; k++) {
        q0[k] = b->start[RT_QW + k];
        q1[k] = *at(env, RT_QW + k, d);
    }
    for (int k = 0; k < 3; k++)
        wp0[k] = b->start[RT_WX + k];
    const double c0[4] = {q0[0], -q0[1], -q0[2], -q0[3]};
    rt_quat_mul(c0, q1, dq);
    if (dq[0] < 0)
        for (int k = 0; k < 4; k++)
            dq[k] = -dq[k];
    double sn = sqrt(dq[1] * dq[1] + dq[2] * dq[2] + dq[3] * dq[3]);
    double f = sn > 0 ? 2 * atan2(sn, dq[0]) / sn : 2;
    for (int k = 0; k < 3; k++)
        th_p[k] = f * dq[k + 1];
    if (o->flags & RT_TURNED) {
        rt_rotate(o->axes, th_p, th);
        rt_rotate(o->axes, wp0, w0);
    } else {
        for (int k = 0; k < 3; k++)
            th[k] = th_p[k], w0[k] = wp0[k];
    }
    double back[3] = {0, 0, 0}, back_p[3];
    for (int k = 0; k < 3; k++) {
        if (c[k] == w[k]) continue;
        arc a = arc_of(0, th[k], w0[k], w[k], dt);
        back[k] = clamp_shift(&a, dt, b->lower[RT_B_ANGULAR][k], b->upper[RT_B_ANGULAR][k]);
    }
    if (o->flags & RT_TURNED)
        rt_rotate_inv(o->axes, back, back_p);
    else
        for (int k = 0; k < 3; k++)
            back_p[k] = back[k];
    /* q1 exp(back): a turn by |back| about back, body frame */
    double angle = sqrt(back_p[0] * back_p[0] + back_p[1] * back_p[1] + back_p[2] * back_p[2]);
    if (!(angle > 0)) return true;
    double h = sin(0.5 * angle) / angle,
           turn[4] = {cos(0.5 * angle), h * back_p[0], h * back_p[1], h * back_p[2]};
    rt_quat_mul(q1, turn, dq);
    rt_quat_normalize(dq);
    for (int k = 0; k < 4; k++)
        *at(env, RT_QW + k, d) = dq[k];
    return true;
}

/* In this order: each velocity bound first, with the position or orientation it implies, then
 * the position and orientation bounds; a rebound or a stop that breaks a velocity bound again
 * is clamped once more (the velocity alone: the bound already placed the body). */
void rt_constrain(npsoff_env *env, uint32_t slot, double dt) {
    const rt_object *o = &env->objects[slot];
    const rt_bounds *b = o->bounds;
    uint32_t d = o->dense;
    const bool linear = (o->flags & RT_BOUND_LINEAR) != 0, angular = (o->flags & RT_BOUND_ANGULAR) != 0;
    if (linear) bound_linear(env, o, d, dt, true);
    if ((o->flags & RT_BOUND_POSITION) && bound_position(env, o, d, dt) && linear)
        bound_linear(env, o, d, dt, false);
    if (angular) bound_angular(env, o, d, dt, true);
    if ((o->flags & RT_BOUND_ORIENTATION) && bound_orientation(env, d, b) && angular)
        bound_angular(env, o, d, dt, false);
}
