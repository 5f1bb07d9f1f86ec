"""Point Dr.Jit at a working LLVM before it initialises.

LLVM 15 (the system default on Debian 12) aborts inside Dr.Jit's LLVM backend
on ordinary Mitsuba renders ("Cannot select ... fminimum"). LLVM >= 16 works.
When the user has not set DRJIT_LIBLLVM_PATH we look for a newer libLLVM and
set it; if none is found, and only the broken one is there, we stop with a
message that says how to fix it rather than letting LLVM abort the process.
"""

import glob
import os
import re
import sys

MIN_VERSION = 16
_SEARCH = [
    "/usr/lib/x86_64-linux-gnu", "/usr/lib/aarch64-linux-gnu", "/usr/lib64", "/usr/lib",
    "/usr/local/lib", "/opt/homebrew/opt/llvm/lib", "/usr/local/opt/llvm/lib",
]
FIX = ("install LLVM >= 16 (Debian/Ubuntu: `apt-get install libllvm19`) or set "
       "DRJIT_LIBLLVM_PATH to its libLLVM shared library")


class LLVMError(RuntimeError):
    """No usable LLVM for Dr.Jit's LLVM backend."""


def _version_of(path):
    name = os.path.basename(path)
    m = re.search(r"LLVM[-.]?(?:so\.)?(\d+)", name) or re.search(r"llvm-(\d+)", path)
    return int(m.group(1)) if m else None


def candidates():
    """libLLVM shared libraries found on this machine, newest first: [(version, path)]."""
    found = {}
    dirs = _SEARCH + sorted(glob.glob("/usr/lib/llvm-*/lib"))
    for d in dirs:
        for pattern in ("libLLVM.so.*", "libLLVM-*.so*", "libLLVM.dylib"):
            for path in glob.glob(os.path.join(d, pattern)):
                version = _version_of(os.path.realpath(path)) or _version_of(path)
                if version:
                    found.setdefault(os.path.realpath(path), (version, path))
    return sorted(found.values(), reverse=True)


def configure():
    """Set DRJIT_LIBLLVM_PATH to a working LLVM unless the user chose one."""
    if os.environ.get("DRJIT_LIBLLVM_PATH") or sys.platform == "win32":
        return os.environ.get("DRJIT_LIBLLVM_PATH")
    libs = candidates()
    good = [path for version, path in libs if version >= MIN_VERSION]
    if good:
        os.environ["DRJIT_LIBLLVM_PATH"] = good[0]
        return good[0]
    if libs:
        os.environ["PHOTOMETRY_LLVM_PROBLEM"] = (
            f"only LLVM {libs[0][0]} found ({libs[0][1]}), which crashes Dr.Jit renders: {FIX}")
    return None


def check_drjit():
    """After Dr.Jit is imported: refuse an LLVM that is known to crash."""
    problem = os.environ.get("PHOTOMETRY_LLVM_PROBLEM")
    if problem and not os.environ.get("DRJIT_LIBLLVM_PATH"):
        raise LLVMError(problem)


def main():
    """Print the libLLVM Dr.Jit will use; exit status 1 (with the fix on stderr) when there is
    none that works. setup.sh asks this before installing anything."""
    path = configure() or os.environ.get("DRJIT_LIBLLVM_PATH")
    if path:
        print(path)
        return 0
    print(os.environ.get("PHOTOMETRY_LLVM_PROBLEM") or f"no libLLVM found: {FIX}", file=sys.stderr)
    return 1

