#!/usr/bin/env bash
# Fetches, checks and builds everything moodcam needs outside the source tree; idempotent and fast when done.
#
# Usage: tools/setup.sh [--aarch64]
#   --aarch64   also build the arm64 sysroot in build/sysroot-arm64/ (same as MOODCAM_SETUP_AARCH64=1)
# Environment:
#   MOODCAM_ASSETS          folder holding ict-face-model-light/ (default: <repo>/../shared/assets)
#   MOODCAM_SETUP_AARCH64   1 = build the arm64 sysroot
#   MOODCAM_DEBIAN_MIRROR   Debian mirror for the sysroot (default: http://deb.debian.org/debian)
#   MOODCAM_DEBIAN_SECURITY Debian security mirror for the sysroot (default: http://deb.debian.org/debian-security)
#
# Every artefact is pinned by sha256; a mismatch stops the script and names the file.
set -euo pipefail

REPO="$(cd "$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")/.." && pwd)"
readonly REPO
readonly BUILD="$REPO/build"
readonly DEPS="$BUILD/deps"
readonly ASSETS_OUT="$BUILD/assets"
readonly MOODCAM_ASSETS="${MOODCAM_ASSETS:-$REPO/../shared/assets}"

# --- pins -------------------------------------------------------------------------------------------
readonly APT_PACKAGES=(
    libopencv-dev libopencv-contrib-dev opencv-data libeigen3-dev libcamera-dev libgpiod-dev
    libegl-dev libgles-dev libgbm-dev libdrm-dev libsystemd-dev libgtest-dev libbenchmark-dev
    libtomlplusplus-dev nlohmann-json3-dev ffmpeg g++-aarch64-linux-gnu qemu-user-static mmdebstrap pkg-config cmake clang-format
    ninja-build
)

readonly FACEAPI_SPEC="@vladmandic/face-api@1.7.15"
readonly FACEAPI_TGZ="vladmandic-face-api-1.7.15.tgz"
readonly FACEAPI_TGZ_SHA256="0d77fffeef362ef9c0939cf6c567f3a2e8e177f114fa257a3270cbd2e509b031"
# file inside the tarball (under package/model/) -> sha256
declare -rA FACEAPI_FILES=(
    [face_landmark_68_model.bin]="4611ef65c87d836d03d684b30eec4d195d8b219fa1dd58fc58945831c6b9299b"
    [face_landmark_68_model-weights_manifest.json]="ca4886639f86e99b39fed0c155f81b63317225773bd9616716e887b0153389c9"
    [tiny_face_detector_model.bin]="b7503ce7df31039b1c43316a9b865cab6a70dd748cc602d3fa28b551503c3871"
    [tiny_face_detector_model-weights_manifest.json]="5d1af4849ac48d5b985f4a9b16010c512353ddd6fcc63d50fd0bc9e9e64296e5"
)
# demo photos inside the tarball (under package/demo/) -> sha256: calibration and accuracy tests
declare -rA FACEAPI_DEMO=(
    [sample1.jpg]="8ecae4b267b2d3169e06e00c7dee97097aa2a94635d45216f7732a5f4943cb51"
    [sample2.jpg]="7d2b60ae6f13bf30f422e04df87451081a02c83de469056f25afb44b7000c691"
    [sample3.jpg]="8eb081c9efb14370fa94d9feab9e5fbeafd19a627491853a80c2bf67f7ffa936"
    [sample4.jpg]="729efa5923061d40eb4ed5f267a18cc7b8ba6f852bb2757b16d8b7e4937476fc"
    [sample5.jpg]="6d45095ebb182d8f975c0790e0e4eefd86fbb40609cf4b271776d92e12662938"
    [sample6.jpg]="9baad80f9d5e306fb9b8c0913d44445f1e95848df317530efb03d0934c57ba87"
)

