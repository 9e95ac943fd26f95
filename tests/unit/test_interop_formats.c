/* test_interop_formats.c - `offc import` of the formats test_interop.c leaves alone, and the
 * import's bytes held to what they were (docs/interop.md):
 *   - the same bytes: every hand-written input of tests/interop/ gives the text in
 *     tests/interop/expected/ (made by the import before its memory and speed work, and read
 *     line by line), and every example exported to OBJ, GLB, STL and PLY, and a sphere of
 *     52,360 triangles as OBJ and ASCII PLY (past the size above which the output is not
 *     compiled again), give the CRC-32 and length they gave then;
 *   - Collada and X3D, hand-written (tests/interop/tet_cm_zup.dae, wedge.x3d): geometry with
 *     node transforms, units and up axis, every material term, exactly;
 *   - 3DS and FBX, written by Assimp's own command-line tool from our OBJ (Debian's
 *     assimp-utils writes 3DS, binary FBX and ASCII FBX): the same, and the FBX's own unit;
 *   - what this Assimp build cannot read (its own binary FBX, X3D's classic encoding, a
 *     truncated X3D it reads as nothing): one clear error each.
 * Run from the top of the tree (make unit does). */
#define _GNU_SOURCE
#include "testcli.h"

#include <math.h>

#include "crc32.h"
#include "interop_util.h"

/* Whether the IR has a vertex at exactly p. */
static bool has_vertex(const npsoff_ir *ir, const double p[3]) {
    for (size_t i = 0; i < ir->nvertices; i++)
        if (ir->vertices[i][0] == p[0] && ir->vertices[i][1] == p[1] && ir->vertices[i][2] == p[2])
            return true;
    return false;
}

static void assert_vertices(const npsoff_ir *ir, const double (*want)[3], size_t n) {
    assert_int_equal(ir->nvertices, n);
    for (size_t i = 0; i < n; i++)
        if (!has_vertex(ir, want[i]))
            fail_msg("no vertex at exactly (%.17g, %.17g, %.17g)", want[i][0], want[i][1], want[i][2]);
}

static void assert_rgb(const double got[3], double r, double g, double b) {
    if (got[0] != r || got[1] != g || got[2] != b)
        fail_msg("(%.17g, %.17g, %.17g), not (%.17g, %.17g, %.17g)", got[0], got[1], got[2], r, g, b);
}

/* ---- the same bytes ---- */

static void test_same_bytes_hand_written(void **state) {
    (void)state;
    static const char *const files[] = {"12gon.off",           "comments.off",    "crlf.off",
                                        "face_colours.off",    "homogeneous.off", "normals_colours.off",
                                        "negative_no_mtl.obj", "animation.gltf",  "camera.gltf",
                                        "pbr_light.gltf",      "skin.gltf"};
    for (size_t i = 0; i < sizeof files / sizeof *files; i++) {
        char in[256], want_path[256];
        snprintf(in, sizeof in, "tests/interop/%s", files[i]);
        snprintf(want_path, sizeof want_path, "tests/interop/expected/%s.off", files[i]);
        size_t n;
        char *want = tu_read_file(want_path, &n);
        npsoff_interop_result r;
        npsoff_ir *ir = import_ok(in, NULL, &r, NULL);
        if (r.size != n || memcmp(r.data, want, n) != 0)
            fail_msg("%s: the import is not the bytes of %s:\n%.*s", in, want_path, (int)r.size,
                     (char *)r.data);
        npsoff_ir_free(ir);
        npsoff_interop_result_free(&r);
        free(want);
    }
}

/* A sphere of 120 stacks and 220 slices, 52,360 triangles, as OBJ and as ASCII PLY, with six
 * decimals as most tools write them. */
