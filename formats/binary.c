/* binary.c - the .offb writer, format version 2 (formats/offb.md): interns the strings, plans
 * the geometry (runs of polygons that share a corner count, attributes or a line step; which
 * normals differ from the one the format computes, and how each of those is stored), lays the
 * sections out on 64-byte boundaries, writes every field in little-endian order, then the
 * CRCs.  It refuses an IR that the loader would reject, so every file it writes loads.  What
 * it writes is the canonical encoding of the IR: the same IR always gives the same bytes. */
#include <float.h>
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#include "../common/alloc.h"
#include "../common/crc32.h"
#include "../common/normal.h"
#include "npsoff/defaults.h"
#include "npsoff/formats.h"
#include "npsoff/ir.h"
#include "npsoff/offb.h"

/* ---- the string table ---- */

/* Distinct strings stored once, in order of first use; found again through an
 * open-addressing hash of their offsets (offset 0 is the absent string, never hashed). */
typedef struct strtab {
    char *buf;
    size_t len, cap;
    uint32_t *slots; /* string offsets; 0 = empty slot */
    size_t mask;     /* slot count - 1 (a power of two) */
    bool nomem, limit;
} strtab;

static uint64_t str_hash(const char *s, size_t n) {
    uint64_t h = 1469598103934665603ull; /* FNV-1a */
    for (size_t i = 0; i < n; i++)
        h = (h ^ (unsigned char)s[i]) * 1099511628211ull;
    return h;
}

static bool strtab_init(strtab *t, size_t nstrings) {
    memset(t, 0, sizeof *t);
    size_t nslots = 16;
    while (nslots < 2 * nstrings) {
        if (nslots > SIZE_MAX / 4) return false;
        nslots *= 2;
    }
    t->slots = common_calloc(nslots, sizeof *t->slots);
    t->buf = common_malloc(256);
    if (!t->slots || !t->buf) {
        common_free(t->slots);
        common_free(t->buf);
        t->slots = NULL;
        t->buf = NULL;
        return false;
    }
    t->mask = nslots - 1;
    t->cap = 256;
    t->buf[0] = '\0'; /* reference 0: the absent string */
    t->len = 1;
    return true;
}

static void strtab_release(strtab *t) {
    common_free(t->slots);
    common_free(t->buf);
}

/* The reference of s, adding it when `add` and it is new; 0 for NULL (and on failure, with
 * nomem or limit set).  References are u32, so the table may not pass 4 GiB. */
static uint32_t strtab_ref(strtab *t, const char *s, bool add) {
    if (!s) return 0;
    size_t n = strlen(s);
    size_t i = (size_t)str_hash(s, n) & t->mask;
    for (;; i = (i + 1) & t->mask) {
        uint32_t off = t->slots[i];
        if (off == 0) break;
        if (strncmp(t->buf + off, s, n + 1) == 0) return off;
    }
    if (!add) return 0;
    if (n >= UINT32_MAX - t->len) {
        t->limit = true;
        return 0;
    }
    size_t need = t->len + n + 1;
    if (need > t->cap) {
        size_t cap = t->cap;
        while (cap < need)
            cap = cap > SIZE_MAX / 2 ? need : cap * 2;
        char *p = common_realloc(t->buf, cap);
        if (!p) {
            t->nomem = true;
            return 0;
        }
        t->buf = p;
        t->cap = cap;
    }
    uint32_t off = (uint32_t)t->len;
    memcpy(t->buf + off, s, n + 1);
    t->len = need;
    t->slots[i] = off;
    return off;
}

/* ---- the writer ---- */

/* How a polygon's normal is stored (formats/offb.md, section 8). */
enum { NORMAL_COMPUTED = 0, NORMAL_EXACT = 1, NORMAL_PACKED = 2 };

typedef struct writer {
    const npsoff_ir *ir;
    bool compact;
    strtab st;
    bool invalid; /* the IR holds something the format forbids */
    bool limit;   /* or something it cannot hold (compact: beyond binary32) */
    bool nomem;
    double max_error, max_normal_error;
    /* The geometry plan: run counts, and each polygon's normal storage. */
    uint8_t *normal_kind;  /* NORMAL_*, one per polygon */
    float (*quantised)[3]; /* compact: the vertices as the file will hold them */
    size_t ncorner_runs, nattribute_runs, nline_runs, nnormal_runs, nexact, npacked;
    bool corner_offsets; /* corner_offsets rather than corner_runs */
} writer;

static unsigned char *put_u16(unsigned char *p, uint16_t v) {
    p[0] = (unsigned char)(v & 0xFF);
    p[1] = (unsigned char)(v >> 8);
    return p + 2;
}

static unsigned char *put_u32(unsigned char *p, uint32_t v) {
    for (int k = 0; k < 4; k++)
        p[k] = (unsigned char)((v >> (8 * k)) & 0xFF);
    return p + 4;
}

static unsigned char *put_u64(unsigned char *p, uint64_t v) {
    for (int k = 0; k < 8; k++)
        p[k] = (unsigned char)((v >> (8 * k)) & 0xFF);
    return p + 8;
}

/* Doubles go out as their bit patterns, so -0 and infinities survive exactly.  NaN never
 * does, nor infinity where the format wants a finite value (inf_ok false). */
static unsigned char *put_f64(writer *w, unsigned char *p, double x, bool inf_ok) {
    if (isnan(x) || (!inf_ok && isinf(x))) w->invalid = true;
    uint64_t bits;
    memcpy(&bits, &x, sizeof bits);
    return put_u64(p, bits);
}

static unsigned char *put_f64s(writer *w, unsigned char *p, const double *x, int n, bool inf_ok) {
    for (int i = 0; i < n; i++)
        p = put_f64(w, p, x[i], inf_ok);
    return p;
}

/* A name the IR must have (the loader refuses reference 0 there). */
static unsigned char *put_str(writer *w, unsigned char *p, const char *s) {
    if (!s) w->invalid = true;
    return put_u32(p, strtab_ref(&w->st, s, false));
}

/* A string that may be absent: a mesh's or primitive's name, the physics name, the path. */
static unsigned char *put_opt_str(writer *w, unsigned char *p, const char *s) {
    return put_u32(p, strtab_ref(&w->st, s, false));
}

/* An index below n, or NONE where none_ok. */
static unsigned char *put_index(writer *w, unsigned char *p, uint32_t v, size_t n, bool none_ok) {
    if (!(v < n || (none_ok && v == NPSOFF_NONE))) w->invalid = true;
    return put_u32(p, v);
}

