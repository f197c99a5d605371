/* test_march: the unbiased ray-marching transmittance estimator (trk_transmittance_march)
   against transmittance known without it: slabs of constant density (e^(−Σσ·L) in closed
   form) walked with a loose global majorant, so the comb and the power series do all the
   work; and a soft sphere and a noise cloud, against a midpoint quadrature of the optical
   depth with 20000 points. Each at the default parameters and with a coarse comb, where the
   correction terms must undo ray marching's bias (without them the coarse slabs miss by
   tens of standard errors). Means within 4 standard errors of M estimates per ray; beside
   that the estimator's variance and density evaluations against residual ratio tracking
   on the same rays (printed; the ratio is checked where it is large and stable). */
#include <math.h>
#include <string.h>
#include "accel.h"
#include "rng.h"
#include "testlib.h"
#include "track.h"
#include "volume.h"

static hz_scene *load(const char *name, const char *json) {
    hz_overrides ov;
    hz_overrides_init(&ov);
    hz_scene *s = NULL;
    hz_error err;
    if (hz_scene_load(tl_write_scene(name, json), &ov, &s, &err) != HZ_OK) {
        fprintf(stderr, "%s: %s\n", name, err.message);
        return NULL;
    }
    return s;
}

/* Optical depth along r over (0, tmax) by the midpoint rule, summing every shadow-visible
   volume's extinction directly. */
static double quadrature(const hz_scene *s, const ray3 *r, float tmax) {
    enum { Q = 20000 };
    double sum = 0;
    uint64_t evals = 0;
    for (int i = 0; i < Q; ++i) {
        vec3 p = ray_at(r, (float)((i + 0.5) * tmax / Q));
        for (int v = 0; v < s->nvolumes; ++v) sum += vol_extinction(&s->volumes[v], p, 0.0f, &evals);
    }
    return sum * tmax / Q;
}

typedef struct stats { double mean, se, var, evals; } stats;

/* march 1: the default parameters; 2: a coarse comb (one point per 4 units of residual
   depth) whose plain ray-marched e^(−c) is visibly biased (Jensen), with the first order
   taken half the time, so the series and its roulette weights carry the correction */
static const trk_march_params coarse = {0.25f, 0.0f, 0.5f, 0.05f};

static stats run(const hz_scene *s, const ray3 *r, float tmax, int march, int m, uint64_t key) {
    trk_counters c = {0};
    double sum = 0, sum2 = 0;
    for (int k = 0; k < m; ++k) {
        rng g;
        rng_seed(&g, key, 1, (uint64_t)k, (uint64_t)march);
        float T = march ? trk_transmittance_march(s, &s->aggregates[0], r, tmax, RAY_SHADOW, -1,
                                                  march == 2 ? &coarse : NULL, &g, &c)
                        : trk_transmittance(s, &s->aggregates[0], r, tmax, RAY_SHADOW, -1, &g, &c);
        sum += T;
        sum2 += (double)T * T;
    }
    stats st;
    st.mean = sum / m;
    st.var = fmax(0.0, (sum2 - sum * sum / m) / (m - 1));
    st.se = sqrt(st.var / m);
    st.evals = (double)c.density_evals / m;
    return st;
}

static void check_slabs(void) {
    /* two overlapping constant boxes, accel none: one segment with majorant 3.5 and minorant
       0 over the whole bounds, while the extinction steps 0 → 2 → 3.5 → 1.5 → 0 along x */
    const char *json =
        "{\"format\":\"haze-1\",\"render\":{\"accel\":\"none\"},\"camera\":{\"fov\":40},"
        "\"volumes\":[{\"density\":{\"type\":\"constant\",\"value\":2,\"bounds\":[[-1,-1,-1],[0.5,1,1]]}},"
        "{\"density\":{\"type\":\"constant\",\"value\":1.5,\"bounds\":[[-0.2,-1,-1],[1.4,1,1]]}}]}";
    hz_scene *s = load("march_slabs", json);
    CHECK(s != NULL, "slab scene loads");
    if (!s) return;
    const int m = tl_scaled(4000);
    const float ys[3] = {0.0f, 0.5f, -0.9f};
    for (int i = 0; i < 3; ++i) {
        ray3 r = {v3(-3, ys[i], 0.1f), v3(1, 0, 0), 0};
        /* x in [−1, −0.2): 2; [−0.2, 0.5): 3.5; [0.5, 1.4): 1.5 */
        double tau = 2 * 0.8 + 3.5 * 0.7 + 1.5 * 0.9, T = exp(-tau);
        const char *en[3] = {"rrt", "march", "coarse"};
        for (int e = 0; e < 3; ++e) {
            stats st = run(s, &r, INFINITY, e, e == 2 ? 4 * m : m, 17 + (uint64_t)i);
            printf("slab y %.1f %-6s mean %.6f (exact %.6f, se %.2g) var %.3g evals %.2f\n", ys[i], en[e], st.mean, T,
                   st.se, st.var, st.evals);
            CHECK(fabs(st.mean - T) < 4 * st.se + 1e-7, "slab y %.1f %s: %.6f vs exact %.6f (se %.2g)", ys[i], en[e],
                  st.mean, T, st.se);
        }
        /* a tmax inside the slabs (x = 0.3): 2·0.8 + 3.5·0.5 */
        double T2 = exp(-(2 * 0.8 + 3.5 * 0.5));
        stats st = run(s, &r, 3.3f, 1, m, 99 + (uint64_t)i);
        CHECK(fabs(st.mean - T2) < 4 * st.se + 1e-6, "slab to t = 3.3: %.6f vs exact %.6f (se %.2g)", st.mean, T2,
              st.se);
    }
    hz_scene_free(s);
}

