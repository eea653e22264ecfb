#!/bin/bash
# The device suite, run inside the VM as root by moodcam-vm-suite.service: the firmware's .deb
# against the Debian kernel's real drivers and real systemd. Each case asserts what the driver or
# systemd did. One line per case in /out/results.txt: "PASS name: what was seen", "FAIL name:
# why", "SKIP name: why"; the logs beside it in /out/logs/.
set -uo pipefail
out=/out
logs=$out/logs
mkdir -p "$logs"
results=$out/results.txt
: >"$results"
status=0
pass() { echo "PASS $1: $2" | tee -a "$results"; }
fail() { echo "FAIL $1: $2" | tee -a "$results"; status=1; }
skip() { echo "SKIP $1: $2" | tee -a "$results"; }

# The node of a V4L2 driver's device by its sysfs name: the number changes with the modules loaded.
node_named() {
    local n
    for n in /sys/class/video4linux/video*; do
        [[ "$(cat "$n/name" 2>/dev/null)" == "$1" ]] && { echo "/dev/$(basename "$n")"; return 0; }
    done
    return 1
}
# A key's value from the firmware's --stats JSON (one object on stdout).
stat_of() { grep -o "\"$2\":[0-9.]*" "$1" | head -1 | cut -d: -f2; }

# --- install: the .deb under real dpkg and systemd
if dpkg -i "$out/moodcam.deb" >"$logs/install.log" 2>&1; then
    if id moodcam >/dev/null 2>&1 && id -nG moodcam | grep -qw video && /usr/bin/moodcam --version >>"$logs/install.log" 2>&1; then
        pass install "dpkg -i, the moodcam user in group video ($(id -nG moodcam)), $(/usr/bin/moodcam --version 2>&1 | head -1)"
    else
        fail install "installed, but the user, its groups or the binary are not right (see logs/install.log)"
    fi
else
    fail install "dpkg -i failed: $(tail -3 "$logs/install.log" | tr '\n' ' ')"
    echo "$status" >"$out/suite.status"
    exit 1
fi
systemctl stop moodcam.service moodcam-health.timer >/dev/null 2>&1 || true

# --- vivid: capture from a real V4L2 driver
modprobe vivid n_devs=1 node_types=0x1 input_types=0x0 >"$logs/vivid.log" 2>&1 || fail vivid_load "modprobe vivid: $(cat "$logs/vivid.log")"
udevadm settle || true
cap="$(node_named vivid-000-vid-cap)" || cap=""
if [[ -z "$cap" ]]; then
    fail vivid_capture "no vivid capture node"
