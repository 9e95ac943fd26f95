/* drive_msgs.c - the drive's messages (docs/mover-protocol.md, "The test drive"): each checked
 * against its schema, then turned into a call of drive.c; the drive's state message; the
 * subscriptions and their state frames; the history; the exports; and the bundled examples a
 * testbed can be made of. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "assets.h"
#include "drive.h"
#include "drive_dis.h"
#include "drive_frames.h"
#include "msg.h"

#define MAX_STEP_MESSAGE 100000 /* steps one "step" message takes */
#define MAX_COPIES 100000       /* testbed copies one "add_object" makes */
#define MAX_EXPORT ((size_t)512 << 20)

/* ---- the drive's state message ---- */

static json_t *vec(const double *v, size_t n) {
    json_t *a = json_array();
    for (size_t i = 0; i < n; i++)
        json_array_append_new(a, isfinite(v[i]) ? json_real(v[i]) : json_null());
    return a;
}

static json_t *object_json(const mover_drive *d, size_t i) {
    const mover_drive_object *o = &d->objects[i];
    json_t *x = json_object();
    json_object_set_new(x, "index", json_integer((json_int_t)i));
    json_object_set_new(x, "label", json_string(o->label));
    json_object_set_new(x, "doc", json_integer((json_int_t)o->doc));
    json_object_set_new(x, "source", json_string(o->source));
    json_object_set_new(x, "recorded", json_boolean(o->rec_offset != SIZE_MAX));
    double mass = 0;
    npsoff_object_mass(d->env, o->id, &mass);
    json_object_set_new(x, "mass", json_real(mass));
    json_t *f = json_array();
    for (npsoff_force_id k = npsoff_object_next_force(d->env, o->id, NPSOFF_NULL_FORCE);
         !npsoff_force_is_null(k); k = npsoff_object_next_force(d->env, o->id, k)) {
        npsoff_force_def def;
        npsoff_force_get_def(d->env, k, &def);
        json_t *y = json_object();
        const char *name = npsoff_force_name(d->env, k);
        json_object_set_new(y, "name", json_string(name ? name : ""));
        json_object_set_new(y, "magnitude_range", vec((double[2]){def.magnitude_low, def.magnitude_high}, 2));
        json_array_append_new(f, y);
    }
    json_object_set_new(x, "forces", f);
    json_t *c = json_array();
    for (npsoff_control_id k = npsoff_object_next_control(d->env, o->id, NPSOFF_NULL_CONTROL);
         !npsoff_control_is_null(k); k = npsoff_object_next_control(d->env, o->id, k)) {
        npsoff_control_def def;
        npsoff_control_get_def(d->env, k, &def);
        json_t *y = json_object();
        json_object_set_new(y, "name", json_string(def.name ? def.name : ""));
        json_object_set_new(y, "translation", vec(def.translation, 3));
        json_object_set_new(y, "translation_lower", vec(def.translation_lower, 3));
        json_object_set_new(y, "translation_upper", vec(def.translation_upper, 3));
        json_object_set_new(y, "rotation", vec(def.rotation, 3));
        json_object_set_new(y, "rotation_lower", vec(def.rotation_lower, 3));
        json_object_set_new(y, "rotation_upper", vec(def.rotation_upper, 3));
        json_array_append_new(c, y);
    }
    json_object_set_new(x, "controls", c);
    return x;
}

/* Objects described one by one: the first 256 (a testbed of thousands is copies). */
#define DESCRIBED 256

void mover_send_drive(mover_app *app, mover_replies *r) {
    app->drive_dirty = false;
    const mover_drive *d = app->drive;
    json_t *j = json_object();
    json_object_set_new(j, "type", json_string("drive"));
    if (!d) {
        json_object_set_new(j, "error", json_string("no document to drive"));
        mover_send_json(app, r, MOVER_TO_ALL, j);
        return;
    }
    json_object_set_new(j, "revision", json_integer((json_int_t)d->revision));
    json_object_set_new(j, "doc", json_integer((json_int_t)d->setup.doc));
    json_object_set_new(j, "dt", json_real(d->setup.dt));
    json_object_set_new(j, "integrator", json_string(npsoff_integrator_name(d->setup.integrator)));
    json_object_set_new(j, "gravity",
                        d->setup.has_gravity ? json_real(d->setup.gravity) : json_string("files"));
    json_object_set_new(j, "record", json_boolean(d->setup.record));
    json_object_set_new(j, "step", json_integer((json_int_t)d->step));
    json_object_set_new(j, "end_step", json_integer((json_int_t)d->end_step));
    json_object_set_new(j, "time", json_real((double)d->step * d->setup.dt));
    json_object_set_new(j, "playing", json_boolean(d->playing));
    json_object_set_new(j, "speed", json_real(d->speed));
    json_object_set_new(j, "behind", json_boolean(d->behind));
    json_object_set_new(j, "pending", d->pending[0] ? json_string(d->pending) : json_null());
    json_object_set_new(j, "error", d->env ? json_null() : json_string(d->error));
    json_object_set_new(j, "events", json_integer((json_int_t)d->script.nevents));
    json_t *rec = json_object();
    json_object_set_new(rec, "steps", json_integer((json_int_t)d->rec_steps));
    json_object_set_new(rec, "full", json_boolean(d->rec_full));
    json_object_set_new(rec, "partial", json_boolean(d->rec_partial));
    json_object_set_new(j, "recording", rec);
    json_object_set_new(j, "nobjects", json_integer((json_int_t)d->nobjects));
    json_t *objs = json_array(), *docs = json_array();
    for (size_t i = 0; d->env && i < d->nobjects; i++) {
        if (i < DESCRIBED) json_array_append_new(objs, object_json(d, i));
        json_array_append_new(docs, json_integer((json_int_t)d->objects[i].doc));
    }
    json_object_set_new(j, "objects", objs);
    json_object_set_new(j, "object_docs", docs);
    json_t *tb = json_array();
    for (size_t i = 0; i < d->ntestbed && i < DESCRIBED; i++) {
        const mover_testbed *t = &d->testbed[i];
        json_t *x = json_object();
        json_object_set_new(x, "doc", json_integer((json_int_t)t->doc));
        json_object_set_new(x, "location", vec(t->location, 3));
        json_object_set_new(x, "orientation", vec(t->orientation, 3));
        json_object_set_new(x, "linear", vec(t->linear, 3));
        json_object_set_new(x, "angular", vec(t->angular, 3));
        json_array_append_new(tb, x);
    }
    json_object_set_new(j, "testbed", tb);
    json_object_set_new(j, "ntestbed", json_integer((json_int_t)d->ntestbed));
    mover_send_json(app, r, MOVER_TO_ALL, j);
}

