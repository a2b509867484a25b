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
