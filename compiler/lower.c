/* lower.c - the checked AST to the IR: definitions in SI with their defaults, names resolved
 * to indices, meshes and primitives added to the geometry the parser hook already holds. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "../common/alloc.h"
#include "compile.h"
#include "convert.h"
#include "massprops.h"
#include "npsoff/defaults.h"
#include "parallel.h"

typedef struct lower_ctx {
    compile_ctx *cc;
    npsoff_ir *ir;
    arena *mem;
    conv_table units; /* the file's units to SI, by dimension */
    bool nomem;
} lower_ctx;

static conv_factor factor(const lower_ctx *l, lang_dim dim) { return l->units.dim[dim]; }

/* One number of the file in SI, converted by its dimension (conv_apply, the conversion
 * `offc normalise` uses too).  A number that overflows to infinity on the way, or underflows
 * from non-zero to 0, is an error: the runtime refuses the first, and the second is not the
 * number written.  `what` names the field. */
static double to_si(lower_ctx *l, const char *what, const ast_arg *a, lang_dim dim) {
    double v = a->v.num, r = conv_apply(v, factor(l, dim));
    if (!isfinite(r)) {
        check_report(&l->cc->check, NPSOFF_RULE_NON_FINITE, ast_arg_span(a),
                     "'%s' %g overflows a double when converted to SI units (%s)", what, v,
                     lang_dim_name(dim));
        npsoff_diags_hint(l->cc->check.sink, "check the value and the units of defunits");
    } else if (r == 0 && v != 0) {
        check_report(&l->cc->check, NPSOFF_RULE_BAD_NUMBER, ast_arg_span(a),
                     "'%s' %g underflows to 0 when converted to SI units (%s)", what, v, lang_dim_name(dim));
        npsoff_diags_hint(l->cc->check.sink, "check the value and the units of defunits");
    }
    return r;
}

static const char *copy_str(lower_ctx *l, const char *s) {
    if (!s) return NULL;
    char *p = arena_strndup(l->mem, s, strlen(s));
    if (!p) l->nomem = true;
    return p ? p : "";
}

/* The field's numbers converted to SI by the dimension of each slot; false (out untouched)
 * when the field is absent or malformed. */
static bool nums(lower_ctx *l, const ast_node *block, lang_kw kw, double *out, uint32_t n) {
    const ast_node *f = ast_block_field(block, kw);
    if (!f || !f->ok) return false;
    const lang_field *field = lang_field_find(block->kw, kw);
    uint32_t k = 0;
    for (uint32_t i = 0; i < f->nargs && k < n && i < field->nslots; i++) {
        if (field->slots[i].kind != SLOT_NUMBER && field->slots[i].kind != SLOT_COUNT) continue;
        out[k++] = to_si(l, lang_kw_spelling(kw), &f->args[i], field->slots[i].dim);
    }
    return k == n;
}

static bool yes(const ast_node *block, lang_kw kw, bool dflt) {
    const ast_node *f = ast_block_field(block, kw);
    return f && f->ok ? f->args[0].kind == ARG_YES : dflt;
}

static const char *word(const ast_node *block, lang_kw kw) {
    const ast_node *f = ast_block_field(block, kw);
    return f && f->ok ? f->args[0].v.text : NULL;
}

static void fill(double *v, uint32_t n, double x) {
    for (uint32_t i = 0; i < n; i++)
        v[i] = x;
}

static void set3(double v[3], double x, double y, double z) {
    v[0] = x;
    v[1] = y;
    v[2] = z;
}

/* The next element of one of the IR's definition arrays, which allocate_tables sized from
 * the AST up front (and zeroed). */
static void *next_slot(void *array, size_t *count, size_t size) { return (char *)array + (*count)++ * size; }

static void lower_units(lower_ctx *l, const ast_node *units) {
    npsoff_units *u = &l->ir->units;
    const double *f = l->cc->units.base_to_si;
    snprintf(u->length, sizeof u->length, "%s", "meters");
    snprintf(u->force, sizeof u->force, "%s", "newtons");
    snprintf(u->mass, sizeof u->mass, "%s", "kilograms");
    snprintf(u->angle, sizeof u->angle, "%s", "degrees");
    snprintf(u->time, sizeof u->time, "%s", "seconds");
    u->length_to_si = f[BASE_LENGTH];
    u->force_to_si = f[BASE_FORCE];
    u->mass_to_si = f[BASE_MASS];
    u->angle_to_si = f[BASE_ANGLE];
    u->time_to_si = f[BASE_TIME];
    u->declared = units != NULL;
    if (!units) return;
    const char *w;
    if ((w = word(units, KW_DIMENSION))) snprintf(u->length, sizeof u->length, "%s", w);
    if ((w = word(units, KW_FORCE))) snprintf(u->force, sizeof u->force, "%s", w);
    if ((w = word(units, KW_MASS))) snprintf(u->mass, sizeof u->mass, "%s", w);
    if ((w = word(units, KW_ANGLE))) snprintf(u->angle, sizeof u->angle, "%s", w);
    if ((w = word(units, KW_TIME))) snprintf(u->time, sizeof u->time, "%s", w);
}

