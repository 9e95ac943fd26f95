/* doc_json.c - a document as the page sees it (docs/mover-protocol.md, "doc" and "source"):
 * every field of every block with its SI value, whether the file gives it or offc computed
 * it, the diagnostics, the lines changed, the appearance definitions. */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L
#endif

#include "doc_json.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "textures.h"

/* A number, or null for an infinity (unbounded) or NaN: JSON has neither. */
static json_t *num(double v) { return isfinite(v) ? json_real(v) : json_null(); }

static json_t *vec(const double *v, size_t n) {
    json_t *a = json_array();
    for (size_t i = 0; i < n; i++)
        json_array_append_new(a, num(v[i]));
    return a;
}

/* The line of a given field, or 0. */
static const npsoff_source_field *given_field(const mover_doc *d, const char *block, const char *name,
                                              const char *field) {
    if (!d->src) return NULL;
    const npsoff_source_block *b = npsoff_source_find_block(d->src, block, name);
    return b ? npsoff_source_find_field(b, field) : NULL;
}

/* {"field", "unit", "value", "given", "computed", "line"}; value is an array (or a word). */
static void field(json_t *list, const mover_doc *d, const char *block, const char *name, const char *fname,
                  const char *unit, json_t *value, bool computed_when_absent) {
    const npsoff_source_field *g = given_field(d, block, name, fname);
    json_t *f = json_object();
    json_object_set_new(f, "field", json_string(fname));
    json_object_set_new(f, "unit", json_string(unit));
    json_object_set_new(f, "value", value);
    json_object_set_new(f, "given", json_boolean(g != NULL));
    json_object_set_new(f, "computed", json_boolean(!g && computed_when_absent));
    json_object_set_new(f, "line", g ? json_integer(g->line) : json_null());
    json_array_append_new(list, f);
}

static json_t *block_lines(json_t *o, const mover_doc *d, const char *block, const char *name) {
    const npsoff_source_block *b = d->src ? npsoff_source_find_block(d->src, block, name) : NULL;
    json_object_set_new(o, "line", b ? json_integer(b->line) : json_null());
    json_object_set_new(o, "end_line", b ? json_integer(b->end_line) : json_null());
    return o;
}

static json_t *physics(const mover_doc *d, const npsoff_ir *ir) {
    const npsoff_physics *p = &ir->physics;
    json_t *o = json_object(), *f = json_array();
    const char *B = "defphysics";
    json_object_set_new(o, "name", ir->physics_name ? json_string(ir->physics_name) : json_null());
    block_lines(o, d, B, NULL);
    uint32_t c = p->computed;
#define V3(fname, unit, arr, comp) field(f, d, B, NULL, fname, unit, vec(arr, 3), comp)
    V3("location", "m", p->location, false);
    V3("location_lower", "m", p->location_lower, false);
    V3("location_upper", "m", p->location_upper, false);
    V3("orientation", "rad", p->orientation, false);
    V3("orientation_lower", "rad", p->orientation_lower, false);
    V3("orientation_upper", "rad", p->orientation_upper, false);
    V3("linear", "m/s", p->linear, false);
    V3("linear_lower", "m/s", p->linear_lower, false);
    V3("linear_upper", "m/s", p->linear_upper, false);
    V3("angular", "rad/s", p->angular, false);
    V3("angular_lower", "rad/s", p->angular_lower, false);
    V3("angular_upper", "rad/s", p->angular_upper, false);
    field(f, d, B, NULL, "mass_amount", "kg", vec(&p->mass, 1), c & NPSOFF_COMPUTED_MASS);
    V3("mass_center", "m", p->center_of_mass, c & NPSOFF_COMPUTED_CENTER_OF_MASS);
    field(f, d, B, NULL, "density", "kg/m^3", vec(&p->density, 1), c & NPSOFF_COMPUTED_DENSITY);
    double in[6] = {p->inertia[0][0], p->inertia[1][1], p->inertia[2][2],
                    p->inertia[0][1], p->inertia[0][2], p->inertia[1][2]};
    field(f, d, B, NULL, "inertia", "kg m^2", vec(in, 6), c & NPSOFF_COMPUTED_INERTIA);
    field(f, d, B, NULL, "elasticity", "", vec(&p->elasticity, 1), c & NPSOFF_COMPUTED_ELASTICITY);
    field(f, d, B, NULL, "bend_stiffness", "N/m", vec(&p->bend_stiffness, 1),
          c & NPSOFF_COMPUTED_BEND_STIFFNESS);
    field(f, d, B, NULL, "bend_damping", "N s/m", vec(&p->bend_damping, 1), c & NPSOFF_COMPUTED_BEND_DAMPING);
    field(f, d, B, NULL, "bv_radius", "m", vec(&p->sphere_radius, 1), c & NPSOFF_COMPUTED_BOUNDING_SPHERE);
    field(f, d, B, NULL, "bv_latitude", "m", vec(&p->bv_latitude, 1), c & NPSOFF_COMPUTED_BOUNDING_BOX);
    field(f, d, B, NULL, "bv_longitude", "m", vec(&p->bv_longitude, 1), c & NPSOFF_COMPUTED_BOUNDING_BOX);
    field(f, d, B, NULL, "bv_vertical", "m", vec(&p->bv_vertical, 1), c & NPSOFF_COMPUTED_BOUNDING_BOX);
    V3("setviewpoint", "m", p->viewpoint, c & NPSOFF_COMPUTED_VIEWPOINT);
#undef V3
    json_object_set_new(o, "fields", f);
    json_object_set_new(o, "volume", num(p->volume));
    json_object_set_new(o, "surface_area", num(p->surface_area));
    json_object_set_new(o, "closed", json_boolean(p->closed));
    json_object_set_new(o, "sphere_center", vec(p->sphere_center, 3));
    json_object_set_new(o, "sphere_radius", num(p->sphere_radius));
    json_object_set_new(o, "box_min", vec(p->box_min, 3));
    json_object_set_new(o, "box_max", vec(p->box_max, 3));
    return o;
}

