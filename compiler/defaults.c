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
#include "../common/report.h"
#include "compile.h"
#include "massprops.h"
#include "npsoff/defaults.h"
#include "parallel.h"

/* Open geometry gets a thin-shell model: a skin npsoff_default.shell_thickness thick, of the
 * object's density (the defaults table, include/npsoff/defaults.def). */
#define SHELL_THICKNESS (npsoff_default.shell_thickness)

static const double PI = 3.14159265358979323846;

typedef struct defaults_ctx {
    compile_ctx *cc;
    npsoff_ir *ir;
    const ast_node *physics;
    /* The geometry's bounds (drawn vertices and the exact solids of primitives), whatever the
     * bv_* fields say; `any` is false when there is no geometry at all. */
    double box_lo[3], box_hi[3], center[3], radius;
    bool any;
    /* Nothing to weigh: the solid sphere that stands in for the body, at its centre of mass. */
    bool standin;
    double standin_radius;
    /* The geometry's own inertia about the centre of mass at the object's mass, for the
     * comparisons with a stated tensor (valid when weighed). */
    bool weighed;
    double geometry_inertia[3][3];
    unsigned threads; /* the options' threads, at least 1 */
    /* The bounding sphere of the vertices, computed on a worker of its own while the geometry
     * is weighed (sphere_start) and taken by geometry_bounds. */
    par_async sphere_task;
    bool sphere_running;
    double sphere_center[3], sphere_radius;
    mp_scratch scratch; /* the weighing's and bounding's working memory, the same pages for both */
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
    npsoff_span whole = {0, 0, 0, 0};
    va_list ap;
    va_start(ap, fmt);
    common_vreport(d->cc->check.sink, NPSOFF_SEV_NOTE, NPSOFF_RULE_COMPUTED_VALUE, d->cc->check.file->path,
                   whole, fmt, ap);
    va_end(ap);
}

/* ---- the incremental compile's cache (compile.h) ---- */

/* A block for the cache's copy of the geometry, as huge pages where granted (fresh 4 kB pages
 * are a fault each). */
static void *cache_block(size_t size) {
    void *p = common_malloc(common_huge_size(size));
    if (p) common_advise_huge(p, size);
    return p;
}

/* Whether the IR's geometry is, bit for bit, the one the cache's mass properties were computed
 * from; when not, the cache takes a copy of it and forgets its results. */
static bool cache_geometry(compile_cache *c, const npsoff_ir *ir) {
    bool same =
        c->mp_valid && c->nverts == ir->nvertices && c->ncorners == ir->ncorners &&
        c->npolys == ir->npolygons &&
        (ir->nvertices == 0 || memcmp(c->verts, ir->vertices, ir->nvertices * sizeof *c->verts) == 0) &&
        (ir->ncorners == 0 || memcmp(c->corners, ir->corners, ir->ncorners * sizeof *c->corners) == 0);
    for (size_t i = 0; same && i < ir->npolygons; i++)
        same = c->poly_first[i] == ir->polygons[i].first && c->poly_count[i] == ir->polygons[i].count;
    c->next_set = 0;
    if (same) return true;
    common_free(c->verts);
    common_free(c->corners);
    common_free(c->poly_first);
    common_free(c->poly_count);
    c->nsets = 0;
    c->mp_valid = false;
    c->verts = cache_block((ir->nvertices ? ir->nvertices : 1) * sizeof *c->verts);
    c->corners = cache_block((ir->ncorners ? ir->ncorners : 1) * sizeof *c->corners);
    c->poly_first = cache_block((ir->npolygons ? ir->npolygons : 1) * sizeof *c->poly_first);
    c->poly_count = cache_block((ir->npolygons ? ir->npolygons : 1) * sizeof *c->poly_count);
    if (!c->verts || !c->corners || !c->poly_first || !c->poly_count) return false; /* kept invalid */
    if (ir->nvertices) memcpy(c->verts, ir->vertices, ir->nvertices * sizeof *c->verts);
    if (ir->ncorners) memcpy(c->corners, ir->corners, ir->ncorners * sizeof *c->corners);
    for (size_t i = 0; i < ir->npolygons; i++) {
        c->poly_first[i] = ir->polygons[i].first;
        c->poly_count[i] = ir->polygons[i].count;
    }
    c->nverts = ir->nvertices;
    c->ncorners = ir->ncorners;
    c->npolys = ir->npolygons;
    c->mp_valid = true;
    return false;
}

/* mp_analyse of one polygon set, or what it gave for the same set of the same geometry. */
static bool analyse_set(defaults_ctx *d, size_t first, const mp_mesh *mesh, mp_solid *s) {
    compile_cache *c = d->cc->cache;
    size_t k = c ? c->next_set++ : 0;
    if (c && c->mp_reusable && k < c->nsets && c->sets[k].first == first && c->sets[k].n == mesh->npolys) {
        *s = c->sets[k].solid;
        return true;
    }
    if (!mp_analyse_threads(mesh, d->threads, &d->scratch, s)) return false;
    if (c && !c->mp_reusable && c->mp_valid && k == c->nsets &&
        common_grow((void **)&c->sets, &c->sets_cap, c->nsets + 1, sizeof *c->sets) == 0) {
        c->sets[k].first = first;
        c->sets[k].n = mesh->npolys;
        c->sets[k].solid = *s;
        c->nsets++;
    }
    return true;
}

