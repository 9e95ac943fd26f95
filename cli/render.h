/* render.h - print a lint run's diagnostics as GCC-style text (stderr), JSON or SARIF (stdout). */
#ifndef OFFC_RENDER_H
#define OFFC_RENDER_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <stdio.h>

#include "npsoff/diag.h"

typedef enum offc_format { OFFC_FORMAT_TEXT, OFFC_FORMAT_JSON, OFFC_FORMAT_SARIF } offc_format;

typedef struct offc_render_options {
    offc_format format;
    bool werror; /* warnings are shown as errors and counted as errors */
    bool color;  /* text only: GCC's colours */
    bool quiet;  /* text only: no summary line */
} offc_render_options;

/* One run: a document streamed file by file, so only one file's sink need exist at a time. */
typedef struct offc_render {
    offc_render_options options;
    uint64_t files, errors, warnings, dropped; /* totals so far, after --werror */
    bool need_comma;                           /* JSON/SARIF: an entry was already written */
} offc_render;

/* Start the document (the JSON or SARIF prefix). */
void offc_render_begin(offc_render *r, const offc_render_options *options);
/* Sort and print the diagnostics of one linted file.  `data` holds the file's bytes when they
 * exist only in memory (standard input); NULL means source lines are read back from `path`. */
void offc_render_file(offc_render *r, const char *path, npsoff_diags *sink, const void *data, size_t size);
/* Finish the document: the totals, or the text summary line. */
void offc_render_end(offc_render *r);

/* JSON pieces other commands share: a quoted, escaped string (invalid UTF-8 becomes U+FFFD)
 * and a number in the shortest form that reads back to the same double (null if not finite). */
void offc_json_string(FILE *f, const char *s);
void offc_json_number(FILE *f, double v);

#endif
