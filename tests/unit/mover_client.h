/* mover_client.h - a small HTTP and WebSocket client (RFC 6455, written for these tests) that
 * speaks to a running `offc mover` over a real socket, and can also misbehave: wrong headers,
 * oversized and malformed frames, a frame cut off in the middle. */
#ifndef OFFC_MOVER_CLIENT_H
#define OFFC_MOVER_CLIENT_H

#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <poll.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

static inline int mc_connect(int port) {
    int fd = socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0) return -1;
    struct sockaddr_in a;
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_port = htons((uint16_t)port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (connect(fd, (struct sockaddr *)&a, sizeof a) != 0) {
        close(fd);
        return -1;
    }
    return fd;
}

static inline bool mc_write(int fd, const void *p, size_t n) {
    const unsigned char *b = p;
    while (n) {
        ssize_t k = send(fd, b, n, MSG_NOSIGNAL);
        if (k < 0 && errno == EINTR) continue;
        if (k <= 0) return false;
        b += k;
        n -= (size_t)k;
    }
    return true;
}

/* Reads exactly n bytes within timeout_ms; false on close, error or time-out. */
static inline bool mc_read(int fd, void *p, size_t n, int timeout_ms) {
    unsigned char *b = p;
    while (n) {
        struct pollfd pf = {fd, POLLIN, 0};
        if (poll(&pf, 1, timeout_ms) <= 0) return false;
        ssize_t k = recv(fd, b, n, 0);
        if (k < 0 && errno == EINTR) continue;
        if (k <= 0) return false;
        b += k;
        n -= (size_t)k;
    }
    return true;
}

/* Reads an HTTP response head (through the blank line) into buf; returns the status or -1. */
static inline int mc_read_head(int fd, char *buf, size_t cap) {
    size_t n = 0;
    while (n + 1 < cap) {
        if (!mc_read(fd, buf + n, 1, 5000)) return -1;
        n++;
        buf[n] = '\0';
        if (n >= 4 && memcmp(buf + n - 4, "\r\n\r\n", 4) == 0) break;
    }
    int status = -1;
    if (sscanf(buf, "HTTP/1.%*d %d", &status) != 1) return -1;
    return status;
}

/* One HTTP GET with the given extra header lines ("Name: value\r\n" each); the status. */
static inline int mc_get(int port, const char *path, const char *host, const char *headers, char *head,
                         size_t cap) {
    int fd = mc_connect(port);
    if (fd < 0) return -1;
    char req[16384]; /* a browser's many cookies fit */
    snprintf(req, sizeof req, "GET %s HTTP/1.1\r\nHost: %s\r\n%sConnection: close\r\n\r\n", path, host,
             headers ? headers : "");
    int st = -1;
    if (mc_write(fd, req, strlen(req))) st = mc_read_head(fd, head, cap);
    close(fd);
    return st;
}

/* A WebSocket upgrade; returns the connected socket with *status 101, or -1 (status: the
 * HTTP status the server answered, or -1 when it hung up). */
static inline int mc_ws_open_at(int port, const char *path, const char *host, const char *origin,
                                const char *cookie, int *status) {
    int fd = mc_connect(port);
    *status = -1;
    if (fd < 0) return -1;
    char req[16384]; /* a browser's many cookies fit */
    int k = snprintf(req, sizeof req,
                     "GET %s HTTP/1.1\r\nHost: %s\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                     "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
                     "Sec-WebSocket-Protocol: offc-mover-1\r\n",
                     path, host);
    if (origin) k += snprintf(req + k, sizeof req - (size_t)k, "Origin: %s\r\n", origin);
    if (cookie) k += snprintf(req + k, sizeof req - (size_t)k, "Cookie: %s\r\n", cookie);
    snprintf(req + k, sizeof req - (size_t)k, "\r\n");
    char head[4096];
    if (!mc_write(fd, req, strlen(req)) || (*status = mc_read_head(fd, head, sizeof head)) != 101) {
        close(fd);
        return -1;
    }
    return fd;
}

