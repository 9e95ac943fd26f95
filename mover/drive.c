/* drive.c - the test drive (drive.h): building the environment from the documents exactly as
 * `offc sim` builds it from the same files, stepping it through the script player at a fixed
 * dt, in real time or step by step, recording inputs and states, seeking back by replaying
 * from the start, and turning live edits of a document into inputs. */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L
#endif

#include "drive.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <zlib.h>

#include "npsoff/compiler.h"

/* ---- small helpers ---- */

static char *copy_bytes(const char *s, size_t n) {
    char *p = malloc(n + 1);
    if (!p) return NULL;
    if (n) memcpy(p, s, n);
    p[n] = '\0';
    return p;
}

static int64_t wall_ns(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * 1000000000LL + t.tv_nsec;
}

mover_drive_setup mover_drive_default_setup(void) {
    mover_drive_setup s;
    memset(&s, 0, sizeof s);
    s.doc = 0;
    s.dt = 0.01;
    s.integrator = NPSOFF_INTEGRATOR_RK4;
    s.record = true;
    return s;
}

/* ---- the shadow of live edits ---- */

typedef struct shadow_mapping {
    char *name, *control, *force;
    double m[4][9];
    npsoff_key_axis key_axis;
    npsoff_mapping_key *keys;
    uint32_t nkeys;
} shadow_mapping;

struct mover_shadow {
    npsoff_physics physics;
    npsoff_force *forces; /* names owned */
    size_t nforces;
    npsoff_control *controls; /* names owned */
    size_t ncontrols;
    shadow_mapping *mappings;
    size_t nmappings;
    uint32_t geometry; /* mover_geometry_signature-like: polygons and corners */
    size_t nglobals;
};

static void shadow_free(mover_shadow *s) {
    if (!s) return;
    for (size_t i = 0; i < s->nforces; i++)
        free((char *)s->forces[i].name);
    for (size_t i = 0; i < s->ncontrols; i++)
        free((char *)s->controls[i].name);
    for (size_t i = 0; i < s->nmappings; i++) {
        free(s->mappings[i].name);
        free(s->mappings[i].control);
        free(s->mappings[i].force);
        free(s->mappings[i].keys);
    }
    free(s->forces);
    free(s->controls);
    free(s->mappings);
    free(s);
}

static char *dup_name(const char *s) { return copy_bytes(s ? s : "", s ? strlen(s) : 0); }

static uint32_t geometry_signature(const npsoff_ir *ir) {
    uLong c = crc32(0L, Z_NULL, 0);
    uint64_t counts[4] = {ir->nvertices, ir->ncorners, ir->npolygons, ir->nlines};
    c = crc32(c, (const Bytef *)counts, sizeof counts);
    for (size_t i = 0; i < ir->npolygons; i++) {
        const npsoff_polygon *p = &ir->polygons[i];
        double t[2] = {p->break_threshold, p->bend_threshold};
        c = crc32(c, (const Bytef *)t, sizeof t);
    }
    const unsigned char *p = (const unsigned char *)ir->vertices;
    size_t n = ir->nvertices * sizeof *ir->vertices;
    while (n) {
        uInt k = n > (1u << 30) ? (1u << 30) : (uInt)n;
        c = crc32(c, p, k);
        p += k;
        n -= k;
    }
    return (uint32_t)c;
}

static mover_shadow *shadow_take(const npsoff_ir *ir) {
    mover_shadow *s = calloc(1, sizeof *s);
    if (!s) return NULL;
    s->physics = ir->physics;
    s->geometry = geometry_signature(ir);
    s->nglobals = ir->nglobal_forces;
    s->forces = calloc(ir->nforces + 1, sizeof *s->forces);
    s->controls = calloc(ir->ncontrols + 1, sizeof *s->controls);
    s->mappings = calloc(ir->nmappings + 1, sizeof *s->mappings);
    if (!s->forces || !s->controls || !s->mappings) {
        shadow_free(s);
        return NULL;
    }
    for (size_t i = 0; i < ir->nforces; i++, s->nforces++) {
        s->forces[i] = ir->forces[i];
        if (!(s->forces[i].name = dup_name(ir->forces[i].name))) goto fail;
    }
    for (size_t i = 0; i < ir->ncontrols; i++, s->ncontrols++) {
        s->controls[i] = ir->controls[i];
        if (!(s->controls[i].name = dup_name(ir->controls[i].name))) goto fail;
    }
    for (size_t i = 0; i < ir->nmappings; i++) {
        const npsoff_mapping *m = &ir->mappings[i];
        shadow_mapping *t = &s->mappings[s->nmappings++];
        t->name = dup_name(m->name);
        t->control = dup_name(m->control < ir->ncontrols ? ir->controls[m->control].name : "");
        t->force = dup_name(m->force < ir->nforces ? ir->forces[m->force].name : "");
        if (!t->name || !t->control || !t->force) goto fail;
        memcpy(t->m[0], m->rot_to_force_origin, sizeof t->m[0]);
        memcpy(t->m[1], m->rot_to_force_vector, sizeof t->m[1]);
        memcpy(t->m[2], m->trans_to_force_origin, sizeof t->m[2]);
        memcpy(t->m[3], m->trans_to_force_vector, sizeof t->m[3]);
        t->key_axis = m->key_axis;
        t->nkeys = m->nkeys;
        if (m->nkeys) {
            if ((size_t)m->first_key + m->nkeys > ir->nkeys) goto fail;
            if (!(t->keys = calloc(m->nkeys, sizeof *t->keys))) goto fail;
            memcpy(t->keys, ir->keys + m->first_key, m->nkeys * sizeof *t->keys);
        }
    }
    return s;
fail:
    shadow_free(s);
    return NULL;
}

