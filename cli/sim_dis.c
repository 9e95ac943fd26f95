/* sim_dis.c - `offc sim --dis ADDR:PORT`: reading the DIS options, publishing the simulated
 * objects through a DIS session (libnpsoffdis, docs/dis.md), pacing the run to the wall clock
 * with --realtime, and saying what went out and what came in. */
#ifndef _POSIX_C_SOURCE /* the Makefile defines it; a bare compiler command may not */
#define _POSIX_C_SOURCE 200809L
#endif

#include "sim_dis.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "exitcodes.h"
#include "options.h"
#include "sim_stop.h"

static int usage(const sim_dis_args *a, const char *option, const char *value, const char *what) {
    fprintf(stderr, "offc: %s '%s': %s\nTry 'offc %s --help' for more information.\n", option, value, what,
            a->command);
    return CLI_EXIT_USAGE;
}

void sim_dis_args_init(sim_dis_args *a, const char *command) {
    memset(a, 0, sizeof *a);
    a->command = command;
    a->site = 1;
    a->application = 1;
    a->exercise = 1;
    a->algorithm = NPSOFF_DIS_DR_RVW;
    a->ttl = 1;
    a->timing = npsoff_dis_default_timing();
}

/* A whole number in [lo, hi]. */
static bool whole(const char *s, unsigned long lo, unsigned long hi, unsigned *out) {
    if (!s || s[0] < '0' || s[0] > '9') return false;
    char *end;
    errno = 0;
    unsigned long v = strtoul(s, &end, 10);
    if (*end || errno || v < lo || v > hi) return false;
    *out = (unsigned)v;
    return true;
}

static void note(sim_dis_args *a, const char *option) {
    if (!a->first_other) a->first_other = option;
}

