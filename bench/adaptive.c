/* adaptive: adaptive sampling (render.noise_target) against uniform sampling, on one scene,
   against a reference of two independent uniform halves (whose own variance, (r1 − r2)²/4 per
   value, is taken out of every MSE).

   usage: adaptive SCENE.json [TARGET] [CAP] [REF_SPP] [WxH] [MIN_SPP] [ALPHA_RULE]
   The adaptive render (noise target TARGET, default 0.02, min_spp MIN_SPP, default 16, cap
   CAP spp, default 1024; ALPHA_RULE 0 drops alpha from the target's test, to measure what it
   costs) is followed by two uniform renders: one at equal samples (the adaptive render's
   mean spp, rounded: machine-independent), and one at equal CPU time (the spp whose cost,
   at the equal-samples render's CPU seconds per sample, matches the adaptive render's).
   CPU time (hz_stats.render_cpu_seconds: the render's threads, without the octree build,
   which is the same for every render) is the time measured, which load from other processes
   disturbs less than wall time. Printed per render: mean spp, CPU seconds,
   RMSE over R, G, B and A, relative RMSE (each value's error over max(its reference, 1% of
   the image's mean); the target holds A too), RMSE on the volume's pixels (reference A above
   0.01; the whole image when the scene has no alpha) and the efficiency 1 / (MSE · seconds);
   then the ratios, adaptive over each uniform render. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "film.h"
#include "scene.h"

typedef struct shot {
    double cpu;       /* CPU seconds of the render (its threads, not the build) */
    double mean_spp;  /* samples per pixel, averaged over the image */
    double at_min, at_cap; /* shares of the pixels with min_spp samples or fewer, and with spp */
    double *img;      /* RGBA means, w·h·4 (A is 0 in a scene without alpha) */
} shot;

static int min_spp = 16, alpha_rule = 1;

static int render(const char *path, int w, int h, int spp, uint64_t seed, double target, shot *out) {
    hz_overrides ov;
    hz_overrides_init(&ov);
    ov.width = w;
    ov.height = h;
    ov.spp = spp;
    ov.seed = (int64_t)seed;
    hz_scene *s = NULL;
    hz_error err;
    if (hz_scene_load(path, &ov, &s, &err) != HZ_OK) {
        fprintf(stderr, "adaptive: %s\n", err.message);
        return -1;
    }
    s->render.noise_target = target;
    s->render.min_spp = min_spp;
    /* the noise target's alpha test follows the film's alpha flag; the alpha pass still runs */
    int alpha = s->film->alpha;
    if (!alpha_rule) s->film->alpha = 0;
    hz_stats st;
    hz_status rs = hz_render(s, NULL, NULL, &st, &err);
    if (rs != HZ_OK) {
        fprintf(stderr, "adaptive: %s\n", err.message);
        hz_scene_free(s);
        return -1;
    }
    film *f = s->film;
    f->alpha = alpha;
    size_t n = (size_t)w * h;
    out->cpu = st.render_cpu_seconds; /* the render's threads, without the octree build */
    out->img = malloc(sizeof *out->img * n * 4);
    double total = 0;
    out->at_min = out->at_cap = 0;
    for (size_t p = 0; p < n; ++p) {
        total += f->count[p];
        out->at_min += f->count[p] <= (uint32_t)min_spp ? 1.0 / (double)n : 0;
        out->at_cap += f->count[p] >= (uint32_t)spp ? 1.0 / (double)n : 0;
        for (int c = 0; c < 4; ++c) out->img[p * 4 + c] = film_value(f, p, c);
    }
    out->mean_spp = total / (double)n;
    hz_scene_free(s);
    return 0;
}

/* MSE and relative MSE of x against the reference (r1 + r2)/2, less the reference's own
   variance, over the channels in mask (bit c: channel c of RGBA) of the pixels where pix is
   non-zero (NULL: every pixel). */
static void errors(const double *x, const double *r1, const double *r2, size_t n, unsigned mask,
                   const unsigned char *pix, double *mse, double *rel) {
    double mean = 0;
    size_t k = 0;
    for (size_t i = 0; i < n; ++i)
        if ((mask >> (i % 4) & 1) && (!pix || pix[i / 4])) mean += 0.5 * (r1[i] + r2[i]), ++k;
    if (k == 0) {
        *mse = *rel = 0;
        return;
    }
    mean /= (double)k;
    double floor = 0.01 * mean, se = 0, vr = 0, rse = 0, rvr = 0;
    for (size_t i = 0; i < n; ++i) {
        if (!(mask >> (i % 4) & 1) || (pix && !pix[i / 4])) continue;
        double r = 0.5 * (r1[i] + r2[i]), d = r1[i] - r2[i], s = fmax(fabs(r), floor);
        se += (x[i] - r) * (x[i] - r);
        vr += 0.25 * d * d;
        rse += (x[i] - r) * (x[i] - r) / (s * s);
        rvr += 0.25 * d * d / (s * s);
    }
    *mse = fmax(se - vr, 0) / (double)k;
    *rel = fmax(rse - rvr, 0) / (double)k;
}

