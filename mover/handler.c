/* handler.c - the message handler: each message is parsed with jansson, checked against its
 * schema in docs/mover-protocol.md (types, ranges, no unknown keys) before it touches any
 * state, then carried out; every outcome is a reply, never a disconnect. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "app.h"
#include "doc_json.h"
#include "drive_dis.h"
#include "drive.h"
#include "geometry.h"
#include "msg.h"
#include "sendq.h"

/* ---- replies ---- */

/* Room for one more reply; false (and nomem) when memory runs out. */
static bool reply_room(mover_replies *r) {
    if (r->n == r->cap) {
        size_t cap = r->cap ? 2 * r->cap : 8;
        mover_reply *p = realloc(r->items, cap * sizeof *p);
        if (!p) {
            r->nomem = true;
            return false;
        }
        r->items = p;
        r->cap = cap;
    }
    return true;
}

void mover_reply_add(mover_replies *r, mover_dest to, uint64_t client, bool binary, bool droppable,
                     unsigned char *data, size_t len) {
    if (!data) {
        r->nomem = true;
        return;
    }
    if (!reply_room(r)) {
        free(data);
        return;
    }
    r->items[r->n++] = (mover_reply){to, client, binary, droppable, data, len, NULL};
}

void mover_reply_add_shared(mover_replies *r, mover_dest to, mover_msg *m, size_t pre) {
    if (!reply_room(r)) return;
    m->refs++;
    r->items[r->n++] = (mover_reply){to, 0, m->binary, m->frame, m->buf + pre, m->len, m};
}

void mover_replies_clear(mover_replies *r) {
    for (size_t i = 0; i < r->n; i++) {
        if (r->items[i].shared)
            mover_msg_unref(r->items[i].shared);
        else
            free(r->items[i].data);
    }
    r->n = 0;
    r->nomem = false;
}

void mover_replies_free(mover_replies *r) {
    mover_replies_clear(r);
    free(r->items);
    r->items = NULL;
    r->cap = 0;
}

/* Sends j (and releases it). */
void mover_send_json(mover_app *app, mover_replies *r, mover_dest to, json_t *j) {
    if (!j) {
        r->nomem = true;
        return;
    }
    size_t n = json_dumpb(j, NULL, 0, JSON_COMPACT);
    unsigned char *b = n ? malloc(n) : NULL;
    if (b && json_dumpb(j, (char *)b, n, JSON_COMPACT) != n) {
        free(b);
        b = NULL;
    }
    json_decref(j);
    if (b) app->bytes_out += n;
    mover_reply_add(r, to, 0, false, false, b, n);
}

void mover_send_error(mover_app *app, mover_replies *r, json_t *id, const char *code, const char *fmt, ...) {
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    json_t *j = json_object();
    json_object_set_new(j, "type", json_string("error"));
    json_object_set_new(j, "id", id ? json_incref(id) : json_null());
    json_object_set_new(j, "code", json_string(code));
    json_object_set_new(j, "message", json_string(msg));
    mover_send_json(app, r, MOVER_TO_SENDER, j);
}

void mover_send_ok(mover_app *app, mover_replies *r, json_t *id, json_t *extra) {
    json_t *j = extra ? extra : json_object();
    json_object_set_new(j, "type", json_string("reply"));
    json_object_set_new(j, "id", id ? json_incref(id) : json_null());
    json_object_set_new(j, "ok", json_true());
    mover_send_json(app, r, MOVER_TO_SENDER, j);
}

static void send_doc(mover_app *app, mover_replies *r, mover_dest to, size_t i, bool source, bool force,
                     bool by_http);

/* The document's state, its source when asked, its geometry and textures when they changed
 * (or always, with force). */
void mover_send_doc(mover_app *app, mover_replies *r, mover_dest to, size_t i, bool source, bool force) {
    send_doc(app, r, to, i, source, force, false);
}

