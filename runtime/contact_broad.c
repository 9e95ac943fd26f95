/* contact_broad.c - the broadphase: every pair of moving boxes that overlap, rebuilt each step
 * from scratch as a hierarchy of sorted uniform grids (docs/contact.md section 2, which says
 * why not a dynamic tree or sweep-and-prune).
 *
 * Each box goes to the grid whose cells are the smallest power of two no smaller than its
 * largest side (a "level"), in the cell of its centre.  Two boxes of one level that overlap
 * have centres in the same or neighbouring cells, so each cell is compared with itself and its
 * 13 neighbours that come after it: the cells are sorted (a radix sort of packed keys) and
 * walked in order with one cursor per neighbouring row, which only moves forwards, so the walk
 * is one pass over memory.  A box of a finer level is then compared with the 27 cells around it
 * in each coarser level, found by binary search.  Static shapes are not here: contact.c keeps
 * them in a bounding volume hierarchy built once.
 *
 * The work is cut into eight fixed ranges of cells, shared out between the environment's
 * threads; each part writes into a buffer of its own, sized from the last step, and the parts
 * are concatenated in order, so the pairs and their order do not depend on the number of
 * threads.  A part that
 * runs out of room counts what it could not write; the caller grows its buffer and runs that
 * part again alone, so steady steps allocate nothing. */
#include <string.h>
#include <time.h>

#include "../common/alloc.h"
#include "contact_internal.h"

/* The walk is cut into a fixed number of parts whatever the threads, so that the pairs come
 * out in the same order on any machine. */
enum { MAX_LEVELS = 64, PARTS = 8 };

typedef struct level {
    int exp; /* cell side 2^exp */
    double h, inv;
    size_t first, count; /* its boxes in sorted order: keys[first .. first + count) */
    int64_t min[3];      /* lowest cell coordinate - 1 */
    uint64_t n[3];       /* cells per axis, with a cell of room on either side */
} level;

typedef struct part_out {
    rt_pair *p;
    size_t n, cap, want; /* want: the pairs it found (n < want: ran out of room) */
} part_out;

struct rt_broad {
    size_t cap;
    uint64_t *key, *key2; /* sort keys and scratch */
    uint32_t *idx, *idx2;
    int16_t *exp; /* per box */
    /* The boxes and their moving flags in sorted order, so that the walk reads memory in
     * order (through idx it missed the cache on nearly every box of a million). */
    float (*sbox)[6];
    uint8_t *smov;
    level lv[MAX_LEVELS];
    unsigned nlevels;
    part_out out[PARTS];
    rt_pair *pairs;
    size_t npairs, pair_cap;
    double times[3];
};

npsoff_status rt_broad_new(rt_broad **out) {
    *out = common_calloc(1, sizeof **out);
    return *out ? NPSOFF_OK : NPSOFF_ERR_NOMEM;
}

void rt_broad_free(rt_broad *bp) {
    if (!bp) return;
    common_free(bp->key);
    common_free(bp->key2);
    common_free(bp->idx);
    common_free(bp->idx2);
    common_free(bp->exp);
    common_free(bp->sbox);
    common_free(bp->smov);
    for (unsigned p = 0; p < PARTS; p++)
        common_free(bp->out[p].p);
    common_free(bp->pairs);
    common_free(bp);
}

void rt_broad_times(const rt_broad *bp, double t[3]) { memcpy(t, bp->times, sizeof bp->times); }
unsigned rt_broad_levels(const rt_broad *bp) { return bp->nlevels; }

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static bool overlap(const float *a, const float *b) {
    return a[0] <= b[3] && b[0] <= a[3] && a[1] <= b[4] && b[1] <= a[4] && a[2] <= b[5] && b[2] <= a[5];
}

static inline void emit(part_out *o, uint32_t a, uint32_t b) {
    if (o->n < o->cap) {
        rt_pair *p = &o->p[o->n++];
        p->a = a < b ? a : b;
        p->b = a < b ? b : a;
    }
    o->want++;
}

/* ---- keys ---- */

static int64_t cell_of(double c, double inv) {
    double f = floor(c * inv);
    return f < -4e15 ? (int64_t)-4e15 : f > 4e15 ? (int64_t)4e15 : (int64_t)f;
}

static uint64_t key_of(const level *L, int64_t x, int64_t y, int64_t z) {
    return ((uint64_t)(z - L->min[2]) * L->n[1] + (uint64_t)(y - L->min[1])) * L->n[0] +
           (uint64_t)(x - L->min[0]);
}

/* The cell ranges of one level: lowest and highest cell of its boxes; the cell side doubles
 * while the packed key would not fit in 62 bits (boxes spread far apart for their size). */
