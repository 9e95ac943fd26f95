/* test_dis_cli.c - DIS between processes, in a network namespace of the test's own: `offc sim
 * --dis` flying the jet's test drive and `offc dis listen` hearing it, the listener's
 * dead-reckoned positions against the sender's true ones; the same through a shim that drops,
 * duplicates, reorders and truncates a fifth or more of the datagrams (the listener never
 * crashes, rejects every malformed one and converges after the next heartbeat); 10,000 entities
 * at their heartbeat on loopback; and the options' diagnostics. */
#define _GNU_SOURCE
#include <fcntl.h>
#include <malloc.h>
#include <math.h>
#include <poll.h>
#include <pthread.h>
#include <stdatomic.h>
#include <time.h>

#include "disnet.h"
#include "testcli.h"

#include "npsoff/dis.h"

static double wall(void) {
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

/* Starts offc with argv (NULL-terminated), stdout and stderr to files; returns its pid. */
static pid_t spawn(const char *out, const char *err, const char *const *argv) {
    const char *args[64];
    int n = 0;
    args[n++] = tcli_offc;
    for (; argv[n - 1] && n < 63; n++)
        args[n] = argv[n - 1];
    args[n] = NULL;
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        int fo = open(out, O_WRONLY | O_CREAT | O_TRUNC, 0600),
            fe = open(err, O_WRONLY | O_CREAT | O_TRUNC, 0600);
        if (fo < 0 || fe < 0 || dup2(fo, 1) < 0 || dup2(fe, 2) < 0) {
            fprintf(stderr, "spawn: cannot open '%s' or '%s': %s\n", out, err, strerror(errno));
            _exit(126);
        }
        dup2(open("/dev/null", O_RDONLY), 0);
        execv(tcli_offc, (char *const *)args);
        _exit(127);
    }
    return pid;
}
#define SPAWN(out, err, ...) spawn(out, err, (const char *const[]){__VA_ARGS__, NULL})

static int wait_exit(pid_t pid) {
    int status;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    if (!WIFEXITED(status))
        fail_msg("offc did not exit (signal %d)", WIFSIGNALED(status) ? WTERMSIG(status) : 0);
    return WEXITSTATUS(status);
}

/* Waits until a file holds a string (the listener saying it listens), at most 60 s: a loaded
 * machine may take long to start a process, and waiting on the condition costs an idle one
 * nothing. */
static void wait_for(const char *path, const char *what) {
    for (int i = 0; i < 6000; i++) {
        if (access(path, R_OK) != 0) {
            usleep(10000);
            continue;
        }
        char *s = tu_read_file(path, NULL);
        bool found = strstr(s, what) != NULL;
        free(s);
        if (found) return;
        usleep(10000);
    }
    fail_msg("%s never said '%s'", path, what);
}

/* ---- the sender's truth and the listener's rows ---- */

typedef struct truth {
    double t[2000], p[2000][3], pitch[2000];
    int n;
} truth;

static void read_truth(const char *csv, truth *tr) {
    tr->n = 0;
    const char *line = strchr(csv, '\n'); /* past the header */
    while (line && *++line && tr->n < 2000) {
        double v[13];
        char name[64];
        if (sscanf(line, "%lf,%63[^,],%lf,%lf,%lf,%lf,%lf,%lf", &v[0], name, &v[1], &v[2], &v[3], &v[4],
                   &v[5], &v[6]) == 8) {
            tr->t[tr->n] = v[0];
            tr->p[tr->n][0] = v[1], tr->p[tr->n][1] = v[2], tr->p[tr->n][2] = v[3];
            tr->pitch[tr->n] = v[6];
            tr->n++;
        }
        line = strchr(line, '\n');
    }
    assert_true(tr->n > 10);
}

/* The truth at time t, linearly between the steps. */
static bool truth_at(const truth *tr, double t, double p[3], double *pitch) {
    for (int i = 0; i + 1 < tr->n; i++)
        if (tr->t[i] <= t && t <= tr->t[i + 1]) {
            double a = (t - tr->t[i]) / (tr->t[i + 1] - tr->t[i]);
            for (int k = 0; k < 3; k++)
                p[k] = tr->p[i][k] + a * (tr->p[i + 1][k] - tr->p[i][k]);
            *pitch = tr->pitch[i] + a * (tr->pitch[i + 1] - tr->pitch[i]);
            return true;
        }
    return false;
}

/* The sender's timestamp of t = 0, from its "t=0 is ..., timestamp X s past the hour". */
static double start_stamp(const char *err) {
    const char *p = strstr(err, "timestamp ");
    if (!p) fail_msg("the sender did not say when t=0 is:\n%s", err);
    return strtod(p + 10, NULL);
}

/* When each of the sender's PDUs arrived, as a socket beside the listener's heard it: its
 * timestamp and the kernel's arrival time, both in seconds past the hour. */
typedef struct arrivals {
    double stamp[4096], at[4096];
    int n;
} arrivals;

static void note_arrivals(arrivals *a, const npsoff_dis_datagram *dg, size_t n) {
    for (size_t i = 0; i < n && a->n < 4096; i++) {
        npsoff_dis_entity_state es;
        if (npsoff_dis_decode_entity_state(dg[i].bytes, dg[i].size, &es) != NPSOFF_DIS_OK || es.id.site != 1)
            continue;
        a->stamp[a->n] = npsoff_dis_timestamp_seconds(es.header.timestamp);
        a->at[a->n] = fmod(dg[i].received, 3600.0);
        a->n++;
    }
}

/* s - stamp0 across the hour's wrap. */
static double since(double s, double stamp0) {
    double t = s - stamp0;
    if (t < -1800) t += 3600;
    if (t >= 1800) t -= 3600;
    return t;
}

