/* vds: product importance sampling of single scattering with virtual density segments
   (vds.h has the estimator; docs/rendering.md its argument). */
#include "vds.h"
#include "light.h"
#include "light_select.h"
#include "sampling.h"
#include "volume.h"

#define VDS_HALF_PI 1.57079632679489661923f

/* tan(−π/2 + jπ/16), j = 1..15: the reference light's bin edges along a ray, δ + D·tan */
#if VDS_BINS != 16
#error "the bin-edge table below is for 16 bins"
#endif
static const float BIN_TAN[VDS_BINS + 1] = {
    0.0f, /* unused: edge 0 is −∞ */
    -5.027339492e+00f, -2.414213562e+00f, -1.496605763e+00f, -1.000000000e+00f, -6.681786379e-01f,
    -4.142135624e-01f, -1.989123674e-01f, 0.0f, 1.989123674e-01f, 4.142135624e-01f, 6.681786379e-01f,
    1.000000000e+00f, 1.496605763e+00f, 2.414213562e+00f, 5.027339492e+00f,
    0.0f /* unused: edge 16 is +∞ */};

static inline float fmax_(float a, float b) { return a > b ? a : b; }
static inline float fmin_(float a, float b) { return a < b ? a : b; }

/* atan to about 1e-5 rad (a minimax polynomial on [−1, 1], reflected outside): λ only has
   to be positive and roughly right, and is used alike for sampling and weighting. */
static inline float fast_atan(float x) {
    float ax = fabsf(x), z = ax > 1.0f ? 1.0f / ax : ax, z2 = z * z;
    float p = z * (0.99997726f + z2 * (-0.33262347f + z2 * (0.19354346f + z2 * (-0.11643287f +
                   z2 * (0.05265332f + z2 * -0.01172120f)))));
    if (ax > 1.0f) p = VDS_HALF_PI - p;
    return x < 0 ? -p : p;
}

/* A point-like light (sphere, quad) as seen along one ray: it lights the point at distance t
   about as I / (D² + (t − delta)²), with D its distance from the ray's line, floored where
   that law would pass the light's own bound (π·L for a sphere of radius D, a quad by its
   area), so the shape stays finite on rays that graze it. */
typedef struct shape_light {
    float delta, D, I;
} shape_light;

typedef struct vds_ray {
    int n;                            /* point-like lights that shape λ */
    shape_light L[VDS_SHAPE_LIGHTS];
    float iconst;                     /* distant and environment lights: no fall-off */
    int ref;                          /* the light whose angle bins cut the pieces, or -1 */
} vds_ray;

/* A piece of a segment on which λ is constant, kept from the first walk for the second. */
typedef struct vds_piece {
    float a, b;     /* ray distances */
    float raw;      /* unnormalised λ */
    float depth_a;  /* minorant optical depth from the origin to a */
    float mn;       /* the segment's minorant (the depth grows by mn·(t − a)) */
    int seg;        /* index in the segment cache */
    double end;     /* ∫ of the unnormalised λ from the origin to b */
} vds_piece;

#define VDS_MAX_PIECES 192
#define VDS_MAX_SEGS 128

int vds_covers(const light *l) {
    return l->select > 0 && (l->type == LIGHT_SPHERE || l->type == LIGHT_QUAD || l->type == LIGHT_DISTANT);
}

int vds_enabled(const hz_scene *s) {
    /* chromatic media: off, as equiangular sampling is (its transmittances are one channel's) */
    if (s->render.volume_sampling != VSAMPLING_VDS || s->any_links || s->any_chroma) return 0;
    for (int i = 0; i < s->nlights; ++i)
        if (vds_covers(&s->lights[i])) return 1;
    return 0;
}

/* The lights along r: the VDS_SHAPE_LIGHTS point-like ones of largest peak I/D² on its line,
   and the distant lights' constant term. Lights left out of the shape only lose their say
   in where candidates go; each candidate still samples every covered light. */
