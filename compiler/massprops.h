/* massprops.h - mass properties, bounding volumes and tessellation of NPSOFF geometry.
 * Pure geometry over plain arrays, in SI, for unit density: the IR pass scales by the
 * density or to a given mass.  Knows nothing of the AST or of diagnostics. */
#ifndef OFFC_MASSPROPS_H
#define OFFC_MASSPROPS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* Mass properties of a body of density 1: mass == volume (or area, for a shell).
 * The inertia is the standard tensor I = integral of (|r|^2 1 - r r^T) dm, r from the centre
 * of mass: the diagonal holds the moments Ixx = integral (y^2 + z^2) dm, ..., and the
 * off-diagonal the products of inertia negated, inertia[0][1] = -Pxy = -integral x y dm:
 *     [[ Ixx, -Pxy, -Pxz],
 *      [-Pxy,  Iyy, -Pyz],
 *      [-Pxz, -Pyz,  Izz]]  */
typedef struct mp_props {
    double mass;
    double com[3];        /* centre of mass */
    double inertia[3][3]; /* about the centre of mass, axes of the object frame */
} mp_props;

/* A set of polygons sharing one vertex pool: polygon i has count[i] corners, listed in
 * corners[first[i] .. first[i] + count[i] - 1] as indices into verts.  With stride (bytes; 0
 * means packed arrays), polygon i's first and count are stride * i bytes on from first and
 * count: they may be fields of an array of records, such as the IR's polygons. */
typedef struct mp_mesh {
    const double (*verts)[3];
    size_t nverts;
    const uint32_t *corners;
    const uint32_t *first;
    const uint32_t *count;
    size_t npolys;
    size_t stride;
} mp_mesh;

typedef enum mp_closure {
    MP_CLOSED = 0,   /* every edge in exactly two polygons, in opposite directions */
    MP_OPEN,         /* an edge used by one polygon only (a hole) */
    MP_NON_MANIFOLD, /* an edge used by more than two polygons */
    MP_INCONSISTENT  /* an edge traversed twice in the same direction (a flipped face) */
} mp_closure;

typedef struct mp_solid {
    mp_closure closure;
    uint32_t bad_edge[2]; /* the first offending edge (vertex indices), when not closed */
    size_t bad_poly;      /* a polygon using it */
    double volume;        /* signed volume: negative when the surface faces inward */
    double area;          /* total surface area */
    mp_props solid;       /* valid when closed: the exact solid integral */
    mp_props shell;       /* always: a thin shell of unit areal density over the surface */
} mp_solid;

/* Analyses a polygon set: closure, signed volume, area, the solid integrals (divergence
 * theorem over signed tetrahedra from the mean of the corners, so far-off objects keep
 * precision) and the shell model (each fan triangle an exact thin lamina).  Polygons are
 * fanned from their first corner; a non-convex planar polygon still integrates exactly, its
 * fan triangles signed against its Newell normal.  Returns false only when memory runs out.
 *
 * The first offending edge is the first bad one met walking the polygons in order, each from
 * its first corner; bad_edge is as that polygon walks it and bad_poly is that polygon.  When
 * closed, bad_edge and bad_poly are 0.  Edges between a corner and a repeat of it next to
 * it are skipped.  Indices must be below nverts and first/count within corners; a polygon
 * with an index past nverts is left out of everything (so its neighbours read as open).
 * Polygons of fewer than 3 corners take part in closure only.
 *
 * When not closed, volume is 0 and solid is all zero.  When closed and inward-facing, solid
 * carries the sign of the volume throughout (mass < 0, inertia negated, com right):
 * mp_scale(&solid, -1) gives the body of the surface turned outward.  A closed surface that
 * encloses nothing (volume within rounding of 0, e.g. a polygon and its reverse) gets
 * volume 0, solid mass and inertia 0 and com at the reference point.  The shell of a
 * surface with no area likewise has its com at the reference point (the corners' mean). */
