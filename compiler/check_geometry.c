/* check_geometry.c - polygons, mesh faces and primitives: repeated vertices, zero area,
 * planarity, stated normals against the winding, mesh indices, primitive sizes and axes. */
#include <math.h>
#include <stdlib.h>

#include "../common/alloc.h"
#include "check.h"

/* Tolerances, all relative to the polygon's size s so that units do not matter: vertices closer
 * than 1e-12 s are the same vertex, a Newell normal shorter than 1e-12 s^2 (twice the area) is
 * no area, a vertex more than 1e-6 s off the plane makes the polygon non-planar.  The planarity
 * bound leaves room for coordinates printed with six decimals. */
#define SAME_POINT_TOL 1e-12
#define ZERO_AREA_TOL 1e-12
#define PLANAR_TOL 1e-6
#define COS_NORMAL_TOL 0.99984769515639124 /* cos(1 degree): a stated normal may be that far off */

/* Polygons up to this many vertices are copied to the stack, so the second pass over them reads
 * 24 contiguous bytes per vertex instead of three scattered 24-byte arguments. */
enum { POLY_STACK_VERTICES = 64 };

/* Where a polygon's vertices are: a defpoly's own run of coordinates (index NULL), or a mesh's
 * vertex pool read through a face's index list. */
typedef struct poly_view {
    const ast_arg *coords; /* x of vertex 0 of the run or of the pool */
    const ast_arg *index;  /* the face's indices, or NULL */
    uint32_t n;
    const double (*buf)[3]; /* the vertices, when they were copied to the stack */
} poly_view;

static void poly_vertex(const poly_view *p, uint32_t i, double v[3]) {
    if (p->buf) {
        v[0] = p->buf[i][0];
        v[1] = p->buf[i][1];
        v[2] = p->buf[i][2];
        return;
    }
    /* Indices were checked against the pool before a face gets here. */
    size_t at = p->index ? (size_t)p->index[i].v.num : (size_t)i;
    const ast_arg *a = p->coords + 3 * at;
    v[0] = a[0].v.num;
    v[1] = a[1].v.num;
    v[2] = a[2].v.num;
}

typedef enum poly_verdict { POLY_OK, POLY_REPEAT, POLY_ZERO_AREA, POLY_NON_PLANAR } poly_verdict;

typedef struct poly_result {
    poly_verdict verdict;
    uint32_t first, second; /* POLY_REPEAT: the two positions (0-based), first < second */
    uint32_t worst;         /* POLY_NON_PLANAR: the position furthest off the plane */
    double off;             /* ...and how far off it is */
    double normal[3];       /* the Newell normal, unnormalised (valid unless repeat/zero) */
    double normal_len;
} poly_result;

static double dist2(const double a[3], const double b[3]) {
    double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return dx * dx + dy * dy + dz * dz;
}

/* Newell's method, one edge p -> q at a time: the sum is twice the area times the unit normal,
 * pointing to the side from which the vertices run counter-clockwise. */
static void newell_add(double n[3], const double p[3], const double q[3]) {
    n[0] += (p[1] - q[1]) * (p[2] + q[2]);
    n[1] += (p[2] - q[2]) * (p[0] + q[0]);
    n[2] += (p[0] - q[0]) * (p[1] + q[1]);
}

/* Vertex i relative to v0, divided by scale. */
static void poly_rel(const poly_view *p, uint32_t i, const double v0[3], double scale, double v[3]) {
    poly_vertex(p, i, v);
    v[0] -= v0[0];
    v[1] -= v0[1];
    v[2] -= v0[2];
    if (scale != 1.0) {
        v[0] /= scale;
        v[1] /= scale;
        v[2] /= scale;
    }
}

/* Everything about a polygon's shape in two passes over its vertices (one for triangles, which
 * are always planar).  Coordinates are taken relative to the first vertex, so a small polygon
 * far from the origin keeps its precision, and divided by scale.  Returns the polygon's extent
 * (the largest coordinate difference from the first vertex), in those scaled units. */
