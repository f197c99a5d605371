/* render: image tiles over a pthread pool, per-sample random streams, film accumulation. */
#ifndef HZ_RENDER_H
#define HZ_RENDER_H

#include "scene.h"

hz_status render_frame(hz_scene *s, hz_progress_fn progress, void *user, hz_stats *stats, hz_error *err);
int render_default_threads(void);

#endif
