/* options.h - command-line option parsing shared by the offc commands. */
#ifndef OFFC_OPTIONS_H
#define OFFC_OPTIONS_H

#include <stdbool.h>
#include <stddef.h>

/* The value of option `name` at argv[*i]: "--name=VALUE", or "--name VALUE" (advancing *i;
 * also "-o VALUE").  NULL when argv[*i] is another option.  A missing value is the empty
 * string that ends "--name", which the caller's validation then rejects with a message. */
char *cli_option_value(int argc, char **argv, int *i, const char *name);

/* The index of `value` among the n `choices`, or -1 after telling stderr it is an unknown
 * `what` (with a did-you-mean) and to try 'offc COMMAND --help'. */
int cli_option_choose(const char *command, const char *what, const char *value, const char *const *choices,
                      size_t n);

/* [s, end) is exactly one finite number (end NULL: s to its terminator). */
bool cli_parse_number(const char *s, const char *end, double *out);

/* [s, end) is "x,y,z": three finite numbers (end NULL: s to its terminator). */
bool cli_parse_vec3(const char *s, const char *end, double out[3]);

/* -j N, -jN or --jobs=N for `command`: 1 to 64 threads; false after telling stderr why. */
bool cli_parse_jobs(const char *command, const char *value, unsigned *out);

/* The processors online, at most 8: the default number of compiler threads. */
unsigned cli_default_jobs(void);

#endif
