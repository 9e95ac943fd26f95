/* step.c - advancing the environment: the cached force resultants, the three integrators'
 * kernels, the split of the work between threads, and the freezing of objects whose state
 * stops being finite.  docs/runtime.md gives the equations and the reasons.
 *
 * The kernels are written for GCC's loop vectoriser: one loop over objects, a struct of
 * restrict pointers passed by value (GCC trusts restrict there, so it needs no aliasing
 * checks), every helper inlined, no branch (a non-finite result is undone with a select).
 * The Makefile compiles this file with -fno-math-errno (so sqrt is an instruction, not a call
 * that may set errno) and -ffp-contract=off (no fused multiply-adds: the same bits on every
 * machine and in every vector width). */
#include <math.h>
#include <string.h>

#include "rt_internal.h"

#if defined(__GNUC__)
#define RT_INLINE static inline __attribute__((always_inline))
#else
#define RT_INLINE static inline
#endif

/* On x86-64 Linux with GCC each kernel is also compiled for AVX2 and AVX-512, and the loader
 * picks the widest the processor has.  The clones compute bit for bit the same results: every
 * operation is an IEEE-754 add, multiply, divide or square root, correctly rounded in every
 * width, and contraction is off.  Sanitizer builds keep the one portable version. */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__) &&                 \
    !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__) && !defined(OFFC_NO_CLONES)
#define RT_KERNEL __attribute__((target_clones("default", "avx2", "avx512f"))) static
#else
#define RT_KERNEL static
#endif

/* ---- the cached resultant ---- */

void rt_resum(npsoff_env *env, uint32_t slot) {
    rt_object *o = &env->objects[slot];
    /* Scalars, not arrays: the sums stay in registers. */
    double f0 = 0, f1 = 0, f2 = 0, t0 = 0, t1 = 0, t2 = 0;
    const double cx = o->com[0], cy = o->com[1], cz = o->com[2];
    if (!(o->flags & RT_ASLEEP))
        for (uint32_t s = o->force_head; s != RT_NONE; s = env->forces[s].next) {
            uint32_t flags = env->forces[s].flags;
            /* Deforming forces do not push the body: deform.c fires them (this is where it
             * learns that one was added or woken, since that marked the object dirty). */
            if (flags & RT_F_DEFORMING) {
                rt_deform_note(env, slot, s);
                continue;
            }
            if (flags & RT_F_ASLEEP) continue;
            /* rt_force_applied, the same operations, with the common case (no mapping)
             * written out in scalars: through its arrays the vectoriser pairs loads and stores
             * that then miss store forwarding, and the re-sum took three times as long.  It
             * reads the record, the magnitude and the shape, 72 bytes a force. */
            double a0, a1, a2, v0, v1, v2;
            if (flags & RT_F_MAPPED) {
                double at[3], v[3];
                rt_force_mapped(env, s, at, v);
                a0 = at[0], a1 = at[1], a2 = at[2], v0 = v[0], v1 = v[1], v2 = v[2];
            } else {
                const rt_force_shape *sh = &env->force_shape[s];
                double m = env->force_magnitude[s];
                if (flags & RT_F_CLAMPED) {
                    const rt_force_cold *c = &env->force_cold[s];
                    m = rt_clamp(m, c->magnitude_low, c->magnitude_high);
                }
                a0 = sh->origin[0], a1 = sh->origin[1], a2 = sh->origin[2];
                v0 = m * sh->unit[0], v1 = m * sh->unit[1], v2 = m * sh->unit[2];
            }
            double r0 = a0 - cx, r1 = a1 - cy, r2 = a2 - cz;
            f0 += v0, f1 += v1, f2 += v2;
            t0 += r1 * v2 - r2 * v1;
            t1 += r2 * v0 - r0 * v2;
            t2 += r0 * v1 - r1 * v0;
        }
    double f[3] = {f0, f1, f2}, t[3] = {t0, t1, t2};
    /* Into the principal frame, then divided by the mass and the moments. */
    double fp[3], tp[3];
    if (o->flags & RT_TURNED) {
        rt_rotate_inv(o->axes, f, fp);
        rt_rotate_inv(o->axes, t, tp);
    } else {
        memcpy(fp, f, sizeof fp);
        memcpy(tp, t, sizeof tp);
    }
    uint32_t d = o->dense;
    for (int k = 0; k < 3; k++) {
        *rt_hot(env, RT_AX + k, d) = fp[k] / o->mass;
        *rt_hot(env, RT_BX + k, d) = tp[k] / o->moment[k];
    }
}

