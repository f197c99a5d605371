/* scene: the validated, in-memory scene that loading produces and rendering reads. */
#ifndef HZ_SCENE_H
#define HZ_SCENE_H

#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>
#include "haze/haze.h"
#include "vec.h"
#include "xform.h"
#include "density.h"
#include "error.h"
#include "volume.h"
#include "accel.h"

#define HZ_LIGHTGROUPS_MAX 8   /* light groups with an AOV (render.aovs "lightgroup:NAME") */
#define HZ_DEEP_MAX 64         /* most deep samples (bins) a pixel may keep (render.deep_samples) */
#define HZ_LIGHTGROUP_NAME 17  /* a group's name: up to 16 letters, digits or '_', and NUL */

enum { ALPHA_DELTA = 0, ALPHA_RATIO = 1 };
/* render.transmittance (an extension; track.h): the estimator of shadow, NEE and ratio-alpha
   transmittance (render.sampler's values are sampler.h's SAMPLER_*) */
enum { TRANS_RATIO = 0, TRANS_MARCH = 1 };
/* render.light_sampling (an extension): how direct light is estimated */
enum { LIGHTS_MIS = 0, LIGHTS_LIGHT = 1, LIGHTS_PHASE = 2 };
/* render.volume_light_sampling (an extension; vlight.h): emission of volumes by the collision
   estimator alone, or also as next-event-estimation light sources, with or without the
   visibility term in their importance */
enum { VLIGHTS_COLLISION = 0, VLIGHTS_NEE = 1, VLIGHTS_VISIBILITY = 2 };
/* render.volume_sampling (an extension; vds.h): single scattering from lights at volume
   vertices by distance sampling's next-event estimation (delta), or by product importance
   sampling with virtual density segments along every ray (vds) */
enum { VSAMPLING_DELTA = 0, VSAMPLING_VDS = 1 };

enum {
    AOV_ALBEDO = 1u << 0,
    AOV_DEPTH = 1u << 1,
    AOV_EMISSION = 1u << 2,
    AOV_DIRECT = 1u << 3,
    AOV_INDIRECT = 1u << 4,
    AOV_DENSITY_EVALS = 1u << 5,
    AOV_SPP = 1u << 6 /* samples per pixel, from the film's counts (adaptive sampling) */
};

typedef struct render_params {
    int width, height;    /* pixels */
    int spp;              /* camera samples per pixel */
    int max_depth;        /* scattering events per path */
    uint64_t seed;
    int threads;          /* 0 = all cores */
    char *output;         /* EXR path (owned) */
    int alpha;            /* write A from the alpha pass */
    int alpha_estimator;  /* ALPHA_DELTA / ALPHA_RATIO */
    int accel;            /* ACCEL_* */
    int grid_resolution;  /* cells per axis of the grid baseline */
    octree_params octree;
    unsigned aovs;        /* AOV_* bits */
    int light_sampling;   /* LIGHTS_*: MIS of light and phase/BSDF sampling, or one alone */
    int volume_light_sampling;   /* VLIGHTS_* (volume lights, vlight.c) */
    int volume_light_resolution; /* cells per axis of a volume light's table (vlight.c) */
    int equiangular;             /* equiangular sampling toward sphere and quad lights (integrator.c) */
    int volume_sampling;         /* VSAMPLING_* (vds.c) */
    int vds_candidates;          /* candidates per ray of virtual-density-segment sampling (vds.c) */
    double noise_target;         /* adaptive sampling: a pixel stops once the relative standard
                                    error of its mean is at most this (film_converged); 0: off */
    int min_spp;                 /* adaptive sampling: samples every pixel takes first */
    int exr_type;                /* render.exr.type: EXRIO_FLOAT or EXRIO_HALF (exrio.h) */
    int exr_compression;         /* render.exr.compression: EXRIO_ZIP, ... (exrio.h) */
    int deep;                    /* render.deep: also a deep image (film.h, OUT.deep.exr) */
    int deep_samples;            /* render.deep_samples: most deep samples (bins) a pixel keeps */
    int nlightgroups;            /* light groups with an AOV, in render.aovs order */
    char lightgroups[HZ_LIGHTGROUPS_MAX][HZ_LIGHTGROUP_NAME]; /* their names (AOV layer lightgroup_NAME) */
    int lightgroup_aov[HZ_LIGHTGROUPS_MAX]; /* index in render.aovs of each (for messages) */
    int sampler;                 /* SAMPLER_* (sampler.h) */
    int transmittance;           /* TRANS_*: residual ratio tracking, or unbiased ray marching */
} render_params;

