/* sim_script.c - `offc sim --script FILE` (sim_script.h): reading the script, printing its
 * errors with their lines, checking it against the files, and playing it step by step through
 * the library's player, the one the Mover Tool drives with. */
#ifndef _POSIX_C_SOURCE /* the Makefile defines it; a bare compiler command may not */
#define _POSIX_C_SOURCE 200809L
#endif

#include "sim_script.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "exitcodes.h"
#include "npsoff/trace.h"
#include "render.h"

static void print_errors(const char *path, const npsoff_script_errors *e) {
    for (size_t i = 0; i < e->n; i++) {
        if (e->items[i].line)
            fprintf(stderr, "%s:%u: error: %s\n", path, e->items[i].line, e->items[i].message);
        else
            fprintf(stderr, "%s: error: %s\n", path, e->items[i].message);
    }
    if (e->total > e->n) fprintf(stderr, "%s: %zu more errors\n", path, e->total - e->n);
}

int sim_script_load(sim_script *s, const char *path) {
    memset(s, 0, sizeof *s);
    s->path = path;
    FILE *f = fopen(path, "rb");
    if (!f) {
        fprintf(stderr, "offc: cannot read the script '%s': %s\n", path, strerror(errno));
        return CLI_EXIT_USAGE;
    }
    size_t cap = 1 << 16, n = 0, got;
    char *text = malloc(cap);
    while (text && (got = fread(text + n, 1, cap - n, f)) > 0) {
        n += got;
        if (n == cap) {
            if (cap > NPSOFF_SCRIPT_MAX_BYTES) break; /* the parser says it is too large */
            char *p = realloc(text, cap * 2);
            if (!p) {
                free(text);
                text = NULL;
                break;
            }
            text = p;
            cap *= 2;
        }
    }
    bool bad = ferror(f);
    fclose(f);
    if (!text || bad) {
        fprintf(stderr, "offc: cannot read the script '%s': %s\n", path,
                text ? "read error" : "out of memory");
        free(text);
        return CLI_EXIT_USAGE;
    }
    npsoff_script_errors *errs = calloc(1, sizeof *errs);
    if (!errs) {
        free(text);
        fputs("offc: out of memory\n", stderr);
        return CLI_EXIT_USAGE;
    }
    npsoff_status st = npsoff_script_parse(text, n, &s->script, errs);
    free(text);
    int rc = CLI_EXIT_OK;
    if (st == NPSOFF_ERR_INVALID) {
        print_errors(path, errs);
        rc = CLI_EXIT_ERRORS;
    } else if (st != NPSOFF_OK) {
        fprintf(stderr, "offc: cannot read the script '%s': %s\n", path, npsoff_runtime_error());
        rc = CLI_EXIT_USAGE;
    } else {
        s->loaded = true;
    }
    free(errs);
    return rc;
}

/* The CRC-32 of an input's bytes: a stream's and a loaded .offb's are in memory, a regular
 * text file's are read again.  False when they cannot be read. */
static bool input_crc(const cli_input *in, uint32_t *out) {
    uLong c = crc32(0L, Z_NULL, 0);
    if (in->data) {
        const unsigned char *p = in->data;
        size_t n = in->size;
        while (n) {
            uInt k = n > (1u << 30) ? (1u << 30) : (uInt)n;
            c = crc32(c, p, k);
            p += k;
            n -= k;
        }
        *out = (uint32_t)c;
        return true;
    }
    FILE *f = fopen(in->name, "rb");
    if (!f) return false;
    unsigned char buf[65536];
    size_t got;
    while ((got = fread(buf, 1, sizeof buf, f)) > 0)
        c = crc32(c, buf, (uInt)got);
    bool ok = !ferror(f);
    fclose(f);
    *out = (uint32_t)c;
    return ok;
}

