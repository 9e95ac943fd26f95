/* test_mover_server.c - the security rules of `offc mover`, over a real socket to a running
 * server: no token, a wrong token, a foreign Host, a foreign Origin, oversized and malformed
 * messages, a client vanishing mid-message -> refused (403 or an error reply), the state
 * unchanged, the connection kept; two clients see the same state; SIGTERM stops it cleanly. */
#define _GNU_SOURCE
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "mover_client.h"
#include "testcli.h"

static pid_t server_pid;
static int port;
static char token[64];
static char cookie[128];
static char host[64];
static char origin[96];
static char file[PATH_MAX];

/* Starts `offc mover --no-open` on the test's file, with OFFC_MOVER_TIMES set to times unless
 * NULL; its first line of stdout (the URL) into line.  The child's pid, or -1. */
static pid_t spawn(const char *times, char *line, size_t cap) {
    int out[2];
    if (pipe(out) != 0) return -1;
    pid_t pid = fork();
    if (pid == 0) {
        if (times) setenv("OFFC_MOVER_TIMES", times, 1);
        dup2(out[1], 1);
        close(out[0]);
        execl(tcli_offc, tcli_offc, "mover", "--no-open", file, (char *)NULL);
        _exit(127);
    }
    close(out[1]);
    size_t k = 0;
    while (pid > 0 && k + 1 < cap && read(out[0], line + k, 1) == 1 && line[k] != '\n')
        k++;
    line[k] = '\0';
    close(out[0]);
    return pid;
}

/* Starts offc mover on a copy of the jet; reads the URL from the first line of stdout. */
static int start(void **state) {
    tcli_scratch_setup(state);
    snprintf(file, sizeof file, "%s", at("jet.off"));
    size_t n;
    char *t = tu_read_file("examples/jet.off", &n);
    tcli_write(file, t, n);
    free(t);
    char line[256];
    if ((server_pid = spawn(NULL, line, sizeof line)) < 0) return -1;
    if (sscanf(line, "http://127.0.0.1:%d/?token=%63s", &port, token) != 2) {
        fprintf(stderr, "unexpected first line: '%s'\n", line);
        return -1;
    }
    if (strlen(token) != 32) return -1; /* 128 bits, in hex */
    snprintf(cookie, sizeof cookie, "offc_mover_%d=%s", port, token);
    snprintf(host, sizeof host, "127.0.0.1:%d", port);
    snprintf(origin, sizeof origin, "http://127.0.0.1:%d", port);
    return 0;
}

static int stop(void **state) {
    if (server_pid > 0) {
        kill(server_pid, SIGTERM);
        waitpid(server_pid, NULL, 0);
    }
    return tcli_scratch_teardown(state);
}

static int ws(void) {
    int st;
    int fd = mc_ws_open(port, host, origin, cookie, &st);
    assert_int_equal(st, 101);
    return fd;
}

/* The document's revision and mass, through the API. */
static void state_of(int fd, long *revision, double *mass) {
    char *m = mc_ws_call(fd, "{\"type\":\"info\",\"id\":77,\"doc\":0}", 77, NULL);
    assert_non_null(m);
    const char *p = strstr(m, "\"mass\":");
    assert_non_null(p);
    *mass = strtod(p + 7, NULL);
    free(m);
    m = mc_ws_call(fd, "{\"type\":\"get\",\"id\":78,\"doc\":0}", 78, NULL);
    assert_non_null(m);
    free(m);
    bool bin;
    /* get sends the doc right after its reply */
    m = mc_ws_recv(fd, &bin, NULL, 5000);
    assert_non_null(m);
    p = strstr(m, "\"revision\":");
    assert_non_null(p);
    *revision = strtol(p + 11, NULL, 10);
    free(m);
    /* and the source and geometry: drained */
    for (int i = 0; i < 2; i++)
        free(mc_ws_recv(fd, &bin, NULL, 5000));
}

