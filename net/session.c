/* session.c - one program's part in a DIS exercise: a socket, the world frame, the objects of an
 * environment it publishes, the remote entities it hears (and their ghosts), and detonations
 * both ways.  A program calls npsoff_dis_session_poll once a frame or a step. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <arpa/inet.h>
#include <netinet/in.h>

#include "dis_internal.h"

typedef struct published {
    npsoff_object_id object;
    npsoff_dis_local local;
    double last_t, last_v[3]; /* the origin's world velocity at the last poll */
    bool has_last;
    bool still;      /* sent at rest (npsoff_dis_session_set_still) */
    double world[3]; /* its origin at the last poll, world frame (areas of interest) */
    bool has_world;
} published;

struct npsoff_dis_session {
    npsoff_dis_def def;
    npsoff_dis_socket *socket;
    npsoff_dis_frame *frame;
    npsoff_dis_table *table;
    published *pub;
    size_t npub, pub_cap;
    uint16_t next_entity;
    uint16_t next_event;
    bool started;
    double wall0; /* real time: the wall clock at simulated time 0 */
    /* areas of interest: the groups joined, and those wanted but not joined */
    bool aoi;
    uint32_t joined[NPSOFF_DIS_AOI_MAX_GROUPS];
    size_t njoined;
    uint64_t aoi_missed;
};

npsoff_dis_def npsoff_dis_default_def(void) {
    npsoff_dis_def d;
    memset(&d, 0, sizeof d);
    d.socket = npsoff_dis_socket_default_def();
    d.site = 1;
    d.application = 1;
    d.exercise = 1;
    d.timing = npsoff_dis_default_timing();
    d.algorithm = NPSOFF_DIS_DR_RVW;
    d.capacity = 16384;
    d.ghosts = true;
    d.detonations = true;
    d.blast = npsoff_dis_blast_default_def();
    return d;
}

static double wall_now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

npsoff_status npsoff_dis_session_create(const npsoff_dis_def *def, npsoff_dis_session **out, char *msg,
                                        size_t cap) {
    if (!out || !def) return NPSOFF_ERR_ARGUMENT;
    *out = NULL;
    if (!def->site || def->site == 0xFFFF || !def->application || def->application == 0xFFFF ||
        (unsigned)def->algorithm >= NPSOFF_DIS_DR_COUNT) {
        if (msg && cap)
            snprintf(msg, cap, "a site and an application are 1 to 65534, and the algorithm 0 to 9");
        return NPSOFF_ERR_ARGUMENT;
    }
    bool aoi = def->aoi.cell != 0;
    if (aoi) {
        struct in_addr a;
        if (!(def->aoi.cell > 0) || !isfinite(def->aoi.cell) || !def->aoi.columns || !def->socket.address ||
            inet_pton(AF_INET, def->socket.address, &a) != 1 || !IN_MULTICAST(ntohl(a.s_addr)) ||
            def->aoi.base != ntohl(a.s_addr) || !isfinite(def->aoi_center[0]) ||
            !isfinite(def->aoi_center[1])) {
            if (msg && cap)
                snprintf(msg, cap,
                         "areas of interest need a multicast group as the address (their first group), a "
                         "cell size > 0 m and at least one column");
            return NPSOFF_ERR_ARGUMENT;
        }
        uint64_t last = (uint64_t)def->aoi.base + (uint64_t)def->aoi.columns * def->aoi.columns - 1;
        if (last > 0xEFFFFFFFu) {
            if (msg && cap)
                snprintf(msg, cap, "%u x %u areas of interest from the group given pass 239.255.255.255",
                         def->aoi.columns, def->aoi.columns);
            return NPSOFF_ERR_ARGUMENT;
        }
        unsigned side = 2 * def->aoi_radius + 1;
        if ((uint64_t)side * side > NPSOFF_DIS_AOI_MAX_GROUPS) {
            if (msg && cap)
                snprintf(msg, cap,
                         "an area-of-interest radius of %u cells is %u groups to join, more than the %d a "
                         "socket may join (Linux's net.ipv4.igmp_max_memberships)",
                         def->aoi_radius, side * side, NPSOFF_DIS_AOI_MAX_GROUPS);
            return NPSOFF_ERR_ARGUMENT;
        }
    }
    npsoff_dis_session *s = calloc(1, sizeof *s);
    if (!s) return NPSOFF_ERR_NOMEM;
    s->def = *def;
    s->aoi = aoi;
    s->next_entity = 1;
    npsoff_status st = npsoff_dis_frame_create(&def->origin, &s->frame, msg, cap);
    if (st == NPSOFF_OK) {
        npsoff_dis_table_def td = npsoff_dis_table_default_def();
        td.capacity = def->capacity ? def->capacity : td.capacity;
        td.exercise = def->exercise;
        td.own_site = def->site;
        td.own_application = def->application;
        td.timing = def->timing;
        st = npsoff_dis_table_create(&td, &s->table);
        if (st != NPSOFF_OK && msg && cap) snprintf(msg, cap, "cannot make the table of remote entities");
    }
    if (st == NPSOFF_OK) st = npsoff_dis_socket_open(&def->socket, &s->socket, msg, cap);
    if (st != NPSOFF_OK) {
        npsoff_dis_session_destroy(s);
        return st;
    }
    if (aoi && !def->socket.send_only) {
        /* The socket joined the first group when it opened: that is the cell (0, 0), which the
         * first poll leaves unless it is near. */
        s->joined[0] = def->aoi.base;
        s->njoined = 1;
    }
    s->def.socket.address = NULL; /* the caller's string: not needed past the open */
    s->def.socket.interface = NULL;
    *out = s;
    return NPSOFF_OK;
}