enum { CAM_PERSPECTIVE = 0, CAM_ORTHOGRAPHIC = 1 };
/* camera.sensor_fit: which side of the image the sensor's width (or height) spans, as
   Blender's: auto (the width spans the longer side), horizontal, vertical */
enum { FIT_AUTO = 0, FIT_HORIZONTAL = 1, FIT_VERTICAL = 2 };
typedef struct camera {
    int type;
    float fov;          /* vertical field of view, degrees (perspective, without focal_length) */
    float height;       /* world-space view height (orthographic) */
    float focal_length; /* mm; > 0: the field of view follows from it and the sensor */
    float sensor[2];    /* sensor width, height, mm */
    int sensor_fit;     /* FIT_* */
    float aperture;     /* lens radius, scene units; 0: a pinhole (no depth of field) */
    float focus;        /* distance of the plane in focus along the view axis, scene units */
    motion xf;          /* camera-to-world */
    float shutter[2];   /* shutter open, close (shutter units) */
} camera;

enum { LIGHT_DISTANT = 0, LIGHT_SPHERE, LIGHT_QUAD, LIGHT_ENVIRONMENT };
typedef struct light {
    int type;
    char name[HZ_NAME_MAX];  /* "" when unnamed */
    vec3 direction;          /* distant: unit, the way the light travels (world) */
    vec3 irradiance;         /* distant: on a surface facing the light */
    float angle;             /* distant: apparent diameter, degrees */
    vec3 center;             /* sphere, world */
    float radius;            /* sphere */
    vec3 radiance;           /* sphere, quad, environment (constant) */
    vec3 corner, edge_u, edge_v; /* quad, world; lit side = edge_u × edge_v */
    char *map;               /* environment: equirect EXR path, resolved (owned), or NULL */
    float scale;             /* environment map scale */
    xform xf;                /* environment: light-to-world */
    int has_xf;
    float select;            /* probability that next-event estimation picks this light */
    struct env_map *env;     /* environment: the loaded map (light_prepare), or NULL */
    int group;               /* light group with an AOV (render.lightgroups index), or -1 */
    int camera_hidden;       /* "camera_visible": false: camera rays pass through it (alpha 0,
                                black); it still lights the scene and shows in reflections */
} light;

enum { MAT_DIFFUSE = 0, MAT_DIELECTRIC, MAT_CONDUCTOR, MAT_MATTE };
typedef struct material {
    char name[HZ_NAME_MAX];
    int type;
    vec3 reflectance;       /* diffuse, conductor */
    float ior;              /* dielectric, default 1.33 */
    float roughness;        /* dielectric, conductor */
    int interior;           /* dielectric: aggregate index, or -1 */
} material;

enum { SHAPE_SPHERE = 0, SHAPE_QUAD, SHAPE_MESH };
typedef struct shape {
    int type;
    vec3 center; float radius;         /* sphere (before transform) */
    vec3 corner, edge_u, edge_v;       /* quad (before transform) */
    char *file;                        /* mesh: resolved path (owned) */
    int material;                      /* index into materials */
    motion xf;                         /* shape-to-world */
    unsigned visibility;               /* VIS_* */
} shape;


