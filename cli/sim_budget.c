/* sim_budget.c - see sim_budget.h. */
#include "sim_budget.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static const char units[] = "KMGT";

bool sim_parse_size(const char *s, uint64_t *out) {
    if (strcmp(s, "none") == 0) {
        *out = UINT64_MAX;
        return true;
    }
    if (*s < '0' || *s > '9') return false;
    uint64_t n = 0;
    for (; *s >= '0' && *s <= '9'; s++) {
        if (n > (UINT64_MAX - (uint64_t)(*s - '0')) / 10) return false;
        n = n * 10 + (uint64_t)(*s - '0');
    }
    if (*s) {
        const char *u = strchr(units, *s);
        if (!u || s[1]) return false;
        for (long k = 0; k <= u - units; k++) {
            if (n > UINT64_MAX >> 10) return false;
            n <<= 10;
        }
    }
    *out = n;
    return true;
}

void sim_format_size(uint64_t n, char *buf, size_t size) {
    if (n < 1024) {
        snprintf(buf, size, "%llu bytes", (unsigned long long)n);
        return;
    }
    double v = (double)n;
    int k = -1;
    while (v >= 1024 && k < 3)
        v /= 1024, k++;
    if (v > 1023.9 && k < 3) v /= 1024, k++; /* not "1024 KiB" */
    char number[16];
    snprintf(number, sizeof number, "%.1f", ceil(v * 10) / 10); /* up: it is said of a bound */
    size_t len = strlen(number);
    if (len > 2 && strcmp(number + len - 2, ".0") == 0) number[len - 2] = '\0'; /* "1 GiB", not "1.0 GiB" */
    snprintf(buf, size, "%s %ciB", number, units[k]);
}

void sim_size_option(uint64_t n, char *buf, size_t size) {
    int k = -1;
    uint64_t unit = 1;
    while (k < 3 && n / unit >= 1024)
        unit <<= 10, k++;
    uint64_t whole = n / unit + (n % unit != 0);
    if (k < 0)
        snprintf(buf, size, "%llu", (unsigned long long)whole);
    else
        snprintf(buf, size, "%llu%c", (unsigned long long)whole, units[k]);
}
