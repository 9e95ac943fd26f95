/* load.h - the runtime's validating loader for .offb files (formats/offb.md).  Part of the
 * runtime library: it needs neither the compiler, flex, bison nor UDUNITS-2.  Every byte of
 * the input is distrusted: lengths, offsets, alignment, CRCs and every index are checked with
 * overflow-safe arithmetic before use, and a bad file yields a status, never a crash. */
#ifndef NPSOFF_LOAD_H
#define NPSOFF_LOAD_H

#include <stddef.h>
#include <stdint.h>

#include "ir.h"
#include "npsoff.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Why a load failed.  The values are stable API: never reuse one. */
typedef enum npsoff_load_status {
    NPSOFF_LOAD_OK = 0,
    NPSOFF_LOAD_IO = 1,              /* the file could not be opened, mapped or read */
    NPSOFF_LOAD_NOMEM = 2,
    NPSOFF_LOAD_TRUNCATED = 3,       /* shorter than its header or its declared length */
    NPSOFF_LOAD_BAD_SIGNATURE = 4,   /* not .offb, or mangled in transfer (text mode, 7-bit) */
    NPSOFF_LOAD_BAD_VERSION = 5,     /* a major version this reader does not know */
    NPSOFF_LOAD_BAD_FLOAT = 6,       /* the float check value does not match: not IEEE 754 LE */
    NPSOFF_LOAD_BAD_HEADER = 7,      /* inconsistent header fields (length, counts, flags) */
    NPSOFF_LOAD_BAD_SECTION = 8,     /* a section table entry out of bounds, misaligned or overlapping */
    NPSOFF_LOAD_UNKNOWN_CRITICAL = 9,/* a critical section this reader does not know */
    NPSOFF_LOAD_BAD_CRC = 10,        /* a section's CRC-32 does not match its bytes */
    NPSOFF_LOAD_MISSING_SECTION = 11,/* a required section is absent, or present twice */
    NPSOFF_LOAD_BAD_LENGTH = 12,     /* a section's length disagrees with its element count */
    NPSOFF_LOAD_BAD_STRING = 13,     /* a string reference outside the string table or unterminated */
    NPSOFF_LOAD_BAD_INDEX = 14,      /* an index out of range (vertex, material, force, control...) */
    NPSOFF_LOAD_BAD_VALUE = 15,      /* a value the format forbids (NaN, an unknown enum, a bad count) */
    NPSOFF_LOAD_STATUS_COUNT
} npsoff_load_status;

typedef struct npsoff_load_error {
    npsoff_load_status status;
    char section[32];        /* the section the problem is in ("header", "polygons", ...) */
    uint64_t offset;         /* byte offset in the file where the problem was found */
    char message[192];       /* one sentence, naming section and offset */
} npsoff_load_error;

/* A short English phrase for a status, never NULL. */
const char *npsoff_load_status_string(npsoff_load_status status);

/* Loads from memory the caller keeps alive and unchanged while the object is used (arrays may
 * point into it: zero-copy).  err may be NULL.  On failure *out is NULL and err says why; a
 * NULL out, or NULL data with a nonzero size, is NPSOFF_LOAD_IO.
 *
 * A loaded object is read-only: its vertices and corners point into the input when it is
 * 8-byte aligned and the host is little-endian with IEEE doubles, and its names always point
 * into the input's string table.  Copy what you mean to change.  ir->path is the text file the
 * object was compiled from, as the writer recorded it (or NULL).  Free with npsoff_ir_free. */
npsoff_load_status npsoff_load_memory(const void *data, size_t size, npsoff_ir **out, npsoff_load_error *err);

/* Loads a file, mapping it read-only with mmap where possible (else reading it into memory);
 * the object owns the mapping.  The file must not change while the object is in use. */
npsoff_load_status npsoff_load_file(const char *path, npsoff_ir **out, npsoff_load_error *err);

#ifdef __cplusplus
}
#endif
#endif
