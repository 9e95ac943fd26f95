/* test_dis_net.c - the DIS receiver side and the wire: the remote-entity table (exercises, our own
 * echo, duplicates, reordering, a full table, timeouts, an index that survives thousands of
 * comings and goings), ghosts in an environment, detonations and their magnitude rule, UDP
 * sockets (unicast, multicast with and without loopback, broadcast, in a network namespace of the
 * test's own), areas of interest, the log gate, and two sessions exchanging an object. */
#define _GNU_SOURCE
#include <math.h>
#include <poll.h>
#include <time.h>

#include "disnet.h"
#include "testutil.h"

#include "npsoff/dis.h"
#include "npsoff/runtime.h"

static const double PI = 3.14159265358979323846;

static npsoff_dis_entity_state pdu(uint16_t site, uint16_t app, uint16_t entity, double t) {
    npsoff_dis_entity_state es;
    memset(&es, 0, sizeof es);
    es.header.version = 7;
    es.header.exercise = 1;
    es.header.timestamp = npsoff_dis_timestamp(t, false);
    es.id = (npsoff_dis_entity_id){site, app, entity};
    es.type = (npsoff_dis_entity_type){1, 2, 225, 1, 1, 0, 0};
    es.location[0] = 6378137.0 + entity;
    es.velocity[1] = 10;
    es.dr_algorithm = NPSOFF_DIS_DR_FPW;
    double e[3] = {0, -PI / 2, 0};
    es.orientation[1] = (float)e[1];
    npsoff_dis_marking_set(&es, "R");
    return es;
}

static size_t encode(const npsoff_dis_entity_state *es, uint8_t *buf) {
    size_t n = 0;
    assert_int_equal(npsoff_dis_encode_entity_state(es, buf, NPSOFF_DIS_MAX_PDU, &n), NPSOFF_OK);
    return n;
}

static npsoff_dis_table *table_of(size_t capacity) {
    npsoff_dis_table_def d = npsoff_dis_table_default_def();
    d.capacity = capacity;
    d.own_site = 9, d.own_application = 9;
    npsoff_dis_table *t;
    assert_int_equal(npsoff_dis_table_create(&d, &t), NPSOFF_OK);
    return t;
}

