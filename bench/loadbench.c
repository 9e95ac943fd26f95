/* loadbench.c - times the runtime's loader on one .offb file beside the memory-bandwidth floor,
 * every figure from this one run so the machine's state is the same for all of them (best of
 * RUNS each, the measurements interleaved round by round):
 *   view     npsoff_load_view on the bytes in memory: full validation (every CRC, length,
 *            index, run and value), the geometry left where it lies
 *   memcpy   a plain copy of the same bytes into memory already touched
 *   vfile    npsoff_load_view_file: the same from the file, mapped
 *   ir       npsoff_load_file: the view and then the full IR, one npsoff_polygon per polygon
 * Prints "VIEW_S MEMCPY_S VFILE_S IR_S BYTES POLYGONS".  usage: loadbench FILE.offb */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "npsoff/ir.h"
#include "npsoff/load.h"

#define RUNS 9

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec / 1e9;
}

static unsigned char *read_all(const char *path, size_t *size) {
    FILE *fp = fopen(path, "rb");
    if (!fp) return NULL;
    unsigned char *buf = NULL;
    if (fseek(fp, 0, SEEK_END) == 0) {
        long n = ftell(fp);
        if (n > 0 && fseek(fp, 0, SEEK_SET) == 0 && (buf = malloc((size_t)n)) != NULL) {
            if (fread(buf, 1, (size_t)n, fp) != (size_t)n) {
                free(buf);
                buf = NULL;
            } else {
                *size = (size_t)n;
            }
        }
    }
    fclose(fp);
    return buf;
}

static void keep_best(double *best, double t0) {
    double t = now() - t0;
    if (t < *best) *best = t;
}

int main(int argc, char **argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: loadbench FILE.offb\n");
        return 2;
    }
    size_t size = 0;
    unsigned char *src = read_all(argv[1], &size);
    unsigned char *dst = src ? malloc(size) : NULL;
    if (!dst) {
        fprintf(stderr, "loadbench: cannot read '%s'\n", argv[1]);
        return 1;
    }
    /* Touch the destination first so memcpy is not charged for its page faults (the view
     * load allocates nothing large: it is not charged for any either). */
    memset(dst, 1, size);
    double t_view = 1e30, t_copy = 1e30, t_vfile = 1e30, t_ir = 1e30;
    size_t polygons = 0;
    for (int i = 0; i < RUNS; i++) {
        npsoff_view *v = NULL;
        npsoff_load_error err;
        double t0 = now();
        npsoff_load_status st = npsoff_load_view(src, size, &v, &err);
        keep_best(&t_view, t0);
        if (st != NPSOFF_LOAD_OK) {
            fprintf(stderr, "loadbench: '%s': %s\n", argv[1], err.message);
            return 1;
        }
        polygons = v->npolygons;
        npsoff_view_free(v);

        t0 = now();
        memcpy(dst, src, size);
        /* Read one byte back so the copy cannot be optimised away. */
        volatile unsigned char sink = dst[size / 2];
        (void)sink;
        keep_best(&t_copy, t0);

        t0 = now();
        st = npsoff_load_view_file(argv[1], &v, &err);
        keep_best(&t_vfile, t0);
        if (st != NPSOFF_LOAD_OK) {
            fprintf(stderr, "loadbench: '%s' as a file: %s\n", argv[1], err.message);
            return 1;
        }
        npsoff_view_free(v);

        npsoff_ir *ir = NULL;
        t0 = now();
        st = npsoff_load_file(argv[1], &ir, &err);
        keep_best(&t_ir, t0);
        if (st != NPSOFF_LOAD_OK) {
            fprintf(stderr, "loadbench: '%s' as an IR: %s\n", argv[1], err.message);
            return 1;
        }
        npsoff_ir_free(ir);
    }
    printf("%.6f %.6f %.6f %.6f %zu %zu\n", t_view, t_copy, t_vfile, t_ir, size, polygons);
    free(dst);
    free(src);
    return 0;
}
