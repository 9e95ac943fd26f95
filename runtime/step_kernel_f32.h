/* step_kernel_f32.h - the semi-implicit and RK4 kernels of step.c in float32, for the
 * single-precision option (docs/runtime.md, "Single precision"), written with explicit vectors
 * of FW floats over the float32 copy of the hot record (rt_single: the same blocks of RT_LANES
 * objects, a field's eight floats side by side, 32 bytes).  step.c includes it once per
 * variant with
 *   FW       lanes a vector (1, 4 or 8; RT_LANES / FW vectors a block field)
 *   FV, FM   the vector of floats and of 32-bit masks (float and uint32_t for 1)
 *   FSUF     the variant's name, pasted onto the functions' names
 *   FTARGET  its target attribute (or nothing)
 *   FSQRT(x) the lanes' square roots
 *   FMASK(c) a comparison's result as an FM of all ones or zeros
 *   FALL_ZERO(z, zb)  whether every lane of z (zb its bits) is +0
 * and undefines them at its end.
 *
 * These are step_kernel.h's kernels, the same expression trees operation for operation, on
 * floats: every operation an IEEE-754 single-precision add, multiply, divide or square root,
 * correctly rounded in every width, with contraction off, so every variant gives the same
 * bits.  Kept apart from step_kernel.h (rather than that header made generic over the element
 * type) so that the double kernels, the reference, stay exactly as they were.  What differs
 * is the shape: with eight floats a vector (AVX2 and AVX-512, which use 256-bit vectors here)
 * a block field is one vector, and the loop steps two blocks at a time; with four (SSE2) the
 * two halves of a block.  The new state is kept where finite with the predicted branch of
 * step_kernel.h's non-AVX-512 variants (a block's 8 floats are a ymm vector, whose masked
 * store would need AVX-512VL). */

#define FCAT2(a, b) a##_##b
#define FCAT(a, b) FCAT2(a, b)
#define FN(name) FCAT(name, FSUF)

#define FF(blk, f, l) (*(FV *)(void *)&(blk)[(f)*RT_LANES + (l)])
#define FFC(blk, f, l) (*(const FV *)(const void *)&(blk)[(f)*RT_LANES + (l)])

typedef struct FN(fbody) {
    FV ax, ay, az, bx, by, bz, gx, gy, gz, im;
} FN(fbody);

typedef struct FN(fdyn) {
    FV vx, vy, vz, qw, qx, qy, qz, wx, wy, wz;
} FN(fdyn);

typedef struct FN(frate) {
    FV ax, ay, az, dqw, dqx, dqy, dqz, bx, by, bz;
} FN(frate); /* dq: twice q' */

FTARGET RT_INLINE FN(fbody) FN(fbody_at)(const float *blk, unsigned l, mode m) {
    FN(fbody) b;
    b.ax = FFC(blk, RT_AX, l), b.ay = FFC(blk, RT_AY, l), b.az = FFC(blk, RT_AZ, l);
    b.bx = FFC(blk, RT_BX, l), b.by = FFC(blk, RT_BY, l), b.bz = FFC(blk, RT_BZ, l);
    b.gx = FFC(blk, RT_GX, l), b.gy = FFC(blk, RT_GY, l), b.gz = FFC(blk, RT_GZ, l);
    if (m == MODE_FREE)
        memset(&b.im, 0, sizeof b.im);
    else
        b.im = FFC(blk, RT_IM, l);
    return b;
}

FTARGET RT_INLINE FN(fdyn) FN(fdyn_at)(const float *blk, unsigned l) {
    FN(fdyn) s;
    s.vx = FFC(blk, RT_VX, l), s.vy = FFC(blk, RT_VY, l), s.vz = FFC(blk, RT_VZ, l);
    s.qw = FFC(blk, RT_QW, l), s.qx = FFC(blk, RT_QX, l), s.qy = FFC(blk, RT_QY, l),
    s.qz = FFC(blk, RT_QZ, l);
    s.wx = FFC(blk, RT_WX, l), s.wy = FFC(blk, RT_WY, l), s.wz = FFC(blk, RT_WZ, l);
    return s;
}

