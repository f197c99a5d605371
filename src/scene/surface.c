/* surface: one Embree scene for spheres, quads and Assimp-loaded meshes; hit records with
   outward normals, visibility by ray masks, and self-intersection offsets. Shapes with
   motion are instances of their shape-space geometry with quaternion-decomposed motion
   (translation, rotation by slerp, and the stretch U interpolated apart, as xform.h does). */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <limits.h>
#include <errno.h>
#include <sys/stat.h>
#include <embree3/rtcore.h>
#include "ellipsoid.h"
#include "mem.h"
#include "mesh.h"
#include "sshape.h"
#include "surface.h"

/* ---- Embree errors ------------------------------------------------------------------- */

static void embree_error(void *user, enum RTCError code, const char *str) {
    surf_scene *ss = user;
    snprintf(ss->emsg, sizeof ss->emsg, "%s (error %d)", str ? str : "unknown error", (int)code);
}

/* Turns a pending Embree error into err; returns HZ_OK when there was none. */
static hz_status embree_check(surf_scene *ss, const char *what, hz_error *err) {
    enum RTCError code = rtcGetDeviceError(ss->dev);
    if (code == RTC_ERROR_NONE) return HZ_OK;
    hz_status st = code == RTC_ERROR_OUT_OF_MEMORY ? HZ_ERR_NOMEM : HZ_ERR_INTERNAL;
    hz_errorf(err, st, "%s: embree: %s", what, ss->emsg[0] ? ss->emsg : "error");
    return st;
}

/* Like embree_check, for a call that failed: never HZ_OK. */
static hz_status embree_fail(surf_scene *ss, const char *what, hz_error *err) {
    hz_status st = embree_check(ss, what, err);
    if (st != HZ_OK) return st;
    hz_errorf(err, HZ_ERR_INTERNAL, "%s: embree: call failed", what);
    return HZ_ERR_INTERNAL;
}

/* ---- small helpers ------------------------------------------------------------------- */

static float maxabs(vec3 a) { return fmaxf(fabsf(a.x), fmaxf(fabsf(a.y), fabsf(a.z))); }
static int v3_finite(vec3 a) { return isfinite(a.x) && isfinite(a.y) && isfinite(a.z); }

static float det3(const xform *x) {
    const float *m = x->m;
    return m[0] * (m[5] * m[10] - m[6] * m[9]) - m[1] * (m[4] * m[10] - m[6] * m[8]) +
           m[2] * (m[4] * m[9] - m[5] * m[8]);
}

/* Scale factor s when the linear part is s times an orthogonal matrix, else 0. */
static float similarity_scale(const xform *x) {
    const float *m = x->m;
    double g[3][3], tr = 0;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            double s = 0;
            for (int k = 0; k < 3; ++k) s += (double)m[k * 4 + i] * m[k * 4 + j];
            g[i][j] = s;
        }
    tr = (g[0][0] + g[1][1] + g[2][2]) / 3;
    if (!(tr > 0)) return 0;
    /* a float rotation from xf_rotate is orthogonal to ~1e-7; 1e-5 leaves room */
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            if (fabs(g[i][j] - (i == j ? tr : 0)) > 1e-5 * tr) return 0;
    return (float)sqrt(tr);
}

/* ---- building each kind ---------------------------------------------------------------- */

