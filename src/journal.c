/* journal.c — append-only, checksummed, fsynced records of finished sweep units (journal.h).
 *
 * The pattern of an append-only log that survives kill -9 and power loss: each record is
 * complete in itself (length + CRC), written with one fwrite and made durable with fflush +
 * fsync before the caller counts the unit as done; on reading, the first record that is
 * short or fails its CRC marks the torn tail, which resuming cuts off.
 */
#include "journal.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static const char header_magic[8] = {'G', 'S', 'J', 'O', 'U', 'R', 'N', '2'};
/* format 1, whose header has no checksum: recognised, to say so */
static const char header_magic_v1[8] = {'G', 'S', 'J', 'O', 'U', 'R', 'N', '1'};
enum { HEADER_CRC_AT = 36 };
enum { RECORD_MAGIC = 0x52434a47u, BODY_FIXED = 8 + 4 + 4 + 8 + 8 * MODEL_NSTATE + 4 + 4 };
/* a body larger than this is not believed (a corrupt length field) */
#define MAX_BODY ((uint32_t)1 << 30)

uint32_t journal_crc32(const void *data, size_t n)
{
    /* reflected CRC-32, polynomial 0xEDB88320, bit by bit: records are small and this
     * needs no table (and no initialisation shared between threads) */
    const unsigned char *p = data;
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; i++) {
        c ^= p[i];
        for (int k = 0; k < 8; k++) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
    }
    return ~c;
}

static size_t row_pad(uint32_t row_len) { return (8 - (BODY_FIXED + row_len) % 8) % 8; }

gs_status journal_encode(const journal_record *r, journal_blob *b, char *err, size_t errlen)
{
    const size_t pad = row_pad(r->row_len);
    const size_t body = BODY_FIXED + r->row_len + pad + (size_t)r->n_poincare * JOURNAL_PC_COLS * sizeof(double);
    if (body > MAX_BODY) return gs_fail(err, errlen, GS_ERR_INPUT, "journal: record of unit %llu too large",
                                        (unsigned long long)r->unit);
    b->len = 8 + body + 4;
    b->bytes = calloc(1, b->len);
    if (!b->bytes) return gs_fail(err, errlen, GS_ERR_NOMEM, "journal: out of memory");
    unsigned char *p = b->bytes;
    uint32_t u32 = RECORD_MAGIC;
    memcpy(p, &u32, 4);
    u32 = (uint32_t)body;
    memcpy(p + 4, &u32, 4);
    unsigned char *q = p + 8;
    memcpy(q, &r->unit, 8), q += 8;
    memcpy(q, &r->status, 4), q += 4;
    memcpy(q, &r->thread, 4), q += 4;
    memcpy(q, &r->wall_s, 8), q += 8;
    memcpy(q, r->s_final, 8 * MODEL_NSTATE), q += 8 * MODEL_NSTATE;
    memcpy(q, &r->row_len, 4), q += 4;
    memcpy(q, &r->n_poincare, 4), q += 4;
    if (r->row_len) memcpy(q, r->row, r->row_len);
    q += r->row_len + pad;
    if (r->n_poincare) memcpy(q, r->poincare, (size_t)r->n_poincare * JOURNAL_PC_COLS * sizeof(double));
    u32 = journal_crc32(p + 8, body);
    memcpy(p + 8 + body, &u32, 4);
    return GS_OK;
}

void journal_blob_free(journal_blob *b)
{
    free(b->bytes);
    b->bytes = NULL;
    b->len = 0;
}

static void encode_header(const journal_header *h, unsigned char out[JOURNAL_HEADER_BYTES])
{
    memset(out, 0, JOURNAL_HEADER_BYTES);
    memcpy(out, header_magic, 8);
    memcpy(out + 8, &h->hash, 8);
    memcpy(out + 16, &h->n_units, 8);
    memcpy(out + 24, &h->shard_k, 4);
    memcpy(out + 28, &h->shard_n, 4);
    uint32_t cols = JOURNAL_PC_COLS;
    memcpy(out + 32, &cols, 4);
    const uint32_t crc = journal_crc32(out, HEADER_CRC_AT);
    memcpy(out + HEADER_CRC_AT, &crc, 4);
}

