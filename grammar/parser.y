/* parser.y - the NPSOFF grammar.  It knows the shape of a file (blocks of statements, and
 * statements outside blocks) but not which keyword takes which arguments: that is the shape
 * checker's job (shape.c), which gives far better messages ("'location' takes 3 numbers")
 * than a grammar that spelled out every field could.  The grammar stays small enough to be
 * conflict-free, and no input can deepen its stack: every list is left-recursive. */

/* Reentrant, pure, with our own prefix so the library can coexist with other bison parsers. */
%define api.pure full
%define api.prefix {gr_}
%define api.token.prefix {TOK_}
%define api.value.type union
%define api.location.type {gr_loc}
/* Detailed messages are only right with LAC: without it bison may list tokens as expected
 * that a default reduction would later reject. */
%define parse.error detailed
%define parse.lac full
%locations
%param {yyscan_t scanner}
%parse-param {parse_ctx *ctx}
%expect 0

%code requires {
#include "parse_internal.h"
/* The scanner's type, so this header stands alone (flex declares the same typedef). */
#ifndef YY_TYPEDEF_YY_SCANNER_T
#define YY_TYPEDEF_YY_SCANNER_T
typedef void *yyscan_t;
#endif
}

%code {
int gr_lex(GR_STYPE *lval, GR_LTYPE *lloc, yyscan_t scanner);
static void gr_error(GR_LTYPE *loc, yyscan_t scanner, parse_ctx *ctx, const char *msg);
}

/* Tokens.  Every keyword arrives as one of three kinds, by its class in keywords.def; every
 * argument (number, name, string, yes, no) arrives as ARG. */
%token <lang_kw> BLOCK_KW "block keyword"
%token <lang_kw> TOP_KW   "statement keyword"
%token <lang_kw> FIELD_KW "field keyword"
%token DEFEND "'defend'"
%token <ast_arg> ARG "argument"
/* Lines of geometry statements the fast path read (parse.c): taken where a TOP_KW would be. */
%token FAST_RUN "geometry statements"

%type <argvec> args
%type <node_list> body
%type <ast_node *> field
%type <bool> end

/* A block with no 'defend' ends where the next block or statement keyword begins; a field
 * keyword or 'defend' after a block's fields belongs to that block.  Those two choices are a
 * shift/reduce choice after a block's body, settled here by precedence as bison's manual
 * settles the dangling 'else': the shift (keep the block open) wins over closing it. */
%precedence CLOSE
%precedence FIELD_KW DEFEND

/* An argument vector on the stack owns heap memory: give it back if the parser discards it.
 * Everything else lives in the AST's arena and is freed with it. */
%destructor { gr_argvec_give_back(ctx, &$$); } <argvec>

%%

/* Error recovery, by design of the grammar: every sequence of tokens has a parse.  What a
 * stricter grammar would call a syntax error -- a field outside any block, a stray 'defend',
 * a block left open, words before the first keyword -- is parsed as what it most likely is,
 * reported with its own rule by the action, and parsing goes on at the next token.  So one
 * mistake yields one message, and no completed definition is ever discarded: with LAC, an
 * 'error' rule would pop the block or statement just before the bad token, unreduced, and its
 * loss would cascade into 'undefined material' errors later.  Arguments that fit no keyword
 * are checked by shape.c, which knows what each keyword takes. */

/* file: leading item* */
file
    : leading
    | file item
    ;

/* leading: ARG*, the words before the first keyword: reported once, then skipped. */
leading
    : %empty
    | leading ARG         { gr_stray_argument(ctx, &$2, @2); }
    ;

/* item: a block, a statement, or a keyword out of place. */
item
    : BLOCK_KW { gr_block_opens(ctx, $1, @1); } args body end
        {
            ast_node *n = gr_node(ctx, NODE_BLOCK, $1, @1, @$, &$3);
            gr_finish_block(ctx, n, $4.head, $5, @5);
            gr_append_item(ctx, n);
        }
    | TOP_KW args
        { gr_top_statement(ctx, $1, @1, &$2); }
    | FAST_RUN
        { gr_fast_run(ctx); }
    | FIELD_KW args
        { gr_stray_field(ctx, gr_node(ctx, NODE_STMT, $1, @1, @$, &$2)); }
    | DEFEND args
        { gr_stray_defend(ctx, @1, &$2); }
    ;

/* body: field* */
body
    : %empty              { $$.head = $$.tail = NULL; }
    | body field
        {
            $$ = $1;
            if ($2) {
                if ($$.tail) $$.tail->next = $2; else $$.head = $2;
                $$.tail = $2;
            }
        }
    ;

/* field: FIELD_KW ARG* */
field
    : FIELD_KW args       { $$ = gr_node(ctx, NODE_STMT, $1, @1, @$, &$2); }
    ;

/* end: 'defend' ARG* | nothing.  Arguments after 'defend' are reported and dropped.  A block
 * that meets the next block keyword, a statement keyword or the end of the file before its
 * 'defend' is closed there (gr_missing_defend says so, naming its opener). */
end
    : DEFEND args         { $$ = true; gr_defend_args(ctx, &$2); }
    | %empty %prec CLOSE  { gr_missing_defend(ctx); $$ = false; }
    ;

/* args: ARG* */
args
    : %empty              { gr_argvec_take(ctx, &$$); }
    | args ARG            { $$ = $1; gr_argvec_push(ctx, &$$, &$2); }
    ;

%%

static void gr_error(GR_LTYPE *loc, yyscan_t scanner, parse_ctx *ctx, const char *msg) {
    (void)scanner;
    gr_syntax_error(ctx, *loc, msg);
}