static void test_http_needs_token(void **state) {
    (void)state;
    char head[4096], h[300], path[128];
    assert_int_equal(mc_get(port, "/", host, NULL, head, sizeof head), 403);
    assert_int_equal(mc_get(port, "/index.html", host, NULL, head, sizeof head), 403);
    assert_int_equal(mc_get(port, "/?token=0123456789abcdef0123456789abcdef", host, NULL, head, sizeof head),
                     403);
    snprintf(h, sizeof h, "Cookie: offc_mover_%d=0123456789abcdef0123456789abcdef\r\n", port);
    assert_int_equal(mc_get(port, "/", host, h, head, sizeof head), 403);
    /* The right token: the cookie, HttpOnly and SameSite=Strict, and a redirect without it. */
    snprintf(path, sizeof path, "/?token=%s", token);
    assert_int_equal(mc_get(port, path, host, NULL, head, sizeof head), 303);
    char want[200];
    snprintf(want, sizeof want, "set-cookie: %s; HttpOnly; SameSite=Strict; Path=/", cookie);
    assert_non_null(strstr(head, want));
    assert_non_null(strstr(head, "location: /\r\n"));
    snprintf(h, sizeof h, "Cookie: other=1; %s\r\n", cookie);
    assert_int_equal(mc_get(port, "/", host, h, head, sizeof head), 200);
    assert_non_null(strstr(head, "content-security-policy: default-src 'self'"));
    /* Scripts: the embedded ones and one inline script, the page's boot.js, by its SHA-256
     * (44 characters of base64); boot.js is no file of its own. */
    const char *src = strstr(head, "script-src 'self' 'sha256-");
    assert_non_null(src);
    src += strlen("script-src 'self' 'sha256-");
    size_t b64 = strspn(src, "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/=");
    assert_int_equal(b64, 44);
    assert_int_equal(strncmp(src + b64, "'; connect-src", 14), 0);
    assert_int_equal(mc_get(port, "/boot.js", host, h, head, sizeof head), 404);
    /* Only the embedded files: no paths from the request reach the disk. */
    assert_int_equal(mc_get(port, "/../../etc/passwd", host, h, head, sizeof head), 404);
    assert_int_equal(mc_get(port, "/jet.off", host, h, head, sizeof head), 404);
    assert_int_equal(mc_get(port, "/vendor/", host, h, head, sizeof head), 404);
}

/* A long-lived browser sends every session's cookie it holds for the host (each `offc mover`
 * names its own after its port, and cookies are not kept apart by port): ours among 180 others
 * (Chromium's most for one host) still lets the page and its socket in; the same cookies
 * without ours do not.  With a fixed 2 kB copy of the header the 41st session was refused. */
static void test_many_sessions_cookies(void **state) {
    (void)state;
    static char others[180 * 64], h[sizeof others + 200], all[sizeof others + 200];
    size_t k = 0;
    for (int i = 0; i < 180; i++)
        k += (size_t)snprintf(others + k, sizeof others - k, "offc_mover_%d=%032x; ", 40000 + i,
                              (unsigned)i * 2654435761u);
    char head[4096];
    snprintf(h, sizeof h, "Cookie: %s%s\r\n", others, cookie);
    assert_true(strlen(h) > 9000);
    assert_int_equal(mc_get(port, "/", host, h, head, sizeof head), 200);
    snprintf(h, sizeof h, "Cookie: %soffc_mover_1=x\r\n", others);
    assert_int_equal(mc_get(port, "/", host, h, head, sizeof head), 403);
    /* The socket: ours first, then the others; then ours missing. */
    snprintf(all, sizeof all, "%s; %s", cookie, others);
    all[strlen(all) - 2] = '\0';
    int st;
    int fd = mc_ws_open(port, host, origin, all, &st);
    assert_int_equal(st, 101);
    assert_true(fd >= 0);
    close(fd);
    others[strlen(others) - 2] = '\0';
    assert_int_equal(mc_ws_open(port, host, origin, others, &st), -1);
    assert_int_equal(st, 403);
}

static void test_http_host(void **state) {
    (void)state;
    char head[4096], h[300], path[128];
    snprintf(h, sizeof h, "Cookie: %s\r\n", cookie);
    assert_int_equal(mc_get(port, "/", "evil.example:80", h, head, sizeof head), 403);
    char other[64];
    snprintf(other, sizeof other, "127.0.0.1:%d", port + 1);
    assert_int_equal(mc_get(port, "/", other, h, head, sizeof head), 403);
    snprintf(path, sizeof path, "/?token=%s", token);
    assert_int_equal(mc_get(port, path, "attacker.test", NULL, head, sizeof head), 403);
    snprintf(other, sizeof other, "localhost:%d", port);
    assert_int_equal(mc_get(port, "/", other, h, head, sizeof head), 200);
}

