/* camera: primary rays of perspective and orthographic cameras, static or moving. */
#include "camera.h"

ray3 cam_ray(const camera *c, int width, int height, float fx, float fy, float time) {
    float aspect = (float)width / (float)height;
    float sx = 2.0f * fx / (float)width - 1.0f;  /* -1 left .. 1 right */
    float sy = 1.0f - 2.0f * fy / (float)height; /* -1 bottom .. 1 top */
    /* a moving camera: its transform at the ray's time (T, R and U interpolated apart) */
    xform moved;
    const xform *x = &c->xf.s[0].x;
    if (c->xf.n > 1) {
        moved = motion_at(&c->xf, time);
        x = &moved;
    }
    ray3 r;
    r.time = time;
    if (c->type == CAM_ORTHOGRAPHIC) {
        float h = 0.5f * c->height;
        r.o = xf_point(x, v3(sx * h * aspect, sy * h, 0.0f));
        r.d = v3_norm(xf_vector(x, v3(0, 0, -1)));
    } else {
        float th = tanf(0.5f * c->fov * HZ_PI_F / 180.0f);
        r.o = xf_point(x, v3s(0));
        r.d = v3_norm(xf_vector(x, v3(sx * th * aspect, sy * th, -1.0f)));
    }
    return r;
}