static void ray_lights(const hz_scene *s, const ray3 *r, vds_ray *vr) {
    float peak[VDS_SHAPE_LIGHTS];
    vr->n = 0;
    vr->iconst = 0;
    vr->ref = -1;
    for (int i = 0; i < s->nlights; ++i) {
        const light *l = &s->lights[i];
        if (!vds_covers(l)) continue;
        vec3 c;
        float I, dfloor;
        switch (l->type) {
        case LIGHT_DISTANT: vr->iconst += v3_lum(l->irradiance); continue;
        case LIGHT_SPHERE:
            c = l->center;
            I = HZ_PI * v3_lum(l->radiance) * l->radius * l->radius;
            dfloor = l->radius;
            break;
        case LIGHT_QUAD: {
            float area = v3_len(v3_cross(l->edge_u, l->edge_v));
            c = v3_add(l->corner, v3_scale(v3_add(l->edge_u, l->edge_v), 0.5f));
            I = v3_lum(l->radiance) * area;
            dfloor = sqrtf(area / HZ_PI);
            break;
        }
        default: continue;
        }
        if (!(I > 0)) continue;
        vec3 oc = v3_sub(c, r->o);
        float delta = v3_dot(oc, r->d);
        float D = fmax_(fmax_(v3_len(v3_sub(oc, v3_scale(r->d, delta))), dfloor), 1e-4f);
        float pk = I / (D * D);
        int k = vr->n;
        if (k == VDS_SHAPE_LIGHTS) { /* full: replace the weakest if this one is brighter */
            k = 0;
            for (int j = 1; j < VDS_SHAPE_LIGHTS; ++j)
                if (peak[j] < peak[k]) k = j;
            if (!(pk > peak[k])) continue;
        } else {
            ++vr->n;
        }
        shape_light sl = {delta, D, I};
        vr->L[k] = sl;
        peak[k] = pk;
    }
    for (int j = 0; j < vr->n; ++j)
        if (vr->ref < 0 || peak[j] > peak[vr->ref]) vr->ref = j;
}

/* Largest albedo channel of the segment's non-matte volumes visible to the class: 0 when
   nothing there can scatter (then λ is 0 there, and so is the integrand). */
static float seg_albedo(const hz_scene *s, const seg *sg, unsigned bit) {
    float a = 0;
    for (uint32_t i = 0; i < sg->nvols; ++i) {
        const volume *v = &s->volumes[sg->vols[i]];
        if ((v->visibility & bit) && !v->matte) a = fmax_(a, v3_maxc(v->albedo));
    }
    return a;
}

static int covered(const void *ctx, int i) { return vds_covers(&((const hz_scene *)ctx)->lights[i]); }

/* What one walk does: sum the unnormalised λ·length (Z) and keep the pieces while they fit,
   find λ at one distance (probe), or draw and resample the candidates (sample; only when the
   pieces did not fit, else the second pass reads them back). */
enum { PASS_SUM = 0, PASS_PROBE = 1, PASS_SAMPLE = 2 };

typedef struct vds_state {
    double Z;            /* ∫ of the unnormalised λ over the ray */
    float norm;          /* render.vds_candidates / Z: λ = raw · norm */
    float probe_t, probe_rate;
    float select_total;  /* Σ select of the covered lights */
    /* the first walk's pieces and segments, when they fit */
    int npieces, nsegs, overflow;
    vds_piece pieces[VDS_MAX_PIECES];
    seg segs[VDS_MAX_SEGS];
    /* PASS_SAMPLE */
    double cum;          /* ∫ of the unnormalised λ up to the current piece */
    double next;         /* where the next candidate lies in that measure */
    int k, M;            /* candidates drawn, and how many to draw */
    float W;             /* Σ p̂/λ over the candidates so far */
    int have;
    float pick_phat;
    vec3 pick_g;
    vds_pick pick;
} vds_state;

/* One candidate at distance t of segment sg, where the virtual density is rate and the
   minorant's optical depth from the origin is tmin_depth (e^(−tmin_depth) bounds T(0, t)). */