void rt_prepare(npsoff_env *env) {
    for (size_t i = 0; i < env->ndirty; i++) {
        uint32_t s = env->dirty[i];
        rt_resum(env, s);
        env->objects[s].flags &= ~(uint32_t)RT_DIRTY;
        env->objects[s].dirty_pos = RT_NONE;
    }
    env->ndirty = 0;
    if (env->globals_dirty) {
        rt_globals_sum(env, &env->sums);
        env->globals_dirty = false;
        rt_contact_wake_all(env); /* gravity changed: what rested may not rest now */
    }
}

/* ---- the kernels ---- */

/* A kernel steps blocks [b0, b1) of the hot record, and in them the lanes whose `off` is 0
 * (all eight but in a run's partial first or last block, where the others are NaN).  Every
 * lane of a block is computed, one vector; off is added into the finiteness test (below), so
 * a lane outside the span keeps its old state as a lane whose new state is not finite does.
 * (A test on a lane flag instead would let the compiler branch around the lane's work, and
 * the loop would no longer vectorise.)  The caller reads chk only for the lanes in the span. */
typedef struct span {
    size_t b0, b1;
    double off[RT_LANES];
} span;

/* The global forces the kernel sees: none (only gravity), or constant force and linear drag,
 * or quadratic drag as well.  The test is made once per call, and each mode is its own loop
 * with no branch in it. */
typedef enum mode { MODE_FREE, MODE_LINEAR, MODE_QUADRATIC } mode;

static mode mode_of(const rt_globals *g) {
    if (g->k2 != 0) return MODE_QUADRATIC;
    if (g->k1 != 0 || g->cx != 0 || g->cy != 0 || g->cz != 0) return MODE_LINEAR;
    return MODE_FREE;
}

#define AT(blk, f, l) (blk)[(f)*RT_LANES + (l)]

/* What one object brings to its update that the update does not change. */
typedef struct body {
    double ax, ay, az, bx, by, bz, gx, gy, gz, im;
} body;

/* The state the rates depend on (position does not), and the rates. */
typedef struct dyn {
    double vx, vy, vz, qw, qx, qy, qz, wx, wy, wz;
} dyn;
typedef struct rate {
    double ax, ay, az, dqw, dqx, dqy, dqz, bx, by, bz;
} rate; /* dq: twice q' */

RT_INLINE body body_at(const double *blk, unsigned l, mode m) {
    body b = {AT(blk, RT_AX, l), AT(blk, RT_AY, l),
              AT(blk, RT_AZ, l), AT(blk, RT_BX, l),
              AT(blk, RT_BY, l), AT(blk, RT_BZ, l),
              AT(blk, RT_GX, l), AT(blk, RT_GY, l),
              AT(blk, RT_GZ, l), m == MODE_FREE ? 0.0 : AT(blk, RT_IM, l)};
    return b;
}

RT_INLINE dyn dyn_at(const double *blk, unsigned l) {
    dyn s = {AT(blk, RT_VX, l), AT(blk, RT_VY, l), AT(blk, RT_VZ, l), AT(blk, RT_QW, l), AT(blk, RT_QX, l),
             AT(blk, RT_QY, l), AT(blk, RT_QZ, l), AT(blk, RT_WX, l), AT(blk, RT_WY, l), AT(blk, RT_WZ, l)};
    return s;
}

/* World acceleration of the centre of mass: the local resultant (already divided by the
 * mass) turned into the world by q, then the global forces: constant force / m, drag / m and
 * gravity.  q a q* / |q|^2 for RK4, whose intermediate quaternions are not unit; unit
 * (semi-implicit and the paper's Euler, whose q is always a normalised one) takes |q|^2 as 1,
 * which saves a division.  The drag coefficient is k1 + k2 |v|; with no quadratic drag (k2 a
 * zero) it is taken as k1 + k2 |v|^2, the same bits without the square root (k2 |v|^2 is then
 * the same zero as k2 |v|). */
