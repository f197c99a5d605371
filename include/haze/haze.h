/* haze public C API: contexts; scenes loaded from a file or JSON text or built by calls;
   changes after load; rendering with progress and stop; the film and its AOVs in bulk;
   images and statistics; the aggregate walk as an interval iterator. docs/api.md is the
   guide, with a worked example; every struct that a caller fills or that may grow carries a
   `size` field, checked against the library's. */
#ifndef HAZE_HAZE_H
#define HAZE_HAZE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HZ_VERSION_MAJOR 0
#define HZ_VERSION_MINOR 1
#define HZ_VERSION_PATCH 0
#define HZ_VERSION_STRING "0.1.0"

/* HZ_API marks the library's exported functions: libhaze is built with hidden visibility,
   so the shared library exports these and nothing else (as Lua's LUA_API does). */
#if defined(_WIN32)
#define HZ_API
#elif defined(__GNUC__) || defined(__clang__)
#define HZ_API __attribute__((visibility("default")))
#else
#define HZ_API
#endif

/* Status codes returned by every fallible call. */
typedef enum hz_status {
    HZ_OK = 0,
    HZ_ERR_PARSE,       /* JSON syntax error (message has line:column) */
    HZ_ERR_INVALID,     /* a value of the wrong type, out of range, unknown key */
    HZ_ERR_IO,          /* a file could not be read or written */
    HZ_ERR_NOMEM,       /* allocation failed */
    HZ_ERR_UNSUPPORTED, /* valid per docs/scene-format.md but not implemented yet */
    HZ_ERR_INTERNAL     /* a bug: an invariant failed */
} hz_status;

/* A failed call explains itself here: one line, naming the file and the place. */
typedef struct hz_error {
    hz_status code;     /* the status the call returned */
    char message[1024]; /* one line, no newline: "file: json.path: what is wrong" */
} hz_error;

/* The status's name ("invalid scene", ...), a static string. */
HZ_API const char *hz_status_name(hz_status s);
/* The version the library was built as ("0.1.0"): compare with HZ_VERSION_STRING. */
HZ_API const char *hz_version(void);

typedef struct hz_scene hz_scene;

/* ---------------------------------------------------------------- contexts */
/* A context holds what a caller's use of haze shares: a memory account with its limit, a
   stop request, the thread count that a scene's `threads: 0` means, and a callback for
   warnings and errors. Contexts do not interfere: two contexts in one process count memory,
   stop and report apart, and may be used from different threads at the same time. Every
   call on a scene runs on the scene's context: the allocations it makes, and those of the
   threads it starts, count against that context's account and limit, and a block freed later
   goes back to the account that paid for it, whichever thread frees it.
   The entry points that take no context (hz_scene_load, hz_request_stop, hz_set_memory_limit,
   hz_memory_in_use, ...) act on the default context, which always exists.
   One context may serve several threads; a scene is used by one thread at a time (render
   threads are the library's own). */
typedef struct hz_context hz_context;

/* How bad a message is. */
typedef enum hz_message_level {
    HZ_MESSAGE_WARNING = 1, /* the call went on (NaN voxels read as 0, ...) */
    HZ_MESSAGE_ERROR = 2    /* the call failed with code and this message */
} hz_message_level;
/* Receives each warning and error of the calls on a context, one line each, from the
   thread that made the call, before the call returns. It must not call haze on the scene
   being loaded or rendered. code is HZ_OK for warnings. */
typedef void (*hz_message_fn)(void *user, hz_message_level level, hz_status code, const char *message);

typedef struct hz_context_desc {
    size_t size;            /* sizeof(hz_context_desc); hz_context_desc_init sets it */
    int threads;            /* render and build threads of scenes whose render.threads is 0
                               (and no override): 0 = all cores (the default), at most 4096 */
    size_t memory_limit;    /* bytes haze's data may hold on this context; 0 = none (default) */
    hz_message_fn message;  /* warnings and errors, or NULL (default) */
    void *message_user;     /* passed to message */
} hz_context_desc;

/* Fills d with the defaults and its size. */
HZ_API void hz_context_desc_init(hz_context_desc *d);
/* Makes a context (d NULL: the defaults). Fails with HZ_ERR_INVALID on a wrong d->size. */
HZ_API hz_status hz_context_new(const hz_context_desc *d, hz_context **out, hz_error *err);
/* Drops the caller's reference. The context lives on while scenes made on it exist, and goes
   when the last of them is freed. NULL and the default context are ignored. */
HZ_API void hz_context_release(hz_context *c);
/* The default context (never released). */
HZ_API hz_context *hz_context_default(void);
/* Stopping early, per context: asks every render on c in progress, and every later one until
   hz_context_clear_stop, to stop as hz_request_stop describes. Only an atomic store, so a
   signal handler may call it. Renders on other contexts go on. c NULL: the default context. */
