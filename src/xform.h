/* xform: affine transforms (3x4, row-major) and their motion-sample decomposition. */
#ifndef HZ_XFORM_H
#define HZ_XFORM_H

#include "vec.h"

/* world = M · local for points, with M = [m0 m1 m2 m3; m4 .. m7; m8 .. m11; 0 0 0 1] */
typedef struct xform { float m[12]; } xform;

xform xf_identity(void);
xform xf_translate(vec3 t);
xform xf_scale(vec3 s);
xform xf_rotate(float degrees, vec3 axis);
xform xf_look_at(vec3 eye, vec3 target, vec3 up, int *ok); /* camera-to-world */
xform xf_mul(xform a, xform b);                            /* a · b: b applied first */
int xf_inverse(xform a, xform *out);                       /* 0 when singular */
int xf_is_finite(xform a);
vec3 xf_point(const xform *x, vec3 p);
vec3 xf_vector(const xform *x, vec3 v);
vec3 xf_normal(const xform *inv, vec3 n); /* transforms a normal by the inverse's transpose */
box3 xf_box(const xform *x, box3 b);      /* bounding box of the transformed box */
/* Largest stretch factor |M v| / |v| (bound from the Frobenius norm, conservative). */
float xf_max_scale(const xform *x);

/* A motion sample of a transform: one time and its matrix. */
typedef struct xf_sample { float time; xform x; } xf_sample;

#endif
