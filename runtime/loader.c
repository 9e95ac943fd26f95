/* loader.c - the runtime's validating .offb loader (formats/offb.md section 9): the file's
 * structure first (signature, header, section table, CRCs, lengths), then one pass that
 * decodes every record field by field and remembers the first bad string, index and value.
 * Where the file's bytes are already in the host's form (vertices, corners, names) the
 * object points into them instead of copying. */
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
#include <zlib.h>

#include "../common/alloc.h"
#include "npsoff/ir.h"
#include "npsoff/load.h"
#include "npsoff/offb.h"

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

/* ---- the section table, from offb.h's list ---- */

enum { NSEC = NPSOFF_OFFB_SEC_LAST + 1 }; /* indexed by type id; 0 unused */

static const char *const section_name[NSEC] = {
#define X_NAME(id, value, name, size, csize) [value] = name,
    NPSOFF_OFFB_SECTIONS(X_NAME)
#undef X_NAME
};

static const uint32_t record_size[NSEC] = {
#define X_SIZE(id, value, name, size, csize) [value] = size,
    NPSOFF_OFFB_SECTIONS(X_SIZE)
#undef X_SIZE
};

static const uint32_t compact_size[NSEC] = {
#define X_CSIZE(id, value, name, size, csize) [value] = csize,
    NPSOFF_OFFB_SECTIONS(X_CSIZE)
#undef X_CSIZE
};

static bool known_type(uint32_t type) { return type >= 1 && type < NSEC; }

/* ---- little-endian reads: memcpy-free byte assembly works on any host ---- */

static uint16_t le16(const unsigned char *p) { return (uint16_t)(p[0] | (p[1] << 8)); }