/* Bounds: an unset lower bound is -infinity, an unset upper bound +infinity.  An orientation
 * range of a full turn or more is no bound at all. */
static void lower_bounds(lower_ctx *l, const ast_node *b, lang_kw lo_kw, lang_kw hi_kw, double lo[3],
                         double hi[3]) {
    fill(lo, 3, -INFINITY);
    fill(hi, 3, INFINITY);
    nums(l, b, lo_kw, lo, 3);
    nums(l, b, hi_kw, hi, 3);
}

static void lower_physics(lower_ctx *l, const ast_node *b) {
    npsoff_physics *p = &l->ir->physics;
    fill(p->location, 3, 0);
    fill(p->orientation, 3, 0);
    fill(p->linear, 3, 0);
    fill(p->angular, 3, 0);
    p->elasticity = NAN;
    p->bend_stiffness = p->bend_damping = NAN;
    p->mass = NAN;
    p->density = NAN;
    fill(p->center_of_mass, 3, NAN);
    fill(&p->inertia[0][0], 9, NAN);
    p->sphere_radius = NAN;
    p->bv_longitude = p->bv_vertical = p->bv_latitude = NAN;
    fill(p->viewpoint, 3, NAN);
    /* Left out, the friction is the default and the shape the bounding volume (defaults.c). */
    p->collision_shape = NPSOFF_SHAPE_COUNT;
    p->computed |= NPSOFF_COMPUTED_COLLISION_SHAPE;
    p->friction = NAN;
    if (!b) {
        fill(p->location_lower, 3, -INFINITY), fill(p->location_upper, 3, INFINITY);
        fill(p->orientation_lower, 3, -INFINITY), fill(p->orientation_upper, 3, INFINITY);
        fill(p->linear_lower, 3, -INFINITY), fill(p->linear_upper, 3, INFINITY);
        fill(p->angular_lower, 3, -INFINITY), fill(p->angular_upper, 3, INFINITY);
        return;
    }
    l->ir->physics_name = copy_str(l, ast_block_name(b) ? ast_block_name(b)->v.text : NULL);
    nums(l, b, KW_LOCATION, p->location, 3);
    nums(l, b, KW_ORIENTATION, p->orientation, 3);
    nums(l, b, KW_LINEAR, p->linear, 3);
    nums(l, b, KW_ANGULAR, p->angular, 3);
    lower_bounds(l, b, KW_LOCATION_LOWER, KW_LOCATION_UPPER, p->location_lower, p->location_upper);
    lower_bounds(l, b, KW_ORIENTATION_LOWER, KW_ORIENTATION_UPPER, p->orientation_lower,
                 p->orientation_upper);
    const double turn = 2 * acos(-1.0);
    for (int k = 0; k < 3; k++)
        if (p->orientation_upper[k] - p->orientation_lower[k] >= turn * (1 - 1e-9)) {
            p->orientation_lower[k] = -INFINITY;
            p->orientation_upper[k] = INFINITY;
        }
    lower_bounds(l, b, KW_LINEAR_LOWER, KW_LINEAR_UPPER, p->linear_lower, p->linear_upper);
    lower_bounds(l, b, KW_ANGULAR_LOWER, KW_ANGULAR_UPPER, p->angular_lower, p->angular_upper);
    nums(l, b, KW_MASS_AMOUNT, &p->mass, 1);
    nums(l, b, KW_DENSITY, &p->density, 1);
    nums(l, b, KW_MASS_CENTER, p->center_of_mass, 3);
    double in[6];
    if (nums(l, b, KW_INERTIA, in, 6)) {
        /* Ixx Iyy Izz Ixy Ixz Iyz as written are the tensor's entries (products already
         * carry their sign): the tensor is symmetric. */
        p->inertia[0][0] = in[0], p->inertia[1][1] = in[1], p->inertia[2][2] = in[2];
        p->inertia[0][1] = p->inertia[1][0] = in[3];
        p->inertia[0][2] = p->inertia[2][0] = in[4];
        p->inertia[1][2] = p->inertia[2][1] = in[5];
    }
    nums(l, b, KW_ELASTICITY, &p->elasticity, 1);
    nums(l, b, KW_BEND_STIFFNESS, &p->bend_stiffness, 1);
    nums(l, b, KW_BEND_DAMPING, &p->bend_damping, 1);
    nums(l, b, KW_BV_RADIUS, &p->sphere_radius, 1);
    nums(l, b, KW_BV_LONGITUDE, &p->bv_longitude, 1);
    nums(l, b, KW_BV_VERTICAL, &p->bv_vertical, 1);
    nums(l, b, KW_BV_LATITUDE, &p->bv_latitude, 1);
    nums(l, b, KW_SETVIEWPOINT, p->viewpoint, 3);
    double et[7];
    if (nums(l, b, KW_DIS_ENTITY_TYPE, et, 7))
        for (int k = 0; k < 7; k++) /* bad-entity-type keeps them in range; clamped all the same */
            p->dis_entity_type[k] = (uint16_t)fmin(et[k], k == 2 ? 65535 : 255);
    const char *shape = word(b, KW_COLLISION_SHAPE);
    /* The shape checker knows the words; "bounds" (NPSOFF_SHAPE_COUNT here) becomes the tighter
     * bounding volume once the bounds are computed (defaults.c). */
    if (shape) {
        p->collision_shape = npsoff_shape_from_name(shape);
        p->computed &= ~(unsigned)NPSOFF_COMPUTED_COLLISION_SHAPE;
    }
    nums(l, b, KW_FRICTION, &p->friction, 1);
    p->is_static = yes(b, KW_STATIC, false);
}

