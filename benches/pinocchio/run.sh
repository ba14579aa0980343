#!/usr/bin/env bash
# Pinocchio C++ reference timings next to closedchain's, on the shipped arms.
#
#   benches/pinocchio/run.sh [--iterations N] [--prebuilt]
#
# Needs Python with the `pin` wheel (PYTHON, default: python3 of the active venv). The wheel
# ships Pinocchio's headers and libraries in a cmeel prefix; Eigen's and urdfdom-headers'
# headers come from the cmeel-eigen / cmeel-urdfdom-headers packages (pin's build extras),
# installed here with pip when missing. bench_pinocchio.cpp is compiled header-only
# (g++ -O3 -march=native -DNDEBUG), so Pinocchio's algorithms get the same machine flags as
# ours; with --prebuilt a second binary calls the wheel's precompiled libpinocchio_default
# instead (PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION), as a plain `pip install pin` user gets.
#
# For each arm it runs `closedchain bench --json` and then bench_pinocchio, one after the
# other, and prints one JSON line per (arm, implementation). Then, for the closed chains
# panda+panda and ur5+ur5 of benches/benches/closed_chain.rs, it writes the pair and its states
# (the cc-benches example closed_chain_pair), times our forward dynamics and control step (the
# example profile_calls) and Pinocchio's constraintDynamics on the same chain and states
# (bench_pinocchio --closed-chain, which also checks its q̈ against ours), one JSON line each.
# The derivatives (issue 15): our rnea_derivatives (closedchain bench) against
# computeRNEADerivatives, and our forward_dynamics_derivatives (profile_calls; Example 2 and,
# with _example3, Moore–Penrose) against
# constraintDynamics + computeConstraintDynamicsDerivatives.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
iterations=200000
prebuilt=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --iterations) iterations="$2"; shift 2 ;;
    --prebuilt) prebuilt=1; shift ;;
    *) echo "usage: $0 [--iterations N] [--prebuilt]" >&2; exit 2 ;;
  esac
done

py="${PYTHON:-python3}"
site="$("$py" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
prefix="$site/cmeel.prefix"
if [[ ! -f "$prefix/include/pinocchio/config.hpp" ]]; then
  echo "no Pinocchio headers under $prefix: install the pin wheel (pip install pin) in $py's environment" >&2
  exit 1
fi
if [[ ! -d "$prefix/include/eigen3" || ! -d "$prefix/include/urdfdom_headers" ]]; then
  echo "installing Eigen and urdfdom headers (cmeel-eigen, cmeel-urdfdom-headers)" >&2
  "$py" -m pip install --quiet "cmeel-eigen>=3.4.1" "cmeel-urdfdom-headers>=3"
fi

out="$root/target/pinocchio"
mkdir -p "$out"
# Compile definitions from pinocchio's exported CMake targets (pinocchioTargets.cmake).
# The wheel's libraries are built for baseline x86-64 (16-byte Eigen alignment, plain malloc);
# the Model that libpinocchio_parsers builds is freed in our translation unit, so with
# -march=native (AVX-512: Eigen would align to 64 bytes and free through its own aligned
# allocator) we must keep Eigen's heap ABI: EIGEN_MAX_ALIGN_BYTES=16 and
# EIGEN_MALLOC_ALREADY_ALIGNED=1. Without them the program crashes in ~ModelTpl (free()).
# The code still uses AVX/AVX-512 instructions, with unaligned loads. (-Wno-stringop-overread:
# GCC 12 false positives on Eigen's AVX-512 stores into 6-row blocks.)
flags=(
  -std=c++17 -O3 -march=native -DNDEBUG -DEIGEN_MAX_ALIGN_BYTES=16 -DEIGEN_MALLOC_ALREADY_ALIGNED=1
  -Wno-stringop-overread
  -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS
  -DBOOST_FUSION_INVOKE_MAX_ARITY=12
  -DPINOCCHIO_WITH_URDFDOM -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3
  -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0 -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0
  -isystem "$prefix/include" -isystem "$prefix/include/eigen3" -isystem "$prefix/include/urdfdom_headers"
)
libs=(-L"$prefix/lib" -Wl,-rpath,"$prefix/lib" -lpinocchio_parsers -lpinocchio_default -lurdfdom_model)
src="$here/bench_pinocchio.cpp"
script="$here/run.sh"
stale() { [[ ! -x "$1" || "$src" -nt "$1" || "$script" -nt "$1" ]]; }
if stale "$out/bench_pinocchio"; then
  echo "compiling $out/bench_pinocchio" >&2
  g++ "${flags[@]}" "$src" -o "$out/bench_pinocchio" "${libs[@]}"
fi
if [[ $prebuilt == 1 ]] && stale "$out/bench_pinocchio_prebuilt"; then
  echo "compiling $out/bench_pinocchio_prebuilt" >&2
  g++ "${flags[@]}" -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION "$src" -o "$out/bench_pinocchio_prebuilt" "${libs[@]}"
fi

echo "building closedchain (release)" >&2
(cd "$root" && cargo build --release --quiet -p cc-cli && cargo build --release --quiet -p cc-benches --examples)
cli="$root/target/release/closedchain"

echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) CPUs; load: $(cut -d' ' -f1-3 /proc/loadavg)" >&2
for arm in "ur5 tool0" "panda panda_hand_tcp"; do
  set -- $arm
  urdf="$root/models/$1.urdf"
  ours="$("$cli" bench --urdf "$urdf" --tip "$2" --iterations "$iterations" --json)"
  echo "{\"arm\": \"$1\", \"impl\": \"closedchain\", \"timings\": $ours}"
  theirs="$("$out/bench_pinocchio" "$urdf" "$2" --iterations "$iterations")"
  echo "{\"arm\": \"$1\", \"impl\": \"pinocchio\", \"timings\": $theirs}"
  if [[ $prebuilt == 1 ]]; then
    theirs="$("$out/bench_pinocchio_prebuilt" "$urdf" "$2" --iterations "$iterations")"
    echo "{\"arm\": \"$1\", \"impl\": \"pinocchio-prebuilt\", \"timings\": $theirs}"
  fi
done

examples="$root/target/release/examples"
for pair in "panda panda" "ur5 ur5"; do
  set -- $pair
  file="$out/pair_$1_$2.txt"
  "$examples/closed_chain_pair" "$1" "$2" > "$file"
  for call in forward_dynamics control_step forward_dynamics_derivatives forward_dynamics_derivatives_example3; do
    ours="$("$examples/profile_calls" "$1+$2/$call" "$((iterations / 2))" --json)"
    echo "{\"pair\": \"$1+$2\", \"impl\": \"closedchain\", \"timings\": $ours}"
  done
  theirs="$("$out/bench_pinocchio" --closed-chain "$file" --iterations "$((iterations / 2))")"
  echo "{\"pair\": \"$1+$2\", \"impl\": \"pinocchio\", \"timings\": $theirs}"
done
