/* lang.c - the keyword, field and dimension tables, built from the .def lists. */
#include "lang.h"

#include <string.h>
#include <threads.h>

typedef struct kwinfo {
    const char *spelling;
    lang_kwclass cls;
} kwinfo;

static const kwinfo keywords[KW_COUNT] = {
    [KW_NONE] = {"", KWC_FIELD},
#define KEYWORD(id, spelling, cls) [KW_##id] = {spelling, KWC_##cls},
#include "keywords.def"
#undef KEYWORD
};

static const struct {
    char letter;
    const char *name;
    signed char exp[BASE_COUNT];
} dims[DIM_COUNT] = {
#define DIM(id, letter, name, l, f, m, t, a) [DIM_##id] = {letter, name, {l, f, m, t, a}},
#include "dims.def"
#undef DIM
};

/* The default text of a field whose default is a number of defaults.def: the numbers as
 * written there, then the unit (fields.def says DEFAULT_TEXT(name)). */
#define DEFAULT(name, value, unit, doc) static const char default_text_##name[] = #value unit;
#define DEFAULT3(name, x, y, z, unit, doc) static const char default_text_##name[] = #x " " #y " " #z unit;
#define DEFAULT4(name, x, y, z, w, unit, doc)                                                                \
    static const char default_text_##name[] = #x " " #y " " #z " " #w unit;
#include "npsoff/defaults.def"
#undef DEFAULT
#undef DEFAULT3
#undef DEFAULT4
#define DEFAULT_TEXT(name) default_text_##name

#define NAME_NONE_ NAME_NONE
static const lang_block blocks[] = {
#define BLOCKDEF(kw, name, doc) {KW_##kw, name, doc},
#define FIELD(ctx, kw, need, shape, def, doc)
#include "fields.def"
#undef FIELD
#undef BLOCKDEF
};