/* by_http: the geometry frame is left out, the client fetching it (GET /geometry/N, the
 * server's); it counts as sent, as the frame it would have been. */
static void send_doc(mover_app *app, mover_replies *r, mover_dest to, size_t i, bool source, bool force,
                     bool by_http) {
    mover_doc *d = app->docs[i];
    mover_send_json(app, r, to, mover_doc_json(d, i));
    if (source) mover_send_json(app, r, to, mover_doc_source_json(d, i));
    const npsoff_ir *ir = mover_doc_ir(d);
    if (!ir) return;
    /* Without the record (its allocation failed) every geometry counts as changed. */
    bool known = app->geometry_valid && app->geometry_sent;
    /* Keyed on the revision, not on the vertices' signature: an edit of a polygon's material,
     * thresholds or light set changes the frame (its runs) and leaves the vertices as they were. */
    bool changed = !known || !app->geometry_valid[i] || app->geometry_sent[i] != d->geometry_revision;
    if (!force && !changed) return;
    size_t len = 0;
    if (!by_http) {
        /* The frame the app keeps (the one GET /geometry/N sends), shared, not built again. */
        mover_msg *g = mover_app_geometry(app, i);
        if (!g) {
            r->nomem = true;
            return;
        }
        mover_reply_add_shared(r, force && !changed ? to : MOVER_TO_ALL, g, app->frame_pre);
    }
    if (known) {
        app->geometry_sent[i] = d->geometry_revision;
        app->geometry_valid[i] = true;
    }
    for (size_t t = 0; t < ir->ntextures; t++) {
        unsigned char *tx = mover_texture_frame(d, i, t, &len);
        if (tx) mover_reply_add(r, force && !changed ? to : MOVER_TO_ALL, 0, true, false, tx, len);
    }
}

/* ---- the schema ---- */

bool mover_bad(msg_ctx *m, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(m->why, sizeof m->why, fmt, ap);
    va_end(ap);
    return false;
}

/* Every key of o is one of the NULL-terminated list. */
bool mover_only_keys(msg_ctx *m, json_t *o, const char *what, const char *const *keys) {
    const char *k;
    json_t *v;
    json_object_foreach(o, k, v) {
        bool known = false;
        for (const char *const *p = keys; *p && !known; p++)
            known = strcmp(k, *p) == 0;
        if (!known) return mover_bad(m, "%s: unknown key '%.60s'", what, k);
    }
    return true;
}

bool mover_short_string(msg_ctx *m, json_t *v, const char *what, size_t max, const char **out) {
    if (!json_is_string(v)) return mover_bad(m, "'%s' must be a string", what);
    if (json_string_length(v) == 0 || json_string_length(v) > max)
        return mover_bad(m, "'%s' must be 1 to %zu bytes long", what, max);
    *out = json_string_value(v);
    return true;
}

bool mover_doc_index(msg_ctx *m, json_t *o, size_t *out) {
    json_t *v = json_object_get(o, "doc");
    if (!json_is_integer(v)) return mover_bad(m, "'doc' must be an integer (a document index)");
    json_int_t i = json_integer_value(v);
    if (i < 0 || (size_t)i >= m->app->ndocs)
        return mover_bad(m, "no document %lld (there are %zu)", (long long)i, m->app->ndocs);
    *out = (size_t)i;
    return true;
}

bool mover_numbers(msg_ctx *m, json_t *o, const char *key, double *out, size_t n, bool *present) {
    json_t *a = json_object_get(o, key);
    if (present) *present = a != NULL;
    if (!a) return false;
    if (!json_is_array(a) || json_array_size(a) != n)
        return mover_bad(m, "'%s' must be an array of %zu numbers", key, n);
    for (size_t i = 0; i < n; i++) {
        json_t *v = json_array_get(a, i);
        if (!json_is_number(v) || !isfinite(json_number_value(v)))
            return mover_bad(m, "'%s' must be an array of %zu finite numbers", key, n);
        out[i] = json_number_value(v);
    }
    return true;
}