static hz_status build_sphere(surf_scene *ss, sshape *sh, const shape *sp, int i, const xform *x,
                              const xform *inv, hz_error *err) {
    if (!(sp->radius > 0) || !isfinite(sp->radius) || !v3_finite(sp->center)) {
        hz_errorf(err, HZ_ERR_INVALID, "shapes[%d]: sphere needs a finite centre and a positive radius", i);
        return HZ_ERR_INVALID;
    }
    float s = similarity_scale(x);
    if (s > 0) {
        sh->kind = KIND_SPHERE;
        sh->c = xf_point(x, sp->center);
        sh->r = sp->radius * s;
        sh->err = ERR_EPS * (maxabs(sh->c) + sh->r);
        sh->bounds.lo = v3_sub(sh->c, v3s(sh->r));
        sh->bounds.hi = v3_add(sh->c, v3s(sh->r));
        sh->geom = rtcNewGeometry(ss->dev, RTC_GEOMETRY_TYPE_SPHERE_POINT);
        if (!sh->geom) return embree_fail(ss, "sphere", err);
        float *vb = rtcSetNewGeometryBuffer(sh->geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4,
                                            4 * sizeof(float), 1);
        if (!vb) return embree_fail(ss, "sphere", err);
        vb[0] = sh->c.x; vb[1] = sh->c.y; vb[2] = sh->c.z; vb[3] = sh->r;
        return HZ_OK;
    }
    /* not a similarity: the sphere's image is an ellipsoid, intersected exactly in local
       space (tessellating would facet it; refusing would reject a valid scene) */
    sh->kind = KIND_ELLIPSOID;
    sh->c = sp->center;
    sh->r = sp->radius;
    sh->to_world = *x;
    sh->to_local = *inv;
    box3 lb = {v3_sub(sp->center, v3s(sp->radius)), v3_add(sp->center, v3s(sp->radius))};
    sh->bounds = xf_box(x, lb);
    sh->err = ERR_EPS * (maxabs(sh->bounds.lo) + maxabs(sh->bounds.hi));
    sh->geom = rtcNewGeometry(ss->dev, RTC_GEOMETRY_TYPE_USER);
    if (!sh->geom) return embree_fail(ss, "sphere", err);
    ellipsoid_attach(sh);
    return HZ_OK;
}

static hz_status build_quad(surf_scene *ss, sshape *sh, const shape *sp, int i, const xform *x,
                            const xform *inv, hz_error *err) {
    sh->kind = KIND_QUAD;
    sh->q0 = xf_point(x, sp->corner);
    sh->qu = xf_vector(x, sp->edge_u);
    sh->qv = xf_vector(x, sp->edge_v);
    vec3 n = xf_normal(inv, v3_cross(sp->edge_u, sp->edge_v));
    if (!(v3_len(v3_cross(sh->qu, sh->qv)) > 0) || !(v3_len(n) > 0) || !v3_finite(n) ||
        !v3_finite(sh->q0) || !v3_finite(sh->qu) || !v3_finite(sh->qv)) {
        hz_errorf(err, HZ_ERR_INVALID, "shapes[%d]: quad has no area (edge_u and edge_v are parallel)", i);
        return HZ_ERR_INVALID;
    }
    sh->qn = v3_norm(n);
    vec3 p[4] = {sh->q0, v3_add(sh->q0, sh->qu), v3_add(v3_add(sh->q0, sh->qu), sh->qv), v3_add(sh->q0, sh->qv)};
    sh->bounds = box_empty();
    for (int k = 0; k < 4; ++k) sh->bounds = box_grow(sh->bounds, p[k]);
    sh->err = ERR_EPS * (maxabs(sh->q0) + maxabs(sh->qu) + maxabs(sh->qv));
    sh->geom = rtcNewGeometry(ss->dev, RTC_GEOMETRY_TYPE_QUAD);
    if (!sh->geom) return embree_fail(ss, "quad", err);
    float *vb = rtcSetNewGeometryBuffer(sh->geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 4);
    unsigned *ib = rtcSetNewGeometryBuffer(sh->geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT4, 4 * sizeof(unsigned), 1);
    if (!vb || !ib) return embree_fail(ss, "quad", err);
    for (int k = 0; k < 4; ++k) {
        vb[3 * k] = p[k].x; vb[3 * k + 1] = p[k].y; vb[3 * k + 2] = p[k].z;
        ib[k] = (unsigned)k;
    }
    return HZ_OK;
}

