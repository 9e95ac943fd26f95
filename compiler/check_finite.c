/* check_finite.c - [non-finite] past the scanner: every number must stay finite on its way to
 * the IR.  The scanner refuses a literal too large for a double; but a finite number can
 * overflow when converted to SI (1e306 miles), and a value offc computes can overflow when the
 * geometry is too large for its squares and products (a vertex at 1e200 m has no finite
 * surface area).  Either made an object that linted clean and that no writer could write (the
 * binary format holds no NaN, and infinity only in bounds and thresholds). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "compile.h"
#include "units.h"

/* ---- numbers converted to SI (the AST) ---- */

/* The first number of a well-formed statement that is not finite in SI, or NULL. */
static const ast_arg *overflowing_arg(const check_ctx *c, const lang_field *field, const ast_node *f) {
    uint32_t i = 0;
    for (uint8_t s = 0; s < field->nslots && i < f->nargs; s++) {
        const lang_slot *slot = &field->slots[s];
        uint64_t first = i, n = 1;
        lang_dim dim = slot->dim;
        switch (slot->kind) {
        case SLOT_NUMBER: break;
        case SLOT_POLY: /* a normal (dimensionless), a count, the vertices */
        case SLOT_LINE:
        case SLOT_VERTS:
            if (slot->kind == SLOT_POLY) first += 3;
            if (first >= f->nargs) return NULL;
            /* The shape checker matched the count to the arguments; distrust it anyway. */
            if (!(f->args[first].v.num >= 0 && f->args[first].v.num <= f->nargs)) return NULL;
            n = 3 * (uint64_t)f->args[first].v.num;
            first++;
            dim = DIM_LENGTH;
            break;
        default: i++; continue; /* counts, names, words, faces: nothing converted */
        }
        double factor = units_dim_factor(dim, c->base_to_si);
        for (uint64_t k = first; k < first + n && k < f->nargs; k++)
            if (f->args[k].kind == ARG_NUMBER && !isfinite(f->args[k].v.num * factor)) return &f->args[k];
        if (first + n >= f->nargs) return NULL;
        i = (uint32_t)(first + n);
    }
    return NULL;
}

static void check_statement(check_ctx *c, lang_kw ctx, const ast_node *f) {
    if (!f->ok) return;
    const lang_field *field = lang_field_find(ctx, f->kw);
    if (!field) return;
    const ast_arg *a = overflowing_arg(c, field, f);
    if (!a) return;
    check_report(c, NPSOFF_RULE_NON_FINITE, ast_arg_span(a),
                 "'%s' %g is too large for a double once converted to SI units", lang_kw_spelling(f->kw),
                 a->v.num);
    npsoff_diags_hint(c->sink, "write it in a larger unit, or as a smaller number");
}

void check_finite_numbers(check_ctx *c) {
    for (const ast_node *n = c->file->items; n; n = n->next) {
        if (n->kind == NODE_STMT) {
            check_statement(c, KW_TOP, n);
            continue;
        }
        for (const ast_node *f = n->fields; f; f = f->next)
            check_statement(c, n->kw, f);
    }
}

/* ---- the IR: geometry converted, values computed ---- */

static bool finite(const double *v, size_t n) {
    for (size_t i = 0; i < n; i++)
        if (!isfinite(v[i])) return false;
    return true;
}

static npsoff_span line_span(uint32_t line) {
    npsoff_span at = {line, line ? 1 : 0, line, line ? 1 : 0};
    return at;
}

/* Polygons and lines are not in the AST (they stream into the IR), so their coordinates are
 * checked here: one error at the first with a vertex past a double, counting the others. */
