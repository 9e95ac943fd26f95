/* view.c - what a validated view gives (load.h): the per-polygon accessors over its runs, and
 * the full IR built from it, which is what npsoff_load_memory and npsoff_load_file return. */
#define _DEFAULT_SOURCE /* madvise's MADV_* hints, which strict POSIX mode hides */
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>

#include "../common/alloc.h"
#include "../common/normal.h"
#include "npsoff/ir.h"
#include "npsoff/load.h"
#include "npsoff/offb.h"
#include "loader.h"

/* The run tables are used in place as arrays of these structs: their layout must be the
 * file's (formats/offb.md 8.3), which every ABI with 4-byte u32 and 8-byte-aligned doubles
 * gives a struct of u32s followed by doubles. */
_Static_assert(sizeof(npsoff_corner_run) == NPSOFF_OFFB_SIZE_CORNER_RUNS, "corner_runs layout");
_Static_assert(sizeof(npsoff_line_run) == NPSOFF_OFFB_SIZE_LINE_RUNS, "line_runs layout");
_Static_assert(sizeof(npsoff_normal_run) == NPSOFF_OFFB_SIZE_NORMAL_RUNS, "normal_runs layout");
_Static_assert(sizeof(npsoff_attribute_run) == NPSOFF_OFFB_SIZE_ATTRIBUTE_RUNS &&
                   offsetof(npsoff_attribute_run, group) == 28 &&
                   offsetof(npsoff_attribute_run, break_threshold) == 32,
               "attribute_runs layout");
_Static_assert(sizeof(double[3]) == NPSOFF_OFFB_SIZE_VERTICES && sizeof(float[3]) == 12 &&
                   sizeof(int16_t[2]) == NPSOFF_OFFB_SIZE_NORMALS_COMPACT,
               "array layouts");

/* ---- per polygon ---- */

/* The last run whose first polygon is at most i: runs are in polygon order.  n > 0. */
#define FIND_RUN(runs, n, i)                                                                                 \
    do {                                                                                                     \
        size_t lo_ = 0, hi_ = (n);                                                                           \
        while (hi_ - lo_ > 1) {                                                                              \
            size_t mid_ = lo_ + (hi_ - lo_) / 2;                                                             \
            if ((runs)[mid_].first_polygon <= (i))                                                           \
                lo_ = mid_;                                                                                  \
            else                                                                                             \
                hi_ = mid_;                                                                                  \
        }                                                                                                    \
        found = lo_;                                                                                         \
    } while (0)

void npsoff_view_polygon_corners(const npsoff_view *view, size_t i, uint32_t *first, uint32_t *count) {
    if (view->corner_offsets) {
        *first = view->corner_offsets[i];
        *count = view->corner_offsets[i + 1] - view->corner_offsets[i];
        return;
    }
    size_t found;
    FIND_RUN(view->corner_runs, view->ncorner_runs, i);
    const npsoff_corner_run *r = &view->corner_runs[found];
    *first = r->first_corner + (uint32_t)(i - r->first_polygon) * r->corners;
    *count = r->corners;
}

const npsoff_attribute_run *npsoff_view_polygon_attributes(const npsoff_view *view, size_t i) {
    size_t found;
    FIND_RUN(view->attribute_runs, view->nattribute_runs, i);
    return &view->attribute_runs[found];
}

uint32_t npsoff_view_polygon_line(const npsoff_view *view, size_t i) {
    if (view->nline_runs == 0) return 0;
    size_t found;
    FIND_RUN(view->line_runs, view->nline_runs, i);
    const npsoff_line_run *r = &view->line_runs[found];
    return r->base + (uint32_t)(i - r->first_polygon) * r->step;
}

/* Stored normal number j of a run's kind. */
static void stored_normal(const npsoff_view *view, uint32_t kind, size_t j, double out[3]) {
    if (kind == NPSOFF_NORMAL_PACKED)
        common_normal_unpack(view->packed_normals[j], view->normal_codes[j], out);
    else if (view->normals_oct)
        common_oct_decode(view->normals_oct[j][0], view->normals_oct[j][1], out);
    else
        memcpy(out, view->normals[j], 3 * sizeof *out);
}

static void computed_normal(const npsoff_view *view, size_t i, double out[3]) {
    uint32_t first, count;
    npsoff_view_polygon_corners(view, i, &first, &count);
    if (view->vertices_f32)
        common_newell_normal_f32(view->vertices_f32, view->corners + first, count, out);
    else
        common_newell_normal(view->vertices, view->corners + first, count, out);
}