/* Every subscriber gets a frame at once (after an input, a step, a reset). */
static void frames_due(mover_app *app) {
    for (size_t i = 0; i < app->nsubs; i++)
        app->subs[i].due = true;
}

/* ---- the subscriptions ---- */

static mover_subscription *find_sub(mover_app *app, uint64_t client) {
    for (size_t i = 0; i < app->nsubs; i++)
        if (app->subs[i].client == client) return &app->subs[i];
    return NULL;
}

void mover_client_gone(mover_app *app, uint64_t client) {
    for (size_t i = 0; i < app->nsubs; i++)
        if (app->subs[i].client == client) {
            app->subs[i] = app->subs[--app->nsubs];
            return;
        }
}

static void send_frame(mover_app *app, mover_replies *out, mover_subscription *s, int64_t now_ns) {
    size_t len = 0;
    unsigned char *f = mover_state_frame(app->drive, s, ++app->frame_seq, &len);
    if (!f) {
        out->nomem = true;
        return;
    }
    app->frame_bytes += len;
    mover_reply_add(out, MOVER_TO_CLIENT, s->client, true, true, f, len);
    /* The next frame's time on a fixed grid of the rate's period: a tick late by less than a
     * period (timers wake late on a loaded machine) does not push every later frame back, which
     * streamed fewer than `rate` frames a second.  Late by more, or a frame sent before its time
     * (an input, a reset: `due`), and the grid starts again from now: never more than `rate`
     * frames in a second. */
    int64_t period = 1000000000LL / (int64_t)s->rate;
    if (s->next_ns != 0 && now_ns >= s->next_ns && now_ns <= s->next_ns + period)
        s->next_ns += period;
    else
        s->next_ns = now_ns + period;
    s->sent_changes = app->drive->changes;
    s->sent_revision = app->drive->revision;
    s->due = false;
}

int64_t mover_tick_drive(mover_app *app, int64_t now_ns, mover_replies *out) {
    mover_drive *d = app->drive;
    int64_t next = now_ns + (app->dis ? MOVER_DIS_POLL_NS : 1000000000LL);
    if (!d) {
        mover_dis_poll(app, now_ns);
        return next;
    }
    bool was = d->playing, behind = d->behind;
    if (d->playing) mover_drive_advance(d, now_ns);
    /* The DIS exercise (with --dis): what came in, the ghosts moved, the driven object's PDU
     * when its receivers need one; after the steps, before the frames. */
    mover_dis_poll(app, now_ns);
    if (was != d->playing || behind != d->behind) app->drive_dirty = true;
    if (app->drive_dirty) mover_send_drive(app, out);
    for (size_t i = 0; i < app->nsubs; i++) {
        mover_subscription *s = &app->subs[i];
        bool changed = s->sent_changes != d->changes || s->sent_revision != d->revision;
        if (s->due || (changed && now_ns >= s->next_ns))
            send_frame(app, out, s, now_ns);
        else if (changed && s->next_ns < next)
            next = s->next_ns;
    }
    if (d->playing) {
        /* The next step due: its start in real time, from the anchor. */
        double ns = (double)(d->step + 1 - d->anchor_step) * d->setup.dt * 1e9 / d->speed;
        int64_t due = d->anchor_ns + (int64_t)ns;
        if (due < next) next = due;
        for (size_t i = 0; i < app->nsubs; i++)
            if (app->subs[i].next_ns < next) next = app->subs[i].next_ns;
    }
    if (next < now_ns + 1000000) next = now_ns + 1000000; /* at most every millisecond */
    return next;
}

/* ---- reading the messages ---- */

static bool get_bool(msg_ctx *m, json_t *o, const char *key, bool *out) {
    json_t *v = json_object_get(o, key);
    if (!v) return true;
    if (!json_is_boolean(v)) return mover_bad(m, "'%s' must be true or false", key);
    *out = json_is_true(v);
    return true;
}

static bool get_number(msg_ctx *m, json_t *o, const char *key, double lo, double hi, double *out) {
    json_t *v = json_object_get(o, key);
    if (!v) return true;
    if (!json_is_number(v) || !(json_number_value(v) >= lo && json_number_value(v) <= hi))
        return mover_bad(m, "'%s' must be a number from %g to %g", key, lo, hi);
    *out = json_number_value(v);
    return true;
}

static bool get_count(msg_ctx *m, json_t *o, const char *key, uint64_t lo, uint64_t hi, uint64_t *out) {
    json_t *v = json_object_get(o, key);
    if (!v) return true;
    if (!json_is_integer(v) || json_integer_value(v) < (json_int_t)lo ||
        json_integer_value(v) > (json_int_t)hi)
        return mover_bad(m, "'%s' must be an integer from %llu to %llu", key, (unsigned long long)lo,
                         (unsigned long long)hi);
    *out = (uint64_t)json_integer_value(v);
    return true;
}

/* An optional vector of three finite numbers. */
static bool get_vec(msg_ctx *m, json_t *o, const char *key, double out[3], bool *present) {
    bool p = false;
    bool ok = mover_numbers(m, o, key, out, 3, &p);
    if (present) *present = p;
    return ok || !p;
}

/* "object": a label or an index; the driven object (0) when absent. */
static bool object_ref(msg_ctx *m, json_t *o, size_t *out) {
    const mover_drive *d = m->app->drive;
    json_t *v = json_object_get(o, "object");
    *out = 0;
    if (!v) return true;
    if (json_is_integer(v)) {
        json_int_t i = json_integer_value(v);
        if (i < 0 || (size_t)i >= d->nobjects)
            return mover_bad(m, "no object %lld in the drive (it has %zu)", (long long)i, d->nobjects);
        *out = (size_t)i;
        return true;
    }
    if (json_is_string(v)) {
        size_t i = mover_drive_find(d, json_string_value(v));
        if (i == SIZE_MAX) return mover_bad(m, "no object '%.60s' in the drive", json_string_value(v));
        *out = i;
        return true;
    }
    return mover_bad(m, "'object' must be a label or an index");
}

