/* test_mover_textures.c - deftexture images for the Mover Tool: PNG and JPEG recognised by
 * their bytes, SGI images decoded (verbatim and RLE) with every length checked, and a clear
 * message for a missing, unrecognised or corrupt file; a .offb opens read-only. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "app.h"
#include "doc.h"
#include "npsoff/compiler.h"
#include "npsoff/formats.h"
#include "textures.h"
#include "testutil.h"

static char dir[64];

static int setup(void **state) {
    (void)state;
    snprintf(dir, sizeof dir, "/tmp/offc-mover-tex-XXXXXX");
    return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state) {
    (void)state;
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    return system(cmd) == 0 ? 0 : -1;
}

static void put(const char *name, const void *data, size_t n) {
    char p[128];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    FILE *f = fopen(p, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(data, 1, n, f), n);
    fclose(f);
}

/* The examples' checkerboard: an 8 x 8 SGI image, 3 channels, verbatim. */
static void test_sgi_example(void **state) {
    (void)state;
    mover_texture_info info;
    mover_image_format f;
    size_t n = 0;
    unsigned char *rgba = mover_texture_load("examples", "checker.rgb", &f, &n, &info);
    assert_non_null(rgba);
    assert_true(info.ok);
    assert_string_equal(info.format, "sgi");
    assert_int_equal(f, MOVER_IMAGE_RGBA);
    assert_int_equal(info.width, 8);
    assert_int_equal(info.height, 8);
    assert_int_equal(n, 8 * 8 * 4);
    /* Verbatim: channel c of pixel i is byte 512 + 64 c + i of the file (rows bottom first, as
     * the file stores them and GL takes them); opaque.  A checkerboard of 2 x 2 cells. */
    size_t raw_len;
    char *raw = tu_read_file("examples/checker.rgb", &raw_len);
    assert_int_equal(raw_len, 512 + 3 * 64);
    for (int i = 0; i < 64; i++) {
        for (int c = 0; c < 3; c++)
            assert_int_equal(rgba[4 * i + c], (unsigned char)raw[512 + 64 * c + i]);
        assert_int_equal(rgba[4 * i + 3], 255);
    }
    assert_int_equal(rgba[0], 230);
    assert_int_equal(rgba[8], 40);
    free(raw);
    free(rgba);
}

/* An RLE image built by hand: 2 x 1, one channel, runs "repeat 2 of 0x40". */
static void test_sgi_rle(void **state) {
    (void)state;
    unsigned char img[512 + 8 + 3] = {0};
    img[0] = 0x01, img[1] = 0xDA, img[2] = 1, img[3] = 1; /* magic, RLE, 1 byte per channel */
    img[5] = 2, img[7] = 2, img[9] = 1, img[11] = 1;      /* dimension 2: 2 x 1 x 1 */
    img[512 + 2] = 0x02, img[512 + 3] = 0x08;             /* row 0 starts at 520 (big-endian) */
    img[512 + 4 + 3] = 3;                                 /* its length: 3 bytes */
    img[520] = 0x02, img[521] = 0x40, img[522] = 0x00;    /* 2 x 0x40, end */
    uint32_t w, h;
    char why[200];
    unsigned char *rgba = mover_sgi_decode(img, sizeof img, &w, &h, why, sizeof why);
    assert_non_null(rgba);
    assert_int_equal(w, 2);
    assert_int_equal(h, 1);
    static const unsigned char want[8] = {0x40, 0x40, 0x40, 255, 0x40, 0x40, 0x40, 255};
    assert_memory_equal(rgba, want, 8);
    free(rgba);
    /* A run past the row's width, a row past the file, a file shorter than its header. */
    img[520] = 0x05;
    assert_null(mover_sgi_decode(img, sizeof img, &w, &h, why, sizeof why));
    assert_string_equal(why, "corrupt SGI image: a row runs past the file or its width");
    img[520] = 0x02;
    img[512 + 4 + 3] = 200;
    assert_null(mover_sgi_decode(img, sizeof img, &w, &h, why, sizeof why));
    assert_null(mover_sgi_decode(img, 100, &w, &h, why, sizeof why));
    assert_string_equal(why, "not an SGI image (no 512-byte header with magic 474)");
}

/* PNG and JPEG go as they are; anything else is named as not an image. */
static void test_formats_and_messages(void **state) {
    (void)state;
    put("a.png", "\x89PNG\r\n\x1a\n rest", 13);
    put("b.jpg", "\xFF\xD8\xFF\xE0 rest", 9);
    put("c.png", "GIF89a", 6);
    mover_texture_info info;
    mover_texture_probe(dir, "a.png", &info);
    assert_true(info.ok);
    assert_string_equal(info.format, "png");
    mover_texture_probe(dir, "b.jpg", &info);
    assert_true(info.ok);
    assert_string_equal(info.format, "jpeg");
    mover_texture_probe(dir, "c.png", &info);
    assert_false(info.ok);
    assert_non_null(strstr(info.message, "is not a PNG, JPEG or SGI image"));
    mover_texture_probe(dir, "missing.png", &info);
    assert_false(info.ok);
    assert_non_null(strstr(info.message, "cannot read texture"));
    assert_non_null(strstr(info.message, "No such file or directory"));
}

/* A .offb opens read-only with its canonical text; save is refused, save as writes the text. */
static void test_binary_read_only(void **state) {
    (void)state;
    npsoff_diags *sink = npsoff_diags_new(0);
    npsoff_ir *ir = NULL;
    assert_int_equal(npsoff_compile_file("examples/cube.off", NULL, sink, &ir), NPSOFF_OK);
    void *bytes;
    size_t n;
    assert_int_equal(npsoff_write_binary(ir, NULL, &bytes, &n, NULL, NULL), NPSOFF_OK);
    put("cube.offb", bytes, n);
    npsoff_free(bytes);
    npsoff_ir_free(ir);
    npsoff_diags_free(sink);
    char p[128], why[256];
    snprintf(p, sizeof p, "%s/cube.offb", dir);
    mover_doc *d = mover_doc_open(p, why, sizeof why);
    assert_non_null(d);
    assert_true(d->binary);
    assert_non_null(strstr(d->text, "written by offc"));
    assert_non_null(mover_doc_ir(d));
    assert_int_equal(mover_doc_save(d, false, why, sizeof why), MOVER_SAVE_READ_ONLY);
    assert_int_equal(mover_doc_save_as(d, "cube-text.off", why, sizeof why), MOVER_SAVE_OK);
    assert_false(d->binary);
    size_t len;
    snprintf(p, sizeof p, "%s/cube-text.off", dir);
    char *t = tu_read_file(p, &len);
    assert_int_equal(len, d->len);
    assert_memory_equal(t, d->text, len);
    free(t);
    mover_doc_free(d);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sgi_example),
        cmocka_unit_test(test_sgi_rle),
        cmocka_unit_test(test_formats_and_messages),
        cmocka_unit_test(test_binary_read_only),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
