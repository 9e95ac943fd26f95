/* defaults.c - what the author left out, computed from the geometry: mass, centre of mass,
 * inertia, bounding volumes, viewpoint, elasticity (and the bend spring marked for the runtime
 * to compute); and the lint rules that compare what the author gave with what the geometry
 * says. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "../common/alloc.h"
#include "../common/inertia.h"
#include "compile.h"
#include "massprops.h"

/* Open geometry gets a thin-shell model: a skin this thick, of the object's density. */
static const double SHELL_THICKNESS = 0.01;   /* metres */
static const double DEFAULT_DENSITY = 1000;   /* kg/m^3: water, as good a guess as any */
static const double DEFAULT_ELASTICITY = 0.5;

typedef struct defaults_ctx {
    compile_ctx *cc;
    npsoff_ir *ir;
    const ast_node *physics;
    double radius;     /* the geometry's bounding sphere, whatever bv_radius says */
} defaults_ctx;

/* Whole-object findings point at the line of the polygon they concern (0: the whole file). */
static npsoff_span line_span(uint32_t line) {
    npsoff_span at = {line, line ? 1 : 0, line, line ? 1 : 0};
    return at;
}

/* The span of a physics field, for diagnostics about given values. */
static npsoff_span field_span(const defaults_ctx *d, lang_kw kw) {
    const ast_node *f = d->physics ? ast_block_field(d->physics, kw) : NULL;
    npsoff_span none = {0, 0, 0, 0};
    return f ? f->span : none;
}

