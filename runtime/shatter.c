/* shatter.c - the geometry of breaking a polygon (shatter.h, docs/deforming.md): the pressure
 * of a blast on it, its convex parts, the paper's spiral of shards, longest-edge refinement.
 * Cutting works in the plane of the polygon's normal, on coordinates taken relative to the
 * corners' mean so that far-away polygons lose no precision. */
#include "shatter.h"

#include <float.h>
#include <math.h>
#include <stdbool.h>
#include <string.h>

#include "../common/alloc.h"

#define NONE UINT32_MAX
/* Relative tolerances: corners this close are duplicates, edges turning less are straight. */
#define EPS_LEN 1e-12
#define EPS_SIN 1e-12
/* Two triangles are congruent when their sorted sides agree within this (relative). */
#define EPS_CONGRUENT 1e-8

/* ---- small vector helpers ---- */

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static void sub3(const double a[3], const double b[3], double out[3]) {
    for (int k = 0; k < 3; k++)
        out[k] = a[k] - b[k];
}
static void cross3(const double a[3], const double b[3], double out[3]) {
    double x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2], z = a[0] * b[1] - a[1] * b[0];
    out[0] = x, out[1] = y, out[2] = z;
}
static double dist3(const double a[3], const double b[3]) {
    double d[3];
    sub3(a, b, d);
    return sqrt(dot3(d, d));
}
static bool finite3(const double a[3]) { return isfinite(a[0]) && isfinite(a[1]) && isfinite(a[2]); }

/* Newell's normal: twice the vector area; exact for planar polygons whatever their shape. */
static void newell(const double (*pts)[3], size_t n, double out[3]) {
    out[0] = out[1] = out[2] = 0;
    for (size_t i = 0; i < n; i++) {
        const double *a = pts[i], *b = pts[(i + 1) % n];
        out[0] += (a[1] - b[1]) * (a[2] + b[2]);
        out[1] += (a[2] - b[2]) * (a[0] + b[0]);
        out[2] += (a[0] - b[0]) * (a[1] + b[1]);
    }
}

/* The frame of a polygon's plane: unit normal nz and axes (ux, uy) with ux x uy = nz, so that
 * counter-clockwise in (ux, uy) is counter-clockwise seen from the tip of the normal. */
typedef struct frame {
    double nz[3], ux[3], uy[3], o[3];
} frame;

/* The frame for a unit normal nz (n >= 1 finite points): cannot fail. */
static void frame_axes(const double (*pts)[3], size_t n, const double nz[3], frame *f) {
    memcpy(f->nz, nz, sizeof f->nz);
    const double *z = f->nz;
    double axis[3] = {0, 0, 0};
    int m =
        fabs(z[0]) <= fabs(z[1]) ? (fabs(z[0]) <= fabs(z[2]) ? 0 : 2) : (fabs(z[1]) <= fabs(z[2]) ? 1 : 2);
    axis[m] = 1;
    cross3(axis, z, f->uy);
    double l = sqrt(dot3(f->uy, f->uy));
    for (int k = 0; k < 3; k++)
        f->uy[k] /= l;
    cross3(f->uy, z, f->ux); /* ux = uy x z, so ux x uy = z */
    f->o[0] = f->o[1] = f->o[2] = 0;
    for (size_t i = 0; i < n; i++)
        for (int k = 0; k < 3; k++)
            f->o[k] += pts[i][k];
    for (int k = 0; k < 3; k++)
        f->o[k] /= (double)n;
}

/* Validates a polygon and finds its frame: the normal given (normalised), or Newell's. */
static npsoff_status frame_make(const double (*pts)[3], size_t n, const double normal[3], frame *f) {
    if (n < 3 || n > UINT32_MAX / 4) return NPSOFF_ERR_ARGUMENT;
    for (size_t i = 0; i < n; i++)
        if (!finite3(pts[i])) return NPSOFF_ERR_ARGUMENT;
    double nz[3];
    if (normal) {
        if (!finite3(normal)) return NPSOFF_ERR_ARGUMENT;
        memcpy(nz, normal, sizeof nz);
    } else {
        newell(pts, n, nz);
    }
    double len = sqrt(dot3(nz, nz));
    if (!(len > 0) || !isfinite(len)) return NPSOFF_ERR_ARGUMENT;
    for (int k = 0; k < 3; k++)
        nz[k] /= len;
    frame_axes(pts, n, nz, f);
    return NPSOFF_OK;
}

