/* compiler.h - the offc compiler library: read NPSOFF text, check it, compile it to the IR,
 * and rewrite it into other units. */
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
    bool verbose; /* also report notes on what was computed or assumed */
    /* Threads for a large file: 0 or 1 parse it in one pass on the calling thread.  More cut a
     * file held in memory or a regular file (not a pipe) at top-level statements into parts
     * parsed in parallel, and share the passes after parsing (mass properties, closure, the
     * bounding sphere) among them; diagnostics, statistics and the IR are byte for byte those
     * of one thread, floating-point sums included (docs/compiler.md says how).  With more than
     * one, an allocator set with npsoff_set_allocator must be safe to call from several
     * threads at once. */
    unsigned threads;
    /* The size of those parts in bytes; 0: the file's size over the threads (at least 1 MB).
     * Small values are for tests. */
    size_t part_bytes;
} npsoff_lint_options;

/* What a lint run saw, for summaries and benchmarks. */
typedef struct npsoff_lint_stats {
    uint64_t bytes;     /* bytes read */
    uint64_t items;     /* top-level blocks and statements */
    uint64_t arguments; /* numbers, names and strings */
    uint64_t polygons;  /* polygons and mesh faces */
    uint64_t ast_bytes; /* memory the syntax tree took */
} npsoff_lint_stats;

/* Lint one NPSOFF file.  Diagnostics go to sink, tagged with `path`.  Returns NPSOFF_OK when
 * the file was read (whatever it contains: count the errors in the sink), NPSOFF_ERR_IO when it
 * could not be opened or read, NPSOFF_ERR_NOMEM when memory ran out.  stats may be NULL. */
npsoff_status npsoff_lint_file(const char *path, const npsoff_lint_options *options, npsoff_diags *sink,
                               npsoff_lint_stats *stats);

/* The same for text already in memory; `name` labels the diagnostics. */
npsoff_status npsoff_lint_buffer(const char *name, const void *data, size_t size,
                                 const npsoff_lint_options *options, npsoff_diags *sink,
                                 npsoff_lint_stats *stats);

/* Compile a file: parse, check, resolve, convert to SI, compute defaults.  Diagnostics go to
 * sink.  On NPSOFF_OK *out is the IR (free it with npsoff_ir_free); when the file has
 * errors the result is NPSOFF_ERR_INVALID and *out is NULL. */
npsoff_status npsoff_compile_file(const char *path, const npsoff_lint_options *options, npsoff_diags *sink,
                                  npsoff_ir **out);
npsoff_status npsoff_compile_buffer(const char *name, const void *data, size_t size,
                                    const npsoff_lint_options *options, npsoff_diags *sink, npsoff_ir **out);

/* The same from an open stream, read once from where it stands to its end (a pipe will do) and
 * left open; `name` labels the diagnostics.  The offc command line reads every regular file
 * this way, from the descriptor whose kind it checked, so the file is opened only once. */
npsoff_status npsoff_lint_stream(const char *name, FILE *fp, const npsoff_lint_options *options,
                                 npsoff_diags *sink, npsoff_lint_stats *stats);
npsoff_status npsoff_compile_stream(const char *name, FILE *fp, const npsoff_lint_options *options,
                                    npsoff_diags *sink, npsoff_ir **out);

/* A second IR equal to ir bit for bit, for a second owner (an environment of its own), without
 * a copy of the geometry: the new IR's struct and small arrays (forces, global forces,
 * materials, lights, light models, textures, controls, mappings, keys, meshes, primitives) are
 * its own, and its owner may change them; its geometry (vertices, corners, polygons, lines)
 * and every string are ir's, shared, and must not be changed through either.  ir is an IR the
 * compiler made (npsoff_compile_*, npsoff_source_compile*) or a share of one; any other
 * (a loaded .offb) is NPSOFF_ERR_ARGUMENT.  ir and its shares are freed with npsoff_ir_free, in
 * any order and on any thread: the memory they share goes with the last.  NPSOFF_ERR_NOMEM
 * when memory runs out (*out NULL). */
npsoff_status npsoff_ir_share(const npsoff_ir *ir, npsoff_ir **out);

/* ---- normalise: the same file in other units (`offc normalise`) ---- */

/* The five base quantities a file declares units for (defunits), in this order wherever the
 * API takes one unit per quantity (npsoff_source_units too). */
typedef enum npsoff_quantity {
    NPSOFF_QUANTITY_LENGTH = 0,
    NPSOFF_QUANTITY_FORCE = 1,
    NPSOFF_QUANTITY_MASS = 2,
    NPSOFF_QUANTITY_TIME = 3,
    NPSOFF_QUANTITY_ANGLE = 4,
    NPSOFF_QUANTITY_COUNT = 5
} npsoff_quantity;

/* The units to rewrite into: one word per base quantity, as defunits would write it.  NULL
 * keeps the file's own unit for that quantity.  A zero-initialised target changes nothing. */
typedef struct npsoff_normalise_target {
    const char *unit[NPSOFF_QUANTITY_COUNT];
} npsoff_normalise_target;

/* `--units=si`: meters, newtons, kilograms, seconds and radians (the SI unit of angle; a file's
 * default angle unit is degrees, so this converts angles too). */
void npsoff_normalise_target_si(npsoff_normalise_target *t);

/* Whether `word` can be written as the unit of `quantity`: it resolves for that quantity, and
 * an angle is 'degrees' or 'radians' (all a file may declare).  When not, why[] says so
 * ("'pounds' is a unit of mass, not force; use 'lbf' (pound-force)"). */
bool npsoff_normalise_unit_ok(npsoff_quantity quantity, const char *word, char *why, size_t n);

/* Rewrites the NPSOFF text[0..len) into the target units.  The text is parsed and
 * shape-checked and its defunits resolved; a file with errors is refused (NPSOFF_ERR_INVALID,
 * the errors are in sink, labelled with path).  Otherwise *out is the rewritten text
 * (NUL-terminated, *out_len bytes without the NUL; free it with npsoff_normalise_free):
 *   - every number is converted by its dimension's factor from the file's units to the
 *     target's with the compiler's own conversion, and replaced in place, in the shortest
 *     form that reads back to the same double: compiling the result gives the doubles
 *     compiling the original gives, bit for bit (into SI always; into other units whenever
 *     such a number exists, else the nearest); a number whose value does not change keeps its
 *     original spelling byte for byte;
 *   - the unit words of defunits become the target's, missing fields that now differ from the
 *     defaults are added, and a file without defunits gets a whole block after its leading
 *     comment when the target is not the defaults;
 *   - comments, blank lines, spacing and token order are kept.
 * Rewriting the output again into the same target changes nothing.  Returns NPSOFF_ERR_ARGUMENT
 * for a target word npsoff_normalise_unit_ok refuses, NPSOFF_ERR_NOMEM, or NPSOFF_ERR_LIMIT when
 * a converted number overflows or a position cannot be mapped back to the bytes. */
npsoff_status npsoff_normalise_buffer(const char *path, const char *text, size_t len,
                                      const npsoff_normalise_target *to, npsoff_diags *sink, char **out,
                                      size_t *out_len);
void npsoff_normalise_free(char *out);

/* Releases what the library loads once per process (the UDUNITS-2 unit database), so leak
 * checkers see a clean exit.  Optional; the library may be used again afterwards. */
void npsoff_shutdown(void);

#ifdef __cplusplus
}
#endif
#endif
