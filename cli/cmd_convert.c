/* cmd_convert.c - `offc convert`: NPSOFF text to .offb and back (formats/ascii.c and
 * formats/binary.c write, the compiler and the runtime's loader read); this file only picks
 * the direction, reports and writes. */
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
#include "options.h"
#include "output.h"
#include "npsoff/compiler.h"
#include "npsoff/formats.h"
#include "render.h"
#include "suggest.h"

const char cmd_convert_usage[] =
    "usage: offc convert [options] IN... (-o OUT | --out-dir DIR)\n"
    "\n"
    "Convert objects between NPSOFF text (.off) and the binary form (.offb).  An input is\n"
    "binary when its content says so (the .offb signature), whatever its name.  Text is\n"
    "compiled first: its diagnostics are printed as 'offc lint' prints them, and a file with\n"
    "errors is not converted.  An .offb the loader rejects is reported as a [bad-binary]\n"
    "error.  Text is written in canonical form: SI units, one stable layout, the values offc\n"
    "computes left out (so they are computed again, and stay marked computed).  One failed\n"
    "input does not stop the others; the failures are named at the end.\n"
    "\n"
    "IN may be '-' (standard input) or a pipe, read once.  A regular OUT is replaced\n"
    "atomically (whole or untouched, nothing left behind); a symbolic link's target is\n"
    "replaced, never the link; a FIFO or a device is written directly; '-' is standard\n"
    "output; a directory is an error.  An OUT that is one of the inputs (by device and\n"
    "inode, whatever its name) is refused unless --overwrite-input is given.\n"
    "\n"
    "The output form is --to if given; else, for -o, the extension of OUT (.off or .offb);\n"
    "else the other form of the input.\n"
    "\n"
    "Options:\n"
    "  -o, --output=OUT  write the one input's conversion to OUT ('-': standard output)\n"
    "  --out-dir=DIR     write each input's conversion into DIR (made if missing), named\n"
    "                    after the input: NAME.off becomes NAME.offb, NAME.offb NAME.off\n"
    "  --overwrite-input allow an output to replace an input\n"
    "  --to=FORM         binary or ascii, whatever the names say\n"
    "  --compact         binary output: quantise the geometry (float32 vertices, compressed\n"
    "                    normals); the largest error that introduced is printed on stderr\n"
    "  --color=WHEN      colour the diagnostics: auto (default), always, never\n"
    "  -h, --help        show this help\n"
    "\n"
    "Exit status: 0 every input converted, 1 an input has errors or is not a valid .offb,\n"
    "2 a usage error or a file that could not be read or written.\n";

static const char *const option_names[] = {"--output", "--out-dir",        "--to", "--compact", "--color",
                                           "--help",   "--overwrite-input"};
static const char *const form_names[] = {"binary", "ascii"};
static const char *const color_names[] = {"auto", "always", "never"};
#define COUNT(a) (sizeof(a) / sizeof((a)[0]))

typedef enum form { FORM_BINARY, FORM_ASCII, FORM_UNSET } form;

typedef struct convert_args {
    const char **inputs;
    int ninputs;
    const char *output, *out_dir;
    form to;
    bool compact, overwrite_input;
    int color;
} convert_args;

/* What one input came to, for the exit status and the summary. */
typedef enum outcome { DONE = 0, FAILED_INPUT = 1, FAILED_IO = 2 } outcome;

typedef struct convert_run {
    convert_args args;
    bool progress; /* stderr is a terminal and there are several inputs */
    bool progress_shown;
    char **written; /* outputs so far, so two inputs cannot write one file */
    size_t nwritten;
    cli_file_id *ids; /* each input's identity, taken before anything is written */
} convert_run;

static int usage(const char *fmt, const char *arg) {
    fputs("offc: ", stderr);
    fprintf(stderr, fmt, arg);
    fputs("\nTry 'offc convert --help' for more information.\n", stderr);
    return CLI_EXIT_USAGE;
}

static bool ends_with(const char *s, const char *suffix) {
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcmp(s + n - m, suffix) == 0;
}

