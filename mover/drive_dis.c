/* drive_dis.c - the test drive in a DIS exercise (drive_dis.h): one libnpsoffdis session whose
 * published entity is the drive's driven object (whatever environment the drive has built last)
 * and whose ghosts live in the drive's environment, polled without blocking from the server's
 * drive timer. */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L
#endif

#include "drive_dis.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "drive.h"

typedef struct mover_dis {
    npsoff_dis_session *session;
    mover_dis_log_fn log;
    void *user;
    int64_t start_ns;
    /* the environment the session's objects are in, and the drive's build of it */
    const npsoff_env *env;
    uint64_t revision;
    bool published;
    npsoff_dis_entity_id id;
    npsoff_dis_gate gate;      /* rejected datagrams: 20 lines in 10 s (their arrival times) */
    npsoff_dis_gate send_gate; /* sends that failed: a line in 10 s (the session's t) */
    size_t heard, gone;
    char where[96];
} mover_dis;

static void say(mover_dis *m, bool error, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
static void say(mover_dis *m, bool error, const char *fmt, ...) {
    if (!m->log) return;
    char line[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line, sizeof line, fmt, ap);
    va_end(ap);
    m->log(m->user, error, line);
}

bool mover_dis_start(mover_app *app, const npsoff_dis_def *def, int64_t now_ns, mover_dis_log_fn log,
                     void *user, char *why, size_t nwhy) {
    mover_dis *m = calloc(1, sizeof *m);
    if (!m) {
        snprintf(why, nwhy, "out of memory");
        return false;
    }
    npsoff_dis_def d = *def;
    d.absolute_time = true; /* the drive runs in real time */
    d.socket.send_only = false;
    snprintf(m->where, sizeof m->where, "%s:%u", def->socket.address ? def->socket.address : "?",
             def->socket.port);
    if (npsoff_dis_session_create(&d, &m->session, why, nwhy) != NPSOFF_OK) {
        free(m);
        return false;
    }
    m->log = log;
    m->user = user;
    m->start_ns = now_ns;
    npsoff_dis_gate_init(&m->gate, 10, 20);
    npsoff_dis_gate_init(&m->send_gate, 10, 1);
    app->dis = m;
    return true;
}

npsoff_dis_session *mover_dis_session(const mover_app *app) { return app->dis ? app->dis->session : NULL; }

static void on_reject(const npsoff_dis_datagram *dg, npsoff_dis_reason why, void *user) {
    mover_dis *m = user;
    uint64_t held = 0;
    if (!npsoff_dis_gate_pass(&m->gate, dg->received, &held)) return;
    uint32_t a = dg->from_address;
    say(m, false, "dis: rejected a datagram of %zu bytes from %u.%u.%u.%u:%u: %s (%s)%s", dg->size, a >> 24,
        (a >> 16) & 255, (a >> 8) & 255, a & 255, dg->from_port, npsoff_dis_reason_name(why),
        npsoff_dis_reason_message(why), held ? "; more not shown" : "");
}

/* The drive built a new environment (a start, reset, seek back or new setup): the driven object
 * is published, or the published entity is bound to the new one; the old ghosts went with the
 * old environment. */
static void follow_drive(mover_dis *m, mover_drive *d) {
    npsoff_dis_session_forget_ghosts(m->session);
    m->env = d ? d->env : NULL;
    m->revision = d ? d->revision : 0;
    if (!d || !d->env || !d->nobjects) return;
    const mover_drive_object *o = &d->objects[0];
    npsoff_dis_entity_type t;
    npsoff_dis_entity_type_of_ir(npsoff_object_ir(d->env, o->id), &t);
    npsoff_status st;
    if (!m->published) {
        st = npsoff_dis_session_publish(m->session, d->env, o->id, 0, &t, o->label, &m->id);
        m->published = st == NPSOFF_OK;
    } else {
        st = npsoff_dis_session_rebind(m->session, 0, o->id, &t, o->label);
    }
    if (st != NPSOFF_OK) {
        say(m, true, "dis: cannot publish '%s': %s", o->label, npsoff_status_string(st));
        return;
    }
    say(m, false, "dis: entity %u:%u:%u '%s', type %u:%u:%u:%u:%u:%u:%u (the driven object)", m->id.site,
        m->id.application, m->id.entity, npsoff_dis_session_local(m->session, 0)->marking, t.kind, t.domain,
        t.country, t.category, t.subcategory, t.specific, t.extra);
}

/* The drive's list of ghosts, for its state frames: the remote entities whose objects are in
 * its environment now. */
static void list_ghosts(mover_dis *m, mover_drive *d) {
    size_t before = d->nghosts;
    d->nghosts = 0;
    const npsoff_dis_table *t = npsoff_dis_session_table(m->session);
    size_t cursor = 0;
    const npsoff_dis_remote *r;
    while ((r = npsoff_dis_table_next(t, &cursor)) != NULL) {
        if (!d->env || npsoff_object_is_null(r->ghost) || !npsoff_object_valid(d->env, r->ghost)) continue;
        if (d->nghosts == d->ghosts_cap) {
            size_t cap = d->ghosts_cap ? 2 * d->ghosts_cap : 16;
            mover_ghost *g = realloc(d->ghosts, cap * sizeof *g);
            if (!g) break;
            d->ghosts = g;
            d->ghosts_cap = cap;
        }
        mover_ghost *g = &d->ghosts[d->nghosts++];
        memset(g, 0, sizeof *g);
        g->id = r->ghost;
        g->site = r->id.site, g->application = r->id.application, g->entity = r->id.entity;
        g->force = r->force;
        g->type[0] = r->type.kind, g->type[1] = r->type.domain;
        g->type[2] = (uint8_t)(r->type.country & 255), g->type[3] = (uint8_t)(r->type.country >> 8);
        g->type[4] = r->type.category, g->type[5] = r->type.subcategory;
        g->type[6] = r->type.specific, g->type[7] = r->type.extra;
        memcpy(g->marking, r->marking, sizeof g->marking - 1);
        double radius = 0;
        /* npsoff_object_bounds: latitude is Z, longitude X, vertical Y (runtime.h). */
        npsoff_object_bounds(d->env, r->ghost, &radius, &g->extent[2], &g->extent[0], &g->extent[1]);
    }
    /* A frame shows them: subscribers get one at their rate while ghosts move. */
    if (d->nghosts || before) d->changes++;
}

void mover_dis_poll(mover_app *app, int64_t now_ns) {
    mover_dis *m = app->dis;
    if (!m) return;
    mover_drive *d = app->drive;
    if ((d ? d->env : NULL) != m->env || (d && d->revision != m->revision)) follow_drive(m, d);
    npsoff_env *env = d ? d->env : NULL;
    /* A paused drive's object stands still in the exercise: its receivers must not dead-reckon
     * it on. */
    if (m->published) npsoff_dis_session_set_still(m->session, 0, !(d && d->playing));
    double t = (double)(now_ns - m->start_ns) * 1e-9;
    npsoff_dis_poll_report rep;
    npsoff_status st = npsoff_dis_session_poll(m->session, env, t, on_reject, m, &rep);
    if (st == NPSOFF_ERR_IO) {
        uint64_t held = 0;
        if (npsoff_dis_gate_pass(&m->send_gate, t, &held))
            say(m, true, "dis: cannot send to %s: %s%s", m->where, strerror(errno),
                held ? " (and again since)" : "");
    }
    m->heard += rep.appeared;
    m->gone += rep.gone;
    if (d) list_ghosts(m, d);
}

void mover_dis_stop(mover_app *app) {
    mover_dis *m = app->dis;
    if (!m) return;
    const npsoff_dis_local *l = npsoff_dis_session_local(m->session, 0);
    npsoff_dis_counts c;
    npsoff_dis_table_counts(npsoff_dis_session_table(m->session), &c);
    say(m, false,
        "dis: sent %llu Entity State PDUs (%llu past a threshold, %llu heartbeats) to %s; heard %zu "
        "entities, %llu Entity State PDUs, %llu rejected",
        (unsigned long long)(l ? l->pdus : 0),
        (unsigned long long)(l ? l->by_reason[NPSOFF_DIS_SEND_POSITION] +
                                     l->by_reason[NPSOFF_DIS_SEND_ORIENTATION]
                               : 0),
        (unsigned long long)(l ? l->by_reason[NPSOFF_DIS_SEND_HEARTBEAT] : 0), m->where, m->heard,
        (unsigned long long)c.accepted, (unsigned long long)c.rejected_total);
    npsoff_dis_session_destroy(m->session);
    free(m);
    app->dis = NULL;
}
