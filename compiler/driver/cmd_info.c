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
#include "npsoff/ir.h"
#include "render.h"

const char cmd_info_usage[] =
    "usage: offc info [--format=text|json] FILE\n"
    "\n"
    "Compile FILE and print what offc knows about the object, in SI units: mass properties,\n"
    "bounding volumes, viewpoint, forces, and which values were computed from the geometry.\n"
    "Problems in the file are reported on stderr as 'offc lint' reports them.  A binary .offb\n"
    "file (known by its content) is loaded instead, and shows what its text showed, the\n"
    "computed markers and the name of that text included.  FILE may be '-' (standard\n"
    "input) or a pipe, read once; a directory or a device is refused.\n"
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
};

static void json_vec(const double *v, int n) {
    putchar('[');
    for (int i = 0; i < n; i++) {
        if (i) putchar(',');
        offc_json_number(stdout, v[i]);
    }
    putchar(']');
}

static void json_key(const char *key, bool first) {
    if (!first) putchar(',');
    offc_json_string(stdout, key);
    putchar(':');
}

static void print_json(const npsoff_ir *ir, const char *path) {
    const npsoff_physics *p = &ir->physics;
    const npsoff_units *u = &ir->units;
    json_key("path", true), offc_json_string(stdout, path);
    printf(",\"units\":{");
    json_key("length", true), offc_json_string(stdout, u->length);
    json_key("force", false), offc_json_string(stdout, u->force);
    json_key("mass", false), offc_json_string(stdout, u->mass);
    json_key("angle", false), offc_json_string(stdout, u->angle);
    json_key("time", false), offc_json_string(stdout, u->time);
    json_key("declared", false), fputs(u->declared ? "true" : "false", stdout);
    putchar('}');
    json_key("volume", false), offc_json_number(stdout, p->volume);
    json_key("surface_area", false), offc_json_number(stdout, p->surface_area);
    json_key("closed", false), fputs(p->closed ? "true" : "false", stdout);
    json_key("mass", false), offc_json_number(stdout, p->mass);
    json_key("density", false), offc_json_number(stdout, p->density);
    json_key("center_of_mass", false), json_vec(p->center_of_mass, 3);
    json_key("inertia", false);
    putchar('[');
    for (int i = 0; i < 3; i++) {
        if (i) putchar(',');
        json_vec(p->inertia[i], 3);
    }
    putchar(']');
    printf(",\"bounding_sphere\":{");
    json_key("center", true), json_vec(p->sphere_center, 3);
    json_key("radius", false), offc_json_number(stdout, p->sphere_radius);
    printf("},\"bounding_box\":{");
    json_key("min", true), json_vec(p->box_min, 3);
    json_key("max", false), json_vec(p->box_max, 3);
    putchar('}');
    json_key("bv_longitude", false), offc_json_number(stdout, p->bv_longitude);
    json_key("bv_vertical", false), offc_json_number(stdout, p->bv_vertical);
    json_key("bv_latitude", false), offc_json_number(stdout, p->bv_latitude);
    json_key("viewpoint", false), json_vec(p->viewpoint, 3);
    json_key("elasticity", false), offc_json_number(stdout, p->elasticity);
    /* 0 when computed: the runtime derives them per bent polygon from its mass share. */
    json_key("bend_stiffness", false), offc_json_number(stdout, p->bend_stiffness);
    json_key("bend_damping", false), offc_json_number(stdout, p->bend_damping);
    json_key("polygons", false), printf("%zu", ir->npolygons);
    json_key("vertices", false), printf("%zu", ir->nvertices);
    json_key("lines", false), printf("%zu", ir->nlines);
    json_key("primitives", false), printf("%zu", ir->nprimitives);
    json_key("materials", false), printf("%zu", ir->nmaterials);
    json_key("forces", false);
    putchar('[');
    for (size_t i = 0; i < ir->nforces; i++) {
        const npsoff_force *f = &ir->forces[i];
        printf("%s{", i ? "," : "");
        json_key("name", true), offc_json_string(stdout, f->name);
        json_key("type", false), offc_json_string(stdout, f->type == NPSOFF_DEFORMING ? "deforming" : "non-deforming");
        json_key("origin", false), json_vec(f->origin, 3);
        json_key("direction", false), json_vec(f->direction, 3);
        json_key("magnitude", false), offc_json_number(stdout, f->magnitude);
        json_key("asleep", false), fputs(f->asleep ? "true" : "false", stdout);
        putchar('}');
    }
    putchar(']');
    json_key("global_forces", false);
    putchar('[');
    static const char *gtypes[] = {"gravity", "constant", "drag"};
    for (size_t i = 0; i < ir->nglobal_forces; i++) {
        const npsoff_global_force *g = &ir->global_forces[i];
        printf("%s{", i ? "," : "");
        json_key("name", true), offc_json_string(stdout, g->name);
        json_key("type", false), offc_json_string(stdout, gtypes[g->type]);
        json_key("direction", false), json_vec(g->direction, 3);
        json_key("asleep", false), fputs(g->asleep ? "true" : "false", stdout);
        putchar('}');
    }
    putchar(']');
    json_key("computed", false);
    putchar('[');
    bool first = true;
    for (size_t i = 0; i < sizeof computed_keys / sizeof computed_keys[0]; i++)
        if (p->computed & computed_keys[i].bit) {
            if (!first) putchar(',');
            offc_json_string(stdout, computed_keys[i].key);
            first = false;
        }
    putchar(']');
}

