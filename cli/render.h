/* render.h - print a lint run's diagnostics as GCC-style text (stderr), JSON or SARIF (stdout). */
#ifndef OFFC_RENDER_H
#define OFFC_RENDER_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <stdio.h>

#include "npsoff/diag.h"

typedef enum cli_format { CLI_FORMAT_TEXT, CLI_FORMAT_JSON, CLI_FORMAT_SARIF } cli_format;

typedef struct cli_render_options {
    cli_format format;
    bool werror; /* warnings are shown as errors and counted as errors */
    bool color;  /* text only: GCC's colours */
    bool quiet;  /* text only: no summary line */
} cli_render_options;

/* One run: a document streamed file by file, so only one file's sink need exist at a time. */
typedef struct cli_render {
    cli_render_options options;
    uint64_t files, errors, warnings, dropped; /* totals so far, after --werror */
    bool need_comma;                           /* JSON/SARIF: an entry was already written */
} cli_render;

/* Start the document (the JSON or SARIF prefix). */
void cli_render_begin(cli_render *r, const cli_render_options *options);
/* Sort and print the diagnostics of one linted file.  `data` holds the file's bytes when they
 * exist only in memory (standard input); NULL means source lines are read back from `path`. */
void cli_render_file(cli_render *r, const char *path, npsoff_diags *sink, const void *data, size_t size);
/* Finish the document: the totals, or the text summary line. */
void cli_render_end(cli_render *r);

/* JSON pieces other commands share: a quoted, escaped string (invalid UTF-8 becomes U+FFFD)
 * and a number in the shortest form that reads back to the same double (null if not finite). */
void cli_json_string(FILE *f, const char *s);
void cli_json_number(FILE *f, double v);

#endif
