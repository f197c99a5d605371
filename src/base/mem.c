/* mem: counting allocator with per-account counts, an optional limit per account and a
   fail-on-demand hook (see mem.h). */
#include "mem.h"
#include <unistd.h>
#include "haze/haze.h"
#include <malloc.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* Every block is TRAILER bytes longer than asked for, and its last TRAILER usable bytes (past
   what the caller may touch) say which account paid and how much: the caller's pointer is
   malloc's own, so a block given to free() by a caller that got it from haze (exrio_read's
   pixels) still frees, as before accounts, only without giving its bytes back. The count is of
   the bytes asked of malloc, not of its usable size, which can differ by a few bytes with the
   heap's state (realloc in place): so a context's count is exact, the same for the same work.
   A magic number tells a trailer of ours from a block that was never counted (a bug the tests
   look for). memcpy: the trailer's place need not be aligned (under a sanitizer the usable size
   is exactly what was asked). */
#define TRAILER 24
static const uint64_t MAGIC = 0x687a6d656d316d31ull; /* "hzmem1m1" */
typedef struct trailer {
    mem_account *acct; /* the account that paid */
    uint64_t bytes;    /* what it paid: the size asked of malloc */
    uint64_t magic;
} trailer;
_Static_assert(sizeof(trailer) <= TRAILER, "the block trailer must fit");

struct mem_account {
    atomic_llong in_use;        /* bytes held (signed: a stray mem_free must not wrap it) */
    atomic_llong peak;          /* largest in_use seen */
    atomic_size_t limit;        /* bytes; 0 = none */
    atomic_size_t last_refused; /* size of the last request the limit refused; 0 = none */
    struct mem_account *next;   /* retired accounts (mem_account_retire) */
};

static mem_account default_account;
static pthread_mutex_t pool_lock = PTHREAD_MUTEX_INITIALIZER;
static mem_account *pool; /* retired accounts, reachable (never freed: see mem.h) */
static _Thread_local mem_account *current; /* NULL: the default account */

static atomic_long fail_countdown; /* > 0: allocations left until one fails */
static atomic_long requests;       /* allocations asked for, for the failing-allocator sweep */

mem_account *mem_default_account(void) { return &default_account; }

mem_account *mem_account_new(size_t limit) {
    pthread_mutex_lock(&pool_lock);
    mem_account **p = &pool;
    while (*p && atomic_load(&(*p)->in_use) != 0) p = &(*p)->next;
    mem_account *a = *p;
    if (a) *p = a->next;
    pthread_mutex_unlock(&pool_lock);
    if (!a) a = calloc(1, sizeof *a); /* outside every account: it is one */
    if (!a) return NULL;
    a->next = NULL;
    atomic_store(&a->in_use, 0);
    atomic_store(&a->peak, 0);
    atomic_store(&a->last_refused, 0);
    atomic_store(&a->limit, limit);
    return a;
}

void mem_account_retire(mem_account *a) {
    if (!a || a == &default_account) return;
    atomic_store(&a->limit, 0); /* what it still holds may be given back, never asked again */
    pthread_mutex_lock(&pool_lock);
    a->next = pool;
    pool = a;
    pthread_mutex_unlock(&pool_lock);
}

void mem_account_set_limit(mem_account *a, size_t bytes) { atomic_store(&a->limit, bytes); }
size_t mem_account_limit(const mem_account *a) { return atomic_load(&((mem_account *)a)->limit); }
mem_account *mem_current(void) { return current ? current : &default_account; }

mem_account *mem_enter(mem_account *a) {
    mem_account *prev = current;
    current = a == &default_account ? NULL : a;
    return prev;
}

typedef struct start {
    void *(*fn)(void *);
    void *arg;
    mem_account *acct;
} start;

static void *trampoline(void *p) {
    start st = *(start *)p;
    free(p);
    current = st.acct;
    return st.fn(st.arg);
}

int mem_thread_create(pthread_t *thread, void *(*fn)(void *), void *arg) {
    start *st = malloc(sizeof *st); /* the thread's own, not haze's data: not counted */
    if (!st) return -1;
    st->fn = fn;
    st->arg = arg;
    st->acct = current;
    int rc = pthread_create(thread, NULL, trampoline, st);
    if (rc != 0) free(st);
    return rc;
}

static int should_fail(mem_account *a, size_t n) {
    atomic_fetch_add(&requests, 1);
    long c = atomic_load(&fail_countdown);
    if (c > 0 && atomic_fetch_sub(&fail_countdown, 1) == 1) {
        atomic_store(&a->last_refused, 0);
        return 1;
    }
    size_t lim = atomic_load(&a->limit);
    long long used = atomic_load(&a->in_use);
    if (lim && (used > 0 ? (size_t)used : 0) + n > lim) {
        atomic_store(&a->last_refused, n);
        return 1;
    }
    return 0;
}