bool check_finite_vertices(check_ctx *c, const npsoff_ir *ir) {
    bool all_finite = true;
    for (size_t i = 0; i < ir->nvertices && all_finite; i++)
        all_finite = finite(ir->vertices[i], 3);
    if (all_finite) return true;
    uint32_t first_line = 0;
    size_t bad = 0;
    for (size_t i = 0; i < ir->npolygons + ir->nlines; i++) {
        bool is_poly = i < ir->npolygons;
        uint32_t start = is_poly ? ir->polygons[i].first : ir->lines[i - ir->npolygons].first;
        uint32_t count = is_poly ? ir->polygons[i].count : ir->lines[i - ir->npolygons].count;
        for (uint32_t k = 0; k < count; k++) {
            if (finite(ir->vertices[ir->corners[start + k]], 3)) continue;
            if (bad++ == 0) first_line = is_poly ? ir->polygons[i].line : ir->lines[i - ir->npolygons].line;
            break;
        }
    }
    char more[64] = "";
    if (bad > 1)
        snprintf(more, sizeof more, " (and %zu more %s)", bad - 1,
                 bad == 2 ? "polygon or line" : "polygons and lines");
    check_report(c, NPSOFF_RULE_NON_FINITE, line_span(first_line),
                 "a vertex here is too large for a double once converted to meters%s", more);
    npsoff_diags_hint(c->sink, "write the geometry in a larger unit, or with smaller numbers");
    return false;
}

/* The line of a polygon using the vertex farthest from the origin, where a too-large object
 * is most likely mistyped (0: the whole file). */
static uint32_t farthest_line(const npsoff_ir *ir) {
    double far = -1;
    uint32_t line = 0;
    for (size_t i = 0; i < ir->npolygons; i++) {
        const npsoff_polygon *p = &ir->polygons[i];
        for (uint32_t k = 0; k < p->count; k++) {
            const double *v = ir->vertices[ir->corners[p->first + k]];
            double m = fmax(fabs(v[0]), fmax(fabs(v[1]), fabs(v[2])));
            if (m > far) {
                far = m;
                line = p->line;
            }
        }
    }
    return line;
}

void check_finite_ir(check_ctx *c, const npsoff_ir *ir) {
    const npsoff_physics *ph = &ir->physics;
    const struct {
        const double *v;
        size_t n;
        const char *name;
        bool mass_property;
    } values[] = {
        {&ph->mass, 1, "mass", true},
        {&ph->density, 1, "density", true},
        {ph->center_of_mass, 3, "centre of mass", true},
        {&ph->inertia[0][0], 9, "inertia", true},
        {&ph->volume, 1, "volume", false},
        {&ph->surface_area, 1, "surface area", false},
        {ph->sphere_center, 3, "bounding sphere", false},
        {&ph->sphere_radius, 1, "bounding sphere", false},
        {ph->box_min, 3, "bounding box", false},
        {ph->box_max, 3, "bounding box", false},
        {&ph->bv_longitude, 1, "extents", false},
        {&ph->bv_vertical, 1, "extents", false},
        {&ph->bv_latitude, 1, "extents", false},
        {ph->viewpoint, 3, "viewpoint", false},
    };
    const char *bad[sizeof values / sizeof *values];
    size_t nbad = 0;
    bool mass_property = false;
    for (size_t i = 0; i < sizeof values / sizeof *values; i++) {
        if (finite(values[i].v, values[i].n)) continue;
        if (nbad > 0 && strcmp(bad[nbad - 1], values[i].name) == 0) continue; /* named already */
        mass_property |= values[i].mass_property;
        bad[nbad++] = values[i].name;
    }
    /* "its volume", "its volume and surface area", "its volume, surface area and extents" */
    char names[256] = "";
    size_t len = 0;
    for (size_t i = 0; i < nbad; i++) {
        const char *sep = i == 0 ? "" : i + 1 == nbad ? " and " : ", ";
        int w = snprintf(names + len, sizeof names - len, "%s%s", sep, bad[i]);
        if (w > 0 && (size_t)w < sizeof names - len) len += (size_t)w;
    }
    if (nbad == 0) return;
    check_report(c, NPSOFF_RULE_NON_FINITE, line_span(farthest_line(ir)),
                 "the object is too large for a double: its %s %s not finite", names,
                 nbad == 1 ? "is" : "are");
    if (mass_property)
        npsoff_diags_hint(c->sink,
                          "scale the geometry down or write it in a larger unit, or give 'mass_amount', "
                          "'mass_center' and 'inertia' in 'defphysics'");
    else
        npsoff_diags_hint(c->sink, "scale the geometry down, or write it in a larger unit");
}
