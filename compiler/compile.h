/* compile.h - the state of one compilation: the lint passes' context, the geometry builder
 * the parser hook feeds, and the IR under construction. */
#ifndef OFFC_COMPILE_H
#define OFFC_COMPILE_H

#include "check.h"
#include "irbuild.h"
#include "npsoff/ir.h"
#include "resolve.h"

/* The drawing state in force where a mesh or primitive block stood in the file. */
typedef struct block_state {
    const ast_node *block;
    irb_state state;
} block_state;

typedef struct compile_ctx {
    check_ctx check;
    file_units units; /* resolve_units's, before the passes that read them */
    irb geometry;
    block_state *block_states;
    size_t nblock_states, block_states_cap;
    uint32_t errors_at_start; /* the sink's error count before this file */
    bool nomem;
} compile_ctx;

/* The IR's private memory. */
typedef struct ir_internal {
    arena mem;    /* names, files and the small arrays */
    irb geometry; /* owns vertices, corners, polygons, lines */
} ir_internal;

/* AST (checked, without errors) to IR: every definition converted to SI, names resolved,
 * meshes and primitives added to the geometry.  False when memory runs out. */
bool lower_ir(compile_ctx *cc, npsoff_ir *ir);
/* Mass properties, bounding volumes, viewpoint and elasticity defaults, and the lint rules
 * that need them.  False when memory runs out. */
bool compute_defaults(compile_ctx *cc, npsoff_ir *ir);

/* npsoff_compile_buffer, keeping the syntax tree for the caller (edit.c, which edits the text
 * it came from): *ast, set up with ast_file_init, holds the blocks and state statements after
 * the call (the geometry statements were consumed as they were parsed); the caller releases
 * it.  One parse serves both the compile and the edits. */
npsoff_status compile_buffer_ast(const char *name, const void *data, size_t size,
                                 const npsoff_lint_options *options, npsoff_diags *sink, npsoff_ir **out,
                                 ast_file *ast);

#endif
