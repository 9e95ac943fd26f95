/* test_mover_dis.c - the test drive in a DIS exercise (`offc mover --dis`, mover/drive_dis.c),
 * through the Mover Tool's message handler and its drive clock, on loopback multicast in a
 * network namespace of the test's own: a thread of the test sends a remote entity's Entity State
 * PDUs, and the drive's state frames carry it as a ghost (entity, type, marking, box, pose), its
 * object is in the drive's environment with a box to collide with; the PDUs the
 * drive publishes decode to the driven object's state (at rest while paused, moving while
 * playing); a reset rebinds the entity to the new environment; a remote that falls silent times
 * out and leaves the frames. */
#define _GNU_SOURCE
#include <math.h>
#include <poll.h>
#include <pthread.h>
#include <stdatomic.h>
#include <time.h>

#include "disnet.h"
#include "testutil.h"

#include <jansson.h>

#include "app.h"
#include "doc.h"
#include "drive.h"
#include "drive_dis.h"
#include "npsoff/contact.h"
#include "npsoff/dis.h"

static const char GROUP[] = "239.3.0.1";

/* |a - b| <= tol, saying both when not. */
#define assert_near(a, b, tol)                                                                               \
    do {                                                                                                     \
        double a_ = (a), b_ = (b), t_ = (tol);                                                               \
        if (!(fabs(a_ - b_) <= t_)) fail_msg("%s = %.17g, %s = %.17g: not within %g", #a, a_, #b, b_, t_);   \
    } while (0)

static int64_t mono_ns(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * 1000000000LL + t.tv_nsec;
}

static double wall(void) {
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static char dir[256];
static mover_app app;
static char log_text[16384];

static void on_log(void *user, bool error, const char *line) {
    (void)user;
    size_t n = strlen(log_text);
    snprintf(log_text + n, sizeof log_text - n, "%s%s\n", error ? "error: " : "", line);
}

static npsoff_dis_socket *open_group(bool send_only) {
    npsoff_dis_socket_def d = npsoff_dis_socket_default_def();
    d.address = GROUP;
    d.port = (uint16_t)disnet_port(40);
    d.interface = "127.0.0.1";
    d.send_only = send_only;
    npsoff_dis_socket *s = NULL;
    char msg[256];
    if (npsoff_dis_socket_open(&d, &s, msg, sizeof msg) != NPSOFF_OK) fail_msg("socket: %s", msg);
    return s;
}

static int setup(void **state) {
    (void)state;
    if (!disnet_multicast) return 0;
    snprintf(dir, sizeof dir, "/tmp/offc-mover-dis-XXXXXX");
    if (!mkdtemp(dir)) return -1;
    size_t n;
    char *text = tu_read_file("examples/jet.off", &n), path[400], why[256];
    snprintf(path, sizeof path, "%s/jet.off", dir);
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(text, 1, n, f) != n) return -1;
    fclose(f);
    free(text);
    mover_doc **docs = calloc(1, sizeof *docs);
    if (!docs || !(docs[0] = mover_doc_open(path, why, sizeof why))) return -1;
    mover_app_init(&app, docs, 1);
    if (!app.drive || !app.drive->env) return -1;
    npsoff_dis_def def = npsoff_dis_default_def();
    def.socket.address = GROUP;
    def.socket.port = (uint16_t)disnet_port(40);
    def.socket.interface = "127.0.0.1";
    def.origin = (npsoff_dis_geodetic){36.6, -121.9, 0};
    /* Remote entities time out after 2.4 s (the heartbeat, 1 s, x 2.4), so the test need not wait
     * the 12 s of a land platform's default. */
    def.timing.heartbeat = 1;
    if (!mover_dis_start(&app, &def, mono_ns(), on_log, NULL, why, sizeof why)) {
        fprintf(stderr, "mover_dis_start: %s\n", why);
        return -1;
    }
    return 0;
}

static int teardown(void **state) {
    (void)state;
    if (!disnet_multicast) return 0;
    mover_app_release(&app);
    char cmd[400];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    return system(cmd) == 0 ? 0 : -1;
}

static const char error_type[] = "\"type\":\"error\"";

static void send_msg(const char *msg) {
    mover_replies r = {0};
    mover_handle_client(&app, 1, mono_ns(), (const unsigned char *)msg, strlen(msg), false, &r);
    for (size_t i = 0; i < r.n; i++)
        if (!r.items[i].binary && memmem(r.items[i].data, r.items[i].len, error_type, sizeof error_type - 1))
            fail_msg("%s: %.*s", msg, (int)r.items[i].len, (const char *)r.items[i].data);
    mover_replies_free(&r);
}

/* One tick of the drive's clock; the last state frame it sent (malloc'd, or NULL). */
static unsigned char *tick(size_t *len) {
    mover_replies r = {0};
    mover_tick_drive(&app, mono_ns(), &r);
    unsigned char *frame = NULL;
    for (size_t i = 0; i < r.n; i++)
        if (r.items[i].binary && r.items[i].len >= 64 && memcmp(r.items[i].data, "OFST", 4) == 0) {
            free(frame);
            frame = malloc(r.items[i].len);
            memcpy(frame, r.items[i].data, r.items[i].len);
            *len = r.items[i].len;
        }
    mover_replies_free(&r);
    return frame;
}

/* ---- the remote entity: a thread sending a tank's PDUs ---- */

typedef struct sender {
    pthread_t thread;
    atomic_bool stop;
    double world[3]; /* where it is, the drive's world frame */
    npsoff_dis_frame *frame;
    int sent;
} sender;

static void *sender_main(void *arg) {
    sender *s = arg;
    npsoff_dis_socket *sock = open_group(true);
    npsoff_dis_local_def ld = npsoff_dis_local_default_def();
    ld.id = (npsoff_dis_entity_id){9, 9, 1};
    ld.force = 2;
    ld.type = (npsoff_dis_entity_type){1, 1, 225, 1, 1, 0, 0}; /* a US tank: land platform */
    ld.marking = "TANK";
    ld.algorithm = NPSOFF_DIS_DR_STATIC;
    ld.timing.heartbeat = 0.05; /* 20 a second, so the test need not wait */
    npsoff_dis_local l;
    npsoff_dis_local_init(&l, &ld);
    double start = wall();
    while (!atomic_load(&s->stop)) {
        double now = wall();
        npsoff_dis_truth tr;
        memset(&tr, 0, sizeof tr);
        npsoff_dis_world_to_geocentric(s->frame, s->world, tr.position);
        double q[4] = {1, 0, 0, 0};
        npsoff_dis_quat_to_geocentric(s->frame, q, tr.orientation);
        uint8_t buf[NPSOFF_DIS_ENTITY_STATE_SIZE];
        size_t n = 0;
        if (npsoff_dis_local_update(&l, now - start, npsoff_dis_timestamp(now, true), &tr, buf, &n) !=
            NPSOFF_DIS_SEND_NONE) {
            npsoff_dis_socket_send(sock, buf, n);
            s->sent++;
        }
        usleep(10000);
    }
    npsoff_dis_socket_close(sock);
    return NULL;
}

static void sender_start(sender *s, const double world[3]) {
    memset(s, 0, sizeof *s);
    memcpy(s->world, world, sizeof s->world);
    npsoff_dis_geodetic o = {36.6, -121.9, 0};
    assert_int_equal(npsoff_dis_frame_create(&o, &s->frame, NULL, 0), NPSOFF_OK);
    atomic_store(&s->stop, false);
    assert_int_equal(pthread_create(&s->thread, NULL, sender_main, s), 0);
}

static void sender_stop(sender *s) {
    atomic_store(&s->stop, true);
    pthread_join(s->thread, NULL);
    npsoff_dis_frame_destroy(s->frame);
}

/* The ghosts of a state frame: its last section, a count and 104 bytes each. */
typedef struct frame_ghost {
    uint32_t id[3], force;
    uint8_t type[8];
    char marking[12];
    float extent[3];
    double position[3], quaternion[4];
} frame_ghost;

static size_t frame_ghosts(const unsigned char *f, size_t len, frame_ghost *out, size_t cap) {
    uint32_t version;
    memcpy(&version, f + 4, 4);
    assert_int_equal(version, 2);
    for (size_t n = 0; n <= cap && 8 + 104 * n <= len; n++) {
        uint32_t count;
        memcpy(&count, f + len - 8 - 104 * n, 4);
        if (count != n) continue;
        const unsigned char *p = f + len - 104 * n;
        for (size_t k = 0; k < n; k++, p += 104) {
            memcpy(out[k].id, p, 12);
            memcpy(&out[k].force, p + 12, 4);
            memcpy(out[k].type, p + 16, 8);
            memcpy(out[k].marking, p + 24, 12);
            memcpy(out[k].extent, p + 36, 12);
            memcpy(out[k].position, p + 48, 24);
            memcpy(out[k].quaternion, p + 72, 32);
        }
        return n;
    }
    fail_msg("no ghost section at the end of a state frame of %zu bytes", len);
    return 0;
}

/* Ticks until a frame shows `want` ghosts (at most 10 s); the last frame. */
static unsigned char *frame_with(size_t want, size_t *len, frame_ghost *g) {
    for (int i = 0; i < 1000; i++) {
        unsigned char *f = tick(len);
        if (f) {
            if (frame_ghosts(f, *len, g, 4) == want) return f;
            free(f);
        }
        usleep(10000);
    }
    fail_msg("no state frame with %zu ghosts in 10 s:\n%s", want, log_text);
    return NULL;
}

static void test_ghost_in_frames(void **state) {
    (void)state;
    if (!disnet_multicast) skip();
    mover_drive *d = app.drive;
    send_msg("{\"type\":\"subscribe\",\"rate\":60}");
    /* 40 m north and 10 m up of the jet's start, turned as the world */
    double at[3] = {40, 10, 0};
    sender s;
    sender_start(&s, at);
    size_t len;
    frame_ghost g[4];
    unsigned char *f = frame_with(1, &len, g);
    assert_int_equal(g[0].id[0], 9);
    assert_int_equal(g[0].id[1], 9);
    assert_int_equal(g[0].id[2], 1);
    assert_int_equal(g[0].force, 2);
    assert_memory_equal(g[0].type, ((uint8_t[8]){1, 1, 225, 0, 1, 1, 0, 0}), 8);
    assert_string_equal(g[0].marking, "TANK");
    /* a land platform's stand-in box (docs/dis.md, "Ghosts"): 7 x 3 x 3.5 m */
    assert_near(g[0].extent[0], 7, 1e-6);
    assert_near(g[0].extent[1], 3, 1e-6);
    assert_near(g[0].extent[2], 3.5, 1e-6);
    /* Where it was sent from: geocentric float64 and back through PROJ's frame. */
    for (int k = 0; k < 3; k++)
        assert_near(g[0].position[k], at[k], 1e-6);
    assert_near(fabs(g[0].quaternion[0]), 1, 1e-6);
    free(f);
    /* The ghost is an object of the drive's environment: kinematic, with a box to collide with. */
    assert_int_equal(d->nghosts, 1);
    assert_true(npsoff_object_flags_get(d->env, d->ghosts[0].id) & NPSOFF_OBJECT_KINEMATIC);
    npsoff_collision_def c;
    assert_int_equal(npsoff_object_get_collision(d->env, d->ghosts[0].id, &c), NPSOFF_OK);
    assert_int_equal(c.shape, NPSOFF_SHAPE_BOX);
    assert_near(c.half_extent[0], 3.5, 1e-12);
    assert_near(c.half_extent[1], 1.5, 1e-12);
    assert_near(c.half_extent[2], 1.75, 1e-12);
    /* A reset builds a new environment: the ghost is made again in it. */
    send_msg("{\"type\":\"reset\"}");
    assert_int_equal(d->nghosts, 0);
    f = frame_with(1, &len, g);
    assert_string_equal(g[0].marking, "TANK");
    free(f);
    assert_int_equal(d->nghosts, 1);
    assert_true(npsoff_object_valid(d->env, d->ghosts[0].id));
    /* Silent for its timeout (2.4 x the 1 s heartbeat the session was given): it goes.  The
     * session's clock is the wall clock, so the test waits for it. */
    sender_stop(&s);
    assert_true(s.sent >= 1);
    f = frame_with(0, &len, g);
    free(f);
    assert_int_equal(d->nghosts, 0);
    send_msg("{\"type\":\"unsubscribe\"}");
}

/* The last Entity State PDU of entity 1:1:1 the socket has heard within ms. */
static bool last_pdu(npsoff_dis_socket *rx, int ms, npsoff_dis_entity_state *out, uint8_t *bytes) {
    bool got = false;
    double until = wall() + ms * 1e-3;
    while (wall() < until) {
        struct pollfd p = {npsoff_dis_socket_fd(rx), POLLIN, 0};
        poll(&p, 1, 10);
        npsoff_dis_datagram dg[64];
        size_t n = 0;
        assert_int_equal(npsoff_dis_socket_receive(rx, dg, 64, &n), NPSOFF_OK);
        for (size_t i = 0; i < n; i++) {
            npsoff_dis_entity_state es;
            if (npsoff_dis_decode_entity_state(dg[i].bytes, dg[i].size, &es) != NPSOFF_DIS_OK ||
                es.id.site != 1)
                continue;
            *out = es;
            memcpy(bytes, dg[i].bytes, dg[i].size);
            out->vp = NULL;
            got = true;
        }
        if (got && n == 0) break;
    }
    return got;
}

/* A PDU against the driven object's state now: its origin (to a micrometre: float64 through
 * PROJ's frame), orientation (float32 angles), velocity (float32; exactly 0 while still). */
static void check_pdu(const npsoff_dis_entity_state *es, const mover_drive *d, bool still) {
    const npsoff_dis_frame *fr = npsoff_dis_session_frame(mover_dis_session(&app));
    assert_int_equal(es->id.application, 1);
    assert_int_equal(es->id.entity, 1);
    assert_string_equal(es->marking, "jet");
    assert_int_equal(es->type.kind, 1); /* the jet's dis_entity_type 1 2 225 1 0 0 0 */
    assert_int_equal(es->type.domain, 2);
    assert_int_equal(es->type.country, 225);
    assert_int_equal(es->dr_algorithm, NPSOFF_DIS_DR_RVW);
    npsoff_object_id id = d->objects[0].id;
    double w[3], p[3];
    npsoff_dis_geocentric_to_world(fr, es->location, w);
    assert_int_equal(npsoff_object_get(d->env, id, NPSOFF_POSITION, p), NPSOFF_OK);
    for (int k = 0; k < 3; k++)
        assert_near(w[k], p[k], 1e-6);
    double e[3] = {es->orientation[0], es->orientation[1], es->orientation[2]}, r[9], q[4], qo[4];
    npsoff_dis_euler_to_matrix(e, r);
    npsoff_dis_geocentric_to_quat(fr, r, q);
    npsoff_object_get_quaternion(d->env, id, qo);
    double dot = fabs(q[0] * qo[0] + q[1] * qo[1] + q[2] * qo[2] + q[3] * qo[3]);
    assert_true(2 * acos(fmin(1, dot)) < 1e-5); /* float32 angles */
    double ecef[3] = {es->velocity[0], es->velocity[1], es->velocity[2]}, v[3];
    npsoff_dis_geocentric_vector_to_world(fr, ecef, v);
    if (still) {
        for (int k = 0; k < 3; k++) {
            assert_true(es->velocity[k] == 0);
            assert_true(es->dr_acceleration[k] == 0);
            assert_true(es->dr_angular_velocity[k] == 0);
        }
        return;
    }
    /* The origin's velocity: the centre of mass's plus omega x (origin - centre), world axes. */
    double vc[3], c[3], wo[3], m[16], ww[3], vo[3];
    npsoff_object_get(d->env, id, NPSOFF_WORLD_LINEAR_VELOCITY, vc);
    npsoff_object_get(d->env, id, NPSOFF_WORLD_CENTER_OF_MASS, c);
    npsoff_object_get(d->env, id, NPSOFF_ANGULAR_VELOCITY, wo);
    npsoff_object_matrix(d->env, id, m);
    for (int k = 0; k < 3; k++)
        ww[k] = m[k] * wo[0] + m[4 + k] * wo[1] + m[8 + k] * wo[2];
    double rel[3] = {p[0] - c[0], p[1] - c[1], p[2] - c[2]};
    vo[0] = vc[0] + ww[1] * rel[2] - ww[2] * rel[1];
    vo[1] = vc[1] + ww[2] * rel[0] - ww[0] * rel[2];
    vo[2] = vc[2] + ww[0] * rel[1] - ww[1] * rel[0];
    double speed = sqrt(vo[0] * vo[0] + vo[1] * vo[1] + vo[2] * vo[2]);
    assert_true(speed > 0.5); /* it is moving: the check below means something */
    for (int k = 0; k < 3; k++)
        assert_near(v[k], vo[k], 1e-5 * speed + 1e-6);
}

static void test_published_pdus(void **state) {
    (void)state;
    if (!disnet_multicast) skip();
    mover_drive *d = app.drive;
    npsoff_dis_socket *rx = open_group(false);
    send_msg("{\"type\":\"reset\"}");
    size_t len;
    free(tick(&len));
    npsoff_dis_entity_state es;
    uint8_t bytes[NPSOFF_DIS_MAX_PDU];
    assert_true(last_pdu(rx, 2000, &es, bytes));
    check_pdu(&es, d, true); /* at step 0, paused: where the file puts it, at rest */
    assert_non_null(strstr(log_text, "dis: entity 1:1:1 'jet', type 1:2:225:1:0:0:0 (the driven object)"));
    /* Playing: the PDU sent as it begins to move (at once: it was still) says where it is and
     * how fast it goes (the jet's 150 m/s). */
    send_msg("{\"type\":\"play\"}");
    free(tick(&len));
    assert_true(last_pdu(rx, 2000, &es, bytes));
    check_pdu(&es, d, false);
    /* Played on for 0.3 s: the receivers' dead reckoning (RVW) of a straight flight needs no new
     * PDU, and the drive took its steps. */
    usleep(300000);
    free(tick(&len));
    assert_true(d->step >= 20);
    /* Paused: at rest where it stopped, at once. */
    send_msg("{\"type\":\"pause\"}");
    free(tick(&len));
    assert_true(last_pdu(rx, 2000, &es, bytes));
    check_pdu(&es, d, true);
    /* Another tick, paused: nothing new is due (within the heartbeat, no drift). */
    free(tick(&len));
    assert_false(last_pdu(rx, 200, &es, bytes));
    npsoff_dis_socket_close(rx);
}

int main(int argc, char **argv) {
    (void)argc;
    (void)argv;
    disnet_init();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ghost_in_frames),
        cmocka_unit_test(test_published_pdus),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
