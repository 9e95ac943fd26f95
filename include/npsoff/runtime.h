/* runtime.h - the simulation runtime: an environment of objects and forces, advanced in real
 * time.  Part of libnpsoffrt.a with load.h: it needs neither the compiler, flex, bison nor
 * UDUNITS-2.  docs/runtime.md explains the physics, the conventions and every decision.
 *
 * Conventions (formats/npsoff.md, section 6):
 * - SI throughout: metres, kilograms, newtons, seconds, radians.
 * - Axes: X longitudinal (forward), Y vertical (up), Z lateral; right-handed.
 * - An orientation triple is (roll, yaw, pitch), the rotations about (X, Y, Z).  The rotation
 *   taking object vectors to world vectors is R = R_Y(yaw) . R_Z(pitch) . R_X(roll).
 * - Linear and angular velocities, their bounds, force origins and directions are in the
 *   object frame unless a name says WORLD.  Position bounds are relative to the position the
 *   object was created with (or last given by NPSOFF_POSITION); the others are absolute.
 * - Unbounded is -INFINITY / +INFINITY.
 *
 * Objects and forces are addressed by value handles: an index and a generation, zero is null.
 * A handle to something destroyed is stale: every call taking it returns NPSOFF_ERR_STALE and
 * changes nothing.  Every call that takes a value rejects NaN, infinities where a finite value
 * is needed, non-positive masses and the like with NPSOFF_ERR_ARGUMENT, changing nothing.
 * Every refusal says what was refused, naming the field and its value: see
 * npsoff_runtime_error.
 *
 * Threads: an environment is not safe to call from two threads at once.  The step may use
 * worker threads of its own (npsoff_env_def.threads); results do not depend on their number. */
#ifndef NPSOFF_RUNTIME_H
#define NPSOFF_RUNTIME_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "ir.h"
#include "load.h"
#include "npsoff.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- what was refused ---- */

/* The detail of the most recent runtime call on this thread that returned a status other than
 * NPSOFF_OK (every call of this header that returns a status): one line naming the field
 * and the value it refused, e.g. "mass 0 kg: must be positive and finite" or "inertia (1, 1,
 * 100; 0, 0, 0) kg m^2 breaks the triangle inequality: ...".  Every failing call writes it
 * before it returns, so read it straight after the call that failed; calls that succeed leave
 * it as it was.  A buffer per thread, like errno (a refused npsoff_env_create has no
 * environment to hold it); never NULL, "" on a thread where nothing has failed.  The text is
 * for people: its wording may change, the statuses may not. */
const char *npsoff_runtime_error(void);

/* ---- handles ---- */

typedef struct npsoff_object_id {
    uint32_t index1, generation;
} npsoff_object_id; /* index + 1 */
typedef struct npsoff_force_id {
    uint32_t index1, generation;
} npsoff_force_id; /* a local force */
typedef struct npsoff_global_id {
    uint32_t index1, generation;
} npsoff_global_id; /* a global force */

#define NPSOFF_NULL_OBJECT ((npsoff_object_id){0, 0})
#define NPSOFF_NULL_FORCE ((npsoff_force_id){0, 0})
#define NPSOFF_NULL_GLOBAL ((npsoff_global_id){0, 0})

static inline bool npsoff_object_is_null(npsoff_object_id id) { return id.index1 == 0; }
static inline bool npsoff_force_is_null(npsoff_force_id id) { return id.index1 == 0; }
static inline bool npsoff_global_is_null(npsoff_global_id id) { return id.index1 == 0; }

/* ---- the environment ---- */

typedef enum npsoff_integrator {
    /* Classical fourth-order Runge-Kutta over position, velocity, orientation and angular
     * velocity.  The default: constant acceleration is reproduced exactly (to rounding) and a
     * torque-free body keeps its angular momentum to 1e-6 over 10,000 steps at dt = 0.01 s. */
    NPSOFF_INTEGRATOR_RK4 = 0,
    /* Semi-implicit (symplectic) Euler: velocities first, then positions with the new
     * velocities.  First order; the cheapest. */
    NPSOFF_INTEGRATOR_SEMI_IMPLICIT = 1,
    /* The paper's "modified Euler" exactly as printed: v1 = v0 + a dt, p1 = p0 + v1 dt +
     * a dt^2 / 2 (and the same for rotation).  Its position error is a dt^2 per step (it
     * overshoots constant acceleration); kept for comparison with the paper. */
    NPSOFF_INTEGRATOR_PAPER = 2,
    NPSOFF_INTEGRATOR_COUNT
} npsoff_integrator;

/* The instruction set the step's kernels run with (docs/runtime.md, "Vectorisation").  On
 * x86-64 each kernel is compiled for AVX-512, AVX2 and the SSE2 baseline, and every one
 * computes the same bits; a build without them (make NO_CLONES=1, another compiler or
 * processor) has one portable kernel, compiled for the compiler's default target. */
typedef enum npsoff_simd {
    NPSOFF_SIMD_AUTO = 0, /* the environment variable NPSOFF_SIMD if set (a name below, or
                             "auto"), else the widest this build and processor run */
    NPSOFF_SIMD_PORTABLE, /* "portable": the one kernel of a build without variants */
    NPSOFF_SIMD_SSE2,     /* "sse2": x86-64's baseline, two doubles a vector */
    NPSOFF_SIMD_AVX2,     /* "avx2": four doubles a vector (no fused multiply-add: the bits
                             would differ) */
    NPSOFF_SIMD_AVX512,   /* "avx512": AVX-512F, eight doubles a vector, one a block field */
    NPSOFF_SIMD_COUNT
} npsoff_simd;

