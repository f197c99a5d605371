#!/usr/bin/env bash
# sequence: one scene whose file paths hold frame patterns (grids of both formats, a mesh, an
# environment map, render.output) rendered as a shot with --frames A:B: each frame's image
# equals, bitwise, the render of a scene naming that frame's files literally; the errors (a
# pattern without --frames, a missing frame file, frames that would share an output) and
# resuming a stopped frame of a sequence.
# Run as: bash sequence.sh <haze binary> <source dir> <build dir>
. "${BASH_SOURCE%/*}/lib/common.sh" sequence "$@"

# same_pixels A B: the two EXRs hold the same pixel bytes and the same header but for the
# render time and the scene path (the sequence's scene is not the reference's).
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
    attrs.pop(b'haze:scene', None)
    return attrs, b[i + 1:]
sys.exit(0 if parse(sys.argv[1]) == parse(sys.argv[2]) else 1)
PY
}

# --- the frames' files, from the repository's data --------------------------------------
mkdir -p seq/grids seq/meshes seq/env seq/out ref
D="$SRC/tests/data"
# (small files, so that the eleven loads below stay quick)
ln -s "$SRC/scenes/data/ember.nvdb" seq/grids/smoke.0001.nvdb
ln -s "$SRC/tests/scenes/bad/density_only.nvdb" seq/grids/smoke.0002.nvdb
ln -s "$SRC/scenes/data/ember.nvdb" seq/grids/smoke.0003.nvdb
ln -s "$SRC/tests/scenes/bad/grids.vdb" seq/grids/cache_1.vdb
ln -s "$D/empty_density.vdb" seq/grids/cache_2.vdb
ln -s "$SRC/scenes/data/smoke_zup.vdb" seq/grids/cache_3.vdb
ln -s "$SRC/tests/scenes/meshes/cube.obj" seq/meshes/m1.obj
ln -s "$SRC/tests/scenes/meshes/two_parts.obj" seq/meshes/m2.obj
ln -s "$SRC/tests/scenes/meshes/cube_normals.obj" seq/meshes/m3.obj
# three environment maps, rendered by haze itself from three constant skies
for f in 1 2 3; do
    cat >"sky$f.json" <<EOF
{"format": "haze-1", "render": {"width": 16, "height": 8, "spp": 1, "output": "seq/env/sky.00$f.exr"},
 "camera": {"type": "perspective", "fov": 60},
 "lights": [{"type": "environment", "radiance": [0.$f, 0.5, 0.$((9 - f))]}]}
EOF
    run render "sky$f.json" --quiet
    [ "$RC" -eq 0 ] || bad "sky $f: exit $RC ($ERR)"
done

# scene FILE GRID VDB MESH ENV OUTPUT: the shot's scene, its paths as given
scene() {
    cat >"$1" <<EOF
{
 "format": "haze-1",
 "render": {"width": 24, "height": 20, "spp": 2, "max_depth": 3, "seed": 7, "output": "$6"},
 "camera": {"type": "orthographic", "height": 90,
            "transform": [{"look_at": {"eye": [0, 0, 150], "target": [0, 0, 0], "up": [0, 1, 0]}}]},
 "lights": [{"type": "environment", "map": "$5"},
            {"type": "distant", "direction": [0.3, -1, -0.2], "irradiance": [2, 2, 2]}],
 "materials": {"grey": {"type": "diffuse", "reflectance": [0.5, 0.5, 0.5]}},
 "shapes": [{"type": "mesh", "file": "$4", "material": "grey",
             "transform": [{"scale": [8, 8, 8]}, {"translate": [-30, -30, 0]}]}],
 "volumes": [{"density": {"type": "nanovdb", "file": "$2", "grid": "density"}, "density_scale": 0.4,
              "transform": [{"scale": [6, 6, 6]}]},
             {"density": {"type": "openvdb", "file": "$3", "grid": "density"}, "density_scale": 0.3,
              "transform": [{"translate": [25, 20, 0]}]}]
}
EOF
}
scene seq/shot.json 'grids/smoke.%04d.nvdb' 'grids/cache_%d.vdb' 'meshes/m%d.obj' 'env/sky.%03d.exr' 'out/shot.%04d.exr'
for f in 1 2 3; do
    scene "seq/ref$f.json" "grids/smoke.000$f.nvdb" "grids/cache_$f.vdb" "meshes/m$f.obj" "env/sky.00$f.exr" "../ref/r$f.exr"
    run render "seq/ref$f.json" --quiet
    [ "$RC" -eq 0 ] || bad "reference frame $f: exit $RC ($ERR)"
