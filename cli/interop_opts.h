/* interop_opts.h - the options `offc import` and `offc export` share: the other format's
 * units, axes, scale and the object's name (docs/interop.md). */
#ifndef OFFC_INTEROP_OPTS_H
#define OFFC_INTEROP_OPTS_H

#include <stdbool.h>

#include "npsoff/interop.h"

/* Takes argv[*i] when it is --units, --up, --forward, --scale or --name (advancing *i past a
 * separate value).  Returns 1 when taken, 0 when argv[*i] is another option, -1 after telling
 * stderr what is wrong with its value. */
int cli_interop_option(const char *command, int argc, char **argv, int *i, npsoff_interop_options *o);

/* Prints a result's notes, "NAME: note: ..." each, on stderr. */
void cli_interop_notes(const char *name, const npsoff_interop_result *r);

#endif
