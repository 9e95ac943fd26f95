/* diag.h - diagnostics as data: records collected in a sink, rendered only by the caller. */
#ifndef NPSOFF_DIAG_H
#define NPSOFF_DIAG_H

#include <stdbool.h>
#include <stdint.h>

#include "npsoff.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum npsoff_severity {
    NPSOFF_SEV_NOTE = 0,
    NPSOFF_SEV_WARNING = 1,
    NPSOFF_SEV_ERROR = 2
} npsoff_severity;

typedef enum npsoff_rule {
#define RULE(id, name, sev, summary) NPSOFF_RULE_##id,
#include "rules.def"
#undef RULE
    NPSOFF_RULE_COUNT
} npsoff_rule;

/* A place in a source file.  Lines and columns start at 1; columns count bytes.  end_col is
 * the column of the last byte of the span (inclusive), so a one-byte span has col == end_col.
 * Line 0 means the diagnostic is about the whole file. */
typedef struct npsoff_span {
    uint32_t line, col;
    uint32_t end_line, end_col;
} npsoff_span;

typedef struct npsoff_diag {
    npsoff_severity severity;
    npsoff_rule rule;
    const char *file; /* owned by the sink */
    npsoff_span span;
    char *message; /* owned by the sink; no trailing newline, no rule name */
    char *hint;    /* "did you mean 'x'?" and the like, or NULL */
    /* An attached note (from npsoff_diags_note) belongs to the diagnostic just before it and
     * points at a related place: the first definition of a duplicate, the opener of an
     * unclosed block.  A note added with npsoff_diags_add stands alone (information such as
     * "mass computed from the geometry"). */
    bool attached;
} npsoff_diag;

typedef struct npsoff_diags npsoff_diags;

/* A sink keeps at most `limit` diagnostics (0 means the default, 1000) and counts the rest, so
 * a hostile file cannot make it grow without bound. */
npsoff_diags *npsoff_diags_new(uint32_t limit);
void npsoff_diags_free(npsoff_diags *sink);
/* Forget every diagnostic (keep the disabled set and the limit). */
void npsoff_diags_clear(npsoff_diags *sink);

/* Rules switched off are dropped as they arrive, with their notes. */
void npsoff_diags_disable(npsoff_diags *sink, npsoff_rule rule);
bool npsoff_diags_disabled(const npsoff_diags *sink, npsoff_rule rule);

uint32_t npsoff_diags_count(const npsoff_diags *sink);
const npsoff_diag *npsoff_diags_get(const npsoff_diags *sink, uint32_t index);
/* Errors and warnings reported (notes not counted), including those past the limit. */
uint32_t npsoff_diags_errors(const npsoff_diags *sink);
uint32_t npsoff_diags_warnings(const npsoff_diags *sink);
/* Diagnostics that arrived after the limit was reached and were not kept. */
uint32_t npsoff_diags_dropped(const npsoff_diags *sink);
/* Sort by file order (line, then column), keeping each note after its diagnostic. */
void npsoff_diags_sort(npsoff_diags *sink);
/* False once an allocation inside the sink has failed (a diagnostic was lost). */
bool npsoff_diags_ok(const npsoff_diags *sink);

/* Adding.  The formatted message is copied.  Returns false when the diagnostic was dropped
 * (rule disabled, limit reached, or no memory); a following note is then dropped too. */
bool npsoff_diags_add(npsoff_diags *sink, npsoff_severity severity, npsoff_rule rule, const char *file,
                      npsoff_span span, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 6, 7)))
#endif
    ;
/* Attach a hint ("did you mean 'x'?") to the diagnostic just added. */
void npsoff_diags_hint(npsoff_diags *sink, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* A note pointing at a related place, attached to the diagnostic just added. */
void npsoff_diags_note(npsoff_diags *sink, const char *file, npsoff_span span, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

/* The rule table. */
const char *npsoff_rule_name(npsoff_rule rule);
const char *npsoff_rule_summary(npsoff_rule rule);
npsoff_severity npsoff_rule_severity(npsoff_rule rule);
/* NPSOFF_RULE_COUNT when no rule has that name. */
npsoff_rule npsoff_rule_lookup(const char *name);
const char *npsoff_severity_name(npsoff_severity severity);

#ifdef __cplusplus
}
#endif
#endif