static void write_sphere(const char *obj, const char *ply) {
    enum { STACKS = 120, SLICES = 220 };
    FILE *o = fopen(obj, "w"), *p = fopen(ply, "w");
    assert_non_null(o);
    assert_non_null(p);
    const double pi = 3.14159265358979323846;
    size_t nv = 2 + (size_t)(STACKS - 1) * SLICES, nf = 2 * (size_t)SLICES * (STACKS - 1);
    fprintf(p,
            "ply\nformat ascii 1.0\nelement vertex %zu\nproperty float x\nproperty float y\n"
            "property float z\nelement face %zu\nproperty list uchar int vertex_indices\nend_header\n",
            nv, nf);
    fprintf(o, "v 0 1.5 0\n");
    fprintf(p, "0 1.5 0\n");
    for (int s = 1; s < STACKS; s++)
        for (int k = 0; k < SLICES; k++) {
            double th = pi * s / STACKS, ph = 2 * pi * k / SLICES;
            fprintf(o, "v %.6f %.6f %.6f\n", 1.5 * sin(th) * cos(ph), 1.5 * cos(th), 1.5 * sin(th) * sin(ph));
            fprintf(p, "%.6f %.6f %.6f\n", 1.5 * sin(th) * cos(ph), 1.5 * cos(th), 1.5 * sin(th) * sin(ph));
        }
    fprintf(o, "v 0 -1.5 0\n");
    fprintf(p, "0 -1.5 0\n");
    /* 0-based: the north pole 0, ring s (1..STACKS-1) at 1 + (s-1)*SLICES, the south pole last. */
#define RING(s, k) ((size_t)(1 + ((s)-1) * SLICES + ((k) % SLICES)))
    size_t south = nv - 1;
    for (int k = 0; k < SLICES; k++) {
        size_t t[3] = {0, RING(1, k + 1), RING(1, k)};
        fprintf(o, "f %zu %zu %zu\n", t[0] + 1, t[1] + 1, t[2] + 1);
        fprintf(p, "3 %zu %zu %zu\n", t[0], t[1], t[2]);
    }
    for (int s = 1; s + 1 < STACKS; s++)
        for (int k = 0; k < SLICES; k++) {
            size_t a = RING(s, k), b = RING(s, k + 1), c = RING(s + 1, k), d = RING(s + 1, k + 1);
            fprintf(o, "f %zu %zu %zu\nf %zu %zu %zu\n", a + 1, b + 1, d + 1, a + 1, d + 1, c + 1);
            fprintf(p, "3 %zu %zu %zu\n3 %zu %zu %zu\n", a, b, d, a, d, c);
        }
    for (int k = 0; k < SLICES; k++) {
        size_t t[3] = {south, RING(STACKS - 1, k), RING(STACKS - 1, k + 1)};
        fprintf(o, "f %zu %zu %zu\n", t[0] + 1, t[1] + 1, t[2] + 1);
        fprintf(p, "3 %zu %zu %zu\n", t[0], t[1], t[2]);
    }
#undef RING
    assert_int_equal(fclose(o), 0);
    assert_int_equal(fclose(p), 0);
}

static void check_crc(const char *what, const npsoff_interop_result *r, uint32_t crc, size_t size) {
    uint32_t got = common_crc32(0, r->data, r->size);
    if (got != crc || r->size != size)
        fail_msg("%s: CRC-32 0x%08x and %zu bytes, not 0x%08x and %zu", what, got, r->size, crc, size);
}

