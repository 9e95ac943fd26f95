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

static npsoff_status lint_ast(ast_file *ast, npsoff_status st, const npsoff_lint_options *options,
                              npsoff_diags *sink, npsoff_lint_stats *stats) {
    static const npsoff_lint_options defaults;
    check_ctx c = {ast, sink, options ? options : &defaults, 1.0, 0, false};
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

npsoff_status npsoff_lint_file(const char *path, const npsoff_lint_options *options,
                               npsoff_diags *sink, npsoff_lint_stats *stats) {
    if (!path || !sink) return NPSOFF_ERR_ARGUMENT;
    FILE *fp = fopen(path, "rb");
    if (!fp) return NPSOFF_ERR_IO;
    ast_file ast;
    ast_file_init(&ast, path);
    npsoff_status st = grammar_parse_stream(fp, &ast, sink);
    fclose(fp);
    st = lint_ast(&ast, st, options, sink, stats);
    ast_file_release(&ast);
    return st;
}

npsoff_status npsoff_lint_buffer(const char *name, const void *data, size_t size,
                                 const npsoff_lint_options *options, npsoff_diags *sink,
                                 npsoff_lint_stats *stats) {
    if (!sink || (!data && size)) return NPSOFF_ERR_ARGUMENT;
    ast_file ast;
    ast_file_init(&ast, name ? name : "<buffer>");
    npsoff_status st = grammar_parse_buffer(data ? data : "", size, &ast, sink);
    st = lint_ast(&ast, st, options, sink, stats);
    ast_file_release(&ast);
    return st;
}