void npsoff_dis_session_destroy(npsoff_dis_session *s) {
    if (!s) return;
    npsoff_dis_socket_close(s->socket);
    npsoff_dis_table_destroy(s->table);
    npsoff_dis_frame_destroy(s->frame);
    free(s->pub);
    free(s);
}

npsoff_status npsoff_dis_session_publish(npsoff_dis_session *s, npsoff_env *env, npsoff_object_id object,
                                         uint16_t entity, const npsoff_dis_entity_type *type,
                                         const char *marking, npsoff_dis_entity_id *out) {
    if (!s || !env || !npsoff_object_valid(env, object)) return NPSOFF_ERR_ARGUMENT;
    if (!entity) {
        /* The next number no published entity has. */
        for (bool taken = true; taken;) {
            taken = false;
            for (size_t i = 0; i < s->npub; i++)
                if (s->pub[i].local.def.id.entity == s->next_entity) taken = true;
            if (taken) s->next_entity++;
            if (s->next_entity == 0xFFFF) return NPSOFF_ERR_LIMIT;
        }
        entity = s->next_entity++;
    }
    if (entity == 0xFFFF) return NPSOFF_ERR_ARGUMENT;
    for (size_t i = 0; i < s->npub; i++)
        if (s->pub[i].local.def.id.entity == entity) return NPSOFF_ERR_CONFLICT;
    if (s->npub == s->pub_cap) {
        size_t cap = s->pub_cap ? 2 * s->pub_cap : 4;
        published *p = realloc(s->pub, cap * sizeof *p);
        if (!p) return NPSOFF_ERR_NOMEM;
        s->pub = p;
        s->pub_cap = cap;
    }
    npsoff_dis_local_def d = npsoff_dis_local_default_def();
    d.id = (npsoff_dis_entity_id){s->def.site, s->def.application, entity};
    d.exercise = s->def.exercise;
    d.force = 1;
    if (type) d.type = *type;
    d.marking = marking ? marking : npsoff_object_name(env, object);
    d.algorithm = s->def.algorithm;
    d.timing = s->def.timing;
    published *p = &s->pub[s->npub];
    memset(p, 0, sizeof *p);
    p->object = object;
    npsoff_status st = npsoff_dis_local_init(&p->local, &d);
    if (st != NPSOFF_OK) return st;
    s->npub++;
    if (out) *out = d.id;
    return NPSOFF_OK;
}

double npsoff_dis_session_clock(const npsoff_dis_session *s, double t) {
    if (!s->def.absolute_time) return t;
    return (s->started ? s->wall0 : wall_now() - t) + t;
}

/* ---- a poll ---- */

typedef struct poll_ctx {
    npsoff_dis_session *s;
    npsoff_env *env;
    npsoff_dis_poll_report *rep;
    npsoff_status st;
} poll_ctx;

static void on_detonation(const npsoff_dis_detonation *d, void *user) {
    poll_ctx *c = user;
    c->rep->detonations++;
    if (!c->env || !c->s->def.detonations) return;
    bool fired = false;
    npsoff_status st = npsoff_dis_detonate(c->env, c->s->frame, d, &c->s->def.blast, &fired, NULL);
    if (st != NPSOFF_OK) c->st = st;
    if (fired) c->rep->explosions++;
}

static void on_gone(const npsoff_dis_remote *r, void *user) {
    poll_ctx *c = user;
    c->rep->gone++;
    if (c->env && c->s->def.ghosts) npsoff_dis_ghost_remove(c->env, r);
}

