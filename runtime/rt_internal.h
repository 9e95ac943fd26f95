/* rt_internal.h - the simulation runtime's private layout: the environment, object and force
 * slots, the hot arrays the step streams through, and the functions the runtime's files share.
 * docs/runtime.md ("Data layout") explains why the data is split the way it is. */
#ifndef OFFC_RT_INTERNAL_H
#define OFFC_RT_INTERNAL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "npsoff/defaults.h"
#include "npsoff/runtime.h"

#define RT_NONE UINT32_MAX
#define RT_PI 3.14159265358979323846
#define RT_TWO_PI 6.28318530717958647692

enum {
    RT_MAX_THREADS = 64,    /* npsoff_env_def.threads above this is NPSOFF_ERR_ARGUMENT */
    RT_BLOCK = 256,         /* objects per kernel call: its finiteness record stays in L1 */
    RT_PARALLEL_MIN = 4096, /* below this many bounded objects a wake-up costs more than it saves */
    /* The same for the step, by integrator (npsoff_env_def.parallel_min = 0): a wake-up of the
     * pool costs 20-30 us on the 2-core machine we measure on, and an object 6-8 ns with RK4,
     * 2-3 with semi-implicit, some 30 with the paper's scalar Euler. */
    RT_PARALLEL_RK4 = 8192,
    RT_PARALLEL_SEMI = 32768,
    RT_PARALLEL_PAPER = 2048
};

/* ---- hot data: the record the step streams through ----
 * Blocks of RT_LANES objects, and in each block every field's RT_LANES values side by side
 * (an array of structures of arrays): element (field, dense) lives at rt_hot(env, field,
 * dense).  A kernel reaches every field of a block from one pointer at fixed offsets, and the
 * whole record is one sequential stream.  The first RT_NSTATE fields are the state the step
 * reads and writes; the rest it only reads.  Objects occupy dense indices in four runs:
 * [0, nawake) awake, [nawake, nmoving) asleep (coasting), [nmoving, nstill) resting on what
 * they touch (contact sleep), [nstill, nobjects) frozen or static, so the step's loops need no
 * per-object flag.
 *
 * The rotational state is held in the body's principal frame (the eigenvectors of its inertia
 * tensor, rt_object.axes), where Euler's equations need only the three moments: the API turns
 * it to and from the object frame (rt_quat_get/put, rt_omega_get/put). */
enum { RT_LANES = 8 };
typedef enum rt_field {
    RT_PX,
    RT_PY,
    RT_PZ, /* world position of the centre of mass */
    RT_VX,
    RT_VY,
    RT_VZ, /* world velocity of the centre of mass */
    RT_QW,
    RT_QX,
    RT_QY,
    RT_QZ, /* unit quaternion, world from the principal frame */
    RT_WX,
    RT_WY,
    RT_WZ, /* angular velocity, principal frame */
    RT_NSTATE,
    RT_AX = RT_NSTATE,
    RT_AY,
    RT_AZ, /* resultant of the awake local forces / mass, principal frame */
    RT_BX,
    RT_BY,
    RT_BZ, /* their torque about the centre of mass / moment, principal frame */
    RT_GX,
    RT_GY,
    RT_GZ, /* (I2 - I3) / I1, (I3 - I1) / I2, (I1 - I2) / I3: the gyroscopic term */
    RT_IM, /* 1 / mass, for the global forces */
    RT_NFIELDS
} rt_field;

/* ---- cold data: per slot, touched by API calls and by the constraint pass ---- */

enum {
    RT_LIVE = 1u << 0,
    RT_ASLEEP = 1u << 1, /* = NPSOFF_OBJECT_ASLEEP's meaning */
    RT_FROZEN = 1u << 2,
    RT_DIRTY = 1u << 3,      /* its cached F and tau must be summed again */
    RT_NAME_OWNED = 1u << 4, /* name was copied (else it points into the object's IR) */
    /* Which constraint kinds are active (narrower than unbounded). */
    RT_BOUND_POSITION = 1u << 5,
    RT_BOUND_ORIENTATION = 1u << 6,
    RT_BOUND_LINEAR = 1u << 7,
    RT_BOUND_ANGULAR = 1u << 8,
    RT_BOUND_ANY = RT_BOUND_POSITION | RT_BOUND_ORIENTATION | RT_BOUND_LINEAR | RT_BOUND_ANGULAR,
    RT_DEFORM_ARMED = 1u << 9, /* an awake deforming force of it waits to fire (deform.c) */
    RT_TURNED = 1u << 10,      /* its principal axes are not the object's (axes is not (1, 0, 0, 0)) */
    RT_RESHAPED = 1u << 11,    /* the API changed its mass, centre or tensor: deform.c finds its
                                  skin's density again at the next blast */
    RT_KINEMATIC = 1u << 12,   /* moved by the program, never by the step (kinematic.c): kept in the
                                  frozen run, which the step does not touch */
    /* Contact (contact.c): bits of their own, apart from the ones above. */
    RT_RESTING = 1u << 16, /* asleep on what it touches: in the resting run, not stepped */
    RT_STATIC = 1u << 17   /* immovable: in the last run with the frozen, never stepped */
};

