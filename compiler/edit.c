/* edit.c - field and block edits on NPSOFF source text (include/npsoff/edit.h): the parsed
 * source gives every token's place, each edit becomes a replacement of a few bytes, and
 * everything else is copied as it was.  Where new fields and blocks go is formats/npsoff.md
 * section 20. */
#include "npsoff/edit.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../common/alloc.h"
#include "check.h"
#include "compile.h"
#include "grammar.h"

struct npsoff_source {
    char *text;
    size_t len;
    size_t cap;    /* bytes allocated for text: the next version is written over it when it fits */
    bool borrowed; /* text is the caller's (npsoff_source_compile_borrowed) */
    size_t bom;
    const char *eol;
    ast_file ast;
    size_t *line_start; /* line_start[k]: offset of line k (from 1); [nlines + 1] = len + 1 */
    size_t nlines;
    double to_si[BASE_COUNT];
    long double to_si_ext[BASE_COUNT];
    npsoff_source_block *blocks;
    size_t nblocks;
    npsoff_source_field *fields;
    size_t nfields;
    npsoff_source_state *states;
    size_t nstates, states_cap;
    const ast_node **block_nodes; /* blocks[i]'s node */
    compile_cache cache;          /* the parts of the text and its mass properties, for the next compile */
};

/* ---- parsing ---- */

/* A block of a text's size, asked for as huge pages where the system grants them: a fresh
 * 4 kB page costs a fault on this kind of virtual machine (a few ms per MB), and the source's
 * copy of the text, its line table and an edit's new text are each as large as the text
 * (docs/mover.md, "How fast an edit recompiles"). */
static void *text_block(size_t size) {
    void *p = common_malloc(common_huge_size(size));
    if (p) common_advise_huge(p, size);
    return p;
}

/* Polygons and lines are let go as they are parsed: nothing edits them. */
static bool on_statement(void *user, ast_file *file, ast_node *stmt) {
    (void)user;
    (void)file;
    return stmt->kw == KW_DEFPOLY || stmt->kw == KW_DEFLINE;
}

static bool build_lines(npsoff_source *s) {
    size_t n = 1;
    const char *end = s->text + s->len;
    for (const char *p = s->text; p < end && (p = memchr(p, '\n', (size_t)(end - p))) != NULL; p++)
        n++;
    s->line_start = text_block((n + 2) * sizeof *s->line_start);
    if (!s->line_start) return false;
    s->nlines = n;
    size_t k = 0;
    s->line_start[k++] = 0;
    s->line_start[k++] = s->bom; /* the scanner skips a byte order mark */
    for (const char *p = s->text; p < end && (p = memchr(p, '\n', (size_t)(end - p))) != NULL; p++)
        s->line_start[k++] = (size_t)(p - s->text) + 1;
    s->line_start[k] = s->len + 1;
    return true;
}

/* A token's byte offset, checked to lie within its line; SIZE_MAX when it does not map back. */
static size_t offset_of(const npsoff_source *s, uint32_t line, uint32_t col, uint32_t len) {
    if (line < 1 || line > s->nlines || col < 1) return SIZE_MAX;
    size_t start = s->line_start[line], next = s->line_start[line + 1] - 1;
    size_t off = start + (col - 1);
    if (off > next || len > next - off) return SIZE_MAX;
    return off;
}

static const char *kw_name(lang_kw kw) { return lang_kw_spelling(kw); }

static bool build_outline(npsoff_source *s) {
    size_t nb = 0, nf = 0;
    for (const ast_node *n = s->ast.items; n; n = n->next) {
        if (n->kind == NODE_BLOCK) {
            nb++;
            for (const ast_node *f = n->fields; f; f = f->next)
                nf++;
        }
    }
    s->blocks = common_calloc(nb ? nb : 1, sizeof *s->blocks);
    s->block_nodes = common_calloc(nb ? nb : 1, sizeof *s->block_nodes);
    s->fields = common_calloc(nf ? nf : 1, sizeof *s->fields);
    if (!s->blocks || !s->fields || !s->block_nodes) return false;
    size_t fi = 0;
    for (const ast_node *n = s->ast.items; n; n = n->next) {
        if (n->kind == NODE_STMT) {
            bool state = n->kw == KW_SETMATERIAL || n->kw == KW_SETTEXTURE || n->kw == KW_SETLIGHT ||
                         n->kw == KW_SETLMODEL || n->kw == KW_SETTHRESHOLD;
            if (!state) continue;
            if (common_grow((void **)&s->states, &s->states_cap, s->nstates + 1, sizeof *s->states) != 0)
                return false;
            npsoff_source_state *st = &s->states[s->nstates++];
            st->keyword = kw_name(n->kw);
            st->name = n->kw != KW_SETTHRESHOLD && n->nargs >= 1 && n->args[0].kind == ARG_NAME
                           ? n->args[0].v.text
                           : NULL;
            st->line = n->kw_span.line;
            continue;
        }
        npsoff_source_block *b = &s->blocks[s->nblocks];
        s->block_nodes[s->nblocks++] = n;
        const ast_arg *name = ast_block_name(n);
        b->keyword = kw_name(n->kw);
        b->name = name ? name->v.text : NULL;
        b->line = n->kw_span.line;
        b->end_line = n->closed ? n->end_span.line : n->span.end_line;
        b->fields = &s->fields[fi];
        for (const ast_node *f = n->fields; f; f = f->next) {
            npsoff_source_field *o = &s->fields[fi++];
            o->keyword = kw_name(f->kw);
            o->line = f->kw_span.line;
            o->end_line = f->span.end_line;
            for (const npsoff_source_field *p = b->fields; p < o; p++)
                o->occurrence += strcmp(p->keyword, o->keyword) == 0;
            b->nfields++;
        }
    }
    s->nfields = fi;
    return true;
}

/* A factor in extended precision: most units are decimals (a foot is 0.3048 m), so the
 * shortest decimal of the double, read as a long double, is the definition; the degree and
 * the slug are computed from theirs (as normalise does, compiler/normalise.c). */
static long double extended_factor(double f) {
    static const long double degree = 3.141592653589793238462643383279502884L / 180.0L;
    static const long double slug = 0.45359237L * 9.80665L / 0.3048L;
    if (f == (double)degree) return degree;
    if (f == (double)slug) return slug;
    char buf[32];
    npsoff_format_number(f, buf);
    return strtold(buf, NULL);
}

