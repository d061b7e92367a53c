"""Optional C code generation of the per-point derivative functions, compiled with gcc and cached.

The generated source is hashed; a shared library built once for a source is reused by later
solves of the same problem (same model and formulation), across processes. Only the small
per-point SX functions are compiled (the NLP assembly around them stays in CasADi), so the
C file grows with the model, not with the mesh.
"""
from __future__ import annotations

import hashlib
import os
import subprocess
import tempfile
from pathlib import Path

import casadi as ca

from .errors import SolveError


def cache_dir() -> Path:
    """Where compiled functions live: $COLLOCATION_CACHE or ~/.cache/collocation."""
    return Path(os.environ.get("COLLOCATION_CACHE", Path.home() / ".cache" / "collocation"))


#: gcc flags. -O1 without the dominator optimizations and variable tracking, both superlinear in
#: the size of CasADi's straight-line functions: Moco's 3-D walking model (a 25 MB C file) compiles
#: in 3.6 min instead of about 14, and runs as fast; the 2-D problems compile and run as with -O1
#: alone (measured: compile 16.4 vs 16.6 s, NLP evaluations 1.11 s either way).
GCC_FLAGS = ("-O1", "-fno-tree-dominator-opts", "-fno-var-tracking", "-fno-var-tracking-assignments")


def compile_functions(functions: list, flags=GCC_FLAGS) -> list:
    """The same functions, evaluated from a gcc-compiled, disk-cached shared library."""
    generator = ca.CodeGenerator("points.c", {"with_header": False})
    for fun in functions:
        generator.add(fun)
    source = generator.dump()
    key = hashlib.sha256((source + " ".join(flags)).encode()).hexdigest()[:20]
    library = cache_dir() / f"points_{key}.so"
    if not library.exists():
        library.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory() as tmp:
            c_file = Path(tmp, "points.c")
            c_file.write_text(source)
            partial = library.with_suffix(f".{os.getpid()}.tmp")
            cmd = ["gcc", *flags, "-fPIC", "-shared", str(c_file), "-o", str(partial), "-lm"]
            try:
                done = subprocess.run(cmd, capture_output=True, text=True)
            except FileNotFoundError:
                raise SolveError("jit=True needs the C compiler gcc on PATH") from None
            if done.returncode != 0:
                raise SolveError(f"gcc failed to compile the NLP functions: {done.stderr[-500:]}")
            os.replace(partial, library)
    return [ca.external(fun.name(), str(library)) for fun in functions]