RT_INLINE void accel(const body *b, const rt_globals *g, const dyn *s, bool unit, mode m, double a[3]) {
    double k = unit ? 2 : 2 / (s->qw * s->qw + s->qx * s->qx + s->qy * s->qy + s->qz * s->qz);
    double ux = s->qy * b->az - s->qz * b->ay, uy = s->qz * b->ax - s->qx * b->az,
           uz = s->qx * b->ay - s->qy * b->ax;
    double rx = b->ax + k * (s->qw * ux + (s->qy * uz - s->qz * uy));
    double ry = b->ay + k * (s->qw * uy + (s->qz * ux - s->qx * uz));
    double rz = b->az + k * (s->qw * uz + (s->qx * uy - s->qy * ux));
    if (m == MODE_FREE) {
        a[0] = rx + g->gx;
        a[1] = ry + g->gy;
        a[2] = rz + g->gz;
        return;
    }
    double vv = s->vx * s->vx + s->vy * s->vy + s->vz * s->vz;
    double drag = g->k1 + g->k2 * (m == MODE_QUADRATIC ? sqrt(vv) : vv);
    a[0] = (rx + b->im * (g->cx - drag * s->vx)) + g->gx;
    a[1] = (ry + b->im * (g->cy - drag * s->vy)) + g->gy;
    a[2] = (rz + b->im * (g->cz - drag * s->vz)) + g->gz;
}

/* Euler's equations in the principal frame: I1 dw1/dt = tau1 + (I2 - I3) w2 w3 and its
 * cyclic turns, with tau1 / I1 and (I2 - I3) / I1 kept in the record. */
RT_INLINE void angular(const body *b, double wx, double wy, double wz, double out[3]) {
    out[0] = b->bx + b->gx * (wy * wz);
    out[1] = b->by + b->gy * (wz * wx);
    out[2] = b->bz + b->gz * (wx * wy);
}

/* Twice dq/dt: q (0, w), w in the body's frame.  RK4 takes the 1/2 into its step sizes, which
 * gives the same bits (halving is exact) for 16 multiplies fewer an object. */
RT_INLINE void qdot2(double qw, double qx, double qy, double qz, double wx, double wy, double wz,
                     double out[4]) {
    out[0] = -(qx * wx + qy * wy + qz * wz);
    out[1] = qw * wx + (qy * wz - qz * wy);
    out[2] = qw * wy + (qz * wx - qx * wz);
    out[3] = qw * wz + (qx * wy - qy * wx);
}

RT_INLINE rate rates(const body *b, const rt_globals *g, const dyn *s, mode m) {
    double a[3], dq[4], w[3];
    accel(b, g, s, false, m, a);
    qdot2(s->qw, s->qx, s->qy, s->qz, s->wx, s->wy, s->wz, dq);
    angular(b, s->wx, s->wy, s->wz, w);
    rate r = {a[0], a[1], a[2], dq[0], dq[1], dq[2], dq[3], w[0], w[1], w[2]};
    return r;
}

/* s + h k, with hq = h / 2 for the quaternion (k holds twice its rate). */
RT_INLINE dyn advance(const dyn *s, const rate *k, double h, double hq) {
    dyn n = {s->vx + h * k->ax,   s->vy + h * k->ay,   s->vz + h * k->az,   s->qw + hq * k->dqw,
             s->qx + hq * k->dqx, s->qy + hq * k->dqy, s->qz + hq * k->dqz, s->wx + h * k->bx,
             s->wy + h * k->by,   s->wz + h * k->bz};
    return n;
}

/* The new state of one object, before it is kept or refused. */
typedef struct next {
    double px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz;
} next;

/* Keeps the new state if it is finite (and the lane in the span: off is 0), else the old
 * one, without a branch: z = sum - sum is +0 exactly when every value is finite and NaN
 * otherwise, and a NaN has bit 62 set.  (A sum of finite values that overflows counts as
 * non-finite too; such a state is lost anyway.)  The choice is a select the vectoriser turns
 * into one blend a field, not a branch.  Writes z for the caller, who finds the frozen
 * objects from it, and returns its bits. */
RT_INLINE uint64_t commit(double *blk, unsigned l, double off, const next *n, double *z_out) {
    double sum = ((n->px + n->py) + (n->pz + n->vx)) + ((n->vy + n->vz) + (n->qw + n->qx)) +
                 (((n->qy + n->qz) + (n->wx + n->wy)) + (n->wz + off));
    double z = sum - sum;
    uint64_t zb;
    memcpy(&zb, &z, sizeof zb);
    const bool keep = z == 0;
#define RT_PICK(field, name)                                                                                 \
    do {                                                                                                     \
        double o = AT(blk, field, l);                                                                        \
        AT(blk, field, l) = keep ? n->name : o;                                                              \
    } while (0)
    RT_PICK(RT_PX, px);
    RT_PICK(RT_PY, py);
    RT_PICK(RT_PZ, pz);
    RT_PICK(RT_VX, vx);
    RT_PICK(RT_VY, vy);
    RT_PICK(RT_VZ, vz);
    RT_PICK(RT_QW, qw);
    RT_PICK(RT_QX, qx);
    RT_PICK(RT_QY, qy);
    RT_PICK(RT_QZ, qz);
    RT_PICK(RT_WX, wx);
    RT_PICK(RT_WY, wy);
    RT_PICK(RT_WZ, wz);
#undef RT_PICK
    *z_out = z;
    return zb;
}

