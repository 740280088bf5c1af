/* store.h — results on disk: NumPy .npy (format 1.0, little-endian float64), CSV, and
 * crash-safe whole-file writes (temp file, fsync, rename, fsync of the directory).
 * Knows nothing of SUNDIALS or of how results were computed.
 */
#ifndef GS_STORE_H
#define GS_STORE_H

#include <stdio.h>

#include "status.h"

/* A file being written under a temporary name; it appears under its real name only
 * after store_commit().  A write error is sticky: commit then fails and removes the temp. */
typedef struct {
    FILE *fp;
    char path[4096];
    char tmp[4096];
} store_file;

gs_status store_open(store_file *f, const char *path, char *err, size_t errlen);
/* Remove DIR's temporaries that no one will commit: NAME.tmp.PID files whose process is
 * gone (on this host: kill -9 or a crash between store_open and store_commit).  Called by
 * a command before it writes into DIR; a temporary of a live process is left alone. */
void store_remove_stale(const char *dir);
gs_status store_commit(store_file *f, char *err, size_t errlen);
void store_abort(store_file *f);

/* The .npy header for a rows × cols float64 C-order array. */
gs_status store_npy_header(FILE *fp, size_t rows, size_t cols);
/* A whole rows × cols matrix as one .npy file (crash-safe). */
gs_status store_npy_write(const char *path, const double *data, size_t rows, size_t cols,
                          char *err, size_t errlen);
/* The same matrix as CSV with a header line of comma-separated names (crash-safe). */
gs_status store_csv_matrix(const char *path, const char *header, const double *data,
                           size_t rows, size_t cols, char *err, size_t errlen);

/* Refuse a result directory whose path leaves no room, within the 4096-byte paths the
 * writers build, for the longest file name written into it (with its temporary suffix). */
enum { STORE_PATH_MAX = 4096, STORE_NAME_MAX = 96 };
gs_status store_check_dir(const char *dir, char *err, size_t errlen);

/* Create a directory and any missing parents; refuse a non-empty existing one unless force,
 * and a path store_check_dir refuses. */
gs_status store_prepare_dir(const char *dir, int force, char *err, size_t errlen);

#endif
