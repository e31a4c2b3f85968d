#!/usr/bin/env bash
# The command line's parallel paths under ThreadSanitizer (scripts/test --tsan): `compare --jobs 2`
# over a scene with a moving obstacle (both controllers), and `study --jobs 2` over a small spec of
# generated problems with its merge. Passes when every command exits 0 or 3 (a run may fail its
# goal) and ThreadSanitizer reported nothing.
#   tests/tsan/check_jobs.sh NULLSPACE_BINARY SOURCE_DIR
set -euo pipefail
bin=$1 src=$2
if [ "$(nm "$bin" | grep -c __tsan_init)" -eq 0 ]; then  # grep -c reads it all: no SIGPIPE under pipefail
  echo "error: $bin is not built with ThreadSanitizer (expected build-tsan/apps/nullspace of scripts/test --tsan)" >&2
  exit 2
fi
work=$(mktemp -d -t nullspace-tsan.XXXXXX)
trap 'rm -rf "$work"' EXIT
export TSAN_OPTIONS="halt_on_error=1 exitcode=66 second_deadlock_stack=1"
status=0
check() {
  local name=$1
  shift
  local rc=0
  "$@" > "$work/$name.out" 2> "$work/$name.err" || rc=$?
  if [ "$rc" -ne 0 ] && [ "$rc" -ne 3 ] || grep -q "ThreadSanitizer" "$work/$name.err"; then
    echo "tsan: $name: exit $rc" >&2
    grep -A30 "ThreadSanitizer" "$work/$name.err" | head -60 >&2 || tail -5 "$work/$name.err" >&2
    status=1
  else
    echo "tsan: $name: exit $rc, no report" >&2
  fi
}
check compare "$bin" compare "$src/world/scenes/crossing.yaml" --strategies global,local,hybrid \
  --controller kinematic dynamic --avoidance exact virtual-force --jobs 2 -o "$work/compare"
cat > "$work/spec.yaml" <<SPEC
name: tsan
seed: 3
robot: {urdf: $src/models/urdf/planar4r.urdf}
families: {surprise: 2, crossing: 2}
strategies: [global, hybrid, replan]
methods: {kinematic: [exact], dynamic: [virtual-force]}
SPEC
check study "$bin" study "$work/spec.yaml" -o "$work/study" --jobs 2 --keep none
exit $status
