/* import.c - `offc import`: another format's scene to NPSOFF text (interop.h,
 * docs/interop.md).  Geomview OFF is read by the front end's reader (grammar/geomview.c);
 * everything else by Assimp.  The scene's meshes are walked with their node transforms,
 * turned into NPSOFF's frame and metres, merged into one vertex pool (model.c), written, and
 * compiled once more by the compiler library to make sure the text is what offc accepts. */
#define _DEFAULT_SOURCE /* realpath */

#include <assimp/cimport.h>
#include <assimp/importerdesc.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#include "../grammar/geomview.h"
#include "assimp_dl.h"
#include "frame.h"
#include "gltf_read.h"
#include "model.h"
#include "npsoff/compiler.h"
#include "npsoff/diag.h"
#include "npsoff/formats.h"
#include "npsoff/interop.h"

#define PI 3.14159265358979323846
#define MAX_COLOUR_MATERIALS 1024
/* An output of at most this many polygons and lines is compiled again before it is handed
 * back (its errors would be offc's bug; its warnings become notes); a larger one is not, to
 * keep the import's memory within its promise (docs/interop.md, "Memory"). */
#define IMPORT_CHECK_LIMIT 50000

void npsoff_interop_result_free(npsoff_interop_result *r) {
    if (!r) return;
    for (size_t i = 0; i < r->nnotes; i++)
        free(r->notes[i]);
    free(r->notes);
    free(r->data);
    free(r->extra);
    r->notes = NULL;
    r->nnotes = 0;
    r->data = r->extra = NULL;
    r->size = r->extra_size = 0;
}

static npsoff_status fail(npsoff_interop_result *r, npsoff_status st, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
static npsoff_status fail(npsoff_interop_result *r, npsoff_status st, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(r->error, sizeof r->error, fmt, ap);
    va_end(ap);
    return st;
}

/* The base name of path without its extension. */
static void base_name(const char *path, char *buf, size_t size) {
    const char *slash = strrchr(path, '/');
    const char *b = slash ? slash + 1 : path;
    const char *dot = strrchr(b, '.');
    size_t n = dot && dot > b ? (size_t)(dot - b) : strlen(b);
    snprintf(buf, size, "%.*s", (int)(n < 200 ? n : 200), b);
}

/* The file's first `limit` bytes (all of it when it is shorter), NUL-terminated. */
static bool read_all(const char *path, size_t limit, unsigned char **data, size_t *size, char *why,
                     size_t why_size) {
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(why, why_size, "cannot read '%s': %s", path, strerror(errno));
        return false;
    }
    struct stat st;
    if (fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode)) {
        fclose(f);
        snprintf(why, why_size, "cannot read '%s': it is not a regular file", path);
        return false;
    }
    size_t n = (uint64_t)st.st_size < limit ? (size_t)st.st_size : limit;
    unsigned char *buf = n < SIZE_MAX ? malloc(n + 1) : NULL;
    if (!buf || fread(buf, 1, n, f) != n) {
        int e = errno;
        free(buf);
        fclose(f);
        snprintf(why, why_size, "cannot read '%s': %s", path, buf ? strerror(e) : "out of memory");
        return false;
    }
    fclose(f);
    buf[n] = '\0';
    *data = buf;
    *size = n;
    return true;
}

/* The text compiled again: errors mean offc wrote what it does not accept (a bug, never the
 * input's fault); warnings (open geometry, say) are the input's and become notes. */