FTARGET RT_INLINE void FN(faccel)(const FN(fbody) * b, const rt_globals_f *g, const FN(fdyn) * s, bool unit,
                                  mode m, FV a[3]) {
    FV ux = s->qy * b->az - s->qz * b->ay, uy = s->qz * b->ax - s->qx * b->az,
       uz = s->qx * b->ay - s->qy * b->ax;
    FV tx = s->qw * ux + (s->qy * uz - s->qz * uy), ty = s->qw * uy + (s->qz * ux - s->qx * uz),
       tz = s->qw * uz + (s->qx * uy - s->qy * ux);
    FV rx, ry, rz;
    if (unit) {
        rx = b->ax + 2 * tx, ry = b->ay + 2 * ty, rz = b->az + 2 * tz;
    } else {
        FV k = 2 / (s->qw * s->qw + s->qx * s->qx + s->qy * s->qy + s->qz * s->qz);
        rx = b->ax + k * tx, ry = b->ay + k * ty, rz = b->az + k * tz;
    }
    if (m == MODE_FREE) {
        a[0] = rx + g->gx;
        a[1] = ry + g->gy;
        a[2] = rz + g->gz;
        return;
    }
    FV vv = s->vx * s->vx + s->vy * s->vy + s->vz * s->vz;
    FV drag = g->k1 + g->k2 * (m == MODE_QUADRATIC ? FSQRT(vv) : vv);
    a[0] = (rx + b->im * (g->cx - drag * s->vx)) + g->gx;
    a[1] = (ry + b->im * (g->cy - drag * s->vy)) + g->gy;
    a[2] = (rz + b->im * (g->cz - drag * s->vz)) + g->gz;
}

FTARGET RT_INLINE void FN(fangular)(const FN(fbody) * b, FV wx, FV wy, FV wz, FV out[3]) {
    out[0] = b->bx + b->gx * (wy * wz);
    out[1] = b->by + b->gy * (wz * wx);
    out[2] = b->bz + b->gz * (wx * wy);
}

FTARGET RT_INLINE FN(frate)
    FN(frates)(const FN(fbody) * b, const rt_globals_f *g, const FN(fdyn) * s, mode m) {
    FV a[3], w[3];
    FN(faccel)(b, g, s, false, m, a);
    FN(fangular)(b, s->wx, s->wy, s->wz, w);
    FN(frate) r;
    r.ax = a[0], r.ay = a[1], r.az = a[2];
    r.dqw = -(s->qx * s->wx + s->qy * s->wy + s->qz * s->wz);
    r.dqx = s->qw * s->wx + (s->qy * s->wz - s->qz * s->wy);
    r.dqy = s->qw * s->wy + (s->qz * s->wx - s->qx * s->wz);
    r.dqz = s->qw * s->wz + (s->qx * s->wy - s->qy * s->wx);
    r.bx = w[0], r.by = w[1], r.bz = w[2];
    return r;
}

FTARGET RT_INLINE FN(fdyn) FN(fadvance)(const FN(fdyn) * s, const FN(frate) * k, float h, float hq) {
    FN(fdyn) n;
    n.vx = s->vx + h * k->ax, n.vy = s->vy + h * k->ay, n.vz = s->vz + h * k->az;
    n.qw = s->qw + hq * k->dqw, n.qx = s->qx + hq * k->dqx, n.qy = s->qy + hq * k->dqy;
    n.qz = s->qz + hq * k->dqz;
    n.wx = s->wx + h * k->bx, n.wy = s->wy + h * k->by, n.wz = s->wz + h * k->bz;
    return n;
}

typedef struct FN(fnext) {
    FV px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz;
} FN(fnext);

