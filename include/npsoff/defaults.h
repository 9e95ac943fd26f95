/* defaults.h - the value of every field a file may leave out (defaults.def), for every stage:
 * the compiler fills them in, the canonical writer leaves out what equals them, the runtime's
 * *_default_def() functions start from them. */
#ifndef NPSOFF_DEFAULTS_H
#define NPSOFF_DEFAULTS_H

#ifdef __cplusplus
extern "C" {
#endif

/* One member per line of defaults.def, named as there, in SI (but light_spot_cutoff, degrees). */
typedef struct npsoff_defaults {
#define DEFAULT(name, value, unit, doc) double name;
#define DEFAULT3(name, x, y, z, unit, doc) double name[3];
#define DEFAULT4(name, x, y, z, w, unit, doc) double name[4];
#include "defaults.def"
#undef DEFAULT
#undef DEFAULT3
#undef DEFAULT4
} npsoff_defaults;

extern const npsoff_defaults npsoff_default;

/* The radius of the sphere that stands in for an object with nothing to weigh: a uniform solid
 * of MASS at DENSITY, the cube root of 3 m / (4 pi rho) nearest the exact one, so the same on
 * every machine (libm's cbrt is not correctly rounded, and glibc's aarch64 and x86-64 builds
 * differ by an ulp for some arguments).  The compiler and `offc info` both use it. */
double npsoff_standin_radius(double mass, double density);

#ifdef __cplusplus
}
#endif
#endif
