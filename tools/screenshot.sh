#!/usr/bin/env bash
# Manual step: a PNG of a recording as the Rerun viewer shows it (the recording's blueprint:
# 2D view and energy plot side by side), rendered headless on the CPU (Mesa llvmpipe, Vulkan).
#
#   sudo apt-get install mesa-vulkan-drivers libvulkan1      # once
#   pip install rerun-sdk==0.36.3                            # viewer of the same version
#   tools/screenshot.sh [FILE.rrd] [OUT.png] [WIDTHxHEIGHT]
#
# Defaults: recordings/squares.rrd -> recordings/squares.png at 1280x720 (the viewer renders at
# 2x pixel density; the PNG is scaled back to the window size when Pillow is available). The viewer is the `rerun` of $RERUN (default:
# .venv-rerun/bin/rerun if present, else `rerun` on PATH). XDG_CONFIG_HOME is a temporary
# directory: the CLI writes analytics settings on its first run, which must not touch the
# user's configuration.
set -euo pipefail
cd "$(dirname "$0")/.."
rrd=${1:-recordings/squares.rrd}
png=${2:-${rrd%.rrd}.png}
size=${3:-1280x720}
if [[ -z "${RERUN:-}" ]]; then
    if [[ -x .venv-rerun/bin/rerun ]]; then RERUN=.venv-rerun/bin/rerun; else RERUN=rerun; fi
fi
if [[ ! -f "$rrd" ]]; then
    echo "screenshot.sh: $rrd not found (cargo run --release --features rerun --example squares)" >&2
    exit 2
fi
cfg=$(mktemp -d)
runtime=$(mktemp -d)
chmod 700 "$runtime"
trap 'rm -rf "$cfg" "$runtime"' EXIT
XDG_CONFIG_HOME="$cfg" XDG_RUNTIME_DIR="$runtime" timeout 300 "$RERUN" "$rrd" \
    --headless --renderer vulkan --screenshot-to "$png" --window-size "$size" >"$cfg/viewer.log" 2>&1 || {
    echo "screenshot.sh: the viewer failed; its log:" >&2
    tail -20 "$cfg/viewer.log" >&2
    exit 1
}
# The viewer renders at 2x pixel density: scale back to the window size to keep the PNG small.
py=$(dirname "$RERUN")/python
if [[ -x "$py" ]] && "$py" -c "import PIL" 2>/dev/null; then
    "$py" - "$png" "$size" <<'PY'
import sys
from PIL import Image
path, size = sys.argv[1], sys.argv[2]
w, h = (int(v) for v in size.lower().split("x"))
img = Image.open(path)
if img.size != (w, h):
    img.convert("RGB").resize((w, h), Image.LANCZOS).save(path, optimize=True)
PY
fi
echo "wrote $png ($(stat -c %s "$png") bytes)"
