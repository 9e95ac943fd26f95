/* options.h - command-line option parsing shared by the offc commands. */
#ifndef OFFC_OPTIONS_H
#define OFFC_OPTIONS_H

/* The value of option `name` at argv[*i]: "--name=VALUE", or "--name VALUE" (advancing *i;
 * also "-o VALUE").  NULL when argv[*i] is another option.  A missing value is the empty
 * string that ends "--name", which the caller's validation then rejects with a message. */
char *offc_option_value(int argc, char **argv, int *i, const char *name);

#endif
