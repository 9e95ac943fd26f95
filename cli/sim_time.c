/* sim_time.c - the time of a step as offc sim prints it (see sim_time.h). */
#include "sim_time.h"

#include <stdlib.h>
#include <string.h>

#include "npsoff/npsoff.h"

void sim_clock_init(sim_clock *c, double dt) {
    c->dt = dt;
    c->digits = 0;
    c->decimals = -1;
    /* The same digits as npsoff_format_number_g, in the form d.ddde±X, so they can be counted. */
    char buf[40];
    for (int digits = 15; digits <= 17; digits++) {
        snprintf(buf, sizeof buf, "%.*e", digits - 1, dt);
        if (strtod(buf, NULL) == dt) break;
    }
    char *e = strchr(buf, 'e');
    if (!(dt > 0) || !e) return;
    long exponent = strtol(e + 1, NULL, 10);
    char mantissa[24];
    size_t n = 0;
    for (const char *p = buf; p < e && n + 1 < sizeof mantissa; p++)
        if (*p >= '0' && *p <= '9') mantissa[n++] = *p;
    while (n > 1 && mantissa[n - 1] == '0')
        n--;
    uint64_t digits = 0;
    for (size_t i = 0; i < n; i++)
        digits = digits * 10 + (uint64_t)(mantissa[i] - '0');
    long scale = exponent - (long)(n - 1); /* dt = digits x 10^scale */
    for (; scale > 0; scale--) {
        if (digits > UINT64_MAX / 10) return;
        digits *= 10;
    }
    if (scale < -19) return;
    c->digits = digits;
    c->decimals = (int)-scale;
}

size_t sim_clock_format(const sim_clock *c, uint64_t k, char *buf) {
    if (c->decimals < 0 || (c->digits && k > UINT64_MAX / c->digits))
        return npsoff_format_number_g((double)k * c->dt, buf);
    uint64_t t = k * c->digits, p10 = 1;
    for (int i = 0; i < c->decimals; i++)
        p10 *= 10;
    int n = snprintf(buf, SIM_TIME_CHARS, "%llu", (unsigned long long)(t / p10));
    uint64_t frac = t % p10;
    if (frac) {
        n += snprintf(buf + n, SIM_TIME_CHARS - (size_t)n, ".%0*llu", c->decimals, (unsigned long long)frac);
        while (buf[n - 1] == '0')
            buf[--n] = '\0';
    }
    return (size_t)n;
}

void sim_clock_print(const sim_clock *c, FILE *f, uint64_t k) {
    char buf[SIM_TIME_CHARS];
    sim_clock_format(c, k, buf);
    fputs(buf, f);
}
