#!/usr/bin/env bash
# A/B timing of the default scenario's calls (the cc-benches example sim_calls: Simulator::evaluate,
# Simulator::step, both, the control step, the whole run without and with the log) between a base revision
# and the working tree.
#
#   benches/ab.sh [BASE_REV] [ROUNDS]      (defaults: HEAD, 5)
#
# On a shared machine single timings drift by 1.5× within minutes, so one run of each side
# says little about a change of a few per cent. Here both binaries run in turn, ROUNDS times,
# and the minimum of each side is printed with their ratio: drifts hit both sides alike. The
# base is built in a temporary worktree with its own target directory (a full build, a few
# minutes on 2 cores); calls the base's sim_calls does not have are left out.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
base="${1:-HEAD}"
rounds="${2:-5}"
tmp="$(mktemp -d)"
cleanup() {
  git -C "$root" worktree remove --force "$tmp/base" >/dev/null 2>&1 || true
  rm -rf "$tmp"
}
trap cleanup EXIT

git -C "$root" worktree add --detach "$tmp/base" "$base" >/dev/null
echo "building $base (base) and the working tree (new) ..." >&2
CARGO_TARGET_DIR="$tmp/target" cargo build --release --quiet --manifest-path "$tmp/base/Cargo.toml" \
  -p cc-benches --example sim_calls
cargo build --release --quiet --manifest-path "$root/Cargo.toml" -p cc-benches --example sim_calls
cp "$tmp/target/release/examples/sim_calls" "$tmp/a"
cp "$root/target/release/examples/sim_calls" "$tmp/b"

for ((r = 1; r <= rounds; r++)); do
  echo "round $r/$rounds" >&2
  "$tmp/a" | sed 's/^/base /' >>"$tmp/out"
  "$tmp/b" | sed 's/^/new /' >>"$tmp/out"
done

# Lines: "<side> <call> <min> <median>" and "<side> run (no log): <ms> ms min, ...".
awk '
  $2 == "call" { next }
  $2 == "run" && $3 == "(no" { key = "run (no log), ms"; v = $5 }
  $2 == "run" && $3 == "(log):" { key = "run (log), ms"; v = $4 }
  $2 != "run" { key = $2 " (min ns)"; v = $3 }
  { if (!(key in seen)) { order[++n] = key; seen[key] = 1 }
    k = $1 SUBSEP key
    if (!(k in best) || v + 0 < best[k]) best[k] = v + 0 }
  END {
    printf "%-24s %12s %12s %8s\n", "", "base", "new", "new/base"
    for (i = 1; i <= n; i++) {
      key = order[i]; a = ((("base" SUBSEP key) in best) ? best["base" SUBSEP key] : "")
      b = ((("new" SUBSEP key) in best) ? best["new" SUBSEP key] : "")
      if (a == "" || b == "") continue
      printf "%-24s %12.1f %12.1f %8.3f\n", key, a, b, b / a
    }
  }' "$tmp/out"
