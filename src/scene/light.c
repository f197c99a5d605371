/* light: sampling and evaluation of distant, sphere, quad and environment lights. */
#include "light.h"
#include <stdio.h>
#include "envmap.h"
#include "sampling.h"

/* A distant light's disk of half-angle h: 1 − cos h = 2·sin²(h/2), and sin² h, in forms that
   keep their precision for the smallest disks (smp_cone_om). */
static float disk_om(const light *l) {
    float s = sinf(0.25f * l->angle * HZ_PI / 180.0f);
    return 2.0f * s * s;
}
static float disk_sin2(const light *l) {
    float s = sinf(0.5f * l->angle * HZ_PI / 180.0f);
    return s * s;
}

/* Whether unit w lies within the cone of sin² half-angle sin2 (< 1) around unit axis: by the
   cross product, as a dot product of nearly parallel vectors is all rounding. */
static int in_cone(vec3 w, vec3 axis, float sin2) {
    vec3 x = v3_cross(w, axis);
    return v3_dot(w, axis) > 0 && v3_dot(x, x) <= sin2;
}

/* The loaded map of an environment light (light_prepare fills it), or NULL. */
static const env_map *map_of(const light *l) { return l->env; }

hz_status light_prepare(hz_scene *s, hz_error *err) {
    for (int i = 0; i < s->nlights; ++i) {
        light *l = &s->lights[i];
        if (l->type != LIGHT_ENVIRONMENT || !l->map) continue;
        env_free(l->env); /* a second light_prepare reloads */
        l->env = NULL;
        hz_status st = env_load(&l->env, l->map, l->scale, l->has_xf ? &l->xf : NULL, err);
        if (st != HZ_OK) {
            l->env = NULL;
            char msg[sizeof err->message];
            snprintf(msg, sizeof msg, "%s", err->message);
            hz_errorf(err, st, "%s: lights[%d].map: %s", s->path ? s->path : "scene", i, msg);
            return st;
        }
    }
    return HZ_OK;
}

void light_free_all(hz_scene *s) {
    for (int i = 0; s->lights && i < s->nlights; ++i)
        if (s->lights[i].env) {
            env_free(s->lights[i].env);
            s->lights[i].env = NULL;
        }
}

const env_map *light_env_map(const light *l) {
    return l->type == LIGHT_ENVIRONMENT ? map_of(l) : NULL;
}

/* ---------------------------------------------------------------------------------------
   Quads
   The lit side faces n = edge_u × edge_v. A rectangle (edges at right angles) seen under
   a solid angle in [SR_MIN, SR_MAX] is sampled uniformly in solid angle (Ureña, Fajardo
   and King 2013, "An area-preserving parametrization for spherical rectangles"), in
   double precision; otherwise (a parallelogram, a far quad, a point almost in its plane,
   where that parametrization loses precision) uniformly by area.
   --------------------------------------------------------------------------------------- */

#define SR_MIN 1e-4 /* sr: below, area sampling is as good and the angles lose precision */
#define SR_MAX 6.2  /* sr: near 2π the point lies almost in the plane */
static const double PI_D = 3.14159265358979323846;

/* Ray (o, d) against the quad, from either side: the hit distance in (tmin, tmax) or 0. */
static int quad_intersect(const light *l, vec3 o, vec3 d, float tmin, float tmax, float *t_hit) {
    vec3 n = v3_cross(l->edge_u, l->edge_v);
    float dn = v3_dot(d, n);
    if (dn == 0) return 0;
    float t = v3_dot(v3_sub(l->corner, o), n) / dn;
    if (!(t > tmin && t < tmax)) return 0;
    vec3 q = v3_sub(v3_madd(o, d, t), l->corner);
    float nn = v3_dot(n, n);
    float a = v3_dot(v3_cross(q, l->edge_v), n) / nn;
    float b = v3_dot(v3_cross(l->edge_u, q), n) / nn;
    if (!(a >= 0 && a <= 1 && b >= 0 && b <= 1)) return 0;
    *t_hit = t;
    return 1;
}

/* The spherical rectangle of a quad as seen from p, in the frame (ex, ey, ez = lit normal)
   centred on p. */
typedef struct sph_rect {
    double ex[3], ey[3], ez[3];
    double x0, x1, y0, y1, z0; /* the rectangle's extent in that frame; z0 < 0 */
    double b0, b1, k, S;       /* Ureña's constants; S = solid angle (sr) */
} sph_rect;

enum { QUAD_UNLIT = 0, QUAD_SPHERICAL, QUAD_AREA };

static double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static void cross3(const double *a, const double *b, double *out) {
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}
static void unit_cross3(const double *a, const double *b, double *out) {
    cross3(a, b, out);
    double len = sqrt(dot3(out, out));
    for (int i = 0; i < 3; ++i) out[i] /= len;
}
static double angle_between(const double *a, const double *b) { /* of −a and b */
    return acos(fmin(1.0, fmax(-1.0, -dot3(a, b))));
}

