/* ir.h - the compiled form of an NPSOFF object: names resolved, every value in SI, every
 * default filled in, and a record of which values offc computed rather than read.
 * Units: metres, kilograms, newtons, seconds, radians.  Axes as in the paper: X longitudinal,
 * Y vertical, Z lateral.  The structures are plain data; the IR owns all its memory. */
#ifndef NPSOFF_IR_H
#define NPSOFF_IR_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "npsoff.h"

#ifdef __cplusplus
extern "C" {
#endif

#define NPSOFF_NONE UINT32_MAX /* "no material", "no texture": an absent index */

/* Which physics values were computed (bit set in npsoff_physics.computed). */
typedef enum npsoff_computed {
    NPSOFF_COMPUTED_MASS = 1u << 0,
    NPSOFF_COMPUTED_CENTER_OF_MASS = 1u << 1,
    NPSOFF_COMPUTED_INERTIA = 1u << 2,
    NPSOFF_COMPUTED_BOUNDING_SPHERE = 1u << 3,
    NPSOFF_COMPUTED_BOUNDING_BOX = 1u << 4,
    NPSOFF_COMPUTED_VIEWPOINT = 1u << 5,
    NPSOFF_COMPUTED_ELASTICITY = 1u << 6,
    NPSOFF_COMPUTED_DENSITY = 1u << 7, /* not stated: the default, or mass_amount over the volume weighed */
    /* Left out, so computed at run time for each bendable polygon (see npsoff_physics). */
    NPSOFF_COMPUTED_BEND_STIFFNESS = 1u << 8,
    NPSOFF_COMPUTED_BEND_DAMPING = 1u << 9,
    /* Left out, the friction is the default (defaults.def).  Not in the .offb physics record
     * but in its contact section (offb.md 7.17). */
    NPSOFF_COMPUTED_FRICTION = 1u << 10,
    /* Left out, the collision shape is the tighter bounding volume (npsoff_default_shape), or
     * none for an object without one.  Not in the .offb physics record but in its file flags
     * (offb.md 4, NPSOFF_OFFB_FILE_SHAPE_COMPUTED). */
    NPSOFF_COMPUTED_COLLISION_SHAPE = 1u << 11
} npsoff_computed;

/* The units the file declared (as written), and their factors to SI. */
typedef struct npsoff_units {
    char length[64], force[64], mass[64], angle[64], time[64];
    double length_to_si, force_to_si, mass_to_si, angle_to_si, time_to_si;
    bool declared; /* the file had a defunits block */
} npsoff_units;

/* An object's collision shape (docs/contact.md).  Stable values: stored in files. */
typedef enum npsoff_shape_type {
    NPSOFF_SHAPE_NONE = 0,      /* it collides with nothing */
    NPSOFF_SHAPE_SPHERE = 1,    /* its bounding sphere */
    NPSOFF_SHAPE_BOX = 2,       /* its bounding box (bv_longitude, bv_vertical, bv_latitude) */
    NPSOFF_SHAPE_ELLIPSOID = 3, /* the ellipsoid inscribed in its bounding box */
    NPSOFF_SHAPE_HULL = 4,      /* the convex hull of its vertices */
    NPSOFF_SHAPE_POLYGONS = 5,  /* its polygons themselves (static objects: terrain, buildings) */
    NPSOFF_SHAPE_PLANE = 6,     /* the plane y = 0 of its frame, solid below (static: a ground) */
    NPSOFF_SHAPE_COUNT
} npsoff_shape_type;

typedef struct npsoff_physics {
    /* Initial state and bounds.  Location bounds are relative to the initial location;
     * the others are absolute.  An unbounded component is -INFINITY / +INFINITY. */
    double location[3], location_lower[3], location_upper[3];
    double orientation[3], orientation_lower[3], orientation_upper[3]; /* roll, yaw, pitch */
    double linear[3], linear_lower[3], linear_upper[3];                /* object frame */
    double angular[3], angular_lower[3], angular_upper[3];
    /* Mass properties. */
    double mass;
    double density; /* the object's: stated, or mass over what is weighed, or the default */
    double center_of_mass[3];
    /* About the centre of mass, object axes: I = integral of (|r|^2 1 - r r^T) dm, so the
     * off-diagonal entries are the negated products of inertia, inertia[0][1] = -integral x y dm
     * (formats/npsoff.md section 7.2).  Always positive definite in a compiled IR. */
    double inertia[3][3];
    double elasticity;
    /* The damped spring that pulls a bent polygon's point of impact back: stiffness k_s (N/m)
     * and damping k_d (N s/m).  Left out, each is 0 here with its computed bit set, and the
     * runtime computes it for each bendable polygon from the mass m_p its point of impact
     * carries (the polygon's area share of the mass): k_s = m_p (2 pi 10 Hz)^2,
     * k_d = 2 sqrt(k_s m_p), a spring critically damped at 10 Hz (npsoff_default.bend_frequency
     * and .bend_damping_ratio, defaults.h). */
    double bend_stiffness, bend_damping;
    /* Geometry measures (always computed). */
    double volume;       /* of the closed solids and the primitives' exact solids */
    double surface_area; /* of the polygons drawn */
    bool closed;         /* every polygon set forms a closed, consistently wound surface */
    /* Bounding volumes: an enclosing sphere and the axis-aligned box, of what is drawn and what
     * is weighed (primitives' exact solids, the stand-in sphere of an object with nothing to
     * weigh).  The bv_* extents are the box's full lengths along X (longitude), Y (vertical),
     * Z (latitude). */
    double sphere_center[3], sphere_radius;
    double box_min[3], box_max[3];
    double bv_longitude, bv_vertical, bv_latitude;
    double viewpoint[3];
    /* Contact (docs/contact.md): the collision shape (NONE in an IR made before contact
     * existed), Coulomb's friction coefficient, and whether the object is immovable. */
    npsoff_shape_type collision_shape;
    double friction;
    bool is_static;
    uint32_t computed; /* npsoff_computed bits */
    /* The DIS entity type (dis_entity_type, formats/npsoff.md section 7.4; docs/dis.md): kind,
     * domain, country, category, subcategory, specific, extra.  Each is 0 .. 255 but the
     * country, 0 .. 65535; all 0 ("other") when the file leaves it out. */
    uint16_t dis_entity_type[7];
} npsoff_physics;

typedef enum npsoff_force_type { NPSOFF_NON_DEFORMING = 0, NPSOFF_DEFORMING = 1 } npsoff_force_type;

typedef struct npsoff_force {
    const char *name;
    npsoff_force_type type;
    double origin[3], origin_low[3], origin_high[3]; /* object frame */
    double direction[3];                             /* unit */
    double magnitude, magnitude_low, magnitude_high; /* +-INFINITY when unconstrained */
    double duration;                                 /* deforming forces */
    bool asleep;
} npsoff_force;

typedef enum npsoff_global_type {
    NPSOFF_GRAVITY = 0,
    NPSOFF_CONSTANT = 1,
    NPSOFF_DRAG = 2
} npsoff_global_type;

typedef struct npsoff_global_force {
    const char *name;
    npsoff_global_type type;
    double direction[3];   /* world frame, unit */
    double magnitude;      /* constant: newtons */
    double acceleration;   /* gravity: m/s^2 */
    double linear_drag;    /* drag: N s/m */
    double quadratic_drag; /* drag: N s^2/m^2 */
    bool asleep;
} npsoff_global_force;

typedef struct npsoff_material {
    const char *name;
    double emission[3], ambient[3], diffuse[3], specular[3];
    double shininess, alpha;
} npsoff_material;

typedef struct npsoff_light {
    const char *name;
    double color[3], ambient[3];
    double position[4]; /* x y z w (metres when w != 0) */
    double spot_direction[3];
    double spot_exponent, spot_cutoff; /* cutoff in radians; pi means no spot */
} npsoff_light;

typedef struct npsoff_lmodel {
    const char *name;
    double ambient[3];
    bool local_viewer, two_side;
    double attenuation[3]; /* constant, linear (1/m), quadratic (1/m^2) */
} npsoff_lmodel;

typedef struct npsoff_texture {
    const char *name;
    const char *file;
} npsoff_texture;

typedef struct npsoff_control {
    const char *name;
    double translation[3], translation_lower[3], translation_upper[3];
    double rotation[3], rotation_lower[3], rotation_upper[3];
} npsoff_control;

/* The component of its control a mapping's key poses follow.  Stable values: stored in files. */
typedef enum npsoff_key_axis {
    NPSOFF_KEY_NONE = 0,      /* no keys: the matrices apply */
    NPSOFF_KEY_ROT_ROLL = 1,  /* rotation about X */
    NPSOFF_KEY_ROT_YAW = 2,   /* rotation about Y */
    NPSOFF_KEY_ROT_PITCH = 3, /* rotation about Z */
    NPSOFF_KEY_TRANS_X = 4,
    NPSOFF_KEY_TRANS_Y = 5,
    NPSOFF_KEY_TRANS_Z = 6
} npsoff_key_axis;

/* A key pose: when the control's component equals value, the force acts at origin with force
 * vector `vector` (absolute, object frame).  Between keys both are interpolated linearly;
 * outside the first and last key they stay at that key's. */
typedef struct npsoff_mapping_key {
    double value;     /* radians (a rotation key) or metres (a translation key) */
    double origin[3]; /* metres */
    double vector[3]; /* newtons */
} npsoff_mapping_key;

typedef struct npsoff_mapping {
    const char *name;
    uint32_t control;                                      /* index into controls */
    uint32_t force;                                        /* index into forces */
    double rot_to_force_origin[9], rot_to_force_vector[9]; /* row-major 3x3 */
    double trans_to_force_origin[9], trans_to_force_vector[9];
    /* A keyed mapping (its matrices all zero): ir->keys[first_key .. first_key + nkeys - 1],
     * at least two, values strictly increasing; each keyed mapping's keys follow the previous
     * one's.  A matrix mapping: key_axis NONE, first_key and nkeys 0. */
    npsoff_key_axis key_axis;
    uint32_t first_key, nkeys;
} npsoff_mapping;

/* Where a polygon came from. */
typedef enum npsoff_poly_source {
    NPSOFF_FROM_DEFPOLY = 0,  /* a defpoly statement */
    NPSOFF_FROM_MESH = 1,     /* a face of defpmesh number `group` */
    NPSOFF_FROM_PRIMITIVE = 2 /* the tessellation of primitive number `group` */
} npsoff_poly_source;

typedef struct npsoff_polygon {
    uint32_t first, count;                     /* corners[first .. first + count - 1] index vertices */
    uint32_t material, texture, light, lmodel; /* state in force, or NPSOFF_NONE */
    double normal[3];                          /* unit, outward (as stated for defpoly, else computed) */
    double break_threshold, bend_threshold;    /* N/m^2; INFINITY when not set */
    npsoff_poly_source source;
    uint32_t group; /* mesh or primitive index */
    uint32_t line;  /* source line of its statement or face, for diagnostics */
} npsoff_polygon;

typedef struct npsoff_line {
    uint32_t first, count; /* corners, as for polygons */
    uint32_t material;
    uint32_t line;
} npsoff_line;

typedef enum npsoff_primitive_type {
    NPSOFF_CYLINDER = 0,
    NPSOFF_CONE = 1,
    NPSOFF_SPHERE = 2,
    NPSOFF_BOX = 3
} npsoff_primitive_type;

typedef struct npsoff_primitive {
    const char *name; /* or NULL */
    npsoff_primitive_type type;
    double radius, height;
    double size[3];
    double center[3], axis[3], orientation[3];
    uint32_t quality;
    uint32_t material, texture;
    double break_threshold, bend_threshold;
    uint32_t first_polygon, npolygons; /* its tessellation */
} npsoff_primitive;

typedef struct npsoff_mesh {
    const char *name; /* or NULL */
    uint32_t first_polygon, npolygons;
} npsoff_mesh;

typedef struct npsoff_ir {
    const char *path;
    npsoff_units units;
    npsoff_physics physics;
    const char *physics_name; /* the defphysics block's name, or NULL */

    npsoff_force *forces;
    size_t nforces;
    npsoff_global_force *global_forces;
    size_t nglobal_forces;
    npsoff_material *materials;
    size_t nmaterials;
    npsoff_light *lights;
    size_t nlights;
    npsoff_lmodel *lmodels;
    size_t nlmodels;
    npsoff_texture *textures;
    size_t ntextures;
    npsoff_control *controls;
    size_t ncontrols;
    npsoff_mapping *mappings;
    size_t nmappings;
    npsoff_mapping_key *keys;
    size_t nkeys; /* every mapping's keys, mapping by mapping */

    /* Geometry on one vertex pool: vertices shared between polygons are stored once. */
    double (*vertices)[3];
    size_t nvertices;
    uint32_t *corners;
    size_t ncorners;
    npsoff_polygon *polygons;
    size_t npolygons;
    npsoff_line *lines;
    size_t nlines;
    npsoff_mesh *meshes;
    size_t nmeshes;
    npsoff_primitive *primitives;
    size_t nprimitives;

    /* The memory behind all of this, and how to give it back: the compiler and the binary
     * loader (which may point into a mapped file) each set their own. */
    void *internal;
    void (*release)(struct npsoff_ir *ir);
} npsoff_ir;

/* Frees an IR however it was made (compiled or loaded).  NULL is harmless. */
void npsoff_ir_free(npsoff_ir *ir);

/* The collision shape 'collision_shape bounds' stands for (formats/npsoff.md 7.5): the tighter of its
 * bounding sphere (sphere_radius) and its bounding box (box_min, box_max), by volume, the sphere on a tie;
 * the sphere when the box is flat in some direction; NPSOFF_SHAPE_NONE when the sphere is not positive and
 * finite either (an object without geometry).  The compiler's defaults and the binary loader both call it. */
npsoff_shape_type npsoff_default_shape(const npsoff_physics *physics);

/* The corners of polygon p of ir, or NULL when it has fewer than 3 or one out of range (of the
 * corner array or of the vertices): a polygon the runtime gives no triangles, never hits and
 * that the Mover Tool draws as nothing. */
const uint32_t *npsoff_polygon_corners(const npsoff_ir *ir, const npsoff_polygon *p);
/* The word of collision_shape ("none", "sphere", "box", "ellipsoid", "hull", "polygons",
 * "plane"), NULL for a value outside the enum; and back, NPSOFF_SHAPE_COUNT for no such word. */
const char *npsoff_shape_name(npsoff_shape_type shape);
npsoff_shape_type npsoff_shape_from_name(const char *name);

#ifdef __cplusplus
}
#endif
#endif
