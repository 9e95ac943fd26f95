/* script.c - drive scripts as text (docs/drive-script.md): the reader, which reports every
 * malformed line with its number and what was expected, the writer, whose numbers read back
 * bit for bit, and the builders a recording program appends with.  The player is
 * script_play.c. */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../common/alloc.h"
#include "npsoff/script.h"
#include "rt_internal.h"

/* ---- the words ---- */

static const char *const kind_names[NPSOFF_EVENT_KIND_COUNT] = {
    "control", "explode", "force", "mass", "inertia", "elasticity", "mapping",
    "set",     "suspend", "wake",  "grab", "drag",    "release"};
static const char *const force_fields[NPSOFF_FF_COUNT] = {
    "magnitude", "magnitude_range", "origin", "origin_range", "direction", "asleep", "type"};
static const unsigned force_field_counts[NPSOFF_FF_COUNT] = {1, 2, 3, 6, 3, 1, 1};
static const char *const mapping_fields[NPSOFF_MF_COUNT] = {
    "rot_to_force_origin", "rot_to_force_vector", "trans_to_force_origin", "trans_to_force_vector", "keys"};
static const char *const key_axes[] = {"none", "roll", "yaw", "pitch", "x", "y", "z"};

/* The object parameters a set event may name, as the file's fields are named. */
static const struct {
    const char *word;
    npsoff_object_param param;
    bool bound; /* ±inf allowed */
} params[] = {
    {"location", NPSOFF_POSITION, false},
    {"location_lower", NPSOFF_POSITION_LOWER, true},
    {"location_upper", NPSOFF_POSITION_UPPER, true},
    {"orientation", NPSOFF_ORIENTATION, false},
    {"orientation_lower", NPSOFF_ORIENTATION_LOWER, true},
    {"orientation_upper", NPSOFF_ORIENTATION_UPPER, true},
    {"linear", NPSOFF_LINEAR_VELOCITY, false},
    {"linear_lower", NPSOFF_LINEAR_VELOCITY_LOWER, true},
    {"linear_upper", NPSOFF_LINEAR_VELOCITY_UPPER, true},
    {"angular", NPSOFF_ANGULAR_VELOCITY, false},
    {"angular_lower", NPSOFF_ANGULAR_VELOCITY_LOWER, true},
    {"angular_upper", NPSOFF_ANGULAR_VELOCITY_UPPER, true},
    {"linear_world", NPSOFF_WORLD_LINEAR_VELOCITY, false},
    {"mass_center", NPSOFF_CENTER_OF_MASS, false},
};
#define NPARAMS (sizeof params / sizeof params[0])

const char *npsoff_script_kind_name(npsoff_event_kind k) {
    return (unsigned)k < NPSOFF_EVENT_KIND_COUNT ? kind_names[k] : "?";
}
const char *npsoff_script_force_field_name(npsoff_force_field f) {
    return (unsigned)f < NPSOFF_FF_COUNT ? force_fields[f] : "?";
}
const char *npsoff_script_mapping_field_name(npsoff_mapping_field f) {
    return (unsigned)f < NPSOFF_MF_COUNT ? mapping_fields[f] : "?";
}
const char *npsoff_script_param_name(npsoff_object_param p) {
    for (size_t i = 0; i < NPARAMS; i++)
        if (params[i].param == p) return params[i].word;
    return NULL;
}

/* ---- the script ---- */

void npsoff_script_init(npsoff_script *s) {
    memset(s, 0, sizeof *s);
    s->dt = 0.01;
    s->integrator = NPSOFF_INTEGRATOR_RK4;
    s->gravity_mode = NPSOFF_SCRIPT_GRAVITY_FILES;
}

void npsoff_script_release(npsoff_script *s) {
    for (size_t i = 0; i < s->nevents; i++)
        common_free(s->events[i].keys);
    for (size_t i = 0; i < s->nnames; i++)
        common_free(s->names[i]);
    common_free(s->events);
    common_free(s->objects);
    common_free(s->names);
    common_free(s->name_slots);
    npsoff_script_init(s);
}

static uint64_t name_hash(const char *p, size_t n) {
    uint64_t h = 14695981039346656037ull;
    for (size_t i = 0; i < n; i++)
        h = (h ^ (unsigned char)p[i]) * 1099511628211ull;
    return h;
}

/* The script's copy of the name p[0..n), added when new; NULL when memory runs out. */
static const char *intern(npsoff_script *s, const char *p, size_t n) {
    if ((s->nnames + 1) * 2 > s->nslots) {
        size_t slots = s->nslots ? 2 * s->nslots : 64;
        uint32_t *t = common_calloc(slots, sizeof *t);
        if (!t) return NULL;
        for (size_t i = 0; i < s->nnames; i++) {
            size_t at = (size_t)name_hash(s->names[i], strlen(s->names[i])) & (slots - 1);
            while (t[at])
                at = (at + 1) & (slots - 1);
            t[at] = (uint32_t)(i + 1);
        }
        common_free(s->name_slots);
        s->name_slots = t;
        s->nslots = slots;
    }
    size_t at = (size_t)name_hash(p, n) & (s->nslots - 1);
    for (; s->name_slots[at]; at = (at + 1) & (s->nslots - 1)) {
        const char *q = s->names[s->name_slots[at] - 1];
        if (strlen(q) == n && memcmp(q, p, n) == 0) return q;
    }
    if (common_grow((void **)&s->names, &s->names_cap, s->nnames + 1, sizeof *s->names)) return NULL;
    char *copy = common_malloc(n + 1);
    if (!copy) return NULL;
    memcpy(copy, p, n);
    copy[n] = '\0';
    s->names[s->nnames++] = copy;
    s->name_slots[at] = (uint32_t)s->nnames;
    return copy;
}

