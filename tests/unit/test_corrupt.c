/* test_corrupt.c - exhaustive corruption of a small .offb file (examples/cube.off with one
 * polygon's normal turned off Newell's, so that the file stores a normal too; 2.5 kB): every
 * truncation and every single-byte change must either be rejected with a status or load to an
 * object and a view whose every index can be followed safely; never a crash, a hang or a read
 * out of bounds (`make asan` runs it).  A mutant is loaded both as a view and as an IR: the
 * two must agree on the status, and on the object.
 *
 * A changed byte almost always breaks a CRC, so the single-byte pass is run twice: as is
 * (where a change may load only in bytes no CRC covers), and with the section CRCs and the
 * header CRC recomputed after the change (formats/offb.md, sections 4 and 5), so that the
 * checks behind the CRCs see every mutant too; some of the mutants that load are also written
 * back.  Where a section has one encoding of its contents the rewrite must be the mutant's own
 * bytes; in the polygon sections (runs, stored normals), where a reader accepts encodings the
 * writer would not choose (formats/offb.md 8.6), it must load to the very same object, bit
 * for bit, and write again to itself.  The compact file differs from the lossless one only in
 * its geometry sections, and only those are changed in it.  Truncations are tried as cut, and
 * with the header's length and the CRCs made to agree, which leaves them to the section table
 * checks. */
#include "testutil.h"

#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <zlib.h>

#include "normal.h"
#include "npsoff/compiler.h"
#include "npsoff/formats.h"
#include "npsoff/ir.h"
#include "npsoff/load.h"
#include "npsoff/offb.h"

#define CUBE "examples/cube.off"

/* Over a million loads each allocate and free a block: ASan's default 256 MB quarantine makes
 * nearly every one fresh memory and a page fault, doubling the run time.  16 MB still holds
 * the blocks of the last thousands of mutants, so a use after free is still caught.  An
 * ASAN_OPTIONS in the environment overrides this. */
#if defined(__SANITIZE_ADDRESS__)
#define OFFC_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define OFFC_ASAN 1
#endif
#endif
#ifdef OFFC_ASAN
const char *__asan_default_options(void);
const char *__asan_default_options(void) { return "quarantine_size_mb=16"; }
#endif

/* ---- the invariants of a loaded object (fuzz_load.c checks the same ones) ---- */

/* Where the mutant came from, for the failure message. */
static const char *mutant_what;
static size_t mutant_off;
static unsigned mutant_val;

