/* version.h: what built this program (the version, the git commit of the
 * source, the build type and flags), for --version and the provenance of
 * every output file. Defined in the build folder's version.c, written at
 * every build by cmake/version.cmake. */
#ifndef ESHELBY_VERSION_H
#define ESHELBY_VERSION_H

extern const char esh_version[];
extern const char esh_git[];
extern const char esh_flags[];

#endif
