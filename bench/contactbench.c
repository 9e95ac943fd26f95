/* contactbench.c - the runtime's contact on the pile of pilescene.h: N spheres and boxes poured
 * into an open box and settled, ms per step and ns per body-step, one thread and two, with
 * the pile's penetration, drift and sleepers; and the broadphase alone on up to 1,000,000
 * moving boxes.  Links only libnpsoffrt.a, as a simulator would (the broadphase alone is timed
 * through the runtime's internal header, runtime/contact_internal.h, as no public call runs it
 * by itself).  Prints one PILE_LINE per scene (the peers print the same lines) and
 *   broad N SECONDS_PER_CALL PAIRS CPU_SECONDS_PER_CALL ORDER_S MERGE_S SWEEP_S ORDER_CPU_S
 *         MERGE_CPU_S SWEEP_CPU_S SWEEP_VARIANT
 *   floor N STREAM_S GATHER_S WRITE_S STREAM_CPU_S GATHER_CPU_S WRITE_CPU_S
 *   simd VARIANT BROADPHASE_SWEEP
 * (the broadphase's best call of 18 on the wall clock, the CPU time of all threads in that
 * call, its phases on the wall clock and in CPU time, and the sweep that ran: the widest
 * this processor runs, or the one NPSOFF_SIMD names; the floor, in the same run on one thread,
 * best of 5 on the wall clock and in CPU time: one pass reading the N boxes in memory order,
 * one reading them in the broadphase's spatial order, as it must, and writing that many pairs)
 * (the step kernels' clone the runtime runs, npsoff_simd_name's: the one NPSOFF_SIMD names,
 * else the widest this build and processor run, runtime/step.c; and the broadphase's sweep,
 * avx512, avx2 or scalar; the rest of the contact code is scalar C),
 * and, for the Mover drive's scene of free-falling cubes that never touch, the free line below.
 * usage: contactbench pile N THREADS | contactbench broad N THREADS | contactbench simd |
 *        contactbench free N THREADS box|none */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "npsoff/contact.h"
#include "npsoff/runtime.h"

#include "../runtime/contact_internal.h"
#include "pilescene.h"

static void die(const char *what, npsoff_status st) {
    fprintf(stderr, "contactbench: %s: %s\n", what, npsoff_status_string(st));
    exit(1);
}

