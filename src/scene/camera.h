/* camera: primary rays of perspective and orthographic cameras, pinhole or thin lens. */
#ifndef HZ_CAMERA_H
#define HZ_CAMERA_H

#include "scene.h"

#define HZ_PI_F 3.14159265358979323846f

/* Tangents of the half angles of a perspective camera's view: horizontal and vertical, for
   an image of width × height pixels (from fov, or from focal_length, the sensor and its fit). */
void cam_tan_half(const camera *c, int width, int height, float *tx, float *ty);
/* Whether the camera has depth of field: its rays then take a lens sample. */
static inline int cam_has_lens(const camera *c) { return c->type == CAM_PERSPECTIVE && c->aperture > 0; }
/* Ray through film position (fx, fy) in pixels (0..width, 0..height, y down) at time; a
   camera with motion samples uses its transform at that time (motion_at). With depth of
   field, lens[2] (uniform in [0, 1)², the sample's two lens dimensions) picks the point of
   the aperture the ray leaves from, toward the point of the focus plane the pinhole ray
   meets; lens is ignored (may be NULL) without. */
ray3 cam_ray(const camera *c, int width, int height, float fx, float fy, float time, const float *lens);

#endif
