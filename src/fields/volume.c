/* volume: placement of density fields in the world (static or moving), their conservative
   ranges and bounds, in the world or in a moving frame, and their emission. */
#include <float.h>
#include <math.h>

#include "volume.h"
#include "error.h"
#include "blackbody.h"
#include "nanovdb.h"

void vol_range_local(const volume *v, box3 b, float *lo, float *hi) {
    float dlo, dhi;
    dens_range(&v->density, b, &dlo, &dhi);
    *lo = dlo * v->density_scale;
    *hi = dhi * v->density_scale;
}

vec3 vol_emission_local(const volume *v, vec3 q) {
    switch (v->emit.type) {
    case EMIT_COLOR: return v->emit_radiance;
    case EMIT_BLACKBODY: return v3_scale(bb_rgb(vol_kelvin(v, nvdb_grid_sample(v->emit_grid, q))), v->emit.scale);
    case EMIT_GRID: return v3_scale(v->emit.color, nvdb_grid_sample(v->emit_grid, q) * v->emit.scale);
    default: return v3s(0);
    }
}

vec3 vol_emission(const volume *v, vec3 p, float time) {
    if (v->emit.type == EMIT_COLOR) return v->emit_radiance;
    if (v->emit.type == EMIT_NONE) return v3s(0);
    return vol_emission_local(v, vol_to_local(v, p, time));
}

float vol_emission_bound_local(const volume *v, box3 b, vec3 w) {
    float glo, ghi;
    switch (v->emit.type) {
    case EMIT_COLOR: return v3_lum(v3_mul(w, v->emit_radiance));
    case EMIT_GRID:
        nvdb_grid_range(v->emit_grid, b, &glo, &ghi);
        return maxf(ghi, 0.0f) * v->emit.scale * v3_lum(v3_mul(w, v->emit.color));
    case EMIT_BLACKBODY:
        nvdb_grid_range(v->emit_grid, b, &glo, &ghi);
        return vol_kelvin(v, maxf(ghi, 0.0f)) > 0 ? v->emit.scale * v3_maxc(w) : 0.0f; /* hottest kelvin > 0 */
    default: return 0.0f;
    }
}

void vol_range_world(const volume *v, box3 wb, float *lo, float *hi) {
    if (!box_overlaps(v->world_bounds, wb)) { *lo = *hi = 0; return; }
    if (v->xf.n > 1) {
        float t0, t1;
        motion_range(&v->xf, &t0, &t1);
        vol_range_frame(v, NULL, wb, t0, t1, lo, hi);
        return;
    }
    /* the local AABB of the world box contains its preimage, so both ends stay conservative */
    box3 lb = xf_box(&v->to_local, wb);
    float dlo, dhi;
    dens_range(&v->density, lb, &dlo, &dhi);
    *lo = dlo * v->density_scale;
    *hi = dhi * v->density_scale;
}

void vol_range_frame(const volume *v, const motion *frame, box3 b, float t0, float t1, float *lo, float *hi) {
    if (!frame && v->xf.n <= 1) {
        vol_range_world(v, b, lo, hi);
        return;
    }
    box3 lb;
    float dlo, dhi;
    if (motion_sweep_inverse(&v->xf, frame, b, t0, t1, &lb)) {
        dens_range(&v->density, lb, &dlo, &dhi);
    } else {
        /* no bound on where b lies in local space: anywhere */
        dens_range(&v->density, v->density.bounds, &dlo, &dhi);
        dlo = 0;
    }
    *lo = dlo * v->density_scale;
    *hi = dhi * v->density_scale;
}

float vol_blur_reach(const volume *v, const motion *frame, box3 b, float t0, float t1) {
    if (!v->density.vel) return 0;
    box3 lb;
    if (!frame && v->xf.n <= 1) {
        lb = xf_box(&v->to_local, b);
    } else if (!motion_sweep_inverse(&v->xf, frame, b, t0, t1, &lb)) {
        lb = v->density.bounds;
    }
    vec3 d = dens_vel_reach(&v->density, lb);
    /* local to the frame's lengths: |L·d| <= sum of |d_a|·|column a of L|, the largest over
       the samples (a rigid frame keeps lengths; between samples the stretch interpolates) */
    float len = 0;
    xform id = xf_identity();
    for (int k = 0; k < (v->xf.n > 0 ? v->xf.n : 1); ++k) {
        const float *m = v->xf.n > 0 ? v->xf.s[k].x.m : id.m;
        float l = 0;
        for (int a = 0; a < 3; ++a)
            l += v3_idx(d, a) * sqrtf(m[a] * m[a] + m[4 + a] * m[4 + a] + m[8 + a] * m[8 + a]);
        len = l > len ? l : len;
    }
    return 2 * len;
}

