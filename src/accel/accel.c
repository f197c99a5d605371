/* accel: aggregate membership, builds, and the walk dispatch over octree, grid and the
   global-majorant baseline ("none"). */
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "clock.h"
#include "mem.h"
#include "error.h"
#include "accel.h"
#include "octcost.h"
#include "volume.h"

void walk_begin(walker *w, const aggregate *a, const ray3 *r, float tmin, float tmax, int cls) {
    w->kind = a->accel;
    w->agg = a;
    w->cls = cls;
    w->time = r->time;
    switch (a->accel) {
    case ACCEL_OCTREE:
        if (a->frame) {
            xform f = motion_frame_at(a->frame, r->time);
            ray3 rf = {xf_point(&f, r->o), xf_vector(&f, r->d), r->time};
            oct_walk_begin(&w->u.oct, &a->oct, &rf, tmin, tmax, cls, w->include_empty == 1, w->include_empty != 0);
        } else {
            oct_walk_begin(&w->u.oct, &a->oct, r, tmin, tmax, cls, w->include_empty == 1, w->include_empty != 0);
        }
        break;
    case ACCEL_GRID:
        grid_walk_begin(&w->u.grid, &a->grid, r, tmin, tmax, cls, w->include_empty == 1);
        break;
    default: {
        float t0 = tmin, t1 = tmax;
        vec3 inv = v3_inv(r->d);
        int hit = a->nvolumes > 0 && box_clip_ray(a->bounds, r->o, inv, &t0, &t1) && t0 < t1;
        w->u.none.t0 = t0;
        w->u.none.t1 = t1;
        w->u.none.done = !hit || (a->global_max[cls] <= 0 && w->include_empty != 1);
        break;
    }
    }
}

int walk_next(walker *w, seg *s) {
    s->time = w->time;
    switch (w->kind) {
    case ACCEL_OCTREE: return oct_walk_next(&w->u.oct, &w->agg->oct, s);
    case ACCEL_GRID: return grid_walk_next(&w->u.grid, &w->agg->grid, s);
    default:
        if (w->u.none.done) return 0;
        w->u.none.done = 1;
        s->t0 = w->u.none.t0;
        s->t1 = w->u.none.t1;
        s->maj = w->agg->global_max[w->cls];
        s->min = 0; /* the baseline knows no minorant */
        s->vols = w->agg->volumes;
        s->nvols = (uint32_t)w->agg->nvolumes;
        return 1;
    }
}

hz_status accel_build(aggregate *a, const accel_input *in, int i, const char *name, int accel,
                      const motion *frame, const octree_params *op, int grid_resolution, int threads,
                      hz_error *err) {
    a->index = i;
    a->name = name;
    a->accel = accel;
    a->bounds = box_empty();
    a->frame = frame;
    int n = 0;
    for (int v = 0; v < in->nvolumes; ++v) n += in->volumes[v].aggregate == i;
    a->volumes = mem_alloc(sizeof *a->volumes * (size_t)(n ? n : 1));
    if (!a->volumes) {
        hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory building aggregate \"%s\"", in->path, a->name);
        return HZ_ERR_NOMEM;
    }
    for (int v = 0; v < in->nvolumes; ++v) {
        const volume *vol = &in->volumes[v];
        if (vol->aggregate != i) continue;
        a->volumes[a->nvolumes++] = (uint32_t)v;
        a->bounds = box_union(a->bounds, vol->world_bounds);
        for (int c = 0; c < RAY_CLASSES; ++c)
            if (vol->visibility & (1u << c)) a->global_max[c] += vol->max_extinction;
    }
    double t0 = now_seconds();
    hz_status st = HZ_OK;
    if (a->nvolumes > 0 && a->accel == ACCEL_OCTREE)
        st = oct_build(&a->oct, in, a, op, threads, err);
    else if (a->nvolumes > 0 && a->accel == ACCEL_GRID)
        st = grid_build(&a->grid, in, a, grid_resolution, threads, err);
    if (st != HZ_OK) return st;
    if (a->nvolumes == 0) a->accel = ACCEL_NONE; /* nothing to walk */
    a->build_seconds = now_seconds() - t0;
    return HZ_OK;
}

void accel_free(aggregate *a) {
    oct_free(&a->oct);
    grid_free(&a->grid);
    mem_free(a->volumes);
    a->volumes = NULL;
}

/* ---------------------------------------------------------------- info */

/* The octree's model: the rule or the cost model with its constants, the budget, and what
   the build did with them. */
static json_t *model_json(const oct_tree *t) {
    const oct_model *m = &t->model;
    const octcost_consts *k = &octcost_k;
    json_t *o = json_object();
    if (!o) return json_null();
    json_object_set_new(o, "threshold", m->automatic ? json_string("auto") : json_real(m->threshold));
    if (m->automatic) {
        json_t *c = json_pack("{s:f,s:f,s:f,s:f,s:f,s:f,s:f,s:f,s:f,s:f,s:f,s:f,s:f,s:f}", "segment", k->seg, "node",
                              k->node, "collision", k->collision, "list_entry", k->list, "constant", k->constant,
                              "sphere", k->sphere, "dense",
                              k->dense, "nanovdb", k->nanovdb, "noise", k->noise_base, "noise_octave",
                              k->noise_octave, "moving", k->moving, "velocity", k->velocity, "merge", k->merge,
                              "stop", k->stop);
        json_object_set_new(o, "constants", c ? c : json_null());
    }
    json_object_set_new(o, "expected_cost", json_real(m->expected_cost));
    json_object_set_new(o, "max_bytes", json_integer((json_int_t)m->max_bytes));
    json_object_set_new(o, "budget_bound", json_boolean(m->budget_bound));
    if (m->budget_bound) {
        json_object_set_new(o, "priority_floor", json_real(m->priority_floor));
        json_object_set_new(o, "wanted_nodes", json_integer((json_int_t)m->wanted_nodes));
    }
    json_object_set_new(o, "explored_nodes", json_integer((json_int_t)m->explored_nodes));
    json_object_set_new(o, "lookahead_stops", json_integer((json_int_t)m->lookahead_stops));
    json_object_set_new(o, "pruned_nodes", json_integer((json_int_t)m->pruned_nodes));
    json_object_set_new(o, "voxel_bound_leaves", json_integer((json_int_t)m->voxel_leaves));
    json_object_set_new(o, "coalesce", json_boolean(t->coalesce));
    return o;
}