/* "auto", "portable", "sse2", "avx2", "avx512"; "?" for a value out of range. */
const char *npsoff_simd_name(npsoff_simd simd);
/* Parses a name as printed by npsoff_simd_name; NPSOFF_ERR_NOT_FOUND if unknown. */
npsoff_status npsoff_simd_parse(const char *name, npsoff_simd *out);
/* Whether this build has the variant and this processor (and its operating system) runs it.
 * NPSOFF_SIMD_AUTO is always supported. */
bool npsoff_simd_supported(npsoff_simd simd);

/* The precision the step keeps the objects' state in (docs/runtime.md, "Single precision").
 * Double is the default and the reference; single is an explicit, opt-in choice for large
 * crowds, where the step is bound by memory bandwidth: the semi-implicit and RK4 kernels then
 * step float32 state (half the bytes a body-step) with float32 arithmetic, and the accuracy is
 * float32's (the bounds are documented and tested).  The API stays double: a getter returns the
 * float32 state converted exactly, a value set is kept as given until the next step rounds it. */
typedef enum npsoff_precision {
    NPSOFF_PRECISION_AUTO = 0, /* the environment variable NPSOFF_PRECISION if set ("double",
                                  "single" or "auto"), else double */
    NPSOFF_PRECISION_DOUBLE,   /* "double": float64 state and arithmetic (the default) */
    NPSOFF_PRECISION_SINGLE,   /* "single": float32 state and arithmetic in the vector kernels */
    NPSOFF_PRECISION_COUNT
} npsoff_precision;

/* "auto", "double", "single"; "?" for a value out of range. */
const char *npsoff_precision_name(npsoff_precision precision);
/* Parses a name as printed by npsoff_precision_name; NPSOFF_ERR_NOT_FOUND if unknown. */
npsoff_status npsoff_precision_parse(const char *name, npsoff_precision *out);

typedef struct npsoff_env_def {
    npsoff_integrator integrator;
    unsigned threads;       /* worker threads for the step: 0 = as many as pay (at most
                               the cores), 1 = the caller's thread only */
    size_t parallel_min;    /* split a step between the threads from this many moving
                               objects, and the contact solver's sweeps from this many
                               contact points; 0 = the runtime's break-evens (docs/runtime.md,
                               "Threads"; docs/contact.md 5) */
    size_t object_capacity; /* hints: storage reserved up front (0 = grow as needed) */
    size_t force_capacity;
    double shard_max_edge; /* m: the longest edge a shard of a broken polygon may have
                              (docs/deforming.md); 0 = half each object's bounding
                              radius, INFINITY = no limit (n - 2 shards per n-gon) */
    npsoff_simd simd;      /* the kernels' instruction set: AUTO (the default) reads the
                              environment variable NPSOFF_SIMD, else takes the widest.  A
                              variant this build or processor cannot run, in the field or the
                              variable, is NPSOFF_ERR_ARGUMENT: never a silent fallback */
    /* The state's precision: AUTO (the default) reads the environment variable
     * NPSOFF_PRECISION, else double; a name in the variable that is none is
     * NPSOFF_ERR_ARGUMENT. */
    npsoff_precision precision;
} npsoff_env_def;

npsoff_env_def npsoff_env_default_def(void);

typedef struct npsoff_env npsoff_env;

/* initialize_environment().  def may be NULL for the defaults. */
npsoff_status npsoff_env_create(const npsoff_env_def *def, npsoff_env **out);
/* Destroys the environment, its objects and forces, and the IRs it owns.  NULL is harmless. */
void npsoff_env_destroy(npsoff_env *env);

npsoff_status npsoff_env_set_integrator(npsoff_env *env, npsoff_integrator integrator);
npsoff_integrator npsoff_env_integrator(const npsoff_env *env);
const char *npsoff_integrator_name(npsoff_integrator integrator); /* "rk4", "semi-implicit", "paper" */
/* Parses a name as printed by npsoff_integrator_name; NPSOFF_ERR_NOT_FOUND if unknown. */
npsoff_status npsoff_integrator_parse(const char *name, npsoff_integrator *out);

/* The kernels' instruction set: npsoff_env_simd says which variant the environment's step
 * runs (never AUTO); npsoff_env_set_simd changes it (AUTO as at creation), refusing one that
 * npsoff_simd_supported denies with NPSOFF_ERR_ARGUMENT and changing nothing.  Every variant
 * gives the same bits (docs/runtime.md, "Determinism"): this changes the speed only.  The
 * paper's integrator is scalar in every variant. */
npsoff_simd npsoff_env_simd(const npsoff_env *env);
npsoff_status npsoff_env_set_simd(npsoff_env *env, npsoff_simd simd);

/* The state's precision: npsoff_env_precision says which one the environment keeps (never
 * AUTO); npsoff_env_set_precision changes it (AUTO as at creation).  Going to single rounds
 * every object's state at the next step; going back to double keeps the rounded values.  The
 * paper's integrator always steps in double (its kernel is scalar): with it, single changes
 * nothing.  NPSOFF_ERR_NOMEM if the float32 record cannot be allocated (nothing changes). */
npsoff_precision npsoff_env_precision(const npsoff_env *env);
npsoff_status npsoff_env_set_precision(npsoff_env *env, npsoff_precision precision);

/* update_environment(): advances every awake object by dt seconds (dt > 0, finite).  Objects
 * whose state becomes non-finite are frozen at their last finite state and counted in the
 * statistics; the others are unaffected.  A paused environment does not move (NPSOFF_OK).
 * The shards of broken polygons fly and bent polygons spring back in the same step.  A step
 * that fires a deforming force (see "deforming forces") may allocate; if memory runs out it
 * returns NPSOFF_ERR_NOMEM before anything moves, and the next step tries again. */
