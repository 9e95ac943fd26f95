/* parse.c - drives the scanner and parser over a stream or a buffer: input, sniffing, AST
 * construction and the wording of syntax errors.  The only file that sees the scanner type. */
#include "grammar.h"

#include <errno.h>
#include <stdarg.h>
#include <sys/types.h>
#include <unistd.h>
#include <stdlib.h>
#include <string.h>

#include "../common/alloc.h"
#include "../common/report.h"
#include "grammar.h"
#include "parse_internal.h"
#include "parser.h"
#define YYSTYPE GR_STYPE
#define YYLTYPE GR_LTYPE
#include "lexer.h"

/* ---- AST basics ---- */

void ast_file_init(ast_file *f, const char *path) {
    memset(f, 0, sizeof *f);
    f->path = path ? path : "";
    arena_init(&f->mem);
}

void ast_file_release(ast_file *f) {
    arena_release(&f->mem);
    f->items = NULL;
    f->nitems = 0;
}

npsoff_span ast_arg_span(const ast_arg *a) {
    npsoff_span s;
    s.line = s.end_line = a->line;
    s.col = a->col;
    uint64_t end = (uint64_t)a->col + (a->len ? a->len - 1 : 0);
    s.end_col = end > UINT32_MAX ? UINT32_MAX : (uint32_t)end;
    return s;
}

const ast_node *ast_block_field(const ast_node *block, lang_kw kw) {
    const ast_node *found = NULL;
    for (const ast_node *f = block->fields; f; f = f->next)
        if (f->kw == kw) found = f;
    return found;
}

const ast_arg *ast_block_name(const ast_node *block) {
    if (block->nargs >= 1 && block->args[0].kind == ARG_NAME) return &block->args[0];
    return NULL;
}

/* ---- diagnostics ---- */

npsoff_span gr_span(gr_loc loc) {
    npsoff_span s = {loc.first_line, loc.first_column, loc.last_line, loc.last_column};
    return s;
}

void gr_error_at(parse_ctx *ctx, npsoff_rule rule, gr_loc loc, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    common_vreport(ctx->sink, NPSOFF_SEV_ERROR, rule, ctx->path, gr_span(loc), fmt, ap);
    va_end(ap);
}

void gr_warning_at(parse_ctx *ctx, npsoff_rule rule, gr_loc loc, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    common_vreport(ctx->sink, NPSOFF_SEV_WARNING, rule, ctx->path, gr_span(loc), fmt, ap);
    va_end(ap);
}

/* ---- input ---- */

/* Up to max bytes from the descriptor at fd_pos, short only at fd_end, the file's end or an
 * error (which is noted). */
static size_t read_fd(parse_ctx *ctx, unsigned char *buf, size_t max) {
    size_t n = 0;
    while (n < max && ctx->fd_pos < ctx->fd_end) {
        uint64_t left = ctx->fd_end - ctx->fd_pos;
        size_t want = max - n < left ? max - n : (size_t)left;
        ssize_t got = pread(ctx->fd, buf + n, want, (off_t)ctx->fd_pos);
        if (got < 0 && errno == EINTR) continue;
        if (got < 0) ctx->io_error = true;
        if (got <= 0) {
            ctx->fd_end = ctx->fd_pos; /* the file is shorter than it was: it ends here */
            break;
        }
        n += (size_t)got;
        ctx->fd_pos += (uint64_t)got;
    }
    return n;
}

