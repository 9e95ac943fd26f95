/* doc_json.h - a document as the JSON messages "doc" and "source" of docs/mover-protocol.md. */
#ifndef MOVER_DOC_JSON_H
#define MOVER_DOC_JSON_H

#include <jansson.h>

#include "doc.h"

/* A file up to this size goes to the page whole; a larger one in windows round its first
 * lines, its changes and its diagnostics. */
#define MOVER_SOURCE_WHOLE ((size_t)4 << 20)

json_t *mover_doc_json(const mover_doc *d, size_t index);
json_t *mover_doc_source_json(const mover_doc *d, size_t index);

#endif