RT_INLINE void normalize4(double *w, double *x, double *y, double *z) {
    double r = 1 / sqrt(*w * *w + *x * *x + *y * *y + *z * *z);
    *w *= r, *x *= r, *y *= r, *z *= r;
}

/* A block's fields are read in the order the arithmetic wants, not in address order, which
 * the hardware prefetchers do not follow well; so each block asks for the one RT_AHEAD
 * blocks further on, every line of it, the state lines for writing.  (A prefetch past the
 * end of the record is harmless: it never faults.) */
enum { RT_AHEAD = 6 };
RT_INLINE void prefetch_ahead(const double *blk) {
#if defined(__GNUC__)
    const double *ahead = blk + RT_AHEAD * (RT_NFIELDS * RT_LANES);
    /* unrolled: a loop of prefetches costs a counter and a branch a line */
#pragma GCC unroll 32
    for (int f = 0; f < RT_NSTATE; f++)
        __builtin_prefetch(ahead + f * RT_LANES, 1, 3);
#pragma GCC unroll 32
    for (int f = RT_NSTATE; f < RT_NFIELDS; f++)
        __builtin_prefetch(ahead + f * RT_LANES, 0, 3);
#else
    (void)blk;
#endif
}

/* Each kernel's loop over one lane is written once, as an inlined function taking the mode
 * as a constant, and compiled three times. */
#define RT_KERNEL_SET(name, lane)                                                                            \
    RT_INLINE uint64_t name##_loop(double *restrict hot, span sp, const rt_globals *g, double dt,            \
                                   double *restrict chk, mode m) {                                           \
        uint64_t bad = 0;                                                                                    \
        for (size_t b = sp.b0; b < sp.b1; b++) {                                                             \
            double *restrict blk = hot + b * (RT_NFIELDS * RT_LANES);                                        \
            double *restrict z = chk + (b - sp.b0) * RT_LANES;                                               \
            prefetch_ahead(blk);                                                                             \
            for (unsigned l = 0; l < RT_LANES; l++)                                                          \
                bad |= lane(blk, l, sp.off[l], g, dt, &z[l], m);                                             \
        }                                                                                                    \
        return bad;                                                                                          \
    }                                                                                                        \
    RT_KERNEL uint64_t name##_free(double *restrict hot, span sp, rt_globals g, double dt,                   \
                                   double *restrict chk) {                                                   \
        return name##_loop(hot, sp, &g, dt, chk, MODE_FREE);                                                 \
    }                                                                                                        \
    RT_KERNEL uint64_t name##_lin(double *restrict hot, span sp, rt_globals g, double dt,                    \
                                  double *restrict chk) {                                                    \
        return name##_loop(hot, sp, &g, dt, chk, MODE_LINEAR);                                               \
    }                                                                                                        \
    RT_KERNEL uint64_t name##_quad(double *restrict hot, span sp, rt_globals g, double dt,                   \
                                   double *restrict chk) {                                                   \
        return name##_loop(hot, sp, &g, dt, chk, MODE_QUADRATIC);                                            \
    }

/* Classical RK4 over (p, v, q, w).  For constant acceleration it is exact: the stage
 * velocities average to v0 + a dt / 2. */
