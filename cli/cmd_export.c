/* cmd_export.c - `offc export`: an object to glTF 2.0, GLB, OBJ+MTL, STL or PLY (the interop
 * library, docs/interop.md); this file reads the object, parses the options and writes. */
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

#include "commands.h"
#include "exitcodes.h"
#include "input.h"
#include "interop_opts.h"
#include "npsoff/compiler.h"
#include "npsoff/interop.h"
#include "options.h"
#include "output.h"
#include "render.h"
#include "suggest.h"

const char cmd_export_usage[] =
    "usage: offc export [options] IN -o OUT.{glb,gltf,obj,stl,ply}\n"
    "\n"
    "Export an object (NPSOFF text, or .offb) for other viewers and tools.  glTF 2.0 and GLB\n"
    "are written by offc: every polygon (primitives tessellated at their quality) as\n"
    "flat-shaded triangles, one primitive per material, lines as line primitives, the\n"
    "materials as metallic-roughness (docs/interop.md gives the mapping; the exact NPSOFF\n"
    "terms ride along in extras), and the physics (mass, centre of mass, principal inertia\n"
    "and its orientation, initial velocities, the bounding box as the collider, elasticity\n"
    "as restitution) in the KHR_physics_rigid_bodies and KHR_implicit_shapes extensions.\n"
    "Those are Khronos drafts: they are listed as used, never as required, so every viewer\n"
    "opens the file.  OBJ (with an MTL beside it, OUT.mtl), STL and PLY are written by\n"
    "Assimp's exporters.  Text is compiled first: a file with errors is not exported.\n"
    "The same object gives the same bytes.\n"
    "\n"
    "Options:\n"
    "  -o, --output=OUT  the file to write; its extension gives the format\n"
    "  --format=FMT      glb, gltf, obj, stl or ply, whatever OUT is called\n"
    "  --no-physics      glTF, GLB: leave the physics extensions out\n"
    "  --ascii           STL, PLY: text rather than binary\n"
    "  --units=UNIT      the output's length unit (as for import); default: the format's\n"
    "                    (millimeters for STL, else meters)\n"
    "  --up=AXIS         the output's up axis; default: the format's (+z for STL and PLY,\n"
    "                    else +y)\n"
    "  --forward=AXIS    the output's forward axis; default: the format's (+z for glTF,\n"
    "                    -z for OBJ, +y for STL and PLY)\n"
    "  --scale=S         multiply every length by 1/S as well (the inverse of import's)\n"
    "  --name=NAME       the object's name in the file (default: the input's file name)\n"
    "  -q, --quiet       do not print the notes\n"
    "  -h, --help        show this help\n"
    "\n"
    "Exit status: 0 exported, 1 the input has errors, 2 a usage error or a file that could\n"
    "not be read or written.\n";

static const char *const option_names[] = {"--output", "--format", "--no-physics", "--ascii",
                                           "--units",  "--up",     "--forward",    "--scale",
                                           "--name",   "--quiet",  "--help"};
static const char *const format_names[] = {"glb", "gltf", "obj", "stl", "ply"};
#define COUNT(a) (sizeof(a) / sizeof((a)[0]))

static int usage(const char *fmt, const char *arg) {
    fputs("offc: ", stderr);
    fprintf(stderr, fmt, arg);
    fputs("\nTry 'offc export --help' for more information.\n", stderr);
    return CLI_EXIT_USAGE;
}

static int format_of(const char *path) {
    const char *slash = strrchr(path, '/'), *dot = strrchr(path, '.');
    if (!dot || (slash && dot < slash)) return -1;
    for (size_t i = 0; i < COUNT(format_names); i++)
        if (strcasecmp(dot + 1, format_names[i]) == 0) return (int)i;
    return -1;
}

/* The input's base name without .off or .offb: the object's default name. */
static void base_name(const char *path, char *buf, size_t size) {
    const char *slash = strrchr(path, '/'), *b = slash ? slash + 1 : path;
    size_t n = strlen(b);
    if (n > 5 && strcmp(b + n - 5, ".offb") == 0)
        n -= 5;
    else if (n > 4 && strcmp(b + n - 4, ".off") == 0)
        n -= 4;
    snprintf(buf, size, "%.*s", (int)(n < 200 ? n : 200), b);
    if (strcmp(path, "-") == 0) snprintf(buf, size, "object");
}

static int write_file(const char *path, const void *data, size_t size, bool binary) {
    cli_output_error e;
    if (cli_output_write(path, data, size, binary, &e) == 0) return CLI_EXIT_OK;
    cli_output_report(path, &e);
    return CLI_EXIT_USAGE;
}

