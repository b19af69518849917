"""Everything LIGGGHTS: the project's contact models for LIGGGHTS 3.8.0 (models/*.h, built by
build.py) and the chain on LIGGGHTS (liggghts_chain.py: deck, process, dumps, convert,
record), the agreement study and a user's example deck (examples/). docs/liggghts.md."""
