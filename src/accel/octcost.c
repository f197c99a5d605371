/* octcost: the octree's cost model: the compiled-in constants (measured by
   bench/octree_costs.c, see docs/performance.md) and the per-volume and per-box terms the
   build prices nodes with. */
#include <math.h>
#include "nanovdb.h"
#include "octcost.h"

/* Measured on the project's 2-core machine (docs/performance.md, "The cost model's
   constants"): ratios of seconds per event to seconds per leaf segment, rounded. Only their
   ratios matter, and only to how good the tree is, never to the image's correctness. */
const octcost_consts octcost_k = {
    .seg = 1.0,
    .node = 1.0,
    .collision = 0.6,
    .list = 0.02,
    .constant = 0.27,
    .sphere = 0.15,
    .dense = 0.5,
    .nanovdb = 2.5,
    .noise_base = 0.35,
    .noise_octave = 1.0,
    .moving = 0.75,
    .velocity = 2.5,
    .merge = 0.0,
    .stop = 1.0,
};

double octcost_eval(const volume *v) {
    const dens_field *f = &v->density;
    double c;
    switch (f->type) {
    case DENS_CONSTANT: c = octcost_k.constant; break;
    case DENS_SPHERE: c = octcost_k.sphere; break;
    case DENS_DENSE: c = octcost_k.dense; break;
    case DENS_NANOVDB:
    case DENS_OPENVDB: c = octcost_k.nanovdb; break; /* an OpenVDB grid is held as a NanoVDB one */
    case DENS_NOISE: c = octcost_k.noise_base + octcost_k.noise_octave * (f->octaves > 0 ? f->octaves : 1); break;
    default: c = octcost_k.constant; break;
    }
    if (v->xf.n > 1) c += octcost_k.moving;
    /* a velocity that moves nothing over the shutter prices (and builds) as none: the
       scene without it must give the same tree, and image */
    if (f->vel && f->vel_dt > 0 && (f->vel_max.x > 0 || f->vel_max.y > 0 || f->vel_max.z > 0))
        c += octcost_k.velocity;
    return c;
}

/* Shortest of the three images of a local edge of length h per axis (h[a] along axis a)
   under the linear part of x. */
static double shortest_edge(const xform *x, const double h[3]) {
    double best = INFINITY;
    for (int a = 0; a < 3; ++a) {
        double cx = x->m[a], cy = x->m[4 + a], cz = x->m[8 + a];
        double l = h[a] * sqrt(cx * cx + cy * cy + cz * cz);
        best = l < best ? l : best;
    }
    return best;
}

double octcost_voxel(const volume *v) {
    const dens_field *f = &v->density;
    double h[3];
    xform grid = xf_identity(); /* grid index units to the density's local space */
    if (dens_is_grid(f) && f->vdb) {
        grid = nvdb_grid_index_to_world(f->vdb);
        h[0] = h[1] = h[2] = 1;
    } else if (f->type == DENS_DENSE && f->res[0] > 0 && f->res[1] > 0 && f->res[2] > 0) {
        vec3 s = box_size(f->bounds);
        h[0] = s.x / f->res[0];
        h[1] = s.y / f->res[1];
        h[2] = s.z / f->res[2];
    } else {
        return 0;
    }
    double best = INFINITY;
    int n = v->xf.n > 0 ? v->xf.n : 1;
    for (int k = 0; k < n; ++k) {
        xform l = v->xf.n > 0 ? xf_mul(v->xf.s[k].x, grid) : grid;
        double e = shortest_edge(&l, h);
        best = e < best ? e : best;
    }
    /* between motion samples a scale interpolates between theirs; a rigid camera frame
       keeps lengths, so this is the size in either build space */
    return isfinite(best) && best > 0 ? best : 0;
}

double octcost_chord(box3 b) {
    vec3 s = box_size(b);
    double x = s.x, y = s.y, z = s.z;
    double area = 2 * (x * y + y * z + z * x);
    return area > 0 ? 4 * x * y * z / area : 0;
}

/* list costs are classed by powers of two from the cheapest single evaluation */
#define OCTCOST_CLASS_UNIT 0.5

int octcost_class(double list_cost) {
    int k = 0;
    double c = OCTCOST_CLASS_UNIT * 1.4142135623730951; /* rounded to the nearer power */
    while (k < OCTCOST_CLASSES - 1 && list_cost > c) {
        c *= 2;
        ++k;
    }
    return k;
}

double octcost_tau_merge(int k) { return octcost_k.merge * octcost_k.seg / (OCTCOST_CLASS_UNIT * ldexp(1.0, k)); }
double octcost_tau_stop(int k) { return octcost_k.stop * octcost_k.node / (OCTCOST_CLASS_UNIT * ldexp(1.0, k)); }
