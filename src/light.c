/* light: sampling and evaluation of distant, sphere and environment lights. */
#include "light.h"
#include "sampling.h"

static float disk_cos_max(const light *l) {
    return cosf(0.5f * l->angle * HZ_PI / 180.0f);
}

int light_samplable(const light *l) {
    return l->type == LIGHT_DISTANT || l->type == LIGHT_SPHERE || l->type == LIGHT_ENVIRONMENT;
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
        float cm = disk_cos_max(l);
        out->wi = smp_cone(axis, cm, u1, u2);
        out->pdf = smp_cone_pdf(cm);
        out->li = v3_scale(l->irradiance, out->pdf);
        out->delta = 1; /* phase-sampled rays do not see the disk, so no MIS */
        return 1;
    }
    case LIGHT_SPHERE: {
        vec3 to = v3_sub(l->center, p);
        float d2 = v3_dot(to, to), r2 = l->radius * l->radius;
        if (d2 <= r2 * 1.0001f) return 0;
        float d = sqrtf(d2);
        float sin2 = r2 / d2;
        float cm = sqrtf(fmaxf(0.0f, 1.0f - sin2));
        vec3 axis = v3_scale(to, 1.0f / d);
        vec3 wi = smp_cone(axis, cm, u1, u2);
        /* distance to the near surface along wi */
        float b = v3_dot(wi, to);
        float disc = b * b - (d2 - r2);
        float t = b - sqrtf(fmaxf(0.0f, disc));
        out->wi = wi;
        out->dist = fmaxf(0.0f, t);
        out->li = l->radiance;
        out->pdf = smp_cone_pdf(cm);
        out->delta = 0;
        return 1;
    }
    case LIGHT_ENVIRONMENT: {
        out->wi = smp_uniform_sphere(u1, u2);
        out->dist = INFINITY;
        out->li = l->radiance;
        out->pdf = HZ_INV_4PI;
        out->delta = 0;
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
        float cm = sqrtf(fmaxf(0.0f, 1.0f - r2 / d2));
        float c = v3_dot(wi, to) / sqrtf(d2);
        return c >= cm ? smp_cone_pdf(cm) : 0.0f;
    }
    case LIGHT_ENVIRONMENT: return HZ_INV_4PI;
    default: return 0.0f;
    }
}

vec3 light_environment(const light *l, vec3 d) {
    (void)d; /* constant environments; maps come with the lighting work */
    return l->radiance;
}

vec3 light_distant_disks(const hz_scene *s, vec3 d) {
    vec3 L = v3s(0);
    for (int i = 0; i < s->nlights; ++i) {
        const light *l = &s->lights[i];
        if (l->type != LIGHT_DISTANT || l->angle <= 0) continue;
        float cm = disk_cos_max(l);
        if (-v3_dot(d, l->direction) >= cm) L = v3_add(L, v3_scale(l->irradiance, smp_cone_pdf(cm)));
    }
    return L;
}

int light_hit_sphere(const hz_scene *s, const ray3 *r, float tmin, float tmax, float *t_hit) {
    int best = -1;
    float bt = tmax;
    for (int i = 0; i < s->nlights; ++i) {
        const light *l = &s->lights[i];
        if (l->type != LIGHT_SPHERE) continue;
        vec3 oc = v3_sub(r->o, l->center);
        float b = v3_dot(oc, r->d);
        float c = v3_dot(oc, oc) - l->radius * l->radius;
        float disc = b * b - c;
        if (disc < 0) continue;
        float sq = sqrtf(disc);
        float t = -b - sq;
        if (t <= tmin) t = -b + sq;
        if (t > tmin && t < bt) {
            bt = t;
            best = i;
        }
    }
    if (best >= 0) *t_hit = bt;
    return best;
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
            w = HZ_PI * v3_lum(l->radiance); /* irradiance of a uniform hemisphere */
        } else if (l->type == LIGHT_SPHERE) {
            float d2 = v3_dot(v3_sub(l->center, c), v3_sub(l->center, c));
            float r2 = l->radius * l->radius;
            w = HZ_PI * v3_lum(l->radiance) * (d2 > r2 ? r2 / d2 : 1.0f);
        }
        /* a floor keeps every light reachable, so the estimator stays unbiased */
        l->select = light_samplable(l) ? fmaxf(w, 1e-6f) : 0.0f;
        total += l->select;
    }
    for (int i = 0; i < s->nlights; ++i) s->lights[i].select = total > 0 ? (float)(s->lights[i].select / total) : 0.0f;
}
