# malformed: every scene in tests/scenes/bad must fail to render with exit status 2 and one
# line on stderr naming the file and the place, and must leave no image behind.
# usage: bash malformed.sh HAZE_BINARY SOURCE_DIR BUILD_DIR
set -u

haze=${1:?usage: malformed.sh HAZE SOURCE_DIR BUILD_DIR}
src=${2:?usage: malformed.sh HAZE SOURCE_DIR BUILD_DIR}
build=${3:?usage: malformed.sh HAZE SOURCE_DIR BUILD_DIR}
bad="$src/tests/scenes/bad"

# scene file -> what must follow the file name in the message: the JSON path (": render.spp:")
# or, for JSON syntax errors, the line (":4:")
declare -A expect=(
    [accel_number.json]=": render.accel: expected a string"
    [aggregate_undefined.json]=": volumes[0].aggregate: unknown aggregate \"water\""
    [aggregate_unseen.json]=": aggregates.water: aggregate \"water\" is not the interior_aggregate"
    [albedo_above_one.json]=": volumes[0].albedo[1]: must be <= 1"
    [anisotropy_one.json]=": volumes[0].anisotropy: must be < 1"
    [aov_unknown.json]=": render.aovs[1]: unknown AOV \"normal\""
    [bounds_empty.json]=": volumes[0].density.bounds: empty box"
    [camera_key_wrong_type.json]=": camera.fov: unknown key \"fov\""
    [camera_missing.json]=": missing required key \"camera\""
    [dense_file_missing.json]=": volumes[0].density.file: cannot read"
    [dense_file_wrong_size.json]=": volumes[0].density.file: "
    [dense_too_many_cells.json]=": volumes[0].density.resolution: "
    [dense_values_count.json]=": volumes[0].density.values: expected 8 values"
    [density_missing.json]=": volumes[0]: missing required key \"density\""
    [density_type_callback.json]=": volumes[0].density.type: unknown type \"callback\" (expected constant, dense, nanovdb, noise, openvdb, sphere)"
    [density_type_typo.json]=": volumes[2].density.type: unknown type \"nosie\" (expected constant, dense, nanovdb, noise, openvdb, sphere)"
    [dielectric_unknown_aggregate.json]=": materials.glass.interior_aggregate: unknown aggregate \"waterr\""
    [distant_zero_direction.json]=": lights[0].direction: must be non-zero"
    [duplicate_key.json]=":4:"
    [emission_mode.json]=": volumes[0].emission.mode: unknown mode \"planck\""
    [empty_file.json]=":1:"
    [environment_radiance_and_map.json]=": lights[0]: give radiance or map, not both"
    [falloff_above_radius.json]=": volumes[0].density.falloff: must be <= 1"
    [float_overflow.json]=": volumes[0].density_scale: "
    [format_missing.json]=": missing required key \"format\""
    [format_wrong.json]=": format: unsupported format \"haze-2\""
    [fov_180.json]=": camera.fov: must be < 180"
    [grid_resolution_zero.json]=": render.grid_resolution: must be >= 1"
    [light_names_duplicate.json]=": lights[1].name: duplicate light name \"key\""
    [light_type_unknown.json]=": lights[0].type: unknown type \"spot\""
    [look_at_degenerate.json]=": camera.transform[0].look_at: "
    [material_undefined.json]=": shapes[0].material: unknown material \"glas\""
    [mesh_file_missing.json]=": shapes[0].file: cannot read"
    [motion_empty.json]=": volumes[0].motion: "
    [motion_times_not_increasing.json]=": camera.motion[1].time: "
    [noise_octaves.json]=": volumes[0].density.octaves: must be <= 12"
    [projective_matrix.json]=": camera.transform: projective matrices are not supported"
    [rgb_two_numbers.json]=": lights[0].radiance: expected 3 numbers"
    [rotate_zero_axis.json]=": volumes[0].transform[0].rotate: "
    [seed_negative.json]=": render.seed: must be >= 0"
    [shutter_reversed.json]=": camera.shutter: "
    [spp_fraction.json]=": render.spp: expected an integer"
    [spp_string.json]=": render.spp: expected an integer, got a string"
    [spp_zero.json]=": render.spp: must be >= 1"
    [step_two_keys.json]=": camera.transform[0]: "
    [syntax_missing_comma.json]=":4:"
    [syntax_trailing_comma.json]=":4:"
    [threshold_zero.json]=": render.octree.threshold: must be > 0"
    [threshold_word.json]=": render.octree.threshold: expected \"auto\" or a number > 0, got \"automatic\""
    [max_bytes_zero.json]=": render.octree.max_bytes: must be >= 1"
    [max_bytes_string.json]=": aggregates.fog.octree.max_bytes: expected an integer, got a string"
    [max_bytes_fraction.json]=": render.octree.max_bytes: expected an integer"
    [coalesce_not_bool.json]=": render.octree.coalesce: expected a boolean"
    [top_level_array.json]=": expected a JSON object at the top level"
    [transform_singular.json]=": volumes[0].transform: transform is singular"
    [unknown_density_key.json]=": volumes[0].density.densty: unknown key \"densty\""
    [sampler_unknown.json]=": render.sampler: unknown sampler \"halton\" (expected independent, sobol)"
    [transmittance_number.json]=": render.transmittance: expected a string, got a number"
    [velocity_grid_missing.json]=": volumes[0]: density.velocity.grid: "
    [velocity_not_vec3.json]=": volumes[0]: density.velocity.grid: "
    [openvdb_as_nanovdb.json]=": volumes[0]: density.file: "
    [openvdb_emission_grid_missing.json]=": volumes[0].emission.grid: "
    [openvdb_file_missing.json]=": volumes[0].density.file: cannot read"
    [openvdb_frustum.json]=": volumes[0]: density.grid: "
    [openvdb_grid_missing.json]=": volumes[0]: density.grid: "
    [openvdb_level_set.json]=": volumes[0]: density.grid: "
    [openvdb_level_set_value.json]=": volumes[0].density.level_set: unknown level_set \"melt\" (expected fog, refuse)"
    [openvdb_truncated.json]=": volumes[0]: density.file: "
    [openvdb_vector_density.json]=": volumes[0]: density.grid: "
    [temperature_scale_negative.json]=": volumes[0].emission.temperature_scale: must be >= 0"
    [unknown_render_key.json]=": render.sppp: unknown key \"sppp\""
    [unknown_top_key.json]=": lighting: unknown key \"lighting\""
    [visibility_not_bool.json]=": volumes[0].visibility.shadow: expected a boolean"
    [volume_unknown_light.json]=": volumes[0].lights[0]: unknown light \"rim\""
    [width_negative.json]=": render.width: must be >= 1"
    [noise_target_negative.json]=": render.noise_target: must be >= 0, got -0.01"
    [min_spp_zero.json]=": render.min_spp: must be >= 1, got 0"
    [exr_compression_unknown.json]=": render.exr.compression: unknown compression \"lzma\" (expected b44, b44a, dwaa, dwab, none, piz, pxr24, rle, zip, zips)"
    [exr_type_unknown.json]=": render.exr.type: unknown type \"double\" (expected float, half)"
    [exr_key_unknown.json]=": render.exr.compresion: unknown key \"compresion\""
    [exr_b44_float.json]=": render.exr.compression: \"b44\" compresses half channels only: give render.exr.type \"half\""
    [lightgroup_no_light.json]=": render.aovs[1]: no light has \"group\": \"kee\""
    [lightgroup_name_space.json]=": lights[0].group: a light group's name has letters, digits and '_' only, got \"key light\""
    [lightgroup_twice.json]=": render.aovs[1]: AOV \"lightgroup:key\" is listed twice"
    [camera_visible_string.json]=": lights[0].camera_visible: expected"
    [deep_without_alpha.json]=": render.deep: a deep image needs the alpha pass (render.alpha true)"
    [deep_ratio_alpha.json]=": render.deep: a deep image needs alpha_estimator \"delta\" (each sample's alpha ends at one depth)"
    [deep_samples_zero.json]=": render.deep_samples: must be >= 1, got 0"
    [camera_fov_and_focal.json]=": camera: give fov or focal_length, not both"
    [camera_fstop_without_focal.json]=": camera.fstop: needs focal_length (or give aperture_radius in scene units)"
    [camera_dof_without_focus.json]=": camera: depth of field (fstop) needs focus_distance"
    [camera_sensor_without_focal.json]=": camera.sensor_width: applies with focal_length only"
    [camera_sensor_fit_unknown.json]=": camera.sensor_fit: unknown sensor_fit \"diagonal\" (expected auto, horizontal, vertical)"
    [camera_fstop_and_aperture.json]=": camera: give fstop or aperture_radius, not both"
    [camera_focal_negative.json]=": camera.focal_length: must be > 0, got -50"
    [aov_spp_twice.json]=": render.aovs[1]: AOV \"spp\" is listed twice"
    [scattering_with_albedo.json]=": volumes[0].scattering: give albedo, or scattering and absorption, not both"
    [absorption_negative.json]=": volumes[0].absorption[2]: must be >= 0"
    [color_grid_without_scattering.json]=": volumes[0].color_grid: a colour grid multiplies scattering"
    [color_grid_missing.json]=": volumes[0].color_grid: "
    [color_grid_scalar.json]=": volumes[0].color_grid: "
    [color_grid_analytic.json]=": volumes[0].color_grid: a colour grid comes from the density's file"
    [matte_chromatic.json]=": volumes[0].matte: a matte volume holds out with one extinction"
    [frame_pattern_without_frames.json]=": volumes[0].density.file: \"smoke.%04d.nvdb\" is a frame pattern"
)

