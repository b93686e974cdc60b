#!/usr/bin/env bash
# Runs an experiment's cells one at a time from a copy of the release binary at nice 19 and
# commits each cell's result files as soon as the cell ends, so that a session that stops
# without warning loses at most the cell in progress (its run folder resumes it).
#
#   scripts/run-cells.sh brightness cpu2 [more experiment flags...]
#   scripts/run-cells.sh budget cpu2
#
# Build first (`cargo build --release`); the copy lets the tree be rebuilt meanwhile.
set -euo pipefail
cd "$(dirname "$0")/.."
experiment="$1"
scale="$2"
shift 2
out="experiments/${experiment}-${scale}"
bin="$(mktemp -d)/gazeflow"
cp target/release/gazeflow "$bin"
echo "running ${experiment} at scale ${scale} from ${bin}"
while true; do
  log="$(nice -n 19 "$bin" experiment "$experiment" --scale "$scale" --cells 1 "$@" 2>&1 | tee /dev/stderr)"
  mkdir -p "$out"
  # Result files only: drives and run folders are remade from their seeds.
  paths=()
  for p in "$out"/cells "$out"/results.json "$out"/results.md "$out"/*.png "$out"/curve-*.json \
    "$out"/attention-*.json "$out"/superseded; do
    [ -e "$p" ] && paths+=("$p")
  done
  if [ "${#paths[@]}" -gt 0 ]; then
    git add -- "${paths[@]}"
    if ! git diff --cached --quiet -- "${paths[@]}"; then
      done_line="$(grep -Eo '[0-9]+ of [0-9]+ cells done' <<<"$log" | tail -1 || true)"
      for try in 1 2 3 4 5; do
        if git commit -q -m "experiments/${experiment}-${scale}: a cell done (${done_line:-all cells done})" -- "${paths[@]}"; then
          break
        fi
        sleep 5
      done
    fi
  fi
  grep -q 'cells done; run the same command again' <<<"$log" || break
done
echo "every cell of ${experiment} ${scale} is done"
