/* fuzz_load.c - libFuzzer target: the runtime's validating loader on arbitrary bytes.  Any
 * crash, leak, hang or sanitizer report is a bug, and so is an object that loads but breaks an
 * invariant the loader promises (formats/offb.md, section 9: every index can be followed).
 * Each input is loaded three ways:
 *   - from an 8-byte-aligned copy, which lets the loader use the bytes in place (zero-copy);
 *   - from a misaligned copy, which makes it copy: the answer must be the same;
 *   - with the header's file length and every CRC made to agree with the bytes, so the
 *     fuzzer's mutations reach the checks behind the CRCs instead of stopping at them.
 * test_corrupt.c checks the same invariants exhaustively on one small file. */
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "npsoff/ir.h"
#include "npsoff/load.h"
#include "npsoff/offb.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define EXPECT(cond)                                                                                         \
    do {                                                                                                     \
        if (!(cond)) __builtin_trap();                                                                       \
    } while (0)

static bool idx_ok(uint32_t i, size_t n) { return i == NPSOFF_NONE || i < n; }

static bool no_nan(const double *v, size_t n) {
    for (size_t i = 0; i < n; i++)
        if (isnan(v[i])) return false;
    return true;
}

static bool all_finite(const double *v, size_t n) {
    for (size_t i = 0; i < n; i++)
        if (!isfinite(v[i])) return false;
    return true;
}

/* A string the object holds: readable to its NUL (ASan checks every byte strlen reads). */
static bool str_ok(const char *s) { return s != NULL && strlen(s) < ((size_t)1 << 30); }
static bool opt_str_ok(const char *s) { return s == NULL || str_ok(s); }
static bool word_ok(const char *w, size_t cap) { return memchr(w, '\0', cap) != NULL; }

static bool range_ok(uint32_t first, uint32_t count, size_t n) { return count <= n && first <= n - count; }

static void check_object(const npsoff_ir *ir) {
    EXPECT(ir != NULL);
    EXPECT(opt_str_ok(ir->path));
    EXPECT(opt_str_ok(ir->physics_name));
    const npsoff_units *u = &ir->units;
    EXPECT(word_ok(u->length, sizeof u->length) && word_ok(u->force, sizeof u->force) &&
           word_ok(u->mass, sizeof u->mass) && word_ok(u->angle, sizeof u->angle) &&
           word_ok(u->time, sizeof u->time));
    /* npsoff_physics is doubles and flags only: no NaN in any of its doubles. */
    const npsoff_physics *ph = &ir->physics;
    EXPECT(no_nan(ph->location, 3) && no_nan(ph->orientation, 3) && no_nan(ph->linear, 3) &&
           no_nan(ph->angular, 3) && !isnan(ph->mass) && no_nan(&ph->inertia[0][0], 9) &&
           no_nan(ph->center_of_mass, 3) && no_nan(ph->box_min, 3) && no_nan(ph->box_max, 3));

    EXPECT(ir->nforces == 0 || ir->forces);
    for (size_t i = 0; i < ir->nforces; i++) {
        const npsoff_force *f = &ir->forces[i];
        EXPECT(str_ok(f->name));
        EXPECT(f->type == NPSOFF_NON_DEFORMING || f->type == NPSOFF_DEFORMING);
        EXPECT(all_finite(f->origin, 3) && all_finite(f->direction, 3) && !isnan(f->magnitude));
    }
    EXPECT(ir->nglobal_forces == 0 || ir->global_forces);
    for (size_t i = 0; i < ir->nglobal_forces; i++) {
        const npsoff_global_force *g = &ir->global_forces[i];
        EXPECT(str_ok(g->name));
        EXPECT(g->type == NPSOFF_GRAVITY || g->type == NPSOFF_CONSTANT || g->type == NPSOFF_DRAG);
        EXPECT(all_finite(g->direction, 3));
    }
    EXPECT(ir->nmaterials == 0 || ir->materials);
    for (size_t i = 0; i < ir->nmaterials; i++) {
        const npsoff_material *m = &ir->materials[i];
        EXPECT(str_ok(m->name));
        EXPECT(all_finite(m->diffuse, 3) && all_finite(m->ambient, 3) && !isnan(m->alpha));
    }
    EXPECT(ir->nlights == 0 || ir->lights);
    for (size_t i = 0; i < ir->nlights; i++)
        EXPECT(str_ok(ir->lights[i].name));
    EXPECT(ir->nlmodels == 0 || ir->lmodels);
    for (size_t i = 0; i < ir->nlmodels; i++)
        EXPECT(str_ok(ir->lmodels[i].name));
    EXPECT(ir->ntextures == 0 || ir->textures);
    for (size_t i = 0; i < ir->ntextures; i++)
        EXPECT(str_ok(ir->textures[i].name) && str_ok(ir->textures[i].file));
    EXPECT(ir->ncontrols == 0 || ir->controls);
    for (size_t i = 0; i < ir->ncontrols; i++)
        EXPECT(str_ok(ir->controls[i].name));
    EXPECT(ir->nmappings == 0 || ir->mappings);
    for (size_t i = 0; i < ir->nmappings; i++) {
        const npsoff_mapping *m = &ir->mappings[i];
        EXPECT(str_ok(m->name));
        EXPECT(m->control < ir->ncontrols && m->force < ir->nforces);
    }

    EXPECT(ir->nvertices == 0 || ir->vertices);
    for (size_t i = 0; i < ir->nvertices; i++)
        EXPECT(all_finite(ir->vertices[i], 3));
    EXPECT(ir->ncorners == 0 || ir->corners);
    for (size_t i = 0; i < ir->ncorners; i++)
        EXPECT(ir->corners[i] < ir->nvertices);
    EXPECT(ir->npolygons == 0 || ir->polygons);
    for (size_t i = 0; i < ir->npolygons; i++) {
        const npsoff_polygon *p = &ir->polygons[i];
        EXPECT(range_ok(p->first, p->count, ir->ncorners));
        EXPECT(idx_ok(p->material, ir->nmaterials) && idx_ok(p->texture, ir->ntextures) &&
               idx_ok(p->light, ir->nlights) && idx_ok(p->lmodel, ir->nlmodels));
        EXPECT(all_finite(p->normal, 3) && !isnan(p->break_threshold) && !isnan(p->bend_threshold));
        EXPECT((p->source == NPSOFF_FROM_DEFPOLY && p->group == 0) ||
               (p->source == NPSOFF_FROM_MESH && p->group < ir->nmeshes) ||
               (p->source == NPSOFF_FROM_PRIMITIVE && p->group < ir->nprimitives));
    }
    EXPECT(ir->nlines == 0 || ir->lines);
    for (size_t i = 0; i < ir->nlines; i++) {
        EXPECT(range_ok(ir->lines[i].first, ir->lines[i].count, ir->ncorners));
        EXPECT(idx_ok(ir->lines[i].material, ir->nmaterials));
    }
    EXPECT(ir->nmeshes == 0 || ir->meshes);
    for (size_t i = 0; i < ir->nmeshes; i++) {
        EXPECT(opt_str_ok(ir->meshes[i].name));
        EXPECT(range_ok(ir->meshes[i].first_polygon, ir->meshes[i].npolygons, ir->npolygons));
    }
    EXPECT(ir->nprimitives == 0 || ir->primitives);
    for (size_t i = 0; i < ir->nprimitives; i++) {
        const npsoff_primitive *p = &ir->primitives[i];
        EXPECT(opt_str_ok(p->name));
        EXPECT(p->type >= NPSOFF_CYLINDER && p->type <= NPSOFF_BOX);
        EXPECT(idx_ok(p->material, ir->nmaterials) && idx_ok(p->texture, ir->ntextures));
        EXPECT(range_ok(p->first_polygon, p->npolygons, ir->npolygons));
    }
}

