#!/bin/bash
# CPack's .deb: deb_test.sh BUILD_DIR. Builds it in a temporary directory and checks that it
# holds the programs, the header, the libraries and the CMake and pkg-config files under /usr.
set -euo pipefail
build=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
(cd "$tmp" && cpack --config "$build/CPackConfig.cmake" -G DEB > cpack.log) ||
  { cat "$tmp/cpack.log"; exit 1; }
deb=$(ls "$tmp"/*.deb)
dpkg-deb -I "$deb" | grep -E '^ (Package|Version|Depends):'
dpkg-deb -c "$deb" > "$tmp/files"
for f in usr/bin/hydtune usr/bin/hydtune-optimize usr/bin/hydtune-identify \
         usr/include/hydtune/hydtune_runtime.h usr/lib/libhydtune_runtime.so \
         usr/lib/libhydtune_runtime.a usr/lib/cmake/hydtune/hydtuneConfig.cmake \
         usr/lib/pkgconfig/hydtune-runtime.pc usr/lib/libhydtune_deploy_cxx.a \
         usr/include/hydtune/cxx/deploy/runtime.h; do
  grep -q "\./$f\$\|\./$f " "$tmp/files" || { echo "FAIL: $f not in $deb"; exit 1; }
done
pc=$(dpkg-deb --fsys-tarfile "$deb" | tar -xO ./usr/lib/pkgconfig/hydtune-runtime.pc)
grep -qx 'prefix=/usr' <<< "$pc" ||  # not a pipe into grep -q: under pipefail an early quit fails it
  { echo "FAIL: the .pc's prefix is not /usr"; exit 1; }
echo "deb_test: ok ($(basename "$deb"))"
