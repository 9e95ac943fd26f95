/* edit.h - edit NPSOFF source text as a careful person would in a text editor: change, add or
 * remove one field or one block, and keep every other byte (comments, blank lines, spacing,
 * the spelling of every untouched number) as it was.  Part of the compiler library; the Mover
 * Tool's save-back is built on it.  formats/npsoff.md section 20 documents the rules, and
 * where new fields and blocks go.
 *
 * Values are given in SI (as the IR holds them) and written in the file's own units, in the
 * shortest decimal that reads back to the same double; a number whose value does not change
 * keeps its spelling byte for byte. */
#ifndef NPSOFF_EDIT_H
#define NPSOFF_EDIT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "compiler.h"
#include "diag.h"
#include "ir.h"
#include "npsoff.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A parsed source text: what the edits are made against.  It keeps a copy of the text and its
 * blocks (with their fields) and top-level state statements; polygons and lines are read and
 * let go, so its memory grows with the blocks, not with the geometry. */
typedef struct npsoff_source npsoff_source;

/* Parses text[0..len).  Syntax and unit errors go to sink (labelled with path) and make the
 * result NPSOFF_ERR_INVALID, with *out NULL: a text that does not parse is never edited.
 * NPSOFF_ERR_NOMEM when memory runs out; NPSOFF_ERR_ARGUMENT for NULL arguments. */
npsoff_status npsoff_source_parse(const char *path, const char *text, size_t len, npsoff_diags *sink,
                                  npsoff_source **out);
void npsoff_source_free(npsoff_source *src);

/* npsoff_compile_buffer and npsoff_source_parse in one parse, for a tool that recompiles after
 * every edit: the compile's status and *ir as npsoff_compile_buffer gives them (options may be
 * NULL), and *src when the text parses (no syntax, shape or unit error; a file whose errors
 * are only in its values, such as a negative mass, is still edited, to fix it), else NULL. */
npsoff_status npsoff_source_compile(const char *path, const char *text, size_t len,
                                    const npsoff_lint_options *options, npsoff_diags *sink,
                                    npsoff_source **src, npsoff_ir **ir);

/* npsoff_source_compile for the next version of a text whose earlier version prev was compiled
 * (prev may be NULL; it is freed by the call, whatever the outcome).  The results are byte for
 * byte those of npsoff_source_compile; only the time differs: the text is held in parts of
 * about 256 kB, and a part whose bytes did not change is not parsed again (a part further on
 * just moves with the edit), and mass properties and bounds are not computed again when the
 * geometry is bit for bit the same.  An edit of a 100,000-polygon object's physics recompiles
 * in a few milliseconds (docs/compiler.md). */
npsoff_status npsoff_source_compile_again(const char *path, const char *text, size_t len,
                                          const npsoff_lint_options *options, npsoff_diags *sink,
                                          npsoff_source *prev, npsoff_source **src, npsoff_ir **ir);

/* What changed between two versions of a text: bytes [offset, offset + old_length) of the
 * earlier became new_length bytes. */
typedef struct npsoff_text_change {
    size_t offset, old_length, new_length;
} npsoff_text_change;

/* npsoff_source_compile_again for an editor that holds the text itself: the same results, but
 * the source keeps no copy of the text.  It refers to text[0..len] (text[len] must be '\0',
 * else NPSOFF_ERR_ARGUMENT), which the caller keeps alive and unchanged as long as the source
 * lives, and changes only just before passing the source as prev to the next call, saying
 * what it changed in `change` (the text may also have moved).  A change that does not fit
 * prev's length and len is NPSOFF_ERR_ARGUMENT (prev is freed, as always); change NULL, or a
 * prev of npsoff_source_compile_again, are fine (a borrowed prev with change NULL parses the
 * whole text again).  Only the parts the change touched are parsed again, as with
 * npsoff_source_compile_again.  The Mover Tool's documents compile this way: a million-polygon
 * text is 131 MB a copy. */
npsoff_status npsoff_source_compile_borrowed(const char *path, const char *text, size_t len,
                                             const npsoff_lint_options *options, npsoff_diags *sink,
                                             npsoff_source *prev, const npsoff_text_change *change,
                                             npsoff_source **src, npsoff_ir **ir);

/* The text as parsed (NUL-terminated) and its length. */
const char *npsoff_source_text(const npsoff_source *src, size_t *len);

/* ---- the outline: what the file writes, where ---- */

typedef struct npsoff_source_field {
    const char *keyword;     /* "mass_amount" */
    uint32_t line, end_line; /* lines of its keyword and of its last argument */
    uint32_t occurrence;     /* 0 for the first field of this keyword in its block, ... */
} npsoff_source_field;

typedef struct npsoff_source_block {
    const char *keyword;     /* "defforce" */
    const char *name;        /* its name, or NULL */
    uint32_t line, end_line; /* the keyword's line and the 'defend' line */
    const npsoff_source_field *fields;
    size_t nfields;
} npsoff_source_block;

