/* model.c - the import model (model.h): the merged vertex pool, faces checked as lint checks
 * them, and the writer of the NPSOFF text. */
#include "model.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "npsoff/npsoff.h"

void im_init(im_model *m) { memset(m, 0, sizeof *m); }

void im_release(im_model *m) {
    free(m->v);
    free(m->hash);
    free(m->corners);
    free(m->faces);
    free(m->lines);
    for (size_t i = 0; i < m->nmaterials; i++)
        free(m->materials[i].name);
    free(m->materials);
    for (size_t i = 0; i < m->nlights; i++)
        free(m->lights[i].name);
    free(m->lights);
    for (size_t i = 0; i < m->ntextures; i++) {
        free(m->textures[i].name);
        free(m->textures[i].file);
    }
    free(m->textures);
    for (size_t i = 0; i < m->nnotes; i++)
        free(m->notes[i]);
    free(m->notes);
    memset(m, 0, sizeof *m);
}

void im_release_geometry(im_model *m) {
    free(m->v);
    free(m->hash);
    free(m->corners);
    free(m->faces);
    free(m->lines);
    m->v = NULL;
    m->hash = NULL;
    m->corners = NULL;
    m->faces = NULL;
    m->lines = NULL;
    m->nv = m->capv = m->hcap = m->ncorners = m->capc = m->nfaces = m->capf = m->nlines = m->capl = 0;
}

/* Grows *p (of *cap elements of size each) to hold at least need. */
static bool grow(void **p, size_t *cap, size_t need, size_t size) {
    if (need <= *cap) return true;
    size_t n = *cap ? *cap : 64;
    while (n < need) {
        if (n > SIZE_MAX / 2 / size) return false;
        n *= 2;
    }
    void *q = realloc(*p, n * size);
    if (!q) return false;
    *p = q;
    *cap = n;
    return true;
}

static uint64_t hash3(const double p[3]) {
    uint64_t h = 1469598103934665603ull;
    for (int i = 0; i < 3; i++) {
        uint64_t bits;
        memcpy(&bits, &p[i], sizeof bits);
        h ^= bits;
        h *= 1099511628211ull;
        h ^= h >> 29;
    }
    return h;
}

static bool rehash(im_model *m, size_t cap) {
    uint32_t *h = malloc(cap * sizeof *h);
    if (!h) return false;
    for (size_t i = 0; i < cap; i++)
        h[i] = IM_NONE;
    for (size_t i = 0; i < m->nv; i++) {
        size_t s = (size_t)hash3(m->v[i]) & (cap - 1);
        while (h[s] != IM_NONE)
            s = (s + 1) & (cap - 1);
        h[s] = (uint32_t)i;
    }
    free(m->hash);
    m->hash = h;
    m->hcap = cap;
    return true;
}

uint32_t im_vertex(im_model *m, const double p_in[3]) {
    if (m->nomem) return IM_NONE;
    double p[3];
    for (int i = 0; i < 3; i++)
        p[i] = p_in[i] == 0 ? 0.0 : p_in[i]; /* -0 and 0 are one place */
    if ((m->nv + 1) * 2 > m->hcap && !rehash(m, m->hcap ? m->hcap * 2 : 1024)) {
        m->nomem = true;
        return IM_NONE;
    }
    size_t s = (size_t)hash3(p) & (m->hcap - 1);
    while (m->hash[s] != IM_NONE) {
        const double *q = m->v[m->hash[s]];
        if (q[0] == p[0] && q[1] == p[1] && q[2] == p[2]) return m->hash[s];
        s = (s + 1) & (m->hcap - 1);
    }
    if (m->nv >= UINT32_MAX - 1 || !grow((void **)&m->v, &m->capv, m->nv + 1, sizeof *m->v)) {
        m->nomem = true;
        return IM_NONE;
    }
    memcpy(m->v[m->nv], p, sizeof m->v[0]);
    m->hash[s] = (uint32_t)m->nv;
    return (uint32_t)m->nv++;
}

/* The checks of formats/npsoff.md section 12.1, a little stricter than lint's (so that what
 * passes here never warns there): s is the largest distance of a vertex from the first. */