static void candidate(const hz_scene *s, const ray3 *r, const seg *sg, unsigned bit, float t, float rate,
                      float tmin_depth, rng *g, trk_counters *c, vds_state *st) {
    vec3 p = ray_at(r, t);
    float u = rng_f(g), u1 = rng_f(g), u2 = rng_f(g), ur = rng_f(g);
    float sel;
    int li = lsel_light_among(s, u, st->select_total, covered, &sel); /* a covered light */
    if (li < 0 || !(rate > 0) || !(sel > 0)) return;
    const light *l = &s->lights[li];
    light_sample ls;
    if (!light_sample_at(l, p, u1, u2, &ls) || !(ls.pdf > 0)) return;
    /* ĝ: σs·phase·Li/(pdf·select), the next-event estimate at p less both transmittances */
    vec3 gs = v3s(0);
    float cosd = v3_dot(r->d, ls.wi);
    for (uint32_t i = 0; i < sg->nvols; ++i) {
        const volume *v = &s->volumes[sg->vols[i]];
        if (!(v->visibility & bit)) continue;
        float e = vol_extinction(v, p, sg->time, &c->density_evals);
        if (v->matte || !(e > 0)) continue;
        gs = v3_add(gs, v3_scale(v->albedo, e * smp_hg_pdf(v->anisotropy, cosd)));
    }
    if (v3_is_zero(gs)) return;
    vec3 gh = v3_scale(v3_mul(gs, ls.li), 1.0f / (ls.pdf * sel));
    float phat = v3_lum(gh) * fmax_(expf(-tmin_depth), 1e-30f);
    if (!(phat > 0) || !isfinite(phat)) return;
    float w = phat / rate;
    st->W += w;
    if (ur * st->W < w) { /* weighted reservoir of one: keeps candidate i with p̂_i/λ_i / W */
        st->have = 1;
        st->pick_phat = phat;
        st->pick_g = gh;
        st->pick.t = t;
        st->pick.p = p;
        st->pick.light = li;
        st->pick.wi = ls.wi;
        st->pick.dist = ls.dist;
    }
}

/* The candidates that fall in piece [pa, pb]: candidate k lies at (k + ξ_k)/M of λ's mass
   (one per stratum of λ's CDF; the same doubles, summed in the same order as PASS_SUM's,
   so every one of them falls in some piece). Returns 1 when all M are drawn. */
static int sample_piece(const hz_scene *s, const ray3 *r, const seg *sg, unsigned bit, float pa, float pb, float raw,
                        float depth_a, float mn, rng *g, trk_counters *c, vds_state *st) {
    double mass = (double)raw * (double)(pb - pa), end = st->cum + mass;
    float rate = raw * st->norm;
    while (st->k < st->M && st->next < end) {
        float t = pa + (float)((st->next - st->cum) / (double)raw);
        t = fmin_(fmax_(t, pa), pb);
        candidate(s, r, sg, bit, t, rate, depth_a + mn * (t - pa), g, c, st);
        if (++st->k < st->M) st->next = ((double)st->k + rng_f(g)) * st->Z / st->M;
    }
    st->cum = end;
    return st->k >= st->M;
}

/* One walk of a pass: the state its segment callback keeps between segments. */
typedef struct walk_ctx {
    const hz_scene *s;
    const ray3 *r;
    unsigned bit;          /* the ray class's visibility bit */
    const vds_ray *vr;
    const shape_light *ref; /* the reference light, or NULL */
    int pass;              /* PASS_* */
    rng *g;
    trk_counters *c;       /* may be NULL (PASS_PROBE) */
    vds_state *st;
    float tmin_depth;      /* ∫ σ_min from the origin to the segment's start */
} walk_ctx;

/* The pass's work on one segment of positive majorant (the tracker's segment walk,
   trk_segments); 1 stops the walk (every candidate drawn). */
