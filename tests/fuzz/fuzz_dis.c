/* fuzz_dis.c - libFuzzer target: the DIS decoder (libnpsoffdis) on arbitrary datagrams.  Any
 * crash, leak, hang or sanitizer report is a bug, and so is a PDU that decodes but breaks what
 * the decoder promises (include/npsoff/dis.h): finite floats, valid entity IDs, a known
 * dead-reckoning algorithm, records within the datagram, a table that never holds more than its
 * capacity.  Each input goes through the bundle walker and both decoders directly, then through
 * a small table (re-encoding every accepted PDU must give its bytes back), and every entity the
 * table holds is dead-reckoned at a few times: its extrapolation must not trap. */
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "npsoff/dis.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define EXPECT(cond)                                                                                         \
    do {                                                                                                     \
        if (!(cond)) __builtin_trap();                                                                       \
    } while (0)

static bool finite_f(const float *v, int n) {
    for (int k = 0; k < n; k++)
        if (!isfinite(v[k])) return false;
    return true;
}

static void check_entity_state(const uint8_t *pdu, size_t len) {
    npsoff_dis_entity_state es;
    if (npsoff_dis_decode_entity_state(pdu, len, &es) != NPSOFF_DIS_OK) return;
    EXPECT(es.header.length == len && len == 144 + 16u * es.nvp);
    EXPECT(finite_f(es.velocity, 3) && finite_f(es.orientation, 3) && finite_f(es.dr_acceleration, 3) &&
           finite_f(es.dr_angular_velocity, 3));
    EXPECT(isfinite(es.location[0]) && isfinite(es.location[1]) && isfinite(es.location[2]));
    EXPECT(es.dr_algorithm < NPSOFF_DIS_DR_COUNT);
    EXPECT(es.id.site && es.id.site != 0xFFFF && es.id.entity && es.id.entity != 0xFFFF);
    EXPECT(es.marking[11] == '\0');
    EXPECT(!es.nvp || (es.vp == pdu + 144));
    uint8_t again[NPSOFF_DIS_MAX_PDU];
    size_t n = 0;
    EXPECT(npsoff_dis_encode_entity_state(&es, again, sizeof again, &n) == NPSOFF_OK);
    EXPECT(n == len && memcmp(again, pdu, n) == 0);
}

static void check_detonation(const uint8_t *pdu, size_t len) {
    npsoff_dis_detonation d;
    if (npsoff_dis_decode_detonation(pdu, len, &d) != NPSOFF_DIS_OK) return;
    EXPECT(d.header.length == len && len == 104 + 16u * d.nvp);
    EXPECT(finite_f(d.velocity, 3) && finite_f(d.entity_location, 3) && isfinite(d.explosive_force));
    EXPECT(((d.header.status >> 4) & 3u) != 3 || d.header.version == 6);
    /* The descriptor's unused fields are not kept, so only the fields themselves survive. */
    uint8_t again[NPSOFF_DIS_MAX_PDU];
    size_t n = 0;
    EXPECT(npsoff_dis_encode_detonation(&d, again, sizeof again, &n) == NPSOFF_OK && n == len);
    npsoff_dis_detonation e;
    EXPECT(npsoff_dis_decode_detonation(again, n, &e) == NPSOFF_DIS_OK);
    EXPECT(memcmp(&e.location, &d.location, sizeof d.location) == 0 && e.quantity == d.quantity &&
           e.result == d.result);
}

static void on_detonation(const npsoff_dis_detonation *d, void *user) {
    (void)d;
    ++*(int *)user;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    size_t off = 0, len = 0;
    const uint8_t *pdu = NULL;
    int guard = 0;
    npsoff_dis_reason r;
    while ((r = npsoff_dis_next_pdu(data, size, &off, &pdu, &len)) == NPSOFF_DIS_OK) {
        EXPECT(pdu >= data && len >= 12 && (size_t)(pdu - data) + len <= size);
        check_entity_state(pdu, len);
        check_detonation(pdu, len);
        EXPECT(++guard <= 1000); /* each PDU is at least 12 bytes: the walk ends */
    }
    EXPECT(r == NPSOFF_DIS_REASON_COUNT || r == NPSOFF_DIS_TRUNCATED || r == NPSOFF_DIS_BAD_LENGTH ||
           r == NPSOFF_DIS_TRAILING);

    static npsoff_dis_table *table;
    if (!table) {
        npsoff_dis_table_def d = npsoff_dis_table_default_def();
        d.capacity = 8;
        d.any_exercise = true;
        EXPECT(npsoff_dis_table_create(&d, &table) == NPSOFF_OK);
    }
    int detonations = 0;
    npsoff_dis_table_receive(table, data, size, 100.0, on_detonation, &detonations);
    EXPECT(npsoff_dis_table_count(table) <= 8);
    size_t cursor = 0;
    const npsoff_dis_remote *rem;
    while ((rem = npsoff_dis_table_next(table, &cursor)) != NULL) {
        npsoff_dis_motion m;
        for (double t = 90; t <= 110; t += 10)
            npsoff_dis_remote_at(rem, t, &m);
    }
    /* Forget them all now and then, so the table keeps taking new ones. */
    npsoff_dis_table_expire(table, 1e9, NULL, NULL);
    EXPECT(npsoff_dis_table_count(table) == 0);
    return 0;
}
