/* cmd_normalise.c - `offc normalise`: rewrite a file into other units (npsoff_normalise_buffer,
 * compiler/normalise.c, does the work); this file only reads, reports and writes. */
#ifndef _POSIX_C_SOURCE /* the Makefile defines it; a bare compiler command may not */
#define _POSIX_C_SOURCE 200809L
#endif

#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "commands.h"
#include "exitcodes.h"
#include "input.h"
#include "npsoff/compiler.h"
#include "npsoff/formats.h"
#include "options.h"
#include "output.h"
#include "render.h"
#include "suggest.h"

const char cmd_normalise_usage[] =
    "usage: offc normalise [options] FILE\n"
    "\n"
    "Rewrite an NPSOFF file into other units.  Every number is converted by its dimension and\n"
    "replaced where it stands; defunits is updated; comments, layout and everything else are\n"
    "kept.  A file with errors is refused: its diagnostics are printed and nothing is written.\n"
    "The result goes to standard output unless -o or --in-place is given; '-' reads standard\n"
    "input, and a pipe or FIFO is read once.  A binary .offb is converted to canonical text\n"
    "first (as 'offc convert' does: it has no comments or layout to keep), then rewritten.\n"
    "'offc normalize' is the same command.\n"
    "\n"
    "Options:\n"
    "  -o, --output=OUT  write to OUT instead ('-': standard output).  A regular OUT is\n"
    "                    replaced atomically (whole or untouched); a symbolic link's target\n"
    "                    is replaced, never the link; a FIFO or device is written directly;\n"
    "                    a directory is an error.  OUT may not be FILE: use --in-place\n"
    "  -i, --in-place    replace FILE itself (atomically, keeping its permissions)\n"
    "  --units=si        the target units: meters, newtons, kilograms, seconds, radians\n"
    "                    (the default; the options below override one quantity each);\n"
    "                    --to=si is the old spelling, kept (convert's --to is a format)\n"
    "  --length=UNIT     the unit of length to write, such as feet or millimeters\n"
    "  --force=UNIT      the unit of force, such as lbf or kilonewtons\n"
    "  --mass=UNIT       the unit of mass, such as slugs or grams\n"
    "  --angle=UNIT      degrees or radians\n"
    "  --time=UNIT       the unit of time, such as minutes\n"
    "  --color=WHEN      colour the diagnostics of a refused file: auto (default), always, never\n"
    "  -h, --help        show this help\n"
    "\n"
    "Exit status: 0 written, 1 the file has errors, 2 a usage error or a file that could not\n"
    "be read or written.\n";

static const char *const option_names[] = {"--output", "--in-place", "--units", "--to",
                                           "--length", "--force",    "--mass",  "--angle",
                                           "--time",   "--color",    "--help"};
static const char *const color_names[] = {"auto", "always", "never"};
/* The option that sets each base quantity's unit, in npsoff_quantity order. */
static const char *const base_options[NPSOFF_QUANTITY_COUNT] = {"--length", "--force", "--mass", "--time",
                                                                "--angle"};
#define COUNT(a) (sizeof(a) / sizeof((a)[0]))

static int usage(const char *fmt, const char *arg) {
    fputs("offc: ", stderr);
    fprintf(stderr, fmt, arg);
    fputs("\nTry 'offc normalise --help' for more information.\n", stderr);
    return CLI_EXIT_USAGE;
}

static bool want_color(int when) {
    const char *no_color = getenv("NO_COLOR");
    return when == 1 || (when == 0 && isatty(fileno(stderr)) && !(no_color && no_color[0]));
}

/* Prints a refused file's diagnostics as `offc lint` would. */
static void report(const char *path, npsoff_diags *sink, const char *data, size_t size, int color) {
    cli_render_options options = {CLI_FORMAT_TEXT, false, want_color(color), false};
    cli_render r;
    cli_render_begin(&r, &options);
    cli_render_file(&r, path, sink, data, size);
    cli_render_end(&r);
}

typedef struct normalise_args {
    const char *file, *output;
    bool in_place;
    int color;
    npsoff_normalise_target target;
} normalise_args;