/* The same, to "/" (the path the page's own socket does not use: it asks to be greeted). */
static inline int mc_ws_open(int port, const char *host, const char *origin, const char *cookie,
                             int *status) {
    return mc_ws_open_at(port, "/", host, origin, cookie, status);
}

/* Sends one frame (masked, as a client must).  fin false: a first fragment. */
static inline bool mc_ws_frame(int fd, int opcode, const void *data, size_t len, bool fin) {
    unsigned char h[14];
    size_t n = 0;
    h[n++] = (unsigned char)((fin ? 0x80 : 0) | (opcode & 15));
    if (len < 126) {
        h[n++] = (unsigned char)(0x80 | len);
    } else if (len < 65536) {
        h[n++] = 0x80 | 126;
        h[n++] = (unsigned char)(len >> 8);
        h[n++] = (unsigned char)len;
    } else {
        h[n++] = 0x80 | 127;
        for (int i = 7; i >= 0; i--)
            h[n++] = (unsigned char)((uint64_t)len >> (8 * i));
    }
    static const unsigned char mask[4] = {0x12, 0x34, 0x56, 0x78};
    memcpy(h + n, mask, 4);
    n += 4;
    unsigned char *b = malloc(len ? len : 1);
    if (!b) return false;
    const unsigned char *d = data;
    for (size_t i = 0; i < len; i++)
        b[i] = d[i] ^ mask[i & 3];
    bool ok = mc_write(fd, h, n) && mc_write(fd, b, len);
    free(b);
    return ok;
}

static inline bool mc_ws_text(int fd, const char *s) { return mc_ws_frame(fd, 1, s, strlen(s), true); }

/* Receives one whole message (joining fragments, skipping control frames): its bytes in a
 * malloc'd buffer (NUL-terminated), *binary set.  NULL on close or time-out. */
static inline char *mc_ws_recv(int fd, bool *binary, size_t *len, int timeout_ms) {
    char *msg = NULL;
    size_t n = 0;
    bool first = true;
    for (;;) {
        unsigned char h[2];
        if (!mc_read(fd, h, 2, timeout_ms)) break;
        uint64_t plen = h[1] & 0x7F;
        if (plen == 126) {
            unsigned char e[2];
            if (!mc_read(fd, e, 2, timeout_ms)) break;
            plen = (uint64_t)e[0] << 8 | e[1];
        } else if (plen == 127) {
            unsigned char e[8];
            if (!mc_read(fd, e, 8, timeout_ms)) break;
            plen = 0;
            for (int i = 0; i < 8; i++)
                plen = plen << 8 | e[i];
        }
        int op = h[0] & 15;
        if (plen > ((uint64_t)1 << 31)) break;
        char *p = realloc(msg, n + (size_t)plen + 1);
        if (!p) break;
        msg = p;
        if (!mc_read(fd, msg + n, (size_t)plen, timeout_ms)) break;
        if (op >= 8) continue; /* ping, pong, close: not a message */
        if (first) *binary = op == 2;
        first = false;
        n += (size_t)plen;
        msg[n] = '\0';
        if (h[0] & 0x80) {
            if (len) *len = n;
            return msg;
        }
    }
    free(msg);
    return NULL;
}

/* Sends a request and returns the first text message that answers it: a "reply" or "error"
 * whose "id" is `id` (other messages, broadcasts, are skipped, counted in *skipped). */
static inline char *mc_ws_call(int fd, const char *json, int id, int *skipped) {
    if (!mc_ws_text(fd, json)) return NULL;
    char want[32];
    snprintf(want, sizeof want, "\"id\":%d,", id);
    for (int i = 0; i < 64; i++) {
        bool bin = false;
        char *m = mc_ws_recv(fd, &bin, NULL, 10000);
        if (!m) return NULL;
        if (!bin && strstr(m, want) &&
            (strstr(m, "\"type\":\"reply\"") || strstr(m, "\"type\":\"error\"") ||
             strstr(m, "\"type\":\"welcome\"")))
            return m;
        if (skipped) (*skipped)++;
        free(m);
    }
    return NULL;
}

#endif
