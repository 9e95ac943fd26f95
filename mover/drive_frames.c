/* drive_frames.c - the drive's state and history frames: every object's pose, the detailed
 * objects' forces (as they act, after their mappings and constraints), controls and grabs, the
 * shards and the broken and bent polygons (the runtime's geometry as it stands), and the
 * recorded steps the plots and the timeline read. */
#include "drive_frames.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "the frames are little-endian, written as the host stores them"
#endif

typedef struct wbuf {
    unsigned char *p;
    size_t n, cap;
    bool nomem;
} wbuf;

static void put(wbuf *b, const void *src, size_t n) {
    if (b->nomem) return;
    if (b->n + n > b->cap) {
        size_t cap = b->cap ? b->cap : 4096;
        while (cap < b->n + n)
            cap *= 2;
        unsigned char *p = realloc(b->p, cap);
        if (!p) {
            b->nomem = true;
            return;
        }
        b->p = p;
        b->cap = cap;
    }
    memcpy(b->p + b->n, src, n);
    b->n += n;
}
/* Room for n more bytes at once (a frame's poses are written in one pass); false: no memory. */
static bool reserve(wbuf *b, size_t n) {
    if (b->nomem) return false;
    if (n <= b->cap - b->n) return true;
    size_t cap = b->cap ? b->cap : 4096;
    while (cap - b->n < n) {
        if (cap > SIZE_MAX / 2) return !(b->nomem = true);
        cap *= 2;
    }
    unsigned char *p = realloc(b->p, cap);
    if (!p) return !(b->nomem = true);
    b->p = p;
    b->cap = cap;
    return true;
}
static void put_u32(wbuf *b, uint32_t v) { put(b, &v, 4); }
static void put_f64(wbuf *b, double v) { put(b, &v, 8); }
static void put_f32(wbuf *b, double v) {
    float f = (float)v;
    put(b, &f, 4);
}
static void align8(wbuf *b) {
    static const unsigned char z[8] = {0};
    if (b->n & 7) put(b, z, 8 - (b->n & 7));
}

/* The lengths a magnitude range allows (runtime/control.c, length_range). */
static void length_range(double low, double high, double *lo, double *hi) {
    if (low >= 0)
        *lo = low, *hi = high;
    else if (high <= 0)
        *lo = -high, *hi = -low;
    else
        *lo = 0, *hi = fmax(-low, high);
}

/* Whether the last move of control k of object o was clamped: the last control event that
 * named it, played. */
static bool control_clamped(const mover_drive *d, size_t o, const char *name) {
    const npsoff_script *s = &d->script;
    size_t nl = strlen(d->objects[o].label);
    for (size_t i = d->player.next; i-- > 0;) {
        const npsoff_script_event *e = &s->events[i];
        if (e->kind != NPSOFF_EVENT_CONTROL || !e->target || !e->played) continue;
        const char *t = e->target, *slash = strchr(t, '/');
        if (slash) {
            if ((size_t)(slash - t) != nl || memcmp(t, d->objects[o].label, nl) != 0) continue;
            t = slash + 1;
        }
        if (strcmp(t, name) == 0) return e->clamped;
    }
    return false;
}

static bool wants_detail(const mover_subscription *sub, size_t i) {
    if (!sub || sub->all_detail) return true;
    for (size_t k = 0; k < sub->ndetail; k++)
        if (sub->detail[k] == i) return true;
    return false;
}

