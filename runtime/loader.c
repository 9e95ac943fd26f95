/* loader.c - the runtime's validating .offb reader, format version 2 (formats/offb.md
 * section 11): the file's structure first (signature, header, section table, lengths), then
 * one pass over every section's bytes that checks its CRC and, while a block is still in the
 * cache, the values of the big arrays (vertices finite, corners below the vertex count, stored
 * normals finite); then the small sections decoded field by field and every run checked.
 * Problems are remembered per kind, the earliest in the file winning, and reported in the
 * order strings, indices, values.  What passes becomes an npsoff_view whose geometry points
 * into the file's bytes (view.c builds the full IR from it).  The public entry points that
 * make a view (npsoff_load_view, npsoff_load_view_file, npsoff_view_free) are at the end. */
#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h> /* vsnprintf only: the runtime formats messages, it never prints */
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../common/alloc.h"
#include "../common/crc32.h"
#include "npsoff/defaults.h"
#include "npsoff/ir.h"
#include "npsoff/load.h"
#include "npsoff/offb.h"
#include "loader.h"

/* One allocation: this header, then the view's decoded arrays. */
typedef struct view_block {
    npsoff_view view;
    void *map; /* the file's mapping (npsoff_load_view_file), or NULL */
    size_t map_size;
    void *buffer; /* the file read into memory, or an aligned copy of the input, or NULL */
} view_block;

bool npsoff_is_offb(const void *data, size_t size) {
    return data && size >= 4 && memcmp(data, NPSOFF_OFFB_SIGNATURE, 4) == 0;
}

const char *npsoff_load_status_string(npsoff_load_status status) {
    switch (status) {
    case NPSOFF_LOAD_OK: return "success";
    case NPSOFF_LOAD_IO: return "the file could not be read";
    case NPSOFF_LOAD_NOMEM: return "out of memory";
    case NPSOFF_LOAD_TRUNCATED: return "the file is truncated";
    case NPSOFF_LOAD_BAD_SIGNATURE: return "not an .offb file (or mangled in transfer)";
    case NPSOFF_LOAD_BAD_VERSION: return "an .offb major version this reader does not know";
    case NPSOFF_LOAD_BAD_FLOAT: return "the float check failed (not IEEE 754 little-endian)";
    case NPSOFF_LOAD_BAD_HEADER: return "inconsistent header";
    case NPSOFF_LOAD_BAD_SECTION: return "bad section table entry";
    case NPSOFF_LOAD_UNKNOWN_CRITICAL: return "an unknown critical section";
    case NPSOFF_LOAD_BAD_CRC: return "CRC mismatch";
    case NPSOFF_LOAD_MISSING_SECTION: return "a required section is missing or repeated";
    case NPSOFF_LOAD_BAD_LENGTH: return "a section length disagrees with its count";
    case NPSOFF_LOAD_BAD_STRING: return "bad string reference";
    case NPSOFF_LOAD_BAD_INDEX: return "index out of range";
    case NPSOFF_LOAD_BAD_VALUE: return "a value the format forbids";
    case NPSOFF_LOAD_STATUS_COUNT: break;
    }
    return "unknown load status";
}

/* ---- the section types, from offb.h's list, indexed by type id ---- */

enum { NTYPES = NPSOFF_OFFB_SEC_LAST + 1 };

static const char *const section_name[NTYPES] = {
#define X_NAME(id, value, name, size, csize, critical) [value] = name,
    NPSOFF_OFFB_SECTIONS(X_NAME)
#undef X_NAME
};

static const uint32_t record_size[NTYPES] = {
#define X_SIZE(id, value, name, size, csize, critical) [value] = size,
    NPSOFF_OFFB_SECTIONS(X_SIZE)
#undef X_SIZE
};

static const uint32_t compact_size[NTYPES] = {
#define X_CSIZE(id, value, name, size, csize, critical) [value] = csize,
    NPSOFF_OFFB_SECTIONS(X_CSIZE)
#undef X_CSIZE
};

/* Required: a file without it is refused.  Only line_runs may be left out. */
static const bool required[NTYPES] = {
#define X_REQ(id, value, name, size, csize, critical) [value] = critical,
    NPSOFF_OFFB_SECTIONS(X_REQ)
#undef X_REQ
};

static bool known_type(uint32_t type) { return type < NTYPES && section_name[type] != NULL; }

/* ---- little-endian reads ---- */

static uint16_t le16(const unsigned char *p) { return (uint16_t)(p[0] | (p[1] << 8)); }

