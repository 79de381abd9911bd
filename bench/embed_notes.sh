#!/bin/sh
# bench/embed_notes.sh [REPORT [NOTES]] -- `make bench-notes`: puts the
# hand-written notes (default bench/discussion.md) into the report (default
# bench/paper.md) in place of the copy the last `make bench` embedded, so
# new notes need no new measurement. The tables and figures stay as that
# run left them.
#
# paper_bench writes the notes after the time-model table and before the
# heading "## The paper's figures beside ours"; the notes' first line (their
# own heading) marks where they start. The report is replaced only once
# the new one is whole.
set -eu
report=${1:-bench/paper.md}
notes=${2:-bench/discussion.md}
after='## The paper'"'"'s figures beside ours'
for f in "$report" "$notes"; do
    [ -r "$f" ] || { echo "embed_notes: cannot read $f" >&2; exit 1; }
done
first=$(head -n 1 "$notes")
if [ -z "$first" ] || ! grep -qxF "$first" "$report"; then
    echo "embed_notes: $report has no embedded notes starting with the first line of $notes" >&2
    exit 1
fi
if ! grep -q "^$after" "$report"; then
    echo "embed_notes: $report has no heading \"$after\" after its notes" >&2
    exit 1
fi
tmp="$report.tmp.$$"
trap 'rm -f "$tmp"' EXIT
# state 0: before the notes; 1: inside the old copy (dropped); 2: after it.
awk -v first="$first" -v notes="$notes" -v after="$after" '
    state == 0 && $0 == first {
        while ((getline line < notes) > 0) print line
        print ""
        state = 1
        next
    }
    state == 1 && index($0, after) == 1 { state = 2 }
    state != 1 { print }
    END { if (state != 2) exit 1 }' "$report" > "$tmp" || {
    echo "embed_notes: could not rewrite $report" >&2
    exit 1
}
mv "$tmp" "$report"
trap - EXIT
