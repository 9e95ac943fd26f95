/* fuzz_parse.c - libFuzzer target: the whole lint pipeline on arbitrary bytes.  Any crash,
 * leak, hang or sanitizer report is a bug; diagnostics are the expected outcome. */
#include <stddef.h>
#include <stdint.h>

#include "npsoff/compiler.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    npsoff_diags *sink = npsoff_diags_new(200);
    if (!sink) return 0;
    npsoff_lint_stats stats;
    npsoff_status st = npsoff_lint_buffer("fuzz.off", data, size, NULL, sink, &stats);
    /* Reading memory cannot fail for I/O reasons. */
    if (st == NPSOFF_ERR_IO) __builtin_trap();
    npsoff_diags_sort(sink);
    npsoff_diags_free(sink);
    return 0;
}