static void lower_force(lower_ctx *l, const ast_node *b, npsoff_force *f) {
    f->name = copy_str(l, ast_block_name(b)->v.text);
    const char *t = word(b, KW_FORCE_TYPE);
    f->type = t && strcmp(t, "deforming") == 0 ? NPSOFF_DEFORMING : NPSOFF_NON_DEFORMING;
    fill(f->origin, 3, 0);
    nums(l, b, KW_FORCE_ORIGIN, f->origin, 3);
    memcpy(f->origin_low, f->origin, sizeof f->origin);
    memcpy(f->origin_high, f->origin, sizeof f->origin);
    nums(l, b, KW_FORCE_ORIGIN_LOW, f->origin_low, 3);
    nums(l, b, KW_FORCE_ORIGIN_HIGH, f->origin_high, 3);
    set3(f->direction, 1, 0, 0);
    nums(l, b, KW_FORCE_DIRECTION, f->direction, 3);
    f->magnitude = 0;
    nums(l, b, KW_FORCE_MAGNITUDE, &f->magnitude, 1);
    double mc[2] = {-INFINITY, INFINITY};
    nums(l, b, KW_FORCE_MAGNITUDE_CONSTRAINTS, mc, 2);
    f->magnitude_low = mc[0];
    f->magnitude_high = mc[1];
    f->duration = npsoff_default.force_duration;
    nums(l, b, KW_FORCE_DURATION, &f->duration, 1);
    f->asleep = yes(b, KW_ASLEEP, false);
}

static void lower_global(lower_ctx *l, const ast_node *b, npsoff_global_force *g) {
    g->name = copy_str(l, ast_block_name(b)->v.text);
    const char *t = word(b, KW_FORCE_TYPE);
    g->type = !t || strcmp(t, "gravity") == 0 ? NPSOFF_GRAVITY
              : strcmp(t, "constant") == 0    ? NPSOFF_CONSTANT
                                              : NPSOFF_DRAG;
    memcpy(g->direction, npsoff_default.global_direction, sizeof g->direction);
    nums(l, b, KW_FORCE_DIRECTION, g->direction, 3);
    g->magnitude = 0;
    nums(l, b, KW_FORCE_MAGNITUDE, &g->magnitude, 1);
    g->acceleration = npsoff_default.gravity_acceleration;
    nums(l, b, KW_ACCELERATION, &g->acceleration, 1);
    g->linear_drag = g->quadratic_drag = 0;
    nums(l, b, KW_LINEAR_DRAG, &g->linear_drag, 1);
    nums(l, b, KW_QUADRATIC_DRAG, &g->quadratic_drag, 1);
    g->asleep = yes(b, KW_ASLEEP, false);
}

static void lower_material(lower_ctx *l, const ast_node *b, npsoff_material *m) {
    m->name = copy_str(l, ast_block_name(b)->v.text);
    fill(m->emission, 3, 0), fill(m->specular, 3, 0);
    memcpy(m->ambient, npsoff_default.material_ambient, sizeof m->ambient);
    memcpy(m->diffuse, npsoff_default.material_diffuse, sizeof m->diffuse);
    m->shininess = 0;
    m->alpha = npsoff_default.material_alpha;
    nums(l, b, KW_EMISSION, m->emission, 3);
    nums(l, b, KW_AMBIENT, m->ambient, 3);
    nums(l, b, KW_DIFFUSE, m->diffuse, 3);
    nums(l, b, KW_SPECULAR, m->specular, 3);
    nums(l, b, KW_SHININESS, &m->shininess, 1);
    nums(l, b, KW_ALPHA, &m->alpha, 1);
}

