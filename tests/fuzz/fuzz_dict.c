/* fuzz_dict.c - writes the libFuzzer dictionary of the text fuzz targets, from the language
 * tables the scanner and shape checker use, so the fuzzers always know every word the
 * language has.  Built and run by `make` before every text fuzzer (see docs/fuzzing.md).
 *   usage: fuzz_dict OUT.dict
 * What goes in:
 *   - every keyword of lang/keywords.def;
 *   - every word a field's shape in lang/fields.def names ({a|b|c} and =word), and yes/no;
 *   - one whole statement per field (its keyword and an argument of the right kind for each
 *     slot: a number, a count, a name, a unit of the right quantity...), one line per block
 *     opener, and 'defend': entries a mutation can drop in to make a new well-formed file;
 *   - the unit words of compiler/units.c (the SI word and the common words of each quantity);
 *   - the punctuation and number forms the scanner treats specially (grammar/lexer.l), and
 *     the words that make the front end sniff another format.
 * lang/dims.def and include/npsoff/rules.def hold no word an input can contain (dimension
 * letters are the notation of shapes; rule names are only read from the command line): they
 * are read to check that every letter of every shape is a dimension, since lang.c would read
 * an unknown letter as a dimensionless number without a word.
 * Guards: the .def lists are expanded here with this file's own macros, so a change in their
 * arity fails the build; and every list must agree, entry for entry, with the tables lang.c
 * builds from them (keyword spellings and classes, field shapes and their parsed slots).
 * Anything that does not agree is an error that names the entry: the build stops. */
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lang.h"
#include "npsoff/diag.h"
#include "units.h"

static int failures;

static void fail(const char *fmt, const char *a, const char *b) {
    fprintf(stderr, "fuzz_dict: ");
    fprintf(stderr, fmt, a, b);
    fputc('\n', stderr);
    failures++;
}

/* ---- the .def lists, expanded with our own macros ---- */

static const struct {
    const char *spelling;
    const char *cls;
} def_keywords[] = {
#define KEYWORD(id, spelling, cls) {spelling, #cls},
#include "keywords.def"
#undef KEYWORD
};

static const struct {
    const char *ctx, *kw, *shape;
} def_fields[] = {
#define BLOCKDEF(kw, name, doc)
#define FIELD(ctx, kw, need, shape, def, doc) {#ctx, #kw, shape},
#include "fields.def"
#undef FIELD
#undef BLOCKDEF
};

static const char def_dim_letters[] = {
#define DIM(id, letter, name, l, f, m, t, a) letter,
#include "dims.def"
#undef DIM
    '\0'};

/* Rule names are kebab-case words; read only to count them against the library's table. */
static const char *const def_rules[] = {
#define RULE(id, name, sev, summary) name,
#include "npsoff/rules.def"
#undef RULE
};

#define COUNT(a) (sizeof(a) / sizeof(a)[0])

/* ---- the dictionary ---- */

enum { MAX_ENTRIES = 1024, MAX_WORD = 64 /* libFuzzer ignores longer entries */ };
static char *entries[MAX_ENTRIES];
static size_t nentries;

static void add(const char *word) {
    size_t n = strlen(word);
    if (n == 0 || n > MAX_WORD) {
        fail("entry '%s' is empty or longer than libFuzzer takes%s", word, "");
        return;
    }
    for (size_t i = 0; i < nentries; i++)
        if (strcmp(entries[i], word) == 0) return;
    if (nentries == MAX_ENTRIES) {
        fail("more than %s entries%s", "1024", "");
        return;
    }
    entries[nentries] = malloc(n + 1);
    if (!entries[nentries]) {
        fail("out of memory%s%s", "", "");
        return;
    }
    memcpy(entries[nentries++], word, n + 1);
}

/* A token the scanner reads as a name: [A-Za-z_][A-Za-z0-9_.-]*. */
static bool name_token(const char *w) {
    if (!((*w >= 'A' && *w <= 'Z') || (*w >= 'a' && *w <= 'z') || *w == '_')) return false;
    for (const char *p = w + 1; *p; p++)
        if (!((*p >= 'A' && *p <= 'Z') || (*p >= 'a' && *p <= 'z') || (*p >= '0' && *p <= '9') || *p == '_' ||
              *p == '.' || *p == '-'))
            return false;
    return true;
}