/* Room a source's text has for the next versions to be written over it (an edit lengthens a
 * text by a few bytes): never touched until used, so it costs no page. */
static size_t text_room(size_t len) { return len + 1 + len / 64 + 4096; }

/* A source over the text in buf (len bytes, cap allocated; it owns buf), ready for a parse into
 * s->ast; NULL (buf freed) when memory runs out. */
static npsoff_source *source_over(const char *path, char *buf, size_t len, size_t cap) {
    npsoff_source *s = common_calloc(1, sizeof *s);
    if (!s) {
        common_free(buf);
        return NULL;
    }
    s->text = buf;
    if (cap) s->text[len] = '\0'; /* else borrowed: the caller's, NUL-terminated already */
    s->len = len;
    s->cap = cap;
    s->borrowed = cap == 0;
    s->bom = len >= 3 && memcmp(s->text, "\xEF\xBB\xBF", 3) == 0 ? 3 : 0;
    const char *nl = memchr(s->text, '\n', len);
    s->eol = nl && nl > s->text && nl[-1] == '\r' ? "\r\n" : "\n";
    ast_file_init(&s->ast, path ? path : "<buffer>");
    return s;
}

/* A source with its text copied. */
static npsoff_source *source_new(const char *path, const char *text, size_t len) {
    size_t cap = len < SIZE_MAX / 2 ? text_room(len) : len + 1;
    char *buf = text_block(cap);
    if (!buf) return NULL;
    if (len) memcpy(buf, text, len);
    return source_over(path, buf, len, cap);
}

/* The source for the next version of prev's text, written over prev's own copy when it fits
 * (the bytes after the change move, the change is copied in: no new buffer of the text's
 * size, whose every page would be a fault), else a copy.  When prev's copy was used, change[]
 * holds the two versions' common prefix and suffix (compile_text_change) and *known is set. */
static npsoff_source *source_next(const char *path, const char *text, size_t len, npsoff_source *prev,
                                  size_t change[2], bool *known) {
    *known = false;
    uintptr_t buf = prev ? (uintptr_t)prev->text : 0, at = (uintptr_t)text;
    bool apart = buf && (at + len <= buf || at >= buf + prev->cap);
    if (!prev || prev->borrowed || !prev->cache.nparts || !apart || len >= prev->cap)
        return source_new(path, text, len);
    compile_text_change(prev->text, prev->len, text, len, &change[0], &change[1]);
    size_t pre = change[0], suf = change[1];
    memmove(prev->text + len - suf, prev->text + prev->len - suf, suf);
    memcpy(prev->text + pre, text + pre, len - suf - pre);
    *known = true;
    char *mine = prev->text;
    prev->text = NULL; /* the new source's now */
    return source_over(path, mine, len, prev->cap);
}

/* The unit factors of a parsed, shape-checked AST. */
static bool source_units(npsoff_source *s, npsoff_diags *sink) {
    static const npsoff_lint_options options;
    check_ctx c;
    memset(&c, 0, sizeof c);
    c.file = &s->ast;
    c.sink = sink;
    c.options = &options;
    file_units u;
    resolve_units(&c, &u);
    memcpy(s->to_si, u.base_to_si, sizeof s->to_si);
    for (int b = 0; b < BASE_COUNT; b++)
        s->to_si_ext[b] = extended_factor(s->to_si[b]);
    return !c.nomem;
}

npsoff_status npsoff_source_parse(const char *path, const char *text, size_t len, npsoff_diags *sink,
                                  npsoff_source **out) {
    if (!out || !sink || (!text && len)) return NPSOFF_ERR_ARGUMENT;
    *out = NULL;
    npsoff_source *s = source_new(path, text, len);
    if (!s) return NPSOFF_ERR_NOMEM;
    uint32_t errors = npsoff_diags_errors(sink);
    grammar_hook hook = {on_statement, NULL, NULL};
    npsoff_status st = grammar_parse_buffer(s->text, len, &s->ast, sink, &hook);
    if (st == NPSOFF_OK && s->ast.foreign) st = NPSOFF_ERR_INVALID;
    if (st == NPSOFF_OK) {
        grammar_check_shapes(&s->ast, sink);
        if (!source_units(s, sink)) st = NPSOFF_ERR_NOMEM;
    }
    if (st == NPSOFF_OK && !npsoff_diags_ok(sink)) st = NPSOFF_ERR_NOMEM;
    if (st == NPSOFF_OK && npsoff_diags_errors(sink) != errors) st = NPSOFF_ERR_INVALID;
    if (st == NPSOFF_OK && (!build_lines(s) || !build_outline(s))) st = NPSOFF_ERR_NOMEM;
    if (st != NPSOFF_OK) {
        npsoff_source_free(s);
        return st;
    }
    *out = s;
    return NPSOFF_OK;
}

/* The rules of the text itself (tokens, grammar, shapes, units): a text with one of these is
 * not edited.  Errors in values (a negative mass) are not among them. */
static bool text_rule(npsoff_rule r) {
    switch (r) {
    case NPSOFF_RULE_BAD_CHARACTER:
    case NPSOFF_RULE_BAD_NUMBER:
    case NPSOFF_RULE_BAD_STRING:
    case NPSOFF_RULE_TOKEN_TOO_LONG:
    case NPSOFF_RULE_UNTERMINATED_COMMENT:
    case NPSOFF_RULE_FOREIGN_FORMAT:
    case NPSOFF_RULE_SYNTAX_ERROR:
    case NPSOFF_RULE_MISSING_DEFEND:
    case NPSOFF_RULE_UNMATCHED_DEFEND:
    case NPSOFF_RULE_UNKNOWN_KEYWORD:
    case NPSOFF_RULE_MISPLACED_KEYWORD:
    case NPSOFF_RULE_WRONG_ARG_COUNT:
    case NPSOFF_RULE_WRONG_ARG_TYPE:
    case NPSOFF_RULE_BAD_UNIT:
    case NPSOFF_RULE_UNKNOWN_UNIT:
    case NPSOFF_RULE_UNIT_DIMENSION:
    case NPSOFF_RULE_NO_UNIT_DATABASE: return true;
    default: return false;
    }
}

npsoff_status npsoff_source_compile(const char *path, const char *text, size_t len,
                                    const npsoff_lint_options *options, npsoff_diags *sink,
                                    npsoff_source **src, npsoff_ir **ir) {
    return npsoff_source_compile_again(path, text, len, options, sink, NULL, src, ir);
}

