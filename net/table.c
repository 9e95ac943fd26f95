/* table.c - the remote entities a receiver has heard: a fixed-size table (allocated once, so a
 * flood of new entity IDs cannot grow memory), found by entity ID through an open-addressed
 * index, each entity's last Entity State PDU kept for dead reckoning, reordered and duplicated
 * PDUs set aside, silent entities timed out (1278.1-2012 5.3.2.3: heartbeat x HBT_TIMEOUT_MPLIER). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dis_internal.h"

#define EMPTY UINT32_MAX

struct npsoff_dis_table {
    npsoff_dis_table_def def;
    npsoff_dis_remote *slots; /* capacity of them; id.site == 0 marks a free one */
    uint32_t *free_list;      /* free slot indices, a stack */
    size_t nfree;
    uint32_t *index; /* open addressing, linear probing: slot index or EMPTY */
    size_t mask;     /* index size - 1 (a power of two, at least twice capacity) */
    size_t count;
    npsoff_dis_counts counts;
};

npsoff_dis_table_def npsoff_dis_table_default_def(void) {
    npsoff_dis_table_def d;
    memset(&d, 0, sizeof d);
    d.capacity = 16384;
    d.exercise = 1;
    d.timing = npsoff_dis_default_timing();
    return d;
}

npsoff_status npsoff_dis_table_create(const npsoff_dis_table_def *def, npsoff_dis_table **out) {
    if (!out) return NPSOFF_ERR_ARGUMENT;
    *out = NULL;
    npsoff_dis_table_def d = def ? *def : npsoff_dis_table_default_def();
    /* Entity IDs are 48 bits, but a table past 2^24 entities is a typo, not an exercise. */
    if (d.capacity == 0 || d.capacity > (1u << 24) || !(d.timing.timeout_multiplier >= 0) ||
        !(d.timing.heartbeat >= 0))
        return NPSOFF_ERR_ARGUMENT;
    npsoff_dis_table *t = calloc(1, sizeof *t);
    if (!t) return NPSOFF_ERR_NOMEM;
    t->def = d;
    size_t isize = 16;
    while (isize < 2 * d.capacity)
        isize *= 2;
    t->mask = isize - 1;
    t->slots = calloc(d.capacity, sizeof *t->slots);
    t->free_list = malloc(d.capacity * sizeof *t->free_list);
    t->index = malloc(isize * sizeof *t->index);
    if (!t->slots || !t->free_list || !t->index) {
        npsoff_dis_table_destroy(t);
        return NPSOFF_ERR_NOMEM;
    }
    for (size_t i = 0; i < isize; i++)
        t->index[i] = EMPTY;
    for (size_t i = 0; i < d.capacity; i++)
        t->free_list[i] = (uint32_t)(d.capacity - 1 - i);
    t->nfree = d.capacity;
    *out = t;
    return NPSOFF_OK;
}

void npsoff_dis_table_destroy(npsoff_dis_table *t) {
    if (!t) return;
    free(t->slots);
    free(t->free_list);
    free(t->index);
    free(t);
}

/* A mixing of the 48-bit ID (splitmix64's finaliser): nearby IDs land far apart. */
static size_t hash(npsoff_dis_entity_id id) {
    uint64_t x = (uint64_t)id.site << 32 | (uint64_t)id.application << 16 | id.entity;
    x ^= x >> 30;
    x *= 0xBF58476D1CE4E5B9ull;
    x ^= x >> 27;
    x *= 0x94D049BB133111EBull;
    x ^= x >> 31;
    return (size_t)x;
}

/* The index position holding id, or the empty position where it would go. */
static size_t probe(const npsoff_dis_table *t, npsoff_dis_entity_id id) {
    size_t i = hash(id) & t->mask;
    while (t->index[i] != EMPTY && !dis_id_equal(t->slots[t->index[i]].id, id))
        i = (i + 1) & t->mask;
    return i;
}

