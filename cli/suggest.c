/* suggest.c - pick the likeliest intended word for a typo, by optimal string alignment distance. */
#include "suggest.h"

#include <stdint.h>
#include <string.h>

/* Longer words are not typed by hand; refusing them keeps the rows on the stack. */
#define SUGGEST_MAX 64

/* Edits (insert, delete, substitute, swap neighbours) that turn a into b; SIZE_MAX if either
 * is too long to bother. */
static size_t distance(const char *a, const char *b) {
    size_t la = strlen(a), lb = strlen(b);
    if (la > SUGGEST_MAX || lb > SUGGEST_MAX) return SIZE_MAX;
    /* Three rows suffice: a swap looks two rows back. */
    size_t rows[3][SUGGEST_MAX + 1];
    size_t *prev2 = rows[0], *prev = rows[1], *cur = rows[2];
    for (size_t j = 0; j <= lb; j++)
        prev[j] = j;
    for (size_t i = 1; i <= la; i++) {
        cur[0] = i;
        for (size_t j = 1; j <= lb; j++) {
            size_t cost = a[i - 1] != b[j - 1];
            size_t best = prev[j - 1] + cost;
            if (prev[j] + 1 < best) best = prev[j] + 1;
            if (cur[j - 1] + 1 < best) best = cur[j - 1] + 1;
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] && prev2[j - 2] + 1 < best)
                best = prev2[j - 2] + 1;
            cur[j] = best;
        }
        size_t *t = prev2;
        prev2 = prev;
        prev = cur;
        cur = t;
    }
    return prev[lb];
}

const char *cli_suggest(const char *word, const char *const *candidates, size_t n) {
    /* One slip per four letters: "lnt" finds "lint", but "x" does not become "info". */
    size_t allowed = 1 + strlen(word) / 4, best_distance = SIZE_MAX;
    const char *best = NULL;
    for (size_t i = 0; i < n; i++) {
        size_t d = distance(word, candidates[i]);
        if (d <= allowed && d < best_distance) {
            best = candidates[i];
            best_distance = d;
        }
    }
    return best;
}
