/* cmd_dis.c - `offc dis listen ADDR:PORT`: hear a DIS exercise and print every entity in it,
 * dead-reckoned, at a steady rate (libnpsoffdis, docs/dis.md); this file reads options, prints
 * and keeps the clock. */
#ifndef _POSIX_C_SOURCE /* the Makefile defines it; a bare compiler command may not */
#define _POSIX_C_SOURCE 200809L
#endif

#include <errno.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "commands.h"
#include "exitcodes.h"
#include "npsoff/dis.h"
#include "options.h"
#include "render.h"
#include "sim_dis.h"
#include "suggest.h"

const char cmd_dis_usage[] =
    "usage: offc dis listen [options] ADDR[:PORT]\n"
    "\n"
    "Listen to a DIS exercise (IEEE 1278.1, versions 6 and 7; docs/dis.md) on UDP and print\n"
    "every entity heard, dead-reckoned from its last Entity State PDU, every --every seconds,\n"
    "on standard output.  ADDR is a multicast group to join (224.0.0.0 to 239.255.255.255),\n"
    "or any other IPv4 address: the port is listened to on every local address, which hears\n"
    "unicast and broadcast alike.  PORT defaults to 3000.  Malformed PDUs are counted and\n"
    "reported on stderr (at most 5 lines per 10 s, and how many more), as are entities that\n"
    "appear and time out (not heard for 2.4 heartbeats).  At the end stderr gets what was\n"
    "heard: datagrams, PDUs applied, rejected by reason, reordered, duplicated, and what the\n"
    "kernel dropped for want of buffer room.\n"
    "\n"
    "Options:\n"
    "  --format=FORMAT   csv (default: a header row, then one row per entity per sample) or\n"
    "                    json (one JSON object per entity per sample, one per line, and a\n"
    "                    last line with the counts)\n"
    "  --duration=S      listen for S seconds, then stop (default: until interrupted)\n"
    "  --every=S         print every S seconds (default 1); 0 prints each entity as its PDU\n"
    "                    arrives, without dead reckoning\n"
    "  --origin=LAT,LON,ALT\n"
    "                    the world frame x, y, z are printed in: degrees of WGS-84 latitude\n"
    "                    and longitude, metres above the ellipsoid (default 0,0,0); X north,\n"
    "                    Y up, Z east, as offc sim's\n"
    "  --exercise=N      hear exercise N only (1 to 255; default: every exercise)\n"
    "  --max-entities=N  keep at most N entities (default 16384)\n"
    "  --dis-interface=ADDR\n"
    "                    the local IPv4 address to join a multicast group on\n"
    "  --dis-aoi=CELL[,COLUMNS[,RADIUS]]\n"
    "                    NPSNET-style areas of interest: the world's X-Z plane is cut into\n"
    "                    cells of CELL metres, each a multicast group from ADDR on (row x\n"
    "                    COLUMNS + column; COLUMNS default 16, rows and columns wrapping);\n"
    "                    hear only the groups of the cells within RADIUS (0 or 1, default\n"
    "                    1) of --dis-aoi-at.  Every program of the exercise must give the\n"
    "                    same ADDR, CELL, COLUMNS and --origin\n"
    "  --dis-aoi-at=X,Z  the world point (m, north and east of --origin) whose cells are\n"
    "                    heard with --dis-aoi (default 0,0)\n"
    "  -h, --help        show this help\n"
    "\n"
    "Columns: t (s since listening began), site, application, entity, marking, force, kind,\n"
    "domain, country, category, subcategory, specific, extra, algorithm (the dead reckoning\n"
    "it asks for), timestamp (s past the hour of the state printed, in the sender's timestamps),\n"
    "age (s since its PDU), latitude, longitude (degrees), altitude (m), x y z (m, world\n"
    "frame), heading, pitch, roll (degrees, local: heading clockwise from north), vx vy vz (m/s,\n"
    "world frame).\n"
    "\n"
    "Exit status: 0 when it listened (malformed PDUs are reported, not fatal), 2 for a usage\n"
    "error or a socket that could not be opened.\n";

static const char *const option_names[] = {"--format",     "--duration",     "--every",         "--origin",
                                           "--exercise",   "--max-entities", "--dis-interface", "--dis-aoi",
                                           "--dis-aoi-at", "--help"};
static const char *const format_names[] = {"csv", "json"};
#define COUNT(a) (sizeof(a) / sizeof((a)[0]))