static double size_of(const im_model *m, const uint32_t *idx, uint32_t k) {
    double s = 0;
    const double *a = m->v[idx[0]];
    for (uint32_t i = 1; i < k; i++) {
        const double *b = m->v[idx[i]];
        double d = sqrt((b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1]) +
                        (b[2] - a[2]) * (b[2] - a[2]));
        if (d > s) s = d;
    }
    return s;
}

static void newell(const im_model *m, const uint32_t *idx, uint32_t k, double n[3]) {
    n[0] = n[1] = n[2] = 0;
    for (uint32_t i = 0; i < k; i++) {
        const double *a = m->v[idx[i]], *b = m->v[idx[(i + 1) % k]];
        n[0] += (a[1] - b[1]) * (a[2] + b[2]);
        n[1] += (a[2] - b[2]) * (a[0] + b[0]);
        n[2] += (a[0] - b[0]) * (a[1] + b[1]);
    }
}

static bool degenerate(const im_model *m, const uint32_t *idx, uint32_t k) {
    for (uint32_t i = 0; i < k; i++)
        for (uint32_t j = i + 1; j < k; j++)
            if (idx[i] == idx[j]) return true;
    double s = size_of(m, idx, k);
    if (!(s > 0)) return true;
    for (uint32_t i = 0; i < k; i++) {
        const double *a = m->v[idx[i]], *b = m->v[idx[(i + 1) % k]];
        double d = sqrt((b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1]) +
                        (b[2] - a[2]) * (b[2] - a[2]));
        if (d < 1e-11 * s) return true;
    }
    double n[3];
    newell(m, idx, k, n);
    return sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) < 1e-11 * s * s;
}

static bool planar(const im_model *m, const uint32_t *idx, uint32_t k) {
    if (k == 3) return true;
    double n[3], c[3] = {0, 0, 0};
    newell(m, idx, k, n);
    double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (uint32_t i = 0; i < k; i++)
        for (int j = 0; j < 3; j++)
            c[j] += m->v[idx[i]][j] / k;
    double s = size_of(m, idx, k);
    for (uint32_t i = 0; i < k; i++) {
        const double *p = m->v[idx[i]];
        double d = ((p[0] - c[0]) * n[0] + (p[1] - c[1]) * n[1] + (p[2] - c[2]) * n[2]) / len;
        if (fabs(d) > 0.5e-6 * s) return false;
    }
    return true;
}

static void push_face(im_model *m, const uint32_t *idx, uint32_t k, uint32_t material) {
    if (m->ncorners + k > UINT32_MAX ||
        !grow((void **)&m->corners, &m->capc, m->ncorners + k, sizeof *m->corners) ||
        !grow((void **)&m->faces, &m->capf, m->nfaces + 1, sizeof *m->faces)) {
        m->nomem = true;
        return;
    }
    memcpy(m->corners + m->ncorners, idx, k * sizeof *idx);
    m->faces[m->nfaces++] = (im_face){(uint32_t)m->ncorners, k, material};
    m->ncorners += k;
    if (material != IM_NONE) m->materials[material].used = true;
}

void im_face_add(im_model *m, const uint32_t *idx, uint32_t k, uint32_t material) {
    if (m->nomem) return;
    for (uint32_t i = 0; i < k; i++)
        if (idx[i] == IM_NONE) return;
    if (k == 2) {
        im_line_add(m, idx[0], idx[1], material);
        return;
    }
    if (k < 2) {
        m->dropped_points++;
        return;
    }
    if (degenerate(m, idx, k)) {
        m->dropped_degenerate++;
        return;
    }
    if (planar(m, idx, k)) {
        push_face(m, idx, k, material);
        return;
    }
    m->split_nonplanar++;
    for (uint32_t i = 1; i + 1 < k; i++) {
        uint32_t t[3] = {idx[0], idx[i], idx[i + 1]};
        if (degenerate(m, t, 3))
            m->dropped_degenerate++;
        else
            push_face(m, t, 3, material);
    }
}

void im_line_add(im_model *m, uint32_t a, uint32_t b, uint32_t material) {
    if (m->nomem || a == IM_NONE || b == IM_NONE) return;
    if (a == b) {
        m->dropped_points++;
        return;
    }
    if (!grow((void **)&m->lines, &m->capl, m->nlines + 1, sizeof *m->lines)) {
        m->nomem = true;
        return;
    }
    m->lines[m->nlines++] = (im_line){a, b, material};
    if (material != IM_NONE) m->materials[material].used = true;
}

