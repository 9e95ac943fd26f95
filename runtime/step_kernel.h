/* step_kernel.h - the RK4 and semi-implicit kernels of step.c for one instruction set,
 * written with explicit vectors of KW doubles (GCC's and Clang's vector extension; KW = 1 is
 * plain scalars): step.c includes it once per variant with
 *   KW       lanes a vector (1, 2, 4 or 8; RT_LANES / KW vectors a block field)
 *   KV, KM   the vector of doubles and the vector of 64-bit masks (double and uint64_t for 1)
 *   KSUF     the variant's name, pasted onto the functions' names
 *   KTARGET  its target attribute (or nothing)
 *   KSQRT(x) the lanes' square roots
 *   KMASK(c) a comparison's result as a KM of all ones or zeros
 * and, for a variant whose masked stores are cheap, KKEEP_DECL(z) and KSTORE_KEEP(p, v): store
 * v at p in the lanes where z is 0 (AVX-512's k-masks; AVX2's vmaskmovpd is microcoded on AMD,
 * so AVX2 and SSE2 blend the old value in with bit operations and store every lane).
 * It undefines them all at its end.
 *
 * Why not the vectoriser over a loop of lanes (as before): with AVX2 GCC turned the
 * finite-or-old choice into vmaskmovpd stores, microcoded on AMD and a dozen cycles each,
 * which made the AVX2 kernels 3-5x slower than AVX-512's rather than 2x, and for SSE2 it did
 * not vectorise at all.  Written out, every variant is one vector a KW lanes of a field, the
 * choice is bit operations and a store, and the arithmetic is the same expression tree in
 * every variant, operation for operation, so the variants give the same bits.
 *
 * Every expression below is the one the scalar formula of docs/runtime.md gives, in the same
 * order of operations; what changes between variants is only how many lanes an operation
 * covers. */

#define KCAT2(a, b) a##_##b
#define KCAT(a, b) KCAT2(a, b)
#define KN(name) KCAT(name, KSUF)

/* One KW-lane slice of field f of a block (the block is 64-byte aligned and l a multiple of
 * KW, so the slice is aligned). */
#define KF(blk, f, l) (*(KV *)(void *)&(blk)[(f)*RT_LANES + (l)])
#define KFC(blk, f, l) (*(const KV *)(const void *)&(blk)[(f)*RT_LANES + (l)])

typedef struct KN(kbody) {
    KV ax, ay, az, bx, by, bz, gx, gy, gz, im;
} KN(kbody);

typedef struct KN(kdyn) {
    KV vx, vy, vz, qw, qx, qy, qz, wx, wy, wz;
} KN(kdyn);

typedef struct KN(krate) {
    KV ax, ay, az, dqw, dqx, dqy, dqz, bx, by, bz;
} KN(krate); /* dq: twice q' */

KTARGET RT_INLINE KN(kbody) KN(kbody_at)(const double *blk, unsigned l, mode m) {
    KN(kbody) b;
    b.ax = KFC(blk, RT_AX, l), b.ay = KFC(blk, RT_AY, l), b.az = KFC(blk, RT_AZ, l);
    b.bx = KFC(blk, RT_BX, l), b.by = KFC(blk, RT_BY, l), b.bz = KFC(blk, RT_BZ, l);
    b.gx = KFC(blk, RT_GX, l), b.gy = KFC(blk, RT_GY, l), b.gz = KFC(blk, RT_GZ, l);
    if (m == MODE_FREE)
        memset(&b.im, 0, sizeof b.im); /* not read: the free kernel uses no 1 / m */
    else
        b.im = KFC(blk, RT_IM, l);
    return b;
}

KTARGET RT_INLINE KN(kdyn) KN(kdyn_at)(const double *blk, unsigned l) {
    KN(kdyn) s;
    s.vx = KFC(blk, RT_VX, l), s.vy = KFC(blk, RT_VY, l), s.vz = KFC(blk, RT_VZ, l);
    s.qw = KFC(blk, RT_QW, l), s.qx = KFC(blk, RT_QX, l), s.qy = KFC(blk, RT_QY, l),
    s.qz = KFC(blk, RT_QZ, l);
    s.wx = KFC(blk, RT_WX, l), s.wy = KFC(blk, RT_WY, l), s.wz = KFC(blk, RT_WZ, l);
    return s;
}