static const double DEG = 57.295779513082320876798154814105;

typedef struct listen_args {
    const char *address_text;
    char address[64];
    uint16_t port;
    int format; /* 0 csv, 1 json */
    double duration, every;
    bool has_duration;
    npsoff_dis_geodetic origin;
    unsigned exercise;
    unsigned long max_entities;
    const char *interface;
    bool has_aoi, has_aoi_at;
    npsoff_dis_aoi aoi;
    unsigned aoi_radius;
    double aoi_at[2];
} listen_args;

static int usage(const char *fmt, const char *arg) {
    fputs("offc: ", stderr);
    fprintf(stderr, fmt, arg);
    fputs("\nTry 'offc dis --help' for more information.\n", stderr);
    return CLI_EXIT_USAGE;
}

static int parse(int argc, char **argv, listen_args *a) {
    memset(a, 0, sizeof *a);
    a->every = 1;
    a->max_entities = 16384;
    if (argc < 2) return usage("%s", "'dis' needs a subcommand: listen");
    if (strcmp(argv[1], "listen") != 0) {
        static const char *const subs[] = {"listen"};
        const char *guess = cli_suggest(argv[1], subs, 1);
        fprintf(stderr, "offc: 'dis %s' is not a subcommand", argv[1]);
        if (guess) fprintf(stderr, "; did you mean '%s'?", guess);
        fputs("\nTry 'offc dis --help' for more information.\n", stderr);
        return CLI_EXIT_USAGE;
    }
    for (int i = 2; i < argc; i++) {
        char *arg = argv[i], *v;
        if (arg[0] != '-') {
            if (a->address_text) return usage("'dis listen' takes one ADDR[:PORT], not also '%s'", arg);
            npsoff_dis_socket_def d = npsoff_dis_socket_default_def();
            char msg[256];
            if (npsoff_dis_parse_address(arg, a->address, sizeof a->address, &d, msg, sizeof msg) !=
                NPSOFF_OK)
                return usage("%s", msg);
            a->address_text = arg;
            a->port = d.port;
        } else if ((v = cli_option_value(argc, argv, &i, "--format")) != NULL) {
            if ((a->format = cli_option_choose("dis", "format", v, format_names, COUNT(format_names))) < 0)
                return CLI_EXIT_USAGE;
        } else if ((v = cli_option_value(argc, argv, &i, "--duration")) != NULL) {
            if (!cli_parse_number(v, NULL, &a->duration) || !(a->duration > 0))
                return usage("--duration takes a finite number of seconds > 0, not '%s'", v);
            a->has_duration = true;
        } else if ((v = cli_option_value(argc, argv, &i, "--every")) != NULL) {
            if (!cli_parse_number(v, NULL, &a->every) || !(a->every >= 0))
                return usage("--every takes a finite number of seconds >= 0, not '%s'", v);
        } else if ((v = cli_option_value(argc, argv, &i, "--origin")) != NULL) {
            double o[3];
            if (!cli_parse_vec3(v, NULL, o) || fabs(o[0]) > 90 || o[1] < -180 || o[1] > 360)
                return usage(
                    "--origin takes LAT,LON,ALT: a latitude from -90 to 90 and a longitude from -180 to 360 "
                    "degrees, an altitude in metres; not '%s'",
                    v);
            a->origin = (npsoff_dis_geodetic){o[0], o[1], o[2]};
        } else if ((v = cli_option_value(argc, argv, &i, "--exercise")) != NULL) {
            char *end;
            errno = 0;
            unsigned long e = strtoul(v, &end, 10);
            if (v[0] < '0' || v[0] > '9' || *end || errno || e < 1 || e > 255)
                return usage("--exercise takes an exercise number from 1 to 255, not '%s'", v);
            a->exercise = (unsigned)e;
        } else if ((v = cli_option_value(argc, argv, &i, "--max-entities")) != NULL) {
            char *end;
            errno = 0;
            unsigned long e = strtoul(v, &end, 10);
            if (v[0] < '0' || v[0] > '9' || *end || errno || e < 1 || e > (1ul << 24))
                return usage("--max-entities takes a number from 1 to 16777216, not '%s'", v);
            a->max_entities = e;
        } else if ((v = cli_option_value(argc, argv, &i, "--dis-interface")) != NULL) {
            a->interface = v;
        } else if ((v = cli_option_value(argc, argv, &i, "--dis-aoi-at")) != NULL) {
            char *end;
            errno = 0;
            a->aoi_at[0] = strtod(v, &end);
            bool ok = end != v && *end == ',' && isfinite(a->aoi_at[0]);
            if (ok) {
                const char *z = end + 1;
                a->aoi_at[1] = strtod(z, &end);
                ok = end != z && !*end && isfinite(a->aoi_at[1]) && !errno;
            }
            if (!ok) return usage("--dis-aoi-at takes X,Z: two finite numbers of metres, not '%s'", v);
            a->has_aoi_at = true;
        } else if ((v = cli_option_value(argc, argv, &i, "--dis-aoi")) != NULL) {
            if (!sim_dis_parse_aoi("dis", v, &a->aoi, &a->aoi_radius)) return CLI_EXIT_USAGE;
            a->has_aoi = true;
        } else {
            arg[strcspn(arg, "=")] = '\0';
            const char *guess = cli_suggest(arg, option_names, COUNT(option_names));
            fprintf(stderr, "offc: unknown option '%s'", arg);
            if (guess) fprintf(stderr, "; did you mean '%s'?", guess);
            fputs("\nTry 'offc dis --help' for more information.\n", stderr);
            return CLI_EXIT_USAGE;
        }
    }
    if (!a->address_text) return usage("%s", "'dis listen' needs ADDR[:PORT] (e.g. 239.1.2.3:3000)");
    if (a->has_aoi_at && !a->has_aoi) return usage("%s", "--dis-aoi-at needs --dis-aoi");
    if (a->has_aoi && sim_dis_aoi_check("dis", a->address, &a->aoi) != CLI_EXIT_OK) return CLI_EXIT_USAGE;
    return CLI_EXIT_OK;
}