static void lower_light(lower_ctx *l, const ast_node *b, npsoff_light *g) {
    g->name = copy_str(l, ast_block_name(b)->v.text);
    memcpy(g->color, npsoff_default.light_color, sizeof g->color);
    fill(g->ambient, 3, 0);
    memcpy(g->position, npsoff_default.light_position, sizeof g->position);
    memcpy(g->spot_direction, npsoff_default.light_spot_direction, sizeof g->spot_direction);
    g->spot_exponent = 0;
    /* The table gives this one in degrees (180: no spot), whatever the file's angle unit. */
    double degrees[BASE_COUNT];
    conv_defaults(degrees);
    g->spot_cutoff = conv_apply(npsoff_default.light_spot_cutoff, conv_dim_factor(DIM_ANGLE, degrees));
    nums(l, b, KW_COLOR, g->color, 3);
    nums(l, b, KW_AMBIENT, g->ambient, 3);
    nums(l, b, KW_POSITION, g->position, 4);
    nums(l, b, KW_SPOT_DIRECTION, g->spot_direction, 3);
    nums(l, b, KW_SPOT_EXPONENT, &g->spot_exponent, 1);
    nums(l, b, KW_SPOT_CUTOFF, &g->spot_cutoff, 1);
}

static void lower_lmodel(lower_ctx *l, const ast_node *b, npsoff_lmodel *m) {
    m->name = copy_str(l, ast_block_name(b)->v.text);
    memcpy(m->ambient, npsoff_default.lmodel_ambient, sizeof m->ambient);
    m->attenuation[0] = npsoff_default.lmodel_attenuation, m->attenuation[1] = 0, m->attenuation[2] = 0;
    nums(l, b, KW_AMBIENT, m->ambient, 3);
    nums(l, b, KW_ATTENUATION, m->attenuation, 2);
    nums(l, b, KW_ATTENUATION2, &m->attenuation[2], 1);
    m->local_viewer = yes(b, KW_LOCAL_VIEWER, false);
    m->two_side = yes(b, KW_TWO_SIDE, false);
}

static void lower_control(lower_ctx *l, const ast_node *b, npsoff_control *c) {
    c->name = copy_str(l, ast_block_name(b)->v.text);
    fill(c->translation, 3, 0), fill(c->rotation, 3, 0);
    nums(l, b, KW_TRANSLATION, c->translation, 3);
    nums(l, b, KW_ROTATION, c->rotation, 3);
    memcpy(c->translation_lower, c->translation, sizeof c->translation);
    memcpy(c->translation_upper, c->translation, sizeof c->translation);
    memcpy(c->rotation_lower, c->rotation, sizeof c->rotation);
    memcpy(c->rotation_upper, c->rotation, sizeof c->rotation);
    nums(l, b, KW_TRANSLATION_LOWER, c->translation_lower, 3);
    nums(l, b, KW_TRANSLATION_UPPER, c->translation_upper, 3);
    nums(l, b, KW_ROTATION_LOWER, c->rotation_lower, 3);
    nums(l, b, KW_ROTATION_UPPER, c->rotation_upper, 3);
}

/* Index of the definition called `name` in an array of structs whose first member is the
 * name, or NPSOFF_NONE. */
static uint32_t find_named(const void *array, size_t n, size_t stride, const char *name) {
    if (!name) return NPSOFF_NONE;
    for (size_t i = 0; i < n; i++) {
        const char *const *p = (const char *const *)(const void *)((const char *)array + i * stride);
        if (*p && strcmp(*p, name) == 0) return (uint32_t)i;
    }
    return NPSOFF_NONE;
}

/* The axis a key field names: its keyword says rotation or translation, its word which one. */
static npsoff_key_axis key_axis_of(const ast_node *key) {
    const lang_field *field = lang_field_find(KW_DEFMAPPING, key->kw);
    const char *w = key->args[0].v.text;
    npsoff_key_axis first = key->kw == KW_KEY_ROTATION ? NPSOFF_KEY_ROT_ROLL : NPSOFF_KEY_TRANS_X;
    for (uint8_t i = 0; i < field->slots[0].nwords; i++)
        if (strcmp(w, field->slots[0].words[i]) == 0) return (npsoff_key_axis)(first + i);
    return NPSOFF_KEY_NONE; /* the shape check admits only the words above */
}

/* Every key pose, in the order written, into the IR's one key array: value, origin, vector,
 * each number in SI by its slot's dimension.  Lint has seen to it that they share one axis. */