static void test_table_filters(void **state) {
    (void)state;
    npsoff_dis_table *t = table_of(2);
    uint8_t b[NPSOFF_DIS_MAX_PDU];
    npsoff_dis_entity_state es = pdu(1, 1, 1, 10);
    size_t n = encode(&es, b);
    assert_int_equal(npsoff_dis_table_receive(t, b, n, 10, NULL, NULL), NPSOFF_DIS_OK);
    assert_int_equal(npsoff_dis_table_receive(t, b, n, 10.1, NULL, NULL), NPSOFF_DIS_OK); /* duplicate */
    es = pdu(1, 1, 1, 9.5);                                                               /* reordered */
    n = encode(&es, b);
    assert_int_equal(npsoff_dis_table_receive(t, b, n, 10.2, NULL, NULL), NPSOFF_DIS_OK);
    es = pdu(1, 1, 1, 11);
    n = encode(&es, b);
    assert_int_equal(npsoff_dis_table_receive(t, b, n, 11, NULL, NULL), NPSOFF_DIS_OK);
    es = pdu(9, 9, 1, 11); /* ours, heard back */
    n = encode(&es, b);
    assert_int_equal(npsoff_dis_table_receive(t, b, n, 11, NULL, NULL), NPSOFF_DIS_OK);
    es = pdu(1, 1, 2, 11);
    es.header.exercise = 2;
    n = encode(&es, b);
    assert_int_equal(npsoff_dis_table_receive(t, b, n, 11, NULL, NULL), NPSOFF_DIS_OK);
    es = pdu(1, 1, 2, 11);
    n = encode(&es, b);
    assert_int_equal(npsoff_dis_table_receive(t, b, n, 11, NULL, NULL), NPSOFF_DIS_OK);
    es = pdu(1, 1, 3, 11); /* the table holds two */
    n = encode(&es, b);
    assert_int_equal(npsoff_dis_table_receive(t, b, n, 11, NULL, NULL), NPSOFF_DIS_OK);
    b[9] = 100; /* malformed: a length past the datagram */
    assert_int_equal(npsoff_dis_table_receive(t, b, 99, 11, NULL, NULL), NPSOFF_DIS_BAD_LENGTH);
    npsoff_dis_counts c;
    npsoff_dis_table_counts(t, &c);
    assert_int_equal(c.datagrams, 9);
    assert_int_equal(c.accepted, 3);
    assert_int_equal(c.duplicates, 1);
    assert_int_equal(c.stale, 1);
    assert_int_equal(c.own, 1);
    assert_int_equal(c.other_exercise, 1);
    assert_int_equal(c.full, 1);
    assert_int_equal(c.rejected[NPSOFF_DIS_BAD_LENGTH], 1);
    assert_int_equal(c.rejected_total, 1);
    assert_int_equal(npsoff_dis_table_count(t), 2);
    const npsoff_dis_remote *r = npsoff_dis_table_find(t, (npsoff_dis_entity_id){1, 1, 1});
    assert_non_null(r);
    assert_int_equal(r->pdus, 2);
    assert_string_equal(r->marking, "R");
    /* Dead reckoned from its arrival (a relative timestamp): 10 m/s along +Y for 2 s. */
    npsoff_dis_motion m;
    npsoff_dis_remote_at(r, 13, &m);
    assert_true(fabs(m.position[1] - 20) < 1e-9);
    assert_null(npsoff_dis_table_find(t, (npsoff_dis_entity_id){1, 1, 3}));
    /* A sender that started again (timestamps older than the last by more than the timeout,
     * 12 s) is heard. */
    es = pdu(1, 1, 1, 30);
    n = encode(&es, b);
    assert_int_equal(npsoff_dis_table_receive(t, b, n, 12, NULL, NULL), NPSOFF_DIS_OK);
    es = pdu(1, 1, 1, 0.5);
    n = encode(&es, b);
    assert_int_equal(npsoff_dis_table_receive(t, b, n, 12.5, NULL, NULL), NPSOFF_DIS_OK);
    assert_int_equal(npsoff_dis_table_find(t, (npsoff_dis_entity_id){1, 1, 1})->pdus, 4);
    npsoff_dis_table_destroy(t);
}

static void count_gone(const npsoff_dis_remote *r, void *user) {
    (void)r;
    ++*(int *)user;
}

static void test_table_timeout_and_churn(void **state) {
    (void)state;
    npsoff_dis_table *t = table_of(1000);
    uint8_t b[NPSOFF_DIS_MAX_PDU];
    /* Heartbeat 5 s x 2.4: gone after 12 s of silence, not before. */
    npsoff_dis_entity_state es = pdu(1, 1, 1, 0);
    size_t n = encode(&es, b);
    assert_int_equal(npsoff_dis_table_receive(t, b, n, 100, NULL, NULL), NPSOFF_DIS_OK);
    int gone = 0;
    assert_int_equal(npsoff_dis_table_expire(t, 111.9, count_gone, &gone), 0);
    assert_int_equal(npsoff_dis_table_expire(t, 112.1, count_gone, &gone), 1);
    assert_int_equal(gone, 1);
    assert_int_equal(npsoff_dis_table_count(t), 0);
    /* Thousands of entities come and go: every one present is found, every one gone is not. */
    unsigned seed = 7;
    bool present[3000] = {false};
    double when[3000] = {0};
    for (int round = 0; round < 20000; round++) {
        seed = seed * 1103515245u + 12345u;
        uint16_t e = (uint16_t)(1 + (seed >> 8) % 3000);
        double now = round * 0.01;
        es = pdu(2, 3, e, now);
        n = encode(&es, b);
        npsoff_dis_table_receive(t, b, n, now, NULL, NULL);
        if (npsoff_dis_table_count(t) <= 1000 && npsoff_dis_table_find(t, es.id))
            present[e - 1] = true, when[e - 1] = now;
        if (round % 500 == 0) {
            npsoff_dis_table_expire(t, now, NULL, NULL);
            for (int k = 0; k < 3000; k++)
                if (present[k] && now - when[k] > 12) present[k] = false;
        }
    }
    size_t live = 0;
    for (int k = 0; k < 3000; k++) {
        const npsoff_dis_remote *r =
            npsoff_dis_table_find(t, (npsoff_dis_entity_id){2, 3, (uint16_t)(k + 1)});
        assert_true((r != NULL) == present[k]);
        live += present[k];
    }
    assert_int_equal(npsoff_dis_table_count(t), live);
    size_t cursor = 0, seen = 0;
    while (npsoff_dis_table_next(t, &cursor))
        seen++;
    assert_int_equal(seen, live);
    npsoff_dis_table_destroy(t);
}

