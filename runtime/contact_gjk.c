/* contact_gjk.c - distances and penetrations of convex shapes given by support points: GJK
 * (Gilbert, Johnson and Keerthi's distance, with the closest points of the simplex found by
 * Voronoi regions), EPA (the expanding polytope, for shapes that overlap), and ray casts
 * against every shape.  docs/contact.md section 3.  A sphere enters GJK as its centre, its
 * radius a margin taken off afterwards, so that two spheres or a sphere and a box need no EPA
 * until their centres' cores meet. */
#include <float.h>
#include <string.h>

#include "contact_internal.h"

/* ---- support points of the Minkowski difference a - b ---- */

typedef struct sv {
    rt_v3 w, a, b; /* w = a - b */
} sv;

typedef struct gjk_pair {
    const rt_geom *sa, *sb;
    const rt_xf *xa, *xb;
    bool core; /* spheres as their centres */
} gjk_pair;

static rt_v3 support_of(const rt_geom *s, const rt_xf *x, rt_v3 d, bool core) {
    if (core && s->type == NPSOFF_SHAPE_SPHERE) return xf_apply(x, s->center);
    return rt_geom_support(s, x, d);
}

static sv support(const gjk_pair *p, rt_v3 d) {
    sv v;
    v.a = support_of(p->sa, p->xa, d, p->core);
    v.b = support_of(p->sb, p->xb, v3_neg(d), p->core);
    v.w = v3_sub(v.a, v.b);
    return v;
}

/* ---- the closest point of a simplex to the origin ---- */

typedef struct simplex {
    sv v[4];
    double bc[4]; /* barycentric weights of the closest point */
    int n;
} simplex;

static void keep(simplex *s, int i0, int i1, int i2, double b0, double b1, double b2, int n) {
    sv v[3] = {s->v[i0], s->v[i1 < 0 ? 0 : i1], s->v[i2 < 0 ? 0 : i2]};
    double b[3] = {b0, b1, b2};
    for (int k = 0; k < n; k++) {
        s->v[k] = v[k];
        s->bc[k] = b[k];
    }
    s->n = n;
}

/* Segment v0 v1. */
static void closest2(simplex *s) {
    rt_v3 a = s->v[0].w, b = s->v[1].w, ab = v3_sub(b, a);
    double t = -v3_dot(a, ab), l = v3_dot(ab, ab);
    if (t <= 0 || !(l > 0))
        keep(s, 0, -1, -1, 1, 0, 0, 1);
    else if (t >= l)
        keep(s, 1, -1, -1, 1, 0, 0, 1);
    else
        keep(s, 0, 1, -1, 1 - t / l, t / l, 0, 2);
}

/* Triangle v0 v1 v2 (Ericson, Real-Time Collision Detection 5.1.5, with the point the origin). */
static void closest3(simplex *s) {
    rt_v3 a = s->v[0].w, b = s->v[1].w, c = s->v[2].w;
    rt_v3 ab = v3_sub(b, a), ac = v3_sub(c, a), ap = v3_neg(a);
    double d1 = v3_dot(ab, ap), d2 = v3_dot(ac, ap);
    if (d1 <= 0 && d2 <= 0) {
        keep(s, 0, -1, -1, 1, 0, 0, 1);
        return;
    }
    rt_v3 bp = v3_neg(b);
    double d3 = v3_dot(ab, bp), d4 = v3_dot(ac, bp);
    if (d3 >= 0 && d4 <= d3) {
        keep(s, 1, -1, -1, 1, 0, 0, 1);
        return;
    }
    double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        double t = d1 / (d1 - d3);
        {
            keep(s, 0, 1, -1, 1 - t, t, 0, 2);
            return;
        }
    }
    rt_v3 cp = v3_neg(c);
    double d5 = v3_dot(ab, cp), d6 = v3_dot(ac, cp);
    if (d6 >= 0 && d5 <= d6) {
        keep(s, 2, -1, -1, 1, 0, 0, 1);
        return;
    }
    double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        double t = d2 / (d2 - d6);
        {
            keep(s, 0, 2, -1, 1 - t, t, 0, 2);
            return;
        }
    }
    double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        double t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        {
            keep(s, 1, 2, -1, 1 - t, t, 0, 2);
            return;
        }
    }
    double den = va + vb + vc;
    if (!(den > 0)) {
        closest2(s);
        return;
    } /* degenerate: the triangle has no area */
    double v = vb / den, w = vc / den;
    keep(s, 0, 1, 2, 1 - v - w, v, w, 3);
}