/* Whether the listener had, at run time t, every PDU the sender had stamped by then: the newest
 * PDU stamped at or before t arrived by t.  Under load the sender's step (and so a PDU it owes)
 * can be late by more than the time its receivers' error takes to grow past the threshold: the
 * rows before it arrives are not the dead reckoning's to answer for.  NULL: every row counts. */
static bool had_pdus(const arrivals *a, double stamp0, double t) {
    if (!a) return true;
    int newest = -1;
    for (int i = 0; i < a->n; i++)
        if (since(a->stamp[i], stamp0) <= t && (newest < 0 || a->stamp[i] >= a->stamp[newest])) newest = i;
    return newest < 0 || since(a->at[newest], stamp0) <= t;
}

typedef struct compare {
    int rows;           /* rows of the listener within the run */
    int checked;        /* of them, from `from` on, when the listener had the PDUs due */
    int late;           /* ... and those when a PDU due was still on its way (not checked) */
    double worst;       /* m, over the rows checked */
    double worst_pitch; /* degrees */
} compare;

/* Each CSV row of the listener against the truth at the same time of the run. */
static compare compare_rows(const char *listener_csv, const truth *tr, double stamp0, double from,
                            const arrivals *arr) {
    compare c = {0, 0, 0, 0, 0};
    const char *line = strchr(listener_csv, '\n');
    while (line && *++line) {
        /* t,site,application,entity,marking,force,kind..extra (7),algorithm,timestamp,age,lat,lon,alt,x,y,z,
         * heading,pitch,roll,... */
        char buf[1024];
        size_t n = strcspn(line, "\n");
        if (n >= sizeof buf) n = sizeof buf - 1;
        memcpy(buf, line, n);
        buf[n] = '\0';
        char *f[40];
        int nf = 0;
        for (char *s = strtok(buf, ","); s && nf < 40; s = strtok(NULL, ","))
            f[nf++] = s;
        line = strchr(line, '\n');
        if (nf < 28) continue;
        assert_string_equal(f[4], "jet");
        assert_string_equal(f[6], "1"); /* the jet's dis_entity_type 1 2 225 1 0 0 0 */
        assert_string_equal(f[8], "225");
        double t = strtod(f[14], NULL) - stamp0;
        if (t < -1800) t += 3600;
        double p[3], pitch;
        if (!truth_at(tr, t, p, &pitch)) continue;
        c.rows++;
        if (t < from) continue;
        if (!had_pdus(arr, stamp0, t)) {
            c.late++;
            continue;
        }
        c.checked++;
        double d[3] = {strtod(f[19], NULL) - p[0], strtod(f[20], NULL) - p[1], strtod(f[21], NULL) - p[2]};
        double e = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if (e > c.worst) c.worst = e;
        double ep = fabs(strtod(f[23], NULL) - pitch);
        if (ep > c.worst_pitch) c.worst_pitch = ep;
    }
    return c;
}

static const char *const drive[] = {"--control", "throttle.trans=0.1,0,0", "--control", "stick.rot=0,0,10",
                                    "--control", "stick.rot=0,0,0@1"};

/* The receivers' dead reckoning keeps within the 1 m threshold of the truth at every step the
 * sender checks; between steps, and for the few milliseconds a PDU is on its way, it may pass
 * it by what the error grows in that time: 25 cm allows for a late wake-up on a loaded machine. */
#define TOLERANCE 1.25

/* Sends SIGTERM and waits: the listener then drains what has arrived and says what it heard. */
static int stop(pid_t pid) {
    kill(pid, SIGTERM);
    return wait_exit(pid);
}

