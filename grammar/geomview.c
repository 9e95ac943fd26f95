/* geomview.c - the Geomview OFF reader (geomview.h): the text form of OFF and its prefixes
 * (ST texture coordinates, C colours, N normals, 4 homogeneous coordinates, n dimension),
 * read a line at a time as Geomview writes it.  Assimp 5.2's reader of the same format drops
 * faces of more than 9 corners, misreads colours when normals are present and clamps bad
 * indices; this one keeps every face, reads each field by its place, and refuses what is wrong
 * with the line it is on. */
#include "geomview.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "alloc.h"

#define MAX_TOKENS 64 /* numbers kept per line: a face may have more, read on the fly */
#define MAX_NUMBER 63 /* bytes in one number */

typedef struct token {
    const char *s;
    size_t len;
} token;

typedef struct cursor {
    const char *d;
    size_t n, pos;
    uint32_t line; /* of the line last read */
    uint32_t next_line;
    char *why;
    size_t why_size;
} cursor;

static npsoff_status fail(cursor *c, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(c->why, c->why_size, fmt, ap);
    va_end(ap);
    return NPSOFF_ERR_INVALID;
}

/* The next line with a token on it: its span [*b, *e), comments cut at '#'.  False at the end. */
static bool next_line(cursor *c, const char **b, const char **e) {
    while (c->pos < c->n) {
        size_t start = c->pos, end = start;
        while (end < c->n && c->d[end] != '\n')
            end++;
        c->pos = end < c->n ? end + 1 : end;
        c->line = c->next_line++;
        const char *hash = memchr(c->d + start, '#', end - start);
        size_t stop = hash ? (size_t)(hash - c->d) : end;
        for (size_t i = start; i < stop; i++)
            if (!strchr(" \t\r\f\v", c->d[i])) {
                *b = c->d + start;
                *e = c->d + stop;
                return true;
            }
    }
    return false;
}

static bool is_space(char ch) { return ch == ' ' || ch == '\t' || ch == '\r' || ch == '\f' || ch == '\v'; }

/* Splits [b, e) into tokens: at most max kept, the total counted. */
static size_t split(const char *b, const char *e, token *t, size_t max) {
    size_t count = 0;
    while (b < e) {
        while (b < e && is_space(*b))
            b++;
        if (b == e) break;
        const char *s = b;
        while (b < e && !is_space(*b))
            b++;
        if (count < max) t[count] = (token){s, (size_t)(b - s)};
        count++;
    }
    return count;
}

static bool number(const token *t, double *out) {
    char buf[MAX_NUMBER + 1];
    if (t->len == 0 || t->len > MAX_NUMBER) return false;
    memcpy(buf, t->s, t->len);
    buf[t->len] = '\0';
    /* Only what a decimal number is: no hex, no "inf" or "nan", which strtod would take. */
    for (size_t i = 0; i < t->len; i++)
        if (!strchr("0123456789+-.eE", buf[i])) return false;
    char *end;
    errno = 0;
    double v = strtod(buf, &end);
    if (end != buf + t->len || !isfinite(v)) return false;
    *out = v;
    return true;
}

static bool count_of(const token *t, uint32_t *out) {
    if (t->len == 0 || t->len > 10) return false;
    uint64_t v = 0;
    for (size_t i = 0; i < t->len; i++) {
        if (t->s[i] < '0' || t->s[i] > '9') return false;
        v = v * 10 + (uint64_t)(t->s[i] - '0');
    }
    if (v > UINT32_MAX) return false;
    *out = (uint32_t)v;
    return true;
}

static const char *shown(const token *t, char buf[40]) {
    size_t n = t->len < 32 ? t->len : 32;
    snprintf(buf, 40, "%.*s%s", (int)n, t->s, t->len > 32 ? "..." : "");
    return buf;
}

typedef struct header {
    bool st, c, n, four, dim;
} header;

