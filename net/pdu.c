/* pdu.c - the DIS codec: Entity State and Detonation PDUs to and from their big-endian bytes
 * (IEEE 1278.1-2012 7.2.2 and 7.3.3), PDU bundles, markings and timestamps.  Pure functions:
 * no allocation, no I/O; every length is checked before a byte is read. */
#include <math.h>
#include <string.h>

#include "dis_internal.h"

static const char *const reason_names[] = {
#define NAME(id, name, what) name,
    NPSOFF_DIS_REASONS(NAME)
#undef NAME
};
static const char *const reason_messages[] = {
#define WHAT(id, name, what) what,
    NPSOFF_DIS_REASONS(WHAT)
#undef WHAT
};

const char *npsoff_dis_reason_name(npsoff_dis_reason reason) {
    return (unsigned)reason < NPSOFF_DIS_REASON_COUNT ? reason_names[reason] : "unknown";
}

const char *npsoff_dis_reason_message(npsoff_dis_reason reason) {
    return (unsigned)reason < NPSOFF_DIS_REASON_COUNT ? reason_messages[reason] : "unknown reason";
}

/* ---- records ---- */

static void get_id(const uint8_t *p, npsoff_dis_entity_id *id) {
    id->site = dis_get16(p);
    id->application = dis_get16(p + 2);
    id->entity = dis_get16(p + 4);
}

static void put_id(uint8_t *p, npsoff_dis_entity_id id) {
    dis_put16(p, id.site);
    dis_put16(p + 2, id.application);
    dis_put16(p + 4, id.entity);
}

static void get_type(const uint8_t *p, npsoff_dis_entity_type *t) {
    t->kind = p[0];
    t->domain = p[1];
    t->country = dis_get16(p + 2);
    t->category = p[4];
    t->subcategory = p[5];
    t->specific = p[6];
    t->extra = p[7];
}

static void put_type(uint8_t *p, const npsoff_dis_entity_type *t) {
    p[0] = t->kind;
    p[1] = t->domain;
    dis_put16(p + 2, t->country);
    p[4] = t->category;
    p[5] = t->subcategory;
    p[6] = t->specific;
    p[7] = t->extra;
}

static void get_f3(const uint8_t *p, float v[3]) {
    for (int k = 0; k < 3; k++)
        v[k] = dis_getf(p + 4 * k);
}

static void put_f3(uint8_t *p, const float v[3]) {
    for (int k = 0; k < 3; k++)
        dis_putf(p + 4 * k, v[k]);
}

static void get_d3(const uint8_t *p, double v[3]) {
    for (int k = 0; k < 3; k++)
        v[k] = dis_getd(p + 8 * k);
}

static void put_d3(uint8_t *p, const double v[3]) {
    for (int k = 0; k < 3; k++)
        dis_putd(p + 8 * k, v[k]);
}

static bool finite_f3(const float v[3]) { return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]); }

/* ---- the header and bundles ---- */

npsoff_dis_reason npsoff_dis_decode_header(const void *buf, size_t n, npsoff_dis_header *out) {
    const uint8_t *p = buf;
    if (!p || n < NPSOFF_DIS_HEADER_SIZE) return NPSOFF_DIS_TRUNCATED;
    npsoff_dis_header h;
    h.version = p[0];
    h.exercise = p[1];
    h.type = p[2];
    h.family = p[3];
    h.timestamp = dis_get32(p + 4);
    h.length = dis_get16(p + 8);
    h.status = p[10];
    h.padding = p[11];
    if (out) *out = h;
    if (h.length < NPSOFF_DIS_HEADER_SIZE || h.length > n) return NPSOFF_DIS_BAD_LENGTH;
    return NPSOFF_DIS_OK;
}

static void put_header(uint8_t *p, const npsoff_dis_header *h, uint8_t type, uint8_t family, size_t length) {
    p[0] = h->version;
    p[1] = h->exercise;
    p[2] = type;
    p[3] = family;
    dis_put32(p + 4, h->timestamp);
    dis_put16(p + 8, (uint16_t)length);
    p[10] = h->status;
    p[11] = h->padding;
}

static bool all_zero(const uint8_t *p, size_t n) {
    for (size_t i = 0; i < n; i++)
        if (p[i]) return false;
    return true;
}

