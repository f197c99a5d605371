/* error: status names and the formatted one-line error messages of the library. */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include "error.h"
#include "mem.h"

const char *hz_status_name(hz_status s) {
    switch (s) {
    case HZ_OK: return "ok";
    case HZ_ERR_PARSE: return "parse error";
    case HZ_ERR_INVALID: return "invalid scene";
    case HZ_ERR_IO: return "i/o error";
    case HZ_ERR_NOMEM: return "out of memory";
    case HZ_ERR_UNSUPPORTED: return "not supported yet";
    case HZ_ERR_INTERNAL: return "internal error";
    }
    return "unknown status";
}

void hz_errorf(hz_error *err, hz_status code, const char *fmt, ...) {
    if (!err) return;
    err->code = code;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err->message, sizeof err->message, fmt, ap);
    va_end(ap);
    size_t refused = mem_last_refused();
    if (code == HZ_ERR_NOMEM && refused) {
        /* the allocation failed because of the memory limit: say how much it wanted */
        size_t n = strlen(err->message);
        const double mib = 1024.0 * 1024.0;
        snprintf(err->message + n, sizeof err->message - n,
                 ": %.1f MiB more would pass the memory limit of %.1f MiB (%.1f MiB in use); raise --memory-limit",
                 (double)refused / mib, (double)mem_limit() / mib, (double)mem_in_use() / mib);
        mem_clear_refused();
    }
    /* one line: a newline inside a message would break the contract */
    for (char *p = err->message; *p; ++p)
        if (*p == '\n' || *p == '\r') *p = ' ';
}

const char *hz_version(void) { return HZ_VERSION_STRING; }