npsoff_status npsoff_env_step(npsoff_env *env, double dt);
void npsoff_env_pause(npsoff_env *env);
void npsoff_env_resume(npsoff_env *env);
bool npsoff_env_paused(const npsoff_env *env);

typedef struct npsoff_env_stats {
    size_t objects, awake_objects, frozen_objects;
    size_t forces, awake_forces; /* local forces, on all objects */
    size_t global_forces, awake_global_forces;
    size_t kinematic_objects; /* npsoff_object_set_kinematic's (not counted as frozen) */
    uint64_t steps;           /* npsoff_env_step calls that advanced time */
    double time;              /* seconds simulated */
} npsoff_env_stats;

void npsoff_env_stats_get(const npsoff_env *env, npsoff_env_stats *out);

/* The bytes one step reads plus writes per awake object with the current integrator,
 * precision and global forces: the hot state it streams through (docs/runtime.md, "Data
 * layout"; 288, or 280 with RK4 or semi-implicit Euler and no active constant force or drag,
 * or 144 with single precision and a vector integrator).  Times the number of objects,
 * over the memory bandwidth, it is the floor a step's time is measured against. */
size_t npsoff_env_step_bytes_per_object(const npsoff_env *env);

/* ---- objects ---- */

typedef struct npsoff_object_def {
    const char *name;                                         /* copied; NULL or "" for an unnamed object */
    double position[3], position_lower[3], position_upper[3]; /* world; bounds relative */
    double orientation[3], orientation_lower[3], orientation_upper[3]; /* roll yaw pitch */
    double linear_velocity[3], linear_velocity_lower[3], linear_velocity_upper[3];
    double angular_velocity[3], angular_velocity_lower[3], angular_velocity_upper[3];
    double mass;               /* kg, > 0 */
    double center_of_mass[3];  /* object frame */
    double inertia[3][3];      /* about the centre of mass, object axes, symmetric positive
                                  definite (products of inertia negated, as in the IR) */
    double elasticity;         /* 0 .. 1: the rebound at a position bound */
    double bounding_radius;    /* the bounds of modify_object_bounds(): not used by the */
    double bounding_extent[3]; /* dynamics; X longitude, Y vertical, Z latitude lengths */
    double viewpoint[3];       /* object frame */
    bool asleep;               /* created suspended */
} npsoff_object_def;

/* A unit-mass unit-sphere-ish body at the origin: mass 1, inertia the identity, every bound
 * unbounded, elasticity 0, at rest. */
npsoff_object_def npsoff_object_default_def(void);

/* Fills def from a compiled or loaded object's physics (name: the defphysics name, else NULL). */
void npsoff_object_def_from_ir(const npsoff_ir *ir, npsoff_object_def *def);

/* add_object_to_environment() for a definition made by hand: no geometry, no forces. */
npsoff_status npsoff_env_add_object(npsoff_env *env, const npsoff_object_def *def, npsoff_object_id *out);

/* What to take from an object file besides its physics and local forces. */
typedef enum npsoff_add_flags {
    NPSOFF_ADD_GLOBAL_FORCES = 1u << 0 /* also add its global forces to the environment
                                          (below) */
} npsoff_add_flags;

/* A global force acts on every object of the environment, so one name is one force.  With
 * NPSOFF_ADD_GLOBAL_FORCES, a global force of the file named like one already in the
 * environment is that force when its definition is the same (type, asleep, and every field
 * its type uses, compared exactly: formats/npsoff.md section 9) and is not added
 * again; defined otherwise, the whole add is refused with NPSOFF_ERR_CONFLICT and nothing
 * changes, as it is when two of the file's own global forces share a name but not their
 * definition.  Global forces without a name are always added.
 *
 * Whether adding ir would be refused so, and for which of its global forces: on true,
 * *index is the first such global force of ir and *with the environment's of that name, or
 * the null handle when the other is global force *earlier of ir itself.  Any out-pointer
 * may be NULL.  Lets a program name both sides before it adds. */
bool npsoff_env_global_conflict(const npsoff_env *env, const npsoff_ir *ir, size_t *index,
                                npsoff_global_id *with, size_t *earlier);

/* read_object() + add_object_to_environment(): an object made from an IR (compiled from text
 * by the compiler library, or loaded from .offb): its physics and its local forces.  On
 * success the environment owns ir and frees it when the object is destroyed (the geometry
 * stays readable through npsoff_object_ir); on failure the caller still owns it. */
npsoff_status npsoff_env_add_ir(npsoff_env *env, npsoff_ir *ir, unsigned flags, npsoff_object_id *out);

/* Loads a .offb file (zero-copy: mapped, see load.h) and adds it as npsoff_env_add_ir does.
 * A load failure returns NPSOFF_ERR_INVALID (NPSOFF_ERR_IO if unreadable) and fills err. */
npsoff_status npsoff_env_load_file(npsoff_env *env, const char *path, unsigned flags, npsoff_object_id *out,
                                   npsoff_load_error *err);

/* delete_object_from_environment(): its forces go with it; its handle becomes stale. */
npsoff_status npsoff_env_remove_object(npsoff_env *env, npsoff_object_id id);

