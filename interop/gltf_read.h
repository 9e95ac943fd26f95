/* gltf_read.h - what offc reads of a glTF itself, beside Assimp: the GLB container (checked
 * before Assimp sees it, so that a wrong chunk length is an error, not a guess), and the
 * KHR_physics_rigid_bodies motion and materials' NPSOFF extras of the JSON (jansson). */
#ifndef INTEROP_GLTF_READ_H
#define INTEROP_GLTF_READ_H

#include <stdbool.h>
#include <stddef.h>

#include <jansson.h>

/* The JSON of a glTF file's bytes: a .glb's JSON chunk (its container checked), or the whole
 * text.  NULL with why[] when the container or the JSON is bad. */
json_t *gltf_read_json(const unsigned char *data, size_t size, bool glb, char *why, size_t why_size);

/* Whether the bytes begin as a GLB does ("glTF"). */
bool gltf_is_glb(const unsigned char *data, size_t size);

#endif