/* The truth of a published object: its origin (what DIS locates), geocentric. */
static npsoff_status truth_of(npsoff_dis_session *s, npsoff_env *env, published *p, double t,
                              npsoff_dis_truth *tr) {
    npsoff_object_state st;
    double com[3];
    npsoff_status rc = npsoff_object_get_state(env, p->object, &st);
    if (rc == NPSOFF_OK) rc = npsoff_object_get(env, p->object, NPSOFF_WORLD_CENTER_OF_MASS, com);
    if (rc != NPSOFF_OK) return rc;
    /* The origin's velocity: the centre of mass's plus omega x (origin - centre), omega in
     * world axes. */
    double r[9], w[3], rel[3], v[3];
    npsoff_dis_quat_to_geocentric(s->frame, st.orientation, r); /* (used below) */
    double q0 = st.orientation[0], q1 = st.orientation[1], q2 = st.orientation[2], q3 = st.orientation[3];
    double m[9] = {1 - 2 * (q2 * q2 + q3 * q3), 2 * (q1 * q2 - q0 * q3),     2 * (q1 * q3 + q0 * q2),
                   2 * (q1 * q2 + q0 * q3),     1 - 2 * (q1 * q1 + q3 * q3), 2 * (q2 * q3 - q0 * q1),
                   2 * (q1 * q3 - q0 * q2),     2 * (q2 * q3 + q0 * q1),     1 - 2 * (q1 * q1 + q2 * q2)};
    dis_mat_vec(m, st.angular_velocity, w);
    for (int k = 0; k < 3; k++)
        rel[k] = st.position[k] - com[k];
    v[0] = st.linear_velocity[0] + w[1] * rel[2] - w[2] * rel[1];
    v[1] = st.linear_velocity[1] + w[2] * rel[0] - w[0] * rel[2];
    v[2] = st.linear_velocity[2] + w[0] * rel[1] - w[1] * rel[0];
    double a[3] = {0, 0, 0};
    if (p->has_last && t > p->last_t)
        for (int k = 0; k < 3; k++)
            a[k] = (v[k] - p->last_v[k]) / (t - p->last_t);
    memcpy(p->last_v, v, sizeof v);
    p->last_t = t;
    p->has_last = true;
    memcpy(p->world, st.position, sizeof p->world);
    p->has_world = true;
    if (p->still) {
        /* At rest where it is: what a paused simulation's receivers should extrapolate. */
        memset(v, 0, sizeof v);
        memset(a, 0, sizeof a);
        memset(st.angular_velocity, 0, sizeof st.angular_velocity);
        memset(p->last_v, 0, sizeof p->last_v);
    }
    npsoff_dis_world_to_geocentric(s->frame, st.position, tr->position);
    npsoff_dis_world_vector_to_geocentric(s->frame, v, tr->velocity);
    npsoff_dis_world_vector_to_geocentric(s->frame, a, tr->acceleration);
    memcpy(tr->orientation, r, sizeof r);
    npsoff_dis_object_to_body(st.angular_velocity, tr->angular_velocity);
    return NPSOFF_OK;
}

/* ---- areas of interest ---- */

static bool has_group(const uint32_t *g, size_t n, uint32_t x) {
    for (size_t i = 0; i < n; i++)
        if (g[i] == x) return true;
    return false;
}

/* Joins the groups near the published objects (or the centre, with none) and leaves the rest. */
static void aoi_update(npsoff_dis_session *s, npsoff_env *env) {
    uint32_t want[NPSOFF_DIS_AOI_MAX_GROUPS], near[NPSOFF_DIS_AOI_MAX_GROUPS];
    size_t nwant = 0;
    uint64_t missed = 0;
    bool any = false;
    for (size_t i = 0; i <= s->npub; i++) {
        double w[3];
        if (i < s->npub) {
            published *p = &s->pub[i];
            if (env && npsoff_object_valid(env, p->object) &&
                npsoff_object_get(env, p->object, NPSOFF_POSITION, w) == NPSOFF_OK)
                ;
            else if (p->has_world)
                memcpy(w, p->world, sizeof w);
            else
                continue;
        } else {
            if (any) break;
            w[0] = s->def.aoi_center[0], w[1] = 0, w[2] = s->def.aoi_center[1];
        }
        any = true;
        size_t n =
            npsoff_dis_aoi_groups_near(&s->def.aoi, w, s->def.aoi_radius, near, NPSOFF_DIS_AOI_MAX_GROUPS);
        for (size_t k = 0; k < n; k++) {
            if (has_group(want, nwant, near[k])) continue;
            if (nwant < NPSOFF_DIS_AOI_MAX_GROUPS)
                want[nwant++] = near[k];
            else
                missed++;
        }
    }
    size_t kept = 0;
    for (size_t i = 0; i < s->njoined; i++) {
        if (has_group(want, nwant, s->joined[i]))
            s->joined[kept++] = s->joined[i];
        else
            npsoff_dis_socket_leave(s->socket, s->joined[i]);
    }
    s->njoined = kept;
    for (size_t k = 0; k < nwant; k++) {
        if (has_group(s->joined, s->njoined, want[k])) continue;
        if (npsoff_dis_socket_join(s->socket, want[k]) == NPSOFF_OK)
            s->joined[s->njoined++] = want[k];
        else
            missed++;
    }
    s->aoi_missed += missed;
}