/* step.c's accel: the resultant turned into the world by q (q a q* / |q|^2, or with |q|^2
 * taken as 1 when unit), then constant force / m, drag / m and gravity. */
KTARGET RT_INLINE void KN(kaccel)(const KN(kbody) * b, const rt_globals *g, const KN(kdyn) * s, bool unit,
                                  mode m, KV a[3]) {
    KV ux = s->qy * b->az - s->qz * b->ay, uy = s->qz * b->ax - s->qx * b->az,
       uz = s->qx * b->ay - s->qy * b->ax;
    KV tx = s->qw * ux + (s->qy * uz - s->qz * uy), ty = s->qw * uy + (s->qz * ux - s->qx * uz),
       tz = s->qw * uz + (s->qx * uy - s->qy * ux);
    KV rx, ry, rz;
    if (unit) {
        rx = b->ax + 2 * tx, ry = b->ay + 2 * ty, rz = b->az + 2 * tz;
    } else {
        KV k = 2 / (s->qw * s->qw + s->qx * s->qx + s->qy * s->qy + s->qz * s->qz);
        rx = b->ax + k * tx, ry = b->ay + k * ty, rz = b->az + k * tz;
    }
    if (m == MODE_FREE) {
        a[0] = rx + g->gx;
        a[1] = ry + g->gy;
        a[2] = rz + g->gz;
        return;
    }
    KV vv = s->vx * s->vx + s->vy * s->vy + s->vz * s->vz;
    KV drag = g->k1 + g->k2 * (m == MODE_QUADRATIC ? KSQRT(vv) : vv);
    a[0] = (rx + b->im * (g->cx - drag * s->vx)) + g->gx;
    a[1] = (ry + b->im * (g->cy - drag * s->vy)) + g->gy;
    a[2] = (rz + b->im * (g->cz - drag * s->vz)) + g->gz;
}

/* Euler's equations in the principal frame (step.c's angular). */
KTARGET RT_INLINE void KN(kangular)(const KN(kbody) * b, KV wx, KV wy, KV wz, KV out[3]) {
    out[0] = b->bx + b->gx * (wy * wz);
    out[1] = b->by + b->gy * (wz * wx);
    out[2] = b->bz + b->gz * (wx * wy);
}

KTARGET RT_INLINE KN(krate) KN(krates)(const KN(kbody) * b, const rt_globals *g, const KN(kdyn) * s, mode m) {
    KV a[3], w[3];
    KN(kaccel)(b, g, s, false, m, a);
    KN(kangular)(b, s->wx, s->wy, s->wz, w);
    KN(krate) r;
    r.ax = a[0], r.ay = a[1], r.az = a[2];
    /* twice dq/dt: q (0, w) */
    r.dqw = -(s->qx * s->wx + s->qy * s->wy + s->qz * s->wz);
    r.dqx = s->qw * s->wx + (s->qy * s->wz - s->qz * s->wy);
    r.dqy = s->qw * s->wy + (s->qz * s->wx - s->qx * s->wz);
    r.dqz = s->qw * s->wz + (s->qx * s->wy - s->qy * s->wx);
    r.bx = w[0], r.by = w[1], r.bz = w[2];
    return r;
}

/* s + h k, with hq = h / 2 for the quaternion (k holds twice its rate). */
KTARGET RT_INLINE KN(kdyn) KN(kadvance)(const KN(kdyn) * s, const KN(krate) * k, double h, double hq) {
    KN(kdyn) n;
    n.vx = s->vx + h * k->ax, n.vy = s->vy + h * k->ay, n.vz = s->vz + h * k->az;
    n.qw = s->qw + hq * k->dqw, n.qx = s->qx + hq * k->dqx, n.qy = s->qy + hq * k->dqy;
    n.qz = s->qz + hq * k->dqz;
    n.wx = s->wx + h * k->bx, n.wy = s->wy + h * k->by, n.wz = s->wz + h * k->bz;
    return n;
}

