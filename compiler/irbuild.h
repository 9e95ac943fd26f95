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
    /* A part of a file parsed on its own (irb_init_part) starts with the state in force where it
     * begins unknown: these bits mark the fields still that one (irb_resolve fills them in). */
    unsigned inherit;
} irb_state;

enum {
    IRB_INHERIT_MATERIAL = 1,
    IRB_INHERIT_TEXTURE = 2,
    IRB_INHERIT_LIGHT = 4,
    IRB_INHERIT_LMODEL = 8,
    IRB_INHERIT_THRESHOLDS = 16,
    IRB_INHERIT_ALL = 31
};

typedef struct irb {
    double (*verts)[3];
    size_t nverts, verts_cap;
    /* The vertex hash table, at most half full: each slot is the vertex's index + 1 (0 =
     * empty), which fits the low k bits of a table of 2^k slots; the bits above (tag_mask)
     * hold bits of its hash, compared before the vertex itself is, so a probe past another
     * vertex's slot costs no cache miss in verts (a table of 2^20 slots: 12 bits). */
    uint32_t *slots;
    size_t slots_cap;
    uint32_t tag_mask;
    /* The table holds the vertices before this one; those from here on (appended by joining)
     * are put in when the table is next needed (index_rest). */
    size_t nindexed;
    /* The vertices used last, by hash, tried before the table: a mesh uses a vertex again soon
     * after it first did (the next strip of polygons), and the table's slots are cache misses.
     * The same form as a slot: index + 1 (0 = empty), 32 bits of the hash. */
    uint64_t recent[1 << 14];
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
    bool any_set;      /* a state token came since irb_init_part */
    bool first_fresh;  /* the first state recorded was made before any state token */
    bool nomem;
} irb;

void irb_init(irb *b);
/* A builder for a part of a file that does not start at its beginning: the state in force is
 * the one the parts before leave (every field inherited). */
void irb_init_part(irb *b);
/* s with its inherited fields taken from in_force. */
void irb_resolve(const irb_state *in_force, irb_state *s);
/* Appends part's geometry to b as if its statements had come to b in order: vertices merged
 * with b's, corners renumbered, states resolved against b's state in force, source lines moved
 * by line_delta.  part is not changed.  False when memory runs out (b->nomem is set). */
bool irb_append(irb *b, const irb *part, int64_t line_delta);
/* The same, and part is let go (released, as irb_release) as it is copied: its memory goes
 * back to the kernel a slice at a time, so b's growth can take the same pages.  With threads
 * > 1 a large part's polygon records are copied on a second thread while its vertices are
 * merged (the result is the same). */
bool irb_append_consume(irb *b, irb *part, int64_t line_delta, unsigned threads);
void irb_release(irb *b);
/* For tests: the joining's tasks (irbuild.c) take n vertices, polygons or corners each
 * instead of the usual 65,536 to 262,144, so that small inputs are split too; 0 restores them.
 * The result is the same bytes whatever the size. */
void irb_set_join_task_size(size_t n);

/* Room for about this many polygons of three corners, from the size of the text they come
 * from: growing by doubling copies a large array several times (and faults in its pages again
 * each time).  Only a hint: a failure is ignored, and more still fit. */
void irb_reserve(irb *b, size_t polygons);
/* Room for exactly this many more of each (what parts about to be appended hold). */
void irb_reserve_exact(irb *b, size_t polygons, size_t corners, size_t vertices, size_t lines);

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
