/* context: hz_context, what a caller's use of haze shares: the memory account and its limit,
   the stop request, the default thread count, the message callback and the last error. The
   default context serves the entry points that take none (hz_scene_load, hz_request_stop,
   hz_set_memory_limit, ...). */
#ifndef HZ_CONTEXT_H
#define HZ_CONTEXT_H

#include <pthread.h>
#include <stdatomic.h>
#include "haze/haze.h"
#include "mem.h"

struct hz_context {
    mem_account *acct;         /* its memory account (the default context: mem.c's default
                                  account); accounts outlive their contexts (context.c) */
    atomic_int stop;           /* hz_context_request_stop: set from signal handlers too */
    atomic_int refs;           /* the caller's reference plus one per scene made on it */
    int threads;               /* what a scene's threads 0 means; 0 = all cores */
    hz_message_fn message;     /* warnings and errors of calls on the context, or NULL */
    void *message_user;
    pthread_mutex_t lock;      /* last_error */
    hz_error last_error;       /* of the last failing call on the context (code HZ_OK: none) */
    int is_default;
};

hz_context *ctx_default(void);
/* c itself, or the default context when c is NULL. */
hz_context *ctx_or_default(hz_context *c);
/* The memory account of c (NULL: the default context's). */
mem_account *ctx_mem(hz_context *c);
void ctx_retain(hz_context *c);
void ctx_release(hz_context *c);

/* A failed call on c: keeps err as the last error and passes it to the message callback.
   HZ_OK does nothing. Returns st. */
hz_status ctx_fail(hz_context *c, hz_status st, const hz_error *err);
/* The same with a message formatted here (one line, as hz_errorf makes it), also into err
   (may be NULL: the setters have none). */
hz_status ctx_failf(hz_context *c, hz_error *err, hz_status st, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
/* A warning on c: to the message callback, if any. */
void ctx_warn(hz_context *c, const char *message);

/* API entry points run on the context of their scene: the allocations they make, and those
   of the threads they start, count against its account. ENTER saves the thread's previous
   account and LEAVE restores it (a progress callback may call into another context). */
#define CTX_ENTER(c) mem_account *ctx_prev_ = mem_enter(ctx_mem(c))
#define CTX_LEAVE() mem_enter(ctx_prev_)

/* Checks a caller's struct size field: HZ_OK, or HZ_ERR_INVALID with "what.size is N,
   expected M (...)" in err. */
hz_status ctx_check_size(const char *what, size_t got, size_t want, hz_error *err);

#endif