static hz_status build_mesh(surf_scene *ss, sshape *sh, const shape *sp, int i, const xform *x,
                            const xform *inv, hz_error *err) {
    sh->kind = KIND_MESH;
    sh->flip = det3(x) < 0 ? -1.0f : 1.0f;
    const char *file = sp->file;
    if (!file || !*file) {
        hz_errorf(err, HZ_ERR_INVALID, "shapes[%d]: mesh has no file", i);
        return HZ_ERR_INVALID;
    }
    mesh_import mi;
    hz_status st = mesh_open(&mi, file, err);
    if (st != HZ_OK) return st;
    size_t nv = mi.nv, nt = mi.nt;
    if (nt == 0) {
        hz_errorf(err, HZ_ERR_INVALID, "%s: mesh holds no triangles", file);
        st = HZ_ERR_INVALID;
        goto done;
    }
    if (nv > UINT_MAX / 4 || nt > UINT_MAX / 4) {
        hz_errorf(err, HZ_ERR_UNSUPPORTED, "%s: mesh too large (%zu vertices, %zu triangles)", file, nv, nt);
        st = HZ_ERR_UNSUPPORTED;
        goto done;
    }
    sh->geom = rtcNewGeometry(ss->dev, RTC_GEOMETRY_TYPE_TRIANGLE);
    float *vb = sh->geom ? rtcSetNewGeometryBuffer(sh->geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                   3 * sizeof(float), nv) : NULL;
    unsigned *ib = sh->geom ? rtcSetNewGeometryBuffer(sh->geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                      3 * sizeof(unsigned), nt) : NULL;
    if (!vb || !ib) {
        st = embree_check(ss, file, err);
        if (st == HZ_OK) { hz_errorf(err, HZ_ERR_NOMEM, "%s: embree: cannot allocate the mesh", file); st = HZ_ERR_NOMEM; }
        goto done;
    }
    if (mi.normals && !(sh->vn = mem_calloc(nv * 3, sizeof(float)))) {
        hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory for vertex normals", file);
        st = HZ_ERR_NOMEM;
        goto done;
    }
    sh->v = vb;
    sh->idx = ib;
    st = mesh_fill(&mi, file, x, inv, vb, ib, sh->vn, &sh->bounds, err);
done:
    mesh_close(&mi);
    return st;
}

/* ---- motion blur ------------------------------------------------------------------------ */

/* Whether the shape's transform changes while the shutter is open. */
static int moves_in_shutter(const motion *m, float sh0, float sh1) {
    return m->n > 1 && sh1 > sh0 && sh1 > m->s[0].time && sh0 < m->s[m->n - 1].time;
}

static void to_embree(const xf_trs *d, struct RTCQuaternionDecomposition *q) {
    rtcInitQuaternionDecomposition(q);
    q->scale_x = d->u[0], q->skew_xy = d->u[1], q->skew_xz = d->u[2];
    q->scale_y = d->u[3], q->skew_yz = d->u[4], q->scale_z = d->u[5];
    q->quaternion_r = d->q[0], q->quaternion_i = d->q[1], q->quaternion_j = d->q[2], q->quaternion_k = d->q[3];
    q->translation_x = d->t.x, q->translation_y = d->t.y, q->translation_z = d->t.z;
}

/* A new geometry ID for an extra instance of shape i. */
static int new_id(surf_scene *ss, int i) {
    int *o = mem_realloc(ss->owner, (size_t)(ss->nids + 1) * sizeof *o);
    if (o) ss->owner = o;
    RTCGeometry *t = mem_realloc(ss->top, (size_t)(ss->nids + 1) * sizeof *t);
    if (t) ss->top = t;
    if (!o || !t) return -1;
    ss->owner[ss->nids] = i;
    ss->top[ss->nids] = NULL;
    return ss->nids++;
}

/* Puts the shape-space geometry of shape i in a scene of its own and attaches instances
   that move it through the shutter. Embree takes time steps evenly spaced over [0, 1] (the
   shutter): when the sample times inside the shutter are evenly spaced too, one instance
   has a step at each; otherwise each piece between sample times is an instance of two steps
   limited to its time range. A step's decomposition is the motion's at that time, so the
   pieces of a slerp stay on its arc. */