int sim_script_bind(sim_script *s, npsoff_env *env, const sim_named_object *objects, size_t n,
                    const cli_input *inputs) {
    s->objects = calloc(n ? n : 1, sizeof *s->objects);
    npsoff_script_errors *errs = calloc(1, sizeof *errs);
    if (!s->objects || !errs) {
        free(errs);
        fputs("offc: out of memory\n", stderr);
        return CLI_EXIT_USAGE;
    }
    for (size_t i = 0; i < n; i++)
        s->objects[i] = (npsoff_player_object){objects[i].id, objects[i].label};
    if (npsoff_player_init(&s->player, env, s->objects, n, &s->script) != NPSOFF_OK) {
        free(errs);
        fputs("offc: out of memory\n", stderr);
        return CLI_EXIT_USAGE;
    }
    s->bound = true;
    bool ok = npsoff_player_check(&s->player, errs);
    /* The files must be the ones the drive began from, or it is another drive. */
    for (size_t i = 0; i < s->script.nobjects && i < n; i++) {
        const npsoff_script_object *o = &s->script.objects[i];
        uint32_t crc = 0;
        if (!o->has_crc || !input_crc(&inputs[i], &crc) || crc == o->crc) continue;
        char msg[320];
        snprintf(
            msg, sizeof msg,
            "'%s' is not the file the drive began from: its CRC-32 is %08x, the script's %08x (the drive "
            "replays only on the same text: save the file before the drive, or give the one it began from)",
            inputs[i].name, (unsigned)crc, (unsigned)o->crc);
        errs->total++;
        if (errs->n < NPSOFF_SCRIPT_MAX_ERRORS) {
            errs->items[errs->n].line = o->line;
            snprintf(errs->items[errs->n].message, sizeof errs->items[errs->n].message, "%s", msg);
            errs->n++;
        }
        ok = false;
    }
    if (!ok) print_errors(s->path, errs);
    free(errs);
    return ok ? CLI_EXIT_OK : CLI_EXIT_ERRORS;
}

int sim_script_apply(sim_script *s, uint64_t step, const npsoff_clock *clock) {
    npsoff_status st = npsoff_player_apply_due(&s->player, step);
    for (; s->reported < s->player.next; s->reported++) {
        const npsoff_script_event *e = &s->script.events[s->reported];
        if (e->kind != NPSOFF_EVENT_EXPLODE) continue;
        const npsoff_explosion_report *r = &e->report;
        fprintf(stderr, "offc: %s:%u: explosion at t=", s->path, e->line);
        sim_clock_print(clock, stderr, e->step);
        fprintf(stderr,
                " s: polygons %zu broke, %zu bent, %zu pushed, %zu refused; shards %zu made, %zu pushed\n",
                r->broke, r->bent, r->pushed, r->refused, r->shards_made, r->shards_pushed);
    }
    if (st != NPSOFF_OK) {
        const npsoff_script_event *e = &s->script.events[s->player.next];
        fprintf(stderr, "offc: %s:%u: %s\n", s->path, e->line, npsoff_runtime_error());
        return CLI_EXIT_USAGE;
    }
    return CLI_EXIT_OK;
}

int sim_script_step(sim_script *s, const npsoff_clock *clock, uint64_t k) {
    npsoff_status st = npsoff_player_step(&s->player);
    if (st == NPSOFF_OK) return CLI_EXIT_OK;
    fputs("offc: the step to t=", stderr);
    sim_clock_print(clock, stderr, k);
    fprintf(stderr, " s failed: %s\n", npsoff_runtime_error());
    return CLI_EXIT_USAGE;
}

static void to_stdout(void *user, const char *bytes, size_t n) {
    (void)user;
    fwrite(bytes, 1, n, stdout);
}

void sim_script_json(const sim_script *s, const npsoff_clock *clock) {
    npsoff_clock c;
    npsoff_clock_init(&c, clock->dt);
    npsoff_script_events_json(&s->script, &c, (npsoff_sink){to_stdout, NULL});
}

void sim_script_release(sim_script *s) {
    if (s->bound) npsoff_player_release(&s->player);
    free(s->objects);
    if (s->loaded) npsoff_script_release(&s->script);
    memset(s, 0, sizeof *s);
}