static void test_websocket_refusals(void **state) {
    (void)state;
    int st;
    assert_int_equal(mc_ws_open(port, host, origin, NULL, &st), -1);
    assert_int_equal(st, 403);
    char bad[128];
    snprintf(bad, sizeof bad, "offc_mover_%d=ffffffffffffffffffffffffffffffff", port);
    assert_int_equal(mc_ws_open(port, host, origin, bad, &st), -1);
    assert_int_equal(st, 403);
    assert_int_equal(mc_ws_open(port, host, "http://evil.example", cookie, &st), -1);
    assert_int_equal(st, 403);
    assert_int_equal(mc_ws_open(port, host, NULL, cookie, &st), -1);
    assert_int_equal(st, 403);
    assert_int_equal(mc_ws_open(port, "evil.example", origin, cookie, &st), -1);
    assert_int_equal(st, 403);
    int fd = ws();
    close(fd);
}

/* Malformed and oversized messages: an error reply, nothing changed, the connection kept. */
static void test_bad_messages_keep_connection(void **state) {
    (void)state;
    int fd = ws();
    long rev0, rev;
    double mass0, mass;
    state_of(fd, &rev0, &mass0);
    assert_true(mass0 == 16000);
    bool bin;
    assert_true(mc_ws_text(fd, "{not json"));
    char *m = mc_ws_recv(fd, &bin, NULL, 5000);
    assert_non_null(strstr(m, "\"code\":\"bad-json\""));
    free(m);
    /* 300 KB of valid JSON is still too large; sent in fragments. */
    size_t big = 300 * 1024;
    char *b = malloc(big);
    memset(b, ' ', big);
    b[0] = '[';
    b[big - 1] = ']';
    assert_true(mc_ws_frame(fd, 1, b, big / 2, false));
    assert_true(mc_ws_frame(fd, 0, b + big / 2, big - big / 2, true));
    free(b);
    m = mc_ws_recv(fd, &bin, NULL, 5000);
    assert_non_null(m);
    assert_non_null(strstr(m, "\"code\":\"too-large\""));
    free(m);
    assert_true(mc_ws_frame(fd, 2, "\x00\x01", 2, true));
    m = mc_ws_recv(fd, &bin, NULL, 5000);
    assert_non_null(strstr(m, "\"code\":\"binary-refused\""));
    free(m);
    m = mc_ws_call(
        fd,
        "{\"type\":\"edit\",\"id\":3,\"doc\":0,\"edits\":[{\"op\":\"set\",\"block\":\"defphysics\","
        "\"field\":\"mass_amount\",\"args\":[1,2]}]}",
        3, NULL);
    assert_non_null(strstr(m, "\"code\":\"edit-refused\""));
    free(m);
    m = mc_ws_call(fd, "{\"type\":\"ping\",\"id\":4}", 4, NULL);
    assert_non_null(strstr(m, "\"type\":\"reply\""));
    free(m);
    state_of(fd, &rev, &mass);
    assert_int_equal(rev, rev0);
    assert_true(mass == mass0);
    close(fd);
}

/* A client that sends half an edit and vanishes changes nothing. */
static void test_vanish_mid_message(void **state) {
    (void)state;
    int fd = ws();
    long rev0, rev;
    double mass0, mass;
    state_of(fd, &rev0, &mass0);
    const char *edit =
        "{\"type\":\"edit\",\"id\":5,\"doc\":0,\"edits\":[{\"op\":\"set\",\"block\":\"defphysics\","
        "\"field\":\"mass_amount\",\"args\":[999]}]}";
    assert_true(mc_ws_frame(fd, 1, edit, strlen(edit) / 2, false)); /* a first fragment only */
    close(fd);
    /* And one whose frame header promises more bytes than it sends. */
    fd = ws();
    unsigned char h[8] = {0x81, 0x80 | 126, 0x10, 0x00, 1, 2, 3, 4};
    assert_true(mc_write(fd, h, sizeof h));
    assert_true(mc_write(fd, "{\"type\"", 7));
    close(fd);
    usleep(200000);
    fd = ws();
    state_of(fd, &rev, &mass);
    assert_int_equal(rev, rev0);
    assert_true(mass == mass0);
    close(fd);
}