static void frame_project(const frame *f, const double p[3], double q[2]) {
    double d[3];
    sub3(p, f->o, d);
    q[0] = dot3(d, f->ux);
    q[1] = dot3(d, f->uy);
}

/* (b - a) x (c - b): positive when a -> b -> c turns left (counter-clockwise). */
static double turn2(const double a[2], const double b[2], const double c[2]) {
    return (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]);
}
static double len2(const double a[2], const double b[2]) { return hypot(b[0] - a[0], b[1] - a[1]); }

/* ---- pressure ---- */

/* A product that overflowed, back to the largest finite value of its sign. */
static double sat(double x) { return x > DBL_MAX ? DBL_MAX : x < -DBL_MAX ? -DBL_MAX : x; }

shatter_blast shatter_default_blast(void) {
    shatter_blast b = {{0, 0, 0}, 0, SHATTER_MIN_DISTANCE, SHATTER_TWO_SIDED};
    return b;
}

/* The point of segment ab nearest p. */
static void nearest_on_segment(const double a[3], const double b[3], const double p[3], double out[3]) {
    double ab[3], ap[3];
    sub3(b, a, ab);
    sub3(p, a, ap);
    double l2 = dot3(ab, ab), t = l2 > 0 ? dot3(ap, ab) / l2 : 0;
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    for (int k = 0; k < 3; k++)
        out[k] = a[k] + t * ab[k];
}

static bool blast_valid(const shatter_blast *b) {
    return finite3(b->origin) && isfinite(b->magnitude) && isfinite(b->min_distance) && b->min_distance > 0 &&
           (b->facing == SHATTER_TWO_SIDED || b->facing == SHATTER_FRONT_ONLY);
}

/* shatter_pressure on a polygon and blast already checked: cannot fail. */
static void hit_polygon(const double (*pts)[3], size_t n, const frame *fr, const shatter_blast *blast,
                        shatter_hit *out) {
    const frame f = *fr;
    const double *o = blast->origin;

    /* The origin's foot on the plane; inside the polygon (crossing number, so concave polygons
     * are right too) it is the nearest point, else the nearest point is on an edge. */
    double q[2], a[2], b[2];
    frame_project(&f, o, q);
    bool inside = false;
    frame_project(&f, pts[n - 1], a);
    for (size_t i = 0; i < n; i++, a[0] = b[0], a[1] = b[1]) {
        frame_project(&f, pts[i], b);
        if ((a[1] > q[1]) != (b[1] > q[1]) && q[0] < a[0] + (q[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]))
            inside = !inside;
    }
    double nearest[3];
    if (inside) {
        for (int k = 0; k < 3; k++)
            nearest[k] = f.o[k] + q[0] * f.ux[k] + q[1] * f.uy[k];
    } else {
        double best = INFINITY, c[3];
        for (size_t i = 0; i < n; i++) {
            nearest_on_segment(pts[i], pts[(i + 1) % n], o, c);
            double d = dist3(c, o);
            if (d < best) best = d, memcpy(nearest, c, sizeof nearest);
        }
    }
    double u[3];
    sub3(nearest, o, u);
    double dist = sqrt(dot3(u, u));
    if (dist > 0) {
        for (int k = 0; k < 3; k++)
            u[k] /= dist;
    } else {
        for (int k = 0; k < 3; k++)
            u[k] = -f.nz[k]; /* on the polygon: face on, from the front */
    }
    double nu = dot3(f.nz, u), d = dist > blast->min_distance ? dist : blast->min_distance;
    /* Saturated: a finite magnitude whose pressure overflows (1.7e308 N at 0.1 m) presses with
     * the largest finite pressure, which never reaches an unset (infinite) threshold. */
    out->incident = sat(fabs(blast->magnitude) / (d * d));
    out->cosine = blast->facing == SHATTER_FRONT_ONLY ? (nu < 0 ? -nu : 0) : fabs(nu);
    if (out->cosine > 1) out->cosine = 1;
    out->pressure = out->incident * out->cosine;
    out->distance = dist;
    memcpy(out->nearest, nearest, sizeof nearest);
    for (int k = 0; k < 3; k++)
        out->push[k] = nu <= 0 ? -f.nz[k] : f.nz[k];
}

