#!/usr/bin/env bash
# Env-map sampling: the bilinear warp (`warp`), its MIS-compensated form (`compensated`), the
# cosine product (`product`, the default) and luz's earlier table of per-cell maxima (`table`).
#
#   benches/envmap_sampling.sh [LUZ] [SPP] [SEEDS]
#
# 1. Memory and build time of each sampler for a 4096×2048 map (the `luz sky` sun sky), read
#    from the `-v` light line.
# 2. Equal-spp relMSE against a high-spp reference on benches/env_sunset.toml and
#    benches/env_forest.toml (the maps of ../shared/data/envmaps), path and direct, with
#    `luz converge` (K seeds; the summary's ratios and their 95 % intervals), with independent
#    samples as the README's figures.
set -euo pipefail
cd "$(dirname "$0")/.."
luz=${1:-target/release/luz} spp=${2:-16} seeds=${3:-8}
out=${OUT:-target/bench-envmap}
mkdir -p "$out"
echo "== sampler memory and build time, 4096×2048 map"
"$luz" sky -o "$out/sky4k.exr" --width 4096 >/dev/null
cat > "$out/sky4k.toml" <<TOML
[camera]
from = [0, 1, 5]
to = [0, 1, 0]
resolution = [16, 16]
[[lights]]
type = "envmap"
file = "sky4k.exr"
TOML
for s in table warp compensated product; do
  "$luz" render "$out/sky4k.toml" --spp 1 -v --light-sampling "envmap=$s" -o "$out/sky4k-$s.exr" 2>&1 |
    grep -o 'light 0 .*sampling[^)]*)' || true
done
[[ -f ../shared/data/envmaps/sunset.exr ]] || { echo "skipped: ../shared/data/envmaps absent"; exit 0; }
for scene in sunset forest; do
  for integ in path direct; do
    name=$scene-$integ
    echo "== $name: equal spp ($spp), $seeds seeds"
    ref=$out/$name-ref.exr
    [[ -f $ref ]] || "$luz" reference "benches/env_$scene.toml" --integrator "$integ" \
      --spp $((spp * 64)) -o "$ref" >/dev/null
    "$luz" converge "benches/env_$scene.toml" --reference "$ref" --spp "$spp" --seeds "$seeds" \
      --out "$out/$name" \
      --variant "table=--integrator $integ --sampler independent --light-sampling envmap=table" \
      --variant "warp=--integrator $integ --sampler independent --light-sampling envmap=warp" \
      --variant "compensated=--integrator $integ --sampler independent --light-sampling envmap=compensated" \
      --variant "product=--integrator $integ --sampler independent --light-sampling envmap=product" |
      tail -n 14
  done
done
