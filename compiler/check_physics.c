/* check_physics.c - the values of physics, forces, global forces, materials, lights, lighting
 * models, thresholds, controls and mappings: bounds the right way round, initial values inside
 * them, unit directions, key poses that make a curve, and every number within the range its
 * field allows. */
#include <math.h>
#include <string.h>

#include "check.h"
#include "resolve.h"

/* A direction is a unit vector when its length is within this of 1 (six-decimal input). */
/* Angles in radians are decimal approximations of fractions of pi: 3.14159 is 179.99985 degrees.
 * Such a value this close to 90, 180 or a full turn is taken to mean it exactly. */
#define RADIAN_TOL_DEGREES 1e-3

static const char *const xyz[3] = {"X", "Y", "Z"};
static const char *const rgb[3] = {"R", "G", "B"};

/* The last occurrence of a field, if it is well formed (the last one is the one that counts). */
static const ast_node *good_field(const ast_node *block, lang_kw kw) {
    const ast_node *f = ast_block_field(block, kw);
    return f && f->ok ? f : NULL;
}

/* How far from an exact angle a value may be, in degrees. */
static double angle_tol(const check_ctx *c) {
    return c->units->angle_to_degrees == 1.0 ? 0.0 : RADIAN_TOL_DEGREES;
}

/* ---- single numbers ---- */

/* args[i] of f must lie in [lo, hi].  part names the component ("G", "linear factor"), or is
 * NULL for a field of one number. */
static void check_in(check_ctx *c, npsoff_rule rule, const ast_node *f, uint32_t i, const char *part,
                     double lo, double hi) {
    double v = f->args[i].v.num;
    if (v >= lo && v <= hi) return;
    if (part)
        check_report(c, rule, ast_arg_span(&f->args[i]), "'%s' %s is %g; it must be in [%g, %g]",
                     lang_kw_spelling(f->kw), part, v, lo, hi);
    else
        check_report(c, rule, ast_arg_span(&f->args[i]), "'%s' is %g; it must be in [%g, %g]",
                     lang_kw_spelling(f->kw), v, lo, hi);
}

/* args[i] of f must be positive (strict) or at least not negative. */
static void check_sign(check_ctx *c, npsoff_rule rule, const ast_node *f, uint32_t i, const char *part,
                       bool strict) {
    double v = f->args[i].v.num;
    if (strict ? v > 0 : v >= 0) return;
    const char *must = strict ? "it must be positive" : "it must not be negative";
    if (part)
        check_report(c, rule, ast_arg_span(&f->args[i]), "'%s' %s is %g; %s", lang_kw_spelling(f->kw), part,
                     v, must);
    else
        check_report(c, rule, ast_arg_span(&f->args[i]), "'%s' is %g; %s", lang_kw_spelling(f->kw), v, must);
}

static void field_sign(check_ctx *c, npsoff_rule rule, const ast_node *b, lang_kw kw, bool strict) {
    const ast_node *f = good_field(b, kw);
    if (f) check_sign(c, rule, f, 0, NULL, strict);
}

static void field_in(check_ctx *c, npsoff_rule rule, const ast_node *b, lang_kw kw, double lo, double hi) {
    const ast_node *f = good_field(b, kw);
    if (f) check_in(c, rule, f, 0, NULL, lo, hi);
}

/* An RGB triple with every component in [0, 1]. */
static void field_colour(check_ctx *c, const ast_node *b, lang_kw kw) {
    const ast_node *f = good_field(b, kw);
    for (uint32_t k = 0; f && k < 3; k++)
        check_in(c, NPSOFF_RULE_BAD_VALUE, f, k, rgb[k], 0, 1);
}

/* ---- directions ---- */

/* ---- bounds ---- */

/* Lower and upper bound triples: reports each component where lower > upper and marks it in
 * inverted[], so that the value checks skip a range that has no inside. */
static void bounds_inverted(check_ctx *c, const ast_node *lo, const ast_node *hi, bool inverted[3]) {
    for (uint32_t k = 0; k < 3; k++)
        inverted[k] = false;
    if (!lo || !hi) return;
    for (uint32_t k = 0; k < 3; k++) {
        double l = lo->args[k].v.num, h = hi->args[k].v.num;
        if (!(l > h)) continue;
        inverted[k] = true;
        check_report(c, NPSOFF_RULE_BOUNDS_INVERTED, check_args_span(lo, 0, 2),
                     "'%s' is above '%s' in %s: %g > %g", lang_kw_spelling(lo->kw), lang_kw_spelling(hi->kw),
                     xyz[k], l, h);
        npsoff_diags_note(c->sink, c->file->path, check_args_span(hi, 0, 2), "upper bound given here");
    }
}

