/* odebench.c - the peer of simbench: the same free bodies and forces (simscene.h) stepped by
 * ODE, a general rigid-body engine (Debian libode-dev): dBodyAddRelForceAtRelPos for every
 * force every step, then dWorldQuickStep; no geoms, no joints, no collision, gravity through
 * dWorldSetGravity.  A separate program so our runtime is never linked with ODE.
 * Prints one line per scene, "ode N F STEPS_PER_S NS_PER_BODY_STEP NS_PER_FORCE REPS
 * STEPS_PER_REP" (or "ode N F skipped REASON"), and before them the states of the check scene,
 * "ode-state I X Y Z QW QX QY QZ", for sim_bench.sh to hand to simbench.
 * usage: odebench [MAX_N] */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <ode/ode.h>

#include "simscene.h"

#ifndef ODEBENCH_VERSION
#define ODEBENCH_VERSION "(version unknown)"
#endif

/* ODE's quick step costs a few hundred nanoseconds a body, so a million-body step takes about
 * a third of a second: past this many seconds of stepping for one scene the repetitions are
 * cut (the line says how many were run). */
#define ODE_SCENE_BUDGET_S 4.0
#define FIT_N 100000 /* simbench's N of the linear fit over F */

typedef struct ode_scene {
    size_t n;
    unsigned f;
    dWorldID world;
    dBodyID *bodies;
    scene_object *init; /* n initial states, to put the bodies back */
    double *forces;     /* n * f * 6: force vector, then point, body frame */
    unsigned since_reset;
} ode_scene;

static void set_state(dBodyID b, const scene_object *o) {
    double w[3];
    scene_rotate(o->quat, o->omega, w); /* ODE's angular velocity is in the world frame */
    dBodySetPosition(b, o->position[0], o->position[1], o->position[2]);
    dBodySetQuaternion(b, o->quat);
    dBodySetLinearVel(b, o->velocity[0], o->velocity[1], o->velocity[2]);
    dBodySetAngularVel(b, w[0], w[1], w[2]);
}

static void scene_reset(ode_scene *s) {
    for (size_t i = 0; i < s->n; i++)
        set_state(s->bodies[i], &s->init[i]);
    s->since_reset = 0;
}

static int scene_build(ode_scene *s, size_t n, unsigned f) {
    memset(s, 0, sizeof *s);
    s->n = n;
    s->f = f;
    s->bodies = malloc(n * sizeof *s->bodies);
    s->init = malloc(n * sizeof *s->init);
    s->forces = malloc(n * f * 6 * sizeof *s->forces);
    scene_force *fs = malloc(f * sizeof *fs);
    if (!s->bodies || !s->init || !s->forces || !fs) {
        free(fs);
        return -1;
    }
    s->world = dWorldCreate();
    dWorldSetGravity(s->world, 0, -SCENE_GRAVITY, 0);
    for (size_t i = 0; i < n; i++) {
        scene_object *o = &s->init[i];
        scene_object_get(i, o, f, fs);
        dBodyID b = dBodyCreate(s->world);
        dMass m;
        /* ODE's I12 is the matrix element, products of inertia already negated: as ours. */
        dMassSetParameters(&m, o->mass, 0, 0, 0, o->inertia[0][0], o->inertia[1][1], o->inertia[2][2],
                           o->inertia[0][1], o->inertia[0][2], o->inertia[1][2]);
        dBodySetMass(b, &m);
        set_state(b, o);
        s->bodies[i] = b;
        double *p = s->forces + i * f * 6;
        for (unsigned k = 0; k < f; k++, p += 6) {
            for (int c = 0; c < 3; c++) {
                p[c] = fs[k].direction[c] * fs[k].magnitude;
                p[3 + c] = fs[k].origin[c];
            }
        }
    }
    free(fs);
    return 0;
}

static void scene_free(ode_scene *s) {
    if (s->world) dWorldDestroy(s->world); /* and its bodies */
    free(s->bodies);
    free(s->init);
    free(s->forces);
}

/* One frame as a simulator using ODE would run it: every force added, then the step. */
static void scene_step(ode_scene *s) {
    const double *p = s->forces;
    for (size_t i = 0; i < s->n; i++) {
        dBodyID b = s->bodies[i];
        for (unsigned k = 0; k < s->f; k++, p += 6)
            dBodyAddRelForceAtRelPos(b, p[0], p[1], p[2], p[3], p[4], p[5]);
    }
    dWorldQuickStep(s->world, SCENE_DT);
}

/* Seconds spent in nsteps steps; the resets that keep the spin bounded are not counted. */
static double run_steps(ode_scene *s, unsigned long nsteps) {
    double total = 0;
    while (nsteps > 0) {
        if (s->since_reset >= SCENE_RESET_STEPS) scene_reset(s);
        unsigned long batch = SCENE_RESET_STEPS - s->since_reset;
        if (batch > nsteps) batch = nsteps;
        double t0 = scene_cpu_now(); /* one thread: its CPU time (simscene.h) */
        for (unsigned long k = 0; k < batch; k++)
            scene_step(s);
        total += scene_cpu_now() - t0;
        s->since_reset += (unsigned)batch;
        nsteps -= batch;
    }
    return total;
}