npsoff_status shatter_pressure(const double (*pts)[3], size_t n, const double normal[3],
                               const shatter_blast *blast, shatter_hit *out) {
    frame f;
    npsoff_status st = frame_make(pts, n, normal, &f);
    if (st != NPSOFF_OK) return st;
    if (!blast_valid(blast)) return NPSOFF_ERR_ARGUMENT;
    hit_polygon(pts, n, &f, blast, out);
    return NPSOFF_OK;
}

shatter_effect shatter_classify(double pressure, double break_threshold, double bend_threshold) {
    if (pressure >= break_threshold) return SHATTER_BREAK;
    if (pressure >= bend_threshold) return SHATTER_BEND;
    return SHATTER_PUSH;
}

/* ---- the cleaned ring ---- */

/* A polygon in its plane: q[i] for every input corner, and the ring of the corners kept, as a
 * doubly linked list over input indices, counter-clockwise. */
typedef struct ring {
    frame f;
    double (*q)[2];
    uint32_t *nx, *pv;
    uint32_t head, m; /* a corner in the ring, and how many there are */
    double scale;     /* the largest |q|: the polygon's size */
} ring;

static void ring_release(ring *r) {
    common_free(r->q);
    r->q = NULL;
}

static void ring_remove(ring *r, uint32_t b) {
    uint32_t a = r->pv[b], c = r->nx[b];
    r->nx[a] = c;
    r->pv[c] = a;
    if (r->head == b) r->head = c;
    r->m--;
}

/* Projects, drops duplicate and straight corners, orients counter-clockwise.  A polygon with
 * no area left has m < 3. */
static npsoff_status ring_make(const double (*pts)[3], size_t n, const double normal[3], ring *r) {
    memset(r, 0, sizeof *r);
    npsoff_status st = frame_make(pts, n, normal, &r->f);
    if (st != NPSOFF_OK) return st;
    /* One block: q, then nx and pv. */
    r->q = common_malloc(n * (sizeof *r->q + 2 * sizeof(uint32_t)));
    if (!r->q) return NPSOFF_ERR_NOMEM;
    r->nx = (uint32_t *)(r->q + n);
    r->pv = r->nx + n;
    for (size_t i = 0; i < n; i++) {
        frame_project(&r->f, pts[i], r->q[i]);
        r->scale = fmax(r->scale, hypot(r->q[i][0], r->q[i][1]));
        r->nx[i] = (uint32_t)((i + 1) % n);
        r->pv[i] = (uint32_t)((i + n - 1) % n);
    }
    r->head = 0;
    r->m = (uint32_t)n;
    /* After a removal the corner before is looked at again, since its neighbour changed; the
     * pass ends when m corners in a row passed. */
    uint32_t cur = 0, ok = 0;
    while (r->m >= 3 && ok < r->m) {
        uint32_t a = r->pv[cur], c = r->nx[cur];
        double lab = len2(r->q[a], r->q[cur]), lbc = len2(r->q[cur], r->q[c]);
        if (lab <= EPS_LEN * r->scale || fabs(turn2(r->q[a], r->q[cur], r->q[c])) <= EPS_SIN * lab * lbc) {
            ring_remove(r, cur);
            cur = a;
            ok = 0;
        } else {
            cur = c;
            ok++;
        }
    }
    if (r->m < 3) {
        r->m = 0;
        return NPSOFF_OK;
    }
    double area2 = 0;
    uint32_t i = r->head;
    do {
        area2 += r->q[i][0] * r->q[r->nx[i]][1] - r->q[r->nx[i]][0] * r->q[i][1];
        i = r->nx[i];
    } while (i != r->head);
    if (area2 < 0) { /* wound against the normal: walk it the other way */
        uint32_t *t = r->nx;
        r->nx = r->pv;
        r->pv = t;
    } else if (!(area2 > 0)) {
        r->m = 0;
    }
    return NPSOFF_OK;
}

/* ---- convex parts: ear clipping, then Hertel-Mehlhorn ---- */

/* Each triangle of the ear clipping is three edge nodes in a circular list; merging two pieces
 * across a diagonal unlinks the diagonal's two nodes and splices the lists, so every piece
 * stays one list of edges, each node starting at corner v. */
typedef struct enode {
    uint32_t v, next, prev;
    bool dead, seen;
} enode;

