#!/bin/sh
# Make sure Debian's chromium is installed for the console's browser tests (tests/console).
# Installs it with apt-get when we are root and it is missing; otherwise says loudly that the
# browser tests will be skipped. Never fails: the rest of the suite runs either way.
CHROMIUM=/usr/bin/chromium
[ -x "$CHROMIUM" ] && exit 0
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "installing Debian chromium for the browser tests (apt-get, about 1 min)"
  export DEBIAN_FRONTEND=noninteractive
  if apt-get install -y -q chromium >/dev/null 2>&1 || { apt-get update -q >/dev/null 2>&1 && apt-get install -y -q chromium >/dev/null 2>&1; }; then
    [ -x "$CHROMIUM" ] && exit 0
  fi
fi
echo "!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!" >&2
echo "!!! $CHROMIUM is not installed and could not be installed:               !!!" >&2
echo "!!! the console's browser tests will be SKIPPED (apt-get install chromium) !!!" >&2
echo "!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!" >&2
exit 0