/* The new state, before it is kept or refused. */
typedef struct KN(knext) {
    KV px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz;
} KN(knext);

KTARGET RT_INLINE void KN(knormalize)(KN(knext) * n) {
    KV r = 1 / KSQRT(n->qw * n->qw + n->qx * n->qx + n->qy * n->qy + n->qz * n->qz);
    n->qw *= r, n->qx *= r, n->qy *= r, n->qz *= r;
}

/* The lanes of a commit where some new value is not finite or the lane is outside the span
 * (z, in chk, not 0): each field keeps its old value there and takes the new one elsewhere.
 * Out of line and cold: a state that stops being finite and a run's partial first or last
 * block are rare, and the common block then stores its new state with no old value read, no
 * blend and no mask. */
KTARGET __attribute__((noinline, cold)) static void KN(kcommit_some)(double *blk, unsigned l,
                                                                     const KN(knext) * n, const double *zp) {
    KV z;
    memcpy(&z, zp, sizeof z);
#ifdef KSTORE_KEEP
    /* A variant with cheap masked stores (AVX-512) stores the new values where z is 0. */
    KKEEP_DECL(z);
#define KPICK(field, name) KSTORE_KEEP(&KF(blk, field, l), n->name)
#else
    const KM keep = KMASK(z == 0);
#define KPICK(field, name)                                                                                   \
    do {                                                                                                     \
        KM o_, v_;                                                                                           \
        memcpy(&o_, &KF(blk, field, l), sizeof o_);                                                          \
        memcpy(&v_, &n->name, sizeof v_);                                                                    \
        v_ = (v_ & keep) | (o_ & ~keep);                                                                     \
        memcpy(&KF(blk, field, l), &v_, sizeof v_);                                                          \
    } while (0)
#endif
    KPICK(RT_PX, px);
    KPICK(RT_PY, py);
    KPICK(RT_PZ, pz);
    KPICK(RT_VX, vx);
    KPICK(RT_VY, vy);
    KPICK(RT_VZ, vz);
    KPICK(RT_QW, qw);
    KPICK(RT_QX, qx);
    KPICK(RT_QY, qy);
    KPICK(RT_QZ, qz);
    KPICK(RT_WX, wx);
    KPICK(RT_WY, wy);
    KPICK(RT_WZ, wz);
#undef KPICK
}

/* step.c's commit: keeps the new state where it is finite and the lane in the span (off 0),
 * the old one elsewhere; writes z = sum - sum for the caller and returns its bits.  z is +0
 * in every lane of nearly every call: then the new state is stored as it is (one test and a
 * branch the processor predicts, where a blend of the old value cost a load and three bit
 * operations a field, a third of the semi-implicit step), and chk gets zeros (z's bits). */
KTARGET RT_INLINE KM KN(kcommit)(double *blk, unsigned l, KV off, const KN(knext) * n, double *z_out) {
    KV sum = ((n->px + n->py) + (n->pz + n->vx)) + ((n->vy + n->vz) + (n->qw + n->qx)) +
             (((n->qy + n->qz) + (n->wx + n->wy)) + (n->wz + off));
    KV z = sum - sum;
    KM zb;
    memcpy(&zb, &z, sizeof zb);
    if (__builtin_expect(KALL_ZERO(z, zb), 1)) {
        KF(blk, RT_PX, l) = n->px, KF(blk, RT_PY, l) = n->py, KF(blk, RT_PZ, l) = n->pz;
        KF(blk, RT_VX, l) = n->vx, KF(blk, RT_VY, l) = n->vy, KF(blk, RT_VZ, l) = n->vz;
        KF(blk, RT_QW, l) = n->qw, KF(blk, RT_QX, l) = n->qx, KF(blk, RT_QY, l) = n->qy;
        KF(blk, RT_QZ, l) = n->qz;
        KF(blk, RT_WX, l) = n->wx, KF(blk, RT_WY, l) = n->wy, KF(blk, RT_WZ, l) = n->wz;
        const KV zero = {0};
        memcpy(z_out, &zero, sizeof zero);
        memset(&zb, 0, sizeof zb);
    } else {
        memcpy(z_out, &z, sizeof z);
        const KN(knext) copy = *n; /* only here does the new state go through memory */
        KN(kcommit_some)(blk, l, &copy, z_out);
    }
    return zb;
}

