"""The engine: the pair loop every scheme's passes are made of (:mod:`sphlab.engine.gather`),
and those passes named after the physics (:mod:`sphlab.engine.engine`, ``st.engine``)."""
