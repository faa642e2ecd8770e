# Sourced by scripts/test.sh, demo.sh and sanitize.sh: the CMake arguments that make a build fast
# (docs/build.md). Sets KEEL_CMAKE_ARGS (an array) and exports the compiler cache settings.
# - Ninja when it is installed (scripts/install-deps.sh installs ninja-build), unless the build
#   folder was already configured with another generator.
# - clang (CC/CXX when set are kept): it compiles keel about a quarter faster than GCC.
# - ccache when installed, with CCACHE_BASEDIR at the checkout and the working directory left out
#   of the hash, so that a second clone of the same commit in another folder compiles almost
#   nothing. KEEL_NO_CCACHE=1 turns it off.
# Usage: source scripts/build-env.sh BUILD_DIR
keel_build_dir=$1
KEEL_CMAKE_ARGS=()
if command -v ninja > /dev/null; then
  if [ ! -f "$keel_build_dir/CMakeCache.txt" ] ||
    grep -q '^CMAKE_GENERATOR:INTERNAL=Ninja$' "$keel_build_dir/CMakeCache.txt"; then
    KEEL_CMAKE_ARGS+=(-G Ninja)
  fi
fi
if [ -z "${CXX:-}" ] && command -v clang++ > /dev/null && command -v clang > /dev/null; then
  KEEL_CMAKE_ARGS+=(-DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++)
fi
if [ -z "${KEEL_NO_CCACHE:-}" ] && command -v ccache > /dev/null; then
  KEEL_CMAKE_ARGS+=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$PWD}
  export CCACHE_NOHASHDIR=${CCACHE_NOHASHDIR:-true}
fi
# keel_seed_test_costs BUILD_DIR FILE: a build folder without ctest cost data of its own gets FILE
# (tests/ctest-costs*.txt, written by scripts/test-costs.sh), so that its first `ctest -j` starts
# the longest tests first rather than in the order they were declared.
keel_seed_test_costs() {
  local costs="$1/Testing/Temporary/CTestCostData.txt"
  if [ ! -s "$costs" ]; then
    mkdir -p "$(dirname "$costs")"
    cp "$2" "$costs"
  fi
}
