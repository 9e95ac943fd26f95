/* cmd_info.c - `offc info`: what the compiler knows about an object, all in SI, and which
 * values it computed rather than read. */
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "commands.h"
#include "exitcodes.h"
#include "input.h"
#include "npsoff/compiler.h"
#include "npsoff/defaults.h"
#include "npsoff/ir.h"
#include "render.h"

const char cmd_info_usage[] =
    "usage: offc info [--format=text|json] FILE...\n"
    "\n"
    "Compile each FILE and print what offc knows about the object, in SI units (metres,\n"
    "kilograms, newtons, seconds, radians): mass properties, bounding volumes, viewpoint, the\n"
    "initial state and the bounds of its motion, its forces with their constraints, its\n"
    "global forces with their parameters, its controls with their ranges and its mappings,\n"
    "and which values were computed rather than read.  Problems in a file are reported on\n"
    "stderr as 'offc lint' reports them.  A binary .offb file (known by its content) is\n"
    "loaded instead, and shows what its text showed, the computed markers and the name of\n"
    "that text included.  A FILE may be '-' (standard input) or a pipe, read once; a\n"
    "directory or a device is refused.  With several files, each is shown in turn (text: a\n"
    "blank line between them; json: one object per line); the exit status is the worst:\n"
    "1 when any had errors, 2 when one could not be read.\n"
    "\n"
    "What the values mean:\n"
    "  density     the density the object has: mass over the volume weighed (solids, and\n"
    "              1 cm shells for open geometry); 'computed' says which of the file's fields\n"
    "              it came from\n"
    "  inertia     the tensor about the centre of mass, object axes, as 'inertia' in a file\n"
    "              takes it: the diagonal the moments Ixx = integral of (y^2 + z^2) dm, ...,\n"
    "              the off-diagonal the tensor's entries Ixy = -(integral of x y dm), ...;\n"
    "              a product of inertia in the aerospace convention (+integral of x y dm)\n"
    "              has the opposite sign\n"
    "  primitives  weighed and bounded as their exact solids, drawn at their quality\n"
    "  nothing to weigh (no polygons, meshes or primitives): a solid sphere of the object's\n"
    "              density and mass stands in, and its inertia says so\n"
    "\n"
    "Options:\n"
    "  --format=FORMAT   text (default) or json\n"
    "  -h, --help        show this help\n";

/* Names of the computed bits, as info's "computed" list spells them. */
static const struct {
    uint32_t bit;
    const char *key;
} computed_keys[] = {
    {NPSOFF_COMPUTED_MASS, "mass"},
    {NPSOFF_COMPUTED_CENTER_OF_MASS, "center_of_mass"},
    {NPSOFF_COMPUTED_INERTIA, "inertia"},
    {NPSOFF_COMPUTED_BOUNDING_SPHERE, "bounding_sphere"},
    {NPSOFF_COMPUTED_BOUNDING_BOX, "bounding_box"},
    {NPSOFF_COMPUTED_VIEWPOINT, "viewpoint"},
    {NPSOFF_COMPUTED_ELASTICITY, "elasticity"},
    {NPSOFF_COMPUTED_DENSITY, "density"},
    {NPSOFF_COMPUTED_BEND_STIFFNESS, "bend_stiffness"},
    {NPSOFF_COMPUTED_BEND_DAMPING, "bend_damping"},
    {NPSOFF_COMPUTED_FRICTION, "friction"},
    {NPSOFF_COMPUTED_COLLISION_SHAPE, "collision_shape"},
};

static const char *const global_types[] = {"gravity", "constant", "drag"};
static const char *const key_axes[] = {"none", "roll", "yaw", "pitch", "x", "y", "z"};

/* Whether the object had nothing to weigh, so that a sphere stands in for its solid (the
 * compiler's rule, formats/npsoff.md section 7.2): no volume and no area. */
static bool stands_in(const npsoff_ir *ir) {
    return ir->physics.volume == 0 && ir->physics.surface_area == 0;
}

/* The stand-in sphere's radius: of its mass at its density. */
static double standin_radius(const npsoff_physics *p) { return npsoff_standin_radius(p->mass, p->density); }