RT_INLINE uint64_t rk4_lane(double *blk, unsigned l, double off, const rt_globals *g, double dt, double *z,
                            mode m) {
    const double half = 0.5 * dt, quarter = 0.5 * half, sixth = dt / 6, twelfth = 0.5 * sixth;
    const body b = body_at(blk, l, m);
    const dyn s0 = dyn_at(blk, l);
    const rate k1 = rates(&b, g, &s0, m);
    const dyn s1 = advance(&s0, &k1, half, quarter);
    const rate k2 = rates(&b, g, &s1, m);
    const dyn s2 = advance(&s0, &k2, half, quarter);
    const rate k3 = rates(&b, g, &s2, m);
    const dyn s3 = advance(&s0, &k3, dt, half);
    const rate k4 = rates(&b, g, &s3, m);
    next n;
    n.px = AT(blk, RT_PX, l) + sixth * ((s0.vx + s3.vx) + 2 * (s1.vx + s2.vx));
    n.py = AT(blk, RT_PY, l) + sixth * ((s0.vy + s3.vy) + 2 * (s1.vy + s2.vy));
    n.pz = AT(blk, RT_PZ, l) + sixth * ((s0.vz + s3.vz) + 2 * (s1.vz + s2.vz));
    n.vx = s0.vx + sixth * ((k1.ax + k4.ax) + 2 * (k2.ax + k3.ax));
    n.vy = s0.vy + sixth * ((k1.ay + k4.ay) + 2 * (k2.ay + k3.ay));
    n.vz = s0.vz + sixth * ((k1.az + k4.az) + 2 * (k2.az + k3.az));
    n.qw = s0.qw + twelfth * ((k1.dqw + k4.dqw) + 2 * (k2.dqw + k3.dqw));
    n.qx = s0.qx + twelfth * ((k1.dqx + k4.dqx) + 2 * (k2.dqx + k3.dqx));
    n.qy = s0.qy + twelfth * ((k1.dqy + k4.dqy) + 2 * (k2.dqy + k3.dqy));
    n.qz = s0.qz + twelfth * ((k1.dqz + k4.dqz) + 2 * (k2.dqz + k3.dqz));
    n.wx = s0.wx + sixth * ((k1.bx + k4.bx) + 2 * (k2.bx + k3.bx));
    n.wy = s0.wy + sixth * ((k1.by + k4.by) + 2 * (k2.by + k3.by));
    n.wz = s0.wz + sixth * ((k1.bz + k4.bz) + 2 * (k2.bz + k3.bz));
    normalize4(&n.qw, &n.qx, &n.qy, &n.qz);
    return commit(blk, l, off, &n, z);
}
RT_KERNEL_SET(kernel_rk4, rk4_lane)

/* Where both Euler methods start: the old state, and its acceleration and angular
 * acceleration (q is unit there). */
RT_INLINE void euler_start(const double *blk, unsigned l, const rt_globals *g, mode m, dyn *s0, double a[3],
                           double al[3]) {
    const body b = body_at(blk, l, m);
    *s0 = dyn_at(blk, l);
    accel(&b, g, s0, true, m, a);
    angular(&b, s0->wx, s0->wy, s0->wz, al);
}

/* Semi-implicit Euler: the velocities from the old state, then the positions from the new
 * velocities; the orientation moves by the new angular velocity, q + dt q (0, w1) / 2,
 * normalised. */
RT_INLINE uint64_t semi_lane(double *blk, unsigned l, double off, const rt_globals *g, double dt, double *z,
                             mode m) {
    const double hdt = 0.5 * dt;
    dyn s0;
    double a[3], al[3];
    euler_start(blk, l, g, m, &s0, a, al);
    next n;
    n.vx = s0.vx + dt * a[0];
    n.vy = s0.vy + dt * a[1];
    n.vz = s0.vz + dt * a[2];
    n.px = AT(blk, RT_PX, l) + dt * n.vx;
    n.py = AT(blk, RT_PY, l) + dt * n.vy;
    n.pz = AT(blk, RT_PZ, l) + dt * n.vz;
    n.wx = s0.wx + dt * al[0];
    n.wy = s0.wy + dt * al[1];
    n.wz = s0.wz + dt * al[2];
    /* q + dt qdot(q, w1), with qdot's 1/2 taken into dt/2 (exact: halving commutes with
     * rounding), four multiplies fewer. */
    n.qw = s0.qw - hdt * (s0.qx * n.wx + s0.qy * n.wy + s0.qz * n.wz);
    n.qx = s0.qx + hdt * (s0.qw * n.wx + (s0.qy * n.wz - s0.qz * n.wy));
    n.qy = s0.qy + hdt * (s0.qw * n.wy + (s0.qz * n.wx - s0.qx * n.wz));
    n.qz = s0.qz + hdt * (s0.qw * n.wz + (s0.qx * n.wy - s0.qy * n.wx));
    normalize4(&n.qw, &n.qx, &n.qy, &n.qz);
    return commit(blk, l, off, &n, z);
}
RT_KERNEL_SET(kernel_semi, semi_lane)

/* The paper's modified Euler as printed: v1 = v0 + a dt, p1 = p0 + v1 dt + a dt^2 / 2, and the
 * same for rotation in the body frame: w1 = w0 + alpha dt, theta = w1 dt + alpha dt^2 / 2,
 * q1 = q0 exp(theta) (an exact turn by |theta| about theta).  sin and cos are library calls,
 * so this loop stays scalar; it exists to compare with the paper, not to be fast. */
