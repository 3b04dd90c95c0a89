#!/usr/bin/env bash
# `airec dataset video` as a user runs it: an episode recorded by the real recorder (images that change from
# sample to sample, odd sizes so the padding is exercised) becomes an MP4 whose frame count, size and rate
# ffprobe confirms and whose frames differ as the samples do; each refusal exits non-zero with its message.
# Usage: dataset_video_test.sh AIREC RECORD_TEST_EPISODES PYTHON3
set -u
AIREC=$1
RECORD=$2
PY=$3
source "$(dirname "$0")/../cli/check_lib.sh"

for tool in ffmpeg ffprobe; do
  command -v $tool >/dev/null || { echo "FAIL: $tool is not installed (Debian package ffmpeg, scripts/install-deps.sh)"; exit 1; }
done

steps=12 image_h=25 image_w=33   # three cameras of 25 x 33: tiled 99 x 25, padded to even 100 x 26
ds=$tmp/ds
"$RECORD" "$ds" 1 $steps 0 0 $image_h $image_w >/dev/null || { echo "FAIL: recording the test episode"; exit 1; }
episode=$ds/episode_0.hdf5
tiled_w=$((3 * image_w)); tiled_w=$((tiled_w + tiled_w % 2))
tiled_h=$((image_h + image_h % 2))

# probe FILE KEY: one field of the video stream (-count_frames decodes every frame to count them).
probe() { ffprobe -v error -count_frames -select_streams v:0 -show_entries stream="$2" -of csv=p=0 "$1"; }
# frame FILE N OUT: frame N decoded to raw RGB.
frame() { ffmpeg -v error -i "$1" -vf "select=eq(n\\,$2)" -vsync 0 -frames:v 1 -f rawvideo -pix_fmt rgb24 -y "$3"; }
# expect NAME GOT WANT
expect() {
  if [ "$2" = "$3" ]; then echo "ok   $1"; passed=$((passed+1)); else echo "FAIL $1: $2, want $3"; fail=$((fail+1)); fi
}

check help 0 'ffmpeg program \(Debian package ffmpeg' -- "$AIREC" dataset video --help
check help-lists-video 0 'video' -- "$AIREC" dataset --help
check video 0 "wrote $ds/episode_0.mp4: $steps frames, ${tiled_w}x${tiled_h} px, 50 fps" -- "$AIREC" dataset video "$episode"
video=$ds/episode_0.mp4
expect frames "$(probe "$video" nb_read_frames)" $steps
expect width "$(probe "$video" width)" $tiled_w
expect height "$(probe "$video" height)" $tiled_h
expect codec "$(probe "$video" codec_name)" h264
expect rate "$(probe "$video" r_frame_rate)" 50/1
frame "$video" 0 "$tmp/f0.rgb"; frame "$video" 1 "$tmp/f1.rgb"; frame "$video" $((steps - 1)) "$tmp/flast.rgb"
expect frame-bytes "$(stat -c %s "$tmp/f0.rgb")" $((tiled_w * tiled_h * 3))
if cmp -s "$tmp/f0.rgb" "$tmp/f1.rgb" || cmp -s "$tmp/f1.rgb" "$tmp/flast.rgb"; then
  echo "FAIL frames-differ: consecutive decoded frames are identical"; fail=$((fail+1))
else
  echo "ok   frames-differ"; passed=$((passed+1))
