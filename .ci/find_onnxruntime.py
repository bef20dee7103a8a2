"""Prints the path of the shared library inside the installed onnxruntime wheel."""
import glob
import os
import sys

import onnxruntime

capi = os.path.join(os.path.dirname(onnxruntime.__file__), "capi")
candidates = sorted(glob.glob(os.path.join(capi, "libonnxruntime.so*")))
if not candidates:
    sys.exit(f"no libonnxruntime.so* under {capi}")
print(candidates[-1])
