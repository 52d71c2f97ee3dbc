#!/usr/bin/env bash
# Installs what the real-VS-Code test needs into a cache folder (default build/code-server, ignored by git):
# Node 24 (code-server's postinstall and puppeteer-core need it; Node 20 builds the .vsix), code-server (it embeds
# VS Code) and puppeteer-core (it drives Debian's chromium: no browser is downloaded). Everything comes from the npm
# registry. Idempotent: a cache whose stamp names these versions is kept as it is.
#   tests/vscode_real/install.sh [CACHE]           install (quiet; npm's errors are shown)
#   tests/vscode_real/install.sh --check [CACHE]   exit 0 when CACHE holds these versions, 3 when not
# Needs node/npm, a C/C++ compiler and libkrb5-dev (code-server's kerberos module is built from source).
set -euo pipefail

# The versions, in one place: the stamp, the test and the README read them from here.
CODE_SERVER_VERSION=4.139.1
NODE24_VERSION=24.24.0
PUPPETEER_CORE_VERSION=26.1.0

check=0
if [[ "${1:-}" == "--check" ]]; then
  check=1
  shift
fi
repo="$(cd "$(dirname "$0")/../.." && pwd)"
cache="${1:-$repo/build/code-server}"
stamp="$cache/installed"
want="code-server=$CODE_SERVER_VERSION node=$NODE24_VERSION puppeteer-core=$PUPPETEER_CORE_VERSION"

if [[ -f "$stamp" && "$(cat "$stamp")" == "$want" && -x "$cache/node_modules/.bin/code-server" ]]; then
  exit 0
fi
if ((check)); then
  echo "not installed in $cache ($want): run tests/vscode_real/install.sh" >&2
  exit 3
fi

for tool in npm node cc c++; do
  command -v "$tool" >/dev/null || { echo "install.sh: \`$tool\` is missing" >&2; exit 2; }
done
if command -v dpkg >/dev/null && ! dpkg -s libkrb5-dev >/dev/null 2>&1; then
  echo "install.sh: libkrb5-dev is missing (apt-get install libkrb5-dev): code-server's kerberos module needs it" >&2
  exit 2
fi

started=$SECONDS
rm -rf "$cache"
mkdir -p "$cache"
cd "$cache"
# A package.json of its own, so npm installs here and not into an enclosing project.
printf '{"name": "dcml-vscode-real", "private": true}\n' >package.json
quiet=(--no-audit --no-fund --loglevel=error --no-update-notifier)

# Node 24 first: code-server's postinstall refuses other majors, and builds its native modules against it.
case "$(uname -m)" in
  x86_64) arch=x64 ;;
  aarch64 | arm64) arch=arm64 ;;
  *) echo "install.sh: no Node 24 package for $(uname -m)" >&2; exit 2 ;;
esac
npm install "${quiet[@]}" --prefix "$cache/node24" "node-linux-$arch@$NODE24_VERSION" >/dev/null
node24="$cache/node24/node_modules/node-linux-$arch"
[[ -x "$node24/bin/node" ]] || { echo "install.sh: node-linux-$arch has no bin/node" >&2; exit 1; }
ln -sfn "$node24" "$cache/node"

export PATH="$node24/bin:$PATH"
export npm_config_nodedir="$node24"
export PUPPETEER_SKIP_DOWNLOAD=1
npm install "${quiet[@]}" "code-server@$CODE_SERVER_VERSION" "puppeteer-core@$PUPPETEER_CORE_VERSION" >/dev/null

"$cache/node_modules/.bin/code-server" --version >/dev/null
echo "$want" >"$stamp"
echo "install.sh: $want in $cache ($((SECONDS - started)) s)"