/* The four bound pairs, allocated only for an object that has one, and its state when the
 * step began (what the constraints re-solve a step from). */
typedef struct rt_bounds {
    double lower[4][3], upper[4][3]; /* position (relative), orientation, linear, angular */
    double start[RT_NSTATE];         /* the hot state, fields RT_PX .. RT_WZ */
} rt_bounds;

enum { RT_B_POSITION = 0, RT_B_ORIENTATION = 1, RT_B_LINEAR = 2, RT_B_ANGULAR = 3 };

typedef struct rt_object {
    uint32_t generation;                      /* the live object's, or the next one's while free */
    uint32_t flags;                           /* RT_* bits */
    uint32_t dense;                           /* index into the hot arrays; next free slot while free */
    uint32_t prev, next;                      /* creation order */
    uint32_t force_head, force_tail, nforces; /* its local forces, in creation order */
    uint32_t control_head, control_tail;      /* its controls (control.c), in creation order */
    uint32_t dirty_pos;                       /* position in env->dirty, or RT_NONE */
    uint32_t bounded_pos;                     /* position in env->bounded, or RT_NONE */
    uint32_t collider;                        /* its collider (contact.c), or RT_NONE */
    const char *name;                         /* NULL when unnamed */
    npsoff_ir *ir;                            /* owned, or NULL */
    rt_bounds *bounds;                        /* NULL when no bound was ever set */
    struct rt_deform *deform;                 /* its polygons' states, bends (deform.c); NULL until a blast */
    double origin0[3];                        /* where the position bounds are measured from */
    double com[3];                            /* centre of mass, object frame */
    double mass, elasticity, radius;
    double inertia[6]; /* as set: xx, xy, xz, yy, yz, zz about the centre of mass, object frame */
    double axes[4];    /* unit quaternion, object from principal frame (rt_principal) */
    double moment[3];  /* the principal moments */
    double extent[3];  /* X longitude, Y vertical, Z latitude */
    double viewpoint[3];
} rt_object;

/* ---- local forces: four arrays indexed by the force slot ----
 * A throttle sets a force every frame and the step then sums its object again, so what those
 * two read is kept apart from the rest: a setter reads the 16-byte record and writes one
 * value (the magnitude has an array of its own, so that only 8 bytes a force come back
 * dirty); the re-sum reads the record, the magnitude and the 48-byte shape, 72 bytes a force,
 * and the cold record only for a mapped force or one whose magnitude range is finite.  Every
 * value lives in one place: npsoff_force_get_def puts the definition back together. */
enum {
    RT_F_LIVE = 1u << 0, /* 0 while free */
    RT_F_ASLEEP = 1u << 1,
    RT_F_DEFORMING = 1u << 2,  /* type NPSOFF_DEFORMING, else NPSOFF_NON_DEFORMING */
    RT_F_MAPPED = 1u << 3,     /* it has mappings: its cold map_head is not RT_NONE */
    RT_F_NAME_OWNED = 1u << 4, /* name was copied (else it points into the object's IR) */
    RT_F_CLAMPED = 1u << 5     /* its magnitude range is narrower than (-inf, inf) */
};

typedef struct rt_force {
    uint32_t generation;
    uint32_t flags;  /* RT_F_* */
    uint32_t object; /* owning object slot; while free, the next free slot */
    uint32_t next;   /* in the object's list (creation order) */
} rt_force;

/* What the re-sum needs besides the magnitude (and, for an RT_F_CLAMPED one, its range). */
typedef struct rt_force_shape {
    double unit[3];   /* direction / |direction|, kept with it */
    double origin[3]; /* the origin clamped into its range, kept with them */
} rt_force_shape;