bool sim_dis_option(int argc, char **argv, int *i, sim_dis_args *a, int *rc) {
    char *v;
    *rc = CLI_EXIT_OK;
    if (strcmp(argv[*i], "--realtime") == 0) {
        a->realtime = true;
        note(a, "--realtime");
    } else if ((v = cli_option_value(argc, argv, i, "--dis")) != NULL) {
        npsoff_dis_socket_def d = npsoff_dis_socket_default_def();
        char msg[256];
        if (npsoff_dis_parse_address(v, a->address, sizeof a->address, &d, msg, sizeof msg) != NPSOFF_OK) {
            fprintf(stderr, "offc: --dis: %s\nTry 'offc %s --help' for more information.\n", msg, a->command);
            *rc = CLI_EXIT_USAGE;
        } else {
            a->text = v;
            a->port = d.port;
        }
    } else if ((v = cli_option_value(argc, argv, i, "--dis-site")) != NULL) {
        note(a, "--dis-site");
        if (!whole(v, 1, 65534, &a->site))
            *rc = usage(a, "--dis-site", v, "takes a site number from 1 to 65534");
    } else if ((v = cli_option_value(argc, argv, i, "--dis-app")) != NULL) {
        note(a, "--dis-app");
        if (!whole(v, 1, 65534, &a->application))
            *rc = usage(a, "--dis-app", v, "takes an application number from 1 to 65534");
    } else if ((v = cli_option_value(argc, argv, i, "--exercise")) != NULL) {
        note(a, "--exercise");
        if (!whole(v, 1, 255, &a->exercise))
            *rc = usage(a, "--exercise", v, "takes an exercise number from 1 to 255");
    } else if ((v = cli_option_value(argc, argv, i, "--origin")) != NULL) {
        note(a, "--origin");
        double o[3];
        if (!cli_parse_vec3(v, NULL, o) || fabs(o[0]) > 90 || o[1] < -180 || o[1] > 360)
            *rc = usage(
                a, "--origin", v,
                "takes LAT,LON,ALT: a latitude from -90 to 90 and a longitude from -180 to 360 (degrees, "
                "WGS-84), an altitude in metres above the ellipsoid");
        else
            a->origin = (npsoff_dis_geodetic){o[0], o[1], o[2]};
    } else if ((v = cli_option_value(argc, argv, i, "--dis-dr")) != NULL) {
        note(a, "--dis-dr");
        if (npsoff_dis_dr_parse(v, &a->algorithm) != NPSOFF_OK || a->algorithm == NPSOFF_DIS_DR_OTHER) {
            const char *names[NPSOFF_DIS_DR_COUNT - 1];
            for (int k = 1; k < NPSOFF_DIS_DR_COUNT; k++)
                names[k - 1] = npsoff_dis_dr_name((npsoff_dis_dr)k);
            int k =
                cli_option_choose(a->command, "dead-reckoning algorithm", v, names, NPSOFF_DIS_DR_COUNT - 1);
            if (k < 0)
                *rc = CLI_EXIT_USAGE;
            else
                a->algorithm = (npsoff_dis_dr)(k + 1);
        }
    } else if ((v = cli_option_value(argc, argv, i, "--dis-ttl")) != NULL) {
        note(a, "--dis-ttl");
        unsigned ttl;
        if (!whole(v, 0, 255, &ttl))
            *rc = usage(a, "--dis-ttl", v, "takes a multicast time to live from 0 to 255");
        else
            a->ttl = (int)ttl;
    } else if ((v = cli_option_value(argc, argv, i, "--dis-threshold")) != NULL) {
        note(a, "--dis-threshold");
        if (!cli_parse_number(v, NULL, &a->timing.position_threshold) || !(a->timing.position_threshold > 0))
            *rc = usage(a, "--dis-threshold", v, "takes a finite number of metres > 0");
    } else if ((v = cli_option_value(argc, argv, i, "--dis-orientation-threshold")) != NULL) {
        note(a, "--dis-orientation-threshold");
        double deg;
        if (!cli_parse_number(v, NULL, &deg) || !(deg > 0) || deg > 180)
            *rc = usage(a, "--dis-orientation-threshold", v, "takes a number of degrees > 0 and at most 180");
        else
            a->timing.orientation_threshold = deg * (3.14159265358979323846 / 180);
    } else if ((v = cli_option_value(argc, argv, i, "--dis-heartbeat")) != NULL) {
        note(a, "--dis-heartbeat");
        if (!cli_parse_number(v, NULL, &a->timing.heartbeat) || !(a->timing.heartbeat > 0))
            *rc = usage(a, "--dis-heartbeat", v, "takes a finite number of seconds > 0");
    } else if ((v = cli_option_value(argc, argv, i, "--dis-interface")) != NULL) {
        note(a, "--dis-interface");
        a->interface = v;
    } else if ((v = cli_option_value(argc, argv, i, "--dis-aoi")) != NULL) {
        note(a, "--dis-aoi");
        if (!sim_dis_parse_aoi(a->command, v, &a->aoi, &a->aoi_radius))
            *rc = CLI_EXIT_USAGE;
        else
            a->has_aoi = true;
    } else {
        return false;
    }
    return true;
}

bool sim_dis_parse_aoi(const char *command, const char *v, npsoff_dis_aoi *aoi, unsigned *radius) {
    char buf[128];
    unsigned columns = 16, r = 1;
    double cell = 0;
    bool ok = strlen(v) < sizeof buf;
    if (ok) {
        snprintf(buf, sizeof buf, "%s", v);
        char *parts[4] = {buf, NULL, NULL, NULL};
        int n = 1;
        for (char *c = buf; *c && ok; c++)
            if (*c == ',') {
                *c = '\0';
                if (n == 3)
                    ok = false;
                else
                    parts[n++] = c + 1;
            }
        ok = ok && cli_parse_number(parts[0], NULL, &cell) && cell > 0 && isfinite(cell);
        ok = ok && (n < 2 || whole(parts[1], 1, 4096, &columns));
        ok = ok && (n < 3 || whole(parts[2], 0, 1, &r));
    }
    if (!ok) {
        fprintf(stderr,
                "offc: --dis-aoi '%s': takes CELL[,COLUMNS[,RADIUS]]: the side of a cell in metres (> 0), "
                "the cells per row (1 to 4096, default 16) and how many cells around to hear (0 or 1, "
                "default 1)\nTry 'offc %s --help' for more information.\n",
                v, command);
        return false;
    }
    *aoi = (npsoff_dis_aoi){0, cell, columns};
    *radius = r;
    return true;
}

