/* check.h - the lint passes that need meaning: names, geometry, physics.  Each walks a
 * shape-checked AST (only nodes with ok set are read) and adds diagnostics. */
#ifndef OFFC_CHECK_H
#define OFFC_CHECK_H

#include "ast.h"
#include "npsoff/compiler.h"
#include "npsoff/diag.h"

typedef struct check_ctx {
    const ast_file *file;
    npsoff_diags *sink;
    const npsoff_lint_options *options;
    const struct file_units *units; /* what the file's units mean (resolve.h), for angles */
    uint64_t polygons;              /* counted by check_geometry */
    uint32_t errors_at_start;       /* the sink's error count before this file */
    bool nomem;                     /* a pass ran out of memory: its findings are incomplete */
} check_ctx;

/* Definitions, references, duplicates, unused definitions, missing defunits. */
void check_names(check_ctx *c);
/* Polygons, lines, meshes and primitives. */
void check_geometry(check_ctx *c);
/* One top-level geometry statement (defpoly, defline), shape-checked: lint streams these
 * through a parser hook instead of keeping them in the AST. */
void check_geometry_statement(check_ctx *c, const ast_node *stmt);
/* Physics, forces, global forces, materials, lights, controls and mappings: values, ranges. */
void check_physics(check_ctx *c);

/* Shared helpers. */
void check_report(check_ctx *c, npsoff_rule rule, npsoff_span span, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
/* The three numbers at args[i..i+2] of a well-formed statement. */
void check_vec3(const ast_node *n, uint32_t i, double out[3]);
/* A direction field (three numbers): never zero, and with `unit`, of length 1 to 1e-4
 * (bad-direction, with the normalised vector as a hint). */
void check_direction(check_ctx *c, const ast_node *f, bool unit);
/* The span from args[i] to args[j] (inclusive). */
npsoff_span check_args_span(const ast_node *n, uint32_t i, uint32_t j);

#endif
