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
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__) && \
    !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__) && !defined(OFFC_NO_CLONES)
#define RT_KERNEL __attribute__((target_clones("default", "avx2", "avx512f"))) static
#else
#define RT_KERNEL static
#endif

/* ---- the cached resultant ---- */

void rt_resum(npsoff_env *env, uint32_t slot) {
    rt_object *o = &env->objects[slot];
    double f[3] = {0, 0, 0}, t[3] = {0, 0, 0};
    if (!(o->flags & RT_ASLEEP))
        for (uint32_t s = o->force_head; s != RT_NONE; s = env->forces[s].next) {
            const rt_force *fr = &env->forces[s];
            /* Deforming forces do not push the body: deform.c fires them (this is where it
             * learns that one was added or woken, since that marked the object dirty). */
            if (fr->def.type == NPSOFF_DEFORMING) {
                rt_deform_note(env, slot, s);
                continue;
            }
            if (fr->def.asleep) continue;
            double at[3], v[3];
            rt_force_applied(fr, at, v);
            double r[3] = {at[0] - o->com[0], at[1] - o->com[1], at[2] - o->com[2]};
            f[0] += v[0], f[1] += v[1], f[2] += v[2];
            t[0] += r[1] * v[2] - r[2] * v[1];
            t[1] += r[2] * v[0] - r[0] * v[2];
            t[2] += r[0] * v[1] - r[1] * v[0];
        }
    uint32_t d = o->dense;
    env->hot[RT_FX][d] = f[0], env->hot[RT_FY][d] = f[1], env->hot[RT_FZ][d] = f[2];
    env->hot[RT_TX][d] = t[0], env->hot[RT_TY][d] = t[1], env->hot[RT_TZ][d] = t[2];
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
    }
}

/* ---- the kernels ---- */

typedef struct rt_lanes {
    double *restrict px, *restrict py, *restrict pz, *restrict vx, *restrict vy, *restrict vz;
    double *restrict qw, *restrict qx, *restrict qy, *restrict qz, *restrict wx, *restrict wy, *restrict wz;
    const double *restrict fx, *restrict fy, *restrict fz, *restrict tx, *restrict ty, *restrict tz;
    const double *restrict im;
    const double *restrict ixx, *restrict ixy, *restrict ixz, *restrict iyy, *restrict iyz, *restrict izz;
    const double *restrict jxx, *restrict jxy, *restrict jxz, *restrict jyy, *restrict jyz, *restrict jzz;
} rt_lanes;

static rt_lanes lanes_of(npsoff_env *env) {
    double **h = env->hot;
    rt_lanes l = {h[RT_PX], h[RT_PY], h[RT_PZ], h[RT_VX], h[RT_VY], h[RT_VZ], h[RT_QW], h[RT_QX], h[RT_QY],
                  h[RT_QZ], h[RT_WX], h[RT_WY], h[RT_WZ], h[RT_FX], h[RT_FY], h[RT_FZ], h[RT_TX], h[RT_TY],
                  h[RT_TZ], h[RT_IM], h[RT_IXX], h[RT_IXY], h[RT_IXZ], h[RT_IYY], h[RT_IYZ], h[RT_IZZ],
                  h[RT_JXX], h[RT_JXY], h[RT_JXZ], h[RT_JYY], h[RT_JYZ], h[RT_JZZ]};
    return l;
}

/* What one object brings to its update that the update does not change. */
typedef struct body {
    double fx, fy, fz, tx, ty, tz, im;
    double ixx, ixy, ixz, iyy, iyz, izz, jxx, jxy, jxz, jyy, jyz, jzz;
} body;

/* The state the rates depend on (position does not), and the rates. */
typedef struct dyn { double vx, vy, vz, qw, qx, qy, qz, wx, wy, wz; } dyn;
typedef struct rate { double ax, ay, az, dqw, dqx, dqy, dqz, bx, by, bz; } rate;