static bool bounded3(const double lo[3], const double hi[3]) {
    for (int k = 0; k < 3; k++)
        if (lo[k] != -INFINITY || hi[k] != INFINITY) return true;
    return false;
}

static bool is_zero9(const double m[9]) {
    for (int i = 0; i < 9; i++)
        if (m[i] != 0) return false;
    return true;
}

static const char *control_name(const npsoff_ir *ir, uint32_t i) {
    return i < ir->ncontrols && ir->controls[i].name ? ir->controls[i].name : "?";
}

static const char *force_name(const npsoff_ir *ir, uint32_t i) {
    return i < ir->nforces && ir->forces[i].name ? ir->forces[i].name : "?";
}

/* ---- json ---- */

static void json_vec(const double *v, int n) {
    putchar('[');
    for (int i = 0; i < n; i++) {
        if (i) putchar(',');
        cli_json_number(stdout, v[i]);
    }
    putchar(']');
}

static void json_key(const char *key, bool first) {
    if (!first) putchar(',');
    cli_json_string(stdout, key);
    putchar(':');
}

static void json_bool(const char *key, bool v) {
    json_key(key, false);
    fputs(v ? "true" : "false", stdout);
}

/* Shown only when the file gives one: all 0 is DIS's "other", the default. */
static bool has_entity_type(const npsoff_physics *p) {
    for (int k = 0; k < 7; k++)
        if (p->dis_entity_type[k]) return true;
    return false;
}

static void json_num(const char *key, double v) {
    json_key(key, false);
    cli_json_number(stdout, v);
}

static void json_vkey(const char *key, const double *v, int n, bool first) {
    json_key(key, first);
    json_vec(v, n);
}

/* A pair of bounds, lower and upper; an unbounded component is null. */
static void json_bounds(const char *key, const double lo[3], const double hi[3]) {
    json_key(key, false);
    putchar('{');
    json_vkey("lower", lo, 3, true);
    json_vkey("upper", hi, 3, false);
    putchar('}');
}

static void json_force(const npsoff_force *f) {
    putchar('{');
    json_key("name", true), cli_json_string(stdout, f->name);
    json_key("type", false),
        cli_json_string(stdout, f->type == NPSOFF_DEFORMING ? "deforming" : "non-deforming");
    json_vkey("origin", f->origin, 3, false);
    json_vkey("origin_low", f->origin_low, 3, false);
    json_vkey("origin_high", f->origin_high, 3, false);
    json_vkey("direction", f->direction, 3, false);
    json_num("magnitude", f->magnitude);
    json_num("magnitude_low", f->magnitude_low);
    json_num("magnitude_high", f->magnitude_high);
    if (f->type == NPSOFF_DEFORMING) json_num("duration", f->duration);
    json_bool("asleep", f->asleep);
    putchar('}');
}

static void json_global(const npsoff_global_force *g) {
    putchar('{');
    json_key("name", true), cli_json_string(stdout, g->name);
    json_key("type", false), cli_json_string(stdout, global_types[g->type]);
    /* Only the parameters its type uses (the others are errors in a file). */
    if (g->type != NPSOFF_DRAG) json_vkey("direction", g->direction, 3, false);
    if (g->type == NPSOFF_GRAVITY) json_num("acceleration", g->acceleration);
    if (g->type == NPSOFF_CONSTANT) json_num("magnitude", g->magnitude);
    if (g->type == NPSOFF_DRAG)
        json_num("linear_drag", g->linear_drag), json_num("quadratic_drag", g->quadratic_drag);
    json_bool("asleep", g->asleep);
    putchar('}');
}

static void json_control(const npsoff_control *c) {
    putchar('{');
    json_key("name", true), cli_json_string(stdout, c->name);
    json_vkey("translation", c->translation, 3, false);
    json_vkey("translation_lower", c->translation_lower, 3, false);
    json_vkey("translation_upper", c->translation_upper, 3, false);
    json_vkey("rotation", c->rotation, 3, false);
    json_vkey("rotation_lower", c->rotation_lower, 3, false);
    json_vkey("rotation_upper", c->rotation_upper, 3, false);
    putchar('}');
}

