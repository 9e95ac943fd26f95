/* seeds_dis.c - writes the seed corpus of fuzz_dis: well-formed datagrams that reach every path
 * of the decoder: Entity State PDUs of DIS 7 and 6, with variable parameter records, each
 * dead-reckoning algorithm, a bundle of three with padding, Detonation PDUs with each
 * descriptor.
 * usage: seeds_dis OUTDIR */
#include <stdio.h>
#include <string.h>

#include "npsoff/dis.h"

static int write_file(const char *dir, const char *name, const void *data, size_t size) {
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *fp = fopen(path, "wb");
    if (!fp) return -1;
    int bad = fwrite(data, 1, size, fp) != size;
    bad |= fclose(fp) != 0;
    return bad ? -1 : 0;
}

static npsoff_dis_entity_state state(int k) {
    npsoff_dis_entity_state es;
    memset(&es, 0, sizeof es);
    es.header.version = (uint8_t)(k % 4 == 3 ? 6 : 7);
    es.header.exercise = 1;
    es.header.timestamp = 0x1000u * (uint32_t)k;
    es.id = (npsoff_dis_entity_id){1, 2, (uint16_t)(k + 1)};
    es.type = (npsoff_dis_entity_type){1, 2, 225, 1, 1, 0, 0};
    es.location[0] = 6378137.0 + k;
    es.velocity[0] = 150;
    es.orientation[1] = -1.5f;
    es.dr_algorithm = (uint8_t)(k % 10);
    es.dr_acceleration[2] = 9.8f;
    es.dr_angular_velocity[2] = 0.1f;
    npsoff_dis_marking_set(&es, "SEED");
    return es;
}

int main(int argc, char **argv) {
    if (argc != 2) {
        fputs("usage: seeds_dis OUTDIR\n", stderr);
        return 2;
    }
    uint8_t b[NPSOFF_DIS_MAX_PDU], vp[3 * 16];
    memset(vp, 0, sizeof vp);
    vp[0] = 0, vp[16] = 1; /* an articulated part, an attached part */
    size_t n = 0;
    int bad = 0;
    for (int k = 0; k < 10; k++) {
        npsoff_dis_entity_state es = state(k);
        if (k == 5) es.nvp = 2, es.vp = vp;
        char name[32];
        snprintf(name, sizeof name, "es-%d", k);
        bad |= npsoff_dis_encode_entity_state(&es, b, sizeof b, &n) != NPSOFF_OK;
        bad |= write_file(argv[1], name, b, n);
    }
    size_t at = 0;
    for (int k = 0; k < 3; k++) {
        npsoff_dis_entity_state es = state(k);
        bad |= npsoff_dis_encode_entity_state(&es, b + at, sizeof b - at, &n) != NPSOFF_OK;
        at += n;
    }
    memset(b + at, 0, 4);
    bad |= write_file(argv[1], "bundle", b, at + 4);
    for (int k = 0; k < 3; k++) {
        npsoff_dis_detonation d;
        memset(&d, 0, sizeof d);
        d.header.version = 7;
        d.header.exercise = 1;
        d.header.status = (uint8_t)(k << 4);
        d.firing = (npsoff_dis_entity_id){1, 2, 3};
        d.location[0] = 6378137.0;
        d.descriptor_type = (npsoff_dis_entity_type){2, 9, 225, 2, 1, 0, 0};
        d.quantity = 1;
        d.explosive_force = 10;
        d.result = 5;
        char name[32];
        snprintf(name, sizeof name, "detonation-%d", k);
        bad |= npsoff_dis_encode_detonation(&d, b, sizeof b, &n) != NPSOFF_OK;
        bad |= write_file(argv[1], name, b, n);
    }
    if (bad) fputs("seeds_dis: could not write the seeds\n", stderr);
    return bad ? 1 : 0;
}
