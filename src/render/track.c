/* track: the one tracker (track(), after pbrt-v4's SampleT_maj) and the estimators built on
   it: delta tracking (free flight, the delta alpha), residual ratio tracking
   (transmittance), ratio tracking with the matte correction (alpha), and a plain segment walk
   for estimators that only read the majorants (VDS); their chromatic forms (per-channel ratio
   tracking, and the alpha estimators of one channel, spectral.h); and, beside it, the unbiased ray-marching
   transmittance, which pools segments for its combs rather than spending depth along them. */
#include "track.h"
#include "volume.h"

/* Each estimator below gets its own copy of the tracker, specialised on its kind (the
   switches fold away), as its own loop was before there was one tracker. */
#if defined(__GNUC__)
#define TRK_INLINE static inline __attribute__((always_inline))
#else
#define TRK_INLINE static inline
#endif

TRK_INLINE float extinction(const hz_scene *s, const seg *sg, vec3 p, int cls, int light, trk_counters *c) {
    float sum = 0;
    unsigned bit = 1u << cls;
    for (uint32_t i = 0; i < sg->nvols; ++i) {
        const volume *v = &s->volumes[sg->vols[i]];
        if ((v->visibility & bit) && vol_linked(v, light)) sum += vol_extinction(v, p, sg->time, &c->density_evals);
    }
    return sum;
}

float trk_extinction(const hz_scene *s, const seg *sg, vec3 p, int cls, int light, trk_counters *c) {
    return extinction(s, sg, p, cls, light, c);
}

/* an exponential optical depth: −ln(1 − ξ) */
static inline float exp_depth(rng *g) { return -logf(1.0f - rng_f(g)); }

static inline float chan(vec3 a, int c) { return c == 0 ? a.x : c == 1 ? a.y : a.z; }

/* Σ over the segment's volumes visible to cls (and linked to light) of σt,c at p, per channel. */
TRK_INLINE vec3 extinction3(const hz_scene *s, const seg *sg, vec3 p, int cls, int light, trk_counters *c) {
    vec3 sum = v3s(0);
    unsigned bit = 1u << cls;
    for (uint32_t i = 0; i < sg->nvols; ++i) {
        const volume *v = &s->volumes[sg->vols[i]];
        if (!(v->visibility & bit) || !vol_linked(v, light)) continue;
        float e = vol_extinction(v, p, sg->time, &c->density_evals);
        if (!(e > 0)) continue;
        vec3 sc, ext;
        vol_channels(v, p, sg->time, &sc, &ext);
        sum = v3_add(sum, v3_scale(ext, e));
    }
    return sum;
}

/* σt,ch of volume v at p, whose grey σ̄ there is e > 0 */
static inline float channel_extinction(const volume *v, vec3 p, float time, float e, int ch) {
    vec3 sc, ext;
    vol_channels(v, p, time, &sc, &ext);
    return e * chan(ext, ch);
}

/* ---------------------------------------------------------------- the estimators' state */

/* What the tracker runs: each kind's hooks are the cases of the switches in track() below,
   so every estimator compiles to its own loop with nothing called through a pointer per
   collision. */
enum {
    EST_FREE_FLIGHT,
    EST_RATIO,
    EST_ALPHA_RATIO,
    EST_SEGMENTS,
    /* chromatic media (spectral.h): σt,c = σ̄·ext_c per channel, σ̄ the free-flight extinction */
    EST_RATIO_RGB,         /* plain ratio tracking per channel against the shared majorant */
    EST_ALPHA_CHANNEL,     /* EST_ALPHA_RATIO in channel ch */
    EST_FREE_FLIGHT_CHANNEL /* EST_FREE_FLIGHT in channel ch */
};

typedef struct estimator {
    int kind;                /* EST_* */
    const hz_scene *s;
    const ray3 *r;
    int cls;                 /* ray class */
    float u0;                /* the first exponential depth's uniform, from a sampler (< 0: draw from g) */
    /* EST_FREE_FLIGHT: where the real collision was, and whose */
    float t_hit;
    int vol_hit;
    /* EST_RATIO */
    int light;               /* shadow ray toward this light (-1: none) */
    int links;               /* no minorant control variate (light links, or asked for) */
    float minor;             /* the current segment's minorant used (1/unit) */
    /* EST_RATIO and EST_ALPHA_RATIO */
    float T;                 /* transmittance estimate so far */
    float am;                /* EST_ALPHA_RATIO: the matte correction α_m so far */
    /* chromatic kinds */
    int ch;                  /* the channel followed (0..2) */
    vec3 T3;                 /* EST_RATIO_RGB: the per-channel estimate so far */
    /* EST_SEGMENTS */
    int (*on_segment)(void *user, const seg *sg); /* 1 stops the walk */
    void *user;
} estimator;

