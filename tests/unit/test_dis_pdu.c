/* test_dis_pdu.c - the DIS codec: a known Entity State PDU against its bytes written out by hand,
 * every field round-tripping, each reason a malformed PDU is rejected for, bundles, Detonation
 * PDUs with each descriptor, markings and timestamps. */
#include <math.h>
#include <stdint.h>

#include "testutil.h"

#include "npsoff/dis.h"

/* The bytes of an Entity State PDU, field by field (IEEE 1278.1-2012 7.2.2):
 * version 7, exercise 1, type 1, family 1, timestamp 0x12345679 (absolute), length 144, status 0;
 * entity 1:2:3, force 1 (friendly), no variable parameters; type 1:2:225:1:1:0:0 (a US air
 * platform), alternative type all 0; velocity (150, 0, -8.5) m/s; location (6378137, 0.5, -1.25)
 * m; orientation (0, -pi/2, 0.25) rad; appearance 0x00010000; dead reckoning RVW (4) with
 * acceleration (0, 0, 9.80665) and angular velocity (0, 0, 0.125); marking "JET 1" in ASCII;
 * capabilities 0. */
static const char known_hex[] = "07010101123456790090000000010002"
                                "00030100010200e10101000000000000"
                                "000000004316000000000000c1080000"
                                "415854a6400000003fe0000000000000"
                                "bff400000000000000000000bfc90fdb"
                                "3e800000000100000400000000000000"
                                "00000000000000000000000000000000"
                                "411ce80a00000000000000003e000000"
                                "014a4554203100000000000000000000";

static size_t unhex(const char *hex, uint8_t *out) {
    size_t n = strlen(hex) / 2;
    for (size_t i = 0; i < n; i++) {
        unsigned v;
        assert_int_equal(sscanf(hex + 2 * i, "%2x", &v), 1);
        out[i] = (uint8_t)v;
    }
    return n;
}

static npsoff_dis_entity_state known_state(void) {
    npsoff_dis_entity_state es;
    memset(&es, 0, sizeof es);
    es.header = (npsoff_dis_header){7, 1, 1, 1, 0x12345679u, 144, 0, 0};
    es.id = (npsoff_dis_entity_id){1, 2, 3};
    es.force = 1;
    es.type = (npsoff_dis_entity_type){1, 2, 225, 1, 1, 0, 0};
    es.velocity[0] = 150.0f, es.velocity[2] = -8.5f;
    es.location[0] = 6378137.0, es.location[1] = 0.5, es.location[2] = -1.25;
    es.orientation[1] = (float)-1.5707963267948966, es.orientation[2] = 0.25f;
    es.appearance = 0x00010000u;
    es.dr_algorithm = NPSOFF_DIS_DR_RVW;
    es.dr_acceleration[2] = 9.80665f;
    es.dr_angular_velocity[2] = 0.125f;
    npsoff_dis_marking_set(&es, "JET 1");
    return es;
}

