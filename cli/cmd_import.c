/* cmd_import.c - `offc import`: another format's file as NPSOFF text (the interop library,
 * docs/interop.md); this file parses the options, reports and writes. */
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "exitcodes.h"
#include "input.h"
#include "interop_opts.h"
#include "npsoff/interop.h"
#include "options.h"
#include "output.h"
#include "suggest.h"

const char cmd_import_usage[] =
    "usage: offc import [options] IN -o OUT.off\n"
    "       offc import --list\n"
    "\n"
    "Import a model from another format as an NPSOFF object.  Geomview OFF (OFF, COFF, NOFF,\n"
    "CNOFF, 4OFF, nOFF, STOFF, as text) is read by offc's own reader; everything else by the\n"
    "system's Assimp library: OBJ (+MTL), STL, PLY, glTF 2.0 and GLB, Collada, 3DS, FBX, X3D\n"
    "and the rest --list shows.  Meshes become one defpmesh (or defpoly statements when their\n"
    "faces have several materials), node transforms applied, in NPSOFF's axes (X forward,\n"
    "Y up, Z right) and metres; materials, textures and lights are carried as docs/interop.md\n"
    "maps them, and a glTF's KHR_physics_rigid_bodies body as defphysics.  What cannot be\n"
    "carried (cameras, animations, skins, texture coordinates...) is listed as a note.  The\n"
    "same input gives the same bytes, and the output lints without errors; its mass\n"
    "properties are computed when it is compiled, as for any file.  An output of at most\n"
    "50,000 polygons and lines is compiled once more and lint's warnings printed as notes; a\n"
    "larger one is not (it would take ten times the input's memory): run offc lint on it.\n"
    "\n"
    "A file that is corrupt, truncated, unsupported or empty is one error naming the format,\n"
    "and nothing is written.  A regular OUT is replaced atomically; '-' is standard output.\n"
    "\n"
    "Options:\n"
    "  -o, --output=OUT  the NPSOFF file to write ('-': standard output)\n"
    "  --units=UNIT      the input's length unit: meters, centimeters, millimeters,\n"
    "                    kilometers, inches, feet, yards, miles (m, cm, mm, km, in, ft,\n"
    "                    yd, mi); default: the format's (millimeters for STL, an FBX\n"
    "                    file's UnitScaleFactor or centimeters, else meters; glTF is\n"
    "                    meters by definition)\n"
    "  --up=AXIS         the input's up axis: +x, -x, +y, -y, +z, -z; default: the format's\n"
    "                    (+z for STL and PLY, else +y)\n"
    "  --forward=AXIS    the input's forward axis; default: the format's (+z for glTF and\n"
    "                    GLB, -z for OBJ and OFF, +y for STL and PLY, else +z)\n"
    "  --scale=S         multiply every length by S as well\n"
    "  --name=NAME       the object's name (default: the input's file name)\n"
    "  --list            list the formats offc imports, by extension\n"
    "  -q, --quiet       do not print the notes\n"
    "  -h, --help        show this help\n"
    "\n"
    "Exit status: 0 imported, 1 the input could not be imported, 2 a usage error or a file\n"
    "that could not be read or written.\n";

static const char *const option_names[] = {"--output", "--units", "--up",    "--forward", "--scale",
                                           "--name",   "--list",  "--quiet", "--help"};
#define COUNT(a) (sizeof(a) / sizeof((a)[0]))

static int usage(const char *fmt, const char *arg) {
    fputs("offc: ", stderr);
    fprintf(stderr, fmt, arg);
    fputs("\nTry 'offc import --help' for more information.\n", stderr);
    return CLI_EXIT_USAGE;
}

static int list(void) {
    char *text = NULL;
    size_t size = 0;
    npsoff_status st = npsoff_import_formats(&text, &size);
    if (st != NPSOFF_OK) {
        fputs(st == NPSOFF_ERR_IO ? "offc: Assimp, which reads the formats, could not be loaded\n"
                                  : "offc: out of memory\n",
              stderr);
        return CLI_EXIT_USAGE;
    }
    fwrite(text, 1, size, stdout);
    free(text);
    return CLI_EXIT_OK;
}

int cmd_import(int argc, char **argv) {
    npsoff_interop_options o;
    memset(&o, 0, sizeof o);
    const char *in = NULL, *out = NULL;
    bool want_list = false, quiet = false, options_done = false;
    for (int i = 1; i < argc; i++) {
        char *arg = argv[i], *value;
        if (options_done || arg[0] != '-' || arg[1] == '\0') {
            if (in) return usage("import reads one file; '%s' is a second", arg);
            in = arg;
            continue;
        }
        int taken = cli_interop_option("import", argc, argv, &i, &o);
        if (taken < 0) return CLI_EXIT_USAGE;
        if (taken) continue;
        if (strcmp(arg, "--") == 0) {
            options_done = true;
        } else if (strcmp(arg, "--list") == 0) {
            want_list = true;
        } else if (strcmp(arg, "-q") == 0 || strcmp(arg, "--quiet") == 0) {
            quiet = true;
        } else if ((value = cli_option_value(argc, argv, &i, "--output")) != NULL ||
                   (value = cli_option_value(argc, argv, &i, "-o")) != NULL) {
            if (!*value) return usage("%s needs a file name", "--output");
            out = value;
        } else {
            arg[strcspn(arg, "=")] = '\0';
            const char *guess = cli_suggest(arg, option_names, COUNT(option_names));
            fprintf(stderr, "offc: unknown option '%s'", arg);
            if (guess) fprintf(stderr, "; did you mean '%s'?", guess);
            fputs("\nTry 'offc import --help' for more information.\n", stderr);
            return CLI_EXIT_USAGE;
        }
    }
    if (want_list) return in || out ? usage("%s", "--list takes no files") : list();
    if (!in) return usage("%s", "'import' needs an input file");
    if (!out) return usage("%s", "'import' needs -o OUT.off ('-' for standard output)");
    if (strcmp(in, "-") == 0)
        return usage("%s", "import reads a named file, not standard input (OBJ finds its MTL beside it)");
    cli_file_id in_id = cli_input_id(in), out_id = cli_output_id(out);
    if (cli_file_id_equal(&in_id, &out_id)) {
        fprintf(stderr, "offc: refusing to write '%s': it is the input\n", out);
        return CLI_EXIT_USAGE;
    }
    npsoff_interop_result r;
    npsoff_status st = npsoff_import_file(in, out, &o, &r);
    if (st != NPSOFF_OK) {
        fprintf(stderr, "offc: %s\n", r.error[0] ? r.error : npsoff_status_string(st));
        npsoff_interop_result_free(&r);
        return st == NPSOFF_ERR_INVALID ? CLI_EXIT_ERRORS : CLI_EXIT_USAGE;
    }
    if (!quiet) cli_interop_notes(in, &r);
    cli_output_error e;
    int rc = CLI_EXIT_OK;
    if (cli_output_write(out, r.data, r.size, false, &e) != 0) {
        cli_output_report(out, &e);
        rc = CLI_EXIT_USAGE;
    } else if (!quiet) {
        fprintf(stderr, "imported '%s' (%s): %zu polygon%s, %zu line%s, %zu material%s\n", in, r.format,
                r.npolygons, r.npolygons == 1 ? "" : "s", r.nlines, r.nlines == 1 ? "" : "s", r.nmaterials,
                r.nmaterials == 1 ? "" : "s");
    }
    npsoff_interop_result_free(&r);
    return rc;
}
