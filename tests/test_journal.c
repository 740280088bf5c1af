/* test_journal.c — the sweep journal (journal.h): records round-trip bit for bit, a torn or
 * corrupted tail ends the journal at the last complete record, a write error is sticky.
 * tier: fast */
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "testutil.h"

#include "journal.h"

static char path[64];

static void make_record(journal_record *r, uint64_t unit, double *pc, char *row, size_t rowcap)
{
    memset(r, 0, sizeof *r);
    r->unit = unit;
    r->status = unit % 3 ? GS_OK : GS_ERR_STEPS;
    r->thread = (int32_t)(unit % 2);
    r->wall_s = 0.125 * (double)unit;
    for (int i = 0; i < MODEL_NSTATE; i++) r->s_final[i] = 1e-6 * (double)(unit + 1) / (i + 3.0);
    /* rows of varying length exercise the padding before the Poincaré block */
    snprintf(row, rowcap, "ok,%llu,%.*s", (unsigned long long)unit, (int)(unit % 7), "abcdefg");
    r->row = row;
    r->row_len = (uint32_t)strlen(row);
    r->n_poincare = (uint32_t)(unit % 4);
    for (uint32_t k = 0; k < r->n_poincare * JOURNAL_PC_COLS; k++) pc[k] = 1.0 / (double)(unit * 100 + k + 1);
    r->poincare = pc;
}

typedef struct {
    size_t n;
    long offsets[16];
} scan_ctx;

static gs_status check_record(void *ctx, const journal_record *r, long offset)
{
    scan_ctx *c = ctx;
    journal_record want;
    double pc[4 * JOURNAL_PC_COLS];
    char row[64];
    make_record(&want, c->n, pc, row, sizeof row);
    assert_int_equal(r->unit, want.unit);
    assert_int_equal(r->status, want.status);
    assert_int_equal(r->thread, want.thread);
    assert_memory_equal(&r->wall_s, &want.wall_s, sizeof want.wall_s);
    assert_memory_equal(r->s_final, want.s_final, sizeof want.s_final); /* exact bits: resumed chains */
    assert_int_equal(r->row_len, want.row_len);
    assert_memory_equal(r->row, want.row, want.row_len);
    assert_int_equal(r->n_poincare, want.n_poincare);
    if (want.n_poincare) assert_memory_equal(r->poincare, want.poincare, want.n_poincare * JOURNAL_PC_COLS * sizeof(double));
    c->offsets[c->n++] = offset;
    return GS_OK;
}

static const journal_header header = {.hash = 0x0123456789abcdefULL, .n_units = 100, .shard_k = 2, .shard_n = 3};

/* A journal of n records; returns the file size after each record in ends[]. */
static void write_journal(size_t n, long *ends)
{
    snprintf(path, sizeof path, "/tmp/gs_test_journal_XXXXXX");
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    unlink(path);
    journal *j;
    char err[512];
    assert_int_equal(journal_create(&j, path, &header, err, sizeof err), GS_OK);
    for (size_t u = 0; u < n; u++) {
        journal_record r;
        double pc[4 * JOURNAL_PC_COLS];
        char row[64];
        make_record(&r, u, pc, row, sizeof row);
        journal_blob b;
        assert_int_equal(journal_encode(&r, &b, err, sizeof err), GS_OK);
        assert_int_equal(journal_append(j, &b, err, sizeof err), GS_OK);
        journal_blob_free(&b);
        /* journal_append has made the record durable: the file ends after it */
        struct stat sb;
        assert_int_equal(stat(path, &sb), 0);
        ends[u] = (long)sb.st_size;
    }
    assert_int_equal(journal_close(j, err, sizeof err), GS_OK);
}