static npsoff_dis_frame *frame0(void) {
    npsoff_dis_geodetic o = {0, 0, 0};
    npsoff_dis_frame *f;
    assert_int_equal(npsoff_dis_frame_create(&o, &f, NULL, 0), NPSOFF_OK);
    return f;
}

static void test_ghosts(void **state) {
    (void)state;
    npsoff_dis_frame *f = frame0();
    npsoff_dis_table *t = table_of(10);
    npsoff_env *env;
    assert_int_equal(npsoff_env_create(NULL, &env), NPSOFF_OK);
    npsoff_global_def g = npsoff_global_default_def();
    assert_int_equal(npsoff_env_add_global(env, &g, NULL), NPSOFF_OK);
    /* An entity 100 m north of the origin, 50 m up, heading east at 20 m/s. */
    double w[3] = {100, 50, 0}, ecef[3], v[3] = {0, 0, 20}, ve[3];
    npsoff_dis_world_to_geocentric(f, w, ecef);
    npsoff_dis_world_vector_to_geocentric(f, v, ve);
    double q[4], r[9], e[3], ypr[3] = {0, -PI / 2, 0};
    npsoff_quat_from_euler(ypr, q);
    npsoff_dis_quat_to_geocentric(f, q, r);
    npsoff_dis_matrix_to_euler(r, e);
    npsoff_dis_entity_state es = pdu(1, 1, 5, 0);
    for (int k = 0; k < 3; k++) {
        es.location[k] = ecef[k];
        es.velocity[k] = (float)ve[k];
        es.orientation[k] = (float)e[k];
    }
    npsoff_dis_marking_set(&es, "BANDIT");
    uint8_t b[NPSOFF_DIS_MAX_PDU];
    size_t n = encode(&es, b);
    assert_int_equal(npsoff_dis_table_receive(t, b, n, 0, NULL, NULL), NPSOFF_DIS_OK);
    assert_int_equal(npsoff_dis_ghosts_sync(t, env, f, 0, NULL, 0), NPSOFF_OK);
    npsoff_object_id id = npsoff_env_find_object(env, "BANDIT");
    assert_false(npsoff_object_is_null(id));
    assert_true(npsoff_object_flags_get(env, id) & NPSOFF_OBJECT_KINEMATIC);
    /* Gravity does not pull it; dead reckoning moves it 20 m east in 1 s. */
    for (int k = 0; k < 100; k++)
        assert_int_equal(npsoff_env_step(env, 0.01), NPSOFF_OK);
    assert_int_equal(npsoff_dis_ghosts_sync(t, env, f, 1.0, NULL, 0), NPSOFF_OK);
    npsoff_object_state s;
    assert_int_equal(npsoff_object_get_state(env, id, &s), NPSOFF_OK);
    assert_true(fabs(s.position[0] - 100) < 1e-3 && fabs(s.position[1] - 50) < 1e-3 &&
                fabs(s.position[2] - 20) < 1e-3);
    assert_true(fabs(s.linear_velocity[2] - 20) < 1e-4);
    double got[3];
    npsoff_euler_from_quat(s.orientation, got);
    assert_true(fabs(got[1] + PI / 2) < 1e-6);
    /* The stand-in of an air platform: 15 x 5 x 10 m. */
    double radius, lat, lon, vert;
    assert_int_equal(npsoff_object_bounds(env, id, &radius, &lat, &lon, &vert), NPSOFF_OK);
    assert_true(lon == 15 && vert == 5 && lat == 10);
    /* Silent for its timeout, it goes, and its ghost with it. */
    npsoff_dis_table_expire(t, 13, NULL, NULL);
    npsoff_dis_ghost_remove(env, &(npsoff_dis_remote){.ghost = id});
    assert_false(npsoff_object_valid(env, id));
    /* A registered model's extents instead. */
    npsoff_dis_ghost_model m = {{1, 2, 225, 1, 0, 0, 0}, NULL, {20, 6, 14}};
    assert_int_equal(npsoff_dis_table_receive(t, b, n, 20, NULL, NULL), NPSOFF_DIS_OK);
    assert_int_equal(npsoff_dis_ghosts_sync(t, env, f, 20, &m, 1), NPSOFF_OK);
    id = npsoff_env_find_object(env, "BANDIT");
    assert_int_equal(npsoff_object_bounds(env, id, &radius, &lat, &lon, &vert), NPSOFF_OK);
    assert_true(lon == 20 && lat == 14);
    npsoff_env_destroy(env);
    npsoff_dis_table_destroy(t);
    npsoff_dis_frame_destroy(f);
}

