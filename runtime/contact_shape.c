/* contact_shape.c - collision shapes: spheres, boxes, ellipsoids, convex hulls (built here from
 * points), static triangle meshes with their bounding volume hierarchy, and planes; their world
 * boxes and support points.  docs/contact.md section 2. */
#include <float.h>
#include <stdlib.h>
#include <string.h>

#include "../common/alloc.h"
#include "contact_internal.h"

/* ---- hulls ---- */

void rt_hull_free(rt_hull *h) {
    if (!h) return;
    common_free(h->verts);
    common_free(h->fnormal);
    common_free(h->foffset);
    common_free(h->ffirst);
    common_free(h->fcount);
    common_free(h->fverts);
    common_free(h->edges);
    common_free(h->dirs);
    common_free(h);
}

/* Fills a hull's edges (each once) and their distinct directions from its faces, and its
 * centroid and inner radius. */
static npsoff_status hull_finish(rt_hull *h) {
    size_t nloop = 0;
    for (uint32_t f = 0; f < h->nfaces; f++)
        nloop += h->fcount[f];
    h->edges = common_calloc(nloop / 2 + 1, sizeof *h->edges);
    h->dirs = common_calloc(nloop / 2 + 1, sizeof *h->dirs);
    if (!h->edges || !h->dirs) return NPSOFF_ERR_NOMEM;
    h->nedges = h->ndirs = 0;
    for (uint32_t f = 0; f < h->nfaces; f++)
        for (uint32_t i = 0; i < h->fcount[f]; i++) {
            uint32_t a = h->fverts[h->ffirst[f] + i], b = h->fverts[h->ffirst[f] + (i + 1) % h->fcount[f]];
            if (a > b) continue; /* each edge is walked both ways, once by each face: keep a < b */
            if (h->nedges >= nloop / 2 + 1) break;
            h->edges[h->nedges][0] = a;
            h->edges[h->nedges][1] = b;
            h->nedges++;
            rt_v3 d = v3_norm(v3_sub(h->verts[b], h->verts[a]));
            bool seen = false;
            for (uint32_t k = 0; k < h->ndirs && !seen; k++)
                if (v3_len2(v3_cross(d, h->dirs[k])) < 1e-18) seen = true;
            if (!seen) h->dirs[h->ndirs++] = d;
        }
    rt_v3 c = v3(0, 0, 0);
    for (uint32_t i = 0; i < h->nverts; i++)
        c = v3_add(c, h->verts[i]);
    h->centroid = v3_scale(c, 1.0 / h->nverts);
    h->inner = INFINITY;
    for (uint32_t f = 0; f < h->nfaces; f++) {
        double dist = h->foffset[f] - v3_dot(h->fnormal[f], h->centroid);
        if (dist < h->inner) h->inner = dist;
    }
    return NPSOFF_OK;
}

static rt_hull *hull_alloc(uint32_t nverts, uint32_t nfaces, size_t nloop) {
    rt_hull *h = common_calloc(1, sizeof *h);
    if (!h) return NULL;
    h->nverts = nverts;
    h->nfaces = nfaces;
    h->verts = common_calloc(nverts, sizeof *h->verts);
    h->fnormal = common_calloc(nfaces, sizeof *h->fnormal);
    h->foffset = common_calloc(nfaces, sizeof *h->foffset);
    h->ffirst = common_calloc(nfaces, sizeof *h->ffirst);
    h->fcount = common_calloc(nfaces, sizeof *h->fcount);
    h->fverts = common_calloc(nloop, sizeof *h->fverts);
    if (!h->verts || !h->fnormal || !h->foffset || !h->ffirst || !h->fcount || !h->fverts) {
        rt_hull_free(h);
        return NULL;
    }
    return h;
}