fi
# Each decoded frame is its own sample's images. The recorder's test pixels are a function of the row that
# looks like noise, which H.264 keeps only roughly; so a copy of the episode gets smooth pictures (a square
# moving across a gradient whose blue grows sample by sample), and of every sample, frame k must be clearly
# closest to sample k (by mean absolute difference, at most 0.8 of the next closest: the encoding is lossy).
cp "$episode" "$tmp/smooth.hdf5"
"$PY" - "$tmp/smooth.hdf5" <<'PY' || { echo "FAIL: h5py could not rewrite the images"; exit 1; }
import sys, numpy as np, h5py
with h5py.File(sys.argv[1], "r+") as f:
    for c, name in enumerate(f.attrs["camera_names"]):
        images = f["observations/images/" + (name.decode() if isinstance(name, bytes) else name)]
        t, h, w, _ = images.shape
        y, x = np.mgrid[0:h, 0:w]
        for row in range(t):
            picture = np.zeros((h, w, 3), np.uint8)
            picture[..., 0] = (x * 255 // w).astype(np.uint8)
            picture[..., 1] = (y * 255 // h).astype(np.uint8)
            picture[..., 2] = 10 + 230 * row // max(t - 1, 1)  # brighter blue every sample
            left = (row * 2 + 9 * c) % (w - 8)
            picture[4:12, left:left + 8] = 255
            images[row] = picture
PY
check smooth-video 0 "wrote $tmp/smooth.mp4: $steps frames" -- "$AIREC" dataset video "$tmp/smooth.hdf5"
"$PY" - "$tmp/smooth.hdf5" "$tmp/smooth.mp4" $tiled_h $tiled_w $steps <<'PY' >"$tmp/content" 2>&1
import sys, subprocess, numpy as np, h5py
path, video, h, w, steps = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
with h5py.File(path, "r") as f:
    names = [n.decode() if isinstance(n, bytes) else n for n in f.attrs["camera_names"]]
    tiled = np.concatenate([f["observations/images/" + n][:] for n in names], axis=2).astype(float)
raw = subprocess.run(["ffmpeg", "-v", "error", "-i", video, "-f", "rawvideo", "-pix_fmt", "rgb24", "-"],
                     capture_output=True, check=True).stdout
frames = np.frombuffer(raw, np.uint8).reshape(-1, h, w, 3).astype(float)[:, : tiled.shape[1], : tiled.shape[2]]
print("decoded %d frames;" % len(frames), end=" ")
ok = len(frames) == steps
worst = 0.0
for k, decoded in enumerate(frames):
    errors = np.abs(tiled - decoded).mean(axis=(1, 2, 3))
    best, second = np.partition(errors, 1)[:2]
    worst = max(worst, best / second)
    ok = ok and errors.argmin() == k and best < 0.8 * second  # lossy: about 8 levels off on average
print("closest sample is its own for every frame, worst ratio to the next best %.2f" % worst)
sys.exit(0 if ok else 1)
PY
if [ $? = 0 ]; then echo "ok   frame-content: $(cat "$tmp/content")"; passed=$((passed+1)); else echo "FAIL frame-content"; cat "$tmp/content"; fail=$((fail+1)); fi

check exists 2 'episode_0.mp4 exists already \(--force replaces it\)' -- "$AIREC" dataset video "$episode"
check force 0 "wrote .*: $steps frames" -- "$AIREC" dataset video "$episode" --force
one_w=$((image_w + image_w % 2))
check one-camera 0 "${one_w}x${tiled_h} px, 10 fps .*cameras left_wrist$" -- "$AIREC" dataset video "$episode" --camera left_wrist --fps 10 --out "$tmp/left.mp4"
expect one-camera-width "$(probe "$tmp/left.mp4" width)" $one_w
expect one-camera-rate "$(probe "$tmp/left.mp4" r_frame_rate)" 10/1
expect one-camera-frames "$(probe "$tmp/left.mp4" nb_read_frames)" $steps
check two-cameras 0 "cameras right_wrist, head$" -- "$AIREC" dataset video "$episode" --camera right_wrist --camera head --out "$tmp/two.mp4"
check unknown-camera 2 "has no camera 'front'; its cameras: head, left_wrist, right_wrist" -- "$AIREC" dataset video "$episode" --camera front --out "$tmp/x.mp4"
check bad-fps 2 'fps' -- "$AIREC" dataset video "$episode" --fps -3 --out "$tmp/x.mp4"
check no-folder 2 'does not exist' -- "$AIREC" dataset video "$episode" --out "$tmp/none/x.mp4"
check missing 2 'no such file' -- "$AIREC" dataset video "$tmp/none.hdf5"
echo "not hdf5" >"$tmp/text.hdf5"
check not-hdf5 2 'not an HDF5 file' -- "$AIREC" dataset video "$tmp/text.hdf5"
"$PY" -c "
import sys, h5py, numpy as np
with h5py.File(sys.argv[1], 'w') as f:
    f.attrs['sim'] = True
    f['observations/qpos'] = np.zeros((4, 2))" "$tmp/act_only.hdf5"
check not-an-episode 2 'not an airec episode file' -- "$AIREC" dataset video "$tmp/act_only.hdf5"
# The same episode without cameras: the recorder's own file, its images and camera_names removed.
cp "$episode" "$tmp/blind.hdf5"
"$PY" -c "
import sys, h5py
with h5py.File(sys.argv[1], 'r+') as f:
    del f['observations/images']
    f.attrs['camera_names'] = []" "$tmp/blind.hdf5"
check no-camera 2 'has no camera \(its camera_names is empty\)' -- "$AIREC" dataset video "$tmp/blind.hdf5"
cp "$episode" "$tmp/episode_5.hdf5.partial"
check partial 2 "interrupted recording \(.partial\): run 'airec dataset recover" -- "$AIREC" dataset video "$tmp/episode_5.hdf5.partial"

# No ffmpeg on PATH, then an ffmpeg that fails: named, exit 1, no output left behind.
empty=$tmp/empty-path; mkdir -p "$empty"
check ffmpeg-missing 1 'ffmpeg is not installed .*Debian package ffmpeg' -- env PATH="$empty" "$AIREC" dataset video "$episode" --out "$tmp/m.mp4"
fake=$tmp/fake-ffmpeg; mkdir -p "$fake"
printf '#!/bin/sh\nhead -c 1000 >/dev/null\necho "first complaint" >&2\necho "Unknown encoder libx264" >&2\nexit 3\n' >"$fake/ffmpeg"
chmod +x "$fake/ffmpeg"
check ffmpeg-fails 1 'ffmpeg failed \(exit status 3\):' -- env PATH="$fake:/usr/bin:/bin" "$AIREC" dataset video "$episode" --out "$tmp/f.mp4"
check ffmpeg-fails-says 1 'Unknown encoder libx264' -- env PATH="$fake:/usr/bin:/bin" "$AIREC" dataset video "$episode" --out "$tmp/f.mp4"
if ls -A "$tmp" | grep -qE '^(m|f)\.mp4|\.encoding$'; then echo "FAIL no-leftover: $(ls -A "$tmp")"; fail=$((fail+1)); else echo "ok   no-leftover"; passed=$((passed+1)); fi

finish