bool npsoff_script_add_object(npsoff_script *s, const char *label, bool has_crc, uint32_t crc) {
    if (common_grow((void **)&s->objects, &s->objects_cap, s->nobjects + 1, sizeof *s->objects)) return false;
    const char *name = intern(s, label, strlen(label));
    if (!name) return false;
    s->objects[s->nobjects++] = (npsoff_script_object){name, has_crc, crc, 0};
    return true;
}

bool npsoff_script_add_event(npsoff_script *s, const npsoff_script_event *e) {
    if (common_grow((void **)&s->events, &s->events_cap, s->nevents + 1, sizeof *s->events)) return false;
    npsoff_script_event copy = *e;
    copy.target = NULL;
    copy.keys = NULL;
    if (e->target && !(copy.target = intern(s, e->target, strlen(e->target)))) return false;
    if (e->nkeys) {
        if (!(copy.keys = common_calloc(e->nkeys, sizeof *copy.keys))) return false;
        memcpy(copy.keys, e->keys, e->nkeys * sizeof *copy.keys);
    }
    s->events[s->nevents++] = copy;
    return true;
}

void npsoff_script_truncate(npsoff_script *s, uint64_t step) {
    while (s->nevents && s->events[s->nevents - 1].step >= step) {
        s->nevents--;
        common_free(s->events[s->nevents].keys);
    }
}

/* ---- reading ---- */

typedef struct reader {
    npsoff_script *s;
    npsoff_script_errors *errs;
    uint32_t line;
    bool nomem;
    /* Where each setting was given (0: not yet), for "given twice" and the checks at the end. */
    uint32_t header_line, dt_line, integrator_line, gravity_line, steps_line, object_line;
    uint32_t first_event_line;
    bool events_unchecked; /* events before dt and steps: their times cannot be checked */
    bool unreadable;       /* a line that was not read at all: the settings may be on it */
    double last_time;
    npsoff_clock clock;
} reader;

static void error_at(reader *r, uint32_t line, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
static void error_at(reader *r, uint32_t line, const char *fmt, ...) {
    r->errs->total++;
    if (r->errs->n >= NPSOFF_SCRIPT_MAX_ERRORS) return;
    npsoff_script_error *e = &r->errs->items[r->errs->n++];
    e->line = line;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e->message, sizeof e->message, fmt, ap);
    va_end(ap);
}

#define MAX_TOKENS 2048

typedef struct tokens {
    const char *p[MAX_TOKENS];
    size_t n[MAX_TOKENS];
    size_t count;
    bool too_many;
} tokens;

/* Quoted for a message: at most 40 bytes of it, and no control characters (there are none in a
 * token: the line was checked). */
static const char *quote(const char *p, size_t n, char buf[48]) {
    size_t k = n > 40 ? 40 : n;
    memcpy(buf, p, k);
    if (n > 40) {
        memcpy(buf + 37, "...", 3);
        k = 40;
    }
    buf[k] = '\0';
    return buf;
}

static bool tok_is(const tokens *t, size_t i, const char *word) {
    return i < t->count && t->n[i] == strlen(word) && memcmp(t->p[i], word, t->n[i]) == 0;
}

/* A number as the format writes one: optional sign, digits with an optional point, an optional
 * exponent; inf and -inf only where `inf_ok`.  No hex, no nan, no spaces. */
static bool number(const char *p, size_t n, bool inf_ok, double *out) {
    char buf[64];
    if (n == 0 || n >= sizeof buf) return false;
    memcpy(buf, p, n);
    buf[n] = '\0';
    const char *q = buf;
    if (*q == '+' || *q == '-') q++;
    if (strcmp(q, "inf") == 0) {
        if (!inf_ok) return false;
        *out = buf[0] == '-' ? -INFINITY : INFINITY;
        return true;
    }
    bool digits = false;
    while (*q >= '0' && *q <= '9')
        q++, digits = true;
    if (*q == '.') {
        q++;
        while (*q >= '0' && *q <= '9')
            q++, digits = true;
    }
    if (!digits) return false;
    if (*q == 'e' || *q == 'E') {
        q++;
        if (*q == '+' || *q == '-') q++;
        if (!(*q >= '0' && *q <= '9')) return false;
        while (*q >= '0' && *q <= '9')
            q++;
    }
    if (*q) return false;
    errno = 0;
    double v = strtod(buf, NULL);
    if (!isfinite(v)) return false; /* 1e999 */
    *out = v;                       /* -0 stays -0: what was written is what is read */
    return true;
}

/* n numbers from token i on; false after an error that names `what`. */
static bool numbers(reader *r, const tokens *t, size_t i, size_t n, bool inf_ok, double *out,
                    const char *what) {
    char b[48];
    if (t->count < i + n) {
        error_at(r, r->line, "%s takes %zu number%s; the line has %zu", what, n, n == 1 ? "" : "s",
                 t->count > i ? t->count - i : 0);
        return false;
    }
    for (size_t k = 0; k < n; k++)
        if (!number(t->p[i + k], t->n[i + k], inf_ok, &out[k])) {
            error_at(r, r->line, "%s: '%s' is not a finite number%s", what,
                     quote(t->p[i + k], t->n[i + k], b),
                     inf_ok ? " (or inf, -inf for an unbounded bound)" : "");
            return false;
        }
    return true;
}

static bool no_more(reader *r, const tokens *t, size_t i, const char *what) {
    char b[48];
    if (t->count <= i) return true;
    error_at(r, r->line, "%s: unexpected '%s' after its values", what, quote(t->p[i], t->n[i], b));
    return false;
}

