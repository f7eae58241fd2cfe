#!/usr/bin/env bash
# The peers of docs/performance.md side by side with facetvis, on one machine in one run: the
# same OBJ meshes (../shared/peers/make_gauss_obj.py: 131 k and 2.1 M facets), the same
# direction, finite patch, 4096² rays or pixels; medians of 3 runs each, seconds as each tool
# reports them (scene or BVH build included, OBJ parsing excluded; facetvis: its `seconds`).
# Usage: scripts/peers.sh FACETVIS PYTHON [OUT.tsv]
#   PYTHON: an interpreter with numpy, shapely, embreex and mitsuba (../shared/peers/README.md);
#   the native Embree peer is built here when libembree-dev is installed.
set -euo pipefail
fv=$1
py=$2
out=${3:-/dev/stdout}
peers=$(cd "$(dirname "$0")/../../shared/peers" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export DRJIT_LIBLLVM_PATH=${DRJIT_LIBLLVM_PATH:-/usr/lib/x86_64-linux-gnu/libLLVM-15.so}
native=""
if [ -f /usr/include/embree3/rtcore.h ]; then
    g++ -O3 -march=native -fopenmp "$peers/embree_native.cpp" -lembree3 -o "$work/embree_native"
    native="$work/embree_native"
fi
median() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
seconds() { "$py" -c 'import json,sys; print(json.loads(sys.stdin.read().strip().splitlines()[-1])["seconds"])'; }
g1() { "$py" -c 'import json,sys; print(json.loads(sys.stdin.read().strip().splitlines()[-1])["g1"])'; }
run3() { for _ in 1 2 3; do "$@" 2>/dev/null | seconds; done | median; }
printf 'mesh\tdirection\ttool\tseconds\tg1\n' >"$out"
for spec in "257 60 30" "1025 70 30"; do
    read -r n t p <<<"$spec"
    mesh="$work/gauss$n.obj"
    "$py" "$peers/make_gauss_obj.py" "$n" "$mesh"
    row() { printf '%s\t%s/%s\t%s\t%s\t%s\n' "$(( 2 * (n - 1) * (n - 1) ))" "$t" "$p" "$1" "$2" "$3" >>"$out"; }
    for m in exact raster; do
        cmd=("$fv" masking "$mesh" --theta "$t" --phi "$p" --method "$m" --resolution 4096 --json)
        row "facetvis $m" "$(run3 "${cmd[@]}")" "$("${cmd[@]}" 2>/dev/null | g1)"
    done
    if [ "$n" -le 257 ]; then
        cmd=("$py" "$peers/geos_g1.py" "$mesh" "$t" "$p")
        row "GEOS union" "$(run3 "${cmd[@]}")" "$("${cmd[@]}" 2>/dev/null | g1)"
    fi
    if [ -n "$native" ]; then
        cmd=("$native" "$mesh" "$t" "$p" 4096)
        row "Embree 3 native" "$(run3 "${cmd[@]}")" "$("${cmd[@]}" 2>/dev/null | g1)"
    fi
    cmd=("$py" "$peers/embree_g1.py" "$mesh" "$t" "$p" 4096)
    row "embreex" "$(run3 "${cmd[@]}")" "$("${cmd[@]}" 2>/dev/null | g1)"
    cmd=("$py" "$peers/mitsuba_g1.py" "$mesh" "$t" "$p" 4096)
    row "Mitsuba 3 llvm_ad_rgb" "$(run3 "${cmd[@]}")" "$("${cmd[@]}" 2>/dev/null | g1)"
done