static const char *const editable_blocks[] = {"defphysics", "defforce",   "defglobalforce",
                                              "defcontrol", "defmapping", NULL};

/* Storage for one message's parsed edits. */
typedef struct edit_store {
    npsoff_edit edits[MOVER_MAX_EDITS];
    npsoff_edit_arg args[MOVER_MAX_EDITS][MOVER_MAX_ARGS];
    npsoff_edit_field fields[MOVER_MAX_EDITS][MOVER_MAX_FIELDS];
    npsoff_edit_arg field_args[MOVER_MAX_EDITS][MOVER_MAX_FIELDS][MOVER_MAX_ARGS];
    size_t n;
} edit_store;

static bool parse_args(msg_ctx *m, json_t *a, const char *what, npsoff_edit_arg *out, size_t *n) {
    if (!json_is_array(a)) return mover_bad(m, "%s: 'args' must be an array", what);
    if (json_array_size(a) > MOVER_MAX_ARGS)
        return mover_bad(m, "%s: at most %d arguments", what, MOVER_MAX_ARGS);
    size_t i;
    json_t *v;
    json_array_foreach(a, i, v) {
        if (json_is_number(v)) {
            double x = json_number_value(v);
            if (!isfinite(x)) return mover_bad(m, "%s: argument %zu is not finite", what, i + 1);
            out[i] = (npsoff_edit_arg){false, x, NULL};
        } else if (json_is_string(v)) {
            if (json_string_length(v) == 0 || json_string_length(v) > 255)
                return mover_bad(m, "%s: argument %zu must be 1 to 255 bytes", what, i + 1);
            out[i] = (npsoff_edit_arg){true, 0, json_string_value(v)};
        } else {
            return mover_bad(m, "%s: argument %zu must be a number (SI) or a word", what, i + 1);
        }
    }
    *n = json_array_size(a);
    return true;
}