static void test_same_bytes_large_and_exported(void **state) {
    (void)state;
    write_sphere(at("sphere.obj"), at("sphere.ply"));
    static const struct {
        const char *file;
        uint32_t crc;
        size_t size;
    } spheres[] = {{"sphere.obj", 0x01d8a71e, 3133508}, {"sphere.ply", 0xb4d14fd4, 3133627}};
    for (size_t i = 0; i < sizeof spheres / sizeof *spheres; i++) {
        npsoff_interop_result r;
        uint32_t warnings = 99;
        npsoff_ir *ir = import_ok(at(spheres[i].file), NULL, &r, &warnings);
        assert_int_equal(ir->npolygons, 52360);
        assert_true(ir->physics.closed);
        assert_int_equal(warnings, 0);
        /* Past the size the import compiles again: said so, after the text (not in it). */
        assert_true(
            has_note(&r, "not compiled again to check it (52360 polygons and lines, more than 50000)"));
        check_crc(spheres[i].file, &r, spheres[i].crc, spheres[i].size);
        npsoff_ir_free(ir);
        npsoff_interop_result_free(&r);
    }
    static const char *const examples[] = {"auv", "breakable_cube", "cube", "jet", "primitives", "su25"};
    static const struct {
        npsoff_export_format format;
        const char *ext;
    } formats[] = {{NPSOFF_EXPORT_OBJ, "obj"},
                   {NPSOFF_EXPORT_GLB, "glb"},
                   {NPSOFF_EXPORT_STL, "stl"},
                   {NPSOFF_EXPORT_PLY, "ply"}};
    /* obj, glb, stl, ply */
    static const uint32_t crcs[6][4] = {
        {0x35226c92, 0xf7aed31d, 0x1ad22687, 0x8d44815a}, {0x318d0a26, 0xc1f05435, 0xc2c41529, 0x6dab121c},
        {0x4f74df31, 0x7d6763f2, 0xaffdbd33, 0xa636c3e7}, {0x7d4e34f6, 0xb45d27d3, 0x631c4339, 0x4583b1d5},
        {0x4c3197db, 0xc94b6af9, 0xba71a94f, 0x4327a392}, {0x25fdffdc, 0xe75671d4, 0x8ba6c7fc, 0x99515e30}};
    static const size_t sizes[6][4] = {{10001, 11317, 10867, 9978},  {689, 956, 630, 656},
                                       {702, 1021, 648, 674},        {39964, 54839, 8519, 11608},
                                       {39051, 61234, 15729, 13187}, {40796, 54140, 9766, 12091}};
    for (size_t e = 0; e < sizeof examples / sizeof *examples; e++)
        for (size_t f = 0; f < sizeof formats / sizeof *formats; f++) {
            char src[128], name[128], mtl[128];
            snprintf(src, sizeof src, "examples/%s.off", examples[e]);
            snprintf(name, sizeof name, "%s.%s", examples[e], formats[f].ext);
            snprintf(mtl, sizeof mtl, "%s.mtl", examples[e]);
            npsoff_ir *ir = compile_path(src);
            npsoff_export_options o = {.format = formats[f].format, .mtl_name = mtl};
            npsoff_interop_result r;
            assert_int_equal(npsoff_export(ir, &o, &r), NPSOFF_OK);
            tcli_write(at(name), r.data, r.size);
            if (r.extra) tcli_write(at(mtl), r.extra, r.extra_size);
            npsoff_interop_result_free(&r);
            npsoff_ir_free(ir);
            npsoff_ir *back = import_ok(at(name), NULL, &r, NULL);
            check_crc(name, &r, crcs[e][f], sizes[e][f]);
            npsoff_ir_free(back);
            npsoff_interop_result_free(&r);
        }
}

/* ---- Collada and X3D, hand-written ---- */

static void assert_material(const npsoff_material *m, const char *name, const double e[3], const double a[3],
                            const double d[3], const double sp[3], double shininess, double alpha) {
    assert_string_equal(m->name, name);
    assert_rgb(m->emission, e[0], e[1], e[2]);
    assert_rgb(m->ambient, a[0], a[1], a[2]);
    assert_rgb(m->diffuse, d[0], d[1], d[2]);
    assert_rgb(m->specular, sp[0], sp[1], sp[2]);
    if (m->shininess != shininess) fail_msg("shininess %.17g, not %.17g", m->shininess, shininess);
    if (m->alpha != alpha) fail_msg("alpha %.17g, not %.17g", m->alpha, alpha);
}

/* A tetrahedron 100 units on a side in centimetres, Z up, with a Phong material.  Assimp's
 * Collada reader puts the unit and the up axis in the root node's transform, in single
 * precision: 100 cm is 100 times the float nearest 0.01, 0.9999999776 m. */
static void test_collada(void **state) {
    (void)state;
    npsoff_interop_result r;
    uint32_t warnings = 99;
    npsoff_ir *ir = import_ok("tests/interop/tet_cm_zup.dae", NULL, &r, &warnings);
    assert_string_equal(r.format, "Collada");
    assert_int_equal(ir->npolygons, 4);
    assert_int_equal(warnings, 0);
    assert_int_equal(r.nnotes, 0);
    const double s = (double)0.01f * 100.0;
    /* Collada's Z up is NPSOFF's Y; its X (the model's left, +Z being its front after Assimp
     * turns the scene Y up) is NPSOFF's -Z, its Y NPSOFF's -X. */
    const double want[][3] = {{0, 0, 0}, {0, 0, -s}, {-s, 0, 0}, {0, s, 0}};
    assert_vertices(ir, want, 4);
    assert_true(ir->physics.closed);
    assert_true(fabs(ir->physics.volume - s * s * s / 6) < 1e-15);
    assert_int_equal(ir->nmaterials, 1);
    assert_material(&ir->materials[0], "red", (double[]){0.1, 0, 0}, (double[]){0.2, 0.05, 0.05},
                    (double[]){0.75, 0.125, 0.25}, (double[]){0.5, 0.5, 0.5}, 32, 1);
    npsoff_ir_free(ir);
    npsoff_interop_result_free(&r);
    /* --units is the source's unit before Assimp's: the root's centimetres apply still. */
    npsoff_interop_options o = {.units = "mm"};
    ir = import_ok("tests/interop/tet_cm_zup.dae", &o, &r, NULL);
    const double want_mm[][3] = {{0, 0, 0}, {0, 0, -s * 0.001}, {-s * 0.001, 0, 0}, {0, s * 0.001, 0}};
    assert_vertices(ir, want_mm, 4);
    npsoff_ir_free(ir);
    npsoff_interop_result_free(&r);
}

