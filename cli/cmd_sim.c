/* cmd_sim.c - `offc sim`: load objects into one runtime environment (runtime/), step it and
 * print samples of every object's state; this file only reads options, reports and prints. */
#ifndef _POSIX_C_SOURCE /* the Makefile defines it; a bare compiler command may not */
#define _POSIX_C_SOURCE 200809L
#endif

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "commands.h"
#include "exitcodes.h"
#include "input.h"
#include "options.h"
#include "sim_time.h"
#include "npsoff/compiler.h"
#include "npsoff/offb.h"
#include "npsoff/runtime.h"
#include "npsoff/trace.h"
#include "render.h"
#include "sim_budget.h"
#include "sim_control.h"
#include "sim_contact.h"
#include "sim_dis.h"
#include "sim_explode.h"
#include "sim_globals.h"
#include "sim_script.h"
#include "sim_stop.h"
#include "suggest.h"

/* The help is longer than the 4095 characters C guarantees a literal may be (-Woverlength-
 * strings, part of -Wpedantic); every compiler offc builds with takes far longer ones. */
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Woverlength-strings"
const char cmd_sim_usage[] =
    "usage: offc sim [options] FILE...\n"
    "\n"
    "Load every FILE into one simulation environment, step it and print samples of each\n"
    "object's state on standard output, in SI units.  A FILE is NPSOFF text (compiled first:\n"
    "its diagnostics are printed as 'offc lint' prints them, and a file with errors stops the\n"
    "run before it starts) or a binary .offb (known by its content, whatever its name).  Each\n"
    "object brings its local forces and its global forces.  A global force acts on every\n"
    "object, so one name is one force: files that define a global force of one name alike\n"
    "share it, and files that define it otherwise are refused, naming both files and what\n"
    "differs.  Gravities of different names add (a warning says so).  '-' is standard input.\n"
    "\n"
    "Options:\n"
    "  --duration=S      seconds to simulate, > 0 (default 10): ceil(S/dt) steps of dt; when S\n"
    "                    is not a whole number of steps the run ends after it (a warning\n"
    "                    says when)\n"
    "  --dt=S            the time step in seconds, > 0 and at most S (default 0.01)\n"
    "  --every=N         print a sample every N steps (default 10); time 0 and the last\n"
    "                    step are always printed\n"
    "  --integrator=NAME rk4 (default), semi-implicit, or paper (its modified Euler)\n"
    "  --gravity=G       replace the files' gravity by G m/s^2 along -Y (G >= 0; 0 removes\n"
    "                    gravity).  The files' gravities are then never added, so they\n"
    "                    cannot conflict.  Without it the files' own global forces act, on\n"
    "                    every object; with no file bringing gravity, nothing falls.\n"
    "  --set=FORCE.FIELD=VALUE\n"
    "                    change a local force before the run.  FIELD is magnitude (N),\n"
    "                    origin (x,y,z: m, object frame), direction (x,y,z: object frame, a\n"
    "                    unit vector within 1e-4, as in a file) or asleep (yes or no, as in a\n"
    "                    file; true or false also).  FORCE may be OBJECT/FORCE, and must be\n"
    "                    when several objects have a force of that name.  The force still\n"
    "                    clamps what it applies to its constraints (a warning says so).  On\n"
    "                    a force a mapping drives, the value set is the force's neutral: a\n"
    "                    matrix mapping adds its change to it, but key poses replace it, so\n"
    "                    magnitude, origin or direction set on a keyed force has no effect (a\n"
    "                    warning says so).  Repeatable; applied in order.\n"
    "  --control=NAME.rot=ROLL,YAW,PITCH[@TIME]\n"
    "  --control=NAME.trans=X,Y,Z[@TIME]\n"
    "                    move a control (defcontrol) of an object: its rotation in degrees\n"
    "                    (about X, Y, Z, like the printed orientation) or its translation in\n"
    "                    metres, absolute, in the object frame.  Its mappings change their\n"
    "                    forces.  Applied before the first step that starts at or after TIME\n"
    "                    seconds (default 0: from the start); several make a schedule.  NAME\n"
    "                    may be OBJECT/NAME, and must be when several objects have a control\n"
    "                    of that name.  A value outside the control's range is applied\n"
    "                    clamped (a warning says so).  Repeatable.\n"
    "  --explode=X,Y,Z,MAGNITUDE[@TIME]\n"
    "                    fire an explosion at X,Y,Z (world frame, metres) of MAGNITUDE\n"
    "                    newtons (the pressure at 1 m, face on, in N/m^2), lasting 0.1 s,\n"
    "                    before the first step that starts at or after TIME seconds\n"
    "                    (default 0).  Polygons at or above their break threshold break into\n"
    "                    shards, those at or above their bend threshold bend, the others are\n"
    "                    pushed; stderr (and the JSON document) says how many of each.\n"
    "                    Repeatable.\n"
    "  --script=FILE     replay a drive script (docs/drive-script.md): the Mover Tool's record of\n"
    "                    a test drive, or one written by hand.  Its dt, integrator, gravity and\n"
    "                    length are the run's (--dt, --integrator, --gravity or --duration that\n"
    "                    say otherwise are refused); the FILEs are its objects, in its order,\n"
    "                    each the file the drive began from (its CRC-32); its events (control\n"
    "                    moves, explosions, edits, velocities set, pushes) are applied at their\n"
    "                    steps, before each step's sample.  The states are the drive's, bit for\n"
    "                    bit.  Not with --control or --explode (put them in the script).\n"
    "  --ground[=Y]      add a static ground plane at height Y m (default 0; '--ground Y'\n"
    "                    when Y is a number), of elasticity 1 and friction 1, that objects\n"
    "                    with a collision_shape land, rest and slide on; it is not sampled\n"
    "  --no-collisions   turn contact off: nothing collides, whatever the files' shapes\n"
    "  --contacts=FILE   write each contact's begin (at its time of impact) and end to FILE\n"
    "                    ('-': standard error) as CSV (t,event,a,b,x,y,z,nx,ny,nz,impulse,\n"
    "                    speed,separation; SI, the normal from a towards b) or, with\n"
    "                    --format=json, a JSON document; persisting contacts are not written\n"
    "  --format=FORMAT   csv (default: a header row, then one row per object per sample) or\n"
    "                    json (one document: the run's settings, objects, global forces,\n"
    "                    samples and frozen objects)\n"
    "  --max-output=SIZE refuse a run whose samples could print more than SIZE bytes: a\n"
    "                    number, optionally with K, M, G or T (2^10 .. 2^40), or none\n"
    "                    (default 1G).  The bound is samples x objects x the longest row\n"
    "                    each object's can be (every number at its longest, 24 characters);\n"
    "                    the message gives it and the SIZE that allows it.\n"
    "  --dis=ADDR:PORT   publish the objects over DIS (IEEE 1278.1, version 7; docs/dis.md)\n"
    "                    to a unicast host, a broadcast address (255.255.255.255 or one\n"
    "                    ending in .255) or a multicast group (224.0.0.0 to 239.255.255.255);\n"
    "                    PORT defaults to 3000.  Each object is an entity of the file's\n"
    "                    dis_entity_type, marked with its name; an Entity State PDU goes out\n"
    "                    when the receivers' dead reckoning would pass 1 m or 3 degrees, or\n"
    "                    at the 5 s heartbeat.  With broadcast or multicast the run also\n"
    "                    hears the others: Detonation PDUs within 100 m of an object fire\n"
    "                    explosions.  --explode sends a Detonation PDU too.\n"
    "  --dis-site=N, --dis-app=N\n"
    "                    the site and application numbers of the entities (1 to 65534;\n"
    "                    default 1 and 1)\n"
    "  --exercise=N      the DIS exercise (1 to 255, default 1)\n"
    "  --origin=LAT,LON,ALT\n"
    "                    where the world frame's origin is on the earth: degrees of WGS-84\n"
    "                    latitude and longitude, metres above the ellipsoid (default 0,0,0);\n"
    "                    X points north, Y up, Z east\n"
    "  --realtime        run at the wall clock's pace, with absolute timestamps; otherwise\n"
    "                    as fast as it runs, with timestamps from simulated time\n"
    "  --dis-dr=NAME     the dead reckoning the PDUs ask for: static, fpw, rpw, rvw (default),\n"
    "                    fvw, fpb, rpb, rvb, fvb\n"
    "  --dis-threshold=M, --dis-orientation-threshold=DEG, --dis-heartbeat=S\n"
    "                    when an Entity State PDU goes out: the receivers' dead reckoning\n"
    "                    off by M metres (default 1) or DEG degrees (default 3), or S seconds\n"
    "                    since the last (default: the entity type's heartbeat, 5 s)\n"
    "  --dis-ttl=N       the multicast time to live (default 1: the local network)\n"
    "  --dis-interface=ADDR\n"
    "                    the local IPv4 address multicast goes out of and is joined on\n"
    "  --dis-aoi=CELL[,COLUMNS[,RADIUS]]\n"
    "                    NPSNET-style areas of interest: the world's X-Z plane is cut into\n"
    "                    cells of CELL metres, each a multicast group from --dis's group on\n"
    "                    (row x COLUMNS + column; COLUMNS default 16, rows and columns\n"
    "                    wrapping); each object sends to its cell's group, and the run hears\n"
    "                    the cells within RADIUS (0 or 1, default 1) of its objects.  Every\n"
    "                    program of the exercise must give the same group, CELL, COLUMNS and\n"
    "                    --origin\n"
    "  --color=WHEN      colour the diagnostics: auto (default), always, never\n"
    "  -h, --help        show this help\n"
    "\n"
    "Columns: t (s), object, x y z (m: the world position of the object's origin), roll yaw\n"
    "pitch (degrees: rotations about X, Y, Z), vx vy vz (m/s, world frame), wx wy wz (rad/s,\n"
    "object frame).  The velocities are the centre of mass's, as the runtime keeps them (the\n"
    "file's 'linear' and 'angular').  An object is named by its defphysics name, else by its\n"
    "file's name without the extension (a second object of one name gets '#2').  Numbers are\n"
    "printed in the shortest form that reads back to the same double; the output is\n"
    "deterministic.\n"
    "\n"
    "Times: the sample after step k is at k x dt, worked out in decimal from dt's shortest\n"
    "form, so 1000 steps of 0.03 print 29.99, not 29.990000000000002 (each step is the double\n"
    "nearest dt; the two differ beyond the digits a double holds).  When dt has more than 19\n"
    "decimals, or k times its digits passes 2^64, the double k x dt is printed, shortest.\n"
    "The times in messages and in the JSON document follow the same rule.\n"
    "\n"
    "An object whose state becomes non-finite is frozen at its last finite state: stderr\n"
    "says when, and it is sampled as it stands.\n"
    "\n"
    "SIGINT (Ctrl-C) or SIGTERM, once the run has begun, stops it after the step under way:\n"
    "that step's sample is printed, the output ends whole (a JSON document is closed, with\n"
    "\"stopped\": the signal, the step and its time), the --contacts file is closed with the\n"
    "events so far, and a line on stderr says where it stopped.  A second one of the kind ends\n"
    "offc at once, as without.\n"
    "\n"
    "Exit status: 0 the run completed, 1 a file has errors, its global forces conflict with\n"
    "another file's, or an object froze, 2 a usage error (an output past --max-output too) or\n"
    "a file that could not be read or written, 130 (SIGINT) or 143 (SIGTERM) a run stopped by\n"
    "that signal (over 1; 2 wins over it).\n";
