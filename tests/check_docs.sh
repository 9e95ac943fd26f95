#!/usr/bin/env bash
# check_docs.sh - fail when the written specifications drift from the tables the code uses.
#
#   tests/check_docs.sh [REPO_ROOT]
#
# Checks, against include/npsoff/rules.def and lang/keywords.def:
#   - formats/lint-rules.md has a '## rule-name' section for every rule, in rules.def order,
#     each stating the rule's default severity, and no section for a rule that does not exist;
#   - tests/golden/rules/ has RULE.off for every rule, each naming its rule on line 1, and no
#     file that does not belong to a rule (RULE.off or RULE-variant.off);
#   - formats/npsoff.md mentions every keyword as `keyword`;
# and that every file examples/gen/make_examples.py writes (run in a scratch copy of
# examples/gen) is byte for byte the committed one in examples/ (jet.off once lagged its
# generator by a whole edit).
# Run by 'make check'.  Exit status 0 when all is in step, 1 when something is not, 2 on misuse.

set -euo pipefail

root=${1:-"$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"}

rules_def=$root/include/npsoff/rules.def
keywords_def=$root/lang/keywords.def
lint_md=$root/formats/lint-rules.md
lang_md=$root/formats/npsoff.md
golden=$root/tests/golden/rules

for f in "$rules_def" "$keywords_def" "$lint_md" "$lang_md"; do
    if [[ ! -f $f ]]; then
        echo "check_docs: missing file: $f" >&2
        exit 2
    fi
done
if [[ ! -d $golden ]]; then
    echo "check_docs: missing directory: $golden" >&2
    exit 2
fi

failures=0
fail() {
    echo "check_docs: $*" >&2
    failures=$((failures + 1))
}

# RULE(ID, "kebab-name", SEVERITY, "summary") -> "kebab-name severity" (severity lower-case).
mapfile -t rule_lines < <(
    sed -n 's/^[[:space:]]*RULE([[:space:]]*[A-Z0-9_]*[[:space:]]*,[[:space:]]*"\([a-z0-9-]*\)"[[:space:]]*,[[:space:]]*\([A-Z]*\)[[:space:]]*,.*/\1 \2/p' \
        "$rules_def" | tr '[:upper:]' '[:lower:]'
)
# KEYWORD(ID, "spelling", CLASS) -> spelling.
mapfile -t keywords < <(
    sed -n 's/^[[:space:]]*KEYWORD([[:space:]]*[A-Z0-9_]*[[:space:]]*,[[:space:]]*"\([^"]*\)".*/\1/p' "$keywords_def"
)