HZ_API void hz_context_request_stop(hz_context *c);
HZ_API void hz_context_clear_stop(hz_context *c);
HZ_API int hz_context_stop_requested(const hz_context *c);
/* The context's memory limit (bytes, 0 = none; an allocation that would pass it fails and its
   call fails with HZ_ERR_NOMEM, naming what needed how much) and what its account holds now
   and held at most. c NULL: the default context. */
HZ_API void hz_context_set_memory_limit(hz_context *c, size_t bytes);
HZ_API size_t hz_context_memory_limit(const hz_context *c);
HZ_API size_t hz_context_memory_in_use(const hz_context *c);
HZ_API size_t hz_context_memory_peak(const hz_context *c);
/* The last error of a call on c, copied into *out (code HZ_OK: none since the context was
   made or cleared); returns its code. The setters (hz_set_*), which take no hz_error, report
   only here and to the message callback. With several threads on one context it is the last
   of theirs: use the calls' own hz_error then. */
HZ_API hz_status hz_context_last_error(const hz_context *c, hz_error *out);
HZ_API void hz_context_clear_error(hz_context *c);
/* The context a scene was made on. */
HZ_API hz_context *hz_scene_context(const hz_scene *s);

/* Options that override the scene's render block (negative / NULL = keep the scene's). */
typedef struct hz_overrides {
    size_t size;        /* sizeof(hz_overrides); hz_overrides_init sets it, the loaders check it */
    int spp;            /* samples per pixel, >0 to override */
    int threads;        /* >=0 to override (0 = all cores); -1 keeps the scene's */
    int64_t seed;       /* >=0 to override */
    int width, height;  /* >0 to override */
    const char *output; /* EXR path */
} hz_overrides;

HZ_API void hz_overrides_init(hz_overrides *o);

/* Frame patterns (sequences): a file name holding "%d", "%Nd" or "%0Nd" (N at most 16) is a
   pattern; each such conversion is filled with the frame number as printf fills it, and "%%"
   there is a literal %. A scene path with no conversion is taken literally, '%' and all. */
#define HZ_MAX_FRAME 999999999
/* How many conversions name holds; -1 when a '%' begins anything else. */
HZ_API int hz_frame_conversions(const char *name);
/* name with its conversions filled for frame (0 to HZ_MAX_FRAME) and "%%" as "%"; malloc'd
   (free() it); NULL when out of memory, frame is out of range or a '%' begins anything else. */
HZ_API char *hz_frame_fill(const char *name, int frame);
/* hz_scene_load_file for one frame of a sequence: frame (0 to HZ_MAX_FRAME) fills the frame
   patterns of the scene's file paths (grids, meshes, maps, render.output); -1 loads as
   hz_scene_load_file, where a pattern is an error naming its key. */
HZ_API hz_status hz_scene_load_frame(hz_context *ctx, const char *path, const hz_overrides *ov, int frame,
                                     hz_scene **out, hz_error *err);

/* Loads and validates a scene file, then builds its aggregates; on the default context.
   ov may be NULL (no overrides). */
HZ_API hz_status hz_scene_load(const char *path, const hz_overrides *ov, hz_scene **out, hz_error *err);
/* The same on context ctx (NULL: the default context). */
HZ_API hz_status hz_scene_load_file(hz_context *ctx, const char *path, const hz_overrides *ov, hz_scene **out,
                                    hz_error *err);
/* Loads a scene from JSON text (UTF-8, NUL-terminated) as hz_scene_load loads a file:
   relative paths in it (files, render.output) are taken from base_dir (NULL: the working
   folder), and messages name it `name` (NULL: "<text>"), a parse error as name:line:column.
   ov may be NULL. The scene keeps no pointer to text. */
HZ_API hz_status hz_scene_load_text(hz_context *ctx, const char *text, const char *base_dir, const char *name,
                                    const hz_overrides *ov, hz_scene **out, hz_error *err);
/* Frees a scene (loaded, built or not yet committed) and every object handle made on it.
   NULL is ignored. */
HZ_API void hz_scene_free(hz_scene *s);

/* ---------------------------------------------------------------- scenes built by calls */
/* In the manner of Open VKL: make an empty scene, make objects on it, set their keys with
   typed setters, then commit. The keys are the scene format's own (docs/scene-format.md,
   docs/scene-format-extensions.md), so a scene built by calls is the JSON scene that has
   those keys with those values, and hz_scene_commit reads it through the same loader as a
   file: the scene is bitwise the JSON scene (same image), and a bad value fails with the
   message the file would give, JSON path included ("built: volumes[0].density.type:
   unknown type ..."). Nested keys take dotted paths ("density.type", "octree.threshold"),
   array elements an index ("motion[1].time", "transform[0].translate"): missing objects and
   arrays on the way are made (an index may be at most the array's length, which appends).
   A setter checks only the handle, the path's form and the scene's state; the values are
   checked by hz_scene_commit. A setter's failure (HZ_ERR_INVALID) goes to the context's last
   error and message callback, and hz_scene_commit then fails with the first such message,
   so that a build with a bad call cannot commit as if the call had worked. */
