/* render.c - print a lint run's diagnostics as GCC-style text, JSON or SARIF. */
#include "render.h"

#include <inttypes.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "npsoff/npsoff.h"

static npsoff_severity shown_severity(const cli_render *r, const npsoff_diag *d) {
    return r->options.werror && d->severity == NPSOFF_SEV_WARNING ? NPSOFF_SEV_ERROR : d->severity;
}

static const char *plural(uint64_t n) { return n == 1 ? "" : "s"; }

/* ---- JSON strings, shared by JSON and SARIF ---- */

/* Length of the valid UTF-8 sequence at s, or 0 when s does not start one.  Overlong forms,
 * surrogates and code points past U+10FFFF are invalid (RFC 3629).  A NUL fails every check,
 * so nothing past the end of the string is read. */
static size_t utf8_length(const unsigned char *s) {
    unsigned char lo = 0x80, hi = 0xBF;
    size_t n;
    if (s[0] < 0x80) return 1;
    if (s[0] >= 0xC2 && s[0] <= 0xDF)
        n = 2;
    else if (s[0] >= 0xE0 && s[0] <= 0xEF) {
        n = 3;
        if (s[0] == 0xE0) lo = 0xA0;
        if (s[0] == 0xED) hi = 0x9F;
    } else if (s[0] >= 0xF0 && s[0] <= 0xF4) {
        n = 4;
        if (s[0] == 0xF0) lo = 0x90;
        if (s[0] == 0xF4) hi = 0x8F;
    } else
        return 0;
    if (s[1] < lo || s[1] > hi) return 0;
    for (size_t i = 2; i < n; i++)
        if (s[i] < 0x80 || s[i] > 0xBF) return 0;
    return n;
}

/* The inside of a JSON string.  Messages quote bytes from hostile files, so anything that is
 * not UTF-8 becomes U+FFFD rather than making the whole document invalid. */
static void json_escape(FILE *f, const char *s) {
    const unsigned char *p = (const unsigned char *)s;
    while (*p) {
        size_t n = utf8_length(p);
        if (n == 0) {
            fputs("\\uFFFD", f);
            p++;
        } else if (n > 1) {
            fwrite(p, 1, n, f);
            p += n;
        } else {
            unsigned char c = *p++;
            if (c == '"')
                fputs("\\\"", f);
            else if (c == '\\')
                fputs("\\\\", f);
            else if (c == '\n')
                fputs("\\n", f);
            else if (c == '\t')
                fputs("\\t", f);
            else if (c < 0x20)
                fprintf(f, "\\u%04X", c);
            else
                putc(c, f);
        }
    }
}

void cli_json_string(FILE *f, const char *s) {
    putc('"', f);
    json_escape(f, s);
    putc('"', f);
}

void cli_json_number(FILE *f, double v) {
    if (v != v || v - v != 0) { /* JSON has no NaN or infinity */
        fputs("null", f);
        return;
    }
    /* The shortest of %.15g, %.16g, %.17g that reads back to the same double. */
    char buf[32];
    npsoff_format_number_g(v, buf);
    fputs(buf, f);
}

/* The message as every format shows it: the hint joins it after "; ". */
static void json_message(FILE *f, const npsoff_diag *d) {
    putc('"', f);
    json_escape(f, d->message);
    if (d->hint) {
        fputs("; ", f);
        json_escape(f, d->hint);
    }
    putc('"', f);
}

/* ---- text: source lines ---- */

/* The lines of one file that its diagnostics point at.  Only those lines are indexed, in one
 * pass, so memory follows the number of diagnostics rather than the size of the file. */
typedef struct src_line {
    uint32_t line;
    uint64_t offset, len; /* len excludes the newline (and the '\r' of a CRLF) */
} src_line;

typedef struct source {
    const char *path;
    const unsigned char *mem; /* the bytes, when they exist only in memory */
    size_t mem_size;
    FILE *fp;        /* otherwise the file, read back on demand */
    src_line *lines; /* sorted by line */
    size_t nlines;
    bool indexed;
} source;

