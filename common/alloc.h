/* alloc.h - the one door every library allocation goes through (see npsoff_set_allocator). */
#ifndef OFFC_ALLOC_H
#define OFFC_ALLOC_H

#include <stddef.h>

void *common_malloc(size_t size);
void *common_realloc(void *ptr, size_t size);
void common_free(void *ptr);
/* common_malloc(n * size) with the product checked; zero-filled. */
void *common_calloc(size_t n, size_t size);
/* Large buffers that are filled front to back (an AST, a vertex pool) page-fault once per
 * 4 kB; on Linux this asks for transparent huge pages, one fault per 2 MB.  A hint only. */
void common_advise_huge(void *p, size_t size);
/* size, or a little more for a large block: what to ask for so that the whole block can be
 * huge pages (alloc.c says why).  Asking for more is always safe. */
size_t common_huge_size(size_t size);
/* Gives the whole pages inside [p, p + size) of a block back to the kernel: their contents are
 * lost (read back as zeros).  For a block about to be freed whose copy is being made; a hint
 * only (a no-op with an allocator set by npsoff_set_allocator). */
void common_release_pages(void *p, size_t size);
/* Grow *buf (holding *cap elements of `size` bytes) so it can hold `need`; doubles. */
int common_grow(void **buf, size_t *cap, size_t need, size_t size);

#endif