static json_t *forces(const mover_doc *d, const npsoff_ir *ir) {
    json_t *a = json_array();
    npsoff_force_id fid = NPSOFF_NULL_FORCE;
    for (size_t i = 0; i < ir->nforces; i++) {
        const npsoff_force *g = &ir->forces[i];
        const char *B = "defforce", *N = g->name;
        json_t *o = json_object(), *f = json_array();
        json_object_set_new(o, "name", json_string(g->name ? g->name : ""));
        block_lines(o, d, B, N);
        field(f, d, B, N, "force_type", "",
              json_string(g->type == NPSOFF_DEFORMING ? "deforming" : "non-deforming"), false);
        field(f, d, B, N, "force_origin", "m", vec(g->origin, 3), false);
        field(f, d, B, N, "force_origin_low", "m", vec(g->origin_low, 3), false);
        field(f, d, B, N, "force_origin_high", "m", vec(g->origin_high, 3), false);
        field(f, d, B, N, "force_direction", "", vec(g->direction, 3), false);
        field(f, d, B, N, "force_magnitude", "N", vec(&g->magnitude, 1), false);
        double mc[2] = {g->magnitude_low, g->magnitude_high};
        field(f, d, B, N, "force_magnitude_constraints", "N", vec(mc, 2), false);
        field(f, d, B, N, "force_duration", "s", vec(&g->duration, 1), false);
        field(f, d, B, N, "asleep", "", json_string(g->asleep ? "yes" : "no"), false);
        json_object_set_new(o, "fields", f);
        /* What it applies at the controls' neutral poses, after its mappings and clamping. */
        fid = npsoff_object_next_force(d->env, d->obj, fid);
        double origin[3], vector[3];
        if (!npsoff_force_is_null(fid) && npsoff_force_applied(d->env, fid, origin, vector) == NPSOFF_OK) {
            json_t *ap = json_object();
            json_object_set_new(ap, "origin", vec(origin, 3));
            json_object_set_new(ap, "vector", vec(vector, 3));
            json_object_set_new(o, "applied", ap);
        }
        json_array_append_new(a, o);
    }
    return a;
}

