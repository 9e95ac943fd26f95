/* load.h - the runtime's validating loader for .offb files (formats/offb.md).  Part of the
 * runtime library: it needs neither the compiler, flex, bison nor UDUNITS-2.  Every byte of
 * the input is distrusted: lengths, offsets, alignment, CRCs and every index are checked with
 * overflow-safe arithmetic before use, and a bad file yields a status, never a crash.
 *
 * Two ways in.  npsoff_load_view validates a file completely and hands back a view whose
 * geometry arrays (vertices, corners, the runs that give each polygon its corners and
 * attributes, the normals the file stores) point into the file's own bytes: nothing is copied
 * or decoded but the small parts (physics, forces, names...).  npsoff_load_memory and
 * npsoff_load_file build the full npsoff_ir from such a view, one npsoff_polygon per polygon. */
#ifndef NPSOFF_LOAD_H
#define NPSOFF_LOAD_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "ir.h"
#include "npsoff.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Why a load failed.  The values are stable API: never reuse one. */
typedef enum npsoff_load_status {
    NPSOFF_LOAD_OK = 0,
    NPSOFF_LOAD_IO = 1, /* the file could not be opened, mapped or read */
    NPSOFF_LOAD_NOMEM = 2,
    NPSOFF_LOAD_TRUNCATED = 3,        /* shorter than its header or its declared length */
    NPSOFF_LOAD_BAD_SIGNATURE = 4,    /* not .offb, or mangled in transfer (text mode, 7-bit) */
    NPSOFF_LOAD_BAD_VERSION = 5,      /* a major version this reader does not know */
    NPSOFF_LOAD_BAD_FLOAT = 6,        /* the float check value does not match: not IEEE 754 LE */
    NPSOFF_LOAD_BAD_HEADER = 7,       /* inconsistent header fields (length, counts, flags) */
    NPSOFF_LOAD_BAD_SECTION = 8,      /* a section table entry out of bounds, misaligned or overlapping */
    NPSOFF_LOAD_UNKNOWN_CRITICAL = 9, /* a critical section this reader does not know */
    NPSOFF_LOAD_BAD_CRC = 10,         /* a section's CRC-32 does not match its bytes */
    NPSOFF_LOAD_MISSING_SECTION = 11, /* a required section is absent, or present twice */
    NPSOFF_LOAD_BAD_LENGTH = 12,      /* a section's length disagrees with its element count */
    NPSOFF_LOAD_BAD_STRING = 13,      /* a string reference outside the string table or unterminated */
    NPSOFF_LOAD_BAD_INDEX = 14,       /* an index out of range (vertex, material, force, control...) */
    NPSOFF_LOAD_BAD_VALUE = 15,       /* a value the format forbids (NaN, an unknown enum, a bad count) */
    NPSOFF_LOAD_STATUS_COUNT
} npsoff_load_status;

typedef struct npsoff_load_error {
    npsoff_load_status status;
    char section[32];  /* the section the problem is in ("header", "polygons", ...) */
    uint64_t offset;   /* byte offset in the file where the problem was found */
    char message[192]; /* one sentence, naming section and offset */
} npsoff_load_error;

/* A short English phrase for a status, never NULL. */
const char *npsoff_load_status_string(npsoff_load_status status);

/* The one mapping from a load status to the API's npsoff_status, for a function that loads and
 * returns npsoff_status (npsoff_env_load_file, offc's commands): NPSOFF_LOAD_OK is NPSOFF_OK,
 * NPSOFF_LOAD_IO NPSOFF_ERR_IO, NPSOFF_LOAD_NOMEM NPSOFF_ERR_NOMEM, and every other status (the
 * bytes are not a valid .offb: npsoff_load_error says how) NPSOFF_ERR_INVALID. */
npsoff_status npsoff_load_status_to_status(npsoff_load_status status);