void npsoff_view_polygon_normal(const npsoff_view *view, size_t i, double out[3]) {
    if (view->nnormal_runs > 0) {
        size_t found;
        FIND_RUN(view->normal_runs, view->nnormal_runs, i);
        const npsoff_normal_run *r = &view->normal_runs[found];
        if (i >= r->first_polygon && i - r->first_polygon < r->npolygons) {
            stored_normal(view, r->kind, r->first + (i - r->first_polygon), out);
            return;
        }
    }
    computed_normal(view, i, out);
}

void npsoff_view_vertex(const npsoff_view *view, size_t i, double out[3]) {
    if (view->vertices_f32)
        for (int k = 0; k < 3; k++)
            out[k] = view->vertices_f32[i][k];
    else
        memcpy(out, view->vertices[i], 3 * sizeof *out);
}

/* ---- the full IR ---- */

typedef struct ir_block {
    npsoff_ir ir;
    npsoff_view *owned; /* the view it was made from, when the IR owns it (npsoff_load_*) */
} ir_block;

static void release_ir(npsoff_ir *ir) {
    ir_block *b = ir->internal;
    if (!b) return;
    npsoff_view_free(b->owned);
    common_free(b);
}

/* One pass over the polygons with a cursor into each run table: every table tiles them in
 * order, so each polygon's run is the current one or the next.  Each polygon is assembled
 * whole and stored once (the array is 80 bytes a polygon: one pass over it, not four). */
static void fill_polygons(const npsoff_view *v, npsoff_polygon *polys, const double (*verts)[3]) {
    const size_t P = v->npolygons;
    size_t cr = 0, ar = 0, lr = 0, nr = 0;
    npsoff_polygon g;
    memset(&g, 0, sizeof g); /* its padding too, so every byte stored is defined */
    for (size_t i = 0; i < P; i++) {
        if (v->corner_offsets) {
            g.first = v->corner_offsets[i];
            g.count = v->corner_offsets[i + 1] - v->corner_offsets[i];
        } else {
            while (i - v->corner_runs[cr].first_polygon >= v->corner_runs[cr].npolygons)
                cr++;
            const npsoff_corner_run *run = &v->corner_runs[cr];
            g.first = run->first_corner + (uint32_t)(i - run->first_polygon) * run->corners;
            g.count = run->corners;
        }
        while (i - v->attribute_runs[ar].first_polygon >= v->attribute_runs[ar].npolygons)
            ar++;
        const npsoff_attribute_run *a = &v->attribute_runs[ar];
        g.material = a->material;
        g.texture = a->texture;
        g.light = a->light;
        g.lmodel = a->lmodel;
        g.source = (npsoff_poly_source)a->source;
        g.group = a->group;
        g.break_threshold = a->break_threshold;
        g.bend_threshold = a->bend_threshold;
        g.line = 0;
        if (v->nline_runs) {
            while (i - v->line_runs[lr].first_polygon >= v->line_runs[lr].npolygons)
                lr++;
            const npsoff_line_run *run = &v->line_runs[lr];
            g.line = run->base + (uint32_t)(i - run->first_polygon) * run->step;
        }
        if (nr < v->nnormal_runs && i >= v->normal_runs[nr].first_polygon) {
            const npsoff_normal_run *run = &v->normal_runs[nr];
            stored_normal(v, run->kind, run->first + (i - run->first_polygon), g.normal);
            if (i + 1 - run->first_polygon == run->npolygons) nr++;
        } else {
            common_newell_normal(verts, v->corners + g.first, g.count, g.normal);
        }
        polys[i] = g;
    }
}

/* The polygon array is 80 bytes a polygon of fresh memory, written once: on the machine the
 * benchmark ran on, its 4 kB page faults cost 0.25 s for a million polygons, many times the
 * writing.  Asking for huge pages and for the pages up front (one call instead of twenty
 * thousand faults) cut that to between a half and a tenth.  Hints only: an error changes
 * nothing. */
static void prefault(void *p, size_t size) {
#if defined(__linux__) && defined(MADV_HUGEPAGE) && defined(MADV_POPULATE_WRITE)
    const uintptr_t page = 4096, huge = (uintptr_t)2 << 20;
    if (size < 2 * huge) return;
    uintptr_t hs = ((uintptr_t)p + huge - 1) & ~(huge - 1), he = ((uintptr_t)p + size) & ~(huge - 1);
    if (he > hs) (void)madvise((void *)hs, he - hs, MADV_HUGEPAGE);
    uintptr_t s = ((uintptr_t)p + page - 1) & ~(page - 1), e = ((uintptr_t)p + size) & ~(page - 1);
    if (e > s) (void)madvise((void *)s, e - s, MADV_POPULATE_WRITE);
#else
    (void)p;
    (void)size;
#endif
}