static npsoff_status finish(im_model *m, const char *object_name, const char *path,
                            npsoff_interop_result *r) {
    const char *slash = strrchr(path, '/'), *source = slash ? slash + 1 : path;
    if (m->nomem) return fail(r, NPSOFF_ERR_NOMEM, "out of memory");
    if (m->dropped_degenerate)
        im_note(m, "%zu degenerate polygon%s (a repeated vertex, or no area) left out", m->dropped_degenerate,
                m->dropped_degenerate == 1 ? "" : "s");
    if (m->split_nonplanar)
        im_note(m, "%zu non-planar polygon%s split into triangles", m->split_nonplanar,
                m->split_nonplanar == 1 ? "" : "s");
    if (m->dropped_points)
        im_note(m, "%zu point%s left out: NPSOFF draws no points", m->dropped_points,
                m->dropped_points == 1 ? "" : "s");
    /* Nothing can unset a material: when some geometry has one and some none, the rest is
     * drawn in a material of NPSOFF's defaults, named so. */
    bool some = false, none = false;
    for (size_t f = 0; f < m->nfaces; f++) {
        none = none || m->faces[f].material == IM_NONE;
        some = some || m->faces[f].material != IM_NONE;
    }
    for (size_t l = 0; l < m->nlines; l++) {
        none = none || m->lines[l].material == IM_NONE;
        some = some || m->lines[l].material != IM_NONE;
    }
    if (some && none) {
        uint32_t def = im_material_add(m, "default");
        if (def == IM_NONE) return fail(r, NPSOFF_ERR_NOMEM, "out of memory");
        m->materials[def].used = true;
        for (size_t f = 0; f < m->nfaces; f++)
            if (m->faces[f].material == IM_NONE) m->faces[f].material = def;
        for (size_t l = 0; l < m->nlines; l++)
            if (m->lines[l].material == IM_NONE) m->lines[l].material = def;
    }
    /* What is written, counted from the model (the compiler's IR of the text has the same
     * polygons, lines and materials; the tests hold the two to each other). */
    size_t npolygons = m->nfaces, nlines = m->nlines, nmaterials = 0;
    for (size_t i = 0; i < m->nmaterials; i++)
        nmaterials += m->materials[i].used;
    bool check = npolygons + nlines <= IMPORT_CHECK_LIMIT;
    /* The text goes to an unnamed temporary file as it is written and the geometry is freed;
     * a small one is then compiled again from that file, as a stream (docs/interop.md,
     * "Memory"), a large one is not: the compiler's syntax tree and IR of a mesh take some
     * 450 bytes a polygon, ten times an ASCII PLY's own. */
    char why[256];
    FILE *tmp = tmpfile();
    if (!tmp)
        return fail(r, NPSOFF_ERR_IO, "cannot import '%s': no temporary file for the text: %s", path,
                    strerror(errno));
    npsoff_status st = im_write(m, object_name, source, r->format, tmp, why, sizeof why);
    im_release_geometry(m);
    if (st == NPSOFF_OK && (fflush(tmp) != 0 || fseeko(tmp, 0, SEEK_SET) != 0)) {
        snprintf(why, sizeof why, "cannot write the text: %s", strerror(errno));
        st = NPSOFF_ERR_IO;
    }
    if (st != NPSOFF_OK) {
        fclose(tmp);
        if (st == NPSOFF_ERR_INVALID) return fail(r, st, "cannot import '%s' (%s): %s", path, r->format, why);
        if (st == NPSOFF_ERR_IO) return fail(r, st, "cannot import '%s': %s", path, why);
        return fail(r, st, "out of memory");
    }
    r->npolygons = npolygons;
    r->nlines = nlines;
    r->nmaterials = nmaterials;
    npsoff_diags *sink = NULL;
    npsoff_ir *ir = NULL;
    if (!check) {
        im_note(m,
                "not compiled again to check it (%zu polygons and lines, more than %d): run offc lint on the "
                "output for lint's warnings",
                npolygons + nlines, IMPORT_CHECK_LIMIT);
    } else {
        sink = npsoff_diags_new(0);
        st = sink ? npsoff_compile_stream(object_name, tmp, NULL, sink, &ir) : NPSOFF_ERR_NOMEM;
    }
    if (st == NPSOFF_ERR_INVALID) {
        const npsoff_diag *d = NULL;
        for (uint32_t i = 0; i < npsoff_diags_count(sink); i++)
            if (npsoff_diags_get(sink, i)->severity == NPSOFF_SEV_ERROR)
                d = d ? d : npsoff_diags_get(sink, i);
        fail(r, st, "offc wrote text its own compiler refuses (a bug in offc import): line %u: %s [%s]",
             d ? d->span.line : 0, d ? d->message : "?", d ? npsoff_rule_name(d->rule) : "?");
    } else if (st == NPSOFF_OK && check) {
        for (uint32_t i = 0; i < npsoff_diags_count(sink); i++) {
            const npsoff_diag *d = npsoff_diags_get(sink, i);
            if (d->severity == NPSOFF_SEV_WARNING && !d->attached)
                im_note(m, "lint will warn: %s [%s]", d->message, npsoff_rule_name(d->rule));
        }
        if (ir->npolygons != npolygons || ir->nlines != nlines || ir->nmaterials != nmaterials)
            st =
                fail(r, NPSOFF_ERR_INVALID,
                     "offc wrote text whose counts are not its own (a bug in offc import): %zu polygons, %zu "
                     "lines, %zu materials written, %zu, %zu, %zu compiled",
                     npolygons, nlines, nmaterials, ir->npolygons, ir->nlines, ir->nmaterials);
    } else if (st == NPSOFF_ERR_IO) {
        fail(r, st, "cannot import '%s': cannot read the text back: %s", path, strerror(errno));
    }
    npsoff_ir_free(ir);
    npsoff_diags_free(sink);
    /* Only now is the text read back whole, into the result the caller writes out. */
    char *text = NULL;
    off_t end = -1;
    if (st == NPSOFF_OK) {
        if (fseeko(tmp, 0, SEEK_END) != 0 || (end = ftello(tmp)) < 0 || fseeko(tmp, 0, SEEK_SET) != 0) {
            st = fail(r, NPSOFF_ERR_IO, "cannot import '%s': cannot read the text back: %s", path,
                      strerror(errno));
        } else if ((uint64_t)end >= SIZE_MAX || !(text = malloc((size_t)end + 1))) {
            st = fail(r, NPSOFF_ERR_NOMEM, "out of memory");
        } else if (fread(text, 1, (size_t)end, tmp) != (size_t)end) {
            st = fail(r, NPSOFF_ERR_IO, "cannot import '%s': cannot read the text back", path);
        } else {
            text[end] = '\0';
        }
    }
    fclose(tmp);
    if (st != NPSOFF_OK) {
        free(text);
        return st == NPSOFF_ERR_NOMEM ? fail(r, st, "out of memory") : st;
    }
    r->data = text;
    r->size = (size_t)end;
    r->notes = m->notes;
    r->nnotes = m->nnotes;
    m->notes = NULL;
    m->nnotes = 0;
    return NPSOFF_OK;
}

/* ---- Geomview OFF ---- */

static uint32_t colour_material(im_model *m, const float rgba[4], uint32_t *ncolour) {
    char name[32];
    int rgb[4];
    for (int i = 0; i < 4; i++)
        rgb[i] = (int)lround(rgba[i] * 255.0);
    snprintf(name, sizeof name, "rgb_%02x%02x%02x%s%02x", rgb[0], rgb[1], rgb[2], rgb[3] != 255 ? "_a" : "",
             rgb[3] != 255 ? rgb[3] : 0);
    if (rgb[3] == 255) name[10] = '\0';
    for (size_t i = 0; i < m->nmaterials; i++)
        if (strcmp(m->materials[i].name, name) == 0) return (uint32_t)i;
    if (*ncolour >= MAX_COLOUR_MATERIALS) return IM_NONE;
    uint32_t k = im_material_add(m, name);
    if (k == IM_NONE) return k;
    (*ncolour)++;
    for (int i = 0; i < 3; i++) {
        m->materials[k].diffuse[i] = rgb[i] / 255.0;
        m->materials[k].ambient[i] = 0.2 * (rgb[i] / 255.0);
    }
    m->materials[k].alpha = rgb[3] / 255.0;
    return k;
}

