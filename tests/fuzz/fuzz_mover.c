/* fuzz_mover.c - libFuzzer target for the Mover Tool's message handler (mover/handler.c): any
 * bytes as a client message, against the jet opened from a scratch copy.  The handler must
 * answer every input with replies and never crash, leak or read out of bounds; a message that
 * changed the document is undone by opening the copy afresh, so runs stay independent. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "app.h"
#include "doc.h"
#include "drive.h"

static mover_app app;
static char dir[64] = "/tmp/offc-fuzz-mover-XXXXXX";
static char path[128];
static char *jet;
static size_t jet_len;

static void write_jet(void) {
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(jet, 1, jet_len, f) != jet_len) abort();
    fclose(f);
}

static void open_app(void) {
    char why[256];
    mover_doc **docs = calloc(1, sizeof *docs);
    if (!docs) abort();
    docs[0] = mover_doc_open(path, why, sizeof why);
    if (!docs[0]) abort();
    mover_app_init(&app, docs, 1);
}

int LLVMFuzzerInitialize(int *argc, char ***argv) {
    (void)argc;
    (void)argv;
    if (!mkdtemp(dir)) abort();
    snprintf(path, sizeof path, "%s/jet.off", dir);
    const char *src = getenv("FUZZ_MOVER_FILE") ? getenv("FUZZ_MOVER_FILE") : "examples/jet.off";
    FILE *f = fopen(src, "rb");
    if (!f) abort();
    jet = malloc(1 << 20);
    jet_len = fread(jet, 1, 1 << 20, f);
    fclose(f);
    write_jet();
    open_app();
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    mover_replies r = {0};
    uint64_t rev = app.docs[0]->revision;
    uint64_t drive_rev = app.drive ? app.drive->revision : 0, changes = app.drive ? app.drive->changes : 0;
    /* the drive's messages with a clock: a second after the start of time, then a tick */
    mover_handle_client(&app, 1, 1000000000LL, data, size, size > 0 && data[0] == 0xFF, &r);
    if (r.n == 0) abort(); /* every message is answered */
    mover_tick_drive(&app, 1100000000LL, &r);
    mover_replies_free(&r);
    bool drove = app.drive && (app.drive->revision != drive_rev || app.drive->changes != changes);
    if (drove || app.ndocs != 1 || app.docs[0]->revision != rev || strcmp(app.docs[0]->path, path) != 0) {
        mover_app_release(&app);
        write_jet();
        open_app();
    }
    return 0;
}