static void test_round_trip(void **state)
{
    (void)state;
    long ends[8];
    write_journal(8, ends);
    journal_header h;
    scan_ctx c = {0};
    long good, torn;
    char err[512];
    assert_int_equal(journal_scan(path, &h, check_record, &c, &good, &torn, err, sizeof err), GS_OK);
    assert_int_equal(c.n, 8);
    assert_int_equal(good, ends[7]);
    assert_int_equal(torn, 0);
    assert_true(h.hash == header.hash && h.n_units == header.n_units && h.shard_k == 2 && h.shard_n == 3);
    /* journal_read_at finds each record again where the scan said it starts */
    FILE *fp = fopen(path, "rb");
    unsigned char *buf = NULL;
    size_t cap = 0;
    for (int u = 7; u >= 0; u--) {
        journal_record r;
        assert_int_equal(journal_read_at(fp, c.offsets[u], &r, &buf, &cap, err, sizeof err), GS_OK);
        assert_int_equal(r.unit, (uint64_t)u);
    }
    free(buf);
    fclose(fp);
    unlink(path);
}

static void test_torn_tail(void **state)
{
    (void)state;
    long ends[6];
    char err[512];
    write_journal(6, ends);
    unlink(path);
    /* cut inside the last record every few bytes: the scan keeps the five before it */
    for (long cut = ends[4] + 1; cut < ends[5]; cut += 37) {
        write_journal(6, ends);
        assert_int_equal(truncate(path, cut), 0);
        journal_header h;
        scan_ctx c = {0};
        long good, torn;
        assert_int_equal(journal_scan(path, &h, check_record, &c, &good, &torn, err, sizeof err), GS_OK);
        assert_int_equal(c.n, 5);
        assert_int_equal(good, ends[4]);
        assert_int_equal(torn, cut - ends[4]);
        /* reopening cuts the tail; a record appended then follows the last good one */
        journal *j;
        assert_int_equal(journal_reopen(&j, path, good, err, sizeof err), GS_OK);
        journal_record r;
        double pc[4 * JOURNAL_PC_COLS];
        char row[64];
        make_record(&r, 5, pc, row, sizeof row);
        journal_blob b;
        assert_int_equal(journal_encode(&r, &b, err, sizeof err), GS_OK);
        assert_int_equal(journal_append(j, &b, err, sizeof err), GS_OK);
        journal_blob_free(&b);
        assert_int_equal(journal_close(j, err, sizeof err), GS_OK);
        c.n = 0;
        assert_int_equal(journal_scan(path, &h, check_record, &c, &good, &torn, err, sizeof err), GS_OK);
        assert_int_equal(c.n, 6);
        assert_int_equal(torn, 0);
        unlink(path);
    }
}

static void test_corrupt_record(void **state)
{
    (void)state;
    long ends[5];
    char err[512];
    write_journal(5, ends);
    /* flip one byte inside record 2: its CRC fails, records 0 and 1 remain */
    FILE *fp = fopen(path, "r+b");
    assert_non_null(fp);
    fseek(fp, ends[1] + 20, SEEK_SET);
    int ch = fgetc(fp);
    fseek(fp, ends[1] + 20, SEEK_SET);
    fputc(ch ^ 0x40, fp);
    fclose(fp);
    journal_header h;
    scan_ctx c = {0};
    long good, torn;
    assert_int_equal(journal_scan(path, &h, check_record, &c, &good, &torn, err, sizeof err), GS_OK);
    assert_int_equal(c.n, 2);
    assert_int_equal(good, ends[1]);
    unlink(path);
    /* not a journal at all */
    snprintf(path, sizeof path, "/tmp/gs_test_journal_XXXXXX");
    int fd = mkstemp(path);
    assert_int_equal(write(fd, "hello, world", 12), 12);
    close(fd);
    assert_int_equal(journal_scan(path, &h, NULL, NULL, NULL, NULL, err, sizeof err), GS_ERR_INPUT);
    unlink(path);
}

/* Every single flipped bit of the header makes the journal refused as a whole: never read
 * as another shard, unit count or spec. */
