/* bsdf: Lambertian diffuse, GGX conductor (Schlick Fresnel) and smooth or rough dielectric
   (Walter et al. 2007, visible-normal sampling, pbrt-v4's formulation) in a shading frame. */
#include "bsdf.h"
#include "sampling.h"

/* ---- the local frame ------------------------------------------------------------------- */

/* Shading frame turned to wo's side (so wo.z > 0 locally) plus what decides sides. */
typedef struct lframe {
    vec3 t, b, n;  /* n = ±ns, on wo's side of ng */
    vec3 ngo;      /* ±ng, on wo's side */
    vec3 wo;       /* local */
    int front;     /* wo on the side ng points to */
} lframe;

static int frame_at(vec3 ns, vec3 ng, vec3 wo, lframe *f) {
    f->front = v3_dot(wo, ng) > 0;
    f->n = f->front ? ns : v3_scale(ns, -1);
    f->ngo = f->front ? ng : v3_scale(ng, -1);
    /* wo below the shading hemisphere but above the surface (interpolated normals near a
       silhouette): shade with the geometric normal rather than lose the path */
    if (!(v3_dot(wo, f->n) > 0)) f->n = f->ngo;
    smp_basis(f->n, &f->t, &f->b);
    f->wo = v3(v3_dot(wo, f->t), v3_dot(wo, f->b), v3_dot(wo, f->n));
    return f->wo.z > 0;
}

static vec3 to_world(const lframe *f, vec3 w) {
    return v3_add(v3_add(v3_scale(f->t, w.x), v3_scale(f->b, w.y)), v3_scale(f->n, w.z));
}
static vec3 to_local(const lframe *f, vec3 w) {
    return v3(v3_dot(w, f->t), v3_dot(w, f->b), v3_dot(w, f->n));
}

/* The side wi leaves on agrees between the shading frame (wil.z) and ng. */
static int sides_agree(const lframe *f, vec3 wi, vec3 wil) {
    float g = v3_dot(wi, f->ngo);
    return (wil.z > 0 && g > 0) || (wil.z < 0 && g < 0);
}

/* ---- Fresnel ------------------------------------------------------------------------- */

float bsdf_fresnel_dielectric(float cos_i, float eta) {
    cos_i = fminf(1.0f, fmaxf(-1.0f, cos_i));
    if (cos_i < 0) {
        eta = 1.0f / eta;
        cos_i = -cos_i;
    }
    float sin2_i = fmaxf(0.0f, 1.0f - cos_i * cos_i);
    float sin2_t = sin2_i / (eta * eta);
    if (sin2_t >= 1.0f) return 1.0f;
    float cos_t = sqrtf(fmaxf(0.0f, 1.0f - sin2_t));
    float r_parl = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    float r_perp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    return 0.5f * (r_parl * r_parl + r_perp * r_perp);
}

static vec3 fresnel_schlick(vec3 f0, float c) {
    float k = 1.0f - fminf(1.0f, fmaxf(0.0f, c));
    float k5 = k * k * k * k * k;
    return v3(f0.x + (1 - f0.x) * k5, f0.y + (1 - f0.y) * k5, f0.z + (1 - f0.z) * k5);
}

/* ---- Trowbridge-Reitz (GGX), isotropic, local frame ----------------------------------- */

float bsdf_alpha(float roughness) { return roughness * roughness; }

static float ggx_d(float a2, vec3 wm) {
    float c2 = wm.z * wm.z;
    if (!(wm.z > 0)) return 0;
    float k = c2 * (a2 - 1.0f) + 1.0f;
    return a2 / (HZ_PI * k * k);
}

static float ggx_lambda(float a2, vec3 w) {
    float c2 = w.z * w.z;
    if (c2 <= 0) return INFINITY;
    float tan2 = fmaxf(0.0f, 1.0f - c2) / c2;
    return 0.5f * (sqrtf(1.0f + a2 * tan2) - 1.0f);
}

static float ggx_g1(float a2, vec3 w) { return 1.0f / (1.0f + ggx_lambda(a2, w)); }
static float ggx_g(float a2, vec3 wo, vec3 wi) {
    return 1.0f / (1.0f + ggx_lambda(a2, wo) + ggx_lambda(a2, wi));
}