static bool parse_edit(msg_ctx *m, json_t *e, size_t k, edit_store *s) {
    char what[32];
    snprintf(what, sizeof what, "edit %zu", k + 1);
    if (!json_is_object(e)) return mover_bad(m, "%s must be an object", what);
    static const char *const keys[] = {"op", "block", "name", "field", "occurrence", "args", "fields", NULL};
    if (!mover_only_keys(m, e, what, keys)) return false;
    npsoff_edit *ed = &s->edits[k];
    memset(ed, 0, sizeof *ed);
    const char *op;
    if (!mover_short_string(m, json_object_get(e, "op"), "op", 32, &op)) return false;
    if (strcmp(op, "set") == 0)
        ed->kind = NPSOFF_EDIT_SET_FIELD;
    else if (strcmp(op, "remove") == 0)
        ed->kind = NPSOFF_EDIT_REMOVE_FIELD;
    else if (strcmp(op, "add_block") == 0)
        ed->kind = NPSOFF_EDIT_ADD_BLOCK;
    else if (strcmp(op, "remove_block") == 0)
        ed->kind = NPSOFF_EDIT_REMOVE_BLOCK;
    else
        return mover_bad(m, "%s: unknown op '%.40s' (set, remove, add_block, remove_block)", what, op);
    if (!mover_short_string(m, json_object_get(e, "block"), "block", 32, &ed->block)) return false;
    bool allowed = false;
    for (const char *const *b = editable_blocks; *b && !allowed; b++)
        allowed = strcmp(*b, ed->block) == 0;
    if (!allowed) return mover_bad(m, "%s: '%.40s' is not a block the tool edits", what, ed->block);
    json_t *name = json_object_get(e, "name");
    if (name && !json_is_null(name) && !mover_short_string(m, name, "name", 255, &ed->name)) return false;
    json_t *field = json_object_get(e, "field");
    bool needs_field = ed->kind == NPSOFF_EDIT_SET_FIELD || ed->kind == NPSOFF_EDIT_REMOVE_FIELD;
    if (needs_field && !mover_short_string(m, field, "field", 64, &ed->field)) return false;
    if (!needs_field && field) return mover_bad(m, "%s: '%s' takes no 'field'", what, op);
    json_t *occ = json_object_get(e, "occurrence");
    if (occ) {
        if (!json_is_integer(occ) || json_integer_value(occ) < 0 || json_integer_value(occ) > 100000)
            return mover_bad(m, "%s: 'occurrence' must be an integer from 0 to 100000", what);
        ed->occurrence = (uint32_t)json_integer_value(occ);
    }
    json_t *args = json_object_get(e, "args");
    if (ed->kind == NPSOFF_EDIT_SET_FIELD) {
        if (!args) return mover_bad(m, "%s: 'set' needs 'args'", what);
        if (!parse_args(m, args, what, s->args[k], &ed->nargs)) return false;
        ed->args = s->args[k];
    } else if (args) {
        return mover_bad(m, "%s: '%s' takes no 'args'", what, op);
    }
    json_t *fields = json_object_get(e, "fields");
    if (ed->kind == NPSOFF_EDIT_ADD_BLOCK) {
        if (fields) {
            if (!json_is_array(fields) || json_array_size(fields) > MOVER_MAX_FIELDS)
                return mover_bad(m, "%s: 'fields' must be an array of at most %d fields", what,
                                 MOVER_MAX_FIELDS);
            size_t i;
            json_t *f;
            json_array_foreach(fields, i, f) {
                static const char *const fkeys[] = {"field", "args", NULL};
                if (!json_is_object(f)) return mover_bad(m, "%s: field %zu must be an object", what, i + 1);
                if (!mover_only_keys(m, f, what, fkeys)) return false;
                if (!mover_short_string(m, json_object_get(f, "field"), "field", 64, &s->fields[k][i].field))
                    return false;
                if (!parse_args(m, json_object_get(f, "args"), what, s->field_args[k][i],
                                &s->fields[k][i].nargs))
                    return false;
                s->fields[k][i].args = s->field_args[k][i];
            }
            ed->fields = s->fields[k];
            ed->nfields = json_array_size(fields);
        }
    } else if (fields) {
        return mover_bad(m, "%s: '%s' takes no 'fields'", what, op);
    }
    return true;
}

/* ---- the messages ---- */

static json_t *info_json(const mover_doc *d, size_t i) {
    const npsoff_ir *ir = mover_doc_ir(d);
    json_t *o = json_object();
    json_object_set_new(o, "doc", json_integer((json_int_t)i));
    json_object_set_new(o, "path", json_string(d->path));
    json_object_set_new(o, "errors", json_integer(npsoff_diags_errors(d->diags)));
    json_object_set_new(o, "warnings", json_integer(npsoff_diags_warnings(d->diags)));
    json_object_set_new(o, "stale", json_boolean(d->stale));
    if (!ir) return o;
    const npsoff_physics *p = &ir->physics;
    json_object_set_new(o, "mass", json_real(p->mass));
    json_object_set_new(o, "density", json_real(p->density));
    json_t *c = json_array(), *in = json_array(), *v = json_array();
    for (int k = 0; k < 3; k++) {
        json_array_append_new(c, json_real(p->center_of_mass[k]));
        json_array_append_new(v, json_real(p->viewpoint[k]));
        json_t *row = json_array();
        for (int l = 0; l < 3; l++)
            json_array_append_new(row, json_real(p->inertia[k][l]));
        json_array_append_new(in, row);
    }
    json_object_set_new(o, "center_of_mass", c);
    json_object_set_new(o, "inertia", in);
    json_object_set_new(o, "viewpoint", v);
    json_object_set_new(o, "elasticity", json_real(p->elasticity));
    json_object_set_new(o, "bounding_radius", json_real(p->sphere_radius));
    json_object_set_new(o, "polygons", json_integer((json_int_t)ir->npolygons));
    json_t *f = json_array();
    for (size_t k = 0; k < ir->nforces; k++) {
        const npsoff_force *g = &ir->forces[k];
        json_t *x = json_object();
        json_object_set_new(x, "name", json_string(g->name ? g->name : ""));
        json_t * or = json_array(), *di = json_array();
        for (int l = 0; l < 3; l++) {
            json_array_append_new(or, json_real(g->origin[l]));
            json_array_append_new(di, json_real(g->direction[l]));
        }
        json_object_set_new(x, "origin", or);
        json_object_set_new(x, "direction", di);
        json_object_set_new(x, "magnitude", json_real(g->magnitude));
        json_object_set_new(x, "asleep", json_boolean(g->asleep));
        json_array_append_new(f, x);
    }
    json_object_set_new(o, "forces", f);
    return o;
}

