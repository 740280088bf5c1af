#!/usr/bin/env bash
# tier: fast, threads=2
# test_sweep_write_error.sh — a write error (here: the file-size limit, standing in for a full
# disk) is sticky: the run stops cleanly with exit 1 and the error, keeps what it journaled,
# and a --resume once there is room completes it exactly as an uninterrupted run.
. "$(dirname "$0")/sweep_common.inc"
tiny_spec "$T/s.ini"
"$G" run "$T/s.ini" -o "$T/ref" --quiet || fail "reference run"
# SIGXFSZ ignored: writes past the limit fail with EFBIG instead of killing the process
( trap '' XFSZ; ulimit -f 12; exec "$G" run "$T/s.ini" -o "$T/full" -j 2 --quiet ) 2> "$T/full.err"; rc=$?
[ $rc -eq 1 ] || fail "write error: exit $rc ($(cat "$T/full.err"))"
grep -q "journal.bin: write failed" "$T/full.err" || fail "write error not reported: $(cat "$T/full.err")"
rows=$(tail -n +2 "$T/full/summary.csv" 2>/dev/null | wc -l)
[ "$rows" -lt 12 ] || fail "the run went on after the write error ($rows rows)"
"$G" run "$T/s.ini" -o "$T/full" --resume --quiet || fail "resume after the write error"
same "$T/ref" "$T/full" summary.csv poincare.npy
ok "write error: sticky, clean stop (exit 1), resumable"