#define BODY_AT(h, i)                                                                                   \
    {(h).fx[i], (h).fy[i], (h).fz[i], (h).tx[i], (h).ty[i], (h).tz[i], (h).im[i], (h).ixx[i], (h).ixy[i], \
     (h).ixz[i], (h).iyy[i], (h).iyz[i], (h).izz[i], (h).jxx[i], (h).jxy[i], (h).jxz[i], (h).jyy[i],      \
     (h).jyz[i], (h).jzz[i]}

#define DYN_AT(h, i) {(h).vx[i], (h).vy[i], (h).vz[i], (h).qw[i], (h).qx[i], (h).qy[i], (h).qz[i], (h).wx[i], (h).wy[i], (h).wz[i]}

/* The drag coefficient k1 + k2 |v|.  With quad false (the caller saw k2 == 0, +0 or -0) the
 * square root is left out: k2 |v|^2 is then the same zero as k2 |v| when |v|^2 is finite (of
 * k2's sign: |v|^2 >= +0 and sqrt(+0) = +0) and the same NaN when it is not, so the result is
 * bit for bit the one with the root, one vector square root per evaluation cheaper. */
RT_INLINE double drag_of(const rt_globals *g, const dyn *s, bool quad) {
    double vv = s->vx * s->vx + s->vy * s->vy + s->vz * s->vz;
    return g->k1 + g->k2 * (quad ? sqrt(vv) : vv);
}

/* World acceleration of the centre of mass: the local resultant turned into the world frame
 * by q, then the global forces: F/m, constant force / m, drag / m, gravity.  q F q* / |q|^2
 * for RK4, whose intermediate quaternions are not unit; unit (semi-implicit and the paper's
 * Euler, whose q is always a normalised one) takes |q|^2 as 1, which saves a division. */
RT_INLINE void accel(const body *b, const rt_globals *g, const dyn *s, bool unit, bool quad, double a[3]) {
    double k = unit ? 2 : 2 / (s->qw * s->qw + s->qx * s->qx + s->qy * s->qy + s->qz * s->qz);
    double ux = s->qy * b->fz - s->qz * b->fy, uy = s->qz * b->fx - s->qx * b->fz, uz = s->qx * b->fy - s->qy * b->fx;
    double rx = b->fx + k * (s->qw * ux + (s->qy * uz - s->qz * uy));
    double ry = b->fy + k * (s->qw * uy + (s->qz * ux - s->qx * uz));
    double rz = b->fz + k * (s->qw * uz + (s->qx * uy - s->qy * ux));
    double drag = drag_of(g, s, quad);
    a[0] = b->im * (rx + g->cx - drag * s->vx) + g->gx;
    a[1] = b->im * (ry + g->cy - drag * s->vy) + g->gy;
    a[2] = b->im * (rz + g->cz - drag * s->vz) + g->gz;
}

/* Euler's equations in the object frame: I dw/dt = tau - w x (I w). */
RT_INLINE void angular(const body *b, double wx, double wy, double wz, double out[3]) {
    double lx = b->ixx * wx + b->ixy * wy + b->ixz * wz;
    double ly = b->ixy * wx + b->iyy * wy + b->iyz * wz;
    double lz = b->ixz * wx + b->iyz * wy + b->izz * wz;
    double ex = b->tx - (wy * lz - wz * ly), ey = b->ty - (wz * lx - wx * lz), ez = b->tz - (wx * ly - wy * lx);
    out[0] = b->jxx * ex + b->jxy * ey + b->jxz * ez;
    out[1] = b->jxy * ex + b->jyy * ey + b->jyz * ez;
    out[2] = b->jxz * ex + b->jyz * ey + b->jzz * ez;
}

/* dq/dt = q (0, w) / 2, w in the object frame. */
RT_INLINE void qdot(double qw, double qx, double qy, double qz, double wx, double wy, double wz, double out[4]) {
    out[0] = -0.5 * (qx * wx + qy * wy + qz * wz);
    out[1] = 0.5 * (qw * wx + (qy * wz - qz * wy));
    out[2] = 0.5 * (qw * wy + (qz * wx - qx * wz));
    out[3] = 0.5 * (qw * wz + (qx * wy - qy * wx));
}

