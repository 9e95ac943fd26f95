/* seeds_load.c - writes the seed corpus of fuzz_load: every example compiled with the library
 * and written as .offb, lossless and compact, and once more with its first polygon's normal
 * zeroed (a normal the file must store whole), so the fuzzer starts from well-formed files
 * that reach every section: runs and offsets, packed and exact normals.
 * usage: seeds_load OUTDIR FILE.off... */
#include <stdbool.h>
#include <stdio.h>
#include <string.h>

#include "npsoff/compiler.h"
#include "npsoff/formats.h"

static int write_file(const char *path, const void *data, size_t size) {
    FILE *fp = fopen(path, "wb");
    if (!fp) return -1;
    int bad = fwrite(data, 1, size, fp) != size;
    bad |= fclose(fp) != 0;
    return bad ? -1 : 0;
}

int main(int argc, char **argv) {
    if (argc < 3) {
        fprintf(stderr, "usage: seeds_load OUTDIR FILE.off...\n");
        return 2;
    }
    int failed = 0;
    for (int i = 2; i < argc; i++) {
        npsoff_diags *sink = npsoff_diags_new(0);
        npsoff_ir *ir = NULL;
        if (!sink || npsoff_compile_file(argv[i], NULL, sink, &ir) != NPSOFF_OK) {
            fprintf(stderr, "seeds_load: '%s' does not compile\n", argv[i]);
            npsoff_diags_free(sink);
            failed = 1;
            continue;
        }
        npsoff_diags_free(sink);
        const char *base = strrchr(argv[i], '/');
        base = base ? base + 1 : argv[i];
        size_t stem = strcspn(base, ".");
        for (int form = 0; form <= 2; form++) {
            bool compact = form == 1;
            npsoff_binary_options opt = {.compact = compact};
            if (form == 2 && ir->npolygons == 0) continue;
            if (form == 2)
                ir->polygons[0].normal[0] = ir->polygons[0].normal[1] = ir->polygons[0].normal[2] = 0;
            void *data = NULL;
            size_t size = 0;
            char path[4096];
            snprintf(path, sizeof path, "%s/%.*s%s.offb", argv[1], (int)stem, base,
                     form == 1   ? "-compact"
                     : form == 2 ? "-exact-normal"
                                 : "");
            if (npsoff_write_binary(ir, &opt, &data, &size, NULL, NULL) != NPSOFF_OK ||
                write_file(path, data, size) != 0) {
                fprintf(stderr, "seeds_load: cannot write '%s'\n", path);
                failed = 1;
            }
            npsoff_free(data);
        }
        npsoff_ir_free(ir);
    }
    npsoff_shutdown();
    return failed;
}