static uint32_t le32(const unsigned char *p) {
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static uint64_t le64(const unsigned char *p) { return (uint64_t)le32(p) | (uint64_t)le32(p + 4) << 32; }

/* Step 4 proved that the host's doubles are IEEE 754 with the integers' byte order, so the
 * bits go straight into a double. */
static double bits_f64(uint64_t bits) {
    double x;
    memcpy(&x, &bits, sizeof x);
    return x;
}

static float bits_f32(uint32_t bits) {
    float x;
    memcpy(&x, &bits, sizeof x);
    return x;
}

/* Little-endian with IEEE doubles: the file's vertex and corner arrays are the host's. */
static bool host_native(void) {
    const uint32_t one = 1;
    unsigned char first;
    memcpy(&first, &one, 1);
    const double check = NPSOFF_OFFB_CHECK_VALUE;
    uint64_t bits;
    memcpy(&bits, &check, sizeof bits);
    return first == 1 && bits == NPSOFF_OFFB_CHECK_BITS;
}

/* CRC-32 of any length: zlib's length argument may be narrower than size_t. */
static uLong crc_add(uLong crc, const unsigned char *p, uint64_t n) {
    while (n > 0) {
        uInt chunk = n > (1u << 30) ? (1u << 30) : (uInt)n;
        crc = crc32(crc, p, chunk);
        p += chunk;
        n -= chunk;
    }
    return crc;
}

/* ---- the loader's state ---- */

typedef struct section {
    bool present;
    uint32_t flags, crc, count;
    uint64_t offset, length;
    uint64_t entry; /* file offset of its table entry, for messages */
} section;

typedef struct loader {
    const unsigned char *d;
    size_t n;
    npsoff_load_error *err;
    section sec[NSEC];
    bool native;
    /* The decoding pass: where it is, for messages. */
    int sec_id;
    size_t rec;
    /* The string table, once checked (ok false: no reference can be followed). */
    const char *strings;
    size_t nstrings;
    bool strings_ok;
    /* The first problem of each kind the decoding pass met; the earliest kind wins. */
    npsoff_load_error first_string, first_index, first_value;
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

/* A problem found while decoding: kept when it is the first of its kind. */
static void note(loader *L, npsoff_load_status status, uint64_t offset, const char *fmt, ...) {
    npsoff_load_error *e = status == NPSOFF_LOAD_BAD_STRING  ? &L->first_string
                           : status == NPSOFF_LOAD_BAD_INDEX ? &L->first_index
                                                             : &L->first_value;
    if (e->status != NPSOFF_LOAD_OK) return;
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

/* ---- steps 1 to 12: the file's structure ---- */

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
    /* 3: a later major version may lay the header out differently: nothing more is read. */
    unsigned major = le16(d + NPSOFF_OFFB_H_MAJOR), minor = le16(d + NPSOFF_OFFB_H_MINOR);
    if (major != NPSOFF_OFFB_MAJOR)
        return fail(L, NPSOFF_LOAD_BAD_VERSION, "header", NPSOFF_OFFB_H_MAJOR,
                    "format version %u.%u; this reader knows %u.x", major, minor, NPSOFF_OFFB_MAJOR);
    /* 4: the float check, on the file's bits and then on this host's reading of them. */
    uint64_t check = le64(d + NPSOFF_OFFB_H_CHECK);
    if (check != NPSOFF_OFFB_CHECK_BITS)
        return fail(L, NPSOFF_LOAD_BAD_FLOAT, "header", NPSOFF_OFFB_H_CHECK,
                    "the float check value is 0x%016" PRIx64 ", not 370.5 as IEEE 754 little-endian", check);
    if (bits_f64(check) != NPSOFF_OFFB_CHECK_VALUE)
        return fail(L, NPSOFF_LOAD_BAD_FLOAT, "header", NPSOFF_OFFB_H_CHECK,
                    "this host does not read IEEE 754 doubles in the integers' byte order");
    /* 5: the table must fit before its CRC can be taken. */
    uint32_t nsec = le32(d + NPSOFF_OFFB_H_NSECTIONS);
    uint64_t end = NPSOFF_OFFB_HEADER_SIZE + (uint64_t)nsec * NPSOFF_OFFB_ENTRY_SIZE; /* < 2^38 */
    if (end > length)
        return fail(L, NPSOFF_LOAD_BAD_HEADER, "header", NPSOFF_OFFB_H_NSECTIONS,
                    "%" PRIu32 " sections need a %" PRIu64 "-byte table; the file has %" PRIu64 " bytes",
                    nsec, end, length);
    static const unsigned char zero[4] = {0, 0, 0, 0};
    uLong crc = crc32(0L, Z_NULL, 0);
    crc = crc_add(crc, d, NPSOFF_OFFB_H_CRC);
    crc = crc_add(crc, zero, sizeof zero);
    crc = crc_add(crc, d + NPSOFF_OFFB_HEADER_SIZE, end - NPSOFF_OFFB_HEADER_SIZE);
    uint32_t want = le32(d + NPSOFF_OFFB_H_CRC);
    if ((uint32_t)crc != want)
        return fail(L, NPSOFF_LOAD_BAD_CRC, "header", NPSOFF_OFFB_H_CRC,
                    "header CRC is 0x%08" PRIx32 ", the header and table give 0x%08" PRIx32, want,
                    (uint32_t)crc);
    /* 6 */
    uint32_t flags = le32(d + NPSOFF_OFFB_H_FLAGS);
    if (flags & NPSOFF_OFFB_FILE_RESERVED)
        return fail(L, NPSOFF_LOAD_BAD_HEADER, "header", NPSOFF_OFFB_H_FLAGS,
                    "reserved file flags 0x%08" PRIx32 " set", flags & NPSOFF_OFFB_FILE_RESERVED);
    *table_end = end;
    return NPSOFF_LOAD_OK;
}

static const char *type_label(uint32_t type) {
    return known_type(type) ? section_name[type] : "section table";
}

static npsoff_load_status check_table(loader *L, uint64_t table_end) {
    const unsigned char *d = L->d;
    uint64_t n = L->n;
    uint32_t nsec = le32(d + NPSOFF_OFFB_H_NSECTIONS);
    /* 7: bounds, alignment, order.  Offsets increasing makes overlap one comparison. */
    uint64_t prev_end = table_end;
    for (uint32_t i = 0; i < nsec; i++) {
        uint64_t e = NPSOFF_OFFB_HEADER_SIZE + (uint64_t)i * NPSOFF_OFFB_ENTRY_SIZE;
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
        uint64_t e = NPSOFF_OFFB_HEADER_SIZE + (uint64_t)i * NPSOFF_OFFB_ENTRY_SIZE;
        uint32_t type = le32(d + e + NPSOFF_OFFB_E_TYPE), flags = le32(d + e + NPSOFF_OFFB_E_FLAGS);
        if (!known_type(type) && (flags & NPSOFF_OFFB_SF_CRITICAL))
            return fail(L, NPSOFF_LOAD_UNKNOWN_CRITICAL, "section table", e + NPSOFF_OFFB_E_TYPE,
                        "section %" PRIu32 " has type %" PRIu32
                        ", unknown to this reader, and is marked critical",
                        i, type);
    }
    /* 9 */
    for (uint32_t i = 0; i < nsec; i++) {
        uint64_t e = NPSOFF_OFFB_HEADER_SIZE + (uint64_t)i * NPSOFF_OFFB_ENTRY_SIZE;
        uint32_t type = le32(d + e + NPSOFF_OFFB_E_TYPE), flags = le32(d + e + NPSOFF_OFFB_E_FLAGS);
        if (!known_type(type)) continue;
        uint32_t allowed = NPSOFF_OFFB_SF_CRITICAL | (compact_size[type] ? NPSOFF_OFFB_SF_COMPACT : 0u);
        if (flags & ~allowed)
            return fail(L, NPSOFF_LOAD_BAD_SECTION, section_name[type], e + NPSOFF_OFFB_E_FLAGS,
                        "section flags 0x%08" PRIx32 " use bits this section does not define", flags);
    }
    /* 10: unknown sections are skipped unread. */
    for (uint32_t i = 0; i < nsec; i++) {
        uint64_t e = NPSOFF_OFFB_HEADER_SIZE + (uint64_t)i * NPSOFF_OFFB_ENTRY_SIZE;
        uint32_t type = le32(d + e + NPSOFF_OFFB_E_TYPE);
        if (!known_type(type)) continue;
        uint64_t off = le64(d + e + NPSOFF_OFFB_E_OFFSET), len = le64(d + e + NPSOFF_OFFB_E_LENGTH);
        uint32_t want = le32(d + e + NPSOFF_OFFB_E_CRC);
        uint32_t got = (uint32_t)crc_add(crc32(0L, Z_NULL, 0), d + off, len);
        if (got != want)
            return fail(L, NPSOFF_LOAD_BAD_CRC, section_name[type], off,
                        "section CRC is 0x%08" PRIx32 " in the table, its bytes give 0x%08" PRIx32, want,
                        got);
    }
    /* 11 */
    for (uint32_t i = 0; i < nsec; i++) {
        uint64_t e = NPSOFF_OFFB_HEADER_SIZE + (uint64_t)i * NPSOFF_OFFB_ENTRY_SIZE;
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
    for (int t = 1; t < NSEC; t++)
        if (!L->sec[t].present)
            return fail(L, NPSOFF_LOAD_MISSING_SECTION, section_name[t], table_end,
                        "the required section '%s' (type %d) is missing", section_name[t], t);
    /* 12: length = count x record size, the product checked before it is trusted. */
    for (int t = 1; t < NSEC; t++) {
        const section *s = &L->sec[t];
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
        if ((t == NPSOFF_OFFB_SEC_UNITS || t == NPSOFF_OFFB_SEC_PHYSICS) && s->count != 1)
            return fail(L, NPSOFF_LOAD_BAD_LENGTH, section_name[t], at,
                        "count %" PRIu32 ": this section holds one record", s->count);
        uint64_t size = (s->flags & NPSOFF_OFFB_SF_COMPACT) ? compact_size[t] : record_size[t];
        if (s->count > UINT64_MAX / size || s->count * size != s->length)
            return fail(L, NPSOFF_LOAD_BAD_LENGTH, section_name[t], s->entry + NPSOFF_OFFB_E_LENGTH,
                        "%" PRIu64 " bytes for %" PRIu32 " records of %" PRIu64 " bytes", s->length, s->count,
                        size);
    }
    return NPSOFF_LOAD_OK;
}

/* ---- the decoding pass (steps 13 to 15) ---- */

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

/* A string reference: NULL for 0, a pointer into the table otherwise (which step 13 proved
 * ends in NUL, so every offset inside it starts a terminated string).  Where the IR always has
 * a string (every name but a mesh's, a primitive's and the physics block's), 0 is refused. */
static const char *get_ref(loader *L, cursor *c, const char *field, bool required) {
    uint64_t at = c->off;
    uint32_t ref = get_u32(c);
    if (ref == 0) {
        if (required)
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

static void decode_physics(loader *L, npsoff_ir *ir) {
    npsoff_physics *p = &ir->physics;
    cursor c = record_at(L, NPSOFF_OFFB_SEC_PHYSICS, 0, NPSOFF_OFFB_SIZE_PHYSICS);
    ir->physics_name = get_opt_str(L, &c, "name");
    ir->path = get_opt_str(L, &c, "source");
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
}

static void decode_forces(loader *L, npsoff_ir *ir) {
    for (size_t i = 0; i < ir->nforces; i++) {
        npsoff_force *f = &ir->forces[i];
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

static void decode_global_forces(loader *L, npsoff_ir *ir) {
    for (size_t i = 0; i < ir->nglobal_forces; i++) {
        npsoff_global_force *g = &ir->global_forces[i];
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

static void decode_materials(loader *L, npsoff_ir *ir) {
    for (size_t i = 0; i < ir->nmaterials; i++) {
        npsoff_material *m = &ir->materials[i];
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

static void decode_lights(loader *L, npsoff_ir *ir) {
    for (size_t i = 0; i < ir->nlights; i++) {
        npsoff_light *g = &ir->lights[i];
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

static void decode_lmodels(loader *L, npsoff_ir *ir) {
    const uint32_t known = NPSOFF_OFFB_LMODEL_LOCAL_VIEWER | NPSOFF_OFFB_LMODEL_TWO_SIDE;
    for (size_t i = 0; i < ir->nlmodels; i++) {
        npsoff_lmodel *m = &ir->lmodels[i];
        cursor c = record_at(L, NPSOFF_OFFB_SEC_LMODELS, i, NPSOFF_OFFB_SIZE_LMODELS);
        m->name = get_str(L, &c, "name");
        uint32_t flags = get_flags(L, &c, known, "flags");
        m->local_viewer = flags & NPSOFF_OFFB_LMODEL_LOCAL_VIEWER;
        m->two_side = flags & NPSOFF_OFFB_LMODEL_TWO_SIDE;
        get_f64s(L, &c, m->ambient, 3, false, "ambient");
        get_f64s(L, &c, m->attenuation, 3, false, "attenuation");
    }
}

static void decode_textures(loader *L, npsoff_ir *ir) {
    for (size_t i = 0; i < ir->ntextures; i++) {
        cursor c = record_at(L, NPSOFF_OFFB_SEC_TEXTURES, i, NPSOFF_OFFB_SIZE_TEXTURES);
        ir->textures[i].name = get_str(L, &c, "name");
        ir->textures[i].file = get_str(L, &c, "file");
    }
}

static void decode_controls(loader *L, npsoff_ir *ir) {
    for (size_t i = 0; i < ir->ncontrols; i++) {
        npsoff_control *k = &ir->controls[i];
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

static void decode_mappings(loader *L, npsoff_ir *ir) {
    for (size_t i = 0; i < ir->nmappings; i++) {
        npsoff_mapping *m = &ir->mappings[i];
        cursor c = record_at(L, NPSOFF_OFFB_SEC_MAPPINGS, i, NPSOFF_OFFB_SIZE_MAPPINGS);
        m->name = get_str(L, &c, "name");
        m->control = get_index(L, &c, ir->ncontrols, false, "control");
        m->force = get_index(L, &c, ir->nforces, false, "force");
        get_reserved(L, &c);
        get_f64s(L, &c, m->rot_to_force_origin, 9, false, "rot_to_force_origin");
        get_f64s(L, &c, m->rot_to_force_vector, 9, false, "rot_to_force_vector");
        get_f64s(L, &c, m->trans_to_force_origin, 9, false, "trans_to_force_origin");
        get_f64s(L, &c, m->trans_to_force_vector, 9, false, "trans_to_force_vector");
    }
}

/* Vertices: checked for finiteness in place; copied only when they are not already doubles
 * in the host's form (compact, a big-endian host, or a misaligned buffer). */
static void decode_vertices(loader *L, npsoff_ir *ir, bool in_place) {
    const section *s = &L->sec[NPSOFF_OFFB_SEC_VERTICES];
    bool compact = s->flags & NPSOFF_OFFB_SF_COMPACT;
    L->sec_id = NPSOFF_OFFB_SEC_VERTICES;
    const unsigned char *p = L->d + s->offset;
    for (size_t i = 0; i < ir->nvertices; i++) {
        L->rec = i;
        for (int k = 0; k < 3; k++) {
            uint64_t at = s->offset + (uint64_t)i * (compact ? 12u : 24u) + (uint64_t)k * (compact ? 4u : 8u);
            double x = compact ? (double)bits_f32(le32(p)) : bits_f64(le64(p));
            p += compact ? 4 : 8;
            check_f64(L, at, x, false, k == 0 ? "x" : k == 1 ? "y" : "z");
            if (!in_place) ir->vertices[i][k] = x;
        }
    }
}

static void decode_corners(loader *L, npsoff_ir *ir, bool in_place) {
    const section *s = &L->sec[NPSOFF_OFFB_SEC_CORNERS];
    L->sec_id = NPSOFF_OFFB_SEC_CORNERS;
    const unsigned char *p = L->d + s->offset;
    for (size_t i = 0; i < ir->ncorners; i++, p += 4) {
        uint32_t v = le32(p);
        if (v >= ir->nvertices) {
            L->rec = i;
            note(L, NPSOFF_LOAD_BAD_INDEX, s->offset + (uint64_t)i * 4,
                 "corner refers to vertex %" PRIu32 " of %zu", v, ir->nvertices);
        }
        if (!in_place) ir->corners[i] = v;
    }
}

static void check_range(loader *L, uint64_t at, uint32_t first, uint32_t count, size_t n, const char *what) {
    if ((uint64_t)first + count > n)
        note(L, NPSOFF_LOAD_BAD_INDEX, at, "%s %" PRIu32 " + %" PRIu32 " run past the %zu there are", what,
             first, count, n);
}

/* Two's complement, whatever the host's conversion rules. */
static int snorm16(uint16_t bits) { return bits >= 0x8000u ? (int)bits - 0x10000 : (int)bits; }

static void oct_decode(int qu, int qv, double n[3]) {
    double u = qu / (double)NPSOFF_OFFB_OCT_SCALE, v = qv / (double)NPSOFF_OFFB_OCT_SCALE;
    double z = 1.0 - fabs(u) - fabs(v);
    if (z < 0) {
        double fu = (1.0 - fabs(v)) * (u >= 0 ? 1.0 : -1.0), fv = (1.0 - fabs(u)) * (v >= 0 ? 1.0 : -1.0);
        u = fu;
        v = fv;
    }
    double len = sqrt(u * u + v * v + z * z);
    n[0] = u / len;
    n[1] = v / len;
    n[2] = z / len;
}

static void decode_polygons(loader *L, npsoff_ir *ir) {
    const section *s = &L->sec[NPSOFF_OFFB_SEC_POLYGONS];
    bool compact = s->flags & NPSOFF_OFFB_SF_COMPACT;
    size_t size = compact ? NPSOFF_OFFB_SIZE_POLYGONS_COMPACT : NPSOFF_OFFB_SIZE_POLYGONS;
    for (size_t i = 0; i < ir->npolygons; i++) {
        npsoff_polygon *g = &ir->polygons[i];
        cursor c = record_at(L, NPSOFF_OFFB_SEC_POLYGONS, i, size);
        uint64_t at = c.off;
        g->first = get_u32(&c);
        g->count = get_u32(&c);
        check_range(L, at, g->first, g->count, ir->ncorners, "corners");
        g->material = get_index(L, &c, ir->nmaterials, true, "material");
        g->texture = get_index(L, &c, ir->ntextures, true, "texture");
        g->light = get_index(L, &c, ir->nlights, true, "light");
        g->lmodel = get_index(L, &c, ir->nlmodels, true, "lmodel");
        uint64_t source_at = c.off;
        uint32_t source = get_u32(&c);
        switch (source) {
        case NPSOFF_FROM_DEFPOLY: g->group = get_index(L, &c, 1, false, "group"); break;
        case NPSOFF_FROM_MESH: g->group = get_index(L, &c, ir->nmeshes, false, "group"); break;
        case NPSOFF_FROM_PRIMITIVE: g->group = get_index(L, &c, ir->nprimitives, false, "group"); break;
        default:
            note(L, NPSOFF_LOAD_BAD_VALUE, source_at, "'source' is %" PRIu32 ", not a known value (0 to 2)",
                 source);
            source = NPSOFF_FROM_DEFPOLY;
            g->group = get_u32(&c);
            break;
        }
        g->source = (npsoff_poly_source)source;
        g->line = get_u32(&c);
        if (compact) {
            uint64_t oct_at = c.off;
            int qu = snorm16(le16(c.p)), qv = snorm16(le16(c.p + 2));
            c.p += 4;
            c.off += 4;
            if (qu == NPSOFF_OFFB_OCT_ZERO && qv == NPSOFF_OFFB_OCT_ZERO) {
                g->normal[0] = g->normal[1] = g->normal[2] = 0;
            } else {
                if (qu == NPSOFF_OFFB_OCT_ZERO || qv == NPSOFF_OFFB_OCT_ZERO)
                    note(L, NPSOFF_LOAD_BAD_VALUE, oct_at,
                         "compact normal (%d, %d): -32768 only in the zero pair", qu, qv);
                oct_decode(qu, qv, g->normal);
            }
        } else {
            get_reserved(L, &c);
            get_f64s(L, &c, g->normal, 3, false, "normal");
        }
        g->break_threshold = get_f64(L, &c, true, "break_threshold");
        g->bend_threshold = get_f64(L, &c, true, "bend_threshold");
    }
}

static void decode_lines(loader *L, npsoff_ir *ir) {
    for (size_t i = 0; i < ir->nlines; i++) {
        npsoff_line *l = &ir->lines[i];
        cursor c = record_at(L, NPSOFF_OFFB_SEC_LINES, i, NPSOFF_OFFB_SIZE_LINES);
        uint64_t at = c.off;
        l->first = get_u32(&c);
        l->count = get_u32(&c);
        check_range(L, at, l->first, l->count, ir->ncorners, "corners");
        l->material = get_index(L, &c, ir->nmaterials, true, "material");
        l->line = get_u32(&c);
    }
}

static void decode_meshes(loader *L, npsoff_ir *ir) {
    for (size_t i = 0; i < ir->nmeshes; i++) {
        npsoff_mesh *m = &ir->meshes[i];
        cursor c = record_at(L, NPSOFF_OFFB_SEC_MESHES, i, NPSOFF_OFFB_SIZE_MESHES);
        m->name = get_opt_str(L, &c, "name");
        uint64_t at = c.off;
        m->first_polygon = get_u32(&c);
        m->npolygons = get_u32(&c);
        check_range(L, at, m->first_polygon, m->npolygons, ir->npolygons, "polygons");
        get_reserved(L, &c);
    }
}

static void decode_primitives(loader *L, npsoff_ir *ir) {
    for (size_t i = 0; i < ir->nprimitives; i++) {
        npsoff_primitive *m = &ir->primitives[i];
        cursor c = record_at(L, NPSOFF_OFFB_SEC_PRIMITIVES, i, NPSOFF_OFFB_SIZE_PRIMITIVES);
        m->name = get_opt_str(L, &c, "name");
        m->type = (npsoff_primitive_type)get_enum(L, &c, NPSOFF_BOX, "type");
        m->quality = get_u32(&c);
        m->material = get_index(L, &c, ir->nmaterials, true, "material");
        m->texture = get_index(L, &c, ir->ntextures, true, "texture");
        uint64_t at = c.off;
        m->first_polygon = get_u32(&c);
        m->npolygons = get_u32(&c);
        check_range(L, at, m->first_polygon, m->npolygons, ir->npolygons, "polygons");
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

/* ---- the object's memory: one block for the IR and every decoded array ---- */

typedef struct loaded {
    npsoff_ir ir;
    void *map; /* the file's mapping (npsoff_load_file), or NULL */
    size_t map_size;
    void *buffer; /* the file read into memory when mapping failed, or NULL */
} loaded;

static void release_loaded(npsoff_ir *ir) {
    loaded *ld = ir->internal;
    if (!ld) return;
    if (ld->map) munmap(ld->map, ld->map_size);
    offc_free(ld->buffer);
    offc_free(ld);
}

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

static npsoff_load_status load(const void *data, size_t size, void *map, void *buffer, npsoff_ir **out,
                               npsoff_load_error *err) {
    loader L;
    memset(&L, 0, sizeof L);
    L.d = data;
    L.n = size;
    L.err = err;
    uint64_t table_end = 0;
    npsoff_load_status st = check_header(&L, &table_end);
    if (st == NPSOFF_LOAD_OK) st = check_table(&L, table_end);
    if (st != NPSOFF_LOAD_OK) return st;

    const section *S = L.sec;
    L.native = host_native();
    const unsigned char *vbase = L.d + S[NPSOFF_OFFB_SEC_VERTICES].offset;
    const unsigned char *cbase = L.d + S[NPSOFF_OFFB_SEC_CORNERS].offset;
    bool vert_in_place = L.native && !(S[NPSOFF_OFFB_SEC_VERTICES].flags & NPSOFF_OFFB_SF_COMPACT) &&
                         (uintptr_t)vbase % 8 == 0;
    bool corn_in_place = L.native && (uintptr_t)cbase % 8 == 0;

    size_t total = 0, at[16] = {0};
    bool ok =
        reserve(&total, &at[0], 1, sizeof(loaded)) &&
        reserve(&total, &at[1], S[NPSOFF_OFFB_SEC_FORCES].count, sizeof(npsoff_force)) &&
        reserve(&total, &at[2], S[NPSOFF_OFFB_SEC_GLOBAL_FORCES].count, sizeof(npsoff_global_force)) &&
        reserve(&total, &at[3], S[NPSOFF_OFFB_SEC_MATERIALS].count, sizeof(npsoff_material)) &&
        reserve(&total, &at[4], S[NPSOFF_OFFB_SEC_LIGHTS].count, sizeof(npsoff_light)) &&
        reserve(&total, &at[5], S[NPSOFF_OFFB_SEC_LMODELS].count, sizeof(npsoff_lmodel)) &&
        reserve(&total, &at[6], S[NPSOFF_OFFB_SEC_TEXTURES].count, sizeof(npsoff_texture)) &&
        reserve(&total, &at[7], S[NPSOFF_OFFB_SEC_CONTROLS].count, sizeof(npsoff_control)) &&
        reserve(&total, &at[8], S[NPSOFF_OFFB_SEC_MAPPINGS].count, sizeof(npsoff_mapping)) &&
        reserve(&total, &at[9], vert_in_place ? 0 : S[NPSOFF_OFFB_SEC_VERTICES].count, sizeof(double[3])) &&
        reserve(&total, &at[10], corn_in_place ? 0 : S[NPSOFF_OFFB_SEC_CORNERS].count, sizeof(uint32_t)) &&
        reserve(&total, &at[11], S[NPSOFF_OFFB_SEC_POLYGONS].count, sizeof(npsoff_polygon)) &&
        reserve(&total, &at[12], S[NPSOFF_OFFB_SEC_LINES].count, sizeof(npsoff_line)) &&
        reserve(&total, &at[13], S[NPSOFF_OFFB_SEC_MESHES].count, sizeof(npsoff_mesh)) &&
        reserve(&total, &at[14], S[NPSOFF_OFFB_SEC_PRIMITIVES].count, sizeof(npsoff_primitive));
    unsigned char *block = ok ? offc_calloc(1, total) : NULL;
    if (!block)
        return fail(&L, NPSOFF_LOAD_NOMEM, "object", 0, "no memory for the %zu-byte object",
                    ok ? total : SIZE_MAX);

    loaded *ld = (loaded *)(void *)block;
    npsoff_ir *ir = &ld->ir;
    ir->internal = ld;
    ir->release = release_loaded;
    /* The casts are safe: every offset is 16-aligned within a malloc'd block. */
    ir->forces = (npsoff_force *)(void *)(block + at[1]);
    ir->nforces = S[NPSOFF_OFFB_SEC_FORCES].count;
    ir->global_forces = (npsoff_global_force *)(void *)(block + at[2]);
    ir->nglobal_forces = S[NPSOFF_OFFB_SEC_GLOBAL_FORCES].count;
    ir->materials = (npsoff_material *)(void *)(block + at[3]);
    ir->nmaterials = S[NPSOFF_OFFB_SEC_MATERIALS].count;
    ir->lights = (npsoff_light *)(void *)(block + at[4]);
    ir->nlights = S[NPSOFF_OFFB_SEC_LIGHTS].count;
    ir->lmodels = (npsoff_lmodel *)(void *)(block + at[5]);
    ir->nlmodels = S[NPSOFF_OFFB_SEC_LMODELS].count;
    ir->textures = (npsoff_texture *)(void *)(block + at[6]);
    ir->ntextures = S[NPSOFF_OFFB_SEC_TEXTURES].count;
    ir->controls = (npsoff_control *)(void *)(block + at[7]);
    ir->ncontrols = S[NPSOFF_OFFB_SEC_CONTROLS].count;
    ir->mappings = (npsoff_mapping *)(void *)(block + at[8]);
    ir->nmappings = S[NPSOFF_OFFB_SEC_MAPPINGS].count;
    /* In place, the arrays point into read-only file bytes: see load.h. */
    ir->vertices = vert_in_place ? (double(*)[3])(uintptr_t)vbase : (double(*)[3])(void *)(block + at[9]);
    ir->nvertices = S[NPSOFF_OFFB_SEC_VERTICES].count;
    ir->corners = corn_in_place ? (uint32_t *)(uintptr_t)cbase : (uint32_t *)(void *)(block + at[10]);
    ir->ncorners = S[NPSOFF_OFFB_SEC_CORNERS].count;
    ir->polygons = (npsoff_polygon *)(void *)(block + at[11]);
    ir->npolygons = S[NPSOFF_OFFB_SEC_POLYGONS].count;
    ir->lines = (npsoff_line *)(void *)(block + at[12]);
    ir->nlines = S[NPSOFF_OFFB_SEC_LINES].count;
    ir->meshes = (npsoff_mesh *)(void *)(block + at[13]);
    ir->nmeshes = S[NPSOFF_OFFB_SEC_MESHES].count;
    ir->primitives = (npsoff_primitive *)(void *)(block + at[14]);
    ir->nprimitives = S[NPSOFF_OFFB_SEC_PRIMITIVES].count;

    /* 13 to 15, in one pass: a problem is noted, decoding goes on (nothing decoded is followed
     * until the pass is over), and the earliest kind of problem is reported. */
    check_strings(&L);
    decode_units(&L, &ir->units);
    decode_physics(&L, ir);
    decode_forces(&L, ir);
    decode_global_forces(&L, ir);
    decode_materials(&L, ir);
    decode_lights(&L, ir);
    decode_lmodels(&L, ir);
    decode_textures(&L, ir);
    decode_controls(&L, ir);
    decode_mappings(&L, ir);
    decode_vertices(&L, ir, vert_in_place);
    decode_corners(&L, ir, corn_in_place);
    decode_polygons(&L, ir);
    decode_lines(&L, ir);
    decode_meshes(&L, ir);
    decode_primitives(&L, ir);

    const npsoff_load_error *first = L.first_string.status  ? &L.first_string
                                     : L.first_index.status ? &L.first_index
                                     : L.first_value.status ? &L.first_value
                                                            : NULL;
    if (first) {
        *err = *first;
        offc_free(block);
        return first->status;
    }
    ld->map = map;
    ld->map_size = map ? size : 0;
    ld->buffer = buffer;
    *out = ir;
    return NPSOFF_LOAD_OK;
}

static void clear_error(npsoff_load_error *err) {
    memset(err, 0, sizeof *err);
    err->status = NPSOFF_LOAD_OK;
}

npsoff_load_status npsoff_load_memory(const void *data, size_t size, npsoff_ir **out,
                                      npsoff_load_error *err) {
    npsoff_load_error local;
    if (!err) err = &local;
    clear_error(err);
    if (out) *out = NULL;
    if (!out || (!data && size)) {
        err->status = NPSOFF_LOAD_IO;
        snprintf(err->section, sizeof err->section, "%s", "arguments");
        snprintf(err->message, sizeof err->message, "%s",
                 "invalid arguments: no data or no place for the result");
        return NPSOFF_LOAD_IO;
    }
    return load(data ? data : "", size, NULL, NULL, out, err);
}

/* The open file, mapped read-only; when mapping is refused (some file systems, some
 * sandboxes) it is read into a buffer instead, which malloc aligns for any element type. */
npsoff_load_status npsoff_load_file(const char *path, npsoff_ir **out, npsoff_load_error *err) {
    npsoff_load_error local;
    if (!err) err = &local;
    clear_error(err);
    if (out) *out = NULL;
    if (!path || !out) {
        err->status = NPSOFF_LOAD_IO;
        snprintf(err->section, sizeof err->section, "%s", "arguments");
        snprintf(err->message, sizeof err->message, "%s",
                 "invalid arguments: no path or no place for the result");
        return NPSOFF_LOAD_IO;
    }
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    struct stat sb;
    if (fd < 0 || fstat(fd, &sb) != 0 || !S_ISREG(sb.st_mode) || sb.st_size < 0 ||
        (uint64_t)(size_t)sb.st_size != (uint64_t)sb.st_size) {
        int e = fd < 0 ? errno : 0;
        if (fd >= 0) close(fd);
        err->status = NPSOFF_LOAD_IO;
        snprintf(err->section, sizeof err->section, "%s", "file");
        snprintf(err->message, sizeof err->message, "'%s' cannot be opened as a regular file%s%s", path,
                 e ? ": " : "", e ? strerror(e) : "");
        return NPSOFF_LOAD_IO;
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
            buffer = offc_malloc(size);
            if (!buffer) {
                close(fd);
                err->status = NPSOFF_LOAD_NOMEM;
                snprintf(err->section, sizeof err->section, "%s", "file");
                snprintf(err->message, sizeof err->message, "no memory to read the %zu-byte file", size);
                return NPSOFF_LOAD_NOMEM;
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
                offc_free(buffer);
                err->status = NPSOFF_LOAD_IO;
                snprintf(err->section, sizeof err->section, "%s", "file");
                snprintf(err->message, sizeof err->message, "'%s' could not be read (%zu of %zu bytes)", path,
                         got, size);
                return NPSOFF_LOAD_IO;
            }
            data = buffer;
        }
    }
    close(fd);
    npsoff_load_status st = load(data, size, map, buffer, out, err);
    if (st != NPSOFF_LOAD_OK) {
        if (map) munmap(map, size);
        offc_free(buffer);
    }
    return st;
}