typedef struct rt_force_cold {
    const char *name; /* the stored name, NULL when unnamed */
    uint32_t prev;    /* in the object's list */
    /* The mappings that change it (control.c), in creation order, RT_NONE when none; their
     * sums, kept up to date whenever a control moves: matrix mappings add their change from
     * neutral, keyed ones their absolute pose (nkeyed of them), see rt_force_mapped. */
    uint32_t map_head, map_tail, nkeyed;
    double origin[3], origin_low[3], origin_high[3]; /* as given */
    double direction[3];                             /* as given */
    double magnitude_low, magnitude_high;
    double duration;
    double map_origin[3], map_vector[3];
} rt_force_cold;

typedef struct rt_global {
    uint32_t generation;
    uint32_t live;         /* 0 while free; then `next` holds the next free slot */
    uint32_t prev, next;   /* creation order */
    npsoff_global_def def; /* as given; def.name is owned */
} rt_global;

/* The global forces summed, as the kernels use them: an acceleration, a force, and the two
 * drag coefficients (sums of each term are exact rewrites of the sum of the forces). */
typedef struct rt_globals {
    double gx, gy, gz; /* m/s^2, world */
    double cx, cy, cz; /* N, world */
    double k1, k2;     /* N s/m, N s^2/m^2 */
} rt_globals;

typedef struct rt_pool rt_pool;
typedef struct rt_ctl rt_ctl; /* controls and mappings: control.c */

/* ---- the single-precision option (single.c; docs/runtime.md, "Single precision") ----
 * An environment with NPSOFF_PRECISION_SINGLE keeps beside the hot record a float32 copy of
 * it, block for block, which the vector kernels step.  Each block says which copy is current:
 * the kernels leave their blocks RT_SYNC_FLOAT (the doubles' state is stale); any access
 * through rt_hot first brings a block's state back into the doubles and leaves it
 * RT_SYNC_DOUBLE (the caller may write: the float32 copy is stale) on a list; the step
 * rounds the listed blocks into the floats before its kernels (RT_SYNC_SAME: the floats are
 * the doubles rounded). */
enum { RT_SYNC_SAME = 0, RT_SYNC_FLOAT = 1, RT_SYNC_DOUBLE = 2 };
typedef struct rt_single {
    float *hot;       /* the float32 record: capacity / RT_LANES blocks, 64-byte aligned */
    void *hot_block;  /* the allocation behind it */
    uint8_t *sync;    /* per block, RT_SYNC_* */
    uint32_t *listed; /* the RT_SYNC_DOUBLE blocks, to round before the next kernels */
    size_t nlisted;
    size_t nblocks; /* of hot, sync and listed */
    bool all;       /* every block is to be rounded (listed is not kept) */
} rt_single;

struct npsoff_env {
    npsoff_integrator integrator;
    npsoff_simd simd;  /* the kernels' variant (step.c), never NPSOFF_SIMD_AUTO */
    rt_single *single; /* the float32 record (single.c); NULL with double precision */
    bool paused;
    uint64_t steps;
    double time;

    /* the hot record */
    double *hot;          /* capacity / RT_LANES blocks of RT_NFIELDS x RT_LANES, 64-byte aligned */
    void *hot_block;      /* the allocation behind hot */
    uint32_t *dense_slot; /* dense index -> object slot */
    size_t capacity;      /* of the hot record and dense_slot, a multiple of RT_LANES */
    size_t nobjects, nawake, nmoving, nstill; /* the runs: see rt_hot */
    size_t nkinematic; /* objects with RT_KINEMATIC: in the last run with the frozen ones */
    size_t nstatic;    /* objects with RT_STATIC (in the last run, beside the frozen) */

    /* object slots */
    rt_object *objects;
    size_t nslots, slot_capacity;
    uint32_t free_object; /* head of the free list, RT_NONE if empty */
    uint32_t head, tail;  /* creation order */

    uint32_t *dirty; /* slots whose cached resultant is stale */
    size_t ndirty;
    uint32_t *bounded; /* slots with an active constraint */
    size_t nbounded;
    size_t list_capacity; /* of dirty and bounded: always >= live objects */

    /* local forces: four arrays of force_capacity slots (see rt_force) */
    rt_force *forces;
    double *force_magnitude; /* as given */
    rt_force_shape *force_shape;
    rt_force_cold *force_cold;
    size_t nforce_slots, force_capacity;
    uint32_t free_force;
    size_t nforces, nawake_forces;

