/* sim_control.c - `offc sim --control NAME.rot=R,Y,P | NAME.trans=X,Y,Z [@TIME]`: reading the
 * option, finding the control once the objects are loaded, warning about values the control
 * clamps, and applying the schedule step by step.  Rotations are in degrees (roll, yaw, pitch),
 * like the orientations sim prints; translations in metres. */
#ifndef _POSIX_C_SOURCE /* the Makefile defines it; a bare compiler command may not */
#define _POSIX_C_SOURCE 200809L
#endif

#include "sim_control.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "exitcodes.h"
#include "options.h"
#include "render.h"
#include "sim_time.h"
#include "suggest.h"

/* pi / 180 rounded once, as the compiler converts a file's degrees (compiler/units.c): 20
 * degrees given here is then the very double a file's 20 degrees became, not one ulp past it. */
#define RAD_PER_DEG (3.14159265358979323846 / 180.0)

static const char *const field_names[] = {"rot", "trans"};
#define COUNT(a) (sizeof(a) / sizeof((a)[0]))

static const char more_info[] = "Try 'offc sim --help' for more information.\n";

static int usage(const char *text, const char *what) {
    fprintf(stderr, "offc: --control '%s': %s\n%s", text, what, more_info);
    return CLI_EXIT_USAGE;
}

int sim_control_parse(const char *text, size_t order, sim_control_spec *s) {
    memset(s, 0, sizeof *s);
    s->text = text;
    s->order = order;
    const char *eq = strchr(text, '=');
    const char *dot = NULL;
    for (const char *p = text; eq && p < eq; p++)
        if (*p == '.') dot = p;
    if (!eq || !dot || dot == text || dot + 1 == eq)
        return usage(text, "expected NAME.rot=ROLL,YAW,PITCH (degrees) or NAME.trans=X,Y,Z (metres), "
                           "optionally followed by @TIME (seconds)");
    size_t nname = (size_t)(dot - text), nfield = (size_t)(eq - dot - 1);
    if (nname >= sizeof s->control) return usage(text, "the control's name is too long");
    memcpy(s->control, text, nname);
    s->control[nname] = '\0';
    int f = -1;
    for (size_t i = 0; i < COUNT(field_names); i++)
        if (nfield == strlen(field_names[i]) && strncmp(dot + 1, field_names[i], nfield) == 0) f = (int)i;
    if (f < 0) {
        char field[32];
        snprintf(field, sizeof field, "%.*s", (int)(nfield < sizeof field ? nfield : sizeof field - 1),
                 dot + 1);
        const char *guess = cli_suggest(field, field_names, COUNT(field_names));
        fprintf(stderr, "offc: --control '%s': unknown field '%s'", text, field);
        if (guess)
            fprintf(stderr, "; did you mean '%s'?", guess);
        else
            fputs(" (rot or trans)", stderr);
        fprintf(stderr, "\n%s", more_info);
        return CLI_EXIT_USAGE;
    }
    s->field = (sim_control_field)f;
    const char *value = eq + 1, *at = strchr(value, '@'), *end = at ? at : value + strlen(value);
    if (!cli_parse_vec3(value, end, s->value))
        return usage(text, s->field == SIM_CONTROL_ROT
                               ? "rot takes three finite numbers ROLL,YAW,PITCH (degrees)"
                               : "trans takes three finite numbers X,Y,Z (metres)");
    if (at && (!cli_parse_number(at + 1, NULL, &s->time) || !(s->time >= 0)))
        return usage(text, "@TIME takes a finite number of seconds >= 0");
    s->time += 0.0; /* -0 is 0 */
    return CLI_EXIT_OK;
}

/* ---- finding the controls ---- */

static bool find_control(const npsoff_env *env, npsoff_object_id obj, const char *name, void *out) {
    npsoff_control_id c = npsoff_object_find_control(env, obj, name);
    if (npsoff_control_is_null(c)) return false;
    *(npsoff_control_id *)out = c;
    return true;
}

static size_t control_names(const npsoff_env *env, npsoff_object_id obj, const char **names, size_t cap) {
    size_t n = 0;
    for (npsoff_control_id c = npsoff_object_next_control(env, obj, NPSOFF_NULL_CONTROL);
         !npsoff_control_is_null(c) && n < cap; c = npsoff_object_next_control(env, obj, c)) {
        const char *name = npsoff_control_name(env, c);
        if (name && name[0]) names[n++] = name;
    }
    return n;
}

static const sim_lookup controls = {"--control", "control", "CONTROL", find_control, control_names};

static int find(const npsoff_env *env, const sim_control_object *objects, size_t nobjects,
                sim_control_spec *s) {
    size_t owner;
    int rc = sim_find_named(env, objects, nobjects, &controls, s->text, s->control, &s->id, &owner);
    if (rc == CLI_EXIT_OK) s->object = objects[owner].label;
    return rc;
}

/* The value in SI (radians for a rotation). */
static void si_value(const sim_control_spec *s, double out[3]) {
    for (int k = 0; k < 3; k++)
        out[k] = s->field == SIM_CONTROL_ROT ? s->value[k] * RAD_PER_DEG : s->value[k];
}