static uint64_t paper_lane(double *blk, unsigned l, double off, const rt_globals *g, double dt, double *z,
                           mode m) {
    const double half_dt2 = 0.5 * dt * dt;
    dyn s0;
    double a[3], al[3];
    euler_start(blk, l, g, m, &s0, a, al);
    next n;
    n.vx = s0.vx + a[0] * dt;
    n.vy = s0.vy + a[1] * dt;
    n.vz = s0.vz + a[2] * dt;
    n.px = AT(blk, RT_PX, l) + n.vx * dt + a[0] * half_dt2;
    n.py = AT(blk, RT_PY, l) + n.vy * dt + a[1] * half_dt2;
    n.pz = AT(blk, RT_PZ, l) + n.vz * dt + a[2] * half_dt2;
    n.wx = s0.wx + al[0] * dt;
    n.wy = s0.wy + al[1] * dt;
    n.wz = s0.wz + al[2] * dt;
    double th[3] = {n.wx * dt + al[0] * half_dt2, n.wy * dt + al[1] * half_dt2, n.wz * dt + al[2] * half_dt2};
    double angle = sqrt(th[0] * th[0] + th[1] * th[1] + th[2] * th[2]);
    double c, s; /* cos(angle / 2) and sin(angle / 2) / angle; the series below 1e-6 rad */
    if (angle < 1e-6) {
        c = 1 - angle * angle / 8;
        s = 0.5 - angle * angle / 48;
    } else {
        c = cos(0.5 * angle);
        s = sin(0.5 * angle) / angle;
    }
    double ex = s * th[0], ey = s * th[1], ez = s * th[2];
    n.qw = s0.qw * c - (s0.qx * ex + s0.qy * ey + s0.qz * ez);
    n.qx = s0.qw * ex + c * s0.qx + (s0.qy * ez - s0.qz * ey);
    n.qy = s0.qw * ey + c * s0.qy + (s0.qz * ex - s0.qx * ez);
    n.qz = s0.qw * ez + c * s0.qz + (s0.qx * ey - s0.qy * ex);
    normalize4(&n.qw, &n.qx, &n.qy, &n.qz);
    return commit(blk, l, off, &n, z);
}

static uint64_t kernel_paper(double *hot, span sp, const rt_globals *g, double dt, double *chk, mode m) {
    uint64_t bad = 0;
    for (size_t b = sp.b0; b < sp.b1; b++) {
        double *blk = hot + b * (RT_NFIELDS * RT_LANES);
        for (unsigned l = 0; l < RT_LANES; l++)
            bad |= paper_lane(blk, l, sp.off[l], g, dt, &chk[(b - sp.b0) * RT_LANES + l], m);
    }
    return bad;
}

/* ---- the driver ---- */

static uint64_t kernel_run(npsoff_integrator integrator, double *hot, span sp, const rt_globals *g, double dt,
                           double *chk) {
    const mode m = mode_of(g);
    switch (integrator) {
    case NPSOFF_INTEGRATOR_SEMI_IMPLICIT:
        return m == MODE_FREE     ? kernel_semi_free(hot, sp, *g, dt, chk)
               : m == MODE_LINEAR ? kernel_semi_lin(hot, sp, *g, dt, chk)
                                  : kernel_semi_quad(hot, sp, *g, dt, chk);
    case NPSOFF_INTEGRATOR_PAPER: return kernel_paper(hot, sp, g, dt, chk, m);
    case NPSOFF_INTEGRATOR_RK4:
    default:
        return m == MODE_FREE     ? kernel_rk4_free(hot, sp, *g, dt, chk)
               : m == MODE_LINEAR ? kernel_rk4_lin(hot, sp, *g, dt, chk)
                                  : kernel_rk4_quad(hot, sp, *g, dt, chk);
    }
}

/* Advances dense [lo, hi): a partial block alone, whole blocks RT_BLOCK objects at a time.
 * Marks (but does not yet move) the objects whose new state was not finite and kept their
 * old one.  Returns how many. */
