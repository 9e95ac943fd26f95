/* lexer.l - the NPSOFF scanner: bytes to tokens, with exact positions.
 *
 * Every rule matches a bounded number of bytes, so the scanner's buffer never grows past
 * LEX_MAX_TOKEN plus a read block, whatever the input: a 2 GB line, a 2 GB name or a file of
 * NUL bytes cost no more memory than a small file.  Tokens that reach the bound are followed
 * in the LONGTOK state and reported once.  Keywords are matched as names and looked up in the
 * table (lang.c), so keywords.def stays the one list. */

%option reentrant bison-bridge bison-locations
%option noyywrap nounput noinput nodefault warn 8bit
%option never-interactive full
%option prefix="gr_"
%option extra-type="parse_ctx *"

%top{
#include <stdint.h>
#include <string.h>
}

%{
#include "parser.h"
#define YYSTYPE GR_STYPE
#define YYLTYPE GR_LTYPE

/* Input comes through parse.c, which may take runs of plain geometry lines itself when the
 * scanner asks at a line's start in its initial state (the fast path, parse.c). */
#define YY_INPUT(buf, result, max) ((result) = gr_read(yyextra, (buf), (size_t)(max), YY_START == INITIAL))

/* The scanner proper; gr_lex (below) puts the fast path's FAST_RUN token in its stream. */
#define YY_DECL static int gr_lex_flex(GR_STYPE *yylval_param, GR_LTYPE *yylloc_param, yyscan_t yyscanner)

/* Every match advances the column by its length; newline rules then reset it. */
#define YY_USER_ACTION lex_step(yyextra, yylloc, (size_t)yyleng);

static void lex_step(parse_ctx *ctx, GR_LTYPE *loc, size_t len) {
    loc->first_line = loc->last_line = ctx->line;
    loc->first_column = ctx->col;
    uint64_t end = (uint64_t)ctx->col + len;
    ctx->col = end > UINT32_MAX ? UINT32_MAX : (uint32_t)end;
    loc->last_column = ctx->col > loc->first_column ? ctx->col - 1 : loc->first_column;
}

static void lex_newline(parse_ctx *ctx) {
    if (ctx->line < UINT32_MAX) ctx->line++;
    ctx->col = 1;
}

static void flush_bad(parse_ctx *ctx);
static bool bad_continues(const parse_ctx *ctx, const GR_LTYPE *loc);
static void bad_byte(parse_ctx *ctx, const GR_LTYPE *loc, unsigned char c);
static void line_comment(parse_ctx *ctx, const char *text, GR_LTYPE *loc);
static void unexpected_comma(parse_ctx *ctx, GR_LTYPE *loc);
static bool decimal_comma(const char *text, size_t len);
static void end_of_input(parse_ctx *ctx, GR_LTYPE *loc);
static int keyword_or_name(parse_ctx *ctx, const char *text, size_t len, GR_STYPE *lval, GR_LTYPE *loc);
static int number(parse_ctx *ctx, const char *text, size_t len, GR_STYPE *lval, GR_LTYPE *loc);
static int finish_long(parse_ctx *ctx, GR_STYPE *lval, GR_LTYPE *loc);
static void set_arg(ast_arg *a, ast_argkind kind, GR_LTYPE *loc, size_t len);

#define TOKEN(t) do { yyextra->last_tok = (t); yyextra->last_loc = *yylloc; return (t); } while (0)
%}

NAME    [A-Za-z_][A-Za-z0-9_.-]{0,254}
NUMBER  [0-9.][0-9A-Za-z_.+-]{0,254}|[-+][0-9.][0-9A-Za-z_.+-]{0,253}
MORE    [A-Za-z0-9_.+-]{1,255}
/* Numbers joined by commas ("1,5", "1,2,3"), for one message with the fix instead of one
 * per comma.  Bounded like every rule: at most 8 parts of 32 bytes. */
PART    [-+]?[0-9.][0-9A-Za-z_.+-]{0,30}
COMMAS  {PART}(,{PART}){1,7}