static double poly_analyse(const poly_view *p, double scale, poly_result *r) {
    double v0[3], prev[3] = {0, 0, 0}, cur[3], sum[3] = {0, 0, 0}, n[3] = {0, 0, 0};
    double extent = 0, size2 = 0, min_edge2 = HUGE_VAL;
    r->verdict = POLY_OK;
    r->normal[0] = r->normal[1] = r->normal[2] = r->normal_len = 0;
    poly_vertex(p, 0, v0);
    for (uint32_t i = 1; i < p->n; i++) {
        poly_rel(p, i, v0, scale, cur);
        extent = fmax(extent, fmax(fabs(cur[0]), fmax(fabs(cur[1]), fabs(cur[2]))));
        double d2 = cur[0] * cur[0] + cur[1] * cur[1] + cur[2] * cur[2];
        if (d2 > size2) size2 = d2;
        double e2 = dist2(cur, prev);
        if (e2 < min_edge2) min_edge2 = e2;
        newell_add(n, prev, cur);
        sum[0] += cur[0];
        sum[1] += cur[1];
        sum[2] += cur[2];
        prev[0] = cur[0];
        prev[1] = cur[1];
        prev[2] = cur[2];
    }
    double zero[3] = {0, 0, 0};
    double e2 = dist2(prev, zero); /* the closing edge, last vertex to first */
    if (e2 < min_edge2) min_edge2 = e2;
    newell_add(n, prev, zero);

    double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    /* Overflowed squares cannot be judged; poly_check rescales and calls again. */
    if (!isfinite(size2) || !isfinite(len)) return extent;
    double size = sqrt(size2);
    double same = SAME_POINT_TOL * size;
    if (min_edge2 <= same * same) {
        /* Rare: find the first pair in order, which the first pass could not know. */
        double a[3] = {0, 0, 0}, b[3];
        for (uint32_t i = 0; i < p->n; i++) {
            uint32_t j = i + 1 == p->n ? 0 : i + 1;
            poly_rel(p, j, v0, scale, b);
            if (dist2(a, b) <= same * same) {
                r->verdict = POLY_REPEAT;
                r->first = j < i ? j : i;
                r->second = j < i ? i : j;
                return extent;
            }
            a[0] = b[0];
            a[1] = b[1];
            a[2] = b[2];
        }
    }
    if (len <= ZERO_AREA_TOL * size2) {
        r->verdict = POLY_ZERO_AREA;
        return extent;
    }
    r->normal[0] = n[0];
    r->normal[1] = n[1];
    r->normal[2] = n[2];
    r->normal_len = len;
    if (p->n == 3) return extent;

    double u[3] = {n[0] / len, n[1] / len, n[2] / len};
    double inv = 1.0 / (double)p->n;
    double c[3] = {sum[0] * inv, sum[1] * inv, sum[2] * inv};
    double worst = -1;
    uint32_t worst_i = 0;
    for (uint32_t i = 0; i < p->n; i++) {
        poly_rel(p, i, v0, scale, cur);
        double d = fabs((cur[0] - c[0]) * u[0] + (cur[1] - c[1]) * u[1] + (cur[2] - c[2]) * u[2]);
        /* Ties go to the earlier vertex, whatever the rounding: a bent quad has all four
         * vertices equally far off, and the message must not depend on the last bit. */
        if (d > worst * (1 + 1e-9)) {
            worst = d;
            worst_i = i;
        }
    }
    if (worst > PLANAR_TOL * size) {
        r->verdict = POLY_NON_PLANAR;
        r->worst = worst_i;
        r->off = worst * scale;
    }
    return extent;
}

/* Analyses a polygon, copying small ones to the stack first.  A polygon whose extent is so
 * large that squares overflow, or so small that they underflow, is analysed again in units of
 * its extent: every test is relative to the polygon's size, so only the units change. */