/* Two tabs: an edit from one reaches the other; both then read the same state. */
static void test_two_clients(void **state) {
    (void)state;
    int a = ws(), b = ws();
    char *m = mc_ws_call(
        a,
        "{\"type\":\"edit\",\"id\":6,\"doc\":0,\"edits\":[{\"op\":\"set\",\"block\":\"defphysics\","
        "\"field\":\"mass_amount\",\"args\":[17000]}]}",
        6, NULL);
    assert_non_null(strstr(m, "\"ok\":true"));
    free(m);
    bool bin;
    m = mc_ws_recv(b, &bin, NULL, 5000); /* the broadcast */
    assert_non_null(m);
    assert_non_null(strstr(m, "\"type\":\"doc\""));
    assert_non_null(strstr(m, "\"dirty\":true"));
    free(m);
    free(mc_ws_recv(b, &bin, NULL, 5000)); /* its source */
    long ra, rb;
    double ma, mb;
    state_of(a, &ra, &ma);
    state_of(b, &rb, &mb);
    assert_int_equal(ra, rb);
    assert_true(ma == 17000 && mb == 17000);
    m = mc_ws_call(a, "{\"type\":\"undo\",\"id\":7,\"doc\":0}", 7, NULL);
    free(m);
    close(a);
    close(b);
}

/* An upgrade to "/?hello=1" (the page's) is greeted without asking: the hello's answer, its
 * welcome (id 0) first, then the document, its source and its geometry frame; "/?hello=0"
 * (or "/") is not: its first answer is the one to its own request. */
static void test_greeted(void **state) {
    (void)state;
    int st;
    int fd = mc_ws_open_at(port, "/?hello=1", host, origin, cookie, &st);
    assert_int_equal(st, 101);
    bool bin = true;
    char *m = mc_ws_recv(fd, &bin, NULL, 10000);
    assert_non_null(m);
    assert_false(bin);
    assert_non_null(strstr(m, "\"type\":\"welcome\""));
    assert_non_null(strstr(m, "\"id\":0,"));
    free(m);
    m = mc_ws_recv(fd, &bin, NULL, 10000);
    assert_non_null(m);
    assert_false(bin);
    assert_non_null(strstr(m, "\"type\":\"doc\""));
    free(m);
    m = mc_ws_recv(fd, &bin, NULL, 10000);
    assert_non_null(m);
    assert_non_null(strstr(m, "\"type\":\"source\""));
    free(m);
    size_t len = 0;
    m = mc_ws_recv(fd, &bin, &len, 10000);
    assert_non_null(m);
    assert_true(bin);
    assert_true(len > 16);
    free(m);
    close(fd);
    fd = mc_ws_open_at(port, "/?hello=0", host, origin, cookie, &st);
    assert_int_equal(st, 101);
    assert_true(mc_ws_text(fd, "{\"type\":\"ping\",\"id\":9}"));
    m = mc_ws_recv(fd, &bin, NULL, 10000);
    assert_non_null(m);
    assert_null(strstr(m, "\"type\":\"welcome\""));
    assert_non_null(strstr(m, "\"id\":9,"));
    free(m);
    close(fd);
}

static double wall_ms(void) {
    struct timespec t;
    clock_gettime(CLOCK_REALTIME, &t);
    return (double)t.tv_sec * 1e3 + (double)t.tv_nsec / 1e6;
}

/* OFFC_MOVER_TIMES=FILE: the server writes each request as it reads it ("request MS TYPE ID")
 * and each state frame it hands to a socket ("frame MS INPUT"), on the wall clock: a
 * set_control's line comes between the test's times around it, and a frame showing it after. */
