/* aggstack: the stack of interior aggregates a ray is inside, and the one walk of a ray
   through index-matched interfaces (ior-1 dielectrics, which it crosses unbent), used by
   shadow rays, volume-light emission rays, the alpha pass and the path itself. */
#ifndef HZ_AGGSTACK_H
#define HZ_AGGSTACK_H

#include "scene.h"
#include "surface.h"

/* Interior aggregates on a ray: bottom is global; at least 8 deep, as the format promises.
   A path that would nest deeper ends there (counted nowhere else: it is documented). */
#define HZ_STACK_MAX 16
typedef struct agg_stack {
    int n;
    int agg[HZ_STACK_MAX];   /* aggregate index, or -1 for a dielectric naming none */
    int shape[HZ_STACK_MAX]; /* the surface that pushed it (-1 for global) */
} agg_stack;

/* A dielectric that an interior aggregate is bound to replaces the aggregate walked while the
   ray is inside it; leaving through the same surface restores the one below. An entry with
   aggregate -1 is the inside of a dielectric that names none: nothing is walked there. */
static inline void astk_init(agg_stack *st) {
    st->n = 1;
    st->agg[0] = 0; /* global */
    st->shape[0] = -1;
}

static inline const aggregate *astk_top(const hz_scene *s, const agg_stack *st) {
    int a = st->agg[st->n - 1];
    return a >= 0 ? &s->aggregates[a] : NULL;
}

/* Crossing shape `shape` with material m, entering when `front`. Returns 0 when the stack
   is full (the documented limit: the path ends there). */
static inline int astk_cross(agg_stack *st, const material *m, int shape, int front) {
    if (front) {
        if (st->n >= HZ_STACK_MAX) return 0;
        st->agg[st->n] = m->interior;
        st->shape[st->n] = shape;
        ++st->n;
        return 1;
    }
    /* leaving: drop this surface's entry (the top one unless surfaces overlap) */
    for (int i = st->n - 1; i >= 1; --i)
        if (st->shape[i] == shape) {
            for (int k = i; k + 1 < st->n; ++k) {
                st->agg[k] = st->agg[k + 1];
                st->shape[k] = st->shape[k + 1];
            }
            --st->n;
            break;
        }
    return 1;
}

/* An ior-1 dielectric is an index-matched interface: rays cross it unbent (bsdf.h). */
static inline int astk_index_matched(const material *m) { return m->type == MAT_DIELECTRIC && m->ior == 1.0f; }

/* What astk_pass did at a surface. */
enum { ASTK_OPAQUE = -1, ASTK_FULL = 0, ASTK_CROSSED = 1 };

/* Ray r meets surface h: when it is an index-matched interface, the stack crosses it and r
   starts again just past it (ASTK_CROSSED; *moved, if given, is how far the origin moved);
   ASTK_OPAQUE for any other surface, ASTK_FULL when the stack is full. */
static inline int astk_pass(const hz_scene *s, agg_stack *st, ray3 *r, const surf_hit *h, float *moved) {
    const material *m = &s->materials[h->material];
    if (!astk_index_matched(m)) return ASTK_OPAQUE;
    if (!astk_cross(st, m, h->shape, h->front)) return ASTK_FULL;
    vec3 no = surf_spawn(h, r->d);
    if (moved) *moved = v3_len(v3_sub(no, r->o));
    r->o = no;
    return ASTK_CROSSED;
}

/* A straight ray through index-matched interfaces: legs, each from the ray's origin to the
   next surface (or `left`), inside the aggregate on top of the stack. Usage:
       astk_walk w; astk_begin(&w, st, r, dist);
       while (astk_leg(s, &w, vis, &h, &hs, &agg)) { walk agg over (0, hs ? h.t : w.left);
           if (!hs) done; if (astk_pass(s, &w.st, &w.r, &h, ...) != ASTK_CROSSED) stopped; } */
typedef struct astk_walk {
    agg_stack st; /* the stack, crossed as the ray goes */
    ray3 r;       /* the current leg's ray (world; its origin moves past each interface) */
    float left;   /* distance left to walk (world units; INFINITY: unbounded) */
    int legs;     /* legs walked (at most 4·HZ_STACK_MAX: a ray cannot cross more) */
} astk_walk;

static inline void astk_begin(astk_walk *w, const agg_stack *st, ray3 r, float left) {
    w->st = *st;
    w->r = r;
    w->left = left;
    w->legs = 0;
}

/* The next leg: the nearest surface visible to vis within (0, left) in *h (*hs = 1) or none
   (*hs = 0), and the aggregate to walk (NULL: none). 0 when the legs are used up. */
static inline int astk_leg(const hz_scene *s, astk_walk *w, unsigned vis, surf_hit *h, int *hs,
                           const aggregate **agg) {
    if (w->legs++ >= 4 * HZ_STACK_MAX) return 0;
    *hs = s->surfaces && surf_intersect(s->surfaces, &w->r, 0.0f, w->left, vis, h);
    *agg = astk_top(s, &w->st);
    return 1;
}

/* astk_pass for the walk's leg, taking the distance moved off `left`. */
static inline int astk_next(const hz_scene *s, astk_walk *w, const surf_hit *h) {
    float moved = 0;
    int k = astk_pass(s, &w->st, &w->r, h, &moved);
    w->left -= moved;
    return k;
}

#endif