/* A tetrahedron under a Transform (scale 2, then moved 2 along -Z), with every Material field:
 * X3D's shininess is the exponent over 128 and its ambient term ambientIntensity times the
 * diffuse colour (X3D 3.3, 17.2.2); transparency 0.25 is alpha 0.75.  X3D is in metres. */
static void test_x3d(void **state) {
    (void)state;
    npsoff_interop_result r;
    uint32_t warnings = 99;
    npsoff_ir *ir = import_ok("tests/interop/wedge.x3d", NULL, &r, &warnings);
    assert_string_equal(r.format, "Extensible 3D(X3D)");
    assert_int_equal(ir->npolygons, 4);
    assert_int_equal(warnings, 0);
    assert_int_equal(r.nnotes, 0);
    /* X3D (x, y, z) -> NPSOFF (z, y, -x): (0 0 -2), (0 2 -2), (2 0 -2), (0 0 0). */
    const double want[][3] = {{-2, 0, 0}, {-2, 2, 0}, {-2, 0, -2}, {0, 0, 0}};
    assert_vertices(ir, want, 4);
    assert_true(ir->physics.closed);
    assert_true(fabs(ir->physics.volume - 8.0 / 6) < 1e-12);
    assert_int_equal(ir->nmaterials, 1);
    assert_material(&ir->materials[0], "material", (double[]){0, 0.125, 0}, (double[]){0.125, 0.25, 0.375},
                    (double[]){0.25, 0.5, 0.75}, (double[]){0.5, 0.5, 0.5}, 32, 0.75);
    npsoff_ir_free(ir);
    npsoff_interop_result_free(&r);
}

/* ---- 3DS and FBX, written by Assimp's command-line tool from our OBJ ---- */

static void assimp_export(const char *in, const char *out, const char *id) {
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "assimp export '%s' '%s' -f%s > /dev/null 2>&1", in, out, id);
    assert_int_equal(system(cmd), 0);
}

/* The cube example (a metre on a side, centred, material cube_wood) as OBJ+MTL; its IR. */
static npsoff_ir *cube_obj(void) {
    npsoff_ir *orig = compile_path("examples/cube.off");
    npsoff_export_options o = {.format = NPSOFF_EXPORT_OBJ, .mtl_name = "cube.mtl"};
    npsoff_interop_result r;
    assert_int_equal(npsoff_export(orig, &o, &r), NPSOFF_OK);
    tcli_write(at("cube.obj"), r.data, r.size);
    tcli_write(at("cube.mtl"), r.extra, r.extra_size);
    npsoff_interop_result_free(&r);
    return orig;
}

/* Every vertex of `got` is one of `orig`'s times `factor`, exactly, and the other way. */
static void assert_scaled_vertices(const npsoff_ir *got, const npsoff_ir *orig, double factor) {
    assert_int_equal(got->nvertices, orig->nvertices);
    for (size_t i = 0; i < orig->nvertices; i++) {
        double p[3] = {orig->vertices[i][0] * factor, orig->vertices[i][1] * factor,
                       orig->vertices[i][2] * factor};
        if (!has_vertex(got, p)) fail_msg("no vertex at exactly (%.17g, %.17g, %.17g)", p[0], p[1], p[2]);
    }
}

