/* test_dis_oracles.c - two decoders that are not ours read what we encode: Wireshark's DIS
 * dissector (Debian's tshark, from a pcap this test writes, UDP port 3000) and the npm open-dis
 * package (its DIS 7 classes, locked in package-lock.json, through tests/dis_open_dis.js); and
 * open-dis encodes PDUs that our decoder reads back field for field. */
#define _GNU_SOURCE
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include "testcli.h"

#include "npsoff/dis.h"

enum { NPDU = 60 };

static uint64_t rng = 0x243F6A8885A308D3ull;
static uint64_t rnd(void) {
    rng ^= rng >> 12;
    rng ^= rng << 25;
    rng ^= rng >> 27;
    return rng * 0x2545F4914F6CDD1Dull;
}
static double unit(void) { return (double)(rnd() >> 11) / 9007199254740992.0; }

/* PDUs as a simulator sends them: on the earth, at aircraft speeds, with printable markings. */
static npsoff_dis_entity_state make_pdu(int i) {
    npsoff_dis_entity_state es;
    memset(&es, 0, sizeof es);
    es.header.version = 7;
    es.header.exercise = (uint8_t)(1 + i % 3);
    es.header.timestamp = (uint32_t)rnd();
    es.id = (npsoff_dis_entity_id){(uint16_t)(1 + rnd() % 65000), (uint16_t)(1 + rnd() % 65000),
                                   (uint16_t)(1 + rnd() % 65000)};
    es.force = (uint8_t)(rnd() % 4);
    es.type = (npsoff_dis_entity_type){
        (uint8_t)(1 + rnd() % 9), (uint8_t)(rnd() % 6),  (uint16_t)(rnd() % 300), (uint8_t)(rnd() % 50),
        (uint8_t)(rnd() % 20),    (uint8_t)(rnd() % 10), (uint8_t)(rnd() % 5)};
    for (int k = 0; k < 3; k++) {
        es.velocity[k] = (float)(unit() * 600 - 300);
        es.location[k] = unit() * 1.3e7 - 6.5e6;
        es.orientation[k] = (float)(unit() * 6.28 - 3.14);
        es.dr_acceleration[k] = (float)(unit() * 20 - 10);
        es.dr_angular_velocity[k] = (float)(unit() * 2 - 1);
    }
    es.appearance = (uint32_t)rnd();
    es.capabilities = (uint32_t)rnd();
    es.dr_algorithm = (uint8_t)(1 + rnd() % 9);
    char name[12];
    int len = 1 + (int)(rnd() % 11);
    for (int k = 0; k < len; k++)
        name[k] = (char)('A' + rnd() % 26);
    name[len] = '\0';
    npsoff_dis_marking_set(&es, name);
    return es;
}

static npsoff_dis_detonation make_detonation(int i) {
    npsoff_dis_detonation d;
    memset(&d, 0, sizeof d);
    d.header.version = 7;
    d.header.exercise = 1;
    d.header.timestamp = (uint32_t)rnd();
    d.header.status = (uint8_t)(i % 2 ? NPSOFF_DIS_DETONATION_EXPLOSION << 4 : 0);
    d.firing = (npsoff_dis_entity_id){(uint16_t)(1 + i), 2, 3};
    d.munition = (npsoff_dis_entity_id){1, 2, (uint16_t)(100 + i)};
    d.event = (npsoff_dis_event_id){1, 2, (uint16_t)(7 * i + 1)};
    for (int k = 0; k < 3; k++)
        d.location[k] = unit() * 1.3e7 - 6.5e6;
    d.descriptor_type = (npsoff_dis_entity_type){2, 9, 225, 2, 1, 0, 0};
    d.quantity = (uint16_t)(i % 2 ? 0 : 1 + i);
    d.explosive_force = i % 2 ? 125.5f : 0;
    d.result = 5;
    return d;
}

static size_t encode_es(const npsoff_dis_entity_state *es, uint8_t *b) {
    size_t n = 0;
    assert_int_equal(npsoff_dis_encode_entity_state(es, b, NPSOFF_DIS_MAX_PDU, &n), NPSOFF_OK);
    return n;
}

