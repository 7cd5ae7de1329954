"""CasADi functions compiled to machine code with the system's C compiler, cached on disk.

The gait NLP spends most of its function-evaluation time in three small functions of the
dynamics (the inverse dynamics with contact, its Jacobian, its second derivatives), each mapped
over the 101 nodes and midpoints of every evaluation (:mod:`.lifted`). CasADi's virtual machine
runs them at 20, 20 and 40 ms per mapped call at 50 nodes; compiled by gcc at ``-O2`` they take
2, 2 and 3 ms (measured 2026-12-23 on the 2-core development machine under load; the results
are the same to the last bit, since CasADi generates the same operations in the same order and
the flags forbid contracting them).

:class:`FunctionCompiler` generates the C code of a set of functions, names the shared library
by the SHA-256 of their serialization (with the compiler command, CasADi's version and the
generator's options), compiles it once into the cache folder and loads the compiled functions
from there in every later process, without generating the code again. A
body (its dimensions are constants in the code) costs one compilation, a few seconds. Without a
C compiler, or with an unwritable cache folder, it says so in one line on stderr and returns the
functions as they are (CasADi's virtual machine: the same numbers, slower).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Sequence

import casadi as ca

#: Flags of the compilation: optimized, position independent, and no floating-point contraction
#: (fused multiply-adds would change the last bits against the virtual machine).
COMPILE_FLAGS = ("-O2", "-fPIC", "-shared", "-ffp-contract=off")
#: Name and options of CasADi's code generator (part of a library's name).
GENERATOR_NAME = "walkassist_compiled"
GENERATOR_OPTIONS = (("with_header", False),)
#: Environment variable naming the cache folder (default: ``$XDG_CACHE_HOME/walkassist/compiled``,
#: else ``~/.cache/walkassist/compiled``).
CACHE_VARIABLE = "WALKASSIST_CACHE_DIR"
#: Environment variable naming the C compiler (default ``cc``, else ``gcc``).
COMPILER_VARIABLE = "CC"


def default_cache_folder() -> Path:
    """The folder of compiled functions: :data:`CACHE_VARIABLE` if set, else the user's cache."""
    if os.environ.get(CACHE_VARIABLE):
        return Path(os.environ[CACHE_VARIABLE])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "walkassist" / "compiled"


def find_compiler() -> str | None:
    """The C compiler: :data:`COMPILER_VARIABLE` if set (None if it is not found), else ``cc`` or
    ``gcc`` on the path (None without either)."""
    if os.environ.get(COMPILER_VARIABLE):
        return shutil.which(os.environ[COMPILER_VARIABLE])
    return shutil.which("cc") or shutil.which("gcc")


class FunctionCompiler:
    """Compiles CasADi functions to a shared library named by the hash of their code.

    Parameters
    ----------
    folder : path, optional
        Where the libraries are kept (default :func:`default_cache_folder`).
    compiler : str, optional
        The C compiler's path (default :func:`find_compiler`); ``""`` disables compilation.
    """

    def __init__(self, folder=None, compiler: str | None = None):
        self.folder = Path(folder) if folder is not None else default_cache_folder()
        self.compiler = find_compiler() if compiler is None else (compiler or None)

    def compile(self, functions: Sequence[ca.Function]) -> list[ca.Function]:
        """The compiled versions of ``functions`` (same names, inputs and outputs), or the
        functions themselves, with a one-line note on stderr, when they cannot be compiled."""
        functions = list(functions)
        if self.compiler is None:
            _note("no C compiler found (set CC); the gait NLP's dynamics run in CasADi's virtual machine")
            return functions
        # The generated code is a function of the functions and CasADi's version: their
        # serialization names the library, so a cached one is loaded without generating it
        # (about a third of the time of generating it).
        key = hashlib.sha256("\n".join([*(function.serialize() for function in functions), self.compiler,
                                         *COMPILE_FLAGS, ca.__version__, GENERATOR_NAME,
                                         repr(GENERATOR_OPTIONS)]).encode()).hexdigest()
        library = self.folder / f"{key[:32]}.so"
        if not library.is_file():
            generator = ca.CodeGenerator(GENERATOR_NAME, dict(GENERATOR_OPTIONS))
            for function in functions:
                generator.add(function)
            try:
                self._build(generator.dump(), library)
            except (OSError, subprocess.CalledProcessError) as error:
                _note(f"compiling the gait NLP's dynamics failed ({_reason(error)}); they run in CasADi's "
                      "virtual machine")
                return functions
        return [ca.external(function.name(), str(library)) for function in functions]

    def _build(self, code: str, library: Path) -> None:
        """Compile ``code`` into ``library`` (written under a temporary name, then renamed, so
        that processes compiling the same code at once never load a partial file)."""
        library.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=library.parent, prefix=".compiling-") as work:
            source = Path(work) / "functions.c"
            source.write_text(code, encoding="utf-8")
            output = Path(work) / library.name
            subprocess.run([self.compiler, *COMPILE_FLAGS, str(source), "-o", str(output), "-lm"],
                           check=True, capture_output=True, text=True)
            os.replace(output, library)


def _reason(error: Exception) -> str:
    if isinstance(error, subprocess.CalledProcessError):
        lines = (error.stderr or "").strip().splitlines()
        return lines[-1] if lines else f"exit status {error.returncode}"
    return str(error)


def _note(message: str) -> None:
    print(f"walkassist: {message}", file=sys.stderr)