static void add_name(const char *word, const char *from) {
    if (!name_token(word)) fail("'%s' (%s) is not a word the scanner reads as one token", word, from);
    add(word);
}

/* An argument of the slot's kind, as a file would write it. */
static const char *sample(const lang_slot *s) {
    switch (s->kind) {
    case SLOT_NUMBER: return s->dim == DIM_NONE ? "0.5" : "1";
    case SLOT_COUNT: return "1";
    case SLOT_REF: return "a";
    case SLOT_UNIT: return lang_si_word(s->base);
    case SLOT_BOOL: return "yes";
    case SLOT_STRING: return "\"a\"";
    case SLOT_ENUM:
    case SLOT_LITERAL: return s->words[0];
    case SLOT_POLY: return "0 0 1 3 0 0 0 1 0 0 0 1 0";
    case SLOT_LINE: return "2 0 0 0 1 0 0";
    case SLOT_VERTS: return "3 0 0 0 1 0 0 0 1 0";
    case SLOT_FACES: return "1 3 0 1 2";
    }
    return "";
}

/* Every slot lang.c made of a shape must be one it understood. */
static void check_slots(const lang_field *f, const char *where) {
    for (const char *p = f->shape; *p; p++) {
        /* A run of dimension letters: every one must be in dims.def. */
        if (p == f->shape || p[-1] == ' ') {
            const char *end = strchr(p, ' ');
            size_t n = end ? (size_t)(end - p) : strlen(p);
            if (strchr("@$?\"={*", *p)) continue;
            for (size_t i = 0; i < n; i++) {
                char letter[2] = {p[i], '\0'};
                if (!strchr(def_dim_letters, p[i]))
                    fail("the shape of %s has '%s', which dims.def does not define", where, letter);
            }
        }
    }
    for (uint8_t i = 0; i < f->nslots; i++) {
        const lang_slot *s = &f->slots[i];
        if (s->kind == SLOT_REF && s->ref == REF_NONE)
            fail("the shape of %s names an unknown @kind%s", where, "");
        if (s->kind == SLOT_UNIT && s->base == BASE_COUNT)
            fail("the shape of %s names an unknown $quantity%s", where, "");
        if ((s->kind == SLOT_ENUM || s->kind == SLOT_LITERAL) && s->nwords == 0)
            fail("the shape of %s has an empty word list%s", where, "");
        for (uint8_t w = 0; w < s->nwords; w++)
            add_name(s->words[w], where);
    }
    if (f->nslots == LANG_MAX_SLOTS)
        fail("the shape of %s may have more slots than lang.c keeps%s", where, "");
}

