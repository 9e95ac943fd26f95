/* irbuild.c - the IR geometry builder: vertex pool with exact-duplicate merging. */
#include "irbuild.h"

#include <math.h>
#include <string.h>

#include "../common/alloc.h"
#include "../common/normal.h"
#include "parallel.h"

void irb_init(irb *b) {
    memset(b, 0, sizeof *b);
    b->current.break_threshold = INFINITY;
    b->current.bend_threshold = INFINITY;
    b->state_changed = true;
}

static bool rehash(irb *b, size_t cap);
static uint64_t vertex_hash(const double v[3]);

void irb_reserve(irb *b, size_t polygons) {
    if (polygons < 4096 || polygons > SIZE_MAX / 3) return;
    size_t cap;
    cap = b->polys_cap;
    (void)common_grow((void **)&b->polys, &cap, polygons, sizeof *b->polys);
    b->polys_cap = cap;
    cap = b->corners_cap;
    (void)common_grow((void **)&b->corners, &cap, 3 * polygons, sizeof *b->corners);
    b->corners_cap = cap;
    cap = b->verts_cap;
    (void)common_grow((void **)&b->verts, &cap, polygons / 2, sizeof *b->verts);
    b->verts_cap = cap;
    /* The vertex table, for the vertices the arrays have room for at half load (the hint is
     * generous: most texts have half as many polygons and a vertex per two of them): growing
     * it by doubling hashes every vertex again each time. */
    size_t slots = 1024;
    while (slots < polygons / 2 && slots < ((size_t)1 << 31))
        slots *= 2;
    if (slots > b->slots_cap) (void)rehash(b, slots);
}

void irb_reserve_exact(irb *b, size_t polygons, size_t corners, size_t vertices, size_t lines) {
    size_t cap;
    cap = b->polys_cap;
    if (common_grow((void **)&b->polys, &cap, b->npolys + polygons, sizeof *b->polys) == 0)
        b->polys_cap = cap;
    cap = b->corners_cap;
    if (common_grow((void **)&b->corners, &cap, b->ncorners + corners, sizeof *b->corners) == 0)
        b->corners_cap = cap;
    cap = b->verts_cap;
    if (common_grow((void **)&b->verts, &cap, b->nverts + vertices, sizeof *b->verts) == 0)
        b->verts_cap = cap;
    cap = b->lines_cap;
    if (common_grow((void **)&b->lines, &cap, b->nlines + lines, sizeof *b->lines) == 0) b->lines_cap = cap;
}

void irb_init_part(irb *b) {
    irb_init(b);
    b->current.inherit = IRB_INHERIT_ALL;
}

void irb_release(irb *b) {
    common_free(b->verts);
    common_free(b->slots);
    common_free(b->corners);
    common_free(b->polys);
    common_free(b->lines);
    common_free(b->states);
    memset(b, 0, sizeof *b);
}

static uint64_t vertex_hash(const double v[3]) {
    uint64_t h = 0x9E3779B97F4A7C15ull;
    for (int k = 0; k < 3; k++) {
        double x = v[k] == 0 ? 0.0 : v[k]; /* -0 and +0 are the same point */
        uint64_t bits;
        memcpy(&bits, &x, sizeof bits);
        h = (h ^ bits) * 0xFF51AFD7ED558CCDull;
        h ^= h >> 32;
    }
    return h;
}

static bool same_point(const double a[3], const double b[3]) {
    return a[0] == b[0] && a[1] == b[1] && a[2] == b[2];
}

/* A recent entry: the index + 1 below, 32 bits of the hash above. */
static uint64_t slot_of(size_t i, uint64_t h) { return (h & 0xFFFFFFFF00000000ull) | (uint64_t)(i + 1); }
static uint32_t slot_index(uint64_t slot) { return (uint32_t)slot - 1; }
static bool slot_tag_is(uint64_t slot, uint64_t h) { return ((slot ^ h) >> 32) == 0; }

