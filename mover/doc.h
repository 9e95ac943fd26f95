/* doc.h - one open file of the Mover Tool: its text (as loaded and as edited), the compiled
 * object, diagnostics, undo and redo, and writing it back.  The C side owns all of it; the
 * page only ever sees what doc_json.c and geometry.c make of it. */
#ifndef MOVER_DOC_H
#define MOVER_DOC_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <time.h>

#include "npsoff/compiler.h"
#include "npsoff/edit.h"
#include "npsoff/runtime.h"

/* One step of the history: bytes [off, off + old_len) of the text before were replaced by the
 * new bytes.  Undo puts the old ones back: an edit and its undo give the original bytes. */
typedef struct mover_change {
    size_t off;
    char *old_bytes, *new_bytes;
    size_t old_len, new_len;
} mover_change;

typedef struct mover_history {
    mover_change *items;
    size_t n, cap;
} mover_history;

/* Bytes of the current text that differ from the text on disk, as ranges [first, last), each
 * standing for base_len bytes of the disk's text (0 for an insertion; first == last for a
 * deletion). */
typedef struct mover_range {
    uint32_t first, last, base_len;
} mover_range;

/* What one force applies with one control held at one end of its range (every component at
 * its lower or upper bound; an unbounded component stays neutral): the control's reach, drawn
 * by the page's "controls" toggle. */
typedef struct mover_reach {
    uint32_t control, force; /* indices into the IR's controls and forces */
    int upper;               /* 0: the lower bounds, 1: the upper ones */
    double origin[3], vector[3];
} mover_reach;

/* A setlight statement as the geometry frame reads it (geometry.c): the light it turns on (its
 * index in the object's lights, NPSOFF_NONE when there is none of that name) and its line. */
typedef struct mover_setlight {
    uint32_t light, line;
} mover_setlight;

typedef struct mover_doc {
    char *path;   /* as given on the command line */
    char *dir;    /* its folder: textures and "save as" are relative to it */
    bool binary;  /* a .offb: read-only, its text is the canonical form */
    bool builtin; /* a bundled example (embedded in offc): read-only, never on disk */
    char *text;   /* the current text, NUL-terminated */
    size_t len;
    size_t cap; /* bytes allocated for it (0: len + 1); an edit that grows it within stays in place */
    char *disk; /* the file's bytes as last read or written; the text itself until it changes */
    size_t disk_len;
    char *base; /* the text they stand for (the canonical text of a .offb); may be disk itself */
    size_t base_len;
    struct timespec disk_mtime; /* the file as last read or written */
    long long disk_size;
    bool disk_changed;   /* another program changed the file since */
    npsoff_source *src;  /* the current text parsed (NULL when it does not parse) */
    npsoff_diags *diags; /* the current text's diagnostics */
    bool stale;          /* the current text has errors: the object is the last good one */
    npsoff_env *env;     /* the compiled object, in an environment of its own */
    npsoff_object_id obj;
    mover_history undo, redo;
    mover_range *changed; /* lines changed against the disk text */
    size_t nchanged;
    uint64_t revision; /* counts every change of the text */
    /* The vertices' and corners' signature (mover_geometry_signature): the quick first test
     * of whether an edit changed the geometry frame (doc.c, note_geometry). */
    uint32_t geometry_hash;
    /* Counts the changes of what the geometry frame is made from (mover_geometry_same): an
     * edit of the physics, a force or a comment keeps it, and the app its kept frame; one of a
     * vertex, a polygon's material, thresholds or light set counts one, and the frame (whose
     * key is its low 32 bits, as the doc message's geometry.revision) goes to every client. */
    uint64_t geometry_revision;
    mover_setlight *setlights; /* the frame's setlight statements as of the last compile */
    size_t nsetlights;
    bool setlights_known; /* false: memory ran out reading them (the next compile rebuilds) */
    double compile_ms;    /* the last recompile, for the status line and the benchmark */
    mover_reach *reach;   /* the controls' reach, for the last good compile */
    size_t nreach;
    unsigned threads; /* the compiler's threads for a large text (npsoff_lint_options) */
} mover_doc;