RT_INLINE rate rates(const body *b, const rt_globals *g, const dyn *s, bool quad) {
    double a[3], dq[4], w[3];
    accel(b, g, s, false, quad, a);
    qdot(s->qw, s->qx, s->qy, s->qz, s->wx, s->wy, s->wz, dq);
    angular(b, s->wx, s->wy, s->wz, w);
    rate r = {a[0], a[1], a[2], dq[0], dq[1], dq[2], dq[3], w[0], w[1], w[2]};
    return r;
}

RT_INLINE dyn advance(const dyn *s, const rate *k, double h) {
    dyn n = {s->vx + h * k->ax,  s->vy + h * k->ay,  s->vz + h * k->az,  s->qw + h * k->dqw, s->qx + h * k->dqx,
             s->qy + h * k->dqy, s->qz + h * k->dqz, s->wx + h * k->bx, s->wy + h * k->by, s->wz + h * k->bz};
    return n;
}

/* The new state of one object, before it is kept or refused. */
typedef struct next { double px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz; } next;

/* Keeps the new state if it is finite, else the old one, without a branch: z = sum - sum is
 * +0 exactly when every value is finite and NaN otherwise, and a NaN has bit 62 set.  (A sum
 * of finite values that overflows counts as non-finite too; such a state is lost anyway.)
 * The choice is a select the vectoriser turns into one blend a field (a masked move with
 * AVX-512), not a branch.  Writes z for the caller, who finds the frozen objects from it, and
 * returns its bits. */
RT_INLINE uint64_t commit(const rt_lanes *h, size_t i, const next *n, double *z_out) {
    double sum = n->px + n->py + n->pz + n->vx + n->vy + n->vz + n->qw + n->qx + n->qy + n->qz + n->wx + n->wy + n->wz;
    double z = sum - sum;
    uint64_t zb;
    memcpy(&zb, &z, sizeof zb);
    const bool keep = z == 0;
#define RT_PICK(field)                                  \
    do {                                                \
        double o = h->field[i];                         \
        h->field[i] = keep ? n->field : o;              \
    } while (0)
    RT_PICK(px);
    RT_PICK(py);
    RT_PICK(pz);
    RT_PICK(vx);
    RT_PICK(vy);
    RT_PICK(vz);
    RT_PICK(qw);
    RT_PICK(qx);
    RT_PICK(qy);
    RT_PICK(qz);
    RT_PICK(wx);
    RT_PICK(wy);
    RT_PICK(wz);
#undef RT_PICK
    *z_out = z;
    return zb;
}

RT_INLINE void normalize4(double *w, double *x, double *y, double *z) {
    double r = 1 / sqrt(*w * *w + *x * *x + *y * *y + *z * *z);
    *w *= r, *x *= r, *y *= r, *z *= r;
}

/* Each kernel's loop is written once, as an inlined body taking quad (is there quadratic
 * drag, see drag_of) as a constant, and compiled twice: the test is made once per block, not
 * per object, and each loop stays branch-free. */
#define RT_KERNEL_PAIR(name, body)                                                                     \
    RT_KERNEL uint64_t name##_lin(rt_lanes h, size_t lo, size_t hi, rt_globals g, double dt,              \
                                  double *restrict chk) {                                               \
        return body(h, lo, hi, &g, dt, chk, false);                                                     \
    }                                                                                                   \
    RT_KERNEL uint64_t name##_quad(rt_lanes h, size_t lo, size_t hi, rt_globals g, double dt,             \
                                   double *restrict chk) {                                              \
        return body(h, lo, hi, &g, dt, chk, true);                                                      \
    }

/* Classical RK4 over (p, v, q, w).  For constant acceleration it is exact: the stage
 * velocities average to v0 + a dt / 2. */