static void lower_keys(lower_ctx *l, const ast_node *b, npsoff_mapping *m) {
    npsoff_ir *ir = l->ir;
    m->key_axis = NPSOFF_KEY_NONE;
    m->first_key = (uint32_t)ir->nkeys;
    m->nkeys = 0;
    for (const ast_node *f = b->fields; f; f = f->next) {
        if ((f->kw != KW_KEY_ROTATION && f->kw != KW_KEY_TRANSLATION) || !f->ok) continue;
        const lang_field *field = lang_field_find(KW_DEFMAPPING, f->kw);
        double v[7];
        uint32_t k = 0;
        for (uint32_t i = 1; i < f->nargs && i < field->nslots && k < 7; i++)
            v[k++] = to_si(l, lang_kw_spelling(f->kw), &f->args[i], field->slots[i].dim);
        if (k != 7) continue;
        /* Lint saw the values increase as written; two that close can meet in SI. */
        if (m->nkeys > 0 && !(v[0] > ir->keys[ir->nkeys - 1].value))
            check_report(
                &l->cc->check, NPSOFF_RULE_BAD_KEYS, ast_arg_span(&f->args[1]),
                "key value %g is no longer above the key before it when converted to SI units (both are "
                "%.17g)",
                f->args[1].v.num, v[0]);
        npsoff_mapping_key *key = next_slot(ir->keys, &ir->nkeys, sizeof *ir->keys);
        key->value = v[0];
        set3(key->origin, v[1], v[2], v[3]);
        set3(key->vector, v[4], v[5], v[6]);
        if (m->nkeys++ == 0) m->key_axis = key_axis_of(f);
    }
    if (m->nkeys == 0) m->first_key = 0; /* a matrix mapping owns no keys: one way to say so */
}

static void lower_mapping(lower_ctx *l, const ast_node *b, npsoff_mapping *m) {
    npsoff_ir *ir = l->ir;
    m->name = copy_str(l, ast_block_name(b)->v.text);
    m->control = find_named(ir->controls, ir->ncontrols, sizeof *ir->controls, word(b, KW_OBJECT));
    m->force = find_named(ir->forces, ir->nforces, sizeof *ir->forces, word(b, KW_FORCE));
    fill(m->rot_to_force_origin, 9, 0), fill(m->rot_to_force_vector, 9, 0);
    fill(m->trans_to_force_origin, 9, 0), fill(m->trans_to_force_vector, 9, 0);
    nums(l, b, KW_ROT_TO_FORCE_ORIGIN, m->rot_to_force_origin, 9);
    nums(l, b, KW_ROT_TO_FORCE_VECTOR, m->rot_to_force_vector, 9);
    nums(l, b, KW_TRANS_TO_FORCE_ORIGIN, m->trans_to_force_origin, 9);
    nums(l, b, KW_TRANS_TO_FORCE_VECTOR, m->trans_to_force_vector, 9);
    lower_keys(l, b, m);
}

/* Sizes every definition array from the AST, so each is one allocation. */
static bool allocate_tables(lower_ctx *l) {
    size_t n[KW_COUNT] = {0};
    for (const ast_node *it = l->cc->check.file->items; it; it = it->next) {
        if (it->kind == NODE_BLOCK || it->kw == KW_DEFTEXTURE) n[it->kw]++;
        if (it->kw != KW_DEFMAPPING) continue;
        for (const ast_node *f = it->fields; f; f = f->next)
            if (f->kw == KW_KEY_ROTATION || f->kw == KW_KEY_TRANSLATION) n[f->kw]++;
    }
    npsoff_ir *ir = l->ir;
#define ALLOC(field, kw)                                                                                     \
    do {                                                                                                     \
        ir->field = arena_alloc_array(l->mem, n[kw] ? n[kw] : 1, sizeof *ir->field);                         \
        if (!ir->field) return false;                                                                        \
        memset(ir->field, 0, (n[kw] ? n[kw] : 1) * sizeof *ir->field);                                       \
    } while (0)
    ALLOC(forces, KW_DEFFORCE);
    ALLOC(global_forces, KW_DEFGLOBALFORCE);
    ALLOC(materials, KW_DEFMATERIAL);
    ALLOC(lights, KW_DEFLIGHT);
    ALLOC(lmodels, KW_DEFLMODEL);
    ALLOC(textures, KW_DEFTEXTURE);
    ALLOC(controls, KW_DEFCONTROL);
    ALLOC(mappings, KW_DEFMAPPING);
    ir->keys = arena_alloc_array(l->mem, n[KW_KEY_ROTATION] + n[KW_KEY_TRANSLATION] + 1, sizeof *ir->keys);
    if (!ir->keys) return false;
    ALLOC(meshes, KW_DEFPMESH);
    ir->primitives =
        arena_alloc_array(l->mem, n[KW_DEFCYLINDER] + n[KW_DEFCONE] + n[KW_DEFSPHERE] + n[KW_DEFBOX] + 1,
                          sizeof *ir->primitives);
    if (!ir->primitives) return false;
#undef ALLOC
    return true;
}

/* ---- geometry from blocks ---- */

static const irb_state *state_at(const compile_ctx *cc, const ast_node *block) {
    for (size_t i = 0; i < cc->nblock_states; i++)
        if (cc->block_states[i].block == block) return &cc->block_states[i].state;
    return NULL;
}

