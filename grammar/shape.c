/* shape.c - the second half of parsing: does every keyword stand where it may, and take the
 * arguments fields.def says?  The grammar accepts any arguments after any keyword; this pass
 * turns "wrong token" into messages that name the field and what it takes. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "../common/report.h"
#include "grammar.h"

typedef struct shape_ctx {
    ast_file *file;
    npsoff_diags *sink;
} shape_ctx;

static void error_at(shape_ctx *c, npsoff_rule rule, npsoff_span span, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

static void error_at(shape_ctx *c, npsoff_rule rule, npsoff_span span, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    common_vreport(c->sink, npsoff_rule_severity(rule), rule, c->file->path, span, fmt, ap);
    va_end(ap);
}

static bool is_num(const ast_arg *a) { return a->kind == ARG_NUMBER || a->kind == ARG_BADNUM; }

/* "3 numbers", "a unit", "a name and a quoted string": what a field takes, for messages. */
static void describe_shape(const lang_field *f, char *buf, size_t n) {
    size_t used = 0;
    buf[0] = '\0';
    for (uint8_t i = 0; i < f->nslots;) {
        const lang_slot *s = &f->slots[i];
        char part[96];
        uint8_t run = 1;
        switch (s->kind) {
        case SLOT_NUMBER:
            while (i + run < f->nslots && f->slots[i + run].kind == SLOT_NUMBER)
                run++;
            if (run == 1)
                snprintf(part, sizeof part, "a number");
            else
                snprintf(part, sizeof part, "%u numbers", (unsigned)run);
            break;
        case SLOT_COUNT: snprintf(part, sizeof part, "a whole number"); break;
        case SLOT_REF:
            if (s->ref == REF_NAME)
                snprintf(part, sizeof part, "a name");
            else
                snprintf(part, sizeof part, "a %s name", lang_ref_name(s->ref));
            break;
        case SLOT_UNIT: snprintf(part, sizeof part, "a unit of %s", lang_base_name(s->base)); break;
        case SLOT_BOOL: snprintf(part, sizeof part, "yes or no"); break;
        case SLOT_STRING: snprintf(part, sizeof part, "a quoted file name"); break;
        case SLOT_ENUM: {
            size_t u = 0;
            part[0] = '\0';
            for (uint8_t w = 0; w < s->nwords; w++) {
                int k = snprintf(part + u, sizeof part - u, "%s'%s'",
                                 w == 0               ? ""
                                 : w + 1 == s->nwords ? " or "
                                                      : ", ",
                                 s->words[w]);
                if (k < 0 || (size_t)k >= sizeof part - u) break;
                u += (size_t)k;
            }
            break;
        }
        case SLOT_LITERAL: snprintf(part, sizeof part, "'%s'", s->words[0]); break;
        case SLOT_POLY: snprintf(part, sizeof part, "a normal, a vertex count and the vertices"); break;
        case SLOT_LINE:
        case SLOT_VERTS: snprintf(part, sizeof part, "a vertex count and the vertices"); break;
        case SLOT_FACES: snprintf(part, sizeof part, "a face count and the faces"); break;
        }
        i = (uint8_t)(i + run);
        int k = snprintf(buf + used, n - used, "%s%s",
                         used == 0        ? ""
                         : i >= f->nslots ? " and "
                                          : ", ",
                         part);
        if (k < 0 || (size_t)k >= n - used) return;
        used += (size_t)k;
    }
    if (used == 0) snprintf(buf, n, "no arguments");
}

static const char *arg_kind_name(const ast_arg *a) {
    switch ((ast_argkind)a->kind) {
    case ARG_NUMBER:
    case ARG_BADNUM: return "a number";
    case ARG_NAME: return "a name";
    case ARG_STRING: return "a string";
    case ARG_YES:
    case ARG_NO: return "yes/no";
    }
    return "an argument";
}