RT_INLINE uint64_t rk4_loop(rt_lanes h, size_t lo, size_t hi, const rt_globals *g, double dt, double *restrict chk,
                            bool quad) {
    const double half = 0.5 * dt, sixth = dt / 6;
    uint64_t bad = 0;
    for (size_t i = lo; i < hi; i++) {
        const body b = BODY_AT(h, i);
        const dyn s0 = DYN_AT(h, i);
        const rate k1 = rates(&b, g, &s0, quad);
        const dyn s1 = advance(&s0, &k1, half);
        const rate k2 = rates(&b, g, &s1, quad);
        const dyn s2 = advance(&s0, &k2, half);
        const rate k3 = rates(&b, g, &s2, quad);
        const dyn s3 = advance(&s0, &k3, dt);
        const rate k4 = rates(&b, g, &s3, quad);
        next n;
        n.px = h.px[i] + sixth * ((s0.vx + s3.vx) + 2 * (s1.vx + s2.vx));
        n.py = h.py[i] + sixth * ((s0.vy + s3.vy) + 2 * (s1.vy + s2.vy));
        n.pz = h.pz[i] + sixth * ((s0.vz + s3.vz) + 2 * (s1.vz + s2.vz));
        n.vx = s0.vx + sixth * ((k1.ax + k4.ax) + 2 * (k2.ax + k3.ax));
        n.vy = s0.vy + sixth * ((k1.ay + k4.ay) + 2 * (k2.ay + k3.ay));
        n.vz = s0.vz + sixth * ((k1.az + k4.az) + 2 * (k2.az + k3.az));
        n.qw = s0.qw + sixth * ((k1.dqw + k4.dqw) + 2 * (k2.dqw + k3.dqw));
        n.qx = s0.qx + sixth * ((k1.dqx + k4.dqx) + 2 * (k2.dqx + k3.dqx));
        n.qy = s0.qy + sixth * ((k1.dqy + k4.dqy) + 2 * (k2.dqy + k3.dqy));
        n.qz = s0.qz + sixth * ((k1.dqz + k4.dqz) + 2 * (k2.dqz + k3.dqz));
        n.wx = s0.wx + sixth * ((k1.bx + k4.bx) + 2 * (k2.bx + k3.bx));
        n.wy = s0.wy + sixth * ((k1.by + k4.by) + 2 * (k2.by + k3.by));
        n.wz = s0.wz + sixth * ((k1.bz + k4.bz) + 2 * (k2.bz + k3.bz));
        normalize4(&n.qw, &n.qx, &n.qy, &n.qz);
        bad |= commit(&h, i, &n, &chk[i - lo]);
    }
    return bad;
}
RT_KERNEL_PAIR(kernel_rk4, rk4_loop)

/* Semi-implicit Euler: the velocities from the old state, then the positions from the new
 * velocities; the orientation moves by the new angular velocity, q + dt q (0, w1) / 2,
 * normalised. */
RT_INLINE uint64_t semi_loop(rt_lanes h, size_t lo, size_t hi, const rt_globals *g, double dt, double *restrict chk,
                             bool quad) {
    const double hdt = 0.5 * dt;
    uint64_t bad = 0;
    for (size_t i = lo; i < hi; i++) {
        const body b = BODY_AT(h, i);
        const dyn s0 = DYN_AT(h, i);
        double a[3], al[3];
        accel(&b, g, &s0, true, quad, a);
        angular(&b, s0.wx, s0.wy, s0.wz, al);
        next n;
        n.vx = s0.vx + dt * a[0];
        n.vy = s0.vy + dt * a[1];
        n.vz = s0.vz + dt * a[2];
        n.px = h.px[i] + dt * n.vx;
        n.py = h.py[i] + dt * n.vy;
        n.pz = h.pz[i] + dt * n.vz;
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
        bad |= commit(&h, i, &n, &chk[i - lo]);
    }
    return bad;
}
RT_KERNEL_PAIR(kernel_semi, semi_loop)

