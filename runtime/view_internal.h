/* view_internal.h - what the loader (loader.c) and the view's users (view.c) share: the memory
 * behind an npsoff_view. */
#ifndef OFFC_VIEW_INTERNAL_H
#define OFFC_VIEW_INTERNAL_H

#include <stddef.h>

#include "npsoff/load.h"

/* One allocation: this header, then the view's decoded arrays. */
typedef struct view_block {
    npsoff_view view;
    void *map;       /* the file's mapping (npsoff_load_view_file), or NULL */
    size_t map_size;
    void *buffer;    /* the file read into memory, or an aligned copy of the input, or NULL */
} view_block;

/* Validates data[0..size) and makes its view; the view takes map and buffer on success only.
 * err is never NULL here. */
npsoff_load_status view_load(const void *data, size_t size, void *map, void *buffer, npsoff_view **out,
                             npsoff_load_error *err);

/* Opens, maps (or reads) and validates a file: npsoff_load_view_file's work. */
npsoff_load_status view_load_file(const char *path, npsoff_view **out, npsoff_load_error *err);

/* Fills err for a failure outside the file's bytes (arguments, memory, the file system). */
npsoff_load_status view_error(npsoff_load_error *err, npsoff_load_status status, const char *label,
                              const char *message);

#endif