/* The closest field keyword of block ctx (or top-level keyword when ctx is KW_TOP). */
static const char *closest_field(lang_kw ctx, const char *word) {
    size_t count, len = strlen(word);
    const lang_field *fields = lang_fields(&count);
    unsigned best_d = len <= 3 ? 1 : len <= 6 ? 2 : 3;
    const char *best = NULL;
    for (size_t i = 0; i < count; i++) {
        const char *sp = lang_kw_spelling(fields[i].kw);
        if (fields[i].ctx != ctx) continue;
        unsigned d = lang_edit_distance(word, len, sp, strlen(sp), best_d);
        if (d < best_d || (d == best_d && !best)) {
            if (d <= best_d) {
                best = sp;
                best_d = d;
            }
        }
    }
    if (ctx == KW_TOP) {
        for (int k = 1; k < KW_COUNT; k++) {
            if (lang_kw_class((lang_kw)k) != KWC_BLOCK) continue;
            const char *sp = lang_kw_spelling((lang_kw)k);
            unsigned d = lang_edit_distance(word, len, sp, strlen(sp), best_d);
            if (d < best_d || (d == best_d && !best)) {
                if (d <= best_d) {
                    best = sp;
                    best_d = d;
                }
            }
        }
    }
    return best;
}

static const char *closest_word(const lang_slot *s, const char *word) {
    size_t len = strlen(word);
    unsigned best_d = 3;
    const char *best = NULL;
    for (uint8_t w = 0; w < s->nwords; w++) {
        unsigned d = lang_edit_distance(word, len, s->words[w], strlen(s->words[w]), best_d);
        if (d < best_d || (d == best_d && !best)) {
            if (d <= best_d) {
                best = s->words[w];
                best_d = d;
            }
        }
    }
    return best;
}

static npsoff_span span_of_args(const ast_arg *first, const ast_arg *last) {
    npsoff_span s = ast_arg_span(first), e = ast_arg_span(last);
    s.end_line = e.end_line;
    s.end_col = e.end_col;
    return s;
}

/* Arguments left over after a field's shape: most often a misspelled keyword swallowed as
 * an argument, since an unknown word cannot start a statement. */
static void extra_args(shape_ctx *c, lang_kw ctx, const ast_node *n, uint32_t i, const char *takes) {
    const ast_arg *a = &n->args[i];
    if (a->kind == ARG_NAME && !a->bad) {
        error_at(c, NPSOFF_RULE_UNKNOWN_KEYWORD, ast_arg_span(a), "unknown keyword '%.60s'", a->v.text);
        const char *best = closest_field(ctx, a->v.text);
        if (best) npsoff_diags_hint(c->sink, "did you mean '%s'?", best);
        /* Later words may be the unknown keyword's own arguments; only those that look like a
         * misspelled keyword too are reported. */
        for (uint32_t j = i + 1; j < n->nargs; j++) {
            const ast_arg *b = &n->args[j];
            if (b->kind != ARG_NAME || b->bad || !(best = closest_field(ctx, b->v.text))) continue;
            error_at(c, NPSOFF_RULE_UNKNOWN_KEYWORD, ast_arg_span(b), "unknown keyword '%.60s'", b->v.text);
            npsoff_diags_hint(c->sink, "did you mean '%s'?", best);
        }
        return;
    }
    uint32_t extra = n->nargs - i;
    error_at(c, NPSOFF_RULE_WRONG_ARG_COUNT, span_of_args(a, &n->args[n->nargs - 1]),
             "'%s' takes %s; %u extra argument%s follow%s", lang_kw_spelling(n->kw), takes, (unsigned)extra,
             extra == 1 ? "" : "s", extra == 1 ? "s" : "");
}

/* The classic mistakes: a pound is a mass, a newton is a force.  UDUNITS would take
 * 'force pounds' as a mass and silently convert through g; we reject it with the fix. */
static bool unit_of_other_kind(shape_ctx *c, const ast_arg *a, lang_base base) {
    static const struct {
        const char *word;
        lang_base is;
        const char *use;
    } mixups[] = {
        {"pound", BASE_MASS, "lbf"},
        {"pounds", BASE_MASS, "lbf"},
        {"lb", BASE_MASS, "lbf"},
        {"lbs", BASE_MASS, "lbf"},
        {"newton", BASE_FORCE, "kilograms"},
        {"newtons", BASE_FORCE, "kilograms"},
        {"N", BASE_FORCE, "kilograms"},
        {"lbf", BASE_FORCE, "lb"},
        {"kip", BASE_FORCE, "slug"},
    };
    for (size_t i = 0; i < sizeof mixups / sizeof mixups[0]; i++) {
        if (strcmp(a->v.text, mixups[i].word) != 0 || mixups[i].is == base) continue;
        if (base != BASE_FORCE && base != BASE_MASS) continue;
        error_at(c, NPSOFF_RULE_BAD_UNIT, ast_arg_span(a), "'%s' is a unit of %s, not %s", a->v.text,
                 lang_base_name(mixups[i].is), lang_base_name(base));
        npsoff_diags_hint(c->sink, "use '%s'%s", base == BASE_FORCE ? "lbf" : mixups[i].use,
                          base == BASE_FORCE ? " (pound-force)" : "");
        return true;
    }
    return false;
}

