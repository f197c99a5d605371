/* xform: affine transforms (3x4, row-major), their split into translation, rotation and
   stretch, and motion: transforms interpolated over time, with swept bounds. */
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

/* ---------------------------------------------------------------- decomposition */

/* M = T · R · U: a translation t, a rotation by the unit quaternion q, and an upper-triangular
   stretch U with the scale on its diagonal and the shear above it (the QR factorisation of
   M's linear part, Gram-Schmidt on its columns; Embree's RTCQuaternionDecomposition with
   shift 0). Shear is kept rather than dropped, so that every invertible affine M is exactly
   T · R · U; a mirroring M gets a negative U22, so that R stays a rotation. */
typedef struct xf_trs {
    vec3 t;         /* translation */
    float q[4];     /* rotation: w, x, y, z, unit */
    float u[6];     /* U00 U01 U02 U11 U12 U22 (row-major upper triangle) */
} xf_trs;

xf_trs xf_decompose(const xform *x);
xform xf_compose(const xf_trs *d);
/* t and U interpolated linearly, q by slerp along the shorter arc; u in [0, 1]. */
xf_trs xf_trs_lerp(const xf_trs *a, const xf_trs *b, float u);

/* A motion sample of a transform: one time, its matrix, and the matrix decomposed
   (motion_prepare fills d; a motion not prepared is decomposed on the fly, more slowly). */
typedef struct xf_sample {
    float time;
    xform x;        /* the transform as given */
    xf_trs d;       /* x decomposed, its q on the same side as the previous sample's */
    float theta;    /* angle between this q and the next sample's (slerp), radians */
    float qperp[4]; /* unit quaternion orthogonal to q toward the next one: the slerp is
                       cos(u·theta)·q + sin(u·theta)·qperp */
    int ready;      /* d, theta and qperp are filled */
} xf_sample;

/* ---------------------------------------------------------------- motion */

#define HZ_MAX_MOTION 16 /* motion samples per object */

/* A transform that may move: n == 1 is static. Times increase. */
typedef struct motion {
    int n;
    xf_sample s[HZ_MAX_MOTION];
} motion;

/* A transform over time: struct motion holds n samples with increasing times.
   Between two samples the translation and U interpolate linearly and the rotation by slerp
   (never the raw matrix); before the first sample and after the last the transform is that
   sample's. n == 1 is static and n == 0 the identity. */
struct motion;

/* Fills every sample's decomposition; a motion whose samples are all the same matrix becomes
   static (n = 1). Call once before rendering; the functions below are then thread-safe. */
void motion_prepare(struct motion *m);
/* The transform at time (exactly the sample's matrix at a sample time and when static). */
xform motion_at(const struct motion *m, float time);
/* The decomposition at time (what motion_at composes between samples). */
xf_trs motion_trs_at(const struct motion *m, float time);
/* M(time)⁻¹ · p without forming the inverse matrix. */
vec3 motion_to_local(const struct motion *m, float time, vec3 p);
/* The rigid part T · R of m at time (U dropped), inverted: world to the moving frame. A
   camera-space octree lives in this frame; distances are the same in it as in the world. */
xform motion_frame_at(const struct motion *m, float time);
/* The time range the samples span (first and last sample times; 0, 0 when static). */
void motion_range(const struct motion *m, float *t0, float *t1);

/* Swept bounds, conservative for every time in [t0, t1] and not only at the samples: with
   F the rigid frame of `frame` (motion_frame_at; NULL is the world), the box of
   { F(τ)⁻¹·M(τ)·x : x ∈ b, τ ∈ [t0, t1] }, the local box b carried by m as seen in the
   frame. Within each piece between sample times the motion's speed is bounded (translation
   speed, the angular velocity of the slerp, the rate of U, all constant there; frame and
   motion moving together cancel), the piece is cut into sub-intervals, and each box at a
   sub-interval's middle is dilated by speed · half its length. */
box3 motion_sweep(const struct motion *m, const struct motion *frame, box3 b, float t0, float t1);
/* The reverse: the box of { M(τ)⁻¹·F(τ)·y : y ∈ b, τ ∈ [t0, t1] }, where in m's local space
   the frame box b lies at some time in [t0, t1]. Returns 0 (and *out unchanged) when no
   bound holds: U passes through a singular matrix between samples (a mirror that flips). */
int motion_sweep_inverse(const struct motion *m, const struct motion *frame, box3 b, float t0, float t1,
                         box3 *out);

/* The reverse sweep's pieces, for mapping many boxes over one time interval: the inverse
   placement H = (F⁻¹·M)⁻¹ at the interval's middle and the constants that bound how far H·y
   moves over the interval: |H(τ)·y − H(mid)·y| <= K·(A + B·|H(mid)·y|)·half. */
typedef struct xf_inv_bound {
    xform h;          /* frame to local at the middle */
    float K;          /* bound of |U(τ)⁻¹| over the interval */
    float A, B;       /* speed bound A + B·|x| of F⁻¹·M over the interval */
    float tmag;       /* largest translation involved (for the rounding pad) */
    float half;       /* half the interval */
    int ok;           /* 0: no bound (U singular within reach) */
} xf_inv_bound;
int motion_inverse_bound(const struct motion *m, const struct motion *frame, float t0, float t1, xf_inv_bound *out);
/* A box in local space holding { M(τ)⁻¹·F(τ)·y : y ∈ b, τ in the interval } (ib->ok). */
box3 xf_inv_bound_box(const xf_inv_bound *ib, box3 b);

#endif