/* A corner range [first, first + count) within n. */
static void check_range(writer *w, uint32_t first, uint32_t count, size_t n) {
    if ((uint64_t)first + count > n) w->invalid = true;
}

/* A unit word, from its fixed array: "" is reference 0. */
static uint32_t unit_ref(writer *w, const char word[64], bool add) {
    size_t n = strnlen(word, 64);
    if (n > NPSOFF_OFFB_UNIT_WORD_MAX) {
        w->invalid = true;
        return 0;
    }
    return n ? strtab_ref(&w->st, word, add) : 0;
}

/* Every string, in the order the sections use them (formats/offb.md 7.1). */
static void intern_all(writer *w) {
    const bool add = true;
    const npsoff_ir *ir = w->ir;
    strtab *t = &w->st;
    unit_ref(w, ir->units.length, add);
    unit_ref(w, ir->units.force, add);
    unit_ref(w, ir->units.mass, add);
    unit_ref(w, ir->units.angle, add);
    unit_ref(w, ir->units.time, add);
    strtab_ref(t, ir->physics_name, add);
    strtab_ref(t, ir->path, add);
    for (size_t i = 0; i < ir->nforces; i++)
        strtab_ref(t, ir->forces[i].name, add);
    for (size_t i = 0; i < ir->nglobal_forces; i++)
        strtab_ref(t, ir->global_forces[i].name, add);
    for (size_t i = 0; i < ir->nmaterials; i++)
        strtab_ref(t, ir->materials[i].name, add);
    for (size_t i = 0; i < ir->nlights; i++)
        strtab_ref(t, ir->lights[i].name, add);
    for (size_t i = 0; i < ir->nlmodels; i++)
        strtab_ref(t, ir->lmodels[i].name, add);
    for (size_t i = 0; i < ir->ntextures; i++) {
        strtab_ref(t, ir->textures[i].name, add);
        strtab_ref(t, ir->textures[i].file, add);
    }
    for (size_t i = 0; i < ir->ncontrols; i++)
        strtab_ref(t, ir->controls[i].name, add);
    for (size_t i = 0; i < ir->nmappings; i++)
        strtab_ref(t, ir->mappings[i].name, add);
    for (size_t i = 0; i < ir->nmeshes; i++)
        strtab_ref(t, ir->meshes[i].name, add);
    for (size_t i = 0; i < ir->nprimitives; i++)
        strtab_ref(t, ir->primitives[i].name, add);
}

/* ---- sections ---- */

static void write_strings(writer *w, unsigned char *p) { memcpy(p, w->st.buf, w->st.len); }

static void write_units(writer *w, unsigned char *p) {
    const npsoff_units *u = &w->ir->units;
    p = put_u32(p, unit_ref(w, u->length, false));
    p = put_u32(p, unit_ref(w, u->force, false));
    p = put_u32(p, unit_ref(w, u->mass, false));
    p = put_u32(p, unit_ref(w, u->angle, false));
    p = put_u32(p, unit_ref(w, u->time, false));
    p = put_u32(p, u->declared ? NPSOFF_OFFB_UNITS_DECLARED : 0);
    p = put_f64(w, p, u->length_to_si, false);
    p = put_f64(w, p, u->force_to_si, false);
    p = put_f64(w, p, u->mass_to_si, false);
    p = put_f64(w, p, u->angle_to_si, false);
    put_f64(w, p, u->time_to_si, false);
}

static void write_physics(writer *w, unsigned char *p) {
    const npsoff_ir *ir = w->ir;
    const npsoff_physics *ph = &ir->physics;
    /* The contact bits travel in the contact section (7.17), not in this record. */
    if (ph->computed &
        ~(NPSOFF_OFFB_COMPUTED_KNOWN | NPSOFF_COMPUTED_FRICTION | NPSOFF_COMPUTED_COLLISION_SHAPE))
        w->invalid = true;
    p = put_opt_str(w, p, ir->physics_name);
    p = put_opt_str(w, p, ir->path);
    p = put_u32(p, ph->computed & NPSOFF_OFFB_COMPUTED_KNOWN);
    p = put_u32(p, ph->closed ? NPSOFF_OFFB_PHYSICS_CLOSED : 0);
    p = put_f64s(w, p, ph->location, 3, false);
    p = put_f64s(w, p, ph->location_lower, 3, true);
    p = put_f64s(w, p, ph->location_upper, 3, true);
    p = put_f64s(w, p, ph->orientation, 3, false);
    p = put_f64s(w, p, ph->orientation_lower, 3, true);
    p = put_f64s(w, p, ph->orientation_upper, 3, true);
    p = put_f64s(w, p, ph->linear, 3, false);
    p = put_f64s(w, p, ph->linear_lower, 3, true);
    p = put_f64s(w, p, ph->linear_upper, 3, true);
    p = put_f64s(w, p, ph->angular, 3, false);
    p = put_f64s(w, p, ph->angular_lower, 3, true);
    p = put_f64s(w, p, ph->angular_upper, 3, true);
    p = put_f64(w, p, ph->mass, false);
    p = put_f64(w, p, ph->density, false);
    p = put_f64s(w, p, ph->center_of_mass, 3, false);
    p = put_f64s(w, p, &ph->inertia[0][0], 9, false);
    p = put_f64(w, p, ph->elasticity, false);
    p = put_f64(w, p, ph->volume, false);
    p = put_f64(w, p, ph->surface_area, false);
    p = put_f64s(w, p, ph->sphere_center, 3, false);
    p = put_f64(w, p, ph->sphere_radius, false);
    p = put_f64s(w, p, ph->box_min, 3, false);
    p = put_f64s(w, p, ph->box_max, 3, false);
    p = put_f64(w, p, ph->bv_longitude, false);
    p = put_f64(w, p, ph->bv_vertical, false);
    p = put_f64(w, p, ph->bv_latitude, false);
    p = put_f64s(w, p, ph->viewpoint, 3, false);
    p = put_f64(w, p, ph->bend_stiffness, false);
    put_f64(w, p, ph->bend_damping, false);
}