static json_t *globals(const mover_doc *d, const npsoff_ir *ir) {
    static const char *types[] = {"gravity", "constant", "drag"};
    json_t *a = json_array();
    for (size_t i = 0; i < ir->nglobal_forces; i++) {
        const npsoff_global_force *g = &ir->global_forces[i];
        const char *B = "defglobalforce", *N = g->name;
        json_t *o = json_object(), *f = json_array();
        json_object_set_new(o, "name", json_string(g->name ? g->name : ""));
        block_lines(o, d, B, N);
        field(f, d, B, N, "force_type", "", json_string(g->type <= NPSOFF_DRAG ? types[g->type] : "?"),
              false);
        field(f, d, B, N, "force_direction", "", vec(g->direction, 3), false);
        field(f, d, B, N, "force_magnitude", "N", vec(&g->magnitude, 1), false);
        field(f, d, B, N, "acceleration", "m/s^2", vec(&g->acceleration, 1), false);
        field(f, d, B, N, "linear_drag", "N s/m", vec(&g->linear_drag, 1), false);
        field(f, d, B, N, "quadratic_drag", "N s^2/m^2", vec(&g->quadratic_drag, 1), false);
        field(f, d, B, N, "asleep", "", json_string(g->asleep ? "yes" : "no"), false);
        json_object_set_new(o, "fields", f);
        json_array_append_new(a, o);
    }
    return a;
}

static json_t *controls(const mover_doc *d, const npsoff_ir *ir) {
    json_t *a = json_array();
    for (size_t i = 0; i < ir->ncontrols; i++) {
        const npsoff_control *g = &ir->controls[i];
        const char *B = "defcontrol", *N = g->name;
        json_t *o = json_object(), *f = json_array();
        json_object_set_new(o, "name", json_string(g->name ? g->name : ""));
        block_lines(o, d, B, N);
        field(f, d, B, N, "translation", "m", vec(g->translation, 3), false);
        field(f, d, B, N, "translation_lower", "m", vec(g->translation_lower, 3), false);
        field(f, d, B, N, "translation_upper", "m", vec(g->translation_upper, 3), false);
        field(f, d, B, N, "rotation", "rad", vec(g->rotation, 3), false);
        field(f, d, B, N, "rotation_lower", "rad", vec(g->rotation_lower, 3), false);
        field(f, d, B, N, "rotation_upper", "rad", vec(g->rotation_upper, 3), false);
        json_object_set_new(o, "fields", f);
        /* Its reach: what each force it moves applies at either end of its range. */
        json_t *reach = json_array();
        for (size_t k = 0; k < d->nreach; k++) {
            const mover_reach *m = &d->reach[k];
            if (m->control != i || m->force >= ir->nforces) continue;
            json_t *x = json_object();
            json_object_set_new(x, "force",
                                json_string(ir->forces[m->force].name ? ir->forces[m->force].name : ""));
            json_object_set_new(x, "end", json_string(m->upper ? "upper" : "lower"));
            json_object_set_new(x, "origin", vec(m->origin, 3));
            json_object_set_new(x, "vector", vec(m->vector, 3));
            json_array_append_new(reach, x);
        }
        json_object_set_new(o, "reach", reach);
        json_array_append_new(a, o);
    }
    return a;
}

static json_t *mappings(const mover_doc *d, const npsoff_ir *ir) {
    static const char *axes[] = {"none", "roll", "yaw", "pitch", "x", "y", "z"};
    json_t *a = json_array();
    for (size_t i = 0; i < ir->nmappings; i++) {
        const npsoff_mapping *g = &ir->mappings[i];
        const char *B = "defmapping", *N = g->name;
        json_t *o = json_object(), *f = json_array();
        json_object_set_new(o, "name", json_string(g->name ? g->name : ""));
        block_lines(o, d, B, N);
        const char *cname = g->control < ir->ncontrols ? ir->controls[g->control].name : NULL;
        const char *fname = g->force < ir->nforces ? ir->forces[g->force].name : NULL;
        field(f, d, B, N, "object", "", json_string(cname ? cname : ""), false);
        field(f, d, B, N, "force", "", json_string(fname ? fname : ""), false);
        field(f, d, B, N, "rot_to_force_origin", "m/rad", vec(g->rot_to_force_origin, 9), false);
        field(f, d, B, N, "rot_to_force_vector", "N/rad", vec(g->rot_to_force_vector, 9), false);
        field(f, d, B, N, "trans_to_force_origin", "m/m", vec(g->trans_to_force_origin, 9), false);
        field(f, d, B, N, "trans_to_force_vector", "N/m", vec(g->trans_to_force_vector, 9), false);
        json_object_set_new(o, "fields", f);
        json_t *keys = json_array();
        bool rot = g->key_axis >= NPSOFF_KEY_ROT_ROLL && g->key_axis <= NPSOFF_KEY_ROT_PITCH;
        for (uint32_t k = 0; k < g->nkeys && (size_t)g->first_key + k < ir->nkeys; k++) {
            const npsoff_mapping_key *key = &ir->keys[g->first_key + k];
            json_t *ko = json_object();
            json_object_set_new(ko, "field", json_string(rot ? "key_rotation" : "key_translation"));
            json_object_set_new(ko, "occurrence", json_integer(k));
            json_object_set_new(ko, "axis",
                                json_string(g->key_axis <= NPSOFF_KEY_TRANS_Z ? axes[g->key_axis] : "?"));
            json_object_set_new(ko, "unit", json_string(rot ? "rad" : "m"));
            json_object_set_new(ko, "value", num(key->value));
            json_object_set_new(ko, "origin", vec(key->origin, 3));
            json_object_set_new(ko, "vector", vec(key->vector, 3));
            json_array_append_new(keys, ko);
        }
        json_object_set_new(o, "keys", keys);
        json_array_append_new(a, o);
    }
    return a;
}

