/* server.c - the Mover Tool's server: one libwebsockets event loop on the loopback addresses
 * that serves the embedded page and one WebSocket protocol, and refuses (403) every request
 * without the launch's token, with a foreign Host (DNS rebinding) or a foreign Origin.  The
 * messages themselves go to the pure handler (handler.c); this file only moves bytes.  The
 * files are read before the address is printed and compiled after it, on a thread of their
 * own, while the page loads: messages that come before the compile is done wait for it. */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L
#endif
#ifndef _DEFAULT_SOURCE
#define _DEFAULT_SOURCE /* getrandom */
#endif

#include <errno.h>
#include <inttypes.h>
#include <pthread.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <time.h>

#include <jansson.h>
#include <libwebsockets.h>

#include "app.h"
#include "assets.h"
#include "drive_dis.h"
#include "drive.h"
#include "geometry.h"
#include "mover.h"
#include "sendq.h"

#ifndef MOVER_BOOT_SCRIPT_CSP
/* The CSP source of the page's inline script, its hash (mover/tools/inline.mjs; the Makefile). */
#error "the build defines MOVER_BOOT_SCRIPT_CSP"
#endif

#define PROTOCOL_NAME "offc-mover-1"
/* A client whose unsent messages pass this is too slow (or not reading): it is dropped. */
#define MAX_QUEUED ((size_t)1 << 30)
#define HTTP_CHUNK 65536

typedef struct client {
    struct lws *wsi;
    bool websocket;
    /* HTTP: the asset being sent. */
    const mover_asset *asset;
    size_t sent;
    /* HTTP: a geometry frame being sent (GET /geometry/N: the app's kept frame, shared), or
     * waited for (the compile). */
    mover_msg *body;
    size_t want_doc;
    struct client *next_wait;
    /* WebSocket: the message being received, and what waits to be sent. */
    unsigned char *rx;
    size_t rx_len, rx_cap;
    bool rx_oversize;
    size_t rx_seen;
    mover_sendq out; /* at most one state frame waits in it: the newest (sendq.h) */
    uint64_t id;     /* the handler's name for it (subscriptions) */
    struct client *next_ws;
    /* Whole messages that came before the documents were compiled, in order. */
    struct early *early_head, *early_tail;
    size_t early_bytes;
} client;

typedef struct early {
    struct early *next;
    bool binary, oversize;
    size_t len, seen;
    unsigned char *data;
} early;

/* Messages a client may send before the compile is done (the page sends one: hello). */
#define MAX_EARLY_BYTES ((size_t)4 << 20)

typedef struct server {
    mover_app app;
    const mover_hooks *hooks;
    struct lws_context *ctx;
    char token[33];
    char cookie_name[48];
    int port;
    char hosts[4][80]; /* Host values accepted: "127.0.0.1:P", "localhost:P", "[::1]:P", the bind */
    size_t nhosts;
    client *clients; /* the WebSocket clients */
    uint64_t next_client;
    lws_sorted_usec_list_t tick;
    lws_sorted_usec_list_t drive_tick;
    FILE *times; /* OFFC_MOVER_TIMES (times_request, times_frame); NULL: none */
    /* The compile: docs read before the address was printed, compiled by the thread
     * `compiler`, which then builds the drive from them.  The handler's state exists once
     * `ready` (the loop's own flag) is set; until `drive_ready` only hellos are handled. */
    mover_doc **docs;
    size_t ndocs;
    pthread_t compiler;
    bool compiling;
    int compiled, drove; /* set by the compiler thread (atomics) */
    struct mover_drive *built;
    struct mover_dis *dis; /* --dis: opened before the address, the app's once compiled */
    bool ready, drive_ready;
    /* The geometry frames: built by the compiler thread after the compile (`framed`), while the
     * loop answers the hellos, and then kept by the app (keep_frames), which sends the one it
     * keeps for a document to the sockets and GET /geometry/N alike, and builds it again only
     * when the document changes (mover_app_geometry). */
    mover_kept_frame *frames;
    size_t nframes;
    int framed;               /* set by the compiler thread (atomics) */
    client *geometry_waiting; /* requests that came before the frames were built */
} server;

static volatile sig_atomic_t stop_requested;
static struct lws_context *volatile running_ctx;

void mover_stop(void) {
    stop_requested = 1;
    if (running_ctx) lws_cancel_service(running_ctx);
}

static void on_signal(int sig) {
    (void)sig;
    mover_stop();
}