const uint32_t *npsoff_dis_session_aoi_groups(const npsoff_dis_session *s, size_t *n, uint64_t *missed) {
    if (n) *n = s ? s->njoined : 0;
    if (missed) *missed = s ? s->aoi_missed : 0;
    return s ? s->joined : NULL;
}

npsoff_status npsoff_dis_session_rebind(npsoff_dis_session *s, size_t i, npsoff_object_id object,
                                        const npsoff_dis_entity_type *type, const char *marking) {
    if (!s || i >= s->npub) return NPSOFF_ERR_ARGUMENT;
    published *p = &s->pub[i];
    npsoff_dis_local_def d = p->local.def;
    char keep[NPSOFF_DIS_MARKING_CHARS + 1];
    snprintf(keep, sizeof keep, "%s", p->local.marking);
    d.marking = marking ? marking : keep;
    if (type) d.type = *type;
    bool still = p->still;
    npsoff_dis_local fresh;
    npsoff_status st = npsoff_dis_local_init(&fresh, &d);
    if (st != NPSOFF_OK) return st;
    /* The receivers know the last PDU: the counts go on, and the next poll sends at once. */
    fresh.pdus = p->local.pdus;
    memcpy(fresh.by_reason, p->local.by_reason, sizeof fresh.by_reason);
    memset(p, 0, sizeof *p);
    p->object = object;
    p->local = fresh;
    p->local.def.marking = p->local.marking;
    p->still = still;
    npsoff_dis_local_force_send(&p->local);
    return NPSOFF_OK;
}

npsoff_status npsoff_dis_session_set_still(npsoff_dis_session *s, size_t i, bool still) {
    if (!s || i >= s->npub) return NPSOFF_ERR_ARGUMENT;
    published *p = &s->pub[i];
    if (p->still != still) {
        p->still = still;
        p->has_last = false;
        npsoff_dis_local_force_send(&p->local); /* the receivers learn at once */
    }
    return NPSOFF_OK;
}

void npsoff_dis_session_forget_ghosts(npsoff_dis_session *s) {
    if (!s) return;
    size_t cursor = 0;
    const npsoff_dis_remote *r;
    while ((r = npsoff_dis_table_next(s->table, &cursor)) != NULL)
        npsoff_dis_table_set_ghost(s->table, r->id, NPSOFF_NULL_OBJECT);
}