/* The triple `value_kw` of block b (0 0 0 when the block leaves it out) against whichever bounds
 * are given; components marked in skip[] are not checked. */
static void check_within(check_ctx *c, npsoff_rule rule, const ast_node *b, lang_kw value_kw,
                         const ast_node *lo, const ast_node *hi, const bool skip[3]) {
    const ast_node *vf = ast_block_field(b, value_kw);
    if (vf && !vf->ok) return; /* written but malformed: already reported */
    const char *name = lang_kw_spelling(value_kw);
    for (uint32_t k = 0; k < 3; k++) {
        if (skip[k]) continue;
        double v = vf ? vf->args[k].v.num : 0.0;
        const ast_node *bound = NULL;
        const char *side = NULL;
        if (lo && v < lo->args[k].v.num) {
            bound = lo;
            side = "below";
        } else if (hi && v > hi->args[k].v.num) {
            bound = hi;
            side = "above";
        } else {
            continue;
        }
        double limit = bound->args[k].v.num;
        if (vf) {
            check_report(c, rule, ast_arg_span(&vf->args[k]), "'%s' %s is %g, %s '%s' %g", name, xyz[k], v,
                         side, lang_kw_spelling(bound->kw), limit);
            npsoff_diags_note(c->sink, c->file->path, ast_arg_span(&bound->args[k]), "%s bound given here",
                              bound == lo ? "lower" : "upper");
        } else {
            check_report(c, rule, ast_arg_span(&bound->args[k]), "the default '%s' %s of %g is %s '%s' %g",
                         name, xyz[k], v, side, lang_kw_spelling(bound->kw), limit);
        }
    }
}

/* ---- blocks ---- */

/* The contact fields (docs/contact.md): a friction that is not negative; polygons and planes
 * only on static objects (the runtime refuses them on a moving one: a moving mesh has no
 * inside, a moving plane no mass); a static object's velocities and motion bounds are never
 * used, so giving them is most likely a mistake. */
static void check_contact(check_ctx *c, const ast_node *b) {
    field_sign(c, NPSOFF_RULE_BAD_FRICTION, b, KW_FRICTION, false);
    const ast_node *shape = good_field(b, KW_COLLISION_SHAPE), *st = good_field(b, KW_STATIC);
    bool is_static = st && st->args[0].kind == ARG_YES;
    if (shape && !is_static) {
        const char *w = shape->args[0].v.text;
        if (strcmp(w, "polygons") == 0 || strcmp(w, "plane") == 0) {
            check_report(c, NPSOFF_RULE_SHAPE_NEEDS_STATIC, ast_arg_span(&shape->args[0]),
                         "'collision_shape %s' needs a static object: %s", w,
                         w[1] == 'o' ? "a moving mesh of polygons has no inside to push out of"
                                     : "a moving plane would have no mass");
            npsoff_diags_hint(c->sink,
                              st ? "write 'static yes', or give a moving object 'collision_shape hull'"
                                 : "add 'static yes', or give a moving object 'collision_shape hull'");
        }
    }
    if (!is_static) return;
    static const lang_kw motion[] = {
        KW_LINEAR,       KW_ANGULAR,       KW_LOCATION_LOWER, KW_LOCATION_UPPER,    KW_LINEAR_LOWER,
        KW_LINEAR_UPPER, KW_ANGULAR_LOWER, KW_ANGULAR_UPPER,  KW_ORIENTATION_LOWER, KW_ORIENTATION_UPPER};
    for (size_t k = 0; k < sizeof motion / sizeof *motion; k++) {
        const ast_node *f = good_field(b, motion[k]);
        if (!f) continue;
        bool zero = motion[k] == KW_LINEAR || motion[k] == KW_ANGULAR;
        for (uint32_t i = 0; zero && i < f->nargs; i++)
            zero = f->args[i].v.num == 0;
        if (zero) continue;
        check_report(c, NPSOFF_RULE_STATIC_MOTION, f->span,
                     "'%s' on a static object: it never moves, so the value is not used",
                     lang_kw_spelling(f->kw));
    }
}