/* Classical RK4 over (p, v, q, w) on KW lanes: step.c's formula, with each sum of the last
 * line taken as soon as its terms exist (the same sums, so the same bits), so that fewer
 * values stay live across the four evaluations. */
KTARGET RT_INLINE KM KN(krk4)(double *blk, unsigned l, KV off, const rt_globals *g, double dt, double *z,
                              mode m) {
    const double half = 0.5 * dt, quarter = 0.5 * half, sixth = dt / 6, twelfth = 0.5 * sixth;
    const KN(kbody) b = KN(kbody_at)(blk, l, m);
    const KN(kdyn) s0 = KN(kdyn_at)(blk, l);
    const KN(krate) k1 = KN(krates)(&b, g, &s0, m);
    const KN(kdyn) s1 = KN(kadvance)(&s0, &k1, half, quarter);
    const KN(krate) k2 = KN(krates)(&b, g, &s1, m);
    const KN(kdyn) s2 = KN(kadvance)(&s0, &k2, half, quarter);
    const KV v12x = s1.vx + s2.vx, v12y = s1.vy + s2.vy, v12z = s1.vz + s2.vz;
    const KN(krate) k3 = KN(krates)(&b, g, &s2, m);
    const KN(kdyn) s3 = KN(kadvance)(&s0, &k3, dt, half);
    KN(krate) k23;
    k23.ax = k2.ax + k3.ax, k23.ay = k2.ay + k3.ay, k23.az = k2.az + k3.az;
    k23.dqw = k2.dqw + k3.dqw, k23.dqx = k2.dqx + k3.dqx, k23.dqy = k2.dqy + k3.dqy,
    k23.dqz = k2.dqz + k3.dqz;
    k23.bx = k2.bx + k3.bx, k23.by = k2.by + k3.by, k23.bz = k2.bz + k3.bz;
    const KN(krate) k4 = KN(krates)(&b, g, &s3, m);
    KN(knext) n;
    n.px = KFC(blk, RT_PX, l) + sixth * ((s0.vx + s3.vx) + 2 * v12x);
    n.py = KFC(blk, RT_PY, l) + sixth * ((s0.vy + s3.vy) + 2 * v12y);
    n.pz = KFC(blk, RT_PZ, l) + sixth * ((s0.vz + s3.vz) + 2 * v12z);
    n.vx = s0.vx + sixth * ((k1.ax + k4.ax) + 2 * k23.ax);
    n.vy = s0.vy + sixth * ((k1.ay + k4.ay) + 2 * k23.ay);
    n.vz = s0.vz + sixth * ((k1.az + k4.az) + 2 * k23.az);
    n.qw = s0.qw + twelfth * ((k1.dqw + k4.dqw) + 2 * k23.dqw);
    n.qx = s0.qx + twelfth * ((k1.dqx + k4.dqx) + 2 * k23.dqx);
    n.qy = s0.qy + twelfth * ((k1.dqy + k4.dqy) + 2 * k23.dqy);
    n.qz = s0.qz + twelfth * ((k1.dqz + k4.dqz) + 2 * k23.dqz);
    n.wx = s0.wx + sixth * ((k1.bx + k4.bx) + 2 * k23.bx);
    n.wy = s0.wy + sixth * ((k1.by + k4.by) + 2 * k23.by);
    n.wz = s0.wz + sixth * ((k1.bz + k4.bz) + 2 * k23.bz);
    KN(knormalize)(&n);
    return KN(kcommit)(blk, l, off, &n, z);
}

