/* status.c - what the API's status means in words (npsoff.h), and the one mapping from a load
 * status to it (load.h). */
#include "npsoff/load.h"
#include "npsoff/npsoff.h"

const char *npsoff_status_string(npsoff_status status) {
    switch (status) {
    case NPSOFF_OK: return "success";
    case NPSOFF_ERR_NOMEM: return "out of memory";
    case NPSOFF_ERR_IO: return "input/output error";
    case NPSOFF_ERR_INVALID: return "the input has errors";
    case NPSOFF_ERR_ARGUMENT: return "invalid argument";
    case NPSOFF_ERR_LIMIT: return "input exceeds a limit";
    case NPSOFF_ERR_STALE: return "stale or null handle";
    case NPSOFF_ERR_NOT_FOUND: return "no such name";
    case NPSOFF_ERR_FROZEN: return "object frozen (its state became non-finite)";
    case NPSOFF_ERR_CONFLICT: return "a name is already taken by something defined otherwise";
    }
    return "unknown status";
}

npsoff_status npsoff_load_status_to_status(npsoff_load_status status) {
    switch (status) {
    case NPSOFF_LOAD_OK: return NPSOFF_OK;
    case NPSOFF_LOAD_IO: return NPSOFF_ERR_IO;
    case NPSOFF_LOAD_NOMEM: return NPSOFF_ERR_NOMEM;
    default: return NPSOFF_ERR_INVALID;
    }
}