/* Applies a recorded drawing state to the builder before a block's polygons. */
static void apply_state(irb *g, const irb_state *s) {
    if (!s) return;
    irb_set_material(g, s->material);
    irb_set_texture(g, s->texture);
    irb_set_light(g, s->light);
    irb_set_lmodel(g, s->lmodel);
    irb_set_thresholds(g, s->break_threshold, s->bend_threshold);
}

static void lower_mesh(lower_ctx *l, const ast_node *b, uint32_t group) {
    const char *what = lang_kw_spelling(KW_VERTICES);
    const ast_node *v = ast_block_field(b, KW_VERTICES), *f = ast_block_field(b, KW_FACES);
    npsoff_mesh *m = &l->ir->meshes[group];
    m->name = copy_str(l, ast_block_name(b) ? ast_block_name(b)->v.text : NULL);
    irb *g = &l->cc->geometry;
    m->first_polygon = (uint32_t)g->npolys;
    if (!v || !f || !v->ok || !f->ok) return;
    uint32_t nv = (uint32_t)v->args[0].v.num;
    uint32_t p = 1;
    uint32_t nf = (uint32_t)f->args[0].v.num;
    for (uint32_t face = 0; face < nf; face++) {
        uint32_t k = (uint32_t)f->args[p].v.num;
        irb_begin(g);
        for (uint32_t j = 0; j < k; j++) {
            uint32_t idx = (uint32_t)f->args[p + 1 + j].v.num;
            if (idx >= nv) continue; /* reported as bad-index; the IR is not produced then */
            double pt[3] = {to_si(l, what, &v->args[1 + 3 * idx], DIM_LENGTH),
                            to_si(l, what, &v->args[2 + 3 * idx], DIM_LENGTH),
                            to_si(l, what, &v->args[3 + 3 * idx], DIM_LENGTH)};
            irb_corner(g, pt);
        }
        irb_end_polygon(g, NULL, NPSOFF_FROM_MESH, group, f->args[p].line);
        p += k + 1;
    }
    m->npolygons = (uint32_t)(g->npolys - m->first_polygon);
}

typedef struct emit_ctx {
    irb *g;
    uint32_t group;
    uint32_t line;
} emit_ctx;

static bool emit_polygon(void *user, const double (*corners)[3], uint32_t n) {
    emit_ctx *e = user;
    irb_begin(e->g);
    for (uint32_t i = 0; i < n; i++)
        irb_corner(e->g, corners[i]);
    irb_end_polygon(e->g, NULL, NPSOFF_FROM_PRIMITIVE, e->group, e->line);
    return !e->g->nomem;
}

static void lower_primitive(lower_ctx *l, const ast_node *b, const irb_state *st) {
    npsoff_ir *ir = l->ir;
    uint32_t index = (uint32_t)ir->nprimitives;
    npsoff_primitive *p = next_slot(ir->primitives, &ir->nprimitives, sizeof *p);
    memset(p, 0, sizeof *p);
    p->name = copy_str(l, ast_block_name(b) ? ast_block_name(b)->v.text : NULL);
    p->type = b->kw == KW_DEFCYLINDER ? NPSOFF_CYLINDER
              : b->kw == KW_DEFCONE   ? NPSOFF_CONE
              : b->kw == KW_DEFSPHERE ? NPSOFF_SPHERE
                                      : NPSOFF_BOX;
    memcpy(p->axis, npsoff_default.primitive_axis, sizeof p->axis);
    nums(l, b, KW_RADIUS, &p->radius, 1);
    nums(l, b, KW_HEIGHT, &p->height, 1);
    nums(l, b, KW_SIZE, p->size, 3);
    nums(l, b, KW_CENTER, p->center, 3);
    nums(l, b, KW_AXIS, p->axis, 3);
    nums(l, b, KW_ORIENTATION, p->orientation, 3);
    double q = p->type == NPSOFF_CYLINDER ? npsoff_default.cylinder_quality
               : p->type == NPSOFF_CONE   ? npsoff_default.cone_quality
               : p->type == NPSOFF_SPHERE ? npsoff_default.sphere_quality
                                          : npsoff_default.box_quality;
    nums(l, b, KW_QUALITY, &q, 1);
    p->quality = q > 1e6 ? 1000000u : (uint32_t)q; /* lint rejects more; see check_geometry */
    double alen = sqrt(p->axis[0] * p->axis[0] + p->axis[1] * p->axis[1] + p->axis[2] * p->axis[2]);
    if (alen > 0)
        for (int k = 0; k < 3; k++)
            p->axis[k] /= alen;
    p->break_threshold = st ? conv_apply(st->break_threshold, factor(l, DIM_PRESSURE)) : INFINITY;
    p->bend_threshold = st ? conv_apply(st->bend_threshold, factor(l, DIM_PRESSURE)) : INFINITY;
    p->material = p->texture = NPSOFF_NONE; /* resolved with the polygons' states */
    irb *g = &l->cc->geometry;
    p->first_polygon = (uint32_t)g->npolys;
    emit_ctx e = {g, index, b->kw_span.line};
    bool ok = false;
    switch (p->type) {
    case NPSOFF_CYLINDER:
        ok = mp_tessellate_cylinder(p->radius, p->height, p->center, p->axis, p->quality, emit_polygon, &e);
        break;
    case NPSOFF_CONE:
        ok = mp_tessellate_cone(p->radius, p->height, p->center, p->axis, p->quality, emit_polygon, &e);
        break;
    case NPSOFF_SPHERE: ok = mp_tessellate_sphere(p->radius, p->center, p->quality, emit_polygon, &e); break;
    case NPSOFF_BOX:
        ok = mp_tessellate_box(p->size, p->center, p->orientation, p->quality, emit_polygon, &e);
        break;
    }
    if (!ok) l->nomem = true;
    p->npolygons = (uint32_t)(g->npolys - p->first_polygon);
}

