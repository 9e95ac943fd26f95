/* test_mover_latency.c - the server's loop asks for a short time slice (mover/latency.c): the
 * kernel then reports that slice for the thread that asked, and for it only, with its policy
 * and nice value unchanged; on Linux 6.12 and later (EEVDF with custom slices) it must take it. */
#define _DEFAULT_SOURCE
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>
#include <errno.h>
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/utsname.h>

#include "latency.h"

/* Whether this kernel takes a fair thread's slice: Linux 6.12 or later. */
static bool kernel_takes_slices(void) {
#if defined(__linux__)
    struct utsname u;
    int major = 0, minor = 0;
    if (uname(&u) != 0 || sscanf(u.release, "%d.%d", &major, &minor) != 2) return false;
    return major > 6 || (major == 6 && minor >= 12);
#else
    return false;
#endif
}

typedef struct {
    uint64_t ask; /* 0: ask for nothing */
    bool took;
    uint64_t slice;
    int nice_before, nice_after, policy_before, policy_after;
} probe;

static void *run(void *arg) {
    probe *p = arg;
    errno = 0;
    p->nice_before = getpriority(PRIO_PROCESS, 0);
    p->policy_before = sched_getscheduler(0);
    if (p->ask) p->took = mover_short_slice(p->ask);
    p->slice = mover_thread_slice();
    p->nice_after = getpriority(PRIO_PROCESS, 0);
    p->policy_after = sched_getscheduler(0);
    return NULL;
}

static probe in_thread(uint64_t ask) {
    probe p = {.ask = ask};
    pthread_t t;
    assert_int_equal(pthread_create(&t, NULL, run, &p), 0);
    assert_int_equal(pthread_join(t, NULL), 0);
    return p;
}

static void test_the_loop_slice(void **state) {
    (void)state;
    probe p = in_thread(MOVER_LOOP_SLICE_NS);
    if (kernel_takes_slices()) assert_true(p.took);
    if (p.took) assert_int_equal(p.slice, MOVER_LOOP_SLICE_NS);
    assert_int_equal(p.nice_after, p.nice_before);
    assert_int_equal(p.policy_after, p.policy_before);
    assert_int_equal(p.policy_after, SCHED_OTHER);
}

/* The slice is the asking thread's: another thread, and this one, keep the default (which the
 * kernel may report: 1.4 ms here on 2 cores). */
static void test_only_the_thread_that_asks(void **state) {
    (void)state;
    uint64_t mine = mover_thread_slice();
    probe asked = in_thread(2 * MOVER_LOOP_SLICE_NS);
    probe other = in_thread(0);
    if (kernel_takes_slices()) {
        assert_true(asked.took);
        assert_int_equal(asked.slice, 2 * MOVER_LOOP_SLICE_NS);
        assert_int_not_equal(mine, 2 * MOVER_LOOP_SLICE_NS);
    }
    assert_int_equal(other.slice, mine);
    assert_int_equal(mover_thread_slice(), mine);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_the_loop_slice),
        cmocka_unit_test(test_only_the_thread_that_asks),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
