/* disnet.h - for the DIS suites that use sockets: a network namespace of the test's own (so its
 * ports clash with nothing else on the machine and multicast and broadcast never leave it), and a
 * port to use.  Include it in a file that defines _GNU_SOURCE before its first include. */
#ifndef OFFC_DISNET_H
#define OFFC_DISNET_H

#ifndef _GNU_SOURCE
#error "define _GNU_SOURCE before the first include to use disnet.h"
#endif

#include <arpa/inet.h>
#include <errno.h>
#include <net/if.h>
#include <netinet/in.h>
#include <sched.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

/* Whether the suite runs in a namespace of its own, with a loopback that carries multicast. */
static bool disnet_private;
static bool disnet_multicast;

/* Call first from main.  As root the process moves to a new network namespace, whose only
 * interface, lo, is brought up with multicast on, and gets 10.77.0.1/24 (broadcast 10.77.0.255)
 * for the broadcast tests; every child it starts (offc) inherits it.  Otherwise it stays where it
 * is, and the tests that need multicast or broadcast say they are skipped. */
static inline void disnet_init(void) {
    if (unshare(CLONE_NEWNET) != 0) {
        fprintf(stderr, "disnet: no network namespace of our own (%s): using the host's loopback\n",
                strerror(errno));
        return;
    }
    int fd = socket(AF_INET, SOCK_DGRAM, 0);
    struct ifreq r;
    memset(&r, 0, sizeof r);
    snprintf(r.ifr_name, sizeof r.ifr_name, "lo");
    if (fd < 0 || ioctl(fd, SIOCGIFFLAGS, &r) != 0) {
        if (fd >= 0) close(fd);
        return;
    }
    r.ifr_flags = (short)(r.ifr_flags | IFF_UP | IFF_MULTICAST);
    bool up = ioctl(fd, SIOCSIFFLAGS, &r) == 0;
    close(fd);
    disnet_private = up;
    disnet_multicast = up;
    /* A broadcast address for the broadcast tests: iproute2 speaks netlink, which this header
     * would otherwise have to. */
    if (up && system("ip addr add 10.77.0.1/24 broadcast 10.77.0.255 dev lo 2>/dev/null") != 0)
        fprintf(stderr, "disnet: could not add 10.77.0.1/24 to lo: the broadcast test is skipped\n");
}

static inline bool disnet_broadcast(void) {
    return disnet_private && system("ip -4 addr show dev lo 2>/dev/null | grep -q 10.77.0.255") == 0;
}

/* A UDP port for one test: fixed inside the namespace (nothing else is there), else one derived
 * from the process so two runs on one machine do not meet. */
static inline unsigned disnet_port(unsigned k) {
    return disnet_private ? 3000 + k : 20000 + (unsigned)(getpid() % 20000) + k;
}

#endif
