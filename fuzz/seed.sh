#!/usr/bin/env bash
# Refreshes fuzz/seeds/<target>/ from the repository's own files: the conformance traces,
# the built-in effect files, small PNGs, and the glTF/OBJ scenes protok's tests write.
set -euo pipefail
cd "$(dirname "$0")/.."
s=fuzz/seeds
rm -rf "$s" && mkdir -p "$s"/{trace,gltf,obj,effect,image,draw}
cp crates/protok-cli/tests/data/traces/*.json "$s/trace/"
cp crates/protok-fx/effects/*.toml "$s/effect/"
cp crates/protok-cli/tests/data/traces/tex_asym.png docs/images/spinning_cube.png \
   docs/images/wrap_modes.png "$s/image/"
cp fuzz/scenes/*.gltf fuzz/scenes/*.glb "$s/gltf/"
cp fuzz/scenes/*.obj fuzz/scenes/*.mtl "$s/obj/"
echo "seeds: $(find "$s" -type f | wc -l) files"