static void check_heterogeneous(const char *name, const char *json, double min_gain) {
    hz_scene *s = load(name, json);
    CHECK(s != NULL, "%s loads", name);
    if (!s) return;
    const int m = tl_scaled(3000);
    rng h;
    rng_seed(&h, 3, 0, 0, 9);
    double vr = 0, vm = 0, er = 0, em = 0;
    int bad = 0;
    for (int i = 0; i < 12; ++i) {
        /* rays from outside through random points near the centre */
        vec3 d = v3_norm(v3(rng_f(&h) - 0.5f, rng_f(&h) - 0.5f, rng_f(&h) - 0.5f));
        vec3 aim = v3(0.6f * (rng_f(&h) - 0.5f), 0.6f * (rng_f(&h) - 0.5f), 0.6f * (rng_f(&h) - 0.5f));
        ray3 r = {v3_sub(aim, v3_scale(d, 3)), d, 0};
        float tmax = i % 3 == 2 ? 3.0f : 6.0f; /* some end inside */
        double T = exp(-quadrature(s, &r, tmax));
        stats sm = run(s, &r, tmax, 1, m, 1000 + (uint64_t)i), sr = run(s, &r, tmax, 0, m, 1000 + (uint64_t)i);
        if (fabs(sm.mean - T) > 4 * sm.se + 2e-5 * T) {
            ++bad;
            fprintf(stderr, "%s ray %d: march %.6f vs quadrature %.6f (se %.2g)\n", name, i, sm.mean, T, sm.se);
        }
        if (fabs(sr.mean - T) > 4 * sr.se + 2e-5 * T) {
            ++bad;
            fprintf(stderr, "%s ray %d: rrt %.6f vs quadrature %.6f (se %.2g)\n", name, i, sr.mean, T, sr.se);
        }
        stats sc = run(s, &r, tmax, 2, 4 * m, 5000 + (uint64_t)i);
        if (fabs(sc.mean - T) > 4 * sc.se + 2e-5 * T) {
            ++bad;
            fprintf(stderr, "%s ray %d: coarse march %.6f vs quadrature %.6f (se %.2g)\n", name, i, sc.mean, T, sc.se);
        }
        vr += sr.var;
        vm += sm.var;
        er += sr.evals;
        em += sm.evals;
    }
    printf("%s: variance per ray rrt %.3g march %.3g; evaluations per ray rrt %.2f march %.2f; "
           "variance x evaluations %.1fx lower\n",
           name, vr / 12, vm / 12, er / 12, em / 12, (vr * er) / (vm * em + 1e-30));
    CHECK(bad == 0, "%s: %d of 36 means off by more than 4 standard errors", name, bad);
    CHECK(vm * em * min_gain < vr * er, "%s: march variance x evaluations %.3g not %.0fx below rrt's %.3g", name,
          vm * em / 144, min_gain, vr * er / 144);
    hz_scene_free(s);
}

int main(void) {
    check_slabs();
    check_heterogeneous("march_sphere",
                        "{\"format\":\"haze-1\",\"camera\":{\"fov\":40},\"volumes\":[{\"density\":{\"type\":\"sphere\","
                        "\"value\":4,\"radius\":1,\"falloff\":0.8}}]}",
                        2.0);
    check_heterogeneous("march_noise",
                        "{\"format\":\"haze-1\",\"camera\":{\"fov\":40},\"volumes\":[{\"density\":{\"type\":\"noise\","
                        "\"bounds\":[[-1,-1,-1],[1,1,1]],\"frequency\":2,\"octaves\":3,\"seed\":5,\"coverage\":0.6,"
                        "\"sharpness\":1},\"density_scale\":3}]}",
                        1.0);
    return tl_finish("test_march");
}