static void test_known_vector(void **state) {
    (void)state;
    uint8_t bytes[256];
    size_t n = unhex(known_hex, bytes);
    assert_int_equal(n, 144);
    npsoff_dis_entity_state es;
    assert_int_equal(npsoff_dis_decode_entity_state(bytes, n, &es), NPSOFF_DIS_OK);
    assert_int_equal(es.header.version, 7);
    assert_int_equal(es.header.exercise, 1);
    assert_int_equal(es.header.timestamp, 0x12345679u);
    assert_true(npsoff_dis_timestamp_absolute(es.header.timestamp));
    assert_int_equal(es.header.length, 144);
    assert_int_equal(es.id.site, 1);
    assert_int_equal(es.id.application, 2);
    assert_int_equal(es.id.entity, 3);
    assert_int_equal(es.force, 1);
    assert_int_equal(es.nvp, 0);
    assert_null(es.vp);
    assert_int_equal(es.type.kind, 1);
    assert_int_equal(es.type.domain, 2);
    assert_int_equal(es.type.country, 225);
    assert_int_equal(es.type.category, 1);
    assert_int_equal(es.type.subcategory, 1);
    assert_true(es.velocity[0] == 150.0f && es.velocity[1] == 0.0f && es.velocity[2] == -8.5f);
    assert_true(es.location[0] == 6378137.0 && es.location[1] == 0.5 && es.location[2] == -1.25);
    assert_true(es.orientation[1] == (float)-1.5707963267948966 && es.orientation[2] == 0.25f);
    assert_int_equal(es.appearance, 0x00010000u);
    assert_int_equal(es.dr_algorithm, 4);
    assert_true(es.dr_acceleration[2] == 9.80665f && es.dr_angular_velocity[2] == 0.125f);
    assert_int_equal(es.marking_charset, 1);
    assert_string_equal(es.marking, "JET 1");
    assert_int_equal(es.capabilities, 0);

    /* And the struct written by hand encodes to exactly those bytes. */
    npsoff_dis_entity_state mine = known_state();
    uint8_t out[256];
    size_t w = 0;
    assert_int_equal(npsoff_dis_encode_entity_state(&mine, out, sizeof out, &w), NPSOFF_OK);
    assert_int_equal(w, 144);
    assert_memory_equal(out, bytes, 144);
}

/* A small deterministic generator (xorshift64*), so a failing case can be replayed. */
static uint64_t rng_state = 0x9E3779B97F4A7C15ull;
static uint64_t rnd(void) {
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return rng_state * 0x2545F4914F6CDD1Dull;
}
static uint16_t rnd16(void) { return (uint16_t)(rnd() >> 40); }
static uint8_t rnd8(void) { return (uint8_t)(rnd() >> 56); }
static uint16_t rnd_id(void) { return (uint16_t)(1 + rnd() % 65534); }
static float rndf(void) {
    return (float)((double)(int64_t)(rnd() >> 11) / 9007199254740992.0 * 2000.0 - 1000.0);
}
static double rndd(void) { return (double)(int64_t)(rnd() >> 11) / 1024.0 - 4e12; }

static void random_type(npsoff_dis_entity_type *t) {
    *t = (npsoff_dis_entity_type){rnd8(), rnd8(), rnd16(), rnd8(), rnd8(), rnd8(), rnd8()};
}