static uint32_t tri_nodes(enode *nodes, uint32_t *nn, uint32_t a, uint32_t b, uint32_t c) {
    uint32_t k = *nn;
    nodes[k] = (enode){a, k + 1, k + 2, false, false};
    nodes[k + 1] = (enode){b, k + 2, k, false, false};
    nodes[k + 2] = (enode){c, k, k + 1, false, false};
    *nn += 3;
    return k;
}

/* b is an ear of the ring: strictly convex, and no corner that is not strictly convex lies in
 * or on triangle abc (a convex corner inside would bring a reflex one with it). */
static bool is_ear(const ring *r, const bool *convex, uint32_t b) {
    if (!convex[b]) return false;
    uint32_t a = r->pv[b], c = r->nx[b];
    const double *qa = r->q[a], *qb = r->q[b], *qc = r->q[c];
    for (uint32_t p = r->nx[c]; p != a; p = r->nx[p]) {
        if (convex[p]) continue;
        const double *x = r->q[p];
        if (turn2(qa, qb, x) >= 0 && turn2(qb, qc, x) >= 0 && turn2(qc, qa, x) >= 0) return false;
    }
    return true;
}

static bool corner_convex(const ring *r, uint32_t b) {
    const double *qa = r->q[r->pv[b]], *qb = r->q[b], *qc = r->q[r->nx[b]];
    return turn2(qa, qb, qc) > EPS_SIN * len2(qa, qb) * len2(qb, qc);
}

/* The side of line ab that c is on, 0 within tol of it (rounding must not make collinear
 * corners, a comb's gap bottoms, seem to cross). */
static int side2(const double a[2], const double b[2], const double c[2], double tol) {
    double t = turn2(a, b, c);
    return (t > tol) - (t < -tol);
}

/* r lies in the box spanned by p and q (for a point known to be on the line pq: on the segment). */
static bool within_box(const double p[2], const double q[2], const double r[2]) {
    return fmin(p[0], q[0]) <= r[0] && r[0] <= fmax(p[0], q[0]) && fmin(p[1], q[1]) <= r[1] &&
           r[1] <= fmax(p[1], q[1]);
}

/* Closed segments ab and cd meet (crossing, touching, or overlapping along a line). */
static bool segments_meet(const double a[2], const double b[2], const double c[2], const double d[2],
                          double tol) {
    int o1 = side2(a, b, c, tol), o2 = side2(a, b, d, tol), o3 = side2(c, d, a, tol),
        o4 = side2(c, d, b, tol);
    if (o1 * o2 < 0 && o3 * o4 < 0) return true;
    /* Touching or collinear: meet when an end on the other's line lies on the other. */
    return (o1 == 0 && within_box(a, b, c)) || (o2 == 0 && within_box(a, b, d)) ||
           (o3 == 0 && within_box(c, d, a)) || (o4 == 0 && within_box(c, d, b));
}

/* No two edges of the ring meet except neighbours at their shared corner.  O(m^2): polygons
 * are small, and ear clipping needs the guarantee to be sure of finding an ear. */
static bool ring_simple(const ring *r) {
    const double tol = EPS_SIN * r->scale * r->scale;
    uint32_t a = r->head;
    for (uint32_t i = 0; i < r->m; i++, a = r->nx[a]) {
        uint32_t b = r->nx[a];
        /* Edges after the next one, up to the one before this (which shares corner a). */
        for (uint32_t c = r->nx[b]; r->nx[c] != a && c != a; c = r->nx[c])
            if (segments_meet(r->q[a], r->q[b], r->q[c], r->q[r->nx[c]], tol)) return false;
    }
    return true;
}