/* Polygons carry builder state indices until here: turn them into definition indices, and
 * thresholds into SI. */
/* The polygons' states resolved to table indices and SI thresholds, in chunks of polygons
 * (numbered tasks on the compile's threads: each polygon's result depends on its own state
 * only, so the chunks give the same bytes on any number of threads). */
enum { RESOLVE_CHUNK = 1 << 16 };

typedef struct resolve_work {
    const npsoff_ir *ir;
    irb *g;
    conv_factor pressure;
} resolve_work;

static void resolve_chunk(void *user, size_t task) {
    const resolve_work *w = user;
    const npsoff_ir *ir = w->ir;
    irb *g = w->g;
    size_t from = task * RESOLVE_CHUNK,
           to = from + RESOLVE_CHUNK < g->npolys ? from + RESOLVE_CHUNK : g->npolys;
    /* Polygons come in long runs under one state: resolve each state once per run. */
    uint32_t last = UINT32_MAX;
    npsoff_polygon resolved = {0};
    for (size_t i = from; i < to; i++) {
        npsoff_polygon *p = &g->polys[i];
        if (p->material != last) {
            last = p->material;
            const irb_state *s = irb_state_of(g, p->material);
            if (!s) continue;
            resolved.material = find_named(ir->materials, ir->nmaterials, sizeof *ir->materials, s->material);
            resolved.texture = find_named(ir->textures, ir->ntextures, sizeof *ir->textures, s->texture);
            resolved.light = find_named(ir->lights, ir->nlights, sizeof *ir->lights, s->light);
            resolved.lmodel = find_named(ir->lmodels, ir->nlmodels, sizeof *ir->lmodels, s->lmodel);
            resolved.break_threshold = conv_apply(s->break_threshold, w->pressure);
            resolved.bend_threshold = conv_apply(s->bend_threshold, w->pressure);
        }
        p->material = resolved.material;
        p->texture = resolved.texture;
        p->light = resolved.light;
        p->lmodel = resolved.lmodel;
        p->break_threshold = resolved.break_threshold;
        p->bend_threshold = resolved.bend_threshold;
    }
}

static void resolve_states(lower_ctx *l) {
    npsoff_ir *ir = l->ir;
    irb *g = &l->cc->geometry;
    resolve_work w = {ir, g, factor(l, DIM_PRESSURE)};
    unsigned threads = l->cc->check.options->threads;
    par_run((g->npolys + RESOLVE_CHUNK - 1) / RESOLVE_CHUNK, threads, resolve_chunk, &w);
    for (size_t i = 0; i < g->nlines; i++) {
        const irb_state *s = irb_state_of(g, g->lines[i].material);
        g->lines[i].material =
            s ? find_named(ir->materials, ir->nmaterials, sizeof *ir->materials, s->material) : NPSOFF_NONE;
    }
    for (size_t i = 0; i < ir->nprimitives; i++) {
        npsoff_primitive *p = &ir->primitives[i];
        if (p->npolygons) {
            p->material = g->polys[p->first_polygon].material;
            p->texture = g->polys[p->first_polygon].texture;
        }
    }
}

/* The thresholds of every setthreshold, converted once here to report what overflows or
 * underflows where it is written; the polygons' own are converted with their states. */
static void check_thresholds(lower_ctx *l) {
    for (const ast_node *it = l->cc->check.file->items; it; it = it->next)
        if (it->kw == KW_SETTHRESHOLD && it->ok && it->nargs >= 4) {
            to_si(l, "setthreshold", &it->args[1], DIM_PRESSURE);
            to_si(l, "setthreshold", &it->args[3], DIM_PRESSURE);
        }
}

/* A vertex of a defpoly or defline that overflowed or underflowed in SI: reported at the
 * first polygon or line that uses it (their statements are not kept). */