FTARGET RT_INLINE void FN(fnormalize)(FN(fnext) * n) {
    FV r = 1 / FSQRT(n->qw * n->qw + n->qx * n->qx + n->qy * n->qy + n->qz * n->qz);
    n->qw *= r, n->qx *= r, n->qy *= r, n->qz *= r;
}

#define FPICK_ALL                                                                                            \
    FPICK(RT_PX, px);                                                                                        \
    FPICK(RT_PY, py);                                                                                        \
    FPICK(RT_PZ, pz);                                                                                        \
    FPICK(RT_VX, vx);                                                                                        \
    FPICK(RT_VY, vy);                                                                                        \
    FPICK(RT_VZ, vz);                                                                                        \
    FPICK(RT_QW, qw);                                                                                        \
    FPICK(RT_QX, qx);                                                                                        \
    FPICK(RT_QY, qy);                                                                                        \
    FPICK(RT_QZ, qz);                                                                                        \
    FPICK(RT_WX, wx);                                                                                        \
    FPICK(RT_WY, wy);                                                                                        \
    FPICK(RT_WZ, wz)

/* step_kernel.h's kcommit, in floats: z = sum - sum is +0 where the lane keeps its new state. */
FTARGET __attribute__((noinline, cold)) static void FN(fcommit_some)(float *blk, unsigned l,
                                                                     const FN(fnext) * n, const float *zp) {
    FV z;
    memcpy(&z, zp, sizeof z);
    const FM keep = FMASK(z == 0);
#define FPICK(field, name)                                                                                   \
    do {                                                                                                     \
        FM o_, v_;                                                                                           \
        memcpy(&o_, &FF(blk, field, l), sizeof o_);                                                          \
        memcpy(&v_, &n->name, sizeof v_);                                                                    \
        v_ = (v_ & keep) | (o_ & ~keep);                                                                     \
        memcpy(&FF(blk, field, l), &v_, sizeof v_);                                                          \
    } while (0)
    FPICK_ALL;
#undef FPICK
}

FTARGET RT_INLINE FM FN(fcommit)(float *blk, unsigned l, FV off, const FN(fnext) * n, float *z_out) {
    FV sum = ((n->px + n->py) + (n->pz + n->vx)) + ((n->vy + n->vz) + (n->qw + n->qx)) +
             (((n->qy + n->qz) + (n->wx + n->wy)) + (n->wz + off));
    FV z = sum - sum;
    FM zb;
    memcpy(&zb, &z, sizeof zb);
    if (__builtin_expect(FALL_ZERO(z, zb), 1)) {
#define FPICK(field, name) (FF(blk, field, l) = n->name)
        FPICK_ALL;
#undef FPICK
        const FV zero = {0};
        memcpy(z_out, &zero, sizeof zero);
        memset(&zb, 0, sizeof zb);
    } else {
        memcpy(z_out, &z, sizeof z);
        const FN(fnext) copy = *n;
        FN(fcommit_some)(blk, l, &copy, z_out);
    }
    return zb;
}
#undef FPICK_ALL

#define FRK4_1(X, blk, l)                                                                                    \
    const FN(fbody) b##X = FN(fbody_at)(blk, l, m);                                                          \
    const FN(fdyn) s0##X = FN(fdyn_at)(blk, l);                                                              \
    const FN(frate) k1##X = FN(frates)(&b##X, g, &s0##X, m);                                                 \
    const FN(fdyn) s1##X = FN(fadvance)(&s0##X, &k1##X, half, quarter)
#define FRK4_2(X)                                                                                            \
    const FN(frate) k2##X = FN(frates)(&b##X, g, &s1##X, m);                                                 \
    const FN(fdyn) s2##X = FN(fadvance)(&s0##X, &k2##X, half, quarter);                                      \
    const FV v12x##X = s1##X.vx + s2##X.vx, v12y##X = s1##X.vy + s2##X.vy, v12z##X = s1##X.vz + s2##X.vz
