#!/bin/sh
# Print the path of a working python<VERSION> (e.g. 3.10): on PATH, else a pyenv-installed one.
# Exit 1 (printing nothing) when there is none.
set -eu
V=$1
for cand in "python$V" "$(command -v pyenv >/dev/null 2>&1 && pyenv root || echo "$HOME/.pyenv")"/versions/"$V"*/bin/python"$V"; do
  if "$cand" -c 'import sys, venv' >/dev/null 2>&1; then
    command -v "$cand" 2>/dev/null || echo "$cand"
    exit 0
  fi
done
exit 1
