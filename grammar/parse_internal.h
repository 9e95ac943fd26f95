/* parse_internal.h - state shared by the scanner, the parser and their wrapper (parse.c).
 * Nothing outside grammar/ includes this. */
#ifndef OFFC_PARSE_INTERNAL_H
#define OFFC_PARSE_INTERNAL_H

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

#include "ast.h"
#include "npsoff/diag.h"

/* Bison's location type.  The default YYLLOC_DEFAULT works with these field names. */
typedef struct gr_loc {
    uint32_t first_line, first_column;
    uint32_t last_line, last_column;
} gr_loc;

/* The arguments of the statement being parsed.  It is heap memory owned by the parser stack
 * (hence the %destructor); one spare is kept so most statements allocate nothing. */
typedef struct argvec {
    ast_arg *v;
    size_t n, cap;
} argvec;

typedef struct node_list {
    ast_node *head, *tail;
} node_list;

enum { LEX_MAX_TOKEN = 255, LEX_PREFIX = 4096 };

typedef struct parse_ctx {
    ast_file *ast;
    npsoff_diags *sink;
    const char *path;

    /* input: a FILE, a memory buffer or a file descriptor read with pread from fd_pos to
     * fd_end */
    FILE *fp;
    const unsigned char *mem;
    size_t mem_len, mem_pos;
    int fd;
    bool use_fd;
    uint64_t fd_pos, fd_end;
    /* What a FILE or descriptor gave that the scanner has not taken yet: win[win_pos..win_len).
     * A buffer's unread bytes are mem[mem_pos..mem_len) instead. */
    unsigned char *win;
    size_t win_pos, win_len, win_cap;
    bool input_end;     /* nothing more comes after what was read */
    bool at_line_start; /* the last byte given to the scanner was a newline */

    /* The fast path (parse.c): whole lines of 'defpoly' or 'defline' and plain numbers, read
     * without the scanner and handed to the parser as one FAST_RUN token. */
    struct fast_line *fast_lines;
    size_t nfast_lines, fast_lines_cap;
    ast_arg *fast_args;
    size_t nfast_args, fast_args_cap;
    bool fast_pending;  /* a run was read; the parser has not taken it yet */
    uint32_t fast_base; /* the line of its first line */
    bool stash_ready;   /* the token after the run, kept until the run is taken */
    int stash_tok;
    lang_kw stash_kw;
    ast_arg stash_arg;
    gr_loc stash_loc;
    int stash_last_tok;
    lang_kw stash_last_kw;
    ast_arg stash_last_arg;
    gr_loc stash_last_loc;
    /* One segment of a file (grammar_parse_segment): a continuation starts past the file's
     * beginning (no sniffing, no byte order mark); a split ends at a split point, not at the
     * end of the file, and unclean says the parse stopped there in a state that a fresh parse
     * of the bytes after it would not continue from. */
    bool continuation, split, unclean;
    /* The first part of a file split after fewer bytes than sniffing reads was sniffed on the
     * file's own first bytes: sniffed is the verdict (NULL: NPSOFF text). */
    bool sniff_given;
    const char *sniffed;
    unsigned char prefix[LEX_PREFIX]; /* the file's first bytes, when sniffed apart (segments) */
    bool io_error;
    uint64_t bytes;

    /* position of the next byte */
    uint32_t line, col;

    /* the last token handed to the parser, for error messages */
    int last_tok;
    lang_kw last_kw;
    ast_arg last_arg;
    gr_loc last_loc;

    /* the block being parsed, for 'missing defend' */
    lang_kw open_kw;
    gr_loc open_loc;
    /* A block that a statement keyword cut short may only hold a misplaced statement: its
     * 'missing defend' waits until the next token shows which (see gr_stray_field). */
    bool defer_missing;
    ast_node *pending;
    ast_node *pending_tail;
    gr_loc pending_cause_loc;
    lang_kw pending_cause_kw;
    bool pending_reattached;
    bool leading_reported;
    /* An unknown word that is most likely a misspelt block keyword ('defbx') was reported:
     * the fields and the 'defend' that follow are that block's, and say nothing more. */
    bool unknown_block;
    /* The line of the last unexpected ',' reported: later ones on that line say nothing. */
    uint32_t comma_line;
    /* Numbers joined by commas being split ("1,2,3"): its line and last column, so that its
     * later parts ("2,3") are not taken for a decimal comma. */
    uint32_t comma_run_line, comma_run_end;

    /* a run of invalid bytes, reported as one diagnostic when it ends */
    bool bad_pending;
    gr_loc bad_loc;
    uint32_t bad_count;
    unsigned char bad_first;

    /* a token that reached LEX_MAX_TOKEN bytes and may go on */
    char longtok[LEX_MAX_TOKEN + 1];
    size_t longtok_len;
    uint64_t longtok_more;
    gr_loc longtok_loc;
    int longtok_isname;

    gr_loc comment_loc;
    gr_loc string_loc;

    const struct grammar_hook *hook;
    argvec spare;
    ast_node *tail;
    bool nomem;
} parse_ctx;

/* Diagnostics from scanner and parser. */
npsoff_span gr_span(gr_loc loc);
void gr_error_at(parse_ctx *ctx, npsoff_rule rule, gr_loc loc, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
void gr_warning_at(parse_ctx *ctx, npsoff_rule rule, gr_loc loc, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

/* Reads up to max bytes of input for the scanner; 0 at the end.  initial: the scanner is in its
 * initial state, so a run of fast lines may be taken at a line's start (parse.c). */
size_t gr_read(parse_ctx *ctx, char *buf, size_t max, bool initial);
/* The parser took the FAST_RUN token: the run's statements, in order. */
void gr_fast_run(parse_ctx *ctx);
/* One fast line: its keyword, its line relative to the run's first, its arguments. */
typedef struct fast_line {
    lang_kw kw;
    uint32_t line;
    size_t first, nargs;
} fast_line;

/* Converts a number token; false when it is not a C decimal number (ARG_BADNUM). */
bool gr_number(const char *s, size_t len, double *out, bool *is_integer);
/* Whether a number gr_number accepted has a non-zero digit in its mantissa (so that a value of
 * 0 means it underflowed). */
bool gr_number_nonzero(const char *s, size_t len);

/* Argument vectors and AST construction, called from parser actions. */
void gr_argvec_take(parse_ctx *ctx, argvec *out);
void gr_argvec_push(parse_ctx *ctx, argvec *v, const ast_arg *a);
void gr_argvec_give_back(parse_ctx *ctx, argvec *v);
ast_node *gr_node(parse_ctx *ctx, ast_nodekind kind, lang_kw kw, gr_loc kwloc, gr_loc loc, argvec *args);
void gr_append_item(parse_ctx *ctx, ast_node *node);
void gr_top_statement(parse_ctx *ctx, lang_kw kw, gr_loc kwloc, argvec *args);
void gr_finish_block(parse_ctx *ctx, ast_node *block, ast_node *fields, bool closed, gr_loc end);
void gr_syntax_error(parse_ctx *ctx, gr_loc loc, const char *bison_message);
void gr_block_opens(parse_ctx *ctx, lang_kw kw, gr_loc loc);
void gr_missing_defend(parse_ctx *ctx);
void gr_flush_pending(parse_ctx *ctx);
void gr_stray_argument(parse_ctx *ctx, const ast_arg *arg, gr_loc loc);
void gr_stray_field(parse_ctx *ctx, ast_node *field);
void gr_stray_defend(parse_ctx *ctx, gr_loc loc, argvec *args);
void gr_defend_args(parse_ctx *ctx, argvec *args);

#endif