#pragma GCC diagnostic pop

static const char *const option_names[] = {"--duration",
                                           "--dt",
                                           "--every",
                                           "--integrator",
                                           "--gravity",
                                           "--set",
                                           "--format",
                                           "--color",
                                           "--help",
                                           "--control",
                                           "--explode",
                                           "--max-output",
                                           "--dis",
                                           "--dis-site",
                                           "--dis-app",
                                           "--exercise",
                                           "--origin",
                                           "--realtime",
                                           "--dis-dr",
                                           "--dis-ttl",
                                           "--dis-interface",
                                           "--dis-threshold",
                                           "--dis-orientation-threshold",
                                           "--dis-heartbeat",
                                           "--dis-aoi",
                                           "--script",

                                           "--ground",
                                           "--no-collisions",
                                           "--contacts"};
static const char *const format_names[] = {"csv", "json"};
static const char *const color_names[] = {"auto", "always", "never"};
static const char *const field_names[] = {"magnitude", "origin", "direction", "asleep"};
#define COUNT(a) (sizeof(a) / sizeof((a)[0]))

/* A run longer than this is a typo (--dt 1e-9), not a plan: it would print for hours. */
#define SIM_MAX_STEPS 100000000.0

static const double DEG_PER_RAD = 57.295779513082320876798154814105;

typedef enum sim_format { SIM_CSV = 0, SIM_JSON = 1 } sim_format;
typedef enum set_field { SET_MAGNITUDE = 0, SET_ORIGIN, SET_DIRECTION, SET_ASLEEP } set_field;

/* One --set, checked for form when the options are read; its force is found after loading. */
typedef struct set_spec {
    const char *text; /* the option's value as given, for messages */
    char force[128];  /* "FORCE" or "OBJECT/FORCE" */
    set_field field;
    double value[3]; /* magnitude in value[0]; origin and direction in all three */
    bool asleep;
} set_spec;

typedef struct sim_args {
    const char **files;
    int nfiles;
    double duration, dt, gravity;
    bool has_gravity;
    unsigned long every;
    uint64_t steps; /* ceil(duration / dt), within rounding */
    npsoff_integrator integrator;
    set_spec *sets;
    int nsets;
    sim_control_spec *controls; /* --control, in command-line order until resolved */
    size_t ncontrols;
    sim_explode_spec *explodes; /* --explode, in command-line order until scheduled */
    size_t nexplodes;
    sim_format format;
    int color;
    uint64_t max_output; /* bytes of samples allowed (--max-output) */
    npsoff_clock clock;  /* the time of each step, as printed */
    sim_dis_args dis;    /* --dis and its options (sim_dis.c) */
    const char *script;  /* --script */
    bool dt_given, duration_given, integrator_given;
    sim_contact_args contact; /* --ground, --no-collisions, --contacts (sim_contact.c) */
} sim_args;

/* One loaded object: its handle, its name in the output and the file it came from. */
typedef struct sim_object {
    npsoff_object_id id;
    const char *label; /* owned by the run's labels */
    const char *source;
    bool frozen;
} sim_object;

typedef struct sim_run {
    sim_args args;
    npsoff_env *env;
    sim_object *objects;
    size_t nobjects;
    npsoff_labels *labels; /* every object's label, unique */
    sim_globals globals;   /* which file brought each global force */
    cli_input *inputs;     /* one per file, open while the environment may point into them */
    sim_dis *dis;          /* the DIS session with --dis, else NULL */
    sim_script script;     /* --script */
    sim_contact contact;   /* the ground and the contact events */
    sim_contact_name *contact_names;
} sim_run;

/* ---- options ---- */

static int usage(const char *fmt, const char *arg) {
    fputs("offc: ", stderr);
    fprintf(stderr, fmt, arg);
    fputs("\nTry 'offc sim --help' for more information.\n", stderr);
    return CLI_EXIT_USAGE;
}

/* A direction off unit length by more than this is an error, as it is in a file: the
 * compiler's bad-direction rule (compiler/check.c, UNIT_TOL; formats/npsoff.md section 8). */
#define SIM_UNIT_TOL 1e-4

/* --set F.direction as a file's force_direction: a unit vector, never normalised silently,
 * since direction times magnitude is the force.  The message says what the unit vector is. */
static int check_unit(const set_spec *s) {
    const double *v = s->value;
    double m = fmax(fabs(v[0]), fmax(fabs(v[1]), fabs(v[2])));
    double u[3] = {v[0] / m, v[1] / m, v[2] / m}; /* scaled, so no square overflows */
    double n = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]), len = m * n;
    if (fabs(len - 1.0) <= SIM_UNIT_TOL) return CLI_EXIT_OK;
    fprintf(stderr,
            "offc: --set '%s': direction has length %.6g; it must be a unit vector, as in a file (use "
            "%.6g,%.6g,%.6g)\n",
            s->text, len, u[0] / n + 0.0, u[1] / n + 0.0, u[2] / n + 0.0);
    fputs("Try 'offc sim --help' for more information.\n", stderr);
    return CLI_EXIT_USAGE;
}

