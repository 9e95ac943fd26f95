/* lang.h - the NPSOFF vocabulary as data: keywords, fields, shapes and dimensions.
 * Everything here is generated from keywords.def, fields.def and dims.def. */
#ifndef OFFC_LANG_H
#define OFFC_LANG_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

typedef enum lang_kw {
    KW_NONE = 0,
#define KEYWORD(id, spelling, cls) KW_##id,
#include "keywords.def"
#undef KEYWORD
    KW_COUNT
} lang_kw;

/* A pseudo-context for statements outside any block. */
#define KW_TOP KW_NONE

typedef enum lang_kwclass { KWC_BLOCK, KWC_TOP, KWC_FIELD, KWC_END } lang_kwclass;

typedef enum lang_dim {
#define DIM(id, letter, name, l, f, m, t, a) DIM_##id,
#include "dims.def"
#undef DIM
    DIM_COUNT
} lang_dim;

/* The base quantities a file declares units for, in the order dims.def gives exponents. */
typedef enum lang_base { BASE_LENGTH, BASE_FORCE, BASE_MASS, BASE_TIME, BASE_ANGLE, BASE_COUNT } lang_base;

typedef enum lang_name_rule { NAME_NONE, NAME_OPTIONAL, NAME_REQUIRED } lang_name_rule;

/* What kind of definition a name refers to (the @kind of a shape). */
typedef enum lang_refkind {
    REF_NONE,
    REF_NAME, /* a new name being defined (deftexture's first argument) */
    REF_MATERIAL,
    REF_TEXTURE,
    REF_LIGHT,
    REF_LMODEL,
    REF_FORCE,
    REF_CONTROL,
    REF_COUNT
} lang_refkind;

typedef enum lang_slotkind {
    SLOT_NUMBER,  /* dim says which dimension */
    SLOT_COUNT,   /* a whole number */
    SLOT_REF,     /* a name: ref says of what */
    SLOT_UNIT,    /* a unit word: base says for which base quantity */
    SLOT_BOOL,    /* yes or no */
    SLOT_STRING,  /* a quoted string */
    SLOT_ENUM,    /* one of words[] */
    SLOT_LITERAL, /* exactly words[0] */
    SLOT_POLY,    /* normal (3), count n, n vertices */
    SLOT_LINE,    /* count n, n vertices */
    SLOT_VERTS,   /* count n, n vertices */
    SLOT_FACES    /* count m, then m times: size k, k indices */
} lang_slotkind;

enum { LANG_MAX_SLOTS = 12, LANG_MAX_WORDS = 8 };

typedef struct lang_slot {
    lang_slotkind kind;
    lang_dim dim;
    lang_refkind ref;
    lang_base base;
    uint8_t nwords;
    const char *words[LANG_MAX_WORDS];
} lang_slot;

typedef struct lang_field {
    lang_kw ctx; /* block keyword, or KW_TOP */
    lang_kw kw;
    bool required;
    bool repeatable;   /* MULTI: every occurrence counts, in order (no repeated-field) */
    const char *shape; /* as written in fields.def */
    const char *default_text;
    const char *doc;
    uint8_t nslots;
    lang_slot slots[LANG_MAX_SLOTS];
    bool variadic; /* the last slot is one of the variable-length lists */
} lang_field;

typedef struct lang_block {
    lang_kw kw;
    lang_name_rule name;
    const char *doc;
} lang_block;

/* Keyword lookup by spelling; KW_NONE when the word is not a keyword. */
lang_kw lang_keyword(const char *s, size_t len);
const char *lang_kw_spelling(lang_kw kw);
lang_kwclass lang_kw_class(lang_kw kw);

/* The field `kw` in block `ctx` (KW_TOP for top-level statements), or NULL. */
const lang_field *lang_field_find(lang_kw ctx, lang_kw kw);
/* All fields, in fields.def order. */
const lang_field *lang_fields(size_t *count);
const lang_block *lang_block_find(lang_kw kw);
const lang_block *lang_blocks(size_t *count);

const char *lang_dim_name(lang_dim dim);
char lang_dim_letter(lang_dim dim);
/* The exponent of base quantity `b` in dimension `dim`. */
int lang_dim_exponent(lang_dim dim, lang_base b);
const char *lang_base_name(lang_base b);
const char *lang_ref_name(lang_refkind ref); /* "material", "force", ... */

/* The SI unit word offc writes for a base quantity: "meters", "newtons", "kilograms",
 * "seconds", "radians". */
const char *lang_si_word(lang_base b);
/* The lexical rule for a unit word: letters, digits and underscores, starting with a letter.
 * (UDUNITS-2 alone would take 'm)' as meters.) */
bool lang_unit_word_ok(const char *w);

/* The angle units a file may declare: "degrees" for degrees, degree or deg, "radians" for
 * radians, radian or rad; NULL for any other word (nothing else is an angle unit here:
 * UDUNITS-2 takes the radian as dimensionless).  lang_angle_units lists the six, each plural
 * first, for messages and suggestions. */
const char *lang_angle_unit(const char *word);
extern const char *const lang_angle_units[6];
/* The accepted angle word closest to a misspelt one (a change of case, or at most two edits
 * from a long spelling), or NULL. */
const char *lang_angle_suggest(const char *word);

/* Levenshtein distance, capped: returns cap + 1 as soon as the distance exceeds cap. */
unsigned lang_edit_distance(const char *a, size_t alen, const char *b, size_t blen, unsigned cap);

#endif