static int parse_args(int argc, char **argv, convert_args *a) {
    bool options_done = false;
    memset(a, 0, sizeof *a);
    a->to = FORM_UNSET;
    a->inputs = (const char **)argv; /* the inputs are gathered at the front of argv */
    for (int i = 1; i < argc; i++) {
        char *arg = argv[i], *value;
        if (options_done || arg[0] != '-' || arg[1] == '\0') {
            a->inputs[a->ninputs++] = arg;
            continue;
        }
        if (strcmp(arg, "--") == 0) {
            options_done = true;
        } else if (strcmp(arg, "--compact") == 0) {
            a->compact = true;
        } else if (strcmp(arg, "--overwrite-input") == 0) {
            a->overwrite_input = true;
        } else if ((value = cli_option_value(argc, argv, &i, "--output")) != NULL ||
                   (value = cli_option_value(argc, argv, &i, "-o")) != NULL) {
            if (!*value) return usage("%s needs a file name", "--output");
            a->output = value;
        } else if ((value = cli_option_value(argc, argv, &i, "--out-dir")) != NULL) {
            if (!*value) return usage("%s needs a directory", "--out-dir");
            a->out_dir = value;
        } else if ((value = cli_option_value(argc, argv, &i, "--to")) != NULL) {
            int f = cli_option_choose("convert", "form", value, form_names, COUNT(form_names));
            if (f < 0) return CLI_EXIT_USAGE;
            a->to = (form)f;
        } else if ((value = cli_option_value(argc, argv, &i, "--color")) != NULL) {
            if ((a->color =
                     cli_option_choose("convert", "colour mode", value, color_names, COUNT(color_names))) < 0)
                return CLI_EXIT_USAGE;
        } else {
            arg[strcspn(arg, "=")] = '\0'; /* "--too=ascii" is a mistyped "--to" */
            const char *guess = cli_suggest(arg, option_names, COUNT(option_names));
            fprintf(stderr, "offc: unknown option '%s'", arg);
            if (guess) fprintf(stderr, "; did you mean '%s'?", guess);
            fputs("\nTry 'offc convert --help' for more information.\n", stderr);
            return CLI_EXIT_USAGE;
        }
    }
    if (a->ninputs == 0) return usage("%s", "'convert' needs an input file");
    if (a->output && a->out_dir) return usage("%s", "-o and --out-dir cannot be used together");
    if (!a->output && !a->out_dir) return usage("%s", "'convert' needs -o OUT (one input) or --out-dir DIR");
    if (a->output && a->ninputs > 1)
        return usage("-o writes one file, but %s inputs were given; use --out-dir for several",
                     a->ninputs == 2 ? "two" : "several");
    if (cli_input_count_stdin(a->inputs, a->ninputs) > 1)
        return usage("%s", "'-' is given twice, but standard input can be read only once");
    if (a->out_dir && cli_input_count_stdin(a->inputs, a->ninputs))
        return usage("%s", "standard input ('-') has no name for --out-dir to name its output after; use -o");
    if (a->compact && a->to == FORM_ASCII)
        return usage("%s", "--compact applies to binary output, not --to=ascii");
    if (a->output && a->to == FORM_UNSET) {
        /* The name of OUT says which form, when it is one of ours. */
        if (ends_with(a->output, ".offb"))
            a->to = FORM_BINARY;
        else if (ends_with(a->output, ".off"))
            a->to = FORM_ASCII;
    }
    return CLI_EXIT_OK;
}

static bool want_color(int when) {
    const char *no_color = getenv("NO_COLOR");
    return when == 1 || (when == 0 && isatty(fileno(stderr)) && !(no_color && no_color[0]));
}

/* ---- progress ---- */

/* "[3/10] name" on a terminal, overwritten in place; erased before anything else is said. */
static void progress_clear(convert_run *run) {
    if (!run->progress_shown) return;
    fputs("\r\033[K", stderr);
    fflush(stderr);
    run->progress_shown = false;
}

static void progress_show(convert_run *run, int i, const char *name) {
    if (!run->progress) return;
    fprintf(stderr, "\r[%d/%d] %s\033[K", i + 1, run->args.ninputs, name);
    fflush(stderr);
    run->progress_shown = true;
}

/* ---- one input ---- */

/* Prints a file's diagnostics as lint does (without lint's summary line). */
static void report(convert_run *run, const cli_input *in, npsoff_diags *sink) {
    if (!npsoff_diags_count(sink)) return;
    progress_clear(run);
    cli_render_options options = {CLI_FORMAT_TEXT, false, want_color(run->args.color), true};
    cli_render r;
    size_t size;
    const void *source = cli_input_source(in, &size);
    cli_render_begin(&r, &options);
    cli_render_file(&r, in->name, sink, source, size);
    cli_render_end(&r);
}

