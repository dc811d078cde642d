#!/usr/bin/env bash
# snell's one test command (README.md, .ci/run): the cargo tests, then the reference
# tests that check colour against colour-science and files against OpenEXR.
# It sets up what the reference tests need by itself, once: a Python venv in
# target/reference-venv from tests/reference/requirements.txt, and
# Debian's exrheader, oiiotool and blender (and slurm-wlm and munge for the farm
# tests) when they are missing and this shell may install them.
set -euo pipefail
cd "$(dirname "$0")/.."

fail() { echo "tests/run.sh: error: $*" >&2; exit 1; }

# Slurm and munge, for the farm tests (tests/farm.rs starts a private single-node
# cluster; without them, or where it cannot start, those tests say SKIPPED).
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    apt-get update -qq >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null \
      || echo "tests/run.sh: warning: apt-get could not install slurm-wlm and munge; the farm tests will be skipped" >&2
  else
    echo "tests/run.sh: warning: slurm-wlm and munge are missing and cannot be installed here; the farm tests will be skipped" >&2
  fi
fi

echo "== cargo tests"
cargo test --locked

echo "== reference test setup"
command -v python3 >/dev/null || fail "python3 is missing; install Python 3.11 or newer (Debian: apt-get install python3 python3-venv)"
venv=target/reference-venv
req=tests/reference/requirements.txt
if [ ! -x "$venv/bin/python" ] || ! cmp -s "$req" "$venv/requirements.txt"; then
  rm -rf "$venv"
  python3 -m venv "$venv" || fail "python3 -m venv failed; install the venv module (Debian: apt-get install python3-venv)"
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$req" \
    || fail "pip could not install $req; check that PyPI is reachable"
  cp "$req" "$venv/requirements.txt"
fi
# Debian tools the reference tests read our files with: exrheader (openexr),
# oiiotool (openimageio-tools) and Blender, headless.
missing=()
command -v exrheader >/dev/null || missing+=(openexr)
command -v oiiotool >/dev/null || missing+=(openimageio-tools)
command -v blender >/dev/null || missing+=(blender)
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    apt-get update -qq >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null \
      || fail "apt-get could not install ${missing[*]}"
  else
    fail "${missing[*]} missing; install them (apt-get install ${missing[*]})"
  fi
fi
cargo build --release --locked --quiet

echo "== reference tests (colour-science $("$venv/bin/python" -c 'import importlib.metadata as m; print(m.version("colour-science"))'), OpenEXR)"
SNELL_BIN=target/release/snell SNELL_REPORT=target/reference-report.txt \
  "$venv/bin/python" -m pytest -q -p no:cacheprovider -W ignore tests/reference
echo "== reference report"
cat target/reference-report.txt
