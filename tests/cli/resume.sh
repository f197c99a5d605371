#!/usr/bin/env bash
# resume: a render stopped by SIGINT, SIGTERM or --time-limit writes a valid EXR of what is
# done (haze:spp reached, haze:complete 0) and a checkpoint; haze render --resume finishes it
# bitwise equal to an uninterrupted render (also when resumed to a higher --spp, and after
# two interruptions, and from another folder), keeping the scene path as given and writing
# the PNG and statistics the first run asked for; damaged, stale or unknown checkpoints fail
# cleanly, those of formats 1 to 3 still resume; --frames redoes a stopped frame; --time-limit
# counts the whole run; --memory-limit fails a scene too big before rendering, with what the
# whole film needs.
# Run as: bash resume.sh <haze binary> <source dir> <build dir>
. "${BASH_SOURCE%/*}/lib/common.sh" resume "$@"
EXR_TOOL="$SRC/tests/cli/lib/exr_tool.py"

attr() { python3 "$EXR_TOOL" attr "$1" "$2"; }
same() { python3 "$EXR_TOOL" same "$1" "$2"; }

# The test scale (CI's sanitizer pass runs at 0.25) scales the samples, so that a render
# lasts a few seconds either way: long enough to be interrupted at 10%.
SCALE=${HAZE_TEST_SCALE:-1}
SPP=$(python3 -c "import sys; print(max(64, int(768 * float(sys.argv[1]))))" "$SCALE")
HALF=$((SPP / 2))

cat >scene.json <<EOF
{
 "format": "haze-1",
 "render": {"width": 64, "height": 48, "spp": $SPP, "max_depth": 8, "seed": 5, "threads": 2,
            "output": "out.exr", "aovs": ["albedo", "depth"]},
 "camera": {"type": "perspective", "fov": 40,
            "transform": [{"look_at": {"eye": [0, 0, 6], "target": [0, 0, 0], "up": [0, 1, 0]}}]},
 "lights": [{"type": "distant", "direction": [-0.5, -0.6, -0.6], "irradiance": [5, 4.7, 4.2]},
            {"type": "environment", "radiance": [0.16, 0.26, 0.52]}],
 "volumes": [{"density": {"type": "noise", "bounds": [[-2, -1.5, -1.5], [2, 1.5, 1.5]],
                          "frequency": 1.2, "octaves": 3, "seed": 3, "coverage": 0.7},
              "density_scale": 6, "albedo": [0.9, 0.9, 0.9]}]
}
EOF
# as the user gives it: relative (every EXR's haze:scene says "scene.json", resumed ones too)
SCENE=scene.json

# stat_of FILE KEY: an integer statistic.
stat_of() { sed -n "s/^ *\"$2\": \([0-9]*\),\{0,1\}$/\1/p" "$1"; }

# the reference: one uninterrupted render
run render "$SCENE" -o ref.exr --png -q
if [ "$RC" -eq 0 ] && [ "$(attr ref.exr haze:complete)" = 1 ] && [ "$(attr ref.exr haze:spp)" = "$SPP" ] &&
    [ "$(attr ref.exr haze:scene)" = scene.json ]; then ok; else bad "reference render: exit $RC, $ERR"; fi

# interrupt OUT SIGNAL ARGS...: starts a render, sends SIGNAL once the progress passes 10%,
# waits; leaves RC and ERR.
interrupt() {
    local sig=$1
    shift
    "$HAZE" "$@" >"$TMP/stdout" 2>"$TMP/stderr" </dev/null &
    local pid=$! waited=0
    while ! grep -q '^haze: [1-9][0-9]*%' "$TMP/stderr" 2>/dev/null && [ $waited -lt 6000 ]; do
        sleep 0.01
        waited=$((waited + 1))
    done
    kill -"$sig" $pid 2>/dev/null
    wait $pid
    RC=$?
    ERR=$(cat "$TMP/stderr")
}

# 1. SIGINT: exit 130, an EXR of fewer samples marked incomplete, a checkpoint
interrupt INT render "$SCENE" -o int.exr
spp_int=$(attr int.exr haze:spp 2>/dev/null)
if [ "$RC" -eq 130 ] && [ -f int.exr.ckpt ] && [ "$(attr int.exr haze:complete)" = 0 ] &&
    [ "$(attr int.exr haze:spp_target)" = "$SPP" ] && [ -n "$spp_int" ] && [ "$spp_int" -lt "$SPP" ]; then
    ok
