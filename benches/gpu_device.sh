#!/usr/bin/env bash
# Runs the GPU checks from binaries made by benches/gpu_prepare.sh: the GPU
# tests (kernel against its exact copy and against rapier, PHIS planned on the
# GPU, the dispatch split) with PHPUSH_REQUIRE_GPU=1, then benches/gpu.sh.
# Logs go to $OUT (default target/gpu-device).
set -uo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-target/gpu-device}
mkdir -p "$OUT"
[ -x .dev/phpush ] || chmod +x .dev/phpush .dev/gpu-tests || { echo "run benches/gpu_prepare.sh first"; exit 2; }
# A GPU image without a Vulkan loader: unpack the packages gpu_prepare.sh fetched.
have() { ldconfig -p | grep -q "$1 "; }
if { ! have libvulkan.so.1 || ! have libGLdispatch.so.0; } && compgen -G '.gl/*.deb' >/dev/null; then
  for f in .gl/*.deb; do dpkg -x "$f" /; done
  ldconfig
fi
# NVIDIA's ICD file where the container mounts the driver, if Vulkan has none.
icd=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
if [ -z "${VK_DRIVER_FILES:-}" ] && [ -f "$icd" ] && ! ls /usr/share/vulkan/icd.d/nvidia* >/dev/null 2>&1 &&
  ! ls /etc/vulkan/icd.d/nvidia* >/dev/null 2>&1; then
  export VK_DRIVER_FILES=$icd
fi
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp}
# What Vulkan will find, so a failed start can be read off this one log.
{
  echo "VK_DRIVER_FILES=${VK_DRIVER_FILES:-}"
  ls /usr/share/vulkan/icd.d /etc/vulkan/icd.d 2>/dev/null
  ldconfig -p | grep -E 'libvulkan.so.1 |libGLdispatch.so.0 |libGLX_nvidia' || true
} 2>&1 | tee "$OUT/vulkan.txt"
nvidia-smi --query-gpu=name,driver_version,clocks.max.sm --format=csv,noheader 2>&1 | tee "$OUT/device.txt"
PHPUSH_REQUIRE_GPU=1 timeout 300 .dev/gpu-tests gpu:: --nocapture --test-threads 1 2>&1 | tee "$OUT/gpu-tests.log"
echo "gpu tests exit: ${PIPESTATUS[0]}" | tee -a "$OUT/gpu-tests.log"
PHPUSH_BIN=.dev/phpush STEP_TIMEOUT=${STEP_TIMEOUT:-120} bash benches/gpu.sh 2>&1 | tee "$OUT/gpu-sh.md"
