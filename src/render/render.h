/* render: image tiles over a pthread pool, per-sample random streams, film accumulation. */
#ifndef HZ_RENDER_H
#define HZ_RENDER_H

#include "scene.h"

#define RENDER_TILE 16 /* tile side, pixels */

/* How a frame is shared among parts (processes); each part renders into its own film and
   the films add up to the whole frame's. */
typedef enum render_split {
    RENDER_SPLIT_PIXELS, /* pixel (x, y) to part (x + y) mod count: the default */
    RENDER_SPLIT_TILES,  /* tile t (raster order) to part t mod count */
    RENDER_SPLIT_BLOCKS, /* contiguous runs of tiles in raster order */
    RENDER_SPLIT_SAMPLES /* every pixel, samples [index·spp/count, (index+1)·spp/count) */
} render_split;

typedef struct render_part {
    render_split split;
    int index, count; /* this part, of count parts: 0 <= index < count */
} render_part;

hz_status render_frame(hz_scene *s, hz_progress_fn progress, void *user, hz_stats *stats, hz_error *err);
/* Renders one part of the frame into the scene's film, zeroed first: the part's pixels (or
   samples) hold their sums and counts, the rest stays 0, and film->spp is the fewest samples
   of the part's pixels (the frame's spp once finished without a noise target). Under the
   pixel and tile splits a pixel is summed by one part in sample order, so adding the parts'
   films gives bitwise the film of render_frame; the sample split does not (its sums
   associate differently). The pixel split balances best: the diagonal interleave gives
   every part an even share of any region bigger than a few pixels, where a round-robin of
   tiles gives column stripes when the part count divides the tiles per row. threads > 0
   overrides the scene's thread count. progress and stats count the part's own samples. */
hz_status render_frame_part(hz_scene *s, const render_part *part, int threads, hz_progress_fn progress,
                            void *user, hz_stats *stats, hz_error *err);
/* The end of the render pass that starts at sample b: passes are one sample long up to 8
   samples, then 2^(floor(log2 b) - 2) long (a quarter of an octave), so every boundary has
   at most 3 significant bits (..., 16, 20, 24, 28, 32, 40, ...) whatever the target: about
   20 passes to 64 spp, 36 to 1024, 60 to 65536. A start between boundaries ends at the next
   one. Capped at INT_MAX. */
int render_pass_end(int b);
/* Pixel samples of one part (the total its progress counts to). */
uint64_t render_part_samples(const hz_scene *s, const render_part *part);
int render_default_threads(void);
/* Sets the totals of st (rays, density evaluations, segments, collisions) from its per-kind
   counters, which are the ones summed. */
void render_stats_totals(hz_stats *st);

#endif
