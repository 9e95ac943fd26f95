/* loader.h - what the loader (loader.c) shares with view.c, which builds an IR from the views
 * it makes: how a failure outside the file's bytes is reported. */
#ifndef OFFC_LOADER_H
#define OFFC_LOADER_H

#include "npsoff/load.h"

/* Sets err to "no failure". */
void loader_clear_error(npsoff_load_error *err);
/* Fills err for a failure outside the file's bytes (arguments, memory, the file system). */
npsoff_load_status loader_error(npsoff_load_error *err, npsoff_load_status status, const char *label,
                                const char *message);

#endif
