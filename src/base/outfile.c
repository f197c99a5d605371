/* outfile: output files written through a temporary beside their real target, or in place
   for devices and FIFOs (the rules are in outfile.h); also the public hz_output_* calls. */
#include "outfile.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "mem.h"
#include "error.h"

enum { KIND_FILE, KIND_DEVICE, KIND_FIFO };

#define MAX_LINKS 40 /* as the kernel's own limit on a path's symbolic links */

/* The folder part of path ("." for a bare name, "/" for a name at the root); caller frees. */
static char *folder_of(const char *path) {
    const char *slash = strrchr(path, '/');
    if (!slash) return mem_strdup(".");
    size_t n = slash == path ? 1 : (size_t)(slash - path);
    char *d = mem_alloc(n + 1);
    if (d) {
        memcpy(d, path, n);
        d[n] = '\0';
    }
    return d;
}

/* Follows path's symbolic links, one after another, to a name that is not a link (which may
   not exist: a dangling link leads to the name it would create). A relative link is read
   against the folder of the link. *target is owned by the caller; returns 0 or an errno. */
static int follow_links(const char *path, char **target) {
    char *cur = mem_strdup(path);
    if (!cur) return ENOMEM;
    for (int hops = 0;; ++hops) {
        struct stat st;
        if (lstat(cur, &st) != 0 || !S_ISLNK(st.st_mode)) break; /* the end of the chain */
        if (hops >= MAX_LINKS) {
            mem_free(cur);
            return ELOOP;
        }
        char link[4096];
        ssize_t n = readlink(cur, link, sizeof link);
        if (n < 0 || (size_t)n >= sizeof link) {
            int e = n < 0 ? errno : ENAMETOOLONG;
            mem_free(cur);
            return e;
        }
        link[n] = '\0';
        char *next;
        const char *slash = strrchr(cur, '/');
        if (link[0] == '/' || !slash) {
            next = mem_strdup(link);
        } else {
            size_t d = (size_t)(slash - cur) + 1;
            next = mem_alloc(d + (size_t)n + 1);
            if (next) {
                memcpy(next, cur, d);
                memcpy(next + d, link, (size_t)n + 1);
            }
        }
        mem_free(cur);
        if (!next) return ENOMEM;
        cur = next;
    }
    *target = cur;
    return 0;
}

/* Where path leads and how it is written; a refusal says why in *why (a static string or
   strerror's). Returns 0, or an errno with *why set. */
static int resolve(const char *path, char **target, int *kind, const char **why) {
    struct stat st;
    *target = NULL;
    *why = NULL;
    if (stat(path, &st) == 0) {
        if (S_ISREG(st.st_mode)) {
            *kind = KIND_FILE;
        } else if (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode)) {
            /* written in place, through the path as given: /dev/stdout's magic links lead to
               names such as "pipe:[123]" that only the kernel can follow */
            *kind = S_ISCHR(st.st_mode) ? KIND_DEVICE : KIND_FIFO;
            *target = mem_strdup(path);
            return *target ? 0 : ENOMEM;
        } else {
            *why = S_ISDIR(st.st_mode)   ? "it is a directory"
                   : S_ISBLK(st.st_mode) ? "it is a block device (haze writes to files, character devices and FIFOs)"
                   : S_ISSOCK(st.st_mode) ? "it is a socket"
                                          : "it is not a file, a character device or a FIFO";
            return EINVAL;
        }
    } else if (errno == ENOENT) {
        *kind = KIND_FILE; /* a new name, or a dangling link to one */
    } else {
        int e = errno;
        *why = strerror(e);
        return e;
    }
    int e = follow_links(path, target);
    if (e) *why = strerror(e);
    return e;
}

/* Why a file could not be created in target's folder: a missing folder is the usual cause. */
static const char *create_problem(const char *target, int e, char *buf, size_t size) {
    char *dir = folder_of(target);
    struct stat st;
    if (dir && e == ENOENT && stat(dir, &st) != 0) {
        snprintf(buf, size, "the directory '%s' does not exist", dir);
    } else if (dir && e == ENOTDIR) {
        snprintf(buf, size, "'%s' is not a directory", dir);
    } else {
        snprintf(buf, size, "%s", strerror(e));
    }
    mem_free(dir);
    return buf;
}

static void name_of(const char *path, const char *target, char *buf, size_t size) {
    if (target && strcmp(path, target) != 0)
        snprintf(buf, size, "%s (a link to %s)", path, target);
    else
        snprintf(buf, size, "%s", path);
}

const char *outfile_name(const outfile *o, char *buf, size_t size) {
    name_of(o->path, o->target, buf, size);
    return buf;
}

