/* passes.c - times the compiler's stages on one file, median of five runs each, in wall and
 * CPU time (on a shared machine the CPU time is what the work took):
 *   front end  scan, parse, shape checks (every statement checked, nothing kept)
 *   compile    the whole pipeline: front end, lint passes, IR with computed defaults, on one
 *              thread and on THREADS threads (the file cut into parts, docs/compiler.md)
 * and checks that both compiles gave the same IR.  Of the compile on THREADS threads it also
 * gives the calling thread's own CPU time (PAR_MAIN_CPU: the parts it parsed, the joining and
 * every serial pass, its share of the parallel ones); the other threads had PAR_CPU less
 * that.  Prints one line:
 *   "FE_WALL FE_CPU ONE_WALL ONE_CPU PAR_WALL PAR_CPU POLYGONS THREADS PAR_MAIN_CPU"
 * usage: passes FILE [THREADS] */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "grammar.h"
#include "npsoff/compiler.h"
#include "npsoff/formats.h"
#include "npsoff/ir.h"

enum { RUNS = 5 };

static double clock_s(clockid_t id) {
    struct timespec t;
    clock_gettime(id, &t);
    return (double)t.tv_sec + (double)t.tv_nsec / 1e9;
}

static bool consume(void *user, ast_file *file, ast_node *stmt) {
    grammar_check_statement(file, user, stmt);
    return true;
}

static bool front_end(const char *path, double *wall, double *cpu) {
    FILE *fp = fopen(path, "rb");
    if (!fp) return false;
    npsoff_diags *sink = npsoff_diags_new(0);
    ast_file ast;
    ast_file_init(&ast, path);
    grammar_hook hook = {consume, NULL, sink};
    double w = clock_s(CLOCK_MONOTONIC), c = clock_s(CLOCK_PROCESS_CPUTIME_ID);
    grammar_parse_stream(fp, &ast, sink, &hook);
    grammar_check_shapes(&ast, sink);
    *wall = clock_s(CLOCK_MONOTONIC) - w;
    *cpu = clock_s(CLOCK_PROCESS_CPUTIME_ID) - c;
    ast_file_release(&ast);
    npsoff_diags_free(sink);
    fclose(fp);
    return true;
}

/* One compile; *bytes gets the IR as .offb bytes (to compare), when wanted. */
static bool compile(const char *path, unsigned threads, double *wall, double *cpu, double *main_cpu,
                    size_t *polygons, void **bytes, size_t *size) {
    npsoff_diags *sink = npsoff_diags_new(0);
    npsoff_ir *ir = NULL;
    npsoff_lint_options o = {.threads = threads};
    double w = clock_s(CLOCK_MONOTONIC), c = clock_s(CLOCK_PROCESS_CPUTIME_ID),
           t = clock_s(CLOCK_THREAD_CPUTIME_ID);
    npsoff_status st = npsoff_compile_file(path, &o, sink, &ir);
    *wall = clock_s(CLOCK_MONOTONIC) - w;
    *cpu = clock_s(CLOCK_PROCESS_CPUTIME_ID) - c;
    *main_cpu = clock_s(CLOCK_THREAD_CPUTIME_ID) - t;
    *polygons = ir ? ir->npolygons : 0;
    if (bytes && ir && npsoff_write_binary(ir, NULL, bytes, size, NULL, NULL) != NPSOFF_OK) *bytes = NULL;
    npsoff_ir_free(ir);
    npsoff_diags_free(sink);
    return st == NPSOFF_OK;
}

static int cmp(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(double *v) {
    qsort(v, RUNS, sizeof *v, cmp);
    return v[RUNS / 2];
}

int main(int argc, char **argv) {
    if (argc < 2) return 2;
    unsigned threads = argc > 2 ? (unsigned)atoi(argv[2]) : 2;
    if (threads < 2) threads = 2;
    double fw[RUNS], fc[RUNS], ow[RUNS], oc[RUNS], pw[RUNS], pc[RUNS], om[RUNS], pm[RUNS];
    size_t polygons = 0, p2 = 0;
    void *one = NULL, *par = NULL;
    size_t one_size = 0, par_size = 0;
    for (int i = 0; i < RUNS; i++) {
        bool last = i == RUNS - 1;
        if (!front_end(argv[1], &fw[i], &fc[i]) ||
            !compile(argv[1], 1, &ow[i], &oc[i], &om[i], &polygons, last ? &one : NULL, &one_size) ||
            !compile(argv[1], threads, &pw[i], &pc[i], &pm[i], &p2, last ? &par : NULL, &par_size)) {
            fprintf(stderr, "passes: '%s' does not compile\n", argv[1]);
            return 1;
        }
    }
    if (!one || !par || one_size != par_size || memcmp(one, par, one_size) != 0 || polygons != p2) {
        fprintf(stderr, "passes: the IR of %u threads differs from one thread's\n", threads);
        return 1;
    }
    npsoff_free(one);
    npsoff_free(par);
    /* The calling thread's share in the run of the median CPU time, so the split adds up. */
    double sorted[RUNS], main_at_median = pm[0];
    memcpy(sorted, pc, sizeof sorted);
    double pc_median = median(sorted);
    for (int i = 0; i < RUNS; i++)
        if (pc[i] == pc_median) main_at_median = pm[i];
    printf("%.6f %.6f %.6f %.6f %.6f %.6f %zu %u %.6f\n", median(fw), median(fc), median(ow), median(oc),
           median(pw), pc_median, polygons, threads, main_at_median);
    npsoff_shutdown();
    return 0;
}
