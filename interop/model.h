/* model.h - what an import gathers before it is written as NPSOFF text: one vertex pool
 * (vertices merged by their exact coordinates, so a surface stored as separate triangles, as
 * STL and glTF store it, is one closed surface again), faces and line segments with their
 * materials, lights, textures, the physics a glTF carries, and notes on what was not carried.
 * Coordinates are in NPSOFF's axes and metres when they arrive here. */
#ifndef INTEROP_MODEL_H
#define INTEROP_MODEL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "npsoff/npsoff.h"

#define IM_NONE UINT32_MAX

typedef struct im_material {
    char *name;
    double emission[3], ambient[3], diffuse[3], specular[3];
    double shininess, alpha;
    uint32_t texture; /* or IM_NONE */
    bool used;
} im_material;

typedef struct im_light {
    char *name;
    double color[3], ambient[3], position[4], spot_direction[3];
    double spot_exponent, spot_cutoff; /* radians; pi: no spot */
} im_light;

typedef struct im_texture {
    char *name, *file;
} im_texture;

typedef struct im_face {
    uint32_t first, count, material;
} im_face;

typedef struct im_line {
    uint32_t a, b, material;
} im_line;

/* The physics a glTF's KHR_physics_rigid_bodies motion gave (all in NPSOFF's frame, SI). */
typedef struct im_physics {
    bool present, has_mass, has_center, has_inertia, has_elasticity;
    double mass, center[3], inertia[6]; /* Ixx Iyy Izz Ixy Ixz Iyz, as defphysics writes it */
    double linear[3], angular[3], location[3], orientation[3], elasticity;
} im_physics;

typedef struct im_model {
    double (*v)[3];
    size_t nv, capv;
    uint32_t *hash; /* open addressing over v, for merging: capacity hcap, IM_NONE empty */
    size_t hcap;
    uint32_t *corners;
    size_t ncorners, capc;
    im_face *faces;
    size_t nfaces, capf;
    im_line *lines;
    size_t nlines, capl;
    im_material *materials;
    size_t nmaterials;
    im_light *lights;
    size_t nlights;
    im_texture *textures;
    size_t ntextures;
    im_physics physics;
    char **notes;
    size_t nnotes;
    size_t dropped_degenerate, split_nonplanar, dropped_points;
    bool nomem;
} im_model;

void im_init(im_model *m);
void im_release(im_model *m);
/* Frees the geometry (vertices, their hash, faces, lines) once the text is written; the
 * materials, lights, textures and notes stay. */
void im_release_geometry(im_model *m);

/* A vertex's index in the pool (an equal one's, if there is one); IM_NONE when memory ran out
 * or the pool is full. */
uint32_t im_vertex(im_model *m, const double p[3]);
/* A face on pool vertices: a degenerate one (repeated vertex, zero area) is dropped and
 * counted; one that is not planar is split into a fan of triangles and counted.  A face of
 * two corners is a line segment. */
void im_face_add(im_model *m, const uint32_t *idx, uint32_t k, uint32_t material);
void im_line_add(im_model *m, uint32_t a, uint32_t b, uint32_t material);
/* A material with the NPSOFF defaults, named after `name` (made a valid, unique NPSOFF name);
 * its index, or IM_NONE. */
uint32_t im_material_add(im_model *m, const char *name);
uint32_t im_light_add(im_model *m, const char *name);
uint32_t im_texture_add(im_model *m, const char *name, const char *file);
void im_note(im_model *m, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* The model as NPSOFF text, in metres and radians, with the header comment naming the source,
 * written to `out` as it is made (never held whole in memory).  Returns NPSOFF_OK, or
 * NPSOFF_ERR_NOMEM, NPSOFF_ERR_IO (a failed write, why[] says so), or NPSOFF_ERR_INVALID with
 * why[] when there is nothing to write. */
npsoff_status im_write(const im_model *m, const char *object_name, const char *source_name,
                       const char *format, FILE *out, char *why, size_t why_size);

/* `name` made an NPSOFF name (letters, digits, '_', '.', '-', not starting with a digit, not a
 * keyword), at most 64 bytes, into buf; `fallback` when nothing of it is left. */
void im_sanitize_name(const char *name, const char *fallback, char *buf, size_t size);

#endif
