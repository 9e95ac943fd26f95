/* geomview.h - the Geomview OFF reader of the front end (the format grammar_sniff recognises):
 * OFF and its C, N, 4, n and ST variants, text form, read into plain arrays for `offc import`.
 * Every count, index and number is checked; the reader never trusts the file. */
#ifndef GRAMMAR_GEOMVIEW_H
#define GRAMMAR_GEOMVIEW_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "npsoff/npsoff.h"

/* A face of k corners: idx[start[f] .. start[f+1]).  Colours are RGBA in [0, 1]. */
typedef struct geomview_mesh {
    char keyword[16]; /* the header word as written: "OFF", "CNOFF", "4OFF" */
    uint32_t nvertices, nfaces;
    double *xyz;        /* 3 per vertex (4OFF: divided by w) */
    float *vertex_rgba; /* 4 per vertex (C prefix), or NULL */
    uint32_t *start;    /* nfaces + 1 offsets into idx */
    uint32_t *idx;
    float *face_rgba;        /* 4 per face, or NULL when no face gives a colour */
    bool *face_has_rgba;     /* which faces gave one (NULL with face_rgba) */
    uint32_t colormap_faces; /* faces coloured by a colormap index, which is not carried */
    bool normals, texcoords; /* the file had vertex normals / texture coordinates (not carried) */
} geomview_mesh;

/* Reads data[0..size) as Geomview OFF.  On NPSOFF_ERR_INVALID why[] says what is wrong and
 * *line (may be NULL) is the line it is on (0 for the whole file); NPSOFF_ERR_LIMIT for counts
 * this machine cannot hold; NPSOFF_ERR_NOMEM.  The mesh is freed by geomview_free whatever the
 * result. */
npsoff_status geomview_read(const void *data, size_t size, geomview_mesh *out, char *why, size_t why_size,
                            uint32_t *line);
void geomview_free(geomview_mesh *mesh);

/* Whether the bytes begin with a Geomview OFF header word (after a BOM, blanks and '#'
 * comments): what the reader would take. */
bool geomview_is(const void *data, size_t size);

#endif
