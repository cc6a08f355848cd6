#!/usr/bin/env bash
# test.sh — installs the Debian packages, builds and runs the whole test suite through ctest.
#   tools/test.sh            Release build (-O3 -march=native, OpenMP) in build/release
#   tools/test.sh --asan     Debug + AddressSanitizer + UndefinedBehaviorSanitizer in build/asan (all but the
#                            Slurm runner's test, label "slurm")
#   tools/test.sh --tsan     ThreadSanitizer build in build/tsan, running the tests labelled "tsan" (the lock-free
#                            code with threads sharing one mapping)
#   tools/test.sh --cluster  the cluster preset's portable build (-march=x86-64-v3) in build/cluster, running the
#                            tests labelled "portable" (AVX-512 only in the kernels; the build on an AVX2 CPU, qemu)
# Extra arguments after the preset go to ctest (e.g. -R Renderer). Never downloads anything but Debian packages.
set -euo pipefail
cd "$(dirname "$0")/.."

preset=release
case "${1:-}" in
  --asan) preset=asan; shift; set -- -LE slurm "$@" ;;  # the Slurm runner's test: Release only
  --tsan) preset=tsan; shift; set -- -L tsan "$@" ;;
  --cluster) preset=cluster; shift; set -- -L portable "$@" ;;
esac

bash tools/setup.sh
cmake --preset "$preset" -DBUILD_TESTING=ON >/dev/null
cmake --build --preset "$preset" -j "$(nproc)"
ctest --preset "$preset" -j "$(nproc)" --no-tests=error "$@"