typedef struct line_scan {
    source *src;
    const uint32_t *want; /* sorted, distinct line numbers */
    size_t nwant, next;
    uint32_t line; /* the line being read and where it starts */
    uint64_t start;
    bool cr; /* the last byte of the previous chunk was '\r' */
} line_scan;

static void scan_line_end(line_scan *sc, uint64_t end, bool cr) {
    if (sc->want[sc->next] == sc->line) {
        uint64_t len = end - sc->start;
        if (cr && len > 0) len--;
        sc->src->lines[sc->src->nlines++] = (src_line){sc->line, sc->start, len};
        sc->next++;
    }
    sc->line++;
    sc->start = end + 1;
}

static void scan_chunk(line_scan *sc, const unsigned char *p, size_t n, uint64_t base) {
    size_t i = 0;
    const unsigned char *nl;
    while (sc->next < sc->nwant && i < n && (nl = memchr(p + i, '\n', n - i)) != NULL) {
        size_t at = (size_t)(nl - p);
        scan_line_end(sc, base + at, at > 0 ? p[at - 1] == '\r' : sc->cr);
        i = at + 1;
    }
    if (n > 0) sc->cr = p[n - 1] == '\r';
}

static void scan_text(source *s, line_scan *sc) {
    uint64_t total = 0;
    if (s->mem) {
        scan_chunk(sc, s->mem, s->mem_size, 0);
        total = s->mem_size;
    } else {
        unsigned char buf[16384];
        size_t got;
        s->fp = fopen(s->path, "rb");
        if (!s->fp) return;
        while (sc->next < sc->nwant && (got = fread(buf, 1, sizeof buf, s->fp)) > 0) {
            scan_chunk(sc, buf, got, total);
            total += got;
        }
        if (ferror(s->fp)) return;
    }
    /* The last line has no newline, or is the empty line after the final one. */
    if (sc->next < sc->nwant) scan_line_end(sc, total, false);
}

static int cmp_u32(const void *a, const void *b) {
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return (x > y) - (x < y);
}

/* Built at the first diagnostic that needs a source line.  Failing to allocate or to reopen
 * the file only loses the source lines: the diagnostics themselves still print. */
static void source_index(source *s, const npsoff_diags *sink) {
    uint32_t n = npsoff_diags_count(sink);
    size_t nwant = 0;
    uint32_t *want = malloc(n * sizeof *want);
    s->indexed = true;
    s->lines = malloc(n * sizeof *s->lines);
    if (want && s->lines) {
        for (uint32_t i = 0; i < n; i++) {
            const npsoff_diag *d = npsoff_diags_get(sink, i);
            if (d->span.line && strcmp(d->file, s->path) == 0) want[nwant++] = d->span.line;
        }
        qsort(want, nwant, sizeof *want, cmp_u32);
        size_t k = 0;
        for (size_t i = 0; i < nwant; i++)
            if (k == 0 || want[k - 1] != want[i]) want[k++] = want[i];
        line_scan sc = {s, want, k, 0, 1, 0, false};
        scan_text(s, &sc);
    }
    free(want);
}

static int cmp_line(const void *key, const void *elem) {
    return cmp_u32(key, &((const src_line *)elem)->line);
}

static const src_line *source_find(const source *s, uint32_t line) {
    return s->nlines ? bsearch(&line, s->lines, s->nlines, sizeof *s->lines, cmp_line) : NULL;
}

static size_t source_read(source *s, uint64_t offset, unsigned char *buf, size_t n) {
    if (s->mem) {
        if (offset >= s->mem_size) return 0;
        if (n > s->mem_size - offset) n = (size_t)(s->mem_size - offset);
        memcpy(buf, s->mem + offset, n);
        return n;
    }
    if (!s->fp || offset > LONG_MAX || fseek(s->fp, (long)offset, SEEK_SET) != 0) return 0;
    return fread(buf, 1, n, s->fp);
}

static void source_release(source *s) {
    if (s->fp) fclose(s->fp);
    free(s->lines);
}

/* ---- text ---- */

#define SGR_RESET "\033[m"
#define SGR_BOLD "\033[1m"
#define SGR_CARET "\033[1;32m"
static const char *const severity_sgr[] = {
    [NPSOFF_SEV_NOTE] = "\033[1;36m",
    [NPSOFF_SEV_WARNING] = "\033[1;35m",
    [NPSOFF_SEV_ERROR] = "\033[1;31m",
};