/* Mass properties of one polygon set (polygons [first, first + n)), as a solid when closed and
 * as a shell otherwise.  *is_solid says which; returns false when memory runs out. */
static bool polygon_set(defaults_ctx *d, size_t first, size_t n, const char *solid_name, bool plural,
                        mp_props *out, bool *is_solid, double *volume, double *area) {
    char what[160];
    snprintf(what, sizeof what, "%s %s", solid_name, plural ? "do not" : "does not");
    npsoff_ir *ir = d->ir;
    /* The IR's polygon records give first and count in place. */
    const npsoff_polygon *set = ir->polygons + first;
    mp_mesh mesh = {(const double(*)[3])ir->vertices,
                    ir->nvertices,
                    ir->corners,
                    &set->first,
                    &set->count,
                    n,
                    sizeof(npsoff_polygon)};
    mp_solid s;
    bool ok = analyse_set(d, first, &mesh, &s);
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
                         "%s: the surface encloses a negative volume (%g m^3), so its polygons face inward",
                         solid_name, s.volume);
            npsoff_diags_hint(d->cc->check.sink,
                              "list each polygon's vertices counter-clockwise as seen from outside");
        }
        return true;
    }
    if (s.closure == MP_CLOSED) {
        /* Closed but enclosing nothing: a sheet modelled front and back. */
        check_report(&d->cc->check, NPSOFF_RULE_OPEN_GEOMETRY, line_span(ir->polygons[first].line),
                     "%s: the surface is closed but encloses no volume", solid_name);
        npsoff_diags_hint(d->cc->check.sink,
                          "a flat, two-sided surface has no inside; mass properties use a %g m "
                          "thin shell over it",
                          SHELL_THICKNESS);
        *out = s.shell;
        mp_scale(out, SHELL_THICKNESS);
        *volume = 0;
        *is_solid = false;
        return true;
    }
    const npsoff_polygon *bad = &ir->polygons[first + s.bad_poly];
    const double *a = ir->vertices[s.bad_edge[0]], *b = ir->vertices[s.bad_edge[1]];
    static const char *why[] = {"", "is used by only one polygon (the surface has a hole)",
                                "is shared by more than two polygons",
                                "is traversed twice in the same direction (a polygon is flipped)"};
    check_report(&d->cc->check, NPSOFF_RULE_OPEN_GEOMETRY, line_span(bad->line),
                 "%s form a closed surface: the edge from (%g, %g, %g) to (%g, %g, %g) %s", what, a[0], a[1],
                 a[2], b[0], b[1], b[2], why[s.closure]);
    npsoff_diags_hint(d->cc->check.sink,
                      "mass properties use a %g m thin shell over its surface instead; give "
                      "'mass_amount' and 'inertia' for exact values",
                      SHELL_THICKNESS);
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

/* ---- inertia: what a body can have ---- */

/* Why a tensor is impossible, or NULL when a real body can have it.  The rule is
 * common/inertia.h's, the one the runtime applies to every tensor it is given (so what this
 * accepts the runtime accepts): symmetric, principal moments positive (their reciprocals
 * finite) and within the triangle inequality, no moment above the sum of the other two (a
 * flat plate meets it with equality), to a relative 1e-9.  `degenerate_ok` lets through a
 * tensor computed from geometry that is possible only in the limit (a principal moment zero
 * within rounding, as of a body along a line): the geometry is not wrong, and the runtime
 * says why it cannot turn such a body.  Stated tensors, and the stand-in sphere's, must pass
 * outright. */
static const char *inertia_problem(const double *I, bool degenerate_ok) {
    double t[3][3], m[3];
    memcpy(t, I, sizeof t); /* (a copy: GCC's -Wstringop-overflow misreads the member) */
    common_inertia_verdict v = common_inertia_check((const double(*)[3])t, COMMON_INERTIA_TOLERANCE, m);
    if (v == COMMON_INERTIA_OK || (degenerate_ok && v == COMMON_INERTIA_DEGENERATE)) return NULL;
    const double a = t[0][0], b = t[1][1], c = t[2][2], scale = fabs(a) + fabs(b) + fabs(c);
    const double slack = COMMON_INERTIA_TOLERANCE * scale;
    switch (v) {
    case COMMON_INERTIA_NOT_FINITE: return "it is not finite";
    case COMMON_INERTIA_NOT_SYMMETRIC: return "it is not symmetric";
    case COMMON_INERTIA_TRIANGLE:
        if (a > b + c + slack || b > a + c + slack || c > a + b + slack)
            return "a moment is larger than the sum of the other two";
        return "a principal moment is larger than the sum of the other two";
    case COMMON_INERTIA_NOT_POSITIVE:
    case COMMON_INERTIA_DEGENERATE:
        if (!(a > 0 && b > 0 && c > 0)) return "a moment is not positive";
        if (m[0] > 0 && !isfinite(1 / m[0])) return "the smallest principal moment is too small for a double";
        return "the tensor is not positive definite";
    case COMMON_INERTIA_OK: break;
    }
    return NULL;
}

/* The inertia of props (about its own centre of mass) moved to point p: parallel axes. */
static void shift_inertia(const mp_props *props, const double p[3], double out[3][3]) {
    double dvec[3] = {p[0] - props->com[0], p[1] - props->com[1], p[2] - props->com[2]};
    double d2 = dvec[0] * dvec[0] + dvec[1] * dvec[1] + dvec[2] * dvec[2];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            out[i][j] = props->inertia[i][j] + props->mass * ((i == j ? d2 : 0) - dvec[i] * dvec[j]);
}

