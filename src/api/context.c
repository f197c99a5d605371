/* context: contexts (hz_context_*), the default context and the entry points that act on it
   (stop requests, memory limit and counts), the last error and the message callback. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "context.h"
#include "scene.h"

static hz_context default_ctx = {
    .lock = PTHREAD_MUTEX_INITIALIZER,
    .is_default = 1,
};

hz_context *ctx_default(void) { return &default_ctx; }

mem_account *ctx_mem(hz_context *c) {
    c = ctx_or_default(c);
    return c->is_default ? mem_default_account() : c->acct;
}

hz_context *ctx_or_default(hz_context *c) { return c ? c : ctx_default(); }

void ctx_retain(hz_context *c) {
    if (c && !c->is_default) atomic_fetch_add(&c->refs, 1);
}

void ctx_release(hz_context *c) {
    if (!c || c->is_default) return;
    if (atomic_fetch_sub(&c->refs, 1) != 1) return;
    mem_account_retire(c->acct);
    pthread_mutex_destroy(&c->lock);
    free(c);
}

static void keep_error(hz_context *c, const hz_error *err) {
    pthread_mutex_lock(&c->lock);
    c->last_error = *err;
    pthread_mutex_unlock(&c->lock);
    if (c->message) c->message(c->message_user, HZ_MESSAGE_ERROR, err->code, err->message);
}

hz_status ctx_fail(hz_context *c, hz_status st, const hz_error *err) {
    if (st == HZ_OK) return st;
    c = ctx_or_default(c);
    hz_error e;
    if (err) {
        e = *err;
        e.code = st;
    } else {
        hz_errorf(&e, st, "%s", hz_status_name(st));
    }
    keep_error(c, &e);
    return st;
}

hz_status ctx_failf(hz_context *c, hz_error *err, hz_status st, const char *fmt, ...) {
    char msg[sizeof ((hz_error *)0)->message];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    hz_error e;
    if (!err) err = &e;
    hz_errorf(err, st, "%s", msg);
    return ctx_fail(c, st, err);
}

void ctx_warn(hz_context *c, const char *message) {
    c = ctx_or_default(c);
    if (c->message) c->message(c->message_user, HZ_MESSAGE_WARNING, HZ_OK, message);
}

hz_status ctx_check_size(const char *what, size_t got, size_t want, hz_error *err) {
    if (got == want) return HZ_OK;
    hz_errorf(err, HZ_ERR_INVALID,
              "%s.size is %zu, expected %zu: set it to sizeof(%s) (the caller and the library were built from "
              "different haze.h)",
              what, got, want, what);
    if (got == 0) hz_errorf(err, HZ_ERR_INVALID, "%s.size is 0: set it to sizeof(%s), or use its _init function", what, what);
    return HZ_ERR_INVALID;
}

/* ---------------------------------------------------------------- public */

void hz_context_desc_init(hz_context_desc *d) {
    memset(d, 0, sizeof *d);
    d->size = sizeof *d;
}

hz_status hz_context_new(const hz_context_desc *d, hz_context **out, hz_error *err) {
    if (!out) {
        hz_errorf(err, HZ_ERR_INVALID, "hz_context_new: out is NULL");
        return HZ_ERR_INVALID;
    }
    *out = NULL;
    hz_context_desc def;
    if (!d) {
        hz_context_desc_init(&def);
        d = &def;
    }
    hz_status st = ctx_check_size("hz_context_desc", d->size, sizeof *d, err);
    if (st != HZ_OK) return st;
    if (d->threads < 0 || d->threads > 4096) {
        hz_errorf(err, HZ_ERR_INVALID, "hz_context_desc.threads: must be in [0, 4096] (0 = all cores), got %d",
                  d->threads);
        return HZ_ERR_INVALID;
    }
    hz_context *c = calloc(1, sizeof *c); /* outside every account: it holds them */
    if (c) c->acct = mem_account_new(d->memory_limit);
    if (!c || !c->acct) {
        free(c);
        hz_errorf(err, HZ_ERR_NOMEM, "hz_context_new: out of memory");
        return HZ_ERR_NOMEM;
    }
    atomic_init(&c->stop, 0);
    atomic_init(&c->refs, 1);
    c->threads = d->threads;
    c->message = d->message;
    c->message_user = d->message_user;
    pthread_mutex_init(&c->lock, NULL);
    *out = c;
    return HZ_OK;
}

void hz_context_release(hz_context *c) { ctx_release(c); }
hz_context *hz_context_default(void) { return ctx_default(); }

void hz_context_request_stop(hz_context *c) { atomic_store(&ctx_or_default(c)->stop, 1); }
void hz_context_clear_stop(hz_context *c) { atomic_store(&ctx_or_default(c)->stop, 0); }
int hz_context_stop_requested(const hz_context *c) {
    return atomic_load(&ctx_or_default((hz_context *)c)->stop);
}

void hz_context_set_memory_limit(hz_context *c, size_t bytes) { mem_account_set_limit(ctx_mem(c), bytes); }
size_t hz_context_memory_limit(const hz_context *c) { return mem_account_limit(ctx_mem((hz_context *)c)); }
size_t hz_context_memory_in_use(const hz_context *c) { return mem_account_in_use(ctx_mem((hz_context *)c)); }
size_t hz_context_memory_peak(const hz_context *c) { return mem_account_peak(ctx_mem((hz_context *)c)); }

hz_status hz_context_last_error(const hz_context *cc, hz_error *out) {
    hz_context *c = ctx_or_default((hz_context *)cc);
    pthread_mutex_lock(&c->lock);
    *out = c->last_error;
    pthread_mutex_unlock(&c->lock);
    return out->code;
}

void hz_context_clear_error(hz_context *cc) {
    hz_context *c = ctx_or_default(cc);
    pthread_mutex_lock(&c->lock);
    memset(&c->last_error, 0, sizeof c->last_error);
    pthread_mutex_unlock(&c->lock);
}

/* The entry points of the first API, on the default context. hz_request_stop only stores an
   atomic flag, so a signal handler may call it. */
void hz_request_stop(void) { hz_context_request_stop(NULL); }
void hz_clear_stop(void) { hz_context_clear_stop(NULL); }
int hz_stop_was_requested(void) { return hz_context_stop_requested(NULL); }
void hz_set_memory_limit(size_t bytes) { hz_context_set_memory_limit(NULL, bytes); }
size_t hz_memory_limit(void) { return hz_context_memory_limit(NULL); }
size_t hz_memory_in_use(void) { return hz_context_memory_in_use(NULL); }
size_t hz_memory_peak(void) { return hz_context_memory_peak(NULL); }
