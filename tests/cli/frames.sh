#!/usr/bin/env bash
# frames: haze render --frames A:B over a scene pattern: one output per frame, complete
# frames skipped on a rerun, truncated or missing ones rendered again, a failed frame
# stopping the run so that a rerun picks up there; the option rules.
# Run as: bash frames.sh <haze binary> <source dir> <build dir>
. "${BASH_SOURCE%/*}/lib/common.sh" frames "$@"

# scene FILE OUTPUT SEED: a tiny scene (a cloud and a sky) whose render.output is OUTPUT.
scene() {
    cat >"$1" <<EOF
{
 "format": "haze-1",
 "render": {"width": 24, "height": 20, "spp": 2, "max_depth": 4, "seed": $3, "output": "$2"},
 "camera": {"type": "perspective", "fov": 40,
            "transform": [{"look_at": {"eye": [0, 0, 6], "target": [0, 0, 0], "up": [0, 1, 0]}}]},
 "lights": [{"type": "environment", "radiance": [0.3, 0.4, 0.6]}],
 "volumes": [{"density": {"type": "sphere", "radius": 1.2, "value": 2},
              "transform": [{"translate": [0.5, 0.3, 0]}]}]
}
EOF
}

# same_pixels A B: the two EXRs hold the same header (but for the render time) and the same
# pixel bytes.
same_pixels() {
    python3 - "$1" "$2" <<'PY'
import struct, sys
def parse(path):
    b = open(path, 'rb').read()
    if b[:4] != b'\x76\x2f\x31\x01': sys.exit(1)
    i, attrs = 8, {}
    while b[i] != 0:
        j = b.index(b'\0', i); name = b[i:j]; i = j + 1
        j = b.index(b'\0', i); i = j + 1
        (n,) = struct.unpack('<i', b[i:i + 4]); i += 4
        attrs[name] = b[i:i + n]; i += n
    attrs.pop(b'haze:render_seconds', None)
    return attrs, b[i + 1:]
sys.exit(0 if parse(sys.argv[1]) == parse(sys.argv[2]) else 1)
PY
}

mkdir shots
for f in 1 2 3; do scene "shots/shot.000$f.json" "shot.000$f.exr" "$f"; done

# --- a first run renders every frame, each to its scene's own render.output --------------
run render --frames 1:3 'shots/shot.%04d.json'
if [ "$RC" -eq 0 ] && [ -s shots/shot.0001.exr ] && [ -s shots/shot.0002.exr ] && [ -s shots/shot.0003.exr ]; then
    ok
else
    bad "first run: exit $RC, outputs: $(ls shots) (stderr: $ERR)"
fi
for f in 1 2 3; do
    if printf '%s\n' "$ERR" | grep -q "^haze: frame $f ($f of 3): shots/shot.000$f.json$"; then ok; else bad "first run: no progress line for frame $f: $ERR"; fi
done
if printf '%s\n' "$ERR" | grep -q '^haze: frames 1:3: 3 rendered, 0 skipped'; then ok; else bad "first run: no closing line: $ERR"; fi
if ! same_pixels shots/shot.0001.exr shots/shot.0002.exr; then ok; else bad "frames 1 and 2 are the same image"; fi
cp shots/shot.0002.exr "$TMP/frame2.exr"
cp shots/shot.0003.exr "$TMP/frame3.exr"

# --- a rerun skips complete frames, renders truncated and missing ones again -------------
touch -d '2001-01-01 00:00:00' shots/shot.0001.exr
stamp1=$(stat -c %Y shots/shot.0001.exr)
head -c 300 "$TMP/frame2.exr" >shots/shot.0002.exr # cut short, as by a killed writer
rm shots/shot.0003.exr
run render --frames 1:3 'shots/shot.%04d.json'
if [ "$RC" -eq 0 ]; then ok; else bad "rerun: exit $RC (stderr: $ERR)"; fi
if printf '%s\n' "$ERR" | grep -q '^haze: frame 1 (1 of 3): shots/shot.0001.exr is complete, skipped$'; then ok; else bad "rerun: frame 1 not skipped: $ERR"; fi
if [ "$(stat -c %Y shots/shot.0001.exr)" = "$stamp1" ]; then ok; else bad "rerun: frame 1 was written again"; fi
if printf '%s\n' "$ERR" | grep -q '^haze: frame 2 (2 of 3): shots/shot.0002.json$'; then ok; else bad "rerun: truncated frame 2 not rendered: $ERR"; fi
if printf '%s\n' "$ERR" | grep -q '^haze: frame 3 (3 of 3): shots/shot.0003.json$'; then ok; else bad "rerun: missing frame 3 not rendered: $ERR"; fi
if printf '%s\n' "$ERR" | grep -q '^haze: frames 1:3: 2 rendered, 1 skipped'; then ok; else bad "rerun: closing line: $ERR"; fi
# the re-rendered frames are the images of the first run (same scene, same seed)
if same_pixels shots/shot.0002.exr "$TMP/frame2.exr" && same_pixels shots/shot.0003.exr "$TMP/frame3.exr"; then
    ok
else
    bad "rerun: re-rendered frames differ from the first run's"
fi

# --- a third run has nothing to do --------------------------------------------------------
run render --frames 1:3 'shots/shot.%04d.json' --quiet
if [ "$RC" -eq 0 ] && [ -z "$ERR" ]; then ok; else bad "--quiet rerun: exit $RC, stderr: $ERR"; fi
run render --frames 1:3 'shots/shot.%04d.json'
if printf '%s\n' "$ERR" | grep -q '^haze: frames 1:3: 0 rendered, 3 skipped'; then ok; else bad "third run: $ERR"; fi

