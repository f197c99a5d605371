/* api: what the API's files (api.c, builder.c, scene_edit.c, film_read.c, walk_api.c) share:
   making a scene on a context, the steps after parsing that make it renderable, and the
   per-call error plumbing. */
#ifndef HZ_API_H
#define HZ_API_H

#include "context.h"
#include "scene.h"

/* A zeroed scene on ctx (NULL: the default context), allocated on its account, holding a
   reference to it. */
hz_status api_scene_new(hz_context *ctx, hz_scene **out, hz_error *err);
/* After parsing: applies ov (may be NULL), prepares volumes, builds aggregates, surfaces,
   lights and the film. Messages name s->path. On failure s still needs hz_scene_free. */
hz_status api_scene_finish(hz_scene *s, const hz_overrides *ov, hz_error *err);
/* The scene's film at width x height: its AOVs, light-group layers, alpha flag and deep
   bins (render.deep), as loading makes it. */
hz_status api_film_create(const hz_scene *s, int width, int height, struct film **out, hz_error *err);
/* Frees everything a load or commit made (volumes, aggregates, film, ...) and keeps what the
   API holds (context, build, edits): the scene as hz_scene_new left it. */
void api_scene_clear(hz_scene *s);
/* The threads a build uses: the scene's, else its context's (0 = all cores). */
int api_build_threads(const hz_scene *s);

/* An err to write into when the caller gave none, so the context still gets the message. */
#define API_ERR(err) hz_error api_local_err_; if (!(err)) (err) = &api_local_err_

#endif