/* ---------------------------------------------------------------- the tracker */

/* Volume v's extinction at p as e's kind counts it: σ̄, or for the one-channel kinds channel
   ch's σt,ch (0 where σ̄ is not positive). The kind is a constant in each specialised copy of
   track(), so the grey kinds compile to vol_extinction alone. */
TRK_INLINE float member_extinction(const estimator *e, const volume *v, vec3 p, float time, trk_counters *c) {
    float x = vol_extinction(v, p, time, &c->density_evals);
    if (e->kind == EST_FREE_FLIGHT_CHANNEL || e->kind == EST_ALPHA_CHANNEL)
        x = x > 0 ? channel_extinction(v, p, time, x, e->ch) : 0.0f;
    return x;
}

/* The walk's counters when it ends (stopped: what track() returns): the octree descents of
   every tracking walk, and free flight's own density evaluations (VDS's segment walk counts
   neither, as before there was one tracker). */
TRK_INLINE int finish(const estimator *e, const walker *w, trk_counters *c, uint64_t evals0, int stopped) {
    if (e->kind == EST_FREE_FLIGHT || e->kind == EST_FREE_FLIGHT_CHANNEL) c->ff_evals += c->density_evals - evals0;
    if (e->kind != EST_SEGMENTS) c->descents += walk_descents(w);
    return stopped;
}

/* Walks r over (0, tmax) through aggregate a for e's ray class and spends one exponential
   optical depth across the segments at the rate each segment's estimator asks for
   (τ −= rate·length on each segment it outlives): the exponential is memoryless, so this is
   the same process as a fresh draw per segment, without a logarithm per segment crossed. At
   each tentative collision (a point of a Poisson process of that rate) the estimator says
   whether to go on or to stop. Per segment, before its collisions, the estimator chooses the
   rate (0: no collisions there); after them it may stop (roulette). Returns 1 when the
   estimator stopped the walk, 0 when the ray left. EST_SEGMENTS draws no depth at all. */
