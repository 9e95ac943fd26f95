/* ascii.c - the canonical NPSOFF writer: an IR back as text, in SI, in one stable layout, so
 * that compiling the text gives the same IR again (every double bit for bit) and writing that
 * IR gives the same bytes.
 *
 * What "the same IR" takes, and where each part is handled:
 *   - numbers: every one in the shortest form strtod reads back exactly (npsoff_format_number,
 *     common/numfmt.c), in SI with angles in radians, so the compiler multiplies by 1.0 only;
 *   - computed values (ir->physics.computed) are left out, so they are computed again and
 *     stay marked computed; other values are written when they differ from the default;
 *   - order: definitions in IR order per kind; defpoly and defline statements in the order of
 *     their corners (that is the order their vertices entered the vertex pool), meshes and
 *     primitives in the order of their polygons; each mesh with its own vertex list in
 *     first-use order, so the pool is rebuilt in the same order;
 *   - the drawing state: set* statements only where the state changes, with statements and
 *     blocks interleaved so that no state ever has to go back to "none" (see merge_geometry);
 *   - unit vectors the compiler normalises (defpoly normals, primitive axes) are written as a
 *     vector that normalises to exactly the stored one (see unit_preimage).
 * An IR the text form cannot express (a name that is not a name, a one-sided bound, an
 * infinite value where a number must stand, polygons not grouped as the compiler groups
 * them) is refused with NPSOFF_ERR_INVALID: the writer never silently writes something else. */
#include <math.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../common/alloc.h"
#include "convert.h"
#include "lang.h"
#include "npsoff/defaults.h"
#include "npsoff/formats.h"

/* ---- the output buffer ---- */

typedef struct writer {
    char *buf;
    size_t len, cap;
    npsoff_status status; /* the first failure; NPSOFF_OK while all is well */
    bool gap;             /* a blank line is due before the next line */
    size_t next_key;      /* the first key the next keyed mapping must start at */
} writer;

static void fail(writer *w, npsoff_status st) {
    if (w->status == NPSOFF_OK) w->status = st;
}

static void put(writer *w, const char *s, size_t n) {
    if (w->status != NPSOFF_OK) return;
    if (n + 1 > w->cap - w->len) {
        size_t cap = w->cap ? w->cap : 4096;
        while (n + 1 > cap - w->len) {
            if (cap > SIZE_MAX / 2) {
                fail(w, NPSOFF_ERR_NOMEM);
                return;
            }
            cap *= 2;
        }
        char *p = common_realloc(w->buf, cap);
        if (!p) {
            fail(w, NPSOFF_ERR_NOMEM);
            return;
        }
        w->buf = p;
        w->cap = cap;
    }
    memcpy(w->buf + w->len, s, n);
    w->len += n;
    w->buf[w->len] = '\0';
}

static void puts_(writer *w, const char *s) { put(w, s, strlen(s)); }

/* The start of a line: the blank line asked for, then the indentation. */
static void line(writer *w, int indent) {
    if (w->gap && w->len > 0) put(w, "\n", 1);
    w->gap = false;
    for (int i = 0; i < indent; i++)
        put(w, "    ", 4);
}

static void end_line(writer *w) { put(w, "\n", 1); }

static void keyword(writer *w, int indent, lang_kw kw) {
    line(w, indent);
    puts_(w, lang_kw_spelling(kw));
}

/* A number, after a space unless it starts the line's text.  Text cannot say infinity or
 * NaN. */
static void num_at(writer *w, double v, bool first) {
    if (!isfinite(v)) {
        fail(w, NPSOFF_ERR_INVALID);
        return;
    }
    char buf[33];
    buf[0] = ' ';
    size_t n = npsoff_format_number(v, buf + 1);
    put(w, first ? buf + 1 : buf, first ? n : n + 1);
}

static void num(writer *w, double v) { num_at(w, v, false); }

static void count_at(writer *w, uint64_t n, bool first) {
    char buf[24];
    int k = snprintf(buf, sizeof buf, " %llu", (unsigned long long)n);
    put(w, first ? buf + 1 : buf, first ? (size_t)k - 1 : (size_t)k);
}

static void count(writer *w, uint64_t n) { count_at(w, n, false); }

/* ---- what text can say ---- */

/* A name token ([A-Za-z_][A-Za-z0-9_.-]*, at most 255 bytes) that is not reserved. */
static bool is_name(const char *s) {
    if (!s || !s[0]) return false;
    size_t n = strlen(s);
    if (n > 255) return false;
    char c = s[0];
    if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_')) return false;
    for (size_t i = 1; i < n; i++) {
        c = s[i];
        if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
              c == '.' || c == '-'))
            return false;
    }
    return lang_keyword(s, n) == KW_NONE && strcmp(s, "yes") != 0 && strcmp(s, "no") != 0;
}

static void name(writer *w, const char *s) {
    if (!is_name(s)) {
        fail(w, NPSOFF_ERR_INVALID);
        return;
    }
    put(w, " ", 1);
    puts_(w, s);
}

/* An optional name (defphysics, meshes, primitives): NULL or "" is none. */
static void optional_name(writer *w, const char *s) {
    if (s && s[0]) name(w, s);
}

/* A quoted string: no '"', no line break, at most 1022 bytes. */
static void string(writer *w, const char *s) {
    if (!s || strlen(s) > 1022 || strpbrk(s, "\"\n")) {
        fail(w, NPSOFF_ERR_INVALID);
        return;
    }
    put(w, " \"", 2);
    puts_(w, s);
    put(w, "\"", 1);
}