static void release(outfile *o) {
    if (o->fd >= 0) close(o->fd);
    o->fd = -1;
    mem_free(o->target);
    mem_free(o->tmp);
    mem_free(o->buf);
    o->target = o->tmp = NULL;
    o->buf = NULL;
    o->len = o->cap = 0;
}

hz_status outfile_open(outfile *o, const char *path, const char *what, hz_error *err) {
    memset(o, 0, sizeof *o);
    o->fd = -1;
    o->path = path;
    o->what = what;
    char name[2200], buf[1200];
    int kind = KIND_FILE;
    const char *why = NULL;
    int e = resolve(path, &o->target, &kind, &why);
    if (e) {
        hz_status st = e == ENOMEM ? HZ_ERR_NOMEM : HZ_ERR_IO;
        hz_errorf(err, st, "%s: cannot write %s: %s", path, what, why ? why : strerror(e));
        release(o);
        return st;
    }
    if (kind == KIND_FIFO) {
        /* without a reader, opening for writing would wait for one for ever */
        o->fd = open(o->target, O_WRONLY | O_NONBLOCK | O_CLOEXEC);
        if (o->fd < 0) {
            e = errno;
            hz_errorf(err, HZ_ERR_IO, "%s: cannot write %s: %s", path, what,
                      e == ENXIO ? "no process reads the FIFO" : strerror(e));
            release(o);
            return HZ_ERR_IO;
        }
        int flags = fcntl(o->fd, F_GETFL);
        if (flags >= 0) fcntl(o->fd, F_SETFL, flags & ~O_NONBLOCK); /* then wait for the reader */
        return HZ_OK;
    }
    if (kind == KIND_DEVICE) {
        o->fd = open(o->target, O_WRONLY | O_CLOEXEC);
        if (o->fd < 0) {
            e = errno;
            hz_errorf(err, HZ_ERR_IO, "%s: cannot write %s: %s", path, what, strerror(e));
            release(o);
            return HZ_ERR_IO;
        }
        return HZ_OK;
    }
    size_t n = strlen(o->target) + 32;
    if (!(o->tmp = mem_alloc(n))) {
        hz_errorf(err, HZ_ERR_NOMEM, "%s: out of memory writing the %s", path, what);
        release(o);
        return HZ_ERR_NOMEM;
    }
    snprintf(o->tmp, n, "%s.tmp-%ld", o->target, (long)getpid());
    /* O_NOFOLLOW: a link planted at the temporary's name is not followed elsewhere */
    o->fd = open(o->tmp, O_WRONLY | O_CREAT | O_TRUNC | O_NOFOLLOW | O_CLOEXEC, 0666);
    if (o->fd < 0) {
        e = errno;
        name_of(path, o->target, name, sizeof name);
        hz_errorf(err, HZ_ERR_IO, "%s: cannot write %s: %s", name, what, create_problem(o->target, e, buf, sizeof buf));
        mem_free(o->tmp);
        o->tmp = NULL; /* not created: nothing to remove */
        release(o);
        return HZ_ERR_IO;
    }
    /* the file that is replaced keeps its permissions (the umask applies to new files only) */
    struct stat st;
    if (stat(o->target, &st) == 0 && S_ISREG(st.st_mode)) (void)fchmod(o->fd, st.st_mode & 07777);
    return HZ_OK;
}

static int write_all(int fd, const unsigned char *p, size_t n) {
    while (n > 0) {
        ssize_t k = write(fd, p, n);
        if (k < 0 && errno == EINTR) continue;
        if (k <= 0) return k < 0 ? errno : EIO;
        p += k;
        n -= (size_t)k;
    }
    return 0;
}

int outfile_write(outfile *o, const void *data, size_t n) {
    if (o->error) return 0;
    if (o->buf) { /* in place after a seeking write: keep one picture of the file */
        return outfile_pwrite(o, data, n, o->len);
    }
    int e = write_all(o->fd, data, n);
    if (e) o->error = e;
    return e == 0;
}

int outfile_pwrite(outfile *o, const void *data, size_t n, uint64_t offset) {
    if (o->error) return 0;
    if (o->tmp) {
        const unsigned char *p = data;
        while (n > 0) {
            ssize_t k = pwrite(o->fd, p, n, (off_t)offset);
            if (k < 0 && errno == EINTR) continue;
            if (k <= 0) {
                o->error = k < 0 ? errno : EIO;
                return 0;
            }
            p += k;
            n -= (size_t)k;
            offset += (uint64_t)k;
        }
        return 1;
    }
    /* in place: a device or FIFO cannot seek, so the file is kept in memory until commit */
    if (offset > SIZE_MAX - n) {
        o->error = EFBIG;
        return 0;
    }
    size_t end = (size_t)offset + n;
    if (end > o->cap) {
        size_t cap = o->cap ? o->cap : 65536;
        while (cap < end) cap = cap > SIZE_MAX / 2 ? end : cap * 2;
        unsigned char *b = mem_realloc(o->buf, cap);
        if (!b) {
            o->error = ENOMEM;
            return 0;
        }
        o->buf = b;
        o->cap = cap;
    }
    if ((size_t)offset > o->len) memset(o->buf + o->len, 0, (size_t)offset - o->len);
    memcpy(o->buf + offset, data, n);
    if (end > o->len) o->len = end;
    return 1;
}

