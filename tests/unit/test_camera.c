/* test_camera: the camera from a focal length and sensor, and depth of field by a thin lens.
   - The view from focal_length f and sensor width w is 2·atan(w / 2f) across the side the
     fit names (Blender's rule: auto spans the longer side with the width; horizontal and
     vertical the named side with width or height).
   - Every ray through one film point, whatever its lens sample, meets the pinhole ray on
     the focus plane; the film points whose rays meet a point at depth z lie on a circle of
     the thin-lens radius aperture·|1 − focus/z| (on the focus plane) about its pinhole image.
   - Rendered: a small sphere light at the focus distance is as sharp as through a pinhole;
     one twice as far spreads into the thin-lens disk: the second moment of its alpha about
     its centroid is r_coc²/2 + r_obj²/2 + 1/3 px² (the disks' moments and the tent filter's)
     within 4%.
   - A camera without depth of field renders bitwise as before (the lens dimensions are only
     drawn with an aperture). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "camera.h"
#include "film.h"
#include "scene.h"
#include "testlib.h"

static const double PI = 3.14159265358979323846;

static camera pinhole(float focal, int fit) {
    camera c;
    memset(&c, 0, sizeof c);
    c.type = CAM_PERSPECTIVE;
    c.fov = 40;
    c.focal_length = focal;
    c.sensor[0] = 36;
    c.sensor[1] = 24;
    c.sensor_fit = fit;
    c.xf.n = 1;
    c.xf.s[0].x = xf_identity();
    return c;
}

static double angle_deg(vec3 d) { return atan2(hypot(d.x, d.y), -d.z) * 180 / PI; }

static void field_of_view(void) {
    const double hfov = 2 * atan(18.0 / 50) * 180 / PI; /* 39.60 degrees */
    camera c = pinhole(50, FIT_AUTO);
    /* landscape, auto: the width spans the image's width */
    ray3 r = cam_ray(&c, 1920, 1080, 1920, 540, 0, NULL);
    CHECK(fabs(2 * angle_deg(r.d) - hfov) < 1e-3, "auto, landscape: horizontal fov %.4f, want %.4f", 2 * angle_deg(r.d),
          hfov);
    /* portrait, auto: the width spans the image's height */
    r = cam_ray(&c, 1080, 1920, 540, 0, 0, NULL);
    CHECK(fabs(2 * angle_deg(r.d) - hfov) < 1e-3, "auto, portrait: vertical fov %.4f, want %.4f", 2 * angle_deg(r.d), hfov);
    /* vertical: the height (24 mm) spans the image's height */
    c = pinhole(50, FIT_VERTICAL);
    r = cam_ray(&c, 1920, 1080, 960, 0, 0, NULL);
    double vfov = 2 * atan(12.0 / 50) * 180 / PI;
    CHECK(fabs(2 * angle_deg(r.d) - vfov) < 1e-3, "vertical: fov %.4f, want %.4f", 2 * angle_deg(r.d), vfov);
    /* horizontal on a portrait image: the width still spans the width */
    c = pinhole(35, FIT_HORIZONTAL);
    r = cam_ray(&c, 1080, 1920, 1080, 960, 0, NULL);
    double h35 = 2 * atan(18.0 / 35) * 180 / PI;
    CHECK(fabs(2 * angle_deg(r.d) - h35) < 1e-3, "horizontal, portrait: fov %.4f, want %.4f", 2 * angle_deg(r.d), h35);
    /* and as loaded from a scene */
    const char *path = tl_write_scene("camera_focal", "{\"format\":\"haze-1\",\"render\":{\"width\":64,\"height\":36},"
                                                      "\"camera\":{\"focal_length\":50,\"sensor_width\":36}}");
    hz_scene *s = NULL;
    hz_error err;
    CHECK(hz_scene_load(path, NULL, &s, &err) == HZ_OK, "load: %s", err.message);
    if (s) {
        r = cam_ray(&s->cam, 64, 36, 64, 18, 0, NULL);
        CHECK(fabs(2 * angle_deg(r.d) - hfov) < 1e-3, "loaded: fov %.4f", 2 * angle_deg(r.d));
        hz_scene_free(s);
    }
}