static void test_3ds(void **state) {
    (void)state;
    npsoff_ir *orig = cube_obj();
    assimp_export(at("cube.obj"), at("cube.3ds"), "3ds");
    npsoff_interop_result r;
    uint32_t warnings = 99;
    npsoff_ir *ir = import_ok(at("cube.3ds"), NULL, &r, &warnings);
    assert_string_equal(r.format, "Discreet 3DS");
    /* 3DS holds triangles; Assimp's writer turns the OBJ's Y up into 3DS's Z up and its reader
     * back, and 3DS's unit is the file's, metres here. */
    assert_int_equal(ir->npolygons, 12);
    assert_int_equal(warnings, 0);
    assert_scaled_vertices(ir, orig, 1);
    assert_true(ir->physics.closed);
    assert_true(fabs(ir->physics.volume - 1) < 1e-12);
    /* Assimp's 3DS writer renames the material and keeps no shininess (its 3DS has none). */
    assert_int_equal(ir->nmaterials, 1);
    assert_material(&ir->materials[0], "cube_wood_1", (double[]){0, 0, 0}, (double[]){0.15, 0.1, 0.05},
                    (double[]){0.7, 0.5, 0.25}, (double[]){0.05, 0.05, 0.05}, 0, 1);
    /* Its smoothing groups made smooth normals, which NPSOFF does not keep. */
    assert_true(has_note(&r, "smooth vertex normals not carried"));
    npsoff_ir_free(ir);
    npsoff_interop_result_free(&r);
    npsoff_ir_free(orig);
}

/* Assimp's X3D writer puts an empty <ImageTexture/> in every Appearance, and the OBJ's Ns (5)
 * as X3D's shininess, whose range is [0, 1]: no texture (not one of no file), and the
 * shininess clamped, with a note. */
static void test_x3d_by_assimp(void **state) {
    (void)state;
    npsoff_ir *orig = cube_obj();
    assimp_export(at("cube.obj"), at("cube.x3d"), "x3d");
    npsoff_interop_result r;
    uint32_t warnings = 99;
    npsoff_ir *ir = import_ok(at("cube.x3d"), NULL, &r, &warnings);
    assert_int_equal(ir->npolygons, 6);
    assert_int_equal(warnings, 0);
    assert_int_equal(ir->ntextures, 0);
    assert_null(strstr(r.data, "deftexture"));
    assert_scaled_vertices(ir, orig, 1);
    assert_int_equal(ir->nmaterials, 1);
    /* Its ambientIntensity 0.1 times the diffuse colour. */
    assert_material(&ir->materials[0], "material", (double[]){0, 0, 0}, (double[]){0.07, 0.05, 0.025},
                    (double[]){0.7, 0.5, 0.25}, (double[]){0.05, 0.05, 0.05}, 128, 1);
    assert_true(has_note(&r, "material values outside NPSOFF's ranges clamped"));
    npsoff_ir_free(ir);
    npsoff_interop_result_free(&r);
    npsoff_ir_free(orig);
}

/* Replaces the first `from` in the file at path by `to`. */
static void replace_in(const char *path, const char *from, const char *to) {
    size_t n;
    char *text = tu_read_file(path, &n);
    char *at_ = strstr(text, from);
    assert_non_null(at_);
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fwrite(text, 1, (size_t)(at_ - text), f);
    fputs(to, f);
    fputs(at_ + strlen(from), f);
    assert_int_equal(fclose(f), 0);
    free(text);
}

static void test_fbx(void **state) {
    (void)state;
    npsoff_ir *orig = cube_obj();
    assimp_export(at("cube.obj"), at("cube.fbx"), "fbxa");
    npsoff_interop_result r;
    uint32_t warnings = 99;
    /* Assimp's FBX says UnitScaleFactor 1: a centimetre per unit, so the metre cube is 1 cm. */
    npsoff_ir *ir = import_ok(at("cube.fbx"), NULL, &r, &warnings);
    assert_string_equal(r.format, "Autodesk FBX");
    assert_int_equal(ir->npolygons, 6);
    assert_int_equal(warnings, 0);
    assert_scaled_vertices(ir, orig, 0.01);
    assert_true(ir->physics.closed);
    assert_int_equal(ir->nmaterials, 1);
    assert_material(&ir->materials[0], "cube_wood", (double[]){0, 0, 0}, (double[]){0.15, 0.1, 0.05},
                    (double[]){0.7, 0.5, 0.25}, (double[]){0.05, 0.05, 0.05}, 5, 1);
    npsoff_ir_free(ir);
    npsoff_interop_result_free(&r);
    /* A file in metres (UnitScaleFactor 100, as Blender writes one) is taken in metres... */
    replace_in(at("cube.fbx"), "\"UnitScaleFactor\", \"double\", \"Number\", \"\", 1",
               "\"UnitScaleFactor\", \"double\", \"Number\", \"\", 100");
    ir = import_ok(at("cube.fbx"), NULL, &r, NULL);
    assert_scaled_vertices(ir, orig, 1);
    assert_true(fabs(ir->physics.volume - 1) < 1e-12);
    npsoff_ir_free(ir);
    npsoff_interop_result_free(&r);
    /* ...unless --units says otherwise. */
    npsoff_interop_options o = {.units = "cm"};
    ir = import_ok(at("cube.fbx"), &o, &r, NULL);
    assert_scaled_vertices(ir, orig, 0.01);
    npsoff_ir_free(ir);
    npsoff_interop_result_free(&r);
    npsoff_ir_free(orig);
}