static void test_times(void **state) {
    (void)state;
    char path[PATH_MAX];
    snprintf(path, sizeof path, "%s", at("times.txt"));
    char line[256];
    pid_t pid = spawn(path, line, sizeof line);
    assert_true(pid > 0);
    int p2;
    char tok[64], ck[128], hs[64], org[96];
    assert_int_equal(sscanf(line, "http://127.0.0.1:%d/?token=%63s", &p2, tok), 2);
    snprintf(ck, sizeof ck, "offc_mover_%d=%s", p2, tok);
    snprintf(hs, sizeof hs, "127.0.0.1:%d", p2);
    snprintf(org, sizeof org, "http://127.0.0.1:%d", p2);
    int st;
    int fd = mc_ws_open(p2, hs, org, ck, &st);
    assert_int_equal(st, 101);
    free(mc_ws_call(fd, "{\"v\":2,\"type\":\"subscribe\",\"id\":5,\"rate\":60}", 5, NULL));
    double t0 = wall_ms();
    char *m = mc_ws_call(
        fd, "{\"v\":2,\"type\":\"set_control\",\"id\":6,\"control\":\"throttle\",\"translation\":[0.1,0,0]}",
        6, NULL);
    double t1 = wall_ms();
    assert_non_null(m);
    assert_non_null(strstr(m, "\"type\":\"reply\""));
    free(m);
    bool shown = false;
    for (int i = 0; i < 50 && !shown; i++) {
        bool bin = false;
        size_t len = 0;
        m = mc_ws_recv(fd, &bin, &len, 5000);
        assert_non_null(m);
        uint32_t input = 0;
        if (bin && len >= 64) memcpy(&input, m + 56, 4);
        shown = bin && len >= 64 && input == 6;
        free(m);
    }
    assert_true(shown);
    close(fd);
    assert_int_equal(kill(pid, SIGTERM), 0);
    assert_int_equal(waitpid(pid, &st, 0), pid);
    assert_true(WIFEXITED(st) && WEXITSTATUS(st) == 0);
    size_t n;
    char *t = tu_read_file(path, &n);
    assert_non_null(t);
    double req = -1, frame = -1;
    for (char *l = t; l && *l; l = strchr(l, '\n') ? strchr(l, '\n') + 1 : NULL) {
        double ms;
        char type[32];
        long long id;
        if (sscanf(l, "request %lf %31s %lld", &ms, type, &id) == 3 && strcmp(type, "set_control") == 0 &&
            id == 6)
            req = ms;
        else if (sscanf(l, "frame %lf %lld", &ms, &id) == 2 && id == 6 && frame < 0)
            frame = ms;
    }
    free(t);
    assert_true(req >= t0 - 1 && req <= t1 + 1);
    assert_true(frame >= req && frame <= t1 + 5000);
}

/* GET /geometry/N: the document's geometry frame, byte for byte the one the socket sends, under
 * the same rules as every request (the cookie, our Host); 404 for anything but a document's
 * index.  A greeting with "&geometry=http" leaves the frame out of the socket. */
static void test_geometry_over_http(void **state) {
    (void)state;
    int st;
    int fd = mc_ws_open_at(port, "/?hello=1", host, origin, cookie, &st);
    assert_int_equal(st, 101);
    bool bin = false;
    size_t len = 0;
    char *frame = NULL;
    for (int i = 0; i < 4; i++) {
        free(frame);
        frame = mc_ws_recv(fd, &bin, &len, 10000);
        assert_non_null(frame);
    }
    assert_true(bin); /* welcome, doc, source, then the geometry frame */
    close(fd);
    char head[4096], h[300];
    snprintf(h, sizeof h, "Cookie: %s\r\n", cookie);
    assert_int_equal(mc_get(port, "/geometry/0", host, NULL, head, sizeof head), 403);
    assert_int_equal(mc_get(port, "/geometry/0", "evil.example:80", h, head, sizeof head), 403);
    static const char *const bad[] = {"/geometry/1",  "/geometry/",   "/geometry/00",
                                      "/geometry/0x", "/geometry/-1", "/geometry/99999999999999999999"};
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++)
        assert_int_equal(mc_get(port, bad[i], host, h, head, sizeof head), 404);
    int c = mc_connect(port);
    assert_true(c >= 0);
    char req[600];
    snprintf(req, sizeof req, "GET /geometry/0 HTTP/1.1\r\nHost: %s\r\n%sConnection: close\r\n\r\n", host, h);
    assert_true(mc_write(c, req, strlen(req)));
    assert_int_equal(mc_read_head(c, head, sizeof head), 200);
    assert_non_null(strcasestr(head, "content-type: application/octet-stream"));
    assert_non_null(strcasestr(head, "x-content-type-options: nosniff"));
    const char *cl = strcasestr(head, "content-length:");
    assert_non_null(cl);
    assert_int_equal(strtoul(cl + 15, NULL, 10), len);
    char *body = malloc(len);
    assert_non_null(body);
    assert_true(mc_read(c, body, len, 10000));
    assert_memory_equal(body, frame, len);
    free(body);
    close(c);
    free(frame);
    /* The page's greeting: welcome, doc, source and then no geometry frame (the drive next). */
    fd = mc_ws_open_at(port, "/?hello=1&geometry=http", host, origin, cookie, &st);
    assert_int_equal(st, 101);
    for (int i = 0; i < 4; i++) {
        char *m = mc_ws_recv(fd, &bin, NULL, 10000);
        assert_non_null(m);
        assert_false(bin);
        if (i == 3) assert_non_null(strstr(m, "\"type\":\"drive\""));
        free(m);
    }
    close(fd);
}