static void note_computed(defaults_ctx *d, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* With --verbose, lint says what it computed: a note about the whole file. */
static void note_computed(defaults_ctx *d, const char *fmt, ...) {
    if (!d->cc->check.options->verbose) return;
    char buf[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    npsoff_span whole = {0, 0, 0, 0};
    npsoff_diags_add(d->cc->check.sink, NPSOFF_SEV_NOTE, NPSOFF_RULE_COMPUTED_VALUE, d->cc->check.file->path, whole,
                     "%s", buf);
}

/* Mass properties of one polygon set (polygons [first, first + n)), as a solid when closed and
 * as a shell otherwise.  *is_solid says which; returns false when memory runs out. */
static bool polygon_set(defaults_ctx *d, size_t first, size_t n, const char *solid_name, bool plural,
                        mp_props *out, bool *is_solid, double *volume, double *area) {
    char what[160];
    snprintf(what, sizeof what, "%s %s", solid_name, plural ? "do not" : "does not");
    npsoff_ir *ir = d->ir;
    uint32_t *starts = offc_malloc(n * sizeof *starts), *counts = offc_malloc(n * sizeof *counts);
    if (!starts || !counts) {
        offc_free(starts);
        offc_free(counts);
        return false;
    }
    for (size_t i = 0; i < n; i++) {
        starts[i] = ir->polygons[first + i].first;
        counts[i] = ir->polygons[first + i].count;
    }
    mp_mesh mesh = {(const double (*)[3])ir->vertices, ir->nvertices, ir->corners, starts, counts, n};
    mp_solid s;
    bool ok = mp_analyse(&mesh, &s);
    offc_free(starts);
    offc_free(counts);
    if (!ok) return false;
    *area = s.area;
    if (s.closure == MP_CLOSED && s.volume != 0) {
        *out = s.solid;
        *volume = fabs(s.volume);
        *is_solid = true;
        if (s.volume < 0) {
            /* Wound inside out: the integrals all carry the wrong sign. */
            mp_scale(out, -1);
            check_report(&d->cc->check, NPSOFF_RULE_INSIDE_OUT, line_span(ir->polygons[first].line),
                   "%s: the surface encloses a negative volume (%g m^3), so its polygons face inward", solid_name,
                   s.volume);
            npsoff_diags_hint(d->cc->check.sink, "list each polygon's vertices counter-clockwise as seen from outside");
        }
        return true;
    }
    if (s.closure == MP_CLOSED) {
        /* Closed but enclosing nothing: a sheet modelled front and back. */
        check_report(&d->cc->check, NPSOFF_RULE_OPEN_GEOMETRY, line_span(ir->polygons[first].line), "%s: the surface is closed but encloses no volume",
               solid_name);
        npsoff_diags_hint(d->cc->check.sink, "a flat, two-sided surface has no inside; mass properties use a %g m "
                                             "thin shell over it", SHELL_THICKNESS);
        *out = s.shell;
        mp_scale(out, SHELL_THICKNESS);
        *volume = 0;
        *is_solid = false;
        return true;
    }
    const npsoff_polygon *bad = &ir->polygons[first + s.bad_poly];
    const double *a = ir->vertices[s.bad_edge[0]], *b = ir->vertices[s.bad_edge[1]];
    static const char *why[] = {"", "is used by only one polygon (the surface has a hole)",
                                "is shared by more than two polygons", "is traversed twice in the same direction (a polygon is flipped)"};
    check_report(&d->cc->check, NPSOFF_RULE_OPEN_GEOMETRY, line_span(bad->line),
           "%s form a closed surface: the edge from (%g, %g, %g) to (%g, %g, %g) %s", what, a[0], a[1], a[2], b[0], b[1],
           b[2], why[s.closure]);
    npsoff_diags_hint(d->cc->check.sink, "mass properties use a %g m thin shell over its surface instead; give "
                                         "'mass_amount' and 'inertia' for exact values", SHELL_THICKNESS);
    *out = s.shell;
    mp_scale(out, SHELL_THICKNESS);
    *volume = 0;
    *is_solid = false;
    return true;
}

static double polygon_area(const npsoff_ir *ir, const npsoff_polygon *p) {
    double n[3] = {0, 0, 0};
    for (uint32_t i = 0; i < p->count; i++) {
        const double *a = ir->vertices[ir->corners[p->first + i]];
        const double *b = ir->vertices[ir->corners[p->first + (i + 1) % p->count]];
        n[0] += (a[1] - b[1]) * (a[2] + b[2]);
        n[1] += (a[2] - b[2]) * (a[0] + b[0]);
        n[2] += (a[0] - b[0]) * (a[1] + b[1]);
    }
    return 0.5 * sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
}

/* Adds one piece to the body so far (parallel-axis theorem). */
static void accumulate(mp_props *acc, bool *have, const mp_props *part) {
    if (!*have) {
        *acc = *part;
        *have = true;
        return;
    }
    mp_props both[2] = {*acc, *part};
    mp_combine(both, 2, acc);
}

static void primitive_props(const npsoff_primitive *p, mp_props *out) {
    switch (p->type) {
    case NPSOFF_CYLINDER: mp_cylinder(p->radius, p->height, p->center, p->axis, out); break;
    case NPSOFF_CONE: mp_cone(p->radius, p->height, p->center, p->axis, out); break;
    case NPSOFF_SPHERE: mp_sphere(p->radius, p->center, out); break;
    case NPSOFF_BOX: mp_box(p->size, p->center, p->orientation, out); break;
    }
}

/* Inertia a body can have: positive principal moments that satisfy the triangle inequality
 * (no moment exceeds the sum of the other two), i.e. a positive definite tensor whose mass
 * distribution is real.  The rule is common/inertia.h's, which the runtime applies too: a
 * stated tensor must pass it outright (what passes here the runtime accepts); a computed one
 * may be degenerate (the geometry of a line-like body), which only the runtime refuses. */
static bool inertia_possible(const npsoff_physics *ph, bool computed) {
    double t[3][3];
    memcpy(t, ph->inertia, sizeof t); /* (a copy: GCC's -Wstringop-overflow misreads the member) */
    offc_inertia_verdict v = offc_inertia_check((const double(*)[3])t, OFFC_INERTIA_TOLERANCE, NULL);
    return computed ? !offc_inertia_impossible(v) : v == OFFC_INERTIA_OK;
}

/* The inertia of props (about its own centre of mass) moved to point p: parallel axes. */
static void shift_inertia(const mp_props *props, const double p[3], double out[3][3]) {
    double dvec[3] = {p[0] - props->com[0], p[1] - props->com[1], p[2] - props->com[2]};
    double d2 = dvec[0] * dvec[0] + dvec[1] * dvec[1] + dvec[2] * dvec[2];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            out[i][j] = props->inertia[i][j] + props->mass * ((i == j ? d2 : 0) - dvec[i] * dvec[j]);
}

static void mass_properties(defaults_ctx *d, bool *ok) {
    npsoff_ir *ir = d->ir;
    npsoff_physics *ph = &ir->physics;
    double volume = 0, area = 0;
    bool closed = true, have = false;
    mp_props acc = {0}, part;

    /* The defpoly polygons come first in the IR and form one polygon set; each mesh is one. */
    size_t ndefpoly = 0;
    while (ndefpoly < ir->npolygons && ir->polygons[ndefpoly].source == NPSOFF_FROM_DEFPOLY) ndefpoly++;
    for (size_t m = 0; m <= ir->nmeshes; m++) {
        size_t first = m == 0 ? 0 : ir->meshes[m - 1].first_polygon;
        size_t n = m == 0 ? ndefpoly : ir->meshes[m - 1].npolygons;
        if (n == 0) continue;
        char name[128];
        if (m == 0) snprintf(name, sizeof name, "the object's polygons");
        else if (ir->meshes[m - 1].name) snprintf(name, sizeof name, "mesh '%s'", ir->meshes[m - 1].name);
        else snprintf(name, sizeof name, "mesh %zu", m);
        bool solid;
        double v, a;
        if (!polygon_set(d, first, n, name, m == 0, &part, &solid, &v, &a)) {
            *ok = false;
            return;
        }
        closed &= solid;
        volume += v;
        area += a;
        accumulate(&acc, &have, &part);
    }
    for (size_t i = 0; i < ir->nprimitives; i++) {
        const npsoff_primitive *p = &ir->primitives[i];
        primitive_props(p, &part);
        volume += part.mass;
        /* The exact shape gives the mass; its surface area comes from the tessellation. */
        for (uint32_t k = 0; k < p->npolygons; k++) area += polygon_area(ir, &ir->polygons[p->first_polygon + k]);
        accumulate(&acc, &have, &part);
    }
    ph->volume = volume;
    ph->surface_area = area;
    ph->closed = closed;

    bool density_given = !isnan(ph->density);
    if (!density_given) {
        ph->density = DEFAULT_DENSITY;
        ph->computed |= NPSOFF_COMPUTED_DENSITY;
    }
    bool mass_given = !isnan(ph->mass);
    if (!have || !(acc.mass > 0)) {
        /* Nothing to integrate: keep what was given, and say what is unknown. */
        if (!mass_given) {
            ph->mass = 0;
            ph->computed |= NPSOFF_COMPUTED_MASS;
            /* Only an object meant to move needs a mass: one with physics or forces. */
            if (d->physics || ir->nforces)
                check_report(&d->cc->check, NPSOFF_RULE_NO_MASS, line_span(0),
                       "the object has physics but no solid geometry and no 'mass_amount': its mass is unknown");
        }
        if (isnan(ph->center_of_mass[0])) {
            memset(ph->center_of_mass, 0, sizeof ph->center_of_mass);
            ph->computed |= NPSOFF_COMPUTED_CENTER_OF_MASS;
        }
        if (isnan(ph->inertia[0][0])) {
            memset(ph->inertia, 0, sizeof ph->inertia);
            ph->computed |= NPSOFF_COMPUTED_INERTIA;
        }
        return;
    }
    /* Scale the unit-density body to the given mass, or by the density. */
    mp_props body = acc;
    mp_scale(&body, mass_given ? ph->mass / acc.mass : ph->density);
    if (!mass_given) {
        ph->mass = body.mass;
        ph->computed |= NPSOFF_COMPUTED_MASS;
        note_computed(d, "mass computed from the geometry: %g kg (%g m^3 at %g kg/m^3)", ph->mass, volume, ph->density);
    }
    double radius = d->radius;
    if (isnan(ph->center_of_mass[0])) {
        memcpy(ph->center_of_mass, body.com, sizeof body.com);
        ph->computed |= NPSOFF_COMPUTED_CENTER_OF_MASS;
        note_computed(d, "centre of mass computed from the geometry: (%g, %g, %g) m", body.com[0], body.com[1],
                      body.com[2]);
    } else {
        double dx = ph->center_of_mass[0] - body.com[0], dy = ph->center_of_mass[1] - body.com[1],
               dz = ph->center_of_mass[2] - body.com[2];
        double dist = sqrt(dx * dx + dy * dy + dz * dz);
        if (dist > 0.1 * radius) {
            npsoff_span at = field_span(d, KW_MASS_CENTER);
            npsoff_diags_add(d->cc->check.sink, NPSOFF_SEV_WARNING, NPSOFF_RULE_MASS_CENTER_MISMATCH,
                             d->cc->check.file->path, at,
                             "'mass_center' is %g m from the geometry's centre of mass (%g, %g, %g)", dist, body.com[0],
                             body.com[1], body.com[2]);
            npsoff_diags_hint(d->cc->check.sink, "a uniform object of this shape balances there; check the value or its units");
        }
    }
    if (isnan(ph->inertia[0][0])) {
        shift_inertia(&body, ph->center_of_mass, ph->inertia);
        ph->computed |= NPSOFF_COMPUTED_INERTIA;
        if (!inertia_possible(ph, true)) {
            check_report(&d->cc->check, NPSOFF_RULE_IMPOSSIBLE_INERTIA, line_span(0),
                   "the computed inertia (%g, %g, %g) is not physically possible; the geometry is inconsistent",
                   ph->inertia[0][0], ph->inertia[1][1], ph->inertia[2][2]);
        }
        note_computed(d, "inertia computed from the geometry: Ixx %g, Iyy %g, Izz %g kg m^2", ph->inertia[0][0],
                      ph->inertia[1][1], ph->inertia[2][2]);
    }
}

static void check_given_inertia(defaults_ctx *d) {
    npsoff_physics *ph = &d->ir->physics;
    if (ph->computed & NPSOFF_COMPUTED_INERTIA) return;
    if (inertia_possible(ph, false)) return;
    npsoff_span at = field_span(d, KW_INERTIA);
    npsoff_diags_add(d->cc->check.sink, NPSOFF_SEV_ERROR, NPSOFF_RULE_IMPOSSIBLE_INERTIA, d->cc->check.file->path, at,
                     "'inertia' is not physically possible: the moments (%g, %g, %g) must be positive, none larger "
                     "than the sum of the other two, and the tensor positive definite",
                     ph->inertia[0][0], ph->inertia[1][1], ph->inertia[2][2]);
}

static void bounds(defaults_ctx *d) {
    npsoff_ir *ir = d->ir;
    npsoff_physics *ph = &ir->physics;
    double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
    for (size_t i = 0; i < ir->nvertices; i++)
        for (int k = 0; k < 3; k++) {
            double v = ir->vertices[i][k];
            if (i == 0 || v < lo[k]) lo[k] = v;
            if (i == 0 || v > hi[k]) hi[k] = v;
        }
    memcpy(ph->box_min, lo, sizeof lo);
    memcpy(ph->box_max, hi, sizeof hi);
    ph->computed |= NPSOFF_COMPUTED_BOUNDING_BOX;
    double radius;
    mp_bounding_sphere((const double (*)[3])ir->vertices, ir->nvertices, ph->sphere_center, &radius);
    d->radius = radius;
    const double slack = 1e-9;
    if (isnan(ph->sphere_radius)) {
        ph->sphere_radius = radius;
        ph->computed |= NPSOFF_COMPUTED_BOUNDING_SPHERE;
    } else if (ph->sphere_radius < radius * (1 - slack) && ir->nvertices) {
        npsoff_diags_add(d->cc->check.sink, NPSOFF_SEV_WARNING, NPSOFF_RULE_BOUNDS_TOO_SMALL, d->cc->check.file->path,
                         field_span(d, KW_BV_RADIUS), "'bv_radius' %g is smaller than the geometry's bounding sphere (%g m)",
                         ph->sphere_radius, radius);
    }
    static const struct { lang_kw kw; int axis; const char *name; } extents[] = {
        {KW_BV_LONGITUDE, 0, "bv_longitude"}, {KW_BV_VERTICAL, 1, "bv_vertical"}, {KW_BV_LATITUDE, 2, "bv_latitude"}};
    for (size_t e = 0; e < 3; e++) {
        double *slot = extents[e].axis == 0 ? &ph->bv_longitude : extents[e].axis == 1 ? &ph->bv_vertical : &ph->bv_latitude;
        double size = hi[extents[e].axis] - lo[extents[e].axis];
        if (isnan(*slot)) {
            *slot = size;
        } else if (*slot < size * (1 - slack)) {
            npsoff_diags_add(d->cc->check.sink, NPSOFF_SEV_WARNING, NPSOFF_RULE_BOUNDS_TOO_SMALL, d->cc->check.file->path,
                             field_span(d, extents[e].kw), "'%s' %g is smaller than the geometry's extent along %c (%g m)",
                             extents[e].name, *slot, "XYZ"[extents[e].axis], size);
        }
    }
}

bool compute_defaults(compile_ctx *cc, npsoff_ir *ir) {
    defaults_ctx d = {cc, ir, NULL, 0};
    for (const ast_node *it = cc->check.file->items; it; it = it->next)
        if (it->kw == KW_DEFPHYSICS) {
            d.physics = it;
            break;
        }
    npsoff_physics *ph = &ir->physics;
    bool ok = true;
    bounds(&d);
    mass_properties(&d, &ok);
    if (!ok) return false;
    check_given_inertia(&d);
    if (isnan(ph->viewpoint[0])) {
        /* The paper's Mover Tool computes a viewpoint; ours is the top centre of the box, where
         * a pilot's eye would be on most vehicles. */
        ph->viewpoint[0] = (ph->box_min[0] + ph->box_max[0]) / 2;
        ph->viewpoint[1] = ph->box_max[1];
        ph->viewpoint[2] = (ph->box_min[2] + ph->box_max[2]) / 2;
        ph->computed |= NPSOFF_COMPUTED_VIEWPOINT;
    }
    if (isnan(ph->elasticity)) {
        ph->elasticity = DEFAULT_ELASTICITY;
        ph->computed |= NPSOFF_COMPUTED_ELASTICITY;
    }
    /* Left out, the bend spring is tuned to each bendable polygon's own share of the mass (no
     * one constant suits a small panel and a large one alike), so the runtime computes it
     * polygon by polygon: here it is only marked. */
    if (isnan(ph->bend_stiffness)) {
        ph->bend_stiffness = 0;
        ph->computed |= NPSOFF_COMPUTED_BEND_STIFFNESS;
    }
    if (isnan(ph->bend_damping)) {
        ph->bend_damping = 0;
        ph->computed |= NPSOFF_COMPUTED_BEND_DAMPING;
    }
    return true;
}
