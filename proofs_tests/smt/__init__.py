"""Machine-checked claims of the spec: z3/bitwuzla encodings of the binary64 arithmetic
(``fp``), the checks (``checks``), the register (``claims``) and its runner (``__main__``)."""