/* ---- mass properties ---- */

/* Nothing to weigh (no polygon, mesh face or primitive with area or volume; lines have none):
 * the body is a uniform solid sphere of the object's density centred at its centre of mass,
 * of the stated mass, or of radius npsoff_default.standin_radius when no mass is stated.  An
 * object meant to move (physics or forces) without a stated mass is an error: its mass would
 * be a guess. */
static void stand_in(defaults_ctx *d, bool mass_given) {
    npsoff_ir *ir = d->ir;
    npsoff_physics *ph = &ir->physics;
    double rho = ph->density, r;
    if (mass_given) {
        r = npsoff_standin_radius(ph->mass, rho);
    } else {
        r = npsoff_default.standin_radius;
        ph->mass = 4 * PI * r * r * r / 3 * rho;
        ph->computed |= NPSOFF_COMPUTED_MASS;
        if (d->physics || ir->nforces) {
            check_report(
                &d->cc->check, NPSOFF_RULE_NO_MASS, line_span(0),
                "the object has %s but nothing to weigh (%s) and no 'mass_amount': its mass is unknown",
                d->physics ? "physics" : "forces",
                ir->nlines ? "only lines, which have no mass" : "no polygons, meshes or primitives");
            npsoff_diags_hint(
                d->cc->check.sink,
                "give 'mass_amount' in 'defphysics' (offc then weighs it as a solid sphere of that "
                "mass at its density), or add the geometry that has the mass");
        }
    }
    if (isnan(ph->center_of_mass[0])) {
        memset(ph->center_of_mass, 0, sizeof ph->center_of_mass);
        ph->computed |= NPSOFF_COMPUTED_CENTER_OF_MASS;
    }
    if (isnan(ph->inertia[0][0])) {
        memset(ph->inertia, 0, sizeof ph->inertia);
        for (int k = 0; k < 3; k++)
            ph->inertia[k][k] = 0.4 * ph->mass * r * r;
        ph->computed |= NPSOFF_COMPUTED_INERTIA;
    }
    d->standin = true;
    d->standin_radius = r;
    const char *why =
        ph->computed & NPSOFF_COMPUTED_INERTIA ? inertia_problem(&ph->inertia[0][0], false) : NULL;
    if (why && isfinite(ph->mass))
        check_report(&d->cc->check, NPSOFF_RULE_IMPOSSIBLE_INERTIA, field_span(d, KW_MASS_AMOUNT),
                     "the inertia of a solid sphere of %g kg at %g kg/m^3 cannot be simulated (%s)", ph->mass,
                     rho, why);
    note_computed(
        d,
        "nothing to weigh: the object is weighed as a solid sphere of radius %g m at %g kg/m^3, %g kg, "
        "centred at its centre of mass (inertia %g kg m^2 about each axis)",
        r, rho, ph->mass, 0.4 * ph->mass * r * r);
}

/* Weighs the geometry at unit density: the defpoly polygons and each mesh as polygon sets
 * (solids when closed, shells otherwise), each primitive as its exact solid, summed into *acc
 * (*have: anything weighed).  False when memory runs out. */
static bool weigh_geometry(defaults_ctx *d, mp_props *acc, bool *have, double *volume, double *area,
                           bool *closed) {
    npsoff_ir *ir = d->ir;
    mp_props part;

    /* The defpoly polygons come first in the IR and form one polygon set; each mesh is one. */
    size_t ndefpoly = 0;
    while (ndefpoly < ir->npolygons && ir->polygons[ndefpoly].source == NPSOFF_FROM_DEFPOLY)
        ndefpoly++;
    for (size_t m = 0; m <= ir->nmeshes; m++) {
        size_t first = m == 0 ? 0 : ir->meshes[m - 1].first_polygon;
        size_t n = m == 0 ? ndefpoly : ir->meshes[m - 1].npolygons;
        if (n == 0) continue;
        char name[128];
        if (m == 0)
            snprintf(name, sizeof name, "the object's polygons");
        else if (ir->meshes[m - 1].name)
            snprintf(name, sizeof name, "mesh '%s'", ir->meshes[m - 1].name);
        else
            snprintf(name, sizeof name, "mesh %zu", m);
        bool solid;
        double v, a;
        if (!polygon_set(d, first, n, name, m == 0, &part, &solid, &v, &a)) return false;
        *closed &= solid;
        *volume += v;
        *area += a;
        accumulate(acc, have, &part);
    }
    for (size_t i = 0; i < ir->nprimitives; i++) {
        const npsoff_primitive *p = &ir->primitives[i];
        /* The exact solid is weighed (a cylinder drawn as a prism still weighs pi r^2 h), and the
         * bounding volumes enclose it; its surface area is the drawn polygons'. */
        primitive_props(p, &part);
        *volume += part.mass;
        for (uint32_t k = 0; k < p->npolygons; k++)
            *area += polygon_area(ir, &ir->polygons[p->first_polygon + k]);
        accumulate(acc, have, &part);
    }
    return true;
}

/* The centre of mass: the geometry's when the file gives none; else the file's, with a
 * warning when it is far from the geometry's. */
