/* resolve.h - what a file's declarations mean, worked out once for every later stage: its
 * units (the lint passes judge angles by them, lowering converts with them). */
#ifndef OFFC_RESOLVE_H
#define OFFC_RESOLVE_H

#include "check.h"
#include "lang.h"

typedef struct file_units {
    double base_to_si[BASE_COUNT]; /* the factor of each base unit to SI */
    double angle_to_degrees;       /* 1 for degrees, 180/pi when the file says radians */
} file_units;

/* The units of the first defunits block (the defaults without one), each word resolved
 * (UDUNITS-2 past the SI spellings); a word that does not resolve is reported through c and
 * leaves its quantity's default.  Every block's words are checked. */
void resolve_units(check_ctx *c, file_units *u);

#endif
