/* contact_narrow.c - the narrowphase: for every pair of shapes, the points where they touch
 * (a manifold: several points for a face on a face), each with its normal and separation.
 * Spheres, planes and boxes against spheres in closed form; polyhedra (boxes, hulls, the
 * triangles of a mesh) by the separating axis test and clipping of the incident face against
 * the reference face; ellipsoids by GJK and EPA.  docs/contact.md section 3. */
#include <float.h>
#include <string.h>

#include "contact_internal.h"

/* ---- the output list ---- */

enum { CAND_MAX = 64 }; /* candidate points before the manifold is reduced */

typedef struct cands {
    rt_cpoint p[CAND_MAX];
    size_t n;
} cands;

static void cand_add(cands *c, rt_v3 p, rt_v3 n, double d, uint32_t tri) {
    if (c->n >= CAND_MAX) {
        /* Full: replace the shallowest if this one is deeper. */
        size_t w = 0;
        for (size_t i = 1; i < c->n; i++)
            if (c->p[i].d > c->p[w].d) w = i;
        if (!(d < c->p[w].d)) return;
        c->p[w].p = p, c->p[w].n = n, c->p[w].d = d, c->p[w].tri = tri;
        return;
    }
    rt_cpoint *q = &c->p[c->n++];
    q->p = p, q->n = n, q->d = d, q->tri = tri;
}

static double tri_area2(rt_v3 a, rt_v3 b, rt_v3 c) { return v3_len(v3_cross(v3_sub(b, a), v3_sub(c, a))); }

/* At most four points that keep the manifold's extent: the deepest, the farthest from it, the
 * one making the largest triangle, and the one adding the most area; nearly coincident points
 * (two triangles of a mesh sharing an edge) count once.  "The deepest" is, of the points no
 * more than `tol` (the margin, or a hundredth of the thinner shape) shallower than the
 * deepest, the one farthest from the points' centre: the points of a face resting on a face are all about as
 * deep, and which was deepest by a rounding changed from step to step, so the four kept jumped round the
 * outline of two faces turned on each other (an octagon), the warm start lost them and a tower of such boxes
 * swayed and never slept. */
static size_t reduce(const cands *c, double scale, double tol, rt_cpoint *out) {
    if (c->n == 0) return 0;
    size_t pick[4], np = 0;
    size_t deep = 0;
    for (size_t i = 1; i < c->n; i++)
        if (c->p[i].d < c->p[deep].d) deep = i;
    if (c->n > 4) {
        rt_v3 mid = v3(0, 0, 0);
        for (size_t i = 0; i < c->n; i++)
            mid = v3_add(mid, c->p[i].p);
        mid = v3_scale(mid, 1.0 / (double)c->n);
        double least = c->p[deep].d, out2 = -1;
        for (size_t i = 0; i < c->n; i++) {
            if (!(c->p[i].d <= least + tol)) continue;
            double r2 = v3_len2(v3_sub(c->p[i].p, mid));
            if (r2 > out2) out2 = r2, deep = i;
        }
    }
    pick[np++] = deep;
    double best = 0;
    size_t far = SIZE_MAX;
    for (size_t i = 0; i < c->n; i++) {
        double d = v3_len2(v3_sub(c->p[i].p, c->p[deep].p));
        if (d > best) best = d, far = i;
    }
    double tiny = 1e-6 * scale;
    if (far != SIZE_MAX && sqrt(best) > tiny) {
        pick[np++] = far;
        best = 0;
        size_t third = SIZE_MAX;
        for (size_t i = 0; i < c->n; i++) {
            double a = tri_area2(c->p[deep].p, c->p[far].p, c->p[i].p);
            if (a > best) best = a, third = i;
        }
        if (third != SIZE_MAX && best > tiny * sqrt(v3_len2(v3_sub(c->p[far].p, c->p[deep].p)))) {
            pick[np++] = third;
            double base = tri_area2(c->p[deep].p, c->p[far].p, c->p[third].p);
            best = 0;
            size_t fourth = SIZE_MAX;
            for (size_t i = 0; i < c->n; i++) {
                rt_v3 q = c->p[i].p;
                double a = tri_area2(c->p[deep].p, c->p[far].p, q) +
                           tri_area2(c->p[far].p, c->p[third].p, q) +
                           tri_area2(c->p[third].p, c->p[deep].p, q) - base;
                if (a > best) best = a, fourth = i;
            }
            if (fourth != SIZE_MAX && best > 1e-9 * base) pick[np++] = fourth;
        }
    }
    for (size_t i = 0; i < np; i++)
        out[i] = c->p[pick[i]];
    return np;
}