#define FRK4_3(X)                                                                                            \
    const FN(frate) k3##X = FN(frates)(&b##X, g, &s2##X, m);                                                 \
    const FN(fdyn) s3##X = FN(fadvance)(&s0##X, &k3##X, dt, half);                                           \
    FN(frate) k23##X;                                                                                        \
    k23##X.ax = k2##X.ax + k3##X.ax, k23##X.ay = k2##X.ay + k3##X.ay, k23##X.az = k2##X.az + k3##X.az;       \
    k23##X.dqw = k2##X.dqw + k3##X.dqw, k23##X.dqx = k2##X.dqx + k3##X.dqx,                                  \
    k23##X.dqy = k2##X.dqy + k3##X.dqy, k23##X.dqz = k2##X.dqz + k3##X.dqz;                                  \
    k23##X.bx = k2##X.bx + k3##X.bx, k23##X.by = k2##X.by + k3##X.by, k23##X.bz = k2##X.bz + k3##X.bz
#define FRK4_4(X, blk, l)                                                                                    \
    const FN(frate) k4##X = FN(frates)(&b##X, g, &s3##X, m);                                                 \
    FN(fnext) n##X;                                                                                          \
    n##X.px = FFC(blk, RT_PX, l) + sixth * ((s0##X.vx + s3##X.vx) + 2 * v12x##X);                            \
    n##X.py = FFC(blk, RT_PY, l) + sixth * ((s0##X.vy + s3##X.vy) + 2 * v12y##X);                            \
    n##X.pz = FFC(blk, RT_PZ, l) + sixth * ((s0##X.vz + s3##X.vz) + 2 * v12z##X);                            \
    n##X.vx = s0##X.vx + sixth * ((k1##X.ax + k4##X.ax) + 2 * k23##X.ax);                                    \
    n##X.vy = s0##X.vy + sixth * ((k1##X.ay + k4##X.ay) + 2 * k23##X.ay);                                    \
    n##X.vz = s0##X.vz + sixth * ((k1##X.az + k4##X.az) + 2 * k23##X.az);                                    \
    n##X.qw = s0##X.qw + twelfth * ((k1##X.dqw + k4##X.dqw) + 2 * k23##X.dqw);                               \
    n##X.qx = s0##X.qx + twelfth * ((k1##X.dqx + k4##X.dqx) + 2 * k23##X.dqx);                               \
    n##X.qy = s0##X.qy + twelfth * ((k1##X.dqy + k4##X.dqy) + 2 * k23##X.dqy);                               \
    n##X.qz = s0##X.qz + twelfth * ((k1##X.dqz + k4##X.dqz) + 2 * k23##X.dqz);                               \
    n##X.wx = s0##X.wx + sixth * ((k1##X.bx + k4##X.bx) + 2 * k23##X.bx);                                    \
    n##X.wy = s0##X.wy + sixth * ((k1##X.by + k4##X.by) + 2 * k23##X.by);                                    \
    n##X.wz = s0##X.wz + sixth * ((k1##X.bz + k4##X.bz) + 2 * k23##X.bz);                                    \
    FN(fnormalize)(&n##X)

FTARGET RT_INLINE FM FN(frk4)(float *blk, unsigned l, FV off, const rt_globals_f *g, const rt_dt_f *h,
                              float *z, mode m) {
    const float dt = h->dt, half = h->half, quarter = h->quarter, sixth = h->sixth, twelfth = h->twelfth;
    FRK4_1(a, blk, l);
    FRK4_2(a);
    FRK4_3(a);
    FRK4_4(a, blk, l);
    return FN(fcommit)(blk, l, off, &na, z);
}

FTARGET RT_INLINE FM FN(frk4_2)(float *blka, unsigned la, float *blkb, unsigned lb, FV offa, FV offb,
                                const rt_globals_f *g, const rt_dt_f *h, float *za, float *zb, mode m) {
    const float dt = h->dt, half = h->half, quarter = h->quarter, sixth = h->sixth, twelfth = h->twelfth;
    FRK4_1(a, blka, la);
    FRK4_1(b, blkb, lb);
    FRK4_2(a);
    FRK4_2(b);
    FRK4_3(a);
    FRK4_3(b);
    FRK4_4(a, blka, la);
    FRK4_4(b, blkb, lb);
    return FN(fcommit)(blka, la, offa, &na, za) | FN(fcommit)(blkb, lb, offb, &nb, zb);
}

#define FSEMI_1(X, blk, l)                                                                                   \
    const FN(fbody) b##X = FN(fbody_at)(blk, l, m);                                                          \
    const FN(fdyn) s0##X = FN(fdyn_at)(blk, l);                                                              \
    FV a##X[3], al##X[3];                                                                                    \
    FN(faccel)(&b##X, g, &s0##X, true, m, a##X);                                                             \
    FN(fangular)(&b##X, s0##X.wx, s0##X.wy, s0##X.wz, al##X);                                                \
    FN(fnext) n##X;                                                                                          \
    n##X.vx = s0##X.vx + dt * a##X[0];                                                                       \
    n##X.vy = s0##X.vy + dt * a##X[1];                                                                       \
    n##X.vz = s0##X.vz + dt * a##X[2];                                                                       \
    n##X.px = FFC(blk, RT_PX, l) + dt * n##X.vx;                                                             \
    n##X.py = FFC(blk, RT_PY, l) + dt * n##X.vy;                                                             \
    n##X.pz = FFC(blk, RT_PZ, l) + dt * n##X.vz;                                                             \
    n##X.wx = s0##X.wx + dt * al##X[0];                                                                      \
    n##X.wy = s0##X.wy + dt * al##X[1];                                                                      \
    n##X.wz = s0##X.wz + dt * al##X[2]
#define FSEMI_2(X)                                                                                           \
    n##X.qw = s0##X.qw - hdt * (s0##X.qx * n##X.wx + s0##X.qy * n##X.wy + s0##X.qz * n##X.wz);               \
    n##X.qx = s0##X.qx + hdt * (s0##X.qw * n##X.wx + (s0##X.qy * n##X.wz - s0##X.qz * n##X.wy));             \
    n##X.qy = s0##X.qy + hdt * (s0##X.qw * n##X.wy + (s0##X.qz * n##X.wx - s0##X.qx * n##X.wz));             \
    n##X.qz = s0##X.qz + hdt * (s0##X.qw * n##X.wz + (s0##X.qx * n##X.wy - s0##X.qy * n##X.wx));             \
    FN(fnormalize)(&n##X)

FTARGET RT_INLINE FM FN(fsemi)(float *blk, unsigned l, FV off, const rt_globals_f *g, const rt_dt_f *h,
                               float *z, mode m) {
    const float dt = h->dt, hdt = h->half;
    FSEMI_1(a, blk, l);
    FSEMI_2(a);
    return FN(fcommit)(blk, l, off, &na, z);
}

FTARGET RT_INLINE FM FN(fsemi_2)(float *blka, unsigned la, float *blkb, unsigned lb, FV offa, FV offb,
                                 const rt_globals_f *g, const rt_dt_f *h, float *za, float *zb, mode m) {
    const float dt = h->dt, hdt = h->half;
    FSEMI_1(a, blka, la);
    FSEMI_1(b, blkb, lb);
    FSEMI_2(a);
    FSEMI_2(b);
    return FN(fcommit)(blka, la, offa, &na, za) | FN(fcommit)(blkb, lb, offb, &nb, zb);
}

/* The loop over blocks [b0, b1), two slots at a time: two blocks with eight lanes a vector,
 * the two halves of a block with four; an odd last block alone. */
#define FLOOP(kname, lanefn, pairfn)                                                                         \
    FTARGET RT_INLINE uint32_t FN(kname##_loop)(float *restrict hot, span_f sp, const rt_globals_f *g,       \
                                                const rt_dt_f *h, float *restrict chk, mode m) {             \
        FM bad;                                                                                              \
        memset(&bad, 0, sizeof bad);                                                                         \
        FV off[RT_LANES / FW];                                                                               \
        memcpy(off, sp.off, sizeof off);                                                                     \
        size_t b = sp.b0;                                                                                    \
        if (RT_LANES / FW >= 2) {                                                                            \
            for (; b < sp.b1; b++) {                                                                         \
                float *restrict blk = hot + b * (RT_NFIELDS * RT_LANES);                                     \
                float *restrict z = chk + (b - sp.b0) * RT_LANES;                                            \
                prefetch_ahead_f(blk);                                                                       \
                _Pragma("GCC unroll 4") for (unsigned l = 0; l < RT_LANES; l += 2 * FW) bad |=               \
                    pairfn(blk, l, blk, l + FW, off[l / FW], off[l / FW + 1], g, h, &z[l], &z[l + FW], m);   \
            }                                                                                                \
        } else {                                                                                             \
            for (; b + 1 < sp.b1; b += 2) {                                                                  \
                float *restrict blk = hot + b * (RT_NFIELDS * RT_LANES);                                     \
                float *restrict z = chk + (b - sp.b0) * RT_LANES;                                            \
                prefetch_ahead_f(blk);                                                                       \
                prefetch_ahead_f(blk + RT_NFIELDS * RT_LANES);                                               \
                bad |= pairfn(blk, 0, blk + RT_NFIELDS * RT_LANES, 0, off[0], off[0], g, h, z, z + RT_LANES, \
                              m);                                                                            \
            }                                                                                                \
            if (b < sp.b1) {                                                                                 \
                float *restrict blk = hot + b * (RT_NFIELDS * RT_LANES);                                     \
                prefetch_ahead_f(blk);                                                                       \
                bad |= lanefn(blk, 0, off[0], g, h, chk + (b - sp.b0) * RT_LANES, m);                        \
            }                                                                                                \
        }                                                                                                    \
        uint32_t lanes[FW], any = 0;                                                                         \
        memcpy(lanes, &bad, sizeof lanes);                                                                   \
        for (unsigned k = 0; k < FW; k++)                                                                    \
            any |= lanes[k];                                                                                 \
        return any;                                                                                          \
    }                                                                                                        \
    FTARGET static uint32_t FN(kname##_free)(float *restrict hot, span_f sp, rt_globals_f g, rt_dt_f h,      \
                                             float *restrict chk) {                                          \
        return FN(kname##_loop)(hot, sp, &g, &h, chk, MODE_FREE);                                            \
    }                                                                                                        \
    FTARGET static uint32_t FN(kname##_lin)(float *restrict hot, span_f sp, rt_globals_f g, rt_dt_f h,       \
                                            float *restrict chk) {                                           \
        return FN(kname##_loop)(hot, sp, &g, &h, chk, MODE_LINEAR);                                          \
    }                                                                                                        \
    FTARGET static uint32_t FN(kname##_quad)(float *restrict hot, span_f sp, rt_globals_f g, rt_dt_f h,      \
                                             float *restrict chk) {                                          \
        return FN(kname##_loop)(hot, sp, &g, &h, chk, MODE_QUADRATIC);                                       \
    }

FLOOP(kernel_f32_rk4, FN(frk4), FN(frk4_2))
FLOOP(kernel_f32_semi, FN(fsemi), FN(fsemi_2))
#undef FRK4_1
#undef FRK4_2
#undef FRK4_3
#undef FRK4_4
#undef FSEMI_1
#undef FSEMI_2

#undef FLOOP
#undef FF
#undef FFC
#undef FN
#undef FCAT
#undef FCAT2

#undef FSUF
#undef FTARGET
#undef FW
#undef FV
#undef FM
#undef FSQRT
#undef FMASK
#undef FALL_ZERO
