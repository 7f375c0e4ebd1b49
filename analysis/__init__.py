"""Studies and benchmarks built on the public :mod:`handling` API (run as ``python -m handling_analysis.<name>``)."""