/* The edit distance of a (na bytes) and word b, for did-you-mean (rt_internal.h). */
size_t rt_edit_distance(const char *a, size_t na, const char *b) {
    size_t nb = strlen(b), row[64];
    if (na >= 63 || nb >= 63) return 99;
    for (size_t j = 0; j <= nb; j++)
        row[j] = j;
    for (size_t i = 1; i <= na; i++) {
        size_t prev = row[0];
        row[0] = i;
        for (size_t j = 1; j <= nb; j++) {
            size_t cur = row[j];
            size_t best = prev + (a[i - 1] != b[j - 1]);
            if (row[j] + 1 < best) best = row[j] + 1;
            if (row[j - 1] + 1 < best) best = row[j - 1] + 1;
            row[j] = best;
            prev = cur;
        }
    }
    return row[nb];
}

/* "; did you mean 'x'?" for the nearest of words within 2 edits (or ""). */
static const char *guess(const char *p, size_t n, const char *const *words, size_t nwords, char buf[96]) {
    size_t best = 3;
    const char *w = NULL;
    for (size_t i = 0; i < nwords; i++) {
        size_t d = rt_edit_distance(p, n, words[i]);
        if (d < best) best = d, w = words[i];
    }
    if (!w) return "";
    snprintf(buf, 96, "; did you mean '%s'?", w);
    return buf;
}

static int word_index(const tokens *t, size_t i, const char *const *words, size_t nwords) {
    for (size_t k = 0; k < nwords; k++)
        if (tok_is(t, i, words[k])) return (int)k;
    return -1;
}

/* The target of an event: a name, checked for length. */
static bool target(reader *r, const tokens *t, size_t i, npsoff_script_event *e, const char *what,
                   const char *form) {
    if (t->count <= i) {
        error_at(r, r->line, "'%s' needs %s", what, form);
        return false;
    }
    if (t->n[i] > NPSOFF_SCRIPT_MAX_NAME) {
        error_at(r, r->line, "'%s': the name is %zu bytes long; at most %d", what, t->n[i],
                 NPSOFF_SCRIPT_MAX_NAME);
        return false;
    }
    e->target = intern(r->s, t->p[i], t->n[i]);
    if (!e->target) r->nomem = true;
    return e->target != NULL;
}

static bool event_control(reader *r, const tokens *t, npsoff_script_event *e) {
    if (!target(r, t, 2, e, "control", "OBJECT/NAME, then translation X Y Z and/or rotation ROLL YAW PITCH"))
        return false;
    size_t i = 3;
    char b[48], g[96];
    static const char *const parts[] = {"translation", "rotation"};
    while (i < t->count) {
        int k = word_index(t, i, parts, 2);
        if (k < 0) {
            error_at(r, r->line, "control: unknown part '%s'%s (translation X Y Z, rotation ROLL YAW PITCH)",
                     quote(t->p[i], t->n[i], b), guess(t->p[i], t->n[i], parts, 2, g));
            return false;
        }
        int bit = k == 0 ? NPSOFF_CONTROL_TRANSLATION : NPSOFF_CONTROL_ROTATION;
        if (e->field & bit) {
            error_at(r, r->line, "control: '%s' given twice", parts[k]);
            return false;
        }
        e->field |= bit;
        if (!numbers(r, t, i + 1, 3, false, e->v + 3 * k, k == 0 ? "translation" : "rotation")) return false;
        i += 4;
    }
    if (!e->field) {
        error_at(r, r->line,
                 "control: say what moves: translation X Y Z (m) and/or rotation ROLL YAW PITCH (rad)");
        return false;
    }
    return true;
}

static bool event_explode(reader *r, const tokens *t, npsoff_script_event *e) {
    if (!numbers(r, t, 2, 4, false, e->v, "explode (X Y Z MAGNITUDE)")) return false;
    size_t i = 6;
    char b[48], g[96];
    static const char *const opts[] = {"duration", "shard_max_edge"};
    bool seen[2] = {false, false};
    while (i < t->count) {
        int k = word_index(t, i, opts, 2);
        if (k < 0) {
            error_at(r, r->line, "explode: unknown option '%s'%s (duration S, shard_max_edge M)",
                     quote(t->p[i], t->n[i], b), guess(t->p[i], t->n[i], opts, 2, g));
            return false;
        }
        if (seen[k]) {
            error_at(r, r->line, "explode: '%s' given twice", opts[k]);
            return false;
        }
        seen[k] = true;
        if (!numbers(r, t, i + 1, 1, false, &e->v[4 + k], opts[k])) return false;
        if (k == 0 && !(e->v[4] > 0)) {
            error_at(r, r->line, "explode: duration must be > 0 s");
            return false;
        }
        if (k == 1 && !(e->v[5] >= 0)) {
            error_at(r, r->line, "explode: shard_max_edge must be >= 0 m (0: the environment's)");
            return false;
        }
        i += 2;
    }
    return true;
}

