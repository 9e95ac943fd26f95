/* ast.h - the syntax tree of one NPSOFF file: blocks and statements with their arguments,
 * every node carrying its source span.  It says what was written, not what it means. */
#ifndef OFFC_AST_H
#define OFFC_AST_H

#include <stdbool.h>
#include <stdint.h>

#include "../common/arena.h"
#include "lang.h"
#include "npsoff/diag.h"

typedef enum ast_argkind {
    ARG_NUMBER, /* num holds the value */
    ARG_BADNUM, /* a malformed number, already reported; num is 0 */
    ARG_NAME,   /* text holds the word (a name, a unit, an enum word...) */
    ARG_STRING, /* text holds the contents without quotes or escapes */
    ARG_YES,
    ARG_NO
} ast_argkind;

/* 24 bytes: a 100 MB file holds about ten million of these, so size matters.  A token never
 * spans lines, so its span is its line, first column and length. */
typedef struct ast_arg {
    union {
        double num;
        const char *text; /* NUL-terminated, in the AST's arena */
    } v;
    uint32_t line;
    uint32_t col;
    uint32_t len;       /* bytes in the source */
    uint8_t kind;       /* ast_argkind */
    uint8_t is_integer; /* a number written without '.', exponent or fraction */
    uint8_t bad;        /* the scanner reported this token already: say nothing more */
    uint8_t comma;      /* ARG_BADNUM "1,5": maybe one number, maybe two (reported) */
} ast_arg;

typedef enum ast_nodekind { NODE_STMT, NODE_BLOCK } ast_nodekind;

typedef struct ast_node {
    struct ast_node *next; /* next item at the same level */
    lang_kw kw;
    ast_nodekind kind;
    npsoff_span kw_span; /* the keyword itself */
    npsoff_span span;    /* keyword through the last argument (or 'defend') */
    ast_arg *args;       /* a statement's arguments; a block's header (its name) */
    uint32_t nargs;
    /* blocks only */
    struct ast_node *fields; /* the block's statements, in order */
    bool closed;             /* false when 'defend' was missing */
    bool ok;                 /* the shape checker found the arguments well formed */
    npsoff_span end_span;    /* 'defend', when closed */
} ast_node;

typedef struct ast_file {
    const char *path; /* as given by the caller, for diagnostics */
    ast_node *items;  /* top-level blocks and statements, in order */
    uint64_t nitems;
    uint64_t nargs; /* arguments in the whole file */
    uint64_t bytes; /* bytes read */
    bool foreign;   /* another format: no items */
    arena mem;      /* owns every node, argument and string */
} ast_file;

void ast_file_init(ast_file *f, const char *path);
void ast_file_release(ast_file *f);

/* The span of one argument. */
npsoff_span ast_arg_span(const ast_arg *a);
/* The last statement with keyword kw among a block's fields, or NULL. */
const ast_node *ast_block_field(const ast_node *block, lang_kw kw);
/* A block's name (its first header argument if a name), or NULL. */
const ast_arg *ast_block_name(const ast_node *block);

#endif
