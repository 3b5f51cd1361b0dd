# Sourced by scripts/lock and scripts/check-latest: sets $uv to one pinned uv release, installed
# once into .tools/ (git-ignored), so that the same ranges give the same lock on every machine.
UV_VERSION=0.13.15
_uv_tool=".tools/uv-$UV_VERSION"
if [ ! -x "$_uv_tool/bin/uv" ]; then
  python3 -m venv "$_uv_tool" && "$_uv_tool/bin/pip" install -q "uv==$UV_VERSION" || exit 1
fi
uv="$_uv_tool/bin/uv"
