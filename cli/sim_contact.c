/* sim_contact.c - `offc sim --ground`, `--no-collisions` and `--contacts`: a static ground
 * plane, contact turned off, and the contact events of each step written as CSV or JSON.
 * The events are those of npsoff_env_contacts (include/npsoff/contact.h): a BEGIN at the time
 * of impact inside its step, an END at the end of the step in which the two parted;
 * persisting contacts are not written (they would be one row per touching pair per step). */
#include "sim_contact.h"

#include <errno.h>
#include <string.h>

#include "exitcodes.h"
#include "npsoff/contact.h"
#include "options.h"
#include "render.h"

static int bad(const char *fmt, const char *arg) {
    fputs("offc: ", stderr);
    fprintf(stderr, fmt, arg);
    fputs("\nTry 'offc sim --help' for more information.\n", stderr);
    return CLI_EXIT_USAGE;
}

/* Whether s reads wholly as a finite number (the value of a separate '--ground Y'). */
static bool is_number(const char *s) {
    double v;
    return s && s[0] && cli_parse_number(s, NULL, &v);
}

bool sim_contact_option(int argc, char **argv, int *i, sim_contact_args *a, int *rc) {
    const char *arg = argv[*i];
    *rc = CLI_EXIT_OK;
    if (strcmp(arg, "--no-collisions") == 0) {
        a->no_collisions = true;
        return true;
    }
    if (strcmp(arg, "--ground") == 0 || strncmp(arg, "--ground=", 9) == 0) {
        const char *value = NULL;
        if (arg[8] == '=')
            value = arg + 9;
        else if (*i + 1 < argc && is_number(argv[*i + 1]))
            value = argv[++*i]; /* '--ground 1.5'; a file named like a number goes after '--' */
        a->ground = true;
        a->ground_y = 0;
        if (value && (!cli_parse_number(value, NULL, &a->ground_y)))
            *rc = bad("--ground takes a finite height in metres (default 0), not '%s'", value);
        a->ground_y += 0.0; /* -0 is 0 */
        return true;
    }
    if (strcmp(arg, "--contacts") == 0 || strncmp(arg, "--contacts=", 11) == 0) {
        const char *value = cli_option_value(argc, argv, i, "--contacts");
        if (!value || !*value)
            *rc = bad("%s needs a FILE for the contact events ('-': standard error)", "--contacts");
        else
            a->events = value;
        return true;
    }
    return false;
}

static bool same(npsoff_object_id a, npsoff_object_id b) {
    return a.index1 == b.index1 && a.generation == b.generation;
}

static const char *name_of(const sim_contact *c, npsoff_object_id id) {
    if (same(id, c->ground)) return "ground";
    for (size_t i = 0; i < c->nnames; i++)
        if (same(id, c->names[i].id)) return c->names[i].label;
    return "";
}

static void csv_name(FILE *f, const char *s) {
    if (!strpbrk(s, ",\"\r\n")) {
        fputs(s, f);
        return;
    }
    fputc('"', f);
    for (; *s; s++) {
        if (*s == '"') fputc('"', f);
        fputc(*s, f);
    }
    fputc('"', f);
}

static void num(FILE *f, double v) { cli_json_number(f, v + 0.0); }

static const char csv_head[] = "t,event,a,b,x,y,z,nx,ny,nz,impulse,speed,separation\n";

int sim_contact_start(sim_contact *c, const sim_contact_args *args, npsoff_env *env,
                      const sim_contact_name *names, size_t nnames) {
    memset(c, 0, sizeof *c);
    c->args = args;
    c->names = names;
    c->nnames = nnames;
    c->first = true;
    if (args->no_collisions) {
        npsoff_contact_def d;
        npsoff_env_get_contact(env, &d);
        d.enabled = false;
        if (npsoff_env_set_contact(env, &d) != NPSOFF_OK) {
            fprintf(stderr, "offc: cannot turn contact off: %s\n", npsoff_runtime_error());
            return CLI_EXIT_USAGE;
        }
    }
    if (args->ground && npsoff_env_add_ground(env, args->ground_y, &c->ground) != NPSOFF_OK) {
        fprintf(stderr, "offc: --ground: %s\n", npsoff_runtime_error());
        return CLI_EXIT_USAGE;
    }
    if (!args->events) return CLI_EXIT_OK;
    if (strcmp(args->events, "-") == 0) {
        c->out = stderr;
    } else if (!(c->out = fopen(args->events, "w"))) {
        fprintf(stderr, "offc: --contacts: cannot write '%s': %s\n", args->events, strerror(errno));
        return CLI_EXIT_USAGE;
    }
    if (args->json)
        fputs("{\"units\":{\"t\":\"s\",\"point\":\"m\",\"impulse\":\"N "
              "s\",\"speed\":\"m/s\",\"separation\":\"m\"},"
              "\n\"contacts\":[",
              c->out);
    else
        fputs(csv_head, c->out);
    return CLI_EXIT_OK;
}

