/* rewrite.h - the token-preserving rewriter behind `offc normalise`: the same file, every
 * number converted to other units, everything else (comments, spacing, order) kept. */
#ifndef OFFC_REWRITE_H
#define OFFC_REWRITE_H

#include <stdbool.h>
#include <stddef.h>

#include "lang.h"
#include "npsoff/diag.h"
#include "npsoff/npsoff.h"

/* The units to rewrite into: one word per base quantity, as defunits would write it.  NULL
 * keeps the file's own unit for that quantity.  A zero-initialised target changes nothing. */
typedef struct rewrite_target {
    const char *unit[BASE_COUNT];
} rewrite_target;

/* `--units=si`: meters, newtons, kilograms, seconds and radians (the SI unit of angle; a file's
 * default angle unit is degrees, so this converts angles too). */
void rewrite_target_si(rewrite_target *t);

/* Whether `word` can be written as the unit of `base`: it resolves for that quantity, and an
 * angle is 'degrees' or 'radians' (all a file may declare).  When not, why[] says so
 * ("'pounds' is a unit of mass, not force; use 'lbf' (pound-force)"). */
bool rewrite_unit_ok(lang_base base, const char *word, char *why, size_t n);

/* Rewrites the NPSOFF text[0..len) into the target units.  The text is parsed and
 * shape-checked and its defunits resolved; a file with errors is refused (NPSOFF_ERR_INVALID,
 * the errors are in sink, labelled with path).  Otherwise *out is the rewritten text
 * (NUL-terminated, *out_len bytes without the NUL; free it with rewrite_free):
 *   - every number is converted by its dimension's factor from the file's units to the
 *     target's with the compiler's own conversion (conv_rewrite_value), and replaced in place,
 *     in the shortest form that reads back to the same double: compiling the result gives the
 *     doubles compiling the original gives, bit for bit (into SI always; into other units
 *     whenever such a number exists, else the nearest); a number whose value does not change
 *     keeps its original spelling byte for byte;
 *   - the unit words of defunits become the target's, missing fields that now differ from the
 *     defaults are added, and a file without defunits gets a whole block after its leading
 *     comment when the target is not the defaults;
 *   - comments, blank lines, spacing and token order are kept.
 * Rewriting the output again into the same target changes nothing.  Returns NPSOFF_ERR_ARGUMENT
 * for a target word rewrite_unit_ok refuses, NPSOFF_ERR_NOMEM, or NPSOFF_ERR_LIMIT when a
 * converted number overflows or a position cannot be mapped back to the bytes. */
npsoff_status rewrite_units(const char *text, size_t len, const char *path, const rewrite_target *to,
                            npsoff_diags *sink, char **out, size_t *out_len);
void rewrite_free(char *out);

#endif
