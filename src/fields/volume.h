/* volume: a density field placed in the world with its material; extinction and emission
   queries, at a time: a volume with motion samples moves over the shutter. The estimators
   and the volume-light tables read densities and emission grids only through these. */
#ifndef HZ_VOLUME_H
#define HZ_VOLUME_H

#include "density.h"
#include "nanovdb.h"
#include "xform.h"

#define HZ_NAME_MAX 64 /* names of volumes, aggregates, lights, grids (with NUL) */

enum { EMIT_NONE = 0, EMIT_COLOR, EMIT_BLACKBODY, EMIT_GRID };
typedef struct emission {
    int type;
    vec3 color;   /* EMIT_COLOR, EMIT_GRID */
    float scale;
    char grid[HZ_NAME_MAX]; /* EMIT_BLACKBODY, EMIT_GRID: grid name */
    float temperature_scale;  /* EMIT_BLACKBODY: kelvin per grid unit (>= 0) */
    float temperature_offset; /* EMIT_BLACKBODY: kelvin added (kelvin = value · scale + offset) */
} emission;

typedef struct volume {
    char name[HZ_NAME_MAX];
    int aggregate;          /* index into scene aggregates */
    dens_field density;     /* local space */
    float density_scale;    /* extinction = density · density_scale, 1/unit; chromatic: the
                               channel maximum, scale · max_c(scattering_c·C_c + absorption_c)
                               (vol_prepare_chroma), so every majorant bounds every channel */
    vec3 albedo;            /* σs/σt per channel; chromatic: scattering/(scattering + absorption),
                               for the albedo AOV only */
    int chroma;             /* 1: scattering and absorption given (extinction differs by channel) */
    vec3 scattering, absorption; /* chromatic: per unit density and density_scale as given, 1/unit */
    float given_scale;      /* chromatic: density_scale as given */
    vec3 scat_frac, abs_frac; /* chromatic: σs,c/σ̄ (before the colour grid) and σa,c/σ̄, σ̄ the
                               extinction vol_extinction returns; grey: albedo and 1 − albedo */
    char color_grid_name[HZ_NAME_MAX]; /* chromatic: vec3 grid multiplying scattering, "" none */
    struct nvdb_grid *color_grid; /* that grid, opened from the density's file (api.c) */
    float anisotropy;       /* Henyey-Greenstein g in (-1, 1) */
    emission emit;
    vec3 emit_radiance;     /* EMIT_COLOR: color · scale (Le) */
    motion xf;              /* local-to-world */
    xform to_world, to_local; /* static case: s[0] and its inverse */
    box3 world_bounds;      /* bounds of the density's support in world space */
    float max_extinction;   /* conservative max over the whole volume */
    unsigned visibility;    /* VIS_* (segment.h) */
    int matte;
    int nlights;            /* -1 = every light */
    int *lights;            /* indices into scene lights */
    unsigned char *linked;  /* per scene light: 1 when linked; NULL = every light (api.c) */
    struct nvdb_grid *emit_grid; /* EMIT_BLACKBODY / EMIT_GRID: the emission grid (api.c) */
    struct vl_table *vlight; /* volume lights: its sampling table, or NULL (emission by the
                                collision estimator alone) (vlight.c) */
} volume;

/* Whether volume v takes part in light l's direct lighting and shadows. */
static inline int vol_linked(const volume *v, int l) { return !v->linked || l < 0 || v->linked[l]; }

/* Extinction (1/unit) of volume v at world point p and time; counts one density evaluation
   when the point is inside the volume's bounds (the bounds test itself is free). A static
   volume (xf.n == 1) uses its precomputed to_local, so it costs what it did before motion;
   a moving one interpolates its transform at time (motion_to_local). A density with
   velocity also samples its velocity grid there, within the same evaluation. */
static inline float vol_extinction(const volume *v, vec3 p, float time, uint64_t *density_evals);
/* Extinction (1/unit) of v at local point q (0 outside the density's bounds), not counted:
   for tables built at load (vlight.c), which walk the density's own space. */
static inline float vol_extinction_local(const volume *v, vec3 q);
/* Conservative [lo, hi] of v's extinction over the local box b. */
void vol_range_local(const volume *v, box3 b, float *lo, float *hi);
/* The density's local bounds: where the volume can be non-zero, in its own space. */
static inline box3 vol_local_bounds(const volume *v) { return v->density.bounds; }
/* Whether v stays where it is over the shutter: no motion samples and no velocity blur
   (vlight.c tables and equiangular sampling's stand-in pdf need a still volume). */
static inline int vol_is_static(const volume *v) { return v->xf.n <= 1 && !v->density.vel; }

/* Emitted radiance Le (its source term is σa·Le) of v at local point q: the colour, or the
   emission grid (in the density's local space) as blackbody or scaled colour; 0 without. */
vec3 vol_emission_local(const volume *v, vec3 q);
/* Le at world point p and time, read where the density is (vol_to_local). */
vec3 vol_emission(const volume *v, vec3 p, float time);
/* Conservative upper bound of lum(w ⊙ Le) over the local box b, for a weight w >= 0 per
   channel (blackbody colours have unit luminance, so lum(w ⊙ bb) <= max(w)). */
