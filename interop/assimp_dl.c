/* assimp_dl.c - Assimp loaded when first needed (assimp_dl.h).  NPSOFF_ASSIMP_SONAME is the
 * shared library's name as the build found it (the Makefile reads it from libassimp.so). */
#include "assimp_dl.h"

#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <string.h>

#ifndef NPSOFF_ASSIMP_SONAME
#define NPSOFF_ASSIMP_SONAME "libassimp.so"
#endif

assimp_api assimp_fn;

static pthread_once_t once = PTHREAD_ONCE_INIT;
static bool loaded;
static char why[512];

static void load(void) {
    void *h = dlopen(NPSOFF_ASSIMP_SONAME, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        const char *e = dlerror();
        snprintf(why, sizeof why, "Assimp (%s) could not be loaded: %s", NPSOFF_ASSIMP_SONAME, e ? e : "?");
        return;
    }
    static const struct {
        const char *name;
        size_t offset;
    } fns[] = {
        {"aiImportFile", offsetof(assimp_api, ImportFile)},
        {"aiReleaseImport", offsetof(assimp_api, ReleaseImport)},
        {"aiGetErrorString", offsetof(assimp_api, GetErrorString)},
        {"aiIsExtensionSupported", offsetof(assimp_api, IsExtensionSupported)},
        {"aiGetImporterDesc", offsetof(assimp_api, GetImporterDesc)},
        {"aiGetImportFormatCount", offsetof(assimp_api, GetImportFormatCount)},
        {"aiGetImportFormatDescription", offsetof(assimp_api, GetImportFormatDescription)},
        {"aiGetMaterialColor", offsetof(assimp_api, GetMaterialColor)},
        {"aiGetMaterialFloatArray", offsetof(assimp_api, GetMaterialFloatArray)},
        {"aiGetMaterialString", offsetof(assimp_api, GetMaterialString)},
        {"aiGetMaterialTexture", offsetof(assimp_api, GetMaterialTexture)},
        {"aiExportSceneToBlob", offsetof(assimp_api, ExportSceneToBlob)},
        {"aiReleaseExportBlob", offsetof(assimp_api, ReleaseExportBlob)},
    };
    assimp_api api;
    for (size_t i = 0; i < sizeof fns / sizeof fns[0]; i++) {
        void *p = dlsym(h, fns[i].name);
        if (!p) {
            snprintf(why, sizeof why, "Assimp (%s) has no %s", NPSOFF_ASSIMP_SONAME, fns[i].name);
            dlclose(h);
            return;
        }
        /* POSIX: a function's address from dlsym is stored as the pointer it is. */
        memcpy((char *)&api + fns[i].offset, &p, sizeof p);
    }
    assimp_fn = api;
    loaded = true; /* the handle is kept: the functions are used until the program ends */
}

bool assimp_load(char *msg, size_t cap) {
    pthread_once(&once, load);
    if (!loaded && msg && cap) snprintf(msg, cap, "%s", why);
    return loaded;
}
