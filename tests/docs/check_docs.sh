#!/bin/sh
# The source tree stands alone (ctest: docs_stand_alone).
#   check_docs.sh SOURCE_DIR [BUILD_DIR]
# Fails when a file of the tree names the folder that used to sit beside the repository, when a
# relative link of a Markdown file (outside code blocks) points at a file that does not exist,
# or when the user docs (README.md, docs/) cite an issue number. It looks at the files on disk
# (find, not git: a tarball has no .git) and skips .git, ./out, ./.cache, the build trees
# ./build and ./build-*, and BUILD_DIR if it lies inside the tree.
set -u
src=${1:?usage: check_docs.sh SOURCE_DIR [BUILD_DIR]}
cd "$src" || exit 2
here=$(pwd -P)
skip=./build
if [ -n "${2:-}" ] && [ -d "$2" ]; then
  b=$(cd "$2" && pwd -P)
  case "$b" in "$here"/*) skip=./${b#"$here"/} ;; esac
fi

tree_files() {  # NUL-separated
  find . \( -path ./.git -o -path ./build -o -path './build-*' -o -path ./out -o -path ./.cache \
            -o -path "$skip" \) -prune -o -type f "$@" -print0
}

status=0

# 1. Nothing names the old sibling folder. The patterns are put together at run time so that
#    this file does not match itself.
up=..
old=shared
hits=$(tree_files | xargs -0 grep -I -n -F -e "$up/$old" -e "$old/docs/" -e "$old/reference/" \
         -e "$old/benchmarks/" -e "$old/robots-real" -e "NULLSPACE_$(echo "$old" | tr a-z A-Z)_DIR" --)
if [ -n "$hits" ]; then
  printf 'files that point outside the repository:\n%s\n' "$hits"
  status=1
fi

# 2. Every relative link of every Markdown file points at an existing file or folder. Fenced
#    code blocks (sample output) are not links.
broken=$(tree_files -name '*.md' | xargs -0 -n 1 sh -c '
  md=$1
  dir=$(dirname "$md")
  awk "/^[[:space:]]*\`\`\`/ { code = !code; next } !code" "$md" |
    grep -o "\](\([^)]*\))" | sed "s/^](//; s/)\$//; s/[[:space:]].*\$//" |
    while IFS= read -r target; do
      case "$target" in ""|"#"*|http://*|https://*|mailto:*|/*) continue ;; esac
      path=${target%%#*}
      [ -e "$dir/$path" ] || echo "$md: link ($target) points at nothing"
    done
' sh)
if [ -n "$broken" ]; then
  printf 'broken links:\n%s\n' "$broken"
  status=1
fi

# 3. The user docs cite no issue numbers (a reader of a clone has no tracker to look them up in).
issues=$(grep -n -i -E '\bissues? #?[0-9]+' README.md docs/*.md 2>/dev/null)
if [ -n "$issues" ]; then
  printf 'issue numbers in the docs:\n%s\n' "$issues"
  status=1
fi

if [ "$status" -eq 0 ]; then
  echo "the tree stands alone: no paths outside it, no broken links, no issue numbers"
fi
exit "$status"