/* Checks one argument against one fixed slot; reports and returns false when it does not fit. */
static bool check_slot(shape_ctx *c, const ast_node *n, const lang_slot *s, const ast_arg *a) {
    const char *kw = lang_kw_spelling(n->kw);
    switch (s->kind) {
    case SLOT_NUMBER:
        if (is_num(a)) return a->kind == ARG_NUMBER;
        error_at(c, NPSOFF_RULE_WRONG_ARG_TYPE, ast_arg_span(a), "'%s' takes a number here; found %s", kw,
                 arg_kind_name(a));
        return false;
    case SLOT_COUNT:
        if (a->kind == ARG_NUMBER && a->is_integer && a->v.num >= 0) return true;
        if (a->kind == ARG_BADNUM) return false;
        error_at(c, NPSOFF_RULE_WRONG_ARG_TYPE, ast_arg_span(a), "'%s' takes a whole number; found %s", kw,
                 a->kind == ARG_NUMBER ? "a fraction or negative number" : arg_kind_name(a));
        return false;
    case SLOT_REF:
        if (a->kind == ARG_NAME) return true;
        error_at(c, NPSOFF_RULE_WRONG_ARG_TYPE, ast_arg_span(a), "'%s' takes a %s name; found %s", kw,
                 lang_ref_name(s->ref), arg_kind_name(a));
        return false;
    case SLOT_UNIT:
        if (a->kind != ARG_NAME) {
            error_at(c, NPSOFF_RULE_BAD_UNIT, ast_arg_span(a), "'%s' takes a unit of %s; found %s", kw,
                     lang_base_name(s->base), arg_kind_name(a));
            return false;
        }
        if (!lang_unit_word_ok(a->v.text)) {
            error_at(c, NPSOFF_RULE_BAD_UNIT, ast_arg_span(a), "malformed unit '%.60s'", a->v.text);
            npsoff_diags_hint(c->sink,
                              "a unit is one word of letters, digits and '_', such as 'meters' or 'lbf'");
            return false;
        }
        if (unit_of_other_kind(c, a, s->base)) return false;
        if (s->base == BASE_ANGLE && !lang_angle_unit(a->v.text)) {
            error_at(c, NPSOFF_RULE_BAD_UNIT, ast_arg_span(a),
                     "angle unit '%.60s' is not degrees (degree, deg) or radians (radian, rad)", a->v.text);
            const char *best = lang_angle_suggest(a->v.text);
            if (best) npsoff_diags_hint(c->sink, "did you mean '%s'?", best);
            return false;
        }
        return true;
    case SLOT_BOOL:
        if (a->kind == ARG_YES || a->kind == ARG_NO) return true;
        error_at(c, NPSOFF_RULE_WRONG_ARG_TYPE, ast_arg_span(a), "'%s' takes yes or no; found %s", kw,
                 arg_kind_name(a));
        return false;
    case SLOT_STRING:
        if (a->kind == ARG_STRING) return true;
        error_at(c, NPSOFF_RULE_WRONG_ARG_TYPE, ast_arg_span(a), "'%s' takes a quoted file name; found %s",
                 kw, arg_kind_name(a));
        return false;
    case SLOT_ENUM:
        if (a->kind == ARG_NAME)
            for (uint8_t w = 0; w < s->nwords; w++)
                if (strcmp(a->v.text, s->words[w]) == 0) return true;
        if (a->kind == ARG_NAME) {
            error_at(c, NPSOFF_RULE_BAD_VALUE, ast_arg_span(a), "unknown %s '%.60s'", kw, a->v.text);
            const char *best = closest_word(s, a->v.text);
            if (best) npsoff_diags_hint(c->sink, "did you mean '%s'?", best);
        } else {
            error_at(c, NPSOFF_RULE_WRONG_ARG_TYPE, ast_arg_span(a), "'%s' takes a word; found %s", kw,
                     arg_kind_name(a));
        }
        return false;
    case SLOT_LITERAL:
        if (a->kind == ARG_NAME && strcmp(a->v.text, s->words[0]) == 0) return true;
        error_at(c, NPSOFF_RULE_WRONG_ARG_TYPE, ast_arg_span(a), "'%s' expects '%s' here; found %s", kw,
                 s->words[0], arg_kind_name(a));
        return false;
    default: return false;
    }
}