static size_t advance_range(npsoff_env *env, size_t lo, size_t hi, const rt_globals *g, double dt) {
    size_t frozen = 0;
    double chk[RT_BLOCK];
    while (lo < hi) {
        span sp;
        sp.b0 = lo / RT_LANES;
        size_t start = sp.b0 * RT_LANES, end;
        if (lo != start || hi - lo < RT_LANES) {
            end = hi - start < RT_LANES ? hi : start + RT_LANES;
            sp.b1 = sp.b0 + 1;
        } else {
            size_t blocks = (hi - lo) / RT_LANES;
            if (blocks > RT_BLOCK / RT_LANES) blocks = RT_BLOCK / RT_LANES;
            sp.b1 = sp.b0 + blocks;
            end = sp.b1 * RT_LANES;
        }
        for (size_t l = 0; l < RT_LANES; l++)
            sp.off[l] = start + l >= lo && start + l < end ? 0.0 : NAN;
        if (kernel_run(env->integrator, env->hot, sp, g, dt, chk) != 0)
            for (size_t i = lo; i < end; i++) {
                uint64_t bits;
                memcpy(&bits, &chk[i - start], sizeof bits);
                if (bits) {
                    env->objects[env->dense_slot[i]].flags |= RT_FROZEN;
                    frozen++;
                }
            }
        lo = end;
    }
    return frozen;
}

/* The k-th of n cut points of [lo, hi), on a block boundary, so that two threads never write
 * the same block. */
static size_t cut(size_t lo, size_t hi, unsigned k, unsigned n) {
    if (k == 0) return lo;
    if (k >= n) return hi;
    size_t c = (lo + (hi - lo) * k / n) / RT_LANES * RT_LANES;
    return c < lo ? lo : c > hi ? hi : c;
}

static size_t round_up(size_t x) { return (x + RT_LANES - 1) / RT_LANES * RT_LANES; }
static size_t round_down(size_t x) { return x / RT_LANES * RT_LANES; }

/* The runs' whole blocks, split between the threads; the partial blocks at the ends of the
 * runs (where a block holds objects of two runs) are left to the caller, after the split
 * part, so that no block is written by two threads. */
typedef struct step_job {
    npsoff_env *env;
    double dt;
    rt_globals awake, coast;
    size_t awake_hi;           /* awake: [0, awake_hi) split, [awake_hi, nawake) left */
    size_t coast_lo, coast_hi; /* asleep: [coast_lo, coast_hi) split, the rest left */
    size_t frozen[RT_MAX_THREADS];
} step_job;

static void step_part(void *ctx, unsigned part, unsigned nparts) {
    step_job *job = ctx;
    npsoff_env *env = job->env;
    size_t n = advance_range(env, cut(0, job->awake_hi, part, nparts),
                             cut(0, job->awake_hi, part + 1, nparts), &job->awake, job->dt);
    n += advance_range(env, cut(job->coast_lo, job->coast_hi, part, nparts),
                       cut(job->coast_lo, job->coast_hi, part + 1, nparts), &job->coast, job->dt);
    job->frozen[part] = n;
}

/* The constraint pass over the bounded objects, before the kernels (keeping each one's state)
 * and after them (applying its bounds to the step it took). */
typedef struct constrain_job {
    npsoff_env *env;
    double dt;
    bool after;
} constrain_job;

static void constrain_part(void *ctx, unsigned part, unsigned nparts) {
    const constrain_job *job = ctx;
    npsoff_env *env = job->env;
    size_t lo = cut(0, env->nbounded, part, nparts), hi = cut(0, env->nbounded, part + 1, nparts);
    for (size_t i = lo; i < hi; i++) {
        uint32_t s = env->bounded[i];
        if (env->objects[s].flags & (RT_FROZEN | RT_RESTING | RT_STATIC | RT_KINEMATIC)) continue;
        if (job->after)
            rt_constrain(env, s, job->dt);
        else
            rt_constrain_begin(env, s);
    }
}

static void constrain_all(npsoff_env *env, double dt, bool after) {
    if (!env->nbounded) return;
    constrain_job job = {env, dt, after};
    if (env->pool && env->nbounded >= RT_PARALLEL_MIN)
        rt_pool_run(env->pool, constrain_part, &job);
    else
        constrain_part(&job, 0, 1);
}

/* From how many moving objects the step is split between the threads. */
static size_t parallel_min(const npsoff_env *env) {
    if (env->parallel_min) return env->parallel_min;
    switch (env->integrator) {
    case NPSOFF_INTEGRATOR_SEMI_IMPLICIT: return RT_PARALLEL_SEMI;
    case NPSOFF_INTEGRATOR_PAPER: return RT_PARALLEL_PAPER;
    case NPSOFF_INTEGRATOR_RK4:
    default: return RT_PARALLEL_RK4;
    }
}

