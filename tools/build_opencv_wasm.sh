#!/usr/bin/env bash
# Builds OpenCV core + imgproc as static WebAssembly libraries for the browser studio's GrabCut
# (web/studio, cmake/opencv_wasm.cmake), from Debian's own sources: `apt-get source opencv` and
# `apt-get source zlib` (needs a deb-src entry; nothing is fetched from anywhere else). zlib is
# compiled with emcc first (the +dfsg OpenCV tarball has no 3rdparty/). Recipe:
# docs/reference/toolchain.md "OpenCV for wasm".
#
#   tools/build_opencv_wasm.sh     # idempotent: a second run finds the stamp and does nothing
#
# Sources go to build/third_party/src/, the result to build/third_party/opencv-wasm-<debian version>/
# ({include,lib}/ + .stamp). Written into a temporary prefix and renamed into place when complete, so
# an interrupted run leaves nothing half-built behind (it starts over on the next run).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=tools/env.sh
. "$root/tools/env.sh"
start=$(date +%s)

for t in emcc emcmake emmake apt-get dpkg-source cmake ninja; do
  command -v "$t" >/dev/null 2>&1 || { echo "build_opencv_wasm.sh: '$t' not found: run tools/setup.sh" >&2; exit 1; }
done

cv_version="$(apt-cache showsrc opencv 2>/dev/null | sed -n 's/^Version: //p' | sort -V | tail -1)"
z_version="$(apt-cache showsrc zlib 2>/dev/null | sed -n 's/^Version: //p' | sort -V | tail -1)"
if [ -z "$cv_version" ] || [ -z "$z_version" ]; then
  echo "build_opencv_wasm.sh: apt knows no source package for opencv or zlib: add a deb-src entry" \
       "(Types: deb-src in /etc/apt/sources.list.d/) and run apt-get update" >&2
  exit 1
fi
key="${cv_version//[^A-Za-z0-9.+-]/_}"
prefix="$root/build/third_party/opencv-wasm-$key"
stamp="opencv $cv_version zlib $z_version emcc $(emcc --version 2>/dev/null | sed -n "1s/.*) //p")"
if [ -f "$prefix/.stamp" ] && [ "$(cat "$prefix/.stamp")" = "$stamp" ]; then
  echo "build_opencv_wasm.sh: OpenCV wasm present (${prefix#$root/}, $stamp; $(( $(date +%s) - start )) s)"
  exit 0
fi

src="$root/build/third_party/src"
mkdir -p "$src"
fetch() {  # fetch <package> <version> -> prints the unpacked directory
  local pkg="$1" ver="$2" dir
  dir="$(ls -d "$src/$pkg"-*/ 2>/dev/null | head -1 || true)"
  if [ -z "$dir" ] || [ ! -f "$src/.$pkg-$ver.ok" ]; then
    rm -rf "$src/$pkg"-*/ "$src/.$pkg-"*.ok
    (cd "$src" && apt-get source -qq "$pkg=$ver" >/dev/null 2>&1) ||
      { echo "build_opencv_wasm.sh: apt-get source $pkg=$ver failed (is there a deb-src entry?)" >&2; exit 1; }
    touch "$src/.$pkg-$ver.ok"
    dir="$(ls -d "$src/$pkg"-*/ | head -1)"
  fi
  echo "${dir%/}"
}
cv_src="$(fetch opencv "$cv_version")"
z_src="$(fetch zlib "$z_version")"

work="$(mktemp -d "$root/build/third_party/.opencv-wasm-XXXXXX")"
trap 'rm -rf "$work"' EXIT
tmp_prefix="$work/prefix"
jobs="${CMAKE_BUILD_PARALLEL_LEVEL:-$(nproc)}"

# zlib (static, emcc): its own configure under emconfigure, then only libz.a and the two headers.
echo "build_opencv_wasm.sh: zlib $z_version ..."
cp -r "$z_src" "$work/zlib"
mkdir -p "$tmp_prefix/lib" "$tmp_prefix/include"
(cd "$work/zlib" && CFLAGS="-O2" emconfigure ./configure --static >"$work/zlib.log" 2>&1 &&
   emmake make -j"$jobs" libz.a >>"$work/zlib.log" 2>&1 &&
   cp libz.a "$tmp_prefix/lib/" && cp zlib.h zconf.h "$tmp_prefix/include/") ||
  { echo "build_opencv_wasm.sh: zlib build failed; last lines of $work/zlib.log:" >&2;
    tail -20 "$work/zlib.log" >&2; trap - EXIT; exit 1; }