/* Check and decode a header: magic, checksum, then fields no writer produces. */
static gs_status decode_header(const unsigned char hb[JOURNAL_HEADER_BYTES], const char *name, journal_header *h,
                               char *err, size_t errlen)
{
    if (!memcmp(hb, header_magic_v1, 8))
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "%s: a journal of an older gearsweep (format 1, no header checksum): run the sweep again "
                       "into a new directory", name);
    if (memcmp(hb, header_magic, 8) != 0)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: not a gearsweep journal (bad header)", name);
    uint32_t crc, cols;
    memcpy(&crc, hb + HEADER_CRC_AT, 4);
    if (journal_crc32(hb, HEADER_CRC_AT) != crc)
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: corrupt journal (the header fails its checksum)", name);
    memcpy(&h->hash, hb + 8, 8);
    memcpy(&h->n_units, hb + 16, 8);
    memcpy(&h->shard_k, hb + 24, 4);
    memcpy(&h->shard_n, hb + 28, 4);
    memcpy(&cols, hb + 32, 4);
    if (cols != JOURNAL_PC_COLS || h->n_units == 0 || h->shard_n == 0 || h->shard_k == 0 || h->shard_k > h->shard_n)
        return gs_fail(err, errlen, GS_ERR_INPUT,
                       "%s: corrupt journal (header fields out of range: %llu units, shard %u/%u, %u columns)", name,
                       (unsigned long long)h->n_units, h->shard_k, h->shard_n, cols);
    return GS_OK;
}

struct journal {
    FILE *fp;
    char path[4096];
    gs_status sticky;           /* first write failure, GS_OK until then */
    char err[512];
};

static gs_status sync_file(journal *j, char *err, size_t errlen)
{
    if (fflush(j->fp) != 0 || fsync(fileno(j->fp)) != 0) {
        j->sticky = gs_fail(j->err, sizeof j->err, GS_ERR_IO, "%s: write failed: %s", j->path, strerror(errno));
        return gs_fail(err, errlen, GS_ERR_IO, "%s", j->err);
    }
    return GS_OK;
}

/* A handle for path, or NULL when out of memory. */
static journal *journal_new(const char *path)
{
    journal *j = calloc(1, sizeof *j);
    if (j) snprintf(j->path, sizeof j->path, "%s", path);
    return j;
}

/* On failure the handle is closed and freed: the caller never holds a half-opened journal. */
static gs_status journal_give_up(journal **jp, gs_status st)
{
    journal_close(*jp, NULL, 0);
    *jp = NULL;
    return st;
}

gs_status journal_create(journal **jp, const char *path, const journal_header *h, char *err, size_t errlen)
{
    struct stat sb;
    *jp = NULL;
    if (stat(path, &sb) == 0) return gs_fail(err, errlen, GS_ERR_EXISTS, "%s: exists already", path);
    journal *j = *jp = journal_new(path);
    if (!j) return gs_fail(err, errlen, GS_ERR_NOMEM, "%s: out of memory", path);
    j->fp = fopen(path, "wb");
    if (!j->fp)
        return journal_give_up(jp, gs_fail(err, errlen, GS_ERR_IO, "%s: cannot create: %s", path, strerror(errno)));
    unsigned char hb[JOURNAL_HEADER_BYTES];
    encode_header(h, hb);
    if (fwrite(hb, 1, sizeof hb, j->fp) != sizeof hb) {
        j->sticky = gs_fail(j->err, sizeof j->err, GS_ERR_IO, "%s: write failed: %s", path, strerror(errno));
        return journal_give_up(jp, gs_fail(err, errlen, GS_ERR_IO, "%s", j->err));
    }
    gs_status st = sync_file(j, err, errlen);
    return st == GS_OK ? GS_OK : journal_give_up(jp, st);
}

/* Read exactly n bytes; 1 on success, 0 on a short read (end of file or error). */
static int read_exact(FILE *fp, void *buf, size_t n) { return n == 0 || fread(buf, 1, n, fp) == n; }

/* Decode a body (already CRC-checked) into r; 0 if its fields are inconsistent. */
static int decode_body(const unsigned char *q, uint32_t body, journal_record *r)
{
    if (body < BODY_FIXED) return 0;
    memcpy(&r->unit, q, 8), q += 8;
    memcpy(&r->status, q, 4), q += 4;
    memcpy(&r->thread, q, 4), q += 4;
    memcpy(&r->wall_s, q, 8), q += 8;
    memcpy(r->s_final, q, 8 * MODEL_NSTATE), q += 8 * MODEL_NSTATE;
    memcpy(&r->row_len, q, 4), q += 4;
    memcpy(&r->n_poincare, q, 4), q += 4;
    const uint64_t need = (uint64_t)BODY_FIXED + r->row_len + row_pad(r->row_len) +
                          (uint64_t)r->n_poincare * JOURNAL_PC_COLS * sizeof(double);
    if (need != body) return 0;
    /* the padding is zero as journal_encode writes it: an accepted record re-encodes to its bytes */
    for (size_t i = 0; i < row_pad(r->row_len); i++)
        if (q[r->row_len + i] != 0) return 0;
    r->row = (const char *)q;
    r->poincare = (const double *)(const void *)(q + r->row_len + row_pad(r->row_len));
    return 1;
}

