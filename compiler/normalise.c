/* normalise.c - rewrite an NPSOFF file into other units by editing its token stream: only the
 * bytes of the numbers and unit words that change are replaced, so comments, layout and
 * token order survive, and a second pass into the same units is the identity (compiler.h,
 * npsoff_normalise_buffer). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../common/alloc.h"
#include "check.h"
#include "convert.h"
#include "grammar.h"
#include "npsoff/compiler.h"
#include "resolve.h"
#include "units.h"

/* The public quantities are the language's base quantities, in the same order. */
_Static_assert((int)NPSOFF_QUANTITY_LENGTH == BASE_LENGTH && (int)NPSOFF_QUANTITY_FORCE == BASE_FORCE &&
                   (int)NPSOFF_QUANTITY_MASS == BASE_MASS && (int)NPSOFF_QUANTITY_TIME == BASE_TIME &&
                   (int)NPSOFF_QUANTITY_ANGLE == BASE_ANGLE && (int)NPSOFF_QUANTITY_COUNT == BASE_COUNT,
               "npsoff_quantity is lang_base");

/* ---- targets ---- */

void npsoff_normalise_target_si(npsoff_normalise_target *t) {
    for (int b = 0; b < BASE_COUNT; b++)
        t->unit[b] = lang_si_word((lang_base)b);
}

bool npsoff_normalise_unit_ok(npsoff_quantity which, const char *word, char *why, size_t n) {
    lang_base base = (lang_base)which;
    units_result r;
    const char *quantity = lang_base_name(base);
    if (base == BASE_ANGLE && word && !lang_angle_unit(word)) {
        /* The words a file may declare, whatever else UDUNITS-2 knows (formats/npsoff.md 5). */
        const char *best = lang_angle_suggest(word);
        snprintf(why, n, "an angle unit is degrees (degree, deg) or radians (radian, rad), not '%.60s'%s%s%s",
                 word, best ? "; did you mean '" : "", best ? best : "", best ? "'?" : "");
        return false;
    }
    switch (units_resolve(word, base, &r)) {
    case UNITS_OK: return true;
    case UNITS_UNKNOWN: {
        const char *best = units_suggest(word, base);
        if (best)
            snprintf(why, n, "unknown unit '%.60s'; did you mean '%s'?", word, best);
        else
            snprintf(why, n, "unknown unit '%.60s'", word);
        return false;
    }
    case UNITS_WRONG_KIND: {
        bool pound = base == BASE_FORCE && (strcmp(word, "pound") == 0 || strcmp(word, "pounds") == 0 ||
                                            strcmp(word, "lb") == 0 || strcmp(word, "lbs") == 0);
        snprintf(why, n, "'%.60s' is a unit of %s, not %s%s", word, r.actual, quantity,
                 pound ? "; use 'lbf' (pound-force)" : "");
        return false;
    }
    case UNITS_MALFORMED:
        snprintf(why, n, "malformed unit '%.60s': a unit is one word of letters, digits and '_'",
                 word ? word : "");
        return false;
    case UNITS_NO_DATABASE:
        snprintf(why, n, "cannot check unit '%.60s': cannot read %s", word, r.detail);
        return false;
    case UNITS_NOMEM: snprintf(why, n, "out of memory"); return false;
    }
    return false;
}

/* ---- the edit list ---- */

/* Replace text[off .. off+len) with rep (len 0: insert before off). */
typedef struct edit {
    size_t off, len;
    const char *rep;
    size_t rep_len;
    size_t seq; /* insertion order: keeps inserts at one offset in the order made */
} edit;

typedef struct rewriter {
    const char *text;
    size_t len;
    const char *path;
    npsoff_diags *sink;
    ast_file ast;
    size_t *line_start; /* line_start[k] is the offset of line k (from 1); [nlines + 1] = len */
    size_t nlines;
    edit *edits;
    size_t nedits, cap;
    const char *word[BASE_COUNT]; /* the unit word to write, or NULL to keep the file's */
    double from[BASE_COUNT], to[BASE_COUNT], defaults[BASE_COUNT];
    conv_table from_units, to_units; /* by dimension, for conv_rewrite_value */
    size_t bom;                      /* 3 when the text starts with a UTF-8 byte order mark */
    const char *eol;                 /* the file's line ending, for inserted lines */
    npsoff_status st;
} rewriter;