static void test_detonation_rule(void **state) {
    (void)state;
    /* Kinney and Graham's overpressure at 1 m/kg^(1/3) is 9.956 atmospheres (their eq. 6-2 worked
     * by hand: 808 (1 + (1/4.5)^2) / sqrt((1 + (1/0.048)^2)(1 + (1/0.32)^2)(1 + (1/1.35)^2))). */
    double k = npsoff_dis_kinney_graham(1);
    assert_true(fabs(k / 101325 - 9.9560) < 5e-4);
    /* Far away it falls off as 1/z^3 or so, near it saturates: monotone. */
    for (double z = 0.1; z < 100; z *= 1.3)
        assert_true(npsoff_dis_kinney_graham(z * 1.3) < npsoff_dis_kinney_graham(z));
    /* 8 kg of TNT is 4 K; the rule inverts. */
    assert_true(fabs(npsoff_dis_blast_magnitude(8) - 4 * k) < 1e-6 * k);
    assert_true(fabs(npsoff_dis_blast_tnt(npsoff_dis_blast_magnitude(250)) - 250) < 1e-9);
    assert_true(npsoff_dis_blast_magnitude(-1) == 0 && npsoff_dis_blast_tnt(0) == 0);

    npsoff_dis_frame *f = frame0();
    npsoff_env *env;
    assert_int_equal(npsoff_env_create(NULL, &env), NPSOFF_OK);
    npsoff_object_def d = npsoff_object_default_def();
    d.bounding_radius = 2;
    npsoff_object_id id;
    assert_int_equal(npsoff_env_add_object(env, &d, &id), NPSOFF_OK);
    npsoff_dis_detonation det;
    memset(&det, 0, sizeof det);
    det.header.version = 7;
    det.header.status = NPSOFF_DIS_DETONATION_EXPLOSION << 4;
    det.explosive_force = 10;
    double w[3] = {101, 0, 0};
    npsoff_dis_world_to_geocentric(f, w, det.location);
    npsoff_dis_blast_def bd = npsoff_dis_blast_default_def();
    bool fired = true;
    npsoff_deform_stats ds;
    assert_int_equal(npsoff_dis_detonate(env, f, &det, &bd, &fired, NULL), NPSOFF_OK);
    assert_true(fired); /* 101 m: within 100 m of its 2 m sphere */
    npsoff_env_deform_stats_get(env, &ds);
    assert_int_equal(ds.explosions, 1);
    w[0] = 103;
    npsoff_dis_world_to_geocentric(f, w, det.location);
    assert_int_equal(npsoff_dis_detonate(env, f, &det, &bd, &fired, NULL), NPSOFF_OK);
    assert_false(fired);
    /* Ghosts are not local objects: a blast next to one does not fire. */
    assert_int_equal(npsoff_object_set_kinematic(env, id, true), NPSOFF_OK);
    w[0] = 0;
    npsoff_dis_world_to_geocentric(f, w, det.location);
    assert_int_equal(npsoff_dis_detonate(env, f, &det, &bd, &fired, NULL), NPSOFF_OK);
    assert_false(fired);
    npsoff_env_destroy(env);
    npsoff_dis_frame_destroy(f);
}