/* [ST][C][N][4][n]OFF, each prefix at most once. */
static bool parse_keyword(const token *t, header *h) {
    if (t->len < 3 || t->len > 9 || memcmp(t->s + t->len - 3, "OFF", 3) != 0) return false;
    memset(h, 0, sizeof *h);
    for (size_t i = 0; i + 3 < t->len; i++) {
        char ch = t->s[i];
        bool *flag = ch == 'C'   ? &h->c
                     : ch == 'N' ? &h->n
                     : ch == '4' ? &h->four
                     : ch == 'n' ? &h->dim
                                 : NULL;
        if (ch == 'S' && i + 4 < t->len && t->s[i + 1] == 'T' && !h->st) {
            h->st = true;
            i++;
            continue;
        }
        if (!flag || *flag) return false;
        *flag = true;
    }
    return true;
}

/* A colour of 3 or 4 numbers: all in [0, 1], or whole numbers up to 255 (of which one is
 * above 1), scaled to [0, 1]. */
static bool colour(const token *t, size_t k, float rgba[4]) {
    double v[4] = {0, 0, 0, 1};
    bool bytes = false, whole = true;
    for (size_t i = 0; i < k; i++) {
        if (!number(&t[i], &v[i]) || v[i] < 0 || v[i] > 255) return false;
        if (v[i] != floor(v[i])) whole = false;
        if (v[i] > 1) bytes = true;
    }
    if (bytes && !whole) return false;
    if (bytes && k == 3) v[3] = 255;
    for (size_t i = 0; i < 4; i++)
        rgba[i] = (float)(bytes ? v[i] / 255.0 : v[i]);
    return true;
}

void geomview_free(geomview_mesh *m) {
    if (!m) return;
    common_free(m->xyz);
    common_free(m->vertex_rgba);
    common_free(m->start);
    common_free(m->idx);
    common_free(m->face_rgba);
    common_free(m->face_has_rgba);
    memset(m, 0, sizeof *m);
}

static npsoff_status read_vertices(cursor *c, const header *h, geomview_mesh *m) {
    size_t base = 3 + (h->four ? 1 : 0), normals = h->n ? 3 : 0, tex = h->st ? 2 : 0;
    token t[MAX_TOKENS];
    char shown_buf[40];
    for (uint32_t v = 0; v < m->nvertices; v++) {
        const char *b, *e;
        if (!next_line(c, &b, &e))
            return fail(c, "the file ends after %u of its %u vertices (is it truncated?)", v, m->nvertices);
        size_t k = split(b, e, t, MAX_TOKENS);
        size_t want = base + normals + tex;
        size_t ncolour = h->c ? (k == want + 4 ? 4 : 3) : 0;
        if (k != want + ncolour || (h->c && k != want + 3 && k != want + 4)) {
            if (h->c)
                return fail(c, "vertex %u has %zu numbers; a %s vertex has %zu or %zu", v, k, m->keyword,
                            want + 3, want + 4);
            return fail(c, "vertex %u has %zu numbers; a %s vertex has %zu", v, k, m->keyword, want);
        }
        double p[4];
        for (size_t i = 0; i < base; i++)
            if (!number(&t[i], &p[i])) return fail(c, "'%s' is not a number", shown(&t[i], shown_buf));
        if (h->four) {
            if (p[3] == 0) return fail(c, "vertex %u has w = 0, a point at infinity", v);
            for (int i = 0; i < 3; i++)
                p[i] /= p[3];
            if (!isfinite(p[0]) || !isfinite(p[1]) || !isfinite(p[2]))
                return fail(c, "vertex %u overflows when divided by its w", v);
        }
        memcpy(&m->xyz[3 * (size_t)v], p, 3 * sizeof(double));
        for (size_t i = base; i < base + normals; i++) {
            double ignored;
            if (!number(&t[i], &ignored)) return fail(c, "'%s' is not a number", shown(&t[i], shown_buf));
        }
        if (h->c && !colour(&t[base + normals], ncolour, &m->vertex_rgba[4 * (size_t)v]))
            return fail(c, "vertex %u: a colour is 3 or 4 numbers in [0, 1], or whole numbers in [0, 255]",
                        v);
        for (size_t i = base + normals + ncolour; i < k; i++) {
            double ignored;
            if (!number(&t[i], &ignored)) return fail(c, "'%s' is not a number", shown(&t[i], shown_buf));
        }
    }
    return NPSOFF_OK;
}

/* One face line: k, k indices, then 0, 1, 3 or 4 colour numbers.  Tokens past MAX_TOKENS are
 * split again from the line, so a face of any size is read. */