static void check_defphysics(check_ctx *c, const ast_node *b) {
    bool inv[3], skip[3];

    /* Location bounds are offsets from the initial location, so 0 must lie inside them. */
    const ast_node *lo = good_field(b, KW_LOCATION_LOWER), *hi = good_field(b, KW_LOCATION_UPPER);
    bounds_inverted(c, lo, hi, inv);
    for (uint32_t k = 0; k < 3; k++) {
        if (inv[k]) continue;
        if (lo && lo->args[k].v.num > 0)
            check_report(c, NPSOFF_RULE_VALUE_OUT_OF_BOUNDS, ast_arg_span(&lo->args[k]),
                         "'location_lower' %s is %g: the bounds are relative to the initial "
                         "location, so lower bounds must be <= 0",
                         xyz[k], lo->args[k].v.num);
        if (hi && hi->args[k].v.num < 0)
            check_report(c, NPSOFF_RULE_VALUE_OUT_OF_BOUNDS, ast_arg_span(&hi->args[k]),
                         "'location_upper' %s is %g: the bounds are relative to the initial "
                         "location, so upper bounds must be >= 0",
                         xyz[k], hi->args[k].v.num);
    }

    /* A range of a full turn or more leaves that angle free (the paper writes 0 to 360). */
    lo = good_field(b, KW_ORIENTATION_LOWER);
    hi = good_field(b, KW_ORIENTATION_UPPER);
    bounds_inverted(c, lo, hi, inv);
    for (uint32_t k = 0; k < 3; k++) {
        skip[k] = inv[k];
        if (lo && hi &&
            (hi->args[k].v.num - lo->args[k].v.num) * c->units->angle_to_degrees >= 360.0 - angle_tol(c))
            skip[k] = true;
    }
    check_within(c, NPSOFF_RULE_VALUE_OUT_OF_BOUNDS, b, KW_ORIENTATION, lo, hi, skip);

    lo = good_field(b, KW_LINEAR_LOWER);
    hi = good_field(b, KW_LINEAR_UPPER);
    bounds_inverted(c, lo, hi, inv);
    check_within(c, NPSOFF_RULE_VALUE_OUT_OF_BOUNDS, b, KW_LINEAR, lo, hi, inv);

    lo = good_field(b, KW_ANGULAR_LOWER);
    hi = good_field(b, KW_ANGULAR_UPPER);
    bounds_inverted(c, lo, hi, inv);
    check_within(c, NPSOFF_RULE_VALUE_OUT_OF_BOUNDS, b, KW_ANGULAR, lo, hi, inv);

    field_sign(c, NPSOFF_RULE_BAD_MASS, b, KW_MASS_AMOUNT, true);
    field_sign(c, NPSOFF_RULE_BAD_MASS, b, KW_DENSITY, true);
    const ast_node *inertia = good_field(b, KW_INERTIA);
    static const char *const moments[3] = {"Ixx", "Iyy", "Izz"};
    for (uint32_t k = 0; inertia && k < 3; k++)
        check_sign(c, NPSOFF_RULE_BAD_MASS, inertia, k, moments[k], true);
    field_in(c, NPSOFF_RULE_BAD_ELASTICITY, b, KW_ELASTICITY, 0, 1);
    /* SISO-REF-010's fields: the country is 16 bits on the wire, every other one 8. */
    const ast_node *et = good_field(b, KW_DIS_ENTITY_TYPE);
    static const char *const et_parts[7] = {"kind",        "domain",   "country", "category",
                                            "subcategory", "specific", "extra"};
    for (uint32_t k = 0; et && k < 7; k++)
        check_in(c, NPSOFF_RULE_BAD_ENTITY_TYPE, et, k, et_parts[k], 0, k == 2 ? 65535 : 255);
    check_contact(c, b);
    field_sign(c, NPSOFF_RULE_BAD_VALUE, b, KW_BV_RADIUS, true);
    field_sign(c, NPSOFF_RULE_BAD_VALUE, b, KW_BV_LATITUDE, true);
    field_sign(c, NPSOFF_RULE_BAD_VALUE, b, KW_BV_LONGITUDE, true);
    field_sign(c, NPSOFF_RULE_BAD_VALUE, b, KW_BV_VERTICAL, true);

    /* A bend spring of zero stiffness would leave a bent polygon bent for ever: that is what
     * the break threshold is for, so zero is a mistake, not a setting.  Zero damping is an
     * undamped spring, which is allowed. */
    const ast_node *ks = good_field(b, KW_BEND_STIFFNESS);
    if (ks && ks->args[0].v.num == 0)
        check_report(c, NPSOFF_RULE_BAD_VALUE, ast_arg_span(&ks->args[0]),
                     "'bend_stiffness' is 0: a bent polygon's point of impact would never spring back; "
                     "give a positive stiffness, or leave it out to have it computed");
    else if (ks)
        check_sign(c, NPSOFF_RULE_BAD_VALUE, ks, 0, NULL, true);
    field_sign(c, NPSOFF_RULE_BAD_VALUE, b, KW_BEND_DAMPING, false);
}