bool npsoff_object_valid(const npsoff_env *env, npsoff_object_id id);
/* Iteration in creation order: the null handle starts, the null handle ends. */
npsoff_object_id npsoff_env_next_object(const npsoff_env *env, npsoff_object_id prev);
/* The first object of that name, or the null handle. */
npsoff_object_id npsoff_env_find_object(const npsoff_env *env, const char *name);
const char *npsoff_object_name(const npsoff_env *env, npsoff_object_id id); /* "" if unnamed, NULL if stale */
/* The object's IR when it was made from one (read-only), else NULL. */
const npsoff_ir *npsoff_object_ir(const npsoff_env *env, npsoff_object_id id);

/* The three-vector parameters, read and modified through one pair of calls. */
typedef enum npsoff_object_param {
    NPSOFF_POSITION = 0, /* world position of the object's origin; setting it
                            also moves the origin of the position bounds */
    NPSOFF_POSITION_LOWER,
    NPSOFF_POSITION_UPPER, /* relative to that origin */
    NPSOFF_ORIENTATION,    /* roll yaw pitch */
    NPSOFF_ORIENTATION_LOWER,
    NPSOFF_ORIENTATION_UPPER, /* a range >= 2 pi is unbounded */
    NPSOFF_LINEAR_VELOCITY,   /* object frame */
    NPSOFF_LINEAR_VELOCITY_LOWER,
    NPSOFF_LINEAR_VELOCITY_UPPER,
    NPSOFF_ANGULAR_VELOCITY, /* object frame */
    NPSOFF_ANGULAR_VELOCITY_LOWER,
    NPSOFF_ANGULAR_VELOCITY_UPPER,
    NPSOFF_CENTER_OF_MASS,        /* object frame; the position of the origin is kept */
    NPSOFF_WORLD_LINEAR_VELOCITY, /* the linear velocity in the world frame */
    NPSOFF_WORLD_CENTER_OF_MASS,  /* read-only: NPSOFF_ERR_ARGUMENT when set */
    NPSOFF_VIEWPOINT,             /* object frame */
    NPSOFF_BOUNDING_EXTENT,       /* X longitude, Y vertical, Z latitude */
    NPSOFF_OBJECT_PARAM_COUNT
} npsoff_object_param;

npsoff_status npsoff_object_get(const npsoff_env *env, npsoff_object_id id, npsoff_object_param param,
                                double out[3]);
npsoff_status npsoff_object_set(npsoff_env *env, npsoff_object_id id, npsoff_object_param param,
                                const double value[3]);

/* The orientation as a unit quaternion (w, x, y, z), world from object; set normalises it
 * (a zero or non-finite quaternion is NPSOFF_ERR_ARGUMENT). */
npsoff_status npsoff_object_get_quaternion(const npsoff_env *env, npsoff_object_id id, double q[4]);
npsoff_status npsoff_object_set_quaternion(npsoff_env *env, npsoff_object_id id, const double q[4]);

/* modify_object_mass(): mass (> 0) and centre of mass.  The inertia tensor is scaled by the
 * ratio of the masses (same shape, new density); set it afterwards to change it otherwise. */
npsoff_status npsoff_object_set_mass(npsoff_env *env, npsoff_object_id id, double mass,
                                     const double center_of_mass[3]);
npsoff_status npsoff_object_mass(const npsoff_env *env, npsoff_object_id id, double *mass);
/* Symmetric positive definite, about the centre of mass, object axes; read back as set (the
 * halves averaged).  The step works in the tensor's principal axes: for a tensor that is not
 * diagonal, the orientation and angular velocity are turned to and from them on every get
 * and set, so a get after a set may differ from the value set in the last bit or two
 * (docs/runtime.md, "The principal frame"). */
npsoff_status npsoff_object_set_inertia(npsoff_env *env, npsoff_object_id id, const double inertia[3][3]);
npsoff_status npsoff_object_inertia(const npsoff_env *env, npsoff_object_id id, double inertia[3][3]);
npsoff_status npsoff_object_set_elasticity(npsoff_env *env, npsoff_object_id id, double elasticity);
npsoff_status npsoff_object_elasticity(const npsoff_env *env, npsoff_object_id id, double *elasticity);
/* modify_object_bounds(radius, latitude, longitude, vertical). */
npsoff_status npsoff_object_set_bounds(npsoff_env *env, npsoff_object_id id, double radius, double latitude,
                                       double longitude, double vertical);
npsoff_status npsoff_object_bounds(const npsoff_env *env, npsoff_object_id id, double *radius,
                                   double *latitude, double *longitude, double *vertical);

/* suspend_object() / wakeup_object(): a suspended object ignores every force (local and
 * global) and coasts: it keeps moving and spinning freely. */
npsoff_status npsoff_object_suspend(npsoff_env *env, npsoff_object_id id);
npsoff_status npsoff_object_wake(npsoff_env *env, npsoff_object_id id);

typedef enum npsoff_object_flags {
    NPSOFF_OBJECT_ASLEEP = 1u << 0,
    NPSOFF_OBJECT_FROZEN = 1u << 1,    /* its state became non-finite: it no longer moves */
    NPSOFF_OBJECT_KINEMATIC = 1u << 2, /* moved by the program alone (npsoff_object_set_kinematic) */
    NPSOFF_OBJECT_RESTING = 1u << 3,   /* asleep on what it touches (contact.h): it does not
                                          move until something wakes it */
    NPSOFF_OBJECT_STATIC = 1u << 4     /* immovable (contact.h, npsoff_collision_def.is_static) */
} npsoff_object_flags;

/* NPSOFF_OBJECT_* bits; 0 for a stale handle (check npsoff_object_valid). */
unsigned npsoff_object_flags_get(const npsoff_env *env, npsoff_object_id id);
/* Lets a frozen object move again, from the state it was frozen in (set a new one first). */
npsoff_status npsoff_object_unfreeze(npsoff_env *env, npsoff_object_id id);

