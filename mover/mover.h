/* mover.h - the Mover Tool as the offc command line program starts it: open the files, serve
 * the embedded page and the WebSocket API on the loopback addresses, and run until stopped.
 * docs/mover.md describes the tool, docs/mover-protocol.md its protocol. */
#ifndef MOVER_MOVER_H
#define MOVER_MOVER_H

#include <stdbool.h>
#include <stddef.h>

#include "npsoff/dis.h"

typedef struct mover_options {
    const char *const *files;
    size_t nfiles;
    int port;         /* 0: a free port */
    const char *bind; /* NULL: 127.0.0.1 and ::1 */
    /* --dis: the drive in a DIS exercise (docs/mover.md, "In a DIS exercise"); NULL: none */
    const npsoff_dis_def *dis;
    unsigned threads; /* the compiler's threads for a large file (0 or 1: one) */
    /* OFFC_MOVER_TIMES: a file the server writes, for a diagnosis, each request's receipt and
     * each state frame's write with the wall clock's time (docs/mover.md, "Input latency");
     * NULL: none */
    const char *times;
} mover_options;

/* What the tool tells its program (which prints it). */
typedef struct mover_hooks {
    /* The server listens: the page's URL with its token. */
    void (*ready)(void *user, const char *url);
    /* A warning or error line, without "offc:" or a newline. */
    void (*log)(void *user, bool error, const char *message);
    void *user;
} mover_hooks;

/* Runs until SIGINT or SIGTERM (or mover_stop).  Returns 0 after a clean stop, 1 when a file
 * could not be opened, 2 when the server could not start (the log says why). */
int mover_run(const mover_options *options, const mover_hooks *hooks);

/* Asks a running mover_run to stop (async-signal-safe). */
void mover_stop(void);

#endif
