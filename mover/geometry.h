/* geometry.h - a document's geometry as one binary WebSocket frame (docs/mover-protocol.md,
 * "geometry"): the runtime's triangles (npsoff_object_triangles, the compiler's tessellation
 * and the polygons the mass properties were computed from), their normals, the polygons' first
 * triangles and thresholds, runs of one material, texture, light model and set of lights, and
 * the lines. */
#ifndef MOVER_GEOMETRY_H
#define MOVER_GEOMETRY_H

#include <stddef.h>
#include <stdint.h>

#include "doc.h"

#define MOVER_GEOMETRY_MAGIC 0x474D464Fu /* "OFMG" */
#define MOVER_TEXTURE_MAGIC 0x5854464Fu  /* "OFTX" */
#define MOVER_FRAME_VERSION 1u
#define MOVER_GEOMETRY_HEADER 64u

/* The frame for document `index`, in a buffer the caller frees; NULL when the document has no
 * compiled object or memory ran out.  *bytes_per_polygon (may be NULL) for the benchmark. */
unsigned char *mover_geometry_frame(const mover_doc *d, size_t index, size_t *len);

/* A texture frame: header (magic, version, doc, texture, format, width, height, bytes), then
 * the bytes.  NULL when the texture cannot be read (the doc message says why). */
unsigned char *mover_texture_frame(const mover_doc *d, size_t index, size_t texture, size_t *len);

/* A cheap signature of the geometry (counts and CRC-32 of vertices and corners): the frame is
 * sent again only when it changes. */
uint32_t mover_geometry_signature(const npsoff_ir *ir);

#endif
