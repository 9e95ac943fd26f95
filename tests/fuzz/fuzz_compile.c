/* fuzz_compile.c - libFuzzer target for the compiler (compiler/): text to IR, the way
 * `offc lint` and `offc convert` compile it (the parser streams polygons into the IR builder,
 * then the name, unit, geometry and physics checks, lowering and computed defaults).  Only
 * compiler/ is instrumented for coverage (see the Makefile): the front end has fuzz_parse, and
 * coverage there would only dilute this target's.  Besides any crash, leak or sanitizer
 * report, these are bugs:
 *   - a status other than NPSOFF_OK (an IR) or NPSOFF_ERR_INVALID (errors in the sink):
 *     compiling memory cannot fail for I/O, and these inputs are far from any memory limit;
 *   - an IR with errors reported, or errors without a diagnostic; a diagnostic outside the
 *     text (fuzz_util.h);
 *   - an IR the loader would refuse (offb_invariants.h): every index followed, no NaN, every
 *     range inside its array, mapping keys in order;
 *   - any difference between the one-pass compile and the compile in parts, cut at every split
 *     point on two threads (docs/compiler.md): the same status, diagnostics and IR bytes. */
#include <stdbool.h>

#include <string.h>

#include "fuzz_util.h"
#include "npsoff/compiler.h"
#include "npsoff/formats.h"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#include "../offb_invariants.h"
#pragma GCC diagnostic pop

int LLVMFuzzerInitialize(int *argc, char ***argv) {
    (void)argc;
    (void)argv;
    npsoff_diags *sink = npsoff_diags_new(0);
    EXPECT(sink != NULL);
    /* Read the UDUNITS-2 database now, not in the first input that names a unit beyond the
     * built-in spellings: that costs 20 ms and would be charged to one input's time. */
    static const char warm[] = "defunits\n dimension feet\ndefend\n";
    npsoff_ir *ir = NULL;
    EXPECT(npsoff_compile_buffer("warm.off", warm, sizeof warm - 1, NULL, sink, &ir) == NPSOFF_OK);
    npsoff_ir_free(ir);
    npsoff_diags_free(sink);
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    static const char path[] = "fuzz.off";
    /* Verbose: the notes on what was computed or assumed are code to cover too. */
    static const npsoff_lint_options verbose = {.verbose = true};
    /* A sink of its own: libFuzzer takes an input that mallocs more than it frees for a leak,
     * and runs it again under LeakSanitizer, slowly. */
    npsoff_diags *sink = npsoff_diags_new(0);
    EXPECT(sink != NULL);
    npsoff_ir *ir = NULL;
    npsoff_status st = npsoff_compile_buffer(path, data, size, &verbose, sink, &ir);
    EXPECT(st == NPSOFF_OK || st == NPSOFF_ERR_INVALID);
    EXPECT((st == NPSOFF_OK) == (ir != NULL));
    EXPECT((st == NPSOFF_OK) == (npsoff_diags_errors(sink) == 0));
    EXPECT(npsoff_diags_errors(sink) == 0 || npsoff_diags_count(sink) > 0);
    fuzz_check_diags(sink, path, fuzz_lines(data, size));
    if (ir) check_object(ir);

    /* In parts: every split point a cut, two threads. */
    static const npsoff_lint_options parts = {.verbose = true, .threads = 2, .part_bytes = 1};
    npsoff_diags *sink2 = npsoff_diags_new(0);
    EXPECT(sink2 != NULL);
    npsoff_ir *ir2 = NULL;
    EXPECT(npsoff_compile_buffer(path, data, size, &parts, sink2, &ir2) == st);
    EXPECT(npsoff_diags_count(sink2) == npsoff_diags_count(sink) &&
           npsoff_diags_errors(sink2) == npsoff_diags_errors(sink) &&
           npsoff_diags_warnings(sink2) == npsoff_diags_warnings(sink));
    for (uint32_t i = 0; i < npsoff_diags_count(sink); i++) {
        const npsoff_diag *x = npsoff_diags_get(sink, i), *y = npsoff_diags_get(sink2, i);
        EXPECT(x->rule == y->rule && x->severity == y->severity && x->attached == y->attached &&
               memcmp(&x->span, &y->span, sizeof x->span) == 0 && strcmp(x->message, y->message) == 0 &&
               (x->hint == NULL) == (y->hint == NULL) && (!x->hint || strcmp(x->hint, y->hint) == 0));
    }
    EXPECT((ir == NULL) == (ir2 == NULL));
    if (ir && ir2) {
        void *a = NULL, *b = NULL;
        size_t na = 0, nb = 0;
        npsoff_status wa = npsoff_write_binary(ir, NULL, &a, &na, NULL, NULL),
                      wb = npsoff_write_binary(ir2, NULL, &b, &nb, NULL, NULL);
        EXPECT(wa == wb && na == nb && (wa != NPSOFF_OK || memcmp(a, b, na) == 0));
        npsoff_free(a);
        npsoff_free(b);
    }
    npsoff_ir_free(ir2);
    npsoff_diags_free(sink2);
    npsoff_ir_free(ir);
    npsoff_diags_free(sink);
    return 0;
}
