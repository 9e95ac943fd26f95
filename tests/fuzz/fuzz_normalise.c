/* fuzz_normalise.c - libFuzzer target for `offc normalise` (compiler/normalise.c): arbitrary
 * text rewritten into SI (inputs of even length) or into US customary units (odd).  Only normalise.c is
 * instrumented for coverage (see the Makefile).  Besides any crash, leak or sanitizer report, these are bugs:
 *   - a status other than NPSOFF_OK, NPSOFF_ERR_INVALID (the file has errors: then and only
 *     then the sink holds one) or NPSOFF_ERR_LIMIT (a number overflows in the new units);
 *   - output without its NUL, or a diagnostic outside the text (fuzz_util.h);
 *   - a rewrite whose output, rewritten again into the same units, changes at all: compiler.h
 *     promises that normalising is idempotent, and this also proves the output parses and its
 *     units resolve. */
#include <stdbool.h>
#include <string.h>

#include "fuzz_util.h"
#include "npsoff/compiler.h"

static npsoff_normalise_target si, customary;

int LLVMFuzzerInitialize(int *argc, char ***argv) {
    (void)argc;
    (void)argv;
    npsoff_normalise_target_si(&si);
    /* What an American user asks for: every base quantity changes, so every number converts. */
    static const char *const words[NPSOFF_QUANTITY_COUNT] = {"feet", "lbf", "slugs", "seconds", "degrees"};
    char why[256];
    for (int b = 0; b < NPSOFF_QUANTITY_COUNT; b++) {
        /* This also reads the UDUNITS-2 database once, before the first input. */
        EXPECT(npsoff_normalise_unit_ok((npsoff_quantity)b, words[b], why, sizeof why));
        customary.unit[b] = words[b];
    }
    return 0;
}

static void rewrite_into(const npsoff_normalise_target *to, const char *text, size_t size, uint64_t lines) {
    static const char path[] = "fuzz.off";
    /* A sink of its own: libFuzzer takes an input that mallocs more than it frees for a leak,
     * and runs it again under LeakSanitizer, slowly. */
    npsoff_diags *sink = npsoff_diags_new(0);
    EXPECT(sink != NULL);
    char *out = NULL;
    size_t out_len = 0;
    npsoff_status st = npsoff_normalise_buffer(path, text, size, to, sink, &out, &out_len);
    EXPECT(st == NPSOFF_OK || st == NPSOFF_ERR_INVALID || st == NPSOFF_ERR_LIMIT);
    EXPECT((st == NPSOFF_ERR_INVALID) == (npsoff_diags_errors(sink) > 0));
    EXPECT((st == NPSOFF_OK) == (out != NULL));
    fuzz_check_diags(sink, path, lines);
    npsoff_diags_clear(sink);
    if (st != NPSOFF_OK) {
        npsoff_diags_free(sink);
        return;
    }
    EXPECT(out[out_len] == '\0');

    char *again = NULL;
    size_t again_len = 0;
    EXPECT(npsoff_normalise_buffer("normalised.off", out, out_len, to, sink, &again, &again_len) ==
           NPSOFF_OK);
    EXPECT(npsoff_diags_errors(sink) == 0);
    EXPECT(again_len == out_len && memcmp(again, out, out_len) == 0);
    npsoff_normalise_free(again);
    npsoff_normalise_free(out);
    npsoff_diags_free(sink);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    /* One target an input, chosen by its length so that the same input always takes the same
     * one: both at every run would halve the executions for no more coverage. */
    rewrite_into(size % 2 ? &customary : &si, (const char *)data, size, fuzz_lines(data, size));
    return 0;
}