/* Density of visible normals seen from w (w.z > 0): G1(w)/cos(w) · D(wm) · max(0, w·wm). */
static float ggx_vndf_pdf(float a2, vec3 w, vec3 wm) {
    float d = v3_dot(w, wm);
    if (!(d > 0)) return 0;
    return ggx_g1(a2, w) / w.z * ggx_d(a2, wm) * d;
}

/* Samples a visible normal from w (w.z > 0) (Heitz 2018, as pbrt-v4 writes it). */
static vec3 ggx_sample_vndf(float alpha, vec3 w, float u1, float u2) {
    vec3 wh = v3_norm(v3(alpha * w.x, alpha * w.y, w.z));
    vec3 t1 = wh.z < 0.99999f ? v3_norm(v3_cross(v3(0, 0, 1), wh)) : v3(1, 0, 0);
    vec3 t2 = v3_cross(wh, t1);
    float r = sqrtf(u1), phi = 2.0f * HZ_PI * u2;
    float px = r * cosf(phi), py = r * sinf(phi);
    float h = sqrtf(fmaxf(0.0f, 1.0f - px * px));
    float s = 0.5f * (1.0f + wh.z);
    py = (1.0f - s) * h + s * py;
    float pz = sqrtf(fmaxf(0.0f, 1.0f - px * px - py * py));
    vec3 nh = v3_add(v3_add(v3_scale(t1, px), v3_scale(t2, py)), v3_scale(wh, pz));
    return v3_norm(v3(alpha * nh.x, alpha * nh.y, fmaxf(1e-6f, nh.z)));
}

static vec3 reflect_about(vec3 w, vec3 n) { return v3_sub(v3_scale(n, 2.0f * v3_dot(w, n)), w); }

/* Refraction of w (w·n > 0) through a surface of relative index eta = n_t/n_i; 0 under
   total internal reflection. */
static int refract_about(vec3 w, vec3 n, float eta, vec3 *wt) {
    float c = v3_dot(w, n);
    float sin2_t = fmaxf(0.0f, 1.0f - c * c) / (eta * eta);
    if (sin2_t >= 1.0f) return 0;
    float ct = sqrtf(fmaxf(0.0f, 1.0f - sin2_t));
    *wt = v3_add(v3_scale(w, -1.0f / eta), v3_scale(n, c / eta - ct));
    return 1;
}

/* ---- per material, local frame (wo.z > 0) ----------------------------------------------
   Each returns 0 for no sample; out->wi is local until bsdf_sample converts it. */

static int is_smooth(const material *m) { return bsdf_alpha(m->roughness) < BSDF_ALPHA_SMOOTH; }

static int diffuse_sample(const material *m, vec3 wo, float u1, float u2, bsdf_sample_out *out) {
    (void)wo;
    float r = sqrtf(u1), phi = 2.0f * HZ_PI * u2;
    float z = sqrtf(fmaxf(0.0f, 1.0f - u1));
    if (!(z > 0)) return 0;
    out->wi = v3(r * cosf(phi), r * sinf(phi), z);
    out->pdf = z / HZ_PI;
    out->weight = m->reflectance;
    out->flags = BSDF_REFLECTION;
    return 1;
}

static int conductor_sample(const material *m, vec3 wo, float u1, float u2, bsdf_sample_out *out) {
    if (is_smooth(m)) {
        out->wi = v3(-wo.x, -wo.y, wo.z);
        out->pdf = 1;
        out->weight = fresnel_schlick(m->reflectance, wo.z);
        out->flags = BSDF_REFLECTION | BSDF_SPECULAR;
        return 1;
    }
    float alpha = bsdf_alpha(m->roughness), a2 = alpha * alpha;
    vec3 wm = ggx_sample_vndf(alpha, wo, u1, u2);
    float dwo = v3_dot(wo, wm);
    vec3 wi = reflect_about(wo, wm);
    if (!(wi.z > 0) || !(dwo > 0)) return 0;
    out->wi = wi;
    out->pdf = ggx_vndf_pdf(a2, wo, wm) / (4.0f * dwo);
    if (!(out->pdf > 0)) return 0;
    /* f·cos/pdf = F·G(wo, wi)/G1(wo) */
    out->weight = v3_scale(fresnel_schlick(m->reflectance, dwo), ggx_g(a2, wo, wi) / ggx_g1(a2, wo));
    out->flags = BSDF_REFLECTION;
    return 1;
}