static npsoff_status read_faces(cursor *c, geomview_mesh *m) {
    size_t cap = (size_t)m->nfaces * 3 < 1024 ? 1024 : (size_t)m->nfaces * 3, used = 0;
    m->idx = common_malloc(cap * sizeof *m->idx);
    if (!m->idx) return NPSOFF_ERR_NOMEM;
    token t[MAX_TOKENS];
    char shown_buf[40];
    for (uint32_t f = 0; f < m->nfaces; f++) {
        const char *b, *e;
        if (!next_line(c, &b, &e))
            return fail(c, "the file ends after %u of its %u faces (is it truncated?)", f, m->nfaces);
        size_t total = split(b, e, t, MAX_TOKENS);
        uint32_t k;
        if (!count_of(&t[0], &k) || k == 0)
            return fail(c, "face %u: '%s' is not a corner count (a whole number of at least 1)", f,
                        shown(&t[0], shown_buf));
        if (total < 1 + (size_t)k)
            return fail(c, "face %u has %zu indices; it says it has %u", f, total - 1, k);
        size_t ncolour = total - 1 - k;
        if (ncolour > 4 || ncolour == 2)
            return fail(c, "face %u: %zu numbers after its indices; a colour is 1 (a colormap index), 3 or 4",
                        f, ncolour);
        if (used + k > cap) {
            size_t bigger = cap * 2 > used + k ? cap * 2 : used + k;
            if (bigger > UINT32_MAX) return fail(c, "more than 2^32 - 1 face corners");
            uint32_t *grown = common_realloc(m->idx, bigger * sizeof *grown);
            if (!grown) return NPSOFF_ERR_NOMEM;
            m->idx = grown;
            cap = bigger;
        }
        m->start[f] = (uint32_t)used;
        /* The tokens again, from the line, past the first MAX_TOKENS. */
        const char *p = b;
        for (size_t i = 0; i < total; i++) {
            while (is_space(*p))
                p++;
            const char *s = p;
            while (p < e && !is_space(*p))
                p++;
            token tok = {s, (size_t)(p - s)};
            if (i == 0) continue;
            if (i <= k) {
                uint32_t ix;
                if (!count_of(&tok, &ix))
                    return fail(c, "face %u: '%s' is not a vertex index", f, shown(&tok, shown_buf));
                if (ix >= m->nvertices)
                    return fail(c, "face %u: index %u is not a vertex (the file has %u, numbered from 0)", f,
                                ix, m->nvertices);
                m->idx[used++] = ix;
            } else if (i - k - 1 < MAX_TOKENS) {
                t[i - k - 1] = tok;
            }
        }
        if (ncolour == 1) {
            double ignored;
            if (!number(&t[0], &ignored))
                return fail(c, "face %u: '%s' is not a number", f, shown(&t[0], shown_buf));
            m->colormap_faces++;
        } else if (ncolour >= 3) {
            if (!m->face_rgba) {
                m->face_rgba = common_calloc((size_t)m->nfaces, 4 * sizeof(float));
                m->face_has_rgba = common_calloc((size_t)m->nfaces, sizeof(bool));
                if (!m->face_rgba || !m->face_has_rgba) return NPSOFF_ERR_NOMEM;
            }
            if (!colour(t, ncolour, &m->face_rgba[4 * (size_t)f]))
                return fail(c, "face %u: a colour is 3 or 4 numbers in [0, 1], or whole numbers in [0, 255]",
                            f);
            m->face_has_rgba[f] = true;
        }
    }
    m->start[m->nfaces] = (uint32_t)used;
    return NPSOFF_OK;
}

