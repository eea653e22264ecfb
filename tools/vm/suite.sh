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
# A firmware run in the background: whether it was still running (alive), then SIGTERM as systemd
# stops it, and its exit code (rc).
stop_firmware() {
    alive=no
    kill -0 "$1" 2>/dev/null && alive=yes
    kill -TERM "$1" 2>/dev/null
    wait "$1"
    rc=$?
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
    stop_firmware "$pid"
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

# --- libcamera: the nearest real path in this kernel. Debian 12's libcamera has the UVC and vimc
# pipeline handlers; this kernel has no vimc and no UVC camera, but vivid registers a real media
# device. libcamera's camera manager enumerates it through udev, no handler claims it, and the
# firmware says there is no camera and keeps the output going with the status card.
if [[ -e /dev/media0 ]] || ls /sys/bus/media/devices/media* >/dev/null 2>&1; then
    # libcamera writes its own log only where LIBCAMERA_LOG_FILE says.
    LIBCAMERA_LOG_FILE="$logs/libcamera_debug.log" LIBCAMERA_LOG_LEVELS='*:DEBUG' \
        moodcam --input camera:0 --size 640x480 --frames 0 --output null --stats >"$logs/libcamera.json" 2>"$logs/libcamera.log" &
    pid=$!
    sleep 20
    stop_firmware "$pid"
    media="$(grep -m1 -oE 'Added device /dev/media[0-9]+: vivid' "$logs/libcamera_debug.log")"
    handlers="$(grep -oE "Found registered pipeline handler '[A-Za-z0-9]+'" "$logs/libcamera_debug.log" | sort -u | grep -oE "'[^']+'" | tr -d "'" | paste -sd, -)"
    said="$(grep -m1 -oE 'libcamera: no camera found \([0-9]+ cameras\)' "$logs/libcamera.log")"
    frames_out="$(stat_of "$logs/libcamera.json" frames_out)"
    if [[ -n "$media" && "$handlers" == *PipelineHandlerUVC* && -n "$said" && $alive == yes && $rc -eq 0 && "${frames_out:-0}" -gt 0 ]]; then
        pass libcamera_enumeration "libcamera's camera manager found vivid's media device through udev ($media) and tried its handlers ($handlers); none claims it, so the firmware says '$said' and runs on with the status card ($frames_out frames out), then stops cleanly"
    else
        fail libcamera_enumeration "media device '${media:-not seen}', said '${said:-nothing}', alive=$alive rc=$rc, frames out ${frames_out:-none} (see logs/libcamera.log)"
    fi
else
    fail libcamera_enumeration "vivid registered no media device"
fi