int sim_dis_aoi_check(const char *command, const char *address, npsoff_dis_aoi *aoi) {
    unsigned ip[4] = {0, 0, 0, 0};
    sscanf(address, "%u.%u.%u.%u", &ip[0], &ip[1], &ip[2], &ip[3]); /* parsed by --dis already */
    uint32_t base = ip[0] << 24 | ip[1] << 16 | ip[2] << 8 | ip[3];
    if (ip[0] < 224 || ip[0] > 239) {
        fprintf(stderr,
                "offc: --dis-aoi needs --dis to be a multicast group (224.0.0.0 to 239.255.255.255), the "
                "first of the areas' groups, not '%s'\nTry 'offc %s --help' for more information.\n",
                address, command);
        return CLI_EXIT_USAGE;
    }
    uint64_t last = (uint64_t)base + (uint64_t)aoi->columns * aoi->columns - 1;
    if (last > 0xEFFFFFFFu) {
        fprintf(stderr,
                "offc: --dis-aoi: %u x %u groups from %s pass 239.255.255.255: give fewer columns or a "
                "lower first group\nTry 'offc %s --help' for more information.\n",
                aoi->columns, aoi->columns, address, command);
        return CLI_EXIT_USAGE;
    }
    aoi->base = base;
    return CLI_EXIT_OK;
}

int sim_dis_check(sim_dis_args *a) {
    if (a->first_other && !a->text) {
        fprintf(stderr, "offc: %s needs --dis ADDR:PORT\nTry 'offc %s --help' for more information.\n",
                a->first_other, a->command);
        return CLI_EXIT_USAGE;
    }
    if (a->has_aoi && sim_dis_aoi_check(a->command, a->address, &a->aoi) != CLI_EXIT_OK)
        return CLI_EXIT_USAGE;
    return CLI_EXIT_OK;
}

void sim_dis_session_def(const sim_dis_args *a, bool listen, npsoff_dis_def *def, bool *multicast,
                         bool *broadcast) {
    *def = npsoff_dis_default_def();
    def->socket.address = a->address;
    def->socket.port = a->port;
    def->socket.ttl = a->ttl;
    def->socket.interface = a->interface;
    unsigned ip[4] = {0, 0, 0, 0};
    sscanf(a->address, "%u.%u.%u.%u", &ip[0], &ip[1], &ip[2], &ip[3]); /* parsed by --dis already */
    *multicast = ip[0] >= 224 && ip[0] <= 239;
    *broadcast = ip[3] == 255; /* 255.255.255.255, or a subnet's x.y.z.255 */
    /* Unicast goes to one listener, whose port a second socket here would share and steal
     * from: offc sim only sends.  Broadcast and multicast are heard by all, so it listens too. */
    def->socket.send_only = !listen && !*multicast && !*broadcast;
    def->site = (uint16_t)a->site;
    def->application = (uint16_t)a->application;
    def->exercise = (uint8_t)a->exercise;
    def->origin = a->origin;
    def->absolute_time = a->realtime;
    def->algorithm = a->algorithm;
    def->timing = a->timing;
    if (a->has_aoi) {
        def->aoi = a->aoi;
        def->aoi_radius = a->aoi_radius;
    }
}

const char *sim_dis_mode(bool multicast, bool broadcast) {
    return multicast ? "multicast" : broadcast ? "broadcast" : "unicast";
}

/* ---- the run ---- */

struct sim_dis {
    npsoff_dis_session *session;
    bool realtime;
    struct timespec start; /* CLOCK_MONOTONIC at t = 0 */
    npsoff_dis_gate gate;
    uint64_t detonations_sent, send_failures;
    size_t heard, gone, explosions;
    char where[96];
};

