/* export.c - `offc export` (interop.h, docs/interop.md): glTF and GLB by gltf.c; OBJ+MTL, STL
 * and PLY through Assimp's exporters, from an aiScene made here out of the IR (Assimp copies
 * a scene its caller made before exporting it, so a plain C one serves). */
#ifndef _POSIX_C_SOURCE /* the Makefile defines it; a bare compiler command may not */
#define _POSIX_C_SOURCE 200809L
#endif

#include <assimp/cexport.h>
#include <assimp/cimport.h>
#include <assimp/material.h>
#include <assimp/scene.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "assimp_dl.h"
#include "export_internal.h"
#include "model.h"

void export_note(npsoff_interop_result *r, const char *fmt, ...) {
    char buf[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    char **grown = realloc(r->notes, (r->nnotes + 1) * sizeof *grown);
    if (!grown) return;
    r->notes = grown;
    if ((r->notes[r->nnotes] = strdup(buf))) r->nnotes++;
}

/* ---- an aiScene of plain C memory ---- */

static void mat_prop(struct aiMaterial *m, const char *key, const void *data, unsigned len,
                     enum aiPropertyTypeInfo type) {
    struct aiMaterialProperty *p = calloc(1, sizeof *p);
    struct aiMaterialProperty **grown = realloc(m->mProperties, (m->mNumProperties + 1) * sizeof *grown);
    char *d = malloc(len);
    if (!p || !grown || !d) {
        free(p);
        free(d);
        if (grown) m->mProperties = grown;
        return;
    }
    m->mProperties = grown;
    size_t kl = strlen(key);
    memcpy(p->mKey.data, key, kl + 1);
    p->mKey.length = (ai_uint32)kl;
    memcpy(d, data, len);
    p->mData = d;
    p->mDataLength = len;
    p->mType = type;
    m->mProperties[m->mNumProperties++] = p;
    m->mNumAllocated = m->mNumProperties;
}

static void mat_colour(struct aiMaterial *m, const char *key, const double c[3]) {
    float v[3] = {(float)c[0], (float)c[1], (float)c[2]};
    mat_prop(m, key, v, sizeof v, aiPTI_Float);
}

static void mat_float(struct aiMaterial *m, const char *key, double f) {
    float v = (float)f;
    mat_prop(m, key, &v, sizeof v, aiPTI_Float);
}

static void mat_name(struct aiMaterial *m, const char *name) {
    /* An aiString property: its 32-bit length, the bytes and a NUL. */
    size_t n = strlen(name);
    if (n > 1000) n = 1000;
    unsigned char buf[1024 + 4];
    uint32_t len = (uint32_t)n;
    memcpy(buf, &len, 4);
    memcpy(buf + 4, name, n);
    buf[4 + n] = '\0';
    mat_prop(m, "?mat.name", buf, (unsigned)(n + 5), aiPTI_String);
}

static void free_scene(struct aiScene *s) {
    if (!s) return;
    for (unsigned i = 0; i < s->mNumMeshes; i++) {
        struct aiMesh *m = s->mMeshes[i];
        if (!m) continue;
        for (unsigned f = 0; f < m->mNumFaces; f++)
            free(m->mFaces[f].mIndices);
        free(m->mFaces);
        free(m->mVertices);
        free(m->mNormals);
        free(m);
    }
    free(s->mMeshes);
    for (unsigned i = 0; i < s->mNumMaterials; i++) {
        struct aiMaterial *m = s->mMaterials[i];
        for (unsigned p = 0; p < m->mNumProperties; p++) {
            free(m->mProperties[p]->mData);
            free(m->mProperties[p]);
        }
        free(m->mProperties);
        free(m);
    }
    free(s->mMaterials);
    if (s->mRootNode) {
        free(s->mRootNode->mMeshes);
        free(s->mRootNode);
    }
    free(s);
}

/* One mesh of the polygons (and, for OBJ, the lines) of material mi, on the vertices they use.
 * triangulate: fans (STL holds only triangles). */
static struct aiMesh *mesh_of(const npsoff_ir *ir, const frame *f, uint32_t mi, bool all, bool triangulate,
                              bool with_lines, bool flat, uint32_t *local, unsigned material_index) {
    size_t nfaces = 0;
    for (size_t p = 0; p < ir->npolygons; p++) {
        const npsoff_polygon *poly = &ir->polygons[p];
        if ((!all && poly->material != mi) || poly->count < 3) continue;
        nfaces += triangulate ? poly->count - 2 : 1;
    }
    for (size_t l = 0; with_lines && l < ir->nlines; l++)
        if ((all || ir->lines[l].material == mi) && ir->lines[l].count >= 2) nfaces += ir->lines[l].count - 1;
    if (nfaces == 0 || nfaces > UINT32_MAX) return NULL;
    unsigned fi = 0;
    struct aiMesh *m = calloc(1, sizeof *m);
    if (!m) return NULL;
    /* flat: every polygon on vertices of its own, with its normal (OBJ's exporter would
     * otherwise smooth the normals of a faceted object); else the IR's shared vertices. */
    size_t nvert = ir->nvertices;
    if (flat) {
        nvert = 0;
        for (size_t p = 0; p < ir->npolygons; p++)
            if ((all || ir->polygons[p].material == mi) && ir->polygons[p].count >= 3)
                nvert += ir->polygons[p].count;
        nvert += ir->ncorners; /* room for the lines' */
    }
    if (nvert > UINT32_MAX) return NULL;
    m->mFaces = calloc(nfaces, sizeof *m->mFaces);
    m->mVertices = malloc((nvert ? nvert : 1) * sizeof *m->mVertices);
    if (flat) m->mNormals = calloc(nvert ? nvert : 1, sizeof *m->mNormals);
    if (!m->mFaces || !m->mVertices || (flat && !m->mNormals)) goto nomem;
    for (size_t v = 0; v < ir->nvertices; v++)
        local[v] = UINT32_MAX;
    unsigned nv = 0;
#define LOCAL(vi)                                                                                            \
    (local[vi] == UINT32_MAX                                                                                 \
         ? (local[vi] = nv, frame_point_out(f, ir->vertices[vi], pt),                                        \
            m->mVertices[nv] = (struct aiVector3D){(ai_real)pt[0], (ai_real)pt[1], (ai_real)pt[2]}, nv++)    \
         : local[vi])
    double pt[3];
    for (size_t p = 0; p < ir->npolygons; p++) {
        const npsoff_polygon *poly = &ir->polygons[p];
        if ((!all && poly->material != mi) || poly->count < 3) continue;
        const uint32_t *c = ir->corners + poly->first;
        if (flat) {
            double n[3];
            frame_dir_out(f, poly->normal, n);
            for (uint32_t i = 0; i < poly->count; i++) /* fresh vertices for this polygon */
                local[c[i]] = UINT32_MAX;
            unsigned first = nv;
            for (uint32_t i = 0; i < poly->count; i++) {
                (void)LOCAL(c[i]);
            }
            for (unsigned v = first; v < nv; v++)
                m->mNormals[v] = (struct aiVector3D){(ai_real)n[0], (ai_real)n[1], (ai_real)n[2]};
        }
        if (triangulate) {
            for (uint32_t i = 1; i + 1 < poly->count; i++) {
                unsigned *idx = malloc(3 * sizeof *idx);
                if (!idx) goto nomem;
                idx[0] = LOCAL(c[0]);
                idx[1] = LOCAL(c[i]);
                idx[2] = LOCAL(c[i + 1]);
                m->mFaces[fi++] = (struct aiFace){3, idx};
            }
            m->mPrimitiveTypes |= aiPrimitiveType_TRIANGLE;
        } else {
            unsigned *idx = malloc(poly->count * sizeof *idx);
            if (!idx) goto nomem;
            for (uint32_t i = 0; i < poly->count; i++)
                idx[i] = LOCAL(c[i]);
            m->mFaces[fi++] = (struct aiFace){poly->count, idx};
            m->mPrimitiveTypes |= poly->count == 3 ? aiPrimitiveType_TRIANGLE : aiPrimitiveType_POLYGON;
        }
    }
    for (size_t l = 0; with_lines && l < ir->nlines; l++) {
        const npsoff_line *line = &ir->lines[l];
        if ((!all && line->material != mi) || line->count < 2) continue;
        for (uint32_t i = 0; i + 1 < line->count; i++) {
            unsigned *idx = malloc(2 * sizeof *idx);
            if (!idx) goto nomem;
            idx[0] = LOCAL(ir->corners[line->first + i]);
            idx[1] = LOCAL(ir->corners[line->first + i + 1]);
            m->mFaces[fi++] = (struct aiFace){2, idx};
        }
        m->mPrimitiveTypes |= aiPrimitiveType_LINE;
    }
#undef LOCAL
    m->mNumFaces = fi;
    m->mNumVertices = nv;
    m->mMaterialIndex = material_index;
    return m;
nomem:
    for (unsigned i = 0; i < fi; i++)
        free(m->mFaces[i].mIndices);
    free(m->mFaces);
    free(m->mVertices);
    free(m->mNormals);
    free(m);
    return NULL;
}

static struct aiMaterial *material_of(const npsoff_material *src) {
    struct aiMaterial *m = calloc(1, sizeof *m);
    if (!m) return NULL;
    mat_name(m, src->name);
    mat_colour(m, "$clr.diffuse", src->diffuse);
    mat_colour(m, "$clr.ambient", src->ambient);
    mat_colour(m, "$clr.specular", src->specular);
    mat_colour(m, "$clr.emissive", src->emission);
    mat_float(m, "$mat.shininess", src->shininess);
    mat_float(m, "$mat.opacity", src->alpha);
    return m;
}

static npsoff_status export_assimp(const npsoff_ir *ir, const npsoff_export_options *o, const frame *f,
                                   const char *name, npsoff_interop_result *r) {
    bool obj = o->format == NPSOFF_EXPORT_OBJ, stl = o->format == NPSOFF_EXPORT_STL;
    const char *id = obj ? "obj" : stl ? (o->ascii ? "stl" : "stlb") : (o->ascii ? "ply" : "plyb");
    snprintf(r->format, sizeof r->format, "%s", obj ? "Wavefront OBJ" : stl ? "STL" : "PLY");
    struct aiScene *s = calloc(1, sizeof *s);
    uint32_t *local = malloc((ir->nvertices ? ir->nvertices : 1) * sizeof *local);
    npsoff_status st = NPSOFF_ERR_NOMEM;
    if (!s || !local) goto done;
    size_t groups = obj ? ir->nmaterials + 1 : 1;
    s->mMeshes = calloc(groups, sizeof *s->mMeshes);
    s->mMaterials = calloc(groups, sizeof *s->mMaterials);
    s->mRootNode = calloc(1, sizeof *s->mRootNode);
    if (!s->mMeshes || !s->mMaterials || !s->mRootNode) goto done;
    s->mRootNode->mTransformation = (struct aiMatrix4x4){1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    size_t nl = strlen(name) < 1000 ? strlen(name) : 1000;
    memcpy(s->mRootNode->mName.data, name, nl);
    s->mRootNode->mName.data[nl] = '\0';
    s->mRootNode->mName.length = (ai_uint32)nl;
    for (size_t g = 0; g < groups; g++) {
        uint32_t mi = obj && g < ir->nmaterials ? (uint32_t)g : NPSOFF_NONE;
        struct aiMesh *mesh = mesh_of(ir, f, mi, !obj, stl, obj, obj, local, s->mNumMaterials);
        if (!mesh) continue;
        npsoff_material def = {"default", {0, 0, 0}, {0.2, 0.2, 0.2}, {0.8, 0.8, 0.8}, {0, 0, 0}, 0, 1};
        struct aiMaterial *mat = material_of(mi == NPSOFF_NONE ? &def : &ir->materials[mi]);
        if (!mat) {
            s->mMeshes[s->mNumMeshes++] = mesh; /* freed with the scene */
            goto done;
        }
        s->mMaterials[s->mNumMaterials++] = mat;
        s->mMeshes[s->mNumMeshes++] = mesh;
    }
    if (s->mNumMeshes == 0) {
        st = NPSOFF_ERR_INVALID;
        snprintf(r->error, sizeof r->error, "the object has no %s to write as %s",
                 stl ? "polygons" : "polygons or lines", r->format);
        goto done;
    }
    s->mRootNode->mMeshes = calloc(s->mNumMeshes, sizeof *s->mRootNode->mMeshes);
    if (!s->mRootNode->mMeshes) goto done;
    for (unsigned i = 0; i < s->mNumMeshes; i++)
        s->mRootNode->mMeshes[i] = i;
    s->mRootNode->mNumMeshes = s->mNumMeshes;
    const struct aiExportDataBlob *blob = aiExportSceneToBlob(s, id, 0);
    if (!blob) {
        st = NPSOFF_ERR_INVALID;
        snprintf(r->error, sizeof r->error, "Assimp's %s exporter failed: %s", r->format, aiGetErrorString());
        goto done;
    }
    st = NPSOFF_OK;
    if (obj) {
        /* The blob names its MTL "$blobfile.mtl": the name the MTL will really have. */
        char mtl[1100];
        snprintf(mtl, sizeof mtl, "mtllib %s\n", o->mtl_name ? o->mtl_name : "object.mtl");
        const char *text = blob->data, *at = strstr(text, "mtllib ");
        size_t before = at ? (size_t)(at - text) : 0, skip = 0;
        if (at) {
            const char *eol = memchr(at, '\n', blob->size - before);
            skip = eol ? (size_t)(eol - at) + 1 : blob->size - before;
        }
        size_t n = blob->size - skip + (at ? strlen(mtl) : 0);
        char *out = malloc(n + 1);
        if (out) {
            memcpy(out, text, before);
            size_t k = before;
            if (at) {
                memcpy(out + k, mtl, strlen(mtl));
                k += strlen(mtl);
            }
            memcpy(out + k, text + before + skip, blob->size - before - skip);
            out[n] = '\0';
            r->data = out;
            r->size = n;
        }
        for (const struct aiExportDataBlob *b = blob->next; b && out; b = b->next)
            if (strcmp(b->name.data, "mtl") == 0 && (r->extra = malloc(b->size + 1))) {
                memcpy(r->extra, b->data, b->size);
                ((char *)r->extra)[b->size] = '\0';
                r->extra_size = b->size;
            }
        if (!out || !r->extra) st = NPSOFF_ERR_NOMEM;
    } else {
        r->data = malloc(blob->size ? blob->size : 1);
        if (r->data) {
            memcpy(r->data, blob->data, blob->size);
            r->size = blob->size;
        } else {
            st = NPSOFF_ERR_NOMEM;
        }
    }
    aiReleaseExportBlob(blob);
    if (!obj && ir->nlines)
        export_note(r, "%zu line%s left out: %s holds no lines", ir->nlines, ir->nlines == 1 ? "" : "s",
                    r->format);
    if (!obj && ir->nmaterials) export_note(r, "materials left out: %s holds none", r->format);
done:
    if (st == NPSOFF_ERR_NOMEM) snprintf(r->error, sizeof r->error, "out of memory");
    free(local);
    free_scene(s);
    return st;
}

npsoff_status npsoff_export(const npsoff_ir *ir, const npsoff_export_options *o, npsoff_interop_result *r) {
    memset(r, 0, sizeof *r);
    static const char *const exts[] = {"glb", "gltf", "obj", "stl", "ply"};
    if ((unsigned)o->format > NPSOFF_EXPORT_PLY) {
        snprintf(r->error, sizeof r->error, "unknown export format");
        return NPSOFF_ERR_ARGUMENT;
    }
    const frame_convention *conv = frame_convention_of(exts[o->format]);
    frame f;
    if (!frame_make(&f, &o->frame, conv->up, conv->forward, conv->unit, r->error, sizeof r->error))
        return NPSOFF_ERR_ARGUMENT;
    char name[256];
    im_sanitize_name(o->frame.name ? o->frame.name : "object", "object", name, sizeof name);
    if (ir->ntextures)
        export_note(r, "textures not exported: NPSOFF stores no texture coordinates to lay them with");
    if (ir->nlights) export_note(r, "lights not exported");
    if (ir->nforces || ir->ncontrols || ir->nglobal_forces)
        export_note(r, "forces, controls and mappings not exported: no viewer format holds them");
    if (o->format == NPSOFF_EXPORT_GLB || o->format == NPSOFF_EXPORT_GLTF) {
        snprintf(r->format, sizeof r->format, "%s",
                 o->format == NPSOFF_EXPORT_GLB ? "glTF 2.0 binary (GLB)" : "glTF 2.0");
        npsoff_status st = export_gltf(ir, o, &f, name, o->format == NPSOFF_EXPORT_GLB, r);
        return st;
    }
    if (!assimp_load(r->error, sizeof r->error)) return NPSOFF_ERR_IO;
    return export_assimp(ir, o, &f, name, r);
}