static void test_loopback(void **state) {
    (void)state;
    /* In the test's own namespace the exercise is a multicast group, so a socket of the test
     * hears every PDU beside the listener and notes when it came; on the host's loopback it is
     * the listener's unicast port, and every row is checked (an idle machine is assumed). */
    char addr[32];
    if (disnet_multicast)
        snprintf(addr, sizeof addr, "239.5.0.1:%u", disnet_port(10));
    else
        snprintf(addr, sizeof addr, "127.0.0.1:%u", disnet_port(10));
    const char *iface = disnet_multicast ? "127.0.0.1" : "0.0.0.0";
    npsoff_dis_socket *watch = NULL;
    if (disnet_multicast) {
        npsoff_dis_socket_def d = npsoff_dis_socket_default_def();
        d.address = "239.5.0.1";
        d.port = (uint16_t)disnet_port(10);
        d.interface = "127.0.0.1";
        char msg[256];
        assert_int_equal(npsoff_dis_socket_open(&d, &watch, msg, sizeof msg), NPSOFF_OK);
    }
    /* The listener runs until told to stop, after the sender is done: however slowly the
     * sender starts, the listener hears it all. */
    pid_t l = disnet_multicast
                  ? SPAWN(at("listen.csv"), at("listen.err"), "dis", "listen", addr, "--every", "0.05",
                          "--dis-interface", iface)
                  : SPAWN(at("listen.csv"), at("listen.err"), "dis", "listen", addr, "--every", "0.05");
    wait_for(at("listen.err"), "listening");
    pid_t s = disnet_multicast
                  ? SPAWN(at("sim.csv"), at("sim.err"), "sim", "examples/jet.off", "--gravity", "9.80665",
                          "--duration", "3", "--every", "1", "--dis", addr, "--realtime", "--dis-interface",
                          iface, drive[0], drive[1], drive[2], drive[3], drive[4], drive[5])
                  : SPAWN(at("sim.csv"), at("sim.err"), "sim", "examples/jet.off", "--gravity", "9.80665",
                          "--duration", "3", "--every", "1", "--dis", addr, "--realtime", drive[0], drive[1],
                          drive[2], drive[3], drive[4], drive[5]);
    static arrivals arr;
    arr.n = 0;
    int rc = -1;
    for (;;) {
        int status;
        if (waitpid(s, &status, WNOHANG) == s) {
            rc = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
            break;
        }
        if (!watch) {
            usleep(20000);
            continue;
        }
        struct pollfd p = {npsoff_dis_socket_fd(watch), POLLIN, 0};
        poll(&p, 1, 20);
        npsoff_dis_datagram dg[64];
        size_t n = 0;
        assert_int_equal(npsoff_dis_socket_receive(watch, dg, 64, &n), NPSOFF_OK);
        note_arrivals(&arr, dg, n);
    }
    if (watch) {
        npsoff_dis_datagram dg[64];
        size_t n = 0;
        assert_int_equal(npsoff_dis_socket_receive(watch, dg, 64, &n), NPSOFF_OK);
        note_arrivals(&arr, dg, n);
    }
    char *out = tu_read_file(at("sim.csv"), NULL), *err = tu_read_file(at("sim.err"), NULL);
    if (rc != 0) fail_msg("offc sim --dis exited %d:\n%s", rc, err);
    assert_int_equal(stop(l), 0);
    assert_non_null(strstr(err, "entity 1:1:1 'jet', type 1:2:225:1:0:0:0"));
    truth tr;
    read_truth(out, &tr);
    char *rows = tu_read_file(at("listen.csv"), NULL);
    char *lerr = tu_read_file(at("listen.err"), NULL);
    compare c = compare_rows(rows, &tr, start_stamp(err), 0, watch ? &arr : NULL);
    fprintf(stderr,
            "loopback: %d rows, %d checked, %d while a PDU due was on its way; worst position error %.3f m, "
            "pitch %.3f deg (measured under load)\n",
            c.rows, c.checked, c.late, c.worst, c.worst_pitch);
    assert_true(c.rows >= 40); /* 3 s at 20 rows a second, less the start */
    /* Most rows are checked even on a loaded machine (a late PDU costs the rows of its delay). */
    assert_true(c.checked >= 20 && c.checked * 2 >= c.rows);
    assert_true(c.worst <= TOLERANCE);
    assert_true(c.worst_pitch <= 3 + 0.25);
    /* The sender's own account: far fewer PDUs than steps, and the listener heard each. */
    unsigned long long sent = 0;
    const char *p = strstr(err, "sent ");
    assert_non_null(p);
    sent = strtoull(p + 5, NULL, 10);
    assert_true(sent >= 2 && sent < 100);
    if (watch) assert_int_equal(arr.n, (int)sent);
    assert_non_null(strstr(lerr, "heard 1:1:1 'jet', type 1:2:225:1:0:0:0"));
    char want[96];
    snprintf(want, sizeof want, "%llu Entity State applied", sent);
    if (!strstr(lerr, want)) fail_msg("the listener did not apply all %llu PDUs:\n%s", sent, lerr);
    assert_non_null(strstr(lerr, "0 rejected"));
    npsoff_dis_socket_close(watch);
    free(rows);
    free(lerr);
    free(out);
    free(err);
}

/* ---- the fault-injecting shim ---- */

typedef struct shim_counts {
    int passed, dropped, duplicated, reordered, truncated, garbage;
    int during; /* datagrams that came in while the faults were on */
} shim_counts;

static uint64_t shim_rng = 20240618;
static double shim_unit(void) {
    shim_rng = shim_rng * 6364136223846793005ull + 1442695040888963407ull;
    return (double)(shim_rng >> 11) / 9007199254740992.0;
}

/* Sends a whole datagram on, noting when: the listener has it from then on. */
static void forward(npsoff_dis_socket *out, const uint8_t *bytes, size_t n, arrivals *arr) {
    npsoff_dis_socket_send(out, bytes, n);
    npsoff_dis_datagram dg = {bytes, n, false, 0, 0, wall()};
    note_arrivals(arr, &dg, 1);
}

/* Relays datagrams from in to out for as long as the sender runs: for `faulty` seconds from the
 * first datagram (however late the sender starts) with faults, then cleanly.  arr gets when each
 * whole PDU went on. */
static shim_counts run_shim(npsoff_dis_socket *in, npsoff_dis_socket *out, pid_t sender, double faulty,
                            arrivals *arr) {
    shim_counts c = {0, 0, 0, 0, 0, 0, 0};
    uint8_t held[NPSOFF_DIS_MAX_PDU];
    size_t nheld = 0;
    double start = INFINITY;
    bool done = false;
    while (!done) {
        int status;
        done = waitpid(sender, &status, WNOHANG) == sender;
        if (done) assert_true(WIFEXITED(status) && WEXITSTATUS(status) == 0);
        struct pollfd p = {npsoff_dis_socket_fd(in), POLLIN, 0};
        poll(&p, 1, done ? 200 : 20);
        npsoff_dis_datagram dg[64];
        size_t n = 0;
        assert_int_equal(npsoff_dis_socket_receive(in, dg, 64, &n), NPSOFF_OK);
        if (n && start == INFINITY) start = wall();
        bool impair = start == INFINITY || wall() - start < faulty;
        for (size_t i = 0; i < n; i++) {
            /* In every ten datagrams: two dropped, one duplicated, one held back and sent after
             * the next, one cut short, five passed. */
            static const double pattern[10] = {0.9, 0.1, 0.9, 0.25, 0.15, 0.35, 0.9, 0.45, 0.9, 0.9};
            double r = pattern[c.during % 10];
            c.during += impair;
            if (!impair || r >= 0.5) {
                forward(out, dg[i].bytes, dg[i].size, arr);
                c.passed++;
            } else if (r < 0.2) {
                c.dropped++;
            } else if (r < 0.3) {
                forward(out, dg[i].bytes, dg[i].size, arr);
                forward(out, dg[i].bytes, dg[i].size, arr);
                c.duplicated++;
                continue;
            } else if (r < 0.4 && !nheld) {
                memcpy(held, dg[i].bytes, dg[i].size); /* sent after the next one */
                nheld = dg[i].size;
                c.reordered++;
                continue;
            } else {
                size_t cut = (size_t)(shim_unit() * (double)dg[i].size);
                npsoff_dis_socket_send(out, dg[i].bytes, cut);
                c.truncated++;
            }
            if (nheld) {
                forward(out, held, nheld, arr);
                nheld = 0;
            }
        }
        if (!impair && nheld) {
            forward(out, held, nheld, arr);
            nheld = 0;
        }
        /* Now and then a datagram of noise: no DIS version starts with 0xFF. */
        if (impair && shim_unit() < 0.05) {
            uint8_t noise[200];
            noise[0] = 0xFF;
            for (size_t k = 1; k < sizeof noise; k++)
                noise[k] = (uint8_t)(shim_unit() * 256);
            npsoff_dis_socket_send(out, noise, 1 + (size_t)(shim_unit() * 199));
            c.garbage++;
        }
    }
    return c;
}