static void center_of_mass(defaults_ctx *d, const mp_props *body) {
    npsoff_physics *ph = &d->ir->physics;
    double radius = d->radius;
    if (isnan(ph->center_of_mass[0])) {
        memcpy(ph->center_of_mass, body->com, sizeof body->com);
        ph->computed |= NPSOFF_COMPUTED_CENTER_OF_MASS;
        note_computed(d, "centre of mass computed from the geometry: (%g, %g, %g) m", body->com[0],
                      body->com[1], body->com[2]);
    } else {
        double dx = ph->center_of_mass[0] - body->com[0], dy = ph->center_of_mass[1] - body->com[1],
               dz = ph->center_of_mass[2] - body->com[2];
        double dist = sqrt(dx * dx + dy * dy + dz * dz);
        if (dist > 0.1 * radius) {
            npsoff_span at = field_span(d, KW_MASS_CENTER);
            npsoff_diags_add(d->cc->check.sink, NPSOFF_SEV_WARNING, NPSOFF_RULE_MASS_CENTER_MISMATCH,
                             d->cc->check.file->path, at,
                             "'mass_center' is %g m from the geometry's centre of mass (%g, %g, %g)", dist,
                             body->com[0], body->com[1], body->com[2]);
            npsoff_diags_hint(d->cc->check.sink,
                              "a uniform object of this shape balances there; check the value or its units");
        }
    }
}

/* The inertia about the centre of mass: the geometry's, kept for the product-sign check, and
 * the object's when the file gives none (an impossible one means the geometry is
 * inconsistent). */
static void geometry_inertia(defaults_ctx *d, const mp_props *body) {
    npsoff_physics *ph = &d->ir->physics;
    shift_inertia(body, ph->center_of_mass, d->geometry_inertia);
    d->weighed = true;
    if (isnan(ph->inertia[0][0])) {
        memcpy(ph->inertia, d->geometry_inertia, sizeof ph->inertia);
        ph->computed |= NPSOFF_COMPUTED_INERTIA;
        const char *why = inertia_problem(&ph->inertia[0][0], true);
        if (why) {
            check_report(&d->cc->check, NPSOFF_RULE_IMPOSSIBLE_INERTIA, line_span(0),
                         "the computed inertia (%g, %g, %g) is not physically possible (%s); the geometry is "
                         "inconsistent",
                         ph->inertia[0][0], ph->inertia[1][1], ph->inertia[2][2], why);
        }
        note_computed(d, "inertia computed from the geometry: Ixx %g, Iyy %g, Izz %g kg m^2",
                      ph->inertia[0][0], ph->inertia[1][1], ph->inertia[2][2]);
    }
}

/* Mass, density, volume, surface area, centre of mass and inertia: what the file leaves out,
 * from the geometry weighed at the file's density or scaled to its mass. */
typedef struct weighed {
    mp_props acc;
    bool have, closed;
    double volume, area;
} weighed;

static void mass_properties(defaults_ctx *d, const weighed *w) {
    npsoff_physics *ph = &d->ir->physics;
    double volume = w->volume, area = w->area;
    bool closed = w->closed, have = w->have;
    mp_props acc = w->acc;
    ph->volume = volume;
    ph->surface_area = area;
    ph->closed = closed;

    bool density_given = !isnan(ph->density);
    if (!density_given) {
        ph->density = npsoff_default.density;
        ph->computed |= NPSOFF_COMPUTED_DENSITY;
    }
    bool mass_given = !isnan(ph->mass);
    if (!have || !(acc.mass > 0)) {
        stand_in(d, mass_given);
        return;
    }
    /* Scale the unit-density body to the given mass, or by the density. */
    mp_props body = acc;
    mp_scale(&body, mass_given ? ph->mass / acc.mass : ph->density);
    if (!mass_given) {
        ph->mass = body.mass;
        ph->computed |= NPSOFF_COMPUTED_MASS;
        note_computed(d, "mass computed from the geometry: %g kg (%g m^3 at %g kg/m^3)", ph->mass, volume,
                      ph->density);
    } else if (!density_given) {
        /* The density the object has: its mass over what is weighed (solids and shells). */
        ph->density = ph->mass / acc.mass;
        note_computed(d, "density computed from 'mass_amount': %g kg/m^3", ph->density);
    }
    center_of_mass(d, &body);
    geometry_inertia(d, &body);
}

static void check_given_inertia(defaults_ctx *d) {
    npsoff_physics *ph = &d->ir->physics;
    if (ph->computed & NPSOFF_COMPUTED_INERTIA) return;
    const char *why = inertia_problem(&ph->inertia[0][0], false);
    if (!why) return;
    npsoff_span at = field_span(d, KW_INERTIA);
    npsoff_diags_add(d->cc->check.sink, NPSOFF_SEV_ERROR, NPSOFF_RULE_IMPOSSIBLE_INERTIA,
                     d->cc->check.file->path, at,
                     "'inertia' is not physically possible: %s (Ixx %g, Iyy %g, Izz %g)", why,
                     ph->inertia[0][0], ph->inertia[1][1], ph->inertia[2][2]);
    npsoff_diags_hint(d->cc->check.sink,
                      "a real body's moments are positive, none larger than the sum of the other "
                      "two, and its tensor positive definite; leave 'inertia' out to compute it");
}

/* A stated tensor whose products of inertia have the signs opposite to those of the geometry
 * the object is drawn with: the products were most likely written in the aerospace convention
 * (P_xy = +integral x y dm) where 'inertia' takes the tensor's entries (I_xy = -integral x y
 * dm).  A product counts when it is at least 1% of the geometric mean of its two moments in
 * both tensors: a small product may differ in sign for a body that is not uniform. */