npsoff_status npsoff_import_geomview(const char *name, const void *data, size_t size,
                                     const npsoff_interop_options *options, npsoff_interop_result *r) {
    memset(r, 0, sizeof *r);
    snprintf(r->format, sizeof r->format, "Geomview OFF");
    const frame_convention *conv = frame_convention_of("off");
    frame f;
    if (!frame_make(&f, options, conv->up, conv->forward, conv->unit, r->error, sizeof r->error))
        return NPSOFF_ERR_ARGUMENT;
    geomview_mesh g;
    char why[512];
    uint32_t line = 0;
    npsoff_status st = geomview_read(data, size, &g, why, sizeof why, &line);
    if (st != NPSOFF_OK) {
        geomview_free(&g);
        if (st == NPSOFF_ERR_NOMEM) return fail(r, st, "out of memory");
        if (line) return fail(r, st, "cannot import '%s' (Geomview OFF): line %u: %s", name, line, why);
        return fail(r, st, "cannot import '%s' (Geomview OFF): %s", name, why);
    }
    snprintf(r->format, sizeof r->format, "Geomview %s", g.keyword);
    im_model m;
    im_init(&m);
    uint32_t *pool = malloc((g.nvertices ? g.nvertices : 1) * sizeof *pool);
    uint32_t *idx = NULL;
    size_t idx_cap = 0;
    if (!pool) m.nomem = true;
    for (uint32_t v = 0; v < g.nvertices && !m.nomem; v++) {
        double p[3];
        frame_point_in(&f, &g.xyz[3 * (size_t)v], p);
        pool[v] = im_vertex(&m, p);
    }
    uint32_t ncolour = 0, uncoloured = IM_NONE;
    bool too_many = false;
    for (uint32_t fc = 0; fc < g.nfaces && !m.nomem; fc++) {
        uint32_t k = g.start[fc + 1] - g.start[fc];
        if (k > idx_cap) {
            uint32_t *grown = realloc(idx, k * sizeof *idx);
            if (!grown) {
                m.nomem = true;
                break;
            }
            idx = grown;
            idx_cap = k;
        }
        float rgba[4] = {0, 0, 0, 0};
        bool coloured = false;
        if (g.face_rgba && g.face_has_rgba[fc]) {
            memcpy(rgba, &g.face_rgba[4 * (size_t)fc], sizeof rgba);
            coloured = true;
        } else if (g.vertex_rgba) {
            for (uint32_t i = 0; i < k; i++)
                for (int j = 0; j < 4; j++)
                    rgba[j] += g.vertex_rgba[4 * (size_t)g.idx[g.start[fc] + i] + (size_t)j] / (float)k;
            coloured = true;
        }
        uint32_t mat = IM_NONE;
        if (coloured) {
            mat = colour_material(&m, rgba, &ncolour);
            if (mat == IM_NONE && !m.nomem) too_many = true;
        }
        (void)uncoloured;
        for (uint32_t i = 0; i < k; i++)
            idx[i] = pool[g.idx[g.start[fc] + i]];
        im_face_add(&m, idx, k, mat);
    }
    if (g.vertex_rgba && !g.face_rgba)
        im_note(&m, "vertex colours became one material per face (their average)");
    if (too_many)
        im_note(&m, "more than %d colours: the faces past them keep the default material",
                MAX_COLOUR_MATERIALS);
    if (g.colormap_faces)
        im_note(&m,
                "%u face%s coloured by a colormap index drawn in the default material (the colormap is not "
                "carried)",
                g.colormap_faces, g.colormap_faces == 1 ? "" : "s");
    if (g.normals)
        im_note(&m, "vertex normals not carried: NPSOFF computes each face's normal from its winding");
    if (g.texcoords) im_note(&m, "texture coordinates not carried: NPSOFF stores none");
    free(pool);
    free(idx);
    geomview_free(&g);
    char object[256], buf[256];
    base_name(name, buf, sizeof buf);
    im_sanitize_name(options && options->name ? options->name : buf, "object", object, sizeof object);
    st = finish(&m, object, name, r);
    im_release(&m);
    return st;
}

/* ---- Assimp ---- */

typedef struct walk {
    im_model *m;
    const struct aiScene *sc;
    frame f;
    uint32_t *materials; /* Assimp material -> model material, IM_NONE until used */
    json_t *gltf;        /* a glTF's JSON (physics, NPSOFF extras), or NULL */
    const char *src_dir, *out_dir;
    bool skip_root_transform;
    uint32_t ncolour;
    bool too_many_colours, tex_coords, normals, bones, morphs, points;
    bool stl; /* its normals are facet normals by definition, whatever their noise */
    bool x3d; /* X3D's material terms (material_of) */
} walk;

static double clamp01(double v, bool *clamped) {
    if (v < 0 || v > 1 || !isfinite(v)) *clamped = true;
    return !isfinite(v) ? 0 : v < 0 ? 0 : v > 1 ? 1 : v;
}

/* The NPSOFF material offc's own glTF export put in a material's extras, by name. */
static json_t *npsoff_extras(const walk *w, const char *name) {
    json_t *mats = w->gltf ? json_object_get(w->gltf, "materials") : NULL;
    size_t i;
    json_t *mat;
    json_array_foreach(mats, i, mat) {
        json_t *n = json_object_get(mat, "name");
        if (json_is_string(n) && strcmp(json_string_value(n), name) == 0)
            return json_object_get(json_object_get(mat, "extras"), "npsoff");
    }
    return NULL;
}

static bool json_vec(json_t *o, const char *key, double *out, size_t k) {
    json_t *a = json_object_get(o, key);
    if (!json_is_array(a) || json_array_size(a) != k) return false;
    for (size_t i = 0; i < k; i++) {
        json_t *v = json_array_get(a, i);
        if (!json_is_number(v) || !isfinite(json_number_value(v))) return false;
        out[i] = json_number_value(v);
    }
    return true;
}

/* Relative path from folder `from` to file `to` (both absolute, normalised): one "../" for each
 * folder of `from` below the folders they share, then the rest of `to`.  When `from` is itself
 * one of `to`'s folders nothing of it is left (its end is where the rest of `to` begins, so
 * nothing is read past either string). */
static void relative_path(const char *from, const char *to, char *buf, size_t size) {
    size_t i = 0, shared = 0; /* shared: the length of the folders both begin with */
    while (from[i] && from[i] == to[i]) {
        if (from[i] == '/') shared = i + 1;
        i++;
    }
    const char *up = from + shared, *down = to + shared;
    if (from[i] == '\0' && to[i] == '/') {
        up = from + i;
        down = to + i + 1;
    }
    size_t n = 0;
    buf[0] = '\0';
    for (const char *p = up; *p;) {
        const char *slash = strchr(p, '/');
        if (slash != p && n + 3 < size) {
            memcpy(buf + n, "../", 4);
            n += 3;
        }
        p = slash ? slash + 1 : p + strlen(p);
    }
    snprintf(buf + n, size - n, "%s", down);
}

static void texture_of(walk *w, const struct aiMaterial *am, uint32_t k) {
    struct aiString path;
    enum aiTextureType types[] = {aiTextureType_BASE_COLOR, aiTextureType_DIFFUSE};
    for (size_t t = 0; t < 2; t++) {
        if (aiGetMaterialTexture(am, types[t], 0, &path, NULL, NULL, NULL, NULL, NULL, NULL) != AI_SUCCESS)
            continue;
        const char *p = path.data;
        if (p[0] == '\0') continue; /* an image with no file (X3D's <ImageTexture/>): none */
        if (p[0] == '*' || strncmp(p, "data:", 5) == 0) {
            im_note(w->m, "embedded texture images not carried: NPSOFF textures are image files");
            return;
        }
        char full[PATH_MAX * 2], rel[PATH_MAX * 2];
        if (p[0] == '/')
            snprintf(full, sizeof full, "%s", p);
        else
            snprintf(full, sizeof full, "%s/%s", w->src_dir, p);
        relative_path(w->out_dir, full, rel, sizeof rel);
        if (strlen(rel) > 1000 || strpbrk(rel, "\"\n\r")) {
            im_note(w->m, "a texture path NPSOFF cannot quote left out");
            return;
        }
        char tname[80];
        base_name(p, tname, sizeof tname);
        uint32_t tex = im_texture_add(w->m, tname, rel);
        w->m->materials[k].texture = tex;
        return;
    }
}

