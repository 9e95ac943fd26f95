/* error.c - what the runtime refused, in words: every call that returns a status other than
 * NPSOFF_OK writes one line into a buffer of the calling thread before it returns (rt_fail),
 * and npsoff_runtime_error reads it.  A buffer per thread, as errno is, because many calls
 * that can fail take a const environment (a getter given a stale handle) and
 * npsoff_env_create fails before there is an environment to hold a message. */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "rt_internal.h"

static _Thread_local char detail[RT_DETAIL_SIZE];
static _Thread_local npsoff_status detail_status;

const char *npsoff_runtime_error(void) { return detail; }

npsoff_status rt_fail(npsoff_status status, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(detail, sizeof detail, fmt, ap);
    va_end(ap);
    if (n < 0) snprintf(detail, sizeof detail, "%s", npsoff_status_string(status));
    detail_status = status;
    return status;
}

npsoff_status rt_refine(const char *kind, const char *name, size_t index) {
    char inner[RT_DETAIL_SIZE];
    memcpy(inner, detail, sizeof inner);
    if (name && name[0]) return rt_fail(detail_status, "%s '%s': %s", kind, name, inner);
    return rt_fail(detail_status, "%s %zu (unnamed): %s", kind, index + 1, inner);
}

npsoff_status rt_stale(const char *what) {
    return rt_fail(NPSOFF_ERR_STALE, "the %s handle is null or stale (what it named was removed)", what);
}

npsoff_status rt_null(const char *what) { return rt_fail(NPSOFF_ERR_ARGUMENT, "%s is NULL", what); }

npsoff_status rt_nomem(const char *what) { return rt_fail(NPSOFF_ERR_NOMEM, "out of memory %s", what); }

void rt_fmt3(char *buf, size_t size, const double v[3]) {
    snprintf(buf, size, "(%g, %g, %g)", v[0], v[1], v[2]);
}