    /* global forces */
    rt_global *globals;
    size_t nglobal_slots, global_capacity;
    uint32_t free_global;
    uint32_t global_head, global_tail;
    size_t nglobals, nawake_globals;
    bool globals_dirty;
    rt_globals sums;

    unsigned threads;    /* parts the step is split into (1 = no pool) */
    size_t parallel_min; /* npsoff_env_def's; 0 = by integrator */
    rt_pool *pool;

    rt_ctl *ctl; /* controls and mappings; NULL until the first is added */

    struct rt_deform_env *deform;     /* shards, burning deforming forces (deform.c); NULL until
                                         the first explosion */
    struct rt_contact_world *contact; /* colliders and contacts (contact.c); NULL until the
                                         first shape or contact setting */
    size_t deform_armed;              /* objects with RT_DEFORM_ARMED set */
    double shard_max_edge;            /* npsoff_env_def's */
};

/* ---- shared between the runtime's files ---- */

/* single.c: brings block b's state into the doubles (once after a step) and lists it to be
 * rounded into the float32 record before the next kernels. */
void rt_single_touch(const npsoff_env *env, size_t b);
/* single.c: every block's state brought into the doubles and taken as written, so that
 * several threads may then read and write the doubles through rt_hot (which then changes
 * nothing shared): contact.c does this before its box pass runs on the pool. */
void rt_single_all_double(const npsoff_env *env);

/* Field f of the object at dense index d.  With single precision the block's doubles are
 * brought up to date first (and taken as written: rt_single). */
static inline double *rt_hot(const npsoff_env *env, int f, size_t d) {
    if (env->single && env->single->sync[d / RT_LANES] != RT_SYNC_DOUBLE) rt_single_touch(env, d / RT_LANES);
    return env->hot + (d / RT_LANES) * (RT_NFIELDS * RT_LANES) + (size_t)f * RT_LANES + d % RT_LANES;
}

/* error.c: every function of runtime/ that returns a failure status has written what it
 * refused with one of these first (shatter.c, spring.c, pool.c, contact_shape.c,
 * contact_broad.c and contact_solve.c excepted: pure helpers whose callers say what failed),
 * so npsoff_runtime_error never shows an older refusal.
 * Each returns its status, for `return rt_fail(...)`. */
#if defined(__GNUC__)
#define RT_PRINTF(f, a) __attribute__((format(printf, f, a)))
#else
#define RT_PRINTF(f, a)
#endif
npsoff_status rt_fail(npsoff_status status, const char *fmt, ...) RT_PRINTF(2, 3);
npsoff_status rt_stale(const char *what);                /* "the WHAT handle is null or stale ..." */
npsoff_status rt_null(const char *what);                 /* NPSOFF_ERR_ARGUMENT: "WHAT is NULL" */
npsoff_status rt_nomem(const char *what);                /* "out of memory WHAT" */
void rt_fmt3(char *buf, size_t size, const double v[3]); /* "(x, y, z)" */
/* The last refusal again, said of one of several things ("force 'engine': ..." or, for an
 * unnamed one, "force 3 (unnamed): ..."), with the status it had. */
npsoff_status rt_refine(const char *kind, const char *name, size_t index);
enum { RT_FMT3 = 80 };         /* room rt_fmt3 needs */
enum { RT_DETAIL_SIZE = 320 }; /* the detail's buffer: a tensor and a sentence */

/* env.c */
rt_object *rt_object_get(const npsoff_env *env, npsoff_object_id id); /* NULL if stale */
void rt_mark_dirty(npsoff_env *env, uint32_t slot);
/* Moves the object in `slot` into the dense run its flags call for. */
void rt_place(npsoff_env *env, uint32_t slot);
/* Recomputes the RT_BOUND_* bits and the bounded list entry. */
void rt_update_bound_flags(npsoff_env *env, uint32_t slot);
bool rt_finite3(const double v[3]);

/* force.c */
npsoff_status rt_check_force_def(const npsoff_force_def *def);
npsoff_status rt_check_global_def(const npsoff_global_def *def);
bool rt_global_same(const npsoff_global_def *a, const npsoff_global_def *b);
/* Adds a checked force; capacity must have been reserved (cannot fail then). */
npsoff_force_id rt_force_insert(npsoff_env *env, uint32_t object, const npsoff_force_def *def, bool copy_name,
                                char *name_copy);
