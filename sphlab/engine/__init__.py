"""The engine: the pair loop every scheme's passes are made of (:mod:`sphlab.engine.gather`)."""
