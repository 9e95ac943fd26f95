/* trace.c - a run's output as offc sim prints it (trace.h): shortest numbers, the decimal
 * clock, unique labels, and the CSV and JSON writers, shared by offc sim and the Mover Tool so
 * that a drive exported from the tool and the same drive replayed by offc sim are one text. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../common/alloc.h"
#include "npsoff/trace.h"
#include "rt_internal.h"

static const double DEG_PER_RAD = 57.295779513082320876798154814105;

/* ---- numbers ---- */

size_t npsoff_trace_number(double v, char buf[NPSOFF_NUMBER_CHARS]) {
    if (v != v || v - v != 0) { /* NaN or an infinity */
        memcpy(buf, "null", 5);
        return 4;
    }
    return npsoff_format_number_g(v, buf);
}

/* ---- time ---- */

void npsoff_clock_init(npsoff_clock *c, double dt) {
    c->dt = dt;
    c->digits = 0;
    c->decimals = -1;
    /* The digits npsoff_trace_number writes, in the form d.ddde±X, so they can be counted. */
    char buf[40];
    for (int digits = 15; digits <= 17; digits++) {
        snprintf(buf, sizeof buf, "%.*e", digits - 1, dt);
        if (strtod(buf, NULL) == dt) break;
    }
    char *e = strchr(buf, 'e');
    if (!(dt > 0) || !e) return;
    long exponent = strtol(e + 1, NULL, 10);
    char mantissa[24];
    size_t n = 0;
    for (const char *p = buf; p < e && n + 1 < sizeof mantissa; p++)
        if (*p >= '0' && *p <= '9') mantissa[n++] = *p;
    while (n > 1 && mantissa[n - 1] == '0')
        n--;
    uint64_t digits = 0;
    for (size_t i = 0; i < n; i++)
        digits = digits * 10 + (uint64_t)(mantissa[i] - '0');
    long scale = exponent - (long)(n - 1); /* dt = digits x 10^scale */
    for (; scale > 0; scale--) {
        if (digits > UINT64_MAX / 10) return;
        digits *= 10;
    }
    if (scale < -19) return;
    c->digits = digits;
    c->decimals = (int)-scale;
}

size_t npsoff_clock_format(const npsoff_clock *c, uint64_t k, char buf[NPSOFF_TIME_CHARS]) {
    if (c->decimals < 0 || (c->digits && k > UINT64_MAX / c->digits))
        return npsoff_trace_number((double)k * c->dt, buf);
    uint64_t t = k * c->digits, p10 = 1;
    for (int i = 0; i < c->decimals; i++)
        p10 *= 10;
    int n = snprintf(buf, NPSOFF_TIME_CHARS, "%llu", (unsigned long long)(t / p10));
    uint64_t frac = t % p10;
    if (frac) {
        n += snprintf(buf + n, NPSOFF_TIME_CHARS - (size_t)n, ".%0*llu", c->decimals,
                      (unsigned long long)frac);
        while (buf[n - 1] == '0')
            buf[--n] = '\0';
    }
    return (size_t)n;
}

bool npsoff_clock_whole(double t, double dt) {
    double ratio = t / dt, nearest = round(ratio);
    return fabs(ratio - nearest) <= 1e-9 * fmax(nearest, 1);
}

uint64_t npsoff_clock_step_at(const npsoff_clock *c, double t) {
    double ratio = t / c->dt;
    double k = npsoff_clock_whole(t, c->dt) ? round(ratio) : ceil(ratio);
    if (!(k >= 0)) return 0;
    return k >= 18446744073709549568.0 ? UINT64_MAX : (uint64_t)k;
}

/* ---- names ---- */

typedef struct label_entry {
    char *label; /* NULL: an empty slot */
    uint64_t hash;
    unsigned next; /* for a label used as a name: the number its next "#N" tries first */
} label_entry;

struct npsoff_labels {
    label_entry *slots;
    size_t cap, count;
};