/* ---- closed forms ---- */

static void sphere_sphere(const rt_geom *a, const rt_xf *xa, const rt_geom *b, const rt_xf *xb, double margin,
                          cands *out) {
    rt_v3 ca = xf_apply(xa, a->center), cb = xf_apply(xb, b->center), d = v3_sub(ca, cb);
    double dist = v3_len(d), sep = dist - a->radius - b->radius;
    if (sep > margin) return;
    rt_v3 n = dist > 0 ? v3_scale(d, 1 / dist) : v3(0, 1, 0);
    /* Midway between the surfaces. */
    rt_v3 p = v3_scale(v3_add(v3_mad(ca, n, -a->radius), v3_mad(cb, n, b->radius)), 0.5);
    cand_add(out, p, n, sep, RT_NONE);
}

/* Sphere a against box b (an axis-aligned box of b's frame). */
static void sphere_box(const rt_geom *a, const rt_xf *xa, const rt_geom *b, const rt_xf *xb, double margin,
                       cands *out) {
    rt_v3 cw = xf_apply(xa, a->center), c = v3_sub(xf_inv(xb, cw), b->center);
    rt_v3 h = b->half,
          q = v3(fmax(-h.x, fmin(h.x, c.x)), fmax(-h.y, fmin(h.y, c.y)), fmax(-h.z, fmin(h.z, c.z)));
    rt_v3 diff = v3_sub(c, q), nl;
    double dist = v3_len(diff), sep;
    if (dist > 0) {
        sep = dist - a->radius;
        nl = v3_scale(diff, 1 / dist);
    } else {
        /* The centre is inside: out through the nearest face. */
        double gap[3] = {h.x - fabs(c.x), h.y - fabs(c.y), h.z - fabs(c.z)};
        int k = gap[0] <= gap[1] && gap[0] <= gap[2] ? 0 : gap[1] <= gap[2] ? 1 : 2;
        double s = v3_get(c, k) >= 0 ? 1 : -1;
        nl = v3(k == 0 ? s : 0, k == 1 ? s : 0, k == 2 ? s : 0);
        sep = -gap[k] - a->radius;
        q = v3_add(c, v3_scale(nl, gap[k]));
    }
    if (sep > margin) return;
    rt_v3 n = m3_mul(&xb->r, nl), pb = xf_apply(xb, v3_add(q, b->center));
    cand_add(out, v3_mad(pb, n, 0.5 * sep), n, sep, RT_NONE);
}

/* A plane's normal (world) and a point of it. */
static void plane_of(const rt_xf *x, rt_v3 *n, rt_v3 *p0) {
    *n = m3_col(&x->r, 1);
    *p0 = x->p;
}

/* Any convex shape a against plane b: its support point against the normal; polyhedra give
 * every corner within the margin. */
static void convex_plane(const rt_geom *a, const rt_xf *xa, const rt_xf *xb, double margin, cands *out) {
    rt_v3 n, p0;
    plane_of(xb, &n, &p0);
    if (a->hull) {
        const rt_hull *h = a->hull;
        for (uint32_t i = 0; i < h->nverts; i++) {
            rt_v3 p = xf_apply(xa, h->verts[i]);
            double sep = v3_dot(n, v3_sub(p, p0));
            if (sep <= margin) cand_add(out, v3_mad(p, n, -0.5 * sep), n, sep, RT_NONE);
        }
        return;
    }
    rt_v3 p = rt_geom_support(a, xa, v3_neg(n));
    double sep = v3_dot(n, v3_sub(p, p0));
    if (sep <= margin) cand_add(out, v3_mad(p, n, -0.5 * sep), n, sep, RT_NONE);
}