/* A table slot (irbuild.h): index + 1 in the bits below tag_mask, the hash's bits under the
 * mask (taken from its high half: the position is its low bits) above. */
static uint32_t table_slot(const irb *b, size_t i, uint64_t h) {
    return (uint32_t)(i + 1) | ((uint32_t)(h >> 32) & b->tag_mask);
}
static uint32_t table_index(const irb *b, uint32_t slot) { return (slot & ~b->tag_mask) - 1; }
static bool table_tag_is(const irb *b, uint32_t slot, uint64_t h) {
    return ((slot ^ (uint32_t)(h >> 32)) & b->tag_mask) == 0;
}

/* Puts vertices [from, to) into the table, which has room for them and holds none of them. */
static void index_range(irb *b, size_t from, size_t to) {
    size_t mask = b->slots_cap - 1;
    for (size_t i = from; i < to; i++) {
        uint64_t h = vertex_hash(b->verts[i]);
        size_t s = (size_t)h & mask;
        while (b->slots[s])
            s = (s + 1) & mask;
        b->slots[s] = table_slot(b, i, h);
    }
}

static bool rehash(irb *b, size_t cap) {
    uint32_t *slots = common_calloc(cap, sizeof *slots);
    if (!slots) return false;
    common_free(b->slots);
    b->slots = slots;
    b->slots_cap = cap;
    /* cap = 2^k holds indices + 1 below 2^k (it is at most half full): the bits from k up are
     * the tag's. */
    unsigned k = 0;
    while (k < 32 && ((size_t)1 << k) < cap)
        k++;
    b->tag_mask = k < 32 ? ~(((uint32_t)1 << k) - 1) : 0;
    index_range(b, 0, b->nverts);
    b->nindexed = b->nverts;
    return true;
}

/* A table size (a power of two) that holds n vertices at most half full, from cap up. */
static size_t table_cap(size_t cap, size_t n) {
    if (!cap) cap = 1024;
    while ((n + 1) * 2 > cap)
        cap *= 2;
    return cap;
}

/* Makes the table hold every vertex, at most half full.  False when out of memory. */
static bool index_rest(irb *b) {
    if ((b->nverts + 1) * 2 > b->slots_cap) return rehash(b, table_cap(b->slots_cap, b->nverts));
    index_range(b, b->nindexed, b->nverts);
    b->nindexed = b->nverts;
    return true;
}

/* The index of v (of hash h) among the vertices the table holds, or UINT32_MAX. */
static uint32_t find_indexed(const irb *b, const double v[3], uint64_t h) {
    if (!b->slots_cap) return UINT32_MAX;
    size_t mask = b->slots_cap - 1, s = (size_t)h & mask;
    for (uint32_t e; (e = b->slots[s]) != 0; s = (s + 1) & mask)
        if (table_tag_is(b, e, h) && same_point(b->verts[table_index(b, e)], v)) return table_index(b, e);
    return UINT32_MAX;
}

static uint32_t hashed_index(irb *b, const double v[3], uint64_t h);

/* The index of v in the pool, adding it if new.  UINT32_MAX when out of memory or when the
 * pool would pass 2^32 - 2 vertices (the IR's index width). */
static uint32_t vertex_index(irb *b, const double v[3]) {
    uint64_t h = vertex_hash(v);
    /* The recent entry's tag is the hash's low bits: its position is the high ones. */
    uint64_t *r = &b->recent[h >> 50], tag = h << 32;
    if (*r && slot_tag_is(*r, tag) && same_point(b->verts[slot_index(*r)], v)) return slot_index(*r);
    uint32_t i = hashed_index(b, v, h);
    if (i != UINT32_MAX) *r = slot_of(i, tag);
    return i;
}

