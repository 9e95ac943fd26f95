/* options.c - command-line option parsing shared by the offc commands. */
#include "options.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "suggest.h"

char *cli_option_value(int argc, char **argv, int *i, const char *name) {
    size_t n = strlen(name);
    if (strncmp(argv[*i], name, n) != 0) return NULL;
    if (argv[*i][n] == '=') return argv[*i] + n + 1;
    if (argv[*i][n] != '\0') return NULL;
    return *i + 1 < argc ? argv[++*i] : argv[*i] + n;
}

int cli_option_choose(const char *command, const char *what, const char *value, const char *const *choices,
                      size_t n) {
    for (size_t i = 0; i < n; i++)
        if (strcmp(value, choices[i]) == 0) return (int)i;
    const char *guess = cli_suggest(value, choices, n);
    fprintf(stderr, "offc: unknown %s '%s'", what, value);
    if (guess) fprintf(stderr, "; did you mean '%s'?", guess);
    fprintf(stderr, "\nTry 'offc %s --help' for more information.\n", command);
    return -1;
}

bool cli_parse_number(const char *s, const char *end, double *out) {
    char buf[64];
    size_t n = end ? (size_t)(end - s) : strlen(s);
    if (n == 0 || n >= sizeof buf) return false; /* no number is that long; strtod needs a terminator */
    memcpy(buf, s, n);
    buf[n] = '\0';
    char *stop;
    double v = strtod(buf, &stop);
    if (*stop != '\0' || !isfinite(v)) return false;
    *out = v;
    return true;
}

bool cli_parse_vec3(const char *s, const char *end, double out[3]) {
    if (!end) end = s + strlen(s);
    for (int k = 0; k < 3; k++) {
        const char *comma = memchr(s, ',', (size_t)(end - s));
        if ((comma != NULL) != (k < 2)) return false;
        const char *stop = comma ? comma : end;
        if (!cli_parse_number(s, stop, &out[k])) return false;
        s = stop + 1;
    }
    return true;
}

bool cli_parse_jobs(const char *command, const char *value, unsigned *out) {
    char *end;
    errno = 0;
    long n = strtol(value, &end, 10);
    if (errno || end == value || *end || n < 1 || n > 64) {
        fprintf(stderr,
                "offc: --jobs takes a number of threads from 1 to 64, not '%s'\n"
                "Try 'offc %s --help' for more information.\n",
                value, command);
        return false;
    }
    *out = (unsigned)n;
    return true;
}

unsigned cli_default_jobs(void) {
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n < 1 ? 1 : n > 8 ? 8 : (unsigned)n;
}