/* update_only_this_object(): advances one object by dt as npsoff_env_step would.  Returns
 * NPSOFF_ERR_FROZEN when this step froze it (or it was frozen already).  Deforming forces,
 * shards and bent polygons wait for the next npsoff_env_step. */
npsoff_status npsoff_object_step(npsoff_env *env, npsoff_object_id id, double dt);

/* object_matrix(): world from object, column-major 4x4 (OpenGL's glMultMatrixd order). */
npsoff_status npsoff_object_matrix(const npsoff_env *env, npsoff_object_id id, double m[16]);
/* The viewing transform from the object's viewpoint (OpenGL's modelview for a camera at the
 * viewpoint looking along the object's +X with its +Y up): eye from world, column-major.  In
 * eye coordinates the object's +X is -Z, +Y is +Y and +Z is +X. */
npsoff_status npsoff_object_view_matrix(const npsoff_env *env, npsoff_object_id id, double m[16]);

/* ---- local forces ---- */

typedef struct npsoff_force_def {
    const char *name;                                /* copied; may be NULL */
    npsoff_force_type type;                          /* NPSOFF_NON_DEFORMING, NPSOFF_DEFORMING */
    double origin[3], origin_low[3], origin_high[3]; /* object frame */
    double direction[3];                             /* any non-zero length: normalised */
    double magnitude, magnitude_low, magnitude_high; /* newtons */
    double duration;                                 /* deforming forces: seconds */
    bool asleep;
} npsoff_force_def;

/* A 0 N force at the origin along +X, origin and magnitude unconstrained, awake. */
npsoff_force_def npsoff_force_default_def(void);

/* add_local_force(). */
npsoff_status npsoff_object_add_force(npsoff_env *env, npsoff_object_id obj, const npsoff_force_def *def,
                                      npsoff_force_id *out);
/* delete_local_force(). */
npsoff_status npsoff_object_remove_force(npsoff_env *env, npsoff_force_id force);
bool npsoff_force_valid(const npsoff_env *env, npsoff_force_id force);
npsoff_force_id npsoff_object_next_force(const npsoff_env *env, npsoff_object_id obj, npsoff_force_id prev);
npsoff_force_id npsoff_object_find_force(const npsoff_env *env, npsoff_object_id obj, const char *name);
npsoff_object_id npsoff_force_object(const npsoff_env *env, npsoff_force_id force);
const char *npsoff_force_name(const npsoff_env *env, npsoff_force_id force);

/* The values as given; the force applies them clamped: the origin to [origin_low,
 * origin_high] component by component, the magnitude to [magnitude_low, magnitude_high].  For
 * a mapped force they are its neutral state, which the mappings change (docs/runtime.md 12). */
npsoff_status npsoff_force_get_def(const npsoff_env *env, npsoff_force_id force, npsoff_force_def *out);
/* modify_force_origin(), _origin_lower(), _origin_upper(), _direction(). */
npsoff_status npsoff_force_set_origin(npsoff_env *env, npsoff_force_id force, const double origin[3]);
npsoff_status npsoff_force_set_origin_range(npsoff_env *env, npsoff_force_id force, const double low[3],
                                            const double high[3]);
npsoff_status npsoff_force_set_direction(npsoff_env *env, npsoff_force_id force, const double direction[3]);
/* modify_force_magnitude(), modify_force_magnitude_constraints(), modify_force_type(). */
npsoff_status npsoff_force_set_magnitude(npsoff_env *env, npsoff_force_id force, double magnitude);
npsoff_status npsoff_force_set_magnitude_range(npsoff_env *env, npsoff_force_id force, double low,
                                               double high);
npsoff_status npsoff_force_set_type(npsoff_env *env, npsoff_force_id force, npsoff_force_type type);
/* What the force applies now, after its mappings (controls, below) and clamping: origin and
 * force vector (newtons), object frame. */
npsoff_status npsoff_force_applied(const npsoff_env *env, npsoff_force_id force, double origin[3],
                                   double vector[3]);
/* suspend_force() / wakeup_force(): an asleep force has no effect and keeps its settings. */
npsoff_status npsoff_force_suspend(npsoff_env *env, npsoff_force_id force);
npsoff_status npsoff_force_wake(npsoff_env *env, npsoff_force_id force);
bool npsoff_force_asleep(const npsoff_env *env, npsoff_force_id force);

/* ---- controls and mappings (Layer 3: formats/npsoff.md section 11; docs/runtime.md 12) ----
 * A control is an input (a stick, a throttle, pedals) with a neutral pose and a range; each
 * mapping turns its control's change from neutral into changes of one local force of the same
 * object.  An object made from an IR brings the file's controls and mappings.  The force's
 * own values (npsoff_force_get_def) stay its neutral state; npsoff_force_applied and the step
 * use the mapped, clamped values. */

typedef struct npsoff_control_id {
    uint32_t index1, generation;
} npsoff_control_id;
typedef struct npsoff_mapping_id {
    uint32_t index1, generation;
} npsoff_mapping_id;

#define NPSOFF_NULL_CONTROL ((npsoff_control_id){0, 0})
#define NPSOFF_NULL_MAPPING ((npsoff_mapping_id){0, 0})

static inline bool npsoff_control_is_null(npsoff_control_id id) { return id.index1 == 0; }
static inline bool npsoff_mapping_is_null(npsoff_mapping_id id) { return id.index1 == 0; }

typedef struct npsoff_control_def {
    const char *name;                                                  /* copied; may be NULL */
    double translation[3], translation_lower[3], translation_upper[3]; /* metres, object frame */
    double rotation[3], rotation_lower[3], rotation_upper[3];          /* radians: roll yaw pitch */
} npsoff_control_def; /* neutral, lowest, highest; lower <= neutral <= upper; bounds
                         may be infinite, the neutral must be finite */