else
    # YUYV at 640x480: the Webcam input's first format.
    if moodcam --input "v4l2:$cap" --size 640x480 --frames 40 --output "$out/frames/" --stats >"$logs/capture.json" 2>"$logs/capture.log"; then
        # Under TCG the pipeline is slower than the camera: a live source drops the frames it
        # cannot take, so all 40 are read from the driver and fewer go out.
        frames_in="$(stat_of "$logs/capture.json" frames_in)"
        frames_out="$(stat_of "$logs/capture.json" frames_out)"
        dropped="$(stat_of "$logs/capture.json" frames_dropped)"
        line="$(grep -o "v4l2 camera '[^']*' [^\"]*" "$logs/capture.log" | head -1)"
        if [[ "${frames_in:-0}" -ge 40 && "${frames_out:-0}" -ge 1 && $((frames_out + dropped)) -eq $frames_in &&
            "$line" == *"640x480 YUYV"* ]]; then
            pass vivid_capture "$frames_in frames read from vivid, $frames_out out, $dropped dropped for a slow pipeline; $line"
        else
            fail vivid_capture "frames in ${frames_in:-none}, out ${frames_out:-none}, dropped ${dropped:-none}; negotiated '${line:-nothing logged}'"
        fi
    else
        fail vivid_capture "moodcam exited $?: $(tail -2 "$logs/capture.log" | tr '\n' ' ')"
    fi
    # What the firmware says it negotiated is what the driver holds.
    fmt="$(v4l2-ctl -d "$cap" --get-fmt-video 2>/dev/null)"
    wh="$(sed -n 's#.*Width/Height *: *\([0-9]*\)/\([0-9]*\).*#\1x\2#p' <<<"$fmt")"
    fourcc="$(sed -n "s#.*Pixel Format *: *'\([A-Z0-9]*\)'.*#\1#p" <<<"$fmt")"
    if [[ -n "$wh" && "$line" == *"$wh $fourcc"* ]]; then
        pass vivid_negotiation "the driver holds $wh $fourcc, as the firmware logged"
    else
        fail vivid_negotiation "the driver holds '$wh $fourcc', the firmware logged '${line:-nothing}'"
    fi
    # MJPEG: vivid offers none.
    if v4l2-ctl -d "$cap" --list-formats 2>/dev/null | grep -q MJPG; then
        fail vivid_mjpeg "vivid offers MJPG: this suite has no case for it yet"
    else
        skip vivid_mjpeg "vivid offers no MJPEG format ($(v4l2-ctl -d "$cap" --list-formats 2>/dev/null | grep -o "'[A-Z0-9 ]*'" | tr '\n' ' '))"
    fi

    # Unplug: the driver unbound mid-stream and bound again. The firmware goes on (held frame,
    # then the status card) and takes the camera back.
    moodcam --input "v4l2:$cap" --size 640x480 --frames 0 --output null --stats >"$logs/unplug.json" 2>"$logs/unplug.log" &
    pid=$!
    sleep 8
    echo vivid.0 >/sys/bus/platform/drivers/vivid/unbind
    sleep 6
    echo vivid.0 >/sys/bus/platform/drivers/vivid/bind
    udevadm settle || true
    sleep 12
    alive=no
    kill -0 "$pid" 2>/dev/null && alive=yes
    kill -TERM "$pid" 2>/dev/null
    wait "$pid"
    rc=$?
    # Under journald the firmware's events go to the journal, with their own fields.
    journalctl --sync 2>/dev/null || true
    journalctl --no-pager -o verbose "_PID=$pid" >"$logs/unplug.journal" 2>&1
    lost="$(grep -c 'MOODCAM_EVENT=camera_lost' "$logs/unplug.journal")"
    back="$(grep -c 'MOODCAM_EVENT=camera_back' "$logs/unplug.journal")"
    if [[ "$alive" == yes && $rc -eq 0 && $lost -ge 1 && $back -ge 1 ]]; then
        pass vivid_unplug "kept running through the unbind ($(stat_of "$logs/unplug.json" source_errors) read errors before the loss), camera_lost then camera_back in the journal, exit 0 on SIGTERM"
    else
        fail vivid_unplug "alive=$alive rc=$rc camera_lost=$lost camera_back=$back (see logs/unplug.log)"
    fi
fi

