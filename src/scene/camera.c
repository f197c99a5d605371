/* camera: primary rays of perspective and orthographic cameras, static or moving; a
   perspective camera's view from fov or from a focal length and sensor (Blender's rule for
   the fit), and depth of field by a thin lens. */
#include "camera.h"

void cam_tan_half(const camera *c, int width, int height, float *tx, float *ty) {
    float aspect = (float)width / (float)height;
    if (!(c->focal_length > 0)) {
        *ty = tanf(0.5f * c->fov * HZ_PI_F / 180.0f);
        *tx = *ty * aspect;
        return;
    }
    int fit = c->sensor_fit;
    if (fit == FIT_AUTO) fit = width >= height ? FIT_HORIZONTAL : FIT_VERTICAL;
    if (fit == FIT_HORIZONTAL) {
        *tx = 0.5f * c->sensor[0] / c->focal_length;
        *ty = *tx / aspect;
    } else {
        /* auto on a tall image spans the height with the sensor's width, as Blender does */
        float side = c->sensor_fit == FIT_AUTO ? c->sensor[0] : c->sensor[1];
        *ty = 0.5f * side / c->focal_length;
        *tx = *ty * aspect;
    }
}

/* Uniform point of the unit disk from [0, 1)², by the concentric map (Shirley and Chiu):
   its strata stay compact, for a low-discrepancy sampler's lens dimensions. */
static void concentric_disk(float u1, float u2, float *x, float *y) {
    float a = 2.0f * u1 - 1.0f, b = 2.0f * u2 - 1.0f;
    if (a == 0 && b == 0) {
        *x = *y = 0;
        return;
    }
    float r, phi;
    if (fabsf(a) > fabsf(b)) {
        r = a;
        phi = 0.25f * HZ_PI_F * (b / a);
    } else {
        r = b;
        phi = 0.5f * HZ_PI_F - 0.25f * HZ_PI_F * (a / b);
    }
    *x = r * cosf(phi);
    *y = r * sinf(phi);
}

ray3 cam_ray(const camera *c, int width, int height, float fx, float fy, float time, const float *lens) {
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
        return r;
    }
    vec3 d;
    if (!(c->focal_length > 0)) { /* as before focal lengths: bitwise the same rays */
        float th = tanf(0.5f * c->fov * HZ_PI_F / 180.0f);
        d = v3(sx * th * aspect, sy * th, -1.0f);
    } else {
        float tx, ty;
        cam_tan_half(c, width, height, &tx, &ty);
        d = v3(sx * tx, sy * ty, -1.0f);
    }
    if (!(c->aperture > 0) || !lens) {
        r.o = xf_point(x, v3s(0));
        r.d = v3_norm(xf_vector(x, d));
        return r;
    }
    /* thin lens: every ray through this film point meets the pinhole ray on the focus plane
       z = −focus (camera space), so what lies there is sharp and a point at depth z spreads
       over a disk of radius aperture·|1 − focus/z| on that plane */
    float lx, ly;
    concentric_disk(lens[0], lens[1], &lx, &ly);
    vec3 o = v3(lx * c->aperture, ly * c->aperture, 0.0f), p = v3_scale(d, c->focus);
    r.o = xf_point(x, o);
    r.d = v3_norm(xf_vector(x, v3_sub(p, o)));
    return r;
}