/* One render's errors against the reference. */
typedef struct score {
    double mse, rel;          /* RGBA, whole image */
    double mse_vol;           /* RGBA, the volume's pixels */
    double mse_rgb, mse_a;    /* R, G, B alone and A alone, whole image */
} score;

static score score_of(const shot *x, const shot *r1, const shot *r2, size_t n, const unsigned char *vol) {
    score sc;
    double unused;
    errors(x->img, r1->img, r2->img, n, 15, NULL, &sc.mse, &sc.rel);
    errors(x->img, r1->img, r2->img, n, 15, vol, &sc.mse_vol, &unused);
    errors(x->img, r1->img, r2->img, n, 7, NULL, &sc.mse_rgb, &unused);
    errors(x->img, r1->img, r2->img, n, 8, NULL, &sc.mse_a, &unused);
    return sc;
}

static void row(const char *name, const shot *x, const score *sc, size_t pixels) {
    printf("  %-14s %8.1f %10.0f %8.2f %10.4g %10.4g %10.4g %12.4g\n", name, x->mean_spp, x->mean_spp * (double)pixels,
           x->cpu, sqrt(sc->mse), sqrt(sc->rel), sqrt(sc->mse_vol), 1 / (sc->mse * x->cpu));
}

static void ratios(const char *name, const shot *a, const score *sa, const shot *u, const score *su) {
    printf("  adaptive / %s: samples %.3f, CPU s %.3f, RMSE %.3f (volume %.3f, RGB %.3f, A %.3f), relative RMSE %.3f, "
           "efficiency %.2f\n",
           name, a->mean_spp / u->mean_spp, a->cpu / u->cpu, sqrt(sa->mse / su->mse), sqrt(sa->mse_vol / su->mse_vol),
           sqrt(sa->mse_rgb / su->mse_rgb), su->mse_a > 0 ? sqrt(sa->mse_a / su->mse_a) : 0, sqrt(sa->rel / su->rel),
           (su->mse * u->cpu) / (sa->mse * a->cpu));
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: adaptive SCENE.json [TARGET] [CAP] [REF_SPP] [WxH] [MIN_SPP] [ALPHA_RULE]\n");
        return 2;
    }
    const char *path = argv[1];
    double target = argc > 2 ? atof(argv[2]) : 0.02;
    int cap = argc > 3 ? atoi(argv[3]) : 1024, ref_spp = argc > 4 ? atoi(argv[4]) : 2048;
    int w = 96, h = 54;
    if (argc > 5 && sscanf(argv[5], "%dx%d", &w, &h) != 2) return 2;
    if (argc > 6) min_spp = atoi(argv[6]);
    if (argc > 7) alpha_rule = atoi(argv[7]); /* 0: the noise target ignores alpha (a measurement) */
    size_t pixels = (size_t)w * h, n = pixels * 4;
    shot r1, r2, a, us, ut;
    if (render(path, w, h, ref_spp, 1001, 0, &r1) || render(path, w, h, ref_spp, 2002, 0, &r2)) return 1;
    if (render(path, w, h, cap, 7, target, &a)) return 1;
    int sspp = (int)lround(a.mean_spp);
    if (sspp < 1) sspp = 1;
    if (render(path, w, h, sspp, 7, 0, &us)) return 1;
    int tspp = (int)lround(a.cpu / (us.cpu / sspp));
    if (tspp < 1) tspp = 1;
    if (render(path, w, h, tspp, 7, 0, &ut)) return 1;
    /* the volume's pixels: the reference sees some opacity there */
    unsigned char *vol = malloc(pixels);
    size_t nvol = 0;
    for (size_t p = 0; p < pixels; ++p) nvol += vol[p] = 0.5 * (r1.img[p * 4 + 3] + r2.img[p * 4 + 3]) > 0.01;
    int all = nvol == 0;
    if (all) memset(vol, 1, pixels), nvol = pixels;
    score sa = score_of(&a, &r1, &r2, n, vol), ss = score_of(&us, &r1, &r2, n, vol), st = score_of(&ut, &r1, &r2, n, vol);
    printf("%s %dx%d, reference 2 x %d spp (%.1f s CPU), adaptive target %g cap %d min_spp %d%s; volume %.0f%% of the "
           "pixels%s\n",
           path, w, h, ref_spp, r1.cpu + r2.cpu, target, cap, min_spp, alpha_rule ? "" : " (colour only)",
           100.0 * (double)nvol / (double)pixels, all ? " (no alpha: the whole image)" : "");
    printf("  %-14s %8s %10s %8s %10s %10s %10s %12s\n", "", "mean spp", "samples", "CPU s", "RMSE", "rel RMSE",
           "vol RMSE", "efficiency");
    row("adaptive", &a, &sa, pixels);
    row("uniform =spp", &us, &ss, pixels);
    row("uniform =time", &ut, &st, pixels);
    ratios("uniform =spp", &a, &sa, &us, &ss);
    ratios("uniform =time", &a, &sa, &ut, &st);
    printf("  adaptive: %.0f%% of the pixels stopped at min_spp, %.0f%% took the cap\n", 100 * a.at_min, 100 * a.at_cap);
    free(vol);
    free(r1.img);
    free(r2.img);
    free(a.img);
    free(us.img);
    free(ut.img);
    return 0;
}
