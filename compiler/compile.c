/* compile.c - the compiler pipeline: parse (streaming geometry into the IR builder), check
 * shapes, names, units, geometry and physics, then lower to the IR and compute defaults.
 * Lint is this pipeline with the IR thrown away. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "../common/alloc.h"
#include "compile.h"
#include "convert.h"
#include "grammar.h"
#include "npsoff/compiler.h"
#include "npsoff/ir.h"
#include "units.h"

/* ---- the parser hooks ---- */

/* Polygons and lines are most of a large file and each is checked on its own, so they are
 * checked as they are parsed and go straight into the IR's vertex pool: the AST never holds
 * them, and memory grows with the unique vertices, not with the text. */
static void add_geometry(compile_ctx *cc, const ast_node *stmt) {
    irb *g = &cc->geometry;
    irb_begin(g);
    if (stmt->kw == KW_DEFPOLY) {
        uint32_t n = (uint32_t)stmt->args[3].v.num;
        for (uint32_t i = 0; i < n; i++) {
            double v[3];
            check_vec3(stmt, 4 + 3 * i, v);
            irb_corner(g, v);
        }
        double normal[3];
        check_vec3(stmt, 0, normal);
        irb_end_polygon(g, normal, NPSOFF_FROM_DEFPOLY, 0, stmt->kw_span.line);
    } else {
        uint32_t n = (uint32_t)stmt->args[0].v.num;
        for (uint32_t i = 0; i < n; i++) {
            double v[3];
            check_vec3(stmt, 1 + 3 * i, v);
            irb_corner(g, v);
        }
        irb_end_line(g, stmt->kw_span.line);
    }
}

/* State tokens stay in the AST (the name checks read them) and set the builder's state. */
static void track_state(compile_ctx *cc, const ast_node *stmt) {
    irb *g = &cc->geometry;
    bool named = stmt->nargs >= 1 && stmt->args[0].kind == ARG_NAME;
    switch (stmt->kw) {
    case KW_SETMATERIAL: irb_set_material(g, named ? stmt->args[0].v.text : NULL); break;
    case KW_SETTEXTURE: irb_set_texture(g, named ? stmt->args[0].v.text : NULL); break;
    case KW_SETLIGHT: irb_set_light(g, named ? stmt->args[0].v.text : NULL); break;
    case KW_SETLMODEL: irb_set_lmodel(g, named ? stmt->args[0].v.text : NULL); break;
    case KW_SETTHRESHOLD:
        if (stmt->nargs >= 4 && stmt->args[1].kind == ARG_NUMBER && stmt->args[3].kind == ARG_NUMBER)
            irb_set_thresholds(g, stmt->args[1].v.num, stmt->args[3].v.num);
        break;
    default: break;
    }
}

static bool on_statement(void *user, ast_file *file, ast_node *stmt) {
    compile_ctx *cc = user;
    if (stmt->kw != KW_DEFPOLY && stmt->kw != KW_DEFLINE) {
        track_state(cc, stmt);
        return false;
    }
    grammar_check_statement(file, cc->check.sink, stmt);
    if (stmt->ok) {
        check_geometry_statement(&cc->check, stmt);
        add_geometry(cc, stmt);
    }
    return true;
}

/* Meshes and primitives take the drawing state in force where they stand. */
static void on_block(void *user, ast_file *file, ast_node *block) {
    compile_ctx *cc = user;
    (void)file;
    if (block->kw != KW_DEFPMESH && block->kw != KW_DEFCYLINDER && block->kw != KW_DEFCONE &&
        block->kw != KW_DEFSPHERE && block->kw != KW_DEFBOX)
        return;
    if (common_grow((void **)&cc->block_states, &cc->block_states_cap, cc->nblock_states + 1,
                    sizeof *cc->block_states) != 0) {
        cc->nomem = true;
        return;
    }
    cc->block_states[cc->nblock_states].block = block;
    cc->block_states[cc->nblock_states].state = cc->geometry.current;
    cc->nblock_states++;
}

/* ---- the pipeline ---- */

