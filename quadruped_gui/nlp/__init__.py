"""The trajectory-optimisation NLP in components (``trajopt`` re-exports the public API).

* ``sparse``: the variable layout and the sparse block machinery (``Block``,
  ``Assembler``, ``take_blocks``), structures declared once, values by block name;
* ``groups``: the constraint groups (one class each) and the regulariser objective;
* ``problem``: ``QuadrupedNLP`` wiring them together, ``SolveOptions``, ``SolveResult``
  and ``solve`` (IPOPT through cyipopt).
"""