static uint32_t le32(const unsigned char *p) {
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static uint64_t le64(const unsigned char *p) { return (uint64_t)le32(p) | (uint64_t)le32(p + 4) << 32; }

/* Step 4 proved that the host's doubles are IEEE 754 little-endian, as its integers are, so
 * the bits go straight into a double. */
static double bits_f64(uint64_t bits) {
    double x;
    memcpy(&x, &bits, sizeof x);
    return x;
}

/* Little-endian with IEEE doubles: the file's arrays are the host's own. */
static bool host_native(void) {
    const uint32_t one = 1;
    unsigned char first;
    memcpy(&first, &one, 1);
    const double check = NPSOFF_OFFB_CHECK_VALUE;
    uint64_t bits;
    memcpy(&bits, &check, sizeof bits);
    return first == 1 && bits == NPSOFF_OFFB_CHECK_BITS && sizeof(float) == 4;
}

/* ---- the loader's state ---- */

typedef struct section {
    bool present;
    uint32_t flags, crc, count;
    uint64_t offset, length;
    uint64_t entry; /* file offset of its table entry, for messages */
} section;

enum { KIND_STRING, KIND_INDEX, KIND_VALUE, NKINDS };

typedef struct loader {
    const unsigned char *d;
    size_t n;
    npsoff_load_error *err;
    section sec[NTYPES];
    /* Where the checks are, for messages. */
    int sec_id;
    size_t rec;
    /* The string table, once checked (ok false: no reference can be followed). */
    const char *strings;
    size_t nstrings;
    bool strings_ok;
    uint32_t npolygons;  /* from the polygons record */
    uint32_t file_flags; /* the header's, once checked */
    /* The earliest problem of each kind found after the CRCs passed. */
    npsoff_load_error first[NKINDS];
} loader;

static void vset(npsoff_load_error *e, npsoff_load_status status, const char *section_label, uint64_t offset,
                 const char *fmt, va_list ap) {
    char detail[160];
    vsnprintf(detail, sizeof detail, fmt, ap);
    e->status = status;
    snprintf(e->section, sizeof e->section, "%s", section_label);
    e->offset = offset;
    snprintf(e->message, sizeof e->message, "%s at byte %" PRIu64 ": %s", section_label, offset, detail);
}

/* A structural failure: fills the error, returns its status. */
static npsoff_load_status fail(loader *L, npsoff_load_status status, const char *section_label,
                               uint64_t offset, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vset(L->err, status, section_label, offset, fmt, ap);
    va_end(ap);
    return status;
}

/* A problem with a value: kept when it is the earliest of its kind in the file. */
static void note(loader *L, npsoff_load_status status, uint64_t offset, const char *fmt, ...) {
    npsoff_load_error *e = &L->first[status == NPSOFF_LOAD_BAD_STRING  ? KIND_STRING
                                     : status == NPSOFF_LOAD_BAD_INDEX ? KIND_INDEX
                                                                       : KIND_VALUE];
    if (e->status != NPSOFF_LOAD_OK && e->offset <= offset) return;
    char detail[160];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(detail, sizeof detail, fmt, ap);
    va_end(ap);
    e->status = status;
    snprintf(e->section, sizeof e->section, "%s", section_name[L->sec_id]);
    e->offset = offset;
    snprintf(e->message, sizeof e->message, "%s at byte %" PRIu64 ": record %zu: %s", section_name[L->sec_id],
             offset, L->rec, detail);
}

/* ---- steps 1 to 6: the header ---- */

static const char *signature_hint(const unsigned char *d, size_t n) {
    static const unsigned char crlf_to_lf[] = {0x89, 'O', 'F', 'B', '\n', 0x1a, '\n'};
    static const unsigned char lf_to_crlf[] = {0x89, 'O', 'F', 'B', '\r', '\r', '\n'};
    if (n >= sizeof crlf_to_lf && memcmp(d, crlf_to_lf, sizeof crlf_to_lf) == 0)
        return "CR LF became LF: the file went through a text-mode transfer";
    if (n >= sizeof lf_to_crlf && memcmp(d, lf_to_crlf, sizeof lf_to_crlf) == 0)
        return "LF became CR LF: the file went through a text-mode transfer";
    if (n >= 4 && d[0] == 0x09 && memcmp(d + 1, "OFB", 3) == 0)
        return "the high bit was stripped (a 7-bit channel)";
    return "not an .offb file";
}

static npsoff_load_status check_header(loader *L, uint64_t *table_end) {
    const unsigned char *d = L->d;
    size_t n = L->n;
    /* 1: the signature, before anything else is believed. */
    size_t have = n < NPSOFF_OFFB_SIGNATURE_SIZE ? n : NPSOFF_OFFB_SIGNATURE_SIZE;
    if (have && memcmp(d, NPSOFF_OFFB_SIGNATURE, have) != 0)
        return fail(L, NPSOFF_LOAD_BAD_SIGNATURE, "header", 0, "bad signature (%s)", signature_hint(d, n));
    /* 2: the header, and the length it declares. */
    if (n < NPSOFF_OFFB_HEADER_SIZE)
        return fail(L, NPSOFF_LOAD_TRUNCATED, "header", n,
                    "the file has %zu bytes, shorter than the %u-byte header", n, NPSOFF_OFFB_HEADER_SIZE);
    uint64_t length = le64(d + NPSOFF_OFFB_H_LENGTH);
    if (n < length)
        return fail(L, NPSOFF_LOAD_TRUNCATED, "header", n,
                    "the file has %zu bytes of the %" PRIu64 " it declares", n, length);
    if (n > length)
        return fail(L, NPSOFF_LOAD_BAD_HEADER, "header", NPSOFF_OFFB_H_LENGTH,
                    "the header declares %" PRIu64 " bytes but the file has %zu", length, n);
    /* 3: another major version may lay the header out differently: nothing more is read. */
    unsigned major = le16(d + NPSOFF_OFFB_H_MAJOR), minor = le16(d + NPSOFF_OFFB_H_MINOR);
    if (major != NPSOFF_OFFB_MAJOR)
        return fail(L, NPSOFF_LOAD_BAD_VERSION, "header", NPSOFF_OFFB_H_MAJOR,
                    "format version %u.%u; this reader knows %u.x%s", major, minor, NPSOFF_OFFB_MAJOR,
                    major == 1 ? " (convert the text again with this offc)" : "");
    /* 4: the float check, on the file's bits; then this host must read the arrays as they lie. */
    uint64_t check = le64(d + NPSOFF_OFFB_H_CHECK);
    if (check != NPSOFF_OFFB_CHECK_BITS)
        return fail(L, NPSOFF_LOAD_BAD_FLOAT, "header", NPSOFF_OFFB_H_CHECK,
                    "the float check value is 0x%016" PRIx64 ", not 370.5 as IEEE 754 little-endian", check);
    if (!host_native())
        return fail(L, NPSOFF_LOAD_BAD_FLOAT, "header", NPSOFF_OFFB_H_CHECK,
                    "this reader uses the file's arrays in place and needs a little-endian host with "
                    "IEEE 754 floats");
    /* 5: the table must fit before its CRC can be taken. */
    uint32_t nsec = le32(d + NPSOFF_OFFB_H_NSECTIONS);
    uint64_t end = NPSOFF_OFFB_HEADER_SIZE + (uint64_t)nsec * NPSOFF_OFFB_ENTRY_SIZE; /* < 2^38 */
    if (end > length)
        return fail(L, NPSOFF_LOAD_BAD_HEADER, "header", NPSOFF_OFFB_H_NSECTIONS,
                    "%" PRIu32 " sections need a %" PRIu64 "-byte table; the file has %" PRIu64 " bytes",
                    nsec, end, length);
    static const unsigned char zero[4] = {0, 0, 0, 0};
    uint32_t crc = common_crc32(0, d, NPSOFF_OFFB_H_CRC);
    crc = common_crc32(crc, zero, sizeof zero);
    crc = common_crc32(crc, d + NPSOFF_OFFB_HEADER_SIZE, (size_t)(end - NPSOFF_OFFB_HEADER_SIZE));
    uint32_t want = le32(d + NPSOFF_OFFB_H_CRC);
    if (crc != want)
        return fail(L, NPSOFF_LOAD_BAD_CRC, "header", NPSOFF_OFFB_H_CRC,
                    "header CRC is 0x%08" PRIx32 ", the header and table give 0x%08" PRIx32, want, crc);
    /* 6 */
    uint32_t flags = le32(d + NPSOFF_OFFB_H_FLAGS);
    if (flags & NPSOFF_OFFB_FILE_RESERVED)
        return fail(L, NPSOFF_LOAD_BAD_HEADER, "header", NPSOFF_OFFB_H_FLAGS,
                    "reserved file flags 0x%08" PRIx32 " set", flags & NPSOFF_OFFB_FILE_RESERVED);
    L->file_flags = flags;
    *table_end = end;
    return NPSOFF_LOAD_OK;
}

/* ---- steps 7 to 11: the section table ---- */

static const char *type_label(uint32_t type) {
    return known_type(type) ? section_name[type] : "section table";
}

static uint64_t entry_at(uint32_t i) {
    return NPSOFF_OFFB_HEADER_SIZE + (uint64_t)i * NPSOFF_OFFB_ENTRY_SIZE;
}

static npsoff_load_status check_table(loader *L, uint64_t table_end) {
    const unsigned char *d = L->d;
    uint64_t n = L->n;
    uint32_t nsec = le32(d + NPSOFF_OFFB_H_NSECTIONS);
    /* 7: bounds, alignment, order.  Offsets increasing makes overlap one comparison. */
    uint64_t prev_end = table_end;
    for (uint32_t i = 0; i < nsec; i++) {
        uint64_t e = entry_at(i);
        uint32_t type = le32(d + e + NPSOFF_OFFB_E_TYPE);
        uint64_t off = le64(d + e + NPSOFF_OFFB_E_OFFSET), len = le64(d + e + NPSOFF_OFFB_E_LENGTH);
        if (off > n || len > n - off)
            return fail(L, NPSOFF_LOAD_BAD_SECTION, type_label(type), e + NPSOFF_OFFB_E_OFFSET,
                        "section %" PRIu32 " (type %" PRIu32 ") at %" PRIu64 ", %" PRIu64
                        " bytes, runs past the end of the %" PRIu64 "-byte file",
                        i, type, off, len, n);
        if (off % NPSOFF_OFFB_ALIGN != 0)
            return fail(L, NPSOFF_LOAD_BAD_SECTION, type_label(type), e + NPSOFF_OFFB_E_OFFSET,
                        "section %" PRIu32 " (type %" PRIu32 ") starts at %" PRIu64 ", not a multiple of %u",
                        i, type, off, NPSOFF_OFFB_ALIGN);
        if (off < prev_end)
            return fail(L, NPSOFF_LOAD_BAD_SECTION, type_label(type), e + NPSOFF_OFFB_E_OFFSET,
                        "section %" PRIu32 " (type %" PRIu32 ") starts at %" PRIu64
                        ", inside the table or the section before (which ends at %" PRIu64 ")",
                        i, type, off, prev_end);
        prev_end = off + len;
    }
    /* 8 */
    for (uint32_t i = 0; i < nsec; i++) {
        uint64_t e = entry_at(i);
        uint32_t type = le32(d + e + NPSOFF_OFFB_E_TYPE), flags = le32(d + e + NPSOFF_OFFB_E_FLAGS);
        if (!known_type(type) && (flags & NPSOFF_OFFB_SF_CRITICAL))
            return fail(L, NPSOFF_LOAD_UNKNOWN_CRITICAL, "section table", e + NPSOFF_OFFB_E_TYPE,
                        "section %" PRIu32 " has type %" PRIu32
                        ", unknown to this reader, and is marked critical",
                        i, type);
    }
    /* 9 */
    for (uint32_t i = 0; i < nsec; i++) {
        uint64_t e = entry_at(i);
        uint32_t type = le32(d + e + NPSOFF_OFFB_E_TYPE), flags = le32(d + e + NPSOFF_OFFB_E_FLAGS);
        if (!known_type(type)) continue;
        uint32_t allowed = NPSOFF_OFFB_SF_CRITICAL | (compact_size[type] ? NPSOFF_OFFB_SF_COMPACT : 0u);
        if (flags & ~allowed)
            return fail(L, NPSOFF_LOAD_BAD_SECTION, section_name[type], e + NPSOFF_OFFB_E_FLAGS,
                        "section flags 0x%08" PRIx32 " use bits this section does not define", flags);
    }
    /* 10: unknown sections are skipped unread. */
    for (uint32_t i = 0; i < nsec; i++) {
        uint64_t e = entry_at(i);
        uint32_t type = le32(d + e + NPSOFF_OFFB_E_TYPE);
        if (!known_type(type)) continue;
        section *s = &L->sec[type];
        if (s->present)
            return fail(L, NPSOFF_LOAD_MISSING_SECTION, section_name[type], e,
                        "the section appears twice (first at %" PRIu64 ")", s->entry);
        s->present = true;
        s->entry = e;
        s->flags = le32(d + e + NPSOFF_OFFB_E_FLAGS);
        s->offset = le64(d + e + NPSOFF_OFFB_E_OFFSET);
        s->length = le64(d + e + NPSOFF_OFFB_E_LENGTH);
        s->crc = le32(d + e + NPSOFF_OFFB_E_CRC);
        s->count = le32(d + e + NPSOFF_OFFB_E_COUNT);
    }
    for (int t = 1; t < NTYPES; t++)
        if (known_type((uint32_t)t) && required[t] && !L->sec[t].present)
            return fail(L, NPSOFF_LOAD_MISSING_SECTION, section_name[t], table_end,
                        "the required section '%s' (type %d) is missing", section_name[t], t);
    /* 11: length = count x record size, the product checked before it is trusted. */
    for (int t = 1; t < NTYPES; t++) {
        const section *s = &L->sec[t];
        if (!s->present) continue;
        uint64_t at = s->entry + NPSOFF_OFFB_E_COUNT;
        if (t == NPSOFF_OFFB_SEC_STRINGS) {
            if (s->count != 0)
                return fail(L, NPSOFF_LOAD_BAD_LENGTH, section_name[t], at,
                            "the string table's count is %" PRIu32 "; it is reserved and must be 0",
                            s->count);
            if (s->length < 1)
                return fail(L, NPSOFF_LOAD_BAD_LENGTH, section_name[t], s->entry + NPSOFF_OFFB_E_LENGTH,
                            "the string table is empty; it must hold at least the NUL of reference 0");
            continue;
        }
        if ((t == NPSOFF_OFFB_SEC_UNITS || t == NPSOFF_OFFB_SEC_PHYSICS || t == NPSOFF_OFFB_SEC_POLYGONS ||
             t == NPSOFF_OFFB_SEC_DIS || t == NPSOFF_OFFB_SEC_CONTACT) &&
            s->count != 1)
            return fail(L, NPSOFF_LOAD_BAD_LENGTH, section_name[t], at,
                        "count %" PRIu32 ": this section holds one record", s->count);
        uint64_t size = (s->flags & NPSOFF_OFFB_SF_COMPACT) ? compact_size[t] : record_size[t];
        if (s->count > UINT64_MAX / size || s->count * size != s->length)
            return fail(L, NPSOFF_LOAD_BAD_LENGTH, section_name[t], s->entry + NPSOFF_OFFB_E_LENGTH,
                        "%" PRIu64 " bytes for %" PRIu32 " records of %" PRIu64 " bytes", s->length, s->count,
                        size);
    }
    const section *pk = &L->sec[NPSOFF_OFFB_SEC_PACKED_NORMALS], *cd = &L->sec[NPSOFF_OFFB_SEC_NORMAL_CODES];
    if (pk->count != cd->count)
        return fail(L, NPSOFF_LOAD_BAD_LENGTH, section_name[NPSOFF_OFFB_SEC_NORMAL_CODES],
                    cd->entry + NPSOFF_OFFB_E_COUNT,
                    "%" PRIu32 " codes for %" PRIu32 " packed normals: one each", cd->count, pk->count);
    return NPSOFF_LOAD_OK;
}

/* ---- step 12: the CRCs, and the big arrays' values while their bytes are in the cache ---- */

/* 64 kB: small enough to stay in the L2 cache between the CRC and the scan, a multiple of
 * every element size, so no element straddles two blocks. */
enum { BLOCK = 64 * 1024 };

typedef enum scan_kind {
    SCAN_NONE,
    SCAN_F64,
    SCAN_F32,
    SCAN_VERTEX_INDEX,
    SCAN_CODES,
    SCAN_OCT,
    SCAN_OFFSETS
} scan_kind;

#define EXP64 0x7FF0000000000000ull
#define EXP32 0x7F800000u

/* The scans below are the only per-element work a view load does, so they are written for
 * the vector unit: GCC and clang's vector types (plain SSE2 on x86-64), 64 bytes a step, and
 * a scalar loop for the rest and for other compilers.  Each folds a whole block into one
 * accumulator and tests it once; only a block that fails is looked at element by element. */
#if defined(__GNUC__) || defined(__clang__)
#define SCAN_VECTORS 1
typedef uint64_t u64x2 __attribute__((vector_size(16)));
typedef uint32_t u32x4 __attribute__((vector_size(16)));
typedef uint8_t u8x16 __attribute__((vector_size(16)));
#endif

/* True when some double in p[0 .. n) is NaN or infinite.  (x & EXP) + 2^52 carries into the
 * sign bit exactly when the exponent is all ones, so the OR of those sums has its top bit set
 * exactly when some element is not finite. */
static bool any_nonfinite64(const unsigned char *p, size_t n) {
    uint64_t acc = 0;
    size_t i = 0;
#ifdef SCAN_VECTORS
    const u64x2 exp = {EXP64, EXP64}, one = {1ull << 52, 1ull << 52};
    u64x2 v = {0, 0};
    for (; i + 8 <= n; i += 8)
        for (size_t k = 0; k < 8; k += 2) {
            u64x2 x;
            memcpy(&x, p + 8 * (i + k), sizeof x);
            v |= (x & exp) + one;
        }
    acc = v[0] | v[1];
#endif
    for (; i < n; i++) {
        uint64_t x;
        memcpy(&x, p + 8 * i, sizeof x);
        acc |= (x & EXP64) + (1ull << 52);
    }
    return (acc >> 63) != 0;
}

static bool any_nonfinite32(const unsigned char *p, size_t n) {
    uint32_t acc = 0;
    size_t i = 0;
#ifdef SCAN_VECTORS
    const u32x4 exp = {EXP32, EXP32, EXP32, EXP32}, one = {1u << 23, 1u << 23, 1u << 23, 1u << 23};
    u32x4 v = {0, 0, 0, 0};
    for (; i + 16 <= n; i += 16)
        for (size_t k = 0; k < 16; k += 4) {
            u32x4 x;
            memcpy(&x, p + 4 * (i + k), sizeof x);
            v |= (x & exp) + one;
        }
    acc = v[0] | v[1] | v[2] | v[3];
#endif
    for (; i < n; i++) {
        uint32_t x;
        memcpy(&x, p + 4 * i, sizeof x);
        acc |= (x & EXP32) + (1u << 23);
    }
    return (acc >> 31) != 0;
}

/* True when some u32 in p[0 .. n) is not below limit.  For limit <= 2^31, c < limit exactly
 * when c's top bit is clear and that of c - limit (mod 2^32) is set: AND-ing ~c & (c - limit)
 * over the array keeps the top bit only if every corner is in range. */
static bool any_not_below(const unsigned char *p, size_t n, uint64_t limit) {
    if (limit > (1ull << 31)) {
        uint32_t worst = 0;
        for (size_t i = 0; i < n; i++) {
            uint32_t c;
            memcpy(&c, p + 4 * i, sizeof c);
            worst = c > worst ? c : worst;
        }
        return n > 0 && worst >= limit;
    }
    const uint32_t lim = (uint32_t)limit;
    uint32_t acc = 0xFFFFFFFFu;
    size_t i = 0;
#ifdef SCAN_VECTORS
    const u32x4 l4 = {lim, lim, lim, lim};
    u32x4 v = {0xFFFFFFFFu, 0xFFFFFFFFu, 0xFFFFFFFFu, 0xFFFFFFFFu};
    for (; i + 16 <= n; i += 16)
        for (size_t k = 0; k < 16; k += 4) {
            u32x4 c;
            memcpy(&c, p + 4 * (i + k), sizeof c);
            v &= ~c & (c - l4);
        }
    acc = v[0] & v[1] & v[2] & v[3];
#endif
    for (; i < n; i++) {
        uint32_t c;
        memcpy(&c, p + 4 * i, sizeof c);
        acc &= ~c & (c - lim);
    }
    return (acc >> 31) == 0;
}

/* A code byte names component 0, 1 or 2 in bits 0-1: (k & 3) + 1 has bit 2 set only for 3. */
static bool any_bad_code(const unsigned char *p, size_t n) {
    unsigned acc = 0;
    size_t i = 0;
#ifdef SCAN_VECTORS
    const u8x16 three = {3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3};
    const u8x16 one = {1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1};
    u8x16 v = {0};
    for (; i + 64 <= n; i += 64)
        for (size_t k = 0; k < 64; k += 16) {
            u8x16 x;
            memcpy(&x, p + i + k, sizeof x);
            v |= (x & three) + one;
        }
    for (int k = 0; k < 16; k++)
        acc |= v[k];
#endif
    for (; i < n; i++)
        acc |= (p[i] & 3u) + 1u;
    return (acc & 4u) != 0;
}

static void note_scan(loader *L, int type, uint64_t at, const char *fmt, uint64_t a, uint64_t b);

/* Scans one block of a big array (its bytes p, `at` bytes into the section) and notes the
 * first problem; returns true when it found one (the section needs no more scanning). */
static bool scan_block(loader *L, int type, scan_kind kind, const unsigned char *p, uint64_t at, size_t len,
                       uint64_t *prev) {
    switch (kind) {
    case SCAN_NONE: return false;
    case SCAN_F64:
        if (!any_nonfinite64(p, len / 8)) return false;
        for (size_t i = 0; i < len / 8; i++) {
            uint64_t x;
            memcpy(&x, p + 8 * i, sizeof x);
            if ((x & EXP64) == EXP64) {
                note_scan(L, type, at + 8 * i, (x & 0x000FFFFFFFFFFFFFull) ? "is NaN" : "is infinite", 0, 0);
                return true;
            }
        }
        return false;
    case SCAN_F32:
        if (!any_nonfinite32(p, len / 4)) return false;
        for (size_t i = 0; i < len / 4; i++) {
            uint32_t x;
            memcpy(&x, p + 4 * i, sizeof x);
            if ((x & EXP32) == EXP32) {
                note_scan(L, type, at + 4 * i, (x & 0x007FFFFFu) ? "is NaN" : "is infinite", 0, 0);
                return true;
            }
        }
        return false;
    case SCAN_VERTEX_INDEX: {
        uint64_t nverts = L->sec[NPSOFF_OFFB_SEC_VERTICES].count;
        if (!any_not_below(p, len / 4, nverts)) return false;
        for (size_t i = 0; i < len / 4; i++) {
            uint32_t c;
            memcpy(&c, p + 4 * i, sizeof c);
            if (c >= nverts) {
                note_scan(L, type, at + 4 * i, "corner refers to vertex %" PRIu64 " of %" PRIu64, c, nverts);
                return true;
            }
        }
        return false;
    }
    case SCAN_CODES:
        if (!any_bad_code(p, len)) return false;
        for (size_t i = 0; i < len; i++)
            if ((p[i] & 3u) == 3u) {
                note_scan(L, type, at + i, "code 0x%02" PRIx64 " names component 3 (0 to 2 only)", p[i], 0);
                return true;
            }
        return false;
    case SCAN_OCT:
        for (size_t i = 0; i < len / 4; i++) {
            int qu = (int)(int16_t)le16(p + 4 * i), qv = (int)(int16_t)le16(p + 4 * i + 2);
            if ((qu == NPSOFF_OFFB_OCT_ZERO) != (qv == NPSOFF_OFFB_OCT_ZERO)) {
                note_scan(L, type, at + 4 * i, "compact normal: -32768 only in the zero pair", 0, 0);
                return true;
            }
        }
        return false;
    case SCAN_OFFSETS:
        /* Strictly increasing: every polygon has a corner (formats/offb.md 8.3). */
        for (size_t i = 0; i < len / 4; i++) {
            uint32_t o = le32(p + 4 * i);
            if (*prev != UINT64_MAX && o <= *prev) {
                note_scan(L, type, at + 4 * i, "offset %" PRIu64 " does not pass the one before, %" PRIu64, o,
                          *prev);
                return true;
            }
            *prev = o;
        }
        return false;
    }
    return false;
}

/* The scan each section's bytes get with their CRC. */
static scan_kind scan_of(const loader *L, int type) {
    bool compact = (L->sec[type].flags & NPSOFF_OFFB_SF_COMPACT) != 0;
    switch (type) {
    case NPSOFF_OFFB_SEC_VERTICES: return compact ? SCAN_F32 : SCAN_F64;
    case NPSOFF_OFFB_SEC_CORNERS: return SCAN_VERTEX_INDEX;
    case NPSOFF_OFFB_SEC_NORMALS: return compact ? SCAN_OCT : SCAN_F64;
    case NPSOFF_OFFB_SEC_PACKED_NORMALS: return SCAN_F64;
    case NPSOFF_OFFB_SEC_NORMAL_CODES: return SCAN_CODES;
    case NPSOFF_OFFB_SEC_CORNER_OFFSETS: return SCAN_OFFSETS;
    default: return SCAN_NONE;
    }
}

/* Element size of a section's records, for a record number in a message. */
static uint64_t element_size(const loader *L, int type) {
    return (L->sec[type].flags & NPSOFF_OFFB_SF_COMPACT) ? compact_size[type] : record_size[type];
}

static void note_scan(loader *L, int type, uint64_t at, const char *fmt, uint64_t a, uint64_t b) {
    static const char *const xyz[] = {"x", "y", "z"};
    uint64_t rsize = element_size(L, type);
    L->sec_id = type;
    L->rec = (size_t)(at / rsize);
    uint64_t off = L->sec[type].offset + at;
    npsoff_load_status st = type == NPSOFF_OFFB_SEC_CORNERS ? NPSOFF_LOAD_BAD_INDEX : NPSOFF_LOAD_BAD_VALUE;
    char what[96];
    snprintf(what, sizeof what, fmt, a, b);
    if (type == NPSOFF_OFFB_SEC_VERTICES)
        note(L, st, off, "'%s' %s", xyz[(at % rsize) / (rsize / 3)], what);
    else if (type == NPSOFF_OFFB_SEC_NORMALS || type == NPSOFF_OFFB_SEC_PACKED_NORMALS)
        note(L, st, off, "component %" PRIu64 " %s", (at % rsize) / 8, what);
    else
        note(L, st, off, "%s", what);
}

/* Every known section's CRC; the big arrays scanned block by block on the way.  The CRC
 * mismatch reported is the first in table order. */
static npsoff_load_status check_crcs(loader *L) {
    const unsigned char *d = L->d;
    uint32_t nsec = le32(d + NPSOFF_OFFB_H_NSECTIONS);
    for (uint32_t i = 0; i < nsec; i++) {
        uint64_t e = entry_at(i);
        uint32_t type = le32(d + e + NPSOFF_OFFB_E_TYPE);
        if (!known_type(type)) continue; /* skipped unread */
        const section *s = &L->sec[type];
        const unsigned char *p = d + s->offset;
        scan_kind kind = scan_of(L, (int)type);
        uint32_t crc = 0;
        uint64_t prev = UINT64_MAX; /* the offset before, for SCAN_OFFSETS: none yet */
        bool scanned = kind == SCAN_NONE;
        for (uint64_t at = 0; at < s->length; at += BLOCK) {
            size_t len = (size_t)(s->length - at < BLOCK ? s->length - at : BLOCK);
            crc = common_crc32(crc, p + at, len);
            if (!scanned) scanned = scan_block(L, (int)type, kind, p + at, at, len, &prev);
        }
        if (crc != s->crc)
            return fail(L, NPSOFF_LOAD_BAD_CRC, section_name[type], s->offset,
                        "section CRC is 0x%08" PRIx32 " in the table, its bytes give 0x%08" PRIx32, s->crc,
                        crc);
    }
    return NPSOFF_LOAD_OK;
}

/* ---- steps 13 to 15: the records, field by field ---- */

/* A cursor over one record: the bytes and their file offset, for messages. */
typedef struct cursor {
    const unsigned char *p;
    uint64_t off;
} cursor;

static cursor record_at(loader *L, int sec_id, size_t i, size_t size) {
    L->sec_id = sec_id;
    L->rec = i;
    cursor c = {L->d + L->sec[sec_id].offset + i * size, L->sec[sec_id].offset + (uint64_t)i * size};
    return c;
}

static uint32_t get_u32(cursor *c) {
    uint32_t v = le32(c->p);
    c->p += 4;
    c->off += 4;
    return v;
}

static void get_reserved(loader *L, cursor *c) {
    uint64_t at = c->off;
    uint32_t v = get_u32(c);
    if (v != 0) note(L, NPSOFF_LOAD_BAD_VALUE, at, "reserved field is 0x%08" PRIx32 ", not 0", v);
}

/* A flag word: bits outside `known` are reserved. */
static uint32_t get_flags(loader *L, cursor *c, uint32_t known, const char *field) {
    uint64_t at = c->off;
    uint32_t v = get_u32(c);
    if (v & ~known)
        note(L, NPSOFF_LOAD_BAD_VALUE, at, "'%s' has reserved bits 0x%08" PRIx32 " set", field, v & ~known);
    return v;
}

/* An enum stored as u32: at most `last`. */
static uint32_t get_enum(loader *L, cursor *c, uint32_t last, const char *field) {
    uint64_t at = c->off;
    uint32_t v = get_u32(c);
    if (v > last) {
        note(L, NPSOFF_LOAD_BAD_VALUE, at, "'%s' is %" PRIu32 ", not a known value (0 to %" PRIu32 ")", field,
             v, last);
        v = 0;
    }
    return v;
}

/* An index below n, or NONE where none_ok. */
static uint32_t get_index(loader *L, cursor *c, size_t n, bool none_ok, const char *field) {
    uint64_t at = c->off;
    uint32_t v = get_u32(c);
    if (!(v < n || (none_ok && v == NPSOFF_OFFB_NONE)))
        note(L, NPSOFF_LOAD_BAD_INDEX, at, "'%s' is %" PRIu32 ", outside 0..%zu%s", field, v, n ? n - 1 : 0,
             none_ok ? " (or NONE)" : "");
    return v;
}

static double check_f64(loader *L, uint64_t at, double x, bool inf_ok, const char *field) {
    if (isnan(x))
        note(L, NPSOFF_LOAD_BAD_VALUE, at, "'%s' is NaN", field);
    else if (!inf_ok && isinf(x))
        note(L, NPSOFF_LOAD_BAD_VALUE, at, "'%s' is infinite", field);
    return x;
}

static double get_f64(loader *L, cursor *c, bool inf_ok, const char *field) {
    uint64_t at = c->off;
    double x = bits_f64(le64(c->p));
    c->p += 8;
    c->off += 8;
    return check_f64(L, at, x, inf_ok, field);
}

static void get_f64s(loader *L, cursor *c, double *out, int n, bool inf_ok, const char *field) {
    for (int i = 0; i < n; i++)
        out[i] = get_f64(L, c, inf_ok, field);
}

/* A range [first, first + count) within n, overflow-safe. */
static void check_range(loader *L, uint64_t at, uint64_t first, uint64_t count, uint64_t n,
                        const char *what) {
    if (first + count > n)
        note(L, NPSOFF_LOAD_BAD_INDEX, at, "%s %" PRIu64 " + %" PRIu64 " run past the %" PRIu64 " there are",
             what, first, count, n);
}

/* A string reference: NULL for 0, a pointer into the table otherwise (which step 13 proved
 * ends in NUL, so every offset inside it starts a terminated string).  Where the IR always has
 * a string (every name but a mesh's, a primitive's and the physics block's), 0 is refused. */
static const char *get_ref(loader *L, cursor *c, const char *field, bool required_ref) {
    uint64_t at = c->off;
    uint32_t ref = get_u32(c);
    if (ref == 0) {
        if (required_ref)
            note(L, NPSOFF_LOAD_BAD_STRING, at, "'%s' is required but is reference 0 (absent)", field);
        return NULL;
    }
    if (!L->strings_ok) return NULL;
    if (ref >= L->nstrings) {
        note(L, NPSOFF_LOAD_BAD_STRING, at, "'%s' refers to byte %" PRIu32 " of a %zu-byte string table",
             field, ref, L->nstrings);
        return NULL;
    }
    return L->strings + ref;
}

static const char *get_str(loader *L, cursor *c, const char *field) { return get_ref(L, c, field, true); }
static const char *get_opt_str(loader *L, cursor *c, const char *field) {
    return get_ref(L, c, field, false);
}

static void get_unit_word(loader *L, cursor *c, char out[64], const char *field) {
    uint64_t at = c->off;
    const char *s = get_opt_str(L, c, field); /* 0: the empty word */
    out[0] = '\0';
    if (!s) return;
    size_t room = L->nstrings - (size_t)(s - L->strings);
    const char *nul = memchr(s, '\0', room < 64 ? room : 64);
    if (!nul) {
        note(L, NPSOFF_LOAD_BAD_STRING, at, "the unit word '%s' is longer than %u bytes", field,
             NPSOFF_OFFB_UNIT_WORD_MAX);
        return;
    }
    memcpy(out, s, (size_t)(nul - s) + 1);
}

static void check_strings(loader *L) {
    const section *s = &L->sec[NPSOFF_OFFB_SEC_STRINGS];
    L->sec_id = NPSOFF_OFFB_SEC_STRINGS;
    L->rec = 0;
    L->strings = (const char *)(L->d + s->offset);
    L->nstrings = (size_t)s->length;
    if (L->strings[0] != '\0')
        note(L, NPSOFF_LOAD_BAD_STRING, s->offset, "the string table does not begin with NUL");
    else if (L->strings[L->nstrings - 1] != '\0')
        note(L, NPSOFF_LOAD_BAD_STRING, s->offset + s->length - 1, "the string table does not end with NUL");
    else
        L->strings_ok = true;
}

/* The view's decoded arrays, written here, handed out const. */
typedef struct decoded {
    npsoff_force *forces;
    npsoff_global_force *global_forces;
    npsoff_material *materials;
    npsoff_light *lights;
    npsoff_lmodel *lmodels;
    npsoff_texture *textures;
    npsoff_control *controls;
    npsoff_mapping *mappings;
    npsoff_mapping_key *keys;
    npsoff_line *lines;
    npsoff_mesh *meshes;
    npsoff_primitive *primitives;
} decoded;

static size_t count_of(const loader *L, int type) { return L->sec[type].count; }

static void decode_units(loader *L, npsoff_units *u) {
    cursor c = record_at(L, NPSOFF_OFFB_SEC_UNITS, 0, NPSOFF_OFFB_SIZE_UNITS);
    get_unit_word(L, &c, u->length, "length");
    get_unit_word(L, &c, u->force, "force");
    get_unit_word(L, &c, u->mass, "mass");
    get_unit_word(L, &c, u->angle, "angle");
    get_unit_word(L, &c, u->time, "time");
    u->declared = get_flags(L, &c, NPSOFF_OFFB_UNITS_DECLARED, "flags") & NPSOFF_OFFB_UNITS_DECLARED;
    u->length_to_si = get_f64(L, &c, false, "length_to_si");
    u->force_to_si = get_f64(L, &c, false, "force_to_si");
    u->mass_to_si = get_f64(L, &c, false, "mass_to_si");
    u->angle_to_si = get_f64(L, &c, false, "angle_to_si");
    u->time_to_si = get_f64(L, &c, false, "time_to_si");
}

static void decode_physics(loader *L, npsoff_view *v) {
    npsoff_physics *p = &v->physics;
    cursor c = record_at(L, NPSOFF_OFFB_SEC_PHYSICS, 0, NPSOFF_OFFB_SIZE_PHYSICS);
    v->physics_name = get_opt_str(L, &c, "name");
    v->path = get_opt_str(L, &c, "source");
    p->computed = get_flags(L, &c, NPSOFF_OFFB_COMPUTED_KNOWN, "computed");
    p->closed = get_flags(L, &c, NPSOFF_OFFB_PHYSICS_CLOSED, "flags") & NPSOFF_OFFB_PHYSICS_CLOSED;
    get_f64s(L, &c, p->location, 3, false, "location");
    get_f64s(L, &c, p->location_lower, 3, true, "location_lower");
    get_f64s(L, &c, p->location_upper, 3, true, "location_upper");
    get_f64s(L, &c, p->orientation, 3, false, "orientation");
    get_f64s(L, &c, p->orientation_lower, 3, true, "orientation_lower");
    get_f64s(L, &c, p->orientation_upper, 3, true, "orientation_upper");
    get_f64s(L, &c, p->linear, 3, false, "linear");
    get_f64s(L, &c, p->linear_lower, 3, true, "linear_lower");
    get_f64s(L, &c, p->linear_upper, 3, true, "linear_upper");
    get_f64s(L, &c, p->angular, 3, false, "angular");
    get_f64s(L, &c, p->angular_lower, 3, true, "angular_lower");
    get_f64s(L, &c, p->angular_upper, 3, true, "angular_upper");
    p->mass = get_f64(L, &c, false, "mass");
    p->density = get_f64(L, &c, false, "density");
    get_f64s(L, &c, p->center_of_mass, 3, false, "center_of_mass");
    get_f64s(L, &c, &p->inertia[0][0], 9, false, "inertia");
    p->elasticity = get_f64(L, &c, false, "elasticity");
    p->volume = get_f64(L, &c, false, "volume");
    p->surface_area = get_f64(L, &c, false, "surface_area");
    get_f64s(L, &c, p->sphere_center, 3, false, "sphere_center");
    p->sphere_radius = get_f64(L, &c, false, "sphere_radius");
    get_f64s(L, &c, p->box_min, 3, false, "box_min");
    get_f64s(L, &c, p->box_max, 3, false, "box_max");
    p->bv_longitude = get_f64(L, &c, false, "bv_longitude");
    p->bv_vertical = get_f64(L, &c, false, "bv_vertical");
    p->bv_latitude = get_f64(L, &c, false, "bv_latitude");
    get_f64s(L, &c, p->viewpoint, 3, false, "viewpoint");
    p->bend_stiffness = get_f64(L, &c, false, "bend_stiffness");
    p->bend_damping = get_f64(L, &c, false, "bend_damping");
}

static void decode_forces(loader *L, npsoff_force *out) {
    for (size_t i = 0; i < count_of(L, NPSOFF_OFFB_SEC_FORCES); i++) {
        npsoff_force *f = &out[i];
        cursor c = record_at(L, NPSOFF_OFFB_SEC_FORCES, i, NPSOFF_OFFB_SIZE_FORCES);
        f->name = get_str(L, &c, "name");
        f->type = (npsoff_force_type)get_enum(L, &c, NPSOFF_DEFORMING, "type");
        f->asleep = get_flags(L, &c, NPSOFF_OFFB_FORCE_ASLEEP, "flags") & NPSOFF_OFFB_FORCE_ASLEEP;
        get_reserved(L, &c);
        get_f64s(L, &c, f->origin, 3, false, "origin");
        get_f64s(L, &c, f->origin_low, 3, true, "origin_low");
        get_f64s(L, &c, f->origin_high, 3, true, "origin_high");
        get_f64s(L, &c, f->direction, 3, false, "direction");
        f->magnitude = get_f64(L, &c, false, "magnitude");
        f->magnitude_low = get_f64(L, &c, true, "magnitude_low");
        f->magnitude_high = get_f64(L, &c, true, "magnitude_high");
        f->duration = get_f64(L, &c, false, "duration");
    }
}

static void decode_global_forces(loader *L, npsoff_global_force *out) {
    for (size_t i = 0; i < count_of(L, NPSOFF_OFFB_SEC_GLOBAL_FORCES); i++) {
        npsoff_global_force *g = &out[i];
        cursor c = record_at(L, NPSOFF_OFFB_SEC_GLOBAL_FORCES, i, NPSOFF_OFFB_SIZE_GLOBAL_FORCES);
        g->name = get_str(L, &c, "name");
        g->type = (npsoff_global_type)get_enum(L, &c, NPSOFF_DRAG, "type");
        g->asleep = get_flags(L, &c, NPSOFF_OFFB_FORCE_ASLEEP, "flags") & NPSOFF_OFFB_FORCE_ASLEEP;
        get_reserved(L, &c);
        get_f64s(L, &c, g->direction, 3, false, "direction");
        g->magnitude = get_f64(L, &c, false, "magnitude");
        g->acceleration = get_f64(L, &c, false, "acceleration");
        g->linear_drag = get_f64(L, &c, false, "linear_drag");
        g->quadratic_drag = get_f64(L, &c, false, "quadratic_drag");
    }
}

static void decode_materials(loader *L, npsoff_material *out) {
    for (size_t i = 0; i < count_of(L, NPSOFF_OFFB_SEC_MATERIALS); i++) {
        npsoff_material *m = &out[i];
        cursor c = record_at(L, NPSOFF_OFFB_SEC_MATERIALS, i, NPSOFF_OFFB_SIZE_MATERIALS);
        m->name = get_str(L, &c, "name");
        get_reserved(L, &c);
        get_f64s(L, &c, m->emission, 3, false, "emission");
        get_f64s(L, &c, m->ambient, 3, false, "ambient");
        get_f64s(L, &c, m->diffuse, 3, false, "diffuse");
        get_f64s(L, &c, m->specular, 3, false, "specular");
        m->shininess = get_f64(L, &c, false, "shininess");
        m->alpha = get_f64(L, &c, false, "alpha");
    }
}

static void decode_lights(loader *L, npsoff_light *out) {
    for (size_t i = 0; i < count_of(L, NPSOFF_OFFB_SEC_LIGHTS); i++) {
        npsoff_light *g = &out[i];
        cursor c = record_at(L, NPSOFF_OFFB_SEC_LIGHTS, i, NPSOFF_OFFB_SIZE_LIGHTS);
        g->name = get_str(L, &c, "name");
        get_reserved(L, &c);
        get_f64s(L, &c, g->color, 3, false, "color");
        get_f64s(L, &c, g->ambient, 3, false, "ambient");
        get_f64s(L, &c, g->position, 4, false, "position");
        get_f64s(L, &c, g->spot_direction, 3, false, "spot_direction");
        g->spot_exponent = get_f64(L, &c, false, "spot_exponent");
        g->spot_cutoff = get_f64(L, &c, false, "spot_cutoff");
    }
}

static void decode_lmodels(loader *L, npsoff_lmodel *out) {
    const uint32_t known = NPSOFF_OFFB_LMODEL_LOCAL_VIEWER | NPSOFF_OFFB_LMODEL_TWO_SIDE;
    for (size_t i = 0; i < count_of(L, NPSOFF_OFFB_SEC_LMODELS); i++) {
        npsoff_lmodel *m = &out[i];
        cursor c = record_at(L, NPSOFF_OFFB_SEC_LMODELS, i, NPSOFF_OFFB_SIZE_LMODELS);
        m->name = get_str(L, &c, "name");
        uint32_t flags = get_flags(L, &c, known, "flags");
        m->local_viewer = flags & NPSOFF_OFFB_LMODEL_LOCAL_VIEWER;
        m->two_side = flags & NPSOFF_OFFB_LMODEL_TWO_SIDE;
        get_f64s(L, &c, m->ambient, 3, false, "ambient");
        get_f64s(L, &c, m->attenuation, 3, false, "attenuation");
    }
}

static void decode_textures(loader *L, npsoff_texture *out) {
    for (size_t i = 0; i < count_of(L, NPSOFF_OFFB_SEC_TEXTURES); i++) {
        cursor c = record_at(L, NPSOFF_OFFB_SEC_TEXTURES, i, NPSOFF_OFFB_SIZE_TEXTURES);
        out[i].name = get_str(L, &c, "name");
        out[i].file = get_str(L, &c, "file");
    }
}

static void decode_controls(loader *L, npsoff_control *out) {
    for (size_t i = 0; i < count_of(L, NPSOFF_OFFB_SEC_CONTROLS); i++) {
        npsoff_control *k = &out[i];
        cursor c = record_at(L, NPSOFF_OFFB_SEC_CONTROLS, i, NPSOFF_OFFB_SIZE_CONTROLS);
        k->name = get_str(L, &c, "name");
        get_reserved(L, &c);
        get_f64s(L, &c, k->translation, 3, false, "translation");
        get_f64s(L, &c, k->translation_lower, 3, true, "translation_lower");
        get_f64s(L, &c, k->translation_upper, 3, true, "translation_upper");
        get_f64s(L, &c, k->rotation, 3, false, "rotation");
        get_f64s(L, &c, k->rotation_lower, 3, true, "rotation_lower");
        get_f64s(L, &c, k->rotation_upper, 3, true, "rotation_upper");
    }
}

static void decode_keys(loader *L, npsoff_mapping_key *out) {
    for (size_t i = 0; i < count_of(L, NPSOFF_OFFB_SEC_MAPPING_KEYS); i++) {
        npsoff_mapping_key *k = &out[i];
        cursor c = record_at(L, NPSOFF_OFFB_SEC_MAPPING_KEYS, i, NPSOFF_OFFB_SIZE_MAPPING_KEYS);
        k->value = get_f64(L, &c, false, "value");
        get_f64s(L, &c, k->origin, 3, false, "origin");
        get_f64s(L, &c, k->vector, 3, false, "vector");
    }
}

/* Keys come after mappings in the file but are decoded first: a keyed mapping's values must
 * increase, which is checked here once its key range is known to be in bounds. */
static void decode_mappings(loader *L, npsoff_mapping *out, const npsoff_mapping_key *keys) {
    const size_t nkeys = count_of(L, NPSOFF_OFFB_SEC_MAPPING_KEYS);
    for (size_t i = 0; i < count_of(L, NPSOFF_OFFB_SEC_MAPPINGS); i++) {
        npsoff_mapping *m = &out[i];
        cursor c = record_at(L, NPSOFF_OFFB_SEC_MAPPINGS, i, NPSOFF_OFFB_SIZE_MAPPINGS);
        m->name = get_str(L, &c, "name");
        m->control = get_index(L, &c, count_of(L, NPSOFF_OFFB_SEC_CONTROLS), false, "control");
        m->force = get_index(L, &c, count_of(L, NPSOFF_OFFB_SEC_FORCES), false, "force");
        uint64_t axis_at = c.off;
        m->key_axis = (npsoff_key_axis)get_enum(L, &c, NPSOFF_OFFB_KEY_AXIS_LAST, "key_axis");
        get_f64s(L, &c, m->rot_to_force_origin, 9, false, "rot_to_force_origin");
        get_f64s(L, &c, m->rot_to_force_vector, 9, false, "rot_to_force_vector");
        get_f64s(L, &c, m->trans_to_force_origin, 9, false, "trans_to_force_origin");
        get_f64s(L, &c, m->trans_to_force_vector, 9, false, "trans_to_force_vector");
        uint64_t at = c.off;
        m->first_key = get_u32(&c);
        m->nkeys = get_u32(&c);
        if ((m->key_axis == NPSOFF_KEY_NONE) != (m->nkeys == 0) || m->nkeys == 1)
            note(L, NPSOFF_LOAD_BAD_VALUE, axis_at,
                 "key_axis %u with %" PRIu32 " keys: a keyed mapping has two or more, a matrix mapping none",
                 (unsigned)m->key_axis, m->nkeys);
        check_range(L, at, m->first_key, m->nkeys, nkeys, "keys");
        if ((uint64_t)m->first_key + m->nkeys > nkeys) continue;
        for (uint32_t k = 1; k < m->nkeys; k++)
            if (!(keys[m->first_key + k].value > keys[m->first_key + k - 1].value)) {
                note(L, NPSOFF_LOAD_BAD_VALUE, at, "key %" PRIu32 "'s value does not increase",
                     m->first_key + k);
                break;
            }
    }
}

static void decode_lines(loader *L, npsoff_line *out) {
    const size_t ncorners = count_of(L, NPSOFF_OFFB_SEC_CORNERS);
    for (size_t i = 0; i < count_of(L, NPSOFF_OFFB_SEC_LINES); i++) {
        npsoff_line *l = &out[i];
        cursor c = record_at(L, NPSOFF_OFFB_SEC_LINES, i, NPSOFF_OFFB_SIZE_LINES);
        uint64_t at = c.off;
        l->first = get_u32(&c);
        l->count = get_u32(&c);
        check_range(L, at, l->first, l->count, ncorners, "corners");
        l->material = get_index(L, &c, count_of(L, NPSOFF_OFFB_SEC_MATERIALS), true, "material");
        l->line = get_u32(&c);
    }
}

static void decode_meshes(loader *L, npsoff_mesh *out) {
    for (size_t i = 0; i < count_of(L, NPSOFF_OFFB_SEC_MESHES); i++) {
        npsoff_mesh *m = &out[i];
        cursor c = record_at(L, NPSOFF_OFFB_SEC_MESHES, i, NPSOFF_OFFB_SIZE_MESHES);
        m->name = get_opt_str(L, &c, "name");
        uint64_t at = c.off;
        m->first_polygon = get_u32(&c);
        m->npolygons = get_u32(&c);
        check_range(L, at, m->first_polygon, m->npolygons, L->npolygons, "polygons");
        get_reserved(L, &c);
    }
}

static void decode_primitives(loader *L, npsoff_primitive *out) {
    for (size_t i = 0; i < count_of(L, NPSOFF_OFFB_SEC_PRIMITIVES); i++) {
        npsoff_primitive *m = &out[i];
        cursor c = record_at(L, NPSOFF_OFFB_SEC_PRIMITIVES, i, NPSOFF_OFFB_SIZE_PRIMITIVES);
        m->name = get_opt_str(L, &c, "name");
        m->type = (npsoff_primitive_type)get_enum(L, &c, NPSOFF_BOX, "type");
        m->quality = get_u32(&c);
        m->material = get_index(L, &c, count_of(L, NPSOFF_OFFB_SEC_MATERIALS), true, "material");
        m->texture = get_index(L, &c, count_of(L, NPSOFF_OFFB_SEC_TEXTURES), true, "texture");
        uint64_t at = c.off;
        m->first_polygon = get_u32(&c);
        m->npolygons = get_u32(&c);
        check_range(L, at, m->first_polygon, m->npolygons, L->npolygons, "polygons");
        get_reserved(L, &c);
        m->radius = get_f64(L, &c, false, "radius");
        m->height = get_f64(L, &c, false, "height");
        get_f64s(L, &c, m->size, 3, false, "size");
        get_f64s(L, &c, m->center, 3, false, "center");
        get_f64s(L, &c, m->axis, 3, false, "axis");
        get_f64s(L, &c, m->orientation, 3, false, "orientation");
        m->break_threshold = get_f64(L, &c, true, "break_threshold");
        m->bend_threshold = get_f64(L, &c, true, "bend_threshold");
    }
}

/* ---- the polygons: their count and the runs that describe them ---- */

static void decode_polygon_count(loader *L) {
    cursor c = record_at(L, NPSOFF_OFFB_SEC_POLYGONS, 0, NPSOFF_OFFB_SIZE_POLYGONS);
    L->npolygons = get_u32(&c);
    get_reserved(L, &c);
}

/* A tiling run table: run r must start where run r-1 ended and hold at least one polygon, and
 * the last must end at the polygon count.  `first` is where it says it starts. */
static void check_tiling(loader *L, uint64_t at, uint64_t *next, uint32_t first, uint32_t n) {
    if (first != *next)
        note(L, NPSOFF_LOAD_BAD_VALUE, at,
             "the run starts at polygon %" PRIu32 ", not at %" PRIu64 " where the one before ended", first,
             *next);
    if (n == 0) note(L, NPSOFF_LOAD_BAD_VALUE, at + 4, "the run holds no polygons");
    *next = (uint64_t)first + n;
}

static void check_tiling_end(loader *L, int type, uint64_t next) {
    const section *s = &L->sec[type];
    L->sec_id = type;
    L->rec = s->count;
    if (next != L->npolygons)
        note(L, NPSOFF_LOAD_BAD_VALUE, s->offset + s->length,
             "the runs end at polygon %" PRIu64 ", not at the polygon count %" PRIu32, next, L->npolygons);
}

static void check_corner_encoding(loader *L) {
    const section *runs = &L->sec[NPSOFF_OFFB_SEC_CORNER_RUNS],
                  *offs = &L->sec[NPSOFF_OFFB_SEC_CORNER_OFFSETS];
    const uint64_t P = L->npolygons, ncorners = count_of(L, NPSOFF_OFFB_SEC_CORNERS);
    L->sec_id = NPSOFF_OFFB_SEC_CORNER_OFFSETS;
    L->rec = 0;
    if (offs->count != 0) {
        /* Offsets instead of runs: one per polygon and one past the last, increasing (the scan
         * saw to that), the last within the corners. */
        if (offs->count != P + 1 || runs->count != 0) {
            note(L, NPSOFF_LOAD_BAD_VALUE, offs->entry + NPSOFF_OFFB_E_COUNT,
                 "%" PRIu32 " corner offsets and %" PRIu32 " corner runs for %" PRIu64
                 " polygons: offsets need one more than the polygons, and no runs",
                 offs->count, runs->count, P);
            return;
        }
        uint32_t last = le32(L->d + offs->offset + 4 * P);
        L->rec = (size_t)P;
        if (last > ncorners)
            note(L, NPSOFF_LOAD_BAD_INDEX, offs->offset + 4 * P,
                 "the last offset, %" PRIu32 ", runs past the %" PRIu64 " corners", last, ncorners);
        return;
    }
    /* Every polygon has a corner and starts where the one before ended or later: so there are
     * no more polygons than corners, which bounds what an IR of them costs by the file. */
    uint64_t next = 0, corner_end = 0;
    for (size_t i = 0; i < runs->count; i++) {
        cursor c = record_at(L, NPSOFF_OFFB_SEC_CORNER_RUNS, i, NPSOFF_OFFB_SIZE_CORNER_RUNS);
        uint64_t at = c.off;
        uint32_t first = get_u32(&c), n = get_u32(&c), first_corner = get_u32(&c), corners = get_u32(&c);
        check_tiling(L, at, &next, first, n);
        if (first_corner < corner_end)
            note(L, NPSOFF_LOAD_BAD_VALUE, at + 8,
                 "the run's corners start at %" PRIu32 ", inside the run before's (which end at %" PRIu64 ")",
                 first_corner, corner_end);
        if (corners == 0) note(L, NPSOFF_LOAD_BAD_VALUE, at + 12, "polygons of no corners");
        check_range(L, at + 8, first_corner, (uint64_t)n * corners, ncorners, "corners");
        corner_end = first_corner + (uint64_t)n * corners;
    }
    check_tiling_end(L, NPSOFF_OFFB_SEC_CORNER_RUNS, next);
}

static void check_attribute_runs(loader *L) {
    const section *s = &L->sec[NPSOFF_OFFB_SEC_ATTRIBUTE_RUNS];
    uint64_t next = 0;
    for (size_t i = 0; i < s->count; i++) {
        cursor c = record_at(L, NPSOFF_OFFB_SEC_ATTRIBUTE_RUNS, i, NPSOFF_OFFB_SIZE_ATTRIBUTE_RUNS);
        uint64_t at = c.off;
        uint32_t first = get_u32(&c), n = get_u32(&c);
        check_tiling(L, at, &next, first, n);
        get_index(L, &c, count_of(L, NPSOFF_OFFB_SEC_MATERIALS), true, "material");
        get_index(L, &c, count_of(L, NPSOFF_OFFB_SEC_TEXTURES), true, "texture");
        get_index(L, &c, count_of(L, NPSOFF_OFFB_SEC_LIGHTS), true, "light");
        get_index(L, &c, count_of(L, NPSOFF_OFFB_SEC_LMODELS), true, "lmodel");
        uint64_t source_at = c.off;
        uint32_t source = get_u32(&c);
        switch (source) {
        case NPSOFF_FROM_DEFPOLY: get_index(L, &c, 1, false, "group"); break;
        case NPSOFF_FROM_MESH: get_index(L, &c, count_of(L, NPSOFF_OFFB_SEC_MESHES), false, "group"); break;
        case NPSOFF_FROM_PRIMITIVE:
            get_index(L, &c, count_of(L, NPSOFF_OFFB_SEC_PRIMITIVES), false, "group");
            break;
        default:
            note(L, NPSOFF_LOAD_BAD_VALUE, source_at, "'source' is %" PRIu32 ", not a known value (0 to 2)",
                 source);
            get_u32(&c);
            break;
        }
        get_f64(L, &c, true, "break_threshold");
        get_f64(L, &c, true, "bend_threshold");
    }
    check_tiling_end(L, NPSOFF_OFFB_SEC_ATTRIBUTE_RUNS, next);
}

/* Stored normals: runs in polygon order, apart, within the polygons; each kind's normals used
 * in order, every one of them. */
static void check_normal_runs(loader *L) {
    const section *s = &L->sec[NPSOFF_OFFB_SEC_NORMAL_RUNS];
    uint64_t next = 0, used[2] = {0, 0};
    const uint64_t have[2] = {count_of(L, NPSOFF_OFFB_SEC_NORMALS),
                              count_of(L, NPSOFF_OFFB_SEC_PACKED_NORMALS)};
    for (size_t i = 0; i < s->count; i++) {
        cursor c = record_at(L, NPSOFF_OFFB_SEC_NORMAL_RUNS, i, NPSOFF_OFFB_SIZE_NORMAL_RUNS);
        uint64_t at = c.off;
        uint32_t first = get_u32(&c), n = get_u32(&c), index = get_u32(&c), kind = get_u32(&c);
        if (first < next)
            note(L, NPSOFF_LOAD_BAD_VALUE, at,
                 "the run starts at polygon %" PRIu32 ", before the one before ended (%" PRIu64 ")", first,
                 next);
        if (n == 0) note(L, NPSOFF_LOAD_BAD_VALUE, at + 4, "the run holds no polygons");
        check_range(L, at, first, n, L->npolygons, "polygons");
        next = (uint64_t)first + n;
        if (kind > NPSOFF_OFFB_NORMAL_PACKED) {
            note(L, NPSOFF_LOAD_BAD_VALUE, at + 12, "'kind' is %" PRIu32 ", not a known value (0 or 1)",
                 kind);
            continue;
        }
        if (index != used[kind])
            note(L, NPSOFF_LOAD_BAD_VALUE, at + 8,
                 "the run's normals start at %" PRIu32 "; the runs before used %" PRIu64, index, used[kind]);
        check_range(L, at + 8, index, n, have[kind], kind ? "packed normals" : "normals");
        used[kind] = (uint64_t)index + n;
    }
    L->sec_id = NPSOFF_OFFB_SEC_NORMAL_RUNS;
    L->rec = s->count;
    for (int k = 0; k < 2; k++)
        if (used[k] < have[k])
            note(L, NPSOFF_LOAD_BAD_VALUE, s->offset + s->length,
                 "the runs use %" PRIu64 " of the %" PRIu64 " %s", used[k], have[k],
                 k ? "packed normals" : "normals");
}

/* The DIS entity type (version 2.1): one record, its reserved bytes zero. */
static void decode_dis(loader *L, npsoff_view *v) {
    const section *s = &L->sec[NPSOFF_OFFB_SEC_DIS];
    if (!s->present) return;
    cursor c = record_at(L, NPSOFF_OFFB_SEC_DIS, 0, NPSOFF_OFFB_SIZE_DIS);
    const unsigned char *p = c.p;
    uint16_t *t = v->physics.dis_entity_type;
    t[0] = p[0], t[1] = p[1], t[2] = le16(p + 2);
    for (int k = 3; k < 7; k++)
        t[k] = p[k + 1];
    for (int k = 8; k < 16; k++)
        if (p[k]) {
            note(L, NPSOFF_LOAD_BAD_VALUE, c.off + (uint64_t)k,
                 "the dis record's reserved byte %d is not zero", k);
            break;
        }
}

/* The collision (version 2.2).  Without the section (a 2.0 or 2.1 file, or an object without
 * shape, friction or static) the object has no shape, the default friction (computed) and is
 * not static.  The file flag of version 2.3 says the shape was left out of the text (the
 * bounding volume the compiler chose, or none). */
static void decode_contact(loader *L, npsoff_view *v) {
    npsoff_physics *ph = &v->physics;
    const section *s = &L->sec[NPSOFF_OFFB_SEC_CONTACT];
    if (L->file_flags & NPSOFF_OFFB_FILE_SHAPE_COMPUTED) ph->computed |= NPSOFF_COMPUTED_COLLISION_SHAPE;
    if (!s->present) {
        ph->collision_shape = NPSOFF_SHAPE_NONE;
        ph->friction = npsoff_default.friction;
        ph->is_static = false;
        ph->computed |= NPSOFF_COMPUTED_FRICTION;
        return;
    }
    cursor c = record_at(L, NPSOFF_OFFB_SEC_CONTACT, 0, NPSOFF_OFFB_SIZE_CONTACT);
    const unsigned char *p = c.p;
    if (p[0] >= NPSOFF_SHAPE_COUNT)
        note(L, NPSOFF_LOAD_BAD_VALUE, c.off, "collision shape %u: not a shape (0 to %d)", p[0],
             NPSOFF_SHAPE_COUNT - 1);
    if (p[1] & ~NPSOFF_OFFB_CONTACT_KNOWN)
        note(L, NPSOFF_LOAD_BAD_VALUE, c.off + 1, "contact flags 0x%02x: bits 2-7 are reserved and must be 0",
             p[1]);
    for (int k = 2; k < 8; k++)
        if (p[k]) {
            note(L, NPSOFF_LOAD_BAD_VALUE, c.off + (uint64_t)k,
                 "the contact record's reserved byte %d is not zero", k);
            break;
        }
    ph->collision_shape = p[0] < NPSOFF_SHAPE_COUNT ? (npsoff_shape_type)p[0] : NPSOFF_SHAPE_NONE;
    ph->is_static = (p[1] & NPSOFF_OFFB_CONTACT_STATIC) != 0;
    if (p[1] & NPSOFF_OFFB_CONTACT_FRICTION_COMPUTED) ph->computed |= NPSOFF_COMPUTED_FRICTION;
    c.p += 8;
    c.off += 8;
    uint64_t at = c.off;
    ph->friction = get_f64(L, &c, false, "friction");
    if (!(ph->friction >= 0)) {
        note(L, NPSOFF_LOAD_BAD_VALUE, at, "friction %g: must not be negative", ph->friction);
        ph->friction = 0;
    }
}

static void check_line_runs(loader *L) {
    const section *s = &L->sec[NPSOFF_OFFB_SEC_LINE_RUNS];
    if (!s->present) return;
    uint64_t next = 0;
    for (size_t i = 0; i < s->count; i++) {
        cursor c = record_at(L, NPSOFF_OFFB_SEC_LINE_RUNS, i, NPSOFF_OFFB_SIZE_LINE_RUNS);
        uint64_t at = c.off;
        uint32_t first = get_u32(&c), n = get_u32(&c), base = get_u32(&c), step = get_u32(&c);
        check_tiling(L, at, &next, first, n);
        if (n > 0 && base + (uint64_t)(n - 1) * step > UINT32_MAX)
            note(L, NPSOFF_LOAD_BAD_VALUE, at + 8,
                 "line %" PRIu32 " + %" PRIu32 " x %" PRIu32 " passes the largest line number", base, n - 1,
                 step);
    }
    check_tiling_end(L, NPSOFF_OFFB_SEC_LINE_RUNS, next);
}

/* ---- the view ---- */

/* Reserves room for n elements of `size` bytes in the block being planned; false on overflow.
 * Every n here is at most its section's length divided by its record size, so the block is
 * bounded by a small multiple of the file's size. */
static bool reserve(size_t *total, size_t *at, uint64_t n, size_t size) {
    const size_t align = 16;
    if (*total > SIZE_MAX - (align - 1)) return false;
    size_t start = (*total + align - 1) & ~(align - 1);
    if (size && n > (SIZE_MAX - start) / size) return false;
    *at = start;
    *total = start + (size_t)n * size;
    return true;
}

npsoff_load_status loader_error(npsoff_load_error *err, npsoff_load_status status, const char *label,
                                const char *message) {
    err->status = status;
    snprintf(err->section, sizeof err->section, "%s", label);
    err->offset = 0;
    snprintf(err->message, sizeof err->message, "%s", message);
    return status;
}

static const void *at_section(const loader *L, int type) {
    const section *s = &L->sec[type];
    return s->present && s->count ? (const void *)(L->d + s->offset) : NULL;
}

/* Validates data[0..size) and makes its view; the view takes map and buffer on success only.
 * err is never NULL here. */
static npsoff_load_status load_view(const void *data, size_t size, void *map, void *buffer, npsoff_view **out,
                                    npsoff_load_error *err) {
    loader L;
    memset(&L, 0, sizeof L);
    L.d = data;
    L.n = size;
    L.err = err;
    uint64_t table_end = 0;
    npsoff_load_status st = check_header(&L, &table_end);
    if (st == NPSOFF_LOAD_OK) st = check_table(&L, table_end);
    if (st == NPSOFF_LOAD_OK) st = check_crcs(&L);
    if (st != NPSOFF_LOAD_OK) return st;

    size_t total = 0, at[13] = {0};
    bool ok =
        reserve(&total, &at[0], 1, sizeof(view_block)) &&
        reserve(&total, &at[1], count_of(&L, NPSOFF_OFFB_SEC_FORCES), sizeof(npsoff_force)) &&
        reserve(&total, &at[2], count_of(&L, NPSOFF_OFFB_SEC_GLOBAL_FORCES), sizeof(npsoff_global_force)) &&
        reserve(&total, &at[3], count_of(&L, NPSOFF_OFFB_SEC_MATERIALS), sizeof(npsoff_material)) &&
        reserve(&total, &at[4], count_of(&L, NPSOFF_OFFB_SEC_LIGHTS), sizeof(npsoff_light)) &&
        reserve(&total, &at[5], count_of(&L, NPSOFF_OFFB_SEC_LMODELS), sizeof(npsoff_lmodel)) &&
        reserve(&total, &at[6], count_of(&L, NPSOFF_OFFB_SEC_TEXTURES), sizeof(npsoff_texture)) &&
        reserve(&total, &at[7], count_of(&L, NPSOFF_OFFB_SEC_CONTROLS), sizeof(npsoff_control)) &&
        reserve(&total, &at[8], count_of(&L, NPSOFF_OFFB_SEC_MAPPINGS), sizeof(npsoff_mapping)) &&
        reserve(&total, &at[9], count_of(&L, NPSOFF_OFFB_SEC_MAPPING_KEYS), sizeof(npsoff_mapping_key)) &&
        reserve(&total, &at[10], count_of(&L, NPSOFF_OFFB_SEC_LINES), sizeof(npsoff_line)) &&
        reserve(&total, &at[11], count_of(&L, NPSOFF_OFFB_SEC_MESHES), sizeof(npsoff_mesh)) &&
        reserve(&total, &at[12], count_of(&L, NPSOFF_OFFB_SEC_PRIMITIVES), sizeof(npsoff_primitive));
    unsigned char *block = ok ? common_calloc(1, total) : NULL;
    if (!block)
        return fail(&L, NPSOFF_LOAD_NOMEM, "object", 0, "no memory for the %zu-byte view",
                    ok ? total : SIZE_MAX);
    /* The casts are safe: every offset is 16-aligned within a malloc'd block. */
    decoded dec = {
        (npsoff_force *)(void *)(block + at[1]),       (npsoff_global_force *)(void *)(block + at[2]),
        (npsoff_material *)(void *)(block + at[3]),    (npsoff_light *)(void *)(block + at[4]),
        (npsoff_lmodel *)(void *)(block + at[5]),      (npsoff_texture *)(void *)(block + at[6]),
        (npsoff_control *)(void *)(block + at[7]),     (npsoff_mapping *)(void *)(block + at[8]),
        (npsoff_mapping_key *)(void *)(block + at[9]), (npsoff_line *)(void *)(block + at[10]),
        (npsoff_mesh *)(void *)(block + at[11]),       (npsoff_primitive *)(void *)(block + at[12]),
    };
    view_block *vb = (view_block *)(void *)block;
    npsoff_view *v = &vb->view;

    /* 13 to 15: every problem is noted and the checks go on; nothing decoded is followed until
     * they are over, and the earliest problem of the first kind is reported. */
    check_strings(&L);
    decode_polygon_count(&L);
    decode_units(&L, &v->units);
    decode_physics(&L, v);
    decode_forces(&L, dec.forces);
    decode_global_forces(&L, dec.global_forces);
    decode_materials(&L, dec.materials);
    decode_lights(&L, dec.lights);
    decode_lmodels(&L, dec.lmodels);
    decode_textures(&L, dec.textures);
    decode_controls(&L, dec.controls);
    decode_keys(&L, dec.keys);
    decode_mappings(&L, dec.mappings, dec.keys);
    check_corner_encoding(&L);
    check_attribute_runs(&L);
    check_normal_runs(&L);
    decode_lines(&L, dec.lines);
    decode_meshes(&L, dec.meshes);
    decode_primitives(&L, dec.primitives);
    check_line_runs(&L);
    decode_dis(&L, v);
    decode_contact(&L, v);
    for (int k = 0; k < NKINDS; k++)
        if (L.first[k].status != NPSOFF_LOAD_OK) {
            *err = L.first[k];
            common_free(block);
            return err->status;
        }

    v->compact = (L.sec[NPSOFF_OFFB_SEC_VERTICES].flags & NPSOFF_OFFB_SF_COMPACT) != 0;
    v->forces = dec.forces;
    v->nforces = count_of(&L, NPSOFF_OFFB_SEC_FORCES);
    v->global_forces = dec.global_forces;
    v->nglobal_forces = count_of(&L, NPSOFF_OFFB_SEC_GLOBAL_FORCES);
    v->materials = dec.materials;
    v->nmaterials = count_of(&L, NPSOFF_OFFB_SEC_MATERIALS);
    v->lights = dec.lights;
    v->nlights = count_of(&L, NPSOFF_OFFB_SEC_LIGHTS);
    v->lmodels = dec.lmodels;
    v->nlmodels = count_of(&L, NPSOFF_OFFB_SEC_LMODELS);
    v->textures = dec.textures;
    v->ntextures = count_of(&L, NPSOFF_OFFB_SEC_TEXTURES);
    v->controls = dec.controls;
    v->ncontrols = count_of(&L, NPSOFF_OFFB_SEC_CONTROLS);
    v->mappings = dec.mappings;
    v->nmappings = count_of(&L, NPSOFF_OFFB_SEC_MAPPINGS);
    v->keys = dec.keys;
    v->nkeys = count_of(&L, NPSOFF_OFFB_SEC_MAPPING_KEYS);
    v->lines = dec.lines;
    v->nlines = count_of(&L, NPSOFF_OFFB_SEC_LINES);
    v->meshes = dec.meshes;
    v->nmeshes = count_of(&L, NPSOFF_OFFB_SEC_MESHES);
    v->primitives = dec.primitives;
    v->nprimitives = count_of(&L, NPSOFF_OFFB_SEC_PRIMITIVES);

    /* In place.  The casts are safe: the data are 8-byte aligned (npsoff_load_view sees to
     * that), every section starts on a 64-byte boundary, and step 4 proved the host reads the
     * file's integers and floats as they lie. */
    bool compact_normals = (L.sec[NPSOFF_OFFB_SEC_NORMALS].flags & NPSOFF_OFFB_SF_COMPACT) != 0;
    const void *verts = at_section(&L, NPSOFF_OFFB_SEC_VERTICES),
               *norms = at_section(&L, NPSOFF_OFFB_SEC_NORMALS);
    v->vertices = v->compact ? NULL : (const double(*)[3])verts;
    v->vertices_f32 = v->compact ? (const float(*)[3])verts : NULL;
    v->nvertices = count_of(&L, NPSOFF_OFFB_SEC_VERTICES);
    v->corners = at_section(&L, NPSOFF_OFFB_SEC_CORNERS);
    v->ncorners = count_of(&L, NPSOFF_OFFB_SEC_CORNERS);
    v->npolygons = L.npolygons;
    v->corner_runs = at_section(&L, NPSOFF_OFFB_SEC_CORNER_RUNS);
    v->ncorner_runs = count_of(&L, NPSOFF_OFFB_SEC_CORNER_RUNS);
    v->corner_offsets = at_section(&L, NPSOFF_OFFB_SEC_CORNER_OFFSETS);
    v->attribute_runs = at_section(&L, NPSOFF_OFFB_SEC_ATTRIBUTE_RUNS);
    v->nattribute_runs = count_of(&L, NPSOFF_OFFB_SEC_ATTRIBUTE_RUNS);
    v->line_runs = at_section(&L, NPSOFF_OFFB_SEC_LINE_RUNS);
    v->nline_runs = L.sec[NPSOFF_OFFB_SEC_LINE_RUNS].present ? count_of(&L, NPSOFF_OFFB_SEC_LINE_RUNS) : 0;
    v->normal_runs = at_section(&L, NPSOFF_OFFB_SEC_NORMAL_RUNS);
    v->nnormal_runs = count_of(&L, NPSOFF_OFFB_SEC_NORMAL_RUNS);
    v->normals = compact_normals ? NULL : (const double(*)[3])norms;
    v->normals_oct = compact_normals ? (const int16_t(*)[2])norms : NULL;
    v->nnormals = count_of(&L, NPSOFF_OFFB_SEC_NORMALS);
    v->packed_normals = (const double(*)[2])at_section(&L, NPSOFF_OFFB_SEC_PACKED_NORMALS);
    v->normal_codes = at_section(&L, NPSOFF_OFFB_SEC_NORMAL_CODES);
    v->npacked_normals = count_of(&L, NPSOFF_OFFB_SEC_PACKED_NORMALS);
    v->internal = vb;
    vb->map = map;
    vb->map_size = map ? size : 0;
    vb->buffer = buffer;
    *out = v;
    return NPSOFF_LOAD_OK;
}

/* ---- from a file ---- */

/* The open file, mapped read-only; when mapping is refused (some file systems, some
 * sandboxes) it is read into a buffer instead, which malloc aligns for any element type. */
static npsoff_load_status load_view_file(const char *path, npsoff_view **out, npsoff_load_error *err) {
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    struct stat sb;
    if (fd < 0 || fstat(fd, &sb) != 0 || !S_ISREG(sb.st_mode) || sb.st_size < 0 ||
        (uint64_t)(size_t)sb.st_size != (uint64_t)sb.st_size) {
        int e = fd < 0 ? errno : 0;
        if (fd >= 0) close(fd);
        char msg[sizeof err->message];
        snprintf(msg, sizeof msg, "'%s' cannot be opened as a regular file%s%s", path, e ? ": " : "",
                 e ? strerror(e) : "");
        return loader_error(err, NPSOFF_LOAD_IO, "file", msg);
    }
    size_t size = (size_t)sb.st_size;
    void *map = NULL, *buffer = NULL;
    const void *data = "";
    if (size > 0) {
        void *m = mmap(NULL, size, PROT_READ, MAP_PRIVATE, fd, 0);
        if (m != MAP_FAILED) {
            map = m;
            data = m;
        } else {
            buffer = common_malloc(size);
            if (!buffer) {
                close(fd);
                char msg[sizeof err->message];
                snprintf(msg, sizeof msg, "no memory to read the %zu-byte file", size);
                return loader_error(err, NPSOFF_LOAD_NOMEM, "file", msg);
            }
            size_t got = 0;
            while (got < size) {
                ssize_t r = read(fd, (char *)buffer + got, size - got);
                if (r < 0 && errno == EINTR) continue;
                if (r <= 0) break;
                got += (size_t)r;
            }
            if (got < size) {
                close(fd);
                common_free(buffer);
                char msg[sizeof err->message];
                snprintf(msg, sizeof msg, "'%s' could not be read (%zu of %zu bytes)", path, got, size);
                return loader_error(err, NPSOFF_LOAD_IO, "file", msg);
            }
            data = buffer;
        }
    }
    close(fd);
    npsoff_load_status st = load_view(data, size, map, buffer, out, err);
    if (st != NPSOFF_LOAD_OK) {
        if (map) munmap(map, size);
        common_free(buffer);
    }
    return st;
}

/* ---- the entry points ---- */

void loader_clear_error(npsoff_load_error *err) {
    memset(err, 0, sizeof *err);
    err->status = NPSOFF_LOAD_OK;
}

npsoff_load_status npsoff_load_view(const void *data, size_t size, npsoff_view **out,
                                    npsoff_load_error *err) {
    npsoff_load_error local;
    if (!err) err = &local;
    loader_clear_error(err);
    if (out) *out = NULL;
    if (!out || (!data && size))
        return loader_error(err, NPSOFF_LOAD_IO, "arguments",
                            "invalid arguments: no data or no place for the result");
    if (size == 0 || (uintptr_t)data % 8 == 0) return load_view(size ? data : "", size, NULL, NULL, out, err);
    /* Doubles must be 8-byte aligned to be used where they lie: a misaligned input is copied
     * once, into a block the view owns. */
    unsigned char *copy = common_malloc(size <= SIZE_MAX - 8 ? size + 8 : SIZE_MAX);
    if (!copy) return loader_error(err, NPSOFF_LOAD_NOMEM, "object", "no memory to align the input");
    unsigned char *aligned = copy + (8 - (uintptr_t)copy % 8) % 8;
    memcpy(aligned, data, size);
    npsoff_load_status st = load_view(aligned, size, NULL, copy, out, err);
    if (st != NPSOFF_LOAD_OK) common_free(copy);
    return st;
}

npsoff_load_status npsoff_load_view_file(const char *path, npsoff_view **out, npsoff_load_error *err) {
    npsoff_load_error local;
    if (!err) err = &local;
    loader_clear_error(err);
    if (out) *out = NULL;
    if (!path || !out)
        return loader_error(err, NPSOFF_LOAD_IO, "arguments",
                            "invalid arguments: no path or no place for the result");
    return load_view_file(path, out, err);
}

void npsoff_view_free(npsoff_view *view) {
    if (!view) return;
    view_block *vb = view->internal;
    if (vb->map) munmap(vb->map, vb->map_size);
    common_free(vb->buffer);
    common_free(vb);
}