static void thin_lens(void) {
    camera c = pinhole(50, FIT_HORIZONTAL);
    c.aperture = 0.2f;
    c.focus = 3;
    const int w = 200, h = 100;
    /* in focus: every lens sample's ray meets the pinhole ray at z = −focus */
    double worst = 0;
    for (int k = 0; k < 64; ++k) {
        float fx = 37.5f + k, fy = 80.25f - k;
        ray3 p = cam_ray(&c, w, h, fx, fy, 0, NULL);
        vec3 want = v3_scale(p.d, c.focus / -p.d.z);
        for (int j = 0; j < 16; ++j) {
            float lens[2] = {(j % 4 + 0.3f) / 4, (j / 4 + 0.7f) / 4};
            ray3 r = cam_ray(&c, w, h, fx, fy, 0, lens);
            float t = (-c.focus - r.o.z) / r.d.z;
            vec3 hit = v3_add(r.o, v3_scale(r.d, t));
            double e = v3_len(v3_sub(hit, want));
            if (e > worst) worst = e;
            CHECK(r.o.z == 0 && hypot(r.o.x, r.o.y) <= c.aperture * 1.0001, "lens point off the aperture");
        }
    }
    CHECK(worst < 1e-5 * c.focus, "rays through one film point miss each other on the focus plane by %.3g", worst);

    /* out of focus: the point P at depth z is met, through lens point L, by the ray of the
       film point whose focus-plane point is P·focus/z + L·(1 − focus/z) */
    vec3 P = v3(0.3f, -0.2f, -6.0f);
    double z = 6, k = 1 - c.focus / z, coc = c.aperture * fabs(k); /* on the focus plane */
    float tx, ty;
    cam_tan_half(&c, w, h, &tx, &ty);
    double px = (w / 2.0) / (c.focus * tx); /* pixels per unit on the focus plane */
    double cx = (P.x * c.focus / z) * px + w / 2.0, cy = h / 2.0 - (P.y * c.focus / z) * px;
    double rmin = 1e30, rmax = 0, miss = 0;
    for (int j = 0; j < 32; ++j) {
        /* a lens sample on the border of the unit square: the concentric map puts it on the
           rim of the aperture; the ray's origin is that lens point L */
        float t = (j % 8 + 0.5f) / 8, lens[2];
        switch (j / 8) {
        case 0: lens[0] = t, lens[1] = 0; break;
        case 1: lens[0] = 0.99999994f, lens[1] = t; break;
        case 2: lens[0] = t, lens[1] = 0.99999994f; break;
        default: lens[0] = 0, lens[1] = t;
        }
        vec3 L = cam_ray(&c, w, h, 0, 0, 0, lens).o;
        vec3 q = v3_add(v3_scale(P, (float)(c.focus / z)), v3_scale(L, (float)k)); /* on the focus plane */
        double fx = q.x * px + w / 2.0, fy = h / 2.0 - q.y * px;
        ray3 r = cam_ray(&c, w, h, (float)fx, (float)fy, 0, lens);
        /* the ray from L passes P */
        double off = v3_len(v3_cross(v3_sub(P, r.o), r.d));
        if (off > miss) miss = off;
        CHECK(fabs(hypot(L.x, L.y) - c.aperture) < 1e-5, "lens sample (%g, %g) is not on the rim", lens[0], lens[1]);
        double rr = hypot(fx - cx, fy - cy);
        if (rr < rmin) rmin = rr;
        if (rr > rmax) rmax = rr;
    }
    CHECK(miss < 1e-4, "a rim ray misses the point by %.3g", miss);
    double want = coc * px;
    CHECK(fabs(rmin - want) < 1e-3 * want && fabs(rmax - want) < 1e-3 * want,
          "circle of confusion: %.4f..%.4f px, thin lens %.4f px", rmin, rmax, want);
}

/* Alpha's centroid and second moment (px²) about it. */
static double second_moment(const hz_scene *s, double *mass) {
    int w = hz_film_width(s), h = hz_film_height(s);
    double m0 = 0, mx = 0, my = 0, mxx = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double m[4], v[4];
            hz_film_pixel(s, x, y, m, v);
            double a = m[3], px = x + 0.5, py = y + 0.5;
            m0 += a;
            mx += a * px;
            my += a * py;
            mxx += a * (px * px + py * py);
        }
    *mass = m0;
    mx /= m0;
    my /= m0;
    return mxx / m0 - mx * mx - my * my;
}