/* ---- sockets ---- */

static npsoff_dis_socket *open_socket(const char *address, unsigned port, bool send_only, bool no_loop) {
    npsoff_dis_socket_def d = npsoff_dis_socket_default_def();
    d.address = address;
    d.port = (uint16_t)port;
    d.send_only = send_only;
    d.no_loopback = no_loop;
    if (disnet_private && IN_MULTICAST(ntohl(inet_addr(address)))) d.interface = "127.0.0.1";
    npsoff_dis_socket *s = NULL;
    char msg[256];
    npsoff_status st = npsoff_dis_socket_open(&d, &s, msg, sizeof msg);
    if (st != NPSOFF_OK) fail_msg("socket %s:%u: %s", address, port, msg);
    return s;
}

/* Waits up to ms for a datagram; returns how many arrived. */
static size_t receive_within(npsoff_dis_socket *s, npsoff_dis_datagram *dg, int ms) {
    struct pollfd p = {npsoff_dis_socket_fd(s), POLLIN, 0};
    if (poll(&p, 1, ms) <= 0) return 0;
    size_t n = 0;
    assert_int_equal(npsoff_dis_socket_receive(s, dg, 64, &n), NPSOFF_OK);
    return n;
}

static void test_unicast(void **state) {
    (void)state;
    unsigned port = disnet_port(1);
    npsoff_dis_socket *rx = open_socket("127.0.0.1", port, false, false);
    npsoff_dis_socket *tx = open_socket("127.0.0.1", port, true, false);
    uint8_t b[NPSOFF_DIS_MAX_PDU];
    npsoff_dis_entity_state es = pdu(1, 2, 3, 1);
    size_t n = encode(&es, b);
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    double before = (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
    assert_int_equal(npsoff_dis_socket_send(tx, b, n), NPSOFF_OK);
    npsoff_dis_datagram dg[64];
    assert_int_equal(receive_within(rx, dg, 2000), 1);
    assert_int_equal(dg[0].size, n);
    assert_memory_equal(dg[0].bytes, b, n);
    assert_false(dg[0].truncated);
    assert_int_equal(dg[0].from_address, 0x7F000001u);
    /* The kernel's arrival time, on the wall clock. */
    assert_true(dg[0].received >= before - 0.001 && dg[0].received < before + 5);
    /* Nothing more waits: a receive returns at once with none. */
    size_t k = 9;
    assert_int_equal(npsoff_dis_socket_receive(rx, dg, 64, &k), NPSOFF_OK);
    assert_int_equal(k, 0);
    assert_int_equal(npsoff_dis_socket_kernel_drops(rx), 0);
    npsoff_dis_socket_close(tx);
    npsoff_dis_socket_close(rx);
    /* Addresses. */
    char buf[64], msg[128];
    npsoff_dis_socket_def d = npsoff_dis_socket_default_def();
    assert_int_equal(npsoff_dis_parse_address("239.1.2.3:3001", buf, sizeof buf, &d, msg, sizeof msg),
                     NPSOFF_OK);
    assert_string_equal(d.address, "239.1.2.3");
    assert_int_equal(d.port, 3001);
    assert_int_equal(npsoff_dis_parse_address("10.0.0.1", buf, sizeof buf, &d, msg, sizeof msg), NPSOFF_OK);
    assert_int_equal(d.port, 3000);
    assert_int_equal(npsoff_dis_parse_address("10.0.0:3000", buf, sizeof buf, &d, msg, sizeof msg),
                     NPSOFF_ERR_ARGUMENT);
    assert_non_null(strstr(msg, "not an IPv4 address"));
    assert_int_equal(npsoff_dis_parse_address("10.0.0.1:70000", buf, sizeof buf, &d, msg, sizeof msg),
                     NPSOFF_ERR_ARGUMENT);
    assert_non_null(strstr(msg, "1 to 65535"));
    assert_int_equal(npsoff_dis_parse_address("10.0.0.1:", buf, sizeof buf, &d, msg, sizeof msg),
                     NPSOFF_ERR_ARGUMENT);
}

static void test_multicast(void **state) {
    (void)state;
    if (!disnet_multicast) skip();
    unsigned port = disnet_port(2);
    npsoff_dis_socket *a = open_socket("239.7.7.7", port, false, false);
    npsoff_dis_socket *b = open_socket("239.7.7.7", port, false, false);
    assert_true(npsoff_dis_socket_multicast(a));
    npsoff_dis_socket *tx = open_socket("239.7.7.7", port, true, false);
    uint8_t buf[NPSOFF_DIS_MAX_PDU];
    npsoff_dis_entity_state es = pdu(1, 2, 3, 1);
    size_t n = encode(&es, buf);
    assert_int_equal(npsoff_dis_socket_send(tx, buf, n), NPSOFF_OK);
    npsoff_dis_datagram dg[64];
    /* Both members of the group hear it. */
    assert_int_equal(receive_within(a, dg, 2000), 1);
    assert_memory_equal(dg[0].bytes, buf, n);
    assert_int_equal(receive_within(b, dg, 2000), 1);
    /* A sender without loopback opens (over lo, the only interface here, what it sends comes
     * back in as any interface's input would, so its effect is not seen in this namespace). */
    npsoff_dis_socket *quiet = open_socket("239.7.7.7", port, true, true);
    /* Areas of interest: another group, heard once joined. */
    npsoff_dis_aoi aoi = {0xEF010000u, 1000, 16};
    double here[3] = {2500, 0, -300};
    uint32_t g = npsoff_dis_aoi_group(&aoi, here);
    assert_int_equal(g, 0xEF010000u + 2 * 16 + 15);
    assert_int_equal(npsoff_dis_socket_join(a, g), NPSOFF_OK);
    assert_int_equal(npsoff_dis_socket_send_to(tx, g, buf, n), NPSOFF_OK);
    assert_int_equal(receive_within(a, dg, 2000), 1);
    assert_int_equal(receive_within(b, dg, 200), 0);
    assert_int_equal(npsoff_dis_socket_leave(a, g), NPSOFF_OK);
    assert_int_equal(npsoff_dis_socket_send_to(tx, g, buf, n), NPSOFF_OK);
    assert_int_equal(receive_within(a, dg, 200), 0);
    assert_int_equal(npsoff_dis_socket_join(a, 0x0A000001u), NPSOFF_ERR_ARGUMENT); /* not a group */
    uint32_t near[9];
    assert_int_equal(npsoff_dis_aoi_groups_near(&aoi, here, 1, near, 9), 9);
    npsoff_dis_socket_close(quiet);
    npsoff_dis_socket_close(tx);
    npsoff_dis_socket_close(b);
    npsoff_dis_socket_close(a);
}

static void test_broadcast(void **state) {
    (void)state;
    if (!disnet_broadcast()) skip();
    unsigned port = disnet_port(3);
    npsoff_dis_socket *a = open_socket("10.77.0.255", port, false, false);
    npsoff_dis_socket *b = open_socket("10.77.0.255", port, false, false);
    npsoff_dis_socket *tx = open_socket("10.77.0.255", port, true, false);
    uint8_t buf[NPSOFF_DIS_MAX_PDU];
    npsoff_dis_entity_state es = pdu(1, 2, 3, 1);
    size_t n = encode(&es, buf);
    assert_int_equal(npsoff_dis_socket_send(tx, buf, n), NPSOFF_OK);
    npsoff_dis_datagram dg[64];
    assert_int_equal(receive_within(a, dg, 2000), 1);
    assert_int_equal(receive_within(b, dg, 2000), 1);
    assert_memory_equal(dg[0].bytes, buf, n);
    npsoff_dis_socket_close(tx);
    npsoff_dis_socket_close(b);
    npsoff_dis_socket_close(a);
}

static void test_socket_errors(void **state) {
    (void)state;
    npsoff_dis_socket_def d = npsoff_dis_socket_default_def();
    npsoff_dis_socket *s = NULL;
    char msg[256] = "";
    d.address = "nonsense";
    assert_int_equal(npsoff_dis_socket_open(&d, &s, msg, sizeof msg), NPSOFF_ERR_ARGUMENT);
    assert_null(s);
    d.address = "192.0.2.77"; /* TEST-NET-1: no address of this host, so it cannot be bound */
    d.port = (uint16_t)disnet_port(4);
    d.interface = "192.0.2.77";
    d.address = "239.9.9.9";
    assert_int_equal(npsoff_dis_socket_open(&d, &s, msg, sizeof msg), NPSOFF_ERR_IO);
    assert_non_null(strstr(msg, "192.0.2.77"));
    d.interface = NULL;
    d.ttl = 300;
    assert_int_equal(npsoff_dis_socket_open(&d, &s, msg, sizeof msg), NPSOFF_ERR_ARGUMENT);
}

static void test_gate(void **state) {
    (void)state;
    npsoff_dis_gate g;
    npsoff_dis_gate_init(&g, 10, 3);
    uint64_t held = 99;
    int passed = 0;
    for (int i = 0; i < 100; i++)
        passed += npsoff_dis_gate_pass(&g, 1.0 + i * 0.01, &held);
    assert_int_equal(passed, 3);
    /* The next window lets one through and says how many were held back. */
    assert_true(npsoff_dis_gate_pass(&g, 12, &held));
    assert_int_equal(held, 97);
}

/* Two sessions: one publishes a moving object, the other hears it and ghosts it at the same
 * place of the same world frame. */
static void test_sessions(void **state) {
    (void)state;
    unsigned port = disnet_port(5);
    npsoff_dis_def da = npsoff_dis_default_def(), db = npsoff_dis_default_def();
    da.socket.address = db.socket.address = "127.0.0.1";
    da.socket.port = db.socket.port = (uint16_t)port;
    da.socket.send_only = true;
    da.origin = db.origin = (npsoff_dis_geodetic){36.6, -121.9, 10};
    db.site = 2;
    npsoff_dis_session *a, *b;
    char msg[256];
    assert_int_equal(npsoff_dis_session_create(&db, &b, msg, sizeof msg), NPSOFF_OK);
    assert_int_equal(npsoff_dis_session_create(&da, &a, msg, sizeof msg), NPSOFF_OK);
    npsoff_env *ea, *eb;
    assert_int_equal(npsoff_env_create(NULL, &ea), NPSOFF_OK);
    assert_int_equal(npsoff_env_create(NULL, &eb), NPSOFF_OK);
    npsoff_object_def d = npsoff_object_default_def();
    d.name = "jet";
    d.linear_velocity[0] = 150;
    d.position[1] = 1000;
    npsoff_object_id jet;
    assert_int_equal(npsoff_env_add_object(ea, &d, &jet), NPSOFF_OK);
    npsoff_dis_entity_type air = {1, 2, 225, 1, 1, 0, 0};
    npsoff_dis_entity_id id;
    assert_int_equal(npsoff_dis_session_publish(a, ea, jet, 0, &air, NULL, &id), NPSOFF_OK);
    assert_int_equal(id.site, 1);
    assert_int_equal(id.entity, 1);
    npsoff_dis_poll_report ra, rb;
    double t = 0;
    size_t sent = 0;
    for (int k = 0; k <= 300; k++) {
        t = k * 0.01;
        if (k) assert_int_equal(npsoff_env_step(ea, 0.01), NPSOFF_OK);
        assert_int_equal(npsoff_dis_session_poll(a, ea, t, NULL, NULL, &ra), NPSOFF_OK);
        sent += ra.sent;
        struct pollfd p = {npsoff_dis_socket_fd(npsoff_dis_session_socket(b)), POLLIN, 0};
        if (ra.sent) poll(&p, 1, 1000);
        assert_int_equal(npsoff_dis_session_poll(b, eb, t, NULL, NULL, &rb), NPSOFF_OK);
    }
    /* Constant velocity with RVW: the first PDU and no other in 3 s. */
    assert_int_equal(sent, 1);
    assert_int_equal(npsoff_dis_session_local(a, 0)->pdus, 1);
    npsoff_object_id ghost = npsoff_env_find_object(eb, "jet");
    assert_false(npsoff_object_is_null(ghost));
    double pa[3], pb[3];
    assert_int_equal(npsoff_object_get(ea, jet, NPSOFF_POSITION, pa), NPSOFF_OK);
    assert_int_equal(npsoff_object_get(eb, ghost, NPSOFF_POSITION, pb), NPSOFF_OK);
    for (int k = 0; k < 3; k++)
        if (!(fabs(pa[k] - pb[k]) < 0.01)) fail_msg("axis %d: %.9g published, %.9g heard", k, pa[k], pb[k]);
    /* (The velocity travels as float32: 1e-5 m/s of rounding, 3e-5 m after 3 s.) */
    if (!(fabs(pb[0] - 450) < 0.01 && fabs(pb[1] - 1000) < 1e-4))
        fail_msg("heard at %.9g %.9g %.9g", pb[0], pb[1], pb[2]);
    npsoff_dis_counts c;
    npsoff_dis_table_counts(npsoff_dis_session_table(b), &c);
    assert_int_equal(c.accepted, 1);
    /* A detonation sent by a is heard by b, and fires next to b's own object. */
    npsoff_object_def local = npsoff_object_default_def();
    local.name = "target";
    local.position[0] = 455;
    local.position[1] = 1000;
    assert_int_equal(npsoff_env_add_object(eb, &local, NULL), NPSOFF_OK);
    double where[3] = {460, 1000, 0};
    assert_int_equal(npsoff_dis_session_send_detonation(a, t, where, npsoff_dis_blast_magnitude(5)),
                     NPSOFF_OK);
    struct pollfd p = {npsoff_dis_socket_fd(npsoff_dis_session_socket(b)), POLLIN, 0};
    poll(&p, 1, 1000);
    assert_int_equal(npsoff_dis_session_poll(b, eb, t, NULL, NULL, &rb), NPSOFF_OK);
    assert_int_equal(rb.detonations, 1);
    assert_int_equal(rb.explosions, 1);
    npsoff_deform_stats ds;
    npsoff_env_deform_stats_get(eb, &ds);
    assert_int_equal(ds.explosions, 1);
    /* Publishing one entity number twice is refused. */
    assert_int_equal(npsoff_dis_session_publish(a, ea, jet, 1, &air, NULL, NULL), NPSOFF_ERR_CONFLICT);
    npsoff_dis_session_destroy(a);
    npsoff_dis_session_destroy(b);
    npsoff_env_destroy(ea);
    npsoff_env_destroy(eb);
}

int main(void) {
    disnet_init();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_table_filters), cmocka_unit_test(test_table_timeout_and_churn),
        cmocka_unit_test(test_ghosts),        cmocka_unit_test(test_detonation_rule),
        cmocka_unit_test(test_unicast),       cmocka_unit_test(test_multicast),
        cmocka_unit_test(test_broadcast),     cmocka_unit_test(test_socket_errors),
        cmocka_unit_test(test_gate),          cmocka_unit_test(test_sessions),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