/* How p sees the quad: not at all (behind or in its plane), through the spherical
   rectangle (filled in *r), or by area sampling. */
static int quad_mode(const light *l, vec3 p, sph_rect *r) {
    double eu[3] = {l->edge_u.x, l->edge_u.y, l->edge_u.z}, ev[3] = {l->edge_v.x, l->edge_v.y, l->edge_v.z};
    double d[3] = {(double)l->corner.x - p.x, (double)l->corner.y - p.y, (double)l->corner.z - p.z};
    double n[3];
    cross3(eu, ev, n);
    if (!(dot3(d, n) < 0)) return QUAD_UNLIT; /* p lies on the lit side when (p − corner)·n > 0 */
    double lu = sqrt(dot3(eu, eu)), lv = sqrt(dot3(ev, ev));
    if (fabs(dot3(eu, ev)) > 1e-5 * lu * lv) return QUAD_AREA;
    for (int i = 0; i < 3; ++i) {
        r->ex[i] = eu[i] / lu;
        r->ey[i] = ev[i] / lv;
    }
    cross3(r->ex, r->ey, r->ez);
    r->x0 = dot3(d, r->ex);
    r->y0 = dot3(d, r->ey);
    r->z0 = dot3(d, r->ez);
    r->x1 = r->x0 + lu;
    r->y1 = r->y0 + lv;
    double v00[3] = {r->x0, r->y0, r->z0}, v01[3] = {r->x0, r->y1, r->z0};
    double v10[3] = {r->x1, r->y0, r->z0}, v11[3] = {r->x1, r->y1, r->z0};
    double n0[3], n1[3], n2[3], n3[3];
    unit_cross3(v00, v10, n0);
    unit_cross3(v10, v11, n1);
    unit_cross3(v11, v01, n2);
    unit_cross3(v01, v00, n3);
    double g0 = angle_between(n0, n1), g1 = angle_between(n1, n2);
    double g2 = angle_between(n2, n3), g3 = angle_between(n3, n0);
    r->b0 = n0[2];
    r->b1 = n2[2];
    r->k = 2.0 * PI_D - g2 - g3;
    r->S = g0 + g1 - r->k;
    return r->S >= SR_MIN && r->S <= SR_MAX ? QUAD_SPHERICAL : QUAD_AREA;
}

/* A point on the spherical rectangle, uniform in solid angle (pdf 1/S), relative to p. */
static vec3 sph_rect_sample(const sph_rect *r, float u1, float u2) {
    double au = u1 * r->S + r->k;
    double fu = (cos(au) * r->b0 - r->b1) / sin(au);
    double cu = copysign(1.0, fu) / sqrt(fu * fu + r->b0 * r->b0);
    cu = fmin(fmax(cu, -1.0 + 1e-12), 1.0 - 1e-12);
    double xu = -(cu * r->z0) / sqrt(1.0 - cu * cu);
    xu = fmin(fmax(xu, r->x0), r->x1);
    double dd = sqrt(xu * xu + r->z0 * r->z0);
    double h0 = r->y0 / sqrt(dd * dd + r->y0 * r->y0), h1 = r->y1 / sqrt(dd * dd + r->y1 * r->y1);
    double hv = h0 + u2 * (h1 - h0), hv2 = hv * hv;
    double yv = hv2 < 1.0 - 1e-12 ? hv * dd / sqrt(1.0 - hv2) : r->y1;
    yv = fmin(fmax(yv, r->y0), r->y1);
    double q[3];
    for (int i = 0; i < 3; ++i) q[i] = xu * r->ex[i] + yv * r->ey[i] + r->z0 * r->ez[i];
    return v3((float)q[0], (float)q[1], (float)q[2]);
}

/* Solid-angle pdf of area sampling for a point at distance dist along unit wi. */
static float area_pdf(const light *l, vec3 wi, float dist) {
    vec3 n = v3_cross(l->edge_u, l->edge_v);
    float area = v3_len(n);
    float cos_l = -v3_dot(wi, n) / area;
    return cos_l > 0 ? dist * dist / (area * cos_l) : 0.0f;
}

static int quad_sample(const light *l, vec3 p, float u1, float u2, light_sample *out) {
    sph_rect r;
    int mode = quad_mode(l, p, &r);
    if (mode == QUAD_UNLIT) return 0;
    vec3 to;
    if (mode == QUAD_SPHERICAL) {
        to = sph_rect_sample(&r, u1, u2);
    } else {
        vec3 q = v3_add(l->corner, v3_add(v3_scale(l->edge_u, u1), v3_scale(l->edge_v, u2)));
        to = v3_sub(q, p);
    }
    float dist = v3_len(to);
    if (!(dist > 0)) return 0;
    out->wi = v3_scale(to, 1.0f / dist);
    out->dist = dist;
    out->pdf = mode == QUAD_SPHERICAL ? (float)(1.0 / r.S) : area_pdf(l, out->wi, dist);
    out->li = l->radiance;
    out->delta = 0;
    return out->pdf > 0 && isfinite(out->pdf);
}

