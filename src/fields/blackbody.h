/* blackbody: the colour of a blackbody by temperature, for temperature emission. */
#ifndef HZ_BLACKBODY_H
#define HZ_BLACKBODY_H

#include "vec.h"

/* Linear Rec.709 RGB of a blackbody at `kelvin`, normalised to unit luminance
   (0.2126 R + 0.7152 G + 0.0722 B = 1), so that emission = scale · bb_rgb(T) and
   `scale` alone sets brightness. From a table of Planck's law integrated against the CIE
   1931 2° colour matching functions (Wyman, Sloan & Shirley's analytic fit), converted
   XYZ → linear sRGB and clipped to the gamut (negative channels set to 0, then
   renormalised); 1000 K .. 40000 K, interpolated in mired; below 1000 K the 1000 K colour,
   above 40000 K the 40000 K colour; T <= 0 or NaN gives (0, 0, 0). */
vec3 bb_rgb(float kelvin);
/* The same without the table (slow; for tests). */
vec3 bb_rgb_exact(double kelvin);

#endif