static int walk_segment(void *user, const seg *sgp) {
    walk_ctx *k = user;
    const hz_scene *s = k->s;
    const ray3 *r = k->r;
    const vds_ray *vr = k->vr;
    const shape_light *ref = k->ref;
    const int pass = k->pass;
    const unsigned bit = k->bit;
    rng *g = k->g;
    trk_counters *c = k->c;
    vds_state *st = k->st;
    const seg sg = *sgp;
    float tmin_depth = k->tmin_depth;
    float th_a[VDS_SHAPE_LIGHTS]; /* each light's angle atan((t − δ)/D) at the piece's start */
    float mn = sg.min > 0 ? sg.min : 0.0f;
    float alb = seg_albedo(s, &sg, bit);
    if (alb > 0 && (pass != PASS_PROBE || (st->probe_t >= sg.t0 && st->probe_t < sg.t1))) {
        int segi = -1;
        if (pass == PASS_SUM && !st->overflow) {
            if (st->nsegs < VDS_MAX_SEGS) {
                segi = st->nsegs++;
                st->segs[segi] = sg;
            } else {
                st->overflow = 1;
            }
        }
        for (int i = 0; i < vr->n; ++i) th_a[i] = fast_atan((sg.t0 - vr->L[i].delta) / vr->L[i].D);
        int j0 = 0, j1 = 0;
        if (ref) {
            float th1 = fast_atan((sg.t1 - ref->delta) / ref->D);
            j0 = (int)floorf((th_a[vr->ref] + VDS_HALF_PI) * ((float)VDS_BINS / HZ_PI));
            j1 = (int)floorf((th1 + VDS_HALF_PI) * ((float)VDS_BINS / HZ_PI));
            j0 = j0 < 0 ? 0 : (j0 >= VDS_BINS ? VDS_BINS - 1 : j0);
            j1 = j1 < j0 ? j0 : (j1 >= VDS_BINS ? VDS_BINS - 1 : j1);
        }
        float pa = sg.t0, T_seg = expf(-tmin_depth);
        for (int j = j0; j <= j1; ++j) {
            /* the piece of bin j: consecutive pieces share their ends, and their union
               is [t0, t1] whatever the rounding */
            float pb = j == j1 ? sg.t1 : fmin_(sg.t1, fmax_(pa, ref->delta + ref->D * BIN_TAN[j + 1]));
            if (!(pb > pa)) continue;
            /* the mean over [pa, pb] of Σ I/(D² + (t − δ)²) + iconst: each light's term
               integrated exactly (Δatan/D; the reference light's angle at an inner edge
               is the edge's own), floored by its least value on the piece, so rounding
               never makes it 0 where the light reaches */
            float len = pb - pa, light_mean = vr->iconst;
            for (int i = 0; i < vr->n; ++i) {
                const shape_light *L = &vr->L[i];
                float th_b = i == vr->ref && j < j1 ? -VDS_HALF_PI + (float)(j + 1) * (HZ_PI / VDS_BINS)
                                                     : fast_atan((pb - L->delta) / L->D);
                float xa = pa - L->delta, xb = pb - L->delta;
                float xm = fmax_(fabsf(xa), fabsf(xb)), D2 = L->D * L->D;
                float least = L->I / (D2 + xm * xm), m;
                if (th_b - th_a[i] > 1e-4f) { /* else the midpoint is the better of the two */
                    m = L->I * (th_b - th_a[i]) / (L->D * len);
                } else {
                    float x = 0.5f * (xa + xb);
                    m = L->I / (D2 + x * x);
                }
                light_mean += fmax_(m, least);
                th_a[i] = th_b;
            }
            /* e^(−x) ≈ 1/(1 + x + x²/2) within the segment (λ only has to be positive and
               roughly right; p̂ uses the exact bound) */
            float depth_a = tmin_depth + mn * (pa - sg.t0), x = mn * (0.5f * (pa + pb) - sg.t0);
            float raw = sg.maj * alb * T_seg * light_mean / (1.0f + x * (1.0f + 0.5f * x));
            if (pass == PASS_SUM) {
                st->Z += (double)raw * (double)len;
                if (segi >= 0) {
                    if (st->npieces < VDS_MAX_PIECES) {
                        vds_piece pc = {pa, pb, raw, depth_a, mn, segi, st->Z};
                        st->pieces[st->npieces++] = pc;
                    } else {
                        st->overflow = 1;
                    }
                }
            } else if (pass == PASS_PROBE) {
                if (st->probe_t >= pa && st->probe_t < pb) st->probe_rate = raw * st->norm;
            } else if (sample_piece(s, r, sgp, bit, pa, pb, raw, depth_a, mn, g, c, st)) {
                return 1;
            }
            pa = pb;
        }
    }
    k->tmin_depth = tmin_depth + mn * (sg.t1 - sg.t0);
    return 0;
}