int cmd_export(int argc, char **argv) {
    npsoff_export_options o;
    memset(&o, 0, sizeof o);
    const char *in = NULL, *out = NULL;
    int format = -1;
    bool quiet = false, options_done = false;
    for (int i = 1; i < argc; i++) {
        char *arg = argv[i], *value;
        if (options_done || arg[0] != '-' || arg[1] == '\0') {
            if (in) return usage("export writes one object; '%s' is a second input", arg);
            in = arg;
            continue;
        }
        int taken = cli_interop_option("export", argc, argv, &i, &o.frame);
        if (taken < 0) return CLI_EXIT_USAGE;
        if (taken) continue;
        if (strcmp(arg, "--") == 0) {
            options_done = true;
        } else if (strcmp(arg, "--no-physics") == 0) {
            o.no_physics = true;
        } else if (strcmp(arg, "--ascii") == 0) {
            o.ascii = true;
        } else if (strcmp(arg, "-q") == 0 || strcmp(arg, "--quiet") == 0) {
            quiet = true;
        } else if ((value = cli_option_value(argc, argv, &i, "--output")) != NULL ||
                   (value = cli_option_value(argc, argv, &i, "-o")) != NULL) {
            if (!*value) return usage("%s needs a file name", "--output");
            out = value;
        } else if ((value = cli_option_value(argc, argv, &i, "--format")) != NULL) {
            if ((format = cli_option_choose("export", "format", value, format_names, COUNT(format_names))) <
                0)
                return CLI_EXIT_USAGE;
        } else {
            arg[strcspn(arg, "=")] = '\0';
            const char *guess = cli_suggest(arg, option_names, COUNT(option_names));
            fprintf(stderr, "offc: unknown option '%s'", arg);
            if (guess) fprintf(stderr, "; did you mean '%s'?", guess);
            fputs("\nTry 'offc export --help' for more information.\n", stderr);
            return CLI_EXIT_USAGE;
        }
    }
    if (!in) return usage("%s", "'export' needs an input file");
    if (!out) return usage("%s", "'export' needs -o OUT (.glb, .gltf, .obj, .stl or .ply)");
    if (format < 0) format = format_of(out);
    if (format < 0)
        return usage(
            "cannot tell the format from '%s'; name it .glb, .gltf, .obj, .stl or .ply, or give --format",
            out);
    o.format = (npsoff_export_format)format;
    if (o.no_physics && format > NPSOFF_EXPORT_GLTF)
        return usage("%s", "--no-physics applies to glTF and GLB only");
    if (o.ascii && format != NPSOFF_EXPORT_STL && format != NPSOFF_EXPORT_PLY)
        return usage("%s", "--ascii applies to STL and PLY only");
    char mtl_path[PATH_MAX + 8] = "", mtl_name[PATH_MAX + 8] = "";
    if (format == NPSOFF_EXPORT_OBJ) {
        if (strcmp(out, "-") == 0)
            return usage("%s", "OBJ output needs a file name: its MTL is written beside it");
        size_t n = strlen(out);
        if (n > 4 && strcasecmp(out + n - 4, ".obj") == 0) n -= 4;
        snprintf(mtl_path, sizeof mtl_path, "%.*s.mtl", (int)(n < PATH_MAX ? n : PATH_MAX), out);
        const char *slash = strrchr(mtl_path, '/');
        snprintf(mtl_name, sizeof mtl_name, "%s", slash ? slash + 1 : mtl_path);
        o.mtl_name = mtl_name;
    }
    char name[256];
    base_name(in, name, sizeof name);
    if (!o.frame.name) o.frame.name = name;
    cli_input input;
    char why[PATH_MAX + 256];
    if (!cli_input_open(&input, in, CLI_INPUT_STREAM_MAX, why, sizeof why)) {
        fprintf(stderr, "offc: %s\n", why);
        return CLI_EXIT_USAGE;
    }
    cli_file_id out_id = cli_output_id(out);
    if (cli_file_id_equal(&input.id, &out_id)) {
        cli_input_close(&input);
        fprintf(stderr, "offc: refusing to write '%s': it is the input\n", out);
        return CLI_EXIT_USAGE;
    }
    npsoff_diags *sink = npsoff_diags_new(0);
    npsoff_ir *ir = NULL;
    npsoff_status st = sink ? cli_input_compile(&input, NULL, sink, &ir, why, sizeof why) : NPSOFF_ERR_NOMEM;
    if (sink && npsoff_diags_count(sink)) {
        cli_render_options ro = {CLI_FORMAT_TEXT, false, false, true};
        cli_render r;
        size_t size;
        const void *source = cli_input_source(&input, &size);
        cli_render_begin(&r, &ro);
        cli_render_file(&r, input.name, sink, source, size);
        cli_render_end(&r);
    }
    npsoff_diags_free(sink);
    int rc = CLI_EXIT_OK;
    if (st != NPSOFF_OK) {
        if (st == NPSOFF_ERR_IO)
            fprintf(stderr, "offc: %s\n", why);
        else if (st != NPSOFF_ERR_INVALID)
            fprintf(stderr, "offc: cannot export '%s': %s\n", input.name, npsoff_status_string(st));
        cli_input_close(&input);
        return st == NPSOFF_ERR_INVALID ? CLI_EXIT_ERRORS : CLI_EXIT_USAGE;
    }
    npsoff_interop_result r;
    st = npsoff_export(ir, &o, &r);
    npsoff_ir_free(ir);
    cli_input_close(&input);
    if (st != NPSOFF_OK) {
        fprintf(stderr, "offc: cannot export '%s' as %s: %s\n", in, format_names[format], r.error);
        npsoff_interop_result_free(&r);
        return st == NPSOFF_ERR_INVALID ? CLI_EXIT_ERRORS : CLI_EXIT_USAGE;
    }
    if (!quiet) cli_interop_notes(in, &r);
    bool binary = format == NPSOFF_EXPORT_GLB ||
                  (!o.ascii && (format == NPSOFF_EXPORT_STL || format == NPSOFF_EXPORT_PLY));
    /* The MTL first: an OBJ is never left naming a material library that is not there. */
    if (r.extra) rc = write_file(mtl_path, r.extra, r.extra_size, false);
    if (rc == CLI_EXIT_OK) rc = write_file(out, r.data, r.size, binary);
    npsoff_interop_result_free(&r);
    return rc;
}
