/* arena.h - bump allocation for data that lives and dies together (one file's AST or IR). */
#ifndef OFFC_ARENA_H
#define OFFC_ARENA_H

#include <stddef.h>

typedef struct arena_chunk arena_chunk;

typedef struct arena {
    arena_chunk *head; /* newest chunk; older ones follow */
    size_t used;       /* bytes handed out from head */
    size_t cap;        /* bytes head can hold */
    size_t total;      /* bytes held in all chunks, for memory reports */
} arena;

void arena_init(arena *a);
/* Free every chunk; the arena is empty and reusable afterwards. */
void arena_release(arena *a);
/* Memory aligned for any object, or NULL when out of memory or size is absurd. */
void *arena_alloc(arena *a, size_t size);
/* arena_alloc of n * size with the multiplication checked for overflow. */
void *arena_alloc_array(arena *a, size_t n, size_t size);
/* A NUL-terminated copy of len bytes of s. */
char *arena_strndup(arena *a, const char *s, size_t len);

#endif