/* The powers of ten that are exact doubles. */
static const double pow10_table[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                     1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

/* ---- the unread input ---- */

/* A FILE or a descriptor is read a window at a time; a buffer is its own window. */
enum { WINDOW = 1 << 18, FAST_MAX_LINES = 4096 };

/* Reads more into the window, keeping its unread bytes. */
static void window_fill(parse_ctx *ctx) {
    if (ctx->input_end) return;
    if (!ctx->win) {
        ctx->win = common_malloc(WINDOW);
        if (!ctx->win) {
            ctx->nomem = true;
            ctx->input_end = true;
            return;
        }
        ctx->win_cap = WINDOW;
    }
    if (ctx->win_pos > 0) {
        memmove(ctx->win, ctx->win + ctx->win_pos, ctx->win_len - ctx->win_pos);
        ctx->win_len -= ctx->win_pos;
        ctx->win_pos = 0;
    }
    size_t want = ctx->win_cap - ctx->win_len, n = 0;
    if (want == 0) return;
    if (ctx->fp) {
        n = fread(ctx->win + ctx->win_len, 1, want, ctx->fp);
        if (n < want && ferror(ctx->fp)) ctx->io_error = true;
    } else if (ctx->use_fd) {
        n = read_fd(ctx, ctx->win + ctx->win_len, want);
    }
    if (n < want) ctx->input_end = true;
    ctx->win_len += n;
}

/* The bytes not yet given to the scanner (at least one unless the input has ended). */
static const unsigned char *unread(parse_ctx *ctx, size_t *n) {
    if (ctx->mem) {
        *n = ctx->mem_len - ctx->mem_pos;
        return ctx->mem + ctx->mem_pos;
    }
    if (ctx->win_pos == ctx->win_len) window_fill(ctx);
    *n = ctx->win_len - ctx->win_pos;
    return ctx->win ? ctx->win + ctx->win_pos : (const unsigned char *)"";
}

/* Whether the unread bytes are all the input (of this part) there is. */
static bool unread_is_all(const parse_ctx *ctx) { return ctx->mem || ctx->input_end; }

static void consume(parse_ctx *ctx, size_t n) {
    if (ctx->mem)
        ctx->mem_pos += n;
    else
        ctx->win_pos += n;
    ctx->bytes += n;
}

/* ---- the fast path ----
 *
 * Most of a large file is lines such as "defpoly 0 0 1 3 0 0 0 1 0 0 0 1 0": a geometry
 * keyword and plain numbers.  At the start of a line, with the scanner in its initial state,
 * gr_read reads as many such lines as follow itself, checked as the scanner would check them,
 * and hides them from the scanner; the parser gets them as one FAST_RUN token, which it takes
 * where it would take the first line's keyword, so the statement before the run is complete
 * first, and gr_fast_run makes each line's statement exactly as gr_top_statement would.  A line
 * with anything else (a name, a comment, a comma, a malformed, huge or tiny number, a long
 * token) ends the run and goes to the scanner, and so does the run's last line unless a
 * keyword or the end follows it (a statement's arguments may go on over the next lines).  The
 * tokens of a run are those the scanner would make, with the same positions: the output is the
 * same bytes with or without the fast path (tests/unit/test_parts.c, test_frontend.c). */

static bool blank(unsigned char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }
static bool digit(unsigned char c) { return c >= '0' && c <= '9'; }
static bool letter(unsigned char c) { return ((c | 0x20) >= 'a' && (c | 0x20) <= 'z') || c == '_'; }
/* The bytes of a number token after its first (lexer.l's NUMBER). */
static bool number_char(unsigned char c) { return digit(c) || letter(c) || c == '.' || c == '+' || c == '-'; }

/* Reads one line (len bytes, without its newline) as a fast line; false when it is not one. */
static bool fast_line_parse(parse_ctx *ctx, const unsigned char *s, size_t len, uint32_t rel) {
    lang_kw kw;
    if (len < 8 || !blank(s[7])) return false;
    if (memcmp(s, "defpoly", 7) == 0)
        kw = KW_DEFPOLY;
    else if (memcmp(s, "defline", 7) == 0)
        kw = KW_DEFLINE;
    else
        return false;
    if (len >= UINT32_MAX) return false;
    size_t first = ctx->nfast_args, i = 8;
    /* Room for every number the line can hold (each is a byte and a blank at least). */
    if (common_grow((void **)&ctx->fast_args, &ctx->fast_args_cap, ctx->nfast_args + len / 2 + 1,
                    sizeof *ctx->fast_args) != 0) {
        ctx->nomem = true;
        return false;
    }
    for (;;) {
        while (i < len && blank(s[i]))
            i++;
        if (i == len) break;
        size_t start = i;
        unsigned char c = s[i];
        bool sign = c == '-' || c == '+';
        if (!(digit(c) || c == '.' || (sign && i + 1 < len && (digit(s[i + 1]) || s[i + 1] == '.'))))
            goto fail;
        ast_arg *a = &ctx->fast_args[ctx->nfast_args];
        memset(a, 0, sizeof *a);
        a->kind = ARG_NUMBER;
        a->col = (uint32_t)start + 1;
        /* The usual number, digits with a decimal point, read as it is scanned: what gr_number
         * computes for it (its mantissa and power of ten are exact, so one division rounds). */
        if (sign) i++;
        uint64_t mant = 0;
        size_t int_start = i;
        for (; i < len && digit(s[i]); i++)
            mant = mant * 10 + (uint64_t)(s[i] - '0');
        size_t ndigits = i - int_start, nfrac = 0;
        bool dot = i < len && s[i] == '.';
        if (dot) {
            size_t frac_start = ++i;
            for (; i < len && digit(s[i]); i++)
                mant = mant * 10 + (uint64_t)(s[i] - '0');
            nfrac = i - frac_start;
            ndigits += nfrac;
        }
        if (ndigits > 0 && ndigits <= 15 && (i == len || blank(s[i]))) {
            double v = nfrac ? (double)mant / pow10_table[nfrac] : (double)mant;
            a->v.num = c == '-' ? -v : v;
            a->is_integer = !dot;
        } else {
            /* Anything else the scanner would take for one number: as gr_number reads it. */
            while (i < len && number_char(s[i]))
                i++;
            if (i < len && !blank(s[i])) goto fail;
            size_t n = i - start;
            double v;
            bool integer;
            if (n >= LEX_MAX_TOKEN || !gr_number((const char *)s + start, n, &v, &integer)) goto fail;
            if (v - v != 0 || (v == 0 && gr_number_nonzero((const char *)s + start, n))) goto fail;
            a->v.num = v;
            a->is_integer = integer;
        }
        a->len = (uint32_t)(i - start);
        ctx->nfast_args++;
    }
    if (common_grow((void **)&ctx->fast_lines, &ctx->fast_lines_cap, ctx->nfast_lines + 1,
                    sizeof *ctx->fast_lines) != 0) {
        ctx->nomem = true;
        goto fail;
    }
    fast_line *l = &ctx->fast_lines[ctx->nfast_lines++];
    l->kw = kw;
    l->line = rel;
    l->first = first;
    l->nargs = ctx->nfast_args - first;
    return true;
fail:
    ctx->nfast_args = first;
    return false;
}

/* Whether the token at p[pos] is a keyword (or the input ends there): a statement before it
 * is complete. */
static bool keyword_follows(const parse_ctx *ctx, const unsigned char *p, size_t avail, size_t pos) {
    if (pos == avail) return unread_is_all(ctx);
    if (!letter(p[pos])) return false;
    size_t i = pos + 1;
    while (i < avail && i - pos < LEX_MAX_TOKEN &&
           (letter(p[i]) || digit(p[i]) || p[i] == '.' || p[i] == '-'))
        i++;
    if ((i == avail && !unread_is_all(ctx)) || i - pos >= LEX_MAX_TOKEN) return false;
    return lang_keyword((const char *)p + pos, i - pos) != KW_NONE;
}

/* At a line's start in the scanner's initial state: reads the fast lines that follow. */
static void try_fast(parse_ctx *ctx) {
    if (!ctx->mem && !ctx->input_end && ctx->win_len - ctx->win_pos < WINDOW / 2) window_fill(ctx);
    size_t avail;
    const unsigned char *p = unread(ctx, &avail);
    size_t pos = 0, last = 0;
    ctx->nfast_lines = ctx->nfast_args = 0;
    while (ctx->nfast_lines < FAST_MAX_LINES && pos < avail) {
        const unsigned char *nl = memchr(p + pos, '\n', avail - pos);
        if (!nl) break;
        size_t len = (size_t)(nl - (p + pos));
        if (!fast_line_parse(ctx, p + pos, len, (uint32_t)ctx->nfast_lines)) break;
        last = pos;
        pos += len + 1;
    }
    if (ctx->nfast_lines && !keyword_follows(ctx, p, avail, pos)) {
        ctx->nfast_lines--;
        ctx->nfast_args = ctx->fast_lines[ctx->nfast_lines].first;
        pos = last;
    }
    if (!ctx->nfast_lines) return;
    consume(ctx, pos);
    /* The scanner's lines go on after the run (its newline before it may not be counted yet:
     * the run's own line numbers come from the token after it, gr_lex). */
    uint64_t line = (uint64_t)ctx->line + ctx->nfast_lines;
    ctx->line = line > UINT32_MAX ? UINT32_MAX : (uint32_t)line;
    ctx->fast_pending = true;
}

/* How much of the unread bytes to give the scanner now: after a run, only the line after it
 * (its keyword ends the run's last statement); otherwise up to the next line that may start
 * a run, so that the scanner asks again there. */
static size_t delivery(const parse_ctx *ctx, const unsigned char *p, size_t take) {
    const unsigned char *nl = memchr(p, '\n', take);
    if (ctx->fast_pending) return nl ? (size_t)(nl - p) + 1 : take;
    while (nl) {
        size_t at = (size_t)(nl - p) + 1;
        if (at >= take) return take;
        if (p[at] == 'd' && take - at >= 8 &&
            (memcmp(p + at, "defpoly", 7) == 0 || memcmp(p + at, "defline", 7) == 0))
            return at;
        nl = memchr(p + at, '\n', take - at);
    }
    return take;
}

static bool fast_path_on = true;

void grammar_set_fast_path(bool on) { fast_path_on = on; }

size_t gr_read(parse_ctx *ctx, char *buf, size_t max, bool initial) {
    size_t n = 0;
    if (fast_path_on && initial && ctx->at_line_start && !ctx->fast_pending) try_fast(ctx);
    size_t avail;
    const unsigned char *p = unread(ctx, &avail);
    if (avail == 0) return 0;
    n = delivery(ctx, p, avail < max ? avail : max);
    memcpy(buf, p, n);
    consume(ctx, n);
    ctx->at_line_start = buf[n - 1] == '\n';
    return n;
}

/* A fast line's statement, as gr_top_statement makes one (no argument is a name, so none
 * starts a misspelt block). */
static void fast_statement(parse_ctx *ctx, lang_kw kw, gr_loc kwloc, ast_arg *args, size_t n);

void gr_fast_run(parse_ctx *ctx) {
    for (size_t i = 0; i < ctx->nfast_lines; i++) {
        const fast_line *l = &ctx->fast_lines[i];
        uint64_t at = (uint64_t)ctx->fast_base + l->line;
        uint32_t line = at > UINT32_MAX ? UINT32_MAX : (uint32_t)at;
        /* No arguments yet, no array: a null pointer takes no offset, even 0. */
        ast_arg *a = l->nargs ? ctx->fast_args + l->first : NULL;
        for (size_t k = 0; k < l->nargs; k++)
            a[k].line = line;
        gr_loc kwloc = {line, 1, line, 7};
        fast_statement(ctx, l->kw, kwloc, a, l->nargs);
    }
    ctx->nfast_lines = ctx->nfast_args = 0;
    ctx->fast_pending = false;
}

/* Makes the first bytes ready for sniffing (*head, *nhead: up to LEX_PREFIX of them): a buffer
 * is read in place, a FILE or a descriptor into the window, which the scanner reads on from.
 * A UTF-8 byte order mark is not part of the text: it is skipped. */
static void start_input(parse_ctx *ctx, const unsigned char **head, size_t *nhead) {
    const unsigned char *p;
    size_t n;
    if (ctx->mem) {
        p = ctx->mem;
        n = ctx->mem_len;
    } else {
        window_fill(ctx);
        p = ctx->win ? ctx->win : (const unsigned char *)"";
        n = ctx->win_len;
    }
    *head = p;
    *nhead = n < LEX_PREFIX ? n : LEX_PREFIX;
    if (!ctx->continuation && n >= 3 && memcmp(p, "\xEF\xBB\xBF", 3) == 0) consume(ctx, 3);
}

/* ---- numbers ---- */

/* Parses a C decimal number.  Most numbers in object files have few digits and a small
 * exponent; for those, mantissa and power of ten are both exact doubles and one IEEE
 * multiplication or division rounds correctly (Clinger's fast path), which is several times
 * faster than strtod.  Everything else goes to strtod. */
bool gr_number(const char *s, size_t len, double *out, bool *is_integer) {
    if (len == 0 || len > LEX_MAX_TOKEN) return false;
    const double *pow10 = pow10_table;
    size_t i = 0;
    bool neg = false;
    if (i < len && (s[i] == '+' || s[i] == '-')) neg = s[i++] == '-';
    uint64_t mant = 0;
    int digits = 0, frac_digits = 0;
    size_t int_digits = 0, fdigits = 0;
    while (i < len && s[i] >= '0' && s[i] <= '9') {
        if (mant != 0 || s[i] != '0') {
            if (digits < 19) mant = mant * 10 + (uint64_t)(s[i] - '0');
            digits++;
        }
        int_digits++;
        i++;
    }
    bool dot = false;
    if (i < len && s[i] == '.') {
        dot = true;
        i++;
        while (i < len && s[i] >= '0' && s[i] <= '9') {
            if (mant != 0 || s[i] != '0') {
                if (digits < 19) mant = mant * 10 + (uint64_t)(s[i] - '0');
                digits++;
            }
            if (digits <= 19) frac_digits++;
            fdigits++;
            i++;
        }
    }
    if (int_digits + fdigits == 0) return false;
    long exp10 = 0;
    bool has_exp = false;
    if (i < len && (s[i] == 'e' || s[i] == 'E')) {
        has_exp = true;
        i++;
        bool eneg = false;
        if (i < len && (s[i] == '+' || s[i] == '-')) eneg = s[i++] == '-';
        size_t estart = i;
        while (i < len && s[i] >= '0' && s[i] <= '9') {
            if (exp10 < 100000) exp10 = exp10 * 10 + (s[i] - '0');
            i++;
        }
        if (i == estart) return false;
        if (eneg) exp10 = -exp10;
    }
    if (i != len) return false;
    *is_integer = !dot && !has_exp;
    long e = exp10 - frac_digits;
    if (digits <= 15 && e >= -22 && e <= 22) {
        double v = (double)mant;
        v = e < 0 ? v / pow10[-e] : v * pow10[e];
        *out = neg ? -v : v;
        return true;
    }
    char buf[LEX_MAX_TOKEN + 1];
    memcpy(buf, s, len);
    buf[len] = '\0';
    errno = 0;
    *out = strtod(buf, NULL);
    return true;
}

bool gr_number_nonzero(const char *s, size_t len) {
    for (size_t i = 0; i < len && s[i] != 'e' && s[i] != 'E'; i++)
        if (s[i] >= '1' && s[i] <= '9') return true;
    return false;
}

/* ---- argument vectors and nodes ---- */

void gr_argvec_take(parse_ctx *ctx, argvec *out) {
    *out = ctx->spare;
    out->n = 0;
    memset(&ctx->spare, 0, sizeof ctx->spare);
}

void gr_argvec_push(parse_ctx *ctx, argvec *v, const ast_arg *a) {
    if (common_grow((void **)&v->v, &v->cap, v->n + 1, sizeof *v->v) != 0) {
        ctx->nomem = true;
        return;
    }
    v->v[v->n++] = *a;
}

void gr_argvec_give_back(parse_ctx *ctx, argvec *v) {
    if (!ctx->spare.v) {
        ctx->spare = *v;
        ctx->spare.n = 0;
    } else if (ctx->spare.cap < v->cap) {
        common_free(ctx->spare.v);
        ctx->spare = *v;
        ctx->spare.n = 0;
    } else {
        common_free(v->v);
    }
    memset(v, 0, sizeof *v);
}

/* Fills a node's header from its keyword and arguments (which it does not copy). */
static void node_init(ast_node *n, ast_nodekind kind, lang_kw kw, gr_loc kwloc, ast_arg *args, size_t nargs) {
    memset(n, 0, sizeof *n);
    n->kind = kind;
    n->kw = kw;
    n->kw_span = gr_span(kwloc);
    n->span = gr_span(kwloc);
    if (nargs) {
        npsoff_span ls = ast_arg_span(&args[nargs - 1]);
        n->span.end_line = ls.end_line;
        n->span.end_col = ls.end_col;
    }
    n->args = args;
    n->nargs = (uint32_t)(nargs > UINT32_MAX ? UINT32_MAX : nargs);
}

static bool looks_like_block(const char *word);

/* Whether the arguments of a statement end with an unknown word that starts a misspelt block
 * ('setmaterial m1' then 'defcylindre pipe'): a word past what the statement takes, which
 * shape.c reports as an unknown keyword. */
static bool ends_in_unknown_block(lang_kw kw, const argvec *args) {
    const lang_field *f = lang_field_find(KW_TOP, kw);
    if (!f) return false;
    size_t first_extra = f->nslots;
    if (f->variadic) /* the lists are numbers: a name after them is extra */
        for (first_extra = 0; first_extra < args->n; first_extra++)
            if (args->v[first_extra].kind == ARG_NAME) break;
    for (size_t i = first_extra; i < args->n; i++)
        if (args->v[i].kind == ARG_NAME && !args->v[i].bad) return looks_like_block(args->v[i].v.text);
    return false;
}

void gr_top_statement(parse_ctx *ctx, lang_kw kw, gr_loc kwloc, argvec *args) {
    ctx->unknown_block = ends_in_unknown_block(kw, args);
    if (ctx->hook && ctx->hook->statement) {
        /* Let the hook look first, straight from the argument vector: a consumed statement
         * never costs AST memory. */
        ast_node tmp;
        node_init(&tmp, NODE_STMT, kw, kwloc, args->v, args->n);
        if (ctx->hook->statement(ctx->hook->user, ctx->ast, &tmp)) {
            ctx->ast->nargs += args->n;
            ctx->ast->nitems++;
            gr_argvec_give_back(ctx, args);
            return;
        }
    }
    gr_loc unused = kwloc;
    gr_append_item(ctx, gr_node(ctx, NODE_STMT, kw, kwloc, unused, args));
}

static void fast_statement(parse_ctx *ctx, lang_kw kw, gr_loc kwloc, ast_arg *args, size_t n) {
    ctx->unknown_block = false;
    if (ctx->hook && ctx->hook->statement) {
        ast_node tmp;
        node_init(&tmp, NODE_STMT, kw, kwloc, args, n);
        if (ctx->hook->statement(ctx->hook->user, ctx->ast, &tmp)) {
            ctx->ast->nargs += n;
            ctx->ast->nitems++;
            return;
        }
    }
    ast_node *node = arena_alloc(&ctx->ast->mem, sizeof *node);
    ast_arg *copy = node && n ? arena_alloc_array(&ctx->ast->mem, n, sizeof *copy) : NULL;
    if (!node || (n && !copy)) {
        ctx->nomem = true;
        return;
    }
    if (n) memcpy(copy, args, n * sizeof *copy);
    node_init(node, NODE_STMT, kw, kwloc, copy, n);
    ctx->ast->nargs += n;
    gr_append_item(ctx, node);
}

ast_node *gr_node(parse_ctx *ctx, ast_nodekind kind, lang_kw kw, gr_loc kwloc, gr_loc loc, argvec *args) {
    ast_node *n = arena_alloc(&ctx->ast->mem, sizeof *n);
    ast_arg *copy = NULL;
    if (n && args->n) copy = arena_alloc_array(&ctx->ast->mem, args->n, sizeof *copy);
    if (!n || (args->n && !copy)) {
        ctx->nomem = true;
        gr_argvec_give_back(ctx, args);
        return NULL;
    }
    (void)loc;
    if (args->n) memcpy(copy, args->v, args->n * sizeof *copy);
    node_init(n, kind, kw, kwloc, copy, args->n);
    ctx->ast->nargs += args->n;
    gr_argvec_give_back(ctx, args);
    return n;
}

void gr_finish_block(parse_ctx *ctx, ast_node *block, ast_node *fields, bool closed, gr_loc end) {
    bool defer = ctx->defer_missing;
    ctx->defer_missing = false;
    if (!block) return;
    block->fields = fields;
    block->closed = closed;
    if (closed) {
        block->end_span = gr_span(end);
        block->span.end_line = end.last_line;
        block->span.end_col = end.last_column;
        return;
    }
    ast_node *last = NULL;
    for (ast_node *f = fields; f; f = f->next)
        last = f;
    if (last) {
        block->span.end_line = last->span.end_line;
        block->span.end_col = last->span.end_col;
    }
    if (defer) {
        ctx->pending = block;
        ctx->pending_tail = last;
        ctx->pending_cause_loc = ctx->last_loc;
        ctx->pending_cause_kw = ctx->last_kw;
        ctx->pending_reattached = false;
    }
}

void gr_append_item(parse_ctx *ctx, ast_node *node) {
    if (!node) return;
    if (node->kind == NODE_BLOCK && ctx->hook && ctx->hook->block)
        ctx->hook->block(ctx->hook->user, ctx->ast, node);
    if (ctx->tail)
        ctx->tail->next = node;
    else
        ctx->ast->items = node;
    ctx->tail = node;
    ctx->ast->nitems++;
}

/* ---- syntax errors ---- */

/* Bison reports only what the grammar cannot: every token sequence has a parse, so this is
 * reached only when the parser itself fails (its stack cannot grow). */
void gr_syntax_error(parse_ctx *ctx, gr_loc loc, const char *bison_message) {
    gr_error_at(ctx, NPSOFF_RULE_SYNTAX_ERROR, loc, "%s", bison_message);
}

static void report_missing_defend(parse_ctx *ctx, lang_kw block, gr_loc opened, gr_loc at, int before_tok,
                                  lang_kw before_kw) {
    if (ctx->split && before_tok == -1) {
        /* The part ends at a split: what the block stands before is the next part's first
         * statement, so this part cannot end here (it is parsed again with the next). */
        ctx->unclean = true;
        return;
    }
    char before[96];
    if (before_tok == TOK_BLOCK_KW || before_tok == TOK_TOP_KW)
        snprintf(before, sizeof before, "'%s'", lang_kw_spelling(before_kw));
    else
        snprintf(before, sizeof before, "the end of the file");
    gr_error_at(ctx, NPSOFF_RULE_MISSING_DEFEND, at, "expected 'defend' to close '%s' (line %u) before %s",
                lang_kw_spelling(block), (unsigned)opened.first_line, before);
    npsoff_diags_note(ctx->sink, ctx->path, gr_span(opened), "'%s' opened here", lang_kw_spelling(block));
}

void gr_block_opens(parse_ctx *ctx, lang_kw kw, gr_loc loc) {
    gr_flush_pending(ctx);
    ctx->unknown_block = false;
    ctx->open_kw = kw;
    ctx->open_loc = loc;
}

void gr_missing_defend(parse_ctx *ctx) {
    if (ctx->split && ctx->last_tok == -1) {
        ctx->unclean = true; /* the block goes on past the split: this part cannot end here */
        return;
    }
    if (ctx->last_tok == TOK_TOP_KW) {
        ctx->defer_missing = true; /* gr_finish_block makes the block pending */
        return;
    }
    report_missing_defend(ctx, ctx->open_kw, ctx->open_loc, ctx->last_loc, ctx->last_tok, ctx->last_kw);
}

/* The pending block's fate is known: it really lacked its 'defend'. */
void gr_flush_pending(parse_ctx *ctx) {
    ast_node *b = ctx->pending;
    if (!b) return;
    ctx->pending = NULL;
    gr_loc opened = {b->kw_span.line, b->kw_span.col, b->kw_span.end_line, b->kw_span.end_col};
    if (!ctx->pending_reattached)
        report_missing_defend(ctx, b->kw, opened, ctx->pending_cause_loc, TOK_TOP_KW, ctx->pending_cause_kw);
    else
        report_missing_defend(ctx, b->kw, opened, ctx->last_loc, ctx->last_tok, ctx->last_kw);
}

static void misplaced_statement(parse_ctx *ctx) {
    gr_error_at(ctx, NPSOFF_RULE_MISPLACED_KEYWORD, ctx->pending_cause_loc, "'%s' cannot stand inside '%s'",
                lang_kw_spelling(ctx->pending_cause_kw), lang_kw_spelling(ctx->pending->kw));
    npsoff_diags_hint(ctx->sink, "statements go between blocks: move it after 'defend'");
    ctx->pending_reattached = true;
}

/* Lists the blocks that take field kw, as "'defphysics'" or "'defmaterial', 'deflight'". */
static void blocks_taking(lang_kw kw, char *buf, size_t n) {
    size_t count, used = 0;
    const lang_field *fields = lang_fields(&count);
    buf[0] = '\0';
    for (size_t i = 0; i < count; i++) {
        if (fields[i].kw != kw || fields[i].ctx == KW_TOP) continue;
        int w = snprintf(buf + used, n - used, "%s'%s'", used ? ", " : "", lang_kw_spelling(fields[i].ctx));
        if (w < 0 || (size_t)w >= n - used) break;
        used += (size_t)w;
    }
}

void gr_stray_field(parse_ctx *ctx, ast_node *field) {
    if (!field) return;
    ast_node *b = ctx->pending;
    if (b && lang_field_find(b->kw, field->kw)) {
        /* The block was not over: the statement before this field was inside it. */
        if (!ctx->pending_reattached) misplaced_statement(ctx);
        if (ctx->pending_tail)
            ctx->pending_tail->next = field;
        else
            b->fields = field;
        ctx->pending_tail = field;
        b->span.end_line = field->span.end_line;
        b->span.end_col = field->span.end_col;
        return;
    }
    gr_flush_pending(ctx);
    if (ctx->unknown_block) return; /* a field of the misspelt block just reported */
    char where[256];
    blocks_taking(field->kw, where, sizeof where);
    npsoff_diags_add(ctx->sink, NPSOFF_SEV_ERROR, NPSOFF_RULE_MISPLACED_KEYWORD, ctx->path, field->kw_span,
                     "'%s' outside a block", lang_kw_spelling(field->kw));
    npsoff_diags_hint(ctx->sink, "'%s' belongs in %s", lang_kw_spelling(field->kw), where);
}

/* The closest block or statement keyword to a misspelled word, or NULL. */
static const char *closest_top_keyword(const char *word) {
    size_t len = strlen(word);
    const char *best = NULL;
    unsigned best_d = len <= 3 ? 1 : len <= 6 ? 2 : 3;
    for (int k = 1; k < KW_COUNT; k++) {
        lang_kwclass c = lang_kw_class((lang_kw)k);
        if (c != KWC_BLOCK && c != KWC_TOP) continue;
        const char *sp = lang_kw_spelling((lang_kw)k);
        unsigned d = lang_edit_distance(word, len, sp, strlen(sp), best_d);
        if (d < best_d || (d == best_d && !best)) {
            if (d <= best_d) {
                best = sp;
                best_d = d;
            }
        }
    }
    return best;
}

/* Whether an unknown word where a keyword must be is most likely a misspelt block keyword:
 * the keyword closest to it opens a block, or it starts as every block keyword does. */
static bool looks_like_block(const char *word) {
    const char *best = closest_top_keyword(word);
    if (best) return lang_kw_class(lang_keyword(best, strlen(best))) == KWC_BLOCK;
    return strncmp(word, "def", 3) == 0;
}

static void describe_arg(const ast_arg *a, char *buf, size_t n) {
    switch ((ast_argkind)a->kind) {
    case ARG_NUMBER: snprintf(buf, n, "number %g", a->v.num); break;
    case ARG_BADNUM: snprintf(buf, n, "malformed number"); break;
    case ARG_NAME: snprintf(buf, n, "'%.60s'", a->v.text); break;
    case ARG_STRING: snprintf(buf, n, "string \"%.60s\"", a->v.text); break;
    case ARG_YES: snprintf(buf, n, "'yes'"); break;
    case ARG_NO: snprintf(buf, n, "'no'"); break;
    }
}

/* Words where a keyword must be: the first one is reported, the rest are skipped with it. */
static void unexpected_words(parse_ctx *ctx, const ast_arg *a, gr_loc loc, const char *where) {
    if (a->kind == ARG_NAME) {
        gr_error_at(ctx, NPSOFF_RULE_UNKNOWN_KEYWORD, loc, "unknown keyword '%.60s'", a->v.text);
        const char *best = closest_top_keyword(a->v.text);
        if (best) npsoff_diags_hint(ctx->sink, "did you mean '%s'?", best);
        if (looks_like_block(a->v.text)) ctx->unknown_block = true;
        return;
    }
    if (a->kind == ARG_BADNUM || a->bad) return; /* the scanner said so already */
    char what[128];
    describe_arg(a, what, sizeof what);
    gr_error_at(ctx, NPSOFF_RULE_SYNTAX_ERROR, loc, "unexpected %s %s", what, where);
}

void gr_stray_argument(parse_ctx *ctx, const ast_arg *arg, gr_loc loc) {
    if (ctx->leading_reported) return;
    ctx->leading_reported = true;
    unexpected_words(ctx, arg, loc, "before the first keyword");
}

void gr_defend_args(parse_ctx *ctx, argvec *args) {
    if (args->n) {
        const ast_arg *a = &args->v[0];
        gr_loc loc = {a->line, a->col, a->line, a->col + (a->len ? a->len - 1 : 0)};
        unexpected_words(ctx, a, loc, "after 'defend'");
    }
    gr_argvec_give_back(ctx, args);
}

void gr_stray_defend(parse_ctx *ctx, gr_loc loc, argvec *args) {
    ast_node *b = ctx->pending;
    if (b) {
        /* 'defend' after a statement inside a block: the statement was misplaced. */
        if (!ctx->pending_reattached) misplaced_statement(ctx);
        b->closed = true;
        b->end_span = gr_span(loc);
        b->span.end_line = loc.last_line;
        b->span.end_col = loc.last_column;
        ctx->pending = NULL;
    } else if (ctx->unknown_block) {
        ctx->unknown_block = false; /* it closes the misspelt block */
    } else {
        gr_error_at(ctx, NPSOFF_RULE_UNMATCHED_DEFEND, loc, "'defend' with no open block");
    }
    gr_defend_args(ctx, args);
}

/* ---- sniffing ---- */

/* Reads the next word of a line-oriented header: skips blanks and '#' comment lines. */
static size_t next_word(const unsigned char *d, size_t n, size_t *pos, const unsigned char **w) {
    size_t i = *pos;
    for (;;) {
        while (i < n && (d[i] == ' ' || d[i] == '\t' || d[i] == '\r' || d[i] == '\n'))
            i++;
        if (i < n && d[i] == '#') {
            while (i < n && d[i] != '\n')
                i++;
            continue;
        }
        break;
    }
    size_t start = i;
    while (i < n && d[i] > ' ' && d[i] < 0x7f)
        i++;
    *w = d + start;
    *pos = i;
    return i - start;
}

static bool word_is(const unsigned char *w, size_t len, const char *s) {
    return strlen(s) == len && memcmp(w, s, len) == 0;
}

static bool is_number_word(const unsigned char *w, size_t len) {
    double v;
    bool integer;
    return len > 0 && gr_number((const char *)w, len, &v, &integer);
}

const char *grammar_sniff(const unsigned char *d, size_t n) {
    size_t pos = 0;
    const unsigned char *w;
    if (n >= 3 && memcmp(d, "\xEF\xBB\xBF", 3) == 0) pos = 3;
    size_t len = next_word(d, n, &pos, &w);
    if (len == 0) return NULL;
    /* Geomview: [ST][C][N][4][n]OFF, then counts (or BINARY). */
    if (len >= 3 && len <= 10 && memcmp(w + len - 3, "OFF", 3) == 0) {
        bool prefix_ok = true;
        for (size_t i = 0; i + 3 < len; i++)
            if (!strchr("STCN4n", w[i])) prefix_ok = false;
        const unsigned char *w2;
        size_t len2 = next_word(d, n, &pos, &w2);
        if (prefix_ok && (is_number_word(w2, len2) || word_is(w2, len2, "BINARY") || len2 == 0))
            return "Geomview OFF";
    }
    /* DEC OFF (.aoff): header lines "keyword value"; it must have 'type' or 'geometry'. */
    static const char *aoff[] = {"name", "author", "description", "copyright", "type", "geometry"};
    for (size_t k = 0; k < sizeof aoff / sizeof aoff[0]; k++) {
        if (!word_is(w, len, aoff[k])) continue;
        size_t p = 0;
        int header_lines = 0;
        bool has_type = false;
        while (p < n) {
            size_t line_end = p;
            while (line_end < n && d[line_end] != '\n')
                line_end++;
            size_t q = p;
            while (q < line_end && (d[q] == ' ' || d[q] == '\t'))
                q++;
            for (size_t j = 0; j < sizeof aoff / sizeof aoff[0]; j++) {
                size_t l = strlen(aoff[j]);
                if (line_end - q > l && memcmp(d + q, aoff[j], l) == 0 &&
                    (d[q + l] == ' ' || d[q + l] == '\t')) {
                    header_lines++;
                    if (j >= 4) has_type = true;
                }
            }
            p = line_end + 1;
        }
        if (header_lines >= 2 && has_type) return "DEC OFF";
        break;
    }
    /* NFF: a viewpoint 'v' followed by 'from', or the first primitive letters with numbers. */
    if (word_is(w, len, "v")) {
        const unsigned char *w2;
        size_t len2 = next_word(d, n, &pos, &w2);
        if (word_is(w2, len2, "from")) return "NFF";
    }
    return NULL;
}

/* ---- the driver loop ---- */

static npsoff_status run(parse_ctx *ctx) {
    if (ctx->line == 0) ctx->line = 1;
    ctx->col = 1;
    ctx->at_line_start = true;
    const unsigned char *head;
    size_t nhead;
    start_input(ctx, &head, &nhead);
    const char *foreign = ctx->continuation  ? NULL
                          : ctx->sniff_given ? ctx->sniffed
                                             : grammar_sniff(head, nhead);
    if (foreign) {
        npsoff_span whole = {1, 1, 1, 1};
        npsoff_diags_add(ctx->sink, NPSOFF_SEV_ERROR, NPSOFF_RULE_FOREIGN_FORMAT, ctx->path, whole,
                         "this is %s %s file, not an NPSOFF file", foreign[0] == 'N' ? "an" : "a", foreign);
        /* Geomview OFF (the front end's own reader, geomview.c) and NFF (Assimp's) are what
         * `offc import` reads; DEC OFF nothing offc has does. */
        if (foreign[0] == 'D')
            npsoff_diags_hint(ctx->sink, "offc reads the NPS Object File Format; convert the file first");
        else
            npsoff_diags_hint(ctx->sink,
                              "offc reads the NPS Object File Format; 'offc import FILE -o OUT.off' "
                              "converts this one");
        ctx->ast->foreign = true;
        return ctx->io_error ? NPSOFF_ERR_IO : NPSOFF_OK;
    }
    yyscan_t scanner;
    if (gr_lex_init_extra(ctx, &scanner) != 0) return NPSOFF_ERR_NOMEM;
    int rc = gr_parse(scanner, ctx);
    /* A statement pending its verdict at a split is decided by what follows: not this part's. */
    if (ctx->split && (ctx->pending || ctx->unknown_block)) ctx->unclean = true;
    if (!ctx->split) gr_flush_pending(ctx);
    gr_lex_destroy(scanner);
    common_free(ctx->spare.v);
    memset(&ctx->spare, 0, sizeof ctx->spare);
    ctx->ast->bytes = ctx->bytes;
    if (ctx->io_error) return NPSOFF_ERR_IO;
    if (ctx->nomem || rc == 2) return NPSOFF_ERR_NOMEM;
    return NPSOFF_OK;
}

/* The parse's own buffers, however it ended (another format stops it before the scanner). */
static void ctx_free(parse_ctx *ctx) {
    common_free(ctx->win);
    common_free(ctx->fast_lines);
    common_free(ctx->fast_args);
    common_free(ctx);
}

npsoff_status grammar_parse_stream(FILE *fp, ast_file *out, npsoff_diags *sink, const grammar_hook *hook) {
    parse_ctx *ctx = common_calloc(1, sizeof *ctx);
    if (!ctx) return NPSOFF_ERR_NOMEM;
    ctx->ast = out;
    ctx->sink = sink;
    ctx->path = out->path;
    ctx->fp = fp;
    ctx->hook = hook;
    npsoff_status st = run(ctx);
    ctx_free(ctx);
    return st;
}

npsoff_status grammar_parse_buffer(const void *data, size_t size, ast_file *out, npsoff_diags *sink,
                                   const grammar_hook *hook) {
    parse_ctx *ctx = common_calloc(1, sizeof *ctx);
    if (!ctx) return NPSOFF_ERR_NOMEM;
    ctx->ast = out;
    ctx->sink = sink;
    ctx->path = out->path;
    ctx->mem = data;
    ctx->mem_len = size;
    ctx->hook = hook;
    npsoff_status st = run(ctx);
    ctx_free(ctx);
    return st;
}

/* ---- segments ---- */

npsoff_status grammar_parse_segment(const void *data, int fd, uint64_t size, grammar_segment *seg,
                                    ast_file *out, npsoff_diags *sink, const grammar_hook *hook) {
    if (!seg || !out || !sink || seg->end < seg->start || seg->end > size) return NPSOFF_ERR_ARGUMENT;
    parse_ctx *ctx = common_calloc(1, sizeof *ctx);
    if (!ctx) return NPSOFF_ERR_NOMEM;
    if (seg->start == 0 && seg->split && seg->end < LEX_PREFIX) {
        /* Sniff what a parse of the whole file sniffs: its first bytes, past this part's end. */
        size_t n = size < LEX_PREFIX ? (size_t)size : LEX_PREFIX;
        if (data) {
            memcpy(ctx->prefix, data, n);
        } else {
            parse_ctx tmp;
            memset(&tmp, 0, sizeof tmp);
            tmp.use_fd = true;
            tmp.fd = fd;
            tmp.fd_end = n;
            n = read_fd(&tmp, ctx->prefix, n);
        }
        ctx->sniff_given = true;
        ctx->sniffed = grammar_sniff(ctx->prefix, n);
    }
    ctx->ast = out;
    ctx->sink = sink;
    ctx->path = out->path;
    ctx->hook = hook;
    if (data) {
        if (seg->end - seg->start > SIZE_MAX) {
            common_free(ctx);
            return NPSOFF_ERR_ARGUMENT;
        }
        ctx->mem = (const unsigned char *)data + seg->start;
        ctx->mem_len = (size_t)(seg->end - seg->start);
    } else {
        ctx->use_fd = true;
        ctx->fd = fd;
        ctx->fd_pos = seg->start;
        ctx->fd_end = seg->end;
    }
    ctx->continuation = seg->start > 0;
    ctx->split = seg->split;
    ctx->line = seg->first_line ? seg->first_line : 1;
    npsoff_status st = run(ctx);
    seg->clean = !ctx->split || (!ctx->unclean && !ctx->io_error && !ctx->nomem && st == NPSOFF_OK);
    ctx_free(ctx);
    return st;
}

bool grammar_split_point(const unsigned char *t, size_t size, size_t at) {
    if (at == 0 || at + 8 > size || t[at - 1] != '\n') return false;
    if (memcmp(t + at, "defpoly", 7) != 0 && memcmp(t + at, "defline", 7) != 0) return false;
    return t[at + 7] == ' ' || t[at + 7] == '\t';
}

size_t grammar_next_split(const unsigned char *t, size_t size, size_t from) {
    if (from == 0) from = 1;
    while (from < size) {
        const unsigned char *nl = from > 0 ? memchr(t + from - 1, '\n', size - from + 1) : NULL;
        if (!nl) break;
        size_t at = (size_t)(nl - t) + 1;
        if (grammar_split_point(t, size, at)) return at;
        from = at + 1;
    }
    return size;
}
