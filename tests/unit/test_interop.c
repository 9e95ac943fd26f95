/* test_interop.c - `offc import` and `offc export` (interop/, docs/interop.md): the Geomview
 * OFF reader on the hand-written edge cases, bad input of every kind, every example exported
 * to every format and imported back (polygon count, vertex positions, mass properties,
 * materials), files made by Assimp's own command-line tool, determinism, and the commands'
 * exit codes and atomic writes.  Run from the top of the tree (make unit does). */
#define _GNU_SOURCE
#include "testcli.h"

#include <math.h>

#include "interop_util.h"

static const char *const examples[] = {"auv", "breakable_cube", "cube", "jet", "primitives", "su25"};
#define NEXAMPLES (sizeof examples / sizeof examples[0])

/* ---- the Geomview OFF reader ---- */

static void test_geomview_comments_and_crlf(void **state) {
    (void)state;
    const char *files[] = {"tests/interop/comments.off", "tests/interop/crlf.off"};
    for (int i = 0; i < 2; i++) {
        npsoff_interop_result r;
        uint32_t warnings;
        npsoff_ir *ir = import_ok(files[i], NULL, &r, &warnings);
        assert_string_equal(r.format, "Geomview OFF");
        assert_int_equal(ir->npolygons, 4);
        assert_int_equal(warnings, 0);
        assert_true(ir->physics.closed);
        /* The tetrahedron 0 0 0, 1 0 0, 0 1 0, 0 0 1 (Geomview's -Z forward, +Y up): 1/6 m^3. */
        assert_true(fabs(ir->physics.volume - 1.0 / 6) < 1e-12);
        npsoff_ir_free(ir);
        npsoff_interop_result_free(&r);
    }
}

static void test_geomview_12gon(void **state) {
    (void)state;
    npsoff_interop_result r;
    uint32_t warnings;
    npsoff_ir *ir = import_ok("tests/interop/12gon.off", NULL, &r, &warnings);
    assert_int_equal(ir->npolygons, 14); /* both 12-corner caps kept, whole */
    int twelve = 0;
    for (size_t p = 0; p < ir->npolygons; p++)
        twelve += ir->polygons[p].count == 12;
    assert_int_equal(twelve, 2);
    assert_true(ir->physics.closed);
    assert_int_equal(warnings, 0);
    npsoff_ir_free(ir);
    npsoff_interop_result_free(&r);
}

static void test_geomview_colours_with_normals(void **state) {
    (void)state;
    npsoff_interop_result r;
    npsoff_ir *ir = import_ok("tests/interop/normals_colours.off", NULL, &r, NULL);
    assert_string_equal(r.format, "Geomview NCOFF");
    /* Face 0 2 1: vertices red, blue, green -> their average, not the normals read as colours. */
    const npsoff_polygon *p0 = &ir->polygons[0];
    assert_true(p0->material != NPSOFF_NONE);
    const npsoff_material *m = &ir->materials[p0->material];
    for (int i = 0; i < 3; i++)
        assert_true(fabs(m->diffuse[i] - round(255.0 / 3) / 255) < 1e-9);
    assert_true(has_note(&r, "vertex colours became one material per face"));
    assert_true(has_note(&r, "vertex normals not carried"));
    npsoff_ir_free(ir);
    npsoff_interop_result_free(&r);
}

static void test_geomview_face_colours(void **state) {
    (void)state;
    npsoff_interop_result r;
    uint32_t warnings;
    npsoff_ir *ir = import_ok("tests/interop/face_colours.off", NULL, &r, &warnings);
    assert_int_equal(ir->nmaterials, 3);
    assert_string_equal(ir->materials[ir->polygons[0].material].name, "rgb_ff0000");
    const npsoff_material *blue = &ir->materials[ir->polygons[3].material];
    assert_true(fabs(blue->alpha - 128.0 / 255) < 1e-12);
    assert_true(fabs(blue->diffuse[2] - 1) < 1e-12);
    /* Several materials: defpoly statements, still one closed polygon set. */
    assert_true(ir->physics.closed);
    assert_int_equal(warnings, 0);
    npsoff_ir_free(ir);
    npsoff_interop_result_free(&r);
}

static void test_geomview_homogeneous(void **state) {
    (void)state;
    npsoff_interop_result r;
    npsoff_ir *ir = import_ok("tests/interop/homogeneous.off", NULL, &r, NULL);
    assert_string_equal(r.format, "Geomview 4OFF");
    assert_true(fabs(ir->physics.volume - 1.0 / 6) < 1e-12); /* the same tetrahedron, divided by w */
    npsoff_ir_free(ir);
    npsoff_interop_result_free(&r);
}

