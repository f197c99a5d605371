/* builder: scenes built by calls (hz_scene_new, hz_object_new, hz_set_*, hz_scene_commit):
   a JSON document of the scene format that the setters fill and the loader reads, the
   object handles, and the density callbacks kept beside the document. */
#ifndef HZ_BUILDER_H
#define HZ_BUILDER_H

#include "scene.h"

/* Frees what building left (document, handles, callbacks); no-op without. */
void build_free(hz_scene *s);
/* The first setter failure since the last commit or update (code HZ_OK: none), and clearing
   it; scene_edit.c refuses an update after one, as commit does. */
const hz_error *build_failure(const hz_scene *s);
void build_clear_failure(hz_scene *s);

#endif