static void do_save_reply(msg_ctx *m, size_t i, mover_save_status st, const char *why) {
    static const char *codes[] = {"ok",     "save-errors", "save-conflict", "read-only", "bad-name",
                                  "exists", "io"};
    if (st != MOVER_SAVE_OK) {
        mover_send_error(m->app, m->out, m->id, codes[st], "%s", why);
        if (st == MOVER_SAVE_CONFLICT) mover_send_doc(m->app, m->out, MOVER_TO_ALL, i, false, false);
        return;
    }
    json_t *x = json_object();
    json_object_set_new(x, "path", json_string(m->app->docs[i]->path));
    mover_send_ok(m->app, m->out, m->id, x);
    mover_send_doc(m->app, m->out, MOVER_TO_ALL, i, false, false);
}

static void welcome(mover_app *app, mover_replies *out, json_t *id, bool by_http) {
    json_t *j = json_object();
    json_object_set_new(j, "type", json_string("welcome"));
    json_object_set_new(j, "id", id ? json_incref(id) : json_null());
    json_object_set_new(j, "protocol", json_integer(MOVER_PROTOCOL));
    json_object_set_new(j, "offc", json_string(NPSOFF_VERSION_STRING));
    json_object_set_new(j, "docs", json_integer((json_int_t)app->ndocs));
    json_object_set_new(j, "max_message", json_integer((json_int_t)MOVER_MAX_MESSAGE));
    mover_send_json(app, out, MOVER_TO_SENDER, j);
    for (size_t i = 0; i < app->ndocs; i++)
        send_doc(app, out, MOVER_TO_SENDER, i, true, true, by_http);
    if (!app->drive_pending) mover_send_drive(app, out);
}