npsoff_dis_reason npsoff_dis_next_pdu(const void *buf, size_t n, size_t *offset, const uint8_t **pdu,
                                      size_t *len) {
    const uint8_t *p = buf;
    size_t off = *offset;
    if (off >= n) return NPSOFF_DIS_REASON_COUNT;
    size_t left = n - off;
    /* After a PDU, fewer than 8 zero bytes are the padding that aligns a bundle's PDUs to 64
     * bits; a datagram of nothing but zeros is not a PDU. */
    if (off > 0 && left < 8 && all_zero(p + off, left)) {
        *offset = n;
        return NPSOFF_DIS_REASON_COUNT;
    }
    if (left < NPSOFF_DIS_HEADER_SIZE) return off > 0 ? NPSOFF_DIS_TRAILING : NPSOFF_DIS_TRUNCATED;
    npsoff_dis_header h;
    npsoff_dis_reason r = npsoff_dis_decode_header(p + off, left, &h);
    if (r != NPSOFF_DIS_OK) return r;
    *pdu = p + off;
    *len = h.length;
    *offset = off + h.length;
    return NPSOFF_DIS_OK;
}

/* The checks every PDU type shares: version, family, then the size with its nvp records (the
 * count at byte nvp_at, read only once the fixed part is known to be there). */
static npsoff_dis_reason check_common(const uint8_t *p, const npsoff_dis_header *h, uint8_t type,
                                      uint8_t family, size_t fixed, size_t nvp_at, uint8_t *nvp) {
    if (h->type != type) return NPSOFF_DIS_WRONG_TYPE;
    if (h->version != 6 && h->version != 7) return NPSOFF_DIS_BAD_VERSION;
    if (h->family != family) return NPSOFF_DIS_BAD_FAMILY;
    if (h->length < fixed) return NPSOFF_DIS_BAD_SIZE;
    *nvp = p[nvp_at];
    if (h->length != fixed + (size_t)*nvp * NPSOFF_DIS_VP_SIZE) return NPSOFF_DIS_BAD_SIZE;
    return NPSOFF_DIS_OK;
}

/* ---- Entity State ---- */

npsoff_dis_reason npsoff_dis_decode_entity_state(const void *buf, size_t n, npsoff_dis_entity_state *out) {
    const uint8_t *p = buf;
    npsoff_dis_entity_state es;
    memset(&es, 0, sizeof es);
    npsoff_dis_reason r = npsoff_dis_decode_header(p, n, &es.header);
    if (r != NPSOFF_DIS_OK) return r;
    r = check_common(p, &es.header, NPSOFF_DIS_PDU_ENTITY_STATE, NPSOFF_DIS_FAMILY_ENTITY_INFORMATION,
                     NPSOFF_DIS_ENTITY_STATE_SIZE, 19, &es.nvp);
    if (r != NPSOFF_DIS_OK) return r;
    get_id(p + 12, &es.id);
    es.force = p[18];
    get_type(p + 20, &es.type);
    get_type(p + 28, &es.alternative_type);
    get_f3(p + 36, es.velocity);
    get_d3(p + 48, es.location);
    get_f3(p + 72, es.orientation);
    es.appearance = dis_get32(p + 84);
    es.dr_algorithm = p[88];
    memcpy(es.dr_parameters, p + 89, sizeof es.dr_parameters);
    get_f3(p + 104, es.dr_acceleration);
    get_f3(p + 116, es.dr_angular_velocity);
    es.marking_charset = p[128];
    memcpy(es.marking, p + 129, NPSOFF_DIS_MARKING_CHARS);
    es.marking[NPSOFF_DIS_MARKING_CHARS] = '\0';
    es.capabilities = dis_get32(p + 140);
    es.vp = es.nvp ? p + NPSOFF_DIS_ENTITY_STATE_SIZE : NULL;
    if (!dis_id_valid(es.id)) return NPSOFF_DIS_BAD_ENTITY_ID;
    if (!finite_f3(es.velocity) || !dis_finite3(es.location) || !finite_f3(es.orientation) ||
        !finite_f3(es.dr_acceleration) || !finite_f3(es.dr_angular_velocity))
        return NPSOFF_DIS_NON_FINITE;
    if (es.dr_algorithm >= NPSOFF_DIS_DR_COUNT) return NPSOFF_DIS_BAD_DR;
    if (out) *out = es;
    return NPSOFF_DIS_OK;
}

