/* ir.c - freeing an IR, whoever made it: the compiler and the binary loader share the type
 * but not the memory layout behind it. */
#include "npsoff/ir.h"

#include <math.h>
#include <string.h>

void npsoff_ir_free(npsoff_ir *ir) {
    if (ir && ir->release) ir->release(ir);
}

npsoff_shape_type npsoff_default_shape(const npsoff_physics *ph) {
    double r = ph->sphere_radius, box = 1;
    bool sphere_ok = r > 0 && isfinite(r), box_ok = true;
    for (int k = 0; k < 3; k++) {
        double e = ph->box_max[k] - ph->box_min[k];
        box_ok = box_ok && e > 0 && isfinite(e);
        box *= e;
    }
    if (!sphere_ok) return box_ok ? NPSOFF_SHAPE_BOX : NPSOFF_SHAPE_NONE;
    if (!box_ok) return NPSOFF_SHAPE_SPHERE;
    double pi = acos(-1.0);
    return box < 4.0 / 3.0 * pi * r * r * r ? NPSOFF_SHAPE_BOX : NPSOFF_SHAPE_SPHERE;
}

const uint32_t *npsoff_polygon_corners(const npsoff_ir *ir, const npsoff_polygon *p) {
    if (p->count < 3 || p->first > ir->ncorners || p->count > ir->ncorners - p->first) return NULL;
    const uint32_t *c = ir->corners + p->first;
    for (uint32_t i = 0; i < p->count; i++)
        if (c[i] >= ir->nvertices) return NULL;
    return c;
}

static const char *const shape_names[NPSOFF_SHAPE_COUNT] = {"none", "sphere",   "box",  "ellipsoid",
                                                            "hull", "polygons", "plane"};

const char *npsoff_shape_name(npsoff_shape_type shape) {
    return (unsigned)shape < NPSOFF_SHAPE_COUNT ? shape_names[shape] : NULL;
}

npsoff_shape_type npsoff_shape_from_name(const char *name) {
    for (unsigned k = 0; name && k < NPSOFF_SHAPE_COUNT; k++)
        if (strcmp(name, shape_names[k]) == 0) return (npsoff_shape_type)k;
    return NPSOFF_SHAPE_COUNT;
}
