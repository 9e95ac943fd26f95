/* defaults.c - the defaults table (include/npsoff/defaults.def) as data. */
#include "npsoff/defaults.h"

const npsoff_defaults npsoff_default = {
#define DEFAULT(name, value, unit, doc) .name = value,
#define DEFAULT3(name, x, y, z, unit, doc) .name = {x, y, z},
#define DEFAULT4(name, x, y, z, w, unit, doc) .name = {x, y, z, w},
#include "npsoff/defaults.def"
#undef DEFAULT
#undef DEFAULT3
#undef DEFAULT4
};
