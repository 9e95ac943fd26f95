/* gltf_read.c - the GLB container and the glTF JSON, read by offc (gltf_read.h). */
#include "gltf_read.h"

#include <stdint.h>
#include <stdio.h>
#include <string.h>

static uint32_t le32(const unsigned char *p) {
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

bool gltf_is_glb(const unsigned char *d, size_t n) { return n >= 4 && memcmp(d, "glTF", 4) == 0; }

/* GLB: a 12-byte header (magic, version 2, total length), then chunks of (length, type,
 * bytes): the first JSON, an optional BIN (glTF 2.0 section 4.4). */
json_t *gltf_read_json(const unsigned char *d, size_t n, bool glb, char *why, size_t why_size) {
    json_error_t err;
    const char *text = (const char *)d;
    size_t len = n;
    if (glb) {
        if (n < 20) {
            snprintf(why, why_size, "a GLB is at least 20 bytes (a header and a chunk's); this one has %zu",
                     n);
            return NULL;
        }
        uint32_t version = le32(d + 4), total = le32(d + 8);
        if (version != 2) {
            snprintf(why, why_size, "GLB version %u; offc reads glTF 2.0 (version 2)", version);
            return NULL;
        }
        if (total != n) {
            snprintf(why, why_size, "the GLB header says %u bytes, but the file has %zu (is it truncated?)",
                     total, n);
            return NULL;
        }
        size_t off = 12;
        for (int chunk = 0; off < n; chunk++) {
            if (n - off < 8) {
                snprintf(why, why_size, "GLB chunk %d at byte %zu is cut short: its header needs 8 bytes",
                         chunk, off);
                return NULL;
            }
            uint32_t clen = le32(d + off), type = le32(d + off + 4);
            if (clen > n - off - 8) {
                snprintf(why, why_size,
                         "GLB chunk %d says it is %u bytes long, but only %zu follow its header (is the "
                         "chunk length "
                         "wrong?)",
                         chunk, clen, n - off - 8);
                return NULL;
            }
            if (clen % 4) {
                snprintf(why, why_size, "GLB chunk %d is %u bytes long, not a multiple of 4", chunk, clen);
                return NULL;
            }
            if (chunk == 0) {
                if (type != 0x4E4F534Au) {
                    snprintf(why, why_size, "the first GLB chunk is not JSON");
                    return NULL;
                }
                text = (const char *)d + off + 8;
                len = clen;
            }
            off += 8 + (size_t)clen;
        }
    }
    json_t *root = json_loadb(text, len, JSON_REJECT_DUPLICATES | JSON_ALLOW_NUL, &err);
    if (!root) {
        snprintf(why, why_size, "its JSON is invalid at line %d, column %d: %s", err.line, err.column,
                 err.text);
        return NULL;
    }
    if (!json_is_object(root)) {
        json_decref(root);
        snprintf(why, why_size, "its JSON is not an object");
        return NULL;
    }
    return root;
}