/* Text compiled, an .offb loaded (one the loader rejects is a [bad-binary] error, printed as
 * lint prints it). */
static outcome read_object(convert_run *run, cli_input *in, npsoff_ir **ir) {
    npsoff_diags *sink = npsoff_diags_new(0);
    if (!sink) {
        progress_clear(run);
        fputs("offc: out of memory\n", stderr);
        return FAILED_IO;
    }
    char why[PATH_MAX + 256];
    npsoff_status st = cli_input_compile(in, NULL, sink, ir, why, sizeof why);
    report(run, in, sink);
    npsoff_diags_free(sink);
    if (st == NPSOFF_OK) return DONE;
    if (st == NPSOFF_ERR_INVALID) return FAILED_INPUT; /* its errors were just printed */
    progress_clear(run);
    if (st == NPSOFF_ERR_IO)
        fprintf(stderr, "offc: %s\n", why);
    else
        fprintf(stderr, "offc: cannot convert '%s': %s\n", in->name, npsoff_status_string(st));
    return FAILED_IO;
}

/* DIR/NAME with NAME's extension replaced by the output form's. */
static char *output_path(const char *dir, const char *input, form to) {
    const char *base = strrchr(input, '/');
    base = base ? base + 1 : input;
    size_t n = strlen(base);
    if (ends_with(base, ".offb"))
        n -= 5;
    else if (ends_with(base, ".off"))
        n -= 4;
    const char *ext = to == FORM_BINARY ? ".offb" : ".off";
    size_t dn = strlen(dir);
    bool slash = dn > 0 && dir[dn - 1] == '/';
    size_t size = dn + 1 + n + strlen(ext) + 1;
    char *path = malloc(size);
    if (path) snprintf(path, size, "%s%s%.*s%s", dir, slash ? "" : "/", (int)n, base, ext);
    return path;
}

static outcome write_output(convert_run *run, const char *out, const void *data, size_t size, form to) {
    cli_output_error e;
    if (cli_output_write(out, data, size, to == FORM_BINARY, &e) == 0) return DONE;
    progress_clear(run);
    cli_output_report(out, &e);
    return FAILED_IO;
}

/* An output that is an input (the same file, by device and inode, whatever the names) would
 * lose the input: refused unless --overwrite-input says it is meant. */
static outcome check_not_input(convert_run *run, const char *dest) {
    if (run->args.overwrite_input) return DONE;
    cli_file_id out = cli_output_id(dest);
    for (int i = 0; i < run->args.ninputs; i++)
        if (cli_file_id_equal(&out, &run->ids[i])) {
            progress_clear(run);
            fprintf(
                stderr,
                "offc: refusing to write '%s': it is the input '%s'; give --overwrite-input to replace it\n",
                dest, run->args.inputs[i]);
            return FAILED_IO;
        }
    return DONE;
}

/* The bytes of ir in the output form. */
static outcome encode(convert_run *run, const npsoff_ir *ir, const char *in, const char *out, form to,
                      void **data, size_t *size) {
    npsoff_status st;
    if (to == FORM_ASCII) {
        char *text = NULL;
        st = npsoff_write_ascii(ir, &text, size);
        *data = text;
    } else {
        npsoff_binary_options options = {run->args.compact};
        double max_error = 0, max_normal_error = 0;
        st = npsoff_write_binary(ir, &options, data, size, &max_error, &max_normal_error);
        if (st == NPSOFF_OK && run->args.compact) {
            progress_clear(run);
            fprintf(stderr, "offc: %s: compact: vertices moved by up to %g m, normals by up to %g rad\n", out,
                    max_error, max_normal_error);
        }
    }
    if (st == NPSOFF_OK) return DONE;
    progress_clear(run);
    fprintf(stderr, "offc: cannot convert '%s' to %s: %s\n", in, to == FORM_ASCII ? "NPSOFF text" : ".offb",
            st == NPSOFF_ERR_INVALID ? "the object has a value the format cannot express"
                                     : npsoff_status_string(st));
    return st == NPSOFF_ERR_INVALID ? FAILED_INPUT : FAILED_IO;
}