done

# --- the shot: three frames, each bitwise its reference -----------------------------------
run render --frames 1:3 seq/shot.json
if [ "$RC" -eq 0 ] && [ -s seq/out/shot.0001.exr ] && [ -s seq/out/shot.0002.exr ] && [ -s seq/out/shot.0003.exr ]; then
    ok
else
    bad "shot: exit $RC, outputs: $(ls seq/out) (stderr: $ERR)"
fi
for f in 1 2 3; do
    if printf '%s\n' "$ERR" | grep -q "^haze: frame $f ($f of 3): seq/shot.json$"; then ok; else bad "no progress line for frame $f: $ERR"; fi
    if same_pixels "seq/out/shot.000$f.exr" "ref/r$f.exr"; then ok; else bad "frame $f differs from its single-frame render"; fi
done
if ! same_pixels seq/out/shot.0001.exr seq/out/shot.0002.exr && ! same_pixels seq/out/shot.0002.exr seq/out/shot.0003.exr; then
    ok
else
    bad "neighbouring frames are the same image: the patterns were not filled per frame"
fi
# a rerun skips the complete frames, found through the scene's own output pattern
run render --frames 1:3 seq/shot.json
if [ "$RC" -eq 0 ] && printf '%s\n' "$ERR" | grep -q '^haze: frames 1:3: 0 rendered, 3 skipped'; then ok; else bad "rerun: exit $RC ($ERR)"; fi
# -o and --stats patterns fill beside the scene's
run render --frames 2:3 seq/shot.json -o 'o%d.exr' --stats 'st%02d.json' --quiet
if [ "$RC" -eq 0 ] && same_pixels o2.exr ref/r2.exr && same_pixels o3.exr ref/r3.exr && [ -s st03.json ]; then
    ok
else
    bad "-o pattern with a sequence scene: exit $RC ($ERR)"
fi
# haze info --frame N reads one frame
run info seq/shot.json --frame 2
if [ "$RC" -eq 0 ] && printf '%s\n' "$OUT" | grep -q 'smoke.0002.nvdb'; then ok; else bad "info --frame 2: exit $RC ($OUT $ERR)"; fi

# --- errors -------------------------------------------------------------------------------
expect_error "a pattern without --frames" \
    '^haze: seq/shot.json: render.output: "out/shot.%04d.exr" is a frame pattern: render the sequence with haze render --frames A:B$' \
    render seq/shot.json
expect_error "info of a pattern without --frame" 'is a frame pattern' info seq/shot.json
# frame 4's grid is missing: frames 1..3 are complete and skipped, frame 4 fails naming the
# frame and the file, and writes nothing
ln -s "$TMP/seq/env/sky.001.exr" seq/env/sky.004.exr
ln -s "$SRC/tests/scenes/meshes/cube.obj" seq/meshes/m4.obj
ln -s "$SRC/tests/scenes/bad/grids.vdb" seq/grids/cache_4.vdb
expect_error "a missing frame file" \
    '^haze: seq/shot.json: volumes\[0\]\.density\.file: frame 4: cannot read ".*seq/grids/smoke\.0004\.nvdb": No such file or directory$' \
    render --frames 1:4 seq/shot.json --quiet
if [ ! -e seq/out/shot.0004.exr ] && ! ls seq/out | grep -q tmp; then ok; else bad "missing frame: files left: $(ls seq/out)"; fi
# frames that would share one output fail before the first renders
scene seq/flat.json 'grids/smoke.%04d.nvdb' 'grids/cache_%d.vdb' 'meshes/m%d.obj' 'env/sky.%03d.exr' 'out/flat.exr'
expect_error "frames sharing an output" \
    '^haze: --frames 1:2: frames 1 and 2 both write seq/out/flat.exr: give the scene a render.output with a frame pattern' \
    render --frames 1:2 seq/flat.json
if [ ! -e seq/out/flat.exr ]; then ok; else bad "frames sharing an output: frame 1 was written"; fi

# --- a stopped frame of a sequence resumes with its frame ---------------------------------
run render --frames 3:3 seq/shot.json -o stopped.exr --time-limit 0.001 --quiet
if [ "$RC" -eq 3 ] && [ -s stopped.exr.ckpt ]; then ok; else bad "stopped frame: exit $RC ($ERR)"; fi
run render --resume stopped.exr.ckpt --quiet
if [ "$RC" -eq 0 ] && same_pixels stopped.exr ref/r3.exr; then ok; else bad "resumed frame 3: exit $RC ($ERR)"; fi

finish