box3 vol_bounds_frame(const volume *v, const motion *frame, float t0, float t1) {
    if (!frame && v->xf.n <= 1) return v->world_bounds;
    return motion_sweep(&v->xf, frame, v->density.bounds, t0, t1);
}

hz_status vol_prepare(volume *v, hz_error *err) {
    hz_status st = dens_prepare(&v->density, err);
    if (st != HZ_OK) return st;
    motion_prepare(&v->xf);
    v->to_world = v->xf.n > 0 ? v->xf.s[0].x : xf_identity();
    if (!xf_inverse(v->to_world, &v->to_local)) {
        hz_errorf(err, HZ_ERR_INVALID, "volume \"%s\": transform is singular", v->name);
        return HZ_ERR_INVALID;
    }
    for (int i = 1; i < v->xf.n; ++i)
        if ((v->xf.s[i].d.u[5] < 0) != (v->xf.s[i - 1].d.u[5] < 0)) {
            hz_errorf(err, HZ_ERR_INVALID,
                      "volume \"%s\": motion samples %d and %d differ in handedness (one mirrors), so the "
                      "interpolated transform turns singular between them",
                      v->name, i - 1, i);
            return HZ_ERR_INVALID;
        }
    if (v->xf.n > 1) {
        float t0, t1;
        motion_range(&v->xf, &t0, &t1);
        v->world_bounds = motion_sweep(&v->xf, NULL, v->density.bounds, t0, t1);
    } else {
        v->world_bounds = xf_box(&v->to_world, v->density.bounds);
    }
    float lo, hi;
    dens_range(&v->density, v->density.bounds, &lo, &hi);
    v->max_extinction = hi * v->density_scale;
    return HZ_OK;
}

hz_status vol_prepare_chroma(volume *v, hz_error *err) {
    if (!v->chroma) {
        v->scat_frac = v->albedo;
        v->abs_frac = v3_sub(v3s(1), v->albedo);
        return HZ_OK;
    }
    vec3 cmax = v->color_grid ? nvdb_grid_vec_absmax(v->color_grid) : v3s(1);
    vec3 k = v3_add(v3_mul(v->scattering, cmax), v->absorption);
    /* a few ulps up, so that the fractions' rounding cannot carry a channel past σ̄ */
    float kmax = v3_maxc(k) * (1 + 8 * FLT_EPSILON);
    v->given_scale = v->density_scale;
    if (!(kmax > 0) || !isfinite(kmax)) {
        v->scat_frac = v->abs_frac = v3s(0);
        v->density_scale = 0; /* nothing scatters or absorbs: vacuum */
    } else {
        v->scat_frac = v3_scale(v->scattering, 1 / kmax);
        v->abs_frac = v3_scale(v->absorption, 1 / kmax);
        v->density_scale = v->given_scale * kmax;
        if (!isfinite(v->density_scale)) {
            hz_errorf(err, HZ_ERR_INVALID, "density_scale %g times the largest channel of scattering + absorption, %g, "
                      "overflows a float", v->given_scale, kmax);
            return HZ_ERR_INVALID;
        }
    }
    float lo, hi;
    dens_range(&v->density, v->density.bounds, &lo, &hi);
    v->max_extinction = hi * v->density_scale;
    return HZ_OK;
}

void vol_set_shutter(volume *v, float t0, float t1) {
    if (v->density.vel) {
        dens_set_window(&v->density, t0, t1);
        if (v->xf.n <= 1) v->world_bounds = xf_box(&v->to_world, v->density.bounds);
    }
    if (v->xf.n > 1) v->world_bounds = motion_sweep(&v->xf, NULL, v->density.bounds, t0, t1);
}