static void logf_(server *s, bool error, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
static void logf_(server *s, bool error, const char *fmt, ...) {
    char buf[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    if (s->hooks && s->hooks->log) s->hooks->log(s->hooks->user, error, buf);
}

/* ---- the security checks ---- */

/* Compares in time independent of where the strings differ. */
static bool same_secret(const char *a, const char *b) {
    size_t na = strlen(a), nb = strlen(b);
    unsigned char d = (unsigned char)(na != nb);
    for (size_t i = 0; i < na && i < nb; i++)
        d |= (unsigned char)(a[i] ^ b[i]);
    return d == 0;
}

static bool header(struct lws *wsi, enum lws_token_indexes t, char *buf, int n) {
    int len = lws_hdr_total_length(wsi, t);
    if (len <= 0 || len >= n) return false;
    return lws_hdr_copy(wsi, buf, n, t) == len;
}

static bool host_ok(const server *s, const char *host) {
    for (size_t i = 0; i < s->nhosts; i++)
        if (strcmp(host, s->hosts[i]) == 0) return true;
    return false;
}

static bool request_host_ok(const server *s, struct lws *wsi) {
    char host[128];
    return header(wsi, WSI_TOKEN_HOST, host, sizeof host) && host_ok(s, host);
}

/* The Origin of a WebSocket upgrade must be our own page's: "http://" + an accepted Host. */
static bool origin_ok(const server *s, struct lws *wsi) {
    char origin[160];
    if (!header(wsi, WSI_TOKEN_ORIGIN, origin, sizeof origin)) return false;
    if (strncmp(origin, "http://", 7) != 0) return false;
    return host_ok(s, origin + 7);
}

/* Whether the Cookie header c (its text, written on) holds our cookie with our token. */
static bool cookie_in(const server *s, char *c) {
    size_t nlen = strlen(s->cookie_name);
    for (char *p = c; *p;) {
        while (*p == ' ' || *p == ';')
            p++;
        char *end = strchr(p, ';');
        if (end) *end = '\0';
        if (strncmp(p, s->cookie_name, nlen) == 0 && p[nlen] == '=' && same_secret(p + nlen + 1, s->token))
            return true;
        if (!end) break;
        p = end + 1;
    }
    return false;
}

/* The request's cookies carry ours.  Each `offc mover` names its cookie after its port and
 * cookies are not kept apart by port, so a browser sends every session's it has seen to this
 * host: the whole header is read (as long as libwebsockets' MOVER_MAX_HEADERS allows), not a
 * fixed part of it, so that the 41st session of a long-lived browser is not refused. */
static bool cookie_ok(const server *s, struct lws *wsi) {
    int len = lws_hdr_total_length(wsi, WSI_TOKEN_HTTP_COOKIE);
    if (len <= 0 || len > MOVER_MAX_HEADERS) return false;
    char *c = malloc((size_t)len + 1);
    if (!c) return false;
    bool ok = header(wsi, WSI_TOKEN_HTTP_COOKIE, c, len + 1) && cookie_in(s, c);
    free(c);
    return ok;
}

static int forbid(struct lws *wsi, const char *why) {
    (void)why;
    if (lws_return_http_status(wsi, HTTP_STATUS_FORBIDDEN, "403 Forbidden")) return -1;
    return lws_http_transaction_completed(wsi) ? -1 : 0;
}

/* ---- HTTP ---- */

static int add_header(struct lws *wsi, const char *name, const char *value, unsigned char **p,
                      unsigned char *end) {
    return lws_add_http_header_by_name(wsi, (const unsigned char *)name, (const unsigned char *)value,
                                       (int)strlen(value), p, end);
}

static int common_headers(const server *s, struct lws *wsi, unsigned char **p, unsigned char *end) {
    char csp[500];
    /* Scripts: the embedded bundle and the one inline script of the page (boot.js), by its hash. */
    snprintf(csp, sizeof csp,
             "default-src 'self'; script-src 'self' " MOVER_BOOT_SCRIPT_CSP
             "; connect-src 'self' ws://localhost:%d ws://127.0.0.1:%d; "
             "img-src 'self' blob: data:; font-src data:; style-src 'self' 'unsafe-inline'; frame-ancestors "
             "'none'; "
             "base-uri 'none'; form-action 'none'",
             s->port, s->port);
    return add_header(wsi, "cache-control:", "no-store", p, end) ||
           add_header(wsi, "x-content-type-options:", "nosniff", p, end) ||
           add_header(wsi, "referrer-policy:", "no-referrer", p, end) ||
           add_header(wsi, "x-frame-options:", "DENY", p, end) ||
           add_header(wsi, "content-security-policy:", csp, p, end);
}

/* The first request carries the token in its URL: it is answered with the cookie and a
 * redirect to the same page without it, so the token leaves the address bar. */
static int redirect_with_cookie(server *s, struct lws *wsi) {
    unsigned char buf[LWS_PRE + 2048], *start = buf + LWS_PRE, *p = start, *end = buf + sizeof buf - 1;
    char cookie[200];
    snprintf(cookie, sizeof cookie, "%s=%s; HttpOnly; SameSite=Strict; Path=/", s->cookie_name, s->token);
    if (lws_add_http_header_status(wsi, HTTP_STATUS_SEE_OTHER, &p, end) ||
        add_header(wsi, "location:", "/", &p, end) || add_header(wsi, "set-cookie:", cookie, &p, end) ||
        common_headers(s, wsi, &p, end) || lws_add_http_header_content_length(wsi, 0, &p, end) ||
        lws_finalize_write_http_header(wsi, start, &p, end))
        return -1;
    return lws_http_transaction_completed(wsi) ? -1 : 0;
}

/* The compiler thread's frames, handed to the app (in the loop, once they are built): a frame
 * the app has built meanwhile (a hello that wanted it) stays, the thread's is dropped. */
static void keep_frames(server *s) {
    for (size_t i = 0; i < s->nframes; i++)
        mover_app_keep_geometry(&s->app, i, s->frames[i]);
    free(s->frames);
    s->frames = NULL;
    s->nframes = 0;
}

/* Starts the response to GET /geometry/N (once the frames are built): the frame of document N
 * as it stands, or 404 when there is no such document or it has no compiled object. */
static int geometry_respond(server *s, client *c, struct lws *wsi) {
    size_t i = c->want_doc;
    const mover_doc *d = i < s->app.ndocs ? s->app.docs[i] : NULL;
    if (!d || !mover_doc_ir(d)) {
        if (lws_return_http_status(wsi, HTTP_STATUS_NOT_FOUND, "404 Not Found")) return -1;
        return lws_http_transaction_completed(wsi) ? -1 : 0;
    }
    keep_frames(s);
    mover_msg *b = mover_app_geometry(&s->app, i);
    if (!b) return -1;
    unsigned char buf[LWS_PRE + 2048], *start = buf + LWS_PRE, *p = start, *end = buf + sizeof buf - 1;
    if (lws_add_http_common_headers(wsi, HTTP_STATUS_OK, "application/octet-stream", (lws_filepos_t)b->len,
                                    &p, end) ||
        common_headers(s, wsi, &p, end) || lws_finalize_write_http_header(wsi, start, &p, end))
        return -1;
    b->refs++;
    c->body = b;
    c->sent = 0;
    lws_callback_on_writable(wsi);
    return 0;
}

/* GET /geometry/N: N a document's index in decimal, nothing else. */
static int geometry_request(server *s, client *c, struct lws *wsi, const char *arg) {
    size_t n = 0, k = 0;
    for (; arg[k] >= '0' && arg[k] <= '9' && k < 9; k++)
        n = n * 10 + (size_t)(arg[k] - '0');
    if (k == 0 || arg[k] != '\0' || (k > 1 && arg[0] == '0')) {
        if (lws_return_http_status(wsi, HTTP_STATUS_NOT_FOUND, "404 Not Found")) return -1;
        return lws_http_transaction_completed(wsi) ? -1 : 0;
    }
    c->want_doc = n;
    if (__atomic_load_n(&s->framed, __ATOMIC_ACQUIRE) && s->ready) return geometry_respond(s, c, wsi);
    /* Before the compile's frames: answered when they are (take_compiled). */
    c->wsi = wsi;
    c->next_wait = s->geometry_waiting;
    s->geometry_waiting = c;
    lws_set_timeout(wsi, NO_PENDING_TIMEOUT, 0); /* however long the compile takes */
    return 0;
}

static void geometry_forget(server *s, client *c) {
    for (client **pp = &s->geometry_waiting; *pp; pp = &(*pp)->next_wait)
        if (*pp == c) {
            *pp = c->next_wait;
            break;
        }
    mover_msg_unref(c->body);
    c->body = NULL;
}

static int serve_http(server *s, client *c, struct lws *wsi, const char *uri) {
    if (!request_host_ok(s, wsi)) return forbid(wsi, "host");
    char arg[96];
    /* The value follows "token=" in arg; lws returns where. */
    const char *tok = lws_get_urlarg_by_name(wsi, "token=", arg, sizeof arg);
    bool authorised = cookie_ok(s, wsi);
    if (tok && same_secret(tok, s->token)) return redirect_with_cookie(s, wsi);
    if (!authorised) return forbid(wsi, "token");
    if (strncmp(uri, "/geometry/", 10) == 0) return geometry_request(s, c, wsi, uri + 10);
    const mover_asset *a = mover_asset_find(uri);
    if (!a) {
        if (lws_return_http_status(wsi, HTTP_STATUS_NOT_FOUND, "404 Not Found")) return -1;
        return lws_http_transaction_completed(wsi) ? -1 : 0;
    }
    unsigned char buf[LWS_PRE + 2048], *start = buf + LWS_PRE, *p = start, *end = buf + sizeof buf - 1;
    if (lws_add_http_common_headers(wsi, HTTP_STATUS_OK, a->type, (lws_filepos_t)a->len, &p, end) ||
        add_header(wsi, "content-encoding:", "gzip", &p, end) || common_headers(s, wsi, &p, end) ||
        lws_finalize_write_http_header(wsi, start, &p, end))
        return -1;
    c->asset = a;
    c->sent = 0;
    lws_callback_on_writable(wsi);
    return 0;
}

/* A geometry frame goes in pieces of this size, each offered to the socket whole (the
 * protocol's tx_packet_size), not in the 4 kB pieces libwebsockets would cut it into. */
#define BODY_CHUNK ((size_t)1 << 20)
static int body_writeable(client *c, struct lws *wsi) {
    static unsigned char buf[LWS_PRE + BODY_CHUNK];
    mover_msg *b = c->body;
    size_t left = b->len - c->sent, n = left < BODY_CHUNK ? left : BODY_CHUNK;
    memcpy(buf + LWS_PRE, b->buf + LWS_PRE + c->sent, n);
    bool last = n == left;
    if (lws_write(wsi, buf + LWS_PRE, n, last ? LWS_WRITE_HTTP_FINAL : LWS_WRITE_HTTP) != (int)n) return -1;
    c->sent += n;
    if (last) {
        mover_msg_unref(b);
        c->body = NULL;
        return lws_http_transaction_completed(wsi) ? -1 : 0;
    }
    lws_callback_on_writable(wsi);
    return 0;
}

static int http_writeable(client *c, struct lws *wsi) {
    if (c->body) return body_writeable(c, wsi);
    if (!c->asset) return 0;
    static unsigned char buf[LWS_PRE + HTTP_CHUNK];
    size_t left = c->asset->len - c->sent, n = left < HTTP_CHUNK ? left : HTTP_CHUNK;
    memcpy(buf + LWS_PRE, c->asset->data + c->sent, n);
    bool last = n == left;
    if (lws_write(wsi, buf + LWS_PRE, n, last ? LWS_WRITE_HTTP_FINAL : LWS_WRITE_HTTP) != (int)n) return -1;
    c->sent += n;
    if (last) {
        c->asset = NULL;
        return lws_http_transaction_completed(wsi) ? -1 : 0;
    }
    lws_callback_on_writable(wsi);
    return 0;
}

/* ---- WebSocket ---- */

static void queue(client *c, mover_msg *m) {
    if (mover_sendq_push(&c->out, m)) lws_callback_on_writable(c->wsi);
}

/* ---- the times of requests and frames, for a diagnosis (OFFC_MOVER_TIMES) ---- */

/* The wall clock (CLOCK_REALTIME) in milliseconds: the page's performance.timeOrigin +
 * performance.now() is on it too, so a benchmark can set the two side by side. */
static double wall_ms(void) {
    struct timespec t;
    clock_gettime(CLOCK_REALTIME, &t);
    return (double)t.tv_sec * 1e3 + (double)t.tv_nsec / 1e6;
}

/* "request MS TYPE ID" as a whole message is read, before it is handled (a message that is
 * not a JSON object with a string type and an integer id is written as "? -1"). */
static void times_request(server *s, const unsigned char *data, size_t len, bool binary) {
    double t = wall_ms();
    json_t *j = binary ? NULL : json_loadb((const char *)data, len, 0, NULL);
    const char *type = json_string_value(json_object_get(j, "type"));
    json_t *id = json_object_get(j, "id");
    fprintf(s->times, "request %.3f %s %" JSON_INTEGER_FORMAT "\n", t,
            type && !strpbrk(type, " \n") ? type : "?", json_is_integer(id) ? json_integer_value(id) : -1);
    json_decref(j);
}

/* "frame MS INPUT" once a state frame has been handed to the socket: INPUT is the id of the last
 * input request it shows (its header's u32 14 and 15, docs/mover-protocol.md). */
static void times_frame(server *s, const mover_msg *m) {
    uint32_t magic, lo, hi;
    if (!m->binary || m->len < 64) return;
    memcpy(&magic, m->buf + LWS_PRE, 4);
    if (magic != 0x5453464Fu) return;
    memcpy(&lo, m->buf + LWS_PRE + 56, 4);
    memcpy(&hi, m->buf + LWS_PRE + 60, 4);
    fprintf(s->times, "frame %.3f %" PRIu64 "\n", wall_ms(), (uint64_t)hi << 32 | lo);
}

static int64_t now_ns(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * 1000000000LL + t.tv_nsec;
}

/* Hands the handler's replies to their clients. */
static void deliver(server *s, client *sender, mover_replies *r) {
    for (size_t i = 0; i < r->n; i++) {
        mover_reply *rep = &r->items[i];
        client *target = NULL;
        if (rep->to == MOVER_TO_CLIENT) {
            for (client *c = s->clients; c && !target; c = c->next_ws)
                if (c->id == rep->client) target = c;
            if (!target) continue;
        }
        /* A kept geometry frame goes as it is (the app builds it with LWS_PRE of headroom). */
        mover_msg *m = rep->shared ? rep->shared
                                   : mover_msg_new(rep->data, rep->len, LWS_PRE, rep->binary, rep->droppable);
        if (m && rep->shared) m->refs++;
        if (!m) {
            r->nomem = true;
            continue;
        }
        if (rep->to == MOVER_TO_SENDER) {
            if (sender) queue(sender, m);
        } else if (rep->to == MOVER_TO_CLIENT) {
            queue(target, m);
        } else {
            for (client *c = s->clients; c; c = c->next_ws)
                queue(c, m);
        }
        mover_msg_unref(m);
    }
    if (r->nomem) logf_(s, true, "out of memory building a reply");
    mover_replies_clear(r);
}

static void remove_client(server *s, client *c) {
    for (client **pp = &s->clients; *pp; pp = &(*pp)->next_ws)
        if (*pp == c) {
            *pp = c->next_ws;
            break;
        }
    mover_sendq_clear(&c->out);
    free(c->rx);
    c->rx = NULL;
    while (c->early_head) {
        early *e = c->early_head;
        c->early_head = e->next;
        free(e->data);
        free(e);
    }
    c->early_tail = NULL;
    if (s->ready) mover_client_gone(&s->app, c->id);
}

static void on_drive_tick(lws_sorted_usec_list_t *sul);

/* The drive's clock: now, and again when the handler says. */
static void drive_tick(server *s) {
    mover_replies r = {0};
    int64_t now = now_ns();
    int64_t next = s->drive_ready ? mover_tick_drive(&s->app, now, &r) : now + 100000000;
    deliver(s, NULL, &r);
    mover_replies_free(&r);
    lws_usec_t us = (lws_usec_t)((next - now) / 1000);
    if (us < 1000) us = 1000;
    lws_sul_schedule(s->ctx, 0, &s->drive_tick, on_drive_tick, us);
}

static void on_drive_tick(lws_sorted_usec_list_t *sul) {
    drive_tick(lws_container_of(sul, server, drive_tick));
}

/* A whole message that is a hello (the one request handled before the drive is built). */
static bool is_hello(const unsigned char *data, size_t len, bool oversize) {
    if (oversize || !data) return false;
    json_t *j = json_loadb((const char *)data, len, JSON_REJECT_DUPLICATES, NULL);
    const char *type = json_string_value(json_object_get(j, "type"));
    bool hello = type && strcmp(type, "hello") == 0;
    json_decref(j);
    return hello;
}

static int ws_receive(server *s, client *c, struct lws *wsi, const void *in, size_t len) {
    if (!c->rx_oversize) {
        if (c->rx_len + len > MOVER_MAX_MESSAGE) {
            c->rx_oversize = true; /* the rest is read and dropped; the reply says why */
        } else {
            if (c->rx_len + len > c->rx_cap) {
                size_t cap = c->rx_cap ? c->rx_cap : 4096;
                while (cap < c->rx_len + len)
                    cap *= 2;
                unsigned char *p = realloc(c->rx, cap);
                if (!p) return -1;
                c->rx = p;
                c->rx_cap = cap;
            }
            memcpy(c->rx + c->rx_len, in, len);
            c->rx_len += len;
        }
    }
    c->rx_seen += len;
    if (!lws_is_final_fragment(wsi) || lws_remaining_packet_payload(wsi) > 0) return 0;
    if (!s->drive_ready && !(s->ready && !c->early_head && is_hello(c->rx, c->rx_len, c->rx_oversize))) {
        /* Kept, in order, until the documents are compiled and the drive built (take_compiled). */
        early *e = calloc(1, sizeof *e);
        if (!e || c->early_bytes + c->rx_len > MAX_EARLY_BYTES) {
            free(e);
            return -1;
        }
        *e = (early){NULL, lws_frame_is_binary(wsi) != 0, c->rx_oversize, c->rx_len, c->rx_seen, c->rx};
        c->rx = NULL;
        c->rx_cap = 0;
        c->early_bytes += e->len;
        if (c->early_tail)
            c->early_tail->next = e;
        else
            c->early_head = e;
        c->early_tail = e;
        c->rx_len = 0;
        c->rx_seen = 0;
        c->rx_oversize = false;
        return 0;
    }
    mover_replies r = {0};
    if (c->rx_oversize)
        mover_handle_oversize(&s->app, c->rx_seen, &r);
    else {
        if (s->times) times_request(s, c->rx, c->rx_len, lws_frame_is_binary(wsi) != 0);
        mover_handle_client(&s->app, c->id, now_ns(), c->rx, c->rx_len, lws_frame_is_binary(wsi), &r);
    }
    c->rx_len = 0;
    c->rx_seen = 0;
    c->rx_oversize = false;
    deliver(s, c, &r);
    mover_replies_free(&r);
    /* An input, a play or a subscription may want a frame or a step now, not at the next tick. */
    drive_tick(s);
    return 0;
}

/* One whole message a callback: what the socket does not take at once, libwebsockets keeps and
 * sends before it calls again. */
static int ws_writeable(server *s, client *c, struct lws *wsi) {
    mover_msg *m = mover_sendq_head(&c->out);
    if (!m) return 0;
    if (lws_write(wsi, m->buf + LWS_PRE, m->len, m->binary ? LWS_WRITE_BINARY : LWS_WRITE_TEXT) < (int)m->len)
        return -1;
    if (s->times) times_frame(s, m);
    mover_sendq_pop(&c->out);
    if (mover_sendq_head(&c->out)) lws_callback_on_writable(wsi);
    return 0;
}

/* ---- the compile, while the page loads ---- */

static void *compile_docs(void *arg) {
    server *s = arg;
    mover_doc **docs = s->docs;
    size_t n = s->ndocs;
    for (size_t i = 0; i < n; i++)
        mover_doc_compile(docs[i]);
    mover_app_init_pending(&s->app, docs, n);
    s->app.frame_pre = LWS_PRE; /* its kept frames go to the sockets as they are (deliver) */
    s->docs = NULL;             /* the app's now */
    __atomic_store_n(&s->compiled, 1, __ATOMIC_RELEASE);
    struct lws_context *ctx = running_ctx;
    if (ctx) lws_cancel_service(ctx);
    /* The geometry frames the page fetches (GET /geometry/N), built here while the loop
     * answers the hellos (both only read the documents); the loop hands them to the app once
     * `framed` (keep_frames). */
    mover_kept_frame *frames = calloc(n ? n : 1, sizeof *frames);
    for (size_t i = 0; frames && i < n; i++)
        mover_geometry_build(docs[i], i, LWS_PRE, &frames[i]); /* none: built on demand */
    s->frames = frames;
    s->nframes = frames ? n : 0;
    __atomic_store_n(&s->framed, 1, __ATOMIC_RELEASE);
    if ((ctx = running_ctx) != NULL) lws_cancel_service(ctx);
    /* The drive reads the documents (it shares their compiled objects: npsoff_ir_share); the
     * loop meanwhile only answers hellos, which read them too. */
    mover_drive_setup setup = mover_drive_default_setup();
    s->built = n ? mover_drive_new(docs, n, &setup) : NULL;
    __atomic_store_n(&s->drove, 1, __ATOMIC_RELEASE);
    if ((ctx = running_ctx) != NULL) lws_cancel_service(ctx);
    return NULL;
}

/* Handles a client's waiting messages in order: all of them, or (only_hello) those up to the
 * first that is not a hello. */
static void take_early(server *s, client *c, bool only_hello) {
    while (c->early_head) {
        early *e = c->early_head;
        if (only_hello && !is_hello(e->data, e->len, e->oversize)) return;
        c->early_head = e->next;
        if (!c->early_head) c->early_tail = NULL;
        c->early_bytes -= e->len;
        mover_replies r = {0};
        if (e->oversize)
            mover_handle_oversize(&s->app, e->seen, &r);
        else
            mover_handle_client(&s->app, c->id, now_ns(), e->data, e->len, e->binary, &r);
        free(e->data);
        free(e);
        deliver(s, c, &r);
        mover_replies_free(&r);
    }
}

/* An upgrade to "/?hello=1" (the page's) is greeted as if its first message were the hello
 * below (docs/mover-protocol.md), so the answer is on its way while the page's thread is busy
 * loading: the hello waits with the client's other messages, or is answered now. */
static int greet(server *s, client *c, struct lws *wsi) {
    static const char frames[] = "{\"v\":1,\"id\":0,\"type\":\"hello\"}";
    static const char fetched[] = "{\"v\":1,\"id\":0,\"type\":\"hello\",\"geometry\":\"http\"}";
    char arg[16];
    const char *v = lws_get_urlarg_by_name(wsi, "hello=", arg, sizeof arg);
    if (!v || strcmp(v, "1") != 0) return 0;
    /* "&geometry=http": the page fetches the geometry (GET /geometry/N) instead. */
    char how[16];
    const char *g = lws_get_urlarg_by_name(wsi, "geometry=", how, sizeof how);
    bool by_http = g && strcmp(g, "http") == 0;
    const char *hello = by_http ? fetched : frames;
    size_t n = by_http ? sizeof fetched - 1 : sizeof frames - 1;
    early *e = calloc(1, sizeof *e);
    unsigned char *d = malloc(n);
    if (!e || !d) {
        free(e);
        free(d);
        return -1;
    }
    memcpy(d, hello, n);
    *e = (early){NULL, false, false, n, n, d};
    c->early_bytes += e->len;
    c->early_head = c->early_tail = e;
    if (s->ready) take_early(s, c, !s->drive_ready);
    return 0;
}

/* In the loop, as the compiler thread gets on: the documents compiled (the handler's state is
 * ready, the waiting hellos are answered), then the drive built (everything else that waited
 * is handled, in order). */
static void take_compiled(server *s) {
    if (!s->ready && __atomic_load_n(&s->compiled, __ATOMIC_ACQUIRE)) {
        s->ready = true;
        s->app.dis = s->dis; /* the drive's timer polls it from now on */
        s->dis = NULL;
        for (client *c = s->clients; c; c = c->next_ws)
            take_early(s, c, true);
    }
    if (s->ready && __atomic_load_n(&s->framed, __ATOMIC_ACQUIRE) && s->frames) keep_frames(s);
    if (s->ready && s->geometry_waiting && __atomic_load_n(&s->framed, __ATOMIC_ACQUIRE)) {
        client *w = s->geometry_waiting;
        s->geometry_waiting = NULL;
        while (w) {
            client *next = w->next_wait;
            w->next_wait = NULL;
            if (geometry_respond(s, w, w->wsi) != 0)
                lws_set_timeout(w->wsi, PENDING_TIMEOUT_KILLED_BY_PARENT, LWS_TO_KILL_ASYNC);
            w = next;
        }
    }
    if (s->ready && !s->drive_ready && __atomic_load_n(&s->drove, __ATOMIC_ACQUIRE)) {
        if (s->compiling) pthread_join(s->compiler, NULL);
        s->compiling = false;
        s->drive_ready = true;
        mover_replies r = {0};
        mover_app_set_drive(&s->app, s->built, &r);
        s->built = NULL;
        deliver(s, NULL, &r);
        mover_replies_free(&r);
        for (client *c = s->clients; c; c = c->next_ws)
            take_early(s, c, false);
        drive_tick(s);
    }
}

static int callback(struct lws *wsi, enum lws_callback_reasons reason, void *user, void *in, size_t len) {
    struct lws_vhost *vh = lws_get_vhost(wsi);
    server *s = vh ? lws_get_vhost_user(vh) : NULL;
    if (!s) s = lws_context_user(lws_get_context(wsi));
    client *c = user;
    switch (reason) {
    case LWS_CALLBACK_HTTP: return serve_http(s, c, wsi, in ? (const char *)in : "/");
    case LWS_CALLBACK_HTTP_WRITEABLE: return http_writeable(c, wsi);
    case LWS_CALLBACK_HTTP_CONFIRM_UPGRADE:
        /* The upgrade to the WebSocket: our Host, our Origin, our cookie, or 403. */
        if (!in || strcmp((const char *)in, "websocket") != 0 || !request_host_ok(s, wsi) ||
            !origin_ok(s, wsi) || !cookie_ok(s, wsi)) {
            lws_return_http_status(wsi, HTTP_STATUS_FORBIDDEN, "403 Forbidden");
            return 1;
        }
        return 0;
    case LWS_CALLBACK_FILTER_PROTOCOL_CONNECTION:
        /* Checked again at the protocol: the upgrade cannot skip the checks above. */
        if (!request_host_ok(s, wsi) || !origin_ok(s, wsi) || !cookie_ok(s, wsi)) return 1;
        return 0;
    case LWS_CALLBACK_ESTABLISHED:
        memset(c, 0, sizeof *c);
        c->wsi = wsi;
        c->websocket = true;
        c->id = ++s->next_client;
        c->next_ws = s->clients;
        s->clients = c;
        return greet(s, c, wsi);
    case LWS_CALLBACK_RECEIVE: return ws_receive(s, c, wsi, in, len);
    case LWS_CALLBACK_SERVER_WRITEABLE:
        if (c->out.queued > MAX_QUEUED) return -1;
        return ws_writeable(s, c, wsi);
    case LWS_CALLBACK_CLOSED: remove_client(s, c); return 0;
    case LWS_CALLBACK_CLOSED_HTTP:
        if (c && !c->websocket) geometry_forget(s, c);
        break;
    case LWS_CALLBACK_EVENT_WAIT_CANCELLED:
        if (s) take_compiled(s);
        return 0;
    default: break;
    }
    return lws_callback_http_dummy(wsi, reason, user, in, len);
}

static const struct lws_protocols protocols[] = {
    {"http", callback, sizeof(client), 0, 0, NULL, BODY_CHUNK},
    {PROTOCOL_NAME, callback, sizeof(client), 65536, 0, NULL, 0},
    {NULL, NULL, 0, 0, 0, NULL, 0},
};

/* ---- the loop ---- */

static void on_tick(lws_sorted_usec_list_t *sul) {
    server *s = lws_container_of(sul, server, tick);
    mover_replies r = {0};
    if (s->drive_ready) mover_tick(&s->app, &r);
    deliver(s, NULL, &r);
    mover_replies_free(&r);
    lws_sul_schedule(s->ctx, 0, &s->tick, on_tick, 1 * LWS_US_PER_SEC);
}

static server *log_target;
static void lws_log(int level, const char *line) {
    if (!log_target) return;
    char buf[300];
    snprintf(buf, sizeof buf, "libwebsockets: %s", line);
    size_t n = strlen(buf);
    while (n && (buf[n - 1] == '\n' || buf[n - 1] == '\r'))
        buf[--n] = '\0';
    logf_(log_target, level == LLL_ERR, "%s", buf);
}

static void dis_log(void *user, bool error, const char *line) { logf_(user, error, "%s", line); }

static bool make_token(char out[33]) {
    unsigned char r[16];
    size_t got = 0;
    while (got < sizeof r) {
        ssize_t k = getrandom(r + got, sizeof r - got, 0);
        if (k < 0 && errno == EINTR) continue;
        if (k <= 0) return false;
        got += (size_t)k;
    }
    static const char hex[] = "0123456789abcdef";
    for (size_t i = 0; i < sizeof r; i++) {
        out[2 * i] = hex[r[i] >> 4];
        out[2 * i + 1] = hex[r[i] & 15];
    }
    out[32] = '\0';
    return true;
}

static struct lws_vhost *vhost(server *s, const char *name, const char *iface, int port, bool v6) {
    struct lws_context_creation_info info;
    memset(&info, 0, sizeof info);
    info.vhost_name = name;
    info.iface = iface;
    info.port = port;
    info.protocols = protocols;
    info.user = s;
    info.options = v6 ? LWS_SERVER_OPTION_IPV6_V6ONLY_MODIFY | LWS_SERVER_OPTION_IPV6_V6ONLY_VALUE
                      : LWS_SERVER_OPTION_DISABLE_IPV6;
    return lws_create_vhost(s->ctx, &info);
}

static bool is_loopback(const char *a) {
    return strcmp(a, "127.0.0.1") == 0 || strcmp(a, "::1") == 0 || strcmp(a, "localhost") == 0;
}

int mover_run(const mover_options *o, const mover_hooks *hooks) {
    mover_keep_memory();
    server *s = calloc(1, sizeof *s);
    if (!s) return 2;
    s->hooks = hooks;
    mover_doc **docs = calloc(o->nfiles ? o->nfiles : 1, sizeof *docs);
    if (!docs) {
        free(s);
        return 2;
    }
    /* Read now (a file that cannot be read stops here, before the address); compiled once
     * the address is out (compile_docs). */
    for (size_t i = 0; i < o->nfiles; i++) {
        char why[512];
        docs[i] = mover_doc_read(o->files[i], o->threads, why, sizeof why);
        if (!docs[i]) {
            logf_(s, true, "%s", why);
            for (size_t k = 0; k < i; k++)
                mover_doc_free(docs[k]);
            free(docs);
            free(s);
            return 1;
        }
    }
    s->docs = docs;
    s->ndocs = o->nfiles;
    /* --dis: the session is opened now, so that a socket that cannot be opened stops offc
     * before the address; the app takes it once the documents are compiled (take_compiled). */
    if (o->dis) {
        char why[512];
        mover_app opened;
        memset(&opened, 0, sizeof opened);
        if (!mover_dis_start(&opened, o->dis, now_ns(), dis_log, s, why, sizeof why)) {
            logf_(s, true, "--dis '%s:%u': %s", o->dis->socket.address ? o->dis->socket.address : "",
                  o->dis->socket.port, why);
            for (size_t k = 0; k < o->nfiles; k++)
                mover_doc_free(docs[k]);
            free(docs);
            free(s);
            return 2;
        }
        s->dis = opened.dis;
    }
    if (!make_token(s->token)) {
        logf_(s, true, "cannot read random bytes for the token: %s", strerror(errno));
        for (size_t k = 0; k < o->nfiles; k++)
            mover_doc_free(docs[k]);
        free(docs);
        free(s);
        return 2;
    }
    if (o->times && *o->times && !(s->times = fopen(o->times, "w"))) {
        logf_(s, true, "OFFC_MOVER_TIMES '%s': %s", o->times, strerror(errno));
        for (size_t k = 0; k < o->nfiles; k++)
            mover_doc_free(docs[k]);
        free(docs);
        free(s);
        return 2;
    }
    log_target = s;
    lws_set_log_level(LLL_ERR, lws_log);
    struct lws_context_creation_info info;
    memset(&info, 0, sizeof info);
    info.options = LWS_SERVER_OPTION_EXPLICIT_VHOSTS;
    info.user = s;
    info.max_http_header_data = MOVER_MAX_HEADERS;
    s->ctx = lws_create_context(&info);
    int rc = 0;
    const char *bind = o->bind && !is_loopback(o->bind) ? o->bind : NULL;
    struct lws_vhost *v4 = NULL;
    if (!s->ctx) {
        logf_(s, true, "cannot start the server");
        rc = 2;
    } else if (bind) {
        logf_(s, false,
              "warning: listening on %s, not only on this machine's loopback: anyone who can reach it "
              "and has the token can edit the files",
              bind);
        v4 = vhost(s, "bind", bind, o->port, strchr(bind, ':') != NULL);
        if (!v4) logf_(s, true, "cannot listen on %s port %d", bind, o->port), rc = 2;
    } else {
        v4 = vhost(s, "loopback4", "127.0.0.1", o->port, false);
        if (!v4) logf_(s, true, "cannot listen on 127.0.0.1 port %d", o->port), rc = 2;
    }
    if (rc == 0) {
        s->port = lws_get_vhost_listen_port(v4);
        snprintf(s->cookie_name, sizeof s->cookie_name, "offc_mover_%d", s->port);
        snprintf(s->hosts[s->nhosts++], sizeof s->hosts[0], "127.0.0.1:%d", s->port);
        snprintf(s->hosts[s->nhosts++], sizeof s->hosts[0], "localhost:%d", s->port);
        snprintf(s->hosts[s->nhosts++], sizeof s->hosts[0], "[::1]:%d", s->port);
        if (bind) {
            bool v6 = strchr(bind, ':') != NULL;
            snprintf(s->hosts[s->nhosts++], sizeof s->hosts[0], v6 ? "[%s]:%d" : "%s:%d", bind, s->port);
        } else if (!vhost(s, "loopback6", "::1", s->port, true)) {
            /* No IPv6 loopback here: 127.0.0.1 serves alone. */
        }
        char url[256];
        const char *shown = bind ? bind : "127.0.0.1";
        snprintf(url, sizeof url, strchr(shown, ':') ? "http://[%s]:%d/?token=%s" : "http://%s:%d/?token=%s",
                 shown, s->port, s->token);
        struct sigaction sa;
        memset(&sa, 0, sizeof sa);
        sa.sa_handler = on_signal;
        sigaction(SIGINT, &sa, NULL);
        sigaction(SIGTERM, &sa, NULL);
        signal(SIGPIPE, SIG_IGN);
        running_ctx = s->ctx;
        lws_sul_schedule(s->ctx, 0, &s->tick, on_tick, 1 * LWS_US_PER_SEC);
        lws_sul_schedule(s->ctx, 0, &s->drive_tick, on_drive_tick, 1 * LWS_US_PER_SEC);
        int e = pthread_create(&s->compiler, NULL, compile_docs, s);
        if (e != 0) { /* no thread: compiled here, before the address */
            logf_(s, false, "compiling before the page loads (no thread: %s)", strerror(e));
            compile_docs(s);
            take_compiled(s);
        } else {
            s->compiling = true;
        }
        if (hooks && hooks->ready) hooks->ready(hooks->user, url);
        while (!stop_requested) {
            if (lws_service(s->ctx, 0) < 0) break;
            take_compiled(s);
        }
        running_ctx = NULL;
        lws_sul_cancel(&s->tick);
        lws_sul_cancel(&s->drive_tick);
    }
    /* Stopped while compiling: the compile ends first (it owns the documents until then). */
    if (s->compiling) pthread_join(s->compiler, NULL);
    if (s->built) { /* built but never handed over: the app frees it */
        s->app.drive = s->built;
        s->built = NULL;
    }
    if (s->dis) { /* opened, never handed over: the server stopped before the compile ended */
        mover_app opened;
        memset(&opened, 0, sizeof opened);
        opened.dis = s->dis;
        mover_dis_stop(&opened);
    }
    if (s->ctx) lws_context_destroy(s->ctx);
    for (size_t i = 0; i < s->nframes; i++) /* built, never handed to the app */
        mover_msg_unref(s->frames[i].msg);
    free(s->frames);
    if (s->times) fclose(s->times);
    log_target = NULL;
    stop_requested = 0;
    if (s->docs) { /* never compiled: the server did not start */
        for (size_t k = 0; k < s->ndocs; k++)
            mover_doc_free(s->docs[k]);
        free(s->docs);
    } else {
        mover_app_release(&s->app);
    }
    free(s);
    return rc;
}