/* "FORCE.FIELD=VALUE", checked for form; the force's name is looked up once objects exist. */
static int parse_set(const char *text, set_spec *s) {
    memset(s, 0, sizeof *s);
    s->text = text;
    const char *eq = strchr(text, '=');
    const char *dot = NULL;
    for (const char *p = text; eq && p < eq; p++)
        if (*p == '.') dot = p;
    if (!eq || !dot || dot == text || dot + 1 == eq)
        return usage("--set '%s' is not FORCE.FIELD=VALUE (FIELD: magnitude, origin, direction or asleep)",
                     text);
    size_t nforce = (size_t)(dot - text), nfield = (size_t)(eq - dot - 1);
    char field[32];
    if (nforce >= sizeof s->force) return usage("--set '%s': the force's name is too long", text);
    memcpy(s->force, text, nforce);
    s->force[nforce] = '\0';
    snprintf(field, sizeof field, "%.*s", (int)(nfield < sizeof field ? nfield : sizeof field - 1), dot + 1);
    int f = -1;
    for (size_t i = 0; i < COUNT(field_names); i++)
        if (nfield == strlen(field_names[i]) && strncmp(dot + 1, field_names[i], nfield) == 0) f = (int)i;
    if (f < 0) {
        const char *guess = cli_suggest(field, field_names, COUNT(field_names));
        fprintf(stderr, "offc: --set '%s': unknown field '%s'", text, field);
        if (guess)
            fprintf(stderr, "; did you mean '%s'?", guess);
        else
            fputs(" (magnitude, origin, direction or asleep)", stderr);
        fputs("\nTry 'offc sim --help' for more information.\n", stderr);
        return CLI_EXIT_USAGE;
    }
    s->field = (set_field)f;
    const char *value = eq + 1;
    switch (s->field) {
    case SET_MAGNITUDE:
        if (!cli_parse_number(value, NULL, &s->value[0]))
            return usage("--set '%s': magnitude takes a finite number of newtons", text);
        break;
    case SET_ORIGIN:
        if (!cli_parse_vec3(value, NULL, s->value))
            return usage("--set '%s': origin takes three finite numbers x,y,z (metres, object frame)", text);
        break;
    case SET_DIRECTION:
        if (!cli_parse_vec3(value, NULL, s->value) ||
            (s->value[0] == 0 && s->value[1] == 0 && s->value[2] == 0))
            return usage(
                "--set '%s': direction takes three finite numbers x,y,z, not all zero (object frame)", text);
        return check_unit(s);
    case SET_ASLEEP:
        /* The file's words (formats/npsoff.md: asleep yes / asleep no), and true or false. */
        if (strcmp(value, "yes") == 0 || strcmp(value, "true") == 0)
            s->asleep = true;
        else if (strcmp(value, "no") == 0 || strcmp(value, "false") == 0)
            s->asleep = false;
        else
            return usage("--set '%s': asleep takes yes or no (or true or false)", text);
        break;
    }
    return CLI_EXIT_OK;
}

/* A positive finite number of seconds. */
static int parse_seconds(const char *option, const char *value, double *out) {
    if (!*value) return usage("%s needs a value", option);
    double v;
    if (!cli_parse_number(value, NULL, &v) || !(v > 0)) {
        fprintf(stderr, "offc: %s takes a finite number of seconds > 0, not '%s'\n", option, value);
        fputs("Try 'offc sim --help' for more information.\n", stderr);
        return CLI_EXIT_USAGE;
    }
    *out = v;
    return CLI_EXIT_OK;
}

/* --script: the script's settings are the run's; an option that says otherwise is refused,
 * for a replay with other settings is another drive. */
static int script_settings(sim_args *a, sim_script *sc) {
    int rc = sim_script_load(sc, a->script);
    if (rc != CLI_EXIT_OK) return rc;
    const npsoff_script *s = &sc->script;
    if (a->ncontrols || a->nexplodes)
        return usage("%s",
                     "--control and --explode cannot go with --script: put the control moves and explosions "
                     "in the script (docs/drive-script.md)");
    if (a->dt_given && a->dt != s->dt) {
        fputs("offc: --dt ", stderr);
        cli_json_number(stderr, a->dt);
        fputs(" differs from the script's dt ", stderr);
        cli_json_number(stderr, s->dt);
        fprintf(stderr, " (%s:%u): a replay takes the script's settings\n", a->script, s->dt_line);
        fputs("Try 'offc sim --help' for more information.\n", stderr);
        return CLI_EXIT_USAGE;
    }
    if (a->integrator_given && a->integrator != s->integrator) {
        fprintf(stderr,
                "offc: --integrator %s differs from the script's integrator %s (%s:%u): a replay takes the "
                "script's settings\nTry 'offc sim --help' for more information.\n",
                npsoff_integrator_name(a->integrator), npsoff_integrator_name(s->integrator), a->script,
                s->integrator_line ? s->integrator_line : s->dt_line);
        return CLI_EXIT_USAGE;
    }
    bool script_gravity = s->gravity_mode == NPSOFF_SCRIPT_GRAVITY_VALUE;
    if (a->has_gravity && (!script_gravity || a->gravity != s->gravity)) {
        fputs("offc: --gravity ", stderr);
        cli_json_number(stderr, a->gravity);
        fputs(" differs from the script's gravity ", stderr);
        if (script_gravity)
            cli_json_number(stderr, s->gravity);
        else
            fputs("files", stderr);
        fprintf(stderr,
                " (%s:%u): a replay takes the script's settings\nTry 'offc sim --help' for more "
                "information.\n",
                a->script, s->gravity_line ? s->gravity_line : s->dt_line);
        return CLI_EXIT_USAGE;
    }
    npsoff_clock clock;
    npsoff_clock_init(&clock, s->dt);
    char end[NPSOFF_TIME_CHARS];
    npsoff_clock_format(&clock, s->steps, end);
    double duration = strtod(end, NULL);
    if (a->duration_given && sim_steps_in(a->duration, s->dt) != (double)s->steps) {
        fputs("offc: --duration ", stderr);
        cli_json_number(stderr, a->duration);
        fprintf(stderr,
                " s is not the script's %llu steps, %s s (%s:%u): a replay runs the whole drive\nTry "
                "'offc sim --help' for more information.\n",
                (unsigned long long)s->steps, end, a->script, s->steps_line);
        return CLI_EXIT_USAGE;
    }
    a->dt = s->dt;
    a->integrator = s->integrator;
    a->has_gravity = script_gravity;
    a->gravity = script_gravity ? s->gravity : 0;
    a->duration = duration;
    return CLI_EXIT_OK;
}