/* ---- building the environment ---- */

static void release_env(mover_drive *d) {
    d->nghosts = 0; /* their objects go with the environment */
    npsoff_player_release(&d->player);
    npsoff_env_destroy(d->env);
    d->env = NULL;
    npsoff_labels_free(d->labels);
    d->labels = NULL;
    for (size_t i = 0; i < d->nobjects; i++)
        free((char *)d->objects[i].source);
    free(d->objects);
    free(d->pobjects);
    d->objects = NULL;
    d->pobjects = NULL;
    d->nobjects = 0;
}

static void release_start(mover_drive *d) {
    for (size_t i = 0; i < d->nstart; i++) {
        npsoff_ir_free(d->start_ir[i]);
        free(d->start_text[i]);
        free(d->start_path[i]);
        shadow_free(d->shadow[i]);
    }
    free(d->start_ir);
    free(d->start_text);
    free(d->start_len);
    free(d->start_path);
    free(d->start_crc);
    free(d->shadow);
    d->start_ir = NULL;
    d->start_text = NULL;
    d->start_len = NULL;
    d->start_path = NULL;
    d->start_crc = NULL;
    d->shadow = NULL;
    d->nstart = 0;
}

/* With a gravity of the drive's own, the files' gravities go before they are added, so they
 * cannot conflict (offc sim does the same). */
static void drop_gravity(npsoff_ir *ir) {
    size_t kept = 0;
    for (size_t i = 0; i < ir->nglobal_forces; i++)
        if (ir->global_forces[i].type != NPSOFF_GRAVITY) ir->global_forces[kept++] = ir->global_forces[i];
    ir->nglobal_forces = kept;
}

/* The CRC-32 the script names a file by: the file's bytes when the drive begins from them (a
 * .offb's too), else the text's (not saved yet: offc sim will say the file differs). */
static uint32_t text_crc(const mover_doc *doc, const char *text, size_t len) {
    const char *p = text;
    size_t n = len;
    if (doc && doc->disk && len == doc->base_len && memcmp(text, doc->base, len) == 0 && !doc->disk_changed)
        p = doc->disk, n = doc->disk_len;
    uLong c = crc32(0L, Z_NULL, 0);
    while (n) {
        uInt k = n > (1u << 30) ? (1u << 30) : (uInt)n;
        c = crc32(c, (const Bytef *)p, k);
        p += k;
        n -= k;
    }
    return (uint32_t)c;
}

/* The size of an object's recorded block: its sample (12), its specific force (3), each
 * force's magnitude (1) and each control's pose (6). */
static size_t block_size(const mover_drive_object *o) { return 12 + 3 + o->nforces + 6 * o->ncontrols; }

static npsoff_status add_placement(mover_drive *d, const char *label, const mover_testbed *t) {
    static const npsoff_object_param params[4] = {NPSOFF_POSITION, NPSOFF_ORIENTATION, NPSOFF_LINEAR_VELOCITY,
                                                  NPSOFF_ANGULAR_VELOCITY};
    const double *v[4] = {t->location, t->orientation, t->linear, t->angular};
    for (int k = 0; k < 4; k++) {
        npsoff_script_event e;
        memset(&e, 0, sizeof e);
        e.kind = NPSOFF_EVENT_SET;
        e.field = (int)params[k];
        e.target = label;
        memcpy(e.v, v[k], 3 * sizeof(double));
        if (!npsoff_script_add_event(&d->script, &e)) return NPSOFF_ERR_NOMEM;
    }
    return NPSOFF_OK;
}

/* The block of the current step, taken after the events due at it (again after an input). */
static void record(mover_drive *d) {
    if (!d->setup.record || d->rec_full || d->step > d->rec_steps) return;
    if (d->step == d->rec_steps) {
        if (d->rec_steps == d->rec_cap) {
            size_t per = d->rec_stride * sizeof(double);
            uint64_t cap = d->rec_cap ? 2 * d->rec_cap : 1024;
            if (per && cap * per > MOVER_RECORD_BYTES) cap = MOVER_RECORD_BYTES / per;
            double *p = cap > d->rec_cap ? realloc(d->rec, (size_t)cap * (per ? per : 1)) : NULL;
            if (!p) {
                d->rec_full = true;
                return;
            }
            d->rec = p;
            d->rec_cap = cap;
        }
        d->rec_steps++;
    }
    double *b = d->rec + (size_t)d->step * d->rec_stride;
    for (size_t i = 0; i < d->nobjects; i++) {
        const mover_drive_object *o = &d->objects[i];
        if (o->rec_offset == SIZE_MAX) continue;
        double *x = b + o->rec_offset;
        npsoff_sample s;
        npsoff_sample_take(d->env, o->id, &s);
        memcpy(x, s.position, 3 * sizeof *x);
        memcpy(x + 3, s.orientation_deg, 3 * sizeof *x);
        memcpy(x + 6, s.velocity, 3 * sizeof *x);
        memcpy(x + 9, s.angular, 3 * sizeof *x);
        double mass = 1, sum[3] = {0, 0, 0};
        npsoff_object_mass(d->env, o->id, &mass);
        size_t k = 0;
        for (npsoff_force_id f = npsoff_object_next_force(d->env, o->id, NPSOFF_NULL_FORCE);
             !npsoff_force_is_null(f); f = npsoff_object_next_force(d->env, o->id, f)) {
            double org[3], vec[3];
            npsoff_force_applied(d->env, f, org, vec);
            bool asleep = npsoff_force_asleep(d->env, f);
            if (!asleep)
                for (int c = 0; c < 3; c++)
                    sum[c] += vec[c];
            if (k < o->nforces)
                x[15 + k] = asleep ? 0 : sqrt(vec[0] * vec[0] + vec[1] * vec[1] + vec[2] * vec[2]);
            k++;
        }
        for (int c = 0; c < 3; c++)
            x[12 + c] = sum[c] / mass;
        k = 0;
        for (npsoff_control_id c = npsoff_object_next_control(d->env, o->id, NPSOFF_NULL_CONTROL);
             !npsoff_control_is_null(c) && k < o->ncontrols;
             c = npsoff_object_next_control(d->env, o->id, c), k++)
            npsoff_control_get_pose(d->env, c, x + 15 + o->nforces + 6 * k, x + 15 + o->nforces + 6 * k + 3);
    }
}