/* ---- a pcap of the PDUs: Ethernet, IPv4 and UDP to port 3000 ---- */

static void le32(FILE *f, uint32_t v) {
    unsigned char b[4] = {(unsigned char)v, (unsigned char)(v >> 8), (unsigned char)(v >> 16),
                          (unsigned char)(v >> 24)};
    fwrite(b, 1, 4, f);
}

static void write_frame(FILE *f, const uint8_t *payload, size_t n, uint32_t i) {
    uint8_t fr[14 + 20 + 8 + NPSOFF_DIS_MAX_PDU];
    memset(fr, 0, 42);
    memcpy(fr, "\x01\x00\x5e\x01\x02\x03", 6); /* a multicast MAC, as DIS exercises use */
    memcpy(fr + 6, "\x02\x00\x00\x00\x00\x01", 6);
    fr[12] = 0x08, fr[13] = 0x00;
    uint8_t *ip = fr + 14;
    size_t total = 20 + 8 + n;
    ip[0] = 0x45;
    ip[2] = (uint8_t)(total >> 8), ip[3] = (uint8_t)total;
    ip[8] = 1, ip[9] = 17; /* TTL 1, UDP */
    memcpy(ip + 12, "\x0a\x00\x00\x01\xef\x01\x02\x03", 8);
    uint32_t sum = 0;
    for (int k = 0; k < 20; k += 2)
        sum += (uint32_t)(ip[k] << 8 | ip[k + 1]);
    while (sum >> 16)
        sum = (sum & 0xFFFF) + (sum >> 16);
    ip[10] = (uint8_t)(~sum >> 8), ip[11] = (uint8_t)~sum;
    uint8_t *udp = ip + 20;
    udp[0] = 0x0b, udp[1] = 0xb8; /* 3000 */
    udp[2] = 0x0b, udp[3] = 0xb8;
    udp[4] = (uint8_t)((8 + n) >> 8), udp[5] = (uint8_t)(8 + n); /* checksum 0: none, as IPv4 allows */
    memcpy(udp + 8, payload, n);
    le32(f, 1700000000u + i), le32(f, 0), le32(f, (uint32_t)(42 + n)), le32(f, (uint32_t)(42 + n));
    fwrite(fr, 1, 42 + n, f);
}

static void write_pcap(const char *path, uint8_t pdus[][NPSOFF_DIS_MAX_PDU], const size_t *sizes, size_t n) {
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    le32(f, 0xa1b2c3d4u);
    unsigned char ver[4] = {2, 0, 4, 0};
    fwrite(ver, 1, 4, f);
    le32(f, 0), le32(f, 0), le32(f, 65535), le32(f, 1); /* LINKTYPE_ETHERNET */
    for (size_t i = 0; i < n; i++)
        write_frame(f, pdus[i], sizes[i], (uint32_t)i);
    assert_int_equal(fclose(f), 0);
}

/* Runs a shell command and returns its standard output (malloc'd); fails the test on a
 * non-zero exit. */
static char *run_capture(const char *cmd) {
    FILE *p = popen(cmd, "r");
    assert_non_null(p);
    size_t cap = 1 << 16, n = 0, got;
    char *buf = malloc(cap + 1);
    assert_non_null(buf);
    while ((got = fread(buf + n, 1, cap - n, p)) > 0)
        if ((n += got) == cap) {
            buf = realloc(buf, (cap *= 2) + 1);
            assert_non_null(buf);
        }
    buf[n] = '\0';
    int st = pclose(p);
    if (!WIFEXITED(st) || WEXITSTATUS(st) != 0) fail_msg("'%s' failed (status %d):\n%s", cmd, st, buf);
    return buf;
}

static bool have(const char *program) {
    char cmd[256];
    snprintf(cmd, sizeof cmd, "command -v %s > /dev/null 2>&1", program);
    return system(cmd) == 0;
}