static void report_vertex(lower_ctx *l, const irb *g, size_t bad) {
    uint32_t line = 0;
    for (size_t i = 0; i < g->npolys && !line; i++)
        for (uint32_t k = 0; k < g->polys[i].count; k++)
            if (g->corners[g->polys[i].first + k] == bad) line = g->polys[i].line;
    for (size_t i = 0; i < g->nlines && !line; i++)
        for (uint32_t k = 0; k < g->lines[i].count; k++)
            if (g->corners[g->lines[i].first + k] == bad) line = g->lines[i].line;
    npsoff_span at = {line, line ? 1 : 0, line, line ? 1 : 0};
    const double *v = g->verts[bad];
    bool over = !isfinite(v[0]) || !isfinite(v[1]) || !isfinite(v[2]);
    check_report(&l->cc->check, over ? NPSOFF_RULE_NON_FINITE : NPSOFF_RULE_BAD_NUMBER, at,
                 "a vertex coordinate %s when converted to SI units (length)",
                 over ? "overflows a double" : "underflows to 0");
    npsoff_diags_hint(l->cc->check.sink, "check the coordinates and the unit of 'dimension'");
}

bool lower_ir(compile_ctx *cc, npsoff_ir *ir) {
    ir_internal *in = ir->internal;
    lower_ctx l = {cc, ir, &in->mem, {{{0, 0}}}, false};
    conv_table_init(&l.units, cc->units.base_to_si);
    const ast_file *file = cc->check.file;
    ir->path = copy_str(&l, file->path);
    if (!allocate_tables(&l)) return false;

    const ast_node *units = NULL, *physics = NULL;
    for (const ast_node *it = file->items; it; it = it->next) {
        if (it->kw == KW_DEFUNITS && !units) units = it;
        if (it->kw == KW_DEFPHYSICS && !physics) physics = it;
    }
    lower_units(&l, units);
    lower_physics(&l, physics);

    /* Definitions first (mappings refer to controls and forces), geometry after. */
    for (const ast_node *it = file->items; it; it = it->next) {
        switch (it->kw) {
        case KW_DEFFORCE: lower_force(&l, it, next_slot(ir->forces, &ir->nforces, sizeof *ir->forces)); break;
        case KW_DEFGLOBALFORCE:
            lower_global(&l, it,
                         next_slot(ir->global_forces, &ir->nglobal_forces, sizeof *ir->global_forces));
            break;
        case KW_DEFMATERIAL:
            lower_material(&l, it, next_slot(ir->materials, &ir->nmaterials, sizeof *ir->materials));
            break;
        case KW_DEFLIGHT: lower_light(&l, it, next_slot(ir->lights, &ir->nlights, sizeof *ir->lights)); break;
        case KW_DEFLMODEL:
            lower_lmodel(&l, it, next_slot(ir->lmodels, &ir->nlmodels, sizeof *ir->lmodels));
            break;
        case KW_DEFCONTROL:
            lower_control(&l, it, next_slot(ir->controls, &ir->ncontrols, sizeof *ir->controls));
            break;
        case KW_DEFTEXTURE: {
            npsoff_texture *t = next_slot(ir->textures, &ir->ntextures, sizeof *ir->textures);
            t->name = copy_str(&l, it->args[0].v.text);
            t->file = copy_str(&l, it->args[1].v.text);
            break;
        }
        default: break;
        }
    }
    for (const ast_node *it = file->items; it; it = it->next)
        if (it->kw == KW_DEFMAPPING)
            lower_mapping(&l, it, next_slot(ir->mappings, &ir->nmappings, sizeof *ir->mappings));

    /* The streamed polygons are in file units; meshes and primitives are added in SI. */
    check_thresholds(&l);
    irb *g = &cc->geometry;
    size_t bad = irb_scale(g, factor(&l, DIM_LENGTH));
    if (bad != SIZE_MAX) report_vertex(&l, g, bad);
    irb_state saved = g->current;
    for (const ast_node *it = file->items; it; it = it->next) {
        if (it->kind != NODE_BLOCK) continue;
        if (it->kw == KW_DEFPMESH) {
            apply_state(g, state_at(cc, it));
            lower_mesh(&l, it, (uint32_t)ir->nmeshes++);
        } else if (it->kw == KW_DEFCYLINDER || it->kw == KW_DEFCONE || it->kw == KW_DEFSPHERE ||
                   it->kw == KW_DEFBOX) {
            const irb_state *st = state_at(cc, it);
            apply_state(g, st);
            lower_primitive(&l, it, st);
        }
    }
    g->current = saved;
    resolve_states(&l);

    ir->vertices = g->verts;
    ir->nvertices = g->nverts;
    ir->corners = g->corners;
    ir->ncorners = g->ncorners;
    ir->polygons = g->polys;
    ir->npolygons = g->npolys;
    ir->lines = g->lines;
    ir->nlines = g->nlines;
    return !l.nomem && !g->nomem;
}
