#!/usr/bin/env bash
# Serves www/ on http://127.0.0.1:PORT/ (default 8080). Module workers and wasm need
# http (not file://); python3's server sends application/wasm for .wasm.
# Usage: scripts/serve.sh [PORT] [--open]
set -euo pipefail
cd "$(dirname "$0")/../www"
PORT=8080
OPEN=0
for a in "$@"; do
  case "$a" in
    --open) OPEN=1 ;;
    *[!0-9]*) echo "usage: $0 [PORT] [--open]" >&2; exit 2 ;;
    *) PORT=$a ;;
  esac
done
if [ ! -f pkg/duofm_wasm_demo_bg.wasm ]; then
  echo "serve: www/pkg is not built; run scripts/build-web.sh first" >&2
  exit 1
fi
URL="http://127.0.0.1:$PORT/"
echo "serving www/ at $URL (Ctrl-C stops)"
if [ "$OPEN" = 1 ]; then
  ( sleep 1; for b in xdg-open open; do command -v "$b" >/dev/null && exec "$b" "$URL"; done
    echo "open $URL in a browser" ) &
fi
exec python3 -m http.server "$PORT" --bind 127.0.0.1