/* The drive, or an error reply. */
static bool have_drive(msg_ctx *m, bool needs_env) {
    mover_drive *d = m->app->drive;
    if (!d) {
        mover_send_error(m->app, m->out, m->id, "no-drive", "there is no document to drive");
        return false;
    }
    if (needs_env && !d->env) {
        mover_send_error(m->app, m->out, m->id, "drive-failed", "%s", d->error);
        return false;
    }
    return true;
}

/* An input: recorded and applied, the reply sent, the frames made due. */
static void input(msg_ctx *m, const npsoff_script_event *e) {
    char why[320];
    mover_drive *d = m->app->drive;
    if (!mover_drive_input(d, e, why, sizeof why)) {
        mover_send_error(m->app, m->out, m->id, "input-refused", "%s", why);
        return;
    }
    if (m->id && json_is_integer(m->id)) d->input_id = (uint64_t)json_integer_value(m->id);
    json_t *x = json_object();
    json_object_set_new(x, "step", json_integer((json_int_t)d->step));
    const npsoff_script_event *last = &d->script.events[d->script.nevents - 1];
    if (last->kind == NPSOFF_EVENT_CONTROL) json_object_set_new(x, "clamped", json_boolean(last->clamped));
    if (last->kind == NPSOFF_EVENT_EXPLODE) {
        json_t *r = json_object();
        json_object_set_new(r, "broke", json_integer((json_int_t)last->report.broke));
        json_object_set_new(r, "bent", json_integer((json_int_t)last->report.bent));
        json_object_set_new(r, "pushed", json_integer((json_int_t)last->report.pushed));
        json_object_set_new(r, "refused", json_integer((json_int_t)last->report.refused));
        json_object_set_new(r, "shards_made", json_integer((json_int_t)last->report.shards_made));
        json_object_set_new(r, "shards_pushed", json_integer((json_int_t)last->report.shards_pushed));
        json_object_set_new(x, "report", r);
    }
    mover_send_ok(m->app, m->out, m->id, x);
    frames_due(m->app);
}

static npsoff_script_event event(npsoff_event_kind kind) {
    npsoff_script_event e;
    memset(&e, 0, sizeof e);
    e.kind = kind;
    return e;
}

/* The drive started again: every client hears of it, and the frames start again. */
static void restarted(msg_ctx *m, bool ok) {
    mover_drive *d = m->app->drive;
    if (ok)
        mover_send_ok(m->app, m->out, m->id, NULL);
    else
        mover_send_error(m->app, m->out, m->id, "drive-failed", "%s", d->error);
    mover_send_drive(m->app, m->out);
    frames_due(m->app);
}

/* ---- the bundled examples ---- */

static const char examples_prefix[] = "/examples/";

/* The embedded example's text, inflated; NULL when there is none of that name. */
static char *example_text(const char *name, size_t *len) {
    char path[300];
    snprintf(path, sizeof path, "%s%s", examples_prefix, name);
    const mover_asset *a = mover_asset_find(path);
    if (!a || a->raw_len > ((size_t)64 << 20)) return NULL;
    char *out = malloc(a->raw_len + 1);
    if (!out) return NULL;
    z_stream z;
    memset(&z, 0, sizeof z);
    if (inflateInit2(&z, 16 + MAX_WBITS) != Z_OK) {
        free(out);
        return NULL;
    }
    z.next_in = (Bytef *)(uintptr_t)a->data;
    z.avail_in = (uInt)a->len;
    z.next_out = (Bytef *)out;
    z.avail_out = (uInt)a->raw_len;
    int rc = inflate(&z, Z_FINISH);
    inflateEnd(&z);
    if (rc != Z_STREAM_END || z.total_out != a->raw_len) {
        free(out);
        return NULL;
    }
    out[a->raw_len] = '\0';
    *len = a->raw_len;
    return out;
}

static json_t *example_names(void) {
    json_t *a = json_array();
    size_t np = sizeof examples_prefix - 1;
    for (size_t i = 0; i < mover_nassets; i++) {
        const char *p = mover_assets[i].path;
        size_t n = strlen(p);
        if (strncmp(p, examples_prefix, np) == 0 && n > np + 4 && strcmp(p + n - 4, ".off") == 0)
            json_array_append_new(a, json_string(p + np));
    }
    return a;
}