static void fail(rewriter *rw, npsoff_status st) {
    if (rw->st == NPSOFF_OK) rw->st = st;
}

/* A copy of s in the AST's arena, which dies with the rewrite. */
static const char *keep(rewriter *rw, const char *s, size_t n) {
    char *p = arena_strndup(&rw->ast.mem, s, n);
    if (!p) fail(rw, NPSOFF_ERR_NOMEM);
    return p;
}

static void add_edit(rewriter *rw, size_t off, size_t len, const char *rep, size_t rep_len) {
    if (!rep) return;
    if (common_grow((void **)&rw->edits, &rw->cap, rw->nedits + 1, sizeof *rw->edits) != 0) {
        fail(rw, NPSOFF_ERR_NOMEM);
        return;
    }
    rw->edits[rw->nedits] = (edit){off, len, rep, rep_len, rw->nedits};
    rw->nedits++;
}

static bool build_lines(rewriter *rw) {
    size_t n = 1;
    for (size_t i = 0; i < rw->len; i++)
        n += rw->text[i] == '\n';
    rw->line_start = common_calloc(n + 2, sizeof *rw->line_start);
    if (!rw->line_start) return false;
    rw->nlines = n;
    /* The scanner skips a byte order mark: line 1, column 1 is the byte after it. */
    size_t k = 1;
    rw->line_start[k++] = rw->bom;
    for (size_t i = 0; i < rw->len; i++)
        if (rw->text[i] == '\n') rw->line_start[k++] = i + 1;
    rw->line_start[k] = rw->len + 1;
    return true;
}

/* The byte offset of a token, checked to lie within its line; SIZE_MAX when the position does
 * not map back (a line or column past 2^32 saturates in the scanner). */
static size_t offset_of(const rewriter *rw, uint32_t line, uint32_t col, uint32_t len) {
    if (line < 1 || line > rw->nlines || col < 1) return SIZE_MAX;
    size_t start = rw->line_start[line], next = rw->line_start[line + 1] - 1; /* next: the '\n' or end */
    size_t off = start + (col - 1);
    if (off > next || len > next - off) return SIZE_MAX;
    return off;
}

/* ---- conversion ---- */

/* Whether a number of dimension dim changes: some base it depends on changes factor. */
static bool dim_changes(const rewriter *rw, lang_dim dim) {
    for (int b = 0; b < BASE_COUNT; b++)
        if (lang_dim_exponent(dim, (lang_base)b) != 0 && rw->from[b] != rw->to[b]) return true;
    return false;
}

static void convert(rewriter *rw, const ast_arg *a, lang_dim dim) {
    if (a->kind != ARG_NUMBER) {
        fail(rw, NPSOFF_ERR_INVALID);
        return;
    }
    if (!dim_changes(rw, dim)) return;
    size_t off = offset_of(rw, a->line, a->col, a->len);
    if (off == SIZE_MAX || a->len == 0 || a->len > 255) {
        fail(rw, NPSOFF_ERR_LIMIT);
        return;
    }
    /* The compiler's own conversion (units.h): the number written is one that compiles to the
     * double the original compiles to, bit for bit (into SI always; see conv_rewrite_value). */
    double old = a->v.num;
    bool exact;
    double v = conv_rewrite_value(old, rw->from_units.dim[dim], rw->to_units.dim[dim], &exact);
    if (v == old && signbit(v) == signbit(old)) return; /* zero, mostly: keep "0.00" */
    if (!isfinite(v)) {
        npsoff_diags_add(rw->sink, NPSOFF_SEV_ERROR, NPSOFF_RULE_NON_FINITE, rw->path, ast_arg_span(a),
                         "%g in the target units is too large for a double", old);
        fail(rw, NPSOFF_ERR_LIMIT);
        return;
    }
    /* A signed number may follow a word with no space ("center+1.5" is 'center' and '+1.5'):
     * the new spelling, which may lose the sign or gain a '-', would join the word, so it
     * keeps a space before it. */
    char buf[33];
    char c = off > 0 ? rw->text[off - 1] : ' ';
    bool joins = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
                 c == '.' || c == '-' || c == '+';
    if (joins) buf[0] = ' ';
    size_t n = npsoff_format_number(v, buf + joins) + joins;
    add_edit(rw, off, a->len, keep(rw, buf, n), n);
}