static void check_product_signs(defaults_ctx *d) {
    const npsoff_physics *ph = &d->ir->physics;
    if ((ph->computed & NPSOFF_COMPUTED_INERTIA) || !d->weighed) return;
    if (inertia_problem(&ph->inertia[0][0], false)) return; /* reported as impossible */
    static const int pairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};
    static const char *const names[3] = {"Ixy", "Ixz", "Iyz"};
    const double(*S)[3] = ph->inertia, (*G)[3] = (const double(*)[3])d->geometry_inertia;
    char stated[160] = "", geometry[160] = "";
    size_t ns = 0, ng = 0;
    int opposite = 0;
    for (int k = 0; k < 3; k++) {
        int i = pairs[k][0], j = pairs[k][1];
        double s = S[i][j], g = G[i][j];
        bool s_big = fabs(s) >= 0.01 * sqrt(S[i][i] * S[j][j]),
             g_big = fabs(g) >= 0.01 * sqrt(G[i][i] * G[j][j]);
        if (!s_big || !g_big) continue;
        if ((s > 0) == (g > 0)) continue;
        opposite++;
        int w = snprintf(stated + ns, sizeof stated - ns, "%s%s %g", ns ? ", " : "", names[k], s);
        if (w > 0 && (size_t)w < sizeof stated - ns) ns += (size_t)w;
        w = snprintf(geometry + ng, sizeof geometry - ng, "%s%g", ng ? ", " : "", g);
        if (w > 0 && (size_t)w < sizeof geometry - ng) ng += (size_t)w;
    }
    if (!opposite) return;
    npsoff_diags_add(d->cc->check.sink, npsoff_rule_severity(NPSOFF_RULE_INERTIA_PRODUCT_SIGN),
                     NPSOFF_RULE_INERTIA_PRODUCT_SIGN, d->cc->check.file->path, field_span(d, KW_INERTIA),
                     "'inertia' gives %s, but the geometry's %s %s: the opposite sign%s", stated,
                     opposite > 1 ? "are" : "is", geometry, opposite > 1 ? "s" : "");
    npsoff_diags_hint(
        d->cc->check.sink,
        "'inertia' takes the tensor's entries, Ixy = -(integral of x y dm); a product of inertia in "
        "the aerospace convention (+integral of x y dm) is written with its sign changed");
}

/* ---- bounding volumes ---- */

static void grow_box(double lo[3], double hi[3], const double p[3], double r) {
    for (int k = 0; k < 3; k++) {
        lo[k] = fmin(lo[k], p[k] - r);
        hi[k] = fmax(hi[k], p[k] + r);
    }
}

/* A disc (centre p, unit normal a, radius r) into the box, exactly: along axis k it reaches
 * r sqrt(1 - a_k^2) either side of its centre. */
static void box_disc(double lo[3], double hi[3], const double p[3], const double a[3], double r) {
    for (int k = 0; k < 3; k++) {
        double e = r * sqrt(fmax(0.0, 1 - a[k] * a[k]));
        lo[k] = fmin(lo[k], p[k] - e);
        hi[k] = fmax(hi[k], p[k] + e);
    }
}

/* The distance from c to the farthest point of that disc. */
static double far_disc(const double c[3], const double p[3], const double a[3], double r) {
    double v[3] = {p[0] - c[0], p[1] - c[1], p[2] - c[2]};
    double h = v[0] * a[0] + v[1] * a[1] + v[2] * a[2];
    double w[3] = {v[0] - h * a[0], v[1] - h * a[1], v[2] - h * a[2]};
    double rho = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) + r;
    return sqrt(h * h + rho * rho);
}