/* The point of triangle abc nearest p (Ericson 5.1.5). */
static rt_v3 closest_on_tri(rt_v3 p, rt_v3 a, rt_v3 b, rt_v3 c) {
    rt_v3 ab = v3_sub(b, a), ac = v3_sub(c, a), ap = v3_sub(p, a);
    double d1 = v3_dot(ab, ap), d2 = v3_dot(ac, ap);
    if (d1 <= 0 && d2 <= 0) return a;
    rt_v3 bp = v3_sub(p, b);
    double d3 = v3_dot(ab, bp), d4 = v3_dot(ac, bp);
    if (d3 >= 0 && d4 <= d3) return b;
    double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) return v3_mad(a, ab, d1 / (d1 - d3));
    rt_v3 cp = v3_sub(p, c);
    double d5 = v3_dot(ab, cp), d6 = v3_dot(ac, cp);
    if (d6 >= 0 && d5 <= d6) return c;
    double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) return v3_mad(a, ac, d2 / (d2 - d6));
    double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
        return v3_mad(b, v3_sub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6)));
    double den = 1 / (va + vb + vc);
    return v3_add(a, v3_add(v3_scale(ab, vb * den), v3_scale(ac, vc * den)));
}

/* ---- polyhedra: the separating axis test ---- */

/* A polyhedron at a pose: a hull, or one triangle of a mesh (two faces, three edges). */
typedef struct poly {
    const rt_hull *h;
    const rt_xf *x;
    rt_v3 tri[3]; /* a triangle: its corners, world */
    rt_v3 tri_n;  /* and its normal, world */
    bool is_tri;
} poly;

/* The extreme projection of a polyhedron on a world axis. */
static double poly_max(const poly *p, rt_v3 axis) {
    if (p->is_tri)
        return fmax(v3_dot(p->tri[0], axis), fmax(v3_dot(p->tri[1], axis), v3_dot(p->tri[2], axis)));
    rt_v3 l = m3_tmul(&p->x->r, axis);
    double off = v3_dot(p->x->p, axis), best = -INFINITY;
    const rt_hull *h = p->h;
    if (h->box)
        return off + v3_dot(h->center, l) + fabs(l.x) * h->half.x + fabs(l.y) * h->half.y +
               fabs(l.z) * h->half.z;
    for (uint32_t i = 0; i < h->nverts; i++)
        best = fmax(best, v3_dot(h->verts[i], l));
    return off + best;
}

static uint32_t poly_nfaces(const poly *p) { return p->is_tri ? 2 : p->h->nfaces; }

static rt_v3 poly_fnormal(const poly *p, uint32_t f) {
    if (p->is_tri) return f == 0 ? p->tri_n : v3_neg(p->tri_n);
    return m3_mul(&p->x->r, p->h->fnormal[f]);
}

/* A point of face f (world), for its plane. */
static rt_v3 poly_fpoint(const poly *p, uint32_t f) {
    if (p->is_tri) return p->tri[0];
    return xf_apply(p->x, p->h->verts[p->h->fverts[p->h->ffirst[f]]]);
}

static uint32_t poly_fcount(const poly *p, uint32_t f) { return p->is_tri ? 3 : p->h->fcount[f]; }

static rt_v3 poly_fvert(const poly *p, uint32_t f, uint32_t i) {
    if (p->is_tri) return p->tri[f == 0 ? i : (3 - i) % 3];
    return xf_apply(p->x, p->h->verts[p->h->fverts[p->h->ffirst[f] + i]]);
}

static uint32_t poly_ndirs(const poly *p) { return p->is_tri ? 3 : p->h->ndirs; }

static rt_v3 poly_dir(const poly *p, uint32_t k) {
    if (p->is_tri) return v3_norm(v3_sub(p->tri[(k + 1) % 3], p->tri[k]));
    return m3_mul(&p->x->r, p->h->dirs[k]);
}

static uint32_t poly_nedges(const poly *p) { return p->is_tri ? 3 : p->h->nedges; }

static void poly_edge(const poly *p, uint32_t e, rt_v3 *a, rt_v3 *b) {
    if (p->is_tri) {
        *a = p->tri[e], *b = p->tri[(e + 1) % 3];
        return;
    }
    *a = xf_apply(p->x, p->h->verts[p->h->edges[e][0]]);
    *b = xf_apply(p->x, p->h->verts[p->h->edges[e][1]]);
}

static rt_v3 poly_centre(const poly *p) {
    if (p->is_tri) return v3_scale(v3_add(p->tri[0], v3_add(p->tri[1], p->tri[2])), 1.0 / 3);
    return xf_apply(p->x, p->h->centroid);
}