/* npsoff_source_compile_again and npsoff_source_compile_borrowed: borrow says which; given,
 * the change the caller says it made (borrowed only). */
static npsoff_status compile_next(const char *path, const char *text, size_t len,
                                  const npsoff_lint_options *options, npsoff_diags *sink, npsoff_source *prev,
                                  bool borrow, const npsoff_text_change *given, npsoff_source **src,
                                  npsoff_ir **ir) {
    if (src) *src = NULL;
    if (ir) *ir = NULL;
    if (!src || !sink || (!text && len) || (borrow && (!text || text[len] != '\0'))) {
        npsoff_source_free(prev);
        return NPSOFF_ERR_ARGUMENT;
    }
    size_t change[2] = {0, 0};
    bool known = false;
    if (given && prev) { /* checked against the lengths: a change that does not fit is refused */
        if (given->offset > prev->len || given->old_length > prev->len - given->offset ||
            len != prev->len - given->old_length + given->new_length) {
            npsoff_source_free(prev);
            return NPSOFF_ERR_ARGUMENT;
        }
        change[0] = given->offset;
        change[1] = prev->len - given->offset - given->old_length;
        known = true;
    } else if (prev && prev->borrowed) {
        known = true; /* its text is the caller's, changed since: every byte counts as changed */
    }
    npsoff_source *s = NULL;
    if (borrow) {
        s = source_over(path, (char *)(uintptr_t)text, len, 0);
    } else {
        bool reused = false;
        s = source_next(path, text, len, prev, change, &reused);
        known = known || reused;
    }
    if (!s) {
        npsoff_source_free(prev);
        return NPSOFF_ERR_NOMEM;
    }
    /* The previous version's parts and mass properties move to the new one (compile.c says
     * which are used again); the rest of it goes. */
    if (prev) {
        s->cache = prev->cache;
        compile_cache_init(&prev->cache);
    }
    uint32_t first = npsoff_diags_count(sink), dropped = npsoff_diags_dropped(sink);
    npsoff_status st = compile_buffer_again(path, s->text, len, options, sink, ir, &s->ast, &s->cache,
                                            known ? change : NULL);
    npsoff_source_free(prev);
    bool editable = (st == NPSOFF_OK || st == NPSOFF_ERR_INVALID) && !s->ast.foreign &&
                    npsoff_diags_dropped(sink) == dropped;
    for (uint32_t i = first; editable && i < npsoff_diags_count(sink); i++) {
        const npsoff_diag *d = npsoff_diags_get(sink, i);
        if (d->severity == NPSOFF_SEV_ERROR && text_rule(d->rule)) editable = false;
    }
    if (editable) {
        npsoff_diags *scratch = npsoff_diags_new(0);
        editable = scratch && source_units(s, scratch) && build_lines(s) && build_outline(s);
        npsoff_diags_free(scratch);
        if (!editable && st == NPSOFF_OK) st = NPSOFF_ERR_NOMEM;
    }
    if (!editable) {
        npsoff_source_free(s);
        return st;
    }
    *src = s;
    return st;
}

npsoff_status npsoff_source_compile_again(const char *path, const char *text, size_t len,
                                          const npsoff_lint_options *options, npsoff_diags *sink,
                                          npsoff_source *prev, npsoff_source **src, npsoff_ir **ir) {
    return compile_next(path, text, len, options, sink, prev, false, NULL, src, ir);
}

npsoff_status npsoff_source_compile_borrowed(const char *path, const char *text, size_t len,
                                             const npsoff_lint_options *options, npsoff_diags *sink,
                                             npsoff_source *prev, const npsoff_text_change *change,
                                             npsoff_source **src, npsoff_ir **ir) {
    return compile_next(path, text, len, options, sink, prev, true, change, src, ir);
}

void npsoff_source_free(npsoff_source *s) {
    if (!s) return;
    ast_file_release(&s->ast);
    compile_cache_release(&s->cache);
    if (!s->borrowed) common_free(s->text);
    common_free(s->line_start);
    common_free(s->blocks);
    common_free(s->block_nodes);
    common_free(s->fields);
    common_free(s->states);
    common_free(s);
}

const char *npsoff_source_text(const npsoff_source *s, size_t *len) {
    if (len) *len = s ? s->len : 0;
    return s ? s->text : NULL;
}

const npsoff_source_block *npsoff_source_blocks(const npsoff_source *s, size_t *count) {
    *count = s ? s->nblocks : 0;
    return s ? s->blocks : NULL;
}

const npsoff_source_state *npsoff_source_states(const npsoff_source *s, size_t *count) {
    *count = s ? s->nstates : 0;
    return s ? s->states : NULL;
}

static const ast_node *find_block_node(const npsoff_source *s, lang_kw kw, const char *name, size_t *index) {
    for (size_t i = 0; i < s->nblocks; i++) {
        const ast_node *n = s->block_nodes[i];
        if (n->kw != kw) continue;
        if (name && (!s->blocks[i].name || strcmp(s->blocks[i].name, name) != 0)) continue;
        if (index) *index = i;
        return n;
    }
    return NULL;
}

const npsoff_source_block *npsoff_source_find_block(const npsoff_source *s, const char *keyword,
                                                    const char *name) {
    if (!s || !keyword) return NULL;
    lang_kw kw = lang_keyword(keyword, strlen(keyword));
    size_t i;
    return kw != KW_NONE && find_block_node(s, kw, name, &i) ? &s->blocks[i] : NULL;
}

const npsoff_source_field *npsoff_source_find_field(const npsoff_source_block *b, const char *keyword) {
    const npsoff_source_field *last = NULL;
    for (size_t i = 0; b && keyword && i < b->nfields; i++)
        if (strcmp(b->fields[i].keyword, keyword) == 0) last = &b->fields[i];
    return last;
}

void npsoff_source_units(const npsoff_source *s, double to_si[5]) {
    for (int b = 0; b < BASE_COUNT; b++)
        to_si[b] = s ? s->to_si[b] : 1.0;
}

/* ---- the edit list ---- */

typedef struct repl {
    size_t off, len;
    char *rep; /* owned */
    size_t rep_len;
    size_t seq;
} repl;

typedef struct editor {
    const npsoff_source *s;
    repl *r;
    size_t nr, cap;
    char *why;
    size_t nwhy;
    npsoff_status st;
} editor;

