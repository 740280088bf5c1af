/* journal.h — the sweep's append-only journal: one complete, checksummed record per
 * finished work unit, flushed to the disk (fflush + fsync) before the unit counts as done.
 *
 * File layout (little-endian, the machine's doubles):
 *   header, 40 bytes:  "GSJOURN2" | u64 spec hash | u64 n_units | u32 shard k | u32 shard n
 *                      | u32 Poincaré columns per row (12) | u32 CRC-32 of the header's first 36 bytes
 *   records:           u32 magic 0x52434a47 ("GJCR") | u32 body length L | body (L bytes)
 *                      | u32 CRC-32 (IEEE 802.3) of the body
 *   body:              u64 unit | i32 status | i32 thread | f64 wall_s | f64 s_final[10]
 *                      | u32 row length R | u32 Poincaré rows P | R bytes of summary row
 *                      | 0–7 zero bytes (to a multiple of 8 in the body) | P × 12 f64 (t, state[10], δ_y)
 * The summary row is the CSV text of the row after its key columns (job, axes, direction),
 * as summary.h formats it for a sweep: "status,<observables>,period,f_dom_order,transient_s,message".
 *
 * A header that fails its checksum, or holds fields no writer produces (no units, a shard k
 * outside 1…n, another column count), makes the whole journal unreadable: it is refused.
 * A record that is cut short or fails its checksum ends the journal: everything from its
 * first byte on is a torn tail (a crash mid-write) and is discarded on resume.
 * A write error is sticky: every later append fails with the first error.
 */
#ifndef GS_JOURNAL_H
#define GS_JOURNAL_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "model.h"
#include "status.h"

enum { JOURNAL_PC_COLS = 12, JOURNAL_HEADER_BYTES = 40 };

typedef struct {
    uint64_t hash, n_units;
    uint32_t shard_k, shard_n;
} journal_header;

typedef struct {
    uint64_t unit;
    int32_t status;             /* gs_status of the job */
    int32_t thread;
    double wall_s;
    double s_final[MODEL_NSTATE];
    uint32_t row_len;
    uint32_t n_poincare;
    const char *row;            /* row_len bytes, not terminated */
    const double *poincare;     /* n_poincare × JOURNAL_PC_COLS */
} journal_record;

/* An open journal being appended to; its stream and sticky error stay inside journal.c. */
typedef struct journal journal;

/* A record in memory, ready to append (so that workers encode and one writer writes). */
typedef struct {
    unsigned char *bytes;
    size_t len;
} journal_blob;

gs_status journal_encode(const journal_record *r, journal_blob *b, char *err, size_t errlen);
void journal_blob_free(journal_blob *b);

/* A new journal (refuses an existing file) in *j.  On failure *j is NULL: nothing to close. */
gs_status journal_create(journal **j, const char *path, const journal_header *h, char *err, size_t errlen);

/* Called for every valid record, in file order; offset is where the record starts.
 * r's pointers are valid during the call only. Return GS_OK to go on. */
typedef gs_status (*journal_record_fn)(void *ctx, const journal_record *r, long offset);

/* Read a journal from the start: its header into *h, every valid record to fn (may be NULL).
 * *good_end (may be NULL) receives the end of the last valid record, *torn the bytes after it. */
gs_status journal_scan(const char *path, journal_header *h, journal_record_fn fn, void *ctx, long *good_end,
                       long *torn, char *err, size_t errlen);

/* The same on an open stream positioned at the journal's start; name is used in messages. */
gs_status journal_scan_stream(FILE *fp, const char *name, journal_header *h, journal_record_fn fn, void *ctx,
                              long *good_end, long *torn, char *err, size_t errlen);

/* The complete records that a torn tail holds (a byte damaged mid-journal ends the valid
 * prefix there, and the records after it are dropped with it): from `from` (journal_scan's
 * good_end) on, every record that passes its checksum and names a unit below n_units,
 * found by its magic number, into *records. */
gs_status journal_count_tail(const char *path, long from, uint64_t n_units, size_t *records, char *err,
                             size_t errlen);
/* The same on an open stream of the journal; name is used in messages. */
gs_status journal_count_tail_stream(FILE *fp, const char *name, long from, uint64_t n_units, size_t *records,
                                    char *err, size_t errlen);

/* The header alone (checked as journal_scan checks it), so that a caller can compare it
 * with what it expects before any record is handed over. */
gs_status journal_read_header(const char *path, journal_header *h, char *err, size_t errlen);

/* Open an existing journal for appending after journal_scan: the torn tail past good_end is cut
 * off and the cut made durable.  On failure *j is NULL. */
gs_status journal_reopen(journal **j, const char *path, long good_end, char *err, size_t errlen);

/* Append one record and make it durable (fflush + fsync).  Not thread-safe: the caller
 * holds the one writer lock. */
gs_status journal_append(journal *j, const journal_blob *b, char *err, size_t errlen);

/* Append one record without making it durable: for a copy (merge) that syncs once at its end
 * with journal_sync.  A write error is sticky as in journal_append. */
gs_status journal_append_unsynced(journal *j, const journal_blob *b, char *err, size_t errlen);

/* Make every record appended so far durable (fflush + fsync); fails with a sticky error. */
gs_status journal_sync(journal *j, char *err, size_t errlen);

/* Hand buffered records to the system (fflush, no fsync), so that a reader of the file sees
 * them: for writing the final files while the journal stays open. */
void journal_flush(journal *j);

/* Open path for appending at its end as it is (no header check, no cut, no sync): the
 * lower half of journal_reopen.  On failure *j is NULL. */
gs_status journal_open_append(journal **j, const char *path, char *err, size_t errlen);

/* Close and free the handle (NULL: nothing to do); reports the first write error, if any. */
gs_status journal_close(journal *j, char *err, size_t errlen);

/* Read the record at offset of an open file (for writing the final outputs).  The record's
 * pointers refer to *buf, which is (re)allocated as needed and freed by the caller. */
gs_status journal_read_at(FILE *fp, long offset, journal_record *r, unsigned char **buf, size_t *cap,
                          char *err, size_t errlen);

uint32_t journal_crc32(const void *data, size_t n);

#endif
