/* testutil.h - shared helpers for the cmocka suites: lint a string, find diagnostics. */
#ifndef OFFC_TESTUTIL_H
#define OFFC_TESTUTIL_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "npsoff/compiler.h"
#include "npsoff/diag.h"

/* Lints text into a fresh sink (sorted); the caller frees it. */
static inline npsoff_diags *lint_text(const char *text) {
    npsoff_diags *s = npsoff_diags_new(0);
    assert_non_null(s);
    /* Test inputs are fragments (a polygon, a block), not solids: the whole-object rules of
     * the IR pass are switched off here and tested on their own in test_ir.c. */
    npsoff_diags_disable(s, NPSOFF_RULE_OPEN_GEOMETRY);
    npsoff_diags_disable(s, NPSOFF_RULE_NO_MASS);
    assert_int_equal(npsoff_lint_buffer("t.off", text, strlen(text), NULL, s, NULL), NPSOFF_OK);
    npsoff_diags_sort(s);
    return s;
}

/* The number of diagnostics with this rule name (notes not counted). */
static inline int count_rule(const npsoff_diags *s, const char *rule) {
    int n = 0;
    for (uint32_t i = 0; i < npsoff_diags_count(s); i++) {
        const npsoff_diag *d = npsoff_diags_get(s, i);
        if (d->severity != NPSOFF_SEV_NOTE && strcmp(npsoff_rule_name(d->rule), rule) == 0) n++;
    }
    return n;
}

/* The k-th (from 0) non-note diagnostic with this rule, or NULL. */
static inline const npsoff_diag *find_rule(const npsoff_diags *s, const char *rule, int k) {
    for (uint32_t i = 0; i < npsoff_diags_count(s); i++) {
        const npsoff_diag *d = npsoff_diags_get(s, i);
        if (d->severity != NPSOFF_SEV_NOTE && strcmp(npsoff_rule_name(d->rule), rule) == 0 && k-- == 0)
            return d;
    }
    return NULL;
}

/* All diagnostics as "line:col: severity: message [rule]" lines, for exact comparisons. */
static inline void render_all(const npsoff_diags *s, char *buf, size_t n) {
    size_t used = 0;
    buf[0] = '\0';
    for (uint32_t i = 0; i < npsoff_diags_count(s); i++) {
        const npsoff_diag *d = npsoff_diags_get(s, i);
        int w = snprintf(buf + used, n - used, "%u:%u: %s: %s%s%s [%s]\n", d->span.line, d->span.col,
                         npsoff_severity_name(d->severity), d->message, d->hint ? "; " : "",
                         d->hint ? d->hint : "", npsoff_rule_name(d->rule));
        if (w < 0 || (size_t)w >= n - used) return;
        used += (size_t)w;
    }
}

/* The whole of a file, NUL-terminated (the test fails if it cannot be read); free() it. */
static inline char *tu_read_file(const char *path, size_t *len) {
    FILE *f = fopen(path, "rb");
    if (!f) fail_msg("cannot read %s", path);
    size_t cap = 1 << 16, n = 0, got;
    char *buf = malloc(cap + 1);
    if (!buf) fail_msg("out of memory reading %s", path);
    while ((got = fread(buf + n, 1, cap - n, f)) > 0)
        if ((n += got) == cap && !(buf = realloc(buf, (cap *= 2) + 1)))
            fail_msg("out of memory reading %s", path);
    fclose(f);
    buf[n] = '\0';
    if (len) *len = n;
    return buf;
}

/* A complete, lint-clean prelude so a test's own lines are the only source of diagnostics. */
#define UNITS "defunits dimension meters force newtons mass kilos defend\n"

/* Routes every library allocation through cmocka's checked allocator, so a test that leaks
 * library memory fails.  Call from a group setup; undo with testutil_libc_alloc. */
static void *tu_malloc(size_t n, void *u) {
    (void)u;
    return test_malloc(n);
}
static void *tu_realloc(void *p, size_t n, void *u) {
    (void)u;
    return test_realloc(p, n);
}
static void tu_free(void *p, void *u) {
    (void)u;
    test_free(p);
}
static inline int testutil_cmocka_alloc(void **state) {
    (void)state;
    static const npsoff_allocator a = {tu_malloc, tu_realloc, tu_free, NULL};
    npsoff_set_allocator(&a);
    return 0;
}
static inline int testutil_libc_alloc(void **state) {
    (void)state;
    npsoff_set_allocator(NULL);
    return 0;
}

/* A failing allocator, SQLite's way: it refuses allocation number `target` (1-based; 0
 * refuses none) and, when `persistent`, every one after it, counting calls, refusals and the
 * blocks handed out and not yet freed.  The blocks come from the C library, or from cmocka's
 * checked allocator when `checked` (so cmocka's own leak check holds too).  Use it through
 * tu_oom_begin, tu_oom_refuse_from and tu_oom_end, or install tu_oom_hook() directly. */
typedef struct tu_oom_state {
    unsigned long target;
    bool persistent;
    bool checked;
    unsigned long calls;    /* malloc and realloc calls */
    unsigned long failures; /* how many were refused */
    long live;
} tu_oom_state;

static inline tu_oom_state *tu_oom(void) {
    static tu_oom_state state = {0, true, false, 0, 0, 0};
    return &state;
}

static inline bool tu_oom_refuse(void) {
    tu_oom_state *o = tu_oom();
    o->calls++;
    if (o->target == 0 || o->calls < o->target) return false;
    if (o->calls > o->target && !o->persistent) return false;
    o->failures++;
    return true;
}

static inline void *tu_oom_malloc(size_t n, void *u) {
    (void)u;
    if (tu_oom_refuse()) return NULL;
    void *p = tu_oom()->checked ? test_malloc(n) : malloc(n);
    if (p) tu_oom()->live++;
    return p;
}

static inline void *tu_oom_realloc(void *p, size_t n, void *u) {
    (void)u;
    if (tu_oom_refuse()) return NULL; /* the old block stays valid, and live */
    void *q = tu_oom()->checked ? test_realloc(p, n) : realloc(p, n);
    if (q && !p) tu_oom()->live++;
    return q;
}

static inline void tu_oom_free(void *p, void *u) {
    (void)u;
    if (!p) return;
    tu_oom()->live--;
    if (tu_oom()->checked)
        test_free(p);
    else
        free(p);
}

static inline const npsoff_allocator *tu_oom_hook(void) {
    static const npsoff_allocator hook = {tu_oom_malloc, tu_oom_realloc, tu_oom_free, NULL};
    return &hook;
}

/* Routes every allocation through the failing allocator from now on, refusing none and
 * counting the blocks live from here. */
static inline void tu_oom_begin(bool checked) {
    tu_oom_state *o = tu_oom();
    o->target = 0;
    o->persistent = true;
    o->checked = checked;
    o->calls = o->failures = 0;
    o->live = 0;
    npsoff_set_allocator(tu_oom_hook());
}

/* Refuses allocation number `target` counted from now (1-based), and every one after it. */
static inline void tu_oom_refuse_from(unsigned long target) {
    tu_oom()->target = target;
    tu_oom()->calls = 0;
}

/* Back to the C library's allocator; fails the test if a block handed out since
 * tu_oom_begin is still live ("WHAT TARGET refused: N blocks leaked"). */
static inline void tu_oom_end(const char *what, unsigned long target) {
    npsoff_set_allocator(NULL);
    if (tu_oom()->live != 0) fail_msg("%s %lu refused: %ld blocks leaked", what, target, tu_oom()->live);
}

#endif
