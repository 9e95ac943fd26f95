/* geometry.h - a document's geometry as one binary WebSocket frame (docs/mover-protocol.md,
 * "The geometry frame"): the IR's vertices, the runtime's triangles (npsoff_object_triangles,
 * the compiler's tessellation and the polygons the mass properties were computed from) as an
 * index buffer into them, each polygon's normal, runs of polygons of one triangle count and of
 * one threshold, runs of one material, texture, light model and set of lights, and the lines. */
#ifndef MOVER_GEOMETRY_H
#define MOVER_GEOMETRY_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "doc.h"

#define MOVER_GEOMETRY_MAGIC 0x474D464Fu /* "OFMG" */
#define MOVER_TEXTURE_MAGIC 0x5854464Fu  /* "OFTX" */
#define MOVER_FRAME_VERSION 1u           /* the texture frame */
#define MOVER_GEOMETRY_VERSION 2u        /* shared vertices and an index buffer */
#define MOVER_GEOMETRY_HEADER 64u

/* The frame for document `index` (*len bytes), in a buffer the caller frees; NULL when the
 * document has no compiled object or memory ran out. */
unsigned char *mover_geometry_frame(const mover_doc *d, size_t index, size_t *len);
/* The same after `pre` bytes of headroom (a WebSocket library's, sendq.h): the frame's *len
 * bytes start at the buffer + pre. */
unsigned char *mover_geometry_frame_pre(const mover_doc *d, size_t index, size_t pre, size_t *len);

/* A texture frame: header (magic, version, doc, texture, format, width, height, bytes), then
 * the bytes.  NULL when the texture cannot be read (the doc message says why). */
unsigned char *mover_texture_frame(const mover_doc *d, size_t index, size_t texture, size_t *len);

/* A cheap signature of the geometry (counts and CRC-32 of vertices and corners): when it
 * changes, so does the frame; when it does not, mover_geometry_same tells (a polygon's
 * material, thresholds or light set may have changed). */
uint32_t mover_geometry_signature(const npsoff_ir *ir);

/* The setlight statements of a source as the frame's light sets read them, in file order:
 * *n of them in *out (malloc'd; NULL when none), each light's index in ir (NPSOFF_NONE for a
 * name it has not) and its line.  None for a NULL source.  False when memory ran out. */
bool mover_geometry_setlights(const npsoff_source *src, const npsoff_ir *ir, mover_setlight **out, size_t *n);

/* Whether object a with its setlight statements la and object b with lb give the same frame
 * bytes: the same vertices, polygons (corners, normals, thresholds, material, texture, light
 * model, light set), lines and lights, bit for bit; their source lines may differ (an edit
 * above them moved them).  False when either is NULL.  The document keeps its frame through an
 * edit for which this holds (mover_doc.geometry_revision). */
bool mover_geometry_same(const npsoff_ir *a, const mover_setlight *la, size_t na, const npsoff_ir *b,
                         const mover_setlight *lb, size_t nb);

#endif
