/* input.h - the one way every offc command reads a file it is given, so that a directory, a
 * device, a pipe or '-' is treated alike by all of them (docs/offc.1, INPUT AND OUTPUT).
 *
 *   a regular file      opened once; its first bytes say text or .offb; text is compiled
 *                       from the open descriptor, an .offb mapped (or read) from it
 *   '-', a pipe, a FIFO read once, whole, into memory (at most a stream limit), and
 *                       sniffed from those bytes: a pipe cannot be read twice
 *   anything else       refused at once with its kind: a directory, a character or block
 *                       device, a socket (lint searches a directory instead, itself) */
#ifndef OFFC_INPUT_H
#define OFFC_INPUT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>
#include <sys/types.h>

#include "npsoff/compiler.h"
#include "npsoff/ir.h"

/* The most a stream may hold: it is kept in memory whole (the loader and the source lines of
 * diagnostics need it), so an endless one must end somewhere.  A regular file has no limit. */
#define CLI_INPUT_STREAM_MAX ((size_t)1 << 30)

/* A file's identity (device and inode), to tell when an output would replace an input
 * whatever the names: "./a.off", a symbolic link to it and a hard link all match. */
typedef struct cli_file_id {
    dev_t dev;
    ino_t ino;
    bool valid;
} cli_file_id;

static inline bool cli_file_id_equal(const cli_file_id *a, const cli_file_id *b) {
    return a->valid && b->valid && a->dev == b->dev && a->ino == b->ino;
}

typedef struct cli_input {
    const char *path;    /* as given; "-" is standard input */
    const char *name;    /* in messages and diagnostics: the path, or "<stdin>" */
    bool stream;         /* read whole into data: '-', a pipe or a FIFO */
    bool binary;         /* starts with the .offb signature */
    cli_file_id id;      /* a regular file's (also standard input's, when it is one) */
    FILE *fp;            /* a regular text file, at its start (owns the descriptor) */
    unsigned char *data; /* a stream's bytes, or a regular .offb's (mapped or read) */
    size_t size;
    void *map; /* data is this mapping of map_size bytes (else malloc'd) */
    size_t map_size;
} cli_input;

/* Opens path for reading, a stream read at most stream_max bytes.  On failure returns false
 * with why holding the message ("cannot read 'x': it is a directory", no "offc: "), and there
 * is nothing to close. */
bool cli_input_open(cli_input *in, const char *path, size_t stream_max, char *why, size_t why_size);

/* The object: text compiled, an .offb loaded.  Its diagnostics go to sink; an .offb the loader
 * rejects is one [bad-binary] error there.  NPSOFF_OK with *ir set; NPSOFF_ERR_INVALID when
 * the sink holds the errors; NPSOFF_ERR_IO (why says what) or NPSOFF_ERR_NOMEM.  A loaded
 * .offb may point into the input: free the IR before closing it. */
npsoff_status cli_input_compile(cli_input *in, const npsoff_lint_options *options, npsoff_diags *sink,
                                npsoff_ir **ir, char *why, size_t why_size);

/* Lint: as cli_input_compile, but a file with errors is NPSOFF_OK (the errors are in sink). */
npsoff_status cli_input_lint(cli_input *in, const npsoff_lint_options *options, npsoff_diags *sink, char *why,
                             size_t why_size);

/* The whole input in memory (normalise rewrites text, which needs all of it): data stays the
 * input's, NUL-terminated.  false with why filled when it cannot be read. */
bool cli_input_bytes(cli_input *in, const char **data, size_t *size, char *why, size_t why_size);

/* The bytes diagnostics show source lines from: a text stream's own (it cannot be read
 * again); NULL for a regular file (read back from its path) and for an .offb. */
const void *cli_input_source(const cli_input *in, size_t *size);

/* NULL-safe on a zeroed input; the input is zeroed again. */
void cli_input_close(cli_input *in);

/* The identity of the regular file at path (followed through links; "-" is standard input),
 * for comparing with outputs: invalid when there is none. */
cli_file_id cli_input_id(const char *path);

/* How many of the n paths are "-"; a command refuses more than one (standard input can be
 * read only once). */
int cli_input_count_stdin(const char *const *paths, int n);

#endif