/* The numbers of one statement, by the slots of its field. */
static void rewrite_statement(rewriter *rw, lang_kw ctx, const ast_node *n) {
    const lang_field *f = lang_field_find(ctx, n->kw);
    if (!f) return;
    if (!n->ok) {
        fail(rw, NPSOFF_ERR_INVALID);
        return;
    }
    uint32_t i = 0;
    for (uint8_t si = 0; si < f->nslots && i < n->nargs; si++) {
        const lang_slot *s = &f->slots[si];
        switch (s->kind) {
        case SLOT_NUMBER: convert(rw, &n->args[i++], s->dim); break;
        case SLOT_POLY:
        case SLOT_LINE:
        case SLOT_VERTS: {
            /* A polygon's normal is a direction (dimensionless); counts are counts; then x y z. */
            i += s->kind == SLOT_POLY ? 3u : 0u;
            if (i >= n->nargs) return;
            uint64_t count = (uint64_t)n->args[i++].v.num;
            for (uint64_t k = 0; k < count * 3 && i < n->nargs; k++)
                convert(rw, &n->args[i++], s->dim);
            break;
        }
        case SLOT_FACES: i = n->nargs; break; /* sizes and indices: whole numbers, untouched */
        default: i++; break;                  /* counts, names, units, words, strings */
        }
    }
}

static lang_base unit_base(lang_kw kw) {
    const lang_field *f = lang_field_find(KW_DEFUNITS, kw);
    return f && f->nslots >= 1 && f->slots[0].kind == SLOT_UNIT ? f->slots[0].base : BASE_COUNT;
}

static lang_kw unit_field(lang_base b) {
    size_t count;
    const lang_field *all = lang_fields(&count);
    for (size_t i = 0; i < count; i++)
        if (all[i].ctx == KW_DEFUNITS && all[i].nslots >= 1 && all[i].slots[0].base == b) return all[i].kw;
    return KW_NONE;
}

/* The base quantities in the order fields.def lists defunits's fields (dimension, force, mass,
 * angle, time): the order new fields are written in. */
static size_t unit_order(lang_base order[BASE_COUNT]) {
    size_t count, n = 0;
    const lang_field *all = lang_fields(&count);
    for (size_t i = 0; i < count && n < BASE_COUNT; i++)
        if (all[i].ctx == KW_DEFUNITS && all[i].nslots >= 1 && all[i].slots[0].kind == SLOT_UNIT)
            order[n++] = all[i].slots[0].base;
    return n;
}

/* The word a file means when defunits leaves a quantity out (fields.def's default). */
static const char *default_word(lang_base b) {
    const lang_field *f = lang_field_find(KW_DEFUNITS, unit_field(b));
    return f ? f->default_text : "";
}

/* Whether only blanks precede offset off on its line; *start is then where the line begins. */
static bool line_indent(const rewriter *rw, size_t off, size_t *start) {
    size_t s = off;
    while (s > rw->bom && rw->text[s - 1] != '\n') {
        char ch = rw->text[s - 1];
        if (ch != ' ' && ch != '\t') return false;
        s--;
    }
    *start = s;
    return true;
}

/* Unit words of the (only) defunits block become the target's; quantities it leaves out get
 * a field when the target is not their default. */
