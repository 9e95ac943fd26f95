// tinyobjbench.cc - the peer of `offc lint` on the same triangles as OBJ: Debian's
// tinyobjloader (libtinyobjloader-dev) reading the file, median of RUNS runs.
// Prints "WALL_SECONDS CPU_SECONDS FACES" (medians).  usage: tinyobjbench FILE.obj [RUNS]
#include <tiny_obj_loader.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <vector>

static double clock_s(clockid_t id) {
    timespec t;
    clock_gettime(id, &t);
    return (double)t.tv_sec + (double)t.tv_nsec / 1e9;
}

int main(int argc, char **argv) {
    if (argc < 2) return 2;
    int runs = argc > 2 ? atoi(argv[2]) : 5;
    if (runs < 1) runs = 1;
    std::vector<double> wall, cpu;
    size_t faces = 0;
    for (int i = 0; i < runs; i++) {
        double w0 = clock_s(CLOCK_MONOTONIC), c0 = clock_s(CLOCK_PROCESS_CPUTIME_ID);
        tinyobj::ObjReader reader;
        tinyobj::ObjReaderConfig config;
        config.triangulate = false;
        if (!reader.ParseFromFile(argv[1], config)) {
            fprintf(stderr, "tinyobjbench: %s\n", reader.Error().c_str());
            return 1;
        }
        faces = 0;
        for (const auto &shape : reader.GetShapes())
            faces += shape.mesh.num_face_vertices.size();
        wall.push_back(clock_s(CLOCK_MONOTONIC) - w0);
        cpu.push_back(clock_s(CLOCK_PROCESS_CPUTIME_ID) - c0);
    }
    std::sort(wall.begin(), wall.end());
    std::sort(cpu.begin(), cpu.end());
    printf("%.6f %.6f %zu\n", wall[wall.size() / 2], cpu[cpu.size() / 2], faces);
    return 0;
}
