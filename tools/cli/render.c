/* render: one frame of `haze render`: the outputs checked before rendering, the render with
   its progress, the images, statistics and checkpoint written, and the summary line. */
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "clock.h"

/* Fails early, before hours of rendering, when a file could not be written where path leads
   (the rules of every output: hz_output_check). Creates nothing. *is_file (may be NULL): 1
   for a file, 0 for a device or FIFO written in place. */
int check_writable(const char *path, const char *what, int *is_file) {
    hz_error err;
    memset(&err, 0, sizeof err);
    if (hz_output_check(path, what, is_file, &err) != HZ_OK) return errorf("%s", err.message);
    return EXIT_OK;
}

/* Removes what this run wrote at path (the file a link leads to; never a device or FIFO). */
void remove_output(const char *path) {
    hz_error err;
    hz_output_remove(path, &err);
}

/* OUT.exr -> OUT.SUFFIX (any case of ".exr"); otherwise OUT -> OUT.SUFFIX. Caller frees. */
char *path_beside(const char *exr, const char *suffix) {
    size_t n = strlen(exr);
    const char *slash = strrchr(exr, '/');
    size_t base = slash ? (size_t)(slash - exr) + 1 : 0;
    size_t keep = n;
    if (n >= base + 5) { /* a name, not just ".exr" */
        const char *ext = exr + n - 4;
        if (ext[0] == '.' && (ext[1] | 0x20) == 'e' && (ext[2] | 0x20) == 'x' &&
            (ext[3] | 0x20) == 'r')
            keep = n - 4;
    }
    size_t k = strlen(suffix);
    char *png = malloc(keep + k + 1);
    if (!png) return NULL;
    memcpy(png, exr, keep);
    memcpy(png + keep, suffix, k + 1);
    return png;
}

static char *png_path_for(const char *exr) { return path_beside(exr, ".png"); }

/* Writes the images (the preview's PNG too: the final image, for a viewer watching it) and
   the statistics; on any failure removes what it wrote. */
static int write_outputs(const render_args *a, const hz_scene *s, const hz_stats *st, const char *exr,
                         const char *png, const char *preview_png, const char *deep, int previewed, int nranks,
                         const double *rank_seconds) {
    hz_error err;
    memset(&err, 0, sizeof err);
    int rc = EXIT_OK;
    if (hz_write_exr(s, exr, &err) != HZ_OK) {
        rc = errorf("%s", err.message);
        /* the file there is this run's only if a preview wrote it */
        if (previewed) remove_output(exr);
        if (previewed) remove_output(preview_png);
        return rc;
    } else if (deep && hz_write_deep_exr(s, deep, &err) != HZ_OK) {
        rc = errorf("%s", err.message);
    } else if (png && hz_write_png(s, png, &err) != HZ_OK) {
        rc = errorf("%s", err.message);
    } else if (preview_png && hz_write_png(s, preview_png, &err) != HZ_OK) {
        rc = errorf("%s", err.message);
    } else if (a->stats) {
        rc = write_stats(a->stats, hz_scene_name(s), st, nranks, rank_seconds);
    }
    if (rc) {
        remove_output(exr);
        if (deep) remove_output(deep);
        if (png) remove_output(png);
        if (preview_png) remove_output(preview_png);
    }
    return rc;
}

/* OUT.exr -> OUT.exr.ckpt; caller frees. */
static char *checkpoint_path_for(const char *exr) {
    size_t n = strlen(exr);
    char *p = malloc(n + 6);
    if (p) {
        memcpy(p, exr, n);
        memcpy(p + n, ".ckpt", 6);
    }
    return p;
}

/* Renders one frame: a->scene with a->ov, to the scene's output. Alone, as before there
   were ranks; in an MPI job, every rank loads the scene and renders its share, rank 0 checks
   and writes the outputs, and every step's outcome is agreed, so that a failure anywhere
   fails every rank, with no image written. fc: the sequence this frame belongs to, or NULL. */