/* Takes the documents as they are now: what the drive begins from, and replays from.  A
 * document whose text compiled is taken as its object, shared (the object a compile of the
 * text gives, bit for bit: npsoff_source_compile_again's promise); one whose text has errors
 * as its text, which build() compiles to say so, as offc sim would. */
static bool take_start(mover_drive *d, mover_doc *const *docs, size_t ndocs) {
    release_start(d);
    d->start_ir = calloc(ndocs + 1, sizeof *d->start_ir);
    d->start_text = calloc(ndocs + 1, sizeof *d->start_text);
    d->start_len = calloc(ndocs + 1, sizeof *d->start_len);
    d->start_path = calloc(ndocs + 1, sizeof *d->start_path);
    d->start_crc = calloc(ndocs + 1, sizeof *d->start_crc);
    d->shadow = calloc(ndocs + 1, sizeof *d->shadow);
    if (!d->start_ir || !d->start_text || !d->start_len || !d->start_path || !d->start_crc || !d->shadow)
        return false;
    d->nstart = ndocs;
    for (size_t i = 0; i < 1 + d->ntestbed; i++) {
        size_t doc = i == 0 ? d->setup.doc : d->testbed[i - 1].doc;
        if (doc >= ndocs || d->start_ir[doc] || d->start_text[doc]) continue;
        const mover_doc *dd = docs[doc];
        const npsoff_ir *now = dd->stale ? NULL : mover_doc_ir(dd);
        if (now) {
            if (npsoff_ir_share(now, &d->start_ir[doc]) != NPSOFF_OK) return false;
        } else if (!(d->start_text[doc] = copy_bytes(dd->text, dd->len))) {
            return false;
        }
        d->start_path[doc] = copy_bytes(dd->path, strlen(dd->path));
        if (!d->start_path[doc]) return false;
        d->start_len[doc] = dd->len;
        d->start_crc[doc] = text_crc(dd, dd->text, dd->len);
    }
    return true;
}

/* The object the drive began from for a document (take_start): a share of the one it took,
 * or its text compiled. */
static npsoff_status start_object(const mover_drive *d, size_t doc, npsoff_ir **ir) {
    *ir = NULL;
    if (d->start_ir[doc]) return npsoff_ir_share(d->start_ir[doc], ir);
    npsoff_diags *sink = npsoff_diags_new(0);
    npsoff_status st = sink ? npsoff_compile_buffer(d->start_path[doc], d->start_text[doc], d->start_len[doc],
                                                    NULL, sink, ir)
                            : NPSOFF_ERR_NOMEM;
    npsoff_diags_free(sink);
    return st;
}

/* Builds the environment from the objects the drive began from (take_start). */
static bool build(mover_drive *d, bool take_shadows) {
    release_env(d);
    d->error[0] = '\0';
    size_t n = 1 + d->ntestbed;
    d->objects = calloc(n, sizeof *d->objects);
    d->pobjects = calloc(n, sizeof *d->pobjects);
    d->labels = npsoff_labels_new();
    if (!d->objects || !d->pobjects || !d->labels) goto nomem;
    npsoff_env_def def = npsoff_env_default_def();
    def.integrator = d->setup.integrator;
    def.threads = n <= 64 ? 1 : 0; /* results do not depend on the number (runtime.h) */
    if (npsoff_env_create(&def, &d->env) != NPSOFF_OK) goto nomem;
    for (size_t i = 0; i < n; i++) {
        size_t doc = i == 0 ? d->setup.doc : d->testbed[i - 1].doc;
        if (doc >= d->nstart || (!d->start_ir[doc] && !d->start_text[doc])) {
            snprintf(d->error, sizeof d->error, "no document %zu", doc);
            goto fail;
        }
        const char *path = d->start_path[doc];
        npsoff_ir *ir = NULL;
        npsoff_status st = start_object(d, doc, &ir);
        if (st == NPSOFF_ERR_NOMEM) goto nomem;
        if (st != NPSOFF_OK || !ir) {
            snprintf(d->error, sizeof d->error,
                     "'%s' has errors: fix them to drive it (the view shows the last "
                     "version that compiled)",
                     path);
            goto fail;
        }
        if (take_shadows && !d->shadow[doc] && !(d->shadow[doc] = shadow_take(ir))) {
            npsoff_ir_free(ir);
            goto nomem;
        }
        if (d->setup.has_gravity) drop_gravity(ir);
        size_t gi = 0;
        npsoff_global_id with;
        size_t earlier;
        if (npsoff_env_global_conflict(d->env, ir, &gi, &with, &earlier)) {
            const char *gname =
                gi < ir->nglobal_forces && ir->global_forces[gi].name ? ir->global_forces[gi].name : "";
            snprintf(
                d->error, sizeof d->error,
                "'%s' defines the global force '%s' otherwise than an object already in the drive: one name "
                "is one force",
                path, gname);
            npsoff_ir_free(ir);
            goto fail;
        }
        mover_drive_object *o = &d->objects[i];
        st = npsoff_env_add_ir(d->env, ir, NPSOFF_ADD_GLOBAL_FORCES, &o->id);
        if (st != NPSOFF_OK) {
            snprintf(d->error, sizeof d->error, "cannot drive '%s': %s", path, npsoff_runtime_error());
            npsoff_ir_free(ir);
            goto fail;
        }
        d->nobjects++;
        o->doc = doc;
        o->label = npsoff_labels_take_object(d->labels, d->env, o->id, path);
        o->source = copy_bytes(path, strlen(path));
        if (!o->label || !o->source) goto nomem;
        o->crc = d->start_crc[doc];
        for (npsoff_force_id f = npsoff_object_next_force(d->env, o->id, NPSOFF_NULL_FORCE);
             !npsoff_force_is_null(f); f = npsoff_object_next_force(d->env, o->id, f))
            o->nforces++;
        for (npsoff_control_id c = npsoff_object_next_control(d->env, o->id, NPSOFF_NULL_CONTROL);
             !npsoff_control_is_null(c); c = npsoff_object_next_control(d->env, o->id, c))
            o->ncontrols++;
        d->pobjects[i] = (npsoff_player_object){o->id, o->label};
    }
    if (d->setup.has_gravity) {
        if (d->setup.gravity > 0) {
            npsoff_global_def g = npsoff_global_default_def();
            g.name = "gravity";
            g.type = NPSOFF_GRAVITY;
            g.direction[0] = 0, g.direction[1] = -1, g.direction[2] = 0;
            g.acceleration = d->setup.gravity;
            if (npsoff_env_add_global(d->env, &g, NULL) != NPSOFF_OK) {
                snprintf(d->error, sizeof d->error, "cannot add gravity: %s", npsoff_runtime_error());
                goto fail;
            }
        }
    }
    return true;
nomem:
    snprintf(d->error, sizeof d->error, "out of memory building the drive");
fail:
    release_env(d);
    return false;
}

