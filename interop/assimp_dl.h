/* assimp_dl.h - Assimp, loaded the first time an import or an export needs it (dlopen), not
 * when offc starts: Assimp is a C++ library with a dozen libraries of its own behind it, and
 * the dynamic loader's work on them was most of the start-up of every offc command (offc
 * mover's address printed 0.09 s after its start, against a few ms of its own work; docs/
 * interop.md, "Assimp"). Include it after Assimp's headers: each Assimp function this library
 * calls is then a pointer of the same type, set by assimp_load. */
#ifndef NPSOFF_INTEROP_ASSIMP_DL_H
#define NPSOFF_INTEROP_ASSIMP_DL_H

#include <assimp/cexport.h>
#include <assimp/cimport.h>
#include <assimp/importerdesc.h>
#include <assimp/material.h>
#include <stdbool.h>
#include <stddef.h>

typedef struct {
    __typeof__(aiImportFile) *ImportFile;
    __typeof__(aiReleaseImport) *ReleaseImport;
    __typeof__(aiGetErrorString) *GetErrorString;
    __typeof__(aiIsExtensionSupported) *IsExtensionSupported;
    __typeof__(aiGetImporterDesc) *GetImporterDesc;
    __typeof__(aiGetImportFormatCount) *GetImportFormatCount;
    __typeof__(aiGetImportFormatDescription) *GetImportFormatDescription;
    __typeof__(aiGetMaterialColor) *GetMaterialColor;
    __typeof__(aiGetMaterialFloatArray) *GetMaterialFloatArray;
    __typeof__(aiGetMaterialString) *GetMaterialString;
    __typeof__(aiGetMaterialTexture) *GetMaterialTexture;
    __typeof__(aiExportSceneToBlob) *ExportSceneToBlob;
    __typeof__(aiReleaseExportBlob) *ReleaseExportBlob;
} assimp_api;

extern assimp_api assimp_fn;

/* Loads Assimp once (thread-safe); false with why in msg when it cannot be loaded or lacks a
 * function, and then every call gives the same answer. */
bool assimp_load(char *msg, size_t cap);

#define aiImportFile assimp_fn.ImportFile
#define aiReleaseImport assimp_fn.ReleaseImport
#define aiGetErrorString assimp_fn.GetErrorString
#define aiIsExtensionSupported assimp_fn.IsExtensionSupported
#define aiGetImporterDesc assimp_fn.GetImporterDesc
#define aiGetImportFormatCount assimp_fn.GetImportFormatCount
#define aiGetImportFormatDescription assimp_fn.GetImportFormatDescription
#define aiGetMaterialColor assimp_fn.GetMaterialColor
#define aiGetMaterialFloatArray assimp_fn.GetMaterialFloatArray
/* The header's aiGetMaterialFloat is an inline function calling aiGetMaterialFloatArray by
 * name: the same call, through the pointer (the key macros give three of its arguments). */
#define aiGetMaterialFloat(...) assimp_fn.GetMaterialFloatArray(__VA_ARGS__, NULL)
#define aiGetMaterialString assimp_fn.GetMaterialString
#define aiGetMaterialTexture assimp_fn.GetMaterialTexture
#define aiExportSceneToBlob assimp_fn.ExportSceneToBlob
#define aiReleaseExportBlob assimp_fn.ReleaseExportBlob

#endif
