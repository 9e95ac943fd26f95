#!/usr/bin/env bash
# check_outputs.sh - run the commands that README.md and docs/offc.1 show, and fail when what
# offc prints is not what the page says it prints.
#
#   tests/check_outputs.sh [--update] [OFFC]     OFFC: the driver to run (default build/offc)
#
# README.md.  Every ```console block is checked, in the order of the page, in one scratch
# folder that holds copies of examples/ and tests/golden/ (so a command may write files, and
# a later block may use them):
#   - a line starting with "$ " is a command, run by bash in the scratch folder with the
#     driver first on PATH as `offc`; a command line ending in "\" goes on to the next line;
#   - the lines after a command, up to the next "$ " line or the end of the block, are what
#     it prints: standard output and standard error together, in the order a terminal shows
#     them (both line-buffered).  The exit status is not compared;
#   - a line that is exactly "..." stands for any number of lines (none too): the shown runs
#     of lines must appear in that order, each run whole, and a block that does not start
#     (end) with "..." must match from the first (to the last) line;
#   - "$ cat NAME" where NAME does not exist yet writes the lines shown as NAME first, so a
#     file the page shows, such as crate.off, is made from the page itself.
# Other blocks (```sh, ```json, ```c, plain ```) are not run.
#
# docs/offc.1.  Every .EX/.EE display of the EXAMPLES section is run the same way, in a
# scratch folder of its own; there each line is a command (a line ending in "\e" or "|" goes on
# to the next), troff escapes undone, and each must exit with status 0.  And the page must cover every
# command `offc --help` lists: in SYNOPSIS (".B offc NAME"), in COMMANDS (".B NAME" under
# ".TP"), and in an ".SS Options of offc NAME" subsection that mentions every --option that
# `offc help NAME` lists.
#
# --update (or OUTPUTS_UPDATE=1) rewrites README.md's shown outputs from what offc prints now,
# for blocks without "..."; a block with "..." that no longer matches is reported, to be edited
# by hand.  Review every changed line with `git diff README.md` before committing: the point of
# the page is that a person has read what it shows.
#
# Exit status 0 when every block matches, 1 when one does not (each is named with its line),
# 2 on misuse.  Run by `make check` (target docs-outputs; `make docs-outputs-update` rewrites).

set -uo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
update=${OUTPUTS_UPDATE:-}
offc=""
for arg in "$@"; do
    case $arg in
    --update) update=1 ;;
    -*)
        echo "usage: $0 [--update] [OFFC]" >&2
        exit 2
        ;;
    *) offc=$arg ;;
    esac