/* The k-th (from 0) of a field's '|'-joined occurrences, as a double. */
static double nth(const char *field, int k) {
    const char *p = field;
    for (int i = 0; i < k && p; i++)
        if ((p = strchr(p, '|'))) p++;
    if (!p) fail_msg("field '%s' has no occurrence %d", field, k);
    return strtod(p, NULL);
}

static void near_rel(double got, double want, double rel, const char *what, int row) {
    if (fabs(got - want) > rel * fmax(fabs(want), 1e-30) && fabs(got - want) > 1e-30)
        fail_msg("PDU %d %s: the oracle says %.17g, we sent %.17g", row, what, got, want);
}

static void test_tshark(void **state) {
    (void)state;
    if (!have("tshark")) fail_msg("tshark is not installed (scripts/deps.sh installs it)");
    static uint8_t pdus[NPDU + 4][NPSOFF_DIS_MAX_PDU];
    size_t sizes[NPDU + 4];
    npsoff_dis_entity_state es[NPDU];
    for (int i = 0; i < NPDU; i++) {
        es[i] = make_pdu(i);
        sizes[i] = encode_es(&es[i], pdus[i]);
    }
    npsoff_dis_detonation det[4];
    for (int i = 0; i < 4; i++) {
        det[i] = make_detonation(i);
        assert_int_equal(
            npsoff_dis_encode_detonation(&det[i], pdus[NPDU + i], NPSOFF_DIS_MAX_PDU, &sizes[NPDU + i]),
            NPSOFF_OK);
    }
    write_pcap(at("dis.pcap"), pdus, sizes, NPDU + 4);
    char cmd[8192 + 2048];
    /* HOME in the scratch folder: tshark keeps its profile there and finds nobody else's. */
    snprintf(
        cmd, sizeof cmd,
        "HOME=%s tshark -n -r %s -d udp.port==3000,dis -T fields -E separator=';' -E aggregator='|' "
        "-e dis.proto_ver -e dis.exer_id -e dis.pdu_type -e dis.pdu_length -e dis.entity_id_site "
        "-e dis.entity_id_application -e dis.entity_id_entity -e dis.force_id -e dis.entityKind "
        "-e dis.entityDomain -e dis.country -e dis.subcategory -e dis.specific -e dis.extra "
        "-e dis.entity_linear_velocity.x -e dis.entity_linear_velocity.y -e dis.entity_linear_velocity.z "
        "-e dis.entity_location.x -e dis.entity_location.y -e dis.entity_location.z "
        "-e dis.entity_orientation.psi -e dis.entity_orientation.theta -e dis.entity_orientation.phi "
        "-e dis.entity_marking -e dis.detonation.location.x -e dis.detonation.location.y "
        "-e dis.detonation.location.z -e dis.detonation.result -e dis.event_number 2> %s",
        tcli_scratch, at("dis.pcap"), at("tshark.err"));
    char *out = run_capture(cmd);
    char *line = out, *next;
    int row = 0;
    for (; line && *line; line = next, row++) {
        next = strchr(line, '\n');
        if (next) *next++ = '\0';
        char *f[32];
        int nf = 0;
        for (char *p = line; nf < 32;) {
            f[nf++] = p;
            char *semi = strchr(p, ';');
            if (!semi) break;
            *semi = '\0';
            p = semi + 1;
        }
        if (nf != 29) fail_msg("tshark line %d has %d fields: %s", row, nf, line);
        assert_int_equal(atoi(f[0]), 7);
        if (row < NPDU) {
            const npsoff_dis_entity_state *e = &es[row];
            assert_int_equal(atoi(f[1]), e->header.exercise);
            assert_int_equal(atoi(f[2]), 1);
            assert_int_equal(atoi(f[3]), 144);
            assert_int_equal(atoi(f[4]), e->id.site);
            assert_int_equal(atoi(f[5]), e->id.application);
            assert_int_equal(atoi(f[6]), e->id.entity);
            assert_int_equal(atoi(f[7]), e->force);
            /* The entity type, then the alternative type (all 0 here). */
            assert_int_equal((int)nth(f[8], 0), e->type.kind);
            assert_int_equal((int)nth(f[9], 0), e->type.domain);
            assert_int_equal((int)nth(f[10], 0), e->type.country);
            assert_int_equal((int)nth(f[11], 0), e->type.subcategory);
            assert_int_equal((int)nth(f[12], 0), e->type.specific);
            assert_int_equal((int)nth(f[13], 0), e->type.extra);
            static const char *const v[3] = {"velocity x", "velocity y", "velocity z"};
            static const char *const l[3] = {"location x", "location y", "location z"};
            static const char *const o[3] = {"psi", "theta", "phi"};
            for (int k = 0; k < 3; k++) {
                /* tshark prints a float to 6 significant digits or more, a double to 12. */
                near_rel(strtod(f[14 + k], NULL), e->velocity[k], 1e-5, v[k], row);
                near_rel(strtod(f[17 + k], NULL), e->location[k], 1e-11, l[k], row);
                near_rel(strtod(f[20 + k], NULL), e->orientation[k], 1e-5, o[k], row);
            }
            assert_string_equal(f[23], e->marking);
        } else {
            const npsoff_dis_detonation *d = &det[row - NPDU];
            assert_int_equal(atoi(f[2]), 3);
            assert_int_equal(atoi(f[3]), 104);
            for (int k = 0; k < 3; k++)
                near_rel(strtod(f[24 + k], NULL), d->location[k], 1e-11, "detonation location", row);
            assert_int_equal(atoi(f[27]), d->result);
            assert_int_equal(atoi(f[28]), d->event.number);
        }
    }
    assert_int_equal(row, NPDU + 4);
    free(out);
}