static void compile_init(compile_ctx *cc, ast_file *ast, npsoff_diags *sink,
                         const npsoff_lint_options *options) {
    static const npsoff_lint_options defaults;
    memset(cc, 0, sizeof *cc);
    cc->check.file = ast;
    cc->check.sink = sink;
    cc->check.options = options ? options : &defaults;
    cc->units.angle_to_degrees = 1.0;
    conv_defaults(cc->units.base_to_si);
    cc->check.units = &cc->units;
    irb_init(&cc->geometry);
    cc->errors_at_start = npsoff_diags_errors(sink);
    cc->check.errors_at_start = cc->errors_at_start;
}

static void compile_release(compile_ctx *cc) {
    irb_release(&cc->geometry);
    common_free(cc->block_states);
}

static void release_compiled(npsoff_ir *ir);

/* Everything after parsing.  *out receives the IR when wanted and the file has no errors. */
static npsoff_status finish(compile_ctx *cc, npsoff_status st, npsoff_lint_stats *stats, npsoff_ir **out) {
    ast_file *ast = (ast_file *)cc->check.file;
    npsoff_diags *sink = cc->check.sink;
    uint32_t errors_before = cc->errors_at_start;
    npsoff_ir *ir = NULL;
    if (st == NPSOFF_OK && cc->nomem) st = NPSOFF_ERR_NOMEM;
    if (st == NPSOFF_OK && !ast->foreign) {
        grammar_check_shapes(ast, sink);
        check_names(&cc->check);
        resolve_units(&cc->check, &cc->units);
        check_geometry(&cc->check);
        check_physics(&cc->check);
        if (cc->check.nomem || cc->geometry.nomem) st = NPSOFF_ERR_NOMEM;
    }
    /* The IR pass runs only on a file without errors: its numbers would mean nothing. */
    bool clean = npsoff_diags_errors(sink) == errors_before && !ast->foreign;
    /* Nothing but comments and white space (a comment left open is its own error). */
    if (st == NPSOFF_OK && clean && ast->nitems == 0) {
        npsoff_span whole = {0, 0, 0, 0};
        npsoff_diags_add(sink, npsoff_rule_severity(NPSOFF_RULE_EMPTY_OBJECT), NPSOFF_RULE_EMPTY_OBJECT,
                         ast->path, whole, "the file defines nothing: %s",
                         ast->bytes ? "it has only comments and white space" : "it is empty");
        npsoff_diags_hint(sink,
                          "an object needs geometry, physics or definitions; is this the file you meant?");
    }
    if (st == NPSOFF_OK && clean) {
        ir = common_calloc(1, sizeof *ir);
        ir_internal *in = ir ? common_calloc(1, sizeof *in) : NULL;
        if (!in) {
            common_free(ir);
            ir = NULL;
            st = NPSOFF_ERR_NOMEM;
        } else {
            ir->internal = in;
            ir->release = release_compiled;
            arena_init(&in->mem);
            /* A number that overflows in SI stops here: what is computed from it means nothing. */
            if (!lower_ir(cc, ir))
                st = NPSOFF_ERR_NOMEM;
            else if (npsoff_diags_errors(sink) == errors_before && !compute_defaults(cc, ir))
                st = NPSOFF_ERR_NOMEM;
            /* The IR owns the geometry from here on. */
            in->geometry = cc->geometry;
            irb_init(&cc->geometry);
        }
    }
    if (stats) {
        stats->bytes = ast->bytes;
        stats->items = ast->nitems;
        stats->arguments = ast->nargs;
        stats->polygons = cc->check.polygons;
        stats->ast_bytes = ast->mem.total;
    }
    if (st == NPSOFF_OK && !npsoff_diags_ok(sink)) st = NPSOFF_ERR_NOMEM;
    if (st == NPSOFF_OK && npsoff_diags_errors(sink) != errors_before) st = NPSOFF_ERR_INVALID;
    if (st != NPSOFF_OK || !out) {
        npsoff_ir_free(ir);
        ir = NULL;
    }
    if (out) *out = ir;
    return st;
}

static npsoff_status compile_stream(const char *name, FILE *fp, const npsoff_lint_options *options,
                                    npsoff_diags *sink, npsoff_lint_stats *stats, npsoff_ir **out) {
    if (out) *out = NULL;
    if (!fp || !sink) return NPSOFF_ERR_ARGUMENT;
    ast_file ast;
    ast_file_init(&ast, name ? name : "<stream>");
    compile_ctx cc;
    compile_init(&cc, &ast, sink, options);
    grammar_hook hook = {on_statement, on_block, &cc};
    npsoff_status st = grammar_parse_stream(fp, &ast, sink, &hook);
    st = finish(&cc, st, stats, out);
    compile_release(&cc);
    ast_file_release(&ast);
    return st;
}

