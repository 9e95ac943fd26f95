/* crc32.h - the CRC-32 of the binary format (zlib's, ISO 3309, PNG's), fast on large buffers:
 * the writer and the runtime's loader both checksum every section with it. */
#ifndef OFFC_CRC32_H
#define OFFC_CRC32_H

#include <stddef.h>
#include <stdint.h>

/* Exactly zlib's crc32(crc, data, n): start with crc = 0, or continue a previous result.  Any
 * length (zlib's own length argument may be narrower than size_t). */
uint32_t common_crc32(uint32_t crc, const void *data, size_t n);

#endif
