/* socket.c - DIS over UDP/IPv4: unicast, broadcast and multicast (group, TTL, loopback), non-
 * blocking, received in batches (recvmmsg) into buffers allocated once, with the kernel's
 * arrival time (SO_TIMESTAMPNS) and its count of datagrams dropped for want of buffer room
 * (SO_RXQ_OVFL); NPSNET-style area-of-interest groups; a rate-limiting gate for logs. */
#define _GNU_SOURCE /* recvmmsg, SO_RXQ_OVFL */
#include <arpa/inet.h>
#include <errno.h>
#include <math.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "dis_internal.h"

enum { BATCH = 64, CONTROL = 128 };

struct npsoff_dis_socket {
    int fd;
    struct sockaddr_in to; /* where send goes */
    bool multicast;
    uint32_t interface; /* network order, for joins */
    uint64_t drops;     /* the kernel's, last seen */
    /* the batch: BATCH buffers of NPSOFF_DIS_MAX_PDU bytes and their headers */
    uint8_t *buffers;
    struct mmsghdr msgs[BATCH];
    struct iovec iov[BATCH];
    struct sockaddr_in from[BATCH];
    char control[BATCH][CONTROL];
};

static void say(char *msg, size_t cap, const char *fmt, const char *a, const char *b) {
    if (msg && cap) snprintf(msg, cap, fmt, a, b);
}

npsoff_dis_socket_def npsoff_dis_socket_default_def(void) {
    npsoff_dis_socket_def d;
    memset(&d, 0, sizeof d);
    d.port = NPSOFF_DIS_PORT;
    d.ttl = 1;
    return d;
}

npsoff_status npsoff_dis_parse_address(const char *text, char *buf, size_t cap, npsoff_dis_socket_def *def,
                                       char *msg, size_t msg_cap) {
    if (!text || !buf || !def || cap < 16) return NPSOFF_ERR_ARGUMENT;
    const char *colon = strrchr(text, ':');
    size_t n = colon ? (size_t)(colon - text) : strlen(text);
    if (n == 0 || n >= cap) {
        say(msg, msg_cap, "'%s' is not ADDR:PORT (an IPv4 address, then optionally ':' and a port)%s", text,
            "");
        return NPSOFF_ERR_ARGUMENT;
    }
    memcpy(buf, text, n);
    buf[n] = '\0';
    struct in_addr a;
    if (inet_pton(AF_INET, buf, &a) != 1) {
        say(msg, msg_cap, "'%s' is not an IPv4 address (four numbers 0 to 255, as 239.1.2.3)%s", buf, "");
        return NPSOFF_ERR_ARGUMENT;
    }
    unsigned long port = NPSOFF_DIS_PORT;
    if (colon) {
        char *end;
        errno = 0;
        port = strtoul(colon + 1, &end, 10);
        if (colon[1] < '0' || colon[1] > '9' || *end || errno || port == 0 || port > 65535) {
            say(msg, msg_cap, "'%s' has no port from 1 to 65535 after its ':'%s", text, "");
            return NPSOFF_ERR_ARGUMENT;
        }
    }
    def->address = buf;
    def->port = (uint16_t)port;
    return NPSOFF_OK;
}

static npsoff_status fail(npsoff_dis_socket *s, char *msg, size_t cap, const char *what,
                          const char *address) {
    int e = errno;
    if (msg && cap) snprintf(msg, cap, "%s %s: %s", what, address, strerror(e));
    npsoff_dis_socket_close(s);
    return NPSOFF_ERR_IO;
}

