/* check.c - what the lint passes (check_*.c) share: reporting a finding, reading a
 * statement's numbers and spans, and the direction rule. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>

#include "../common/report.h"
#include "check.h"

void check_report(check_ctx *c, npsoff_rule rule, npsoff_span span, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    common_vreport(c->sink, npsoff_rule_severity(rule), rule, c->file->path, span, fmt, ap);
    va_end(ap);
}

void check_vec3(const ast_node *n, uint32_t i, double out[3]) {
    for (int k = 0; k < 3; k++)
        out[k] = n->args[i + (uint32_t)k].v.num;
}

npsoff_span check_args_span(const ast_node *n, uint32_t i, uint32_t j) {
    npsoff_span s = ast_arg_span(&n->args[i]), e = ast_arg_span(&n->args[j]);
    s.end_line = e.end_line;
    s.end_col = e.end_col;
    return s;
}

/* Directions may be off unit length by this much: authors write 0.7071 for 1/sqrt(2). */
#define UNIT_TOL 1e-4

/* A direction: never zero, and (when unit is set) of length 1 within UNIT_TOL. */
void check_direction(check_ctx *c, const ast_node *f, bool unit) {
    double v[3];
    check_vec3(f, 0, v);
    npsoff_span span = check_args_span(f, 0, 2);
    const char *kw = lang_kw_spelling(f->kw);
    double m = fmax(fabs(v[0]), fmax(fabs(v[1]), fabs(v[2])));
    if (m == 0) {
        check_report(c, NPSOFF_RULE_BAD_DIRECTION, span, "'%s' is zero", kw);
        return;
    }
    if (!unit) return;
    /* Scaled by the largest component, so no square overflows. */
    double s[3] = {v[0] / m, v[1] / m, v[2] / m};
    double sl = sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    double len = m * sl;
    if (fabs(len - 1.0) <= UNIT_TOL) return;
    check_report(c, NPSOFF_RULE_BAD_DIRECTION, span, "'%s' has length %.4g; it must be a unit vector", kw,
                 len);
    /* Adding 0.0 turns -0 into 0, which reads better in a suggestion. */
    npsoff_diags_hint(c->sink, "use %.6g %.6g %.6g", s[0] / sl + 0.0, s[1] / sl + 0.0, s[2] / sl + 0.0);
}