static void detail(wbuf *b, const mover_drive *d, size_t i) {
    const mover_drive_object *o = &d->objects[i];
    npsoff_env *env = d->env;
    unsigned flags = npsoff_object_flags_get(env, o->id);
    const npsoff_player_grab *g = d->player.grabs ? &d->player.grabs[i] : NULL;
    bool grabbed = g && g->active;
    put_u32(b, (uint32_t)i);
    put_u32(b, (uint32_t)o->nforces);
    put_u32(b, (uint32_t)o->ncontrols);
    put_u32(b, ((flags & NPSOFF_OBJECT_FROZEN) ? 1u : 0u) | ((flags & NPSOFF_OBJECT_ASLEEP) ? 2u : 0u) |
                   (grabbed ? 4u : 0u));
    double e[3] = {0}, v[3] = {0}, w[3] = {0}, mass = 1, sum[3] = {0, 0, 0};
    npsoff_object_get(env, o->id, NPSOFF_ORIENTATION, e);
    npsoff_object_get(env, o->id, NPSOFF_WORLD_LINEAR_VELOCITY, v);
    npsoff_object_get(env, o->id, NPSOFF_ANGULAR_VELOCITY, w);
    npsoff_object_mass(env, o->id, &mass);
    /* The forces first into a scratch of their own: the specific force comes before them. */
    double *fv = calloc(o->nforces ? 8 * o->nforces : 1, sizeof *fv);
    size_t k = 0;
    for (npsoff_force_id f = npsoff_object_next_force(env, o->id, NPSOFF_NULL_FORCE);
         !npsoff_force_is_null(f) && fv && k < o->nforces; f = npsoff_object_next_force(env, o->id, f), k++) {
        double org[3], vec[3];
        npsoff_force_applied(env, f, org, vec);
        npsoff_force_def def;
        npsoff_force_get_def(env, f, &def);
        bool asleep = npsoff_force_asleep(env, f);
        double len = sqrt(vec[0] * vec[0] + vec[1] * vec[1] + vec[2] * vec[2]), lo, hi;
        length_range(def.magnitude_low, def.magnitude_high, &lo, &hi);
        bool at_limit =
            (isfinite(hi) && len >= hi * (1 - 1e-12) && hi > 0) || (lo > 0 && len <= lo * (1 + 1e-12));
        double *x = fv + 8 * k;
        memcpy(x, org, sizeof org);
        memcpy(x + 3, vec, sizeof vec);
        x[6] = asleep ? 0 : len;
        x[7] = (asleep ? 1 : 0) + (at_limit ? 2 : 0);
        if (!asleep)
            for (int c = 0; c < 3; c++)
                sum[c] += vec[c];
    }
    for (int c = 0; c < 3; c++)
        put_f64(b, e[c]);
    for (int c = 0; c < 3; c++)
        put_f64(b, v[c]);
    for (int c = 0; c < 3; c++)
        put_f64(b, w[c]);
    for (int c = 0; c < 3; c++)
        put_f64(b, sum[c] / mass);
    put_f64(b, mass);
    double gp[3] = {0, 0, 0}, gt[3] = {0, 0, 0};
    if (grabbed) {
        double m[16];
        npsoff_object_matrix(env, o->id, m);
        for (int c = 0; c < 3; c++)
            gp[c] = m[c] * g->point[0] + m[4 + c] * g->point[1] + m[8 + c] * g->point[2] + m[12 + c];
        memcpy(gt, g->target, sizeof gt);
    }
    put_f64(b, grabbed ? 1 : 0);
    for (int c = 0; c < 3; c++)
        put_f64(b, gp[c]);
    for (int c = 0; c < 3; c++)
        put_f64(b, gt[c]);
    if (fv)
        put(b, fv, 8 * o->nforces * sizeof *fv);
    else
        b->nomem = true;
    free(fv);
    k = 0;
    for (npsoff_control_id c = npsoff_object_next_control(env, o->id, NPSOFF_NULL_CONTROL);
         !npsoff_control_is_null(c) && k < o->ncontrols; c = npsoff_object_next_control(env, o->id, c), k++) {
        double t[3], r[3];
        npsoff_control_get_pose(env, c, t, r);
        for (int j = 0; j < 3; j++)
            put_f64(b, t[j]);
        for (int j = 0; j < 3; j++)
            put_f64(b, r[j]);
        const char *name = npsoff_control_name(env, c);
        put_f64(b, name && control_clamped(d, i, name) ? 1 : 0);
    }
}

