/* output.h - where an output named on the command line (-o, --in-place, --out-dir) goes and
 * how it is written, so that nothing but what the user named ever changes (docs/offc.1, INPUT
 * AND OUTPUT):
 *
 *   '-', /dev/stdout, /dev/stderr,    written to that open descriptor as it stands (a
 *   /dev/fd/N, /proc/self/fd/N        redirected file is appended to where the shell left it)
 *   a symbolic link                   followed, a chain too, a dangling one to the name it
 *                                     holds: the target is written, never the link
 *   a regular file, or nothing        replaced or made atomically (atomic.h)
 *   a FIFO, a character or block      opened and written directly, in place: never replaced
 *   device
 *   a socket                          connected to (a Unix stream socket) and written
 *   a directory                       refused */
#ifndef OFFC_OUTPUT_H
#define OFFC_OUTPUT_H

#include <stdbool.h>
#include <stddef.h>

#include "atomic.h"
#include "input.h"

typedef struct cli_output_error {
    int err;              /* an errno value */
    cli_atomic_step step; /* the step of an atomic replacement that failed, else NONE */
    const char *reason;   /* the reason in words, instead of strerror(err), or NULL */
    bool existed;         /* the target was there before */
    bool unchanged;       /* an atomic write failed: the target is as it was (or still absent)
                             and no temporary is left */
} cli_output_error;

/* Writes data[0..len) to path by its kind, as above.  binary: the bytes are an .offb, refused
 * on a terminal.  Returns 0, or -1 with *e saying why. */
int cli_output_write(const char *path, const void *data, size_t len, bool binary, cli_output_error *e);

/* "offc: cannot write 'out.offb' (write): No space left on device; it is unchanged" */
void cli_output_report(const char *path, const cli_output_error *e);

/* The identity of the regular file path would write: the file a link chain ends at, the file
 * an fd name has open; invalid when there is none (a new name, a FIFO, a device). */
cli_file_id cli_output_id(const char *path);

#endif