static bool dispatch(msg_ctx *m, json_t *o, const char *type) {
    mover_app *app = m->app;
    size_t i = 0;
    char why[512] = "";
    if (strcmp(type, "ping") == 0) {
        static const char *const keys[] = {"type", "v", "id", NULL};
        if (!mover_only_keys(m, o, type, keys)) return false;
        mover_send_ok(app, m->out, m->id, NULL);
        return true;
    }
    if (strcmp(type, "hello") == 0) {
        static const char *const keys[] = {"type", "v", "id", "geometry", NULL};
        if (!mover_only_keys(m, o, type, keys)) return false;
        /* "geometry": "http": the client fetches the geometry frames (GET /geometry/N). */
        json_t *how = json_object_get(o, "geometry");
        const char *by = how ? json_string_value(how) : "frame";
        if (!by || (strcmp(by, "frame") != 0 && strcmp(by, "http") != 0))
            return mover_bad(m, "hello: \"geometry\" is \"frame\" or \"http\"");
        welcome(app, m->out, m->id, strcmp(by, "http") == 0);
        return true;
    }
    static const char *const doc_keys[] = {"type", "v", "id", "doc", NULL};
    static const char *const edit_keys[] = {"type", "v", "id", "doc", "edits", NULL};
    static const char *const save_keys[] = {"type", "v", "id", "doc", "overwrite", NULL};
    static const char *const save_as_keys[] = {"type", "v", "id", "doc", "name", NULL};
    if (strcmp(type, "get") == 0 || strcmp(type, "info") == 0 || strcmp(type, "undo") == 0 ||
        strcmp(type, "redo") == 0 || strcmp(type, "reload") == 0) {
        if (!mover_only_keys(m, o, type, doc_keys) || !mover_doc_index(m, o, &i)) return false;
        mover_doc *d = app->docs[i];
        if (strcmp(type, "get") == 0) {
            mover_send_ok(app, m->out, m->id, NULL);
            mover_send_doc(app, m->out, MOVER_TO_SENDER, i, true, true);
        } else if (strcmp(type, "info") == 0) {
            json_t *x = json_object();
            json_object_set_new(x, "info", info_json(d, i));
            mover_send_ok(app, m->out, m->id, x);
        } else if (strcmp(type, "reload") == 0) {
            if (!mover_doc_reload(d, why, sizeof why)) {
                mover_send_error(app, m->out, m->id, "io", "%s", why);
                return true;
            }
            mover_send_ok(app, m->out, m->id, NULL);
            mover_send_doc(app, m->out, MOVER_TO_ALL, i, true, false);
            mover_drive_heard(m, i);
        } else {
            bool undo = type[0] == 'u';
            if (!(undo ? mover_doc_undo(d) : mover_doc_redo(d))) {
                mover_send_error(app, m->out, m->id, undo ? "nothing-to-undo" : "nothing-to-redo",
                                 "nothing to %s", undo ? "undo" : "redo");
                return true;
            }
            mover_send_ok(app, m->out, m->id, NULL);
            mover_send_doc(app, m->out, MOVER_TO_ALL, i, true, false);
            mover_drive_heard(m, i);
        }
        return true;
    }
    if (strcmp(type, "edit") == 0) {
        if (!mover_only_keys(m, o, type, edit_keys) || !mover_doc_index(m, o, &i)) return false;
        json_t *edits = json_object_get(o, "edits");
        if (!json_is_array(edits) || json_array_size(edits) == 0 || json_array_size(edits) > MOVER_MAX_EDITS)
            return mover_bad(m, "'edits' must be an array of 1 to %d edits", MOVER_MAX_EDITS);
        edit_store *s = calloc(1, sizeof *s);
        if (!s) {
            m->out->nomem = true;
            return true;
        }
        size_t k;
        json_t *e;
        bool ok = true;
        json_array_foreach(edits, k, e) {
            if (ok) ok = parse_edit(m, e, k, s);
        }
        if (!ok) {
            free(s);
            return false;
        }
        mover_doc *d = app->docs[i];
        if (!mover_doc_edit(d, s->edits, json_array_size(edits), why, sizeof why)) {
            free(s);
            mover_send_error(app, m->out, m->id, "edit-refused", "%s", why);
            return true;
        }
        free(s);
        json_t *x = json_object();
        json_object_set_new(x, "revision", json_integer((json_int_t)d->revision));
        json_object_set_new(x, "compile_ms", json_real(d->compile_ms));
        mover_send_ok(app, m->out, m->id, x);
        mover_send_doc(app, m->out, MOVER_TO_ALL, i, true, false);
        mover_drive_heard(m, i);
        return true;
    }
    if (strcmp(type, "save") == 0) {
        if (!mover_only_keys(m, o, type, save_keys) || !mover_doc_index(m, o, &i)) return false;
        json_t *ov = json_object_get(o, "overwrite");
        if (ov && !json_is_boolean(ov)) return mover_bad(m, "'overwrite' must be true or false");
        mover_save_status st = mover_doc_save(app->docs[i], ov && json_is_true(ov), why, sizeof why);
        do_save_reply(m, i, st, why);
        return true;
    }
    if (strcmp(type, "save_as") == 0) {
        if (!mover_only_keys(m, o, type, save_as_keys) || !mover_doc_index(m, o, &i)) return false;
        const char *name;
        if (!mover_short_string(m, json_object_get(o, "name"), "name", 255, &name)) return false;
        mover_save_status st = mover_doc_save_as(app->docs[i], name, why, sizeof why);
        do_save_reply(m, i, st, why);
        return true;
    }
    bool ok = true;
    if (mover_drive_dispatch(m, o, type, &ok)) return ok;
    mover_send_error(app, m->out, m->id, "unknown-type", "unknown message type '%.60s'", type);
    return true;
}

