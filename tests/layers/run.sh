#!/usr/bin/env bash
# tests/layers/run.sh CHECK DIR: runs the layer check (tools/check_layers.py) on each fixture
# tree under DIR and requires what its EXPECT file says: PASS (exit 0), or exit 1 with the
# EXPECT line among the problems it prints. Each failing fixture plants one fault (an upward
# include, a header name in two folders, an unknown header, a non-bare include, a file
# outside the folders), so the check is shown able to fail on each.
set -u
check=$1
dir=$2
bad=0
for t in "$dir"/*/; do
    t=${t%/}
    name=$(basename "$t")
    want=$(cat "$t/EXPECT")
    out=$(python3 "$check" "$t" 2>&1)
    rc=$?
    if [ "$want" = PASS ]; then
        if [ $rc -ne 0 ]; then echo "FAIL $name: exit $rc, expected 0: $out"; bad=1; else echo "ok   $name: passes"; fi
    elif [ $rc -ne 1 ]; then
        echo "FAIL $name: exit $rc, expected 1: $out"; bad=1
    elif ! grep -qF -- "$want" <<<"$out"; then
        echo "FAIL $name: output lacks \"$want\": $out"; bad=1
    else
        echo "ok   $name: fails as it should ($want)"
    fi
done
exit $bad
