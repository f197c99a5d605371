/* messages: the CLI's one-line errors ("haze: ..."; in an MPI job kept for the ranks to agree
   on, mpi.c) and its writes to standard output. */
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"

/* In an MPI job, errors are not printed where they happen: the first one a rank meets in a
   step is kept here, the ranks agree on the step's outcome (agree_step), and rank 0 prints
   the message of the lowest failing rank, once. */
struct cli_captured captured;

/* Prints the one-line error "haze: <message>" and returns the exit status for errors. */
int errorf(const char *fmt, ...) {
    char msg[1400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    /* the contract is one line: a stray newline would break scripts that read it */
    for (char *p = msg; *p; ++p)
        if (*p == '\n' || *p == '\r') *p = ' ';
    if (captured.on) {
        if (!captured.msg[0]) {
            size_t n = strlen(msg) < sizeof captured.msg ? strlen(msg) : sizeof captured.msg - 1;
            memcpy(captured.msg, msg, n);
            captured.msg[n] = '\0';
        }
        return EXIT_ERR;
    }
    fprintf(stderr, "haze: %s\n", msg);
    return EXIT_ERR;
}

/* Writes text to stdout and reports a failed write (a closed pipe, a full disk). */
int print_stdout(const char *text) {
    fputs(text, stdout);
    size_t n = strlen(text);
    if (n == 0 || text[n - 1] != '\n') fputc('\n', stdout);
    if (fflush(stdout) != 0 || ferror(stdout))
        return errorf("cannot write to standard output: %s", strerror(errno));
    return EXIT_OK;
}