static json_t *appearance(const mover_doc *d, const npsoff_ir *ir, json_t *o) {
    json_t *m = json_array();
    for (size_t i = 0; i < ir->nmaterials; i++) {
        const npsoff_material *g = &ir->materials[i];
        json_t *x = json_object();
        json_object_set_new(x, "name", json_string(g->name ? g->name : ""));
        json_object_set_new(x, "emission", vec(g->emission, 3));
        json_object_set_new(x, "ambient", vec(g->ambient, 3));
        json_object_set_new(x, "diffuse", vec(g->diffuse, 3));
        json_object_set_new(x, "specular", vec(g->specular, 3));
        json_object_set_new(x, "shininess", num(g->shininess));
        json_object_set_new(x, "alpha", num(g->alpha));
        json_array_append_new(m, x);
    }
    json_object_set_new(o, "materials", m);
    json_t *l = json_array();
    for (size_t i = 0; i < ir->nlights; i++) {
        const npsoff_light *g = &ir->lights[i];
        json_t *x = json_object();
        json_object_set_new(x, "name", json_string(g->name ? g->name : ""));
        json_object_set_new(x, "color", vec(g->color, 3));
        json_object_set_new(x, "ambient", vec(g->ambient, 3));
        json_object_set_new(x, "position", vec(g->position, 4));
        json_object_set_new(x, "spot_direction", vec(g->spot_direction, 3));
        json_object_set_new(x, "spot_exponent", num(g->spot_exponent));
        json_object_set_new(x, "spot_cutoff", num(g->spot_cutoff));
        json_array_append_new(l, x);
    }
    json_object_set_new(o, "lights", l);
    json_t *lm = json_array();
    for (size_t i = 0; i < ir->nlmodels; i++) {
        const npsoff_lmodel *g = &ir->lmodels[i];
        json_t *x = json_object();
        json_object_set_new(x, "name", json_string(g->name ? g->name : ""));
        json_object_set_new(x, "ambient", vec(g->ambient, 3));
        json_object_set_new(x, "local_viewer", json_boolean(g->local_viewer));
        json_object_set_new(x, "two_side", json_boolean(g->two_side));
        json_object_set_new(x, "attenuation", vec(g->attenuation, 3));
        json_array_append_new(lm, x);
    }
    json_object_set_new(o, "lmodels", lm);
    json_t *t = json_array();
    for (size_t i = 0; i < ir->ntextures; i++) {
        mover_texture_info info;
        mover_texture_probe(d->dir, ir->textures[i].file, &info);
        json_t *x = json_object();
        json_object_set_new(x, "name", json_string(ir->textures[i].name ? ir->textures[i].name : ""));
        json_object_set_new(x, "file", json_string(ir->textures[i].file ? ir->textures[i].file : ""));
        json_object_set_new(x, "format", json_string(info.format));
        json_object_set_new(x, "ok", json_boolean(info.ok));
        json_object_set_new(x, "message", info.ok ? json_null() : json_string(info.message));
        json_object_set_new(x, "width", json_integer(info.width));
        json_object_set_new(x, "height", json_integer(info.height));
        json_array_append_new(t, x);
    }
    json_object_set_new(o, "textures", t);
    json_t *g = json_object();
    json_object_set_new(g, "polygons", json_integer((json_int_t)ir->npolygons));
    json_object_set_new(g, "vertices", json_integer((json_int_t)ir->nvertices));
    json_object_set_new(g, "lines", json_integer((json_int_t)ir->nlines));
    json_object_set_new(g, "primitives", json_integer((json_int_t)ir->nprimitives));
    json_object_set_new(g, "meshes", json_integer((json_int_t)ir->nmeshes));
    /* The geometry frame's key (its header's fourth word): it changes when the frame does. */
    json_object_set_new(g, "revision", json_integer((json_int_t)(uint32_t)d->geometry_revision));
    /* Version 1's name for the same key: a client that compares it with the frame's fourth
     * word, as before the tenth session, keeps working (docs/mover-protocol.md). */
    json_object_set_new(g, "hash", json_integer((json_int_t)(uint32_t)d->geometry_revision));
    json_object_set_new(o, "geometry", g);
    return o;
}

