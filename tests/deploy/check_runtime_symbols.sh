#!/bin/bash
# The runtime library links no solver and exports only the C ABI:
#   check_runtime_symbols.sh LIBDIR
# - ldd of libhydtune_runtime.so names no SUNDIALS, Ceres, NLopt (nor glog, BLAS, ...);
# - its dynamic symbol table defines hydtune_* functions only (C++ symbols hidden);
# - the archive libhydtune_runtime.a references no solver symbol.
set -euo pipefail
dir=$1
so=$dir/libhydtune_runtime.so
a=$dir/libhydtune_runtime.a
fail=0
solver='sundials|ceres|nlopt|glog|gflags|blas|lapack|suitesparse|cholmod|metis'
if ldd "$so" | grep -Ei "$solver"; then
  echo "FAIL: $so links a solver (above)"; fail=1
fi
exported=$(nm -D --defined-only "$so" | awk '$2 ~ /[TDBRVW]/ {print $3}' | sort -u)
other=$(echo "$exported" | grep -v '^hydtune_' | grep -v '^HYDTUNE_' | grep -v '^$' || true)
if [ -n "$other" ]; then
  echo "FAIL: $so exports symbols outside the C ABI:"; echo "$other" | head -20; fail=1
fi
for f in hydtune_runtime_load hydtune_runtime_free hydtune_runtime_start hydtune_runtime_reset \
         hydtune_runtime_step hydtune_runtime_step_setpoint hydtune_runtime_sample_period \
         hydtune_version; do
  # A here-string, not `echo | grep -q`: under pipefail that fails when grep quits (on its
  # match) before echo has written its last line, as it did once on a loaded machine.
  grep -qx "$f" <<< "$exported" || { echo "FAIL: $so does not export $f"; fail=1; }
done
if nm -u "$a" 2>/dev/null | grep -E 'CVode|ARKStep|N_V[A-Z]|SUN[A-Z]|ceres|nlopt'; then  # case-sensitive: ASan's __asan_version is no N_V
  echo "FAIL: $a references a solver symbol (above)"; fail=1
fi
# The archive: hydtune's C++ functions are local (a few unique template statics remain).
cxx=$(nm -g --defined-only "$a" | awk '$2 ~ /[TDBR]/ {print $3}' | grep -v '^hydtune_' || true)
if [ -n "$cxx" ]; then
  echo "FAIL: $a defines global symbols outside the C ABI:"; echo "$cxx" | head -20; fail=1
fi
echo "exported: $(echo "$exported" | wc -l) symbols, all hydtune_*; ldd:"
ldd "$so" | sed 's/^/  /'
exit $fail