void mover_handle(mover_app *app, const unsigned char *msg, size_t len, bool binary, mover_replies *out) {
    mover_handle_client(app, 0, 0, msg, len, binary, out);
}

void mover_handle_client(mover_app *app, uint64_t client, int64_t now_ns, const unsigned char *msg,
                         size_t len, bool binary, mover_replies *out) {
    msg_ctx m = {app, out, NULL, client, now_ns, ""};
    if (binary) {
        mover_send_error(app, out, NULL, "binary-refused", "the server reads only JSON text messages");
        return;
    }
    if (len > MOVER_MAX_MESSAGE) {
        mover_handle_oversize(app, len, out);
        return;
    }
    json_error_t err;
    json_t *o = json_loadb((const char *)msg, len, JSON_REJECT_DUPLICATES, &err);
    if (!o) {
        mover_send_error(app, out, NULL, "bad-json", "not JSON: %s (at byte %d)", err.text, err.position);
        return;
    }
    if (!json_is_object(o)) {
        json_decref(o);
        mover_send_error(app, out, NULL, "bad-message", "a message is a JSON object");
        return;
    }
    json_t *id = json_object_get(o, "id");
    if (id && !(json_is_integer(id) && json_integer_value(id) >= 0 &&
                json_integer_value(id) <= 9007199254740991LL)) {
        json_decref(o);
        mover_send_error(app, out, NULL, "bad-message", "'id' must be an integer from 0 to 2^53 - 1");
        return;
    }
    m.id = id;
    json_t *v = json_object_get(o, "v");
    /* Version 2 adds the drive's messages to version 1's, which mean what they meant. */
    if (v && !(json_is_integer(v) && json_integer_value(v) >= 1 && json_integer_value(v) <= MOVER_PROTOCOL)) {
        mover_send_error(app, out, id, "version", "this server speaks protocol versions 1 and %d",
                         MOVER_PROTOCOL);
        json_decref(o);
        return;
    }
    const char *type;
    if (!mover_short_string(&m, json_object_get(o, "type"), "type", 32, &type) || !dispatch(&m, o, type))
        mover_send_error(app, out, id, "bad-message", "%s", m.why);
    json_decref(o);
}

void mover_handle_oversize(mover_app *app, size_t len, mover_replies *out) {
    mover_send_error(app, out, NULL, "too-large",
                     "a message of %zu bytes is longer than the %zu the server reads", len,
                     MOVER_MAX_MESSAGE);
}

void mover_tick(mover_app *app, mover_replies *out) {
    for (size_t i = 0; i < app->ndocs; i++) {
        mover_doc *d = app->docs[i];
        bool was = d->disk_changed;
        if (mover_doc_check_disk(d) && !was) mover_send_doc(app, out, MOVER_TO_ALL, i, false, false);
    }
}

/* ---- the kept geometry frames ---- */

bool mover_geometry_build(const mover_doc *d, size_t i, size_t pre, mover_kept_frame *out) {
    size_t len = 0;
    unsigned char *g = mover_doc_ir(d) ? mover_geometry_frame_pre(d, i, pre, &len) : NULL;
    mover_msg *m = g ? mover_msg_adopt(g, len, true, false) : NULL;
    *out = (mover_kept_frame){m, d->geometry_revision};
    return m != NULL;
}

/* Whether k is the frame of d as it stands: an edit that changed nothing the frame is made
 * from (the mass, a force, a comment: mover_geometry_same) keeps it. */
