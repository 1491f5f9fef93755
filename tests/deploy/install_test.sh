#!/bin/bash
# An installed prefix as a rig program's author uses it:
#   install_test.sh BUILD_DIR SOURCE_DIR CONTROLLER.json
# installs BUILD_DIR into a temporary prefix P, then checks
#   - P/bin (hydtune and the programs it runs), the header, the libraries, the CMake and
#     pkg-config files are there, and P/bin/hydtune runs hydtune-optimize from P/bin;
#   - a C program built with `pkg-config --cflags --libs hydtune-runtime` runs;
#   - a CMake project with find_package(hydtune) builds (shared and static C, and a C++
#     program on hydtune::deploy) and runs, the C++ one giving the C one's command;
#   - the Python package imports from P/lib/python3/dist-packages (when it was built);
#   - ldd of P/lib/libhydtune_runtime.so shows no solver (check_runtime_symbols.sh).
set -euo pipefail
build=$1 src=$2 ctl=$3
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
P=$tmp/prefix
cmake --install "$build" --prefix "$P" > "$tmp/install.log"
for f in bin/hydtune bin/hydtune-identify bin/hydtune-optimize bin/hydtune_deploy_demo \
         include/hydtune/hydtune_runtime.h lib/libhydtune_runtime.so lib/libhydtune_runtime.a \
         lib/cmake/hydtune/hydtuneConfig.cmake lib/cmake/hydtune/hydtuneConfigVersion.cmake \
         lib/pkgconfig/hydtune-runtime.pc lib/libhydtune_deploy_cxx.a \
         include/hydtune/cxx/deploy/runtime.h; do
  [ -e "$P/$f" ] || { echo "FAIL: $P/$f not installed"; exit 1; }
done
"$P/bin/hydtune" --version
"$P/bin/hydtune" optimize --help > /dev/null   # found next to hydtune in P/bin
echo "== pkg-config"
export PKG_CONFIG_PATH=$P/lib/pkgconfig
flags=$(pkg-config --cflags --libs hydtune-runtime)
echo "cc $flags"
cc -std=c99 -pedantic -Wall -Werror "$here/c_smoke.c" -o "$tmp/smoke_pc" $flags -lm \
   -Wl,-rpath,"$P/lib"
"$tmp/smoke_pc" "$ctl"
echo "== find_package(hydtune)"
cmake -S "$here/find_package_project" -B "$tmp/rig" -DCMAKE_PREFIX_PATH="$P" \
      -DSMOKE_SOURCE="$here/c_smoke.c" -DCMAKE_BUILD_RPATH="$P/lib" > "$tmp/rig.log" ||
  { cat "$tmp/rig.log"; exit 1; }
cmake --build "$tmp/rig" > "$tmp/rig_build.log" || { cat "$tmp/rig_build.log"; exit 1; }
"$tmp/rig/rig_c" "$ctl" | tee "$tmp/rig_c.out"
"$tmp/rig/rig_static" "$ctl"
# The C++ runtime (hydtune::deploy) gives the C ABI's last command, to the last digit.
"$tmp/rig/rig_cxx" "$ctl" | tee "$tmp/rig_cxx.out"
cmp "$tmp/rig_c.out" "$tmp/rig_cxx.out" || { echo "FAIL: rig_cxx and rig_c differ"; exit 1; }
grep -q hydtune <<< "$(ldd "$tmp/rig/rig_cxx")" && { echo "FAIL: rig_cxx loads the .so"; exit 1; }
grep -q hydtune <<< "$(ldd "$tmp/rig/rig_static")" && { echo "FAIL: rig_static loads the .so"; exit 1; }
py=$P/lib/python3/dist-packages
if [ -d "$py/hydtune" ]; then
  echo "== the Python package from P"
  PYTHONPATH=$py /usr/bin/python3 -c "
import hydtune, sys
rt = hydtune.Runtime(sys.argv[1])
print('hydtune', hydtune.__version__, 'from', hydtune.__file__, 'T =', rt.sample_period)
assert hydtune.__file__.startswith(sys.argv[2])" "$ctl" "$py"
fi
[ -x "$P/bin/hydtune_rt_loop" ] || { echo "FAIL: bin/hydtune_rt_loop not installed"; exit 1; }
echo "== no solver"
bash "$here/check_runtime_symbols.sh" "$P/lib"
echo "install_test: ok"