static int parse_args(int argc, char **argv, sim_args *a, sim_script *sc) {
    bool options_done = false;
    memset(a, 0, sizeof *a);
    a->duration = 10.0;
    a->dt = 0.01;
    a->every = 10;
    a->integrator = NPSOFF_INTEGRATOR_RK4;
    a->max_output = SIM_MAX_OUTPUT_DEFAULT;
    sim_dis_args_init(&a->dis, "sim");
    a->files = (const char **)argv; /* the files are gathered at the front of argv */
    a->sets = malloc((size_t)argc * sizeof *a->sets);
    a->controls = malloc((size_t)argc * sizeof *a->controls);
    a->explodes = malloc((size_t)argc * sizeof *a->explodes);
    if (!a->sets || !a->controls || !a->explodes) {
        fputs("offc: out of memory\n", stderr);
        return CLI_EXIT_USAGE;
    }
    for (int i = 1; i < argc; i++) {
        char *arg = argv[i], *value;
        int rc = CLI_EXIT_OK;
        if (options_done || arg[0] != '-' || arg[1] == '\0') {
            a->files[a->nfiles++] = arg;
        } else if (strcmp(arg, "--") == 0) {
            options_done = true;
        } else if ((value = cli_option_value(argc, argv, &i, "--duration")) != NULL) {
            rc = parse_seconds("--duration", value, &a->duration);
            a->duration_given = true;
        } else if ((value = cli_option_value(argc, argv, &i, "--dt")) != NULL) {
            rc = parse_seconds("--dt", value, &a->dt);
            a->dt_given = true;
        } else if ((value = cli_option_value(argc, argv, &i, "--every")) != NULL) {
            if (!*value) return usage("%s needs a value", "--every");
            char *end;
            errno = 0;
            unsigned long n = strtoul(value, &end, 10);
            if (value[0] < '0' || value[0] > '9' || *end != '\0' || errno == ERANGE || n == 0 ||
                (double)n > SIM_MAX_STEPS)
                return usage("--every takes a whole number of steps >= 1, not '%s'", value);
            a->every = n;
        } else if ((value = cli_option_value(argc, argv, &i, "--gravity")) != NULL) {
            if (!*value) return usage("%s needs a value", "--gravity");
            if (!cli_parse_number(value, NULL, &a->gravity) || !(a->gravity >= 0))
                return usage("--gravity takes a finite number of m/s^2 >= 0 (0 removes gravity), not '%s'",
                             value);
            a->gravity += 0.0; /* -0 is 0 */
            a->has_gravity = true;
        } else if ((value = cli_option_value(argc, argv, &i, "--integrator")) != NULL) {
            if (!*value) return usage("%s needs a value", "--integrator");
            npsoff_integrator in = NPSOFF_INTEGRATOR_RK4;
            if (npsoff_integrator_parse(value, &in) != NPSOFF_OK) {
                /* The runtime's own names, so a new integrator is suggested without a change here. */
                const char *names[NPSOFF_INTEGRATOR_COUNT];
                for (int k = 0; k < NPSOFF_INTEGRATOR_COUNT; k++)
                    names[k] = npsoff_integrator_name((npsoff_integrator)k);
                int k = cli_option_choose("sim", "integrator", value, names, COUNT(names));
                if (k < 0) return CLI_EXIT_USAGE;
                in = (npsoff_integrator)k;
            }
            a->integrator = in;
            a->integrator_given = true;
        } else if ((value = cli_option_value(argc, argv, &i, "--set")) != NULL) {
            if (!*value) return usage("%s needs FORCE.FIELD=VALUE", "--set");
            rc = parse_set(value, &a->sets[a->nsets]);
            if (rc == CLI_EXIT_OK) a->nsets++;
        } else if ((value = cli_option_value(argc, argv, &i, "--control")) != NULL) {
            if (!*value) return usage("%s needs NAME.rot=ROLL,YAW,PITCH or NAME.trans=X,Y,Z", "--control");
            rc = sim_control_parse(value, a->ncontrols, &a->controls[a->ncontrols]);
            if (rc == CLI_EXIT_OK) a->ncontrols++;
        } else if ((value = cli_option_value(argc, argv, &i, "--explode")) != NULL) {
            if (!*value) return usage("%s needs X,Y,Z,MAGNITUDE", "--explode");
            rc = sim_explode_parse(value, a->nexplodes, &a->explodes[a->nexplodes]);
            if (rc == CLI_EXIT_OK) a->nexplodes++;
        } else if ((value = cli_option_value(argc, argv, &i, "--script")) != NULL) {
            if (!*value) return usage("%s needs a FILE", "--script");
            a->script = value;
        } else if ((value = cli_option_value(argc, argv, &i, "--format")) != NULL) {
            int f = cli_option_choose("sim", "format", value, format_names, COUNT(format_names));
            if (f < 0) return CLI_EXIT_USAGE;
            a->format = (sim_format)f;
        } else if ((value = cli_option_value(argc, argv, &i, "--max-output")) != NULL) {
            if (!*value) return usage("%s needs a SIZE", "--max-output");
            if (!sim_parse_size(value, &a->max_output))
                return usage(
                    "--max-output takes a number of bytes, optionally followed by K, M, G or T, or none; "
                    "not '%s'",
                    value);
        } else if (sim_contact_option(argc, argv, &i, &a->contact, &rc)) {
            /* read by sim_contact.c; rc says how */
        } else if (sim_dis_option(argc, argv, &i, &a->dis, &rc)) {
            /* read by sim_dis.c; rc says how */
        } else if ((value = cli_option_value(argc, argv, &i, "--color")) != NULL) {
            if ((a->color = cli_option_choose("sim", "colour mode", value, color_names, COUNT(color_names))) <
                0)
                return CLI_EXIT_USAGE;
        } else {
            arg[strcspn(arg, "=")] = '\0'; /* "--durration=5" is a mistyped "--duration" */
            const char *guess = cli_suggest(arg, option_names, COUNT(option_names));
            fprintf(stderr, "offc: unknown option '%s'", arg);
            if (guess) fprintf(stderr, "; did you mean '%s'?", guess);
            fputs("\nTry 'offc sim --help' for more information.\n", stderr);
            return CLI_EXIT_USAGE;
        }
        if (rc != CLI_EXIT_OK) return rc;
    }
    if (a->nfiles == 0) return usage("%s", "'sim' needs a FILE");
    a->contact.json = a->format == SIM_JSON;
    if (a->contact.ground && a->contact.no_collisions)
        fputs("offc: warning: --ground with --no-collisions: nothing collides, so nothing meets the ground\n",
              stderr);
    if (sim_dis_check(&a->dis) != CLI_EXIT_OK) return CLI_EXIT_USAGE;
    if (cli_input_count_stdin(a->files, a->nfiles) > 1)
        return usage("%s", "'-' is given twice, but standard input can be read only once");
    if (a->script) {
        int rc = script_settings(a, sc);
        if (rc != CLI_EXIT_OK) return rc;
    }
    if (a->dt > a->duration) {
        fprintf(stderr, "offc: --dt ");
        cli_json_number(stderr, a->dt);
        fprintf(stderr, " is longer than --duration ");
        cli_json_number(stderr, a->duration);
        fputs("\nTry 'offc sim --help' for more information.\n", stderr);
        return CLI_EXIT_USAGE;
    }
    double steps = sim_steps_in(a->duration, a->dt);
    if (!(steps <= SIM_MAX_STEPS)) {
        fprintf(stderr, "offc: --duration / --dt is %.6g steps; at most %.0f are allowed\n", steps,
                SIM_MAX_STEPS);
        fputs("Try 'offc sim --help' for more information.\n", stderr);
        return CLI_EXIT_USAGE;
    }
    a->steps = (uint64_t)steps;
    npsoff_clock_init(&a->clock, a->dt);
    if (!npsoff_clock_whole(a->duration, a->dt)) {
        /* The steps stay equal (as a fixed-step integrator and --every need): the run ends
         * after the duration, and says where. */
        fputs("offc: warning: the duration, ", stderr);
        cli_json_number(stderr, a->duration);
        fputs(" s, is not a whole number of steps of ", stderr);
        cli_json_number(stderr, a->dt);
        fprintf(stderr, " s: the run takes %llu steps and ends at t=", (unsigned long long)a->steps);
        sim_clock_print(&a->clock, stderr, a->steps);
        fputs(" s\n", stderr);
    }
    return CLI_EXIT_OK;
}

/* ---- loading ---- */

/* What loading one file came to, for the exit status. */
typedef enum outcome { DONE = 0, FAILED_INPUT = 1, FAILED_IO = 2 } outcome;

static bool want_color(int when) {
    const char *no_color = getenv("NO_COLOR");
    return when == 1 || (when == 0 && isatty(fileno(stderr)) && !(no_color && no_color[0]));
}

/* Prints a file's diagnostics as lint does (without lint's summary line). */
static void report(const sim_run *run, const cli_input *in, npsoff_diags *sink) {
    if (!npsoff_diags_count(sink)) return;
    cli_render_options options = {CLI_FORMAT_TEXT, false, want_color(run->args.color), true};
    cli_render r;
    size_t size;
    const void *source = cli_input_source(in, &size);
    cli_render_begin(&r, &options);
    cli_render_file(&r, in->name, sink, source, size);
    cli_render_end(&r);
}

/* With --gravity every gravity of the files goes (apply_gravity), so they are never added:
 * two files' gravities that differ cannot then refuse a run that replaces both. */
static void drop_gravity(npsoff_ir *ir) {
    size_t kept = 0;
    for (size_t i = 0; i < ir->nglobal_forces; i++)
        if (ir->global_forces[i].type != NPSOFF_GRAVITY) ir->global_forces[kept++] = ir->global_forces[i];
    ir->nglobal_forces = kept;
}

/* Adds a compiled or loaded object, with its global forces unless one conflicts with a global
 * force already there (the message names both files).  Takes ir either way. */