/* One record at the current position: 1 valid, 0 torn/invalid (or end of file). */
static int read_record(FILE *fp, journal_record *r, unsigned char **buf, size_t *cap)
{
    uint32_t hdr[2], crc;
    if (!read_exact(fp, hdr, sizeof hdr)) return 0;
    if (hdr[0] != RECORD_MAGIC || hdr[1] > MAX_BODY) return 0;
    /* a length field past the end of the file is a torn record: not worth an allocation */
    const long at = ftell(fp);
    if (at < 0 || fseek(fp, 0, SEEK_END) != 0) return 0;
    const long size = ftell(fp);
    if (size < 0 || fseek(fp, at, SEEK_SET) != 0) return 0;
    if ((uint64_t)(size - at) < (uint64_t)hdr[1] + 4) return 0;
    if (*cap < hdr[1] || !*buf) {
        /* malloc alignment keeps the Poincaré doubles (at a multiple of 8 in the body) aligned */
        unsigned char *p = realloc(*buf, hdr[1] ? hdr[1] : 1);
        if (!p) return -1;
        *buf = p;
        *cap = hdr[1];
    }
    if (!read_exact(fp, *buf, hdr[1]) || !read_exact(fp, &crc, 4)) return 0;
    if (journal_crc32(*buf, hdr[1]) != crc) return 0;
    return decode_body(*buf, hdr[1], r);
}

gs_status journal_scan_stream(FILE *fp, const char *name, journal_header *h, journal_record_fn fn, void *ctx,
                              long *good_end, long *torn, char *err, size_t errlen)
{
    unsigned char hb[JOURNAL_HEADER_BYTES];
    if (!read_exact(fp, hb, sizeof hb))
        return gs_fail(err, errlen, GS_ERR_INPUT, "%s: not a gearsweep journal (shorter than its header)", name);
    gs_status st = decode_header(hb, name, h, err, errlen);
    if (st != GS_OK) return st;
    unsigned char *buf = NULL;
    size_t cap = 0;
    long end = JOURNAL_HEADER_BYTES;
    for (;;) {
        journal_record r;
        int ok = read_record(fp, &r, &buf, &cap);
        if (ok < 0) {
            st = gs_fail(err, errlen, GS_ERR_NOMEM, "%s: out of memory", name);
            goto done;
        }
        if (!ok) break;
        if (r.unit >= h->n_units) break; /* a record that cannot belong here: treat as torn */
        if (fn && (st = fn(ctx, &r, end)) != GS_OK) goto done;
        end = ftell(fp);
    }
    if (good_end) *good_end = end;
    if (torn) {
        fseek(fp, 0, SEEK_END);
        *torn = ftell(fp) - end;
    }
done:
    free(buf);
    return st;
}

gs_status journal_count_tail_stream(FILE *fp, const char *name, long from, uint64_t n_units, size_t *records,
                                    char *err, size_t errlen)
{
    *records = 0;
    const uint32_t magic = RECORD_MAGIC;
    unsigned char chunk[65536], *buf = NULL;
    size_t cap = 0;
    gs_status st = GS_OK;
    /* the record at `from` is the damaged one: look for the next one after its first byte */
    for (long pos = from + 1; pos > 0 && fseek(fp, pos, SEEK_SET) == 0;) {
        const size_t got = fread(chunk, 1, sizeof chunk, fp);
        if (got < 4) break;
        size_t i = 0;
        while (i + 4 <= got && memcmp(chunk + i, &magic, 4) != 0) i++;
        if (i + 4 > got) {
            pos += (long)(got - 3);
            continue;
        }
        const long at = pos + (long)i;
        journal_record r;
        const int ok = fseek(fp, at, SEEK_SET) == 0 ? read_record(fp, &r, &buf, &cap) : 0;
        if (ok < 0) {
            st = gs_fail(err, errlen, GS_ERR_NOMEM, "%s: out of memory", name);
            break;
        }
        if (ok && r.unit < n_units) {
            (*records)++;
            pos = ftell(fp);
        } else {
            pos = at + 1;
        }
    }
    free(buf);
    return st;
}