npsoff_status rt_reserve_forces(npsoff_env *env, size_t more);
npsoff_status rt_reserve_globals(npsoff_env *env, size_t more);
npsoff_global_id rt_global_insert(npsoff_env *env, const npsoff_global_def *def, char *name_copy);
void rt_force_release(npsoff_env *env, uint32_t force); /* unlinks and frees one force */
/* The applied origin and force vector of the force in `slot` (clamped), object frame.
 * Inline: the step's re-sum calls it for every force of every dirty object. */
static inline double rt_clamp(double x, double lo, double hi) { return x < lo ? lo : x > hi ? hi : x; }
void rt_force_mapped(const npsoff_env *env, uint32_t slot, double origin[3],
                     double vector[3]); /* control.c */
static inline void rt_force_applied(const npsoff_env *env, uint32_t slot, double origin[3],
                                    double vector[3]) {
    if (env->forces[slot].flags & RT_F_MAPPED) {
        rt_force_mapped(env, slot, origin, vector);
        return;
    }
    const rt_force_shape *sh = &env->force_shape[slot];
    double m = env->force_magnitude[slot];
    /* (Unclamped, rt_clamp would give back the finite m.) */
    if (env->forces[slot].flags & RT_F_CLAMPED)
        m = rt_clamp(m, env->force_cold[slot].magnitude_low, env->force_cold[slot].magnitude_high);
    for (int k = 0; k < 3; k++) {
        origin[k] = sh->origin[k];
        vector[k] = m * sh->unit[k];
    }
}
char *rt_strdup(const char *s, npsoff_status *status); /* NULL name -> NULL, status OK */
void rt_globals_sum(const npsoff_env *env, rt_globals *out);

/* control.c: controls and mappings of objects made from an IR, and their teardown. */
npsoff_status rt_check_ir_controls(const npsoff_ir *ir); /* before anything changes */
npsoff_status rt_reserve_controls(npsoff_env *env, const npsoff_ir *ir);
/* After the object's forces were inserted in IR order: cannot fail once reserved. */
void rt_controls_from_ir(npsoff_env *env, uint32_t object, const npsoff_ir *ir);
void rt_controls_release(npsoff_env *env, uint32_t object); /* before its forces go */
void rt_force_unmap(npsoff_env *env, uint32_t force);       /* its mappings go */
void rt_controls_free(npsoff_env *env);                     /* at destroy */

/* env.c: an object's tensor as stored (xx, xy, xz, yy, yz, zz) as a 3x3. */
void rt_inertia_unpack(const double s[6], double out[3][3]);

/* env.c: new mass properties for an object that lost matter (deform.c).  The origin stays
 * put and the centre of mass, moving to com, takes the body's velocity at that point; the
 * resultant is marked dirty.  NPSOFF_ERR_ARGUMENT (nothing changes) for a tensor that is not
 * symmetric positive definite. */
npsoff_status rt_object_reshape(npsoff_env *env, uint32_t slot, double mass, const double com[3],
                                const double inertia[3][3]);
/* env.c: an impulse on the rigid body (deform.c): j (N s) through the centre of mass and an
 * angular impulse l (N m s) about it, both object frame.  Each change of velocity saturates at
 * the largest finite double. */
void rt_object_impulse(npsoff_env *env, uint32_t slot, const double j[3], const double l[3]);

/* deform.c: deforming forces, shards and bent polygons (docs/deforming.md). */
typedef struct rt_deform rt_deform;         /* an object's polygon states and bends */
typedef struct rt_deform_env rt_deform_env; /* the shards and the burning forces */
/* From rt_resum, for each deforming force of a dirty object: arms it if it is awake and not burning. */
void rt_deform_note(npsoff_env *env, uint32_t object, uint32_t force);
/* From npsoff_force_suspend: a force put to sleep while it burns forgets that it fired, so
 * waking it fires it again even when no step saw it asleep. */
void rt_deform_forget(npsoff_env *env, uint32_t force);
/* Fires the armed deforming forces (allocates; all or nothing per force). */
npsoff_status rt_deform_fire(npsoff_env *env);
/* After the bodies moved: the shards fly, the bends spring, spent forces fall asleep. */
void rt_deform_step(npsoff_env *env, double dt);
void rt_deform_object_release(npsoff_env *env, uint32_t object);
/* An impact's damage (contact.c): a blast at a point of the object's frame against that object
 * alone, with no impulse on the body (the contact gave it its impulse already). */
npsoff_status rt_deform_impact(npsoff_env *env, uint32_t slot, const double local[3], double magnitude,
                               double duration);