static outcome add_object(sim_run *run, const char *path, npsoff_ir *ir, npsoff_object_id *id) {
    if (run->args.has_gravity) drop_gravity(ir);
    if (!sim_globals_check(&run->globals, run->env, ir, path)) {
        npsoff_ir_free(ir);
        return FAILED_INPUT;
    }
    npsoff_status st = npsoff_env_add_ir(run->env, ir, NPSOFF_ADD_GLOBAL_FORCES, id);
    if (st != NPSOFF_OK) {
        npsoff_ir_free(ir); /* still ours: the environment takes it only on success */
        fprintf(stderr, "offc: cannot simulate '%s': %s\n", path, npsoff_runtime_error());
        return st == NPSOFF_ERR_NOMEM ? FAILED_IO : FAILED_INPUT;
    }
    if (!sim_globals_note(&run->globals, run->env, path)) {
        fputs("offc: out of memory\n", stderr);
        return FAILED_IO;
    }
    return DONE;
}

/* Text compiled, an .offb loaded; the object goes into the environment.  A loaded .offb may
 * point into its input, which stays open until the environment is gone. */
static outcome load_input(sim_run *run, cli_input *in, npsoff_object_id *id) {
    npsoff_diags *sink = npsoff_diags_new(0);
    if (!sink) {
        fputs("offc: out of memory\n", stderr);
        return FAILED_IO;
    }
    npsoff_ir *ir = NULL;
    char why[PATH_MAX + 256];
    npsoff_status st = cli_input_compile(in, NULL, sink, &ir, why, sizeof why);
    report(run, in, sink);
    npsoff_diags_free(sink);
    if (st == NPSOFF_ERR_INVALID) return FAILED_INPUT; /* its errors were just printed */
    if (st != NPSOFF_OK) {
        if (st == NPSOFF_ERR_IO)
            fprintf(stderr, "offc: %s\n", why);
        else
            fprintf(stderr, "offc: cannot read '%s': %s\n", in->name, npsoff_status_string(st));
        return FAILED_IO;
    }
    return add_object(run, in->name, ir, id);
}

/* The object's name in the output (npsoff_labels_take_object: its defphysics name, else its
 * file's stem; "#2" and on for later objects of a name already taken), the same labels the
 * Mover Tool's exports use. */
static const char *make_label(sim_run *run, npsoff_object_id id, const char *path) {
    return npsoff_labels_take_object(run->labels, run->env, id, path);
}

static int load_all(sim_run *run) {
    int worst = CLI_EXIT_OK;
    run->objects = calloc((size_t)run->args.nfiles, sizeof *run->objects);
    run->inputs = calloc((size_t)run->args.nfiles, sizeof *run->inputs);
    if (!run->objects || !run->inputs) {
        fputs("offc: out of memory\n", stderr);
        return CLI_EXIT_USAGE;
    }
    for (int i = 0; i < run->args.nfiles; i++) {
        cli_input *in = &run->inputs[i];
        outcome o;
        npsoff_object_id id = NPSOFF_NULL_OBJECT;
        char why[PATH_MAX + 256];
        if (!cli_input_open(in, run->args.files[i], CLI_INPUT_STREAM_MAX, why, sizeof why)) {
            fprintf(stderr, "offc: %s\n", why);
            o = FAILED_IO;
        } else {
            o = load_input(run, in, &id);
        }
        const char *path = in->name;
        if (o == DONE) {
            sim_object *obj = &run->objects[run->nobjects];
            obj->id = id;
            obj->source = path;
            const npsoff_ir *ir = npsoff_object_ir(run->env, id);
            if (ir && ir->path && ir->path[0]) obj->source = ir->path;
            obj->label = make_label(run, id, path);
            if (!obj->label) {
                fputs("offc: out of memory\n", stderr);
                return CLI_EXIT_USAGE;
            }
            run->nobjects++;
        }
        if (o == FAILED_IO)
            worst = CLI_EXIT_USAGE;
        else if (o == FAILED_INPUT && worst == CLI_EXIT_OK)
            worst = CLI_EXIT_ERRORS;
    }
    return worst;
}

/* ---- the environment's set-up ---- */

/* --gravity: every gravity the files brought goes, and one of G m/s^2 along -Y comes. */
static int apply_gravity(sim_run *run) {
    if (!run->args.has_gravity) return CLI_EXIT_OK;
    npsoff_global_id g = npsoff_env_next_global(run->env, NPSOFF_NULL_GLOBAL);
    while (!npsoff_global_is_null(g)) {
        npsoff_global_id next = npsoff_env_next_global(run->env, g);
        npsoff_global_def def;
        if (npsoff_global_get_def(run->env, g, &def) == NPSOFF_OK && def.type == NPSOFF_GRAVITY &&
            npsoff_env_remove_global(run->env, g) != NPSOFF_OK) {
            fputs("offc: cannot remove the files' gravity\n", stderr);
            return CLI_EXIT_USAGE;
        }
        g = next;
    }
    if (run->args.gravity == 0) return CLI_EXIT_OK;
    npsoff_global_def def = npsoff_global_default_def();
    def.name = "gravity";
    def.type = NPSOFF_GRAVITY;
    def.direction[0] = 0, def.direction[1] = -1, def.direction[2] = 0;
    def.acceleration = run->args.gravity;
    npsoff_status st = npsoff_env_add_global(run->env, &def, NULL);
    if (st != NPSOFF_OK) {
        fprintf(stderr, "offc: cannot add gravity: %s\n", npsoff_runtime_error());
        return CLI_EXIT_USAGE;
    }
    return CLI_EXIT_OK;
}

/* The candidates for a did-you-mean: every object's label, or every force's name (on one
 * object, or on all).  The names stay owned by the environment and the run. */
static bool find_force(const npsoff_env *env, npsoff_object_id obj, const char *name, void *out) {
    npsoff_force_id f = npsoff_object_find_force(env, obj, name);
    if (npsoff_force_is_null(f)) return false;
    *(npsoff_force_id *)out = f;
    return true;
}

static size_t force_names(const npsoff_env *env, npsoff_object_id obj, const char **names, size_t cap) {
    size_t n = 0;
    for (npsoff_force_id f = npsoff_object_next_force(env, obj, NPSOFF_NULL_FORCE);
         !npsoff_force_is_null(f) && n < cap; f = npsoff_object_next_force(env, obj, f)) {
        const char *name = npsoff_force_name(env, f);
        if (name && name[0]) names[n++] = name;
    }
    return n;
}

static const sim_lookup forces = {"--set", "force", "FORCE", find_force, force_names};

static void warn_number(const char *label, double v) {
    fputs(label, stderr);
    cli_json_number(stderr, v);
}

/* A value the force clamps is applied clamped: say so, since the designer asked otherwise. */
static void warn_clamped(const sim_run *run, const set_spec *s, npsoff_force_id f) {
    npsoff_force_def def;
    double origin[3], vector[3];
    if (npsoff_force_get_def(run->env, f, &def) != NPSOFF_OK ||
        npsoff_force_applied(run->env, f, origin, vector) != NPSOFF_OK)
        return;
    if (s->field == SET_MAGNITUDE && (s->value[0] < def.magnitude_low || s->value[0] > def.magnitude_high)) {
        fprintf(stderr, "offc: warning: --set '%s': outside the force's magnitude constraints", s->text);
        warn_number(" ", def.magnitude_low);
        warn_number(" to ", def.magnitude_high);
        warn_number(" N; it applies ",
                    s->value[0] < def.magnitude_low ? def.magnitude_low : def.magnitude_high);
        fputs(" N\n", stderr);
    }
    if (s->field == SET_ORIGIN &&
        (origin[0] != s->value[0] || origin[1] != s->value[1] || origin[2] != s->value[2])) {
        fprintf(stderr, "offc: warning: --set '%s': outside the force's origin range; it applies", s->text);
        for (int k = 0; k < 3; k++)
            warn_number(k ? "," : " ", origin[k]);
        fputc('\n', stderr);
    }
}

/* The least length a force's magnitude constraints allow, whatever their sign (as the runtime
 * bounds |F| of a mapped force: runtime/control.c, length_range). */
static double least_length(double low, double high) { return low >= 0 ? low : high <= 0 ? -high : 0; }

