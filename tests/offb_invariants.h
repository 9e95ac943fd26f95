/* offb_invariants.h - what every successfully loaded object and view must satisfy, shared by
 * the exhaustive corruption test and the loader's fuzz target; a bit-for-bit comparison of two
 * objects; and little-endian helpers for editing .offb bytes.  The includer defines
 * EXPECT(cond): a cmocka failure in the test, a trap in the fuzzer. */
#ifndef OFFC_OFFB_INVARIANTS_H
#define OFFC_OFFB_INVARIANTS_H

#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "npsoff/ir.h"
#include "npsoff/load.h"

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
        EXPECT((m->key_axis == NPSOFF_KEY_NONE) == (m->nkeys == 0) && m->nkeys != 1);
        EXPECT(range_ok(m->first_key, m->nkeys, ir->nkeys));
        for (uint32_t k = 1; k < m->nkeys && range_ok(m->first_key, m->nkeys, ir->nkeys); k++)
            EXPECT(ir->keys[m->first_key + k].value > ir->keys[m->first_key + k - 1].value);
    }
    EXPECT(ir->nkeys == 0 || ir->keys);
    for (size_t i = 0; i < ir->nkeys; i++)
        EXPECT(isfinite(ir->keys[i].value) && all_finite(ir->keys[i].origin, 3) &&
               all_finite(ir->keys[i].vector, 3));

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

/* ---- a view: its runs tile the polygons, and every accessor can be followed ---- */

static void check_view(const npsoff_view *v) {
    EXPECT(v != NULL);
    const size_t P = v->npolygons;
    EXPECT(P <= v->ncorners); /* what bounds an IR's memory by the file's size */
    EXPECT((v->vertices == NULL) != (v->vertices_f32 == NULL) || v->nvertices == 0);
    EXPECT(v->ncorners == 0 || v->corners);
    if (v->corner_offsets) {
        EXPECT(v->ncorner_runs == 0);
        for (size_t i = 0; i < P; i++)
            EXPECT(v->corner_offsets[i] < v->corner_offsets[i + 1]);
        EXPECT(v->corner_offsets[P] <= v->ncorners);
    } else {
        uint64_t next = 0, corner_end = 0;
        for (size_t r = 0; r < v->ncorner_runs; r++) {
            const npsoff_corner_run *c = &v->corner_runs[r];
            EXPECT(c->first_polygon == next && c->npolygons > 0 && c->corners > 0);
            EXPECT(c->first_corner >= corner_end);
            EXPECT((uint64_t)c->first_corner + (uint64_t)c->npolygons * c->corners <= v->ncorners);
            next += c->npolygons;
            corner_end = (uint64_t)c->first_corner + (uint64_t)c->npolygons * c->corners;
        }
        EXPECT(next == P);
    }
    uint64_t next = 0;
    for (size_t r = 0; r < v->nattribute_runs; r++) {
        const npsoff_attribute_run *a = &v->attribute_runs[r];
        EXPECT(a->first_polygon == next && a->npolygons > 0);
        EXPECT(idx_ok(a->material, v->nmaterials) && idx_ok(a->texture, v->ntextures) &&
               idx_ok(a->light, v->nlights) && idx_ok(a->lmodel, v->nlmodels));
        EXPECT((a->source == NPSOFF_FROM_DEFPOLY && a->group == 0) ||
               (a->source == NPSOFF_FROM_MESH && a->group < v->nmeshes) ||
               (a->source == NPSOFF_FROM_PRIMITIVE && a->group < v->nprimitives));
        EXPECT(!isnan(a->break_threshold) && !isnan(a->bend_threshold));
        next += a->npolygons;
    }
    EXPECT(next == P);
    next = 0;
    for (size_t r = 0; r < v->nline_runs; r++) {
        const npsoff_line_run *l = &v->line_runs[r];
        EXPECT(l->first_polygon == next && l->npolygons > 0);
        EXPECT(l->base + (uint64_t)(l->npolygons - 1) * l->step <= UINT32_MAX);
        next += l->npolygons;
    }
    EXPECT(v->nline_runs == 0 || next == P);
    next = 0;
    uint64_t used[2] = {0, 0};
    for (size_t r = 0; r < v->nnormal_runs; r++) {
        const npsoff_normal_run *n = &v->normal_runs[r];
        EXPECT(n->first_polygon >= next && n->npolygons > 0 && range_ok(n->first_polygon, n->npolygons, P));
        EXPECT(n->kind <= NPSOFF_NORMAL_PACKED);
        if (n->kind > NPSOFF_NORMAL_PACKED) continue;
        EXPECT(n->first == used[n->kind]);
        used[n->kind] += n->npolygons;
        next = (uint64_t)n->first_polygon + n->npolygons;
    }
    EXPECT(used[0] == v->nnormals && used[1] == v->npacked_normals);
    for (size_t i = 0; i < v->npacked_normals; i++)
        EXPECT((v->normal_codes[i] & 3) != 3 && all_finite(v->packed_normals[i], 2));
    for (size_t i = 0; i < v->nvertices; i++) {
        double x[3];
        npsoff_view_vertex(v, i, x);
        EXPECT(all_finite(x, 3));
    }
    for (size_t i = 0; i < P; i++) {
        uint32_t first, count;
        npsoff_view_polygon_corners(v, i, &first, &count);
        EXPECT(range_ok(first, count, v->ncorners));
        for (uint32_t k = 0; k < count && range_ok(first, count, v->ncorners); k++)
            EXPECT(v->corners[first + k] < v->nvertices);
        const npsoff_attribute_run *a = npsoff_view_polygon_attributes(v, i);
        EXPECT(i >= a->first_polygon && i - a->first_polygon < a->npolygons);
        double n[3];
        npsoff_view_polygon_normal(v, i, n);
        EXPECT(all_finite(n, 3));
        (void)npsoff_view_polygon_line(v, i);
    }
}

