"""The trajectory-optimisation NLP in components (``trajopt`` re-exports the public API).

* ``sparse``: the variable layout and the sparse block machinery (``Block``,
  ``Assembler``, ``take_blocks``), structures declared once, values by block name;
* ``groups``: the constraint groups (one class each, the Euler dynamics among them)
  and the regulariser objective;
* ``accurate``: the dynamics group of the accurate transcription (exact translation,
  Hermite–Simpson rotation with midpoint variables);
* ``diagnose``: where the largest violation of an unconverged solve is, and hints;
* ``problem``: ``QuadrupedNLP`` wiring them together, ``SolveOptions``, ``SolveResult``
  and ``solve`` (IPOPT through ``ipopt_c``, or cyipopt where its library is not found);
* ``ipopt_c``: IPOPT's C interface through ctypes (callbacks fill IPOPT's buffers).
"""