/* GET path with these headers: its 200 body (malloc'd, *len bytes), sent no-store. */
static char *get_body(const char *path, const char *headers, size_t *len) {
    int c = mc_connect(port);
    assert_true(c >= 0);
    char req[600], head[4096];
    snprintf(req, sizeof req, "GET %s HTTP/1.1\r\nHost: %s\r\n%sConnection: close\r\n\r\n", path, host,
             headers);
    assert_true(mc_write(c, req, strlen(req)));
    assert_int_equal(mc_read_head(c, head, sizeof head), 200);
    assert_non_null(strcasestr(head, "cache-control: no-store"));
    const char *cl = strcasestr(head, "content-length:");
    assert_non_null(cl);
    *len = strtoul(cl + 15, NULL, 10);
    assert_true(*len >= 64);
    char *body = malloc(*len);
    assert_non_null(body);
    assert_true(mc_read(c, body, *len, 10000));
    close(c);
    return body;
}

/* The geometry key a doc message names (its geometry's "revision"); -1 if none. */
static long named_key(const char *m) {
    const char *g = strstr(m, "\"geometry\":{");
    const char *r = g ? strstr(g, "\"revision\":") : NULL;
    return r ? strtol(r + 11, NULL, 10) : -1;
}

/* After a reload: the doc message's key and the geometry frame that follows it on the socket
 * (malloc'd, *len bytes); the frame NULL if none came before the drive's message. */
static char *reloaded(int fd, int id, long *key, size_t *len) {
    char req[80];
    snprintf(req, sizeof req, "{\"type\":\"reload\",\"id\":%d,\"doc\":0}", id);
    char *ok = mc_ws_call(fd, req, id, NULL);
    assert_non_null(ok);
    assert_non_null(strstr(ok, "\"ok\":true"));
    free(ok);
    *key = -1;
    for (int i = 0; i < 16; i++) {
        bool bin = false;
        char *m = mc_ws_recv(fd, &bin, len, 10000);
        assert_non_null(m);
        if (bin && *len >= 64 && memcmp(m, "OFMG", 4) == 0) return m;
        bool drive = !bin && strstr(m, "\"type\":\"drive\"");
        if (!bin && strstr(m, "\"type\":\"doc\"")) *key = named_key(m);
        free(m);
        if (drive) return NULL; /* the reload's last message */
    }
    fail_msg("no geometry frame and no drive message after the reload");
    return NULL;
}

/* A file changed on disk in one polygon's material only (the vertices as they were), reloaded:
 * the page's socket (its geometry fetched) is sent the new frame, its key the one the doc
 * message names, and GET /geometry/0 answers that frame, not the one it answered before. */