/* Assimp material i as an NPSOFF material: Phong terms as they are; PBR metallic-roughness
 * (glTF) by the mapping of docs/interop.md; offc's own export's extras exactly. */
static uint32_t material_of(walk *w, unsigned int i) {
    if (i >= w->sc->mNumMaterials) return IM_NONE;
    if (w->materials[i] != IM_NONE) return w->materials[i];
    const struct aiMaterial *am = w->sc->mMaterials[i];
    struct aiString name;
    if (aiGetMaterialString(am, AI_MATKEY_NAME, &name) != AI_SUCCESS) name.data[0] = '\0', name.length = 0;
    /* The material Assimp makes up for a format that has none (STL, PLY) is not the file's:
     * its geometry is drawn in NPSOFF's default material. */
    if (strcmp(name.data, AI_DEFAULT_MATERIAL_NAME) == 0) return IM_NONE;
    uint32_t k = im_material_add(w->m, name.data[0] ? name.data : "material");
    if (k == IM_NONE) return k;
    w->materials[i] = k;
    im_material *mat = &w->m->materials[k];
    bool clamped = false;
    json_t *extras = name.data[0] ? npsoff_extras(w, name.data) : NULL;
    if (extras) {
        double v[3], s;
        if (json_vec(extras, "emission", v, 3)) memcpy(mat->emission, v, sizeof v);
        if (json_vec(extras, "ambient", v, 3)) memcpy(mat->ambient, v, sizeof v);
        if (json_vec(extras, "diffuse", v, 3)) memcpy(mat->diffuse, v, sizeof v);
        if (json_vec(extras, "specular", v, 3)) memcpy(mat->specular, v, sizeof v);
        json_t *js = json_object_get(extras, "shininess"), *ja = json_object_get(extras, "alpha");
        if (json_is_number(js) && isfinite(s = json_number_value(js)))
            mat->shininess = s < 0 ? 0 : s > 128 ? 128 : s;
        if (json_is_number(ja) && isfinite(s = json_number_value(ja))) mat->alpha = s;
        for (int j = 0; j < 3; j++) {
            mat->emission[j] = clamp01(mat->emission[j], &clamped);
            mat->ambient[j] = clamp01(mat->ambient[j], &clamped);
            mat->diffuse[j] = clamp01(mat->diffuse[j], &clamped);
            mat->specular[j] = clamp01(mat->specular[j], &clamped);
        }
        mat->alpha = clamp01(mat->alpha, &clamped);
        texture_of(w, am, k);
        return k;
    }
    struct aiColor4D c;
    ai_real metallic = 0, roughness = 1, f;
    bool pbr = aiGetMaterialFloat(am, AI_MATKEY_METALLIC_FACTOR, &metallic) == AI_SUCCESS;
    pbr = aiGetMaterialFloat(am, AI_MATKEY_ROUGHNESS_FACTOR, &roughness) == AI_SUCCESS || pbr;
    if (pbr && aiGetMaterialColor(am, AI_MATKEY_BASE_COLOR, &c) == AI_SUCCESS) {
        double m_ = clamp01(metallic, &clamped), r_ = clamp01(roughness, &clamped);
        double base[3] = {c.r, c.g, c.b};
        for (int j = 0; j < 3; j++) {
            double b = clamp01(base[j], &clamped);
            mat->diffuse[j] = b * (1 - m_);
            mat->ambient[j] = 0.2 * mat->diffuse[j] / 0.8;
            mat->specular[j] = 0.04 * (1 - m_) + b * m_;
        }
        mat->shininess = 128 * (1 - r_) * (1 - r_);
        mat->alpha = clamp01(c.a, &clamped);
    } else {
        if (aiGetMaterialColor(am, AI_MATKEY_COLOR_DIFFUSE, &c) == AI_SUCCESS) {
            mat->diffuse[0] = clamp01(c.r, &clamped), mat->diffuse[1] = clamp01(c.g, &clamped),
            mat->diffuse[2] = clamp01(c.b, &clamped);
        }
        if (aiGetMaterialColor(am, AI_MATKEY_COLOR_AMBIENT, &c) == AI_SUCCESS) {
            mat->ambient[0] = clamp01(c.r, &clamped), mat->ambient[1] = clamp01(c.g, &clamped),
            mat->ambient[2] = clamp01(c.b, &clamped);
        }
        double strength = 1;
        if (aiGetMaterialFloat(am, AI_MATKEY_SHININESS_STRENGTH, &f) == AI_SUCCESS) strength = f;
        if (aiGetMaterialColor(am, AI_MATKEY_COLOR_SPECULAR, &c) == AI_SUCCESS) {
            mat->specular[0] = clamp01(c.r * strength, &clamped),
            mat->specular[1] = clamp01(c.g * strength, &clamped),
            mat->specular[2] = clamp01(c.b * strength, &clamped);
        }
        if (aiGetMaterialFloat(am, AI_MATKEY_SHININESS, &f) == AI_SUCCESS) {
            if (f > 128) clamped = true;
            mat->shininess = f < 0 ? 0 : f > 128 ? 128 : f;
        }
        if (aiGetMaterialFloat(am, AI_MATKEY_OPACITY, &f) == AI_SUCCESS) mat->alpha = clamp01(f, &clamped);
        /* X3D's Material is not OpenGL's (X3D 3.3 section 17.2.2): its shininess in [0, 1] is
         * the exponent over 128, and its ambient term is ambientIntensity times the diffuse
         * colour (Assimp passes the intensity on as a grey). */
        if (w->x3d) {
            if (aiGetMaterialFloat(am, AI_MATKEY_SHININESS, &f) == AI_SUCCESS) {
                double s = 128.0 * f;
                if (s > 128 || s < 0) clamped = true;
                mat->shininess = s < 0 ? 0 : s > 128 ? 128 : s;
            }
            if (aiGetMaterialColor(am, AI_MATKEY_COLOR_AMBIENT, &c) == AI_SUCCESS && c.r == c.g &&
                c.g == c.b) {
                double ai = clamp01(c.r, &clamped);
                for (int j = 0; j < 3; j++)
                    mat->ambient[j] = ai * mat->diffuse[j];
            }
        }
    }
    if (aiGetMaterialColor(am, AI_MATKEY_COLOR_EMISSIVE, &c) == AI_SUCCESS) {
        mat->emission[0] = clamp01(c.r, &clamped), mat->emission[1] = clamp01(c.g, &clamped),
        mat->emission[2] = clamp01(c.b, &clamped);
    }
    /* Assimp holds colours as floats: 0.15 arrives as 0.15000000596...; six decimals are far
     * finer than any display's 1/255. */
    for (int j = 0; j < 3; j++) {
        mat->emission[j] = round(mat->emission[j] * 1e6) / 1e6;
        mat->ambient[j] = round(mat->ambient[j] * 1e6) / 1e6;
        mat->diffuse[j] = round(mat->diffuse[j] * 1e6) / 1e6;
        mat->specular[j] = round(mat->specular[j] * 1e6) / 1e6;
    }
    mat->alpha = round(mat->alpha * 1e6) / 1e6;
    mat->shininess = round(mat->shininess * 1e4) / 1e4;
    if (clamped)
        im_note(w->m,
                "material values outside NPSOFF's ranges clamped (colours to [0, 1], shininess to 128)");
    texture_of(w, am, k);
    return k;
}