/* A value set on a force that key poses drive: each keyed mapping replaces the force's own
 * value by its pose (formats/npsoff.md 11.2), so with one the value set has no effect, and
 * with N it enters 1 - N times.  Says so; a matrix mapping adds its change to the value set,
 * which needs no word.  Whether it warned (the clamping warning would then mislead). */
static bool warn_keyed(const sim_run *run, const set_spec *s, npsoff_object_id obj, npsoff_force_id f) {
    if (s->field == SET_ASLEEP) return false;
    const npsoff_ir *ir = npsoff_object_ir(run->env, obj);
    const char *name = npsoff_force_name(run->env, f);
    if (!ir || !name) return false;
    size_t fi = ir->nforces, nkeyed = 0, first = 0;
    for (size_t i = 0; i < ir->nforces && fi == ir->nforces; i++)
        if (ir->forces[i].name && strcmp(ir->forces[i].name, name) == 0) fi = i;
    for (size_t m = 0; m < ir->nmappings && fi < ir->nforces; m++)
        if (ir->mappings[m].force == fi && ir->mappings[m].key_axis != NPSOFF_KEY_NONE && nkeyed++ == 0)
            first = m;
    if (!nkeyed) return false;
    const char *field = field_names[s->field];
    if (nkeyed > 1) {
        fprintf(
            stderr,
            "offc: warning: --set '%s': %zu mappings give '%s' key poses; each puts its pose in place of the "
            "force's own value, so the %s set counts 1 - %zu = %lld times (formats/npsoff.md 11.2)\n",
            s->text, nkeyed, name, field, nkeyed, 1 - (long long)nkeyed);
        return true;
    }
    const npsoff_mapping *m = &ir->mappings[first];
    const char *control =
        m->control < ir->ncontrols && ir->controls[m->control].name ? ir->controls[m->control].name : "";
    fprintf(stderr,
            "offc: warning: --set '%s': mapping '%s' (control '%s') gives '%s' its origin and force vector "
            "by key poses, in place of the force's own: the %s set has no effect",
            s->text, m->name ? m->name : "", control, name, field);
    double least = least_length(ir->forces[fi].magnitude_low, ir->forces[fi].magnitude_high);
    if (s->field != SET_ORIGIN && least > 0) {
        /* Where the keys give no force, the runtime applies the least magnitude along the force's
         * own direction (runtime/control.c, rt_force_mapped). */
        fputs(", except where the keys give no force: there the least magnitude, ", stderr);
        cli_json_number(stderr, least);
        fputs(" N, acts along the force's own direction", stderr);
    }
    fputs(" (formats/npsoff.md 11.2)\n", stderr);
    return true;
}

static int apply_sets(sim_run *run, const sim_named_object *objects) {
    for (int i = 0; i < run->args.nsets; i++) {
        const set_spec *s = &run->args.sets[i];
        npsoff_force_id f = NPSOFF_NULL_FORCE;
        size_t owner;
        int rc = sim_find_named(run->env, objects, run->nobjects, &forces, s->text, s->force, &f, &owner);
        if (rc != CLI_EXIT_OK) return rc;
        npsoff_status st = NPSOFF_OK;
        switch (s->field) {
        case SET_MAGNITUDE: st = npsoff_force_set_magnitude(run->env, f, s->value[0]); break;
        case SET_ORIGIN: st = npsoff_force_set_origin(run->env, f, s->value); break;
        case SET_DIRECTION: st = npsoff_force_set_direction(run->env, f, s->value); break;
        case SET_ASLEEP:
            st = s->asleep ? npsoff_force_suspend(run->env, f) : npsoff_force_wake(run->env, f);
            break;
        }
        if (st != NPSOFF_OK) {
            fprintf(stderr, "offc: --set '%s': %s\nTry 'offc sim --help' for more information.\n", s->text,
                    npsoff_runtime_error());
            return CLI_EXIT_USAGE;
        }
        if (!warn_keyed(run, s, objects[owner].id, f)) warn_clamped(run, s, f);
    }
    return CLI_EXIT_OK;
}

/* --control: finds each control once the objects are loaded (sim_control.c). */
static int resolve_controls(sim_run *run, const sim_named_object *objects) {
    if (!run->args.ncontrols) return CLI_EXIT_OK;
    return sim_control_resolve(run->env, objects, run->nobjects, run->args.controls, run->args.ncontrols,
                               &run->args.clock, run->args.steps);
}

/* ---- output ---- */

/* -0 prints as 0: the sign of a zero says nothing about the motion. */
static void number(double v) { cli_json_number(stdout, v + 0.0); }

static void json_vec(const double v[3]) {
    putchar('[');
    for (int k = 0; k < 3; k++) {
        if (k) putchar(',');
        number(v[k]);
    }
    putchar(']');
}

/* A CSV field, quoted (RFC 4180) only when it must be. */
static void csv_field(const char *s) {
    if (!strpbrk(s, ",\"\r\n")) {
        fputs(s, stdout);
        return;
    }
    putchar('"');
    for (; *s; s++) {
        if (*s == '"') putchar('"');
        putchar(*s);
    }
    putchar('"');
}

typedef struct sample {
    double position[3], orientation[3], velocity[3], angular[3];
} sample;

static npsoff_status take_sample(const sim_run *run, const sim_object *obj, sample *s) {
    npsoff_status st = npsoff_object_get(run->env, obj->id, NPSOFF_POSITION, s->position);
    if (st == NPSOFF_OK) st = npsoff_object_get(run->env, obj->id, NPSOFF_ORIENTATION, s->orientation);
    if (st == NPSOFF_OK) st = npsoff_object_get(run->env, obj->id, NPSOFF_WORLD_LINEAR_VELOCITY, s->velocity);
    if (st == NPSOFF_OK) st = npsoff_object_get(run->env, obj->id, NPSOFF_ANGULAR_VELOCITY, s->angular);
    for (int k = 0; k < 3; k++)
        s->orientation[k] *= DEG_PER_RAD;
    return st;
}

static const char csv_header[] = "t,object,x,y,z,roll_deg,yaw_deg,pitch_deg,vx_world,vy_world,vz_world,"
                                 "wx_object,wy_object,wz_object\n";

/* What a JSON sample says besides its numbers (check_output_size counts them too). */
static const char json_object_key[] = ",\"object\":";
static const char *const json_keys[4] = {
    ",\"position\":", ",\"orientation_deg\":", ",\"velocity_world\":", ",\"angular_velocity_object\":"};

/* One row (CSV) or one element of "samples" (JSON) per object. */
static int print_samples(const sim_run *run, uint64_t step, bool first) {
    for (size_t i = 0; i < run->nobjects; i++) {
        const sim_object *obj = &run->objects[i];
        sample s;
        npsoff_status st = take_sample(run, obj, &s);
        if (st != NPSOFF_OK) {
            fprintf(stderr, "offc: cannot read the state of '%s': %s\n", obj->label, npsoff_runtime_error());
            return CLI_EXIT_USAGE;
        }
        if (run->args.format == SIM_CSV) {
            sim_clock_print(&run->args.clock, stdout, step);
            putchar(',');
            csv_field(obj->label);
            const double *vs[4] = {s.position, s.orientation, s.velocity, s.angular};
            for (int v = 0; v < 4; v++)
                for (int k = 0; k < 3; k++) {
                    putchar(',');
                    number(vs[v][k]);
                }
            putchar('\n');
        } else {
            fputs(first && i == 0 ? "\n{\"t\":" : ",\n{\"t\":", stdout);
            sim_clock_print(&run->args.clock, stdout, step);
            fputs(json_object_key, stdout);
            cli_json_string(stdout, obj->label);
            const double *vs[4] = {s.position, s.orientation, s.velocity, s.angular};
            for (int v = 0; v < 4; v++) {
                fputs(json_keys[v], stdout);
                json_vec(vs[v]);
            }
            putchar('}');
        }
    }
    return CLI_EXIT_OK;
}

