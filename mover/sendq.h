/* sendq.h - what the server has still to send to one WebSocket client: whole messages, in the
 * order they were made, each shared by the clients it goes to (a broadcast is made once).  At
 * most one state frame waits: a newer frame takes the place of one still waiting, at the end of
 * the queue (after every message made before it), so a client that reads slowly gets the
 * newest state next, not a backlog of old ones (docs/mover-protocol.md, "The state frame"). */
#ifndef MOVER_SENDQ_H
#define MOVER_SENDQ_H

#include <stdbool.h>
#include <stddef.h>

typedef struct mover_msg {
    int refs;
    bool binary;
    bool frame; /* a state frame: a newer one supersedes it while it waits */
    size_t len;
    unsigned char *buf; /* `pre` bytes of headroom (the WebSocket library's), then the bytes */
} mover_msg;

typedef struct mover_qnode {
    struct mover_qnode *next;
    mover_msg *m;
} mover_qnode;

typedef struct mover_sendq {
    mover_qnode *head, *tail;
    size_t queued;     /* bytes waiting */
    size_t superseded; /* state frames that a newer one replaced before they were sent */
} mover_sendq;

/* A message of len bytes copied from data after pre bytes of headroom, one reference held by
 * the caller; NULL when memory runs out. */
mover_msg *mover_msg_new(const void *data, size_t len, size_t pre, bool binary, bool frame);
/* The same over buf, which already holds the headroom and then the len bytes: owned by the
 * message from here (freed here when memory runs out). */
mover_msg *mover_msg_adopt(unsigned char *buf, size_t len, bool binary, bool frame);
void mover_msg_unref(mover_msg *m);

/* Queues m (taking a reference of its own); a state frame replaces the one waiting.  False
 * when memory runs out (nothing queued). */
bool mover_sendq_push(mover_sendq *q, mover_msg *m);
/* The next message to send (NULL: none), and done with it. */
mover_msg *mover_sendq_head(const mover_sendq *q);
void mover_sendq_pop(mover_sendq *q);
void mover_sendq_clear(mover_sendq *q);

#endif