typedef struct mat4 {
    double m[4][4];
} mat4;

static mat4 mat4_of(const struct aiMatrix4x4 *a) {
    mat4 r = {{{a->a1, a->a2, a->a3, a->a4},
               {a->b1, a->b2, a->b3, a->b4},
               {a->c1, a->c2, a->c3, a->c4},
               {a->d1, a->d2, a->d3, a->d4}}};
    return r;
}

static mat4 mat4_mul(const mat4 *a, const mat4 *b) {
    mat4 r;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++)
            r.m[i][j] = a->m[i][0] * b->m[0][j] + a->m[i][1] * b->m[1][j] + a->m[i][2] * b->m[2][j] +
                        a->m[i][3] * b->m[3][j];
    return r;
}

static void apply(const mat4 *t, const double p[3], double w, double out[3]) {
    for (int i = 0; i < 3; i++)
        out[i] = t->m[i][0] * p[0] + t->m[i][1] * p[1] + t->m[i][2] * p[2] + t->m[i][3] * w;
}

static double det3(const mat4 *t) {
    const double(*a)[4] = t->m;
    return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
           a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
           a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
}

static void add_mesh(walk *w, const struct aiMesh *mesh, const mat4 *t) {
    im_model *m = w->m;
    uint32_t *pool = malloc((mesh->mNumVertices ? mesh->mNumVertices : 1) * sizeof *pool);
    if (!pool) {
        m->nomem = true;
        return;
    }
    for (unsigned v = 0; v < mesh->mNumVertices && !m->nomem; v++) {
        double p[3] = {mesh->mVertices[v].x, mesh->mVertices[v].y, mesh->mVertices[v].z}, q[3], n[3];
        apply(t, p, 1, q);
        frame_point_in(&w->f, q, n);
        pool[v] = isfinite(n[0]) && isfinite(n[1]) && isfinite(n[2]) ? im_vertex(m, n) : IM_NONE;
    }
    if (mesh->mTextureCoords[0]) w->tex_coords = true;
    /* Vertex normals that are only the faces' own (flat shading) lose nothing. */
    for (unsigned fc = 0; mesh->mNormals && !w->normals && !w->stl && fc < mesh->mNumFaces; fc++) {
        const struct aiFace *face = &mesh->mFaces[fc];
        double n[3] = {0, 0, 0};
        for (unsigned i = 0; i < face->mNumIndices; i++) {
            unsigned a = face->mIndices[i], b = face->mIndices[(i + 1) % face->mNumIndices];
            if (a >= mesh->mNumVertices || b >= mesh->mNumVertices) break;
            const struct aiVector3D *p = &mesh->mVertices[a], *q = &mesh->mVertices[b];
            n[0] += ((double)p->y - q->y) * ((double)p->z + q->z);
            n[1] += ((double)p->z - q->z) * ((double)p->x + q->x);
            n[2] += ((double)p->x - q->x) * ((double)p->y + q->y);
        }
        double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (unsigned i = 0; len > 0 && i < face->mNumIndices; i++) {
            if (face->mIndices[i] >= mesh->mNumVertices) break;
            const struct aiVector3D *vn = &mesh->mNormals[face->mIndices[i]];
            double vl = sqrt((double)vn->x * vn->x + (double)vn->y * vn->y + (double)vn->z * vn->z);
            if (vl > 0 && (n[0] * vn->x + n[1] * vn->y + n[2] * vn->z) / (len * vl) < 0.9998)
                w->normals = true;
        }
    }
    if (mesh->mNumBones) w->bones = true;
    if (mesh->mNumAnimMeshes) w->morphs = true;
    bool mirror = det3(t) < 0;
    uint32_t mat = material_of(w, mesh->mMaterialIndex);
    uint32_t idx_cap = 16;
    uint32_t *idx = malloc(idx_cap * sizeof *idx);
    if (!idx) m->nomem = true;
    for (unsigned fc = 0; fc < mesh->mNumFaces && !m->nomem; fc++) {
        const struct aiFace *face = &mesh->mFaces[fc];
        uint32_t k = face->mNumIndices;
        if (k > idx_cap) {
            uint32_t *grown = realloc(idx, k * sizeof *idx);
            if (!grown) {
                m->nomem = true;
                break;
            }
            idx = grown;
            idx_cap = k;
        }
        bool bad = false;
        for (uint32_t i = 0; i < k; i++) {
            unsigned ix = face->mIndices[mirror ? k - 1 - i : i];
            if (ix >= mesh->mNumVertices) bad = true;
            idx[i] = bad ? IM_NONE : pool[ix];
        }
        if (bad) continue; /* Assimp's validation refuses these; never trust it */
        uint32_t face_mat = mat;
        if (mesh->mColors[0]) {
            float rgba[4] = {0, 0, 0, 0};
            for (uint32_t i = 0; i < k; i++) {
                const struct aiColor4D *c = &mesh->mColors[0][face->mIndices[i]];
                float cc[4] = {c->r, c->g, c->b, c->a};
                for (int j = 0; j < 4; j++)
                    rgba[j] += (cc[j] < 0 ? 0 : cc[j] > 1 ? 1 : cc[j]) / (float)k;
            }
            uint32_t cm = colour_material(m, rgba, &w->ncolour);
            if (cm != IM_NONE)
                face_mat = cm;
            else if (!m->nomem)
                w->too_many_colours = true;
        }
        if (k == 1) w->points = true;
        im_face_add(m, idx, k, face_mat);
    }
    if (mesh->mColors[0]) im_note(m, "vertex colours became one material per face (their average)");
    free(idx);
    free(pool);
}

static void walk_node(walk *w, const struct aiNode *node, const mat4 *parent, bool root) {
    mat4 t = mat4_of(&node->mTransformation);
    if (root && w->skip_root_transform) t = (mat4){{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}};
    t = mat4_mul(parent, &t);
    for (unsigned i = 0; i < node->mNumMeshes && !w->m->nomem; i++)
        if (node->mMeshes[i] < w->sc->mNumMeshes) add_mesh(w, w->sc->mMeshes[node->mMeshes[i]], &t);
    for (unsigned i = 0; i < node->mNumChildren && !w->m->nomem; i++)
        walk_node(w, node->mChildren[i], &t, false);
}