gs_status journal_count_tail(const char *path, long from, uint64_t n_units, size_t *records, char *err,
                             size_t errlen)
{
    *records = 0;
    FILE *fp = fopen(path, "rb");
    if (!fp) return gs_fail(err, errlen, GS_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    gs_status st = journal_count_tail_stream(fp, path, from, n_units, records, err, errlen);
    fclose(fp);
    return st;
}

gs_status journal_read_header(const char *path, journal_header *h, char *err, size_t errlen)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) return gs_fail(err, errlen, GS_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    unsigned char hb[JOURNAL_HEADER_BYTES];
    gs_status st = read_exact(fp, hb, sizeof hb)
                       ? decode_header(hb, path, h, err, errlen)
                       : gs_fail(err, errlen, GS_ERR_INPUT, "%s: not a gearsweep journal (shorter than its header)", path);
    fclose(fp);
    return st;
}

gs_status journal_scan(const char *path, journal_header *h, journal_record_fn fn, void *ctx, long *good_end,
                       long *torn, char *err, size_t errlen)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) return gs_fail(err, errlen, GS_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    gs_status st = journal_scan_stream(fp, path, h, fn, ctx, good_end, torn, err, errlen);
    fclose(fp);
    return st;
}

gs_status journal_open_append(journal **jp, const char *path, char *err, size_t errlen)
{
    journal *j = *jp = journal_new(path);
    if (!j) return gs_fail(err, errlen, GS_ERR_NOMEM, "%s: out of memory", path);
    j->fp = fopen(path, "r+b");
    if (!j->fp) return journal_give_up(jp, gs_fail(err, errlen, GS_ERR_IO, "%s: cannot open: %s", path, strerror(errno)));
    if (fseek(j->fp, 0, SEEK_END) != 0)
        return journal_give_up(jp, gs_fail(err, errlen, GS_ERR_IO, "%s: cannot seek: %s", path, strerror(errno)));
    return GS_OK;
}

gs_status journal_reopen(journal **jp, const char *path, long good_end, char *err, size_t errlen)
{
    *jp = NULL;
    /* cut the torn tail (if any) so that new records follow the last complete one */
    if (truncate(path, good_end) != 0) return gs_fail(err, errlen, GS_ERR_IO, "%s: cannot truncate: %s", path, strerror(errno));
    gs_status st = journal_open_append(jp, path, err, errlen);
    if (st == GS_OK && (st = sync_file(*jp, err, errlen)) != GS_OK) journal_give_up(jp, st);
    return st;
}

gs_status journal_append_unsynced(journal *j, const journal_blob *b, char *err, size_t errlen)
{
    if (j->sticky != GS_OK) return gs_fail(err, errlen, j->sticky, "%s", j->err);
    if (fwrite(b->bytes, 1, b->len, j->fp) != b->len) {
        j->sticky = gs_fail(j->err, sizeof j->err, GS_ERR_IO, "%s: write failed: %s", j->path, strerror(errno));
        return gs_fail(err, errlen, GS_ERR_IO, "%s", j->err);
    }
    return GS_OK;
}

gs_status journal_append(journal *j, const journal_blob *b, char *err, size_t errlen)
{
    gs_status st = journal_append_unsynced(j, b, err, errlen);
    return st == GS_OK ? sync_file(j, err, errlen) : st;
}

gs_status journal_sync(journal *j, char *err, size_t errlen)
{
    if (j->sticky != GS_OK) return gs_fail(err, errlen, j->sticky, "%s", j->err);
    return sync_file(j, err, errlen);
}

void journal_flush(journal *j)
{
    if (j && j->fp) fflush(j->fp);
}

gs_status journal_close(journal *j, char *err, size_t errlen)
{
    if (!j) return GS_OK;
    const int bad = j->fp && fclose(j->fp) != 0;
    const int close_errno = errno;
    gs_status st = GS_OK;
    if (j->sticky != GS_OK)
        st = gs_fail(err, errlen, j->sticky, "%s", j->err);
    else if (bad)
        st = gs_fail(err, errlen, GS_ERR_IO, "%s: close failed: %s", j->path, strerror(close_errno));
    free(j);
    return st;
}

gs_status journal_read_at(FILE *fp, long offset, journal_record *r, unsigned char **buf, size_t *cap,
                          char *err, size_t errlen)
{
    if (fseek(fp, offset, SEEK_SET) != 0) return gs_fail(err, errlen, GS_ERR_IO, "journal: cannot seek: %s", strerror(errno));
    int ok = read_record(fp, r, buf, cap);
    if (ok < 0) return gs_fail(err, errlen, GS_ERR_NOMEM, "journal: out of memory");
    if (!ok) return gs_fail(err, errlen, GS_ERR_IO, "journal: record at offset %ld unreadable", offset);
    return GS_OK;
}