# OpenCV core + imgproc: static, no optional dependency, no SIMD intrinsics, no CPU dispatch.
echo "build_opencv_wasm.sh: OpenCV $cv_version core+imgproc (configure + build: a few minutes) ..."
off=(WITH_1394 WITH_ADE WITH_ARAVIS WITH_CLP WITH_CUDA WITH_EIGEN WITH_FFMPEG WITH_GDAL WITH_GDCM
     WITH_GPHOTO2 WITH_GSTREAMER WITH_GTK WITH_HALIDE WITH_HPX WITH_IMGCODEC_HDR WITH_IMGCODEC_PFM
     WITH_IMGCODEC_PXM WITH_IMGCODEC_SUNRASTER WITH_IPP WITH_ITT WITH_JASPER WITH_JPEG WITH_LAPACK
     WITH_LIBREALSENSE WITH_MFX WITH_OPENCL WITH_OPENCLAMDBLAS WITH_OPENCLAMDFFT WITH_OPENCL_SVM
     WITH_OPENEXR WITH_OPENGL WITH_OPENJPEG WITH_OPENMP WITH_OPENNI WITH_OPENNI2 WITH_OPENVX WITH_PLAIDML
     WITH_PNG WITH_PROTOBUF WITH_PTHREADS_PF WITH_PVAPI WITH_QT WITH_QUIRC WITH_TBB WITH_TIFF WITH_V4L
     WITH_VA WITH_VA_INTEL WITH_VTK WITH_VULKAN WITH_WEBP WITH_XIMEA WITH_XINE WITH_ONNX WITH_TIMVX
     WITH_CAROTENE WITH_NDSRVP WITH_AVIF WITH_SPNG WITH_FLATBUFFERS WITH_DSHOW WITH_MSMF WITH_GTK_2_X
     BUILD_TESTS BUILD_PERF_TESTS BUILD_EXAMPLES BUILD_DOCS BUILD_opencv_apps BUILD_opencv_python2
     BUILD_opencv_python3 BUILD_opencv_java BUILD_opencv_js BUILD_SHARED_LIBS BUILD_ZLIB BUILD_PNG
     BUILD_JPEG BUILD_TIFF BUILD_WEBP BUILD_OPENEXR BUILD_JASPER BUILD_PROTOBUF BUILD_ITT BUILD_IPP_IW
     BUILD_OPENJPEG CV_ENABLE_INTRINSICS CV_TRACE ENABLE_PIC OPENCV_GENERATE_PKGCONFIG BUILD_JAVA
     OPENCV_ENABLE_NONFREE WITH_IMGCODEC_GIF)
args=()
for o in "${off[@]}"; do args+=("-D$o=OFF"); done
emcmake cmake -S "$cv_src" -B "$work/opencv-build" -G Ninja -Wno-dev \
  -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$tmp_prefix" \
  -DBUILD_LIST=core,imgproc "${args[@]}" -DCPU_BASELINE= -DCPU_DISPATCH= \
  -DZLIB_INCLUDE_DIR="$tmp_prefix/include" -DZLIB_LIBRARY="$tmp_prefix/lib/libz.a" \
  -DOPENCV_FORCE_3RDPARTY_BUILD=OFF -DINSTALL_CREATE_DISTRIB=OFF \
  >"$work/configure.log" 2>&1 ||
  { echo "build_opencv_wasm.sh: OpenCV configure failed; last lines of $work/configure.log:" >&2;
    tail -30 "$work/configure.log" >&2; trap - EXIT; exit 1; }
cmake --build "$work/opencv-build" -j"$jobs" >"$work/build.log" 2>&1 ||
  { echo "build_opencv_wasm.sh: OpenCV build failed; last lines of $work/build.log:" >&2;
    tail -30 "$work/build.log" >&2; trap - EXIT; exit 1; }
cmake --install "$work/opencv-build" >"$work/install.log" 2>&1 ||
  { echo "build_opencv_wasm.sh: OpenCV install failed ($work/install.log)" >&2; trap - EXIT; exit 1; }

# Normalise the layout: include/opencv2, lib/libopencv_{core,imgproc}.a, lib/libz.a (OpenCV may put
# static libraries under lib/ or lib/opencv4/3rdparty; headers under include/opencv4/).
out="$work/out"
mkdir -p "$out/include" "$out/lib"
if [ -d "$tmp_prefix/include/opencv4/opencv2" ]; then cp -r "$tmp_prefix/include/opencv4/opencv2" "$out/include/";
else cp -r "$tmp_prefix/include/opencv2" "$out/include/"; fi
for l in opencv_core opencv_imgproc; do
  f="$(find "$tmp_prefix" -name "lib$l.a" | head -1)"
  [ -n "$f" ] || { echo "build_opencv_wasm.sh: lib$l.a missing after install" >&2; exit 1; }
  cp "$f" "$out/lib/"
done
cp "$tmp_prefix/lib/libz.a" "$out/lib/"
cp "$tmp_prefix/include/zlib.h" "$tmp_prefix/include/zconf.h" "$out/include/"
echo "$stamp" >"$out/.stamp"
rm -rf "$prefix"
mv "$out" "$prefix"
echo "build_opencv_wasm.sh: OpenCV $cv_version core+imgproc for wasm in ${prefix#$root/} ($(( $(date +%s) - start )) s)"