/* The most separated face of `ref` against `inc`: the separation (negative: overlap). */
static double face_sep(const poly *ref, const poly *inc, uint32_t *face) {
    double best = -INFINITY;
    for (uint32_t f = 0; f < poly_nfaces(ref); f++) {
        rt_v3 n = poly_fnormal(ref, f);
        double s = -poly_max(inc, v3_neg(n)) - v3_dot(n, poly_fpoint(ref, f));
        if (s > best) best = s, *face = f;
    }
    return best;
}

/* Sutherland-Hodgman: keeps the part of polygon in[] (n points) with s . (x - o) >= 0. */
static size_t clip(const rt_v3 *in, size_t n, rt_v3 s, rt_v3 o, rt_v3 *out, size_t cap) {
    size_t m = 0;
    for (size_t i = 0; i < n; i++) {
        rt_v3 a = in[i], b = in[(i + 1) % n];
        double da = v3_dot(s, v3_sub(a, o)), db = v3_dot(s, v3_sub(b, o));
        if (da >= 0 && m < cap) out[m++] = a;
        if ((da >= 0) != (db >= 0) && m < cap) out[m++] = v3_mad(a, v3_sub(b, a), da / (da - db));
    }
    return m;
}

enum { CLIP_MAX = 128 };

/* The manifold of a face contact: the incident face (of inc, the one most against the reference
 * normal) clipped by the side planes of the reference face; flip says ref is the pair's b. */
static void face_contact(const poly *ref, uint32_t rf, const poly *inc, double margin, bool flip,
                         uint32_t tri, cands *out) {
    rt_v3 n = poly_fnormal(ref, rf);
    uint32_t inf = 0;
    double least = INFINITY;
    for (uint32_t f = 0; f < poly_nfaces(inc); f++) {
        double d = v3_dot(poly_fnormal(inc, f), n);
        if (d < least) least = d, inf = f;
    }
    rt_v3 buf[2][CLIP_MAX];
    size_t m = poly_fcount(inc, inf);
    if (m > CLIP_MAX) m = CLIP_MAX;
    for (uint32_t i = 0; i < m; i++)
        buf[0][i] = poly_fvert(inc, inf, i);
    int cur = 0;
    uint32_t rc = poly_fcount(ref, rf);
    for (uint32_t i = 0; i < rc && m > 0; i++) {
        rt_v3 a = poly_fvert(ref, rf, i), b = poly_fvert(ref, rf, (i + 1) % rc);
        rt_v3 side = v3_cross(n, v3_sub(b, a)); /* inwards for a counter-clockwise face */
        m = clip(buf[cur], m, side, a, buf[1 - cur], CLIP_MAX);
        cur = 1 - cur;
    }
    rt_v3 o = poly_fpoint(ref, rf);
    rt_v3 normal = flip ? n : v3_neg(n); /* from b towards a */
    for (size_t i = 0; i < m; i++) {
        double sep = v3_dot(n, v3_sub(buf[cur][i], o));
        if (sep <= margin) cand_add(out, v3_mad(buf[cur][i], n, -0.5 * sep), normal, sep, tri);
    }
}

/* The closest points of segments p1 q1 and p2 q2 (Ericson 5.1.9). */
static void seg_closest(rt_v3 p1, rt_v3 q1, rt_v3 p2, rt_v3 q2, rt_v3 *c1, rt_v3 *c2) {
    rt_v3 d1 = v3_sub(q1, p1), d2 = v3_sub(q2, p2), r = v3_sub(p1, p2);
    double a = v3_dot(d1, d1), e = v3_dot(d2, d2), f = v3_dot(d2, r), s = 0, t = 0;
    if (a <= 1e-300 && e <= 1e-300) {
        *c1 = p1, *c2 = p2;
        return;
    }
    if (a <= 1e-300) {
        t = fmax(0, fmin(1, f / e));
    } else {
        double c = v3_dot(d1, r);
        if (e <= 1e-300) {
            s = fmax(0, fmin(1, -c / a));
        } else {
            double b = v3_dot(d1, d2), den = a * e - b * b;
            s = den > 0 ? fmax(0, fmin(1, (b * f - c * e) / den)) : 0;
            t = (b * s + f) / e;
            if (t < 0)
                t = 0, s = fmax(0, fmin(1, -c / a));
            else if (t > 1)
                t = 1, s = fmax(0, fmin(1, (b - c) / a));
        }
    }
    *c1 = v3_mad(p1, d1, s);
    *c2 = v3_mad(p2, d2, t);
}