/* Backward-shift deletion (Knuth 6.4, algorithm R): no tombstones, so probes stay short after
 * any number of entities come and go. */
static void unindex(npsoff_dis_table *t, size_t hole) {
    t->index[hole] = EMPTY;
    for (size_t j = (hole + 1) & t->mask; t->index[j] != EMPTY; j = (j + 1) & t->mask) {
        size_t home = hash(t->slots[t->index[j]].id) & t->mask;
        /* Move j into the hole if its home is not cyclically within (hole, j]. */
        bool stays = hole <= j ? (home > hole && home <= j) : (home > hole || home <= j);
        if (stays) continue;
        t->index[hole] = t->index[j];
        t->index[j] = EMPTY;
        hole = j;
    }
}

static double heartbeat_of(const npsoff_dis_table *t, const npsoff_dis_entity_type *type) {
    return t->def.timing.heartbeat > 0 ? t->def.timing.heartbeat : npsoff_dis_heartbeat(type);
}

static void apply(npsoff_dis_table *t, npsoff_dis_remote *r, const npsoff_dis_entity_state *es, double now) {
    r->type = es->type;
    r->force = es->force;
    memcpy(r->marking, es->marking, sizeof r->marking);
    r->appearance = es->appearance;
    r->algorithm = (npsoff_dis_dr)es->dr_algorithm;
    r->timestamp = es->header.timestamp;
    r->received = now;
    r->heartbeat = heartbeat_of(t, &es->type);
    npsoff_dis_motion_from_pdu(es, &r->motion);
    r->pdus++;
    t->counts.accepted++;
}

static void entity_state(npsoff_dis_table *t, const npsoff_dis_entity_state *es, double now) {
    if (!t->def.any_exercise && es->header.exercise != t->def.exercise) {
        t->counts.other_exercise++;
        return;
    }
    if (t->def.own_site && es->id.site == t->def.own_site && es->id.application == t->def.own_application) {
        t->counts.own++;
        return;
    }
    size_t i = probe(t, es->id);
    if (t->index[i] != EMPTY) {
        npsoff_dis_remote *r = &t->slots[t->index[i]];
        double d = npsoff_dis_timestamp_diff(r->timestamp, es->header.timestamp);
        if (es->header.timestamp == r->timestamp) {
            t->counts.duplicates++;
            return;
        }
        /* Older than the PDU applied, but not so much older that the sender must have started
         * again (or the timestamps' hour wrapped): a reordered PDU. */
        if (d < 0 && d > -(r->heartbeat * t->def.timing.timeout_multiplier)) {
            t->counts.stale++;
            return;
        }
        apply(t, r, es, now);
        return;
    }
    if (!t->nfree) {
        t->counts.full++;
        return;
    }
    uint32_t s = t->free_list[--t->nfree];
    npsoff_dis_remote *r = &t->slots[s];
    uint32_t generation = r->generation + 1;
    memset(r, 0, sizeof *r);
    r->id = es->id;
    r->generation = generation;
    t->index[i] = s;
    t->count++;
    apply(t, r, es, now);
}

static void reject(npsoff_dis_table *t, npsoff_dis_reason r) {
    t->counts.rejected[r]++;
    t->counts.rejected_total++;
}

