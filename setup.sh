#!/usr/bin/env bash
# Set up mitsuba-photometric on this machine, saying what it does:
#   1. the package, editable, into the active Python (a virtualenv, say) with one extra;
#   2. an LLVM that Dr.Jit can use (>= 16; LLVM 15, Debian 12's default, crashes renders):
#      nothing is installed when one is found, else Debian/Ubuntu's libllvm19 through apt
#      (with sudo when not root).
#
#   ./setup.sh            # with the plots extra (the figure scripts)
#   ./setup.sh test       # with the test extra (pytest, pytest-timeout, hypothesis, matplotlib, FLIP)
#   ./setup.sh test --yes # install libllvm19 without asking (CI; no one at the keyboard)
set -euo pipefail
cd "$(dirname "$0")"
extra=plots
yes=""
for arg in "$@"; do
    case "$arg" in
        --yes|-y) yes=1 ;;
        -*) echo "setup: unknown option $arg (use: ./setup.sh [plots|test] [--yes])" >&2; exit 2 ;;
        *) extra="$arg" ;;
    esac
done
py="${PYTHON:-python3}"

echo "setup: installing mitsuba-photometric[$extra] into $("$py" -c 'import sys; print(sys.prefix)')"
"$py" -m pip install -q -e ".[$extra]"

llvm() { "$py" -c 'import sys, photometry.llvm as llvm; sys.exit(llvm.main())'; }
if found=$(llvm 2>/dev/null); then
    echo "setup: a working LLVM is already here ($found): nothing installed system-wide"
    exit 0
fi
echo "setup: no LLVM >= 16 found (Dr.Jit's LLVM backend needs one)"
if ! command -v apt-get >/dev/null 2>&1; then
    echo "setup: no apt-get on this machine: install LLVM >= 16 and set DRJIT_LIBLLVM_PATH to its libLLVM" >&2
    exit 1
fi
sudo=""
if [ "$(id -u)" != 0 ]; then
    sudo="sudo"
    echo "setup: apt-get needs root: asking sudo"
fi
export DEBIAN_FRONTEND=noninteractive
pick() { for v in 19 18 17 16; do
             if apt-cache show "libllvm$v" >/dev/null 2>&1; then echo "libllvm$v"; return 0; fi
         done; return 1; }
if ! pkg=$(pick); then
    echo "setup: apt-get update"
    $sudo apt-get update -qq
    pkg=$(pick) || { echo "setup: apt offers no libllvm16..19: install LLVM >= 16 by hand" >&2; exit 1; }
fi
echo "setup: will run: ${sudo:+sudo }apt-get install -y $pkg (Dr.Jit's LLVM backend, about 30 MB)"
if [ -z "$yes" ]; then
    if [ ! -t 0 ]; then
        echo "setup: not installing $pkg without asking: run ./setup.sh $extra --yes, or install it yourself" >&2
        exit 1
    fi
    read -r -p "setup: install $pkg now? [y/N] " answer
    case "$answer" in
        [yY]|[yY][eE][sS]) ;;
        *) echo "setup: nothing installed; install $pkg (or another LLVM >= 16) and run ./setup.sh again" >&2; exit 1 ;;
    esac
fi
echo "setup: apt-get install $pkg"
$sudo apt-get install -y -qq "$pkg" >/dev/null 2> >(grep -v '^debconf: delaying' >&2)
found=$(llvm) || { echo "setup: $pkg installed, but still no usable LLVM" >&2; exit 1; }
echo "setup: installed $pkg: Dr.Jit will use $found"
