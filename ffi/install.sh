#!/usr/bin/env bash
# Installs libtd_transfer (static and shared), the C and C++ headers and a pkg-config
# file under PREFIX:
#   PREFIX/include/td_transfer.h, PREFIX/include/td_transfer.hpp
#   PREFIX/lib/libtd_transfer.a, PREFIX/lib/libtd_transfer.so.VERSION with the links
#   libtd_transfer.so.MAJOR (its SONAME) and libtd_transfer.so
#   PREFIX/lib/pkgconfig/td_transfer.pc
# Usage: bash ffi/install.sh PREFIX   (builds the ffi crate in release first)
set -euo pipefail
if [ $# -ne 1 ]; then
  echo "usage: $0 PREFIX" >&2
  exit 2
fi
cd "$(dirname "$0")/.."
prefix=$1
mkdir -p "$prefix"
prefix=$(cd "$prefix" && pwd)

cargo build -q -p td-transfer-ffi --release
target=${CARGO_TARGET_DIR:-target}/release
version=$(sed -n '/^\[workspace.package\]/,/^\[/s/^version *= *"\(.*\)"/\1/p' Cargo.toml)

install -d "$prefix/include" "$prefix/lib/pkgconfig"
install -m 644 include/td_transfer.h include/td_transfer.hpp "$prefix/include/"
install -m 644 "$target/libtd_transfer.a" "$prefix/lib/"
# The shared library as libtd_transfer.so.MAJOR.MINOR.PATCH, with the link of its SONAME
# (libtd_transfer.so.MAJOR, what a host records and the loader looks for) and the link
# the linker's -ltd_transfer finds.
major=${version%%.*}
install -m 755 "$target/libtd_transfer.so" "$prefix/lib/libtd_transfer.so.$version"
ln -sfn "libtd_transfer.so.$version" "$prefix/lib/libtd_transfer.so.$major"
ln -sfn "libtd_transfer.so.$major" "$prefix/lib/libtd_transfer.so"

# Libs.private: the system libraries the Rust standard library in the static archive
# needs (rustc --print native-static-libs on Linux/glibc), less its -lgcc_s: the unwinder
# comes with the compiler driver (gcc and clang link libgcc_s as needed, and libgcc_eh
# for -static), and naming libgcc_s, of which there is no static archive, makes
# `cc -static ... $(pkg-config --static --libs td_transfer)` fail (issue 17, D9).
cat > "$prefix/lib/pkgconfig/td_transfer.pc" <<PC
prefix=$prefix
libdir=\${prefix}/lib
includedir=\${prefix}/include

Name: td_transfer
Description: Value-Addition transfer learning for Sarsa(lambda) over tile coding (C API)
Version: $version
Cflags: -I\${includedir}
Libs: -L\${libdir} -ltd_transfer
Libs.private: -lutil -lrt -lpthread -lm -ldl -lc
PC
echo "installed td_transfer $version under $prefix"
