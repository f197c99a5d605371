#!/usr/bin/env bash
# exr_options: render.exr chooses the pixel type and the compression, and every EXR carries
# chromaticities (Rec.709 primaries, D65 white). Checked with OpenImageIO's oiiotool (the C++
# OpenEXR library, as compositors read the files): each compression and type reads back with
# the header saying so; the lossless compressions give exactly the float pixels of an
# uncompressed file, half is within half's rounding, pxr24 within its 24-bit floats and b44
# within its 4x4 blocks of halves; depth and the spp AOV stay float in a half file; a
# compression this OpenEXRCore cannot write (DWA before 3.1.10) fails at load, in one line.
# Run as: bash exr_options.sh <haze binary> <source dir> <build dir>
. "${BASH_SOURCE%/*}/lib/common.sh" exr_options "$@"
command -v oiiotool >/dev/null || skip "no oiiotool (Debian: openimageio-tools)"

scene() { # scene TYPE COMPRESSION > scene.json
    cat <<EOF
{"format": "haze-1",
 "render": {"width": 24, "height": 16, "spp": 4, "seed": 2, "aovs": ["albedo", "depth", "spp"],
            "exr": {"type": "$1", "compression": "$2"}},
 "camera": {"fov": 40, "transform": [{"look_at": {"eye": [0, 0, 5], "target": [0, 0, 0]}}]},
 "lights": [{"type": "environment", "radiance": [0.2, 0.3, 0.5]}],
 "volumes": [{"density": {"type": "sphere", "value": 1, "radius": 1.1, "falloff": 0.6}, "density_scale": 3}]}
EOF
}

# the default: float, ZIP, with chromaticities
cat >plain.json <<'EOF'
{"format": "haze-1", "render": {"width": 8, "height": 6, "spp": 2}, "camera": {"fov": 40},
 "lights": [{"type": "environment", "radiance": [0.2, 0.3, 0.5]}]}
EOF
run render plain.json -o plain.exr -q
info=$(oiiotool --info -v plain.exr 2>&1)
if [ "$RC" -eq 0 ] && printf '%s\n' "$info" | grep -q 'compression: "zip"' &&
    printf '%s\n' "$info" | grep -q 'chromaticities: 0.64, 0.33, 0.3, 0.6, 0.15, 0.06, 0.3127, 0.329' &&
    printf '%s\n' "$info" | grep -q '4 channel, float openexr'; then ok; else bad "default EXR: exit $RC: $info"; fi

scene float none >s.json
run render s.json -o ref.exr -q
[ "$RC" -eq 0 ] && ok || bad "float, none: exit $RC: $ERR"

# diff_within A B LIMIT: oiiotool's largest difference of any channel is at most LIMIT
diff_within() {
    local max
    max=$(oiiotool "$1" "$2" --diff 2>&1 | sed -n 's/^ *Max error *= *\([0-9.e+-]*\).*/\1/p')
    [ -z "$max" ] && max=0 # identical files print no error figures
    python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) <= float(sys.argv[2]) else 1)" "$max" "$3"
}

for type in float half; do
    for comp in none rle zips zip piz pxr24 b44 b44a; do
        [ "$type" = float ] && case $comp in b44*) continue ;; esac
        scene $type $comp >s.json
        run render s.json -o "$comp.$type.exr" -q
        if [ "$RC" -ne 0 ]; then
            bad "$type, $comp: exit $RC: $ERR"
            continue
        fi
        info=$(oiiotool --info -v "$comp.$type.exr" 2>&1)
        if [ "$type" = half ]; then
            want='channel list: R (half), G (half), B (half), A (half), albedo.R (half), albedo.G (half), albedo.B (half), depth.Z (float), spp.Y (float)'
        else
            want='channel list: R, G, B, A, albedo.R, albedo.G, albedo.B, depth.Z, spp.Y'
        fi
        if printf '%s\n' "$info" | grep -qF "$want" && printf '%s\n' "$info" | grep -q "compression: \"$comp\"" &&
            printf '%s\n' "$info" | grep -q 'chromaticities: 0.64, 0.33'; then ok; else bad "$type, $comp: header: $info"; fi
        # values in [0, 1] but depth (about 4) and spp (4): half rounds to 2^-11 relative,
        # pxr24 keeps 16 bits of a float's mantissa, b44 packs 4x4 blocks of halves
        case $type.$comp in
        float.none | float.rle | float.zips | float.zip | float.piz) limit=0 ;;
        float.pxr24) limit=2e-4 ;;
        half.b44 | half.b44a) limit=0.05 ;;
        *) limit=1e-3 ;;
        esac
        if diff_within ref.exr "$comp.$type.exr" $limit; then ok; else bad "$type, $comp: pixels differ from float/none by more than $limit: $(oiiotool ref.exr "$comp.$type.exr" --diff 2>&1 | grep 'Max error')"; fi
    done
done

# a compression this OpenEXRCore does not write fails while loading (exit 2, one line); one
# it does write, writes
for comp in dwaa dwab; do
    scene half $comp >s.json
    run render s.json -o "$comp.exr" -q
    if [ "$RC" -eq 2 ] && printf '%s\n' "$ERR" | grep -q "render.exr.compression: \"$comp\" is not available: this OpenEXRCore"; then
        [ ! -e "$comp.exr" ] && ok || bad "$comp refused but $comp.exr written"
    elif [ "$RC" -eq 0 ] && oiiotool --info -v "$comp.exr" 2>&1 | grep -q "compression: \"$comp\"" &&
        diff_within ref.exr "$comp.exr" 0.05; then
        ok
    else
        bad "$comp: exit $RC: $ERR"
    fi
done
finish