npsoff_status shatter_convex_split(const double (*pts)[3], size_t n, const double normal[3],
                                   uint32_t *corners, uint32_t *sizes, size_t *nparts) {
    *nparts = 0;
    ring r;
    npsoff_status st = ring_make(pts, n, normal, &r);
    if (st != NPSOFF_OK) return st;
    if (r.m == 0) {
        ring_release(&r);
        return NPSOFF_OK;
    }
    if (!ring_simple(&r)) {
        ring_release(&r);
        return NPSOFF_ERR_ARGUMENT;
    }
    size_t m = r.m;
    /* Scratch: 3(m-2) nodes, m-3 diagonals (two node ids each; one spare, so a triangle's
     * array is not empty), and per corner the node across its ring edge and whether it is
     * convex. */
    size_t nnodes_max = 3 * (m - 2), ndiag_max = m - 2;
    size_t bytes = nnodes_max * sizeof(enode) + 2 * ndiag_max * sizeof(uint32_t) + n * sizeof(uint32_t) + n;
    unsigned char *mem = common_malloc(bytes);
    if (!mem) {
        ring_release(&r);
        return NPSOFF_ERR_NOMEM;
    }
    enode *nodes = (enode *)mem;
    uint32_t *diag = (uint32_t *)(nodes + nnodes_max);
    uint32_t *across = diag + 2 * ndiag_max;
    bool *convex = (bool *)(across + n);
    uint32_t nn = 0, nd = 0;
    uint32_t cur = r.head;
    for (uint32_t i = 0, p = r.head; i < r.m; i++, p = r.nx[p]) {
        across[p] = NONE;
        convex[p] = corner_convex(&r, p);
    }

    /* Clip ears until a triangle is left; each clipped ear abc leaves the ring edge a -> c,
     * whose other side is the ear's node c -> a. */
    while (r.m >= 3) {
        uint32_t b = cur, tries = 0;
        while (r.m > 3 && !is_ear(&r, convex, b)) {
            if (++tries >= r.m) { /* rounding in a polygon that nearly touches itself */
                common_free(mem);
                ring_release(&r);
                return NPSOFF_ERR_ARGUMENT;
            }
            b = r.nx[b];
        }
        uint32_t a = r.pv[b], c = r.nx[b];
        uint32_t k = tri_nodes(nodes, &nn, a, b, c); /* k: a -> b, k+1: b -> c, k+2: c -> a */
        if (across[a] != NONE) diag[2 * nd] = k, diag[2 * nd + 1] = across[a], nd++;
        if (across[b] != NONE) diag[2 * nd] = k + 1, diag[2 * nd + 1] = across[b], nd++;
        if (r.m == 3) {
            if (across[c] != NONE) diag[2 * nd] = k + 2, diag[2 * nd + 1] = across[c], nd++;
            break;
        }
        across[a] = k + 2;
        ring_remove(&r, b);
        convex[a] = corner_convex(&r, a);
        convex[c] = corner_convex(&r, c);
        cur = a;
    }

    /* Hertel-Mehlhorn: drop each diagonal whose two ends stay convex without it.  Straight
     * counts as convex: a comb's gap bottoms in a row would otherwise keep a fan of slivers. */
    for (uint32_t d = 0; d < nd; d++) {
        uint32_t n1 = diag[2 * d], n2 = diag[2 * d + 1]; /* n1: a -> b in P, n2: b -> a in Q */
        uint32_t np = nodes[n1].prev, nb = nodes[n1].next, qa = nodes[n2].next, qz = nodes[n2].prev;
        uint32_t va = nodes[n1].v, vb = nodes[n2].v;
        const double *pk = r.q[nodes[np].v], *q1 = r.q[nodes[nodes[qa].next].v];
        const double *qm = r.q[nodes[qz].v], *p1 = r.q[nodes[nodes[nb].next].v];
        const double *xa = r.q[va], *xb = r.q[vb];
        if (turn2(pk, xa, q1) >= -EPS_SIN * len2(pk, xa) * len2(xa, q1) &&
            turn2(qm, xb, p1) >= -EPS_SIN * len2(qm, xb) * len2(xb, p1)) {
            nodes[np].next = qa, nodes[qa].prev = np;
            nodes[qz].next = nb, nodes[nb].prev = qz;
            nodes[n1].dead = nodes[n2].dead = true;
        }
    }

    size_t used = 0;
    for (uint32_t k = 0; k < nn; k++) {
        if (nodes[k].dead || nodes[k].seen) continue;
        uint32_t count = 0, j = k;
        do {
            nodes[j].seen = true;
            corners[used + count++] = nodes[j].v;
            j = nodes[j].next;
        } while (j != k);
        sizes[(*nparts)++] = count;
        used += count;
    }
    common_free(mem);
    ring_release(&r);
    return NPSOFF_OK;
}

/* ---- the spiral ---- */

static void sorted_sides(const double (*pts)[3], const uint32_t t[3], double s[3]) {
    s[0] = dist3(pts[t[0]], pts[t[1]]);
    s[1] = dist3(pts[t[1]], pts[t[2]]);
    s[2] = dist3(pts[t[2]], pts[t[0]]);
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2 - i; j++)
            if (s[j] > s[j + 1]) {
                double x = s[j];
                s[j] = s[j + 1], s[j + 1] = x;
            }
}

