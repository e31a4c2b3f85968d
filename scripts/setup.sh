# Sourced by scripts/test and scripts/demo: installs missing Debian packages, configures, builds.
#   nullspace_install_packages [EXTRA_PACKAGE...]   (scripts/test adds chromium for the browser tests)
#   nullspace_build BUILD_DIR [--target TARGET]... [extra cmake args...]

nullspace_packages=(
  build-essential cmake pkg-config
  libeigen3-dev libgtest-dev libgmock-dev libbenchmark-dev
  liburdfdom-dev libtinyxml-dev libconsole-bridge-dev
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libfmt-dev
  libbullet-dev liboctomap-dev libdynamicedt3d-dev libassimp-dev
  libompl-dev libboost-serialization-dev libboost-filesystem-dev libboost-system-dev libode-dev
  liborocos-kdl-dev libfcl-dev
  slurm-wlm munge
)

nullspace_install_packages() {
  local missing=()
  local wanted=("${nullspace_packages[@]}" "$@")
  # The replay viewer is bundled at build time with Node.js and npm (from Debian unless the
  # machine already has both, say from NodeSource, whose nodejs package carries npm).
  if ! command -v node >/dev/null || ! command -v npm >/dev/null; then wanted+=(nodejs npm); fi
  for p in "${wanted[@]}"; do
    if [ "$p" = chromium ] && command -v chromium >/dev/null; then continue; fi
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
  done
  if ((${#missing[@]})); then
    echo "setup: installing ${missing[*]}" >&2
    local sudo=()
    [ "$(id -u)" -eq 0 ] || sudo=(sudo)
    "${sudo[@]}" apt-get update -qq
    DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
  fi
}

nullspace_build() {
  local dir=$1
  shift
  local targets=()
  while (($#)) && [ "$1" = --target ]; do
    targets+=(--target "$2")
    shift 2
  done
  local start=$SECONDS
  # A unity build, four source files to a compiler run: the Eigen, gtest and YAML headers are
  # parsed and their templates instantiated once per four files instead of once per file: 35 %
  # off the plain tree's clean build, 6 % off the sanitizer tree's (docs/reliability.md, "What CI
  # costs"). A caller's -DCMAKE_UNITY_BUILD=OFF
  # (scripts/test --tsan: one tree that still checks every file compiles on its own) wins.
  cmake -S "$root" -B "$root/$dir" -DCMAKE_BUILD_TYPE=Release -DCMAKE_UNITY_BUILD=ON \
    -DCMAKE_UNITY_BUILD_BATCH_SIZE=4 "$@" >&2
  cmake --build "$root/$dir" --parallel "$(nproc)" "${targets[@]}" >&2
  echo "setup: $dir configured and built${targets:+ (${targets[*]})} in $((SECONDS - start)) s" >&2
}