%x COMMENT LONGTOK STRSKIP LINESKIP

%%

<INITIAL>{
\n                      { lex_newline(yyextra); }
[ \t\r\f\v]{1,64}       { /* white space */ }
"/*"                    { yyextra->comment_loc = *yylloc; BEGIN(COMMENT); }
"*/"                    { flush_bad(yyextra);
                          gr_error_at(yyextra, NPSOFF_RULE_SYNTAX_ERROR, *yylloc,
                                      "'*/' outside any comment"); }
"//"|"#"                { flush_bad(yyextra);
                          line_comment(yyextra, yytext, yylloc);
                          BEGIN(LINESKIP); }
","                     { if (bad_continues(yyextra, yylloc)) {
                              bad_byte(yyextra, yylloc, ',');   /* inside a run of garbage */
                          } else {
                              flush_bad(yyextra);
                              unexpected_comma(yyextra, yylloc);
                          } }
{COMMAS}                { flush_bad(yyextra);
                          bool in_run = yyextra->comma_run_line == yylloc->first_line &&
                                        yylloc->first_column <= yyextra->comma_run_end;
                          if (!in_run && decimal_comma(yytext, (size_t)yyleng)) {
                              /* "1,5": one malformed number, with the decimal point.  It may
                               * also be two numbers, so the shape checker says no more. */
                              ast_arg *a = &yylval->TOK_ARG;
                              set_arg(a, ARG_BADNUM, yylloc, (size_t)yyleng);
                              a->comma = 1;
                              const char *comma = memchr(yytext, ',', (size_t)yyleng);
                              int left = (int)(comma - yytext);
                              gr_error_at(yyextra, NPSOFF_RULE_BAD_NUMBER, *yylloc, "malformed number '%s'", yytext);
                              npsoff_diags_hint(yyextra->sink,
                                                "the decimal point is '.': write '%.*s.%s' (or '%.*s %s' for two numbers)",
                                                left, yytext, comma + 1, left, yytext, comma + 1);
                              yyextra->last_arg = *a;
                              TOKEN(TOK_ARG);
                          }
                          /* Commas between numbers: the first number now, the rest after the
                           * comma rule has said what is wrong, once. */
                          if (!in_run) {
                              yyextra->comma_run_line = yylloc->first_line;
                              yyextra->comma_run_end = yylloc->last_column;
                          }
                          int n = (int)((const char *)memchr(yytext, ',', (size_t)yyleng) - yytext);
                          yyless(n);
                          yyextra->col = yylloc->first_column + (uint32_t)n;
                          yylloc->last_column = yyextra->col - 1;
                          int t = number(yyextra, yytext, (size_t)yyleng, yylval, yylloc);
                          if (t) TOKEN(t); }
{NAME}                  { flush_bad(yyextra);
                          if (yyleng == LEX_MAX_TOKEN) {
                              memcpy(yyextra->longtok, yytext, LEX_MAX_TOKEN);
                              yyextra->longtok_len = LEX_MAX_TOKEN;
                              yyextra->longtok_more = 0;
                              yyextra->longtok_loc = *yylloc;
                              yyextra->longtok_isname = 1;
                              BEGIN(LONGTOK);
                          } else {
                              int t = keyword_or_name(yyextra, yytext, (size_t)yyleng, yylval, yylloc);
                              if (t) TOKEN(t);
                          } }
{NUMBER}                { flush_bad(yyextra);
                          if (yyleng == LEX_MAX_TOKEN) {
                              memcpy(yyextra->longtok, yytext, LEX_MAX_TOKEN);
                              yyextra->longtok_len = LEX_MAX_TOKEN;
                              yyextra->longtok_more = 0;
                              yyextra->longtok_loc = *yylloc;
                              yyextra->longtok_isname = 0;
                              BEGIN(LONGTOK);
                          } else {
                              int t = number(yyextra, yytext, (size_t)yyleng, yylval, yylloc);
                              if (t) TOKEN(t);
                          } }
\"[^"\n]{0,1022}\"      { flush_bad(yyextra);
                          ast_arg *a = &yylval->TOK_ARG;
                          set_arg(a, ARG_STRING, yylloc, (size_t)yyleng);
                          a->v.text = arena_strndup(&yyextra->ast->mem, yytext + 1, (size_t)yyleng - 2);
                          if (!a->v.text) { yyextra->nomem = true; a->v.text = ""; }
                          yyextra->last_arg = *a;
                          TOKEN(TOK_ARG); }