static rt_v3 simplex_point(const simplex *s) {
    rt_v3 p = v3(0, 0, 0);
    for (int i = 0; i < s->n; i++)
        p = v3_mad(p, s->v[i].w, s->bc[i]);
    return p;
}

/* Whether the origin and d lie on opposite sides of the plane (a, b, c): the origin outside. */
static bool outside(rt_v3 a, rt_v3 b, rt_v3 c, rt_v3 d) {
    rt_v3 n = v3_cross(v3_sub(b, a), v3_sub(c, a));
    double so = -v3_dot(n, a), sd = v3_dot(n, v3_sub(d, a));
    return so * sd < 0;
}

/* Tetrahedron: inside, the origin is enclosed (n stays 4); else the nearest face's answer. */
static void closest4(simplex *s) {
    static const int faces[4][4] = {{0, 1, 2, 3}, {0, 3, 1, 2}, {0, 2, 3, 1}, {1, 3, 2, 0}};
    double best = INFINITY;
    simplex bestS = *s;
    bool any = false;
    for (int f = 0; f < 4; f++) {
        const int *ix = faces[f];
        if (!outside(s->v[ix[0]].w, s->v[ix[1]].w, s->v[ix[2]].w, s->v[ix[3]].w)) continue;
        any = true;
        simplex t;
        t.v[0] = s->v[ix[0]], t.v[1] = s->v[ix[1]], t.v[2] = s->v[ix[2]];
        t.n = 3;
        closest3(&t);
        double d = v3_len2(simplex_point(&t));
        if (d < best) best = d, bestS = t;
    }
    if (any) {
        *s = bestS;
        return;
    }
    for (int i = 0; i < 4; i++)
        s->bc[i] = 0.25; /* inside: the point is the origin */
}

static void closest(simplex *s) {
    if (s->n == 2)
        closest2(s);
    else if (s->n == 3)
        closest3(s);
    else if (s->n == 4)
        closest4(s);
    else
        s->bc[0] = 1;
}

/* GJK over the pair; returns the squared distance of the cores (0 when they overlap) and the
 * final simplex. */
static double gjk_run(const gjk_pair *p, simplex *s, double scale) {
    rt_v3 d = v3_sub(p->xa->p, p->xb->p);
    if (!(v3_len2(d) > 0)) d = v3(1, 0, 0);
    s->n = 1;
    s->v[0] = support(p, v3_neg(d));
    s->bc[0] = 1;
    double eps = 1e-12 * scale * scale, prev = INFINITY;
    for (int iter = 0; iter < 64; iter++) {
        rt_v3 c = simplex_point(s);
        double dd = v3_len2(c);
        if (s->n == 4 || dd <= eps) return 0;
        sv w = support(p, v3_neg(c));
        /* No progress towards the origin: c is the closest point (relative tolerance). */
        if (dd - v3_dot(c, w.w) <= 1e-10 * dd) return dd;
        for (int i = 0; i < s->n; i++)
            if (v3_len2(v3_sub(s->v[i].w, w.w)) <= 1e-24 * (scale * scale + dd)) return dd;
        s->v[s->n++] = w;
        closest(s);
        double nd = v3_len2(simplex_point(s));
        if (nd >= prev && s->n < 4) return nd;
        prev = nd;
    }
    return v3_len2(simplex_point(s));
}

static double pair_scale(const gjk_pair *p) {
    return fmax(p->sa->bradius, 0) + fmax(p->sb->bradius, 0) + v3_len(v3_sub(p->xa->p, p->xb->p)) + 1e-300;
}

static void witness(const simplex *s, rt_v3 *pa, rt_v3 *pb) {
    rt_v3 a = v3(0, 0, 0), b = v3(0, 0, 0);
    for (int i = 0; i < s->n; i++) {
        a = v3_mad(a, s->v[i].a, s->bc[i]);
        b = v3_mad(b, s->v[i].b, s->bc[i]);
    }
    *pa = a, *pb = b;
}

static double margin_of(const rt_geom *s) { return s->type == NPSOFF_SHAPE_SPHERE ? s->radius : 0; }

