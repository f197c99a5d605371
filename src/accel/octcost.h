/* octcost: the octree's cost model. What walking a node costs a ray that crosses it, in
   units of one leaf segment, from constants measured on this machine kind (bench/
   octree_costs.c; docs/performance.md has the run). The build decides from counts, geometry
   and these compiled-in constants only, so the tree, and the image, never depend on timing. */
#ifndef HZ_OCTCOST_H
#define HZ_OCTCOST_H

#include "volume.h"

/* The compiled-in constants, each a ray's cost in leaf segments. */
typedef struct octcost_consts {
    double seg;        /* a leaf segment: the walk's pop and the tracker's step over it (1) */
    double node;       /* descending an inner node the ray crosses: its children's line, the
                          plane crossings, the pushes */
    double collision;  /* a collision's own work, evaluations aside: the next exponential
                          depth (a logarithm), the uniforms, the point, the list's loop */
    double list;       /* a list entry whose bounds miss the point: the bounds test */
    double constant;   /* one density evaluation (transform, bounds, value), by type */
    double sphere;
    double dense;
    double nanovdb;
    double noise_base; /* noise: this plus noise_octave per octave */
    double noise_octave;
    double moving;     /* extra for a moving volume (its transform interpolated per point) */
    double velocity;   /* extra for a velocity-blurred one (the velocity lookup, the advection) */
    double merge;      /* walk: a coalesced segment may add this many segments' worth of
                          null-collision evaluations (tau_merge = merge·seg / C_eval) */
    double stop;       /* walk: a descent stops where it would save fewer evaluations than
                          this many segments' worth (tau_stop = stop·node / C_eval) */
} octcost_consts;

extern const octcost_consts octcost_k;

/* Cost of one density evaluation of v at a point inside its bounds, in segments. */
double octcost_eval(const volume *v);
/* Size in build space (frame NULL: the world; else the camera's rigid frame, which keeps
   lengths) of v's finest voxel: the shortest voxel edge through its transform, the smallest
   over its motion samples; 0 for analytic densities (constant, sphere, noise), whose ranges
   keep narrowing in smaller boxes. */
double octcost_voxel(const volume *v);
/* Mean chord of the box over isotropic uniform lines that cross it: 4·volume / area (Cauchy).
   A ray that crosses a node crosses each of its 8 children with probability 1/4 (their area
   over its), so the children's expected chords add up to the node's. */
double octcost_chord(box3 b);
/* The walk's thresholds per cost class k (0..7) of a list whose evaluation costs about
   OCTCOST_CLASS_UNIT·2^k segments: the null-collision depth a coalesced segment may add,
   and the one below which a descent stops. */
int octcost_class(double list_cost);
double octcost_tau_merge(int k);
double octcost_tau_stop(int k);
#define OCTCOST_CLASSES 8

#endif
