/* npsoff.h - the shared vocabulary of every offc library: version, status codes, allocator. */
#ifndef NPSOFF_NPSOFF_H
#define NPSOFF_NPSOFF_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define NPSOFF_VERSION_MAJOR 0
#define NPSOFF_VERSION_MINOR 1
#define NPSOFF_VERSION_PATCH 0
#define NPSOFF_VERSION_STRING "0.1.0"

/* One status enum for the whole API.  The numeric values are stable: never reuse one. */
typedef enum npsoff_status {
    NPSOFF_OK = 0,
    NPSOFF_ERR_NOMEM = 1,     /* an allocation failed (or the allocator hook refused) */
    NPSOFF_ERR_IO = 2,        /* a file could not be opened, read or written */
    NPSOFF_ERR_INVALID = 3,   /* the input has errors: see the diagnostics */
    NPSOFF_ERR_ARGUMENT = 4,  /* the caller passed a bad argument */
    NPSOFF_ERR_LIMIT = 5,     /* the input exceeds a documented limit */
    NPSOFF_ERR_STALE = 6,     /* a null handle, or one whose object or force was destroyed */
    NPSOFF_ERR_NOT_FOUND = 7, /* no object or force has that name */
    NPSOFF_ERR_FROZEN = 8,    /* the object was frozen: its state became non-finite */
    NPSOFF_ERR_CONFLICT = 9   /* a name is taken by something defined otherwise (a global force) */
} npsoff_status;

/* A short English phrase for a status, never NULL. */
const char *npsoff_status_string(npsoff_status status);

/* Numbers as offc writes them.  buf holds 32 bytes; the length is returned.
 * npsoff_format_number: the shortest decimal text that strtod reads back as exactly v (at most
 * 17 significant digits), plain unless an exponent is shorter ("0.1", "3048", "1e-7",
 * "1.5e21"), with no '.' only when v is a whole number: how NPSOFF text, normalise and the
 * edits write numbers.  v must be finite.
 * npsoff_format_number_g: printf's %g with the fewest significant digits from 15 to 17 that
 * read back as v ("0.1", "1e+21", "0.30000000000000004"): how offc's JSON and CSV print them. */
size_t npsoff_format_number(double v, char buf[32]);
size_t npsoff_format_number_g(double v, char buf[32]);

/* Every allocation the libraries make goes through these three functions, so a test or an
 * embedding program can count, cap or fail them (SQLite's habit).  realloc(NULL, n) must act as
 * malloc(n); free(NULL) must be harmless.  A NULL hook restores the C library's functions. */
typedef struct npsoff_allocator {
    void *(*malloc_fn)(size_t size, void *user);
    void *(*realloc_fn)(void *ptr, size_t size, void *user);
    void (*free_fn)(void *ptr, void *user);
    void *user;
} npsoff_allocator;

void npsoff_set_allocator(const npsoff_allocator *allocator);

#ifdef __cplusplus
}
#endif
#endif
