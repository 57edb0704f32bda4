#!/usr/bin/env bash
# The browser page's tests (web/, README "In the browser"): web/build.sh builds trical.wasm from the
# C core's sources, then pytest drives Debian's headless Chromium through chromium-driver and selenium
# (tests/web/test_page.py; about half a minute). Run it in the environment tests/run.sh installed trical
# into (the CLI is the reference the page is compared with):
#
#   bash tests/web/run.sh
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
bash "$root/web/build.sh"
python3 -c "import selenium" 2>/dev/null || python3 -m pip install --quiet "selenium>=4.10"
cd "$root" && python3 -m pytest -q tests/web "$@"