static void check_defforce(check_ctx *c, const ast_node *b) {
    bool inv[3];
    /* A missing corner of the origin's range is the origin itself, so only given ones count. */
    const ast_node *lo = good_field(b, KW_FORCE_ORIGIN_LOW), *hi = good_field(b, KW_FORCE_ORIGIN_HIGH);
    bounds_inverted(c, lo, hi, inv);
    check_within(c, NPSOFF_RULE_ORIGIN_OUT_OF_RANGE, b, KW_FORCE_ORIGIN, lo, hi, inv);

    /* A negative lower constraint is fine: it is reverse thrust. */
    const ast_node *mc = good_field(b, KW_FORCE_MAGNITUDE_CONSTRAINTS);
    const ast_node *mag = ast_block_field(b, KW_FORCE_MAGNITUDE);
    if (mc) {
        double l = mc->args[0].v.num, h = mc->args[1].v.num;
        if (l > h) {
            check_report(c, NPSOFF_RULE_BOUNDS_INVERTED, check_args_span(mc, 0, 1),
                         "'force_magnitude_constraints' lower bound is above its upper bound: %g > %g", l, h);
        } else if (!mag || mag->ok) {
            double v = mag ? mag->args[0].v.num : 0.0;
            uint32_t side = v < l ? 0 : v > h ? 1 : 2;
            const char *word = side == 0 ? "below the lower" : "above the upper";
            if (side < 2 && mag) {
                check_report(c, NPSOFF_RULE_MAGNITUDE_OUT_OF_RANGE, ast_arg_span(&mag->args[0]),
                             "'force_magnitude' is %g, %s constraint %g", v, word, side ? h : l);
                npsoff_diags_note(c->sink, c->file->path, ast_arg_span(&mc->args[side]),
                                  "%s bound given here", side ? "upper" : "lower");
            } else if (side < 2) {
                check_report(c, NPSOFF_RULE_MAGNITUDE_OUT_OF_RANGE, ast_arg_span(&mc->args[side]),
                             "the default 'force_magnitude' of %g is %s constraint %g", v, word,
                             side ? h : l);
            }
        }
    }

    const ast_node *dir = good_field(b, KW_FORCE_DIRECTION);
    if (dir) check_direction(c, dir, true);
    field_sign(c, NPSOFF_RULE_BAD_VALUE, b, KW_FORCE_DURATION, true);
}

/* Which global force types each field acts on: a bit per type, in fields.def's word order. */
enum { GF_GRAVITY = 1, GF_CONSTANT = 2, GF_DRAG = 4 };

static void check_defglobalforce(check_ctx *c, const ast_node *b) {
    static const struct {
        lang_kw kw;
        unsigned types;
    } applies[] = {
        {KW_FORCE_DIRECTION, GF_GRAVITY | GF_CONSTANT},
        {KW_FORCE_MAGNITUDE, GF_CONSTANT},
        {KW_ACCELERATION, GF_GRAVITY},
        {KW_LINEAR_DRAG, GF_DRAG},
        {KW_QUADRATIC_DRAG, GF_DRAG},
    };
    const ast_node *tf = good_field(b, KW_FORCE_TYPE);
    const char *type = tf ? tf->args[0].v.text : NULL;
    unsigned bit = !type                           ? 0
                   : strcmp(type, "gravity") == 0  ? GF_GRAVITY
                   : strcmp(type, "constant") == 0 ? GF_CONSTANT
                   : strcmp(type, "drag") == 0     ? GF_DRAG
                                                   : 0;
    for (size_t i = 0; i < sizeof applies / sizeof applies[0]; i++) {
        const ast_node *f = good_field(b, applies[i].kw);
        if (!f) continue;
        if (bit && !(applies[i].types & bit)) {
            check_report(c, NPSOFF_RULE_BAD_VALUE, f->kw_span, "'%s' has no effect on a '%s' force",
                         lang_kw_spelling(f->kw), type);
            continue;
        }
        if (f->kw == KW_FORCE_DIRECTION)
            check_direction(c, f, true);
        else if (f->kw != KW_FORCE_MAGNITUDE)
            check_sign(c, NPSOFF_RULE_BAD_VALUE, f, 0, NULL, false);
    }
}

