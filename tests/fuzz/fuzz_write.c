/* fuzz_write.c - libFuzzer target for the writers (formats/ascii.c and formats/binary.c).
 * Each input is compiled once; when it gives an IR, that IR is written as canonical text and
 * as .offb (lossless and compact), and the round trips the writers promise are checked
 * (formats/npsoff.md section 19, formats/offb.md section 1):
 *   - the loader accepts every binary the writer makes, and the lossless one gives back the
 *     object bit for bit (offb_invariants.h), whose text is the IR's text and whose binary is
 *     the same bytes again (so the writers are deterministic, too);
 *   - text -> binary -> text is stable: the canonical text compiles (without a diagnostic when
 *     the source had none), its binary loads, and that object's text is the same bytes.
 * Only the writers are instrumented for coverage (see the Makefile): the compiler that makes
 * the IR has fuzz_compile, and its coverage would drown this target's.  Any crash, leak,
 * sanitizer report or broken promise is a bug. */
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_util.h"
#include "npsoff/compiler.h"
#include "npsoff/formats.h"
#include "npsoff/load.h"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#include "../offb_invariants.h"
#pragma GCC diagnostic pop

int LLVMFuzzerInitialize(int *argc, char ***argv) {
    (void)argc;
    (void)argv;
    npsoff_diags *sink = npsoff_diags_new(0);
    EXPECT(sink != NULL);
    /* Read the UDUNITS-2 database now, not during the first input that needs it. */
    static const char warm[] = "defunits\n dimension feet\ndefend\n";
    npsoff_ir *ir = NULL;
    EXPECT(npsoff_compile_buffer("warm.off", warm, sizeof warm - 1, NULL, sink, &ir) == NPSOFF_OK);
    npsoff_ir_free(ir);
    npsoff_diags_free(sink);
    return 0;
}

typedef struct blob {
    void *data;
    size_t size;
} blob;

static bool same_blob(blob a, blob b) { return a.size == b.size && memcmp(a.data, b.data, a.size) == 0; }

static blob text_of(const npsoff_ir *ir) {
    blob t = {NULL, 0};
    char *text = NULL;
    EXPECT(npsoff_write_ascii(ir, &text, &t.size) == NPSOFF_OK);
    EXPECT(text != NULL && text[t.size] == '\0');
    t.data = text;
    return t;
}

/* The lossless binary of ir; the writer must take any IR the compiler makes. */
static blob binary_of(const npsoff_ir *ir) {
    blob b = {NULL, 0};
    npsoff_binary_options lossless = {.compact = false};
    double max_error = -1, max_normal_error = -1;
    EXPECT(npsoff_write_binary(ir, &lossless, &b.data, &b.size, &max_error, &max_normal_error) == NPSOFF_OK);
    EXPECT(max_error == 0 && max_normal_error == 0);
    return b;
}

static npsoff_ir *load(blob b) {
    npsoff_ir *ir = NULL;
    npsoff_load_error err;
    EXPECT(npsoff_load_memory(b.data, b.size, &ir, &err) == NPSOFF_LOAD_OK);
    check_object(ir);
    return ir;
}

static void free_blob(blob b) { npsoff_free(b.data); }

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    /* A sink of its own: libFuzzer takes an input that mallocs more than it frees for a leak,
     * and runs it again under LeakSanitizer, slowly. */
    npsoff_diags *sink = npsoff_diags_new(0);
    EXPECT(sink != NULL);
    npsoff_ir *ir0 = NULL;
    npsoff_status st = npsoff_compile_buffer("fuzz.off", data, size, NULL, sink, &ir0);
    bool quiet = npsoff_diags_count(sink) == 0 && npsoff_diags_dropped(sink) == 0;
    npsoff_diags_free(sink);
    if (st != NPSOFF_OK) return 0;

    /* binary -> text, and a loaded object written again: the same bytes both ways. */
    blob t1 = text_of(ir0), b1 = binary_of(ir0);
    npsoff_ir *ir1 = load(b1);
    expect_same_object(ir0, ir1);
    blob t_loaded = text_of(ir1), b_loaded = binary_of(ir1);
    EXPECT(same_blob(t1, t_loaded));
    EXPECT(same_blob(b1, b_loaded));
    free_blob(t_loaded);
    free_blob(b_loaded);
    npsoff_ir_free(ir1);

    /* Compact: quantised, so only that it is written (or refused for a vertex beyond float32)
     * and loads. */
    npsoff_binary_options compact = {.compact = true};
    blob bc = {NULL, 0};
    double max_error = -1, max_normal_error = -1;
    npsoff_status cst = npsoff_write_binary(ir0, &compact, &bc.data, &bc.size, &max_error, &max_normal_error);
    EXPECT(cst == NPSOFF_OK || cst == NPSOFF_ERR_LIMIT);
    if (cst == NPSOFF_OK) {
        EXPECT(max_error >= 0 && max_normal_error >= 0);
        npsoff_ir_free(load(bc));
        free_blob(bc);
    }

    /* text -> binary -> text */
    sink = npsoff_diags_new(0);
    EXPECT(sink != NULL);
    npsoff_ir *ir2 = NULL;
    EXPECT(npsoff_compile_buffer("canonical.off", t1.data, t1.size, NULL, sink, &ir2) == NPSOFF_OK);
    EXPECT(!quiet || npsoff_diags_count(sink) == 0);
    npsoff_diags_free(sink);
    blob b2 = binary_of(ir2);
    npsoff_ir *ir3 = load(b2);
    blob t2 = text_of(ir3);
    EXPECT(same_blob(t1, t2));

    /* Loaded objects may point into their bytes: free them first. */
    npsoff_ir_free(ir3);
    npsoff_ir_free(ir2);
    npsoff_ir_free(ir0);
    free_blob(t2);
    free_blob(b2);
    free_blob(b1);
    free_blob(t1);
    return 0;
}