/* The polygon states of an object (npsoff_polygon_state), NULL when none has broken. */
const uint8_t *rt_deform_states(const npsoff_env *env, uint32_t slot);
void rt_deform_free(npsoff_env *env);

/* contact.c: contact and collisions, for the environment and the step. */
npsoff_status rt_contact_before(npsoff_env *env,
                                double dt); /* before the kernels: may fail, then nothing moved */
/* After the kernels, before the bounds: never fails.  frozen: how many objects the kernels
 * froze in this step (their state stopped being finite). */
void rt_contact_after(npsoff_env *env, double dt, size_t frozen);
npsoff_status rt_contact_fire(npsoff_env *env);                 /* the impact damage the last step queued */
void rt_contact_object_release(npsoff_env *env, uint32_t slot); /* the object goes: its collider, and its
                                                                   contacts end */
void rt_contact_wake(npsoff_env *env, uint32_t slot);           /* it was changed: it and its island wake */
void rt_contact_wake_all(npsoff_env *env);                      /* a global force changed */
void rt_contact_moved(npsoff_env *env, uint32_t slot);          /* placed by the API */
void rt_contact_free(npsoff_env *env);
/* An IR's collision, made before the object is (so that its failure changes nothing), then
 * given to the new object (cannot fail), or dropped. */
typedef struct rt_cprep rt_cprep;
npsoff_status rt_contact_prepare_ir(npsoff_env *env, const npsoff_ir *ir, rt_cprep **out);
void rt_contact_attach(npsoff_env *env, uint32_t slot, rt_cprep *prep);
void rt_contact_prep_drop(rt_cprep *prep);

/* step.c */
void rt_resum(npsoff_env *env, uint32_t slot); /* the cached resultant of one object */
void rt_prepare(npsoff_env *env);              /* dirty resultants and global sums */
/* The variant `want` resolves to (AUTO: NPSOFF_SIMD, else the widest), or NPSOFF_ERR_ARGUMENT
 * with the detail written when this build or processor cannot run it. */
npsoff_status rt_simd_choose(npsoff_simd want, npsoff_simd *out);

/* constrain.c: begin keeps a bounded object's state before the step; rt_constrain applies its
 * bounds after its update (not frozen) over that step of dt. */
void rt_constrain_begin(npsoff_env *env, uint32_t slot);
void rt_constrain(npsoff_env *env, uint32_t slot, double dt);

/* rotation.c */
void rt_quat_normalize(double q[4]);
void rt_quat_to_matrix(const double q[4], double r[3][3]);               /* world from object, row-major */
void rt_rotate(const double q[4], const double v[3], double out[3]);     /* R v */
void rt_rotate_inv(const double q[4], const double v[3], double out[3]); /* R^T v */
/* The orientation (world from object) and angular velocity (object frame) of the object at a
 * dense index, to and from the principal-frame state; put needs the object's axes set. */
void rt_quat_get(const npsoff_env *env, uint32_t dense, double q[4]);
void rt_quat_put(npsoff_env *env, uint32_t dense, const double q[4]);
void rt_omega_get(const npsoff_env *env, uint32_t dense, double w[3]);
void rt_omega_put(npsoff_env *env, uint32_t dense, const double w[3]);
void rt_quat_mul(const double a[4], const double b[4], double out[4]); /* a b */
/* The principal frame of a symmetric tensor (xx, xy, xz, yy, yz, zz): axes, the unit
 * quaternion object from principal (exactly (1, 0, 0, 0) for a diagonal tensor), and the
 * moments.  Jacobi's method; false if a moment is not positive or the sweep does not settle. */
bool rt_principal(const double s[6], double axes[4], double moment[3]);

/* pool.c: a persistent pool of worker threads.  run() calls fn(ctx, part, nparts) for every
 * part in 0 .. nparts - 1, part 0 on the caller's thread, and returns when all are done. */
npsoff_status rt_pool_create(unsigned workers, rt_pool **out);
void rt_pool_destroy(rt_pool *pool);
unsigned rt_pool_parts(const rt_pool *pool); /* workers + 1 */
void rt_pool_run(rt_pool *pool, void (*fn)(void *ctx, unsigned part, unsigned nparts), void *ctx);

/* The edit distance of a (na bytes) and word b, for the drive scripts' did-you-mean (script.c);
 * 99 when either is 63 bytes or longer. */
size_t rt_edit_distance(const char *a, size_t na, const char *b);

#endif