static bool event_force(reader *r, const tokens *t, npsoff_script_event *e) {
    char b[48], g[96];
    if (!target(r, t, 2, e, "force", "OBJECT/NAME, then a field and its values")) return false;
    int f = word_index(t, 3, force_fields, NPSOFF_FF_COUNT);
    if (f < 0) {
        if (t->count <= 3)
            error_at(r, r->line,
                     "force: a field is missing (magnitude, magnitude_range, origin, origin_range, "
                     "direction, asleep, type)");
        else
            error_at(
                r, r->line,
                "force: unknown field '%s'%s (magnitude, magnitude_range, origin, origin_range, direction, "
                "asleep, type)",
                quote(t->p[3], t->n[3], b), guess(t->p[3], t->n[3], force_fields, NPSOFF_FF_COUNT, g));
        return false;
    }
    e->field = f;
    if (f == NPSOFF_FF_ASLEEP || f == NPSOFF_FF_TYPE) {
        static const char *const yesno[] = {"no", "yes"}, *const types[] = {"non-deforming", "deforming"};
        const char *const *w = f == NPSOFF_FF_ASLEEP ? yesno : types;
        int k = word_index(t, 4, w, 2);
        if (k < 0) {
            error_at(r, r->line, "force %s takes %s or %s", force_fields[f], w[1], w[0]);
            return false;
        }
        e->v[0] = k;
        return no_more(r, t, 5, "force");
    }
    unsigned n = force_field_counts[f];
    if (!numbers(r, t, 4, n, false, e->v, force_fields[f])) return false;
    if (f == NPSOFF_FF_MAGNITUDE_RANGE && !(e->v[0] <= e->v[1])) {
        error_at(r, r->line, "force magnitude_range: the low end is above the high end");
        return false;
    }
    if (f == NPSOFF_FF_ORIGIN_RANGE)
        for (int k = 0; k < 3; k++)
            if (!(e->v[k] <= e->v[3 + k])) {
                error_at(r, r->line, "force origin_range: low %c is above high %c", "xyz"[k], "xyz"[k]);
                return false;
            }
    if (f == NPSOFF_FF_DIRECTION && e->v[0] == 0 && e->v[1] == 0 && e->v[2] == 0) {
        error_at(r, r->line, "force direction: the zero vector has no direction");
        return false;
    }
    return no_more(r, t, 4 + n, "force");
}

static bool event_mapping(reader *r, const tokens *t, npsoff_script_event *e) {
    char b[48], g[96];
    if (!target(r, t, 2, e, "mapping", "OBJECT/NAME, then a matrix and 9 numbers, or keys")) return false;
    int f = word_index(t, 3, mapping_fields, NPSOFF_MF_COUNT);
    if (f < 0) {
        if (t->count <= 3)
            error_at(r, r->line,
                     "mapping: a matrix (rot_to_force_origin, rot_to_force_vector, "
                     "trans_to_force_origin, trans_to_force_vector) or keys is missing");
        else
            error_at(r, r->line,
                     "mapping: unknown field '%s'%s (rot_to_force_origin, rot_to_force_vector, "
                     "trans_to_force_origin, trans_to_force_vector, keys)",
                     quote(t->p[3], t->n[3], b), guess(t->p[3], t->n[3], mapping_fields, NPSOFF_MF_COUNT, g));
        return false;
    }
    e->field = f;
    if (f != NPSOFF_MF_KEYS) {
        if (!numbers(r, t, 4, 9, false, e->v, mapping_fields[f])) return false;
        return no_more(r, t, 13, "mapping");
    }
    int axis = word_index(t, 4, key_axes + 1, 6);
    if (axis < 0) {
        error_at(r, r->line, "mapping keys: the axis must be roll, yaw, pitch, x, y or z");
        return false;
    }
    e->key_axis = (npsoff_key_axis)(axis + 1);
    double nk;
    if (!numbers(r, t, 5, 1, false, &nk, "mapping keys (the number of key poses)")) return false;
    if (!(nk >= 2 && nk <= NPSOFF_SCRIPT_MAX_KEYS && nk == floor(nk))) {
        error_at(r, r->line, "mapping keys: the number of key poses must be a whole number from 2 to %d",
                 NPSOFF_SCRIPT_MAX_KEYS);
        return false;
    }
    size_t n = (size_t)nk;
    if (t->count != 6 + 7 * n) {
        error_at(
            r, r->line,
            "mapping keys: %zu key poses take %zu numbers (VALUE OX OY OZ FX FY FZ each); the line has %zu",
            n, 7 * n, t->count > 6 ? t->count - 6 : 0);
        return false;
    }
    e->keys = common_calloc(n, sizeof *e->keys);
    if (!e->keys) {
        r->nomem = true;
        return false;
    }
    e->nkeys = (uint32_t)n;
    for (size_t k = 0; k < n; k++) {
        double v[7];
        if (!numbers(r, t, 6 + 7 * k, 7, false, v, "a key pose")) return false;
        e->keys[k].value = v[0];
        memcpy(e->keys[k].origin, v + 1, sizeof e->keys[k].origin);
        memcpy(e->keys[k].vector, v + 4, sizeof e->keys[k].vector);
        if (k > 0 && !(v[0] > e->keys[k - 1].value)) {
            error_at(r, r->line,
                     "mapping keys: key pose %zu's value is not above the one before it: the values "
                     "must strictly increase",
                     k + 1);
            return false;
        }
    }
    return true;
}

