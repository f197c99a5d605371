/* volume: placement of density fields in the world and their conservative world ranges. */
#include "volume.h"

void vol_range_world(const volume *v, box3 wb, float *lo, float *hi) {
    if (!box_overlaps(v->world_bounds, wb)) { *lo = *hi = 0; return; }
    /* the local AABB of the world box contains its preimage, so both ends stay conservative */
    box3 lb = xf_box(&v->to_local, wb);
    float dlo, dhi;
    dens_range(&v->density, lb, &dlo, &dhi);
    *lo = dlo * v->density_scale;
    *hi = dhi * v->density_scale;
}

hz_status vol_prepare(volume *v, hz_error *err) {
    hz_status st = dens_prepare(&v->density, err);
    if (st != HZ_OK) return st;
    v->to_world = v->xf.n > 0 ? v->xf.s[0].x : xf_identity();
    if (!xf_inverse(v->to_world, &v->to_local)) {
        hz_errorf(err, HZ_ERR_INVALID, "volume \"%s\": transform is singular", v->name);
        return HZ_ERR_INVALID;
    }
    v->world_bounds = xf_box(&v->to_world, v->density.bounds);
    float lo, hi;
    dens_range(&v->density, v->density.bounds, &lo, &hi);
    v->max_extinction = hi * v->density_scale;
    return HZ_OK;
}