npsoff_load_status npsoff_view_to_ir(const npsoff_view *view, npsoff_ir **out, npsoff_load_error *err) {
    npsoff_load_error local;
    if (!err) err = &local;
    loader_clear_error(err);
    if (out) *out = NULL;
    if (!view || !out)
        return loader_error(err, NPSOFF_LOAD_IO, "arguments",
                            "invalid arguments: no view or no place for the result");
    /* One block: the IR, its polygons, and (compact) the vertices widened to doubles.  The
     * counts were bounded by the file's size when the view was made. */
    const size_t P = view->npolygons, nv = view->vertices_f32 ? view->nvertices : 0;
    size_t polys_at = (sizeof(ir_block) + 15) & ~(size_t)15;
    size_t verts_at = polys_at + P * sizeof(npsoff_polygon);
    size_t total = verts_at + nv * sizeof(double[3]);
    if (P > (SIZE_MAX - polys_at) / sizeof(npsoff_polygon) || nv > (SIZE_MAX - verts_at) / sizeof(double[3]))
        return loader_error(err, NPSOFF_LOAD_NOMEM, "object", "the object is too large for this host");
    /* Not zeroed: fill_polygons sets every field of every polygon, and clearing 80 bytes a
     * polygon first would cost as much again (and a page fault per 4 kB before the hint). */
    unsigned char *block = common_malloc(total);
    if (!block) {
        char msg[sizeof err->message];
        snprintf(msg, sizeof msg, "no memory for the %zu-byte object", total);
        return loader_error(err, NPSOFF_LOAD_NOMEM, "object", msg);
    }
    prefault(block, total);
    ir_block *b = (ir_block *)(void *)block;
    memset(b, 0, sizeof *b);
    npsoff_ir *ir = &b->ir;
    ir->internal = b;
    ir->release = release_ir;
    ir->path = view->path;
    ir->physics_name = view->physics_name;
    ir->units = view->units;
    ir->physics = view->physics;
    /* The IR's arrays are not const, but a loaded IR is read-only (load.h); the view's decoded
     * arrays are its own heap memory, and the in-place ones are never written through. */
#define SHARE(field, n) ((ir->n = view->n), (ir->field = (void *)(uintptr_t)view->field))
    SHARE(forces, nforces);
    SHARE(global_forces, nglobal_forces);
    SHARE(materials, nmaterials);
    SHARE(lights, nlights);
    SHARE(lmodels, nlmodels);
    SHARE(textures, ntextures);
    SHARE(controls, ncontrols);
    SHARE(mappings, nmappings);
    SHARE(keys, nkeys);
    SHARE(lines, nlines);
    SHARE(meshes, nmeshes);
    SHARE(primitives, nprimitives);
    SHARE(corners, ncorners);
#undef SHARE
    ir->nvertices = view->nvertices;
    if (view->vertices_f32) {
        double(*verts)[3] = (double(*)[3])(void *)(block + verts_at);
        for (size_t i = 0; i < nv; i++)
            for (int k = 0; k < 3; k++)
                verts[i][k] = view->vertices_f32[i][k];
        ir->vertices = verts;
    } else {
        ir->vertices = (double(*)[3])(uintptr_t)view->vertices;
    }
    ir->npolygons = P;
    ir->polygons = (npsoff_polygon *)(void *)(block + polys_at);
    fill_polygons(view, ir->polygons, (const double(*)[3])ir->vertices);
    *out = ir;
    return NPSOFF_LOAD_OK;
}

/* ---- the IR from bytes or a file: a view the IR owns ---- */

static npsoff_load_status own_view(npsoff_view *view, npsoff_ir **out, npsoff_load_error *err) {
    npsoff_load_status st = npsoff_view_to_ir(view, out, err);
    if (st != NPSOFF_LOAD_OK) {
        npsoff_view_free(view);
        return st;
    }
    ((ir_block *)(*out)->internal)->owned = view;
    return NPSOFF_LOAD_OK;
}

npsoff_load_status npsoff_load_memory(const void *data, size_t size, npsoff_ir **out,
                                      npsoff_load_error *err) {
    npsoff_load_error local;
    if (!err) err = &local;
    if (out) *out = NULL;
    if (!out) {
        loader_clear_error(err);
        return loader_error(err, NPSOFF_LOAD_IO, "arguments",
                            "invalid arguments: no data or no place for the result");
    }
    npsoff_view *view = NULL;
    npsoff_load_status st = npsoff_load_view(data, size, &view, err);
    return st == NPSOFF_LOAD_OK ? own_view(view, out, err) : st;
}

npsoff_load_status npsoff_load_file(const char *path, npsoff_ir **out, npsoff_load_error *err) {
    npsoff_load_error local;
    if (!err) err = &local;
    if (out) *out = NULL;
    npsoff_view *view = NULL;
    npsoff_load_status st = npsoff_load_view_file(path, out ? &view : NULL, err);
    return st == NPSOFF_LOAD_OK ? own_view(view, out, err) : st;
}
