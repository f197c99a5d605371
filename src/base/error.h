/* error: the library's one-line error messages (hz_errorf into an hz_error); hz_status_name and
   hz_version, defined beside it, are public (haze.h). */
#ifndef HZ_ERROR_H
#define HZ_ERROR_H

#include "haze/haze.h"

/* Formats err->message as "file: place: message". */
void hz_errorf(hz_error *err, hz_status code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

#endif
