#!/usr/bin/env bash
# deep: render.deep writes OUT.deep.exr, a deep scanline EXR that OpenImageIO reads (the
# C++ OpenEXR library, as compositors do): `oiiotool --flatten` of it is the flat OUT.exr
# within float rounding (1e-5), every pixel holds at most deep_samples + 1 samples; and the
# reason compositors want deep, two emissive volumes (albedo 0, so neither lights the
# other) rendered apart and merged (`oiiotool --deepmerge --flatten`) equal the two rendered
# together within noise: the merge differs from the together render by no more than a second
# together render with another seed does (RMS within 50%), and its mean by at most 4
# standard errors. Putting a volume's colour at the wrong depth would darken the front one
# by the back one's alpha. Also: OUT must be a file; the scene keys' errors.
# Run as: bash deep.sh <haze binary> <source dir> <build dir>
. "${BASH_SOURCE%/*}/lib/common.sh" deep "$@"
command -v oiiotool >/dev/null || skip "no oiiotool (Debian: openimageio-tools)"

# dump EXR: R G B A of every pixel, one line each (oiiotool lists them first; a flattened
# file's Z and ZBack after them are dropped)
dump() { oiiotool --dumpdata "$1" 2>/dev/null | sed -n 's/^ *Pixel ([0-9]*, [0-9]*): *//p' | awk '{print $1, $2, $3, $4}'; }

scene() { # scene VOLUMES SPP SEED [EXTRA LIGHTS]
    cat <<EOF
{"format": "haze-1",
 "render": {"width": 48, "height": 32, "spp": $2, "seed": $3, "deep": true, "deep_samples": 8},
 "camera": {"fov": 40, "transform": [{"look_at": {"eye": [0, 0, 6], "target": [0, 0, 0]}}]},
 "lights": [${4:-}],
 "volumes": [$1]}
EOF
}
CLOUD='{"density": {"type": "sphere", "value": 1, "radius": 1.3, "falloff": 0.6}, "density_scale": 2, "albedo": [0.8, 0.8, 0.8]}'
SUN='{"type": "distant", "direction": [-0.4, -0.8, -0.4], "irradiance": [3, 3, 3]}, {"type": "environment", "radiance": [0.2, 0.3, 0.5]}'

# 1. flatten: the deep image composites to the flat one
scene "$CLOUD" 64 3 "$SUN" >cloud.json
run render cloud.json -o cloud.exr -q
if [ "$RC" -eq 0 ] && [ -f cloud.deep.exr ] && oiiotool --info -v cloud.deep.exr | grep -q "deep float openexr"; then ok; else bad "deep render: exit $RC: $ERR"; fi
oiiotool cloud.deep.exr --flatten -o flat.exr
paste <(dump cloud.exr) <(dump flat.exr) >pairs.txt
if python3 - pairs.txt <<'PY'
import sys
worst = 0
n = 0
for line in open(sys.argv[1]):
    v = [float(x) for x in line.split()]
    a, b = v[:4], v[4:]
    worst = max([worst] + [abs(x - y) / max(1, abs(x)) for x, y in zip(a, b)])
    n += 1
print('flatten: %d pixels, largest difference %.3g' % (n, worst))
sys.exit(0 if n == 48 * 32 and worst <= 1e-5 else 1)
PY
then ok; else bad "oiiotool --flatten of the deep image is not the flat image"; fi
most=$(oiiotool --dumpdata cloud.deep.exr 2>/dev/null | sed -n 's/^ *Pixel ([0-9]*, [0-9]*): \([0-9]*\) samples.*/\1/p' | sort -n | tail -1)
if [ -n "$most" ] && [ "$most" -le 9 ]; then ok; else bad "a pixel holds $most deep samples (at most deep_samples + 1 = 9)"; fi

# 2. deep merge: two emissive volumes apart, merged, against both together
A='{"density": {"type": "sphere", "value": 1, "radius": 1.0, "falloff": 0.5}, "density_scale": 1.5, "albedo": [0, 0, 0],
    "emission": {"color": [1, 0.5, 0.2], "scale": 1}, "transform": [{"translate": [-0.5, 0, 1]}]}'
B='{"density": {"type": "sphere", "value": 1, "radius": 1.2, "falloff": 0.5}, "density_scale": 1.5, "albedo": [0, 0, 0],
    "emission": {"color": [0.2, 0.5, 1], "scale": 1}, "transform": [{"translate": [0.5, 0.2, -1.5]}]}'
scene "$A" 256 1 >a.json
scene "$B" 256 2 >b.json
scene "$A, $B" 256 3 >ab.json
scene "$A, $B" 256 4 >ab2.json
for s in a b ab ab2; do
    run render $s.json -o $s.exr -q
    [ "$RC" -eq 0 ] || bad "$s: exit $RC: $ERR"
done
oiiotool a.deep.exr b.deep.exr --deepmerge --flatten -o merged.exr
paste <(dump ab.exr) <(dump ab2.exr) <(dump merged.exr) >three.txt
if python3 - three.txt <<'PY'
import math, sys
rows = [[float(x) for x in l.split()] for l in open(sys.argv[1])]
n = len(rows)
if n != 48 * 32:
    sys.exit('%d pixels' % n)
ok = True
for c, name in enumerate('RGBA'):
    d_noise = [r[4 + c] - r[c] for r in rows]       # a second together render, another seed
    d_merge = [r[8 + c] - r[c] for r in rows]       # the merge of the two apart
    rms_noise = math.sqrt(sum(x * x for x in d_noise) / n)
    rms_merge = math.sqrt(sum(x * x for x in d_merge) / n)
    mean = sum(d_merge) / n
    se = rms_noise / math.sqrt(n)                   # the mean of n such differences
    print('%s: RMS merge - together %.4g, together - together %.4g; mean %.3g (se %.3g)' % (name, rms_merge, rms_noise, mean, se))
    # The merge's noise may differ from a together render's: two independent estimates
    # composited against one path through both (measured 0.93-1.23x across channels and
    # octrees); 1.5x still fails a merge with twice the noise, and the mean catches bias (a merge
    # that puts all colour behind everything is 49 se off).
    ok &= rms_merge <= 1.5 * rms_noise and abs(mean) <= 4 * se
sys.exit(0 if ok else 1)
PY
then ok; else bad "two volumes rendered apart and deep-merged differ from the two rendered together"; fi

# 3. what render.deep needs
expect_error "deep to a device" "render.deep writes OUT.deep.exr beside the EXR, and /dev/null is not a file" \
    render cloud.json -o /dev/null
finish
