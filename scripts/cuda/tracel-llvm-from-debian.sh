#!/usr/bin/env bash
# Installs the LLVM 23 that burn's CUDA backend links (cubecl-llvm, through tracel-llvm-bundler) from
# Debian's llvm-23-dev package, for machines that reach a Debian mirror but not GitHub, where the
# bundler's build script would download its own bundle. It fills the folder the bundler looks in,
# ~/.local/share/tracel/tracel-llvm-23.1.0-4 (the XDG data folder), with:
#   lib/      the package's static LLVM libraries, plus a small C library for the five glibc 2.38
#             functions (__isoc23_strtol and kin) that Debian's newer build calls, for older glibcs;
#   (and a libzstd.so link to the runtime libzstd.so.1 when no libzstd-dev is installed);
#   include/  the package's headers, with the target lists cut to X86 and NVPTX (what cubecl uses);
#   bin/llvm-config  a script that answers the bundler's questions (the package's own binary needs
#             glibc 2.38);
# and the bundler's "installed" marker. Then `cargo build --release --features cuda` links.
# Usage: scripts/cuda/tracel-llvm-from-debian.sh [MIRROR]   (default http://deb.debian.org/debian)
set -euo pipefail
MIRROR="${1:-http://deb.debian.org/debian}"
HERE="$(cd "$(dirname "$0")" && pwd)"
DATA="${XDG_DATA_HOME:-$HOME/.local/share}"
PREFIX="$DATA/tracel/tracel-llvm-23.1.0-4"
if [ -e "$PREFIX/.tracel-llvm-installed" ]; then
  echo "already installed: $PREFIX"
  exit 0
fi
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
echo "reading $MIRROR/dists/sid/main/binary-amd64/Packages.xz"
curl -fsS "$MIRROR/dists/sid/main/binary-amd64/Packages.xz" | xz -dc >"$WORK/Packages"
read -r FILE SHA < <(awk '/^Package: llvm-23-dev$/{p=1} p&&/^Filename:/{f=$2} p&&/^SHA256:/{s=$2} p&&/^$/{print f, s; exit}' "$WORK/Packages")
[ -n "${FILE:-}" ] || { echo "error: no llvm-23-dev in Debian sid at $MIRROR" >&2; exit 1; }
echo "downloading $FILE"
curl -fsS "$MIRROR/$FILE" -o "$WORK/llvm.deb"
echo "$SHA  $WORK/llvm.deb" | sha256sum -c --quiet
dpkg-deb -x "$WORK/llvm.deb" "$WORK/root"
SRC="$WORK/root/usr/lib/llvm-23"
VERSION="$(sed -n 's/^#define LLVM_VERSION_STRING "\(.*\)"/\1/p' "$SRC/include/llvm/Config/llvm-config.h")"
case "$VERSION" in 23.*) ;; *) echo "error: expected LLVM 23, found $VERSION" >&2; exit 1 ;; esac
TMP="$PREFIX.partial"
rm -rf "$TMP"
mkdir -p "$TMP/bin" "$TMP/lib"
cp "$SRC"/lib/libLLVM*.a "$TMP/lib/"
cp -rL "$SRC/include" "$TMP/include"
# Only the targets cubecl initialises: the native one (X86) and NVPTX. LLVMInitializeAll* then
# pulls in these two alone.
for def in Targets AsmPrinters AsmParsers Disassemblers TargetMCAs TargetExegesis; do
  f="$TMP/include/llvm/Config/$def.def"
  [ -f "$f" ] || continue
  grep -v -E '^LLVM_[A-Z_]+\((AArch64|AMDGPU|ARM|AVR|BPF|Hexagon|Lanai|LoongArch|Mips|MSP430|PowerPC|RISCV|Sparc|SPIRV|SystemZ|VE|WebAssembly|XCore|M68k|Xtensa|DirectX|ARC|CSKY)\)' "$f" >"$f.new"
  mv "$f.new" "$f"
done
cat >"$WORK/isoc23.c" <<'C'
/* glibc 2.38 renamed these for C23; Debian's LLVM 23 was built against it. Older glibcs have the
   plain functions, whose behaviour is the same for the inputs LLVM gives them. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
long __isoc23_strtol(const char *s, char **e, int b) { return strtol(s, e, b); }
long long __isoc23_strtoll(const char *s, char **e, int b) { return strtoll(s, e, b); }
unsigned long long __isoc23_strtoull(const char *s, char **e, int b) { return strtoull(s, e, b); }
int __isoc23_sscanf(const char *s, const char *f, ...) { va_list a; va_start(a, f); int r = vsscanf(s, f, a); va_end(a); return r; }
int __isoc23_scanf(const char *f, ...) { va_list a; va_start(a, f); int r = vscanf(f, a); va_end(a); return r; }
C
cc -O2 -c -fPIC "$WORK/isoc23.c" -o "$WORK/isoc23.o"
ar rcs "$TMP/lib/libtnt_isoc23.a" "$WORK/isoc23.o"
# LLVM's compression support calls zstd; a machine without libzstd-dev has only the runtime library.
ZSTD="$(ldconfig -p | awk '/libzstd\.so\.1 .*x86-64/{print $NF; exit}')"
[ -n "$ZSTD" ] || { echo "error: no libzstd.so.1 on this machine (Debian: apt install libzstd1)" >&2; exit 1; }
ln -s "$ZSTD" "$TMP/lib/libzstd.so"
LIBS="$(python3 "$HERE/llvm_deps.py" "$SRC/lib/cmake/llvm/LLVMExports.cmake" "$SRC/lib")"
cat >"$TMP/bin/llvm-config" <<SH
#!/bin/sh
# Answers tracel-llvm-bundler's llvm-config questions for Debian's LLVM $VERSION (see
# tnt's scripts/cuda/tracel-llvm-from-debian.sh).
P="\$(cd "\$(dirname "\$0")/.." && pwd)"
for a in "\$@"; do
  case "\$a" in
    --link-static) ;;
    --version) echo "$VERSION" ;;
    --libdir) echo "\$P/lib" ;;
    --includedir) echo "\$P/include" ;;
    --libs) echo "$LIBS" ;;
    --libnames) echo "$LIBS" | sed 's/-l\([^ ]*\)/lib\1.a/g' ;;
    --system-libs) echo "-ltnt_isoc23 -lzstd -lrt -ldl -lm -lz -lpthread" ;;
    --cxxflags) echo "-I\$P/include -std=c++17 -fno-exceptions -funwind-tables -D_GNU_SOURCE -D__STDC_CONSTANT_MACROS -D__STDC_FORMAT_MACROS -D__STDC_LIMIT_MACROS" ;;
    --cflags) echo "-I\$P/include -D_GNU_SOURCE -D__STDC_CONSTANT_MACROS -D__STDC_FORMAT_MACROS -D__STDC_LIMIT_MACROS" ;;
    *) echo "llvm-config (tnt shim): unsupported option \$a" >&2; exit 1 ;;
  esac
done
SH
chmod +x "$TMP/bin/llvm-config"
rm -rf "$PREFIX"
mv "$TMP" "$PREFIX"
touch "$PREFIX/.tracel-llvm-installed"
echo "installed LLVM $VERSION for tracel-llvm-bundler in $PREFIX"