npsoff_status npsoff_dis_encode_entity_state(const npsoff_dis_entity_state *es, void *buf, size_t cap,
                                             size_t *written) {
    if (!es || !buf || (es->nvp && !es->vp)) return NPSOFF_ERR_ARGUMENT;
    size_t length = NPSOFF_DIS_ENTITY_STATE_SIZE + (size_t)es->nvp * NPSOFF_DIS_VP_SIZE;
    if (length > cap) return NPSOFF_ERR_LIMIT;
    uint8_t *p = buf;
    put_header(p, &es->header, NPSOFF_DIS_PDU_ENTITY_STATE, NPSOFF_DIS_FAMILY_ENTITY_INFORMATION, length);
    put_id(p + 12, es->id);
    p[18] = es->force;
    p[19] = es->nvp;
    put_type(p + 20, &es->type);
    put_type(p + 28, &es->alternative_type);
    put_f3(p + 36, es->velocity);
    put_d3(p + 48, es->location);
    put_f3(p + 72, es->orientation);
    dis_put32(p + 84, es->appearance);
    p[88] = es->dr_algorithm;
    memcpy(p + 89, es->dr_parameters, sizeof es->dr_parameters);
    put_f3(p + 104, es->dr_acceleration);
    put_f3(p + 116, es->dr_angular_velocity);
    p[128] = es->marking_charset;
    memcpy(p + 129, es->marking, NPSOFF_DIS_MARKING_CHARS);
    dis_put32(p + 140, es->capabilities);
    if (es->nvp) memcpy(p + NPSOFF_DIS_ENTITY_STATE_SIZE, es->vp, (size_t)es->nvp * NPSOFF_DIS_VP_SIZE);
    if (written) *written = length;
    return NPSOFF_OK;
}

void npsoff_dis_marking_set(npsoff_dis_entity_state *es, const char *name) {
    memset(es->marking, 0, sizeof es->marking);
    es->marking_charset = 1;
    /* The ASCII character set: a byte outside the printable range (a UTF-8 sequence, a
     * control character) is sent as '?', so no receiver prints garbage. */
    for (size_t i = 0; name && name[i] && i < NPSOFF_DIS_MARKING_CHARS; i++) {
        unsigned char c = (unsigned char)name[i];
        es->marking[i] = c >= 32 && c < 127 ? (char)c : '?';
    }
}

/* ---- Detonation ---- */

npsoff_dis_reason npsoff_dis_decode_detonation(const void *buf, size_t n, npsoff_dis_detonation *out) {
    const uint8_t *p = buf;
    npsoff_dis_detonation d;
    memset(&d, 0, sizeof d);
    npsoff_dis_reason r = npsoff_dis_decode_header(p, n, &d.header);
    if (r != NPSOFF_DIS_OK) return r;
    r = check_common(p, &d.header, NPSOFF_DIS_PDU_DETONATION, NPSOFF_DIS_FAMILY_WARFARE,
                     NPSOFF_DIS_DETONATION_SIZE, 101, &d.nvp);
    if (r != NPSOFF_DIS_OK) return r;
    get_id(p + 12, &d.firing);
    get_id(p + 18, &d.target);
    get_id(p + 24, &d.munition);
    d.event.site = dis_get16(p + 30);
    d.event.application = dis_get16(p + 32);
    d.event.number = dis_get16(p + 34);
    get_f3(p + 36, d.velocity);
    get_d3(p + 48, d.location);
    get_type(p + 72, &d.descriptor_type);
    unsigned kind = (unsigned)(d.header.status >> 4) & 3u;
    /* DIS 6 has no status record: its descriptor is always a munition's. */
    if (d.header.version == 6) kind = NPSOFF_DIS_DETONATION_MUNITION;
    if (kind == NPSOFF_DIS_DETONATION_MUNITION) {
        d.warhead = dis_get16(p + 80);
        d.fuse = dis_get16(p + 82);
        d.quantity = dis_get16(p + 84);
        d.rate = dis_get16(p + 86);
    } else if (kind == NPSOFF_DIS_DETONATION_EXPLOSION) {
        d.explosive_material = dis_get16(p + 80);
        d.explosive_force = dis_getf(p + 84);
    }
    get_f3(p + 88, d.entity_location);
    d.result = p[100];
    d.padding = dis_get16(p + 102);
    d.vp = d.nvp ? p + NPSOFF_DIS_DETONATION_SIZE : NULL;
    if (kind == 3) return NPSOFF_DIS_BAD_DETONATION;
    if (!finite_f3(d.velocity) || !dis_finite3(d.location) || !finite_f3(d.entity_location) ||
        !isfinite(d.explosive_force))
        return NPSOFF_DIS_NON_FINITE;
    if (out) *out = d;
    return NPSOFF_DIS_OK;
}