int render_one(const job_ctx *jc, const render_args *a_in, frame_ctx *fc) {
    int root = jc->rank == 0, rc = EXIT_OK;
    render_args args = *a_in, *a = &args;
    hz_checkpoint *ck = NULL;
    char *ckpt = NULL;
    hz_scene *s = NULL;
    char *png = NULL, *preview_png = NULL, *deep = NULL;
    double *rank_seconds = NULL;
    const char *exr = NULL;
    hz_error err;
    hz_stats st;
    progress prog;
    hz_status hs;
    memset(&err, 0, sizeof err);
    memset(&st, 0, sizeof st);
    memset(&prog, 0, sizeof prog);
    if (a->resume) {
        /* the checkpoint gives the scene, its overrides and the files the run writes; -o,
           --spp, --threads, --png and --stats may change them */
        hz_overrides ov = a->ov;
        const char *scene = NULL;
        if (hz_checkpoint_open(a->resume, &ck, &scene, &a->ov, &err) != HZ_OK) {
            rc = errorf("%s", err.message);
            goto done;
        }
        hz_checkpoint_extra x;
        hz_checkpoint_extra_of(ck, &x);
        a->scene = scene;
        a->frame = hz_checkpoint_frame(ck);
        a->ov.threads = ov.threads;
        if (ov.output) a->ov.output = ov.output;
        if (ov.spp > 0) a->ov.spp = ov.spp;
        a->png |= x.png;
        if (!a->stats) a->stats = x.stats;
    }
    if (hz_scene_load_frame(NULL, a->scene, &a->ov, a->frame, &s, &err) != HZ_OK || !s)
        rc = errorf("%s", err.message[0] ? err.message : "cannot load the scene");
    else if (ck && hz_checkpoint_resume(s, ck, &err) != HZ_OK)
        rc = errorf("%s", err.message);
    if ((rc = agree_step(jc, rc))) goto done;
    for (int i = 0; root && i < hz_scene_warning_count(s); ++i)
        fprintf(stderr, "haze: warning: %s\n", hz_scene_warning(s, i));

    /* only rank 0 writes, so only its view of the file system matters */
    if (root) {
        int exr_is_file = 0;
        exr = hz_scene_output(s);
        if (!exr || !exr[0])
            rc = errorf("%s: the scene names no output file (use -o OUT.exr)", a->scene);
        else if (fc && (rc = check_unique_output(fc, exr)))
            ;
        else if ((rc = check_writable(exr, "image", &exr_is_file)))
            ;
        else if (a->png && !exr_is_file)
            /* OUT.png would be made beside a device or FIFO, in /dev say */
            rc = errorf("--png: the PNG goes beside the EXR, as OUT.png, and %s is not a file", exr);
        else if (a->png && !(png = png_path_for(exr)))
            rc = errorf("out of memory");
        else if (png && (rc = check_writable(png, "PNG", NULL)))
            ;
        else if (a->preview > 0 && !exr_is_file)
            rc = errorf("--preview: the preview rewrites the EXR and OUT.preview.png beside it, and %s is not a file", exr);
        else if (a->preview > 0 && !(preview_png = path_beside(exr, ".preview.png")))
            rc = errorf("out of memory");
        else if (preview_png && (rc = check_writable(preview_png, "preview", NULL)))
            ;
        else if (hz_scene_deep(s) && !exr_is_file)
            rc = errorf("%s: render.deep writes OUT.deep.exr beside the EXR, and %s is not a file", a->scene, exr);
        else if (hz_scene_deep(s) && !(deep = path_beside(exr, ".deep.exr")))
            rc = errorf("out of memory");
        else if (deep && (rc = check_writable(deep, "deep image", NULL)))
            ;
        else if (a->stats && (rc = check_writable(a->stats, "statistics", NULL)))
            ;
        else if (!jc->mpi) {
            /* no checkpoint beside a device or FIFO unless asked for (/dev/null.ckpt, no) */
            if (a->checkpoint || a->resume || exr_is_file) {
                ckpt = a->checkpoint ? strdup(a->checkpoint) : a->resume ? strdup(a->resume) : checkpoint_path_for(exr);
                if (!ckpt) rc = errorf("out of memory");
                else rc = check_writable(ckpt, "checkpoint", NULL);
            }
        }
        if (!rc && jc->mpi && !(rank_seconds = calloc((size_t)jc->nranks, sizeof *rank_seconds)))
            rc = errorf("out of memory");
    }
    if ((rc = agree_step(jc, rc))) goto done;

    /* --time-limit counts the whole run, from the start of the process: the render stops at
       that moment (before its first sample, if loading took it all) */
    if (a->time_limit > 0) hz_set_deadline(s, process_start + a->time_limit);
    pthread_mutex_init(&prog.lock, NULL);
    prog.next_decile = 1;
    prog.start = now_seconds();
    prog.mode = a->quiet || !root ? PROGRESS_OFF : isatty(STDERR_FILENO) ? PROGRESS_BAR : PROGRESS_LINES;
    if (preview_png) {
        prog.preview_every = a->preview;
        prog.preview_last = now_seconds();
        prog.scene = s;
        prog.exr = exr;
        prog.preview_png = preview_png;
    }
    hz_progress_fn fn = prog.mode == PROGRESS_OFF && !preview_png ? NULL : on_progress;
    if (jc->mpi)
        hs = hz_mpi_render(s, fn, &prog, &st, rank_seconds, &err); /* agreed among ranks */
    else
        hs = hz_render(s, fn, &prog, &st, &err);
    progress_close(&prog);
    pthread_mutex_destroy(&prog.lock);
    if (hs != HZ_OK) {
        const char *msg = err.message[0] ? err.message : hz_status_name(hs);
        rc = jc->mpi ? report(jc, msg) : errorf("%s", msg);
        if (prog.previews) { /* what this run wrote */
            remove_output(exr);
            remove_output(preview_png);
        }
        goto done;
    }

    if (root && st.nonfinite_samples)
        fprintf(stderr, "haze: warning: %s: %llu sample values were NaN or infinite and were dropped "
                        "(nonfinite_samples in --stats)\n", a->scene, (unsigned long long)st.nonfinite_samples);
    double stopped_at = now_seconds(); /* the run's own time, before the files are written */
    if (root) rc = write_outputs(a, s, &st, exr, png, preview_png, deep, prog.previews > 0, jc->mpi ? jc->nranks : 0,
                                 rank_seconds);
    if ((rc = agree_step(jc, rc))) goto done;
    if (st.stopped) {
        /* the EXR holds what is done; the checkpoint lets a later run finish it */
        hz_checkpoint_extra x = {png != NULL, a->stats};
        if (ckpt && hz_checkpoint_write(s, ckpt, &x, &err) != HZ_OK) {
            rc = errorf("%s", err.message);
            goto done;
        }
        int sig = stop_signal;
        if (!a->quiet) {
            /* when it stopped, counted as --time-limit counts; then how long the writing took */
            char kept[2200];
            double wrote = now_seconds() - stopped_at;
            if (ckpt)
                snprintf(kept, sizeof kept, " and %s in %.2f s; resume with: haze render --resume %s", ckpt, wrote, ckpt);
            else
                snprintf(kept, sizeof kept, " in %.2f s; no checkpoint: %s is not a file (give --checkpoint FILE)", wrote,
                         exr);
            fprintf(stderr, "haze: %s at %.2f s (%.2f s rendering) with %d of %d samples per pixel: wrote %s%s%s%s\n",
                    sig == SIGINT ? "interrupted (SIGINT)" : sig == SIGTERM ? "terminated (SIGTERM)" : "time limit reached",
                    stopped_at - process_start, st.render_seconds, st.spp, st.spp_target, exr, png ? ", " : "",
                    png ? png : "", kept);
        }
        rc = sig ? 128 + sig : EXIT_TIME_LIMIT;
        goto done;
    }
    if (a->resume && hz_output_remove(a->resume, &err) != HZ_OK && !a->quiet)
        fprintf(stderr, "haze: warning: cannot remove the finished checkpoint: %s\n", err.message);
    if (fc && root && !(fc->outs[fc->index - 1] = strdup(exr))) rc = errorf("out of memory");
    if ((rc = agree_step(jc, rc))) goto done;

    if (root && !a->quiet) {
        char r[32], on[32] = "";
        format_rate(r, sizeof r, st.samples_per_second);
        if (jc->nranks > 1) snprintf(on, sizeof on, " on %d ranks", jc->nranks);
        fprintf(stderr, "haze: %dx%d rendered in %.2f s%s (%s samples/s): %s%s%s%s%s%s%s%s%s\n",
                hz_film_width(s), hz_film_height(s), st.render_seconds, on, r, exr,
                png ? ", " : "", png ? png : "", preview_png ? ", " : "", preview_png ? preview_png : "",
                deep ? ", " : "", deep ? deep : "", a->stats ? ", stats " : "", a->stats ? a->stats : "");
    }
done:
    free(rank_seconds);
    free(png);
    free(preview_png);
    free(deep);
    free(ckpt);
    hz_scene_free(s);
    hz_checkpoint_close(ck);
    return rc;
}

int render_main(const job_ctx *jc, int argc, char **argv) {
    render_args a;
    int help = 0;
    int rc = agree_step(jc, parse_render(argc, argv, &a, &help));
    if (rc) return rc;
    if (help) return jc->rank == 0 ? print_render_help() : EXIT_OK;
    if (jc->mpi && (a.time_limit > 0 || a.resume || a.checkpoint || a.preview > 0))
        return agree_step(jc, errorf("--time-limit, --resume, --checkpoint and --preview work in one process, not under MPI"));
    /* a scene too big for the machine fails while loading, with what needed how much, instead
       of swapping or being killed */
    double phys = (double)hz_physical_memory();
    hz_set_memory_limit(a.memory_limit_set ? a.memory_limit : (size_t)(0.9 * phys));
    if (!jc->mpi) catch_stop_signals();
    return a.frames ? render_frames(jc, &a) : render_one(jc, &a, NULL);
}