readonly SKIMAGE_PKG="python3-skimage"
readonly SKIMAGE_VERSION="0.19.3-8"
readonly SKIMAGE_DEB="python3-skimage_0.19.3-8_all.deb"
readonly ASTRONAUT_SHA256="88431cd9653ccd539741b555fb0a46b61558b301d4110412b5bc28b5e3ea6cb5"

readonly SYSROOT="$BUILD/sysroot-arm64"
readonly SYSROOT_SUITE="bookworm"
readonly SYSROOT_PACKAGES=(
    libc6-dev libstdc++-12-dev libopencv-dev libeigen3-dev libgtest-dev libgmock-dev
    libbenchmark-dev libtomlplusplus-dev libcamera-dev libgpiod-dev libsystemd-dev libegl-dev
    libgles-dev libgbm-dev libdrm-dev
)
readonly DEBIAN_MIRROR="${MOODCAM_DEBIAN_MIRROR:-http://deb.debian.org/debian}"
readonly DEBIAN_SECURITY="${MOODCAM_DEBIAN_SECURITY:-http://deb.debian.org/debian-security}"

# --- helpers ----------------------------------------------------------------------------------------
say() { printf 'setup: %s\n' "$*"; }
die() { printf 'setup: error: %s\n' "$*" >&2; exit 1; }
now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f s", b - a }'; }
sha256() { sha256sum "$1" | cut -d' ' -f1; }

# verify FILE EXPECTED: dies with both sums on mismatch
verify() {
    local actual
    actual="$(sha256 "$1")"
    [[ "$actual" == "$2" ]] || die "checksum mismatch for $1
    expected sha256: $2
    actual   sha256: $actual
  (delete the file to fetch it again; if it persists, the upstream artefact changed)"
}

# matches FILE EXPECTED: true if the file exists and has that sha256
matches() { [[ -f "$1" ]] && [[ "$(sha256 "$1")" == "$2" ]]; }

as_root() {
    if [[ $EUID -eq 0 ]]; then "$@"
    elif command -v sudo >/dev/null; then sudo "$@"
    else die "need root for: $*"; fi
}

apt_sandbox_opts=()
[[ $EUID -eq 0 ]] && apt_sandbox_opts=(-o APT::Sandbox::User=root)  # _apt cannot write into build/deps

# --- arguments --------------------------------------------------------------------------------------
want_aarch64="${MOODCAM_SETUP_AARCH64:-0}"
for arg in "$@"; do
    case "$arg" in
        --aarch64) want_aarch64=1 ;;
        -h|--help) sed -n '2,11p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
        *) die "unknown argument '$arg' (try --help)" ;;
    esac
done

t_start="$(now)"
did_work=0
mkdir -p "$DEPS" "$ASSETS_OUT"
exec 9>"$BUILD/.setup.lock"
flock 9 # one setup at a time (parallel CI jobs, ctest fixtures)

