/* offb_invariants.h - what every successfully loaded object must satisfy, shared by the
 * exhaustive corruption test and the loader's fuzz target, plus little-endian helpers for
 * editing .offb bytes.  The includer defines EXPECT(cond): a cmocka failure in the test, a
 * trap in the fuzzer. */
#ifndef OFFC_OFFB_INVARIANTS_H
#define OFFC_OFFB_INVARIANTS_H

#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "npsoff/ir.h"

#ifndef EXPECT
#error "define EXPECT(cond) before including offb_invariants.h"
#endif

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


#endif