static void test_round_trip_every_field(void **state) {
    (void)state;
    uint8_t vp[255 * 16];
    for (size_t i = 0; i < sizeof vp; i++)
        vp[i] = (uint8_t)(i * 7 + 3);
    for (int trial = 0; trial < 2000; trial++) {
        npsoff_dis_entity_state a;
        memset(&a, 0, sizeof a);
        a.header = (npsoff_dis_header){
            (uint8_t)(trial & 1 ? 7 : 6), rnd8(), 1, 1, (uint32_t)rnd(), 0, rnd8(), rnd8()};
        a.id = (npsoff_dis_entity_id){rnd_id(), rnd_id(), rnd_id()};
        a.force = rnd8();
        a.nvp = (uint8_t)(trial % 5 == 0 ? rnd8() : 0);
        a.vp = a.nvp ? vp : NULL;
        random_type(&a.type);
        random_type(&a.alternative_type);
        for (int k = 0; k < 3; k++) {
            a.velocity[k] = rndf();
            a.location[k] = rndd();
            a.orientation[k] = rndf();
            a.dr_acceleration[k] = rndf();
            a.dr_angular_velocity[k] = rndf();
        }
        a.appearance = (uint32_t)rnd();
        a.dr_algorithm = (uint8_t)(rnd() % 10);
        for (int k = 0; k < 15; k++)
            a.dr_parameters[k] = rnd8();
        a.marking_charset = rnd8();
        for (int k = 0; k < 11; k++)
            a.marking[k] = (char)(rnd8() | 1); /* no NUL inside, so strcmp-free comparison holds */
        a.capabilities = (uint32_t)rnd();
        uint8_t buf[NPSOFF_DIS_MAX_PDU];
        size_t n = 0;
        assert_int_equal(npsoff_dis_encode_entity_state(&a, buf, sizeof buf, &n), NPSOFF_OK);
        assert_int_equal(n, 144 + 16 * (size_t)a.nvp);
        npsoff_dis_entity_state b;
        assert_int_equal(npsoff_dis_decode_entity_state(buf, n, &b), NPSOFF_DIS_OK);
        a.header.length = (uint16_t)n; /* set by the encoder */
        assert_memory_equal(&a.header, &b.header, sizeof a.header);
        assert_memory_equal(&a.id, &b.id, sizeof a.id);
        assert_int_equal(a.force, b.force);
        assert_int_equal(a.nvp, b.nvp);
        assert_memory_equal(&a.type, &b.type, sizeof a.type);
        assert_memory_equal(&a.alternative_type, &b.alternative_type, sizeof a.type);
        assert_memory_equal(a.velocity, b.velocity, sizeof a.velocity);
        assert_memory_equal(a.location, b.location, sizeof a.location);
        assert_memory_equal(a.orientation, b.orientation, sizeof a.orientation);
        assert_int_equal(a.appearance, b.appearance);
        assert_int_equal(a.dr_algorithm, b.dr_algorithm);
        assert_memory_equal(a.dr_parameters, b.dr_parameters, 15);
        assert_memory_equal(a.dr_acceleration, b.dr_acceleration, sizeof a.dr_acceleration);
        assert_memory_equal(a.dr_angular_velocity, b.dr_angular_velocity, sizeof a.dr_angular_velocity);
        assert_int_equal(a.marking_charset, b.marking_charset);
        assert_memory_equal(a.marking, b.marking, 12);
        assert_int_equal(a.capabilities, b.capabilities);
        if (a.nvp) {
            assert_ptr_equal(b.vp, buf + 144);
            assert_memory_equal(b.vp, vp, 16 * (size_t)a.nvp);
        } else {
            assert_null(b.vp);
        }
        /* And again to the same bytes. */
        uint8_t again[NPSOFF_DIS_MAX_PDU];
        size_t m = 0;
        assert_int_equal(npsoff_dis_encode_entity_state(&b, again, sizeof again, &m), NPSOFF_OK);
        assert_int_equal(m, n);
        assert_memory_equal(again, buf, n);
    }
}

static void known_bytes(uint8_t *b) { assert_int_equal(unhex(known_hex, b), 144); }

static npsoff_dis_reason decode_known_with(void (*mutate)(uint8_t *b, size_t *n)) {
    uint8_t b[512];
    memset(b, 0, sizeof b);
    known_bytes(b);
    size_t n = 144;
    mutate(b, &n);
    return npsoff_dis_decode_entity_state(b, n, NULL);
}

static void m_version(uint8_t *b, size_t *n) { (void)n, b[0] = 5; }
static void m_family(uint8_t *b, size_t *n) { (void)n, b[3] = 2; }
static void m_short_length(uint8_t *b, size_t *n) { (void)n, b[8] = 0, b[9] = 11; }
static void m_long_length(uint8_t *b, size_t *n) { (void)n, b[9] = 145; }
static void m_size(uint8_t *b, size_t *n) { b[9] = 145, *n = 145; }
static void m_nvp(uint8_t *b, size_t *n) { (void)n, b[19] = 1; }
static void m_nvp_ok(uint8_t *b, size_t *n) { b[19] = 2, b[9] = 144 + 32, *n = 144 + 32; }
static void m_nan(uint8_t *b, size_t *n) { (void)n, memset(b + 48, 0xFF, 8); }
static void m_inf(uint8_t *b, size_t *n) { (void)n, b[36] = 0x7F, b[37] = 0x80, b[38] = 0, b[39] = 0; }
static void m_entity0(uint8_t *b, size_t *n) { (void)n, b[16] = 0, b[17] = 0; }
static void m_site_all(uint8_t *b, size_t *n) { (void)n, b[12] = 0xFF, b[13] = 0xFF; }
static void m_dr(uint8_t *b, size_t *n) { (void)n, b[88] = 10; }
static void m_type(uint8_t *b, size_t *n) { (void)n, b[2] = 129; }
static void m_dr_angular_nan(uint8_t *b, size_t *n) { (void)n, memset(b + 120, 0xFF, 4); }