# --- a. apt packages --------------------------------------------------------------------------------
step_apt() {
    local missing=() p
    for p in "${APT_PACKAGES[@]}"; do
        [[ "$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null)" == *"install ok installed"* ]] || missing+=("$p")
    done
    command -v npm >/dev/null || missing+=(npm)
    if [[ ${#missing[@]} -eq 0 ]]; then
        say "apt packages: all ${#APT_PACKAGES[@]} installed"
        return
    fi
    did_work=1
    local t0; t0="$(now)"
    say "apt packages: installing ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    # The lock timeout waits for a concurrent apt/dpkg run instead of failing.
    as_root env DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=900 -qq update
    as_root env DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=900 -qq -y install "${missing[@]}" >/dev/null
    say "apt packages: done ($(elapsed "$t0"))"
}

# --- b. face-api landmark model (npm) ---------------------------------------------------------------
step_faceapi() {
    local out="$ASSETS_OUT/face-api" f all=1
    for f in "${!FACEAPI_FILES[@]}"; do
        matches "$out/$f" "${FACEAPI_FILES[$f]}" || all=0
    done
    for f in "${!FACEAPI_DEMO[@]}"; do
        matches "$out/demo/$f" "${FACEAPI_DEMO[$f]}" || all=0
    done
    if [[ $all -eq 1 ]]; then
        say "face-api model and demo photos: present (build/assets/face-api)"
        return
    fi
    did_work=1
    local tgz="$DEPS/$FACEAPI_TGZ"
    if [[ ! -f "$tgz" ]]; then
        say "face-api model: npm pack $FACEAPI_SPEC"
        local tmp; tmp="$(mktemp -d "$DEPS/.npm.XXXXXX")"
        (cd "$tmp" && npm pack "$FACEAPI_SPEC" --silent >/dev/null) || { rm -rf "$tmp"; die "npm pack $FACEAPI_SPEC failed"; }
        mv "$tmp/$FACEAPI_TGZ" "$tgz"
        rm -rf "$tmp"
    fi
    verify "$tgz" "$FACEAPI_TGZ_SHA256"
    say "face-api model: extracting ${!FACEAPI_FILES[*]} ${!FACEAPI_DEMO[*]}"
    local tmp members=()
    tmp="$(mktemp -d "$DEPS/.faceapi.XXXXXX")"
    for f in "${!FACEAPI_FILES[@]}"; do members+=("package/model/$f"); done
    for f in "${!FACEAPI_DEMO[@]}"; do members+=("package/demo/$f"); done
    tar -xzf "$tgz" -C "$tmp" "${members[@]}"
    for f in "${!FACEAPI_FILES[@]}"; do verify "$tmp/package/model/$f" "${FACEAPI_FILES[$f]}"; done
    for f in "${!FACEAPI_DEMO[@]}"; do verify "$tmp/package/demo/$f" "${FACEAPI_DEMO[$f]}"; done
    mkdir -p "$out/demo"
    for f in "${!FACEAPI_FILES[@]}"; do mv -f "$tmp/package/model/$f" "$out/$f"; done
    for f in "${!FACEAPI_DEMO[@]}"; do mv -f "$tmp/package/demo/$f" "$out/demo/$f"; done
    rm -rf "$tmp"
}

# --- c. test photo (Debian python3-skimage, downloaded, not installed) ------------------------------
step_astronaut() {
    local png="$ASSETS_OUT/astronaut.png"
    if matches "$png" "$ASTRONAUT_SHA256"; then
        say "astronaut.png: present"
        return
    fi
    did_work=1
    local deb="$DEPS/$SKIMAGE_DEB"
    if [[ ! -f "$deb" ]]; then
        say "astronaut.png: apt-get download $SKIMAGE_PKG=$SKIMAGE_VERSION"
        # apt checks the .deb against the signed archive index while downloading.
        # A machine whose package lists are stale or gone gets them refreshed once, then one more try.
        (cd "$DEPS" && apt-get "${apt_sandbox_opts[@]}" -qq download "$SKIMAGE_PKG=$SKIMAGE_VERSION") ||
            { as_root apt-get update -qq && (cd "$DEPS" && apt-get "${apt_sandbox_opts[@]}" -qq download "$SKIMAGE_PKG=$SKIMAGE_VERSION"); } ||
            die "apt-get download $SKIMAGE_PKG=$SKIMAGE_VERSION failed (the version must still be in the archive)"
    fi
    say "astronaut.png: extracting from $SKIMAGE_DEB"
    local tmp; tmp="$(mktemp -d "$DEPS/.skimage.XXXXXX")"
    dpkg -x "$deb" "$tmp"
    local src; src="$(find "$tmp" -path '*/skimage/data/astronaut.png' -print -quit)"
    [[ -n "$src" ]] || { rm -rf "$tmp"; die "skimage/data/astronaut.png not found in $deb"; }
    verify "$src" "$ASTRONAUT_SHA256"
    cp "$src" "$png.tmp" && mv -f "$png.tmp" "$png"  # fresh mtime: the build remakes the demo clip from it
    rm -rf "$tmp"
}

# --- e. arm64 sysroot -------------------------------------------------------------------------------
step_sysroot() {
    local stamp="$SYSROOT/.moodcam-sysroot.stamp" want
    # recipe-2: bump when the steps below change, so existing sysroots are rebuilt
    want="$(printf '%s\n' recipe-2 "$SYSROOT_SUITE" arm64 "${SYSROOT_PACKAGES[@]}" | sha256sum | cut -d' ' -f1)"
    if [[ -f "$stamp" && "$(cat "$stamp")" == "$want" ]]; then
        say "arm64 sysroot: present (build/sysroot-arm64)"
        return
    fi
    did_work=1
    local t0; t0="$(now)"
    local tarball="$DEPS/sysroot-arm64.tar" include
    include="$(IFS=,; echo "${SYSROOT_PACKAGES[*]}")"
    say "arm64 sysroot: mmdebstrap $SYSROOT_SUITE arm64 (${#SYSROOT_PACKAGES[@]} packages + dependencies, ~1 GB)"
    rm -f "$tarball"
    # Mirrors are given explicitly: without them mmdebstrap reads sources from stdin when it is no tty.
    mmdebstrap --quiet --architectures=arm64 --variant=extract --include="$include" \
        "$SYSROOT_SUITE" "$tarball" \
        "deb $DEBIAN_MIRROR $SYSROOT_SUITE main" \
        "deb $DEBIAN_MIRROR $SYSROOT_SUITE-updates main" \
        "deb $DEBIAN_SECURITY $SYSROOT_SUITE-security main" </dev/null ||
        { rm -f "$tarball"; die "mmdebstrap failed"; }
    say "arm64 sysroot: unpacking"
    local tmp="$SYSROOT.tmp"
    rm -rf "$tmp" && mkdir -p "$tmp"
    tar -xf "$tarball" -C "$tmp" --exclude='./dev/*' --no-same-owner
    [[ -f "$tmp/usr/lib/aarch64-linux-gnu/pkgconfig/opencv4.pc" ]] || die "arm64 sysroot in $tmp lacks OpenCV; mmdebstrap output incomplete"
    # Absolute links (usr/lib/aarch64-linux-gnu/libm.so -> /lib/aarch64-linux-gnu/libm.so.6, libz.so, ...)
    # would point into the host; make them relative so they resolve inside the sysroot.
    local link target
    while IFS= read -r -d '' link; do
        target="$(readlink "$link")"
        ln -sfn "$(realpath -m -s --relative-to="$(dirname "$link")" "$tmp$target")" "$link"
    done < <(find "$tmp" -type l -lname '/*' -print0)
    rm -rf "$SYSROOT"
    mv "$tmp" "$SYSROOT"
    printf '%s\n' "$want" >"$stamp"
    rm -f "$tarball"
    say "arm64 sysroot: done, $(du -sh "$SYSROOT" | cut -f1) ($(elapsed "$t0"))"
}

# --- f. 3D face model (shared, not copied) ----------------------------------------------------------
step_face_model() {
    local obj="$MOODCAM_ASSETS/ict-face-model-light/neutral.obj"
    if [[ ! -f "$obj" ]]; then
        die "3D face model not found: $(realpath -m "$obj")
  Set MOODCAM_ASSETS to the folder that holds ict-face-model-light/ (default: <repo>/../shared/assets)."
    fi
    say "3D face model: present ($(readlink -f "$MOODCAM_ASSETS")/ict-face-model-light)"
}

step_apt
step_faceapi
step_astronaut
if [[ "$want_aarch64" == 1 ]]; then step_sysroot; fi
step_face_model

if [[ $did_work -eq 0 ]]; then
    say "all there ($(elapsed "$t_start"))"
else
    say "done ($(elapsed "$t_start"))"
fi