/* The script's head from the drive's setup and objects; the placements as events at step 0
 * when `fresh` (a restart), else the recorded events stay. */
static bool script_head(mover_drive *d) {
    npsoff_script *s = &d->script;
    s->dt = d->setup.dt;
    s->integrator = d->setup.integrator;
    s->gravity_mode = d->setup.has_gravity ? NPSOFF_SCRIPT_GRAVITY_VALUE : NPSOFF_SCRIPT_GRAVITY_FILES;
    s->gravity = d->setup.gravity;
    s->nobjects = 0;
    for (size_t i = 0; i < d->nobjects; i++)
        if (!npsoff_script_add_object(s, d->objects[i].label, true, d->objects[i].crc)) return false;
    return true;
}

/* The world's text comes a few bytes a write (a word, a number): the buffer doubles, where it
 * grew by each write's bytes (a realloc, often a copy or an mremap, every few bytes: seconds
 * for 10,000 testbed copies, minutes under a sanitizer). */
static void sink_buffer(void *user, const char *bytes, size_t n) {
    mover_drive *d = user;
    if (!n || !bytes || n > SIZE_MAX / 2 - d->world_len - 1) return;
    if (d->world_len + n + 1 > d->world_cap) {
        size_t cap = d->world_cap ? d->world_cap : 4096;
        while (cap < d->world_len + n + 1)
            cap *= 2;
        char *p = realloc(d->world, cap);
        if (!p) return;
        d->world = p;
        d->world_cap = cap;
        d->world_grows++;
    }
    memcpy(d->world + d->world_len, bytes, n);
    d->world_len += n;
    d->world[d->world_len] = '\0';
}

/* What every start shares once the environment is built: the player, the JSON head's world as
 * it stands now (before any input, as offc sim prints it), the recording's layout, and the
 * events due at step 0 applied and recorded. */
static bool start(mover_drive *d, bool keep_recording) {
    if (npsoff_player_init(&d->player, d->env, d->pobjects, d->nobjects, &d->script) != NPSOFF_OK)
        return false;
    free(d->world);
    d->world = NULL;
    d->world_len = d->world_cap = 0;
    d->world_grows = 0;
    npsoff_trace_object *to = calloc(d->nobjects + 1, sizeof *to);
    if (!to) return false;
    for (size_t i = 0; i < d->nobjects; i++)
        to[i] = (npsoff_trace_object){d->objects[i].id, d->objects[i].label, d->objects[i].source};
    npsoff_trace_write_world((npsoff_sink){sink_buffer, d}, d->env, to, d->nobjects);
    free(to);
    size_t stride = 0;
    d->rec_partial = d->nobjects > MOVER_RECORD_OBJECTS;
    for (size_t i = 0; i < d->nobjects; i++) {
        mover_drive_object *o = &d->objects[i];
        o->rec_offset = i < MOVER_RECORD_OBJECTS ? stride : SIZE_MAX;
        if (o->rec_offset != SIZE_MAX) stride += block_size(o);
    }
    if (!keep_recording) {
        free(d->rec);
        d->rec = NULL;
        d->rec_steps = d->rec_cap = 0;
        d->rec_full = false;
    }
    d->rec_stride = stride;
    d->step = 0;
    d->player.step = 0;
    d->revision++;
    d->changes++;
    if (npsoff_player_apply_due(&d->player, 0) != NPSOFF_OK) {
        snprintf(d->error, sizeof d->error, "an input at the start failed: %s", npsoff_runtime_error());
        return false;
    }
    record(d);
    return true;
}