/* Index of the first argument from `from` on that is not a number. */
static uint32_t numbers_until(const ast_node *n, uint32_t from) {
    uint32_t i = from;
    while (i < n->nargs && is_num(&n->args[i]))
        i++;
    return i;
}

/* A count argument: a whole number of at least `min`.  Returns false after reporting. */
static bool count_arg(shape_ctx *c, const ast_node *n, uint32_t i, uint64_t min, const char *what,
                      uint64_t *out) {
    const ast_arg *a = &n->args[i];
    if (a->kind == ARG_BADNUM) return false;
    if (!a->is_integer || a->v.num < (double)min || a->v.num > 4294967295.0) {
        error_at(c, NPSOFF_RULE_VERTEX_COUNT_MISMATCH, ast_arg_span(a),
                 "'%s' needs a whole number of at least %llu %s here; found %g", lang_kw_spelling(n->kw),
                 (unsigned long long)min, what, a->v.num);
        return false;
    }
    *out = (uint64_t)a->v.num;
    return true;
}

static bool whole_at_least(const ast_arg *a, double min) {
    return a->kind == ARG_NUMBER && a->is_integer && a->v.num >= min && a->v.num <= 4294967295.0;
}

/* A defpoly whose k numbers do not read as normal, count and vertices, but do read as a count
 * and vertices: its normal was left out.  Says so with the normal of the vertices as wound
 * (Newell's), the fix the user needs, and returns true. */
static bool missing_normal(shape_ctx *c, const ast_node *n, uint32_t k) {
    const ast_arg *a = n->args;
    if (k >= 4 && whole_at_least(&a[3], 3) && k - 4 == 3 * a[3].v.num) return false; /* as it should be */
    if (k < 10 || !whole_at_least(&a[0], 3) || k - 1 != 3 * a[0].v.num) return false;
    uint32_t nv = k / 3;
    double normal[3] = {0, 0, 0};
    for (uint32_t i = 0; i < nv; i++) {
        const ast_arg *p = &a[1 + 3 * i], *q = &a[1 + 3 * ((i + 1) % nv)];
        normal[0] += (p[1].v.num - q[1].v.num) * (p[2].v.num + q[2].v.num);
        normal[1] += (p[2].v.num - q[2].v.num) * (p[0].v.num + q[0].v.num);
        normal[2] += (p[0].v.num - q[0].v.num) * (p[1].v.num + q[1].v.num);
    }
    double len = sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
    error_at(c, NPSOFF_RULE_WRONG_ARG_COUNT, ast_arg_span(&a[0]),
             "'defpoly' has no normal: what follows it is a vertex count (%u) and %u vertices", (unsigned)nv,
             (unsigned)nv);
    if (len > 0 && isfinite(len)) {
        char v[3][32];
        for (int d = 0; d < 3; d++) {
            double x = normal[d] / len;
            snprintf(v[d], sizeof v[d], "%.6g", fabs(x) < 1e-12 ? 0.0 : x);
        }
        npsoff_diags_hint(
            c->sink,
            "write the outward normal before the count; for these vertices, in this order, that is "
            "'defpoly %s %s %s %u ...'",
            v[0], v[1], v[2], (unsigned)nv);
    } else {
        npsoff_diags_hint(c->sink, "write the outward normal before the count: 'defpoly nx ny nz %u ...'",
                          (unsigned)nv);
    }
    return true;
}

/* The variable-length lists: polygons, lines, mesh vertices and faces.  Returns the index of
 * the first argument after the list, or UINT32_MAX after an error that was reported. */