TRK_INLINE int track(const aggregate *a, float tmax, rng *g, trk_counters *c, estimator *e) {
    const hz_scene *s = e->s;
    const ray3 *r = e->r;
    const unsigned bit = 1u << e->cls;
    walker w;
    w.include_empty = 0;
    walk_begin(&w, a, r, 0.0f, tmax, e->cls);
    seg sg;
    float tau = e->kind == EST_SEGMENTS ? 0.0f : e->u0 >= 0 ? -logf(1.0f - e->u0) : exp_depth(g);
    const uint64_t evals0 = c->density_evals;
    while (walk_next(&w, &sg)) {
        ++c->segments;
        if (!(sg.maj > 0)) continue;
        /* the segment's rate of tentative collisions */
        float rate;
        switch (e->kind) {
        case EST_RATIO: {
            /* residual ratio tracking: the minorant's share in closed form, the residual
               σ − σ_min by collisions (plain ratio tracking where the minorant is 0) */
            float minor = sg.min > 0 && !e->links ? sg.min : 0.0f;
            e->minor = minor;
            if (minor > 0) e->T *= expf(-minor * (sg.t1 - sg.t0)); /* most segments have none: no expf */
            float res = sg.maj - minor;
            rate = res > 1e-6f * sg.maj ? res : 0.0f;
            break;
        }
        case EST_SEGMENTS:
            if (e->on_segment(e->user, &sg)) return finish(e, &w, c, evals0, 1);
            continue;
        default: rate = sg.maj; break;
        }
        if (rate > 0) {
            float t = sg.t0;
            for (;;) {
                float left = (sg.t1 - t) * rate;
                if (tau >= left) {
                    tau -= left; /* outlives the segment: carry the rest to the next one */
                    break;
                }
                t += tau / rate;
                tau = exp_depth(g);
                /* a tentative collision at t */
                switch (e->kind) {
                case EST_FREE_FLIGHT:
                case EST_FREE_FLIGHT_CHANNEL: {
                    vec3 p = ray_at(r, t);
                    /* One uniform decides both whether the collision is real (prob σt/σmaj)
                       and which volume owns it (prob σi/σt): walk the cumulative sum against
                       ξ·σmaj and stop at the first volume that passes it, so a real collision
                       often costs fewer evaluations. */
                    float target = rng_f(g) * sg.maj, cum = 0;
                    for (uint32_t i = 0; i < sg.nvols; ++i) {
                        const volume *v = &s->volumes[sg.vols[i]];
                        if (!(v->visibility & bit)) continue;
                        cum += member_extinction(e, v, p, r->time, c);
                        if (cum > target) {
                            ++c->real_collisions;
                            e->t_hit = t;
                            e->vol_hit = (int)sg.vols[i];
                            return finish(e, &w, c, evals0, 1);
                        }
                    }
                    ++c->null_collisions;
                    break;
                }
                case EST_RATIO: {
                    float sigma = extinction(s, &sg, ray_at(r, t), e->cls, e->light, c);
                    e->T *= 1.0f - (sigma - e->minor) / rate;
                    ++c->ratio_steps;
                    break;
                }
                case EST_ALPHA_RATIO:
                case EST_ALPHA_CHANNEL: {
                    vec3 p = ray_at(r, t);
                    float sigma = 0, sigma_m = 0;
                    for (uint32_t i = 0; i < sg.nvols; ++i) {
                        const volume *v = &s->volumes[sg.vols[i]];
                        if (!(v->visibility & bit)) continue;
                        float x = member_extinction(e, v, p, r->time, c);
                        sigma += x;
                        if (v->matte) sigma_m += x;
                    }
                    ++c->ratio_steps;
                    e->am += sigma_m / sg.maj * e->T;
                    e->T *= 1.0f - sigma / sg.maj;
                    break;
                }
                case EST_RATIO_RGB: {
                    vec3 sigma = extinction3(s, &sg, ray_at(r, t), e->cls, e->light, c);
                    e->T3 = v3_mul(e->T3, v3(1 - sigma.x / sg.maj, 1 - sigma.y / sg.maj, 1 - sigma.z / sg.maj));
                    ++c->ratio_steps;
                    break;
                }
                default: break;
                }
            }
        }
        /* Russian roulette once the estimate is small: unbiased, and it stops long walks
           through dense media that would only multiply a tiny number */
        if (e->kind == EST_RATIO && e->T < 0.05f) {
            if (!(e->T > 0) || rng_f(g) < 0.5f) {
                e->T = 0.0f;
                return finish(e, &w, c, evals0, 1);
            }
            e->T *= 2.0f;
        }
        if (e->kind == EST_RATIO_RGB) { /* the same, on the largest channel */
            float m = v3_maxc(e->T3);
            if (m < 0.05f) {
                if (!(m > 0) || rng_f(g) < 0.5f) {
                    e->T3 = v3s(0);
                    return finish(e, &w, c, evals0, 1);
                }
                e->T3 = v3_scale(e->T3, 2.0f);
            }
        }
    }
    return finish(e, &w, c, evals0, 0);
}

/* ---------------------------------------------------------------- the estimators */

/* An estimator of kind for ray r of class cls: no light, no sampler uniform, T = 1. */
static inline estimator est_init(int kind, const hz_scene *s, const ray3 *r, int cls) {
    estimator e = {0};
    e.kind = kind;
    e.s = s;
    e.r = r;
    e.cls = cls;
    e.u0 = -1.0f;
    e.light = -1;
    e.T = 1.0f;
    e.T3 = v3s(1);
    return e;
}

int trk_free_flight(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, rng *g,
                    trk_counters *c, float *t_hit, int *vol_hit) {
    return trk_free_flight_u(s, a, r, tmax, cls, -1.0f, g, c, t_hit, vol_hit);
}

int trk_free_flight_u(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, float u, rng *g,
                      trk_counters *c, float *t_hit, int *vol_hit) {
    estimator e = est_init(EST_FREE_FLIGHT, s, r, cls);
    e.u0 = u;
    if (!track(a, tmax, g, c, &e)) return 0;
    *t_hit = e.t_hit;
    *vol_hit = e.vol_hit;
    return 1;
}