static bool congruent(const double (*pts)[3], const uint32_t t[3], const uint32_t u[3]) {
    double s[3], w[3];
    sorted_sides(pts, t, s);
    sorted_sides(pts, u, w);
    double tol = EPS_CONGRUENT * fmax(s[2], w[2]);
    return fabs(s[0] - w[0]) <= tol && fabs(s[1] - w[1]) <= tol && fabs(s[2] - w[2]) <= tol;
}

/* Winds once: the turning angles of a convex ring add up to 2 pi (a pentagram's to 4 pi). */
static bool ring_convex(const ring *r) {
    double total = 0;
    uint32_t b = r->head;
    do {
        const double *qa = r->q[r->pv[b]], *qb = r->q[b], *qc = r->q[r->nx[b]];
        double t = turn2(qa, qb, qc);
        if (!(t > 0)) return false;
        double dt = (qb[0] - qa[0]) * (qc[0] - qb[0]) + (qb[1] - qa[1]) * (qc[1] - qb[1]);
        total += atan2(t, dt);
        b = r->nx[b];
    } while (b != r->head);
    return total < 3 * 3.14159265358979323846;
}

/* The search: level k cuts the k-th triangle from a ring of m - k corners.  A cut at b (with
 * neighbours a and c) makes triangle abc; its edges ab and bc are ring edges, on whose far
 * side lie the triangles owner[a] and owner[b] (NONE for the polygon's own edges). */
typedef struct spiral {
    const double (*pts)[3];
    ring *r;
    uint32_t *owner;        /* per corner: the triangle across its outgoing ring edge */
    uint32_t *cand, *tried; /* per level: the next corner to try, how many were tried */
    uint32_t *saved;        /* per level: owner[a] before the cut */
    uint32_t (*tris)[3];
} spiral;

static bool clash(const spiral *s, const uint32_t t[3], uint32_t other) {
    return other != NONE && congruent(s->pts, t, s->tris[other]);
}

static void spiral_undo(spiral *s, uint32_t level) {
    uint32_t a = s->tris[level][0], b = s->tris[level][1], c = s->tris[level][2];
    s->r->nx[a] = b, s->r->pv[c] = b, s->owner[a] = s->saved[level];
}

/* Runs the spiral; with check false it takes the first corner every time.  Returns false when
 * the checked search finds no way or runs out of budget; the ring is then whole again. */
static bool spiral_run(spiral *s, uint32_t start, bool check, size_t budget) {
    ring *r = s->r;
    const uint32_t m = r->m;
    uint32_t level = 0;
    s->cand[0] = start;
    s->tried[0] = 0;
    for (uint32_t i = 0, p = r->head; i < m; i++, p = r->nx[p])
        s->owner[p] = NONE;
    for (;;) {
        uint32_t size = m - level;
        if (size == 3) {
            uint32_t a = s->cand[level], b = r->nx[a], c = r->nx[b];
            uint32_t t[3] = {a, b, c};
            if (!check ||
                !(clash(s, t, s->owner[a]) || clash(s, t, s->owner[b]) || clash(s, t, s->owner[c]))) {
                memcpy(s->tris[level], t, sizeof t);
                return true;
            }
        } else if (budget == 0) {
            while (level > 0)
                spiral_undo(s, --level);
            return false;
        } else if (s->tried[level] < size) {
            uint32_t b = s->cand[level], a = r->pv[b], c = r->nx[b];
            s->cand[level] = c;
            s->tried[level]++;
            uint32_t t[3] = {a, b, c};
            if (check && (clash(s, t, s->owner[a]) || clash(s, t, s->owner[b]))) continue;
            budget--;
            memcpy(s->tris[level], t, sizeof t);
            s->saved[level] = s->owner[a];
            r->nx[a] = c, r->pv[c] = a;
            s->owner[a] = level;
            /* Skip c: the next cut is one corner further on, beside the one just kept. */
            level++;
            s->cand[level] = r->nx[c];
            s->tried[level] = 0;
            continue;
        }
        /* Every choice at this level failed: take back the cut before it. */
        if (level == 0) return false;
        spiral_undo(s, --level);
    }
}