/* ---- what this Assimp build cannot read: one clear error, nothing written ---- */

static void test_unreadable(void **state) {
    (void)state;
    npsoff_ir *orig = cube_obj();
    npsoff_ir_free(orig);
    /* Debian's Assimp 5.2 writes binary FBX its own reader refuses. */
    assimp_export(at("cube.obj"), at("binary.fbx"), "fbx");
    char want[512];
    snprintf(want, sizeof want, "cannot import '%s' (Autodesk FBX): Assimp says: FBX-Tokenize",
             at("binary.fbx"));
    import_fails(at("binary.fbx"), want);
    /* X3D's classic (VRML) encoding has no reader. */
    tcli_write_text(at("t.x3dv"),
                    "#X3D V3.0 utf8\nPROFILE Interchange\nShape { geometry IndexedFaceSet { "
                    "coordIndex [0 1 2 -1] coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] } } }\n");
    snprintf(
        want, sizeof want,
        "cannot import '%s' (.x3dv): this Assimp build has no reader for .x3dv files (offc import --list "
        "names the formats it reads); Assimp says: No suitable reader",
        at("t.x3dv"));
    import_fails(at("t.x3dv"), want);
    /* A truncated X3D: Assimp 5.2's reader says nothing and gives an empty scene. */
    size_t n;
    char *x3d = tu_read_file("tests/interop/wedge.x3d", &n);
    tcli_write(at("cut.x3d"), x3d, n / 2);
    free(x3d);
    snprintf(
        want, sizeof want,
        "cannot import '%s' (Extensible 3D(X3D)): Assimp found no geometry in it: the scene is empty, or "
        "the file is malformed or truncated in a way its reader does not report; Assimp says: Validation "
        "failed: aiScene::mNumMeshes is 0",
        at("cut.x3d"));
    import_fails(at("cut.x3d"), want);
    /* A truncated Collada and 3DS: Assimp's own words. */
    char *dae = tu_read_file("tests/interop/tet_cm_zup.dae", &n);
    tcli_write(at("cut.dae"), dae, n / 2);
    free(dae);
    import_fails(at("cut.dae"), "(Collada): Assimp says: ");
    assimp_export(at("cube.obj"), at("cube.3ds"), "3ds");
    char *tds = tu_read_file(at("cube.3ds"), &n);
    tcli_write(at("cut.3ds"), tds, n / 2);
    free(tds);
    import_fails(at("cut.3ds"), "(Discreet 3DS): Assimp says: ");
    /* The command: exit 1, one line, nothing written. */
    char *out, *err;
    assert_int_equal(tcli_run(NULL, &out, &err,
                              (const char *[]){"import", at("binary.fbx"), "-o", at("binary.off"), NULL}),
                     1);
    assert_non_null(strstr(err, "(Autodesk FBX): Assimp says: FBX-Tokenize"));
    assert_int_equal(access(at("binary.off"), F_OK), -1);
    free(out), free(err);
}

int main(int argc, char **argv) {
    (void)argc;
    tcli_init(argv[0], "offc-interop-formats");
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_same_bytes_hand_written),
        cmocka_unit_test_setup_teardown(test_same_bytes_large_and_exported, tcli_scratch_setup,
                                        tcli_scratch_teardown),
        cmocka_unit_test(test_collada),
        cmocka_unit_test(test_x3d),
        cmocka_unit_test_setup_teardown(test_x3d_by_assimp, tcli_scratch_setup, tcli_scratch_teardown),
        cmocka_unit_test_setup_teardown(test_3ds, tcli_scratch_setup, tcli_scratch_teardown),
        cmocka_unit_test_setup_teardown(test_fbx, tcli_scratch_setup, tcli_scratch_teardown),
        cmocka_unit_test_setup_teardown(test_unreadable, tcli_scratch_setup, tcli_scratch_teardown),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    npsoff_shutdown();
    return rc;
}