npsoff_status npsoff_dis_socket_open(const npsoff_dis_socket_def *def, npsoff_dis_socket **out, char *msg,
                                     size_t cap) {
    if (!out) return NPSOFF_ERR_ARGUMENT;
    *out = NULL;
    if (!def || !def->address || def->port == 0) {
        say(msg, cap, "a socket needs an address and a port%s%s", "", "");
        return NPSOFF_ERR_ARGUMENT;
    }
    struct in_addr dest, iface = {htonl(INADDR_ANY)};
    if (inet_pton(AF_INET, def->address, &dest) != 1) {
        say(msg, cap, "'%s' is not an IPv4 address%s", def->address, "");
        return NPSOFF_ERR_ARGUMENT;
    }
    if (def->interface && inet_pton(AF_INET, def->interface, &iface) != 1) {
        say(msg, cap, "the interface '%s' is not an IPv4 address%s", def->interface, "");
        return NPSOFF_ERR_ARGUMENT;
    }
    if (def->ttl < 0 || def->ttl > 255) {
        say(msg, cap, "a multicast TTL is 0 to 255%s%s", "", "");
        return NPSOFF_ERR_ARGUMENT;
    }
    npsoff_dis_socket *s = calloc(1, sizeof *s);
    if (!s) return NPSOFF_ERR_NOMEM;
    s->fd = -1;
    s->buffers = malloc((size_t)BATCH * NPSOFF_DIS_MAX_PDU);
    if (!s->buffers) {
        free(s);
        return NPSOFF_ERR_NOMEM;
    }
    s->to.sin_family = AF_INET;
    s->to.sin_addr = dest;
    s->to.sin_port = htons(def->port);
    s->multicast = IN_MULTICAST(ntohl(dest.s_addr));
    s->interface = iface.s_addr;
    s->fd = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (s->fd < 0) return fail(s, msg, cap, "cannot make a UDP socket for", def->address);
    int one = 1;
    /* Several programs on one host may listen to one port (every DIS program uses 3000). */
    if (setsockopt(s->fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) < 0)
        return fail(s, msg, cap, "cannot share the port of", def->address);
    /* A broadcast address needs leave to send; allowing it costs a unicast socket nothing. */
    if (!s->multicast && setsockopt(s->fd, SOL_SOCKET, SO_BROADCAST, &one, sizeof one) < 0)
        return fail(s, msg, cap, "cannot broadcast to", def->address);
    int want = def->receive_buffer > 0 ? def->receive_buffer : 4 << 20;
    /* As root the system's cap (net.core.rmem_max) does not apply; otherwise it does, silently. */
    if (setsockopt(s->fd, SOL_SOCKET, SO_RCVBUFFORCE, &want, sizeof want) < 0)
        setsockopt(s->fd, SOL_SOCKET, SO_RCVBUF, &want, sizeof want);
    setsockopt(s->fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one);
    setsockopt(s->fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one);
    if (s->multicast) {
        unsigned char ttl = (unsigned char)def->ttl, loop = def->no_loopback ? 0 : 1;
        if (setsockopt(s->fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl) < 0 ||
            setsockopt(s->fd, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop) < 0)
            return fail(s, msg, cap, "cannot set the multicast TTL or loopback of", def->address);
        if (def->interface && setsockopt(s->fd, IPPROTO_IP, IP_MULTICAST_IF, &iface, sizeof iface) < 0)
            return fail(s, msg, cap, "cannot send multicast through", def->interface);
        /* Linux delivers a group's datagrams to every socket bound to the port once any socket
         * of the host has joined it, unless told otherwise: a socket hears only its own groups
         * (what areas of interest rely on). */
        int none = 0;
        setsockopt(s->fd, IPPROTO_IP, IP_MULTICAST_ALL, &none, sizeof none);
    }
    if (!def->send_only) {
        struct sockaddr_in any;
        memset(&any, 0, sizeof any);
        any.sin_family = AF_INET;
        any.sin_addr.s_addr = htonl(INADDR_ANY);
        any.sin_port = htons(def->port);
        if (bind(s->fd, (const struct sockaddr *)&any, sizeof any) < 0)
            return fail(s, msg, cap, "cannot listen on the port of", def->address);
        if (s->multicast) {
            struct ip_mreq m;
            m.imr_multiaddr = dest;
            m.imr_interface = iface;
            if (setsockopt(s->fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &m, sizeof m) < 0)
                return fail(s, msg, cap, "cannot join the multicast group", def->address);
        }
    }
    for (int i = 0; i < BATCH; i++) {
        s->iov[i].iov_base = s->buffers + (size_t)i * NPSOFF_DIS_MAX_PDU;
        s->iov[i].iov_len = NPSOFF_DIS_MAX_PDU;
    }
    *out = s;
    return NPSOFF_OK;
}