double rt_gjk_distance(const rt_geom *a, const rt_xf *xa, const rt_geom *b, const rt_xf *xb, rt_v3 *pa,
                       rt_v3 *pb) {
    gjk_pair p = {a, b, xa, xb, true};
    simplex s;
    double dd = gjk_run(&p, &s, pair_scale(&p));
    rt_v3 ca, cb;
    witness(&s, &ca, &cb);
    double dist = sqrt(dd), ma = margin_of(a), mb = margin_of(b);
    if (dist <= ma + mb) {
        if (pa) *pa = ca;
        if (pb) *pb = cb;
        return 0;
    }
    rt_v3 n = v3_scale(v3_sub(cb, ca), 1 / dist); /* a towards b */
    if (pa) *pa = v3_mad(ca, n, ma);
    if (pb) *pb = v3_mad(cb, n, -mb);
    return dist - ma - mb;
}

/* ---- EPA ---- */

enum { EPA_VERTS = 128, EPA_FACES = 256, EPA_ITER = 96 };

typedef struct epa_face {
    int v[3];
    rt_v3 n;
    double d;
    bool live;
} epa_face;

static bool face_make(epa_face *f, const sv *v, int a, int b, int c) {
    rt_v3 n = v3_cross(v3_sub(v[b].w, v[a].w), v3_sub(v[c].w, v[a].w));
    double l = v3_len(n);
    if (!(l > 0)) return false;
    f->v[0] = a, f->v[1] = b, f->v[2] = c;
    f->n = v3_scale(n, 1 / l);
    f->d = v3_dot(f->n, v[a].w);
    f->live = true;
    return true;
}

/* A tetrahedron around the origin from GJK's simplex (it overlapped, so the origin is in the
 * Minkowski difference): a simplex of fewer corners grows in directions that give volume. */