static void poly_check(poly_view *p, poly_result *r) {
    double buf[POLY_STACK_VERTICES][3];
    p->buf = NULL;
    if (p->n <= POLY_STACK_VERTICES) {
        for (uint32_t i = 0; i < p->n; i++)
            poly_vertex(p, i, buf[i]);
        p->buf = (const double(*)[3])buf;
    }
    double extent = poly_analyse(p, 1.0, r);
    if ((extent > 1e150 || (extent > 0 && extent < 1e-150)) && isfinite(extent)) {
        poly_analyse(p, extent, r);
    } else if (!isfinite(extent)) {
        r->verdict = POLY_OK; /* coordinate differences overflow: nothing can be judged */
        r->normal_len = 0;
    }
    p->buf = NULL;
}

/* defpoly nx ny nz n x1 y1 z1 ...: the vertices start at args[4]. */
static npsoff_span defpoly_vertex_span(const ast_node *n, uint32_t i) {
    return check_args_span(n, 4 + 3 * i, 4 + 3 * i + 2);
}

static void check_stated_normal(check_ctx *c, const ast_node *n, const poly_result *r) {
    double s[3];
    check_vec3(n, 0, s);
    npsoff_span span = check_args_span(n, 0, 2);
    double m = fmax(fabs(s[0]), fmax(fabs(s[1]), fabs(s[2])));
    if (m == 0) {
        check_report(c, NPSOFF_RULE_NORMAL_MISMATCH, span, "stated normal is zero");
        return;
    }
    /* Scaled by its largest component so that huge or tiny normals do not overflow. */
    s[0] /= m;
    s[1] /= m;
    s[2] /= m;
    double slen = sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    double cosang =
        (s[0] * r->normal[0] + s[1] * r->normal[1] + s[2] * r->normal[2]) / (slen * r->normal_len);
    if (cosang < 0) {
        check_report(c, NPSOFF_RULE_NORMAL_MISMATCH, span, "stated normal points against the vertex winding");
        npsoff_diags_hint(c->sink, "list the vertices counter-clockwise as seen from the side the "
                                   "normal points to, or negate the normal");
        return;
    }
    if (cosang < COS_NORMAL_TOL) {
        double deg = acos(fmin(cosang, 1.0)) * 180.0 / acos(-1.0);
        check_report(c, NPSOFF_RULE_NORMAL_MISMATCH, span,
                     "stated normal is %.3g degrees from the winding's normal", deg);
    }
}

static void check_defpoly(check_ctx *c, const ast_node *n) {
    poly_view p = {&n->args[4], NULL, (uint32_t)n->args[3].v.num, NULL};
    poly_result r;
    poly_check(&p, &r);
    switch (r.verdict) {
    case POLY_REPEAT:
        check_report(c, NPSOFF_RULE_DEGENERATE_POLYGON, defpoly_vertex_span(n, r.second),
                     "'defpoly' repeats vertex %u as vertex %u", (unsigned)r.first + 1,
                     (unsigned)r.second + 1);
        return;
    case POLY_ZERO_AREA:
        check_report(c, NPSOFF_RULE_DEGENERATE_POLYGON, n->kw_span, "polygon has zero area");
        return;
    case POLY_NON_PLANAR:
        check_report(c, NPSOFF_RULE_NON_PLANAR_POLYGON, defpoly_vertex_span(n, r.worst),
                     "polygon is not planar: vertex %u is %.3g off its plane", (unsigned)r.worst + 1, r.off);
        break;
    case POLY_OK: break;
    }
    if (r.normal_len > 0) check_stated_normal(c, n, &r);
}

/* The position (within the face) of the first index that repeats an earlier one, or k. */
static uint32_t face_repeat_small(const ast_arg *idx, uint32_t k) {
    for (uint32_t j = 1; j < k; j++)
        for (uint32_t i = 0; i < j; i++)
            if (idx[i].v.num == idx[j].v.num) return j;
    return k;
}