static bool plain_name(const char *s) {
    if (!s[0] || s[0] == '.') return false;
    for (const char *p = s; *p; p++)
        if (!((*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9') || *p == '_' ||
              *p == '-' || *p == '.'))
            return false;
    return true;
}

/* ---- the messages ---- */

static bool msg_setup(msg_ctx *m, json_t *o) {
    static const char *const keys[] = {"type",       "v",       "id",     "doc", "dt",
                                       "integrator", "gravity", "record", NULL};
    if (!mover_only_keys(m, o, "drive", keys)) return false;
    mover_app *app = m->app;
    if (!app->drive) {
        mover_drive_setup s = mover_drive_default_setup();
        app->drive = mover_drive_new(app->docs, app->ndocs, &s);
        if (!app->drive) {
            m->out->nomem = true;
            return true;
        }
    }
    mover_drive_setup s = app->drive->setup;
    if (json_object_get(o, "doc") && !mover_doc_index(m, o, &s.doc)) return false;
    if (!get_number(m, o, "dt", 1e-6, 10, &s.dt)) return false;
    json_t *in = json_object_get(o, "integrator");
    if (in) {
        const char *name;
        if (!mover_short_string(m, in, "integrator", 32, &name)) return false;
        if (npsoff_integrator_parse(name, &s.integrator) != NPSOFF_OK)
            return mover_bad(m, "unknown integrator '%.32s' (rk4, semi-implicit, paper)", name);
    }
    json_t *g = json_object_get(o, "gravity");
    if (g) {
        if (json_is_string(g) && strcmp(json_string_value(g), "files") == 0) {
            s.has_gravity = false;
        } else if (json_is_number(g) && json_number_value(g) >= 0 && json_number_value(g) <= 1e6) {
            s.has_gravity = true;
            s.gravity = json_number_value(g);
        } else {
            return mover_bad(
                m, "'gravity' must be \"files\" (the files' own global forces) or m/s^2 from 0 to 1e6");
        }
    }
    if (!get_bool(m, o, "record", &s.record)) return false;
    mover_drive *d = app->drive;
    if (s.doc != d->setup.doc) d->ntestbed = 0; /* another object to drive: a testbed of its own */
    d->setup = s;
    restarted(m, mover_drive_restart(d, app->docs, app->ndocs));
    return true;
}

static bool msg_simple(msg_ctx *m, json_t *o, const char *type) {
    mover_app *app = m->app;
    mover_drive *d = app->drive;
    char why[320];
    if (strcmp(type, "play") == 0) {
        static const char *const keys[] = {"type", "v", "id", "speed", NULL};
        double speed = d->speed;
        if (!mover_only_keys(m, o, type, keys) ||
            !get_number(m, o, "speed", MOVER_MIN_SPEED, MOVER_MAX_SPEED, &speed))
            return false;
        if (!have_drive(m, true)) return true;
        d->speed = speed;
        mover_drive_play(d, m->now_ns);
    } else if (strcmp(type, "pause") == 0 || strcmp(type, "reset") == 0) {
        static const char *const keys[] = {"type", "v", "id", NULL};
        if (!mover_only_keys(m, o, type, keys)) return false;
        if (!have_drive(m, type[0] == 'p')) return true;
        if (type[0] == 'r') {
            restarted(m, mover_drive_reset(d, app->docs, app->ndocs));
            return true;
        }
        mover_drive_pause(d);
    } else if (strcmp(type, "speed") == 0) {
        static const char *const keys[] = {"type", "v", "id", "speed", NULL};
        double speed = NAN;
        if (!mover_only_keys(m, o, type, keys)) return false;
        if (!json_object_get(o, "speed")) return mover_bad(m, "'speed' is missing");
        if (!get_number(m, o, "speed", MOVER_MIN_SPEED, MOVER_MAX_SPEED, &speed)) return false;
        if (!have_drive(m, true)) return true;
        mover_drive_set_speed(d, speed, m->now_ns);
    } else if (strcmp(type, "step") == 0) {
        static const char *const keys[] = {"type", "v", "id", "n", NULL};
        uint64_t n = 1;
        if (!mover_only_keys(m, o, type, keys) || !get_count(m, o, "n", 1, MAX_STEP_MESSAGE, &n))
            return false;
        if (!have_drive(m, true)) return true;
        mover_drive_pause(d);
        if (!mover_drive_step(d, n, why, sizeof why)) {
            mover_send_error(app, m->out, m->id, "step-failed", "%s", why);
            mover_send_drive(app, m->out);
            frames_due(app);
            return true;
        }
    } else if (strcmp(type, "seek") == 0) {
        static const char *const keys[] = {"type", "v", "id", "step", NULL};
        uint64_t step = 0;
        if (!mover_only_keys(m, o, type, keys)) return false;
        if (!json_object_get(o, "step")) return mover_bad(m, "'step' is missing");
        if (!get_count(m, o, "step", 0, NPSOFF_SCRIPT_MAX_STEPS, &step)) return false;
        if (!have_drive(m, true)) return true;
        if (!mover_drive_seek(d, step)) {
            mover_send_error(app, m->out, m->id, "drive-failed", "%s", d->env ? "a step failed" : d->error);
            mover_send_drive(app, m->out);
            return true;
        }
    } else {
        return false;
    }
    json_t *x = json_object();
    json_object_set_new(x, "step", json_integer((json_int_t)d->step));
    mover_send_ok(app, m->out, m->id, x);
    mover_send_drive(app, m->out);
    frames_due(app);
    return true;
}

static bool msg_control(msg_ctx *m, json_t *o) {
    static const char *const keys[] = {"type",    "v",           "id",       "object",
                                       "control", "translation", "rotation", NULL};
    if (!mover_only_keys(m, o, "set_control", keys)) return false;
    if (!have_drive(m, true)) return true;
    size_t obj;
    const char *name;
    if (!object_ref(m, o, &obj) ||
        !mover_short_string(m, json_object_get(o, "control"), "control", 255, &name))
        return false;
    npsoff_script_event e = event(NPSOFF_EVENT_CONTROL);
    bool t = false, r = false;
    if (!get_vec(m, o, "translation", e.v, &t) || !get_vec(m, o, "rotation", e.v + 3, &r)) return false;
    if (!t && !r) return mover_bad(m, "set_control needs 'translation' or 'rotation' (or both)");
    e.field = (t ? NPSOFF_CONTROL_TRANSLATION : 0) | (r ? NPSOFF_CONTROL_ROTATION : 0);
    char target[600];
    snprintf(target, sizeof target, "%s/%s", m->app->drive->objects[obj].label, name);
    e.target = target;
    input(m, &e);
    return true;
}

static bool msg_state(msg_ctx *m, json_t *o) {
    static const char *const keys[] = {"type",        "v",      "id",      "object",       "location",
                                       "orientation", "linear", "angular", "linear_world", NULL};
    if (!mover_only_keys(m, o, "set_state", keys)) return false;
    if (!have_drive(m, true)) return true;
    size_t obj;
    if (!object_ref(m, o, &obj)) return false;
    static const struct {
        const char *key;
        npsoff_object_param param;
    } parts[] = {{"location", NPSOFF_POSITION},
                 {"orientation", NPSOFF_ORIENTATION},
                 {"linear", NPSOFF_LINEAR_VELOCITY},
                 {"angular", NPSOFF_ANGULAR_VELOCITY},
                 {"linear_world", NPSOFF_WORLD_LINEAR_VELOCITY}};
    npsoff_script_event es[5];
    size_t n = 0;
    for (size_t k = 0; k < 5; k++) {
        bool present;
        es[n] = event(NPSOFF_EVENT_SET);
        if (!get_vec(m, o, parts[k].key, es[n].v, &present)) return false;
        if (!present) continue;
        es[n].field = (int)parts[k].param;
        n++;
    }
    if (!n)
        return mover_bad(m, "set_state needs one of location, orientation, linear, angular, linear_world");
    if (json_object_get(o, "linear") && json_object_get(o, "linear_world"))
        return mover_bad(m, "give the linear velocity once: 'linear' (object frame) or 'linear_world'");
    const char *label = m->app->drive->objects[obj].label;
    char why[320];
    mover_drive *d = m->app->drive;
    for (size_t k = 0; k < n; k++) {
        es[k].target = label;
        if (!mover_drive_input(d, &es[k], why, sizeof why)) {
            mover_send_error(m->app, m->out, m->id, "input-refused", "%s", why);
            return true;
        }
    }
    if (m->id && json_is_integer(m->id)) d->input_id = (uint64_t)json_integer_value(m->id);
    json_t *x = json_object();
    json_object_set_new(x, "step", json_integer((json_int_t)d->step));
    mover_send_ok(m->app, m->out, m->id, x);
    frames_due(m->app);
    return true;
}

static bool msg_object_event(msg_ctx *m, json_t *o, const char *type) {
    mover_drive *d = m->app->drive;
    if (strcmp(type, "kinematic") == 0) {
        static const char *const keys[] = {"type", "v", "id", "object", "on", NULL};
        if (!mover_only_keys(m, o, type, keys)) return false;
        json_t *on = json_object_get(o, "on");
        if (!json_is_boolean(on)) return mover_bad(m, "'on' must be true or false");
        if (!have_drive(m, true)) return true;
        size_t obj;
        if (!object_ref(m, o, &obj)) return false;
        npsoff_script_event e = event(json_is_true(on) ? NPSOFF_EVENT_SUSPEND : NPSOFF_EVENT_WAKE);
        e.target = d->objects[obj].label;
        input(m, &e);
        return true;
    }
    if (strcmp(type, "grab") == 0 || strcmp(type, "drag") == 0 || strcmp(type, "release") == 0) {
        static const char *const gkeys[] = {"type",   "v",         "id",      "object", "point",
                                            "target", "stiffness", "damping", NULL};
        static const char *const dkeys[] = {"type", "v", "id", "object", "target", NULL};
        static const char *const rkeys[] = {"type", "v", "id", "object", NULL};
        const char *const *keys = type[0] == 'g' ? gkeys : type[0] == 'd' ? dkeys : rkeys;
        if (!mover_only_keys(m, o, type, keys)) return false;
        if (!have_drive(m, true)) return true;
        size_t obj;
        if (!object_ref(m, o, &obj)) return false;
        npsoff_script_event e = event(type[0] == 'g'   ? NPSOFF_EVENT_GRAB
                                      : type[0] == 'd' ? NPSOFF_EVENT_DRAG
                                                       : NPSOFF_EVENT_RELEASE);
        e.target = d->objects[obj].label;
        if (type[0] == 'g') {
            if (!mover_numbers(m, o, "point", e.v, 3, NULL) ||
                !mover_numbers(m, o, "target", e.v + 3, 3, NULL))
                return m->why[0] ? false
                                 : mover_bad(m, "grab needs 'point' (object frame) and 'target' (world)");
            /* A spring critically damped at 1 Hz for the object's mass, unless given. */
            double mass = 1;
            npsoff_object_mass(d->env, d->objects[obj].id, &mass);
            double w = 2 * 3.14159265358979323846;
            e.v[6] = mass * w * w;
            e.v[7] = 2 * mass * w;
            if (!get_number(m, o, "stiffness", 1e-9, 1e15, &e.v[6]) ||
                !get_number(m, o, "damping", 0, 1e15, &e.v[7]))
                return false;
        } else if (type[0] == 'd') {
            if (!mover_numbers(m, o, "target", e.v, 3, NULL))
                return m->why[0] ? false : mover_bad(m, "drag needs 'target' (world)");
        }
        input(m, &e);
        return true;
    }
    if (strcmp(type, "explode") == 0) {
        static const char *const keys[] = {"type", "v", "id", "origin", "magnitude", "duration", NULL};
        if (!mover_only_keys(m, o, type, keys)) return false;
        npsoff_script_event e = event(NPSOFF_EVENT_EXPLODE);
        if (!mover_numbers(m, o, "origin", e.v, 3, NULL))
            return m->why[0] ? false : mover_bad(m, "explode needs 'origin' (world)");
        json_t *mg = json_object_get(o, "magnitude");
        if (!json_is_number(mg) || !isfinite(json_number_value(mg)))
            return mover_bad(m, "explode needs 'magnitude', a finite number of newtons");
        e.v[3] = json_number_value(mg);
        if (!get_number(m, o, "duration", 1e-6, 1e6, &e.v[4])) return false;
        if (!have_drive(m, true)) return true;
        input(m, &e);
        return true;
    }
    return false;
}

static bool msg_testbed(msg_ctx *m, json_t *o, const char *type) {
    mover_app *app = m->app;
    mover_drive *d = app->drive;
    if (strcmp(type, "add_object") == 0) {
        static const char *const keys[] = {"type",    "v",        "id",          "doc",
                                           "copies",  "location", "orientation", "linear",
                                           "angular", "spacing",  NULL};
        if (!mover_only_keys(m, o, type, keys)) return false;
        size_t doc;
        if (!mover_doc_index(m, o, &doc)) return false;
        uint64_t copies = 1;
        if (!get_count(m, o, "copies", 1, MAX_COPIES, &copies)) return false;
        mover_testbed t;
        memset(&t, 0, sizeof t);
        double spacing[3] = {0, 0, 0};
        if (!get_vec(m, o, "location", t.location, NULL) ||
            !get_vec(m, o, "orientation", t.orientation, NULL) || !get_vec(m, o, "linear", t.linear, NULL) ||
            !get_vec(m, o, "angular", t.angular, NULL) || !get_vec(m, o, "spacing", spacing, NULL))
            return false;
        if (!have_drive(m, false)) return true;
        if (d->nobjects + copies > MOVER_MAX_OBJECTS) {
            mover_send_error(app, m->out, m->id, "too-many", "a drive holds at most %d objects",
                             MOVER_MAX_OBJECTS);
            return true;
        }
        if (d->ntestbed + copies > d->testbed_cap) {
            size_t cap = d->testbed_cap ? d->testbed_cap : 16;
            while (cap < d->ntestbed + copies)
                cap *= 2;
            mover_testbed *p = realloc(d->testbed, cap * sizeof *p);
            if (!p) {
                m->out->nomem = true;
                return true;
            }
            d->testbed = p;
            d->testbed_cap = cap;
        }
        /* Copies on a square grid in X and Z, `spacing` apart. */
        uint64_t side = (uint64_t)ceil(sqrt((double)copies));
        for (uint64_t k = 0; k < copies; k++) {
            mover_testbed c = t;
            c.doc = doc;
            c.location[0] += spacing[0] * (double)(k % side);
            c.location[1] += spacing[1] * (double)(k / side);
            c.location[2] += spacing[2] * (double)(k / side);
            d->testbed[d->ntestbed++] = c;
        }
        restarted(m, mover_drive_restart(d, app->docs, app->ndocs));
        return true;
    }
    if (strcmp(type, "remove_object") == 0) {
        static const char *const keys[] = {"type", "v", "id", "object", "all", NULL};
        if (!mover_only_keys(m, o, type, keys)) return false;
        bool all = false;
        if (!get_bool(m, o, "all", &all)) return false;
        if (!have_drive(m, false)) return true;
        if (all) {
            d->ntestbed = 0;
        } else {
            if (!d->env) return mover_bad(m, "the drive has no objects: %s", d->error);
            size_t obj;
            if (!object_ref(m, o, &obj)) return false;
            if (obj == 0)
                return mover_bad(m, "the driven object is not a testbed object: drive another document");
            memmove(&d->testbed[obj - 1], &d->testbed[obj], (d->ntestbed - obj) * sizeof *d->testbed);
            d->ntestbed--;
        }
        restarted(m, mover_drive_restart(d, app->docs, app->ndocs));
        return true;
    }
    if (strcmp(type, "place_object") == 0) {
        static const char *const keys[] = {"type",        "v",      "id",      "object", "location",
                                           "orientation", "linear", "angular", NULL};
        if (!mover_only_keys(m, o, type, keys)) return false;
        if (!have_drive(m, true)) return true;
        size_t obj;
        if (!object_ref(m, o, &obj)) return false;
        double v[4][3];
        bool has[4];
        static const char *const parts[4] = {"location", "orientation", "linear", "angular"};
        for (int k = 0; k < 4; k++)
            if (!get_vec(m, o, parts[k], v[k], &has[k])) return false;
        if (!has[0] && !has[1] && !has[2] && !has[3])
            return mover_bad(m, "place_object needs one of location, orientation, linear, angular");
        /* At step 0 of a testbed object the placement is its setup (kept across resets). */
        if (obj > 0 && d->step == 0 && d->end_step == 0) {
            mover_testbed *t = &d->testbed[obj - 1];
            double *dst[4] = {t->location, t->orientation, t->linear, t->angular};
            for (int k = 0; k < 4; k++)
                if (has[k]) memcpy(dst[k], v[k], sizeof v[k]);
        }
        static const npsoff_object_param params[4] = {NPSOFF_POSITION, NPSOFF_ORIENTATION,
                                                      NPSOFF_LINEAR_VELOCITY, NPSOFF_ANGULAR_VELOCITY};
        char why[320];
        for (int k = 0; k < 4; k++) {
            if (!has[k]) continue;
            npsoff_script_event e = event(NPSOFF_EVENT_SET);
            e.field = (int)params[k];
            e.target = d->objects[obj].label;
            memcpy(e.v, v[k], sizeof v[k]);
            if (!mover_drive_input(d, &e, why, sizeof why)) {
                mover_send_error(app, m->out, m->id, "input-refused", "%s", why);
                return true;
            }
        }
        mover_send_ok(app, m->out, m->id, NULL);
        mover_send_drive(app, m->out);
        frames_due(app);
        return true;
    }
    if (strcmp(type, "examples") == 0) {
        static const char *const keys[] = {"type", "v", "id", NULL};
        if (!mover_only_keys(m, o, type, keys)) return false;
        json_t *x = json_object();
        json_object_set_new(x, "examples", example_names());
        mover_send_ok(app, m->out, m->id, x);
        return true;
    }
    if (strcmp(type, "open_example") == 0) {
        static const char *const keys[] = {"type", "v", "id", "name", NULL};
        if (!mover_only_keys(m, o, type, keys)) return false;
        const char *name;
        if (!mover_short_string(m, json_object_get(o, "name"), "name", 64, &name)) return false;
        size_t len = 0;
        char *text = plain_name(name) ? example_text(name, &len) : NULL;
        if (!text) {
            mover_send_error(app, m->out, m->id, "no-example", "no bundled example '%.64s' (ask 'examples')",
                             name);
            return true;
        }
        char path[128], why[320];
        snprintf(path, sizeof path, "examples/%s", name);
        const char *dir = app->ndocs ? app->docs[0]->dir : ".";
        mover_doc *doc = mover_doc_open_text(path, dir, text, len, why, sizeof why);
        free(text);
        if (!doc || !mover_app_add_doc(app, doc)) {
            mover_doc_free(doc);
            m->out->nomem = true;
            return true;
        }
        json_t *x = json_object();
        json_object_set_new(x, "doc", json_integer((json_int_t)(app->ndocs - 1)));
        mover_send_ok(app, m->out, m->id, x);
        mover_send_doc(app, m->out, MOVER_TO_ALL, app->ndocs - 1, true, true);
        return true;
    }
    return false;
}

static bool msg_set_initial(msg_ctx *m, json_t *o) {
    static const char *const keys[] = {"type", "v", "id", "object", NULL};
    if (!mover_only_keys(m, o, "set_initial", keys)) return false;
    if (!have_drive(m, true)) return true;
    mover_app *app = m->app;
    mover_drive *d = app->drive;
    size_t obj;
    if (!object_ref(m, o, &obj)) return false;
    if (obj > 0) {
        /* A testbed object's initial state is its placement. */
        npsoff_object_id id = d->objects[obj].id;
        mover_testbed *t = &d->testbed[obj - 1];
        npsoff_object_get(d->env, id, NPSOFF_POSITION, t->location);
        npsoff_object_get(d->env, id, NPSOFF_ORIENTATION, t->orientation);
        npsoff_object_get(d->env, id, NPSOFF_LINEAR_VELOCITY, t->linear);
        npsoff_object_get(d->env, id, NPSOFF_ANGULAR_VELOCITY, t->angular);
        mover_send_ok(app, m->out, m->id, NULL);
        mover_send_drive(app, m->out);
        return true;
    }
    size_t di = d->objects[0].doc;
    mover_doc *doc = app->docs[di];
    static const struct {
        const char *field;
        npsoff_object_param param;
    } fields[4] = {{"location", NPSOFF_POSITION},
                   {"orientation", NPSOFF_ORIENTATION},
                   {"linear", NPSOFF_LINEAR_VELOCITY},
                   {"angular", NPSOFF_ANGULAR_VELOCITY}};
    npsoff_edit edits[4];
    npsoff_edit_arg args[4][3];
    for (int k = 0; k < 4; k++) {
        double v[3];
        npsoff_object_get(d->env, d->objects[0].id, fields[k].param, v);
        for (int c = 0; c < 3; c++)
            args[k][c] = (npsoff_edit_arg){false, v[c] + 0.0, NULL};
        memset(&edits[k], 0, sizeof edits[k]);
        edits[k].kind = NPSOFF_EDIT_SET_FIELD;
        edits[k].block = "defphysics";
        edits[k].field = fields[k].field;
        edits[k].args = args[k];
        edits[k].nargs = 3;
    }
    char why[512] = "";
    if (!mover_doc_edit(doc, edits, 4, why, sizeof why)) {
        mover_send_error(app, m->out, m->id, "edit-refused", "%s", why);
        return true;
    }
    json_t *x = json_object();
    json_object_set_new(x, "revision", json_integer((json_int_t)doc->revision));
    mover_send_ok(app, m->out, m->id, x);
    mover_send_doc(app, m->out, MOVER_TO_ALL, di, true, false);
    mover_drive_heard(m, di);
    return true;
}

static bool msg_subscribe(msg_ctx *m, json_t *o, const char *type) {
    mover_app *app = m->app;
    if (strcmp(type, "unsubscribe") == 0) {
        static const char *const keys[] = {"type", "v", "id", NULL};
        if (!mover_only_keys(m, o, type, keys)) return false;
        mover_client_gone(app, m->client);
        mover_send_ok(app, m->out, m->id, NULL);
        return true;
    }
    static const char *const keys[] = {"type", "v", "id", "rate", "precision", "detail", NULL};
    if (!mover_only_keys(m, o, type, keys)) return false;
    uint64_t rate = 60, precision = 64;
    if (!get_count(m, o, "rate", 1, 60, &rate) || !get_count(m, o, "precision", 32, 64, &precision))
        return false;
    if (precision != 32 && precision != 64) return mover_bad(m, "'precision' must be 32 or 64");
    mover_subscription s;
    memset(&s, 0, sizeof s);
    s.client = m->client;
    s.rate = (unsigned)rate;
    s.precision = (unsigned)precision;
    json_t *det = json_object_get(o, "detail");
    if (!det) {
        s.detail[s.ndetail++] = 0;
    } else if (json_is_string(det) && strcmp(json_string_value(det), "all") == 0) {
        s.all_detail = true;
    } else if (json_is_array(det) && json_array_size(det) <= 16) {
        size_t i;
        json_t *v;
        json_array_foreach(det, i, v) {
            if (!json_is_integer(v) || json_integer_value(v) < 0 || json_integer_value(v) > MOVER_MAX_OBJECTS)
                return mover_bad(m, "'detail' lists object indices");
            s.detail[s.ndetail++] = (size_t)json_integer_value(v);
        }
    } else {
        return mover_bad(m, "'detail' must be \"all\" or an array of at most 16 object indices");
    }
    mover_subscription *have = find_sub(app, m->client);
    if (!have) {
        if (app->nsubs == app->subs_cap) {
            size_t cap = app->subs_cap ? 2 * app->subs_cap : 4;
            mover_subscription *p = realloc(app->subs, cap * sizeof *p);
            if (!p) {
                m->out->nomem = true;
                return true;
            }
            app->subs = p;
            app->subs_cap = cap;
        }
        have = &app->subs[app->nsubs++];
    }
    *have = s;
    mover_send_ok(app, m->out, m->id, NULL);
    if (app->drive && app->drive->env) send_frame(app, m->out, have, m->now_ns);
    return true;
}

static bool msg_history(msg_ctx *m, json_t *o) {
    static const char *const keys[] = {"type", "v", "id", "from", "to", "every", "objects", NULL};
    if (!mover_only_keys(m, o, "history", keys)) return false;
    uint64_t from = 0, to = UINT64_MAX - 1, every = 1;
    if (!get_count(m, o, "from", 0, NPSOFF_SCRIPT_MAX_STEPS, &from) ||
        !get_count(m, o, "to", 0, NPSOFF_SCRIPT_MAX_STEPS, &to) ||
        !get_count(m, o, "every", 1, NPSOFF_SCRIPT_MAX_STEPS, &every))
        return false;
    size_t objs[64], n = 0;
    json_t *ol = json_object_get(o, "objects");
    if (ol) {
        if (!json_is_array(ol) || json_array_size(ol) == 0 || json_array_size(ol) > 64)
            return mover_bad(m, "'objects' must be an array of 1 to 64 object indices");
        size_t i;
        json_t *v;
        json_array_foreach(ol, i, v) {
            if (!json_is_integer(v) || json_integer_value(v) < 0)
                return mover_bad(m, "'objects' lists object indices");
            objs[n++] = (size_t)json_integer_value(v);
        }
    } else {
        objs[n++] = 0;
    }
    if (!have_drive(m, true)) return true;
    char why[320];
    size_t len = 0;
    unsigned char *f = mover_history_frame(m->app->drive, from, to, every, objs, n, &len, why, sizeof why);
    if (!f) {
        mover_send_error(m->app, m->out, m->id, "no-history", "%s", why);
        return true;
    }
    json_t *x = json_object();
    json_object_set_new(x, "bytes", json_integer((json_int_t)len));
    mover_send_ok(m->app, m->out, m->id, x);
    mover_reply_add(m->out, MOVER_TO_SENDER, 0, true, false, f, len);
    return true;
}

typedef struct textbuf {
    char *p;
    size_t n, cap;
    bool nomem;
} textbuf;

static void text_write(void *user, const char *bytes, size_t n) {
    textbuf *b = user;
    if (b->nomem || !n) return;
    if (b->n + n + 1 > MAX_EXPORT) {
        b->nomem = true;
        return;
    }
    if (b->n + n + 1 > b->cap) {
        size_t cap = b->cap ? b->cap : 65536;
        while (cap < b->n + n + 1)
            cap *= 2;
        char *q = realloc(b->p, cap);
        if (!q) {
            b->nomem = true;
            return;
        }
        b->p = q;
        b->cap = cap;
    }
    memcpy(b->p + b->n, bytes, n);
    b->n += n;
    b->p[b->n] = '\0';
}

static bool msg_export(msg_ctx *m, json_t *o) {
    static const char *const keys[] = {"type", "v", "id", "format", "every", NULL};
    if (!mover_only_keys(m, o, "export", keys)) return false;
    const char *format;
    if (!mover_short_string(m, json_object_get(o, "format"), "format", 16, &format)) return false;
    int f = strcmp(format, "csv") == 0      ? MOVER_EXPORT_CSV
            : strcmp(format, "json") == 0   ? MOVER_EXPORT_JSON
            : strcmp(format, "script") == 0 ? MOVER_EXPORT_SCRIPT
                                            : -1;
    if (f < 0) return mover_bad(m, "'format' must be csv, json or script");
    uint64_t every = 10;
    if (!get_count(m, o, "every", 1, NPSOFF_SCRIPT_MAX_STEPS, &every)) return false;
    if (!have_drive(m, true)) return true;
    mover_drive *d = m->app->drive;
    textbuf b = {0};
    char why[320];
    if (!mover_drive_export(d, f, (unsigned long)every, (npsoff_sink){text_write, &b}, why, sizeof why)) {
        free(b.p);
        mover_send_error(m->app, m->out, m->id, "no-export", "%s", why);
        return true;
    }
    if (b.nomem) {
        free(b.p);
        mover_send_error(m->app, m->out, m->id, "no-export", "the export would be larger than %zu MiB",
                         MAX_EXPORT >> 20);
        return true;
    }
    /* How to replay it: offc sim with the script and the files in the drive's order. */
    textbuf cmd = {0};
    char head[160];
    snprintf(head, sizeof head, "offc sim --script drive.offdrive --every %llu%s", (unsigned long long)every,
             f == MOVER_EXPORT_JSON ? " --format=json" : "");
    text_write(&cmd, head, strlen(head));
    for (size_t i = 0; i < d->nobjects && i < DESCRIBED; i++) {
        text_write(&cmd, " ", 1);
        text_write(&cmd, d->objects[i].source, strlen(d->objects[i].source));
    }
    json_t *x = json_object();
    json_object_set_new(x, "format", json_string(format));
    json_object_set_new(x, "text", json_stringn(b.p ? b.p : "", b.n));
    json_object_set_new(x, "steps", json_integer((json_int_t)d->end_step));
    json_object_set_new(x, "replay", json_string(cmd.p ? cmd.p : ""));
    free(b.p);
    free(cmd.p);
    mover_send_ok(m->app, m->out, m->id, x);
    return true;
}

bool mover_drive_dispatch(msg_ctx *m, json_t *o, const char *type, bool *ok) {
    static const char *const simple[] = {"play", "pause", "reset", "speed", "step", "seek", NULL};
    for (const char *const *p = simple; *p; p++)
        if (strcmp(type, *p) == 0) {
            *ok = true;
            if (have_drive(m, false)) *ok = msg_simple(m, o, type);
            return true;
        }
    if (strcmp(type, "drive") == 0) return *ok = msg_setup(m, o), true;
    if (strcmp(type, "set_control") == 0) return *ok = msg_control(m, o), true;
    if (strcmp(type, "set_state") == 0) return *ok = msg_state(m, o), true;
    if (strcmp(type, "set_initial") == 0) return *ok = msg_set_initial(m, o), true;
    if (strcmp(type, "subscribe") == 0 || strcmp(type, "unsubscribe") == 0)
        return *ok = msg_subscribe(m, o, type), true;
    if (strcmp(type, "history") == 0) return *ok = msg_history(m, o), true;
    if (strcmp(type, "export") == 0) return *ok = msg_export(m, o), true;
    static const char *const objectish[] = {"kinematic", "grab", "drag", "release", "explode", NULL};
    for (const char *const *p = objectish; *p; p++)
        if (strcmp(type, *p) == 0) return *ok = msg_object_event(m, o, type), true;
    static const char *const testbed[] = {"add_object", "remove_object", "place_object",
                                          "examples",   "open_example",  NULL};
    for (const char *const *p = testbed; *p; p++)
        if (strcmp(type, *p) == 0) return *ok = msg_testbed(m, o, type), true;
    return false;
}

void mover_drive_heard(msg_ctx *m, size_t doc) {
    mover_drive *d = m->app->drive;
    if (!d) return;
    char before[sizeof d->pending];
    memcpy(before, d->pending, sizeof before);
    size_t events = d->script.nevents;
    if (!d->env) {
        /* A drive that could not start (the text had errors) tries again. */
        if (doc == d->setup.doc) {
            mover_drive_restart(d, m->app->docs, m->app->ndocs);
            mover_send_drive(m->app, m->out);
            frames_due(m->app);
        }
        return;
    }
    mover_drive_doc_changed(d, doc, m->app->docs[doc]);
    if (events != d->script.nevents || strcmp(before, d->pending) != 0) {
        mover_send_drive(m->app, m->out);
        frames_due(m->app);
    }
}