#define EXPECT(cond)                                                                                         \
    do {                                                                                                     \
        if (!(cond))                                                                                         \
            fail_msg("%s, byte %zu = 0x%02x: loaded, but '%s' is false", mutant_what, mutant_off,            \
                     mutant_val, #cond);                                                                     \
    } while (0)

#include "../offb_invariants.h"

/* ---- loading one mutant ---- */

typedef struct tally {
    unsigned long n[NPSOFF_LOAD_STATUS_COUNT];
    unsigned long total;
} tally;

/* Set by the caller: a mutant that loads must be written back, losslessly, to exactly its own
 * bytes (formats/offb.md, section 1: "Writing a loaded object again gives the same bytes") --
 * unless the change was in the string table, which the writer rebuilds in its one canonical
 * order: then the bytes written must load, and write again to themselves. */
static bool rewrite_check, rewrite_exact;
static unsigned long rewritten, rewritten_exact;

static uint8_t *write_back(const npsoff_ir *ir, size_t *n) {
    npsoff_binary_options lossless = {0};
    void *data = NULL;
    npsoff_status st = npsoff_write_binary(ir, &lossless, &data, n, NULL, NULL);
    if (st != NPSOFF_OK)
        fail_msg("%s, byte %zu = 0x%02x: loaded, but writing it again fails (%s)", mutant_what, mutant_off,
                 mutant_val, npsoff_status_string(st));
    return data;
}

static void same_bytes(const uint8_t *a, size_t na, const uint8_t *b, size_t nb, const char *how) {
    size_t diff = 0;
    while (diff < na && diff < nb && a[diff] == b[diff])
        diff++;
    if (na != nb || diff < na)
        fail_msg("%s, byte %zu = 0x%02x: %s differs at byte %zu (%zu bytes, not %zu)", mutant_what,
                 mutant_off, mutant_val, how, diff, na, nb);
}

static void check_rewrite(const npsoff_ir *ir, const uint8_t *buf, size_t size) {
    size_t n = 0;
    uint8_t *data = write_back(ir, &n);
    if (rewrite_exact) {
        same_bytes(data, n, buf, size, "loaded, but written again it");
        rewritten_exact++;
    } else {
        npsoff_ir *again = NULL;
        npsoff_load_error err;
        if (npsoff_load_memory(data, n, &again, &err) != NPSOFF_LOAD_OK)
            fail_msg("%s, byte %zu = 0x%02x: loaded, but what it writes does not: %s", mutant_what,
                     mutant_off, mutant_val, err.message);
        expect_same_object(ir, again);
        size_t n2 = 0;
        uint8_t *data2 = write_back(again, &n2);
        same_bytes(data2, n2, data, n, "written, loaded and written again, it");
        npsoff_free(data2);
        npsoff_ir_free(again);
    }
    npsoff_free(data);
    rewritten++;
}

static void load_one(const uint8_t *buf, size_t size, tally *t) {
    npsoff_ir *ir = NULL;
    npsoff_view *view = NULL;
    npsoff_load_error err, verr;
    memset(&err, 0x5a, sizeof err); /* the loader must fill it in: no stale bytes read as text */
    memset(&verr, 0x5a, sizeof verr);
    npsoff_load_status st = npsoff_load_memory(buf, size, &ir, &err);
    npsoff_load_status vst = npsoff_load_view(buf, size, &view, &verr);
    if ((unsigned)st >= NPSOFF_LOAD_STATUS_COUNT) {
        fail_msg("%s, byte %zu = 0x%02x: status %d is not a load status", mutant_what, mutant_off, mutant_val,
                 st);
        return;
    }
    if (vst != st || (st != NPSOFF_LOAD_OK && strcmp(err.message, verr.message) != 0))
        fail_msg("%s, byte %zu = 0x%02x: the view says %d (%s), the IR %d (%s)", mutant_what, mutant_off,
                 mutant_val, vst, vst ? verr.message : "", st, st ? err.message : "");
    t->n[st]++;
    t->total++;
    if (st == NPSOFF_LOAD_OK) {
        check_object(ir);
        check_view(view);
        npsoff_ir *from_view = NULL;
        assert_int_equal(npsoff_view_to_ir(view, &from_view, NULL), NPSOFF_LOAD_OK);
        expect_same_object(ir, from_view);
        npsoff_ir_free(from_view);
        npsoff_view_free(view);
        if (rewrite_check) check_rewrite(ir, buf, size);
        npsoff_ir_free(ir);
        return;
    }
    if (ir != NULL || view != NULL)
        fail_msg("%s, byte %zu = 0x%02x: rejected, yet *out was set", mutant_what, mutant_off, mutant_val);
    if (err.status != st || !memchr(err.message, '\0', sizeof err.message) || err.message[0] == '\0' ||
        !memchr(err.section, '\0', sizeof err.section))
        fail_msg("%s, byte %zu = 0x%02x: status %d without a proper error record", mutant_what, mutant_off,
                 mutant_val, st);
}

static void report(const char *what, const tally *t) {
    print_message("%s: %lu mutants\n", what, t->total);
    for (int s = 0; s < NPSOFF_LOAD_STATUS_COUNT; s++)
        if (t->n[s])
            print_message("  %7lu  %s%s\n", t->n[s], s == NPSOFF_LOAD_OK ? "loaded (object checked): " : "",
                          npsoff_load_status_string((npsoff_load_status)s));
}

/* ---- the CRCs (formats/offb.md, sections 4 and 5) ---- */

/* Makes every CRC the file's table and header describe match the bytes again, as far as the
 * (possibly mutated) table can be followed inside the file.  Returns the end of the bytes it
 * may have written: a mutated section count can put "entries" past the real table. */
static size_t fix_crcs(uint8_t *buf, size_t size) {
    if (size < NPSOFF_OFFB_HEADER_SIZE) return 0;
    uint64_t n = rd32(buf + NPSOFF_OFFB_H_NSECTIONS);
    if (n > (size - NPSOFF_OFFB_HEADER_SIZE) / NPSOFF_OFFB_ENTRY_SIZE) return 0;
    size_t table_end = NPSOFF_OFFB_HEADER_SIZE + (size_t)n * NPSOFF_OFFB_ENTRY_SIZE;
    for (size_t i = 0; i < n; i++) {
        uint8_t *e = buf + NPSOFF_OFFB_HEADER_SIZE + i * NPSOFF_OFFB_ENTRY_SIZE;
        uint64_t off = rd64(e + NPSOFF_OFFB_E_OFFSET), len = rd64(e + NPSOFF_OFFB_E_LENGTH);
        if (off > size || len > size - off) continue;
        wr32(e + NPSOFF_OFFB_E_CRC, (uint32_t)crc32(0L, buf + off, (uInt)len));
    }
    wr32(buf + NPSOFF_OFFB_H_CRC, 0);
    wr32(buf + NPSOFF_OFFB_H_CRC, (uint32_t)crc32(0L, buf, (uInt)table_end));
    return table_end;
}

/* ---- the object under attack ---- */

typedef struct subject {
    const char *name;
    uint8_t *data;
    size_t size;
} subject;

static npsoff_ir *cube_ir;
static subject lossless = {"cube.offb", NULL, 0}, compact = {"cube.offb --compact", NULL, 0};

static int setup(void **state) {
    (void)state;
    npsoff_diags *sink = npsoff_diags_new(0);
    npsoff_status st = sink ? npsoff_compile_file(CUBE, NULL, sink, &cube_ir) : NPSOFF_ERR_NOMEM;
    npsoff_diags_free(sink);
    if (st != NPSOFF_OK || cube_ir->npolygons < 2) return -1;
    /* The cube's stated normals are Newell's own, so none would be stored: tilt one (by
     * 0.008 rad, beyond what compact mode leaves to the loader) so that the lossless file holds
     * a packed normal and the compact one an octahedral one.  The tilted normal is the
     * octahedral code (32511, 256)'s own, so that one changed byte can make -32768 of it. */
    common_oct_decode(32511, 256, cube_ir->polygons[1].normal);
    npsoff_binary_options lo = {0}, co = {.compact = true};
    void *d = NULL;
    /* Copies in blocks of exactly their size from the C library, so ASan sees a read past the end. */
    if (npsoff_write_binary(cube_ir, &lo, &d, &lossless.size, NULL, NULL) != NPSOFF_OK) return -1;
    lossless.data = malloc(lossless.size);
    memcpy(lossless.data, d, lossless.size);
    npsoff_free(d);
    if (npsoff_write_binary(cube_ir, &co, &d, &compact.size, NULL, NULL) != NPSOFF_OK) return -1;
    compact.data = malloc(compact.size);
    memcpy(compact.data, d, compact.size);
    npsoff_free(d);
    return 0;
}

static int teardown(void **state) {
    (void)state;
    free(lossless.data);
    free(compact.data);
    npsoff_ir_free(cube_ir);
    npsoff_shutdown();
    return 0;
}

/* ---- the tests ---- */

/* The unmutated files load, from any alignment (a misaligned buffer is copied, not refused). */
/* Every load status has its one npsoff_status: the file system's and memory's stay what they
 * are, and every verdict on the bytes is NPSOFF_ERR_INVALID. */
static void test_status_mapping(void **state) {
    (void)state;
    assert_int_equal(npsoff_load_status_to_status(NPSOFF_LOAD_OK), NPSOFF_OK);
    assert_int_equal(npsoff_load_status_to_status(NPSOFF_LOAD_IO), NPSOFF_ERR_IO);
    assert_int_equal(npsoff_load_status_to_status(NPSOFF_LOAD_NOMEM), NPSOFF_ERR_NOMEM);
    for (int s = NPSOFF_LOAD_TRUNCATED; s < NPSOFF_LOAD_STATUS_COUNT; s++)
        assert_int_equal(npsoff_load_status_to_status((npsoff_load_status)s), NPSOFF_ERR_INVALID);
}

/* The one test of whether bytes are an .offb: the signature's first four bytes, so a mangled
 * or cut-short file still goes to the loader, which says what is wrong with it. */
static void test_is_offb(void **state) {
    (void)state;
    assert_true(npsoff_is_offb(NPSOFF_OFFB_SIGNATURE, NPSOFF_OFFB_SIGNATURE_SIZE));
    assert_true(npsoff_is_offb("\x89OFB\n\x1a\n", 7)); /* CR LF turned into LF */
    assert_true(npsoff_is_offb("\x89OFB", 4));
    assert_false(npsoff_is_offb("\x89OF", 3));
    assert_false(npsoff_is_offb("defunits\n", 9));
    assert_false(npsoff_is_offb(NULL, 8));
}

static void test_pristine(void **state) {
    (void)state;
    const subject *subjects[] = {&lossless, &compact};
    for (int s = 0; s < 2; s++) {
        const subject *j = subjects[s];
        uint8_t *buf = malloc(j->size + 8);
        assert_non_null(buf);
        for (size_t shift = 0; shift < 8; shift++) {
            memcpy(buf + shift, j->data, j->size);
            npsoff_ir *ir = NULL;
            npsoff_load_error err;
            npsoff_load_status st = npsoff_load_memory(buf + shift, j->size, &ir, &err);
            if (st != NPSOFF_LOAD_OK) fail_msg("%s at alignment %zu: %s", j->name, shift, err.message);
            mutant_what = j->name;
            mutant_off = 0;
            mutant_val = j->data[0];
            check_object(ir);
            assert_int_equal(ir->npolygons, cube_ir->npolygons);
            assert_int_equal(ir->nvertices, cube_ir->nvertices);
            assert_int_equal(ir->ncorners, cube_ir->ncorners);
            if (s == 0)
                assert_memory_equal(ir->vertices, cube_ir->vertices, ir->nvertices * sizeof *ir->vertices);
            npsoff_ir_free(ir);
        }
        free(buf);
    }
    print_message("cube.offb: %zu bytes lossless, %zu compact\n", lossless.size, compact.size);
}

/* Every proper prefix, each in a block of exactly its length: always rejected.  Then the same
 * prefixes with the header's file length and the CRCs made to agree, which leaves the
 * sections past the end to the section table checks. */
static void truncate_all(const subject *j) {
    for (int patched = 0; patched <= 1; patched++) {
        tally t;
        memset(&t, 0, sizeof t);
        char what[64];
        snprintf(what, sizeof what, "%s truncated%s", j->name, patched ? ", length and CRCs fixed" : "");
        mutant_what = what;
        for (size_t len = 0; len < j->size; len++) {
            uint8_t *buf = malloc(len ? len : 1);
            assert_non_null(buf);
            memcpy(buf, j->data, len);
            if (patched && len >= NPSOFF_OFFB_HEADER_SIZE) {
                for (unsigned i = 0; i < 8; i++)
                    buf[NPSOFF_OFFB_H_LENGTH + i] = (uint8_t)((uint64_t)len >> (8 * i));
                fix_crcs(buf, len);
            }
            mutant_off = len;
            mutant_val = 0;
            load_one(buf, len, &t);
            free(buf);
        }
        if (t.n[NPSOFF_LOAD_OK]) fail_msg("%s: %lu prefixes loaded", what, t.n[NPSOFF_LOAD_OK]);
        report(what, &t);
    }
}

static void test_truncate(void **state) {
    (void)state;
    truncate_all(&lossless);
    truncate_all(&compact);
}

/* Where each byte of a pristine file lies: in the header and section table, in section k
 * (1-based index into the table), or in padding between sections (0). */
enum { IN_HEADER = -1, IN_PADDING = 0 };

static int region_of(const subject *j, size_t off, size_t *table_end) {
    size_t n = rd32(j->data + NPSOFF_OFFB_H_NSECTIONS);
    *table_end = NPSOFF_OFFB_HEADER_SIZE + n * NPSOFF_OFFB_ENTRY_SIZE;
    if (off < *table_end) return IN_HEADER;
    for (size_t i = 0; i < n; i++) {
        const uint8_t *e = j->data + NPSOFF_OFFB_HEADER_SIZE + i * NPSOFF_OFFB_ENTRY_SIZE;
        uint64_t o = rd64(e + NPSOFF_OFFB_E_OFFSET), len = rd64(e + NPSOFF_OFFB_E_LENGTH);
        if (off >= o && off - o < len) return (int)i + 1;
    }
    return IN_PADDING;
}

/* The flags of section k of a pristine file. */
static uint32_t section_flags(const subject *j, int k) {
    return rd32(j->data + NPSOFF_OFFB_HEADER_SIZE + (size_t)(k - 1) * NPSOFF_OFFB_ENTRY_SIZE +
                NPSOFF_OFFB_E_FLAGS);
}

/* The type of section k of a pristine file. */
static uint32_t section_type(const subject *j, int k) {
    return rd32(j->data + NPSOFF_OFFB_HEADER_SIZE + (size_t)(k - 1) * NPSOFF_OFFB_ENTRY_SIZE +
                NPSOFF_OFFB_E_TYPE);
}

/* Whether byte off of section k lies in the string table or in a string reference: changing
 * one changes which strings the writer stores.  Every record keeps its references first. */
static bool in_string_ref(const subject *j, int k, size_t off) {
    const uint8_t *e = j->data + NPSOFF_OFFB_HEADER_SIZE + (size_t)(k - 1) * NPSOFF_OFFB_ENTRY_SIZE;
    size_t record = 0, refs = 4; /* most records: one name */
    switch (section_type(j, k)) {
    case NPSOFF_OFFB_SEC_STRINGS: return true;
    case NPSOFF_OFFB_SEC_UNITS: record = NPSOFF_OFFB_SIZE_UNITS, refs = 20; break;
    case NPSOFF_OFFB_SEC_PHYSICS: record = NPSOFF_OFFB_SIZE_PHYSICS, refs = 8; break;
    case NPSOFF_OFFB_SEC_TEXTURES: return true;
    case NPSOFF_OFFB_SEC_FORCES: record = NPSOFF_OFFB_SIZE_FORCES; break;
    case NPSOFF_OFFB_SEC_GLOBAL_FORCES: record = NPSOFF_OFFB_SIZE_GLOBAL_FORCES; break;
    case NPSOFF_OFFB_SEC_MATERIALS: record = NPSOFF_OFFB_SIZE_MATERIALS; break;
    case NPSOFF_OFFB_SEC_LIGHTS: record = NPSOFF_OFFB_SIZE_LIGHTS; break;
    case NPSOFF_OFFB_SEC_LMODELS: record = NPSOFF_OFFB_SIZE_LMODELS; break;
    case NPSOFF_OFFB_SEC_CONTROLS: record = NPSOFF_OFFB_SIZE_CONTROLS; break;
    case NPSOFF_OFFB_SEC_MAPPINGS: record = NPSOFF_OFFB_SIZE_MAPPINGS; break;
    case NPSOFF_OFFB_SEC_MESHES: record = NPSOFF_OFFB_SIZE_MESHES; break;
    case NPSOFF_OFFB_SEC_PRIMITIVES: record = NPSOFF_OFFB_SIZE_PRIMITIVES; break;
    default: return false; /* geometry: no strings */
    }
    return (off - rd64(e + NPSOFF_OFFB_E_OFFSET)) % record < refs;
}

/* Whether section k holds the polygons' encoding, where a reader accepts more than one
 * encoding of the same object (formats/offb.md 8.6). */
static bool in_encoding(const subject *j, int k) {
    switch (section_type(j, k)) {
    case NPSOFF_OFFB_SEC_POLYGONS:
    case NPSOFF_OFFB_SEC_CORNER_RUNS:
    case NPSOFF_OFFB_SEC_CORNER_OFFSETS:
    case NPSOFF_OFFB_SEC_ATTRIBUTE_RUNS:
    case NPSOFF_OFFB_SEC_NORMAL_RUNS:
    case NPSOFF_OFFB_SEC_NORMALS:
    case NPSOFF_OFFB_SEC_PACKED_NORMALS:
    case NPSOFF_OFFB_SEC_NORMAL_CODES:
    case NPSOFF_OFFB_SEC_LINE_RUNS: return true;
    default: return false;
    }
}

/* Recomputes the CRC of section k and then the header's, the table being pristine. */
static void fix_section_crc(uint8_t *buf, int k, size_t table_end) {
    uint8_t *e = buf + NPSOFF_OFFB_HEADER_SIZE + (size_t)(k - 1) * NPSOFF_OFFB_ENTRY_SIZE;
    uint64_t o = rd64(e + NPSOFF_OFFB_E_OFFSET), len = rd64(e + NPSOFF_OFFB_E_LENGTH);
    wr32(e + NPSOFF_OFFB_E_CRC, (uint32_t)crc32(0L, buf + o, (uInt)len));
    wr32(buf + NPSOFF_OFFB_H_CRC, 0);
    wr32(buf + NPSOFF_OFFB_H_CRC, (uint32_t)crc32(0L, buf, (uInt)table_end));
}

/* Which offsets a pass changes. */
typedef enum scope { EVERY_BYTE, COMPACT_SECTIONS } scope;

/* Each of the 255 other values at each offset in scope.  With fix, the CRCs are made to agree
 * after the change; padding is then left out, since no CRC covers it and the pass without fix
 * has loaded exactly those mutants already. */
static void mutate_all(const subject *j, bool fix, scope sc) {
    tally t;
    memset(&t, 0, sizeof t);
    char what[128];
    snprintf(what, sizeof what, "%s, one byte changed%s%s", j->name,
             sc == COMPACT_SECTIONS ? " in the compact sections and their table entries" : "",
             fix ? ", CRCs recomputed" : "");
    mutant_what = what;
    uint8_t *buf = malloc(j->size);
    assert_non_null(buf);
    memcpy(buf, j->data, j->size);
    for (size_t off = 0; off < j->size; off++) {
        size_t table_end;
        int region = region_of(j, off, &table_end);
        if (fix && region == IN_PADDING) continue;
        if (sc == COMPACT_SECTIONS) {
            /* the file flags, a compact section's bytes or its table entry */
            bool in = off == NPSOFF_OFFB_H_FLAGS;
            if (region > 0) in = (section_flags(j, region) & NPSOFF_OFFB_SF_COMPACT) != 0;
            if (region == IN_HEADER && off >= NPSOFF_OFFB_HEADER_SIZE)
                in = (section_flags(j, (int)((off - NPSOFF_OFFB_HEADER_SIZE) / NPSOFF_OFFB_ENTRY_SIZE) + 1) &
                      NPSOFF_OFFB_SF_COMPACT) != 0;
            if (!in) continue;
        }
        uint8_t orig = j->data[off];
        unsigned long loaded = t.n[NPSOFF_LOAD_OK];
        for (unsigned v = 0; v < 256; v++) {
            if (v == orig) continue;
            buf[off] = (uint8_t)v;
            size_t dirty = 0;
            if (fix && region == IN_HEADER) {
                dirty = fix_crcs(buf, j->size);
            } else if (fix) {
                fix_section_crc(buf, region, table_end);
                dirty = table_end;
            }
            mutant_off = off;
            mutant_val = v;
            /* Two values per offset (a low and a high bit flipped) are also written back: all
             * 255 would add half again to the run time for little more. */
            rewrite_check =
                fix && sc == EVERY_BYTE && region > 0 && (v == (orig ^ 0x01u) || v == (orig ^ 0x80u));
            rewrite_exact = region > 0 && !in_string_ref(j, region, off) && !in_encoding(j, region);
            load_one(buf, j->size, &t);
            rewrite_check = false;
            buf[off] = orig;
            memcpy(buf, j->data, dirty);
        }
        /* Without the CRCs fixed, a change loads only where no CRC looks: padding, and file
         * flag bits 16-31, which readers ignore. */
        if (!fix && t.n[NPSOFF_LOAD_OK] != loaded && region != IN_PADDING && off != NPSOFF_OFFB_H_FLAGS + 2 &&
            off != NPSOFF_OFFB_H_FLAGS + 3)
            fail_msg("%s: %lu changes of byte %zu (region %d) loaded although a CRC covers it", what,
                     t.n[NPSOFF_LOAD_OK] - loaded, off, region);
    }
    free(buf);
    if (fix) {
        /* The checks behind the CRCs must have seen mutants. */
        assert_true(t.n[NPSOFF_LOAD_BAD_VALUE] > 0);
        assert_true(t.n[NPSOFF_LOAD_OK] > 0);
        if (sc == EVERY_BYTE) assert_true(t.n[NPSOFF_LOAD_BAD_INDEX] > 0 && t.n[NPSOFF_LOAD_BAD_STRING] > 0);
    } else {
        assert_true(t.n[NPSOFF_LOAD_BAD_CRC] > 0);
    }
    report(what, &t);
    if (rewritten)
        print_message(
            "  (%lu of those loaded were written back: %lu byte for byte the mutant, the others the\n"
            "   same object and a fixpoint)\n",
            rewritten, rewritten_exact);
    rewritten = rewritten_exact = 0;
}

/* cube.offb, every byte.  The compact file differs only in its geometry sections, so only
 * those are changed in it (with the CRCs fixed: without, they would all stop at the CRC). */
static void test_mutate(void **state) {
    (void)state;
    mutate_all(&lossless, false, EVERY_BYTE);
}

static void test_mutate_fixed_crc(void **state) {
    (void)state;
    mutate_all(&lossless, true, EVERY_BYTE);
    mutate_all(&compact, true, COMPACT_SECTIONS);
}

int main(int argc, char **argv) {
    /* A test name as argument runs only that test. */
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_status_mapping), cmocka_unit_test(test_is_offb),
        cmocka_unit_test(test_pristine),       cmocka_unit_test(test_truncate),
        cmocka_unit_test(test_mutate),         cmocka_unit_test(test_mutate_fixed_crc),
    };
    return cmocka_run_group_tests_name("corrupt", tests, setup, teardown);
}