/* Long lines show a window of this many columns, and "..." where it cuts them. */
#define TEXT_WIDTH 160
#define TEXT_WINDOW (TEXT_WIDTH - 6)

static void paint(const cli_render *r, const char *sgr) {
    if (r->options.color) fputs(sgr, stderr);
}

/* Messages can quote bytes from the file; control bytes must not reach the terminal. */
static void put_clean(const char *s) {
    for (const unsigned char *p = (const unsigned char *)s; *p; p++)
        putc(*p < 0x20 || *p == 0x7f ? '?' : *p, stderr);
}

/* "path:line:col: error: message; hint [rule]", the form editors and CI parse. */
static void text_header(const cli_render *r, const npsoff_diag *d) {
    npsoff_severity sev = shown_severity(r, d);
    paint(r, SGR_BOLD);
    if (d->span.line)
        fprintf(stderr, "%s:%" PRIu32 ":%" PRIu32 ":", d->file, d->span.line, d->span.col);
    else
        fprintf(stderr, "%s:", d->file);
    paint(r, SGR_RESET);
    putc(' ', stderr);
    paint(r, severity_sgr[sev]);
    fprintf(stderr, "%s:", npsoff_severity_name(sev));
    paint(r, SGR_RESET);
    putc(' ', stderr);
    put_clean(d->message);
    if (d->hint) {
        fputs("; ", stderr);
        put_clean(d->hint);
    }
    if (!d->attached) fprintf(stderr, " [%s]", npsoff_rule_name(d->rule));
    putc('\n', stderr);
}

/* Columns count bytes, so each byte takes one column: a non-printable byte (or a byte of a
 * UTF-8 sequence) shows as '?' and the caret stays under the right byte. */
static int printable(unsigned char c) { return c == '\t' || (c >= 0x20 && c < 0x7f); }

/* GCC's layout: " %5u | source" then "       | ^~~~" under the span. */
static void text_source(const cli_render *r, source *s, const npsoff_diag *d) {
    const src_line *ln = source_find(s, d->span.line);
    if (!ln) return;
    uint64_t len = ln->len;
    uint64_t col = d->span.col > 1 ? d->span.col - 1 : 0; /* 0-based from here on */
    if (col > len) col = len;                             /* just past the end, at most */
    /* One past the last underlined byte; a span over several lines runs to this line's end. */
    uint64_t end = d->span.end_line > d->span.line ? len : d->span.end_col;
    if (end > len) end = len;
    if (end <= col) end = col + 1;
    uint64_t total = end > len ? end : len;
    uint64_t start = 0, width = total;
    if (total > TEXT_WIDTH) {
        width = TEXT_WINDOW;
        start = col > TEXT_WINDOW / 4 ? col - TEXT_WINDOW / 4 : 0;
        if (start > total - TEXT_WINDOW) start = total - TEXT_WINDOW;
    }
    unsigned char buf[TEXT_WIDTH];
    uint64_t want = width < len - start ? width : len - start;
    size_t got = source_read(s, ln->offset + start, buf, (size_t)want);

    int digits = 1;
    for (uint32_t v = d->span.line; v >= 10; v /= 10)
        digits++;
    int gutter = digits > 5 ? digits : 5;
    fprintf(stderr, " %*" PRIu32 " | %s", gutter, d->span.line, start > 0 ? "..." : "");
    for (size_t i = 0; i < got; i++)
        putc(printable(buf[i]) ? buf[i] : '?', stderr);
    fputs(start + got < len ? "...\n" : "\n", stderr);

    fprintf(stderr, " %*s | %s", gutter, "", start > 0 ? "   " : "");
    /* Tabs are copied so the caret lines up however the terminal expands them. */
    for (uint64_t i = start; i < col; i++)
        putc(i - start < got && buf[i - start] == '\t' ? '\t' : ' ', stderr);
    paint(r, SGR_CARET);
    putc('^', stderr);
    for (uint64_t i = col + 1; i < end && i < start + width; i++)
        putc(i - start < got && buf[i - start] == '\t' ? '\t' : '~', stderr);
    paint(r, SGR_RESET);
    putc('\n', stderr);
}