/* The JSON document's head: how the run was set up, before the samples. */
static void json_head(const sim_run *run) {
    const sim_args *a = &run->args;
    fputs("{\"integrator\":", stdout);
    cli_json_string(stdout, npsoff_integrator_name(a->integrator));
    fputs(",\"dt\":", stdout);
    number(a->dt);
    fputs(",\"duration\":", stdout);
    number(a->duration);
    printf(",\"steps\":%llu,\"every\":%lu", (unsigned long long)run->args.steps, a->every);
    if (a->contact.ground) {
        fputs(",\"ground\":", stdout);
        number(a->contact.ground_y);
    }
    if (a->contact.no_collisions) fputs(",\"collisions\":false", stdout);
    fputs(",\"gravity\":", stdout);
    if (a->has_gravity)
        number(a->gravity);
    else
        fputs("null", stdout);
    fputs(
        ",\n\"units\":{\"t\":\"s\",\"position\":\"m\",\"orientation_deg\":\"deg\",\"velocity_world\":\"m/s\","
        "\"angular_velocity_object\":\"rad/s\"}",
        stdout);
    fputs(",\n\"objects\":[", stdout);
    for (size_t i = 0; i < run->nobjects; i++) {
        const sim_object *obj = &run->objects[i];
        double mass = 0;
        npsoff_object_mass(run->env, obj->id, &mass);
        fputs(i ? ",{\"name\":" : "{\"name\":", stdout);
        cli_json_string(stdout, obj->label);
        fputs(",\"source\":", stdout);
        cli_json_string(stdout, obj->source);
        fputs(",\"mass\":", stdout);
        number(mass);
        fputs(",\"forces\":[", stdout);
        bool first = true;
        for (npsoff_force_id f = npsoff_object_next_force(run->env, obj->id, NPSOFF_NULL_FORCE);
             !npsoff_force_is_null(f); f = npsoff_object_next_force(run->env, obj->id, f)) {
            const char *name = npsoff_force_name(run->env, f);
            if (!first) putchar(',');
            cli_json_string(stdout, name ? name : "");
            first = false;
        }
        fputs("]}", stdout);
    }
    fputs("],\n\"global_forces\":[", stdout);
    static const char *const gtypes[] = {"gravity", "constant", "drag"};
    bool first = true;
    for (npsoff_global_id g = npsoff_env_next_global(run->env, NPSOFF_NULL_GLOBAL); !npsoff_global_is_null(g);
         g = npsoff_env_next_global(run->env, g)) {
        npsoff_global_def def;
        if (npsoff_global_get_def(run->env, g, &def) != NPSOFF_OK) continue;
        fputs(first ? "{\"name\":" : ",{\"name\":", stdout);
        cli_json_string(stdout, def.name ? def.name : "");
        fputs(",\"type\":", stdout);
        cli_json_string(stdout, (unsigned)def.type < COUNT(gtypes) ? gtypes[def.type] : "unknown");
        if (def.type == NPSOFF_GRAVITY) {
            fputs(",\"acceleration\":", stdout);
            number(def.acceleration);
        } else if (def.type == NPSOFF_CONSTANT) {
            fputs(",\"magnitude\":", stdout);
            number(def.magnitude);
        } else {
            fputs(",\"linear_drag\":", stdout);
            number(def.linear_drag);
            fputs(",\"quadratic_drag\":", stdout);
            number(def.quadratic_drag);
        }
        if (def.type != NPSOFF_DRAG) {
            fputs(",\"direction\":", stdout);
            json_vec(def.direction);
        }
        printf(",\"asleep\":%s}", def.asleep ? "true" : "false");
        first = false;
    }
    putchar(']');
    if (a->ncontrols) sim_control_json(a->controls, a->ncontrols, &a->clock);
    fputs(",\n\"samples\":[", stdout);
}

/* ---- the output's size ---- */

/* The longest the time of any step can print. */
static uint64_t time_bound(const sim_args *a) {
    char buf[NPSOFF_TIME_CHARS];
    size_t n = npsoff_clock_format(&a->clock, a->steps, buf);
    size_t whole = strcspn(buf, ".");
    uint64_t exact = a->clock.decimals >= 0 ? whole + 1 + (uint64_t)a->clock.decimals : n;
    return exact > SIM_NUMBER_CHARS ? exact : SIM_NUMBER_CHARS;
}

/* The longest one sample of an object can print: every number at its longest, the label
 * quoted (CSV) or escaped (JSON) at its longest. */
static uint64_t row_bound(const sim_args *a, const char *label, uint64_t t) {
    uint64_t len = strlen(label), numbers = 12 * SIM_NUMBER_CHARS;
    if (a->format == SIM_CSV) return t + 1 + (2 * len + 2) + 12 + numbers + 1;
    uint64_t n = sizeof ",\n{\"t\":" - 1 + t + sizeof json_object_key - 1 + (6 * len + 2) + numbers + 1;
    for (int v = 0; v < 4; v++)
        n += strlen(json_keys[v]) + 4; /* [x,y,z] */
    return n;
}

/* Refuses, before anything is printed, a run whose samples could print more than
 * --max-output: objects x samples x rows has no other bound. */
static int check_output_size(const sim_run *run) {
    const sim_args *a = &run->args;
    uint64_t samples = 1 + a->steps / a->every + (a->steps % a->every != 0);
    uint64_t t = time_bound(a), rows = 0, longest = 0;
    for (size_t i = 0; i < run->nobjects; i++) {
        uint64_t r = row_bound(a, run->objects[i].label, t);
        rows = sim_add(rows, r);
        if (r > longest) longest = r;
    }
    uint64_t total = sim_mul(samples, rows);
    if (total <= a->max_output) return CLI_EXIT_OK;
    char bound[32], limit[32], allow[32];
    sim_format_size(total, bound, sizeof bound);
    sim_format_size(a->max_output, limit, sizeof limit);
    sim_size_option(total, allow, sizeof allow);
    fprintf(
        stderr,
        "offc: the samples could print up to %s (%llu samples of %zu object%s, rows of up to %llu bytes), "
        "more than --max-output allows (%s): sample less often with --every, or allow it with "
        "--max-output=%s (none: no limit)\n"
        "Try 'offc sim --help' for more information.\n",
        bound, (unsigned long long)samples, run->nobjects, run->nobjects == 1 ? "" : "s",
        (unsigned long long)longest, limit, allow);
    return CLI_EXIT_USAGE;
}

/* ---- the run ---- */