npsoff_status shatter_spiral(const double (*pts)[3], size_t n, const double normal[3], uint32_t (*tris)[3],
                             size_t *ntris) {
    return shatter_spiral_search(pts, n, normal, n >= 3 ? SHATTER_SPIRAL_BUDGET(n) : 0, tris, ntris);
}

npsoff_status shatter_spiral_search(const double (*pts)[3], size_t n, const double normal[3], size_t budget,
                                    uint32_t (*tris)[3], size_t *ntris) {
    *ntris = 0;
    ring r;
    npsoff_status st = ring_make(pts, n, normal, &r);
    if (st != NPSOFF_OK) return st;
    if (r.m == 0) {
        ring_release(&r);
        return NPSOFF_OK;
    }
    if (!ring_convex(&r)) {
        ring_release(&r);
        return NPSOFF_ERR_ARGUMENT;
    }
    uint32_t *mem = common_malloc((n + 3 * (size_t)r.m) * sizeof(uint32_t));
    if (!mem) {
        ring_release(&r);
        return NPSOFF_ERR_NOMEM;
    }
    spiral s = {pts, &r, mem, mem + n, mem + n + r.m, mem + n + 2 * (size_t)r.m, tris};
    /* The first cut is at the corner after the head, so a clean polygon starts with (0, 1, 2). */
    uint32_t start = r.m == 3 ? r.head : r.nx[r.head];
    if (!spiral_run(&s, start, true, budget)) (void)spiral_run(&s, start, false, SIZE_MAX);
    *ntris = r.m - 2;
    common_free(mem);
    ring_release(&r);
    return NPSOFF_OK;
}

/* ---- refinement ---- */

void shatter_tris_release(shatter_tris *list) {
    common_free(list->t);
    list->t = NULL;
    list->count = list->cap = 0;
}

static double d2(const double a[3], const double b[3]) {
    double d[3];
    sub3(a, b, d);
    return dot3(d, d);
}

npsoff_status shatter_refine(const double tri[3][3], double max_edge, shatter_tris *list) {
    if (!(max_edge > 0) || isnan(max_edge)) return NPSOFF_ERR_ARGUMENT;
    for (int k = 0; k < 3; k++)
        if (!finite3(tri[k])) return NPSOFF_ERR_ARGUMENT;
    const size_t start = list->count;
    if (common_grow((void **)&list->t, &list->cap, start + 1, sizeof *list->t) != 0) return NPSOFF_ERR_NOMEM;
    memcpy(list->t[start], tri, sizeof *list->t);
    list->count = start + 1;
    const double lim = max_edge * max_edge;
    /* Piece i is split in place: its first half stays at i (and is looked at again), the
     * second goes to the end, so the list itself is the work queue. */
    for (size_t i = start; i < list->count;) {
        double(*t)[3] = list->t[i];
        double e[3] = {d2(t[0], t[1]), d2(t[1], t[2]), d2(t[2], t[0])};
        int k = e[1] > e[0] ? 1 : 0;
        if (e[2] > e[k]) k = 2;
        if (!(e[k] > lim)) {
            i++;
            continue;
        }
        if (list->count - start >= SHATTER_MAX_SHARDS) {
            list->count = start;
            return NPSOFF_ERR_LIMIT;
        }
        if (common_grow((void **)&list->t, &list->cap, list->count + 1, sizeof *list->t) != 0) {
            list->count = start;
            return NPSOFF_ERR_NOMEM;
        }
        t = list->t[i];
        /* Edge k runs from corner k to corner k+1; the opposite corner is k+2. */
        int j = (k + 1) % 3, o = (k + 2) % 3;
        double mid[3], pk[3], pj[3], po[3];
        memcpy(pk, t[k], sizeof pk);
        memcpy(pj, t[j], sizeof pj);
        memcpy(po, t[o], sizeof po);
        for (int c = 0; c < 3; c++)
            mid[c] = 0.5 * (pk[c] + pj[c]);
        double(*u)[3] = list->t[list->count++];
        memcpy(t[0], pk, sizeof pk), memcpy(t[1], mid, sizeof mid), memcpy(t[2], po, sizeof po);
        memcpy(u[0], mid, sizeof mid), memcpy(u[1], pj, sizeof pj), memcpy(u[2], po, sizeof po);
    }
    return NPSOFF_OK;
}

/* ---- shards ---- */

shatter_def shatter_default_def(void) {
    shatter_def d;
    d.blast = shatter_default_blast();
    d.duration = npsoff_default.force_duration;
    d.mass = 1;
    d.max_edge = SHATTER_MAX_EDGE;
    return d;
}

