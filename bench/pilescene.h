/* pilescene.h - the contact benchmark's scene, built alike by contactbench (our runtime),
 * bulletpile (Bullet) and odepile (ODE): N bodies, spheres and boxes in turn, dropped from a
 * jittered lattice into a static open box (a floor and four walls), and the measures all three
 * report from the bodies' final poses with the same code: the deepest penetration and how far
 * the pile still moves.  Header only: each program is one translation unit, and none links
 * another engine. */
#ifndef OFFC_BENCH_PILESCENE_H
#define OFFC_BENCH_PILESCENE_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define PILE_SEED 0x9113f0e8041060dULL
#define PILE_DT 0.01         /* s per step, as the simulation benchmark */
#define PILE_GRAVITY 9.80665 /* m/s^2 along -Y */
#define PILE_RADIUS 0.1      /* m: the spheres */
#define PILE_HALF 0.08       /* m: the boxes' half sides (cubes) */
#define PILE_SPACING 0.25    /* m between lattice points */
#define PILE_LAYERS 10       /* the open box is sized for a pile about this many bodies deep */
#define PILE_DENSITY 1000.0  /* kg/m^3 */
#define PILE_FRICTION 0.5
#define PILE_ELASTICITY 0.1
#define PILE_WALL 0.5     /* m: the walls' half thickness */
#define PILE_SETTLE_S 4.0 /* s of simulated time poured and settled */
#define PILE_DRIFT_S 0.5  /* s at the end over which drift is measured */

/* The scene sizes of the issue. */
static const size_t pile_ns[] = {1000, 10000, 100000};
#define PILE_NN (sizeof pile_ns / sizeof pile_ns[0])

typedef struct pile_rng {
    uint64_t s;
} pile_rng;