static int parse_args(int argc, char **argv, normalise_args *a) {
    bool options_done = false;
    memset(a, 0, sizeof *a);
    npsoff_normalise_target_si(&a->target);
    for (int i = 1; i < argc; i++) {
        char *arg = argv[i], *value;
        bool matched = false;
        if (options_done || arg[0] != '-' || arg[1] == '\0') {
            if (a->file) return usage("'normalise' takes one FILE; '%s' is a second", arg);
            a->file = arg;
            continue;
        }
        if (strcmp(arg, "--") == 0) {
            options_done = true;
            continue;
        }
        if (strcmp(arg, "-i") == 0 || strcmp(arg, "--in-place") == 0) {
            a->in_place = true;
            continue;
        }
        if ((value = cli_option_value(argc, argv, &i, "--output")) != NULL ||
            (value = cli_option_value(argc, argv, &i, "-o")) != NULL) {
            if (!*value) return usage("%s needs a file name", "--output");
            a->output = value;
            continue;
        }
        /* --units names units; --to, its first spelling, stays for the scripts that use it
         * (in convert, --to names a format). */
        const char *units_option = "--units";
        if ((value = cli_option_value(argc, argv, &i, units_option)) != NULL ||
            (value = cli_option_value(argc, argv, &i, units_option = "--to")) != NULL) {
            if (strcmp(value, "si") != 0) {
                fprintf(stderr,
                        "offc: unknown units '%s': %s takes 'si' (--length, --force, --mass, --time and "
                        "--angle choose others)\nTry 'offc normalise --help' for more information.\n",
                        value, units_option);
                return CLI_EXIT_USAGE;
            }
            npsoff_normalise_target_si(&a->target);
            continue;
        }
        if ((value = cli_option_value(argc, argv, &i, "--color")) != NULL) {
            a->color = -1;
            for (int c = 0; c < (int)COUNT(color_names); c++)
                if (strcmp(value, color_names[c]) == 0) a->color = c;
            if (a->color < 0) return usage("unknown colour mode '%s': auto, always or never", value);
            continue;
        }
        for (int b = 0; b < NPSOFF_QUANTITY_COUNT && !matched; b++) {
            if ((value = cli_option_value(argc, argv, &i, base_options[b])) == NULL) continue;
            char why[320];
            if (!npsoff_normalise_unit_ok((npsoff_quantity)b, value, why, sizeof why)) {
                fprintf(stderr, "offc: %s: %s\nTry 'offc normalise --help' for more information.\n",
                        base_options[b], why);
                return CLI_EXIT_USAGE;
            }
            a->target.unit[b] = value;
            matched = true;
        }
        if (matched) continue;
        arg[strcspn(arg, "=")] = '\0'; /* "--lenght=ft" is a mistyped "--length" */
        const char *guess = cli_suggest(arg, option_names, COUNT(option_names));
        fprintf(stderr, "offc: unknown option '%s'", arg);
        if (guess) fprintf(stderr, "; did you mean '%s'?", guess);
        fputs("\nTry 'offc normalise --help' for more information.\n", stderr);
        return CLI_EXIT_USAGE;
    }
    if (!a->file) return usage("%s", "'normalise' needs a FILE ('-' for standard input)");
    if (a->in_place && a->output) return usage("%s", "--in-place and --output cannot be used together");
    if (a->in_place && strcmp(a->file, "-") == 0)
        return usage("%s", "--in-place needs a FILE: standard input cannot be replaced");
    return CLI_EXIT_OK;
}

/* An .offb's object as canonical text, which the rewriter then takes like any file. */
static int binary_to_text(cli_input *in, char **text, size_t *len, int color) {
    npsoff_diags *sink = npsoff_diags_new(0);
    if (!sink) {
        fputs("offc: out of memory\n", stderr);
        return CLI_EXIT_USAGE;
    }
    npsoff_ir *ir = NULL;
    char why[PATH_MAX + 256];
    npsoff_status st = cli_input_compile(in, NULL, sink, &ir, why, sizeof why);
    if (st == NPSOFF_OK) st = npsoff_write_ascii(ir, text, len);
    npsoff_ir_free(ir);
    int rc = CLI_EXIT_OK;
    if (st == NPSOFF_ERR_INVALID && npsoff_diags_errors(sink) > 0) {
        report(in->name, sink, NULL, 0, color); /* the loader's [bad-binary] verdict */
        rc = CLI_EXIT_ERRORS;
    } else if (st != NPSOFF_OK) {
        fprintf(stderr, "offc: cannot normalise '%s': %s\n", in->name,
                st == NPSOFF_ERR_INVALID ? "the object has a value NPSOFF text cannot express"
                                         : npsoff_status_string(st));
        rc = st == NPSOFF_ERR_INVALID ? CLI_EXIT_ERRORS : CLI_EXIT_USAGE;
    }
    npsoff_diags_free(sink);
    return rc;
}

