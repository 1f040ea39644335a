#!/bin/sh
# Create a virtual environment with a working pip, on any Python 3.10-3.13, including Debian's
# python3 without the python3-venv package (no ensurepip): then pip is bootstrapped from PyPI.
set -eu
PY=${1:-python3}
VENV=${2:-.venv}
if [ -x "$VENV/bin/python" ] && "$VENV/bin/python" -m pip --version >/dev/null 2>&1; then
  exit 0
fi
command -v "$PY" >/dev/null 2>&1 || { echo "error: $PY not found; install Python 3.10-3.13" >&2; exit 1; }
"$PY" - <<'PYEOF'
import sys
if not ((3, 10) <= sys.version_info[:2] <= (3, 13)):
    sys.exit(f"error: cableloop needs Python 3.10 to 3.13 (ROS 2 Jazzy wheels), this is {sys.version.split()[0]}")
PYEOF
if "$PY" -m venv "$VENV" 2>/dev/null; then
  :
else
  echo "note: '$PY -m venv' has no ensurepip here (Debian without python3-venv); bootstrapping pip" >&2
  rm -rf "$VENV"
  "$PY" -m venv --without-pip "$VENV"
  "$VENV/bin/python" - <<'PYEOF'
import json, os, sys, tempfile, urllib.request, subprocess
index = os.environ.get("PIP_INDEX_URL", "https://pypi.org/simple").rstrip("/")
base = index[:-len("/simple")] if index.endswith("/simple") else "https://pypi.org"
meta = json.load(urllib.request.urlopen(f"{base}/pypi/pip/json", timeout=60))
url = next(f["url"] for f in meta["urls"] if f["filename"].endswith(".whl"))
path = os.path.join(tempfile.mkdtemp(), url.rsplit("/", 1)[1])
urllib.request.urlretrieve(url, path)
subprocess.check_call([sys.executable, os.path.join(path, "pip"), "install", "--quiet", path])
PYEOF
fi
"$VENV/bin/python" -m pip install --quiet --upgrade "pip>=23" setuptools wheel
