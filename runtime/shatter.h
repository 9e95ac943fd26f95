/* shatter.h - the geometry of a deforming force (formats/npsoff.md section 8, docs/deforming.md):
 * the pressure an explosion puts on a polygon, and the triangular shards a broken polygon
 * becomes.  Internal to the runtime (prefix shatter_): pure functions on plain arrays, no
 * environment and no globals; scratch memory comes from common/alloc.h and is always given back.
 *
 * A polygon is an array of n corner points (3 <= n <= 2^30; double[3], metres, any frame) and,
 * optionally, its outward normal.  Pass normal NULL to use the polygon's own (Newell's) normal, the one its
 * winding implies.  Every output is wound counter-clockwise seen from the tip of that normal,
 * so a polygon whose corners run the other way comes out reversed.  Polygons are taken as
 * planar; a non-planar one is handled as its projection on the plane of the normal.
 *
 * Degenerate corners are dropped before anything is cut: a corner within 1e-12 (relative to
 * the polygon's size) of its predecessor, and a corner whose two edges turn by less than 1e-12
 * radians (collinear, or a zero-width spike).  Indices in outputs refer to the input array, so
 * dropped corners never appear in them. */
#ifndef OFFC_SHATTER_H
#define OFFC_SHATTER_H

#include <stddef.h>
#include <stdint.h>

#include "npsoff/defaults.h"
#include "npsoff/npsoff.h"

/* ---- pressure ---- */

/* Which side of a polygon an explosion can press on. */
typedef enum shatter_facing {
    SHATTER_TWO_SIDED = 0, /* either side (the default): a force origin inside a hull presses
                              its polygons from within, as an internal explosion should */
    SHATTER_FRONT_ONLY = 1 /* only the side the outward normal points to; the back gets 0 */
} shatter_facing;

/* An explosion: a deforming force as the environment sees it at one instant. */
typedef struct shatter_blast {
    double origin[3];    /* m, the polygons' frame */
    double magnitude;    /* N; |magnitude| is the pressure (N/m^2) at 1 m, face on */
    double min_distance; /* m, > 0: nearer polygons get the pressure at this distance */
    shatter_facing facing;
} shatter_blast;

#define SHATTER_MIN_DISTANCE 0.1 /* m: the default min_distance, a charge's radius */

/* Origin 0, magnitude 0, min_distance SHATTER_MIN_DISTANCE, two-sided. */
shatter_blast shatter_default_blast(void);

/* What a blast does to one polygon.  With d = max(|nearest - origin|, min_distance) and u the
 * unit vector from the origin to the nearest point:
 *   incident = |magnitude| / d^2,  cosine = |n . u| (front only: max(0, -n . u)),
 *   pressure = incident * cosine, push = -n if n . u <= 0 (the origin is in front) else +n.
 * When the origin lies on the polygon, u is taken as -n (face on, pushed inwards). */
typedef struct shatter_hit {
    double pressure;   /* N/m^2, normal to the polygon: what the thresholds compare */
    double incident;   /* N/m^2, |magnitude| / d^2 before the cosine */
    double cosine;     /* 0..1 */
    double distance;   /* m, the true distance (before the clamp) */
    double nearest[3]; /* the polygon's point nearest the origin: the point of impact */
    double push[3];    /* unit, along the normal, away from the origin */
} shatter_hit;

/* NPSOFF_ERR_ARGUMENT for n < 3, a non-finite point or blast field, min_distance <= 0, or a
 * zero normal (given, or computed from a polygon of no area). */
npsoff_status shatter_pressure(const double (*pts)[3], size_t n, const double normal[3],
                               const shatter_blast *blast, shatter_hit *out);

/* What a pressure does to a polygon with these thresholds (npsoff_polygon's, INFINITY when not
 * set): break if pressure >= break_threshold, else bend if >= bend_threshold, else push. */
typedef enum shatter_effect { SHATTER_PUSH = 0, SHATTER_BEND = 1, SHATTER_BREAK = 2 } shatter_effect;
shatter_effect shatter_classify(double pressure, double break_threshold, double bend_threshold);

/* ---- cutting ---- */

/* Room the outputs below need for an n-corner polygon (n >= 3). */
#define SHATTER_MAX_PARTS(n) ((n)-2) /* convex parts, and spiral triangles */
#define SHATTER_MAX_PART_CORNERS(n) (3 * ((n)-2))

/* Splits a simple polygon, convex or concave, into convex parts: ear clipping, then
 * Hertel-Mehlhorn (every diagonal whose removal leaves both its ends convex or straight is
 * removed, in the order the ears were cut), so at most 2r + 1 parts for r reflex corners and
 * one part for a convex polygon.  Part k has sizes[k] corners, listed in corners[] after those
 * of parts 0..k-1, as input indices, counter-clockwise about the normal.  No corner of a part
 * turns right; some may be straight where two parts merged along a row of corners (the
 * spiral drops them).  corners needs SHATTER_MAX_PART_CORNERS(n) entries and sizes
 * SHATTER_MAX_PARTS(n).  A polygon with less than 3 corners left after dropping the
 * degenerate ones has 0 parts.  NPSOFF_ERR_ARGUMENT when two edges cross or touch (every pair
 * is tested, O(n^2)), or for a bad point or normal; NPSOFF_ERR_NOMEM. */