static bool kept_current(const mover_kept_frame *k, const mover_doc *d) {
    return k->msg && k->revision == d->geometry_revision;
}

mover_msg *mover_app_geometry(mover_app *app, size_t i) {
    if (i >= app->ndocs || !app->frames) return NULL;
    mover_kept_frame *k = &app->frames[i];
    if (kept_current(k, app->docs[i])) return k->msg;
    mover_kept_frame f;
    if (!mover_geometry_build(app->docs[i], i, app->frame_pre, &f)) return NULL;
    app->frames_built++;
    mover_msg_unref(k->msg);
    *k = f;
    return k->msg;
}

void mover_app_keep_geometry(mover_app *app, size_t i, mover_kept_frame f) {
    if (!f.msg) return;
    if (i >= app->ndocs || !app->frames || kept_current(&app->frames[i], app->docs[i]) ||
        f.revision != app->docs[i]->geometry_revision) {
        mover_msg_unref(f.msg);
        return;
    }
    app->frames_built++;
    mover_msg_unref(app->frames[i].msg);
    app->frames[i] = f;
}

void mover_app_init_pending(mover_app *app, mover_doc **docs, size_t ndocs) {
    memset(app, 0, sizeof *app);
    app->docs = docs;
    app->ndocs = app->docs_cap = ndocs;
    app->geometry_sent = calloc(ndocs ? ndocs : 1, sizeof *app->geometry_sent);
    app->geometry_valid = calloc(ndocs ? ndocs : 1, sizeof *app->geometry_valid);
    app->frames = calloc(ndocs ? ndocs : 1, sizeof *app->frames);
    app->drive_pending = ndocs > 0;
}

void mover_app_set_drive(mover_app *app, struct mover_drive *drive, mover_replies *out) {
    app->drive = drive;
    app->drive_pending = false;
    mover_send_drive(app, out);
}

void mover_app_init(mover_app *app, mover_doc **docs, size_t ndocs) {
    mover_app_init_pending(app, docs, ndocs);
    if (ndocs) {
        mover_drive_setup s = mover_drive_default_setup();
        app->drive = mover_drive_new(docs, ndocs, &s);
    }
    app->drive_pending = false;
}

bool mover_app_add_doc(mover_app *app, mover_doc *d) {
    if (app->ndocs == app->docs_cap) {
        size_t cap = app->docs_cap ? 2 * app->docs_cap : 4;
        mover_doc **docs = realloc(app->docs, cap * sizeof *docs);
        if (!docs) return false;
        app->docs = docs;
        uint64_t *sent = realloc(app->geometry_sent, cap * sizeof *sent);
        if (!sent) return false;
        app->geometry_sent = sent;
        bool *valid = realloc(app->geometry_valid, cap * sizeof *valid);
        if (!valid) return false;
        app->geometry_valid = valid;
        mover_kept_frame *frames = realloc(app->frames, cap * sizeof *frames);
        if (!frames) return false;
        if (!app->frames) memset(frames, 0, cap * sizeof *frames); /* its calloc had failed */
        app->frames = frames;
        app->docs_cap = cap;
    }
    if (app->frames) app->frames[app->ndocs] = (mover_kept_frame){NULL, 0};
    app->geometry_valid[app->ndocs] = false;
    app->geometry_sent[app->ndocs] = 0;
    app->docs[app->ndocs++] = d;
    return true;
}

void mover_app_release(mover_app *app) {
    mover_dis_stop(app);
    mover_drive_free(app->drive);
    free(app->subs);
    for (size_t i = 0; i < app->ndocs; i++)
        mover_doc_free(app->docs[i]);
    free(app->docs);
    free(app->geometry_sent);
    free(app->geometry_valid);
    for (size_t i = 0; app->frames && i < app->ndocs; i++)
        mover_msg_unref(app->frames[i].msg);
    free(app->frames);
    memset(app, 0, sizeof *app);
}