static uint32_t check_list(shape_ctx *c, const ast_node *n, const lang_slot *s) {
    const char *kw = lang_kw_spelling(n->kw);
    uint32_t head = s->kind == SLOT_POLY ? 3 : 0; /* numbers before the count */
    uint32_t k = numbers_until(n, 0);
    if (k <= head) {
        if (k < n->nargs && n->args[k].kind == ARG_NAME) {
            extra_args(c, KW_TOP, n, k, "");
            return UINT32_MAX;
        }
        error_at(c, NPSOFF_RULE_WRONG_ARG_COUNT, n->kw_span, "'%s' needs %s", kw,
                 s->kind == SLOT_POLY    ? "a normal (3 numbers), a vertex count and the vertices"
                 : s->kind == SLOT_FACES ? "a face count and the faces"
                                         : "a vertex count and the vertices");
        return UINT32_MAX;
    }
    for (uint32_t i = 0; i < k; i++)
        if (n->args[i].kind == ARG_BADNUM) return UINT32_MAX; /* reported by the scanner */
    if (s->kind == SLOT_POLY && missing_normal(c, n, k)) return UINT32_MAX;
    uint64_t count;
    if (s->kind == SLOT_FACES) {
        if (!count_arg(c, n, 0, 1, "faces", &count)) return UINT32_MAX;
        uint32_t p = 1;
        for (uint64_t f = 0; f < count; f++) {
            if (p >= k) {
                error_at(c, NPSOFF_RULE_VERTEX_COUNT_MISMATCH, ast_arg_span(&n->args[0]),
                         "'faces' declares %llu faces but gives %llu", (unsigned long long)count,
                         (unsigned long long)f);
                return UINT32_MAX;
            }
            uint64_t size;
            if (!count_arg(c, n, p, 3, "vertices in a face", &size)) return UINT32_MAX;
            if (size > (uint64_t)(k - p - 1)) {
                error_at(c, NPSOFF_RULE_VERTEX_COUNT_MISMATCH, ast_arg_span(&n->args[p]),
                         "face %llu declares %llu vertices but only %u indices follow", (unsigned long long)f,
                         (unsigned long long)size, (unsigned)(k - p - 1));
                return UINT32_MAX;
            }
            for (uint64_t j = 0; j < size; j++) {
                const ast_arg *a = &n->args[p + 1 + j];
                if (!a->is_integer || a->v.num < 0) {
                    error_at(c, NPSOFF_RULE_BAD_INDEX, ast_arg_span(a),
                             "vertex index %g is not a whole number from 0", a->v.num);
                    return UINT32_MAX;
                }
            }
            p += (uint32_t)size + 1;
        }
        if (p < k) {
            error_at(c, NPSOFF_RULE_VERTEX_COUNT_MISMATCH, span_of_args(&n->args[p], &n->args[k - 1]),
                     "'faces' declares %llu faces but more numbers follow", (unsigned long long)count);
            return UINT32_MAX;
        }
        return k;
    }
    uint64_t min = s->kind == SLOT_POLY ? 3 : s->kind == SLOT_LINE ? 2 : 1;
    if (!count_arg(c, n, head, min, "vertices", &count)) return UINT32_MAX;
    uint64_t given = k - head - 1;
    uint64_t want = count * 3;
    if (given != want) {
        if (given % 3 == 0)
            error_at(c, NPSOFF_RULE_VERTEX_COUNT_MISMATCH, ast_arg_span(&n->args[head]),
                     "'%s' declares %llu vertices but gives %llu", kw, (unsigned long long)count,
                     (unsigned long long)(given / 3));
        else
            error_at(c, NPSOFF_RULE_VERTEX_COUNT_MISMATCH, ast_arg_span(&n->args[head]),
                     "'%s' declares %llu vertices but gives %llu coordinates, not a whole number of vertices",
                     kw, (unsigned long long)count, (unsigned long long)given);
        if (given < want && k < n->nargs && n->args[k].kind == ARG_NAME) {
            /* Probably a misspelled keyword cut the list short: say that too. */
            extra_args(c, KW_TOP, n, k, "");
        }
        return UINT32_MAX;
    }
    return k;
}

/* Checks a statement's arguments against its field; sets n->ok. */
static void check_field(shape_ctx *c, lang_kw ctx, const lang_field *f, ast_node *n) {
    char takes[256];
    bool ok = true;
    uint32_t i = 0;
    for (uint8_t si = 0; si < f->nslots; si++) {
        const lang_slot *s = &f->slots[si];
        if (s->kind >= SLOT_POLY) {
            uint32_t next = check_list(c, n, s);
            if (next == UINT32_MAX) {
                n->ok = false;
                return;
            }
            i = next;
            continue;
        }
        if (i >= n->nargs) {
            /* "0,10000" for two numbers: the scanner's message already offers both readings. */
            for (uint32_t j = 0; j < n->nargs; j++)
                if (n->args[j].comma) {
                    n->ok = false;
                    return;
                }
            describe_shape(f, takes, sizeof takes);
            error_at(c, NPSOFF_RULE_WRONG_ARG_COUNT, n->span, "'%s' takes %s; %u given",
                     lang_kw_spelling(n->kw), takes, (unsigned)n->nargs);
            n->ok = false;
            return;
        }
        if (!check_slot(c, n, s, &n->args[i])) ok = false;
        i++;
    }
    if (i < n->nargs) {
        /* Reported, then dropped: what the field does take is still checked and used, so a
         * stray word does not also hide an undefined material or a bad value. */
        describe_shape(f, takes, sizeof takes);
        extra_args(c, ctx, n, i, takes);
        n->nargs = i;
    }
    n->ok = ok;
}