static bool epa_seed(const gjk_pair *p, simplex *s, double scale) {
    static const rt_v3 dirs[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    double tiny = 1e-12 * scale;
    if (s->n == 1) {
        for (int i = 0; i < 6 && s->n == 1; i++) {
            sv w = support(p, dirs[i]);
            if (v3_len(v3_sub(w.w, s->v[0].w)) > tiny) s->v[s->n++] = w;
        }
    }
    if (s->n == 2) {
        rt_v3 ab = v3_sub(s->v[1].w, s->v[0].w), t1, t2;
        v3_basis(v3_norm(ab), &t1, &t2);
        rt_v3 tries[4] = {t1, v3_neg(t1), t2, v3_neg(t2)};
        for (int i = 0; i < 4 && s->n == 2; i++) {
            sv w = support(p, tries[i]);
            if (v3_len(v3_cross(ab, v3_sub(w.w, s->v[0].w))) > tiny * v3_len(ab)) s->v[s->n++] = w;
        }
    }
    if (s->n == 3) {
        rt_v3 n = v3_norm(v3_cross(v3_sub(s->v[1].w, s->v[0].w), v3_sub(s->v[2].w, s->v[0].w)));
        sv w = support(p, n);
        if (fabs(v3_dot(n, v3_sub(w.w, s->v[0].w))) <= tiny) w = support(p, v3_neg(n));
        if (fabs(v3_dot(n, v3_sub(w.w, s->v[0].w))) <= tiny) return false;
        s->v[s->n++] = w;
    }
    return s->n == 4;
}

bool rt_gjk_epa(const rt_geom *a, const rt_xf *xa, const rt_geom *b, const rt_xf *xb, rt_v3 *pa, rt_v3 *pb,
                rt_v3 *n, double *sep) {
    gjk_pair p = {a, b, xa, xb, true};
    simplex s;
    double scale = pair_scale(&p);
    double dd = gjk_run(&p, &s, scale), ma = margin_of(a), mb = margin_of(b);
    rt_v3 ca, cb;
    witness(&s, &ca, &cb);
    double dist = sqrt(dd);
    if (dd > 0 && dist > 1e-9 * scale) {
        /* The cores are apart: the margins decide (two spheres, a sphere and anything). */
        rt_v3 u = v3_scale(v3_sub(ca, cb), 1 / dist); /* b towards a */
        *n = u;
        *pa = v3_mad(ca, u, -ma);
        *pb = v3_mad(cb, u, mb);
        *sep = dist - ma - mb;
        return true;
    }
    /* The cores overlap: EPA on the whole shapes. */
    p.core = false;
    dd = gjk_run(&p, &s, scale);
    if (dd > 0) { /* only the margins overlapped after all */
        witness(&s, &ca, &cb);
        dist = sqrt(dd);
        rt_v3 u = dist > 0 ? v3_scale(v3_sub(ca, cb), 1 / dist) : v3(0, 1, 0);
        *n = u, *pa = ca, *pb = cb, *sep = dist;
        return true;
    }
    if (!epa_seed(&p, &s, scale)) return false;
    sv v[EPA_VERTS];
    epa_face f[EPA_FACES];
    int nv = 4, nf = 0;
    for (int i = 0; i < 4; i++)
        v[i] = s.v[i];
    /* Orient the tetrahedron's faces outwards. */
    static const int tf[4][3] = {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}};
    rt_v3 mid = v3_scale(v3_add(v3_add(v[0].w, v[1].w), v3_add(v[2].w, v[3].w)), 0.25);
    for (int i = 0; i < 4; i++) {
        int a0 = tf[i][0], a1 = tf[i][1], a2 = tf[i][2];
        if (!face_make(&f[nf], v, a0, a1, a2)) return false;
        if (v3_dot(f[nf].n, v3_sub(v[a0].w, mid)) < 0 && !face_make(&f[nf], v, a0, a2, a1)) return false;
        nf++;
    }
    double tol = 1e-9 * scale;
    int best = -1;
    for (int iter = 0; iter < EPA_ITER; iter++) {
        best = -1;
        for (int i = 0; i < nf; i++)
            if (f[i].live && (best < 0 || f[i].d < f[best].d)) best = i;
        if (best < 0) return false;
        sv w = support(&p, f[best].n);
        double gain = v3_dot(w.w, f[best].n) - f[best].d;
        if (gain <= tol || nv >= EPA_VERTS || nf + 32 >= EPA_FACES) break;
        /* Remove the faces w sees; the horizon's edges join w. */
        int edges[EPA_FACES * 3][2], ne = 0;
        for (int i = 0; i < nf; i++) {
            if (!f[i].live || v3_dot(f[i].n, v3_sub(w.w, v[f[i].v[0]].w)) <= 0) continue;
            f[i].live = false;
            for (int k = 0; k < 3; k++) {
                int e0 = f[i].v[k], e1 = f[i].v[(k + 1) % 3];
                int twin = -1;
                for (int j = 0; j < ne && twin < 0; j++)
                    if (edges[j][0] == e1 && edges[j][1] == e0) twin = j;
                if (twin >= 0) {
                    edges[twin][0] = edges[ne - 1][0], edges[twin][1] = edges[ne - 1][1];
                    ne--;
                } else {
                    edges[ne][0] = e0, edges[ne][1] = e1;
                    ne++;
                }
            }
        }
        v[nv] = w;
        for (int j = 0; j < ne && nf < EPA_FACES; j++)
            if (face_make(&f[nf], v, edges[j][0], edges[j][1], nv)) nf++;
        nv++;
        /* Compact the dead faces now and then. */
        if (nf > EPA_FACES - 64) {
            int live = 0;
            for (int i = 0; i < nf; i++)
                if (f[i].live) f[live++] = f[i];
            nf = live;
        }
    }
    if (best < 0) return false;
    /* The origin's projection on the best face, in barycentric weights of its corners. */
    const epa_face *bf = &f[best];
    simplex t;
    t.n = 3;
    for (int k = 0; k < 3; k++)
        t.v[k] = v[bf->v[k]];
    rt_v3 q = v3_scale(bf->n, bf->d), e0 = v3_sub(t.v[1].w, t.v[0].w), e1 = v3_sub(t.v[2].w, t.v[0].w),
          e2 = v3_sub(q, t.v[0].w);
    double d00 = v3_dot(e0, e0), d01 = v3_dot(e0, e1), d11 = v3_dot(e1, e1), d20 = v3_dot(e2, e0),
           d21 = v3_dot(e2, e1), den = d00 * d11 - d01 * d01;
    double bv = den != 0 ? (d11 * d20 - d01 * d21) / den : 0,
           bw = den != 0 ? (d00 * d21 - d01 * d20) / den : 0;
    t.bc[0] = 1 - bv - bw, t.bc[1] = bv, t.bc[2] = bw;
    witness(&t, pa, pb);
    *n = v3_neg(bf->n); /* a leaves b against the face's normal */
    *sep = -bf->d;
    return true;
}