struct hz_scene {
    char *path;             /* the scene file as given */
    char *dir;              /* its folder, for relative paths */
    int frame;              /* the frame its paths' patterns were filled with; -1: none */
    render_params render;
    camera cam;
    int nlights; light *lights;
    int nmaterials; material *materials;
    int nshapes; shape *shapes;
    int naggregates; aggregate *aggregates; /* [0] is "global" */
    char (*aggregate_names)[HZ_NAME_MAX];
    octree_params *aggregate_octree;        /* per aggregate: render.octree with overrides */
    int nvolumes; volume *volumes;
    int any_links;                          /* some volume has a light list */
    int any_matte;                          /* some volume is matte */
    int any_chroma;                         /* some volume is chromatic (spectral.h) */
    int nvlights; struct vl_table *vlights; /* volume lights: emissive volumes sampled by NEE (vlight.c) */
    struct surf_scene *surfaces;            /* Embree scene of the shapes, or NULL */
    struct film *film;
    double load_seconds, build_seconds;
    double last_render_seconds;             /* of the last hz_render */
    double time_limit;                      /* render seconds before a clean stop; 0: none */
    double deadline;                        /* CLOCK_MONOTONIC seconds at which renders stop
                                               cleanly (hz_set_deadline); 0: none */
    int film_resumed;                       /* the film holds a checkpoint's samples: go on */
    double resumed_seconds;                 /* render seconds the checkpoint's samples took */
    char *given_path;                       /* resumed: the scene path as the first run was given
                                               it (its EXR's haze:scene; owned); NULL: path */
    int nwarnings;                          /* warnings kept (at most 8), for the CLI to print */
    char warnings[8][512];
    /* The API's (api.c, context.c, builder.c, scene_edit.c); all zero in a scene made by hand.
       scene_free_contents keeps them. */
    struct hz_context *ctx;                 /* the context it was made on (holds a reference) */
    struct mem_account *account;            /* that context's memory account; NULL: the default */
    atomic_int *stop_flag;                  /* that context's stop request, or NULL */
    atomic_int stop_render;                 /* this render's own stop (hz_scene_render's progress) */
    int default_threads;                    /* what render.threads 0 means: the context's; 0 = all cores */
    hz_message_fn message;                  /* scene_warn passes every warning on to it, or NULL */
    void *message_user;
    struct scene_build *build;              /* built by calls: the objects (builder.c), or NULL */
    struct scene_edit *edit;                /* what may change after load (scene_edit.c), or NULL */
};

/* Parses and validates path into s (zeroed by the caller). Errors name file and place. */
hz_status scene_load_json(hz_scene *s, const char *path, hz_error *err);

/* Where a scene comes from: a file, JSON text, or a document built by calls (builder.c). */
struct json_t;
typedef struct scene_source {
    const char *path;           /* a file to read, or NULL */
    const char *text;           /* JSON text, when path is NULL */
    const struct json_t *root;  /* a document, when path and text are NULL */
    const char *name;           /* text and root: the name messages give ("<text>" when NULL) */
    const char *dir;            /* text and root: the folder of relative paths (NULL: ".") */
    const hz_density_callbacks *const *callbacks; /* non-NULL (a built scene): per volume index,
                                   the functions of its "callback" density, or NULL */
    size_t ncallbacks;
    struct json_t **keep;       /* non-NULL: gets a new reference to the document read */
    int has_frame;              /* 1: frame fills the frame patterns of its file paths (0: a
                                   pattern is an error) */
    int frame;                  /* that frame, 0 to HZ_MAX_FRAME */
} scene_source;
/* Parses and validates a scene from src into s (zeroed by the caller), as scene_load_json. */
hz_status scene_load_source(hz_scene *s, const scene_source *src, hz_error *err);
/* Reads only the render, camera and lights of a document into s (zeroed by the caller), as a
   whole load reads them; messages name `name`; s->dir must be set (relative paths), and
   s->frame (the frame that fills file patterns, -1 none). */
hz_status scene_load_view(hz_scene *s, const struct json_t *root, const char *name, hz_error *err);

/* What a JSON value is, for messages: "an object", "a number", "null", ... */
const char *scene_json_kind(const struct json_t *v);
/* Applies CLI overrides after loading. */
hz_status scene_apply_overrides(hz_scene *s, const hz_overrides *ov, hz_error *err);
void scene_free_contents(hz_scene *s);
/* scene_aggregates.c: the aggregates built over the volumes (accel_build for each). */
/* Builds every aggregate of the scene with its accel (threads: 0 = all cores). Prepares the
   camera's motion first and narrows moving volumes' bounds to the shutter (vol_set_shutter). */
hz_status scene_build_aggregates(hz_scene *s, int threads, hz_error *err);
/* Builds aggregate i of s into *a (zeroed by the caller) from the volumes as they are, with
   the camera's motion prepared and the shutter set (scene_build_aggregates's first steps); warns
   when the octree budget bound the tree. On failure *a still needs accel_free. */
hz_status scene_build_aggregate(hz_scene *s, int i, int threads, aggregate *a, hz_error *err);
/* Records a one-line warning (the library never prints). */
void scene_warn(hz_scene *s, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

#endif
