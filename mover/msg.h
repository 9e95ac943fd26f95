/* msg.h - what the message handler's files share (handler.c, drive_msgs.c): replies, the
 * request being handled, and the schema checks every message goes through before it touches
 * any state.  Internal to the Mover Tool. */
#ifndef MOVER_MSG_H
#define MOVER_MSG_H

#include <stdbool.h>
#include <stddef.h>

#include <jansson.h>

#include "app.h"

/* The request being handled. */
typedef struct msg_ctx {
    mover_app *app;
    mover_replies *out;
    json_t *id;
    uint64_t client;
    int64_t now_ns;
    char why[300];
} msg_ctx;

#if defined(__GNUC__)
#define MOVER_PRINTF(f, a) __attribute__((format(printf, f, a)))
#else
#define MOVER_PRINTF(f, a)
#endif

/* Replies: a binary frame (data owned from here; NULL counts as out of memory), JSON (released
 * here), an error to the sender, a reply to the sender (extra's keys added). */
void mover_reply_add(mover_replies *r, mover_dest to, uint64_t client, bool binary, bool droppable,
                     unsigned char *data, size_t len);
/* A reply of a shared message's bytes (after pre bytes of headroom): it takes a reference. */
void mover_reply_add_shared(mover_replies *r, mover_dest to, struct mover_msg *m, size_t pre);
void mover_send_json(mover_app *app, mover_replies *r, mover_dest to, json_t *j);
void mover_send_error(mover_app *app, mover_replies *r, json_t *id, const char *code, const char *fmt, ...)
    MOVER_PRINTF(5, 6);
void mover_send_ok(mover_app *app, mover_replies *r, json_t *id, json_t *extra);
/* A document's state, source (with `source`), geometry and textures (when changed, or `force`). */
void mover_send_doc(mover_app *app, mover_replies *r, mover_dest to, size_t i, bool source, bool force);

/* Schema checks: false after m->why says what is wrong (the caller replies bad-message). */
bool mover_bad(msg_ctx *m, const char *fmt, ...) MOVER_PRINTF(2, 3);
bool mover_only_keys(msg_ctx *m, json_t *o, const char *what, const char *const *keys);
bool mover_short_string(msg_ctx *m, json_t *v, const char *what, size_t max, const char **out);
bool mover_doc_index(msg_ctx *m, json_t *o, size_t *out);
/* n finite numbers from a JSON array (key absent: false and *present false, no error). */
bool mover_numbers(msg_ctx *m, json_t *o, const char *key, double *out, size_t n, bool *present);

/* The drive's messages (drive_msgs.c): true when `type` is one of them (handled, or refused
 * with m->why set and false returned through *ok). */
bool mover_drive_dispatch(msg_ctx *m, json_t *o, const char *type, bool *ok);
/* After a document changed (edit, undo, redo, reload): the drive hears of it. */
void mover_drive_heard(msg_ctx *m, size_t doc);
/* The drive's state message, to all. */
void mover_send_drive(mover_app *app, mover_replies *r);

#endif