float trk_transmittance(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, int light,
                        rng *g, trk_counters *c) {
    return trk_transmittance_with(s, a, r, tmax, cls, light, 1, g, c);
}

float trk_transmittance_with(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, int light,
                             int use_minorant, rng *g, trk_counters *c) {
    estimator e = est_init(EST_RATIO, s, r, cls);
    e.light = light;
    e.links = (light >= 0 && s->any_links) || !use_minorant;
    track(a, tmax, g, c, &e);
    return e.T;
}

void trk_alpha_ratio(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, rng *g, trk_counters *c,
                     float *T_out, float *matte_out) {
    estimator e = est_init(EST_ALPHA_RATIO, s, r, RAY_CAMERA);
    track(a, tmax, g, c, &e);
    *T_out = e.T;
    *matte_out = e.am;
}

vec3 trk_transmittance_rgb(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, int light,
                           rng *g, trk_counters *c) {
    estimator e = est_init(EST_RATIO_RGB, s, r, cls);
    e.light = light;
    track(a, tmax, g, c, &e);
    return e.T3;
}

void trk_alpha_ratio_channel(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int ch, rng *g,
                             trk_counters *c, float *T_out, float *matte_out) {
    estimator e = est_init(EST_ALPHA_CHANNEL, s, r, RAY_CAMERA);
    e.ch = ch;
    track(a, tmax, g, c, &e);
    *T_out = e.T;
    *matte_out = e.am;
}

int trk_free_flight_channel(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, int ch,
                            rng *g, trk_counters *c, float *t_hit, int *vol_hit) {
    estimator e = est_init(EST_FREE_FLIGHT_CHANNEL, s, r, cls);
    e.ch = ch;
    if (!track(a, tmax, g, c, &e)) return 0;
    *t_hit = e.t_hit;
    *vol_hit = e.vol_hit;
    return 1;
}

int trk_segments(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, trk_counters *c,
                 int (*on_segment)(void *user, const seg *sg), void *user) {
    estimator e = est_init(EST_SEGMENTS, s, r, cls);
    e.on_segment = on_segment;
    e.user = user;
    trk_counters none = {0};
    return track(a, tmax, NULL, c ? c : &none, &e);
}

/* ---------------------------------------------------------------- unbiased ray marching */

trk_march_params trk_march_default(void) {
    trk_march_params p = {3.0f, 0.0f, 1.0f, 0.05f};
    return p;
}

/* Segments pooled for one comb: the residual majorant rate of each and its prefix measure. */
enum { MARCH_SEGS = 64, MARCH_ORDERS = 64 };
typedef struct march_buf {
    seg sg[MARCH_SEGS];
    float minor[MARCH_SEGS]; /* control (minorant) extinction of the segment, 1/unit */
    float rate[MARCH_SEGS];  /* residual majorant maj − minor, 1/unit */
    int n;
    double R;                /* residual majorant optical depth Σ rate·length */
    double tau_min;          /* control optical depth Σ minor·length */
} march_buf;

/* Σ_j (σ(t_j) − minor)/rate at the N comb points (j + u)·R/N of the residual measure. */
static double comb(const hz_scene *s, const march_buf *b, const ray3 *r, int N, float u, int cls, int light,
                   trk_counters *c) {
    double step = b->R / N, m0 = 0, sum = 0; /* m0: residual measure before segment k */
    int k = 0;
    for (int j = 0; j < N; ++j) {
        double m = (j + (double)u) * step;
        while (k + 1 < b->n && m >= m0 + (double)b->rate[k] * (b->sg[k].t1 - b->sg[k].t0)) {
            m0 += (double)b->rate[k] * (b->sg[k].t1 - b->sg[k].t0);
            ++k;
        }
        const seg *sg = &b->sg[k];
        float t = sg->t0 + (float)((m - m0) / b->rate[k]);
        t = fminf(fmaxf(t, sg->t0), sg->t1);
        sum += (trk_extinction(s, sg, ray_at(r, t), cls, light, c) - b->minor[k]) / b->rate[k];
        ++c->ratio_steps; /* a comb point: neither real nor null (statistics) */
    }
    return sum;
}