static bool event_object(reader *r, const tokens *t, npsoff_script_event *e) {
    char b[48], g[96];
    const char *what = kind_names[e->kind];
    switch (e->kind) {
    case NPSOFF_EVENT_MASS:
        if (!target(r, t, 2, e, what, "OBJECT, then the mass (kg) and the centre of mass X Y Z (m)"))
            return false;
        if (!numbers(r, t, 3, 4, false, e->v, "mass (M CX CY CZ)")) return false;
        if (!(e->v[0] > 0)) {
            error_at(r, r->line, "mass: must be > 0 kg");
            return false;
        }
        return no_more(r, t, 7, what);
    case NPSOFF_EVENT_INERTIA:
        if (!target(r, t, 2, e, what, "OBJECT, then IXX IYY IZZ IXY IXZ IYZ (kg m^2)")) return false;
        if (!numbers(r, t, 3, 6, false, e->v, "inertia (IXX IYY IZZ IXY IXZ IYZ)")) return false;
        return no_more(r, t, 9, what);
    case NPSOFF_EVENT_ELASTICITY:
        if (!target(r, t, 2, e, what, "OBJECT, then E (0 to 1)")) return false;
        if (!numbers(r, t, 3, 1, false, e->v, "elasticity")) return false;
        if (!(e->v[0] >= 0 && e->v[0] <= 1)) {
            error_at(r, r->line, "elasticity: must be from 0 to 1");
            return false;
        }
        return no_more(r, t, 4, what);
    case NPSOFF_EVENT_SET: {
        if (!target(r, t, 2, e, what,
                    "OBJECT, then a parameter (location, orientation, linear, angular, ...) "
                    "and X Y Z"))
            return false;
        const char *words[NPARAMS];
        for (size_t i = 0; i < NPARAMS; i++)
            words[i] = params[i].word;
        int k = word_index(t, 3, words, NPARAMS);
        if (k < 0) {
            if (t->count <= 3)
                error_at(r, r->line,
                         "set: a parameter is missing (location, orientation, linear, angular, their "
                         "_lower and _upper bounds, linear_world, mass_center)");
            else
                error_at(r, r->line, "set: unknown parameter '%s'%s", quote(t->p[3], t->n[3], b),
                         guess(t->p[3], t->n[3], words, NPARAMS, g));
            return false;
        }
        e->field = (int)params[k].param;
        if (!numbers(r, t, 4, 3, params[k].bound, e->v, params[k].word)) return false;
        return no_more(r, t, 7, what);
    }
    case NPSOFF_EVENT_SUSPEND:
    case NPSOFF_EVENT_WAKE:
    case NPSOFF_EVENT_RELEASE:
        if (!target(r, t, 2, e, what, "OBJECT")) return false;
        return no_more(r, t, 3, what);
    case NPSOFF_EVENT_GRAB:
        if (!target(r, t, 2, e, what, "OBJECT point PX PY PZ target TX TY TZ stiffness K damping C"))
            return false;
        if (!tok_is(t, 3, "point") || !tok_is(t, 7, "target") || !tok_is(t, 11, "stiffness") ||
            !tok_is(t, 13, "damping")) {
            error_at(r, r->line,
                     "grab: expected OBJECT point PX PY PZ target TX TY TZ stiffness K damping C");
            return false;
        }
        if (!numbers(r, t, 4, 3, false, e->v, "grab point") ||
            !numbers(r, t, 8, 3, false, e->v + 3, "grab target") ||
            !numbers(r, t, 12, 1, false, e->v + 6, "grab stiffness") ||
            !numbers(r, t, 14, 1, false, e->v + 7, "grab damping"))
            return false;
        if (!(e->v[6] > 0) || !(e->v[7] >= 0)) {
            error_at(r, r->line, "grab: the stiffness must be > 0 N/m and the damping >= 0 N s/m");
            return false;
        }
        return no_more(r, t, 15, what);
    case NPSOFF_EVENT_DRAG:
        if (!target(r, t, 2, e, what, "OBJECT target TX TY TZ")) return false;
        if (!tok_is(t, 3, "target")) {
            error_at(r, r->line, "drag: expected OBJECT target TX TY TZ");
            return false;
        }
        if (!numbers(r, t, 4, 3, false, e->v, "drag target")) return false;
        return no_more(r, t, 7, what);
    default: return false;
    }
}

static void parse_event(reader *r, const tokens *t) {
    char b[48], g[96];
    npsoff_script *s = r->s;
    if (!r->first_event_line) {
        r->first_event_line = r->line;
        if (!r->dt_line || !r->steps_line) {
            error_at(r, r->line,
                     "an event before %s: the settings (dt, steps, objects) come before the events",
                     !r->dt_line ? "'dt'" : "'steps'");
            r->events_unchecked = true;
        }
    }
    double time;
    if (!number(t->p[0] + 1, t->n[0] - 1, false, &time) || !(time >= 0)) {
        error_at(r, r->line, "'%s' is not a time: @ is followed by the seconds, a finite number >= 0",
                 quote(t->p[0], t->n[0], b));
        return;
    }
    npsoff_script_event e;
    memset(&e, 0, sizeof e);
    e.time = time;
    e.line = r->line;
    if (!r->events_unchecked) {
        if (time < r->last_time) {
            error_at(r, r->line, "@%s is before the event above it: events are in the order of their times",
                     quote(t->p[0] + 1, t->n[0] - 1, b));
            return;
        }
        e.step = npsoff_clock_step_at(&r->clock, time);
        if (e.step > s->steps) {
            char end[NPSOFF_TIME_CHARS];
            npsoff_clock_format(&r->clock, s->steps, end);
            error_at(r, r->line, "@%s is after the drive's end (%llu steps end at %s s): it would never act",
                     quote(t->p[0] + 1, t->n[0] - 1, b), (unsigned long long)s->steps, end);
            return;
        }
        r->last_time = time;
    }
    if (t->count < 2) {
        error_at(r, r->line, "@%s: what happens then is missing (control, explode, force, mass, ...)",
                 quote(t->p[0] + 1, t->n[0] - 1, b));
        return;
    }
    int k = word_index(t, 1, kind_names, NPSOFF_EVENT_KIND_COUNT);
    if (k < 0) {
        error_at(r, r->line,
                 "unknown event '%s'%s (control, explode, force, mass, inertia, elasticity, mapping, set, "
                 "suspend, wake, grab, drag, release)",
                 quote(t->p[1], t->n[1], b), guess(t->p[1], t->n[1], kind_names, NPSOFF_EVENT_KIND_COUNT, g));
        return;
    }
    e.kind = (npsoff_event_kind)k;
    bool ok;
    switch (e.kind) {
    case NPSOFF_EVENT_CONTROL: ok = event_control(r, t, &e); break;
    case NPSOFF_EVENT_EXPLODE: ok = event_explode(r, t, &e); break;
    case NPSOFF_EVENT_FORCE: ok = event_force(r, t, &e); break;
    case NPSOFF_EVENT_MAPPING: ok = event_mapping(r, t, &e); break;
    default: ok = event_object(r, t, &e); break;
    }
    if (!ok || r->errs->total) {
        common_free(e.keys);
        return;
    }
    if (common_grow((void **)&s->events, &s->events_cap, s->nevents + 1, sizeof *s->events)) {
        common_free(e.keys);
        r->nomem = true;
        return;
    }
    s->events[s->nevents++] = e; /* its target is interned already, its keys handed over */
}