typedef struct hz_object hz_object;

/* What an object is: one part of the scene format's top level. */
typedef enum hz_kind {
    HZ_KIND_RENDER = 0,    /* the "render" block: one per scene, no name */
    HZ_KIND_CAMERA = 1,    /* the "camera": one per scene, no name, required */
    HZ_KIND_LIGHT = 2,     /* an element of "lights", in the order made; name optional (its "name") */
    HZ_KIND_MATERIAL = 3,  /* a member of "materials": name required */
    HZ_KIND_SHAPE = 4,     /* an element of "shapes", in the order made; no name */
    HZ_KIND_AGGREGATE = 5, /* a member of "aggregates": name required */
    HZ_KIND_VOLUME = 6     /* an element of "volumes", in the order made; name optional (its "name") */
} hz_kind;

/* An empty scene to build on ctx (NULL: the default context): relative paths that its keys
   name are taken from base_dir (NULL: the working folder) and messages name it `name` (NULL:
   "built"). */
HZ_API hz_status hz_scene_new(hz_context *ctx, const char *base_dir, const char *name, hz_scene **out,
                              hz_error *err);
/* Makes an object of a kind on a scene that is not committed yet; name as hz_kind says (a
   second render or camera, a repeated material or aggregate name, or a name where none is
   allowed fail with HZ_ERR_INVALID). The handle stays valid until hz_object_release or
   hz_scene_free. */
HZ_API hz_status hz_object_new(hz_scene *s, hz_kind kind, const char *name, hz_object **out, hz_error *err);
/* Ends a handle: the object stays in the scene as set; any later use of the handle fails
   with HZ_ERR_INVALID ("used after hz_object_release"). NULL is ignored. */
HZ_API void hz_object_release(hz_object *o);

/* Typed setters: key is a path in the object as above; a value set again replaces the old.
   hz_set_float takes a double (the loader rounds to 32-bit float as for JSON numbers). */
HZ_API hz_status hz_set_float(hz_object *o, const char *key, double v);
HZ_API hz_status hz_set_int(hz_object *o, const char *key, int64_t v);
HZ_API hz_status hz_set_bool(hz_object *o, const char *key, int v);
HZ_API hz_status hz_set_string(hz_object *o, const char *key, const char *v);
/* [x, y, z]: points, directions, RGB colours. */
HZ_API hz_status hz_set_vec3(hz_object *o, const char *key, double x, double y, double z);
/* An array of n numbers: a 16-number row-major matrix ("transform"), a shutter, a dense
   density's "values" (n may be large: 4 bytes a value in, about 40 held until commit). */
HZ_API hz_status hz_set_floats(hz_object *o, const char *key, const float *v, size_t n);
/* The same for a 4x4 row-major matrix: hz_set_floats with n = 16. */
HZ_API hz_status hz_set_matrix(hz_object *o, const char *key, const float m[16]);
/* [[lo], [hi]]: a box ("bounds"). */
HZ_API hz_status hz_set_box(hz_object *o, const char *key, const float lo[3], const float hi[3]);
/* An array of n strings: "aovs", a volume's "lights". */
HZ_API hz_status hz_set_strings(hz_object *o, const char *key, const char *const *v, size_t n);
/* Any value as JSON text (a transform as a list of steps, say); HZ_ERR_PARSE on bad JSON. */
HZ_API hz_status hz_set_json(hz_object *o, const char *key, const char *json);
/* Removes a key (absent: no-op). */
HZ_API hz_status hz_unset(hz_object *o, const char *key);

/* A density the caller computes, as a density type that only the API can make. value is the
   density (>= 0) at a point of the volume's local space; range gives a conservative
   [*lo, *hi] of it over a local box (every value at a point of the box must lie within:
   the octree's majorants rest on it, and a range too low biases the image). Both are called
   from the library's render and build threads at the same time, and from the thread that
   commits: they must be thread-safe, must not call haze on this scene, and must be pure
   functions of their arguments (the image is a pure function of the scene and the seed).
   user must outlive the scene. A NaN, infinite or negative result reads as 0 (hi: as a
   range of [0, 0] would). Density is 0 outside [bounds_lo, bounds_hi]. */
