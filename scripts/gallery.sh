#!/usr/bin/env bash
# Regenerates the README's gallery: scripts/gallery.sh FACETVIS OUT_DIR (make gallery).
set -euo pipefail
bin=$1
out=$2
scans="$(dirname "$0")/../../shared/scans"
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$bin" sweep --theta 0:80:10 --phi 0,45 --method both --resolution 2048 --periodic --out "$tmp/sweep" >/dev/null
cp "$tmp/sweep/sweep.png" "$out/sweep.png"
"$bin" sweep --theta 0:85:5 --phi 0,90 --method exact --out "$tmp/finite" >/dev/null
cp "$tmp/finite/sweep.png" "$out/sweep-finite.png"
"$bin" study --theta 30,60,80 --resolutions 256,512,1024,2048 --periodic --out "$tmp/study" >/dev/null
cp "$tmp/study/study_error.png" "$tmp/study/study_tradeoff.png" "$out/"
"$bin" normals --theta 70 --out "$tmp/normals" >/dev/null
cp "$tmp/normals/ratio_exact.png" "$out/normals-ratio.png"
"$bin" g2 --view 40,0 --light-theta 0:80:10 --light-phi 180 --method both --resolution 1024 --out "$tmp/g2" >/dev/null
cp "$tmp/g2/g2.png" "$out/g2.png"
"$bin" render --theta 75 --phi 30 --resolution 900 --out "$out/view-exact.png" >/dev/null
"$bin" render --theta 75 --phi 30 --resolution 900 --method raster --out "$out/view-raster.png" >/dev/null
if [ -d "$scans" ]; then
  "$bin" render "$scans/sample-land.x3p" --relief --resolution 900 --out "$out/relief-land.png" 2>/dev/null >/dev/null
  "$bin" render "$scans/sample-land.x3p" --theta 75 --phi 45 --resolution 900 --out "$out/view-land.png" 2>/dev/null >/dev/null
fi
echo "wrote the gallery in $out"
