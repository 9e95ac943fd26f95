/* ir.c - freeing an IR, whoever made it: the compiler and the binary loader share the type
 * but not the memory layout behind it. */
#include "npsoff/ir.h"

void npsoff_ir_free(npsoff_ir *ir) {
    if (ir && ir->release) ir->release(ir);
}