\"[^"\n]{0,1023}        { flush_bad(yyextra);
                          ast_arg *a = &yylval->TOK_ARG;
                          set_arg(a, ARG_STRING, yylloc, (size_t)yyleng);
                          a->bad = 1;
                          if (yyleng == 1024) {
                              gr_error_at(yyextra, NPSOFF_RULE_BAD_STRING, *yylloc,
                                          "string longer than 1022 bytes");
                              yyextra->string_loc = *yylloc;
                              BEGIN(STRSKIP);
                          } else {
                              gr_error_at(yyextra, NPSOFF_RULE_BAD_STRING, *yylloc,
                                          "string not closed by '\"' before the end of the line");
                          }
                          a->v.text = arena_strndup(&yyextra->ast->mem, yytext + 1, (size_t)yyleng - 1);
                          if (!a->v.text) { yyextra->nomem = true; a->v.text = ""; }
                          yyextra->last_arg = *a;
                          TOKEN(TOK_ARG); }
.                       { bad_byte(yyextra, yylloc, (unsigned char)yytext[0]); }
<<EOF>>                 { flush_bad(yyextra);
                          end_of_input(yyextra, yylloc);
                          return 0; }
}

<LINESKIP>{
[^\n]{1,255}            { }
\n                      { lex_newline(yyextra); BEGIN(INITIAL); }
<<EOF>>                 { BEGIN(INITIAL);
                          if (yyextra->split) yyextra->unclean = true;
                          end_of_input(yyextra, yylloc);
                          return 0; }
}

<COMMENT>{
"*/"                    { BEGIN(INITIAL); }
"/*"                    { gr_warning_at(yyextra, NPSOFF_RULE_NESTED_COMMENT, *yylloc,
                                        "'/*' within a comment");
                          npsoff_diags_note(yyextra->sink, yyextra->path, gr_span(yyextra->comment_loc),
                                            "the comment opened here is still open; comments do not nest"); }
[^*/\n]{1,255}          { }
"*"                     { }
"/"                     { }
\n                      { lex_newline(yyextra); }
<<EOF>>                 { if (yyextra->split) yyextra->unclean = true; /* it goes on past the split */
                          else gr_error_at(yyextra, NPSOFF_RULE_UNTERMINATED_COMMENT, yyextra->comment_loc,
                                           "comment opened here is never closed by '*/'");
                          BEGIN(INITIAL);
                          yylloc->first_line = yylloc->last_line = yyextra->line;
                          yylloc->first_column = yylloc->last_column = yyextra->col;
                          yyextra->last_tok = -1;
                          yyextra->last_loc = *yylloc;
                          return 0; }
}

<LONGTOK>{
{MORE}                  { yyextra->longtok_more += (uint64_t)yyleng; }
.|\n                    { yyless(0);
                          yyextra->col = yylloc->first_column;
                          BEGIN(INITIAL);
                          int t = finish_long(yyextra, yylval, yylloc);
                          if (t) TOKEN(t); }
<<EOF>>                 { BEGIN(INITIAL);
                          if (yyextra->split) yyextra->unclean = true;
                          int t = finish_long(yyextra, yylval, yylloc);
                          if (t) TOKEN(t); }
}