static unsigned long long summary_field(const char *json, const char *key) {
    char k[64];
    snprintf(k, sizeof k, "\"%s\":", key);
    const char *p = strstr(json, "{\"summary\"");
    if (!p || !(p = strstr(p, k))) fail_msg("no %s in the summary:\n%s", key, json);
    return strtoull(p + strlen(k), NULL, 10);
}

static void test_faults(void **state) {
    (void)state;
    char in_port[32], out_port[32];
    snprintf(in_port, sizeof in_port, "127.0.0.1:%u", disnet_port(11));
    snprintf(out_port, sizeof out_port, "127.0.0.1:%u", disnet_port(12));
    npsoff_dis_socket_def d = npsoff_dis_socket_default_def();
    d.address = "127.0.0.1";
    d.port = (uint16_t)disnet_port(11);
    npsoff_dis_socket *in, *out;
    char msg[256];
    assert_int_equal(npsoff_dis_socket_open(&d, &in, msg, sizeof msg), NPSOFF_OK);
    d.port = (uint16_t)disnet_port(12);
    d.send_only = true;
    assert_int_equal(npsoff_dis_socket_open(&d, &out, msg, sizeof msg), NPSOFF_OK);
    /* The listener runs until told to stop, after the sender is done. */
    pid_t l = SPAWN(at("listen.json"), at("listen.err"), "dis", "listen", out_port, "--every", "0.05",
                    "--format", "json");
    wait_for(at("listen.err"), "listening");
    /* First-order dead reckoning and a 2 cm threshold: some ten PDUs a second while the
     * trimmed jet speeds up at 5 m/s^2 (its full throttle), so that three seconds see every kind
     * of fault. */
    pid_t s = SPAWN(at("sim.csv"), at("sim.err"), "sim", "examples/jet.off", "--gravity", "9.80665",
                    "--duration", "5", "--every", "1", "--dis", in_port, "--realtime", "--dis-heartbeat",
                    "0.5", "--dis-threshold", "0.02", "--dis-dr", "fpw", drive[0], drive[1], drive[2],
                    drive[3], drive[4], drive[5]);
    static arrivals arr;
    arr.n = 0;
    shim_counts c = run_shim(in, out, s, 3.0, &arr);
    assert_int_equal(stop(l), 0); /* it never crashed */
    fprintf(stderr, "faults: %d passed, %d dropped, %d duplicated, %d reordered, %d truncated, %d noise\n",
            c.passed, c.dropped, c.duplicated, c.reordered, c.truncated, c.garbage);
    assert_true(c.dropped >= 2 && c.duplicated && c.reordered && c.truncated);
    assert_true(c.during >= 20 && c.dropped * 5 >= c.during - 4); /* 20 % of what came in while impairing */
    char *json = tu_read_file(at("listen.json"), NULL);
    /* Every malformed datagram was rejected: as many as the shim cut or made up, no more. */
    unsigned long long rejected = 0;
    const char *r = strstr(json, "\"rejected\":{");
    assert_non_null(r);
    for (r += 12; *r && *r != '}'; r++)
        if (*r == ':') rejected += strtoull(r + 1, NULL, 10);
    assert_int_equal(rejected, (unsigned long long)(c.truncated + c.garbage));
    assert_true(summary_field(json, "duplicated") >= 1);
    assert_true(summary_field(json, "reordered") >= 1);
    assert_int_equal(summary_field(json, "kernel_dropped"), 0);
    /* After the faults stop at 3 s, the next heartbeat (0.5 s) puts the listener right. */
    char *serr = tu_read_file(at("sim.err"), NULL), *scsv = tu_read_file(at("sim.csv"), NULL);
    truth tr;
    read_truth(scsv, &tr);
    double stamp0 = start_stamp(serr), worst = 0;
    int late = 0, unchecked = 0;
    for (const char *p = json; (p = strstr(p, "{\"t\":")); p++) {
        const char *ts = strstr(p, "\"timestamp\":"), *w = strstr(p, "\"world\":[");
        if (!ts || !w) break;
        double t = strtod(ts + 12, NULL) - stamp0, x[3], q[3], pitch;
        if (t < -1800) t += 3600;
        if (sscanf(w + 9, "%lf,%lf,%lf", &x[0], &x[1], &x[2]) != 3 || t < 3.55 ||
            !truth_at(&tr, t, q, &pitch))
            continue;
        if (!had_pdus(&arr, stamp0, t)) { /* a PDU due was still on its way (see had_pdus) */
            unchecked++;
            continue;
        }
        double e = sqrt((x[0] - q[0]) * (x[0] - q[0]) + (x[1] - q[1]) * (x[1] - q[1]) +
                        (x[2] - q[2]) * (x[2] - q[2]));
        if (e > worst) worst = e;
        late++;
    }
    fprintf(
        stderr,
        "faults: %d rows after the faults and a heartbeat (%d more while a PDU due was on its way), worst "
        "error %.3f m (measured under load)\n",
        late, unchecked, worst);
    assert_true(late >= 6);
    assert_true(worst <= 0.02 + (TOLERANCE - 1));
    free(json);
    free(serr);
    free(scsv);
    npsoff_dis_socket_close(in);
    npsoff_dis_socket_close(out);
}

