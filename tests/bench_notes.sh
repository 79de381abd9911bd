#!/bin/sh
# bench/embed_notes.sh (make bench-notes): the committed report embeds the
# committed notes, a new copy of the notes replaces the old one and nothing
# else, and a report it cannot place the notes in is left untouched.
set -u
fail=0; pass=0
ok() { pass=$((pass + 1)); }
bad() { echo "FAIL bench notes: $*"; fail=$((fail + 1)); }
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
embed() { sh bench/embed_notes.sh "$@" 2>"$tmp/err"; }

# The committed bench/paper.md carries the committed bench/discussion.md.
cp bench/paper.md "$tmp/paper.md"
if embed "$tmp/paper.md" bench/discussion.md && cmp -s "$tmp/paper.md" bench/paper.md; then ok; else
    bad "bench/paper.md does not embed the current bench/discussion.md (run make bench-notes)"; fi

# A new copy replaces the old one: the lines around it stay as they were.
printf '# report\n\n| table |\n\n### Notes\nold line 1\nold line 2\n\n## The paper'"'"'s figures beside ours (x)\n\nrest\n' \
    > "$tmp/r.md"
printf '### Notes\nnew line\n' > "$tmp/n.md"
printf '# report\n\n| table |\n\n### Notes\nnew line\n\n## The paper'"'"'s figures beside ours (x)\n\nrest\n' \
    > "$tmp/want.md"
if embed "$tmp/r.md" "$tmp/n.md" && cmp -s "$tmp/r.md" "$tmp/want.md"; then ok; else
    bad "re-embedding gave:"; cat "$tmp/r.md"; fi
# and again: the same report
if embed "$tmp/r.md" "$tmp/n.md" && cmp -s "$tmp/r.md" "$tmp/want.md"; then ok; else
    bad "re-embedding twice changed the report"; fi

# Nowhere to put them: an error, and the report as it was.
printf '# report\n### Other\ntext\n## The paper'"'"'s figures beside ours\n' > "$tmp/bad1.md"
printf '# report\n### Notes\ntext\n' > "$tmp/bad2.md"
for f in bad1 bad2; do
    cp "$tmp/$f.md" "$tmp/$f.orig"
    if embed "$tmp/$f.md" "$tmp/n.md"; then bad "$f: accepted a report without its markers"
    elif ! grep -q 'embed_notes:' "$tmp/err"; then bad "$f: no message"
    elif ! cmp -s "$tmp/$f.md" "$tmp/$f.orig"; then bad "$f: the report changed"
    else ok; fi
done
if embed "$tmp/r.md" "$tmp/missing.md"; then bad "accepted notes that do not exist"
elif ! cmp -s "$tmp/r.md" "$tmp/want.md"; then bad "missing notes changed the report"
else ok; fi
ls "$tmp" | grep -q '\.tmp\.' && bad "left a temporary file behind"

echo "bench notes: $pass passed, $fail failed"
[ "$fail" = 0 ]
