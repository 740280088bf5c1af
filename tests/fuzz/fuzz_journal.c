/* fuzz_journal.c — fuzz target of the journal reader (journal.h): any bytes as journal.bin.
 *
 * journal_scan_stream must return the valid prefix or a clean error — never crash, hang or
 * read past the input — and every record it accepts must be one journal_encode could have
 * written: its bytes start where the previous record ended, its CRC-32 holds, it
 * re-encodes to exactly its bytes, and journal_read_at reads the same record at its
 * offset; the records counted in the torn tail after the valid prefix fit inside it.  A
 * broken property aborts, which libFuzzer (or the replay driver) reports.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "journal.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

typedef struct {
    const uint8_t *data;
    size_t size;
    long next;          /* where the next record must start */
    size_t n;
    FILE *fp;           /* a second stream on the same bytes, for journal_read_at */
    unsigned char *buf;
    size_t cap;
} check_ctx;

#define CHECK(cond)                                                                                                  \
    do {                                                                                                             \
        if (!(cond)) {                                                                                               \
            fprintf(stderr, "fuzz_journal: property failed: %s (line %d)\n", #cond, __LINE__);                       \
            abort();                                                                                                 \
        }                                                                                                            \
    } while (0)

static void same_record(const journal_record *a, const journal_record *b)
{
    CHECK(a->unit == b->unit && a->status == b->status && a->thread == b->thread);
    CHECK(!memcmp(&a->wall_s, &b->wall_s, sizeof a->wall_s) && !memcmp(a->s_final, b->s_final, sizeof a->s_final));
    CHECK(a->row_len == b->row_len && a->n_poincare == b->n_poincare);
    CHECK(!memcmp(a->row, b->row, a->row_len));
    CHECK(!memcmp(a->poincare, b->poincare, (size_t)a->n_poincare * JOURNAL_PC_COLS * sizeof(double)));
}

static gs_status check_record(void *ctx, const journal_record *r, long offset)
{
    check_ctx *c = ctx;
    CHECK(offset == c->next);
    CHECK(offset >= JOURNAL_HEADER_BYTES && (size_t)offset + 12 <= c->size);
    const uint8_t *p = c->data + offset;
    uint32_t magic, len, crc;
    memcpy(&magic, p, 4);
    memcpy(&len, p + 4, 4);
    CHECK(magic == 0x52434a47u);
    CHECK((size_t)offset + 8 + len + 4 <= c->size);
    memcpy(&crc, p + 8 + len, 4);
    CHECK(journal_crc32(p + 8, len) == crc);
    /* the record as decoded re-encodes to the very bytes it came from */
    journal_blob b = {0};
    char err[256];
    CHECK(journal_encode(r, &b, err, sizeof err) == GS_OK);
    CHECK(b.len == 8 + (size_t)len + 4 && !memcmp(b.bytes, p, b.len));
    journal_blob_free(&b);
    /* and reads back the same at its offset, as the final files read it */
    journal_record again;
    CHECK(journal_read_at(c->fp, offset, &again, &c->buf, &c->cap, err, sizeof err) == GS_OK);
    same_record(r, &again);
    c->next = offset + 8 + (long)len + 4;
    c->n++;
    return GS_OK;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size == 0) return 0; /* fmemopen needs a buffer; an empty file is the short-header case */
    FILE *fp = fmemopen((void *)(uintptr_t)data, size, "rb");
    check_ctx c = {.data = data, .size = size, .next = JOURNAL_HEADER_BYTES};
    c.fp = fmemopen((void *)(uintptr_t)data, size, "rb");
    CHECK(fp && c.fp);
    journal_header h;
    long good_end = -1, torn = -1;
    char err[512] = "";
    gs_status st = journal_scan_stream(fp, "fuzz.bin", &h, check_record, &c, &good_end, &torn, err, sizeof err);
    if (st == GS_OK) {
        /* the valid prefix is the header and the records, the rest is the torn tail */
        CHECK(size >= JOURNAL_HEADER_BYTES);
        CHECK(good_end == c.next && torn >= 0 && (size_t)(good_end + torn) == size);
        CHECK(h.n_units > 0 && h.shard_k >= 1 && h.shard_k <= h.shard_n);
        /* the complete records of the torn tail (what attractors and --resume say they
         * drop): each at least a record's framing of 12 bytes, inside the tail */
        size_t dropped = 0;
        CHECK(journal_count_tail_stream(c.fp, "fuzz.bin", good_end, h.n_units, &dropped, err, sizeof err) == GS_OK);
        CHECK(torn > 0 || dropped == 0);
        CHECK(dropped * 12 <= (size_t)torn);
    } else {
        CHECK(st == GS_ERR_INPUT && c.n == 0 && err[0] != '\0');
    }
    fclose(fp);
    fclose(c.fp);
    free(c.buf);
    return 0;
}