static const char *mark(const npsoff_physics *p, uint32_t bit) { return p->computed & bit ? "  (computed)" : ""; }

static void print_text(const npsoff_ir *ir, const char *path) {
    const npsoff_physics *p = &ir->physics;
    const npsoff_units *u = &ir->units;
    printf("%s\n", path);
    printf("  units            %s, %s, %s, %s, %s%s\n", u->length, u->force, u->mass, u->angle, u->time,
           u->declared ? "" : "  (none declared: SI assumed)");
    printf("  geometry         %zu polygons, %zu vertices, %zu lines, %zu primitives, %s\n", ir->npolygons,
           ir->nvertices, ir->nlines, ir->nprimitives, p->closed ? "closed" : "open");
    printf("  volume           %.6g m^3\n", p->volume);
    printf("  surface area     %.6g m^2\n", p->surface_area);
    printf("  density          %.6g kg/m^3%s\n", p->density, mark(p, NPSOFF_COMPUTED_DENSITY));
    printf("  mass             %.6g kg%s\n", p->mass, mark(p, NPSOFF_COMPUTED_MASS));
    printf("  centre of mass   %.6g %.6g %.6g m%s\n", p->center_of_mass[0], p->center_of_mass[1], p->center_of_mass[2],
           mark(p, NPSOFF_COMPUTED_CENTER_OF_MASS));
    printf("  inertia          %12.6g %12.6g %12.6g kg m^2%s\n", p->inertia[0][0], p->inertia[0][1], p->inertia[0][2],
           mark(p, NPSOFF_COMPUTED_INERTIA));
    for (int i = 1; i < 3; i++)
        printf("                   %12.6g %12.6g %12.6g\n", p->inertia[i][0], p->inertia[i][1], p->inertia[i][2]);
    printf("  bounding sphere  centre %.6g %.6g %.6g m, radius %.6g m%s\n", p->sphere_center[0], p->sphere_center[1],
           p->sphere_center[2], p->sphere_radius, mark(p, NPSOFF_COMPUTED_BOUNDING_SPHERE));
    printf("  bounding box     %.6g %.6g %.6g to %.6g %.6g %.6g m\n", p->box_min[0], p->box_min[1], p->box_min[2],
           p->box_max[0], p->box_max[1], p->box_max[2]);
    printf("  extents          longitude %.6g, vertical %.6g, latitude %.6g m\n", p->bv_longitude, p->bv_vertical,
           p->bv_latitude);
    printf("  viewpoint        %.6g %.6g %.6g m%s\n", p->viewpoint[0], p->viewpoint[1], p->viewpoint[2],
           mark(p, NPSOFF_COMPUTED_VIEWPOINT));
    printf("  elasticity       %.6g%s\n", p->elasticity, mark(p, NPSOFF_COMPUTED_ELASTICITY));
    if (p->computed & NPSOFF_COMPUTED_BEND_STIFFNESS)
        printf("  bend stiffness   per polygon, critically damped at 10 Hz  (computed)\n");
    else
        printf("  bend stiffness   %.6g N/m\n", p->bend_stiffness);
    if (p->computed & NPSOFF_COMPUTED_BEND_DAMPING)
        printf("  bend damping     per polygon, critical  (computed)\n");
    else
        printf("  bend damping     %.6g N s/m\n", p->bend_damping);
    if (ir->nforces) printf("  forces\n");
    for (size_t i = 0; i < ir->nforces; i++) {
        const npsoff_force *f = &ir->forces[i];
        printf("    %-20s %-13s origin %.6g %.6g %.6g m, direction %.6g %.6g %.6g, %.6g N%s\n", f->name,
               f->type == NPSOFF_DEFORMING ? "deforming" : "non-deforming", f->origin[0], f->origin[1], f->origin[2],
               f->direction[0], f->direction[1], f->direction[2], f->magnitude, f->asleep ? ", asleep" : "");
    }
    if (ir->nglobal_forces) printf("  global forces\n");
    static const char *gtypes[] = {"gravity", "constant", "drag"};
    for (size_t i = 0; i < ir->nglobal_forces; i++)
        printf("    %-20s %s%s\n", ir->global_forces[i].name, gtypes[ir->global_forces[i].type],
               ir->global_forces[i].asleep ? ", asleep" : "");
    if (ir->nmaterials || ir->nlights || ir->ntextures || ir->ncontrols || ir->nmappings)
        printf("  definitions      %zu materials, %zu lights, %zu light models, %zu textures, %zu controls, %zu mappings\n",
               ir->nmaterials, ir->nlights, ir->nlmodels, ir->ntextures, ir->ncontrols, ir->nmappings);
}