static void write_forces(writer *w, unsigned char *p) {
    for (size_t i = 0; i < w->ir->nforces; i++) {
        const npsoff_force *f = &w->ir->forces[i];
        unsigned char *q = p + i * NPSOFF_OFFB_SIZE_FORCES;
        if ((unsigned)f->type > NPSOFF_DEFORMING) w->invalid = true;
        q = put_str(w, q, f->name);
        q = put_u32(q, (uint32_t)f->type);
        q = put_u32(q, f->asleep ? NPSOFF_OFFB_FORCE_ASLEEP : 0);
        q = put_u32(q, 0);
        q = put_f64s(w, q, f->origin, 3, false);
        q = put_f64s(w, q, f->origin_low, 3, true);
        q = put_f64s(w, q, f->origin_high, 3, true);
        q = put_f64s(w, q, f->direction, 3, false);
        q = put_f64(w, q, f->magnitude, false);
        q = put_f64(w, q, f->magnitude_low, true);
        q = put_f64(w, q, f->magnitude_high, true);
        put_f64(w, q, f->duration, false);
    }
}

static void write_global_forces(writer *w, unsigned char *p) {
    for (size_t i = 0; i < w->ir->nglobal_forces; i++) {
        const npsoff_global_force *g = &w->ir->global_forces[i];
        unsigned char *q = p + i * NPSOFF_OFFB_SIZE_GLOBAL_FORCES;
        if ((unsigned)g->type > NPSOFF_DRAG) w->invalid = true;
        q = put_str(w, q, g->name);
        q = put_u32(q, (uint32_t)g->type);
        q = put_u32(q, g->asleep ? NPSOFF_OFFB_FORCE_ASLEEP : 0);
        q = put_u32(q, 0);
        q = put_f64s(w, q, g->direction, 3, false);
        q = put_f64(w, q, g->magnitude, false);
        q = put_f64(w, q, g->acceleration, false);
        q = put_f64(w, q, g->linear_drag, false);
        put_f64(w, q, g->quadratic_drag, false);
    }
}

static void write_materials(writer *w, unsigned char *p) {
    for (size_t i = 0; i < w->ir->nmaterials; i++) {
        const npsoff_material *m = &w->ir->materials[i];
        unsigned char *q = p + i * NPSOFF_OFFB_SIZE_MATERIALS;
        q = put_str(w, q, m->name);
        q = put_u32(q, 0);
        q = put_f64s(w, q, m->emission, 3, false);
        q = put_f64s(w, q, m->ambient, 3, false);
        q = put_f64s(w, q, m->diffuse, 3, false);
        q = put_f64s(w, q, m->specular, 3, false);
        q = put_f64(w, q, m->shininess, false);
        put_f64(w, q, m->alpha, false);
    }
}

static void write_lights(writer *w, unsigned char *p) {
    for (size_t i = 0; i < w->ir->nlights; i++) {
        const npsoff_light *g = &w->ir->lights[i];
        unsigned char *q = p + i * NPSOFF_OFFB_SIZE_LIGHTS;
        q = put_str(w, q, g->name);
        q = put_u32(q, 0);
        q = put_f64s(w, q, g->color, 3, false);
        q = put_f64s(w, q, g->ambient, 3, false);
        q = put_f64s(w, q, g->position, 4, false);
        q = put_f64s(w, q, g->spot_direction, 3, false);
        q = put_f64(w, q, g->spot_exponent, false);
        put_f64(w, q, g->spot_cutoff, false);
    }
}

static void write_lmodels(writer *w, unsigned char *p) {
    for (size_t i = 0; i < w->ir->nlmodels; i++) {
        const npsoff_lmodel *m = &w->ir->lmodels[i];
        unsigned char *q = p + i * NPSOFF_OFFB_SIZE_LMODELS;
        q = put_str(w, q, m->name);
        q = put_u32(q, (m->local_viewer ? NPSOFF_OFFB_LMODEL_LOCAL_VIEWER : 0u) |
                           (m->two_side ? NPSOFF_OFFB_LMODEL_TWO_SIDE : 0u));
        q = put_f64s(w, q, m->ambient, 3, false);
        put_f64s(w, q, m->attenuation, 3, false);
    }
}

static void write_textures(writer *w, unsigned char *p) {
    for (size_t i = 0; i < w->ir->ntextures; i++) {
        unsigned char *q = p + i * NPSOFF_OFFB_SIZE_TEXTURES;
        q = put_str(w, q, w->ir->textures[i].name);
        put_str(w, q, w->ir->textures[i].file);
    }
}

static void write_controls(writer *w, unsigned char *p) {
    for (size_t i = 0; i < w->ir->ncontrols; i++) {
        const npsoff_control *c = &w->ir->controls[i];
        unsigned char *q = p + i * NPSOFF_OFFB_SIZE_CONTROLS;
        q = put_str(w, q, c->name);
        q = put_u32(q, 0);
        q = put_f64s(w, q, c->translation, 3, false);
        q = put_f64s(w, q, c->translation_lower, 3, true);
        q = put_f64s(w, q, c->translation_upper, 3, true);
        q = put_f64s(w, q, c->rotation, 3, false);
        q = put_f64s(w, q, c->rotation_lower, 3, true);
        put_f64s(w, q, c->rotation_upper, 3, true);
    }
}

/* ---- mappings and their keys ---- */

/* A keyed mapping's keys: in range, at least two, values strictly increasing; a matrix mapping
 * has none (formats/offb.md 7.11; the loader checks the same). */
static void check_keys(writer *w, const npsoff_mapping *m) {
    const npsoff_ir *ir = w->ir;
    if ((unsigned)m->key_axis > NPSOFF_OFFB_KEY_AXIS_LAST ||
        (m->key_axis == NPSOFF_KEY_NONE) != (m->nkeys == 0) || m->nkeys == 1 ||
        (uint64_t)m->first_key + m->nkeys > ir->nkeys) {
        w->invalid = true;
        return;
    }
    for (uint32_t k = 1; k < m->nkeys; k++)
        if (!(ir->keys[m->first_key + k].value > ir->keys[m->first_key + k - 1].value)) w->invalid = true;
}

static void write_mappings(writer *w, unsigned char *p) {
    const npsoff_ir *ir = w->ir;
    for (size_t i = 0; i < ir->nmappings; i++) {
        const npsoff_mapping *m = &ir->mappings[i];
        unsigned char *q = p + i * NPSOFF_OFFB_SIZE_MAPPINGS;
        check_keys(w, m);
        q = put_str(w, q, m->name);
        q = put_index(w, q, m->control, ir->ncontrols, false);
        q = put_index(w, q, m->force, ir->nforces, false);
        q = put_u32(q, (uint32_t)m->key_axis);
        q = put_f64s(w, q, m->rot_to_force_origin, 9, false);
        q = put_f64s(w, q, m->rot_to_force_vector, 9, false);
        q = put_f64s(w, q, m->trans_to_force_origin, 9, false);
        q = put_f64s(w, q, m->trans_to_force_vector, 9, false);
        q = put_u32(q, m->first_key);
        put_u32(q, m->nkeys);
    }
}