static void level_frame(level *L, const float (*box)[6], const uint32_t *idx) {
    for (;;) {
        int64_t lo[3] = {INT64_MAX, INT64_MAX, INT64_MAX}, hi[3] = {INT64_MIN, INT64_MIN, INT64_MIN};
        for (size_t i = 0; i < L->count; i++) {
            const float *b = box[idx[L->first + i]];
            for (int k = 0; k < 3; k++) {
                int64_t c = cell_of(0.5 * ((double)b[k] + (double)b[k + 3]), L->inv);
                if (c < lo[k]) lo[k] = c;
                if (c > hi[k]) hi[k] = c;
            }
        }
        double cells = 1;
        for (int k = 0; k < 3; k++) {
            L->min[k] = lo[k] - 1;
            L->n[k] = (uint64_t)(hi[k] - lo[k]) + 3;
            cells *= (double)L->n[k];
        }
        if (cells < 4e18) return;
        L->exp++;
        L->h *= 2;
        L->inv *= 0.5;
    }
}

/* LSD radix sort of (key, idx) in [first, first + n) by the low `bits` bits, 11 at a time;
 * stable, so boxes of one cell stay in index order. */
static void radix(rt_broad *bp, size_t first, size_t n, unsigned bits) {
    uint64_t *k = bp->key + first, *k2 = bp->key2 + first;
    uint32_t *v = bp->idx + first, *v2 = bp->idx2 + first;
    size_t count[2048];
    for (unsigned shift = 0; shift < bits; shift += 11) {
        memset(count, 0, sizeof count);
        for (size_t i = 0; i < n; i++)
            count[(k[i] >> shift) & 2047]++;
        size_t sum = 0;
        for (size_t d = 0; d < 2048; d++) {
            size_t c = count[d];
            count[d] = sum;
            sum += c;
        }
        for (size_t i = 0; i < n; i++) {
            size_t d = count[(k[i] >> shift) & 2047]++;
            k2[d] = k[i];
            v2[d] = v[i];
        }
        uint64_t *tk = k;
        k = k2, k2 = tk;
        uint32_t *tv = v;
        v = v2, v2 = tv;
    }
    if (k != bp->key + first) {
        memcpy(bp->key + first, k, n * sizeof *k);
        memcpy(bp->idx + first, v, n * sizeof *v);
    }
}

/* ---- the walk ---- */

typedef struct job {
    rt_broad *bp;
    const float (*box)[6]; /* in sorted order (bp->sbox) */
    const uint8_t *moving; /* in sorted order (bp->smov) */
    unsigned nparts;       /* fixed parts: PARTS, or 1 for a small n */
} job;

