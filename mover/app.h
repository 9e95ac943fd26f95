/* app.h - the Mover Tool's state and its message handler: a pure function from (state,
 * message) to (state, replies), with no sockets in it, so tests and the fuzzer call it
 * directly.  docs/mover-protocol.md is the contract it implements. */
#ifndef MOVER_APP_H
#define MOVER_APP_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "doc.h"

#define MOVER_PROTOCOL 2
/* The largest message the server reads; a longer one is refused with an error reply. */
#define MOVER_MAX_MESSAGE ((size_t)256 << 10)
/* The most bytes of one request's header lines the server keeps (libwebsockets'
 * max_http_header_data, 4 kB by default): a browser sends a host every cookie it holds for it,
 * up to 180 in Chromium, and each `offc mover` it has opened left one of 51 bytes with its
 * separator (9.2 kB in all); a request's other headers are under 2 kB. */
#define MOVER_MAX_HEADERS 16384
/* Edits in one message, arguments in one field, fields in one new block. */
#define MOVER_MAX_EDITS 64
#define MOVER_MAX_ARGS 16
#define MOVER_MAX_FIELDS 32

struct mover_drive;
struct mover_dis;
struct mover_msg;

/* A document's geometry frame as the app keeps it (mover_app_geometry): built once for each
 * revision of what the frame is made from (mover_doc.geometry_revision: an edit of the mass
 * keeps it, one of a vertex does not), and shared by every reply and HTTP response that sends
 * it. */
typedef struct mover_kept_frame {
    struct mover_msg *msg; /* its bytes after the app's frame_pre of headroom; NULL: none yet */
    uint64_t revision;     /* the document's geometry_revision it was built for */
} mover_kept_frame;

/* A client that asked for the drive's state frames (subscribe). */
typedef struct mover_subscription {
    uint64_t client;
    unsigned rate;      /* frames per second, 1 .. 60 */
    unsigned precision; /* 32 or 64: the objects' poses as float32 or float64 */
    bool all_detail;    /* every object's detail, not only `detail`'s */
    size_t detail[16];  /* the objects whose forces, controls and state the frames detail */
    size_t ndetail;
    int64_t next_ns;       /* no frame before this */
    uint64_t sent_changes; /* the drive's change count its last frame showed */
    uint64_t sent_revision;
    bool due; /* a frame at once (an input, a reset) */
} mover_subscription;

typedef struct mover_app {
    mover_doc **docs;
    size_t ndocs, docs_cap;
    uint64_t *geometry_sent; /* per document: the geometry_revision last broadcast */
    bool *geometry_valid;    /* ... and whether one was */
    /* Per document: its geometry frame, kept and shared (mover_app_geometry); each is built
     * with frame_pre bytes of headroom (the server's WebSocket library's; 0 elsewhere).
     * frames_built counts the builds (one per change of a document, not one per client). */
    mover_kept_frame *frames;
    size_t frame_pre;
    uint64_t frames_built;
    /* Every text frame the handler sends is counted here, for the benchmark. */
    uint64_t bytes_out;
    uint64_t frame_bytes; /* ... and every state frame */
    /* The test drive (drive.h): NULL until a document compiled. */
    struct mover_drive *drive;
    mover_subscription *subs;
    size_t nsubs, subs_cap;
    uint32_t frame_seq;
    bool drive_dirty; /* the drive's state message is to be sent again */
    /* The drive in a DIS exercise (drive_dis.h): NULL without --dis. */
    struct mover_dis *dis;
    /* The drive is being built elsewhere (offc mover's compile thread): only hellos are
     * handled until mover_app_set_drive, and their welcome has no drive message. */
    bool drive_pending;
} mover_app;

typedef enum mover_dest {
    MOVER_TO_SENDER = 0,
    MOVER_TO_ALL = 1,
    MOVER_TO_CLIENT = 2 /* the client `client` names */
} mover_dest;

typedef struct mover_reply {
    mover_dest to;
    uint64_t client; /* MOVER_TO_CLIENT */
    bool binary;
    bool droppable;      /* a state frame: a slow client may miss it (the next one supersedes it) */
    unsigned char *data; /* owned, or (shared) the bytes of that message */
    size_t len;
    struct mover_msg *shared; /* a kept geometry frame: one reference held, not copied */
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
/* The same without the drive (drive_pending set): mover_drive_new(docs, ndocs, default setup)
 * may then be built from the documents on another thread while this app answers hellos, which
 * only read them, and is handed over with mover_app_set_drive, which broadcasts its state. */
void mover_app_init_pending(mover_app *app, mover_doc **docs, size_t ndocs);
void mover_app_set_drive(mover_app *app, struct mover_drive *drive, mover_replies *out);
void mover_app_release(mover_app *app);
/* Document i's geometry frame as it stands: the one kept, or one built now and kept in its
 * place (the one it replaces lives on in the replies and responses that hold it).  Borrowed
 * (take a reference to keep it); NULL when the document has no compiled object or memory ran
 * out. */
struct mover_msg *mover_app_geometry(mover_app *app, size_t i);
/* The frame of document d (index i) with pre bytes of headroom, built without the app (the
 * server's compile thread, while the app answers hellos), for mover_app_keep_geometry; false
 * when d has no compiled object or memory ran out. */
bool mover_geometry_build(const mover_doc *d, size_t i, size_t pre, mover_kept_frame *out);
/* Keeps f (built with the app's frame_pre) as document i's frame, unless the app already keeps
 * one for the document as it stands: then f is dropped. */
void mover_app_keep_geometry(mover_app *app, size_t i, mover_kept_frame f);
/* Adds a document (a bundled example opened); false when memory runs out. */
bool mover_app_add_doc(mover_app *app, mover_doc *d);

/* One complete message from a client.  binary: a binary frame (refused: the page sends only
 * JSON text).  Malformed, unknown or oversized messages get an error reply and change nothing.
 * mover_handle is client 0 at time 0; the server says which client and when (monotonic ns). */
void mover_handle(mover_app *app, const unsigned char *msg, size_t len, bool binary, mover_replies *out);
void mover_handle_client(mover_app *app, uint64_t client, int64_t now_ns, const unsigned char *msg,
                         size_t len, bool binary, mover_replies *out);
/* A client went away: its subscription goes. */
void mover_client_gone(mover_app *app, uint64_t client);
/* The drive's clock: a playing drive takes the steps real time asks for at now_ns, and the
 * subscribers get the frames due.  Returns the time the server should call again. */
int64_t mover_tick_drive(mover_app *app, int64_t now_ns, mover_replies *out);
/* A message that was too long to be read whole (the server dropped its bytes). */
void mover_handle_oversize(mover_app *app, size_t len, mover_replies *out);
/* Every few seconds: files changed on disk by another program are announced to all. */
void mover_tick(mover_app *app, mover_replies *out);

#endif