typedef float (*hz_density_value_fn)(void *user, const float p[3]);
typedef void (*hz_density_range_fn)(void *user, const float lo[3], const float hi[3], float *min, float *max);
typedef struct hz_density_callbacks {
    size_t size;                /* sizeof(hz_density_callbacks) */
    hz_density_value_fn value;  /* density at a local point, required */
    hz_density_range_fn range;  /* conservative range over a local box, required */
    float bounds_lo[3];         /* local-space support: lower corner */
    float bounds_hi[3];         /* upper corner; lo < hi on every axis (checked by commit) */
    void *user;                 /* passed to both */
} hz_density_callbacks;
/* Makes a volume's density the callbacks: sets its "density" to {"type": "callback",
   "bounds": [lo, hi]} (the loader checks the bounds; a "callback" type in a file is
   unknown), with the functions kept beside. A volume object only. */
HZ_API hz_status hz_set_density_callbacks(hz_object *volume, const hz_density_callbacks *cb);

/* Reads the objects set so far as a scene (every check of a file load, with the same
   messages), prepares volumes, builds aggregates, surfaces, lights and the film: the scene
   can then render. Committing twice, or a failed setter before, fails with HZ_ERR_INVALID.
   A failed commit leaves the scene uncommitted: fix the keys and commit again. ov may be
   NULL. */
HZ_API hz_status hz_scene_commit(hz_scene *s, const hz_overrides *ov, hz_error *err);

/* ---------------------------------------------------------------- changes after load */
/* A loaded or committed scene may change its camera, render.width, height, spp, seed,
   threads, max_depth and output, and its lights' intensities (radiance, irradiance and an
   environment map's scale), then render again, without reading any file again and without
   rebuilding its aggregates but where the change reaches them:
   - width or height: a new film (the old samples go);
   - spp, seed, threads, max_depth, output: nothing else;
   - the camera's type, fov, height, transform or motion: the aggregates with a camera-space
     octree (octree.space "camera", built in the camera's frame) are rebuilt; world-space
     ones are kept as they are;
   - the camera's shutter: every aggregate and the surfaces are rebuilt (moving volumes are
     swept over the new shutter, velocity-blurred densities sized for it, and the octree's
     time spans quantise the shutter), then volume lights and light selection;
   - a light's intensity: light selection again (an environment map's scale: its map is
     read again, as a fresh load would).
   The scene is then bitwise the scene loaded fresh with those values: same image.
   Changes are made with the setters on the objects hz_scene_object gives (or the handles a
   build made), and take effect at hz_scene_update. A key outside the list above fails at
   hz_scene_update with HZ_ERR_UNSUPPORTED naming it ("lights[0].center: cannot change after
   load: make a new scene"); a bad value fails as at load. A failed update changes nothing
   and drops the pending changes. */
/* The object of a loaded or committed scene: HZ_KIND_RENDER or HZ_KIND_CAMERA (index 0) or
   HZ_KIND_LIGHT (index into lights, in file order). Release it with hz_object_release (or
   leave it to hz_scene_free). */
HZ_API hz_status hz_scene_object(hz_scene *s, hz_kind kind, int index, hz_object **out, hz_error *err);
/* Applies the changes set since the last load, commit or update. */
HZ_API hz_status hz_scene_update(hz_scene *s, hz_error *err);

/* Kinds of rays the statistics count apart (hz_stats.by_kind). */
enum {
    HZ_RAYS_CAMERA = 0,   /* camera rays of the lighting pass */
    HZ_RAYS_ALPHA = 1,    /* camera rays of the alpha pass */
    HZ_RAYS_SHADOW = 2,   /* shadow rays (next-event estimation; emission rays toward volume lights) */
    HZ_RAYS_INDIRECT = 3, /* the path after a scattering event */
    HZ_RAY_KINDS = 4
};

/* Counters of one kind of ray. Tracking efficiency is real_collisions /
   free_flight_evaluations: 1 is the physical limit (every evaluation a real collision). */
typedef struct hz_ray_counts {
    uint64_t rays;
    uint64_t segments;                /* majorant segments walked */
    uint64_t descents;                /* octree inner nodes their walks descended (the walk's
                                         work beside the segments it yields) */
    uint64_t density_evaluations;     /* every one these rays made */
    uint64_t free_flight_evaluations; /* of those, the ones free-flight sampling (delta tracking) made */
    uint64_t real_collisions;
    uint64_t null_collisions;         /* delta tracking's fictitious collisions */
    uint64_t ratio_tracking_steps;    /* ratio tracking's collisions (transmittance, ratio alpha):
                                         neither real nor null collisions */
} hz_ray_counts;

/* Render statistics; counters are exact sums of per-thread counters. hz_scene_render checks
   size (set it to sizeof(hz_stats)); hz_render and the other renders of the first API fill
   every field, size included. */