/* ---- the listener ---- */

static volatile sig_atomic_t stop_requested;
static void on_signal(int sig) {
    (void)sig;
    stop_requested = 1;
}

typedef struct listener {
    listen_args a;
    npsoff_dis_socket *socket;
    npsoff_dis_table *table;
    npsoff_dis_frame *frame;
    npsoff_dis_gate reject_gate, event_gate;
    double start;
    uint64_t rows;
} listener;

static double wall_now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void number(double v) { cli_json_number(stdout, v + 0.0); }

static void csv_marking(const char *m) {
    /* As offc sim quotes a label (RFC 4180), and a byte that is not printable ASCII as '?'. */
    bool quote = strpbrk(m, ",\"\r\n") != NULL;
    if (quote) putchar('"');
    for (const unsigned char *p = (const unsigned char *)m; *p; p++) {
        if (*p == '"') putchar('"');
        putchar(*p >= 32 && *p < 127 ? *p : '?');
    }
    if (quote) putchar('"');
}

static void json_marking(const char *m) {
    char clean[NPSOFF_DIS_MARKING_CHARS + 1];
    size_t i = 0;
    for (; m[i] && i < NPSOFF_DIS_MARKING_CHARS; i++)
        clean[i] = (unsigned char)m[i] >= 32 && (unsigned char)m[i] < 127 ? m[i] : '?';
    clean[i] = '\0';
    cli_json_string(stdout, clean);
}

static const char csv_header[] =
    "t,site,application,entity,marking,force,kind,domain,country,category,subcategory,"
    "specific,extra,algorithm,timestamp,age,latitude,longitude,altitude,x,y,z,"
    "heading_deg,pitch_deg,roll_deg,vx,vy,vz\n";

