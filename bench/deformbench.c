/* deformbench.c - the cost of a deforming force against the number of polygons, as the
 * paper's Table 6 measures it (6, 165 and 960 polygons, "during the explosion phase"), and at
 * 100,000: the time to fire one explosion and the steps per second while its shards fly and its
 * bends spring back, printed beside the paper's frame rates, with a linear fit.  Links only
 * libnpsoffrt.a, as a simulator would: the objects are IRs made here.
 *
 * The object: N square polygons of equal area tiling (roughly) a sphere of radius 5 m, 6 kg,
 * and a blast of 20,000 N at its centre, so every polygon gets the same pressure (800 N/m^2).
 * A third of the polygons break (threshold 100), a third bend (threshold 100, break never) and
 * a third are only pushed, whatever N.  Shards are not refined (n - 2 per n-gon: 2 per square),
 * so the work per polygon is the same at every size and any growth faster than linear is the
 * runtime's.
 * usage: deformbench [--max-n N] */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "npsoff/runtime.h"

#define PI 3.14159265358979323846
#define RADIUS 5.0
#define BLAST 20000.0
#define DT 0.01
#define PHASE_STEPS 20  /* 0.2 s of the explosion phase: every bend is still springing */
#define MIN_SECONDS 0.2 /* each figure is timed over at least this long, best of REPS */
#define REPS 3
#define LINEAR_FACTOR 3.0 /* PASS: the cost per polygon at the largest size within this of 960's */

static const size_t sizes[] = {6, 165, 960, 100000};
static const double paper_fps[] = {16.535, 15.493, 10.454, 0};
#define NSIZES (sizeof sizes / sizeof sizes[0])

static void die(const char *what, npsoff_status st) {
    fprintf(stderr, "deformbench: %s: %s\n", what, npsoff_status_string(st));
    exit(1);
}

static void *xcalloc(size_t n, size_t size) {
    void *p = calloc(n ? n : 1, size);
    if (!p) {
        fprintf(stderr, "deformbench: out of memory\n");
        exit(1);
    }
    return p;
}

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* ---- the object ---- */

static void release(npsoff_ir *ir) {
    free(ir->vertices);
    free(ir->corners);
    free(ir->polygons);
    free(ir);
}

/* N squares, each tangent to the sphere at a point of the Fibonacci lattice (evenly spread),
 * side sqrt(4 pi R^2 / N), wound counter-clockwise about the outward normal. */
static npsoff_ir *sphere_of_squares(size_t n) {
    npsoff_ir *ir = xcalloc(1, sizeof *ir);
    ir->release = release;
    ir->vertices = xcalloc(4 * n, sizeof *ir->vertices);
    ir->corners = xcalloc(4 * n, sizeof *ir->corners);
    ir->polygons = xcalloc(n, sizeof *ir->polygons);
    ir->nvertices = ir->ncorners = 4 * n;
    ir->npolygons = n;
    const double side = RADIUS * sqrt(4 * PI / (double)n), golden = PI * (3 - sqrt(5));
    for (size_t i = 0; i < n; i++) {
        double y = 1 - 2 * ((double)i + 0.5) / (double)n, r = sqrt(1 - y * y), phi = golden * (double)i;
        double nrm[3] = {r * cos(phi), y, r * sin(phi)};
        /* Two unit vectors in the tangent plane, u x v = normal. */
        double a[3] = {fabs(nrm[0]) < 0.9 ? 1 : 0, fabs(nrm[0]) < 0.9 ? 0 : 1, 0};
        double u[3] = {a[1] * nrm[2] - a[2] * nrm[1], a[2] * nrm[0] - a[0] * nrm[2],
                       a[0] * nrm[1] - a[1] * nrm[0]};
        double lu = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
        for (int k = 0; k < 3; k++)
            u[k] /= lu;
        double v[3] = {nrm[1] * u[2] - nrm[2] * u[1], nrm[2] * u[0] - nrm[0] * u[2],
                       nrm[0] * u[1] - nrm[1] * u[0]};
        static const double cs[4][2] = {{-0.5, -0.5}, {0.5, -0.5}, {0.5, 0.5}, {-0.5, 0.5}};
        for (int c = 0; c < 4; c++)
            for (int k = 0; k < 3; k++)
                ir->vertices[4 * i + (size_t)c][k] =
                    RADIUS * nrm[k] + side * (cs[c][0] * u[k] + cs[c][1] * v[k]);
        npsoff_polygon *p = &ir->polygons[i];
        p->first = (uint32_t)(4 * i);
        p->count = 4;
        for (uint32_t c = 0; c < 4; c++)
            ir->corners[4 * i + c] = (uint32_t)(4 * i + c);
        memcpy(p->normal, nrm, sizeof p->normal);
        p->material = p->texture = p->light = p->lmodel = NPSOFF_NONE;
        p->break_threshold = i % 3 == 0 ? 100 : INFINITY;
        p->bend_threshold = i % 3 == 2 ? INFINITY : 100;
    }
    npsoff_physics *ph = &ir->physics;
    for (int k = 0; k < 3; k++) {
        ph->location_lower[k] = ph->orientation_lower[k] = ph->linear_lower[k] = ph->angular_lower[k] =
            -INFINITY;
        ph->location_upper[k] = ph->orientation_upper[k] = ph->linear_upper[k] = ph->angular_upper[k] =
            INFINITY;
        ph->inertia[k][k] = 2.0 / 3 * 6 * RADIUS * RADIUS; /* a spherical shell */
    }
    ph->mass = 6;
    ph->elasticity = 0.5;
    ph->sphere_radius = RADIUS;
    ph->bv_longitude = ph->bv_vertical = ph->bv_latitude = 2 * RADIUS;
    ph->computed = NPSOFF_COMPUTED_BEND_STIFFNESS | NPSOFF_COMPUTED_BEND_DAMPING;
    return ir;
}