typedef struct index_pos {
    double value;
    uint32_t pos;
} index_pos;

static int index_pos_cmp(const void *a, const void *b) {
    const index_pos *x = a, *y = b;
    if (x->value != y->value) return x->value < y->value ? -1 : 1;
    return x->pos < y->pos ? -1 : x->pos > y->pos;
}

/* The same for big faces, by sorting: with ties in position order, every entry after the first
 * of a run of equal indices is a repeat, and the earliest of those is the answer.  Returns k,
 * and sets c->nomem, when the copy cannot be allocated. */
static uint32_t face_repeat_big(check_ctx *c, const ast_arg *idx, uint32_t k) {
    index_pos *v = common_calloc(k, sizeof *v);
    if (!v) {
        c->nomem = true;
        return k;
    }
    for (uint32_t i = 0; i < k; i++)
        v[i] = (index_pos){idx[i].v.num, i};
    qsort(v, k, sizeof *v, index_pos_cmp);
    uint32_t best = k;
    for (uint32_t i = 1; i < k; i++)
        if (v[i].value == v[i - 1].value && v[i].pos < best) best = v[i].pos;
    common_free(v);
    return best;
}

/* One face: its indices are idx[0..k-1], all already known to be in the pool. */
static void check_face(check_ctx *c, const ast_node *faces, uint32_t face, uint32_t at, const ast_arg *pool) {
    const ast_arg *idx = &faces->args[at + 1];
    uint32_t k = (uint32_t)faces->args[at].v.num;
    uint32_t rep = k <= POLY_STACK_VERTICES ? face_repeat_small(idx, k) : face_repeat_big(c, idx, k);
    if (rep < k) {
        check_report(c, NPSOFF_RULE_DEGENERATE_POLYGON, ast_arg_span(&idx[rep]),
                     "face %u uses vertex %.0f twice", (unsigned)face, idx[rep].v.num);
        return;
    }
    poly_view p = {pool, idx, k, NULL};
    poly_result r;
    poly_check(&p, &r);
    switch (r.verdict) {
    case POLY_REPEAT:
        check_report(c, NPSOFF_RULE_DEGENERATE_POLYGON, ast_arg_span(&idx[r.second]),
                     "face %u has vertices %.0f and %.0f at the same position", (unsigned)face,
                     idx[r.first].v.num, idx[r.second].v.num);
        break;
    case POLY_ZERO_AREA:
        check_report(c, NPSOFF_RULE_DEGENERATE_POLYGON, check_args_span(faces, at, at + k),
                     "face %u has zero area", (unsigned)face);
        break;
    case POLY_NON_PLANAR:
        check_report(c, NPSOFF_RULE_NON_PLANAR_POLYGON, ast_arg_span(&idx[r.worst]),
                     "face %u is not planar: vertex %.0f is %.3g off its plane", (unsigned)face,
                     idx[r.worst].v.num, r.off);
        break;
    case POLY_OK: break;
    }
}

/* The last occurrence of a field, if it is well formed (the last one is the one that counts). */
static const ast_node *good_field(const ast_node *block, lang_kw kw) {
    const ast_node *f = ast_block_field(block, kw);
    return f && f->ok ? f : NULL;
}

/* defpmesh: vertices n x y z...; faces m, then per face k i1..ik.  Faces are numbered from 0,
 * like the vertex indices they hold and like the shape checker's messages. */
static void check_pmesh(check_ctx *c, const ast_node *b) {
    const ast_node *verts = good_field(b, KW_VERTICES), *faces = good_field(b, KW_FACES);
    if (!faces) return;
    uint32_t m = (uint32_t)faces->args[0].v.num;
    c->polygons += m;
    if (!verts) return;
    double nv = verts->args[0].v.num;
    uint32_t at = 1;
    for (uint32_t f = 0; f < m; f++) {
        uint32_t k = (uint32_t)faces->args[at].v.num;
        bool bad = false;
        for (uint32_t j = 0; j < k; j++) {
            const ast_arg *a = &faces->args[at + 1 + j];
            if (a->v.num >= nv) {
                check_report(c, NPSOFF_RULE_BAD_INDEX, ast_arg_span(a),
                             "face %u uses vertex %.0f; the mesh has %.0f vertices", (unsigned)f, a->v.num,
                             nv);
                bad = true;
            }
        }
        if (!bad) check_face(c, faces, f, at, &verts->args[1]);
        at += k + 1;
    }
}