static void say(editor *e, npsoff_status st, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

static void say(editor *e, npsoff_status st, const char *fmt, ...) {
    if (e->st != NPSOFF_OK) return;
    e->st = st;
    if (!e->why || !e->nwhy) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e->why, e->nwhy, fmt, ap);
    va_end(ap);
}

/* A growing byte string. */
typedef struct sbuf {
    char *p;
    size_t n, cap;
    bool nomem;
} sbuf;

static void sb_put(sbuf *b, const char *s, size_t n) {
    if (b->nomem) return;
    if (common_grow((void **)&b->p, &b->cap, b->n + n + 1, 1) != 0) {
        b->nomem = true;
        return;
    }
    memcpy(b->p + b->n, s, n);
    b->n += n;
    b->p[b->n] = '\0';
}
static void sb_str(sbuf *b, const char *s) { sb_put(b, s, strlen(s)); }

/* Takes ownership of rep (an sbuf's bytes). */
static void add_repl(editor *e, size_t off, size_t len, sbuf *rep) {
    if (rep->nomem) {
        common_free(rep->p);
        say(e, NPSOFF_ERR_NOMEM, "out of memory");
        return;
    }
    if (common_grow((void **)&e->r, &e->cap, e->nr + 1, sizeof *e->r) != 0) {
        common_free(rep->p);
        say(e, NPSOFF_ERR_NOMEM, "out of memory");
        return;
    }
    e->r[e->nr] = (repl){off, len, rep->p, rep->n, e->nr};
    e->nr++;
    *rep = (sbuf){0};
}

static void add_cut(editor *e, size_t off, size_t len) {
    sbuf none = {0};
    add_repl(e, off, len, &none);
}

/* ---- places ---- */

static size_t arg_off(const npsoff_source *s, const ast_arg *a) {
    return offset_of(s, a->line, a->col, a->len);
}

static size_t node_kw_off(const npsoff_source *s, const ast_node *n) {
    return offset_of(s, n->kw_span.line, n->kw_span.col, 1);
}

/* The offset just past a node's last token: its last argument (a block: its header) or its
 * keyword. */
static size_t node_end(const npsoff_source *s, const ast_node *n) {
    if (n->nargs > 0) {
        const ast_arg *a = &n->args[n->nargs - 1];
        size_t o = arg_off(s, a);
        return o == SIZE_MAX ? SIZE_MAX : o + a->len;
    }
    size_t o = node_kw_off(s, n);
    if (o == SIZE_MAX || n->kw_span.end_col < n->kw_span.col) return SIZE_MAX;
    return o + (n->kw_span.end_col - n->kw_span.col + 1);
}

static size_t defend_end(const npsoff_source *s, const ast_node *b) {
    if (!b->closed) return SIZE_MAX;
    size_t o = offset_of(s, b->end_span.line, b->end_span.col, 6);
    return o == SIZE_MAX ? SIZE_MAX : o + 6;
}

static size_t line_begin(const npsoff_source *s, size_t off) {
    while (off > s->bom && s->text[off - 1] != '\n')
        off--;
    return off;
}

/* Whether only blanks stand between the start of off's line and off. */
static bool alone_before(const npsoff_source *s, size_t off) {
    for (size_t p = line_begin(s, off); p < off; p++)
        if (s->text[p] != ' ' && s->text[p] != '\t') return false;
    return true;
}

/* From off (just past a token): when the rest of its line is blanks and at most one comment
 * that closes on the line, the offset of the next line's start (or of the end of the text);
 * otherwise SIZE_MAX. */
static size_t rest_of_line(const npsoff_source *s, size_t off) {
    size_t p = off;
    while (p < s->len && (s->text[p] == ' ' || s->text[p] == '\t' || s->text[p] == '\r'))
        p++;
    if (p + 1 < s->len && s->text[p] == '/' && s->text[p + 1] == '*') {
        size_t q = p + 2;
        while (q + 1 < s->len && s->text[q] != '\n' && !(s->text[q] == '*' && s->text[q + 1] == '/'))
            q++;
        if (q + 1 >= s->len || s->text[q] == '\n') return SIZE_MAX;
        p = q + 2;
        while (p < s->len && (s->text[p] == ' ' || s->text[p] == '\t' || s->text[p] == '\r'))
            p++;
    }
    if (p == s->len) return p;
    return s->text[p] == '\n' ? p + 1 : SIZE_MAX;
}

/* The blanks that indent off's line (when only blanks precede off). */
static void indent_of(const npsoff_source *s, size_t off, sbuf *b, const char *fallback) {
    if (off != SIZE_MAX && alone_before(s, off)) {
        size_t ls = line_begin(s, off);
        sb_put(b, s->text + ls, off - ls);
    } else {
        sb_str(b, fallback);
    }
}

/* ---- arguments ---- */

static long double dim_factor(const npsoff_source *s, lang_dim dim) {
    long double num = 1.0L, den = 1.0L;
    for (int b = 0; b < BASE_COUNT; b++) {
        int e = lang_dim_exponent(dim, (lang_base)b);
        for (int k = 0; k < e; k++)
            num *= s->to_si_ext[b];
        for (int k = 0; k < -e; k++)
            den *= s->to_si_ext[b];
    }
    return num / den;
}

static bool is_name(const char *w) {
    size_t n = w ? strlen(w) : 0;
    if (n == 0 || n > 255) return false;
    if (!((w[0] >= 'A' && w[0] <= 'Z') || (w[0] >= 'a' && w[0] <= 'z') || w[0] == '_')) return false;
    for (size_t i = 1; i < n; i++) {
        char c = w[i];
        if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
              c == '.' || c == '-'))
            return false;
    }
    return lang_keyword(w, n) == KW_NONE;
}

/* The text of argument i of field f from an edit argument; false (and why) when it does not fit
 * the slot.  *value is the number in the file's units (for the keep-the-spelling test). */