# a second substring that must appear anywhere in the message, where the place is not enough
declare -A also=(
    [dense_file_missing.json]="no_such_grid.raw"
    [dense_file_wrong_size.json]="dense_wrong_size.raw\" is 28 bytes, expected 32"
    [mesh_file_missing.json]="no_such_bunny.obj"
    [openvdb_as_nanovdb.json]="grids.vdb: this is an OpenVDB file, not a NanoVDB one: use type \"openvdb\""
    [openvdb_emission_grid_missing.json]="grids.vdb: grid \"heat\" not found (grids: \"density\", \"temperature\", \"vel\")"
    [openvdb_file_missing.json]="no_such_smoke.vdb"
    [openvdb_frustum.json]="frustum.vdb: grid \"density\" has a frustum transform, not an affine one"
    [openvdb_grid_missing.json]="grids.vdb: grid \"dens\" not found (grids: \"density\", \"temperature\", \"vel\")"
    [openvdb_level_set.json]="level_set.vdb: grid \"sphere\" is a level set, not a fog volume: convert it (vdb_tool -read"
    [openvdb_truncated.json]="truncated.vdb: truncated: grid \"density\" ends at byte 10130, the file has 600 bytes"
    [openvdb_vector_density.json]="grids.vdb: grid \"vel\" holds vec3s values, not scalars"
    [velocity_grid_missing.json]="density_only.nvdb: grid \"vel\" not found"
    [velocity_not_vec3.json]="density_only.nvdb: grid \"density\" holds float values, not vectors"
)