done
offc=${offc:-$root/build/offc}
[[ $offc == /* ]] || offc=$PWD/$offc
if [[ ! -x $offc ]]; then
    echo "check_outputs: no driver at $offc (run make first)" >&2
    exit 2
fi
readme=$root/README.md
manpage=$root/docs/offc.1
for f in "$readme" "$manpage"; do
    if [[ ! -f $f ]]; then
        echo "check_outputs: missing file: $f" >&2
        exit 2
    fi
done

work=$(mktemp -d "${TMPDIR:-/tmp}/offc-outputs-XXXXXX")
trap 'rm -rf "$work"' EXIT
bindir=$work/bin
mkdir -p "$bindir"
ln -s "$offc" "$bindir/offc"

failures=0
checked=0
fail() {
    echo "check_outputs: $*" >&2
    failures=$((failures + 1))
}

# A scratch folder with copies (not links: --in-place must not reach the repository) of what
# the pages name.
new_scratch() {
    local dir=$work/$1
    mkdir -p "$dir/tests"
    cp -R "$root/examples" "$dir/examples"
    cp -R "$root/tests/golden" "$dir/tests/golden"
    echo "$dir"
}

# Runs one command in folder $1 and leaves what it printed in file $3 and its status in $4.
run_command() {
    local dir=$1 cmd=$2 out=$3 status=$4
    (
        cd "$dir" || exit 127
        export PATH="$bindir:$PATH" LC_ALL=C NO_COLOR=1 COLUMNS=100
        unset UDUNITS2_XML_PATH
        # stdbuf makes standard output line-buffered, as on a terminal, so it interleaves
        # with standard error (offc makes that line-buffered itself) the way a reader sees.
        stdbuf -oL bash -o pipefail -c "$cmd" </dev/null
    ) >"$out" 2>&1
    echo $? >"$status"
}

# Whether the lines of file $2 are those of file $1, where a line "..." in $1 stands for any
# number of lines.
matches() {
    awk -v want="$1" -v got="$2" '
        BEGIN {
            n = 0; while ((getline line < got) > 0) g[++n] = line
            m = 0; while ((getline line < want) > 0) w[++m] = line
            if (m == 0) exit (n == 0 ? 0 : 1)
            open_start = (w[1] == "..."); open_end = (w[m] == "...")
            s = 0; fresh = 1   # the runs of shown lines between "..." lines
            for (i = 1; i <= m; i++) {
                if (w[i] == "...") { fresh = 1; continue }
                if (fresh) { s++; len[s] = 0; fresh = 0 }
                run[s, ++len[s]] = w[i]
            }
            pos = 1
            for (k = 1; k <= s; k++) {
                lo = pos; hi = n - len[k] + 1
                if (k == 1 && !open_start && hi > 1) hi = 1           # from the first line
                if (k == s && !open_end && lo < n - len[k] + 1) lo = n - len[k] + 1   # to the last
                found = 0
                for (p = lo; p <= hi && !found; p++) {
                    ok = 1
                    for (j = 1; j <= len[k] && ok; j++) if (g[p + j - 1] != run[k, j]) ok = 0
                    if (ok) { found = 1; pos = p + len[k] }
                }
                if (!found) exit 1
            }
            exit 0
        }'
}

# ---- README.md -----------------------------------------------------------------------------

# Splits README.md into steps: for step N, $work/readme/N.cmd (the command), N.want (the lines
# shown after it) and N.meta ("LINE FIRST LAST": the command's line and the line range of its
# output; LAST < FIRST when it shows none).
split_readme() {
    mkdir -p "$work/readme"
    awk -v dir="$work/readme" '
        function close_step() {
            if (step) { printf "%d %d %d\n", cmdline, first, NR - 1 > (dir "/" step ".meta"); close(dir "/" step ".meta") }
        }
        /^```console[[:space:]]*$/ && !inblock { inblock = 1; step_open = 0; next }
        /^```/ && inblock {
            if (step_open) { printf "%d %d %d\n", cmdline, first, NR - 1 > (dir "/" step ".meta"); close(dir "/" step ".meta") }
            inblock = 0; step_open = 0; next
        }
        !inblock { next }
        cont {
            cmd = cmd "\n" $0
            if ($0 !~ /\\$/) { cont = 0; printf "%s\n", cmd > (dir "/" step ".cmd"); close(dir "/" step ".cmd"); first = NR + 1 }
            next
        }
        /^\$ / {
            if (step_open) { printf "%d %d %d\n", cmdline, first, NR - 1 > (dir "/" step ".meta"); close(dir "/" step ".meta") }
            step++; step_open = 1; cmdline = NR
            printf "" > (dir "/" step ".want"); close(dir "/" step ".want")
            cmd = substr($0, 3)
            if (cmd ~ /\\$/) { cont = 1; next }
            printf "%s\n", cmd > (dir "/" step ".cmd"); close(dir "/" step ".cmd")
            first = NR + 1
            next
        }
        step_open { print >> (dir "/" step ".want"); close(dir "/" step ".want") }
        END { if (inblock) { print "unclosed console block" > "/dev/stderr"; exit 1 } print step + 0 }
    ' "$readme"
}

check_readme() {
    local nsteps scratch i cmd line first last status
    nsteps=$(split_readme) || {
        fail "README.md: cannot read its console blocks"
        return
    }
    if ((nsteps == 0)); then
        fail "README.md: no console blocks found: has the convention changed?"
        return
    fi
    scratch=$(new_scratch readme-run)
    : >"$work/readme/replacements"
    for ((i = 1; i <= nsteps; i++)); do
        cmd=$(cat "$work/readme/$i.cmd")
        read -r line first last <"$work/readme/$i.meta"
        local want=$work/readme/$i.want got=$work/readme/$i.got
        # "$ cat NAME" of a file the page is showing for the first time: make it from the page.
        if [[ $cmd =~ ^cat\ ([A-Za-z0-9_./-]+)$ ]] && [[ ! -e $scratch/${BASH_REMATCH[1]} ]]; then
            if grep -qx '\.\.\.' "$want"; then
                fail "README.md:$line: '$cmd' shows a file with '...' in it; it cannot be made from the page"
                continue
            fi
            mkdir -p "$(dirname "$scratch/${BASH_REMATCH[1]}")"
            cp "$want" "$scratch/${BASH_REMATCH[1]}"
        fi
        run_command "$scratch" "$cmd" "$got" "$work/readme/$i.status"
        checked=$((checked + 1))
        if matches "$want" "$got"; then continue; fi
        status=$(cat "$work/readme/$i.status")
        if [[ -n $update ]] && ! grep -qx '\.\.\.' "$want"; then
            echo "$i $first $last" >>"$work/readme/replacements"
            echo "check_outputs: README.md:$line: '${cmd%%$'\n'*}': output refreshed (exit status $status)" >&2
            continue
        fi
        fail "README.md:$line: the output of '${cmd%%$'\n'*}' differs from the page (exit status $status):"
        if grep -qx '\.\.\.' "$want"; then
            {
                echo "--- shown (with '...' elisions), README.md lines $first-$last"
                cat "$want"
                echo "--- printed now"
                cat "$got"
            } >&2
        else
            diff -u --label "README.md lines $first-$last (shown)" --label "printed now" "$want" "$got" >&2
        fi
    done
    if [[ -n $update && -s $work/readme/replacements ]]; then
        # One pass over the page: each replaced range gives way to what was printed.
        awk -v dir="$work/readme" '
            FNR == NR { step[$2] = $1; last[$2] = $3; next }
            (FNR in step) {
                f = dir "/" step[FNR] ".got"
                while ((getline l < f) > 0) print l
                close(f)
                skip = last[FNR]
                if (skip < FNR) print   # nothing was shown: insert, keep this line
                next
            }
            skip >= FNR { next }
            { print }
        ' "$work/readme/replacements" "$readme" >"$work/README.new" && cp "$work/README.new" "$readme"
        echo "check_outputs: README.md rewritten; review it with git diff" >&2
    fi
}

# ---- docs/offc.1 -------------------------------------------------------------------------

# The man page's text with the escapes its examples use undone.
unroff() {
    sed -e 's/\\-/-/g' -e 's/\\(aq/'"'"'/g' -e 's/\\(dq/"/g' -e 's/\\e/\\/g' -e 's/\\&//g' \
        -e 's/\\fB//g' -e 's/\\fI//g' -e 's/\\fR//g' -e 's/\\fP//g'
}

check_man_examples() {
    local scratch cmds n=0 line cmd status
    scratch=$(new_scratch man-run)
    # "LINE<TAB>command" for each command of an EXAMPLES display, continuations joined.
    cmds=$(awk '
        /^\.SH / { examples = ($0 ~ /^\.SH EXAMPLES/); next }
        !examples { next }
        /^\.EX/ { inex = 1; next }
        /^\.EE/ { inex = 0; next }
        !inex { next }
        {
            if (cmd == "") start = NR
            cmd = cmd $0
            if (cmd ~ /\\e$/) { sub(/\\e$/, "", cmd); cmd = cmd " "; next }
            if (cmd ~ /\|[[:space:]]*$/) { cmd = cmd " "; next }   # a pipe goes on too
            printf "%d\t%s\n", start, cmd
            cmd = ""
        }' "$manpage" | unroff)
    if [[ -z $cmds ]]; then
        fail "docs/offc.1: no EXAMPLES displays found: has the page's layout changed?"
        return
    fi
    while IFS=$'\t' read -r line cmd; do
        n=$((n + 1))
        run_command "$scratch" "$cmd" "$work/man-$n.got" "$work/man-$n.status"
        checked=$((checked + 1))
        status=$(cat "$work/man-$n.status")
        if [[ $status != 0 ]]; then
            fail "docs/offc.1:$line: example '$cmd' exits with status $status:"
            sed 's/^/    /' "$work/man-$n.got" | head -n 20 >&2
        fi
    done <<<"$cmds"
}

check_man_commands() {
    local names name section opts opt
    names=$("$offc" --help | awk '/^Commands:/ { on = 1; next } on && /^   [a-z]/ { print $1 } on && /^$/ { on = 0 }')
    if [[ -z $names ]]; then
        fail "offc --help lists no commands: has its layout changed?"
        return
    fi
    local synopsis commands
    synopsis=$(awk '/^\.SH SYNOPSIS/ { on = 1; next } /^\.SH / { on = 0 } on' "$manpage")
    commands=$(awk '/^\.SH COMMANDS/ { on = 1; next } /^\.SH / { on = 0 } on' "$manpage")
    for name in $names; do
        checked=$((checked + 1))
        grep -qx "\.B offc $name" <<<"$synopsis" || fail "docs/offc.1: SYNOPSIS has no '.B offc $name'"
        grep -A1 -x '\.TP' <<<"$commands" | grep -qx "\.B $name" ||
            fail "docs/offc.1: COMMANDS has no '.TP' entry '.B $name'"
        section=$(awk -v h=".SS Options of offc $name" '$0 == h { on = 1; next } /^\.S[HS] / { on = 0 } on' "$manpage" | unroff)
        if [[ -z $section ]]; then
            fail "docs/offc.1: no '.SS Options of offc $name' subsection"
            continue
        fi
        opts=$("$offc" help "$name" | awk '/^Options:/ { on = 1; next } on && /^[^ ]/ { on = 0 } on' |
            grep -o -- '--[a-z][a-z-]*' | sort -u)
        for opt in $opts; do
            [[ $opt == --help ]] && continue
            grep -qF -- "$opt" <<<"$section" ||
                fail "docs/offc.1: 'offc help $name' lists $opt, but 'Options of offc $name' does not"
        done
    done
}

check_readme
check_man_examples
check_man_commands

if ((failures > 0)); then
    echo "check_outputs: $failures problem(s) in $checked checks: the pages do not show what offc does" >&2
    echo "check_outputs: fix the page or the code; 'make docs-outputs-update' refreshes README.md's outputs" >&2
    exit 1
fi
echo "check_outputs: ok ($checked checks of README.md and docs/offc.1)"