/* 1-based line of byte offset off. */
static uint32_t line_of(const char *text, size_t len, size_t off, size_t *cursor, uint32_t *line) {
    if (off > len) off = len;
    const char *p = text + *cursor, *end = text + off;
    while (p < end && (p = memchr(p, '\n', (size_t)(end - p))) != NULL) {
        ++*line;
        p++;
    }
    *cursor = off;
    return *line;
}

static json_t *changed_lines(const mover_doc *d) {
    json_t *a = json_array();
    size_t cursor = 0;
    uint32_t line = 1;
    for (size_t i = 0; i < d->nchanged; i++) {
        size_t first = d->changed[i].first, last = d->changed[i].last;
        uint32_t l1 = line_of(d->text, d->len, first, &cursor, &line);
        /* The last byte of the range (a deletion marks the line it happened on). */
        uint32_t l2 = line_of(d->text, d->len, last > first ? last - 1 : first, &cursor, &line);
        json_t *r = json_array();
        json_array_append_new(r, json_integer(l1));
        json_array_append_new(r, json_integer(l2 < l1 ? l1 : l2));
        json_array_append_new(a, r);
    }
    return a;
}

static json_t *diagnostics(const mover_doc *d) {
    json_t *a = json_array();
    for (uint32_t i = 0; i < npsoff_diags_count(d->diags); i++) {
        const npsoff_diag *g = npsoff_diags_get(d->diags, i);
        json_t *x = json_object();
        json_object_set_new(x, "severity", json_string(npsoff_severity_name(g->severity)));
        json_object_set_new(x, "rule", json_string(npsoff_rule_name(g->rule)));
        json_object_set_new(x, "line", json_integer(g->span.line));
        json_object_set_new(x, "column", json_integer(g->span.col));
        json_object_set_new(x, "end_line", json_integer(g->span.end_line));
        json_object_set_new(x, "end_column", json_integer(g->span.end_col));
        json_object_set_new(x, "message", json_string(g->message ? g->message : ""));
        json_object_set_new(x, "hint", g->hint ? json_string(g->hint) : json_null());
        json_object_set_new(x, "attached", json_boolean(g->attached));
        json_array_append_new(a, x);
    }
    return a;
}

