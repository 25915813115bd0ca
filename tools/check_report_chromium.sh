#!/usr/bin/env bash
# Render a collocate report in headless Chromium and save a screenshot (docs/report.md).
#   tools/check_report_chromium.sh REPORT.html [SCREENSHOT.png] [WIDTHxHEIGHT]
# Needs Debian's `chromium` package (apt-get install -y chromium). Exits 3 when chromium is not installed,
# non-zero when the screenshot is not written.
set -euo pipefail
report=${1:?usage: $0 REPORT.html [SCREENSHOT.png] [WIDTHxHEIGHT]}
shot=${2:-${report%.html}.png}
size=${3:-1200x2000}
browser=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$browser" ]; then echo "chromium is not installed" >&2; exit 3; fi
profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
url="file://$(cd "$(dirname "$report")" && pwd)/$(basename "$report")"
rm -f "$shot"
"$browser" --headless --no-sandbox --disable-gpu --disable-background-networking --disable-component-update \
  --disable-sync --no-first-run --user-data-dir="$profile" --hide-scrollbars --screenshot="$shot" \
  --window-size="${size/x/,}" "$url" >/dev/null 2>&1 || true
[ -s "$shot" ] || { echo "no screenshot written: $shot" >&2; exit 1; }
echo "screenshot: $shot"
