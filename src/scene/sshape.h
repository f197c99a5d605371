/* sshape: what the Embree scene of the surfaces keeps of each shape after the build, and the
   scene itself (surface.c builds and queries them; ellipsoid.c intersects its user shapes). */
#ifndef HZ_SSHAPE_H
#define HZ_SSHAPE_H

#include <embree3/rtcore.h>
#include "vec.h"
#include "xform.h"

enum { KIND_SPHERE = 0, KIND_ELLIPSOID, KIND_QUAD, KIND_MESH };

/* What shading needs of one shape after the build, in world space unless noted. */
typedef struct sshape {
    int kind;
    int material;
    unsigned vis;
    vec3 c;                   /* sphere: world centre; ellipsoid: local centre */
    float r;                  /* sphere: world radius; ellipsoid: local radius */
    xform to_world, to_local; /* ellipsoid */
    vec3 q0, qu, qv, qn;      /* quad: corner, edges, unit outward normal */
    const float *v;           /* mesh: vertices, 3 floats each (Embree's buffer) */
    const unsigned *idx;      /* mesh: 3 vertex indices per triangle (Embree's buffer) */
    float *vn;                /* mesh: unit vertex normals, 3 floats each, or NULL; a zero
                                 vector marks a vertex without one */
    float flip;               /* mesh: -1 when the shape transform mirrors, else 1 */
    float err;                /* sphere, ellipsoid, quad: the hit's error bound */
    box3 bounds;              /* world (moving: swept over the shutter) */
    RTCGeometry geom;
    int moving;               /* the fields above are in shape space, the geometry lives in
                                 `child`, and instances carry it through the shutter */
    RTCScene child;           /* moving: the scene of geom alone */
} sshape;

struct surf_scene {
    RTCDevice dev;    /* NULL when there are no shapes */
    RTCScene scn;
    int n;
    sshape *sh;
    box3 bounds;
    float sh0, sh1;   /* shutter: a ray's time maps to Embree's [0, 1] over it */
    int nids;         /* geometry IDs in scn: shape i is ID i, extra instances follow */
    int *owner;       /* per ID: its shape */
    RTCGeometry *top; /* per ID: the geometry attached under it (an instance when moving) */
    char emsg[256];   /* last Embree error message (build time only) */
};

/* Error bounds are this many float epsilons of the magnitudes involved: a few for the hit
   point itself, the rest for Embree re-intersecting the shape in float from a nearby origin
   (its sphere and triangle tests cancel terms of the size of the coordinates). */
#define ERR_EPS (16.0f * FLT_EPSILON)

#endif