npsoff_labels *npsoff_labels_new(void) { return common_calloc(1, sizeof(npsoff_labels)); }

void npsoff_labels_free(npsoff_labels *t) {
    if (!t) return;
    for (size_t i = 0; i < t->cap; i++)
        common_free(t->slots[i].label);
    common_free(t->slots);
    common_free(t);
}

/* FNV-1a, 64 bits: a collision costs one more probe, never a wrong label. */
static uint64_t hash_of(const char *s) {
    uint64_t h = 14695981039346656037ull;
    for (; *s; s++)
        h = (h ^ (unsigned char)*s) * 1099511628211ull;
    return h;
}

static label_entry *slot_of(const npsoff_labels *t, const char *s, uint64_t h) {
    size_t mask = t->cap - 1;
    for (size_t i = (size_t)h & mask;; i = (i + 1) & mask) {
        label_entry *e = &t->slots[i];
        if (!e->label || (e->hash == h && strcmp(e->label, s) == 0)) return e;
    }
}

/* Room for one more entry at a load of at most a half. */
static bool labels_reserve(npsoff_labels *t) {
    if ((t->count + 1) * 2 <= t->cap) return true;
    size_t cap = t->cap ? t->cap * 2 : 64;
    if (cap < t->cap) return false;
    label_entry *slots = common_calloc(cap, sizeof *slots);
    if (!slots) return false;
    npsoff_labels old = *t;
    t->slots = slots;
    t->cap = cap;
    for (size_t i = 0; i < old.cap; i++)
        if (old.slots[i].label) *slot_of(t, old.slots[i].label, old.slots[i].hash) = old.slots[i];
    common_free(old.slots);
    return true;
}

static label_entry *labels_insert(npsoff_labels *t, char *s, uint64_t h) {
    label_entry *e = slot_of(t, s, h);
    e->label = s;
    e->hash = h;
    e->next = 2;
    t->count++;
    return e;
}

const char *npsoff_labels_take(npsoff_labels *t, const char *name) {
    if (!t || !name || !labels_reserve(t)) return NULL;
    uint64_t h = hash_of(name);
    label_entry *e = slot_of(t, name, h);
    if (!e->label) {
        size_t n = strlen(name) + 1;
        char *copy = common_malloc(n);
        if (!copy) return NULL;
        memcpy(copy, name, n);
        return labels_insert(t, copy, h)->label;
    }
    /* Taken: "name#N" from the number this name tried last.  A number is skipped only when an
     * object is literally named "name#N", so the search is short. */
    size_t size = strlen(name) + 16;
    char *label = common_malloc(size);
    if (!label) return NULL;
    for (unsigned k = e->next; k != 0; k++) {
        snprintf(label, size, "%s#%u", name, k);
        uint64_t hk = hash_of(label);
        if (slot_of(t, label, hk)->label) continue;
        e->next = k + 1; /* e is still valid: labels_reserve made room, and nothing moved since */
        return labels_insert(t, label, hk)->label;
    }
    common_free(label);
    return NULL;
}

const char *npsoff_labels_take_object(npsoff_labels *t, const npsoff_env *env, npsoff_object_id id,
                                      const char *path) {
    const char *name = npsoff_object_name(env, id);
    if (name && name[0]) return npsoff_labels_take(t, name);
    const npsoff_ir *ir = npsoff_object_ir(env, id);
    const char *p = ir && ir->path && ir->path[0] ? ir->path : path ? path : "";
    const char *base = strrchr(p, '/');
    base = base ? base + 1 : p;
    size_t n = strlen(base);
    if (n > 5 && strcmp(base + n - 5, ".offb") == 0)
        n -= 5;
    else if (n > 4 && strcmp(base + n - 4, ".off") == 0)
        n -= 4;
    char *stem = common_malloc(n + 1);
    if (!stem) return NULL;
    memcpy(stem, base, n);
    stem[n] = '\0';
    const char *label = npsoff_labels_take(t, stem);
    common_free(stem);
    return label;
}

