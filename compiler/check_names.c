/* check_names.c - definitions and references: every name defined once per kind, every
 * reference resolved, every definition used; one defunits and one defphysics at most. */
#include <string.h>

#include "../common/alloc.h"
#include "check.h"

typedef struct def_entry {
    const char *name;     /* NULL: empty slot */
    const ast_arg *where; /* the name in the definition */
    lang_refkind kind;
    bool used;
} def_entry;

/* Open addressing over (kind, name); the table never fills past half. */
typedef struct def_table {
    def_entry *slots;
    size_t cap, count;
    bool nomem;
} def_table;

static uint64_t hash_name(lang_refkind kind, const char *s) {
    uint64_t h = 1469598103934665603ull ^ (uint64_t)kind;
    for (; *s; s++)
        h = (h ^ (unsigned char)*s) * 1099511628211ull;
    return h;
}

static def_entry *table_find(def_table *t, lang_refkind kind, const char *name) {
    if (!t->cap) return NULL;
    size_t i = (size_t)hash_name(kind, name) & (t->cap - 1);
    while (t->slots[i].name) {
        if (t->slots[i].kind == kind && strcmp(t->slots[i].name, name) == 0) return &t->slots[i];
        i = (i + 1) & (t->cap - 1);
    }
    return NULL;
}

static bool table_grow(def_table *t) {
    size_t ncap = t->cap ? t->cap * 2 : 64;
    def_entry *ns = common_calloc(ncap, sizeof *ns);
    if (!ns) return false;
    for (size_t j = 0; j < t->cap; j++) {
        if (!t->slots[j].name) continue;
        size_t i = (size_t)hash_name(t->slots[j].kind, t->slots[j].name) & (ncap - 1);
        while (ns[i].name)
            i = (i + 1) & (ncap - 1);
        ns[i] = t->slots[j];
    }
    common_free(t->slots);
    t->slots = ns;
    t->cap = ncap;
    return true;
}

/* Adds a definition, or returns the earlier one of the same kind and name. */
static def_entry *table_add(def_table *t, lang_refkind kind, const ast_arg *name, bool *existed) {
    def_entry *e = table_find(t, kind, name->v.text);
    *existed = e != NULL;
    if (e) return e;
    if ((t->count + 1) * 2 > t->cap && !table_grow(t)) {
        t->nomem = true;
        return NULL;
    }
    size_t i = (size_t)hash_name(kind, name->v.text) & (t->cap - 1);
    while (t->slots[i].name)
        i = (i + 1) & (t->cap - 1);
    t->slots[i] = (def_entry){name->v.text, name, kind, false};
    t->count++;
    return &t->slots[i];
}

static lang_refkind kind_defined_by(lang_kw kw) {
    switch (kw) {
    case KW_DEFMATERIAL: return REF_MATERIAL;
    case KW_DEFTEXTURE: return REF_TEXTURE;
    case KW_DEFLIGHT: return REF_LIGHT;
    case KW_DEFLMODEL: return REF_LMODEL;
    case KW_DEFFORCE: return REF_FORCE;
    case KW_DEFCONTROL: return REF_CONTROL;
    default: return REF_NONE;
    }
}

/* Global forces and mappings are named but never referenced: only duplicates matter.  They get
 * kinds of their own past REF_COUNT so their names do not clash with the referable ones. */
enum { KIND_GLOBALFORCE = REF_COUNT, KIND_MAPPING = REF_COUNT + 1 };

static const char *kind_name(int kind) {
    if (kind == KIND_GLOBALFORCE) return "global force";
    if (kind == KIND_MAPPING) return "mapping";
    return lang_ref_name((lang_refkind)kind);
}

static void define(check_ctx *c, def_table *t, int kind, const ast_arg *name) {
    bool existed;
    def_entry *e = table_add(t, (lang_refkind)kind, name, &existed);
    if (!e || !existed) return;
    check_report(c, NPSOFF_RULE_DUPLICATE_DEFINITION, ast_arg_span(name), "%s '%.60s' is defined twice",
                 kind_name(kind), name->v.text);
    npsoff_diags_note(c->sink, c->file->path, ast_arg_span(e->where), "first defined here");
}

/* The defined name of `kind` closest to a misspelled reference, or NULL. */
static const char *closest_def(const def_table *t, lang_refkind kind, const char *word) {
    size_t len = strlen(word);
    unsigned best_d = len <= 3 ? 1 : len <= 6 ? 2 : 3;
    const char *best = NULL;
    for (size_t i = 0; i < t->cap; i++) {
        const def_entry *e = &t->slots[i];
        if (!e->name || e->kind != kind) continue;
        unsigned d = lang_edit_distance(word, len, e->name, strlen(e->name), best_d);
        if (d < best_d || (d == best_d && !best)) {
            if (d <= best_d) {
                best = e->name;
                best_d = d;
            }
        }
    }
    return best;
}