/* ---- 10,000 entities ---- */

enum { NLOAD = 10000 };

/* The sender: every entity's heartbeat PDU, 1 s apart, entity i starting at i x 0.1 ms, for
 * 2.05 s; returns how many it sent (through a pipe to the parent). */
static void load_sender(unsigned port, int fd) {
    npsoff_dis_socket_def d = npsoff_dis_socket_default_def();
    d.address = "127.0.0.1";
    d.port = (uint16_t)port;
    d.send_only = true;
    npsoff_dis_socket *s;
    if (npsoff_dis_socket_open(&d, &s, NULL, 0) != NPSOFF_OK) _exit(3);
    static npsoff_dis_local local[NLOAD];
    for (int i = 0; i < NLOAD; i++) {
        npsoff_dis_local_def ld = npsoff_dis_local_default_def();
        ld.id = (npsoff_dis_entity_id){7, 7, (uint16_t)(i + 1)};
        ld.type = (npsoff_dis_entity_type){1, 1, 225, 1, 0, 0, 0};
        ld.timing.heartbeat = 0.999; /* 1 s apart, less the rounding of round + i x 0.1 ms */
        ld.marking = "LOAD";
        if (npsoff_dis_local_init(&local[i], &ld) != NPSOFF_OK) _exit(4);
    }
    double start = wall();
    uint64_t sent = 0;
    for (int round = 0; round < 3; round++)
        for (int i = 0; i < NLOAD; i++) {
            double t = round + i * 1e-4;
            if (t > 2.05) break;
            while (wall() - start < t - 0.001)
                usleep(500);
            npsoff_dis_truth tr;
            memset(&tr, 0, sizeof tr);
            tr.position[0] = 6378137.0 + 10.0 * t;
            tr.position[1] = i;
            tr.velocity[0] = 10;
            tr.orientation[0] = tr.orientation[4] = tr.orientation[8] = 1;
            uint8_t b[NPSOFF_DIS_ENTITY_STATE_SIZE];
            size_t n = 0;
            if (npsoff_dis_local_update(&local[i], t, npsoff_dis_timestamp(t, false), &tr, b, &n) ==
                NPSOFF_DIS_SEND_NONE)
                _exit(5); /* every one is due: its first PDU, then each heartbeat */
            if (npsoff_dis_socket_send(s, b, n) != NPSOFF_OK) _exit(6);
            sent++;
        }
    npsoff_dis_socket_close(s);
    if (write(fd, &sent, sizeof sent) != (ssize_t)sizeof sent) _exit(7);
    _exit(0);
}

static void test_load(void **state) {
    (void)state;
    unsigned port = disnet_port(13);
    npsoff_dis_socket_def d = npsoff_dis_socket_default_def();
    d.address = "127.0.0.1";
    d.port = (uint16_t)port;
    d.receive_buffer = 16 << 20;
    npsoff_dis_socket *rx;
    char msg[256];
    assert_int_equal(npsoff_dis_socket_open(&d, &rx, msg, sizeof msg), NPSOFF_OK);
    npsoff_dis_table_def td = npsoff_dis_table_default_def();
    td.capacity = NLOAD;
    td.timing.heartbeat = 1;
    npsoff_dis_table *table;
    assert_int_equal(npsoff_dis_table_create(&td, &table), NPSOFF_OK);
    int fds[2];
    assert_int_equal(pipe(fds), 0);
    pid_t child = fork();
    assert_true(child >= 0);
    if (child == 0) load_sender(port, fds[1]);
    close(fds[1]);
    uint64_t received = 0;
    size_t heap_warm = 0, heap_end = 0;
    bool done = false;
    double quiet_since = 0;
    while (true) {
        int status;
        if (!done && waitpid(child, &status, WNOHANG) == child) {
            assert_true(WIFEXITED(status));
            assert_int_equal(WEXITSTATUS(status), 0);
            done = true;
            quiet_since = wall();
        }
        struct pollfd p = {npsoff_dis_socket_fd(rx), POLLIN, 0};
        poll(&p, 1, 50);
        npsoff_dis_datagram dg[64];
        size_t n = 0;
        assert_int_equal(npsoff_dis_socket_receive(rx, dg, 64, &n), NPSOFF_OK);
        for (size_t i = 0; i < n; i++) {
            double now = dg[i].received;
            assert_int_equal(npsoff_dis_table_receive(table, dg[i].bytes, dg[i].size, now, NULL, NULL),
                             NPSOFF_DIS_OK);
            received++;
            if (received == 2000) heap_warm = mallinfo2().uordblks;
        }
        if (n) quiet_since = wall();
        if (done && wall() - quiet_since > 0.3) break;
    }
    heap_end = mallinfo2().uordblks;
    uint64_t sent = 0;
    assert_int_equal(read(fds[0], &sent, sizeof sent), (ssize_t)sizeof sent);
    close(fds[0]);
    uint64_t dropped = npsoff_dis_socket_kernel_drops(rx);
    npsoff_dis_counts c;
    npsoff_dis_table_counts(table, &c);
    fprintf(
        stderr,
        "load: %d entities, %llu PDUs sent, %llu received, %llu dropped by the kernel, %zu entities known "
        "(measured under load)\n",
        NLOAD, (unsigned long long)sent, (unsigned long long)received, (unsigned long long)dropped,
        npsoff_dis_table_count(table));
    assert_true(sent >= 2 * NLOAD);
    /* Nothing lost but what the kernel says it dropped, and our code dropped none. */
    assert_int_equal(received + dropped, sent);
    assert_int_equal(c.accepted, received);
    assert_int_equal(c.rejected_total + c.full + c.stale + c.duplicates, 0);
    assert_int_equal(npsoff_dis_table_count(table), NLOAD);
    /* Memory bounded: receiving and applying allocates nothing once warmed up. */
    assert_int_equal(heap_end, heap_warm);
    npsoff_dis_table_destroy(table);
    npsoff_dis_socket_close(rx);
}