static void check_defmaterial(check_ctx *c, const ast_node *b) {
    field_colour(c, b, KW_EMISSION);
    field_colour(c, b, KW_AMBIENT);
    field_colour(c, b, KW_DIFFUSE);
    field_colour(c, b, KW_SPECULAR);
    field_in(c, NPSOFF_RULE_BAD_VALUE, b, KW_SHININESS, 0, 128);
    field_in(c, NPSOFF_RULE_BAD_VALUE, b, KW_ALPHA, 0, 1);
}

static void check_deflight(check_ctx *c, const ast_node *b) {
    field_colour(c, b, KW_COLOR);
    field_colour(c, b, KW_AMBIENT);
    field_in(c, NPSOFF_RULE_BAD_VALUE, b, KW_SPOT_EXPONENT, 0, 128);
    const ast_node *cut = good_field(b, KW_SPOT_CUTOFF);
    if (cut) {
        /* OpenGL's rule: a spot half-angle up to a right angle, or exactly 180 for no spot. */
        double v = cut->args[0].v.num, deg = v * c->units->angle_to_degrees, tol = angle_tol(c);
        bool ok = (deg >= -tol && deg <= 90.0 + tol) || fabs(deg - 180.0) <= tol;
        if (!ok && c->units->angle_to_degrees == 1.0)
            check_report(c, NPSOFF_RULE_BAD_VALUE, ast_arg_span(&cut->args[0]),
                         "'spot_cutoff' is %g; it must be in [0, 90] or 180", v);
        else if (!ok)
            check_report(c, NPSOFF_RULE_BAD_VALUE, ast_arg_span(&cut->args[0]),
                         "'spot_cutoff' is %g radians (%.4g degrees); it must be in [0, 90] degrees or 180",
                         v, deg);
    }
    const ast_node *dir = good_field(b, KW_SPOT_DIRECTION);
    if (dir) check_direction(c, dir, false); /* the renderer normalises it */
}

static void check_deflmodel(check_ctx *c, const ast_node *b) {
    field_colour(c, b, KW_AMBIENT);
    const ast_node *att = good_field(b, KW_ATTENUATION);
    if (att) {
        check_sign(c, NPSOFF_RULE_BAD_VALUE, att, 0, "constant factor", false);
        check_sign(c, NPSOFF_RULE_BAD_VALUE, att, 1, "linear factor", false);
    }
    field_sign(c, NPSOFF_RULE_BAD_VALUE, b, KW_ATTENUATION2, false);
}

static void check_defcontrol(check_ctx *c, const ast_node *b) {
    bool inv[3];
    /* A bound left out is the neutral itself, so only given bounds can exclude the neutral. */
    const ast_node *lo = good_field(b, KW_TRANSLATION_LOWER), *hi = good_field(b, KW_TRANSLATION_UPPER);
    bounds_inverted(c, lo, hi, inv);
    check_within(c, NPSOFF_RULE_VALUE_OUT_OF_BOUNDS, b, KW_TRANSLATION, lo, hi, inv);
    lo = good_field(b, KW_ROTATION_LOWER);
    hi = good_field(b, KW_ROTATION_UPPER);
    bounds_inverted(c, lo, hi, inv);
    check_within(c, NPSOFF_RULE_VALUE_OUT_OF_BOUNDS, b, KW_ROTATION, lo, hi, inv);
}

static bool is_key(lang_kw kw) { return kw == KW_KEY_ROTATION || kw == KW_KEY_TRANSLATION; }

static bool is_matrix(lang_kw kw) {
    return kw == KW_ROT_TO_FORCE_ORIGIN || kw == KW_ROT_TO_FORCE_VECTOR || kw == KW_TRANS_TO_FORCE_ORIGIN ||
           kw == KW_TRANS_TO_FORCE_VECTOR;
}

