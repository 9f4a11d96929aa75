"""The build of the kernels' ahead-of-time module (``kernels_aot``), run as a child process:
``python -m quadruped_gui.nlp.kernels_build FOLDER`` writes it into FOLDER."""

from __future__ import annotations

import sys
import warnings

from . import kernels
from .kernels_aot import MODULE, SIGNATURES


def compile_into(out_dir: str) -> None:
    """The kernels' helpers jitted in this process's ``kernels``, the kernels exported with
    their signatures (``kernels_aot.SIGNATURES``) into one extension module."""
    import numba
    from numba.pycc import CC

    ns = vars(kernels)
    plain = {name: ns[name] for name in SIGNATURES}
    for name in kernels._JITTED:
        if name not in SIGNATURES:
            ns[name] = numba.njit(nogil=True)(ns[name])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # (pycc's pending deprecation)
        cc = CC(MODULE)
        cc.output_dir = out_dir
        cc.verbose = False
        for name, sig in SIGNATURES.items():
            cc.export(name, sig)(plain[name])
        cc.compile()


if __name__ == "__main__":
    compile_into(sys.argv[1])
