/* disbench.c - `make bench`'s DIS figures (libnpsoffdis): the codec's nanoseconds per PDU, dead
 * reckoning's per extrapolation, the PDUs per second one sender and one receiver sustain on
 * loopback, and 10,000 entities at their 5 s heartbeat for 10 s.  The sender runs in a child
 * process; both ends are the library's own sockets.  Figures are wall-clock, on whatever else
 * the machine is doing: run it on a quiet one to compare.
 * usage: disbench [PORT]   (default 3917; loopback only) */
#define _GNU_SOURCE
#include <malloc.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "npsoff/dis.h"

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static npsoff_dis_entity_state sample(uint16_t entity) {
    npsoff_dis_entity_state es;
    memset(&es, 0, sizeof es);
    es.header.version = 7;
    es.header.exercise = 1;
    es.id = (npsoff_dis_entity_id){7, 7, entity};
    es.type = (npsoff_dis_entity_type){1, 2, 225, 1, 1, 0, 0};
    es.location[0] = 6378137.0;
    es.velocity[0] = 150;
    es.orientation[1] = -1.5f;
    es.dr_algorithm = NPSOFF_DIS_DR_RVW;
    npsoff_dis_marking_set(&es, "BENCH");
    return es;
}

/* ---- the codec ---- */

static void codec(void) {
    enum { N = 2000000 };
    npsoff_dis_entity_state es = sample(1);
    uint8_t buf[NPSOFF_DIS_ENTITY_STATE_SIZE];
    size_t n = 0;
    volatile uint32_t sink = 0;
    double t0 = now();
    for (int i = 0; i < N; i++) {
        es.header.timestamp = (uint32_t)i;
        npsoff_dis_encode_entity_state(&es, buf, sizeof buf, &n);
        sink += buf[7];
    }
    double enc = (now() - t0) / N * 1e9;
    npsoff_dis_entity_state out;
    t0 = now();
    for (int i = 0; i < N; i++) {
        buf[7] = (uint8_t)i;
        if (npsoff_dis_decode_entity_state(buf, n, &out) == NPSOFF_DIS_OK) sink += out.header.timestamp;
    }
    double dec = (now() - t0) / N * 1e9;
    npsoff_dis_motion m, o;
    npsoff_dis_motion_from_pdu(&out, &m);
    m.angular_velocity[2] = 0.1;
    t0 = now();
    for (int i = 0; i < N; i++) {
        npsoff_dis_dr_extrapolate(NPSOFF_DIS_DR_RVB, &m, 0.001 * (i & 1023), &o);
        sink += (uint32_t)o.position[0];
    }
    double dr = (now() - t0) / N * 1e9;
    printf("  Entity State PDU: encode %.1f ns, decode (every check) %.1f ns; dead reckoning (RVB, the "
           "costliest) %.1f ns per extrapolation\n",
           enc, dec, dr);
    (void)sink;
}

/* ---- loopback ---- */

static npsoff_dis_socket *open_socket(unsigned port, bool send_only) {
    npsoff_dis_socket_def d = npsoff_dis_socket_default_def();
    d.address = "127.0.0.1";
    d.port = (uint16_t)port;
    d.send_only = send_only;
    d.receive_buffer = 32 << 20;
    npsoff_dis_socket *s = NULL;
    char msg[256];
    if (npsoff_dis_socket_open(&d, &s, msg, sizeof msg) != NPSOFF_OK) {
        fprintf(stderr, "disbench: %s\n", msg);
        exit(1);
    }
    return s;
}

/* The child: count PDUs of `entities` entities, paced to `rate` a second (0: as fast as it
 * can), then the count and the seconds it took through the pipe. */
static void sender(unsigned port, int fd, uint64_t count, unsigned entities, double rate) {
    npsoff_dis_socket *s = open_socket(port, true);
    uint8_t b[NPSOFF_DIS_ENTITY_STATE_SIZE];
    npsoff_dis_entity_state es = sample(1);
    double t0 = now();
    uint64_t sent = 0;
    for (uint64_t i = 0; i < count; i++) {
        es.id.entity = (uint16_t)(1 + i % entities);
        es.header.timestamp = npsoff_dis_timestamp((double)i / (rate > 0 ? rate : 1e6), false);
        size_t n;
        npsoff_dis_encode_entity_state(&es, b, sizeof b, &n);
        if (rate > 0)
            while (now() - t0 < (double)i / rate)
                usleep(200);
        if (npsoff_dis_socket_send(s, b, n) == NPSOFF_OK) sent++;
    }
    double took = now() - t0;
    if (write(fd, &sent, sizeof sent) != (ssize_t)sizeof sent ||
        write(fd, &took, sizeof took) != (ssize_t)sizeof took)
        _exit(2);
    npsoff_dis_socket_close(s);
    _exit(0);
}