static void test_rejections(void **state) {
    (void)state;
    uint8_t b[512];
    known_bytes(b);
    for (size_t n = 0; n < 12; n++)
        assert_int_equal(npsoff_dis_decode_entity_state(b, n, NULL), NPSOFF_DIS_TRUNCATED);
    /* Every cut of the PDU is rejected: the length says 144. */
    for (size_t n = 12; n < 144; n++)
        assert_int_equal(npsoff_dis_decode_entity_state(b, n, NULL), NPSOFF_DIS_BAD_LENGTH);
    assert_int_equal(decode_known_with(m_version), NPSOFF_DIS_BAD_VERSION);
    assert_int_equal(decode_known_with(m_family), NPSOFF_DIS_BAD_FAMILY);
    assert_int_equal(decode_known_with(m_short_length), NPSOFF_DIS_BAD_LENGTH);
    assert_int_equal(decode_known_with(m_long_length), NPSOFF_DIS_BAD_LENGTH);
    assert_int_equal(decode_known_with(m_size), NPSOFF_DIS_BAD_SIZE);
    assert_int_equal(decode_known_with(m_nvp), NPSOFF_DIS_BAD_SIZE);
    assert_int_equal(decode_known_with(m_nvp_ok), NPSOFF_DIS_OK);
    assert_int_equal(decode_known_with(m_nan), NPSOFF_DIS_NON_FINITE);
    assert_int_equal(decode_known_with(m_inf), NPSOFF_DIS_NON_FINITE);
    assert_int_equal(decode_known_with(m_dr_angular_nan), NPSOFF_DIS_NON_FINITE);
    assert_int_equal(decode_known_with(m_entity0), NPSOFF_DIS_BAD_ENTITY_ID);
    assert_int_equal(decode_known_with(m_site_all), NPSOFF_DIS_BAD_ENTITY_ID);
    assert_int_equal(decode_known_with(m_dr), NPSOFF_DIS_BAD_DR);
    assert_int_equal(decode_known_with(m_type), NPSOFF_DIS_WRONG_TYPE);
    /* The reasons have their stable names and say what was wrong. */
    assert_string_equal(npsoff_dis_reason_name(NPSOFF_DIS_BAD_LENGTH), "bad-length");
    assert_string_equal(npsoff_dis_reason_name(NPSOFF_DIS_NON_FINITE), "non-finite");
    assert_non_null(strstr(npsoff_dis_reason_message(NPSOFF_DIS_BAD_VERSION), "6 or 7"));
    assert_string_equal(npsoff_dis_reason_name(NPSOFF_DIS_REASON_COUNT), "unknown");
    /* A DIS 6 PDU of the same layout is accepted. */
    b[0] = 6;
    assert_int_equal(npsoff_dis_decode_entity_state(b, 144, NULL), NPSOFF_DIS_OK);
}