static float quad_pdf(const light *l, vec3 p, vec3 wi) {
    sph_rect r;
    int mode = quad_mode(l, p, &r);
    float t;
    if (mode == QUAD_UNLIT || !quad_intersect(l, p, wi, 0.0f, INFINITY, &t)) return 0.0f;
    if (mode == QUAD_SPHERICAL) return (float)(1.0 / r.S);
    float pdf = area_pdf(l, wi, t);
    return isfinite(pdf) ? pdf : 0.0f;
}

/* ---------------------------------------------------------------------------------------
   Sampling and evaluation
   --------------------------------------------------------------------------------------- */

int light_samplable(const light *l) {
    return l->type == LIGHT_DISTANT || l->type == LIGHT_SPHERE || l->type == LIGHT_QUAD ||
           l->type == LIGHT_ENVIRONMENT;
}

int light_sample_at(const light *l, vec3 p, float u1, float u2, light_sample *out) {
    switch (l->type) {
    case LIGHT_DISTANT: {
        vec3 axis = v3_scale(l->direction, -1.0f);
        out->dist = INFINITY;
        if (l->angle <= 0) {
            out->wi = axis;
            out->li = l->irradiance;
            out->pdf = 1;
            out->delta = 1;
            return 1;
        }
        /* a disk of uniform radiance E/Ω: sampling it uniformly makes li/pdf = E exactly */
        float om = disk_om(l);
        out->wi = smp_cone_om(axis, om, u1, u2);
        out->pdf = smp_cone_pdf_om(om);
        out->li = v3_scale(l->irradiance, out->pdf);
        out->delta = 1; /* rays after phase or non-delta BSDF sampling do not count the disk
                           (light_escaped), so no MIS */
        return 1;
    }
    case LIGHT_SPHERE: {
        vec3 to = v3_sub(l->center, p);
        float d2 = v3_dot(to, to), r2 = l->radius * l->radius;
        if (d2 <= r2 * 1.0001f) return 0;
        float d = sqrtf(d2);
        float sin2 = r2 / d2, om = sin2 / (1.0f + sqrtf(1.0f - sin2)); /* 1 − cos θmax */
        vec3 axis = v3_scale(to, 1.0f / d);
        vec3 wi = smp_cone_om(axis, om, u1, u2);
        /* distance to the near surface along wi: r² less the squared distance of the centre
           from the line, which b² − (d² − r²) would lose to cancellation far away */
        float b = v3_dot(wi, to);
        vec3 x = v3_cross(wi, to);
        float disc = r2 - v3_dot(x, x);
        float t = b - sqrtf(fmaxf(0.0f, disc));
        out->wi = wi;
        out->dist = fmaxf(0.0f, t);
        out->li = l->radiance;
        out->pdf = smp_cone_pdf_om(om);
        out->delta = 0;
        return 1;
    }
    case LIGHT_QUAD: return quad_sample(l, p, u1, u2, out);
    case LIGHT_ENVIRONMENT: {
        out->dist = INFINITY;
        out->delta = 0;
        if (l->map) {
            const env_map *m = map_of(l);
            if (!m) return 0;
            out->li = env_sample(m, u1, u2, &out->wi, &out->pdf);
            return out->pdf > 0;
        }
        out->wi = smp_uniform_sphere(u1, u2);
        out->li = l->radiance;
        out->pdf = HZ_INV_4PI;
        return 1;
    }
    default: return 0;
    }
}

float light_pdf(const light *l, vec3 p, vec3 wi) {
    switch (l->type) {
    case LIGHT_SPHERE: {
        vec3 to = v3_sub(l->center, p);
        float d2 = v3_dot(to, to), r2 = l->radius * l->radius;
        if (d2 <= r2 * 1.0001f) return 0;
        float sin2 = r2 / d2, om = sin2 / (1.0f + sqrtf(1.0f - sin2));
        return in_cone(wi, v3_scale(to, 1.0f / sqrtf(d2)), sin2) ? smp_cone_pdf_om(om) : 0.0f;
    }
    case LIGHT_QUAD: return quad_pdf(l, p, wi);
    case LIGHT_ENVIRONMENT: {
        if (!l->map) return HZ_INV_4PI;
        const env_map *m = map_of(l);
        return m ? env_pdf(m, wi) : 0.0f;
    }
    default: return 0.0f;
    }
}