npsoff_status npsoff_dis_session_poll(npsoff_dis_session *s, npsoff_env *env, double t,
                                      npsoff_dis_reject_fn on_reject, void *user,
                                      npsoff_dis_poll_report *report) {
    if (!s || !isfinite(t)) return NPSOFF_ERR_ARGUMENT;
    npsoff_dis_poll_report rep;
    memset(&rep, 0, sizeof rep);
    if (!s->started) {
        s->wall0 = wall_now() - t;
        s->started = true;
    }
    double now = npsoff_dis_session_clock(s, t);
    if (s->aoi && !s->def.socket.send_only) aoi_update(s, env);
    poll_ctx c = {s, env, &rep, NPSOFF_OK};
    size_t before = npsoff_dis_table_count(s->table);
    npsoff_status io = NPSOFF_OK;
    /* Drain what waits, but a flood ends a poll after 256 batches: the step must go on. */
    for (int batch = 0; batch < 256; batch++) {
        npsoff_dis_datagram dg[64];
        size_t n = 0;
        io = npsoff_dis_socket_receive(s->socket, dg, 64, &n);
        if (io != NPSOFF_OK || n == 0) break;
        for (size_t i = 0; i < n; i++) {
            rep.received++;
            /* Real time: the kernel's arrival time; otherwise the simulated clock's now. */
            double at = s->def.absolute_time ? dg[i].received : now;
            npsoff_dis_reason why =
                npsoff_dis_table_receive(s->table, dg[i].bytes, dg[i].size, at, on_detonation, &c);
            if (why != NPSOFF_DIS_OK) {
                rep.rejected++;
                if (on_reject) on_reject(&dg[i], why, user);
            }
        }
    }
    size_t after = npsoff_dis_table_count(s->table);
    rep.appeared = after > before ? after - before : 0;
    npsoff_dis_table_expire(s->table, now, on_gone, &c);
    if (env && s->def.ghosts) {
        npsoff_status st =
            npsoff_dis_ghosts_sync(s->table, env, s->frame, now, s->def.models, s->def.nmodels);
        if (st != NPSOFF_OK && c.st == NPSOFF_OK) c.st = st;
    }
    uint32_t stamp = s->def.absolute_time ? npsoff_dis_timestamp(now, true) : npsoff_dis_timestamp(t, false);
    for (size_t i = 0; env && i < s->npub; i++) {
        published *p = &s->pub[i];
        npsoff_dis_truth tr;
        if (!npsoff_object_valid(env, p->object) || truth_of(s, env, p, t, &tr) != NPSOFF_OK) continue;
        uint8_t buf[NPSOFF_DIS_ENTITY_STATE_SIZE];
        size_t len = 0;
        if (npsoff_dis_local_update(&p->local, t, stamp, &tr, buf, &len) == NPSOFF_DIS_SEND_NONE) continue;
        npsoff_status sent =
            s->aoi
                ? npsoff_dis_socket_send_to(s->socket, npsoff_dis_aoi_group(&s->def.aoi, p->world), buf, len)
                : npsoff_dis_socket_send(s->socket, buf, len);
        if (sent == NPSOFF_OK)
            rep.sent++;
        else
            io = NPSOFF_ERR_IO;
    }
    if (report) *report = rep;
    return c.st != NPSOFF_OK ? c.st : io;
}

npsoff_status npsoff_dis_session_send_detonation(npsoff_dis_session *s, double t, const double world[3],
                                                 double magnitude) {
    if (!s || !world || !dis_finite3(world) || !isfinite(magnitude)) return NPSOFF_ERR_ARGUMENT;
    if (!s->started) {
        s->wall0 = wall_now() - t;
        s->started = true;
    }
    npsoff_dis_detonation d;
    memset(&d, 0, sizeof d);
    d.header.version = NPSOFF_DIS_VERSION;
    d.header.exercise = s->def.exercise;
    d.header.timestamp = s->def.absolute_time ? npsoff_dis_timestamp(npsoff_dis_session_clock(s, t), true)
                                              : npsoff_dis_timestamp(t, false);
    d.header.status = NPSOFF_DIS_DETONATION_EXPLOSION << 4;
    /* No entity fired it: the firing ID names our simulation with entity 0 (NO_ENTITY). */
    d.firing = (npsoff_dis_entity_id){s->def.site, s->def.application, 0};
    if (++s->next_event == 0) s->next_event = 1;
    d.event = (npsoff_dis_event_id){s->def.site, s->def.application, s->next_event};
    npsoff_dis_world_to_geocentric(s->frame, world, d.location);
    d.explosive_force = (float)npsoff_dis_blast_tnt(magnitude);
    d.result = 5; /* Detonation */
    uint8_t buf[NPSOFF_DIS_DETONATION_SIZE];
    size_t n = 0;
    npsoff_status st = npsoff_dis_encode_detonation(&d, buf, sizeof buf, &n);
    if (st != NPSOFF_OK) return st;
    /* With areas of interest, to the group of the cell it is in. */
    return s->aoi ? npsoff_dis_socket_send_to(s->socket, npsoff_dis_aoi_group(&s->def.aoi, world), buf, n)
                  : npsoff_dis_socket_send(s->socket, buf, n);
}

const npsoff_dis_table *npsoff_dis_session_table(const npsoff_dis_session *s) { return s->table; }
const npsoff_dis_frame *npsoff_dis_session_frame(const npsoff_dis_session *s) { return s->frame; }
npsoff_dis_socket *npsoff_dis_session_socket(npsoff_dis_session *s) { return s->socket; }

const npsoff_dis_local *npsoff_dis_session_local(const npsoff_dis_session *s, size_t i) {
    return s && i < s->npub ? &s->pub[i].local : NULL;
}

void npsoff_dis_entity_type_of_ir(const npsoff_ir *ir, npsoff_dis_entity_type *t) {
    memset(t, 0, sizeof *t);
    if (!ir) return;
    const uint16_t *e = ir->physics.dis_entity_type;
    *t = (npsoff_dis_entity_type){(uint8_t)e[0], (uint8_t)e[1], e[2],         (uint8_t)e[3],
                                  (uint8_t)e[4], (uint8_t)e[5], (uint8_t)e[6]};
}
