#!/usr/bin/env bash
# setup.sh: installs haze's Debian dependencies, builds it, and renders the demo or runs the tests.
#
# Usage: ./setup.sh [build|demo|test [CTEST ARGS...]]   (default: build)
#   build   install missing packages, configure and build Release in build/
#   demo    build, then render scenes/demo.json to demo.exr and demo.png here
#   test    build, then run every test with ctest (extra arguments go to ctest)
# Environment:
#   HAZE_BUILD_DIR    build folder (default: build)
#   HAZE_CMAKE_ARGS   extra cmake configure arguments, e.g.
#                     "-DHAZE_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo"
set -euo pipefail

# Debian packages haze needs to build and test; add new dependencies here. python3-numpy and
# blender serve the Python module's and the Blender add-on's tests (tests/python,
# tests/blender), which skip without python3 or blender.
PACKAGES="cmake make gcc pkg-config libjansson-dev libopenexr-dev libstb-dev zlib1g-dev libpng-dev
libblosc-dev libnanovdb-dev libembree-dev libassimp-dev python3 g++
libopenvdb-dev libboost-dev liblog4cplus-dev python3-numpy blender"

cd "$(dirname "${BASH_SOURCE[0]}")"

BUILD_DIR=${HAZE_BUILD_DIR:-build}
read -r -a CMAKE_EXTRA <<<"${HAZE_CMAKE_ARGS:-}"

die() {
    echo "setup.sh: $*" >&2
    exit 2
}

install_packages() {
    local missing=() p status
    for p in $PACKAGES; do
        status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
        [ "$status" = "install ok installed" ] || missing+=("$p")
    done
    [ ${#missing[@]} -eq 0 ] && return 0
    echo "setup.sh: installing ${missing[*]}"
    local sudo=env
    if [ "$(id -u)" -ne 0 ]; then
        command -v sudo >/dev/null || die "not root and no sudo: install ${missing[*]} by hand"
        sudo="sudo env"
    fi
    $sudo DEBIAN_FRONTEND=noninteractive apt-get update -q
    $sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${missing[@]}"
}

build() {
    install_packages
    cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release ${CMAKE_EXTRA[@]+"${CMAKE_EXTRA[@]}"}
    cmake --build "$BUILD_DIR" -j"$(nproc)"
}

cmd=${1:-build}
[ $# -gt 0 ] && shift
case "$cmd" in
build)
    [ $# -eq 0 ] || die "build takes no arguments"
    build
    ;;
demo)
    [ $# -eq 0 ] || die "demo takes no arguments"
    build
    [ -f scenes/demo.json ] || die "scenes/demo.json not found"
    "$BUILD_DIR/haze" render scenes/demo.json -o demo.exr --png
    ;;
test)
    build
    ctest --test-dir "$BUILD_DIR" --output-on-failure --no-tests=error -j2 "$@"
    ;;
-h | --help | help)
    sed -n '4,11p' setup.sh | sed 's/^# \{0,1\}//'
    ;;
*)
    die "unknown command \"$cmd\" (usage: ./setup.sh [build|demo|test])"
    ;;
esac