static double mono_seconds(const struct timespec *t) { return (double)t->tv_sec + (double)t->tv_nsec * 1e-9; }

int sim_dis_start(sim_dis **out, const sim_dis_args *a, npsoff_env *env, const npsoff_object_id *ids,
                  const char *const *labels, size_t n) {
    *out = NULL;
    if (!a->text) return CLI_EXIT_OK;
    sim_dis *d = calloc(1, sizeof *d);
    if (!d) {
        fputs("offc: out of memory\n", stderr);
        return CLI_EXIT_USAGE;
    }
    npsoff_dis_def def;
    bool multicast, broadcast;
    sim_dis_session_def(a, false, &def, &multicast, &broadcast);
    char msg[512];
    npsoff_status st = npsoff_dis_session_create(&def, &d->session, msg, sizeof msg);
    if (st != NPSOFF_OK) {
        fprintf(stderr, "offc: --dis '%s': %s\n", a->text, msg);
        free(d);
        return CLI_EXIT_USAGE;
    }
    d->realtime = a->realtime;
    npsoff_dis_gate_init(&d->gate, 10, 5);
    snprintf(d->where, sizeof d->where, "%s:%u", a->address, a->port);
    fprintf(stderr,
            "offc: dis: publishing %zu object%s to %s (%s%s) as site %u application %u, exercise %u, "
            "origin %.9g,%.9g,%.9g, dead reckoning %s%s\n",
            n, n == 1 ? "" : "s", d->where, sim_dis_mode(multicast, broadcast),
            def.socket.send_only ? ", sending only" : "", a->site, a->application, a->exercise,
            a->origin.latitude, a->origin.longitude, a->origin.altitude, npsoff_dis_dr_name(a->algorithm),
            a->realtime ? ", in real time" : ", timestamps from simulated time");
    if (a->has_aoi) {
        char base[16];
        uint32_t b = a->aoi.base;
        snprintf(base, sizeof base, "%u.%u.%u.%u", b >> 24, (b >> 16) & 255, (b >> 8) & 255, b & 255);
        fprintf(stderr,
                "offc: dis: areas of interest: cells of %.9g m, %u x %u groups from %s; each object sends to "
                "its cell's group, the run hears the cells within %u of its objects\n",
                a->aoi.cell, a->aoi.columns, a->aoi.columns, base, a->aoi_radius);
    }
    for (size_t i = 0; i < n; i++) {
        npsoff_dis_entity_type t;
        npsoff_dis_entity_type_of_ir(npsoff_object_ir(env, ids[i]), &t);
        npsoff_dis_entity_id id;
        st = npsoff_dis_session_publish(d->session, env, ids[i], 0, &t, labels[i], &id);
        if (st != NPSOFF_OK) {
            fprintf(stderr, "offc: --dis: cannot publish '%s': %s\n", labels[i], npsoff_status_string(st));
            sim_dis_finish(d);
            return CLI_EXIT_USAGE;
        }
        fprintf(stderr, "offc: dis: entity %u:%u:%u '%s', type %u:%u:%u:%u:%u:%u:%u\n", id.site,
                id.application, id.entity, npsoff_dis_session_local(d->session, i)->marking, t.kind, t.domain,
                t.country, t.category, t.subcategory, t.specific, t.extra);
    }
    clock_gettime(CLOCK_MONOTONIC, &d->start);
    *out = d;
    return CLI_EXIT_OK;
}

static void on_reject(const npsoff_dis_datagram *dg, npsoff_dis_reason why, void *user) {
    sim_dis *d = user;
    uint64_t held = 0;
    if (!npsoff_dis_gate_pass(&d->gate, dg->received, &held)) return;
    uint32_t a = dg->from_address;
    fprintf(stderr, "offc: dis: rejected a datagram of %zu bytes from %u.%u.%u.%u:%u: %s (%s)", dg->size,
            a >> 24, (a >> 16) & 255, (a >> 8) & 255, a & 255, dg->from_port, npsoff_dis_reason_name(why),
            npsoff_dis_reason_message(why));
    if (held) fprintf(stderr, "; %llu more not shown", (unsigned long long)held);
    fputc('\n', stderr);
}