npsoff_status shatter_polygon(const double (*pts)[3], size_t n, const double normal[3],
                              const shatter_def *def, shatter_shard **shards, size_t *count) {
    *shards = NULL;
    *count = 0;
    if (!isfinite(def->duration) || def->duration < 0 || !isfinite(def->mass) || !(def->mass > 0) ||
        isnan(def->max_edge) || !(def->max_edge > 0) || !blast_valid(&def->blast))
        return NPSOFF_ERR_ARGUMENT;
    frame f;
    npsoff_status st = frame_make(pts, n, normal, &f);
    if (st != NPSOFF_OK) return st;

    /* Scratch: the parts' corners and sizes, one part's points, and the spiral's triangles. */
    size_t maxp = SHATTER_MAX_PARTS(n), maxc = SHATTER_MAX_PART_CORNERS(n);
    size_t bytes = (maxc + maxp + 3 * maxp) * sizeof(uint32_t) + n * sizeof(double[3]);
    double(*part)[3] = common_malloc(bytes);
    if (!part) return NPSOFF_ERR_NOMEM;
    uint32_t *corners = (uint32_t *)(part + n), *sizes = corners + maxc;
    uint32_t(*tris)[3] = (uint32_t(*)[3])(sizes + maxp);
    shatter_tris list = {NULL, 0, 0};
    size_t nparts = 0;
    st = shatter_convex_split(pts, n, f.nz, corners, sizes, &nparts);
    for (size_t k = 0, first = 0; st == NPSOFF_OK && k < nparts; first += sizes[k++]) {
        for (uint32_t i = 0; i < sizes[k]; i++)
            memcpy(part[i], pts[corners[first + i]], sizeof part[i]);
        size_t nt = 0;
        st = shatter_spiral((const double(*)[3])part, sizes[k], f.nz, tris, &nt);
        for (size_t t = 0; st == NPSOFF_OK && t < nt; t++) {
            double tri[3][3];
            for (int c = 0; c < 3; c++)
                memcpy(tri[c], part[tris[t][c]], sizeof tri[c]);
            st = shatter_refine((const double(*)[3])tri, def->max_edge, &list);
            if (st == NPSOFF_OK && list.count > SHATTER_MAX_SHARDS) st = NPSOFF_ERR_LIMIT;
        }
    }
    common_free(part);
    if (st != NPSOFF_OK || list.count == 0) {
        shatter_tris_release(&list);
        return st;
    }

    shatter_shard *out = common_calloc(list.count, sizeof *out);
    if (!out) {
        shatter_tris_release(&list);
        return NPSOFF_ERR_NOMEM;
    }
    double total = 0;
    for (size_t i = 0; i < list.count; i++) {
        shatter_shard *s = &out[i];
        memcpy(s->p, list.t[i], sizeof s->p);
        double e1[3], e2[3], c[3];
        sub3(s->p[1], s->p[0], e1);
        sub3(s->p[2], s->p[0], e2);
        cross3(e1, e2, c);
        double len = sqrt(dot3(c, c));
        s->area = 0.5 * len;
        for (int k = 0; k < 3; k++) {
            s->centroid[k] = (s->p[0][k] + s->p[1][k] + s->p[2][k]) / 3;
            s->normal[k] = len > 0 ? c[k] / len : f.nz[k];
        }
        total += s->area;
    }
    for (size_t i = 0; i < list.count; i++) {
        shatter_shard *s = &out[i];
        s->mass = def->mass * (s->area / total);
        /* Each shard's own pressure, in the polygon's plane (its points are finite, the normal
         * unit, the blast checked). */
        frame sf;
        shatter_hit hit;
        frame_axes((const double(*)[3])s->p, 3, f.nz, &sf);
        hit_polygon((const double(*)[3])s->p, 3, &sf, &def->blast, &hit);
        s->pressure = hit.pressure;
        for (int k = 0; k < 3; k++) {
            s->force[k] = sat(hit.pressure * s->area) * hit.push[k];
            s->impulse[k] = sat(s->force[k] * def->duration);
            s->velocity[k] = sat(s->impulse[k] / s->mass);
        }
    }
    *shards = out;
    *count = list.count;
    shatter_tris_release(&list);
    return NPSOFF_OK;
}
