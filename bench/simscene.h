/* simscene.h - the benchmark scene both simulation benchmarks build: N free bodies with F
 * forces each, drawn from one fixed-seed generator so simbench (our runtime) and odebench
 * (ODE) step exactly the same bodies and forces without linking each other.  Header only:
 * each program is one translation unit. */
#ifndef OFFC_BENCH_SIMSCENE_H
#define OFFC_BENCH_SIMSCENE_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <time.h>

#define SCENE_SEED 0x5eed0f0e8041060dULL
#define SCENE_DT 0.01         /* seconds per step: the paper's frame rates are 10-20 Hz */
#define SCENE_GRAVITY 9.80665 /* m/s^2 along -Y, a global force in both engines */
/* A body under a constant body-frame torque spins ever faster; after a few thousand steps
 * at dt = 0.01 s any explicit integrator (ODE's too) goes unstable and the timing would be of
 * NaN handling.  Both benchmarks therefore put every body back to its initial state, outside
 * the timed region, before this many steps have accumulated (2.56 s of simulated time keeps
 * the spin below ~50 rad/s, omega dt < 0.5). */
#define SCENE_RESET_STEPS 256
#define SCENE_MEASURE_S 0.2 /* seconds of stepping per repetition, at least */
#define SCENE_WARMUP_S 0.05
#define SCENE_REPS 3 /* best of */
/* The scene both programs step from its initial state and compare (no resets). */
#define SCENE_CHECK_N 10
#define SCENE_CHECK_F 5
#define SCENE_CHECK_STEPS 100

/* The scene sizes of the issue: N objects x F forces per object. */
static const size_t scene_ns[] = {1, 5, 10, 1000, 100000, 1000000};
static const unsigned scene_fs[] = {1, 5, 10, 20};
#define SCENE_NN (sizeof scene_ns / sizeof scene_ns[0])
#define SCENE_NF (sizeof scene_fs / sizeof scene_fs[0])

typedef struct scene_rng {
    uint64_t s;
} scene_rng;

/* splitmix64: tiny, fast, and the same sequence on every machine. */
static inline uint64_t scene_next_u64(scene_rng *r) {
    uint64_t z = (r->s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

/* Uniform in [lo, hi). */
static inline double scene_uniform(scene_rng *r, double lo, double hi) {
    return lo + (hi - lo) * ((double)(scene_next_u64(r) >> 11) * 0x1.0p-53);
}

/* A uniformly distributed unit vector of n (3 or 4) components, by rejection from the cube
 * (the count of draws depends only on the sequence, so both programs agree). */
static inline void scene_unit(scene_rng *r, double *v, int n) {
    for (;;) {
        double len2 = 0;
        for (int i = 0; i < n; i++) {
            v[i] = scene_uniform(r, -1, 1);
            len2 += v[i] * v[i];
        }
        if (len2 > 1e-4 && len2 <= 1) {
            double inv = 1 / sqrt(len2);
            for (int i = 0; i < n; i++)
                v[i] *= inv;
            return;
        }
    }
}

typedef struct scene_object {
    double mass;          /* kg, 1 .. 10 */
    double inertia[3][3]; /* about the centre of mass (at the origin), symmetric,
                             diagonally dominant: positive definite */
    double quat[4];       /* w x y z, world from object */
    double position[3];   /* world, m */
    double velocity[3];   /* world, m/s */
    double omega[3];      /* object frame, rad/s */
} scene_object;

typedef struct scene_force {
    double origin[3];    /* object frame, m: off the centre of mass, so it makes torque */
    double direction[3]; /* object frame, unit */
    double magnitude;    /* N */
} scene_force;

/* Object i draws from a stream of its own, its state first and then its forces in order, so
 * the scene of F forces is the first F forces of the scene of 20: a program may build a scene
 * once and add forces to it (simbench does at large N) and still step the same scene as a
 * program that builds each afresh (odebench). */
static inline scene_rng scene_object_rng(size_t i) {
    scene_rng r = {SCENE_SEED ^ ((uint64_t)i * 0xd1b54a32d192ed03ULL)};
    r.s = scene_next_u64(&r); /* decorrelate neighbouring seeds */
    return r;
}

/* Object i of the scene and its first nforces forces. */
static inline void scene_object_get(size_t index, scene_object *o, unsigned nforces, scene_force *f) {
    scene_rng rr = scene_object_rng(index), *r = &rr;
    o->mass = scene_uniform(r, 1, 10);
    /* Diagonal 0.4..0.6 m^2 per kg (a body about 1.5 m across); products at most 0.03: the
     * principal moments are within 0.06 of the diagonal (Gershgorin), so the largest, at most
     * 0.66, is below the sum of the other two, at least 0.68: the triangle inequality holds, as
     * a real body's does, and the runtime accepts every one.  (The diagonal was 0.3..0.6, on the
     * inequality's edge: object 184,907 broke it, and from the day the runtime learnt the rule
     * every scene of a million objects was refused.) */
    for (int i = 0; i < 3; i++)
        o->inertia[i][i] = o->mass * scene_uniform(r, 0.4, 0.6);
    for (int i = 0; i < 3; i++)
        for (int j = i + 1; j < 3; j++)
            o->inertia[i][j] = o->inertia[j][i] = o->mass * scene_uniform(r, -0.03, 0.03);
    scene_unit(r, o->quat, 4);
    for (int i = 0; i < 3; i++)
        o->position[i] = scene_uniform(r, -500, 500);
    for (int i = 0; i < 3; i++)
        o->velocity[i] = scene_uniform(r, -5, 5);
    for (int i = 0; i < 3; i++)
        o->omega[i] = scene_uniform(r, -1, 1);
    for (unsigned k = 0; k < nforces; k++) {
        for (int i = 0; i < 3; i++)
            f[k].origin[i] = scene_uniform(r, -0.25, 0.25);
        scene_unit(r, f[k].direction, 3);
        f[k].magnitude = scene_uniform(r, 0.5, 5);
    }
}

/* The "throttle" of the modified-forces regime: every force alternates between 90% and 110%
 * of its base magnitude, so each step sees a new value (no engine can skip it as unchanged)
 * and the average stays the base. */
static inline double scene_throttle(double base, uint64_t step) { return base * ((step & 1u) ? 1.1 : 0.9); }

/* v rotated by the unit quaternion q (w x y z): q v q*. */
static inline void scene_rotate(const double q[4], const double v[3], double out[3]) {
    double w = q[0], x = q[1], y = q[2], z = q[3];
    out[0] = (1 - 2 * (y * y + z * z)) * v[0] + 2 * (x * y - w * z) * v[1] + 2 * (x * z + w * y) * v[2];
    out[1] = 2 * (x * y + w * z) * v[0] + (1 - 2 * (x * x + z * z)) * v[1] + 2 * (y * z - w * x) * v[2];
    out[2] = 2 * (x * z - w * y) * v[0] + 2 * (y * z + w * x) * v[1] + (1 - 2 * (x * x + y * y)) * v[2];
}

static inline double scene_now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec / 1e9;
}

/* The calling thread's CPU time: what a single-threaded step is timed with.  The machine we
 * measure on is shared, and the wall clock counts the time other programs had the core (the
 * figures swung 2-4x with the load); the thread's CPU time does not.  Both engines' one-thread
 * figures use it; a step on several threads, and the bandwidth floor, use the wall clock. */
static inline double scene_cpu_now(void) {
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return (double)t.tv_sec + (double)t.tv_nsec / 1e9;
}

#endif