static void json_mapping(const npsoff_ir *ir, const npsoff_mapping *m) {
    putchar('{');
    json_key("name", true), cli_json_string(stdout, m->name);
    json_key("control", false), cli_json_string(stdout, control_name(ir, m->control));
    json_key("force", false), cli_json_string(stdout, force_name(ir, m->force));
    if (m->key_axis == NPSOFF_KEY_NONE || m->nkeys == 0 || m->first_key + (size_t)m->nkeys > ir->nkeys) {
        json_vkey("rot_to_force_origin", m->rot_to_force_origin, 9, false);
        json_vkey("rot_to_force_vector", m->rot_to_force_vector, 9, false);
        json_vkey("trans_to_force_origin", m->trans_to_force_origin, 9, false);
        json_vkey("trans_to_force_vector", m->trans_to_force_vector, 9, false);
    } else {
        json_key("key_axis", false),
            cli_json_string(stdout, key_axes[m->key_axis <= NPSOFF_KEY_TRANS_Z ? m->key_axis : 0]);
        json_key("keys", false);
        putchar('[');
        for (uint32_t k = 0; k < m->nkeys; k++) {
            const npsoff_mapping_key *key = &ir->keys[m->first_key + k];
            printf("%s{", k ? "," : "");
            json_key("value", true), cli_json_number(stdout, key->value);
            json_vkey("origin", key->origin, 3, false);
            json_vkey("vector", key->vector, 3, false);
            putchar('}');
        }
        putchar(']');
    }
    putchar('}');
}