int sim_dis_step(sim_dis *d, npsoff_env *env, double t) {
    if (!d) return CLI_EXIT_OK;
    if (d->realtime) {
        /* Sleep until the wall clock reaches t: an absolute deadline, so the lateness of one
         * step is not added to the next. */
        double due = mono_seconds(&d->start) + t;
        struct timespec ts = {(time_t)floor(due), (long)((due - floor(due)) * 1e9)};
        /* A SIGINT or SIGTERM (sim_stop.c) ends the wait: the run stops after this step. */
        sim_stop_sleep_until(&ts);
    }
    npsoff_dis_poll_report r;
    npsoff_status st = npsoff_dis_session_poll(d->session, env, t, on_reject, d, &r);
    if (t == 0 && d->realtime) {
        /* Where simulated time 0 is on the wall clock, so a listener's timestamps can be read
         * as the run's times. */
        double wall = npsoff_dis_session_clock(d->session, 0);
        time_t whole = (time_t)floor(wall);
        struct tm utc;
        gmtime_r(&whole, &utc);
        fprintf(stderr,
                "offc: dis: t=0 is %04d-%02d-%02dT%02d:%02d:%09.6fZ, timestamp %.6f s past the hour\n",
                utc.tm_year + 1900, utc.tm_mon + 1, utc.tm_mday, utc.tm_hour, utc.tm_min,
                utc.tm_sec + (wall - floor(wall)), fmod(wall, 3600.0));
    }
    d->heard += r.appeared;
    d->gone += r.gone;
    d->explosions += r.explosions;
    if (st == NPSOFF_ERR_IO) {
        d->send_failures++;
        if (d->send_failures == 1)
            fprintf(stderr, "offc: dis: cannot send to %s: %s (the run goes on)\n", d->where,
                    strerror(errno));
    } else if (st != NPSOFF_OK) {
        fprintf(stderr, "offc: dis: %s\n", npsoff_status_string(st));
        return CLI_EXIT_USAGE;
    }
    return CLI_EXIT_OK;
}

void sim_dis_detonation(sim_dis *d, double t, const double origin[3], double magnitude) {
    if (!d) return;
    if (npsoff_dis_session_send_detonation(d->session, t, origin, magnitude) == NPSOFF_OK)
        d->detonations_sent++;
    else
        d->send_failures++;
}

void sim_dis_finish(sim_dis *d) {
    if (!d) return;
    uint64_t pdus = 0, threshold = 0, heartbeat = 0;
    for (size_t i = 0; npsoff_dis_session_local(d->session, i); i++) {
        const npsoff_dis_local *l = npsoff_dis_session_local(d->session, i);
        pdus += l->pdus;
        threshold += l->by_reason[NPSOFF_DIS_SEND_POSITION] + l->by_reason[NPSOFF_DIS_SEND_ORIENTATION];
        heartbeat += l->by_reason[NPSOFF_DIS_SEND_HEARTBEAT];
    }
    npsoff_dis_counts c;
    npsoff_dis_table_counts(npsoff_dis_session_table(d->session), &c);
    fprintf(
        stderr,
        "offc: dis: sent %llu Entity State PDUs (%llu past a threshold, %llu heartbeats) and %llu Detonation "
        "PDUs to %s; heard %zu entities, %llu Entity State PDUs, %llu detonations (%zu fired here), %llu "
        "rejected",
        (unsigned long long)pdus, (unsigned long long)threshold, (unsigned long long)heartbeat,
        (unsigned long long)d->detonations_sent, d->where, d->heard, (unsigned long long)c.accepted,
        (unsigned long long)c.detonations, d->explosions, (unsigned long long)c.rejected_total);
    if (d->send_failures) fprintf(stderr, "; %llu sends failed", (unsigned long long)d->send_failures);
    fputc('\n', stderr);
    npsoff_dis_session_destroy(d->session);
    free(d);
}
