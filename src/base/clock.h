/* clock: the monotonic seconds every timing of the library (builds, renders, time limits)
   is measured in. */
#ifndef HAZE_CLOCK_H
#define HAZE_CLOCK_H

#include <time.h>

static inline double now_seconds(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

#endif