static bool fresh(mover_drive *d, mover_doc *const *docs, size_t ndocs) {
    d->playing = false;
    d->behind = false;
    d->pending[0] = '\0';
    d->end_step = 0;
    npsoff_script_release(&d->script);
    npsoff_script_init(&d->script);
    if (!take_start(d, docs, ndocs)) goto nomem;
    if (!build(d, true)) return false;
    if (!script_head(d)) goto nomem;
    for (size_t i = 0; i < d->ntestbed; i++)
        if (add_placement(d, d->objects[i + 1].label, &d->testbed[i]) != NPSOFF_OK) goto nomem;
    if (!start(d, false)) goto fail;
    return true;
nomem:
    snprintf(d->error, sizeof d->error, "out of memory building the drive");
fail:
    release_env(d);
    return false;
}

mover_drive *mover_drive_new(mover_doc *const *docs, size_t ndocs, const mover_drive_setup *setup) {
    mover_drive *d = calloc(1, sizeof *d);
    if (!d) return NULL;
    d->setup = setup ? *setup : mover_drive_default_setup();
    d->speed = 1;
    d->budget_ns = MOVER_STEP_BUDGET_NS;
    npsoff_script_init(&d->script);
    fresh(d, docs, ndocs);
    return d;
}

void mover_drive_free(mover_drive *d) {
    if (!d) return;
    release_env(d);
    release_start(d);
    npsoff_script_release(&d->script);
    free(d->testbed);
    free(d->rec);
    free(d->world);
    free(d->ghosts);
    free(d);
}

bool mover_drive_restart(mover_drive *d, mover_doc *const *docs, size_t ndocs) {
    return fresh(d, docs, ndocs);
}
bool mover_drive_reset(mover_drive *d, mover_doc *const *docs, size_t ndocs) { return fresh(d, docs, ndocs); }

/* ---- stepping ---- */

/* Marks the objects that froze in the last step, as offc sim does. */
static void note_frozen(mover_drive *d) {
    for (size_t i = 0; i < d->nobjects; i++) {
        mover_drive_object *o = &d->objects[i];
        if (o->frozen || !(npsoff_object_flags_get(d->env, o->id) & NPSOFF_OBJECT_FROZEN)) continue;
        o->frozen = true;
        o->frozen_at = d->step;
    }
}

/* One step: the player's (inputs due, grabs, the environment), then the events due at the new
 * step and its record. */
static bool step_one(mover_drive *d, char *why, size_t nwhy) {
    size_t frozen_before = 0;
    npsoff_env_stats st;
    npsoff_env_stats_get(d->env, &st);
    frozen_before = st.frozen_objects;
    npsoff_status s = npsoff_player_step(&d->player);
    if (s != NPSOFF_OK) {
        snprintf(why, nwhy, "the step to step %llu failed: %s", (unsigned long long)d->step + 1,
                 npsoff_runtime_error());
        d->playing = false;
        return false;
    }
    d->step++;
    npsoff_env_stats_get(d->env, &st);
    if (st.frozen_objects != frozen_before) note_frozen(d);
    if (npsoff_player_apply_due(&d->player, d->step) != NPSOFF_OK) {
        snprintf(why, nwhy, "an input at step %llu failed: %s", (unsigned long long)d->step,
                 npsoff_runtime_error());
        d->playing = false;
        return false;
    }
    if (d->step > d->end_step) d->end_step = d->step;
    record(d);
    d->changes++;
    return true;
}

bool mover_drive_step(mover_drive *d, uint64_t n, char *why, size_t nwhy) {
    if (!d->env) {
        snprintf(why, nwhy, "%s", d->error);
        return false;
    }
    for (uint64_t i = 0; i < n; i++) {
        if (d->step >= NPSOFF_SCRIPT_MAX_STEPS) {
            snprintf(why, nwhy, "the drive has reached its limit of %llu steps", NPSOFF_SCRIPT_MAX_STEPS);
            d->playing = false;
            return false;
        }
        if (!step_one(d, why, nwhy)) return false;
    }
    return true;
}

void mover_drive_play(mover_drive *d, int64_t now_ns) {
    if (!d->env) return;
    d->playing = true;
    d->behind = false;
    d->anchor_ns = now_ns;
    d->anchor_step = d->step;
    d->changes++;
}

void mover_drive_pause(mover_drive *d) {
    d->playing = false;
    d->changes++;
}

void mover_drive_set_speed(mover_drive *d, double speed, int64_t now_ns) {
    if (d->playing) mover_drive_advance(d, now_ns);
    d->speed = speed;
    d->anchor_ns = now_ns;
    d->anchor_step = d->step;
    d->changes++;
}

/* The step real time asks for: anchor + elapsed x speed / dt, a quotient within 1e-9 of a whole
 * number being that number (1 s of 0.01 s steps is 100 steps, not 99). */
static uint64_t target_step(const mover_drive *d, int64_t now_ns) {
    if (now_ns <= d->anchor_ns) return d->anchor_step;
    double x = (double)(now_ns - d->anchor_ns) * d->speed / (d->setup.dt * 1e9);
    double k = floor(x), r = round(x);
    if (fabs(x - r) <= 1e-9 * fmax(1, r)) k = r;
    return d->anchor_step + (uint64_t)k;
}

uint64_t mover_drive_advance(mover_drive *d, int64_t now_ns) {
    if (!d->playing || !d->env) return 0;
    uint64_t want = target_step(d, now_ns), done = 0;
    /* Too far behind (a slow machine, a long pause of the process): start again from now. */
    double lag_steps = (double)MOVER_MAX_LAG_NS * d->speed / (d->setup.dt * 1e9);
    if (want > d->step && (double)(want - d->step) > fmax(lag_steps, 1)) {
        d->behind = true;
        want = d->step + (uint64_t)fmax(lag_steps, 1);
    }
    int64_t t0 = wall_ns();
    char why[320];
    while (d->step < want) {
        if (!mover_drive_step(d, 1, why, sizeof why)) break;
        done++;
        /* A step slower than real time cannot catch up: after the budget in one call, it lets
         * the server breathe, and plays from here as if no time had passed. */
        if (d->budget_ns > 0 && (done & 15) == 0 && wall_ns() - t0 > d->budget_ns) {
            d->behind = true;
            break;
        }
    }
    if (d->step < want || d->behind) {
        d->anchor_ns = now_ns;
        d->anchor_step = d->step;
    }
    return done;
}