static void test_geometry_after_reload(void **state) {
    (void)state;
    int st;
    int fd = mc_ws_open_at(port, "/?hello=1&geometry=http", host, origin, cookie, &st);
    assert_int_equal(st, 101);
    long key = -1;
    for (int i = 0; i < 4; i++) {
        bool bin = false;
        char *m = mc_ws_recv(fd, &bin, NULL, 10000);
        assert_non_null(m);
        assert_false(bin);
        if (strstr(m, "\"type\":\"doc\"")) key = named_key(m);
        free(m);
    }
    assert_true(key > 0);
    char h[300];
    snprintf(h, sizeof h, "Cookie: %s\r\n", cookie);
    size_t was_len = 0;
    char *was = get_body("/geometry/0", h, &was_len);
    uint32_t w;
    memcpy(&w, was + 12, 4);
    assert_int_equal(w, key);
    size_t n;
    char *text = tu_read_file(file, &n);
    char *at = strstr(text, "setmaterial jet_surfaces\n");
    assert_non_null(at);
    memcpy(at, "setmaterial jet_airframe\n", 25); /* as long: the same bytes but one word */
    tcli_write(file, text, n);
    size_t len = 0;
    long now = -1;
    char *frame = reloaded(fd, 91, &now, &len);
    assert_non_null(frame);
    memcpy(&w, frame + 12, 4);
    assert_true(now > key);
    assert_int_equal(w, now);
    assert_true(len != was_len || memcmp(frame, was, len) != 0);
    size_t got_len = 0;
    char *got = get_body("/geometry/0", h, &got_len);
    assert_int_equal(got_len, len);
    assert_memory_equal(got, frame, len);
    free(got);
    free(frame);
    /* The file as it was (test_sigterm checks it): the first frame's bytes but for its key. */
    char *orig = tu_read_file("examples/jet.off", &n);
    tcli_write(file, orig, n);
    free(orig);
    frame = reloaded(fd, 92, &key, &len);
    assert_non_null(frame);
    assert_int_equal(len, was_len);
    memcpy(&w, frame + 12, 4);
    assert_int_equal(w, key);
    assert_true(key > now);
    assert_memory_equal(frame, was, 12);
    assert_memory_equal(frame + 16, was + 16, len - 16);
    free(frame);
    free(was);
    free(text);
    close(fd);
}

/* SIGTERM: a clean stop, exit status 0. */
static void test_sigterm(void **state) {
    (void)state;
    assert_int_equal(kill(server_pid, SIGTERM), 0);
    int status = 0;
    assert_int_equal(waitpid(server_pid, &status, 0), server_pid);
    server_pid = 0;
    assert_true(WIFEXITED(status));
    assert_int_equal(WEXITSTATUS(status), 0);
    /* The file was not touched by any of the above. */
    size_t n1, n2;
    char *a = tu_read_file(file, &n1), *b = tu_read_file("examples/jet.off", &n2);
    assert_int_equal(n1, n2);
    assert_memory_equal(a, b, n1);
    free(a);
    free(b);
}

/* Usage errors and unreadable files: exit status 2 with a message that says what is wrong. */
static void test_usage(void **state) {
    (void)state;
    char *out, *err;
    static const char *const none[] = {"mover", "--no-open", NULL};
    assert_int_equal(tcli_run(NULL, &out, &err, none), 2);
    assert_string_equal(err, "offc mover: no files; try 'offc mover --help'\n");
    free(out), free(err);
    static const char *const bad_port[] = {"mover", "--no-open", "--port", "70000", "examples/jet.off", NULL};
    assert_int_equal(tcli_run(NULL, &out, &err, bad_port), 2);
    assert_string_equal(err, "offc mover: --port '70000': a port is a whole number from 0 to 65535\n");
    assert_string_equal(out, "");
    free(out), free(err);
    static const char *const missing[] = {"mover", "--no-open", "/nonexistent/x.off", NULL};
    assert_int_equal(tcli_run(NULL, &out, &err, missing), 2);
    assert_string_equal(err, "offc: error: cannot open '/nonexistent/x.off': No such file or directory\n");
    assert_string_equal(out, "");
    free(out), free(err);
    static const char *const unknown[] = {"mover", "--open", "examples/jet.off", NULL};
    assert_int_equal(tcli_run(NULL, &out, &err, unknown), 2);
    assert_string_equal(err, "offc mover: unknown option '--open'; try 'offc mover --help'\n");
    free(out), free(err);
}

int main(int argc, char **argv) {
    (void)argc;
    tcli_init(argv[0], "offc-mover-server");
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_http_needs_token),
        cmocka_unit_test(test_http_host),
        cmocka_unit_test(test_many_sessions_cookies),
        cmocka_unit_test(test_websocket_refusals),
        cmocka_unit_test(test_bad_messages_keep_connection),
        cmocka_unit_test(test_vanish_mid_message),
        cmocka_unit_test(test_two_clients),
        cmocka_unit_test(test_greeted),
        cmocka_unit_test(test_geometry_over_http),
        cmocka_unit_test(test_geometry_after_reload),
        cmocka_unit_test(test_times),
        cmocka_unit_test(test_sigterm),
        cmocka_unit_test(test_usage),
    };
    return cmocka_run_group_tests(tests, start, stop);
}