static double dist(const double a[3], const double b[3]) {
    double v[3] = {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
    return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

static void sphere_task(void *user, size_t task) {
    defaults_ctx *d = user;
    (void)task;
    mp_bounding_sphere((const double(*)[3])d->ir->vertices, d->ir->nvertices, d->sphere_center,
                       &d->sphere_radius);
}

/* With more than one thread, the bounding sphere of a large geometry (a sequential algorithm,
 * and as long as a third of the weighing) starts on a worker of its own (parallel.h).  The same function on
 * the same vertices: the same sphere. */
static void sphere_start(defaults_ctx *d) {
    enum { SPHERE_THREAD_MIN_VERTICES = 1 << 16 };
    compile_cache *c = d->cc->cache;
    if (d->threads < 2 || d->ir->nvertices < SPHERE_THREAD_MIN_VERTICES || (c && c->mp_reusable)) return;
    d->sphere_running = par_start(&d->sphere_task, sphere_task, d);
}

/* The bounds of the geometry: the drawn vertices, and the exact solid of every primitive (a
 * cylinder drawn at a low quality as a prism still weighs, and is bounded as, a cylinder).  The
 * sphere is the smallest enclosing the vertices (Welzl), grown about its centre where a
 * primitive's solid reaches past it. */
static void geometry_bounds(defaults_ctx *d) {
    const npsoff_ir *ir = d->ir;
    double *lo = d->box_lo, *hi = d->box_hi;
    memset(lo, 0, 3 * sizeof *lo);
    memset(hi, 0, 3 * sizeof *hi);
    for (size_t i = 0; i < ir->nvertices; i++)
        for (int k = 0; k < 3; k++) {
            double v = ir->vertices[i][k];
            if (i == 0 || v < lo[k]) lo[k] = v;
            if (i == 0 || v > hi[k]) hi[k] = v;
        }
    compile_cache *c = d->cc->cache;
    if (c && c->mp_reusable) {
        memcpy(d->center, c->sphere_center, sizeof d->center);
        d->radius = c->sphere_radius;
    } else {
        if (d->sphere_running) {
            par_wait(&d->sphere_task);
            d->sphere_running = false;
            memcpy(d->center, d->sphere_center, sizeof d->center);
            d->radius = d->sphere_radius;
        } else {
            mp_bounding_sphere_scratch((const double(*)[3])ir->vertices, ir->nvertices, &d->scratch,
                                       d->center, &d->radius);
        }
        if (c) {
            memcpy(c->sphere_center, d->center, sizeof d->center);
            c->sphere_radius = d->radius;
        }
    }
    d->any = ir->nvertices > 0;
    for (size_t i = 0; i < ir->nprimitives; i++) {
        const npsoff_primitive *p = &ir->primitives[i];
        if (!d->any) {
            memcpy(lo, p->center, sizeof p->center);
            memcpy(hi, p->center, sizeof p->center);
            memcpy(d->center, p->center, sizeof p->center);
            d->radius = 0;
            d->any = true;
        }
        double top[3] = {p->center[0] + p->height * p->axis[0], p->center[1] + p->height * p->axis[1],
                         p->center[2] + p->height * p->axis[2]};
        double far = 0;
        switch (p->type) {
        case NPSOFF_CYLINDER:
            box_disc(lo, hi, p->center, p->axis, p->radius);
            box_disc(lo, hi, top, p->axis, p->radius);
            far = fmax(far_disc(d->center, p->center, p->axis, p->radius),
                       far_disc(d->center, top, p->axis, p->radius));
            break;
        case NPSOFF_CONE:
            box_disc(lo, hi, p->center, p->axis, p->radius);
            grow_box(lo, hi, top, 0);
            far = fmax(far_disc(d->center, p->center, p->axis, p->radius), dist(d->center, top));
            break;
        case NPSOFF_SPHERE:
            grow_box(lo, hi, p->center, p->radius);
            far = dist(d->center, p->center) + p->radius;
            break;
        case NPSOFF_BOX: break; /* drawn exactly: its corners are vertices */
        }
        d->radius = fmax(d->radius, far);
    }
}

/* The bounds written to the IR: the geometry's, and the stand-in sphere's when there was
 * nothing to weigh; a stated bv_* is kept, and warned about when smaller than the geometry
 * (the stand-in is no geometry: a stated bound is taken as the better word about it). */
static void bounds(defaults_ctx *d) {
    npsoff_ir *ir = d->ir;
    npsoff_physics *ph = &ir->physics;
    double lo[3], hi[3], center[3], radius = d->radius;
    memcpy(lo, d->box_lo, sizeof lo);
    memcpy(hi, d->box_hi, sizeof hi);
    memcpy(center, d->center, sizeof center);
    if (d->standin) {
        const double *c = ph->center_of_mass, r = d->standin_radius;
        if (!d->any) {
            memcpy(lo, c, sizeof lo);
            memcpy(hi, c, sizeof hi);
            memcpy(center, c, sizeof center);
            radius = 0;
        }
        grow_box(lo, hi, c, r);
        radius = fmax(radius, dist(center, c) + r);
    }
    memcpy(ph->box_min, lo, sizeof lo);
    memcpy(ph->box_max, hi, sizeof hi);
    ph->computed |= NPSOFF_COMPUTED_BOUNDING_BOX;
    memcpy(ph->sphere_center, center, sizeof center);
    const double slack = 1e-9;
    if (isnan(ph->sphere_radius)) {
        ph->sphere_radius = radius;
        ph->computed |= NPSOFF_COMPUTED_BOUNDING_SPHERE;
    } else if (ph->sphere_radius < d->radius * (1 - slack) && d->any) {
        npsoff_diags_add(d->cc->check.sink, NPSOFF_SEV_WARNING, NPSOFF_RULE_BOUNDS_TOO_SMALL,
                         d->cc->check.file->path, field_span(d, KW_BV_RADIUS),
                         "'bv_radius' %g is smaller than the geometry's bounding sphere (%g m)",
                         ph->sphere_radius, d->radius);
    }
    static const struct {
        lang_kw kw;
        int axis;
        const char *name;
    } extents[] = {{KW_BV_LONGITUDE, 0, "bv_longitude"},
                   {KW_BV_VERTICAL, 1, "bv_vertical"},
                   {KW_BV_LATITUDE, 2, "bv_latitude"}};
    for (size_t e = 0; e < 3; e++) {
        double *slot = extents[e].axis == 0   ? &ph->bv_longitude
                       : extents[e].axis == 1 ? &ph->bv_vertical
                                              : &ph->bv_latitude;
        int k = extents[e].axis;
        double size = hi[k] - lo[k], geometry = d->box_hi[k] - d->box_lo[k];
        if (isnan(*slot)) {
            *slot = size;
        } else if (*slot < geometry * (1 - slack) && d->any) {
            npsoff_diags_add(d->cc->check.sink, NPSOFF_SEV_WARNING, NPSOFF_RULE_BOUNDS_TOO_SMALL,
                             d->cc->check.file->path, field_span(d, extents[e].kw),
                             "'%s' %g is smaller than the geometry's extent along %c (%g m)", extents[e].name,
                             *slot, "XYZ"[k], geometry);
        }
    }
}

/* ---- what the runtime will refuse ---- */

/* Values that computing made non-finite (a geometry too large for a double, a density too
 * high): the runtime refuses them, so lint does, naming the first (the rest follow from it).
 * The given ones were checked as converted.  False once one is reported. */
static bool expect_finite(defaults_ctx *d, const char *what, const double *v, size_t n) {
    for (size_t i = 0; i < n; i++)
        if (!isfinite(v[i])) {
            if (isnan(v[i]))
                check_report(&d->cc->check, NPSOFF_RULE_NON_FINITE, line_span(0),
                             "the object's %s cannot be computed: the numbers overflow a double on the way",
                             what);
            else
                check_report(&d->cc->check, NPSOFF_RULE_NON_FINITE, line_span(0),
                             "the object's %s is %s: it overflows a double", what,
                             v[i] > 0 ? "infinite" : "-infinite");
            npsoff_diags_hint(d->cc->check.sink,
                              "the geometry is too large for its units, or the density too high");
            return false;
        }
    return true;
}

static void check_finite(defaults_ctx *d) {
    const npsoff_physics *ph = &d->ir->physics;
    bool ok = expect_finite(d, "volume", &ph->volume, 1) &&
              expect_finite(d, "surface area", &ph->surface_area, 1) &&
              expect_finite(d, "mass", &ph->mass, 1) &&
              expect_finite(d, "centre of mass", ph->center_of_mass, 3) &&
              expect_finite(d, "inertia", &ph->inertia[0][0], 9) &&
              expect_finite(d, "bounding sphere", ph->sphere_center, 3) &&
              expect_finite(d, "bounding sphere radius", &ph->sphere_radius, 1) &&
              expect_finite(d, "bounding box", ph->box_min, 3) &&
              expect_finite(d, "bounding box", ph->box_max, 3) &&
              expect_finite(d, "extent along X", &ph->bv_longitude, 1) &&
              expect_finite(d, "extent along Y", &ph->bv_vertical, 1) &&
              expect_finite(d, "extent along Z", &ph->bv_latitude, 1) &&
              expect_finite(d, "viewpoint", ph->viewpoint, 3);
    if (!ok) return;
    /* A mass the runtime cannot take the reciprocal of. */
    if (isfinite(ph->mass) && !isfinite(1 / ph->mass))
        check_report(&d->cc->check, NPSOFF_RULE_BAD_MASS, field_span(d, KW_MASS_AMOUNT),
                     "the mass %g kg is too small: its reciprocal overflows a double", ph->mass);
}

/* Whether the hull of the vertices has a volume: the runtime's test (runtime/contact_shape.c,
 * rt_hull_build), a tetrahedron of them thicker than 1e-10 of their box's diagonal. */
static bool hull_has_volume(const npsoff_ir *ir) {
    size_t n = ir->nvertices;
    const double(*p)[3] = (const double(*)[3])ir->vertices;
    if (n < 4) return false;
    double lo[3], hi[3];
    memcpy(lo, p[0], sizeof lo);
    memcpy(hi, p[0], sizeof hi);
    for (size_t i = 1; i < n; i++)
        for (int k = 0; k < 3; k++)
            lo[k] = fmin(lo[k], p[i][k]), hi[k] = fmax(hi[k], p[i][k]);
    double size = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                       (hi[2] - lo[2]) * (hi[2] - lo[2])),
           tol = 1e-10 * size;
    if (!(size > 0) || !isfinite(size)) return false;
    size_t i0 = 0, i1 = 0;
    for (size_t i = 1; i < n; i++)
        if (p[i][0] < p[i0][0]) i0 = i;
    double best = -1, a[3], r[3], q[3];
    for (size_t i = 0; i < n; i++) {
        double d = 0;
        for (int k = 0; k < 3; k++)
            d += (p[i][k] - p[i0][k]) * (p[i][k] - p[i0][k]);
        if (d > best) best = d, i1 = i;
    }
    for (int k = 0; k < 3; k++)
        a[k] = (p[i1][k] - p[i0][k]) / sqrt(best);
    /* The farthest from their line gives the plane's normal a x r; then the farthest from it. */
    best = -1;
    double nrm[3] = {0, 0, 0};
    for (size_t i = 0; i < n; i++) {
        for (int k = 0; k < 3; k++)
            r[k] = p[i][k] - p[i0][k];
        double t = r[0] * a[0] + r[1] * a[1] + r[2] * a[2], d = 0;
        for (int k = 0; k < 3; k++)
            q[k] = r[k] - t * a[k], d += q[k] * q[k];
        if (d > best) {
            best = d;
            nrm[0] = a[1] * r[2] - a[2] * r[1];
            nrm[1] = a[2] * r[0] - a[0] * r[2];
            nrm[2] = a[0] * r[1] - a[1] * r[0];
        }
    }
    if (!(sqrt(best) > tol)) return false;
    double len = sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]);
    best = 0;
    for (size_t i = 0; i < n; i++) {
        double d = 0;
        for (int k = 0; k < 3; k++)
            d += nrm[k] / len * (p[i][k] - p[i0][k]);
        best = fmax(best, fabs(d));
    }
    return best > tol;
}

