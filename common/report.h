/* report.h - one diagnostic from a printf format and its arguments: what every pass that
 * reports (the parser, the shape checker, the lint passes) adds its findings with. */
#ifndef OFFC_REPORT_H
#define OFFC_REPORT_H

#include <stdarg.h>

#include "npsoff/diag.h"

/* Formats the message into 512 bytes (a longer one is cut there) and adds it to sink. */
void common_vreport(npsoff_diags *sink, npsoff_severity severity, npsoff_rule rule, const char *file,
                    npsoff_span span, const char *fmt, va_list ap);

#endif