static npsoff_status compile_path(const char *path, const npsoff_lint_options *options, npsoff_diags *sink,
                                  npsoff_lint_stats *stats, npsoff_ir **out) {
    if (out) *out = NULL;
    if (!path || !sink) return NPSOFF_ERR_ARGUMENT;
    FILE *fp = fopen(path, "rb");
    if (!fp) return NPSOFF_ERR_IO;
    npsoff_status st = compile_stream(path, fp, options, sink, stats, out);
    fclose(fp);
    return st;
}

static npsoff_status compile_memory(const char *name, const void *data, size_t size,
                                    const npsoff_lint_options *options, npsoff_diags *sink,
                                    npsoff_lint_stats *stats, npsoff_ir **out) {
    if (out) *out = NULL;
    if (!sink || (!data && size)) return NPSOFF_ERR_ARGUMENT;
    ast_file ast;
    ast_file_init(&ast, name ? name : "<buffer>");
    compile_ctx cc;
    compile_init(&cc, &ast, sink, options);
    grammar_hook hook = {on_statement, on_block, &cc};
    npsoff_status st = grammar_parse_buffer(data ? data : "", size, &ast, sink, &hook);
    st = finish(&cc, st, stats, out);
    compile_release(&cc);
    ast_file_release(&ast);
    return st;
}

npsoff_status compile_buffer_ast(const char *name, const void *data, size_t size,
                                 const npsoff_lint_options *options, npsoff_diags *sink, npsoff_ir **out,
                                 ast_file *ast) {
    if (out) *out = NULL;
    if (!sink || !ast || (!data && size)) return NPSOFF_ERR_ARGUMENT;
    (void)name;
    compile_ctx cc;
    compile_init(&cc, ast, sink, options);
    grammar_hook hook = {on_statement, on_block, &cc};
    npsoff_status st = grammar_parse_buffer(data ? data : "", size, ast, sink, &hook);
    st = finish(&cc, st, NULL, out);
    compile_release(&cc);
    return st;
}

/* Lint reports errors through the sink, not the status: a file with errors is a successful lint. */
static npsoff_status lint_status(npsoff_status st) { return st == NPSOFF_ERR_INVALID ? NPSOFF_OK : st; }

npsoff_status npsoff_lint_file(const char *path, const npsoff_lint_options *options, npsoff_diags *sink,
                               npsoff_lint_stats *stats) {
    return lint_status(compile_path(path, options, sink, stats, NULL));
}

npsoff_status npsoff_lint_buffer(const char *name, const void *data, size_t size,
                                 const npsoff_lint_options *options, npsoff_diags *sink,
                                 npsoff_lint_stats *stats) {
    return lint_status(compile_memory(name, data, size, options, sink, stats, NULL));
}

npsoff_status npsoff_compile_file(const char *path, const npsoff_lint_options *options, npsoff_diags *sink,
                                  npsoff_ir **out) {
    return compile_path(path, options, sink, NULL, out);
}

npsoff_status npsoff_lint_stream(const char *name, FILE *fp, const npsoff_lint_options *options,
                                 npsoff_diags *sink, npsoff_lint_stats *stats) {
    return lint_status(compile_stream(name, fp, options, sink, stats, NULL));
}

npsoff_status npsoff_compile_stream(const char *name, FILE *fp, const npsoff_lint_options *options,
                                    npsoff_diags *sink, npsoff_ir **out) {
    return compile_stream(name, fp, options, sink, NULL, out);
}

npsoff_status npsoff_compile_buffer(const char *name, const void *data, size_t size,
                                    const npsoff_lint_options *options, npsoff_diags *sink, npsoff_ir **out) {
    return compile_memory(name, data, size, options, sink, NULL, out);
}

void npsoff_shutdown(void) { units_shutdown(); }

static void release_compiled(npsoff_ir *ir) {
    ir_internal *in = ir->internal;
    if (in) {
        arena_release(&in->mem);
        irb_release(&in->geometry);
        common_free(in);
    }
    common_free(ir);
}
