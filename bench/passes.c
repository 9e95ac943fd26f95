/* passes.c - times the compiler's stages on one file, best of three runs each:
 *   front end  scan, parse, shape checks (every statement checked, nothing kept)
 *   compile    the whole pipeline: front end, lint passes, IR with computed defaults
 * and prints the IR pass's share per million polygons.  usage: passes FILE */
#include <stdio.h>
#include <time.h>

#include "grammar.h"
#include "npsoff/compiler.h"
#include "npsoff/ir.h"

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec / 1e9;
}

static bool consume(void *user, ast_file *file, ast_node *stmt) {
    grammar_check_statement(file, user, stmt);
    return true;
}

static double front_end(const char *path) {
    FILE *fp = fopen(path, "rb");
    if (!fp) return -1;
    npsoff_diags *sink = npsoff_diags_new(0);
    ast_file ast;
    ast_file_init(&ast, path);
    grammar_hook hook = {consume, NULL, sink};
    double t0 = now();
    grammar_parse_stream(fp, &ast, sink, &hook);
    grammar_check_shapes(&ast, sink);
    double t = now() - t0;
    ast_file_release(&ast);
    npsoff_diags_free(sink);
    fclose(fp);
    return t;
}

static double compile(const char *path, size_t *polygons) {
    npsoff_diags *sink = npsoff_diags_new(0);
    npsoff_ir *ir = NULL;
    double t0 = now();
    npsoff_status st = npsoff_compile_file(path, NULL, sink, &ir);
    double t = now() - t0;
    *polygons = ir ? ir->npolygons : 0;
    npsoff_ir_free(ir);
    npsoff_diags_free(sink);
    return st == NPSOFF_OK ? t : -1;
}

int main(int argc, char **argv) {
    if (argc != 2) return 2;
    double fe = 1e30, all = 1e30;
    size_t polygons = 0;
    for (int i = 0; i < 3; i++) {
        double a = front_end(argv[1]), b = compile(argv[1], &polygons);
        if (a < 0 || b < 0) {
            fprintf(stderr, "passes: '%s' does not compile\n", argv[1]);
            return 1;
        }
        if (a < fe) fe = a;
        if (b < all) all = b;
    }
    double mpoly = (double)polygons / 1e6;
    printf("%.6f %.6f %zu %.6f\n", fe, all, polygons, (all - fe) / mpoly);
    return 0;
}