/* ---- primitives ---- */

static void check_positive(check_ctx *c, const ast_node *b, lang_kw kw) {
    const ast_node *f = good_field(b, kw);
    if (f && !(f->args[0].v.num > 0))
        check_report(c, NPSOFF_RULE_BAD_PRIMITIVE, ast_arg_span(&f->args[0]),
                     "'%s' is %g; it must be positive", lang_kw_spelling(kw), f->args[0].v.num);
}

static void check_primitive(check_ctx *c, const ast_node *b) {
    unsigned min_quality = 0;
    bool round = true, tall = false;
    switch (b->kw) {
    case KW_DEFCYLINDER:
        min_quality = 5;
        tall = true;
        break;
    case KW_DEFCONE:
        min_quality = 4;
        tall = true;
        break;
    case KW_DEFSPHERE: min_quality = 8; break;
    case KW_DEFBOX:
        min_quality = 6;
        round = false;
        break;
    default: return;
    }
    if (round) check_positive(c, b, KW_RADIUS);
    if (tall) check_positive(c, b, KW_HEIGHT);
    if (!round) {
        const ast_node *size = good_field(b, KW_SIZE);
        for (uint32_t k = 0; size && k < 3; k++)
            if (!(size->args[k].v.num > 0))
                check_report(c, NPSOFF_RULE_BAD_PRIMITIVE, ast_arg_span(&size->args[k]),
                             "'size' %c is %g; it must be positive", "XYZ"[k], size -> args[k].v.num);
    }
    const ast_node *q = good_field(b, KW_QUALITY);
    /* A ceiling too: a primitive's tessellation is real memory (a million polygons is about
     * 100 MB), and no display needs more. */
    const double max_quality = 1000000;
    if (q && q->args[0].v.num < (double)min_quality)
        check_report(c, NPSOFF_RULE_BAD_PRIMITIVE, ast_arg_span(&q->args[0]),
                     "'quality' %g is below the minimum of %u for '%s'", q->args[0].v.num, min_quality,
                     lang_kw_spelling(b->kw));
    else if (q && q->args[0].v.num > max_quality)
        check_report(c, NPSOFF_RULE_BAD_PRIMITIVE, ast_arg_span(&q->args[0]),
                     "'quality' %g is above the maximum of %g for '%s'", q->args[0].v.num, max_quality,
                     lang_kw_spelling(b->kw));
    if (tall) {
        const ast_node *axis = good_field(b, KW_AXIS);
        if (axis) check_direction(c, axis, true);
    }
}

/* lint hands defpoly and defline over one at a time while parsing, and keeps neither. */
void check_geometry_statement(check_ctx *c, const ast_node *stmt) {
    if (!stmt->ok || stmt->kw != KW_DEFPOLY) return; /* defline: any two vertices will do */
    c->polygons++;
    check_defpoly(c, stmt);
}

void check_geometry(check_ctx *c) {
    for (const ast_node *n = c->file->items; n; n = n->next) {
        switch (n->kw) {
        case KW_DEFPOLY:
        case KW_DEFLINE: check_geometry_statement(c, n); break; /* an AST parsed without lint's hook */
        case KW_DEFPMESH: check_pmesh(c, n); break;
        case KW_DEFCYLINDER:
        case KW_DEFCONE:
        case KW_DEFSPHERE:
        case KW_DEFBOX: check_primitive(c, n); break;
        default: break;
        }
    }
}