static void rewrite_defunits(rewriter *rw, const ast_node *b) {
    bool present[BASE_COUNT] = {false};
    const ast_node *last = NULL;
    for (const ast_node *f = b->fields; f; f = f->next) {
        lang_base base = unit_base(f->kw);
        if (base == BASE_COUNT || !f->ok || f->nargs < 1) continue;
        present[base] = true;
        last = f;
        const char *want = rw->word[base];
        const ast_arg *a = &f->args[0];
        if (!want || strcmp(a->v.text, want) == 0) continue;
        size_t off = offset_of(rw, a->line, a->col, a->len);
        if (off == SIZE_MAX) {
            fail(rw, NPSOFF_ERR_LIMIT);
            return;
        }
        add_edit(rw, off, a->len, want, strlen(want));
    }
    if (!b->closed) {
        fail(rw, NPSOFF_ERR_INVALID);
        return;
    }
    size_t end = offset_of(rw, b->end_span.line, b->end_span.col, 6);
    if (end == SIZE_MAX) {
        fail(rw, NPSOFF_ERR_LIMIT);
        return;
    }
    /* Where to put new fields: on lines of their own before 'defend' when it starts its line,
     * indented like the last field; otherwise inline, just before it. */
    size_t dstart = 0, fstart = 0;
    bool own_line = line_indent(rw, end, &dstart);
    const char *indent = "    ";
    size_t indent_len = 4;
    if (last) {
        size_t koff = offset_of(rw, last->kw_span.line, last->kw_span.col, 1);
        if (koff != SIZE_MAX && line_indent(rw, koff, &fstart)) {
            indent = rw->text + fstart;
            indent_len = koff - fstart;
        }
    }
    lang_base order[BASE_COUNT];
    size_t norder = unit_order(order);
    for (size_t i = 0; i < norder; i++) {
        lang_base base = order[i];
        const char *want = rw->word[base];
        if (present[base] || !want || rw->to[base] == rw->defaults[base]) continue;
        const char *kw = lang_kw_spelling(unit_field(base));
        char line[160];
        int k = own_line
                    ? snprintf(line, sizeof line, "%.*s%s %s%s", (int)indent_len, indent, kw, want, rw->eol)
                    : snprintf(line, sizeof line, "%s %s ", kw, want);
        if (k < 0 || (size_t)k >= sizeof line) {
            fail(rw, NPSOFF_ERR_LIMIT);
            return;
        }
        add_edit(rw, own_line ? dstart : end, 0, keep(rw, line, (size_t)k), (size_t)k);
    }
}

static bool is_blank(char ch) {
    return ch == ' ' || ch == '\t' || ch == '\r' || ch == '\n' || ch == '\f' || ch == '\v';
}

/* Where a new defunits block goes: after the file's leading comment (and the rest of its line)
 * when it opens with one, else at the very start.  *comment says which. */
static size_t block_position(const rewriter *rw, bool *comment) {
    size_t p = rw->bom;
    *comment = false;
    while (p < rw->len && is_blank(rw->text[p]))
        p++;
    if (p + 1 >= rw->len || rw->text[p] != '/' || rw->text[p + 1] != '*') return rw->bom;
    /* The comment ends where the scanner ends it: a slash and a star inside are a nested
     * opener, one token to the scanner (which warns about it), so that star never starts the
     * closing star and slash: "src/ * /x" written without its spaces closes nothing. */
    size_t q = p + 2;
    while (q + 1 < rw->len && !(rw->text[q] == '*' && rw->text[q + 1] == '/'))
        q += rw->text[q] == '/' && rw->text[q + 1] == '*' ? 2 : 1;
    if (q + 1 >= rw->len) return rw->bom; /* unterminated: the file was refused already */
    q += 2;
    while (q < rw->len && (rw->text[q] == ' ' || rw->text[q] == '\t' || rw->text[q] == '\r'))
        q++;
    if (q < rw->len && rw->text[q] == '\n') q++;
    *comment = true;
    return q;
}

/* A file without defunits gets one, spelling out all five units, when the target is not the
 * defaults it was read in. */