/* Neutral at zero with a range of zero (it cannot move: give it a range). */
npsoff_control_def npsoff_control_default_def(void);

npsoff_status npsoff_object_add_control(npsoff_env *env, npsoff_object_id obj, const npsoff_control_def *def,
                                        npsoff_control_id *out);
/* Its mappings go with it (their forces return to what the remaining mappings give). */
npsoff_status npsoff_object_remove_control(npsoff_env *env, npsoff_control_id control);
bool npsoff_control_valid(const npsoff_env *env, npsoff_control_id control);
npsoff_control_id npsoff_object_next_control(const npsoff_env *env, npsoff_object_id obj,
                                             npsoff_control_id prev);
npsoff_control_id npsoff_object_find_control(const npsoff_env *env, npsoff_object_id obj, const char *name);
npsoff_object_id npsoff_control_object(const npsoff_env *env, npsoff_control_id control);
const char *npsoff_control_name(const npsoff_env *env,
                                npsoff_control_id control); /* "" unnamed, NULL stale */
npsoff_status npsoff_control_get_def(const npsoff_env *env, npsoff_control_id control,
                                     npsoff_control_def *out);

/* Moves the control (translation in metres, rotation in radians; either NULL = unchanged).
 * Each component is clamped into the control's range; *clamped (may be NULL) says whether any
 * was.  A NaN or infinity anywhere is NPSOFF_ERR_ARGUMENT and changes nothing.  The mapped
 * forces are evaluated again at once (npsoff_force_applied shows them) and the object's
 * resultant before the next step; a pose equal to the current one costs nothing. */
npsoff_status npsoff_control_set_pose(npsoff_env *env, npsoff_control_id control, const double translation[3],
                                      const double rotation[3], bool *clamped);
/* The current pose, as clamped; either pointer may be NULL. */
npsoff_status npsoff_control_get_pose(const npsoff_env *env, npsoff_control_id control, double translation[3],
                                      double rotation[3]);

/* A mapping made by hand: the matrices (3x3 row-major, SI: N/rad, m/rad, N/m, m/m) or key
 * poses (key_axis not NONE, nkeys >= 2, values strictly increasing, matrices all zero), never
 * both.  The keys are copied. */
typedef struct npsoff_mapping_def {
    npsoff_control_id control;
    npsoff_force_id force; /* a local force of the control's object */
    double rot_to_force_origin[9], rot_to_force_vector[9];
    double trans_to_force_origin[9], trans_to_force_vector[9];
    npsoff_key_axis key_axis;
    const npsoff_mapping_key *keys;
    size_t nkeys;
} npsoff_mapping_def;

/* No control, no force, every matrix zero, no keys. */
npsoff_mapping_def npsoff_mapping_default_def(void);

/* The control and the force must both belong to obj (else NPSOFF_ERR_ARGUMENT). */
npsoff_status npsoff_object_add_mapping(npsoff_env *env, npsoff_object_id obj, const npsoff_mapping_def *def,
                                        npsoff_mapping_id *out);
/* A mapping also goes when its control or its force is removed (its handle becomes stale). */
npsoff_status npsoff_object_remove_mapping(npsoff_env *env, npsoff_mapping_id mapping);
bool npsoff_mapping_valid(const npsoff_env *env, npsoff_mapping_id mapping);
/* The mappings that read a control, in the order they were made (for an object made from an
 * IR: that control's mappings in the file's order).  The null handle starts and ends. */
npsoff_mapping_id npsoff_control_next_mapping(const npsoff_env *env, npsoff_control_id control,
                                              npsoff_mapping_id prev);
/* A mapping as it stands: its control and force, its matrices or its key poses (out->keys
 * points at the runtime's, valid until the mapping is changed or removed). */
npsoff_status npsoff_mapping_get_def(const npsoff_env *env, npsoff_mapping_id mapping,
                                     npsoff_mapping_def *out);
/* Replaces a mapping's matrices or key poses, validated as npsoff_object_add_mapping does
 * (the keys are copied); def->control and def->force must be null or the mapping's own.  Its
 * force is evaluated again at once, and the mapping keeps its place among the force's
 * mappings, so a live edit sums in the same order as the file's mappings did. */
npsoff_status npsoff_mapping_set_def(npsoff_env *env, npsoff_mapping_id mapping,
                                     const npsoff_mapping_def *def);

/* ---- global forces ---- */

typedef struct npsoff_global_def {
    const char *name;        /* copied; may be NULL */
    npsoff_global_type type; /* gravity, constant (wind), drag (the paper's pseudo forces) */
    double direction[3];     /* world frame, any non-zero length (gravity, constant) */
    double magnitude;        /* constant: newtons on every object */
    double acceleration;     /* gravity: m/s^2 on every object */
    double linear_drag;      /* drag: F = -linear_drag v - quadratic_drag |v| v */
    double quadratic_drag;
    bool asleep;
} npsoff_global_def;

/* Gravity: 9.80665 m/s^2 along -Y. */
npsoff_global_def npsoff_global_default_def(void);