npsoff_status npsoff_env_step(npsoff_env *env, double dt) {
    if (!env) return rt_null("the environment");
    if (!isfinite(dt) || !(dt > 0))
        return rt_fail(NPSOFF_ERR_ARGUMENT, "dt %g s: must be positive and finite", dt);
    if (env->paused) return NPSOFF_OK;
    rt_prepare(env);
    if (env->deform_armed) {
        /* An explosion changes mass properties: their resultants are summed again. */
        npsoff_status st = rt_deform_fire(env);
        if (st != NPSOFF_OK) return st;
        rt_prepare(env);
    }
    if (env->contact) {
        /* The last step's impact damage, then the contact's reservations: either may run out
         * of memory, and then nothing has moved. */
        npsoff_status st = rt_contact_fire(env);
        if (st != NPSOFF_OK) return st;
        rt_prepare(env);
        if ((st = rt_contact_before(env, dt)) != NPSOFF_OK) return st;
    }
    constrain_all(env, dt, false);
    step_job job;
    memset(&job, 0, sizeof job);
    job.env = env;
    job.dt = dt;
    job.awake = env->sums;
    size_t frozen = 0;
    if (env->pool && env->nmoving >= parallel_min(env)) {
        job.awake_hi = round_down(env->nawake);
        job.coast_lo = round_up(env->nawake) < env->nmoving ? round_up(env->nawake) : env->nmoving;
        job.coast_hi = round_down(env->nmoving) > job.coast_lo ? round_down(env->nmoving) : job.coast_lo;
        rt_pool_run(env->pool, step_part, &job);
        frozen += advance_range(env, job.awake_hi, env->nawake, &job.awake, dt);
        frozen += advance_range(env, env->nawake, job.coast_lo, &job.coast, dt);
        frozen += advance_range(env, job.coast_hi, env->nmoving, &job.coast, dt);
    } else {
        job.awake_hi = job.coast_lo = env->nawake;
        job.coast_hi = env->nmoving;
        step_part(&job, 0, 1);
    }
    for (unsigned p = 0; p < RT_MAX_THREADS; p++)
        frozen += job.frozen[p];
    /* Rare: move the newly frozen to the frozen run.  Every element a move brings to index i
     * comes from above i, so i is looked at again rather than passed. */
    if (frozen)
        for (size_t i = 0; i < env->nmoving;) {
            uint32_t s = env->dense_slot[i];
            if (env->objects[s].flags & RT_FROZEN)
                rt_place(env, s);
            else
                i++;
        }
    if (env->contact) rt_contact_after(env, dt);
    constrain_all(env, dt, true);
    env->steps++;
    env->time += dt;
    if (env->deform) rt_deform_step(env, dt);
    return NPSOFF_OK;
}

static npsoff_status frozen(const rt_object *o) {
    return rt_fail(NPSOFF_ERR_FROZEN,
                   "object '%s' is frozen: its state became non-finite (npsoff_object_unfreeze)",
                   o->name ? o->name : "");
}

npsoff_status npsoff_object_step(npsoff_env *env, npsoff_object_id id, double dt) {
    rt_object *o = rt_object_get(env, id);
    if (!o) return rt_stale("object");
    if (!isfinite(dt) || !(dt > 0))
        return rt_fail(NPSOFF_ERR_ARGUMENT, "dt %g s: must be positive and finite", dt);
    if (o->flags & RT_FROZEN) return frozen(o);
    if (env->paused || (o->flags & (RT_RESTING | RT_STATIC | RT_KINEMATIC)))
        return NPSOFF_OK; /* they do not move */
    rt_prepare(env);
    uint32_t slot = (uint32_t)(o - env->objects);
    rt_globals none;
    memset(&none, 0, sizeof none);
    size_t d = o->dense;
    if (o->flags & RT_BOUND_ANY) rt_constrain_begin(env, slot);
    if (advance_range(env, d, d + 1, (o->flags & RT_ASLEEP) ? &none : &env->sums, dt)) {
        rt_place(env, slot);
        return frozen(o);
    }
    if (o->flags & RT_BOUND_ANY) rt_constrain(env, slot, dt);
    return NPSOFF_OK;
}

/* Every kernel streams the whole hot record (RT_NFIELDS doubles: one block is one sequential
 * run of cache lines) and writes the state back (RT_NSTATE doubles); the finiteness record
 * stays in L1 and the cached resultants are only rewritten for objects whose forces changed. */
size_t npsoff_env_step_bytes_per_object(const npsoff_env *env) {
    switch (env ? env->integrator : NPSOFF_INTEGRATOR_RK4) {
    case NPSOFF_INTEGRATOR_RK4:
    case NPSOFF_INTEGRATOR_SEMI_IMPLICIT:
    case NPSOFF_INTEGRATOR_PAPER:
    default: return (RT_NFIELDS + RT_NSTATE) * sizeof(double);
    }
}