static const struct aiNode *find_node(const struct aiNode *n, const char *name, mat4 *t, const mat4 *parent) {
    mat4 here = mat4_of(&n->mTransformation);
    here = mat4_mul(parent, &here);
    if (strcmp(n->mName.data, name) == 0) {
        *t = here;
        return n;
    }
    for (unsigned i = 0; i < n->mNumChildren; i++) {
        const struct aiNode *f = find_node(n->mChildren[i], name, t, &here);
        if (f) return f;
    }
    return NULL;
}

static void add_lights(walk *w) {
    static const mat4 id = {{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}};
    bool scaled = false, other = false;
    for (unsigned i = 0; i < w->sc->mNumLights; i++) {
        const struct aiLight *al = w->sc->mLights[i];
        if (al->mType != aiLightSource_DIRECTIONAL && al->mType != aiLightSource_POINT &&
            al->mType != aiLightSource_SPOT) {
            other = true;
            continue;
        }
        mat4 t = id;
        if (!find_node(w->sc->mRootNode, al->mName.data, &t, &id)) t = id;
        uint32_t k = im_light_add(w->m, al->mName.length ? al->mName.data : "light");
        if (k == IM_NONE) return;
        im_light *l = &w->m->lights[k];
        double col[3] = {al->mColorDiffuse.r, al->mColorDiffuse.g, al->mColorDiffuse.b}, top = 0;
        for (int j = 0; j < 3; j++)
            if (isfinite(col[j]) && col[j] > top) top = col[j];
        if (top > 1) scaled = true;
        bool c = false;
        for (int j = 0; j < 3; j++) {
            l->color[j] = clamp01(top > 1 ? col[j] / top : col[j], &c);
            l->ambient[j] = clamp01(j == 0   ? al->mColorAmbient.r
                                    : j == 1 ? al->mColorAmbient.g
                                             : al->mColorAmbient.b,
                                    &c);
        }
        double p[3] = {al->mPosition.x, al->mPosition.y, al->mPosition.z},
               d[3] = {al->mDirection.x, al->mDirection.y, al->mDirection.z};
        double q[3], n[3];
        if (al->mType == aiLightSource_DIRECTIONAL) {
            apply(&t, d, 0, q);
            frame_dir_in(&w->f, q, n);
            double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            if (!(len > 0)) n[0] = n[1] = 0, n[2] = -1, len = 1;
            for (int j = 0; j < 3; j++)
                l->position[j] = -n[j] / len; /* w = 0: the direction it shines from */
            l->position[3] = 0;
        } else {
            apply(&t, p, 1, q);
            frame_point_in(&w->f, q, n);
            memcpy(l->position, n, sizeof n);
            l->position[3] = 1;
            if (al->mType == aiLightSource_SPOT) {
                apply(&t, d, 0, q);
                frame_dir_in(&w->f, q, n);
                if (n[0] != 0 || n[1] != 0 || n[2] != 0) memcpy(l->spot_direction, n, sizeof n);
                double cut = al->mAngleOuterCone / 2;
                l->spot_cutoff = cut > 0 && cut <= PI / 2 ? cut : PI / 2;
            }
        }
        for (int j = 0; j < 4; j++)
            if (!isfinite(l->position[j])) l->position[j] = 0;
    }
    if (scaled) im_note(w->m, "light intensities above 1 scaled into NPSOFF's [0, 1] colours");
    if (other)
        im_note(w->m, "area and ambient lights not carried: NPSOFF has directional, point and spot lights");
}

/* KHR_physics_rigid_bodies: the one root node with a motion gives the object's physics and
 * pose (docs/interop.md); the node's transform is then the pose, not baked into the vertices. */
static void read_physics(walk *w, char *root_name, size_t root_size) {
    root_name[0] = '\0';
    json_t *nodes = json_object_get(w->gltf, "nodes");
    size_t i, found = SIZE_MAX, count = 0;
    json_t *node;
    json_array_foreach(nodes, i, node) {
        json_t *motion = json_object_get(
            json_object_get(json_object_get(node, "extensions"), "KHR_physics_rigid_bodies"), "motion");
        if (json_is_object(motion)) {
            count++;
            if (found == SIZE_MAX) found = i;
        }
    }
    if (count == 0) return;
    json_t *scenes = json_object_get(w->gltf, "scenes");
    json_t *sidx = json_object_get(w->gltf, "scene");
    json_t *scene = json_array_get(scenes, json_is_integer(sidx) ? (size_t)json_integer_value(sidx) : 0);
    json_t *roots = json_object_get(scene, "nodes");
    json_t *r0 = json_array_get(roots, 0);
    if (count > 1 || json_array_size(roots) != 1 || !json_is_integer(r0) ||
        (size_t)json_integer_value(r0) != found) {
        im_note(w->m, "rigid-body physics not carried: offc imports one body, the scene's only root node");
        return;
    }
    node = json_array_get(nodes, found);
    json_t *body = json_object_get(json_object_get(node, "extensions"), "KHR_physics_rigid_bodies");
    json_t *motion = json_object_get(body, "motion");
    im_physics *p = &w->m->physics;
    const frame *f = &w->f;
    double v[4], t[3];
    p->present = true;
    json_t *mass = json_object_get(motion, "mass");
    if (json_is_number(mass) && json_number_value(mass) > 0 && isfinite(json_number_value(mass))) {
        p->has_mass = true;
        p->mass = json_number_value(mass);
    }
    if (json_vec(motion, "centerOfMass", v, 3)) {
        frame_point_in(f, v, p->center);
        p->has_center = true;
    }
    double d[3], q[4] = {0, 0, 0, 1};
    if (p->has_mass && json_vec(motion, "inertiaDiagonal", d, 3) && d[0] > 0 && d[1] > 0 && d[2] > 0) {
        (void)json_vec(motion, "inertiaOrientation", q, 4);
        double r[3][3], diag[3][3] = {{d[0], 0, 0}, {0, d[1], 0}, {0, 0, d[2]}}, ig[3][3], in[3][3];
        frame_quat_to_matrix(q, r);
        frame_conjugate(FRAME_C3(r), FRAME_C3(diag), ig);
        frame_conjugate(f->m, FRAME_C3(ig), in);
        double s = f->factor * f->factor;
        double six[6] = {in[0][0] * s, in[1][1] * s, in[2][2] * s, in[0][1] * s, in[0][2] * s, in[1][2] * s};
        memcpy(p->inertia, six, sizeof six);
        p->has_inertia = true;
    }
    if (json_vec(motion, "linearVelocity", v, 3)) frame_point_in(f, v, p->linear);
    if (json_vec(motion, "angularVelocity", v, 3)) frame_dir_in(f, v, p->angular);
    if (json_vec(node, "translation", t, 3)) frame_point_in(f, t, p->location);
    if (json_vec(node, "rotation", q, 4)) {
        double rg[3][3], rn[3][3];
        frame_quat_to_matrix(q, rg);
        frame_conjugate(f->m, FRAME_C3(rg), rn);
        frame_matrix_to_euler(FRAME_C3(rn), p->orientation);
    }
    json_t *mats =
        json_object_get(json_object_get(json_object_get(w->gltf, "extensions"), "KHR_physics_rigid_bodies"),
                        "physicsMaterials");
    /* The collider is on the body's node or a child's. */
    json_t *collider = json_object_get(body, "collider");
    json_t *children = json_object_get(node, "children");
    for (size_t c = 0; !collider && c < json_array_size(children); c++) {
        json_t *ci = json_array_get(children, c);
        if (!json_is_integer(ci)) continue;
        json_t *child = json_array_get(nodes, (size_t)json_integer_value(ci));
        collider = json_object_get(
            json_object_get(json_object_get(child, "extensions"), "KHR_physics_rigid_bodies"), "collider");
    }
    json_t *pm = json_object_get(collider, "physicsMaterial");
    json_t *restitution =
        json_is_integer(pm)
            ? json_object_get(json_array_get(mats, (size_t)json_integer_value(pm)), "restitution")
            : NULL;
    if (json_is_number(restitution)) {
        bool c = false;
        p->elasticity = clamp01(json_number_value(restitution), &c);
        p->has_elasticity = true;
    }
    if (json_object_get(node, "scale") || json_object_get(node, "matrix"))
        im_note(
            w->m,
            "the rigid body's node scale or matrix not carried: its pose is its translation and rotation");
    json_t *name = json_object_get(node, "name");
    if (json_is_string(name)) snprintf(root_name, root_size, "%s", json_string_value(name));
    w->skip_root_transform = true;
}

