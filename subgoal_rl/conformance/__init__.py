"""The porting kit: language-neutral test vectors and a conformance harness for any program.

- :mod:`~subgoal_rl.conformance.codec`: the JSON encoding of floats, 64-bit integers and runs;
- :mod:`~subgoal_rl.conformance.handlers`: every function and procedure a vector names, as a
  function of its decoded JSON input (the reference answers);
- :mod:`~subgoal_rl.conformance.cases`: the inputs of every suite, with their manifests;
- :mod:`~subgoal_rl.conformance.generate`: the vector files, built deterministically;
- :mod:`~subgoal_rl.conformance.harness`: runs the vectors against a program over JSON lines;
- :mod:`~subgoal_rl.conformance.reference`: the reference itself as such a program;
- :mod:`~subgoal_rl.conformance.fuzz`: random cases for the harness's ``--random`` mode.

The vector files are package data, ``subgoal_rl/conformance/vectors/*.json``; the format and
the protocol are documented in ``spec/vectors/README.md``.
"""