static uint32_t hashed_index(irb *b, const double v[3], uint64_t h) {
    if ((b->nindexed < b->nverts || (b->nverts + 1) * 2 > b->slots_cap) && !index_rest(b)) return UINT32_MAX;
    size_t mask = b->slots_cap - 1, s = (size_t)h & mask;
    for (uint32_t e; (e = b->slots[s]) != 0; s = (s + 1) & mask)
        if (table_tag_is(b, e, h) && same_point(b->verts[table_index(b, e)], v)) return table_index(b, e);
    if (b->nverts >= UINT32_MAX - 2) return UINT32_MAX;
    if (b->nverts == b->verts_cap &&
        common_grow((void **)&b->verts, &b->verts_cap, b->nverts + 1, sizeof *b->verts) != 0)
        return UINT32_MAX;
    memcpy(b->verts[b->nverts], v, sizeof b->verts[0]);
    b->slots[s] = table_slot(b, b->nverts, h);
    b->nindexed = b->nverts + 1;
    return (uint32_t)b->nverts++;
}

static void state_name(irb *b, const char **slot, const char *name, unsigned bit) {
    *slot = name;
    b->current.inherit &= ~bit;
    b->state_changed = true;
    b->any_set = true;
}
void irb_set_material(irb *b, const char *name) {
    state_name(b, &b->current.material, name, IRB_INHERIT_MATERIAL);
}
void irb_set_texture(irb *b, const char *name) {
    state_name(b, &b->current.texture, name, IRB_INHERIT_TEXTURE);
}
void irb_set_light(irb *b, const char *name) { state_name(b, &b->current.light, name, IRB_INHERIT_LIGHT); }
void irb_set_lmodel(irb *b, const char *name) { state_name(b, &b->current.lmodel, name, IRB_INHERIT_LMODEL); }
void irb_set_thresholds(irb *b, double brk, double bend) {
    b->current.break_threshold = brk;
    b->current.bend_threshold = bend;
    b->current.inherit &= ~(unsigned)IRB_INHERIT_THRESHOLDS;
    b->state_changed = true;
    b->any_set = true;
}

/* The index of the current state, recording it once per change. */
static uint32_t state_index(irb *b) {
    if (b->state_changed) {
        if (common_grow((void **)&b->states, &b->states_cap, b->nstates + 1, sizeof *b->states) != 0) {
            b->nomem = true;
            return 0;
        }
        if (b->nstates == 0) b->first_fresh = !b->any_set;
        b->states[b->nstates++] = b->current;
        b->state_changed = false;
    }
    return (uint32_t)(b->nstates - 1);
}

const irb_state *irb_state_of(const irb *b, uint32_t i) { return i < b->nstates ? &b->states[i] : NULL; }

void irb_begin(irb *b) { b->poly_start = b->ncorners; }

void irb_corner(irb *b, const double v[3]) {
    uint32_t i = vertex_index(b, v);
    if (i == UINT32_MAX ||
        (b->ncorners == b->corners_cap &&
         common_grow((void **)&b->corners, &b->corners_cap, b->ncorners + 1, sizeof *b->corners) != 0)) {
        b->nomem = true;
        return;
    }
    b->corners[b->ncorners++] = i;
}

void irb_end_polygon(irb *b, const double normal[3], npsoff_poly_source source, uint32_t group,
                     uint32_t line) {
    if (b->nomem) return;
    if (b->ncorners - b->poly_start > UINT32_MAX || b->ncorners > UINT32_MAX) {
        b->nomem = true;
        return;
    }
    if (b->npolys == b->polys_cap &&
        common_grow((void **)&b->polys, &b->polys_cap, b->npolys + 1, sizeof *b->polys) != 0) {
        b->nomem = true;
        return;
    }
    npsoff_polygon *p = &b->polys[b->npolys];
    memset(p, 0, sizeof *p);
    p->first = (uint32_t)b->poly_start;
    p->count = (uint32_t)(b->ncorners - b->poly_start);
    p->material = state_index(b);
    p->texture = p->light = p->lmodel = NPSOFF_NONE;
    if (normal) {
        /* The plain formula, which ascii.c's normalises_to mirrors operation for operation.  A
         * stated normal so long that its squares overflow, or so short that they underflow,
         * is first scaled by its largest component: the plain formula would make it zero. */
        double n[3] = {normal[0], normal[1], normal[2]};
        double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (!(len >= 1e-150 && len <= 1e150)) {
            double m = fmax(fabs(n[0]), fmax(fabs(n[1]), fabs(n[2])));
            if (m > 0 && isfinite(m)) {
                for (int k = 0; k < 3; k++)
                    n[k] /= m;
                len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            }
        }
        for (int k = 0; k < 3; k++)
            p->normal[k] = len > 0 ? n[k] / len : 0;
    } else {
        /* The normal the binary format defines (common/normal.c), so a .offb file never stores
         * it: computed normals are left out and computed again by the loader, bit for bit. */
        common_newell_normal((const double(*)[3])b->verts, b->corners + p->first, p->count, p->normal);
    }
    p->source = source;
    p->group = group;
    p->line = line;
    b->npolys++;
}

