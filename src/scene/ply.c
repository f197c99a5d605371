/* ply: the PLY header check that keeps Assimp 5.2's PLY reader from files it would read past
   its buffer, loop on or overflow its vertex array with. */
#include <stdio.h>
#include <string.h>
#include "ply.h"

static int ply_line_end(int c) { return c == '\n' || c == '\r' || c == '\f' || c == '\0'; }

/* Assimp 5.2's PLY reader splits lines at \n, \r, \f or NUL, and when a line starts on such a
   character it first skips to the next \n, unbounded: past the end of its buffer (a crash)
   when there is none, and over end_header when one follows (then it reads the binary data as
   header, or loops forever at the end of the file). It also writes past its vertex array
   when an element is declared twice. A file that starts with "ply" is read here line by line
   as Assimp would (the header, and an ASCII file's body too): NULL when Assimp can read it
   safely or it is not a PLY file (Assimp reports the rest), else why not. */
const char *ply_check(const char *file) {
    FILE *f = fopen(file, "rb");
    if (!f) return NULL;
    int c = 0, ply = 1;
    for (int k = 0; k < 3 && ply; ++k) {
        c = fgetc(f);
        ply = c != EOF && (c | 0x20) == "ply"[k];
    }
    if (!ply) {
        fclose(f);
        return NULL;
    }
    rewind(f);
    const char *why = NULL;
    int found = 0, binary = 0, nnames = 0;
    char word[40], first[40], names[64][40];
    c = fgetc(f);
    while (!why && c != EOF && !(found && binary)) {
        if (ply_line_end(c)) { /* Assimp's skip to the next \n */
            while (c != EOF && c != '\n') c = fgetc(f);
            if (c == EOF) {
                why = "PLY text Assimp would read past the end of the file (a line starting on \\r, \\f or NUL, and no \\n after it)";
                break;
            }
            c = fgetc(f);
        }
        /* one line, to its terminator: its first word, and the word after format or element */
        int nword = 0;
        size_t n = 0;
        first[0] = '\0';
        for (;;) {
            int end = c == EOF || ply_line_end(c);
            if (!end && c != ' ' && c != '\t') {
                if (n < sizeof word - 1) word[n++] = (char)c;
                c = fgetc(f);
                continue;
            }
            if (n && !found) {
                word[n] = '\0';
                if (nword == 0) {
                    memcpy(first, word, n + 1);
                } else if (nword == 1 && !strcmp(first, "format")) {
                    binary = !strncmp(word, "binary", 6);
                } else if (nword == 1 && !strcmp(first, "element")) {
                    for (int e = 0; e < nnames && !why; ++e)
                        if (!strcmp(names[e], word)) why = "PLY header declares an element twice";
                    if (nnames < 64) memcpy(names[nnames++], word, n + 1);
                }
            }
            if (n) ++nword;
            n = 0;
            if (end) break;
            c = fgetc(f);
        }
        if (!strcmp(first, "end_header")) found = 1;
        if (c != EOF) c = fgetc(f); /* the terminator */
    }
    fclose(f);
    if (!why && !found) why = "PLY header without an end_header line";
    return why;
}