/* bad-collision-shape: a shape the file asks for that the object cannot make, which the
 * runtime would refuse when the object is added (contact.h, npsoff_object_set_collision). */
static void check_collision(defaults_ctx *d) {
    const npsoff_physics *ph = &d->ir->physics;
    npsoff_span at = field_span(d, KW_COLLISION_SHAPE);
    const char *name = npsoff_shape_name(ph->collision_shape);
    bool flat_box = false;
    for (int k = 0; k < 3; k++)
        flat_box = flat_box || !(ph->box_max[k] - ph->box_min[k] > 0);
    switch (ph->collision_shape) {
    case NPSOFF_SHAPE_SPHERE:
        if (!(ph->sphere_radius > 0))
            check_report(&d->cc->check, NPSOFF_RULE_BAD_COLLISION_SHAPE, at,
                         "'collision_shape sphere' but the bounding sphere's radius is %g",
                         ph->sphere_radius);
        break;
    case NPSOFF_SHAPE_BOX:
    case NPSOFF_SHAPE_ELLIPSOID:
        if (flat_box)
            check_report(&d->cc->check, NPSOFF_RULE_BAD_COLLISION_SHAPE, at,
                         "'collision_shape %s' but the bounding box is flat (%g x %g x %g)", name,
                         ph->box_max[0] - ph->box_min[0], ph->box_max[1] - ph->box_min[1],
                         ph->box_max[2] - ph->box_min[2]);
        break;
    case NPSOFF_SHAPE_HULL:
        if (!hull_has_volume(d->ir)) {
            check_report(
                &d->cc->check, NPSOFF_RULE_BAD_COLLISION_SHAPE, at,
                "'collision_shape hull' but the object's %zu vertices are %s: their hull has no volume",
                d->ir->nvertices, d->ir->nvertices < 4 ? "fewer than four" : "all in one plane");
            npsoff_diags_hint(d->cc->check.sink,
                              "a flat object collides as 'polygons' (when static) or not at all");
        }
        break;
    case NPSOFF_SHAPE_POLYGONS: {
        bool any = false;
        for (size_t i = 0; i < d->ir->npolygons && !any; i++)
            any = d->ir->polygons[i].count >= 3;
        if (!any)
            check_report(&d->cc->check, NPSOFF_RULE_BAD_COLLISION_SHAPE, at,
                         "'collision_shape polygons' but the object has no polygons");
        break;
    }
    case NPSOFF_SHAPE_PLANE:
    case NPSOFF_SHAPE_NONE:
    case NPSOFF_SHAPE_COUNT:
    default: break;
    }
}