static vec3 conductor_eval(const material *m, vec3 wo, vec3 wi, float *pdf) {
    *pdf = 0;
    if (is_smooth(m) || !(wi.z > 0)) return v3s(0);
    float alpha = bsdf_alpha(m->roughness), a2 = alpha * alpha;
    vec3 wm = v3_add(wo, wi);
    if (v3_is_zero(wm)) return v3s(0);
    wm = v3_norm(wm);
    float dwo = v3_dot(wo, wm);
    if (!(dwo > 0)) return v3s(0);
    *pdf = ggx_vndf_pdf(a2, wo, wm) / (4.0f * dwo);
    float k = ggx_d(a2, wm) * ggx_g(a2, wo, wi) / (4.0f * wo.z * wi.z);
    return v3_scale(fresnel_schlick(m->reflectance, dwo), k);
}

/* eta: relative index of a transmission from wo's side */
static int dielectric_sample(const material *m, float eta, vec3 wo, float u1, float u2, float u3,
                             bsdf_sample_out *out) {
    if (is_smooth(m)) {
        float F = bsdf_fresnel_dielectric(wo.z, eta);
        if (u3 < F) {
            out->wi = v3(-wo.x, -wo.y, wo.z);
            out->pdf = F;
            out->weight = v3s(1);
            out->flags = BSDF_REFLECTION | BSDF_SPECULAR;
            return 1;
        }
        vec3 wi;
        if (!refract_about(wo, v3(0, 0, 1), eta, &wi)) return 0; /* F = 1 there: unreachable */
        out->wi = wi;
        out->pdf = 1.0f - F;
        out->weight = v3s(1.0f / (eta * eta));
        out->flags = BSDF_TRANSMISSION | BSDF_SPECULAR;
        out->eta = eta;
        return 1;
    }
    float alpha = bsdf_alpha(m->roughness), a2 = alpha * alpha;
    vec3 wm = ggx_sample_vndf(alpha, wo, u1, u2);
    float dwo = v3_dot(wo, wm);
    if (!(dwo > 0)) return 0;
    float R = bsdf_fresnel_dielectric(dwo, eta), T = 1.0f - R;
    float vpdf = ggx_vndf_pdf(a2, wo, wm);
    if (u3 < R) {
        vec3 wi = reflect_about(wo, wm);
        if (!(wi.z > 0)) return 0;
        out->wi = wi;
        out->pdf = vpdf / (4.0f * dwo) * R;
        out->weight = v3s(ggx_g(a2, wo, wi) / ggx_g1(a2, wo));
        out->flags = BSDF_REFLECTION;
    } else {
        vec3 wi;
        if (!refract_about(wo, wm, eta, &wi) || !(wi.z < 0)) return 0;
        float dwi = v3_dot(wi, wm);
        float den = dwi + dwo / eta;
        out->wi = wi;
        out->pdf = vpdf * fabsf(dwi) / (den * den) * T;
        out->weight = v3s(ggx_g(a2, wo, wi) / ggx_g1(a2, wo) / (eta * eta));
        out->flags = BSDF_TRANSMISSION;
        out->eta = eta;
    }
    return out->pdf > 0;
}

/* f and pdf of the rough dielectric (Walter et al. 2007 with pbrt-v4's conventions) */
static float dielectric_eval(const material *m, float eta, vec3 wo, vec3 wi, float *pdf) {
    *pdf = 0;
    if (is_smooth(m) || wi.z == 0) return 0;
    float alpha = bsdf_alpha(m->roughness), a2 = alpha * alpha;
    int reflect = wi.z > 0;
    float etap = reflect ? 1.0f : eta;
    vec3 wm = v3_add(v3_scale(wi, etap), wo);
    if (v3_is_zero(wm)) return 0;
    wm = v3_norm(wm);
    if (wm.z < 0) wm = v3_scale(wm, -1);
    float dwo = v3_dot(wo, wm), dwi = v3_dot(wi, wm);
    /* microfacets seen from behind cannot scatter */
    if (dwi * wi.z < 0 || !(dwo > 0)) return 0;
    float F = bsdf_fresnel_dielectric(dwo, eta);
    float D = ggx_d(a2, wm), G = ggx_g(a2, wo, wi), vpdf = ggx_vndf_pdf(a2, wo, wm);
    if (reflect) {
        *pdf = vpdf / (4.0f * dwo) * F;
        return D * G * F / (4.0f * wi.z * wo.z);
    }
    float den = dwi + dwo / eta;
    *pdf = vpdf * fabsf(dwi) / (den * den) * (1.0f - F);
    return D * G * (1.0f - F) * fabsf(dwi * dwo / (wi.z * wo.z * den * den)) / (eta * eta);
}

