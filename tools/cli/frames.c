/* frames: `haze render --frames A:B`: a sequence rendered frame by frame, complete frames
   skipped, every frame's output its own. */
#include <stdlib.h>
#include <string.h>
#include <jansson.h>

#include "cli.h"

/* The output a scene file names for frame (render.output, else "out.exr"), resolved as the
   loader resolves it: its frame pattern filled, relative to the scene's folder. NULL when
   the file does not read as such JSON (loading it then says why). Caller frees. */
static char *scene_output_of(const char *scene, int frame) {
    json_error_t je;
    json_t *root = json_load_file(scene, 0, &je);
    if (!root) return NULL;
    const char *rel = "out.exr";
    json_t *render = json_object_get(root, "render");
    json_t *out = render ? json_object_get(render, "output") : NULL;
    char *path = NULL;
    if (render && !json_is_object(render)) goto done;
    if (out) {
        if (!json_is_string(out) || !json_string_value(out)[0]) goto done;
        rel = json_string_value(out);
    }
    char *filled = NULL;
    if (hz_frame_conversions(rel) > 0) {
        if (!(filled = hz_frame_fill(rel, frame))) goto done;
        rel = filled;
    }
    const char *slash = strrchr(scene, '/');
    if (rel[0] == '/' || !slash) {
        path = strdup(rel);
    } else {
        size_t d = slash == scene ? 1 : (size_t)(slash - scene), r = strlen(rel);
        path = malloc(d + r + 2);
        if (path) {
            memcpy(path, scene, d);
            if (path[d - 1] != '/') path[d++] = '/';
            memcpy(path + d, rel, r + 1);
        }
    }
    free(filled);
done:
    json_decref(root);
    return path;
}

/* Fails when out is the output of an earlier frame of this run. */
int check_unique_output(const frame_ctx *fc, const char *out) {
    for (int k = 0; k < fc->index - 1; ++k)
        if (fc->outs[k] && strcmp(fc->outs[k], out) == 0)
            return errorf("frame %d: its output %s is frame %d's too: give every frame its own "
                          "render.output, or -o with a pattern such as out.%%04d.exr",
                          fc->frame, out, fc->frame - (fc->index - 1 - k));
    return EXIT_OK;
}

/* Renders frames first..last of a sequence, skipping those whose output is already a
   complete EXR, and stops at the first frame that fails (exit 2): a rerun then picks up
   there. In an MPI job rank 0 decides what to skip and every rank renders the rest. */
int render_frames(const job_ctx *jc, const render_args *a) {
    int root = jc->rank == 0, rc = EXIT_OK, rendered = 0, skipped = 0;
    frame_ctx fc;
    memset(&fc, 0, sizeof fc);
    fc.count = a->last - a->first + 1;
    fc.outs = calloc((size_t)fc.count, sizeof *fc.outs);
    if (!fc.outs) rc = errorf("--frames %d:%d: out of memory", a->first, a->last);
    if (!rc && root && !a->ov.output && a->first < a->last) {
        /* one scene whose render.output holds no pattern would give every frame one file:
           say so before the first frame renders, not after */
        char *s0 = hz_frame_fill(a->scene, a->first), *s1 = hz_frame_fill(a->scene, a->first + 1);
        char *o0 = s0 ? scene_output_of(s0, a->first) : NULL, *o1 = s1 ? scene_output_of(s1, a->first + 1) : NULL;
        if (o0 && o1 && strcmp(o0, o1) == 0)
            rc = errorf("--frames %d:%d: frames %d and %d both write %s: give the scene a render.output with "
                        "a frame pattern such as out.%%04d.exr, or -o with one", a->first, a->last, a->first,
                        a->first + 1, o0);
        free(s0);
        free(s1);
        free(o0);
        free(o1);
    }
    rc = agree_step(jc, rc);
    for (int f = a->first; !rc && f <= a->last; ++f) {
        render_args fa = *a;
        char *scene = NULL, *out = NULL, *stats = NULL, *known = NULL;
        int skip = 0;
        fc.frame = f;
        fc.index = f - a->first + 1;
        scene = hz_frame_fill(a->scene, f);
        if (a->ov.output) out = hz_frame_fill(a->ov.output, f);
        if (a->stats) stats = hz_frame_fill(a->stats, f);
        if (!scene || (a->ov.output && !out) || (a->stats && !stats)) rc = errorf("out of memory");
        /* what to skip: the output as -o or the scene file names it; a frame whose scene does
           not read is rendered, so that loading it says what is wrong */
        if (!rc && root) {
            known = out ? strdup(out) : scene_output_of(scene, f);
            if (known && !(rc = check_unique_output(&fc, known))) {
                hz_error e;
                memset(&e, 0, sizeof e);
                if (hz_exr_check(known, &e) == HZ_OK) {
                    skip = 1;
                    fc.outs[fc.index - 1] = known;
                    known = NULL;
                }
            }
        }
        rc = agree_step(jc, rc);
        if (!rc && jc->mpi) {
            hz_error e;
            memset(&e, 0, sizeof e);
            hz_mpi_broadcast_int(&skip, &e);
        }
        if (!rc && skip) {
            ++skipped;
            if (root && !a->quiet)
                fprintf(stderr, "haze: frame %d (%d of %d): %s is complete, skipped\n", f, fc.index,
                        fc.count, fc.outs[fc.index - 1]);
        } else if (!rc) {
            if (root && !a->quiet)
                fprintf(stderr, "haze: frame %d (%d of %d): %s\n", f, fc.index, fc.count, scene);
            fa.scene = scene;
            fa.ov.output = out;
            fa.frame = f;
            fa.stats = stats;
            rc = render_one(jc, &fa, &fc);
            if (!rc) ++rendered;
        }
        free(known);
        free(scene);
        free(out);
        free(stats);
    }
    if (!rc && root && !a->quiet)
        fprintf(stderr, "haze: frames %d:%d: %d rendered, %d skipped as complete\n", a->first, a->last,
                rendered, skipped);
    for (int k = 0; fc.outs && k < fc.count; ++k) free(fc.outs[k]);
    free(fc.outs);
    return rc;
}
