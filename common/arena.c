/* arena.c - bump allocation in growing chunks, freed all at once. */
#include "arena.h"

#include <stdalign.h>
#include <stdint.h>
#include <string.h>

#include "alloc.h"

struct arena_chunk {
    arena_chunk *next;
    size_t cap;
    alignas(max_align_t) unsigned char data[];
};

enum { ARENA_MIN_CHUNK = 64 * 1024 };

void arena_init(arena *a) { memset(a, 0, sizeof *a); }

void arena_release(arena *a) {
    arena_chunk *c = a->head;
    while (c) {
        arena_chunk *next = c->next;
        common_free(c);
        c = next;
    }
    arena_init(a);
}

void *arena_alloc(arena *a, size_t size) {
    const size_t align = alignof(max_align_t);
    if (size > SIZE_MAX / 2) return NULL;
    size = (size + align - 1) & ~(align - 1);
    if (size == 0) size = align;
    if (!a->head || a->cap - a->used < size) {
        /* Chunks grow with the arena, a quarter of what it holds, so a huge AST costs few
         * mallocs while the unused tail of the newest chunk stays under a fifth of the total. */
        size_t cap = a->total / 4 < ARENA_MIN_CHUNK ? ARENA_MIN_CHUNK : a->total / 4;
        if (cap > (size_t)1 << 26) cap = (size_t)1 << 26;
        if (cap < size) cap = size;
        cap = common_huge_size(sizeof(arena_chunk) + cap) - sizeof(arena_chunk);
        arena_chunk *c = common_malloc(sizeof *c + cap);
        if (!c) return NULL;
        common_advise_huge(c, sizeof *c + cap);
        c->next = a->head;
        c->cap = cap;
        a->head = c;
        a->cap = cap;
        a->used = 0;
        a->total += cap;
    }
    void *p = a->head->data + a->used;
    a->used += size;
    return p;
}

void *arena_alloc_array(arena *a, size_t n, size_t size) {
    if (size != 0 && n > SIZE_MAX / size) return NULL;
    return arena_alloc(a, n * size);
}

char *arena_strndup(arena *a, const char *s, size_t len) {
    if (len == SIZE_MAX) return NULL;
    char *p = arena_alloc(a, len + 1);
    if (!p) return NULL;
    memcpy(p, s, len);
    p[len] = '\0';
    return p;
}