static void test_geomview_bad_input(void **state) {
    (void)state;
    import_fails(
        "tests/interop/bad_index.off",
        "cannot import 'tests/interop/bad_index.off' (Geomview OFF): line 9: face 2: index 7 is not a vertex "
        "(the file has 4, numbered from 0)");
    import_fails("tests/interop/truncated.off",
                 "(Geomview OFF): line 3: the counts say 4 vertices and 4 faces");
    static const struct {
        const char *text, *error;
    } cases[] = {
        {"OFF BINARY\n", "binary Geomview OFF is not read"},
        {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n", "face 0 has 2 indices; it says it has 3"},
        {"OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n", "line 4: vertex 1 has 2 numbers; a OFF vertex has 3"},
        {"OFF\n3 1 0\n0 0 0\n1 0 nan\n0 1 0\n3 0 1 2\n", "'nan' is not a number"},
        {"OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", "no faces"},
        {"COFF\n3 1 0\n0 0 0 1 0 0\n1 0 0 1 0 0\n0 1 0 300 0 0\n3 0 1 2\n", "a colour is 3 or 4 numbers"},
        {"4OFF\n3 1 0\n0 0 0 0\n1 0 0 1\n0 1 0 1\n3 0 1 2\n", "w = 0, a point at infinity"},
        {"nOFF\n4\n3 1 0\n", "a 4-dimensional nOFF cannot be imported"},
        {"OFF\n4000000000 1 0\n0 0 0\n", "more than the"},
        {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 0.5 0.5\n", "2 numbers after its indices"},
        /* More than eight numbers on the header line (the fuzzer's first find: they overran the
         * reader's token array). */
        {"OFF 1 2 3 4 5 6 7 8 9 10\n", "the counts line has 10 numbers"},
        {"nOFF 3 1 2 3 4 5 6 7 8 9 10\n", "the counts line has 10 numbers"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        npsoff_interop_result r;
        npsoff_status st = npsoff_import_geomview("t.off", cases[i].text, strlen(cases[i].text), NULL, &r);
        assert_int_equal(st, NPSOFF_ERR_INVALID);
        if (!strstr(r.error, cases[i].error))
            fail_msg("case %zu: '%s' lacks '%s'", i, r.error, cases[i].error);
        npsoff_interop_result_free(&r);
    }
}

/* ---- other formats' bad input ---- */

static void test_bad_files(void **state) {
    (void)state;
    import_fails("tests/interop/wrong_count.stl",
                 "cannot import 'tests/interop/wrong_count.stl' (Stereolithography (STL)): Assimp says:");
    /* A GLB whose JSON chunk claims more bytes than follow. */
    npsoff_ir *ir = compile_path("examples/cube.off");
    npsoff_export_options o = {.format = NPSOFF_EXPORT_GLB};
    npsoff_interop_result r;
    assert_int_equal(npsoff_export(ir, &o, &r), NPSOFF_OK);
    unsigned char *glb = r.data;
    glb[12] = 0xFF, glb[13] = 0xFF; /* chunk 0's length */
    tcli_write(at("bad.glb"), glb, r.size);
    npsoff_interop_result_free(&r);
    npsoff_ir_free(ir);
    import_fails(at("bad.glb"), "(GLB): GLB chunk 0 says it is");
    tcli_write_text(at("empty.obj"), "# nothing\n");
    import_fails(at("empty.obj"), "(Wavefront Object): ");
    tcli_write_text(at("garbage.ply"), "ply\nformat ascii 1.0\nelement vertex 99\nend_header\n1 2\n");
    import_fails(at("garbage.ply"), "Stanford Polygon Library (PLY)");
    tcli_write_text(at("lines.obj"), "v 0 0 0\nv 1 0 0\nv 0 0 1\nl 1 2 3\n");
    /* A scene of lines only is imported as lines. */
    npsoff_interop_result l;
    npsoff_ir *lir = import_ok(at("lines.obj"), NULL, &l, NULL);
    assert_int_equal(lir->npolygons, 0);
    assert_int_equal(lir->nlines, 2);
    npsoff_ir_free(lir);
    npsoff_interop_result_free(&l);
}

static void test_obj_negative_indices_no_mtl(void **state) {
    (void)state;
    npsoff_interop_result r;
    uint32_t warnings;
    npsoff_ir *ir = import_ok("tests/interop/negative_no_mtl.obj", NULL, &r, &warnings);
    assert_int_equal(ir->npolygons, 4);
    assert_true(ir->physics.closed);
    assert_true(fabs(ir->physics.volume - 1.0 / 6) < 1e-6);
    assert_int_equal(warnings, 0);
    npsoff_ir_free(ir);
    npsoff_interop_result_free(&r);
}

/* ---- what is not carried ---- */

/* The hand-written glTF files of tests/interop/ (a tetrahedron, its buffer an embedded data
 * URI) with a camera, an animation and a skin: each is one note with exactly this text, also
 * in the output's header comment, and the output lints without a single diagnostic. */
static void test_not_carried_notes(void **state) {
    (void)state;
    static const struct {
        const char *file, *note;
    } cases[] = {
        {"tests/interop/camera.gltf", "1 camera not carried: NPSOFF's viewpoint is computed"},
        {"tests/interop/animation.gltf", "1 animation not carried"},
        {"tests/interop/skin.gltf",
         "skins (bones and weights) not carried: the meshes are taken in their bind pose"},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        npsoff_interop_result r;
        uint32_t warnings = 99;
        npsoff_ir *ir = import_ok(cases[c].file, NULL, &r, &warnings);
        if (r.nnotes != 1 || strcmp(r.notes[0], cases[c].note) != 0)
            fail_msg("%s: %zu notes, the first '%s'; expected only '%s'", cases[c].file, r.nnotes,
                     r.nnotes ? r.notes[0] : "", cases[c].note);
        char header[600];
        snprintf(header, sizeof header, " * note: %s */", cases[c].note);
        if (!strstr((const char *)r.data, header))
            fail_msg("%s: the header lacks '%s'", cases[c].file, header);
        assert_int_equal(ir->npolygons, 4);
        assert_true(ir->physics.closed);
        assert_true(fabs(ir->physics.volume - 1.0 / 6) < 1e-6);
        npsoff_ir_free(ir);
        /* Lint-clean: no errors, no warnings, nothing at all. */
        npsoff_diags *sink = npsoff_diags_new(0);
        assert_int_equal(npsoff_lint_buffer(cases[c].file, r.data, r.size, NULL, sink, NULL), NPSOFF_OK);
        assert_int_equal(npsoff_diags_count(sink), 0);
        assert_int_equal(warnings, 0);
        npsoff_diags_free(sink);
        npsoff_interop_result_free(&r);
    }
}

/* A glTF not made by offc (no NPSOFF extras): its metallic-roughness material by the mapping
 * of docs/interop.md (base b = (0.75, 0.5, 0.25), metallic 0.5, roughness 0.5), its base
 * colour texture relative to the output's folder, and its KHR_lights_punctual point light
 * in NPSOFF's axes, switched on after the geometry. */
static void test_pbr_texture_light(void **state) {
    (void)state;
    npsoff_interop_result r;
    assert_int_equal(
        npsoff_import_file("tests/interop/pbr_light.gltf", "tests/interop/pbr_light.off", NULL, &r),
        NPSOFF_OK);
    uint32_t warnings = 99;
    npsoff_ir *ir = compile_text("pbr_light", r.data, r.size, &warnings);
    assert_int_equal(warnings, 0);
    const char *text = r.data;
    assert_non_null(strstr(text, "defmaterial copper\n    ambient 0.09375 0.0625 0.03125\n"
                                 "    diffuse 0.375 0.25 0.125\n    specular 0.395 0.27 0.145\n"
                                 "    shininess 32\ndefend\n"));
    assert_non_null(strstr(text, "deftexture brick \"textures/brick.png\"\n"));
    assert_non_null(strstr(text, "settexture brick\nsetmaterial copper\ndefpmesh pbr_light\n"));
    assert_non_null(strstr(text, "deflight lamp\n    color 1 0.5 0.25\n"));
    assert_non_null(strstr(text, "    position 0 2 0 1\ndefend\n"));
    assert_non_null(strstr(text, "defend\nsetlight lamp\n"));
    assert_int_equal(ir->npolygons, 4);
    npsoff_ir_free(ir);
    npsoff_interop_result_free(&r);
}

/* An open surface: imported, and the lint warning it will get is a note. */
static void test_open_mesh_note(void **state) {
    (void)state;
    tcli_write_text(at("open.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    npsoff_interop_result r;
    uint32_t warnings = 0;
    npsoff_ir *ir = import_ok(at("open.obj"), NULL, &r, &warnings);
    assert_int_equal(warnings, 1);
    assert_false(ir->physics.closed);
    bool found = false;
    for (size_t i = 0; i < r.nnotes; i++)
        found = found ||
                (strncmp(r.notes[i], "lint will warn: ", 16) == 0 && strstr(r.notes[i], "[open-geometry]"));
    assert_true(found);
    npsoff_ir_free(ir);
    npsoff_interop_result_free(&r);
}

/* ---- options ---- */

static void test_axes_units_scale_name(void **state) {
    (void)state;
    /* An STL is millimetres, Z up, Y forward: (x, y, z) mm is NPSOFF (y, z, x) / 1000 m. */
    tcli_write_text(at("tri.stl"), "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1000 0 0\n"
                                   "vertex 0 2000 0\nendloop\nendfacet\nendsolid t\n");
    npsoff_interop_result r;
    npsoff_ir *ir = import_ok(at("tri.stl"), NULL, &r, NULL);
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t v = 0; v < ir->nvertices; v++)
        for (int j = 0; j < 3; j++)
            lo[j] = fmin(lo[j], ir->vertices[v][j]), hi[j] = fmax(hi[j], ir->vertices[v][j]);
    assert_true(hi[0] == 2 && hi[1] == 0 && hi[2] == 1 && lo[0] == 0 && lo[2] == 0);
    assert_non_null(strstr(r.data, "defpmesh tri\n"));
    npsoff_ir_free(ir);
    npsoff_interop_result_free(&r);
    npsoff_interop_options o = {
        .units = "in", .up = NPSOFF_AXIS_POS_Y, .forward = NPSOFF_AXIS_POS_X, .scale = 2, .name = "9 lives"};
    ir = import_ok(at("tri.stl"), &o, &r, NULL);
    for (size_t v = 0; v < ir->nvertices; v++)
        for (int j = 0; j < 3; j++)
            hi[j] = j == 0 && v == 0 ? -INFINITY : hi[j];
    double maxx = 0, maxy = 0;
    for (size_t v = 0; v < ir->nvertices; v++)
        maxx = fmax(maxx, ir->vertices[v][0]), maxy = fmax(maxy, ir->vertices[v][1]);
    assert_true(fabs(maxx - 1000 * 0.0254 * 2) < 1e-9 && fabs(maxy - 2000 * 0.0254 * 2) < 1e-9);
    assert_non_null(strstr(r.data, "defpmesh _9_lives\n"));
    npsoff_ir_free(ir);
    npsoff_interop_result_free(&r);
    npsoff_interop_options bad = {.up = NPSOFF_AXIS_POS_Y, .forward = NPSOFF_AXIS_NEG_Y};
    assert_int_equal(npsoff_import_file(at("tri.stl"), NULL, &bad, &r), NPSOFF_ERR_ARGUMENT);
    assert_string_equal(r.error, "the up and forward axes must be two different axes (both are along y)");
    npsoff_interop_result_free(&r);
    assert_true(npsoff_axis_parse("-z") == NPSOFF_AXIS_NEG_Z && npsoff_axis_parse("y") == NPSOFF_AXIS_POS_Y);
    assert_true(npsoff_axis_parse("w") == NPSOFF_AXIS_DEFAULT &&
                npsoff_axis_parse("+xy") == NPSOFF_AXIS_DEFAULT);
    assert_true(npsoff_length_unit("mm") == 0.001 && npsoff_length_unit("FEET") == 0.3048 &&
                npsoff_length_unit("cubit") == 0);
}

/* ---- round trips ---- */

/* The volume, first moments and second moments of the polygons as a solid (divergence
 * theorem over the fan triangles, about the origin): what any closed surface weighs at
 * density 1, computed the same way for the original and the import. */
static void moments(const npsoff_ir *ir, double out[10]) {
    memset(out, 0, 10 * sizeof *out);
    for (size_t p = 0; p < ir->npolygons; p++) {
        const npsoff_polygon *poly = &ir->polygons[p];
        const double *a = ir->vertices[ir->corners[poly->first]];
        for (uint32_t i = 1; i + 1 < poly->count; i++) {
            const double *b = ir->vertices[ir->corners[poly->first + i]],
                         *c = ir->vertices[ir->corners[poly->first + i + 1]];
            double det = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
                         a[2] * (b[0] * c[1] - b[1] * c[0]);
            out[0] += det / 6;
            for (int j = 0; j < 3; j++)
                out[1 + j] += det / 24 * (a[j] + b[j] + c[j]);
            for (int j = 0; j < 3; j++)
                out[4 + j] +=
                    det / 60 *
                    (a[j] * a[j] + b[j] * b[j] + c[j] * c[j] + a[j] * b[j] + a[j] * c[j] + b[j] * c[j]);
            int k[3][2] = {{0, 1}, {0, 2}, {1, 2}};
            for (int q = 0; q < 3; q++) {
                int x = k[q][0], y = k[q][1];
                out[7 + q] += det / 120 *
                              (2 * (a[x] * a[y] + b[x] * b[y] + c[x] * c[y]) + a[x] * b[y] + a[y] * b[x] +
                               a[x] * c[y] + a[y] * c[x] + b[x] * c[y] + b[y] * c[x]);
            }
        }
    }
}

static size_t triangles(const npsoff_ir *ir) {
    size_t n = 0;
    for (size_t p = 0; p < ir->npolygons; p++)
        n += ir->polygons[p].count - 2;
    return n;
}

static size_t segments(const npsoff_ir *ir) {
    size_t n = 0;
    for (size_t l = 0; l < ir->nlines; l++)
        n += ir->lines[l].count - 1;
    return n;
}

static void close_rel(double a, double b, double rel, double scale, const char *what, const char *example,
                      const char *fmt) {
    if (!(fabs(a - b) <= rel * fmax(fabs(b), scale)))
        fail_msg("%s as %s: %s %.17g, expected %.17g", example, fmt, what, a, b);
}

static void test_round_trips(void **state) {
    (void)state;
    static const char *const exts[] = {"glb", "gltf", "obj", "stl", "ply"};
    for (size_t e = 0; e < NEXAMPLES; e++) {
        char path[256];
        snprintf(path, sizeof path, "examples/%s.off", examples[e]);
        npsoff_ir *orig = compile_path(path);
        double om[10];
        moments(orig, om);
        double size = 0;
        for (int j = 0; j < 3; j++)
            size = fmax(size, orig->physics.box_max[j] - orig->physics.box_min[j]);
        for (int f = 0; f <= NPSOFF_EXPORT_PLY; f++) {
            npsoff_export_options o = {.format = (npsoff_export_format)f};
            char out[300], mtl[300];
            snprintf(out, sizeof out, "%s.%s", examples[e], exts[f]);
            snprintf(mtl, sizeof mtl, "%s.mtl", examples[e]);
            o.mtl_name = mtl;
            o.frame.name = examples[e];
            npsoff_interop_result r;
            if (npsoff_export(orig, &o, &r) != NPSOFF_OK)
                fail_msg("%s as %s: %s", examples[e], exts[f], r.error);
            tcli_write(at(out), r.data, r.size);
            if (r.extra) tcli_write(at(mtl), r.extra, r.extra_size);
            npsoff_interop_result_free(&r);
            npsoff_ir *back = import_ok(at(out), NULL, &r, NULL);
            /* Polygons: OBJ and PLY keep them; glTF and STL hold triangles. */
            if (f == NPSOFF_EXPORT_OBJ || f == NPSOFF_EXPORT_PLY)
                assert_int_equal(back->npolygons, orig->npolygons);
            else
                assert_int_equal(triangles(back), triangles(orig));
            /* Lines: OBJ and glTF hold them, as segments. */
            if (f == NPSOFF_EXPORT_OBJ || f <= NPSOFF_EXPORT_GLTF)
                assert_int_equal(segments(back), segments(orig));
            /* Every vertex within float32 precision of where it was. */
            for (size_t v = 0; v < back->nvertices; v++) {
                double best = INFINITY;
                for (size_t u = 0; u < orig->nvertices && best > 0; u++) {
                    double d = 0;
                    for (int j = 0; j < 3; j++)
                        d = fmax(d, fabs(back->vertices[v][j] - orig->vertices[u][j]));
                    best = fmin(best, d);
                }
                if (!(best <= 2e-7 * size))
                    fail_msg("%s as %s: vertex %zu moved %g m", examples[e], exts[f], v, best);
            }
            /* Mass properties: the polygons' moments, whatever the format; a glTF's physics exactly. */
            double bm[10];
            moments(back, bm);
            for (int k = 0; k < 10; k++) {
                double scale = k == 0 ? fabs(om[0]) : k < 4 ? fabs(om[0]) * size : fabs(om[0]) * size * size;
                close_rel(bm[k], om[k], 1e-6, scale, "a moment", examples[e], exts[f]);
            }
            if (f <= NPSOFF_EXPORT_GLTF) {
                close_rel(back->physics.mass, orig->physics.mass, 1e-6, 0, "mass", examples[e], exts[f]);
                double inorm = fabs(orig->physics.inertia[0][0]) + fabs(orig->physics.inertia[1][1]) +
                               fabs(orig->physics.inertia[2][2]);
                for (int i = 0; i < 3; i++) {
                    close_rel(back->physics.center_of_mass[i], orig->physics.center_of_mass[i], 1e-6, size,
                              "centre of mass", examples[e], exts[f]);
                    close_rel(back->physics.linear[i], orig->physics.linear[i], 1e-6, 1, "linear velocity",
                              examples[e], exts[f]);
                    close_rel(back->physics.orientation[i], orig->physics.orientation[i], 1e-6, 1,
                              "orientation", examples[e], exts[f]);
                    close_rel(back->physics.location[i], orig->physics.location[i], 1e-6, size, "location",
                              examples[e], exts[f]);
                    for (int j = 0; j < 3; j++)
                        close_rel(back->physics.inertia[i][j], orig->physics.inertia[i][j], 1e-6, inorm,
                                  "inertia", examples[e], exts[f]);
                }
                close_rel(back->physics.elasticity, orig->physics.elasticity, 0, 0, "elasticity", examples[e],
                          exts[f]);
            }
            /* Materials: glTF carries NPSOFF's exactly (extras), OBJ's MTL as floats. */
            if (f <= NPSOFF_EXPORT_OBJ) {
                for (size_t p = 0; p < back->npolygons; p++) {
                    uint32_t bm_i = back->polygons[p].material;
                    if (bm_i == NPSOFF_NONE) continue;
                    const npsoff_material *b = &back->materials[bm_i], *a = NULL;
                    for (size_t k = 0; k < orig->nmaterials; k++)
                        if (strcmp(orig->materials[k].name, b->name) == 0) a = &orig->materials[k];
                    if (!a && strcmp(b->name, "default") == 0) continue;
                    if (!a)
                        fail_msg("%s as %s: material '%s' is not the original's", examples[e], exts[f],
                                 b->name);
                    double tol = f == NPSOFF_EXPORT_OBJ ? 1e-6 : 0;
                    for (int j = 0; j < 3; j++) {
                        close_rel(b->diffuse[j], a->diffuse[j], 0, tol, "diffuse", examples[e], exts[f]);
                        close_rel(b->specular[j], a->specular[j], 0, tol, "specular", examples[e], exts[f]);
                        close_rel(b->emission[j], a->emission[j], 0, tol, "emission", examples[e], exts[f]);
                    }
                    close_rel(b->alpha, a->alpha, 0, tol, "alpha", examples[e], exts[f]);
                    close_rel(b->shininess, a->shininess, 0, f == NPSOFF_EXPORT_OBJ ? 1e-4 : 0, "shininess",
                              examples[e], exts[f]);
                }
            }
            npsoff_ir_free(back);
            npsoff_interop_result_free(&r);
        }
        npsoff_ir_free(orig);
    }
}

/* The same input, the same bytes: import and export, twice each. */
static void test_deterministic(void **state) {
    (void)state;
    npsoff_ir *ir = compile_path("examples/jet.off");
    for (int f = 0; f <= NPSOFF_EXPORT_PLY; f++) {
        npsoff_export_options o = {.format = (npsoff_export_format)f, .frame.name = "jet"};
        npsoff_interop_result a, b;
        assert_int_equal(npsoff_export(ir, &o, &a), NPSOFF_OK);
        assert_int_equal(npsoff_export(ir, &o, &b), NPSOFF_OK);
        assert_int_equal(a.size, b.size);
        assert_memory_equal(a.data, b.data, a.size);
        if (f == NPSOFF_EXPORT_GLB) tcli_write(at("jet.glb"), a.data, a.size);
        npsoff_interop_result_free(&a);
        npsoff_interop_result_free(&b);
    }
    npsoff_ir_free(ir);
    npsoff_interop_result a, b;
    assert_int_equal(npsoff_import_file(at("jet.glb"), NULL, NULL, &a), NPSOFF_OK);
    assert_int_equal(npsoff_import_file(at("jet.glb"), NULL, NULL, &b), NPSOFF_OK);
    assert_int_equal(a.size, b.size);
    assert_memory_equal(a.data, b.data, a.size);
    assert_null(strstr(a.data, "Dec")); /* no date anywhere: the header names the source only */
    assert_non_null(
        strstr(a.data, "/* jet - imported by offc 0.1.0 from 'jet.glb' (glTF 2.0 binary (GLB)).\n"));
    npsoff_interop_result_free(&a);
    npsoff_interop_result_free(&b);
}

/* --no-physics leaves both drafts out; with them, they are used, never required. */
static void test_gltf_physics_marking(void **state) {
    (void)state;
    npsoff_ir *ir = compile_path("examples/cube.off");
    npsoff_export_options o = {.format = NPSOFF_EXPORT_GLTF};
    npsoff_interop_result r;
    assert_int_equal(npsoff_export(ir, &o, &r), NPSOFF_OK);
    assert_non_null(
        strstr(r.data, "\"extensionsUsed\":[\"KHR_implicit_shapes\",\"KHR_physics_rigid_bodies\"]"));
    assert_null(strstr(r.data, "extensionsRequired"));
    assert_non_null(strstr(r.data, "\"motion\":{\"mass\":700.0,"));
    assert_non_null(strstr(r.data, "{\"type\":\"box\",\"box\":{\"size\":[1.0,1.0,1.0]}}"));
    assert_non_null(strstr(r.data, "\"physicsMaterials\":[{\"restitution\":0.5}]"));
    npsoff_interop_result_free(&r);
    o.no_physics = true;
    assert_int_equal(npsoff_export(ir, &o, &r), NPSOFF_OK);
    assert_null(strstr(r.data, "KHR_"));
    npsoff_interop_result_free(&r);
    npsoff_ir_free(ir);
}

/* Files made by Assimp's own command-line tool from our objects import as ours do. */
static void test_assimp_tool_files(void **state) {
    (void)state;
    char cmd[2048];
    npsoff_ir *orig = compile_path("examples/cube.off");
    npsoff_export_options o = {.format = NPSOFF_EXPORT_OBJ, .mtl_name = "cube.mtl"};
    npsoff_interop_result r;
    assert_int_equal(npsoff_export(orig, &o, &r), NPSOFF_OK);
    tcli_write(at("cube.obj"), r.data, r.size);
    tcli_write(at("cube.mtl"), r.extra, r.extra_size);
    npsoff_interop_result_free(&r);
    static const struct {
        const char *id, *ext;
        size_t polygons;
    } outs[] = {{"stl", "stl", 12}, {"plyb", "ply", 6}, {"glb2", "glb", 12}, {"objnomtl", "obj", 6}};
    for (size_t i = 0; i < sizeof outs / sizeof outs[0]; i++) {
        char name[64];
        snprintf(name, sizeof name, "by_assimp_%s.%s", outs[i].id, outs[i].ext);
        snprintf(cmd, sizeof cmd, "assimp export '%s' '%s' -f%s > /dev/null 2>&1", at("cube.obj"), at(name),
                 outs[i].id);
        assert_int_equal(system(cmd), 0);
        /* Assimp writes every format in the OBJ's own axes and units: say so. */
        npsoff_interop_options io = {.up = NPSOFF_AXIS_POS_Y, .forward = NPSOFF_AXIS_NEG_Z, .units = "m"};
        npsoff_ir *back = import_ok(at(name), &io, &r, NULL);
        assert_int_equal(back->npolygons, outs[i].polygons);
        assert_true(fabs(back->physics.volume - 1) < 1e-6);
        assert_true(back->physics.closed);
        npsoff_ir_free(back);
        npsoff_interop_result_free(&r);
    }
    npsoff_ir_free(orig);
}

/* ---- the commands ---- */

static void test_commands(void **state) {
    (void)state;
    char *out, *err;
    /* --list names Assimp's formats and our OFF reader. */
    assert_int_equal(tcli_run(NULL, &out, &err, (const char *[]){"import", "--list", NULL}), 0);
    assert_non_null(strstr(out, "obj      Wavefront Object\n"));
    assert_non_null(strstr(out, "off      Geomview OFF (offc's own reader, not Assimp's)\n"));
    assert_non_null(strstr(out, "glb      "));
    free(out), free(err);
    /* A bad input: one error, exit 1, nothing written, an existing output untouched. */
    tcli_write_text(at("keep.off"), "old\n");
    assert_int_equal(
        tcli_run(NULL, &out, &err,
                 (const char *[]){"import", "tests/interop/bad_index.off", "-o", at("keep.off"), NULL}),
        1);
    assert_string_equal(
        err, "offc: cannot import 'tests/interop/bad_index.off' (Geomview OFF): line 9: face 2: index 7 "
             "is not a vertex (the file has 4, numbered from 0)\n");
    free(out), free(err);
    size_t n;
    char *kept = tu_read_file(at("keep.off"), &n);
    assert_string_equal(kept, "old\n");
    free(kept);
    assert_int_equal(
        tcli_run(NULL, &out, &err,
                 (const char *[]){"import", "tests/interop/bad_index.off", "-o", at("new.off"), NULL}),
        1);
    free(out), free(err);
    assert_int_equal(access(at("new.off"), F_OK), -1);
    /* A good one: the summary on stderr, the text in the file, lint clean. */
    assert_int_equal(tcli_run(NULL, &out, &err,
                              (const char *[]){"import", "tests/interop/12gon.off", "-o", at("p.off"), NULL}),
                     0);
    assert_string_equal(
        err, "imported 'tests/interop/12gon.off' (Geomview OFF): 14 polygons, 0 lines, 0 materials\n");
    free(out), free(err);
    assert_int_equal(tcli_run(NULL, &out, &err, (const char *[]){"lint", at("p.off"), NULL}), 0);
    assert_string_equal(err, "0 errors, 0 warnings in 1 file\n");
    free(out), free(err);
    /* Export: the format from the name; OBJ writes its MTL beside it; usage errors. */
    assert_int_equal(tcli_run(NULL, &out, &err,
                              (const char *[]){"export", "-q", "examples/cube.off", "-o", at("c.obj"), NULL}),
                     0);
    free(out), free(err);
    char *obj = tu_read_file(at("c.obj"), NULL), *mtl = tu_read_file(at("c.mtl"), NULL);
    assert_non_null(strstr(obj, "\nmtllib c.mtl\n"));
    assert_non_null(strstr(mtl, "newmtl cube_wood\n"));
    free(obj), free(mtl);
    assert_int_equal(
        tcli_run(NULL, &out, &err, (const char *[]){"export", "examples/cube.off", "-o", at("c.dae"), NULL}),
        2);
    assert_non_null(strstr(err, "cannot tell the format from"));
    free(out), free(err);
    assert_int_equal(
        tcli_run(NULL, &out, &err,
                 (const char *[]){"export", "examples/cube.off", "--ascii", "-o", at("c.glb"), NULL}),
        2);
    assert_string_equal(
        err, "offc: --ascii applies to STL and PLY only\nTry 'offc export --help' for more information.\n");
    free(out), free(err);
    assert_int_equal(
        tcli_run(NULL, &out, &err, (const char *[]){"import", "x.obj", "--up", "w", "-o", "y.off", NULL}), 2);
    assert_string_equal(err, "offc: 'w' is not an axis: +x, -x, +y, -y, +z or -z\nTry 'offc import --help' "
                             "for more information.\n");
    free(out), free(err);
    /* An export of a file with errors writes nothing. */
    tcli_write_text(at("broken.off"), "defpoly 0 0 1 3 0 0 0\n");
    assert_int_equal(
        tcli_run(NULL, &out, &err, (const char *[]){"export", at("broken.off"), "-o", at("b.glb"), NULL}), 1);
    free(out), free(err);
    assert_int_equal(access(at("b.glb"), F_OK), -1);
}

int main(int argc, char **argv) {
    (void)argc;
    tcli_init(argv[0], "offc-interop");
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_geomview_comments_and_crlf),
        cmocka_unit_test(test_geomview_12gon),
        cmocka_unit_test(test_geomview_colours_with_normals),
        cmocka_unit_test(test_geomview_face_colours),
        cmocka_unit_test(test_geomview_homogeneous),
        cmocka_unit_test(test_geomview_bad_input),
        cmocka_unit_test_setup_teardown(test_bad_files, tcli_scratch_setup, tcli_scratch_teardown),
        cmocka_unit_test(test_obj_negative_indices_no_mtl),
        cmocka_unit_test(test_not_carried_notes),
        cmocka_unit_test(test_pbr_texture_light),
        cmocka_unit_test_setup_teardown(test_open_mesh_note, tcli_scratch_setup, tcli_scratch_teardown),
        cmocka_unit_test_setup_teardown(test_axes_units_scale_name, tcli_scratch_setup,
                                        tcli_scratch_teardown),
        cmocka_unit_test_setup_teardown(test_round_trips, tcli_scratch_setup, tcli_scratch_teardown),
        cmocka_unit_test_setup_teardown(test_deterministic, tcli_scratch_setup, tcli_scratch_teardown),
        cmocka_unit_test(test_gltf_physics_marking),
        cmocka_unit_test_setup_teardown(test_assimp_tool_files, tcli_scratch_setup, tcli_scratch_teardown),
        cmocka_unit_test_setup_teardown(test_commands, tcli_scratch_setup, tcli_scratch_teardown),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    npsoff_shutdown();
    return rc;
}