else
    bad "SIGINT: exit $RC (expected 130), spp ${spp_int:-?} of $SPP, checkpoint $(ls int.exr.ckpt 2>&1); $ERR"
fi
if printf '%s\n' "$ERR" | grep -q "interrupted (SIGINT) .*resume with: haze render --resume int.exr.ckpt"; then ok; else bad "SIGINT message: $ERR"; fi
# the partial image is a real EXR: --frames' completeness check reads it and says it is partial
cp scene.json frame.0.json
run render "frame.%d.json" --frames 0:0 -o int.exr --time-limit 0.001
if [ "$RC" -eq 3 ] && ! printf '%s\n' "$ERR" | grep -q "skipped"; then ok; else bad "--frames over a stopped frame: exit $RC (expected 3, not skipped): $ERR"; fi

# 2. resume, interrupted again by SIGTERM, then resumed to the end: bitwise the reference
interrupt INT render "$SCENE" -o int2.exr
cp int2.exr.ckpt keep.ckpt
interrupt TERM render --resume int2.exr.ckpt
if [ "$RC" -eq 143 ] || [ "$RC" -eq 0 ]; then ok; else bad "SIGTERM during a resumed render: exit $RC: $ERR"; fi
if [ "$RC" -eq 143 ]; then
    if printf '%s\n' "$ERR" | grep -q "terminated (SIGTERM)"; then ok; else bad "SIGTERM message: $ERR"; fi
    run render --resume int2.exr.ckpt -q
fi
if [ "$RC" -eq 0 ] && same ref.exr int2.exr; then ok; else bad "interrupted twice and resumed: exit $RC, pixels differ from the uninterrupted render: $ERR"; fi
if [ ! -e int2.exr.ckpt ]; then ok; else bad "the finished checkpoint was not removed"; fi

# 3. --time-limit: exit 3, then resumed with the target raised from HALF to SPP spp; the
# resumed run writes the PNG and the statistics the first one asked for (the stopped run's
# PNG would otherwise stay, stale), and keeps the scene path as given (haze:scene, compared)
run render "$SCENE" -o tl.exr --spp $HALF --time-limit 0.2 -q --png --stats tl.json
if [ "$RC" -eq 3 ] && [ "$(attr tl.exr haze:complete)" = 0 ] && [ -f tl.exr.ckpt ] && [ -f tl.png ]; then ok; else bad "--time-limit: exit $RC (expected 3): $ERR"; fi
run render --resume tl.exr.ckpt --spp $SPP -q
if [ "$RC" -eq 0 ] && same ref.exr tl.exr; then ok; else bad "time-limited at $HALF spp, resumed to $SPP: exit $RC, not the uninterrupted render: $ERR"; fi
if cmp -s ref.png tl.png; then ok; else bad "the resumed run did not write its PNG (tl.png is not the uninterrupted render's)"; fi
if [ "$(stat_of tl.json spp)" = "$SPP" ] && grep -q '"scene": "scene.json"' tl.json; then ok; else bad "stats after resume: $(cat tl.json)"; fi
# resumed from another folder: the checkpoint's paths are absolute, the EXR's scene as given
run render "$SCENE" -o far.exr --time-limit 0.000001 -q
mkdir elsewhere
(cd elsewhere && "$HAZE" render --resume ../far.exr.ckpt -q >"$TMP/stdout" 2>"$TMP/stderr")
RC=$?
if [ "$RC" -eq 0 ] && same ref.exr far.exr && [ -z "$(ls elsewhere)" ]; then ok; else bad "resumed from another folder: exit $RC: $(cat "$TMP/stderr")"; fi

