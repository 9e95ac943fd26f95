/* sim_explode.c - `offc sim --explode X,Y,Z,MAGNITUDE[@TIME]`: reading the option, scheduling
 * each explosion on the step grid, firing it through the runtime (npsoff_env_explode) and
 * reporting how many polygons it broke, bent and pushed (docs/deforming.md). */
#ifndef _POSIX_C_SOURCE /* the Makefile defines it; a bare compiler command may not */
#define _POSIX_C_SOURCE 200809L
#endif

#include "sim_explode.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "exitcodes.h"
#include "options.h"
#include "render.h"
#include "sim_time.h"

static const char more_info[] = "Try 'offc sim --help' for more information.\n";

static int usage(const char *text, const char *what) {
    fprintf(stderr, "offc: --explode '%s': %s\n%s", text, what, more_info);
    return CLI_EXIT_USAGE;
}

int sim_explode_parse(const char *text, size_t order, sim_explode_spec *s) {
    memset(s, 0, sizeof *s);
    s->text = text;
    s->order = order;
    const char *at = strchr(text, '@'), *end = at ? at : text + strlen(text), *p = text;
    double v[4];
    for (int k = 0; k < 4; k++) {
        const char *comma = memchr(p, ',', (size_t)(end - p));
        const char *stop = comma ? comma : end;
        if ((comma != NULL) != (k < 3) || !cli_parse_number(p, stop, &v[k]))
            return usage(text, "expected X,Y,Z,MAGNITUDE (world frame: metres, newtons), optionally followed "
                               "by @TIME (seconds)");
        p = stop + 1;
    }
    memcpy(s->origin, v, sizeof s->origin);
    s->magnitude = v[3];
    if (at && (!cli_parse_number(at + 1, NULL, &s->time) || !(s->time >= 0)))
        return usage(text, "@TIME takes a finite number of seconds >= 0");
    s->time += 0.0; /* -0 is 0 */
    return CLI_EXIT_OK;
}

/* The first step that starts at or after the time. */
static uint64_t first_step(double time, double dt) {
    double k = sim_steps_in(time, dt);
    return k >= 18446744073709549568.0 ? UINT64_MAX : (uint64_t)k;
}

static int by_step(const void *a, const void *b) {
    const sim_explode_spec *x = a, *y = b;
    if (x->step != y->step) return x->step < y->step ? -1 : 1;
    return x->order < y->order ? -1 : x->order > y->order;
}

void sim_explode_schedule(sim_explode_spec *specs, size_t n, const sim_clock *clock, uint64_t steps) {
    for (size_t i = 0; i < n; i++) {
        sim_explode_spec *s = &specs[i];
        s->step = first_step(s->time, clock->dt);
        s->never = s->step >= steps;
        if (s->never) {
            fprintf(stderr, "offc: warning: --explode '%s': the run's last step starts at ", s->text);
            sim_clock_print(clock, stderr, steps - 1);
            fputs(" s, before ", stderr);
            cli_json_number(stderr, s->time);
            fputs(" s; it never fires\n", stderr);
        }
    }
    if (n > 1) qsort(specs, n, sizeof *specs, by_step);
}

int sim_explode_apply(npsoff_env *env, sim_explode_spec *specs, size_t n, uint64_t step,
                      const sim_clock *clock, size_t *next) {
    for (; *next < n && specs[*next].step <= step; ++*next) {
        sim_explode_spec *s = &specs[*next];
        if (s->never) continue;
        npsoff_explosion_def def = npsoff_explosion_default_def();
        memcpy(def.origin, s->origin, sizeof def.origin);
        def.magnitude = s->magnitude;
        npsoff_status st = npsoff_env_explode(env, &def, &s->report);
        if (st != NPSOFF_OK) {
            fprintf(stderr, "offc: --explode '%s': %s\n", s->text, npsoff_runtime_error());
            return CLI_EXIT_USAGE;
        }
        s->fired = true;
        const npsoff_explosion_report *r = &s->report;
        fprintf(stderr, "offc: explosion '%s' at t=", s->text);
        sim_clock_print(clock, stderr, s->step);
        fprintf(stderr,
                " s: polygons %zu broke, %zu bent, %zu pushed, %zu refused; shards %zu made, %zu pushed\n",
                r->broke, r->bent, r->pushed, r->refused, r->shards_made, r->shards_pushed);
    }
    return CLI_EXIT_OK;
}

static void json_number(double v) { cli_json_number(stdout, v + 0.0); }

void sim_explode_json(const sim_explode_spec *specs, size_t n, const sim_clock *clock) {
    fputs(",\n\"explosions\":[", stdout);
    for (size_t i = 0; i < n; i++) {
        const sim_explode_spec *s = &specs[i];
        const npsoff_explosion_report *r = &s->report;
        fputs(i ? ",{\"origin\":[" : "{\"origin\":[", stdout);
        for (int k = 0; k < 3; k++) {
            if (k) putchar(',');
            json_number(s->origin[k]);
        }
        fputs("],\"magnitude\":", stdout);
        json_number(s->magnitude);
        fputs(",\"t\":", stdout);
        json_number(s->time);
        fputs(",\"fired_at\":", stdout);
        if (s->fired)
            sim_clock_print(clock, stdout, s->step);
        else
            fputs("null", stdout);
        printf(",\"broke\":%zu,\"bent\":%zu,\"pushed\":%zu,\"refused\":%zu,\"shards_made\":%zu,\"shards_"
               "pushed\":%zu}",
               r->broke, r->bent, r->pushed, r->refused, r->shards_made, r->shards_pushed);
    }
    putchar(']');
}