hz_status outfile_commit(outfile *o, hz_error *err) {
    char name[2200];
    outfile_name(o, name, sizeof name);
    int e = o->error;
    if (!e && o->buf) e = write_all(o->fd, o->buf, o->len);
    /* close reports what delayed allocation held back (a full disk, a quota) */
    if (close(o->fd) != 0 && !e) e = errno;
    o->fd = -1;
    if (!e && o->tmp && rename(o->tmp, o->target) != 0) e = errno;
    if (e) {
        if (o->tmp) unlink(o->tmp);
        hz_status st = e == ENOMEM ? HZ_ERR_NOMEM : HZ_ERR_IO;
        hz_errorf(err, st, "%s: cannot write %s: %s", name, o->what, strerror(e));
        release(o);
        return st;
    }
    release(o);
    return HZ_OK;
}

void outfile_abort(outfile *o) {
    if (o->fd >= 0) close(o->fd);
    o->fd = -1;
    if (o->tmp) unlink(o->tmp);
    release(o);
}

/* ---------------------------------------------------------------- public */

hz_status hz_output_check(const char *path, const char *what, int *is_file, hz_error *err) {
    char *target = NULL, name[2200], buf[1200];
    int kind = KIND_FILE;
    const char *why = NULL;
    if (is_file) *is_file = 0;
    int e = resolve(path, &target, &kind, &why);
    if (e) {
        hz_errorf(err, e == ENOMEM ? HZ_ERR_NOMEM : HZ_ERR_IO, "cannot write %s %s: %s", what, path,
                  why ? why : strerror(e));
        return e == ENOMEM ? HZ_ERR_NOMEM : HZ_ERR_IO;
    }
    name_of(path, target, name, sizeof name);
    hz_status st = HZ_OK;
    if (kind == KIND_FILE) {
        /* the temporary is made in the target's folder, so that folder must take new files */
        char *dir = folder_of(target);
        struct stat sb;
        if (!dir) {
            hz_errorf(err, HZ_ERR_NOMEM, "cannot write %s %s: out of memory", what, path);
            st = HZ_ERR_NOMEM;
        } else if (stat(dir, &sb) != 0 || !S_ISDIR(sb.st_mode)) {
            int missing = stat(dir, &sb) != 0;
            hz_errorf(err, HZ_ERR_IO, "cannot write %s %s: %s", what, name,
                      create_problem(target, missing ? ENOENT : ENOTDIR, buf, sizeof buf));
            st = HZ_ERR_IO;
        } else if (access(dir, W_OK | X_OK) != 0) {
            hz_errorf(err, HZ_ERR_IO, "cannot write %s %s: folder %s: %s", what, name, dir, strerror(errno));
            st = HZ_ERR_IO;
        }
        mem_free(dir);
    } else if (access(target, W_OK) != 0) {
        hz_errorf(err, HZ_ERR_IO, "cannot write %s %s: %s", what, path, strerror(errno));
        st = HZ_ERR_IO;
    }
    if (st == HZ_OK && is_file) *is_file = kind == KIND_FILE;
    mem_free(target);
    return st;
}

hz_status hz_write_file(const char *path, const char *what, const void *data, size_t n, hz_error *err) {
    outfile o;
    hz_status st = outfile_open(&o, path, what, err);
    if (st != HZ_OK) return st;
    outfile_write(&o, data, n);
    return outfile_commit(&o, err);
}

hz_status hz_output_remove(const char *path, hz_error *err) {
    char *target = NULL;
    int kind = KIND_FILE;
    const char *why = NULL;
    struct stat st;
    if (resolve(path, &target, &kind, &why) != 0 || kind != KIND_FILE) {
        mem_free(target);
        return HZ_OK; /* a device, a FIFO, a folder: never removed */
    }
    hz_status rc = HZ_OK;
    if (lstat(target, &st) == 0 && S_ISREG(st.st_mode) && unlink(target) != 0) {
        hz_errorf(err, HZ_ERR_IO, "%s: cannot remove: %s", path, strerror(errno));
        rc = HZ_ERR_IO;
    }
    mem_free(target);
    return rc;
}
