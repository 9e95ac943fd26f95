/* defaults.c - the defaults table (include/npsoff/defaults.def) as data. */
#include "npsoff/defaults.h"

#include <math.h>

const npsoff_defaults npsoff_default = {
#define DEFAULT(name, value, unit, doc) .name = value,
#define DEFAULT3(name, x, y, z, unit, doc) .name = {x, y, z},
#define DEFAULT4(name, x, y, z, w, unit, doc) .name = {x, y, z, w},
#include "npsoff/defaults.def"
#undef DEFAULT
#undef DEFAULT3
#undef DEFAULT4
};

/* r^3 - c, nearly exactly: r*r and r2*r are split into their rounded values and exact errors
 * by fma, and r3 - c is exact (Sterbenz: r3 is within a few ulps of c). */
static double cube_residual(double r, double c) {
    double r2 = r * r, r2e = fma(r, r, -r2), r3 = r2 * r, r3e = fma(r2, r, -r3);
    return (r3 - c) + (r3e + r2e * r);
}

double npsoff_standin_radius(double mass, double density) {
    double c = 3 * mass / (4 * 3.14159265358979323846 * density), r = cbrt(c);
    if (!isfinite(r) || r == 0) return r;
    /* From libm's answer (glibc's is up to two ulps off), one ulp at a time towards the smaller
     * exact residual, until neither neighbour is nearer: the residual is monotonic on each
     * side of the root, so every start ends on the same double. */
    double err = fabs(cube_residual(r, c));
    for (int steps = 0; steps < 64; steps++) {
        double down = nextafter(r, -INFINITY), up = nextafter(r, INFINITY);
        double ed = fabs(cube_residual(down, c)), eu = fabs(cube_residual(up, c));
        if (ed < err && ed <= eu)
            r = down, err = ed;
        else if (eu < err)
            r = up, err = eu;
        else
            break;
    }
    return r;
}
