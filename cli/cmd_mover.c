/* cmd_mover.c - `offc mover`: the Mover Tool (mover/, docs/mover.md).  This file only reads
 * options, prints the page's URL and the tool's log lines, and opens a browser. */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L
#endif

#include <fcntl.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <unistd.h>

#include "commands.h"
#include "exitcodes.h"
#include "mover.h"
#include "options.h"
#include "sim_dis.h"

const char cmd_mover_usage[] =
    "usage: offc mover [--port N] [--bind ADDR] [--no-open] [-j N] [--dis ADDR:PORT ...] FILE...\n"
    "\n"
    "Open the Mover Tool on the files: see each object from every side (its own viewpoint\n"
    "too), tune what the compiler computed, place its forces, and save the edits back into\n"
    "the file with every comment kept.  offc reads the files, serves the page from inside\n"
    "itself on 127.0.0.1 and ::1, and prints its address, with a fresh token, alone on the\n"
    "first line of standard output; then it opens it with xdg-open when there is a display,\n"
    "and compiles the files while the page loads.\n"
    "Ctrl-C or SIGTERM stops it.  A .offb file opens read-only (save as writes its text).\n"
    "\n"
    "Options:\n"
    "  --port N      the port to listen on (default 0: a free one)\n"
    "  --bind ADDR   listen on ADDR instead of the loopback addresses (a warning: anyone who\n"
    "                can reach it and has the token can edit the files)\n"
    "  --no-open     do not open a browser\n"
    "  -j, --jobs=N  compiler threads for a large file (default: the processors online,\n"
    "                at most 8; the same results with any number, as offc lint -j)\n"
    "  --dis=ADDR:PORT\n"
    "                the test drive joins a DIS exercise (IEEE 1278.1, version 7;\n"
    "                docs/dis.md, docs/mover.md): the driven object is published as an\n"
    "                entity of its file's dis_entity_type, marked with its name, with dead\n"
    "                reckoning (at rest while the drive is paused), to a unicast host, a\n"
    "                broadcast address or a multicast group; PORT defaults to 3000 and is\n"
    "                listened to as well.  The entities heard are ghosts in the drive: boxes\n"
    "                of their size, labelled with their marking, that the driven object can\n"
    "                collide with.  Timestamps are absolute (keep the clock synchronised)\n"
    "  --dis-site=N, --dis-app=N, --exercise=N, --origin=LAT,LON,ALT, --dis-dr=NAME,\n"
    "  --dis-threshold=M, --dis-orientation-threshold=DEG, --dis-heartbeat=S,\n"
    "  --dis-ttl=N, --dis-interface=ADDR, --dis-aoi=CELL[,COLUMNS[,RADIUS]]\n"
    "                as offc sim's (offc help sim)\n"
    "  -h, --help    show this help\n"
    "\n"
    "Exit status: 0 after a clean stop, 2 for a usage error, a file that cannot be read, a\n"
    "server that cannot start or a DIS socket that cannot be opened.  docs/mover.md tells what\n"
    "the page does.\n";

typedef struct run {
    bool open;
} run;

static void on_ready(void *user, const char *url) {
    run *r = user;
    printf("%s\n", url);
    fflush(stdout);
    if (!r->open || (!getenv("DISPLAY") && !getenv("WAYLAND_DISPLAY"))) return;
    pid_t pid = fork();
    if (pid == 0) {
        int fd = open("/dev/null", O_RDWR);
        if (fd >= 0) {
            dup2(fd, 0);
            dup2(fd, 1);
            dup2(fd, 2);
        }
        execlp("xdg-open", "xdg-open", url, (char *)NULL);
        _exit(127);
    }
}

static void on_log(void *user, bool error, const char *message) {
    (void)user;
    fprintf(stderr, "offc: %s%s\n", error ? "error: " : "", message);
}