/* Residual ratio tracking over the pooled segments (the rule's choice for a thin piece). */
static float pooled_ratio(const hz_scene *s, const march_buf *b, const ray3 *r, int cls, int light, rng *g,
                          trk_counters *c) {
    float T = expf(-(float)b->tau_min), tau = exp_depth(g);
    for (int k = 0; k < b->n; ++k) {
        const seg *sg = &b->sg[k];
        float t = sg->t0, rate = b->rate[k];
        for (;;) {
            float left = (sg->t1 - t) * rate;
            if (tau >= left) {
                tau -= left;
                break;
            }
            t += tau / rate;
            tau = exp_depth(g);
            T *= 1.0f - (trk_extinction(s, sg, ray_at(r, t), cls, light, c) - b->minor[k]) / rate;
            ++c->ratio_steps;
        }
    }
    return T;
}

/* One unbiased estimate of exp(−∫σ) over the pooled segments. */
static float march_estimate(const hz_scene *s, const march_buf *b, const ray3 *r, int cls, int light,
                            const trk_march_params *mp, rng *g, trk_counters *c) {
    if (b->n == 0) return 1.0f;
    if (!(b->R > 0)) return expf(-(float)b->tau_min);
    if (b->R < mp->ratio_below) return pooled_ratio(s, b, r, cls, light, g, c);
    double Nf = ceil(b->R * mp->points_per_depth);
    int N = Nf < 1 ? 1 : (Nf > 4096 ? 4096 : (int)Nf);
    double cpiv = b->tau_min + b->R * comb(s, b, r, N, rng_f(g), cls, light, c) / N; /* the pivot */
    /* S = Σ_k w_k, w_k = Π_(i≤k) (c − X_i)/(i·p_i): order k is reached with probability
       Π p_i, so E[S | c] = Σ (c − τ)^k/k! = e^(c − τ) and E[e^(−c)·S] = e^(−τ) whatever the
       pivot; the probabilities only trade cost against variance */
    double S = 1, w = 1, p = mp->q_first;
    for (int k = 1; k <= MARCH_ORDERS; ++k) {
        if (p < 1 && rng_f(g) >= p) break;
        double d = cpiv - (b->tau_min + b->R * comb(s, b, r, N, rng_f(g), cls, light, c) / N);
        w *= d / (k * p);
        S += w;
        if (w == 0) break; /* every later term is 0 too */
        /* terms shrink as |c − X|/k: p < 1 once k + 1 > 2|c − X|, and the series ends */
        p = fmin(1.0, (double)mp->q_min + 2.0 * fabs(d) / (k + 1));
    }
    return (float)(exp(-cpiv) * S);
}

float trk_transmittance_march(const hz_scene *s, const aggregate *a, const ray3 *r, float tmax, int cls, int light,
                              const trk_march_params *mp, rng *g, trk_counters *c) {
    trk_march_params def = trk_march_default();
    if (!mp) mp = &def;
    int links = light >= 0 && s->any_links;
    walker w;
    w.include_empty = 0;
    walk_begin(&w, a, r, 0.0f, tmax, cls);
    seg sg;
    march_buf b;
    b.n = 0;
    b.R = b.tau_min = 0;
    float T = 1.0f;
    while (walk_next(&w, &sg)) {
        ++c->segments;
        if (!(sg.maj > 0)) continue;
        float minor = sg.min > 0 && !links ? sg.min : 0.0f;
        float len = sg.t1 - sg.t0, rate = sg.maj - minor;
        if (!(rate > 1e-6f * sg.maj)) { /* homogeneous: exact */
            T *= expf(-minor * len);
            continue;
        }
        b.sg[b.n] = sg;
        b.minor[b.n] = minor;
        b.rate[b.n] = rate;
        b.R += (double)rate * len;
        b.tau_min += (double)minor * len;
        if (++b.n < MARCH_SEGS) continue;
        T *= march_estimate(s, &b, r, cls, light, mp, g, c); /* disjoint pieces multiply */
        b.n = 0;
        b.R = b.tau_min = 0;
        /* roulette as trk_transmittance_with, on |T| (the series may go negative) */
        if (fabsf(T) < 0.05f) {
            if (T == 0 || isnan(T) || rng_f(g) < 0.5f) {
                c->descents += walk_descents(&w);
                return 0.0f;
            }
            T *= 2.0f;
        }
    }
    T *= march_estimate(s, &b, r, cls, light, mp, g, c);
    c->descents += walk_descents(&w);
    return T;
}
