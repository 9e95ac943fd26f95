/* textures.c - finding, recognising and reading deftexture images; an SGI decoder, since the
 * format's own examples use SGI .rgb and no browser reads it.  Every length is checked. */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L
#endif

#include "textures.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static bool resolve(const char *dir, const char *file, char *path, size_t n) {
    if (!file || !file[0]) return false;
    int k = file[0] == '/' ? snprintf(path, n, "%s", file) : snprintf(path, n, "%s/%s", dir, file);
    return k > 0 && (size_t)k < n;
}

static const char *sniff(const unsigned char *b, size_t n, mover_image_format *f) {
    if (n >= 8 && memcmp(b, "\x89PNG\r\n\x1a\n", 8) == 0) {
        *f = MOVER_IMAGE_PNG;
        return "png";
    }
    if (n >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) {
        *f = MOVER_IMAGE_JPEG;
        return "jpeg";
    }
    if (n >= 2 && b[0] == 0x01 && b[1] == 0xDA) { /* SGI magic 474, big-endian */
        *f = MOVER_IMAGE_RGBA;
        return "sgi";
    }
    *f = MOVER_IMAGE_NONE;
    return "";
}

static unsigned char *read_file(const char *path, size_t *len, char *why, size_t nwhy) {
    FILE *fp = fopen(path, "rb");
    if (!fp) {
        snprintf(why, nwhy, "cannot read texture '%.400s': %s", path, strerror(errno));
        return NULL;
    }
    struct stat st;
    if (fstat(fileno(fp), &st) != 0 || !S_ISREG(st.st_mode) ||
        (unsigned long long)st.st_size > MOVER_MAX_IMAGE) {
        snprintf(why, nwhy, "texture '%.400s' is not a regular file of at most %zu bytes", path,
                 MOVER_MAX_IMAGE);
        fclose(fp);
        return NULL;
    }
    size_t n = (size_t)st.st_size;
    unsigned char *b = malloc(n ? n : 1);
    if (!b || fread(b, 1, n, fp) != n) {
        snprintf(why, nwhy, "cannot read texture '%.400s'", path);
        free(b);
        fclose(fp);
        return NULL;
    }
    fclose(fp);
    *len = n;
    return b;
}

static uint32_t be16(const unsigned char *p) { return (uint32_t)p[0] << 8 | p[1]; }
static uint32_t be32(const unsigned char *p) {
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

unsigned char *mover_sgi_decode(const unsigned char *d, size_t n, uint32_t *width, uint32_t *height,
                                char *why, size_t nwhy) {
    if (n < 512 || be16(d) != 474) {
        snprintf(why, nwhy, "not an SGI image (no 512-byte header with magic 474)");
        return NULL;
    }
    unsigned storage = d[2], bpc = d[3];
    uint32_t xs = be16(d + 6), ys = be16(d + 8), zs = be16(d + 10);
    if (be16(d + 4) < 2) ys = 1;
    if (be16(d + 4) < 3) zs = 1;
    if (bpc != 1 || storage > 1 || xs == 0 || ys == 0 || zs == 0 || zs > 4 || xs > 16384 || ys > 16384) {
        snprintf(why, nwhy,
                 "unsupported SGI image (%u bytes per channel, storage %u, %ux%ux%u): 1 byte per "
                 "channel, 1 to 4 channels, at most 16384 pixels a side",
                 bpc, storage, xs, ys, zs);
        return NULL;
    }
    size_t npix = (size_t)xs * ys;
    unsigned char *out = malloc(npix * 4);
    if (!out) {
        snprintf(why, nwhy, "out of memory");
        return NULL;
    }
    for (size_t i = 0; i < npix; i++)
        out[4 * i + 3] = 255;
    unsigned char *row = malloc(xs);
    if (!row) {
        free(out);
        snprintf(why, nwhy, "out of memory");
        return NULL;
    }
    bool ok = true;
    for (uint32_t z = 0; z < zs && ok; z++) {
        for (uint32_t y = 0; y < ys && ok; y++) {
            if (storage == 0) {
                size_t off = 512 + ((size_t)z * ys + y) * xs;
                if (off > n || xs > n - off)
                    ok = false;
                else
                    memcpy(row, d + off, xs);
            } else {
                size_t tab = (size_t)z * ys + y, tabs = (size_t)ys * zs;
                if (512 + 8 * tabs > n) {
                    ok = false;
                    break;
                }
                size_t start = be32(d + 512 + 4 * tab), len = be32(d + 512 + 4 * tabs + 4 * tab);
                if (start > n || len > n - start) {
                    ok = false;
                    break;
                }
                const unsigned char *p = d + start, *e = p + len;
                uint32_t x = 0;
                while (p < e && ok) {
                    unsigned c = *p++, count = c & 0x7F;
                    if (count == 0) break;
                    if (x + count > xs)
                        ok = false;
                    else if (c & 0x80) {
                        if ((size_t)(e - p) < count)
                            ok = false;
                        else {
                            memcpy(row + x, p, count);
                            p += count;
                        }
                    } else {
                        if (p >= e)
                            ok = false;
                        else
                            memset(row + x, *p++, count);
                    }
                    x += count;
                }
                if (x != xs) ok = false;
            }
            for (uint32_t x = 0; x < xs && ok; x++) {
                unsigned char *px = out + 4 * ((size_t)y * xs + x);
                if (zs <= 2 && z == 0)
                    px[0] = px[1] = px[2] = row[x];
                else if (zs == 2 && z == 1)
                    px[3] = row[x];
                else
                    px[z] = row[x];
            }
        }
    }
    free(row);
    if (!ok) {
        free(out);
        snprintf(why, nwhy, "corrupt SGI image: a row runs past the file or its width");
        return NULL;
    }
    *width = xs;
    *height = ys;
    return out;
}

unsigned char *mover_texture_load(const char *dir, const char *file, mover_image_format *format, size_t *len,
                                  mover_texture_info *info) {
    memset(info, 0, sizeof *info);
    info->format = "";
    char path[4096];
    if (!resolve(dir, file, path, sizeof path)) {
        snprintf(info->message, sizeof info->message, "texture file name '%.200s' is empty or too long",
                 file ? file : "");
        return NULL;
    }
    size_t n = 0;
    unsigned char *b = read_file(path, &n, info->message, sizeof info->message);
    if (!b) return NULL;
    info->format = sniff(b, n, format);
    if (*format == MOVER_IMAGE_NONE) {
        snprintf(info->message, sizeof info->message,
                 "texture '%.200s' is not a PNG, JPEG or SGI image (its first bytes say otherwise)", path);
        free(b);
        return NULL;
    }
    if (*format == MOVER_IMAGE_RGBA) {
        char why[200];
        unsigned char *rgba = mover_sgi_decode(b, n, &info->width, &info->height, why, sizeof why);
        free(b);
        if (!rgba) {
            snprintf(info->message, sizeof info->message, "texture '%.200s': %s", path, why);
            return NULL;
        }
        *len = (size_t)info->width * info->height * 4;
        info->ok = true;
        return rgba;
    }
    info->ok = true;
    *len = n;
    return b;
}

void mover_texture_probe(const char *dir, const char *file, mover_texture_info *out) {
    mover_image_format f;
    size_t n;
    unsigned char *b = mover_texture_load(dir, file, &f, &n, out);
    free(b);
}
