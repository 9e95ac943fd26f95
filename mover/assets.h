/* assets.h - the page's files, embedded in the binary by the build (mover/tools/embed.c writes
 * BUILD/mover/assets.c from mover/web/ and the locked npm packages), gzip-compressed. */
#ifndef MOVER_ASSETS_H
#define MOVER_ASSETS_H

#include <stddef.h>

typedef struct mover_asset {
    const char *path;          /* "/index.html", "/vendor/three.module.js", ... */
    const char *type;          /* its Content-Type */
    const unsigned char *data; /* gzip */
    size_t len;
    size_t raw_len; /* before compression */
} mover_asset;

extern const mover_asset mover_assets[];
extern const size_t mover_nassets;

/* The asset at a request path ("/" is "/index.html"), or NULL. */
const mover_asset *mover_asset_find(const char *path);

#endif
