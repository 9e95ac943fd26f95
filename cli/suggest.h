/* suggest.h - "did you mean" for mistyped commands, options and rule names. */
#ifndef OFFC_SUGGEST_H
#define OFFC_SUGGEST_H

#include <stddef.h>

/* The candidate closest to `word` by edit distance (a swap of two neighbours counts as one
 * edit), or NULL when none is close enough to be a likely typo.  Ties go to the earlier one. */
const char *cli_suggest(const char *word, const char *const *candidates, size_t n);

#endif
