/* contact.h - contact and collisions in the runtime: collision shapes, static objects and the
 * ground, the contacts of each step (begin, persist, end), ray casts and overlap tests.  Part of
 * libnpsoffrt.a.  docs/contact.md explains the broadphase, the narrowphase, the solver, how two
 * objects' elasticities and frictions combine, sleep, continuous collision, impact damage and
 * what the tests show.
 *
 * An object collides when it has a collision shape.  An object made from an IR takes the
 * file's (collision_shape, friction, static: formats/npsoff.md section 7); one made by hand has
 * none until npsoff_object_set_collision gives it one.  Contact is on in every environment; it
 * costs nothing until an object has a shape (npsoff_env_set_contact turns it off).
 *
 * Conventions as runtime.h: SI, world frame unless a name says otherwise, handles by value.
 * The shapes are given in the object frame and move with the object. */
#ifndef NPSOFF_CONTACT_H
#define NPSOFF_CONTACT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "ir.h"
#include "runtime.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- the environment's contact settings ---- */

typedef struct npsoff_contact_def {
    bool enabled;        /* false: nothing collides (shapes are kept) */
    double bounce_speed; /* m/s: an impact slower than this does not bounce (it rests) */
    double sleep_speed;  /* m/s: a body whose every point moves slower than this ... */
    double sleep_time;   /* s: ... for this long, while it touches something, sleeps */
    double slop;         /* m: the penetration left for the next step to settle; deeper is pushed out */
    double push_speed;   /* m/s: the fastest a penetration is pushed out */
    /* >= 0, dimensionless: a sphere or ellipsoid meets a torque against its turning on what it
     * touches of at most this times its lever times the normal force (docs/contact.md 5); a
     * sphere rolling on a level floor stops after 7 v^2 / (10 c g).  0: it rolls for ever. */
    double rolling_resistance;
    unsigned velocity_iterations; /* of the resting-contact solver, per step (>= 1) */
    unsigned position_iterations; /* of the penetration pass, per step (>= 1) */
    bool continuous;              /* continuous collision for fast bodies against what does not move */
    bool damage;                  /* impacts fire the deforming-force machinery (docs/contact.md 8) */
    double impact_duration;       /* s, > 0: how long an impact presses, for its pressure */
} npsoff_contact_def;

/* The defaults of include/npsoff/defaults.def (contact_*): on, 0.01 m/s, 0.05 m/s for 0.5 s,
 * 1e-4 m, 2 m/s, rolling resistance 0.01, 10 and 4 iterations, continuous, damage, 0.01 s.
 * velocity_iterations is the least number of sweeps: up to twice as many run while a sweep
 * still changes a normal velocity by more than 1e-3 m/s (docs/contact.md 5). */
npsoff_contact_def npsoff_contact_default_def(void);

/* Validated as a whole (NPSOFF_ERR_ARGUMENT names the field; nothing changes).  Turning contact
 * off forgets the contacts (their end is not reported) and wakes what slept. */
npsoff_status npsoff_env_set_contact(npsoff_env *env, const npsoff_contact_def *def);
npsoff_status npsoff_env_get_contact(const npsoff_env *env, npsoff_contact_def *out);

/* ---- collision shapes ---- */

typedef struct npsoff_collision_def {
    npsoff_shape_type shape;
    double center[3];      /* object frame: the centre of a sphere, box or ellipsoid */
    double radius;         /* sphere, m > 0 */
    double half_extent[3]; /* box and ellipsoid: half lengths along the object's X, Y, Z, > 0 */
    /* NPSOFF_SHAPE_HULL: the convex hull of these points (object frame) is taken; copied. */
    const double (*points)[3];
    size_t npoints;
    /* NPSOFF_SHAPE_POLYGONS (static objects only): triangles on a vertex pool, object frame;
     * copied.  triangle_polygon (may be NULL) names the polygon of the object's IR each came
     * from: contacts and ray hits report it, impact damage breaks it, and a broken polygon's
     * triangles stop colliding. */
    const double (*vertices)[3];
    size_t nvertices;
    const uint32_t (*triangles)[3];
    size_t ntriangles;
    const uint32_t *triangle_polygon;
    /* NPSOFF_SHAPE_PLANE (static only): the plane y = 0 of the object frame, solid below it
     * (its -Y side). */
    double friction; /* Coulomb's coefficient, >= 0, for sticking and sliding alike */
    bool is_static;  /* immovable (terrain, walls): it never moves, forces and the
                        step leave it, and it has no mass for contacts */
    /* A pair collides when (a.category & b.mask) != 0 and (b.category & a.mask) != 0. */
    uint32_t category, mask;
} npsoff_collision_def;