/* The paper's modified Euler as printed: v1 = v0 + a dt, p1 = p0 + v1 dt + a dt^2 / 2, and the
 * same for rotation in the object frame: w1 = w0 + alpha dt, theta = w1 dt + alpha dt^2 / 2,
 * q1 = q0 exp(theta) (an exact turn by |theta| about theta).  sin and cos are library calls,
 * so this loop stays scalar; it exists to compare with the paper, not to be fast. */
static uint64_t kernel_paper(rt_lanes h, size_t lo, size_t hi, const rt_globals *g, double dt, double *restrict chk) {
    const bool quad = g->k2 != 0;
    const double half_dt2 = 0.5 * dt * dt;
    uint64_t bad = 0;
    for (size_t i = lo; i < hi; i++) {
        const body b = BODY_AT(h, i);
        const dyn s0 = DYN_AT(h, i);
        double a[3], al[3];
        accel(&b, g, &s0, true, quad, a);
        angular(&b, s0.wx, s0.wy, s0.wz, al);
        next n;
        n.vx = s0.vx + a[0] * dt;
        n.vy = s0.vy + a[1] * dt;
        n.vz = s0.vz + a[2] * dt;
        n.px = h.px[i] + n.vx * dt + a[0] * half_dt2;
        n.py = h.py[i] + n.vy * dt + a[1] * half_dt2;
        n.pz = h.pz[i] + n.vz * dt + a[2] * half_dt2;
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
        bad |= commit(&h, i, &n, &chk[i - lo]);
    }
    return bad;
}

/* ---- the driver ---- */

static uint64_t kernel_run(npsoff_integrator integrator, rt_lanes h, size_t lo, size_t hi, const rt_globals *g,
                           double dt, double *chk) {
    const bool quad = g->k2 != 0;
    switch (integrator) {
    case NPSOFF_INTEGRATOR_SEMI_IMPLICIT:
        return quad ? kernel_semi_quad(h, lo, hi, *g, dt, chk) : kernel_semi_lin(h, lo, hi, *g, dt, chk);
    case NPSOFF_INTEGRATOR_PAPER: return kernel_paper(h, lo, hi, g, dt, chk);
    case NPSOFF_INTEGRATOR_RK4:
    default: return quad ? kernel_rk4_quad(h, lo, hi, *g, dt, chk) : kernel_rk4_lin(h, lo, hi, *g, dt, chk);
    }
}

/* Advances dense [lo, hi) block by block; marks (but does not yet move) the objects whose new
 * state was not finite and kept their old one.  Returns how many. */
static size_t advance_range(npsoff_env *env, size_t lo, size_t hi, const rt_globals *g, double dt) {
    rt_lanes h = lanes_of(env);
    size_t frozen = 0;
    double chk[RT_BLOCK];
    for (size_t b = lo; b < hi; b += RT_BLOCK) {
        size_t e = hi - b < RT_BLOCK ? hi : b + RT_BLOCK;
        if (kernel_run(env->integrator, h, b, e, g, dt, chk) == 0) continue;
        for (size_t i = b; i < e; i++) {
            uint64_t bits;
            memcpy(&bits, &chk[i - b], sizeof bits);
            if (bits) {
                env->objects[env->dense_slot[i]].flags |= RT_FROZEN;
                frozen++;
            }
        }
    }
    return frozen;
}

/* The k-th of n cut points of [lo, hi), on a multiple of 8 (one cache line of doubles) so
 * that two threads never write the same line. */
static size_t cut(size_t lo, size_t hi, unsigned k, unsigned n) {
    if (k == 0) return lo;
    if (k >= n) return hi;
    size_t c = (lo + (hi - lo) * k / n) & ~(size_t)7;
    return c < lo ? lo : c > hi ? hi : c;
}

typedef struct step_job {
    npsoff_env *env;
    double dt;
    rt_globals awake, coast;
    size_t frozen[RT_MAX_THREADS];
} step_job;