static void count_add(mem_account *a, size_t n) {
    long long now = atomic_fetch_add(&a->in_use, (long long)n) + (long long)n;
    long long p = atomic_load(&a->peak);
    while (now > p && !atomic_compare_exchange_weak(&a->peak, &p, now)) {}
}

static void count_sub(mem_account *a, size_t n) { atomic_fetch_sub(&a->in_use, (long long)n); }

/* Marks the block p, asked of malloc as `bytes`, as paid by a, and counts it. */
static void *adopt(mem_account *a, void *p, size_t bytes) {
    size_t u = malloc_usable_size(p);
    trailer t = {a, bytes, MAGIC};
    memcpy((char *)p + u - TRAILER, &t, sizeof t);
    count_add(a, bytes);
    return p;
}

/* p's trailer; 0 when p is not a counted block. */
static int trailer_of(void *p, size_t u, trailer *t) {
    if (u < TRAILER) return 0;
    memcpy(t, (char *)p + u - TRAILER, sizeof *t);
    return t->magic == MAGIC;
}

void *mem_alloc(size_t n) {
    mem_account *a = mem_current();
    if (should_fail(a, n) || n > SIZE_MAX - TRAILER) return NULL;
    void *p = malloc(n + TRAILER);
    return p ? adopt(a, p, n + TRAILER) : NULL;
}

void *mem_calloc(size_t count, size_t size) {
    mem_account *a = mem_current();
    if (size && count > (size_t)-1 / size) return NULL;
    size_t n = count * size;
    if (should_fail(a, n) || n > SIZE_MAX - TRAILER) return NULL;
    void *p = calloc(1, n + TRAILER);
    return p ? adopt(a, p, n + TRAILER) : NULL;
}

void *mem_realloc(void *p, size_t n) {
    if (!p) return mem_alloc(n);
    size_t old = malloc_usable_size(p);
    trailer t;
    if (!trailer_of(p, old, &t)) { /* never counted (a bug): counted from now on, on the current account */
        t.acct = mem_current();
        t.bytes = old;
    }
    mem_account *a = t.acct;
    size_t had = t.bytes >= TRAILER ? (size_t)t.bytes - TRAILER : 0;
    if (n > SIZE_MAX - TRAILER || (n > had && should_fail(a, n - had))) return NULL;
    void *q = realloc(p, n + TRAILER);
    if (!q) return NULL;
    count_sub(a, (size_t)t.bytes);
    return adopt(a, q, n + TRAILER);
}

void *mem_alloc_aligned(size_t alignment, size_t n) {
    mem_account *a = mem_current();
    if (should_fail(a, n) || n > SIZE_MAX - TRAILER) return NULL;
    void *p = NULL;
    if (posix_memalign(&p, alignment, n + TRAILER) != 0) return NULL;
    return adopt(a, p, n + TRAILER);
}

void mem_free(void *p) {
    if (!p) return;
    size_t u = malloc_usable_size(p);
    trailer t;
    if (trailer_of(p, u, &t)) {
        static const trailer none = {NULL, 0, 0};
        memcpy((char *)p + u - TRAILER, &none, sizeof none); /* a stale trailer must not match again */
        count_sub(t.acct, (size_t)t.bytes);
    } else {
        count_sub(mem_current(), u); /* never counted (a bug): the count goes below what it should be */
    }
    free(p);
}

char *mem_strdup(const char *s) {
    size_t n = strlen(s) + 1;
    char *d = mem_alloc(n);
    if (d) memcpy(d, s, n);
    return d;
}

int mem_reserve(size_t n) {
    mem_account *a = mem_current();
    if (should_fail(a, n)) return 0;
    count_add(a, n);
    return 1;
}

void mem_release(size_t n) { count_sub(mem_current(), n); }
void mem_release_to(mem_account *a, size_t n) { count_sub(a, n); }

size_t mem_account_in_use(const mem_account *a) {
    long long u = atomic_load(&((mem_account *)a)->in_use);
    return u > 0 ? (size_t)u : 0;
}
size_t mem_account_peak(const mem_account *a) { return (size_t)atomic_load(&((mem_account *)a)->peak); }

size_t mem_in_use(void) { return mem_account_in_use(mem_current()); }
long long mem_balance(void) { return atomic_load(&mem_current()->in_use); }
size_t mem_peak(void) { return mem_account_peak(mem_current()); }
void mem_set_limit(size_t bytes) { atomic_store(&mem_current()->limit, bytes); }
size_t mem_limit(void) { return atomic_load(&mem_current()->limit); }
size_t mem_last_refused(void) { return atomic_load(&mem_current()->last_refused); }
void mem_clear_refused(void) { atomic_store(&mem_current()->last_refused, 0); }
void mem_fail_after(long n) { atomic_store(&fail_countdown, n > 0 ? n : 0); }
long mem_fail_pending(void) { return atomic_load(&fail_countdown); }
long mem_requests(void) { return atomic_load(&requests); }

size_t hz_physical_memory(void) {
    long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGESIZE);
    return pages > 0 && size > 0 ? (size_t)pages * (size_t)size : 0;
}