static void print_json(const npsoff_ir *ir, const char *path) {
    const npsoff_physics *p = &ir->physics;
    const npsoff_units *u = &ir->units;
    json_key("path", true), cli_json_string(stdout, path);
    json_key("name", false);
    if (ir->physics_name && ir->physics_name[0])
        cli_json_string(stdout, ir->physics_name);
    else
        fputs("null", stdout);
    printf(",\"units\":{");
    json_key("length", true), cli_json_string(stdout, u->length);
    json_key("force", false), cli_json_string(stdout, u->force);
    json_key("mass", false), cli_json_string(stdout, u->mass);
    json_key("angle", false), cli_json_string(stdout, u->angle);
    json_key("time", false), cli_json_string(stdout, u->time);
    json_bool("declared", u->declared);
    putchar('}');
    json_num("volume", p->volume);
    json_num("surface_area", p->surface_area);
    json_bool("closed", p->closed);
    json_num("mass", p->mass);
    json_num("density", p->density);
    json_vkey("center_of_mass", p->center_of_mass, 3, false);
    json_key("inertia", false);
    putchar('[');
    for (int i = 0; i < 3; i++) {
        if (i) putchar(',');
        json_vec(p->inertia[i], 3);
    }
    putchar(']');
    if (stands_in(ir)) {
        /* Nothing to weigh: the solid that stands in (its inertia, when computed, is its). */
        printf(",\"stand_in\":{");
        json_key("shape", true), cli_json_string(stdout, "sphere");
        json_num("radius", standin_radius(p));
        putchar('}');
    }
    printf(",\"bounding_sphere\":{");
    json_vkey("center", p->sphere_center, 3, true);
    json_num("radius", p->sphere_radius);
    printf("},\"bounding_box\":{");
    json_vkey("min", p->box_min, 3, true);
    json_vkey("max", p->box_max, 3, false);
    putchar('}');
    json_num("bv_longitude", p->bv_longitude);
    json_num("bv_vertical", p->bv_vertical);
    json_num("bv_latitude", p->bv_latitude);
    json_vkey("viewpoint", p->viewpoint, 3, false);
    json_num("elasticity", p->elasticity);
    if (has_entity_type(p)) {
        const uint16_t *t = p->dis_entity_type;
        printf(",\"dis_entity_type\":[%u,%u,%u,%u,%u,%u,%u]", t[0], t[1], t[2], t[3], t[4], t[5], t[6]);
    }
    const char *shape = npsoff_shape_name(p->collision_shape);
    printf(",\"collision_shape\":\"%s\"", shape ? shape : "none");
    json_num("friction", p->friction);
    printf(",\"static\":%s", p->is_static ? "true" : "false");
    /* Left out of the file, the bend spring is computed at run time for each bendable polygon
     * (the "computed" list says so, and bend_spring how): no number to show here. */
    if (!(p->computed & NPSOFF_COMPUTED_BEND_STIFFNESS)) json_num("bend_stiffness", p->bend_stiffness);
    if (!(p->computed & NPSOFF_COMPUTED_BEND_DAMPING)) json_num("bend_damping", p->bend_damping);
    if (p->computed & (NPSOFF_COMPUTED_BEND_STIFFNESS | NPSOFF_COMPUTED_BEND_DAMPING)) {
        printf(",\"bend_spring\":{");
        json_key("frequency", true), cli_json_number(stdout, npsoff_default.bend_frequency);
        json_num("damping_ratio", npsoff_default.bend_damping_ratio);
        putchar('}');
    }
    printf(",\"initial\":{");
    json_vkey("location", p->location, 3, true);
    json_vkey("orientation", p->orientation, 3, false);
    json_vkey("linear", p->linear, 3, false);
    json_vkey("angular", p->angular, 3, false);
    printf("},\"bounds\":{");
    json_key("location", true);
    printf("{");
    json_vkey("lower", p->location_lower, 3, true);
    json_vkey("upper", p->location_upper, 3, false);
    putchar('}');
    json_bounds("orientation", p->orientation_lower, p->orientation_upper);
    json_bounds("linear", p->linear_lower, p->linear_upper);
    json_bounds("angular", p->angular_lower, p->angular_upper);
    putchar('}');
    json_key("polygons", false), printf("%zu", ir->npolygons);
    json_key("vertices", false), printf("%zu", ir->nvertices);
    json_key("lines", false), printf("%zu", ir->nlines);
    json_key("primitives", false), printf("%zu", ir->nprimitives);
    json_key("materials", false), printf("%zu", ir->nmaterials);
    json_key("forces", false);
    putchar('[');
    for (size_t i = 0; i < ir->nforces; i++) {
        if (i) putchar(',');
        json_force(&ir->forces[i]);
    }
    putchar(']');
    json_key("global_forces", false);
    putchar('[');
    for (size_t i = 0; i < ir->nglobal_forces; i++) {
        if (i) putchar(',');
        json_global(&ir->global_forces[i]);
    }
    putchar(']');
    json_key("controls", false);
    putchar('[');
    for (size_t i = 0; i < ir->ncontrols; i++) {
        if (i) putchar(',');
        json_control(&ir->controls[i]);
    }
    putchar(']');
    json_key("mappings", false);
    putchar('[');
    for (size_t i = 0; i < ir->nmappings; i++) {
        if (i) putchar(',');
        json_mapping(ir, &ir->mappings[i]);
    }
    putchar(']');
    json_key("computed", false);
    putchar('[');
    bool first = true;
    for (size_t i = 0; i < sizeof computed_keys / sizeof computed_keys[0]; i++)
        if (p->computed & computed_keys[i].bit) {
            if (!first) putchar(',');
            cli_json_string(stdout, computed_keys[i].key);
            first = false;
        }
    putchar(']');
}

/* ---- text ---- */

static const char *mark(const npsoff_physics *p, uint32_t bit) {
    return p->computed & bit ? "  (computed)" : "";
}

/* "-inf" and "inf" for the open ends of a range. */
static void print_g(double v) {
    if (v == INFINITY)
        fputs("inf", stdout);
    else if (v == -INFINITY)
        fputs("-inf", stdout);
    else
        printf("%.6g", v);
}

/* The bounded components of a pair of bounds, "x [lo, hi]", or "none"; names[] the components. */
static void print_range3(const double lo[3], const double hi[3], const char *const names[3],
                         const char *unit) {
    bool any = false;
    for (int k = 0; k < 3; k++) {
        if (lo[k] == -INFINITY && hi[k] == INFINITY) continue;
        printf("%s%s [", any ? ", " : "", names[k]);
        print_g(lo[k]);
        fputs(", ", stdout);
        print_g(hi[k]);
        putchar(']');
        any = true;
    }
    printf(any ? " %s" : "unbounded", unit);
}