static void walk_pass(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, const vds_ray *vr,
                      int pass, rng *g, trk_counters *c, vds_state *st) {
    walk_ctx k = {s, r, 1u << cls, vr, vr->ref >= 0 ? &vr->L[vr->ref] : NULL, pass, g, c, st, 0.0f};
    trk_segments(s, a, r, tmax, cls, c, walk_segment, &k);
}

/* Shared by vds_pick_point and vds_virtual_density: the lights, the first walk and λ's
   normalisation. */
static int prepare(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, vds_ray *vr,
                   trk_counters *c, vds_state *st) {
    st->Z = 0;
    st->norm = 0;
    st->npieces = st->nsegs = st->overflow = 0;
    st->select_total = 0;
    for (int i = 0; i < s->nlights; ++i)
        if (vds_covers(&s->lights[i])) st->select_total += s->lights[i].select;
    if (!(tmax > 0) || box_is_empty(a->bounds)) return 0;
    ray_lights(s, r, vr);
    if (vr->n == 0 && !(vr->iconst > 0)) return 0;
    walk_pass(s, a, r, tmax, cls, vr, PASS_SUM, NULL, c, st);
    if (!(st->Z > 0)) return 0;
    st->norm = (float)((double)s->render.vds_candidates / st->Z);
    return isfinite(st->norm) && st->norm > 0;
}

int vds_pick_point(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, rng *g,
                   trk_counters *c, vds_pick *out) {
    vds_ray vr;
    vds_state st;
    if (!prepare(s, a, r, tmax, cls, &vr, c, &st)) return 0;
    st.M = s->render.vds_candidates;
    st.k = 0;
    st.cum = 0;
    st.next = (double)rng_f(g) * st.Z / st.M;
    st.W = 0;
    st.have = 0;
    if (st.overflow) {
        walk_pass(s, a, r, tmax, cls, &vr, PASS_SAMPLE, g, c, &st);
    } else {
        unsigned bit = 1u << cls;
        for (int i = 0; i < st.npieces; ++i) {
            const vds_piece *pc = &st.pieces[i];
            if (!(st.next < pc->end)) { /* no candidate here: skip it without touching it */
                st.cum = pc->end;
                continue;
            }
            if (sample_piece(s, r, &st.segs[pc->seg], bit, pc->a, pc->b, pc->raw, pc->depth_a, pc->mn, g, c, &st))
                break;
        }
    }
    if (!st.have) return 0;
    *out = st.pick;
    /* f̂/λ / P(pick) = f̂·W/p̂, of which the caller supplies the transmittances */
    out->weight = v3_scale(st.pick_g, st.W / st.pick_phat);
    return 1;
}

float vds_virtual_density(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, float t) {
    vds_ray vr;
    vds_state st;
    if (!prepare(s, a, r, tmax, cls, &vr, NULL, &st)) return 0.0f;
    st.probe_t = t;
    st.probe_rate = 0;
    walk_pass(s, a, r, tmax, cls, &vr, PASS_PROBE, NULL, NULL, &st);
    return st.probe_rate;
}
