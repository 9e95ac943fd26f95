/* lint.c - the lint pipeline: parse, check shapes, then the passes that need meaning. */
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "grammar.h"
#include "npsoff/compiler.h"

void check_report(check_ctx *c, npsoff_rule rule, npsoff_span span, const char *fmt, ...) {
    char buf[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    npsoff_diags_add(c->sink, npsoff_rule_severity(rule), rule, c->file->path, span, "%s", buf);
}

void check_vec3(const ast_node *n, uint32_t i, double out[3]) {
    for (int k = 0; k < 3; k++) out[k] = n->args[i + (uint32_t)k].v.num;
}

npsoff_span check_args_span(const ast_node *n, uint32_t i, uint32_t j) {
    npsoff_span s = ast_arg_span(&n->args[i]), e = ast_arg_span(&n->args[j]);
    s.end_line = e.end_line;
    s.end_col = e.end_col;
    return s;
}

/* Polygons and lines are most of a large file and each is checked on its own, so lint
 * checks them as they are parsed and keeps none of them: its memory does not grow with the
 * geometry.  Everything else (blocks, state tokens) is small and stays for the later passes. */
static bool stream_geometry(void *user, ast_file *file, ast_node *stmt) {
    check_ctx *c = user;
    if (stmt->kw != KW_DEFPOLY && stmt->kw != KW_DEFLINE) return false;
    grammar_check_statement(file, c->sink, stmt);
    if (stmt->ok) check_geometry_statement(c, stmt);
    return true;
}

static npsoff_status lint_ast(check_ctx *cp, npsoff_status st, npsoff_lint_stats *stats) {
    check_ctx c = *cp;
    ast_file *ast = (ast_file *)c.file;
    npsoff_diags *sink = c.sink;
    if (st == NPSOFF_OK && !ast->foreign) {
        grammar_check_shapes(ast, sink);
        check_names(&c);
        check_geometry(&c);
        check_physics(&c);
    }
    if (stats) {
        stats->bytes = ast->bytes;
        stats->items = ast->nitems;
        stats->arguments = ast->nargs;
        stats->polygons = c.polygons;
        stats->ast_bytes = ast->mem.total;
    }
    if (st == NPSOFF_OK && (c.nomem || !npsoff_diags_ok(sink))) st = NPSOFF_ERR_NOMEM;
    return st;
}

static const npsoff_lint_options default_options;

npsoff_status npsoff_lint_file(const char *path, const npsoff_lint_options *options,
                               npsoff_diags *sink, npsoff_lint_stats *stats) {
    if (!path || !sink) return NPSOFF_ERR_ARGUMENT;
    FILE *fp = fopen(path, "rb");
    if (!fp) return NPSOFF_ERR_IO;
    ast_file ast;
    ast_file_init(&ast, path);
    check_ctx c = {&ast, sink, options ? options : &default_options, 1.0, 0, false};
    grammar_hook hook = {stream_geometry, &c};
    npsoff_status st = grammar_parse_stream(fp, &ast, sink, &hook);
    fclose(fp);
    st = lint_ast(&c, st, stats);
    ast_file_release(&ast);
    return st;
}

npsoff_status npsoff_lint_buffer(const char *name, const void *data, size_t size,
                                 const npsoff_lint_options *options, npsoff_diags *sink,
                                 npsoff_lint_stats *stats) {
    if (!sink || (!data && size)) return NPSOFF_ERR_ARGUMENT;
    ast_file ast;
    ast_file_init(&ast, name ? name : "<buffer>");
    check_ctx c = {&ast, sink, options ? options : &default_options, 1.0, 0, false};
    grammar_hook hook = {stream_geometry, &c};
    npsoff_status st = grammar_parse_buffer(data ? data : "", size, &ast, sink, &hook);
    st = lint_ast(&c, st, stats);
    ast_file_release(&ast);
    return st;
}
