/* test_mover_sendq.c - the server's queue of what a client has still to be sent (mover/sendq.c):
 * messages in order, shared by reference; at most one state frame waiting, the newest, after
 * every message made before it.  Before it, a client that read slowly got every old frame in
 * turn (up to 4 MiB of them) and the newest were the ones dropped. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "sendq.h"

#define PRE 16

static mover_msg *msg(const char *text, bool frame) {
    mover_msg *m = mover_msg_new(text, strlen(text), PRE, frame, frame);
    assert_non_null(m);
    return m;
}

/* Pops the head, checking its bytes. */
static void expect(mover_sendq *q, const char *text) {
    mover_msg *m = mover_sendq_head(q);
    assert_non_null(m);
    assert_int_equal(m->len, strlen(text));
    assert_memory_equal(m->buf + PRE, text, m->len);
    mover_sendq_pop(q);
}

static void push(mover_sendq *q, const char *text, bool frame) {
    mover_msg *m = msg(text, frame);
    assert_true(mover_sendq_push(q, m));
    mover_msg_unref(m);
}

static void test_in_order(void **state) {
    (void)state;
    mover_sendq q = {0};
    assert_null(mover_sendq_head(&q));
    push(&q, "welcome", false);
    push(&q, "doc", false);
    push(&q, "F1", true);
    assert_int_equal(q.queued, 12);
    expect(&q, "welcome");
    expect(&q, "doc");
    expect(&q, "F1");
    assert_null(mover_sendq_head(&q));
    assert_int_equal(q.queued, 0);
    assert_int_equal(q.superseded, 0);
    mover_sendq_pop(&q); /* nothing to pop: nothing happens */
    assert_null(q.tail);
}

/* Frames made while the client does not read: only the newest waits, and it comes after the
 * reply made before it (the page's latency measure reads the reply's id in the frame). */
static void test_newest_frame_waits(void **state) {
    (void)state;
    mover_sendq q = {0};
    push(&q, "F1", true);
    push(&q, "reply 7", false);
    push(&q, "F2", true);
    push(&q, "F3", true);
    push(&q, "drive", false);
    push(&q, "F4", true);
    assert_int_equal(q.superseded, 3);
    assert_int_equal(q.queued, strlen("reply 7") + strlen("drive") + 2);
    expect(&q, "reply 7");
    expect(&q, "drive");
    expect(&q, "F4");
    assert_null(mover_sendq_head(&q));
    /* the one frame waiting at the tail is replaced, and the tail is the new one */
    push(&q, "F5", true);
    push(&q, "F6", true);
    push(&q, "text", false);
    expect(&q, "F6");
    expect(&q, "text");
    assert_null(q.head);
    assert_null(q.tail);
    assert_int_equal(q.superseded, 4);
}

/* A broadcast is one message queued for several clients: each holds a reference, and a frame
 * superseded in one queue is still sent from the other. */
static void test_shared(void **state) {
    (void)state;
    mover_sendq a = {0}, b = {0};
    mover_msg *m = msg("F1", true);
    assert_true(mover_sendq_push(&a, m));
    assert_true(mover_sendq_push(&b, m));
    mover_msg_unref(m);
    assert_int_equal(m->refs, 2);
    push(&a, "F2", true);
    assert_int_equal(m->refs, 1);
    expect(&b, "F1");
    expect(&a, "F2");
    push(&a, "x", false);
    push(&a, "F3", true);
    mover_sendq_clear(&a);
    assert_null(a.head);
    assert_int_equal(a.queued, 0);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_in_order),
        cmocka_unit_test(test_newest_frame_waits),
        cmocka_unit_test(test_shared),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
