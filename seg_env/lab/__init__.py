"""The validation lab: the reproduction of the paper's figures and claims (``reproduce``,
``claims``), the DEM reference and its crosscheck (``dem/``, ``crosscheck``, ``rebound``), the
symmetry controls and the heap (``controls``, ``repose``), and their shared statistics, runs and
plots. It reads the engine and the metrics; only the CLI imports it."""