/* ---- open-dis ---- */

/* The folder of this repository: the tests run from it (make check). */
static bool open_dis_installed(void) { return access("node_modules/open-dis/dist/dis7.min.js", R_OK) == 0; }

static void test_open_dis_decodes_ours(void **state) {
    (void)state;
    if (!have("node")) fail_msg("node is not installed");
    if (!open_dis_installed()) fail_msg("node_modules/open-dis is missing: run 'npm ci' (make does)");
    FILE *f = fopen(at("ours.hex"), "w");
    assert_non_null(f);
    npsoff_dis_entity_state es[NPDU];
    npsoff_dis_detonation det[4];
    for (int i = 0; i < NPDU; i++) {
        es[i] = make_pdu(i);
        uint8_t b[NPSOFF_DIS_MAX_PDU];
        size_t n = encode_es(&es[i], b);
        for (size_t k = 0; k < n; k++)
            fprintf(f, "%02x", b[k]);
        fputc('\n', f);
    }
    for (int i = 0; i < 4; i++) {
        det[i] = make_detonation(i);
        uint8_t b[NPSOFF_DIS_MAX_PDU];
        size_t n = 0;
        assert_int_equal(npsoff_dis_encode_detonation(&det[i], b, sizeof b, &n), NPSOFF_OK);
        for (size_t k = 0; k < n; k++)
            fprintf(f, "%02x", b[k]);
        fputc('\n', f);
    }
    assert_int_equal(fclose(f), 0);
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "node tests/dis_open_dis.js decode < %s", at("ours.hex"));
    char *out = run_capture(cmd);
    char *line = out, *next;
    int row = 0;
    for (; line && *line; line = next, row++) {
        next = strchr(line, '\n');
        if (next) *next++ = '\0';
        char *tok[40];
        int nt = 0;
        for (char *s = strtok(line, " "); s && nt < 40; s = strtok(NULL, " "))
            tok[nt++] = s;
        if (row < NPDU) {
            const npsoff_dis_entity_state *e = &es[row];
            assert_int_equal(nt, 33);
            assert_string_equal(tok[0], "es");
            const double want[] = {e->id.site,
                                   e->id.application,
                                   e->id.entity,
                                   e->force,
                                   e->type.kind,
                                   e->type.domain,
                                   e->type.country,
                                   e->type.category,
                                   e->type.subcategory,
                                   e->type.specific,
                                   e->type.extra,
                                   e->velocity[0],
                                   e->velocity[1],
                                   e->velocity[2],
                                   e->location[0],
                                   e->location[1],
                                   e->location[2],
                                   e->orientation[0],
                                   e->orientation[1],
                                   e->orientation[2],
                                   e->appearance,
                                   e->dr_algorithm,
                                   e->dr_acceleration[0],
                                   e->dr_acceleration[1],
                                   e->dr_acceleration[2],
                                   e->dr_angular_velocity[0],
                                   e->dr_angular_velocity[1],
                                   e->dr_angular_velocity[2],
                                   e->capabilities,
                                   e->header.exercise,
                                   e->header.timestamp};
            /* Bit for bit: JavaScript prints the shortest text of each double. */
            for (int k = 0; k < 31; k++)
                if (strtod(tok[1 + k], NULL) != want[k])
                    fail_msg("PDU %d field %d: open-dis says %s, we sent %.17g", row, k + 1, tok[1 + k],
                             want[k]);
            char hex[23];
            for (int k = 0; k < 11; k++)
                snprintf(hex + 2 * k, 3, "%02x", (unsigned char)e->marking[k]);
            assert_string_equal(tok[32], hex);
        } else {
            const npsoff_dis_detonation *d = &det[row - NPDU];
            assert_int_equal(nt, 25);
            assert_string_equal(tok[0], "det");
            const double want[] = {d->firing.site,
                                   d->firing.application,
                                   d->firing.entity,
                                   d->munition.site,
                                   d->munition.application,
                                   d->munition.entity,
                                   d->event.site,
                                   d->event.application,
                                   d->event.number,
                                   d->location[0],
                                   d->location[1],
                                   d->location[2],
                                   d->descriptor_type.kind,
                                   d->descriptor_type.domain,
                                   d->descriptor_type.country,
                                   d->descriptor_type.category,
                                   d->descriptor_type.subcategory,
                                   d->descriptor_type.specific,
                                   d->descriptor_type.extra,
                                   d->result,
                                   d->header.status};
            for (int k = 0; k < 21; k++)
                if (strtod(tok[1 + k], NULL) != want[k])
                    fail_msg("detonation %d field %d: open-dis says %s, we sent %.17g", row - NPDU, k + 1,
                             tok[1 + k], want[k]);
            /* open-dis reads every descriptor as a munition's: the quantity field of one. */
            if (!(d->header.status & 0x30)) assert_int_equal(atoi(tok[22]), d->quantity);
        }
    }
    assert_int_equal(row, NPDU + 4);
    free(out);
}

