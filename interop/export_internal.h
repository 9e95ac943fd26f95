/* export_internal.h - the exporters' shared pieces (export.c dispatches, gltf.c writes glTF). */
#ifndef INTEROP_EXPORT_INTERNAL_H
#define INTEROP_EXPORT_INTERNAL_H

#include "frame.h"
#include "npsoff/interop.h"

/* glTF 2.0 (glb: the binary container) of ir, into r->data. */
npsoff_status export_gltf(const npsoff_ir *ir, const npsoff_export_options *o, const frame *f,
                          const char *name, bool glb, npsoff_interop_result *r);

/* Appends a note to r. */
void export_note(npsoff_interop_result *r, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* NPSOFF's Phong terms as metallic-roughness (docs/interop.md): roughness from shininess. */
double export_roughness(double shininess);

#endif