static void write_mapping_keys(writer *w, unsigned char *p) {
    const npsoff_ir *ir = w->ir;
    for (size_t i = 0; i < ir->nkeys; i++) {
        const npsoff_mapping_key *k = &ir->keys[i];
        unsigned char *q = p + i * NPSOFF_OFFB_SIZE_MAPPING_KEYS;
        q = put_f64(w, q, k->value, false);
        q = put_f64s(w, q, k->origin, 3, false);
        put_f64s(w, q, k->vector, 3, false);
    }
}

/* ---- vertices and corners ---- */

static void write_vertices(writer *w, unsigned char *p) {
    const npsoff_ir *ir = w->ir;
    for (size_t i = 0; i < ir->nvertices; i++)
        for (int k = 0; k < 3; k++) {
            if (!w->compact) {
                p = put_f64(w, p, ir->vertices[i][k], false);
                continue;
            }
            uint32_t bits;
            memcpy(&bits, &w->quantised[i][k], sizeof bits);
            p = put_u32(p, bits);
        }
}

static void write_corners(writer *w, unsigned char *p) {
    const npsoff_ir *ir = w->ir;
    for (size_t i = 0; i < ir->ncorners; i++)
        p = put_u32(p, ir->corners[i]);
}

/* ---- compact normals: octahedral, snorm16 (formats/offb.md section 9) ---- */

static double sign_nz(double t) { return t >= 0 ? 1.0 : -1.0; }

/* The angle between two vectors, accurate for small angles too (atan2 of |a x b| and a.b). */
static double angle_between(const double a[3], const double b[3]) {
    double c[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    return atan2(sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]), a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
}

static bool is_zero3(const double v[3]) { return v[0] == 0 && v[1] == 0 && v[2] == 0; }

/* How far a normal moved: 0 between two zero normals, a half turn between a zero one and
 * another (no direction is near none). */
static double normal_error(const double a[3], const double b[3]) {
    if (is_zero3(a) || is_zero3(b)) return is_zero3(a) && is_zero3(b) ? 0.0 : acos(-1.0);
    return angle_between(a, b);
}

static int clamp_q(double t) {
    if (t < -NPSOFF_OFFB_OCT_SCALE) return -NPSOFF_OFFB_OCT_SCALE;
    if (t > NPSOFF_OFFB_OCT_SCALE) return NPSOFF_OFFB_OCT_SCALE;
    return (int)t;
}

/* Encodes n as the nearest of the four roundings around its octahedral projection. */
static void oct_encode(writer *w, const double n[3], int16_t q[2]) {
    double l1 = fabs(n[0]) + fabs(n[1]) + fabs(n[2]);
    if (!(l1 > 0) || !isfinite(l1)) {
        if (!(l1 == 0)) w->invalid = true; /* NaN or infinite: not a normal */
        q[0] = q[1] = NPSOFF_OFFB_OCT_ZERO;
        return;
    }
    double u = n[0] / l1, v = n[1] / l1;
    if (n[2] < 0) {
        double fu = (1.0 - fabs(v)) * sign_nz(u), fv = (1.0 - fabs(u)) * sign_nz(v);
        u = fu;
        v = fv;
    }
    double su = u * NPSOFF_OFFB_OCT_SCALE, sv = v * NPSOFF_OFFB_OCT_SCALE;
    int fu = clamp_q(floor(su)), cu = clamp_q(ceil(su)), fv = clamp_q(floor(sv)), cv = clamp_q(ceil(sv));
    const int cand[4][2] = {{fu, fv}, {cu, fv}, {fu, cv}, {cu, cv}};
    double best = INFINITY;
    q[0] = (int16_t)fu;
    q[1] = (int16_t)fv;
    for (int k = 0; k < 4; k++) {
        double d[3];
        common_oct_decode(cand[k][0], cand[k][1], d);
        double a = angle_between(n, d);
        if (a < best) {
            best = a;
            q[0] = (int16_t)cand[k][0];
            q[1] = (int16_t)cand[k][1];
        }
    }
    if (best > w->max_normal_error) w->max_normal_error = best;
}

/* ---- the polygons: runs and normals (formats/offb.md section 8) ---- */