typedef struct hz_stats {
    size_t size;                  /* sizeof(hz_stats) */
    uint64_t camera_rays;         /* primary rays of the lighting pass */
    uint64_t alpha_rays;          /* primary rays of the alpha pass */
    uint64_t shadow_rays;         /* rays toward lights (next-event estimation) */
    uint64_t indirect_rays;       /* rays continuing a path after a scattering */
    uint64_t density_evaluations; /* calls of one volume's density(p) */
    uint64_t segments;            /* majorant segments walked */
    uint64_t descents;            /* octree inner nodes descended */
    uint64_t real_collisions;     /* tentative collisions accepted as scattering/absorption */
    uint64_t null_collisions;     /* delta tracking's fictitious collisions (ratio tracking's
                                     are ratio_tracking_steps) */
    uint64_t ratio_tracking_steps;
    uint64_t nonfinite_samples;   /* dropped sample values */
    double build_seconds;         /* aggregate builds */
    double render_seconds;        /* rendering only */
    double render_cpu_seconds;    /* CPU time of the render threads (what load from other
                                     processes on a shared machine does not inflate) */
    double samples_per_second;    /* pixel samples per second of render time */
    int spp;                      /* samples per pixel rendered */
    int threads;                  /* render threads used */
    int width, height;            /* image size */
    uint64_t seed;                /* base seed */
    int spp_target;               /* samples per pixel asked for */
    int stopped;                  /* 1: stopped early (hz_request_stop, time limit); spp is
                                     then the fewest samples any pixel reached */
    hz_ray_counts by_kind[HZ_RAY_KINDS]; /* the counters above, per kind of ray */
} hz_stats;

/* Progress: called about ten times a second from the thread that called hz_render, never
   from a worker; done and total count pixel samples of the frame (the alpha pass runs with
   each sample, so it is not counted apart); done never decreases within one render. */
typedef void (*hz_progress_fn)(void *user, uint64_t done, uint64_t total, double seconds);

/* Renders the loaded scene into its film; progress may be NULL. */
HZ_API hz_status hz_render(hz_scene *s, hz_progress_fn progress, void *user, hz_stats *stats, hz_error *err);

/* Progress that may stop the render: called as hz_progress_fn is; a non-zero return stops
   this render as a stop request would (the workers finish their tiles, hz_scene_render
   returns HZ_OK with stats->stopped set and an even image of fewer samples), and other
   renders go on. */
typedef int (*hz_progress_stop_fn)(void *user, uint64_t done, uint64_t total, double seconds);
typedef struct hz_render_desc {
    size_t size;                  /* sizeof(hz_render_desc); hz_render_desc_init sets it */
    hz_progress_stop_fn progress; /* or NULL (default) */
    void *user;                   /* passed to progress */
} hz_render_desc;
HZ_API void hz_render_desc_init(hz_render_desc *d);
/* Renders as hz_render does, with d (NULL: no progress); checks d->size and stats->size.
   Stops early on the scene context's stop request (hz_context_request_stop) or when progress
   says so. */
HZ_API hz_status hz_scene_render(hz_scene *s, const hz_render_desc *d, hz_stats *stats, hz_error *err);

/* Stopping early. hz_request_stop asks every render in progress (and the next one) to stop:
   workers finish the tiles in flight, take no more, and hz_render returns HZ_OK with
   stats->stopped set; the film then holds an even image of fewer samples (each pixel's count
   is kept), which hz_write_exr writes with haze:spp (reached), haze:spp_target and
   haze:complete 0, and hz_checkpoint_write saves for hz_checkpoint_resume. It only stores an
   atomic flag, so a signal handler may call it. hz_clear_stop forgets the request. These act
   on the default context: renders of scenes on other contexts go on (hz_context_request_stop
   stops those). */
HZ_API void hz_request_stop(void);
HZ_API void hz_clear_stop(void);
HZ_API int hz_stop_was_requested(void);
/* Render seconds after which the next renders of s stop as above; 0 = none. */
HZ_API void hz_set_time_limit(hz_scene *s, double seconds);
/* A moment, in seconds of CLOCK_MONOTONIC, at which the next renders of s stop as above
   (at once, before any sample, if it has passed when a render starts); 0 = none. The CLI's
   --time-limit is a deadline counted from the start of the process. */
HZ_API void hz_set_deadline(hz_scene *s, double monotonic_seconds);

/* Checkpoints: the film's sums and per-pixel sample counts, the scene's path, a hash of the
   scene file, the overrides it was loaded with and the other files the run writes (extra).
   Resuming renders exactly the samples that are missing, so the finished image is bitwise
   the image of an uninterrupted render. */
typedef struct hz_checkpoint_extra {
    int png;           /* 1: the run writes a PNG preview beside its EXR */
    const char *stats; /* the statistics file it writes, or NULL (kept as an absolute path) */
} hz_checkpoint_extra;
/* extra may be NULL (no PNG, no statistics). */
HZ_API hz_status hz_checkpoint_write(const hz_scene *s, const char *path, const hz_checkpoint_extra *extra,
                              hz_error *err);
typedef struct hz_checkpoint hz_checkpoint;
/* Reads a checkpoint: *scene_path and *ov (output, spp, seed, size, as the interrupted
   render had them; ov->output points into the checkpoint) to load the scene with. */
