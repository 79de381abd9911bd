#!/bin/sh
# Replays every fuzz target's committed corpus (fixtures/fuzz/NAME/) with
# the plain-program build: inputs that must be rejected, and a few valid ones.
set -u
B=${B:-build}
pass=0; fail=0
for t in api index_load readers tf; do
    if "$B/fuzz/replay_$t" "fixtures/fuzz/$t" > "$B/fuzz/replay_$t.log" 2>&1; then
        pass=$((pass + 1)); tail -n 1 "$B/fuzz/replay_$t.log"
    else
        fail=$((fail + 1)); echo "FAIL replay $t:"; tail -n 20 "$B/fuzz/replay_$t.log"
    fi
done
echo "fuzz replay: $pass passed, $fail failed"
[ "$fail" = 0 ]