<STRSKIP>{
[^"\n]{1,255}           { }
\"                      { BEGIN(INITIAL); }
\n                      { lex_newline(yyextra); BEGIN(INITIAL); }
<<EOF>>                 { BEGIN(INITIAL);
                          if (yyextra->split) yyextra->unclean = true; }
}

%%

static void set_arg(ast_arg *a, ast_argkind kind, GR_LTYPE *loc, size_t len) {
    memset(a, 0, sizeof *a);
    a->kind = (uint8_t)kind;
    a->line = loc->first_line;
    a->col = loc->first_column;
    a->len = len > UINT32_MAX ? UINT32_MAX : (uint32_t)len;
}

static void end_of_input(parse_ctx *ctx, GR_LTYPE *loc) {
    loc->first_line = loc->last_line = ctx->line;
    loc->first_column = loc->last_column = ctx->col;
    ctx->last_tok = -1;
    ctx->last_loc = *loc;
}

/* "//" or "#", as other languages start a comment: one message with the fix, and the rest of
 * the line is skipped as the comment it was meant to be. */
static void line_comment(parse_ctx *ctx, const char *text, GR_LTYPE *loc) {
    gr_error_at(ctx, NPSOFF_RULE_BAD_CHARACTER, *loc, "'%s' does not start a comment in NPSOFF", text);
    npsoff_diags_hint(ctx->sink, "write comments as /* ... */ (the rest of this line was skipped)");
}

/* A ',' where arguments are separated by white space: once a line. */
static void unexpected_comma(parse_ctx *ctx, GR_LTYPE *loc) {
    if (ctx->comma_line == loc->first_line) return;
    ctx->comma_line = loc->first_line;
    gr_error_at(ctx, NPSOFF_RULE_BAD_CHARACTER, *loc, "unexpected character ','");
    bool after_number = ctx->last_tok == TOK_ARG && ctx->last_loc.last_line == loc->first_line &&
                        (ctx->last_arg.kind == ARG_NUMBER || ctx->last_arg.kind == ARG_BADNUM);
    npsoff_diags_hint(ctx->sink, "%s are separated by white space, not commas", after_number ? "numbers" : "arguments");
}

/* "1,5" or "-12,25": digits, one comma, digits, as a decimal comma is written. */
static bool decimal_comma(const char *text, size_t len) {
    size_t i = text[0] == '-' || text[0] == '+', commas = 0;
    if (i == len || text[i] == ',') return false;
    for (; i < len; i++) {
        if (text[i] == ',') {
            if (++commas > 1 || i + 1 == len) return false;
        } else if (text[i] < '0' || text[i] > '9') {
            return false;
        }
    }
    return commas == 1;
}

/* Whether a byte at loc extends the run of invalid bytes being collected. */
static bool bad_continues(const parse_ctx *ctx, const GR_LTYPE *loc) {
    return ctx->bad_pending && ctx->bad_loc.last_line == loc->first_line &&
           ctx->bad_loc.last_column + 1 == loc->first_column && ctx->bad_count < 1000000;
}

static void bad_byte(parse_ctx *ctx, const GR_LTYPE *loc, unsigned char c) {
    if (bad_continues(ctx, loc)) {
        ctx->bad_loc.last_column = loc->last_column;
        ctx->bad_count++;
        return;
    }
    flush_bad(ctx);
    ctx->bad_pending = true;
    ctx->bad_loc = *loc;
    ctx->bad_count = 1;
    ctx->bad_first = c;
}

/* Reports a run of invalid bytes as one diagnostic, so binary garbage gives one line, not
 * thousands. */
static void flush_bad(parse_ctx *ctx) {
    if (!ctx->bad_pending) return;
    ctx->bad_pending = false;
    unsigned char c = ctx->bad_first;
    char shown[16];
    bool printable = c >= 0x21 && c < 0x7f;
    if (printable) snprintf(shown, sizeof shown, "'%c'", c);
    else snprintf(shown, sizeof shown, "0x%02X", c);
    if (ctx->bad_count == 1)
        gr_error_at(ctx, NPSOFF_RULE_BAD_CHARACTER, ctx->bad_loc, "unexpected %s %s",
                    printable ? "character" : "byte", shown);
    else
        gr_error_at(ctx, NPSOFF_RULE_BAD_CHARACTER, ctx->bad_loc, "%u unexpected %s, starting with %s",
                    (unsigned)ctx->bad_count, printable ? "characters" : "bytes", shown);
    if (c >= 0x80)
        npsoff_diags_hint(ctx->sink, "NPSOFF text is ASCII outside comments");
    else if (c == '-' || c == '+')
        npsoff_diags_hint(ctx->sink, "a sign must be written against its number, as in '-1.0'");
}

static int keyword_or_name(parse_ctx *ctx, const char *text, size_t len, GR_STYPE *lval, GR_LTYPE *loc) {
    lang_kw kw = lang_keyword(text, len);
    if (kw != KW_NONE) {
        ctx->last_kw = kw;
        switch (lang_kw_class(kw)) {
        case KWC_BLOCK: lval->TOK_BLOCK_KW = kw; return TOK_BLOCK_KW;
        case KWC_TOP:   lval->TOK_TOP_KW = kw; return TOK_TOP_KW;
        case KWC_FIELD: lval->TOK_FIELD_KW = kw; return TOK_FIELD_KW;
        case KWC_END:   return TOK_DEFEND;
        }
    }
    ast_arg *a = &lval->TOK_ARG;
    if (len == 3 && memcmp(text, "yes", 3) == 0) set_arg(a, ARG_YES, loc, len);
    else if (len == 2 && memcmp(text, "no", 2) == 0) set_arg(a, ARG_NO, loc, len);
    else {
        set_arg(a, ARG_NAME, loc, len);
        a->v.text = arena_strndup(&ctx->ast->mem, text, len);
        if (!a->v.text) { ctx->nomem = true; a->v.text = ""; }
    }
    ctx->last_arg = *a;
    return TOK_ARG;
}

static int number(parse_ctx *ctx, const char *text, size_t len, GR_STYPE *lval, GR_LTYPE *loc) {
    ast_arg *a = &lval->TOK_ARG;
    double v;
    bool integer;
    if (gr_number(text, len, &v, &integer)) {
        set_arg(a, ARG_NUMBER, loc, len);
        a->v.num = v;
        a->is_integer = integer;
        if (v - v != 0) {   /* overflowed to infinity */
            gr_error_at(ctx, NPSOFF_RULE_NON_FINITE, *loc, "number '%.*s' is too large to be finite",
                        (int)len, text);
            a->kind = ARG_BADNUM;
            a->v.num = 0;
        } else if (v == 0 && gr_number_nonzero(text, len)) {   /* underflowed to zero */
            gr_error_at(ctx, NPSOFF_RULE_BAD_NUMBER, *loc,
                        "number '%.*s' underflows to 0: it is below the smallest double, about 4.9e-324",
                        (int)len, text);
            npsoff_diags_hint(ctx->sink, "write 0 if zero is meant, or check the exponent");
            a->kind = ARG_BADNUM;
            a->v.num = 0;
        }
    } else {
        set_arg(a, ARG_BADNUM, loc, len);
        gr_error_at(ctx, NPSOFF_RULE_BAD_NUMBER, *loc, "malformed number '%.*s'", (int)len, text);
        const char *dot = memchr(text, '.', len);
        if (dot && memchr(dot + 1, '.', len - (size_t)(dot - text) - 1))
            npsoff_diags_hint(ctx->sink, "two numbers must be separated by white space");
        else if (len > 1 && memchr(text + 1, '-', len - 1))
            npsoff_diags_hint(ctx->sink, "two numbers must be separated by white space");
    }
    ctx->last_arg = *a;
    return TOK_ARG;
}

static int finish_long(parse_ctx *ctx, GR_STYPE *lval, GR_LTYPE *loc) {
    GR_LTYPE start = ctx->longtok_loc;
    if (ctx->longtok_more == 0) {
        /* Exactly the longest allowed: an ordinary token after all. */
        *loc = start;
        return ctx->longtok_isname
                   ? keyword_or_name(ctx, ctx->longtok, ctx->longtok_len, lval, loc)
                   : number(ctx, ctx->longtok, ctx->longtok_len, lval, loc);
    }
    uint64_t total = ctx->longtok_more + ctx->longtok_len;
    uint64_t last = (uint64_t)start.first_column + total - 1;
    start.last_column = last > UINT32_MAX ? UINT32_MAX : (uint32_t)last;
    gr_error_at(ctx, NPSOFF_RULE_TOKEN_TOO_LONG, start, "%s of %llu bytes; the limit is %d",
                ctx->longtok_isname ? "name" : "number", (unsigned long long)total, LEX_MAX_TOKEN);
    *loc = start;
    ast_arg *a = &lval->TOK_ARG;
    set_arg(a, ctx->longtok_isname ? ARG_NAME : ARG_BADNUM, loc, LEX_MAX_TOKEN);
    a->bad = 1;
    a->len = total > UINT32_MAX ? UINT32_MAX : (uint32_t)total;
    if (ctx->longtok_isname) {
        a->v.text = arena_strndup(&ctx->ast->mem, ctx->longtok, ctx->longtok_len);
        if (!a->v.text) { ctx->nomem = true; a->v.text = ""; }
    }
    ctx->last_arg = *a;
    return TOK_ARG;
}

/* The parser's scanner: the scanner's tokens, and a FAST_RUN token before the token after a run
 * of fast lines (parse.c).  That token was scanned already (a keyword, or the end: nothing that
 * reports) and is kept until the parser has taken the run; the run's lines are numbered back
 * from its line. */
int gr_lex(GR_STYPE *lval, GR_LTYPE *lloc, yyscan_t scanner) {
    parse_ctx *ctx = gr_get_extra(scanner);
    if (ctx->stash_ready) {
        ctx->stash_ready = false;
        *lloc = ctx->stash_loc;
        switch (ctx->stash_tok) {
        case TOK_BLOCK_KW: lval->TOK_BLOCK_KW = ctx->stash_kw; break;
        case TOK_TOP_KW: lval->TOK_TOP_KW = ctx->stash_kw; break;
        case TOK_FIELD_KW: lval->TOK_FIELD_KW = ctx->stash_kw; break;
        case TOK_ARG: lval->TOK_ARG = ctx->stash_arg; break;
        default: break;
        }
        ctx->last_tok = ctx->stash_last_tok;
        ctx->last_kw = ctx->stash_last_kw;
        ctx->last_arg = ctx->stash_last_arg;
        ctx->last_loc = ctx->stash_last_loc;
        return ctx->stash_tok;
    }
    int t = gr_lex_flex(lval, lloc, scanner);
    if (!ctx->fast_pending) return t;
    ctx->stash_ready = true;
    ctx->stash_tok = t;
    ctx->stash_loc = *lloc;
    switch (t) {
    case TOK_BLOCK_KW: ctx->stash_kw = lval->TOK_BLOCK_KW; break;
    case TOK_TOP_KW: ctx->stash_kw = lval->TOK_TOP_KW; break;
    case TOK_FIELD_KW: ctx->stash_kw = lval->TOK_FIELD_KW; break;
    case TOK_ARG: ctx->stash_arg = lval->TOK_ARG; break;
    default: break;
    }
    ctx->stash_last_tok = ctx->last_tok;
    ctx->stash_last_kw = ctx->last_kw;
    ctx->stash_last_arg = ctx->last_arg;
    ctx->stash_last_loc = ctx->last_loc;
    uint32_t n = (uint32_t)ctx->nfast_lines;
    ctx->fast_base = lloc->first_line > n ? lloc->first_line - n : 1;
    /* To the parser the run stands where its first keyword stands ('missing defend' says so). */
    gr_loc at = {ctx->fast_base, 1, ctx->fast_base, 7};
    ctx->last_tok = TOK_TOP_KW;
    ctx->last_kw = ctx->fast_lines[0].kw;
    ctx->last_loc = at;
    *lloc = at;
    return TOK_FAST_RUN;
}