static npsoff_status read_all(cursor *c, geomview_mesh *m) {
    const char *b, *e;
    if (c->n >= 3 && memcmp(c->d, "\xEF\xBB\xBF", 3) == 0) c->pos = 3;
    if (!next_line(c, &b, &e)) return fail(c, "the file is empty");
    token t[8];
    size_t k = split(b, e, t, 8);
    header h;
    char shown_buf[40];
    if (!parse_keyword(&t[0], &h))
        return fail(c, "'%s' is not a Geomview OFF header ([ST][C][N][4][n]OFF)", shown(&t[0], shown_buf));
    snprintf(m->keyword, sizeof m->keyword, "%.*s", (int)t[0].len, t[0].s);
    m->normals = h.n;
    m->texcoords = h.st;
    /* The numbers after the keyword: on its line, or on the lines after. */
    token nums[8];
    /* have: the numbers on the line, of which the first (at most 8) are in nums. */
    size_t kept = k < 8 ? k : 8, have = k - 1;
    for (size_t i = 1; i < kept; i++)
        nums[i - 1] = t[i];
    if (have > 0 && t[1].len == 6 && memcmp(t[1].s, "BINARY", 6) == 0)
        return fail(c,
                    "binary Geomview OFF is not read; write it as text (Geomview's 'OFF' without 'BINARY')");
    uint32_t dim = 3;
    if (h.dim) {
        if (have == 0) {
            if (!next_line(c, &b, &e)) return fail(c, "the file ends before its dimension");
            have = split(b, e, nums, 8);
        }
        if (!count_of(&nums[0], &dim)) return fail(c, "'%s' is not a dimension", shown(&nums[0], shown_buf));
        if (dim != 3)
            return fail(c, "a %u-dimensional %s cannot be imported: an NPSOFF object is 3-dimensional", dim,
                        m->keyword);
        size_t in_nums = have < 8 ? have : 8;
        memmove(nums, nums + 1, (in_nums - 1) * sizeof *nums);
        have--;
    }
    if (have == 0) {
        if (!next_line(c, &b, &e)) return fail(c, "the file ends before its vertex and face counts");
        have = split(b, e, nums, 8);
    }
    if (have < 2 || have > 3)
        return fail(c, "the counts line has %zu numbers; it is 'vertices faces edges'", have);
    uint32_t counts[3] = {0, 0, 0};
    for (size_t i = 0; i < have; i++)
        if (!count_of(&nums[i], &counts[i]))
            return fail(c, "'%s' is not a count (a whole number)", shown(&nums[i], shown_buf));
    m->nvertices = counts[0];
    m->nfaces = counts[1];
    /* Each vertex takes at least 6 bytes ("0 0 0\n") and each face 4 ("1 0\n"): larger counts
     * than the file can hold are refused before anything is allocated for them. */
    size_t left = c->n - c->pos;
    if ((uint64_t)m->nvertices * 6 + (uint64_t)m->nfaces * 4 > (uint64_t)left + 1)
        return fail(c, "the counts say %u vertices and %u faces, more than the %zu bytes after them can hold",
                    m->nvertices, m->nfaces, left);
    if (m->nfaces == 0) return fail(c, "the file has no faces: nothing to import");
    m->xyz = common_calloc(m->nvertices ? m->nvertices : 1, 3 * sizeof(double));
    m->start = common_calloc((size_t)m->nfaces + 1, sizeof(uint32_t));
    if (h.c) m->vertex_rgba = common_calloc(m->nvertices ? m->nvertices : 1, 4 * sizeof(float));
    if (!m->xyz || !m->start || (h.c && !m->vertex_rgba)) return NPSOFF_ERR_NOMEM;
    npsoff_status st = read_vertices(c, &h, m);
    if (st == NPSOFF_OK) st = read_faces(c, m);
    return st;
}

npsoff_status geomview_read(const void *data, size_t size, geomview_mesh *out, char *why, size_t why_size,
                            uint32_t *line) {
    memset(out, 0, sizeof *out);
    if (why_size) why[0] = '\0';
    cursor c = {data, size, 0, 0, 1, why, why_size};
    npsoff_status st = read_all(&c, out);
    if (line) *line = st == NPSOFF_ERR_INVALID ? c.line : 0;
    if (st == NPSOFF_ERR_NOMEM) snprintf(why, why_size, "out of memory");
    return st;
}

bool geomview_is(const void *data, size_t size) {
    char why[8];
    cursor c = {data, size, 0, 0, 1, why, sizeof why};
    const char *b, *e;
    if (size >= 3 && memcmp(data, "\xEF\xBB\xBF", 3) == 0) c.pos = 3;
    if (!next_line(&c, &b, &e)) return false;
    token t[1];
    header h;
    return split(b, e, t, 1) > 0 && parse_keyword(&t[0], &h);
}