static bool arg_text(editor *e, const lang_field *f, uint8_t si, const npsoff_edit_arg *a, char buf[300],
                     double *value) {
    const lang_slot *sl = &f->slots[si];
    const char *kw = lang_kw_spelling(f->kw);
    *value = 0;
    switch (sl->kind) {
    case SLOT_NUMBER:
    case SLOT_COUNT: {
        if (a->is_word) {
            say(e, NPSOFF_ERR_ARGUMENT, "'%s' takes a number as argument %u, not a word", kw, si + 1u);
            return false;
        }
        if (!isfinite(a->number)) {
            say(e, NPSOFF_ERR_ARGUMENT, "'%s': argument %u is not a finite number", kw, si + 1u);
            return false;
        }
        double v = a->number;
        if (sl->kind == SLOT_NUMBER) {
            v = (double)((long double)a->number / dim_factor(e->s, sl->dim));
            if (!isfinite(v)) {
                say(e, NPSOFF_ERR_ARGUMENT, "'%s': argument %u overflows in the file's units", kw, si + 1u);
                return false;
            }
        } else if (v < 0 || v > 4294967295.0 || v != floor(v)) {
            say(e, NPSOFF_ERR_ARGUMENT, "'%s': argument %u must be a whole number", kw, si + 1u);
            return false;
        }
        *value = v + 0.0; /* no "-0" for a negative zero */
        npsoff_format_number(*value, buf);
        return true;
    }
    case SLOT_BOOL:
    case SLOT_ENUM:
    case SLOT_LITERAL:
    case SLOT_REF: {
        const char *w = a->is_word ? a->word : NULL;
        bool ok = w != NULL;
        if (ok && sl->kind == SLOT_BOOL) ok = strcmp(w, "yes") == 0 || strcmp(w, "no") == 0;
        if (ok && (sl->kind == SLOT_ENUM || sl->kind == SLOT_LITERAL)) {
            ok = false;
            for (uint8_t k = 0; k < sl->nwords; k++)
                ok |= strcmp(w, sl->words[k]) == 0;
        }
        if (ok && sl->kind == SLOT_REF) ok = is_name(w);
        if (!ok) {
            say(e, NPSOFF_ERR_ARGUMENT, "'%s': argument %u must be %s", kw, si + 1u,
                sl->kind == SLOT_BOOL  ? "yes or no"
                : sl->kind == SLOT_REF ? "a name"
                                       : "one of the field's words");
            return false;
        }
        snprintf(buf, 300, "%s", w);
        return true;
    }
    default:
        say(e, NPSOFF_ERR_ARGUMENT, "'%s' cannot be edited (its arguments are not fixed numbers and words)",
            kw);
        return false;
    }
}

static const lang_field *edit_field(editor *e, lang_kw block, const char *field) {
    lang_kw kw = field ? lang_keyword(field, strlen(field)) : KW_NONE;
    const lang_field *f = kw != KW_NONE ? lang_field_find(block, kw) : NULL;
    if (!f) {
        say(e, NPSOFF_ERR_ARGUMENT, "'%s' has no field '%.60s'", lang_kw_spelling(block), field ? field : "");
        return NULL;
    }
    if (f->variadic) {
        say(e, NPSOFF_ERR_ARGUMENT, "'%s' cannot be edited (a variable-length list)", field);
        return NULL;
    }
    return f;
}

/* "kw a b c" for a new field; false on a bad argument. */
static bool field_text(editor *e, const lang_field *f, const npsoff_edit_arg *args, size_t nargs, sbuf *b) {
    if (nargs != f->nslots) {
        say(e, NPSOFF_ERR_ARGUMENT, "'%s' takes %u arguments, not %zu", lang_kw_spelling(f->kw),
            (unsigned)f->nslots, nargs);
        return false;
    }
    sb_str(b, lang_kw_spelling(f->kw));
    for (uint8_t i = 0; i < f->nslots; i++) {
        char t[300];
        double v;
        if (!arg_text(e, f, i, &args[i], t, &v)) return false;
        sb_str(b, " ");
        sb_str(b, t);
    }
    return true;
}

/* The order fields.def gives a block's fields: new fields keep it. */
static size_t field_rank(lang_kw block, lang_kw kw) {
    size_t count;
    const lang_field *all = lang_fields(&count);
    size_t r = 0;
    for (size_t i = 0; i < count; i++) {
        if (all[i].ctx != block) continue;
        if (all[i].kw == kw) return r;
        r++;
    }
    return SIZE_MAX;
}

/* ---- the edits ---- */

/* Inserts a whole field line after node `after` (a field, or the block itself for its header). */
static void insert_after(editor *e, const ast_node *block, const ast_node *after, sbuf *line) {
    const npsoff_source *s = e->s;
    size_t end = node_end(s, after);
    if (end == SIZE_MAX) {
        common_free(line->p);
        say(e, NPSOFF_ERR_LIMIT, "a position in the file does not map back to its bytes");
        return;
    }
    size_t next = rest_of_line(s, end);
    sbuf t = {0};
    if (next != SIZE_MAX) {
        if (after == block) {
            /* The first field: the block's indentation plus four spaces, or the next line's. */
            indent_of(s, node_kw_off(s, block), &t, "");
            sb_str(&t, "    ");
        } else {
            indent_of(s, node_kw_off(s, after), &t, "    ");
        }
        if (next == s->len && (s->len == 0 || s->text[s->len - 1] != '\n')) {
            sbuf u = {0};
            sb_str(&u, s->eol);
            sb_put(&u, t.p, t.n);
            common_free(t.p);
            t = u;
        }
        sb_put(&t, line->p, line->n);
        sb_str(&t, s->eol);
        add_repl(e, next, 0, &t);
    } else {
        sb_str(&t, " ");
        sb_put(&t, line->p, line->n);
        add_repl(e, end, 0, &t);
    }
    common_free(line->p);
    *line = (sbuf){0};
}

/* Inserts a field line before field `before`. */
static void insert_before(editor *e, const ast_node *before, sbuf *line) {
    const npsoff_source *s = e->s;
    size_t off = node_kw_off(s, before);
    if (off == SIZE_MAX) {
        common_free(line->p);
        say(e, NPSOFF_ERR_LIMIT, "a position in the file does not map back to its bytes");
        return;
    }
    sbuf t = {0};
    if (alone_before(s, off)) {
        indent_of(s, off, &t, "    ");
        sb_put(&t, line->p, line->n);
        sb_str(&t, s->eol);
        add_repl(e, line_begin(s, off), 0, &t);
    } else {
        sb_put(&t, line->p, line->n);
        sb_str(&t, " ");
        add_repl(e, off, 0, &t);
    }
    common_free(line->p);
    *line = (sbuf){0};
}

static void add_field(editor *e, const ast_node *block, const lang_field *f, sbuf *line) {
    size_t rank = field_rank(block->kw, f->kw);
    const ast_node *after = NULL, *before = NULL;
    for (const ast_node *g = block->fields; g; g = g->next) {
        size_t r = field_rank(block->kw, g->kw);
        if (r <= rank)
            after = g; /* the last field at or before its place (a repeat follows its kind) */
        else if (!before)
            before = g;
    }
    if (after)
        insert_after(e, block, after, line);
    else if (before)
        insert_before(e, before, line);
    else
        insert_after(e, block, block, line);
}