/* Largest file the tool opens (a million-polygon object is ~120 MB of text). */
#define MOVER_MAX_FILE ((size_t)1 << 30)
/* The history keeps this many steps. */
#define MOVER_MAX_HISTORY 500

/* Makes the process keep the memory it frees for its next allocations (glibc: no allocation
 * of its own mapping, the heap's top not given back).  Each edit of a large text allocates
 * buffers of its size again (the edited text, the compiler's copy of it); from fresh mappings,
 * every page of them was a fault: a million-polygon object's recompile took 1.2 s of CPU, a
 * quarter of that with the memory kept (docs/mover.md).  offc mover calls it once, at its
 * start; elsewhere a no-op. */
void mover_keep_memory(void);

/* Opens and compiles a file; NULL with why[] filled when it cannot be read (a file with lint
 * errors opens, with its diagnostics). */
mover_doc *mover_doc_open(const char *path, char *why, size_t nwhy);
/* The same, compiling with `threads` threads (0 or 1: one) now and at every recompile: a
 * large text is cut into parts parsed in parallel, with the same results (docs/compiler.md). */
mover_doc *mover_doc_open_jobs(const char *path, unsigned threads, char *why, size_t nwhy);
/* The part size the document's compiles ask for (npsoff_lint_options.part_bytes) for a text
 * of len bytes. */
size_t mover_part_bytes(size_t len);
/* mover_doc_open_jobs in two halves: reading the file (and a .offb's text), with every error
 * that keeps it from opening; then compiling it, which cannot fail (a text with errors opens
 * with its diagnostics).  Until mover_doc_compile, the document has no object and no source:
 * offc mover reads the files, prints the address, and compiles while the page loads. */
mover_doc *mover_doc_read(const char *path, unsigned threads, char *why, size_t nwhy);
void mover_doc_compile(mover_doc *d);
void mover_doc_free(mover_doc *d);
/* A bundled example from its embedded text: named `name` ("examples/cube.off"), read-only,
 * with `dir` the folder save as writes into (an opened file's). */
mover_doc *mover_doc_open_text(const char *name, const char *dir, const char *text, size_t len, char *why,
                               size_t nwhy);

/* Replaces the text (an edit, undo, redo or reload), recompiling.  record: push the change on
 * the undo history and clear redo.  False when memory ran out (nothing changed). */
bool mover_doc_set_text(mover_doc *d, const char *text, size_t len, bool record);

/* Applies edits to the current text (edit.h); false with why[] when they are refused. */
bool mover_doc_edit(mover_doc *d, const npsoff_edit *edits, size_t n, char *why, size_t nwhy);
bool mover_doc_undo(mover_doc *d);
bool mover_doc_redo(mover_doc *d);

/* The file's state on disk against what was loaded: sets disk_changed; returns it. */
bool mover_doc_check_disk(mover_doc *d);

typedef enum mover_save_status {
    MOVER_SAVE_OK = 0,
    MOVER_SAVE_ERRORS,    /* the text has lint errors: nothing written */
    MOVER_SAVE_CONFLICT,  /* the file changed on disk since it was read: nothing written */
    MOVER_SAVE_READ_ONLY, /* a .offb: use save as */
    MOVER_SAVE_BAD_NAME,  /* save as: not a plain new .off name in the file's folder */
    MOVER_SAVE_EXISTS,    /* save as: the file exists */
    MOVER_SAVE_IO         /* the write failed (why says how); the file is as it was */
} mover_save_status;

/* Writes the text over the file, atomically (a temporary file renamed over it); overwrite:
 * even though it changed on disk. */
mover_save_status mover_doc_save(mover_doc *d, bool overwrite, char *why, size_t nwhy);
/* Writes a new file `name` (a plain file name ending in .off) beside the document, which then
 * is that file. */
mover_save_status mover_doc_save_as(mover_doc *d, const char *name, char *why, size_t nwhy);
/* Reads the file again, dropping the edits (they can be redone from the history: no; the
 * history is cleared). */
bool mover_doc_reload(mover_doc *d, char *why, size_t nwhy);

/* The compiled object's IR (the last good one), or NULL when the file never compiled. */
const npsoff_ir *mover_doc_ir(const mover_doc *d);

#endif
