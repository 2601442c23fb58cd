#!/usr/bin/env bash
# Which rerun-sdk versions does taptraj's Rerun layer work with?
#
# Run:  bench/rerun_versions.sh 0.26.2 0.27.0 [...]   (from the repository root)
#
# For each version: a scratch venv with that rerun-sdk (no dependencies) on top of the current
# environment (numpy, taptraj, ... from the active python's site-packages), then every command
# with --rrd (slide, inverse, tap, cone); prints OK or the first failure. Downloads the wheels.
set -uo pipefail
PY=${PYTHON:-python}
SITE=$($PY -c "import site; print(site.getsitepackages()[0])")
ROOT=$(cd "$(dirname "$0")/.." && pwd)
for v in "$@"; do
  d=$(mktemp -d)
  $PY -m venv "$d/venv" >/dev/null
  echo "import site; site.addsitedir('$SITE')" > "$("$d/venv/bin/python" -c 'import site; print(site.getsitepackages()[0])')/zz_base.pth"
  if ! "$d/venv/bin/python" -m pip install -q --no-deps "rerun-sdk==$v" >"$d/pip.log" 2>&1; then
    echo "$v: pip failed"; rm -rf "$d"; continue
  fi
  (cd "$d" && TAPTRAJ_DEBUG=1 "$d/venv/bin/python" - "$ROOT" <<'PYEOF'
import contextlib, io, pathlib, sys
import rerun
from taptraj.cli import main
root = pathlib.Path(sys.argv[1]) / "problems"
runs = [["slide", root / "aluminium_disk.yaml", "--v0", "0.5", "0", "--omega0", "10"],
        ["inverse", root / "square_block.yaml", "--distance", "0.01", "--rotation", "3deg"],
        ["tap", root / "disk_tap.yaml", "--move", "0.01", "0.002", "3deg"],
        ["cone", root / "disk_tap.yaml", "--goal", "0.01", "10deg"]]
for r in runs:
    out = pathlib.Path(f"{r[0]}.rrd")
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            code = main([str(a) for a in r] + ["--rrd", str(out)])
    except Exception as e:
        print(f"{rerun.__version__}: {r[0]} fails: {type(e).__name__}: {e}"); break
    if code != 0 or not out.stat().st_size:
        print(f"{rerun.__version__}: {r[0]} exit {code}"); break
else:
    print(f"{rerun.__version__}: OK")
PYEOF
  ) 2>/dev/null
  rm -rf "$d"
done
