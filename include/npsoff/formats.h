/* formats.h - the writers: an IR as canonical NPSOFF text, or as the binary .offb format
 * (formats/offb.md).  Part of the compiler library. */
#ifndef NPSOFF_FORMATS_H
#define NPSOFF_FORMATS_H

#include <stdbool.h>
#include <stddef.h>

#include "ir.h"
#include "npsoff.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Zero-initialised options mean the defaults: lossless. */
typedef struct npsoff_binary_options {
    bool compact; /* quantise geometry: float32 vertices, compressed normals */
} npsoff_binary_options;

/* Writes ir as .offb bytes into a buffer the caller frees with npsoff_free.  With compact,
 * *max_error (may be NULL) receives the largest absolute change any vertex coordinate
 * underwent, in metres, and *max_normal_error the largest normal angle change in radians
 * (both 0 when lossless).  The same IR always gives the same bytes.  An IR the loader would
 * reject (NaN, an index out of range, an unknown enum) is NPSOFF_ERR_INVALID, so whatever this
 * writes loads; a count past 2^32 - 1, or a compact vertex beyond float32, NPSOFF_ERR_LIMIT. */
npsoff_status npsoff_write_binary(const npsoff_ir *ir, const npsoff_binary_options *options, void **data,
                                  size_t *size, double *max_error, double *max_normal_error);

/* Writes ir as canonical NPSOFF text: one stable layout, SI units declared, every number in
 * the shortest form that reads back to the same double, computed values left out (so they
 * are computed again, and stay marked computed).  The same IR always gives the same bytes.
 * The buffer is NUL-terminated; free it with npsoff_free. */
npsoff_status npsoff_write_ascii(const npsoff_ir *ir, char **text, size_t *size);

/* Frees a buffer a writer returned. */
void npsoff_free(void *buffer);

#ifdef __cplusplus
}
#endif
#endif