/* A key's keyword and axis word, "key_rotation pitch": what the axis checks point at. */
static npsoff_span key_head_span(const ast_node *key) {
    npsoff_span s = key->kw_span, e = ast_arg_span(&key->args[0]);
    s.end_line = e.end_line;
    s.end_col = e.end_col;
    return s;
}

/* Key poses are a piecewise-linear curve over one component of the control: every key on the
 * same axis, the values strictly increasing as written (so the curve is a function and needs
 * no sorting, which would hide a typing slip), and at least two of them.  Matrices and keys
 * are two ways to say one thing; a mapping uses one. */
static void check_defmapping(check_ctx *c, const ast_node *b) {
    const ast_arg *name = ast_block_name(b);
    const char *label = name ? name->v.text : "";
    const ast_node *first = NULL, *prev = NULL, *matrix = NULL;
    uint32_t nkeys = 0;
    for (const ast_node *f = b->fields; f; f = f->next) {
        if (is_matrix(f->kw) && !matrix) matrix = f;
        if (!is_key(f->kw)) continue;
        nkeys++; /* a malformed key still counts as written; it is only not compared */
        if (!f->ok) continue;
        if (!first) {
            first = prev = f;
            continue;
        }
        if (f->kw != first->kw || strcmp(f->args[0].v.text, first->args[0].v.text) != 0) {
            check_report(c, NPSOFF_RULE_BAD_KEYS, key_head_span(f),
                         "'%s %s' in mapping '%.60s', whose first key is '%s %s': all keys of one mapping "
                         "follow one axis",
                         lang_kw_spelling(f->kw), f->args[0].v.text, label, lang_kw_spelling(first->kw),
                         first->args[0].v.text);
            npsoff_diags_note(c->sink, c->file->path, key_head_span(first), "the first key is here");
            continue;
        }
        double v = f->args[1].v.num, before = prev->args[1].v.num;
        if (!(v > before)) {
            check_report(c, NPSOFF_RULE_BAD_KEYS, ast_arg_span(&f->args[1]),
                         "key value %g is not above the key before it, %g: the values of a mapping's keys "
                         "must increase strictly, in the order written",
                         v, before);
            npsoff_diags_note(c->sink, c->file->path, ast_arg_span(&prev->args[1]), "the key before");
        }
        prev = f;
    }
    if (nkeys == 1 && first) {
        check_report(c, NPSOFF_RULE_BAD_KEYS, key_head_span(first),
                     "mapping '%.60s' has only one key pose; interpolating needs at least two", label);
        npsoff_diags_hint(c->sink, "add a key at another value, or use the matrices");
    }
    if (nkeys > 0 && matrix) {
        const ast_node *key = first;
        for (const ast_node *f = b->fields; !key && f; f = f->next)
            if (is_key(f->kw)) key = f;
        check_report(c, NPSOFF_RULE_MIXED_MAPPING, matrix->kw_span,
                     "mapping '%.60s' has both key poses and '%s': a mapping gives one or the other", label,
                     lang_kw_spelling(matrix->kw));
        npsoff_diags_hint(c->sink, "split it into two mappings of the same force: their changes add up");
        npsoff_diags_note(c->sink, c->file->path, key->kw_span, "its first key pose is here");
    }
}

void check_physics(check_ctx *c) {
    bool physics_seen = false;
    for (const ast_node *n = c->file->items; n; n = n->next) {
        switch (n->kw) {
        case KW_DEFPHYSICS:
            /* A second defphysics is a duplicate (check_names says so); only the first counts. */
            if (!physics_seen) check_defphysics(c, n);
            physics_seen = true;
            break;
        case KW_DEFFORCE: check_defforce(c, n); break;
        case KW_DEFGLOBALFORCE: check_defglobalforce(c, n); break;
        case KW_DEFMATERIAL: check_defmaterial(c, n); break;
        case KW_DEFLIGHT: check_deflight(c, n); break;
        case KW_DEFLMODEL: check_deflmodel(c, n); break;
        case KW_DEFCONTROL: check_defcontrol(c, n); break;
        case KW_SETTHRESHOLD:
            if (n->ok) {
                check_sign(c, NPSOFF_RULE_BAD_VALUE, n, 1, "break threshold", false);
                check_sign(c, NPSOFF_RULE_BAD_VALUE, n, 3, "bend threshold", false);
            }
            break;
        case KW_DEFMAPPING: check_defmapping(c, n); break; /* its names: check_names */
        default: break;
        }
    }
}
