/* assimpbench.c - the other peer of `offc lint` on the same triangles as OBJ: Assimp
 * (libassimp-dev) importing the file with no post-processing, median of RUNS runs.
 * Prints "WALL_SECONDS CPU_SECONDS FACES" (medians).  usage: assimpbench FILE.obj [RUNS] */
#include <assimp/cimport.h>
#include <assimp/scene.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double clock_s(clockid_t id) {
    struct timespec t;
    clock_gettime(id, &t);
    return (double)t.tv_sec + (double)t.tv_nsec / 1e9;
}

static int cmp(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

int main(int argc, char **argv) {
    if (argc < 2) return 2;
    int runs = argc > 2 ? atoi(argv[2]) : 5;
    if (runs < 1 || runs > 100) runs = 5;
    double wall[100], cpu[100];
    unsigned long faces = 0;
    for (int i = 0; i < runs; i++) {
        double w0 = clock_s(CLOCK_MONOTONIC), c0 = clock_s(CLOCK_PROCESS_CPUTIME_ID);
        const struct aiScene *scene = aiImportFile(argv[1], 0);
        if (!scene) {
            fprintf(stderr, "assimpbench: %s\n", aiGetErrorString());
            return 1;
        }
        faces = 0;
        for (unsigned m = 0; m < scene->mNumMeshes; m++)
            faces += scene->mMeshes[m]->mNumFaces;
        aiReleaseImport(scene);
        wall[i] = clock_s(CLOCK_MONOTONIC) - w0;
        cpu[i] = clock_s(CLOCK_PROCESS_CPUTIME_ID) - c0;
    }
    qsort(wall, (size_t)runs, sizeof *wall, cmp);
    qsort(cpu, (size_t)runs, sizeof *cpu, cmp);
    printf("%.6f %.6f %lu\n", wall[runs / 2], cpu[runs / 2], faces);
    return 0;
}