static void test_we_decode_open_dis(void **state) {
    (void)state;
    if (!have("node")) fail_msg("node is not installed");
    if (!open_dis_installed()) fail_msg("node_modules/open-dis is missing: run 'npm ci' (make does)");
    FILE *f = fopen(at("fields.txt"), "w");
    assert_non_null(f);
    npsoff_dis_entity_state es[NPDU];
    for (int i = 0; i < NPDU; i++) {
        es[i] = make_pdu(i);
        const npsoff_dis_entity_state *e = &es[i];
        fprintf(f, "es %u %u %u %u %u %u %u %u %u %u %u", e->id.site, e->id.application, e->id.entity,
                e->force, e->type.kind, e->type.domain, e->type.country, e->type.category,
                e->type.subcategory, e->type.specific, e->type.extra);
        for (int k = 0; k < 3; k++)
            fprintf(f, " %.9g", e->velocity[k]);
        for (int k = 0; k < 3; k++)
            fprintf(f, " %.17g", e->location[k]);
        for (int k = 0; k < 3; k++)
            fprintf(f, " %.9g", e->orientation[k]);
        fprintf(f, " %u %u", e->appearance, e->dr_algorithm);
        for (int k = 0; k < 3; k++)
            fprintf(f, " %.9g", e->dr_acceleration[k]);
        for (int k = 0; k < 3; k++)
            fprintf(f, " %.9g", e->dr_angular_velocity[k]);
        fprintf(f, " %u %u %u ", e->capabilities, e->header.exercise, e->header.timestamp);
        for (int k = 0; k < 11; k++)
            fprintf(f, "%02x", (unsigned char)e->marking[k]);
        fputc('\n', f);
    }
    npsoff_dis_detonation d = make_detonation(0);
    fprintf(f, "det %u %u %u %u %u %u %u %u %u %.17g %.17g %.17g 2 9 225 2 1 0 0 %u 0 %u %u %u\n",
            d.firing.site, d.firing.application, d.firing.entity, d.munition.site, d.munition.application,
            d.munition.entity, d.event.site, d.event.application, d.event.number, d.location[0],
            d.location[1], d.location[2], d.result, d.quantity, d.header.exercise, d.header.timestamp);
    assert_int_equal(fclose(f), 0);
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "node tests/dis_open_dis.js encode < %s", at("fields.txt"));
    char *out = run_capture(cmd);
    char *line = out, *next;
    int row = 0;
    for (; line && *line; line = next, row++) {
        next = strchr(line, '\n');
        if (next) *next++ = '\0';
        uint8_t b[NPSOFF_DIS_MAX_PDU];
        size_t n = strlen(line) / 2;
        assert_true(n <= sizeof b);
        for (size_t k = 0; k < n; k++) {
            unsigned v;
            assert_int_equal(sscanf(line + 2 * k, "%2x", &v), 1);
            b[k] = (uint8_t)v;
        }
        if (row < NPDU) {
            npsoff_dis_entity_state got;
            assert_int_equal(npsoff_dis_decode_entity_state(b, n, &got), NPSOFF_DIS_OK);
            const npsoff_dis_entity_state *e = &es[row];
            assert_memory_equal(&got.id, &e->id, sizeof e->id);
            assert_int_equal(got.force, e->force);
            assert_memory_equal(&got.type, &e->type, sizeof e->type);
            assert_memory_equal(got.velocity, e->velocity, sizeof e->velocity);
            assert_memory_equal(got.location, e->location, sizeof e->location);
            assert_memory_equal(got.orientation, e->orientation, sizeof e->orientation);
            assert_int_equal(got.appearance, e->appearance);
            assert_int_equal(got.dr_algorithm, e->dr_algorithm);
            assert_memory_equal(got.dr_acceleration, e->dr_acceleration, sizeof e->dr_acceleration);
            assert_memory_equal(got.dr_angular_velocity, e->dr_angular_velocity,
                                sizeof e->dr_angular_velocity);
            assert_int_equal(got.capabilities, e->capabilities);
            assert_int_equal(got.header.exercise, e->header.exercise);
            assert_int_equal(got.header.timestamp, e->header.timestamp);
            assert_string_equal(got.marking, e->marking);
            /* And our encoder gives open-dis's bytes back. */
            uint8_t again[NPSOFF_DIS_MAX_PDU];
            size_t m = encode_es(&got, again);
            assert_int_equal(m, n);
            assert_memory_equal(again, b, n);
        } else {
            npsoff_dis_detonation got;
            assert_int_equal(npsoff_dis_decode_detonation(b, n, &got), NPSOFF_DIS_OK);
            assert_memory_equal(&got.firing, &d.firing, sizeof d.firing);
            assert_memory_equal(&got.event, &d.event, sizeof d.event);
            assert_memory_equal(got.location, d.location, sizeof d.location);
            assert_int_equal(got.quantity, d.quantity);
            assert_int_equal(got.result, d.result);
        }
    }
    assert_int_equal(row, NPDU + 1);
    free(out);
}

int main(int argc, char **argv) {
    (void)argc;
    tcli_init(argv[0], "offc-dis-oracles");
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_tshark, tcli_scratch_setup, tcli_scratch_teardown),
        cmocka_unit_test_setup_teardown(test_open_dis_decodes_ours, tcli_scratch_setup,
                                        tcli_scratch_teardown),
        cmocka_unit_test_setup_teardown(test_we_decode_open_dis, tcli_scratch_setup, tcli_scratch_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