static void print_remote(listener *l, const npsoff_dis_remote *r, double now, bool reckon) {
    double age = reckon ? npsoff_dis_remote_age(r, now) : 0;
    npsoff_dis_motion m;
    npsoff_dis_dr_extrapolate(r->algorithm, &r->motion, age, &m);
    npsoff_dis_geodetic g = {0, 0, 0};
    npsoff_dis_geocentric_to_geodetic(l->frame, m.position, &g);
    double w[3], v[3], hpr[3];
    npsoff_dis_geocentric_to_world(l->frame, m.position, w);
    npsoff_dis_geocentric_vector_to_world(l->frame, m.velocity, v);
    npsoff_dis_heading_pitch_roll(l->frame, m.position, m.orientation, hpr);
    double ts = fmod(npsoff_dis_timestamp_seconds(r->timestamp) + age, 3600.0);
    if (ts < 0) ts += 3600;
    const npsoff_dis_entity_type *t = &r->type;
    const double nums[] = {g.latitude,   g.longitude,  g.altitude,   w[0], w[1], w[2],
                           hpr[0] * DEG, hpr[1] * DEG, hpr[2] * DEG, v[0], v[1], v[2]};
    if (l->a.format == 0) {
        number(now - l->start);
        printf(",%u,%u,%u,", r->id.site, r->id.application, r->id.entity);
        csv_marking(r->marking);
        printf(",%u,%u,%u,%u,%u,%u,%u,%u,%s,", r->force, t->kind, t->domain, t->country, t->category,
               t->subcategory, t->specific, t->extra, npsoff_dis_dr_name(r->algorithm));
        number(ts);
        putchar(',');
        number(age);
        for (size_t k = 0; k < COUNT(nums); k++) {
            putchar(',');
            number(nums[k]);
        }
        putchar('\n');
    } else {
        fputs("{\"t\":", stdout);
        number(now - l->start);
        printf(",\"id\":[%u,%u,%u],\"marking\":", r->id.site, r->id.application, r->id.entity);
        json_marking(r->marking);
        printf(",\"force\":%u,\"type\":[%u,%u,%u,%u,%u,%u,%u],\"algorithm\":\"%s\",\"timestamp\":", r->force,
               t->kind, t->domain, t->country, t->category, t->subcategory, t->specific, t->extra,
               npsoff_dis_dr_name(r->algorithm));
        number(ts);
        fputs(",\"age\":", stdout);
        number(age);
        static const char *const keys[] = {",\"geodetic\":[", ",\"world\":[", ",\"heading_pitch_roll_deg\":[",
                                           ",\"velocity_world\":["};
        for (int k = 0; k < 4; k++) {
            fputs(keys[k], stdout);
            for (int j = 0; j < 3; j++) {
                if (j) putchar(',');
                number(nums[3 * k + j]);
            }
            putchar(']');
        }
        fputs("}\n", stdout);
    }
    l->rows++;
}

static void on_gone(const npsoff_dis_remote *r, void *user) {
    listener *l = user;
    uint64_t held = 0;
    if (!npsoff_dis_gate_pass(&l->event_gate, wall_now(), &held)) return;
    fprintf(stderr, "offc: dis: %u:%u:%u '%s' timed out: not heard for %.3g s", r->id.site, r->id.application,
            r->id.entity, r->marking, wall_now() - r->received);
    if (held) fprintf(stderr, " (%llu more events not shown)", (unsigned long long)held);
    fputc('\n', stderr);
}

static void receive_all(listener *l) {
    for (;;) {
        npsoff_dis_datagram dg[64];
        size_t n = 0;
        if (npsoff_dis_socket_receive(l->socket, dg, 64, &n) != NPSOFF_OK || n == 0) return;
        for (size_t i = 0; i < n; i++) {
            size_t before = npsoff_dis_table_count(l->table);
            npsoff_dis_reason why =
                npsoff_dis_table_receive(l->table, dg[i].bytes, dg[i].size, dg[i].received, NULL, NULL);
            uint32_t a = dg[i].from_address;
            uint64_t held = 0;
            if (why != NPSOFF_DIS_OK && npsoff_dis_gate_pass(&l->reject_gate, dg[i].received, &held)) {
                fprintf(stderr, "offc: dis: rejected a datagram of %zu bytes from %u.%u.%u.%u:%u: %s (%s)",
                        dg[i].size, a >> 24, (a >> 16) & 255, (a >> 8) & 255, a & 255, dg[i].from_port,
                        npsoff_dis_reason_name(why), npsoff_dis_reason_message(why));
                if (held) fprintf(stderr, "; %llu more not shown", (unsigned long long)held);
                fputc('\n', stderr);
            }
            if (npsoff_dis_table_count(l->table) > before &&
                npsoff_dis_gate_pass(&l->event_gate, dg[i].received, &held)) {
                /* The newest entity is the one this datagram brought: find it by its ID. */
                npsoff_dis_entity_state es;
                if (npsoff_dis_decode_entity_state(dg[i].bytes, dg[i].size, &es) == NPSOFF_DIS_OK) {
                    const npsoff_dis_entity_type *t = &es.type;
                    fprintf(stderr,
                            "offc: dis: heard %u:%u:%u '%s', type %u:%u:%u:%u:%u:%u:%u, from %u.%u.%u.%u:%u",
                            es.id.site, es.id.application, es.id.entity, es.marking, t->kind, t->domain,
                            t->country, t->category, t->subcategory, t->specific, t->extra, a >> 24,
                            (a >> 16) & 255, (a >> 8) & 255, a & 255, dg[i].from_port);
                    if (held) fprintf(stderr, " (%llu more events not shown)", (unsigned long long)held);
                    fputc('\n', stderr);
                }
            }
            if (l->a.every == 0 && why == NPSOFF_DIS_OK) {
                npsoff_dis_entity_state es;
                const npsoff_dis_remote *r;
                if (npsoff_dis_decode_entity_state(dg[i].bytes, dg[i].size, &es) == NPSOFF_DIS_OK &&
                    (r = npsoff_dis_table_find(l->table, es.id)) != NULL)
                    print_remote(l, r, dg[i].received, false);
            }
        }
    }
}