# Guard against a change in the .def syntax silently turning every check into a no-op.
n_rule_macros=$(grep -c '^[[:space:]]*RULE(' "$rules_def" || true)
n_kw_macros=$(grep -c '^[[:space:]]*KEYWORD(' "$keywords_def" || true)
if ((${#rule_lines[@]} == 0 || ${#rule_lines[@]} != n_rule_macros)); then
    echo "check_docs: could parse only ${#rule_lines[@]} of $n_rule_macros RULE lines in $rules_def" >&2
    exit 2
fi
if ((${#keywords[@]} == 0 || ${#keywords[@]} != n_kw_macros)); then
    echo "check_docs: could parse only ${#keywords[@]} of $n_kw_macros KEYWORD lines in $keywords_def" >&2
    exit 2
fi

declare -A is_rule=()
rule_names=()
for line in "${rule_lines[@]}"; do
    name=${line% *}
    rule_names+=("$name")
    is_rule[$name]=1
done

# --- lint-rules.md -------------------------------------------------------------------------
# Rule sections are level-2 headings that are a single kebab-case word; other level-2
# headings (such as '## Reading diagnostics') contain spaces or capitals and are not rules.
mapfile -t headings < <(sed -n 's/^## \([a-z0-9][a-z0-9-]*\)[[:space:]]*$/\1/p' "$lint_md")

declare -A heading_count=()
for h in "${headings[@]}"; do
    heading_count[$h]=$((${heading_count[$h]:-0} + 1))
    if [[ -z ${is_rule[$h]:-} ]]; then
        fail "$lint_md: section '## $h' is not a rule in rules.def"
    fi
done

for line in "${rule_lines[@]}"; do
    name=${line% *}
    severity=${line#* }
    count=${heading_count[$name]:-0}
    if ((count == 0)); then
        fail "$lint_md: no '## $name' section for rule '$name'"
        continue
    fi
    if ((count > 1)); then
        fail "$lint_md: $count '## $name' sections for rule '$name'"
    fi
    # The section's text: from its heading to the next heading of level 1 or 2.
    section=$(awk -v h="## $name" '
        $0 == h { on = 1; next }
        on && /^#{1,2} / { exit }
        on { print }' "$lint_md")
    stated=$(printf '%s\n' "$section" |
        sed -n 's/^\*\*Default severity:\*\*[[:space:]]*\([a-z]*\).*/\1/p' | head -n 1)
    if [[ -z $stated ]]; then
        fail "$lint_md: section '## $name' does not state '**Default severity:** $severity'"
    elif [[ $stated != "$severity" ]]; then
        fail "$lint_md: section '## $name' says severity '$stated', rules.def says '$severity'"
    fi
done

# The sections must come in rules.def order (only when each appears once, to keep messages clear).
documented=()
for h in "${headings[@]}"; do
    [[ -n ${is_rule[$h]:-} ]] && documented+=("$h")
done
if [[ "${documented[*]}" != "${rule_names[*]}" ]] && ((${#documented[@]} == ${#rule_names[@]})); then
    for i in "${!rule_names[@]}"; do
        if [[ ${documented[$i]} != "${rule_names[$i]}" ]]; then
            fail "$lint_md: sections are not in rules.def order: section $((i + 1)) is '${documented[$i]}', expected '${rule_names[$i]}'"
            break
        fi
    done
fi

# --- golden inputs -------------------------------------------------------------------------
for name in "${rule_names[@]}"; do
    f=$golden/$name.off
    if [[ ! -f $f ]]; then
        fail "missing golden input $f for rule '$name'"
        continue
    fi
    first=$(head -n 1 "$f" | tr -d '\r')
    if [[ $first != *"$name"* ]]; then
        fail "$f: line 1 should be a comment naming the rule '$name'"
    fi
done

shopt -s nullglob
for f in "$golden"/*.off; do
    base=$(basename "$f" .off)
    owner=""
    for name in "${rule_names[@]}"; do
        if [[ $base == "$name" || $base == "$name"-* ]]; then
            # Prefer the longest matching rule name (e.g. 'bad-mass' over 'bad').
            if ((${#name} > ${#owner})); then owner=$name; fi
        fi
    done
    if [[ -z $owner ]]; then
        fail "$f: file name does not start with a rule name from rules.def"
    fi
done
shopt -u nullglob

# --- npsoff.md -----------------------------------------------------------------------------
for kw in "${keywords[@]}"; do
    if ! grep -qF -- "\`$kw\`" "$lang_md"; then
        fail "$lang_md: keyword '$kw' from keywords.def is never mentioned as \`$kw\`"
    fi
done

# --- examples/ and their generator ---------------------------------------------------------
examples=$root/examples
n_examples=0
if [[ -f $examples/gen/make_examples.py ]]; then
    scratch=$(mktemp -d)
    trap 'rm -rf "$scratch"' EXIT
    cp -R "$examples/gen" "$scratch/gen"
    if ! python3 "$scratch/gen/make_examples.py" >/dev/null 2>"$scratch/stderr"; then
        fail "examples/gen/make_examples.py failed: $(head -c 2000 "$scratch/stderr")"
    fi
    for made in "$scratch"/*; do
        [[ -f $made ]] || continue
        name=$(basename "$made")
        [[ $name == stderr ]] && continue
        n_examples=$((n_examples + 1))
        if [[ ! -f $examples/$name ]]; then
            fail "examples/$name: written by examples/gen/make_examples.py but not committed"
        elif ! cmp -s "$made" "$examples/$name"; then
            fail "examples/$name differs from what examples/gen/make_examples.py writes (fix the generator or the file):
$(diff "$examples/$name" "$made" | head -20)"
        fi
    done
    if ((n_examples == 0)); then fail "examples/gen/make_examples.py wrote nothing"; fi
fi

# --- README's package list is scripts/deps.sh's ---------------------------------------------
# deps.sh's PACKAGES (two lines) against the words between "which installs `" and the next
# backquote in README.md: the same packages, in any order and line breaks.
n_packages=0
if [[ -f $root/scripts/deps.sh && -f $root/README.md ]]; then
    deps_pkgs=$(sed -n '/^PACKAGES="/,/"$/p' "$root/scripts/deps.sh" | tr -d '"' | sed 's/^PACKAGES=//' |
        tr ' ' '\n' | sed '/^$/d' | sort)
    readme_pkgs=$(tr '\n' ' ' < "$root/README.md" | sed -n 's/.*which installs `\([^`]*\)`.*/\1/p' |
        tr ' ' '\n' | sed '/^$/d' | sort)
    n_packages=$(echo "$deps_pkgs" | wc -l)
    if [[ $deps_pkgs != "$readme_pkgs" ]]; then
        fail "README.md's package list differs from scripts/deps.sh's PACKAGES:
$(diff <(echo "$deps_pkgs") <(echo "$readme_pkgs"))"
    fi
fi

if ((failures > 0)); then
    echo "check_docs: $failures problem(s): the docs are out of step with the code" >&2
    exit 1
fi
echo "check_docs: ok (${#rule_names[@]} rules, ${#keywords[@]} keywords, $n_examples generated examples, $n_packages packages)"