HZ_API hz_status hz_checkpoint_open(const char *path, hz_checkpoint **out, const char **scene_path,
                             hz_overrides *ov, hz_error *err);
/* Puts the checkpoint's samples into the film of s (loaded from that scene with those
   overrides, though spp may be raised): the next hz_render goes on from there. */
HZ_API hz_status hz_checkpoint_resume(hz_scene *s, const hz_checkpoint *ck, hz_error *err);
HZ_API void hz_checkpoint_close(hz_checkpoint *ck);
/* The files besides the EXR that the interrupted run wrote (stats points into ck); none for a
   checkpoint of format 1, which did not keep them. */
HZ_API void hz_checkpoint_extra_of(const hz_checkpoint *ck, hz_checkpoint_extra *extra);
/* The frame whose patterns the stopped render's scene filled (load it with
   hz_scene_load_frame), or -1 when none did. */
HZ_API int hz_checkpoint_frame(const hz_checkpoint *ck);

/* Writes the film: EXR (RGB, A unless render.alpha is false, AOVs, metadata), as every
   output file is written (see hz_output_check). */
HZ_API hz_status hz_write_exr(const hz_scene *s, const char *path, hz_error *err);
/* Writes an sRGB, clamped 8-bit PNG preview. */
HZ_API hz_status hz_write_png(const hz_scene *s, const char *path, hz_error *err);
/* Deep output (render.deep): whether the scene keeps a deep image, and writes it: a deep
   scanline EXR whose pixels hold samples with Z and ZBack along the camera ray, flattening
   to the image hz_write_exr writes. */
HZ_API int hz_scene_deep(const hz_scene *s);
HZ_API hz_status hz_write_deep_exr(const hz_scene *s, const char *path, hz_error *err);
/* A live preview: may be called while hz_render runs (from its progress callback, say).
   Writes the film as it stands, each 16x16 tile as of its last finished pass (never a
   pixel a worker is changing): the EXR at exr (haze:complete 0, haze:spp the fewest
   samples so far) and the PNG at png, either NULL to skip; each as every output is
   written, through a temporary renamed onto it, so a viewer never reads half a file. */
HZ_API hz_status hz_write_preview(const hz_scene *s, const char *exr, const char *png, hz_error *err);

/* Output files. Every file haze writes (the EXR and PNG above, checkpoints, and whatever a
   caller writes through hz_write_file, such as the CLI's statistics) follows one rule:
   - a symbolic link, a chain of them or a dangling one, is followed to its final target,
     and the link stays;
   - a regular file, or a name not taken yet, is written to a temporary beside that target
     (TARGET.tmp-PID) and renamed onto it once whole: a failed write leaves the target as it
     was; a file replaced keeps its permission bits;
   - a character device (/dev/null discards, /dev/stdout) or a FIFO that a process reads is
     written in place, in one pass, and never removed; a write error there (/dev/full) fails;
   - a directory, a block device, a socket or a FIFO that no process reads is refused.
   hz_output_check says, before hours of rendering and without creating anything, whether
   path can be written so ("cannot write WHAT PATH: why" in err otherwise); *is_file (may be
   NULL) is then 1 for a file (through a temporary), 0 for a device or FIFO. */
HZ_API hz_status hz_output_check(const char *path, const char *what, int *is_file, hz_error *err);
/* Writes n bytes as the file at path, by the rule above. */
HZ_API hz_status hz_write_file(const char *path, const char *what, const void *data, size_t n, hz_error *err);
/* Removes what a failed run wrote at path: the regular file that path leads to, if any;
   never a link itself, a device, a FIFO or a folder. */
HZ_API hz_status hz_output_remove(const char *path, hz_error *err);

/* Scene facts as a JSON string (caller frees with free()); NULL for a scene built by calls
   and not committed yet. */
HZ_API char *hz_scene_info_json(const hz_scene *s, int pretty);
/* Human-readable summary (caller frees; NULL as above). */
HZ_API char *hz_scene_info_text(const hz_scene *s);

HZ_API const char *hz_scene_output(const hz_scene *s);
/* The scene path as the user gave it: for a render resumed from a checkpoint (loaded from
   the absolute path the checkpoint keeps), as the first run was given it. The EXR's
   haze:scene holds it. */
HZ_API const char *hz_scene_name(const hz_scene *s);

/* Warnings recorded while loading (for example NaN voxels set to 0), one line each. */
HZ_API int hz_scene_warning_count(const hz_scene *s);
HZ_API const char *hz_scene_warning(const hz_scene *s, int i);

/* The rendered film: size, and per pixel the mean of channels R, G, B, A and the variance of
   that mean (sample variance / spp), so callers can test within standard errors. */
