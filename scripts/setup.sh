#!/usr/bin/env bash
# One-time, idempotent set-up of what cargo cannot fetch itself: libtorch for tch.
# tch 0.26 links libtorch 2.13.0; here its only source is the PyPI torch wheel, installed
# (without its CUDA dependency tree) into .deps/libtorch, which .cargo/config.toml points
# LIBTORCH at. Nothing is exported into the user's shell.
set -euo pipefail
cd "$(dirname "$0")/.."

TORCH_TARGET=.deps/libtorch
if [ ! -f "$TORCH_TARGET/torch/lib/libtorch_cpu.so" ]; then
    if ! python3 -m pip --version >/dev/null 2>&1; then
        echo "setup: installing python3-pip (needed to fetch libtorch from PyPI)" >&2
        apt-get update -qq && apt-get install -y -qq python3-pip >/dev/null
    fi
    echo "setup: installing libtorch 2.13.0 (PyPI torch wheel, ~1.2 GB) into $TORCH_TARGET" >&2
    rm -rf "$TORCH_TARGET"
    python3 -m pip install --quiet --disable-pip-version-check --no-deps --target "$TORCH_TARGET" \
        torch==2.13.0 nvidia-cuda-runtime==13.0.96 nvidia-cuda-cupti==13.0.85
fi

# A TTF for the text in the PNG figures (plotters renders through ab_glyph, no fontconfig).
if [ ! -f /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf ] && [ -z "${UV_PRINT_FONT:-}" ]; then
    echo "setup: installing fonts-dejavu-core (font for the figures)" >&2
    apt-get update -qq && apt-get install -y -qq fonts-dejavu-core >/dev/null
fi

# Eclipse Cyclone DDS for Python: the real DDS peer of the ROS 2 node tests.
PY_TARGET=.deps/pydeps
if [ ! -d "$PY_TARGET/cyclonedds" ]; then
    echo "setup: installing Eclipse Cyclone DDS for Python (real-peer tests) into $PY_TARGET" >&2
    python3 -m pip install --quiet --disable-pip-version-check --target "$PY_TARGET" cyclonedds==11.0.1
fi

# Crates we patch (see docs/dependencies.md): the pristine crate comes through cargo itself
# (a throwaway manifest + `cargo fetch`: cargo checks the download against the registry's
# checksum); it is checked once more against the checksum pinned here, unpacked into
# .deps/NAME-VERSION and patched, the patches in their order. The root Cargo.toml's
# [patch.crates-io] points there. A stamp file holds the checksums of the crate and the
# patches: done once per patch version.
# usage: patched_crate NAME VERSION SHA256 PATCH...
patched_crate() {
    local name=$1 version=$2 sha256=$3
    shift 3
    local patches=("$@")
    local target=.deps/$name-$version
    local stamp=$target/.uv_print-patched
    local want
    want="$sha256 $(sha256sum "${patches[@]}" | cut -d' ' -f1 | paste -sd' ')"
    if [ "$(cat "$stamp" 2>/dev/null)" = "$want" ]; then
        return 0
    fi
    echo "setup: unpacking $name $version into $target and applying ${patches[*]}" >&2
    local fetch_dir=.deps/$name-fetch
    mkdir -p "$fetch_dir/src"
    : > "$fetch_dir/src/lib.rs"
    cat > "$fetch_dir/Cargo.toml" <<TOML
# Written by scripts/setup.sh: only makes cargo download $name $version.
[package]
name = "uv-print-$name-fetch"
version = "0.0.0"
edition = "2021"
publish = false

[dependencies]
$name = "=$version"

[workspace]
TOML
    local host locked_sum crate_file f unpack_dir crate_patch
    host=$(rustc -vV | sed -n 's/^host: //p')
    cargo fetch --quiet --manifest-path "$fetch_dir/Cargo.toml" --target "$host"
    locked_sum=$(awk -v n="$name" -v v="$version" '
        $0 == "name = \"" n "\"" { name = 1; next }
        name && $0 == "version = \"" v "\"" { ver = 1; next }
        name && ver && /^checksum = / { gsub(/"/, "", $3); print $3; exit }
        /^\[\[package\]\]$/ { name = 0; ver = 0 }' "$fetch_dir/Cargo.lock")
    if [ "$locked_sum" != "$sha256" ]; then
        echo "setup: cargo resolved $name $version with checksum '$locked_sum', expected $sha256 (pinned in scripts/setup.sh)" >&2
        exit 1
    fi
    crate_file=
    for f in "${CARGO_HOME:-$HOME/.cargo}"/registry/cache/*/"$name-$version".crate; do
        if [ -f "$f" ] && [ "$(sha256sum "$f" | cut -d' ' -f1)" = "$sha256" ]; then
            crate_file=$f
            break
        fi
    done
    if [ -z "$crate_file" ]; then
        echo "setup: cargo fetched $name $version but no $name-$version.crate with sha256 $sha256 is in cargo's registry cache" >&2
        exit 1
    fi
    unpack_dir=.deps/$name-unpack
    rm -rf "$unpack_dir" "$target"
    mkdir -p "$unpack_dir"
    tar -xzf "$crate_file" -C "$unpack_dir"
    for crate_patch in "${patches[@]}"; do
        if ! patch -p1 --forward --batch --quiet --fuzz=0 -d "$unpack_dir/$name-$version" < "$crate_patch"; then
            echo "setup: $crate_patch does not apply to $name $version (pristine, with the patches before it; see docs/dependencies.md)" >&2
            exit 1
        fi
    done
    mv "$unpack_dir/$name-$version" "$target"
    rm -rf "$unpack_dir"
    echo "$want" > "$stamp"
}

# RustDDS 0.15.1 with our patches, in this order:
# patches/rustdds-0.15.1-data-frag-inline-qos.patch (DATA_FRAG inline QoS written one byte
# too long), patches/rustdds-0.15.1-user-data.patch (the USER_DATA QoS policy of local
# endpoints in SEDP, for the REP 2011 type hashes) and patches/rustdds-0.15.1-repair-pace.patch
# (1024-byte fragments and a 20 ms FAST heartbeat: large samples repaired faster) and
# patches/rustdds-0.15.1-fragment-burst-pace.patch (a large sample's datagrams in 64 KiB bursts,
# 100 µs apart, so they do not overflow the reader's socket buffer).
patched_crate rustdds 0.15.1 42683a88b9dc025d7d45771b88d20846443b4901ec4b045ca78b8dd316ab616f \
    patches/rustdds-0.15.1-data-frag-inline-qos.patch \
    patches/rustdds-0.15.1-user-data.patch \
    patches/rustdds-0.15.1-repair-pace.patch \
    patches/rustdds-0.15.1-fragment-burst-pace.patch

# ros2-client 0.12.1 with patches/ros2-client-0.12.1-node-endpoints.patch (`Node::add_reader`
# / `add_writer` public, so that the service endpoints our nodes create on the participant
# themselves, in the `auto` and `cyclone` mappings, are listed as the node's in
# ros_discovery_info: `ros2 node info`) and
# patches/ros2-client-0.12.1-parameter-service-handle.patch (`Node::parameter_service_handle`,
# so that the nodes serve the parameter services in those mappings too: `ros2 param` from
# Cyclone).
patched_crate ros2-client 0.12.1 1fe08f96d441e37bffbfa487f3feebbdc5952ee6db2edc7861592913328f7031 \
    patches/ros2-client-0.12.1-node-endpoints.patch \
    patches/ros2-client-0.12.1-parameter-service-handle.patch
