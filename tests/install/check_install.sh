#!/usr/bin/env bash
# Installs the built tree into a scratch prefix, then, against that installation only:
#  - tests/install/consumer: find_package(nullspace COMPONENTS reactive) loads no Bullet, OctoMap
#    or OMPL, and the program it builds runs;
#  - examples/: both programs build and run (a self-motion leaves the tip in place; a scene plans).
set -euo pipefail
build=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "install: $*" >&2; exit 1; }
cmake --install "$build" --prefix "$work/prefix" >/dev/null
# Installed headers include each other under the project prefix only.
if grep -rnE '#include "(models|world|planning|reactive)/' "$work/prefix/include/nullspace"; then
  fail "installed headers include a module path without the nullspace/ prefix"
fi
configure() { cmake -S "$1" -B "$2" -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release >"$2.log" 2>&1 \
  || { cat "$2.log" >&2; fail "configuring $1 against the installed package failed"; }; }

configure "$src/tests/install/consumer" "$work/consumer"
cmake --build "$work/consumer" >/dev/null
"$work/consumer/consumer" "$work/prefix/share/nullspace/urdf/lwr4.urdf" | grep -q '^dof 7 ' || fail "consumer"

configure "$src/examples" "$work/examples"
cmake --build "$work/examples" --parallel 2 >/dev/null
motion=$("$work/examples/null_space_motion" "$work/prefix/share/nullspace/urdf/panda.urdf")
echo "$motion"
# The joints move by 0.05 rad or more (towards mid-range, as far as the one redundant direction
# goes); the tip by under 0.1 mm (Euler steps of 1 ms).
echo "$motion" | awk '/self-motion/ { j = $7; t = $11; ok = (j >= 0.05 && t < 1e-4) } END { exit ok ? 0 : 1 }' \
  || fail "null_space_motion: the self-motion moved the tip or did not move the joints"
"$work/examples/plan_scene" "$src/world/scenes/shelf.yaml" | grep -E '^shelf: planned in ' || fail "plan_scene"
echo "install: find_package(nullspace) consumer and examples built against the installed tree and ran"