HZ_API int hz_film_width(const hz_scene *s);
HZ_API int hz_film_height(const hz_scene *s);
HZ_API void hz_film_pixel(const hz_scene *s, int x, int y, double mean[4], double var_of_mean[4]);

/* The film in bulk. Channels are numbered 0 .. count-1: R, G, B, A, then the AOVs' (named
   as in the EXR: "albedo.R", "depth.Z", "density_evals.Y", ...), A always present (zeros
   when render.alpha is false). */
HZ_API int hz_film_channel_count(const hz_scene *s);
/* The channel's name, or NULL out of range. */
HZ_API const char *hz_film_channel_name(const hz_scene *s, int channel);
/* The channel named name, or -1. */
HZ_API int hz_film_channel_index(const hz_scene *s, const char *name);
/* What hz_film_read reads. */
typedef enum hz_film_quantity {
    HZ_FILM_MEAN = 0,    /* per pixel the mean of its samples (what the EXR holds) */
    HZ_FILM_VARIANCE = 1 /* the variance of that mean (sample variance / samples): channels
                            R, G, B and A only, the ones whose squares the film keeps */
} hz_film_quantity;
/* Reads channels [first, first + count) of every pixel into dst as float32: row y (0 at the
   top) starts at byte y * row_stride of dst (0: packed, width * count * 4 bytes; else at
   least that, a multiple of 4), its pixels left to right, each count floats in channel order
   (count 1: one plane; count hz_film_channel_count: interleaved). A pixel with no samples
   reads 0. */
HZ_API hz_status hz_film_read(const hz_scene *s, int first, int count, hz_film_quantity what, float *dst,
                              size_t row_stride, hz_error *err);
/* Samples each pixel holds (spp, or fewer after a stop), as hz_film_read lays out one
   channel (row_stride in bytes, 0: packed). */
HZ_API hz_status hz_film_read_samples(const hz_scene *s, uint32_t *dst, size_t row_stride, hz_error *err);

/* ---------------------------------------------------------------- frames in parts */
/* Renders part `part` of `nparts` (0 <= part < nparts) of the frame: the pixels (x, y) with
   (x + y) mod nparts == part, each with all its samples; the film is zero elsewhere.
   Adding the films of all parts with hz_film_add gives bitwise the film of hz_render.
   progress and stats count this part's samples only. */
HZ_API hz_status hz_render_part(hz_scene *s, int part, int nparts, hz_progress_fn progress, void *user,
                         hz_stats *stats, hz_error *err);
/* Adds src's film to dst's (sums and sums of squares); both need the same size, channels and
   spp. */
HZ_API hz_status hz_film_add(hz_scene *dst, const hz_scene *src, hz_error *err);
/* HZ_OK when path is a complete EXR: a regular file that opens, has R, G and B channels and
   decodes in every pixel of every channel it has (A, absent when the scene has render.alpha
   false, and the AOV layers; a truncated or damaged file does not decode), and is not the
   image of a render stopped early (haze:complete 0); otherwise why not, in err. */
HZ_API hz_status hz_exr_check(const char *path, hz_error *err);

/* Memory: haze counts the bytes its own data holds (films, grids read or mapped, octrees,
   meshes' normals; not the libraries' internals), per context: the bytes asked of the system
   allocator, 24 bytes a block included, so the same work counts the same. With a limit set,
   an allocation that would pass it fails and the call fails with HZ_ERR_NOMEM and a message
   saying what needed how much. 0 = no limit (the library's default; the CLI defaults to 90% of
   physical memory). These four act on the default context (hz_context_set_memory_limit and
   friends on any). */
HZ_API void hz_set_memory_limit(size_t bytes);
HZ_API size_t hz_memory_limit(void);
HZ_API size_t hz_memory_in_use(void);
HZ_API size_t hz_memory_peak(void);
/* Physical memory of the machine in bytes (0 if unknown). */
HZ_API size_t hz_physical_memory(void);

/* ---------------------------------------------------------------- many processes (MPI) */
/* Calls marked collective must be made by every rank, in the same order. Built without MPI
   (CMake -DHAZE_MPI=OFF, the default), hz_mpi_built() is 0 and hz_mpi_init fails with
   HZ_ERR_UNSUPPORTED. */
HZ_API int hz_mpi_built(void);
/* How many processes an MPI launcher (mpirun, mpiexec, srun) started, as announced in the
   environment; 0 when the process was not started by one. Needs no MPI. */
HZ_API int hz_mpi_launched(void);
/* Starts MPI with threads funneled through the caller (unless the caller started it
   already); gives this process's rank and the number of ranks. argc and argv: main's, which
   MPI may strip of its own arguments, or NULL. */