void irb_end_line(irb *b, uint32_t line) {
    if (b->nomem) return;
    if (common_grow((void **)&b->lines, &b->lines_cap, b->nlines + 1, sizeof *b->lines) != 0) {
        b->nomem = true;
        return;
    }
    npsoff_line *l = &b->lines[b->nlines++];
    l->first = (uint32_t)b->poly_start;
    l->count = (uint32_t)(b->ncorners - b->poly_start);
    l->material = state_index(b);
    l->line = line;
}

size_t irb_scale(irb *b, conv_factor factor) {
    if (factor.hi == 1.0 && factor.lo == 0.0) return SIZE_MAX;
    size_t bad = SIZE_MAX;
    for (size_t i = 0; i < b->nverts; i++)
        for (int k = 0; k < 3; k++) {
            double v = b->verts[i][k], r = conv_apply(v, factor);
            if (bad == SIZE_MAX && (!isfinite(r) || (r == 0 && v != 0))) bad = i;
            b->verts[i][k] = r;
        }
    /* Scaling by a non-zero factor keeps distinct points distinct, but their hashes change:
     * the table is built again when it is next needed (index_rest), usually never (meshes and
     * primitives are merged after scaling). */
    common_free(b->slots);
    b->slots = NULL;
    b->slots_cap = 0;
    b->nindexed = 0;
    return bad;
}

/* ---- joining parts ---- */

void irb_resolve(const irb_state *in_force, irb_state *s) {
    unsigned k = s->inherit;
    if (k & IRB_INHERIT_MATERIAL) s->material = in_force->material;
    if (k & IRB_INHERIT_TEXTURE) s->texture = in_force->texture;
    if (k & IRB_INHERIT_LIGHT) s->light = in_force->light;
    if (k & IRB_INHERIT_LMODEL) s->lmodel = in_force->lmodel;
    if (k & IRB_INHERIT_THRESHOLDS) {
        s->break_threshold = in_force->break_threshold;
        s->bend_threshold = in_force->bend_threshold;
    }
    s->inherit = in_force->inherit & k;
}

static uint32_t shifted_line(uint32_t line, int64_t delta) {
    int64_t l = (int64_t)line + delta;
    return l < 0 ? 0 : l > UINT32_MAX ? UINT32_MAX : (uint32_t)l;
}

/* Copies n elements of `size` bytes from src to dst, in slices; with consume, each slice's
 * pages of src go back to the kernel once copied (see irb_append_consume). */
static void copy_released(void *dst, const void *src, size_t n, size_t size, bool consume) {
    const size_t slice = (size_t)4 << 20;
    size_t bytes = n * size, done = 0;
    while (done < bytes) {
        size_t k = bytes - done < slice ? bytes - done : slice;
        memcpy((char *)dst + done, (const char *)src + done, k);
        if (consume) common_release_pages((char *)src + done, k);
        done += k;
    }
}

static bool append(irb *b, irb *part, int64_t line_delta, bool consume, unsigned threads);

bool irb_append(irb *b, const irb *part, int64_t line_delta) {
    return append(b, (irb *)part, line_delta, false, 1); /* not changed without consume */
}