/* ---- ray casts ---- */

/* The ray enters a box |x - c| <= h (local frame) at t (slabs); which face in *axis, *sign. */
static bool ray_box(rt_v3 o, rt_v3 u, rt_v3 c, rt_v3 h, double tmax, double *t, rt_v3 *n) {
    double t0 = 0, t1 = tmax;
    int axis = -1;
    double sign = 0;
    for (int k = 0; k < 3; k++) {
        double ok = v3_get(o, k) - v3_get(c, k), uk = v3_get(u, k), hk = v3_get(h, k);
        if (fabs(uk) < 1e-300) {
            if (ok < -hk || ok > hk) return false;
            continue;
        }
        double a = (-hk - ok) / uk, b = (hk - ok) / uk, s = -1;
        if (a > b) {
            double tmp = a;
            a = b, b = tmp, s = 1;
        }
        if (a > t0) t0 = a, axis = k, sign = s;
        if (b < t1) t1 = b;
        if (t0 > t1) return false;
    }
    *t = t0;
    *n = axis < 0 ? v3_neg(u) : v3(axis == 0 ? sign : 0, axis == 1 ? sign : 0, axis == 2 ? sign : 0);
    return true;
}

static bool ray_tri(rt_v3 o, rt_v3 u, rt_v3 a, rt_v3 b, rt_v3 c, double tmax, double *t) {
    rt_v3 e1 = v3_sub(b, a), e2 = v3_sub(c, a), pv = v3_cross(u, e2);
    double det = v3_dot(e1, pv);
    if (fabs(det) < 1e-300) return false;
    double inv = 1 / det;
    rt_v3 tv = v3_sub(o, a);
    double bu = v3_dot(tv, pv) * inv;
    if (bu < 0 || bu > 1) return false;
    rt_v3 qv = v3_cross(tv, e1);
    double bw = v3_dot(u, qv) * inv;
    if (bw < 0 || bu + bw > 1) return false;
    double tt = v3_dot(e2, qv) * inv;
    if (tt < 0 || tt > tmax) return false;
    *t = tt;
    return true;
}

static bool ray_node(const rt_bvh_node *nd, rt_v3 o, rt_v3 inv, double tmax) {
    double t0 = 0, t1 = tmax;
    for (int k = 0; k < 3; k++) {
        double ok = v3_get(o, k), ik = v3_get(inv, k);
        double a = (nd->lo[k] - ok) * ik, b = (nd->hi[k] - ok) * ik;
        if (a > b) {
            double tmp = a;
            a = b, b = tmp;
        }
        if (!(a <= b)) { /* 0 * inf: the ray lies in the slab's plane */
            if (ok < nd->lo[k] || ok > nd->hi[k]) return false;
            continue;
        }
        if (a > t0) t0 = a;
        if (b < t1) t1 = b;
        if (t0 > t1) return false;
    }
    return true;
}

