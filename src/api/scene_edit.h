/* scene_edit: changes after load (hz_scene_object, hz_scene_update): the render, camera and
   lights of the scene as the loader read them and with the changes set since, and what an
   update rebuilds (see haze.h, "changes after load"). */
#ifndef HZ_SCENE_EDIT_H
#define HZ_SCENE_EDIT_H

#include "scene.h"

struct json_t;
/* Keeps copies of root's render, camera and lights (a scene just loaded or committed). */
hz_status edit_init(hz_scene *s, const struct json_t *root, hz_error *err);
void edit_free(hz_scene *s);
/* The object to change: render or camera (index 0; render made when absent) or light index,
   in the pending document; NULL when there is none. */
struct json_t *edit_node(hz_scene *s, hz_kind kind, int index);

#endif
