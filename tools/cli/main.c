/* haze: the command-line renderer; the only code of the project that prints to the user and
   exits. main dispatches the commands (render, info, help); the rest of tools/cli/ is
   listed in src/README.md. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "clock.h"

/* The monotonic clock when main started: --time-limit counts from here. */
double process_start;

int cmd_info(int argc, char **argv) {
    const char *scene = NULL;
    int json = 0, only_positional = 0, frame = -1;
    for (int i = 0; i < argc; ++i) {
        const char *arg = argv[i], *iv = NULL, *val = NULL;
        if (only_positional || arg[0] != '-' || arg[1] == '\0') {
            if (scene) return errorf("info: unexpected argument \"%s\" (one SCENE only)", arg);
            scene = arg;
        } else if (strcmp(arg, "--") == 0) {
            only_positional = 1;
        } else if (strcmp(arg, "-h") == 0 || strcmp(arg, "--help") == 0) {
            return print_stdout(usage_info);
        } else if (strcmp(arg, "--json") == 0) {
            json = 1;
        } else if (is_opt(arg, "--frame", &iv)) {
            long long f;
            int rc = opt_value(argc, argv, &i, "--frame", iv, &val);
            if (rc) return rc;
            if (!parse_int(val, 0, MAX_FRAME, &f))
                return errorf("--frame: expected an integer from 0 to %d, got \"%s\"", MAX_FRAME, val);
            frame = (int)f;
        } else {
            return errorf("info: unknown option \"%s\" (see haze info --help)", arg);
        }
    }
    if (!scene) return errorf("info: missing SCENE (usage: haze info SCENE [--json])");

    hz_overrides ov;
    hz_overrides_init(&ov);
    char *filled = NULL;
    if (frame >= 0) {
        if (hz_frame_conversions(scene) < 0)
            return errorf("--frame: SCENE's only %% must be frame conversions such as shot.%%04d.json, got \"%s\"", scene);
        if (!(filled = hz_frame_fill(scene, frame))) return errorf("out of memory");
        scene = filled;
    }
    hz_scene *s = NULL;
    hz_error err;
    memset(&err, 0, sizeof err);
    int rc;
    if (hz_scene_load_frame(NULL, scene, &ov, frame, &s, &err) != HZ_OK || !s) {
        free(filled);
        rc = errorf("%s", err.message[0] ? err.message : "cannot load the scene");
        hz_scene_free(s);
        return rc;
    }
    char *text = json ? hz_scene_info_json(s, 1) : hz_scene_info_text(s);
    rc = text ? print_stdout(text) : errorf("out of memory");
    free(text);
    free(filled);
    hz_scene_free(s);
    return rc;
}

int main(int argc, char **argv) {
    process_start = now_seconds();
    if (argc < 2) return errorf("missing command (see haze --help)");
    const char *cmd = argv[1];
    if (strcmp(cmd, "-h") == 0 || strcmp(cmd, "--help") == 0) return print_stdout(usage_main);
    if (strcmp(cmd, "--version") == 0 || strcmp(cmd, "version") == 0)
        return print_stdout("haze " HZ_VERSION_STRING);
    if (strcmp(cmd, "help") == 0) return cmd_help(argc - 2, argv + 2);
    if (strcmp(cmd, "render") == 0) return cmd_render(argc - 2, argv + 2);
    if (strcmp(cmd, "info") == 0) return cmd_info(argc - 2, argv + 2);
    if (cmd[0] == '-') return errorf("unknown option \"%s\" (see haze --help)", cmd);
    return errorf("unknown command \"%s\" (commands: render, info, help; see haze --help)", cmd);
}