typedef struct result {
    uint64_t sent, received, dropped, accepted;
    double send_s, receive_s;
    size_t entities, heap_growth;
} result;

static result run(unsigned port, uint64_t count, unsigned entities, double rate) {
    result r;
    memset(&r, 0, sizeof r);
    npsoff_dis_socket *rx = open_socket(port, false);
    npsoff_dis_table_def td = npsoff_dis_table_default_def();
    td.capacity = entities;
    td.timing.heartbeat = 60;
    npsoff_dis_table *table;
    if (npsoff_dis_table_create(&td, &table) != NPSOFF_OK) exit(1);
    int fds[2];
    if (pipe(fds) != 0) exit(1);
    pid_t child = fork();
    if (child == 0) sender(port, fds[1], count, entities, rate);
    close(fds[1]);
    double first = 0, last = 0, quiet = now();
    bool done = false;
    size_t heap0 = 0;
    while (!(done && now() - quiet > 0.3)) {
        int status;
        if (!done && waitpid(child, &status, WNOHANG) == child) done = true;
        struct pollfd p = {npsoff_dis_socket_fd(rx), POLLIN, 0};
        poll(&p, 1, 20);
        npsoff_dis_datagram dg[64];
        size_t n = 0;
        npsoff_dis_socket_receive(rx, dg, 64, &n);
        if (n) {
            quiet = now();
            if (!first) first = quiet;
            last = quiet;
        }
        for (size_t i = 0; i < n; i++) {
            npsoff_dis_table_receive(table, dg[i].bytes, dg[i].size, dg[i].received, NULL, NULL);
            if (++r.received == 1000) heap0 = mallinfo2().uordblks;
        }
    }
    size_t heap1 = mallinfo2().uordblks;
    if (read(fds[0], &r.sent, sizeof r.sent) != (ssize_t)sizeof r.sent ||
        read(fds[0], &r.send_s, sizeof r.send_s) != (ssize_t)sizeof r.send_s)
        exit(1);
    close(fds[0]);
    npsoff_dis_counts c;
    npsoff_dis_table_counts(table, &c);
    r.accepted = c.accepted;
    r.dropped = npsoff_dis_socket_kernel_drops(rx);
    r.receive_s = last - first;
    r.entities = npsoff_dis_table_count(table);
    r.heap_growth = heap1 > heap0 ? heap1 - heap0 : 0;
    npsoff_dis_table_destroy(table);
    npsoff_dis_socket_close(rx);
    return r;
}

int main(int argc, char **argv) {
    unsigned port = argc > 1 ? (unsigned)atoi(argv[1]) : 3917;
    printf("DIS (libnpsoffdis), measured on this machine as it is now (2 shared cores: under load)\n");
    codec();
    result a = run(port, 500000, 10000, 0);
    printf(
        "  loopback, as fast as one sender goes: sent %llu PDUs in %.2f s (%.0f PDUs/s); the receiver took "
        "%llu (%.0f PDUs/s while they came), the kernel dropped %llu, our code dropped %llu\n",
        (unsigned long long)a.sent, a.send_s, (double)a.sent / a.send_s, (unsigned long long)a.received,
        a.receive_s > 0 ? (double)a.received / a.receive_s : 0, (unsigned long long)a.dropped,
        (unsigned long long)(a.received - a.accepted));
    /* 10,000 entities at their 5 s heartbeat: 2,000 PDUs a second, for 10 s. */
    result b = run(port + 1, 20000, 10000, 2000);
    printf("  10,000 entities at their 5 s heartbeat for 10 s: sent %llu, received %llu, the kernel dropped "
           "%llu, "
           "our code dropped %llu; %zu entities known; the heap grew %zu bytes while they came\n",
           (unsigned long long)b.sent, (unsigned long long)b.received, (unsigned long long)b.dropped,
           (unsigned long long)(b.received - b.accepted), b.entities, b.heap_growth);
    return 0;
}