int main(int argc, char **argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: fuzz_dict OUT.dict\n");
        return 2;
    }

    /* Keywords: the list, and lang.c's table built from it, entry for entry. */
    if (COUNT(def_keywords) != (size_t)KW_COUNT - 1)
        fail("keywords.def and lang.h disagree on the count%s%s", "", "");
    static const char *const class_names[] = {"BLOCK", "TOP", "FIELD", "END"};
    for (size_t i = 0; i < COUNT(def_keywords); i++) {
        lang_kw kw = (lang_kw)(i + 1);
        const char *sp = def_keywords[i].spelling;
        if (strcmp(lang_kw_spelling(kw), sp) != 0 || lang_keyword(sp, strlen(sp)) != kw)
            fail("keyword '%s' is not what lang.c knows as '%s'", sp, lang_kw_spelling(kw));
        if (strcmp(class_names[lang_kw_class(kw)], def_keywords[i].cls) != 0)
            fail("keyword '%s' has class %s in keywords.def and another in lang.c", sp, def_keywords[i].cls);
        add_name(sp, "keywords.def");
    }

    /* Fields: the list against lang.c's, then their words and a whole statement each. */
    size_t nfields = 0;
    const lang_field *fields = lang_fields(&nfields);
    if (nfields != COUNT(def_fields) || nfields == 0)
        fail("fields.def and lang.c disagree on the field count%s%s", "", "");
    for (size_t i = 0; i < nfields && i < COUNT(def_fields); i++) {
        const lang_field *f = &fields[i];
        char where[128];
        snprintf(where, sizeof where, "%s in %s", def_fields[i].kw, def_fields[i].ctx);
        if (strcmp(f->shape, def_fields[i].shape) != 0)
            fail("the shape of %s differs in lang.c%s", where, "");
        check_slots(f, where);
        char stmt[4 * MAX_WORD];
        int n = snprintf(stmt, sizeof stmt, "%s", lang_kw_spelling(f->kw));
        for (uint8_t s = 0; s < f->nslots && n > 0 && (size_t)n < sizeof stmt; s++)
            n += snprintf(stmt + n, sizeof stmt - (size_t)n, " %s", sample(&f->slots[s]));
        if (n > 0 && (size_t)n + 1 < sizeof stmt) {
            stmt[n++] = '\n';
            stmt[n] = '\0';
            if ((size_t)n <= MAX_WORD) add(stmt);
        }
    }
    size_t nblocks = 0;
    const lang_block *blocks = lang_blocks(&nblocks);
    for (size_t i = 0; i < nblocks; i++) {
        char line[MAX_WORD + 1];
        snprintf(line, sizeof line, "%s%s\n", lang_kw_spelling(blocks[i].kw),
                 blocks[i].name == NAME_REQUIRED ? " a" : "");
        add(line);
    }
    add("defend\n");
    add_name("yes", "a ? slot");
    add_name("no", "a ? slot");

    /* Unit words. */
    for (int b = 0; b < BASE_COUNT; b++) {
        add_name(lang_si_word((lang_base)b), "lang_si_word");
        size_t n = 0;
        const char *const *words = units_common_words((lang_base)b, &n);
        if (n == 0) fail("no common unit words for %s%s", lang_base_name((lang_base)b), "");
        for (size_t i = 0; i < n; i++)
            add_name(words[i], "units_common_words");
    }

    /* Rules: no word of the input, but a count that must agree. */
    if (COUNT(def_rules) != (size_t)NPSOFF_RULE_COUNT)
        fail("rules.def and diag.h disagree on the count%s%s", "", "");

    /* The scanner's punctuation and number forms (grammar/lexer.l), and the sniffer's words. */
    static const char *const lexical[] = {
        "/*",   "*/",  "\"",     "\n",   "\r\n",     " ",     "\t",    "\xEF\xBB\xBF", /* comments, strings,
                                                                                          spacing, a BOM */
        "-",    "+",   ".",      "e",    "E",        "e-",    "e+", /* signs, points, exponents */
        "0",    "1",   "-1",     "0.5",  "-0",       "1e308", "1e309", "1e-400",       "4294967296",
        "0x10", "OFF", "BINARY", "type", "geometry", "from", /* Geomview OFF, DEC OFF and NFF headers */
    };
    for (size_t i = 0; i < COUNT(lexical); i++)
        add(lexical[i]);

    if (failures) {
        fprintf(stderr, "fuzz_dict: %d problem%s; no dictionary written\n", failures,
                failures == 1 ? "" : "s");
        return 1;
    }
    FILE *fp = fopen(argv[1], "w");
    if (!fp) {
        perror(argv[1]);
        return 1;
    }
    fprintf(fp,
            "# The libFuzzer dictionary of the NPSOFF text fuzz targets, written by tests/fuzz/fuzz_dict.c\n"
            "# from lang/keywords.def, lang/fields.def, lang/lang.c and compiler/units.c: do not edit.\n"
            "# %zu entries.\n",
            nentries);
    for (size_t i = 0; i < nentries; i++) {
        fputc('"', fp);
        for (const unsigned char *p = (const unsigned char *)entries[i]; *p; p++) {
            if (*p == '"' || *p == '\\')
                fprintf(fp, "\\%c", *p);
            else if (*p >= 0x20 && *p < 0x7f)
                fputc(*p, fp);
            else
                fprintf(fp, "\\x%02X", *p);
        }
        fputs("\"\n", fp);
        free(entries[i]);
    }
    if (fclose(fp) != 0) {
        perror(argv[1]);
        return 1;
    }
    return 0;
}