static void summary(const listener *l) {
    npsoff_dis_counts c;
    npsoff_dis_table_counts(l->table, &c);
    fprintf(
        stderr,
        "offc: dis: %llu datagrams, %llu PDUs: %llu Entity State applied, %llu detonations; %llu rejected",
        (unsigned long long)c.datagrams, (unsigned long long)c.pdus, (unsigned long long)c.accepted,
        (unsigned long long)c.detonations, (unsigned long long)c.rejected_total);
    const char *sep = " (";
    for (int r = 1; r < NPSOFF_DIS_REASON_COUNT; r++)
        if (c.rejected[r]) {
            fprintf(stderr, "%s%s %llu", sep, npsoff_dis_reason_name((npsoff_dis_reason)r),
                    (unsigned long long)c.rejected[r]);
            sep = ", ";
        }
    if (sep[0] == ',') fputc(')', stderr);
    fprintf(stderr,
            "; %llu reordered, %llu duplicated, %llu of other exercises, %llu of other PDU types, %llu "
            "turned away "
            "(table full), %llu timed out; the kernel dropped %llu\n",
            (unsigned long long)c.stale, (unsigned long long)c.duplicates,
            (unsigned long long)c.other_exercise, (unsigned long long)c.other_types,
            (unsigned long long)c.full, (unsigned long long)c.timed_out,
            (unsigned long long)npsoff_dis_socket_kernel_drops(l->socket));
    if (l->a.format == 1) {
        printf("{\"summary\":{\"datagrams\":%llu,\"pdus\":%llu,\"accepted\":%llu,\"detonations\":%llu,"
               "\"rejected\":{",
               (unsigned long long)c.datagrams, (unsigned long long)c.pdus, (unsigned long long)c.accepted,
               (unsigned long long)c.detonations);
        for (int r = 1; r < NPSOFF_DIS_REASON_COUNT; r++)
            printf("%s\"%s\":%llu", r > 1 ? "," : "", npsoff_dis_reason_name((npsoff_dis_reason)r),
                   (unsigned long long)c.rejected[r]);
        printf("},\"reordered\":%llu,\"duplicated\":%llu,\"other_exercise\":%llu,\"other_types\":%llu,"
               "\"full\":%llu,"
               "\"timed_out\":%llu,\"kernel_dropped\":%llu}}\n",
               (unsigned long long)c.stale, (unsigned long long)c.duplicates,
               (unsigned long long)c.other_exercise, (unsigned long long)c.other_types,
               (unsigned long long)c.full, (unsigned long long)c.timed_out,
               (unsigned long long)npsoff_dis_socket_kernel_drops(l->socket));
    }
}

/* --dis-aoi: the groups of the cells around --dis-aoi-at, and not the first group (which the
 * socket joined when it opened) unless it is one of them. */
static int join_areas(listener *l) {
    double at[3] = {l->a.aoi_at[0], 0, l->a.aoi_at[1]};
    uint32_t groups[9];
    size_t n = npsoff_dis_aoi_groups_near(&l->a.aoi, at, l->a.aoi_radius, groups, 9);
    bool base = false;
    for (size_t k = 0; k < n; k++) {
        if (groups[k] == l->a.aoi.base) {
            base = true;
            continue;
        }
        if (npsoff_dis_socket_join(l->socket, groups[k]) != NPSOFF_OK) {
            uint32_t g = groups[k];
            fprintf(stderr, "offc: dis listen: cannot join the multicast group %u.%u.%u.%u: %s\n", g >> 24,
                    (g >> 16) & 255, (g >> 8) & 255, g & 255, strerror(errno));
            return CLI_EXIT_USAGE;
        }
    }
    if (!base) npsoff_dis_socket_leave(l->socket, l->a.aoi.base);
    fprintf(stderr,
            "offc: dis: areas of interest: hearing the %zu groups of the cells within %u of %.9g,%.9g:", n,
            l->a.aoi_radius, l->a.aoi_at[0], l->a.aoi_at[1]);
    for (size_t k = 0; k < n; k++)
        fprintf(stderr, " %u.%u.%u.%u", groups[k] >> 24, (groups[k] >> 16) & 255, (groups[k] >> 8) & 255,
                groups[k] & 255);
    fputc('\n', stderr);
    return CLI_EXIT_OK;
}

