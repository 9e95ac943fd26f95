/* textures.h - the image files a deftexture names: found beside the object file, recognised by
 * their bytes (PNG, JPEG, SGI .rgb), and sent to the page (PNG and JPEG as they are, for the
 * browser to decode; SGI images decoded here to RGBA, since no browser reads them). */
#ifndef MOVER_TEXTURES_H
#define MOVER_TEXTURES_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

typedef enum mover_image_format {
    MOVER_IMAGE_NONE = 0,
    MOVER_IMAGE_PNG = 1,
    MOVER_IMAGE_JPEG = 2,
    MOVER_IMAGE_RGBA = 3
} mover_image_format;

typedef struct mover_texture_info {
    bool ok;
    const char *format;     /* "png", "jpeg", "sgi", or "" */
    uint32_t width, height; /* 0 when unknown (the page reads PNG and JPEG sizes itself) */
    char message[700];      /* why it cannot be used */
} mover_texture_info;

/* Largest image file read. */
#define MOVER_MAX_IMAGE ((size_t)64 << 20)

/* Where the file is and whether it is an image the tool can show. */
void mover_texture_probe(const char *dir, const char *file, mover_texture_info *out);

/* The bytes to send: PNG and JPEG as read, an SGI image decoded to RGBA (bottom row first, as
 * the file stores it and GL expects).  NULL with out->message when it cannot be read. */
unsigned char *mover_texture_load(const char *dir, const char *file, mover_image_format *format, size_t *len,
                                  mover_texture_info *out);

/* Decodes an SGI image (verbatim or RLE, 1 byte per channel, 1 to 4 channels) to RGBA. */
unsigned char *mover_sgi_decode(const unsigned char *data, size_t size, uint32_t *width, uint32_t *height,
                                char *why, size_t nwhy);

#endif
