/* interop.h - objects in from other formats and out to them (`offc import`, `offc export`;
 * docs/interop.md).  In: everything the system's Assimp reads (OBJ+MTL, STL, PLY, glTF 2.0 and
 * GLB, Collada, 3DS, FBX, X3D...) and Geomview OFF with the front end's own reader, written
 * as NPSOFF text.  Out: glTF 2.0 / GLB by offc's own writer (materials, lines, and the physics
 * in the KHR_physics_rigid_bodies and KHR_implicit_shapes drafts, marked non-required), and
 * OBJ+MTL, STL and PLY through Assimp's exporters.  The library is libnpsoffio.a; it needs
 * libnpsoff.a, -lassimp and -ljansson. */
#ifndef NPSOFF_INTEROP_H
#define NPSOFF_INTEROP_H

#include <stdbool.h>
#include <stddef.h>

#include "ir.h"
#include "npsoff.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A signed axis of the other format's frame.  DEFAULT: the format's own (docs/interop.md). */
typedef enum npsoff_axis {
    NPSOFF_AXIS_DEFAULT = 0,
    NPSOFF_AXIS_POS_X,
    NPSOFF_AXIS_NEG_X,
    NPSOFF_AXIS_POS_Y,
    NPSOFF_AXIS_NEG_Y,
    NPSOFF_AXIS_POS_Z,
    NPSOFF_AXIS_NEG_Z
} npsoff_axis;

/* "+y", "-z", "y" (= "+y"); NPSOFF_AXIS_DEFAULT when the word is none of them. */
npsoff_axis npsoff_axis_parse(const char *word);

/* The length units --units takes (meters, m, millimeters, mm, inches, in...): the metres in
 * one, or 0 when the word is not one of them. */
double npsoff_length_unit(const char *word);

/* What the import and export take.  Zero-initialised means every default. */
typedef struct npsoff_interop_options {
    const char *units;       /* the other side's length unit; NULL: the format's default */
    npsoff_axis up, forward; /* the other side's up and forward axes; DEFAULT: the format's */
    double scale;            /* a further factor on every length; 0 means 1 */
    const char *name;        /* the object's name; NULL: the input file's base name */
} npsoff_interop_options;

/* What an import or an export made, and said. */
typedef struct npsoff_interop_result {
    char format[64];  /* the other side's format, in words: "Wavefront OBJ" */
    char error[1024]; /* why it failed (one sentence naming the format) */
    char **notes;     /* what could not be carried, one sentence each */
    size_t nnotes;
    void *data; /* the output: NPSOFF text (import), the file (export) */
    size_t size;
    void *extra; /* export to OBJ: the MTL material library, else NULL */
    size_t extra_size;
    size_t npolygons, nlines, nmaterials; /* what was written */
} npsoff_interop_result;

void npsoff_interop_result_free(npsoff_interop_result *result);

/* Imports the file at `path` as NPSOFF text into result->data.  `output` is where the text
 * will be written (texture paths are made relative to its folder; NULL: the working folder).
 * The format is sniffed: Geomview OFF by the front end's reader, anything else by Assimp.
 * The same file and options always give the same bytes.  NPSOFF_ERR_INVALID (corrupt,
 * truncated, unsupported, empty) and NPSOFF_ERR_IO carry result->error; NPSOFF_ERR_ARGUMENT
 * a bad option (an unknown unit, up and forward on one axis). */
npsoff_status npsoff_import_file(const char *path, const char *output, const npsoff_interop_options *options,
                                 npsoff_interop_result *result);

/* The same for Geomview OFF bytes already in memory (`name` labels them). */
npsoff_status npsoff_import_geomview(const char *name, const void *data, size_t size,
                                     const npsoff_interop_options *options, npsoff_interop_result *result);

/* The formats the import reads, one "ext  description" line each, sorted: NUL-terminated,
 * free with free().  NPSOFF_ERR_IO when Assimp (loaded when first needed) cannot be loaded. */
npsoff_status npsoff_import_formats(char **text, size_t *size);

typedef enum npsoff_export_format {
    NPSOFF_EXPORT_GLB = 0,  /* binary glTF 2.0 */
    NPSOFF_EXPORT_GLTF = 1, /* glTF 2.0 JSON, its buffer embedded as a data URI */
    NPSOFF_EXPORT_OBJ = 2,  /* Wavefront OBJ, with an MTL in result->extra */
    NPSOFF_EXPORT_STL = 3,
    NPSOFF_EXPORT_PLY = 4
} npsoff_export_format;

typedef struct npsoff_export_options {
    npsoff_interop_options frame;
    npsoff_export_format format;
    bool no_physics;      /* glTF: leave the physics extensions out */
    bool ascii;           /* STL, PLY: text rather than binary */
    const char *mtl_name; /* OBJ: the name its mtllib line gives; NULL: NAME.mtl */
} npsoff_export_options;

/* Writes ir in the format.  The same IR and options always give the same bytes. */
npsoff_status npsoff_export(const npsoff_ir *ir, const npsoff_export_options *options,
                            npsoff_interop_result *result);

#ifdef __cplusplus
}
#endif
#endif