npsoff_status npsoff_env_add_global(npsoff_env *env, const npsoff_global_def *def, npsoff_global_id *out);
npsoff_status npsoff_env_remove_global(npsoff_env *env, npsoff_global_id id);
bool npsoff_global_valid(const npsoff_env *env, npsoff_global_id id);
npsoff_global_id npsoff_env_next_global(const npsoff_env *env, npsoff_global_id prev);
npsoff_global_id npsoff_env_find_global(const npsoff_env *env, const char *name);
const char *npsoff_global_name(const npsoff_env *env, npsoff_global_id id);
npsoff_status npsoff_global_get_def(const npsoff_env *env, npsoff_global_id id, npsoff_global_def *out);
/* Replaces every setting but the name (validated as for add). */
npsoff_status npsoff_global_set_def(npsoff_env *env, npsoff_global_id id, const npsoff_global_def *def);
npsoff_status npsoff_global_suspend(npsoff_env *env, npsoff_global_id id);
npsoff_status npsoff_global_wake(npsoff_env *env, npsoff_global_id id);

/* ---- deforming forces (docs/deforming.md) ----
 * An explosion presses on every polygon it reaches with |magnitude| / d^2 (N/m^2) times the
 * cosine of its incidence, d the distance from its origin to the polygon's nearest point (at
 * least 0.1 m), either side of the polygon; the pressure saturates at DBL_MAX, which never
 * reaches an unset (infinite) threshold.  A polygon whose pressure reaches its break threshold
 * is replaced by triangular shards that fly as small bodies and take its impulse; one that
 * reaches only its bend threshold bends: its point of impact moves and springs back; any other
 * is only pushed.  The blast gives its whole impulse (pressure x area x duration) at the
 * instant it fires: a bent or pushed polygon's goes to the rigid body at the polygon's
 * centroid (linear and angular), and every shard already flying is pushed too.  The body loses
 * the mass of what broke off: its skin (0.999 of the heaviest its tensor admits, spread over
 * its polygons by area) gives each broken polygon its mass, and the shards leave as point
 * masses, so mass, centre of mass and momentum are kept and the tensor left is always possible
 * (docs/deforming.md, section 5.3).
 *
 * A local force of type NPSOFF_DEFORMING fires once, at its applied origin (object frame)
 * with its applied magnitude, when a step first finds it awake on an awake object: after it
 * was added, woken, or its object woken.  It then stays awake for its duration and falls
 * asleep, spent; waking it again fires it again.  It presses on its own object's polygons and
 * on every shard. */

typedef struct npsoff_explosion_def {
    double origin[3];      /* world frame, m */
    double magnitude;      /* N: the pressure at 1 m, face on, is |magnitude| N/m^2 */
    double duration;       /* s, > 0: how long it presses (its impulse's length) */
    double shard_max_edge; /* m, as npsoff_env_def's; 0 = the environment's */
} npsoff_explosion_def;

/* Origin 0, magnitude 0, duration 0.1 s (force_duration's default), the environment's shards. */
npsoff_explosion_def npsoff_explosion_default_def(void);

/* What an explosion did.  Each polygon reached is counted once, in broke, bent, pushed or
 * refused (it should have broken or bent but could not: a polygon that crosses itself, more
 * than 65,536 shards, or spring constants out of range; it stays as it was). */
typedef struct npsoff_explosion_report {
    size_t objects; /* objects with polygons it reached */
    size_t broke, bent, pushed, refused;
    size_t shards_made;   /* by the polygons that broke */
    size_t shards_pushed; /* shards already flying that it pressed on */
} npsoff_explosion_report;

/* Fires an explosion now, at any point of the world, against every awake object that is not
 * frozen and every shard.  out may be NULL.  NPSOFF_ERR_ARGUMENT for a non-finite value, a
 * duration <= 0 or a negative or NaN shard_max_edge; NPSOFF_ERR_NOMEM when memory runs out,
 * and then nothing has changed. */
npsoff_status npsoff_env_explode(npsoff_env *env, const npsoff_explosion_def *def,
                                 npsoff_explosion_report *out);

typedef enum npsoff_polygon_state {
    NPSOFF_POLYGON_INTACT = 0,
    NPSOFF_POLYGON_BENT = 1,  /* drawn as a fan of triangles round its moving point */
    NPSOFF_POLYGON_BROKEN = 2 /* gone: its shards fly in the environment */
} npsoff_polygon_state;

/* A bent polygon: the paper's moving point of impact Pc = Pi + offset, pulled back to Pi by
 * F = -(k_s offset + k_d velocity).  Object frame. */
typedef struct npsoff_bend {
    uint32_t polygon;   /* index into the IR's polygons */
    double impact[3];   /* Pi, on the polygon: where the blast struck it */
    double point[3];    /* Pc = impact + offset: the moving vertex to draw */
    double offset[3];   /* m */
    double velocity[3]; /* m/s */
} npsoff_bend;

/* An object's geometry as it stands, for a renderer: the IR's polygons on the IR's vertex pool
 * (object frame; the corners never move), each intact, bent or broken.  A bent polygon is
 * drawn as the triangles (point, corner i, corner i+1) round its bend's point, so its outline,
 * which it shares with its neighbours, stays where it was.  Every pointer is valid until the
 * next step or the next change to the environment; an object made without an IR has none. */
typedef struct npsoff_geometry {
    const double (*vertices)[3];
    size_t nvertices;
    const uint32_t *corners;
    size_t ncorners;
    const npsoff_polygon *polygons; /* first/count into corners, normal, material, ... */
    size_t npolygons;
    const uint8_t *state;    /* per polygon, npsoff_polygon_state; NULL: all intact */
    const uint32_t *bend_of; /* per polygon, its index in bends or NPSOFF_NONE; NULL
                                with state */
    const npsoff_bend *bends;
    size_t nbends, nbroken;
} npsoff_geometry;

npsoff_status npsoff_object_geometry(const npsoff_env *env, npsoff_object_id id, npsoff_geometry *out);