/* ---- seeking ---- */

bool mover_drive_seek(mover_drive *d, uint64_t step) {
    if (!d->env) return false;
    if (step > d->end_step) step = d->end_step;
    char why[320];
    bool was = d->playing;
    d->playing = false;
    if (step < d->step) {
        /* Made again from the texts it began from, the recorded inputs replayed. */
        if (!build(d, false) || !start(d, true)) return false;
    }
    bool ok = mover_drive_step(d, step - d->step, why, sizeof why);
    d->changes++;
    (void)was;
    return ok;
}

/* ---- inputs ---- */

bool mover_drive_input(mover_drive *d, const npsoff_script_event *in, char *why, size_t nwhy) {
    if (!d->env) {
        snprintf(why, nwhy, "%s", d->error);
        return false;
    }
    if (!npsoff_player_check_event(&d->player, in, why, nwhy)) return false;
    npsoff_script_event e = *in;
    e.step = d->step;
    e.time = (double)d->step * d->setup.dt;
    e.line = 0;
    e.played = e.clamped = false;
    if (d->step < d->end_step) {
        /* A replay taken over: the rest of its recording goes. */
        npsoff_script_truncate(&d->script, d->step + 1);
        if (d->player.next > d->script.nevents) d->player.next = d->script.nevents;
        d->end_step = d->step;
        if (d->rec_steps > d->step + 1) d->rec_steps = d->step + 1;
        for (size_t i = 0; i < d->nobjects; i++)
            if (d->objects[i].frozen && d->objects[i].frozen_at > d->step) d->objects[i].frozen = false;
    }
    if (!npsoff_script_add_event(&d->script, &e)) {
        snprintf(why, nwhy, "out of memory recording the input");
        return false;
    }
    if (npsoff_player_apply_due(&d->player, d->step) != NPSOFF_OK) {
        snprintf(why, nwhy, "%s", npsoff_runtime_error());
        d->script.nevents--; /* refused by the runtime: not part of the drive */
        free(d->script.events[d->script.nevents].keys);
        return false;
    }
    record(d);
    d->changes++;
    return true;
}

/* ---- live edits ---- */

static bool same(const double *a, const double *b, size_t n) { return memcmp(a, b, n * sizeof *a) == 0; }

static void note_pending(mover_drive *d, const char *what) {
    static const char tail[] = ": it takes effect at the next reset";
    if (d->pending[0]) return;
    size_t n = strlen(what), room = sizeof d->pending - sizeof tail;
    if (n > room) n = room;
    memcpy(d->pending, what, n);
    memcpy(d->pending + n, tail, sizeof tail);
}

/* Sends the event to every object of the drive made from document `doc`; the target is the
 * object's label, or LABEL/NAME. */
static void live(mover_drive *d, size_t doc, npsoff_script_event *e, const char *name) {
    for (size_t i = 0; i < d->nobjects; i++) {
        if (d->objects[i].doc != doc) continue;
        char target[2 * NPSOFF_SCRIPT_MAX_NAME + 2];
        if (name)
            snprintf(target, sizeof target, "%s/%s", d->objects[i].label, name);
        else
            snprintf(target, sizeof target, "%s", d->objects[i].label);
        e->target = target;
        char why[320];
        if (!mover_drive_input(d, e, why, sizeof why)) note_pending(d, why);
    }
    e->target = NULL;
}

static npsoff_script_event ev(npsoff_event_kind kind, int field) {
    npsoff_script_event e;
    memset(&e, 0, sizeof e);
    e.kind = kind;
    e.field = field;
    return e;
}

static void live_force(mover_drive *d, size_t doc, const npsoff_force *old, const npsoff_force *now) {
    npsoff_script_event e;
    if (now->magnitude_low != old->magnitude_low || now->magnitude_high != old->magnitude_high) {
        e = ev(NPSOFF_EVENT_FORCE, NPSOFF_FF_MAGNITUDE_RANGE);
        e.v[0] = now->magnitude_low, e.v[1] = now->magnitude_high;
        live(d, doc, &e, now->name);
    }
    if (!same(now->origin_low, old->origin_low, 3) || !same(now->origin_high, old->origin_high, 3)) {
        e = ev(NPSOFF_EVENT_FORCE, NPSOFF_FF_ORIGIN_RANGE);
        memcpy(e.v, now->origin_low, sizeof now->origin_low);
        memcpy(e.v + 3, now->origin_high, sizeof now->origin_high);
        live(d, doc, &e, now->name);
    }
    if (!same(now->origin, old->origin, 3)) {
        e = ev(NPSOFF_EVENT_FORCE, NPSOFF_FF_ORIGIN);
        memcpy(e.v, now->origin, sizeof now->origin);
        live(d, doc, &e, now->name);
    }
    if (!same(now->direction, old->direction, 3)) {
        e = ev(NPSOFF_EVENT_FORCE, NPSOFF_FF_DIRECTION);
        memcpy(e.v, now->direction, sizeof now->direction);
        live(d, doc, &e, now->name);
    }
    if (now->magnitude != old->magnitude) {
        e = ev(NPSOFF_EVENT_FORCE, NPSOFF_FF_MAGNITUDE);
        e.v[0] = now->magnitude;
        live(d, doc, &e, now->name);
    }
    if (now->type != old->type) {
        e = ev(NPSOFF_EVENT_FORCE, NPSOFF_FF_TYPE);
        e.v[0] = now->type == NPSOFF_DEFORMING;
        live(d, doc, &e, now->name);
    }
    if (now->asleep != old->asleep) {
        e = ev(NPSOFF_EVENT_FORCE, NPSOFF_FF_ASLEEP);
        e.v[0] = now->asleep;
        live(d, doc, &e, now->name);
    }
    if (now->duration != old->duration) note_pending(d, "a force's duration changed");
}