npsoff_status npsoff_dis_encode_detonation(const npsoff_dis_detonation *d, void *buf, size_t cap,
                                           size_t *written) {
    if (!d || !buf || (d->nvp && !d->vp)) return NPSOFF_ERR_ARGUMENT;
    size_t length = NPSOFF_DIS_DETONATION_SIZE + (size_t)d->nvp * NPSOFF_DIS_VP_SIZE;
    if (length > cap) return NPSOFF_ERR_LIMIT;
    uint8_t *p = buf;
    memset(p, 0, NPSOFF_DIS_DETONATION_SIZE);
    put_header(p, &d->header, NPSOFF_DIS_PDU_DETONATION, NPSOFF_DIS_FAMILY_WARFARE, length);
    put_id(p + 12, d->firing);
    put_id(p + 18, d->target);
    put_id(p + 24, d->munition);
    dis_put16(p + 30, d->event.site);
    dis_put16(p + 32, d->event.application);
    dis_put16(p + 34, d->event.number);
    put_f3(p + 36, d->velocity);
    put_d3(p + 48, d->location);
    put_type(p + 72, &d->descriptor_type);
    unsigned kind = d->header.version == 6 ? 0u : (unsigned)(d->header.status >> 4) & 3u;
    if (kind == NPSOFF_DIS_DETONATION_MUNITION) {
        dis_put16(p + 80, d->warhead);
        dis_put16(p + 82, d->fuse);
        dis_put16(p + 84, d->quantity);
        dis_put16(p + 86, d->rate);
    } else if (kind == NPSOFF_DIS_DETONATION_EXPLOSION) {
        dis_put16(p + 80, d->explosive_material);
        dis_putf(p + 84, d->explosive_force);
    }
    put_f3(p + 88, d->entity_location);
    p[100] = d->result;
    p[101] = d->nvp;
    dis_put16(p + 102, d->padding);
    if (d->nvp) memcpy(p + NPSOFF_DIS_DETONATION_SIZE, d->vp, (size_t)d->nvp * NPSOFF_DIS_VP_SIZE);
    if (written) *written = length;
    return NPSOFF_OK;
}

/* ---- timestamps ---- */

#define DIS_TICKS 2147483648.0 /* 2^31 units per hour */

uint32_t npsoff_dis_timestamp(double seconds, bool absolute) {
    double s = fmod(seconds, 3600.0);
    if (!(s >= 0)) s = isfinite(s) ? s + 3600.0 : 0.0;
    double units = floor(s / 3600.0 * DIS_TICKS);
    uint32_t u = units >= DIS_TICKS ? 0x7FFFFFFFu : (uint32_t)units;
    return u << 1 | (absolute ? 1u : 0u);
}

double npsoff_dis_timestamp_seconds(uint32_t timestamp) {
    return (double)(timestamp >> 1) * (3600.0 / DIS_TICKS);
}

double npsoff_dis_timestamp_diff(uint32_t a, uint32_t b) {
    /* The difference of the 31-bit counts, taken modulo 2^31 into [-2^30, 2^30). */
    uint32_t d = ((b >> 1) - (a >> 1)) & 0x7FFFFFFFu;
    int64_t s = d >= 0x40000000u ? (int64_t)d - 0x80000000LL : (int64_t)d;
    return (double)s * (3600.0 / DIS_TICKS);
}