bool rt_geom_raycast(const rt_geom *s, const rt_xf *x, rt_v3 o, rt_v3 u, double tmax, const uint8_t *broken,
                     double *t, rt_v3 *normal, uint32_t *tri) {
    rt_v3 lo = xf_inv(x, o), lu = m3_tmul(&x->r, u), ln;
    *tri = NPSOFF_NONE;
    switch (s->type) {
    case NPSOFF_SHAPE_SPHERE: {
        rt_v3 m = v3_sub(lo, s->center);
        double bq = v3_dot(m, lu), c = v3_dot(m, m) - s->radius * s->radius;
        if (c <= 0) {
            *t = 0, *normal = v3_neg(u);
            return true;
        }
        if (bq > 0) return false;
        double disc = bq * bq - c;
        if (disc < 0) return false;
        double tt = -bq - sqrt(disc);
        if (tt > tmax) return false;
        *t = tt < 0 ? 0 : tt;
        *normal = m3_mul(&x->r, v3_scale(v3_mad(m, lu, *t), 1 / s->radius));
        return true;
    }
    case NPSOFF_SHAPE_BOX:
        if (!ray_box(lo, lu, s->center, s->half, tmax, t, &ln)) return false;
        *normal = *t > 0 ? m3_mul(&x->r, ln) : v3_neg(u);
        return true;
    case NPSOFF_SHAPE_ELLIPSOID: {
        /* In the frame that makes it a unit sphere. */
        rt_v3 m = v3_sub(lo, s->center);
        rt_v3 ms = v3(m.x / s->half.x, m.y / s->half.y, m.z / s->half.z);
        rt_v3 us = v3(lu.x / s->half.x, lu.y / s->half.y, lu.z / s->half.z);
        double aq = v3_dot(us, us), bq = v3_dot(ms, us), c = v3_dot(ms, ms) - 1;
        if (c <= 0) {
            *t = 0, *normal = v3_neg(u);
            return true;
        }
        if (bq > 0) return false;
        double disc = bq * bq - aq * c;
        if (disc < 0) return false;
        double tt = (-bq - sqrt(disc)) / aq;
        if (tt > tmax) return false;
        *t = tt < 0 ? 0 : tt;
        rt_v3 pnt = v3_mad(m, lu, *t);
        rt_v3 g = v3(pnt.x / (s->half.x * s->half.x), pnt.y / (s->half.y * s->half.y),
                     pnt.z / (s->half.z * s->half.z));
        *normal = v3_norm(m3_mul(&x->r, g));
        return true;
    }
    case NPSOFF_SHAPE_HULL: {
        const rt_hull *h = s->hull;
        double t0 = 0, t1 = tmax;
        int enter = -1;
        for (uint32_t f = 0; f < h->nfaces; f++) {
            double num = h->foffset[f] - v3_dot(h->fnormal[f], lo), den = v3_dot(h->fnormal[f], lu);
            if (den == 0) {
                if (num < 0) return false;
                continue;
            }
            double tt = num / den;
            if (den < 0) {
                if (tt > t0) t0 = tt, enter = (int)f;
            } else if (tt < t1) {
                t1 = tt;
            }
            if (t0 > t1) return false;
        }
        *t = t0;
        *normal = enter < 0 ? v3_neg(u) : m3_mul(&x->r, h->fnormal[enter]);
        return true;
    }
    case NPSOFF_SHAPE_POLYGONS: {
        const rt_mesh *m = s->mesh;
        if (!m->bvh.nnodes) return false;
        rt_v3 inv = v3(1 / lu.x, 1 / lu.y, 1 / lu.z);
        uint32_t stack[128];
        int top = 0;
        stack[top++] = 0;
        double best = tmax;
        bool hit = false;
        while (top) {
            const rt_bvh_node *nd = &m->bvh.nodes[stack[--top]];
            if (!ray_node(nd, lo, inv, best)) continue;
            if (nd->count == 0) {
                if (top < 126) {
                    stack[top++] = nd->first + 1;
                    stack[top++] = nd->first;
                }
                continue;
            }
            for (uint32_t i = 0; i < nd->count; i++) {
                uint32_t k = m->bvh.order[nd->first + i];
                const rt_tri *tr = &m->tris[k];
                if (broken && tr->polygon != NPSOFF_NONE && broken[tr->polygon] == NPSOFF_POLYGON_BROKEN)
                    continue;
                double tt;
                if (ray_tri(lo, lu, m->verts[tr->v[0]], m->verts[tr->v[1]], m->verts[tr->v[2]], best, &tt) &&
                    (!hit || tt < best)) {
                    best = tt, hit = true;
                    *tri = k;
                    ln = v3_dot(tr->n, lu) > 0 ? v3_neg(tr->n) : tr->n;
                }
            }
        }
        if (!hit) return false;
        *t = best;
        *normal = m3_mul(&x->r, ln);
        return true;
    }
    case NPSOFF_SHAPE_PLANE:
        if (lo.y <= 0) {
            *t = 0, *normal = v3_neg(u);
            return true;
        }
        if (!(lu.y < 0)) return false;
        *t = -lo.y / lu.y;
        if (*t > tmax) return false;
        *normal = m3_col(&x->r, 1);
        return true;
    case NPSOFF_SHAPE_NONE:
    case NPSOFF_SHAPE_COUNT:
    default: return false;
    }
}
