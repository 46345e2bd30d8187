#!/usr/bin/env bash
# Install the Debian packages named on the command line that are missing.
# As root: apt-get install.  Otherwise: print the command to run and fail.
set -euo pipefail
missing=()
for p in "$@"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
cmd="apt-get install -y --no-install-recommends ${missing[*]}"
if [ "$(id -u)" -ne 0 ]; then
  echo "sparky-dyn: missing Debian packages: ${missing[*]}" >&2
  echo "sparky-dyn: run as root:  apt-get update && $cmd" >&2
  exit 1
fi
echo "sparky-dyn: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq >&2
# shellcheck disable=SC2086
$cmd >&2
