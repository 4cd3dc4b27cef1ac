"""The Python API of hwbc: load scenarios (file or dict) with overrides, run them, get DataFrames."""
