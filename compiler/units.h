/* units.h - unit words to SI factors, through UDUNITS-2 for anything past the SI defaults.
 * Every unit an NPSOFF file declares is one of five base quantities (lang_base); a number's
 * conversion is the product of the base factors raised to the powers of its dimension
 * (lang/convert.h, which converts with the factors this resolves). */
#ifndef OFFC_UNITS_H
#define OFFC_UNITS_H

#include <stdbool.h>

#include "lang.h"

typedef enum units_status {
    UNITS_OK = 0,
    UNITS_UNKNOWN,     /* no such unit */
    UNITS_WRONG_KIND,  /* a unit, but of another dimension (see units_result.actual) */
    UNITS_MALFORMED,   /* not a unit word by our lexical rule */
    UNITS_NO_DATABASE, /* the UDUNITS-2 database could not be loaded (see .detail) */
    UNITS_NOMEM
} units_status;

typedef struct units_result {
    double to_si;       /* multiply a value in this unit by to_si to get SI */
    char actual[64];    /* UNITS_WRONG_KIND: what the unit measures ("mass", "time"...) */
    char canonical[64]; /* how offc writes the unit back (e.g. "feet" stays "feet") */
    char detail[256];   /* UNITS_NO_DATABASE: the path tried and the reason */
    bool used_database; /* false when the word was one of the built-in SI spellings */
} units_result;

/* Resolves one unit word for base quantity `base`.  The paper's spellings (meters, newtons,
 * kilos = kilograms), SI symbols and degrees/radians are known without the database; anything
 * else loads UDUNITS-2 once per process (thread-safe) and asks it. */
units_status units_resolve(const char *word, lang_base base, units_result *out);

/* A common unit word of base quantity `base` within a typo's reach of `word` ("furlongz" ->
 * "furlongs"), or NULL.  For "did you mean" hints. */
const char *units_suggest(const char *word, lang_base base);
/* The words units_suggest chooses from; every one resolves for its base. */
const char *const *units_common_words(lang_base base, size_t *n);

/* How many times this process has tried to read the UDUNITS-2 database (for tests: linting
 * a file in the built-in SI spellings must never read it). */
unsigned long units_database_loads(void);

/* Releases the UDUNITS-2 system if it was loaded (for leak checkers; optional).  A later
 * units_resolve that needs the database reads it again. */
void units_shutdown(void);

#endif