static int run(listener *l) {
    npsoff_dis_socket_def sd = npsoff_dis_socket_default_def();
    sd.address = l->a.address;
    sd.port = l->a.port;
    sd.interface = l->a.interface;
    char msg[512];
    if (npsoff_dis_socket_open(&sd, &l->socket, msg, sizeof msg) != NPSOFF_OK) {
        fprintf(stderr, "offc: dis listen: %s\n", msg);
        return CLI_EXIT_USAGE;
    }
    if (npsoff_dis_frame_create(&l->a.origin, &l->frame, msg, sizeof msg) != NPSOFF_OK) {
        fprintf(stderr, "offc: dis listen: %s\n", msg);
        return CLI_EXIT_USAGE;
    }
    npsoff_dis_table_def td = npsoff_dis_table_default_def();
    td.capacity = l->a.max_entities;
    td.any_exercise = l->a.exercise == 0;
    td.exercise = (uint8_t)l->a.exercise;
    if (npsoff_dis_table_create(&td, &l->table) != NPSOFF_OK) {
        fputs("offc: out of memory\n", stderr);
        return CLI_EXIT_USAGE;
    }
    if (l->a.has_aoi && join_areas(l) != CLI_EXIT_OK) return CLI_EXIT_USAGE;
    npsoff_dis_gate_init(&l->reject_gate, 10, 5);
    npsoff_dis_gate_init(&l->event_gate, 10, 20);
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    fprintf(stderr, "offc: dis: listening on %s:%u%s\n", l->a.address, l->a.port,
            npsoff_dis_socket_multicast(l->socket) ? " (multicast group joined)" : "");
    if (l->a.format == 0) fputs(csv_header, stdout);
    fflush(stdout);
    l->start = wall_now();
    double end = l->a.has_duration ? l->start + l->a.duration : INFINITY;
    double next = l->start + l->a.every;
    while (!stop_requested) {
        double now = wall_now();
        if (now >= end) break;
        double until = fmin(end, l->a.every > 0 ? next : end) - now;
        int ms = until > 0 ? (int)fmin(ceil(until * 1000), 1000) : 0;
        struct pollfd p = {npsoff_dis_socket_fd(l->socket), POLLIN, 0};
        int k = poll(&p, 1, ms);
        if (k < 0 && errno != EINTR) {
            fprintf(stderr, "offc: dis listen: %s\n", strerror(errno));
            break;
        }
        if (k > 0) receive_all(l);
        now = wall_now();
        npsoff_dis_table_expire(l->table, now, on_gone, l);
        if (l->a.every > 0 && now >= next) {
            /* Each sample is at the tick's own time, so the rows keep a steady rate however late
             * the wake-up was; a tick missed altogether is skipped, not printed twice. */
            double tick = next;
            size_t cursor = 0;
            const npsoff_dis_remote *r;
            while ((r = npsoff_dis_table_next(l->table, &cursor)) != NULL)
                print_remote(l, r, tick, true);
            while (next <= now)
                next += l->a.every;
            fflush(stdout);
        } else if (l->a.every == 0) {
            fflush(stdout);
        }
    }
    /* Stopped (by --duration or a signal): what had arrived by then counts too. */
    receive_all(l);
    summary(l);
    return CLI_EXIT_OK;
}

int cmd_dis(int argc, char **argv) {
    listener l;
    memset(&l, 0, sizeof l);
    int rc = parse(argc, argv, &l.a);
    if (rc == CLI_EXIT_OK) rc = run(&l);
    npsoff_dis_table_destroy(l.table);
    npsoff_dis_frame_destroy(l.frame);
    npsoff_dis_socket_close(l.socket);
    return rc;
}
