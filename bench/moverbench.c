/* moverbench.c - the Mover Tool's server side, measured: the recompile after an edit (the
 * whole path of an edit message: the token edit, the compile, the new state and source as
 * JSON), the first edit after the open on its own, the open and the test drive offc mover builds
 * after it (time, CPU and resident memory), and the geometry frame's size per polygon.
 * usage: moverbench FILE [EDITS [THREADS]]   prints one line per figure */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L
#endif

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <sys/resource.h>

#include "app.h"
#include "doc.h"
#include "drive.h"
#include "geometry.h"

static double now_ms(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e3 + (double)t.tv_nsec / 1e6;
}

static double cpu_ms(void) {
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec * 1e3 + (double)t.tv_nsec / 1e6;
}

/* The resident memory now and at its peak, in MB (Linux; 0 elsewhere). */
static double rss_mb(void) {
    long pages = 0, resident = 0;
    FILE *f = fopen("/proc/self/statm", "r");
    if (f) {
        if (fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
        fclose(f);
    }
    return (double)resident * 4096.0 / 1e6;
}

static double peak_mb(void) {
    struct rusage u;
    return getrusage(RUSAGE_SELF, &u) == 0 ? (double)u.ru_maxrss / 1e3 : 0;
}

static int cmp(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: moverbench FILE [EDITS [THREADS]]\n");
        return 2;
    }
    int n = argc > 2 ? atoi(argv[2]) : 20;
    if (n < 1 || n > 10000) n = 20;
    int threads = argc > 3 ? atoi(argv[3]) : 1;
    if (threads < 1 || threads > 64) threads = 1;
    char why[512];
    mover_keep_memory(); /* as offc mover does */
    double t0 = now_ms(), c0 = cpu_ms();
    mover_doc *d = mover_doc_open_jobs(argv[1], (unsigned)threads, why, sizeof why);
    if (!d || !mover_doc_ir(d)) {
        fprintf(stderr, "moverbench: %s\n", d ? "the file does not compile" : why);
        return 1;
    }
    double t_open = now_ms() - t0, c_open = cpu_ms() - c0, rss_open = rss_mb();
    /* The open's own compile (d->compile_ms is the last compile's: after the edits below, an edit's). */
    double open_compile = d->compile_ms;
    /* The test drive offc mover builds next (on the same thread, while the hello is answered),
     * kept, as offc mover keeps it, while the document is edited. */
    mover_drive_setup setup = mover_drive_default_setup();
    t0 = now_ms();
    c0 = cpu_ms();
    mover_drive *drive = mover_drive_new(&d, 1, &setup);
    double t_drive = now_ms() - t0, c_drive = cpu_ms() - c0, rss_drive = rss_mb();
    if (!drive || !drive->env) {
        fprintf(stderr, "moverbench: the drive was not built: %s\n", drive ? drive->error : "out of memory");
        return 1;
    }
    size_t polys = mover_doc_ir(d)->npolygons;
    size_t len = 0;
    t0 = now_ms();
    c0 = cpu_ms();
    unsigned char *g = mover_geometry_frame(d, 0, &len);
    double t_frame = now_ms() - t0, c_frame = cpu_ms() - c0;
    const char *dump = getenv("MOVERBENCH_FRAME"); /* the frame's bytes, for a look at the page's decoding */
    FILE *f = dump ? fopen(dump, "wb") : NULL;
    if (f) {
        fwrite(g, 1, len, f);
        fclose(f);
    }
    free(g);
    mover_doc **docs = malloc(sizeof *docs);
    docs[0] = d;
    mover_app app;
    mover_app_init(&app, docs, 1);
    /* The page's hello, answered: the welcome, the document, its source and its geometry frame. */
    const char *hello = "{\"v\":1,\"id\":0,\"type\":\"hello\"}";
    mover_replies hr = {0};
    t0 = now_ms();
    c0 = cpu_ms();
    mover_handle(&app, (const unsigned char *)hello, strlen(hello), false, &hr);
    double t_hello = now_ms() - t0, c_hello = cpu_ms() - c0;
    size_t hello_bytes = 0;
    for (size_t i = 0; i < hr.n; i++)
        hello_bytes += hr.items[i].len;
    size_t hello_n = hr.n;
    mover_replies_free(&hr);
    double *t = malloc((size_t)n * sizeof *t), *c = malloc((size_t)n * sizeof *c), first_t = 0, first_c = 0;
    for (int i = 0; i < n; i++) {
        char msg[256];
        /* A mass edit: what a person does in the physics panel. */
        snprintf(msg, sizeof msg,
                 "{\"type\":\"edit\",\"id\":%d,\"doc\":0,\"edits\":[{\"op\":\"set\",\"block\":\"defphysics\","
                 "\"field\":\"mass_amount\",\"args\":[%d]}]}",
                 i, 1000 + i);
        mover_replies r = {0};
        double a = now_ms(), ca = cpu_ms();
        mover_handle(&app, (const unsigned char *)msg, strlen(msg), false, &r);
        t[i] = now_ms() - a;
        c[i] = cpu_ms() - ca;
        if (i == 0) first_t = t[0], first_c = c[0];
        if (getenv("MOVERBENCH_EACH"))
            fprintf(stderr, "edit %d: %.1f ms wall, %.1f ms CPU, compile %.1f ms\n", i, t[i], c[i],
                    d->compile_ms);
        if (r.n < 2 || strstr((const char *)r.items[0].data, "\"ok\":true") == NULL) {
            fprintf(stderr, "moverbench: the edit was refused: %.*s\n", (int)r.items[0].len, r.items[0].data);
            return 1;
        }
        mover_replies_free(&r);
    }
    qsort(t, (size_t)n, sizeof *t, cmp);
    qsort(c, (size_t)n, sizeof *c, cmp);
    printf(
        "  %-28s %zu polygons: open and compile (%d thread%s) %.1f ms (%.1f ms of CPU, the compile %.1f ms), "
        "geometry frame %.1f ms (%.1f ms of CPU), %zu bytes (%.1f bytes/polygon)\n",
        argv[1], polys, threads, threads == 1 ? "" : "s", t_open, c_open, open_compile, t_frame, c_frame, len,
        (double)len / (double)(polys ? polys : 1));
    printf("  %-28s the drive built after the open: %.1f ms (%.1f ms of CPU); open and drive together %.1f "
           "ms of "
           "CPU; resident after the open %.0f MB, after the drive %.0f MB\n",
           argv[1], t_drive, c_drive, c_open + c_drive, rss_open, rss_drive);
    printf("  %-28s the page's hello answered: %.1f ms (%.1f ms of CPU), %zu messages, %zu bytes\n", argv[1],
           t_hello, c_hello, hello_n, hello_bytes);
    int p90 = (n * 9) / 10 < n ? (n * 9) / 10 : n - 1;
    printf("  %-28s recompile after an edit: median %.1f ms, p90 %.1f ms, max %.1f ms wall; median %.1f ms, "
           "p90 %.1f ms, max %.1f ms of CPU (%d edits; aim < 100 ms)\n",
           argv[1], t[n / 2], t[p90], t[n - 1], c[n / 2], c[p90], c[n - 1], n);
    printf("  %-28s the first edit %.1f ms wall, %.1f ms of CPU (aim < 50 ms); peak resident %.0f MB\n",
           argv[1], first_t, first_c, peak_mb());
    free(t);
    free(c);
    mover_drive_free(drive);
    mover_app_release(&app);
    npsoff_shutdown();
    return 0;
}
