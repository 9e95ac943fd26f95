/* fuzz_load.c - libFuzzer target: the runtime's validating loader on arbitrary bytes.  Any
 * crash, leak, hang or sanitizer report is a bug, and so is an object or view that loads but
 * breaks an invariant the loader promises (formats/offb.md, section 11: every index can be
 * followed, every run tiles the polygons).  Each input is loaded three ways:
 *   - from an 8-byte-aligned copy, which lets the loader use the bytes in place (zero-copy),
 *     as a view and as an IR, which must agree on the status and on the object;
 *   - from a misaligned copy, which makes it copy: the answer must be the same;
 *   - with the header's file length and every CRC made to agree with the bytes, so the
 *     fuzzer's mutations reach the checks behind the CRCs instead of stopping at them.
 * test_corrupt.c checks the same invariants exhaustively on one small file. */
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "npsoff/ir.h"
#include "npsoff/load.h"
#include "npsoff/offb.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define EXPECT(cond)                                                                                         \
    do {                                                                                                     \
        if (!(cond)) __builtin_trap();                                                                       \
    } while (0)

#include "../offb_invariants.h"

/* Makes every CRC the file's table and header describe match the bytes again, as far as the
 * (possibly mutated) table can be followed inside the file. */
static void fix_crcs(uint8_t *buf, size_t size) {
    if (size < NPSOFF_OFFB_HEADER_SIZE) return;
    uint64_t n = rd32(buf + NPSOFF_OFFB_H_NSECTIONS);
    if (n > (size - NPSOFF_OFFB_HEADER_SIZE) / NPSOFF_OFFB_ENTRY_SIZE) return;
    size_t table_end = NPSOFF_OFFB_HEADER_SIZE + (size_t)n * NPSOFF_OFFB_ENTRY_SIZE;
    for (size_t i = 0; i < n; i++) {
        uint8_t *e = buf + NPSOFF_OFFB_HEADER_SIZE + i * NPSOFF_OFFB_ENTRY_SIZE;
        uint64_t off = rd64(e + NPSOFF_OFFB_E_OFFSET), len = rd64(e + NPSOFF_OFFB_E_LENGTH);
        if (off > size || len > size - off) continue;
        wr32(e + NPSOFF_OFFB_E_CRC, (uint32_t)crc32(0L, buf + off, (uInt)len));
    }
    wr32(buf + NPSOFF_OFFB_H_CRC, 0);
    wr32(buf + NPSOFF_OFFB_H_CRC, (uint32_t)crc32(0L, buf, (uInt)table_end));
}

/* Loads buf as an IR and as a view and checks the outcome; returns the status. */
static npsoff_load_status load_check(const uint8_t *buf, size_t size) {
    npsoff_ir *ir = NULL;
    npsoff_view *view = NULL;
    npsoff_load_error err, verr;
    npsoff_load_status st = npsoff_load_memory(buf, size, &ir, &err);
    npsoff_load_status vst = npsoff_load_view(buf, size, &view, &verr);
    EXPECT((unsigned)st < NPSOFF_LOAD_STATUS_COUNT);
    /* Reading memory cannot fail for I/O reasons. */
    EXPECT(st != NPSOFF_LOAD_IO);
    EXPECT(vst == st);
    if (st == NPSOFF_LOAD_OK) {
        check_object(ir);
        check_view(view);
        npsoff_ir *from_view = NULL;
        EXPECT(npsoff_view_to_ir(view, &from_view, NULL) == NPSOFF_LOAD_OK);
        expect_same_object(ir, from_view);
        npsoff_ir_free(from_view);
        npsoff_view_free(view);
        npsoff_ir_free(ir);
    } else {
        EXPECT(ir == NULL && view == NULL);
        EXPECT(err.status == st && memchr(err.message, '\0', sizeof err.message) != NULL &&
               memchr(err.section, '\0', sizeof err.section) != NULL);
        EXPECT(strcmp(err.message, verr.message) == 0);
    }
    return st;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    /* malloc's blocks are aligned for any type (at least 8 bytes), and each copy ends where its
     * block does, so ASan sees a read one byte past the input. */
    uint8_t *aligned = malloc(size ? size : 1);
    uint8_t *block = malloc(size + 1);
    if (!aligned || !block) {
        free(aligned);
        free(block);
        return 0;
    }
    if (size) memcpy(aligned, data, size);
    npsoff_load_status st = load_check(aligned, size);

    uint8_t *misaligned = block + 1;
    if (size) memcpy(misaligned, data, size);
    EXPECT(load_check(misaligned, size) == st);
    free(block);

    if (size >= NPSOFF_OFFB_HEADER_SIZE) {
        for (unsigned i = 0; i < 8; i++)
            aligned[NPSOFF_OFFB_H_LENGTH + i] = (uint8_t)((uint64_t)size >> (8 * i));
        fix_crcs(aligned, size);
        load_check(aligned, size);
    }
    free(aligned);
    return 0;
}
