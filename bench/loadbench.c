/* loadbench.c - times the runtime loader on one .offb file beside the memory-bandwidth floor:
 * npsoff_load_file and npsoff_load_memory (best of 5 each), and memcpy of the same number of
 * bytes (best of 5), all in this run so the machine's state is the same for the three.
 * Prints "LOAD_FILE_S LOAD_MEMORY_S MEMCPY_S BYTES POLYGONS".  usage: loadbench FILE.offb */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "npsoff/ir.h"
#include "npsoff/load.h"

#define RUNS 5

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
    /* Touch the destination first so memcpy is not charged for its page faults... */
    memset(dst, 1, size);
    double t_file = 1e30, t_mem = 1e30, t_copy = 1e30;
    size_t polygons = 0;
    for (int i = 0; i < RUNS; i++) {
        npsoff_ir *ir = NULL;
        npsoff_load_error err;
        double t0 = now();
        npsoff_load_status st = npsoff_load_file(argv[1], &ir, &err);
        double t = now() - t0;
        if (st != NPSOFF_LOAD_OK) {
            fprintf(stderr, "loadbench: '%s': %s\n", argv[1], err.message);
            return 1;
        }
        polygons = ir->npolygons;
        npsoff_ir_free(ir);
        if (t < t_file) t_file = t;

        t0 = now();
        st = npsoff_load_memory(src, size, &ir, &err);
        t = now() - t0;
        if (st != NPSOFF_LOAD_OK) {
            fprintf(stderr, "loadbench: '%s' from memory: %s\n", argv[1], err.message);
            return 1;
        }
        npsoff_ir_free(ir);
        if (t < t_mem) t_mem = t;

        t0 = now();
        memcpy(dst, src, size);
        /* ...and read one byte back so the copy cannot be optimised away. */
        volatile unsigned char sink = dst[size / 2];
        (void)sink;
        t = now() - t0;
        if (t < t_copy) t_copy = t;
    }
    printf("%.6f %.6f %.6f %zu %zu\n", t_file, t_mem, t_copy, size, polygons);
    free(dst);
    free(src);
    return 0;
}
