"""``dampath bench``: every method against Pink and the native floor on the same states
(:mod:`~dampath.bench.harness`), the rows' ticks (:mod:`~dampath.bench.peers`), the states
(:mod:`~dampath.bench.states`), the scaling studies (:mod:`~dampath.bench.scaling`) and
the README's generated sections (:mod:`~dampath.bench.readme`). Loaded by ``dampath
bench`` and ``benchmarks/`` only: no library module imports it."""
