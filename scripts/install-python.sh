#!/usr/bin/env bash
# Makes `import roel` work in Debian's Python (/usr/bin/python3, the one pybind11-dev and
# python3-numpy serve) from a build directory, the way `pip install --user -e` would: a roel.pth
# file in that Python's user site-packages names <build>/python. Rebuilding updates what it
# imports; run it again to point it at another build.   install-python.sh [build dir]
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=$(cd "${1:-$here/build}" && pwd)
python=/usr/bin/python3
[ -f "$build/python/roel/__init__.py" ] || { echo "install-python: $build/python/roel is not built (ROEL_BUILD_PYTHON=ON)" >&2; exit 2; }
site=$("$python" -m site --user-site)
mkdir -p "$site"
echo "$build/python" > "$site/roel.pth"
(cd / && "$python" -c "import roel") || { echo "install-python: $python cannot import roel from $build/python" >&2; exit 1; }
echo "install-python: $python imports roel from $build/python ($site/roel.pth)"