static void insert_defunits(rewriter *rw) {
    bool differs = false;
    for (int b = 0; b < BASE_COUNT; b++)
        differs |= rw->to[b] != rw->defaults[b];
    if (!differs) return;
    bool comment;
    size_t at = block_position(rw, &comment);
    char block[512];
    size_t n = 0;
    int k;
#define PUT(...)                                                                                             \
    do {                                                                                                     \
        k = snprintf(block + n, sizeof block - n, __VA_ARGS__);                                              \
        if (k < 0 || (size_t)k >= sizeof block - n) {                                                        \
            fail(rw, NPSOFF_ERR_LIMIT);                                                                      \
            return;                                                                                          \
        }                                                                                                    \
        n += (size_t)k;                                                                                      \
    } while (0)
    if (comment && at > 0 && rw->text[at - 1] != '\n') PUT("%s", rw->eol); /* the comment's line goes on */
    if (comment) PUT("%s", rw->eol);
    PUT("defunits%s", rw->eol);
    lang_base order[BASE_COUNT];
    size_t norder = unit_order(order);
    for (size_t i = 0; i < norder; i++)
        PUT("    %s %s%s", lang_kw_spelling(unit_field(order[i])),
            rw->word[order[i]] ? rw->word[order[i]] : default_word(order[i]), rw->eol);
    PUT("defend%s", rw->eol);
    if (at < rw->len && rw->text[at] != '\n' && rw->text[at] != '\r') PUT("%s", rw->eol);
#undef PUT
    add_edit(rw, at, 0, keep(rw, block, n), n);
}

static int edit_order(const void *pa, const void *pb) {
    const edit *a = pa, *b = pb;
    if (a->off != b->off) return a->off < b->off ? -1 : 1;
    return a->seq < b->seq ? -1 : a->seq > b->seq;
}

/* The text with every edit applied. */
static npsoff_status apply_edits(rewriter *rw, char **out, size_t *out_len) {
    if (rw->nedits > 1) qsort(rw->edits, rw->nedits, sizeof *rw->edits, edit_order);
    size_t size = rw->len, prev_end = 0;
    for (size_t i = 0; i < rw->nedits; i++) {
        const edit *e = &rw->edits[i];
        /* Edits never overlap: each is one token, or an insertion between tokens. */
        if (e->off < prev_end || e->off > rw->len || e->len > rw->len - e->off) return NPSOFF_ERR_LIMIT;
        prev_end = e->off + e->len;
        size -= e->len;
        if (e->rep_len > SIZE_MAX - 1 - size) return NPSOFF_ERR_LIMIT;
        size += e->rep_len;
    }
    char *buf = common_malloc(size + 1);
    if (!buf) return NPSOFF_ERR_NOMEM;
    size_t o = 0, from = 0;
    for (size_t i = 0; i < rw->nedits; i++) {
        const edit *e = &rw->edits[i];
        memcpy(buf + o, rw->text + from, e->off - from);
        o += e->off - from;
        memcpy(buf + o, e->rep, e->rep_len);
        o += e->rep_len;
        from = e->off + e->len;
    }
    memcpy(buf + o, rw->text + from, rw->len - from);
    o += rw->len - from;
    buf[o] = '\0';
    *out = buf;
    *out_len = o;
    return NPSOFF_OK;
}

/* The first defunits block, reporting any other as check_names does; NULL when none. */
static const ast_node *the_defunits(rewriter *rw) {
    const ast_node *first = NULL;
    for (const ast_node *n = rw->ast.items; n; n = n->next) {
        if (n->kind != NODE_BLOCK || n->kw != KW_DEFUNITS) continue;
        if (!first) {
            first = n;
            continue;
        }
        npsoff_diags_add(rw->sink, NPSOFF_SEV_ERROR, NPSOFF_RULE_DUPLICATE_DEFINITION, rw->path, n->kw_span,
                         "a second 'defunits' block");
        npsoff_diags_note(rw->sink, rw->path, first->kw_span, "the first 'defunits' is here");
        fail(rw, NPSOFF_ERR_INVALID);
    }
    return first;
}

/* Every unit word of defunits resolves, whatever the sink kept (a caller may have disabled
 * the units rules; a file we cannot read the units of is never rewritten). */
static bool units_resolve_all(const ast_node *units) {
    for (const ast_node *f = units ? units->fields : NULL; f; f = f->next) {
        lang_base base = unit_base(f->kw);
        units_result r;
        if (base == BASE_COUNT) continue;
        if (!f->ok || f->nargs < 1 || f->args[0].kind != ARG_NAME) return false;
        if (units_resolve(f->args[0].v.text, base, &r) != UNITS_OK) return false;
    }
    return true;
}