int cmd_mover(int argc, char **argv) {
    const char **files = calloc((size_t)argc, sizeof *files);
    if (!files) return CLI_EXIT_USAGE;
    size_t nfiles = 0;
    mover_options o = {NULL, 0, 0, NULL, NULL, cli_default_jobs(), getenv("OFFC_MOVER_TIMES")};
    run r = {true};
    sim_dis_args dis;
    sim_dis_args_init(&dis, "mover");
    for (int i = 1; i < argc; i++) {
        char *v;
        int drc = 0;
        if (strcmp(argv[i], "--realtime") == 0) {
            fprintf(stderr,
                    "offc mover: --realtime is offc sim's: the Mover Tool's drive always runs in real "
                    "time\n");
            free(files);
            return CLI_EXIT_USAGE;
        } else if (sim_dis_option(argc, argv, &i, &dis, &drc)) {
            if (drc != 0) {
                free(files);
                return CLI_EXIT_USAGE;
            }
        } else if (strcmp(argv[i], "--no-open") == 0) {
            r.open = false;
        } else if (strcmp(argv[i], "-j") == 0 && i + 1 < argc) {
            if (!cli_parse_jobs("mover", argv[++i], &o.threads)) {
                free(files);
                return CLI_EXIT_USAGE;
            }
        } else if (strncmp(argv[i], "-j", 2) == 0 && argv[i][2] >= '0' && argv[i][2] <= '9') {
            if (!cli_parse_jobs("mover", argv[i] + 2, &o.threads)) {
                free(files);
                return CLI_EXIT_USAGE;
            }
        } else if ((v = cli_option_value(argc, argv, &i, "--jobs"))) {
            if (!cli_parse_jobs("mover", v, &o.threads)) {
                free(files);
                return CLI_EXIT_USAGE;
            }
        } else if ((v = cli_option_value(argc, argv, &i, "--port"))) {
            char *end;
            long p = strtol(v, &end, 10);
            if (!*v || *end || p < 0 || p > 65535) {
                fprintf(stderr, "offc mover: --port '%s': a port is a whole number from 0 to 65535\n", v);
                free(files);
                return CLI_EXIT_USAGE;
            }
            o.port = (int)p;
        } else if ((v = cli_option_value(argc, argv, &i, "--bind"))) {
            if (!*v || strlen(v) > 64) {
                fprintf(stderr, "offc mover: --bind needs an address (such as 127.0.0.1)\n");
                free(files);
                return CLI_EXIT_USAGE;
            }
            o.bind = v;
        } else if (argv[i][0] == '-' && argv[i][1]) {
            fprintf(stderr, "offc mover: unknown option '%s'; try 'offc mover --help'\n", argv[i]);
            free(files);
            return CLI_EXIT_USAGE;
        } else {
            files[nfiles++] = argv[i];
        }
    }
    if (nfiles == 0) {
        fprintf(stderr, "offc mover: no files; try 'offc mover --help'\n");
        free(files);
        return CLI_EXIT_USAGE;
    }
    if (sim_dis_check(&dis) != CLI_EXIT_OK) {
        free(files);
        return CLI_EXIT_USAGE;
    }
    npsoff_dis_def def;
    if (dis.text) {
        bool multicast, broadcast;
        sim_dis_session_def(&dis, true, &def, &multicast, &broadcast);
        def.absolute_time = true;
        o.dis = &def;
        fprintf(stderr,
                "offc: dis: the driven object goes to %s:%u (%s) as site %u application %u, exercise %u, "
                "origin %.9g,%.9g,%.9g, dead reckoning %s, in real time; the entities heard there are "
                "drawn as ghosts\n",
                dis.address, dis.port, sim_dis_mode(multicast, broadcast), dis.site, dis.application,
                dis.exercise, dis.origin.latitude, dis.origin.longitude, dis.origin.altitude,
                npsoff_dis_dr_name(dis.algorithm));
    }
    o.files = files;
    o.nfiles = nfiles;
    mover_hooks hooks = {on_ready, on_log, &r};
    int rc = mover_run(&o, &hooks);
    free(files);
    return rc == 0 ? CLI_EXIT_OK : CLI_EXIT_USAGE;
}