static void test_corrupt_header(void **state)
{
    (void)state;
    long ends[3];
    char err[512];
    write_journal(3, ends);
    unsigned char orig[JOURNAL_HEADER_BYTES];
    FILE *fp = fopen(path, "r+b");
    assert_non_null(fp);
    assert_int_equal(fread(orig, 1, sizeof orig, fp), sizeof orig);
    journal_header h;
    assert_int_equal(journal_read_header(path, &h, err, sizeof err), GS_OK);
    for (int byte = 0; byte < JOURNAL_HEADER_BYTES; byte++)
        for (int bit = 0; bit < 8; bit++) {
            unsigned char bad = (unsigned char)(orig[byte] ^ (1u << bit));
            fseek(fp, byte, SEEK_SET);
            fputc(bad, fp);
            fflush(fp);
            scan_ctx c = {0};
            assert_int_equal(journal_scan(path, &h, check_record, &c, NULL, NULL, err, sizeof err), GS_ERR_INPUT);
            assert_int_equal(c.n, 0);
            assert_true(strstr(err, "corrupt journal") || strstr(err, "not a gearsweep journal"));
            assert_int_equal(journal_read_header(path, &h, err, sizeof err), GS_ERR_INPUT);
            fseek(fp, byte, SEEK_SET);
            fputc(orig[byte], fp);
            fflush(fp);
        }
    fclose(fp);
    /* restored, it reads again */
    scan_ctx c = {0};
    assert_int_equal(journal_scan(path, &h, check_record, &c, NULL, NULL, err, sizeof err), GS_OK);
    assert_int_equal(c.n, 3);
    unlink(path);
}

/* A journal on /dev/full (every flush fails with ENOSPC, as on a full disk), and in *b the
 * encoded record `index` to append to it. */
static journal *open_on_full_disk(int index, journal_blob *b)
{
    journal *j;
    char err[512];
    assert_int_equal(journal_open_append(&j, "/dev/full", err, sizeof err), GS_OK);
    journal_record r;
    double pc[4 * JOURNAL_PC_COLS];
    char row[64];
    make_record(&r, index, pc, row, sizeof row);
    assert_int_equal(journal_encode(&r, b, err, sizeof err), GS_OK);
    return j;
}

static void test_write_error_is_sticky(void **state)
{
    (void)state;
    journal_blob b;
    journal *j = open_on_full_disk(3, &b);
    char err[512];
    assert_int_equal(journal_append(j, &b, err, sizeof err), GS_ERR_IO);
    char first[512];
    snprintf(first, sizeof first, "%s", err);
    assert_non_null(strstr(first, "/dev/full"));
    /* later appends fail with the first error, without writing */
    assert_int_equal(journal_append(j, &b, err, sizeof err), GS_ERR_IO);
    assert_string_equal(err, first);
    journal_blob_free(&b);
    assert_int_equal(journal_close(j, err, sizeof err), GS_ERR_IO);
}

static void test_unsynced_append_fails_at_sync(void **state)
{
    (void)state;
    /* an unsynced append only buffers: the full disk shows at journal_sync, and stays */
    journal_blob b;
    journal *j = open_on_full_disk(4, &b);
    char err[512];
    assert_int_equal(journal_append_unsynced(j, &b, err, sizeof err), GS_OK);
    assert_int_equal(journal_sync(j, err, sizeof err), GS_ERR_IO);
    char first[512];
    snprintf(first, sizeof first, "%s", err);
    assert_non_null(strstr(first, "/dev/full"));
    assert_int_equal(journal_append_unsynced(j, &b, err, sizeof err), GS_ERR_IO);
    assert_string_equal(err, first);
    journal_blob_free(&b);
    assert_int_equal(journal_close(j, err, sizeof err), GS_ERR_IO);
}

static void test_crc32_known_value(void **state)
{
    (void)state;
    /* the standard check value of CRC-32/IEEE: crc("123456789") = 0xCBF43926 */
    assert_int_equal(journal_crc32("123456789", 9), 0xCBF43926u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trip),          cmocka_unit_test(test_torn_tail),
        cmocka_unit_test(test_corrupt_record),      cmocka_unit_test(test_write_error_is_sticky),
        cmocka_unit_test(test_unsynced_append_fails_at_sync),
        cmocka_unit_test(test_crc32_known_value),   cmocka_unit_test(test_corrupt_header),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