npsoff_status npsoff_normalise_buffer(const char *path, const char *text, size_t len,
                                      const npsoff_normalise_target *to, npsoff_diags *sink, char **out,
                                      size_t *out_len) {
    if (!out || !out_len || !sink || !to || (!text && len)) return NPSOFF_ERR_ARGUMENT;
    *out = NULL;
    *out_len = 0;
    char why[256];
    for (int b = 0; b < BASE_COUNT; b++)
        if (to->unit[b] && !npsoff_normalise_unit_ok((npsoff_quantity)b, to->unit[b], why, sizeof why))
            return NPSOFF_ERR_ARGUMENT;

    rewriter rw;
    memset(&rw, 0, sizeof rw);
    rw.text = text ? text : "";
    rw.len = len;
    rw.path = path ? path : "<buffer>";
    rw.sink = sink;
    rw.bom = len >= 3 && memcmp(rw.text, "\xEF\xBB\xBF", 3) == 0 ? 3 : 0;
    const char *nl = memchr(rw.text, '\n', len);
    rw.eol = nl && nl > rw.text && nl[-1] == '\r' ? "\r\n" : "\n";
    ast_file_init(&rw.ast, rw.path);

    uint32_t errors = npsoff_diags_errors(sink);
    rw.st = grammar_parse_buffer(rw.text, len, &rw.ast, sink, NULL);
    const ast_node *units = NULL;
    if (rw.st == NPSOFF_OK && !rw.ast.foreign) {
        grammar_check_shapes(&rw.ast, sink);
        static const npsoff_lint_options options;
        check_ctx c;
        memset(&c, 0, sizeof c);
        c.file = &rw.ast;
        c.sink = sink;
        c.options = &options;
        file_units u;
        resolve_units(&c, &u);
        if (c.nomem) fail(&rw, NPSOFF_ERR_NOMEM);
        memcpy(rw.from, u.base_to_si, sizeof rw.from);
        units = the_defunits(&rw);
    }
    if (rw.st == NPSOFF_OK && !npsoff_diags_ok(sink)) fail(&rw, NPSOFF_ERR_NOMEM);
    if (rw.st == NPSOFF_OK &&
        (rw.ast.foreign || npsoff_diags_errors(sink) != errors || !units_resolve_all(units)))
        fail(&rw, NPSOFF_ERR_INVALID);

    if (rw.st == NPSOFF_OK) {
        conv_defaults(rw.defaults);
        for (int b = 0; b < BASE_COUNT; b++) {
            units_result r;
            rw.word[b] = to->unit[b];
            rw.to[b] = rw.from[b];
            if (to->unit[b] && units_resolve(to->unit[b], (lang_base)b, &r) == UNITS_OK) rw.to[b] = r.to_si;
        }
        conv_table_init(&rw.from_units, rw.from);
        conv_table_init(&rw.to_units, rw.to);
        if (!build_lines(&rw)) fail(&rw, NPSOFF_ERR_NOMEM);
    }
    for (const ast_node *n = rw.st == NPSOFF_OK ? rw.ast.items : NULL; n && rw.st == NPSOFF_OK; n = n->next) {
        if (n->kind == NODE_STMT) {
            rewrite_statement(&rw, KW_TOP, n);
            continue;
        }
        for (const ast_node *f = n->fields; f && rw.st == NPSOFF_OK; f = f->next)
            rewrite_statement(&rw, n->kw, f);
        if (n == units) rewrite_defunits(&rw, n);
    }
    if (rw.st == NPSOFF_OK && !units) insert_defunits(&rw);
    if (rw.st == NPSOFF_OK) rw.st = apply_edits(&rw, out, out_len);

    npsoff_status st = rw.st;
    common_free(rw.edits);
    common_free(rw.line_start);
    ast_file_release(&rw.ast);
    return st;
}

void npsoff_normalise_free(char *out) { common_free(out); }