static void text_file(const cli_render *r, const char *path, const npsoff_diags *sink, const void *data,
                      size_t size) {
    source src = {path, data, size, NULL, NULL, 0, false};
    for (uint32_t i = 0; i < npsoff_diags_count(sink); i++) {
        const npsoff_diag *d = npsoff_diags_get(sink, i);
        text_header(r, d);
        if (d->span.line == 0 || strcmp(d->file, path) != 0) continue;
        if (!src.indexed) source_index(&src, sink);
        text_source(r, &src, d);
    }
    source_release(&src);
    /* Without the summary line (lint -q, convert, ...) the file itself says what the limit
     * held back, with its totals, as the summary would. */
    uint32_t dropped = npsoff_diags_dropped(sink);
    if (r->options.quiet && dropped) {
        uint64_t errors = npsoff_diags_errors(sink), warnings = npsoff_diags_warnings(sink);
        if (r->options.werror) errors += warnings, warnings = 0;
        fprintf(stderr,
                "%s: %" PRIu64 " error%s, %" PRIu64 " warning%s (%" PRIu32 " more diagnostic%s not shown)\n",
                path, errors, plural(errors), warnings, plural(warnings), dropped, plural(dropped));
    }
}

static void text_summary(const cli_render *r) {
    fprintf(stderr, "%" PRIu64 " error%s, %" PRIu64 " warning%s in %" PRIu64 " file%s", r->errors,
            plural(r->errors), r->warnings, plural(r->warnings), r->files, plural(r->files));
    if (r->dropped)
        fprintf(stderr, " (%" PRIu64 " more diagnostic%s not shown)", r->dropped, plural(r->dropped));
    putc('\n', stderr);
}

/* ---- JSON ---- */

static void json_file(cli_render *r, const char *path, const npsoff_diags *sink) {
    if (r->need_comma) putc(',', stdout);
    r->need_comma = true;
    fputs("{\"path\":", stdout);
    cli_json_string(stdout, path);
    fputs(",\"diagnostics\":[", stdout);
    for (uint32_t i = 0; i < npsoff_diags_count(sink); i++) {
        const npsoff_diag *d = npsoff_diags_get(sink, i);
        fprintf(stdout, "%s{\"severity\":\"%s\",\"rule\":", i ? "," : "",
                npsoff_severity_name(shown_severity(r, d)));
        cli_json_string(stdout, npsoff_rule_name(d->rule));
        fprintf(stdout,
                ",\"line\":%" PRIu32 ",\"column\":%" PRIu32 ",\"end_line\":%" PRIu32
                ",\"end_column\":%" PRIu32 ",\"message\":",
                d->span.line, d->span.col, d->span.end_line, d->span.end_col);
        json_message(stdout, d);
        putc('}', stdout);
    }
    fputs("]}", stdout);
}

/* ---- SARIF 2.1.0 ---- */

static void sarif_begin(void) {
    fputs("{\"$schema\":\"https://json.schemastore.org/sarif-2.1.0.json\",\"version\":\"2.1.0\","
          "\"runs\":[{\"tool\":{\"driver\":{\"name\":\"offc\",\"version\":\"" NPSOFF_VERSION_STRING
          "\",\"rules\":[",
          stdout);
    for (int i = 0; i < NPSOFF_RULE_COUNT; i++) {
        npsoff_rule rule = (npsoff_rule)i;
        fputs(i ? ",{\"id\":" : "{\"id\":", stdout);
        cli_json_string(stdout, npsoff_rule_name(rule));
        fputs(",\"shortDescription\":{\"text\":", stdout);
        cli_json_string(stdout, npsoff_rule_summary(rule));
        fprintf(stdout, "},\"defaultConfiguration\":{\"level\":\"%s\"}}",
                npsoff_severity_name(npsoff_rule_severity(rule)));
    }
    fputs("]}},\"results\":[", stdout);
}

static int uri_safe(unsigned char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
           (c != '\0' && strchr("-._~/", c) != NULL);
}