static hz_scene *render_light(float z, float aperture, int spp) {
    char lens[128] = "";
    if (aperture > 0) snprintf(lens, sizeof lens, ",\"focus_distance\":2,\"aperture_radius\":%g", (double)aperture);
    char json[1024];
    snprintf(json, sizeof json,
             "{\"format\":\"haze-1\",\"render\":{\"width\":64,\"height\":64,\"spp\":%d,\"seed\":5},"
             "\"camera\":{\"focal_length\":50,\"sensor_width\":36%s},"
             "\"lights\":[{\"type\":\"sphere\",\"center\":[0,0,%g],\"radius\":0.05,\"radiance\":[1,1,1]}]}",
             spp, lens, (double)z);
    return tl_render(tl_write_scene("camera_dof", json), NULL, NULL);
}

static void rendered(void) {
    const int spp = tl_scaled(1024);
    float tx = 0.36f;                        /* focal 50 mm, sensor 36 mm, horizontal */
    double px_unit = 32.0 / (2.0 * tx);      /* pixels per unit on the focus plane at 2 */
    /* in focus: the sphere (radius 0.05 at distance 2) is a disk of 0.05 units */
    double m_pin, m_dof, mass;
    hz_scene *pin = render_light(-2, 0, spp), *dof = render_light(-2, 0.4f, spp);
    if (!pin || !dof) {
        CHECK(0, "renders");
        return;
    }
    m_pin = second_moment(pin, &mass);
    m_dof = second_moment(dof, &mass);
    double r_obj = 0.05 * px_unit, sharp = r_obj * r_obj / 2 + 1.0 / 3;
    CHECK(fabs(m_dof - sharp) < 0.08 * sharp && fabs(m_dof - m_pin) < 0.08 * sharp,
          "in focus: second moment %.3f px^2 (pinhole %.3f, analytic %.3f)", m_dof, m_pin, sharp);
    printf("in focus: second moment %.3f px^2, pinhole %.3f, analytic %.3f\n", m_dof, m_pin, sharp);
    hz_scene_free(dof);
    hz_scene_free(pin);
    /* twice the focus distance: the disk of confusion has radius 0.4·|1 − 2/4| on the focus
       plane, the sphere's image 0.05·2/4 */
    hz_scene *far = render_light(-4, 0.4f, spp);
    if (far) {
        double m = second_moment(far, &mass);
        double r_coc = 0.4 * 0.5 * px_unit, r_img = 0.05 * 0.5 * px_unit;
        double want = r_coc * r_coc / 2 + r_img * r_img / 2 + 1.0 / 3;
        CHECK(fabs(m - want) < 0.04 * want, "out of focus: second moment %.3f px^2, thin lens %.3f (r_coc %.2f px)", m,
              want, r_coc);
        printf("out of focus: second moment %.3f px^2, thin lens %.3f (circle of confusion %.2f px)\n", m, want, r_coc);
        hz_scene_free(far);
    }
}

/* Without an aperture the camera draws no lens dimensions: aperture_radius 0 is bitwise the
   scene without it. */
static void unchanged(void) {
    const char *fmt = "{\"format\":\"haze-1\",\"render\":{\"width\":16,\"height\":12,\"spp\":8,\"seed\":2},"
                      "\"camera\":{\"fov\":35%s,\"transform\":[{\"translate\":[0,0,4]}]},"
                      "\"lights\":[{\"type\":\"environment\",\"radiance\":[0.3,0.4,0.5]}],"
                      "\"volumes\":[{\"density\":{\"type\":\"sphere\",\"value\":1,\"radius\":1},\"density_scale\":2}]}";
    char a[1024], b[1024];
    snprintf(a, sizeof a, fmt, "");
    snprintf(b, sizeof b, fmt, ",\"aperture_radius\":0,\"focus_distance\":3");
    hz_scene *s1 = tl_render(tl_write_scene("camera_plain", a), NULL, NULL);
    hz_scene *s2 = tl_render(tl_write_scene("camera_nolens", b), NULL, NULL);
    int same = s1 && s2;
    for (int y = 0; same && y < 12; ++y)
        for (int x = 0; x < 16; ++x) {
            double m1[4], v1[4], m2[4], v2[4];
            hz_film_pixel(s1, x, y, m1, v1);
            hz_film_pixel(s2, x, y, m2, v2);
            same &= !memcmp(m1, m2, sizeof m1);
        }
    CHECK(same, "aperture 0 changed the image");
    hz_scene_free(s1);
    hz_scene_free(s2);
}

int main(void) {
    field_of_view();
    thin_lens();
    rendered();
    unchanged();
    return tl_finish("test_camera");
}
