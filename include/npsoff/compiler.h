/* compiler.h - the offc compiler library: read NPSOFF text and check it. */
#ifndef NPSOFF_COMPILER_H
#define NPSOFF_COMPILER_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "diag.h"
#include "ir.h"
#include "npsoff.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Zero-initialised options mean the defaults. */
typedef struct npsoff_lint_options {
    bool verbose;        /* also report notes on what was computed or assumed */
} npsoff_lint_options;

/* What a lint run saw, for summaries and benchmarks. */
typedef struct npsoff_lint_stats {
    uint64_t bytes;      /* bytes read */
    uint64_t items;      /* top-level blocks and statements */
    uint64_t arguments;  /* numbers, names and strings */
    uint64_t polygons;   /* polygons and mesh faces */
    uint64_t ast_bytes;  /* memory the syntax tree took */
} npsoff_lint_stats;

/* Lint one NPSOFF file.  Diagnostics go to sink, tagged with `path`.  Returns NPSOFF_OK when
 * the file was read (whatever it contains: count the errors in the sink), NPSOFF_ERR_IO when it
 * could not be opened or read, NPSOFF_ERR_NOMEM when memory ran out.  stats may be NULL. */
npsoff_status npsoff_lint_file(const char *path, const npsoff_lint_options *options,
                               npsoff_diags *sink, npsoff_lint_stats *stats);

/* The same for text already in memory; `name` labels the diagnostics. */
npsoff_status npsoff_lint_buffer(const char *name, const void *data, size_t size,
                                 const npsoff_lint_options *options, npsoff_diags *sink,
                                 npsoff_lint_stats *stats);

/* Compile a file: parse, check, resolve, convert to SI, compute defaults.  Diagnostics go to
 * sink.  On NPSOFF_OK *out is the IR (free it with npsoff_ir_free); when the file has
 * errors the result is NPSOFF_ERR_INVALID and *out is NULL. */
npsoff_status npsoff_compile_file(const char *path, const npsoff_lint_options *options,
                                  npsoff_diags *sink, npsoff_ir **out);
npsoff_status npsoff_compile_buffer(const char *name, const void *data, size_t size,
                                    const npsoff_lint_options *options, npsoff_diags *sink,
                                    npsoff_ir **out);

/* The same from an open stream, read once from where it stands to its end (a pipe will do) and
 * left open; `name` labels the diagnostics.  The offc command line reads every regular file
 * this way, from the descriptor whose kind it checked, so the file is opened only once. */
npsoff_status npsoff_lint_stream(const char *name, FILE *fp, const npsoff_lint_options *options,
                                 npsoff_diags *sink, npsoff_lint_stats *stats);
npsoff_status npsoff_compile_stream(const char *name, FILE *fp, const npsoff_lint_options *options,
                                    npsoff_diags *sink, npsoff_ir **out);

/* Releases what the library loads once per process (the UDUNITS-2 unit database), so leak
 * checkers see a clean exit.  Optional; the library may be used again afterwards. */
void npsoff_shutdown(void);

#ifdef __cplusplus
}
#endif
#endif