void accel_info_json(const aggregate *a, json_t *obj) {
    if (a->accel == ACCEL_OCTREE) {
        oct_stats o;
        oct_info(&a->oct, &o);
        json_t *hist = json_array();
        for (int d = 0; d <= o.max_depth && d <= OCT_MAX_DEPTH; ++d)
            json_array_append_new(hist, json_integer(o.leaves_per_depth[d]));
        json_t *oj =
            json_pack("{s:I,s:I,s:I,s:i,s:I,s:I,s:f,s:I,s:f,s:f,s:o}", "nodes", (json_int_t)o.nodes, "leaves",
                      (json_int_t)o.leaves, "empty_leaves", (json_int_t)o.empty_leaves, "max_depth", o.max_depth,
                      "bytes", (json_int_t)o.bytes, "list_bytes", (json_int_t)o.list_bytes, "bytes_per_node",
                      o.bytes_per_node, "distinct_lists", (json_int_t)o.distinct_lists, "mean_volumes_per_leaf",
                      o.mean_volumes_per_leaf, "build_seconds", a->build_seconds, "leaves_per_depth", hist);
        if (oj) json_object_set_new(oj, "model", model_json(&a->oct));
        json_object_set_new(obj, "octree", oj);
    } else if (a->accel == ACCEL_GRID) {
        grid_stats g;
        grid_info(&a->grid, &g);
        json_object_set_new(obj, "grid",
                            json_pack("{s:I,s:I,s:I,s:I,s:f,s:f}", "cells", (json_int_t)g.cells, "empty_cells",
                                      (json_int_t)g.empty_cells, "distinct_lists", (json_int_t)g.distinct_lists,
                                      "bytes", (json_int_t)g.bytes, "mean_volumes_per_cell",
                                      g.mean_volumes_per_cell, "build_seconds", a->build_seconds));
    }
}

size_t accel_info_text(const aggregate *a, char *buf, size_t cap) {
    size_t n = 0;
#define OUT(...) n += (size_t)snprintf(buf + n, n < cap ? cap - n : 0, __VA_ARGS__)
    if (cap) buf[0] = '\0';
    if (a->accel == ACCEL_OCTREE) {
        oct_stats o;
        oct_info(&a->oct, &o);
        OUT("  octree    %u nodes, %u leaves (%u empty), depth %d, %.1f MB (%.1f bytes/node + %.1f MB lists),\n"
            "            %u distinct lists, %.2f volumes/leaf, built in %.3f s\n",
            o.nodes, o.leaves, o.empty_leaves, o.max_depth, (double)o.bytes / 1e6, o.bytes_per_node,
            (double)o.list_bytes / 1e6, o.distinct_lists, o.mean_volumes_per_leaf, a->build_seconds);
        const oct_model *m = &a->oct.model;
        const octcost_consts *k = &octcost_k;
        if (m->automatic)
            OUT("  model     cost model (threshold \"auto\"), in leaf segments: node %.2f, collision %.2f, list entry "
                "%.2f, evaluation: constant %.2f, sphere %.2f, dense %.2f, nanovdb %.2f, noise %.2f + %.2f/octave, "
                "moving +%.2f, velocity +%.2f; walk: merge %.2f, stop %.2f\n",
                k->node, k->collision, k->list, k->constant, k->sphere, k->dense, k->nanovdb, k->noise_base,
                k->noise_octave, k->moving, k->velocity, k->merge, k->stop);
        else
            OUT("  model     split rule (max - min)·diag·span > T, T = %g\n", m->threshold);
        OUT("            %llu nodes explored, %llu pruned by the model, %llu leaves at the voxel bound; "
            "expected cost %.3f segments a ray; budget %.1f MiB%s\n",
            (unsigned long long)m->explored_nodes, (unsigned long long)m->pruned_nodes,
            (unsigned long long)m->voxel_leaves, m->expected_cost, (double)m->max_bytes / (1024.0 * 1024.0),
            m->budget_bound ? " (bound)" : "");
        uint32_t most = 1;
        for (int d = 0; d <= o.max_depth && d <= OCT_MAX_DEPTH; ++d)
            if (o.leaves_per_depth[d] > most) most = o.leaves_per_depth[d];
        for (int d = 0; d <= o.max_depth && d <= OCT_MAX_DEPTH; ++d) {
            int bar = (int)(40.0 * o.leaves_per_depth[d] / most + 0.5);
            OUT("  depth %2d  %9u leaves  ", d, o.leaves_per_depth[d]);
            for (int k = 0; k < bar; ++k) OUT("#");
            OUT("\n");
        }
    } else if (a->accel == ACCEL_GRID) {
        grid_stats g;
        grid_info(&a->grid, &g);
        OUT("  grid      %u cells (%u empty), %u distinct lists, %.2f volumes/cell, %.1f MB, built in %.3f s\n",
            g.cells, g.empty_cells, g.distinct_lists, g.mean_volumes_per_cell, (double)g.bytes / 1e6,
            a->build_seconds);
    }
#undef OUT
    return n < cap ? n : (cap ? cap - 1 : 0);
}