/* A need word of fields.def is two members of lang_field: required, then repeatable. */
#define NEED_REQ true, false
#define NEED_OPT false, false
#define NEED_MULTI false, true
static lang_field fields[] = {
#define BLOCKDEF(kw, name, doc)
#define FIELD(ctx, kw, need, shape, def, doc)                                                                \
    {KW_##ctx, KW_##kw, NEED_##need, shape, def, doc, 0, {{0}}, false},
#include "fields.def"
#undef FIELD
#undef BLOCKDEF
};
#undef NEED_REQ
#undef NEED_OPT
#undef NEED_MULTI

enum { NFIELDS = sizeof fields / sizeof fields[0], NBLOCKS = sizeof blocks / sizeof blocks[0] };

/* Keywords by hash of their spelling, for the lexer: one probe on average.  Open addressing
 * in a table four times the keyword count. */
enum { KW_HASH = 512 };
static lang_kw kw_hash[KW_HASH];
/* Fields by (context, keyword): the shape checker asks once per statement. */
static const lang_field *field_index[KW_COUNT][KW_COUNT];
static once_flag init_once = ONCE_FLAG_INIT;

static unsigned hash_word(const char *s, size_t len) {
    unsigned h = 2166136261u;
    for (size_t i = 0; i < len; i++)
        h = (h ^ (unsigned char)s[i]) * 16777619u;
    return h & (KW_HASH - 1);
}

static int dim_of_letter(char c) {
    for (int d = 0; d < DIM_COUNT; d++)
        if (dims[d].letter == c) return d;
    return -1;
}

static lang_refkind ref_of(const char *s, size_t n) {
    static const char *names[REF_COUNT] = {"",      "name",   "material", "texture",
                                           "light", "lmodel", "force",    "control"};
    for (int r = 1; r < REF_COUNT; r++)
        if (strlen(names[r]) == n && memcmp(names[r], s, n) == 0) return (lang_refkind)r;
    return REF_NONE;
}

static lang_base base_of(const char *s, size_t n) {
    for (int b = 0; b < BASE_COUNT; b++)
        if (strlen(lang_base_name((lang_base)b)) == n && memcmp(lang_base_name((lang_base)b), s, n) == 0)
            return (lang_base)b;
    return BASE_COUNT;
}

/* Word lists ({a|b}, =word) point into this pool; fields.def is small, so it never fills. */
static char word_pool[2048];
static size_t word_used;

static const char *pool_word(const char *s, size_t n) {
    if (word_used + n + 1 > sizeof word_pool) return "";
    char *p = word_pool + word_used;
    memcpy(p, s, n);
    p[n] = '\0';
    word_used += n + 1;
    return p;
}

static void add_slot(lang_field *f, lang_slot slot) {
    if (f->nslots < LANG_MAX_SLOTS) f->slots[f->nslots++] = slot;
}

/* Turns a shape string from fields.def into slots (the notation is described there). */
static void parse_shape(lang_field *f) {
    const char *p = f->shape;
    while (*p) {
        while (*p == ' ')
            p++;
        const char *start = p;
        while (*p && *p != ' ')
            p++;
        size_t n = (size_t)(p - start);
        if (n == 0) break;
        lang_slot slot;
        memset(&slot, 0, sizeof slot);
        if (start[0] == '@') {
            slot.kind = SLOT_REF;
            slot.ref = ref_of(start + 1, n - 1);
            add_slot(f, slot);
        } else if (start[0] == '$') {
            slot.kind = SLOT_UNIT;
            slot.base = base_of(start + 1, n - 1);
            add_slot(f, slot);
        } else if (start[0] == '?' && n == 1) {
            slot.kind = SLOT_BOOL;
            add_slot(f, slot);
        } else if (start[0] == '"' && n == 1) {
            slot.kind = SLOT_STRING;
            add_slot(f, slot);
        } else if (start[0] == '=') {
            slot.kind = SLOT_LITERAL;
            slot.nwords = 1;
            slot.words[0] = pool_word(start + 1, n - 1);
            add_slot(f, slot);
        } else if (start[0] == '{') {
            slot.kind = SLOT_ENUM;
            const char *w = start + 1, *end = start + n - 1;
            while (w < end && slot.nwords < LANG_MAX_WORDS) {
                const char *bar = w;
                while (bar < end && *bar != '|')
                    bar++;
                slot.words[slot.nwords++] = pool_word(w, (size_t)(bar - w));
                w = bar + 1;
            }
            add_slot(f, slot);
        } else if (start[0] == '*') {
            static const struct {
                const char *name;
                lang_slotkind kind;
            } lists[] = {
                {"poly", SLOT_POLY}, {"line", SLOT_LINE}, {"verts", SLOT_VERTS}, {"faces", SLOT_FACES}};
            for (size_t i = 0; i < sizeof lists / sizeof lists[0]; i++)
                if (strlen(lists[i].name) == n - 1 && memcmp(lists[i].name, start + 1, n - 1) == 0)
                    slot.kind = lists[i].kind;
            slot.dim = DIM_LENGTH;
            add_slot(f, slot);
            f->variadic = true;
        } else {
            for (size_t i = 0; i < n; i++) {
                int d = dim_of_letter(start[i]);
                lang_slot num;
                memset(&num, 0, sizeof num);
                num.kind = d == DIM_WHOLE ? SLOT_COUNT : SLOT_NUMBER;
                num.dim = d < 0 ? DIM_NONE : (lang_dim)d;
                add_slot(f, num);
            }
        }
    }
}

static void init_tables(void) {
    for (int k = 1; k < KW_COUNT; k++) {
        const char *sp = keywords[k].spelling;
        unsigned h = hash_word(sp, strlen(sp));
        while (kw_hash[h] != KW_NONE)
            h = (h + 1) & (KW_HASH - 1);
        kw_hash[h] = (lang_kw)k;
    }
    for (size_t i = 0; i < NFIELDS; i++) {
        parse_shape(&fields[i]);
        field_index[fields[i].ctx][fields[i].kw] = &fields[i];
    }
}

static void ensure_init(void) { call_once(&init_once, init_tables); }

lang_kw lang_keyword(const char *s, size_t len) {
    ensure_init();
    for (unsigned h = hash_word(s, len); kw_hash[h] != KW_NONE; h = (h + 1) & (KW_HASH - 1)) {
        const char *k = keywords[kw_hash[h]].spelling;
        if (strncmp(k, s, len) == 0 && k[len] == '\0') return kw_hash[h];
    }
    return KW_NONE;
}

const char *lang_kw_spelling(lang_kw kw) { return (unsigned)kw < KW_COUNT ? keywords[kw].spelling : ""; }
lang_kwclass lang_kw_class(lang_kw kw) { return (unsigned)kw < KW_COUNT ? keywords[kw].cls : KWC_FIELD; }

const lang_field *lang_field_find(lang_kw ctx, lang_kw kw) {
    ensure_init();
    return (unsigned)ctx < KW_COUNT && (unsigned)kw < KW_COUNT ? field_index[ctx][kw] : NULL;
}

const lang_field *lang_fields(size_t *count) {
    ensure_init();
    *count = NFIELDS;
    return fields;
}

const lang_block *lang_block_find(lang_kw kw) {
    for (size_t i = 0; i < NBLOCKS; i++)
        if (blocks[i].kw == kw) return &blocks[i];
    return NULL;
}

const lang_block *lang_blocks(size_t *count) {
    *count = NBLOCKS;
    return blocks;
}

const char *lang_dim_name(lang_dim d) { return (unsigned)d < DIM_COUNT ? dims[d].name : ""; }
char lang_dim_letter(lang_dim d) { return (unsigned)d < DIM_COUNT ? dims[d].letter : '?'; }
int lang_dim_exponent(lang_dim d, lang_base b) {
    return (unsigned)d < DIM_COUNT && (unsigned)b < BASE_COUNT ? dims[d].exp[b] : 0;
}
const char *lang_base_name(lang_base b) {
    static const char *names[BASE_COUNT] = {"length", "force", "mass", "time", "angle"};
    return (unsigned)b < BASE_COUNT ? names[b] : "";
}
const char *const lang_angle_units[6] = {"degrees", "degree", "deg", "radians", "radian", "rad"};

const char *lang_angle_unit(const char *word) {
    for (int i = 0; i < 6; i++)
        if (strcmp(word, lang_angle_units[i]) == 0) return lang_angle_units[i < 3 ? 0 : 3];
    return NULL;
}

const char *lang_angle_suggest(const char *word) {
    size_t len = strlen(word);
    for (int i = 0; i < 6; i++) {
        const char *w = lang_angle_units[i];
        if (strlen(w) != len) continue;
        size_t k = 0;
        while (k < len && (word[k] | 0x20) == w[k])
            k++;
        if (k == len) return w; /* "Degrees", "RAD" */
    }
    /* Only the long spellings: 'grad' is a unit of its own, one edit from 'rad'. */
    if (len < 5) return NULL;
    const char *best = NULL;
    unsigned best_d = 3;
    for (int i = 0; i < 6; i++) {
        const char *w = lang_angle_units[i];
        if (strlen(w) < 5) continue;
        unsigned d = lang_edit_distance(word, len, w, strlen(w), 2);
        if (d < best_d) best = w, best_d = d;
    }
    return best;
}

const char *lang_si_word(lang_base base) {
    static const char *const words[BASE_COUNT] = {"meters", "newtons", "kilograms", "seconds", "radians"};
    return (unsigned)base < BASE_COUNT ? words[base] : "";
}

bool lang_unit_word_ok(const char *w) {
    if (!((w[0] >= 'A' && w[0] <= 'Z') || (w[0] >= 'a' && w[0] <= 'z'))) return false;
    for (const char *p = w; *p; p++)
        if (!((*p >= 'A' && *p <= 'Z') || (*p >= 'a' && *p <= 'z') || (*p >= '0' && *p <= '9') || *p == '_'))
            return false;
    return true;
}

const char *lang_ref_name(lang_refkind r) {
    static const char *names[REF_COUNT] = {"",      "name",        "material", "texture",
                                           "light", "light model", "force",    "control"};
    return (unsigned)r < REF_COUNT ? names[r] : "";
}

unsigned lang_edit_distance(const char *a, size_t alen, const char *b, size_t blen, unsigned cap) {
    if (alen > 64 || blen > 64) return cap + 1;
    if ((alen > blen ? alen - blen : blen - alen) > cap) return cap + 1;
    unsigned row[65];
    for (size_t j = 0; j <= blen; j++)
        row[j] = (unsigned)j;
    for (size_t i = 1; i <= alen; i++) {
        unsigned diag = row[0], best;
        row[0] = (unsigned)i;
        best = row[0];
        for (size_t j = 1; j <= blen; j++) {
            unsigned up = row[j];
            unsigned cost = a[i - 1] == b[j - 1] ? 0 : 1;
            unsigned v = diag + cost;
            if (up + 1 < v) v = up + 1;
            if (row[j - 1] + 1 < v) v = row[j - 1] + 1;
            row[j] = v;
            diag = up;
            if (v < best) best = v;
        }
        if (best > cap) return cap + 1;
    }
    return row[blen] > cap ? cap + 1 : row[blen];
}
