#!/usr/bin/env bash
# Runs the same short simulated survey with the native and the cross-built
# (aarch64, under qemu) tunnelslam and compares their optimised trajectories
# (trajectory_ggo.tum): the same keyframes at the same stamps, positions
# within TOL_M metres and quaternion components within TOL_Q.
#   toolchains/compare-native-cross.sh NATIVE_EXE CROSS_EXE
# Environment: TSLAM_SYSROOT (the sysroot qemu loads from; default
# sysroot-arm64 beside the checkout), DURATION (s, default 20), TOL_M
# (default 1e-3), TOL_Q (default 1e-5), KEEP (a folder to keep the runs in).
set -euo pipefail
[ $# -eq 2 ] || { sed -n '2,10p' "$0"; exit 2; }
native="$1"
cross="$2"
here="$(cd "$(dirname "$0")/.." && pwd)"
sysroot="${TSLAM_SYSROOT:-$(dirname "$here")/sysroot-arm64}"
duration="${DURATION:-20}"
tol_m="${TOL_M:-1e-3}"
tol_q="${TOL_Q:-1e-5}"
work="${KEEP:-$(mktemp -d)}"
[ -n "${KEEP:-}" ] || trap 'rm -rf "$work"' EXIT
mkdir -p "$work"

args=(run --duration "$duration" --no-export --quiet)
start=$(date +%s%N)
"$native" "${args[@]}" --out "$work/native" >"$work/native.log"
mid=$(date +%s%N)
qemu-aarch64 -L "$sysroot" "$cross" "${args[@]}" --out "$work/cross" >"$work/cross.log"
end=$(date +%s%N)
echo "compare-native-cross: ${duration} s survey: native $(( (mid - start) / 1000000 )) ms, cross under qemu $(( (end - mid) / 1000000 )) ms"

# TUM lines: t x y z qx qy qz qw. A quaternion and its negation are the same rotation.
awk -v tol_m="$tol_m" -v tol_q="$tol_q" '
  function abs(v) { return v < 0 ? -v : v }
  FNR == NR { if ($1 !~ /^#/) { n1++; for (i = 1; i <= 8; i++) a[n1, i] = $i }; next }
  $1 !~ /^#/ {
    n2++
    if (n2 > n1) next
    if ($1 != a[n2, 1]) { printf "keyframe %d: stamp %s (native) vs %s (cross)\n", n2, a[n2, 1], $1; bad = 1 }
    for (i = 2; i <= 4; i++) if (abs($i - a[n2, i]) > dm) dm = abs($i - a[n2, i])
    s = ($5 * a[n2, 5] + $6 * a[n2, 6] + $7 * a[n2, 7] + $8 * a[n2, 8]) < 0 ? -1 : 1
    for (i = 5; i <= 8; i++) if (abs(s * $i - a[n2, i]) > dq) dq = abs(s * $i - a[n2, i])
  }
  END {
    printf "compare-native-cross: %d keyframes native, %d cross; max position difference %.3g m, max quaternion difference %.3g\n", n1, n2, dm, dq
    if (n1 != n2 || n1 == 0 || bad || dm > tol_m || dq > tol_q) { print "compare-native-cross: FAILED (tolerance " tol_m " m, " tol_q ")"; exit 1 }
    print "compare-native-cross: passed"
  }' "$work/native/trajectory_ggo.tum" "$work/cross/trajectory_ggo.tum"