static uint32_t rd32(const uint8_t *p) {
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}
static uint64_t rd64(const uint8_t *p) { return (uint64_t)rd32(p) | (uint64_t)rd32(p + 4) << 32; }
static void wr32(uint8_t *p, uint32_t v) {
    for (int i = 0; i < 4; i++)
        p[i] = (uint8_t)(v >> (8 * i));
}

/* Makes every CRC the file's table and header describe match the bytes again, as far as the
 * (possibly mutated) table can be followed inside the file. */
static void fix_crcs(uint8_t *buf, size_t size) {
    if (size < NPSOFF_OFFB_HEADER_SIZE) return;
    uint64_t n = rd32(buf + NPSOFF_OFFB_H_NSECTIONS);
    if (n > (size - NPSOFF_OFFB_HEADER_SIZE) / NPSOFF_OFFB_ENTRY_SIZE) return;
    size_t table_end = NPSOFF_OFFB_HEADER_SIZE + (size_t)n * NPSOFF_OFFB_ENTRY_SIZE;
    for (size_t i = 0; i < n; i++) {
        uint8_t *e = buf + NPSOFF_OFFB_HEADER_SIZE + i * NPSOFF_OFFB_ENTRY_SIZE;
        uint64_t off = rd64(e + NPSOFF_OFFB_E_OFFSET), len = rd64(e + NPSOFF_OFFB_E_LENGTH);
        if (off > size || len > size - off) continue;
        wr32(e + NPSOFF_OFFB_E_CRC, (uint32_t)crc32(0L, buf + off, (uInt)len));
    }
    wr32(buf + NPSOFF_OFFB_H_CRC, 0);
    wr32(buf + NPSOFF_OFFB_H_CRC, (uint32_t)crc32(0L, buf, (uInt)table_end));
}

/* Loads buf and checks the outcome; returns the status. */
static npsoff_load_status load_check(const uint8_t *buf, size_t size) {
    npsoff_ir *ir = NULL;
    npsoff_load_error err;
    npsoff_load_status st = npsoff_load_memory(buf, size, &ir, &err);
    EXPECT((unsigned)st < NPSOFF_LOAD_STATUS_COUNT);
    /* Reading memory cannot fail for I/O reasons. */
    EXPECT(st != NPSOFF_LOAD_IO);
    if (st == NPSOFF_LOAD_OK) {
        check_object(ir);
        npsoff_ir_free(ir);
    } else {
        EXPECT(ir == NULL);
        EXPECT(err.status == st && memchr(err.message, '\0', sizeof err.message) != NULL &&
               memchr(err.section, '\0', sizeof err.section) != NULL);
    }
    return st;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    /* malloc's blocks are aligned for any type (at least 8 bytes), and each copy ends where its
     * block does, so ASan sees a read one byte past the input. */
    uint8_t *aligned = malloc(size ? size : 1);
    uint8_t *block = malloc(size + 1);
    if (!aligned || !block) {
        free(aligned);
        free(block);
        return 0;
    }
    if (size) memcpy(aligned, data, size);
    npsoff_load_status st = load_check(aligned, size);

    uint8_t *misaligned = block + 1;
    if (size) memcpy(misaligned, data, size);
    EXPECT(load_check(misaligned, size) == st);
    free(block);

    if (size >= NPSOFF_OFFB_HEADER_SIZE) {
        for (unsigned i = 0; i < 8; i++)
            aligned[NPSOFF_OFFB_H_LENGTH + i] = (uint8_t)((uint64_t)size >> (8 * i));
        fix_crcs(aligned, size);
        load_check(aligned, size);
    }
    free(aligned);
    return 0;
}