/* ---- the interface --------------------------------------------------------------------- */

static float dielectric_eta(const material *m, const lframe *f) { return f->front ? m->ior : 1.0f / m->ior; }

int bsdf_sample(const material *m, vec3 ns, vec3 ng, vec3 wo, float u1, float u2, float u3,
                bsdf_sample_out *out) {
    if (m->type == MAT_DIELECTRIC && m->ior == 1.0f) {
        /* index matched: the interface changes nothing */
        out->wi = v3_scale(wo, -1);
        out->weight = v3s(1);
        out->pdf = 1;
        out->flags = BSDF_TRANSMISSION | BSDF_SPECULAR;
        out->crossed = 1;
        out->eta = 1;
        return 1;
    }
    lframe f;
    if (!frame_at(ns, ng, wo, &f)) return 0;
    out->eta = 1;
    int ok;
    switch (m->type) {
    case MAT_DIFFUSE: ok = diffuse_sample(m, f.wo, u1, u2, out); break;
    case MAT_CONDUCTOR: ok = conductor_sample(m, f.wo, u1, u2, out); break;
    case MAT_DIELECTRIC: ok = dielectric_sample(m, dielectric_eta(m, &f), f.wo, u1, u2, u3, out); break;
    default: return 0; /* matte: a holdout, never scatters */
    }
    if (!ok) return 0;
    vec3 wl = out->wi;
    out->wi = v3_norm(to_world(&f, wl));
    if (!sides_agree(&f, out->wi, wl)) return 0;
    out->crossed = (out->flags & BSDF_TRANSMISSION) != 0;
    return 1;
}

/* f·|cos θi| and pdf together: both need the same frame and half vector */
static vec3 eval_pdf(const material *m, vec3 ns, vec3 ng, vec3 wo, vec3 wi, float *pdf) {
    *pdf = 0;
    if (m->type != MAT_DIFFUSE && m->type != MAT_CONDUCTOR && m->type != MAT_DIELECTRIC) return v3s(0);
    if (m->type == MAT_DIELECTRIC && m->ior == 1.0f) return v3s(0);
    lframe f;
    if (!frame_at(ns, ng, wo, &f)) return v3s(0);
    vec3 wil = to_local(&f, wi);
    if (!sides_agree(&f, wi, wil)) return v3s(0);
    vec3 fv;
    switch (m->type) {
    case MAT_DIFFUSE:
        if (!(wil.z > 0)) return v3s(0);
        *pdf = wil.z / HZ_PI;
        fv = v3_scale(m->reflectance, 1.0f / HZ_PI);
        break;
    case MAT_CONDUCTOR: fv = conductor_eval(m, f.wo, wil, pdf); break;
    default: fv = v3s(dielectric_eval(m, dielectric_eta(m, &f), f.wo, wil, pdf)); break;
    }
    return v3_scale(fv, fabsf(wil.z));
}

vec3 bsdf_eval(const material *m, vec3 ns, vec3 ng, vec3 wo, vec3 wi) {
    float pdf;
    return eval_pdf(m, ns, ng, wo, wi, &pdf);
}

float bsdf_pdf(const material *m, vec3 ns, vec3 ng, vec3 wo, vec3 wi) {
    float pdf;
    eval_pdf(m, ns, ng, wo, wi, &pdf);
    return pdf;
}

int bsdf_is_delta(const material *m) {
    switch (m->type) {
    case MAT_DIFFUSE: return 0;
    case MAT_CONDUCTOR: return is_smooth(m);
    case MAT_DIELECTRIC: return m->ior == 1.0f || is_smooth(m);
    default: return 1;
    }
}