static double cpu_now(void) {
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int pile(size_t n, unsigned threads) {
    pile_scene s;
    pile_make(&s, n);
    if (!s.body) return 1;
    npsoff_env_def ed = npsoff_env_default_def();
    ed.threads = threads;
    ed.integrator = NPSOFF_INTEGRATOR_SEMI_IMPLICIT; /* as Bullet and ODE integrate */
    npsoff_env *env;
    npsoff_status st = npsoff_env_create(&ed, &env);
    if (st != NPSOFF_OK) die("env", st);
    npsoff_global_def g = npsoff_global_default_def();
    if ((st = npsoff_env_add_global(env, &g, NULL)) != NPSOFF_OK) die("gravity", st);
    double wc[5][3], wh[5][3];
    pile_walls(&s, wc, wh);
    for (int i = 0; i < 5; i++) {
        npsoff_object_def d = npsoff_object_default_def();
        memcpy(d.position, wc[i], sizeof d.position);
        d.elasticity = 1;
        npsoff_object_id id;
        if ((st = npsoff_env_add_object(env, &d, &id)) != NPSOFF_OK) die("wall", st);
        npsoff_collision_def c = npsoff_collision_default_def();
        c.shape = NPSOFF_SHAPE_BOX;
        memcpy(c.half_extent, wh[i], sizeof c.half_extent);
        c.is_static = true;
        c.friction = 1;
        if ((st = npsoff_object_set_collision(env, id, &c)) != NPSOFF_OK) die("wall shape", st);
    }
    npsoff_object_id *ids = malloc(n * sizeof *ids);
    pile_body *before = malloc(n * sizeof *before);
    if (!ids || !before) return 1;
    for (size_t i = 0; i < n; i++) {
        const pile_body *b = &s.body[i];
        npsoff_object_def d = npsoff_object_default_def();
        memcpy(d.position, b->position, sizeof d.position);
        memcpy(d.linear_velocity, b->velocity, sizeof d.linear_velocity);
        d.mass = b->mass;
        d.elasticity = PILE_ELASTICITY;
        for (int k = 0; k < 3; k++)
            d.inertia[k][k] = b->inertia;
        if ((st = npsoff_env_add_object(env, &d, &ids[i])) != NPSOFF_OK) die("body", st);
        if ((st = npsoff_object_set_quaternion(env, ids[i], b->quat)) != NPSOFF_OK) die("quaternion", st);
        npsoff_collision_def c = npsoff_collision_default_def();
        if (b->box) {
            c.shape = NPSOFF_SHAPE_BOX;
            c.half_extent[0] = c.half_extent[1] = c.half_extent[2] = PILE_HALF;
        } else {
            c.shape = NPSOFF_SHAPE_SPHERE;
            c.radius = PILE_RADIUS;
        }
        c.friction = PILE_FRICTION;
        if ((st = npsoff_object_set_collision(env, ids[i], &c)) != NPSOFF_OK) die("body shape", st);
    }
    int nsteps = (int)lround(PILE_SETTLE_S / PILE_DT),
        drift_at = nsteps - (int)lround(PILE_DRIFT_S / PILE_DT);
    /* CONTACT_BENCH_TRACE=K: every K steps, the contact's statistics and the CPU time of those
     * steps on standard error (where the pile is in its settling, and what a step then costs). */
    const char *trace_env = getenv("CONTACT_BENCH_TRACE");
    int trace = trace_env ? atoi(trace_env) : 0;
    double t0 = pile_now(), tc = cpu_now();
    for (int k = 0; k < nsteps; k++) {
        if (k == drift_at)
            for (size_t i = 0; i < n; i++)
                if ((st = npsoff_object_get(env, ids[i], NPSOFF_POSITION, before[i].position)) != NPSOFF_OK)
                    die("get", st);
        if ((st = npsoff_env_step(env, PILE_DT)) != NPSOFF_OK) die("step", st);
        if (trace > 0 && (k + 1) % trace == 0) {
            npsoff_contact_stats ts;
            npsoff_env_contact_stats_get(env, &ts);
            double c = cpu_now();
            fprintf(stderr,
                    "trace step %d t %.2f cpu_ms %.2f pairs %zu touching %zu points %zu impacts %zu "
                    "islands %zu asleep %zu rest_sweeps %u push_sweeps %u manifolds %zu rest_visits %zu\n",
                    k + 1, (k + 1) * PILE_DT, 1e3 * (c - tc) / trace, ts.pairs, ts.touching, ts.points,
                    ts.impacts, ts.islands, ts.sleeping_bodies, ts.rest_sweeps, ts.push_sweeps, ts.manifolds,
                    ts.rest_visits);
            tc = c;
        }
    }
    double ms = 1e3 * (pile_now() - t0) / nsteps;
    for (size_t i = 0; i < n; i++) {
        npsoff_object_get(env, ids[i], NPSOFF_POSITION, s.body[i].position);
        npsoff_object_get_quaternion(env, ids[i], s.body[i].quat);
    }
    npsoff_contact_stats cs;
    npsoff_env_contact_stats_get(env, &cs);
    pile_measure m;
    if (pile_measure_of(&s, before, &m) != 0) return 1;
    printf(PILE_LINE, threads == 1 ? "offc-1" : "offc-2", n, nsteps, ms, m.depth, m.mean_depth, m.drift,
           cs.sleeping_bodies, m.escaped);
    npsoff_env_destroy(env);
    free(ids);
    free(before);
    free(s.body);
    return 0;
}

/* The broadphase alone: n boxes of a sphere's size spread at the pile's density over a slab,
 * all moving, each call after moving every box a little (so its sorts start from last call's
 * order, as in a step). */
/* What no broadphase of these boxes can beat on this machine: read the boxes once in memory
 * order, once in a spatial order (the order of the first members of the pairs, which is the
 * broadphase's), and write npairs pairs. */
static void floor_of(const float (*box)[6], size_t n, const rt_pair *pairs, size_t npairs) {
    uint32_t *order = malloc(n * sizeof *order);
    rt_pair *out = malloc((npairs + 1) * sizeof *out);
    uint8_t *seen = calloc(n, 1);
    if (!order || !out || !seen) return;
    size_t k = 0;
    for (size_t i = 0; i < npairs; i++)
        if (!seen[pairs[i].a]) seen[pairs[i].a] = 1, order[k++] = pairs[i].a;
    for (size_t i = 0; i < n; i++)
        if (!seen[i]) order[k++] = (uint32_t)i;
    double best[6] = {INFINITY, INFINITY, INFINITY, INFINITY, INFINITY, INFINITY};
    volatile float sink = 0;
    for (int rep = 0; rep < 5; rep++) {
        double t0 = pile_now(), c0 = cpu_now();
        float acc = 0;
        for (size_t i = 0; i < n; i++)
            acc += box[i][0] + box[i][5];
        double t1 = pile_now(), c1 = cpu_now();
        for (size_t i = 0; i < n; i++)
            acc += box[order[i]][0] + box[order[i]][5];
        double t2 = pile_now(), c2 = cpu_now();
        for (size_t i = 0; i < npairs; i++)
            out[i].a = (uint32_t)i, out[i].b = (uint32_t)(i + 1);
        double t3 = pile_now(), c3 = cpu_now();
        sink = acc + (float)out[npairs / 2].b;
        best[0] = fmin(best[0], t1 - t0), best[1] = fmin(best[1], t2 - t1), best[2] = fmin(best[2], t3 - t2);
        best[3] = fmin(best[3], c1 - c0), best[4] = fmin(best[4], c2 - c1), best[5] = fmin(best[5], c3 - c2);
    }
    (void)sink;
    printf("floor %zu %.6g %.6g %.6g %.6g %.6g %.6g\n", n, best[0], best[1], best[2], best[3], best[4],
           best[5]);
    free(order);
    free(out);
    free(seen);
}

/* A broadphase with the sweep the runtime would give it: the variant an environment resolves
 * (rt_simd_choose: NPSOFF_SIMD, else the widest), as rt_contact_before sets it each step. */
static rt_broad *broad_new(void) {
    npsoff_simd v;
    npsoff_status st = rt_simd_choose(NPSOFF_SIMD_AUTO, &v);
    if (st != NPSOFF_OK) {
        fprintf(stderr, "contactbench: %s\n", npsoff_runtime_error());
        exit(2);
    }
    rt_broad *bp;
    if (rt_broad_new(&bp) != NPSOFF_OK) die("broadphase", NPSOFF_ERR_NOMEM);
    (void)rt_broad_set_variant(bp, v); /* one it cannot run leaves the widest, as in a step */
    return bp;
}

static int broad(size_t n, unsigned threads) {
    rt_broad *bp = broad_new();
    rt_pool *pool = NULL;
    if (threads > 1 && rt_pool_create(threads - 1, &pool) != NPSOFF_OK) return 1;
    float(*box)[6] = malloc(n * sizeof *box);
    uint8_t *moving = malloc(n);
    double(*c)[3] = malloc(n * sizeof *c);
    if (!box || !moving || !c) return 1;
    pile_rng r = {PILE_SEED};
    double side = sqrt((double)n / PILE_LAYERS) * 2 * PILE_RADIUS;
    for (size_t i = 0; i < n; i++) {
        c[i][0] = pile_uniform(&r, -side / 2, side / 2);
        c[i][1] = pile_uniform(&r, 0, PILE_LAYERS * 2 * PILE_RADIUS);
        c[i][2] = pile_uniform(&r, -side / 2, side / 2);
        moving[i] = 1;
    }
    const int calls = 20;
    double best = INFINITY, best_cpu = 0, phases[6] = {0, 0, 0, 0, 0, 0};
    size_t npairs = 0;
    for (int k = 0; k < calls; k++) {
        for (size_t i = 0; i < n; i++) {
            for (int j = 0; j < 3; j++) {
                c[i][j] += pile_uniform(&r, -0.005, 0.005);
                box[i][j] = (float)(c[i][j] - PILE_RADIUS);
                box[i][3 + j] = (float)(c[i][j] + PILE_RADIUS);
            }
        }
        double t0 = pile_now(), c0 = cpu_now();
        /* as a step calls it: the pairs left in the sweep's parts */
        if (rt_broad_find(bp, (const float(*)[6])box, moving, n, pool) != NPSOFF_OK) return 1;
        double t = pile_now() - t0, ct = cpu_now() - c0;
        if (k >= 2 && t < best) {
            best = t;
            best_cpu = ct;
            rt_broad_times(bp, phases);
        }
    }
    npairs = 0;
    for (unsigned p = 0; p < rt_broad_nparts(bp); p++) {
        size_t np;
        (void)rt_broad_part(bp, p, &np);
        npairs += np;
    }
    printf("broad %zu %.6g %zu %.6g %.6g %.6g %.6g %.6g %.6g %.6g %s\n", n, best, npairs, best_cpu, phases[0],
           phases[1], phases[2], phases[3], phases[4], phases[5], rt_broad_variant(bp));
    /* The pairs in the order of their first members' first appearance: the spatial order. */
    rt_pair *copy = malloc((npairs + 1) * sizeof *copy);
    if (copy) {
        size_t at = 0;
        for (unsigned p = 0; p < rt_broad_nparts(bp); p++) {
            size_t np;
            const rt_pair *pp = rt_broad_part(bp, p, &np);
            if (np) memcpy(copy + at, pp, np * sizeof *copy);
            at += np;
        }
        floor_of((const float(*)[6])box, n, copy, npairs);
        free(copy);
    }
    rt_broad_free(bp);
    if (pool) rt_pool_destroy(pool);
    free(box);
    free(moving);
    free(c);
    return 0;
}

/* The Mover drive bench's scene without the Mover: n cubes of 1 m (700 kg) on a square grid
 * 3 m apart in X and Z, spinning, falling under gravity, never touching; collision shape the
 * box of their bounds (or none).  CPU time per step of all threads (best of 5 runs of 100
 * steps after 20 to warm up) and a hash of the final states (to check that a change to the
 * contact pipeline changes no result):
 *   free N THREADS SHAPE WALL_MS_PER_STEP CPU_MS_PER_STEP HASH */
static int free_fall(size_t n, unsigned threads, bool shape) {
    npsoff_env_def ed = npsoff_env_default_def();
    ed.threads = threads;
    npsoff_env *env;
    npsoff_status st = npsoff_env_create(&ed, &env);
    if (st != NPSOFF_OK) die("env", st);
    npsoff_global_def g = npsoff_global_default_def();
    if ((st = npsoff_env_add_global(env, &g, NULL)) != NPSOFF_OK) die("gravity", st);
    npsoff_object_id *ids = malloc(n * sizeof *ids);
    if (!ids) return 1;
    size_t side = (size_t)ceil(sqrt((double)n));
    for (size_t i = 0; i < n; i++) {
        npsoff_object_def d = npsoff_object_default_def();
        d.position[0] = 3.0 * (double)(i % side);
        d.position[2] = 3.0 * (double)(i / side);
        d.angular_velocity[0] = 0.3, d.angular_velocity[1] = 0.2, d.angular_velocity[2] = 0.1;
        d.mass = 700;
        d.elasticity = 0.5;
        for (int k = 0; k < 3; k++)
            d.inertia[k][k] = 700.0 / 6;
        if ((st = npsoff_env_add_object(env, &d, &ids[i])) != NPSOFF_OK) die("body", st);
        if (!shape) continue;
        npsoff_collision_def c = npsoff_collision_default_def();
        c.shape = NPSOFF_SHAPE_BOX;
        c.half_extent[0] = c.half_extent[1] = c.half_extent[2] = 0.5;
        if ((st = npsoff_object_set_collision(env, ids[i], &c)) != NPSOFF_OK) die("body shape", st);
    }
    double best_wall = INFINITY, best_cpu = INFINITY;
    for (int k = 0; k < 20; k++)
        if ((st = npsoff_env_step(env, 0.01)) != NPSOFF_OK) die("step", st);
    for (int rep = 0; rep < 5; rep++) {
        double t0 = pile_now(), c0 = cpu_now();
        for (int k = 0; k < 100; k++)
            if ((st = npsoff_env_step(env, 0.01)) != NPSOFF_OK) die("step", st);
        best_wall = fmin(best_wall, (pile_now() - t0) / 100);
        best_cpu = fmin(best_cpu, (cpu_now() - c0) / 100);
    }
    uint64_t h = 1469598103934665603u;
    for (size_t i = 0; i < n; i++) {
        double s[7];
        npsoff_object_get(env, ids[i], NPSOFF_POSITION, s);
        npsoff_object_get_quaternion(env, ids[i], s + 3);
        unsigned char b[sizeof s];
        memcpy(b, s, sizeof s);
        for (size_t j = 0; j < sizeof b; j++)
            h = (h ^ b[j]) * 1099511628211u;
    }
    printf("free %zu %u %s %.4f %.4f %016llx\n", n, threads, shape ? "box" : "none", 1e3 * best_wall,
           1e3 * best_cpu, (unsigned long long)h);
    npsoff_env_destroy(env);
    free(ids);
    return 0;
}

int main(int argc, char **argv) {
    if (argc == 2 && !strcmp(argv[1], "simd")) {
        /* The step kernels' clone as the runtime chooses it for an environment (rt_simd_choose:
         * NPSOFF_SIMD when it names one, else the widest this build and processor run), not
         * the processor's widest: a forced variant is named as the one that ran. */
        npsoff_simd v;
        if (rt_simd_choose(NPSOFF_SIMD_AUTO, &v) != NPSOFF_OK) {
            fprintf(stderr, "contactbench: %s\n", npsoff_runtime_error());
            return 2;
        }
        rt_broad *bp = broad_new();
        printf("simd %s %s\n", npsoff_simd_name(v), rt_broad_variant(bp)); /* the sweep a step would run */
        rt_broad_free(bp);
        return 0;
    }
    if (argc == 5 && !strcmp(argv[1], "free"))
        return free_fall((size_t)strtoull(argv[2], NULL, 10), (unsigned)strtoul(argv[3], NULL, 10),
                         strcmp(argv[4], "none") != 0);
    if (argc != 4) {
        fprintf(stderr, "usage: contactbench pile|broad N THREADS | contactbench free N THREADS box|none\n");
        return 2;
    }
    size_t n = (size_t)strtoull(argv[2], NULL, 10);
    unsigned threads = (unsigned)strtoul(argv[3], NULL, 10);
    if (n == 0 || n > 1000000 || threads == 0) {
        fprintf(stderr, "contactbench: N in 1 .. 1000000, THREADS >= 1\n");
        return 2;
    }
    if (!strcmp(argv[1], "pile")) return pile(n, threads);
    if (!strcmp(argv[1], "broad")) return broad(n, threads);
    fprintf(stderr, "contactbench: unknown mode '%s'\n", argv[1]);
    return 2;
}