/* The edge of p parallel to dir that is farthest along axis. */
static void extreme_edge(const poly *p, rt_v3 dir, rt_v3 axis, rt_v3 *a, rt_v3 *b) {
    double best = -INFINITY;
    for (uint32_t e = 0; e < poly_nedges(p); e++) {
        rt_v3 ea, eb;
        poly_edge(p, e, &ea, &eb);
        rt_v3 d = v3_sub(eb, ea);
        double l = v3_len(d);
        if (!(l > 0) || v3_len(v3_cross(v3_scale(d, 1 / l), dir)) > 1e-6) continue;
        double s = v3_dot(v3_add(ea, eb), axis);
        if (s > best) best = s, *a = ea, *b = eb;
    }
}

/* Polyhedron a against polyhedron b. */
static void poly_poly(const poly *a, const poly *b, double margin, double scale, uint32_t tri, cands *out) {
    uint32_t fa = 0, fb = 0;
    double sa = face_sep(a, b, &fa);
    if (sa > margin) return;
    double sb = face_sep(b, a, &fb);
    if (sb > margin) return;
    rt_v3 ca = poly_centre(a), cb = poly_centre(b);
    double se = -INFINITY;
    rt_v3 axis = v3(0, 0, 0), da = axis, db = axis;
    for (uint32_t i = 0; i < poly_ndirs(a); i++) {
        rt_v3 ea = poly_dir(a, i);
        for (uint32_t j = 0; j < poly_ndirs(b); j++) {
            rt_v3 eb = poly_dir(b, j), l = v3_cross(ea, eb);
            double ll = v3_len(l);
            if (ll < 1e-6) continue;
            l = v3_scale(l, 1 / ll);
            if (v3_dot(l, v3_sub(cb, ca)) < 0) l = v3_neg(l); /* from a towards b */
            double s = -poly_max(b, v3_neg(l)) - poly_max(a, l);
            if (s > margin) return;
            if (s > se) se = s, axis = l, da = ea, db = eb;
        }
    }
    /* Faces are preferred: an edge wins only when it is clearly less deep (a box on a face
     * must not flicker between its faces and its edges). */
    double best = fmax(sa, sb), bias = 0.05 * fabs(best) + 1e-4 * scale;
    if (se > best + bias) {
        rt_v3 a0, a1, b0, b1, pa, pb;
        extreme_edge(a, da, axis, &a0, &a1);
        extreme_edge(b, db, v3_neg(axis), &b0, &b1);
        seg_closest(a0, a1, b0, b1, &pa, &pb);
        cand_add(out, v3_scale(v3_add(pa, pb), 0.5), v3_neg(axis), se, tri);
        return;
    }
    if (sb > sa + 1e-3 * fabs(sa) + 1e-7 * scale)
        face_contact(b, fb, a, margin, true, tri, out);
    else
        face_contact(a, fa, b, margin, false, tri, out);
}

/* ---- meshes: every triangle near the other shape ---- */

/* The triangles of mesh m (at xm) whose boxes meet the sphere (c, r), object frame of m. */
static size_t mesh_query(const rt_mesh *m, rt_v3 c, double r, uint32_t *hits, size_t cap) {
    if (!m->bvh.nnodes) return 0;
    uint32_t stack[128];
    int top = 0;
    size_t n = 0;
    stack[top++] = 0;
    while (top) {
        const rt_bvh_node *nd = &m->bvh.nodes[stack[--top]];
        bool in = true;
        for (int k = 0; k < 3 && in; k++)
            in = v3_get(c, k) + r >= nd->lo[k] && v3_get(c, k) - r <= nd->hi[k];
        if (!in) continue;
        if (nd->count == 0) {
            if (top < 126) stack[top++] = nd->first, stack[top++] = nd->first + 1;
            continue;
        }
        for (uint32_t i = 0; i < nd->count && n < cap; i++)
            hits[n++] = m->bvh.order[nd->first + i];
    }
    return n;
}