static void dirname_abs(const char *path, char *buf, size_t size) {
    char tmp[PATH_MAX];
    snprintf(tmp, sizeof tmp, "%s", path);
    char *slash = strrchr(tmp, '/');
    if (slash == tmp)
        tmp[1] = '\0';
    else if (slash)
        *slash = '\0';
    else
        snprintf(tmp, sizeof tmp, ".");
    char real[PATH_MAX];
    if (realpath(tmp, real))
        snprintf(buf, size, "%s", real);
    else
        snprintf(buf, size, "%s", tmp);
}

/* "Wavefront Object Importer" -> "Wavefront Object". */
static void format_name(const char *ext, char *buf, size_t size) {
    const struct aiImporterDesc *d = ext[0] ? aiGetImporterDesc(ext) : NULL;
    if (!d || !d->mName) {
        snprintf(buf, size, "%s%s", ext[0] ? "." : "", ext[0] ? ext : "a file without an extension");
        return;
    }
    snprintf(buf, size, "%s", d->mName);
    static const char *const tails[] = {" Importer", " Reader", " importer", " reader", " Loader"};
    for (size_t i = 0; i < sizeof tails / sizeof tails[0]; i++) {
        size_t n = strlen(buf), t = strlen(tails[i]);
        if (n > t && strcmp(buf + n - t, tails[i]) == 0) buf[n - t] = '\0';
    }
}