/* Three numbers for a person: degrees back from radians are rarely round (20 degrees is
 * 19.999999999999996), so 12 significant digits. */
static void triple(const double v[3], double scale) {
    for (int k = 0; k < 3; k++)
        fprintf(stderr, k ? ",%.12g" : "%.12g", v[k] * scale + 0.0);
}

/* A value the control clamps is applied clamped: say what, since the user asked otherwise. */
static void warn_range(const npsoff_env *env, const sim_control_spec *s) {
    npsoff_control_def def;
    if (npsoff_control_get_def(env, s->id, &def) != NPSOFF_OK) return;
    bool rot = s->field == SIM_CONTROL_ROT;
    const double *lo = rot ? def.rotation_lower : def.translation_lower;
    const double *hi = rot ? def.rotation_upper : def.translation_upper;
    double v[3], applied[3];
    si_value(s, v);
    bool outside = false;
    for (int k = 0; k < 3; k++) {
        applied[k] = v[k] < lo[k] ? lo[k] : v[k] > hi[k] ? hi[k] : v[k];
        outside |= applied[k] != v[k];
    }
    if (!outside) return;
    double scale = rot ? 1 / RAD_PER_DEG : 1;
    fprintf(stderr, "offc: warning: --control '%s': outside the control's %s range ", s->text,
            rot ? "rotation" : "translation");
    triple(lo, scale);
    fputs(" to ", stderr);
    triple(hi, scale);
    fputs(rot ? " degrees; it applies " : " m; it applies ", stderr);
    triple(applied, scale);
    fputc('\n', stderr);
}

/* The first step that starts at or after the time. */
static uint64_t first_step(double time, double dt) {
    double k = sim_steps_in(time, dt);
    return k >= 18446744073709549568.0 ? UINT64_MAX : (uint64_t)k;
}

static int by_step(const void *a, const void *b) {
    const sim_control_spec *x = a, *y = b;
    if (x->step != y->step) return x->step < y->step ? -1 : 1;
    return x->order < y->order ? -1 : x->order > y->order;
}

int sim_control_resolve(npsoff_env *env, const sim_control_object *objects, size_t nobjects,
                        sim_control_spec *specs, size_t n, const sim_clock *clock, uint64_t steps) {
    for (size_t i = 0; i < n; i++) {
        sim_control_spec *s = &specs[i];
        int rc = find(env, objects, nobjects, s);
        if (rc != CLI_EXIT_OK) return rc;
        warn_range(env, s);
        s->step = first_step(s->time, clock->dt);
        s->never = s->step >= steps;
        if (s->never) {
            fprintf(stderr, "offc: warning: --control '%s': the run's last step starts at ", s->text);
            sim_clock_print(clock, stderr, steps - 1);
            fputs(" s, before ", stderr);
            cli_json_number(stderr, s->time);
            fputs(" s; it is never applied\n", stderr);
        }
    }
    if (n > 1) qsort(specs, n, sizeof *specs, by_step);
    return CLI_EXIT_OK;
}

int sim_control_apply(npsoff_env *env, const sim_control_spec *specs, size_t n, uint64_t step, size_t *next) {
    for (; *next < n && specs[*next].step <= step; ++*next) {
        const sim_control_spec *s = &specs[*next];
        if (s->never) continue;
        double v[3];
        si_value(s, v);
        npsoff_status st = s->field == SIM_CONTROL_ROT ? npsoff_control_set_pose(env, s->id, NULL, v, NULL)
                                                       : npsoff_control_set_pose(env, s->id, v, NULL, NULL);
        if (st != NPSOFF_OK) {
            fprintf(stderr, "offc: --control '%s': %s\n", s->text, npsoff_runtime_error());
            return CLI_EXIT_USAGE;
        }
    }
    return CLI_EXIT_OK;
}

static void json_number(double v) { cli_json_number(stdout, v + 0.0); }

void sim_control_json(const sim_control_spec *specs, size_t n, const sim_clock *clock) {
    fputs(",\n\"controls\":[", stdout);
    for (size_t i = 0; i < n; i++) {
        const sim_control_spec *s = &specs[i];
        const char *slash = strchr(s->control, '/');
        fputs(i ? ",{\"object\":" : "{\"object\":", stdout);
        cli_json_string(stdout, s->object ? s->object : "");
        fputs(",\"control\":", stdout);
        cli_json_string(stdout, slash ? slash + 1 : s->control);
        fputs(s->field == SIM_CONTROL_ROT ? ",\"rotation_deg\":[" : ",\"translation\":[", stdout);
        for (int k = 0; k < 3; k++) {
            if (k) putchar(',');
            json_number(s->value[k]);
        }
        fputs("],\"t\":", stdout);
        json_number(s->time);
        fputs(",\"applied_at\":", stdout);
        if (s->never)
            fputs("null", stdout);
        else
            sim_clock_print(clock, stdout, s->step);
        putchar('}');
    }
    putchar(']');
}