static void test_bundles(void **state) {
    (void)state;
    uint8_t d[144 * 2 + 4];
    known_bytes(d);
    known_bytes(d + 144);
    d[144 + 17] = 4; /* the second is entity 1:2:4 */
    memset(d + 288, 0, 4);
    size_t off = 0, len = 0;
    const uint8_t *pdu = NULL;
    assert_int_equal(npsoff_dis_next_pdu(d, sizeof d, &off, &pdu, &len), NPSOFF_DIS_OK);
    assert_ptr_equal(pdu, d);
    assert_int_equal(len, 144);
    assert_int_equal(npsoff_dis_next_pdu(d, sizeof d, &off, &pdu, &len), NPSOFF_DIS_OK);
    assert_ptr_equal(pdu, d + 144);
    npsoff_dis_entity_state es;
    assert_int_equal(npsoff_dis_decode_entity_state(pdu, len, &es), NPSOFF_DIS_OK);
    assert_int_equal(es.id.entity, 4);
    /* Four zero bytes of padding end it. */
    assert_int_equal(npsoff_dis_next_pdu(d, sizeof d, &off, &pdu, &len), NPSOFF_DIS_REASON_COUNT);
    /* Bytes after the last PDU that are not padding. */
    d[290] = 1;
    off = 288;
    assert_int_equal(npsoff_dis_next_pdu(d, sizeof d, &off, &pdu, &len), NPSOFF_DIS_TRAILING);
    /* A datagram of zeros is no PDU. */
    uint8_t zeros[144] = {0};
    off = 0;
    assert_int_equal(npsoff_dis_next_pdu(zeros, sizeof zeros, &off, &pdu, &len), NPSOFF_DIS_BAD_LENGTH);
    off = 0;
    assert_int_equal(npsoff_dis_next_pdu(zeros, 4, &off, &pdu, &len), NPSOFF_DIS_TRUNCATED);
    /* A second PDU whose length runs past the datagram. */
    off = 144;
    assert_int_equal(npsoff_dis_next_pdu(d, 144 + 100, &off, &pdu, &len), NPSOFF_DIS_BAD_LENGTH);
}

/* A Detonation PDU (1278.1-2012 7.3.3) with an explosion descriptor, written out by hand:
 * version 7, exercise 1, type 3, family 2, timestamp 0x10 (relative), length 104, status 0x20
 * (detonation type indicator 2: explosion); firing 1:2:3, target 0:0:0, munition 1:2:9, event
 * 1:2:77; velocity (0, 0, 0); location (1, 2, 3) m; descriptor type 2:9:225:2:0:0:0, material 1,
 * explosive force 250 kg; entity location (0.5, 0, 0); result 5; no variable parameters. */
static const char detonation_hex[] = "07010302000000100068200000010002"
                                     "00030000000000000001000200090001"
                                     "0002004d000000000000000000000000"
                                     "3ff00000000000004000000000000000"
                                     "4008000000000000020900e102000000"
                                     "00010000437a00003f00000000000000"
                                     "0000000005000000";

static void test_detonation(void **state) {
    (void)state;
    uint8_t b[256];
    size_t n = unhex(detonation_hex, b);
    assert_int_equal(n, 104);
    npsoff_dis_detonation d;
    assert_int_equal(npsoff_dis_decode_detonation(b, n, &d), NPSOFF_DIS_OK);
    assert_int_equal(d.header.type, 3);
    assert_int_equal(d.header.family, 2);
    assert_int_equal((d.header.status >> 4) & 3, NPSOFF_DIS_DETONATION_EXPLOSION);
    assert_int_equal(d.firing.entity, 3);
    assert_int_equal(d.munition.entity, 9);
    assert_int_equal(d.event.number, 77);
    assert_true(d.location[0] == 1 && d.location[1] == 2 && d.location[2] == 3);
    assert_int_equal(d.descriptor_type.kind, 2);
    assert_int_equal(d.descriptor_type.domain, 9);
    assert_int_equal(d.explosive_material, 1);
    assert_true(d.explosive_force == 250.0f);
    assert_true(d.entity_location[0] == 0.5f);
    assert_int_equal(d.result, 5);
    uint8_t out[256];
    size_t w = 0;
    assert_int_equal(npsoff_dis_encode_detonation(&d, out, sizeof out, &w), NPSOFF_OK);
    assert_int_equal(w, 104);
    assert_memory_equal(out, b, 104);

    /* A munition descriptor round-trips its four fields; an expendable one has none. */
    d.header.status = 0;
    d.warhead = 1000, d.fuse = 1000, d.quantity = 2, d.rate = 0;
    uint8_t vp[32];
    memset(vp, 0xAB, sizeof vp);
    d.nvp = 2, d.vp = vp;
    assert_int_equal(npsoff_dis_encode_detonation(&d, out, sizeof out, &w), NPSOFF_OK);
    assert_int_equal(w, 136);
    npsoff_dis_detonation e;
    assert_int_equal(npsoff_dis_decode_detonation(out, w, &e), NPSOFF_DIS_OK);
    assert_int_equal(e.warhead, 1000);
    assert_int_equal(e.quantity, 2);
    assert_int_equal(e.nvp, 2);
    assert_memory_equal(e.vp, vp, 32);
    assert_true(e.explosive_force == 0.0f);
    /* Type indicator 3 is undefined. */
    out[10] = 0x30;
    assert_int_equal(npsoff_dis_decode_detonation(out, w, &e), NPSOFF_DIS_BAD_DETONATION);
    out[10] = 0;
    out[3] = 1;
    assert_int_equal(npsoff_dis_decode_detonation(out, w, &e), NPSOFF_DIS_BAD_FAMILY);
    out[3] = 2;
    memset(out + 48, 0xFF, 8);
    assert_int_equal(npsoff_dis_decode_detonation(out, w, &e), NPSOFF_DIS_NON_FINITE);
    assert_int_equal(npsoff_dis_encode_detonation(&d, out, 100, &w), NPSOFF_ERR_LIMIT);
}