vec3 light_environment(const light *l, vec3 d) {
    if (!l->map) return l->radiance;
    const env_map *m = map_of(l);
    return m ? env_eval(m, d) : v3s(0);
}

vec3 light_emitted(const light *l, const ray3 *r, float t) {
    (void)t; /* every emitter here is uniform over its surface */
    switch (l->type) {
    case LIGHT_SPHERE: return l->radiance;
    case LIGHT_QUAD: return v3_dot(r->d, v3_cross(l->edge_u, l->edge_v)) < 0 ? l->radiance : v3s(0);
    case LIGHT_ENVIRONMENT: return light_environment(l, r->d);
    default: return v3s(0);
    }
}

vec3 light_escaped(const light *l, vec3 d) {
    if (l->type == LIGHT_ENVIRONMENT) return light_environment(l, d);
    if (l->type != LIGHT_DISTANT || l->angle <= 0) return v3s(0);
    return in_cone(d, v3_scale(l->direction, -1.0f), disk_sin2(l)) ? v3_scale(l->irradiance, smp_cone_pdf_om(disk_om(l)))
                                                                  : v3s(0);
}

int light_hit(const hz_scene *s, const ray3 *r, float tmin, float tmax, float *t_hit) {
    return light_hit_ray(s, r, tmin, tmax, 0, t_hit);
}

int light_hit_ray(const hz_scene *s, const ray3 *r, float tmin, float tmax, int camera, float *t_hit) {
    int best = -1;
    float bt = tmax;
    for (int i = 0; i < s->nlights; ++i) {
        const light *l = &s->lights[i];
        float t;
        if (camera && l->camera_hidden) continue;
        if (l->type == LIGHT_SPHERE) {
            vec3 oc = v3_sub(r->o, l->center);
            float b = v3_dot(oc, r->d);
            float c = v3_dot(oc, oc) - l->radius * l->radius;
            float disc = b * b - c;
            if (disc < 0) continue;
            float sq = sqrtf(disc);
            t = -b - sq;
            if (t <= tmin) t = -b + sq;
        } else if (l->type == LIGHT_QUAD) {
            if (!quad_intersect(l, r->o, r->d, tmin, bt, &t)) continue;
        } else {
            continue;
        }
        if (t > tmin && t < bt) {
            bt = t;
            best = i;
        }
    }
    if (best >= 0) *t_hit = bt;
    return best;
}

int light_hit_sphere(const hz_scene *s, const ray3 *r, float tmin, float tmax, float *t_hit) {
    return light_hit(s, r, tmin, tmax, t_hit);
}

void light_prepare_selection(hz_scene *s, box3 around) {
    vec3 c = box_is_empty(around) ? v3s(0) : box_center(around);
    double total = 0;
    for (int i = 0; i < s->nlights; ++i) {
        light *l = &s->lights[i];
        float w = 0;
        if (l->type == LIGHT_DISTANT) {
            w = v3_lum(l->irradiance);
        } else if (l->type == LIGHT_ENVIRONMENT) {
            const env_map *m = map_of(l);
            /* irradiance of a uniform hemisphere: π × the (solid-angle) average luminance */
            w = l->map ? (m ? (float)(m->power * 0.25) : 0.0f) : HZ_PI * v3_lum(l->radiance);
        } else if (l->type == LIGHT_SPHERE) {
            float d2 = v3_dot(v3_sub(l->center, c), v3_sub(l->center, c));
            float r2 = l->radius * l->radius;
            w = HZ_PI * v3_lum(l->radiance) * (d2 > r2 ? r2 / d2 : 1.0f);
        } else if (l->type == LIGHT_QUAD) {
            /* luminance × the solid angle A·cos/d² seen from c, at most a hemisphere; the
               cosine is floored because the volumes around c see the quad at other angles */
            vec3 n = v3_cross(l->edge_u, l->edge_v);
            float area = v3_len(n);
            vec3 to = v3_sub(c, v3_add(l->corner, v3_scale(v3_add(l->edge_u, l->edge_v), 0.5f)));
            float d2 = v3_dot(to, to);
            float cos_l = d2 > 0 ? v3_dot(to, n) / (area * sqrtf(d2)) : 1.0f;
            float omega = d2 > 0 ? area * fmaxf(cos_l, 0.1f) / d2 : 2.0f * HZ_PI;
            w = v3_lum(l->radiance) * fminf(omega, 2.0f * HZ_PI);
        }
        /* a floor keeps every light reachable, so the estimator stays unbiased */
        l->select = light_samplable(l) ? fmaxf(w, 1e-6f) : 0.0f;
        total += l->select;
    }
    for (int i = 0; i < s->nlights; ++i) s->lights[i].select = total > 0 ? (float)(s->lights[i].select / total) : 0.0f;
}