bool compute_defaults(compile_ctx *cc, npsoff_ir *ir) {
    defaults_ctx d;
    memset(&d, 0, sizeof d);
    d.cc = cc;
    d.ir = ir;
    for (const ast_node *it = cc->check.file->items; it; it = it->next)
        if (it->kw == KW_DEFPHYSICS) {
            d.physics = it;
            break;
        }
    npsoff_physics *ph = &ir->physics;
    d.threads = cc->check.options->threads > 1 ? cc->check.options->threads : 1;
    if (cc->cache) cc->cache->mp_reusable = cache_geometry(cc->cache, ir);
    /* Weighing reads only the geometry and bounding only the vertices, and neither reports
     * anything, so the one can run while the other does; what reads the bounds comes after. */
    sphere_start(&d);
    /* One block for the largest of what the weighing (a walk and an offset per corner and per
     * vertex) and the bounding (a copy and two links per vertex) need: a block that grew would
     * be fresh pages again. */
    size_t need = ir->ncorners * 4 + 8 + (ir->nvertices + 2) * 4, sphere = ir->nvertices * 32;
    if (!d.sphere_running && sphere > need) need = sphere;
    if (ir->ncorners >= 4096) (void)mp_scratch_get(&d.scratch, need);
    weighed w = {.closed = true};
    bool ok = weigh_geometry(&d, &w.acc, &w.have, &w.volume, &w.area, &w.closed);
    geometry_bounds(&d);
    mp_scratch_release(&d.scratch);
    if (!ok) return false;
    mass_properties(&d, &w);
    bounds(&d);
    check_given_inertia(&d);
    check_product_signs(&d);
    if (isnan(ph->viewpoint[0])) {
        /* The paper's Mover Tool computes a viewpoint; ours is the top centre of the box, where
         * a pilot's eye would be on most vehicles. */
        ph->viewpoint[0] = (ph->box_min[0] + ph->box_max[0]) / 2;
        ph->viewpoint[1] = ph->box_max[1];
        ph->viewpoint[2] = (ph->box_min[2] + ph->box_max[2]) / 2;
        ph->computed |= NPSOFF_COMPUTED_VIEWPOINT;
    }
    if (isnan(ph->elasticity)) {
        ph->elasticity = npsoff_default.elasticity;
        ph->computed |= NPSOFF_COMPUTED_ELASTICITY;
    }
    if (ph->collision_shape == NPSOFF_SHAPE_COUNT) { /* 'collision_shape bounds', or left out */
        ph->collision_shape = npsoff_default_shape(ph);
        if (ph->collision_shape == NPSOFF_SHAPE_NONE && !(ph->computed & NPSOFF_COMPUTED_COLLISION_SHAPE))
            check_report(&d.cc->check, NPSOFF_RULE_BAD_COLLISION_SHAPE, field_span(&d, KW_COLLISION_SHAPE),
                         "'collision_shape bounds' but the object has no bounding volume (no geometry)");
    }
    if (isnan(ph->friction)) {
        ph->friction = npsoff_default.friction;
        ph->computed |= NPSOFF_COMPUTED_FRICTION;
    }
    check_collision(&d);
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
    check_finite(&d);
    return true;
}