static void replace_args(editor *e, const ast_node *n, const lang_field *f, const npsoff_edit_arg *args,
                         size_t nargs) {
    const npsoff_source *s = e->s;
    if (nargs != f->nslots) {
        say(e, NPSOFF_ERR_ARGUMENT, "'%s' takes %u arguments, not %zu", lang_kw_spelling(f->kw),
            (unsigned)f->nslots, nargs);
        return;
    }
    if (!n->ok || n->nargs != f->nslots) {
        say(e, NPSOFF_ERR_INVALID, "line %u: '%s' is malformed; fix it by hand first", n->kw_span.line,
            lang_kw_spelling(f->kw));
        return;
    }
    for (uint8_t i = 0; i < f->nslots && e->st == NPSOFF_OK; i++) {
        char t[300];
        double v;
        if (!arg_text(e, f, i, &args[i], t, &v)) return;
        const ast_arg *a = &n->args[i];
        if (a->kind == ARG_NUMBER && !args[i].is_word && a->v.num == v) continue; /* keep "10.0" as it is */
        if ((a->kind == ARG_NAME || a->kind == ARG_YES || a->kind == ARG_NO) && args[i].is_word) {
            size_t o = arg_off(s, a);
            if (o != SIZE_MAX && strlen(t) == a->len && memcmp(s->text + o, t, a->len) == 0) continue;
        }
        size_t o = arg_off(s, a);
        if (o == SIZE_MAX) {
            say(e, NPSOFF_ERR_LIMIT, "a position in the file does not map back to its bytes");
            return;
        }
        sbuf b = {0};
        sb_str(&b, t);
        add_repl(e, o, a->len, &b);
    }
}

static void remove_field(editor *e, const ast_node *n) {
    const npsoff_source *s = e->s;
    size_t start = node_kw_off(s, n), end = node_end(s, n);
    if (start == SIZE_MAX || end == SIZE_MAX) {
        say(e, NPSOFF_ERR_LIMIT, "a position in the file does not map back to its bytes");
        return;
    }
    size_t next = rest_of_line(s, end);
    if (alone_before(s, start) && next != SIZE_MAX) {
        add_cut(e, line_begin(s, start), next - line_begin(s, start));
        return;
    }
    while (start > 0 && (s->text[start - 1] == ' ' || s->text[start - 1] == '\t'))
        start--;
    add_cut(e, start, end - start);
}

/* The canonical order of the blocks an edit may add: a new block goes after the last block of
 * its kind, or of the nearest kind before it here. */
static const lang_kw block_order[] = {KW_DEFUNITS,       KW_DEFPHYSICS, KW_DEFFORCE,
                                      KW_DEFGLOBALFORCE, KW_DEFCONTROL, KW_DEFMAPPING};
enum { NBLOCK_ORDER = sizeof block_order / sizeof block_order[0] };

