/* test_ascii.c - the canonical NPSOFF writer (formats/ascii.c): the same IR gives the same
 * bytes, a small object gives exactly the text reviewed below, and every example and 200
 * random objects compile back from it without a diagnostic to an IR equal bit for bit.
 *
 * The first part (the IR comparison, the example list, the random object generator) is shared
 * with test_roundtrip.c, which includes this file with TEST_ASCII_SHARED_ONLY defined. */
#include "testutil.h"

#include <dirent.h>
#include <math.h>
#include <stdbool.h>
#include <stdlib.h>

#include "npsoff/formats.h"
#include "npsoff/ir.h"

/* ======== shared helpers ======== */

/* ---- comparing two IRs ---- */

/* What to compare.  A recompiled canonical text is a different file: its path, the units it
 * declares (SI) and the source line of each polygon differ, everything else must not. */
enum { CMP_ALL = 0, CMP_SKIP_SOURCE = 1 };

typedef struct ir_cmp {
    char why[512]; /* the first difference */
    bool differs;
} ir_cmp;

static void cmp_fail(ir_cmp *c, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static void cmp_fail(ir_cmp *c, const char *fmt, ...) {
    if (c->differs) return;
    c->differs = true;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(c->why, sizeof c->why, fmt, ap);
    va_end(ap);
}

/* Bit for bit: -0 differs from 0, and a NaN equals only the same NaN. */
static void cmp_d(ir_cmp *c, const char *what, size_t i, double a, double b) {
    if (memcmp(&a, &b, sizeof a) != 0) cmp_fail(c, "%s (element %zu): %.17g != %.17g", what, i, a, b);
}

static void cmp_dv(ir_cmp *c, const char *what, size_t i, const double *a, const double *b, size_t n) {
    for (size_t k = 0; k < n; k++)
        if (memcmp(&a[k], &b[k], sizeof a[k]) != 0)
            cmp_fail(c, "%s[%zu] (element %zu): %.17g != %.17g", what, k, i, a[k], b[k]);
}

static void cmp_u(ir_cmp *c, const char *what, size_t i, uint64_t a, uint64_t b) {
    if (a != b)
        cmp_fail(c, "%s (element %zu): %llu != %llu", what, i, (unsigned long long)a, (unsigned long long)b);
}

/* Names: NULL and "" both mean none. */
static void cmp_s(ir_cmp *c, const char *what, size_t i, const char *a, const char *b) {
    if (strcmp(a ? a : "", b ? b : "") != 0)
        cmp_fail(c, "%s (element %zu): '%s' != '%s'", what, i, a ? a : "(null)", b ? b : "(null)");
}

#define D(f) cmp_d(c, #f, i, x->f, y->f)
#define DV(f, n) cmp_dv(c, #f, i, (const double *)x->f, (const double *)y->f, n)
#define U(f) cmp_u(c, #f, i, (uint64_t)x->f, (uint64_t)y->f)
#define S(f) cmp_s(c, #f, i, x->f, y->f)

static void cmp_physics(ir_cmp *c, const npsoff_physics *x, const npsoff_physics *y) {
    size_t i = 0;
    DV(location, 3), DV(location_lower, 3), DV(location_upper, 3);
    DV(orientation, 3), DV(orientation_lower, 3), DV(orientation_upper, 3);
    DV(linear, 3), DV(linear_lower, 3), DV(linear_upper, 3);
    DV(angular, 3), DV(angular_lower, 3), DV(angular_upper, 3);
    D(mass), D(density), DV(center_of_mass, 3), DV(inertia, 9), D(elasticity);
    D(bend_stiffness), D(bend_damping);
    D(volume), D(surface_area), U(closed);
    DV(sphere_center, 3), D(sphere_radius), DV(box_min, 3), DV(box_max, 3);
    D(bv_longitude), D(bv_vertical), D(bv_latitude), DV(viewpoint, 3), U(computed);
    U(collision_shape), D(friction), U(is_static);
}

/* True when a and b are the same object; *why names the first difference otherwise. */
static bool ir_equal(const npsoff_ir *a, const npsoff_ir *b, unsigned flags, char *why, size_t n) {
    ir_cmp cc = {{0}, false}, *c = &cc;
    size_t i = 0;
    if (!(flags & CMP_SKIP_SOURCE)) {
        const npsoff_ir *x = a, *y = b;
        S(path);
        const npsoff_units *ux = &a->units, *uy = &b->units;
        cmp_s(c, "units.length", 0, ux->length, uy->length), cmp_s(c, "units.force", 0, ux->force, uy->force);
        cmp_s(c, "units.mass", 0, ux->mass, uy->mass), cmp_s(c, "units.angle", 0, ux->angle, uy->angle);
        cmp_s(c, "units.time", 0, ux->time, uy->time);
        cmp_d(c, "units.length_to_si", 0, ux->length_to_si, uy->length_to_si);
        cmp_d(c, "units.force_to_si", 0, ux->force_to_si, uy->force_to_si);
        cmp_d(c, "units.mass_to_si", 0, ux->mass_to_si, uy->mass_to_si);
        cmp_d(c, "units.angle_to_si", 0, ux->angle_to_si, uy->angle_to_si);
        cmp_d(c, "units.time_to_si", 0, ux->time_to_si, uy->time_to_si);
        cmp_u(c, "units.declared", 0, ux->declared, uy->declared);
    }
    cmp_physics(c, &a->physics, &b->physics);
    cmp_s(c, "physics_name", 0, a->physics_name, b->physics_name);
#define COUNT_EQUAL(field) cmp_u(c, #field, 0, a->field, b->field)
    COUNT_EQUAL(nforces), COUNT_EQUAL(nglobal_forces), COUNT_EQUAL(nmaterials), COUNT_EQUAL(nlights);
    COUNT_EQUAL(nlmodels), COUNT_EQUAL(ntextures), COUNT_EQUAL(ncontrols), COUNT_EQUAL(nmappings);
    COUNT_EQUAL(nkeys);
    COUNT_EQUAL(nvertices), COUNT_EQUAL(ncorners), COUNT_EQUAL(npolygons), COUNT_EQUAL(nlines);
    COUNT_EQUAL(nmeshes), COUNT_EQUAL(nprimitives);
#undef COUNT_EQUAL
    if (c->differs) goto done;
    for (i = 0; i < a->nforces; i++) {
        const npsoff_force *x = &a->forces[i], *y = &b->forces[i];
        S(name), U(type), DV(origin, 3), DV(origin_low, 3), DV(origin_high, 3), DV(direction, 3);
        D(magnitude), D(magnitude_low), D(magnitude_high), D(duration), U(asleep);
    }
    for (i = 0; i < a->nglobal_forces; i++) {
        const npsoff_global_force *x = &a->global_forces[i], *y = &b->global_forces[i];
        S(name), U(type), DV(direction, 3), D(magnitude), D(acceleration), D(linear_drag), D(quadratic_drag);
        U(asleep);
    }
    for (i = 0; i < a->nmaterials; i++) {
        const npsoff_material *x = &a->materials[i], *y = &b->materials[i];
        S(name), DV(emission, 3), DV(ambient, 3), DV(diffuse, 3), DV(specular, 3), D(shininess), D(alpha);
    }
    for (i = 0; i < a->nlights; i++) {
        const npsoff_light *x = &a->lights[i], *y = &b->lights[i];
        S(name), DV(color, 3), DV(ambient, 3), DV(position, 4), DV(spot_direction, 3);
        D(spot_exponent), D(spot_cutoff);
    }
    for (i = 0; i < a->nlmodels; i++) {
        const npsoff_lmodel *x = &a->lmodels[i], *y = &b->lmodels[i];
        S(name), DV(ambient, 3), U(local_viewer), U(two_side), DV(attenuation, 3);
    }
    for (i = 0; i < a->ntextures; i++) {
        const npsoff_texture *x = &a->textures[i], *y = &b->textures[i];
        S(name), S(file);
    }
    for (i = 0; i < a->ncontrols; i++) {
        const npsoff_control *x = &a->controls[i], *y = &b->controls[i];
        S(name), DV(translation, 3), DV(translation_lower, 3), DV(translation_upper, 3);
        DV(rotation, 3), DV(rotation_lower, 3), DV(rotation_upper, 3);
    }
    for (i = 0; i < a->nmappings; i++) {
        const npsoff_mapping *x = &a->mappings[i], *y = &b->mappings[i];
        S(name), U(control), U(force), DV(rot_to_force_origin, 9), DV(rot_to_force_vector, 9);
        DV(trans_to_force_origin, 9), DV(trans_to_force_vector, 9);
        U(key_axis), U(first_key), U(nkeys);
    }
    for (i = 0; i < a->nkeys; i++) {
        const npsoff_mapping_key *x = &a->keys[i], *y = &b->keys[i];
        D(value), DV(origin, 3), DV(vector, 3);
    }
    for (i = 0; i < a->nvertices; i++)
        cmp_dv(c, "vertices", i, a->vertices[i], b->vertices[i], 3);
    for (i = 0; i < a->ncorners; i++)
        cmp_u(c, "corners", i, a->corners[i], b->corners[i]);
    for (i = 0; i < a->npolygons; i++) {
        const npsoff_polygon *x = &a->polygons[i], *y = &b->polygons[i];
        U(first), U(count), U(material), U(texture), U(light), U(lmodel), DV(normal, 3);
        D(break_threshold), D(bend_threshold), U(source), U(group);
        if (!(flags & CMP_SKIP_SOURCE)) U(line);
    }
    for (i = 0; i < a->nlines; i++) {
        const npsoff_line *x = &a->lines[i], *y = &b->lines[i];
        U(first), U(count), U(material);
        if (!(flags & CMP_SKIP_SOURCE)) U(line);
    }
    for (i = 0; i < a->nmeshes; i++) {
        const npsoff_mesh *x = &a->meshes[i], *y = &b->meshes[i];
        S(name), U(first_polygon), U(npolygons);
    }
    for (i = 0; i < a->nprimitives; i++) {
        const npsoff_primitive *x = &a->primitives[i], *y = &b->primitives[i];
        S(name), U(type), D(radius), D(height), DV(size, 3), DV(center, 3), DV(axis, 3), DV(orientation, 3);
        U(quality), U(material), U(texture), D(break_threshold), D(bend_threshold), U(first_polygon),
            U(npolygons);
    }
done:
    if (c->differs && n > 0) {
        size_t k = strlen(c->why) < n - 1 ? strlen(c->why) : n - 1;
        memcpy(why, c->why, k);
        why[k] = '\0';
    }
    return !c->differs;
}

#undef D
#undef DV
#undef U
#undef S

/* The contact fields written back exactly (docs/contact.md 12): every word of collision_shape
 * that can be written ("bounds" is resolved by the compiler, to the box of a box and the
 * sphere of a sphere), a given friction even when it is the default's value, static; and
 * nothing at all of contact for no shape, a computed friction and a moving object. The
 * IR comparison of every round trip here and in test_roundtrip compares the three fields. */
static const struct contact_case {
    const char *given, *body, *block;
} contact_cases[] = {
    {"collision_shape sphere friction 0.5", "defbox size 1 2 3 defend\n",
     "    collision_shape sphere\n    friction 0.5\n"},
    {"collision_shape box friction 0", "defbox size 1 2 3 defend\n",
     "    collision_shape box\n    friction 0\n"},
    {"collision_shape ellipsoid", "defbox size 1 2 3 defend\n", "    collision_shape ellipsoid\n"},
    {"collision_shape hull friction 1.25", "defbox size 1 2 3 defend\n",
     "    collision_shape hull\n    friction 1.25\n"},
    {"collision_shape bounds", "defbox size 1 2 3 defend\n", "    collision_shape box\n"},
    {"collision_shape bounds", "defsphere radius 1 defend\n", "    collision_shape sphere\n"},
    {"collision_shape polygons static yes", "defbox size 1 2 3 defend\n",
     "    collision_shape polygons\n    static yes\n"},
    {"collision_shape plane static yes friction 0.75", "defbox size 1 2 3 defend\n",
     "    collision_shape plane\n    friction 0.75\n    static yes\n"},
    {"static yes", "defbox size 1 2 3 defend\n", "    static yes\n"},
    {"collision_shape none static no", "defbox size 1 2 3 defend\n", "    collision_shape none\n"},
    /* left out, the shape is the bounding volume, computed, and stays left out */
    {"friction 0.5", "defbox size 1 2 3 defend\n", "    friction 0.5\n"},
};

/* ---- compiling and writing ---- */

/* Compiles text that must be clean: no error and no warning.  Fails the test otherwise, with
 * the diagnostics and the text. */
static npsoff_ir *compile_clean(const char *name, const char *text, size_t len) {
    npsoff_diags *s = npsoff_diags_new(0);
    assert_non_null(s);
    npsoff_ir *ir = NULL;
    npsoff_status st = npsoff_compile_buffer(name, text, len, NULL, s, &ir);
    if (st != NPSOFF_OK || npsoff_diags_errors(s) || npsoff_diags_warnings(s)) {
        npsoff_diags_sort(s);
        char buf[4096];
        render_all(s, buf, sizeof buf);
        print_error("---- %s\n%.*s\n----\n", name, len > 6000 ? 6000 : (int)len, text);
        npsoff_ir_free(ir);
        npsoff_diags_free(s);
        fail_msg("%s does not compile clean (status %d):\n%s", name, (int)st, buf);
    }
    npsoff_diags_free(s);
    assert_non_null(ir);
    return ir;
}

/* The canonical text of ir (free with npsoff_free). */
static char *write_text(const npsoff_ir *ir, size_t *len) {
    char *text = NULL;
    size_t n = 0;
    npsoff_status st = npsoff_write_ascii(ir, &text, &n);
    if (st != NPSOFF_OK) fail_msg("npsoff_write_ascii failed: %s", npsoff_status_string(st));
    assert_non_null(text);
    assert_int_equal(strlen(text), n);
    if (len) *len = n;
    return text;
}

static void expect_ir_equal(const char *what, const npsoff_ir *a, const npsoff_ir *b, unsigned flags) {
    char why[512];
    if (!ir_equal(a, b, flags, why, sizeof why)) fail_msg("%s: the IRs differ: %s", what, why);
}

/* ---- the examples ---- */

static int compare_strings(const void *a, const void *b) {
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* Every .off file in examples/, sorted: so a new one is covered without a change here. */
static char **example_paths(size_t *count) {
    DIR *d = opendir("examples");
    if (!d) fail_msg("cannot open examples/ (run the tests from the repository root)");
    char **paths = NULL;
    size_t n = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        size_t len = strlen(e->d_name);
        if (len < 5 || strcmp(e->d_name + len - 4, ".off") != 0) continue;
        paths = realloc(paths, (n + 1) * sizeof *paths);
        paths[n] = malloc(len + 10);
        snprintf(paths[n], len + 10, "examples/%s", e->d_name);
        n++;
    }
    closedir(d);
    if (n < 5) fail_msg("expected at least the five examples, found %zu", n);
    qsort(paths, n, sizeof *paths, compare_strings);
    *count = n;
    return paths;
}

static void free_paths(char **paths, size_t n) {
    for (size_t i = 0; i < n; i++)
        free(paths[i]);
    free(paths);
}

/* ---- random objects ---- */

/* A random, valid, lint-clean NPSOFF object, written in one of several unit systems, using
 * every block and statement: physics with and without bounds, computed and given values,
 * forces, global forces, appearance, controls and mappings, defpoly boxes (closed), meshes
 * (closed, with duplicate and unused vertices), primitives, lines, and the state statements
 * interleaved with them in any order, including blocks drawn before any setmaterial. */

typedef struct gen {
    char *buf;
    size_t len, cap;
    uint64_t rng;
    bool degrees;
    /* Solids so far, for an estimate of the centre of mass. */
    double volume, moment[3];
    double lo[3], hi[3]; /* a box around everything drawn */
} gen;

static uint64_t gen_next(gen *g) { /* splitmix64 */
    uint64_t z = (g->rng += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static double gen_unit(gen *g) { return (double)(gen_next(g) >> 11) * 0x1.0p-53; }
static double gen_range(gen *g, double lo, double hi) { return lo + (hi - lo) * gen_unit(g); }
static bool gen_chance(gen *g, double p) { return gen_unit(g) < p; }
static unsigned gen_int(gen *g, unsigned lo, unsigned hi) {
    return lo + (unsigned)(gen_next(g) % (hi - lo + 1));
}

static void gen_printf(gen *g, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static void gen_printf(gen *g, const char *fmt, ...) {
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int k = vsnprintf(g->buf + g->len, g->cap - g->len, fmt, ap);
        va_end(ap);
        if (k >= 0 && (size_t)k < g->cap - g->len) {
            g->len += (size_t)k;
            return;
        }
        g->cap = g->cap * 2 + (size_t)k + 64;
        g->buf = realloc(g->buf, g->cap);
    }
}

/* A number at a random precision: mostly a few digits, sometimes all 17. */
static void gen_num(gen *g, double v) {
    static const int digits[] = {3, 4, 6, 9, 17};
    gen_printf(g, " %.*g", digits[gen_next(g) % 5], v);
}

static void gen_vec(gen *g, const double v[3]) {
    for (int k = 0; k < 3; k++)
        gen_num(g, v[k]);
}

/* A unit vector at a random precision lint still takes as unit (1e-4). */
static void gen_direction(gen *g, const double v[3]) {
    static const int digits[] = {6, 9, 17};
    int d = digits[gen_next(g) % 3];
    gen_printf(g, " %.*g %.*g %.*g", d, v[0], d, v[1], d, v[2]);
}

/* Full precision, where exact equality between two spellings matters (shared vertices). */
static void gen_exact(gen *g, const double v[3]) { gen_printf(g, " %.17g %.17g %.17g", v[0], v[1], v[2]); }

static double gen_angle(gen *g, double degrees) { return g->degrees ? degrees : degrees * acos(-1.0) / 180; }

static void gen_unit_vector(gen *g, double v[3]) {
    double len;
    do {
        for (int k = 0; k < 3; k++)
            v[k] = gen_range(g, -1, 1);
        len = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    } while (len < 0.1);
    for (int k = 0; k < 3; k++)
        v[k] /= len;
}

static void gen_field3(gen *g, const char *kw, double lo, double hi) {
    double v[3] = {gen_range(g, lo, hi), gen_range(g, lo, hi), gen_range(g, lo, hi)};
    gen_printf(g, "    %s", kw);
    gen_vec(g, v);
    gen_printf(g, "\n");
}

/* A value and optional bounds around it: "NAME v", "NAME_lower lo", "NAME_upper hi". */
static void gen_bounded(gen *g, const char *name, double scale, bool relative_bounds, bool angle) {
    double v[3], lo[3], hi[3];
    for (int k = 0; k < 3; k++) {
        v[k] = relative_bounds ? 0 : gen_range(g, -scale, scale);
        if (angle) v[k] = gen_angle(g, v[k]);
        lo[k] = v[k] - (angle ? gen_angle(g, gen_range(g, 0, scale)) : gen_range(g, 0, scale));
        hi[k] = v[k] + (angle ? gen_angle(g, gen_range(g, 0, scale)) : gen_range(g, 0, scale));
    }
    if (relative_bounds) {
        /* Location bounds are relative to the initial location: they bracket 0. */
        double loc[3] = {gen_range(g, -100, 100), gen_range(g, -100, 100), gen_range(g, -100, 100)};
        if (gen_chance(g, 0.6)) gen_printf(g, "    %s", name), gen_vec(g, loc), gen_printf(g, "\n");
    } else if (gen_chance(g, 0.6)) {
        gen_printf(g, "    %s", name), gen_exact(g, v), gen_printf(g, "\n");
    } else {
        for (int k = 0; k < 3; k++)
            v[k] = 0, lo[k] = fmin(lo[k], 0), hi[k] = fmax(hi[k], 0);
    }
    /* Printed exactly so that rounding cannot push a bound past its value. */
    if (gen_chance(g, 0.5)) gen_printf(g, "    %s_lower", name), gen_exact(g, lo), gen_printf(g, "\n");
    if (gen_chance(g, 0.5)) gen_printf(g, "    %s_upper", name), gen_exact(g, hi), gen_printf(g, "\n");
}

static void gen_extend(gen *g, const double p[3], double r) {
    for (int k = 0; k < 3; k++) {
        g->lo[k] = fmin(g->lo[k], p[k] - r);
        g->hi[k] = fmax(g->hi[k], p[k] + r);
    }
}

static void gen_solid(gen *g, double volume, const double centroid[3], double r) {
    g->volume += volume;
    for (int k = 0; k < 3; k++)
        g->moment[k] += volume * centroid[k];
    gen_extend(g, centroid, r);
}

/* The corners of a box: centre c, half sizes h, turned by yaw then pitch. */
static void gen_box_corners(gen *g, double corner[8][3], double *volume, double c[3], double *radius) {
    double h[3] = {gen_range(g, 0.1, 2), gen_range(g, 0.1, 2), gen_range(g, 0.1, 2)};
    for (int k = 0; k < 3; k++)
        c[k] = gen_range(g, -20, 20);
    double yaw = gen_range(g, 0, 6.28), pitch = gen_chance(g, 0.5) ? gen_range(g, 0, 6.28) : 0;
    for (int i = 0; i < 8; i++) {
        double p[3] = {i & 1 ? h[0] : -h[0], i & 2 ? h[1] : -h[1], i & 4 ? h[2] : -h[2]};
        /* about Y, then about Z: a proper rotation keeps the outward winding outward */
        double x = p[0] * cos(yaw) + p[2] * sin(yaw), z = -p[0] * sin(yaw) + p[2] * cos(yaw);
        double x2 = x * cos(pitch) - p[1] * sin(pitch), y2 = x * sin(pitch) + p[1] * cos(pitch);
        /* Rounded to a few digits: the faces stay planar to well within lint's tolerance. */
        corner[i][0] = c[0] + x2, corner[i][1] = c[1] + y2, corner[i][2] = c[2] + z;
    }
    *volume = 8 * h[0] * h[1] * h[2];
    *radius = sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
}

/* The six faces of a box by corner index (bit 0 x, bit 1 y, bit 2 z), counter-clockwise seen
 * from outside. */
static const int box_faces[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                                    {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};

static void gen_defpoly_box(gen *g) {
    double corner[8][3], c[3], volume, r;
    gen_box_corners(g, corner, &volume, c, &r);
    for (int f = 0; f < 6; f++) {
        double n[3] = {0, 0, 0};
        for (int i = 0; i < 4; i++) {
            const double *p = corner[box_faces[f][i]], *q = corner[box_faces[f][(i + 1) % 4]];
            n[0] += (p[1] - q[1]) * (p[2] + q[2]);
            n[1] += (p[2] - q[2]) * (p[0] + q[0]);
            n[2] += (p[0] - q[0]) * (p[1] + q[1]);
        }
        /* Any length: the compiler normalises it. */
        double s = gen_range(g, 0.5, 3) / sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (int k = 0; k < 3; k++)
            n[k] *= s;
        gen_printf(g, "defpoly");
        gen_vec(g, n);
        gen_printf(g, " 4");
        for (int i = 0; i < 4; i++)
            gen_exact(g, corner[box_faces[f][i]]);
        gen_printf(g, "\n");
    }
    gen_solid(g, volume, c, r);
}

static void gen_mesh(gen *g, unsigned index) {
    double corner[8][3], c[3], volume, r;
    gen_box_corners(g, corner, &volume, c, &r);
    bool duplicate = gen_chance(g, 0.3), unused = gen_chance(g, 0.3);
    if (gen_chance(g, 0.7))
        gen_printf(g, "\ndefpmesh mesh%u\n", index);
    else
        gen_printf(g, "\ndefpmesh\n");
    gen_printf(g, "    vertices %d\n", 8 + duplicate + unused);
    for (int i = 0; i < 8; i++)
        gen_printf(g, "       "), gen_exact(g, corner[i]), gen_printf(g, "\n");
    /* A second entry for corner 0, which some faces use instead: the pool merges them. */
    if (duplicate) gen_printf(g, "       "), gen_exact(g, corner[0]), gen_printf(g, "\n");
    if (unused) gen_printf(g, "        %g %g %g\n", c[0], c[1], c[2]);
    gen_printf(g, "    faces 6\n");
    for (int f = 0; f < 6; f++) {
        gen_printf(g, "        4 ");
        for (int i = 0; i < 4; i++) {
            int v = box_faces[f][i];
            gen_printf(g, " %d", v == 0 && duplicate && f % 2 ? 8 : v);
        }
        gen_printf(g, "\n");
    }
    gen_printf(g, "defend\n");
    gen_solid(g, volume, c, r);
}

static void gen_primitive(gen *g, unsigned index) {
    static const char *const kws[] = {"defcylinder", "defcone", "defsphere", "defbox"};
    static const unsigned min_quality[] = {5, 4, 8, 6};
    unsigned type = gen_int(g, 0, 3);
    double c[3] = {gen_range(g, -20, 20), gen_range(g, -20, 20), gen_range(g, -20, 20)};
    double radius = gen_range(g, 0.1, 2), height = gen_range(g, 0.1, 3), axis[3] = {0, 1, 0};
    double size[3] = {gen_range(g, 0.1, 3), gen_range(g, 0.1, 3), gen_range(g, 0.1, 3)};
    gen_printf(g, "\n%s", kws[type]);
    if (gen_chance(g, 0.7)) gen_printf(g, " prim%u", index);
    gen_printf(g, "\n");
    if (type == 3) {
        gen_printf(g, "    size"), gen_exact(g, size), gen_printf(g, "\n");
    } else {
        gen_printf(g, "    radius %.17g\n", radius);
        if (type != 2) gen_printf(g, "    height %.17g\n", height);
    }
    if (gen_chance(g, 0.8))
        gen_printf(g, "    center"), gen_exact(g, c), gen_printf(g, "\n");
    else
        c[0] = c[1] = c[2] = 0;
    if (type < 2 && gen_chance(g, 0.7)) {
        gen_unit_vector(g, axis);
        gen_printf(g, "    axis"), gen_direction(g, axis), gen_printf(g, "\n");
    }
    if (type == 3 && gen_chance(g, 0.6)) {
        double o[3] = {gen_angle(g, gen_range(g, -180, 180)), gen_angle(g, gen_range(g, -180, 180)),
                       gen_angle(g, gen_range(g, -180, 180))};
        gen_printf(g, "    orientation"), gen_vec(g, o), gen_printf(g, "\n");
    }
    unsigned quality = 0;
    if (type == 3 && gen_chance(g, 0.5))
        quality = 6;
    else if (type != 3 && gen_chance(g, 0.8))
        quality = gen_int(g, min_quality[type], 40);
    if (quality) gen_printf(g, "    quality %u\n", quality);
    gen_printf(g, "defend\n");
    /* Volume and centre of mass, analytic (the compiler's are too). */
    double pi = acos(-1.0), volume, centroid[3], r;
    switch (type) {
    case 0:
        volume = pi * radius * radius * height;
        for (int k = 0; k < 3; k++)
            centroid[k] = c[k] + axis[k] * height / 2;
        r = radius + height;
        break;
    case 1:
        volume = pi * radius * radius * height / 3;
        for (int k = 0; k < 3; k++)
            centroid[k] = c[k] + axis[k] * height / 4;
        r = radius + height;
        break;
    case 2:
        volume = 4 * pi * radius * radius * radius / 3;
        memcpy(centroid, c, sizeof centroid);
        r = radius;
        break;
    default:
        volume = size[0] * size[1] * size[2];
        memcpy(centroid, c, sizeof centroid);
        r = sqrt(size[0] * size[0] + size[1] * size[1] + size[2] * size[2]);
        break;
    }
    gen_solid(g, volume, centroid, r);
}

static void gen_line(gen *g) {
    unsigned n = gen_int(g, 2, 4);
    gen_printf(g, "defline %u", n);
    for (unsigned i = 0; i < n; i++) {
        double p[3] = {gen_range(g, -20, 20), gen_range(g, -20, 20), gen_range(g, -20, 20)};
        gen_vec(g, p);
        gen_extend(g, p, 0);
    }
    gen_printf(g, "\n");
}

typedef struct gen_counts {
    unsigned materials, textures, lights, lmodels, forces, controls;
} gen_counts;

static void gen_physics(gen *g) {
    gen_printf(g, "\ndefphysics%s\n", gen_chance(g, 0.5) ? " body" : "");
    gen_bounded(g, "location", 50, true, false);
    if (gen_chance(g, 0.5)) {
        /* Orientation: bounded within a turn, or a full turn or more on some axis. */
        double o[3], lo[3], hi[3];
        for (int k = 0; k < 3; k++) {
            o[k] = gen_range(g, -90, 90);
            double wide = gen_chance(g, 0.3) ? 200 : gen_range(g, 0, 170);
            lo[k] = gen_angle(g, o[k] - wide);
            hi[k] = gen_angle(g, o[k] + wide);
            o[k] = gen_angle(g, o[k]);
        }
        gen_printf(g, "    orientation"), gen_exact(g, o), gen_printf(g, "\n");
        if (gen_chance(g, 0.8)) gen_printf(g, "    orientation_lower"), gen_exact(g, lo), gen_printf(g, "\n");
        if (gen_chance(g, 0.8)) gen_printf(g, "    orientation_upper"), gen_exact(g, hi), gen_printf(g, "\n");
    }
    gen_bounded(g, "linear", 30, false, false);
    gen_bounded(g, "angular", 60, false, true);
    if (gen_chance(g, 0.4))
        gen_printf(g, "    mass_amount"), gen_num(g, gen_range(g, 1, 1e4)), gen_printf(g, "\n");
    if (gen_chance(g, 0.3) && g->volume > 0) {
        /* Near the computed centre, as lint asks. */
        double com[3];
        for (int k = 0; k < 3; k++)
            com[k] = g->moment[k] / g->volume + gen_range(g, -0.01, 0.01);
        gen_printf(g, "    mass_center"), gen_exact(g, com), gen_printf(g, "\n");
    }
    if (gen_chance(g, 0.5))
        gen_printf(g, "    density"), gen_num(g, gen_range(g, 100, 9000)), gen_printf(g, "\n");
    if (gen_chance(g, 0.3)) {
        double s = gen_range(g, 1, 1000);
        gen_printf(g, "    inertia");
        for (int k = 0; k < 3; k++)
            gen_num(g, s * gen_range(g, 1, 1.5));
        /* Products under 1% of the moments: a larger one whose sign is the geometry's
         * opposite is warned about [inertia-product-sign]. */
        for (int k = 0; k < 3; k++)
            gen_num(g, s * gen_range(g, -0.005, 0.005));
        gen_printf(g, "\n");
    }
    if (gen_chance(g, 0.5)) gen_printf(g, "    elasticity"), gen_num(g, gen_unit(g)), gen_printf(g, "\n");
    double far = 0;
    for (int k = 0; k < 3; k++)
        far = fmax(far, fmax(fabs(g->lo[k]), fabs(g->hi[k])));
    if (gen_chance(g, 0.3)) gen_printf(g, "    bv_radius"), gen_num(g, 4 * far + 1), gen_printf(g, "\n");
    if (gen_chance(g, 0.2)) gen_printf(g, "    bv_latitude"), gen_num(g, 4 * far + 1), gen_printf(g, "\n");
    if (gen_chance(g, 0.2)) gen_printf(g, "    bv_longitude"), gen_num(g, 4 * far + 1), gen_printf(g, "\n");
    if (gen_chance(g, 0.2)) gen_printf(g, "    bv_vertical"), gen_num(g, 4 * far + 1), gen_printf(g, "\n");
    if (gen_chance(g, 0.3)) gen_field3(g, "setviewpoint", -5, 5);
    /* Contact: a sphere (the one shape no random object can make flat) and a friction. */
    if (gen_chance(g, 0.3)) gen_printf(g, "    collision_shape sphere\n");
    if (gen_chance(g, 0.3))
        gen_printf(g, "    friction"), gen_num(g, gen_range(g, 0, 2)), gen_printf(g, "\n");
    gen_printf(g, "defend\n");
}

static void gen_force(gen *g, unsigned i) {
    gen_printf(g, "\ndefforce force-%u\n", i);
    if (gen_chance(g, 0.5))
        gen_printf(g, "    force_type %s\n", gen_chance(g, 0.5) ? "deforming" : "non-deforming");
    double o[3] = {gen_range(g, -10, 10), gen_range(g, -10, 10), gen_range(g, -10, 10)}, lo[3], hi[3];
    for (int k = 0; k < 3; k++)
        lo[k] = o[k] - gen_range(g, 0, 1), hi[k] = o[k] + gen_range(g, 0, 1);
    bool origin = gen_chance(g, 0.7);
    if (!origin) o[0] = o[1] = o[2] = 0, memcpy(lo, o, sizeof o), memcpy(hi, o, sizeof o);
    if (origin) gen_printf(g, "    force_origin"), gen_exact(g, o), gen_printf(g, "\n");
    if (gen_chance(g, 0.5)) gen_printf(g, "    force_origin_low"), gen_exact(g, lo), gen_printf(g, "\n");
    if (gen_chance(g, 0.5)) gen_printf(g, "    force_origin_high"), gen_exact(g, hi), gen_printf(g, "\n");
    double d[3];
    gen_unit_vector(g, d);
    gen_printf(g, "    force_direction %.17g %.17g %.17g\n", d[0], d[1], d[2]);
    double m = gen_range(g, -100, 1000);
    if (gen_chance(g, 0.7))
        gen_printf(g, "    force_magnitude %.17g\n", m);
    else
        m = 0;
    if (gen_chance(g, 0.5))
        gen_printf(g, "    force_magnitude_constraints %.17g %.17g\n", m - gen_range(g, 0, 50),
                   m + gen_range(g, 0, 50));
    if (gen_chance(g, 0.3))
        gen_printf(g, "    force_duration"), gen_num(g, gen_range(g, 0.01, 2)), gen_printf(g, "\n");
    if (gen_chance(g, 0.3)) gen_printf(g, "    asleep %s\n", gen_chance(g, 0.5) ? "yes" : "no");
    gen_printf(g, "defend\n");
}

static void gen_global(gen *g, unsigned i) {
    unsigned type = gen_int(g, 0, 2);
    static const char *const types[] = {"gravity", "constant", "drag"};
    gen_printf(g, "\ndefglobalforce world%u\n    force_type %s\n", i, types[type]);
    if (type != 2 && gen_chance(g, 0.5)) {
        double d[3];
        gen_unit_vector(g, d);
        gen_printf(g, "    force_direction %.17g %.17g %.17g\n", d[0], d[1], d[2]);
    }
    if (type == 0 && gen_chance(g, 0.5))
        gen_printf(g, "    acceleration"), gen_num(g, gen_range(g, 0, 30)), gen_printf(g, "\n");
    if (type == 1 && gen_chance(g, 0.7))
        gen_printf(g, "    force_magnitude"), gen_num(g, gen_range(g, -50, 50)), gen_printf(g, "\n");
    if (type == 2 && gen_chance(g, 0.7))
        gen_printf(g, "    linear_drag"), gen_num(g, gen_range(g, 0, 3)), gen_printf(g, "\n");
    if (type == 2 && gen_chance(g, 0.7))
        gen_printf(g, "    quadratic_drag"), gen_num(g, gen_range(g, 0, 3)), gen_printf(g, "\n");
    if (gen_chance(g, 0.2)) gen_printf(g, "    asleep yes\n");
    gen_printf(g, "defend\n");
}

static void gen_appearance(gen *g, gen_counts *n) {
    for (unsigned i = 0; i < n->materials; i++) {
        gen_printf(g, "\ndefmaterial mat.%u\n", i);
        static const char *const colours[] = {"emission", "ambient", "diffuse", "specular"};
        for (int k = 0; k < 4; k++)
            if (gen_chance(g, 0.5)) gen_field3(g, colours[k], 0, 1);
        if (gen_chance(g, 0.5))
            gen_printf(g, "    shininess"), gen_num(g, gen_range(g, 0, 128)), gen_printf(g, "\n");
        if (gen_chance(g, 0.3)) gen_printf(g, "    alpha"), gen_num(g, gen_unit(g)), gen_printf(g, "\n");
        gen_printf(g, "defend\n");
    }
    for (unsigned i = 0; i < n->lights; i++) {
        gen_printf(g, "\ndeflight lamp%u\n", i);
        if (gen_chance(g, 0.5)) gen_field3(g, "color", 0, 1);
        if (gen_chance(g, 0.5)) gen_field3(g, "ambient", 0, 1);
        if (gen_chance(g, 0.6)) {
            double p[3] = {gen_range(g, -5, 5), gen_range(g, 0.5, 5), gen_range(g, -5, 5)};
            gen_printf(g, "    position"), gen_vec(g, p), gen_printf(g, " %d\n", gen_chance(g, 0.5) ? 1 : 0);
        }
        if (gen_chance(g, 0.5)) {
            double d[3];
            gen_unit_vector(g, d);
            gen_printf(g, "    spot_direction"), gen_vec(g, d), gen_printf(g, "\n");
        }
        if (gen_chance(g, 0.5))
            gen_printf(g, "    spot_exponent"), gen_num(g, gen_range(g, 0, 128)), gen_printf(g, "\n");
        if (gen_chance(g, 0.5)) {
            double cutoff = gen_chance(g, 0.2) ? 180 : gen_range(g, 0, 90);
            gen_printf(g, "    spot_cutoff %.17g\n", gen_angle(g, cutoff));
        }
        gen_printf(g, "defend\n");
    }
    for (unsigned i = 0; i < n->lmodels; i++) {
        gen_printf(g, "\ndeflmodel scene_%u\n", i);
        if (gen_chance(g, 0.5)) gen_field3(g, "ambient", 0, 1);
        if (gen_chance(g, 0.3)) gen_printf(g, "    local_viewer %s\n", gen_chance(g, 0.5) ? "yes" : "no");
        if (gen_chance(g, 0.5)) {
            gen_printf(g, "    attenuation"), gen_num(g, gen_range(g, 0, 2)), gen_num(g, gen_range(g, 0, 1));
            gen_printf(g, "\n");
        }
        if (gen_chance(g, 0.3))
            gen_printf(g, "    attenuation2"), gen_num(g, gen_range(g, 0, 0.1)), gen_printf(g, "\n");
        if (gen_chance(g, 0.3)) gen_printf(g, "    two_side %s\n", gen_chance(g, 0.5) ? "yes" : "no");
        gen_printf(g, "defend\n");
    }
    if (n->textures) gen_printf(g, "\n");
    for (unsigned i = 0; i < n->textures; i++)
        gen_printf(g, "deftexture tex%u \"images/tex %u.rgb\"\n", i, i);
}

static void gen_controls(gen *g, const gen_counts *n) {
    for (unsigned i = 0; i < n->controls; i++) {
        gen_printf(g, "\ndefcontrol stick%u\n", i);
        double t[3], r[3];
        for (int k = 0; k < 3; k++)
            t[k] = gen_chance(g, 0.5) ? gen_range(g, -1, 1) : 0;
        for (int k = 0; k < 3; k++)
            r[k] = gen_chance(g, 0.5) ? gen_angle(g, gen_range(g, -30, 30)) : 0;
        gen_printf(g, "    translation"), gen_exact(g, t), gen_printf(g, "\n");
        double lo[3], hi[3];
        for (int k = 0; k < 3; k++)
            lo[k] = t[k] - gen_range(g, 0, 1), hi[k] = t[k] + gen_range(g, 0, 1);
        if (gen_chance(g, 0.6)) gen_printf(g, "    translation_lower"), gen_exact(g, lo), gen_printf(g, "\n");
        if (gen_chance(g, 0.6)) gen_printf(g, "    translation_upper"), gen_exact(g, hi), gen_printf(g, "\n");
        if (gen_chance(g, 0.6))
            gen_printf(g, "    rotation"), gen_exact(g, r), gen_printf(g, "\n");
        else
            r[0] = r[1] = r[2] = 0;
        for (int k = 0; k < 3; k++)
            lo[k] = r[k] - gen_angle(g, gen_range(g, 0, 20)),
            hi[k] = r[k] + gen_angle(g, gen_range(g, 0, 20));
        if (gen_chance(g, 0.6)) gen_printf(g, "    rotation_lower"), gen_exact(g, lo), gen_printf(g, "\n");
        if (gen_chance(g, 0.6)) gen_printf(g, "    rotation_upper"), gen_exact(g, hi), gen_printf(g, "\n");
        gen_printf(g, "defend\n");
    }
    /* Every control is read by a mapping (or it would be unused). */
    static const char *const matrices[] = {"rot_to_force_origin", "rot_to_force_vector",
                                           "trans_to_force_origin", "trans_to_force_vector"};
    for (unsigned i = 0; i < n->controls; i++) {
        gen_printf(g, "\ndefmapping map%u\n    object stick%u\n    force force-%u\n", i, i,
                   gen_int(g, 0, n->forces - 1));
        for (int m = 0; m < 4; m++) {
            if (!gen_chance(g, 0.5)) continue;
            gen_printf(g, "    %s\n", matrices[m]);
            for (int r = 0; r < 3; r++) {
                gen_printf(g, "       ");
                for (int c = 0; c < 3; c++)
                    gen_num(g, gen_chance(g, 0.5) ? 0 : gen_range(g, -100, 100));
                gen_printf(g, "\n");
            }
        }
        gen_printf(g, "defend\n");
    }
}

/* A set* statement naming a random definition of one kind (marked used). */
static void gen_state(gen *g, const gen_counts *n, bool *used[4]) {
    unsigned kind = gen_int(g, 0, 4);
    static const char *const kws[] = {"setmaterial mat.", "settexture tex", "setlight lamp",
                                      "setlmodel scene_"};
    unsigned have[4] = {n->materials, n->textures, n->lights, n->lmodels};
    if (kind == 4) {
        gen_printf(g, "setthreshold break %.6g bend %.6g\n", gen_range(g, 0, 1e7), gen_range(g, 0, 1e7));
        return;
    }
    if (!have[kind]) return;
    unsigned i = gen_int(g, 0, have[kind] - 1);
    used[kind][i] = true;
    gen_printf(g, "%s%u\n", kws[kind], i);
}

/* The text of random object number `seed` (malloc'd). */
static char *gen_object(uint64_t seed, size_t *len) {
    gen g;
    memset(&g, 0, sizeof g);
    g.cap = 1 << 14;
    g.buf = malloc(g.cap);
    g.buf[0] = '\0';
    g.rng = seed * 0x2545F4914F6CDD1Dull + 1;
    for (int k = 0; k < 3; k++)
        g.lo[k] = 1e300, g.hi[k] = -1e300;
    static const char *const systems[][5] = {
        {"meters", "newtons", "kilograms", "degrees", "seconds"},
        {"meters", "newtons", "kilos", "radians", "seconds"},
        {"feet", "lbf", "slugs", "degrees", "seconds"},
        {"millimeters", "kilonewtons", "grams", "radians", "minutes"},
        {"inches", "newtons", "pounds", "degrees", "hours"},
    };
    const char *const *u = systems[gen_next(&g) % 5];
    g.degrees = strcmp(u[3], "degrees") == 0;
    gen_printf(&g,
               "/* random object %llu */\ndefunits\n    dimension %s\n    force %s\n    mass %s\n"
               "    angle %s\n    time %s\ndefend\n",
               (unsigned long long)seed, u[0], u[1], u[2], u[3], u[4]);

    gen_counts n = {gen_int(&g, 0, 4), gen_int(&g, 0, 2), gen_int(&g, 0, 3),
                    gen_int(&g, 0, 2), gen_int(&g, 0, 3), 0};
    n.controls = n.forces ? gen_int(&g, 0, 2) : 0;
    bool *used[4];
    unsigned have[4] = {n.materials, n.textures, n.lights, n.lmodels};
    for (int k = 0; k < 4; k++)
        used[k] = calloc(have[k] + 1, sizeof(bool));

    /* Geometry first, into its own buffer, so the physics can aim its centre of mass. */
    gen geo = g;
    geo.buf = malloc(geo.cap = 1 << 14);
    geo.len = 0;
    geo.buf[0] = '\0';
    gen_printf(&geo, "\n");
    unsigned items = gen_int(&geo, 1, 8), meshes = 0, prims = 0;
    for (unsigned i = 0; i < items; i++) {
        while (gen_chance(&geo, 0.4))
            gen_state(&geo, &n, used);
        switch (gen_int(&geo, 0, 3)) {
        case 0: gen_defpoly_box(&geo); break;
        case 1: gen_mesh(&geo, meshes++); break;
        case 2: gen_primitive(&geo, prims++); break;
        default:
            gen_line(&geo);
            if (i + 1 == items) gen_defpoly_box(&geo); /* something solid, always */
            break;
        }
    }
    for (int k = 0; k < 4; k++)
        for (unsigned i = 0; i < have[k]; i++)
            if (!used[k][i]) {
                static const char *const kws[] = {"setmaterial mat.", "settexture tex", "setlight lamp",
                                                  "setlmodel scene_"};
                gen_printf(&geo, "%s%u\n", kws[k], i);
            }
    g.volume = geo.volume;
    memcpy(g.moment, geo.moment, sizeof g.moment);
    memcpy(g.lo, geo.lo, sizeof g.lo);
    memcpy(g.hi, geo.hi, sizeof g.hi);
    g.rng = geo.rng;

    if (gen_chance(&g, 0.8)) gen_physics(&g);
    for (unsigned i = 0; i < n.forces; i++)
        gen_force(&g, i);
    for (unsigned i = 0, ng = gen_int(&g, 0, 2); i < ng; i++)
        gen_global(&g, i);
    gen_appearance(&g, &n);
    gen_controls(&g, &n);
    gen_printf(&g, "%s", geo.buf);
    free(geo.buf);
    for (int k = 0; k < 4; k++)
        free(used[k]);
    if (len) *len = g.len;
    return g.buf;
}

enum { RANDOM_OBJECTS = 200, RANDOM_SEED = 20240611 };

#ifndef TEST_ASCII_SHARED_ONLY

/* ======== the tests ======== */

/* Compiles text, writes it, and checks: the text compiles clean to an equal IR, and writing
 * that IR gives the same bytes again.  Returns the canonical text (free with npsoff_free). */
static char *check_round_trip(const char *name, const char *text, size_t len) {
    npsoff_ir *ir = compile_clean(name, text, len);
    size_t n1, n2, n3;
    char *t1 = write_text(ir, &n1), *t2 = write_text(ir, &n2);
    if (n1 != n2 || memcmp(t1, t2, n1) != 0) fail_msg("%s: two writes of one IR differ", name);
    npsoff_free(t2);
    char label[300];
    snprintf(label, sizeof label, "%s (canonical)", name);
    npsoff_ir *back = compile_clean(label, t1, n1);
    char why[512];
    if (!ir_equal(ir, back, CMP_SKIP_SOURCE, why, sizeof why)) {
        print_error("---- canonical text of %s\n%.*s\n----\n", name, n1 > 8000 ? 8000 : (int)n1, t1);
        fail_msg("%s: the canonical text compiles to a different IR: %s", name, why);
    }
    char *t3 = write_text(back, &n3);
    if (n1 != n3 || memcmp(t1, t3, n1) != 0) fail_msg("%s: the canonical text is not a fixed point", name);
    npsoff_free(t3);
    npsoff_ir_free(back);
    npsoff_ir_free(ir);
    return t1;
}

static void expect_text(const char *input, const char *expected) {
    npsoff_ir *ir = compile_clean("t.off", input, strlen(input));
    char *got = write_text(ir, NULL);
    if (strcmp(got, expected) != 0) print_error("--- expected\n%s--- got\n%s---\n", expected, got);
    assert_string_equal(got, expected);
    npsoff_free(got);
    npsoff_ir_free(ir);
    npsoff_free(check_round_trip("t.off", input, strlen(input)));
}

#define HEADER                                                                                               \
    "/* written by offc " NPSOFF_VERSION_STRING                                                              \
    ": canonical NPSOFF in SI units; values offc computes are left out */\n"
#define SI_UNITS                                                                                             \
    "\ndefunits\n    dimension meters\n    force newtons\n    mass kilograms\n    angle radians\n    time "  \
    "seconds\n"                                                                                              \
    "defend\n"

/* A small object, reviewed line by line: the layout every canonical file has. */
static void test_small_object_exact_text(void **state) {
    (void)state;
    expect_text(
        "/* a wedge on a plinth, in feet and degrees */\n"
        "defunits dimension feet force lbf mass slugs angle degrees defend\n"
        "defphysics wedge\n"
        "    location 10 0 -0.0\n"
        "    orientation_lower -10 -180 -5  orientation_upper 10 180 5\n"
        "    linear_upper 100 10 10\n"
        "    elasticity 0.25\n"
        "defend\n"
        "defforce push force_direction 1 0 0 force_magnitude 5 force_magnitude_constraints 0 10 defend\n"
        "defmaterial oak diffuse 0.6 0.4 0.2 defend\n"
        "defmaterial brass specular 0.9 0.8 0.3 shininess 90 defend\n"
        "setmaterial brass\n"
        "defsphere knob radius 0.25 center 0 3 0 quality 16 defend\n"
        "setmaterial oak\n"
        "setthreshold break 1000 bend 500\n"
        "defpoly 0 0 -2 3  0 0 0  0 1 0  1 0 0\n"
        "defpoly 0 0  2 3  0 0 1  1 0 1  0 1 1\n"
        "defpoly -1 0 0 4  0 0 0  0 0 1  0 1 1  0 1 0\n"
        "defpoly 0 -1 0 4  0 0 0  1 0 0  1 0 1  0 0 1\n"
        "defpoly 1 1 0 4  1 0 0  0 1 0  0 1 1  1 0 1\n"
        "defline 2 0 0 0 0 2 0\n"
        "defpmesh spike vertices 5\n"
        "    3 0 -0.5  3.5 0 0.5  4 0 -0.5  9 9 9  3.5 1 -0.1\n"
        "  faces 4  3 2 1 0  3 4 2 0  3 4 1 2  3 4 0 1\n"
        "defend\n",
        HEADER SI_UNITS "\n"
                        "defphysics wedge\n"
                        "    location 3.048 0 -0\n"
                        "    orientation_lower -0.17453292519943295 -8 -0.08726646259971647\n"
                        "    orientation_upper 0.17453292519943295 8 0.08726646259971647\n"
                        "    linear_upper 30.48 3.048 3.048\n"
                        "    elasticity 0.25\n"
                        "defend\n"
                        "\n"
                        "defforce push\n"
                        "    force_direction 1 0 0\n"
                        "    force_magnitude 22.2411080763025\n"
                        "    force_magnitude_constraints 0 44.482216152605\n"
                        "defend\n"
                        "\n"
                        "defmaterial oak\n"
                        "    diffuse 0.6 0.4 0.2\n"
                        "defend\n"
                        "\n"
                        "defmaterial brass\n"
                        "    specular 0.9 0.8 0.3\n"
                        "    shininess 90\n"
                        "defend\n"
                        "\n"
                        "setmaterial brass\n"
                        "defsphere knob\n"
                        "    radius 0.0762\n"
                        "    center 0 0.9144 0\n"
                        "    quality 16\n"
                        "defend\n"
                        "\n"
                        "setmaterial oak\n"
                        "setthreshold break 47880.25898033584 bend 23940.12949016792\n"
                        "defpoly 0 0 -1 3 0 0 0 0 0.3048 0 0.3048 0 0\n"
                        "defpoly 0 0 1 3 0 0 0.3048 0.3048 0 0.3048 0 0.3048 0.3048\n"
                        "defpoly -1 0 0 4 0 0 0 0 0 0.3048 0 0.3048 0.3048 0 0.3048 0\n"
                        "defpoly 0 -1 0 4 0 0 0 0.3048 0 0 0.3048 0 0.3048 0 0 0.3048\n"
                        "defpoly 0.7071067804790435 0.7071067804790435 0 "
                        "4 0.3048 0 0 0 0.3048 0 0 0.3048 0.3048 0.3048 0 0.3048\n"
                        "defline 2 0 0 0 0 0.6096 0\n"
                        "\n"
                        "defpmesh spike\n"
                        "    vertices 4\n"
                        "        1.2192 0 -0.1524\n"
                        "        1.0668 0 0.1524\n"
                        "        0.9144 0 -0.1524\n"
                        "        1.0668 0.3048 -0.03048\n"
                        "    faces 4\n"
                        "        3  0 1 2\n"
                        "        3  3 0 2\n"
                        "        3  3 1 0\n"
                        "        3  3 2 1\n"
                        "defend\n");
}

static void test_contact_fields_exact_text(void **state) {
    (void)state;
    expect_text("defunits dimension feet defend\n"
                "/* a wall */\n"
                "defphysics wall mass_amount 10\n"
                "    collision_shape hull  friction 0.75\n"
                "    static yes\n"
                "defend\n"
                "defbox size 1 2 3 defend\n",
                HEADER SI_UNITS "\n"
                                "defphysics wall\n"
                                "    mass_amount 10\n"
                                "    collision_shape hull\n"
                                "    friction 0.75\n"
                                "    static yes\n"
                                "defend\n"
                                "\n"
                                "defbox\n"
                                "    size 0.3048 0.6096 0.9144\n"
                                "defend\n");
    for (size_t i = 0; i < sizeof contact_cases / sizeof *contact_cases; i++) {
        const struct contact_case *c = &contact_cases[i];
        char in[512], want[512];
        snprintf(in, sizeof in, "defunits dimension meters defend\ndefphysics mass_amount 1 %s defend\n%s",
                 c->given, c->body);
        snprintf(want, sizeof want, "\ndefphysics\n    mass_amount 1\n%sdefend\n", c->block);
        char *t = check_round_trip("contact.off", in, strlen(in));
        if (!strstr(t, want)) fail_msg("'%s': the canonical text has no\n%s\nin\n%s", c->given, want, t);
        npsoff_free(t);
    }
}

/* One IR, one text: written twice, and from the IR its own text compiles to. */
static void test_deterministic(void **state) {
    (void)state;
    size_t n;
    char **paths = example_paths(&n);
    for (size_t i = 0; i < n; i++) {
        size_t len;
        char *text = tu_read_file(paths[i], &len);
        npsoff_ir *ir = compile_clean(paths[i], text, len);
        size_t n1, n2;
        char *a = write_text(ir, &n1), *b = write_text(ir, &n2);
        assert_int_equal(n1, n2);
        assert_memory_equal(a, b, n1);
        npsoff_free(a);
        npsoff_free(b);
        npsoff_ir_free(ir);
        free(text);
    }
    free_paths(paths, n);
}

/* Every example: its canonical text compiles without a diagnostic to the same IR. */
static void test_examples_round_trip(void **state) {
    (void)state;
    size_t n;
    char **paths = example_paths(&n);
    for (size_t i = 0; i < n; i++) {
        size_t len;
        char *text = tu_read_file(paths[i], &len);
        npsoff_free(check_round_trip(paths[i], text, len));
        free(text);
    }
    free_paths(paths, n);
}

/* The canonical text says SI, and compiling it keeps every computed bit. */
static void test_examples_si_and_computed_bits(void **state) {
    (void)state;
    size_t n;
    char **paths = example_paths(&n);
    for (size_t i = 0; i < n; i++) {
        size_t len, tlen;
        char *text = tu_read_file(paths[i], &len);
        npsoff_ir *ir = compile_clean(paths[i], text, len);
        char *canonical = write_text(ir, &tlen);
        npsoff_ir *back = compile_clean("canonical.off", canonical, tlen);
        assert_true(back->units.declared);
        assert_string_equal(back->units.length, "meters");
        assert_string_equal(back->units.angle, "radians");
        assert_true(back->units.length_to_si == 1.0 && back->units.angle_to_si == 1.0);
        assert_int_equal(back->physics.computed, ir->physics.computed);
        npsoff_ir_free(back);
        npsoff_free(canonical);
        npsoff_ir_free(ir);
        free(text);
    }
    free_paths(paths, n);
}

/* 200 random objects, every one clean, each round trip exact. */
static void test_random_objects_round_trip(void **state) {
    (void)state;
    for (uint64_t i = 0; i < RANDOM_OBJECTS; i++) {
        size_t len;
        char *text = gen_object(RANDOM_SEED + i, &len);
        char name[64];
        snprintf(name, sizeof name, "random-%llu.off", (unsigned long long)(RANDOM_SEED + i));
        npsoff_free(check_round_trip(name, text, len));
        free(text);
    }
}

/* A block drawn before any setmaterial comes after the materialled defpoly polygons in the IR;
 * the writer must still put it before the setmaterial. */
static void test_state_never_has_to_go_back(void **state) {
    (void)state;
    const char *text = UNITS "defmaterial red defend deftexture wood \"w.rgb\"\n"
                             "defbox plain size 1 1 1 center 5 5 5 defend\n"
                             "setmaterial red\n"
                             "defpoly 0 -1 0 3  4 0 -0.5  3.5 0 0.5  3 0 -0.5\n"
                             "defpoly 0 0.4 -1 3  3.5 1 -0.1  4 0 -0.5  3 0 -0.5\n"
                             "settexture wood\n"
                             "defpoly 1 0.3 0.5 3  3.5 1 -0.1  3.5 0 0.5  4 0 -0.5\n"
                             "defpoly -1 0.3 0.5 3  3.5 1 -0.1  3 0 -0.5  3.5 0 0.5\n"
                             "defsphere radius 1 center -5 0 0 defend\n";
    npsoff_ir *ir = compile_clean("t.off", text, strlen(text));
    /* In the IR: the four defpolys (red), then the box (no material), then the sphere. */
    assert_int_equal(ir->polygons[0].material, 0);
    assert_int_equal(ir->primitives[0].material, NPSOFF_NONE);
    char *out = write_text(ir, NULL);
    const char *box = strstr(out, "defbox"), *set = strstr(out, "setmaterial red"),
               *tex = strstr(out, "settexture");
    assert_non_null(box);
    assert_non_null(set);
    assert_true(box < set);
    assert_true(tex > set);
    npsoff_free(out);
    npsoff_ir_free(ir);
    npsoff_free(check_round_trip("t.off", text, strlen(text)));
}

/* Values that were given, even at the computed value, stay given; computed ones stay out. */
static void test_given_and_computed_values(void **state) {
    (void)state;
    const char *given = UNITS "defphysics mass_amount 1000 mass_center 0 0 0 density 1000 elasticity 0.5\n"
                              "  inertia 166.66666666666666 166.66666666666666 166.66666666666666 0 0 0\n"
                              "  bv_radius 0.8660254037844386 bv_longitude 2 setviewpoint 0 0.5 0\n"
                              "  bend_stiffness 3.5e5 bend_damping 0 collision_shape box friction 0.5\n"
                              "  static yes defend\n"
                              "defbox size 1 1 1 defend\n";
    npsoff_ir *ir = compile_clean("given.off", given, strlen(given));
    assert_int_equal(ir->physics.computed, NPSOFF_COMPUTED_BOUNDING_BOX);
    char *out = write_text(ir, NULL);
    static const char *const fields[] = {"mass_amount 1000",
                                         "mass_center 0 0 0",
                                         "density 1000",
                                         "elasticity 0.5",
                                         "inertia ",
                                         "bv_radius ",
                                         "bv_longitude 2",
                                         "setviewpoint 0 0.5 0",
                                         "bend_stiffness 350000",
                                         "bend_damping 0",
                                         "collision_shape box",
                                         "friction 0.5",
                                         "static yes"};
    for (size_t i = 0; i < sizeof fields / sizeof *fields; i++)
        if (!strstr(out, fields[i])) fail_msg("'%s' missing from:\n%s", fields[i], out);
    npsoff_free(out);
    npsoff_ir_free(ir);
    npsoff_free(check_round_trip("given.off", given, strlen(given)));

    const char *computed = UNITS "defbox size 1 1 1 defend\n";
    ir = compile_clean("computed.off", computed, strlen(computed));
    assert_true(ir->physics.computed & NPSOFF_COMPUTED_BEND_STIFFNESS);
    assert_true(ir->physics.computed & NPSOFF_COMPUTED_BEND_DAMPING);
    out = write_text(ir, NULL);
    assert_null(strstr(out, "defphysics"));
    assert_null(strstr(out, "bend_"));
    /* the bounding volume (a cube: the box), the default friction, both computed, moving:
     * nothing of contact is written */
    assert_int_equal(ir->physics.collision_shape, NPSOFF_SHAPE_BOX);
    assert_true(ir->physics.computed & NPSOFF_COMPUTED_COLLISION_SHAPE);
    assert_null(strstr(out, "collision_shape"));
    assert_true(ir->physics.computed & NPSOFF_COMPUTED_FRICTION);
    assert_true(ir->physics.friction == 0.5);
    assert_false(ir->physics.is_static);
    assert_null(strstr(out, "friction"));
    npsoff_free(out);
    npsoff_ir_free(ir);
}

/* Key poses in order, on their axis, in SI; the bend spring only where the source gave it. */
static void test_keys_and_bend_spring(void **state) {
    (void)state;
    expect_text("defunits dimension feet force lbf mass slugs angle degrees defend\n"
                "defphysics mass_amount 2 bend_stiffness 100 bend_damping 0 defend\n"
                "defcontrol stick rotation_lower 0 0 -30 rotation_upper 0 0 30 defend\n"
                "defcontrol pedals translation_lower 0 0 -0.25 translation_upper 0 0 0.25 defend\n"
                "defforce elevator force_origin -10 0 0 force_direction 0 1 0 defend\n"
                "defmapping stick_to_elevator\n"
                "    object stick\n"
                "    force elevator\n"
                "    key_rotation pitch -30  -10 0 0  0 -50 0\n"
                "    key_rotation pitch 0    -10 0 0  0 0 0\n"
                "    key_rotation pitch 30   -10.5 0 0  0 80 0\n"
                "defend\n"
                "defmapping pedals_to_elevator object pedals force elevator\n"
                "    key_translation z -0.25  -10 0 1  0 0 -5\n"
                "    key_translation z 0.25  -10 0 -1  0 0 5\n"
                "defend\n",
                HEADER SI_UNITS
                "\n"
                "defphysics\n"
                "    mass_amount 29.187805874412728\n"
                "    bend_stiffness 1459.3902937206365\n"
                "    bend_damping 0\n"
                "defend\n"
                "\n"
                "defforce elevator\n"
                "    force_origin -3.048 0 0\n"
                "    force_direction 0 1 0\n"
                "defend\n"
                "\n"
                "defcontrol stick\n"
                "    rotation_lower 0 0 -0.5235987755982989\n"
                "    rotation_upper 0 0 0.5235987755982989\n"
                "defend\n"
                "\n"
                "defcontrol pedals\n"
                "    translation_lower 0 0 -0.0762\n"
                "    translation_upper 0 0 0.0762\n"
                "defend\n"
                "\n"
                "defmapping stick_to_elevator\n"
                "    object stick\n"
                "    force elevator\n"
                "    key_rotation pitch -0.5235987755982989  -3.048 0 0  0 -222.411080763025 0\n"
                "    key_rotation pitch 0  -3.048 0 0  0 0 0\n"
                "    key_rotation pitch 0.5235987755982989  -3.2004 0 0  0 355.85772922084 0\n"
                "defend\n"
                "\n"
                "defmapping pedals_to_elevator\n"
                "    object pedals\n"
                "    force elevator\n"
                "    key_translation z -0.0762  -3.048 0 0.3048  0 0 -22.2411080763025\n"
                "    key_translation z 0.0762  -3.048 0 -0.3048  0 0 22.2411080763025\n"
                "defend\n");
}

/* Keys the text cannot say as they are (lint would reject them, or they would read back as
 * something else) are refused, not written. */
static void test_unwritable_keys_refused(void **state) {
    (void)state;
    const char *text =
        UNITS "defphysics mass_amount 1 defend\n"
              "defcontrol c rotation_upper 10 0 0 defend defforce f force_direction 1 0 0 defend\n"
              "defmapping m object c force f key_rotation roll 0 0 0 0 0 0 0\n"
              "  key_rotation roll 10 0 0 0 1 0 0 defend\n";
    npsoff_ir *ir = compile_clean("t.off", text, strlen(text));
    npsoff_mapping *m = &ir->mappings[0];
    assert_int_equal(m->key_axis, NPSOFF_KEY_ROT_ROLL);
    char *out = (char *)1;
    size_t n = 7;
    m->key_axis = NPSOFF_KEY_NONE; /* keys without an axis */
    assert_int_equal(npsoff_write_ascii(ir, &out, &n), NPSOFF_ERR_INVALID);
    assert_null(out);
    m->key_axis = (npsoff_key_axis)7; /* no such axis */
    assert_int_equal(npsoff_write_ascii(ir, &out, &n), NPSOFF_ERR_INVALID);
    m->key_axis = NPSOFF_KEY_ROT_ROLL;
    m->nkeys = 1; /* one key is no curve */
    assert_int_equal(npsoff_write_ascii(ir, &out, &n), NPSOFF_ERR_INVALID);
    m->nkeys = 3; /* past the key array */
    assert_int_equal(npsoff_write_ascii(ir, &out, &n), NPSOFF_ERR_INVALID);
    m->nkeys = 2;
    m->first_key = 1;
    assert_int_equal(npsoff_write_ascii(ir, &out, &n), NPSOFF_ERR_INVALID);
    m->first_key = 0;
    ir->keys[1].value = ir->keys[0].value; /* not strictly increasing */
    assert_int_equal(npsoff_write_ascii(ir, &out, &n), NPSOFF_ERR_INVALID);
    ir->keys[1].value = 10;
    ir->keys[1].vector[2] = INFINITY;
    assert_int_equal(npsoff_write_ascii(ir, &out, &n), NPSOFF_ERR_INVALID);
    ir->keys[1].vector[2] = 0;
    m->rot_to_force_vector[4] = 1; /* keys beside a matrix */
    assert_int_equal(npsoff_write_ascii(ir, &out, &n), NPSOFF_ERR_INVALID);
    m->rot_to_force_vector[4] = 0;
    m->nkeys = 0; /* a matrix mapping with an axis */
    assert_int_equal(npsoff_write_ascii(ir, &out, &n), NPSOFF_ERR_INVALID);
    m->key_axis = NPSOFF_KEY_NONE; /* a matrix mapping, but two keys nobody owns */
    assert_int_equal(npsoff_write_ascii(ir, &out, &n), NPSOFF_ERR_INVALID);
    m->first_key = 1; /* ... and a matrix mapping that says it starts somewhere */
    ir->nkeys = 0;
    assert_int_equal(npsoff_write_ascii(ir, &out, &n), NPSOFF_ERR_INVALID);
    m->first_key = 0; /* a plain matrix mapping now: written, without keys */
    assert_int_equal(npsoff_write_ascii(ir, &out, &n), NPSOFF_OK);
    assert_null(strstr(out, "key_"));
    npsoff_free(out);
    ir->nkeys = 2;
    m->key_axis = NPSOFF_KEY_ROT_ROLL;
    m->nkeys = 2;
    assert_int_equal(npsoff_write_ascii(ir, &out, &n), NPSOFF_OK);
    assert_non_null(strstr(out, "    key_rotation roll 10  0 0 0  1 0 0\n"));
    npsoff_free(out);
    npsoff_ir_free(ir);
}

/* Normals and axes the compiler normalises come back to the last bit, however they were
 * written; so do negative zeros and numbers that need all 17 digits. */
static void test_unit_vectors_and_awkward_numbers(void **state) {
    (void)state;
    const char *text =
        /* The needle of a cone has no inertia a body can have: it is stated instead. */
        UNITS "defphysics mass_amount 1 inertia 1 1 1 0 0 0 defend\n"
              "defcylinder radius 0.1 height 0.30000000000000004 axis 0.6 0.8 0 defend\n"
              "defcone radius 1e-7 height 1e21 center -0 0 -0 axis 0.57735 0.57735 0.57735 defend\n"
              "defline 2 -0 -0 -0 1 1 1\n"
              "defpoly 0.123 0.456 0.789 3  0 0 0  1 -2 1  1e-300 2 0\n";
    npsoff_diags *s = npsoff_diags_new(0);
    npsoff_ir *ir = NULL;
    /* The polygon's stated normal is not its winding's: a warning, but it compiles. */
    assert_int_equal(npsoff_compile_buffer("t.off", text, strlen(text), NULL, s, &ir), NPSOFF_OK);
    npsoff_diags_free(s);
    char *out = write_text(ir, NULL);
    s = npsoff_diags_new(0);
    npsoff_ir *back = NULL;
    assert_int_equal(npsoff_compile_buffer("c.off", out, strlen(out), NULL, s, &back), NPSOFF_OK);
    npsoff_diags_free(s);
    expect_ir_equal("awkward", ir, back, CMP_SKIP_SOURCE);
    /* The line came first, so its -0 is the pool's vertex, and the polygon's 0 merged in. */
    assert_true(signbit(ir->vertices[ir->corners[ir->polygons[0].first]][0]));
    assert_true(signbit(back->vertices[back->corners[back->polygons[0].first]][0]));
    npsoff_ir_free(back);
    npsoff_free(out);
    npsoff_ir_free(ir);
}

/* Thousands of random unit vectors as defpoly normals: each is written so that it normalises
 * to itself (about a third need a different spelling). */
static void test_many_normals(void **state) {
    (void)state;
    gen g;
    memset(&g, 0, sizeof g);
    g.rng = 7;
    size_t cap = 1 << 20, len = 0;
    char *text = malloc(cap);
    len += (size_t)snprintf(text, cap, "%s", UNITS);
    for (int i = 0; i < 3000; i++) {
        double n[3];
        gen_unit_vector(&g, n);
        /* A triangle in the plane through the origin with that normal. */
        double a[3] = {-n[1], n[0], 0};
        if (fabs(n[2]) > 0.9) a[0] = 0, a[1] = -n[2], a[2] = n[1];
        double b[3] = {n[1] * a[2] - n[2] * a[1], n[2] * a[0] - n[0] * a[2], n[0] * a[1] - n[1] * a[0]};
        len += (size_t)snprintf(text + len, cap - len,
                                "defpoly %.17g %.17g %.17g 3 %d 0 0 %.17g %.17g %.17g %.17g %.17g %.17g\n",
                                n[0], n[1], n[2], i, i + a[0], a[1], a[2], i + b[0], b[1], b[2]);
    }
    npsoff_diags *s = npsoff_diags_new(0);
    npsoff_diags_disable(s, NPSOFF_RULE_OPEN_GEOMETRY);
    npsoff_diags_disable(s, NPSOFF_RULE_NORMAL_MISMATCH);
    npsoff_ir *ir = NULL;
    assert_int_equal(npsoff_compile_buffer("n.off", text, len, NULL, s, &ir), NPSOFF_OK);
    char *out = write_text(ir, NULL);
    npsoff_ir *back = NULL;
    assert_int_equal(npsoff_compile_buffer("c.off", out, strlen(out), NULL, s, &back), NPSOFF_OK);
    expect_ir_equal("normals", ir, back, CMP_SKIP_SOURCE);
    npsoff_ir_free(back);
    npsoff_free(out);
    npsoff_ir_free(ir);
    npsoff_diags_free(s);
    free(text);
}

/* Vectors with one component near 1 and the others tiny leave the writer no choice for that
 * component within 1e-6 of unit length, and the stored vector came back one bit off (found by
 * fuzz_write as an unstable text -> binary -> text): such normals and axes, typed and random,
 * and a normal normalised from a length far from 1. */
static void test_dominant_unit_vectors(void **state) {
    (void)state;
    gen g;
    memset(&g, 0, sizeof g);
    g.rng = 11;
    size_t cap = 1 << 20, len = 0;
    char *text = malloc(cap);
    assert_non_null(text);
    len += (size_t)snprintf(
        text, cap, "%s%s", UNITS,
        "defcylinder radius 1 height 1 axis -0.999971 0.0000021 0 defend\n"
        "defcone radius 1 height 1 axis 0.0000032 0.999985 0 defend\n"
        "defpoly -0.999971 0.0000021 0 3  0 0 0  0 0 -1  0 1 0\n"
        "defpoly -714087 -0.696311 0.696311 3  -8.4 0.4 0.25  -8.4 0.3 0.15  -7.8 0.35 0.35\n");
    for (int i = 0; i < 1000; i++) {
        /* Within 1e-4 of unit length, as an axis must be; tiny components from 1e-1 to 1e-12. */
        double e = pow(10, -1 - (int)gen_range(&g, 0, 12));
        double n[3] = {(i % 2 ? 1 : -1) * gen_range(&g, 1 - 5e-5, 1 + 5e-5), e * gen_range(&g, -0.5, 0.5),
                       e * gen_range(&g, -0.5, 0.5)};
        len += (size_t)snprintf(text + len, cap - len, "defpoly %.17g %.17g %.17g 3 0 0 %d  0 1 %d  0 0 %d\n",
                                n[0], n[1], n[2], i, i, i + 1);
    }
    npsoff_diags *s = npsoff_diags_new(0);
    npsoff_diags_disable(s, NPSOFF_RULE_OPEN_GEOMETRY);
    npsoff_diags_disable(s, NPSOFF_RULE_NORMAL_MISMATCH);
    npsoff_ir *ir = NULL;
    assert_int_equal(npsoff_compile_buffer("d.off", text, len, NULL, s, &ir), NPSOFF_OK);
    char *out = write_text(ir, NULL);
    npsoff_ir *back = NULL;
    assert_int_equal(npsoff_compile_buffer("c.off", out, strlen(out), NULL, s, &back), NPSOFF_OK);
    assert_int_equal(npsoff_diags_errors(s), 0);
    expect_ir_equal("dominant", ir, back, CMP_SKIP_SOURCE);
    npsoff_ir_free(back);
    npsoff_free(out);
    npsoff_ir_free(ir);
    npsoff_diags_free(s);
    free(text);
}

/* Full-turn orientation ranges (unbounded in the IR) are written as ranges wider than a turn. */
static void test_unbounded_orientation_axis(void **state) {
    (void)state;
    const char *text = UNITS "defphysics orientation 0 1000 0 orientation_lower -10 0 -10\n"
                             "  orientation_upper 10 360 10 mass_amount 1 defend\n";
    npsoff_ir *ir = compile_clean("t.off", text, strlen(text));
    assert_true(isinf(ir->physics.orientation_upper[1]));
    assert_true(isfinite(ir->physics.orientation_upper[0]));
    npsoff_ir_free(ir);
    npsoff_free(check_round_trip("t.off", text, strlen(text)));
}

/* An IR the text form cannot say is refused, not approximated. */
static void test_unwritable_ir_refused(void **state) {
    (void)state;
    const char *text = UNITS "defmaterial paint defend setmaterial paint defbox size 1 1 1 defend\n"
                             "defforce f force_direction 1 0 0 defend\n";
    npsoff_ir *ir = compile_clean("t.off", text, strlen(text));
    char *out = (char *)1;
    size_t n = 7;
    assert_int_equal(npsoff_write_ascii(NULL, &out, &n), NPSOFF_ERR_ARGUMENT);
    assert_null(out);
    assert_int_equal(n, 0);
    assert_int_equal(npsoff_write_ascii(ir, NULL, &n), NPSOFF_ERR_ARGUMENT);

    const char *saved = ir->materials[0].name;
    static const char *const bad_names[] = {"defend", "yes", "9lives", "two words", "", "a\"b"};
    for (size_t i = 0; i < sizeof bad_names / sizeof *bad_names; i++) {
        ir->materials[0].name = bad_names[i];
        assert_int_equal(npsoff_write_ascii(ir, &out, &n), NPSOFF_ERR_INVALID);
        assert_null(out);
    }
    ir->materials[0].name = saved;

    ir->forces[0].magnitude_low = 0; /* one-sided: text has no infinity */
    assert_int_equal(npsoff_write_ascii(ir, &out, &n), NPSOFF_ERR_INVALID);
    ir->forces[0].magnitude_low = -INFINITY;
    ir->physics.location_upper[1] = 5; /* one component of a triple bounded */
    assert_int_equal(npsoff_write_ascii(ir, &out, &n), NPSOFF_ERR_INVALID);
    ir->physics.location_upper[1] = INFINITY;
    ir->forces[0].direction[2] = NAN;
    assert_int_equal(npsoff_write_ascii(ir, &out, &n), NPSOFF_ERR_INVALID);
    ir->forces[0].direction[2] = 0;
    ir->polygons[0].material = 7; /* no such material */
    assert_int_equal(npsoff_write_ascii(ir, &out, &n), NPSOFF_ERR_INVALID);
    ir->polygons[0].material = 0;
    ir->primitives[0].npolygons--; /* a polygon no block owns */
    assert_int_equal(npsoff_write_ascii(ir, &out, &n), NPSOFF_ERR_INVALID);
    ir->primitives[0].npolygons++;

    assert_int_equal(npsoff_write_ascii(ir, &out, &n), NPSOFF_OK);
    npsoff_free(out);
    npsoff_ir_free(ir);
}

/* Out of memory at every allocation the writer makes: a status, never a crash or a leak. */
static int fail_after;
static void *failing_malloc(size_t n, void *u) {
    (void)u;
    return fail_after-- > 0 ? test_malloc(n) : NULL;
}
static void *failing_realloc(void *p, size_t n, void *u) {
    (void)u;
    return fail_after-- > 0 ? test_realloc(p, n) : NULL;
}
static void failing_free(void *p, void *u) {
    (void)u;
    test_free(p);
}

static void test_out_of_memory(void **state) {
    (void)state;
    size_t len;
    char *text = tu_read_file("examples/primitives.off", &len);
    npsoff_ir *ir = compile_clean("primitives.off", text, len);
    free(text);
    char *good = write_text(ir, NULL);
    static const npsoff_allocator failing = {failing_malloc, failing_realloc, failing_free, NULL};
    for (int k = 0; k < 200; k++) {
        fail_after = k;
        npsoff_set_allocator(&failing);
        char *out = NULL;
        size_t n = 0;
        npsoff_status st = npsoff_write_ascii(ir, &out, &n);
        testutil_cmocka_alloc(NULL);
        if (st == NPSOFF_OK) {
            assert_string_equal(out, good);
            npsoff_free(out);
            break;
        }
        assert_int_equal(st, NPSOFF_ERR_NOMEM);
        assert_null(out);
    }
    npsoff_free(good);
    npsoff_ir_free(ir);
}

static int setup(void **state) { return testutil_cmocka_alloc(state); }
static int teardown(void **state) {
    npsoff_shutdown();
    return testutil_libc_alloc(state);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_small_object_exact_text),
        cmocka_unit_test(test_contact_fields_exact_text),
        cmocka_unit_test(test_deterministic),
        cmocka_unit_test(test_examples_round_trip),
        cmocka_unit_test(test_examples_si_and_computed_bits),
        cmocka_unit_test(test_random_objects_round_trip),
        cmocka_unit_test(test_state_never_has_to_go_back),
        cmocka_unit_test(test_given_and_computed_values),
        cmocka_unit_test(test_keys_and_bend_spring),
        cmocka_unit_test(test_unwritable_keys_refused),
        cmocka_unit_test(test_unit_vectors_and_awkward_numbers),
        cmocka_unit_test(test_many_normals),
        cmocka_unit_test(test_dominant_unit_vectors),
        cmocka_unit_test(test_unbounded_orientation_axis),
        cmocka_unit_test(test_unwritable_ir_refused),
        cmocka_unit_test(test_out_of_memory),
    };
    return cmocka_run_group_tests_name("ascii", tests, setup, teardown);
}

#endif /* TEST_ASCII_SHARED_ONLY */
