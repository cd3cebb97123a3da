"""Compiling the C (generated/ and runtime/) into shared libraries for the Python side.

Libraries are cached in build/ under a name that hashes the sources and flags, so a change
to either rebuilds and a stale library is never loaded.
"""
import hashlib
import os
import shutil
import subprocess
from pathlib import Path

from vtolgen.paths import BUILD, GENERATED

from vtolgen.verify.bindings.cflags import STRICT  # noqa: F401  (mk/flags.mk; used as cbuild.STRICT)


class BuildError(RuntimeError):
    pass


def compiler():
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not cc:
        raise BuildError("no C compiler found (install gcc: make deps)")
    return cc


def precision_flags(precision):
    if precision == "float":
        return ["-DVTOLGEN_FLOAT"]
    if precision == "double":
        return []
    raise ValueError(f"precision must be 'double' or 'float', not {precision!r}")


def shared_library(sources, precision="double", include=(), extra_flags=(), tag="vtolgen"):
    """Build (or reuse) a shared library of `sources`; returns its path."""
    sources = [Path(s) for s in sources]
    include = [Path(i) for i in include] or [GENERATED]
    flags = STRICT + ["-O2", "-fPIC", "-shared"] + precision_flags(precision) + list(extra_flags)
    flags += [f"-I{i}" for i in include]
    h = hashlib.sha256(" ".join([compiler()] + flags).encode())
    for path in sorted(set(sources) | {p for i in include for p in Path(i).glob("*.h")}):
        h.update(str(path).encode() + path.read_bytes())
    BUILD.mkdir(exist_ok=True)
    lib = BUILD / f"lib{tag}-{precision}-{h.hexdigest()[:16]}.so"
    if not lib.exists():
        tmp = lib.with_suffix(f".tmp{os.getpid()}")
        cmd = [compiler(), *flags, *map(str, sources), "-o", str(tmp), "-lm"]
        res = subprocess.run(cmd, capture_output=True, text=True)
        if res.returncode:
            raise BuildError(f"C build failed: {' '.join(cmd)}\n{res.stderr}")
        tmp.replace(lib)
    return lib


def generated_sources(generated=None):
    """The C sources of a generated folder (default: the committed generated/)."""
    return sorted(Path(generated or GENERATED).glob("*.c"))


def drag_build(n):
    """The folder of a drag-extension build (derive/chain.py) for projection order n, generated
    into build/ on first use and regenerated when derive/ changes (the folder name carries the
    derivation hash): what a caller passes as `generated` for a config with vehicle.drag."""
    from vtolgen.derive import generate
    folder = BUILD / f"generated-drag-n{n}-{generate.derivation_hash()[:16]}"
    if (folder / "manifest.json").exists():
        return folder
    BUILD.mkdir(exist_ok=True)
    tmp = BUILD / f"{folder.name}.tmp{os.getpid()}"
    generate.write(tmp, n, drag=True)
    try:
        tmp.rename(folder)
    except OSError:            # another process made it first: the same bytes
        shutil.rmtree(tmp, ignore_errors=True)
    return folder