/* Whether bytes are an .offb, to choose between the loader and the text compiler: they start
 * with the first four bytes of the signature (NPSOFF_OFFB_SIGNATURE, "\x89OFB").  Only four are
 * asked for, so a file mangled in transfer (CR LF turned into LF) or cut short is still taken
 * as binary, and the loader then says what happened to it; no NPSOFF text starts with 0x89. */
bool npsoff_is_offb(const void *data, size_t size);

/* Loads from memory the caller keeps alive and unchanged while the object is used (arrays may
 * point into it: zero-copy).  err may be NULL.  On failure *out is NULL and err says why; a
 * NULL out, or NULL data with a nonzero size, is NPSOFF_LOAD_IO.
 *
 * A loaded object is read-only: its vertices and corners point into the input when it is
 * 8-byte aligned and the file is lossless, and its names always point into the input's string
 * table; its polygons are decoded into an array of its own.  Copy what you mean to change.
 * ir->path is the text file the object was compiled from, as the writer recorded it (or
 * NULL).  Free with npsoff_ir_free.  This is npsoff_load_view followed by npsoff_view_to_ir,
 * the IR owning the view. */
npsoff_load_status npsoff_load_memory(const void *data, size_t size, npsoff_ir **out, npsoff_load_error *err);

/* Loads a file, mapping it read-only with mmap where possible (else reading it into memory);
 * the object owns the mapping.  The file must not change while the object is in use. */
npsoff_load_status npsoff_load_file(const char *path, npsoff_ir **out, npsoff_load_error *err);

/* ---- the zero-copy view ---- */

/* Polygons first_polygon .. first_polygon + npolygons - 1 each have `corners` corners, one
 * after another: polygon first_polygon + j has corners[first_corner + j * corners] onwards. */
typedef struct npsoff_corner_run {
    uint32_t first_polygon, npolygons;
    uint32_t first_corner, corners;
} npsoff_corner_run;

/* Polygons that share every attribute of npsoff_polygon but their corners, normal and line. */
typedef struct npsoff_attribute_run {
    uint32_t first_polygon, npolygons;
    uint32_t material, texture, light, lmodel; /* indices, or NPSOFF_NONE */
    uint32_t source;                           /* npsoff_poly_source */
    uint32_t group;                            /* mesh or primitive index (0 for defpoly) */
    double break_threshold, bend_threshold;    /* N/m^2; INFINITY when not set */
} npsoff_attribute_run;

/* Polygon first_polygon + j came from source line base + j * step. */
typedef struct npsoff_line_run {
    uint32_t first_polygon, npolygons;
    uint32_t base, step;
} npsoff_line_run;

/* Polygons whose normal the file stores, because it is not the one the format computes
 * (formats/offb.md section 8): kind NPSOFF_NORMAL_EXACT is normals[first + j] (normals_oct
 * in a compact file), kind NPSOFF_NORMAL_PACKED packed_normals[first + j] with its code. */
typedef enum npsoff_normal_kind { NPSOFF_NORMAL_EXACT = 0, NPSOFF_NORMAL_PACKED = 1 } npsoff_normal_kind;

typedef struct npsoff_normal_run {
    uint32_t first_polygon, npolygons;
    uint32_t first, kind;
} npsoff_normal_run;

/* A validated .offb file.  Everything is read-only.  The geometry points into the file's
 * bytes, which must stay alive and unchanged while the view is used (a view from
 * npsoff_load_view_file owns its mapping; one from npsoff_load_view copies the input only when
 * it is not 8-byte aligned).  The run tables tile the polygons in order: the runs of each
 * table cover 0 .. npolygons - 1 exactly, one after another (normal runs only the polygons
 * whose normal is stored).  The accessors below answer per polygon; a renderer or simulator
 * will usually walk the runs instead.  Free with npsoff_view_free. */