/* Bit for bit: -0 is not 0 (and is written "-0"). */
static bool same(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

static bool same_n(const double *a, const double *b, size_t n) {
    for (size_t i = 0; i < n; i++)
        if (!same(a[i], b[i])) return false;
    return true;
}

/* "    kw a b c": a field of n numbers. */
static void field(writer *w, lang_kw kw, const double *v, size_t n) {
    keyword(w, 1, kw);
    for (size_t i = 0; i < n; i++)
        num(w, v[i]);
    end_line(w);
}

/* The field only when it differs from its default. */
static void field_unless(writer *w, lang_kw kw, const double *v, const double *dflt, size_t n) {
    if (!same_n(v, dflt, n)) field(w, kw, v, n);
}

static void field1_unless(writer *w, lang_kw kw, double v, double dflt) { field_unless(w, kw, &v, &dflt, 1); }

static void field_yes(writer *w, lang_kw kw, bool v) {
    if (!v) return; /* every yes/no field defaults to no */
    keyword(w, 1, kw);
    puts_(w, " yes");
    end_line(w);
}

/* The enum word for value v of field (ctx, kw), from fields.def. */
static void field_word(writer *w, lang_kw ctx, lang_kw kw, unsigned v) {
    const lang_field *f = lang_field_find(ctx, kw);
    if (!f || f->nslots < 1 || f->slots[0].kind != SLOT_ENUM || v >= f->slots[0].nwords) {
        fail(w, NPSOFF_ERR_INVALID);
        return;
    }
    keyword(w, 1, kw);
    put(w, " ", 1);
    puts_(w, f->slots[0].words[v]);
    end_line(w);
}

/* A block keyword at the start of a line; definitions stand apart, after a blank line. */
static void block_open(writer *w, lang_kw kw) { keyword(w, 0, kw); }

static void block_start(writer *w, lang_kw kw) {
    w->gap = true;
    block_open(w, kw);
}

static void block_end(writer *w) {
    keyword(w, 0, KW_DEFEND);
    end_line(w);
    w->gap = true;
}

/* A triple of bounds: all unbounded (left out), or all finite. */
static void bound_field(writer *w, lang_kw kw, const double v[3], double unbounded) {
    int inf = 0;
    for (int k = 0; k < 3; k++)
        inf += same(v[k], unbounded);
    if (inf == 3) return;
    if (inf != 0) fail(w, NPSOFF_ERR_INVALID); /* one-sided per component: no text for that */
    field(w, kw, v, 3);
}

/* Orientation bounds: a component the compiler made unbounded because its range was a full
 * turn or more is written as such a range around the initial value, wide enough that no
 * rounding can make it less than a turn. */
static void orientation_bounds(writer *w, const double o[3], const double lo[3], const double hi[3]) {
    double wlo[3], whi[3];
    int free_axes = 0;
    for (int k = 0; k < 3; k++) {
        bool lo_inf = same(lo[k], -INFINITY), hi_inf = same(hi[k], INFINITY);
        if (lo_inf != hi_inf) fail(w, NPSOFF_ERR_INVALID);
        if (lo_inf && hi_inf) {
            double d = fabs(o[k]) > 8 ? fabs(o[k]) : 8;
            wlo[k] = o[k] - d;
            whi[k] = o[k] + d;
            free_axes++;
        } else {
            wlo[k] = lo[k];
            whi[k] = hi[k];
        }
    }
    if (free_axes == 3) return;
    field(w, KW_ORIENTATION_LOWER, wlo, 3);
    field(w, KW_ORIENTATION_UPPER, whi, 3);
}

/* ---- unit vectors ---- */

/* True when the compiler, reading c, would store exactly want.  This is the normalisation of
 * irb_end_polygon (a defpoly normal) and of lower_primitive (an axis), operation for
 * operation; the round-trip tests on every example keep the three in step. */
static bool normalises_to(const double c[3], const double want[3]) {
    double len = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    if (!(len > 0)) return false;
    for (int k = 0; k < 3; k++)
        if (!same(c[k] / len, want[k])) return false;
    return true;
}

/* The compiler normalises a stated unit vector, and normalising an already normalised vector
 * changes its last bit about a third of the time: writing the stored vector would not read
 * back as itself.  So look for a vector that normalises to it: for a length L, each component
 * must be one of the (at most three) doubles next to want*L that divide back to want; try
 * lengths until the computed length comes out right.  Most vectors need a few tries within
 * 1 +- 1e-6 of unit length.  A vector with one component near 1 and the others tiny
 * (-0.999971 0.0000021 0) leaves that component no choice, and its computed length is then
 * off the same way for every L near 1: after 2^16 tries the lengths spread to 1 +- 5e-5 (still
 * a unit vector to lint, whose tolerance for an axis is 1e-4; every axis has a preimage there,
 * the one its file stated), and for a defpoly normal, which may have any length, after 2^17
 * over [1, 2), where one normalised from another length (-714087 -0.696311 0.696311) is found.
 * Of a million random vectors of either kind none needed more than 2^18 tries.  A vector that
 * is not a normalised one (a quantised normal from a compact binary) has no such preimage, and
 * is written as it is. */
static void unit_preimage(const double want[3], bool any_length, double out[3]) {
    memcpy(out, want, 3 * sizeof *out);
    if (normalises_to(want, want)) return;
    double s = want[0] * want[0] + want[1] * want[1] + want[2] * want[2];
    if (!(fabs(s - 1) <= 1e-14)) return;
    for (uint32_t t = 1; t <= (1u << 18); t++) {
        /* A Weyl sequence: deterministic, so the same IR always gives the same bytes. */
        double frac = (double)t * 0.6180339887498949, u = frac - floor(frac);
        /* The first tries stay closest to 1, so the text stays closest to the vector. */
        double L = 1 + (u - 0.5) * 2e-6 * fmin(1.0, t / 4096.0);
        if (t > (1u << 17) && !any_length) break;
        if (t > (1u << 17))
            L = 1 + u;
        else if (t > (1u << 16))
            L = 1 + (u - 0.5) * 1e-4;
        double opt[3][3];
        int nopt[3];
        bool any = true;
        for (int k = 0; k < 3 && any; k++) {
            double x = want[k] * L;
            double cand[3] = {nextafter(x, -INFINITY), x, nextafter(x, INFINITY)};
            nopt[k] = 0;
            for (int j = 0; j < 3; j++)
                if (same(cand[j] / L, want[k])) opt[k][nopt[k]++] = cand[j];
            any = nopt[k] > 0;
        }
        if (!any) continue;
        for (int a = 0; a < nopt[0]; a++)
            for (int b = 0; b < nopt[1]; b++)
                for (int c = 0; c < nopt[2]; c++) {
                    double v[3] = {opt[0][a], opt[1][b], opt[2][c]};
                    if (normalises_to(v, want)) {
                        memcpy(out, v, sizeof v);
                        return;
                    }
                }
    }
}

/* ---- definitions ---- */

static void write_units(writer *w) {
    static const struct {
        lang_kw kw;
        lang_base base;
    } fields[] = {{KW_DIMENSION, BASE_LENGTH},
                  {KW_FORCE, BASE_FORCE},
                  {KW_MASS, BASE_MASS},
                  {KW_ANGLE, BASE_ANGLE},
                  {KW_TIME, BASE_TIME}};
    block_start(w, KW_DEFUNITS);
    end_line(w);
    for (size_t i = 0; i < sizeof fields / sizeof fields[0]; i++) {
        keyword(w, 1, fields[i].kw);
        put(w, " ", 1);
        puts_(w, lang_si_word(fields[i].base));
        end_line(w);
    }
    block_end(w);
}

static const double ZERO3[3] = {0, 0, 0};

static void write_physics(writer *w, const npsoff_ir *ir) {
    const npsoff_physics *p = &ir->physics;
    size_t start = w->len;
    bool gap = w->gap;
    block_start(w, KW_DEFPHYSICS);
    optional_name(w, ir->physics_name);
    end_line(w);
    size_t header_end = w->len;

    field_unless(w, KW_LOCATION, p->location, ZERO3, 3);
    bound_field(w, KW_LOCATION_LOWER, p->location_lower, -INFINITY);
    bound_field(w, KW_LOCATION_UPPER, p->location_upper, INFINITY);
    field_unless(w, KW_ORIENTATION, p->orientation, ZERO3, 3);
    orientation_bounds(w, p->orientation, p->orientation_lower, p->orientation_upper);
    field_unless(w, KW_LINEAR, p->linear, ZERO3, 3);
    bound_field(w, KW_LINEAR_LOWER, p->linear_lower, -INFINITY);
    bound_field(w, KW_LINEAR_UPPER, p->linear_upper, INFINITY);
    field_unless(w, KW_ANGULAR, p->angular, ZERO3, 3);
    bound_field(w, KW_ANGULAR_LOWER, p->angular_lower, -INFINITY);
    bound_field(w, KW_ANGULAR_UPPER, p->angular_upper, INFINITY);

    /* What was computed is left out: compiling the text computes it again, and marks it. */
    uint32_t computed = p->computed;
    if (!(computed & NPSOFF_COMPUTED_MASS)) field(w, KW_MASS_AMOUNT, &p->mass, 1);
    if (!(computed & NPSOFF_COMPUTED_CENTER_OF_MASS)) field(w, KW_MASS_CENTER, p->center_of_mass, 3);
    if (!(computed & NPSOFF_COMPUTED_DENSITY)) field(w, KW_DENSITY, &p->density, 1);
    if (!(computed & NPSOFF_COMPUTED_INERTIA)) {
        const double in[6] = {p->inertia[0][0], p->inertia[1][1], p->inertia[2][2],
                              p->inertia[0][1], p->inertia[0][2], p->inertia[1][2]};
        field(w, KW_INERTIA, in, 6);
    }
    if (!(computed & NPSOFF_COMPUTED_ELASTICITY)) field(w, KW_ELASTICITY, &p->elasticity, 1);
    if (!(computed & NPSOFF_COMPUTED_BEND_STIFFNESS)) field(w, KW_BEND_STIFFNESS, &p->bend_stiffness, 1);
    if (!(computed & NPSOFF_COMPUTED_BEND_DAMPING)) field(w, KW_BEND_DAMPING, &p->bend_damping, 1);
    if (!(computed & NPSOFF_COMPUTED_BOUNDING_SPHERE)) field(w, KW_BV_RADIUS, &p->sphere_radius, 1);
    /* The box is always computed, but each extent may be given: one that is not the box's own
     * length was given. */
    field1_unless(w, KW_BV_LATITUDE, p->bv_latitude, p->box_max[2] - p->box_min[2]);
    field1_unless(w, KW_BV_LONGITUDE, p->bv_longitude, p->box_max[0] - p->box_min[0]);
    field1_unless(w, KW_BV_VERTICAL, p->bv_vertical, p->box_max[1] - p->box_min[1]);
    if (!(computed & NPSOFF_COMPUTED_VIEWPOINT)) field(w, KW_SETVIEWPOINT, p->viewpoint, 3);
    bool typed = false;
    for (int k = 0; k < 7; k++)
        typed = typed || p->dis_entity_type[k] != 0;
    if (typed) {
        keyword(w, 1, KW_DIS_ENTITY_TYPE);
        for (int k = 0; k < 7; k++)
            count(w, p->dis_entity_type[k]);
        end_line(w);
    }
    /* Contact: the words of collision_shape are in the enum's order (lang/fields.def); a
     * computed shape (the bounding volume, the default) is left out. */
    if (!(computed & NPSOFF_COMPUTED_COLLISION_SHAPE))
        field_word(w, KW_DEFPHYSICS, KW_COLLISION_SHAPE, (unsigned)p->collision_shape);
    if (!(computed & NPSOFF_COMPUTED_FRICTION)) field(w, KW_FRICTION, &p->friction, 1);
    field_yes(w, KW_STATIC, p->is_static);

    if (w->status == NPSOFF_OK && w->len == header_end && !(ir->physics_name && ir->physics_name[0])) {
        /* Nothing to say: no block at all (an empty one would ask for a mass). */
        w->len = start;
        if (w->buf) w->buf[start] = '\0';
        w->gap = gap;
        return;
    }
    block_end(w);
}

static void write_force(writer *w, const npsoff_force *f) {
    block_start(w, KW_DEFFORCE);
    name(w, f->name);
    end_line(w);
    if (f->type != NPSOFF_NON_DEFORMING) field_word(w, KW_DEFFORCE, KW_FORCE_TYPE, (unsigned)f->type);
    field_unless(w, KW_FORCE_ORIGIN, f->origin, ZERO3, 3);
    field_unless(w, KW_FORCE_ORIGIN_LOW, f->origin_low, f->origin, 3);
    field_unless(w, KW_FORCE_ORIGIN_HIGH, f->origin_high, f->origin, 3);
    field(w, KW_FORCE_DIRECTION, f->direction, 3);
    field1_unless(w, KW_FORCE_MAGNITUDE, f->magnitude, 0);
    bool lo_inf = same(f->magnitude_low, -INFINITY), hi_inf = same(f->magnitude_high, INFINITY);
    if (lo_inf != hi_inf) fail(w, NPSOFF_ERR_INVALID);
    if (!lo_inf || !hi_inf) {
        const double mc[2] = {f->magnitude_low, f->magnitude_high};
        field(w, KW_FORCE_MAGNITUDE_CONSTRAINTS, mc, 2);
    }
    field1_unless(w, KW_FORCE_DURATION, f->duration, npsoff_default.force_duration);
    field_yes(w, KW_ASLEEP, f->asleep);
    block_end(w);
}

static void write_global(writer *w, const npsoff_global_force *g) {
    block_start(w, KW_DEFGLOBALFORCE);
    name(w, g->name);
    end_line(w);
    field_word(w, KW_DEFGLOBALFORCE, KW_FORCE_TYPE, (unsigned)g->type);
    field_unless(w, KW_FORCE_DIRECTION, g->direction, npsoff_default.global_direction, 3);
    field1_unless(w, KW_FORCE_MAGNITUDE, g->magnitude, 0);
    field1_unless(w, KW_ACCELERATION, g->acceleration, npsoff_default.gravity_acceleration);
    field1_unless(w, KW_LINEAR_DRAG, g->linear_drag, 0);
    field1_unless(w, KW_QUADRATIC_DRAG, g->quadratic_drag, 0);
    field_yes(w, KW_ASLEEP, g->asleep);
    block_end(w);
}

static void write_material(writer *w, const npsoff_material *m) {
    block_start(w, KW_DEFMATERIAL);
    name(w, m->name);
    end_line(w);
    field_unless(w, KW_EMISSION, m->emission, ZERO3, 3);
    field_unless(w, KW_AMBIENT, m->ambient, npsoff_default.material_ambient, 3);
    field_unless(w, KW_DIFFUSE, m->diffuse, npsoff_default.material_diffuse, 3);
    field_unless(w, KW_SPECULAR, m->specular, ZERO3, 3);
    field1_unless(w, KW_SHININESS, m->shininess, 0);
    field1_unless(w, KW_ALPHA, m->alpha, npsoff_default.material_alpha);
    block_end(w);
}

static void write_light(writer *w, const npsoff_light *l) {
    const npsoff_defaults *dflt = &npsoff_default;
    /* The table gives the cutoff in degrees; the compiler converts it as every angle. */
    double degrees[BASE_COUNT];
    conv_defaults(degrees);
    double no_spot = conv_apply(dflt->light_spot_cutoff, conv_dim_factor(DIM_ANGLE, degrees));
    block_start(w, KW_DEFLIGHT);
    name(w, l->name);
    end_line(w);
    field_unless(w, KW_COLOR, l->color, dflt->light_color, 3);
    field_unless(w, KW_AMBIENT, l->ambient, ZERO3, 3);
    field_unless(w, KW_POSITION, l->position, dflt->light_position, 4);
    field_unless(w, KW_SPOT_DIRECTION, l->spot_direction, dflt->light_spot_direction, 3);
    field1_unless(w, KW_SPOT_EXPONENT, l->spot_exponent, 0);
    field1_unless(w, KW_SPOT_CUTOFF, l->spot_cutoff, no_spot);
    block_end(w);
}

static void write_lmodel(writer *w, const npsoff_lmodel *m) {
    const double attenuation[2] = {npsoff_default.lmodel_attenuation, 0};
    block_start(w, KW_DEFLMODEL);
    name(w, m->name);
    end_line(w);
    field_unless(w, KW_AMBIENT, m->ambient, npsoff_default.lmodel_ambient, 3);
    field_yes(w, KW_LOCAL_VIEWER, m->local_viewer);
    field_unless(w, KW_ATTENUATION, m->attenuation, attenuation, 2);
    field1_unless(w, KW_ATTENUATION2, m->attenuation[2], 0);
    field_yes(w, KW_TWO_SIDE, m->two_side);
    block_end(w);
}

static void write_textures(writer *w, const npsoff_ir *ir) {
    if (ir->ntextures) w->gap = true;
    for (size_t i = 0; i < ir->ntextures; i++) {
        keyword(w, 0, KW_DEFTEXTURE);
        name(w, ir->textures[i].name);
        string(w, ir->textures[i].file);
        end_line(w);
    }
    if (ir->ntextures) w->gap = true;
}

static void write_control(writer *w, const npsoff_control *c) {
    block_start(w, KW_DEFCONTROL);
    name(w, c->name);
    end_line(w);
    field_unless(w, KW_TRANSLATION, c->translation, ZERO3, 3);
    field_unless(w, KW_TRANSLATION_LOWER, c->translation_lower, c->translation, 3);
    field_unless(w, KW_TRANSLATION_UPPER, c->translation_upper, c->translation, 3);
    field_unless(w, KW_ROTATION, c->rotation, ZERO3, 3);
    field_unless(w, KW_ROTATION_LOWER, c->rotation_lower, c->rotation, 3);
    field_unless(w, KW_ROTATION_UPPER, c->rotation_upper, c->rotation, 3);
    block_end(w);
}

/* A 3x3 matrix, one row a line under its keyword, unless it is zero (the default). */
static void matrix(writer *w, lang_kw kw, const double m[9]) {
    static const double zero[9] = {0};
    if (same_n(m, zero, 9)) return;
    keyword(w, 1, kw);
    end_line(w);
    for (int r = 0; r < 3; r++) {
        line(w, 2);
        for (int c = 0; c < 3; c++)
            num_at(w, m[3 * r + c], c == 0);
        end_line(w);
    }
}

/* A mapping's key poses, one a line in order: "key_rotation pitch value  ox oy oz  fx fy fz".
 * Only keys lint accepts are written (at least two, on one axis, values strictly increasing,
 * no matrices beside them), and only key arrays laid out as the compiler lays them out (each
 * keyed mapping's keys right after the previous one's; a matrix mapping has first_key 0), so
 * the text compiles to the same IR. */
static void write_keys(writer *w, const npsoff_ir *ir, const npsoff_mapping *m) {
    static const double zero[9] = {0};
    if (m->nkeys == 0) {
        if (m->key_axis != NPSOFF_KEY_NONE || m->first_key != 0) fail(w, NPSOFF_ERR_INVALID);
        return;
    }
    bool rotation = m->key_axis >= NPSOFF_KEY_ROT_ROLL && m->key_axis <= NPSOFF_KEY_ROT_PITCH;
    bool translation = m->key_axis >= NPSOFF_KEY_TRANS_X && m->key_axis <= NPSOFF_KEY_TRANS_Z;
    if ((!rotation && !translation) || m->nkeys < 2 || m->first_key != w->next_key ||
        m->first_key > ir->nkeys || m->nkeys > ir->nkeys - m->first_key ||
        !same_n(m->rot_to_force_origin, zero, 9) || !same_n(m->rot_to_force_vector, zero, 9) ||
        !same_n(m->trans_to_force_origin, zero, 9) || !same_n(m->trans_to_force_vector, zero, 9)) {
        fail(w, NPSOFF_ERR_INVALID);
        return;
    }
    lang_kw kw = rotation ? KW_KEY_ROTATION : KW_KEY_TRANSLATION;
    const lang_field *f = lang_field_find(KW_DEFMAPPING, kw);
    unsigned word = (unsigned)m->key_axis - (rotation ? NPSOFF_KEY_ROT_ROLL : NPSOFF_KEY_TRANS_X);
    if (!f || f->nslots < 1 || f->slots[0].kind != SLOT_ENUM || word >= f->slots[0].nwords) {
        fail(w, NPSOFF_ERR_INVALID);
        return;
    }
    const npsoff_mapping_key *keys = ir->keys + m->first_key;
    w->next_key += m->nkeys;
    for (uint32_t i = 0; i < m->nkeys; i++) {
        if (i > 0 && !(keys[i].value > keys[i - 1].value)) fail(w, NPSOFF_ERR_INVALID);
        keyword(w, 1, kw);
        put(w, " ", 1);
        puts_(w, f->slots[0].words[word]);
        num(w, keys[i].value);
        put(w, " ", 1); /* value, origin and vector stand apart, as in the docs */
        for (int k = 0; k < 3; k++)
            num(w, keys[i].origin[k]);
        put(w, " ", 1);
        for (int k = 0; k < 3; k++)
            num(w, keys[i].vector[k]);
        end_line(w);
    }
}

static void write_mapping(writer *w, const npsoff_ir *ir, const npsoff_mapping *m) {
    block_start(w, KW_DEFMAPPING);
    name(w, m->name);
    end_line(w);
    if (m->control >= ir->ncontrols || m->force >= ir->nforces) {
        fail(w, NPSOFF_ERR_INVALID);
        return;
    }
    keyword(w, 1, KW_OBJECT);
    name(w, ir->controls[m->control].name);
    end_line(w);
    keyword(w, 1, KW_FORCE);
    name(w, ir->forces[m->force].name);
    end_line(w);
    matrix(w, KW_ROT_TO_FORCE_ORIGIN, m->rot_to_force_origin);
    matrix(w, KW_ROT_TO_FORCE_VECTOR, m->rot_to_force_vector);
    matrix(w, KW_TRANS_TO_FORCE_ORIGIN, m->trans_to_force_origin);
    matrix(w, KW_TRANS_TO_FORCE_VECTOR, m->trans_to_force_vector);
    write_keys(w, ir, m);
    block_end(w);
}

/* ---- geometry ---- */

/* The drawing state an item of geometry needs, one component per set* statement. */
enum { ST_MATERIAL, ST_TEXTURE, ST_LIGHT, ST_LMODEL, ST_THRESHOLD, ST_COUNT };
enum { NEED_ANY, NEED_NONE, NEED_SET };

typedef struct gstate {
    uint8_t need[ST_COUNT];
    uint32_t index[4]; /* material, texture, light, lmodel (when NEED_SET) */
    double brk, bend;  /* thresholds (when NEED_SET) */
} gstate;

typedef enum item_kind { ITEM_POLY, ITEM_LINE, ITEM_MESH, ITEM_PRIMITIVE } item_kind;

typedef struct item {
    item_kind kind;
    uint32_t index; /* into polygons, lines, meshes or primitives */
    uint32_t order; /* its corner (statements) or polygon (blocks) offset */
    gstate st;
} item;

static void need_index(gstate *s, int c, uint32_t index, size_t n, writer *w) {
    if (index == NPSOFF_NONE) {
        s->need[c] = NEED_NONE;
    } else {
        if (index >= n) fail(w, NPSOFF_ERR_INVALID);
        s->need[c] = NEED_SET;
        s->index[c] = index;
    }
}

static void need_thresholds(gstate *s, double brk, double bend, writer *w) {
    bool brk_inf = same(brk, INFINITY), bend_inf = same(bend, INFINITY);
    if (brk_inf && bend_inf) {
        s->need[ST_THRESHOLD] = NEED_NONE;
        return;
    }
    if (brk_inf || bend_inf) fail(w, NPSOFF_ERR_INVALID); /* setthreshold sets both */
    s->need[ST_THRESHOLD] = NEED_SET;
    s->brk = brk;
    s->bend = bend;
}

static gstate polygon_state(const npsoff_ir *ir, const npsoff_polygon *p, writer *w) {
    gstate s;
    memset(&s, 0, sizeof s);
    need_index(&s, ST_MATERIAL, p->material, ir->nmaterials, w);
    need_index(&s, ST_TEXTURE, p->texture, ir->ntextures, w);
    need_index(&s, ST_LIGHT, p->light, ir->nlights, w);
    need_index(&s, ST_LMODEL, p->lmodel, ir->nlmodels, w);
    need_thresholds(&s, p->break_threshold, p->bend_threshold, w);
    return s;
}

/* Whether item a sets a component that b still needs to be "none": then b must come first. */
static bool spoils(const gstate *a, const gstate *b, const gstate *cur) {
    for (int c = 0; c < ST_COUNT; c++)
        if (a->need[c] == NEED_SET && b->need[c] == NEED_NONE && cur->need[c] == NEED_NONE) return true;
    return false;
}

/* Within one sequence, an item that does not care about a component must still leave it
 * "none" when a later item needs it so: nothing can unset a state. */
static void propagate_none(item *items, size_t n) {
    for (int c = 0; c < ST_COUNT; c++) {
        bool later_none = false;
        for (size_t i = n; i-- > 0;) {
            uint8_t *need = &items[i].st.need[c];
            if (*need == NEED_NONE)
                later_none = true;
            else if (*need == NEED_ANY && later_none)
                *need = NEED_NONE;
            else if (*need == NEED_SET)
                later_none = false;
        }
    }
}

typedef struct geometry_ctx {
    writer *w;
    const npsoff_ir *ir;
    gstate cur;      /* the state in force; need[c] NONE until first set */
    bool *used[4];   /* definitions some set* statement named */
    uint32_t *local; /* mesh writing: global vertex -> local index, or NONE */
    uint32_t *pool;  /* the current mesh's vertices, in first-use order */
    /* defpoly and defline corners: each vertex's " x y z", formatted once.  Neighbouring
     * polygons share their vertices (six times each, in a triangle mesh), and the shortest
     * round-trip formatting is most of the writer's time. */
    uint64_t *vtext_at; /* offset in vtext, or UINT64_MAX when not formatted yet */
    uint8_t *vtext_len;
    writer vtext;
} geometry_ctx;

static const lang_kw set_keywords[4] = {KW_SETMATERIAL, KW_SETTEXTURE, KW_SETLIGHT, KW_SETLMODEL};

static const char *definition_name(const npsoff_ir *ir, int c, uint32_t i) {
    switch (c) {
    case ST_MATERIAL: return ir->materials[i].name;
    case ST_TEXTURE: return ir->textures[i].name;
    case ST_LIGHT: return ir->lights[i].name;
    default: return ir->lmodels[i].name;
    }
}

static void set_statement(geometry_ctx *g, int c, uint32_t i) {
    keyword(g->w, 0, set_keywords[c]);
    name(g->w, definition_name(g->ir, c, i));
    end_line(g->w);
    g->used[c][i] = true;
}

/* The set* statements that bring the state in force to what the item needs. */
static void apply_state(geometry_ctx *g, const gstate *need) {
    for (int c = 0; c < ST_COUNT; c++) {
        if (need->need[c] == NEED_NONE && g->cur.need[c] != NEED_NONE) fail(g->w, NPSOFF_ERR_INVALID);
        if (need->need[c] != NEED_SET) continue;
        if (c == ST_THRESHOLD) {
            if (g->cur.need[c] == NEED_SET && same(g->cur.brk, need->brk) && same(g->cur.bend, need->bend))
                continue;
            keyword(g->w, 0, KW_SETTHRESHOLD);
            puts_(g->w, " break");
            num(g->w, need->brk);
            puts_(g->w, " bend");
            num(g->w, need->bend);
            end_line(g->w);
            g->cur.brk = need->brk;
            g->cur.bend = need->bend;
        } else {
            if (g->cur.need[c] == NEED_SET && g->cur.index[c] == need->index[c]) continue;
            set_statement(g, c, need->index[c]);
            g->cur.index[c] = need->index[c];
        }
        g->cur.need[c] = NEED_SET;
    }
}

/* Corners [first, first + n) are valid indices into the corner and vertex arrays. */
static bool corners_ok(const npsoff_ir *ir, uint32_t first, uint32_t n) {
    if (first > ir->ncorners || n > ir->ncorners - first) return false;
    for (uint32_t i = 0; i < n; i++)
        if (ir->corners[first + i] >= ir->nvertices) return false;
    return true;
}

static void vertex(writer *w, const double v[3]) {
    num(w, v[0]);
    num(w, v[1]);
    num(w, v[2]);
}

/* "x y z" on a line of its own. */
static void vertex_row(writer *w, const double v[3]) {
    line(w, 2);
    num_at(w, v[0], true);
    num(w, v[1]);
    num(w, v[2]);
    end_line(w);
}

/* The corner's vertex, " x y z", from the cache. */
static void corner(geometry_ctx *g, uint32_t corner_index) {
    uint32_t v = g->ir->corners[corner_index];
    if (g->vtext_at[v] == UINT64_MAX) {
        size_t at = g->vtext.len;
        vertex(&g->vtext, g->ir->vertices[v]);
        if (g->vtext.status != NPSOFF_OK) {
            fail(g->w, g->vtext.status);
            return;
        }
        g->vtext_at[v] = at;
        g->vtext_len[v] = (uint8_t)(g->vtext.len - at); /* three numbers of at most 32 bytes */
    }
    put(g->w, g->vtext.buf + g->vtext_at[v], g->vtext_len[v]);
}

static void write_defpoly(geometry_ctx *g, const npsoff_polygon *p) {
    writer *w = g->w;
    double n[3];
    unit_preimage(p->normal, true, n);
    keyword(w, 0, KW_DEFPOLY);
    vertex(w, n);
    count(w, p->count);
    for (uint32_t i = 0; i < p->count; i++)
        corner(g, p->first + i);
    end_line(w);
}

static void write_defline(geometry_ctx *g, const npsoff_line *l) {
    writer *w = g->w;
    keyword(w, 0, KW_DEFLINE);
    count(w, l->count);
    for (uint32_t i = 0; i < l->count; i++)
        corner(g, l->first + i);
    end_line(w);
}

/* A mesh with its own vertex list: its corners' vertices in first-use order, so compiling it
 * adds them to the pool in the order they were added before. */
static void write_mesh(geometry_ctx *g, const npsoff_mesh *m) {
    writer *w = g->w;
    const npsoff_ir *ir = g->ir;
    uint32_t npool = 0;
    for (uint32_t f = 0; f < m->npolygons; f++) {
        const npsoff_polygon *p = &ir->polygons[m->first_polygon + f];
        for (uint32_t i = 0; i < p->count; i++) {
            uint32_t v = ir->corners[p->first + i];
            if (g->local[v] == NPSOFF_NONE) {
                g->local[v] = npool;
                g->pool[npool++] = v;
            }
        }
    }
    block_open(w, KW_DEFPMESH);
    optional_name(w, m->name);
    end_line(w);
    keyword(w, 1, KW_VERTICES);
    count(w, npool);
    end_line(w);
    for (uint32_t i = 0; i < npool; i++)
        vertex_row(w, ir->vertices[g->pool[i]]);
    keyword(w, 1, KW_FACES);
    count(w, m->npolygons);
    end_line(w);
    for (uint32_t f = 0; f < m->npolygons; f++) {
        const npsoff_polygon *p = &ir->polygons[m->first_polygon + f];
        line(w, 2);
        count_at(w, p->count, true);
        put(w, " ", 1); /* "3  0 1 2": the size stands apart from the indices */
        for (uint32_t i = 0; i < p->count; i++)
            count(w, g->local[ir->corners[p->first + i]]);
        end_line(w);
    }
    block_end(w);
    for (uint32_t i = 0; i < npool; i++)
        g->local[g->pool[i]] = NPSOFF_NONE;
}

/* A primitive as its parameters (the compiler tessellates it again), with only the fields of
 * its kind: the others hold the compiler's defaults. */
static void write_primitive(geometry_ctx *g, const npsoff_primitive *p) {
    static const lang_kw kws[4] = {KW_DEFCYLINDER, KW_DEFCONE, KW_DEFSPHERE, KW_DEFBOX};
    const double quality[4] = {npsoff_default.cylinder_quality, npsoff_default.cone_quality,
                               npsoff_default.sphere_quality, npsoff_default.box_quality};
    const double *up = npsoff_default.primitive_axis;
    writer *w = g->w;
    if ((unsigned)p->type > NPSOFF_BOX) {
        fail(w, NPSOFF_ERR_INVALID);
        return;
    }
    block_open(w, kws[p->type]);
    optional_name(w, p->name);
    end_line(w);
    if (p->type == NPSOFF_BOX) {
        field(w, KW_SIZE, p->size, 3);
    } else {
        field(w, KW_RADIUS, &p->radius, 1);
        if (p->type != NPSOFF_SPHERE) field(w, KW_HEIGHT, &p->height, 1);
    }
    field_unless(w, KW_CENTER, p->center, ZERO3, 3);
    if ((p->type == NPSOFF_CYLINDER || p->type == NPSOFF_CONE) && !same_n(p->axis, up, 3)) {
        double axis[3];
        unit_preimage(p->axis, false, axis);
        field(w, KW_AXIS, axis, 3);
    }
    if (p->type == NPSOFF_BOX) field_unless(w, KW_ORIENTATION, p->orientation, ZERO3, 3);
    if (p->quality != quality[p->type]) {
        keyword(w, 1, KW_QUALITY);
        count(w, p->quality);
        end_line(w);
    }
    block_end(w);
}

/* A block stands apart from what is around it, together with the set* statements it needs;
 * defpoly and defline statements follow one another line by line. */
static void write_item(geometry_ctx *g, const item *it) {
    const npsoff_ir *ir = g->ir;
    if (it->kind == ITEM_MESH || it->kind == ITEM_PRIMITIVE) g->w->gap = true;
    apply_state(g, &it->st);
    switch (it->kind) {
    case ITEM_POLY: write_defpoly(g, &ir->polygons[it->index]); break;
    case ITEM_LINE: write_defline(g, &ir->lines[it->index]); break;
    case ITEM_MESH: write_mesh(g, &ir->meshes[it->index]); break;
    case ITEM_PRIMITIVE: write_primitive(g, &ir->primitives[it->index]); break;
    }
}

/* The two sequences of geometry the compiler keeps apart.  Statements (defpoly, defline) are
 * streamed into the IR as they are parsed; blocks (meshes, primitives) are added after the
 * whole file is read.  So in the IR every defpoly polygon comes before every block's, and the
 * text may interleave the two sequences freely.  That freedom is needed: the state can only
 * ever go from "none" to set, never back, yet a block drawn before any setmaterial still
 * comes after the materialled defpoly polygons in the IR.  Merge the two so that an item
 * needing a component "none" always comes before one that sets it. */
static void merge_geometry(geometry_ctx *g, item *stmts, size_t nstmts, item *blocks, size_t nblocks) {
    propagate_none(stmts, nstmts);
    propagate_none(blocks, nblocks);
    size_t i = 0, j = 0;
    while ((i < nstmts || j < nblocks) && g->w->status == NPSOFF_OK) {
        bool take_block;
        if (i == nstmts)
            take_block = true;
        else if (j == nblocks)
            take_block = false;
        else {
            bool stmt_spoils = spoils(&stmts[i].st, &blocks[j].st, &g->cur);
            bool block_spoils = spoils(&blocks[j].st, &stmts[i].st, &g->cur);
            if (stmt_spoils && block_spoils) fail(g->w, NPSOFF_ERR_INVALID); /* no file gives this */
            take_block = stmt_spoils;
        }
        write_item(g, take_block ? &blocks[j++] : &stmts[i++]);
    }
}

static int compare_items(const void *a, const void *b) {
    const item *x = a, *y = b;
    if (x->order != y->order) return x->order < y->order ? -1 : 1;
    if (x->kind != y->kind) return x->kind < y->kind ? -1 : 1;
    return x->index < y->index ? -1 : x->index > y->index;
}

/* The working memory of the geometry: the statements and blocks, which definitions are used,
 * and (for meshes) the vertex maps and (for statements) the vertex texts.  False when memory
 * runs out. */
static bool geometry_init(geometry_ctx *g, writer *w, const npsoff_ir *ir, const size_t ndefs[4],
                          size_t nstmts, size_t nblocks, item **stmts, item **blocks) {
    memset(g, 0, sizeof *g);
    g->w = w;
    g->ir = ir;
    for (int c = 0; c < ST_COUNT; c++)
        g->cur.need[c] = NEED_NONE;
    *stmts = common_calloc(nstmts + 1, sizeof **stmts), *blocks = common_calloc(nblocks + 1, sizeof **blocks);
    bool ok = *stmts && *blocks;
    for (int c = 0; c < 4 && ok; c++)
        ok = (g->used[c] = common_calloc(ndefs[c] + 1, sizeof(bool))) != NULL;
    if (ok && ir->nmeshes) {
        ok = (g->local = common_calloc(ir->nvertices + 1, sizeof *g->local)) != NULL &&
             (g->pool = common_calloc(ir->nvertices + 1, sizeof *g->pool)) != NULL;
        for (size_t v = 0; ok && v < ir->nvertices; v++)
            g->local[v] = NPSOFF_NONE;
    }
    if (ok && nstmts) {
        ok = (g->vtext_at = common_calloc(ir->nvertices + 1, sizeof *g->vtext_at)) != NULL &&
             (g->vtext_len = common_calloc(ir->nvertices + 1, sizeof *g->vtext_len)) != NULL;
        for (size_t v = 0; ok && v < ir->nvertices; v++)
            g->vtext_at[v] = UINT64_MAX;
    }
    return ok;
}

static void geometry_release(geometry_ctx *g, item *stmts, item *blocks) {
    common_free(stmts);
    common_free(blocks);
    for (int c = 0; c < 4; c++)
        common_free(g->used[c]);
    common_free(g->local);
    common_free(g->pool);
    common_free(g->vtext_at);
    common_free(g->vtext_len);
    common_free(g->vtext.buf);
}

/* Statements: defpoly polygons and lines, in the order of their corners. */
static void collect_statements(writer *w, const npsoff_ir *ir, size_t ndefpoly, item *stmts) {
    for (size_t i = 0; i < ndefpoly; i++) {
        const npsoff_polygon *p = &ir->polygons[i];
        if (!corners_ok(ir, p->first, p->count)) fail(w, NPSOFF_ERR_INVALID);
        stmts[i] = (item){ITEM_POLY, (uint32_t)i, p->first, polygon_state(ir, p, w)};
    }
    for (size_t i = 0; i < ir->nlines; i++) {
        const npsoff_line *l = &ir->lines[i];
        if (!corners_ok(ir, l->first, l->count)) fail(w, NPSOFF_ERR_INVALID);
        item *it = &stmts[ndefpoly + i];
        *it = (item){ITEM_LINE, (uint32_t)i, l->first, {{0}, {0}, 0, 0}};
        need_index(&it->st, ST_MATERIAL, l->material, ir->nmaterials, w);
    }
}

/* Blocks: meshes and primitives, in the order of their polygons, which must follow the
 * defpoly polygons without gap or overlap (check_block_order). */
static void collect_blocks(writer *w, const npsoff_ir *ir, item *blocks) {
    for (size_t i = 0; i < ir->nmeshes; i++) {
        const npsoff_mesh *m = &ir->meshes[i];
        blocks[i] = (item){ITEM_MESH, (uint32_t)i, m->first_polygon, {{0}, {0}, 0, 0}};
        if (m->first_polygon > ir->npolygons || m->npolygons > ir->npolygons - m->first_polygon) {
            fail(w, NPSOFF_ERR_INVALID);
            continue;
        }
        for (uint32_t k = 0; k < m->npolygons; k++) {
            const npsoff_polygon *p = &ir->polygons[m->first_polygon + k];
            if (p->source != NPSOFF_FROM_MESH || p->group != i || !corners_ok(ir, p->first, p->count))
                fail(w, NPSOFF_ERR_INVALID);
        }
        if (m->npolygons) blocks[i].st = polygon_state(ir, &ir->polygons[m->first_polygon], w);
    }
    for (size_t i = 0; i < ir->nprimitives; i++) {
        const npsoff_primitive *p = &ir->primitives[i];
        item *it = &blocks[ir->nmeshes + i];
        *it = (item){ITEM_PRIMITIVE, (uint32_t)i, p->first_polygon, {{0}, {0}, 0, 0}};
        if (p->first_polygon > ir->npolygons || p->npolygons > ir->npolygons - p->first_polygon) {
            fail(w, NPSOFF_ERR_INVALID);
            continue;
        }
        for (uint32_t k = 0; k < p->npolygons; k++) {
            const npsoff_polygon *q = &ir->polygons[p->first_polygon + k];
            if (q->source != NPSOFF_FROM_PRIMITIVE || q->group != i) fail(w, NPSOFF_ERR_INVALID);
        }
        if (p->npolygons) {
            it->st = polygon_state(ir, &ir->polygons[p->first_polygon], w);
        } else {
            need_index(&it->st, ST_MATERIAL, p->material, ir->nmaterials, w);
            need_index(&it->st, ST_TEXTURE, p->texture, ir->ntextures, w);
            need_thresholds(&it->st, p->break_threshold, p->bend_threshold, w);
        }
    }
}

/* The blocks, sorted, cover the polygons after the defpoly ones exactly, one after another. */
static void check_block_order(writer *w, const npsoff_ir *ir, size_t ndefpoly, const item *blocks,
                              size_t nblocks) {
    size_t next = ndefpoly;
    for (size_t i = 0; i < nblocks; i++) {
        uint32_t first, n;
        if (blocks[i].kind == ITEM_MESH) {
            first = ir->meshes[blocks[i].index].first_polygon;
            n = ir->meshes[blocks[i].index].npolygons;
        } else {
            first = ir->primitives[blocks[i].index].first_polygon;
            n = ir->primitives[blocks[i].index].npolygons;
        }
        if (first != next) fail(w, NPSOFF_ERR_INVALID);
        next += n;
    }
    if (next != ir->npolygons) fail(w, NPSOFF_ERR_INVALID);
}

/* Collects the geometry, checks it has the shape the compiler gives it, and writes it. */
static void write_geometry(writer *w, const npsoff_ir *ir) {
    size_t ndefpoly = 0;
    while (ndefpoly < ir->npolygons && ir->polygons[ndefpoly].source == NPSOFF_FROM_DEFPOLY)
        ndefpoly++;
    size_t nstmts = ndefpoly + ir->nlines, nblocks = ir->nmeshes + ir->nprimitives;
    const size_t ndefs[4] = {ir->nmaterials, ir->ntextures, ir->nlights, ir->nlmodels};
    geometry_ctx g;
    item *stmts, *blocks;
    bool ok = geometry_init(&g, w, ir, ndefs, nstmts, nblocks, &stmts, &blocks);
    if (!ok) fail(w, NPSOFF_ERR_NOMEM);
    if (ok) {
        collect_statements(w, ir, ndefpoly, stmts);
        collect_blocks(w, ir, blocks);
        qsort(stmts, nstmts, sizeof *stmts, compare_items);
        qsort(blocks, nblocks, sizeof *blocks, compare_items);
        check_block_order(w, ir, ndefpoly, blocks, nblocks);
    }
    if (w->status == NPSOFF_OK) {
        w->gap = true;
        merge_geometry(&g, stmts, nstmts, blocks, nblocks);
        /* A definition every piece of geometry has stopped using was still named by the file
         * it came from; naming it once more at the end changes nothing and keeps it "used". */
        for (int c = 0; c < 4; c++)
            for (uint32_t i = 0; i < ndefs[c]; i++)
                if (!g.used[c][i]) set_statement(&g, c, i);
    }
    geometry_release(&g, stmts, blocks);
}

/* ---- the whole file ---- */

npsoff_status npsoff_write_ascii(const npsoff_ir *ir, char **text, size_t *size) {
    if (text) *text = NULL;
    if (size) *size = 0;
    if (!ir || !text || !size) return NPSOFF_ERR_ARGUMENT;
    writer w;
    memset(&w, 0, sizeof w);
    puts_(&w, "/* written by offc " NPSOFF_VERSION_STRING
              ": canonical NPSOFF in SI units; values offc computes are left out */\n");
    write_units(&w);
    write_physics(&w, ir);
    for (size_t i = 0; i < ir->nforces; i++)
        write_force(&w, &ir->forces[i]);
    for (size_t i = 0; i < ir->nglobal_forces; i++)
        write_global(&w, &ir->global_forces[i]);
    for (size_t i = 0; i < ir->nmaterials; i++)
        write_material(&w, &ir->materials[i]);
    for (size_t i = 0; i < ir->nlights; i++)
        write_light(&w, &ir->lights[i]);
    for (size_t i = 0; i < ir->nlmodels; i++)
        write_lmodel(&w, &ir->lmodels[i]);
    write_textures(&w, ir);
    for (size_t i = 0; i < ir->ncontrols; i++)
        write_control(&w, &ir->controls[i]);
    for (size_t i = 0; i < ir->nmappings; i++)
        write_mapping(&w, ir, &ir->mappings[i]);
    if (w.next_key != ir->nkeys) fail(&w, NPSOFF_ERR_INVALID); /* keys no mapping owns */
    write_geometry(&w, ir);
    if (w.status != NPSOFF_OK) {
        common_free(w.buf);
        return w.status;
    }
    *text = w.buf;
    *size = w.len;
    return NPSOFF_OK;
}