int cmd_info(int argc, char **argv) {
    bool json = false;
    const char *path = NULL;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--format=json") == 0 || (strcmp(argv[i], "--format") == 0 && i + 1 < argc &&
                                                      strcmp(argv[i + 1], "json") == 0 && ++i)) {
            json = true;
        } else if (strcmp(argv[i], "--format=text") == 0 ||
                   (strcmp(argv[i], "--format") == 0 && i + 1 < argc && strcmp(argv[i + 1], "text") == 0 && ++i)) {
            json = false;
        } else if (argv[i][0] == '-' && argv[i][1] != '\0') {
            fprintf(stderr, "offc: unknown option '%s'\nTry 'offc info --help' for more information.\n", argv[i]);
            return OFFC_EXIT_USAGE;
        } else if (path) {
            fprintf(stderr, "offc: info takes one file\n");
            return OFFC_EXIT_USAGE;
        } else {
            path = argv[i];
        }
    }
    if (!path) {
        fputs(cmd_info_usage, stderr);
        return OFFC_EXIT_USAGE;
    }
    offc_input in;
    char why[PATH_MAX + 256];
    if (!offc_input_open(&in, path, OFFC_INPUT_STREAM_MAX, why, sizeof why)) {
        fprintf(stderr, "offc: %s\n", why);
        return OFFC_EXIT_USAGE;
    }
    npsoff_diags *sink = npsoff_diags_new(0);
    if (!sink) {
        offc_input_close(&in);
        fprintf(stderr, "offc: out of memory\n");
        return OFFC_EXIT_USAGE;
    }
    npsoff_ir *ir = NULL;
    npsoff_status st = offc_input_compile(&in, NULL, sink, &ir, why, sizeof why);
    if (st == NPSOFF_ERR_IO || st == NPSOFF_ERR_NOMEM || st == NPSOFF_ERR_ARGUMENT) {
        if (st == NPSOFF_ERR_IO)
            fprintf(stderr, "offc: %s\n", why);
        else
            fprintf(stderr, "offc: cannot read '%s': %s\n", in.name, npsoff_status_string(st));
        npsoff_diags_free(sink);
        offc_input_close(&in);
        return OFFC_EXIT_USAGE;
    }
    if (npsoff_diags_count(sink)) {
        /* Problems go to stderr exactly as lint shows them; warnings do not stop info. */
        offc_render r;
        offc_render_options ro = {OFFC_FORMAT_TEXT, false, false, true};
        size_t size;
        const void *source = offc_input_source(&in, &size);
        offc_render_begin(&r, &ro);
        offc_render_file(&r, in.name, sink, source, size);
        offc_render_end(&r);
    }
    npsoff_diags_free(sink);
    if (!ir) {
        offc_input_close(&in);
        return OFFC_EXIT_ERRORS;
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
    offc_input_close(&in);
    return OFFC_EXIT_OK;
}