/* No shape, the default friction (defaults.def), not static, category 1, mask all. */
npsoff_collision_def npsoff_collision_default_def(void);

/* The collision of an object made from ir, as npsoff_env_add_ir gives it: the file's shape
 * (the bounding sphere, box or ellipsoid of the IR's physics; the hull of its vertices; its
 * polygons as triangles, each naming its polygon), friction and static flag.  Pointers point
 * into ir (hull points, vertices) or are NULL; polygons need a triangle array, so for them the
 * call allocates: *owned (free it with npsoff_collision_def_release) holds the triangles.
 * NPSOFF_ERR_NOMEM.  Without a shape (NPSOFF_SHAPE_NONE) nothing is allocated. */
npsoff_status npsoff_collision_def_from_ir(const npsoff_ir *ir, npsoff_collision_def *out);
void npsoff_collision_def_release(npsoff_collision_def *def);

/* Gives the object its shape (NPSOFF_SHAPE_NONE removes it), friction and static flag,
 * checked first: a size that is not positive and finite, a hull of fewer than four points not
 * in one plane, a polygons shape or plane on an object that is not static, a triangle index
 * out of range are NPSOFF_ERR_ARGUMENT, and nothing changes.  A static object stops where it
 * is (its velocities become 0); one made dynamic again starts at rest.  NPSOFF_ERR_NOMEM. */
npsoff_status npsoff_object_set_collision(npsoff_env *env, npsoff_object_id id,
                                          const npsoff_collision_def *def);
/* Its shape's parameters (points, vertices and triangles are NULL: the runtime keeps its own). */
npsoff_status npsoff_object_get_collision(const npsoff_env *env, npsoff_object_id id,
                                          npsoff_collision_def *out);

/* A ground plane at height y (world), as a static object named "ground" with a plane shape,
 * elasticity 1 and friction 1: since two objects' values combine as the smaller one
 * (docs/contact.md 5), an object on the ground bounces and slides with its own values, as it
 * does on a position bound. */
npsoff_status npsoff_env_add_ground(npsoff_env *env, double y, npsoff_object_id *out);

/* ---- the contacts of the last step ---- */

typedef enum npsoff_contact_state {
    NPSOFF_CONTACT_BEGIN = 0,   /* touching now, not at the end of the step before */
    NPSOFF_CONTACT_PERSIST = 1, /* touching then and now */
    NPSOFF_CONTACT_END = 2      /* touching then, not now (or one of them went away) */
} npsoff_contact_state;

typedef struct npsoff_contact_point {
    double point[3];   /* world, on the surface of b */
    double normal[3];  /* unit, world, from a towards b */
    double separation; /* m at the end of the step; negative: penetration */
    double impulse;    /* N s: the normal impulse this step (impact and resting) */
} npsoff_contact_point;

/* One pair of objects in contact, a before b in creation order. */
typedef struct npsoff_contact {
    npsoff_object_id a, b; /* b may be a static object (the ground); handles may be stale for END */
    npsoff_contact_state state;
    double time;                   /* s: environment time of the impact (BEGIN), else of the step's end */
    double point[3];               /* world: the points' centre, weighted by their impulses */
    double normal[3];              /* unit, from a towards b (the deepest point's) */
    double impulse;                /* N s: the sum of the points' normal impulses this step */
    double friction[3];            /* N s: the friction impulse on a this step */
    double speed;                  /* m/s: the approach speed at impact (0 when resting) */
    double separation;             /* m: the deepest point's, at the end of the step */
    uint32_t polygon_a, polygon_b; /* the polygon touched of a polygons shape, else NPSOFF_NONE */
    uint32_t first_point, npoints; /* into the view's points (0 points for END) */
    bool asleep;                   /* both sleep (or one sleeps and the other does not move) */
} npsoff_contact;