bool irb_append_consume(irb *b, irb *part, int64_t line_delta, unsigned threads) {
    bool ok = append(b, part, line_delta, true, threads);
    irb_release(part);
    return ok;
}

/* Joining a part is three steps, the first and the last in numbered tasks (parallel.h) when
 * threads are given, each task writing its own slice:
 *  1. each of the part's vertices is looked up among b's (b's table is only read), and its
 *     polygon records are copied, renumbered (the corners from base, the states through
 *     smap), a slice at a time; with consume each slice's pages go back to the kernel once
 *     copied, so the two arrays' peaks do not add up;
 *  2. the vertices not found are added to b's pool, in the order the part first used them,
 *     which is the order b would have met them in (a part's vertices are distinct: its own
 *     builder merged them, so none of them can match another);
 *  3. the part's corners are renumbered into b's.
 * The indices are the ones b would have given one vertex after the other, whatever the number
 * of threads.  The vertices added in step 2 go into b's table when it is next needed
 * (index_rest): after the file's last part, usually never. */
enum { JOIN_VERTS = 1 << 16, JOIN_POLYS = 1 << 16, JOIN_CORNERS = 1 << 18 };
static size_t join_task_size; /* 0: the sizes above */

void irb_set_join_task_size(size_t n) { join_task_size = n; }
static size_t task_size(size_t usual) { return join_task_size ? join_task_size : usual; }

typedef struct join_work {
    irb *b;
    const irb *part;
    uint32_t *vmap;
    const uint32_t *smap;
    npsoff_polygon *to;
    size_t base;
    int64_t line_delta;
    bool consume;
    size_t nvtasks, nptasks;
} join_work;

static size_t tasks_of(size_t n, size_t each) { return (n + each - 1) / each; }

static void join_lookup_or_copy(void *user, size_t task) {
    const join_work *w = user;
    const irb *part = w->part;
    if (task < w->nvtasks) {
        size_t each = task_size(JOIN_VERTS), from = task * each;
        size_t to = from + each < part->nverts ? from + each : part->nverts;
        for (size_t i = from; i < to; i++)
            w->vmap[i] = find_indexed(w->b, part->verts[i], vertex_hash(part->verts[i]));
        return;
    }
    size_t each = task_size(JOIN_POLYS), from = (task - w->nvtasks) * each;
    size_t to = from + each < part->npolys ? from + each : part->npolys;
    npsoff_polygon *dst = w->to + from;
    copy_released(dst, part->polys + from, to - from, sizeof *part->polys, w->consume);
    for (size_t i = 0; i < to - from; i++) {
        dst[i].first += (uint32_t)w->base;
        dst[i].material = w->smap[dst[i].material];
        dst[i].line = shifted_line(dst[i].line, w->line_delta);
    }
}

static void join_corners(void *user, size_t task) {
    const join_work *w = user;
    size_t each = task_size(JOIN_CORNERS), from = task * each;
    size_t to = from + each < w->part->ncorners ? from + each : w->part->ncorners;
    uint32_t *dst = w->b->corners + w->base;
    for (size_t i = from; i < to; i++)
        dst[i] = w->vmap[w->part->corners[i]];
}

