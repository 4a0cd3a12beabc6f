#!/usr/bin/env bash
# Fetches the MuJoCo engine library for the touchfit-mujoco crate from the registries only:
# the `mujoco` wheel on PyPI, pinned to the version the mujoco-rs binding names (a wheel holds
# mujoco/libmujoco.so.X.Y.Z, which does not depend on the Python version), checked by its
# sha256, unpacked into .mujoco/<version>/lib/ with the libmujoco.so link that mujoco-rs's
# build script looks for. .cargo/config.toml points MUJOCO_DYNAMIC_LINK_DIR there.
#
# Usage: bash scripts/setup-mujoco.sh        (idempotent; about 2 s with a warm network)
# Then:  cargo test -p touchfit-mujoco --features engine
set -euo pipefail
cd "$(dirname "$0")/.."

version=3.17.0
# The manylinux x86_64 wheel for CPython 3.11; any Python runs pip for it (--python-version).
wheel=mujoco-3.17.0-cp311-cp311-manylinux_2_27_x86_64.manylinux_2_28_x86_64.whl
wheel_sha256=d66928d86a2d1b601bbaa4dc11db50214d17d5301bb8afd84721313b67ff0874
lib_sha256=23496b023ee80fb61ab71167e94bc649f9941710fde96b18bb8204fb332523ad
dest=.mujoco/$version/lib

if [ "$(uname -s)-$(uname -m)" != "Linux-x86_64" ]; then
  echo "setup-mujoco: this script fetches the Linux x86_64 library; on $(uname -s)-$(uname -m)" \
    "install MuJoCo $version yourself and set MUJOCO_DYNAMIC_LINK_DIR" >&2
  exit 2
fi
if [ -f "$dest/libmujoco.so.$version" ] &&
  echo "$lib_sha256  $dest/libmujoco.so.$version" | sha256sum -c --quiet - 2>/dev/null; then
  echo "setup-mujoco: MuJoCo $version already in $dest"
  exit 0
fi
python=$(command -v python3 || command -v python || true)
if [ -z "$python" ]; then
  echo "setup-mujoco: needs python3 with pip to fetch the wheel from PyPI" >&2
  exit 2
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$python" -m pip download --quiet --no-deps --only-binary=:all: --python-version 3.11 \
  --platform manylinux_2_28_x86_64 --implementation cp "mujoco==$version" -d "$tmp"
if [ ! -f "$tmp/$wheel" ]; then
  echo "setup-mujoco: pip did not fetch $wheel (got: $(ls "$tmp"))" >&2
  exit 1
fi
echo "$wheel_sha256  $tmp/$wheel" | sha256sum -c --quiet - || {
  echo "setup-mujoco: $wheel does not have the pinned sha256" >&2
  exit 1
}
mkdir -p "$dest"
"$python" - "$tmp/$wheel" "$dest" "$version" <<'PY'
import os, sys, zipfile
wheel, dest, version = sys.argv[1:]
name = f"libmujoco.so.{version}"
with zipfile.ZipFile(wheel) as z:
    data = z.read(f"mujoco/{name}")
with open(os.path.join(dest, name + ".part"), "wb") as f:
    f.write(data)
os.replace(os.path.join(dest, name + ".part"), os.path.join(dest, name))
PY
echo "$lib_sha256  $dest/libmujoco.so.$version" | sha256sum -c --quiet -
ln -sfn "libmujoco.so.$version" "$dest/libmujoco.so"
echo "setup-mujoco: MuJoCo $version in $dest"