static void write_event(sim_contact *c, const npsoff_contact *e, const npsoff_clock *clock, uint64_t k) {
    FILE *f = c->out;
    bool begin = e->state == NPSOFF_CONTACT_BEGIN;
    const char *a = name_of(c, e->a), *b = name_of(c, e->b);
    if (c->args->json) {
        fputs(c->first ? "\n{\"t\":" : ",\n{\"t\":", f);
        c->first = false;
    }
    /* A BEGIN's time is its impact's, inside the step; an END's the step's end. */
    if (begin)
        num(f, e->time);
    else
        sim_clock_print(clock, f, k);
    if (c->args->json) {
        fprintf(f, ",\"event\":\"%s\",\"a\":", begin ? "begin" : "end");
        cli_json_string(f, a);
        fputs(",\"b\":", f);
        cli_json_string(f, b);
        const double *v[2] = {e->point, e->normal};
        static const char *const keys[2] = {",\"point\":[", ",\"normal\":["};
        for (int j = 0; j < 2; j++) {
            fputs(keys[j], f);
            for (int i = 0; i < 3; i++) {
                if (i) fputc(',', f);
                num(f, v[j][i]);
            }
            fputc(']', f);
        }
        fputs(",\"impulse\":", f);
        num(f, e->impulse);
        fputs(",\"speed\":", f);
        num(f, e->speed);
        fputs(",\"separation\":", f);
        num(f, e->separation);
        fputc('}', f);
        return;
    }
    fprintf(f, ",%s,", begin ? "begin" : "end");
    csv_name(f, a);
    fputc(',', f);
    csv_name(f, b);
    const double *v[2] = {e->point, e->normal};
    for (int j = 0; j < 2; j++)
        for (int i = 0; i < 3; i++) {
            fputc(',', f);
            num(f, v[j][i]);
        }
    const double rest[3] = {e->impulse, e->speed, e->separation};
    for (int i = 0; i < 3; i++) {
        fputc(',', f);
        num(f, rest[i]);
    }
    fputc('\n', f);
}

int sim_contact_step(sim_contact *c, const npsoff_env *env, const npsoff_clock *clock, uint64_t k) {
    if (!c->out) return CLI_EXIT_OK;
    npsoff_contact_view v;
    if (npsoff_env_contacts(env, &v) != NPSOFF_OK) {
        fprintf(stderr, "offc: --contacts: %s\n", npsoff_runtime_error());
        return CLI_EXIT_USAGE;
    }
    for (size_t i = 0; i < v.count; i++) {
        const npsoff_contact *e = &v.contacts[i];
        if (e->state == NPSOFF_CONTACT_PERSIST) continue;
        write_event(c, e, clock, k);
        if (e->state == NPSOFF_CONTACT_BEGIN)
            c->begins++;
        else
            c->ends++;
    }
    if (ferror(c->out)) {
        fprintf(stderr, "offc: --contacts: cannot write '%s'\n", c->args->events);
        return CLI_EXIT_USAGE;
    }
    return CLI_EXIT_OK;
}

int sim_contact_finish(sim_contact *c) {
    if (!c->out) return CLI_EXIT_OK;
    if (c->args->json) fputs("]}\n", c->out);
    int rc = CLI_EXIT_OK;
    if (c->out == stderr) {
        fflush(stderr);
    } else if (ferror(c->out) | fclose(c->out)) {
        fprintf(stderr, "offc: --contacts: cannot write '%s'\n", c->args->events);
        rc = CLI_EXIT_USAGE;
    }
    c->out = NULL;
    return rc;
}
