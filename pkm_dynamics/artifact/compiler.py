"""The system C compiler, for the artifact's C evaluator.

Used at artifact-writing time (generator/generate.py) and by the runtime to rebuild a missing
library from the artifact's verified C source (native.py); a build step, not a stage of the
symbolic pipeline, so both may import it without the runtime importing the generator.
"""

import hashlib
import os
import shutil
import subprocess

C_FILE = "model_functions.c"
SO_FILE = "model_functions.so"
COMPILE_FLAGS = ["-O2", "-fPIC", "-shared", "-fno-math-errno"]
# The version of pkm_evaluate's argument layout (G, out, info) and status codes of the one kernel in
# artifact/c/pkm_kernel.c (its layout: artifact/c_kernel.py). Bumped with that text (the history of
# the numbers is in CHANGELOG.rst); recorded in model.json's c_library and checked by native.py on
# load, so a library of another layout is never called.
EVALUATOR_VERSION = 5


def find_compiler():
    """The C compiler to use ($CC, gcc or cc on PATH), or None."""
    return os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")


def compile_library(folder, output=SO_FILE):
    """Compile ``folder/C_FILE`` into ``folder/output``; returns the info dict for model.json.

    ``source_sha256`` lets the runtime rebuild a missing library from verified source only.
    """
    source = folder / C_FILE
    try:
        source_sha = hashlib.sha256(source.read_bytes()).hexdigest()
    except OSError as exc:
        return {"available": False, "reason": f"no C source ({exc.strerror})"}
    cc = find_compiler()
    if not cc:
        return {"available": False, "reason": "no C compiler (gcc/cc) on PATH", "source": C_FILE,
                "source_sha256": source_sha}
    cmd = [cc, *COMPILE_FLAGS, "-o", str(folder / output), str(source), "-lm"]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return {"available": False, "reason": f"build failed: compiler did not run ({exc})", "source": C_FILE,
                "source_sha256": source_sha}
    if proc.returncode != 0:
        return {"available": False, "reason": "build failed: " + " ".join(proc.stderr.split())[-400:],
                "source": C_FILE, "source_sha256": source_sha}
    digest = hashlib.sha256((folder / output).read_bytes()).hexdigest()
    return {"available": True, "file": SO_FILE, "source": C_FILE, "sha256": digest, "source_sha256": source_sha,
            "compiler": " ".join([os.path.basename(cc), *COMPILE_FLAGS]), "evaluator_version": EVALUATOR_VERSION}
