/* ply: a PLY file checked the way Assimp 5.2 would read its header, before Assimp reads it. */
#ifndef HZ_PLY_H
#define HZ_PLY_H

/* Assimp 5.2's PLY reader splits lines at \n, \r, \f or NUL, and when a line starts on such a
   character it first skips to the next \n, unbounded: past the end of its buffer (a crash)
   when there is none, and over end_header when one follows (then it reads the binary data as
   header, or loops forever at the end of the file). It also writes past its vertex array
   when an element is declared twice. A file that starts with "ply" is read here line by line
   as Assimp would (the header, and an ASCII file's body too): NULL when Assimp can read it
   safely or it is not a PLY file (Assimp reports the rest), else why not. */
const char *ply_check(const char *file);

#endif