HZ_API hz_status hz_mpi_init(int *argc, char ***argv, int *rank, int *nranks, hz_error *err);
/* Ends MPI if hz_mpi_init started it; a no-op when hz_mpi_init did not succeed. */
HZ_API void hz_mpi_finalize(void);
/* Collective: each rank gives its own status (and, when failing, its message in err).
   Returns HZ_OK on every rank when every rank gave HZ_OK; else, on every rank, the status
   and message of the lowest failing rank, the message prefixed "rank N: " unless all ranks
   failed. */
HZ_API hz_status hz_mpi_agree(hz_status st, hz_error *err);
/* Collective: sets *v on every rank to rank 0's value. */
HZ_API hz_status hz_mpi_broadcast_int(int *v, hz_error *err);
/* Collective: renders this rank's share of the loaded frame (the pixels of hz_render_part
   with part = rank) and sums the films onto rank 0, whose film is then bitwise the film of
   hz_render. Every rank must have loaded the same scene (checked: size, channels, spp and
   seed). stats: on rank 0 the counters summed over ranks, render_seconds the slowest rank's
   render plus the reduction, threads summed; elsewhere the rank's own. rank_seconds: NULL
   or nranks values, filled on rank 0 with each rank's own render seconds (-1 if unknown).
   progress (rank 0 only) counts rank 0's share, scaled to the frame. A failure on any rank
   is agreed as by hz_mpi_agree. With threads 0 (all cores), a rank uses the cores it is
   bound to, or its share of the host's cores when several ranks share an unbound host. */
HZ_API hz_status hz_mpi_render(hz_scene *s, hz_progress_fn progress, void *user, hz_stats *stats,
                        double *rank_seconds, hz_error *err);

/* ---------------------------------------------------------------- the aggregate walk */
/* haze as a volume-acceleration library: the walk that its trackers use, over an aggregate
   of volumes and its octree (or grid, or global majorant), as an interval iterator in the
   manner of Open VKL. For a ray, an aggregate, a ray class and a time, the iterator yields
   intervals in increasing t on which the summed extinction (1/unit) of the aggregate's
   volumes visible to that class lies in [minorant, majorant] at every point and that time:
   majorants are conservative, so delta tracking against them is unbiased. Intervals where
   the aggregate is surely empty are skipped. Scenes are read-only here: iterators and
   hz_sample_extinction may run in many threads at once on one scene (not during its
   hz_scene_update). */
typedef enum hz_ray_class {
    HZ_RAY_CAMERA = 0,  /* primary rays: volumes with visibility.camera */
    HZ_RAY_SHADOW = 1,  /* rays toward lights: visibility.shadow */
    HZ_RAY_INDIRECT = 2 /* rays after a scattering: visibility.indirect */
} hz_ray_class;

typedef struct hz_ray {
    float org[3];  /* origin, world space */
    float dir[3];  /* direction, world space (need not be unit: t is its parameter, and an
                      interval's optical depth is then majorant * (t1 - t0) * |dir|) */
    float tnear;   /* the walk covers [tnear, tfar] of org + t * dir */
    float tfar;
    float time;    /* shutter time: where moving volumes are */
} hz_ray;

typedef struct hz_interval {
    float t0, t1;    /* ray parameter range, t0 < t1 */
    float majorant;  /* >= the summed extinction at every point of it (1/unit) */
    float minorant;  /* <= it (0 when nothing better is known) */
} hz_interval;

/* Caller-allocated iterator state: no allocation per ray. */
#define HZ_INTERVAL_ITER_BYTES 4096
typedef struct hz_interval_iter {
    size_t size; /* sizeof(hz_interval_iter): set it before hz_interval_iter_begin */
    union {
        unsigned char bytes[HZ_INTERVAL_ITER_BYTES];
        double align_double;
        void *align_pointer;
        uint64_t align_u64;
    } state;     /* the library's; keep it where it is while iterating (no copy) */
} hz_interval_iter;

/* Aggregates of a loaded scene: 0 is "global", then the named ones in file order. */
HZ_API int hz_aggregate_count(const hz_scene *s);
/* The aggregate named name, or -1. */
HZ_API int hz_aggregate_index(const hz_scene *s, const char *name);
/* Starts a walk of ray over aggregate agg for class cls. Checks it->size, agg, cls and that
   the ray is finite with tnear <= tfar. */
HZ_API hz_status hz_interval_iter_begin(hz_interval_iter *it, const hz_scene *s, int agg, hz_ray_class cls,
                                        const hz_ray *ray, hz_error *err);
/* The next interval into *out; 0 when the walk is over. */
HZ_API int hz_interval_iter_next(hz_interval_iter *it, hz_interval *out);
/* The summed extinction (1/unit) of aggregate agg's volumes visible to class cls at world
   point p and time, as the trackers see it (the quantity the majorants bound); NaN for a bad
   agg or cls (reported to the context). */
HZ_API float hz_sample_extinction(const hz_scene *s, int agg, hz_ray_class cls, const float p[3], float time);

#ifdef __cplusplus
}
#endif
#endif
