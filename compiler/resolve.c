/* resolve.c - what a file's units mean: each word of defunits resolved (UDUNITS-2 past the
 * built-in SI spellings) to the SI factor of its base quantity, or reported as unknown, of the
 * wrong dimension, or uncheckable for want of the database; and the angle unit the lint
 * passes judge angles in.  The passes and lowering read the result; none computes it. */
#include <math.h>
#include <string.h>

#include "convert.h"
#include "resolve.h"
#include "units.h"

/* What to write instead, for the classic mixups: a pound is a mass, a pound-force a force. */
static void wrong_kind_hint(check_ctx *c, const char *word, lang_base want) {
    static const struct {
        const char *word;
        lang_base want;
        const char *hint;
    } fixes[] = {
        {"pound", BASE_FORCE, "use 'lbf' (pound-force)"},
        {"pounds", BASE_FORCE, "use 'lbf' (pound-force)"},
        {"lb", BASE_FORCE, "use 'lbf' (pound-force)"},
        {"lbs", BASE_FORCE, "use 'lbf' (pound-force)"},
        {"lbf", BASE_MASS, "use 'lb' (the pound of mass)"},
        {"pound_force", BASE_MASS, "use 'lb' (the pound of mass)"},
        {"newton", BASE_MASS, "use 'kilograms'"},
        {"newtons", BASE_MASS, "use 'kilograms'"},
        {"N", BASE_MASS, "use 'kilograms'"},
        {"kgf", BASE_MASS, "use 'kilograms'"},
        {"kilos", BASE_FORCE, "use 'kgf' (kilogram-force) or 'newtons'"},
    };
    for (size_t i = 0; i < sizeof fixes / sizeof *fixes; i++)
        if (fixes[i].want == want && strcmp(word, fixes[i].word) == 0) {
            npsoff_diags_hint(c->sink, "%s", fixes[i].hint);
            return;
        }
    size_t n;
    const char *const *words = units_common_words(want, &n);
    if (n >= 2)
        npsoff_diags_hint(c->sink, "use a unit of %s, such as '%s' or '%s'", lang_base_name(want), words[0],
                          words[1]);
    else if (n == 1)
        npsoff_diags_hint(c->sink, "use a unit of %s, such as '%s'", lang_base_name(want), words[0]);
}

/* One unit field; returns true when the word resolved.  *db_reported keeps a missing database
 * to one error per file, however many words needed it. */
static bool resolve_unit_field(check_ctx *c, file_units *u, const ast_node *f, lang_base base,
                               bool *db_reported) {
    const ast_arg *a = &f->args[0];
    const char *word = a->v.text, *field = lang_kw_spelling(f->kw);
    units_result r;
    switch (units_resolve(word, base, &r)) {
    case UNITS_OK: u->base_to_si[base] = r.to_si; return true;
    case UNITS_UNKNOWN: {
        check_report(c, NPSOFF_RULE_UNKNOWN_UNIT, ast_arg_span(a), "unknown unit '%.60s'", word);
        const char *best = units_suggest(word, base);
        if (best) npsoff_diags_hint(c->sink, "did you mean '%s'?", best);
        return false;
    }
    case UNITS_WRONG_KIND:
        if (strcmp(r.actual, "something else") == 0)
            check_report(
                c, NPSOFF_RULE_UNIT_DIMENSION, ast_arg_span(a),
                "'%.60s' is not a unit of length, force, mass, time or angle, and '%s' needs a unit of %s",
                word, field, lang_base_name(base));
        else
            check_report(c, NPSOFF_RULE_UNIT_DIMENSION, ast_arg_span(a),
                         "'%.60s' is a unit of %s, but '%s' needs a unit of %s", word, r.actual, field,
                         lang_base_name(base));
        wrong_kind_hint(c, word, base);
        return false;
    case UNITS_MALFORMED: /* the shape checker rejects these first; kept for other callers */
        check_report(c, NPSOFF_RULE_BAD_UNIT, ast_arg_span(a), "malformed unit '%.60s'", word);
        return false;
    case UNITS_NO_DATABASE:
        if (*db_reported) return false;
        check_report(c, NPSOFF_RULE_NO_UNIT_DATABASE, ast_arg_span(a),
                     "cannot check unit '%.60s': cannot read the UDUNITS-2 database %s", word, r.detail);
        npsoff_diags_hint(
            c->sink,
            "install libudunits2-data, set UDUNITS2_XML_PATH to udunits2.xml, or write the unit in "
            "SI ('%s')",
            lang_si_word(base));
        *db_reported = true;
        return false;
    case UNITS_NOMEM: c->nomem = true; return false;
    }
    return false;
}

void resolve_units(check_ctx *c, file_units *u) {
    conv_defaults(u->base_to_si);
    u->angle_to_degrees = 1.0;
    /* No defunits: the defaults stand (check_names warns).  A second block is check_names's
     * duplicate: its words are checked too, so fixing the duplicate reveals nothing new, but
     * only the first block's units count, as they do for the angle. */
    bool db_reported = false, first = true;
    double first_block[BASE_COUNT];
    for (const ast_node *n = c->file->items; n; n = n->next) {
        if (n->kind != NODE_BLOCK || n->kw != KW_DEFUNITS) continue;
        /* Every occurrence is checked; the last one that resolves wins, as repeated fields do. */
        for (const ast_node *f = n->fields; f; f = f->next) {
            if (!f->ok || f->nargs < 1 || f->args[0].kind != ARG_NAME)
                continue; /* the shape checker said why */
            const lang_field *field = lang_field_find(KW_DEFUNITS, f->kw);
            if (!field || field->nslots < 1 || field->slots[0].kind != SLOT_UNIT) continue;
            resolve_unit_field(c, u, f, field->slots[0].base, &db_reported);
        }
        if (first) memcpy(first_block, u->base_to_si, sizeof first_block);
        first = false;
    }
    if (!first) memcpy(u->base_to_si, first_block, sizeof first_block);
    /* Angles are judged in degrees; a first defunits that says radians scales them. */
    const ast_node *units = NULL;
    for (const ast_node *n = c->file->items; n && !units; n = n->next)
        if (n->kw == KW_DEFUNITS) units = n;
    if (units) {
        const ast_node *angle = ast_block_field(units, KW_ANGLE);
        const char *unit = angle && angle->ok ? lang_angle_unit(angle->args[0].v.text) : NULL;
        if (unit && strcmp(unit, "radians") == 0) u->angle_to_degrees = 180.0 / acos(-1.0);
    }
}