static void live_physics(mover_drive *d, size_t doc, const npsoff_physics *old, const npsoff_physics *now) {
    npsoff_script_event e;
    bool mass = now->mass != old->mass || !same(now->center_of_mass, old->center_of_mass, 3);
    if (mass) {
        e = ev(NPSOFF_EVENT_MASS, 0);
        e.v[0] = now->mass;
        memcpy(e.v + 1, now->center_of_mass, 3 * sizeof(double));
        live(d, doc, &e, NULL);
    }
    /* After a new mass always: the runtime scales the tensor with the mass, the compiler may not
     * (an inertia the file gives stays as given). */
    if (mass || !same(&now->inertia[0][0], &old->inertia[0][0], 9)) {
        e = ev(NPSOFF_EVENT_INERTIA, 0);
        const double(*I)[3] = now->inertia;
        double v[6] = {I[0][0], I[1][1], I[2][2], I[0][1], I[0][2], I[1][2]};
        memcpy(e.v, v, sizeof v);
        live(d, doc, &e, NULL);
    }
    if (now->elasticity != old->elasticity) {
        e = ev(NPSOFF_EVENT_ELASTICITY, 0);
        e.v[0] = now->elasticity;
        live(d, doc, &e, NULL);
    }
    static const struct {
        size_t off;
        npsoff_object_param param;
    } bounds[] = {
        {offsetof(npsoff_physics, location_lower), NPSOFF_POSITION_LOWER},
        {offsetof(npsoff_physics, location_upper), NPSOFF_POSITION_UPPER},
        {offsetof(npsoff_physics, orientation_lower), NPSOFF_ORIENTATION_LOWER},
        {offsetof(npsoff_physics, orientation_upper), NPSOFF_ORIENTATION_UPPER},
        {offsetof(npsoff_physics, linear_lower), NPSOFF_LINEAR_VELOCITY_LOWER},
        {offsetof(npsoff_physics, linear_upper), NPSOFF_LINEAR_VELOCITY_UPPER},
        {offsetof(npsoff_physics, angular_lower), NPSOFF_ANGULAR_VELOCITY_LOWER},
        {offsetof(npsoff_physics, angular_upper), NPSOFF_ANGULAR_VELOCITY_UPPER},
    };
    for (size_t k = 0; k < sizeof bounds / sizeof bounds[0]; k++) {
        const double *a = (const double *)((const char *)old + bounds[k].off);
        const double *b = (const double *)((const char *)now + bounds[k].off);
        if (same(a, b, 3)) continue;
        e = ev(NPSOFF_EVENT_SET, (int)bounds[k].param);
        memcpy(e.v, b, 3 * sizeof(double));
        live(d, doc, &e, NULL);
    }
    if (now->bend_stiffness != old->bend_stiffness || now->bend_damping != old->bend_damping)
        note_pending(d, "the bend constants changed");
}

static bool same_names(const char *a, const char *b) { return strcmp(a ? a : "", b ? b : "") == 0; }

void mover_drive_doc_changed(mover_drive *d, size_t doc, const mover_doc *dd) {
    if (!d->env || doc >= d->nstart || !d->shadow[doc]) return;
    const npsoff_ir *ir = mover_doc_ir(dd);
    if (!ir || dd->stale) return; /* the text has errors: nothing to apply until it compiles */
    mover_shadow *old = d->shadow[doc], *now = shadow_take(ir);
    if (!now) return;
    bool forces_alike = old->nforces == now->nforces, maps_alike = old->nmappings == now->nmappings,
         controls_alike = old->ncontrols == now->ncontrols;
    for (size_t i = 0; forces_alike && i < old->nforces; i++)
        forces_alike = same_names(old->forces[i].name, now->forces[i].name);
    for (size_t i = 0; maps_alike && i < old->nmappings; i++)
        maps_alike =
            same_names(old->mappings[i].name, now->mappings[i].name) &&
            same_names(old->mappings[i].control, now->mappings[i].control) &&
            same_names(old->mappings[i].force, now->mappings[i].force) &&
            (old->mappings[i].key_axis == NPSOFF_KEY_NONE) == (now->mappings[i].key_axis == NPSOFF_KEY_NONE);
    for (size_t i = 0; controls_alike && i < old->ncontrols; i++) {
        const npsoff_control *a = &old->controls[i], *b = &now->controls[i];
        controls_alike = same_names(a->name, b->name) && same(a->translation, b->translation, 3) &&
                         same(a->translation_lower, b->translation_lower, 3) &&
                         same(a->translation_upper, b->translation_upper, 3) &&
                         same(a->rotation, b->rotation, 3) && same(a->rotation_lower, b->rotation_lower, 3) &&
                         same(a->rotation_upper, b->rotation_upper, 3);
    }
    live_physics(d, doc, &old->physics, &now->physics);
    if (forces_alike) {
        for (size_t i = 0; i < now->nforces; i++)
            live_force(d, doc, &old->forces[i], &now->forces[i]);
    } else {
        note_pending(d, "forces were added, removed or renamed");
    }
    if (maps_alike) {
        static const int fields[4] = {NPSOFF_MF_ROT_TO_FORCE_ORIGIN, NPSOFF_MF_ROT_TO_FORCE_VECTOR,
                                      NPSOFF_MF_TRANS_TO_FORCE_ORIGIN, NPSOFF_MF_TRANS_TO_FORCE_VECTOR};
        for (size_t i = 0; i < now->nmappings; i++) {
            const shadow_mapping *a = &old->mappings[i], *b = &now->mappings[i];
            if (b->key_axis != NPSOFF_KEY_NONE) {
                if (a->key_axis == b->key_axis && a->nkeys == b->nkeys &&
                    memcmp(a->keys, b->keys, b->nkeys * sizeof *b->keys) == 0)
                    continue;
                npsoff_script_event e = ev(NPSOFF_EVENT_MAPPING, NPSOFF_MF_KEYS);
                e.key_axis = b->key_axis;
                e.keys = b->keys;
                e.nkeys = b->nkeys;
                live(d, doc, &e, b->name);
                continue;
            }
            for (int m = 0; m < 4; m++) {
                if (same(a->m[m], b->m[m], 9)) continue;
                npsoff_script_event e = ev(NPSOFF_EVENT_MAPPING, fields[m]);
                memcpy(e.v, b->m[m], 9 * sizeof(double));
                live(d, doc, &e, b->name);
            }
        }
    } else {
        note_pending(d, "mappings were added, removed or tied to other controls or forces");
    }
    if (!controls_alike) note_pending(d, "a control's neutral pose or range changed");
    if (old->geometry != now->geometry) note_pending(d, "the geometry changed");
    if (old->nglobals != now->nglobals) note_pending(d, "the global forces changed");
    shadow_free(old);
    d->shadow[doc] = now;
}

