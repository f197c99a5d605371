/* mem: the library's allocator. Every allocation of haze's own data goes through here so that
   one count of the bytes in use serves --memory-limit (a scene too big fails before rendering
   with a message, instead of the machine swapping or the kernel killing the job) and tests can
   make the n-th allocation fail to prove that every error path returns cleanly.

   The bytes are counted per account (one per hz_context, context.c): the thread's current
   account, which every API entry sets (mem_enter) and every thread the library starts
   inherits (mem_thread_create), pays for an allocation, and the block remembers it in a
   trailer at its end, so that mem_free gives the bytes back to the account that paid, whichever
   thread frees. A thread that never entered one counts on the default account. Blocks are
   malloc's own pointers: free() still frees them (uncounted, as before accounts). */
#ifndef HAZE_MEM_H
#define HAZE_MEM_H

#include <pthread.h>
#include <stddef.h>

/* One account: bytes in use, peak and limit, and the last refusal for the error message
   (mem.c; opaque, so that C++ (openvdb.cpp) can include this header). */
typedef struct mem_account mem_account;

/* The account of the default context (the legacy hz_set_memory_limit and friends). */
mem_account *mem_default_account(void);
/* A new account with a limit (0: none), or NULL out of memory. Accounts are never freed: a
   block freed after its context went (a grid another context's scene still held, a file a
   concurrent load kept open) gives its bytes back to its account, which must be there.
   mem_account_retire puts one aside, to be given anew once it holds nothing. */
mem_account *mem_account_new(size_t limit);
void mem_account_retire(mem_account *a);
void mem_account_set_limit(mem_account *a, size_t bytes);
size_t mem_account_limit(const mem_account *a);
/* Makes a (NULL: the default) the calling thread's current account; returns the previous
   one (NULL when it was the default), for the caller to restore. */
mem_account *mem_enter(mem_account *a);
/* The calling thread's current account (never NULL). */
mem_account *mem_current(void);
/* pthread_create with default attributes whose thread starts on the caller's current account. */
int mem_thread_create(pthread_t *thread, void *(*fn)(void *), void *arg);

void *mem_alloc(size_t n);
void *mem_calloc(size_t count, size_t size);
void *mem_realloc(void *p, size_t n); /* on failure p is untouched, as with realloc */
/* alignment: a power of two, a multiple of sizeof(void *); freed with mem_free */
void *mem_alloc_aligned(size_t alignment, size_t n);
void mem_free(void *p);
char *mem_strdup(const char *s);

/* Bytes held that were not allocated here (memory-mapped grid files) but count against the
   current account's limit; mem_reserve fails (returns 0) when they would pass it.
   mem_release gives them back to the current account: release on the account that
   reserved (the API entry points see to it: a scene's calls run on its context), or name it
   with mem_release_to. */
int mem_reserve(size_t n);
void mem_release(size_t n);
/* The same to a given account (the one that reserved, remembered by the holder). */
void mem_release_to(mem_account *a, size_t n);

/* The current account's figures. */
size_t mem_in_use(void);
/* The raw count behind mem_in_use, which may go below 0 when memory that was never counted is
   given to mem_free (a bug the tests look for): mem_in_use reads 0 then. */
long long mem_balance(void);
size_t mem_peak(void);
void mem_set_limit(size_t bytes); /* 0 = none */
size_t mem_limit(void);

/* After a failure: the size of the last request refused because of the limit (0 if the last
   refusal was a real out-of-memory). hz_errorf appends it to out-of-memory messages. */
size_t mem_last_refused(void);
void mem_clear_refused(void);

/* An account's figures, whichever is current. */
size_t mem_account_in_use(const mem_account *a);
size_t mem_account_peak(const mem_account *a);

/* Test hook: the n-th allocation from now fails (n >= 1); 0 turns failing off.
   mem_fail_pending: allocations left before it (0 once it has failed one, or when off).
   Process-wide, for every account: it exists for tests only. */
void mem_fail_after(long n);
long mem_fail_pending(void);
/* Allocations asked for since the start (counted whether or not they succeed). */
long mem_requests(void);

#endif