static void print_motion(const npsoff_physics *p) {
    static const char *const xyz[3] = {"x", "y", "z"}, *const rpy[3] = {"roll", "yaw", "pitch"};
    printf("  location         %.6g %.6g %.6g m\n", p->location[0], p->location[1], p->location[2]);
    printf("  orientation      %.6g %.6g %.6g rad (roll, yaw, pitch)\n", p->orientation[0], p->orientation[1],
           p->orientation[2]);
    printf("  linear velocity  %.6g %.6g %.6g m/s (object frame)\n", p->linear[0], p->linear[1],
           p->linear[2]);
    printf("  angular velocity %.6g %.6g %.6g rad/s (object frame)\n", p->angular[0], p->angular[1],
           p->angular[2]);
    bool loc = bounded3(p->location_lower, p->location_upper),
         ori = bounded3(p->orientation_lower, p->orientation_upper);
    bool lin = bounded3(p->linear_lower, p->linear_upper), ang = bounded3(p->angular_lower, p->angular_upper);
    if (!loc && !ori && !lin && !ang) {
        printf("  motion bounds    none\n");
        return;
    }
    const char *lead = "  motion bounds    ";
    if (loc) {
        printf("%slocation, from the initial one: ", lead);
        print_range3(p->location_lower, p->location_upper, xyz, "m");
        putchar('\n');
        lead = "                   ";
    }
    if (ori) {
        printf("%sorientation: ", lead);
        print_range3(p->orientation_lower, p->orientation_upper, rpy, "rad");
        putchar('\n');
        lead = "                   ";
    }
    if (lin) {
        printf("%slinear velocity: ", lead);
        print_range3(p->linear_lower, p->linear_upper, xyz, "m/s");
        putchar('\n');
        lead = "                   ";
    }
    if (ang) {
        printf("%sangular velocity: ", lead);
        print_range3(p->angular_lower, p->angular_upper, rpy, "rad/s");
        putchar('\n');
    }
}

static void print_forces(const npsoff_ir *ir) {
    if (ir->nforces) printf("  forces\n");
    for (size_t i = 0; i < ir->nforces; i++) {
        const npsoff_force *f = &ir->forces[i];
        printf("    %-20s %-13s origin %.6g %.6g %.6g m, direction %.6g %.6g %.6g, %.6g N%s\n", f->name,
               f->type == NPSOFF_DEFORMING ? "deforming" : "non-deforming", f->origin[0], f->origin[1],
               f->origin[2], f->direction[0], f->direction[1], f->direction[2], f->magnitude,
               f->asleep ? ", asleep" : "");
        bool moves = memcmp(f->origin_low, f->origin, sizeof f->origin) != 0 ||
                     memcmp(f->origin_high, f->origin, sizeof f->origin) != 0;
        bool limited = f->magnitude_low != -INFINITY || f->magnitude_high != INFINITY;
        printf("    %-20s origin ", "");
        if (moves)
            printf("within %.6g %.6g %.6g to %.6g %.6g %.6g m", f->origin_low[0], f->origin_low[1],
                   f->origin_low[2], f->origin_high[0], f->origin_high[1], f->origin_high[2]);
        else
            printf("fixed");
        printf(", magnitude ");
        if (limited) {
            print_g(f->magnitude_low);
            fputs(" to ", stdout);
            print_g(f->magnitude_high);
            fputs(" N", stdout);
        } else {
            fputs("unconstrained", stdout);
        }
        if (f->type == NPSOFF_DEFORMING) printf(", lasts %.6g s", f->duration);
        putchar('\n');
    }
}

static void print_globals(const npsoff_ir *ir) {
    if (ir->nglobal_forces) printf("  global forces\n");
    for (size_t i = 0; i < ir->nglobal_forces; i++) {
        const npsoff_global_force *g = &ir->global_forces[i];
        printf("    %-20s %-13s ", g->name, global_types[g->type]);
        switch (g->type) {
        case NPSOFF_GRAVITY:
            printf("%.6g m/s^2 along %.6g %.6g %.6g", g->acceleration, g->direction[0], g->direction[1],
                   g->direction[2]);
            break;
        case NPSOFF_CONSTANT:
            printf("%.6g N along %.6g %.6g %.6g", g->magnitude, g->direction[0], g->direction[1],
                   g->direction[2]);
            break;
        case NPSOFF_DRAG:
            printf("linear %.6g N s/m, quadratic %.6g N s^2/m^2", g->linear_drag, g->quadratic_drag);
            break;
        }
        printf("%s\n", g->asleep ? ", asleep" : "");
    }
}