static const char *block_label(const ast_node *b, char *buf, size_t n) {
    const ast_arg *name = ast_block_name(b);
    if (name)
        snprintf(buf, n, "'%s %.60s'", lang_kw_spelling(b->kw), name->v.text);
    else
        snprintf(buf, n, "'%s'", lang_kw_spelling(b->kw));
    return buf;
}

static void check_block(shape_ctx *c, ast_node *b) {
    const lang_block *info = lang_block_find(b->kw);
    const char *kw = lang_kw_spelling(b->kw);
    b->ok = true;
    uint32_t named = b->nargs >= 1 && b->args[0].kind == ARG_NAME && info->name != NAME_NONE;
    if (info->name == NAME_REQUIRED && !named) {
        if (b->nargs >= 1)
            error_at(c, NPSOFF_RULE_MISSING_NAME, ast_arg_span(&b->args[0]), "'%s' needs a name; found %s",
                     kw, arg_kind_name(&b->args[0]));
        else
            error_at(c, NPSOFF_RULE_MISSING_NAME, b->kw_span, "'%s' needs a name", kw);
        b->ok = false;
    } else if (named && b->nargs > 1 && closest_field(b->kw, b->args[0].v.text)) {
        /* "defphysics" then "mass_centre 0 0 0": a misspelt first field, not a name with
         * surplus arguments.  Its arguments are its own. */
        extra_args(c, b->kw, b, 0, "");
        b->nargs = 0;
    } else if (b->nargs > named) {
        extra_args(c, b->kw, b, named, info->name == NAME_NONE ? "no arguments" : "only a name");
        b->nargs = named;
    }
    const ast_node *seen[KW_COUNT];
    memset(seen, 0, sizeof seen);
    char label[128];
    for (ast_node *f = b->fields; f; f = f->next) {
        const lang_field *field = lang_field_find(b->kw, f->kw);
        if (!field) {
            error_at(c, NPSOFF_RULE_MISPLACED_KEYWORD, f->kw_span, "'%s' is not a field of '%s'",
                     lang_kw_spelling(f->kw), kw);
            size_t count;
            const lang_field *all = lang_fields(&count);
            for (size_t i = 0; i < count; i++)
                if (all[i].kw == f->kw) {
                    npsoff_diags_hint(c->sink, "'%s' belongs in '%s'", lang_kw_spelling(f->kw),
                                      lang_kw_spelling(all[i].ctx));
                    break;
                }
            continue;
        }
        check_field(c, b->kw, field, f);
        if (seen[f->kw] && !field->repeatable) {
            error_at(c, NPSOFF_RULE_REPEATED_FIELD, f->kw_span, "'%s' given again in %s; this one wins",
                     lang_kw_spelling(f->kw), block_label(b, label, sizeof label));
            npsoff_diags_note(c->sink, c->file->path, seen[f->kw]->kw_span, "first given here");
        }
        seen[f->kw] = f;
    }
    size_t count;
    const lang_field *all = lang_fields(&count);
    for (size_t i = 0; i < count; i++)
        if (all[i].ctx == b->kw && all[i].required && !seen[all[i].kw]) {
            error_at(c, NPSOFF_RULE_MISSING_FIELD, b->kw_span, "%s has no '%s'",
                     block_label(b, label, sizeof label), lang_kw_spelling(all[i].kw));
            b->ok = false;
        }
}

void grammar_check_statement(ast_file *file, npsoff_diags *sink, ast_node *stmt) {
    shape_ctx c = {file, sink};
    const lang_field *f = lang_field_find(KW_TOP, stmt->kw);
    if (f) check_field(&c, KW_TOP, f, stmt);
}

void grammar_check_shapes(ast_file *file, npsoff_diags *sink) {
    shape_ctx c = {file, sink};
    for (ast_node *n = file->items; n; n = n->next) {
        if (n->kind == NODE_BLOCK) {
            check_block(&c, n);
            continue;
        }
        const lang_field *f = lang_field_find(KW_TOP, n->kw);
        if (f) check_field(&c, KW_TOP, f, n);
    }
}