static const char *const keywords[] = {
#define KEYWORD(id, spelling, cls) spelling,
#include "../lang/keywords.def"
#undef KEYWORD
};

void im_sanitize_name(const char *name, const char *fallback, char *buf, size_t size) {
    size_t n = 0;
    for (const char *p = name ? name : ""; *p && n + 1 < size && n < 64; p++) {
        char ch = *p;
        bool ok = (ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') || ch == '_' ||
                  (n > 0 && ((ch >= '0' && ch <= '9') || ch == '.' || ch == '-'));
        if (!ok && n == 0 && ch >= '0' && ch <= '9') {
            buf[n++] = '_';
            if (n + 1 >= size) break;
            ok = true;
        }
        buf[n++] = ok ? ch : '_';
    }
    buf[n] = '\0';
    bool any = false;
    for (size_t i = 0; i < n; i++)
        if (buf[i] != '_') any = true;
    if (!any) snprintf(buf, size, "%s", fallback);
    for (size_t k = 0; k < sizeof keywords / sizeof keywords[0]; k++)
        if (strcmp(buf, keywords[k]) == 0) {
            size_t len = strlen(buf);
            if (len + 2 < size) {
                buf[len] = '_';
                buf[len + 1] = '\0';
            }
        }
}

/* A name not yet taken among `count` names of stride bytes from names (name, name_2...). */
static char *unique(const char *base, char **const *names, size_t count) {
    char buf[80];
    snprintf(buf, sizeof buf, "%s", base);
    for (unsigned k = 2;; k++) {
        bool taken = false;
        for (size_t i = 0; i < count && !taken; i++)
            taken = strcmp(*names[i], buf) == 0;
        if (!taken) break;
        snprintf(buf, sizeof buf, "%.64s_%u", base, k);
    }
    return strdup(buf);
}

uint32_t im_material_add(im_model *m, const char *name) {
    im_material *grown = realloc(m->materials, (m->nmaterials + 1) * sizeof *grown);
    if (!grown) {
        m->nomem = true;
        return IM_NONE;
    }
    m->materials = grown;
    char base[80];
    im_sanitize_name(name, "material", base, sizeof base);
    char **names[m->nmaterials + 1];
    for (size_t i = 0; i < m->nmaterials; i++)
        names[i] = &m->materials[i].name;
    im_material *mat = &m->materials[m->nmaterials];
    memset(mat, 0, sizeof *mat);
    mat->name = unique(base, names, m->nmaterials);
    if (!mat->name) {
        m->nomem = true;
        return IM_NONE;
    }
    for (int i = 0; i < 3; i++) {
        mat->ambient[i] = 0.2;
        mat->diffuse[i] = 0.8;
    }
    mat->alpha = 1;
    mat->texture = IM_NONE;
    return (uint32_t)m->nmaterials++;
}

uint32_t im_light_add(im_model *m, const char *name) {
    im_light *grown = realloc(m->lights, (m->nlights + 1) * sizeof *grown);
    if (!grown) {
        m->nomem = true;
        return IM_NONE;
    }
    m->lights = grown;
    char base[80];
    im_sanitize_name(name, "light", base, sizeof base);
    char **names[m->nlights + 1];
    for (size_t i = 0; i < m->nlights; i++)
        names[i] = &m->lights[i].name;
    im_light *l = &m->lights[m->nlights];
    memset(l, 0, sizeof *l);
    l->name = unique(base, names, m->nlights);
    if (!l->name) {
        m->nomem = true;
        return IM_NONE;
    }
    l->color[0] = l->color[1] = l->color[2] = 1;
    l->position[2] = 1;
    l->spot_direction[2] = -1;
    l->spot_cutoff = 3.14159265358979323846;
    return (uint32_t)m->nlights++;
}

uint32_t im_texture_add(im_model *m, const char *name, const char *file) {
    for (size_t i = 0; i < m->ntextures; i++)
        if (strcmp(m->textures[i].file, file) == 0) return (uint32_t)i;
    im_texture *grown = realloc(m->textures, (m->ntextures + 1) * sizeof *grown);
    if (!grown) {
        m->nomem = true;
        return IM_NONE;
    }
    m->textures = grown;
    char base[80];
    im_sanitize_name(name, "texture", base, sizeof base);
    char **names[m->ntextures + 1];
    for (size_t i = 0; i < m->ntextures; i++)
        names[i] = &m->textures[i].name;
    im_texture *t = &m->textures[m->ntextures];
    t->name = unique(base, names, m->ntextures);
    t->file = strdup(file);
    if (!t->name || !t->file) {
        free(t->name);
        free(t->file);
        m->nomem = true;
        return IM_NONE;
    }
    return (uint32_t)m->ntextures++;
}

void im_note(im_model *m, const char *fmt, ...) {
    char buf[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    for (size_t i = 0; i < m->nnotes; i++)
        if (strcmp(m->notes[i], buf) == 0) return; /* each note once */
    char **grown = realloc(m->notes, (m->nnotes + 1) * sizeof *grown);
    char *copy = strdup(buf);
    if (!grown || !copy) {
        if (grown) m->notes = grown;
        free(copy);
        m->nomem = true;
        return;
    }
    m->notes = grown;
    m->notes[m->nnotes++] = copy;
}

/* ---- the writer ---- */

/* The text goes out through a buffer of its own: numbers and indices are the whole of a large
 * file, and stdio's printf for each costs more than the rest of the import. */
typedef struct sbuf {
    FILE *out;
    char buf[1 << 16];
    size_t n;
    bool failed;
} sbuf;

static void flush(sbuf *b) {
    if (b->n && !b->failed && fwrite(b->buf, 1, b->n, b->out) != b->n) b->failed = true;
    b->n = 0;
}

static void put(sbuf *b, const char *s, size_t len) {
    if (len > sizeof b->buf - b->n) {
        flush(b);
        if (len > sizeof b->buf) {
            if (!b->failed && fwrite(s, 1, len, b->out) != len) b->failed = true;
            return;
        }
    }
    memcpy(b->buf + b->n, s, len);
    b->n += len;
}

static void puts_(sbuf *b, const char *s) { put(b, s, strlen(s)); }

static void printf_(sbuf *b, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static void printf_(sbuf *b, const char *fmt, ...) {
    char buf[1200];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    if (n > 0) put(b, buf, (size_t)n < sizeof buf ? (size_t)n : sizeof buf - 1);
}

/* An unsigned number after a space. */
static void uint_(sbuf *b, uint32_t v) {
    char buf[12];
    size_t i = sizeof buf;
    do {
        buf[--i] = (char)('0' + v % 10);
        v /= 10;
    } while (v);
    buf[--i] = ' ';
    put(b, buf + i, sizeof buf - i);
}

static void num(sbuf *b, double v) {
    char buf[33];
    buf[0] = ' ';
    size_t n = npsoff_format_number(v == 0 ? 0.0 : v, buf + 1);
    put(b, buf, n + 1);
}

static void vec(sbuf *b, const char *field, const double *v, int k) {
    printf_(b, "    %s", field);
    for (int i = 0; i < k; i++)
        num(b, v[i]);
    puts_(b, "\n");
}

static bool differs(const double *a, const double *b, int k) {
    for (int i = 0; i < k; i++)
        if (a[i] != b[i]) return true;
    return false;
}

static void write_material(sbuf *b, const im_material *mat) {
    static const double zero[3] = {0, 0, 0}, amb[3] = {0.2, 0.2, 0.2}, dif[3] = {0.8, 0.8, 0.8};
    printf_(b, "defmaterial %s\n", mat->name);
    if (differs(mat->emission, zero, 3)) vec(b, "emission", mat->emission, 3);
    if (differs(mat->ambient, amb, 3)) vec(b, "ambient", mat->ambient, 3);
    if (differs(mat->diffuse, dif, 3)) vec(b, "diffuse", mat->diffuse, 3);
    if (differs(mat->specular, zero, 3)) vec(b, "specular", mat->specular, 3);
    if (mat->shininess != 0) vec(b, "shininess", &mat->shininess, 1);
    if (mat->alpha != 1) vec(b, "alpha", &mat->alpha, 1);
    puts_(b, "defend\n\n");
}

static void write_light(sbuf *b, const im_light *l) {
    static const double one[3] = {1, 1, 1}, zero[3] = {0, 0, 0}, pos[4] = {0, 0, 1, 0}, dir[3] = {0, 0, -1};
    printf_(b, "deflight %s\n", l->name);
    if (differs(l->color, one, 3)) vec(b, "color", l->color, 3);
    if (differs(l->ambient, zero, 3)) vec(b, "ambient", l->ambient, 3);
    if (differs(l->position, pos, 4)) vec(b, "position", l->position, 4);
    if (differs(l->spot_direction, dir, 3)) vec(b, "spot_direction", l->spot_direction, 3);
    if (l->spot_exponent != 0) vec(b, "spot_exponent", &l->spot_exponent, 1);
    if (l->spot_cutoff != 3.14159265358979323846) vec(b, "spot_cutoff", &l->spot_cutoff, 1);
    puts_(b, "defend\n\n");
}

static void write_physics(sbuf *b, const im_physics *p) {
    static const double zero[3] = {0, 0, 0};
    puts_(b, "/* The physics of the source's KHR_physics_rigid_bodies motion. */\ndefphysics\n");
    if (differs(p->location, zero, 3)) vec(b, "location", p->location, 3);
    if (differs(p->orientation, zero, 3)) vec(b, "orientation", p->orientation, 3);
    if (differs(p->linear, zero, 3)) vec(b, "linear", p->linear, 3);
    if (differs(p->angular, zero, 3)) vec(b, "angular", p->angular, 3);
    if (p->has_mass) vec(b, "mass_amount", &p->mass, 1);
    if (p->has_center) vec(b, "mass_center", p->center, 3);
    if (p->has_inertia) vec(b, "inertia", p->inertia, 6);
    if (p->has_elasticity) vec(b, "elasticity", &p->elasticity, 1);
    puts_(b, "defend\n\n");
}

/* A comment's text cannot hold the comment's end. */
static void comment_safe(char *dst, size_t size, const char *src) {
    size_t n = 0;
    for (const char *p = src; *p && n + 1 < size; p++) {
        char ch = (p[0] == '*' && p[1] == '/') || (p[0] == '/' && p[1] == '*') || (unsigned char)*p < 0x20
                      ? '_'
                      : *p;
        dst[n++] = ch;
    }
    dst[n] = '\0';
}

/* The material state before geometry: setmaterial, and settexture when its texture changes. */
static void set_state(sbuf *b, const im_model *m, uint32_t material, uint32_t *cur_mat, uint32_t *cur_tex) {
    if (material == *cur_mat || material == IM_NONE) return;
    const im_material *mat = &m->materials[material];
    if (mat->texture != IM_NONE && mat->texture != *cur_tex) {
        printf_(b, "settexture %s\n", m->textures[mat->texture].name);
        *cur_tex = mat->texture;
    }
    printf_(b, "setmaterial %s\n", mat->name);
    *cur_mat = material;
}

npsoff_status im_write(const im_model *m, const char *object_name, const char *source_name,
                       const char *format, FILE *out, char *why, size_t why_size) {
    if (m->nfaces == 0 && m->nlines == 0) {
        snprintf(why, why_size, "the scene has no polygons or lines to import");
        return NPSOFF_ERR_INVALID;
    }
    sbuf *b = malloc(sizeof *b);
    if (!b) return NPSOFF_ERR_NOMEM;
    b->out = out;
    b->n = 0;
    b->failed = false;
    char src[512], fmt[128];
    comment_safe(src, sizeof src, source_name);
    comment_safe(fmt, sizeof fmt, format);
    printf_(b, "/* %s - imported by offc %s from '%s' (%s).\n", object_name, NPSOFF_VERSION_STRING, src, fmt);
    printf_(b, " * %zu vertices, %zu polygons, %zu line segments", m->nv, m->nfaces, m->nlines);
    for (size_t i = 0; i < m->nnotes; i++)
        printf_(b, "%s\n * note: %s", i == 0 ? "." : "", m->notes[i]);
    puts_(b, m->nnotes ? " */\n\n" : ". */\n\n");
    puts_(b, "defunits\n    dimension meters\n    force newtons\n    mass kilograms\n    angle radians\n"
             "    time seconds\ndefend\n\n");
    if (m->physics.present) write_physics(b, &m->physics);
    for (size_t i = 0; i < m->nmaterials; i++)
        if (m->materials[i].used) write_material(b, &m->materials[i]);
    for (size_t i = 0; i < m->nlights; i++)
        write_light(b, &m->lights[i]);
    bool tex_used = false;
    for (size_t t = 0; t < m->ntextures; t++) {
        for (size_t i = 0; i < m->nmaterials; i++)
            if (m->materials[i].used && m->materials[i].texture == t) {
                printf_(b, "deftexture %s \"%s\"\n", m->textures[t].name, m->textures[t].file);
                tex_used = true;
                break;
            }
    }
    if (tex_used) puts_(b, "\n");

    /* One polygon set either way: one defpmesh when every face has one material, else
     * defpoly statements (which together form one set), so that a closed surface of several
     * materials is still a closed solid. */
    uint32_t cur_mat = IM_NONE, cur_tex = IM_NONE;
    bool one_material = true;
    for (size_t f = 1; f < m->nfaces; f++)
        if (m->faces[f].material != m->faces[0].material) one_material = false;
    if (m->nfaces > 0 && one_material) {
        set_state(b, m, m->faces[0].material, &cur_mat, &cur_tex);
        /* The vertices the faces use, in first-use order. */
        uint32_t *local = malloc((m->nv ? m->nv : 1) * sizeof *local);
        uint32_t *order = malloc((m->nv ? m->nv : 1) * sizeof *order);
        if (!local || !order) {
            free(local);
            free(order);
            free(b);
            return NPSOFF_ERR_NOMEM;
        }
        for (size_t i = 0; i < m->nv; i++)
            local[i] = IM_NONE;
        uint32_t used = 0;
        for (size_t c = 0; c < m->ncorners; c++)
            if (local[m->corners[c]] == IM_NONE) {
                order[used] = m->corners[c];
                local[m->corners[c]] = used++;
            }
        printf_(b, "defpmesh %s\n    vertices %u\n", object_name, used);
        for (uint32_t i = 0; i < used; i++) {
            puts_(b, "       ");
            for (int j = 0; j < 3; j++)
                num(b, m->v[order[i]][j]);
            puts_(b, "\n");
        }
        printf_(b, "    faces %zu\n", m->nfaces);
        for (size_t f = 0; f < m->nfaces; f++) {
            put(b, "       ", 7);
            uint_(b, m->faces[f].count);
            for (uint32_t k = 0; k < m->faces[f].count; k++)
                uint_(b, local[m->corners[m->faces[f].first + k]]);
            put(b, "\n", 1);
        }
        puts_(b, "defend\n");
        free(local);
        free(order);
    } else {
        for (size_t f = 0; f < m->nfaces; f++) {
            const im_face *face = &m->faces[f];
            set_state(b, m, face->material, &cur_mat, &cur_tex);
            double n[3];
            newell(m, m->corners + face->first, face->count, n);
            double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            puts_(b, "defpoly");
            for (int j = 0; j < 3; j++)
                num(b, n[j] / len);
            printf_(b, "  %u ", face->count);
            for (uint32_t k = 0; k < face->count; k++) {
                const double *p = m->v[m->corners[face->first + k]];
                puts_(b, " ");
                for (int j = 0; j < 3; j++)
                    num(b, p[j]);
            }
            puts_(b, "\n");
        }
    }
    for (size_t l = 0; l < m->nlines; l++) {
        set_state(b, m, m->lines[l].material, &cur_mat, &cur_tex);
        const double *p = m->v[m->lines[l].a], *q = m->v[m->lines[l].b];
        puts_(b, "defline 2 ");
        for (int j = 0; j < 3; j++)
            num(b, p[j]);
        puts_(b, " ");
        for (int j = 0; j < 3; j++)
            num(b, q[j]);
        puts_(b, "\n");
    }
    /* Lights are switched on after the geometry: each light keeps its definition used, and no
     * polygon is lit by one light rather than another (NPSOFF keeps one light per polygon). */
    for (size_t i = 0; i < m->nlights; i++)
        printf_(b, "setlight %s\n", m->lights[i].name);
    flush(b);
    bool failed = b->failed;
    free(b);
    if (failed) {
        snprintf(why, why_size, "cannot write the text: %s", strerror(errno));
        return NPSOFF_ERR_IO;
    }
    return NPSOFF_OK;
}