/* Semi-implicit Euler on KW lanes (step.c's semi_lane). */
KTARGET RT_INLINE KM KN(ksemi)(double *blk, unsigned l, KV off, const rt_globals *g, double dt, double *z,
                               mode m) {
    const double hdt = 0.5 * dt;
    const KN(kbody) b = KN(kbody_at)(blk, l, m);
    const KN(kdyn) s0 = KN(kdyn_at)(blk, l);
    KV a[3], al[3];
    KN(kaccel)(&b, g, &s0, true, m, a);
    KN(kangular)(&b, s0.wx, s0.wy, s0.wz, al);
    KN(knext) n;
    n.vx = s0.vx + dt * a[0];
    n.vy = s0.vy + dt * a[1];
    n.vz = s0.vz + dt * a[2];
    n.px = KFC(blk, RT_PX, l) + dt * n.vx;
    n.py = KFC(blk, RT_PY, l) + dt * n.vy;
    n.pz = KFC(blk, RT_PZ, l) + dt * n.vz;
    n.wx = s0.wx + dt * al[0];
    n.wy = s0.wy + dt * al[1];
    n.wz = s0.wz + dt * al[2];
    n.qw = s0.qw - hdt * (s0.qx * n.wx + s0.qy * n.wy + s0.qz * n.wz);
    n.qx = s0.qx + hdt * (s0.qw * n.wx + (s0.qy * n.wz - s0.qz * n.wy));
    n.qy = s0.qy + hdt * (s0.qw * n.wy + (s0.qz * n.wx - s0.qx * n.wz));
    n.qz = s0.qz + hdt * (s0.qw * n.wz + (s0.qx * n.wy - s0.qy * n.wx));
    KN(knormalize)(&n);
    return KN(kcommit)(blk, l, off, &n, z);
}

/* The loop over blocks [b0, b1): RT_LANES / KW slices a block. */
#define KLOOP(kname, lanefn)                                                                                 \
    KTARGET RT_INLINE uint64_t KN(kname##_loop)(double *restrict hot, span sp, const rt_globals *g,          \
                                                double dt, double *restrict chk, mode m) {                   \
        KM bad;                                                                                              \
        memset(&bad, 0, sizeof bad);                                                                         \
        KV off[RT_LANES / KW];                                                                               \
        memcpy(off, sp.off, sizeof off);                                                                     \
        for (size_t b = sp.b0; b < sp.b1; b++) {                                                             \
            double *restrict blk = hot + b * (RT_NFIELDS * RT_LANES);                                        \
            double *restrict z = chk + (b - sp.b0) * RT_LANES;                                               \
            prefetch_ahead(blk);                                                                             \
            _Pragma("GCC unroll 8") for (unsigned l = 0; l < RT_LANES; l += KW) bad |=                       \
                lanefn(blk, l, off[l / KW], g, dt, &z[l], m);                                                \
        }                                                                                                    \
        uint64_t lanes[KW], any = 0;                                                                         \
        memcpy(lanes, &bad, sizeof lanes);                                                                   \
        for (unsigned k = 0; k < KW; k++)                                                                    \
            any |= lanes[k];                                                                                 \
        return any;                                                                                          \
    }                                                                                                        \
    KTARGET static uint64_t KN(kname##_free)(double *restrict hot, span sp, rt_globals g, double dt,         \
                                             double *restrict chk) {                                         \
        return KN(kname##_loop)(hot, sp, &g, dt, chk, MODE_FREE);                                            \
    }                                                                                                        \
    KTARGET static uint64_t KN(kname##_lin)(double *restrict hot, span sp, rt_globals g, double dt,          \
                                            double *restrict chk) {                                          \
        return KN(kname##_loop)(hot, sp, &g, dt, chk, MODE_LINEAR);                                          \
    }                                                                                                        \
    KTARGET static uint64_t KN(kname##_quad)(double *restrict hot, span sp, rt_globals g, double dt,         \
                                             double *restrict chk) {                                         \
        return KN(kname##_loop)(hot, sp, &g, dt, chk, MODE_QUADRATIC);                                       \
    }

KLOOP(kernel_rk4, KN(krk4))
KLOOP(kernel_semi, KN(ksemi))

#undef KLOOP
#undef KF
#undef KFC
#undef KN
#undef KCAT
#undef KCAT2

/* The variant's parameters too: the next variant defines its own. */
#undef KSUF
#undef KTARGET
#undef KW
#undef KV
#undef KM
#undef KSQRT
#undef KMASK
#undef KKEEP_DECL
#undef KSTORE_KEEP
#undef KALL_ZERO