static void test_encode_arguments(void **state) {
    (void)state;
    npsoff_dis_entity_state es = known_state();
    uint8_t buf[200];
    size_t w;
    assert_int_equal(npsoff_dis_encode_entity_state(&es, buf, 143, &w), NPSOFF_ERR_LIMIT);
    es.nvp = 1;
    assert_int_equal(npsoff_dis_encode_entity_state(&es, buf, sizeof buf, &w), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_dis_encode_entity_state(NULL, buf, sizeof buf, &w), NPSOFF_ERR_ARGUMENT);
}

static void test_marking(void **state) {
    (void)state;
    npsoff_dis_entity_state es;
    memset(&es, 0, sizeof es);
    npsoff_dis_marking_set(&es, "a very long object name");
    assert_string_equal(es.marking, "a very long");
    assert_int_equal(es.marking_charset, 1);
    npsoff_dis_marking_set(&es, "caf\xc3\xa9\n");
    assert_string_equal(es.marking, "caf???");
    npsoff_dis_marking_set(&es, NULL);
    assert_string_equal(es.marking, "");
}

static void test_timestamps(void **state) {
    (void)state;
    assert_int_equal(npsoff_dis_timestamp(0, false), 0u);
    assert_int_equal(npsoff_dis_timestamp(0, true), 1u);
    assert_int_equal(npsoff_dis_timestamp(1800, false), 0x80000000u);
    assert_int_equal(npsoff_dis_timestamp(3600, false), 0u); /* the hour wraps */
    assert_int_equal(npsoff_dis_timestamp(5400, true), 0x80000001u);
    assert_int_equal(npsoff_dis_timestamp(-1, false), npsoff_dis_timestamp(3599, false));
    /* One unit is 3600 / 2^31 s, about 1.68 us. */
    double unit = 3600.0 / 2147483648.0;
    assert_true(fabs(npsoff_dis_timestamp_seconds(npsoff_dis_timestamp(1234.5678, false)) - 1234.5678) <=
                unit);
    assert_true(
        fabs(npsoff_dis_timestamp_diff(npsoff_dis_timestamp(3599, true), npsoff_dis_timestamp(1, true)) - 2) <
        2 * unit);
    assert_true(
        fabs(npsoff_dis_timestamp_diff(npsoff_dis_timestamp(1, true), npsoff_dis_timestamp(3599, true)) + 2) <
        2 * unit);
    assert_true(npsoff_dis_timestamp_diff(5, 5) == 0);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_known_vector), cmocka_unit_test(test_round_trip_every_field),
        cmocka_unit_test(test_rejections),   cmocka_unit_test(test_bundles),
        cmocka_unit_test(test_detonation),   cmocka_unit_test(test_encode_arguments),
        cmocka_unit_test(test_marking),      cmocka_unit_test(test_timestamps),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