# --- the loopback sink: v4l2loopback (built by dkms for this kernel) with the package's modprobe.d
# options. The firmware writes the test pattern at 25 FPS (not v4l2loopback's default 30, so the rate
# is seen to be the firmware's); three readers come and go while it runs: v4l2-ctl, ffmpeg, and a
# GStreamer v4l2src pipeline as a browser-like consumer.
if modprobe v4l2loopback >"$logs/loopback.log" 2>&1; then
    udevadm settle || true
    loop="$(node_named moodcam)" || loop=""
    if [[ -z "$loop" ]]; then
        fail loopback "v4l2loopback loaded, but no node named 'moodcam' (the package's options: $(cat /usr/lib/modprobe.d/moodcam-v4l2loopback.conf 2>/dev/null | grep options))"
    else
        printf '[input]\nsource = "test-pattern"\nwidth = 640\nheight = 480\nfps = 25.0\nrealtime = true\n[output]\nsink = "v4l2:%s"\n' "$loop" >/tmp/loopback.toml
        moodcam --config /tmp/loopback.toml --stats >"$logs/loopback.json" 2>>"$logs/loopback.log" &
        writer=$!
        sleep 10
        # exclusive_caps=1: the node offers capture only while a writer has it.
        fmt="$(v4l2-ctl -d "$loop" --get-fmt-video 2>&1)"
        parm="$(v4l2-ctl -d "$loop" --get-parm 2>&1)"
        rm -f "$out"/loopback*.yuyv
        timeout 60 v4l2-ctl -d "$loop" --stream-mmap --stream-count=5 --stream-to="$out/loopback.yuyv" >>"$logs/loopback.log" 2>&1
        read_rc=$?
        sleep 2
        timeout 60 ffmpeg -hide_banner -nostdin -f v4l2 -i "$loop" -frames:v 5 -f rawvideo "$out/loopback_ffmpeg.yuyv" >"$logs/loopback_ffmpeg.log" 2>&1
        ffmpeg_rc=$?
        sleep 2
        timeout 60 gst-launch-1.0 -q v4l2src device="$loop" num-buffers=5 ! video/x-raw,format=YUY2,width=640,height=480 ! \
            filesink location="$out/loopback_gst.yuyv" >"$logs/loopback_gst.log" 2>&1
        gst_rc=$?
        sleep 2
        stop_firmware "$writer"
        writer_rc=$rc
        bytes="$(stat -c %s "$out/loopback.yuyv" 2>/dev/null || echo 0)"
        ffmpeg_bytes="$(stat -c %s "$out/loopback_ffmpeg.yuyv" 2>/dev/null || echo 0)"
        gst_bytes="$(stat -c %s "$out/loopback_gst.yuyv" 2>/dev/null || echo 0)"
        wh="$(sed -n 's#.*Width/Height *: *\([0-9]*\)/\([0-9]*\).*#\1x\2#p' <<<"$fmt")"
        fourcc="$(sed -n "s#.*Pixel Format *: *'\([A-Z0-9]*\)'.*#\1#p" <<<"$fmt")"
        rate="$(sed -n 's#.*Frames per second: *\([0-9.]*\).*#\1#p' <<<"$parm")"
        stream="$(grep -m1 'Stream #0:0: Video:' "$logs/loopback_ffmpeg.log" | sed 's/^ *//')"
        frame_bytes=$((640 * 480 * 2))
        if [[ $read_rc -eq 0 && "$wh $fourcc" == "640x480 YUYV" && "$rate" == 25.000 && $bytes -eq $((5 * frame_bytes)) ]]; then
            pass loopback "v4l2-ctl took 5 frames of $wh $fourcc at $rate FPS ($bytes bytes) from $loop while the firmware wrote"
        else
            fail loopback "v4l2-ctl rc $read_rc, format '$wh $fourcc' at '${rate}' FPS, $bytes bytes (see logs/loopback.log)"
        fi
        if [[ $ffmpeg_rc -eq 0 && "$stream" == *", yuyv422, 640x480, "*", 25 fps,"* && $ffmpeg_bytes -eq $((5 * frame_bytes)) ]]; then
            pass loopback_ffmpeg "ffmpeg -f v4l2 read 5 frames ($ffmpeg_bytes bytes): $stream"
        else
            fail loopback_ffmpeg "ffmpeg rc $ffmpeg_rc, stream '${stream:-none}', $ffmpeg_bytes bytes (see logs/loopback_ffmpeg.log)"
        fi
        if [[ $gst_rc -eq 0 && $gst_bytes -eq $((5 * frame_bytes)) ]]; then
            pass loopback_gstreamer "gst-launch-1.0 v4l2src negotiated YUY2 640x480 and took 5 buffers ($gst_bytes bytes)"
        else
            fail loopback_gstreamer "gst-launch-1.0 rc $gst_rc, $gst_bytes bytes (see logs/loopback_gst.log)"
        fi
        # Readers that open, stream and close must not hold the writer up: no failed write, and no
        # write that waited anywhere near a second.
        sink_errors="$(stat_of "$logs/loopback.json" sink_errors)"
        out_max="$(grep -o '"output":{[^}]*' "$logs/loopback.json" | grep -o '"max_ms":[0-9.]*' | cut -d: -f2)"
        frames_out="$(stat_of "$logs/loopback.json" frames_out)"
        if [[ $alive == yes && $writer_rc -eq 0 && "${sink_errors:-1}" -eq 0 && "${frames_out:-0}" -gt 0 ]] &&
            awk -v m="${out_max:-1e9}" 'BEGIN { exit !(m < 500) }'; then
            pass loopback_readers "three readers came and went; the writer ran on ($frames_out frames out, 0 write errors, longest write ${out_max} ms) and stopped cleanly"
        else
            fail loopback_readers "writer alive=$alive rc=$writer_rc, frames out ${frames_out:-none}, write errors ${sink_errors:-none}, longest write ${out_max:-none} ms"
        fi
    fi