/* artifactLocation.uri must be a URI reference, so the path as given is percent-encoded (a
 * space, a '%' or "<stdin>" would not be valid); an absolute path becomes a file: URI. */
static void sarif_uri(const char *path) {
    if (path[0] == '/') fputs("file://", stdout);
    for (const unsigned char *p = (const unsigned char *)path; *p; p++)
        if (uri_safe(*p))
            putc(*p, stdout);
        else
            fprintf(stdout, "%%%02X", *p);
}

/* SARIF's endColumn is one past the span, where npsoff_span's end_col is its last byte. */
static void sarif_location(const npsoff_diag *d) {
    fputs("\"physicalLocation\":{\"artifactLocation\":{\"uri\":\"", stdout);
    sarif_uri(d->file);
    fputs("\"}", stdout);
    if (d->span.line)
        fprintf(stdout,
                ",\"region\":{\"startLine\":%" PRIu32 ",\"startColumn\":%" PRIu32 ",\"endLine\":%" PRIu32
                ",\"endColumn\":%" PRIu64 "}",
                d->span.line, d->span.col, d->span.end_line, (uint64_t)d->span.end_col + 1);
    putc('}', stdout);
}

/* One result per diagnostic; the notes that follow it become its relatedLocations. */
static void sarif_file(cli_render *r, const npsoff_diags *sink) {
    uint32_t n = npsoff_diags_count(sink);
    for (uint32_t i = 0; i < n;) {
        const npsoff_diag *d = npsoff_diags_get(sink, i++);
        if (r->need_comma) putc(',', stdout);
        r->need_comma = true;
        fputs("{\"ruleId\":", stdout);
        cli_json_string(stdout, npsoff_rule_name(d->rule));
        fprintf(stdout, ",\"ruleIndex\":%d,\"level\":\"%s\",\"message\":{\"text\":", (int)d->rule,
                npsoff_severity_name(shown_severity(r, d)));
        json_message(stdout, d);
        fputs("},\"locations\":[{", stdout);
        sarif_location(d);
        fputs("}]", stdout);
        bool related = false;
        for (; i < n && npsoff_diags_get(sink, i)->attached; i++) {
            const npsoff_diag *note = npsoff_diags_get(sink, i);
            fputs(related ? ",{" : ",\"relatedLocations\":[{", stdout);
            related = true;
            sarif_location(note);
            fputs(",\"message\":{\"text\":", stdout);
            json_message(stdout, note);
            fputs("}}", stdout);
        }
        fputs(related ? "]}" : "}", stdout);
    }
}

/* ---- the run ---- */

void cli_render_begin(cli_render *r, const cli_render_options *options) {
    memset(r, 0, sizeof *r);
    r->options = *options;
    if (options->format == CLI_FORMAT_JSON)
        fputs("{\"files\":[", stdout);
    else if (options->format == CLI_FORMAT_SARIF)
        sarif_begin();
}

void cli_render_file(cli_render *r, const char *path, npsoff_diags *sink, const void *data, size_t size) {
    npsoff_diags_sort(sink);
    uint32_t errors = npsoff_diags_errors(sink), warnings = npsoff_diags_warnings(sink);
    r->files++;
    r->errors += errors + (r->options.werror ? warnings : 0);
    r->warnings += r->options.werror ? 0 : warnings;
    r->dropped += npsoff_diags_dropped(sink);
    switch (r->options.format) {
    case CLI_FORMAT_TEXT: text_file(r, path, sink, data, size); break;
    case CLI_FORMAT_JSON: json_file(r, path, sink); break;
    case CLI_FORMAT_SARIF: sarif_file(r, sink); break;
    }
}

void cli_render_end(cli_render *r) {
    switch (r->options.format) {
    case CLI_FORMAT_TEXT:
        if (!r->options.quiet) text_summary(r);
        break;
    case CLI_FORMAT_JSON:
        fprintf(stdout, "],\"errors\":%" PRIu64 ",\"warnings\":%" PRIu64 "}\n", r->errors, r->warnings);
        break;
    case CLI_FORMAT_SARIF: fputs("]}]}\n", stdout); break;
    }
}
