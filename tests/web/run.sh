#!/usr/bin/env bash
# The browser page's tests (web/, README "In the browser"): web/build.sh builds the page, web/dist (its
# trical.wasm from the C core's sources), then pytest drives Debian's headless Chromium through
# chromium-driver and selenium (tests/web/test_page.py; about a minute). Run it in the environment tests/run.sh installed trical
# into (the CLI is the reference the page is compared with):
#
#   bash tests/web/run.sh
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
python3 -c "import selenium" 2>/dev/null || python3 -m pip install --quiet "selenium>=4.10"
python3 -c "import rjsmin" 2>/dev/null || python3 -m pip install --quiet "rjsmin>=1.2,<2"
bash "$root/web/build.sh"   # a failed build fails here (under plain pytest the fixture skips, saying why)
cd "$root" && TRICAL_WEB_BUILT=1 python3 -m pytest -q tests/web "$@"
