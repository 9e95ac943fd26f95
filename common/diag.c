/* diag.c - the diagnostics sink: an append-only, bounded list of records. */
#include "npsoff/diag.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "alloc.h"
#include "report.h"

struct npsoff_diags {
    npsoff_diag *items;
    size_t count, cap;
    uint32_t limit;
    uint32_t errors, warnings, dropped;
    bool last_kept; /* whether the last non-note was kept, so its notes follow it */
    bool ok;
    unsigned char disabled[NPSOFF_RULE_COUNT];
    /* File names are shared by many records: one owned copy per distinct name. */
    char **files;
    size_t nfiles, files_cap;
};

static const struct {
    const char *name;
    npsoff_severity severity;
    const char *summary;
} rule_table[NPSOFF_RULE_COUNT] = {
#define RULE(id, name, sev, summary) {name, NPSOFF_SEV_##sev, summary},
#include "npsoff/rules.def"
#undef RULE
};

const char *npsoff_rule_name(npsoff_rule rule) {
    return (unsigned)rule < NPSOFF_RULE_COUNT ? rule_table[rule].name : "unknown-rule";
}
const char *npsoff_rule_summary(npsoff_rule rule) {
    return (unsigned)rule < NPSOFF_RULE_COUNT ? rule_table[rule].summary : "";
}
npsoff_severity npsoff_rule_severity(npsoff_rule rule) {
    return (unsigned)rule < NPSOFF_RULE_COUNT ? rule_table[rule].severity : NPSOFF_SEV_ERROR;
}
npsoff_rule npsoff_rule_lookup(const char *name) {
    for (int i = 0; i < NPSOFF_RULE_COUNT; i++)
        if (strcmp(rule_table[i].name, name) == 0) return (npsoff_rule)i;
    return NPSOFF_RULE_COUNT;
}
const char *npsoff_severity_name(npsoff_severity severity) {
    switch (severity) {
    case NPSOFF_SEV_NOTE: return "note";
    case NPSOFF_SEV_WARNING: return "warning";
    case NPSOFF_SEV_ERROR: return "error";
    }
    return "error";
}

npsoff_diags *npsoff_diags_new(uint32_t limit) {
    npsoff_diags *s = common_calloc(1, sizeof *s);
    if (!s) return NULL;
    s->limit = limit ? limit : 1000;
    s->ok = true;
    return s;
}

static void free_items(npsoff_diags *s) {
    for (size_t i = 0; i < s->count; i++) {
        common_free(s->items[i].message);
        common_free(s->items[i].hint);
    }
    for (size_t i = 0; i < s->nfiles; i++)
        common_free(s->files[i]);
    common_free(s->files);
    common_free(s->items);
    s->items = NULL;
    s->files = NULL;
    s->count = s->cap = s->nfiles = s->files_cap = 0;
}

void npsoff_diags_free(npsoff_diags *s) {
    if (!s) return;
    free_items(s);
    common_free(s);
}

void npsoff_diags_clear(npsoff_diags *s) {
    free_items(s);
    s->errors = s->warnings = s->dropped = 0;
    s->last_kept = false;
    s->ok = true;
}

void npsoff_diags_disable(npsoff_diags *s, npsoff_rule rule) {
    if ((unsigned)rule < NPSOFF_RULE_COUNT) s->disabled[rule] = 1;
}
bool npsoff_diags_disabled(const npsoff_diags *s, npsoff_rule rule) {
    return (unsigned)rule < NPSOFF_RULE_COUNT && s->disabled[rule];
}
uint32_t npsoff_diags_count(const npsoff_diags *s) { return (uint32_t)s->count; }
const npsoff_diag *npsoff_diags_get(const npsoff_diags *s, uint32_t i) {
    return i < s->count ? &s->items[i] : NULL;
}
uint32_t npsoff_diags_errors(const npsoff_diags *s) { return s->errors; }
uint32_t npsoff_diags_warnings(const npsoff_diags *s) { return s->warnings; }
uint32_t npsoff_diags_dropped(const npsoff_diags *s) { return s->dropped; }
bool npsoff_diags_ok(const npsoff_diags *s) { return s->ok; }

static char *vformat(const char *fmt, va_list ap) {
    va_list ap2;
    va_copy(ap2, ap);
    int n = vsnprintf(NULL, 0, fmt, ap2);
    va_end(ap2);
    if (n < 0) return NULL;
    char *p = common_malloc((size_t)n + 1);
    if (p) vsnprintf(p, (size_t)n + 1, fmt, ap);
    return p;
}

/* One copy of each file name, shared by all its records.  Newest first: records arrive in
 * runs from one file, so the search almost always stops at once. */
static const char *file_copy(npsoff_diags *s, const char *file) {
    if (!file) file = "";
    for (size_t i = s->nfiles; i-- > 0;)
        if (strcmp(s->files[i], file) == 0) return s->files[i];
    if (common_grow((void **)&s->files, &s->files_cap, s->nfiles + 1, sizeof *s->files) != 0) return NULL;
    size_t n = strlen(file);
    char *p = common_malloc(n + 1);
    if (!p) return NULL;
    memcpy(p, file, n + 1);
    s->files[s->nfiles++] = p;
    return p;
}

static bool push(npsoff_diags *s, npsoff_severity sev, npsoff_rule rule, const char *file, npsoff_span span,
                 const char *fmt, va_list ap) {
    if (common_grow((void **)&s->items, &s->cap, s->count + 1, sizeof *s->items) != 0) {
        s->ok = false;
        return false;
    }
    npsoff_diag *d = &s->items[s->count];
    memset(d, 0, sizeof *d);
    d->severity = sev;
    d->rule = rule;
    d->span = span;
    d->file = file_copy(s, file);
    d->message = vformat(fmt, ap);
    if (!d->file || !d->message) {
        common_free(d->message);
        s->ok = false;
        return false;
    }
    s->count++;
    return true;
}