unsigned char *mover_state_frame(const mover_drive *d, const mover_subscription *sub, uint32_t seq,
                                 size_t *len) {
    wbuf b = {0};
    bool f32 = sub && sub->precision == 32;
    size_t ndetail = 0;
    for (size_t i = 0; i < d->nobjects; i++)
        ndetail += wants_detail(sub, i);
    npsoff_shard_view shards;
    memset(&shards, 0, sizeof shards);
    if (d->env) npsoff_env_shards(d->env, &shards);
    size_t nshards = shards.count < MOVER_MAX_SHARDS_SENT ? shards.count : MOVER_MAX_SHARDS_SENT;
    /* Broken and bent polygons: counted first, for the header. */
    size_t ndeform = 0;
    /* No explosion yet, no polygon broken or bent: the scan of every object is skipped. */
    npsoff_deform_stats ds;
    memset(&ds, 0, sizeof ds);
    if (d->env) npsoff_env_deform_stats_get(d->env, &ds);
    bool deformed = ds.explosions > 0 || ds.bends > 0;
    for (size_t i = 0; deformed && i < d->nobjects; i++) {
        npsoff_geometry g;
        if (npsoff_object_geometry(d->env, d->objects[i].id, &g) != NPSOFF_OK || !g.state) continue;
        ndeform += g.nbends + g.nbroken;
    }
    if (ndeform > MOVER_MAX_DEFORM_ENTRIES) ndeform = MOVER_MAX_DEFORM_ENTRIES;
    unsigned flags = (d->playing ? 1u : 0u) | (d->step < d->end_step ? 2u : 0u) | (d->behind ? 4u : 0u) |
                     (d->rec_full ? 8u : 0u) | (d->pending[0] ? 16u : 0u);
    uint32_t hdr[16] = {MOVER_STATE_MAGIC,     MOVER_STATE_VERSION,
                        (uint32_t)d->revision, flags,
                        (uint32_t)d->step,     (uint32_t)(d->step >> 32),
                        (uint32_t)d->end_step, (uint32_t)(d->end_step >> 32),
                        (uint32_t)d->nobjects, f32 ? 32u : 64u,
                        (uint32_t)ndetail,     (uint32_t)nshards,
                        (uint32_t)ndeform,     seq,
                        (uint32_t)d->input_id, (uint32_t)(d->input_id >> 32)};
    put(&b, hdr, sizeof hdr);
    put_f64(&b, (double)d->step * d->setup.dt);
    put_f64(&b, d->speed);
    /* The poses, straight into the buffer (7 values an object; the most objects a drive holds
     * keep this far from overflow). */
    size_t width = f32 ? 4 : 8, nposes = d->env ? d->nobjects : 0;
    if (reserve(&b, 7 * width * nposes + 8)) {
        unsigned char *w = b.p + b.n;
        for (size_t i = 0; i < nposes; i++) {
            double v[7] = {0, 0, 0, 1, 0, 0, 0};
            npsoff_object_get(d->env, d->objects[i].id, NPSOFF_POSITION, v);
            npsoff_object_get_quaternion(d->env, d->objects[i].id, v + 3);
            if (f32) {
                float f[7];
                for (int c = 0; c < 7; c++)
                    f[c] = (float)v[c];
                memcpy(w, f, sizeof f);
            } else {
                memcpy(w, v, sizeof v);
            }
            w += 7 * width;
        }
        b.n += 7 * width * nposes;
    }
    align8(&b);
    for (size_t i = 0; d->env && i < d->nobjects; i++)
        if (wants_detail(sub, i)) detail(&b, d, i);
    for (size_t s = 0; s < nshards; s++)
        for (int c = 0; c < 9; c++)
            put_f32(&b, shards.triangles[9 * s + (size_t)c]);
    size_t written = 0;
    for (size_t i = 0; deformed && i < d->nobjects && written < ndeform; i++) {
        npsoff_geometry g;
        if (npsoff_object_geometry(d->env, d->objects[i].id, &g) != NPSOFF_OK || !g.state) continue;
        for (size_t p = 0; p < g.npolygons && written < ndeform; p++) {
            if (g.state[p] == NPSOFF_POLYGON_INTACT) continue;
            put_u32(&b, (uint32_t)i);
            put_u32(&b, (uint32_t)p);
            put_u32(&b, g.state[p]);
            const double *pt = NULL;
            if (g.state[p] == NPSOFF_POLYGON_BENT && g.bend_of && g.bend_of[p] < g.nbends)
                pt = g.bends[g.bend_of[p]].point;
            for (int c = 0; c < 3; c++)
                put_f32(&b, pt ? pt[c] : 0);
            written++;
        }
    }
    /* The DIS ghosts (drive_dis.c): entity, force, type, marking, box, pose (always f64; not
     * aligned: readers copy or use a DataView). */
    size_t nghosts = d->env && d->nghosts < MOVER_MAX_GHOSTS_SENT ? d->nghosts
                     : d->env                                     ? MOVER_MAX_GHOSTS_SENT
                                                                  : 0;
    put_u32(&b, (uint32_t)nghosts);
    put_u32(&b, 0);
    for (size_t i = 0; i < nghosts; i++) {
        const mover_ghost *g = &d->ghosts[i];
        double p[3] = {0, 0, 0}, q[4] = {1, 0, 0, 0};
        npsoff_object_get(d->env, g->id, NPSOFF_POSITION, p);
        npsoff_object_get_quaternion(d->env, g->id, q);
        put_u32(&b, g->site);
        put_u32(&b, g->application);
        put_u32(&b, g->entity);
        put_u32(&b, g->force);
        put(&b, g->type, 8);
        put(&b, g->marking, 12);
        for (int c = 0; c < 3; c++)
            put_f32(&b, g->extent[c]);
        for (int c = 0; c < 3; c++)
            put_f64(&b, p[c]);
        for (int c = 0; c < 4; c++)
            put_f64(&b, q[c]);
    }
    if (b.nomem) {
        free(b.p);
        return NULL;
    }
    /* The count the header promised: a polygon that went intact since the count is not sent. */
    if (written != ndeform) memcpy(b.p + 12 * 4, &(uint32_t){(uint32_t)written}, 4);
    *len = b.n;
    return b.p;
}

