/* report.h - one diagnostic from a printf format and its arguments: what every pass that
 * reports (the parser, the shape checker, the lint passes) adds its findings with. */
#ifndef OFFC_REPORT_H
#define OFFC_REPORT_H

#include <stdarg.h>
#include <stdint.h>

#include "npsoff/diag.h"

/* Formats the message into 512 bytes (a longer one is cut there) and adds it to sink. */
void common_vreport(npsoff_diags *sink, npsoff_severity severity, npsoff_rule rule, const char *file,
                    npsoff_span span, const char *fmt, va_list ap);

/* A new, empty sink with the limit and the disabled rules of like: for a part of a file
 * checked on its own, whose findings common_diags_append adds to like later.  NULL when out of
 * memory. */
npsoff_diags *common_diags_new_like(const npsoff_diags *like);
/* Adds every diagnostic of src to dst, in order, as if they had been added to dst directly:
 * dst's limit and counts apply, and what src counted but did not keep is counted in dst too.
 * Lines move by line_delta. */
void common_diags_append(npsoff_diags *dst, const npsoff_diags *src, int64_t line_delta);

#endif