/* Warm-up: caches, ODE's step arena, the first-touch page faults.  The first step is left
 * out of the estimate, as in simbench.  Returns the estimated seconds per step. */
static double warm_up(ode_scene *s) {
    unsigned long warm = 0;
    double tw = 0;
    run_steps(s, 1);
    do {
        tw += run_steps(s, 1);
        warm++;
    } while (tw < SCENE_WARMUP_S);
    return tw / (double)warm;
}

static int all_finite(const ode_scene *s) {
    for (size_t i = 0; i < s->n; i++) {
        const dReal *p = dBodyGetPosition(s->bodies[i]);
        const dReal *w = dBodyGetAngularVel(s->bodies[i]);
        for (int c = 0; c < 3; c++)
            if (!isfinite(p[c]) || !isfinite(w[c])) return 0;
    }
    return 1;
}

/* The check that both programs step the same scene: CHECK_N x CHECK_F stepped CHECK_STEPS
 * times from its initial state, every position and orientation printed for simbench to compare
 * with its own semi-implicit Euler (the same first-order scheme for the linear motion as
 * QuickStep's). */
static int print_check_states(void) {
    ode_scene s;
    if (scene_build(&s, SCENE_CHECK_N, SCENE_CHECK_F) != 0) {
        scene_free(&s);
        return -1;
    }
    for (int k = 0; k < SCENE_CHECK_STEPS; k++)
        scene_step(&s);
    for (size_t i = 0; i < s.n; i++) {
        const dReal *p = dBodyGetPosition(s.bodies[i]), *q = dBodyGetQuaternion(s.bodies[i]);
        printf("ode-state %zu %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", i, p[0], p[1], p[2], q[0], q[1],
               q[2], q[3]);
    }
    scene_free(&s);
    return 0;
}

int main(int argc, char **argv) {
    size_t max_n = (size_t)-1;
    if (argc > 2 || (argc == 2 && (max_n = (size_t)strtoull(argv[1], NULL, 10)) == 0)) {
        fprintf(stderr, "usage: odebench [MAX_N]\n");
        return 2;
    }
    dInitODE2(0);
    /* The build passes the version pkg-config reports; ODE itself does not say. */
    printf("# odebench: ODE %s, %s precision\n", ODEBENCH_VERSION,
           dCheckConfiguration("ODE_double_precision") ? "double" : "single");
    int rc = 0;
    if (print_check_states() != 0) printf("# odebench: no memory for the check scene\n");
    for (size_t ni = 0; ni < SCENE_NN && scene_ns[ni] <= max_n; ni++) {
        size_t n = scene_ns[ni];
        /* At simbench's N of the linear fit the four scenes are measured together, their
         * repetitions in turn, as simbench does: load from other programs then hits them
         * alike.  The others one after the other, to keep at most one scene in memory. */
        size_t together = n == FIT_N ? SCENE_NF : 1;
        for (size_t f0 = 0; f0 < SCENE_NF; f0 += together) {
            ode_scene s[SCENE_NF];
            unsigned long per_rep[SCENE_NF];
            double best[SCENE_NF];
            int reps = SCENE_REPS, built = 1;
            for (size_t k = 0; k < together; k++) {
                if (scene_build(&s[k], n, scene_fs[f0 + k]) != 0) built = 0;
            }
            if (!built) {
                for (size_t k = 0; k < together; k++) {
                    printf("ode %zu %u skipped out-of-memory\n", n, scene_fs[f0 + k]);
                    scene_free(&s[k]);
                }
                continue;
            }
            for (size_t k = 0; k < together; k++) {
                double est = warm_up(&s[k]);
                per_rep[k] = (unsigned long)ceil(SCENE_MEASURE_S / est);
                if (per_rep[k] < 1) per_rep[k] = 1;
                while (reps > 1 && (double)reps * (double)per_rep[k] * est > ODE_SCENE_BUDGET_S)
                    reps--;
                best[k] = 1e30;
                scene_reset(&s[k]);
            }
            for (int r = 0; r < reps; r++) {
                for (size_t k = 0; k < together; k++) {
                    double t = run_steps(&s[k], per_rep[k]) / (double)per_rep[k];
                    if (t < best[k]) best[k] = t;
                }
            }
            for (size_t k = 0; k < together; k++) {
                unsigned f = scene_fs[f0 + k];
                if (!all_finite(&s[k])) {
                    printf("ode %zu %u invalid non-finite-state\n", n, f);
                    rc = 1;
                } else {
                    printf("ode %zu %u %.6g %.6g %.6g %d %lu\n", n, f, 1 / best[k], best[k] * 1e9 / (double)n,
                           best[k] * 1e9 / ((double)n * f), reps, per_rep[k]);
                }
                scene_free(&s[k]);
            }
            fflush(stdout);
        }
    }
    dCloseODE();
    return rc;
}