json_t *mover_doc_json(const mover_doc *d, size_t index) {
    json_t *o = json_object();
    json_object_set_new(o, "type", json_string("doc"));
    json_object_set_new(o, "doc", json_integer((json_int_t)index));
    json_object_set_new(o, "path", json_string(d->path));
    json_object_set_new(o, "binary", json_boolean(d->binary));
    json_object_set_new(o, "builtin", json_boolean(d->builtin));
    json_object_set_new(o, "revision", json_integer((json_int_t)d->revision));
    json_object_set_new(o, "stale", json_boolean(d->stale));
    json_object_set_new(o, "compiled", json_boolean(d->env != NULL));
    json_object_set_new(o, "disk_changed", json_boolean(d->disk_changed));
    json_object_set_new(o, "dirty",
                        json_boolean(!(d->len == d->base_len &&
                                       (d->text == d->base || memcmp(d->text, d->base, d->len) == 0))));
    json_object_set_new(o, "can_undo", json_boolean(d->undo.n > 0));
    json_object_set_new(o, "can_redo", json_boolean(d->redo.n > 0));
    json_object_set_new(o, "compile_ms", json_real(d->compile_ms));
    json_object_set_new(o, "errors", json_integer(npsoff_diags_errors(d->diags)));
    json_object_set_new(o, "warnings", json_integer(npsoff_diags_warnings(d->diags)));
    json_object_set_new(o, "diagnostics", diagnostics(d));
    json_object_set_new(o, "changed_lines", changed_lines(d));
    const npsoff_ir *ir = mover_doc_ir(d);
    if (ir) {
        json_t *u = json_object();
        json_object_set_new(u, "length", json_string(ir->units.length));
        json_object_set_new(u, "force", json_string(ir->units.force));
        json_object_set_new(u, "mass", json_string(ir->units.mass));
        json_object_set_new(u, "angle", json_string(ir->units.angle));
        json_object_set_new(u, "time", json_string(ir->units.time));
        json_object_set_new(o, "units", u);
        json_object_set_new(o, "physics", physics(d, ir));
        json_object_set_new(o, "forces", forces(d, ir));
        json_object_set_new(o, "globals", globals(d, ir));
        json_object_set_new(o, "controls", controls(d, ir));
        json_object_set_new(o, "mappings", mappings(d, ir));
        appearance(d, ir, o);
    }
    return o;
}

/* Lines [first, last] (1-based) of the text as one string. */
static json_t *lines_chunk(const mover_doc *d, uint32_t first, uint32_t last, const size_t *starts,
                           uint32_t nlines) {
    if (first < 1) first = 1;
    if (last > nlines) last = nlines;
    size_t a = starts[first - 1], b = last < nlines ? starts[last] : d->len;
    json_t *c = json_array();
    json_array_append_new(c, json_integer(first));
    json_array_append_new(c, json_stringn(d->text + a, b - a));
    return c;
}

json_t *mover_doc_source_json(const mover_doc *d, size_t index) {
    json_t *o = json_object();
    json_object_set_new(o, "type", json_string("source"));
    json_object_set_new(o, "doc", json_integer((json_int_t)index));
    json_object_set_new(o, "revision", json_integer((json_int_t)d->revision));
    uint32_t nlines = 1;
    const char *end = d->text + d->len;
    for (const char *p = d->text; p < end && (p = memchr(p, '\n', (size_t)(end - p))) != NULL; p++)
        nlines++;
    if (d->len > 0 && d->text[d->len - 1] == '\n') nlines--;
    json_object_set_new(o, "lines", json_integer(nlines));
    json_t *chunks = json_array();
    if (d->len <= MOVER_SOURCE_WHOLE) {
        json_array_append_new(chunks, json_array());
        json_t *c = json_array_get(chunks, 0);
        json_array_append_new(c, json_integer(1));
        json_array_append_new(c, json_stringn(d->text, d->len));
        json_object_set_new(o, "partial", json_false());
    } else {
        /* A large file: its first lines and a window round each change and diagnostic. */
        size_t *starts = malloc(((size_t)nlines + 1) * sizeof *starts);
        if (starts) {
            uint32_t k = 0;
            starts[k++] = 0;
            for (const char *p = d->text;
                 k < nlines && p < end && (p = memchr(p, '\n', (size_t)(end - p))) != NULL; p++)
                starts[k++] = (size_t)(p - d->text) + 1;
            json_array_append_new(chunks, lines_chunk(d, 1, 200, starts, nlines));
            json_t *ch = changed_lines(d);
            size_t i;
            json_t *r;
            json_array_foreach(ch, i, r) {
                uint32_t a = (uint32_t)json_integer_value(json_array_get(r, 0)),
                         b = (uint32_t)json_integer_value(json_array_get(r, 1));
                if (i >= 50) break;
                json_array_append_new(chunks, lines_chunk(d, a > 5 ? a - 5 : 1, b + 5, starts, nlines));
            }
            json_decref(ch);
            for (uint32_t j = 0; j < npsoff_diags_count(d->diags) && j < 50; j++) {
                uint32_t l = npsoff_diags_get(d->diags, j)->span.line;
                if (l)
                    json_array_append_new(chunks, lines_chunk(d, l > 3 ? l - 3 : 1, l + 3, starts, nlines));
            }
            free(starts);
        }
        json_object_set_new(o, "partial", json_true());
    }
    json_object_set_new(o, "chunks", chunks);
    return o;
}
