/* app.h - the Mover Tool's state and its message handler: a pure function from (state,
 * message) to (state, replies), with no sockets in it, so tests and the fuzzer call it
 * directly.  docs/mover-protocol.md is the contract it implements. */
#ifndef MOVER_APP_H
#define MOVER_APP_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "doc.h"

#define MOVER_PROTOCOL 1
/* The largest message the server reads; a longer one is refused with an error reply. */
#define MOVER_MAX_MESSAGE ((size_t)256 << 10)
/* Edits in one message, arguments in one field, fields in one new block. */
#define MOVER_MAX_EDITS 64
#define MOVER_MAX_ARGS 16
#define MOVER_MAX_FIELDS 32

typedef struct mover_app {
    mover_doc **docs;
    size_t ndocs;
    uint32_t *geometry_sent; /* per document: the geometry signature last broadcast */
    bool *geometry_valid;    /* ... and whether one was */
    /* Every text frame the handler sends is counted here, for the benchmark. */
    uint64_t bytes_out;
} mover_app;

typedef enum mover_dest { MOVER_TO_SENDER = 0, MOVER_TO_ALL = 1 } mover_dest;

typedef struct mover_reply {
    mover_dest to;
    bool binary;
    unsigned char *data; /* owned */
    size_t len;
} mover_reply;

typedef struct mover_replies {
    mover_reply *items;
    size_t n, cap;
    bool nomem;
} mover_replies;

void mover_replies_clear(mover_replies *r); /* frees every reply, keeps the array */
void mover_replies_free(mover_replies *r);

/* The app over already opened documents (it owns them from here). */
void mover_app_init(mover_app *app, mover_doc **docs, size_t ndocs);
void mover_app_release(mover_app *app);

/* One complete message from a client.  binary: a binary frame (refused: the page sends only
 * JSON text).  Malformed, unknown or oversized messages get an error reply and change nothing. */
void mover_handle(mover_app *app, const unsigned char *msg, size_t len, bool binary, mover_replies *out);
/* A message that was too long to be read whole (the server dropped its bytes). */
void mover_handle_oversize(mover_app *app, size_t len, mover_replies *out);
/* Every few seconds: files changed on disk by another program are announced to all. */
void mover_tick(mover_app *app, mover_replies *out);

#endif