/* An environment with gravity and one object of n polygons. */
static npsoff_env *scene(size_t n, npsoff_object_id *id) {
    npsoff_env_def d = npsoff_env_default_def();
    d.threads = 1;
    d.shard_max_edge = INFINITY;
    npsoff_env *env = NULL;
    npsoff_status st = npsoff_env_create(&d, &env);
    if (st != NPSOFF_OK) die("create", st);
    npsoff_global_def g = npsoff_global_default_def();
    if ((st = npsoff_env_add_global(env, &g, NULL)) != NPSOFF_OK) die("gravity", st);
    npsoff_ir *ir = sphere_of_squares(n);
    if ((st = npsoff_env_add_ir(env, ir, 0, id)) != NPSOFF_OK) die("add", st);
    return env;
}

/* What a renderer reads every frame: every intact polygon's corners, every bent polygon's fan
 * and every shard's triangle (summed, so the reads cannot be optimised away). */
static double read_geometry(const npsoff_env *env, npsoff_object_id id) {
    npsoff_geometry g;
    npsoff_shard_view v;
    if (npsoff_object_geometry(env, id, &g) != NPSOFF_OK || npsoff_env_shards(env, &v) != NPSOFF_OK)
        die("read", 0);
    double sum = 0;
    for (size_t p = 0; p < g.npolygons; p++) {
        if (g.state && g.state[p] == NPSOFF_POLYGON_BROKEN) continue;
        const npsoff_polygon *poly = &g.polygons[p];
        for (uint32_t c = 0; c < poly->count; c++)
            sum += g.vertices[g.corners[poly->first + c]][0];
        if (g.state && g.state[p] == NPSOFF_POLYGON_BENT) sum += g.bends[g.bend_of[p]].point[0];
    }
    for (size_t i = 0; i < 9 * v.count; i++)
        sum += v.triangles[i];
    return sum;
}

typedef struct figures {
    double fire_s, step_s, frame_s; /* one explosion; one step; one step plus a read */
    npsoff_explosion_report report;
    size_t shards, bends;
} figures;

static volatile double sink;

static figures measure(size_t n) {
    figures f = {INFINITY, INFINITY, INFINITY, {0, 0, 0, 0, 0, 0, 0}, 0, 0};
    npsoff_explosion_def e = npsoff_explosion_default_def();
    e.magnitude = BLAST;
    for (int rep = 0; rep < REPS; rep++) {
        double fire = 0, step = 0, frame = 0;
        size_t fires = 0, steps = 0;
        while (fire + step + frame < MIN_SECONDS || fires == 0) {
            npsoff_object_id id;
            npsoff_env *env = scene(n, &id);
            double t0 = now();
            npsoff_status st = npsoff_env_explode(env, &e, &f.report);
            double t1 = now();
            if (st != NPSOFF_OK) die("explode", st);
            fire += t1 - t0;
            fires++;
            for (int k = 0; k < PHASE_STEPS; k++) {
                double a = now();
                if ((st = npsoff_env_step(env, DT)) != NPSOFF_OK) die("step", st);
                double b = now();
                sink = read_geometry(env, id);
                double c = now();
                step += b - a;
                frame += c - a;
                steps++;
            }
            npsoff_deform_stats ds;
            npsoff_env_deform_stats_get(env, &ds);
            f.shards = ds.shards;
            f.bends = ds.bends;
            npsoff_env_destroy(env);
        }
        if (fire / (double)fires < f.fire_s) f.fire_s = fire / (double)fires;
        if (step / (double)steps < f.step_s) f.step_s = step / (double)steps;
        if (frame / (double)steps < f.frame_s) f.frame_s = frame / (double)steps;
    }
    return f;
}