/* A top-level state statement (setmaterial, settexture, setlight, setlmodel, setthreshold). */
typedef struct npsoff_source_state {
    const char *keyword;
    const char *name; /* the name it refers to (NULL for setthreshold) */
    uint32_t line;
} npsoff_source_state;

/* The blocks and state statements in file order.  Valid while src lives. */
const npsoff_source_block *npsoff_source_blocks(const npsoff_source *src, size_t *count);
const npsoff_source_state *npsoff_source_states(const npsoff_source *src, size_t *count);
/* The block with that keyword and name (NULL name: the first block of that keyword), or NULL. */
const npsoff_source_block *npsoff_source_find_block(const npsoff_source *src, const char *keyword,
                                                    const char *name);
/* The field's last occurrence in the block (what the compiler reads), or NULL. */
const npsoff_source_field *npsoff_source_find_field(const npsoff_source_block *block, const char *keyword);

/* The file's unit factors to SI (metres per length unit, ...): what an SI value is divided by
 * to be written.  order: length, force, mass, time, angle. */
void npsoff_source_units(const npsoff_source *src, double to_si[5]);

/* ---- edits ---- */

/* One argument: a number (SI, converted by the slot's dimension) or a word (yes/no, an enum
 * word such as 'non-deforming' or 'roll', or a name). */
typedef struct npsoff_edit_arg {
    bool is_word;
    double number;
    const char *word;
} npsoff_edit_arg;

/* A field with its arguments, for a new block. */
typedef struct npsoff_edit_field {
    const char *field;
    const npsoff_edit_arg *args;
    size_t nargs;
} npsoff_edit_field;

typedef enum npsoff_edit_kind {
    /* Give block.field these arguments: its tokens are replaced where it stands (its last
     * occurrence; for a repeatable field, occurrence `occurrence`, or a new one when that equals
     * the number there are), or, when absent, a new field is added in its canonical place. */
    NPSOFF_EDIT_SET_FIELD = 0,
    /* Remove the field (every occurrence; for a repeatable field, occurrence `occurrence` only),
     * so the compiler computes or defaults it again.  Absent: nothing to do (NPSOFF_OK). */
    NPSOFF_EDIT_REMOVE_FIELD = 1,
    /* Add a new block with the fields given, in its canonical place.  A named block whose name
     * is taken is NPSOFF_ERR_ARGUMENT. */
    NPSOFF_EDIT_ADD_BLOCK = 2,
    /* Remove the block, with the comment just above it. */
    NPSOFF_EDIT_REMOVE_BLOCK = 3
} npsoff_edit_kind;

typedef struct npsoff_edit {
    npsoff_edit_kind kind;
    const char *block;           /* block keyword: "defphysics", "defforce", ... */
    const char *name;            /* the block's name; NULL for an unnamed block (defphysics) */
    const char *field;           /* SET_FIELD, REMOVE_FIELD */
    uint32_t occurrence;         /* repeatable fields only */
    const npsoff_edit_arg *args; /* SET_FIELD */
    size_t nargs;
    const npsoff_edit_field *fields; /* ADD_BLOCK */
    size_t nfields;
} npsoff_edit;

/* Applies the edits, all against src's text (they may not touch the same field or block
 * twice), and returns the new text in *out (NUL-terminated, *out_len bytes without the NUL;
 * free it with npsoff_edit_free).  SET_FIELD on a block that does not exist adds the block
 * when it is defphysics (a file may leave it out), and is NPSOFF_ERR_NOT_FOUND otherwise.
 * A field, block or argument the language does not have (an unknown keyword, a word where a
 * number goes, the wrong number of arguments, a non-finite number, a name that is not a
 * name) is NPSOFF_ERR_ARGUMENT; why[] (may be NULL) then says what was wrong in a sentence.
 * Nothing else is checked: compile the result to lint it. */
npsoff_status npsoff_source_edit(const npsoff_source *src, const npsoff_edit *edits, size_t nedits,
                                 char **out, size_t *out_len, char *why, size_t nwhy);
void npsoff_edit_free(char *text);

/* What npsoff_source_edit makes of the edits, as one replacement of src's text: bytes
 * [offset, offset + length) of it become bytes[0..nbytes) (NUL-terminated), the smallest span
 * that does it (the edited text is the same bytes outside it; edits that change nothing give
 * length and nbytes 0).  For an editor that changes its own copy of the text in place, so that
 * no new text of the file's size is made (the Mover Tool: a million-polygon text is 131 MB).
 * The same checks and statuses as npsoff_source_edit; free with npsoff_edit_span_free. */
typedef struct npsoff_edit_span {
    size_t offset, length;
    char *bytes;
    size_t nbytes;
} npsoff_edit_span;

npsoff_status npsoff_source_edit_span(const npsoff_source *src, const npsoff_edit *edits, size_t nedits,
                                      npsoff_edit_span *span, char *why, size_t nwhy);
void npsoff_edit_span_free(npsoff_edit_span *span);

/* Numbers are written as npsoff_format_number (npsoff.h) writes them. */

#ifdef __cplusplus
}
#endif
#endif