static int normalise(int argc, char **argv) {
    normalise_args a;
    int rc = parse_args(argc, argv, &a);
    if (rc != CLI_EXIT_OK) return rc;

    cli_input in;
    char why[PATH_MAX + 256];
    if (!cli_input_open(&in, a.file, CLI_INPUT_STREAM_MAX, why, sizeof why)) {
        fprintf(stderr, "offc: %s\n", why);
        return CLI_EXIT_USAGE;
    }
    const char *label = in.name;
    if (a.in_place && !in.id.valid) {
        fprintf(stderr, "offc: --in-place needs a regular FILE, and '%s' is a stream\n", label);
        cli_input_close(&in);
        return CLI_EXIT_USAGE;
    }
    if (a.in_place && in.binary) {
        fprintf(stderr, "offc: --in-place would turn the binary '%s' into text; write the text with -o\n",
                label);
        cli_input_close(&in);
        return CLI_EXIT_USAGE;
    }
    /* An output that is the input (by device and inode: "./x.off" or a link to it too) says
     * --in-place, which keeps a file already in the target units untouched. */
    if (a.output) {
        cli_file_id out_id = cli_output_id(a.output);
        if (cli_file_id_equal(&out_id, &in.id)) {
            fprintf(stderr,
                    "offc: refusing to write '%s': it is the input '%s'; use --in-place to rewrite it\n",
                    a.output, label);
            cli_input_close(&in);
            return CLI_EXIT_USAGE;
        }
    }
    const char *text = NULL;
    char *converted = NULL;
    size_t len = 0;
    if (in.binary) {
        rc = binary_to_text(&in, &converted, &len, a.color);
        text = converted;
    } else if (!cli_input_bytes(&in, &text, &len, why, sizeof why)) {
        fprintf(stderr, "offc: %s\n", why);
        rc = CLI_EXIT_USAGE;
    }
    npsoff_diags *sink = rc == CLI_EXIT_OK ? npsoff_diags_new(0) : NULL;
    if (!sink) {
        if (rc == CLI_EXIT_OK) fputs("offc: out of memory\n", stderr);
        npsoff_free(converted);
        cli_input_close(&in);
        return rc == CLI_EXIT_OK ? CLI_EXIT_USAGE : rc;
    }

    char *out = NULL;
    size_t out_len = 0;
    npsoff_status status = npsoff_normalise_buffer(label, text, len, &a.target, sink, &out, &out_len);
    if (status == NPSOFF_OK) {
        if (a.in_place && out_len == len && memcmp(out, text, len) == 0) {
            rc = CLI_EXIT_OK; /* already in these units: leave the file (and its mtime) alone */
        } else if (a.in_place || a.output) {
            const char *dest = a.in_place ? a.file : a.output;
            cli_output_error e;
            if (cli_output_write(dest, out, out_len, false, &e) != 0) {
                cli_output_report(dest, &e);
                rc = CLI_EXIT_USAGE;
            }
        } else if (fwrite(out, 1, out_len, stdout) != out_len) {
            rc = CLI_EXIT_USAGE; /* main reports the failed standard output */
        }
    } else if (npsoff_diags_errors(sink) > 0) {
        report(label, sink, text, len, a.color);
        rc = CLI_EXIT_ERRORS;
    } else if (status == NPSOFF_ERR_INVALID) {
        fprintf(stderr, "offc: cannot normalise '%s': it has errors\n", label);
        rc = CLI_EXIT_ERRORS;
    } else {
        fprintf(stderr, "offc: cannot normalise '%s': %s\n", label, npsoff_status_string(status));
        rc = CLI_EXIT_USAGE;
    }
    npsoff_normalise_free(out);
    npsoff_diags_free(sink);
    npsoff_free(converted);
    cli_input_close(&in);
    return rc;
}

int cmd_normalise(int argc, char **argv) {
    int rc = normalise(argc, argv);
    return rc;
}
