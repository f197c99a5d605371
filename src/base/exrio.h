/* exrio: OpenEXR files through OpenEXRCore without printing: reading float channels back
   (environment maps, tests), checking that a file decodes, a render's progress from its
   haze attributes, and the output options (pixel type, compression) of render.exr. */
#ifndef HZ_EXRIO_H
#define HZ_EXRIO_H

#include "haze/haze.h"

/* Output options of the EXR (render.exr). Zero is the default: float, ZIP. */
enum { EXRIO_FLOAT = 0, EXRIO_HALF = 1 };
enum {
    EXRIO_ZIP = 0, EXRIO_NONE, EXRIO_RLE, EXRIO_ZIPS, EXRIO_PIZ, EXRIO_PXR24, EXRIO_B44, EXRIO_B44A,
    EXRIO_DWAA, EXRIO_DWAB, EXRIO_COMPRESSIONS
};
/* Its names, in the order of the enum ("zip", "none", ...). */
extern const char *const exrio_compression_names[EXRIO_COMPRESSIONS];
/* Whether the OpenEXRCore haze runs with writes that compression (DWA came in 3.1.10); else
   0 with the library's version in version[32]. */
int exrio_compression_available(int compression, char version[32]);

/* Reads back an EXR's channels (for tests and environment maps): allocates *pixels as
   width·height·nchannels floats in the order of names[]; missing channels are an error. */
hz_status exrio_read(const char *path, const char *const *names, int nnames, int *width,
                         int *height, float **pixels, hz_error *err);
/* HZ_OK when path is a regular file holding an EXR image with channels R, G and B whose every
   chunk of every channel (A and AOV layers too, where present) decodes; else why not. */
hz_status exrio_check(const char *path, hz_error *err);
/* What an EXR's haze attributes say of its render: spp reached and asked for (-1 when not
   recorded) and whether it is complete (1 when not recorded). */
hz_status exrio_progress(const char *path, int *spp, int *spp_target, int *complete, hz_error *err);


/* For writers that include <openexr.h> first (image_io.c): a context initializer whose
   error handler keeps the first message of the call instead of printing it, and that
   message (or the library's text for rv). */
#ifdef EXR_DEFAULT_CONTEXT_INITIALIZER
exr_context_initializer_t exrio_context_init(void);
const char *exrio_problem(exr_result_t rv);
#endif

#endif
