#!/usr/bin/env bash
# preview: --preview SECONDS rewrites OUT.preview.png and OUT.exr (haze:complete 0) while the
# render runs. Polled while a long render runs, the preview PNG, whenever it exists, is a
# whole, valid PNG of the frame's size (every chunk's CRC right, its pixels inflating to
# height·(1 + 3·width) bytes): written beside and renamed, it is never seen half-written;
# the EXR beside it is a preview (haze:complete 0) whose every 16x16 tile holds one sample
# count (spp.Y): no tile is read in the middle of its fold. The render is then stopped
# (SIGINT), so the test takes as long as the first previews and no longer, on any machine;
# the stopped run leaves the final preview. --preview needs OUT to be a file, a positive
# number of seconds, and one process.
# Run as: bash preview.sh <haze binary> <source dir> <build dir>
. "${BASH_SOURCE%/*}/lib/common.sh" preview "$@"
EXR_TOOL="$SRC/tests/cli/lib/exr_tool.py"

cat >scene.json <<'EOF'
{"format": "haze-1",
 "render": {"width": 48, "height": 40, "spp": 1000000, "max_depth": 8, "seed": 4, "threads": 2, "aovs": ["spp"]},
 "camera": {"fov": 40, "transform": [{"look_at": {"eye": [0, 0, 6], "target": [0, 0, 0]}}]},
 "lights": [{"type": "distant", "direction": [-0.5, -0.6, -0.6], "irradiance": [5, 4.7, 4.2]},
            {"type": "environment", "radiance": [0.16, 0.26, 0.52]}],
 "volumes": [{"density": {"type": "noise", "bounds": [[-2, -1.5, -1.5], [2, 1.5, 1.5]],
                          "frequency": 1.2, "octaves": 3, "seed": 3, "coverage": 0.7},
              "density_scale": 6, "albedo": [0.9, 0.9, 0.9]}]}
EOF

# png_ok FILE W H: a complete PNG of W x H 8-bit RGB pixels
png_ok() {
    python3 - "$@" <<'PY'
import struct, sys, zlib
path, w, h = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
b = open(path, 'rb').read()
if b[:8] != b'\x89PNG\r\n\x1a\n':
    sys.exit('no PNG signature')
i, idat, size, end = 8, b'', None, False
while i + 8 <= len(b):
    (n,) = struct.unpack('>I', b[i:i + 4])
    kind, data = b[i + 4:i + 8], b[i + 8:i + 8 + n]
    (crc,) = struct.unpack('>I', b[i + 8 + n:i + 12 + n])
    if len(data) != n or zlib.crc32(kind + data) != crc:
        sys.exit('chunk %r: bad length or CRC' % kind)
    if kind == b'IHDR':
        size = struct.unpack('>IIBB', data[:10])
    elif kind == b'IDAT':
        idat += data
    elif kind == b'IEND':
        end = True
    i += 12 + n
if not end or size != (w, h, 8, 2):
    sys.exit('no IEND, or IHDR %r' % (size,))
if len(zlib.decompress(idat)) != h * (1 + 3 * w):
    sys.exit('pixels do not inflate to the frame')
PY
}

# tiles_even EXR: every 16x16 tile of spp.Y (the last value oiiotool dumps: it puts R, G, B,
# A first) holds one value
tiles_even() {
    oiiotool --dumpdata "$1" 2>/dev/null | python3 -c '
import re, sys
tiles = {}
for line in sys.stdin:
    m = re.match(r"\s*Pixel \((\d+), (\d+)\):(.*)", line)
    if m:
        x, y, v = int(m.group(1)), int(m.group(2)), float(m.group(3).split()[-1])
        tiles.setdefault((x // 16, y // 16), set()).add(v)
sys.exit(0 if tiles and all(len(v) == 1 for v in tiles.values()) else 1)'
}

"$HAZE" render scene.json -o out.exr --preview 0.2 -q >"$TMP/stdout" 2>"$TMP/stderr" </dev/null &
pid=$!
seen=0 broken=0 polls=0
while [ $polls -lt 12000 ] && kill -0 $pid 2>/dev/null; do # 120 s at most
    if [ -e out.preview.png ]; then
        cp out.preview.png snap.png 2>/dev/null && cp out.exr snap.exr 2>/dev/null || continue
        if ! why=$(png_ok snap.png 48 40 2>&1); then
            broken=$((broken + 1))
            bad "a preview PNG read while rendering is not whole: $why"
        elif kill -0 $pid 2>/dev/null; then
            seen=$((seen + 1))
            [ $seen -ge 3 ] && break
        fi
    fi
    sleep 0.01
    polls=$((polls + 1))
done
if [ $seen -ge 3 ] && [ $broken -eq 0 ]; then ok; else bad "a valid preview while the render ran: seen $seen times in $polls polls, $broken broken: $(cat "$TMP/stderr")"; fi
# the EXR beside it is a preview, an even image
if [ "$(python3 "$EXR_TOOL" attr snap.exr haze:complete)" = 0 ]; then ok; else bad "the preview EXR says haze:complete $(python3 "$EXR_TOOL" attr snap.exr haze:complete)"; fi
if command -v oiiotool >/dev/null; then
    if tiles_even snap.exr; then ok; else bad "a tile of the preview EXR holds two sample counts"; fi
fi
kill -INT $pid 2>/dev/null
wait $pid
RC=$?
if [ "$RC" -eq 130 ] && png_ok out.preview.png 48 40 && [ -f out.exr.ckpt ]; then ok; else bad "stopped: exit $RC (expected 130): $(cat "$TMP/stderr")"; fi

# what --preview needs
expect_error "--preview 0" "--preview: expected a positive number of seconds" render scene.json --preview 0
expect_error "--preview x" "--preview: expected a positive number of seconds" render scene.json --preview x
expect_error "--preview to a device" "--preview: the preview rewrites the EXR and OUT.preview.png beside it, and /dev/null is not a file" \
    render scene.json -o /dev/null --preview 1
finish
