/* store.c — .npy, CSV and crash-safe files. */
#include "store.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <libgen.h>
#include <signal.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

gs_status store_open(store_file *f, const char *path, char *err, size_t errlen)
{
    memset(f, 0, sizeof *f);
    if (snprintf(f->path, sizeof f->path, "%s", path) >= (int)sizeof f->path ||
        snprintf(f->tmp, sizeof f->tmp, "%s.tmp.%ld", path, (long)getpid()) >= (int)sizeof f->tmp)
        return gs_fail(err, errlen, GS_ERR_IO, "%s: path too long", path);
    f->fp = fopen(f->tmp, "wb");
    if (!f->fp) return gs_fail(err, errlen, GS_ERR_IO, "%s: cannot create: %s", f->tmp, strerror(errno));
    return GS_OK;
}

/* The PID of a temporary's name NAME.tmp.PID, or 0 when the name is no temporary's. */
static long temporary_pid(const char *name)
{
    const char *t = strstr(name, ".tmp.");
    if (!t || t == name) return 0;
    for (const char *later; (later = strstr(t + 1, ".tmp.")); ) t = later;
    const char *digits = t + 5;
    if (!*digits || strspn(digits, "0123456789") != strlen(digits) || strlen(digits) > 9) return 0;
    return strtol(digits, NULL, 10);
}

void store_remove_stale(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d) return;
    struct dirent *e;
    char path[4096];
    while ((e = readdir(d))) {
        const long pid = temporary_pid(e->d_name);
        if (pid <= 0 || pid == (long)getpid()) continue;
        if (kill((pid_t)pid, 0) == 0 || errno != ESRCH) continue; /* alive (or not ours to ask) */
        if (snprintf(path, sizeof path, "%s/%s", dir, e->d_name) >= (int)sizeof path) continue;
        struct stat sb;
        if (lstat(path, &sb) == 0 && S_ISREG(sb.st_mode)) unlink(path);
    }
    closedir(d);
}

void store_abort(store_file *f)
{
    if (f->fp) fclose(f->fp);
    f->fp = NULL;
    if (f->tmp[0]) unlink(f->tmp);
}

static void fsync_parent_dir(const char *path)
{
    char copy[4096];
    snprintf(copy, sizeof copy, "%s", path);
    int fd = open(dirname(copy), O_RDONLY | O_DIRECTORY);
    if (fd >= 0) {
        fsync(fd);
        close(fd);
    }
}

gs_status store_commit(store_file *f, char *err, size_t errlen)
{
    int bad = ferror(f->fp) || fflush(f->fp) != 0 || fsync(fileno(f->fp)) != 0;
    int saved = errno;
    if (fclose(f->fp) != 0) bad = 1, saved = errno;
    f->fp = NULL;
    if (bad) {
        unlink(f->tmp);
        return gs_fail(err, errlen, GS_ERR_IO, "%s: write failed: %s", f->path, strerror(saved));
    }
    if (rename(f->tmp, f->path) != 0) {
        saved = errno;
        unlink(f->tmp);
        return gs_fail(err, errlen, GS_ERR_IO, "%s: rename failed: %s", f->path, strerror(saved));
    }
    fsync_parent_dir(f->path);
    return GS_OK;
}

gs_status store_npy_header(FILE *fp, size_t rows, size_t cols)
{
    char dict[128];
    int n = snprintf(dict, sizeof dict, "{'descr': '<f8', 'fortran_order': False, 'shape': (%zu, %zu), }", rows, cols);
    /* magic (6) + version (2) + header length (2) + dict + padding + '\n', a multiple of 64 */
    size_t total = 10 + (size_t)n + 1;
    size_t pad = (64 - total % 64) % 64;
    uint16_t hlen = (uint16_t)(n + pad + 1);
    unsigned char pre[10] = {0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0, (unsigned char)(hlen & 0xff), (unsigned char)(hlen >> 8)};
    fwrite(pre, 1, sizeof pre, fp);
    fwrite(dict, 1, (size_t)n, fp);
    for (size_t i = 0; i < pad; i++) fputc(' ', fp);
    fputc('\n', fp);
    return ferror(fp) ? GS_ERR_IO : GS_OK;
}

gs_status store_npy_write(const char *path, const double *data, size_t rows, size_t cols,
                          char *err, size_t errlen)
{
    store_file f;
    gs_status st = store_open(&f, path, err, errlen);
    if (st != GS_OK) return st;
    /* the engine runs on little-endian machines only; doubles are written as they are */
    store_npy_header(f.fp, rows, cols);
    if (rows > 0 && cols > 0) fwrite(data, sizeof *data, rows * cols, f.fp);
    return store_commit(&f, err, errlen);
}

gs_status store_csv_matrix(const char *path, const char *header, const double *data,
                           size_t rows, size_t cols, char *err, size_t errlen)
{
    store_file f;
    gs_status st = store_open(&f, path, err, errlen);
    if (st != GS_OK) return st;
    fprintf(f.fp, "%s\n", header);
    for (size_t r = 0; r < rows; r++)
        for (size_t c = 0; c < cols; c++)
            fprintf(f.fp, "%.10g%c", data[r * cols + c], c + 1 < cols ? ',' : '\n');
    return store_commit(&f, err, errlen);
}

gs_status store_check_dir(const char *dir, char *err, size_t errlen)
{
    const size_t n = strlen(dir);
    if (n + 1 + STORE_NAME_MAX >= STORE_PATH_MAX)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%.60s…: a directory path of %zu characters is too long (at most %d)",
                       dir, n, STORE_PATH_MAX - 2 - STORE_NAME_MAX);
    return GS_OK;
}

gs_status store_prepare_dir(const char *dir, int force, char *err, size_t errlen)
{
    gs_status st = store_check_dir(dir, err, errlen);
    if (st != GS_OK) return st;
    struct stat sb;
    if (stat(dir, &sb) == 0) {
        if (!S_ISDIR(sb.st_mode)) return gs_fail(err, errlen, GS_ERR_IO, "%s: exists and is not a directory", dir);
        DIR *d = opendir(dir);
        if (!d) return gs_fail(err, errlen, GS_ERR_IO, "%s: cannot open: %s", dir, strerror(errno));
        int empty = 1;
        struct dirent *e;
        while ((e = readdir(d)))
            if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) empty = 0;
        closedir(d);
        if (!empty && !force)
            return gs_fail(err, errlen, GS_ERR_EXISTS, "%s: holds results already; use --force to overwrite", dir);
        return GS_OK;
    }
    /* like mkdir -p: `-o out/speed/run1` should not need its parents made by hand */
    char path[4096];
    if (snprintf(path, sizeof path, "%s", dir) >= (int)sizeof path)
        return gs_fail(err, errlen, GS_ERR_IO, "%s: path too long", dir);
    for (char *p = path + 1; *p; p++) {
        if (*p != '/') continue;
        *p = '\0';
        if (mkdir(path, 0777) != 0 && errno != EEXIST)
            return gs_fail(err, errlen, GS_ERR_IO, "%s: cannot create: %s", path, strerror(errno));
        *p = '/';
    }
    if (mkdir(path, 0777) != 0 && errno != EEXIST)
        return gs_fail(err, errlen, GS_ERR_IO, "%s: cannot create: %s", dir, strerror(errno));
    return GS_OK;
}