/* Least squares y = a + b x; R^2. */
static void fit(const double *x, const double *y, size_t n, double *a, double *b, double *r2) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
    for (size_t i = 0; i < n; i++)
        sx += x[i], sy += y[i], sxx += x[i] * x[i], sxy += x[i] * y[i], syy += y[i] * y[i];
    double m = (double)n, cov = sxy - sx * sy / m, vx = sxx - sx * sx / m, vy = syy - sy * sy / m;
    *b = cov / vx;
    *a = (sy - *b * sx) / m;
    *r2 = vy > 0 ? cov * cov / (vx * vy) : 1;
}

int main(int argc, char **argv) {
    size_t max_n = SIZE_MAX;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--max-n") == 0 && i + 1 < argc) {
            max_n = (size_t)strtoull(argv[++i], NULL, 10);
        } else {
            fprintf(stderr, "usage: deformbench [--max-n N]\n");
            return 2;
        }
    }
    figures fig[NSIZES];
    size_t count = 0;
    for (size_t i = 0; i < NSIZES && sizes[i] <= max_n; i++)
        fig[count++] = measure(sizes[i]);

    printf(
        "deforming-force benchmark: N squares round a 5 m sphere, a %.0f N blast at its centre (800 N/m^2 on "
        "each):\n  a third break (2 shards each), a third bend, a third are pushed; dt = %g s, gravity; "
        "one thread; best of %d\n",
        BLAST, DT, REPS);
    printf(
        "  fire: npsoff_env_explode; step: npsoff_env_step during the explosion phase (the first %d steps, "
        "%.1f s: shards flying, bends springing);\n  frame: the step plus reading every polygon, fan and "
        "shard "
        "a renderer draws\n\n",
        PHASE_STEPS, PHASE_STEPS * DT);
    printf("        N   broke   bent  pushed  shards |   fire ms  us/poly |  step us  ns/poly   steps/s |  "
           "frame us"
           "  frames/s | paper frames/s (incl. rendering)\n");
    for (size_t i = 0; i < count; i++) {
        const figures *f = &fig[i];
        double n = (double)sizes[i];
        printf("%9zu %7zu %6zu %7zu %7zu | %9.3f %8.3f | %8.2f %8.2f %9.0f | %9.2f %9.0f | ", sizes[i],
               f->report.broke, f->report.bent, f->report.pushed, f->report.shards_made, f->fire_s * 1e3,
               f->fire_s * 1e6 / n, f->step_s * 1e6, f->step_s * 1e9 / n, 1 / f->step_s, f->frame_s * 1e6,
               1 / f->frame_s);
        if (paper_fps[i] > 0)
            printf("%.3f (ours %.0fx)\n", paper_fps[i], (1 / f->frame_s) / paper_fps[i]);
        else
            printf("-\n");
    }
    if (count < 2) return 0;
    double x[NSIZES], yf[NSIZES], ys[NSIZES];
    for (size_t i = 0; i < count; i++)
        x[i] = (double)sizes[i], yf[i] = fig[i].fire_s, ys[i] = fig[i].step_s;
    double af, bf, rf, as, bs, rs;
    fit(x, yf, count, &af, &bf, &rf);
    fit(x, ys, count, &as, &bs, &rs);
    printf("\nlinear fit over N = %zu..%zu: fire = %.2f us + %.3f us x N (R^2 = %.5f); step = %.2f us + %.2f "
           "ns x N "
           "(R^2 = %.5f)\n",
           sizes[0], sizes[count - 1], af * 1e6, bf * 1e6, rf, as * 1e6, bs * 1e9, rs);
    /* The marginal cost per polygon, (t(N) - t(6)) / (N - 6), takes the fixed part out. */
    printf("marginal cost per polygon, (t(N) - t(%zu)) / (N - %zu):\n", sizes[0], sizes[0]);
    double mf[NSIZES], ms[NSIZES];
    for (size_t i = 1; i < count; i++) {
        double dn = (double)(sizes[i] - sizes[0]);
        mf[i] = (fig[i].fire_s - fig[0].fire_s) / dn;
        ms[i] = (fig[i].step_s - fig[0].step_s) / dn;
        printf("  N = %6zu: fire %.3f us, step %.2f ns\n", sizes[i], mf[i] * 1e6, ms[i] * 1e9);
    }
    if (count == NSIZES) {
        double rfire = mf[count - 1] / mf[2], rstep = ms[count - 1] / ms[2];
        bool pass = rfire <= LINEAR_FACTOR && rfire >= 1 / LINEAR_FACTOR && rstep <= LINEAR_FACTOR &&
                    rstep >= 1 / LINEAR_FACTOR;
        printf("aim: cost grows linearly with the polygons: the marginal cost per polygon at %zu within "
               "%.0fx of "
               "that at %zu\n     fire %.2fx, step %.2fx: %s\n",
               sizes[count - 1], LINEAR_FACTOR, sizes[2], rfire, rstep, pass ? "PASS" : "MISS");
    }
    return 0;
}
