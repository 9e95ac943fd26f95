/* fuzz_util.h - what the text fuzz targets share: the trap that makes a broken promise a
 * crash libFuzzer keeps, and the checks every diagnostic must pass, whatever the input. */
#ifndef OFFC_FUZZ_UTIL_H
#define OFFC_FUZZ_UTIL_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "npsoff/diag.h"

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* A broken promise is a crash, so libFuzzer keeps the input and stops; the line says which. */
#define EXPECT(cond)                                                                                         \
    do {                                                                                                     \
        if (!(cond)) {                                                                                       \
            fprintf(stderr, "%s:%d: broken promise: %s\n", __FILE__, __LINE__, #cond);                       \
            __builtin_trap();                                                                                \
        }                                                                                                    \
    } while (0)

/* AddressSanitizer's defaults for these targets (ASAN_OPTIONS still overrides them).  Freed
 * memory waits in a quarantine before it is reused, so a use after free is caught; by default
 * the quarantine holds 256 MB, and an input here allocates well under 1 MB, so every block an
 * input gets is fresh memory the kernel must map and clear: that was a third of each target's
 * time.  32 MB still holds dozens of inputs' frees, so a use after free within an input (or
 * the next ones) is caught as before. */
const char *__asan_default_options(void);
const char *__asan_default_options(void) { return "quarantine_size_mb=32"; }

/* The number of lines a diagnostic may point into: every line the text has, and the one after
 * a final newline (where an unclosed block at the end of the file is reported). */
static inline uint64_t fuzz_lines(const uint8_t *data, size_t size) {
    uint64_t n = 1;
    for (const uint8_t *p = data, *end = data + size; p < end; p++) {
        p = memchr(p, '\n', (size_t)(end - p));
        if (!p) break;
        n++;
    }
    return n;
}

/* Every diagnostic names the file it was given, a rule and a severity that exist, a message,
 * and a span inside the text that reads forwards (line 0 is the whole file). */
static inline void fuzz_check_diags(const npsoff_diags *sink, const char *path, uint64_t lines) {
    uint32_t n = npsoff_diags_count(sink), errors = 0, warnings = 0;
    for (uint32_t i = 0; i < n; i++) {
        const npsoff_diag *d = npsoff_diags_get(sink, i);
        EXPECT(d != NULL);
        EXPECT((unsigned)d->rule < NPSOFF_RULE_COUNT);
        EXPECT(d->severity == NPSOFF_SEV_NOTE || d->severity == NPSOFF_SEV_WARNING ||
               d->severity == NPSOFF_SEV_ERROR);
        EXPECT(d->message != NULL && d->message[0] != '\0');
        EXPECT(d->file != NULL && strcmp(d->file, path) == 0);
        const npsoff_span *s = &d->span;
        EXPECT(s->line <= lines && s->end_line <= lines);
        if (s->line != 0) {
            EXPECT(s->col >= 1 && s->end_line >= s->line);
            EXPECT(s->end_line > s->line || s->end_col >= s->col);
        }
        if (d->severity == NPSOFF_SEV_ERROR) errors++;
        if (d->severity == NPSOFF_SEV_WARNING) warnings++;
    }
    /* The counts include what the limit dropped. */
    EXPECT(npsoff_diags_errors(sink) >= errors && npsoff_diags_warnings(sink) >= warnings);
    EXPECT(npsoff_diags_ok(sink));
}

#endif
