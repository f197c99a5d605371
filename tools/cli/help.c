/* help: the usage texts of haze and its commands, and `haze help`. */
#include <stdio.h>
#include <string.h>

#include "cli.h"

const char usage_main[] =
    "usage: haze COMMAND [OPTIONS]\n"
    "\n"
    "haze is a volume path tracer. Commands:\n"
    "  render SCENE   render a scene file to an OpenEXR image (and a PNG preview)\n"
    "  info SCENE     print what a scene holds\n"
    "  help [COMMAND] print this help, or the help of one command\n"
    "\n"
    "Global options:\n"
    "  -h, --help     print this help and exit\n"
    "  --version      print the version and exit\n"
    "\n"
    "render options:\n"
    "  -o, --output OUT.exr   output EXR path (default: the scene's render.output)\n"
    "  --spp N                samples per pixel (positive integer)\n"
    "  --threads N            worker threads; 0 = all cores\n"
    "  --seed N               base seed, 0 to 9223372036854775807\n"
    "  --resolution WxH       image size in pixels, e.g. 1280x720\n"
    "  --png                  also write an sRGB PNG preview beside the EXR (.exr -> .png)\n"
    "  --preview SECONDS      while rendering, rewrite OUT.preview.png and OUT.exr\n"
    "                         (haze:complete 0) at most every SECONDS\n"
    "  --stats STATS.json     write render statistics as JSON\n"
    "  --frames A:B           render frames A to B of a sequence: SCENE is a pattern\n"
    "                         such as shot.%04d.json, or one scene whose paths hold\n"
    "                         patterns (smoke.%04d.vdb); complete frames are skipped\n"
    "  --time-limit SECONDS   stop cleanly once SECONDS have passed since haze started\n"
    "                         (exit 3), leaving a partial EXR and a checkpoint\n"
    "  --memory-limit SIZE    fail before rendering when haze's data would pass SIZE\n"
    "                         (such as 8G or 50%; 0 for none; default 90%)\n"
    "  --checkpoint FILE      where a stopped render saves its checkpoint\n"
    "                         (default: OUT.exr.ckpt)\n"
    "  --resume FILE          finish a stopped render from its checkpoint\n"
    "  -q, --quiet            print no progress and no summary\n"
    "\n"
    "Outputs (EXR, PNG, statistics, checkpoint) follow symbolic links; a device such as\n"
    "/dev/null or a FIFO with a reader is written in place; a directory is refused.\n"
    "\n"
    "Under an MPI launcher (mpirun -np N haze render ...), a haze built with\n"
    "-DHAZE_MPI=ON shares each frame among the N processes; rank 0 writes the image.\n"
    "\n"
    "info options:\n"
    "  --json                 print the facts as JSON\n"
    "  --frame N              the frame that fills the frame patterns of the paths\n"
    "\n"
    "Exit status: 0 on success, 2 on bad input or any error (one line on stderr),\n"
    "3 stopped by --time-limit, 128 + N stopped by signal N (a partial EXR and a\n"
    "checkpoint are written).\n";