/* ---- reading back ---- */

const double *mover_drive_recorded(const mover_drive *d, uint64_t step) {
    if (!d->rec || step >= d->rec_steps) return NULL;
    return d->rec + (size_t)step * d->rec_stride;
}

size_t mover_drive_find(const mover_drive *d, const char *label) {
    for (size_t i = 0; i < d->nobjects; i++)
        if (strcmp(d->objects[i].label, label) == 0) return i;
    return SIZE_MAX;
}

/* ---- exports ---- */

bool mover_drive_export(const mover_drive *d, int format, unsigned long every, npsoff_sink sink, char *why,
                        size_t nwhy) {
    if (!d->env) {
        snprintf(why, nwhy, "%s", d->error);
        return false;
    }
    if (d->end_step == 0) {
        snprintf(why, nwhy, "nothing to export yet: play or step the drive first");
        return false;
    }
    if (format == MOVER_EXPORT_SCRIPT) {
        npsoff_script s = d->script; /* the same events, with the drive's length */
        s.steps = d->end_step;
        npsoff_script_write(&s, sink);
        return true;
    }
    if (!d->setup.record || d->rec_partial || d->rec_steps <= d->end_step) {
        snprintf(why, nwhy,
                 !d->setup.record ? "this drive records no states (its setup says so): export the script and "
                                    "replay it with offc sim"
                 : d->rec_partial
                     ? "the drive has more objects than the %d whose states are recorded: export the "
                       "script and replay it with offc sim"
                     : "the recording is full: export the script and replay it with offc sim",
                 MOVER_RECORD_OBJECTS);
        return false;
    }
    if (every == 0) every = 1;
    npsoff_trace t;
    npsoff_trace_init(&t, format == MOVER_EXPORT_JSON ? NPSOFF_TRACE_JSON : NPSOFF_TRACE_CSV, d->setup.dt,
                      sink);
    npsoff_clock clock = t.clock;
    if (format == MOVER_EXPORT_JSON) {
        char end[NPSOFF_TIME_CHARS];
        npsoff_clock_format(&clock, d->end_step, end);
        npsoff_trace_settings set = {d->setup.integrator, d->setup.dt, strtod(end, NULL),
                                     d->end_step,         every,       d->setup.has_gravity,
                                     d->setup.gravity};
        npsoff_trace_write_settings(&t, &set);
        sink.write(sink.user, d->world, d->world_len);
    } else {
        npsoff_trace_begin(&t, NULL, d->env, NULL, 0);
    }
    npsoff_trace_samples_open(&t);
    for (uint64_t k = 0; k <= d->end_step; k++) {
        if (!(k == 0 || k % every == 0 || k == d->end_step)) continue;
        const double *b = mover_drive_recorded(d, k);
        for (size_t i = 0; i < d->nobjects; i++) {
            const double *x = b + d->objects[i].rec_offset;
            npsoff_sample s;
            memcpy(s.position, x, sizeof s.position);
            memcpy(s.orientation_deg, x + 3, sizeof s.orientation_deg);
            memcpy(s.velocity, x + 6, sizeof s.velocity);
            memcpy(s.angular, x + 9, sizeof s.angular);
            npsoff_trace_row(&t, k, d->objects[i].label, &s);
        }
    }
    npsoff_trace_frozen *fz = calloc(d->nobjects + 1, sizeof *fz);
    size_t nf = 0;
    for (size_t i = 0; fz && i < d->nobjects; i++)
        if (d->objects[i].frozen && d->objects[i].frozen_at <= d->end_step)
            fz[nf++] = (npsoff_trace_frozen){d->objects[i].label, d->objects[i].frozen_at};
    npsoff_trace_samples_close(&t, fz, nf);
    free(fz);
    if (format == MOVER_EXPORT_JSON) npsoff_script_events_json(&d->script, &clock, sink);
    npsoff_trace_end(&t);
    return true;
}