/* One of a control's two parts: the neutral and its range, when it has one. */
static bool print_control_part(const char *what, const double v[3], const double lo[3], const double hi[3],
                               const char *unit, bool first) {
    bool zero = v[0] == 0 && v[1] == 0 && v[2] == 0;
    bool fixed = memcmp(lo, v, 3 * sizeof *v) == 0 && memcmp(hi, v, 3 * sizeof *v) == 0;
    if (zero && fixed) return first;
    printf("%s%s %.6g %.6g %.6g %s", first ? "" : "; ", what, v[0], v[1], v[2], unit);
    if (!fixed)
        printf(", from %.6g %.6g %.6g to %.6g %.6g %.6g %s", lo[0], lo[1], lo[2], hi[0], hi[1], hi[2], unit);
    return false;
}

static void print_controls(const npsoff_ir *ir) {
    if (ir->ncontrols) printf("  controls\n");
    for (size_t i = 0; i < ir->ncontrols; i++) {
        const npsoff_control *c = &ir->controls[i];
        printf("    %-20s ", c->name);
        bool first = print_control_part("translation", c->translation, c->translation_lower,
                                        c->translation_upper, "m", true);
        first =
            print_control_part("rotation", c->rotation, c->rotation_lower, c->rotation_upper, "rad", first);
        printf("%s\n", first ? "fixed at its neutral" : "");
    }
    if (ir->nmappings) printf("  mappings\n");
    for (size_t i = 0; i < ir->nmappings; i++) {
        const npsoff_mapping *m = &ir->mappings[i];
        printf("    %-20s %s -> %s: ", m->name, control_name(ir, m->control), force_name(ir, m->force));
        if (m->key_axis != NPSOFF_KEY_NONE && m->nkeys && m->first_key + (size_t)m->nkeys <= ir->nkeys) {
            bool rot = m->key_axis <= NPSOFF_KEY_ROT_PITCH;
            printf("%u key poses on %s, from %.6g to %.6g %s\n", m->nkeys, key_axes[m->key_axis],
                   ir->keys[m->first_key].value, ir->keys[m->first_key + m->nkeys - 1].value,
                   rot ? "rad" : "m");
            continue;
        }
        static const char *const names[4] = {"rot_to_force_origin", "rot_to_force_vector",
                                             "trans_to_force_origin", "trans_to_force_vector"};
        const double *mats[4] = {m->rot_to_force_origin, m->rot_to_force_vector, m->trans_to_force_origin,
                                 m->trans_to_force_vector};
        bool any = false;
        for (int k = 0; k < 4; k++)
            if (!is_zero9(mats[k])) printf("%s%s", any ? ", " : "matrices ", names[k]), any = true;
        printf("%s\n", any ? "" : "no effect (every matrix zero)");
    }
}