# checkpoint_format IN OUT FORMAT: IN (format 4) rewritten with header format FORMAT and its
# checksum redone; for "haze-checkpoint-1", "-2" and "-3", in their layout: the bfloat16
# spreads M2 of format 4 become sums of squares, M2 + sum²/n, and for format 3 the payload
# is compressed again as format 4's is (byte planes, deflated, in blocks of 4 MiB), with f32
# sums of squares; for formats 1 and 2 it is written out as raw u32 counts and doubles; and
# for format 1 without the keys it lacked
checkpoint_format() {
    python3 - "$@" <<'PY'
import json, struct, sys, zlib
src, dst, fmt = sys.argv[1:4]
b = open(src, 'rb').read()
(n,) = struct.unpack('<Q', b[8:16])
hdr = json.loads(b[16:16 + n])
body = b[16 + n:-8]
if fmt in ('haze-checkpoint-1', 'haze-checkpoint-2', 'haze-checkpoint-3'):
    raw, i = b'', 0
    while i < len(body):
        ulen, plen = struct.unpack('<II', body[i:i + 8])
        planes = zlib.decompress(body[i + 8:i + 8 + plen])
        m = ulen // 4
        raw += bytes(planes[k * m + j] for j in range(m) for k in range(4))
        i += 8 + plen
    npix = hdr['width'] * hdr['height']
    nch = len(hdr['channels'])
    counts = struct.unpack('<%dI' % npix, raw[:4 * npix])
    sums = struct.unpack('<%df' % (npix * nch), raw[4 * npix:4 * npix * (1 + nch)])
    m2 = struct.unpack('<%dH' % (npix * 4), raw[4 * npix * (1 + nch):4 * npix * (1 + nch) + 8 * npix])
    bf = lambda h: struct.unpack('<f', struct.pack('<I', h << 16))[0]
    sq = [bf(m2[p * 4 + c]) + (sums[p * nch + c] ** 2 / counts[p] if counts[p] else 0.0)
          for p in range(npix) for c in range(4)]
    if fmt == 'haze-checkpoint-3':
        raw = raw[:4 * npix * (1 + nch)] + struct.pack('<%df' % len(sq), *sq)
        body, at = b'', 0
        while at < len(raw):
            blk = raw[at:at + (1 << 22)]
            m = len(blk) // 4
            planes = bytes(blk[j * 4 + k] for k in range(4) for j in range(m))
            packed = zlib.compress(planes, 1)
            body += struct.pack('<II', len(blk), len(packed)) + packed
            at += len(blk)
    else:
        body = raw[:4 * npix] + struct.pack('<%dd' % len(sums), *sums) + struct.pack('<%dd' % len(sq), *sq)
        del hdr['compression']
hdr['format'] = fmt
if fmt == 'haze-checkpoint-1':
    for k in ('scene_given', 'png', 'stats'):
        del hdr[k]
text = json.dumps(hdr, separators=(',', ':')).encode()
body = b[:8] + struct.pack('<Q', len(text)) + text + body
h = 1469598103934665603
for c in body:
    h = ((h ^ c) * 1099511628211) & 0xffffffffffffffff
open(dst, 'wb').write(body + struct.pack('<Q', h))
PY
}
# checkpoints of format 1 (raw doubles, before PNG, statistics and the given scene path were
# kept) and 2 (raw doubles) still resume, to the same pixels: their doubles hold floats here
run render "$SCENE" -o v1.exr --time-limit 0.000001 -q --png
checkpoint_format v1.exr.ckpt v1.ckpt haze-checkpoint-1
run render --resume v1.ckpt -q
if [ "$RC" -eq 0 ] && python3 "$EXR_TOOL" same ref.exr v1.exr --ignore haze:scene; then ok; else bad "format 1 checkpoint: exit $RC: $ERR"; fi
run render "$SCENE" -o v2.exr --time-limit 0.3 -q
if [ "$RC" -eq 3 ]; then
    checkpoint_format v2.exr.ckpt v2.ckpt haze-checkpoint-2
    run render --resume v2.ckpt -q
    if [ "$RC" -eq 0 ] && same ref.exr v2.exr; then ok; else bad "format 2 checkpoint: exit $RC: $ERR"; fi
else
    bad "--time-limit 0.3 for the format 2 checkpoint: exit $RC (expected 3): $ERR"
fi
# and format 3 (compressed f32 sums of squares, before the spread was bfloat16)
run render "$SCENE" -o v3.exr --time-limit 0.3 -q
if [ "$RC" -eq 3 ]; then
    checkpoint_format v3.exr.ckpt v3.ckpt haze-checkpoint-3
    run render --resume v3.ckpt -q
    if [ "$RC" -eq 0 ] && same ref.exr v3.exr; then ok; else bad "format 3 checkpoint: exit $RC: $ERR"; fi
else
    bad "--time-limit 0.3 for the format 3 checkpoint: exit $RC (expected 3): $ERR"
fi
checkpoint_format v1.exr.ckpt v9.ckpt haze-checkpoint-9
expect_error "unknown checkpoint format" 'v9.ckpt: a checkpoint of format "haze-checkpoint-9", which this haze does not read' \
    render --resume v9.ckpt