void npsoff_dis_socket_close(npsoff_dis_socket *s) {
    if (!s) return;
    if (s->fd >= 0) close(s->fd);
    free(s->buffers);
    free(s);
}

int npsoff_dis_socket_fd(const npsoff_dis_socket *s) { return s ? s->fd : -1; }
bool npsoff_dis_socket_multicast(const npsoff_dis_socket *s) { return s && s->multicast; }

static npsoff_status send_to(npsoff_dis_socket *s, const struct sockaddr_in *to, const void *buf, size_t n) {
    if (!s || !buf || n > NPSOFF_DIS_MAX_PDU) return NPSOFF_ERR_ARGUMENT;
    for (;;) {
        ssize_t k = sendto(s->fd, buf, n, 0, (const struct sockaddr *)to, sizeof *to);
        if (k == (ssize_t)n) return NPSOFF_OK;
        if (k < 0 && errno == EINTR) continue;
        return NPSOFF_ERR_IO;
    }
}

npsoff_status npsoff_dis_socket_send(npsoff_dis_socket *s, const void *buf, size_t n) {
    return s ? send_to(s, &s->to, buf, n) : NPSOFF_ERR_ARGUMENT;
}

npsoff_status npsoff_dis_socket_send_to(npsoff_dis_socket *s, uint32_t address, const void *buf, size_t n) {
    if (!s) return NPSOFF_ERR_ARGUMENT;
    struct sockaddr_in to = s->to;
    to.sin_addr.s_addr = htonl(address);
    return send_to(s, &to, buf, n);
}

static npsoff_status membership(npsoff_dis_socket *s, uint32_t group, int option) {
    if (!s || !IN_MULTICAST(group)) return NPSOFF_ERR_ARGUMENT;
    struct ip_mreq m;
    m.imr_multiaddr.s_addr = htonl(group);
    m.imr_interface.s_addr = s->interface;
    return setsockopt(s->fd, IPPROTO_IP, option, &m, sizeof m) < 0 ? NPSOFF_ERR_IO : NPSOFF_OK;
}

npsoff_status npsoff_dis_socket_join(npsoff_dis_socket *s, uint32_t group) {
    return membership(s, group, IP_ADD_MEMBERSHIP);
}

npsoff_status npsoff_dis_socket_leave(npsoff_dis_socket *s, uint32_t group) {
    return membership(s, group, IP_DROP_MEMBERSHIP);
}

static double wall_now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