# --- the loopback sink: v4l2loopback (built by dkms for this kernel) with the package's modprobe.d
# options; the firmware writes, a reader takes frames of the configured format and size.
if modprobe v4l2loopback >"$logs/loopback.log" 2>&1; then
    udevadm settle || true
    loop="$(node_named moodcam)" || loop=""
    if [[ -z "$loop" ]]; then
        fail loopback "v4l2loopback loaded, but no node named 'moodcam' (the package's options: $(cat /usr/lib/modprobe.d/moodcam-v4l2loopback.conf 2>/dev/null | grep options))"
    else
        moodcam --input test-pattern --size 640x480 --frames 0 --output "v4l2:$loop" >"$logs/loopback.json" 2>>"$logs/loopback.log" &
        writer=$!
        sleep 10
        # exclusive_caps=1: the node offers capture only while a writer has it.
        fmt="$(v4l2-ctl -d "$loop" --get-fmt-video 2>&1)"
        rm -f "$out/loopback.yuyv"
        timeout 60 v4l2-ctl -d "$loop" --stream-mmap --stream-count=5 --stream-to="$out/loopback.yuyv" >>"$logs/loopback.log" 2>&1
        read_rc=$?
        alive=no
        kill -0 "$writer" 2>/dev/null && alive=yes
        kill -TERM "$writer" 2>/dev/null
        wait "$writer"
        writer_rc=$?
        bytes="$(stat -c %s "$out/loopback.yuyv" 2>/dev/null || echo 0)"
        wh="$(sed -n 's#.*Width/Height *: *\([0-9]*\)/\([0-9]*\).*#\1x\2#p' <<<"$fmt")"
        fourcc="$(sed -n "s#.*Pixel Format *: *'\([A-Z0-9]*\)'.*#\1#p" <<<"$fmt")"
        if [[ $read_rc -eq 0 && "$wh $fourcc" == "640x480 YUYV" && $bytes -eq $((5 * 640 * 480 * 2)) && $alive == yes && $writer_rc -eq 0 ]]; then
            pass loopback "a reader took 5 frames of 640x480 YUYV ($bytes bytes) from $loop while the firmware wrote; the writer ran on and stopped cleanly"
        else
            fail loopback "reader rc $read_rc, format '$wh $fourcc', $bytes bytes, writer alive=$alive rc=$writer_rc (see logs/loopback.log)"
        fi
    fi
else
    fail loopback "modprobe v4l2loopback: $(tail -2 "$logs/loopback.log" | tr '\n' ' ')"
fi

# --- systemd: the shipped unit with its hardening reaches READY on the real camera, and the
# watchdog restarts a stalled process.
cap="$(node_named vivid-000-vid-cap)" || cap=""
sed -i "s#^source = .*#source = \"v4l2:$cap\"#; s#^sink = .*#sink = \"null\"#" /etc/moodcam/moodcam.toml
systemctl reset-failed moodcam.service >/dev/null 2>&1 || true
started=$(date +%s)
systemctl start moodcam.service >"$logs/service.log" 2>&1
state="$(systemctl is-active moodcam.service)"
ready_s=$(($(date +%s) - started))
journalctl -u moodcam.service --no-pager >"$logs/journal.log" 2>&1
if [[ "$state" == active ]] && grep -q 'event=ready' "$logs/journal.log"; then
    pass service_ready "active (Type=notify: after READY=1) in ${ready_s} s, the journal has event=ready"
else
    fail service_ready "state $state after ${ready_s} s (see logs/journal.log)"
fi
if grep -q '^.*health ts=.* fps=.* frames=.* camera=ok' "$logs/journal.log" || { sleep 12; journalctl -u moodcam.service --no-pager | grep -q 'health ts=.*camera=ok'; }; then
    pass service_health "the journal has health records with fps, frames and camera=ok"
else
    fail service_health "no health record in the journal"
fi
main="$(systemctl show -p MainPID --value moodcam.service)"
before="$(systemctl show -p NRestarts --value moodcam.service)"
if [[ "$main" -gt 0 ]]; then
    kill -STOP "$main"
    stopped=$(date +%s)
    restarted=""
    for _ in $(seq 1 40); do
        sleep 1
        now="$(systemctl show -p MainPID --value moodcam.service)"
        if [[ "$now" -gt 0 && "$now" != "$main" && "$(systemctl is-active moodcam.service)" == active ]]; then
            restarted=$(($(date +%s) - stopped))
            break
        fi
    done
    after="$(systemctl show -p NRestarts --value moodcam.service)"
    journalctl -u moodcam.service --no-pager >"$logs/journal.log" 2>&1
    if [[ -n "$restarted" && "$after" -gt "$before" ]] && grep -q -i 'watchdog timeout' "$logs/journal.log"; then
        pass service_watchdog "SIGSTOP: watchdog timeout in the journal, restarted and active again ${restarted} s later (NRestarts $before -> $after)"
    else
        fail service_watchdog "restarted='${restarted}' NRestarts $before -> $after (see logs/journal.log)"
    fi
else
    fail service_watchdog "no main process"
fi
systemctl stop moodcam.service

echo "$status" >"$out/suite.status"
exit "$status"