/* The position of the first key >= k in [lo, hi). */
static size_t lower(const uint64_t *keys, size_t lo, size_t hi, uint64_t k) {
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (keys[mid] < k)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

/* Sorted positions [s, e) of level L, s and e on cell boundaries. */
static void sweep(const job *j, const level *L, size_t s, size_t e, part_out *o) {
    const rt_broad *bp = j->bp;
    const uint64_t *keys = bp->key;
    const uint32_t *idx = bp->idx;
    const size_t end = L->first + L->count;
    const uint64_t nx = L->n[0], nxy = L->n[0] * L->n[1];
    /* The rows after this one that hold neighbours: (dy, dz) = (1, 0), (-1, 1), (0, 1), (1, 1). */
    const uint64_t row[4] = {nx, nxy - nx, nxy, nxy + nx};
    size_t cur[4];
    if (s >= e) return;
    for (int r = 0; r < 4; r++)
        cur[r] = lower(keys, s, end, keys[s] + row[r] - 1);
    size_t i = s;
    while (i < e) {
        uint64_t k = keys[i];
        size_t ce = i + 1;
        while (ce < end && keys[ce] == k)
            ce++;
        /* Within the cell, and with the cell after it in its row. */
        size_t ne = ce;
        while (ne < end && keys[ne] == k + 1)
            ne++;
        for (size_t a = i; a < ce; a++) {
            const float *ba = j->box[a];
            for (size_t b = a + 1; b < ne; b++)
                if ((j->moving[a] | j->moving[b]) && overlap(ba, j->box[b])) emit(o, idx[a], idx[b]);
        }
        /* The three cells x - 1 .. x + 1 of each following row. */
        for (int r = 0; r < 4; r++) {
            uint64_t from = k + row[r] - 1, to = k + row[r] + 1;
            while (cur[r] < end && keys[cur[r]] < from)
                cur[r]++;
            for (size_t b = cur[r]; b < end && keys[b] <= to; b++) {
                const float *bb = j->box[b];
                for (size_t a = i; a < ce; a++)
                    if ((j->moving[a] | j->moving[b]) && overlap(j->box[a], bb)) emit(o, idx[a], idx[b]);
            }
        }
        i = ce;
    }
}

/* Boxes [s, e) of level F (positions) against every cell of coarser level C near them. */
static void cross(const job *j, const level *C, size_t s, size_t e, part_out *o) {
    const rt_broad *bp = j->bp;
    const size_t cend = C->first + C->count;
    for (size_t a = s; a < e; a++) {
        const float *ba = j->box[a];
        int64_t c[3];
        for (int k = 0; k < 3; k++) {
            c[k] = cell_of(0.5 * ((double)ba[k] + (double)ba[k + 3]), C->inv);
            /* Outside the coarse level's frame by more than a cell: no neighbour there. */
            if (c[k] < C->min[k]) c[k] = C->min[k];
            if (c[k] > C->min[k] + (int64_t)C->n[k] - 1) c[k] = C->min[k] + (int64_t)C->n[k] - 1;
        }
        for (int64_t dz = -1; dz <= 1; dz++)
            for (int64_t dy = -1; dy <= 1; dy++) {
                int64_t y = c[1] + dy, z = c[2] + dz;
                if (y < C->min[1] || z < C->min[2] || y >= C->min[1] + (int64_t)C->n[1] ||
                    z >= C->min[2] + (int64_t)C->n[2])
                    continue;
                int64_t x0 = c[0] - 1 < C->min[0] ? C->min[0] : c[0] - 1;
                int64_t x1 =
                    c[0] + 1 >= C->min[0] + (int64_t)C->n[0] ? C->min[0] + (int64_t)C->n[0] - 1 : c[0] + 1;
                uint64_t from = key_of(C, x0, y, z), to = key_of(C, x1, y, z);
                for (size_t b = lower(bp->key, C->first, cend, from); b < cend && bp->key[b] <= to; b++)
                    if ((j->moving[a] | j->moving[b]) && overlap(ba, j->box[b]))
                        emit(o, bp->idx[a], bp->idx[b]);
            }
    }
}

/* Part p of nparts: its share of every level's cells, then of every finer level's boxes. */
static void run_part(const job *j, unsigned p, unsigned nparts, part_out *o) {
    const rt_broad *bp = j->bp;
    o->n = 0;
    o->want = 0;
    for (unsigned l = 0; l < bp->nlevels; l++) {
        const level *L = &bp->lv[l];
        size_t s = L->first + L->count * p / nparts, e = L->first + L->count * (p + 1) / nparts;
        const size_t end = L->first + L->count;
        /* Cut on cell boundaries: a part starts at the first box of a cell. */
        while (s > L->first && s < end && bp->key[s] == bp->key[s - 1])
            s++;
        while (e > L->first && e < end && bp->key[e] == bp->key[e - 1])
            e++;
        sweep(j, L, s, e, o);
    }
    for (unsigned f = 0; f < bp->nlevels; f++)
        for (unsigned c = f + 1; c < bp->nlevels; c++) {
            const level *F = &bp->lv[f];
            size_t s = F->first + F->count * p / nparts, e = F->first + F->count * (p + 1) / nparts;
            cross(j, &bp->lv[c], s, e, o);
        }
}

static void part_fn(void *ctx, unsigned thread, unsigned nthreads) {
    const job *j = ctx;
    for (unsigned p = thread; p < j->nparts; p += nthreads)
        run_part(j, p, j->nparts, &j->bp->out[p]);
}

npsoff_status rt_broad_pairs(rt_broad *bp, const float (*box)[6], const uint8_t *moving, size_t n,
                             rt_pool *pool, const rt_pair **pairs, size_t *npairs) {
    double t0 = now();
    if (n > UINT32_MAX) return NPSOFF_ERR_LIMIT;
    if (n > bp->cap) {
        size_t cap = bp->cap ? bp->cap : 64;
        while (cap < n)
            cap *= 2;
        uint64_t *k = common_realloc(bp->key, cap * sizeof *k);
        if (k) bp->key = k;
        uint64_t *k2 = common_realloc(bp->key2, cap * sizeof *k2);
        if (k2) bp->key2 = k2;
        uint32_t *i1 = common_realloc(bp->idx, cap * sizeof *i1);
        if (i1) bp->idx = i1;
        uint32_t *i2 = common_realloc(bp->idx2, cap * sizeof *i2);
        if (i2) bp->idx2 = i2;
        int16_t *ex = common_realloc(bp->exp, cap * sizeof *ex);
        if (ex) bp->exp = ex;
        float(*sb)[6] = common_realloc(bp->sbox, cap * sizeof *sb);
        if (sb) bp->sbox = sb;
        uint8_t *sm = common_realloc(bp->smov, cap * sizeof *sm);
        if (sm) bp->smov = sm;
        if (!k || !k2 || !i1 || !i2 || !ex || !sb || !sm) return NPSOFF_ERR_NOMEM;
        bp->cap = cap;
    }
    /* Levels: the exponent of each box's largest side. */
    size_t hist[1200];
    memset(hist, 0, sizeof hist);
    for (size_t i = 0; i < n; i++) {
        const float *b = box[i];
        double e = fmax((double)b[3] - b[0], fmax((double)b[4] - b[1], (double)b[5] - b[2]));
        int x = -60;
        if (e > 0) {
            (void)frexp(e, &x); /* e < 2^x */
            if (x < -60) x = -60;
            if (x > 1100) x = 1100;
        }
        bp->exp[i] = (int16_t)x;
        hist[x + 64]++;
    }
    bp->nlevels = 0;
    size_t first = 0, slot_of_exp[1200];
    for (int x = 0; x < 1200; x++) {
        if (!hist[x]) continue;
        if (bp->nlevels == MAX_LEVELS) { /* cannot happen: at most 1160 exponents, but bounded */
            bp->lv[bp->nlevels - 1].count += hist[x];
            slot_of_exp[x] = bp->nlevels - 1;
            continue;
        }
        level *L = &bp->lv[bp->nlevels];
        L->exp = x - 64;
        L->h = ldexp(1, L->exp);
        L->inv = 1 / L->h;
        L->first = first;
        L->count = hist[x];
        slot_of_exp[x] = bp->nlevels++;
        first += hist[x];
    }
    /* Bucket the boxes by level (stable: index order within a level). */
    size_t fill[MAX_LEVELS];
    for (unsigned l = 0; l < bp->nlevels; l++)
        fill[l] = bp->lv[l].first;
    for (size_t i = 0; i < n; i++)
        bp->idx[fill[slot_of_exp[bp->exp[i] + 64]]++] = (uint32_t)i;
    for (unsigned l = 0; l < bp->nlevels; l++) {
        level *L = &bp->lv[l];
        level_frame(L, box, bp->idx);
        for (size_t i = 0; i < L->count; i++) {
            const float *b = box[bp->idx[L->first + i]];
            int64_t c[3];
            for (int k = 0; k < 3; k++)
                c[k] = cell_of(0.5 * ((double)b[k] + (double)b[k + 3]), L->inv);
            bp->key[L->first + i] = key_of(L, c[0], c[1], c[2]);
        }
    }
    double t1 = now();
    for (unsigned l = 0; l < bp->nlevels; l++) {
        level *L = &bp->lv[l];
        double cells = (double)L->n[0] * (double)L->n[1] * (double)L->n[2];
        unsigned bits = 1;
        while (bits < 63 && ldexp(1, (int)bits) < cells)
            bits++;
        radix(bp, L->first, L->count, bits);
    }
    for (size_t i = 0; i < n; i++) {
        memcpy(bp->sbox[i], box[bp->idx[i]], sizeof bp->sbox[i]);
        bp->smov[i] = moving[bp->idx[i]];
    }
    double t2 = now();
    /* The walk, in parts. */
    unsigned nparts = n >= 4096 ? PARTS : 1;
    job j = {bp, (const float(*)[6])bp->sbox, bp->smov, nparts};
    if (pool && nparts > 1)
        rt_pool_run(pool, part_fn, &j);
    else
        part_fn(&j, 0, 1);
    size_t total = 0;
    for (unsigned p = 0; p < nparts; p++) {
        part_out *o = &bp->out[p];
        if (o->want > o->n) {
            /* Out of room: grow and run this part again alone. */
            size_t cap = o->cap ? o->cap : 256;
            while (cap < o->want)
                cap *= 2;
            rt_pair *q = common_realloc(o->p, cap * sizeof *q);
            if (!q) return NPSOFF_ERR_NOMEM;
            o->p = q;
            o->cap = cap;
            run_part(&j, p, nparts, o);
        }
        total += o->n;
    }
    if (total > bp->pair_cap) {
        size_t cap = bp->pair_cap ? bp->pair_cap : 256;
        while (cap < total)
            cap *= 2;
        rt_pair *q = common_realloc(bp->pairs, cap * sizeof *q);
        if (!q) return NPSOFF_ERR_NOMEM;
        bp->pairs = q;
        bp->pair_cap = cap;
    }
    size_t at = 0;
    for (unsigned p = 0; p < nparts; p++) {
        if (bp->out[p].n) memcpy(bp->pairs + at, bp->out[p].p, bp->out[p].n * sizeof *bp->pairs);
        at += bp->out[p].n;
    }
    bp->npairs = total;
    *pairs = bp->pairs;
    *npairs = total;
    double t3 = now();
    bp->times[0] = t1 - t0;
    bp->times[1] = t2 - t1;
    bp->times[2] = t3 - t2;
    return NPSOFF_OK;
}