else
    fail loopback "modprobe v4l2loopback: $(tail -2 "$logs/loopback.log" | tr '\n' ' ')"
fi

# --- DRM/KMS: the HDMI sink on the two virtual cards qemu gives (-vga std: bochs-drm; -device
# virtio-gpu-pci: virtio_gpu). Neither has a vblank: flips complete as fast as they are queued, so
# the frame rate must come from the camera, not from the display.
# The card whose DRM driver matches: bochs-drm drives its PCI device; virtio_gpu drives the virtio
# device below virtio-pci's.
card_of() {
    local c d
    for c in /sys/class/drm/card[0-9]; do
        for d in "$c/device" "$c"/device/virtio[0-9]*; do
            [[ -e "$d/driver" && "$(basename "$(readlink -f "$d/driver")")" == $1 ]] && { echo "/dev/dri/$(basename "$c")"; return 0; }
        done
    done
    return 1
}
# "fb-id allocator size" of the card's first plane on a CRTC, from the kernel's own atomic state
# (debugfs): "37 [fbcon] 1280x800" for the console.
mountpoint -q /sys/kernel/debug || mount -t debugfs none /sys/kernel/debug
crtc_state() {
    awk '/^plane\[/ { on = 0 } /^\tcrtc=crtc-/ { on = 1 } on && /^\tfb=/ { fb = substr($1, 4) }
        on && /allocated by = / { sub(/.*allocated by = /, ""); by = $0 } on && /^\t\tsize=/ { print fb, by, substr($1, 6); exit }' \
        "/sys/kernel/debug/dri/${1#/dev/dri/card}/state" 2>/dev/null
}
# One frame of what the CRTC scans out, through ffmpeg's kmsgrab (the kernel's own framebuffer,
# mapped as a dmabuf), as raw BGR0 at the mode's size; then, by signalstats, whether the frame sits
# letterboxed where the sink puts it: the bars black (Y at most 17, no saturation), the picture
# between them in colour.
grab_letterbox() { # CARD WIDTH HEIGHT RECT_X RECT_WIDTH OUT
    local card="$1" w="$2" h="$3" x="$4" rw="$5" out="$6" bar stats_bar stats_pic
    ffmpeg -loglevel error -y -device "$card" -f kmsgrab -i - -frames:v 1 -vf 'hwdownload,format=bgr0' -f rawvideo "$out.raw" \
        2>"$out.log" || {
        # bochs-drm's buffers live in VRAM, which the kernel cannot export (PRIME: ENOSYS).
        grep -q 'Failed to get PRIME fd' "$out.log" && { echo "$(basename "$card")'s framebuffers cannot be exported as dmabufs (PRIME: $(grep -o 'Function not implemented' "$out.log" | head -1)), so kmsgrab cannot map them"; return 2; }
        echo "kmsgrab failed: $(head -c 300 "$out.log")"; return 1; }
    bar=$((x > 8 ? x - 4 : 0))
    [[ $bar -gt 0 ]] || { echo "no bar to look at (picture at x $x)"; return 1; }
    stats() { ffmpeg -loglevel error -f rawvideo -pix_fmt bgr0 -s "${w}x$h" -i "$out.raw" \
        -vf "crop=$1:$h:$2:0,signalstats,metadata=print:file=-" -f null - 2>/dev/null | tr '\n' ' '; }
    stats_bar="$(stats "$bar" 0)"
    stats_pic="$(stats $((rw - 16)) $((x + 8)))"
    val() { sed -n "s/.*lavfi.signalstats.$1=\([0-9.]*\).*/\1/p" <<<"$2"; }
    local bar_y bar_sat pic_sat
    bar_y="$(val YMAX "$stats_bar")"; bar_sat="$(val SATMAX "$stats_bar")"; pic_sat="$(val SATAVG "$stats_pic")"
    echo "bar Y max ${bar_y:-?} saturation max ${bar_sat:-?}, picture saturation mean ${pic_sat:-?}"
    [[ -n "$bar_y" && -n "$pic_sat" ]] && awk -v y="$bar_y" -v s="$bar_sat" -v p="$pic_sat" 'BEGIN { exit !(y <= 17 && s <= 2 && p >= 20) }'
}
# The sink on a card: HDMI through dumb buffers (hdmi:) or drawn by GLES into GBM buffers (hdmi-gl:).
drm_case() { # NAME CARD SINK
    local name="$1" card="$2" sink="$3" conn_dir connector preferred before during after pid grabbed=""
    conn_dir="$(for d in /sys/class/drm/"$(basename "$card")"-*; do [[ "$(cat "$d/status")" == connected ]] && echo "$d" && break; done)"
    connector="${conn_dir##*/$(basename "$card")-}"
    preferred="$(head -1 "$conn_dir/modes" 2>/dev/null)"
    before="$(crtc_state "$card")"
    printf '[input]\nsource = "test-pattern"\nwidth = 640\nheight = 480\nfps = 30.0\nrealtime = true\n[output]\nsink = "%s:%s"\n' "$sink" "$card" >/tmp/drm.toml
    moodcam --config /tmp/drm.toml --stats >"$logs/$name.json" 2>"$logs/$name.log" &
    pid=$!
    # Sampled until the firmware's framebuffer is on the CRTC (under TCG it starts in 5-10 s), then
    # a few seconds of frames, one of them grabbed, then SIGTERM as systemd stops it.
    during="$before"
    for _ in $(seq 1 60); do
        kill -0 "$pid" 2>/dev/null || break
        during="$(crtc_state "$card")"
        [[ "$during" != "$before" ]] && break
        sleep 0.5
    done
    sleep 2
    # 640x480 on the preferred mode: the width the sink's fitRect() gives, centred.
    local mw="${preferred%x*}" mh="${preferred#*x}" rw rx
    rw=$(((2 * 640 * mh + 480) / 960)); [[ $rw -gt $mw ]] && rw=$mw
    rx=$(((mw - rw) / 2))
    if kill -0 "$pid" 2>/dev/null; then
        grabbed="$(grab_letterbox "$card" "$mw" "$mh" "$rx" "$rw" "$logs/$name-grab")"
        case $? in
        0) grabbed="ok: $grabbed" ;;
        2) grabbed="skip: $grabbed" ;;
        *) grabbed="bad: ${grabbed:-no output}" ;;
        esac
    fi
    sleep 1
    stop_firmware "$pid"
    after="$(crtc_state "$card")"
    local opened summary shown dropped flips frames_out
    opened="$(grep -o 'output: hdmi on [^"]* Hz[^"]*' "$logs/$name.log" | head -1)"
    summary="$(grep -o 'output: hdmi on [^"]*page flips completed [0-9]*' "$logs/$name.log" | head -1)"
    shown="$(sed -n 's/.*frames shown \([0-9]*\).*/\1/p' <<<"$summary")"
    dropped="$(sed -n 's/.*dropped \([0-9]*\).*/\1/p' <<<"$summary")"
    flips="$(sed -n 's/.*page flips completed \([0-9]*\).*/\1/p' <<<"$summary")"
    frames_out="$(stat_of "$logs/$name.json" frames_out)"
    # Every frame out was flipped to, every flip but the last one was reported done, none dropped.
    if [[ $rc -eq 0 && "$opened" == *"$card $connector $preferred "* && -n "$shown" && "$shown" -eq "${frames_out:--1}" &&
        "$dropped" -eq 0 && "$flips" -ge $((shown - 1)) && "$shown" -gt 0 ]]; then
        pass "$name" "${opened#output: } (the connected connector, its preferred mode); $shown frames shown, $flips flips completed, 0 dropped"
    else
        fail "$name" "rc $rc, opened '${opened:-nothing}' (expected $card $connector $preferred), '${summary:-no summary}', frames out ${frames_out:-none} (see logs/$name.log: $(grep -m1 -i 'error\|fail' "$logs/$name.log" | head -c 300))"
    fi
    # While the firmware runs the CRTC shows its framebuffers; at exit the console's again.
    if [[ -n "$before" && "$after" == "$before" && "$during" == *" moodcam "* ]]; then
        pass "${name}_console" "the plane showed the firmware's framebuffer while it ran (fb, owner, size: $during) and the console's again at exit ($after)"
    else
        fail "${name}_console" "CRTC before '${before:-none}', during '${during:-none}', after '${after:-none}'"
    fi
    # The GPU path takes frames through dmabufs where the card's EGL can import them.
    if [[ "$sink" == hdmi-gl ]]; then
        local path
        path="$(grep -o 'frames through dmabufs\|frames uploaded ([^)]*)' <<<"$opened" | head -1)"
        if [[ "$path" == "frames through dmabufs" ]]; then
            pass "${name}_dmabuf" "frames through dmabufs: two dumb buffers of the card exported with PRIME and imported with EGL_EXT_image_dma_buf_import, every frame written into one and drawn from its image"
        elif [[ "$card" == "$(card_of virtio_gpu)" ]]; then
            fail "${name}_dmabuf" "virtio_gpu's EGL imported dmabufs before; now: ${path:-no frame path in '$opened'}"
        else
            skip "${name}_dmabuf" "${path:-no frame path logged}"
        fi
    fi
    if [[ "$grabbed" == ok:* ]]; then
        pass "${name}_content" "the scanned-out frame (kmsgrab) has the picture letterboxed at x $rx, $rw wide, in $preferred: ${grabbed#ok: }"
    elif [[ "$grabbed" == skip:* ]]; then
        skip "${name}_content" "${grabbed#skip: }; the virtio_gpu case reads the same sink's frame back"
    else
        fail "${name}_content" "the scanned-out frame: ${grabbed:-not grabbed, the firmware had stopped}"
    fi
}
for drv in 'bochs*' virtio_gpu; do
    card="$(card_of "$drv")" || card=""
    if [[ -z "$card" ]]; then
        fail "drm_${drv//\*/}" "no DRM card driven by $drv ($(for c in /sys/class/drm/card[0-9]; do echo -n "${c##*/}: $(readlink -f "$c/device/driver") $(grep DRIVER "$c/device/uevent") "; done))"
        continue
    fi
    drm_case "drm_${drv//\*/}" "$card" hdmi
    drm_case "drm_gl_${drv//\*/}" "$card" hdmi-gl
done

# --- GPIO buttons: a gpio-sim chip (the module built for this kernel with the image, as Debian
# 12's config lacks gpio-sim and irq_sim). Its lines are pulled from sysfs as a button would pull
# them; the firmware requests them with a pull-up, so a press is a pull-down.
gpio_ko=/usr/local/lib/moodcam-vm/gpio-sim.ko
gpio_cfs=/sys/kernel/config/gpio-sim/moodcam
if [[ ! -f $gpio_ko ]]; then
    fail buttons "no gpio-sim module in the image ($gpio_ko)"
elif ! insmod "$gpio_ko" 2>"$logs/buttons.log"; then
    fail buttons "insmod gpio-sim: $(cat "$logs/buttons.log")"
else
    mountpoint -q /sys/kernel/config || mount -t configfs none /sys/kernel/config
    mkdir -p "$gpio_cfs/gpio-bank0"
    echo 32 >"$gpio_cfs/gpio-bank0/num_lines"
    echo 1 >"$gpio_cfs/live"
    chip="$(cat "$gpio_cfs/gpio-bank0/chip_name")"
    sim="/sys/devices/platform/$(cat "$gpio_cfs/dev_name")/$chip"
    pull() { echo "pull-$2" >"$sim/sim_gpio$1/pull"; }
    press() { pull "$1" down; sleep "$2"; pull "$1" up; sleep 1; }
    # The shipped button map (17 happy, 27 sad, 24 next; long press: passthrough), the LED on line 5.
    sed -e "s/^chip = .*/chip = \"$chip\"/" -e 's/^led_line = .*/led_line = 5/' \
        -e 's/^health_interval_s = .*/health_interval_s = 1/' -e 's/^source = .*/source = "test-pattern"/' \
        -e 's/^realtime = .*/realtime = true/' -e 's/^width = .*/width = 640/' -e 's/^height = .*/height = 480/' \
        -e 's#^sink = .*#sink = "/tmp/buttons-frames/"#' /etc/moodcam/moodcam.toml >/tmp/buttons.toml
    moodcam --config /tmp/buttons.toml >"$logs/buttons.out" 2>>"$logs/buttons.log" &
    pid=$!
    for _ in $(seq 1 60); do grep -q 'moodcam: running' "$logs/buttons.log" && break; sleep 0.5; done
    led_on="$(cat "$sim/sim_gpio5/value")"
    press 27 0.2
    press 17 0.2
    press 24 0.2
    press 24 1.6
    led_passthrough="$(cat "$sim/sim_gpio5/value")"
    press 24 1.6
    led_back="$(cat "$sim/sim_gpio5/value")"
    # The chip goes away under the running firmware.
    echo 0 >"$gpio_cfs/live"
    sleep 1
    gone_at="$(ls /tmp/buttons-frames | wc -l)"
    sleep 5
    after_gone="$(ls /tmp/buttons-frames | wc -l)"
    stop_firmware "$pid"
    seen="$(grep -o 'button [0-9]*: expression [a-z, ]*' "$logs/buttons.log" | paste -sd'|')"
    want='button 1: expression sad|button 0: expression happy|button 4: expression sad|button 4: expression sad, passthrough|button 4: expression sad'
    if [[ "$seen" == "$want" && "$led_on" == 1 && "$led_passthrough" == 0 && "$led_back" == 1 ]]; then
        pass buttons "on $chip: short presses of lines 27, 17, 24 gave sad, happy, next (sad); a 1.6 s hold of 24 passthrough and back; the LED on line 5 read $led_on, $led_passthrough, $led_back"
    else
        fail buttons "on $chip: seen '${seen:-nothing}', expected '$want'; LED $led_on/$led_passthrough/$led_back (expected 1/0/1) (see logs/buttons.log)"
    fi
    # Frames went on after the chip was gone (the output folder kept filling), and it was said once.
    warned="$(grep -o 'warning: buttons.*' "$logs/buttons.log")"
    if [[ $alive == yes && $rc -eq 0 && "$warned" == *"buttons off: "*"the chip is gone" && $(wc -l <<<"$warned") -eq 1 &&
        $after_gone -gt $gone_at ]]; then
        pass buttons_gone "the chip removed mid-run, said once: '$warned'; frames went on ($gone_at written then, $after_gone 5 s later), exit 0 on SIGTERM"
    else
        fail buttons_gone "alive=$alive rc=$rc, warnings '${warned:-none}', frames $gone_at then ${after_gone} (see logs/buttons.log)"
    fi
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

# --- moodcam-health: the timer is installed and scheduled, and the check it runs reports the
# restart the watchdog caused above.
# As the README's deployment enables it.
systemctl enable --now moodcam-health.timer >/dev/null 2>&1
enabled="$(systemctl is-enabled moodcam-health.timer 2>&1)"
next="$(systemctl show -p NextElapseUSecMonotonic --value moodcam-health.timer)"
systemctl start moodcam-health.service >/dev/null 2>&1
health_rc=$?
journalctl -u moodcam-health.service --no-pager -o cat >"$logs/health.log" 2>&1
verdict="$(grep -m1 '^unhealthy: ' "$logs/health.log")"
if [[ "$enabled" == enabled && -n "$next" && "$next" != 0 && $health_rc -ne 0 && "$verdict" == *watchdog* ]]; then
    pass health_timer "moodcam-health.timer enabled, next run in $next; its check failed the unit with '$verdict'"
else
    fail health_timer "timer '$enabled' next '${next}', check rc $health_rc, verdict '${verdict:-none}' (see logs/health.log)"
fi

# --- the hardening as shipped: the unit's own sandbox (a drop-in replaces only what it runs) opens
# the devices the box needs and no others, reads its config and models, and writes nowhere that
# lasts. tty1 and vda are opened up to everyone first, so only the unit's device policy stands in
# the way.
probe=/usr/local/lib/moodcam-probe
cat >"$probe" <<'PROBE'
#!/bin/bash
opens() { if { exec 3<>"$1"; } 2>/dev/null; then exec 3<&-; echo "open $1 yes"; else echo "open $1 no"; fi; }
reads() { if head -c1 "$1" >/dev/null 2>&1; then echo "read $1 yes"; else echo "read $1 no"; fi; }
writes() { if { : >"$1/.moodcam-probe"; } 2>/dev/null; then rm -f "$1/.moodcam-probe"; echo "write $1 yes"; else echo "write $1 no"; fi; }
for d in "$@"; do opens "$d"; done
reads /etc/moodcam/moodcam.toml
reads /usr/share/moodcam/models/landmarks.mcm
for d in /etc/moodcam /usr/share/moodcam /var/lib /var/log /root /home /tmp; do writes "$d"; done
PROBE
chmod 755 "$probe"
chmod 666 /dev/tty1 /dev/vda
cap="$(node_named vivid-000-vid-cap)" || cap=""
card="$(card_of 'bochs*')" || card=""
mkdir -p /run/systemd/system/moodcam.service.d
printf '[Service]\nType=oneshot\nExecStart=\nExecStart=%s %s %s /dev/tty1 /dev/vda\nWatchdogSec=0\nRestart=no\n' \
    "$probe" "$cap" "$card" >/run/systemd/system/moodcam.service.d/probe.conf
systemctl daemon-reload
systemctl reset-failed moodcam.service >/dev/null 2>&1 || true
t0="$(date '+%Y-%m-%d %H:%M:%S')"
systemctl start moodcam.service >/dev/null 2>&1
journalctl -u moodcam.service --since "$t0" --no-pager -o cat >"$logs/hardening.log" 2>&1
rm -f /run/systemd/system/moodcam.service.d/probe.conf
systemctl daemon-reload
chmod 660 /dev/tty1 /dev/vda
policy="$(systemctl show -p DevicePolicy --value moodcam.service)"
want="open $cap yes|open $card yes|open /dev/tty1 no|open /dev/vda no|read /etc/moodcam/moodcam.toml yes|read /usr/share/moodcam/models/landmarks.mcm yes|write /etc/moodcam no|write /usr/share/moodcam no|write /var/lib no|write /var/log no|write /root no|write /home no|write /tmp yes"
got="$(grep -E '^(open|read|write) ' "$logs/hardening.log" | paste -sd'|')"
if [[ -n "$cap" && -n "$card" && "$got" == "$want" && "$policy" == closed ]]; then
    pass hardening "DevicePolicy=closed: opens $cap and $card, not tty1 or vda (both mode 666 for the test); reads its config and models; writes only its private /tmp"
else
    fail hardening "policy '$policy'; expected '$want', got '${got:-nothing}' (see logs/hardening.log)"
fi

echo "$status" >"$out/suite.status"
exit "$status"