/* ---- collisions with ghosts ---- */

/* A remote entity moving by dead reckoning: a thread sending the Entity State PDUs of a box
 * (kind 0: the 5 m stand-in, docs/dis.md "Ghosts") gliding along world +X at `speed` m/s from
 * x0 (FPW, absolute timestamps), as another simulator would, until told to stop. */
typedef struct glider {
    pthread_t thread;
    atomic_bool stop;
    double x0, speed, start;
    const char *group;
    unsigned port;
    int sent;
} glider;

static void *glider_main(void *arg) {
    glider *g = arg;
    npsoff_dis_socket_def d = npsoff_dis_socket_default_def();
    d.address = g->group;
    d.port = (uint16_t)g->port;
    d.interface = "127.0.0.1";
    d.send_only = true;
    npsoff_dis_socket *s;
    npsoff_dis_frame *frame;
    npsoff_dis_geodetic o = {0, 0, 0};
    if (npsoff_dis_socket_open(&d, &s, NULL, 0) != NPSOFF_OK ||
        npsoff_dis_frame_create(&o, &frame, NULL, 0) != NPSOFF_OK)
        return NULL;
    npsoff_dis_local_def ld = npsoff_dis_local_default_def();
    ld.id = (npsoff_dis_entity_id){9, 9, 1};
    ld.marking = "WALL";
    ld.algorithm = NPSOFF_DIS_DR_FPW;
    ld.timing.heartbeat = 0.2;
    npsoff_dis_local l;
    npsoff_dis_local_init(&l, &ld);
    while (!atomic_load(&g->stop)) {
        double now = wall(), w[3] = {g->x0 + g->speed * (now - g->start), 0, 0}, v[3] = {g->speed, 0, 0};
        double q[4] = {1, 0, 0, 0};
        npsoff_dis_truth tr;
        memset(&tr, 0, sizeof tr);
        npsoff_dis_world_to_geocentric(frame, w, tr.position);
        npsoff_dis_world_vector_to_geocentric(frame, v, tr.velocity);
        npsoff_dis_quat_to_geocentric(frame, q, tr.orientation);
        uint8_t b[NPSOFF_DIS_ENTITY_STATE_SIZE];
        size_t n = 0;
        if (npsoff_dis_local_update(&l, now - g->start, npsoff_dis_timestamp(now, true), &tr, b, &n) !=
                NPSOFF_DIS_SEND_NONE &&
            npsoff_dis_socket_send(s, b, n) == NPSOFF_OK)
            g->sent++;
        usleep(5000);
    }
    npsoff_dis_frame_destroy(frame);
    npsoff_dis_socket_close(s);
    return NULL;
}

/* A ball (the cube's bounding sphere, elasticity 0.5, no gravity) at rest at the origin, and a
 * remote entity's box gliding into it at 2 m/s: the contact solver takes the ghost as a body of
 * infinite mass moving at its dead-reckoned velocity, so the ball leaves at (1 + e) 2 = 3 m/s
 * along X (e the smaller elasticity: the ball's 0.5, the ghost's 1), and nothing else. */
static void test_ghost_collision(void **state) {
    (void)state;
    if (!disnet_multicast) skip();
    char *cube = tu_read_file("examples/cube.off", NULL);
    char *p = strstr(cube, "defphysics\n");
    assert_non_null(p);
    FILE *f = fopen(at("ball.off"), "w");
    assert_non_null(f);
    fprintf(f, "%.*sdefphysics\n    collision_shape sphere\n%s", (int)(p - cube), cube, p + 11);
    fclose(f);
    free(cube);
    char addr[32];
    snprintf(addr, sizeof addr, "239.4.0.1:%u", disnet_port(15));
    pid_t sim = SPAWN(at("ball.csv"), at("ball.err"), "sim", at("ball.off"), "--duration", "4", "--every",
                      "10", "--dis", addr, "--dis-interface", "127.0.0.1", "--realtime", "--dis-site", "3");
    wait_for(at("ball.err"), "publishing");
    /* Its front face 2.6 m from the ball's surface when the sender starts: the two meet some 1.3
     * s later, within the run whatever the load. */
    glider g = {.x0 = -6, .speed = 2, .start = wall(), .group = "239.4.0.1", .port = disnet_port(15)};
    atomic_store(&g.stop, false);
    assert_int_equal(pthread_create(&g.thread, NULL, glider_main, &g), 0);
    int rc = wait_exit(sim);
    atomic_store(&g.stop, true);
    pthread_join(g.thread, NULL);
    char *out = tu_read_file(at("ball.csv"), NULL), *err = tu_read_file(at("ball.err"), NULL);
    if (rc != 0) fail_msg("offc sim exited %d:\n%s", rc, err);
    assert_true(g.sent >= 2);
    /* The run heard the wall (one entity) and the ball left it. */
    assert_non_null(strstr(err, "heard 1 entities"));
    const char *last = out + strlen(out) - 1;
    while (last > out && last[-1] != '\n')
        last--;
    double t, x, y, z, roll, yaw, pitch, vx, vy, vz, wx, wy, wz;
    assert_int_equal(sscanf(last, "%lf,ball,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &t, &x, &y, &z,
                            &roll, &yaw, &pitch, &vx, &vy, &vz, &wx, &wy, &wz),
                     13);
    fprintf(stderr,
            "ghost collision: at t=%g the ball is at x=%g moving at %.17g m/s (%d PDUs from the wall)\n", t,
            x, vx, g.sent);
    fprintf(stderr, "ghost collision: across %g %g, turning %g %g %g\n", vy, vz, wx, wy, wz);
    assert_true(fabs(vx - 3) <= 1e-9);
    /* Across and turning: only what the PDU's float32 velocity, turned from geocentric axes and
     * back, leaves of the wall's (a few parts in 10^8 of 2 m/s). */
    assert_true(fabs(vy) <= 1e-6 && fabs(vz) <= 1e-6);
    assert_true(fabs(wx) <= 1e-6 && fabs(wy) <= 1e-6 && fabs(wz) <= 1e-6);
    assert_true(fabs(y) <= 1e-5 && fabs(z) <= 1e-5);
    assert_true(x > 0);
    free(out);
    free(err);
}

