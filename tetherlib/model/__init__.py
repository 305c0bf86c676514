"""The model layer: parameters and options, the compiled system built from them, the initial
state, invariants, the segment driver, ``simulate`` and its result."""