npsoff_status shatter_convex_split(const double (*pts)[3], size_t n, const double normal[3],
                                   uint32_t *corners, uint32_t *sizes, size_t *nparts);

/* The paper's shards of a convex polygon: snip a corner, skip the next, snip the one after,
 * round and round the shrinking polygon (a spiral inwards, each cut beside a corner that was
 * kept), until the last quadrangle is cut in two: m - 2 triangles for m corners (after the
 * degenerate ones are dropped), every one of non-zero area, counter-clockwise about the
 * normal, as input indices into tris (room for SHATTER_MAX_PARTS(n)).
 *
 * No two triangles that share an edge are congruent (sorted side lengths equal within 1e-8
 * relative): where the spiral's next cut would make such a pair, the next corner round is
 * cut instead, backtracking when a ring runs out of choices.  Two cases cannot be helped and
 * keep the plain spiral: a parallelogram (both of its diagonals cut it into congruent halves),
 * and a polygon whose search would take more than SHATTER_SPIRAL_BUDGET(n) cuts (none is
 * known: lattice polygons, regular ones up to 400 corners and random ones all need fewer than
 * 3 m), which bounds the time on any input.  Deterministic.  NPSOFF_ERR_ARGUMENT when the
 * polygon is not convex (or winds round more than once).  NPSOFF_ERR_NOMEM. */
npsoff_status shatter_spiral(const double (*pts)[3], size_t n, const double normal[3], uint32_t (*tris)[3],
                             size_t *ntris);

#define SHATTER_SPIRAL_BUDGET(n) (64 * (size_t)(n) + 1024)

/* shatter_spiral with the search's budget of cuts given (for tests: 0 is the plain spiral). */
npsoff_status shatter_spiral_search(const double (*pts)[3], size_t n, const double normal[3], size_t budget,
                                    uint32_t (*tris)[3], size_t *ntris);

/* A growing list of triangles (corner points), for shatter_refine. */
typedef struct shatter_tris {
    double (*t)[3][3];
    size_t count, cap;
} shatter_tris;

void shatter_tris_release(shatter_tris *list); /* frees and empties; the struct is reusable */

#define SHATTER_MAX_SHARDS 65536 /* pieces from one triangle or one polygon */

/* Appends to list the pieces of one triangle split in two at the midpoint of its longest
 * edge (the first of equal ones, in the order p0p1, p1p2, p2p0), and so on, until no piece's
 * longest edge is longer than max_edge (> 0; INFINITY appends the triangle whole).  Pieces keep
 * the triangle's winding; the order is deterministic.  Longest-edge bisection halves the area
 * at every cut and never makes a piece's smallest angle less than half the triangle's.
 * NPSOFF_ERR_LIMIT when more than SHATTER_MAX_SHARDS pieces would be needed; on any failure
 * the list is as it was.  NPSOFF_ERR_ARGUMENT, NPSOFF_ERR_NOMEM. */
npsoff_status shatter_refine(const double tri[3][3], double max_edge, shatter_tris *list);

/* ---- shards ---- */

/* How a polygon breaks. */
typedef struct shatter_def {
    shatter_blast blast;
    double duration; /* s, >= 0: how long the blast presses on each shard */
    double mass;     /* kg, > 0: the polygon's mass, shared among its shards */
    double max_edge; /* m, > 0: no shard's longest edge is longer; INFINITY: no limit */
} shatter_def;

#define SHATTER_MAX_EDGE 1.0 /* m: the default max_edge */

/* The default blast, duration 0.1 s (force_duration's default), mass 1, max_edge SHATTER_MAX_EDGE. */
shatter_def shatter_default_def(void);

/* One shard: a small triangular body.  Its push is the pressure of the blast on the shard
 * itself (shatter_pressure on its triangle: nearer shards are pushed harder). */
typedef struct shatter_shard {
    double p[3][3]; /* corners, counter-clockwise about normal */
    double area;    /* m^2 */
    double centroid[3];
    double normal[3];   /* unit: the triangle's own, which is the polygon's when planar */
    double mass;        /* kg: def->mass * area / (sum of the shards' areas) */
    double pressure;    /* N/m^2 on this shard */
    double force[3];    /* N: pressure * area along the push, while the blast lasts */
    double impulse[3];  /* N s: force * duration */
    double velocity[3]; /* m/s: impulse / mass, to add to the polygon's own velocity */
} shatter_shard;

/* Breaks a polygon: convex parts, the spiral of each, each triangle refined to max_edge, and
 * every shard's mass and push.  *shards is allocated with common_malloc (free it with common_free;
 * NULL when *count is 0, which a degenerate polygon gives).  NPSOFF_ERR_ARGUMENT (bad def, or
 * as the functions above), NPSOFF_ERR_LIMIT (more than SHATTER_MAX_SHARDS shards),
 * NPSOFF_ERR_NOMEM; on failure *shards is NULL and *count 0. */
npsoff_status shatter_polygon(const double (*pts)[3], size_t n, const double normal[3],
                              const shatter_def *def, shatter_shard **shards, size_t *count);

#endif
