/* signals: SIGINT and SIGTERM stop a render cleanly (the library's stop request); a second
   one kills as usual. */
#include <signal.h>
#include <string.h>

#include "cli.h"

/* The signal that stopped the render (0: none); set by on_stop_signal. */
volatile sig_atomic_t stop_signal;

static void on_stop_signal(int sig) {
    stop_signal = sig;
    hz_request_stop(); /* an atomic store: safe in a handler */
}

/* SIGINT and SIGTERM stop the render cleanly; a second one kills as usual (SA_RESETHAND). */
void catch_stop_signals(void) {
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}
