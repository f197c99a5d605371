/* outfile: how every file haze writes (the EXR, the PNG, a checkpoint, the statistics) gets
   to disk, so that a path that is not a plain file is neither clobbered nor half-written.

   - A symbolic link, a chain of them or a dangling one, is followed to its final target; the
     link stays, and the target gets the file.
   - A regular file, or a name not taken yet, is written to a temporary beside the target
     (TARGET.tmp-PID) that is renamed onto it once complete: the target holds the old file or
     the whole new one, never part of one; it keeps its permission bits.
   - A character device (/dev/null to discard the image, /dev/stdout) or a FIFO that a process
     reads is written in place, in one pass, and never removed; a write error there (ENOSPC from
     /dev/full, EPIPE from a reader that went away) fails the call.
   - A directory, a block device, a socket, or a FIFO that no process reads is refused with a
     one-line error: nothing is written. */
#ifndef HZ_OUTFILE_H
#define HZ_OUTFILE_H

#include <stddef.h>
#include <stdint.h>

#include "haze/haze.h"

typedef struct outfile {
    const char *path;   /* as the caller gave it, for messages (not owned) */
    const char *what;   /* what is written, for messages: "EXR", "PNG", "checkpoint", ... */
    char *target;       /* path with its links followed: the file written (owned) */
    char *tmp;          /* the temporary beside target (owned); NULL: written in place */
    int fd;             /* the open file, -1 when closed */
    int error;          /* errno of the first failed write; 0 while none failed */
    unsigned char *buf; /* in place: what outfile_pwrite wrote, sent at commit (owned) */
    size_t len, cap;    /* bytes of buf in use and allocated */
} outfile;

/* Opens path for writing by the rules above; on failure nothing is left and err says why. */
hz_status outfile_open(outfile *o, const char *path, const char *what, hz_error *err);
/* Appends n bytes; 1 on success, else 0 with o->error set (later writes then do nothing). */
int outfile_write(outfile *o, const void *data, size_t n);
/* Writes n bytes at offset, for writers that seek (OpenEXRCore): straight into the temporary,
   or, in place, into memory sent at commit. 1 on success, else 0 with o->error set. */
int outfile_pwrite(outfile *o, const void *data, size_t n, uint64_t offset);
/* Finishes the file: closes it and renames the temporary onto the target. Fails, removing
   the temporary, when any write failed. Frees o either way. */
hz_status outfile_commit(outfile *o, hz_error *err);
/* Gives up: closes and removes the temporary; the target is untouched. Frees o. */
void outfile_abort(outfile *o);
/* The message part naming o's file: the path, and where it leads when that differs. */
const char *outfile_name(const outfile *o, char *buf, size_t size);

#endif