static inline uint64_t pile_next(pile_rng *r) { /* splitmix64 */
    uint64_t z = (r->s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}
static inline double pile_uniform(pile_rng *r, double lo, double hi) {
    return lo + (hi - lo) * ((double)(pile_next(r) >> 11) * 0x1.0p-53);
}

typedef struct pile_body {
    int box;            /* 0: a sphere of PILE_RADIUS, 1: a cube of half side PILE_HALF */
    double mass;        /* kg */
    double inertia;     /* kg m^2: both shapes' tensors are this times the identity */
    double position[3]; /* world, m */
    double quat[4];     /* w x y z */
    double velocity[3]; /* m/s */
} pile_body;

typedef struct pile_scene {
    size_t n;
    double half_w; /* the open box's inner half width along X and Z (m); its floor is y = 0 */
    double height; /* the walls' height (m) */
    pile_body *body;
} pile_scene;

/* The open box is wide enough for a pile PILE_LAYERS deep; the lattice fills its width and
 * rises as high as N needs.  Every body starts with a small random velocity and (boxes) a
 * random orientation.  NULL body on out of memory. */
static inline void pile_make(pile_scene *s, size_t n) {
    s->n = n;
    double side = sqrt((double)n / PILE_LAYERS) * 2 * PILE_RADIUS;
    s->half_w = 0.5 * side;
    size_t c = (size_t)floor(side / PILE_SPACING);
    if (c < 1) c = 1;
    size_t layers = (n + c * c - 1) / (c * c);
    s->height = 2 * PILE_SPACING * (double)layers + 1;
    s->body = (pile_body *)calloc(n, sizeof *s->body);
    if (!s->body) return;
    pile_rng r = {PILE_SEED};
    double x0 = -0.5 * PILE_SPACING * (double)(c - 1);
    for (size_t i = 0; i < n; i++) {
        pile_body *b = &s->body[i];
        size_t layer = i / (c * c), k = i % (c * c);
        b->box = (int)(i & 1);
        b->position[0] = x0 + PILE_SPACING * (double)(k % c) + pile_uniform(&r, -0.02, 0.02);
        b->position[1] = 0.2 + PILE_SPACING * (double)layer + pile_uniform(&r, -0.02, 0.02);
        b->position[2] = x0 + PILE_SPACING * (double)(k / c) + pile_uniform(&r, -0.02, 0.02);
        for (int j = 0; j < 3; j++)
            b->velocity[j] = pile_uniform(&r, -0.1, 0.1);
        double q[4], l2 = 0;
        for (int j = 0; j < 4; j++) {
            q[j] = pile_uniform(&r, -1, 1);
            l2 += q[j] * q[j];
        }
        if (!b->box || l2 < 1e-6) q[0] = 1, q[1] = q[2] = q[3] = 0, l2 = 1;
        for (int j = 0; j < 4; j++)
            b->quat[j] = q[j] / sqrt(l2);
        if (b->box) {
            double a = 2 * PILE_HALF;
            b->mass = PILE_DENSITY * a * a * a;
            b->inertia = b->mass * a * a / 6;
        } else {
            b->mass = PILE_DENSITY * 4.0 / 3.0 * 3.14159265358979323846 * pow(PILE_RADIUS, 3);
            b->inertia = 0.4 * b->mass * PILE_RADIUS * PILE_RADIUS;
        }
    }
}

/* The five static boxes of the open box: centre and half sizes. */
static inline void pile_walls(const pile_scene *s, double centre[5][3], double half[5][3]) {
    double w = s->half_w, t = PILE_WALL, h = 0.5 * s->height;
    double c[5][3] = {{0, -t, 0}, {-w - t, h, 0}, {w + t, h, 0}, {0, h, -w - t}, {0, h, w + t}};
    double e[5][3] = {{w + 2 * t, t, w + 2 * t},
                      {t, h, w + 2 * t},
                      {t, h, w + 2 * t},
                      {w + 2 * t, h, t},
                      {w + 2 * t, h, t}};
    memcpy(centre, c, sizeof c);
    memcpy(half, e, sizeof e);
}

/* ---- the measures, from the final poses ---- */

static inline void pile_rot(const double q[4], double r[3][3]) {
    double w = q[0], x = q[1], y = q[2], z = q[3];
    r[0][0] = 1 - 2 * (y * y + z * z), r[0][1] = 2 * (x * y - w * z), r[0][2] = 2 * (x * z + w * y);
    r[1][0] = 2 * (x * y + w * z), r[1][1] = 1 - 2 * (x * x + z * z), r[1][2] = 2 * (y * z - w * x);
    r[2][0] = 2 * (x * z - w * y), r[2][1] = 2 * (y * z + w * x), r[2][2] = 1 - 2 * (x * x + y * y);
}

/* How deep a point p lies inside the cube of body b (0 when outside). */
static inline double pile_inside(const pile_body *b, const double p[3]) {
    double r[3][3], d[3], loc[3];
    pile_rot(b->quat, r);
    for (int k = 0; k < 3; k++)
        d[k] = p[k] - b->position[k];
    double depth = INFINITY;
    for (int k = 0; k < 3; k++) {
        loc[k] = r[0][k] * d[0] + r[1][k] * d[1] + r[2][k] * d[2];
        depth = fmin(depth, PILE_HALF - fabs(loc[k]));
    }
    return depth > 0 ? depth : 0;
}

/* The distance from p to the cube of body b (negative inside). */
static inline double pile_box_distance(const pile_body *b, const double p[3]) {
    double in = pile_inside(b, p);
    if (in > 0) return -in;
    double r[3][3], d[3], out2 = 0;
    pile_rot(b->quat, r);
    for (int k = 0; k < 3; k++)
        d[k] = p[k] - b->position[k];
    for (int k = 0; k < 3; k++) {
        double l = r[0][k] * d[0] + r[1][k] * d[1] + r[2][k] * d[2];
        double e = fabs(l) - PILE_HALF;
        if (e > 0) out2 += e * e;
    }
    return sqrt(out2);
}

static inline void pile_corner(const pile_body *b, int i, double out[3]) {
    double r[3][3], l[3] = {i & 1 ? PILE_HALF : -PILE_HALF, i & 2 ? PILE_HALF : -PILE_HALF,
                            i & 4 ? PILE_HALF : -PILE_HALF};
    pile_rot(b->quat, r);
    for (int k = 0; k < 3; k++)
        out[k] = b->position[k] + r[k][0] * l[0] + r[k][1] * l[1] + r[k][2] * l[2];
}

/* Penetration of two bodies: exact for sphere-sphere and sphere-box; for two boxes the deepest
 * corner of either inside the other (an edge crossing an edge is not seen). */
static inline double pile_pair_depth(const pile_body *a, const pile_body *b) {
    if (!a->box && !b->box) {
        double d2 = 0;
        for (int k = 0; k < 3; k++)
            d2 += (a->position[k] - b->position[k]) * (a->position[k] - b->position[k]);
        return 2 * PILE_RADIUS - sqrt(d2);
    }
    if (a->box && b->box) {
        double worst = 0, c[3];
        for (int i = 0; i < 8; i++) {
            pile_corner(a, i, c);
            worst = fmax(worst, pile_inside(b, c));
            pile_corner(b, i, c);
            worst = fmax(worst, pile_inside(a, c));
        }
        return worst;
    }
    const pile_body *sp = a->box ? b : a, *bx = a->box ? a : b;
    return PILE_RADIUS - pile_box_distance(bx, sp->position);
}

/* Penetration of a body into the floor and walls (the inside of the open box). */
static inline double pile_wall_depth(const pile_scene *s, const pile_body *b) {
    double lo[3], hi[3];
    if (!b->box) {
        for (int k = 0; k < 3; k++)
            lo[k] = b->position[k] - PILE_RADIUS, hi[k] = b->position[k] + PILE_RADIUS;
    } else {
        double c[3];
        for (int k = 0; k < 3; k++)
            lo[k] = INFINITY, hi[k] = -INFINITY;
        for (int i = 0; i < 8; i++) {
            pile_corner(b, i, c);
            for (int k = 0; k < 3; k++)
                lo[k] = fmin(lo[k], c[k]), hi[k] = fmax(hi[k], c[k]);
        }
    }
    double w = s->half_w, d = -lo[1];
    d = fmax(d, fmax(-w - lo[0], hi[0] - w));
    d = fmax(d, fmax(-w - lo[2], hi[2] - w));
    return d;
}

typedef struct pile_measure {
    double depth;      /* m: the deepest penetration of two bodies or a body into the box */
    double mean_depth; /* m: mean over the pairs that overlap */
    size_t overlapping;
    double drift;   /* m: the farthest any body moved in the last PILE_DRIFT_S */
    double top;     /* m: the highest body's centre */
    size_t escaped; /* bodies outside the open box (fell through or over) */
} pile_measure;

static inline int pile_cmp_cell(const void *x, const void *y) {
    uint64_t a = *(const uint64_t *)x, b = *(const uint64_t *)y;
    return a < b ? -1 : a > b;
}

/* Every pair of bodies nearer than a cell: a uniform grid of cells of 4 radii, keyed and sorted.
 * before (may be NULL) holds the poses PILE_DRIFT_S earlier. */
static inline int pile_measure_of(const pile_scene *s, const pile_body *before, pile_measure *m) {
    memset(m, 0, sizeof *m);
    size_t n = s->n;
    uint64_t *key = (uint64_t *)malloc(n * sizeof *key);
    if (!key) return -1;
    const double cell = 4 * PILE_RADIUS, off = 1 << 20;
    double sum = 0;
    for (size_t i = 0; i < n; i++) {
        const pile_body *b = &s->body[i];
        uint64_t cx = (uint64_t)(b->position[0] / cell + off), cy = (uint64_t)(b->position[1] / cell + off),
                 cz = (uint64_t)(b->position[2] / cell + off);
        key[i] = (((cx & 0x3fff) << 50) | ((cy & 0xffff) << 34) | ((cz & 0x3fff) << 20)) | (uint64_t)i;
        double w = pile_wall_depth(s, b);
        m->depth = fmax(m->depth, w);
        if (fabs(b->position[0]) > s->half_w + PILE_RADIUS ||
            fabs(b->position[2]) > s->half_w + PILE_RADIUS || b->position[1] < -PILE_RADIUS ||
            !isfinite(b->position[1]))
            m->escaped++;
        m->top = fmax(m->top, b->position[1]);
        if (before) {
            double d2 = 0;
            for (int k = 0; k < 3; k++)
                d2 += (b->position[k] - before[i].position[k]) * (b->position[k] - before[i].position[k]);
            m->drift = fmax(m->drift, sqrt(d2));
        }
    }
    qsort(key, n, sizeof *key, pile_cmp_cell);
    /* Each body against the bodies of its own and the 26 neighbouring cells: found by binary
     * search in the sorted keys. */
    for (size_t i = 0; i < n; i++) {
        const pile_body *a = &s->body[i];
        int64_t cx = (int64_t)(a->position[0] / cell + off), cy = (int64_t)(a->position[1] / cell + off),
                cz = (int64_t)(a->position[2] / cell + off);
        for (int dx = -1; dx <= 1; dx++)
            for (int dy = -1; dy <= 1; dy++)
                for (int dz = -1; dz <= 1; dz++) {
                    uint64_t base = ((((uint64_t)(cx + dx)) & 0x3fff) << 50) |
                                    ((((uint64_t)(cy + dy)) & 0xffff) << 34) |
                                    ((((uint64_t)(cz + dz)) & 0x3fff) << 20);
                    size_t lo = 0, hi = n;
                    while (lo < hi) {
                        size_t mid = lo + (hi - lo) / 2;
                        if (key[mid] < base)
                            lo = mid + 1;
                        else
                            hi = mid;
                    }
                    for (size_t j = lo; j < n && (key[j] & ~(uint64_t)0xfffff) == base; j++) {
                        size_t o = (size_t)(key[j] & 0xfffff);
                        if (o <= i) continue;
                        double d = pile_pair_depth(a, &s->body[o]);
                        if (d > 0) {
                            m->depth = fmax(m->depth, d);
                            sum += d;
                            m->overlapping++;
                        }
                    }
                }
    }
    m->mean_depth = m->overlapping ? sum / (double)m->overlapping : 0;
    free(key);
    return 0;
}

static inline double pile_now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* The line every engine prints for one scene:
 *   pile ENGINE N STEPS MS_PER_STEP DEPTH MEAN_DEPTH DRIFT ASLEEP ESCAPED */
#define PILE_LINE "pile %s %zu %d %.4f %.6g %.6g %.6g %zu %zu\n"

#endif