# --- a failing frame stops the run (exit 2, its message); a rerun continues from it -------
mkdir fail
for f in 1 2 3; do scene "fail/f.$f.json" "f.$f.exr" "$f"; done
mv fail/f.2.json fail/f.2.json.away
run render --frames 1:3 'fail/f.%d.json'
if [ "$RC" -eq 2 ] && printf '%s\n' "$ERR" | grep -q '^haze: fail/f.2.json: cannot read'; then ok; else bad "failing frame: exit $RC, stderr: $ERR"; fi
if [ -s fail/f.1.exr ] && [ ! -e fail/f.2.exr ] && [ ! -e fail/f.3.exr ]; then ok; else bad "failing frame: outputs $(ls fail)"; fi
mv fail/f.2.json.away fail/f.2.json
run render --frames 1:3 'fail/f.%d.json'
if [ "$RC" -eq 0 ] && printf '%s\n' "$ERR" | grep -q '^haze: frames 1:3: 2 rendered, 1 skipped' &&
    [ -s fail/f.2.exr ] && [ -s fail/f.3.exr ]; then
    ok
else
    bad "rerun after the failure: exit $RC, outputs $(ls fail), stderr: $ERR"
fi
if ! ls fail shots | grep -q 'tmp'; then ok; else bad "temporary files left: $(ls fail shots)"; fi

# --- -o and --stats as patterns ------------------------------------------------------------
run render --frames 2:3 'shots/shot.%04d.json' -o 'out.%03d.exr' --stats 'st.%d.json' --png
if [ "$RC" -eq 0 ] && [ -s out.002.exr ] && [ -s out.003.exr ] && [ -s out.002.png ] && [ -s st.2.json ] &&
    [ -s st.3.json ] && [ ! -e out.001.exr ]; then
    ok
else
    bad "-o pattern: exit $RC, files $(ls) (stderr: $ERR)"
fi
if grep -q '"scene": "shots/shot.0003.json"' st.3.json; then ok; else bad "--stats pattern: st.3.json names $(grep scene st.3.json)"; fi
run render --frames 2:2 'shots/shot.%04d.json' -o single.exr
if [ "$RC" -eq 0 ] && [ -s single.exr ]; then ok; else bad "-o without a conversion over one frame: exit $RC ($ERR)"; fi
run render --frames 1:1 'odd%%/s.%d.json' --quiet
if [ "$RC" -eq 2 ] && printf '%s\n' "$ERR" | grep -q 'odd%/s.1.json'; then ok; else bad "%% in a pattern: exit $RC ($ERR)"; fi

# --- two frames may not share an output ----------------------------------------------------
mkdir dup
scene dup/d.1.json same.exr 1
scene dup/d.2.json same.exr 2
# found before the first frame renders: nothing is written
expect_error "shared output" "^haze: --frames 1:2: frames 1 and 2 both write dup/same.exr: give the scene a render.output with a frame pattern" \
    render --frames 1:2 'dup/d.%d.json'
if [ ! -e dup/same.exr ]; then ok; else bad "shared output: frame 1 was written"; fi

# --- option rules -------------------------------------------------------------------------
expect_error "-o without a conversion" '^haze: -o: with --frames 1:3 every frame needs its own file' \
    render --frames 1:3 'shots/shot.%04d.json' -o out.exr
expect_error "--stats without a conversion" '^haze: --stats: with --frames 1:3' \
    render --frames 1:3 'shots/shot.%04d.json' --stats st.json
expect_error "-o with another conversion" '^haze: -o: expected a file name whose only % are frame conversions' \
    render --frames 1:3 'shots/shot.%04d.json' -o 'o.%s.exr'
# one scene for every frame: its paths hold the patterns (tests/cli/sequence.sh); this one's
# output holds none, so its frames would all write one file
expect_error "one scene, one output" "^haze: --frames 1:3: frames 1 and 2 both write shots/shot.0001.exr" \
    render --frames 1:3 shots/shot.0001.json
expect_error "pattern with %s" "SCENE's only % must be frame conversions" render --frames 1:3 'shots/shot.%s.json'
# every conversion takes the frame
expect_error "pattern with two conversions" '^haze: 1/shot.0001.json: cannot read scene' render --frames 1:3 '%d/shot.%04d.json' --quiet
expect_error "--frames reversed" '^haze: --frames: expected FIRST:LAST.*got "3:1"$' render --frames 3:1 'shots/shot.%04d.json'
expect_error "--frames one number" '^haze: --frames: .*got "3"$' render --frames 3 'shots/shot.%04d.json'
expect_error "--frames negative" '^haze: --frames: ' render --frames -1:3 'shots/shot.%04d.json'
expect_error "--frames=abc" '^haze: --frames: .*got "a:b"$' render --frames=a:b 'shots/shot.%04d.json'
expect_error "--frames missing value" '^haze: --frames: missing value$' render 'shots/shot.%04d.json' --frames

# --- without --frames a % in the scene name is a plain character -------------------------
scene 'pct%d.json' pct.exr 1
run render 'pct%d.json' --quiet
if [ "$RC" -eq 0 ] && [ -s pct.exr ]; then ok; else bad "a scene named pct%d.json without --frames: exit $RC ($ERR)"; fi

finish
