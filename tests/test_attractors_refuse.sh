#!/usr/bin/env bash
# tier: fast, threads=2
# test_attractors_refuse.sh — `gearsweep attractors DIR` groups only a finished, whole run:
# an unfinished run, a run whose journal lost records past a damaged byte, a lone shard and
# a directory where a run is working (run.lock held) are refused with exit 2, naming what is
# missing (and how many records were dropped), and nothing already written is changed; a
# finished run is grouped as before, and a torn tail after its last job is named, not
# silent.  `run --resume` says what it cut off too.
. "$(dirname "$0")/sweep_common.inc"

offsets() { # offsets DIR: the byte offset of every record of DIR/journal.bin, one a line
  /usr/bin/python3 - "$1/journal.bin" << 'EOF'
import struct, sys
data = open(sys.argv[1], "rb").read()
pos = 40
while pos + 8 <= len(data):
    print(pos)
    pos += 12 + struct.unpack_from("<I", data, pos + 4)[0]
EOF
}
untouched() { # untouched NAME DIR: no attractors.csv or basins.npy, the journal as copied
  [ -e "$2/attractors.csv" ] || [ -e "$2/basins.npy" ] && fail "$1: attractors wrote into $2"
  cmp -s "$2/journal.bin" "$2.journal" || fail "$1: $2/journal.bin changed"
  ls "$2" | grep -q '\.tmp\.' && fail "$1: temporaries left in $2"
  return 0
}

basins_spec "$T/b.ini" "900, 1000" "y_p = -30, 30" "x = -20, 20" "grid = 3, 3"
"$G" run "$T/b.ini" -o "$T/full" -j 2 --quiet || fail "run"
"$G" attractors "$T/full" > "$T/full.table" 2> /dev/null || fail "attractors of the finished run"
mapfile -t at < <(offsets "$T/full")
[ ${#at[@]} -eq 18 ] || fail "expected 18 records, found ${#at[@]}"

# a run stopped after 5 of its 18 jobs (what kill -9 leaves: records fsynced one by one)
cp -r "$T/full" "$T/cut"; rm "$T/cut/attractors.csv" "$T/cut/basins.npy"
truncate -s "${at[5]}" "$T/cut/journal.bin"; cp "$T/cut/journal.bin" "$T/cut.journal"
expect_refused "unfinished run" "the run is unfinished: 5 of its 18 jobs are in journal.bin" "$G" attractors "$T/cut"
untouched "unfinished run" "$T/cut"
truncate -s 40 "$T/cut/journal.bin"; cp "$T/cut/journal.bin" "$T/cut.journal"
expect_refused "empty journal" "0 of its 18 jobs are in journal.bin (job 0 is the first missing)" "$G" attractors "$T/cut"
untouched "empty journal" "$T/cut"
ok "an unfinished run (5 of 18 jobs, and none) refused, nothing written"

# one byte flipped in the body of record 8: it and the 9 after it are dropped, and said
cp -r "$T/full" "$T/flip"; rm "$T/flip/attractors.csv" "$T/flip/basins.npy"
printf '\377' | dd of="$T/flip/journal.bin" bs=1 seek=$((at[8] + 30)) conv=notrunc status=none
cp "$T/flip/journal.bin" "$T/flip.journal"
expect_refused "a damaged record" "8 of its 18 jobs are in journal.bin" "$G" attractors "$T/flip"
grep -qF "from byte ${at[8]}, were dropped: a record there is damaged or cut short, and 9 complete records after it" \
  "$T/err" || fail "the dropped records are not counted: $(cat "$T/err")"
untouched "a damaged record" "$T/flip"
ok "a byte flipped mid-journal: refused, naming the 10 records dropped (the damaged one and 9 after it)"

# a lone shard of three
"$G" run "$T/b.ini" -o "$T/shard" --shard 2/3 --quiet || fail "run shard 2/3"
cp "$T/shard/journal.bin" "$T/shard.journal"
expect_refused "a lone shard" "holds shard 2/3 of the sweep, not the whole run: merge the 3 shards" "$G" attractors "$T/shard"
untouched "a lone shard" "$T/shard"
ok "a lone shard refused"

# a run working in the directory (run.lock held): by a live run, then by flock(1)
basins_spec "$T/long.ini" "900, 1000" "y_p = -30, 30" "random = 40"
"$G" run "$T/long.ini" -o "$T/live" -j 1 --quiet 2> /dev/null & run_pid=$!
for _ in $(seq 300); do [ -s "$T/live/journal.bin" ] && [ "$(stat -c %s "$T/live/journal.bin")" -gt 40 ] && break; sleep 0.1; done
expect_refused "a live run" "another gearsweep run (or attractors) is working in this directory" \
  "$G" attractors "$T/live"
kill -TERM "$run_pid"; wait "$run_pid"
[ -e "$T/live/attractors.csv" ] && fail "attractors wrote into a live run's directory"
cp "$T/full/journal.bin" "$T/full.journal"
flock "$T/full/run.lock" sleep 30 & lock_pid=$!
for _ in $(seq 100); do flock -n "$T/full/run.lock" true 2> /dev/null || break; sleep 0.05; done
cp "$T/full/attractors.csv" "$T/full.csv"
expect_refused "run.lock held" "is working in this directory" "$G" attractors "$T/full"
kill "$lock_pid"; wait "$lock_pid" 2> /dev/null
cmp -s "$T/full/attractors.csv" "$T/full.csv" || fail "a refused attractors changed attractors.csv"
ok "a directory with run.lock held (a live run, flock) refused, nothing written"

# finished: grouped as before; a torn tail after the last job is named in a warning
cp -r "$T/full" "$T/again"
"$G" attractors "$T/again" > "$T/again.table" 2> /dev/null || fail "attractors again"
same "$T/full" "$T/again" attractors.csv basins.npy
printf 'GJCR\001\002' >> "$T/again/journal.bin"
"$G" attractors "$T/again" > /dev/null 2> "$T/err" || fail "attractors with a torn tail: $(cat "$T/err")"
grep -qF "warning: $T/again/journal.bin: the journal's last 6 bytes, from byte" "$T/err" || fail "torn tail not said: $(cat "$T/err")"
same "$T/full" "$T/again" attractors.csv basins.npy
ok "a finished run: the same attractors.csv and basins.npy; a torn tail after it is named"

# --resume of the damaged journal says what it cut, runs those jobs again, and ends as the full run
"$G" run "$T/b.ini" -o "$T/flip" --resume --quiet 2> "$T/err" || fail "resume the damaged journal: $(cat "$T/err")"
grep -qF "were cut off (a damaged or torn record, and 9 complete records after it)" "$T/err" || fail "resume: $(cat "$T/err")"
same "$T/full" "$T/flip" summary.csv poincare.npy
"$G" attractors "$T/flip" > /dev/null 2>&1 || fail "attractors after the resume"
same "$T/full" "$T/flip" attractors.csv basins.npy
ok "--resume says it cut 10 records, runs them again, and writes what the full run wrote"
echo "PASS: attractors refuses what is not a finished, whole run"
