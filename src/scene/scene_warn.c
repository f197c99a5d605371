/* scene_warn: the scene's list of one-line warnings, passed on to the context's message
   callback where there is one (the library never prints). */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include "scene.h"

/* The scene keeps the first 8; the context's message callback, where there is one, gets
   every one. */
void scene_warn(hz_scene *s, const char *fmt, ...) {
    if (s->nwarnings >= 8 && !s->message) return;
    char line[sizeof s->warnings[0]];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line, sizeof line, fmt, ap);
    va_end(ap);
    for (char *p = line; *p; ++p)
        if (*p == '\n' || *p == '\r') *p = ' ';
    if (s->message) s->message(s->message_user, HZ_MESSAGE_WARNING, HZ_OK, line);
    if (s->nwarnings >= 8) return;
    memcpy(s->warnings[s->nwarnings], line, sizeof line);
    ++s->nwarnings;
}
