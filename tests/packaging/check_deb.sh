#!/usr/bin/env bash
# Builds the Debian package of a finished build folder with cpack and checks its architecture,
# its files in their FHS places, the conffile and the maintainer scripts.
# Usage: check_deb.sh BUILD_DIR EXPECTED_ARCH
set -euo pipefail
build="$1"
arch="$2"
if ! command -v cpack >/dev/null || ! command -v dpkg-deb >/dev/null; then
    echo "SKIP: cpack or dpkg-deb is not installed"
    exit 77
fi
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
(cd "$build" && cpack -G DEB -B "$out" >/dev/null)
deb="$(ls "$out"/moodcam_*_"$arch".deb 2>/dev/null | head -1)"
[[ -n "$deb" ]] || { echo "FAIL: no moodcam_*_$arch.deb in $(ls "$out")"; exit 1; }
status=0
files="$(dpkg-deb -c "$deb" | awk '{print $6}')"
for want in ./usr/bin/moodcam ./usr/bin/moodcam-health ./usr/bin/moodcam-landmarks ./etc/moodcam/moodcam.toml \
    ./usr/lib/systemd/system/moodcam.service ./usr/lib/systemd/system/moodcam-health.service \
    ./usr/lib/systemd/system/moodcam-health.timer ./usr/lib/udev/rules.d/99-moodcam.rules \
    ./usr/lib/modprobe.d/moodcam-v4l2loopback.conf ./usr/lib/modules-load.d/moodcam.conf \
    ./usr/share/moodcam/models/landmarks.mcm ./usr/share/moodcam/models/face_model.mcm ./usr/share/moodcam/models/face_model.mcm.LICENSE \
    ./usr/share/moodcam/models/expression_maps.mcm ./usr/share/moodcam/models/detector.mcm \
    ./usr/share/doc/moodcam/README.md; do
    grep -qxF "$want" <<<"$files" || { echo "FAIL: $want is not in $(basename "$deb")"; status=1; }
done
[[ "$(dpkg-deb -f "$deb" Architecture)" == "$arch" ]] || { echo "FAIL: Architecture is $(dpkg-deb -f "$deb" Architecture)"; status=1; }
ctl="$out/control"
dpkg-deb -e "$deb" "$ctl"
grep -qxF /etc/moodcam/moodcam.toml "$ctl/conffiles" || { echo "FAIL: moodcam.toml is not a conffile"; status=1; }
[[ -x "$ctl/postinst" && -x "$ctl/prerm" ]] || { echo "FAIL: maintainer scripts missing or not executable"; status=1; }
# The binaries are for the package's architecture.
dpkg-deb -x "$deb" "$out/root"
machine="$(od -An -tx1 -j18 -N2 "$out/root/usr/bin/moodcam" | tr -d ' ')"
case "$arch:$machine" in
    amd64:3e00 | arm64:b700) ;;
    *) echo "FAIL: /usr/bin/moodcam has ELF machine $machine for $arch"; status=1 ;;
esac
[[ $status -eq 0 ]] && echo "ok: $(basename "$deb") ($(du -h "$deb" | cut -f1))"
exit "$status"