enum { MESH_HITS = 256 };

static void shape_mesh(const rt_geom *a, const rt_xf *xa, const rt_geom *b, const rt_xf *xb, double margin,
                       const uint8_t *broken, double scale, cands *out) {
    const rt_mesh *m = b->mesh;
    uint32_t hits[MESH_HITS];
    rt_v3 c = xf_inv(xb, xf_apply(xa, a->bcenter));
    size_t nh = mesh_query(m, c, a->bradius + margin, hits, MESH_HITS);
    for (size_t i = 0; i < nh; i++) {
        const rt_tri *t = &m->tris[hits[i]];
        if (broken && t->polygon != NPSOFF_NONE && broken[t->polygon] == NPSOFF_POLYGON_BROKEN) continue;
        rt_v3 w[3] = {xf_apply(xb, m->verts[t->v[0]]), xf_apply(xb, m->verts[t->v[1]]),
                      xf_apply(xb, m->verts[t->v[2]])};
        rt_v3 tn = m3_mul(&xb->r, t->n);
        if (a->type == NPSOFF_SHAPE_SPHERE) {
            rt_v3 cw = xf_apply(xa, a->center), q = closest_on_tri(cw, w[0], w[1], w[2]), d = v3_sub(cw, q);
            double dist = v3_len(d), sep = dist - a->radius;
            if (sep > margin) continue;
            rt_v3 n = dist > 1e-12 * a->radius ? v3_scale(d, 1 / dist)
                                               : (v3_dot(tn, v3_sub(cw, w[0])) >= 0 ? tn : v3_neg(tn));
            cand_add(out, v3_mad(q, n, 0.5 * sep), n, sep, hits[i]);
        } else if (a->hull) {
            poly pa = {a->hull, xa, {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}, {0, 0, 0}, false};
            poly pt = {NULL, xb, {w[0], w[1], w[2]}, tn, true};
            poly_poly(&pa, &pt, margin, scale, hits[i], out);
        } else {
            /* An ellipsoid: GJK and EPA against the triangle as a three-corner hull. */
            rt_hull th;
            memset(&th, 0, sizeof th);
            th.nverts = 3;
            th.verts = w;
            rt_geom ts;
            memset(&ts, 0, sizeof ts);
            ts.type = NPSOFF_SHAPE_HULL;
            ts.hull = &th;
            ts.bradius = 0;
            rt_xf id;
            memset(&id, 0, sizeof id);
            id.r.m[0][0] = id.r.m[1][1] = id.r.m[2][2] = 1;
            rt_v3 pa, pb, n;
            double sep;
            if (!rt_gjk_epa(a, xa, &ts, &id, &pa, &pb, &n, &sep) || sep > margin) continue;
            cand_add(out, v3_scale(v3_add(pa, pb), 0.5), n, sep, hits[i]);
        }
    }
}

/* ---- the dispatcher ---- */

static void general(const rt_geom *a, const rt_xf *xa, const rt_geom *b, const rt_xf *xb, double margin,
                    cands *out) {
    rt_v3 pa, pb, n;
    double sep;
    if (!rt_gjk_epa(a, xa, b, xb, &pa, &pb, &n, &sep) || sep > margin) return;
    cand_add(out, v3_scale(v3_add(pa, pb), 0.5), n, sep, RT_NONE);
}