typedef struct npsoff_view {
    const char *path;         /* the text the object was compiled from, or NULL */
    const char *physics_name; /* or NULL */
    npsoff_units units;
    npsoff_physics physics;
    bool compact; /* the vertices are binary32 (vertices_f32); the stored
                     normals of a compact file are octahedral (normals_oct) */

    /* Decoded (small): arrays owned by the view, names pointing into the file. */
    const npsoff_force *forces;
    size_t nforces;
    const npsoff_global_force *global_forces;
    size_t nglobal_forces;
    const npsoff_material *materials;
    size_t nmaterials;
    const npsoff_light *lights;
    size_t nlights;
    const npsoff_lmodel *lmodels;
    size_t nlmodels;
    const npsoff_texture *textures;
    size_t ntextures;
    const npsoff_control *controls;
    size_t ncontrols;
    const npsoff_mapping *mappings;
    size_t nmappings;
    const npsoff_mapping_key *keys;
    size_t nkeys;
    const npsoff_line *lines;
    size_t nlines;
    const npsoff_mesh *meshes;
    size_t nmeshes;
    const npsoff_primitive *primitives;
    size_t nprimitives;

    /* In place (the file's bytes); an empty array is NULL. */
    const double (*vertices)[3];    /* NULL in a compact file */
    const float (*vertices_f32)[3]; /* a compact file's; else NULL */
    size_t nvertices;
    const uint32_t *corners;
    size_t ncorners;
    size_t npolygons;
    const npsoff_corner_run *corner_runs;
    size_t ncorner_runs;
    const uint32_t *corner_offsets; /* npolygons + 1 of them when the corner
                                       counts vary (then no corner runs), else NULL */
    const npsoff_attribute_run *attribute_runs;
    size_t nattribute_runs;
    const npsoff_line_run *line_runs;
    size_t nline_runs; /* none: every line 0 */
    const npsoff_normal_run *normal_runs;
    size_t nnormal_runs;
    const double (*normals)[3];      /* exact stored normals; NULL when compact */
    const int16_t (*normals_oct)[2]; /* a compact file's; else NULL */
    size_t nnormals;
    const double (*packed_normals)[2]; /* and their code bytes: formats/offb.md 8.5 */
    const uint8_t *normal_codes;
    size_t npacked_normals;

    void *internal; /* the memory behind it */
} npsoff_view;

/* Validates data completely (every CRC, length, offset, alignment, index, run and value, as
 * npsoff_load_memory does) and makes a view of it.  err may be NULL.  On failure *out is NULL
 * and err says why. */
npsoff_load_status npsoff_load_view(const void *data, size_t size, npsoff_view **out, npsoff_load_error *err);

/* The same from a file, mapped read-only (or read into memory where mapping is refused); the
 * view owns the mapping.  The file must not change while the view is in use. */
npsoff_load_status npsoff_load_view_file(const char *path, npsoff_view **out, npsoff_load_error *err);

/* NULL is harmless.  Free any IR made from the view first. */
void npsoff_view_free(npsoff_view *view);

/* Polygon i (below view->npolygons): its corners are view->corners[*first .. *first + *count - 1]. */
void npsoff_view_polygon_corners(const npsoff_view *view, size_t i, uint32_t *first, uint32_t *count);
/* The attribute run that holds polygon i. */
const npsoff_attribute_run *npsoff_view_polygon_attributes(const npsoff_view *view, size_t i);
/* The source line of polygon i (0 when the file does not say). */
uint32_t npsoff_view_polygon_line(const npsoff_view *view, size_t i);
/* The normal of polygon i: the stored one where the file stores it, else the one the format
 * computes from the vertices (Newell's method, formats/offb.md section 8). */
void npsoff_view_polygon_normal(const npsoff_view *view, size_t i, double out[3]);
/* Vertex i as doubles (a compact file's binary32 widened exactly). */
void npsoff_view_vertex(const npsoff_view *view, size_t i, double out[3]);

/* The full IR of a view: one npsoff_polygon per polygon, every normal given.  The IR points into
 * the view (names; vertices and corners where they are doubles and u32 in place), so free it
 * before the view.  NPSOFF_LOAD_NOMEM is the only failure. */
npsoff_load_status npsoff_view_to_ir(const npsoff_view *view, npsoff_ir **out, npsoff_load_error *err);

#ifdef __cplusplus
}
#endif
#endif
