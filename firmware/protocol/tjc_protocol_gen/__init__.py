"""The tjc protocol generator: one spec (spec/joint_protocol.toml) to the C++ codec, the DBC files
and the Markdown reference.

Modules: spec_loader (TOML to the model in model, every rule checked), bus_timing (frame lengths
and the bus-load figures), cpp_codec, dbc, reference (the three outputs), cli (generate.py's main).
Python 3.11 standard library only.
"""