static outcome convert_one(convert_run *run, const char *path) {
    cli_input in;
    char why[PATH_MAX + 256];
    if (!cli_input_open(&in, path, CLI_INPUT_STREAM_MAX, why, sizeof why)) {
        progress_clear(run);
        fprintf(stderr, "offc: %s\n", why);
        return FAILED_IO;
    }
    form to = run->args.to != FORM_UNSET ? run->args.to : in.binary ? FORM_ASCII : FORM_BINARY;

    char *out = run->args.output ? NULL : output_path(run->args.out_dir, path, to);
    const char *dest = run->args.output ? run->args.output : out;
    if (!dest) {
        cli_input_close(&in);
        progress_clear(run);
        fputs("offc: out of memory\n", stderr);
        return FAILED_IO;
    }
    for (size_t i = 0; i < run->nwritten; i++)
        if (strcmp(run->written[i], dest) == 0) {
            cli_input_close(&in);
            progress_clear(run);
            fprintf(stderr, "offc: '%s' would write '%s' again, over an earlier input's output; skipped\n",
                    path, dest);
            free(out);
            return FAILED_INPUT;
        }

    npsoff_ir *ir = NULL;
    outcome o = check_not_input(run, dest);
    if (o == DONE) o = read_object(run, &in, &ir);
    void *data = NULL;
    size_t size = 0;
    if (o == DONE) o = encode(run, ir, in.name, dest, to, &data, &size);
    /* A loaded object may point into its input: encode before freeing either. */
    npsoff_ir_free(ir);
    cli_input_close(&in);
    if (o == DONE) o = write_output(run, dest, data, size, to);
    npsoff_free(data);
    if (o == DONE) {
        char **grown = realloc(run->written, (run->nwritten + 1) * sizeof *grown);
        char *copy = strdup(dest);
        if (grown) run->written = grown;
        if (grown && copy)
            run->written[run->nwritten++] = copy;
        else
            free(copy);
    }
    free(out);
    return o;
}

/* "converted 8 of 10 files; failed: a.off, b.offb" */
static void summary(convert_run *run, const outcome *outcomes) {
    int n = run->args.ninputs, done = 0;
    for (int i = 0; i < n; i++)
        done += outcomes[i] == DONE;
    fprintf(stderr, "converted %d of %d file%s", done, n, n == 1 ? "" : "s");
    const char *sep = "; failed: ";
    for (int i = 0; i < n; i++)
        if (outcomes[i] != DONE) {
            fprintf(stderr, "%s%s", sep, run->args.inputs[i]);
            sep = ", ";
        }
    fputc('\n', stderr);
}

int cmd_convert(int argc, char **argv) {
    convert_run run;
    memset(&run, 0, sizeof run);
    int rc = parse_args(argc, argv, &run.args);
    if (rc != CLI_EXIT_OK) return rc;
    const convert_args *a = &run.args;
    if (a->out_dir) {
        struct stat st;
        if (stat(a->out_dir, &st) != 0) {
            if (errno != ENOENT || mkdir(a->out_dir, 0777) != 0) {
                fprintf(stderr, "offc: cannot make the output directory '%s': %s\n", a->out_dir,
                        strerror(errno));
                return CLI_EXIT_USAGE;
            }
        } else if (!S_ISDIR(st.st_mode)) {
            return usage("--out-dir '%s' is not a directory", a->out_dir);
        }
    }
    run.progress = a->ninputs > 1 && isatty(fileno(stderr));
    outcome *outcomes = calloc((size_t)a->ninputs, sizeof *outcomes);
    run.ids = calloc((size_t)a->ninputs, sizeof *run.ids);
    if (!outcomes || !run.ids) {
        free(outcomes);
        free(run.ids);
        fputs("offc: out of memory\n", stderr);
        return CLI_EXIT_USAGE;
    }
    for (int i = 0; i < a->ninputs; i++)
        run.ids[i] = cli_input_id(a->inputs[i]);
    int worst = DONE;
    for (int i = 0; i < a->ninputs; i++) {
        progress_show(&run, i, a->inputs[i]);
        outcomes[i] = convert_one(&run, a->inputs[i]);
        if ((int)outcomes[i] > worst) worst = (int)outcomes[i];
    }
    progress_clear(&run);
    if (a->ninputs > 1) summary(&run, outcomes);
    for (size_t i = 0; i < run.nwritten; i++)
        free(run.written[i]);
    free(run.written);
    free(run.ids);
    free(outcomes);
    return worst == DONE ? CLI_EXIT_OK : worst == FAILED_INPUT ? CLI_EXIT_ERRORS : CLI_EXIT_USAGE;
}