static void print_text(const npsoff_ir *ir, const char *path) {
    const npsoff_physics *p = &ir->physics;
    const npsoff_units *u = &ir->units;
    printf("%s\n", path);
    if (ir->physics_name && ir->physics_name[0]) printf("  name             %s\n", ir->physics_name);
    printf("  units            %s, %s, %s, %s, %s%s\n", u->length, u->force, u->mass, u->angle, u->time,
           u->declared ? "" : "  (none declared: SI assumed)");
    printf("  geometry         %zu polygons, %zu vertices, %zu lines, %zu primitives, %s\n", ir->npolygons,
           ir->nvertices, ir->nlines, ir->nprimitives, p->closed ? "closed" : "open");
    printf("  volume           %.6g m^3\n", p->volume);
    printf("  surface area     %.6g m^2\n", p->surface_area);
    /* The density the object has, and where it came from. */
    const char *from = !(p->computed & NPSOFF_COMPUTED_DENSITY) ? ""
                       : !(p->computed & NPSOFF_COMPUTED_MASS)
                           ? "  (computed: mass_amount over the volume weighed)"
                           : "  (computed: the default)";
    if (stands_in(ir) && (p->computed & NPSOFF_COMPUTED_DENSITY)) from = "  (computed: the default)";
    /* Stated with a stated mass, the density weighs nothing (the mass wins): say what the
     * object's is, when its volume is all solid. */
    char own[96] = "";
    if (!(p->computed & (NPSOFF_COMPUTED_DENSITY | NPSOFF_COMPUTED_MASS)) && p->closed && p->volume > 0 &&
        fabs(p->mass / p->volume - p->density) > 1e-9 * p->density)
        snprintf(own, sizeof own, "  (stated; mass_amount over the volume is %.6g)", p->mass / p->volume);
    printf("  density          %.6g kg/m^3%s%s\n", p->density, from, own);
    printf("  mass             %.6g kg%s\n", p->mass, mark(p, NPSOFF_COMPUTED_MASS));
    printf("  centre of mass   %.6g %.6g %.6g m%s\n", p->center_of_mass[0], p->center_of_mass[1],
           p->center_of_mass[2], mark(p, NPSOFF_COMPUTED_CENTER_OF_MASS));
    char how[96] = "";
    if (p->computed & NPSOFF_COMPUTED_INERTIA) {
        if (stands_in(ir))
            snprintf(how, sizeof how, "  (computed: nothing to weigh, a solid sphere of radius %.6g m)",
                     standin_radius(p));
        else
            snprintf(how, sizeof how, "  (computed)");
    }
    printf("  inertia          %12.6g %12.6g %12.6g kg m^2%s\n", p->inertia[0][0], p->inertia[0][1],
           p->inertia[0][2], how);
    for (int i = 1; i < 3; i++)
        printf("                   %12.6g %12.6g %12.6g\n", p->inertia[i][0], p->inertia[i][1],
               p->inertia[i][2]);
    printf("  bounding sphere  centre %.6g %.6g %.6g m, radius %.6g m%s\n", p->sphere_center[0],
           p->sphere_center[1], p->sphere_center[2], p->sphere_radius,
           mark(p, NPSOFF_COMPUTED_BOUNDING_SPHERE));
    printf("  bounding box     %.6g %.6g %.6g to %.6g %.6g %.6g m\n", p->box_min[0], p->box_min[1],
           p->box_min[2], p->box_max[0], p->box_max[1], p->box_max[2]);
    printf("  extents          longitude %.6g, vertical %.6g, latitude %.6g m\n", p->bv_longitude,
           p->bv_vertical, p->bv_latitude);
    printf("  viewpoint        %.6g %.6g %.6g m%s\n", p->viewpoint[0], p->viewpoint[1], p->viewpoint[2],
           mark(p, NPSOFF_COMPUTED_VIEWPOINT));
    printf("  elasticity       %.6g%s\n", p->elasticity, mark(p, NPSOFF_COMPUTED_ELASTICITY));
    if (has_entity_type(p)) {
        const uint16_t *t = p->dis_entity_type;
        printf("  dis entity type  %u:%u:%u:%u:%u:%u:%u "
               "(kind:domain:country:category:subcategory:specific:extra)\n",
               t[0], t[1], t[2], t[3], t[4], t[5], t[6]);
    }
    const char *shape = npsoff_shape_name(p->collision_shape);
    printf("  collision shape  %s%s\n", shape ? shape : "none", mark(p, NPSOFF_COMPUTED_COLLISION_SHAPE));
    printf("  friction         %.6g%s\n", p->friction, mark(p, NPSOFF_COMPUTED_FRICTION));
    printf("  static           %s\n", p->is_static ? "yes: it never moves" : "no");
    if (p->computed & NPSOFF_COMPUTED_BEND_STIFFNESS)
        printf("  bend stiffness   per polygon, critically damped at %g Hz  (computed)\n",
               npsoff_default.bend_frequency);
    else
        printf("  bend stiffness   %.6g N/m\n", p->bend_stiffness);
    if (p->computed & NPSOFF_COMPUTED_BEND_DAMPING)
        printf("  bend damping     per polygon, critical  (computed)\n");
    else
        printf("  bend damping     %.6g N s/m\n", p->bend_damping);
    print_motion(p);
    print_forces(ir);
    print_globals(ir);
    print_controls(ir);
    if (ir->nmaterials || ir->nlights || ir->ntextures || ir->ncontrols || ir->nmappings)
        printf("  definitions      %zu materials, %zu lights, %zu light models, %zu textures, %zu controls, "
               "%zu mappings\n",
               ir->nmaterials, ir->nlights, ir->nlmodels, ir->ntextures, ir->ncontrols, ir->nmappings);
}