unsigned char *mover_history_frame(const mover_drive *d, uint64_t from, uint64_t to, uint64_t every,
                                   const size_t *objects, size_t nobjects, size_t *len, char *why,
                                   size_t nwhy) {
    if (!d->setup.record || !d->rec || d->rec_steps == 0) {
        snprintf(why, nwhy, "nothing is recorded: the drive's setup records no states, or it has not begun");
        return NULL;
    }
    if (to >= d->rec_steps) to = d->rec_steps - 1;
    if (from > to) {
        snprintf(why, nwhy, "'from' is after the last step recorded (%llu)",
                 (unsigned long long)d->rec_steps - 1);
        return NULL;
    }
    if (every == 0) every = 1;
    size_t stride = 0;
    for (size_t k = 0; k < nobjects; k++) {
        if (objects[k] >= d->nobjects || d->objects[objects[k]].rec_offset == SIZE_MAX) {
            snprintf(why, nwhy, "object %zu is not recorded (only the first %d are)", objects[k],
                     MOVER_RECORD_OBJECTS);
            return NULL;
        }
        const mover_drive_object *o = &d->objects[objects[k]];
        stride += 12 + 3 + o->nforces + 6 * o->ncontrols;
    }
    uint64_t count = (to - from) / every + 1;
    if (stride && count > ((size_t)64 << 20) / (stride * 8)) {
        snprintf(why, nwhy,
                 "%llu samples of %zu values are more than one frame holds (64 MiB): ask every N steps",
                 (unsigned long long)count, stride);
        return NULL;
    }
    wbuf b = {0};
    uint32_t hdr[16] = {MOVER_HISTORY_MAGIC,
                        MOVER_HISTORY_VERSION,
                        (uint32_t)d->revision,
                        (uint32_t)from,
                        (uint32_t)(from >> 32),
                        (uint32_t)count,
                        (uint32_t)every,
                        (uint32_t)nobjects,
                        (uint32_t)stride,
                        (uint32_t)(every >> 32),
                        0,
                        0,
                        0,
                        0,
                        0,
                        0};
    put(&b, hdr, sizeof hdr);
    for (size_t k = 0; k < nobjects; k++)
        put_u32(&b, (uint32_t)objects[k]);
    align8(&b);
    for (uint64_t s = 0; s < count; s++) {
        const double *blk = mover_drive_recorded(d, from + s * every);
        for (size_t k = 0; k < nobjects; k++) {
            const mover_drive_object *o = &d->objects[objects[k]];
            put(&b, blk + o->rec_offset, (12 + 3 + o->nforces + 6 * o->ncontrols) * sizeof(double));
        }
    }
    if (b.nomem) {
        free(b.p);
        snprintf(why, nwhy, "out of memory");
        return NULL;
    }
    *len = b.n;
    return b.p;
}
