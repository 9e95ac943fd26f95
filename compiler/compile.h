/* compile.h - the state of one compilation: the lint passes' context, the geometry builder
 * the parser hook feeds, and the IR under construction. */
#ifndef OFFC_COMPILE_H
#define OFFC_COMPILE_H

#include "check.h"
#include "grammar.h"
#include "irbuild.h"
#include "massprops.h"
#include "npsoff/ir.h"
#include "resolve.h"

/* The drawing state in force where a mesh or primitive block stood in the file. */
typedef struct block_state {
    const ast_node *block;
    irb_state state;
} block_state;

struct compile_cache;

/* The mass properties of one polygon set of the geometry: polygons [first, first + n). */
typedef struct mp_cached {
    size_t first, n;
    mp_solid solid;
} mp_cached;

typedef struct compile_ctx {
    check_ctx check;
    file_units units; /* resolve_units's, before the passes that read them */
    irb geometry;
    block_state *block_states;
    size_t nblock_states, block_states_cap;
    uint32_t errors_at_start;    /* the sink's error count before this file */
    struct compile_cache *cache; /* the previous compile's results, for an incremental one, or NULL */
    uint64_t parts_ast_bytes;    /* the memory of the ASTs of the parts joined in (compile_parts) */
    bool nomem;
} compile_ctx;

/* One part of a file parsed on its own (grammar.h, "segments"): its AST, the state of its
 * parser hooks (geometry in a builder of its own, its own sink) and its last item. */
typedef struct compile_part {
    grammar_segment range;
    ast_file ast;
    compile_ctx cc;
    npsoff_diags *sink;
    npsoff_status status;
    ast_node *tail;
} compile_part;

/* What an incremental compile keeps for the next (npsoff_source_compile_again, edit.h): the
 * text's parts, and the mass properties of its geometry with the geometry they were computed
 * from (a copy: they are used again only when the new geometry is the same, bit for bit). */
typedef struct compile_cache {
    const char *text; /* the text the parts were parsed from (owned by the caller) */
    size_t len;
    compile_part **parts;
    size_t nparts;
    /* mass properties */
    bool mp_valid;
    double (*verts)[3];
    size_t nverts;
    uint32_t *corners;
    size_t ncorners;
    uint32_t *poly_first, *poly_count;
    size_t npolys;
    mp_cached *sets; /* one per polygon set weighed, in order */
    size_t nsets, sets_cap;
    size_t next_set;  /* the next polygon set of this compile */
    bool mp_reusable; /* this compile's geometry is the cached one */
    double sphere_center[3], sphere_radius;
} compile_cache;

void compile_cache_init(compile_cache *c);
void compile_cache_release(compile_cache *c);

/* The IR's private memory.  refs counts the IRs that use it: the compiled one and its shares
 * (npsoff_ir_share); it goes with the last of them. */
typedef struct ir_internal {
    arena mem;    /* names, files and the small arrays */
    irb geometry; /* owns vertices, corners, polygons, lines */
    unsigned long refs;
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
/* The same in parts, reusing what cache holds of an earlier version of the text: parts whose
 * bytes did not change are not parsed again (their lines move with the edit), and the mass
 * properties are not computed again when the geometry is the same.  The result is byte for
 * byte that of compile_buffer_ast.  *ast links the parts' items; cache owns them afterwards
 * (and the text is data's), so the caller keeps cache alive as long as *ast. */
npsoff_status compile_buffer_again(const char *name, const void *data, size_t size,
                                   const npsoff_lint_options *options, npsoff_diags *sink, npsoff_ir **out,
                                   ast_file *ast, compile_cache *cache, const size_t *change);
/* What compile_buffer_again compares: the lengths of the longest common prefix of the two
 * texts and of their longest common suffix that does not overlap it.  A caller that computed
 * them already (edit.c, which then writes the new text over the old one) passes them in
 * `change` ({prefix, suffix}); NULL: compared from cache->text. */
void compile_text_change(const char *old_text, size_t oldlen, const char *new_text, size_t size, size_t *pre,
                         size_t *suf);

#endif
