/* grammar.h - the front end's entry points: bytes in, AST and syntax diagnostics out. */
#ifndef OFFC_GRAMMAR_H
#define OFFC_GRAMMAR_H

#include <stdio.h>

#include "ast.h"
#include "npsoff/diag.h"
#include "npsoff/npsoff.h"

/* Parse a whole file read from fp (which the caller opened and closes).  out must have been
 * set up with ast_file_init.  Syntax errors are diagnostics, not failures: the result is
 * NPSOFF_OK whenever the input could be read, NPSOFF_ERR_IO on a read error and
 * NPSOFF_ERR_NOMEM when memory ran out (the AST is then incomplete). */
npsoff_status grammar_parse_stream(FILE *fp, ast_file *out, npsoff_diags *sink);
npsoff_status grammar_parse_buffer(const void *data, size_t size, ast_file *out, npsoff_diags *sink);

/* The second half of the front end: check every statement's arguments against its shape in
 * fields.def, and that every keyword stands where it may.  Marks each well-formed node
 * (ast_node.ok) so later passes can read its arguments without checking them again. */
void grammar_check_shapes(ast_file *file, npsoff_diags *sink);

/* Which other format the text is, if it is one: "Geomview OFF", "DEC OFF", "NFF", or NULL. */
const char *grammar_sniff(const unsigned char *data, size_t size);

#endif
