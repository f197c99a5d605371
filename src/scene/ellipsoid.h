/* ellipsoid: a sphere under a non-similar affine map, as an Embree user geometry. */
#ifndef HZ_ELLIPSOID_H
#define HZ_ELLIPSOID_H

#include "sshape.h"

/* Makes sh->geom (a new RTC_GEOMETRY_TYPE_USER geometry) the ellipsoid of sh: one primitive,
   bounded by sh->bounds, intersected where |to_local(o + t·d) - c| = r among the rays whose
   mask shares a bit with sh->vis. */
void ellipsoid_attach(sshape *sh);

#endif
