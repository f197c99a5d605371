/* camera: primary rays of perspective and orthographic cameras. */
#ifndef HZ_CAMERA_H
#define HZ_CAMERA_H

#include "scene.h"

#define HZ_PI_F 3.14159265358979323846f

/* Ray through film position (fx, fy) in pixels (0..width, 0..height, y down) at time; a
   camera with motion samples uses its transform at that time (motion_at). */
ray3 cam_ray(const camera *c, int width, int height, float fx, float fy, float time);

#endif