npsoff_status npsoff_import_file(const char *path, const char *output, const npsoff_interop_options *options,
                                 npsoff_interop_result *r) {
    memset(r, 0, sizeof *r);
    unsigned char *data = NULL;
    size_t size = 0;
    /* The head tells the format; only Geomview OFF and glTF are read whole here (Assimp reads
     * the rest itself, and a second copy of a large OBJ would only add to the peak). */
    enum { HEAD = 1 << 16 };
    if (!read_all(path, HEAD, &data, &size, r->error, sizeof r->error)) return NPSOFF_ERR_IO;
    const char *ext = frame_extension(path);
    if (size == HEAD && (geomview_is(data, size) || gltf_is_glb(data, size) || strcasecmp(ext, "gltf") == 0 ||
                         strcasecmp(ext, "off") == 0)) {
        free(data);
        data = NULL;
        if (!read_all(path, SIZE_MAX, &data, &size, r->error, sizeof r->error)) return NPSOFF_ERR_IO;
    }
    if (geomview_is(data, size)) {
        npsoff_status st = npsoff_import_geomview(path, data, size, options, r);
        free(data);
        return st;
    }
    char unloaded[512];
    if (!assimp_load(unloaded, sizeof unloaded)) {
        free(data);
        return fail(r, NPSOFF_ERR_IO, "cannot import '%s': %s", path, unloaded);
    }
    format_name(ext, r->format, sizeof r->format);
    const frame_convention *conv = frame_convention_of(ext);
    walk w;
    memset(&w, 0, sizeof w);
    if (!frame_make(&w.f, options, conv->up, conv->forward, conv->unit, r->error, sizeof r->error)) {
        free(data);
        return NPSOFF_ERR_ARGUMENT;
    }
    bool glb = gltf_is_glb(data, size);
    if (glb || strcasecmp(ext, "gltf") == 0) {
        char why[512];
        w.gltf = gltf_read_json(data, size, glb, why, sizeof why);
        if (!w.gltf) {
            free(data);
            return fail(r, NPSOFF_ERR_INVALID, "cannot import '%s' (%s): %s", path, glb ? "GLB" : "glTF",
                        why);
        }
        if (glb) snprintf(r->format, sizeof r->format, "glTF 2.0 binary (GLB)");
    }
    free(data);
    if (size == 0) {
        json_decref(w.gltf);
        return fail(r, NPSOFF_ERR_INVALID, "cannot import '%s' (%s): the file is empty", path, r->format);
    }
    const struct aiScene *sc = aiImportFile(path, aiProcess_ValidateDataStructure);
    if (!sc || (sc->mFlags & AI_SCENE_FLAGS_INCOMPLETE) || !sc->mRootNode) {
        const char *msg = aiGetErrorString();
        char said[600];
        snprintf(said, sizeof said, "%s",
                 msg && msg[0] ? msg
                 : sc          ? "the scene is incomplete"
                               : "it cannot read the file");
        json_decref(w.gltf);
        if (sc) aiReleaseImport(sc);
        char dotted[64];
        snprintf(dotted, sizeof dotted, ".%s", ext);
        /* What Assimp's words leave unclear: a format it has no reader for, and a reader that
         * gave up without a word (Assimp 5.2's X3D reader on malformed XML) and left a scene
         * with no meshes for the validation to refuse. */
        if (ext[0] && !aiIsExtensionSupported(dotted))
            return fail(r, NPSOFF_ERR_INVALID,
                        "cannot import '%s' (%s): this Assimp build has no reader for .%s files (offc import "
                        "--list names the formats it reads); Assimp says: %s",
                        path, r->format, ext, said);
        if (strstr(said, "mNumMeshes is 0"))
            return fail(
                r, NPSOFF_ERR_INVALID,
                "cannot import '%s' (%s): Assimp found no geometry in it: the scene is empty, or the file "
                "is malformed or truncated in a way its reader does not report; Assimp says: %s",
                path, r->format, said);
        return fail(r, NPSOFF_ERR_INVALID, "cannot import '%s' (%s): Assimp says: %s", path, r->format, said);
    }
    im_model m;
    im_init(&m);
    w.m = &m;
    w.sc = sc;
    w.materials = malloc((sc->mNumMaterials ? sc->mNumMaterials : 1) * sizeof *w.materials);
    char src_dir[PATH_MAX], out_dir[PATH_MAX];
    dirname_abs(path, src_dir, sizeof src_dir);
    if (output && strcmp(output, "-") != 0)
        dirname_abs(output, out_dir, sizeof out_dir);
    else
        dirname_abs("./x", out_dir, sizeof out_dir);
    w.src_dir = src_dir;
    w.stl = strcasecmp(ext, "stl") == 0;
    w.x3d = strcasecmp(ext, "x3d") == 0 || strcasecmp(ext, "x3db") == 0;
    /* An FBX file says its unit: UnitScaleFactor, centimetres per unit (100 for a file in
     * metres); without --units it is taken, else FBX's default, centimetres. */
    double fbx_unit = 0;
    if (strcasecmp(ext, "fbx") == 0 && !(options && options->units) && sc->mMetaData) {
        const struct aiMetadata *md = sc->mMetaData;
        for (unsigned i = 0; i < md->mNumProperties; i++) {
            if (strcmp(md->mKeys[i].data, "UnitScaleFactor") != 0 || !md->mValues[i].mData) continue;
            if (md->mValues[i].mType == AI_FLOAT) fbx_unit = *(const float *)md->mValues[i].mData;
            if (md->mValues[i].mType == AI_DOUBLE) fbx_unit = *(const double *)md->mValues[i].mData;
        }
        if (isfinite(fbx_unit) && fbx_unit > 0)
            w.f.factor *= fbx_unit;
        else if (fbx_unit != 0)
            im_note(&m, "the FBX file's UnitScaleFactor %g is not a unit: centimetres assumed", fbx_unit);
    }
    w.out_dir = out_dir;
    if (!w.materials) m.nomem = true;
    for (unsigned i = 0; i < sc->mNumMaterials && w.materials; i++)
        w.materials[i] = IM_NONE;
    char root_name[256] = "";
    if (w.gltf) read_physics(&w, root_name, sizeof root_name);
    static const mat4 id = {{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}};
    if (!m.nomem) walk_node(&w, sc->mRootNode, &id, true);
    add_lights(&w);
    if (w.too_many_colours)
        im_note(&m, "more than %d colours: the faces past them keep their mesh's material",
                MAX_COLOUR_MATERIALS);
    if (w.tex_coords) im_note(&m, "texture coordinates not carried: NPSOFF stores none");
    if (w.normals)
        im_note(&m, "smooth vertex normals not carried: NPSOFF computes each face's normal from its winding");
    if (w.bones)
        im_note(&m, "skins (bones and weights) not carried: the meshes are taken in their bind pose");
    if (w.morphs) im_note(&m, "morph targets not carried");
    if (sc->mNumCameras)
        im_note(&m, "%u camera%s not carried: NPSOFF's viewpoint is computed", sc->mNumCameras,
                sc->mNumCameras == 1 ? "" : "s");
    if (sc->mNumAnimations)
        im_note(&m, "%u animation%s not carried", sc->mNumAnimations, sc->mNumAnimations == 1 ? "" : "s");
    if (sc->mNumTextures && m.ntextures == 0)
        im_note(&m, "embedded texture images not carried: NPSOFF textures are image files");
    char object[256], buf[256];
    base_name(path, buf, sizeof buf);
    const char *want = options && options->name ? options->name : root_name[0] ? root_name : buf;
    im_sanitize_name(want, "object", object, sizeof object);
    /* Assimp's scene and the JSON are done with: free them before the text is written and
     * compiled, so they never add to its peak. */
    free(w.materials);
    json_decref(w.gltf);
    aiReleaseImport(sc);
    npsoff_status st = finish(&m, object, path, r);
    im_release(&m);
    return st;
}

static int cmp_str(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

npsoff_status npsoff_import_formats(char **text, size_t *size) {
    *text = NULL;
    *size = 0;
    if (!assimp_load(NULL, 0)) return NPSOFF_ERR_IO;
    size_t n = aiGetImportFormatCount();
    char **lines = calloc(n + 1, sizeof *lines);
    if (!lines) return NPSOFF_ERR_NOMEM;
    size_t count = 0, total = 0;
    bool nomem = false;
    for (size_t i = 0; i < n && !nomem; i++) {
        const struct aiImporterDesc *d = aiGetImportFormatDescription(i);
        if (!d || !d->mFileExtensions) continue;
        char exts[256];
        snprintf(exts, sizeof exts, "%s", d->mFileExtensions);
        for (char *save = NULL, *e = strtok_r(exts, " ", &save); e; e = strtok_r(NULL, " ", &save)) {
            char line[400], name[200];
            snprintf(name, sizeof name, "%s", d->mName ? d->mName : "");
            static const char *const tails[] = {" Importer", " Reader", " importer", " reader", " Loader"};
            for (size_t t = 0; t < sizeof tails / sizeof tails[0]; t++) {
                size_t nn = strlen(name), tt = strlen(tails[t]);
                if (nn > tt && strcmp(name + nn - tt, tails[t]) == 0) name[nn - tt] = '\0';
            }
            bool off = strcmp(e, "off") == 0;
            snprintf(line, sizeof line, "%-8s %s\n", e,
                     off ? "Geomview OFF (offc's own reader, not Assimp's)" : name);
            char **grown = realloc(lines, (count + 2) * sizeof *lines);
            if (!grown) {
                nomem = true;
                break;
            }
            lines = grown;
            if (!(lines[count] = strdup(line))) {
                nomem = true;
                break;
            }
            total += strlen(line);
            count++;
        }
    }
    qsort(lines, count, sizeof *lines, cmp_str);
    char *out = nomem ? NULL : malloc(total + 1);
    size_t at = 0;
    for (size_t i = 0; i < count; i++) {
        if (out) {
            size_t l = strlen(lines[i]);
            memcpy(out + at, lines[i], l);
            at += l;
        }
        free(lines[i]);
    }
    free(lines);
    if (!out) return NPSOFF_ERR_NOMEM;
    out[at] = '\0';
    *text = out;
    *size = at;
    return NPSOFF_OK;
}