/* ---- areas of interest ---- */

/* Writes the cube at a location, named by its file. */
static void cube_at(const char *name, const char *location) {
    char *cube = tu_read_file("examples/cube.off", NULL);
    char *p = strstr(cube, "defphysics\n");
    assert_non_null(p);
    FILE *f = fopen(at(name), "w");
    assert_non_null(f);
    fprintf(f, "%.*sdefphysics\n    location %s\n%s", (int)(p - cube), cube, location, p + 11);
    fclose(f);
    free(cube);
}

/* NPSNET-style areas of interest over loopback multicast: cells of 100 m from 239.6.0.0, two
 * cubes 500 m apart (rows 2 and 7 of the grid: groups 239.6.0.32 and 239.6.0.112), a listener
 * around each: each hears its own cube only; a listener of the first group alone (the cell at
 * the origin) hears neither. */
static void test_aoi(void **state) {
    (void)state;
    if (!disnet_multicast) skip();
    cube_at("alpha.off", "250 0 0");
    cube_at("bravo.off", "750 0 0");
    char addr[32];
    snprintf(addr, sizeof addr, "239.6.0.0:%u", disnet_port(16));
    pid_t la = SPAWN(at("a.csv"), at("a.err"), "dis", "listen", addr, "--every", "0", "--dis-interface",
                     "127.0.0.1", "--dis-aoi", "100", "--dis-aoi-at", "250,0");
    pid_t lb = SPAWN(at("b.csv"), at("b.err"), "dis", "listen", addr, "--every", "0", "--dis-interface",
                     "127.0.0.1", "--dis-aoi", "100,16,1", "--dis-aoi-at", "750,0");
    pid_t l0 = SPAWN(at("0.csv"), at("0.err"), "dis", "listen", addr, "--every", "0", "--dis-interface",
                     "127.0.0.1");
    wait_for(at("a.err"), "listening");
    wait_for(at("b.err"), "listening");
    wait_for(at("0.err"), "listening");
    char *out, *err;
    int rc = TCLI_RUN(NULL, &out, &err, "sim", at("alpha.off"), at("bravo.off"), "--duration", "1.2",
                      "--every", "100", "--dis", addr, "--dis-interface", "127.0.0.1", "--dis-aoi", "100",
                      "--realtime", "--dis-heartbeat", "0.2");
    if (rc != 0) fail_msg("offc sim --dis-aoi exited %d:\n%s", rc, err);
    assert_non_null(strstr(err, "areas of interest: cells of 100 m, 16 x 16 groups from 239.6.0.0"));
    assert_int_equal(stop(la), 0);
    assert_int_equal(stop(lb), 0);
    assert_int_equal(stop(l0), 0);
    char *ea = tu_read_file(at("a.err"), NULL), *eb = tu_read_file(at("b.err"), NULL),
         *e0 = tu_read_file(at("0.err"), NULL);
    /* rows 1 to 3, columns 15, 0 and 1, around 250,0 */
    assert_non_null(strstr(ea, "hearing the 9 groups of the cells within 1 of 250,0:"));
    assert_non_null(strstr(ea, " 239.6.0.32"));
    assert_non_null(strstr(ea, "heard 1:1:1 'alpha'"));
    assert_null(strstr(ea, "'bravo'"));
    assert_non_null(strstr(eb, " 239.6.0.112"));
    assert_non_null(strstr(eb, "heard 1:1:2 'bravo'"));
    assert_null(strstr(eb, "'alpha'"));
    assert_non_null(strstr(e0, "0 datagrams"));
    /* Every PDU reached its listener: the two cubes, alike, sent half the run's PDUs each (their
     * first and their heartbeats, 0.2 s apart), and each listener applied those of its own. */
    const char *sent = strstr(err, "offc: dis: sent ");
    assert_non_null(sent);
    unsigned long long n = strtoull(sent + 16, NULL, 10);
    assert_true(n >= 6 && n % 2 == 0);
    char want[64];
    snprintf(want, sizeof want, "%llu Entity State applied", n / 2);
    if (!strstr(ea, want) || !strstr(eb, want)) fail_msg("%s expected of each:\n%s\n%s", want, ea, eb);
    fprintf(stderr, "aoi: %llu PDUs sent, half heard by each listener, none by the first group's\n", n);
    free(ea), free(eb), free(e0), free(out), free(err);
    /* The diagnostics: areas of interest need a multicast group, and a grid that fits. */
    assert_int_equal(
        TCLI_RUN(NULL, &out, &err, "sim", "examples/jet.off", "--dis", "127.0.0.1", "--dis-aoi", "100"), 2);
    assert_non_null(strstr(err, "--dis-aoi needs --dis to be a multicast group"));
    free(out), free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "dis", "listen", "239.255.255.0", "--dis-aoi", "100,32"), 2);
    assert_non_null(strstr(err, "32 x 32 groups from 239.255.255.0 pass 239.255.255.255"));
    free(out), free(err);
    assert_int_equal(
        TCLI_RUN(NULL, &out, &err, "sim", "examples/jet.off", "--dis", "239.1.0.0", "--dis-aoi", "100,16,2"),
        2);
    assert_non_null(strstr(err, "--dis-aoi '100,16,2': takes CELL[,COLUMNS[,RADIUS]]"));
    free(out), free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "dis", "listen", "239.1.0.0", "--dis-aoi-at", "1,2"), 2);
    assert_non_null(strstr(err, "--dis-aoi-at needs --dis-aoi"));
    free(out), free(err);
}

