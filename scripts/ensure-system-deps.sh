#!/usr/bin/env bash
# Makes sure the system packages the engine needs are present: a Rust toolchain (checked, not
# installed) and, for the render crate, a Vulkan loader, Mesa's lavapipe CPU driver and the
# Khronos validation layer, and for the window tests Xvfb and the X utilities. On Debian/Ubuntu missing packages are installed with apt-get (as
# root, or through sudo); elsewhere the script stops and says what to install.
set -euo pipefail

if ! command -v cargo >/dev/null 2>&1; then
    echo "error: cargo was not found. Install Rust (https://rustup.rs) and run this again." >&2
    exit 1
fi

need=()
ldconfig -p 2>/dev/null | grep -q 'libvulkan\.so\.1' || need+=(libvulkan1)
ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1 || need+=(mesa-vulkan-drivers)
ls /usr/share/vulkan/explicit_layer.d/VkLayer_khronos_validation.json >/dev/null 2>&1 || need+=(vulkan-validationlayers)
command -v spirv-val >/dev/null 2>&1 || need+=(spirv-tools)
# Window tests: a virtual X server, xwd for screenshots, xdpyinfo to see whether a display is up.
command -v Xvfb >/dev/null 2>&1 || need+=(xvfb)
command -v xwd >/dev/null 2>&1 || need+=(x11-apps)
command -v xdpyinfo >/dev/null 2>&1 || need+=(x11-utils)
# Gamepads (gilrs) read evdev through libudev: its headers and pkg-config at build time.
command -v pkg-config >/dev/null 2>&1 || need+=(pkg-config)
pkg-config --exists libudev 2>/dev/null || need+=(libudev-dev)

if [ ${#need[@]} -eq 0 ]; then
    exit 0
fi

if [ -r /etc/os-release ] && grep -qiE '^(ID|ID_LIKE)=.*(debian|ubuntu)' /etc/os-release && command -v apt-get >/dev/null 2>&1; then
    echo "Installing missing system packages: ${need[*]} (Vulkan loader, lavapipe, validation layer, spirv-tools, Xvfb and X utilities, libudev for gamepads)"
    sudo_cmd=()
    if [ "$(id -u)" -ne 0 ]; then
        command -v sudo >/dev/null 2>&1 || { echo "error: need root or sudo to install ${need[*]}" >&2; exit 1; }
        sudo_cmd=(sudo)
    fi
    export DEBIAN_FRONTEND=noninteractive
    "${sudo_cmd[@]}" apt-get update -qq
    "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${need[@]}"
else
    echo "error: missing ${need[*]}." >&2
    echo "This is not a Debian/Ubuntu machine; install a Vulkan loader, a Vulkan driver (Mesa lavapipe works without a GPU)," >&2
    echo "the Khronos validation layer and spirv-tools with your package manager, then run this again." >&2
    exit 1
fi