static void reference(check_ctx *c, def_table *t, lang_refkind kind, const ast_arg *name) {
    def_entry *e = table_find(t, kind, name->v.text);
    if (e) {
        e->used = true;
        return;
    }
    check_report(c, NPSOFF_RULE_UNDEFINED_REFERENCE, ast_arg_span(name), "undefined %s '%.60s'",
                 lang_ref_name(kind), name->v.text);
    const char *best = closest_def(t, kind, name->v.text);
    if (best) npsoff_diags_hint(c->sink, "did you mean '%s'?", best);
}

static lang_refkind kind_referenced_by(lang_kw kw) {
    switch (kw) {
    case KW_SETMATERIAL: return REF_MATERIAL;
    case KW_SETTEXTURE: return REF_TEXTURE;
    case KW_SETLIGHT: return REF_LIGHT;
    case KW_SETLMODEL: return REF_LMODEL;
    default: return REF_NONE;
    }
}

/* The first defunits or defphysics block; a second one is a duplicate definition. */
static void single_block(check_ctx *c, const ast_node **first, const ast_node *b) {
    if (!*first) {
        *first = b;
        return;
    }
    check_report(c, NPSOFF_RULE_DUPLICATE_DEFINITION, b->kw_span, "a second '%s' block",
                 lang_kw_spelling(b->kw));
    npsoff_diags_note(c->sink, c->file->path, (*first)->kw_span, "the first '%s' is here",
                      lang_kw_spelling(b->kw));
}

void check_names(check_ctx *c) {
    def_table t = {0};
    const ast_node *units = NULL, *physics = NULL;

    /* Pass 1: definitions.  References may come before definitions, so they wait. */
    for (const ast_node *n = c->file->items; n; n = n->next) {
        if (n->kw == KW_DEFUNITS) single_block(c, &units, n);
        if (n->kw == KW_DEFPHYSICS) single_block(c, &physics, n);
        if (n->kind == NODE_BLOCK) {
            const ast_arg *name = ast_block_name(n);
            if (!name) continue;
            lang_refkind kind = kind_defined_by(n->kw);
            if (kind != REF_NONE)
                define(c, &t, kind, name);
            else if (n->kw == KW_DEFGLOBALFORCE)
                define(c, &t, KIND_GLOBALFORCE, name);
            else if (n->kw == KW_DEFMAPPING)
                define(c, &t, KIND_MAPPING, name);
        } else if (n->kw == KW_DEFTEXTURE && n->ok) {
            define(c, &t, REF_TEXTURE, &n->args[0]);
        }
    }

    /* Pass 2: references. */
    for (const ast_node *n = c->file->items; n; n = n->next) {
        lang_refkind kind = kind_referenced_by(n->kw);
        if (n->kind == NODE_STMT && kind != REF_NONE && n->ok) reference(c, &t, kind, &n->args[0]);
        if (n->kw != KW_DEFMAPPING) continue;
        for (const ast_node *f = n->fields; f; f = f->next) {
            if (!f->ok) continue;
            if (f->kw == KW_OBJECT) reference(c, &t, REF_CONTROL, &f->args[0]);
            if (f->kw == KW_FORCE) reference(c, &t, REF_FORCE, &f->args[0]);
        }
    }

    /* Pass 3: definitions nothing uses, in file order.  Forces act without being named. */
    for (const ast_node *n = c->file->items; n; n = n->next) {
        const ast_arg *name = NULL;
        if (n->kind == NODE_BLOCK)
            name = ast_block_name(n);
        else if (n->kw == KW_DEFTEXTURE && n->ok)
            name = &n->args[0];
        lang_refkind kind = kind_defined_by(n->kw);
        if (!name || kind == REF_NONE || kind == REF_FORCE) continue;
        def_entry *e = table_find(&t, kind, name->v.text);
        if (e && !e->used && e->where == name)
            check_report(c, NPSOFF_RULE_UNUSED_DEFINITION, ast_arg_span(name), "%s '%.60s' is never used",
                         lang_ref_name(kind), name->v.text);
    }

    /* A file of nothing but comments and white space is [empty-object] (compile.c): that its units
     * are missing is no news.  (One with nothing but errors still hears of its units.) */
    bool empty = c->file->nitems == 0 && npsoff_diags_errors(c->sink) == c->errors_at_start;
    if (!units && !empty) {
        npsoff_span whole = {0, 0, 0, 0};
        check_report(
            c, NPSOFF_RULE_MISSING_UNITS, whole,
            "no 'defunits' block: SI units (meters, newtons, kilograms, degrees, seconds) are assumed");
    }
    if (t.nomem) c->nomem = true;
    common_free(t.slots);
}
