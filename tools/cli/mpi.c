/* mpi: running alone or as one rank of an MPI job: the agreement of every step's outcome among
   the ranks (one message, printed once by rank 0) and `haze render`'s launch. */
#include <signal.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"

/* Prints an agreed message: once, on rank 0. */
int report(const job_ctx *jc, const char *msg) {
    if (jc->rank != 0) return EXIT_ERR;
    int was = captured.on;
    captured.on = 0;
    errorf("%s", msg);
    captured.on = was;
    return EXIT_ERR;
}

/* The end of a step every rank takes: alone, rc as it is (its message already printed); in
   an MPI job, every rank's rc and captured message agreed, and on failure the message of the
   lowest failing rank printed by rank 0. Every rank gets the same result. */
int agree_step(const job_ctx *jc, int rc) {
    if (!jc->mpi) return rc;
    hz_error e;
    memset(&e, 0, sizeof e);
    if (rc) snprintf(e.message, sizeof e.message, "%s", captured.msg[0] ? captured.msg : "failed");
    captured.msg[0] = '\0';
    if (hz_mpi_agree(rc ? HZ_ERR_INVALID : HZ_OK, &e) == HZ_OK) return EXIT_OK;
    return report(jc, e.message);
}

int cmd_render(int argc, char **argv) {
    job_ctx jc = {0, 0, 1};
    /* a FIFO whose reader goes away fails the write (EPIPE, exit 2) instead of killing haze */
    signal(SIGPIPE, SIG_IGN);
    int launched = hz_mpi_launched();
    if (!launched || (!hz_mpi_built() && launched == 1)) return render_main(&jc, argc, argv);
    if (!hz_mpi_built())
        return errorf("render: started as one of %d MPI processes, but this haze was built without MPI "
                      "(configure with -DHAZE_MPI=ON), so each would render the whole frame", launched);
    hz_error err;
    memset(&err, 0, sizeof err);
    if (hz_mpi_init(NULL, NULL, &jc.rank, &jc.nranks, &err) != HZ_OK) return errorf("%s", err.message);
    jc.mpi = 1;
    captured.on = 1;
    int rc = render_main(&jc, argc, argv);
    captured.on = 0;
    hz_mpi_finalize();
    return rc;
}