static void step_part(void *ctx, unsigned part, unsigned nparts) {
    step_job *job = ctx;
    npsoff_env *env = job->env;
    size_t n = advance_range(env, cut(0, env->nawake, part, nparts), cut(0, env->nawake, part + 1, nparts),
                             &job->awake, job->dt);
    n += advance_range(env, cut(env->nawake, env->nmoving, part, nparts),
                       cut(env->nawake, env->nmoving, part + 1, nparts), &job->coast, job->dt);
    job->frozen[part] = n;
}

static void constrain_part(void *ctx, unsigned part, unsigned nparts) {
    npsoff_env *env = ctx;
    size_t lo = cut(0, env->nbounded, part, nparts), hi = cut(0, env->nbounded, part + 1, nparts);
    for (size_t i = lo; i < hi; i++) {
        uint32_t s = env->bounded[i];
        if (!(env->objects[s].flags & RT_FROZEN)) rt_constrain(env, s);
    }
}

npsoff_status npsoff_env_step(npsoff_env *env, double dt) {
    if (!env || !isfinite(dt) || !(dt > 0)) return NPSOFF_ERR_ARGUMENT;
    if (env->paused) return NPSOFF_OK;
    rt_prepare(env);
    if (env->deform_armed) {
        /* An explosion changes mass properties: their resultants are summed again. */
        npsoff_status st = rt_deform_fire(env);
        if (st != NPSOFF_OK) return st;
        rt_prepare(env);
    }
    step_job job;
    memset(&job, 0, sizeof job);
    job.env = env;
    job.dt = dt;
    job.awake = env->sums;
    bool parallel = env->pool && env->nmoving >= RT_PARALLEL_MIN;
    if (parallel)
        rt_pool_run(env->pool, step_part, &job);
    else
        step_part(&job, 0, 1);
    size_t frozen = 0;
    for (unsigned p = 0; p < RT_MAX_THREADS; p++) frozen += job.frozen[p];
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
    if (env->nbounded) {
        if (env->pool && env->nbounded >= RT_PARALLEL_MIN)
            rt_pool_run(env->pool, constrain_part, env);
        else
            constrain_part(env, 0, 1);
    }
    env->steps++;
    env->time += dt;
    if (env->deform) rt_deform_step(env, dt);
    return NPSOFF_OK;
}

npsoff_status npsoff_object_step(npsoff_env *env, npsoff_object_id id, double dt) {
    rt_object *o = rt_object_get(env, id);
    if (!o) return NPSOFF_ERR_STALE;
    if (!isfinite(dt) || !(dt > 0)) return NPSOFF_ERR_ARGUMENT;
    if (o->flags & RT_FROZEN) return NPSOFF_ERR_FROZEN;
    if (env->paused) return NPSOFF_OK;
    rt_prepare(env);
    uint32_t slot = (uint32_t)(o - env->objects);
    rt_globals none;
    memset(&none, 0, sizeof none);
    size_t d = o->dense;
    if (advance_range(env, d, d + 1, (o->flags & RT_ASLEEP) ? &none : &env->sums, dt)) {
        rt_place(env, slot);
        return NPSOFF_ERR_FROZEN;
    }
    if (o->flags & RT_BOUND_ANY) rt_constrain(env, slot);
    return NPSOFF_OK;
}

/* Every kernel reads the whole hot record (RT_NFIELDS doubles) and writes the state back
 * (RT_NSTATE doubles); the finiteness record stays in L1 and the cached resultants are only
 * rewritten for objects whose forces changed. */
size_t npsoff_env_step_bytes_per_object(const npsoff_env *env) {
    switch (env ? env->integrator : NPSOFF_INTEGRATOR_RK4) {
    case NPSOFF_INTEGRATOR_RK4:
    case NPSOFF_INTEGRATOR_SEMI_IMPLICIT:
    case NPSOFF_INTEGRATOR_PAPER:
    default: return (RT_NFIELDS + RT_NSTATE) * sizeof(double);
    }
}