static bool same_bits(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

static bool same_attributes(const npsoff_polygon *a, const npsoff_polygon *b) {
    return a->material == b->material && a->texture == b->texture && a->light == b->light &&
           a->lmodel == b->lmodel && a->source == b->source && a->group == b->group &&
           same_bits(a->break_threshold, b->break_threshold) &&
           same_bits(a->bend_threshold, b->bend_threshold);
}

/* The canonical runs are greedy and maximal: each is as long as it can be from where the one
 * before it ended.  These give a run's length from its first polygon i. */
static size_t corner_run_at(const npsoff_ir *ir, size_t i) {
    const npsoff_polygon *s = &ir->polygons[i];
    size_t j = i + 1;
    while (j < ir->npolygons && ir->polygons[j].count == s->count &&
           (uint64_t)ir->polygons[j].first == s->first + (uint64_t)(j - i) * s->count)
        j++;
    return j - i;
}

static size_t attribute_run_at(const npsoff_ir *ir, size_t i) {
    size_t j = i + 1;
    while (j < ir->npolygons && same_attributes(&ir->polygons[j], &ir->polygons[i]))
        j++;
    return j - i;
}

/* A line run: base, then base + step, base + 2 step...; a run of one has step 0. */
static size_t line_run_at(const npsoff_ir *ir, size_t i, uint32_t *step) {
    const uint32_t base = ir->polygons[i].line;
    *step = 0;
    if (i + 1 >= ir->npolygons || ir->polygons[i + 1].line < base) return 1;
    *step = ir->polygons[i + 1].line - base;
    size_t j = i + 2;
    while (j < ir->npolygons && (uint64_t)ir->polygons[j].line == base + (uint64_t)(j - i) * *step)
        j++;
    return j - i;
}

/* A run of stored normals of one kind starting at i (not NORMAL_COMPUTED). */
static size_t normal_run_at(const writer *w, size_t i) {
    size_t j = i + 1;
    while (j < w->ir->npolygons && w->normal_kind[j] == w->normal_kind[i])
        j++;
    return j - i;
}

/* Everything about a polygon the loader checks, so that nothing planned below can read out of
 * bounds: its corner range (not empty, after the polygon before's) and every corner's vertex,
 * its indices, source and group, its thresholds (never NaN) and its normal (finite). */
static bool polygons_valid(writer *w) {
    const npsoff_ir *ir = w->ir;
    for (size_t i = 0; i < ir->ncorners; i++)
        if (ir->corners[i] >= ir->nvertices) return false;
    for (size_t i = 0; i < ir->npolygons; i++) {
        const npsoff_polygon *g = &ir->polygons[i];
        size_t ngroups = g->source == NPSOFF_FROM_DEFPOLY     ? 1
                         : g->source == NPSOFF_FROM_MESH      ? ir->nmeshes
                         : g->source == NPSOFF_FROM_PRIMITIVE ? ir->nprimitives
                                                              : 0;
        /* At least one corner, and after the polygon before's (formats/offb.md 8.3). */
        bool ordered = g->count > 0 && (i == 0 || g->first >= (uint64_t)ir->polygons[i - 1].first +
                                                                  ir->polygons[i - 1].count);
        bool ok = ordered && (uint64_t)g->first + g->count <= ir->ncorners && g->group < ngroups &&
                  (g->material < ir->nmaterials || g->material == NPSOFF_NONE) &&
                  (g->texture < ir->ntextures || g->texture == NPSOFF_NONE) &&
                  (g->light < ir->nlights || g->light == NPSOFF_NONE) &&
                  (g->lmodel < ir->nlmodels || g->lmodel == NPSOFF_NONE) && !isnan(g->break_threshold) &&
                  !isnan(g->bend_threshold) && isfinite(g->normal[0]) && isfinite(g->normal[1]) &&
                  isfinite(g->normal[2]);
        if (!ok) return false;
    }
    return true;
}

/* Compact: every coordinate rounded to the nearest binary32, the largest change noted. */
static bool quantise(writer *w) {
    const npsoff_ir *ir = w->ir;
    w->quantised = common_malloc(ir->nvertices ? ir->nvertices * sizeof *w->quantised : 1);
    if (!w->quantised) return false;
    for (size_t i = 0; i < ir->nvertices; i++)
        for (int k = 0; k < 3; k++) {
            double x = ir->vertices[i][k];
            float f = 0.0f;
            if (!isfinite(x))
                w->invalid = true;
            else if (fabs(x) > FLT_MAX)
                w->limit = true; /* beyond binary32: cannot be compact */
            else {
                f = (float)x; /* round to nearest, ties to even */
                double err = fabs((double)f - x);
                if (err > w->max_error) w->max_error = err;
            }
            w->quantised[i][k] = f;
        }
    return true;
}

/* Decides how each polygon's normal is stored, and counts the runs of every kind.  Lossless,
 * a normal bit for bit the format's own (Newell's, common/normal.c) is left out; another is
 * packed where the packed form gives it back exactly, else stored whole.  Compact, the loader
 * computes the normal from the binary32 vertices: left out when that is within the octahedral
 * encoding's own error of the IR's normal, else stored octahedral. */
static void plan_geometry(writer *w) {
    const npsoff_ir *ir = w->ir;
    const size_t P = ir->npolygons;
    if (w->compact && !quantise(w)) {
        w->nomem = true;
        return;
    }
    if (!polygons_valid(w)) {
        w->invalid = true;
        return;
    }
    w->normal_kind = common_malloc(P ? P : 1);
    if (!w->normal_kind) {
        w->nomem = true;
        return;
    }
    bool contiguous = true;
    for (size_t i = 0; i < P; i++) {
        const npsoff_polygon *g = &ir->polygons[i];
        if (i > 0 && (uint64_t)g->first != (uint64_t)ir->polygons[i - 1].first + ir->polygons[i - 1].count)
            contiguous = false;
        const uint32_t *c = ir->corners + g->first;
        double n[3], ab[2];
        uint8_t code;
        if (w->compact) {
            common_newell_normal_f32((const float(*)[3])w->quantised, c, g->count, n);
            double err = normal_error(g->normal, n);
            if (err <= NPSOFF_OFFB_OCT_MAX_ERROR) {
                w->normal_kind[i] = NORMAL_COMPUTED;
                if (err > w->max_normal_error) w->max_normal_error = err;
            } else {
                w->normal_kind[i] = NORMAL_EXACT;
            }
            continue;
        }
        common_newell_normal((const double(*)[3])ir->vertices, c, g->count, n);
        if (memcmp(n, g->normal, sizeof n) == 0)
            w->normal_kind[i] = NORMAL_COMPUTED;
        else if (common_normal_pack(g->normal, ab, &code))
            w->normal_kind[i] = NORMAL_PACKED;
        else
            w->normal_kind[i] = NORMAL_EXACT;
    }
    for (size_t i = 0; i < P; i += corner_run_at(ir, i))
        w->ncorner_runs++;
    /* An offsets array costs 4 bytes a polygon, a run 16: offsets where the corner counts
     * change so often that they are smaller (and the polygons' corners follow one another). */
    w->corner_offsets = P > 0 && contiguous && 4 * ((uint64_t)P + 1) < 16 * (uint64_t)w->ncorner_runs;
    for (size_t i = 0; i < P; i += attribute_run_at(ir, i))
        w->nattribute_runs++;
    uint32_t step;
    for (size_t i = 0; i < P; i += line_run_at(ir, i, &step))
        w->nline_runs++;
    for (size_t i = 0; i < P;) {
        if (w->normal_kind[i] == NORMAL_COMPUTED) {
            i++;
            continue;
        }
        size_t n = normal_run_at(w, i);
        if (w->normal_kind[i] == NORMAL_EXACT)
            w->nexact += n;
        else
            w->npacked += n;
        w->nnormal_runs++;
        i += n;
    }
}

static void write_polygons(writer *w, unsigned char *p) {
    p = put_u32(p, (uint32_t)w->ir->npolygons);
    put_u32(p, 0);
}

static void write_corner_runs(writer *w, unsigned char *p) {
    const npsoff_ir *ir = w->ir;
    if (w->corner_offsets) return;
    for (size_t i = 0, n; i < ir->npolygons; i += n) {
        n = corner_run_at(ir, i);
        p = put_u32(p, (uint32_t)i);
        p = put_u32(p, (uint32_t)n);
        p = put_u32(p, ir->polygons[i].first);
        p = put_u32(p, ir->polygons[i].count);
    }
}

static void write_corner_offsets(writer *w, unsigned char *p) {
    const npsoff_ir *ir = w->ir;
    if (!w->corner_offsets) return;
    for (size_t i = 0; i < ir->npolygons; i++)
        p = put_u32(p, ir->polygons[i].first);
    const npsoff_polygon *last = &ir->polygons[ir->npolygons - 1];
    put_u32(p, last->first + last->count); /* within the corners: polygons_valid */
}

static void write_attribute_runs(writer *w, unsigned char *p) {
    const npsoff_ir *ir = w->ir;
    for (size_t i = 0, n; i < ir->npolygons; i += n) {
        const npsoff_polygon *g = &ir->polygons[i];
        n = attribute_run_at(ir, i);
        p = put_u32(p, (uint32_t)i);
        p = put_u32(p, (uint32_t)n);
        p = put_u32(p, g->material);
        p = put_u32(p, g->texture);
        p = put_u32(p, g->light);
        p = put_u32(p, g->lmodel);
        p = put_u32(p, (uint32_t)g->source);
        p = put_u32(p, g->group);
        p = put_f64(w, p, g->break_threshold, true);
        p = put_f64(w, p, g->bend_threshold, true);
    }
}

static void write_normal_runs(writer *w, unsigned char *p) {
    const npsoff_ir *ir = w->ir;
    uint32_t next_exact = 0, next_packed = 0;
    for (size_t i = 0, n; i < ir->npolygons; i += n) {
        if (w->normal_kind[i] == NORMAL_COMPUTED) {
            n = 1;
            continue;
        }
        n = normal_run_at(w, i);
        bool exact = w->normal_kind[i] == NORMAL_EXACT;
        p = put_u32(p, (uint32_t)i);
        p = put_u32(p, (uint32_t)n);
        p = put_u32(p, exact ? next_exact : next_packed);
        p = put_u32(p, exact ? NPSOFF_OFFB_NORMAL_EXACT : NPSOFF_OFFB_NORMAL_PACKED);
        *(exact ? &next_exact : &next_packed) += (uint32_t)n;
    }
}

static void write_normals(writer *w, unsigned char *p) {
    const npsoff_ir *ir = w->ir;
    for (size_t i = 0; i < ir->npolygons; i++) {
        if (w->normal_kind[i] != NORMAL_EXACT) continue;
        const double *n = ir->polygons[i].normal;
        if (!w->compact) {
            p = put_f64s(w, p, n, 3, false);
            continue;
        }
        int16_t oct[2];
        oct_encode(w, n, oct);
        p = put_u16(p, (uint16_t)oct[0]);
        p = put_u16(p, (uint16_t)oct[1]);
    }
}

static void write_packed_normals(writer *w, unsigned char *p) {
    const npsoff_ir *ir = w->ir;
    for (size_t i = 0; i < ir->npolygons; i++) {
        if (w->normal_kind[i] != NORMAL_PACKED) continue;
        double ab[2];
        uint8_t code;
        (void)common_normal_pack(ir->polygons[i].normal, ab, &code); /* succeeded when planned */
        p = put_f64s(w, p, ab, 2, false);
    }
}

static void write_normal_codes(writer *w, unsigned char *p) {
    const npsoff_ir *ir = w->ir;
    for (size_t i = 0; i < ir->npolygons; i++) {
        if (w->normal_kind[i] != NORMAL_PACKED) continue;
        double ab[2];
        uint8_t code = 0;
        (void)common_normal_pack(ir->polygons[i].normal, ab, &code);
        *p++ = code;
    }
}

static void write_line_runs(writer *w, unsigned char *p) {
    const npsoff_ir *ir = w->ir;
    uint32_t step;
    for (size_t i = 0, n; i < ir->npolygons; i += n) {
        n = line_run_at(ir, i, &step);
        p = put_u32(p, (uint32_t)i);
        p = put_u32(p, (uint32_t)n);
        p = put_u32(p, ir->polygons[i].line);
        p = put_u32(p, step);
    }
}

/* The DIS entity type (version 2.1), present only when the type is not all 0. */
static bool has_dis(const npsoff_ir *ir) {
    for (int k = 0; k < 7; k++)
        if (ir->physics.dis_entity_type[k]) return true;
    return false;
}

static void write_dis(writer *w, unsigned char *p) {
    const uint16_t *t = w->ir->physics.dis_entity_type;
    if (!has_dis(w->ir)) return;
    for (int k = 0; k < 7; k++)
        if (t[k] > (k == 2 ? 65535u : 255u)) w->invalid = true;
    p[0] = (unsigned char)t[0];
    p[1] = (unsigned char)t[1];
    p = put_u16(p + 2, t[2]);
    for (int k = 3; k < 7; k++)
        *p++ = (unsigned char)t[k];
}

/* The collision (version 2.2), present only when it is not what a reader without the section
 * gives: no shape, the default friction (computed), not static. */
static bool has_contact(const npsoff_ir *ir) {
    const npsoff_physics *ph = &ir->physics;
    bool friction_implied =
        (ph->computed & NPSOFF_COMPUTED_FRICTION) && ph->friction == npsoff_default.friction;
    return ph->collision_shape != NPSOFF_SHAPE_NONE || !friction_implied || ph->is_static;
}

static void write_contact(writer *w, unsigned char *p) {
    const npsoff_physics *ph = &w->ir->physics;
    if (!has_contact(w->ir)) return;
    if ((unsigned)ph->collision_shape >= NPSOFF_SHAPE_COUNT) w->invalid = true;
    if (!(ph->friction >= 0) || !isfinite(ph->friction)) w->invalid = true;
    p[0] = (unsigned char)ph->collision_shape;
    p[1] = (unsigned char)((ph->is_static ? NPSOFF_OFFB_CONTACT_STATIC : 0u) |
                           ((ph->computed & NPSOFF_COMPUTED_FRICTION) ? NPSOFF_OFFB_CONTACT_FRICTION_COMPUTED
                                                                      : 0u));
    put_f64(w, p + 8, ph->friction, false);
}

static void write_lines(writer *w, unsigned char *p) {
    const npsoff_ir *ir = w->ir;
    for (size_t i = 0; i < ir->nlines; i++) {
        const npsoff_line *l = &ir->lines[i];
        check_range(w, l->first, l->count, ir->ncorners);
        p = put_u32(p, l->first);
        p = put_u32(p, l->count);
        p = put_index(w, p, l->material, ir->nmaterials, true);
        p = put_u32(p, l->line);
    }
}

static void write_meshes(writer *w, unsigned char *p) {
    const npsoff_ir *ir = w->ir;
    for (size_t i = 0; i < ir->nmeshes; i++) {
        const npsoff_mesh *m = &ir->meshes[i];
        check_range(w, m->first_polygon, m->npolygons, ir->npolygons);
        p = put_opt_str(w, p, m->name);
        p = put_u32(p, m->first_polygon);
        p = put_u32(p, m->npolygons);
        p = put_u32(p, 0);
    }
}

static void write_primitives(writer *w, unsigned char *p) {
    const npsoff_ir *ir = w->ir;
    for (size_t i = 0; i < ir->nprimitives; i++) {
        const npsoff_primitive *m = &ir->primitives[i];
        unsigned char *q = p + i * NPSOFF_OFFB_SIZE_PRIMITIVES;
        if ((unsigned)m->type > NPSOFF_BOX) w->invalid = true;
        check_range(w, m->first_polygon, m->npolygons, ir->npolygons);
        q = put_opt_str(w, q, m->name);
        q = put_u32(q, (uint32_t)m->type);
        q = put_u32(q, m->quality);
        q = put_index(w, q, m->material, ir->nmaterials, true);
        q = put_index(w, q, m->texture, ir->ntextures, true);
        q = put_u32(q, m->first_polygon);
        q = put_u32(q, m->npolygons);
        q = put_u32(q, 0);
        q = put_f64(w, q, m->radius, false);
        q = put_f64(w, q, m->height, false);
        q = put_f64s(w, q, m->size, 3, false);
        q = put_f64s(w, q, m->center, 3, false);
        q = put_f64s(w, q, m->axis, 3, false);
        q = put_f64s(w, q, m->orientation, 3, false);
        q = put_f64(w, q, m->break_threshold, true);
        put_f64(w, q, m->bend_threshold, true);
    }
}

/* ---- layout ---- */

typedef struct section_plan {
    uint32_t type, flags;
    uint64_t count;  /* the entry's count field */
    uint64_t length; /* bytes */
    uint64_t offset;
    void (*write)(writer *, unsigned char *);
} section_plan;

enum { NSECTIONS = NPSOFF_OFFB_SEC_COUNT };

static uint64_t align_up(uint64_t x) {
    return (x + NPSOFF_OFFB_ALIGN - 1) & ~(uint64_t)(NPSOFF_OFFB_ALIGN - 1);
}

/* Every array the IR claims to have is there (a count with a NULL array is a broken IR). */
static bool arrays_present(const npsoff_ir *ir) {
#define HAS(a, n) (ir->n == 0 || ir->a != NULL)
    return HAS(forces, nforces) && HAS(global_forces, nglobal_forces) && HAS(materials, nmaterials) &&
           HAS(lights, nlights) && HAS(lmodels, nlmodels) && HAS(textures, ntextures) &&
           HAS(controls, ncontrols) && HAS(mappings, nmappings) && HAS(keys, nkeys) &&
           HAS(vertices, nvertices) && HAS(corners, ncorners) && HAS(polygons, npolygons) &&
           HAS(lines, nlines) && HAS(meshes, nmeshes) && HAS(primitives, nprimitives);
#undef HAS
}

/* The sections in file order (offb.h's list), with what each holds for this IR; the number of
 * them written (every one, but the version-2.1 dis section only when there is a DIS type). */
static int plan_sections(const writer *w, section_plan s[NSECTIONS]) {
    const npsoff_ir *ir = w->ir;
    const uint32_t comp = w->compact ? NPSOFF_OFFB_SF_COMPACT : 0;
    const uint64_t P = ir->npolygons;
    const struct {
        uint64_t count;
        uint32_t flags;
        void (*write)(writer *, unsigned char *);
    } what[NSECTIONS] = {
        {0, 0, write_strings},
        {1, 0, write_units},
        {1, 0, write_physics},
        {ir->nforces, 0, write_forces},
        {ir->nglobal_forces, 0, write_global_forces},
        {ir->nmaterials, 0, write_materials},
        {ir->nlights, 0, write_lights},
        {ir->nlmodels, 0, write_lmodels},
        {ir->ntextures, 0, write_textures},
        {ir->ncontrols, 0, write_controls},
        {ir->nmappings, 0, write_mappings},
        {ir->nkeys, 0, write_mapping_keys},
        {ir->nvertices, comp, write_vertices},
        {ir->ncorners, 0, write_corners},
        {1, 0, write_polygons},
        {w->corner_offsets ? 0 : w->ncorner_runs, 0, write_corner_runs},
        {w->corner_offsets ? P + 1 : 0, 0, write_corner_offsets},
        {w->nattribute_runs, 0, write_attribute_runs},
        {w->nnormal_runs, 0, write_normal_runs},
        {w->nexact, comp, write_normals},
        {w->npacked, 0, write_packed_normals},
        {w->npacked, 0, write_normal_codes},
        {ir->nlines, 0, write_lines},
        {ir->nmeshes, 0, write_meshes},
        {ir->nprimitives, 0, write_primitives},
        {w->nline_runs, 0, write_line_runs},
        {has_dis(ir) ? 1 : 0, 0, write_dis},
        {has_contact(ir) ? 1 : 0, 0, write_contact},
    };
    static const struct {
        uint32_t type, size, csize, critical;
    } layout[NSECTIONS] = {
#define X_LAYOUT(id, value, name, size, csize, critical) {value, size, csize, critical},
        NPSOFF_OFFB_SECTIONS(X_LAYOUT)
#undef X_LAYOUT
    };
    int n = 0;
    for (int i = 0; i < NSECTIONS; i++) {
        if ((layout[i].type == NPSOFF_OFFB_SEC_DIS || layout[i].type == NPSOFF_OFFB_SEC_CONTACT) &&
            what[i].count == 0)
            continue;
        s[n].type = layout[i].type;
        s[n].flags = (layout[i].critical ? NPSOFF_OFFB_SF_CRITICAL : 0u) | what[i].flags;
        s[n].count = what[i].count;
        uint64_t size = (what[i].flags & NPSOFF_OFFB_SF_COMPACT) ? layout[i].csize : layout[i].size;
        s[n].length =
            s[n].type == NPSOFF_OFFB_SEC_STRINGS ? w->st.len : what[i].count * size; /* < 2^32 * 584 */
        s[n].offset = 0;
        s[n].write = what[i].write;
        n++;
    }
    return n;
}

npsoff_status npsoff_write_binary(const npsoff_ir *ir, const npsoff_binary_options *options, void **data,
                                  size_t *size, double *max_error, double *max_normal_error) {
    if (data) *data = NULL;
    if (size) *size = 0;
    if (max_error) *max_error = 0;
    if (max_normal_error) *max_normal_error = 0;
    if (!ir || !data || !size) return NPSOFF_ERR_ARGUMENT;
    if (!arrays_present(ir)) return NPSOFF_ERR_INVALID;
    const size_t counts[] = {ir->nforces,   ir->nglobal_forces, ir->nmaterials, ir->nlights,    ir->nlmodels,
                             ir->ntextures, ir->ncontrols,      ir->nmappings,  ir->nkeys,      ir->nvertices,
                             ir->ncorners,  ir->nlines,         ir->nmeshes,    ir->nprimitives};
    uint64_t nstrings = 7;
    for (size_t i = 0; i < sizeof counts / sizeof counts[0]; i++) {
        /* Counts and indices are u32 in the file. */
        if (counts[i] > UINT32_MAX) return NPSOFF_ERR_LIMIT;
        nstrings += counts[i];
    }
    /* npolygons + 1 corner offsets must fit the count field too. */
    if (ir->npolygons >= UINT32_MAX) return NPSOFF_ERR_LIMIT;
    nstrings += ir->ntextures; /* names and files; each term is below 2^32 */
    if (nstrings > SIZE_MAX / 4) return NPSOFF_ERR_LIMIT;

    writer w;
    memset(&w, 0, sizeof w);
    w.ir = ir;
    w.compact = options && options->compact;
    if (!strtab_init(&w.st, (size_t)nstrings)) return NPSOFF_ERR_NOMEM;
    intern_all(&w);
    npsoff_status st = NPSOFF_OK;
    if (w.st.nomem)
        st = NPSOFF_ERR_NOMEM;
    else if (w.st.limit)
        st = NPSOFF_ERR_LIMIT;
    if (st == NPSOFF_OK) {
        plan_geometry(&w);
        st = w.nomem     ? NPSOFF_ERR_NOMEM
             : w.invalid ? NPSOFF_ERR_INVALID
             : w.limit   ? NPSOFF_ERR_LIMIT
                         : NPSOFF_OK;
    }

    section_plan s[NSECTIONS];
    int nsec = NSECTIONS;
    uint64_t end = 0;
    if (st == NPSOFF_OK) {
        nsec = plan_sections(&w, s);
        end = align_up(NPSOFF_OFFB_HEADER_SIZE + (uint64_t)nsec * NPSOFF_OFFB_ENTRY_SIZE);
        for (int i = 0; i < nsec; i++) {
            s[i].offset = end;
            end = s[i].offset + s[i].length;
            if (i + 1 < nsec) end = align_up(end);
        }
        if ((uint64_t)(size_t)end != end) st = NPSOFF_ERR_LIMIT; /* a 32-bit host */
    }
    unsigned char *out = NULL;
    if (st == NPSOFF_OK) {
        out = common_calloc(1, (size_t)end); /* zeroed: padding and reserved fields */
        if (!out) st = NPSOFF_ERR_NOMEM;
    }
    if (st == NPSOFF_OK) {
        for (int i = 0; i < nsec; i++)
            s[i].write(&w, out + s[i].offset);
        if (w.invalid)
            st = NPSOFF_ERR_INVALID;
        else if (w.limit)
            st = NPSOFF_ERR_LIMIT;
    }
    strtab_release(&w.st);
    common_free(w.normal_kind);
    common_free(w.quantised);
    if (st != NPSOFF_OK) {
        common_free(out);
        return st;
    }

    unsigned char *h = out;
    memcpy(h, NPSOFF_OFFB_SIGNATURE, NPSOFF_OFFB_SIGNATURE_SIZE);
    put_u16(h + NPSOFF_OFFB_H_MAJOR, NPSOFF_OFFB_MAJOR);
    /* The lowest minor version that says all the file holds: 2.3 when the collision shape was
     * computed (a file flag), 2.2 with a contact section, 2.1 with a dis section, else 2.0. */
    bool shape_computed = (ir->physics.computed & NPSOFF_COMPUTED_COLLISION_SHAPE) != 0;
    put_u16(h + NPSOFF_OFFB_H_MINOR, (uint16_t)(shape_computed    ? 3u
                                                : has_contact(ir) ? 2u
                                                : has_dis(ir)     ? 1u
                                                                  : 0u));
    put_u32(h + NPSOFF_OFFB_H_FLAGS, (w.compact ? NPSOFF_OFFB_FILE_COMPACT : 0u) |
                                         (shape_computed ? NPSOFF_OFFB_FILE_SHAPE_COMPUTED : 0u));
    put_u64(h + NPSOFF_OFFB_H_LENGTH, end);
    put_f64(&w, h + NPSOFF_OFFB_H_CHECK, NPSOFF_OFFB_CHECK_VALUE, false);
    put_u32(h + NPSOFF_OFFB_H_NSECTIONS, (uint32_t)nsec);
    for (int i = 0; i < nsec; i++) {
        unsigned char *e = h + NPSOFF_OFFB_HEADER_SIZE + (size_t)i * NPSOFF_OFFB_ENTRY_SIZE;
        put_u32(e + NPSOFF_OFFB_E_TYPE, s[i].type);
        put_u32(e + NPSOFF_OFFB_E_FLAGS, s[i].flags);
        put_u64(e + NPSOFF_OFFB_E_OFFSET, s[i].offset);
        put_u64(e + NPSOFF_OFFB_E_LENGTH, s[i].length);
        put_u32(e + NPSOFF_OFFB_E_CRC, common_crc32(0, out + s[i].offset, (size_t)s[i].length));
        put_u32(e + NPSOFF_OFFB_E_COUNT, (uint32_t)s[i].count);
    }
    put_u32(h + NPSOFF_OFFB_H_CRC,
            common_crc32(0, h, NPSOFF_OFFB_HEADER_SIZE + (size_t)nsec * NPSOFF_OFFB_ENTRY_SIZE));

    *data = out;
    *size = (size_t)end;
    if (max_error) *max_error = w.max_error;
    if (max_normal_error) *max_normal_error = w.max_normal_error;
    return NPSOFF_OK;
}

void npsoff_free(void *buffer) { common_free(buffer); }
