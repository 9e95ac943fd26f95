/* fuzz_parse.c - libFuzzer target for the front end alone (grammar/): scanner, parser and
 * shape checker on arbitrary bytes, nothing after them.  Only grammar/ and the generated
 * scanner and parser are instrumented for coverage (see the Makefile), so every execution
 * buys coverage of this stage.  Besides any crash, leak or sanitizer report, these are bugs:
 *   - a status other than NPSOFF_OK: the grammar has a parse for every token sequence, and
 *     reading memory cannot fail;
 *   - a diagnostic outside the text or with a span that runs backwards (fuzz_util.h), an AST
 *     node or argument outside the text, a keyword of the wrong class in a node;
 *   - any difference between reading the bytes from memory and from a FILE (the stream is
 *     what `offc lint file.off` reads; the sniffed prefix and the reads after it must join
 *     seamlessly): the same AST and the same diagnostics, byte for byte;
 *   - any difference between the front end with its fast path for plain geometry lines and
 *     without it (docs/compiler.md): the same AST and diagnostics, byte for byte. */
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>

#include "fuzz_util.h"
#include "grammar.h"

static void check_arg(const ast_arg *a, uint64_t lines) {
    EXPECT(a->kind <= ARG_NO);
    EXPECT(a->line >= 1 && a->line <= lines && a->col >= 1 && a->len >= 1);
    if (a->kind == ARG_NAME || a->kind == ARG_STRING) EXPECT(a->v.text != NULL);
    if (a->kind == ARG_NUMBER) EXPECT(isfinite(a->v.num));
}

static void check_node(const ast_node *n, uint64_t lines, bool in_block) {
    EXPECT(n->kw > KW_NONE && n->kw < KW_COUNT);
    lang_kwclass cls = lang_kw_class(n->kw);
    EXPECT(cls != KWC_END);
    EXPECT((n->kind == NODE_BLOCK) == (cls == KWC_BLOCK));
    EXPECT(!in_block || n->kind == NODE_STMT);
    EXPECT(n->kw_span.line >= 1 && n->span.end_line <= lines && n->span.line == n->kw_span.line);
    EXPECT(n->span.end_line >= n->span.line);
    EXPECT(n->nargs == 0 || n->args != NULL);
    for (uint32_t i = 0; i < n->nargs; i++)
        check_arg(&n->args[i], lines);
    for (const ast_node *f = n->fields; f; f = f->next)
        check_node(f, lines, true);
}

static bool same_span(npsoff_span a, npsoff_span b) {
    return a.line == b.line && a.col == b.col && a.end_line == b.end_line && a.end_col == b.end_col;
}

static bool same_text(const char *a, const char *b) { return (!a && !b) || (a && b && strcmp(a, b) == 0); }

static void expect_same_args(const ast_arg *a, const ast_arg *b) {
    EXPECT(a->kind == b->kind && a->line == b->line && a->col == b->col && a->len == b->len &&
           a->is_integer == b->is_integer && a->bad == b->bad);
    if (a->kind == ARG_NUMBER) EXPECT(memcmp(&a->v.num, &b->v.num, sizeof a->v.num) == 0);
    if (a->kind == ARG_NAME || a->kind == ARG_STRING) EXPECT(same_text(a->v.text, b->v.text));
}

static void expect_same_nodes(const ast_node *a, const ast_node *b) {
    for (; a || b; a = a->next, b = b->next) {
        EXPECT(a && b);
        EXPECT(a->kw == b->kw && a->kind == b->kind && a->nargs == b->nargs && a->closed == b->closed);
        EXPECT(same_span(a->kw_span, b->kw_span) && same_span(a->span, b->span) &&
               same_span(a->end_span, b->end_span));
        for (uint32_t i = 0; i < a->nargs; i++)
            expect_same_args(&a->args[i], &b->args[i]);
        expect_same_nodes(a->fields, b->fields);
    }
}

static void expect_same_diags(const npsoff_diags *a, const npsoff_diags *b) {
    EXPECT(npsoff_diags_count(a) == npsoff_diags_count(b));
    EXPECT(npsoff_diags_errors(a) == npsoff_diags_errors(b) &&
           npsoff_diags_warnings(a) == npsoff_diags_warnings(b));
    for (uint32_t i = 0; i < npsoff_diags_count(a); i++) {
        const npsoff_diag *x = npsoff_diags_get(a, i), *y = npsoff_diags_get(b, i);
        EXPECT(x->rule == y->rule && x->severity == y->severity && x->attached == y->attached);
        EXPECT(same_span(x->span, y->span) && same_text(x->message, y->message) &&
               same_text(x->hint, y->hint));
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    static const char path[] = "fuzz.off";
    uint64_t lines = fuzz_lines(data, size);
    /* Everything an input allocates is freed before it returns: libFuzzer takes an input that
     * mallocs more than it frees for a leak and runs it again under LeakSanitizer, slowly. */
    npsoff_diags *sink_mem = npsoff_diags_new(0), *sink_stream = npsoff_diags_new(0);
    EXPECT(sink_mem && sink_stream);

    ast_file ast;
    ast_file_init(&ast, path);
    EXPECT(grammar_parse_buffer(data, size, &ast, sink_mem, NULL) == NPSOFF_OK);
    EXPECT(ast.foreign || ast.bytes == size);
    EXPECT(!ast.foreign || ast.items == NULL);
    uint64_t items = 0;
    for (const ast_node *n = ast.items; n; n = n->next, items++)
        check_node(n, lines, false);
    EXPECT(items == ast.nitems);

    /* The same bytes through a FILE. */
    if (size > 0) {
        FILE *fp = fmemopen((void *)(uintptr_t)data, size, "rb");
        EXPECT(fp != NULL);
        ast_file from_stream;
        ast_file_init(&from_stream, path);
        EXPECT(grammar_parse_stream(fp, &from_stream, sink_stream, NULL) == NPSOFF_OK);
        fclose(fp);
        EXPECT(from_stream.foreign == ast.foreign && from_stream.nitems == ast.nitems &&
               from_stream.nargs == ast.nargs && (ast.foreign || from_stream.bytes == ast.bytes));
        expect_same_nodes(ast.items, from_stream.items);
        expect_same_diags(sink_mem, sink_stream);
        ast_file_release(&from_stream);
    }

    /* The same bytes without the fast path. */
    npsoff_diags *sink_slow = npsoff_diags_new(0);
    EXPECT(sink_slow != NULL);
    ast_file slow;
    ast_file_init(&slow, path);
    grammar_set_fast_path(false);
    EXPECT(grammar_parse_buffer(data, size, &slow, sink_slow, NULL) == NPSOFF_OK);
    grammar_set_fast_path(true);
    EXPECT(slow.foreign == ast.foreign && slow.nitems == ast.nitems && slow.nargs == ast.nargs &&
           slow.bytes == ast.bytes);
    expect_same_nodes(ast.items, slow.items);
    expect_same_diags(sink_mem, sink_slow);
    ast_file_release(&slow);
    npsoff_diags_free(sink_slow);

    if (!ast.foreign) grammar_check_shapes(&ast, sink_mem);
    fuzz_check_diags(sink_mem, path, lines);
    npsoff_diags_sort(sink_mem);
    ast_file_release(&ast);
    npsoff_diags_free(sink_stream);
    npsoff_diags_free(sink_mem);
    return 0;
}