static void sphere_hull(const rt_geom *a, const rt_xf *xa, const rt_geom *b, const rt_xf *xb, double margin,
                        cands *out) {
    rt_v3 pa, pb, cw = xf_apply(xa, a->center);
    double dist = rt_gjk_distance(a, xa, b, xb, &pa, &pb);
    if (dist > margin) return;
    if (dist > 0) {
        rt_v3 n = v3_norm(v3_sub(cw, pb));
        cand_add(out, v3_scale(v3_add(pa, pb), 0.5), n, dist, RT_NONE);
        return;
    }
    /* The sphere overlaps: by the centre's least deep face, or GJK's points when the centre
     * is outside the hull but within the radius. */
    const rt_hull *h = b->hull;
    rt_v3 c = xf_inv(xb, cw);
    double best = -INFINITY;
    uint32_t bf = 0;
    for (uint32_t f = 0; f < h->nfaces; f++) {
        double s = v3_dot(h->fnormal[f], c) - h->foffset[f];
        if (s > best) best = s, bf = f;
    }
    if (best > 0) {
        /* Centre outside, surface within: the closest point of the hull decides. */
        rt_v3 ps, ph;
        rt_geom point = *a;
        point.radius = 0;
        double core = rt_gjk_distance(&point, xa, b, xb, &ps, &ph);
        rt_v3 d = v3_sub(cw, ph);
        double l = v3_len(d);
        rt_v3 n = l > 0 ? v3_scale(d, 1 / l) : m3_mul(&xb->r, h->fnormal[bf]);
        double sep = core - a->radius;
        cand_add(out, v3_mad(ph, n, 0.5 * sep), n, sep, RT_NONE);
        return;
    }
    rt_v3 n = m3_mul(&xb->r, h->fnormal[bf]);
    double sep = best - a->radius;
    rt_v3 q = v3_mad(cw, n, -best); /* on the face */
    cand_add(out, v3_mad(q, n, 0.5 * sep), n, sep, RT_NONE);
}

size_t rt_collide(const rt_geom *a, const rt_xf *xa, const rt_geom *b, const rt_xf *xb, double margin,
                  const uint8_t *broken_b, rt_cpoint *out) {
    /* Order the pair so that a's type is the lower; flip the normals back at the end. */
    bool flip = false;
    if (a->type > b->type) {
        const rt_geom *ts = a;
        const rt_xf *tx = xa;
        a = b, xa = xb, b = ts, xb = tx;
        flip = true;
    }
    cands c;
    c.n = 0;
    double scale = fmin(a->inner, b->inner);
    if (!isfinite(scale)) scale = fmin(a->bradius, b->bradius);
    if (!isfinite(scale) || !(scale > 0)) scale = 1;
    switch (a->type) {
    case NPSOFF_SHAPE_SPHERE:
        switch (b->type) {
        case NPSOFF_SHAPE_SPHERE: sphere_sphere(a, xa, b, xb, margin, &c); break;
        case NPSOFF_SHAPE_BOX: sphere_box(a, xa, b, xb, margin, &c); break;
        case NPSOFF_SHAPE_ELLIPSOID: general(a, xa, b, xb, margin, &c); break;
        case NPSOFF_SHAPE_HULL: sphere_hull(a, xa, b, xb, margin, &c); break;
        case NPSOFF_SHAPE_POLYGONS: shape_mesh(a, xa, b, xb, margin, broken_b, scale, &c); break;
        case NPSOFF_SHAPE_PLANE: convex_plane(a, xa, xb, margin, &c); break;
        default: break;
        }
        break;
    case NPSOFF_SHAPE_BOX:
    case NPSOFF_SHAPE_HULL:
        switch (b->type) {
        case NPSOFF_SHAPE_BOX:
        case NPSOFF_SHAPE_HULL: {
            poly pa = {a->hull, xa, {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}, {0, 0, 0}, false};
            poly pb = {b->hull, xb, {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}, {0, 0, 0}, false};
            poly_poly(&pa, &pb, margin, scale, RT_NONE, &c);
            break;
        }
        case NPSOFF_SHAPE_ELLIPSOID: general(a, xa, b, xb, margin, &c); break;
        case NPSOFF_SHAPE_POLYGONS: shape_mesh(a, xa, b, xb, margin, broken_b, scale, &c); break;
        case NPSOFF_SHAPE_PLANE: convex_plane(a, xa, xb, margin, &c); break;
        default: break;
        }
        break;
    case NPSOFF_SHAPE_ELLIPSOID:
        switch (b->type) {
        case NPSOFF_SHAPE_ELLIPSOID:
        case NPSOFF_SHAPE_HULL: general(a, xa, b, xb, margin, &c); break;
        case NPSOFF_SHAPE_POLYGONS: shape_mesh(a, xa, b, xb, margin, broken_b, scale, &c); break;
        case NPSOFF_SHAPE_PLANE: convex_plane(a, xa, xb, margin, &c); break;
        default: break;
        }
        break;
    default: break; /* two static shapes never collide */
    }
    size_t n = reduce(&c, scale, fmax(margin, 0.01 * scale), out);
    if (flip)
        for (size_t i = 0; i < n; i++)
            out[i].n = v3_neg(out[i].n);
    return n;
}