/* A setting given twice is an error that names the first. */
static bool once(reader *r, uint32_t *at, const char *what) {
    if (*at) {
        error_at(r, r->line, "'%s' given twice (first at line %u)", what, *at);
        return false;
    }
    *at = r->line; /* given, if too late: the check at the end does not say it is missing */
    if (r->first_event_line) {
        error_at(r, r->line, "'%s' after the first event (line %u): the settings come before the events",
                 what, r->first_event_line);
        return false;
    }
    return true;
}

static const char *const setting_words[] = {"offc-drive", "dt", "integrator", "gravity", "object", "steps"};

static void parse_setting(reader *r, const tokens *t) {
    char b[48], g[96];
    npsoff_script *s = r->s;
    int k = word_index(t, 0, setting_words, 6);
    if (k < 0) {
        r->unreadable = true;
        error_at(r, r->line,
                 "unknown line '%s'%s (dt, integrator, gravity, object, steps, or an event: @TIME ...)",
                 quote(t->p[0], t->n[0], b), guess(t->p[0], t->n[0], setting_words, 6, g));
        return;
    }
    double v;
    switch (k) {
    case 0: error_at(r, r->line, "'offc-drive' again: it is the first line of a script, once"); return;
    case 1:
        if (!once(r, &r->dt_line, "dt") || !numbers(r, t, 1, 1, false, &v, "dt") || !no_more(r, t, 2, "dt"))
            return;
        if (!(v > 0)) {
            error_at(r, r->line, "dt must be > 0 s");
            return;
        }
        s->dt = v;
        s->dt_line = r->line;
        npsoff_clock_init(&r->clock, v);
        return;
    case 2: {
        if (!once(r, &r->integrator_line, "integrator")) return;
        const char *names[NPSOFF_INTEGRATOR_COUNT];
        for (int i = 0; i < NPSOFF_INTEGRATOR_COUNT; i++)
            names[i] = npsoff_integrator_name((npsoff_integrator)i);
        int in = word_index(t, 1, names, NPSOFF_INTEGRATOR_COUNT);
        if (in < 0) {
            if (t->count < 2)
                error_at(r, r->line, "integrator: a name is missing (rk4, semi-implicit, paper)");
            else
                error_at(r, r->line, "unknown integrator '%s'%s (rk4, semi-implicit, paper)",
                         quote(t->p[1], t->n[1], b),
                         guess(t->p[1], t->n[1], names, NPSOFF_INTEGRATOR_COUNT, g));
            return;
        }
        if (!no_more(r, t, 2, "integrator")) return;
        s->integrator = (npsoff_integrator)in;
        s->integrator_line = r->line;
        return;
    }
    case 3:
        if (!once(r, &r->gravity_line, "gravity")) return;
        s->gravity_line = r->line;
        if (tok_is(t, 1, "files")) {
            s->gravity_mode = NPSOFF_SCRIPT_GRAVITY_FILES;
            no_more(r, t, 2, "gravity");
            return;
        }
        if (t->count < 2 || !number(t->p[1], t->n[1], false, &v) || !(v >= 0)) {
            error_at(r, r->line,
                     "gravity takes 'files' (the files' own global forces) or m/s^2 >= 0 along -Y "
                     "(0: none)");
            return;
        }
        if (!no_more(r, t, 2, "gravity")) return;
        s->gravity_mode = NPSOFF_SCRIPT_GRAVITY_VALUE;
        s->gravity = v;
        return;
    case 4: {
        if (!r->object_line) r->object_line = r->line;
        if (r->first_event_line) {
            error_at(r, r->line,
                     "'object' after the first event (line %u): the settings come before the events",
                     r->first_event_line);
            return;
        }
        if (t->count < 2) {
            error_at(r, r->line, "object: a label is missing (the object's name in offc sim's output)");
            return;
        }
        if (t->n[1] > NPSOFF_SCRIPT_MAX_NAME) {
            error_at(r, r->line, "object: the label is %zu bytes long; at most %d", t->n[1],
                     NPSOFF_SCRIPT_MAX_NAME);
            return;
        }
        for (size_t i = 0; i < s->nobjects; i++)
            if (strlen(s->objects[i].label) == t->n[1] &&
                memcmp(s->objects[i].label, t->p[1], t->n[1]) == 0) {
                error_at(r, r->line, "object '%s' given twice (first at line %u): labels are unique",
                         quote(t->p[1], t->n[1], b), s->objects[i].line);
                return;
            }
        bool has_crc = false;
        uint32_t crc = 0;
        if (t->count > 2) {
            if (!tok_is(t, 2, "crc32") || t->count != 4 || t->n[3] != 8) {
                error_at(r, r->line, "object: after the label, only 'crc32' and 8 hexadecimal digits");
                return;
            }
            for (size_t i = 0; i < 8; i++) {
                char c = t->p[3][i];
                int d = c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : -1;
                if (d < 0) {
                    error_at(r, r->line, "object: crc32 takes 8 lower-case hexadecimal digits, not '%s'",
                             quote(t->p[3], t->n[3], b));
                    return;
                }
                crc = crc << 4 | (uint32_t)d;
            }
            has_crc = true;
        }
        const char *label = intern(s, t->p[1], t->n[1]);
        if (!label ||
            common_grow((void **)&s->objects, &s->objects_cap, s->nobjects + 1, sizeof *s->objects)) {
            r->nomem = true;
            return;
        }
        s->objects[s->nobjects++] = (npsoff_script_object){label, has_crc, crc, r->line};
        return;
    }
    case 5:
        if (!once(r, &r->steps_line, "steps") || !numbers(r, t, 1, 1, false, &v, "steps") ||
            !no_more(r, t, 2, "steps"))
            return;
        if (!(v >= 1 && v <= (double)NPSOFF_SCRIPT_MAX_STEPS && v == floor(v))) {
            error_at(r, r->line, "steps must be a whole number from 1 to %llu", NPSOFF_SCRIPT_MAX_STEPS);
            return;
        }
        s->steps = (uint64_t)v;
        s->steps_line = r->line;
        return;
    default: return;
    }
}