static hz_status attach_moving(surf_scene *ss, sshape *sh, const motion *m, int i, const char *what, hz_error *err) {
    sh->moving = 1;
    box3 local = sh->bounds;
    sh->bounds = motion_sweep(m, NULL, local, ss->sh0, ss->sh1);
    sh->err = ERR_EPS * (maxabs(sh->bounds.lo) + maxabs(sh->bounds.hi));
    sh->child = rtcNewScene(ss->dev);
    if (!sh->child) return embree_fail(ss, what, err);
    rtcSetSceneFlags(sh->child, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(sh->child, RTC_BUILD_QUALITY_HIGH);
    rtcAttachGeometry(sh->child, sh->geom);
    rtcCommitScene(sh->child);
    float bp[HZ_MAX_MOTION + 2], len = ss->sh1 - ss->sh0;
    int nb = 0;
    bp[nb++] = ss->sh0;
    for (int k = 0; k < m->n; ++k)
        if (m->s[k].time > ss->sh0 && m->s[k].time < ss->sh1) bp[nb++] = m->s[k].time;
    bp[nb++] = ss->sh1;
    int even = 1;
    for (int k = 0; k < nb; ++k) even &= fabsf(bp[k] - (ss->sh0 + len * (float)k / (float)(nb - 1))) <= 1e-6f * len;
    int ninst = even ? 1 : nb - 1;
    for (int j = 0; j < ninst; ++j) {
        int id = j == 0 ? i : new_id(ss, i);
        if (id < 0) {
            hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory for motion instances", what);
            return HZ_ERR_NOMEM;
        }
        RTCGeometry g = rtcNewGeometry(ss->dev, RTC_GEOMETRY_TYPE_INSTANCE);
        if (!g) return embree_fail(ss, what, err);
        ss->top[id] = g;
        rtcSetGeometryInstancedScene(g, sh->child);
        int k0 = even ? 0 : j, nsteps = even ? nb : 2;
        rtcSetGeometryTimeStepCount(g, (unsigned)nsteps);
        float prev[4] = {0};
        for (int k = 0; k < nsteps; ++k) {
            xf_trs d = motion_trs_at(m, bp[k0 + k]);
            /* consecutive steps on the same side: Embree's slerp then takes the shorter arc */
            if (k > 0 && d.q[0] * prev[0] + d.q[1] * prev[1] + d.q[2] * prev[2] + d.q[3] * prev[3] < 0)
                for (int c = 0; c < 4; ++c) d.q[c] = -d.q[c];
            memcpy(prev, d.q, sizeof prev);
            struct RTCQuaternionDecomposition q;
            to_embree(&d, &q);
            rtcSetGeometryTransformQuaternion(g, (unsigned)k, &q);
        }
        if (!even) rtcSetGeometryTimeRange(g, (bp[j] - ss->sh0) / len, (bp[j + 1] - ss->sh0) / len);
        rtcSetGeometryMask(g, sh->vis);
        rtcCommitGeometry(g);
        rtcAttachGeometryByID(ss->scn, g, (unsigned)id);
        hz_status st = embree_check(ss, what, err);
        if (st != HZ_OK) return st;
    }
    return HZ_OK;
}

/* ---- the scene ------------------------------------------------------------------------ */

hz_status surf_build(surf_scene **out, const hz_scene *s, hz_error *err) {
    *out = NULL;
    surf_scene *ss = mem_calloc(1, sizeof *ss);
    if (!ss) {
        hz_errorf(err, HZ_ERR_NOMEM, "out of memory for the surface scene");
        return HZ_ERR_NOMEM;
    }
    ss->bounds = box_empty();
    if (s->nshapes <= 0) {
        *out = ss;
        return HZ_OK;
    }
    hz_status st = HZ_OK;
    ss->sh = mem_calloc((size_t)s->nshapes, sizeof *ss->sh);
    if (!ss->sh) {
        hz_errorf(err, HZ_ERR_NOMEM, "out of memory for %d shapes", s->nshapes);
        st = HZ_ERR_NOMEM;
        goto fail;
    }
    ss->n = s->nshapes;
    ss->sh0 = s->cam.shutter[0];
    ss->sh1 = s->cam.shutter[1];
    ss->nids = s->nshapes;
    ss->owner = mem_alloc((size_t)s->nshapes * sizeof *ss->owner);
    ss->top = mem_calloc((size_t)s->nshapes, sizeof *ss->top);
    if (!ss->owner || !ss->top) {
        hz_errorf(err, HZ_ERR_NOMEM, "out of memory for %d shapes", s->nshapes);
        st = HZ_ERR_NOMEM;
        goto fail;
    }
    for (int i = 0; i < s->nshapes; ++i) ss->owner[i] = i;
    ss->dev = rtcNewDevice(NULL);
    if (!ss->dev) {
        hz_errorf(err, HZ_ERR_INTERNAL, "embree: cannot create a device (error %d)", (int)rtcGetDeviceError(NULL));
        st = HZ_ERR_INTERNAL;
        goto fail;
    }
    rtcSetDeviceErrorFunction(ss->dev, embree_error, ss);
    if (!rtcGetDeviceProperty(ss->dev, RTC_DEVICE_PROPERTY_RAY_MASK_SUPPORTED)) {
        hz_errorf(err, HZ_ERR_UNSUPPORTED, "embree: this Embree was built without ray masks, which shape visibility needs");
        st = HZ_ERR_UNSUPPORTED;
        goto fail;
    }
    ss->scn = rtcNewScene(ss->dev);
    if (!ss->scn) {
        st = embree_check(ss, "scene", err);
        if (st == HZ_OK) { hz_errorf(err, HZ_ERR_INTERNAL, "embree: cannot create a scene"); st = HZ_ERR_INTERNAL; }
        goto fail;
    }
    rtcSetSceneFlags(ss->scn, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(ss->scn, RTC_BUILD_QUALITY_HIGH);
    for (int i = 0; i < s->nshapes; ++i) {
        const shape *sp = &s->shapes[i];
        sshape *sh = &ss->sh[i];
        char what[32];
        snprintf(what, sizeof what, "shapes[%d]", i);
        if (sp->material < 0 || sp->material >= s->nmaterials) {
            hz_errorf(err, HZ_ERR_INVALID, "shapes[%d]: material index %d out of range", i, sp->material);
            st = HZ_ERR_INVALID;
            goto fail;
        }
        sh->material = sp->material;
        sh->vis = sp->visibility;
        sh->flip = 1;
        motion m = sp->xf;
        motion_prepare(&m);
        int moving = moves_in_shutter(&m, ss->sh0, ss->sh1);
        /* a shape that does not move while the shutter is open is built where it is then;
           a moving one is built in shape space and instanced */
        xform x = moving ? xf_identity() : motion_at(&m, ss->sh0), inv;
        int bad = !xf_is_finite(x) || !xf_inverse(x, &inv);
        for (int k = 0; moving && k < m.n; ++k) bad |= !xf_is_finite(m.s[k].x) || !xf_inverse(m.s[k].x, &inv);
        for (int k = 1; moving && k < m.n; ++k) bad |= (m.s[k].d.u[5] < 0) != (m.s[k - 1].d.u[5] < 0);
        if (bad) {
            hz_errorf(err, HZ_ERR_INVALID, "shapes[%d]: transform is singular or not finite%s", i,
                      moving ? " (or its motion samples differ in handedness, so it turns singular between them)" : "");
            st = HZ_ERR_INVALID;
            goto fail;
        }
        if (moving) inv = xf_identity();
        switch (sp->type) {
        case SHAPE_SPHERE: st = build_sphere(ss, sh, sp, i, &x, &inv, err); break;
        case SHAPE_QUAD: st = build_quad(ss, sh, sp, i, &x, &inv, err); break;
        case SHAPE_MESH: st = build_mesh(ss, sh, sp, i, &x, &inv, err); break;
        default:
            hz_errorf(err, HZ_ERR_INTERNAL, "shapes[%d]: unknown shape type %d", i, sp->type);
            st = HZ_ERR_INTERNAL;
        }
        if (st != HZ_OK) goto fail;
        rtcSetGeometryMask(sh->geom, sh->vis);
        rtcCommitGeometry(sh->geom);
        if (moving) {
            if ((st = attach_moving(ss, sh, &m, i, what, err)) != HZ_OK) goto fail;
        } else {
            rtcAttachGeometryByID(ss->scn, sh->geom, (unsigned)i);
            ss->top[i] = sh->geom;
        }
        if ((st = embree_check(ss, what, err)) != HZ_OK) goto fail;
        ss->bounds = box_union(ss->bounds, sh->bounds);
    }
    rtcCommitScene(ss->scn);
    if ((st = embree_check(ss, "surface scene", err)) != HZ_OK) goto fail;
    /* the callback writes ss->emsg, which render threads must not race on */
    rtcSetDeviceErrorFunction(ss->dev, NULL, NULL);
    *out = ss;
    return HZ_OK;
fail:
    surf_free(ss);
    return st;
}

void surf_free(surf_scene *ss) {
    if (!ss) return;
    /* instances first (they hold the child scenes), then children and geometries */
    for (int id = 0; ss->top && id < ss->nids; ++id)
        if (ss->top[id] && ss->top[id] != ss->sh[ss->owner[id]].geom) rtcReleaseGeometry(ss->top[id]);
    for (int i = 0; ss->sh && i < ss->n; ++i) {
        if (ss->sh[i].child) rtcReleaseScene(ss->sh[i].child);
        if (ss->sh[i].geom) rtcReleaseGeometry(ss->sh[i].geom);
        mem_free(ss->sh[i].vn);
    }
    if (ss->scn) rtcReleaseScene(ss->scn);
    if (ss->dev) rtcReleaseDevice(ss->dev);
    mem_free(ss->owner);
    mem_free(ss->top);
    mem_free(ss->sh);
    mem_free(ss);
}

box3 surf_bounds(const surf_scene *ss) { return ss ? ss->bounds : box_empty(); }
int surf_count(const surf_scene *ss) { return ss ? ss->n : 0; }

/* ---- queries ---------------------------------------------------------------------------- */

/* The shading normal of triangle ix at barycentrics (u, v), interpolated from the file's
   vertex normals (carried by the inverse transpose inv when the shape moves, else as
   stored); the file's normals define its outside, so ng is turned to their side. Leaves ng
   and ns alone when the mesh has no normals or one is zero. */
static void shade_normals(const sshape *sh, const unsigned *ix, float u, float v, const xform *inv, vec3 *ng,
                          vec3 *ns) {
    if (!sh->vn) return;
    vec3 n[3];
    for (int k = 0; k < 3; ++k) {
        const float *q = sh->vn + 3 * (size_t)ix[k];
        n[k] = v3(q[0], q[1], q[2]);
        if (v3_is_zero(n[k])) return;
        if (inv) n[k] = v3_norm(xf_normal(inv, n[k]));
    }
    vec3 s = v3_norm(v3_add(v3_scale(n[0], 1 - u - v), v3_add(v3_scale(n[1], u), v3_scale(n[2], v))));
    if (v3_is_zero(s)) return;
    if (v3_dot(s, *ng) < 0) *ng = v3_scale(*ng, -1);
    *ns = s;
}

/* Embree's time for shutter time t: [0, 1] over the shutter. */
static float embree_time(const surf_scene *ss, float t) {
    float len = ss->sh1 - ss->sh0;
    if (!(len > 0)) return 0.0f;
    float u = (t - ss->sh0) / len;
    return u > 0 ? (u < 1 ? u : 1.0f) : 0.0f;
}

/* A hit on a moving shape: its shape-space data carried to the world by the instance's
   transform at the ray's time, as Embree interpolated it (rtcGetGeometryTransform), so the
   point and normals are those of the surface Embree hit. Normals go by the inverse
   transpose, which also keeps a mirrored mesh's outside (A⁻ᵀ(e1 × e2) = (Ae1 × Ae2)/det A). */
static void fill_moving(const surf_scene *ss, unsigned id, const sshape *sh, const ray3 *r,
                        const struct RTCRayHit *rh, surf_hit *h) {
    xform M, inv;
    rtcGetGeometryTransform(ss->top[id], rh->ray.time, RTC_FORMAT_FLOAT3X4_ROW_MAJOR, M.m);
    if (!xf_inverse(M, &inv)) inv = xf_identity();
    vec3 ng;
    switch (sh->kind) {
    case KIND_SPHERE: {
        vec3 n = v3_norm(v3_sub(xf_point(&inv, ray_at(r, h->t)), sh->c));
        if (v3_is_zero(n)) n = v3_norm(xf_vector(&inv, v3_scale(r->d, -1)));
        h->p = xf_point(&M, v3_madd(sh->c, n, sh->r));
        ng = v3_norm(xf_normal(&inv, n));
        h->ns = ng;
        break;
    }
    case KIND_QUAD:
        h->p = xf_point(&M, v3_add(sh->q0, v3_add(v3_scale(sh->qu, rh->hit.u), v3_scale(sh->qv, rh->hit.v))));
        ng = v3_norm(xf_normal(&inv, sh->qn));
        h->ns = ng;
        break;
    default: {
        unsigned prim = rh->hit.primID;
        const unsigned *ix = sh->idx + 3 * (size_t)prim;
        vec3 v[3];
        for (int k = 0; k < 3; ++k) {
            const float *a = sh->v + 3 * (size_t)ix[k];
            v[k] = xf_point(&M, v3(a[0], a[1], a[2]));
        }
        float u = rh->hit.u, w2 = rh->hit.v, w = 1 - u - w2;
        h->prim = (int)prim;
        h->p = v3_add(v3_scale(v[0], w), v3_add(v3_scale(v[1], u), v3_scale(v[2], w2)));
        h->err = ERR_EPS * fmaxf(maxabs(v[0]), fmaxf(maxabs(v[1]), maxabs(v[2])));
        const float *a = sh->v + 3 * (size_t)ix[0], *b = sh->v + 3 * (size_t)ix[1], *c = sh->v + 3 * (size_t)ix[2];
        vec3 l0 = v3(a[0], a[1], a[2]), l1 = v3(b[0], b[1], b[2]), l2 = v3(c[0], c[1], c[2]);
        ng = v3_norm(xf_normal(&inv, v3_cross(v3_sub(l1, l0), v3_sub(l2, l0))));
        if (v3_is_zero(ng)) ng = v3_norm(xf_normal(&inv, v3(rh->hit.Ng_x, rh->hit.Ng_y, rh->hit.Ng_z)));
        h->ns = ng;
        shade_normals(sh, ix, u, w2, &inv, &ng, &h->ns);
        break;
    }
    }
    h->ng = ng;
    h->front = v3_dot(r->d, ng) < 0;
}

static void fill_hit(const surf_scene *ss, const ray3 *r, const struct RTCRayHit *rh, surf_hit *h) {
    /* a moving shape's hit comes through its instance: the instance's ID names the shape */
    unsigned id = rh->hit.instID[0] != RTC_INVALID_GEOMETRY_ID ? rh->hit.instID[0] : rh->hit.geomID;
    const sshape *sh = &ss->sh[ss->owner[id]];
    h->t = rh->ray.tfar;
    h->shape = ss->owner[id];
    h->material = sh->material;
    h->prim = 0;
    h->err = sh->err;
    if (sh->moving) {
        fill_moving(ss, id, sh, r, rh, h);
        return;
    }
    vec3 ng;
    switch (sh->kind) {
    case KIND_SPHERE: {
        /* reproject onto the sphere: the point's error is then a few ulps of c and r */
        vec3 n = v3_norm(v3_sub(ray_at(r, h->t), sh->c));
        if (v3_is_zero(n)) n = v3_scale(r->d, -1);
        h->p = v3_madd(sh->c, n, sh->r);
        ng = n;
        h->ns = ng;
        break;
    }
    case KIND_ELLIPSOID: {
        vec3 pl = xf_point(&sh->to_local, ray_at(r, h->t));
        vec3 n = v3_norm(v3_sub(pl, sh->c));
        if (v3_is_zero(n)) n = v3(0, 0, 1);
        h->p = xf_point(&sh->to_world, v3_madd(sh->c, n, sh->r));
        ng = v3_norm(xf_normal(&sh->to_local, n));
        h->ns = ng;
        break;
    }
    case KIND_QUAD:
        /* Embree's quad parametrization: p0 base, u along p1 - p0, v along p3 - p0 */
        h->p = v3_add(sh->q0, v3_add(v3_scale(sh->qu, rh->hit.u), v3_scale(sh->qv, rh->hit.v)));
        ng = sh->qn;
        h->ns = ng;
        break;
    default: {
        unsigned prim = rh->hit.primID;
        const unsigned *ix = sh->idx + 3 * (size_t)prim;
        const float *a = sh->v + 3 * (size_t)ix[0], *b = sh->v + 3 * (size_t)ix[1], *c = sh->v + 3 * (size_t)ix[2];
        vec3 v0 = v3(a[0], a[1], a[2]), v1 = v3(b[0], b[1], b[2]), v2 = v3(c[0], c[1], c[2]);
        float u = rh->hit.u, v = rh->hit.v, w = 1 - u - v;
        h->prim = (int)prim;
        h->p = v3_add(v3_scale(v0, w), v3_add(v3_scale(v1, u), v3_scale(v2, v)));
        h->err = ERR_EPS * fmaxf(maxabs(v0), fmaxf(maxabs(v1), maxabs(v2)));
        ng = v3_scale(v3_norm(v3_cross(v3_sub(v1, v0), v3_sub(v2, v0))), sh->flip);
        if (v3_is_zero(ng)) ng = v3_scale(v3_norm(v3(rh->hit.Ng_x, rh->hit.Ng_y, rh->hit.Ng_z)), sh->flip);
        h->ns = ng;
        shade_normals(sh, ix, u, v, NULL, &ng, &h->ns);
        break;
    }
    }
    h->ng = ng;
    h->front = v3_dot(r->d, ng) < 0;
}

static void make_ray(const surf_scene *ss, struct RTCRay *ray, const ray3 *r, float tmin, float tmax,
                     unsigned vis_mask) {
    ray->org_x = r->o.x; ray->org_y = r->o.y; ray->org_z = r->o.z;
    ray->dir_x = r->d.x; ray->dir_y = r->d.y; ray->dir_z = r->d.z;
    ray->tnear = fmaxf(tmin, 0.0f);
    ray->tfar = tmax;
    ray->time = embree_time(ss, r->time); /* static geometry ignores it */
    ray->mask = vis_mask;
    ray->id = 0;
    ray->flags = 0;
}

int surf_intersect(const surf_scene *ss, const ray3 *r, float tmin, float tmax, unsigned vis_mask,
                   surf_hit *hit) {
    if (!ss || !ss->scn || !vis_mask || !(tmax >= tmin) || !(tmax >= 0)) return 0;
    struct RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    struct RTCRayHit rh;
    make_ray(ss, &rh.ray, r, tmin, tmax, vis_mask);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(ss->scn, &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return 0;
    fill_hit(ss, r, &rh, hit);
    return 1;
}

int surf_occluded(const surf_scene *ss, const ray3 *r, float tmin, float tmax, unsigned vis_mask) {
    if (!ss || !ss->scn || !vis_mask || !(tmax >= tmin) || !(tmax >= 0)) return 0;
    struct RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    struct RTCRay ray;
    make_ray(ss, &ray, r, tmin, tmax, vis_mask);
    rtcOccluded1(ss->scn, &ctx, &ray);
    return ray.tfar == -INFINITY;
}

/* ---- ray origins ------------------------------------------------------------------------ */

/* Wächter & Binder, "A Fast and Robust Method for Avoiding Self-Intersection" (Ray Tracing
   Gems, 2019): move each coordinate a fixed number of ulps along the normal, and near the
   world origin, where ulps vanish, a small absolute step instead. */
static float ulp_step(float p, float n) {
    const float origin = 1.0f / 32.0f, float_scale = 1.0f / 65536.0f, int_scale = 256.0f;
    if (fabsf(p) < origin) return p + float_scale * n;
    int32_t of = (int32_t)(int_scale * n), bits;
    memcpy(&bits, &p, sizeof bits);
    bits += p < 0 ? -of : of;
    float q;
    memcpy(&q, &bits, sizeof q);
    return q;
}

vec3 surf_offset(vec3 p, vec3 ng, vec3 dir) {
    vec3 n = v3_dot(dir, ng) < 0 ? v3_scale(ng, -1) : ng;
    return v3(ulp_step(p.x, n.x), ulp_step(p.y, n.y), ulp_step(p.z, n.z));
}

vec3 surf_spawn(const surf_hit *h, vec3 dir) {
    vec3 n = v3_dot(dir, h->ng) < 0 ? v3_scale(h->ng, -1) : h->ng;
    return surf_offset(v3_madd(h->p, n, h->err), h->ng, dir);
}