static int simulate(sim_run *run) {
    const sim_args *a = &run->args;
    uint64_t *frozen_at = calloc(run->nobjects ? run->nobjects : 1, sizeof *frozen_at);
    if (!frozen_at) {
        fputs("offc: out of memory\n", stderr);
        return CLI_EXIT_USAGE;
    }
    if (a->format == SIM_CSV)
        fputs(csv_header, stdout);
    else
        json_head(run);
    bool scripted = a->script != NULL;
    /* A script's events at a step come before that step's sample (docs/drive-script.md). */
    int rc = scripted ? sim_script_apply(&run->script, 0, &a->clock) : CLI_EXIT_OK;
    if (rc == CLI_EXIT_OK) rc = print_samples(run, 0, true);
    if (rc == CLI_EXIT_OK) rc = sim_dis_step(run->dis, run->env, 0);
    bool any_frozen = false;
    size_t next_control = 0, next_explode = 0;
    /* A SIGINT or SIGTERM (sim_stop.c) is looked at after each step's sample: the run stops
     * there, its output ending with that step's sample. */
    int stop = rc == CLI_EXIT_OK ? sim_stop_signal() : 0;
    uint64_t stopped_at = 0;
    for (uint64_t k = 1; k <= run->args.steps && rc == CLI_EXIT_OK && !stop; k++) {
        /* The controls due by the time this step starts ((k - 1) dt). */
        rc = sim_control_apply(run->env, a->controls, a->ncontrols, k - 1, &next_control);
        if (rc != CLI_EXIT_OK) break;
        size_t first_explode = next_explode;
        rc = sim_explode_apply(run->env, a->explodes, a->nexplodes, k - 1, &a->clock, &next_explode);
        if (rc != CLI_EXIT_OK) break;
        for (size_t e = first_explode; e < next_explode; e++)
            if (a->explodes[e].fired)
                sim_dis_detonation(run->dis, (double)(k - 1) * a->dt, a->explodes[e].origin,
                                   a->explodes[e].magnitude);
        if (scripted) {
            /* The player's step: its grabs' springs, then the environment's. */
            rc = sim_script_step(&run->script, &a->clock, k);
            if (rc != CLI_EXIT_OK) break;
        } else {
            npsoff_status st = npsoff_env_step(run->env, a->dt);
            if (st != NPSOFF_OK) {
                fputs("offc: the step to t=", stderr);
                sim_clock_print(&a->clock, stderr, k);
                fprintf(stderr, " s failed: %s\n", npsoff_runtime_error());
                rc = CLI_EXIT_USAGE;
                break;
            }
        }
        for (size_t i = 0; i < run->nobjects; i++) {
            sim_object *obj = &run->objects[i];
            if (obj->frozen || !(npsoff_object_flags_get(run->env, obj->id) & NPSOFF_OBJECT_FROZEN)) continue;
            obj->frozen = any_frozen = true;
            frozen_at[i] = k;
            fprintf(stderr, "offc: object '%s' froze at t=", obj->label);
            sim_clock_print(&a->clock, stderr, k);
            fputs(" s: its state became non-finite; it stays as it was at t=", stderr);
            sim_clock_print(&a->clock, stderr, k - 1);
            fputs(" s\n", stderr);
        }
        /* The events at k, the drive's end too, act before k's sample (docs/drive-script.md). */
        if (scripted && (rc = sim_script_apply(&run->script, k, &a->clock)) != CLI_EXIT_OK) break;
        if (rc == CLI_EXIT_OK) rc = sim_contact_step(&run->contact, run->env, &a->clock, k);
        if (rc != CLI_EXIT_OK) break;
        bool sampled = k % a->every == 0 || k == run->args.steps;
        if (sampled) rc = print_samples(run, k, false);
        if (rc == CLI_EXIT_OK) rc = sim_dis_step(run->dis, run->env, (double)k * a->dt);
        if (rc == CLI_EXIT_OK && (stop = sim_stop_signal()) != 0) {
            stopped_at = k;
            if (!sampled) rc = print_samples(run, k, false);
        }
    }
    if (a->format == SIM_JSON) {
        fputs("],\n\"frozen\":[", stdout);
        bool first = true;
        for (size_t i = 0; i < run->nobjects; i++) {
            if (!run->objects[i].frozen) continue;
            fputs(first ? "{\"object\":" : ",{\"object\":", stdout);
            cli_json_string(stdout, run->objects[i].label);
            fputs(",\"t\":", stdout);
            sim_clock_print(&a->clock, stdout, frozen_at[i]);
            putchar('}');
            first = false;
        }
        putchar(']');
        if (a->nexplodes) sim_explode_json(a->explodes, a->nexplodes, &a->clock);
        if (scripted) sim_script_json(&run->script, &a->clock);
        if (stop) {
            printf(",\n\"stopped\":{\"signal\":\"%s\",\"step\":%llu,\"t\":", sim_stop_name(stop),
                   (unsigned long long)stopped_at);
            sim_clock_print(&a->clock, stdout, stopped_at);
            putchar('}');
        }
        fputs("}\n", stdout);
    }
    free(frozen_at);
    int crc = sim_contact_finish(&run->contact);
    if (rc == CLI_EXIT_OK) rc = crc;
    if (rc == CLI_EXIT_OK && any_frozen) rc = CLI_EXIT_ERRORS;
    if (stop) {
        fprintf(stderr, "offc: stopped by %s after step %llu of %llu, at t=", sim_stop_name(stop),
                (unsigned long long)stopped_at, (unsigned long long)a->steps);
        sim_clock_print(&a->clock, stderr, stopped_at);
        fputs(" s: the output ends with its sample\n", stderr);
        /* A stop is not a completed run; a failure to write (2) still says more. */
        if (rc != CLI_EXIT_USAGE) rc = CLI_EXIT_SIGNAL + stop;
    }
    return rc;
}

/* --dis: every object published, under its label (sim_dis.c). */
static int start_dis(sim_run *run) {
    if (!run->args.dis.text) return CLI_EXIT_OK;
    npsoff_object_id *ids = calloc(run->nobjects ? run->nobjects : 1, sizeof *ids);
    const char **labels = calloc(run->nobjects ? run->nobjects : 1, sizeof *labels);
    int rc = CLI_EXIT_USAGE;
    if (ids && labels) {
        for (size_t i = 0; i < run->nobjects; i++) {
            ids[i] = run->objects[i].id;
            labels[i] = run->objects[i].label;
        }
        rc = sim_dis_start(&run->dis, &run->args.dis, run->env, ids, labels, run->nobjects);
    } else {
        fputs("offc: out of memory\n", stderr);
    }
    free(ids);
    free(labels);
    return rc;
}

/* --ground, --no-collisions, --contacts (sim_contact.c), the objects named by their labels. */
static int start_contact(sim_run *run) {
    run->contact_names = calloc(run->nobjects ? run->nobjects : 1, sizeof *run->contact_names);
    if (!run->contact_names) {
        fputs("offc: out of memory\n", stderr);
        return CLI_EXIT_USAGE;
    }
    for (size_t i = 0; i < run->nobjects; i++)
        run->contact_names[i] = (sim_contact_name){run->objects[i].id, run->objects[i].label};
    return sim_contact_start(&run->contact, &run->args.contact, run->env, run->contact_names, run->nobjects);
}

static int sim(sim_run *run) {
    const sim_args *a = &run->args;
    npsoff_env_def def = npsoff_env_default_def();
    def.integrator = a->integrator;
    def.threads = 1; /* one object or a few: worker threads would cost more than they save */
    npsoff_status st = npsoff_env_create(&def, &run->env);
    if (st != NPSOFF_OK) {
        fprintf(stderr, "offc: cannot create the environment: %s\n", npsoff_runtime_error());
        return CLI_EXIT_USAGE;
    }
    int rc = load_all(run);
    /* Nothing is simulated unless every file loaded: a run with an object missing misleads. */
    if (rc == CLI_EXIT_OK) rc = apply_gravity(run);
    if (rc == CLI_EXIT_OK) sim_globals_warn_gravity(&run->globals, run->env);
    /* The objects by label, for the options that name their forces and controls. */
    sim_named_object *named = NULL;
    if (rc == CLI_EXIT_OK && !(named = calloc(run->nobjects ? run->nobjects : 1, sizeof *named))) {
        fputs("offc: out of memory\n", stderr);
        rc = CLI_EXIT_USAGE;
    }
    for (size_t i = 0; named && i < run->nobjects; i++)
        named[i] = (sim_named_object){run->objects[i].id, run->objects[i].label};
    if (rc == CLI_EXIT_OK) rc = apply_sets(run, named);
    if (rc == CLI_EXIT_OK) rc = resolve_controls(run, named);
    if (rc == CLI_EXIT_OK && a->script)
        rc = sim_script_bind(&run->script, run->env, named, run->nobjects, run->inputs);
    free(named);
    if (rc == CLI_EXIT_OK) sim_explode_schedule(run->args.explodes, run->args.nexplodes, &a->clock, a->steps);
    if (rc == CLI_EXIT_OK) rc = check_output_size(run);
    /* From here a SIGINT or SIGTERM stops the run cleanly (simulate); before, while the files
     * load (perhaps from a terminal), they act as usual and nothing has been printed. */
    if (rc == CLI_EXIT_OK) sim_stop_arm();
    if (rc == CLI_EXIT_OK) rc = start_dis(run);
    if (rc == CLI_EXIT_OK) rc = start_contact(run);
    if (rc == CLI_EXIT_OK) rc = simulate(run);
    return rc;
}

int cmd_sim(int argc, char **argv) {
    sim_run run;
    memset(&run, 0, sizeof run);
    run.labels = npsoff_labels_new();
    sim_globals_init(&run.globals);
    if (!run.labels) {
        fputs("offc: out of memory\n", stderr);
        return CLI_EXIT_USAGE;
    }
    int rc = parse_args(argc, argv, &run.args, &run.script);
    if (rc == CLI_EXIT_OK) rc = sim(&run);
    sim_dis_finish(run.dis);
    sim_script_release(&run.script);
    npsoff_labels_free(run.labels);
    sim_contact_finish(&run.contact); /* when the run stopped before it ended */
    free(run.contact_names);
    sim_globals_release(&run.globals);
    free(run.objects);
    free(run.args.sets);
    free(run.args.controls);
    free(run.args.explodes);
    npsoff_env_destroy(run.env);
    for (int i = 0; run.inputs && i < run.args.nfiles; i++)
        cli_input_close(&run.inputs[i]);
    free(run.inputs);
    sim_stop_disarm();
    return rc;
}