/* ---- two objects, field by field, doubles by their bits, names by their text ---- */

static bool same_bits(const void *a, const void *b, size_t n) { return n == 0 || memcmp(a, b, n) == 0; }
static bool same_name(const char *a, const char *b) { return (!a && !b) || (a && b && strcmp(a, b) == 0); }
#define SAME_D(f) same_bits(&x->f, &y->f, sizeof x->f)

static void expect_same_object(const npsoff_ir *a, const npsoff_ir *b) {
    EXPECT(same_name(a->path, b->path) && same_name(a->physics_name, b->physics_name));
    EXPECT(same_bits(&a->units.length_to_si, &b->units.length_to_si, 5 * sizeof(double)));
    EXPECT(strcmp(a->units.length, b->units.length) == 0 && strcmp(a->units.force, b->units.force) == 0 &&
           strcmp(a->units.mass, b->units.mass) == 0 && strcmp(a->units.angle, b->units.angle) == 0 &&
           strcmp(a->units.time, b->units.time) == 0 && a->units.declared == b->units.declared);
    {
        const npsoff_physics *x = &a->physics, *y = &b->physics;
        EXPECT(SAME_D(location) && SAME_D(location_lower) && SAME_D(location_upper) && SAME_D(orientation) &&
               SAME_D(orientation_lower) && SAME_D(orientation_upper) && SAME_D(linear) &&
               SAME_D(linear_lower) && SAME_D(linear_upper) && SAME_D(angular) && SAME_D(angular_lower) &&
               SAME_D(angular_upper));
        EXPECT(SAME_D(mass) && SAME_D(density) && SAME_D(center_of_mass) && SAME_D(inertia) &&
               SAME_D(elasticity) && SAME_D(bend_stiffness) && SAME_D(bend_damping) && SAME_D(volume) &&
               SAME_D(surface_area) && SAME_D(sphere_center) && SAME_D(sphere_radius) && SAME_D(box_min) &&
               SAME_D(box_max) && SAME_D(bv_longitude) && SAME_D(bv_vertical) && SAME_D(bv_latitude) &&
               SAME_D(viewpoint));
        EXPECT(x->closed == y->closed && x->computed == y->computed);
    }
    EXPECT(a->nforces == b->nforces && a->nglobal_forces == b->nglobal_forces &&
           a->nmaterials == b->nmaterials && a->nlights == b->nlights && a->nlmodels == b->nlmodels &&
           a->ntextures == b->ntextures && a->ncontrols == b->ncontrols && a->nmappings == b->nmappings &&
           a->nkeys == b->nkeys && a->nvertices == b->nvertices && a->ncorners == b->ncorners &&
           a->npolygons == b->npolygons && a->nlines == b->nlines && a->nmeshes == b->nmeshes &&
           a->nprimitives == b->nprimitives);
    for (size_t i = 0; i < a->nforces && i < b->nforces; i++) {
        const npsoff_force *x = &a->forces[i], *y = &b->forces[i];
        EXPECT(same_name(x->name, y->name) && x->type == y->type && x->asleep == y->asleep);
        EXPECT(SAME_D(origin) && SAME_D(origin_low) && SAME_D(origin_high) && SAME_D(direction) &&
               SAME_D(magnitude) && SAME_D(magnitude_low) && SAME_D(magnitude_high) && SAME_D(duration));
    }
    for (size_t i = 0; i < a->nglobal_forces && i < b->nglobal_forces; i++) {
        const npsoff_global_force *x = &a->global_forces[i], *y = &b->global_forces[i];
        EXPECT(same_name(x->name, y->name) && x->type == y->type && x->asleep == y->asleep);
        EXPECT(SAME_D(direction) && SAME_D(magnitude) && SAME_D(acceleration) && SAME_D(linear_drag) &&
               SAME_D(quadratic_drag));
    }
    for (size_t i = 0; i < a->nmaterials && i < b->nmaterials; i++) {
        const npsoff_material *x = &a->materials[i], *y = &b->materials[i];
        EXPECT(same_name(x->name, y->name) && SAME_D(emission) && SAME_D(ambient) && SAME_D(diffuse) &&
               SAME_D(specular) && SAME_D(shininess) && SAME_D(alpha));
    }
    for (size_t i = 0; i < a->nlights && i < b->nlights; i++) {
        const npsoff_light *x = &a->lights[i], *y = &b->lights[i];
        EXPECT(same_name(x->name, y->name) && SAME_D(color) && SAME_D(ambient) && SAME_D(position) &&
               SAME_D(spot_direction) && SAME_D(spot_exponent) && SAME_D(spot_cutoff));
    }
    for (size_t i = 0; i < a->nlmodels && i < b->nlmodels; i++) {
        const npsoff_lmodel *x = &a->lmodels[i], *y = &b->lmodels[i];
        EXPECT(same_name(x->name, y->name) && SAME_D(ambient) && SAME_D(attenuation) &&
               x->local_viewer == y->local_viewer && x->two_side == y->two_side);
    }
    for (size_t i = 0; i < a->ntextures && i < b->ntextures; i++)
        EXPECT(same_name(a->textures[i].name, b->textures[i].name) &&
               same_name(a->textures[i].file, b->textures[i].file));
    for (size_t i = 0; i < a->ncontrols && i < b->ncontrols; i++) {
        const npsoff_control *x = &a->controls[i], *y = &b->controls[i];
        EXPECT(same_name(x->name, y->name) && SAME_D(translation) && SAME_D(translation_lower) &&
               SAME_D(translation_upper) && SAME_D(rotation) && SAME_D(rotation_lower) &&
               SAME_D(rotation_upper));
    }
    for (size_t i = 0; i < a->nmappings && i < b->nmappings; i++) {
        const npsoff_mapping *x = &a->mappings[i], *y = &b->mappings[i];
        EXPECT(same_name(x->name, y->name) && x->control == y->control && x->force == y->force &&
               x->key_axis == y->key_axis && x->first_key == y->first_key && x->nkeys == y->nkeys);
        EXPECT(SAME_D(rot_to_force_origin) && SAME_D(rot_to_force_vector) && SAME_D(trans_to_force_origin) &&
               SAME_D(trans_to_force_vector));
    }
    for (size_t i = 0; i < a->nkeys && i < b->nkeys; i++) {
        const npsoff_mapping_key *x = &a->keys[i], *y = &b->keys[i];
        EXPECT(SAME_D(value) && SAME_D(origin) && SAME_D(vector));
    }
    if (a->nvertices == b->nvertices)
        EXPECT(same_bits(a->vertices, b->vertices, a->nvertices * sizeof *a->vertices));
    if (a->ncorners == b->ncorners)
        EXPECT(same_bits(a->corners, b->corners, a->ncorners * sizeof *a->corners));
    for (size_t i = 0; i < a->npolygons && i < b->npolygons; i++) {
        const npsoff_polygon *x = &a->polygons[i], *y = &b->polygons[i];
        EXPECT(x->first == y->first && x->count == y->count && x->material == y->material &&
               x->texture == y->texture && x->light == y->light && x->lmodel == y->lmodel &&
               x->source == y->source && x->group == y->group && x->line == y->line);
        EXPECT(SAME_D(normal) && SAME_D(break_threshold) && SAME_D(bend_threshold));
    }
    for (size_t i = 0; i < a->nlines && i < b->nlines; i++) {
        const npsoff_line *x = &a->lines[i], *y = &b->lines[i];
        EXPECT(x->first == y->first && x->count == y->count && x->material == y->material &&
               x->line == y->line);
    }
    for (size_t i = 0; i < a->nmeshes && i < b->nmeshes; i++) {
        const npsoff_mesh *x = &a->meshes[i], *y = &b->meshes[i];
        EXPECT(same_name(x->name, y->name) && x->first_polygon == y->first_polygon &&
               x->npolygons == y->npolygons);
    }
    for (size_t i = 0; i < a->nprimitives && i < b->nprimitives; i++) {
        const npsoff_primitive *x = &a->primitives[i], *y = &b->primitives[i];
        EXPECT(same_name(x->name, y->name) && x->type == y->type && x->quality == y->quality &&
               x->material == y->material && x->texture == y->texture &&
               x->first_polygon == y->first_polygon && x->npolygons == y->npolygons);
        EXPECT(SAME_D(radius) && SAME_D(height) && SAME_D(size) && SAME_D(center) && SAME_D(axis) &&
               SAME_D(orientation) && SAME_D(break_threshold) && SAME_D(bend_threshold));
    }
}
#undef SAME_D

static uint32_t rd32(const uint8_t *p) {
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}
static uint64_t rd64(const uint8_t *p) { return (uint64_t)rd32(p) | (uint64_t)rd32(p + 4) << 32; }
static void wr32(uint8_t *p, uint32_t v) {
    for (int i = 0; i < 4; i++)
        p[i] = (uint8_t)(v >> (8 * i));
}

#endif