npsoff_status npsoff_dis_socket_receive(npsoff_dis_socket *s, npsoff_dis_datagram *out, size_t max,
                                        size_t *count) {
    if (!s || !out || !count) return NPSOFF_ERR_ARGUMENT;
    *count = 0;
    unsigned n = (unsigned)(max < BATCH ? max : BATCH);
    if (!n) return NPSOFF_OK;
    for (unsigned i = 0; i < n; i++) {
        struct msghdr *h = &s->msgs[i].msg_hdr;
        memset(h, 0, sizeof *h);
        h->msg_name = &s->from[i];
        h->msg_namelen = sizeof s->from[i];
        h->msg_iov = &s->iov[i];
        h->msg_iovlen = 1;
        h->msg_control = s->control[i];
        h->msg_controllen = CONTROL;
    }
    int got;
    do
        got = recvmmsg(s->fd, s->msgs, n, MSG_DONTWAIT, NULL);
    while (got < 0 && errno == EINTR);
    if (got < 0) return (errno == EAGAIN || errno == EWOULDBLOCK) ? NPSOFF_OK : NPSOFF_ERR_IO;
    double fallback = wall_now();
    for (int i = 0; i < got; i++) {
        struct msghdr *h = &s->msgs[i].msg_hdr;
        npsoff_dis_datagram *d = &out[i];
        d->bytes = s->iov[i].iov_base;
        d->size = s->msgs[i].msg_len;
        d->truncated = (h->msg_flags & MSG_TRUNC) != 0;
        if (d->size > NPSOFF_DIS_MAX_PDU) d->size = NPSOFF_DIS_MAX_PDU;
        d->from_address = ntohl(s->from[i].sin_addr.s_addr);
        d->from_port = ntohs(s->from[i].sin_port);
        d->received = fallback;
        for (struct cmsghdr *c = CMSG_FIRSTHDR(h); c; c = CMSG_NXTHDR(h, c)) {
            if (c->cmsg_level != SOL_SOCKET) continue;
            if (c->cmsg_type == SCM_TIMESTAMPNS && c->cmsg_len >= CMSG_LEN(sizeof(struct timespec))) {
                struct timespec ts;
                memcpy(&ts, CMSG_DATA(c), sizeof ts);
                d->received = (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
            } else if (c->cmsg_type == SO_RXQ_OVFL && c->cmsg_len >= CMSG_LEN(sizeof(uint32_t))) {
                uint32_t drops;
                memcpy(&drops, CMSG_DATA(c), sizeof drops);
                s->drops = drops;
            }
        }
    }
    *count = (size_t)got;
    return NPSOFF_OK;
}

uint64_t npsoff_dis_socket_kernel_drops(const npsoff_dis_socket *s) { return s ? s->drops : 0; }

/* ---- areas of interest ---- */

static uint32_t cell_index(double x, double cell, uint32_t columns) {
    double c = floor(x / cell);
    if (!isfinite(c)) c = 0;
    double m = fmod(c, (double)columns);
    if (m < 0) m += columns;
    return (uint32_t)m;
}

uint32_t npsoff_dis_aoi_group(const npsoff_dis_aoi *a, const double world[3]) {
    if (!a || !(a->cell > 0) || !a->columns) return a ? a->base : 0;
    /* The X-Z plane (north, east): rows along X, columns along Z. */
    uint32_t row = cell_index(world[0], a->cell, a->columns), col = cell_index(world[2], a->cell, a->columns);
    return a->base + row * a->columns + col;
}

size_t npsoff_dis_aoi_groups_near(const npsoff_dis_aoi *a, const double world[3], unsigned r,
                                  uint32_t *groups, size_t cap) {
    size_t n = 0;
    if (!a || !(a->cell > 0) || !a->columns) return 0;
    int rr = (int)r;
    for (int i = -rr; i <= rr; i++)
        for (int j = -rr; j <= rr; j++) {
            double p[3] = {world[0] + i * a->cell, world[1], world[2] + j * a->cell};
            uint32_t g = npsoff_dis_aoi_group(a, p);
            bool seen = false;
            for (size_t k = 0; k < n && !seen; k++)
                seen = groups[k] == g;
            if (!seen && n < cap) groups[n++] = g;
        }
    return n;
}

/* ---- the log gate ---- */

void npsoff_dis_gate_init(npsoff_dis_gate *g, double period, unsigned burst) {
    memset(g, 0, sizeof *g);
    g->period = period > 0 ? period : 10;
    g->burst = burst ? burst : 5;
    g->window_start = -INFINITY;
}

bool npsoff_dis_gate_pass(npsoff_dis_gate *g, double now, uint64_t *suppressed) {
    if (now - g->window_start >= g->period) {
        g->window_start = now;
        g->used = 0;
    }
    if (g->used < g->burst) {
        g->used++;
        if (suppressed) *suppressed = g->suppressed;
        g->suppressed = 0;
        return true;
    }
    g->suppressed++;
    return false;
}