npsoff_status rt_hull_box(rt_v3 center, rt_v3 half, rt_hull **out) {
    /* Corner i has x = +half.x when bit 0 of i is set, y with bit 1, z with bit 2. */
    static const uint32_t faces[6][4] = {{1, 3, 7, 5}, {0, 4, 6, 2}, {2, 6, 7, 3},
                                         {0, 1, 5, 4}, {4, 5, 7, 6}, {0, 2, 3, 1}};
    static const double normals[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    rt_hull *h = hull_alloc(8, 6, 24);
    if (!h) return NPSOFF_ERR_NOMEM;
    for (uint32_t i = 0; i < 8; i++)
        h->verts[i] = v3(center.x + (i & 1 ? half.x : -half.x), center.y + (i & 2 ? half.y : -half.y),
                         center.z + (i & 4 ? half.z : -half.z));
    for (uint32_t f = 0; f < 6; f++) {
        h->fnormal[f] = v3_from(normals[f]);
        h->foffset[f] = v3_dot(h->fnormal[f], center) + fabs(v3_dot(h->fnormal[f], half));
        h->ffirst[f] = 4 * f;
        h->fcount[f] = 4;
        for (int k = 0; k < 4; k++)
            h->fverts[4 * f + (uint32_t)k] = faces[f][k];
    }
    h->box = true;
    h->center = center;
    h->half = half;
    npsoff_status st = hull_finish(h);
    if (st != NPSOFF_OK) {
        rt_hull_free(h);
        return st;
    }
    *out = h;
    return NPSOFF_OK;
}

/* The incremental hull: a triangle list with outward normals.  Each point outside the current
 * hull removes the faces it sees and joins the horizon's edges to itself.  O(n f), enough for
 * the vertex counts objects have, and deterministic (points in input order). */
typedef struct htri {
    uint32_t v[3];
    rt_v3 n;
    double d;
    bool dead;
} htri;

typedef struct hbuild {
    const rt_v3 *p;
    htri *t;
    size_t nt, cap;
    uint32_t (*edge)[2]; /* the visible faces' directed edges, scratch */
    size_t nedge, edge_cap;
} hbuild;

static bool tri_push(hbuild *b, uint32_t a, uint32_t c, uint32_t d) {
    if (common_grow((void **)&b->t, &b->cap, b->nt + 1, sizeof *b->t) != 0) return false;
    htri *t = &b->t[b->nt++];
    t->v[0] = a, t->v[1] = c, t->v[2] = d;
    t->n = v3_norm(v3_cross(v3_sub(b->p[c], b->p[a]), v3_sub(b->p[d], b->p[a])));
    t->d = v3_dot(t->n, b->p[a]);
    t->dead = false;
    return true;
}

npsoff_status rt_hull_build(const rt_v3 *pts, size_t n, rt_hull **out) {
    *out = NULL;
    if (n < 4) return NPSOFF_ERR_ARGUMENT;
    rt_v3 lo = pts[0], hi = pts[0];
    for (size_t i = 1; i < n; i++)
        lo = v3_min(lo, pts[i]), hi = v3_max(hi, pts[i]);
    double size = v3_len(v3_sub(hi, lo)), tol = 1e-10 * size;
    if (!(size > 0) || !isfinite(size)) return NPSOFF_ERR_ARGUMENT;
    /* The first tetrahedron: the lowest x, the farthest from it, from their line, from their plane. */
    size_t i0 = 0, i1 = 0, i2 = 0, i3 = 0;
    for (size_t i = 1; i < n; i++)
        if (pts[i].x < pts[i0].x) i0 = i;
    double best = -1;
    for (size_t i = 0; i < n; i++) {
        double d = v3_len2(v3_sub(pts[i], pts[i0]));
        if (d > best) best = d, i1 = i;
    }
    rt_v3 axis = v3_norm(v3_sub(pts[i1], pts[i0]));
    best = -1;
    for (size_t i = 0; i < n; i++) {
        rt_v3 r = v3_sub(pts[i], pts[i0]);
        double d = v3_len2(v3_sub(r, v3_scale(axis, v3_dot(r, axis))));
        if (d > best) best = d, i2 = i;
    }
    if (!(sqrt(best) > tol)) return NPSOFF_ERR_ARGUMENT;
    rt_v3 pn = v3_norm(v3_cross(v3_sub(pts[i1], pts[i0]), v3_sub(pts[i2], pts[i0])));
    best = -1;
    double side = 0;
    for (size_t i = 0; i < n; i++) {
        double d = v3_dot(pn, v3_sub(pts[i], pts[i0]));
        if (fabs(d) > best) best = fabs(d), i3 = i, side = d;
    }
    if (!(best > tol)) return NPSOFF_ERR_ARGUMENT;
    hbuild b;
    memset(&b, 0, sizeof b);
    b.p = pts;
    uint32_t a0 = (uint32_t)i0, a1 = (uint32_t)i1, a2 = (uint32_t)i2, a3 = (uint32_t)i3;
    if (side > 0) { /* i3 above the plane (i0 i1 i2): that face must be wound the other way */
        uint32_t t = a1;
        a1 = a2;
        a2 = t;
    }
    npsoff_status st = NPSOFF_OK;
    if (!tri_push(&b, a0, a1, a2) || !tri_push(&b, a0, a3, a1) || !tri_push(&b, a1, a3, a2) ||
        !tri_push(&b, a2, a3, a0))
        st = NPSOFF_ERR_NOMEM;
    for (size_t i = 0; i < n && st == NPSOFF_OK; i++) {
        if (i == i0 || i == i1 || i == i2 || i == i3) continue;
        rt_v3 p = pts[i];
        b.nedge = 0;
        bool seen = false;
        for (size_t t = 0; t < b.nt && st == NPSOFF_OK; t++) {
            htri *f = &b.t[t];
            if (f->dead || !(v3_dot(f->n, p) - f->d > tol)) continue;
            seen = true;
            f->dead = true;
            if (common_grow((void **)&b.edge, &b.edge_cap, b.nedge + 3, sizeof *b.edge) != 0) {
                st = NPSOFF_ERR_NOMEM;
                break;
            }
            for (int k = 0; k < 3; k++) {
                b.edge[b.nedge][0] = f->v[k];
                b.edge[b.nedge][1] = f->v[(k + 1) % 3];
                b.nedge++;
            }
        }
        if (!seen || st != NPSOFF_OK) continue;
        /* The horizon: visible edges whose reverse is not visible, joined to p. */
        for (size_t e = 0; e < b.nedge && st == NPSOFF_OK; e++) {
            bool twin = false;
            for (size_t g = 0; g < b.nedge && !twin; g++)
                twin = b.edge[g][0] == b.edge[e][1] && b.edge[g][1] == b.edge[e][0];
            if (!twin && !tri_push(&b, b.edge[e][0], b.edge[e][1], (uint32_t)i)) st = NPSOFF_ERR_NOMEM;
        }
        /* Now and then drop the dead faces, so that the scans stay short. */
        if (st == NPSOFF_OK && b.nt > 64) {
            size_t live = 0;
            for (size_t t = 0; t < b.nt; t++)
                if (!b.t[t].dead) b.t[live++] = b.t[t];
            b.nt = live;
        }
    }
    common_free(b.edge);
    if (st != NPSOFF_OK) {
        common_free(b.t);
        return st;
    }
    size_t nt = 0;
    for (size_t t = 0; t < b.nt; t++)
        if (!b.t[t].dead) b.t[nt++] = b.t[t];
    /* Coplanar neighbours merge into one polygon face: a cube's hull has six faces, not twelve
     * triangles (the manifold clips against whole faces).  A group is grown from a seed over
     * shared edges to triangles of the same plane. */
    uint32_t *group = common_calloc(nt, sizeof *group), *stack = common_calloc(nt, sizeof *stack);
    uint32_t *remap = common_calloc(n, sizeof *remap);
    uint32_t(*loop)[2] = common_calloc(3 * nt + 1, sizeof *loop);
    uint32_t *fv = common_calloc(3 * nt + 1, sizeof *fv);
    rt_v3 *fn = common_calloc(nt, sizeof *fn);
    uint32_t *ff = common_calloc(nt, sizeof *ff), *fc = common_calloc(nt, sizeof *fc);
    if (!group || !stack || !remap || !loop || !fv || !fn || !ff || !fc) st = NPSOFF_ERR_NOMEM;
    uint32_t ngroups = 0;
    size_t nfv = 0;
    for (size_t t = 0; t < nt && st == NPSOFF_OK; t++)
        group[t] = UINT32_MAX;
    for (size_t seed = 0; seed < nt && st == NPSOFF_OK; seed++) {
        if (group[seed] != UINT32_MAX) continue;
        uint32_t g = ngroups++;
        size_t top = 0, nl = 0;
        group[seed] = g;
        stack[top++] = (uint32_t)seed;
        rt_v3 normal = v3(0, 0, 0);
        while (top) {
            uint32_t t = stack[--top];
            const htri *f = &b.t[t];
            rt_v3 area = v3_cross(v3_sub(pts[f->v[1]], pts[f->v[0]]), v3_sub(pts[f->v[2]], pts[f->v[0]]));
            normal = v3_add(normal, area);
            for (int k = 0; k < 3; k++) {
                loop[nl][0] = f->v[k];
                loop[nl][1] = f->v[(k + 1) % 3];
                nl++;
            }
            for (size_t u = 0; u < nt; u++) {
                if (group[u] != UINT32_MAX) continue;
                const htri *h = &b.t[u];
                if (v3_dot(h->n, b.t[seed].n) < 1 - 1e-9 || fabs(h->d - b.t[seed].d) > 4 * tol) continue;
                bool shares = false;
                for (int k = 0; k < 3 && !shares; k++)
                    for (int j = 0; j < 3 && !shares; j++)
                        shares = h->v[k] == f->v[(j + 1) % 3] && h->v[(k + 1) % 3] == f->v[j];
                if (shares) {
                    group[u] = g;
                    stack[top++] = (uint32_t)u;
                }
            }
        }
        /* The boundary: edges of the group whose reverse is not in it, chained into a loop. */
        size_t first = nfv, start = SIZE_MAX;
        for (size_t e = 0; e < nl; e++) {
            bool twin = false;
            for (size_t h = 0; h < nl && !twin; h++)
                twin = loop[h][0] == loop[e][1] && loop[h][1] == loop[e][0];
            if (twin)
                loop[e][0] = loop[e][1] = UINT32_MAX;
            else if (start == SIZE_MAX)
                start = e;
        }
        if (start == SIZE_MAX) continue;
        uint32_t v = loop[start][0];
        for (size_t guard = 0; guard < nl; guard++) {
            fv[nfv++] = v;
            uint32_t next = UINT32_MAX;
            for (size_t e = 0; e < nl && next == UINT32_MAX; e++)
                if (loop[e][0] == v) next = loop[e][1];
            if (next == UINT32_MAX || next == fv[first]) break;
            v = next;
        }
        fn[g] = v3_norm(normal);
        ff[g] = (uint32_t)first;
        fc[g] = (uint32_t)(nfv - first);
    }
    rt_hull *h = NULL;
    if (st == NPSOFF_OK) {
        /* The corners that faces use, renumbered in input order. */
        for (size_t i = 0; i < n; i++)
            remap[i] = UINT32_MAX;
        for (size_t k = 0; k < nfv; k++)
            remap[fv[k]] = 0;
        uint32_t nv = 0;
        for (size_t i = 0; i < n; i++)
            if (remap[i] == 0) remap[i] = nv++;
        h = hull_alloc(nv, ngroups, nfv ? nfv : 1);
        if (!h) st = NPSOFF_ERR_NOMEM;
        for (size_t i = 0; h && i < n; i++)
            if (remap[i] != UINT32_MAX) h->verts[remap[i]] = pts[i];
        for (uint32_t g = 0; h && g < ngroups; g++) {
            h->fnormal[g] = fn[g];
            h->ffirst[g] = ff[g];
            h->fcount[g] = fc[g];
            double off = -INFINITY;
            for (uint32_t k = 0; k < fc[g]; k++) {
                h->fverts[ff[g] + k] = remap[fv[ff[g] + k]];
                off = fmax(off, v3_dot(fn[g], pts[fv[ff[g] + k]]));
            }
            h->foffset[g] = off;
        }
        if (h && (st = hull_finish(h)) != NPSOFF_OK) {
            rt_hull_free(h);
            h = NULL;
        }
    }
    common_free(group);
    common_free(stack);
    common_free(remap);
    common_free(loop);
    common_free(fv);
    common_free(fn);
    common_free(ff);
    common_free(fc);
    common_free(b.t);
    if (st != NPSOFF_OK) return st;
    *out = h;
    return NPSOFF_OK;
}

/* ---- bounding volume hierarchies ---- */

void rt_bvh_free(rt_bvh *t) {
    common_free(t->nodes);
    common_free(t->order);
    memset(t, 0, sizeof *t);
}

typedef struct bvh_sort {
    const rt_v3 *lo, *hi;
    int axis;
} bvh_sort;

static double centre_of(const bvh_sort *s, uint32_t i) {
    return v3_get(s->lo[i], s->axis) + v3_get(s->hi[i], s->axis);
}

/* Insertion sort by centre (ties by index), used on small ranges; larger ones use a merge
 * sort through scratch so that the build stays O(n log^2 n) and deterministic. */
static void sort_range(const bvh_sort *s, uint32_t *a, uint32_t *tmp, size_t n) {
    if (n < 24) {
        for (size_t i = 1; i < n; i++) {
            uint32_t x = a[i];
            double cx = centre_of(s, x);
            size_t j = i;
            while (j > 0 && (centre_of(s, a[j - 1]) > cx || (centre_of(s, a[j - 1]) == cx && a[j - 1] > x))) {
                a[j] = a[j - 1];
                j--;
            }
            a[j] = x;
        }
        return;
    }
    size_t h = n / 2;
    sort_range(s, a, tmp, h);
    sort_range(s, a + h, tmp, n - h);
    size_t i = 0, j = h, k = 0;
    while (i < h && j < n) {
        double ci = centre_of(s, a[i]), cj = centre_of(s, a[j]);
        tmp[k++] = (ci < cj || (ci == cj && a[i] < a[j])) ? a[i++] : a[j++];
    }
    while (i < h)
        tmp[k++] = a[i++];
    while (j < n)
        tmp[k++] = a[j++];
    memcpy(a, tmp, n * sizeof *a);
}

static void bvh_node_box(rt_bvh_node *nd, const rt_v3 *lo, const rt_v3 *hi, const uint32_t *items, size_t n) {
    rt_v3 l = v3(INFINITY, INFINITY, INFINITY), h = v3(-INFINITY, -INFINITY, -INFINITY);
    for (size_t i = 0; i < n; i++)
        l = v3_min(l, lo[items[i]]), h = v3_max(h, hi[items[i]]);
    v3_put(l, nd->lo);
    v3_put(h, nd->hi);
}

npsoff_status rt_bvh_build(rt_bvh *t, const rt_v3 *lo, const rt_v3 *hi, size_t n) {
    memset(t, 0, sizeof *t);
    if (n == 0) return NPSOFF_OK;
    if (n > UINT32_MAX / 2) return NPSOFF_ERR_LIMIT;
    t->nodes = common_calloc(2 * n, sizeof *t->nodes);
    t->order = common_calloc(n, sizeof *t->order);
    uint32_t *tmp = common_calloc(n, sizeof *tmp);
    /* An explicit stack of (node, first, count): the depth is at most log2 n + 1. */
    size_t(*stack)[3] = common_calloc(130, sizeof *stack);
    if (!t->nodes || !t->order || !tmp || !stack) {
        common_free(tmp);
        common_free(stack);
        rt_bvh_free(t);
        return NPSOFF_ERR_NOMEM;
    }
    for (size_t i = 0; i < n; i++)
        t->order[i] = (uint32_t)i;
    t->nitems = n;
    t->nnodes = 1;
    size_t top = 0;
    stack[top][0] = 0, stack[top][1] = 0, stack[top][2] = n, top++;
    while (top) {
        top--;
        size_t node = stack[top][0], first = stack[top][1], count = stack[top][2];
        rt_bvh_node *nd = &t->nodes[node];
        bvh_node_box(nd, lo, hi, t->order + first, count);
        if (count <= 4 || top >= 126) {
            nd->first = (uint32_t)first;
            nd->count = (uint32_t)count;
            continue;
        }
        /* Split at the median of the centres along the longest side of the node. */
        double ext[3] = {nd->hi[0] - nd->lo[0], nd->hi[1] - nd->lo[1], nd->hi[2] - nd->lo[2]};
        bvh_sort s = {lo, hi, ext[0] >= ext[1] && ext[0] >= ext[2] ? 0 : ext[1] >= ext[2] ? 1 : 2};
        sort_range(&s, t->order + first, tmp, count);
        size_t left = t->nnodes;
        t->nnodes += 2;
        nd->first = (uint32_t)left;
        nd->count = 0;
        size_t half = count / 2;
        stack[top][0] = left, stack[top][1] = first, stack[top][2] = half, top++;
        stack[top][0] = left + 1, stack[top][1] = first + half, stack[top][2] = count - half, top++;
    }
    common_free(tmp);
    common_free(stack);
    return NPSOFF_OK;
}

/* Children come after their parent (rt_bvh_build numbers them so): from the last node back,
 * every child is done before its parent. */
void rt_bvh_refit(rt_bvh *t, const rt_v3 *lo, const rt_v3 *hi) {
    for (size_t k = t->nnodes; k-- > 0;) {
        rt_bvh_node *nd = &t->nodes[k];
        if (nd->count) {
            bvh_node_box(nd, lo, hi, t->order + nd->first, nd->count);
            continue;
        }
        const rt_bvh_node *l = &t->nodes[nd->first], *r = &t->nodes[nd->first + 1];
        for (int i = 0; i < 3; i++) {
            nd->lo[i] = fmin(l->lo[i], r->lo[i]);
            nd->hi[i] = fmax(l->hi[i], r->hi[i]);
        }
    }
}

/* ---- meshes ---- */

static void mesh_free(rt_mesh *m) {
    if (!m) return;
    common_free(m->verts);
    common_free(m->tris);
    rt_bvh_free(&m->bvh);
    common_free(m);
}

static npsoff_status mesh_make(const npsoff_collision_def *def, rt_mesh **out) {
    rt_mesh *m = common_calloc(1, sizeof *m);
    if (!m) return NPSOFF_ERR_NOMEM;
    m->verts = common_calloc(def->nvertices, sizeof *m->verts);
    m->tris = common_calloc(def->ntriangles ? def->ntriangles : 1, sizeof *m->tris);
    rt_v3 *lo = common_calloc(def->ntriangles ? def->ntriangles : 1, sizeof *lo);
    rt_v3 *hi = common_calloc(def->ntriangles ? def->ntriangles : 1, sizeof *hi);
    npsoff_status st = m->verts && m->tris && lo && hi ? NPSOFF_OK : NPSOFF_ERR_NOMEM;
    if (st == NPSOFF_OK) {
        m->nverts = def->nvertices;
        for (size_t i = 0; i < def->nvertices; i++)
            m->verts[i] = v3_from(def->vertices[i]);
        m->lo = v3(INFINITY, INFINITY, INFINITY);
        m->hi = v3(-INFINITY, -INFINITY, -INFINITY);
        for (size_t t = 0; t < def->ntriangles; t++) {
            rt_tri *tr = &m->tris[m->ntris];
            for (int k = 0; k < 3; k++)
                tr->v[k] = def->triangles[t][k];
            rt_v3 a = m->verts[tr->v[0]], b = m->verts[tr->v[1]], c = m->verts[tr->v[2]];
            rt_v3 nn = v3_cross(v3_sub(b, a), v3_sub(c, a));
            if (!(v3_len(nn) > 0)) continue; /* no area: it cannot be touched */
            tr->n = v3_norm(nn);
            tr->polygon = def->triangle_polygon ? def->triangle_polygon[t] : NPSOFF_NONE;
            lo[m->ntris] = v3_min(a, v3_min(b, c));
            hi[m->ntris] = v3_max(a, v3_max(b, c));
            m->lo = v3_min(m->lo, lo[m->ntris]);
            m->hi = v3_max(m->hi, hi[m->ntris]);
            m->ntris++;
        }
        st = rt_bvh_build(&m->bvh, lo, hi, m->ntris);
    }
    common_free(lo);
    common_free(hi);
    if (st != NPSOFF_OK) {
        mesh_free(m);
        return st;
    }
    *out = m;
    return NPSOFF_OK;
}

/* ---- shapes ---- */

void rt_geom_free(rt_geom *s) {
    rt_hull_free(s->hull);
    mesh_free(s->mesh);
    memset(s, 0, sizeof *s);
}

npsoff_status rt_geom_make(const npsoff_collision_def *def, rt_geom *out) {
    memset(out, 0, sizeof *out);
    out->type = def->shape;
    out->center = v3_from(def->center);
    out->half = v3_from(def->half_extent);
    out->radius = def->radius;
    npsoff_status st = NPSOFF_OK;
    switch (def->shape) {
    case NPSOFF_SHAPE_SPHERE:
        out->bcenter = out->center;
        out->bradius = out->inner = def->radius;
        break;
    case NPSOFF_SHAPE_BOX:
    case NPSOFF_SHAPE_ELLIPSOID:
        if (def->shape == NPSOFF_SHAPE_BOX &&
            (st = rt_hull_box(out->center, out->half, &out->hull)) != NPSOFF_OK)
            return st;
        out->bcenter = out->center;
        out->bradius = v3_len(out->half);
        out->inner = fmin(out->half.x, fmin(out->half.y, out->half.z));
        if (def->shape == NPSOFF_SHAPE_ELLIPSOID)
            out->bradius = fmax(out->half.x, fmax(out->half.y, out->half.z));
        break;
    case NPSOFF_SHAPE_HULL: {
        rt_v3 *p = common_calloc(def->npoints, sizeof *p);
        if (!p) return NPSOFF_ERR_NOMEM;
        for (size_t i = 0; i < def->npoints; i++)
            p[i] = v3_from(def->points[i]);
        st = rt_hull_build(p, def->npoints, &out->hull);
        common_free(p);
        if (st != NPSOFF_OK) return st;
        const rt_hull *h = out->hull;
        rt_v3 lo = h->verts[0], hi = h->verts[0];
        for (uint32_t i = 1; i < h->nverts; i++)
            lo = v3_min(lo, h->verts[i]), hi = v3_max(hi, h->verts[i]);
        out->bcenter = v3_scale(v3_add(lo, hi), 0.5);
        for (uint32_t i = 0; i < h->nverts; i++)
            out->bradius = fmax(out->bradius, v3_len(v3_sub(h->verts[i], out->bcenter)));
        out->inner = h->inner;
        break;
    }
    case NPSOFF_SHAPE_POLYGONS:
        if ((st = mesh_make(def, &out->mesh)) != NPSOFF_OK) return st;
        out->bcenter = v3_scale(v3_add(out->mesh->lo, out->mesh->hi), 0.5);
        out->bradius = out->mesh->ntris ? 0.5 * v3_len(v3_sub(out->mesh->hi, out->mesh->lo)) : 0;
        out->inner = INFINITY;
        break;
    case NPSOFF_SHAPE_PLANE:
        out->bradius = INFINITY;
        out->inner = INFINITY;
        break;
    case NPSOFF_SHAPE_NONE:
    case NPSOFF_SHAPE_COUNT:
    default: break;
    }
    return NPSOFF_OK;
}

void rt_geom_aabb(const rt_geom *s, const rt_xf *x, rt_v3 *lo, rt_v3 *hi) {
    if (rt_geom_aabb_simple(s, x, lo, hi)) return;
    switch (s->type) {
    case NPSOFF_SHAPE_HULL: {
        const rt_hull *h = s->hull;
        rt_v3 l = v3(INFINITY, INFINITY, INFINITY), g = v3(-INFINITY, -INFINITY, -INFINITY);
        for (uint32_t i = 0; i < h->nverts; i++) {
            rt_v3 p = xf_apply(x, h->verts[i]);
            l = v3_min(l, p), g = v3_max(g, p);
        }
        *lo = l, *hi = g;
        return;
    }
    case NPSOFF_SHAPE_POLYGONS: {
        const rt_mesh *m = s->mesh;
        rt_v3 l = v3(INFINITY, INFINITY, INFINITY), g = v3(-INFINITY, -INFINITY, -INFINITY);
        if (!m->ntris) {
            *lo = *hi = x->p;
            return;
        }
        for (int i = 0; i < 8; i++) {
            rt_v3 c = v3(i & 1 ? m->hi.x : m->lo.x, i & 2 ? m->hi.y : m->lo.y, i & 4 ? m->hi.z : m->lo.z);
            rt_v3 p = xf_apply(x, c);
            l = v3_min(l, p), g = v3_max(g, p);
        }
        *lo = l, *hi = g;
        return;
    }
    case NPSOFF_SHAPE_PLANE:
    case NPSOFF_SHAPE_NONE:
    case NPSOFF_SHAPE_COUNT:
    default:
        *lo = v3(-INFINITY, -INFINITY, -INFINITY);
        *hi = v3(INFINITY, INFINITY, INFINITY);
        return;
    }
}

rt_v3 rt_geom_support(const rt_geom *s, const rt_xf *x, rt_v3 d) {
    rt_v3 l = m3_tmul(&x->r, d), p;
    switch (s->type) {
    case NPSOFF_SHAPE_SPHERE: {
        double n = v3_len(l);
        p = n > 0 ? v3_mad(s->center, l, s->radius / n) : s->center;
        break;
    }
    case NPSOFF_SHAPE_ELLIPSOID: {
        rt_v3 hl = v3(s->half.x * l.x, s->half.y * l.y, s->half.z * l.z);
        double n = v3_len(hl);
        p = n > 0 ? v3_add(s->center, v3(s->half.x * hl.x / n, s->half.y * hl.y / n, s->half.z * hl.z / n))
                  : s->center;
        break;
    }
    case NPSOFF_SHAPE_BOX:
        p = v3_add(s->center, v3(l.x >= 0 ? s->half.x : -s->half.x, l.y >= 0 ? s->half.y : -s->half.y,
                                 l.z >= 0 ? s->half.z : -s->half.z));
        break;
    case NPSOFF_SHAPE_HULL: {
        const rt_hull *h = s->hull;
        uint32_t best = 0;
        double bd = -INFINITY;
        for (uint32_t i = 0; i < h->nverts; i++) {
            double dd = v3_dot(h->verts[i], l);
            if (dd > bd) bd = dd, best = i;
        }
        p = h->verts[best];
        break;
    }
    case NPSOFF_SHAPE_POLYGONS:
    case NPSOFF_SHAPE_PLANE:
    case NPSOFF_SHAPE_NONE:
    case NPSOFF_SHAPE_COUNT:
    default: p = v3(0, 0, 0); break;
    }
    return xf_apply(x, p);
}
