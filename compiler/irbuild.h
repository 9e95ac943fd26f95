/* irbuild.h - growing the IR's geometry: one vertex pool with exact-duplicate vertices
 * merged, polygons and lines as corner ranges, and the drawing state each was made under. */
#ifndef OFFC_IRBUILD_H
#define OFFC_IRBUILD_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "convert.h"
#include "npsoff/ir.h"

/* The state tokens in force: names until resolution, since definitions may come later. */
typedef struct irb_state {
    const char *material, *texture, *light, *lmodel;
    double break_threshold, bend_threshold; /* file units until scaled */
} irb_state;

typedef struct irb {
    double (*verts)[3];
    size_t nverts, verts_cap;
    uint32_t *slots; /* vertex hash: index + 1, 0 = empty */
    size_t slots_cap;
    uint32_t recent[8]; /* the last vertices used, tried before the hash */
    unsigned recent_next;
    uint32_t *corners;
    size_t ncorners, corners_cap;
    npsoff_polygon *polys; /* material holds the state index until irb_resolve */
    size_t npolys, polys_cap;
    npsoff_line *lines;
    size_t nlines, lines_cap;
    irb_state *states;
    size_t nstates, states_cap;
    irb_state current;
    bool state_changed;
    size_t poly_start; /* corners of the polygon being built start here */
    bool nomem;
} irb;

void irb_init(irb *b);
void irb_release(irb *b);

/* State tokens, applied to the polygons that follow. */
void irb_set_material(irb *b, const char *name);
void irb_set_texture(irb *b, const char *name);
void irb_set_light(irb *b, const char *name);
void irb_set_lmodel(irb *b, const char *name);
void irb_set_thresholds(irb *b, double brk, double bend);

/* A polygon: begin, add its corners, end.  normal may be NULL (computed by Newell's method). */
void irb_begin(irb *b);
void irb_corner(irb *b, const double v[3]);
void irb_end_polygon(irb *b, const double normal[3], npsoff_poly_source source, uint32_t group,
                     uint32_t line);
void irb_end_line(irb *b, uint32_t line);

/* The state a polygon or line was made under (valid until irb_release). */
const irb_state *irb_state_of(const irb *b, uint32_t state_index);

/* Converts every vertex by `factor` (the file's length unit, conv_apply).  Merged vertices stay
 * merged.  Returns the index of the first vertex a coordinate of which overflowed to infinity
 * or underflowed from non-zero to 0, or SIZE_MAX when none did. */
size_t irb_scale(irb *b, conv_factor factor);

#endif