static bool append(irb *b, irb *part, int64_t line_delta, bool consume, unsigned threads) {
    if (b->nomem || part->nomem) {
        b->nomem = true;
        return false;
    }
    if (consume) { /* the part's vertex table is not needed to merge its vertices into b */
        common_free(part->slots);
        part->slots = NULL;
        part->slots_cap = 0;
    }
    uint32_t *vmap = common_malloc((part->nverts ? part->nverts : 1) * sizeof *vmap);
    uint32_t *smap = common_malloc((part->nstates ? part->nstates : 1) * sizeof *smap);
    bool ok = vmap && smap;
    /* The part's states, each recorded where b would have recorded it: its first one, made
     * before any state token of the part, is b's state in force, which b recorded already
     * unless a token changed it since. */
    irb_state in_force = b->current;
    for (size_t i = 0; ok && i < part->nstates; i++) {
        irb_state st = part->states[i];
        irb_resolve(&in_force, &st);
        if (i == 0 && part->first_fresh && !b->state_changed && b->nstates > 0) {
            smap[i] = (uint32_t)(b->nstates - 1);
            continue;
        }
        ok = common_grow((void **)&b->states, &b->states_cap, b->nstates + 1, sizeof *b->states) == 0;
        if (ok) {
            b->states[b->nstates] = st;
            smap[i] = (uint32_t)b->nstates++;
        }
    }
    size_t base = b->ncorners;
    ok = ok && part->ncorners <= UINT32_MAX - base;
    ok = ok &&
         common_grow((void **)&b->corners, &b->corners_cap, base + part->ncorners, sizeof *b->corners) == 0;
    ok =
        ok && common_grow((void **)&b->polys, &b->polys_cap, b->npolys + part->npolys, sizeof *b->polys) == 0;
    ok =
        ok && common_grow((void **)&b->lines, &b->lines_cap, b->nlines + part->nlines, sizeof *b->lines) == 0;
    ok =
        ok && common_grow((void **)&b->verts, &b->verts_cap, b->nverts + part->nverts, sizeof *b->verts) == 0;
    /* Step 1 reads b's table: it must hold every vertex of b. */
    ok = ok && index_rest(b);
    if (!ok) {
        common_free(vmap);
        common_free(smap);
        b->nomem = true;
        return false;
    }
    join_work w = {b,
                   part,
                   vmap,
                   smap,
                   b->polys ? b->polys + b->npolys : NULL,
                   base,
                   line_delta,
                   consume,
                   tasks_of(part->nverts, task_size(JOIN_VERTS)),
                   tasks_of(part->npolys, task_size(JOIN_POLYS))};
    if (threads <= 1) {
        /* One thread: each vertex looked up and added in one probe, the table kept whole. */
        for (size_t i = 0; ok && i < part->nverts; i++) {
            vmap[i] = hashed_index(b, part->verts[i], vertex_hash(part->verts[i]));
            ok = vmap[i] != UINT32_MAX;
        }
        for (size_t t = 0; t < w.nptasks; t++)
            join_lookup_or_copy(&w, w.nvtasks + t);
    } else
        par_run(w.nvtasks + w.nptasks, threads, join_lookup_or_copy, &w);
    for (size_t i = 0; ok && i < part->nverts; i++) {
        if (vmap[i] != UINT32_MAX) continue;
        if (b->nverts >= UINT32_MAX - 2) {
            ok = false;
            break;
        }
        memcpy(b->verts[b->nverts], part->verts[i], sizeof b->verts[0]);
        vmap[i] = (uint32_t)b->nverts++;
    }
    if (ok) {
        if (consume) common_release_pages(part->verts, part->nverts * sizeof *part->verts);
        par_run(tasks_of(part->ncorners, task_size(JOIN_CORNERS)), threads, join_corners, &w);
        if (consume) common_release_pages(part->corners, part->ncorners * sizeof *part->corners);
    }
    if (!ok) {
        common_free(vmap);
        common_free(smap);
        b->nomem = true;
        return false;
    }
    b->ncorners += part->ncorners;
    b->npolys += part->npolys;
    for (size_t i = 0; i < part->nlines; i++) {
        npsoff_line l = part->lines[i];
        l.first += (uint32_t)base;
        l.material = smap[l.material];
        l.line = shifted_line(l.line, line_delta);
        b->lines[b->nlines++] = l;
    }
    /* The state in force after the part, and whether b must record it again. */
    irb_state after = part->current;
    irb_resolve(&in_force, &after);
    b->current = after;
    if (part->nstates == 0)
        b->state_changed = b->state_changed || part->any_set;
    else
        b->state_changed = part->state_changed;
    b->poly_start = b->ncorners;
    common_free(vmap);
    common_free(smap);
    return true;
}
