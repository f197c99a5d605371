/* cli: what the files of the haze command line (tools/cli/) share: exit statuses, option
   limits, the parsed render arguments, the progress display, the frame and job contexts, and
   each file's functions that the others call. */
#ifndef HAZE_CLI_H
#define HAZE_CLI_H

#include <limits.h>
#include <pthread.h>
#include <signal.h>
#include <stddef.h>
#include <stdint.h>

#include "haze/haze.h"

/* Exit statuses: 0 success; 2 bad input, bad options or any other failure; 3 stopped by
   --time-limit; 128 + N stopped by signal N (SIGINT 130, SIGTERM 143). A stopped render
   leaves a valid EXR of the samples done and a checkpoint to resume from. */
#define EXIT_OK 0
#define EXIT_ERR 2
#define EXIT_TIME_LIMIT 3

/* Option limits: generous, but small enough that no product of them overflows an int64. */
#define MAX_SPP INT_MAX
#define MAX_THREADS 4096
#define MAX_SIDE 65536

enum { PROGRESS_OFF = 0, PROGRESS_BAR, PROGRESS_LINES };

/* The state of the progress display. The library may call back from any worker thread,
   so every callback takes the lock. */
typedef struct progress {
    pthread_mutex_t lock;
    int mode;          /* PROGRESS_* */
    int drawn;         /* at least one bar drawn */
    int bar_open;      /* a bar is on screen without its newline */
    double start;      /* monotonic clock at the start of the render, seconds */
    double last_draw;  /* monotonic clock at the last bar drawn, seconds */
    int last_pct;      /* percent of the last bar drawn */
    int next_decile;   /* lines mode: the next multiple of 10% to report */
    uint64_t last_done;
    /* --preview: the film rewritten as OUT.exr (haze:complete 0) and OUT.preview.png */
    double preview_every;    /* seconds between previews; 0: none */
    double preview_last;     /* monotonic clock at the last one (the render's start at first) */
    uint64_t preview_done;   /* samples done at the last one */
    const hz_scene *scene;
    const char *exr, *preview_png;
    int previews;            /* previews written */
    int preview_failed;      /* a preview failed (warned once; no more are tried) */
} progress;

typedef struct render_args {
    const char *scene; /* the scene, or with --frames its pattern */
    const char *stats;
    const char *resume;     /* --resume CHECKPOINT */
    const char *checkpoint; /* --checkpoint PATH (default: OUT.exr.ckpt, or the resumed one) */
    double time_limit;      /* --time-limit seconds, 0 = none */
    double preview;         /* --preview seconds, 0 = none */
    int memory_limit_set;   /* --memory-limit given */
    size_t memory_limit;    /* its bytes (0 = none) */
    int png, quiet;
    int frames;        /* --frames given */
    int first, last;   /* its range, inclusive */
    int frame;         /* the frame being rendered (fills the scene's file patterns); -1: none */
    hz_overrides ov;
} render_args;

#define MAX_FRAME HZ_MAX_FRAME

/* A sequence's frames so far: their outputs, which must all differ. */
typedef struct frame_ctx {
    int frame;     /* this frame's number */
    int index;     /* 1-based place in the range, for messages */
    int count;     /* frames in the range */
    char **outs;   /* [count] outputs of the frames done or skipped (NULL: not yet) */
} frame_ctx;

typedef struct job_ctx {
    int mpi;          /* one rank of an MPI job (messages captured and agreed) */
    int rank, nranks; /* 0 and 1 when alone */
} job_ctx;

/* messages.c: in an MPI job, errors are not printed where they happen: the first one a rank
   meets in a step is kept here, the ranks agree on the step's outcome (agree_step), and rank
   0 prints the message of the lowest failing rank, once. */
struct cli_captured {
    int on;         /* keep messages instead of printing them */
    char msg[1024]; /* the first message kept ("" when none), the size of hz_error.message */
};
extern struct cli_captured captured;
/* Prints the one-line error "haze: <message>" and returns the exit status for errors. */
int errorf(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;
/* Writes text to stdout and reports a failed write (a closed pipe, a full disk). */
int print_stdout(const char *text);

/* help.c */
extern const char usage_main[], usage_info[];
int print_render_help(void);
int cmd_help(int argc, char **argv);

/* options.c */
int is_opt(const char *arg, const char *name, const char **inline_val);
int opt_value(int argc, char **argv, int *i, const char *name, const char *inline_val, const char **val);
int parse_int(const char *s, long long lo, long long hi, long long *out);
int parse_render(int argc, char **argv, render_args *a, int *help);

/* progress.c */
void format_rate(char *buf, size_t n, double rate);
void on_progress(void *user, uint64_t done, uint64_t total, double seconds);
void progress_close(progress *p);

/* stats.c */
int write_stats(const char *path, const char *scene_path, const hz_stats *st, int nranks,
                const double *rank_seconds);

/* frames.c */
int check_unique_output(const frame_ctx *fc, const char *out);
int render_frames(const job_ctx *jc, const render_args *a);

/* mpi.c */
int report(const job_ctx *jc, const char *msg);
int agree_step(const job_ctx *jc, int rc);
int cmd_render(int argc, char **argv);

/* signals.c: the signal that stopped the render (0: none) */
extern volatile sig_atomic_t stop_signal;
void catch_stop_signals(void);

/* render.c */
int check_writable(const char *path, const char *what, int *is_file);
void remove_output(const char *path);
char *path_beside(const char *exr, const char *suffix);
int render_one(const job_ctx *jc, const render_args *a_in, frame_ctx *fc);
int render_main(const job_ctx *jc, int argc, char **argv);

/* main.c: the monotonic clock when main started: --time-limit counts from here */
extern double process_start;
int cmd_info(int argc, char **argv);

#endif