/* Splits a line into tokens; false after an error (a control character, too many). */
static bool tokenize(reader *r, const char *p, size_t n, tokens *t) {
    t->count = 0;
    size_t i = 0;
    while (i < n) {
        unsigned char c = (unsigned char)p[i];
        if (c == ' ' || c == '\t') {
            i++;
            continue;
        }
        size_t start = i;
        while (i < n && p[i] != ' ' && p[i] != '\t') {
            unsigned char d = (unsigned char)p[i];
            if (d < 0x20 || d == 0x7f) {
                if (d == 0)
                    error_at(r, r->line, "a NUL byte at column %zu: a script is text", i + 1);
                else
                    error_at(r, r->line, "a control character (byte 0x%02x) at column %zu", d, i + 1);
                return false;
            }
            i++;
        }
        if (t->count == MAX_TOKENS) {
            error_at(r, r->line, "more than %d words on one line", MAX_TOKENS);
            return false;
        }
        t->p[t->count] = p + start;
        t->n[t->count++] = i - start;
    }
    return true;
}

npsoff_status npsoff_script_parse(const char *text, size_t len, npsoff_script *s,
                                  npsoff_script_errors *errs) {
    npsoff_script_init(s);
    memset(errs, 0, sizeof *errs);
    reader r;
    memset(&r, 0, sizeof r);
    r.s = s;
    r.errs = errs;
    npsoff_clock_init(&r.clock, s->dt);
    if (len > NPSOFF_SCRIPT_MAX_BYTES) {
        error_at(&r, 0, "the file has %zu bytes; a script has at most %zu", len, NPSOFF_SCRIPT_MAX_BYTES);
        return rt_fail(NPSOFF_ERR_INVALID, "the script is too large");
    }
    tokens *t = common_malloc(sizeof *t);
    if (!t) return rt_nomem("reading a script");
    size_t at = 0;
    while (at < len && !r.nomem) {
        r.line++;
        const char *nl = memchr(text + at, '\n', len - at);
        size_t end = nl ? (size_t)(nl - text) : len, n = end - at;
        const char *p = text + at;
        at = nl ? end + 1 : len;
        if (n && p[n - 1] == '\r') n--; /* CRLF */
        if (n > NPSOFF_SCRIPT_MAX_LINE) {
            error_at(&r, r.line, "the line has %zu bytes; at most %d", n, NPSOFF_SCRIPT_MAX_LINE);
            continue;
        }
        if (!tokenize(&r, p, n, t)) {
            r.unreadable = true;
            continue;
        }
        if (t->count == 0 || t->p[0][0] == '#') continue; /* blank, or a comment */
        if (!r.header_line) {
            r.header_line = r.line;
            if (!tok_is(t, 0, "offc-drive")) {
                error_at(&r, r.line, "not a drive script: its first line must be 'offc-drive %d'",
                         NPSOFF_SCRIPT_VERSION);
                break; /* not ours: its other lines would only add noise */
            }
            double v;
            if (t->count != 2 || !number(t->p[1], t->n[1], false, &v) || v != floor(v) || v < 1) {
                error_at(&r, r.line,
                         "'offc-drive' takes the format's version, a whole number (this offc reads %d)",
                         NPSOFF_SCRIPT_VERSION);
                break;
            }
            if (v != NPSOFF_SCRIPT_VERSION) {
                error_at(&r, r.line, "a drive script of version %.0f: this offc reads version %d", v,
                         NPSOFF_SCRIPT_VERSION);
                break;
            }
            continue;
        }
        if (t->p[0][0] == '@')
            parse_event(&r, t);
        else
            parse_setting(&r, t);
    }
    common_free(t);
    if (r.nomem) {
        npsoff_script_release(s);
        return rt_nomem("reading a script");
    }
    if (!r.header_line)
        error_at(&r, 0, "an empty file: a drive script starts 'offc-drive %d'", NPSOFF_SCRIPT_VERSION);
    else if (!r.unreadable && (r.errs->n == 0 || r.errs->items[0].line != r.header_line)) {
        if (!r.dt_line) error_at(&r, 0, "no 'dt' line: a script gives its time step (dt SECONDS)");
        if (!r.steps_line) error_at(&r, 0, "no 'steps' line: a script gives its length (steps N)");
        if (!r.object_line)
            error_at(&r, 0, "no 'object' line: a script names the objects it drives, in order");
    }
    if (errs->total) {
        npsoff_script_release(s);
        return rt_fail(NPSOFF_ERR_INVALID, "the script has %zu error%s", errs->total,
                       errs->total == 1 ? "" : "s");
    }
    return NPSOFF_OK;
}