static bool is_blank_char(char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

/* After the file's leading comment (and the rest of its line), else the start. */
static size_t leading_position(const npsoff_source *s, bool *comment) {
    size_t p = s->bom;
    *comment = false;
    while (p < s->len && is_blank_char(s->text[p]))
        p++;
    if (p + 1 >= s->len || s->text[p] != '/' || s->text[p + 1] != '*') return s->bom;
    size_t q = p + 2;
    while (q + 1 < s->len && !(s->text[q] == '*' && s->text[q + 1] == '/'))
        q++;
    if (q + 1 >= s->len) return s->bom;
    q += 2;
    while (q < s->len && (s->text[q] == ' ' || s->text[q] == '\t' || s->text[q] == '\r'))
        q++;
    if (q < s->len && s->text[q] == '\n') q++;
    *comment = true;
    return q;
}

static void add_block(editor *e, lang_kw kw, const char *name, const npsoff_edit_field *fields,
                      size_t nfields) {
    const npsoff_source *s = e->s;
    const lang_block *lb = lang_block_find(kw);
    size_t rank = NBLOCK_ORDER;
    for (size_t i = 0; i < NBLOCK_ORDER; i++)
        if (block_order[i] == kw) rank = i;
    if (!lb || rank == NBLOCK_ORDER) {
        say(e, NPSOFF_ERR_ARGUMENT, "'%s' is not a block an edit may add", lang_kw_spelling(kw));
        return;
    }
    if (lb->name == NAME_REQUIRED && !name) {
        say(e, NPSOFF_ERR_ARGUMENT, "a '%s' needs a name", lang_kw_spelling(kw));
        return;
    }
    if (name && lb->name == NAME_NONE) {
        say(e, NPSOFF_ERR_ARGUMENT, "a '%s' has no name", lang_kw_spelling(kw));
        return;
    }
    if (name && !is_name(name)) {
        say(e, NPSOFF_ERR_ARGUMENT,
            "'%.60s' is not a name (a letter or '_', then letters, digits, '_', '.', '-')", name);
        return;
    }
    if (name && find_block_node(s, kw, name, NULL)) {
        say(e, NPSOFF_ERR_ARGUMENT, "there is a '%s %s' already", lang_kw_spelling(kw), name);
        return;
    }
    if (!name && lb->name == NAME_NONE && find_block_node(s, kw, NULL, NULL)) {
        say(e, NPSOFF_ERR_ARGUMENT, "the file has a '%s' block already", lang_kw_spelling(kw));
        return;
    }
    sbuf body = {0};
    sb_str(&body, lang_kw_spelling(kw));
    if (name) {
        sb_str(&body, " ");
        sb_str(&body, name);
    }
    sb_str(&body, s->eol);
    for (size_t i = 0; i < nfields && e->st == NPSOFF_OK; i++) {
        const lang_field *f = edit_field(e, kw, fields[i].field);
        if (!f) break;
        for (size_t j = 0; j < i; j++)
            if (!f->repeatable && strcmp(fields[j].field, fields[i].field) == 0)
                say(e, NPSOFF_ERR_ARGUMENT, "'%s' is given twice", fields[i].field);
        sb_str(&body, "    ");
        if (!field_text(e, f, fields[i].args, fields[i].nargs, &body)) break;
        sb_str(&body, s->eol);
    }
    sb_str(&body, "defend");
    sb_str(&body, s->eol);
    if (e->st != NPSOFF_OK) {
        common_free(body.p);
        return;
    }
    /* The anchor: the last block of this kind or the nearest kind before it. */
    const ast_node *anchor = NULL;
    for (size_t r = rank + 1; r-- > 0 && !anchor;)
        for (size_t i = 0; i < s->nblocks; i++)
            if (s->block_nodes[i]->kw == block_order[r] && s->block_nodes[i]->closed)
                anchor = s->block_nodes[i];
    sbuf t = {0};
    if (anchor) {
        size_t end = defend_end(s, anchor);
        size_t next = end == SIZE_MAX ? SIZE_MAX : rest_of_line(s, end);
        if (end == SIZE_MAX) {
            common_free(body.p);
            say(e, NPSOFF_ERR_LIMIT, "a position in the file does not map back to its bytes");
            return;
        }
        if (next == SIZE_MAX) { /* something follows 'defend' on its line: start new lines */
            sb_str(&t, s->eol);
            sb_str(&t, s->eol);
            sb_put(&t, body.p, body.n);
            add_repl(e, end, 0, &t);
        } else {
            if (next == s->len && s->len > 0 && s->text[s->len - 1] != '\n') sb_str(&t, s->eol);
            sb_str(&t, s->eol);
            sb_put(&t, body.p, body.n);
            add_repl(e, next, 0, &t);
        }
    } else {
        bool comment;
        size_t at = leading_position(s, &comment);
        if (comment && at > 0 && s->text[at - 1] != '\n') sb_str(&t, s->eol);
        if (comment) sb_str(&t, s->eol);
        sb_put(&t, body.p, body.n);
        if (at < s->len && s->text[at] != '\n' && s->text[at] != '\r') sb_str(&t, s->eol);
        add_repl(e, at, 0, &t);
    }
    common_free(body.p);
}

/* Whether the line before the one starting at line_start holds only blanks; *prev_start is where it starts.
 */
static bool blank_line_before(const npsoff_source *s, size_t line_start, size_t *prev_start) {
    if (line_start <= s->bom) return false;
    size_t p = line_start - 1; /* the '\n' ending the previous line */
    size_t ps = line_begin(s, p);
    for (size_t q = ps; q < p; q++)
        if (s->text[q] != ' ' && s->text[q] != '\t' && s->text[q] != '\r') return false;
    *prev_start = ps;
    return true;
}

static void remove_block(editor *e, const ast_node *b) {
    const npsoff_source *s = e->s;
    size_t start = node_kw_off(s, b), end = defend_end(s, b);
    if (start == SIZE_MAX || end == SIZE_MAX) {
        say(e, NPSOFF_ERR_LIMIT, "the block is not closed or does not map back to its bytes");
        return;
    }
    size_t next = rest_of_line(s, end);
    if (!alone_before(s, start) || next == SIZE_MAX) {
        while (start > 0 && (s->text[start - 1] == ' ' || s->text[start - 1] == '\t'))
            start--;
        add_cut(e, start, end - start);
        return;
    }
    start = line_begin(s, start);
    /* Its comment: one that ends on the line just above, alone on its lines. */
    if (start > s->bom) {
        size_t p = start - 1; /* '\n' */
        while (p > s->bom && (s->text[p - 1] == ' ' || s->text[p - 1] == '\t' || s->text[p - 1] == '\r'))
            p--;
        if (p >= s->bom + 2 && s->text[p - 1] == '/' && s->text[p - 2] == '*') {
            size_t q = p - 2;
            while (q >= s->bom + 2 && !(s->text[q - 2] == '/' && s->text[q - 1] == '*'))
                q--;
            if (q >= s->bom + 2 && alone_before(s, q - 2)) start = line_begin(s, q - 2);
        }
    }
    size_t prev;
    if (blank_line_before(s, start, &prev)) start = prev;
    add_cut(e, start, next - start);
}

static void do_edit(editor *e, const npsoff_edit *ed) {
    const npsoff_source *s = e->s;
    lang_kw bkw = ed->block ? lang_keyword(ed->block, strlen(ed->block)) : KW_NONE;
    const lang_block *lb = bkw != KW_NONE ? lang_block_find(bkw) : NULL;
    if (!lb) {
        say(e, NPSOFF_ERR_ARGUMENT, "'%.60s' is not a block keyword", ed->block ? ed->block : "");
        return;
    }
    if (ed->kind == NPSOFF_EDIT_ADD_BLOCK) {
        add_block(e, bkw, ed->name, ed->fields, ed->nfields);
        return;
    }
    const ast_node *b = find_block_node(s, bkw, ed->name, NULL);
    if (ed->kind == NPSOFF_EDIT_REMOVE_BLOCK) {
        if (!b)
            say(e, NPSOFF_ERR_NOT_FOUND, "no '%s%s%s' in the file", ed->block, ed->name ? " " : "",
                ed->name ? ed->name : "");
        else
            remove_block(e, b);
        return;
    }
    if (ed->kind != NPSOFF_EDIT_SET_FIELD && ed->kind != NPSOFF_EDIT_REMOVE_FIELD) {
        say(e, NPSOFF_ERR_ARGUMENT, "unknown edit kind %d", (int)ed->kind);
        return;
    }
    const lang_field *f = edit_field(e, bkw, ed->field);
    if (!f) return;
    if (!b) {
        if (ed->kind == NPSOFF_EDIT_REMOVE_FIELD) return; /* nothing to remove */
        if (bkw != KW_DEFPHYSICS) {
            say(e, NPSOFF_ERR_NOT_FOUND, "no '%s%s%s' in the file", ed->block, ed->name ? " " : "",
                ed->name ? ed->name : "");
            return;
        }
        npsoff_edit_field one = {ed->field, ed->args, ed->nargs};
        add_block(e, bkw, NULL, &one, 1);
        return;
    }
    const ast_node *last = NULL, *nth = NULL;
    uint32_t count = 0;
    for (const ast_node *g = b->fields; g; g = g->next) {
        if (g->kw != f->kw) continue;
        if (count == ed->occurrence) nth = g;
        last = g;
        count++;
    }
    if (ed->kind == NPSOFF_EDIT_REMOVE_FIELD) {
        if (f->repeatable) {
            if (nth) remove_field(e, nth);
            return;
        }
        for (const ast_node *g = b->fields; g && e->st == NPSOFF_OK; g = g->next)
            if (g->kw == f->kw) remove_field(e, g);
        return;
    }
    const ast_node *target = f->repeatable ? nth : last;
    if (f->repeatable && !nth && ed->occurrence != count) {
        say(e, NPSOFF_ERR_ARGUMENT, "'%s' has %u occurrences; occurrence %u is past them", ed->field, count,
            ed->occurrence);
        return;
    }
    if (target) {
        replace_args(e, target, f, ed->args, ed->nargs);
        return;
    }
    sbuf line = {0};
    if (!field_text(e, f, ed->args, ed->nargs, &line)) {
        common_free(line.p);
        return;
    }
    add_field(e, b, f, &line);
}

static int repl_order(const void *pa, const void *pb) {
    const repl *a = pa, *b = pb;
    if (a->off != b->off) return a->off < b->off ? -1 : 1;
    return a->seq < b->seq ? -1 : a->seq > b->seq;
}

/* The edits as replacements of s's text, in text order, checked not to overlap; *size the
 * edited text's length.  e->st says whether they were made. */
static void plan_edits(editor *e, const npsoff_edit *edits, size_t nedits, size_t *size_out) {
    const npsoff_source *s = e->s;
    for (size_t i = 0; i < nedits && e->st == NPSOFF_OK; i++)
        do_edit(e, &edits[i]);
    if (e->st == NPSOFF_OK && e->nr > 1) qsort(e->r, e->nr, sizeof *e->r, repl_order);
    size_t size = s->len, prev_end = 0;
    for (size_t i = 0; i < e->nr && e->st == NPSOFF_OK; i++) {
        const repl *r = &e->r[i];
        if (r->off < prev_end || r->off > s->len || r->len > s->len - r->off) {
            say(e, NPSOFF_ERR_ARGUMENT, "two edits touch the same place; make them one at a time");
            break;
        }
        /* Two insertions at one place from different edits would interleave unpredictably. */
        if (i > 0 && r->len == 0 && e->r[i - 1].len == 0 && e->r[i - 1].off == r->off) {
            say(e, NPSOFF_ERR_ARGUMENT, "two edits insert at the same place; make them one at a time");
            break;
        }
        prev_end = r->off + r->len;
        size -= r->len;
        if (r->rep_len > SIZE_MAX - 1 - size) {
            say(e, NPSOFF_ERR_LIMIT, "the edited text is too large");
            break;
        }
        size += r->rep_len;
    }
    *size_out = size;
}

/* s's text from `from` with the replacements r[0..n) made, up to `to`, into buf; its length. */
static size_t compose(const npsoff_source *s, const repl *r, size_t n, size_t from, size_t to, char *buf) {
    size_t o = 0;
    for (size_t i = 0; i < n; i++) {
        memcpy(buf + o, s->text + from, r[i].off - from);
        o += r[i].off - from;
        if (r[i].rep_len) memcpy(buf + o, r[i].rep, r[i].rep_len);
        o += r[i].rep_len;
        from = r[i].off + r[i].len;
    }
    memcpy(buf + o, s->text + from, to - from);
    return o + (to - from);
}

static void editor_release(editor *e) {
    for (size_t i = 0; i < e->nr; i++)
        common_free(e->r[i].rep);
    common_free(e->r);
}

npsoff_status npsoff_source_edit(const npsoff_source *s, const npsoff_edit *edits, size_t nedits, char **out,
                                 size_t *out_len, char *why, size_t nwhy) {
    if (why && nwhy) why[0] = '\0';
    if (!s || !out || !out_len || (!edits && nedits)) return NPSOFF_ERR_ARGUMENT;
    *out = NULL;
    *out_len = 0;
    editor e = {s, NULL, 0, 0, why, nwhy, NPSOFF_OK};
    size_t size = 0;
    plan_edits(&e, edits, nedits, &size);
    char *buf = NULL;
    if (e.st == NPSOFF_OK) {
        buf = text_block(size + 1);
        if (!buf) say(&e, NPSOFF_ERR_NOMEM, "out of memory");
    }
    if (e.st == NPSOFF_OK) {
        size_t o = compose(s, e.r, e.nr, 0, s->len, buf);
        buf[o] = '\0';
        *out = buf;
        *out_len = o;
    }
    editor_release(&e);
    return e.st;
}

npsoff_status npsoff_source_edit_span(const npsoff_source *s, const npsoff_edit *edits, size_t nedits,
                                      npsoff_edit_span *span, char *why, size_t nwhy) {
    if (why && nwhy) why[0] = '\0';
    if (!s || !span || (!edits && nedits)) return NPSOFF_ERR_ARGUMENT;
    memset(span, 0, sizeof *span);
    editor e = {s, NULL, 0, 0, why, nwhy, NPSOFF_OK};
    size_t size = 0;
    plan_edits(&e, edits, nedits, &size);
    if (e.st == NPSOFF_OK && e.nr > 0) {
        /* From the first replacement to the end of the last, then the bytes both ends share
         * trimmed away (a value set to what it was changes nothing). */
        size_t from = e.r[0].off, to = e.r[e.nr - 1].off + e.r[e.nr - 1].len;
        size_t n = size - (s->len - (to - from)); /* the new bytes of [from, to) */
        char *buf = common_malloc(n + 1);
        if (!buf) {
            say(&e, NPSOFF_ERR_NOMEM, "out of memory");
        } else {
            n = compose(s, e.r, e.nr, from, to, buf);
            size_t old = to - from, pre = 0, suf = 0;
            while (pre < n && pre < old && buf[pre] == s->text[from + pre])
                pre++;
            while (suf < n - pre && suf < old - pre && buf[n - 1 - suf] == s->text[to - 1 - suf])
                suf++;
            memmove(buf, buf + pre, n - pre - suf);
            buf[n - pre - suf] = '\0';
            span->offset = from + pre;
            span->length = old - pre - suf;
            span->bytes = buf;
            span->nbytes = n - pre - suf;
        }
    }
    if (e.st == NPSOFF_OK && !span->bytes) {
        span->offset = 0;
        span->bytes = common_calloc(1, 1);
        if (!span->bytes) say(&e, NPSOFF_ERR_NOMEM, "out of memory");
    }
    editor_release(&e);
    return e.st;
}

void npsoff_edit_span_free(npsoff_edit_span *span) {
    if (!span) return;
    common_free(span->bytes);
    span->bytes = NULL;
}

void npsoff_edit_free(char *text) { common_free(text); }