const char usage_render[] =
    "usage: haze render SCENE [OPTIONS]\n"
    "       haze render --resume CHECKPOINT [OPTIONS]\n"
    "\n"
    "Loads SCENE (a haze-1 JSON file), renders it and writes an OpenEXR image.\n"
    "Options override the scene's render block:\n"
    "  -o, --output OUT.exr   output EXR path (default: the scene's render.output)\n"
    "  --spp N                samples per pixel (positive integer)\n"
    "  --threads N            worker threads; 0 = all cores\n"
    "  --seed N               base seed, 0 to 9223372036854775807; the image depends only\n"
    "                         on scene and seed, whatever the thread count\n"
    "  --resolution WxH       image size in pixels, e.g. 1280x720\n"
    "  --png                  also write an sRGB PNG preview: OUT.exr -> OUT.png\n"
    "  --preview SECONDS      a live preview: after a tile finishes a pass, at most\n"
    "                         every SECONDS, rewrite OUT.preview.png and OUT.exr (with\n"
    "                         haze:complete 0) from the image so far, each whole (a\n"
    "                         temporary renamed onto it), so a viewer that reloads\n"
    "                         shows the render converging; OUT must be a file\n"
    "  --stats STATS.json     write render statistics (rays, density evaluations,\n"
    "                         segments, collisions, timings) as JSON\n"
    "  --frames A:B           render frames A to B (inclusive) of a sequence: the\n"
    "                         frame fills every frame pattern (%d, %4d, %04d; %%\n"
    "                         is a literal %) of SCENE (shot.%04d.json, one file\n"
    "                         per frame) and of the file paths inside it (grids,\n"
    "                         meshes, maps, render.output: smoke.%04d.vdb), so one\n"
    "                         scene can render a shot; each frame goes to its\n"
    "                         scene's render.output, or to -o and --stats written the\n"
    "                         same way (they need a pattern when A < B); frames whose\n"
    "                         EXR is complete are skipped, so a rerun after a\n"
    "                         failure redoes only what is missing\n"
    "  --time-limit SECONDS   stop cleanly once SECONDS have passed since haze started\n"
    "                         (loading counts; writing the EXR and checkpoint after the\n"
    "                         stop does not) (exit 3); with --frames, for the whole range\n"
    "  --memory-limit SIZE    fail before rendering when haze's data would pass SIZE:\n"
    "                         bytes with K, M, G or T, a percentage of physical memory\n"
    "                         such as 50%, or 0 for none (default: 90%)\n"
    "  --checkpoint FILE      where a stopped render saves its checkpoint\n"
    "                         (default: OUT.exr.ckpt; none when OUT is a device or FIFO)\n"
    "  --resume FILE          finish a stopped render from its checkpoint (give no\n"
    "                         SCENE): it writes the files the first run asked for (EXR,\n"
    "                         PNG, statistics); -o, --spp (a higher target), --threads,\n"
    "                         --png, --stats, --time-limit and --checkpoint may change\n"
    "  -q, --quiet            print no progress and no summary\n"
    "  -h, --help             print this help and exit\n";

/* The rest of render's help: C11 promises string literals of 4095 characters only. */
const char usage_render_notes[] =
    "\n"
    "Outputs: every file written (EXR, PNG, statistics, checkpoint) goes to a temporary\n"
    "beside its real target, renamed when whole; symbolic links are followed and kept.\n"
    "A character device (/dev/null discards) or a FIFO that a process reads is written\n"
    "in place; a directory, a block device or a FIFO without a reader is refused.\n"
    "--png needs OUT to be a file.\n"
    "\n"
    "SIGINT (Ctrl-C) or SIGTERM stops a render cleanly: the samples in flight finish, the\n"
    "EXR holds the image so far (haze:spp reached, haze:complete 0) and the checkpoint\n"
    "the rest; exit 128 + signal. haze render --resume then gives bitwise the image of an\n"
    "uninterrupted render. A second signal kills at once.\n"
    "\n"
    "Progress goes to stderr: an updating bar on a terminal, else one line per 10%.\n"
    "Values may also be written as --spp=N.\n"
    "\n"
    "Many processes: built with -DHAZE_MPI=ON and started by an MPI launcher\n"
    "(mpirun -np N haze render SCENE, or srun), haze shares each frame's pixels\n"
    "among the N ranks; rank 0 writes the image, bitwise the image one process\n"
    "renders. A rank that fails fails the job, with that rank's message.\n"
    "--threads counts per rank.\n";

const char usage_info[] =
    "usage: haze info SCENE [--json] [--frame N]\n"
    "\n"
    "Loads SCENE and prints a summary of it on stdout.\n"
    "  --json       print the facts as (indented) JSON\n"
    "  --frame N    the frame that fills the frame patterns (%04d) of SCENE and its paths\n"
    "  -h, --help   print this help and exit\n";

int print_render_help(void) {
    fputs(usage_render, stdout);
    return print_stdout(usage_render_notes);
}

int cmd_help(int argc, char **argv) {
    if (argc == 0) return print_stdout(usage_main);
    if (strcmp(argv[0], "render") == 0) return print_render_help();
    if (strcmp(argv[0], "info") == 0) return print_stdout(usage_info);
    if (strcmp(argv[0], "help") == 0) return print_stdout(usage_main);
    return errorf("help: unknown command \"%s\" (commands: render, info, help)", argv[0]);
}