typedef struct npsoff_contact_view {
    const npsoff_contact *contacts;
    size_t count;
    const npsoff_contact_point *points;
    size_t npoints;
} npsoff_contact_view;

/* Every pair touching at the end of the last step (BEGIN, PERSIST, sleeping pairs included)
 * and every pair that stopped touching in it (END), ordered by (a, b).  Valid until the next
 * step or change to the environment.  Zero contacts before the first step. */
npsoff_status npsoff_env_contacts(const npsoff_env *env, npsoff_contact_view *out);

typedef struct npsoff_contact_stats {
    size_t colliders, static_colliders;
    size_t pairs;    /* broadphase pairs of the last step */
    size_t touching; /* pairs touching at its end */
    size_t points;
    size_t impacts; /* points that hit (bounced or stopped) in it */
    size_t islands, sleeping_bodies;
    size_t continuous;     /* bodies moved back to their time of impact by continuous collision */
    uint64_t damage_fired; /* impacts that fired the deforming machinery, since creation */
    unsigned colors;       /* slabs the solver's sweeps ran in, one a thread (1: one thread) */
    unsigned rest_sweeps;  /* sweeps of the resting solve in the last step (docs/contact.md 5) */
    unsigned push_sweeps;  /* sweeps of the position pass in the last step */
    size_t manifolds;      /* the solver's manifolds in the last step (asleep or not) */
    size_t rest_visits;    /* manifolds visited by its resting sweeps (at most manifolds x rest_sweeps) */
} npsoff_contact_stats;

void npsoff_env_contact_stats_get(const npsoff_env *env, npsoff_contact_stats *out);

/* ---- queries ---- */

/* Which objects a query sees: those whose category & mask is not 0, except `ignore`. */
typedef struct npsoff_query_filter {
    uint32_t mask;           /* 0 is taken as all */
    npsoff_object_id ignore; /* null: none */
} npsoff_query_filter;

typedef struct npsoff_ray_hit {
    npsoff_object_id object;    /* null when nothing was hit */
    double distance;            /* m from the origin along the unit direction */
    double point[3], normal[3]; /* world; the normal faces the ray */
    uint32_t polygon;           /* the polygon of a polygons shape hit, else NPSOFF_NONE */
} npsoff_ray_hit;

/* The first shape a ray from origin along direction (any non-zero length) meets within
 * max_distance (> 0, may be INFINITY); of two at the same distance, the earlier shape.  Both
 * queries test every shape in turn (docs/contact.md 9).  A ray that starts inside a shape hits it at distance
 * 0 with the normal -direction.  Sleeping and static objects count; frozen ones do not.  filter may be NULL.
 * NPSOFF_OK with hit->object null when nothing is hit. */
npsoff_status npsoff_env_ray_cast(const npsoff_env *env, const double origin[3], const double direction[3],
                                  double max_distance, const npsoff_query_filter *filter,
                                  npsoff_ray_hit *hit);

/* The objects whose shapes overlap the shape of def (its sphere, box, ellipsoid or hull) placed
 * at position with orientation q (w, x, y, z; NULL: none), in the order of their collision
 * shapes' creation (as npsoff_env_contacts orders pairs).  Two calls as
 * npsoff_object_triangles: *count is always the number overlapping, at most capacity are
 * written, NPSOFF_ERR_LIMIT when they did not all fit. */
npsoff_status npsoff_env_overlap(const npsoff_env *env, const npsoff_collision_def *def,
                                 const double position[3], const double q[4],
                                 const npsoff_query_filter *filter, npsoff_object_id *out, size_t capacity,
                                 size_t *count);

#ifdef __cplusplus
}
#endif
#endif