bool npsoff_diags_add(npsoff_diags *s, npsoff_severity sev, npsoff_rule rule, const char *file,
                      npsoff_span span, const char *fmt, ...) {
    s->last_kept = false;
    if (npsoff_diags_disabled(s, rule)) return false;
    if (sev == NPSOFF_SEV_ERROR)
        s->errors++;
    else if (sev == NPSOFF_SEV_WARNING)
        s->warnings++;
    if (s->count >= s->limit) {
        s->dropped++;
        return false;
    }
    va_list ap;
    va_start(ap, fmt);
    s->last_kept = push(s, sev, rule, file, span, fmt, ap);
    va_end(ap);
    return s->last_kept;
}

void npsoff_diags_hint(npsoff_diags *s, const char *fmt, ...) {
    if (!s->last_kept || s->count == 0) return;
    npsoff_diag *d = &s->items[s->count - 1];
    va_list ap;
    va_start(ap, fmt);
    char *h = vformat(fmt, ap);
    va_end(ap);
    if (!h) {
        s->ok = false;
        return;
    }
    common_free(d->hint);
    d->hint = h;
}

void npsoff_diags_note(npsoff_diags *s, const char *file, npsoff_span span, const char *fmt, ...) {
    if (!s->last_kept) return;
    npsoff_rule rule = s->items[s->count - 1].rule;
    va_list ap;
    va_start(ap, fmt);
    /* Notes may pass the limit by a little: a kept diagnostic always keeps its notes. */
    if (push(s, NPSOFF_SEV_NOTE, rule, file, span, fmt, ap)) s->items[s->count - 1].attached = true;
    va_end(ap);
}

/* Groups (a diagnostic and its attached notes) are sorted by the diagnostic's position; a stable merge
 * sort keeps equal positions in arrival order, so output is deterministic. */
typedef struct {
    size_t start, len;
    uint64_t key_line, key_col;
    size_t seq;
} group;

static int group_cmp(const void *a, const void *b) {
    const group *x = a, *y = b;
    if (x->key_line != y->key_line) return x->key_line < y->key_line ? -1 : 1;
    if (x->key_col != y->key_col) return x->key_col < y->key_col ? -1 : 1;
    return x->seq < y->seq ? -1 : x->seq > y->seq;
}

void npsoff_diags_sort(npsoff_diags *s) {
    if (s->count < 2) return;
    group *g = common_malloc(s->count * sizeof *g);
    npsoff_diag *out = common_malloc(s->count * sizeof *out);
    if (!g || !out) {
        common_free(g);
        common_free(out);
        return; /* unsorted output is still correct output */
    }
    size_t ng = 0;
    for (size_t i = 0; i < s->count; i++) {
        if (!s->items[i].attached || ng == 0) {
            g[ng].start = i;
            g[ng].len = 1;
            g[ng].key_line = s->items[i].span.line;
            g[ng].key_col = s->items[i].span.col;
            g[ng].seq = ng;
            ng++;
        } else {
            g[ng - 1].len++;
        }
    }
    qsort(g, ng, sizeof *g, group_cmp);
    size_t k = 0;
    for (size_t i = 0; i < ng; i++)
        for (size_t j = 0; j < g[i].len; j++)
            out[k++] = s->items[g[i].start + j];
    memcpy(s->items, out, s->count * sizeof *out);
    common_free(out);
    common_free(g);
}

void common_vreport(npsoff_diags *sink, npsoff_severity severity, npsoff_rule rule, const char *file,
                    npsoff_span span, const char *fmt, va_list ap) {
    char buf[512];
    vsnprintf(buf, sizeof buf, fmt, ap);
    npsoff_diags_add(sink, severity, rule, file, span, "%s", buf);
}

npsoff_diags *common_diags_new_like(const npsoff_diags *like) {
    npsoff_diags *s = npsoff_diags_new(like->limit);
    if (s) memcpy(s->disabled, like->disabled, sizeof s->disabled);
    return s;
}

static uint32_t shift_line(uint32_t line, int64_t delta) {
    if (line == 0) return 0; /* the whole file */
    int64_t l = (int64_t)line + delta;
    return l < 1 ? 1 : l > UINT32_MAX ? UINT32_MAX : (uint32_t)l;
}

void common_diags_append(npsoff_diags *dst, const npsoff_diags *src, int64_t line_delta) {
    uint32_t kept_errors = 0, kept_warnings = 0;
    for (size_t i = 0; i < src->count; i++) {
        const npsoff_diag *d = &src->items[i];
        npsoff_span span = d->span;
        span.line = shift_line(span.line, line_delta);
        span.end_line = shift_line(span.end_line, line_delta);
        if (d->attached) {
            npsoff_diags_note(dst, d->file, span, "%s", d->message);
            continue;
        }
        if (d->severity == NPSOFF_SEV_ERROR) kept_errors++;
        if (d->severity == NPSOFF_SEV_WARNING) kept_warnings++;
        if (npsoff_diags_add(dst, d->severity, d->rule, d->file, span, "%s", d->message) && d->hint)
            npsoff_diags_hint(dst, "%s", d->hint);
    }
    /* What src dropped at its limit: dst would have dropped it too (dst holds at least as many). */
    dst->errors += src->errors - kept_errors;
    dst->warnings += src->warnings - kept_warnings;
    dst->dropped += src->dropped;
    if (src->dropped) dst->last_kept = false;
    if (!src->ok) dst->ok = false;
}