/* Reads one file (text compiled, .offb loaded, through the command line's one reader),
 * reports its problems on stderr as lint does, and prints what it holds.  Returns the exit
 * status for this file. */
static int info_file(const char *path, bool json) {
    cli_input in;
    char why[PATH_MAX + 256];
    if (!cli_input_open(&in, path, CLI_INPUT_STREAM_MAX, why, sizeof why)) {
        fprintf(stderr, "offc: %s\n", why);
        return CLI_EXIT_USAGE;
    }
    npsoff_diags *sink = npsoff_diags_new(0);
    if (!sink) {
        cli_input_close(&in);
        fprintf(stderr, "offc: out of memory\n");
        return CLI_EXIT_USAGE;
    }
    npsoff_ir *ir = NULL;
    npsoff_status st = cli_input_compile(&in, NULL, sink, &ir, why, sizeof why);
    if (st == NPSOFF_ERR_IO || st == NPSOFF_ERR_NOMEM || st == NPSOFF_ERR_ARGUMENT) {
        if (st == NPSOFF_ERR_IO)
            fprintf(stderr, "offc: %s\n", why);
        else
            fprintf(stderr, "offc: cannot read '%s': %s\n", in.name, npsoff_status_string(st));
        npsoff_diags_free(sink);
        cli_input_close(&in);
        return CLI_EXIT_USAGE;
    }
    if (npsoff_diags_count(sink)) {
        /* Problems go to stderr exactly as lint shows them; warnings do not stop info. */
        cli_render r;
        cli_render_options ro = {CLI_FORMAT_TEXT, false, false, true};
        size_t size;
        const void *source = cli_input_source(&in, &size);
        cli_render_begin(&r, &ro);
        cli_render_file(&r, in.name, sink, source, size);
        cli_render_end(&r);
    }
    npsoff_diags_free(sink);
    if (!ir) {
        cli_input_close(&in);
        return CLI_EXIT_ERRORS;
    }
    /* A loaded .offb names the text it was compiled from, as that text's own info does. */
    const char *shown = ir->path && ir->path[0] ? ir->path : in.name;
    if (json) {
        putchar('{');
        print_json(ir, shown);
        puts("}");
    } else {
        print_text(ir, shown);
    }
    npsoff_ir_free(ir);
    cli_input_close(&in);
    return CLI_EXIT_OK;
}

int cmd_info(int argc, char **argv) {
    bool json = false;
    int nfiles = 0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--format=json") == 0 ||
            (strcmp(argv[i], "--format") == 0 && i + 1 < argc && strcmp(argv[i + 1], "json") == 0 && ++i)) {
            json = true;
        } else if (strcmp(argv[i], "--format=text") == 0 ||
                   (strcmp(argv[i], "--format") == 0 && i + 1 < argc && strcmp(argv[i + 1], "text") == 0 &&
                    ++i)) {
            json = false;
        } else if (argv[i][0] == '-' && argv[i][1] != '\0') {
            fprintf(stderr, "offc: unknown option '%s'\nTry 'offc info --help' for more information.\n",
                    argv[i]);
            return CLI_EXIT_USAGE;
        } else {
            nfiles++;
        }
    }
    if (!nfiles) {
        fputs(cmd_info_usage, stderr);
        return CLI_EXIT_USAGE;
    }
    /* Each file in turn, as lint takes them; the worst status wins. */
    int status = CLI_EXIT_OK, shown = 0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--format") == 0) {
            i++;
            continue;
        }
        if (argv[i][0] == '-' && argv[i][1] != '\0') continue;
        if (shown++ && !json) putchar('\n');
        fflush(stdout);
        int st = info_file(argv[i], json);
        fflush(stdout);
        if (st > status) status = st;
    }
    return status;
}