typedef enum npsoff_frame {
    NPSOFF_FRAME_OBJECT = 0, /* as the IR: draw under npsoff_object_matrix */
    NPSOFF_FRAME_WORLD = 1   /* npsoff_object_matrix applied: draw as is */
} npsoff_frame;

/* The object's polygons as it stands, as triangles ready to draw: 9 doubles each (x0 y0 z0
 * x1 ... z2), in polygon order.  An intact polygon of n corners is the fan (c0, ci, ci+1),
 * i = 1 .. n - 2, in the file's corner order: right for the convex polygons a file holds; a
 * concave one needs the renderer's own tessellation of npsoff_object_geometry.  A bent one is
 * the n triangles (point, ci, c(i+1 mod n)) round its bend's moving point; a broken one gives
 * none (its shards are npsoff_env_shards'), nor does one with fewer than 3 corners or a corner
 * out of range.  normals (may be NULL) gets 3 per triangle: an intact polygon's own normal; a
 * bent triangle's unit normal, turned to the polygon normal's side (the polygon's when the
 * triangle has no area).
 *
 * Two calls: with xyz NULL and capacity 0, *count is the number of triangles there are.
 * Otherwise capacity is in triangles and min(capacity, needed) are written; *count is always
 * the number needed, and a capacity too small for them is NPSOFF_ERR_LIMIT (what fits is
 * written).  NPSOFF_ERR_STALE for a stale handle; NPSOFF_ERR_ARGUMENT for a NULL count, an
 * unknown frame, or xyz NULL with a capacity.  Allocates nothing; an object made without an IR
 * has no triangles. */
npsoff_status npsoff_object_triangles(const npsoff_env *env, npsoff_object_id id, npsoff_frame frame,
                                      double *xyz, double *normals, size_t capacity, size_t *count);

/* Every shard flying in the environment, in the order they were made: structure of arrays,
 * world frame.  A shard keeps the orientation it broke off with (it does not spin) and moves
 * under the global forces as any object does: gravity, the constant force / its mass, drag /
 * its mass.  Valid until the next step or change. */
typedef struct npsoff_shard_view {
    size_t count;
    const double *triangles;        /* 9 per shard: corners x0 y0 z0 x1 ... z2, counter-clockwise
                                       about the normal */
    const double *normals;          /* 3 per shard, unit */
    const double *px, *py, *pz;     /* centroid, m */
    const double *vx, *vy, *vz;     /* its velocity, m/s */
    const double *mass;             /* kg */
    const double *area;             /* m^2 */
    const npsoff_object_id *object; /* what it broke from (the handle may be stale now) */
    const uint32_t *polygon;        /* its polygon in that object's IR */
} npsoff_shard_view;

npsoff_status npsoff_env_shards(const npsoff_env *env, npsoff_shard_view *out);
/* Removes every shard (a simulator that has let them fall out of sight). */
npsoff_status npsoff_env_clear_shards(npsoff_env *env);

typedef struct npsoff_deform_stats {
    uint64_t explosions;           /* fired: npsoff_env_explode calls and deforming forces */
    npsoff_explosion_report total; /* their reports, summed */
    size_t shards;                 /* flying now */
    size_t bends;                  /* polygons bent now */
} npsoff_deform_stats;

void npsoff_env_deform_stats_get(const npsoff_env *env, npsoff_deform_stats *out);

/* ---- kinematic objects and the whole state (runtime/kinematic.c; docs/runtime.md 14) ----
 * A kinematic object is moved by the program, not by forces: a remote entity a network
 * protocol dead-reckons (a DIS ghost, include/npsoff/dis.h), a replay, a puppet.  The step never
 * advances it: its local forces, the global forces and its bounds do not act on it, it is not
 * counted as frozen, explosions do not break or bend it, and it stays where
 * npsoff_object_set_state (or any setter) last put it, with the velocities it was given, which
 * a reader (or a contact model) may use. */

/* Makes an object kinematic, or lets the forces move it again from where it stands. */
npsoff_status npsoff_object_set_kinematic(npsoff_env *env, npsoff_object_id id, bool kinematic);

/* The state of an object as the API shows it, in one record. */
typedef struct npsoff_object_state {
    double position[3];         /* world: the object's origin (NPSOFF_POSITION) */
    double orientation[4];      /* unit quaternion (w, x, y, z), world from object */
    double linear_velocity[3];  /* world: the centre of mass's (NPSOFF_WORLD_LINEAR_VELOCITY) */
    double angular_velocity[3]; /* object frame (NPSOFF_ANGULAR_VELOCITY) */
} npsoff_object_state;

npsoff_status npsoff_object_get_state(const npsoff_env *env, npsoff_object_id id, npsoff_object_state *out);
/* Sets all four at once: every value is checked first (NaN or infinity anywhere, a zero
 * quaternion: NPSOFF_ERR_ARGUMENT, and nothing changes).  The quaternion is normalised; the
 * origin of the position bounds moves with the position, as NPSOFF_POSITION's does.  On any
 * object, kinematic or not. */
npsoff_status npsoff_object_set_state(npsoff_env *env, npsoff_object_id id, const npsoff_object_state *state);

/* ---- angles ---- */

/* (roll, yaw, pitch) radians <-> unit quaternion (w, x, y, z), world from object, with the
 * rotation order above.  The inverse returns pitch in [-pi/2, pi/2], roll and yaw in (-pi, pi]. */
void npsoff_quat_from_euler(const double rollyawpitch[3], double q[4]);
void npsoff_euler_from_quat(const double q[4], double rollyawpitch[3]);

#ifdef __cplusplus
}
#endif
#endif