/* ---- small writers ---- */

void npsoff_sink_puts(npsoff_sink sink, const char *s) { sink.write(sink.user, s, strlen(s)); }

static void put(npsoff_sink sink, const char *s, size_t n) { sink.write(sink.user, s, n); }

void npsoff_sink_number(npsoff_sink sink, double v) {
    char buf[NPSOFF_NUMBER_CHARS];
    size_t n = npsoff_trace_number(v + 0.0, buf);
    put(sink, buf, n);
}

void npsoff_sink_time(npsoff_sink sink, const npsoff_clock *clock, uint64_t step) {
    char buf[NPSOFF_TIME_CHARS];
    size_t n = npsoff_clock_format(clock, step, buf);
    put(sink, buf, n);
}

/* The length of the UTF-8 sequence at p, or 0 when it is not a valid one. */
static size_t utf8_length(const unsigned char *p) {
    if (p[0] < 0x80) return 1;
    size_t n;
    uint32_t cp;
    if ((p[0] & 0xE0) == 0xC0)
        n = 2, cp = p[0] & 0x1Fu;
    else if ((p[0] & 0xF0) == 0xE0)
        n = 3, cp = p[0] & 0x0Fu;
    else if ((p[0] & 0xF8) == 0xF0)
        n = 4, cp = p[0] & 0x07u;
    else
        return 0;
    for (size_t i = 1; i < n; i++) {
        if ((p[i] & 0xC0) != 0x80) return 0;
        cp = (cp << 6) | (p[i] & 0x3Fu);
    }
    static const uint32_t least[5] = {0, 0, 0x80, 0x800, 0x10000};
    if (cp < least[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
    return n;
}

/* As the offc command line writes a JSON string: invalid UTF-8 as U+FFFD, control characters
 * escaped. */
void npsoff_sink_string(npsoff_sink sink, const char *s) {
    put(sink, "\"", 1);
    const unsigned char *p = (const unsigned char *)s;
    while (*p) {
        size_t n = utf8_length(p);
        if (n == 0) {
            put(sink, "\\uFFFD", 6);
            p++;
        } else if (n > 1) {
            put(sink, (const char *)p, n);
            p += n;
        } else {
            unsigned char c = *p++;
            char esc[8];
            if (c == '"')
                put(sink, "\\\"", 2);
            else if (c == '\\')
                put(sink, "\\\\", 2);
            else if (c == '\n')
                put(sink, "\\n", 2);
            else if (c == '\t')
                put(sink, "\\t", 2);
            else if (c < 0x20)
                put(sink, esc, (size_t)snprintf(esc, sizeof esc, "\\u%04X", c));
            else
                put(sink, (const char *)&c, 1);
        }
    }
    put(sink, "\"", 1);
}

/* ---- samples ---- */

npsoff_status npsoff_sample_take(const npsoff_env *env, npsoff_object_id id, npsoff_sample *s) {
    npsoff_status st = npsoff_object_get(env, id, NPSOFF_POSITION, s->position);
    if (st == NPSOFF_OK) st = npsoff_object_get(env, id, NPSOFF_ORIENTATION, s->orientation_deg);
    if (st == NPSOFF_OK) st = npsoff_object_get(env, id, NPSOFF_WORLD_LINEAR_VELOCITY, s->velocity);
    if (st == NPSOFF_OK) st = npsoff_object_get(env, id, NPSOFF_ANGULAR_VELOCITY, s->angular);
    for (int k = 0; k < 3; k++)
        s->orientation_deg[k] *= DEG_PER_RAD;
    return st;
}

void npsoff_trace_init(npsoff_trace *t, npsoff_trace_format format, double dt, npsoff_sink sink) {
    memset(t, 0, sizeof *t);
    t->format = format;
    t->sink = sink;
    npsoff_clock_init(&t->clock, dt);
    t->first = true;
}

static const char csv_header[] = "t,object,x,y,z,roll_deg,yaw_deg,pitch_deg,vx_world,vy_world,vz_world,"
                                 "wx_object,wy_object,wz_object\n";

static void vec(npsoff_sink sink, const double v[3]) {
    put(sink, "[", 1);
    for (int k = 0; k < 3; k++) {
        if (k) put(sink, ",", 1);
        npsoff_sink_number(sink, v[k]);
    }
    put(sink, "]", 1);
}

void npsoff_trace_write_settings(npsoff_trace *t, const npsoff_trace_settings *a) {
    npsoff_sink k = t->sink;
    npsoff_sink_puts(k, "{\"integrator\":");
    npsoff_sink_string(k, npsoff_integrator_name(a->integrator));
    npsoff_sink_puts(k, ",\"dt\":");
    npsoff_sink_number(k, a->dt);
    npsoff_sink_puts(k, ",\"duration\":");
    npsoff_sink_number(k, a->duration);
    char buf[64];
    snprintf(buf, sizeof buf, ",\"steps\":%llu,\"every\":%lu", (unsigned long long)a->steps, a->every);
    npsoff_sink_puts(k, buf);
    npsoff_sink_puts(k, ",\"gravity\":");
    if (a->has_gravity)
        npsoff_sink_number(k, a->gravity);
    else
        npsoff_sink_puts(k, "null");
}

void npsoff_trace_write_world(npsoff_sink k, const npsoff_env *env, const npsoff_trace_object *objects,
                              size_t nobjects) {
    npsoff_sink_puts(k, ",\n\"units\":{\"t\":\"s\",\"position\":\"m\",\"orientation_deg\":\"deg\",\"velocity_"
                        "world\":\"m/s\",\"angular_velocity_object\":\"rad/s\"}");
    npsoff_sink_puts(k, ",\n\"objects\":[");
    for (size_t i = 0; i < nobjects; i++) {
        const npsoff_trace_object *obj = &objects[i];
        double mass = 0;
        npsoff_object_mass(env, obj->id, &mass);
        npsoff_sink_puts(k, i ? ",{\"name\":" : "{\"name\":");
        npsoff_sink_string(k, obj->label);
        npsoff_sink_puts(k, ",\"source\":");
        npsoff_sink_string(k, obj->source);
        npsoff_sink_puts(k, ",\"mass\":");
        npsoff_sink_number(k, mass);
        npsoff_sink_puts(k, ",\"forces\":[");
        bool first = true;
        for (npsoff_force_id f = npsoff_object_next_force(env, obj->id, NPSOFF_NULL_FORCE);
             !npsoff_force_is_null(f); f = npsoff_object_next_force(env, obj->id, f)) {
            const char *name = npsoff_force_name(env, f);
            if (!first) put(k, ",", 1);
            npsoff_sink_string(k, name ? name : "");
            first = false;
        }
        npsoff_sink_puts(k, "]}");
    }
    npsoff_sink_puts(k, "],\n\"global_forces\":[");
    static const char *const gtypes[] = {"gravity", "constant", "drag"};
    bool first = true;
    for (npsoff_global_id g = npsoff_env_next_global(env, NPSOFF_NULL_GLOBAL); !npsoff_global_is_null(g);
         g = npsoff_env_next_global(env, g)) {
        npsoff_global_def def;
        if (npsoff_global_get_def(env, g, &def) != NPSOFF_OK) continue;
        npsoff_sink_puts(k, first ? "{\"name\":" : ",{\"name\":");
        npsoff_sink_string(k, def.name ? def.name : "");
        npsoff_sink_puts(k, ",\"type\":");
        npsoff_sink_string(k, (unsigned)def.type < 3 ? gtypes[def.type] : "unknown");
        if (def.type == NPSOFF_GRAVITY) {
            npsoff_sink_puts(k, ",\"acceleration\":");
            npsoff_sink_number(k, def.acceleration);
        } else if (def.type == NPSOFF_CONSTANT) {
            npsoff_sink_puts(k, ",\"magnitude\":");
            npsoff_sink_number(k, def.magnitude);
        } else {
            npsoff_sink_puts(k, ",\"linear_drag\":");
            npsoff_sink_number(k, def.linear_drag);
            npsoff_sink_puts(k, ",\"quadratic_drag\":");
            npsoff_sink_number(k, def.quadratic_drag);
        }
        if (def.type != NPSOFF_DRAG) {
            npsoff_sink_puts(k, ",\"direction\":");
            vec(k, def.direction);
        }
        npsoff_sink_puts(k, def.asleep ? ",\"asleep\":true}" : ",\"asleep\":false}");
        first = false;
    }
    put(k, "]", 1);
}

void npsoff_trace_begin(npsoff_trace *t, const npsoff_trace_settings *settings, const npsoff_env *env,
                        const npsoff_trace_object *objects, size_t nobjects) {
    if (t->format == NPSOFF_TRACE_CSV) {
        put(t->sink, csv_header, sizeof csv_header - 1);
        return;
    }
    npsoff_trace_write_settings(t, settings);
    npsoff_trace_write_world(t->sink, env, objects, nobjects);
}

void npsoff_trace_samples_open(npsoff_trace *t) {
    if (t->format == NPSOFF_TRACE_JSON) npsoff_sink_puts(t->sink, ",\n\"samples\":[");
}

/* A CSV field, quoted (RFC 4180) only when it must be. */
static void csv_field(npsoff_sink k, const char *s) {
    if (!strpbrk(s, ",\"\r\n")) {
        npsoff_sink_puts(k, s);
        return;
    }
    put(k, "\"", 1);
    for (; *s; s++) {
        if (*s == '"') put(k, "\"", 1);
        put(k, s, 1);
    }
    put(k, "\"", 1);
}

void npsoff_trace_row(npsoff_trace *t, uint64_t step, const char *label, const npsoff_sample *s) {
    npsoff_sink k = t->sink;
    const double *vs[4] = {s->position, s->orientation_deg, s->velocity, s->angular};
    if (t->format == NPSOFF_TRACE_CSV) {
        npsoff_sink_time(k, &t->clock, step);
        put(k, ",", 1);
        csv_field(k, label);
        for (int v = 0; v < 4; v++)
            for (int c = 0; c < 3; c++) {
                put(k, ",", 1);
                npsoff_sink_number(k, vs[v][c]);
            }
        put(k, "\n", 1);
        return;
    }
    static const char *const keys[4] = {
        ",\"position\":", ",\"orientation_deg\":", ",\"velocity_world\":", ",\"angular_velocity_object\":"};
    npsoff_sink_puts(k, t->first ? "\n{\"t\":" : ",\n{\"t\":");
    t->first = false;
    npsoff_sink_time(k, &t->clock, step);
    npsoff_sink_puts(k, ",\"object\":");
    npsoff_sink_string(k, label);
    for (int v = 0; v < 4; v++) {
        npsoff_sink_puts(k, keys[v]);
        vec(k, vs[v]);
    }
    put(k, "}", 1);
}

void npsoff_trace_samples_close(npsoff_trace *t, const npsoff_trace_frozen *frozen, size_t nfrozen) {
    if (t->format != NPSOFF_TRACE_JSON) return;
    npsoff_sink k = t->sink;
    npsoff_sink_puts(k, "],\n\"frozen\":[");
    for (size_t i = 0; i < nfrozen; i++) {
        npsoff_sink_puts(k, i ? ",{\"object\":" : "{\"object\":");
        npsoff_sink_string(k, frozen[i].label);
        npsoff_sink_puts(k, ",\"t\":");
        npsoff_sink_time(k, &t->clock, frozen[i].step);
        put(k, "}", 1);
    }
    put(k, "]", 1);
}

void npsoff_trace_end(npsoff_trace *t) {
    if (t->format == NPSOFF_TRACE_JSON) npsoff_sink_puts(t->sink, "}\n");
}