# 4. checkpoints that cannot be used: one line, exit 2, nothing written
cp keep.ckpt trunc.ckpt
truncate -s -100 trunc.ckpt
expect_error "truncated checkpoint" "trunc.ckpt: not a usable haze checkpoint: truncated" render --resume trunc.ckpt -o t.exr
[ ! -e t.exr ] && ok || bad "a failed resume wrote t.exr"
cp keep.ckpt flip.ckpt
printf 'X' | dd of=flip.ckpt bs=1 seek=5000 conv=notrunc 2>/dev/null
expect_error "damaged checkpoint" "flip.ckpt: not a usable haze checkpoint: its checksum" render --resume flip.ckpt -o t.exr
printf 'not a checkpoint' >junk.ckpt
expect_error "not a checkpoint" "junk.ckpt: not a usable haze checkpoint" render --resume junk.ckpt
expect_error "missing checkpoint" "nothing.ckpt: cannot read the checkpoint" render --resume nothing.ckpt
expect_error "resume with a scene" "give no SCENE" render "$SCENE" --resume keep.ckpt
expect_error "resume with a seed" "only --spp may raise" render --resume keep.ckpt --seed 3
expect_error "resume below the samples done" "more than the 1 asked for" render --resume keep.ckpt --spp 1
cp keep.ckpt stale.ckpt
printf ' ' >>scene.json
expect_error "scene changed" "changed since the checkpoint" render --resume stale.ckpt -o t.exr
[ ! -e t.exr ] && ok || bad "a failed resume wrote t.exr"

# 5. options
expect_error "--time-limit 0" "--time-limit: expected a positive number" render "$SCENE" --time-limit 0
expect_error "--time-limit x" "--time-limit: expected a positive number" render "$SCENE" --time-limit 1x
expect_error "--memory-limit x" "--memory-limit: expected bytes" render "$SCENE" --memory-limit lots
expect_error "--memory-limit -1" "--memory-limit: expected bytes" render "$SCENE" --memory-limit -1

# 6. --memory-limit: a film too big fails while loading, naming what the whole film needs:
# 4000x3000 pixels of 8 channels (RGBA, albedo, depth) at 4 bytes each, the spreads of R, G,
# B and A at 2 bytes, and a 4-byte count
need=$(python3 -c 'print("%.1f" % (4000 * 3000 * (8 * 4 + 4 * 2 + 4) / 2**20))')
expect_error "memory limit" "film: 4000x3000 pixels with 8 channels need $need MiB .44 bytes a pixel.*: $need MiB more would pass the memory limit of 64.0 MiB" \
    render "$SCENE" --resolution 4000x3000 --memory-limit 64M -o big.exr
[ ! -e big.exr ] && ok || bad "a scene over the memory limit wrote big.exr"
run render "$SCENE" --resolution 32x24 --spp 4 --memory-limit 64M -o small.exr -q
[ "$RC" -eq 0 ] && ok || bad "a small scene under --memory-limit 64M: exit $RC: $ERR"

# 7. --time-limit counts the whole run from the start of the process, not only rendering: a
# run that waits a second for its checkpoint (a FIFO, filled a second after haze started)
# under a limit of half a second renders no sample and stops at once, with a checkpoint
run render "$SCENE" -o wait.exr --time-limit 0.000001 -q
mkfifo wait.fifo
"$HAZE" render --resume wait.fifo --checkpoint wait2.ckpt --time-limit 0.5 --stats wait.json \
    >"$TMP/stdout" 2>"$TMP/stderr" </dev/null &
pid=$!
sleep 1
timeout 60 sh -c 'cat wait.exr.ckpt >wait.fifo'
wait $pid
RC=$?
ERR=$(cat "$TMP/stderr")
if [ "$RC" -eq 3 ] && [ "$(stat_of wait.json camera_rays)" = 0 ] && [ -f wait2.ckpt ]; then ok; else bad "--time-limit spent before rendering: exit $RC, $(stat_of wait.json camera_rays) camera rays (expected 0): $ERR"; fi
# haze's clock starts in main(), after the dynamic loader (tens of ms with libopenvdb), so it
# sees a little less than the shell's second: the bar is the limit itself, which a count of
# rendering alone (about 0 s here) never reaches
if printf '%s\n' "$ERR" | awk '/time limit reached at/ { for (i = NF; i >= 1; --i) if ($i == "at") t = $(i + 1) } END { exit !(t >= 0.5) }'; then ok; else bad "the stop message does not count the whole run: $ERR"; fi

finish
