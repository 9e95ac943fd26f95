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

/* The second half of the front end: check every statement's arguments against its shape in
 * fields.def, and that every keyword stands where it may.  Marks each well-formed node
 * (ast_node.ok) so later passes can read its arguments without checking them again. */
void grammar_check_shapes(ast_file *file, npsoff_diags *sink);
/* The same for one top-level statement (for hooks, which see statements before the AST). */
void grammar_check_statement(ast_file *file, npsoff_diags *sink, ast_node *stmt);

/* Which other format the text is, if it is one: "Geomview OFF", "DEC OFF", "NFF", or NULL. */
const char *grammar_sniff(const unsigned char *data, size_t size);

#endif