/* ---- the options ---- */

static void test_options(void **state) {
    (void)state;
    char *out, *err;
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "dis"), 2);
    assert_non_null(strstr(err, "'dis' needs a subcommand: listen"));
    free(out), free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "dis", "lisen", "1.2.3.4"), 2);
    assert_non_null(strstr(err, "did you mean 'listen'?"));
    free(out), free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "dis", "listen", "1.2.3:3000"), 2);
    assert_non_null(strstr(err, "'1.2.3' is not an IPv4 address"));
    free(out), free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "dis", "listen", "127.0.0.1", "--every", "-1"), 2);
    assert_non_null(strstr(err, "--every takes a finite number of seconds >= 0, not '-1'"));
    free(out), free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", "examples/jet.off", "--dis-site", "3"), 2);
    assert_non_null(strstr(err, "--dis-site needs --dis ADDR:PORT"));
    free(out), free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", "examples/jet.off", "--dis", "127.0.0.1:70000"), 2);
    assert_non_null(strstr(err, "no port from 1 to 65535"));
    free(out), free(err);
    assert_int_equal(
        TCLI_RUN(NULL, &out, &err, "sim", "examples/jet.off", "--dis", "127.0.0.1", "--dis-dr", "rvx"), 2);
    assert_non_null(strstr(err, "unknown dead-reckoning algorithm 'rvx'; did you mean 'rvw'?"));
    free(out), free(err);
    assert_int_equal(
        TCLI_RUN(NULL, &out, &err, "sim", "examples/jet.off", "--dis", "127.0.0.1", "--origin", "91,0,0"), 2);
    assert_non_null(strstr(err, "--origin '91,0,0'"));
    free(out), free(err);
    /* offc mover reads the same DIS options, but --realtime: its drive always is. */
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "mover", "--no-open", "--realtime", "--dis", "127.0.0.1",
                              "examples/jet.off"),
                     2);
    assert_non_null(strstr(err, "--realtime is offc sim's: the Mover Tool's drive always runs in real time"));
    free(out), free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "mover", "--no-open", "--dis-site", "3", "examples/jet.off"),
                     2);
    assert_string_equal(err, "offc: --dis-site needs --dis ADDR:PORT\n"
                             "Try 'offc mover --help' for more information.\n");
    free(out), free(err);
    assert_int_equal(
        TCLI_RUN(NULL, &out, &err, "mover", "--no-open", "--dis", "239.1.2.3:0", "examples/jet.off"), 2);
    assert_non_null(strstr(err, "no port from 1 to 65535"));
    /* its messages point at its own help, not offc sim's */
    assert_non_null(strstr(err, "\nTry 'offc mover --help' for more information.\n"));
    free(out), free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "mover", "--no-open", "--dis", "127.0.0.1", "--dis-site", "0",
                              "examples/jet.off"),
                     2);
    assert_string_equal(err, "offc: --dis-site '0': takes a site number from 1 to 65534\n"
                             "Try 'offc mover --help' for more information.\n");
    free(out), free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "mover", "--no-open", "--dis", "127.0.0.1", "--dis-aoi", "50",
                              "examples/jet.off"),
                     2);
    assert_non_null(strstr(err, "--dis-aoi needs --dis to be a multicast group"));
    free(out), free(err);
    /* Without --realtime the run goes as fast as it can and says what it sent. */
    char port[32];
    snprintf(port, sizeof port, "127.0.0.1:%u", disnet_port(14));
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "sim", "examples/jet.off", "--duration", "1", "--dis", port),
                     0);
    assert_non_null(strstr(err, "timestamps from simulated time"));
    assert_non_null(strstr(err, "offc: dis: sent "));
    free(out), free(err);
    /* A listener that hears nothing says so, and exits 0. */
    assert_int_equal(
        TCLI_RUN(NULL, &out, &err, "dis", "listen", port, "--duration", "0.2", "--format", "json"), 0);
    assert_non_null(strstr(out, "{\"summary\":{\"datagrams\":0,"));
    free(out), free(err);
}

int main(int argc, char **argv) {
    (void)argc;
    disnet_init();
    tcli_init(argv[0], "offc-dis");
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_loopback, tcli_scratch_setup, tcli_scratch_teardown),
        cmocka_unit_test_setup_teardown(test_faults, tcli_scratch_setup, tcli_scratch_teardown),
        cmocka_unit_test_setup_teardown(test_load, tcli_scratch_setup, tcli_scratch_teardown),
        cmocka_unit_test_setup_teardown(test_ghost_collision, tcli_scratch_setup, tcli_scratch_teardown),
        cmocka_unit_test_setup_teardown(test_aoi, tcli_scratch_setup, tcli_scratch_teardown),
        cmocka_unit_test_setup_teardown(test_options, tcli_scratch_setup, tcli_scratch_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