/* ---- writing ---- */

/* A number that reads back to the same double; an infinite bound as inf or -inf. */
static void wnum(npsoff_sink k, double v) {
    if (isinf(v)) {
        npsoff_sink_puts(k, v < 0 ? " -inf" : " inf");
        return;
    }
    char buf[NPSOFF_NUMBER_CHARS + 1];
    buf[0] = ' ';
    size_t n = npsoff_trace_number(v, buf + 1); /* "-0" too: read back bit for bit */
    k.write(k.user, buf, n + 1);
}

static void wnums(npsoff_sink k, const double *v, size_t n) {
    for (size_t i = 0; i < n; i++)
        wnum(k, v[i]);
}

static void wword(npsoff_sink k, const char *w) {
    k.write(k.user, " ", 1);
    npsoff_sink_puts(k, w);
}

void npsoff_script_write(const npsoff_script *s, npsoff_sink k) {
    char buf[160];
    snprintf(buf, sizeof buf, "offc-drive %d\n# written by offc %s (docs/drive-script.md)\ndt",
             NPSOFF_SCRIPT_VERSION, NPSOFF_VERSION_STRING);
    npsoff_sink_puts(k, buf);
    wnum(k, s->dt);
    npsoff_sink_puts(k, "\nintegrator ");
    npsoff_sink_puts(k, npsoff_integrator_name(s->integrator));
    npsoff_sink_puts(k, "\ngravity");
    if (s->gravity_mode == NPSOFF_SCRIPT_GRAVITY_FILES)
        npsoff_sink_puts(k, " files");
    else
        wnum(k, s->gravity);
    for (size_t i = 0; i < s->nobjects; i++) {
        npsoff_sink_puts(k, "\nobject ");
        npsoff_sink_puts(k, s->objects[i].label);
        if (s->objects[i].has_crc) {
            snprintf(buf, sizeof buf, " crc32 %08x", (unsigned)s->objects[i].crc);
            npsoff_sink_puts(k, buf);
        }
    }
    snprintf(buf, sizeof buf, "\nsteps %llu\n", (unsigned long long)s->steps);
    npsoff_sink_puts(k, buf);
    npsoff_clock clock;
    npsoff_clock_init(&clock, s->dt);
    for (size_t i = 0; i < s->nevents; i++) {
        const npsoff_script_event *e = &s->events[i];
        /* An event at the drive's end (an input given while the drive was paused there) acts
         * before the last sample, as one at any other step does before its own; one after the
         * end never acts, and the reader refuses it: a program that made one gets a comment. */
        if (e->step > s->steps) npsoff_sink_puts(k, "# after the drive's end, never acted: ");
        npsoff_sink_puts(k, "@");
        npsoff_sink_time(k, &clock, e->step);
        wword(k, kind_names[e->kind]);
        if (e->target) wword(k, e->target);
        switch (e->kind) {
        case NPSOFF_EVENT_CONTROL:
            if (e->field & NPSOFF_CONTROL_TRANSLATION) wword(k, "translation"), wnums(k, e->v, 3);
            if (e->field & NPSOFF_CONTROL_ROTATION) wword(k, "rotation"), wnums(k, e->v + 3, 3);
            break;
        case NPSOFF_EVENT_EXPLODE:
            wnums(k, e->v, 4);
            if (e->v[4] > 0) wword(k, "duration"), wnum(k, e->v[4]);
            if (e->v[5] > 0) wword(k, "shard_max_edge"), wnum(k, e->v[5]);
            break;
        case NPSOFF_EVENT_FORCE:
            wword(k, force_fields[e->field]);
            if (e->field == NPSOFF_FF_ASLEEP)
                wword(k, e->v[0] != 0 ? "yes" : "no");
            else if (e->field == NPSOFF_FF_TYPE)
                wword(k, e->v[0] != 0 ? "deforming" : "non-deforming");
            else
                wnums(k, e->v, force_field_counts[e->field]);
            break;
        case NPSOFF_EVENT_MASS: wnums(k, e->v, 4); break;
        case NPSOFF_EVENT_INERTIA: wnums(k, e->v, 6); break;
        case NPSOFF_EVENT_ELASTICITY: wnums(k, e->v, 1); break;
        case NPSOFF_EVENT_MAPPING:
            wword(k, mapping_fields[e->field]);
            if (e->field != NPSOFF_MF_KEYS) {
                wnums(k, e->v, 9);
                break;
            }
            wword(k, key_axes[(unsigned)e->key_axis <= NPSOFF_KEY_TRANS_Z ? e->key_axis : 0]);
            snprintf(buf, sizeof buf, " %u", e->nkeys);
            npsoff_sink_puts(k, buf);
            for (uint32_t j = 0; j < e->nkeys; j++) {
                npsoff_sink_puts(k, " ");
                wnum(k, e->keys[j].value);
                wnums(k, e->keys[j].origin, 3);
                wnums(k, e->keys[j].vector, 3);
            }
            break;
        case NPSOFF_EVENT_SET:
            wword(k, npsoff_script_param_name((npsoff_object_param)e->field));
            wnums(k, e->v, 3);
            break;
        case NPSOFF_EVENT_GRAB:
            wword(k, "point"), wnums(k, e->v, 3);
            wword(k, "target"), wnums(k, e->v + 3, 3);
            wword(k, "stiffness"), wnum(k, e->v[6]);
            wword(k, "damping"), wnum(k, e->v[7]);
            break;
        case NPSOFF_EVENT_DRAG: wword(k, "target"), wnums(k, e->v, 3); break;
        default: break;
        }
        npsoff_sink_puts(k, "\n");
    }
}