float vol_emission_bound_local(const volume *v, box3 b, vec3 w);

/* Conservative [lo, hi] of v's extinction over a world box, at any time (a moving volume:
   swept over its whole motion; a density with velocity: at any time of the shutter). */
void vol_range_world(const volume *v, box3 wb, float *lo, float *hi);
/* Conservative [lo, hi] of v's extinction at the points of box b of a moving rigid frame
   (motion_frame_at; NULL: the world) at any time in [t0, t1]. A static volume in the world
   frame gives exactly vol_range_world. */
void vol_range_frame(const volume *v, const motion *frame, box3 b, float t0, float t1, float *lo, float *hi);
/* Velocity blur: the diagonal, in the frame's units, of the box the displacement grows the
   frame box b by (b's local preimage over [t0, t1] grown by dens_vel_reach); 0 without
   velocity. Below about this size a node's range cannot narrow: the octree's split rule
   leaves such a volume's width out. */
float vol_blur_reach(const volume *v, const motion *frame, box3 b, float t0, float t1);
/* Bounds of v's support in a frame (NULL: the world) over [t0, t1], swept. */
box3 vol_bounds_frame(const volume *v, const motion *frame, float t0, float t1);
/* Fills to_world/to_local, world_bounds, max_extinction after loading; prepares the motion
   (world_bounds: swept over the samples' whole time range). */
hz_status vol_prepare(volume *v, hz_error *err);
/* A chromatic volume (scattering and absorption given): density_scale becomes the channel
   maximum of the extinction per unit density, scale · max_c(scattering_c·Cmax_c +
   absorption_c) (Cmax_c the colour grid's largest |value| of channel c, 1 without one), and
   scat_frac, abs_frac the channels' fractions of it; max_extinction follows. So
   vol_extinction, vol_range_* and every majorant built on them bound every channel. Grey
   volumes: scat_frac = albedo, abs_frac = 1 − albedo, density_scale untouched. After
   vol_prepare and after the colour grid is open. */
hz_status vol_prepare_chroma(volume *v, hz_error *err);

/* Narrows a moving volume's world_bounds to the sweep over the shutter [t0, t1], and sizes
   a velocity-blurred density's bounds for the displacement over it: from then on
   vol_extinction is 0 at times outside it, where no ray lives. Other static volumes: no-op. */
void vol_set_shutter(volume *v, float t0, float t1);

/* The local point whose stored density (and emission) is at world point p at the given
   time: p in v's local space at that time, then, for a density with velocity, traced back
   along the velocity to the density's own time (dens_advect). */
static inline vec3 vol_to_local(const volume *v, vec3 p, float time) {
    vec3 q = v->xf.n > 1 ? motion_to_local(&v->xf, time, p) : xf_point(&v->to_local, p);
    return v->density.vel ? dens_advect(&v->density, q, time) : q;
}

/* Blackbody emission: the temperature in kelvin that a temperature-grid value stands for,
   value · temperature_scale + temperature_offset (emission.temperature_scale, _offset). */
static inline float vol_kelvin(const volume *v, float value) {
    return value * v->emit.temperature_scale + v->emit.temperature_offset;
}

/* The same without the velocity: where p lies in v's local space at that time. */
static inline vec3 vol_place_local(const volume *v, vec3 p, float time) {
    return v->xf.n > 1 ? motion_to_local(&v->xf, time, p) : xf_point(&v->to_local, p);
}

static inline float vol_extinction(const volume *v, vec3 p, float time, uint64_t *density_evals) {
    if (!box_inside(v->world_bounds, p)) return 0.0f;
    vec3 q = vol_place_local(v, p, time);
    /* with velocity, the bounds are grown by the largest displacement: a point outside
       them cannot trace back into the density, so the velocity is looked up only inside */
    if (!box_inside(v->density.bounds, q)) return 0.0f;
    ++*density_evals;
    if (v->density.vel) q = dens_advect(&v->density, q, time);
    return dens_eval(&v->density, q) * v->density_scale;
}

static inline float vol_extinction_local(const volume *v, vec3 q) {
    return box_inside(v->density.bounds, q) ? dens_eval(&v->density, q) * v->density_scale : 0.0f;
}

/* Per channel, the fractions of σ̄ = vol_extinction(v, p) that scatter (scat) and that are
   extinction (ext, <= 1; the rest, 1 − ext, is null matter of that channel) at world point
   p: a grey volume gives albedo and 1, a chromatic one scattering (times its colour grid
   there, negative values read as 0) and scattering + absorption, over σ̄'s channel maximum. */
static inline void vol_channels(const volume *v, vec3 p, float time, vec3 *scat, vec3 *ext) {
    if (!v->chroma) {
        *scat = v->albedo;
        *ext = v3s(1);
        return;
    }
    vec3 sc = v->scat_frac;
    if (v->color_grid) {
        vec3 col = nvdb_grid_sample_vec3(v->color_grid, vol_to_local(v, p, time));
        sc = v3_mul(sc, v3(fmaxf(col.x, 0), fmaxf(col.y, 0), fmaxf(col.z, 0)));
    }
    *scat = sc;
    *ext = v3_add(sc, v->abs_frac);
}

#endif
