/* grammar.h - the front end's entry points: bytes in, AST and syntax diagnostics out. */
#ifndef OFFC_GRAMMAR_H
#define OFFC_GRAMMAR_H

#include <stdio.h>

#include "ast.h"
#include "npsoff/diag.h"
#include "npsoff/npsoff.h"

/* Streaming: a caller that only needs to look at a statement once (lint checking a
 * million polygons) can take each top-level statement as it is parsed.  The hook sees the
 * statement before it joins the AST; when it returns true the statement is consumed and not
 * kept, so its node and arguments are valid only during the call.  Blocks are always kept. */
typedef struct grammar_hook {
    bool (*statement)(void *user, ast_file *file, ast_node *stmt);
    /* Told of each block as it joins the AST (it stays there), in file order with the
     * statements, so a hook can note what state was in force where it stood.  May be NULL. */
    void (*block)(void *user, ast_file *file, ast_node *block);
    void *user;
} grammar_hook;

/* Parse a whole file read from fp (which the caller opened and closes).  out must have been
 * set up with ast_file_init.  Syntax errors are diagnostics, not failures: the result is
 * NPSOFF_OK whenever the input could be read, NPSOFF_ERR_IO on a read error and
 * NPSOFF_ERR_NOMEM when memory ran out (the AST is then incomplete). */
npsoff_status grammar_parse_stream(FILE *fp, ast_file *out, npsoff_diags *sink,
                                   const struct grammar_hook *hook);
npsoff_status grammar_parse_buffer(const void *data, size_t size, ast_file *out, npsoff_diags *sink,
                                   const struct grammar_hook *hook);

/* ---- segments: one file parsed in parts (the parallel and the incremental front end) ----
 *
 * A file may be cut at split points (grammar_split_point): the start of a line that begins with
 * 'defpoly' or 'defline' and a blank.  Each part is parsed on its own, by a fresh parser, with
 * its own AST and sink.  A part that is not the last stops at its end as if the file ended
 * there, without any end-of-file diagnostic, and says whether it stopped clean: the lexer
 * between tokens (no comment, string or long token open), no block open and no statement left
 * pending a verdict.  Stopping clean at a split point means the whole file's parser stands there
 * exactly as a fresh parser stands at the start of a file whose first token is that 'defpoly':
 * the parts' ASTs, hook calls and diagnostics, joined in order, are those of one parse of the
 * whole file.  When a part stops unclean, parse it again together with the part after it. */
typedef struct grammar_segment {
    uint64_t start, end; /* bytes [start, end) of the input */
    uint32_t first_line; /* the line number of byte start (1 for the file's first part) */
    bool split;          /* end is a split point, not the end of the file */
    bool clean;          /* out: stopped clean at the split (always true for a file's last part) */
} grammar_segment;

/* Parses one part of a file of size bytes, from data (a buffer holding the whole file) when data
 * is not NULL, else from the file descriptor fd with pread (the file must stay as it was).  The
 * part that starts at byte 0 sniffs the file's first bytes for other formats and skips a byte
 * order mark, as grammar_parse_buffer does. */
npsoff_status grammar_parse_segment(const void *data, int fd, uint64_t size, grammar_segment *seg,
                                    ast_file *out, npsoff_diags *sink, const struct grammar_hook *hook);
/* Whether a part may start at byte at of text[0..size). */
bool grammar_split_point(const unsigned char *text, size_t size, size_t at);
/* The first split point at or after from in text[0..size), or size when there is none. */
size_t grammar_next_split(const unsigned char *text, size_t size, size_t from);

/* The fast path (parse.c) is on unless switched off: the results are the same bytes either
 * way; the switch is for tests and benchmarks, which compare the two.  Process-wide. */
void grammar_set_fast_path(bool on);

/* The second half of the front end: check every statement's arguments against its shape in
 * fields.def, and that every keyword stands where it may.  Marks each well-formed node
 * (ast_node.ok) so later passes can read its arguments without checking them again. */
void grammar_check_shapes(ast_file *file, npsoff_diags *sink);
/* The same for one top-level statement (for hooks, which see statements before the AST). */
void grammar_check_statement(ast_file *file, npsoff_diags *sink, ast_node *stmt);

/* Which other format the text is, if it is one: "Geomview OFF", "DEC OFF", "NFF", or NULL. */
const char *grammar_sniff(const unsigned char *data, size_t size);

#endif
