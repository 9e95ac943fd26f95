#!/bin/sh
# check_layers.sh - the include-boundary check (make layers-check, part of make check).
#
#   tests/check_layers.sh FOLDER=SEES...
#
# Each argument names a room (a folder of C files) and the folders it may include from, as the
# Makefile's SEES_* table gives them: "grammar=include common lang gen".  An entry may be one
# header of another room ("cli=include mover/mover.h"); "gen" is the generated parser's folder
# (parser.h, lexer.h); "include" is include/npsoff/, the public headers.  A room always sees
# itself.  Every #include of every tracked .c, .h, .l and .y file is resolved as the compiler
# resolves it (beside the file first, then the room's folders; '../' paths too) and must land
# in the file's own folder or one its room sees.  A tracked C file in a folder the table does
# not name fails too, so a new room joins the table with its first file.
set -u
cd "$(dirname "$0")/.." || exit 2
if [ $# -eq 0 ]; then
    echo "usage: tests/check_layers.sh FOLDER=SEES..." >&2
    exit 2
fi

files=$(git ls-files -- '*.c' '*.h' '*.l' '*.y' 2>/dev/null)
[ -n "$files" ] || files=$(find . -name node_modules -prune -o -name 'build*' -prune -o -name '*.[chly]' -print |
    sed 's|^\./||')

printf '%s\n' "$files" | awk -v specs="$(printf '%s\n' "$@")" '
# "a/b/../c" -> "a/c"; "" when the path climbs out of the tree.
function norm(p,    n, parts, out, k, i) {
    n = split(p, parts, "/")
    k = 0
    for (i = 1; i <= n; i++) {
        if (parts[i] == "" || parts[i] == ".") continue
        if (parts[i] == "..") { if (k == 0) return ""; k--; continue }
        out[++k] = parts[i]
    }
    p = ""
    for (i = 1; i <= k; i++) p = p (i > 1 ? "/" : "") out[i]
    return p
}
function dirof(p) { return p ~ /\// ? substr(p, 1, match(p, /\/[^\/]*$/) - 1) : "." }
function roomof(d) { return d == "include" || d ~ /^include\// ? "include" : d }
# Where NAME resolves when searched in folder F ("gen": the generated headers), or "".
function search(f, name,    p) {
    if (f == "gen") return (name == "parser.h" || name == "lexer.h") ? "gen/" name : ""
    p = norm(f "/" name)
    return (p in tracked) ? p : ""
}
BEGIN {
    n = split(specs, lines, "\n")
    for (i = 1; i <= n; i++) {
        if (lines[i] == "") continue
        eq = index(lines[i], "=")
        sees[substr(lines[i], 1, eq - 1)] = substr(lines[i], eq + 1)
        rooms++
    }
}
{ tracked[$0] = 1; order[++nfiles] = $0; folders[dirof($0)] = 1 }
END {
    bad = 0
    for (fi = 1; fi <= nfiles; fi++) {
        f = order[fi]
        dir = dirof(f)
        room = roomof(dir)
        if (!(dir in sees)) {
            printf "layers-check: %s: folder %s/ is no room of the table (give it a SEES_ line in the Makefile)\n", f, dir
            bad = 1
            continue
        }
        na = split(sees[dir], allowed, " ")
        num = 0
        while ((getline line < f) > 0) {
            num++
            if (line !~ /^[ \t]*#[ \t]*include[ \t]*["<]/) continue
            quoted = line ~ /^[ \t]*#[ \t]*include[ \t]*"/
            name = line
            sub(/^[ \t]*#[ \t]*include[ \t]*["<]/, "", name)
            sub(/[">].*$/, "", name)
            checked++
            target = ""
            # Beside the file (quoted includes), then the folders of the room, then any other
            # folder, so that an include the room may not make is named where it lands.
            if (quoted) target = search(dir, name)
            for (i = 1; target == "" && i <= na; i++) {
                a = allowed[i]
                if (a ~ /\.h$/) { if (search(dirof(a), name) == a) target = a }
                else target = search(a, name)
            }
            if (target == "") target = search("include", name)
            for (d in folders) if (target == "") target = search(d, name)
            if (target == "" && (name == "parser.h" || name == "lexer.h")) target = "gen/" name
            if (target == "") continue # a system or library header
            troom = roomof(dirof(target))
            ok = troom == room
            for (i = 1; !ok && i <= na; i++) ok = allowed[i] == troom || allowed[i] == target
            if (!ok) {
                printf "layers-check: %s:%d includes \"%s\" (%s, in %s/), which %s/ may not see (it sees: %s)\n", \
                    f, num, name, target, troom, room, sees[dir]
                bad = 1
            }
        }
        close(f)
    }
    if (bad) {
        print "layers-check: includes cross the lines between rooms (SEES_* in the Makefile, docs/architecture.md)"
        exit 1
    }
    printf "layers-check: ok (%d includes in %d files, %d rooms)\n", checked, nfiles, rooms
}'
