/* sendq.c - a client's queue of messages to send, with at most one state frame waiting. */
#include "sendq.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

mover_msg *mover_msg_new(const void *data, size_t len, size_t pre, bool binary, bool frame) {
    if (len > SIZE_MAX - pre) return NULL;
    mover_msg *m = malloc(sizeof *m);
    unsigned char *buf = m ? malloc(pre + len ? pre + len : 1) : NULL;
    if (!buf) {
        free(m);
        return NULL;
    }
    if (len) memcpy(buf + pre, data, len);
    *m = (mover_msg){1, binary, frame, len, buf};
    return m;
}

mover_msg *mover_msg_adopt(unsigned char *buf, size_t len, bool binary, bool frame) {
    mover_msg *m = buf ? malloc(sizeof *m) : NULL;
    if (!m) {
        free(buf);
        return NULL;
    }
    *m = (mover_msg){1, binary, frame, len, buf};
    return m;
}

void mover_msg_unref(mover_msg *m) {
    if (m && --m->refs == 0) {
        free(m->buf);
        free(m);
    }
}

/* Unlinks node n (prev before it, or NULL when it is the head). */
static void unlink_node(mover_sendq *q, mover_qnode *prev, mover_qnode *n) {
    if (prev)
        prev->next = n->next;
    else
        q->head = n->next;
    if (q->tail == n) q->tail = prev;
    q->queued -= n->m->len;
    mover_msg_unref(n->m);
    free(n);
}

bool mover_sendq_push(mover_sendq *q, mover_msg *m) {
    mover_qnode *node = malloc(sizeof *node);
    if (!node) return false;
    if (m->frame)
        for (mover_qnode *prev = NULL, *n = q->head; n; prev = n, n = n->next)
            if (n->m->frame) {
                unlink_node(q, prev, n);
                q->superseded++;
                break; /* there is never more than one */
            }
    node->next = NULL;
    node->m = m;
    m->refs++;
    if (q->tail)
        q->tail->next = node;
    else
        q->head = node;
    q->tail = node;
    q->queued += m->len;
    return true;
}

mover_msg *mover_sendq_head(const mover_sendq *q) { return q->head ? q->head->m : NULL; }

void mover_sendq_pop(mover_sendq *q) {
    if (q->head) unlink_node(q, NULL, q->head);
}

void mover_sendq_clear(mover_sendq *q) {
    while (q->head)
        mover_sendq_pop(q);
    q->tail = NULL;
    q->queued = 0;
}