bool mp_analyse(const mp_mesh *mesh, mp_solid *out);
/* Working memory that one analysis leaves to the next, so its pages are faulted in once (a
 * fresh page costs the kernel more than the analysis spends on it).  Zero-initialised is
 * empty; one scratch is for one thread at a time. */
typedef struct mp_scratch {
    void *p;
    size_t size;
} mp_scratch;
/* At least size bytes of s (its contents are not kept), or NULL when memory runs out. */
void *mp_scratch_get(mp_scratch *s, size_t size);
void mp_scratch_release(mp_scratch *s);

/* The same on up to threads threads: the same bits whatever the number.  Every sum is taken
 * over fixed chunks of 65,536 polygons, each from zero, and the chunks added in order (so a
 * mesh of one chunk sums exactly as one loop over its polygons would); closure is split over
 * ranges of vertices, whose verdict does not depend on the split. */
bool mp_analyse_threads(const mp_mesh *mesh, unsigned threads, mp_scratch *scratch, mp_solid *out);

/* Analytic solids of density 1.  center is the base centre for cylinder and cone; axis is a
 * unit vector (base toward top/apex; it is normalised, and a zero axis means +Y); box
 * orientation is roll, yaw, pitch in radians.  The cone's centre of mass is h/4 up the axis. */
void mp_cylinder(double radius, double height, const double center[3], const double axis[3], mp_props *out);
void mp_cone(double radius, double height, const double center[3], const double axis[3], mp_props *out);
void mp_sphere(double radius, const double center[3], mp_props *out);
void mp_box(const double size[3], const double center[3], const double orientation[3], mp_props *out);

/* The sum of bodies (parallel-axis theorem); out may be one of the parts.  Masses that sum
 * to 0 put the centre at the plain mean of the parts' centres; n = 0 gives all zero. */
void mp_combine(const mp_props *parts, size_t n, mp_props *out);
/* Scales a body's mass (and inertia) by factor. */
void mp_scale(mp_props *p, double factor);

/* The smallest sphere enclosing the points (Welzl's algorithm, deterministic order).  The
 * radius is the measured distance to the farthest point, so every point is inside.  n = 0
 * gives radius 0 at the origin.  Never fails: without memory for its working copy it runs a
 * slower form of the same algorithm in place. */
void mp_bounding_sphere(const double (*pts)[3], size_t n, double center[3], double *radius);
/* The same with its working copy in scratch (NULL: its own). */
void mp_bounding_sphere_scratch(const double (*pts)[3], size_t n, mp_scratch *scratch, double center[3],
                                double *radius);

/* The rotation matrix of (roll, yaw, pitch) about (X, Y, Z), radians: R = Ry(yaw) Rz(pitch) Rx(roll),
 * column vectors, object to parent. */
void mp_rotation(const double rpy[3], double r[3][3]);

/* Tessellation of primitives into at most `quality` polygons, outward-wound (counter-clockwise
 * seen from outside), each planar, appended to the caller's arrays through the callback.
 * Neighbouring polygons share exact vertex coordinates, so the result is a closed surface.
 * Cylinder: quality - 2 side quads and 2 caps; cone: quality - 1 side triangles and a base;
 * sphere: a UV sphere of stacks * slices <= quality polygons, poles +Y and -Y as triangle
 * fans; box: 6 quads.  A quality below the minimum (5, 4, 8, 6) is raised to it.  Returns
 * false when the callback fails or memory runs out (the polygons emitted so far stay). */
typedef bool (*mp_emit_fn)(void *user, const double (*corners)[3], uint32_t n);
bool mp_tessellate_cylinder(double radius, double height, const double center[3], const double axis[3],
                            uint32_t quality, mp_emit_fn emit, void *user);
bool mp_tessellate_cone(double radius, double height, const double center[3], const double axis[3],
                        uint32_t quality, mp_emit_fn emit, void *user);
bool mp_tessellate_sphere(double radius, const double center[3], uint32_t quality, mp_emit_fn emit,
                          void *user);
bool mp_tessellate_box(const double size[3], const double center[3], const double orientation[3],
                       uint32_t quality, mp_emit_fn emit, void *user);

#endif