npsoff_dis_reason npsoff_dis_table_receive(npsoff_dis_table *t, const void *buf, size_t n, double now,
                                           npsoff_dis_detonation_fn on_detonation, void *user) {
    t->counts.datagrams++;
    size_t off = 0, len = 0;
    const uint8_t *pdu = NULL;
    for (;;) {
        npsoff_dis_reason r = npsoff_dis_next_pdu(buf, n, &off, &pdu, &len);
        if (r == NPSOFF_DIS_REASON_COUNT) return NPSOFF_DIS_OK;
        if (r != NPSOFF_DIS_OK) {
            reject(t, r);
            return r;
        }
        t->counts.pdus++;
        if (pdu[2] == NPSOFF_DIS_PDU_ENTITY_STATE) {
            npsoff_dis_entity_state es;
            r = npsoff_dis_decode_entity_state(pdu, len, &es);
            if (r != NPSOFF_DIS_OK) {
                reject(t, r);
                return r;
            }
            entity_state(t, &es, now);
        } else if (pdu[2] == NPSOFF_DIS_PDU_DETONATION) {
            npsoff_dis_detonation d;
            r = npsoff_dis_decode_detonation(pdu, len, &d);
            if (r != NPSOFF_DIS_OK) {
                reject(t, r);
                return r;
            }
            if (!t->def.any_exercise && d.header.exercise != t->def.exercise) {
                t->counts.other_exercise++;
            } else if (t->def.own_site && d.firing.site == t->def.own_site &&
                       d.firing.application == t->def.own_application) {
                t->counts.own++;
            } else {
                t->counts.detonations++;
                if (on_detonation) on_detonation(&d, user);
            }
        } else {
            t->counts.other_types++;
        }
    }
}

static void remove_slot(npsoff_dis_table *t, uint32_t s) {
    npsoff_dis_remote *r = &t->slots[s];
    unindex(t, probe(t, r->id));
    r->id.site = 0;
    r->ghost = NPSOFF_NULL_OBJECT;
    t->free_list[t->nfree++] = s;
    t->count--;
}

size_t npsoff_dis_table_expire(npsoff_dis_table *t, double now, npsoff_dis_gone_fn on_gone, void *user) {
    size_t gone = 0;
    for (uint32_t s = 0; s < t->def.capacity; s++) {
        npsoff_dis_remote *r = &t->slots[s];
        if (!r->id.site) continue;
        if (now - r->received <= r->heartbeat * t->def.timing.timeout_multiplier) continue;
        if (on_gone) on_gone(r, user);
        remove_slot(t, s);
        t->counts.timed_out++;
        gone++;
    }
    return gone;
}

size_t npsoff_dis_table_count(const npsoff_dis_table *t) { return t->count; }

const npsoff_dis_remote *npsoff_dis_table_next(const npsoff_dis_table *t, size_t *cursor) {
    for (size_t s = *cursor; s < t->def.capacity; s++)
        if (t->slots[s].id.site) {
            *cursor = s + 1;
            return &t->slots[s];
        }
    *cursor = t->def.capacity;
    return NULL;
}

const npsoff_dis_remote *npsoff_dis_table_find(const npsoff_dis_table *t, npsoff_dis_entity_id id) {
    if (!dis_id_valid(id)) return NULL;
    size_t i = probe(t, id);
    return t->index[i] == EMPTY ? NULL : &t->slots[t->index[i]];
}

void npsoff_dis_table_set_ghost(npsoff_dis_table *t, npsoff_dis_entity_id id, npsoff_object_id ghost) {
    npsoff_dis_remote *r = (npsoff_dis_remote *)npsoff_dis_table_find(t, id);
    if (r) r->ghost = ghost;
}

void npsoff_dis_table_counts(const npsoff_dis_table *t, npsoff_dis_counts *out) { *out = t->counts; }

double npsoff_dis_remote_age(const npsoff_dis_remote *r, double now) {
    if (!npsoff_dis_timestamp_absolute(r->timestamp)) return now - r->received;
    /* An absolute timestamp is the time past the UTC hour: the age is now's time past the hour
     * less it, the hour's wrap taken into account. */
    double d = fmod(now, 3600.0) - npsoff_dis_timestamp_seconds(r->timestamp);
    if (d >= 1800) d -= 3600;
    if (d < -1800) d += 3600;
    return d;
}

void npsoff_dis_remote_at(const npsoff_dis_remote *r, double now, npsoff_dis_motion *out) {
    npsoff_dis_dr_extrapolate(r->algorithm, &r->motion, npsoff_dis_remote_age(r, now), out);
}