passed=0
failed=0
fail() {
    echo "FAIL $1: $2"
    failed=$((failed + 1))
}

if [ ! -x "$haze" ]; then
    echo "FAIL: no haze binary at $haze"
    echo "0 passed, 1 failed"
    exit 1
fi
if [ ! -d "$bad" ]; then
    echo "FAIL: no bad-scene folder at $bad"
    echo "0 passed, 1 failed"
    exit 1
fi

work=$(mktemp -d "$build/malformed.XXXXXX") || exit 1

# every table entry must have its scene, so a renamed file cannot silently drop out
for name in "${!expect[@]}"; do
    [ -f "$bad/$name" ] || fail "$name" "listed in the table but missing from $bad"
done

for scene in "$bad"/*.json; do
    name=$(basename "$scene")
    if [ -z "${expect[$name]+set}" ]; then
        fail "$name" "no expectation in malformed.sh's table"
        continue
    fi
    want=${expect[$name]}
    extra=${also[$name]:-}
    dir="$work/${name%.json}"
    mkdir -p "$dir"
    cp "$scene" "$dir/"
    # data files the scenes refer to: everything in the folder that is not a scene
    for data in "$bad"/*; do
        case "$data" in *.json) ;; *) [ -f "$data" ] && cp "$data" "$dir/" ;; esac
    done

    "$haze" render "$dir/$name" -o "$dir/out.exr" --quiet >"$dir/stdout" 2>"$dir/stderr"
    rc=$?
    line=$(head -n 1 "$dir/stderr")
    lines=$(wc -l <"$dir/stderr")
    last=$(tail -c 1 "$dir/stderr" | od -An -c | tr -d ' ')

    if [ "$rc" -ne 2 ]; then
        fail "$name" "exit status $rc, wanted 2 (stderr: $line)"
    elif [ "$lines" -ne 1 ] || [ "$last" != '\n' ]; then
        fail "$name" "stderr is not exactly one line: $(tr '\n' '|' <"$dir/stderr")"
    elif [[ "$line" != "haze: "* ]]; then
        fail "$name" "stderr does not start with \"haze: \": $line"
    elif [[ "$line" != *"$name"* ]]; then
        fail "$name" "message does not name the file: $line"
    elif [[ "$line" != *"$name$want"* ]]; then
        fail "$name" "message lacks \"$name$want\": $line"
    elif [[ "$line" != *"$extra"* ]]; then
        fail "$name" "message lacks \"$extra\": $line"
    elif [ -e "$dir/out.exr" ] || compgen -G "$dir/out.exr.tmp*" >/dev/null || [ -e "$dir/out.png" ]; then
        fail "$name" "an image was left behind: $(ls "$dir" | tr '\n' ' ')"
    else
        passed=$((passed + 1))
        rm -rf "$dir"
    fi
done

echo "$passed passed, $failed failed"
if [ "$failed" -ne 0 ]; then
    echo "failed runs are kept in $work"
    exit 1
fi
rm -rf "$work"
exit 0
